//! A lexical locator for RON source: where each dotted field path (`grasps[1].springs.k_normal`)
//! is written, so that validation errors and the CLI's planning errors can name a line and
//! column. It reads the text only (strings, raw strings, chars and nested comments are
//! skipped), so it works on files that do not parse.

/// The result of [`outline`].
pub(super) struct Outline {
    /// Every field written in the file: dotted path (`grasps[1].springs.k_normal`; list
    /// elements as `protocols.stiffness.translation[0]`), byte offset, 1-based (line, column).
    pub(super) fields: Vec<(String, usize, (usize, usize))>,
    /// The dotted path of the value being written at the stop offset, if one was given.
    pub(super) path_at_stop: Option<String>,
    /// The dotted path of the innermost group (struct, list element) open at the stop offset.
    pub(super) group_at_stop: Option<String>,
}

/// One nesting level of the RON source.
struct Frame {
    open: u8,
    /// The key whose value is being written at this level (`(` groups).
    key: Option<String>,
    /// Element index (`[` lists).
    index: usize,
    /// Whether the current list element has started.
    started: bool,
}

fn frame_path(stack: &[Frame]) -> String {
    let mut s = String::new();
    for f in stack {
        if f.open == b'[' {
            s.push_str(&format!("[{}]", f.index));
        } else if let Some(k) = &f.key {
            if !s.is_empty() {
                s.push('.');
            }
            s.push_str(k);
        }
    }
    s
}

/// A lexical outline of RON source: the dotted path and position of every written field, and
/// optionally the path of the value at byte `stop`. Strings, raw strings, chars and (nested)
/// comments are skipped; unnamed groups (`Some(…)`, `PerContact(…)`, tuples) add no segment,
/// so paths read as the validator names fields. Linear in the source length.
pub(super) fn outline(src: &str, stop: Option<usize>) -> Outline {
    let b = src.as_bytes();
    let n = b.len();
    let mut fields = Vec::new();
    let mut stack: Vec<Frame> = Vec::new();
    let (mut line, mut line_start) = (1usize, 0usize);
    let mut i = 0usize;
    let col_of = |at: usize, line_start: usize| src[line_start..at].chars().count() + 1;
    loop {
        i = skip_ws(b, i, &mut line, &mut line_start);
        if i >= n || stop.is_some_and(|s| i >= s) {
            break;
        }
        // A list element starts at its first token.
        if !matches!(b[i], b',' | b')' | b']' | b'}')
            && let Some(top) = stack.last_mut()
            && top.open == b'['
            && !top.started
        {
            top.started = true;
            fields.push((frame_path(&stack), i, (line, col_of(i, line_start))));
        }
        match b[i] {
            b'(' | b'[' | b'{' => {
                stack.push(Frame {
                    open: b[i],
                    key: None,
                    index: 0,
                    started: false,
                });
                i += 1;
            }
            b')' | b']' | b'}' => {
                stack.pop();
                i += 1;
            }
            b',' => {
                if let Some(top) = stack.last_mut() {
                    if top.open == b'[' {
                        top.index += 1;
                        top.started = false;
                    } else {
                        top.key = None;
                    }
                }
                i += 1;
            }
            b'"' => i = skip_quoted(b, i, true, &mut line, &mut line_start),
            b'\'' => i = skip_quoted(b, i, false, &mut line, &mut line_start),
            b'r' if i + 1 < n && matches!(b[i + 1], b'"' | b'#') => {
                i = skip_raw(src, i, &mut line, &mut line_start);
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                let start = i;
                while i < n && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                let (mut l2, mut s2) = (line, line_start);
                let j = skip_ws(b, i, &mut l2, &mut s2);
                if j < n && b[j] == b':' {
                    let col = col_of(start, line_start);
                    if let Some(top) = stack.last_mut() {
                        top.key = Some(src[start..i].to_string());
                    }
                    fields.push((frame_path(&stack), start, (line, col)));
                }
            }
            _ => i += 1,
        }
    }
    let path_at_stop = stop.map(|_| frame_path(&stack));
    if let Some(top) = stack.last_mut() {
        top.key = None;
    }
    let group_at_stop = stop.map(|_| frame_path(&stack));
    Outline {
        fields,
        path_at_stop,
        group_at_stop,
    }
}

/// Skips from `i` over whitespace and comments (block comments nest), counting lines; returns
/// the new offset.
fn skip_ws(b: &[u8], mut i: usize, line: &mut usize, line_start: &mut usize) -> usize {
    let n = b.len();
    while i < n {
        match b[i] {
            b'\n' => {
                *line += 1;
                *line_start = i + 1;
                i += 1;
            }
            c if c.is_ascii_whitespace() => i += 1,
            b'/' if i + 1 < n && b[i + 1] == b'/' => {
                while i < n && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if i + 1 < n && b[i + 1] == b'*' => {
                let mut depth = 0usize;
                while i < n {
                    if b[i] == b'/' && i + 1 < n && b[i + 1] == b'*' {
                        depth += 1;
                        i += 2;
                    } else if b[i] == b'*' && i + 1 < n && b[i + 1] == b'/' {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        if b[i] == b'\n' {
                            *line += 1;
                            *line_start = i + 1;
                        }
                        i += 1;
                    }
                }
            }
            _ => break,
        }
    }
    i
}

/// Skips a string (`string`: `"…"`, counting its lines) or a char (`'…'`) whose opening quote is
/// at `i`, escapes included; returns the offset after the closing quote.
fn skip_quoted(
    b: &[u8],
    mut i: usize,
    string: bool,
    line: &mut usize,
    line_start: &mut usize,
) -> usize {
    let n = b.len();
    let quote = if string { b'"' } else { b'\'' };
    i += 1;
    while i < n && b[i] != quote {
        if b[i] == b'\\' {
            i += 1;
        } else if string && b[i] == b'\n' {
            *line += 1;
            *line_start = i + 1;
        }
        i += 1;
    }
    i + 1
}

/// Skips a raw string `r#"…"#` starting at `i` (or a raw identifier `r#name`, up to its name,
/// which is then read as a token), counting lines; returns the new offset.
fn skip_raw(src: &str, i: usize, line: &mut usize, line_start: &mut usize) -> usize {
    let b = src.as_bytes();
    let n = b.len();
    let mut j = i + 1;
    while j < n && b[j] == b'#' {
        j += 1;
    }
    let hashes = j - i - 1;
    if j < n && b[j] == b'"' {
        let close: String = std::iter::once('"')
            .chain(std::iter::repeat_n('#', hashes))
            .collect();
        let end = src[j + 1..]
            .find(&close)
            .map_or(n, |k| j + 1 + k + close.len());
        for (k, c) in b[i..end].iter().enumerate() {
            if *c == b'\n' {
                *line += 1;
                *line_start = i + k + 1;
            }
        }
        end
    } else {
        j
    }
}

/// Byte offset of a 1-based (line, column in characters) position, clamped to the source.
pub(super) fn byte_at(src: &str, line: usize, col: usize) -> usize {
    let mut start = 0usize;
    for _ in 1..line {
        match src[start..].find('\n') {
            Some(k) => start += k + 1,
            None => return src.len(),
        }
    }
    src[start..]
        .char_indices()
        .nth(col.saturating_sub(1))
        .map_or(src.len(), |(k, _)| start + k)
}

/// The parent of a dotted field path (`a.b[2]` → `a.b`, `a.b` → `a`), if any.
fn parent(field: &str) -> Option<&str> {
    if field.ends_with(']') {
        return field.rfind('[').map(|k| &field[..k]);
    }
    field.rfind(['.', '[']).map(|k| &field[..k])
}

/// The written field nearest to `field`: itself, else its closest written ancestor.
pub(super) fn nearest<'a>(
    outline: &'a [(String, usize, (usize, usize))],
    field: &str,
) -> Option<(&'a str, (usize, usize))> {
    let mut f = Some(field);
    while let Some(name) = f {
        if let Some((p, _, lc)) = outline.iter().find(|(p, ..)| p == name) {
            return Some((p.as_str(), *lc));
        }
        f = parent(name);
    }
    None
}

/// Where a field, or failing that its closest enclosing field, is written ([`locate_nearest`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldLocation {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub col: usize,
    /// The field found there: the one asked for, or an ancestor when it is not in the file.
    pub field: String,
}

/// Finds the 1-based (line, column) of a dotted field path in RON source
/// (`grasps[1].springs.k_normal`, `protocols.stiffness.translation[0]`: the key, or the list
/// element). Returns `None` when the field is not written in the file.
pub fn locate(src: &str, field: &str) -> Option<(usize, usize)> {
    outline(src, None)
        .fields
        .into_iter()
        .find(|(p, ..)| p == field)
        .map(|(_, _, lc)| lc)
}

/// Like [`locate`], but a field that is not written in the file (it took its default) is
/// reported at its closest enclosing field that is: `grasps[0].springs.k_tangent` absent →
/// where `grasps[0].springs` is written.
pub fn locate_nearest(src: &str, field: &str) -> Option<FieldLocation> {
    let o = outline(src, None);
    nearest(&o.fields, field).map(|(f, (line, col))| FieldLocation {
        line,
        col,
        field: f.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_outline_skips_strings_and_comments_and_scopes_list_elements() {
        let src = "(\n  // k: not a key\n  name: \"a: b\", /* c: (d */ grasps: [(x: 1), (x: 2, y: [3, 4])],\n)";
        assert_eq!(locate(src, "name"), Some((3, 3)));
        assert_eq!(locate(src, "c"), None);
        assert_eq!(locate(src, "grasps[1].x"), Some((3, 47)));
        assert_eq!(locate(src, "grasps[1].y[1]"), Some((3, 60)));
        let near = locate_nearest(src, "grasps[0].y").expect("parent");
        assert_eq!(
            (near.line, near.col, near.field.as_str()),
            (3, 38, "grasps[0]")
        );
    }
}
