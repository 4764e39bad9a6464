//! The raw sweep file (`sweeps/*.ron`) as serde reads it; [`super::Sweep::load`] validates it.

use serde::Deserialize;

/// Top level of a sweep file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepFile {
    /// Name: the default output folder is `out/sweeps/<name>/`.
    pub name: String,
    /// What the sweep asks.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a name resolved in `scenarios/` or a path (relative to the sweep
    /// file's folder, then to the current directory).
    pub base: String,
    /// Run every point with the short protocols (`scenario --quick`).
    #[serde(default)]
    pub quick: bool,
    /// Synthesis only (`scenario --no-sim`).
    #[serde(default)]
    pub no_sim: bool,
    /// Seed of the random samples and of every point's run (point `i` runs with `seed + i`).
    #[serde(default)]
    pub seed: u64,
    /// `Grid` (default: every combination of the axes' values) or `Random(samples: n)`.
    #[serde(default)]
    pub sampling: SamplingFile,
    /// The axes: scenario fields and the values they take.
    pub axes: Vec<AxisFile>,
}

/// How points are drawn from the axes.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) enum SamplingFile {
    /// Every combination, the first axis slowest.
    #[default]
    Grid,
    /// `samples` points, each axis drawn independently (discrete axes uniformly among their
    /// values), deterministic for the sweep's seed.
    Random {
        /// Number of points.
        samples: u64,
    },
}

/// One axis.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AxisFile {
    /// The scenario field, as the scenario's errors name it: `contact.mu`,
    /// `grasps[0].internal_force`, `grasps[0].springs.k_normal`, `object.shape`.
    pub path: String,
    /// Its values.
    pub values: ValuesFile,
}

/// The values of an axis.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) enum ValuesFile {
    /// Listed values, written as in a scenario file; an enum's unit variant as a string
    /// (`"Nguyen"`).
    List(Vec<ron::Value>),
    /// `n` evenly spaced numbers from `from` to `to` (both included).
    Linspace {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Count.
        n: u64,
    },
    /// `n` geometrically spaced numbers from `from` to `to` (both included, same sign).
    Geomspace {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Count.
        n: u64,
    },
    /// Uniform in `[from, to]` (random sampling only).
    Uniform {
        /// Lower end.
        from: f64,
        /// Upper end.
        to: f64,
    },
    /// Log-uniform in `[from, to]`, both > 0 (random sampling only).
    LogUniform {
        /// Lower end.
        from: f64,
        /// Upper end.
        to: f64,
    },
    /// Every `.obj` and `.stl` file of a folder (relative to the sweep file's folder), in name
    /// order, as `Mesh(path: …, scale: …)` shapes: the axis of `object.shape`.
    Meshes {
        /// The folder.
        folder: String,
        /// Factor from the files' units to metres.
        #[serde(default = "unit_scale")]
        scale: f64,
    },
}

fn unit_scale() -> f64 {
    1.0
}
