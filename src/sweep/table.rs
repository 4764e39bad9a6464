//! The sweep's table: one row per point and grasp, written as Parquet (`results.parquet`) and
//! CSV (`results.csv`) from the same Arrow record batches, in point order, a batch at a time.
//!
//! Columns (docs/sweeps.md has the full list): `point`, `seed`, one per axis (named by its
//! path; numbers as `Float64`, other values by their label), then the grasp's verdicts and
//! figures, then `steps` and `wall_s`. Every column but `wall_s` is deterministic: the same
//! point gives the same values whatever the thread count, order or sharding.

use super::SweepError;
use crate::harness::RunError;
use crate::report::{GraspReport, Report};
use arrow::array::{ArrayRef, BooleanBuilder, Float64Builder, StringBuilder, UInt64Builder};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per record batch (and Parquet row group, at most).
pub const BATCH_ROWS: usize = 1024;

/// What became of a point's grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// It ran and met every pass criterion of the scenario.
    Pass,
    /// It ran and missed a criterion (the reason is the first failure): an answer.
    Fail,
    /// The point's scenario or run input is invalid (e.g. an unreachable grasp point).
    Invalid,
    /// The run stopped with an error (synthesis, model, simulator).
    Error,
    /// The run panicked (a bug: the reason has the message and location).
    Panic,
}

impl Status {
    /// Its name in the table.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Invalid => "invalid",
            Status::Error => "error",
            Status::Panic => "panic",
        }
    }
}

/// One row: a point's grasp (or the point, when it produced no grasp report).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Point index.
    pub point: u64,
    /// Its seed.
    pub seed: u64,
    /// Per axis, the value's label.
    pub values: Vec<String>,
    /// Per axis, the value as a number, when it is one.
    pub numbers: Vec<Option<f64>>,
    /// The grasp's label (`None`: the point failed before any grasp).
    pub grasp: Option<String>,
    /// Outcome.
    pub status: Status,
    /// Why it is not `pass`: the first failure, the error or the panic.
    pub reason: Option<String>,
    /// Exact-cone force closure at the planned points.
    pub force_closure: Option<bool>,
    /// Closure margin.
    pub margin: Option<f64>,
    /// Ferrari–Canny ε.
    pub epsilon: Option<f64>,
    /// Smallest normalized eigenvalue of Nguyen's K̃ (thesis Eq. 3.9–3.11), N/m.
    pub lambda_min_thesis: Option<f64>,
    /// Smallest eigenvalue of the full model's K̃ (the hand as simulated), N/m.
    pub lambda_min_model: Option<f64>,
    /// Smallest measured eigenvalue of K̃, N/m.
    pub lambda_min_measured: Option<f64>,
    /// Worst relative eigenvalue error, measured vs the full model.
    pub eigen_max_rel_err: Option<f64>,
    /// Worst relative eigenvalue error, measured vs Nguyen's model.
    pub thesis_max_rel_err: Option<f64>,
    /// Worst relative eigenvalue error, measured vs the target.
    pub target_max_rel_err: Option<f64>,
    /// Analytic prediction: Nguyen's K̃ positive definite (thesis Thm 3.2).
    pub predicted_stable: Option<bool>,
    /// The full model's K̃ positive definite.
    pub model_stable: Option<bool>,
    /// The simulated execution ran to its end (the object was not lost).
    pub held: Option<bool>,
    /// Every stability release returned, or stayed near the hold pose without coming to rest
    /// (the harness' rule); `None` without the protocol.
    pub returned: Option<bool>,
    /// Measured stability: held, and every release returned, or (without releases) the
    /// measured K̃ positive definite.
    pub measured_stable: Option<bool>,
    /// Predicted slip onset (the first slip ramp), N.
    pub slip_onset_predicted_n: Option<f64>,
    /// Measured slip onset, N.
    pub slip_onset_measured_n: Option<f64>,
    /// Spectral radius of the sampled stiffness loop at the point's servo rate (below 1:
    /// stable; `harness::sampled`).
    #[serde(default)]
    pub servo_spectral_radius: Option<f64>,
    /// The factor on the joint stiffness at which the sampled loop at this rate stops being
    /// stable.
    #[serde(default)]
    pub servo_stiffness_limit: Option<f64>,
    /// The servo-limit protocol's predicted factor on the joint stiffness.
    #[serde(default)]
    pub servo_limit_predicted: Option<f64>,
    /// Its measured factor.
    #[serde(default)]
    pub servo_limit_measured: Option<f64>,
    /// Physics steps of the point.
    pub steps: u64,
    /// Wall-clock time of the point, s (the one column that is not deterministic).
    pub wall_s: f64,
}

/// The point-level fields of a row.
#[derive(Debug, Clone)]
pub struct PointInfo {
    /// Point index.
    pub point: u64,
    /// Seed.
    pub seed: u64,
    /// Axis value labels.
    pub values: Vec<String>,
    /// Axis values as numbers.
    pub numbers: Vec<Option<f64>>,
    /// Wall time, s.
    pub wall_s: f64,
}

impl Row {
    /// A row without grasp data.
    pub fn point_only(p: &PointInfo, status: Status, reason: String) -> Row {
        Row {
            point: p.point,
            seed: p.seed,
            values: p.values.clone(),
            numbers: p.numbers.clone(),
            grasp: None,
            status,
            reason: Some(reason),
            force_closure: None,
            margin: None,
            epsilon: None,
            lambda_min_thesis: None,
            lambda_min_model: None,
            lambda_min_measured: None,
            eigen_max_rel_err: None,
            thesis_max_rel_err: None,
            target_max_rel_err: None,
            predicted_stable: None,
            model_stable: None,
            held: None,
            returned: None,
            measured_stable: None,
            slip_onset_predicted_n: None,
            slip_onset_measured_n: None,
            servo_spectral_radius: None,
            servo_stiffness_limit: None,
            servo_limit_predicted: None,
            servo_limit_measured: None,
            steps: 0,
            wall_s: p.wall_s,
        }
    }

    /// The rows of a run's report: one per grasp report.
    pub fn from_report(p: &PointInfo, r: &Report, simulated: bool) -> Vec<Row> {
        r.grasps
            .iter()
            .map(|g| Row::from_grasp(p, g, r.timing.steps, simulated))
            .collect()
    }

    /// The rows of a run that stopped with an error.
    pub fn from_error(p: &PointInfo, e: &RunError) -> Vec<Row> {
        let status = match e {
            RunError::Input { .. } | RunError::Hand(_) | RunError::Geometry(_) => Status::Invalid,
            _ => Status::Error,
        };
        vec![Row::point_only(p, status, crate::cli::error_chain(e))]
    }

    fn from_grasp(p: &PointInfo, g: &GraspReport, steps: u64, simulated: bool) -> Row {
        let min = |v: &[f64]| v.first().copied();
        let lambda_min_thesis = min(&g.predicted.thesis_eigenvalues);
        let measured = g.measured.as_ref();
        let lambda_min_measured = measured.and_then(|m| min(&m.eigenvalues));
        let lambda_min_model = if measured.is_some() || g.execution_failure.is_some() {
            min(&g.predicted.eigenvalues)
        } else {
            None
        };
        // Executed: something was measured, or the execution stopped.
        let executed = measured.is_some()
            || g.stability.is_some()
            || !g.slip.is_empty()
            || g.execution_failure.is_some();
        let held = (simulated && executed).then_some(g.execution_failure.is_none());
        let sliding = g.contacts.iter().all(|c| c.model == "frictionless");
        let returned = g
            .stability
            .as_ref()
            .filter(|s| !s.axes.is_empty())
            .map(|s| {
                s.axes
                    .iter()
                    .all(|a| crate::harness::release_held(a, sliding))
            });
        let measured_stable = match (held, returned, lambda_min_measured) {
            (Some(false), ..) => Some(false),
            (Some(true), Some(r), _) => Some(r),
            (Some(true), None, Some(l)) => Some(l > 0.0),
            _ => None,
        };
        let slip = g.slip.first();
        let servo = g.predicted.servo.as_ref();
        let comparison = g.comparison.as_ref();
        let closure = g.force_closure.verdict.as_str();
        Row {
            point: p.point,
            seed: p.seed,
            values: p.values.clone(),
            numbers: p.numbers.clone(),
            grasp: Some(g.label.clone()),
            status: if g.failures.is_empty() {
                Status::Pass
            } else {
                Status::Fail
            },
            reason: g.failures.first().cloned(),
            force_closure: match closure {
                "force_closure" => Some(true),
                "not_closure" => Some(false),
                _ => None,
            },
            margin: g.force_closure.margin,
            epsilon: g.force_closure.epsilon,
            lambda_min_thesis,
            lambda_min_model,
            lambda_min_measured,
            eigen_max_rel_err: comparison.map(|c| c.max_rel_err),
            thesis_max_rel_err: comparison
                .and_then(|c| c.thesis_rel_err.iter().copied().reduce(f64::max)),
            target_max_rel_err: comparison
                .map(|c| c.max_target_rel_err)
                .filter(|_| comparison.is_some_and(|c| !c.target_rel_err.is_empty())),
            predicted_stable: lambda_min_thesis.map(|l| l > 0.0),
            model_stable: lambda_min_model.map(|l| l > 0.0),
            held,
            returned,
            measured_stable,
            slip_onset_predicted_n: slip.and_then(|s| s.predicted_onset_n),
            slip_onset_measured_n: slip.and_then(|s| s.measured_onset_n),
            servo_spectral_radius: servo.map(|s| s.spectral_radius),
            servo_stiffness_limit: servo.and_then(|s| s.stiffness_limit),
            servo_limit_predicted: g.servo_limit.as_ref().and_then(|s| s.predicted_limit),
            servo_limit_measured: g.servo_limit.as_ref().and_then(|s| s.measured_limit),
            steps,
            wall_s: p.wall_s,
        }
    }
}

/// An axis as the table sees it: its column name and whether it is numeric.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Column {
    /// The axis path.
    pub path: String,
    /// Numbers (`Float64`) or labels (`Utf8`).
    pub numeric: bool,
}

/// The table's Arrow schema for these axis columns.
pub fn schema(axes: &[Column]) -> Schema {
    let f = |name: &str, t: DataType, nullable: bool| Field::new(name, t, nullable);
    let mut fields = vec![
        f("point", DataType::UInt64, false),
        f("seed", DataType::UInt64, false),
    ];
    for a in axes {
        let t = if a.numeric {
            DataType::Float64
        } else {
            DataType::Utf8
        };
        fields.push(f(&a.path, t, false));
    }
    fields.extend([
        f("grasp", DataType::Utf8, true),
        f("status", DataType::Utf8, false),
        f("reason", DataType::Utf8, true),
        f("force_closure", DataType::Boolean, true),
        f("margin", DataType::Float64, true),
        f("epsilon", DataType::Float64, true),
        f("lambda_min_thesis", DataType::Float64, true),
        f("lambda_min_model", DataType::Float64, true),
        f("lambda_min_measured", DataType::Float64, true),
        f("eigen_max_rel_err", DataType::Float64, true),
        f("thesis_max_rel_err", DataType::Float64, true),
        f("target_max_rel_err", DataType::Float64, true),
        f("predicted_stable", DataType::Boolean, true),
        f("model_stable", DataType::Boolean, true),
        f("held", DataType::Boolean, true),
        f("returned", DataType::Boolean, true),
        f("measured_stable", DataType::Boolean, true),
        f("slip_onset_predicted_n", DataType::Float64, true),
        f("slip_onset_measured_n", DataType::Float64, true),
        f("servo_spectral_radius", DataType::Float64, true),
        f("servo_stiffness_limit", DataType::Float64, true),
        f("servo_limit_predicted", DataType::Float64, true),
        f("servo_limit_measured", DataType::Float64, true),
        f("steps", DataType::UInt64, false),
        f("wall_s", DataType::Float64, false),
    ]);
    Schema::new(fields)
}

/// One record batch of rows.
pub fn batch(schema: &Arc<Schema>, axes: &[Column], rows: &[Row]) -> RecordBatch {
    let u64s = |f: &dyn Fn(&Row) -> u64| -> ArrayRef {
        let mut b = UInt64Builder::with_capacity(rows.len());
        rows.iter().for_each(|r| b.append_value(f(r)));
        Arc::new(b.finish())
    };
    let f64s = |f: &dyn Fn(&Row) -> Option<f64>| -> ArrayRef {
        let mut b = Float64Builder::with_capacity(rows.len());
        rows.iter().for_each(|r| b.append_option(f(r)));
        Arc::new(b.finish())
    };
    let bools = |f: &dyn Fn(&Row) -> Option<bool>| -> ArrayRef {
        let mut b = BooleanBuilder::with_capacity(rows.len());
        rows.iter().for_each(|r| b.append_option(f(r)));
        Arc::new(b.finish())
    };
    let strs = |f: &dyn Fn(&Row) -> Option<&str>| -> ArrayRef {
        let mut b = StringBuilder::new();
        rows.iter().for_each(|r| b.append_option(f(r)));
        Arc::new(b.finish())
    };
    let mut cols: Vec<ArrayRef> = vec![u64s(&|r| r.point), u64s(&|r| r.seed)];
    for (i, a) in axes.iter().enumerate() {
        cols.push(if a.numeric {
            f64s(&|r| r.numbers.get(i).copied().flatten())
        } else {
            strs(&|r| r.values.get(i).map(String::as_str))
        });
    }
    cols.extend([
        strs(&|r| r.grasp.as_deref()),
        strs(&|r| Some(r.status.as_str())),
        strs(&|r| r.reason.as_deref()),
        bools(&|r| r.force_closure),
        f64s(&|r| r.margin),
        f64s(&|r| r.epsilon),
        f64s(&|r| r.lambda_min_thesis),
        f64s(&|r| r.lambda_min_model),
        f64s(&|r| r.lambda_min_measured),
        f64s(&|r| r.eigen_max_rel_err),
        f64s(&|r| r.thesis_max_rel_err),
        f64s(&|r| r.target_max_rel_err),
        bools(&|r| r.predicted_stable),
        bools(&|r| r.model_stable),
        bools(&|r| r.held),
        bools(&|r| r.returned),
        bools(&|r| r.measured_stable),
        f64s(&|r| r.slip_onset_predicted_n),
        f64s(&|r| r.slip_onset_measured_n),
        f64s(&|r| r.servo_spectral_radius),
        f64s(&|r| r.servo_stiffness_limit),
        f64s(&|r| r.servo_limit_predicted),
        f64s(&|r| r.servo_limit_measured),
        u64s(&|r| r.steps),
        f64s(&|r| Some(r.wall_s)),
    ]);
    RecordBatch::try_new(schema.clone(), cols).expect("columns match the schema")
}

/// The table files of a sweep's output folder.
#[derive(Debug, Clone)]
pub struct TableFiles {
    /// `results.parquet`.
    pub parquet: PathBuf,
    /// `results.csv`.
    pub csv: PathBuf,
    /// Rows written.
    pub rows: u64,
}

/// Writes `results.parquet` and `results.csv` into `dir` from rows in table order, a batch
/// at a time (the rows are not held).
pub fn write(
    dir: &Path,
    axes: &[Column],
    rows: impl Iterator<Item = Result<Row, SweepError>>,
    mut each: impl FnMut(&Row),
) -> Result<TableFiles, SweepError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |e: std::io::Error| SweepError::Io { path, source: e }
    };
    let pq_path = dir.join("results.parquet");
    let csv_path = dir.join("results.csv");
    let schema = Arc::new(schema(axes));
    let pq_file = std::fs::File::create(&pq_path).map_err(io(&pq_path))?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .set_max_row_group_row_count(Some(BATCH_ROWS * 64))
        .build();
    let parquet_err = |e: parquet::errors::ParquetError| SweepError::Io {
        path: pq_path.clone(),
        source: std::io::Error::other(e),
    };
    let mut pq = parquet::arrow::ArrowWriter::try_new(pq_file, schema.clone(), Some(props))
        .map_err(parquet_err)?;
    let csv_file =
        std::io::BufWriter::new(std::fs::File::create(&csv_path).map_err(io(&csv_path))?);
    let mut csv = arrow::csv::WriterBuilder::new()
        .with_header(true)
        .build(csv_file);
    let csv_err = |e: arrow::error::ArrowError| SweepError::Io {
        path: csv_path.clone(),
        source: std::io::Error::other(e),
    };
    let mut buf: Vec<Row> = Vec::with_capacity(BATCH_ROWS);
    let mut count = 0u64;
    let mut flush = |buf: &mut Vec<Row>| -> Result<(), SweepError> {
        if buf.is_empty() {
            return Ok(());
        }
        let b = batch(&schema, axes, buf);
        pq.write(&b).map_err(parquet_err)?;
        csv.write(&b).map_err(csv_err)?;
        buf.clear();
        Ok(())
    };
    for r in rows {
        let r = r?;
        each(&r);
        count += 1;
        buf.push(r);
        if buf.len() == BATCH_ROWS {
            flush(&mut buf)?;
        }
    }
    flush(&mut buf)?;
    if count == 0 {
        // An empty table still has its header.
        let b = RecordBatch::new_empty(schema.clone());
        csv.write(&b).map_err(csv_err)?;
    }
    pq.close().map_err(parquet_err)?;
    csv.into_inner()
        .into_inner()
        .map_err(|e| e.into_error())
        .map_err(io(&csv_path))?;
    Ok(TableFiles {
        parquet: pq_path,
        csv: csv_path,
        rows: count,
    })
}
