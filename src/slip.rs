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
    #[error("contact {contact}: finger stiffness is singular (min eigenvalue {min_eigenvalue:e} N/m)")]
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
        self.torsion
            .map_or(0.0, |t| -t.stiffness * t.compression)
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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
            if !matches!(c.model, ContactModel::SoftFinger { .. }) || f.kind != FingerKind::Stick
            {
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
                    - f.torsion.map_or(0.0, |tr| tr.stiffness * n.dot(&x.rotation));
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
        let exact_is_linear =
            direction.rotation == Vector3::zeros() && !self.has_arcs();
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
            let s_max = if axis < 3 { r_min } else { std::f64::consts::PI };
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
        let exact_is_linear =
            direction.rotation == Vector3::zeros() && !self.has_arcs();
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
        if !(lo > ZERO_EIGENVALUE_REL * hi.abs()) {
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
            let (s, w, kind) = cands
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
            (g * (e * major), gg * major + (Matrix2::identity() - gg) * minor)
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
    if !(lo > 1e-12 * hi) {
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
                let (lo, hi) = vertices_O.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |b, v| {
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
