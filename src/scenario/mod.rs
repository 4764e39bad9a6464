#![allow(non_snake_case)]
//! Scenarios: a RON file (`scenarios/*.ron`) parsed by serde into the file layer (private to
//! this module: the RON spelling), then validated into a typed [`Scenario`] (STYLE.md: raw
//! config → checked config) whose fields say their units, frames and checked ranges.
//!
//! Every error names the file, the line and column, and the field:
//! `scenarios/cube.ron:12:9: contact.mu: must be finite and ≥ 0, got -0.5`. A field the file
//! does not write (it took its default) is reported, as missing, where its closest enclosing
//! field is written; a RON type error names the field whose value is at the error position
//! (`object.mass: expected a float`). Magnitudes are bounded (the `MAX_*`/`*_RANGE_*`
//! constants) so that absurd but finite inputs are errors here rather than NaNs, hangs or
//! solver failures later.

mod file;
mod locate;
mod mesh;
mod model;
mod validate;

use file::ScenarioFile;
use locate::{byte_at, outline};
use nalgebra::{Isometry3, Point3};
use std::path::{Path, PathBuf};

pub use locate::{FieldLocation, locate, locate_nearest};
pub use mesh::{MeshError, MeshFormat, MeshVertex, read_mesh_vertices};
pub use model::{
    AutoGrasp, ComplianceCenterSpec, Control, DisturbanceProtocol, Grasp, GraspPoint, GraspPoints,
    InsertionProtocol, Outputs, PassCriteria, Protocols, Realization, Scenario, ServoProtocol,
    Shape, SignExpectation, SimSettings, SlipProtocol, SpringSynthesis, StabilityProtocol,
    StiffnessProtocol,
};

/// A scenario error: where (file, line, column, field) and what.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read scenario: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// RON syntax or schema error (unknown field, wrong type, …).
    #[error("{path}:{line}:{col}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// What serde/ron said.
        message: String,
    },
    /// A value that parses but is invalid.
    #[error("{path}:{line}:{col}: {field}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 when the field is absent from the file and a default was invalid).
        line: usize,
        /// 1-based column.
        col: usize,
        /// Dotted field path, e.g. `grasps[0].springs.k_normal`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// No scenario of that name.
    #[error("no scenario `{name}` (looked for {tried:?})")]
    NotFound {
        /// The name asked for.
        name: String,
        /// The paths tried.
        tried: Vec<PathBuf>,
    },
}

/// Number of fingers of the hand; every grasp names one point per finger.
pub const FINGERS: usize = 3;

/// The most trials an insertion protocol's grid may have (lateral × angular errors).
pub const MAX_INSERTION_TRIALS: usize = 400;

/// The fewest fingers a placed grasp may use (thesis §3.3.2: two fingers on parallel faces).
pub const MIN_FINGERS: usize = 2;

/// Most sides of a `Prism`: a hull may have at most [`crate::geometry::MAX_ERODED_PLANES`]
/// face planes (building the simulator's rounded collider is quadratic in parts, see there),
/// and an n-prism has n + 2 faces. The same plane limit applies to the hull of a
/// `Points`/`Mesh` object.
pub const MAX_PRISM_SIDES: usize = crate::geometry::MAX_ERODED_PLANES - 2;
/// Range of every length of an object (primitive parameters, extents of a point set or mesh), m.
pub const OBJECT_SIZE_RANGE_M: (f64, f64) = (1e-3, 10.0);
/// Range of the object mass, kg.
pub const MASS_RANGE_KG: (f64, f64) = (1e-6, 1e4);
/// Largest spring stiffness (normal, tangential, compliance-centre translation), N/m.
pub const MAX_STIFFNESS_N_PER_M: f64 = 1e7;
/// Largest torsional or rotational stiffness, N·m/rad.
pub const MAX_TORSION_N_M_PER_RAD: f64 = 1e3;
/// Largest force (internal grasp force, sustained disturbance, slip ramp maximum), N.
pub const MAX_FORCE_N: f64 = 1e4;
/// Largest moment (sustained disturbance moment), N·m.
pub const MAX_MOMENT_N_M: f64 = 1e3;
/// Largest linear impulse, N·s.
pub const MAX_IMPULSE_N_S: f64 = 1e2;
/// Largest angular impulse, N·m·s.
pub const MAX_ANGULAR_IMPULSE_N_M_S: f64 = 10.0;
/// Largest slip ramp rate, N/s.
pub const MAX_RAMP_RATE_N_PER_S: f64 = 1e4;
/// Largest gravity magnitude, m/s².
pub const MAX_GRAVITY_M_PER_S2: f64 = 1e3;
/// Largest duration of a protocol phase (ramp, settle, average, observe), s.
pub const MAX_DURATION_S: f64 = 100.0;
/// A compliance centre or stiffness reference point must lie within this many object sizes of
/// the object's centre (the synthesis of a centre at 1e300 m does not end).
pub const MAX_CENTER_DISTANCE_SIZES: f64 = 1e3;
/// Smallest translation amplitude of the stiffness and stability protocols, m: the simulator's
/// contact creep (about 1e-8 m over a protocol) makes smaller displacements measure noise.
pub const MIN_TRANSLATION_AMPLITUDE_M: f64 = 1e-6;
/// Smallest rotation amplitude of the stiffness and stability protocols, rad (the creep over
/// the fingertip lever arms).
pub const MIN_ROTATION_AMPLITUDE_RAD: f64 = 1e-5;
/// Largest translation amplitude of the stiffness and stability protocols, in object sizes
/// (the large releases of thesis Cor. 4.3; a released object that moves a tenth of its size
/// from where it was released counts as dropped).
pub const MAX_TRANSLATION_AMPLITUDE_SIZES: f64 = 0.5;
/// Largest rotation amplitude of the stiffness and stability protocols, rad (the large
/// rotations of thesis Cor. 4.3).
pub const MAX_ROTATION_AMPLITUDE_RAD: f64 = 1.5;
/// Longest grasp label (labels name output files).
pub const MAX_LABEL_LEN: usize = 64;

/// The most candidates an `Auto` grasp executes (`Auto(candidates: K)`): each is a full
/// execution with its protocols.
pub const MAX_AUTO_CANDIDATES: usize = 16;
/// Range of the physics time step, s. Above 1 ms the fingers' stiffness servo and the contacts
/// are under-resolved; below 1 µs a run's step count passes [`MAX_RUN_STEPS`] for any protocol.
pub const DT_RANGE_S: (f64, f64) = (1e-6, 1e-3);
/// Smallest contact natural frequency, Hz: Rapier's contact softness (ERP/CFM from the
/// frequency and the step) makes a slower contact take longer than a second to push a
/// penetration out, longer than the protocols' phases, and its CFM overflows as the frequency
/// goes to 0.
pub const MIN_CONTACT_HZ: f64 = 1.0;
/// Largest contact natural frequency times the step, `contact_hz·dt`: at 1000 Rapier's contact
/// is rigid to 0.03% (its ERP `ω·dt/(ω·dt + 2ζ)` is 0.9997), so a stiffer setting changes nothing,
/// and near 1e307 Hz `ω = 2π·f` overflows and its joint motor constraints panic.
pub const MAX_CONTACT_HZ_DT: f64 = 1e3;
/// Largest joint damping ratio of the controller: the modal damping `D = 2ζ√(K M)` of a finger
/// with ζ = 100 has a time constant 200× its natural period, longer than any protocol phase,
/// and a huge ζ overflows D to a non-finite damping.
pub const MAX_DAMPING_RATIO: f64 = 100.0;
/// Range of the controller's stiffness scale (applied to every synthesized spring; the scaled
/// springs must stay within the spring ranges too).
pub const STIFFNESS_SCALE_RANGE: (f64, f64) = (1e-3, 1e3);
/// Smallest spring stiffness (normal, tangential, compliance-centre translation), N/m, after
/// [`Control::stiffness_scale`]: the fingers' set-points are offset by force / stiffness, which
/// at 1 N/m is already metres; the synthesis divides by it (a denormal one overflows).
pub const MIN_STIFFNESS_N_PER_M: f64 = 1.0;
/// Smallest torsional or rotational stiffness, N·m/rad, after [`Control::stiffness_scale`]
/// (as [`MIN_STIFFNESS_N_PER_M`] over a 1 mm lever arm).
pub const MIN_TORSION_N_M_PER_RAD: f64 = 1e-6;
/// Smallest internal grasp force, N: the synthesis' equilibrium tolerance is relative to it
/// (a denormal force made it underflow), and a millinewton is below the contact forces the
/// simulator resolves on a gram-scale object.
pub const MIN_FORCE_N: f64 = 1e-3;
/// Largest Coulomb friction coefficient: a friction cone of half-angle atan(10) = 84° already
/// holds any tangential load the fingers make; a wider one ruins the conditioning of the
/// force-closure and equilibrium solvers (`mu: 1e308` ended as a solver `NumericalError`).
pub const MAX_MU: f64 = 10.0;
/// Largest position of the object in the palm frame or of the palm in the world, m (the hand
/// reaches a few decimetres; the simulator's contact tolerances are absolute, about 1e-6 m,
/// so far from the origin its f64 positions lose them).
pub const MAX_POSITION_M: f64 = 100.0;
/// Largest |angle| of a pose's roll, pitch, yaw, degrees (larger angles are the same rotations,
/// written with fewer correct digits).
pub const MAX_ANGLE_DEG: f64 = 360.0;
/// Largest relative tolerance of the pass criteria: at 1 a measured value of 0 passes.
pub const MAX_REL_TOL: f64 = 1.0;
/// Longest stretch of simulated time the harness spends on one grasp execution (approach
/// 0.15 s, hold 0.05 s, close 0.1 s, settle 0.1 s, release up to 1 s), s, rounded up: the
/// basis of [`Scenario::simulated_seconds`].
pub const GRASP_EXECUTION_MAX_S: f64 = 1.5;
/// Most bisections of the servo-limit protocol's bracket.
pub const MAX_SERVO_BISECTIONS: usize = 10;
/// Most times the servo-limit protocol widens its bracket on each side (by 1.25×) before it
/// gives up on finding the limit near the prediction.
pub const SERVO_WIDENINGS: usize = 6;

/// Longest observation window of a release or disturbance, s: the harness lengthens a short
/// `observe_s` to 8 periods of the grasp's slowest mode, at most this.
pub const MAX_OBSERVE_S: f64 = 3.0;
/// Longest settle of a stiffness ramp, s: the harness lengthens a short `settle_s` to ten time
/// constants of the slowest mode of the fingers on the held object, at most this.
pub const MAX_STIFFNESS_SETTLE_S: f64 = 0.5;
/// Simulated time a release, disturbance or slip ramp adds besides its observation (the ramps
/// out and back and their holds, 0.14 s; the slip hold, 0.2 s), s, rounded up.
pub const PROTOCOL_OVERHEAD_S: f64 = 0.3;
/// Most physics steps one grasp may take ([`Scenario::simulated_seconds`] / dt): about twenty
/// minutes at the 16 000 steps/s the shipped scenarios run at, if a run took all of its bound
/// (the shipped ones take a fifth of it; the cube is accepted down to dt = 1e-5 s).
pub const MAX_RUN_STEPS: f64 = 2e7;
/// Most solver iterations one grasp may take (steps × substeps × PGS iterations), bounding the
/// run time when each step is expensive (about ten minutes at the shipped scenarios' rate).
pub const MAX_SOLVER_ITERATIONS: f64 = 4e8;

impl Scenario {
    /// Resolves a bare name (`pegs`, `pegs.ron`) against `scenarios/` (relative to the current
    /// directory, then to the crate root), or takes an existing path as is.
    pub fn resolve(name: &str) -> Result<PathBuf, ScenarioError> {
        let p = PathBuf::from(name);
        if p.is_file() {
            return Ok(p);
        }
        let file = if name.ends_with(".ron") {
            name.to_string()
        } else {
            format!("{name}.ron")
        };
        let tried = vec![
            PathBuf::from("scenarios").join(&file),
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios")
                .join(&file),
        ];
        tried
            .iter()
            .find(|p| p.is_file())
            .cloned()
            .ok_or_else(|| ScenarioError::NotFound {
                name: name.into(),
                tried,
            })
    }

    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let src = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.into(),
            source,
        })?;
        Self::from_str(&src, path)
    }

    /// Parses and validates scenario source text; `path` is used in messages and to resolve
    /// relative asset paths.
    pub fn from_str(src: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let raw: ScenarioFile = ron::from_str(src).map_err(|e| parse_error(src, path, &e))?;
        validate::validate(raw, path, src)
    }

    /// Parses scenario source text into its file's value tree: serde's data model as JSON,
    /// every default written out (an absent `object.pose` stays absent). Sweeps edit this tree
    /// field by field (`crate::sweep`) and validate it with [`Scenario::from_tree`].
    pub fn file_tree(src: &str, path: &Path) -> Result<serde_json::Value, ScenarioError> {
        let raw: ScenarioFile = ron::from_str(src).map_err(|e| parse_error(src, path, &e))?;
        Ok(serde_json::to_value(&raw).expect("a scenario file serializes"))
    }

    /// Validates a file's value tree (as [`Scenario::file_tree`] gives, edited): it is read as
    /// the file layer (a wrong type or an unknown field is an error naming the field), written
    /// back as RON and validated like a file at `path` (relative asset paths resolve from
    /// there). Errors name the field; their line and column are 0 (the tree has no source).
    pub fn from_tree(tree: &serde_json::Value, path: &Path) -> Result<Scenario, ScenarioError> {
        let raw: ScenarioFile =
            serde_path_to_error::deserialize(tree).map_err(|e| ScenarioError::Invalid {
                path: path.into(),
                line: 0,
                col: 0,
                field: e.path().to_string(),
                message: e.inner().to_string(),
            })?;
        let src = ron::Options::default()
            .to_string_pretty(&raw, ron::ser::PrettyConfig::new().struct_names(true))
            .expect("a scenario file writes as RON");
        Self::from_str(&src, path).map_err(|e| match e {
            ScenarioError::Invalid {
                path,
                field,
                message,
                ..
            } => ScenarioError::Invalid {
                path,
                line: 0,
                col: 0,
                field,
                message,
            },
            ScenarioError::Parse { path, message, .. } => ScenarioError::Parse {
                path,
                line: 0,
                col: 0,
                message,
            },
            other => other,
        })
    }

    /// An upper bound on the simulated time of one grasp, s (the harness' watchdog budget is
    /// derived from it; validation caps it at [`MAX_RUN_STEPS`] steps). It counts every
    /// execution the protocols may start (the first; one fresh grasp per released axis and per
    /// largest-return search axis; one before the disturbances and one before the slip ramp) at
    /// [`GRASP_EXECUTION_MAX_S`], and every protocol phase at its longest: observation windows
    /// at `max(observe_s, MAX_OBSERVE_S)`, [`PROTOCOL_OVERHEAD_S`] per release, disturbance and
    /// slip ramp, one step more per phase for rounding, the slip ramp up to `max_force / rate`.
    /// `--quick` only shortens phases, so the bound holds for it too.
    pub fn simulated_seconds(&self) -> f64 {
        let dt = self.sim.dt;
        // A phase of t seconds takes at most round(t/dt).max(1) ≤ t/dt + 1 steps.
        let phase = |t: f64| t + dt;
        let axes = if self.planar { 3.0 } else { 6.0 };
        let p = &self.protocols;
        let released = p.stability.as_ref().map_or(0.0, |s| {
            if s.axes.is_empty() {
                axes
            } else {
                s.axes.len() as f64
            }
        });
        let servo_trials = p
            .servo
            .as_ref()
            .map_or(0.0, |s| (2 * SERVO_WIDENINGS + 2 + s.bisections) as f64);
        let insertion_trials = p.insertion.as_ref().map_or(0.0, |i| {
            (i.lateral_errors.len() * i.angular_errors.len()) as f64
        });
        // The bracketing releases of a bisected search (`harness::protocols::bracket_limit`:
        // at most 5 each way) and its bisections, each from a fresh grasp.
        let bisected = p.stability.as_ref().map_or(0.0, |s| {
            if s.bisections == 0 {
                0.0
            } else {
                released * (10 + s.bisections) as f64
            }
        });
        let executions = 1.0
            + 2.0 * released
            + bisected
            + f64::from(u8::from(p.disturbance.is_some()))
            + f64::from(u8::from(p.slip.is_some()))
            + servo_trials
            + insertion_trials;
        let mut t = executions * GRASP_EXECUTION_MAX_S;
        if let Some(st) = &p.stiffness {
            let pairs = st.translation.len().min(st.rotation.len()) as f64;
            let per_axis = 4.0 * phase(st.average_s)
                + 4.0 * phase(st.ramp_s)
                + 3.0 * phase(st.settle_s.max(MAX_STIFFNESS_SETTLE_S));
            t += pairs * axes * per_axis;
        }
        let observe = |o: f64| phase(o.max(MAX_OBSERVE_S)) + PROTOCOL_OVERHEAD_S;
        if let Some(st) = &p.stability {
            t += (released * (1.0 + st.doublings as f64) + bisected) * observe(st.observe_s);
        }
        if let Some(d) = &p.disturbance {
            t += 4.0 * observe(d.observe_s);
        }
        if let Some(sl) = &p.slip {
            t += phase(sl.max_force / sl.rate_n_per_s) + PROTOCOL_OVERHEAD_S;
        }
        if let Some(i) = &p.insertion {
            // A trial ends when the hole has travelled twice the distance to the target.
            t += insertion_trials
                * (phase(2.0 * (i.gap + i.target_depth) / i.speed) + PROTOCOL_OVERHEAD_S);
        }
        if let Some(s) = &p.servo {
            // A trial watches at least 30 servo periods (`harness::run::SERVO_TRIAL_TICKS`).
            let ticks = 30.0 / self.control.servo_rate_hz;
            t += servo_trials * observe(s.observe_s.max(ticks));
        }
        t
    }
}

/// A RON parse error, with the dotted path of the field whose value is at the error position
/// (`object.mass: expected a float`) and, for a missing required field, the position of the
/// struct that lacks it.
fn parse_error(src: &str, path: &Path, e: &ron::error::SpannedError) -> ScenarioError {
    let at = byte_at(src, e.span.start.line, e.span.start.col);
    let o = outline(src, Some(at));
    let here = o.path_at_stop.unwrap_or_default();
    let group = o.group_at_stop.unwrap_or_default();
    let join = |a: &str, b: &str| {
        if a.is_empty() {
            b.to_string()
        } else {
            format!("{a}.{b}")
        }
    };
    use ron::error::Error as E;
    let (field, message) = match &e.code {
        E::MissingStructField { field, .. } => (
            join(&group, field),
            "is required but missing from the file".to_string(),
        ),
        E::ExpectedFloat => (here, "expected a float (e.g. `0.5`)".into()),
        E::ExpectedInteger => (here, "expected an integer".into()),
        E::ExpectedBoolean => (here, "expected a boolean (`true` or `false`)".into()),
        E::ExpectedString | E::ExpectedStringEnd => {
            (here, "expected a string in double quotes".into())
        }
        E::ExpectedOption => (
            here,
            "expected an option: write `Some(value)` or `None`".into(),
        ),
        E::ExpectedArray => (here, "expected a list `[…]`".into()),
        other => (here, other.to_string()),
    };
    // A missing field is reported where its struct is written.
    let (line, col) = match &e.code {
        E::MissingStructField { .. } => locate_nearest(src, &field)
            .map_or((e.span.start.line, e.span.start.col), |l| (l.line, l.col)),
        _ => (e.span.start.line, e.span.start.col),
    };
    ScenarioError::Parse {
        path: path.into(),
        line,
        col,
        message: if field.is_empty() {
            message
        } else {
            format!("{field}: {message}")
        },
    }
}

/// The object's position in H as a point.
pub fn origin(x: &Isometry3<f64>) -> Point3<f64> {
    Point3::from(x.translation.vector)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use nalgebra::Vector3;

    const MINIMAL: &str = r#"(
    name: "t",
    object: (shape: Cube(side: 0.04), mass: 0.1),
    contact: (model: HardFinger, mu: 0.8),
    grasps: [(
        points: [(face: "+x"), (face: "-x"), (face: "+y")],
        internal_force: 1.0,
        springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0),
    )],
)"#;

    #[test]
    fn minimal_scenario_validates() {
        let s = Scenario::from_str(MINIMAL, Path::new("t.ron")).expect("valid");
        assert_eq!(s.grasps[0].points.placed().len(), 3);
        assert_eq!(s.contact, ContactModel::HardFinger { mu: 0.8 });
    }

    /// A planar object moves in its plane, which the simulator locks by world axes: the
    /// plane must be normal to one (here tilted 30° about x by the object's pose).
    #[test]
    fn a_planar_object_lies_in_a_world_plane() {
        let planar = MINIMAL.replace("mass: 0.1)", "mass: 0.1, planar: true)");
        Scenario::from_str(&planar, Path::new("t.ron")).expect("the identity poses are aligned");
        let tilted = planar.replace(
            "planar: true)",
            "planar: true, pose: (position: (0.0, 0.0, 0.1), rpy_deg: (30.0, 0.0, 0.0)))",
        );
        assert_names(
            &err_of(&tilted),
            "object.planar",
            &["world axis", "(0.0000, -0.5000, 0.8660)"],
        );
        let turned = planar.replace(
            "planar: true)",
            "planar: true, pose: (position: (0.0, 0.0, 0.1), rpy_deg: (90.0, 30.0, 0.0)))",
        );
        Scenario::from_str(&turned, Path::new("t.ron")).expect("the plane normal along world y");
    }

    #[test]
    fn unknown_field_names_line_and_column() {
        let src = MINIMAL.replace("mu: 0.8", "frction: 0.8");
        let e = Scenario::from_str(&src, Path::new("t.ron")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("t.ron:4:"), "{msg}");
        assert!(msg.contains("frction"), "{msg}");
    }

    #[test]
    fn negative_mu_names_the_field_and_line() {
        let src = MINIMAL.replace("mu: 0.8", "mu: -0.5");
        let e = Scenario::from_str(&src, Path::new("t.ron")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("t.ron:4:"), "{msg}");
        assert!(msg.contains("contact.mu"), "{msg}");
        let src = MINIMAL.replace("k_normal: 1000.0", "k_normal: NaN");
        let msg = Scenario::from_str(&src, Path::new("t.ron"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("grasps[0].springs.k_normal") && msg.starts_with("t.ron:8:"),
            "{msg}"
        );
    }

    /// The insertion protocol: defaults filled, lengths against the object's size, the
    /// target within the hole, at least one error per list, the grid capped, and no holding.
    #[test]
    fn insertion_protocols_are_validated_field_by_field() {
        let ins = |body: &str| {
            MINIMAL.replace(
                "\n)",
                &format!("\n    protocols: (insertion: Some(({body}))),\n)"),
            )
        };
        let ok = "tip_O: (0.0, 0.0, 0.02), axis_O: (0.0, 0.0, 2.0), hole_side: 0.041, depth: 0.03, \
                  target_depth: 0.01, max_force: 1.5, lateral_errors: [0.0, 0.002], angular_errors_deg: [1.0]";
        let s = Scenario::from_str(&ins(ok), Path::new("t.ron")).expect("valid");
        let p = s.protocols.insertion.expect("insertion");
        assert_eq!(
            (p.gap, p.speed, p.mu, p.chamfer_width),
            (0.002, 0.02, 0.2, 0.0)
        );
        assert!((p.chamfer_angle - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert_eq!(p.axis_O.into_inner(), Vector3::z());
        assert!((p.angular_errors[0] - 1f64.to_radians()).abs() < 1e-15);
        for (from, to, field) in [
            (
                "target_depth: 0.01",
                "target_depth: 0.05",
                "protocols.insertion.target_depth",
            ),
            (
                "hole_side: 0.041",
                "hole_side: -1.0",
                "protocols.insertion.hole_side",
            ),
            (
                "lateral_errors: [0.0, 0.002]",
                "lateral_errors: []",
                "protocols.insertion.lateral_errors",
            ),
            (
                "angular_errors_deg: [1.0]",
                "angular_errors_deg: [45.0]",
                "protocols.insertion.angular_errors_deg[0]",
            ),
            (
                "axis_O: (0.0, 0.0, 2.0)",
                "axis_O: (0.0, 0.0, 0.0)",
                "protocols.insertion.axis_O",
            ),
            (
                "max_force: 1.5",
                "max_force: NaN",
                "protocols.insertion.max_force",
            ),
        ] {
            assert!(ok.contains(from), "{from}");
            assert_names(&err_of(&ins(&ok.replace(from, to))), field, &[]);
        }
        let many = ok.replace(
            "lateral_errors: [0.0, 0.002]",
            &format!("lateral_errors: [{}]", vec!["0.0"; 401].join(", ")),
        );
        assert_names(
            &err_of(&ins(&many)),
            "protocols.insertion.lateral_errors",
            &["401 trials"],
        );
        let held = ins(ok).replace("mass: 0.1)", "mass: 0.1, hold_in_fixture: true)");
        assert_names(&err_of(&held), "protocols.insertion", &["hold_in_fixture"]);
    }

    #[test]
    fn wrong_finger_count_is_rejected() {
        let one = MINIMAL.replace(r#", (face: "-x"), (face: "+y")"#, "");
        let msg = err_of(&one);
        assert!(
            msg.contains("grasps[0].points") && msg.contains("2 to 3 grasp points, got 1"),
            "{msg}"
        );
        // Two points: which fingers take them must be said, one distinct finger per point.
        let two = MINIMAL.replace(r#", (face: "+y")"#, "");
        let msg = err_of(&two);
        assert!(
            msg.contains("grasps[0].fingers") && msg.contains("say which fingers"),
            "{msg}"
        );
        let with_fingers =
            |f: &str| two.replace("internal_force", &format!("fingers: {f}, internal_force"));
        let s = Scenario::from_str(&with_fingers("[0, 2]"), Path::new("t.ron")).expect("valid");
        assert_eq!(s.grasps[0].fingers, vec![0, 2]);
        for (f, field, part) in [
            ("[0]", "grasps[0].fingers", "1 fingers for 2 points"),
            ("[0, 3]", "grasps[0].fingers[1]", "fingers are 0 to 2"),
            ("[2, 2]", "grasps[0].fingers[1]", "listed twice"),
        ] {
            assert_names(&err_of(&with_fingers(f)), field, &[part]);
        }
        // Three points default to fingers 0, 1, 2; `Auto` chooses its own order.
        let s = Scenario::from_str(MINIMAL, Path::new("t.ron")).expect("valid");
        assert_eq!(s.grasps[0].fingers, vec![0, 1, 2]);
        let auto = MINIMAL.replace(GRASP, "points: Auto, fingers: [0, 1, 2],");
        assert_names(&err_of(&auto), "grasps[0].fingers", &["remove `fingers`"]);
    }

    /// Validates `src` (as `t.ron`) and returns the error message.
    fn err_of(src: &str) -> String {
        match Scenario::from_str(src, Path::new("t.ron")) {
            Ok(_) => panic!("expected an error for:\n{src}"),
            Err(e) => e.to_string(),
        }
    }

    /// Asserts the message names `field` at a real position (`t.ron:L:C:` with L ≥ 1) and
    /// contains every `part`.
    fn assert_names(msg: &str, field: &str, parts: &[&str]) {
        let rest = msg
            .strip_prefix("t.ron:")
            .unwrap_or_else(|| panic!("{msg}"));
        let line: usize = rest
            .split(':')
            .next()
            .and_then(|l| l.parse().ok())
            .unwrap_or(0);
        assert!(line >= 1, "no line in: {msg}");
        assert!(
            msg.contains(&format!(": {field}: ")),
            "field {field} not named in: {msg}"
        );
        for p in parts {
            assert!(msg.contains(p), "{p:?} not in: {msg}");
        }
    }

    /// The line (1-based) of the first occurrence of `needle` in `src`.
    fn line_of(src: &str, needle: &str) -> usize {
        src[..src
            .find(needle)
            .unwrap_or_else(|| panic!("{needle} not in source"))]
            .matches('\n')
            .count()
            + 1
    }

    fn with(replace: &str, by: &str) -> String {
        assert!(MINIMAL.contains(replace), "{replace} not in MINIMAL");
        MINIMAL.replace(replace, by)
    }

    const GRASP: &str = r#"points: [(face: "+x"), (face: "-x"), (face: "+y")],"#;

    #[test]
    fn labels_that_are_not_plain_file_name_parts_are_rejected() {
        for bad in [
            "../../x",
            "a/b",
            r"a\\b",
            "",
            "a..b",
            "tab\there",
            "µ",
            "new\nline",
        ] {
            let src = with(GRASP, &format!("label: \"{bad}\", {GRASP}"));
            let msg = err_of(&src);
            assert_names(&msg, "grasps[0].label", &["label names output files"]);
            assert!(
                msg.starts_with(&format!("t.ron:{}:", line_of(&src, "label:"))),
                "{msg}"
            );
        }
        for good in ["outside-in", "v1.2 grasp_A"] {
            let src = with(GRASP, &format!("label: \"{good}\", {GRASP}"));
            let s = Scenario::from_str(&src, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.grasps[0].label, good);
        }
    }

    #[test]
    fn duplicate_labels_are_rejected_even_when_defaulted() {
        let g = r#"(points: [(face: "+x"), (face: "-x"), (face: "+y")], internal_force: 1.0,
        springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0))"#;
        let two = |a: &str, b: &str| {
            let (ga, gb) = (
                g.replacen('(', &format!("({a}"), 1),
                g.replacen('(', &format!("({b}"), 1),
            );
            format!(
                "(name: \"t\", object: (shape: Cube(side: 0.04), mass: 0.1),\n contact: (model: \
                 HardFinger, mu: 0.8),\n grasps: [{ga},\n {gb}])"
            )
        };
        let src = two(r#"label: "A", "#, r#"label: "a", "#);
        assert_names(&err_of(&src), "grasps[1].label", &["grasps[0]", "\"a\""]);
        let src = two("", "");
        let msg = err_of(&src);
        assert_names(&msg, "grasps[1].label", &["missing", "\"grasp\""]);
        // Reported at the second grasp, the nearest written enclosing field.
        let at = src.rfind("(points").expect("grasp");
        let line = src[..at].matches('\n').count() + 1;
        assert!(msg.starts_with(&format!("t.ron:{line}:")), "{msg}");
        Scenario::from_str(
            &two(r#"label: "a", "#, r#"label: "b", "#),
            Path::new("t.ron"),
        )
        .unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn prism_sides_are_bounded_by_the_simulators_plane_limit() {
        let sides = |n: &str| {
            with(
                "Cube(side: 0.04)",
                &format!("Prism(sides: {n}, circumradius: 0.02, height: 0.04)"),
            )
        };
        let over = (MAX_PRISM_SIDES + 1).to_string();
        for n in ["2", over.as_str(), "2000000"] {
            assert_names(
                &err_of(&sides(n)),
                "object.shape.sides",
                &[
                    &format!("got {n}"),
                    &format!("3..={MAX_PRISM_SIDES}"),
                    "n + 2 faces",
                ],
            );
        }
        assert_eq!(MAX_PRISM_SIDES + 2, crate::geometry::MAX_ERODED_PLANES);
        let ok = with(
            GRASP,
            r#"points: [(face: "side0"), (face: "side42"), (face: "side84")],"#,
        );
        let ok = ok.replace(
            "Cube(side: 0.04)",
            &format!("Prism(sides: {MAX_PRISM_SIDES}, circumradius: 0.02, height: 0.04)"),
        );
        Scenario::from_str(&ok, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn a_point_hull_with_too_many_face_planes_is_rejected_with_the_count() {
        // n points on a sphere (Fibonacci lattice): a hull of 2n − 4 triangular faces.
        let points = |n: usize| {
            let mut s = String::new();
            for k in 0..n {
                let z = 1.0 - (2 * k + 1) as f64 / n as f64;
                let t = k as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                let r = (1.0 - z * z).sqrt();
                s.push_str(&format!(
                    "({}, {}, {}), ",
                    0.02 * r * t.cos(),
                    0.02 * r * t.sin(),
                    0.02 * z
                ));
            }
            with("Cube(side: 0.04)", &format!("Points(points: [{s}])"))
        };
        let limit = crate::geometry::MAX_ERODED_PLANES;
        let over = limit / 2 + 3;
        let msg = err_of(&points(over));
        assert_names(
            &msg,
            "object.shape",
            &[&format!("{} face planes", 2 * over - 4), &limit.to_string()],
        );
        let ok = points(400).replace(
            GRASP,
            r#"points: [(face: "+z"), (face: "+x"), (face: "-x")],"#,
        );
        Scenario::from_str(&ok, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn every_shape_parameter_must_be_a_finite_positive_length() {
        let cases = [
            ("Box(size: (NaN, 0.04, 0.04))", "object.shape.size", "NaN"),
            (
                "Box(size: (0.04, inf, 0.04))",
                "object.shape.size",
                "component 1",
            ),
            (
                "Box(size: (0.04, 0.04, -1.0))",
                "object.shape.size",
                "component 2",
            ),
            ("Cube(side: 1e300)", "object.shape.side", "1e300"),
            ("Cube(side: 1e-300)", "object.shape.side", "1e-300"),
            (
                "SquarePeg(side: 0.04, length: NaN)",
                "object.shape.length",
                "NaN",
            ),
            (
                "Prism(sides: 6, circumradius: 0.0, height: 0.04)",
                "object.shape.circumradius",
                "got 0",
            ),
            (
                "Prism(sides: 6, circumradius: 0.02, height: 20.0)",
                "object.shape.height",
                "20",
            ),
            ("Tetrahedron(edge: -inf)", "object.shape.edge", "-inf"),
            (
                "TriangularPrism(edge: 0.05, height: NaN)",
                "object.shape.height",
                "NaN",
            ),
            (
                "TriangularRing(outer_edge: 0.1, inner_edge: NaN, height: 0.04)",
                "object.shape.inner_edge",
                "NaN",
            ),
            (
                "TriangularRing(outer_edge: 0.1, inner_edge: 0.2, height: 0.04)",
                "object.shape.inner_edge",
                "smaller",
            ),
            (
                r#"Mesh(path: "tests/fixtures/meshes/cube40mm.obj", scale: NaN)"#,
                "object.shape.scale",
                "NaN",
            ),
        ];
        for (shape, field, part) in cases {
            let src = with("Cube(side: 0.04)", shape);
            assert_names(&err_of(&src), field, &[part]);
        }
    }

    #[test]
    fn a_mesh_scale_that_overflows_or_leaves_the_size_range_names_the_scale() {
        let mesh = |scale: &str| {
            with(
                "Cube(side: 0.04)",
                &format!(r#"Mesh(path: "tests/fixtures/meshes/cube40mm.obj", scale: {scale})"#),
            )
        };
        // 20 × 1e307 overflows.
        assert_names(
            &err_of(&mesh("1e307")),
            "object.shape.scale",
            &["overflows", "OBJ line 2"],
        );
        assert_names(
            &err_of(&mesh("1e300")),
            "object.shape.scale",
            &["bounding box", "millimetres"],
        );
        assert_names(
            &err_of(&mesh("1e-300")),
            "object.shape.scale",
            &["bounding box"],
        );
        let s = Scenario::from_str(&mesh("0.001"), Path::new("t.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(&s.shape, Shape::Points { points } if points.len() == 8));
    }

    #[test]
    fn obj_meshes_use_every_vertex_line_and_report_the_obj_line() {
        let mesh = |file: &str| {
            with(
                "Cube(side: 0.04)",
                &format!(r#"Mesh(path: "tests/fixtures/meshes/{file}", scale: 0.001)"#),
            )
        };
        let s = Scenario::from_str(&mesh("cube40mm_vertices_only.obj"), Path::new("t.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
        let Shape::Points { points } = &s.shape else {
            panic!("a mesh becomes points")
        };
        assert_eq!(points.len(), 8);
        assert!(
            points.iter().all(|p| [p.x, p.y, p.z]
                .iter()
                .all(|c| (c.abs() - 0.02).abs() < 1e-15)),
            "{points:?}"
        );
        assert_names(
            &err_of(&mesh("nan_on_line_3.obj")),
            "object.shape.path",
            &["OBJ line 3", "not finite"],
        );
    }

    #[test]
    fn directions_are_checked_with_a_scaled_norm_and_stored_as_unit_vectors() {
        let slip = |d: &str| {
            with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: None, slip: Some((direction_O: {d}, rate_n_per_s: 5.0, max_force: 3.0))),"
                ),
            )
        };
        let unit = |d: &str| {
            let s = Scenario::from_str(&slip(d), Path::new("t.ron"))
                .unwrap_or_else(|e| panic!("{d}: {e}"));
            let d = s.protocols.slip.expect("slip").direction_O;
            (d.x, d.y, d.z)
        };
        let r = 1.0 / 3f64.sqrt();
        let u = unit("(1e300, 1e300, 1e300)");
        assert!(
            (u.0 - r).abs() < 1e-15 && (u.1 - r).abs() < 1e-15 && (u.2 - r).abs() < 1e-15,
            "{u:?}"
        );
        assert_eq!(unit("(0.0, 0.0, 5e-324)"), (0.0, 0.0, 1.0));
        assert_eq!(unit("(0.0, -2.0, 0.0)"), (0.0, -1.0, 0.0));
        for bad in ["(0.0, 0.0, 0.0)", "(NaN, 0.0, 1.0)", "(inf, 0.0, 0.0)"] {
            assert_names(&err_of(&slip(bad)), "protocols.slip.direction_O", &[]);
        }
        let dist = |axis: &str| {
            with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: None, disturbance: Some((direction_O: (1e300, 0.0, 0.0), impulse_n_s: 1e-3, sustained_n: 0.1, moment_axis_O: Some({axis}), sustained_n_m: 1e-3, observe_s: 0.1))),"
                ),
            )
        };
        let s = Scenario::from_str(&dist("(0.0, 0.0, 5e-324)"), Path::new("t.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
        let d = s.protocols.disturbance.expect("disturbance");
        let axis = d.moment_axis_O.map(|a| (a.x, a.y, a.z));
        let dir = d.direction_O;
        assert_eq!(
            ((dir.x, dir.y, dir.z), axis),
            ((1.0, 0.0, 0.0), Some((0.0, 0.0, 1.0)))
        );
        assert_names(
            &err_of(&dist("(0.0, 0.0, 0.0)")),
            "protocols.disturbance.moment_axis_O",
            &["non-zero"],
        );
    }

    /// The typed unit directions carry the rounding the pipeline used when directions were
    /// tuples (the validated unit vector, normalized once more on use), bit for bit.
    #[test]
    fn typed_directions_keep_the_pipelines_rounding() {
        for d in [
            (1.0, 2.0, 3.0),
            (0.3, -0.7, 0.1),
            (1e300, 1e300, 1e300),
            (-5.0, 1e-3, 7.0),
        ] {
            let src = with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: None, slip: Some((direction_O: ({:?}, {:?}, {:?}), rate_n_per_s: 5.0, max_force: 3.0))),",
                    d.0, d.1, d.2
                ),
            );
            let s = Scenario::from_str(&src, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
            let v: Vector3<f64> = Vector3::new(d.0, d.1, d.2);
            let u = v / v.amax();
            let before = (u / u.norm()).normalize();
            let now = s.protocols.slip.expect("slip").direction_O.into_inner();
            assert_eq!(now, before, "{d:?}");
        }
    }

    /// The typed values of the minimal scenario: the defaults of every absent section, the
    /// springs as written, the compliance centre as a point.
    #[test]
    fn absent_sections_take_the_file_defaults_as_typed_values() {
        let s = Scenario::from_str(MINIMAL, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.shape, Shape::Cube { side: 0.04 });
        let c = file::ControlFile::default();
        assert_eq!(
            (
                s.control.servo_rate_hz,
                s.control.stiffness_scale,
                s.control.damping_ratio,
                s.control.geometric_correction
            ),
            (
                c.servo_rate_hz,
                c.stiffness_scale,
                c.damping_ratio,
                c.geometric_correction
            )
        );
        let d = file::SimFile::default();
        assert_eq!(
            s.sim,
            SimSettings {
                dt: d.dt,
                gravity: Vector3::new(d.gravity.0, d.gravity.1, d.gravity.2),
                substeps: d.substeps,
                pgs_iterations: d.pgs_iterations,
                contact_hz: d.contact_hz,
                finger_links_collide: d.finger_links_collide,
            }
        );
        assert_eq!(s.protocols.stiffness, Some(StiffnessProtocol::default()));
        assert_eq!(
            (
                &s.protocols.stability,
                &s.protocols.slip,
                &s.protocols.disturbance
            ),
            (&None, &None, &None)
        );
        assert_eq!(StiffnessProtocol::default().translation, vec![2e-5]);
        let (p, o) = (file::PassFile::default(), file::OutputsFile::default());
        assert_eq!(
            (
                s.pass.eigen_rel_tol,
                s.pass.slip_onset_rel_tol,
                s.pass.growth_rate_rel_tol
            ),
            (p.eigen_rel_tol, p.slip_onset_rel_tol, p.growth_rate_rel_tol)
        );
        assert_eq!(
            (s.outputs.record, s.outputs.svg, s.outputs.decimation),
            (o.record, o.svg, o.decimation)
        );
        assert_eq!(
            s.grasps[0].springs,
            SpringSynthesis::PerContact {
                k_normal: 1000.0,
                k_tangent: 1000.0,
                k_torsion: None
            }
        );
        let cc = with(
            "springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0)",
            "springs: ComplianceCenter(center_O: (0.0, 0.001, 0.02), k_translation: 300.0, k_rotation: 0.3)",
        );
        let s = Scenario::from_str(&cc, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            s.grasps[0].springs,
            SpringSynthesis::ComplianceCenter(ComplianceCenterSpec {
                center_O: Point3::new(0.0, 0.001, 0.02),
                k_translation: 300.0,
                k_rotation: 0.3,
            })
        );
    }

    #[test]
    fn stability_axes_must_be_distinct_and_in_range() {
        let axes = |a: &str| {
            with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stability: Some((translation: 2e-4, rotation: 4e-3, observe_s: 0.3, axes: {a}))),"
                ),
            )
        };
        assert_names(
            &err_of(&axes("[0, 6]")),
            "protocols.stability.axes[1]",
            &["axis 6"],
        );
        assert_names(
            &err_of(&axes("[5, 2, 5]")),
            "protocols.stability.axes[2]",
            &["twice", "axes[0]"],
        );
        Scenario::from_str(&axes("[0, 5]"), Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn protocol_amplitudes_below_the_noise_floor_are_rejected() {
        let st = |t: &str, r: &str| {
            with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: Some((translation: [2e-5, {t}], rotation: [4e-4, {r}], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05)), stability: Some((translation: {t}, rotation: {r}, observe_s: 0.3))),"
                ),
            )
        };
        assert_names(
            &err_of(&st("1e-7", "4e-4")),
            "protocols.stiffness.translation[1]",
            &["creep", "1e-7"],
        );
        assert_names(
            &err_of(&st("2e-5", "1e-6")),
            "protocols.stiffness.rotation[1]",
            &["creep"],
        );
        assert_names(
            &err_of(&st("1.0", "4e-4")),
            "protocols.stiffness.translation[1]",
            &["object sizes"],
        );
        let stab = st("2e-5", "4e-4")
            .replace("translation: 2e-5, rotation", "translation: 5e-7, rotation");
        assert_names(
            &err_of(&stab),
            "protocols.stability.translation",
            &["creep"],
        );
        Scenario::from_str(&st("1e-6", "1e-5"), Path::new("t.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn holding_in_the_fixture_contradicts_the_releasing_protocols() {
        let held = |p: &str| {
            with(
                "mass: 0.1)",
                &format!("mass: 0.1, hold_in_fixture: true),\n    protocols: ({p}),"),
            )
            .replace("),,", "),")
        };
        let slip = "slip: Some((direction_O: (0.0, 0.0, 1.0), rate_n_per_s: 5.0, max_force: 3.0))";
        let dist = "disturbance: Some((direction_O: (1.0, 0.0, 0.0), impulse_n_s: 2e-3, sustained_n: 0.3, observe_s: 0.3))";
        assert_names(
            &err_of(&held(slip)),
            "protocols.slip",
            &["object.hold_in_fixture"],
        );
        assert_names(
            &err_of(&held(dist)),
            "protocols.disturbance",
            &["object.hold_in_fixture"],
        );
        let stiff = "stiffness: Some((translation: [2e-5], rotation: [4e-4], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05))";
        Scenario::from_str(&held(stiff), Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn control_fields_default_one_by_one() {
        let src = with(
            "contact: (model: HardFinger, mu: 0.8),",
            "contact: (model: HardFinger, mu: 0.8),\n    control: (servo_rate_hz: 500.0),",
        );
        let s = Scenario::from_str(&src, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
        let d = file::ControlFile::default();
        assert_eq!(s.control.servo_rate_hz, 500.0);
        assert_eq!(
            (
                s.control.stiffness_scale,
                s.control.damping_ratio,
                s.control.geometric_correction
            ),
            (d.stiffness_scale, d.damping_ratio, d.geometric_correction)
        );
    }

    #[test]
    fn an_absent_field_is_reported_missing_at_its_nearest_written_parent() {
        // k_tangent is absent in grasp 0 but written in grasp 1: the position must be grasp 0's
        // `springs`, not grasp 1's `k_tangent`.
        let src = r#"(
    name: "t",
    object: (shape: Cube(side: 0.04), mass: 0.1),
    contact: (model: HardFinger, mu: 0.8),
    grasps: [
        (label: "a", points: [(face: "+x"), (face: "-x"), (face: "+y")], internal_force: 1.0,
            springs: PerContact(k_normal: 1000.0)),
        (label: "b", points: [(face: "+x"), (face: "-x"), (face: "+y")], internal_force: 1.0,
            springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0)),
    ],
)"#;
        let msg = err_of(src);
        assert_names(&msg, "grasps[0].springs.k_tangent", &["missing"]);
        assert!(msg.starts_with("t.ron:7:13:"), "{msg}");
        assert!(!msg.contains("got 0"), "{msg}");
        let src = with(
            "contact: (model: HardFinger, mu: 0.8),",
            "contact: (model: HardFinger, mu: 0.8),\n    protocols: (disturbance: Some((direction_O: (0.0, 0.0, 1.0), impulse_n_s: 2e-3, sustained_n: 0.3, sustained_n_m: 1.5e-3, observe_s: 0.3))),",
        );
        let msg = err_of(&src);
        assert_names(&msg, "protocols.disturbance.moment_axis_O", &["missing"]);
        assert!(
            msg.starts_with(&format!("t.ron:{}:", line_of(&src, "disturbance:"))),
            "{msg}"
        );
    }

    #[test]
    fn ron_type_errors_name_the_field() {
        let cases = [
            (
                "mass: 0.1",
                r#"mass: "0.1""#,
                "object.mass",
                "expected a float",
            ),
            (
                "mass: 0.1",
                "mass: 0.1, planar: 1",
                "object.planar",
                "expected a boolean",
            ),
            (
                r#"(face: "+y")"#,
                "(face: 3)",
                "grasps[0].points[2].face",
                "expected a string",
            ),
            (
                "k_tangent: 1000.0)",
                "k_tangent: 1000.0, k_torsion: 0.05)",
                "grasps[0].springs.k_torsion",
                "Some(",
            ),
            (
                "internal_force: 1.0,",
                "internal_force: true,",
                "grasps[0].internal_force",
                "expected a float",
            ),
        ];
        for (from, to, field, part) in cases {
            let src = with(from, to);
            let msg = err_of(&src);
            assert_names(&msg, field, &[part]);
            let line = line_of(&src, to.split(':').next().unwrap_or(to));
            assert!(msg.starts_with(&format!("t.ron:{line}:")), "{msg}");
        }
        // A missing required field: named in full, at the struct that lacks it.
        let msg = err_of(&with("mass: 0.1", "planar: false"));
        assert_names(&msg, "object.mass", &["required"]);
        assert!(msg.starts_with("t.ron:3:"), "{msg}");
    }

    #[test]
    fn absurd_magnitudes_are_rejected_at_validation() {
        let cases = [
            (
                "k_normal: 1000.0",
                "k_normal: 1e300",
                "grasps[0].springs.k_normal",
                "1e7",
            ),
            (
                "k_tangent: 1000.0",
                "k_tangent: 1e8",
                "grasps[0].springs.k_tangent",
                "1e7",
            ),
            (
                "internal_force: 1.0",
                "internal_force: 1e5",
                "grasps[0].internal_force",
                "1e4",
            ),
            ("mass: 0.1", "mass: 1e300", "object.mass", "1e300"),
            ("mass: 0.1", "mass: 1e-7", "object.mass", "1e-6"),
            (
                "contact: (model: HardFinger, mu: 0.8),",
                "contact: (model: HardFinger, mu: 0.8),\n    sim: (gravity: (0.0, 0.0, -1e300)),",
                "sim.gravity",
                "1e3",
            ),
            (
                "springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0)",
                "springs: ComplianceCenter(center_O: (0.0, 0.0, 1e300), k_translation: 300.0, k_rotation: 0.3)",
                "grasps[0].springs.center_O",
                "object sizes",
            ),
            (
                "springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0)",
                "springs: ComplianceCenter(center_O: (0.0, 0.0, 0.02), k_translation: 300.0, k_rotation: 1e4)",
                "grasps[0].springs.k_rotation",
                "N·m/rad",
            ),
            (
                "contact: (model: HardFinger, mu: 0.8),",
                "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: Some((translation: [2e-5], rotation: [4e-4], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05, reference_O: Some((1e300, 0.0, 0.0))))),",
                "protocols.stiffness.reference_O",
                "object sizes",
            ),
        ];
        for (from, to, field, part) in cases {
            assert_names(&err_of(&with(from, to)), field, &[part]);
        }
        // Soft fingers: the torsional spring is bounded too.
        let soft = with(
            "model: HardFinger, mu: 0.8",
            "model: SoftFinger, mu: 0.8, mu_t: 0.005",
        )
        .replace(
            "k_tangent: 1000.0)",
            "k_tangent: 1000.0, k_torsion: Some(1e4))",
        );
        assert_names(&err_of(&soft), "grasps[0].springs.k_torsion", &["1000]"]);
    }

    /// `MINIMAL` with `extra` sections after `contact`.
    fn with_sections(extra: &str) -> String {
        let c = "contact: (model: HardFinger, mu: 0.8),";
        with(c, &format!("{c}\n    {extra}"))
    }

    /// Each case: (scenario text, field, parts of the message: the bound and the reason).
    fn assert_cases(cases: &[(String, &str, &[&str])]) {
        for (src, field, parts) in cases {
            assert_names(&err_of(src), field, parts);
        }
    }

    /// Class "validation accepts values the simulator cannot take": each numeric field is
    /// bounded by what the physics takes, and the derived quantities (contact frequency vs the
    /// step rate, the run's step count, the slip ramp's duration) are checked before the first
    /// step. Before, `contact_hz: 1e308` panicked in Rapier, `dt: 1e-300` hung, and
    /// `damping_ratio: 1e308` reached the hand as a non-finite damping.
    #[test]
    fn values_the_simulator_cannot_take_are_rejected_with_their_bound() {
        let slow_slip = "protocols: (slip: Some((direction_O: (0.0, 0.0, 1.0), rate_n_per_s: 1e-300, max_force: 3.0))),";
        let long = "protocols: (stability: Some((translation: 2e-4, rotation: 4e-3, observe_s: 100.0, doublings: 10))),";
        let cases: Vec<(String, &str, &[&str])> = vec![
            (
                with_sections("sim: (contact_hz: 1e308),"),
                "sim.contact_hz",
                &["[1, 1e6] Hz", "1e308", "step rate"],
            ),
            (
                with_sections("sim: (contact_hz: 1e-300),"),
                "sim.contact_hz",
                &["[1, 1e6] Hz"],
            ),
            (
                with_sections("sim: (dt: 1e-300),"),
                "sim.dt",
                &["[1e-6, 0.001] s"],
            ),
            (
                with_sections("control: (damping_ratio: 1e308),"),
                "control.damping_ratio",
                &["[0, 100]", "1e308"],
            ),
            (
                with_sections(&format!("sim: (dt: 1e-4),\n    {long}")),
                "sim.dt",
                &["2e7 steps", "per grasp"],
            ),
            (
                with_sections(&format!(
                    "sim: (substeps: 64, pgs_iterations: 256),\n    {long}"
                )),
                "sim.dt",
                &["4e8", "solver iterations"],
            ),
            (
                with_sections(slow_slip),
                "protocols.slip.rate_n_per_s",
                &["100 s", "max_force"],
            ),
            (
                with_sections(
                    "protocols: (stiffness: Some((translation: [2e-5], rotation: [4e-4], ramp_s: 1e-300, settle_s: 0.1, average_s: 0.05))),",
                ),
                "protocols.stiffness.ramp_s",
                &["[0.001, 100] s"],
            ),
            (
                with(
                    "mass: 0.1",
                    "mass: 0.1, pose: (position: (0.0, 0.0, 1e300))",
                ),
                "object.pose.position",
                &["[-100, 100] m"],
            ),
            (
                with("mass: 0.1", "mass: 0.1, pose: (rpy_deg: (0.0, 1e300, 0.0))"),
                "object.pose.rpy_deg",
                &["[-360, 360] degrees"],
            ),
            (
                with(
                    "internal_force: 1.0,",
                    "internal_force: 1.0, approach_backoff: 1e300,",
                ),
                "grasps[0].approach_backoff",
                &["[0, 0.069282] m"],
            ),
            (
                with(r#"(face: "+y")"#, r#"(face: "+y", uv: (1e300, 0.0))"#),
                "grasps[0].points[2].uv",
                &["[-0.069282, 0.069282] m"],
            ),
            (
                with(
                    r#"(face: "+y")"#,
                    r#"(face: "+y", at_O: Some((0.0, 1.0, 0.0)))"#,
                ),
                "grasps[0].points[2].at_O",
                &["object's size (0.069282 m)"],
            ),
        ];
        assert_cases(&cases);
    }

    /// Class "numeric extremes turn into solver messages": an absurd friction coefficient, a
    /// denormal spring or force, an overflowing stiffness scale are input errors naming the
    /// field and its bound (they ended as `synthesis: solver failed: NumericalError`, `linear
    /// spring 0 is not finite`, `stiffness inf must be finite`).
    #[test]
    fn numeric_extremes_are_input_errors_with_the_field_and_its_bound() {
        let soft = with(
            "model: HardFinger, mu: 0.8",
            "model: SoftFinger, mu: 0.8, mu_t: 1e300",
        )
        .replace(
            "k_tangent: 1000.0)",
            "k_tangent: 1000.0, k_torsion: Some(0.01))",
        );
        let cases: Vec<(String, &str, &[&str])> = vec![
            (
                with("mu: 0.8", "mu: 1e308"),
                "contact.mu",
                &["[0, 10]", "1e308"],
            ),
            (soft, "contact.mu_t", &["[0, 0.069282] m"]),
            (
                with("k_normal: 1000.0", "k_normal: 1e-310"),
                "grasps[0].springs.k_normal",
                &["[1, 1e7] N/m"],
            ),
            (
                with("k_tangent: 1000.0", "k_tangent: 1e-310"),
                "grasps[0].springs.k_tangent",
                &["[1, 1e7] N/m"],
            ),
            (
                with("internal_force: 1.0", "internal_force: 1e-310"),
                "grasps[0].internal_force",
                &["[0.001, 1e4] N"],
            ),
            (
                with_sections("control: (stiffness_scale: 1e308),"),
                "control.stiffness_scale",
                &["[0.001, 1000]"],
            ),
            (
                with_sections("control: (stiffness_scale: 1e3),")
                    .replace("k_normal: 1000.0", "k_normal: 1e5"),
                "control.stiffness_scale",
                &["grasps[0].springs.k_normal", "1e8 N/m", "[1, 1e7] N/m"],
            ),
            (
                with_sections("pass: (eigen_rel_tol: 1e308),"),
                "pass.eigen_rel_tol",
                &["(0, 1]"],
            ),
        ];
        assert_cases(&cases);
    }

    /// Class "contradictions found only after simulating": settings that cannot work together
    /// are rejected at validation, naming both fields.
    #[test]
    fn contradictory_settings_are_rejected_naming_both_fields() {
        let planar = with("mass: 0.1", "mass: 0.1, planar: true");
        let cases: Vec<(String, &str, &[&str])> = vec![
            (
                with_sections("protocols: (stiffness: None),")
                    .replace("internal_force: 1.0,", "internal_force: 1.0, expect_rz_stiffness: Positive,"),
                "grasps[0].expect_rz_stiffness",
                &["protocols.stiffness", "None"],
            ),
            (
                planar.replace(
                    "contact: (model: HardFinger, mu: 0.8),",
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stability: Some((translation: 2e-4, rotation: 4e-3, observe_s: 0.3, axes: [0, 2]))),",
                ),
                "protocols.stability.axes[1]",
                &["object.planar", "[0, 1, 5]"],
            ),
            (
                with(GRASP, r#"points: [(face: "+x"), (face: "+x"), (face: "+y")],"#),
                "grasps[0].points[1]",
                &["grasps[0].points[0]", "same point"],
            ),
            (
                with_sections("protocols: (stiffness: Some((translation: [2e-5, 4e-5], rotation: [4e-4], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05))),"),
                "protocols.stiffness.rotation",
                &["protocols.stiffness.translation", "pairs"],
            ),
            (
                with_sections("protocols: (disturbance: Some((direction_O: (1.0, 0.0, 0.0), impulse_n_s: 0.0, sustained_n: 0.0, observe_s: 0.3))),"),
                "protocols.disturbance",
                &["impulse_n_s", "sustained_n"],
            ),
        ];
        assert_cases(&cases);
    }

    /// The (u, v) table in [`Grasp`]'s docs, checked against the face frames the geometry
    /// builds.
    #[test]
    fn documented_face_axes_match_the_geometry() {
        use crate::geometry::primitives;
        let check =
            |p: &crate::geometry::Polyhedron, name: &str, u: Vector3<f64>, v: Vector3<f64>| {
                let f = p
                    .face(p.face_by_name(name).expect(name))
                    .expect(name)
                    .frame();
                let (u, v) = (u.normalize(), v.normalize());
                assert!(
                    (f.u - u).norm() < 1e-12 && (f.v - v).norm() < 1e-12,
                    "{name}: u {:?} v {:?}, documented {u:?} {v:?}",
                    f.u,
                    f.v
                );
            };
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        let cube = primitives::cuboid(0.04, 0.05, 0.06).expect("box");
        for (name, u, v) in [
            ("+x", y, z),
            ("-x", z, y),
            ("+y", z, x),
            ("-y", x, z),
            ("+z", x, y),
            ("-z", y, x),
        ] {
            check(&cube, name, u, v);
        }
        let tet = primitives::regular_tetrahedron(0.06).expect("tetrahedron");
        let t = |a: f64, b: f64, c: f64| Vector3::new(a, b, c);
        check(&tet, "face0", t(-1., 0., 1.), t(-1., 2., -1.));
        check(&tet, "face1", t(-1., 0., -1.), t(-1., -2., 1.));
        check(&tet, "face2", t(-1., -1., 0.), t(1., -1., -2.));
        check(&tet, "face3", t(0., -1., -1.), t(-2., 1., -1.));
        let n = 7;
        let prism = primitives::regular_prism(n, 0.03, 0.04).expect("prism");
        let vertex = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Vector3::new(a.cos(), a.sin(), 0.0)
        };
        for i in 0..n {
            check(&prism, &format!("side{i}"), vertex(i + 1) - vertex(i), z);
        }
        let u = vertex(1) - vertex(0);
        check(&prism, "top", u, z.cross(&u));
        let u = vertex(n - 2) - vertex(n - 1);
        check(&prism, "bottom", u, (-z).cross(&u));
    }

    #[test]
    fn malformed_ron_is_a_parse_error_with_position() {
        let e = Scenario::from_str("(name: \"x\", object: (", Path::new("bad.ron")).unwrap_err();
        assert!(matches!(e, ScenarioError::Parse { line: 1, .. }), "{e}");
    }
}
