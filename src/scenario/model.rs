#![allow(non_snake_case)]
//! The validated scenario: what [`super::Scenario::load`] returns, every number checked.
//!
//! These types are the pipeline's view of a scenario file; the RON spelling (field names,
//! defaults, degrees, mesh files) stays in the scenario module. Each field's doc gives its unit,
//! its frame and the range validation guarantees. Frames: W world, H palm, O object.

use crate::contact::ContactModel;
use nalgebra::{Isometry3, Point3, Unit, Vector3};
use std::path::PathBuf;

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name, non-empty `[A-Za-z0-9_-]` (it names the output folder and files).
    pub name: String,
    /// Description.
    pub description: String,
    /// The file it came from.
    pub path: PathBuf,
    /// Object shape (validated numbers; geometry is built by the pipeline).
    pub shape: Shape,
    /// Pose of O in the palm frame H (position components within ±[`super::MAX_POSITION_M`] m).
    pub X_HO: Isometry3<f64>,
    /// Object mass, kg, in [`super::MASS_RANGE_KG`].
    pub mass: f64,
    /// Planar-constrained object: only x, y and rotation about z of O are perturbed and
    /// compared, and in the simulator it moves in its plane (`Sim::set_object_planar`; O's z
    /// axis lies along a world axis, validated).
    pub planar: bool,
    /// Measure in the fixture (no release); then [`Protocols::slip`] and
    /// [`Protocols::disturbance`] are `None`.
    pub hold_in_fixture: bool,
    /// Contact model (μ in [0, [`super::MAX_MU`]], μ_t in [0, the object's size]).
    pub contact: ContactModel,
    /// URDF path (resolved, an existing file).
    pub urdf: PathBuf,
    /// Tendon routing path (resolved, an existing file).
    pub tendons: PathBuf,
    /// Pose of the palm frame H in the world W (position components within
    /// ±[`super::MAX_POSITION_M`] m).
    pub X_WH: Isometry3<f64>,
    /// Grasps to run, in order (at least one).
    pub grasps: Vec<Grasp>,
    /// Controller settings.
    pub control: Control,
    /// Physics settings.
    pub sim: SimSettings,
    /// Protocols.
    pub protocols: Protocols,
    /// Pass criteria.
    pub pass: PassCriteria,
    /// Outputs.
    pub outputs: Outputs,
}

/// Object shapes, in O, lengths in m, each in [`super::OBJECT_SIZE_RANGE_M`]. A mesh file is
/// loaded into [`Shape::Points`] by validation.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Box with full side lengths along x, y, z of O.
    Box {
        /// Side lengths, m.
        size: Vector3<f64>,
    },
    /// Cube with side `side`.
    Cube {
        /// Side length, m.
        side: f64,
    },
    /// Square peg: a `side × side × length` box along z.
    SquarePeg {
        /// Cross-section side, m.
        side: f64,
        /// Length along z, m.
        length: f64,
    },
    /// Regular n-prism along z.
    Prism {
        /// Number of sides, 3..=[`super::MAX_PRISM_SIDES`].
        sides: usize,
        /// Circumradius of the cross-section, m.
        circumradius: f64,
        /// Height along z, m.
        height: f64,
    },
    /// Regular tetrahedron.
    Tetrahedron {
        /// Edge length, m.
        edge: f64,
    },
    /// Triangular prism (equilateral cross-section) along z.
    TriangularPrism {
        /// Edge of the triangle, m.
        edge: f64,
        /// Height along z, m.
        height: f64,
    },
    /// Triangular ring (Fig. 3.6): an equilateral triangle with a concentric triangular hole,
    /// extruded along z; faces `outer0..2` and `inner0..2`.
    TriangularRing {
        /// Outer triangle edge, m.
        outer_edge: f64,
        /// Hole triangle edge, m, below `outer_edge`.
        inner_edge: f64,
        /// Thickness along z, m.
        height: f64,
    },
    /// The convex hull of points in O (a `Points` object, or a mesh's vertices times its
    /// scale): at least 4 finite points spanning a solid whose bounding-box extents are in
    /// [`super::OBJECT_SIZE_RANGE_M`], with at most [`crate::geometry::MAX_ERODED_PLANES`]
    /// (5 000) distinct face planes.
    Points {
        /// Hull points, in O, m.
        points: Vec<Point3<f64>>,
    },
}

/// A validated grasp.
///
/// # Face frames
/// Every face has a right-handed frame at its area centroid: `u` along the face's first edge,
/// `v = n × u` with `n` the outward normal of the solid the face belongs to
/// ([`crate::geometry::FaceFrame`]), so `uv` is the point `centroid + u·uv.0 + v·uv.1` in O.
/// The axes are **not** mirror images on opposite faces: `uv: (0.01, 0.005)` on `+x` and on `-x`
/// are not opposite points (on a cube `+x` has v = +z, `-x` has u = +z). Per shape (O axes):
///
/// | shape | face | u | v |
/// |---|---|---|---|
/// | `Box`, `Cube`, `SquarePeg` | `+x` | +y | +z |
/// | | `-x` | +z | +y |
/// | | `+y` | +z | +x |
/// | | `-y` | +x | +z |
/// | | `+z` | +x | +y |
/// | | `-z` | +y | +x |
/// | `Prism`, `TriangularPrism` | `side{i}` | along base edge i, from base vertex i to i + 1 (counter-clockwise about +z) | +z |
/// | | `top` | from top vertex 0 to 1 | +z × u |
/// | | `bottom` | from bottom vertex n − 1 to n − 2 | −z × u |
/// | `Tetrahedron` | `face0` | (−1, 0, 1)/√2 | (−1, 2, −1)/√6 |
/// | | `face1` | (−1, 0, −1)/√2 | (−1, −2, 1)/√6 |
/// | | `face2` | (−1, −1, 0)/√2 | (1, −1, −2)/√6 |
/// | | `face3` | (0, −1, −1)/√2 | (−2, 1, −1)/√6 |
/// | `TriangularRing` | `outer{i}` (= `side{i}`) | along outer edge i, counter-clockwise about +z | +z |
/// | | `inner{i}` | along the hole edge parallel to outer edge i, counter-clockwise about +z | +z |
/// | `Points`, `Mesh` | the nearest of 26 directions to the normal: `+x` … `-z`, `+x-y`, `-x+y+z`, …; `.2`, `.3`, … for smaller faces in the same direction (`geometry::readable_face_names`) | along the first edge of the hull face (not meaningful) | n × u |
///
/// Prism base vertex k is at angle 2πk/n from +x (`TriangularPrism`: vertex 0 on +x); the ring's
/// triangles have vertex 0 on +y. On the ring's `inner{i}` faces n is the outward normal of the
/// hole (pointing into the material), so u × v is opposite the contact normal there. For
/// `Points`/`Mesh` objects, give `at_O` instead of `uv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// Label for reports and output file names: 1 to [`super::MAX_LABEL_LEN`] ASCII letters,
    /// digits, spaces, `_`, `-`, `.`, without `..`, distinct (ignoring case) from the other
    /// grasps' labels.
    pub label: String,
    /// The grasp points: placed, one per finger, or searched by the synthesis.
    pub points: GraspPoints,
    /// The hand's finger for each placed point, in point order: distinct, each below
    /// [`super::FINGERS`], as many as the points (2 or 3); `[0, 1, 2]` for `Auto`. The
    /// fingers not listed are parked clear of the object.
    pub fingers: Vec<usize>,
    /// Total normal squeeze force (the internal grasp force), N, in
    /// [[`super::MIN_FORCE_N`], [`super::MAX_FORCE_N`]].
    pub internal_force: f64,
    /// Spring synthesis choice.
    pub springs: SpringSynthesis,
    /// Approach back-off along the normal before closing, m, in [0, the object's size].
    pub approach_backoff: f64,
    /// Expected sign of the measured `K[rz][rz]` (not `Any` only with a stiffness protocol).
    pub expect_rz_stiffness: SignExpectation,
}

/// A grasp's points.
#[derive(Debug, Clone, PartialEq)]
pub enum GraspPoints {
    /// One point per grasping finger (2 or [`super::FINGERS`]; the finger of each is
    /// [`Grasp::fingers`]).
    Placed(Vec<GraspPoint>),
    /// The grasp search chooses faces, points and finger order (thesis §2.4 regions ranked,
    /// then filtered by the hand; `harness::search`).
    Auto(AutoGrasp),
}

impl GraspPoints {
    /// The placed points; empty for an `Auto` grasp (not yet resolved by the search).
    pub fn placed(&self) -> &[GraspPoint] {
        match self {
            Self::Placed(p) => p,
            Self::Auto(_) => &[],
        }
    }
}

/// A placed grasp point.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspPoint {
    /// Face name (the face frames are tabled above).
    pub face: String,
    /// Finite (u, v) offset from the face centroid along the face's axes, m.
    pub uv: [f64; 2],
    /// A finite point in O to project onto the face instead of `uv`, m.
    pub at_O: Option<Point3<f64>>,
}

/// The settings of an `Auto` grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AutoGrasp {
    /// How many of the best feasible candidates are executed, 1 to
    /// [`super::MAX_AUTO_CANDIDATES`].
    pub candidates: usize,
    /// Whether the search also chooses the object's pose in the palm (`object.pose` absent).
    pub choose_pose: bool,
}

/// Virtual spring synthesis (stiffnesses before [`Control::stiffness_scale`]).
#[derive(Debug, Clone, PartialEq)]
pub enum SpringSynthesis {
    /// Each contact gets a normal spring and (with friction) two tangential springs.
    PerContact {
        /// Normal stiffness, N/m, in [[`super::MIN_STIFFNESS_N_PER_M`], [`super::MAX_STIFFNESS_N_PER_M`]].
        k_normal: f64,
        /// Tangential stiffness, N/m: in [[`super::MIN_STIFFNESS_N_PER_M`], [`super::MAX_STIFFNESS_N_PER_M`]] for contacts with
        /// friction, 0 for frictionless ones.
        k_tangent: f64,
        /// Torsional stiffness about the normal, N·m/rad, in
        /// [[`super::MIN_TORSION_N_M_PER_RAD`], [`super::MAX_TORSION_N_M_PER_RAD`]]: `Some` exactly for soft fingers.
        k_torsion: Option<f64>,
    },
    /// Springs synthesized so that the grasp has the desired stiffness, decoupled about a
    /// compliance center (thesis §3.3.3, Eq. 3.37; Fig. 3.7).
    ComplianceCenter(ComplianceCenterSpec),
}

/// The desired stiffness of a compliance-center synthesis (thesis §3.3.3, Eq. 3.37).
#[derive(Debug, Clone, PartialEq)]
pub struct ComplianceCenterSpec {
    /// The desired compliance center, in O, m, within [`super::MAX_CENTER_DISTANCE_SIZES`]
    /// object sizes of the object's centre.
    pub center_O: Point3<f64>,
    /// Desired translational stiffness (isotropic), N/m, in
    /// [[`super::MIN_STIFFNESS_N_PER_M`], [`super::MAX_STIFFNESS_N_PER_M`]].
    pub k_translation: f64,
    /// Desired rotational stiffness (isotropic), N·m/rad, in
    /// [[`super::MIN_TORSION_N_M_PER_RAD`], [`super::MAX_TORSION_N_M_PER_RAD`]].
    pub k_rotation: f64,
}

/// Expected sign of a quantity.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
pub enum SignExpectation {
    /// No expectation.
    #[default]
    Any,
    /// Strictly positive.
    Positive,
    /// Strictly negative.
    Negative,
}

/// How the synthesized stiffness becomes the hand's joint stiffness.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
pub enum Realization {
    /// The thesis mapping: Eq. 3.14, `K_θ = Jᵀ·K_F·J`, with the Cutkosky–Kao term when
    /// `geometric_correction` is set. The hand then adds the rolling of its tips and the
    /// kinematics under load to the springs' `K`.
    Nguyen,
    /// The hand-aware realization (`harness::realization`): the joint stiffness for which the
    /// full model of the hand has the target `K` (the springs' `K`, or the desired one).
    #[default]
    Compensated,
}

impl Realization {
    /// The name used in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Nguyen => "Nguyen",
            Self::Compensated => "Compensated",
        }
    }
}

/// Controller settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// Servo rate, Hz, in [50, 1000] and at most the physics rate 1/[`SimSettings::dt`].
    pub servo_rate_hz: f64,
    /// Scale applied to all synthesized stiffnesses, in [`super::STIFFNESS_SCALE_RANGE`]; every
    /// scaled spring stays in its range.
    pub stiffness_scale: f64,
    /// Joint damping ratio used to choose D from K_θ and the link inertia, in
    /// [0, [`super::MAX_DAMPING_RATIO`]].
    pub damping_ratio: f64,
    /// Apply the geometric correction ∂(Jᵀf)/∂θ (Cutkosky & Kao 1989) in the thesis mapping
    /// (the compensated realization starts from it and removes the rest).
    pub geometric_correction: bool,
    /// How the springs become joint stiffness.
    pub realization: Realization,
}

/// Physics settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Time step, s, in [`super::DT_RANGE_S`]; the run's step count
    /// ([`Scenario::simulated_seconds`] / dt) is at most [`super::MAX_RUN_STEPS`].
    pub dt: f64,
    /// Gravity in the world frame W, m/s², finite, |g| at most
    /// [`super::MAX_GRAVITY_M_PER_S2`].
    pub gravity: Vector3<f64>,
    /// Solver substeps per step, 1..=64.
    pub substeps: usize,
    /// Gauss–Seidel iterations per substep, 1..=256.
    pub pgs_iterations: usize,
    /// Contact natural frequency, Hz, in [[`super::MIN_CONTACT_HZ`],
    /// [`super::MAX_CONTACT_HZ_DT`] / dt].
    pub contact_hz: f64,
    /// Whether the finger links other than the fingertips collide with the object.
    pub finger_links_collide: bool,
}

/// The protocols to run (`None`: skipped).
#[derive(Debug, Clone, PartialEq)]
pub struct Protocols {
    /// The stiffness protocol.
    pub stiffness: Option<StiffnessProtocol>,
    /// The stability protocol.
    pub stability: Option<StabilityProtocol>,
    /// The slip protocol (`None` when the object is held in its fixture).
    pub slip: Option<SlipProtocol>,
    /// The disturbance protocol (`None` when the object is held in its fixture).
    pub disturbance: Option<DisturbanceProtocol>,
    /// The servo-limit protocol (`None` when the object is held in its fixture).
    pub servo: Option<ServoProtocol>,
    /// The peg-in-hole insertion protocol (`None` when the object is held in its fixture).
    pub insertion: Option<InsertionProtocol>,
}

/// The peg-in-hole insertion protocol (thesis Fig. 3.7, §3.3.3; `harness::insertion`), validated:
/// lengths in m, angles in rad.
#[derive(Debug, Clone, PartialEq)]
pub struct InsertionProtocol {
    /// The peg's tip in O.
    pub tip_O: Point3<f64>,
    /// The insertion direction in O, unit.
    pub axis_O: Unit<Vector3<f64>>,
    /// The square hole's side.
    pub hole_side: f64,
    /// The hole's depth.
    pub depth: f64,
    /// The chamfer's width on each side.
    pub chamfer_width: f64,
    /// The chamfer's angle from the hole's axis.
    pub chamfer_angle: f64,
    /// The depth that counts as inserted.
    pub target_depth: f64,
    /// The hole's speed, m/s.
    pub speed: f64,
    /// The initial tip-to-mouth distance.
    pub gap: f64,
    /// The jam force, N.
    pub max_force: f64,
    /// The peg–hole Coulomb coefficient.
    pub mu: f64,
    /// Lateral errors.
    pub lateral_errors: Vec<f64>,
    /// Angular errors.
    pub angular_errors: Vec<f64>,
}

impl InsertionProtocol {
    /// The peg's axis in O the hole's sides line up with (its x, or y when the insertion is
    /// along x): the lateral error's direction before projection across the insertion axis.
    pub fn across_O(&self) -> Vector3<f64> {
        if self.axis_O.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        }
    }

    /// How deep the chamfer reaches below the mouth, m: `chamfer_width / tan(chamfer_angle)`
    /// (0 without a chamfer).
    pub fn chamfer_depth(&self) -> f64 {
        if self.chamfer_width > 0.0 {
            self.chamfer_width / self.chamfer_angle.tan()
        } else {
            0.0
        }
    }
}

/// The servo-limit protocol (thesis §3.4.2): each trial closes a fresh grasp, releases it,
/// scales every finger's joint stiffness by a factor (damping and force unchanged), kicks the
/// object and watches whether the motion grows; the factors bracket the limit and bisect it.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoProtocol {
    /// Observation of each trial, s, in [dt, [`super::MAX_OBSERVE_S`]].
    pub observe_s: f64,
    /// Bisections of the bracket, at most [`super::MAX_SERVO_BISECTIONS`].
    pub bisections: usize,
}

/// Stiffness protocol: ± ramps along each of the six axes. Translation amplitudes are in
/// [[`super::MIN_TRANSLATION_AMPLITUDE_M`], [`super::MAX_TRANSLATION_AMPLITUDE_SIZES`] × the
/// object's size], rotation amplitudes in [[`super::MIN_ROTATION_AMPLITUDE_RAD`],
/// [`super::MAX_ROTATION_AMPLITUDE_RAD`]]; durations at most [`super::MAX_DURATION_S`].
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessProtocol {
    /// Translation amplitudes, m (at least one).
    pub translation: Vec<f64>,
    /// Rotation amplitudes, rad (at least one).
    pub rotation: Vec<f64>,
    /// Ramp duration, s, > 0.
    pub ramp_s: f64,
    /// Settle duration, s, ≥ 0.
    pub settle_s: f64,
    /// Averaging window, s, > 0.
    pub average_s: f64,
    /// Reference point for K, in O, m, within [`super::MAX_CENTER_DISTANCE_SIZES`] object sizes
    /// of the object's centre (`None`: the compliance center if one is asked, else the
    /// object's centroid).
    pub reference_O: Option<Point3<f64>>,
}

impl Default for StiffnessProtocol {
    /// The protocol a scenario runs when it does not write `protocols`.
    fn default() -> Self {
        super::validate::default_stiffness_protocol()
    }
}

/// Stability protocol: displace, release, watch. Amplitudes are bounded as the stiffness
/// protocol's.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityProtocol {
    /// Initial translation amplitude, m.
    pub translation: f64,
    /// Initial rotation amplitude, rad.
    pub rotation: f64,
    /// Observation time after release, s, in (0, [`super::MAX_DURATION_S`]].
    pub observe_s: f64,
    /// Only these axes (0..6 = x, y, z, rx, ry, rz), each at most once; empty = all.
    pub axes: Vec<usize>,
    /// Largest-return search: per axis, the amplitude is doubled up to this many times, 0..=10.
    pub doublings: usize,
    /// Then bisections of the bracket, 0..=10; with any, the limit is judged.
    pub bisections: usize,
}

/// Slip protocol: a ramped external force on the object until a finger slips.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipProtocol {
    /// Direction of the ramped force, in O.
    pub direction_O: Unit<Vector3<f64>>,
    /// Ramp rate, N/s, in (0, [`super::MAX_RAMP_RATE_N_PER_S`]].
    pub rate_n_per_s: f64,
    /// Maximum force, N, in (0, [`super::MAX_FORCE_N`]].
    pub max_force: f64,
}

/// Disturbance protocol: a short impulse, then a sustained force (and optionally the same with
/// a moment), on the released object.
#[derive(Debug, Clone, PartialEq)]
pub struct DisturbanceProtocol {
    /// Direction of the disturbing force through the centre of mass, in O.
    pub direction_O: Unit<Vector3<f64>>,
    /// Impulse, N·s (over one physics step), in [0, [`super::MAX_IMPULSE_N_S`]].
    pub impulse_n_s: f64,
    /// Sustained force, N, in [0, [`super::MAX_FORCE_N`]].
    pub sustained_n: f64,
    /// Axis of the disturbing moment, in O: `Some` whenever a moment is asked for.
    pub moment_axis_O: Option<Unit<Vector3<f64>>>,
    /// Angular impulse about `moment_axis_O`, N·m·s (over one physics step), in
    /// [0, [`super::MAX_ANGULAR_IMPULSE_N_M_S`]].
    pub angular_impulse_n_m_s: f64,
    /// Sustained moment about `moment_axis_O`, N·m, in [0, [`super::MAX_MOMENT_N_M`]].
    pub sustained_n_m: f64,
    /// Observation time after each disturbance, s, in (0, [`super::MAX_DURATION_S`]].
    pub observe_s: f64,
}

/// Pass criteria.
#[derive(Debug, Clone, PartialEq)]
pub struct PassCriteria {
    /// Relative tolerance measured vs the full model, per eigenvalue of K̃, in
    /// (0, [`super::MAX_REL_TOL`]].
    pub eigen_rel_tol: f64,
    /// Relative tolerance of the measured slip onset vs the Ch. 4 prediction, in
    /// (0, [`super::MAX_REL_TOL`]].
    pub slip_onset_rel_tol: f64,
    /// Relative tolerance of an unstable release's measured growth rate vs the full model's
    /// prediction, in (0, [`super::MAX_REL_TOL`]] (`report::GrowthReport`).
    pub growth_rate_rel_tol: f64,
    /// Relative tolerance of the measured servo limit vs the sampled loop's prediction, in
    /// (0, [`super::MAX_REL_TOL`]] (`report::ServoLimitReport`).
    pub servo_limit_rel_tol: f64,
    /// Relative tolerance of a bisected release limit vs the predicted one, in
    /// (0, [`super::MAX_REL_TOL`]] (`report::StabilityLimit`).
    pub release_limit_rel_tol: f64,
}

/// Outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// Write MCAP and Rerun recordings.
    pub record: bool,
    /// Write SVG figures.
    pub svg: bool,
    /// Log every Nth physics step to the recordings, ≥ 1.
    pub decimation: usize,
}
