//! The hand's files as text: reading them (UTF-8 checked) and locating an error of the model
//! in them, so that [`super::HandModel::load`] reports `FILE:LINE:COL: element: value: range`
//! like the scenario loader does.
//!
//! - Tendon RON: the position of RON's own parse error (`ron::error::SpannedError`), or of the
//!   field the error names (`tendons[2].pulley_radii_m[1]`), found by the scenario loader's
//!   outline of RON text ([`crate::scenario::locate_nearest`]).
//! - URDF: urdf-rs reports no positions (it parses a re-sorted copy of the text), so an error
//!   naming a joint or link is located by searching the XML text for the `<joint name="…">` or
//!   `<link name="…">` start tag, then for the tag inside it that holds the value (`<limit>`,
//!   `<axis>`, `<origin>`, `<inertial><mass>`, the n-th `<collision>`). Comments are skipped.

use std::path::Path;

use super::HandError;

/// Reads a model file as UTF-8 text.
///
/// # Errors
/// [`HandError::Io`], or [`HandError::InFile`] with [`HandError::NotUtf8`] at the line and
/// column of the first invalid byte.
pub(crate) fn read_text(path: &Path) -> Result<String, HandError> {
    let bytes = std::fs::read(path).map_err(|source| HandError::Io {
        path: path.display().to_string(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let valid = std::str::from_utf8(&bytes[..offset]).unwrap_or_default();
        HandError::InFile {
            path: path.display().to_string(),
            at: Some(line_col(valid, valid.len())),
            source: Box::new(HandError::NotUtf8 {
                offset,
                byte: bytes[offset],
            }),
        }
    })
}

/// 1-based (line, column in characters) of byte `offset` of `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// Wraps an error of the tendon routing file in [`HandError::InFile`] with its position.
pub(crate) fn locate_tendon_error(e: HandError, path: &Path, text: &str) -> HandError {
    let near = |field: &str| crate::scenario::locate_nearest(text, field).map(|l| (l.line, l.col));
    let at = match &e {
        HandError::Ron { at, .. } => Some(*at),
        HandError::InvalidTendon { field, .. } => near(field),
        // Properties of the whole routing matrix: at the tendon list.
        _ => near("tendons"),
    };
    HandError::InFile {
        path: path.display().to_string(),
        at,
        source: Box::new(e),
    }
}

/// Wraps an error of the URDF in [`HandError::InFile`] with the position of the element it
/// names, when that can be found in `text`.
pub(crate) fn locate_urdf_error(e: HandError, path: &Path, text: &str) -> HandError {
    if let HandError::Urdf { source } = e {
        // urdf-rs gives no position: find the first malformed tag or number ourselves.
        let found = scan_urdf(text);
        return HandError::InFile {
            path: path.display().to_string(),
            at: found.as_ref().map(|(k, _)| line_col(text, *k)),
            source: Box::new(match found {
                Some((_, detail)) => HandError::UrdfAt { detail, source },
                None => HandError::Urdf { source },
            }),
        };
    }
    let at = urdf_anchor(&e).and_then(|(element, name, inner)| {
        let (start, end) = find_element(text, element, name)?;
        let mut pos = start;
        let mut scope_end = end;
        for (tag, nth) in inner {
            let (s, e) = find_child(text, pos, scope_end, tag, nth)?;
            (pos, scope_end) = (s, e);
        }
        Some(line_col(text, pos))
    });
    HandError::InFile {
        path: path.display().to_string(),
        at,
        source: Box::new(e),
    }
}

/// Number of numbers each numeric URDF attribute holds (attributes not listed are not checked).
fn numeric_arity(attr: &str) -> Option<usize> {
    match attr {
        "xyz" | "rpy" | "size" => Some(3),
        "value" | "ixx" | "ixy" | "ixz" | "iyy" | "iyz" | "izz" | "lower" | "upper" | "effort"
        | "velocity" | "radius" | "length" | "damping" | "friction" => Some(1),
        _ => None,
    }
}

/// The first malformed spot of URDF text that urdf-rs rejected: a closing tag that does not
/// match, an unclosed tag, or a numeric attribute that is not the right count of numbers.
/// Returns its byte offset and what is wrong there. A light scan, not an XML parser: it is
/// only asked where the error is once the real parser has said there is one.
fn scan_urdf(text: &str) -> Option<(usize, String)> {
    let mut stack: Vec<(usize, &str)> = Vec::new();
    let mut i = 0;
    while let Some(k) = text[i..].find('<') {
        let s = i + k;
        let rest = &text[s..];
        let skip_to = |end: &str| rest.find(end).map(|e| s + e + end.len());
        let next = if rest.starts_with("<!--") {
            skip_to("-->")
        } else if rest.starts_with("<![CDATA[") {
            skip_to("]]>")
        } else if rest.starts_with("<?") || rest.starts_with("<!") {
            skip_to(">")
        } else {
            let Some(gt) = rest.find('>') else {
                return Some((s, "tag not closed by `>`".into()));
            };
            let tag = &rest[1..gt];
            if let Some(name) = tag.strip_prefix('/') {
                let name = name.trim();
                match stack.pop() {
                    Some((_, open)) if open == name => {}
                    Some((o, open)) => {
                        let (l, c) = line_col(text, o);
                        return Some((s, format!("`</{name}>` closes `<{open}>` of {l}:{c}")));
                    }
                    None => return Some((s, format!("`</{name}>` closes nothing"))),
                }
            } else {
                let name_end = tag
                    .find(|c: char| c.is_whitespace() || c == '/')
                    .unwrap_or(tag.len());
                if let Some(bad) = bad_number_attr(tag) {
                    return Some((s, bad));
                }
                if !tag.ends_with('/') {
                    stack.push((s, &tag[..name_end]));
                }
            }
            Some(s + gt + 1)
        };
        let Some(n) = next else {
            return Some((s, "comment or declaration not closed".into()));
        };
        i = n;
    }
    stack
        .pop()
        .map(|(o, open)| (o, format!("`<{open}>` is never closed")))
}

/// The first numeric attribute of a start tag's text that does not hold its count of numbers.
fn bad_number_attr(tag: &str) -> Option<String> {
    let mut rest = tag;
    while let Some(eq) = rest.find('=') {
        let name = rest[..eq].split_whitespace().next_back().unwrap_or("");
        let after = rest[eq + 1..].trim_start();
        let q = after.chars().next()?;
        if q != '"' && q != '\'' {
            return None;
        }
        let close = after[1..].find(q)?;
        let value = &after[1..1 + close];
        if let Some(n) = numeric_arity(name) {
            let parts: Vec<&str> = value.split_whitespace().collect();
            if parts.len() != n || parts.iter().any(|p| p.parse::<f64>().is_err()) {
                return Some(format!(
                    "{name}=\"{}\" must be {n} number{}",
                    crate::check::shorten(value),
                    if n == 1 { "" } else { "s" }
                ));
            }
        }
        rest = &after[close + 2..];
    }
    None
}

/// Where an error is in a URDF: (element tag, its name attribute, path of (tag, index) inside).
type Anchor<'a> = (&'static str, &'a str, Vec<(&'static str, usize)>);

/// The element an error is about, if it names one.
fn urdf_anchor(e: &HandError) -> Option<Anchor<'_>> {
    Some(match e {
        HandError::UnsupportedJoint { joint, .. } => ("joint", joint, vec![]),
        HandError::InvalidJointLimit { joint, .. } => ("joint", joint, vec![("limit", 0)]),
        HandError::InvalidAxis { joint, .. } => ("joint", joint, vec![("axis", 0)]),
        HandError::UnknownLink { joint, role, .. } => ("joint", joint, vec![(*role, 0)]),
        HandError::InvalidOrigin {
            element,
            name,
            within,
            ..
        } => {
            let mut inner: Vec<(&'static str, usize)> = within.iter().copied().collect();
            inner.push(("origin", 0));
            (*element, name, inner)
        }
        HandError::InvalidInertial { link, tag, .. } => {
            ("link", link, vec![("inertial", 0), (*tag, 0)])
        }
        HandError::InvalidCollision { link, index, .. } => {
            ("link", link, vec![("collision", *index), ("geometry", 0)])
        }
        _ => return None,
    })
}

/// Byte offsets of the `<tag` openings in `text[from..to]` that are not inside comments, with
/// the end of each start tag (after its `>`).
fn start_tags(text: &str, from: usize, to: usize, tag: &str) -> Vec<(usize, usize)> {
    let open = format!("<{tag}");
    let mut out = Vec::new();
    let mut i = from;
    while let Some(k) = text[i..to].find(&open) {
        let s = i + k;
        i = s + open.len();
        let in_comment = text[..s]
            .rfind("<!--")
            .is_some_and(|c| text[c..s].find("-->").is_none());
        let next = text[i..].chars().next();
        if in_comment || !next.is_some_and(|c| c.is_whitespace() || c == '/' || c == '>') {
            continue;
        }
        let Some(gt) = text[i..].find('>') else {
            break;
        };
        out.push((s, i + gt + 1));
    }
    out
}

/// The `<tag … name="name" …>` element: (start of its start tag, end of the element).
fn find_element(text: &str, tag: &str, name: &str) -> Option<(usize, usize)> {
    let close = format!("</{tag}>");
    start_tags(text, 0, text.len(), tag)
        .into_iter()
        .find(|&(s, e)| has_attr(&text[s..e], "name", name))
        .map(|(s, e)| {
            let end = if text[..e].ends_with("/>") {
                e
            } else {
                text[e..].find(&close).map_or(text.len(), |k| e + k)
            };
            (s, end)
        })
}

/// The `nth` `<tag>` inside `text[from..to]`: (start of its start tag, end of the element or
/// of the scope).
fn find_child(text: &str, from: usize, to: usize, tag: &str, nth: usize) -> Option<(usize, usize)> {
    // Skip the scope's own start tag so `<inertial` is not found as its own child.
    let inner = text[from..to].find('>').map_or(from, |k| from + k + 1);
    let (s, e) = *start_tags(text, inner, to, tag).get(nth)?;
    let close = format!("</{tag}>");
    let end = if text[..e].ends_with("/>") {
        e
    } else {
        text[e..to].find(&close).map_or(to, |k| e + k)
    };
    Some((s, end))
}

/// Whether a start tag has `attr="value"` (or single quotes).
fn has_attr(start_tag: &str, attr: &str, value: &str) -> bool {
    ['"', '\''].iter().any(|q| {
        let pat = format!("{attr}={q}{value}{q}");
        start_tag.match_indices(&pat).any(|(k, _)| {
            start_tag[..k]
                .chars()
                .next_back()
                .is_some_and(char::is_whitespace)
        })
    })
}

#[cfg(test)]
mod tests {
    //! Bad hand files: every error names the file, the line and column, the element and the
    //! value (before, the URDF ones had no location and some, e.g. a NaN joint origin, were not
    //! caught at load at all; the tendon file ignored unknown fields).
    use super::*;
    use crate::hand::HandModel;
    use crate::hand::model::{GRASPBENCH_HAND_TENDONS, GRASPBENCH_HAND_URDF};

    /// Writes the two files, loads them, returns the error chain.
    fn load_err(tag: &str, urdf: &[u8], tendons: &[u8]) -> (String, String, String) {
        let dir = std::env::temp_dir().join(format!("gb_hand_files_{}_{tag}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let (u, t) = (dir.join("hand.urdf"), dir.join("hand.tendons.ron"));
        std::fs::write(&u, urdf).expect("write urdf");
        std::fs::write(&t, tendons).expect("write tendons");
        let e = HandModel::load(&u, &t).expect_err("bad file must be rejected");
        let msg = crate::cli::error_chain(&e);
        std::fs::remove_dir_all(&dir).ok();
        (msg, u.display().to_string(), t.display().to_string())
    }

    /// The URDF with `from` replaced by `to`, and the 1-based line of the replacement.
    fn urdf_with(from: &str, to: &str) -> (String, usize) {
        let k = GRASPBENCH_HAND_URDF
            .find(from)
            .expect("fixture text in the URDF");
        let line = GRASPBENCH_HAND_URDF[..k].matches('\n').count() + 1;
        (GRASPBENCH_HAND_URDF.replacen(from, to, 1), line)
    }

    #[test]
    fn bad_urdf_values_name_file_line_element_and_value() {
        let joint0 =
            r#"<origin xyz="0.0303108891324554 -0.0175 0.01" rpy="0 0 2.61799387799149"/>"#;
        let cases = [
            (
                joint0,
                r#"<origin xyz="NaN -0.0175 0.01" rpy="0 0 2.61799387799149"/>"#,
                [
                    "joint `finger0_abd`",
                    "<origin>",
                    "xyz = [NaN, -0.0175, 0.01]",
                ],
            ),
            (
                r#"<mass value="0.3"/>"#,
                r#"<mass value="-0.3"/>"#,
                ["link `palm`", "<mass>", "-0.3 kg"],
            ),
            (
                r#"<inertia ixx="0.000236875" ixy="0""#,
                r#"<inertia ixx="NaN" ixy="0""#,
                ["link `palm`", "<inertia>", "NaN"],
            ),
            (
                r#"<inertia ixx="0.000236875" ixy="0""#,
                r#"<inertia ixx="0.000236875" ixy="0.01""#,
                ["link `palm`", "<inertia>", "principal moments"],
            ),
            (
                r#"<limit lower="-0.6" upper="0.6""#,
                r#"<limit lower="0.6" upper="-0.6""#,
                [
                    "joint `finger0_abd`",
                    "lower 0.6, upper -0.6",
                    "lower < upper",
                ],
            ),
            (
                r#"<limit lower="-0.6" upper="0.6""#,
                r#"<limit lower="-0.6" upper="NaN""#,
                ["joint `finger0_abd`", "upper NaN", "2π"],
            ),
            (
                r#"<axis xyz="1 0 0"/>"#,
                r#"<axis xyz="0 0 0"/>"#,
                ["joint `finger0_abd`", "<axis> xyz = [0, 0, 0]", "non-zero"],
            ),
            (
                r#"<child link="finger0_proximal"/>"#,
                r#"<child link="finger0_proximl"/>"#,
                ["joint `finger0_abd`", "finger0_proximl", "names no link"],
            ),
            (
                r#"<geometry><cylinder radius="0.055" length="0.02"/></geometry>"#,
                r#"<geometry><cylinder radius="0.055" length="1e308"/></geometry>"#,
                ["link `palm` collision 0", "length = 1e308", "(0, 10] m"],
            ),
        ];
        for (from, to, wanted) in cases {
            let (urdf, line) = urdf_with(from, to);
            let (msg, path, _) =
                load_err("urdf", urdf.as_bytes(), GRASPBENCH_HAND_TENDONS.as_bytes());
            let at = format!("{path}:{line}:");
            assert!(
                msg.starts_with(&at),
                "`{to}`: expected `{at}` first in: {msg}"
            );
            for w in wanted {
                assert!(msg.contains(w), "`{to}`: expected `{w}` in: {msg}");
            }
            assert!(msg.len() < 400, "message too long: {msg}");
        }
    }

    #[test]
    fn bad_tendon_files_name_file_line_field_and_value() {
        let cases = [
            // a misspelt field was ignored (the tendon ran with its default) before
            (
                "pulley_radii_m: [0.0, -0.008, -0.004]",
                "pulley_radii_m: [0.0, -0.008, -0.004], flex1: 0.01",
                vec!["flex1", "pulley_radii_m"],
            ),
            (
                "t_min_n: 2.0",
                "t_min_n: NaN",
                vec!["t_min_n = NaN", "[0, 1e5) N"],
            ),
            (
                "(name: \"flexor_neg\", pulley_radii_m: [-0.006, 0.008, 0.006])",
                "(name: \"flexor_neg\", pulley_radii_m: [-0.006, 1e300, 0.006])",
                vec!["tendons[1].pulley_radii_m[1] = 1e300", "0.1 m"],
            ),
            (
                "t_max_n: 100.0",
                "t_max_n: 100.0,,",
                vec!["tendon routing parse error"],
            ),
        ];
        for (from, to, wanted) in cases {
            let k = GRASPBENCH_HAND_TENDONS.find(from).expect("fixture text");
            let line = GRASPBENCH_HAND_TENDONS[..k].matches('\n').count() + 1;
            let text = GRASPBENCH_HAND_TENDONS.replacen(from, to, 1);
            let (msg, _, path) = load_err("ron", GRASPBENCH_HAND_URDF.as_bytes(), text.as_bytes());
            let at = format!("{path}:{line}:");
            assert!(
                msg.starts_with(&at),
                "`{to}`: expected `{at}` first in: {msg}"
            );
            for w in wanted {
                assert!(msg.contains(w), "`{to}`: expected `{w}` in: {msg}");
            }
        }
    }

    #[test]
    fn urdf_parse_errors_are_located() {
        for (from, to, wanted) in [
            (
                r#"<axis xyz="0 1 0"/>"#,
                r#"<axis xyz="0 1 zz"/>"#,
                r#"xyz="0 1 zz" must be 3 numbers"#,
            ),
            (
                r#"<mass value="0.3"/>"#,
                r#"<mass value="heavy"/>"#,
                "value=\"heavy\" must be 1 number",
            ),
            ("</joint>", "</joit>", "`</joit>` closes `<joint>` of "),
        ] {
            let (urdf, line) = urdf_with(from, to);
            let (msg, path, _) =
                load_err("parse", urdf.as_bytes(), GRASPBENCH_HAND_TENDONS.as_bytes());
            let at = format!("{path}:{line}:");
            assert!(
                msg.starts_with(&at),
                "`{to}`: expected `{at}` first in: {msg}"
            );
            assert!(
                msg.contains(wanted),
                "`{to}`: expected `{wanted}` in: {msg}"
            );
        }
    }

    #[test]
    fn a_file_that_is_not_utf8_names_the_line_and_byte() {
        let mut bytes = GRASPBENCH_HAND_URDF.as_bytes().to_vec();
        let k = GRASPBENCH_HAND_URDF.find("<robot").expect("robot tag");
        bytes[k + 1] = 0xff;
        let (msg, path, _) = load_err("utf8", &bytes, GRASPBENCH_HAND_TENDONS.as_bytes());
        assert!(msg.starts_with(&format!("{path}:3:2: not UTF-8")), "{msg}");
        assert!(msg.contains("0xff"), "{msg}");
    }

    #[test]
    fn elements_are_found_by_name_outside_comments() {
        let xml = "<robot>\n<!-- <joint name=\"j\"> -->\n  <joint name=\"j\" type=\"revolute\">\n    <parent link=\"a\"/>\n    <limit lower=\"0\"/>\n  </joint>\n</robot>";
        let (s, e) = find_element(xml, "joint", "j").expect("found");
        assert_eq!(line_col(xml, s), (3, 3));
        let (l, _) = find_child(xml, s, e, "limit", 0).expect("limit");
        assert_eq!(line_col(xml, l), (5, 5));
        assert!(find_child(xml, s, e, "axis", 0).is_none());
        assert!(find_element(xml, "link", "j").is_none());
    }
}
