//! Recordings of a run: every scenario is written to an MCAP file (for Foxglove) and a Rerun
//! `.rrd` file, from one [`Recorder`] fed with plain data (nalgebra types; no simulator types).
//!
//! The recorder knows nothing of Rapier or of the synthesis: the harness hands it a static
//! [`Scene`] once, then a [`StepFrame`] per simulation step (decimated), phase marks,
//! named scalars, eigenvalue comparisons, stiffness ellipsoids and the final report.
//!
//! ```no_run
//! use graspbench::record::*;
//! use nalgebra::{Isometry3, Vector3};
//!
//! # fn main() -> Result<(), RecordError> {
//! let scene = Scene {
//!     object: ObjectMesh::default(), // vertices + triangles in O
//!     links: vec![LinkGeometry {
//!         name: "palm".into(),
//!         shapes: vec![LinkShape::new(Isometry3::identity(),
//!                                     Primitive::Box { half_extents: Vector3::new(0.04, 0.04, 0.01) })],
//!     }],
//!     ..Scene::default()
//! };
//! let mut rec = Recorder::new(RecordConfig::new("out/pegs", "pegs"), &scene)?;
//! rec.phase(Stamp::new(0, 0.0), "approach", PhaseKind::Setup)?;
//! for step in 0..5000_u64 {
//!     let stamp = Stamp::new(step, step as f64 * 1e-3);
//!     if rec.wants_step(step) {           // skip building the frame when decimated away
//!         let links = [Isometry3::identity()];
//!         rec.step(&StepFrame { X_WL: &links, ..StepFrame::new(stamp, Isometry3::identity()) })?;
//!     }
//! }
//! rec.report("# pegs\nall good", r#"{"scenario": "pegs"}"#)?;
//! let files = rec.finish()?;
//! println!("{:?} {:?}", files.mcap, files.rrd);
//! # Ok(()) }
//! ```
//!
//! The recorder validates what it is given (lengths against the scene, finite numbers, unit
//! normals, μ ≥ 0) and returns a [`RecordError`] naming the field and index; nothing is logged
//! from a call that fails. [`Recorder::finish`] reports sink errors; `Drop` finalizes the files
//! on an early return or an unwinding panic.
//!
#![doc = include_str!("README.md")]

mod draw;
mod hand;
mod mcap_sink;
mod rerun_sink;
mod validate;

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix6, Point3, Unit, Vector3};

use crate::check::check_len;
pub use crate::geometry::Primitive;
use crate::screw::Wrench;
use validate::{
    Layout, check_all_finite, check_finite, check_series_name, check_stamp, validate_frame,
    validate_scene,
};

use mcap_sink::McapSink;
use rerun_sink::RerunSink;

/// Errors of the recorder: bad input (named by field and index) or a failure of a sink.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// A configuration field is out of range.
    #[error("invalid record config `{field}`: {reason}")]
    InvalidConfig {
        /// The offending field of [`RecordConfig`].
        field: &'static str,
        /// Why it was rejected.
        reason: String,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("non-finite value in `{field}` at index {index}")]
    NonFinite {
        /// The field holding the value.
        field: &'static str,
        /// Index of the element (0 for scalars).
        index: usize,
    },
    /// A slice does not have the length the scene declared.
    #[error("`{field}` has {got} entries, the scene declares {expected}")]
    LengthMismatch {
        /// The field.
        field: &'static str,
        /// The length the scene declares.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An index refers past the end of a list.
    #[error("`{field}`[{index}] = {value} is out of range (len {len})")]
    IndexOutOfRange {
        /// The field holding the index.
        field: &'static str,
        /// Position of the element holding the index.
        index: usize,
        /// The index value.
        value: usize,
        /// Length of the list it indexes.
        len: usize,
    },
    /// A direction that must be a unit vector is not.
    #[error("`{field}`[{index}] is not a unit vector (norm {norm})")]
    NotUnit {
        /// The field.
        field: &'static str,
        /// Element index.
        index: usize,
        /// Its norm.
        norm: f64,
    },
    /// A friction coefficient is negative or NaN.
    #[error("invalid friction coefficient in `{field}`[{index}]: mu = {mu}")]
    InvalidFriction {
        /// The field.
        field: &'static str,
        /// Element index.
        index: usize,
        /// The coefficient.
        mu: f64,
    },
    /// Degenerate or ill-formed geometry (non-positive size, too few vertices, …).
    #[error("invalid geometry in `{field}`[{index}]: {reason}")]
    InvalidGeometry {
        /// The field.
        field: &'static str,
        /// Element index.
        index: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A name is empty, duplicated or reserved.
    #[error("invalid name in `{field}`: {name:?} ({reason})")]
    InvalidName {
        /// The field.
        field: &'static str,
        /// The name.
        name: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// The report JSON does not parse.
    #[error("report JSON does not parse")]
    ReportJson {
        /// The parse error.
        #[source]
        source: serde_json::Error,
    },
    /// A message could not be encoded as JSON.
    #[error("JSON encoding failed")]
    Encode {
        /// The cause.
        #[source]
        source: serde_json::Error,
    },
    /// A file could not be created or written.
    #[error("i/o error on {}", crate::check::shorten(&path.display().to_string()))]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("MCAP writer failed during {op}")]
    Mcap {
        /// What was being done.
        op: &'static str,
        /// The cause.
        #[source]
        source: mcap::McapError,
    },
    /// The Rerun recording stream failed.
    #[error("Rerun recording failed during {op}")]
    Rerun {
        /// What was being done.
        op: &'static str,
        /// The cause.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl From<crate::check::LengthMismatch> for RecordError {
    fn from(e: crate::check::LengthMismatch) -> Self {
        RecordError::LengthMismatch {
            field: e.what,
            expected: e.expected,
            got: e.got,
        }
    }
}

/// Which files to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sinks {
    /// Write `<name>.mcap` (+ `<name>.counts.json`).
    pub mcap: bool,
    /// Write `<name>.rrd`.
    pub rerun: bool,
}

impl Default for Sinks {
    fn default() -> Self {
        Self {
            mcap: true,
            rerun: true,
        }
    }
}

/// Configuration of a [`Recorder`].
#[derive(Debug, Clone, PartialEq)]
pub struct RecordConfig {
    /// Directory of the output files (created if missing).
    pub out_dir: PathBuf,
    /// Scenario name: file stem and part of the deterministic Rerun recording id.
    pub name: String,
    /// Scenario seed, the other part of the recording id.
    pub seed: u64,
    /// Which sinks to write.
    pub sinks: Sinks,
    /// Log every `decimation`-th step (and the first step of every phase); ≥ 1.
    pub decimation: u64,
    /// Length of a drawn force arrow per newton, m/N (> 0).
    pub force_scale: f64,
}

impl RecordConfig {
    /// Both sinks, decimation 10, seed 0, 2 cm per newton.
    pub fn new(out_dir: impl Into<PathBuf>, name: impl Into<String>) -> Self {
        Self {
            out_dir: out_dir.into(),
            name: name.into(),
            seed: 0,
            sinks: Sinks::default(),
            decimation: 10,
            force_scale: 0.02,
        }
    }

    fn validate(&self) -> Result<(), RecordError> {
        let name_ok = !self.name.is_empty()
            && !self.name.contains(['/', '\\'])
            && self.name != "."
            && self.name != "..";
        if !name_ok {
            return Err(RecordError::InvalidName {
                field: "name",
                name: self.name.clone(),
                reason: "must be a non-empty file stem without path separators",
            });
        }
        if self.decimation == 0 {
            return Err(RecordError::InvalidConfig {
                field: "decimation",
                reason: "must be at least 1".into(),
            });
        }
        if !(self.force_scale.is_finite() && self.force_scale > 0.0) {
            return Err(RecordError::InvalidConfig {
                field: "force_scale",
                reason: format!("must be finite and > 0, got {}", self.force_scale),
            });
        }
        Ok(())
    }
}

/// A point on the two timelines: simulation step index and simulation time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamp {
    /// Step index (the `step` timeline).
    pub step: u64,
    /// Simulation time, s (≥ 0; the `sim_time` timeline and the MCAP log time).
    pub sim_time: f64,
}

impl Stamp {
    /// A stamp at step `step`, time `sim_time` (s).
    pub fn new(step: u64, sim_time: f64) -> Self {
        Self { step, sim_time }
    }
}

/// The object's surface: a triangle mesh in the object frame O.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjectMesh {
    /// Object name (shown as a label).
    pub name: String,
    /// Vertices in O, m.
    pub vertices_O: Vec<Point3<f64>>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// One primitive of a link with its pose in the link frame L.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkShape {
    /// Pose of the shape frame S in the link frame L.
    pub X_LS: Isometry3<f64>,
    /// The primitive, in S.
    pub primitive: Primitive,
}

impl LinkShape {
    /// A primitive posed at `X_LS` in the link frame.
    #[allow(non_snake_case)]
    pub fn new(X_LS: Isometry3<f64>, primitive: Primitive) -> Self {
        Self { X_LS, primitive }
    }
}

/// The geometry of one hand link (palm, phalanges), as primitives.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGeometry {
    /// Link name (unique; not `world` or `object`): the MCAP frame id and Rerun entity name.
    pub name: String,
    /// Primitives in the link frame.
    pub shapes: Vec<LinkShape>,
}

/// What the recorder draws of a finger: its name and the fingertip sphere on its distal link
/// (plain data; [`Scene::set_hand`] builds it from a [`crate::hand::Finger`]).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct FingertipSpec {
    /// Finger name (unique): labels contacts and names the per-contact series.
    pub name: String,
    /// Index into [`Scene::links`] of the distal link.
    pub tip_link: usize,
    /// Centre of the fingertip sphere in that link's frame, m.
    pub p_LT: Point3<f64>,
}

/// An independent contact region: a convex planar polygon on a face of the object (thesis §2.5).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Label (e.g. the finger it belongs to).
    pub label: String,
    /// Vertices in O, in order around the polygon, m (≥ 3).
    pub vertices_O: Vec<Point3<f64>>,
}

/// A friction cone drawn at a contact (thesis §2.3.1): apex, axis and half-angle atan μ.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct ConeSpec {
    /// Label (finger or contact name).
    pub label: String,
    /// Apex (the contact point) in O, m.
    pub apex_O: Point3<f64>,
    /// Unit axis in O (the outward normal by the crate's convention).
    pub axis_O: Unit<Vector3<f64>>,
    /// Half-angle, rad, in [0, π/2).
    pub half_angle: f64,
}

/// A virtual linear spring as synthesized (thesis §3.3, Eq. 3.20): tip p, direction k̂ in O.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct SpringSpec {
    /// Label.
    pub label: String,
    /// Spring tip p in O, m.
    pub tip_O: Point3<f64>,
    /// Unit direction k̂ in O.
    pub direction_O: Unit<Vector3<f64>>,
    /// Stiffness k, N/m (≥ 0).
    pub stiffness: f64,
    /// Compression σ₀, m (≥ 0).
    pub compression: f64,
}

/// Everything static about a run, logged once by [`Recorder::new`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// The object mesh, in O.
    pub object: ObjectMesh,
    /// Hand links; [`StepFrame::X_WL`] gives their poses in this order.
    pub links: Vec<LinkGeometry>,
    /// Fingers; [`ContactSample::finger`] indexes this list.
    pub fingers: Vec<FingertipSpec>,
    /// Fingertip sphere radius, m (0 if the fingers have no tip spheres).
    pub fingertip_radius: f64,
    /// Joint names; [`StepFrame::joint_angles`] follows this order.
    pub joints: Vec<String>,
    /// Tendon names; [`StepFrame::tendon_tensions`] follows this order.
    pub tendons: Vec<String>,
    /// Independent regions on the object's faces.
    pub regions: Vec<Region>,
    /// Friction cones at the planned contacts.
    pub cones: Vec<ConeSpec>,
    /// Virtual springs as synthesized.
    pub springs: Vec<SpringSpec>,
    /// Bodies of the world the object meets (a hole block): hidden until
    /// [`Recorder::fixture_pose`] shows one.
    pub fixtures: Vec<FixtureMesh>,
    /// Whether the run has insertion trials ([`Recorder::insertion`]): the Rerun layout then
    /// has their plot tab.
    pub insertion: bool,
}

/// A body of the world the object touches and the hand does not (a hole block): its surface
/// as triangles in its own frame X, posed over time by [`Recorder::fixture_pose`].
#[allow(non_snake_case)]
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FixtureMesh {
    /// Name (unique, not a link's, `world` or `object`): the MCAP frame id and Rerun entity.
    pub name: String,
    /// Vertices in X, m.
    pub vertices_X: Vec<Point3<f64>>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// One sample of a peg-in-hole insertion trial (`harness::insertion`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsertionFrame<'a> {
    /// The trial's label (a series name: no `/`): one force-against-depth curve each.
    pub trial: &'a str,
    /// The tip's depth below the hole's mouth, m (negative: above it).
    pub depth: f64,
    /// The hole's force on the peg against the insertion, N.
    pub insertion_force: f64,
    /// Its magnitude across the hole's axis, N.
    pub lateral_force: f64,
    /// The magnitude of its moment about the tip, N·m.
    pub moment: f64,
    /// The angle between the peg's axis and the hole's, rad.
    pub tilt: f64,
    /// The largest slip of a fingertip on the peg since the trial started, m (`None`: a
    /// finger let go).
    pub slip: Option<f64>,
    /// The trial's last sample: logged whatever the decimation (a jam's force is there).
    pub last: bool,
}

/// A contact at one step, in the world frame W.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSample {
    /// Index into [`Scene::fingers`].
    pub finger: usize,
    /// Contact point in W, m.
    pub p_WC: Point3<f64>,
    /// Outward unit normal of the object at the contact, in W.
    pub n_W: Unit<Vector3<f64>>,
    /// Force of the finger on the object, in W, N.
    pub f_W: Vector3<f64>,
    /// Coulomb friction coefficient μ (≥ 0).
    pub mu: f64,
    /// Tangential slip accumulated so far, m.
    pub slip: f64,
}

impl ContactSample {
    /// Normal force f_n = −f·n̂ (the finger pushes along −n̂), N; negative means pulling.
    pub fn normal_force(&self) -> f64 {
        -self.f_W.dot(&self.n_W)
    }

    /// Magnitude of the tangential force |f − (f·n̂) n̂|, N.
    pub fn tangential_force(&self) -> f64 {
        (self.f_W - self.n_W.into_inner() * self.f_W.dot(&self.n_W)).norm()
    }

    /// Friction use |f_t| / (μ f_n): 1 on the cone boundary (thesis §2.3.1, Coulomb law),
    /// `None` when μ·f_n ≤ 0 (separating contact, or frictionless).
    pub fn friction_use(&self) -> Option<f64> {
        let cap = self.mu * self.normal_force();
        (cap > 0.0).then(|| self.tangential_force() / cap)
    }
}

/// A virtual spring at one step, drawn as a line from `tip_W` along `direction_W` (W).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringLine {
    /// Tip in W, m.
    pub tip_W: Point3<f64>,
    /// Unit direction in W.
    pub direction_W: Unit<Vector3<f64>>,
    /// Current length, m (≥ 0).
    pub length: f64,
}

/// The state of one step, borrowed from the harness (nothing is copied unless logged).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy)]
pub struct StepFrame<'a> {
    /// Step and time.
    pub stamp: Stamp,
    /// Object pose in W.
    pub X_WO: Isometry3<f64>,
    /// Link poses in W, in [`Scene::links`] order.
    pub X_WL: &'a [Isometry3<f64>],
    /// Contacts on the object.
    pub contacts: &'a [ContactSample],
    /// Joint angles, rad, in [`Scene::joints`] order.
    pub joint_angles: &'a [f64],
    /// Tendon tensions, N, in [`Scene::tendons`] order.
    pub tendon_tensions: &'a [f64],
    /// The restoring wrench on the object during a protocol, if any: force and moment about
    /// the object origin, expressed in W (thesis Eq. 2.3).
    pub restoring: Option<Wrench>,
    /// The virtual springs, as lines.
    pub springs: &'a [SpringLine],
}

impl<'a> StepFrame<'a> {
    /// A frame with only the object pose; set the other fields with struct update syntax.
    /// Its slices are empty, which is valid only for a scene with no links, joints or tendons.
    #[allow(non_snake_case)]
    pub fn new(stamp: Stamp, X_WO: Isometry3<f64>) -> Self {
        Self {
            stamp,
            X_WO,
            X_WL: &[],
            contacts: &[],
            joint_angles: &[],
            tendon_tensions: &[],
            restoring: None,
            springs: &[],
        }
    }
}

/// What a phase is: a measurement protocol (perturbation, hold) or anything else.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhaseKind {
    /// Setup, approach, grasp, settle…
    Setup,
    /// A measurement protocol (the restoring wrench is meaningful here).
    Protocol,
}

impl PhaseKind {
    fn as_str(self) -> &'static str {
        match self {
            Self::Setup => "setup",
            Self::Protocol => "protocol",
        }
    }
}

/// The files a recorder wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordFiles {
    /// The MCAP file, if that sink was on.
    pub mcap: Option<PathBuf>,
    /// The expected-counts sidecar of the MCAP file.
    pub counts: Option<PathBuf>,
    /// The Rerun file, if that sink was on.
    pub rrd: Option<PathBuf>,
}

/// Writes a run to MCAP and Rerun. See the [module docs](self).
///
/// One recorder per run, used from one thread. Every method validates its input and returns
/// [`RecordError`] on bad data; nothing is logged from a call that fails.
pub struct Recorder {
    inner: Option<Inner>,
}

struct Inner {
    decimation: u64,
    phase_start: Option<u64>,
    layout: Layout,
    /// Per fixture of the scene: whether it is shown.
    fixture_shown: Vec<bool>,
    mcap: Option<McapSink>,
    rerun: Option<RerunSink>,
    files: RecordFiles,
}

impl Recorder {
    /// Opens the sinks and logs the static scene.
    ///
    /// Errors: invalid config or scene (named by field and index), or a file that cannot be
    /// created.
    pub fn new(config: RecordConfig, scene: &Scene) -> Result<Self, RecordError> {
        config.validate()?;
        let layout = validate_scene(scene)?;
        std::fs::create_dir_all(&config.out_dir).map_err(|source| RecordError::Io {
            path: config.out_dir.clone(),
            source,
        })?;
        let stem = config.out_dir.join(&config.name);
        let mut files = RecordFiles {
            mcap: None,
            counts: None,
            rrd: None,
        };
        let mcap = if config.sinks.mcap {
            let path = with_ext(&stem, "mcap");
            let counts = with_ext(&stem, "counts.json");
            let sink = McapSink::create(&path, &counts, &config, scene)?;
            files.mcap = Some(path);
            files.counts = Some(counts);
            Some(sink)
        } else {
            None
        };
        let rerun = if config.sinks.rerun {
            let path = with_ext(&stem, "rrd");
            let sink = RerunSink::create(&path, &config, scene)?;
            files.rrd = Some(path);
            Some(sink)
        } else {
            None
        };
        Ok(Self {
            inner: Some(Inner {
                decimation: config.decimation,
                phase_start: None,
                fixture_shown: vec![false; layout.fixtures.len()],
                layout,
                mcap,
                rerun,
                files,
            }),
        })
    }

    /// A recorder that records nothing (every call is a cheap no-op; `wants_step` is false).
    pub fn none() -> Self {
        Self { inner: None }
    }

    /// Whether [`Self::step`] would log step `step`: every `decimation`-th step and the first
    /// step of each phase. Use it to skip building a [`StepFrame`] that would be dropped.
    pub fn wants_step(&self, step: u64) -> bool {
        match &self.inner {
            None => false,
            Some(inner) => step.is_multiple_of(inner.decimation) || inner.phase_start == Some(step),
        }
    }

    /// Marks the start of a phase at `at` (the phase's first step). Flushes both sinks so that
    /// every earlier phase is on disk.
    pub fn phase(&mut self, at: Stamp, name: &str, kind: PhaseKind) -> Result<(), RecordError> {
        let Some(inner) = &mut self.inner else {
            return Ok(());
        };
        check_stamp(at)?;
        if name.is_empty() {
            return Err(RecordError::InvalidName {
                field: "phase",
                name: name.into(),
                reason: "empty",
            });
        }
        inner.phase_start = Some(at.step);
        if let Some(s) = &mut inner.mcap {
            s.phase(at, name, kind)?;
        }
        if let Some(s) = &mut inner.rerun {
            s.phase(at, name, kind)?;
        }
        Ok(())
    }

    /// Logs one step if [`Self::wants_step`] says so; returns whether it was logged.
    /// The frame is validated (lengths against the scene, finite values, unit normals, μ ≥ 0)
    /// only when it is logged.
    pub fn step(&mut self, frame: &StepFrame<'_>) -> Result<bool, RecordError> {
        if !self.wants_step(frame.stamp.step) {
            return Ok(false);
        }
        let Some(inner) = &mut self.inner else {
            return Ok(false);
        };
        validate_frame(&inner.layout, frame)?;
        if let Some(s) = &mut inner.mcap {
            s.step(&inner.layout, frame)?;
        }
        if let Some(s) = &mut inner.rerun {
            s.step(&inner.layout, frame)?;
        }
        Ok(true)
    }

    /// Logs a named scalar series value at `at` (not decimated).
    pub fn scalar(&mut self, at: Stamp, name: &str, value: f64) -> Result<(), RecordError> {
        let Some(inner) = &mut self.inner else {
            return Ok(());
        };
        check_stamp(at)?;
        check_series_name("scalar", name)?;
        check_finite("scalar", 0, value)?;
        if let Some(s) = &mut inner.mcap {
            s.scalar(at, name, value)?;
        }
        if let Some(s) = &mut inner.rerun {
            s.scalar(at, name, value);
        }
        Ok(())
    }

    /// Poses fixture `index` of the scene at `X_WX` from `at` on (`Some`: shown; it appears
    /// at its first pose), or hides it (`None`; a no-op when hidden). Poses are decimated like
    /// steps ([`Self::wants_step`]); showing and hiding are not.
    #[allow(non_snake_case)]
    pub fn fixture_pose(
        &mut self,
        at: Stamp,
        index: usize,
        X_WX: Option<&Isometry3<f64>>,
    ) -> Result<(), RecordError> {
        let wants = self.wants_step(at.step);
        let Some(inner) = &mut self.inner else {
            return Ok(());
        };
        check_stamp(at)?;
        let n = inner.layout.fixtures.len();
        if index >= n {
            return Err(RecordError::IndexOutOfRange {
                field: "fixture_pose.index",
                index: 0,
                value: index,
                len: n,
            });
        }
        if let Some(x) = X_WX {
            validate::check_pose("fixture_pose.X_WX", index, x)?;
        }
        let shown = inner.fixture_shown[index];
        match (X_WX, shown) {
            // Nothing to hide, or a move decimated away.
            (None, false) => return Ok(()),
            (Some(_), true) if !wants => return Ok(()),
            _ => {}
        }
        inner.fixture_shown[index] = X_WX.is_some();
        if let Some(s) = &mut inner.mcap {
            s.fixture_pose(at, index, X_WX, shown)?;
        }
        if let Some(s) = &mut inner.rerun {
            s.fixture_pose(at, index, X_WX, shown)?;
        }
        Ok(())
    }

    /// Logs a sample of an insertion trial at `at`, decimated like steps
    /// ([`Self::wants_step`]) but for its last: the forces against time, and the insertion force against depth
    /// (Rerun: a chart in a 2D view, redrawn when a trial ends; MCAP: `/insertion`).
    pub fn insertion(&mut self, at: Stamp, f: &InsertionFrame<'_>) -> Result<(), RecordError> {
        if !f.last && !self.wants_step(at.step) {
            return Ok(());
        }
        let Some(inner) = &mut self.inner else {
            return Ok(());
        };
        check_stamp(at)?;
        check_series_name("insertion.trial", f.trial)?;
        check_all_finite(
            "insertion",
            &[
                f.depth,
                f.insertion_force,
                f.lateral_force,
                f.moment,
                f.tilt,
                f.slip.unwrap_or(0.0),
            ],
        )?;
        if let Some(s) = &mut inner.mcap {
            s.insertion(at, f)?;
        }
        if let Some(s) = &mut inner.rerun {
            s.insertion(at, f);
        }
        Ok(())
    }

    /// Logs predicted vs measured eigenvalues (e.g. of the length-normalized K̃, ascending)
    /// under `label`; the relative error |m − p| / |p| is logged beside them.
    pub fn eigenvalues(
        &mut self,
        at: Stamp,
        label: &str,
        predicted: &[f64],
        measured: &[f64],
    ) -> Result<(), RecordError> {
        let Some(inner) = &mut self.inner else {
            return Ok(());
        };
        check_stamp(at)?;
        check_series_name("eigenvalues", label)?;
        check_len("measured", predicted.len(), measured.len())?;
        check_all_finite("predicted", predicted)?;
        check_all_finite("measured", measured)?;
        if let Some(s) = &mut inner.mcap {
            s.eigenvalues(at, label, predicted, measured)?;
        }
        if let Some(s) = &mut inner.rerun {
            s.eigenvalues(label, predicted, measured)?;
        }
        Ok(())
    }

    /// Draws the stiffness ellipsoid of the translational block `K_t` of a 6×6 stiffness `K`
    /// (thesis Eq. 3.36 block layout `[[K_t, K_c], [K_cᵀ, K_r]]`), centred at `center_O` in O.
    ///
    /// Axes are the eigenvectors of `sym(K_t)`, half-lengths `|λᵢ| / max|λ| · scale` (m); the
    /// ellipsoid is drawn red if some λᵢ < 0 (a translation the grasp does not resist).
    #[allow(non_snake_case)]
    pub fn stiffness_ellipsoid(
        &mut self,
        at: Stamp,
        label: &str,
        K: &Matrix6<f64>,
        center_O: Point3<f64>,
        scale: f64,
    ) -> Result<(), RecordError> {
        let Some(inner) = &mut self.inner else {
            return Ok(());
        };
        check_stamp(at)?;
        check_series_name("stiffness_ellipsoid", label)?;
        check_all_finite("K", K.as_slice())?;
        check_all_finite("center_O", center_O.coords.as_slice())?;
        if !(scale.is_finite() && scale > 0.0) {
            return Err(RecordError::InvalidGeometry {
                field: "scale",
                index: 0,
                reason: "must be finite and > 0",
            });
        }
        let e = draw::Ellipsoid::from_translational_block(K, center_O, scale).ok_or(
            RecordError::InvalidGeometry {
                field: "K",
                index: 0,
                reason: "translational block is zero",
            },
        )?;
        if let Some(s) = &mut inner.mcap {
            s.ellipsoid(at, label, &e)?;
        }
        if let Some(s) = &mut inner.rerun {
            s.ellipsoid(at, label, &e)?;
        }
        Ok(())
    }

    /// Logs the final report: a markdown summary and the report JSON (must parse).
    pub fn report(&mut self, markdown: &str, json: &str) -> Result<(), RecordError> {
        let Some(inner) = &mut self.inner else {
            return Ok(());
        };
        let value: serde_json::Value =
            serde_json::from_str(json).map_err(|source| RecordError::ReportJson { source })?;
        if let Some(s) = &mut inner.mcap {
            s.report(markdown, &value)?;
        }
        if let Some(s) = &mut inner.rerun {
            s.report(markdown, json)?;
        }
        Ok(())
    }

    /// Finalizes both files and returns their paths. On error the other sink is still
    /// finalized; the first error is returned.
    pub fn finish(mut self) -> Result<RecordFiles, RecordError> {
        match self.inner.take() {
            None => Ok(RecordFiles {
                mcap: None,
                counts: None,
                rrd: None,
            }),
            Some(inner) => inner.finish(),
        }
    }
}

impl Inner {
    fn finish(mut self) -> Result<RecordFiles, RecordError> {
        let a = self.mcap.take().map(McapSink::finish).transpose();
        let b = self.rerun.take().map(RerunSink::finish).transpose();
        a?;
        b?;
        Ok(self.files.clone())
    }
}

impl Drop for Recorder {
    /// Finalizes the files on an early return or an unwinding panic (errors are ignored here;
    /// call [`Recorder::finish`] to see them).
    fn drop(&mut self) {
        if let Some(inner) = self.inner.take() {
            let _ = inner.finish();
        }
    }
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.inner {
            None => f.write_str("Recorder::none()"),
            Some(inner) => f
                .debug_struct("Recorder")
                .field("files", &inner.files)
                .field("decimation", &inner.decimation)
                .finish_non_exhaustive(),
        }
    }
}

fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

#[cfg(test)]
#[allow(non_snake_case)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use std::collections::BTreeMap;

    /// A fresh output directory for one test. With `GRASPBENCH_RECORD_TEST_DIR` set, the files
    /// are kept there (for `.ci/check_recordings.sh $GRASPBENCH_RECORD_TEST_DIR`); otherwise
    /// they go to a per-process temp dir that is removed when the test passes.
    pub(super) struct OutDir {
        path: PathBuf,
        keep: bool,
    }

    impl std::ops::Deref for OutDir {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.path
        }
    }

    impl Drop for OutDir {
        fn drop(&mut self) {
            if !self.keep && !std::thread::panicking() {
                let _ = std::fs::remove_dir_all(&self.path);
                // The per-process root goes with its last test (fails while others remain).
                if let Some(root) = self.path.parent() {
                    let _ = std::fs::remove_dir(root);
                }
            }
        }
    }

    pub(super) fn out_dir(test: &str) -> OutDir {
        let (root, keep) = match std::env::var_os("GRASPBENCH_RECORD_TEST_DIR") {
            Some(d) => (PathBuf::from(d), true),
            None => (
                std::env::temp_dir().join(format!("graspbench-record-{}", std::process::id())),
                false,
            ),
        };
        let path = root.join(test);
        let _ = std::fs::remove_dir_all(&path);
        OutDir { path, keep }
    }

    fn cube_mesh(h: f64) -> ObjectMesh {
        let mut vertices_O = Vec::new();
        for i in 0..8 {
            let s = |b: usize| if i & b != 0 { h } else { -h };
            vertices_O.push(Point3::new(s(1), s(2), s(4)));
        }
        // Two triangles per face, outward.
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        ObjectMesh {
            name: "cube".into(),
            vertices_O,
            triangles,
        }
    }

    pub(super) fn scene() -> Scene {
        let h = 0.02;
        Scene {
            object: cube_mesh(h),
            links: vec![
                LinkGeometry {
                    name: "palm".into(),
                    shapes: vec![LinkShape::new(
                        Isometry3::identity(),
                        Primitive::Box {
                            half_extents: Vector3::new(0.04, 0.04, 0.005),
                        },
                    )],
                },
                LinkGeometry {
                    name: "f0_distal".into(),
                    shapes: vec![
                        LinkShape::new(
                            Isometry3::translation(0.0, 0.0, 0.01),
                            Primitive::Capsule {
                                half_length: 0.01,
                                radius: 0.005,
                            },
                        ),
                        LinkShape::new(
                            Isometry3::identity(),
                            Primitive::Cylinder {
                                half_length: 0.004,
                                radius: 0.006,
                            },
                        ),
                    ],
                },
                LinkGeometry {
                    name: "f1_distal".into(),
                    shapes: vec![LinkShape::new(
                        Isometry3::identity(),
                        Primitive::Sphere { radius: 0.006 },
                    )],
                },
            ],
            fingers: vec![
                FingertipSpec {
                    name: "f0".into(),
                    tip_link: 1,
                    p_LT: Point3::new(0.0, 0.0, 0.02),
                },
                FingertipSpec {
                    name: "f1".into(),
                    tip_link: 2,
                    p_LT: Point3::new(0.0, 0.0, 0.02),
                },
            ],
            fingertip_radius: 0.008,
            joints: vec!["f0_j0".into(), "f0_j1".into(), "f1_j0".into()],
            tendons: vec!["t0".into(), "t1".into()],
            regions: vec![Region {
                label: "f0 region".into(),
                vertices_O: vec![
                    Point3::new(h, -0.01, -0.01),
                    Point3::new(h, 0.01, -0.01),
                    Point3::new(h, 0.01, 0.01),
                    Point3::new(h, -0.01, 0.01),
                ],
            }],
            cones: vec![ConeSpec {
                label: "f0".into(),
                apex_O: Point3::new(h, 0.0, 0.0),
                axis_O: Unit::new_normalize(Vector3::x()),
                half_angle: 0.5_f64.atan(),
            }],
            springs: vec![SpringSpec {
                label: "f0 normal".into(),
                tip_O: Point3::new(h, 0.0, 0.0),
                direction_O: Unit::new_normalize(Vector3::x()),
                stiffness: 1000.0,
                compression: 0.001,
            }],
            ..Scene::default()
        }
    }

    const PHASES: [(u64, &str, PhaseKind); 3] = [
        (0, "approach", PhaseKind::Setup),
        (103, "hold", PhaseKind::Setup),
        (207, "perturb +x", PhaseKind::Protocol),
    ];
    const STEPS: u64 = 300;
    const DT: f64 = 1e-3;

    /// Drives a synthetic run: a box moving along x and turning about z, two contacts with
    /// forces, joints and tendons varying; `fail_at` panics at that step.
    pub(super) fn run(rec: &mut Recorder, fail_at: Option<u64>) -> Result<(), RecordError> {
        for step in 0..STEPS {
            let t = step as f64 * DT;
            let at = Stamp::new(step, t);
            if let Some(&(_, name, kind)) = PHASES.iter().find(|p| p.0 == step) {
                rec.phase(at, name, kind)?;
            }
            assert!(fail_at != Some(step), "synthetic failure at step {step}");
            if !rec.wants_step(step) {
                continue;
            }
            let x_wo = Isometry3::from_parts(
                Translation3::new(0.1 * t, 0.0, 0.05),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.5 * t),
            );
            let links = [
                Isometry3::identity(),
                x_wo * Isometry3::translation(0.03, 0.0, 0.0),
                x_wo * Isometry3::translation(-0.03, 0.0, 0.0),
            ];
            let n0 = x_wo.rotation * Unit::new_normalize(Vector3::x());
            let contacts = [
                ContactSample {
                    finger: 0,
                    p_WC: x_wo * Point3::new(0.02, 0.0, 0.0),
                    n_W: n0,
                    f_W: -n0.into_inner() * 1.0 + Vector3::new(0.0, 0.0, 0.2 * t),
                    mu: 0.5,
                    slip: 1e-4 * t,
                },
                ContactSample {
                    finger: 1,
                    p_WC: x_wo * Point3::new(-0.02, 0.0, 0.0),
                    n_W: -n0,
                    f_W: n0.into_inner() * 1.0,
                    mu: 0.5,
                    slip: 0.0,
                },
            ];
            let joints = [0.1 * t, 0.2, -0.3 * t];
            let tendons = [1.0 + t, 2.0];
            let springs = [SpringLine {
                tip_W: contacts[0].p_WC,
                direction_W: n0,
                length: 0.01,
            }];
            let restoring = (step >= 207).then(|| {
                Wrench::new(
                    Vector3::new(-1000.0 * (t - 0.207), 0.0, 0.0),
                    Vector3::new(0.0, 0.0, 0.01),
                )
            });
            let logged = rec.step(&StepFrame {
                X_WL: &links,
                contacts: &contacts,
                joint_angles: &joints,
                tendon_tensions: &tendons,
                restoring,
                springs: &springs,
                ..StepFrame::new(at, x_wo)
            })?;
            assert!(logged, "wants_step({step}) but not logged");
        }
        let end = Stamp::new(STEPS, STEPS as f64 * DT);
        rec.scalar(end, "measured k_xx", 1003.5)?;
        rec.eigenvalues(end, "K~", &[0.0, 10.0, 2000.0], &[1e-3, 10.5, 1990.0])?;
        let mut k = Matrix6::<f64>::identity() * 100.0;
        k[(0, 0)] = 2000.0;
        k[(1, 2)] = 30.0;
        k[(2, 1)] = 30.0;
        rec.stiffness_ellipsoid(end, "predicted", &k, Point3::origin(), 0.02)?;
        rec.report(
            "# cube\n\n| λ | err |\n|---|---|\n| 2000 | 0.5% |",
            r#"{"scenario":"cube","pass":true}"#,
        )?;
        Ok(())
    }

    pub(super) fn config(dir: &Path) -> RecordConfig {
        RecordConfig {
            seed: 7,
            ..RecordConfig::new(dir, "cube")
        }
    }

    /// Steps logged by decimation 10 with the phase starts, counted independently.
    fn logged_steps(until: u64) -> u64 {
        (0..until)
            .filter(|s| s % 10 == 0 || PHASES.iter().any(|p| p.0 == *s))
            .count() as u64
    }

    /// Messages per topic, and every (topic, payload) in file order.
    type McapContents = (BTreeMap<String, u64>, Vec<(String, Vec<u8>)>);

    /// Reads an MCAP file with the `mcap` crate; every message must be a JSON object on a
    /// `json` channel with a `jsonschema` schema.
    pub(super) fn read_mcap(path: &Path) -> McapContents {
        let bytes = std::fs::read(path).expect("mcap file exists");
        let mut counts = BTreeMap::new();
        let mut payloads = Vec::new();
        for m in mcap::MessageStream::new(&bytes).expect("mcap header") {
            let m = m.expect("mcap message");
            let v: serde_json::Value = serde_json::from_slice(&m.data)
                .unwrap_or_else(|e| panic!("message on {} is not JSON: {e}", m.channel.topic));
            assert!(
                v.is_object(),
                "message on {} is not an object",
                m.channel.topic
            );
            assert_eq!(m.channel.message_encoding, "json");
            let schema = m
                .channel
                .schema
                .as_ref()
                .expect("every channel has a schema");
            assert_eq!(schema.encoding, "jsonschema");
            *counts.entry(m.channel.topic.clone()).or_insert(0) += 1;
            payloads.push((m.channel.topic.clone(), m.data.into_owned()));
        }
        (counts, payloads)
    }

    #[test]
    fn synthetic_run_reads_back_with_expected_counts() {
        let dir = out_dir("synthetic");
        let mut rec = Recorder::new(config(&dir), &scene()).expect("recorder");
        run(&mut rec, None).expect("run");
        let files = rec.finish().expect("finish");
        let mcap_path = files.mcap.expect("mcap on");
        let (counts, payloads) = read_mcap(&mcap_path);

        let n = logged_steps(STEPS);
        let protocol = (207..STEPS).filter(|s| s % 10 == 0 || *s == 207).count() as u64;
        let expected: BTreeMap<String, u64> = [
            ("/tf", n * 4),
            ("/object/pose", n),
            ("/scene/static", 1),
            ("/scene/contacts", n),
            ("/contacts", n),
            ("/joints", n),
            ("/tendons", n),
            ("/wrench", protocol),
            ("/phase", 3),
            ("/log", 3),
            ("/scalar/measured k_xx", 1),
            ("/eigenvalues", 1),
            ("/scene/stiffness", 1),
            ("/report", 1),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect();
        assert_eq!(
            counts, expected,
            "{n} logged steps, {protocol} in the protocol"
        );

        // The summary statistics and the sidecar agree with what is in the file.
        let bytes = std::fs::read(&mcap_path).expect("read");
        let summary = mcap::Summary::read(&bytes)
            .expect("summary")
            .expect("has summary");
        let stats = summary.stats.expect("statistics");
        assert_eq!(stats.message_count, expected.values().sum::<u64>());
        let sidecar: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(files.counts.expect("counts")).expect("read"),
        )
        .expect("sidecar JSON");
        for (topic, n) in &expected {
            assert_eq!(sidecar["channels"][topic], *n, "sidecar count of {topic}");
        }
        assert_eq!(
            sidecar["phases"],
            serde_json::json!(["approach", "hold", "perturb +x"])
        );

        // Spot-check content: transforms name the frames, contacts carry friction use.
        let tf: Vec<serde_json::Value> = payloads
            .iter()
            .filter(|(t, _)| t == "/tf")
            .take(4)
            .map(|(_, d)| serde_json::from_slice(d).expect("json"))
            .collect();
        let children: Vec<&str> = tf
            .iter()
            .map(|m| m["child_frame_id"].as_str().unwrap_or(""))
            .collect();
        assert_eq!(children, ["object", "palm", "f0_distal", "f1_distal"]);
        assert!(tf.iter().all(|m| m["parent_frame_id"] == "world"));
        let last_contacts: serde_json::Value = payloads
            .iter()
            .rev()
            .find(|(t, _)| t == "/contacts")
            .map(|(_, d)| serde_json::from_slice(d).expect("json"))
            .expect("contacts");
        let c0 = &last_contacts["contacts"][0];
        let t_last = last_contacts["sim_time"].as_f64().expect("sim_time");
        // f = −n + (0, 0, 0.2 t) with n ⟂ z: |f_t| / (μ f_n) = 0.2 t / 0.5.
        let want = 0.2 * t_last / 0.5;
        let got = c0["friction_use"].as_f64().expect("friction_use");
        assert!(
            (got - want).abs() < 1e-12,
            "friction use {got}, expected {want}"
        );

        let rrd = files.rrd.expect("rrd on");
        let head = std::fs::read(&rrd).expect("rrd");
        assert!(
            head.len() > 1000 && head.starts_with(b"RRF"),
            "rrd header {:?}",
            &head[..4.min(head.len())]
        );
    }

    #[test]
    fn a_panic_midway_leaves_readable_files_with_every_phase_so_far() {
        let dir = out_dir("panic");
        let d = dir.to_path_buf();
        let result = std::panic::catch_unwind(move || {
            let mut rec = Recorder::new(config(&d), &scene()).expect("recorder");
            let _ = run(&mut rec, Some(250));
        });
        assert!(result.is_err(), "the run must have panicked");
        let mcap_path = dir.join("cube.mcap");
        let bytes = std::fs::read(&mcap_path).expect("mcap left behind");
        assert!(
            mcap::Summary::read(&bytes).expect("summary").is_some(),
            "Drop must write the summary and footer"
        );
        let (counts, payloads) = read_mcap(&mcap_path);
        assert_eq!(
            counts["/phase"], 3,
            "all three phases started before step 250"
        );
        let names: Vec<String> = payloads
            .iter()
            .filter(|(t, _)| t == "/phase")
            .map(|(_, d)| {
                serde_json::from_slice::<serde_json::Value>(d).expect("json")["name"].to_string()
            })
            .collect();
        assert_eq!(names, ["\"approach\"", "\"hold\"", "\"perturb +x\""]);
        assert_eq!(counts["/object/pose"], logged_steps(250));
        assert!(!counts.contains_key("/report"), "no report after a failure");
        let sidecar =
            std::fs::read_to_string(dir.join("cube.counts.json")).expect("sidecar on panic");
        assert!(sidecar.contains("perturb +x"));
        assert!(std::fs::metadata(dir.join("cube.rrd")).expect("rrd").len() > 1000);
    }

    #[test]
    fn identical_runs_give_identical_mcap_bytes() {
        let mut files = Vec::new();
        let mut dirs = Vec::new();
        for k in ["same_a", "same_b"] {
            let dir = out_dir(k);
            let mut rec = Recorder::new(config(&dir), &scene()).expect("recorder");
            run(&mut rec, None).expect("run");
            files.push(rec.finish().expect("finish"));
            dirs.push(dir); // keep the files until the comparison is done
        }
        let a = std::fs::read(files[0].mcap.as_ref().expect("mcap")).expect("a");
        let b = std::fs::read(files[1].mcap.as_ref().expect("mcap")).expect("b");
        assert_eq!(
            read_mcap(files[0].mcap.as_ref().expect("a")).1,
            read_mcap(files[1].mcap.as_ref().expect("b")).1
        );
        assert!(
            a == b,
            "MCAP files differ ({} vs {} bytes)",
            a.len(),
            b.len()
        );
    }

    #[test]
    fn decimation_logs_every_nth_step_and_each_phase_start() {
        let dir = out_dir("decimation");
        let cfg = RecordConfig {
            decimation: 7,
            sinks: Sinks {
                mcap: true,
                rerun: false,
            },
            ..RecordConfig::new(&*dir, "dec")
        };
        let mut rec = Recorder::new(cfg, &Scene::default()).expect("recorder");
        let mut logged = Vec::new();
        for step in 0..30_u64 {
            let at = Stamp::new(step, step as f64 * 1e-3);
            if step == 10 {
                rec.phase(at, "second", PhaseKind::Protocol).expect("phase");
            }
            if rec
                .step(&StepFrame::new(at, Isometry3::identity()))
                .expect("step")
            {
                logged.push(step);
            }
        }
        assert_eq!(logged, [0, 7, 10, 14, 21, 28]);
        let files = rec.finish().expect("finish");
        assert!(files.rrd.is_none());
        assert_eq!(
            read_mcap(files.mcap.as_ref().expect("mcap")).0["/object/pose"],
            6
        );
        assert!(!dir.join("dec.rrd").exists());
    }

    /// A 300-character scenario name ended as `recording: i/o error`: the operating system's
    /// reason ("File name too long") must reach the message, and the path must not flood it.
    #[test]
    fn a_file_name_too_long_says_so_in_a_short_message() {
        let dir = out_dir("long_name");
        let Err(e) = Recorder::new(RecordConfig::new(&dir.path, "a".repeat(300)), &scene()) else {
            panic!("a 300-byte file name is too long for the file systems we run on");
        };
        let msg = crate::cli::error_chain(&e);
        assert!(msg.to_lowercase().contains("too long"), "{msg}");
        assert!(msg.len() < 300, "{} characters: {msg}", msg.len());
    }

    /// An insertion: the hole appears at its first pose, moves with decimated poses on `/tf`,
    /// is deleted when hidden (once: hiding a hidden fixture is a no-op), and every sample
    /// is on `/insertion` (decimated like steps), a finger that let go as `slip: null`. The
    /// Rerun file has the hole's mesh under its frame and the insertion's plot tab shows data.
    #[test]
    fn an_insertion_is_recorded_with_its_hole() {
        let dir = out_dir("insertion");
        let mut rec = Recorder::new(config(&dir), &insertion_scene()).expect("recorder");
        run_insertion(&mut rec).expect("run");
        let files = rec.finish().expect("finish");
        let (counts, payloads) = read_mcap(&files.mcap.expect("mcap"));
        // Steps 300, 310, …, 340: five poses and samples; one show and one deletion.
        // (The last sample, at 340, is also on a decimated step.)
        assert_eq!(counts["/scene/fixtures"], 2, "{counts:?}");
        assert_eq!(counts["/insertion"], 5, "{counts:?}");
        let on = |topic: &str| -> Vec<serde_json::Value> {
            payloads
                .iter()
                .filter(|(t, _)| t == topic)
                .map(|(_, b)| serde_json::from_slice(b).expect("json"))
                .collect()
        };
        let hole_tf = on("/tf")
            .into_iter()
            .filter(|m| m["child_frame_id"] == "hole")
            .count();
        assert_eq!(hole_tf, 5);
        let updates = on("/scene/fixtures");
        assert_eq!(updates[0]["entities"][0]["frame_id"], "hole");
        assert_eq!(
            updates[0]["entities"][0]["triangles"][0]["indices"]
                .as_array()
                .map(Vec::len),
            Some(36)
        );
        assert_eq!(updates[1]["deletions"][0]["id"], "hole");
        let samples = on("/insertion");
        assert_eq!(samples[4]["slip"], serde_json::Value::Null);
        assert!((samples[2]["insertion_force"].as_f64().unwrap() - 0.2).abs() < 1e-12);
    }

    /// The synthetic scene with a hole (a 10 cm cube) and insertion trials.
    pub(super) fn insertion_scene() -> Scene {
        let mut sc = scene();
        sc.fixtures.push(FixtureMesh {
            name: "hole".into(),
            vertices_X: cube_mesh(0.05).vertices_O,
            triangles: cube_mesh(0.05).triangles,
        });
        sc.insertion = true;
        sc
    }

    /// [`run`], then one insertion trial of 41 steps (the hole shown from its first step,
    /// hidden after the last, twice), the last sample with a finger let go.
    pub(super) fn run_insertion(rec: &mut Recorder) -> Result<(), RecordError> {
        run(rec, None)?;
        rec.phase(
            Stamp::new(STEPS, STEPS as f64 * DT),
            "insertion e=0mm",
            PhaseKind::Protocol,
        )?;
        for k in 0..=40_u64 {
            let step = STEPS + k;
            let at = Stamp::new(step, step as f64 * DT);
            let X = Isometry3::translation(0.0, 0.0, -1e-4 * k as f64);
            rec.fixture_pose(at, 0, Some(&X))?;
            let f = InsertionFrame {
                trial: "tip e=0mm",
                depth: 1e-4 * k as f64,
                insertion_force: 0.01 * k as f64,
                lateral_force: 0.0,
                moment: 0.0,
                tilt: 0.0,
                slip: (k < 40).then_some(1e-6),
                last: k == 40,
            };
            rec.insertion(at, &f)?;
        }
        let end = Stamp::new(STEPS + 41, (STEPS + 41) as f64 * DT);
        rec.fixture_pose(end, 0, None)?;
        rec.fixture_pose(end, 0, None)
    }

    /// Fixtures are named like frames: not `object`, not a link; their triangles index their
    /// vertices; a pose names an existing fixture.
    #[test]
    fn bad_fixtures_are_refused_by_name_and_index() {
        let mut sc = scene();
        sc.fixtures.push(FixtureMesh {
            name: "palm".into(),
            ..FixtureMesh::default()
        });
        let dir = out_dir("bad_fixture");
        let e = Recorder::new(config(&dir), &sc).expect_err("a link's name");
        assert!(
            matches!(
                e,
                RecordError::InvalidName {
                    field: "fixtures",
                    ..
                }
            ),
            "{e:?}"
        );
        sc.fixtures[0] = FixtureMesh {
            name: "hole".into(),
            vertices_X: vec![Point3::origin()],
            triangles: vec![[0, 0, 1]],
        };
        let e = Recorder::new(config(&dir), &sc).expect_err("an index past the vertices");
        assert!(
            matches!(
                e,
                RecordError::IndexOutOfRange {
                    field: "fixtures.triangles",
                    value: 1,
                    ..
                }
            ),
            "{e:?}"
        );
        let mut rec = Recorder::new(config(&dir), &scene()).expect("recorder");
        let e = rec
            .fixture_pose(Stamp::new(0, 0.0), 0, Some(&Isometry3::identity()))
            .expect_err("no fixture 0");
        assert!(
            matches!(e, RecordError::IndexOutOfRange { len: 0, .. }),
            "{e:?}"
        );
    }

    #[test]
    fn recorder_none_writes_nothing_and_accepts_everything() {
        let mut rec = Recorder::none();
        assert!(!rec.wants_step(0));
        assert!(
            !rec.step(&StepFrame::new(Stamp::new(0, 0.0), Isometry3::identity()))
                .expect("step")
        );
        rec.scalar(Stamp::new(0, 0.0), "x", 1.0).expect("scalar");
        rec.report("", "{}").expect("report");
        let files = rec.finish().expect("finish");
        assert_eq!(
            files,
            RecordFiles {
                mcap: None,
                counts: None,
                rrd: None
            }
        );
    }

    #[test]
    fn friction_use_matches_the_cone_angle() {
        // Independent derivation: the force makes angle θ with the inward normal −n̂, and
        // |f_t| / f_n = tan θ; so friction use = tan θ / μ.
        let n = Unit::new_normalize(Vector3::new(0.3, -0.4, 0.8));
        for (theta, mu) in [
            (0.0, 0.5),
            (0.2, 0.5),
            (0.4636476090008061, 0.5),
            (1.0, 0.8),
        ] {
            let (u, _) = draw::orthonormal_pair(&n);
            let f = (-n.into_inner() * f64::cos(theta) + u * f64::sin(theta)) * 3.0;
            let c = ContactSample {
                finger: 0,
                p_WC: Point3::origin(),
                n_W: n,
                f_W: f,
                mu,
                slip: 0.0,
            };
            let angle = f.angle(&(-n.into_inner()));
            let want = angle.tan() / mu;
            let got = c.friction_use().expect("pushing contact");
            assert!(
                (got - want).abs() < 1e-12,
                "θ = {theta}: got {got}, want {want}"
            );
            assert!((c.normal_force() - 3.0 * theta.cos()).abs() < 1e-12);
        }
        let pulling = ContactSample {
            finger: 0,
            p_WC: Point3::origin(),
            n_W: n,
            f_W: n.into_inner(),
            mu: 0.5,
            slip: 0.0,
        };
        assert_eq!(
            pulling.friction_use(),
            None,
            "a pulling contact has no friction use"
        );
    }
}
