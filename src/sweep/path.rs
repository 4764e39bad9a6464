//! Field paths (`grasps[0].springs.k_normal`) into a scenario's value tree.
//!
//! The tree is the scenario file serialized by serde (`serde_json::Value`), so every field is
//! present, defaults included. Enum values are externally tagged objects
//! (`{"PerContact": {"k_normal": …}}`); a path steps through the tag as the scenario's own
//! errors do (`springs.k_normal`, not `springs.PerContact.k_normal`).

use serde_json::Value;

/// One step of a path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Segment {
    /// A struct field.
    Key(String),
    /// A list element.
    Index(usize),
}

/// Parses `a.b[2].c` into segments. Keys are identifiers (`[A-Za-z_][A-Za-z0-9_]*`).
pub(super) fn parse(path: &str) -> Result<Vec<Segment>, String> {
    let mut out = Vec::new();
    if path.is_empty() {
        return Err("the path is empty".into());
    }
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let ident = key
            .chars()
            .enumerate()
            .all(|(i, c)| c == '_' || c.is_ascii_alphabetic() || (i > 0 && c.is_ascii_digit()));
        if key.is_empty() || !ident {
            return Err(format!(
                "`{part}` is not a field name (letters, digits and `_`, then optional `[index]`)"
            ));
        }
        out.push(Segment::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .filter(|_| rest.starts_with('['))
                .ok_or_else(|| format!("`{part}`: expected `[index]`"))?;
            let index: usize = rest[1..close]
                .parse()
                .map_err(|_| format!("`{part}`: `{}` is not an index", &rest[1..close]))?;
            out.push(Segment::Index(index));
            rest = &rest[close + 1..];
        }
    }
    Ok(out)
}

/// Whether `v` is an externally tagged enum value: an object with one key that names a
/// variant (starts with an upper-case letter).
fn variant(v: &mut Value) -> Option<&mut Value> {
    match v {
        Value::Object(m)
            if m.len() == 1 && m.keys().all(|k| k.starts_with(|c: char| c.is_uppercase())) =>
        {
            m.values_mut().next()
        }
        _ => None,
    }
}

/// The value at `path`, created when its last key is absent from an existing struct (an
/// optional field the file left out, e.g. `object.pose`; the scenario's validation rejects a
/// key that is not a field).
pub(super) fn slot<'a>(root: &'a mut Value, path: &[Segment]) -> Result<&'a mut Value, String> {
    let mut at = root;
    let mut walked = String::new();
    for (i, seg) in path.iter().enumerate() {
        let last = i + 1 == path.len();
        at = match seg {
            Segment::Key(k) => {
                if at.get(k.as_str()).is_none()
                    && variant(at).is_some_and(|v| v.get(k.as_str()).is_some() || last)
                {
                    at = variant(at).expect("checked");
                }
                let here = if walked.is_empty() {
                    "the scenario"
                } else {
                    walked.as_str()
                };
                let Value::Object(m) = at else {
                    return Err(format!("{here} has no fields, so no `{k}`"));
                };
                if !m.contains_key(k) && !last {
                    let mut keys: Vec<&str> = m.keys().map(String::as_str).collect();
                    keys.sort_unstable();
                    return Err(format!(
                        "{here} has no field `{k}` (it has {})",
                        keys.join(", ")
                    ));
                }
                if !walked.is_empty() {
                    walked.push('.');
                }
                walked.push_str(k);
                m.entry(k.clone()).or_insert(Value::Null)
            }
            Segment::Index(j) => {
                let Value::Array(a) = at else {
                    return Err(format!("{walked} is not a list, so no [{j}]"));
                };
                let len = a.len();
                walked.push_str(&format!("[{j}]"));
                a.get_mut(*j)
                    .ok_or_else(|| format!("{walked}: the list has {len} elements"))?
            }
        };
    }
    Ok(at)
}

/// Sets the value at `path` to `value`. A whole number replacing an integer keeps the integer
/// type (`Linspace` over `object.shape.sides`).
pub(super) fn set(root: &mut Value, path: &[Segment], value: &Value) -> Result<(), String> {
    let slot = slot(root, path)?;
    let v = match (&*slot, value.as_f64()) {
        (Value::Number(old), Some(x)) if (old.is_u64() || old.is_i64()) && x.fract() == 0.0 => {
            if x >= 0.0 && x < u64::MAX as f64 {
                Value::from(x as u64)
            } else if x < 0.0 && x > i64::MIN as f64 {
                Value::from(x as i64)
            } else {
                value.clone()
            }
        }
        _ => value.clone(),
    };
    *slot = v;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn parses_keys_and_indices() {
        assert_eq!(
            parse("grasps[0].springs.k_normal").unwrap(),
            vec![
                Segment::Key("grasps".into()),
                Segment::Index(0),
                Segment::Key("springs".into()),
                Segment::Key("k_normal".into()),
            ]
        );
        assert_eq!(
            parse("a[1][2]").unwrap(),
            vec![
                Segment::Key("a".into()),
                Segment::Index(1),
                Segment::Index(2)
            ]
        );
        for bad in ["", "a..b", "a[", "a[x]", "1a", "a]b", "a[1]x"] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn sets_through_lists_and_enum_tags() {
        let mut v = json!({
            "contact": {"mu": 0.5},
            "grasps": [{"springs": {"PerContact": {"k_normal": 100.0}}, "n": 3}],
        });
        set(&mut v, &parse("contact.mu").unwrap(), &json!(0.3)).unwrap();
        set(
            &mut v,
            &parse("grasps[0].springs.k_normal").unwrap(),
            &json!(50.0),
        )
        .unwrap();
        set(&mut v, &parse("grasps[0].n").unwrap(), &json!(4.0)).unwrap();
        assert_eq!(v["contact"]["mu"], json!(0.3));
        assert_eq!(
            v["grasps"][0]["springs"]["PerContact"]["k_normal"],
            json!(50.0)
        );
        assert!(v["grasps"][0]["n"].is_u64(), "an integer stays an integer");
        // A whole enum value replaces the tagged object.
        set(&mut v, &parse("grasps[0].springs").unwrap(), &json!("X")).unwrap();
        assert_eq!(v["grasps"][0]["springs"], json!("X"));
    }

    #[test]
    fn names_what_is_missing() {
        let mut v = json!({"contact": {"mu": 0.5}, "grasps": [{}]});
        let e = set(&mut v, &parse("contct.mu").unwrap(), &json!(1)).unwrap_err();
        assert!(
            e.contains("no field `contct`") && e.contains("contact"),
            "{e}"
        );
        let e = set(&mut v, &parse("grasps[3].x").unwrap(), &json!(1)).unwrap_err();
        assert!(e.contains("grasps[3]") && e.contains("1 elements"), "{e}");
        let e = set(&mut v, &parse("contact.mu.x").unwrap(), &json!(1)).unwrap_err();
        assert!(e.contains("contact.mu has no fields"), "{e}");
        // An absent last key is created (validation judges it).
        set(&mut v, &parse("contact.pose").unwrap(), &json!(1)).unwrap();
        assert_eq!(v["contact"]["pose"], json!(1));
    }
}
