//! Virtual-spring stiffness of a grasp (thesis Ch. 3, App. A.3, §4.4).
//!
//! - [`spring`]: linear and angular springs (Lemmas 3.1–3.2), contacts as spring sets (§3.3),
//!   and the *exact* spring potential under finite displacements.
//! - [`matrix`]: `K = Ks + Kp + Kc` about any reference point (Eq. 3.8, 3.12, 3.30–3.35,
//!   A.30–A.31, 4.6), reference/frame changes, `K̃` and eigen-screws, stability (Thm. 3.2).
//! - [`compliance`]: compliance centre (2D Eq. 3.9/3.13, 3D least squares Eq. 3.38), compliance
//!   polygon (Cor. 3.3) and polyhedron membership (Eq. 3.39), grasp classes (§3.2.2, Fig. 3.6).
//! - [`synthesis`]: Algorithm 3.1 (2D) and its 3D counterpart (§3.3.2), desired stiffness by
//!   constrained least squares (§3.3.3, Eq. 3.37).
//! - [`modes`]: the free motion about the equilibrium, `K v = μ M v` with the object's spatial
//!   inertia; the growth rate √(−μ) of an unstable grasp (Thm 3.2, Fig. 3.6).
//! - [`psd_fit`](mod@psd_fit): the same fit with each finger's fingertip stiffness a free PSD 3×3 matrix
//!   (iterative change of basis with scaled-diagonally-dominant cones), Nguyen's map.
//!
//! Conventions (`docs/architecture.md`): `W = −K x`, `x = (d, δ)`, blocks `[[K_t, K_c], [K_cᵀ, K_r]]`; a
//! linear spring pushes on the object with `−k σ₀ k̂` at its tip; `Kp` carries − for sticking
//! tips and + for frictionless sliding. Every formula here is checked in the tests against the
//! finite-difference Hessian of the exact potential ([`SpringSet::exact_potential`]).
//!
//! # Example
//! ```
//! use graspbench::contact::{ContactModel, PointContact};
//! use graspbench::equilibrium::{self, EquilibriumOptions, InternalForce};
//! use graspbench::stiffness::{ContactStiffness, SpringSet};
//! use nalgebra::{Point3, Vector3};
//! let hard = ContactModel::HardFinger { mu: 1.0 };
//! let a = 0.02;
//! let contacts = [
//!     PointContact::new(Point3::new(a, 0.0, 0.0), Vector3::x(), hard).unwrap(),
//!     PointContact::new(Point3::new(-a, 0.0, 0.0), -Vector3::x(), hard).unwrap(),
//!     PointContact::new(Point3::new(0.0, a, 0.0), Vector3::y(), hard).unwrap(),
//! ];
//! let opts = EquilibriumOptions { internal: InternalForce::TotalNormal(3.0), ..Default::default() };
//! let eq = equilibrium::solve(&contacts, &opts).unwrap();
//! let forces = &eq.forces().unwrap().contacts;
//! let ks = [ContactStiffness::isotropic(1000.0, 0.0); 3];
//! let springs = SpringSet::from_contacts(&contacts, forces, &ks).unwrap();
//! let k = springs.stiffness(&Point3::origin()).unwrap();
//! let e = k.eigen(0.0693).unwrap();
//! assert!(e.values[0] > 0.0, "three hard fingers hold the cube: {:?}", e.values);
//! ```

pub mod compliance;
pub mod matrix;
pub mod modes;
pub mod psd_fit;
pub mod spring;
pub mod synthesis;

pub use compliance::{
    ComplianceCenter2d, ComplianceCenter3d, CompliancePolygon, Decoupling, GraspClass,
    PolyhedronMembership, classify_planar, classify_spatial, compliance_center_2d,
    compliance_center_3d, compliance_polygon, compliance_polygon_contains,
    compliance_polyhedron_contains, decoupling_center, normalized_coupling,
};
pub use matrix::{
    EigenScrew, GraspStiffness, PlanarEigen, PlanarStiffness, Stability, StiffnessEigen,
    ZERO_EIGENVALUE_REL, change_frame, change_reference, eigen, normalize, normalized_eigenvalues,
    planar_block,
};
pub use psd_fit::{
    FingerBasis, JointLimits, PsdFinger, PsdFit, PsdFitProblem, PsdFitVerdict, nguyen_map, psd_fit,
};
pub use spring::{
    AngularSpring, ArcShape, ContactStiffness, LinearSpring, SpringRole, SpringSet, TipMotion,
};
pub use synthesis::{
    DESIRED_STABILITY_MARGIN, DesiredStiffness, DesiredStiffnessResult, ParameterReach,
    SpringLayout, StiffnessScale, SynthesisOptions, SynthesisResult, SynthesisVerdict,
    desired_stiffness, synthesize_2d, synthesize_3d,
};

/// Errors for malformed spring sets or stiffness queries.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StiffnessError {
    /// The spring set is empty.
    #[error("no springs")]
    NoSprings,
    /// A spring or input has a NaN or infinite component.
    #[error("{what} {index} is not finite")]
    NonFinite {
        /// What kind of input.
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// A spring direction is not a unit vector.
    #[error("spring {index}: direction has length {} (must be unit)", crate::check::num(*.norm))]
    NonUnitDirection {
        /// Index of the spring (linear then angular).
        index: usize,
        /// Its length.
        norm: f64,
    },
    /// A stiffness is zero, negative or not finite.
    #[error("spring {index}: stiffness {} must be finite and > 0", crate::check::num(*.stiffness))]
    InvalidStiffness {
        /// Index of the spring (linear then angular).
        index: usize,
        /// The value.
        stiffness: f64,
    },
    /// An arc radius is not positive.
    #[error("spring {index}: arc radius {} m must be finite and > 0", crate::check::num(*.radius))]
    InvalidRadius {
        /// Index of the spring.
        index: usize,
        /// The value.
        radius: f64,
    },
    /// The object size `L` for normalization is not positive.
    #[error("object size {} m must be finite and > 0", crate::check::num(*.size))]
    InvalidSize {
        /// The value.
        size: f64,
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
    /// A frictionless contact was given a tangential force.
    #[error("contact {index} is frictionless but its force has a tangential component")]
    TangentialOnFrictionless {
        /// Index of the contact.
        index: usize,
    },
    /// A user spring frame is not orthonormal.
    #[error("contact {index}: spring frame is not orthonormal (‖FᵀF − I‖ = {error:e})")]
    NonOrthonormalFrame {
        /// Index of the contact.
        index: usize,
        /// Deviation.
        error: f64,
    },
    /// A planar routine got a spring off the xy-plane.
    #[error("spring {index} is not planar (tip z or direction z non-zero)")]
    NotPlanar {
        /// Index of the spring.
        index: usize,
    },
    /// A desired stiffness matrix is not symmetric positive definite.
    #[error(
        "desired stiffness is not symmetric positive definite (min eigenvalue {min_eigenvalue:e}, asymmetry {asymmetry:e})"
    )]
    NotPositiveDefinite {
        /// Smallest eigenvalue of the symmetrized matrix.
        min_eigenvalue: f64,
        /// `‖K − Kᵀ‖ / ‖K‖`.
        asymmetry: f64,
    },
    /// An option is out of range.
    #[error("option `{field}` = {value} is out of range")]
    InvalidOption {
        /// Which option.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// The equilibrium problem was malformed.
    #[error("equilibrium: {0}")]
    Equilibrium(#[from] crate::equilibrium::EquilibriumError),
    /// No springs with the offered directions put the compliance centre at the reference.
    #[error("the compliance centre is unreachable with the offered spring directions")]
    UnreachableCenter,
    /// The conic solver failed.
    #[error("solver failed: {status}")]
    Solver {
        /// Clarabel's status.
        status: String,
    },
}

impl From<crate::equilibrium::SolverFailure> for StiffnessError {
    fn from(e: crate::equilibrium::SolverFailure) -> Self {
        StiffnessError::Solver { status: e.status }
    }
}
