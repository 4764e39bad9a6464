//! The hand: a simulator-free model and control law of a tendon-driven three-finger hand after
//! the Stanford/JPL hand of the thesis' experiments (§3.4.2, Fig. 3.12–3.13).
//!
//! What lives here, in pipeline order:
//! - [`model`]: the hand loaded from URDF (links, joints, masses, inertias, collision primitives)
//!   plus its tendon routing from RON; [`HandModel::load`], [`HandModel::graspbench_hand`].
//! - [`kinematics`]: forward kinematics of every link, analytic Jacobians of points fixed in the
//!   distal link, the geometric-stiffness term ∂(Jᵀf)/∂θ, inverse kinematics placing the
//!   fingertip sphere tangent to a face, and reachability reports.
//! - [`tendons`]: the n+1 tendon routing (thesis §3.4.2; Salisbury 1982), series-elastic tendon
//!   tensions, excursions and the passive joint stiffness Rᵀ·diag(k_t)·R.
//! - [`stiffness_map`]: fingertip ⇄ joint stiffness (thesis Eq. 3.14 with the geometric term of
//!   \[Cutkosky & Kao 1989\]), the stiffness-control set point and the tendon bound.
//! - [`tension`]: per-tick tendon tension distribution (a Clarabel QP).
//! - [`damping`]: modal joint damping for the stiffness-controlled fingers, its split into an
//!   implicit diagonal share and a coupled remainder, and the remainder's discrete-time filter.
//! - [`controller`]: the one control law: servo-rate joint stiffness control for the grasp (the
//!   thesis' `grasp-at`, Fig. 3.12) driving the series-elastic tendons, with the modal damping
//!   at the physics rate.
//!
//! # Frames and conventions
//! - H is the palm frame: origin at the palm centre on its top face, z up out of the palm. Every
//!   pose, point, axis and force in this module is expressed in H unless its name says otherwise
//!   (`p_D` = a point in the distal link frame D of a finger).
//! - Joint angles θ of one finger are a `Vector3<f64>` ordered base → tip (abduction, proximal
//!   flexion, distal flexion), rad. Positive flexion curls the finger inward (towards the palm
//!   axis); the URDF is checked to be built that way at load.
//! - `f` is always the force the finger exerts **on the object** (N, in H); the object pushes
//!   back on the finger with −f. The joint torque that holds it statically is τ = Jᵀ·f.
//! - Tendons: excursion ℓ(θ) = ℓ₀ + R·θ, tension t = k_t·max(0, x_motor − ℓ(θ)), joint torque
//!   τ = Rᵀ·t (see [`tendons`] for why these signs are consistent).
#![allow(non_snake_case)]

use crate::check::{num, nums, shorten};

pub mod controller;
pub mod damping;
mod files;
pub mod kinematics;
pub mod model;
pub mod stiffness_map;
pub mod tendons;
pub mod tension;

pub use crate::geometry::Primitive;
pub use controller::{
    Actuation, ControlFault, ControlMode, ControllerConfig, FingerCommand, FingerGrasp,
    FingerGraspPlan, FingerLaw, FingerState, HandCommand, HandController, HandState,
    plan_finger_grasp, smoothstep,
};
pub use kinematics::{FingerKinematics, IkSolution, LimitViolation, Reachability, SpatialJacobian};
pub use model::{
    CollisionShape, Finger, GRASPBENCH_HAND_TENDONS, GRASPBENCH_HAND_URDF,
    GRASPBENCH_NOMINAL_GRASP_CENTRE_H, HandModel, Joint, Link,
};
pub use stiffness_map::{JointStiffness, TendonBound, tendon_bound};
pub use tendons::{TendonRouting, TensionVerdict};
pub use tension::{TensionDistributor, TensionMethod, TensionOutcome};

/// Errors of the hand module: bad model files, bad input, unreachable targets, singular
/// postures and solver failures. Answers such as "this torque needs saturated tendons" are not
/// errors (see [`TensionOutcome`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HandError {
    /// An error in one of the hand's files, located: the file, and the 1-based line and column
    /// of the offending element or value when it can be found ([`HandModel::load`]).
    #[error("{path}{}: {source}", at_line_col(*.at))]
    InFile {
        /// The file.
        path: String,
        /// 1-based (line, column), when known.
        at: Option<(usize, usize)>,
        /// What is wrong there.
        #[source]
        source: Box<HandError>,
    },
    /// A model file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A model file is not UTF-8 text.
    #[error("not UTF-8 text: invalid byte 0x{byte:02x} at byte offset {offset}")]
    NotUtf8 {
        /// Offset of the first invalid byte.
        offset: usize,
        /// That byte.
        byte: u8,
    },
    /// The URDF text could not be parsed by urdf-rs.
    #[error("URDF parse error: {source}")]
    Urdf {
        /// The urdf-rs error.
        #[source]
        source: urdf_rs::UrdfError,
    },
    /// The URDF text could not be parsed, and where: what is wrong at the position
    /// [`HandError::InFile`] gives, then urdf-rs's message.
    #[error("URDF parse error: {detail} (urdf-rs: {source})")]
    UrdfAt {
        /// What is malformed at the position.
        detail: String,
        /// The urdf-rs error.
        #[source]
        source: urdf_rs::UrdfError,
    },
    /// The tendon RON text could not be parsed (unknown fields included).
    #[error("tendon routing parse error: {message}")]
    Ron {
        /// 1-based (line, column) of the error, as RON reports it.
        at: (usize, usize),
        /// The RON error, without its position.
        message: String,
    },
    /// The URDF does not describe a hand this module understands (a palm with three
    /// three-revolute-joint fingers each ending in a fingertip sphere).
    #[error("not a three-finger hand: {reason}")]
    Structure {
        /// What is wrong.
        reason: String,
    },
    /// A joint names a link the URDF does not have.
    #[error("joint `{}`: <{role} link=\"{}\"/> names no link of the URDF", shorten(.joint), shorten(.link))]
    UnknownLink {
        /// Joint name.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The link name as written.
        link: String,
    },
    /// A joint of a type other than revolute.
    #[error("joint `{}` has unsupported type {kind}; only revolute joints are allowed", shorten(.joint))]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A revolute joint without a usable `<limit>` (urdf-rs accepts a missing one as 0..0).
    #[error(
        "joint `{}`: <limit> lower {}, upper {}, effort {}, velocity {}: needs finite \
         −2π ≤ lower < upper ≤ 2π rad, effort in (0, {MAX_EFFORT_NM:e}] N·m and velocity in \
         (0, {MAX_VELOCITY_RAD_S:e}] rad/s",
        shorten(.joint), num(*.lower), num(*.upper), num(*.effort), num(*.velocity)
    )]
    InvalidJointLimit {
        /// Joint name.
        joint: String,
        /// Lower limit, rad.
        lower: f64,
        /// Upper limit, rad.
        upper: f64,
        /// Effort limit, N·m.
        effort: f64,
        /// Velocity limit, rad/s.
        velocity: f64,
    },
    /// A joint axis that is zero or not finite.
    #[error("joint `{}`: <axis> xyz = {}: must be finite and non-zero", shorten(.joint), nums(.axis))]
    InvalidAxis {
        /// Joint name.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A pose (`<origin>`) that is not finite or out of range.
    #[error("{element} `{}`: {}: {reason}", shorten(.name), origin_tag(*.within))]
    InvalidOrigin {
        /// `joint` or `link`.
        element: &'static str,
        /// Its name.
        name: String,
        /// The element holding the `<origin>` inside the joint or link, and its index among
        /// its kind (`("inertial", 0)`, `("collision", 2)`); `None` for a joint's own origin.
        within: Option<(&'static str, usize)>,
        /// What is wrong, with the value and the allowed range.
        reason: String,
    },
    /// A link with a non-physical mass or inertia.
    #[error("link `{}`: <inertial><{tag}>: {reason}", shorten(.link))]
    InvalidInertial {
        /// Link name.
        link: String,
        /// The element inside `<inertial>`: `mass` or `inertia`.
        tag: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A collision element that is not a primitive (box, cylinder, capsule, sphere) or has
    /// non-positive or non-finite dimensions.
    #[error("link `{}` collision {index}: {reason}", shorten(.link))]
    InvalidCollision {
        /// Link name.
        link: String,
        /// Index of the collision element in the link.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// A tendon routing field out of range (or a list of the wrong length).
    #[error("tendon routing: {field} = {value}: {allowed}")]
    InvalidTendon {
        /// The field, as a RON path (`tendons[2].pulley_radii_m[1]`, `t_min_n`).
        field: String,
        /// The offending value (or count), as written.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// The routing matrix does not have full column rank (some joint motion is not seen by the
    /// tendons).
    #[error("tendon routing matrix has rank {rank}, needs {joints} (one per joint)")]
    TendonRank {
        /// Numerical rank of R.
        rank: usize,
        /// Number of joints.
        joints: usize,
    },
    /// No strictly positive internal tension exists (Rᵀt = 0, t > 0): the tendons cannot all be
    /// kept taut, the n+1 condition fails.
    #[error(
        "tendon routing violates the n+1 condition: best min tension of Rᵀt = 0, |t|∞ ≤ 1 is {min_tension:e}"
    )]
    NotNPlusOne {
        /// The largest achievable min_i t_i with Rᵀt = 0, ‖t‖∞ ≤ 1 (≤ 0 here).
        min_tension: f64,
    },
    /// Bad numerical input (NaN, non-unit normal, negative stiffness, wrong finger index ...).
    #[error("invalid input {field}: {reason}")]
    InvalidInput {
        /// The argument or field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A finger's mass matrix is not invertible, so its discrete-time damper does not exist.
    #[error("finger {finger}: the mass matrix is not invertible")]
    SingularMass {
        /// Index of the finger's law in the controller.
        finger: usize,
    },
    /// No posture of the finger places its fingertip at the target (even ignoring limits).
    #[error(
        "finger {finger}: target out of reach, closest tip-centre distance {residual_m:.3e} m (within limits)"
    )]
    Unreachable {
        /// Finger index.
        finger: usize,
        /// Distance between the target and the closest reachable tip centre, m.
        residual_m: f64,
    },
    /// The target is reachable only by violating a joint limit.
    #[error(
        "finger {finger}: target needs joint `{joint}` at {angle:.4} rad, outside its limits [{lower:.4}, {upper:.4}]"
    )]
    JointLimit {
        /// Finger index.
        finger: usize,
        /// Joint name.
        joint: String,
        /// The angle the target needs, rad.
        angle: f64,
        /// Lower limit, rad.
        lower: f64,
        /// Upper limit, rad.
        upper: f64,
    },
    /// The finger Jacobian (or a stiffness matrix that must be inverted) is singular.
    #[error("finger {finger}: singular {what} (smallest singular value {sigma_min:.3e})")]
    Singular {
        /// Finger index.
        finger: usize,
        /// Which matrix.
        what: &'static str,
        /// Its smallest singular value.
        sigma_min: f64,
    },
    /// A convex solver failed (not an infeasible answer — a numerical failure).
    #[error("{what}: solver failed with status {status}")]
    Solver {
        /// Which problem.
        what: &'static str,
        /// The Clarabel status or setup error.
        status: String,
    },
}

/// Largest joint effort limit accepted from a URDF, N·m (a hand's joints give a few N·m).
pub const MAX_EFFORT_NM: f64 = 1e4;
/// Largest joint velocity limit accepted from a URDF, rad/s.
pub const MAX_VELOCITY_RAD_S: f64 = 1e4;

/// How an [`HandError::InvalidOrigin`] names its `<origin>`.
fn origin_tag(within: Option<(&'static str, usize)>) -> String {
    match within {
        None => "<origin>".into(),
        Some(("collision", i)) => format!("<collision> {i} <origin>"),
        Some((tag, _)) => format!("<{tag}><origin>"),
    }
}

/// `:line:col` or nothing.
fn at_line_col(at: Option<(usize, usize)>) -> String {
    at.map_or(String::new(), |(l, c)| format!(":{l}:{c}"))
}

/// Check that every entry of a vector is finite.
pub(crate) fn check_finite3(
    field: &'static str,
    v: &nalgebra::Vector3<f64>,
) -> Result<(), HandError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(HandError::InvalidInput {
            field,
            reason: format!("not finite: {v:?}"),
        })
    }
}

/// Check that every entry of a matrix is finite.
pub(crate) fn check_finite33(
    field: &'static str,
    m: &nalgebra::Matrix3<f64>,
) -> Result<(), HandError> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(HandError::InvalidInput {
            field,
            reason: format!("not finite: {m:?}"),
        })
    }
}
