//! Integration tests, linked as one binary: every shipped scenario end to end (quick
//! protocols), the eigenvalue regression against `tests/golden/`, and the report schema
//! against `docs/report.schema.json`.

mod auto_grasp;
mod input_files;
mod meshes;
mod realization;
mod report_schema;
mod scenarios;
mod sweeps;
mod valid_inputs;
