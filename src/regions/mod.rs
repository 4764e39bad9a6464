//! Independent regions of contact and grasp synthesis from shape (thesis §2.3.3–2.3.5,
//! §2.4.2–2.4.3, Fig. 2.8–2.12, 2.15, 2.17).
//!
//! Independent regions `s₁, …, s_c` on the grasped edges or faces have the property that *every*
//! choice of one contact point per region is force-closure: the fingers can be placed
//! independently, each anywhere in its region (thesis §1.3, §2.3.4). Optimal regions maximize the
//! smallest region size; the grasp points returned are the region midpoints.
//!
//! | problem | thesis | entry point |
//! |---|---|---|
//! | 2D, two point contacts with friction on two edges | Alg. 2.2, Cor. 2.3, Lemma 2.3 | [`two_finger_regions`], [`FrictionGraspSet`] |
//! | 2D, four frictionless contacts on four (or three) edges | Alg. 2.1, Lemma 2.2, Fig. 2.11–2.12 | [`four_finger_regions`], [`FrictionlessGraspSet`] |
//! | 3D, two soft fingers on two faces | Thm. 2.4, Fig. 2.15 | [`soft_finger_regions`] |
//! | 3D, three hard fingers on three faces | §2.4.3, Fig. 2.17 | [`hard_finger_regions`] |
//! | redundant contacts, synthesis from shape | §2.3.5, Complexity 2.1, §1.3 | [`synthesize_planar`], [`synthesize_spatial`] |
//! | the best K spatial grasps, branch and bound (mesh hulls, 100–300 faces) | §2.4.2–2.4.3, Complexity 2.1 | [`synthesize_spatial_top`] |
//! | figures | Fig. 1.1, 2.10–2.12, 2.15 | [`svg`] |
//!
//! ## Method
//! The thesis constructs the optimal two-sided cone geometrically and notes that "this
//! monotonicity allows us to consider only a finite number of boundary cases" (§2.3.4). Here
//! every planar case is cast as the exact finite-dimensional program it is — region centers and
//! a common half-length `r`, with the independence condition written as linear inequalities
//! (the Minkowski difference of two segments is a parallelogram whose vertices are the endpoint
//! differences; the difference of two parallelograms likewise) — and solved by enumerating its
//! boundary cases (vertices), which is exact and takes microseconds; tests cross-check it against
//! Clarabel and a brute-force grid. (The enumeration is specific to these ≤ 5-variable programs;
//! every general conic program goes to Clarabel.) In 3D the regions are disks inscribed in the
//! actual polygonal faces, and the condition "every segment between the two disks points into both
//! friction cones" is a pair of second-order cone constraints (exact per-disk coefficients of the
//! sublinear cone gauge), solved with Clarabel. Three hard fingers build on a counter-overlapping
//! pair and bound the third region conservatively (see [`hard_finger_regions`]).
//!
//! Both senses of Cor. 2.3 / Thm. 2.4 are handled: fingers squeezing (outside-in) and spreading
//! apart (inside-out, e.g. in the hole of the ring of Fig. 3.6).
//!
//! ## Certification
//! Every region set in the tests is verified by sampling ≥ 10 000 grasps from the product of the
//! regions (region corners / disk rims first) and running an independent exact closure test — a
//! Clarabel LP (planar) or SOCP on the exact friction cones (spatial) written without the region
//! code (Thm. 2.5) — reporting the smallest margin found and the region sizes relative to their
//! edges (`EdgeRegion::relative_length`) or faces (`DiskRegion::relative_radius`).
//!
//! "No regions" is an answer ([`Outcome::NoRegions`] with a [`NoRegionReason`]); `Err` is for bad
//! input.

mod conic;
mod four_frictionless;
mod hard_fingers;
mod lp;
mod search;
mod sector;
mod soft_fingers;
pub mod svg;
mod synthesis;
mod two_friction;

#[cfg(test)]
pub(crate) mod certify;

use thiserror::Error;

use crate::contact::ContactError;
use crate::geometry::GeometryError;

pub use four_frictionless::{
    FourFingerRegions, FrictionlessGraspSet, Pairing, four_finger_regions,
};
pub use hard_fingers::{
    HardFingerRegions, grasp_class, hard_finger_class_possible, hard_finger_regions,
};
pub use search::{SearchCounts, SpatialTopSynthesis, synthesize_spatial_top};
pub use sector::Sector;
pub use soft_fingers::{DiskRegion, SoftFingerRegions, counter_overlap_cone, soft_finger_regions};
pub use synthesis::{
    PlanarGrasp, PlanarSynthesis, SpatialGrasp, SpatialModel, SpatialSynthesis, TupleVerdict,
    synthesize_planar, synthesize_spatial,
};
pub use two_friction::{EdgeRegion, FrictionGraspSet, TwoFingerRegions, two_finger_regions};

/// Bad input to a region construction.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum RegionsError {
    /// A friction coefficient is negative or not finite.
    #[error("invalid friction coefficient `{field}` = {value} (must be finite and ≥ 0)")]
    InvalidFriction {
        /// Which coefficient.
        field: &'static str,
        /// Value given.
        value: f64,
    },
    /// The angular safety margin is negative, not finite, or not below the cone half-angle.
    #[error("invalid angular margin {} rad (must be finite, ≥ 0 and < π/4)", crate::check::num(*.margin))]
    InvalidMargin {
        /// Value given, rad.
        margin: f64,
    },
    /// A face or edge index is out of range.
    #[error("`{field}` index {index} is out of range (object has {count})")]
    BadIndex {
        /// Which argument.
        field: &'static str,
        /// Offending index.
        index: usize,
        /// Number of edges/faces of the object.
        count: usize,
    },
    /// A finger count the requested contact model cannot use.
    #[error("{fingers} fingers requested; the {model} model needs at least {minimum}")]
    TooFewFingers {
        /// Requested count.
        fingers: usize,
        /// Minimum for force closure with this model.
        minimum: usize,
        /// Contact model name.
        model: &'static str,
    },
    /// Invalid geometry.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// Invalid contact description.
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// The conic solver failed numerically (not an infeasibility verdict).
    #[error("conic solver failed: {status}")]
    Solver {
        /// Clarabel's status, as text.
        status: String,
    },
}

/// Why a tuple of edges/faces admits no independent regions. An answer, not an error.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum NoRegionReason {
    /// Two grasped edges/faces have parallel normals where the construction needs them
    /// independent (frictionless pairs of Alg. 2.1), or identical normals (no friction cone can
    /// point from one to the other).
    ParallelNormals {
        /// First edge/face index.
        first: usize,
        /// Second edge/face index.
        second: usize,
    },
    /// The friction cones cannot counter-overlap: the angle ψ between `−n₁` and `n₂` needs
    /// `μ > tan(ψ/2)` (Lemma 2.4; planar analogue Cor. 2.3).
    FrictionTooSmall {
        /// First edge/face index.
        first: usize,
        /// Second edge/face index.
        second: usize,
        /// Friction coefficient needed (strictly exceeded), with the angular margin included.
        required_mu: f64,
        /// Friction coefficient given.
        mu: f64,
    },
    /// The sectors `C₁₂` and `−C₃₄` do not overlap (Alg. 2.1 step 2, Eq. 2.14) for any pairing.
    NoCounterOverlap,
    /// The cones counter-overlap but no placement on the edges/faces realizes it with regions of
    /// positive size (e.g. the edges are beside each other rather than facing).
    NoIndependentRegions,
    /// No pair of the three faces admits counter-overlapping friction cones (the class-1/2/3
    /// constructions of §2.4.3 need one); class-0 grasps are not constructed.
    NoCounterOverlappingPair,
}

/// The answer of a region construction: regions, or a reasoned verdict that there are none.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome<T> {
    /// Independent regions were found.
    Regions(T),
    /// There are none, for this reason.
    NoRegions(NoRegionReason),
}

impl<T> Outcome<T> {
    /// The regions, if any.
    pub fn regions(&self) -> Option<&T> {
        match self {
            Outcome::Regions(t) => Some(t),
            Outcome::NoRegions(_) => None,
        }
    }

    /// The reason there are no regions, if so.
    pub fn reason(&self) -> Option<&NoRegionReason> {
        match self {
            Outcome::Regions(_) => None,
            Outcome::NoRegions(r) => Some(r),
        }
    }
}

/// Checks μ and the angular margin shared by the friction constructions; returns the friction
/// half-angle reduced by the margin, `atan μ − margin`.
pub(crate) fn friction_half_angle(mu: f64, margin: f64) -> Result<f64, RegionsError> {
    if !(mu.is_finite() && mu >= 0.0) {
        return Err(RegionsError::InvalidFriction {
            field: "mu",
            value: mu,
        });
    }
    check_margin(margin)?;
    Ok(mu.atan() - margin)
}

pub(crate) fn check_margin(margin: f64) -> Result<(), RegionsError> {
    if margin.is_finite() && (0.0..std::f64::consts::FRAC_PI_4).contains(&margin) {
        Ok(())
    } else {
        Err(RegionsError::InvalidMargin { margin })
    }
}
