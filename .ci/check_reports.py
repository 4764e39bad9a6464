#!/usr/bin/env python3
"""Validate report.json files against docs/report.schema.json (JSON Schema draft 2020-12).

The schema is generated from the Rust report types (tests/integration/report_schema.rs keeps
the committed file current); this checks, with an implementation nobody here wrote
(Python `jsonschema`), that what the program actually wrote matches it.

Usage (from anywhere):
    python3 .ci/check_reports.py DIR_OR_FILE...
Every `report.json` under each directory is checked; at least one must be found.
Exit status 0 when all are valid, 1 otherwise (every error is printed with its JSON path).
"""
import json
import pathlib
import sys

import jsonschema

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main(args: list[str]) -> int:
    if not args:
        print(__doc__, file=sys.stderr)
        return 2
    schema = json.loads((ROOT / "docs/report.schema.json").read_text())
    cls = jsonschema.validators.validator_for(schema)
    if cls is not jsonschema.Draft202012Validator:
        print(f"docs/report.schema.json: expected draft 2020-12, got {cls.__name__}")
        return 1
    cls.check_schema(schema)
    validator = cls(schema)
    reports = []
    for a in args:
        p = pathlib.Path(a)
        reports += sorted(p.rglob("report.json")) if p.is_dir() else [p]
    if not reports:
        print(f"no report.json under {' '.join(args)}")
        return 1
    bad = 0
    for r in reports:
        # serde_json writes a non-finite float as null; Python would accept NaN tokens, which
        # the program never writes: refuse them so they cannot pass as numbers.
        def no_constants(c):
            raise ValueError(f"{r}: non-JSON constant {c}")

        report = json.loads(r.read_text(), parse_constant=no_constants)
        errors = sorted(validator.iter_errors(report), key=lambda e: list(e.absolute_path))
        for e in errors:
            path = "".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in e.absolute_path)
            print(f"{r}: report{path}: {e.message}")
        bad += bool(errors)
    print(f"report.json: {len(reports) - bad} of {len(reports)} valid against docs/report.schema.json")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
