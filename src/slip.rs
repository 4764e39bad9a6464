//! Grasping with slip (thesis Ch. 4, §4.1–4.2): when the fingers of a spring grasp slip, how far
//! the object may be displaced or loaded before they do, and how to scale the springs so that
//! they do not (Cor. 4.1) or so that a slipping finger sticks again inside its independent
//! region (Cor. 4.2).
//!
//! # Model
//! A [`SlipModel`] lumps the virtual springs of each contact ([`SpringSet::from_contacts`]) into a
//! [`Finger`]. A *sticking* finger (hard or soft finger, [`TipMotion::Stick`] springs) has the
//! 3×3 stiffness `K_F = Σ k k̂ k̂ᵀ` of its linear springs and the equilibrium force
//! `F₀ = −Σ k σ₀ k̂` on the object. The springs' lines of action are fixed in space and the tip is
//! glued to the material point `p` of the object, so after the finite displacement
//! `p ↦ p' = q + R(p − q) + d` (the convention of [`SpringSet::exact_potential`]) every spring's
//! compression is `σ = σ₀ + k̂·(p' − p)` (Eq. 4.1) and the contact force is **exactly**
//!
//! `F = F₀ − K_F (p' − p)` (Eq. 4.1, 4.4),
//!
//! while the friction cone turns with the object: its axis is the displaced normal `R n`. The
//! normal force is `f_n = −F·(R n)`, the tangential force `f_t = F + f_n R n`, and the finger
//! sticks while `‖f_t‖ ≤ μ f_n` (soft fingers also `|τ_n| ≤ μ_t f_n`, see [`crate::contact`]).
//! The friction angle `ψ = atan(‖f_t‖/f_n)` generalizes Eq. 4.2 (`tan ψ = k_t σ_t / (k_n σ_n)`).
//! A *sliding* finger (frictionless, [`TipMotion::Slide`]/[`TipMotion::Arc`]) never sticks; it
//! only loses contact when its compression vanishes.
//!
//! The *linearized* model keeps the first-order terms in `x = (d, δ)`: in the object frame,
//! `F̃(x) = F₀ − K_F (d + δ × r) − δ × F₀` (`r = p − q`; the last term is the turning of the
//! cone), which is what a quasi-static load `x = K⁻¹ W` (Cor. 4.1) is paired with. For pure
//! translations both models coincide exactly.
//!
//! # What is computed
//! - [`SlipModel::contact_state`]: force, friction angle, normal/tangential force of a contact
//!   after a finite displacement (Eq. 4.1–4.3), 2D and 3D.
//! - [`SlipModel::stick_cone`] / [`SlipModel::planar_stick_cone`]: the fingertip positions for
//!   which a finger sticks (Fig. 4.3, Eq. 4.4).
//! - [`SlipModel::slip_along`], [`SlipModel::slip_axes`]: the largest displacement along a
//!   direction / the six axes before a finger slips or loses contact, and which one.
//! - [`SlipModel::displacement_under`], [`SlipModel::wrench_onset`],
//!   [`SlipModel::stiffness_scale`]: the quasi-static response `x = K⁻¹ W`, the load at which the
//!   first finger slips, and the stiffness scale for a disturbance bound (Cor. 4.1).
//! - [`SlipModel::stick_region`], [`SlipModel::compression_scale`]: where a slipping finger
//!   sticks again on its face, and the compression scale that keeps it inside a region
//!   (Cor. 4.2).
//! - [`SlipModel::contact_loss_along`]: the displacement at which a finger loses contact.
//!
//! # Which scale (Cor. 4.1)
//! Scaling every stiffness by `s` *keeping the forces* (`σ₀ → σ₀/s`, Algorithm 3.1) scales the
//! response to a load by `1/s` and `K_F` by `s`, so the force change at the fingers,
//! `K_F (d + δ × r)`, is unchanged: for loads whose response is a pure translation the slip
//! onset does not depend on `s` at all (the test `onset_is_independent_of_keep_force_scale`),
//! and otherwise only through `Kp` and the cone turning. The lever that keeps fingers stuck is the
//! preload: scaling the stiffnesses *keeping the compressions* (the bias positions of the hand,
//! §4.2.2) scales `F₀` by `s` while the force change under a given load stays the same, so the
//! onset load scales by `s` and a finite scale always exists. That is the scale
//! [`SlipModel::stiffness_scale`] returns.

use crate::contact::{ContactModel, PointContact};
use crate::screw::{Twist, Wrench, skew};
use crate::stiffness::{
    GraspStiffness, LinearSpring, SpringSet, StiffnessError, TipMotion, ZERO_EIGENVALUE_REL,
};
use nalgebra::{
    Matrix2, Matrix3, Matrix3x6, Matrix6, Point3, Rotation3, SymmetricEigen, Unit, Vector2,
    Vector3, Vector6,
};
use serde::{Deserialize, Serialize};

/// Relative tolerance for a spring tip to count as at its contact point (of `1 + |p|`, m).
const TIP_TOL: f64 = 1e-9;
/// Samples of the exact event function over the search interval before bracketing a root.
const SCAN_SAMPLES: usize = 512;
/// Samples over the tangent circle before refining a worst-case direction.
const CIRCLE_SAMPLES: usize = 720;

/// Errors of the slip analysis (bad input or a grasp the analysis does not apply to).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SlipError {
    /// The spring set is malformed.
    #[error("springs: {0}")]
    Stiffness(#[from] StiffnessError),
    /// A spring names a contact that does not exist.
    #[error("spring {spring} names contact {contact}, but there are {count} contacts")]
    UnknownContact {
        /// Index of the linear (or angular) spring.
        spring: usize,
        /// The contact it names.
        contact: usize,
        /// Number of contacts given.
        count: usize,
    },
    /// A spring's tip is not at its contact point.
    #[error("spring {spring}: tip is {distance:e} m from contact {contact}")]
    TipOffContact {
        /// Index of the linear spring.
        spring: usize,
        /// Its contact.
        contact: usize,
        /// Distance between the tip and the contact point, m.
        distance: f64,
    },
    /// A contact mixes sticking and sliding springs.
    #[error("contact {contact} mixes sticking and sliding springs")]
    MixedMotion {
        /// Index of the contact.
        contact: usize,
    },
    /// Sticking springs on a frictionless contact.
    #[error("contact {contact} is frictionless but its springs stick")]
    StickOnFrictionless {
        /// Index of the contact.
        contact: usize,
    },
    /// An angular spring on a contact that is not a soft finger.
    #[error("contact {contact} has an angular spring but is not a soft finger")]
    TorsionWithoutSoftFinger {
        /// Index of the contact.
        contact: usize,
    },
    /// No contact carries a spring.
    #[error("no spring is attached to a contact")]
    NoFingers,
    /// The index does not name a finger of the model.
    #[error("contact {contact} has no springs (not a finger of the model)")]
    NotAFinger {
        /// Index of the contact.
        contact: usize,
    },
    /// The query needs a sticking finger.
    #[error("contact {contact} slides without friction; it has no stick cone")]
    NotSticking {
        /// Index of the contact.
        contact: usize,
    },
    /// A finger's stiffness `K_F` is singular where the query needs it invertible.
    #[error(
        "contact {contact}: finger stiffness is singular (min eigenvalue {min_eigenvalue:e} N/m)"
    )]
    SingularFingerStiffness {
        /// Index of the contact.
        contact: usize,
        /// Smallest eigenvalue of `K_F`.
        min_eigenvalue: f64,
    },
    /// A planar query on a finger that is not in the xy-plane.
    #[error("contact {contact} is not planar (point, normal and springs must lie in z = 0)")]
    NotPlanar {
        /// Index of the contact.
        contact: usize,
    },
    /// The grasp stiffness is not positive definite: there is no quasi-static response.
    #[error(
        "grasp stiffness is not positive definite (min eigenvalue of K̃ {min_eigenvalue:e} N/m, max {max_eigenvalue:e})"
    )]
    NotStable {
        /// Smallest eigenvalue of the normalized `K̃`.
        min_eigenvalue: f64,
        /// Largest eigenvalue of `K̃`.
        max_eigenvalue: f64,
    },
    /// A numeric input is NaN or infinite.
    #[error("`{field}` is not finite")]
    NonFinite {
        /// Which input.
        field: &'static str,
    },
    /// A numeric input is out of range.
    #[error("`{field}` = {value} is out of range ({expected})")]
    OutOfRange {
        /// Which input.
        field: &'static str,
        /// The value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A direction is zero.
    #[error("`{field}` is zero")]
    ZeroDirection {
        /// Which input.
        field: &'static str,
    },
    /// Lengths of parallel inputs differ.
    #[error("`{what}` has {got} entries, expected {expected}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Actual count.
        got: usize,
    },
    /// A region is malformed.
    #[error("region of contact {contact}: {reason}")]
    InvalidRegion {
        /// Index of the contact.
        contact: usize,
        /// What is wrong.
        reason: String,
    },
}

/// How a finger's tip moves on the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FingerKind {
    /// Friction: the tip sticks until the force leaves the friction cone.
    Stick,
    /// Frictionless: the tip slides; the finger can only lose contact.
    Slide,
}

/// The angular spring of a soft finger (Eq. 3.23–3.25).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Torsion {
    /// Angular stiffness, N·m/rad.
    pub stiffness: f64,
    /// Angular compression at equilibrium, rad (moment on the object `−k σ₀ n`).
    pub compression: f64,
}

/// The springs of one contact, lumped.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finger {
    /// Index of the contact.
    pub contact: usize,
    /// Contact point in O, m.
    pub p_O: Point3<f64>,
    /// Outward unit normal of the object at the contact, in O.
    pub n_O: Unit<Vector3<f64>>,
    /// Coulomb coefficient μ.
    pub mu: f64,
    /// Torsional coefficient μ_t, m (soft fingers).
    pub mu_t: f64,
    /// Sticking or sliding.
    pub kind: FingerKind,
    /// `K_F = Σ k k̂ k̂ᵀ` of the finger's linear springs, in O, N/m (Eq. 4.4).
    pub stiffness_O: Matrix3<f64>,
    /// Force of the finger on the object at equilibrium, `F₀ = −Σ k σ₀ k̂`, in O, N.
    pub force_O: Vector3<f64>,
    /// The angular spring of a soft finger.
    pub torsion: Option<Torsion>,
    /// Point, normal and every spring direction lie in the plane z = 0.
    pub planar: bool,
    /// Indices of the finger's linear springs in the spring set.
    pub springs: Vec<usize>,
}

impl Finger {
    /// Equilibrium normal force `f_n₀ = −F₀·n`, N.
    pub fn normal_force(&self) -> f64 {
        -self.force_O.dot(&self.n_O)
    }

    /// Equilibrium tangential force `F₀ + f_n₀ n`, N.
    pub fn tangential_force(&self) -> Vector3<f64> {
        self.force_O + self.n_O.into_inner() * self.normal_force()
    }

    /// Equilibrium torsion `τ_n₀ = −k σ₀` (moment about n on the object), N·m.
    pub fn torsion_moment(&self) -> f64 {
        self.torsion.map_or(0.0, |t| -t.stiffness * t.compression)
    }

    /// The finger's bias position `p_b = p + K_F⁻¹ F₀` (Eq. 4.4: the tip position where all its
    /// springs are relaxed; the force on the object with the tip at `y` is `K_F (p_b − y)`).
    /// `None` if `K_F` is singular.
    pub fn bias_position(&self) -> Option<Point3<f64>> {
        let k = self.completed_stiffness();
        k.cholesky().map(|c| self.p_O + c.solve(&self.force_O))
    }

    /// `K_F`, completed for planar fingers with a decoupled out-of-plane stiffness (the mean of
    /// the in-plane ones) when the finger has no spring along z: in-plane answers are unaffected.
    fn completed_stiffness(&self) -> Matrix3<f64> {
        let mut k = self.stiffness_O;
        if self.planar && k[(2, 2)] <= 0.0 {
            k[(2, 2)] = 0.5 * (k[(0, 0)] + k[(1, 1)]).max(f64::MIN_POSITIVE);
        }
        k
    }

    /// Whether point and normal lie in z = 0 and every spring is in-plane or along ±ẑ (the
    /// in-plane behaviour is then decoupled from z).
    fn in_plane(&self) -> bool {
        self.p_O.z == 0.0
            && self.n_O.z == 0.0
            && self.stiffness_O[(0, 2)] == 0.0
            && self.stiffness_O[(1, 2)] == 0.0
            && self.force_O.z == 0.0
    }

    /// Tangent basis of the contact: `(t, ẑ)` with `t = ẑ × n` for in-plane fingers (so that the
    /// first tangent is the in-plane one), else [`crate::contact::tangent_basis`].
    fn tangents(&self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.n_O.into_inner();
        if self.in_plane() {
            (Vector3::z().cross(&n), Vector3::z())
        } else {
            crate::contact::tangent_basis(&n)
        }
    }
}

/// The state of one contact after a displacement (Eq. 4.1–4.2).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactState {
    /// Index of the contact.
    pub contact: usize,
    /// Force on the object, in O (space-fixed axes), N.
    pub force_O: Vector3<f64>,
    /// The contact normal after the displacement, `R n`, in O.
    pub normal_O: Vector3<f64>,
    /// Normal force `f_n = −F·(R n)`, N (≤ 0: contact lost).
    pub normal_force: f64,
    /// Tangential force `F + f_n R n`, in O, N (zero for sliding fingers).
    pub tangential_O: Vector3<f64>,
    /// Torsion about the displaced normal, N·m (soft fingers; else 0).
    pub torsion: f64,
    /// Friction angle `ψ = atan2(‖f_t‖, f_n)` to the displaced normal, rad.
    pub psi: f64,
    /// Friction angle to the undisplaced normal (the thesis' Eq. 4.2 as written, which neglects
    /// the turning of the cone), rad.
    pub psi_fixed: f64,
    /// `max(‖f_t‖/(μ f_n), |τ|/(μ_t f_n))`: < 1 sticks; ∞ when `f_n ≤ 0` (0/0 counts as 0).
    pub ratio: f64,
    /// Classification.
    pub status: ContactStatus,
}

impl ContactState {
    /// Signed planar friction angle (Eq. 4.2): `tan ψ = −(F·t)/f_n` with `t = ẑ × (R n)`; with
    /// springs along `n` and `t` this is `k_t σ_t / (k_n σ_n)`.
    pub fn planar_angle(&self) -> f64 {
        let t = Vector3::z().cross(&self.normal_O);
        (-self.force_O.dot(&t)).atan2(self.normal_force)
    }
}

/// Whether a contact sticks, slips or has lost contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ContactStatus {
    /// Inside the friction cone (or a sliding finger in contact).
    Stick,
    /// On or outside the friction cone (translational or torsional).
    Slip,
    /// Normal force ≤ 0 (or the tip left the arc it slides on).
    Lost,
}

/// The event ending the stick phase of a finger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum EventKind {
    /// `‖f_t‖ = μ f_n`.
    Slip,
    /// `|τ_n| = μ_t f_n` (soft finger).
    TorsionalSlip,
    /// `f_n = 0`.
    LossOfContact,
}

/// A finger's first event along a path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FingerEvent {
    /// Index of the contact.
    pub contact: usize,
    /// Multiple of the direction at which it happens (≥ 0; 0 = already slipping).
    pub scale: f64,
    /// What happens.
    pub kind: EventKind,
}

/// The first events along a ray `s ↦ s·direction`, `s ≥ 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limit {
    /// The earliest event over all fingers; `None`: no event for `s ≤ searched`.
    pub first: Option<FingerEvent>,
    /// Each finger's first event, in the order of [`SlipModel::fingers`].
    pub per_finger: Vec<Option<FingerEvent>>,
    /// Extent of the search in `s`: `f64::INFINITY` when a closed form proves the absence of
    /// further events.
    pub searched: f64,
}

/// Kinematic model for displacement queries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kinematics {
    /// Finite rigid displacement (Eq. 4.1 as printed, plus the turning of the cone); events by a
    /// bracketed 1-D root find.
    Exact,
    /// First order in the displacement; events in closed form (a quadratic per finger).
    Linear,
}

/// Displacement limits along one axis, both senses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisLimit {
    /// Axis: 0..3 translations x, y, z (m), 3..6 rotations about x, y, z through the reference
    /// point (rad).
    pub axis: usize,
    /// Along `+e_axis`.
    pub positive: Limit,
    /// Along `−e_axis`.
    pub negative: Limit,
}

/// A bound on the external disturbance wrench (about the model's reference point), for
/// Cor. 4.1. Both are symmetric about zero.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum WrenchBound {
    /// `|f_j| ≤ half_width.force_j`, `|m_j| ≤ half_width.moment_j`.
    Box {
        /// Half-widths, N and N·m (≥ 0).
        half_width: Wrench,
    },
    /// `‖f‖ ≤ force` and `‖m‖ ≤ moment`.
    Ball {
        /// Force radius, N (≥ 0).
        force: f64,
        /// Moment radius, N·m (≥ 0).
        moment: f64,
    },
}

impl WrenchBound {
    fn validate(&self) -> Result<(), SlipError> {
        let vals: Vec<f64> = match self {
            WrenchBound::Box { half_width } => half_width.to_vector().iter().copied().collect(),
            WrenchBound::Ball { force, moment } => vec![*force, *moment],
        };
        for v in vals {
            if !v.is_finite() {
                return Err(SlipError::NonFinite { field: "bound" });
            }
            if v < 0.0 {
                return Err(SlipError::OutOfRange {
                    field: "bound",
                    value: v,
                    expected: "≥ 0",
                });
            }
        }
        Ok(())
    }

    /// Support function `h(v) = max_{W ∈ B} v·W` and its maximizer, `v = (v_f, v_m)`.
    fn support(&self, v: &Vector6<f64>) -> (f64, Vector6<f64>) {
        match self {
            WrenchBound::Box { half_width } => {
                let h = half_width.to_vector();
                let w = Vector6::from_fn(|i, _| h[i] * v[i].signum());
                (v.dot(&w), w)
            }
            WrenchBound::Ball { force, moment } => {
                let vf = v.fixed_rows::<3>(0).into_owned();
                let vm = v.fixed_rows::<3>(3).into_owned();
                let wf = if vf.norm() > 0.0 {
                    vf * (*force / vf.norm())
                } else {
                    Vector3::zeros()
                };
                let wm = if vm.norm() > 0.0 {
                    vm * (*moment / vm.norm())
                } else {
                    Vector3::zeros()
                };
                let w = Vector6::new(wf.x, wf.y, wf.z, wm.x, wm.y, wm.z);
                (force * vf.norm() + moment * vm.norm(), w)
            }
        }
    }
}

/// Result of [`SlipModel::stiffness_scale`] (Cor. 4.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StiffnessScale {
    /// Smallest factor `s` on every stiffness (compressions kept, so preloads scale by `s`) for
    /// which no finger slips or loses contact under any wrench of the bound (to first order);
    /// `< 1` means the current springs have margin. 0 for a zero bound.
    pub scale: f64,
    /// Each finger's own smallest scale, in the order of [`SlipModel::fingers`].
    pub per_finger: Vec<f64>,
    /// The finger that sets the scale (`None` for a zero bound).
    pub critical_contact: Option<usize>,
    /// The worst wrench of the bound for that finger.
    pub critical_wrench: Wrench,
    /// What it does there.
    pub kind: EventKind,
}

/// A region of the face around a contact, to keep a slipping finger in (Cor. 4.2).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FaceRegion {
    /// The disk of this radius (m) about the contact point (planar fingers: the segment of this
    /// half-length along the edge).
    Disk {
        /// Radius, m (> 0).
        radius: f64,
    },
    /// A convex polygon on the face plane containing the contact point, vertices in O in
    /// either order (planar fingers: the polygon's extent along the edge is used).
    Polygon {
        /// Vertices in O, m.
        vertices_O: Vec<Point3<f64>>,
    },
}

/// Where a slipping finger sticks again on its face (Fig. 4.3–4.4).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum StickRegion {
    /// The stick cone cuts the face in an ellipse `{c + a ω₁ + b ω₂ : ω₁² + ω₂² ≤ 1}`.
    Ellipse {
        /// Centre, in O, m.
        center_O: Point3<f64>,
        /// The two (conjugate) semi-axis vectors in the face plane, in O, m.
        axes_O: [Vector3<f64>; 2],
    },
    /// The stick set on the face is unbounded (the cone is too wide for the face).
    Unbounded,
}

impl StickRegion {
    /// Support `max_{y ∈ region} g·(y − p)` for a direction `g` in the face plane.
    fn support(&self, p: &Point3<f64>, g: &Vector3<f64>) -> f64 {
        match self {
            StickRegion::Ellipse { center_O, axes_O } => {
                g.dot(&(center_O - p)) + g.dot(&axes_O[0]).hypot(g.dot(&axes_O[1]))
            }
            StickRegion::Unbounded => f64::INFINITY,
        }
    }
}

/// One finger's answer to Cor. 4.2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FingerCompression {
    /// Index of the contact.
    pub contact: usize,
    /// Largest compression scale keeping the finger's stick region inside its face region
    /// (`None`: unbounded stick region, no scale does).
    pub max_scale: Option<f64>,
    /// Farthest the finger can slide from the contact point at scale 1 (the farthest point of
    /// its stick region), m; distances scale linearly with the compression scale.
    pub slide_distance: f64,
}

/// Result of [`SlipModel::compression_scale`] (Cor. 4.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompressionScale {
    /// The largest scale on every compression `σ₀` (stiffnesses kept) for which every finger that
    /// was given a region sticks inside it after slipping; `None` if some finger's stick region
    /// is unbounded.
    pub scale: Option<f64>,
    /// The finger that sets it.
    pub critical_contact: Option<usize>,
    /// Per finger given a region.
    pub fingers: Vec<FingerCompression>,
}

/// The stick cone of a sticking finger in 3D (Fig. 4.3, Eq. 4.4): the tip positions `y` for
/// which the force `K_F (p_b − y)` on the object lies in the friction cone at the contact.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StickCone {
    /// Apex: the bias position `p_b`, in O, m.
    pub apex_O: Point3<f64>,
    /// Outward normal of the face, in O.
    pub normal_O: Unit<Vector3<f64>>,
    /// Finger stiffness `K_F`, in O, N/m.
    pub stiffness_O: Matrix3<f64>,
    /// Coulomb coefficient.
    pub mu: f64,
    /// When `K_F n ∥ n`: the half-angles of the (elliptic) cone along its two principal tangent
    /// directions, `tan ψ*_j = μ k_n / k_tj` (Fig. 4.3: the cone of angle `2ψ*`), with those
    /// directions; `None` otherwise.
    pub half_angles: Option<[(f64, Vector3<f64>); 2]>,
}

impl StickCone {
    /// Whether the finger sticks with its tip at `y` (in O): `w = K_F (y − p_b)` has
    /// `‖w − (w·n) n‖ ≤ μ w·n`.
    pub fn contains(&self, y: &Point3<f64>) -> bool {
        let w = self.stiffness_O * (y - self.apex_O);
        let n = self.normal_O.into_inner();
        let wn = w.dot(&n);
        wn >= 0.0 && (w - n * wn).norm() <= self.mu * wn
    }
}

/// The stick cone of a planar sticking finger (Fig. 4.3): a planar wedge with apex at the bias
/// position.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarStickCone {
    /// Apex (bias position), in O (z = 0), m.
    pub apex_O: Point3<f64>,
    /// The two edge directions (unit, in the xy-plane), `K⁻¹(n ∓ μ t)` normalized,
    /// `t = ẑ × n`, `K` the in-plane 2×2 finger stiffness.
    pub edges_O: [Vector3<f64>; 2],
    /// Half the angle between the edges, rad (`atan(μ k_n / k_t)` for springs along n and t).
    pub half_angle: f64,
    /// In-plane stiffness `[[nᵀKn, nᵀKt], [tᵀKn, tᵀKt]]` on `(n, t)` coordinates, N/m.
    pub stiffness_nt: Matrix2<f64>,
    /// Outward normal (in-plane), in O.
    pub normal_O: Vector3<f64>,
    /// Coulomb coefficient.
    pub mu: f64,
}

impl PlanarStickCone {
    /// Whether the finger sticks with its tip at `y` (in O, z ignored).
    pub fn contains(&self, y: &Point3<f64>) -> bool {
        let n = self.normal_O;
        let t = Vector3::z().cross(&n);
        let v = y - self.apex_O;
        let w = self.stiffness_nt * Vector2::new(v.dot(&n), v.dot(&t));
        w.x >= 0.0 && w.y.abs() <= self.mu * w.x
    }
}

/// A grasp prepared for slip analysis: fingers lumped from a spring set, the grasp stiffness
/// about a reference point.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct SlipModel {
    fingers: Vec<Finger>,
    springs: SpringSet,
    stiffness: GraspStiffness,
}

/// Per-finger first-order model along a direction: `f_n(s) = a0 + a1 s`,
/// `f_t(s) = c0 + c1 s` (tangent coordinates), `τ(s) = tau0 + tau1 s`.
#[derive(Debug, Clone, Copy)]
struct Ray {
    a0: f64,
    a1: f64,
    c0: Vector2<f64>,
    c1: Vector2<f64>,
    tau0: f64,
    tau1: f64,
}

impl SlipModel {
    /// Lumps the springs of each contact into a finger (springs with `contact: None` count in
    /// `K` but are no finger), and computes `K = Ks + Kp + Kc` about `reference_O`. O(n).
    ///
    /// ```
    /// use graspbench::contact::{ContactModel, PointContact};
    /// use graspbench::equilibrium::ContactForce;
    /// use graspbench::screw::{Twist, Wrench};
    /// use graspbench::slip::SlipModel;
    /// use graspbench::stiffness::{ContactStiffness, SpringSet};
    /// use nalgebra::{Point3, Vector3};
    /// // Two hard fingers squeezing a block with 1 N along x.
    /// let hard = ContactModel::HardFinger { mu: 0.5 };
    /// let contacts = [
    ///     PointContact::new(Point3::new(0.02, 0.0, 0.0), Vector3::x(), hard).unwrap(),
    ///     PointContact::new(Point3::new(-0.02, 0.0, 0.0), -Vector3::x(), hard).unwrap(),
    /// ];
    /// let f = |v: Vector3<f64>, p: Point3<f64>| ContactForce {
    ///     local: [1.0, 0.0, 0.0, 0.0], force_O: v, torsion_O: Vector3::zeros(),
    ///     wrench_O: Wrench::from_force_at(v, &p), ratio: 0.0 };
    /// let forces = [f(-Vector3::x(), contacts[0].p), f(Vector3::x(), contacts[1].p)];
    /// let springs = SpringSet::from_contacts(&contacts, &forces,
    ///     &[ContactStiffness::isotropic(1000.0, 0.0); 2]).unwrap();
    /// let model = SlipModel::new(&contacts, &springs, Point3::origin()).unwrap();
    /// // Sliding the block along y: each finger slips at tan ψ = y/σ_n = μ (Eq. 4.3), y = 0.5 mm.
    /// let lim = model.slip_along(&Twist::translation(Vector3::y()), 1.0,
    ///     graspbench::slip::Kinematics::Exact).unwrap();
    /// assert!((lim.first.unwrap().scale - 0.5e-3).abs() < 1e-12);
    /// ```
    #[allow(non_snake_case)]
    pub fn new(
        contacts: &[PointContact],
        springs: &SpringSet,
        reference_O: Point3<f64>,
    ) -> Result<Self, SlipError> {
        springs.validate()?;
        if !reference_O.coords.iter().all(|v| v.is_finite()) {
            return Err(SlipError::NonFinite {
                field: "reference_O",
            });
        }
        let stiffness = springs.stiffness(&reference_O)?;
        let count = contacts.len();
        let mut fingers: Vec<Option<Finger>> = vec![None; count];
        for (j, s) in springs.linear.iter().enumerate() {
            let Some(i) = s.contact else { continue };
            let c = contacts.get(i).ok_or(SlipError::UnknownContact {
                spring: j,
                contact: i,
                count,
            })?;
            let distance = (s.p - c.p).norm();
            if distance > TIP_TOL * (1.0 + c.p.coords.norm()) {
                return Err(SlipError::TipOffContact {
                    spring: j,
                    contact: i,
                    distance,
                });
            }
            let kind = match s.motion {
                TipMotion::Stick => FingerKind::Stick,
                TipMotion::Slide | TipMotion::Arc { .. } => FingerKind::Slide,
            };
            if kind == FingerKind::Stick && matches!(c.model, ContactModel::Frictionless) {
                return Err(SlipError::StickOnFrictionless { contact: i });
            }
            let f = fingers[i].get_or_insert_with(|| Finger {
                contact: i,
                p_O: c.p,
                n_O: c.n,
                mu: c.model.mu(),
                mu_t: c.model.mu_t(),
                kind,
                stiffness_O: Matrix3::zeros(),
                force_O: Vector3::zeros(),
                torsion: None,
                planar: c.p.z == 0.0 && c.n.z == 0.0,
                springs: Vec::new(),
            });
            if f.kind != kind {
                return Err(SlipError::MixedMotion { contact: i });
            }
            let k = s.k_hat.into_inner();
            f.stiffness_O += k * k.transpose() * s.stiffness;
            f.force_O += s.force();
            f.planar &= k.z == 0.0;
            f.springs.push(j);
        }
        let nl = springs.linear.len();
        for (j, a) in springs.angular.iter().enumerate() {
            let Some(i) = a.contact else { continue };
            let c = contacts.get(i).ok_or(SlipError::UnknownContact {
                spring: nl + j,
                contact: i,
                count,
            })?;
            let Some(f) = fingers[i].as_mut() else {
                return Err(SlipError::TorsionWithoutSoftFinger { contact: i });
            };
            if !matches!(c.model, ContactModel::SoftFinger { .. }) || f.kind != FingerKind::Stick {
                return Err(SlipError::TorsionWithoutSoftFinger { contact: i });
            }
            // Axis must be the normal for τ_n to be the torsion the soft-finger cone bounds.
            if (a.axis.into_inner() - c.n.into_inner()).norm() > 1e-9 {
                return Err(SlipError::TorsionWithoutSoftFinger { contact: i });
            }
            f.torsion = Some(Torsion {
                stiffness: a.stiffness,
                compression: a.compression,
            });
        }
        let fingers: Vec<Finger> = fingers.into_iter().flatten().collect();
        if fingers.is_empty() {
            return Err(SlipError::NoFingers);
        }
        Ok(Self {
            fingers,
            springs: springs.clone(),
            stiffness,
        })
    }

    /// The fingers, in increasing contact index.
    pub fn fingers(&self) -> &[Finger] {
        &self.fingers
    }

    /// The grasp stiffness about the reference point (Eq. 3.29–3.35, 4.6).
    pub fn stiffness(&self) -> &GraspStiffness {
        &self.stiffness
    }

    /// The reference point in O.
    #[allow(non_snake_case)]
    pub fn reference_O(&self) -> Point3<f64> {
        self.stiffness.reference_O
    }

    fn finger_index(&self, contact: usize) -> Result<usize, SlipError> {
        self.fingers
            .iter()
            .position(|f| f.contact == contact)
            .ok_or(SlipError::NotAFinger { contact })
    }

    /// The exact state of contact `contact` after the finite displacement `t` about the
    /// reference point (rotation `exp([δ]×)` about it, then translation `d`).
    ///
    /// Thesis Eq. 4.1: `σ = σ₀ + (R p − p)·k̂ + d·k̂` per spring, i.e. `F = F₀ − K_F (p' − p)`
    /// for a sticking finger; Eq. 4.2: `tan ψ = k_t σ_t / (k_n σ_n)` generalized to
    /// `ψ = atan2(‖f_t‖, f_n)` against the displaced normal `R n` (and `psi_fixed` against the
    /// undisplaced one, as printed). Sliding fingers: the normal force `Σ k σ` with the exact
    /// compressions of [`LinearSpring::exact_compression`]. O(springs of the finger).
    pub fn contact_state(&self, contact: usize, t: &Twist) -> Result<ContactState, SlipError> {
        check_twist("t", t)?;
        let i = self.finger_index(contact)?;
        let r = Rotation3::new(t.rotation);
        Ok(self.state_exact(i, &r, &t.translation))
    }

    /// [`SlipModel::contact_state`] for a planar displacement (rotation about z).
    pub fn contact_state_2d(
        &self,
        contact: usize,
        t: &crate::screw::Twist2,
    ) -> Result<ContactState, SlipError> {
        self.contact_state(contact, &t.to_3d())
    }

    /// The first-order state after the displacement `x` (module docs: `F̃(x) = F₀ − K_F (d + δ×r)
    /// − δ × F₀` in the object frame; the normal is then the undisplaced one).
    pub fn contact_state_linear(
        &self,
        contact: usize,
        x: &Twist,
    ) -> Result<ContactState, SlipError> {
        check_twist("x", x)?;
        let i = self.finger_index(contact)?;
        let f = &self.fingers[i];
        let n = f.n_O.into_inner();
        let xv = displacement_vector(x);
        let (force, torsion) = match f.kind {
            FingerKind::Stick => {
                let j = self.stick_jacobian(i);
                let tau = f.torsion_moment()
                    - f.torsion
                        .map_or(0.0, |tr| tr.stiffness * n.dot(&x.rotation));
                (f.force_O + j * xv, tau)
            }
            FingerKind::Slide => {
                let q = self.reference_O();
                let fn_: f64 = f
                    .springs
                    .iter()
                    .map(|&j| {
                        let s = &self.springs.linear[j];
                        s.stiffness * (s.compression + s.spatial_vector(&q).dot(&xv))
                    })
                    .sum();
                (-n * fn_, 0.0)
            }
        };
        Ok(classify(f, force, n, n, torsion))
    }

    fn state_exact(&self, i: usize, r: &Rotation3<f64>, d: &Vector3<f64>) -> ContactState {
        let f = &self.fingers[i];
        let q = self.reference_O();
        let n0 = f.n_O.into_inner();
        let n = r * n0;
        match f.kind {
            FingerKind::Stick => {
                let u = (q + r * (f.p_O - q) + d) - f.p_O;
                let force = f.force_O - f.stiffness_O * u;
                let torsion = f.torsion.map_or(0.0, |tr| {
                    let a = crate::stiffness::AngularSpring {
                        axis: f.n_O,
                        p: f.p_O,
                        stiffness: tr.stiffness,
                        compression: tr.compression,
                        contact: None,
                    };
                    -tr.stiffness * a.exact_compression(r) * n0.dot(&n)
                });
                classify(f, force, n, n0, torsion)
            }
            FingerKind::Slide => {
                let mut fn_ = 0.0;
                for &j in &f.springs {
                    let s: &LinearSpring = &self.springs.linear[j];
                    match s.exact_compression(&q, r, d) {
                        Some(sigma) => fn_ += s.stiffness * sigma,
                        None => {
                            return ContactState {
                                contact: f.contact,
                                force_O: Vector3::zeros(),
                                normal_O: n,
                                normal_force: 0.0,
                                tangential_O: Vector3::zeros(),
                                torsion: 0.0,
                                psi: 0.0,
                                psi_fixed: 0.0,
                                ratio: f64::INFINITY,
                                status: ContactStatus::Lost,
                            };
                        }
                    }
                }
                // The springs push along their fixed lines of action; the thesis' frictionless
                // model transmits that force as a normal force (§4.3.1).
                let mut st = classify(f, -n * fn_, n, n0, 0.0);
                st.psi_fixed = 0.0;
                st
            }
        }
    }

    /// `J = ∂F̃/∂x` (3×6) of a sticking finger: `[−K_F, K_F [r]× + [F₀]×]`, `r = p − q`.
    fn stick_jacobian(&self, i: usize) -> Matrix3x6<f64> {
        let f = &self.fingers[i];
        let r = f.p_O - self.reference_O();
        let mut j = Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-f.stiffness_O));
        j.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(f.stiffness_O * skew(&r) + skew(&f.force_O)));
        j
    }

    /// Normal-force gradient of a sliding finger, `∂f_n/∂x = Σ k s_j` (6).
    fn slide_gradient(&self, i: usize) -> Vector6<f64> {
        let q = self.reference_O();
        self.fingers[i]
            .springs
            .iter()
            .map(|&j| {
                let s = &self.springs.linear[j];
                s.spatial_vector(&q) * s.stiffness
            })
            .fold(Vector6::zeros(), |a, b| a + b)
    }

    /// The first-order state of finger `i` as an affine function of `x`:
    /// `(f_n, f_t, τ) = (a0 + aᵀx, c0 + C x, τ0 + τᵀx)`.
    #[allow(clippy::type_complexity)]
    fn affine(
        &self,
        i: usize,
    ) -> (
        f64,
        Vector6<f64>,
        Vector2<f64>,
        nalgebra::Matrix2x6<f64>,
        f64,
        Vector6<f64>,
    ) {
        let f = &self.fingers[i];
        let n = f.n_O.into_inner();
        let (t1, t2) = f.tangents();
        match f.kind {
            FingerKind::Stick => {
                let j = self.stick_jacobian(i);
                let a = -(j.transpose() * n);
                let c0 = Vector2::new(f.force_O.dot(&t1), f.force_O.dot(&t2));
                let mut cm = nalgebra::Matrix2x6::zeros();
                cm.row_mut(0).copy_from(&(t1.transpose() * j));
                cm.row_mut(1).copy_from(&(t2.transpose() * j));
                let mut tau = Vector6::zeros();
                if let Some(tr) = f.torsion {
                    tau.fixed_rows_mut::<3>(3).copy_from(&(-n * tr.stiffness));
                }
                (f.normal_force(), a, c0, cm, f.torsion_moment(), tau)
            }
            FingerKind::Slide => (
                f.normal_force(),
                self.slide_gradient(i),
                Vector2::zeros(),
                nalgebra::Matrix2x6::zeros(),
                0.0,
                Vector6::zeros(),
            ),
        }
    }

    fn ray(&self, i: usize, x: &Vector6<f64>) -> Ray {
        let (a0, a, c0, cm, tau0, tau) = self.affine(i);
        Ray {
            a0,
            a1: a.dot(x),
            c0,
            c1: cm * x,
            tau0,
            tau1: tau.dot(x),
        }
    }

    /// The largest multiple `s` of the displacement `direction` (about the reference point)
    /// before the first finger slips or loses contact, and which one.
    ///
    /// [`Kinematics::Linear`]: per finger the first root of the quadratic
    /// `‖c₀ + s c₁‖² = μ² (a₀ + s a₁)²` on the cone's upper nappe, the linear torsion and
    /// contact-loss roots; closed form, `searched = ∞`, `max_scale` unused. Along a pure
    /// translation of the planar examples this is Eq. 4.3: `tan ψ(x) = σ_t/(σ_n + x)`,
    /// `tan ψ(y) = tan ψ₀ + y/σ_n` (equal stiffnesses).
    /// [`Kinematics::Exact`]: the exact state of [`SlipModel::contact_state`] sampled at
    /// 512 points of `(0, max_scale]` and every sign change of the event function refined by
    /// bisection to machine precision (Eq. 4.3's `tan ψ(θ) = (σ_t + |p| sin θ)/(σ_n + |p|(cos θ −
    /// 1))` for rotations); for a pure translation with no arc fingers the exact model is the
    /// linear one and the closed form is used. O(n · 512).
    pub fn slip_along(
        &self,
        direction: &Twist,
        max_scale: f64,
        kinematics: Kinematics,
    ) -> Result<Limit, SlipError> {
        check_twist("direction", direction)?;
        if direction.norm() == 0.0 {
            return Err(SlipError::ZeroDirection { field: "direction" });
        }
        let x = displacement_vector(direction);
        let exact_is_linear = direction.rotation == Vector3::zeros() && !self.has_arcs();
        if kinematics == Kinematics::Linear || exact_is_linear {
            let per: Vec<Option<FingerEvent>> = (0..self.fingers.len())
                .map(|i| {
                    let f = &self.fingers[i];
                    ray_event(f, &self.ray(i, &x), true)
                })
                .collect();
            return Ok(limit(per, f64::INFINITY));
        }
        if !(max_scale.is_finite() && max_scale > 0.0) {
            return Err(SlipError::OutOfRange {
                field: "max_scale",
                value: max_scale,
                expected: "finite and > 0",
            });
        }
        let per = (0..self.fingers.len())
            .map(|i| self.scan(i, direction, max_scale, true))
            .collect();
        Ok(limit(per, max_scale))
    }

    fn has_arcs(&self) -> bool {
        self.springs
            .linear
            .iter()
            .any(|s| matches!(s.motion, TipMotion::Arc { .. }))
    }

    /// Exact event search for finger `i` along `s·direction`.
    fn scan(&self, i: usize, dir: &Twist, s_max: f64, slip: bool) -> Option<FingerEvent> {
        let f = &self.fingers[i];
        let eval = |s: f64| {
            let r = Rotation3::new(dir.rotation * s);
            let st = self.state_exact(i, &r, &(dir.translation * s));
            event_value(f, &st, slip)
        };
        let (v0, k0) = eval(0.0);
        if v0 >= 0.0 {
            return Some(FingerEvent {
                contact: f.contact,
                scale: 0.0,
                kind: k0,
            });
        }
        let mut lo = 0.0;
        for k in 1..=SCAN_SAMPLES {
            let hi = s_max * k as f64 / SCAN_SAMPLES as f64;
            let (vh, _) = eval(hi);
            if vh >= 0.0 {
                let (mut a, mut b) = (lo, hi);
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if m <= a || m >= b {
                        break;
                    }
                    if eval(m).0 >= 0.0 {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                return Some(FingerEvent {
                    contact: f.contact,
                    scale: b,
                    kind: eval(b).1,
                });
            }
            lo = hi;
        }
        None
    }

    /// Displacement limits along the six axes about the reference point, both senses
    /// (Eq. 4.3, Fig. 4.2). Translations: the closed form (exact unless a finger slides on an
    /// arc, then the exact search up to the smallest arc radius). Rotations: the exact search over
    /// angles in `(0, π]`.
    pub fn slip_axes(&self) -> Result<[AxisLimit; 6], SlipError> {
        let r_min = self
            .springs
            .linear
            .iter()
            .filter_map(|s| match s.motion {
                TipMotion::Arc { radius, .. } => Some(radius),
                _ => None,
            })
            .fold(f64::INFINITY, f64::min);
        let mut out = Vec::with_capacity(6);
        for axis in 0..6 {
            let mut e = Vector6::zeros();
            e[axis] = 1.0;
            let t = Twist::from_displacement(&e);
            let s_max = if axis < 3 {
                r_min
            } else {
                std::f64::consts::PI
            };
            let s_max = if s_max.is_finite() { s_max } else { 1.0 };
            out.push(AxisLimit {
                axis,
                positive: self.slip_along(&t, s_max, Kinematics::Exact)?,
                negative: self.slip_along(&(-t), s_max, Kinematics::Exact)?,
            });
        }
        Ok(out.try_into().expect("six axes were pushed"))
    }

    /// The largest multiple of `direction` before a finger loses contact (`f_n = 0`), slips or
    /// not (§4.2.2: "the finger will not lose contact if the normal compression is always
    /// greater than the displacement along the normal"). Linear: closed form `s = −a₀/a₁`;
    /// exact: bracketed root find as in [`SlipModel::slip_along`].
    pub fn contact_loss_along(
        &self,
        direction: &Twist,
        max_scale: f64,
        kinematics: Kinematics,
    ) -> Result<Limit, SlipError> {
        check_twist("direction", direction)?;
        if direction.norm() == 0.0 {
            return Err(SlipError::ZeroDirection { field: "direction" });
        }
        let x = displacement_vector(direction);
        let exact_is_linear = direction.rotation == Vector3::zeros() && !self.has_arcs();
        if kinematics == Kinematics::Linear || exact_is_linear {
            let per = (0..self.fingers.len())
                .map(|i| ray_event(&self.fingers[i], &self.ray(i, &x), false))
                .collect();
            return Ok(limit(per, f64::INFINITY));
        }
        if !(max_scale.is_finite() && max_scale > 0.0) {
            return Err(SlipError::OutOfRange {
                field: "max_scale",
                value: max_scale,
                expected: "finite and > 0",
            });
        }
        let per = (0..self.fingers.len())
            .map(|i| self.scan(i, direction, max_scale, false))
            .collect();
        Ok(limit(per, max_scale))
    }

    /// `K⁻¹`, after checking that `K̃` is positive definite (Thm. 3.2).
    fn compliance(&self) -> Result<Matrix6<f64>, SlipError> {
        let q = self.reference_O();
        let size = 2.0
            * self
                .fingers
                .iter()
                .map(|f| (f.p_O - q).norm())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE);
        let kt = self.stiffness.normalized(size)?;
        let sym = (kt + kt.transpose()) * 0.5;
        let ev = SymmetricEigen::new(sym).eigenvalues;
        let (lo, hi) = (ev.min(), ev.max());
        if lo.is_nan() || lo <= ZERO_EIGENVALUE_REL * hi.abs() {
            return Err(SlipError::NotStable {
                min_eigenvalue: lo,
                max_eigenvalue: hi,
            });
        }
        let k = self.stiffness.k;
        k.try_inverse().ok_or(SlipError::NotStable {
            min_eigenvalue: lo,
            max_eigenvalue: hi,
        })
    }

    /// Quasi-static displacement under the external wrench `w` (about the reference point):
    /// `x = K⁻¹ W` (equilibrium `−K x + W = 0`, Eq. 3.29; Cor. 4.1). Errors if `K̃` is not
    /// positive definite.
    pub fn displacement_under(&self, w: &Wrench) -> Result<Twist, SlipError> {
        if !w.is_finite() {
            return Err(SlipError::NonFinite { field: "w" });
        }
        let c = self.compliance()?;
        Ok(Twist::from_displacement(&(c * w.to_vector())))
    }

    /// The magnitude `λ` of the external wrench `λ·direction` (about the reference point) at
    /// which the first finger slips or loses contact, quasi-statically: `x = K⁻¹ W`, contact
    /// forces from the springs to first order (the simulator's slip protocol). Closed form per
    /// finger (a quadratic in `λ`); `searched = ∞`. O(n).
    pub fn wrench_onset(&self, direction: &Wrench) -> Result<Limit, SlipError> {
        if !direction.is_finite() {
            return Err(SlipError::NonFinite { field: "direction" });
        }
        if direction.to_vector().norm() == 0.0 {
            return Err(SlipError::ZeroDirection { field: "direction" });
        }
        let x = self.compliance()? * direction.to_vector();
        let per = (0..self.fingers.len())
            .map(|i| ray_event(&self.fingers[i], &self.ray(i, &x), true))
            .collect();
        Ok(limit(per, f64::INFINITY))
    }

    /// Cor. 4.1: the smallest scale `s` of every stiffness (compressions kept, preloads `s F₀`)
    /// for which no finger slips or loses contact under any disturbance of `bound`, to first
    /// order (module docs: the force at finger `i` is `s F₀ + G W` with `G = J K⁻¹` independent of
    /// `s`). Per finger and unit tangent `e`, sticking needs
    /// `s (μ f_n₀ − e·f_t₀) ≥ h_B(Gᵀ(e − μ n̂_c))`, `h_B` the support function of the bound, so
    /// `s = max_e h_B(·)/(μ f_n₀ − e·f_t₀)`: for planar fingers `e = ±t`, else a 1-D maximization
    /// over the tangent circle (720 samples refined by golden section). Torsion and contact loss
    /// likewise. O(n).
    pub fn stiffness_scale(&self, bound: &WrenchBound) -> Result<StiffnessScale, SlipError> {
        bound.validate()?;
        let c = self.compliance()?;
        let mut per_finger = Vec::with_capacity(self.fingers.len());
        let mut best: (f64, Option<usize>, Vector6<f64>, EventKind) =
            (0.0, None, Vector6::zeros(), EventKind::Slip);
        for i in 0..self.fingers.len() {
            let f = &self.fingers[i];
            let (a0, a, c0, cm, tau0, tau) = self.affine(i);
            // Gradients with respect to W: x = C W.
            let ga = c.transpose() * a;
            let gt = c.transpose() * tau;
            let gc0 = c.transpose() * cm.row(0).transpose();
            let gc1 = c.transpose() * cm.row(1).transpose();
            let mut cands: Vec<(f64, Vector6<f64>, EventKind)> = Vec::new();
            // Contact loss: s a0 + ga·W ≥ 0.
            {
                let (h, w) = bound.support(&(-ga));
                cands.push((ratio_scale(h, a0), w, EventKind::LossOfContact));
            }
            if f.kind == FingerKind::Stick {
                let mu = f.mu;
                let eval = |phi: f64| {
                    let e = Vector2::new(phi.cos(), phi.sin());
                    let v = gc0 * e.x + gc1 * e.y - ga * mu;
                    let (h, w) = bound.support(&v);
                    (ratio_scale(h, mu * a0 - e.dot(&c0)), w)
                };
                // The samples include φ = 0 and π, so planar loads on planar fingers are exact.
                let (phi, _) = maximize_on_circle(|p| eval(p).0);
                let (s, w) = eval(phi);
                cands.push((s, w, EventKind::Slip));
                if f.torsion.is_some() {
                    for sign in [1.0, -1.0] {
                        let (h, w) = bound.support(&(gt * sign - ga * f.mu_t));
                        cands.push((
                            ratio_scale(h, f.mu_t * a0 - sign * tau0),
                            w,
                            EventKind::TorsionalSlip,
                        ));
                    }
                }
            }
            let (s, w, kind) =
                cands
                    .into_iter()
                    .fold((0.0, Vector6::zeros(), EventKind::Slip), |b, c| {
                        if c.0 > b.0 { c } else { b }
                    });
            per_finger.push(s);
            if s > best.0 {
                best = (s, Some(f.contact), w, kind);
            }
        }
        Ok(StiffnessScale {
            scale: best.0,
            per_finger,
            critical_contact: best.1,
            critical_wrench: Wrench::from_vector(&best.2),
            kind: best.3,
        })
    }

    /// Where a sticking finger that slips sticks again on its (undisplaced) face, at compression
    /// scale 1 (Fig. 4.3–4.4): the face cuts the stick cone `{y : K_F (y − p_b) ∈ C_μ}` in a
    /// conic. In tangent coordinates `ξ` (`y = p + T ξ`), with `A = TᵀK_F T`, `b = TᵀK_F n` and
    /// `z = A ξ − T ᵀF₀`, the stick condition reads `‖z‖ ≤ α + γ·z`, `α = μ (f_n₀ + bᵀA⁻¹TᵀF₀)`,
    /// `γ = μ A⁻¹ b`: an ellipse with a focus at `z = 0`, eccentricity `‖γ‖`, semi-axes
    /// `α/(1 − ‖γ‖²)` along `γ` and `α/√(1 − ‖γ‖²)` (unbounded if `‖γ‖ ≥ 1`). For springs along
    /// `(n, t₁, t₂)` it is the ellipse of semi-axes `μ k_n σ_n / k_tj` about the foot of the bias
    /// position. Planar fingers use a decoupled out-of-plane stiffness; only their in-plane
    /// extent is meaningful. O(1).
    pub fn stick_region(&self, contact: usize) -> Result<StickRegion, SlipError> {
        let i = self.finger_index(contact)?;
        let f = &self.fingers[i];
        if f.kind != FingerKind::Stick {
            return Err(SlipError::NotSticking { contact });
        }
        let k = f.completed_stiffness();
        check_spd(contact, &k)?;
        let n = f.n_O.into_inner();
        let (t1, t2) = f.tangents();
        let tm = nalgebra::Matrix3x2::from_columns(&[t1, t2]);
        let a = tm.transpose() * k * tm;
        let b = tm.transpose() * k * n;
        let f0t = tm.transpose() * f.force_O;
        let a_inv = a.try_inverse().ok_or(SlipError::SingularFingerStiffness {
            contact,
            min_eigenvalue: 0.0,
        })?;
        let beta = a_inv * b;
        let alpha = f.mu * (f.normal_force() + beta.dot(&f0t));
        let gamma = beta * f.mu;
        let e = gamma.norm();
        if alpha <= 0.0 || e >= 1.0 {
            return Ok(StickRegion::Unbounded);
        }
        let one = 1.0 - e * e;
        let (z0, ez) = if e > 0.0 {
            let g = gamma / e;
            let major = alpha / one;
            let minor = alpha / one.sqrt();
            let gg = g * g.transpose();
            (
                g * (e * major),
                gg * major + (Matrix2::identity() - gg) * minor,
            )
        } else {
            (Vector2::zeros(), Matrix2::identity() * alpha)
        };
        let xi0 = a_inv * (z0 + f0t);
        let m = a_inv * ez;
        Ok(StickRegion::Ellipse {
            center_O: f.p_O + tm * xi0,
            axes_O: [tm * m.column(0), tm * m.column(1)],
        })
    }

    /// Cor. 4.2: the largest scale of every compression `σ₀` (stiffnesses kept; the bias
    /// positions move along `K_F⁻¹F₀`, "constrained by the equilibrium grasp condition, and so can
    /// only be scaled") for which each finger given a region sticks inside it after slipping.
    /// The stick region scales about the contact point by the compression scale (it is
    /// homogeneous in `(ξ, σ₀)`), so per region half-plane `g·ξ ≤ d`: `s ≤ d / h(g)`, `h` the
    /// support of the unit-scale stick region ([`SlipModel::stick_region`]); a disk needs the
    /// farthest point of the region (a 1-D maximization of the support over directions).
    /// Assumes, as the thesis does, object displacements small against the compressions. O(n).
    /// `regions[i]` is for the `i`-th finger of [`SlipModel::fingers`]; `None` skips it.
    pub fn compression_scale(
        &self,
        regions: &[Option<FaceRegion>],
    ) -> Result<CompressionScale, SlipError> {
        if regions.len() != self.fingers.len() {
            return Err(SlipError::DimensionMismatch {
                what: "regions",
                expected: self.fingers.len(),
                got: regions.len(),
            });
        }
        let mut out = CompressionScale {
            scale: Some(f64::INFINITY),
            critical_contact: None,
            fingers: Vec::new(),
        };
        for (f, region) in self.fingers.iter().zip(regions) {
            let Some(region) = region else { continue };
            let sr = self.stick_region(f.contact)?;
            let (t1, t2) = f.tangents();
            // Support of the stick region in an in-face direction at angle φ from t₁.
            let support = |g: &Vector3<f64>| sr.support(&f.p_O, g);
            let farthest = if f.planar {
                support(&t1).max(support(&-t1))
            } else {
                maximize_on_circle(|p| support(&(t1 * p.cos() + t2 * p.sin()))).1
            };
            let half_planes = face_half_planes(f, region, &t1, &t2)?;
            let mut s_max = f64::INFINITY;
            match region {
                FaceRegion::Disk { radius } => {
                    s_max = radius / farthest;
                }
                FaceRegion::Polygon { .. } => {
                    for (g, d) in &half_planes {
                        let h = support(g);
                        if h > 0.0 {
                            s_max = s_max.min(d / h);
                        }
                    }
                }
            }
            let bounded = matches!(sr, StickRegion::Ellipse { .. });
            let fc = FingerCompression {
                contact: f.contact,
                max_scale: bounded.then_some(s_max),
                slide_distance: farthest,
            };
            match (out.scale, fc.max_scale) {
                (Some(s), Some(m)) if m < s => {
                    out.scale = Some(m);
                    out.critical_contact = Some(f.contact);
                }
                (_, None) => {
                    out.scale = None;
                    out.critical_contact = Some(f.contact);
                }
                _ => {}
            }
            out.fingers.push(fc);
        }
        if out.scale == Some(f64::INFINITY) {
            out.scale = None;
        }
        Ok(out)
    }

    /// The 3D stick cone of a sticking finger (Fig. 4.3, Eq. 4.4: `f = K (p₀ − p)`): apex at the
    /// bias position `p_b = p + K_F⁻¹ F₀`, `{y : K_F (y − p_b) ∈ C_μ}` (the image of the friction
    /// cone under `K_F⁻¹`). Errors if `K_F` is singular (e.g. a planar finger with two springs:
    /// use [`SlipModel::planar_stick_cone`]).
    pub fn stick_cone(&self, contact: usize) -> Result<StickCone, SlipError> {
        let i = self.finger_index(contact)?;
        let f = &self.fingers[i];
        if f.kind != FingerKind::Stick {
            return Err(SlipError::NotSticking { contact });
        }
        check_spd(contact, &f.stiffness_O)?;
        let apex = f
            .bias_position()
            .ok_or(SlipError::SingularFingerStiffness {
                contact,
                min_eigenvalue: 0.0,
            })?;
        let n = f.n_O.into_inner();
        let k = f.stiffness_O;
        let kn = k * n;
        let c = n.dot(&kn);
        let half_angles = ((kn - n * c).norm() <= 1e-12 * k.norm()).then(|| {
            let (t1, t2) = crate::contact::tangent_basis(&n);
            let tm = nalgebra::Matrix3x2::from_columns(&[t1, t2]);
            let a = tm.transpose() * k * tm;
            let eig = SymmetricEigen::new(a);
            let dir = |j: usize| tm * eig.eigenvectors.column(j);
            [
                ((f.mu * c / eig.eigenvalues[0]).atan(), dir(0)),
                ((f.mu * c / eig.eigenvalues[1]).atan(), dir(1)),
            ]
        });
        Ok(StickCone {
            apex_O: apex,
            normal_O: f.n_O,
            stiffness_O: k,
            mu: f.mu,
            half_angles,
        })
    }

    /// The planar stick cone (Fig. 4.3): apex at the bias position, edges `K⁻¹(n ∓ μ t)` of the
    /// in-plane stiffness `K` on `(n, t)`, `t = ẑ × n`; for springs along `n` and `t` the cone
    /// has angle `2ψ*`, `tan ψ* = μ k_n / k_t`.
    pub fn planar_stick_cone(&self, contact: usize) -> Result<PlanarStickCone, SlipError> {
        let i = self.finger_index(contact)?;
        let f = &self.fingers[i];
        if f.kind != FingerKind::Stick {
            return Err(SlipError::NotSticking { contact });
        }
        if !f.in_plane() {
            return Err(SlipError::NotPlanar { contact });
        }
        let n = f.n_O.into_inner();
        let t = Vector3::z().cross(&n);
        let k = f.stiffness_O;
        let knt = Matrix2::new(
            n.dot(&(k * n)),
            n.dot(&(k * t)),
            t.dot(&(k * n)),
            t.dot(&(k * t)),
        );
        let inv = knt
            .try_inverse()
            .filter(|_| knt.determinant() > 0.0 && knt[(0, 0)] > 0.0)
            .ok_or(SlipError::SingularFingerStiffness {
                contact,
                min_eigenvalue: SymmetricEigen::new(knt).eigenvalues.min(),
            })?;
        let f0 = Vector2::new(f.force_O.dot(&n), f.force_O.dot(&t));
        let off = inv * f0;
        let apex = f.p_O + n * off.x + t * off.y;
        let edge = |sign: f64| {
            let v = inv * Vector2::new(1.0, sign * f.mu);
            (n * v.x + t * v.y).normalize()
        };
        let edges = [edge(-1.0), edge(1.0)];
        Ok(PlanarStickCone {
            apex_O: apex,
            edges_O: edges,
            half_angle: 0.5 * edges[0].dot(&edges[1]).clamp(-1.0, 1.0).acos(),
            stiffness_nt: knt,
            normal_O: n,
            mu: f.mu,
        })
    }
}

/// `x = (d, δ)` of a twist.
fn displacement_vector(t: &Twist) -> Vector6<f64> {
    t.spatial_transpose()
}

fn check_twist(field: &'static str, t: &Twist) -> Result<(), SlipError> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(SlipError::NonFinite { field })
    }
}

fn check_spd(contact: usize, k: &Matrix3<f64>) -> Result<(), SlipError> {
    let ev = SymmetricEigen::new(*k).eigenvalues;
    let (lo, hi) = (ev.min(), ev.max());
    if lo.is_nan() || lo <= 1e-12 * hi {
        return Err(SlipError::SingularFingerStiffness {
            contact,
            min_eigenvalue: lo,
        });
    }
    Ok(())
}

/// `h / den` for a needed scale `s·den ≥ h` (`den > 0` when the equilibrium sticks strictly);
/// a non-positive `den` with a positive `h` means no scale suffices (∞).
fn ratio_scale(h: f64, den: f64) -> f64 {
    if h <= 0.0 {
        0.0
    } else if den > 0.0 {
        h / den
    } else {
        f64::INFINITY
    }
}

/// Classifies a force against the cone of finger `f` with displaced normal `n` (and the
/// undisplaced normal `n0` for `psi_fixed`).
fn classify(
    f: &Finger,
    force: Vector3<f64>,
    n: Vector3<f64>,
    n0: Vector3<f64>,
    torsion: f64,
) -> ContactState {
    let fn_ = -force.dot(&n);
    let ft = force + n * fn_;
    let fn0 = -force.dot(&n0);
    let ft0 = (force + n0 * fn0).norm();
    let ratio = if fn_ <= 0.0 {
        f64::INFINITY
    } else {
        let r = |num: f64, mu: f64| {
            if num == 0.0 {
                0.0
            } else if mu > 0.0 {
                num / (mu * fn_)
            } else {
                f64::INFINITY
            }
        };
        match f.kind {
            FingerKind::Stick => r(ft.norm(), f.mu).max(r(torsion.abs(), f.mu_t)),
            FingerKind::Slide => 0.0,
        }
    };
    let status = if fn_ <= 0.0 {
        ContactStatus::Lost
    } else if ratio >= 1.0 {
        ContactStatus::Slip
    } else {
        ContactStatus::Stick
    };
    ContactState {
        contact: f.contact,
        force_O: force,
        normal_O: n,
        normal_force: fn_,
        tangential_O: ft,
        torsion,
        psi: ft.norm().atan2(fn_),
        psi_fixed: ft0.atan2(fn0),
        ratio,
        status,
    }
}

/// Event function of the exact state: `≥ 0` once the finger slips (or, with `slip == false`,
/// only once it loses contact); the kind of the largest violated condition.
fn event_value(f: &Finger, st: &ContactState, slip: bool) -> (f64, EventKind) {
    if st.status == ContactStatus::Lost {
        return (1.0, EventKind::LossOfContact);
    }
    let mut v = (-st.normal_force, EventKind::LossOfContact);
    if slip && f.kind == FingerKind::Stick {
        let ts = st.tangential_O.norm() - f.mu * st.normal_force;
        if ts > v.0 || (ts == v.0 && ts >= 0.0) {
            v = (ts, EventKind::Slip);
        }
        if f.torsion.is_some() {
            let tt = st.torsion.abs() - f.mu_t * st.normal_force;
            if tt > v.0 {
                v = (tt, EventKind::TorsionalSlip);
            }
        }
    }
    v
}

/// First event of a finger along an affine ray (closed form).
fn ray_event(f: &Finger, r: &Ray, slip: bool) -> Option<FingerEvent> {
    let ev = |scale: f64, kind| {
        Some(FingerEvent {
            contact: f.contact,
            scale,
            kind,
        })
    };
    if r.a0 <= 0.0 {
        return ev(0.0, EventKind::LossOfContact);
    }
    let loss = (r.a1 < 0.0).then(|| -r.a0 / r.a1);
    let mut best: Option<(f64, EventKind)> = loss.map(|s| (s, EventKind::LossOfContact));
    let mut consider = |s: f64, k: EventKind| {
        // Slip ties with contact loss at the apex: report contact loss.
        if best.is_none_or(|(b, _)| s < b * (1.0 - 1e-12)) {
            best = Some((s, k));
        }
    };
    if slip && f.kind == FingerKind::Stick {
        if let Some(s) = cone_exit(r, f.mu) {
            consider(s, EventKind::Slip);
        }
        if f.torsion.is_some() {
            let mut tors = None::<f64>;
            for sign in [1.0, -1.0] {
                // τ0 + τ1 s = sign μ_t (a0 + a1 s)
                let g0 = r.tau0 - sign * f.mu_t * r.a0;
                let g1 = r.tau1 - sign * f.mu_t * r.a1;
                if sign * g0 >= 0.0 {
                    tors = Some(0.0);
                } else if sign * g1 > 0.0 {
                    let s = -g0 / g1;
                    tors = Some(tors.map_or(s, |t: f64| t.min(s)));
                }
            }
            if let Some(s) = tors {
                consider(s, EventKind::TorsionalSlip);
            }
        }
    }
    best.and_then(|(s, k)| ev(s.max(0.0), k))
}

/// First `s ≥ 0` where `‖c₀ + s c₁‖ = μ (a₀ + s a₁)` leaves the cone (upper nappe), `a₀ > 0`.
fn cone_exit(r: &Ray, mu: f64) -> Option<f64> {
    let mu2 = mu * mu;
    let qa = r.c1.norm_squared() - mu2 * r.a1 * r.a1;
    let qb = 2.0 * (r.c0.dot(&r.c1) - mu2 * r.a0 * r.a1);
    let qc = r.c0.norm_squared() - mu2 * r.a0 * r.a0;
    let scale = r.c0.norm_squared() + mu2 * r.a0 * r.a0;
    // Already on/outside the cone: slips now unless the ray heads strictly inside.
    if qc >= -1e-14 * scale {
        let heading_in = qb < 0.0 || (qb == 0.0 && qa < 0.0);
        if qc > 0.0 || !heading_in {
            // Zero tangential load that stays zero (μ = 0 or a pure normal path) never slips.
            if r.c0 == Vector2::zeros() && r.c1 == Vector2::zeros() {
                return None;
            }
            return Some(0.0);
        }
    }
    // Roots of qa s² + qb s + qc (stable form); smallest positive one.
    let roots: Vec<f64> = if qa.abs() <= 1e-14 * (r.c1.norm_squared() + mu2 * r.a1 * r.a1) {
        if qb > 0.0 { vec![-qc / qb] } else { vec![] }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            vec![]
        } else {
            let sq = disc.sqrt();
            let qq = -0.5 * (qb + qb.signum() * sq);
            let mut v = vec![];
            if qq != 0.0 {
                v.push(qc / qq);
                v.push(qq / qa);
            }
            v
        }
    };
    roots
        .into_iter()
        .filter(|&s| s > 0.0 && r.a0 + r.a1 * s >= -1e-12 * r.a0)
        .fold(None, |b: Option<f64>, s| Some(b.map_or(s, |b| b.min(s))))
}

fn limit(per: Vec<Option<FingerEvent>>, searched: f64) -> Limit {
    let first = per
        .iter()
        .flatten()
        .copied()
        .fold(None, |b: Option<FingerEvent>, e| match b {
            Some(b) if b.scale <= e.scale => Some(b),
            _ => Some(e),
        });
    Limit {
        first,
        per_finger: per,
        searched,
    }
}

/// Maximizes a continuous 2π-periodic function: 720 samples, then golden section on the best
/// sample's bracket. Returns `(φ, value)`.
fn maximize_on_circle(g: impl Fn(f64) -> f64) -> (f64, f64) {
    let step = 2.0 * std::f64::consts::PI / CIRCLE_SAMPLES as f64;
    let (mut best_phi, mut best) = (0.0, f64::NEG_INFINITY);
    for k in 0..CIRCLE_SAMPLES {
        let p = k as f64 * step;
        let v = g(p);
        if v > best {
            best = v;
            best_phi = p;
        }
    }
    if !best.is_finite() {
        return (best_phi, best);
    }
    let (mut a, mut b) = (best_phi - step, best_phi + step);
    let inv_phi = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - inv_phi * (b - a);
    let mut x2 = a + inv_phi * (b - a);
    let (mut g1, mut g2) = (g(x1), g(x2));
    for _ in 0..60 {
        if g1 > g2 {
            b = x2;
            x2 = x1;
            g2 = g1;
            x1 = b - inv_phi * (b - a);
            g1 = g(x1);
        } else {
            a = x1;
            x1 = x2;
            g1 = g2;
            x2 = a + inv_phi * (b - a);
            g2 = g(x2);
        }
    }
    let (p, v) = if g1 > g2 { (x1, g1) } else { (x2, g2) };
    if v > best { (p, v) } else { (best_phi, best) }
}

/// Half-planes `g·ξ ≤ d` (g a unit in-face direction in O, `ξ = y − p`) of a face region.
fn face_half_planes(
    f: &Finger,
    region: &FaceRegion,
    t1: &Vector3<f64>,
    t2: &Vector3<f64>,
) -> Result<Vec<(Vector3<f64>, f64)>, SlipError> {
    let bad = |reason: String| SlipError::InvalidRegion {
        contact: f.contact,
        reason,
    };
    match region {
        FaceRegion::Disk { radius } => {
            if !(radius.is_finite() && *radius > 0.0) {
                return Err(bad(format!("radius {radius} m must be finite and > 0")));
            }
            Ok(Vec::new())
        }
        FaceRegion::Polygon { vertices_O } => {
            let n = f.n_O.into_inner();
            let scale = 1.0 + f.p_O.coords.norm();
            for (k, v) in vertices_O.iter().enumerate() {
                if !v.coords.iter().all(|c| c.is_finite()) {
                    return Err(SlipError::NonFinite {
                        field: "vertices_O",
                    });
                }
                let off = n.dot(&(v - f.p_O));
                if off.abs() > 1e-9 * scale {
                    return Err(bad(format!("vertex {k} is {off:e} m off the face plane")));
                }
            }
            // Planar fingers: the polygon's extent along the edge.
            if f.planar {
                let (lo, hi) =
                    vertices_O
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |b, v| {
                            let x = t1.dot(&(v - f.p_O));
                            (b.0.min(x), b.1.max(x))
                        });
                if !(lo < 0.0 && hi > 0.0) {
                    return Err(bad("the contact point is not inside the region".into()));
                }
                return Ok(vec![(*t1, hi), (-t1, -lo)]);
            }
            let m = vertices_O.len();
            if m < 3 {
                return Err(bad(format!("a polygon needs ≥ 3 vertices, got {m}")));
            }
            let to2 = |v: &Point3<f64>| Vector2::new(t1.dot(&(v - f.p_O)), t2.dot(&(v - f.p_O)));
            let pts: Vec<Vector2<f64>> = vertices_O.iter().map(to2).collect();
            let area: f64 = (0..m)
                .map(|k| crate::screw::cross2(&pts[k], &pts[(k + 1) % m]))
                .sum();
            if area.abs() <= 0.0 {
                return Err(bad("degenerate polygon".into()));
            }
            let orient = area.signum();
            let mut out = Vec::with_capacity(m);
            for k in 0..m {
                let (a, b) = (pts[k], pts[(k + 1) % m]);
                let e = b - a;
                let len = e.norm();
                if len == 0.0 {
                    return Err(bad(format!("vertices {k} and {} coincide", (k + 1) % m)));
                }
                // Outward normal of a CCW polygon is (e_y, −e_x).
                let g2 = Vector2::new(e.y, -e.x) * (orient / len);
                let d = g2.dot(&a);
                if d <= 0.0 {
                    return Err(bad(format!(
                        "the contact point is not strictly inside (edge {k}, distance {d:e} m)"
                    )));
                }
                // Convexity: every vertex on the inner side of every edge.
                if pts.iter().any(|p| g2.dot(p) > d + 1e-12 * scale) {
                    return Err(bad(format!("polygon is not convex at edge {k}")));
                }
                out.push((t1 * g2.x + t2 * g2.y, d));
            }
            Ok(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use crate::equilibrium::ContactForce;
    use crate::screw::Twist2;
    use crate::stiffness::ContactStiffness;
    use proptest::prelude::*;

    /// One planar finger (Fig. 4.1): a normal spring `k_n` along `n` and a tangential spring
    /// `k_t` along `t = ẑ × n`, compressions `σ_n`, `σ_t`, tip at `p`.
    fn planar_finger(
        p: Vector2<f64>,
        n: Vector2<f64>,
        k: (f64, f64),
        sigma: (f64, f64),
        mu: f64,
    ) -> (Vec<PointContact>, SpringSet) {
        let n = n.normalize();
        let t = Vector2::new(-n.y, n.x);
        let c = PointContact::new(
            Point3::new(p.x, p.y, 0.0),
            Vector3::new(n.x, n.y, 0.0),
            ContactModel::HardFinger { mu },
        )
        .unwrap();
        let mut a = LinearSpring::planar(p, n, k.0, sigma.0, TipMotion::Stick).unwrap();
        let mut b = LinearSpring::planar(p, t, k.1, sigma.1, TipMotion::Stick).unwrap();
        a.contact = Some(0);
        b.contact = Some(0);
        (
            vec![c],
            SpringSet {
                linear: vec![a, b],
                angular: vec![],
            },
        )
    }

    fn force(v: Vector3<f64>, p: &Point3<f64>) -> ContactForce {
        ContactForce {
            local: [0.0; 4],
            force_O: v,
            torsion_O: Vector3::zeros(),
            wrench_O: Wrench::from_force_at(v, p),
            ratio: 0.0,
        }
    }

    /// Four hard fingers at the centres of the ±x, ±y faces of a cube of half-size `a`,
    /// squeezing with `f` each; springs `k` along the contact frames.
    fn cube4(k: f64, f: f64, mu: f64, a: f64) -> (Vec<PointContact>, SpringSet) {
        let hard = ContactModel::HardFinger { mu };
        let ns = [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y()];
        let contacts: Vec<PointContact> = ns
            .iter()
            .map(|n| PointContact::new(Point3::from(n * a), *n, hard).unwrap())
            .collect();
        let forces: Vec<ContactForce> = contacts
            .iter()
            .map(|c| force(-c.n.into_inner() * f, &c.p))
            .collect();
        let springs = SpringSet::from_contacts(
            &contacts,
            &forces,
            &[ContactStiffness::isotropic(k, 0.0); 4],
        )
        .unwrap();
        (contacts, springs)
    }

    /// A copy with every stiffness multiplied by `s`, keeping the compressions.
    fn scaled_keep_compressions(set: &SpringSet, s: f64) -> SpringSet {
        let mut out = set.clone();
        for l in &mut out.linear {
            l.stiffness *= s;
        }
        for a in &mut out.angular {
            a.stiffness *= s;
        }
        out
    }

    #[test]
    fn planar_friction_angle_matches_eq_4_3() {
        // Equal stiffnesses (the case of Eq. 4.3), finger on the right face x = a.
        let (a, sn, st, k) = (0.03, 2e-3, 0.5e-3, 800.0);
        let (c, s) = planar_finger(Vector2::new(a, 0.0), Vector2::x(), (k, k), (sn, st), 0.8);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        for &x in &[-1e-3, -0.3e-3, 0.0, 0.4e-3, 2e-3] {
            let st_x = m
                .contact_state_2d(0, &Twist2::new(0.0, Vector2::new(x, 0.0)))
                .unwrap();
            let want = st / (sn + x);
            let got = st_x.planar_angle().tan();
            assert!((got - want).abs() < 1e-12, "tan ψ(x={x}): {got} vs {want}");
            let st_y = m
                .contact_state_2d(0, &Twist2::new(0.0, Vector2::new(0.0, x)))
                .unwrap();
            let want = st / sn + x / sn;
            let got = st_y.planar_angle().tan();
            assert!((got - want).abs() < 1e-12, "tan ψ(y={x}): {got} vs {want}");
        }
        // Rotation about a point on the normal, |p| = 0.03 inside: reference at that point.
        let rho = 0.02;
        let q = Point3::new(a - rho, 0.0, 0.0);
        let m = SlipModel::new(&c, &s, q).unwrap();
        for &th in &[-0.05, -0.01, 0.002, 0.03, 0.08] {
            let stt = m
                .contact_state(0, &Twist::new(Vector3::z() * th, Vector3::zeros()))
                .unwrap();
            let want = (st + rho * th.sin()) / (sn + rho * (th.cos() - 1.0));
            // Against the undisplaced normal (Eq. 4.3 as printed): force components on x, y.
            let got = -stt.force_O.y / -stt.force_O.x;
            assert!(
                (got - want).abs() < 1e-10 * (1.0 + want.abs()),
                "tan ψ(θ={th}): {got} vs {want}"
            );
            assert!((stt.psi_fixed - want.atan().abs()).abs() < 1e-10);
            // Against the displaced normal the cone turned by θ.
            let turned = stt.planar_angle();
            assert!(
                (turned - (want.atan() - th)).abs() < 1e-10,
                "ψ − θ: {turned} vs {}",
                want.atan() - th
            );
        }
    }

    #[test]
    fn planar_translation_limits_closed_form() {
        // Eq. 4.3 inverted: slip where tan ψ = ±μ.
        let (sn, st, mu, k) = (2e-3, 0.5e-3, 0.6, 500.0);
        let (c, s) = planar_finger(Vector2::new(0.02, 0.01), Vector2::x(), (k, k), (sn, st), mu);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let cases = [
            (Vector3::y(), mu * sn - st),
            (-Vector3::y(), mu * sn + st),
            (-Vector3::x(), sn - st / mu),
        ];
        for (d, want) in cases {
            for kin in [Kinematics::Exact, Kinematics::Linear] {
                let l = m.slip_along(&Twist::translation(d), 1.0, kin).unwrap();
                let e = l.first.unwrap();
                assert!(
                    (e.scale - want).abs() < 1e-15,
                    "{d:?} {kin:?}: {} vs {want}",
                    e.scale
                );
                assert_eq!(e.kind, EventKind::Slip);
                assert_eq!(l.searched, f64::INFINITY);
            }
        }
        // Pushing into the face: tan ψ → 0, never slips.
        let l = m
            .slip_along(&Twist::translation(Vector3::x()), 1.0, Kinematics::Exact)
            .unwrap();
        assert!(l.first.is_none(), "{l:?}");
    }

    /// First sample of `s` (step `h`) where `pred` holds.
    fn scan_first(h: f64, n: usize, pred: impl Fn(f64) -> bool) -> Option<f64> {
        (0..=n).map(|k| k as f64 * h).find(|&s| pred(s))
    }

    #[test]
    fn rotation_limit_matches_brute_force_scan() {
        let (sn, st, mu, k) = (2e-3, 0.5e-3, 0.6, 500.0);
        let (c, s) = planar_finger(
            Vector2::new(0.02, 0.0),
            Vector2::new(1.0, 0.3),
            (k, 0.4 * k),
            (sn, st),
            mu,
        );
        let mut found = 0;
        for q in [Point3::origin(), Point3::new(0.01, -0.02, 0.0)] {
            let m = SlipModel::new(&c, &s, q).unwrap();
            for sign in [1.0, -1.0] {
                let dir = Twist::new(Vector3::z() * sign, Vector3::zeros());
                let l = m.slip_along(&dir, 3.0, Kinematics::Exact).unwrap();
                let h = 1e-5;
                let brute = scan_first(h, 300_000, |th| {
                    m.contact_state(0, &Twist::new(dir.rotation * th, Vector3::zeros()))
                        .unwrap()
                        .status
                        != ContactStatus::Stick
                });
                match (l.first, brute) {
                    (Some(e), Some(b)) => assert!(
                        e.scale <= b && b - e.scale <= h,
                        "q={q:?} sign {sign}: root {} vs scan {b}",
                        e.scale
                    ),
                    (None, None) => {}
                    (e, b) => panic!("q={q:?} sign {sign}: root {e:?} vs scan {b:?}"),
                }
                found += usize::from(l.first.is_some());
            }
        }
        assert!(
            found >= 2,
            "only {found} of 4 rotations slip: the test is too weak"
        );
    }

    #[test]
    fn planar_stick_cone_half_angle_and_membership() {
        let (sn, st, mu, kn, kt) = (2e-3, 0.3e-3, 0.5, 900.0, 300.0);
        let p = Vector2::new(0.02, 0.0);
        let (c, s) = planar_finger(p, Vector2::x(), (kn, kt), (sn, st), mu);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let cone = m.planar_stick_cone(0).unwrap();
        let want = (mu * kn / kt).atan();
        assert!(
            (cone.half_angle - want).abs() < 1e-12,
            "ψ* = {} vs atan(μ k_n/k_t) = {want}",
            cone.half_angle
        );
        // Apex: the tip position with both springs relaxed, p − σ_n n − σ_t t.
        let apex = Point3::new(p.x - sn, p.y - st, 0.0);
        assert!((cone.apex_O - apex).norm() < 1e-15, "{:?}", cone.apex_O);
        // Membership = the force of Eq. 4.4 in the friction cone, on a grid of tips.
        for i in -20..=20 {
            for j in -20..=20 {
                let y = apex + Vector3::new(i as f64 * 2e-4, j as f64 * 2e-4, 0.0);
                let v = y - apex;
                let f_n = kn * v.x; // −F·n with F = K (p_b − y)
                let f_t = kt * v.y;
                if (f_t.abs() - mu * f_n).abs() < 1e-9 || f_n.abs() < 1e-9 {
                    continue; // on the boundary: rounding decides
                }
                let direct = f_n >= 0.0 && f_t.abs() <= mu * f_n;
                assert_eq!(cone.contains(&y), direct, "tip {y:?}");
            }
        }
        // A 2-spring finger has no 3D stick cone.
        assert!(matches!(
            m.stick_cone(0),
            Err(SlipError::SingularFingerStiffness { .. })
        ));
    }

    #[test]
    fn two_fingers_parallel_faces_limits() {
        // Closed forms for two hard fingers on parallel faces, preload f, springs k:
        // sliding along y both slip at μ σ_n; pulling along +x the −x finger unloads at σ_n.
        let (k, f, mu, a) = (1000.0, 1.0, 0.5, 0.02);
        let hard = ContactModel::HardFinger { mu };
        let contacts = [
            PointContact::new(Point3::new(a, 0.0, 0.0), Vector3::x(), hard).unwrap(),
            PointContact::new(Point3::new(-a, 0.0, 0.0), -Vector3::x(), hard).unwrap(),
        ];
        let forces = [
            force(-Vector3::x() * f, &contacts[0].p),
            force(Vector3::x() * f, &contacts[1].p),
        ];
        let springs = SpringSet::from_contacts(
            &contacts,
            &forces,
            &[ContactStiffness::isotropic(k, 0.0); 2],
        )
        .unwrap();
        let m = SlipModel::new(&contacts, &springs, Point3::origin()).unwrap();
        let sn = f / k;
        let l = m
            .slip_along(&Twist::translation(Vector3::y()), 1.0, Kinematics::Exact)
            .unwrap();
        for e in l.per_finger.iter().flatten() {
            assert!((e.scale - mu * sn).abs() < 1e-15, "{e:?}");
        }
        let l = m
            .contact_loss_along(&Twist::translation(Vector3::x()), 1.0, Kinematics::Exact)
            .unwrap();
        let e = l.first.unwrap();
        assert_eq!((e.contact, e.kind), (1, EventKind::LossOfContact));
        assert!((e.scale - sn).abs() < 1e-15, "{e:?}");
        // In the slip query the same event is reported as contact loss (no tangential load).
        let l = m
            .slip_along(&Twist::translation(Vector3::x()), 1.0, Kinematics::Exact)
            .unwrap();
        assert_eq!(l.first.unwrap().kind, EventKind::LossOfContact);
        // Rotation about the line joining the fingers: tips do not move, never slips.
        let axes = m.slip_axes().unwrap();
        assert!(axes[3].positive.first.is_none(), "{:?}", axes[3]);
        // Two hard fingers leave that rotation unresisted: no quasi-static response.
        assert!(matches!(
            m.wrench_onset(&Wrench::new(Vector3::y(), Vector3::zeros())),
            Err(SlipError::NotStable { .. })
        ));
        // Rotation about z through the centre: exact root vs brute force.
        let e = axes[5].positive.first.unwrap();
        let brute = scan_first(1e-6, 1_000_000, |th| {
            m.contact_states_any_slip(&Twist::new(Vector3::z() * th, Vector3::zeros()))
        })
        .unwrap();
        assert!(
            e.scale <= brute && brute - e.scale <= 1e-6,
            "{} vs {brute}",
            e.scale
        );
    }

    impl SlipModel {
        fn contact_states_any_slip(&self, t: &Twist) -> bool {
            self.fingers
                .iter()
                .any(|f| self.contact_state(f.contact, t).unwrap().status != ContactStatus::Stick)
        }
    }

    #[test]
    fn linear_state_is_the_derivative_of_the_exact_one() {
        let (c, s) = cube4(1000.0, 1.0, 0.7, 0.02);
        let m = SlipModel::new(&c, &s, Point3::new(0.003, -0.002, 0.001)).unwrap();
        let x = Twist::new(
            Vector3::new(0.3, -0.2, 0.5),
            Vector3::new(0.01, 0.02, -0.015),
        );
        let eps = 1e-6;
        for f in m.fingers() {
            let lin = m.contact_state_linear(f.contact, &x.scaled(1.0)).unwrap();
            let plus = m.contact_state(f.contact, &x.scaled(eps)).unwrap();
            let minus = m.contact_state(f.contact, &x.scaled(-eps)).unwrap();
            // Force in the object frame: Rᵀ F.
            let obj =
                |st: &ContactState, s: f64| Rotation3::new(x.rotation * s).inverse() * st.force_O;
            let fd = (obj(&plus, eps) - obj(&minus, -eps)) / (2.0 * eps);
            let slope = lin.force_O - f.force_O;
            assert!(
                (fd - slope).norm() < 1e-6 * (1.0 + slope.norm()),
                "finger {}: fd {fd:?} vs J x {slope:?}",
                f.contact
            );
        }
    }

    impl Twist {
        fn scaled(&self, s: f64) -> Twist {
            Twist::new(self.rotation * s, self.translation * s)
        }
    }

    #[test]
    fn wrench_onset_matches_scan_of_quasi_static_states() {
        let (c, s) = cube4(1000.0, 1.0, 0.5, 0.02);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let dirs = [
            Wrench::new(Vector3::new(0.3, 1.0, 0.2), Vector3::zeros()),
            Wrench::new(Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.01, 0.0, 0.0)),
            Wrench::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 0.02)),
        ];
        for w in dirs {
            let l = m.wrench_onset(&w).unwrap();
            let e = l.first.unwrap();
            let h = 1e-5;
            let brute = scan_first(h, 1_000_000, |lam| {
                let x = m
                    .displacement_under(&Wrench::from_vector(&(w.to_vector() * lam)))
                    .unwrap();
                m.fingers().iter().any(|f| {
                    m.contact_state_linear(f.contact, &x).unwrap().status != ContactStatus::Stick
                })
            })
            .unwrap();
            assert!(
                e.scale <= brute && brute - e.scale <= h,
                "{w:?}: onset {} N vs scan {brute}",
                e.scale
            );
            // The displacement solves K x = W.
            let x = m.displacement_under(&w).unwrap();
            let r = m.stiffness().k * x.spatial_transpose() - w.to_vector();
            assert!(r.norm() < 1e-9 * w.to_vector().norm(), "residual {r:?}");
        }
    }

    #[test]
    fn soft_finger_torsional_slip() {
        // A soft finger twisted about its normal through the contact point: the tip does not
        // move, τ = −k_τ (σ₀ + θ), slip at |τ| = μ_t f_n.
        let soft = ContactModel::SoftFinger {
            mu: 0.5,
            mu_t: 0.004,
        };
        let c = [PointContact::new(Point3::new(0.0, 0.0, 0.02), Vector3::z(), soft).unwrap()];
        let mut fc = force(-Vector3::z() * 2.0, &c[0].p);
        fc.torsion_O = Vector3::z() * 1e-3; // τ₀ = 1e-3 N·m
        let ks = ContactStiffness::isotropic(1000.0, 0.05);
        let springs = SpringSet::from_contacts(&c, &[fc], &[ks]).unwrap();
        let m = SlipModel::new(&c, &springs, c[0].p).unwrap();
        let (fn0, tau0, kt, mut_) = (2.0, 1e-3, 0.05, 0.004);
        // τ(θ) = τ₀ − k θ reaches −μ_t f_n at θ = (τ₀ + μ_t f_n)/k, and +μ_t f_n at θ < 0.
        let want_pos = (tau0 + mut_ * fn0) / kt;
        let want_neg = (mut_ * fn0 - tau0) / kt;
        for (sign, want) in [(1.0, want_pos), (-1.0, want_neg)] {
            let dir = Twist::new(Vector3::z() * sign, Vector3::zeros());
            for kin in [Kinematics::Exact, Kinematics::Linear] {
                let e = m.slip_along(&dir, 1.0, kin).unwrap().first.unwrap();
                assert_eq!(e.kind, EventKind::TorsionalSlip);
                assert!(
                    (e.scale - want).abs() < 1e-12,
                    "{kin:?} sign {sign}: {} vs {want}",
                    e.scale
                );
            }
        }
    }

    #[test]
    fn frictionless_finger_loses_contact_at_its_compression() {
        let c = [PointContact::new(
            Point3::new(0.02, 0.0, 0.0),
            Vector3::x(),
            ContactModel::Frictionless,
        )
        .unwrap()];
        let springs = SpringSet::from_contacts(
            &c,
            &[force(-Vector3::x() * 1.5, &c[0].p)],
            &[ContactStiffness::isotropic(600.0, 0.0)],
        )
        .unwrap();
        let m = SlipModel::new(&c, &springs, Point3::origin()).unwrap();
        let l = m
            .contact_loss_along(&Twist::translation(-Vector3::x()), 1.0, Kinematics::Exact)
            .unwrap();
        let e = l.first.unwrap();
        assert!((e.scale - 1.5 / 600.0).abs() < 1e-15, "{e:?}");
        // Tangential motion: a sliding finger never slips nor loses contact.
        let l = m
            .slip_along(&Twist::translation(Vector3::y()), 1.0, Kinematics::Exact)
            .unwrap();
        assert!(l.first.is_none());
        assert!(matches!(
            m.stick_cone(0),
            Err(SlipError::NotSticking { contact: 0 })
        ));
    }

    #[test]
    fn onset_is_independent_of_keep_force_scale() {
        // Derivation (module docs): scaling k by s keeping forces gives K(s) = s Ks + Kp; a pure
        // force at the centre of this symmetric grasp has a pure-translation response, on which
        // Kp does not act, so x(s) = x(1)/s and K_F(s) x(s) = K_F x(1): the onset is unchanged.
        let (c, s) = cube4(1000.0, 1.0, 0.5, 0.02);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let w = Wrench::new(Vector3::new(0.2, 1.0, -0.4), Vector3::zeros());
        let x = m.displacement_under(&w).unwrap();
        assert!(
            x.rotation.norm() < 1e-12 * x.translation.norm(),
            "response {x:?}"
        );
        let base = m.wrench_onset(&w).unwrap().first.unwrap().scale;
        for sc in [0.1, 0.5, 3.0, 20.0] {
            let mut s2 = s.clone();
            let k: Vec<f64> = s2.stiffnesses().iter().map(|k| k * sc).collect();
            s2.set_stiffnesses_keep_forces(&k).unwrap();
            let m2 = SlipModel::new(&c, &s2, Point3::origin()).unwrap();
            let on = m2.wrench_onset(&w).unwrap().first.unwrap().scale;
            assert!(
                (on - base).abs() < 1e-9 * base,
                "scale {sc}: {on} N vs {base} N"
            );
        }
    }

    fn box_vertices(h: &Wrench) -> Vec<Wrench> {
        let hv = h.to_vector();
        (0..64)
            .map(|b| {
                Wrench::from_vector(&Vector6::from_fn(|i, _| {
                    if b >> i & 1 == 1 { hv[i] } else { -hv[i] }
                }))
            })
            .collect()
    }

    fn all_stick(m: &SlipModel, ws: &[Wrench]) -> bool {
        ws.iter().all(|w| {
            let x = m.displacement_under(w).unwrap();
            m.fingers().iter().all(|f| {
                m.contact_state_linear(f.contact, &x).unwrap().status == ContactStatus::Stick
            })
        })
    }

    #[test]
    fn stiffness_scale_box_matches_vertex_enumeration() {
        // Cor. 4.1 for a box of disturbances: the worst case is at a vertex (the violation is
        // convex in W), so bisection on s over the 64 vertices is an independent reference.
        let (c, s) = cube4(800.0, 1.0, 0.6, 0.025);
        let m = SlipModel::new(&c, &s, Point3::new(0.002, 0.001, -0.003)).unwrap();
        let half = Wrench::new(
            Vector3::new(0.8, 0.5, 0.3),
            Vector3::new(0.004, 0.002, 0.006),
        );
        let res = m
            .stiffness_scale(&WrenchBound::Box { half_width: half })
            .unwrap();
        let verts = box_vertices(&half);
        let at = |sc: f64| {
            SlipModel::new(&c, &scaled_keep_compressions(&s, sc), m.reference_O()).unwrap()
        };
        let (mut lo, mut hi) = (1e-3f64, 1e3f64);
        for _ in 0..60 {
            let mid = (lo * hi).sqrt();
            if all_stick(&at(mid), &verts) {
                hi = mid
            } else {
                lo = mid
            }
        }
        assert!(
            (res.scale - hi).abs() < 1e-6 * hi,
            "support-function scale {} vs vertex bisection {hi}",
            res.scale
        );
        // The scale is linear in the bound.
        let half2 = Wrench::from_vector(&(half.to_vector() * 3.0));
        let res2 = m
            .stiffness_scale(&WrenchBound::Box { half_width: half2 })
            .unwrap();
        assert!((res2.scale - 3.0 * res.scale).abs() < 1e-9 * res.scale);
        // Zero bound needs no stiffness.
        let z = m
            .stiffness_scale(&WrenchBound::Ball {
                force: 0.0,
                moment: 0.0,
            })
            .unwrap();
        assert_eq!(z.scale, 0.0);
    }

    #[test]
    fn stiffness_scale_ball_critical_wrench_is_on_the_cone() {
        let (c, s) = cube4(800.0, 1.0, 0.6, 0.025);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let bound = WrenchBound::Ball {
            force: 0.7,
            moment: 0.003,
        };
        let res = m.stiffness_scale(&bound).unwrap();
        let m2 = SlipModel::new(
            &c,
            &scaled_keep_compressions(&s, res.scale),
            Point3::origin(),
        )
        .unwrap();
        let x = m2.displacement_under(&res.critical_wrench).unwrap();
        let st = m2
            .contact_state_linear(res.critical_contact.unwrap(), &x)
            .unwrap();
        assert!(
            (st.ratio - 1.0).abs() < 1e-6,
            "ratio at the critical wrench {}",
            st.ratio
        );
        // No sampled wrench of the ball makes any finger slip at a slightly larger scale.
        let m3 = SlipModel::new(
            &c,
            &scaled_keep_compressions(&s, res.scale * (1.0 + 1e-6)),
            Point3::origin(),
        )
        .unwrap();
        let mut ws = Vec::new();
        for i in 0..400 {
            let u = (i as f64 * 0.618_034).fract() * 2.0 - 1.0;
            let ph = i as f64 * 2.399_963;
            let r = (1.0 - u * u).sqrt();
            let fdir = Vector3::new(r * ph.cos(), r * ph.sin(), u);
            let mdir =
                Vector3::new((1.3 * ph).sin(), (0.7 * ph).cos(), (2.1 * ph).sin()).normalize();
            ws.push(Wrench::new(fdir * 0.7, mdir * 0.003));
        }
        assert!(
            all_stick(&m3, &ws),
            "a sampled wrench slips at scale {}",
            res.scale
        );
    }

    #[test]
    fn stick_region_aligned_closed_form_and_disk_scale() {
        // Springs along (n, t1, t2) with k_n, k_t: the stick region on the face is the disk of
        // radius μ k_n σ_n / k_t about the foot of the bias position, p − (σ_t1 t1 + σ_t2 t2).
        let hard = ContactModel::HardFinger { mu: 0.4 };
        let c = [PointContact::new(Point3::new(0.0, 0.0, 0.02), Vector3::z(), hard).unwrap()];
        let (t1, t2) = c[0].tangents();
        let fvec = -Vector3::z() * 2.0 + t1 * 0.3 - t2 * 0.2;
        let ks = ContactStiffness {
            normal: 1000.0,
            tangential: [400.0, 400.0],
            torsional: 0.0,
            frame: None,
        };
        let springs = SpringSet::from_contacts(&c, &[force(fvec, &c[0].p)], &[ks]).unwrap();
        let m = SlipModel::new(&c, &springs, Point3::origin()).unwrap();
        let (sn, s1, s2) = (2.0 / 1000.0, -0.3 / 400.0, 0.2 / 400.0);
        let center = c[0].p - (t1 * s1 + t2 * s2);
        let rho = 0.4 * 1000.0 * sn / 400.0;
        let StickRegion::Ellipse { center_O, axes_O } = m.stick_region(0).unwrap() else {
            panic!("bounded")
        };
        assert!(
            (center_O - center).norm() < 1e-15,
            "{center_O:?} vs {center:?}"
        );
        let semi = nalgebra::Matrix3x2::from_columns(&axes_O)
            .svd(false, false)
            .singular_values;
        assert!(
            (semi[0] - rho).abs() < 1e-15 && (semi[1] - rho).abs() < 1e-15,
            "{semi:?} vs {rho}"
        );
        let cone = m.stick_cone(0).unwrap();
        let [(h1, _), (h2, _)] = cone.half_angles.unwrap();
        let want = (0.4f64 * 1000.0 / 400.0).atan();
        assert!(
            (h1 - want).abs() < 1e-12 && (h2 - want).abs() < 1e-12,
            "{h1} {h2} vs {want}"
        );
        // Disk of radius r: s = r / (|centre − p| + ρ).
        let r = 3e-3;
        let res = m
            .compression_scale(&[Some(FaceRegion::Disk { radius: r })])
            .unwrap();
        let want = r / ((center - c[0].p).norm() + rho);
        let got = res.scale.unwrap();
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
    }

    fn rot(a: f64, b: f64, c: f64) -> Matrix3<f64> {
        *Rotation3::from_euler_angles(a, b, c).matrix()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        /// The face section of the stick cone (the closed-form ellipse) agrees with a direct
        /// test of the force on a grid of tip positions, for anisotropic springs in a rotated
        /// frame.
        #[test]
        fn stick_region_matches_cone_membership(
            a in -0.4..0.4f64, b in -0.4..0.4f64, g in -3.0..3.0f64,
            kn in 300.0..2000.0f64, k1 in 200.0..2000.0f64, k2 in 200.0..2000.0f64,
            ft1 in -0.3..0.3f64, ft2 in -0.3..0.3f64, mu in 0.3..1.0f64,
        ) {
            let hard = ContactModel::HardFinger { mu };
            let c = [PointContact::new(Point3::new(0.01, 0.0, 0.02), Vector3::z(), hard).unwrap()];
            let (t1, t2) = c[0].tangents();
            let fvec = -Vector3::z() * 1.0 + t1 * ft1 * mu + t2 * ft2 * mu;
            let ks = ContactStiffness { normal: kn, tangential: [k1, k2], torsional: 0.0, frame: Some(rot(a, b, g)) };
            let springs = SpringSet::from_contacts(&c, &[force(fvec, &c[0].p)], &[ks]).unwrap();
            let m = SlipModel::new(&c, &springs, Point3::origin()).unwrap();
            let cone = m.stick_cone(0).unwrap();
            let region = m.stick_region(0).unwrap();
            let StickRegion::Ellipse { center_O, axes_O } = region else { return Ok(()) };
            let mm = nalgebra::Matrix2::new(axes_O[0].dot(&t1), axes_O[1].dot(&t1), axes_O[0].dot(&t2), axes_O[1].dot(&t2));
            let inv = mm.try_inverse().unwrap();
            let ext = axes_O[0].norm().max(axes_O[1].norm()) + (center_O - c[0].p).norm();
            for i in -12..=12 {
                for j in -12..=12 {
                    let y = c[0].p + (t1 * i as f64 + t2 * j as f64) * (ext / 10.0);
                    let w = inv * Vector2::new((y - center_O).dot(&t1), (y - center_O).dot(&t2));
                    let in_ellipse = w.norm();
                    if (in_ellipse - 1.0).abs() < 1e-6 { continue; }
                    prop_assert_eq!(in_ellipse < 1.0, cone.contains(&y), "tip {:?}, |ω| = {}", y, in_ellipse);
                }
            }
        }

        /// Scaling every stiffness by s keeping the forces scales every translational slip
        /// limit by 1/s (exact: F = F₀ − s K_F d).
        #[test]
        fn keep_force_scale_scales_translation_limits(
            sc in 0.1..10.0f64, dx in -1.0..1.0f64, dy in -1.0..1.0f64, dz in -1.0..1.0f64,
        ) {
            prop_assume!(dx.abs() + dy.abs() + dz.abs() > 0.1);
            let (c, s) = cube4(900.0, 1.0, 0.5, 0.02);
            let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
            let mut s2 = s.clone();
            let k: Vec<f64> = s2.stiffnesses().iter().map(|k| k * sc).collect();
            s2.set_stiffnesses_keep_forces(&k).unwrap();
            let m2 = SlipModel::new(&c, &s2, Point3::origin()).unwrap();
            let d = Twist::translation(Vector3::new(dx, dy, dz));
            let a = m.slip_along(&d, 1.0, Kinematics::Exact).unwrap().first.unwrap();
            let b = m2.slip_along(&d, 1.0, Kinematics::Exact).unwrap().first.unwrap();
            prop_assert!((b.scale * sc - a.scale).abs() < 1e-9 * a.scale, "{} · {} vs {}", b.scale, sc, a.scale);
            prop_assert_eq!(a.contact, b.contact);
        }

        /// Scaling every stiffness by s keeping the compressions scales the onset load by s
        /// (module docs: the forces are s F₀ + G W with G independent of s).
        #[test]
        fn keep_compression_scale_scales_onset(
            sc in 0.1..10.0f64, fx in -1.0..1.0f64, fy in -1.0..1.0f64, mz in -0.02..0.02f64,
            qx in -0.005..0.005f64,
        ) {
            prop_assume!(fx.abs() + fy.abs() + mz.abs() > 0.05);
            let (c, s) = cube4(900.0, 1.0, 0.5, 0.02);
            let q = Point3::new(qx, 0.0, 0.0);
            let m = SlipModel::new(&c, &s, q).unwrap();
            let m2 = SlipModel::new(&c, &scaled_keep_compressions(&s, sc), q).unwrap();
            let w = Wrench::new(Vector3::new(fx, fy, 0.0), Vector3::new(0.0, 0.0, mz));
            let a = m.wrench_onset(&w).unwrap().first.unwrap();
            let b = m2.wrench_onset(&w).unwrap().first.unwrap();
            prop_assert!((b.scale - sc * a.scale).abs() < 1e-8 * sc * a.scale, "{} vs {} · {}", b.scale, sc, a.scale);
        }
    }

    #[test]
    fn compression_scale_polygon_touches_the_boundary() {
        let hard = ContactModel::HardFinger { mu: 0.5 };
        let c = [PointContact::new(Point3::new(0.0, 0.0, 0.02), Vector3::z(), hard).unwrap()];
        let (t1, t2) = c[0].tangents();
        let fvec = -Vector3::z() * 2.0 + t1 * 0.4;
        let ks = ContactStiffness {
            normal: 1000.0,
            tangential: [300.0, 600.0],
            torsional: 0.0,
            frame: Some(rot(0.1, -0.2, 0.7)),
        };
        let springs = SpringSet::from_contacts(&c, &[force(fvec, &c[0].p)], &[ks]).unwrap();
        let m = SlipModel::new(&c, &springs, Point3::origin()).unwrap();
        let poly: Vec<Point3<f64>> = [(-4.0, -3.0), (5.0, -2.0), (6.0, 4.0), (-3.0, 5.0)]
            .iter()
            .map(|(u, v)| c[0].p + (t1 * *u + t2 * *v) * 1e-3)
            .collect();
        let res = m
            .compression_scale(&[Some(FaceRegion::Polygon {
                vertices_O: poly.clone(),
            })])
            .unwrap();
        let s = res.scale.unwrap();
        // Brute force: at scale s the boundary of the scaled stick region stays in the polygon
        // and touches it; at 1.01 s it leaves.
        let StickRegion::Ellipse { center_O, axes_O } = m.stick_region(0).unwrap() else {
            panic!()
        };
        let inside = |y: &Point3<f64>| {
            let to2 = |v: &Point3<f64>| Vector2::new(t1.dot(&(v - c[0].p)), t2.dot(&(v - c[0].p)));
            let p = to2(y);
            (0..4).all(|k| {
                let (a, b) = (to2(&poly[k]), to2(&poly[(k + 1) % 4]));
                crate::screw::cross2(&(b - a), &(p - a)) >= -1e-15
            })
        };
        let boundary = |sc: f64| {
            (0..2000).map(move |k| {
                let ph = k as f64 * std::f64::consts::TAU / 2000.0;
                c[0].p + ((center_O - c[0].p) + axes_O[0] * ph.cos() + axes_O[1] * ph.sin()) * sc
            })
        };
        assert!(
            boundary(s * (1.0 - 1e-9)).all(|y| inside(&y)),
            "region leaves the polygon at {s}"
        );
        assert!(
            !boundary(s * 1.01).all(|y| inside(&y)),
            "region stays inside at 1.01·{s}"
        );
        // Scaling the compressions scales the stick region: compare with a model at scale s.
        let mut s2 = springs.clone();
        for l in &mut s2.linear {
            l.compression *= s;
        }
        let m2 = SlipModel::new(&c, &s2, Point3::origin()).unwrap();
        let StickRegion::Ellipse { center_O: c2, .. } = m2.stick_region(0).unwrap() else {
            panic!()
        };
        assert!(((c2 - c[0].p) - (center_O - c[0].p) * s).norm() < 1e-15);
    }

    #[test]
    fn errors_name_the_offending_input() {
        let (c, s) = planar_finger(
            Vector2::new(0.02, 0.0),
            Vector2::x(),
            (500.0, 500.0),
            (1e-3, 0.0),
            0.5,
        );
        assert!(matches!(
            SlipModel::new(&c, &s, Point3::new(f64::NAN, 0.0, 0.0)),
            Err(SlipError::NonFinite {
                field: "reference_O"
            })
        ));
        assert!(matches!(
            SlipModel::new(&[], &s, Point3::origin()),
            Err(SlipError::UnknownContact {
                spring: 0,
                contact: 0,
                count: 0
            })
        ));
        let fl = [PointContact::new(c[0].p, Vector3::x(), ContactModel::Frictionless).unwrap()];
        assert!(matches!(
            SlipModel::new(&fl, &s, Point3::origin()),
            Err(SlipError::StickOnFrictionless { contact: 0 })
        ));
        let mut off = s.clone();
        off.linear[1].p.y += 1e-3;
        assert!(matches!(
            SlipModel::new(&c, &off, Point3::origin()),
            Err(SlipError::TipOffContact {
                spring: 1,
                contact: 0,
                ..
            })
        ));
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        assert!(matches!(
            m.slip_along(&Twist::zero(), 1.0, Kinematics::Exact),
            Err(SlipError::ZeroDirection { .. })
        ));
        assert!(matches!(
            m.slip_along(
                &Twist::new(Vector3::z(), Vector3::zeros()),
                f64::NAN,
                Kinematics::Exact
            ),
            Err(SlipError::OutOfRange {
                field: "max_scale",
                ..
            })
        ));
        assert!(matches!(
            m.contact_state(3, &Twist::zero()),
            Err(SlipError::NotAFinger { contact: 3 })
        ));
        assert!(matches!(
            m.stiffness_scale(&WrenchBound::Ball {
                force: -1.0,
                moment: 0.0
            }),
            Err(SlipError::OutOfRange { field: "bound", .. })
        ));
        assert!(matches!(
            m.compression_scale(&[]),
            Err(SlipError::DimensionMismatch {
                what: "regions",
                expected: 1,
                got: 0
            })
        ));
        // Already slipping: an answer (limit 0), not an error.
        let (c2, s2) = planar_finger(
            Vector2::new(0.02, 0.0),
            Vector2::x(),
            (500.0, 500.0),
            (1e-3, 0.9e-3),
            0.5,
        );
        let m2 = SlipModel::new(&c2, &s2, Point3::origin()).unwrap();
        let l = m2
            .slip_along(&Twist::translation(Vector3::y()), 1.0, Kinematics::Exact)
            .unwrap();
        assert_eq!(l.first.unwrap().scale, 0.0);
    }
}
