#![allow(non_snake_case)]
//! The raw scenario file (`scenarios/*.ron`) as serde reads it.
//!
//! Every struct denies unknown fields, so a typo (`frction: 0.5`) is an error with its line and
//! column, not a silently ignored setting. Units are SI unless a field's name says otherwise
//! (`*_deg`, `*_hz`). Validation into the typed [`super::Scenario`] happens in `super::validate`.

use super::model::SignExpectation;
use serde::{Deserialize, Serialize};

/// Top level of a scenario file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name; used for output file names (`out/<name>/<name>.rrd`).
    pub name: String,
    /// One paragraph saying what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// The grasped object.
    pub object: ObjectFile,
    /// Contact model between fingertips and object.
    pub contact: ContactFile,
    /// The hand (URDF and tendon routing), paths relative to the repository root or absolute.
    #[serde(default)]
    pub hand: HandFile,
    /// The grasps to execute, in order (usually one; the triangular ring runs an outside-in and
    /// an inside-out grasp). Each is synthesized, executed and measured on its own.
    pub grasps: Vec<GraspFile>,
    /// The joint-space stiffness controller.
    #[serde(default)]
    pub control: ControlFile,
    /// Physics settings.
    #[serde(default)]
    pub sim: SimFile,
    /// Which protocols to run and their amplitudes.
    #[serde(default)]
    pub protocols: ProtocolsFile,
    /// Pass criteria.
    #[serde(default)]
    pub pass: PassFile,
    /// Outputs.
    #[serde(default)]
    pub outputs: OutputsFile,
}

/// The grasped object.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectFile {
    /// Its shape.
    pub shape: ShapeFile,
    /// Pose of the object frame O in the palm frame H. Absent: the origin of H, or, when a
    /// grasp's points are `Auto`, chosen by the grasp search.
    #[serde(
        default,
        deserialize_with = "present",
        serialize_with = "written_as_value",
        skip_serializing_if = "Option::is_none"
    )]
    pub pose: Option<PoseFile>,
    /// Mass, kg, in [`super::MASS_RANGE_KG`] (1e-6 to 1e4).
    pub mass: f64,
    /// Constrain the object to planar motion (x, y translation and rotation about z of O):
    /// only those axes are perturbed and compared (the planar triangular-ring scenario), and
    /// the simulator locks the other three once the object is released. O's z axis must then
    /// lie along a world axis (with the hand's and the object's poses).
    #[serde(default)]
    pub planar: bool,
    /// Keep the object in its fixture (kinematic) after the grasp closes instead of releasing
    /// it: needed to measure a grasp that is unstable (negative stiffness). The grasp then never
    /// settles, so the protocols that release the object (`slip`, `disturbance`) are rejected
    /// with it.
    #[serde(default)]
    pub hold_in_fixture: bool,
}

/// Object shapes (SI metres).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum ShapeFile {
    /// Box with full side lengths (x, y, z).
    Box {
        /// Side lengths, m.
        size: (f64, f64, f64),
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
        /// Number of sides, 3..=[`super::MAX_PRISM_SIDES`] (4 998): the scenario takes hulls
        /// of at most [`crate::geometry::MAX_ERODED_PLANES`] (5 000) face planes, n + 2 here.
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
    /// extruded along z. Grasps name the outer faces `outer0..2` and the hole faces `inner0..2`.
    TriangularRing {
        /// Outer triangle edge, m.
        outer_edge: f64,
        /// Hole triangle edge, m.
        inner_edge: f64,
        /// Thickness along z, m.
        height: f64,
    },
    /// A convex polyhedron given by points (its convex hull), in O, m. The hull may have at
    /// most [`crate::geometry::MAX_ERODED_PLANES`] (5 000) face planes: two steps of building
    /// the simulator's rounded collider are quadratic in the count (see there).
    Points {
        /// Hull points.
        points: Vec<(f64, f64, f64)>,
    },
    /// A mesh file, Wavefront OBJ (`.obj`) or STL (`.stl`, ASCII or binary): the object is the
    /// convex hull of its vertices, in O, times `scale`. For OBJ that is every `v x y z [w]`
    /// line, used by a face or not (w and `v x y z r g b` colours are ignored); for STL every
    /// triangle corner. A relative path is resolved from the scenario file's folder. Validation
    /// loads it and turns it into [`super::Shape::Points`] (same face-plane limit).
    Mesh {
        /// The file.
        path: String,
        /// Factor from the file's units to metres (default 1; 0.001 for millimetres).
        #[serde(default = "unit_scale")]
        scale: f64,
    },
}

/// An optional field written as its value (`pose: (…)`, not `Some((…))`): present is `Some`.
fn present<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// The writing side of [`present`]: `Some(v)` is written as `v` (`None` is skipped).
fn written_as_value<S: serde::Serializer, T: Serialize>(
    v: &Option<T>,
    s: S,
) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => v.serialize(s),
        None => s.serialize_none(),
    }
}

fn unit_scale() -> f64 {
    1.0
}

/// A pose: position (m) and XYZ Euler angles (degrees, applied as Rz·Ry·Rx).
/// Each position component is within ±[`super::MAX_POSITION_M`], each angle within
/// ±[`super::MAX_ANGLE_DEG`].
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFile {
    /// Position, m.
    #[serde(default)]
    pub position: (f64, f64, f64),
    /// Roll, pitch, yaw, degrees.
    #[serde(default)]
    pub rpy_deg: (f64, f64, f64),
}

/// Contact model.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    /// `Frictionless`, `HardFinger` or `SoftFinger`.
    pub model: ContactModelName,
    /// Coulomb friction coefficient (ignored for frictionless), in [0, [`super::MAX_MU`]] (10).
    #[serde(default)]
    pub mu: f64,
    /// Torsional friction coefficient for soft fingers, m, in [0, the object's size] (it is
    /// the torsional friction's lever arm, at most the contact patch's radius).
    #[serde(default)]
    pub mu_t: f64,
}

/// Contact model names.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum ContactModelName {
    /// Frictionless point contacts.
    Frictionless,
    /// Point contacts with friction.
    HardFinger,
    /// Soft fingers (friction + torsion).
    SoftFinger,
}

/// The hand.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HandFile {
    /// URDF path.
    pub urdf: String,
    /// Tendon routing path.
    pub tendons: String,
    /// Pose of the palm frame H in the world, m / degrees.
    #[serde(default)]
    pub pose: PoseFile,
}

impl Default for HandFile {
    fn default() -> Self {
        Self {
            urdf: "assets/hand/graspbench_hand.urdf".into(),
            tendons: "assets/hand/graspbench_hand.tendons.ron".into(),
            pose: PoseFile::default(),
        }
    }
}

/// Grasp choice.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GraspFile {
    /// A label for reports and output file names (`outside-in`, …): 1 to
    /// [`super::MAX_LABEL_LEN`] ASCII letters, digits, spaces, `_`, `-`, `.`, without `..`, and
    /// distinct (ignoring case) from the other grasps' labels. Default `grasp`.
    #[serde(default = "default_label")]
    pub label: String,
    /// Grasp points, one per finger (finger index = position in the list, or as `fingers`
    /// says), or `Auto` / `Auto(candidates: K)`: the synthesis chooses faces, points and finger
    /// order (and the object's pose when `object.pose` is absent), and executes the best K
    /// candidates.
    pub points: PointsFile,
    /// Which of the hand's fingers take the placed points, in point order (`[0, 2]`: two
    /// points, the first on finger 0, the second on finger 2; the other fingers are parked
    /// clear of the object). Default (absent or `[]`) `[0, 1, 2]`; required when fewer points
    /// than fingers are given (thesis §3.3.2, two fingers); not with `Auto`.
    #[serde(default)]
    pub fingers: Vec<usize>,
    /// Total normal force the fingers squeeze with (the internal grasp force), N, in
    /// [[`super::MIN_FORCE_N`], [`super::MAX_FORCE_N`]] (1 mN to 10 kN).
    pub internal_force: f64,
    /// The virtual springs.
    pub springs: SpringsFile,
    /// Approach back-off along the normal before closing, m, in [0, the object's size].
    #[serde(default = "default_backoff")]
    pub approach_backoff: f64,
    /// Expected sign of the measured rotational stiffness about the reference point's z axis
    /// (`K[rz][rz]`), e.g. outside-in vs inside-out grasps (Fig. 3.6). `Positive`/`Negative`
    /// need the stiffness protocol (`protocols.stiffness` not `None`).
    #[serde(default)]
    pub expect_rz_stiffness: SignExpectation,
}

fn default_label() -> String {
    "grasp".into()
}

fn default_backoff() -> f64 {
    0.01
}

/// A grasp's points: placed by the user, or searched (`Auto`).
#[derive(Debug, Clone)]
pub enum PointsFile {
    /// One point per finger.
    Placed(Vec<GraspPointFile>),
    /// `Auto` or `Auto(candidates: K)`. RON does not pass the variant's name to an untyped
    /// visitor, so validation checks the spelling in the source (`Auto`).
    Auto(AutoFile),
}

/// The settings of an `Auto` grasp.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AutoFile {
    /// How many of the best feasible candidates to execute, 1 to
    /// [`super::MAX_AUTO_CANDIDATES`]. Default 1.
    #[serde(default = "one")]
    pub candidates: u64,
}

fn one() -> u64 {
    1
}

impl Default for AutoFile {
    fn default() -> Self {
        Self { candidates: 1 }
    }
}

/// Written as read: a list of points, or `Auto(candidates: K)`.
impl Serialize for PointsFile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            PointsFile::Placed(points) => points.serialize(s),
            PointsFile::Auto(auto) => {
                use serde::ser::SerializeStruct;
                let mut st = s.serialize_struct("Auto", 1)?;
                st.serialize_field("candidates", &auto.candidates)?;
                st.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for PointsFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{self, MapAccess, SeqAccess, Visitor};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PointsFile;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a list of grasp points `[(face: \"+x\"), …]`, `Auto` or `Auto(candidates: K)`",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, a: A) -> Result<PointsFile, A::Error> {
                Vec::<GraspPointFile>::deserialize(de::value::SeqAccessDeserializer::new(a))
                    .map(PointsFile::Placed)
            }
            fn visit_map<A: MapAccess<'de>>(self, a: A) -> Result<PointsFile, A::Error> {
                AutoFile::deserialize(de::value::MapAccessDeserializer::new(a))
                    .map(PointsFile::Auto)
            }
            fn visit_unit<E: de::Error>(self) -> Result<PointsFile, E> {
                Ok(PointsFile::Auto(AutoFile::default()))
            }
        }
        d.deserialize_any(V)
    }
}

/// A grasp point on a named face, in the face's 2D frame (m from the face centroid). The face
/// frames, the (u, v) axes of every named face, are tabled in the docs of [`super::Grasp`].
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GraspPointFile {
    /// Face name (`+x`, `side0`, `outer1`, …); see the face frames of [`super::Grasp`].
    pub face: String,
    /// Offset from the face centroid along the face's (u, v) axes ([`super::Grasp`]), m, each
    /// within ± the object's size. Two fingers may not name the same face and `uv` (or
    /// `at_O`).
    #[serde(default)]
    pub uv: (f64, f64),
    /// Alternatively, a point in O (m), projected onto the face plane; overrides `uv`. Within
    /// the object's size of the object's centre.
    #[serde(default)]
    pub at_O: Option<(f64, f64, f64)>,
}

/// Virtual spring synthesis.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum SpringsFile {
    /// Each contact gets a normal spring and (with friction) two tangential springs.
    PerContact {
        /// Normal stiffness, N/m, in [[`super::MIN_STIFFNESS_N_PER_M`],
        /// [`super::MAX_STIFFNESS_N_PER_M`]], also after `control.stiffness_scale`.
        k_normal: f64,
        /// Tangential stiffness, N/m (hard/soft fingers: required), in
        /// [[`super::MIN_STIFFNESS_N_PER_M`], [`super::MAX_STIFFNESS_N_PER_M`]], also scaled.
        #[serde(default)]
        k_tangent: f64,
        /// Torsional stiffness about the normal, N·m/rad (soft fingers: required,
        /// `Some(k)`), in [[`super::MIN_TORSION_N_M_PER_RAD`],
        /// [`super::MAX_TORSION_N_M_PER_RAD`]], also scaled.
        #[serde(default)]
        k_torsion: Option<f64>,
    },
    /// Springs synthesized so that the grasp has the desired stiffness, decoupled about a
    /// compliance center (thesis §3.3.3, Eq. 3.37; Fig. 3.7).
    ComplianceCenter {
        /// The desired compliance center, in O, m, within
        /// [`super::MAX_CENTER_DISTANCE_SIZES`] object sizes of the object.
        center_O: (f64, f64, f64),
        /// Desired translational stiffness (isotropic), N/m, in
        /// [[`super::MIN_STIFFNESS_N_PER_M`], [`super::MAX_STIFFNESS_N_PER_M`]], also scaled.
        k_translation: f64,
        /// Desired rotational stiffness (isotropic), N·m/rad, in
        /// [[`super::MIN_TORSION_N_M_PER_RAD`], [`super::MAX_TORSION_N_M_PER_RAD`]], also
        /// scaled.
        k_rotation: f64,
    },
}

/// Controller settings. Every field is optional; an absent one takes its value from
/// [`ControlFile::default`] (the settings used when `control` is absent).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlFile {
    /// Servo rate, Hz (50–1000), at most the physics rate 1/`sim.dt`.
    pub servo_rate_hz: f64,
    /// Scale applied to all synthesized stiffnesses, in [`super::STIFFNESS_SCALE_RANGE`]
    /// (1e-3 to 1e3); the scaled springs must stay in the springs' ranges.
    pub stiffness_scale: f64,
    /// Joint damping ratio used to choose D from K_θ and the link inertia, in
    /// [0, [`super::MAX_DAMPING_RATIO`]] (100).
    pub damping_ratio: f64,
    /// Apply the geometric correction ∂(Jᵀf)/∂θ (Cutkosky & Kao 1989) in the thesis mapping.
    pub geometric_correction: bool,
    /// `Compensated` (default: the hand delivers the target stiffness) or `Nguyen` (the
    /// thesis mapping, Eq. 3.14).
    pub realization: super::model::Realization,
}

impl Default for ControlFile {
    fn default() -> Self {
        Self {
            servo_rate_hz: 1000.0,
            stiffness_scale: 1.0,
            damping_ratio: 1.0,
            geometric_correction: true,
            realization: super::model::Realization::Compensated,
        }
    }
}

/// Physics settings.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimFile {
    /// Time step, s, in [`super::DT_RANGE_S`] (1e-6 to 1e-3). The protocols' bound on a grasp's
    /// simulated time ([`super::Scenario::simulated_seconds`]) over dt may be at most
    /// [`super::MAX_RUN_STEPS`] steps, and times `substeps × pgs_iterations` at most
    /// [`super::MAX_SOLVER_ITERATIONS`].
    pub dt: f64,
    /// Gravity in the world frame, m/s², |g| at most [`super::MAX_GRAVITY_M_PER_S2`].
    pub gravity: (f64, f64, f64),
    /// Solver substeps per step (default 2: with the multibody fingers of `sim`, one substep
    /// measures the stiffness right but lets a released object slip early).
    pub substeps: usize,
    /// Gauss–Seidel iterations per substep (default 4). The fingers are multibodies, so only
    /// contacts and joint limits are iterated: 2 × 4 measures the scenarios' stiffness to
    /// 0.005–0.06% of the full model (impulse-joint fingers needed 8 × 32 for 0.08–1.6%).
    pub pgs_iterations: usize,
    /// Contact natural frequency, Hz, in [[`super::MIN_CONTACT_HZ`],
    /// [`super::MAX_CONTACT_HZ_DT`] / dt] (1 Hz to 1000 × the step rate).
    pub contact_hz: f64,
    /// Whether the finger links other than the fingertips collide with the object.
    pub finger_links_collide: bool,
}

impl Default for SimFile {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            gravity: (0.0, 0.0, 0.0),
            substeps: 2,
            pgs_iterations: 4,
            contact_hz: 2000.0,
            finger_links_collide: true,
        }
    }
}

/// Protocols.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolsFile {
    /// The stiffness protocol (None to skip).
    pub stiffness: Option<StiffnessProtocolFile>,
    /// The stability protocol (None to skip).
    pub stability: Option<StabilityProtocolFile>,
    /// The slip protocol (None to skip).
    pub slip: Option<SlipProtocolFile>,
    /// The disturbance protocol (None to skip).
    #[serde(default)]
    pub disturbance: Option<DisturbanceProtocolFile>,
    /// The servo-limit protocol (thesis §3.4.2): the joint stiffness factor at which the
    /// sampled loop loses stability, measured by bisection and predicted.
    #[serde(default)]
    pub servo: Option<ServoProtocolFile>,
    /// The peg-in-hole insertion protocol (thesis Fig. 3.7, §3.3.3): the grasped object pushed
    /// into a chamfered square hole from a grid of lateral and angular errors.
    #[serde(default)]
    pub insertion: Option<InsertionProtocolFile>,
}

/// The peg-in-hole insertion protocol: one trial per (lateral error, angular error), each from
/// a fresh grasp; the hole (a kinematic block the peg touches and the hand does not) moves
/// against the peg along the insertion direction (`harness::insertion`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InsertionProtocolFile {
    /// The peg's tip in O, m, within [`super::MAX_CENTER_DISTANCE_SIZES`] object sizes of its centre.
    pub tip_O: (f64, f64, f64),
    /// The insertion direction in O (out of the tip; normalized).
    pub axis_O: (f64, f64, f64),
    /// The square hole's side, m, in (0, the object's size].
    pub hole_side: f64,
    /// The hole's depth, m, in (0, the object's size].
    pub depth: f64,
    /// The chamfer's width across the mouth on each side, m, in [0, the object's size / 4]
    /// (default 0: none).
    #[serde(default)]
    pub chamfer_width: f64,
    /// The chamfer's angle from the hole's axis, degrees, in [5, 85] (default 45).
    #[serde(default = "forty_five")]
    pub chamfer_angle_deg: f64,
    /// Insert to this depth below the mouth, m, in (0, depth].
    pub target_depth: f64,
    /// The hole's speed against the peg, m/s, in [1e-4, 0.5] (default 0.02).
    #[serde(default = "insertion_speed")]
    pub speed: f64,
    /// The initial distance from the tip to the mouth, m, in [0, the object's size / 4]
    /// (default 2 mm).
    #[serde(default = "insertion_gap")]
    pub gap: f64,
    /// The force against the insertion past which a trial is jammed, N, in
    /// [[`super::MIN_FORCE_N`], [`super::MAX_FORCE_N`]].
    pub max_force: f64,
    /// The Coulomb coefficient between the peg and the hole, in [0, [`super::MAX_MU`]]
    /// (default 0.2; with a frictionless grasp the hole is frictionless too).
    #[serde(default = "hole_mu")]
    pub mu: f64,
    /// Lateral errors, m, each in [−size/4, size/4]; at least one.
    pub lateral_errors: Vec<f64>,
    /// Angular errors, degrees, each in [−30, 30]; at least one. The trials are the grid of
    /// both lists, at most [`super::MAX_INSERTION_TRIALS`].
    pub angular_errors_deg: Vec<f64>,
}

fn hole_mu() -> f64 {
    0.2
}

fn forty_five() -> f64 {
    45.0
}

fn insertion_speed() -> f64 {
    0.02
}

fn insertion_gap() -> f64 {
    0.002
}

impl Default for ProtocolsFile {
    fn default() -> Self {
        Self {
            stiffness: Some(StiffnessProtocolFile::default()),
            stability: None,
            slip: None,
            disturbance: None,
            servo: None,
            insertion: None,
        }
    }
}

/// Stiffness protocol: ± ramps along each of the six axes.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StiffnessProtocolFile {
    /// Translation amplitudes, m, each from [`super::MIN_TRANSLATION_AMPLITUDE_M`] (1e-6 m:
    /// below it the simulator's contact creep is measured) to 0.1 × the object's size. As many
    /// as `rotation`: they are measured in (translation, rotation) pairs.
    pub translation: Vec<f64>,
    /// Rotation amplitudes, rad, each from [`super::MIN_ROTATION_AMPLITUDE_RAD`] to
    /// [`super::MAX_ROTATION_AMPLITUDE_RAD`].
    pub rotation: Vec<f64>,
    /// Ramp duration, s, in [dt, [`super::MAX_DURATION_S`]].
    pub ramp_s: f64,
    /// Settle duration, s, in [0, [`super::MAX_DURATION_S`]].
    pub settle_s: f64,
    /// Averaging window, s, in [dt, [`super::MAX_DURATION_S`]].
    pub average_s: f64,
    /// Reference point for K, in O, m (default: the compliance center if one is asked, else
    /// the object's centroid).
    #[serde(default)]
    pub reference_O: Option<(f64, f64, f64)>,
}

impl Default for StiffnessProtocolFile {
    fn default() -> Self {
        Self {
            translation: vec![2e-5],
            rotation: vec![4e-4],
            ramp_s: 0.05,
            settle_s: 0.1,
            average_s: 0.05,
            reference_O: None,
        }
    }
}

/// Stability protocol: displace, release, watch.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StabilityProtocolFile {
    /// Initial translation amplitude, m (bounds as the stiffness protocol's).
    pub translation: f64,
    /// Initial rotation amplitude, rad (bounds as the stiffness protocol's).
    pub rotation: f64,
    /// Observation time after release, s, in [dt, [`super::MAX_DURATION_S`]].
    pub observe_s: f64,
    /// Only these axes (0..6 = x, y, z, rx, ry, rz), each at most once; empty = all. A planar
    /// object has only the axes 0, 1 and 5.
    #[serde(default)]
    pub axes: Vec<usize>,
    /// Largest-return search: after every other protocol, per axis, the amplitude is doubled up
    /// to this many times, until the object no longer returns (0 = no search; at most 10;
    /// `--quick` does at most 1).
    #[serde(default)]
    pub doublings: usize,
    /// Then, where the doublings bracket the limit (a returned and a failed amplitude), this
    /// many bisections of the bracket (geometric means; at most 10, `--quick` at most 2); with
    /// any, the measured limit is judged against the predicted one
    /// (`pass.release_limit_rel_tol`; `harness::limits`, thesis Cor. 4.3).
    #[serde(default)]
    pub bisections: usize,
}

/// Slip protocol: a ramped external force on the object until a finger slips.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SlipProtocolFile {
    /// Direction of the ramped force, in O (any non-zero length; normalized on validation).
    pub direction_O: (f64, f64, f64),
    /// Ramp rate, N/s, in (0, [`super::MAX_RAMP_RATE_N_PER_S`]], and `max_force / rate` at
    /// most [`super::MAX_DURATION_S`].
    pub rate_n_per_s: f64,
    /// Maximum force, N, in (0, [`super::MAX_FORCE_N`]].
    pub max_force: f64,
}

/// Disturbance protocol: a short impulse, then a sustained force, on the released object.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceProtocolFile {
    /// Direction of the disturbing force through the centre of mass, in O (any non-zero
    /// length; normalized on validation).
    pub direction_O: (f64, f64, f64),
    /// Impulse, N·s (delivered over one physics step), in [0, [`super::MAX_IMPULSE_N_S`]]. At
    /// least one of the four magnitudes must be > 0.
    pub impulse_n_s: f64,
    /// Sustained force, N, in [0, [`super::MAX_FORCE_N`]].
    pub sustained_n: f64,
    /// Axis of the disturbing moment, in O (needed when a moment is asked for; normalized on
    /// validation).
    #[serde(default)]
    pub moment_axis_O: Option<(f64, f64, f64)>,
    /// Angular impulse about `moment_axis_O`, N·m·s (delivered over one physics step), in
    /// [0, [`super::MAX_ANGULAR_IMPULSE_N_M_S`]].
    #[serde(default)]
    pub angular_impulse_n_m_s: f64,
    /// Sustained moment about `moment_axis_O`, N·m, in [0, [`super::MAX_MOMENT_N_M`]].
    #[serde(default)]
    pub sustained_n_m: f64,
    /// Observation time after each disturbance, s, in [dt, [`super::MAX_DURATION_S`]].
    pub observe_s: f64,
}

/// The servo-limit protocol: trials at factors on every finger's joint stiffness, each from a
/// fresh grasp released, switched and kicked.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ServoProtocolFile {
    /// How long each trial watches the kicked grasp, s, in [dt, [`super::MAX_OBSERVE_S`]].
    pub observe_s: f64,
    /// Bisections of the bracket [f/1.25, 1.25 f] around the measured limit, at most
    /// [`super::MAX_SERVO_BISECTIONS`] (default 3: the bracket's width is then 5.7%).
    #[serde(default = "three")]
    pub bisections: usize,
}

fn three() -> usize {
    3
}

/// Pass criteria.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PassFile {
    /// Relative tolerance measured vs the full model, per eigenvalue of K̃, in
    /// (0, [`super::MAX_REL_TOL`]].
    pub eigen_rel_tol: f64,
    /// Relative tolerance of the measured slip onset vs the Ch. 4 prediction (default 5%), in
    /// (0, [`super::MAX_REL_TOL`]].
    pub slip_onset_rel_tol: f64,
    /// Relative tolerance of an unstable release's measured growth rate vs the full model's
    /// `√(−μ)` (default 10%), in (0, [`super::MAX_REL_TOL`]].
    pub growth_rate_rel_tol: f64,
    /// Relative tolerance of the measured servo limit vs the sampled loop's prediction
    /// (default 10%), in (0, [`super::MAX_REL_TOL`]].
    pub servo_limit_rel_tol: f64,
    /// Relative tolerance of a bisected release limit vs the predicted one (default 10%), in
    /// (0, [`super::MAX_REL_TOL`]].
    pub release_limit_rel_tol: f64,
}

impl Default for PassFile {
    fn default() -> Self {
        Self {
            eigen_rel_tol: 0.02,
            slip_onset_rel_tol: 0.05,
            growth_rate_rel_tol: 0.1,
            servo_limit_rel_tol: 0.1,
            release_limit_rel_tol: 0.1,
        }
    }
}

/// Outputs.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputsFile {
    /// Write MCAP and Rerun recordings.
    pub record: bool,
    /// Write SVG figures.
    pub svg: bool,
    /// Log every Nth physics step to the recordings.
    pub decimation: usize,
}

impl Default for OutputsFile {
    fn default() -> Self {
        Self {
            record: true,
            svg: true,
            decimation: 10,
        }
    }
}
