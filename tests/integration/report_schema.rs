//! The `report.json` format as a JSON Schema (draft 2020-12) generated from the Rust types in
//! `graspbench::report`, committed as `docs/report.schema.json` (described in `docs/report.md`).
//!
//! A mismatch means a report type changed (a field added, renamed, retyped or re-documented):
//! review the diff, update `docs/report.md`, then regenerate with
//! `UPDATE_GOLDEN=1 cargo test --release --test integration report_schema`.
//! CI validates every `report.json` it produces against the committed file
//! (`.ci/check_reports.py`, Python `jsonschema`).

use graspbench::harness::{RunOptions, run_scenario};
use graspbench::report::Report;
use graspbench::scenario::Scenario;
use schemars::Schema;
use schemars::generate::SchemaSettings;
use schemars::transform::transform_subschemas;
use serde_json::Value;
use std::path::PathBuf;

fn schema_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/report.schema.json")
}

/// Every object schema with `properties` admits no other property: the schema describes a
/// report completely, so a field the program writes but the schema lacks is an error.
fn close_objects(schema: &mut Schema) {
    if let Some(obj) = schema.as_object_mut()
        && obj.contains_key("properties")
    {
        obj.entry("additionalProperties")
            .or_insert(Value::Bool(false));
    }
    transform_subschemas(&mut close_objects, schema);
}

/// The schema of what the program *writes* (schemars' serialize contract): every field is
/// required, including the `Option`s (written as `null`) and the `#[serde(default)]` ones.
fn generated() -> String {
    let mut schema = SchemaSettings::draft2020_12()
        .for_serialize()
        .into_generator()
        .into_root_schema_for::<Report>();
    close_objects(&mut schema);
    serde_json::to_string_pretty(&schema).expect("a schema serializes") + "\n"
}

#[test]
fn report_schema_is_committed_and_current() {
    let now = generated();
    let path = schema_path();
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &now).expect("write docs/report.schema.json");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with UPDATE_GOLDEN=1 to create it)",
            path.display()
        )
    });
    assert!(
        committed == now,
        "{} is not the schema of graspbench::report::Report: review the change, update \
         docs/report.md, and regenerate with UPDATE_GOLDEN=1 cargo test --release --test \
         integration report_schema",
        path.display()
    );
}

/// The node behind a `$ref`, or the node itself.
fn resolve<'a>(root: &'a Value, node: &'a Value) -> &'a Value {
    match node.get("$ref").and_then(Value::as_str) {
        Some(r) => root
            .pointer(r.trim_start_matches('#'))
            .unwrap_or_else(|| panic!("dangling $ref {r}")),
        None => node,
    }
}

fn is_type(v: &Value, t: &str) -> bool {
    match t {
        "null" => v.is_null(),
        "boolean" => v.is_boolean(),
        "object" => v.is_object(),
        "array" => v.is_array(),
        "number" => v.is_number(),
        "integer" => v.is_u64() || v.is_i64(),
        "string" => v.is_string(),
        _ => panic!("type {t} not handled by this check"),
    }
}

/// A check of `v` against the subset of JSON Schema that schemars writes for the report types
/// (`$ref`, `anyOf`/`oneOf`, `enum`, `const`, `type`, `minimum`, `properties`/`required`/
/// `additionalProperties`, `items`/`minItems`/`maxItems`). Not a validator: CI runs Python
/// `jsonschema` on every report it produces; this catches a mismatch in `cargo test`.
fn check(root: &Value, node: &Value, v: &Value, at: &str) -> Result<(), String> {
    let node = resolve(root, node);
    for key in node.as_object().map(|o| o.keys()).into_iter().flatten() {
        let known = [
            "$ref",
            "$schema",
            "$defs",
            "title",
            "description",
            "default",
            "format",
            "anyOf",
            "oneOf",
            "enum",
            "const",
            "type",
            "minimum",
            "properties",
            "required",
            "additionalProperties",
            "items",
            "minItems",
            "maxItems",
        ];
        assert!(
            known.contains(&key.as_str()),
            "{at}: keyword {key} not handled by this check"
        );
    }
    for alts in ["anyOf", "oneOf"] {
        if let Some(a) = node.get(alts).and_then(Value::as_array) {
            let ok = a.iter().filter(|s| check(root, s, v, at).is_ok()).count();
            if ok == 0 || (alts == "oneOf" && ok > 1) {
                return Err(format!("{at}: {ok} of the {alts} alternatives match {v}"));
            }
        }
    }
    if let Some(e) = node.get("enum").and_then(Value::as_array)
        && !e.contains(v)
    {
        return Err(format!("{at}: {v} not in {e:?}"));
    }
    if let Some(c) = node.get("const")
        && c != v
    {
        return Err(format!("{at}: {v} is not {c}"));
    }
    if let Some(t) = node.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => panic!("{at}: type {t}"),
        };
        if !types.iter().any(|t| is_type(v, t)) {
            return Err(format!("{at}: {v} is not of type {t}"));
        }
    }
    if let (Some(m), Some(x)) = (node.get("minimum").and_then(Value::as_f64), v.as_f64())
        && x < m
    {
        return Err(format!("{at}: {x} < {m}"));
    }
    if let Some(obj) = v.as_object() {
        let props = node.get("properties").and_then(Value::as_object);
        for r in node
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let r = r.as_str().expect("a name");
            if !obj.contains_key(r) {
                return Err(format!("{at}: missing {r}"));
            }
        }
        for (k, x) in obj {
            match props.and_then(|p| p.get(k)) {
                Some(s) => check(root, s, x, &format!("{at}.{k}"))?,
                None if node.get("additionalProperties") == Some(&Value::Bool(false)) => {
                    return Err(format!("{at}: unexpected field {k}"));
                }
                None => {}
            }
        }
    }
    if let Some(a) = v.as_array() {
        let n = a.len() as u64;
        if node
            .get("minItems")
            .and_then(Value::as_u64)
            .is_some_and(|m| n < m)
            || node
                .get("maxItems")
                .and_then(Value::as_u64)
                .is_some_and(|m| n > m)
        {
            return Err(format!("{at}: {n} items"));
        }
        if let Some(items) = node.get("items") {
            for (i, x) in a.iter().enumerate() {
                check(root, items, x, &format!("{at}[{i}]"))?;
            }
        }
    }
    Ok(())
}

/// The schema is strict where it matters: the top level and every report struct require all
/// their fields (serialize contract) and admit no others, and `Option` fields admit `null`.
#[test]
fn report_schema_requires_every_field() {
    let schema: Value = serde_json::from_str(&generated()).expect("JSON");
    assert_eq!(
        schema["$schema"], "https://json-schema.org/draft/2020-12/schema",
        "draft 2020-12"
    );
    let defs = schema["$defs"].as_object().expect("$defs");
    let nodes =
        std::iter::once(("Report", &schema)).chain(defs.iter().map(|(k, v)| (k.as_str(), v)));
    for (name, node) in nodes {
        let Some(props) = node.get("properties").and_then(Value::as_object) else {
            continue;
        };
        let mut names: Vec<&str> = props.keys().map(String::as_str).collect();
        let mut required: Vec<&str> = node["required"]
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        names.sort_unstable();
        required.sort_unstable();
        assert_eq!(names, required, "{name}: every written field is required");
        assert_eq!(
            node["additionalProperties"],
            Value::Bool(false),
            "{name}: closed"
        );
    }
    let measured = &schema["properties"]["measured"];
    assert!(
        check(&schema, measured, &Value::Null, "measured").is_ok(),
        "{measured}"
    );
    assert!(check(&schema, measured, &serde_json::json!(1.0), "measured").is_err());
}

/// Real reports fit the schema: every shipped scenario, synthesis only (`--no-sim`, a few ms
/// each; the simulated reports are checked in CI), written as the CLI writes them.
#[test]
fn report_schema_accepts_the_reports_of_every_scenario() {
    let schema: Value = serde_json::from_str(&generated()).expect("JSON");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("scenarios/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "ron") {
            continue;
        }
        let scn = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let opts = RunOptions {
            quick: true,
            no_sim: true,
            seed: 0,
            region_samples: 0,
        };
        let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{e}"));
        let text = serde_json::to_string_pretty(&report).expect("report serializes");
        let v: Value = serde_json::from_str(&text).expect("JSON");
        if let Err(e) = check(&schema, &schema, &v, "report") {
            panic!("{}: {e}", path.display());
        }
        n += 1;
    }
    assert!(n >= 5, "{n} scenarios");
}
