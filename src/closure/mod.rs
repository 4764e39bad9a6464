//! Force-closure analysis (thesis Ch. 2: §2.2–2.4, Thm 2.1–2.5, Cor 2.1–2.6).
//!
//! A grasp is *force closure* when the contacts can exert any wrench on the object
//! (Thm 2.3 clause 2), equivalently when no non-zero twist is reciprocal or repelling to every
//! contact wrench (Thm 2.3 clause 3: the object cannot move or break contact without external
//! work). This module answers that question three ways:
//!
//! - [`planar`]: the thesis' geometric predicates (Thm 2.1, Cor 2.1, Thm 2.2 / Cor 2.2,
//!   Cor 2.3, Thm 2.3) and a planar LP over the generating wrenches of
//!   [`PlanarContact`](crate::contact::PlanarContact)s;
//! - [`spatial`]: vector closure (Thm 2.5) by LP for frictionless and linearized contacts, an
//!   exact-cone SOCP test, the two-soft-finger theorem (Lemma 2.4, Thm 2.4) and the
//!   non-marginal-equilibrium corollaries (Cor 2.4–2.6);
//! - [`quality`]: the exact-cone margin and the Ferrari–Canny ε (L1 and L∞).
//!
//! # Answers, not errors
//! Every test returns a [`ClosureVerdict`]: either [`ClosureVerdict::ForceClosure`] with a
//! margin, or [`ClosureVerdict::NotClosure`] with a *certificate*: a non-zero twist that is
//! reciprocal or repelling to every generating wrench (virtual work ≥ 0, Def. 2.2), i.e. a
//! free or contact-breaking motion (Thm 2.3, clause 3). [`ClosureError`] is reserved for bad
//! input and numerical failure.
//!
//! # The margin (one definition, used by the LP and the SOCP)
//! With contact `i` exerting local force coordinates `cᵢ = (f_n, f_t…, τ_n)` and `eᵢ` the
//! unit-normal-push coordinate vector `(1, 0, …)`, the margin is
//!
//! ```text
//!   s* = max s   s.t.   Σᵢ Gᵢ cᵢ = 0,   Σᵢ f_n,ᵢ = 1,   cᵢ − s·eᵢ ∈ Kᵢ   for every i,
//! ```
//!
//! where `Gᵢ` maps local coordinates to the wrench on the object and `Kᵢ` is the contact's
//! cone (exact: `f_n ≥ 0`, `‖f_t‖ ≤ μ f_n`, `|τ_n| ≤ μ_t f_n`; linearized: the coefficients of
//! the unit-normal-force generators, each `≥ s`). In words: the largest `s` such that an
//! internal (zero-net-wrench) force distribution with total normal force 1 exists in which
//! every contact could shed a normal push of `s` and still be inside its cone. For a
//! frictionless contact that is `f_n ≥ s`; for a hard finger `‖f_t‖ ≤ μ (f_n − s)`.
//! It is dimensionless, `s* ≤ 1/k` for `k` contacts, independent of the frame, of the
//! reference point and of the object's scale (lengths enter only through the ratios `μ_t / ℓ`
//! of the torsional coefficients). The grasp is force closure iff the wrench matrix has full
//! rank (3 in the plane, 6 in space) and `s* > 0` (Thm 2.5; for cones: rank + an internal force
//! in the relative interior of every cone).
//!
//! In the solver `s` is bounded below by −1 (a compact feasible set, so infeasibility is always
//! detected); when the equality-normalized problem stalls, `Σ f_n = 1` is relaxed to `≤ 1`
//! (optimum `max(s*, 0)`, same certificate).
//!
//! # Findings against the thesis (see the tests)
//! - Thm 2.1's "three-tuple" misses the four-element positive bases `{±u, ±v}`: four
//!   frictionless contacts on the sides of a *rectangle* can be force closure (a pinwheel),
//!   contrary to §2.3.3's "need three non-parallel edges". [`planar::spans_all_directions`] is
//!   the exact test; [`planar::geometric`] uses it.
//! - Thm 2.4 (two soft fingers) is exact only as `μ_t/|P₁P₂| → 0`: with non-parallel normals,
//!   the two torsional moments can balance a small couple, so the exact SOCP finds closure
//!   slightly beyond the segment condition.
//! - Cor 2.6 needs the three hard fingers to be non-collinear (else rank 5).
//!
//! # Certificates from the dual
//! With multipliers `t` on the equilibrium rows and `λ` on the normalization, the Lagrange dual
//! of the margin problem reads `Gᵢᵀ t = zᵢ − λ eᵢ`, `zᵢ ∈ Kᵢ*`, `λ = s*`. When `s* ≤ 0`,
//! `Gᵢᵀ t ∈ Kᵢ*` for every contact: `t` (read as a displacement `(d, δ)` paired with `(f, m)`)
//! does non-negative virtual work against every wrench the contacts can exert — the
//! certificate. When the problem is infeasible (no internal force at all), Clarabel's Farkas
//! certificate has the same `t` with `Gᵢᵀ t = |λ| eᵢ` (strictly repelling). When `s* > 0` but
//! the rank is deficient, the certificate is the left null vector of the wrench matrix
//! (reciprocal to everything: a degree of freedom).
//!
//! # Numerics
//! Wrenches are taken about the centroid of the contact points with moments divided by the
//! largest contact distance from it (`ℓ`), so conditioning does not depend on where the
//! caller's origin is or on the object's size; certificates are mapped back to the caller's
//! frame (moments about the origin of O). Tolerances: [`MARGIN_TOL`], [`RANK_TOL`].

pub mod planar;
pub mod quality;
pub mod spatial;

mod hull;
mod lp;
mod polar;

use crate::contact::ContactError;
use crate::screw::{Twist, Twist2};

/// A margin `s*` at or below this value is not force closure (dimensionless; the margin is at
/// most `1/k` for `k` contacts). Chosen well above the solver's 1e-9 feasibility tolerance.
pub const MARGIN_TOL: f64 = 1e-7;

/// Relative rank tolerance: the wrench matrix (length-normalized) is rank-deficient when its
/// smallest singular value is below `RANK_TOL` times its largest.
pub const RANK_TOL: f64 = 1e-6;

/// The answer of a force-closure test (thesis Thm 2.3).
///
/// `T` is the certificate's twist type: [`Twist`] in space, [`Twist2`] in the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClosureVerdict<T = Twist> {
    /// The grasp is force closure; `margin` is the dimensionless margin `s* > 0` defined in the
    /// module docs (for the Ferrari–Canny ε see [`quality`]).
    ForceClosure {
        /// Margin `s*`, dimensionless, in `(0, 1/k]`.
        margin: f64,
    },
    /// The grasp is not force closure. `certificate` is a non-zero twist (moments about the
    /// origin of O, unit norm in length-normalized coordinates) that is reciprocal or repelling
    /// to every wrench the contacts can exert (Thm 2.3 clause 3): a free or contact-breaking
    /// motion.
    NotClosure {
        /// The free / contact-breaking twist.
        certificate: T,
    },
}

impl<T> ClosureVerdict<T> {
    /// Whether the verdict is force closure.
    pub fn is_closure(&self) -> bool {
        matches!(self, ClosureVerdict::ForceClosure { .. })
    }

    /// The margin if force closure.
    pub fn margin(&self) -> Option<f64> {
        match self {
            ClosureVerdict::ForceClosure { margin } => Some(*margin),
            ClosureVerdict::NotClosure { .. } => None,
        }
    }

    /// The certificate if not force closure.
    pub fn certificate(&self) -> Option<&T> {
        match self {
            ClosureVerdict::ForceClosure { .. } => None,
            ClosureVerdict::NotClosure { certificate } => Some(certificate),
        }
    }
}

/// Errors of the closure tests: bad input or numerical failure (never "not closure").
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ClosureError {
    /// The contact list is empty.
    #[error("`contacts` is empty")]
    EmptyContacts,
    /// A contact is malformed (NaN, non-unit normal, negative friction, …).
    #[error("contact {index} is invalid: {source}")]
    InvalidContact {
        /// Index of the contact in the input slice.
        index: usize,
        /// What is wrong with it.
        source: ContactError,
    },
    /// A scalar argument is out of range.
    #[error("invalid argument `{field}` = {value}: {reason}")]
    InvalidArgument {
        /// Name of the argument (`m`, `length`, `forces`, …).
        field: &'static str,
        /// The offending value (as f64; counts are converted).
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The number of force vectors does not match the number of contacts, or a force vector has
    /// the wrong length.
    #[error("`{field}`: expected {expected} entries, got {got}")]
    LengthMismatch {
        /// Which argument.
        field: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// The conic solver did not reach a usable status.
    #[error("Clarabel failed with status {status:?}")]
    Solver {
        /// The solver's final status.
        status: clarabel::solver::SolverStatus,
    },
    /// The conic solver rejected the problem data.
    #[error("Clarabel rejected the problem: {message}")]
    SolverSetup {
        /// Clarabel's message.
        message: String,
    },
    /// The convex hull for the Ferrari–Canny ε would have too many points.
    #[error("the L∞ wrench set has {points} points (limit {limit}); use L1 or fewer edges")]
    TooLarge {
        /// Number of points the Minkowski sum would have.
        points: usize,
        /// The limit.
        limit: usize,
    },
}

/// Scaling of wrench coordinates: moments about `reference`, divided by `length`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scaling<P> {
    /// Reference point (centroid of the contact points by default).
    pub reference: P,
    /// Length ℓ > 0 dividing the moments.
    pub length: f64,
}

/// Maps a certificate `t = (t_f, t_m)` expressed in scaled coordinates (pairing with
/// `(f, (m − r × f)/ℓ)`) to a [`Twist`] about the origin of O.
pub(crate) fn twist_from_scaled(
    t: &nalgebra::Vector6<f64>,
    scaling: &Scaling<nalgebra::Point3<f64>>,
) -> Twist {
    // work = t_f·f + t_m·(m − r×f)/ℓ = d·f + δ·m with δ = t_m/ℓ and
    // d = t_f − δ × r (the displacement of the origin, given that of r is t_f).
    let delta = t.fixed_rows::<3>(3) / scaling.length;
    let d_r = t.fixed_rows::<3>(0).into_owned();
    let d = d_r - delta.cross(&scaling.reference.coords);
    Twist::new(delta, d)
}

/// Planar version of [`twist_from_scaled`].
pub(crate) fn twist2_from_scaled(
    t: &nalgebra::Vector3<f64>,
    scaling: &Scaling<nalgebra::Vector2<f64>>,
) -> Twist2 {
    let delta = t.z / scaling.length;
    let r = scaling.reference;
    // δ ẑ × r = (−δ r_y, δ r_x).
    let d = nalgebra::Vector2::new(t.x + delta * r.y, t.y - delta * r.x);
    Twist2::new(delta, d)
}
