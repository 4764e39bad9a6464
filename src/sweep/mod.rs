//! Sweeps: one base scenario run over many settings, in parallel, as one table.
//!
//! A sweep file (`sweeps/*.ron`, [`Sweep::load`]) names a base scenario and its axes: fields
//! addressed by the paths the scenario's own errors use (`contact.mu`,
//! `grasps[0].internal_force`, `control.servo_rate_hz`), each with listed, spaced or random
//! values, or a folder of meshes for `object.shape`. Its points are a grid (every combination,
//! the first axis slowest) or seeded random samples. Every point is validated before anything
//! runs ([`Sweep::validate_points`]).
//!
//! [`exec::run`] runs the points on all cores, each deterministic for its seed (a point's row
//! does not depend on the thread count or the order), journals every finished point
//! (`points.jsonl`, so a killed sweep resumes where it stopped), and writes the table
//! ([`table`]: Parquet and CSV, one row per point and grasp) and its summary ([`summary`]).
//! `--shard i/n` runs a deterministic partition; [`exec::merge`] combines shard outputs into
//! the table an unsharded run gives.

mod file;
mod path;

pub mod exec;
pub mod summary;
pub mod table;

use crate::scenario::{Scenario, ScenarioError};
use file::{SamplingFile, SweepFile, ValuesFile};
use path::Segment;
use rand::{Rng, SeedableRng};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Most points a sweep may have (each is validated before the sweep runs).
pub const MAX_POINTS: u64 = 1_000_000;
/// Most values one discrete axis may have.
pub const MAX_AXIS_VALUES: u64 = 100_000;

/// A sweep error: which file, field or point, and what.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// RON syntax or schema error in the sweep file.
    #[error("{path}:{line}:{col}: {message}")]
    Parse {
        /// The sweep file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// What serde/ron said.
        message: String,
    },
    /// A field of the sweep file that parses but cannot be used.
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The sweep file.
        path: PathBuf,
        /// The field (`axes[1].values`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The base scenario does not load.
    #[error("base scenario: {0}")]
    Base(#[source] ScenarioError),
    /// A point's scenario is invalid.
    #[error("{path}: point {index} ({values}): {message}")]
    Point {
        /// The sweep file.
        path: PathBuf,
        /// The point's index.
        index: u64,
        /// Its axis values, `path = value, …`.
        values: String,
        /// The field and what is wrong with it.
        message: String,
    },
    /// An output folder holds something else than this sweep's journal.
    #[error("{path}: {message}")]
    Journal {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// How points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// Every combination of the axes' values, the first axis slowest.
    Grid,
    /// `samples` points, every axis drawn independently.
    Random {
        /// Number of points.
        samples: u64,
    },
}

/// One value of an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisValue {
    /// How the table shows it (`0.3`, `"Nguyen"` as `Nguyen`, a mesh by its file name).
    pub label: String,
    /// The value as a number, when it is one.
    pub number: Option<f64>,
    /// What is written into the scenario.
    value: Value,
}

impl AxisValue {
    fn number(x: f64) -> Self {
        Self {
            label: num_label(x),
            number: Some(x),
            value: Value::from(x),
        }
    }
}

/// The shortest text that reads back as `x` (`0.3`, `1000`, `2.5e-5`).
fn num_label(x: f64) -> String {
    format!("{x}")
}

/// The values of an axis.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// Listed or spaced values.
    Discrete(Vec<AxisValue>),
    /// Uniform in `[from, to]`.
    Uniform {
        /// Lower end.
        from: f64,
        /// Upper end.
        to: f64,
    },
    /// Log-uniform in `[from, to]`.
    LogUniform {
        /// Lower end.
        from: f64,
        /// Upper end.
        to: f64,
    },
}

/// One axis: a scenario field and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The field path as written (`grasps[0].internal_force`).
    pub path: String,
    segments: Vec<Segment>,
    /// Its values.
    pub values: AxisValues,
}

impl Axis {
    /// Whether every value is a number (the table then has a numeric column).
    pub fn numeric(&self) -> bool {
        match &self.values {
            AxisValues::Discrete(v) => v.iter().all(|a| a.number.is_some()),
            _ => true,
        }
    }
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Its index, `0..Sweep::count()`.
    pub index: u64,
    /// The seed it runs with (the sweep's seed + index).
    pub seed: u64,
    /// One value per axis.
    pub values: Vec<AxisValue>,
}

impl Point {
    /// `path = value, …`.
    pub fn describe(&self, axes: &[Axis]) -> String {
        axes.iter()
            .zip(&self.values)
            .map(|(a, v)| format!("{} = {}", a.path, v.label))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A validated sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Name (the default output folder `out/sweeps/<name>/`).
    pub name: String,
    /// What it asks.
    pub description: String,
    /// The sweep file.
    pub path: PathBuf,
    /// The base scenario's file.
    pub base_path: PathBuf,
    /// The base scenario's file tree ([`Scenario::file_tree`]).
    base_tree: Value,
    /// Short protocols.
    pub quick: bool,
    /// Synthesis only.
    pub no_sim: bool,
    /// Seed.
    pub seed: u64,
    /// How points are drawn.
    pub sampling: Sampling,
    /// The axes.
    pub axes: Vec<Axis>,
    /// SHA-256 of the sweep file's and the base scenario's texts, the crate version and the
    /// running executable: a journal written for another fingerprint is not resumed.
    pub fingerprint: String,
}

impl Sweep {
    /// Reads and validates a sweep file (not yet its points: [`Sweep::validate_points`]).
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        let src = std::fs::read_to_string(path).map_err(|source| SweepError::Io {
            path: path.into(),
            source,
        })?;
        let raw: SweepFile = ron::from_str(&src).map_err(|e| SweepError::Parse {
            path: path.into(),
            line: e.span.start.line,
            col: e.span.start.col,
            message: e.code.to_string(),
        })?;
        let invalid = |field: String, message: String| SweepError::Invalid {
            path: path.into(),
            field,
            message,
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        let base_path = resolve_base(&raw.base, dir).map_err(|m| invalid("base".into(), m))?;
        let base_src = std::fs::read_to_string(&base_path).map_err(|source| SweepError::Io {
            path: base_path.clone(),
            source,
        })?;
        // The base must be a valid scenario on its own.
        Scenario::from_str(&base_src, &base_path).map_err(SweepError::Base)?;
        let base_tree = Scenario::file_tree(&base_src, &base_path).map_err(SweepError::Base)?;
        let sampling = match raw.sampling {
            SamplingFile::Grid => Sampling::Grid,
            SamplingFile::Random { samples } => {
                if !(1..=MAX_POINTS).contains(&samples) {
                    return Err(invalid(
                        "sampling.samples".into(),
                        format!("must be 1 to {MAX_POINTS}, got {samples}"),
                    ));
                }
                Sampling::Random { samples }
            }
        };
        if raw.axes.is_empty() {
            return Err(invalid(
                "axes".into(),
                "a sweep needs at least one axis".into(),
            ));
        }
        let mut axes: Vec<Axis> = Vec::new();
        for (i, a) in raw.axes.iter().enumerate() {
            let field = format!("axes[{i}]");
            let segments = path::parse(&a.path).map_err(|m| invalid(format!("{field}.path"), m))?;
            if let Some(j) = axes.iter().position(|b| b.path == a.path) {
                return Err(invalid(
                    format!("{field}.path"),
                    format!("`{}` is already axes[{j}]", a.path),
                ));
            }
            // The path must exist in the base (or be an absent optional field).
            path::slot(&mut base_tree.clone(), &segments)
                .map_err(|m| invalid(format!("{field}.path"), format!("`{}`: {m}", a.path)))?;
            let values = axis_values(&a.values, sampling, dir)
                .map_err(|m| invalid(format!("{field}.values"), m))?;
            axes.push(Axis {
                path: a.path.clone(),
                segments,
                values,
            });
        }
        let mut sweep = Sweep {
            name: raw.name,
            description: raw.description,
            path: path.into(),
            base_path,
            base_tree,
            quick: raw.quick,
            no_sim: raw.no_sim,
            seed: raw.seed,
            sampling,
            axes,
            fingerprint: String::new(),
        };
        let count = sweep
            .count_checked()
            .map_err(|m| invalid("axes".into(), m))?;
        debug_assert!(count >= 1);
        sweep.fingerprint = fingerprint(&[&src, &base_src, env!("CARGO_PKG_VERSION"), build_id()]);
        check_name(&sweep.name).map_err(|m| invalid("name".into(), m))?;
        Ok(sweep)
    }

    fn count_checked(&self) -> Result<u64, String> {
        match self.sampling {
            Sampling::Random { samples } => Ok(samples),
            Sampling::Grid => {
                let mut n: u64 = 1;
                for a in &self.axes {
                    let AxisValues::Discrete(v) = &a.values else {
                        unreachable!("validated: grids have discrete axes")
                    };
                    n = n
                        .checked_mul(v.len() as u64)
                        .filter(|n| *n <= MAX_POINTS)
                        .ok_or_else(|| format!("the grid has more than {MAX_POINTS} points"))?;
                }
                Ok(n)
            }
        }
    }

    /// The number of points.
    pub fn count(&self) -> u64 {
        self.count_checked().expect("validated")
    }

    /// Point `index` (`< count()`): a grid's mixed-radix digits (the last axis fastest), or the
    /// random draws of the stream `index` of a ChaCha8 generator seeded with the sweep's seed.
    pub fn point(&self, index: u64) -> Point {
        assert!(index < self.count(), "point {index} of {}", self.count());
        let values = match self.sampling {
            Sampling::Grid => {
                let mut rest = index;
                let mut v: Vec<AxisValue> = self
                    .axes
                    .iter()
                    .rev()
                    .map(|a| {
                        let AxisValues::Discrete(vals) = &a.values else {
                            unreachable!("validated")
                        };
                        let n = vals.len() as u64;
                        let k = rest % n;
                        rest /= n;
                        vals[k as usize].clone()
                    })
                    .collect();
                v.reverse();
                v
            }
            Sampling::Random { .. } => {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
                rng.set_stream(index);
                self.axes
                    .iter()
                    .map(|a| match &a.values {
                        AxisValues::Discrete(vals) => vals[rng.random_range(0..vals.len())].clone(),
                        AxisValues::Uniform { from, to } => {
                            AxisValue::number(from + (to - from) * rng.random::<f64>())
                        }
                        AxisValues::LogUniform { from, to } => AxisValue::number(
                            (from.ln() + (to.ln() - from.ln()) * rng.random::<f64>()).exp(),
                        ),
                    })
                    .collect()
            }
        };
        Point {
            index,
            seed: self.seed.wrapping_add(index),
            values,
        }
    }

    /// The scenario of a point: the base with the point's values written in, validated.
    pub fn scenario(&self, p: &Point) -> Result<Scenario, SweepError> {
        let mut tree = self.base_tree.clone();
        let err = |message: String| SweepError::Point {
            path: self.path.clone(),
            index: p.index,
            values: p.describe(&self.axes),
            message,
        };
        for (a, v) in self.axes.iter().zip(&p.values) {
            path::set(&mut tree, &a.segments, &v.value)
                .map_err(|m| err(format!("{}: {m}", a.path)))?;
        }
        Scenario::from_tree(&tree, &self.base_path).map_err(|e| {
            err(match e {
                ScenarioError::Invalid { field, message, .. } => format!("{field}: {message}"),
                ScenarioError::Parse { message, .. } => message,
                other => crate::cli::error_chain(&other),
            })
        })
    }

    /// Validates every point's scenario, in order; the first invalid point is the error.
    pub fn validate_points(&self) -> Result<(), SweepError> {
        self.validate_points_with(|| {})
    }

    /// [`Sweep::validate_points`], calling `each` after every valid point (progress).
    pub fn validate_points_with(&self, mut each: impl FnMut()) -> Result<(), SweepError> {
        (0..self.count()).try_for_each(|i| {
            self.scenario(&self.point(i))?;
            each();
            Ok(())
        })
    }
}

/// A sweep name names a folder: ASCII letters, digits, `_`, `-`, `.`, without `..`.
fn check_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && !name.contains("..")
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "{name:?}: a sweep's name names its output folder: 1 to 64 ASCII letters, digits, \
             `_`, `-`, `.` (no `..`)"
        ))
    }
}

/// The base scenario: relative to the sweep file's folder, as given, or a scenario name.
fn resolve_base(base: &str, dir: &Path) -> Result<PathBuf, String> {
    let beside = dir.join(base);
    if beside.is_file() {
        return Ok(beside);
    }
    Scenario::resolve(base).map_err(|e| e.to_string())
}

/// The SHA-256 of the running executable (once per process): a journal written by another
/// build is not resumed, since its rows may differ.
fn build_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        std::env::current_exe()
            .and_then(std::fs::File::open)
            .and_then(|mut f| std::io::copy(&mut f, &mut h))
            .map(|_| h.finalize().iter().map(|b| format!("{b:02x}")).collect())
            .unwrap_or_else(|_| "unknown build".into())
    })
}

fn fingerprint(parts: &[&str]) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for p in parts {
        h.update((p.len() as u64).to_le_bytes());
        h.update(p.as_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn axis_values(v: &ValuesFile, sampling: Sampling, dir: &Path) -> Result<AxisValues, String> {
    let finite = |x: f64, what: &str| {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("`{what}` must be finite, got {x}"))
        }
    };
    let count = |n: u64| {
        if (1..=MAX_AXIS_VALUES).contains(&n) {
            Ok(n)
        } else {
            Err(format!("`n` must be 1 to {MAX_AXIS_VALUES}, got {n}"))
        }
    };
    let random_only = |what: &str| {
        if sampling == Sampling::Grid {
            Err(format!(
                "`{what}` draws values at random: it needs `sampling: Random(samples: n)`"
            ))
        } else {
            Ok(())
        }
    };
    Ok(match v {
        ValuesFile::List(list) => {
            if list.is_empty() || list.len() as u64 > MAX_AXIS_VALUES {
                return Err(format!(
                    "list 1 to {MAX_AXIS_VALUES} values, got {}",
                    list.len()
                ));
            }
            AxisValues::Discrete(
                list.iter()
                    .enumerate()
                    .map(|(i, r)| listed_value(r).map_err(|m| format!("[{i}]: {m}")))
                    .collect::<Result<_, _>>()?,
            )
        }
        ValuesFile::Linspace { from, to, n } => {
            let (from, to, n) = (finite(*from, "from")?, finite(*to, "to")?, count(*n)?);
            AxisValues::Discrete(
                (0..n)
                    .map(|k| AxisValue::number(spaced(from, to, k, n, |a, b, t| a + (b - a) * t)))
                    .collect(),
            )
        }
        ValuesFile::Geomspace { from, to, n } => {
            let (from, to, n) = (finite(*from, "from")?, finite(*to, "to")?, count(*n)?);
            if from == 0.0 || to == 0.0 || (from < 0.0) != (to < 0.0) {
                return Err(format!(
                    "`from` and `to` must be non-zero and of one sign, got {from} and {to}"
                ));
            }
            let geo = |a: f64, b: f64, t: f64| a * (b / a).powf(t);
            AxisValues::Discrete(
                (0..n)
                    .map(|k| AxisValue::number(spaced(from, to, k, n, geo)))
                    .collect(),
            )
        }
        ValuesFile::Uniform { from, to } => {
            random_only("Uniform")?;
            let (from, to) = (finite(*from, "from")?, finite(*to, "to")?);
            if from > to {
                return Err(format!("`from` must be ≤ `to`, got {from} > {to}"));
            }
            AxisValues::Uniform { from, to }
        }
        ValuesFile::LogUniform { from, to } => {
            random_only("LogUniform")?;
            let (from, to) = (finite(*from, "from")?, finite(*to, "to")?);
            if !(from > 0.0 && from <= to) {
                return Err(format!("needs 0 < `from` ≤ `to`, got {from} and {to}"));
            }
            AxisValues::LogUniform { from, to }
        }
        ValuesFile::Meshes { folder, scale } => {
            let scale = finite(*scale, "scale")?;
            AxisValues::Discrete(meshes(&dir.join(folder), scale)?)
        }
    })
}

/// Value `k` of `n` from `from` to `to`, both ends exact.
fn spaced(from: f64, to: f64, k: u64, n: u64, f: impl Fn(f64, f64, f64) -> f64) -> f64 {
    match k {
        0 => from,
        k if k + 1 == n => to,
        k => f(from, to, k as f64 / (n - 1) as f64),
    }
}

/// A listed value: numbers must be finite; strings are taken as written.
fn listed_value(r: &ron::Value) -> Result<AxisValue, String> {
    let value = serde_json::to_value(r).map_err(|e| e.to_string())?;
    if let ron::Value::Number(n) = r {
        let x = n.into_f64();
        if !x.is_finite() {
            return Err(format!("must be finite, got {x}"));
        }
        return Ok(AxisValue {
            label: num_label(x),
            number: Some(x),
            value,
        });
    }
    let label = match &value {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    Ok(AxisValue {
        label,
        number: None,
        value,
    })
}

/// Every `.obj` / `.stl` file of `folder`, in name order, as `Mesh` shapes labelled by file
/// name.
fn meshes(folder: &Path, scale: f64) -> Result<Vec<AxisValue>, String> {
    let entries = std::fs::read_dir(folder)
        .map_err(|e| format!("cannot read the folder {}: {e}", folder.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && p.extension()
                    .and_then(|x| x.to_str())
                    .is_some_and(|x| x.eq_ignore_ascii_case("obj") || x.eq_ignore_ascii_case("stl"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("{} has no .obj or .stl file", folder.display()));
    }
    files
        .into_iter()
        .map(|f| {
            let abs = std::path::absolute(&f).map_err(|e| format!("{}: {e}", f.display()))?;
            let label = f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            Ok(AxisValue {
                label,
                number: None,
                value: serde_json::json!({"Mesh": {"path": abs.to_string_lossy(), "scale": scale}}),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests;
