//! Synthesis of virtual springs (thesis §3.2.3 Algorithm 3.1, Cor. 3.5; §3.3.2 Cor. 3.7;
//! §3.3.3 desired stiffness, Eq. 3.37, Cor. 3.8).

use super::StiffnessError;
use super::compliance::{
    PlanarRatios, PolyhedronMembership, compliance_polyhedron_contains, planar_center_ratios,
};
use super::matrix::{GraspStiffness, Stability, normalize, sorted_eigen};
use super::spring::{ContactStiffness, LinearSpring, SpringSet, TipMotion};
use crate::contact::{ContactModel, PointContact};
use crate::equilibrium::{Conic, ContactForce, Outcome};
use nalgebra::{DMatrix, Matrix3, Matrix6, Point3, SymmetricEigen, Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// How the overall stiffness scale of Algorithm 3.1 is chosen (step 2 fixes only ratios).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum StiffnessScale {
    /// Mean linear-spring stiffness, N/m.
    Mean(f64),
    /// Thesis footnote 6: the largest linear compression is one tenth of the object size `L` (m).
    RuleOfThumb {
        /// Object size (diameter of the circumscribed sphere), m.
        size: f64,
    },
}

/// Options of [`synthesize_2d`] / [`synthesize_3d`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SynthesisOptions {
    /// The desired compliance centre, in O.
    pub center: Point3<f64>,
    /// Overall stiffness scale.
    pub scale: StiffnessScale,
    /// Required margin in (0, 1): after step 3, `K ⪰ margin · Ks` in the sense that `Kp` uses at
    /// most `1 − margin` of the stiffness of `Ks` (springs are scaled up until it does).
    pub margin: f64,
    /// Stiffness of every soft finger's angular spring, N·m/rad (3D only).
    pub torsional: f64,
}

/// The output of a successful synthesis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthesisResult {
    /// The springs (stiffness and compression `σ₀ = f/k`, step 4–5).
    pub springs: SpringSet,
    /// `K = Ks ± Kp` about the requested centre.
    pub stiffness: GraspStiffness,
    /// Factor by which step 3 scaled the stiffnesses up (≥ 1).
    pub angular_scale: f64,
}

/// Answer of the synthesis.
#[allow(clippy::large_enum_variant)] // returned once per synthesis; boxing buys nothing
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SynthesisVerdict {
    /// Springs found: stable with the requested compliance centre.
    Synthesized(SynthesisResult),
    /// The centre is outside the compliance polygon/polyhedron of the lines of action: no
    /// positive stiffnesses decouple `K` there (Cor. 3.3, Eq. 3.39).
    CenterUnreachable,
    /// `Ks` is singular for every choice of stiffnesses (the springs' spatial vectors do not span):
    /// no scaling makes `K` positive definite (e.g. two hard fingers, Eq. 3.33).
    NotStabilizable {
        /// Rank of the configuration matrix `S`.
        rank: usize,
    },
}

fn check_margin(m: f64) -> Result<(), StiffnessError> {
    if m.is_finite() && m > 0.0 && m < 1.0 {
        Ok(())
    } else {
        Err(StiffnessError::InvalidOption {
            field: "margin",
            value: m,
        })
    }
}

/// Steps 2–5 on springs whose preloads `f = kσ₀` are fixed: positive stiffness ratios putting
/// the compliance centre at `o` (LP), overall scale, angular check with rescaling (`k ↑`,
/// `σ ↓`, `f` kept), compressions `σ₀ = f/k`.
fn synthesize(
    mut set: SpringSet,
    o: &SynthesisOptions,
) -> Result<SynthesisVerdict, StiffnessError> {
    check_margin(o.margin)?;
    set.validate()?;
    let s = set.configuration_matrix(&o.center);
    // `try_svd`: nalgebra's `svd` never returns on non-finite input.
    let rank = s
        .clone()
        .try_svd(false, false, f64::EPSILON, SVD_MAX_ITER)
        .ok_or_else(|| StiffnessError::Solver {
            status: "SVD of the configuration matrix did not converge (non-finite input?)".into(),
        })?
        .rank(1e-9 * s.amax().max(1e-300));
    let dof =
        if set.linear.iter().all(|l| l.p.z == 0.0 && l.k_hat.z == 0.0) && set.angular.is_empty() {
            3
        } else {
            6
        };
    if rank < dof {
        return Ok(SynthesisVerdict::NotStabilizable { rank });
    }
    // Step 2: ratios. Planar: closed form (two equations, Eq. 3.13), the LP only within
    // rounding of the boundary of Q_G; spatial: the LP of Eq. 3.39.
    let closed = if dof == 3 {
        planar_center_ratios(&set.linear, &Vector2::new(o.center.x, o.center.y))
    } else {
        PlanarRatios::Undecided
    };
    let ratios = match closed {
        PlanarRatios::Inside(r) => r,
        PlanarRatios::Outside => return Ok(SynthesisVerdict::CenterUnreachable),
        PlanarRatios::Undecided => match compliance_polyhedron_contains(&set, &o.center)? {
            PolyhedronMembership::Inside {
                stiffness,
                strict: true,
            } => stiffness,
            _ => return Ok(SynthesisVerdict::CenterUnreachable),
        },
    };
    let forces: Vec<f64> = set.linear.iter().map(|l| l.preload()).collect();
    let nl = set.linear.len();
    let mean = ratios.iter().sum::<f64>() / nl as f64;
    let base = match o.scale {
        StiffnessScale::Mean(k) if k.is_finite() && k > 0.0 => k / mean,
        StiffnessScale::RuleOfThumb { size } if size.is_finite() && size > 0.0 => {
            // Largest |σ| = |f|/k = size/10 with k = c·ratio.
            let worst = forces
                .iter()
                .zip(&ratios)
                .map(|(f, r)| f.abs() / r)
                .fold(0.0, f64::max);
            if worst == 0.0 {
                1.0 / mean
            } else {
                worst / (0.1 * size)
            }
        }
        StiffnessScale::Mean(v) | StiffnessScale::RuleOfThumb { size: v } => {
            return Err(StiffnessError::InvalidOption {
                field: "scale",
                value: v,
            });
        }
    };
    let mut k: Vec<f64> = ratios.iter().map(|r| r * base).collect();
    k.extend(set.angular.iter().map(|a| a.stiffness));
    set.set_stiffnesses_keep_forces(&k)?;
    // Step 3: K = s·Ks_lin + Ks_ang + Kp ≻ 0 with margin. Kp is fixed by the forces.
    let g = set.stiffness(&o.center)?;
    let mut lin = set.clone();
    lin.angular.clear();
    let ks_lin = lin.stiffness(&o.center)?.ks;
    let fixed = g.kp + g.kc + (g.ks - ks_lin);
    let sc = required_scale(&ks_lin, &fixed, o.margin, dof);
    let angular_scale = sc.max(1.0);
    if angular_scale > 1.0 {
        let mut k2: Vec<f64> = k[..nl].iter().map(|v| v * angular_scale).collect();
        k2.extend(set.angular.iter().map(|a| a.stiffness));
        set.set_stiffnesses_keep_forces(&k2)?;
    }
    let stiffness = set.stiffness(&o.center)?;
    Ok(SynthesisVerdict::Synthesized(SynthesisResult {
        springs: set,
        stiffness,
        angular_scale,
    }))
}

/// Smallest `s` with `s·A + B ⪰ margin·s·A` on the `dof`-dimensional block, `A ⪰ 0` of full rank
/// there: `s = λ_max(−A^{-½} B A^{-½}) / (1 − margin)`.
fn required_scale(a: &Matrix6<f64>, b: &Matrix6<f64>, margin: f64, dof: usize) -> f64 {
    const P: [usize; 3] = [0, 1, 5];
    let pick = |m: &Matrix6<f64>| -> DMatrix<f64> {
        if dof == 3 {
            DMatrix::from_fn(3, 3, |r, c| m[(P[r], P[c])])
        } else {
            DMatrix::from_fn(6, 6, |r, c| m[(r, c)])
        }
    };
    let (a, b) = (pick(a), pick(b));
    let e = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let lmax = e.eigenvalues.max();
    let inv_sqrt: DMatrix<f64> = DMatrix::from_fn(dof, dof, |r, c| {
        (0..dof)
            .map(|i| {
                let l = e.eigenvalues[i].max(1e-12 * lmax);
                e.eigenvectors[(r, i)] * e.eigenvectors[(c, i)] / l.sqrt()
            })
            .sum::<f64>()
    });
    let m = &inv_sqrt * (-b) * &inv_sqrt;
    let mu = SymmetricEigen::new((&m + m.transpose()) * 0.5)
        .eigenvalues
        .max();
    mu / (1.0 - margin)
}

/// Algorithm 3.1 (§3.2.3) for planar springs given as `(tip p, direction k̂, preload f)`, the
/// preloads being equilibrium forces along the lines of action (step 1, e.g. from
/// [`crate::equilibrium`]; `f > 0` pushes). Each spring's tip sticks (`Stick`) or slides
/// (`Slide`) as given by `motion`. O(n): step 2 in closed form
/// ([`super::compliance_polygon_contains`]; an LP only within rounding of the boundary of
/// `Q_G`).
pub fn synthesize_2d(
    springs: &[(Vector2<f64>, Vector2<f64>, f64)],
    motion: TipMotion,
    options: &SynthesisOptions,
) -> Result<SynthesisVerdict, StiffnessError> {
    let mut set = SpringSet::default();
    for (i, (p, k, f)) in springs.iter().enumerate() {
        if !f.is_finite() {
            return Err(StiffnessError::NonFinite {
                what: "preload",
                index: i,
            });
        }
        let mut s = LinearSpring::planar(*p, *k, 1.0, *f, motion).map_err(|e| match e {
            StiffnessError::NonUnitDirection { norm, .. } => {
                StiffnessError::NonUnitDirection { index: i, norm }
            }
            StiffnessError::NonFinite { what, .. } => StiffnessError::NonFinite { what, index: i },
            e => e,
        })?;
        s.contact = Some(i);
        set.linear.push(s);
    }
    if options.center.z != 0.0 {
        return Err(StiffnessError::NotPlanar { index: 0 });
    }
    synthesize(set, options)
}

/// The 3D counterpart of Algorithm 3.1 (§3.3.2, Cor. 3.7): contacts with equilibrium forces
/// (step 1, [`crate::equilibrium::solve`]) become normal/tangential springs in the contact frames
/// (and angular springs for soft fingers), stiffness ratios put the compliance centre at
/// `options.center` (LP of Eq. 3.39), then the angular check rescales.
pub fn synthesize_3d(
    contacts: &[PointContact],
    forces: &[ContactForce],
    options: &SynthesisOptions,
) -> Result<SynthesisVerdict, StiffnessError> {
    if !(options.torsional.is_finite() && options.torsional > 0.0) {
        return Err(StiffnessError::InvalidOption {
            field: "torsional",
            value: options.torsional,
        });
    }
    let ks: Vec<_> = contacts
        .iter()
        .map(|_| ContactStiffness::isotropic(1.0, options.torsional))
        .collect();
    let set = SpringSet::from_contacts(contacts, forces, &ks)?;
    synthesize(set, options)
}

/// Spring directions offered to the desired-stiffness QP at each contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpringLayout {
    /// The contact-frame springs `(n, t₁, t₂)` (plus the torsion spring of soft fingers): the
    /// thesis' unknowns `kᵢ` of Eq. 3.37.
    Aligned,
    /// Free orientation (active stiffness, Fig. 3.7): every hard/soft contact's Cartesian
    /// stiffness is `k_min I` plus a sum of 2×2 positive semi-definite blocks on the coordinate
    /// planes of two frames (the contact frame, and a frame aligned with the line from the
    /// reference point to the contact) — second-order cones, an inner approximation of the 3×3
    /// PSD cone that is exact for any stiffness acting in one such plane. The result is
    /// re-diagonalized into three perpendicular springs (the thesis' "three perpendicular linear
    /// springs" with free orientation, §3.3.3).
    Oriented,
}

/// Desired stiffness problem (§3.3.3, Eq. 3.37).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesiredStiffness {
    /// Desired `K` (symmetric positive definite), about `reference`.
    pub k: Matrix6<f64>,
    /// Reference point of `k`, in O.
    pub reference: Point3<f64>,
    /// Object size `L` for the normalized least squares `‖T(K − K_des)T‖_F`, m.
    pub size: f64,
    /// Minimum stiffness of every spring, N/m (N·m/rad for torsion); > 0.
    pub k_min: f64,
    /// Include the fixed `Kp` of the contact forces in the fit (exact: `Kp` does not depend on
    /// the stiffnesses); otherwise fit `Ks` alone as the thesis does.
    pub include_kp: bool,
    /// Impose `K_c = 0` about `reference` exactly (compliance centre there), not just in the
    /// least-squares sense.
    pub exact_center: bool,
    /// Directions offered.
    pub layout: SpringLayout,
}

/// Reachability of one entry `(row, col)` of the upper triangle of `K̃`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParameterReach {
    /// The entry can be changed alone (its unit matrix is in the span of the springs' dyads).
    Independent,
    /// It moves only together with other entries.
    Coupled,
    /// No spring affects it.
    Unreachable,
}

/// Result of [`desired_stiffness`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesiredStiffnessResult {
    /// The springs (compressions from the contact forces, `σ₀ = −F·k̂/k`).
    pub springs: SpringSet,
    /// `K` of the springs about the reference.
    pub stiffness: GraspStiffness,
    /// `‖T(K − K_des)T‖_F`, N/m (with `Kp` if `include_kp`, else of `Ks`).
    pub residual: f64,
    /// `residual / ‖T K_des T‖_F`.
    pub relative_residual: f64,
    /// The minimized residual `‖W T(K − K_des)T W‖_F`, `W = (T K_des T)^{-½}` (dimensionless):
    /// the error of each entry relative to the desired stiffness of its two coordinates
    /// (`ΔKᵢⱼ / √(K_des,ii K_des,jj)` when `K_des` is diagonal). Independent of the object size
    /// `L`, of the units and of the reference point. Below 1 (in the spectral norm, which the
    /// Frobenius norm bounds) the fit is positive definite.
    pub weighted_residual: f64,
    /// The part of `weighted_residual` no stiffnesses remove, not even negative ones: the
    /// component of the target outside the span of the springs' dyads (a lower bound on
    /// `weighted_residual` before any step-3 rescaling). The rest is the price of `k ≥ k_min`
    /// and of the exact compliance centre.
    pub unreachable_residual: f64,
    /// Rank of the map from the decision variables to the 21 entries of `K̃` (≤ 20: `tr K_c ≡ 0`).
    pub rank: usize,
    /// Reachability of the 21 upper-triangle entries `(i, j)`, `i ≤ j`, row-major, by the span
    /// of the springs' dyads (positivity and the exact centre not considered).
    pub reach: Vec<((usize, usize), ParameterReach)>,
    /// The `21 − rank` directions of `K̃` (symmetric, unit Frobenius norm, orthogonal to every
    /// change the springs can make in the inner product of `weighted_residual`) no spring
    /// reaches. Always contains the `tr K_c` direction (§3.3.3), so never empty.
    pub unreachable: Vec<Matrix6<f64>>,
    /// Whether the least-squares fit was not positive definite and was refitted under
    /// `K̃ ⪰ μ K̃_des` ([`DESIRED_STABILITY_MARGIN`]) (the residual is then the least among such fits,
    /// within the second-order-cone approximation).
    pub stability_constrained: bool,
    /// Factor (≥ 1) by which all stiffnesses were scaled after the fit to make `K` positive
    /// definite with margin ½ against `Kp` (Algorithm 3.1 step 3), when even the constrained
    /// refit was infeasible; 1 otherwise.
    pub stability_scale: f64,
}

/// Stability margin μ of the desired-stiffness fit: a least-squares fit whose `K̃` is not
/// positive definite is refitted under `W K̃ W ⪰ μ I` (`K̃ ⪰ μ K̃_des`: every motion resisted
/// at least a tenth as much as desired).
pub const DESIRED_STABILITY_MARGIN: f64 = 0.1;
const STABILITY_MARGIN: f64 = DESIRED_STABILITY_MARGIN;
/// Iteration cap of the SVDs (nalgebra's unbounded `svd` loops forever on NaN).
pub(crate) const SVD_MAX_ITER: usize = 10_000;
/// Smallest violation of the exact-centre rows (relative to their largest right-hand side)
/// that makes a centre unreachable when the fit's solver stalls.
const CENTER_TOL: f64 = 1e-6;
/// Coupling entries of a spring's dyad below this fraction of the dyad's norm (in `K̃`) are
/// round-off and do not enter the exact-centre rows.
const CENTER_ROUNDOFF: f64 = 1e-12;

/// Fixed-magnitude dyad basis index → (row, col) of the upper triangle with Frobenius weights.
pub(super) fn upper() -> impl Iterator<Item = (usize, usize, f64)> {
    (0..6).flat_map(|i| {
        (i..6).map(move |j| {
            (
                i,
                j,
                if i == j {
                    1.0
                } else {
                    std::f64::consts::SQRT_2
                },
            )
        })
    })
}

/// Stiffnesses `k ≥ k_min` whose `K` is closest to a desired PD `K_des` (§3.3.3, Eq. 3.37) by
/// constrained least squares, with `Kp` of the contact forces as a fixed offset when asked,
/// optionally with an exact compliance centre at the reference. Reports the residual, the part
/// of it no springs can remove, the unreachable directions and which of the free parameters the
/// springs reach.
///
/// The residual is relative: `‖W (K̃ − K̃_des) W‖_F` with `W = K̃_des^{-½}`, i.e. each entry's
/// error over the desired stiffness of its two coordinates, so a 31 N/m rotational entry weighs
/// as much as a 300 N/m translational one. The residual of a given `K` is thereby independent of
/// the object size `L`, of the unit of length and of the reference point (each a congruence of
/// `K`, which cancels), and so are the fitted springs under a change of `L` or of units.
/// The fit is a Clarabel SOCP, `min t` with `‖U_rᵀ(M x − b)‖ ≤ t`, on the range `U_r` of the
/// (column-normalized) spring map `M`; the component of the target outside that range is the
/// unreachable floor. If the least-squares `K` is not positive definite, the fit is redone with
/// `K̃ ⪰ μ K̃_des` (μ = [`DESIRED_STABILITY_MARGIN`], scaled-diagonally-dominant cones in the
/// eigenbasis of the first fit); only if that is infeasible are all stiffnesses scaled up as in
/// Algorithm 3.1 step 3. Complexity: one or two small SOCPs (O(n) variables), an SVD of a
/// 21 × O(n) matrix.
pub fn desired_stiffness(
    contacts: &[PointContact],
    forces: &[ContactForce],
    desired: &DesiredStiffness,
) -> Result<DesiredStiffnessResult, StiffnessError> {
    fit_desired(contacts, forces, desired, true).map(|r| r.0)
}

/// [`desired_stiffness`]; `fast`: try the closed-form least-norm solution before the SOCP.
/// Also says whether that solution was taken.
///
/// The phases (§3.3.3): check the input ([`check_desired`]); set up the weighted least squares
/// of Eq. 3.37 with its exact-centre rows of Eq. 3.38 ([`FitProblem::new`]); solve it, in
/// closed form or as an SOCP ([`FitProblem::first_fit`]); refit under a stability constraint
/// if `K` is not positive definite ([`FitProblem::stability_refit`]); turn the fit into three
/// perpendicular springs per contact ([`FitProblem::contact_stiffnesses`]); rescale as in
/// Algorithm 3.1 step 3 if still unstable ([`rescale_for_stability`]); report the residuals
/// and the reach ([`FitProblem::report`]).
fn fit_desired(
    contacts: &[PointContact],
    forces: &[ContactForce],
    desired: &DesiredStiffness,
    fast: bool,
) -> Result<(DesiredStiffnessResult, bool), StiffnessError> {
    check_desired(contacts, forces, desired)?;
    let p = FitProblem::new(contacts, forces, desired)?;
    let least = p.least_norm(fast);
    let took_fast = least.is_some();
    let x1 = p.first_fit(least)?;
    let (x, stability_refit) = p.stability_refit(x1);
    let ks = p.contact_stiffnesses(&x);
    let (springs, stiffness, stability_scale) =
        rescale_for_stability(contacts, forces, &ks, &desired.reference, desired.size)?;
    let result = p.report(springs, stiffness, stability_refit, stability_scale)?;
    Ok((result, took_fast))
}

/// Validates the desired-stiffness problem: `K_des` finite, symmetric and positive definite
/// (§3.3.3: a desired stiffness is a stable one, Thm. 3.2), `k_min > 0`, one force per contact.
fn check_desired(
    contacts: &[PointContact],
    forces: &[ContactForce],
    desired: &DesiredStiffness,
) -> Result<(), StiffnessError> {
    let q = desired.reference;
    let kd = desired.k;
    if !kd.iter().all(|v| v.is_finite()) || !q.coords.iter().all(|v| v.is_finite()) {
        return Err(StiffnessError::NonFinite {
            what: "desired stiffness",
            index: 0,
        });
    }
    let asym = (kd - kd.transpose()).norm() / kd.norm().max(1e-300);
    let (ev, _) = sorted_eigen(&DMatrix::from_column_slice(
        6,
        6,
        ((kd + kd.transpose()) * 0.5).as_slice(),
    ));
    let min_ev = SymmetricEigen::new((kd + kd.transpose()) * 0.5)
        .eigenvalues
        .min();
    if asym > 1e-9 || ev[0] <= 0.0 || min_ev <= 0.0 {
        return Err(StiffnessError::NotPositiveDefinite {
            min_eigenvalue: min_ev,
            asymmetry: asym,
        });
    }
    if !(desired.k_min.is_finite() && desired.k_min > 0.0) {
        return Err(StiffnessError::InvalidStiffness {
            index: 0,
            stiffness: desired.k_min,
        });
    }
    if forces.len() != contacts.len() {
        return Err(StiffnessError::DimensionMismatch {
            what: "forces",
            expected: contacts.len(),
            got: forces.len(),
        });
    }
    Ok(())
}

/// A row `a·x = b` (or `a·x ≥ b`) of the fit's SOCP: sparse coefficients and right-hand side.
type Row = (Vec<(usize, f64)>, f64);

/// Weight of the SOCP's strictly convex tie-break `½ε‖x‖²` (see [`FitProblem::solve`]).
const TIE_BREAK: f64 = 1e-8;

/// `J = [I, −[r]×]`: the displacement of a point at `r` from the reference under `x = (d, δ)`;
/// a Cartesian stiffness `E` at the contact is `Jᵀ E J` about the reference (Eq. 3.30).
pub(super) fn contact_jacobian(r: &Vector3<f64>) -> nalgebra::Matrix3x6<f64> {
    let mut j = nalgebra::Matrix3x6::zeros();
    j.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    j.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-crate::screw::skew(r)));
    j
}

/// One spring weight of the fit: `(contact, K-matrix of the variable, its Cartesian 3×3 at the
/// contact or None for torsion)`.
type Column = (usize, Matrix6<f64>, Option<Matrix3<f64>>);

/// The unknowns of Eq. 3.37 as dyads: per spring weight, its `K` (about the reference) and its
/// Cartesian 3×3 at the contact.
struct SpringColumns {
    /// The spring weights.
    cols: Vec<Column>,
    /// The plane blocks `[a, b, c]` (column indices) of the oriented layout.
    socs: Vec<[usize; 3]>,
    /// Per contact, the frames of its plane blocks (oriented layout; empty otherwise).
    contact_frames: Vec<Vec<Matrix3<f64>>>,
}

/// The dyads offered at the contacts (§3.3.3, Eq. 3.37): aligned — the contact-frame springs
/// `(n, t₁, t₂)`, the thesis' unknowns `kᵢ`; oriented (active stiffness, Fig. 3.7) — per
/// contact and per frame (contact frame, and a frame whose first axis points from the reference
/// to the contact), three 2×2 PSD plane blocks `[[a, b], [b, c]] ⪰ 0 ⇔ ‖(2b, a − c)‖ ≤ a + c`
/// (second-order cones): the sum is an exact parametrization of the scaled-diagonally-dominant
/// cone in each frame. Frictionless contacts offer their normal, soft fingers also the torsion
/// spring (Eq. 3.25).
fn spring_columns(
    contacts: &[PointContact],
    q: &Point3<f64>,
    layout: SpringLayout,
) -> SpringColumns {
    let mut cols: Vec<Column> = Vec::new();
    let mut socs: Vec<[usize; 3]> = Vec::new();
    let mut contact_frames: Vec<Vec<Matrix3<f64>>> = vec![Vec::new(); contacts.len()];
    for (i, c) in contacts.iter().enumerate() {
        let n = c.n.into_inner();
        let (t1, t2) = c.tangents();
        let r = c.p - q;
        let j = contact_jacobian(&r);
        let mut push = |e: Matrix3<f64>| -> usize {
            cols.push((i, j.transpose() * e * j, Some(e)));
            cols.len() - 1
        };
        match (c.model, layout) {
            (ContactModel::Frictionless, _) => {
                push(n * n.transpose());
            }
            (_, SpringLayout::Aligned) => {
                for d in [n, t1, t2] {
                    push(d * d.transpose());
                }
            }
            (_, SpringLayout::Oriented) => {
                let mut frames = vec![Matrix3::from_columns(&[n, t1, t2])];
                if r.norm() > 0.0 {
                    let rh = r.normalize();
                    let (u1, u2) = crate::contact::tangent_basis(&rh);
                    let radial = Matrix3::from_columns(&[rh, u1, u2]);
                    // The same axes (up to order and sign) give the same blocks: skip. Then
                    // |F₁ᵀF₂| is a permutation matrix, so every entry is 0 or 1.
                    let same = (frames[0].transpose() * radial)
                        .iter()
                        .all(|v| v.abs() < 1e-12 || (v.abs() - 1.0).abs() < 1e-12);
                    if !same {
                        frames.push(radial);
                    }
                }
                contact_frames[i] = frames.clone();
                for f in frames {
                    for (x, y) in [(0, 1), (0, 2), (1, 2)] {
                        let u = f.column(x).into_owned();
                        let v = f.column(y).into_owned();
                        let ia = push(u * u.transpose());
                        let ib = push(u * v.transpose() + v * u.transpose());
                        let ic = push(v * v.transpose());
                        socs.push([ia, ib, ic]);
                    }
                }
            }
        }
        if let ContactModel::SoftFinger { .. } = c.model {
            let s = Vector6::new(0.0, 0.0, 0.0, n.x, n.y, n.z);
            cols.push((i, s * s.transpose(), None));
        }
    }
    SpringColumns {
        cols,
        socs,
        contact_frames,
    }
}

/// The fit variables, the columns of the least-squares residual.
struct FitVariables {
    /// `K` (about the reference) per unit of each fit variable.
    fit_dy: Vec<Matrix6<f64>>,
    /// Solver variable of each fit variable.
    fit_var: Vec<usize>,
    /// Contact of each fit variable and its Cartesian 3×3 per unit (None: torsion).
    fit_cart: Vec<(usize, Option<Matrix3<f64>>)>,
    /// `(w, first coordinate, coords)`: plane-block weight `w` enters the coordinates of its
    /// contact's Cartesian stiffness with these coefficients.
    links: Vec<(usize, usize, [f64; 6])>,
    /// Per oriented contact, its first coordinate fit variable.
    coord_base: Vec<Option<usize>>,
    /// Number of coordinate fit variables.
    n_coord: usize,
}

/// Fit variables of the columns (Eq. 3.37): a contact with oriented springs contributes the six
/// coordinates of its Cartesian stiffness `E` (dyads `JᵀB_kJ`), its eighteen plane-block
/// weights entering only through the sparse link `E = Σ w e` (so the dense least-squares block
/// is 6 wide per contact, not 18); every other spring its own weight.
fn fit_variables(
    contacts: &[PointContact],
    q: &Point3<f64>,
    layout: SpringLayout,
    columns: &SpringColumns,
) -> FitVariables {
    let SpringColumns { cols, socs, .. } = columns;
    let m = cols.len();
    let mut fit_dy: Vec<Matrix6<f64>> = Vec::new();
    let mut fit_var: Vec<usize> = Vec::new(); // solver variable of each fit variable
    // Contact of each fit variable and its Cartesian 3×3 per unit (None: torsion).
    let mut fit_cart: Vec<(usize, Option<Matrix3<f64>>)> = Vec::new();
    let mut links: Vec<(usize, usize, [f64; 6])> = Vec::new(); // (w, first coordinate, coords)
    let mut coord_base: Vec<Option<usize>> = vec![None; contacts.len()];
    let mut n_coord = 0;
    for (c, (i, dy, e)) in cols.iter().enumerate() {
        match (layout, e) {
            (SpringLayout::Oriented, Some(e)) if !socs.is_empty() && in_any_soc(socs, c) => {
                let base = match coord_base[*i] {
                    Some(bi) => bi,
                    None => {
                        let j = contact_jacobian(&(contacts[*i].p - q));
                        let bi = fit_dy.len();
                        for (x, y) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)] {
                            let mut bk = Matrix3::zeros();
                            bk[(x, y)] = 1.0;
                            bk[(y, x)] = 1.0;
                            fit_dy.push(j.transpose() * bk * j);
                            fit_var.push(m + 1 + n_coord);
                            fit_cart.push((*i, Some(bk)));
                            n_coord += 1;
                        }
                        coord_base[*i] = Some(bi);
                        bi
                    }
                };
                let co = [
                    e[(0, 0)],
                    e[(1, 1)],
                    e[(2, 2)],
                    e[(0, 1)],
                    e[(0, 2)],
                    e[(1, 2)],
                ];
                links.push((c, base, co));
            }
            _ => {
                fit_dy.push(*dy);
                fit_var.push(c);
                fit_cart.push((*i, *e));
            }
        }
    }
    FitVariables {
        fit_dy,
        fit_var,
        fit_cart,
        links,
        coord_base,
        n_coord,
    }
}

/// The weighted spring map of a fit, [`scaled_spring_map`].
struct ScaledSpringMap {
    /// `M`, 21 × fit variables, unit-norm columns.
    mm: DMatrix<f64>,
    /// Column norms of the fit variables.
    fscale: Vec<f64>,
    /// Scales of the spring weights.
    wscale: Vec<f64>,
}

/// The weighted spring map `M` (21 × fit variables) with unit-norm columns, the column norms
/// `fscale` of the fit variables and `wscale` of the spring weights. The variables
/// `x = c·(stiffness)` are dimensionless (the part of the weighted target a dyad covers), so the
/// solver sees O(1) data whatever the units. The same for the plane-block weights `w`, by their
/// own dyads.
fn scaled_spring_map(
    vars: &FitVariables,
    cols: &[Column],
    white: &Whitening,
    l: f64,
) -> Result<ScaledSpringMap, StiffnessError> {
    let m = cols.len();
    let nf = vars.fit_dy.len();
    let mut mm = DMatrix::zeros(21, nf);
    let mut fscale = vec![0.0; nf];
    for (f, dy) in vars.fit_dy.iter().enumerate() {
        let v = white.vec(&normalize(dy, l)?);
        let nv = v.norm();
        // A dyad JᵀeJ with e ≠ 0 is never zero (J has full row rank).
        debug_assert!(nv > 0.0);
        fscale[f] = nv;
        mm.set_column(f, &(v / nv));
    }
    let mut wscale = vec![0.0; m];
    for (f, &v) in vars.fit_var.iter().enumerate() {
        if v < m {
            wscale[v] = fscale[f];
        }
    }
    for &(c, _, _) in &vars.links {
        wscale[c] = white.vec(&normalize(&cols[c].1, l)?).norm();
    }
    Ok(ScaledSpringMap { mm, fscale, wscale })
}

/// The range and null space of the spring map (an SVD): what stiffnesses can reach of the
/// 21 entries of `K̃` (§3.3.3: at most 20, `tr K_c ≡ 0`), and the least-squares data projected
/// on the range.
struct SpringRange {
    /// Left singular vectors (21 × 21).
    u_full: DMatrix<f64>,
    /// Right singular vectors, transposed.
    v_t: DMatrix<f64>,
    /// Singular values.
    singular_values: nalgebra::DVector<f64>,
    /// Indices of the singular values above 1e-9 σ_max.
    range: Vec<usize>,
    /// `range.len()`.
    rank: usize,
    /// The null space `U_n` (21 × (21 − rank)).
    u_n: DMatrix<f64>,
    /// `‖U_nᵀ b‖`: the floor no stiffnesses remove.
    unreachable_residual: f64,
    /// `U_rᵀ M`.
    rm: DMatrix<f64>,
    /// `U_rᵀ b`.
    rb: nalgebra::DVector<f64>,
}

impl SpringRange {
    /// Range of the spring map: left singular vectors of `M` with σ > 1e-9 σ_max (`M` padded
    /// with zero columns to at least 21, so that `U` is square and also spans the complement).
    /// `‖M x − b‖² = ‖U_rᵀ(M x − b)‖² + ‖U_nᵀ b‖²`: the second term is the floor no
    /// stiffnesses, even negative ones, remove; the solver sees the rank-sized first term only.
    fn new(mm: &DMatrix<f64>, b: &nalgebra::DVector<f64>) -> Result<Self, StiffnessError> {
        let nf = mm.ncols();
        let svd = if nf >= 21 {
            mm.clone()
        } else {
            mm.clone().resize_horizontally(21, 0.0)
        }
        .try_svd(true, true, f64::EPSILON, SVD_MAX_ITER)
        .ok_or_else(|| StiffnessError::Solver {
            status: "SVD of the spring map did not converge (non-finite input?)".into(),
        })?;
        let (Some(u_full), Some(v_t)) = (svd.u, svd.v_t) else {
            return Err(StiffnessError::Solver {
                status: "SVD of the spring map did not converge".into(),
            });
        };
        let smax = svd.singular_values.max().max(1e-300);
        let (range, null): (Vec<usize>, Vec<usize>) =
            (0..21).partition(|&k| svd.singular_values[k] > 1e-9 * smax);
        let rank = range.len();
        let u_r = DMatrix::from_fn(21, rank, |r, k| u_full[(r, range[k])]);
        let u_n = DMatrix::from_fn(21, null.len(), |r, k| u_full[(r, null[k])]);
        let unreachable_residual = (u_n.transpose() * b).norm();
        let rm = u_r.transpose() * mm;
        let rb = u_r.transpose() * b;
        Ok(Self {
            u_full,
            v_t,
            singular_values: svd.singular_values,
            range,
            rank,
            u_n,
            unreachable_residual,
            rm,
            rb,
        })
    }
}

/// Exact centre rows (Eq. 3.38 = 0, Eq. 3.39), built once: `K_c(x) + K_c(K₀) = 0` about the
/// reference, in N/m (`K̃_c = K_c / L`), each row scaled to unit largest coefficient.
/// `tr K_c ≡ 0` for any springs (§3.3.3), so the (z, z) entry follows from the other two
/// diagonal ones and is left out (a redundant row). [`StiffnessError::UnreachableCenter`] if no
/// spring moves a coupling entry that `K₀` has.
fn exact_center_rows(
    vars: &FitVariables,
    fscale: &[f64],
    k0: &Matrix6<f64>,
    kdn: &Matrix6<f64>,
    l: f64,
) -> Result<Vec<Row>, StiffnessError> {
    let fit_dy = &vars.fit_dy;
    let fit_var = &vars.fit_var;
    let mut center_rows: Vec<Row> = Vec::new();
    // A coupling entry at round-off of its dyad is zero: a spring whose line of action
    // passes through the reference (p × n ≈ 1e-18 m from the face geometry) has none. Kept,
    // it would be rescaled to a unit coefficient below and turn noise into a constraint.
    let dy_norm: Vec<f64> = fit_dy
        .iter()
        .map(|dy| normalize(dy, l).map(|d| d.norm()))
        .collect::<Result<_, _>>()?;
    for i in 0..3 {
        for j in 3..6 {
            if (i, j) == (2, 5) {
                continue;
            }
            let row: Vec<(usize, f64)> = fit_dy
                .iter()
                .enumerate()
                .filter_map(|(f, dy)| {
                    let v = dy[(i, j)] / (l * fscale[f]);
                    ((dy[(i, j)] / l).abs() > CENTER_ROUNDOFF * dy_norm[f])
                        .then_some((fit_var[f], v))
                })
                .collect();
            let rhs = -k0[(i, j)] / l;
            let big = row.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
            if big > 0.0 {
                center_rows.push((
                    row.into_iter().map(|(c, v)| (c, v / big)).collect(),
                    rhs / big,
                ));
            } else if rhs.abs() > 1e-12 * kdn.norm() {
                // No spring moves this coupling entry, and K₀ has it: no centre there.
                return Err(StiffnessError::UnreachableCenter);
            }
        }
    }
    Ok(center_rows)
}

/// Link rows `E = Σ w e` of the oriented contacts, scaled by the coordinate's column norm:
/// `g̃ − Σ coord (f/c_w) w̃ = 0`.
fn link_rows(vars: &FitVariables, fscale: &[f64], wscale: &[f64], m: usize) -> Vec<Row> {
    let mut link_rows: Vec<Row> = (0..vars.n_coord)
        .map(|k| (vec![(m + 1 + k, 1.0)], 0.0))
        .collect();
    for &(c, base, co) in &vars.links {
        for (k, v) in co.iter().enumerate() {
            if *v != 0.0 {
                let f = base + k;
                link_rows[vars.fit_var[f] - m - 1]
                    .0
                    .push((c, -v * fscale[f] / wscale[c]));
            }
        }
    }
    link_rows
}

/// The desired-stiffness fit (§3.3.3, Eq. 3.37) set up: weighted target, spring map, its range,
/// and the constraint rows; solved by [`FitProblem::solve`].
struct FitProblem<'a> {
    contacts: &'a [PointContact],
    desired: &'a DesiredStiffness,
    /// `K̃_des`.
    kdn: Matrix6<f64>,
    white: Whitening,
    columns: SpringColumns,
    vars: FitVariables,
    /// Number of spring weights (the objective variable `t` is number `m`).
    m: usize,
    /// Number of fit variables.
    nf: usize,
    /// Number of solver variables without the stability cut.
    nvar: usize,
    fscale: Vec<f64>,
    wscale: Vec<f64>,
    /// The weighted target `vec(W (K̃_des − K̃₀) W)`.
    b: nalgebra::DVector<f64>,
    span: SpringRange,
    center_rows: Vec<Row>,
    link_rows: Vec<Row>,
    /// `W K̃ W` of the full model (Kp always included: stability is a property of `K`) at the
    /// base springs.
    kfull0w: Matrix6<f64>,
    /// The unit columns of `M` as matrices.
    fit_cols: Vec<Matrix6<f64>>,
}

impl<'a> FitProblem<'a> {
    /// Base springs at `k_min` (aligned frames) give `K₀`; each decision variable adds a dyad
    /// (Eq. 3.37). Weighted least squares (see [`desired_stiffness`]): every matrix `X` enters
    /// through `vec(W X̃ W)`, `W = K̃_des^{-½}`, on the √2-weighted upper triangle, so that the
    /// Euclidean norm of the vector is the Frobenius norm of the matrix.
    fn new(
        contacts: &'a [PointContact],
        forces: &[ContactForce],
        desired: &'a DesiredStiffness,
    ) -> Result<Self, StiffnessError> {
        let q = desired.reference;
        let l = desired.size;
        let kdn = normalize(&desired.k, l)?;
        let base_ks: Vec<_> = contacts
            .iter()
            .map(|_| ContactStiffness::isotropic(desired.k_min, desired.k_min))
            .collect();
        let base = SpringSet::from_contacts(contacts, forces, &base_ks)?;
        let g0 = base.stiffness(&q)?;
        let k0 = if desired.include_kp { g0.k } else { g0.ks };
        let columns = spring_columns(contacts, &q, desired.layout);
        let m = columns.cols.len();
        let white = Whitening::new(&kdn)?;
        let k0n = normalize(&k0, l)?;
        let b = white.vec(&(kdn - k0n));
        let vars = fit_variables(contacts, &q, desired.layout, &columns);
        let nf = vars.fit_dy.len();
        let nvar = m + 1 + vars.n_coord;
        let ScaledSpringMap { mm, fscale, wscale } =
            scaled_spring_map(&vars, &columns.cols, &white, l)?;
        let span = SpringRange::new(&mm, &b)?;
        let center_rows = if desired.exact_center {
            exact_center_rows(&vars, &fscale, &k0, &kdn, l)?
        } else {
            Vec::new()
        };
        let link_rows = link_rows(&vars, &fscale, &wscale, m);
        let kfull0w = white.w * normalize(&g0.k, l)? * white.w;
        let fit_cols: Vec<Matrix6<f64>> =
            (0..nf).map(|f| unvec(&mm.column(f).into_owned())).collect();
        Ok(Self {
            contacts,
            desired,
            kdn,
            white,
            columns,
            vars,
            m,
            nf,
            nvar,
            fscale,
            wscale,
            b,
            span,
            center_rows,
            link_rows,
            kfull0w,
            fit_cols,
        })
    }

    /// One solve of the SOCP `min t + ½ε‖x‖²  s.t.  ‖U_rᵀ(M x − b)‖ ≤ t`, with the exact-centre
    /// and link rows as equalities and the springs' cones. Minimizing the norm (not its square)
    /// keeps the solver's tolerance on the residual itself. `K` is fixed by `M x` (a bijection
    /// onto the 21 entries), so the optimal `K` is unique; the fit variables `x` are not when
    /// the rank is below their count (contacts whose dyads overlap, `tr K_c ≡ 0`), and the
    /// strictly convex tie-break picks the least-norm `x`. The springs depend on `x` only (each
    /// contact's Cartesian stiffness; the split of an oriented contact among its plane blocks
    /// is immaterial). It moves the weighted residual by at most `½ε‖x‖²` (`x = O(1)` per
    /// active dyad).
    ///
    /// `cut` = `(V, μ)`: also require `Vᵀ W K̃(x) W V − μ I` to be a sum of 2×2 PSD blocks on
    /// the coordinate planes ([`FitProblem::add_stability_cut`]). `None` if infeasible.
    ///
    /// `relax`: instead of the fit, the smallest violation `s` of the exact-centre rows,
    /// `|row·x − rhs| ≤ s` (always feasible), under the same spring constraints: decides whether
    /// the centre is reachable when the fit's solver neither solves nor certifies infeasibility.
    fn solve(
        &self,
        cut: Option<(&Matrix6<f64>, f64)>,
        relax: bool,
    ) -> Result<Option<Vec<f64>>, StiffnessError> {
        let (m, nvar, nf, rank) = (self.m, self.nvar, self.nf, self.span.rank);
        let (rm, rb) = (&self.span.rm, &self.span.rb);
        let fit_var = &self.vars.fit_var;
        let t = m;
        let nb = if cut.is_some() { 45 } else { 0 };
        let slack = nvar + nb;
        let mut qp = Conic::new(nvar + nb + usize::from(relax));
        if relax {
            qp.linear(slack, 1.0);
        } else {
            qp.linear(t, 1.0);
            for &v in fit_var {
                qp.quad(v, v, TIE_BREAK);
            }
        }
        let mut cone = Vec::with_capacity(rank + 1);
        cone.push((vec![(t, 1.0)], 0.0));
        for r in 0..rank {
            let row: Vec<(usize, f64)> = (0..nf)
                .filter_map(|f| (rm[(r, f)] != 0.0).then_some((fit_var[f], rm[(r, f)])))
                .collect();
            cone.push((row, -rb[r]));
        }
        qp.soc(cone);
        let mut eqs = if relax {
            for (row, rhs) in &self.center_rows {
                let mut up = row.clone();
                up.push((slack, 1.0));
                qp.ge(up, *rhs);
                let mut down: Vec<(usize, f64)> = row.iter().map(|&(c, v)| (c, -v)).collect();
                down.push((slack, 1.0));
                qp.ge(down, -*rhs);
            }
            Vec::new()
        } else {
            self.center_rows.clone()
        };
        eqs.extend(self.link_rows.iter().cloned());
        qp.eq(eqs);
        if let Some((v, mu)) = cut {
            self.add_stability_cut(&mut qp, v, mu);
        }
        self.add_spring_cones(&mut qp);
        Ok(match qp.solve()? {
            Outcome::Solved { x, .. } => Some(x),
            Outcome::Infeasible { .. } => None,
        })
    }

    /// The stability cut of the refit (Algorithm 3.1 step 3 inside the fit, Thm. 3.2):
    /// `Vᵀ W K̃(x) W V − μ I` equals a sum of 2×2 PSD blocks `[[p, q], [q, r]]` on the 15
    /// coordinate planes (45 extra variables from `nvar`): scaled diagonally dominant, an inner
    /// approximation of `W K̃ W ⪰ μ I` by second-order cones.
    fn add_stability_cut(&self, qp: &mut Conic, v: &Matrix6<f64>, mu: f64) {
        let (nvar, nf) = (self.nvar, self.nf);
        let fit_var = &self.vars.fit_var;
        let rot = |x: &Matrix6<f64>| v.transpose() * x * v;
        let rcols: Vec<Matrix6<f64>> = self.fit_cols.iter().map(rot).collect();
        let r0 = rot(&self.kfull0w);
        let pairs: Vec<(usize, usize)> = (0..6)
            .flat_map(|a| (a + 1..6).map(move |b| (a, b)))
            .collect();
        let var = |k: usize, e: usize| nvar + 3 * k + e; // block k: [[p, q], [q, r]]
        let mut rows = Vec::with_capacity(21);
        for a in 0..6 {
            for b in a..6 {
                let mut row: Vec<(usize, f64)> = (0..nf)
                    .filter_map(|f| {
                        let x = rcols[f][(a, b)];
                        (x != 0.0).then_some((fit_var[f], x))
                    })
                    .collect();
                for (k, &(i, j)) in pairs.iter().enumerate() {
                    if a == b && i == a {
                        row.push((var(k, 0), -1.0));
                    } else if a == b && j == a {
                        row.push((var(k, 2), -1.0));
                    } else if (i, j) == (a, b) {
                        row.push((var(k, 1), -1.0));
                    }
                }
                let rhs = if a == b { mu } else { 0.0 } - r0[(a, b)];
                rows.push((row, rhs));
            }
        }
        qp.eq(rows);
        for k in 0..15 {
            qp.soc(vec![
                (vec![(var(k, 0), 1.0), (var(k, 2), 1.0)], 0.0),
                (vec![(var(k, 1), 2.0)], 0.0),
                (vec![(var(k, 0), 1.0), (var(k, 2), -1.0)], 0.0),
            ]);
        }
    }

    /// The springs' constraints: every oriented plane block `[[a, b], [b, c]] ⪰ 0` as
    /// `‖(2b, a − c)‖ ≤ a + c` in `w = w̃ / c` (Fig. 3.7), every other weight `≥ 0` (positive
    /// stiffnesses, §3.3.3).
    fn add_spring_cones(&self, qp: &mut Conic) {
        let wscale = &self.wscale;
        let mut in_soc = vec![false; self.m];
        for [ia, ib, ic] in &self.columns.socs {
            // ‖(2b, a − c)‖ ≤ a + c in w = w̃ / c.
            let (sa, sb, sc) = (1.0 / wscale[*ia], 1.0 / wscale[*ib], 1.0 / wscale[*ic]);
            qp.soc(vec![
                (vec![(*ia, sa), (*ic, sc)], 0.0),
                (vec![(*ib, 2.0 * sb)], 0.0),
                (vec![(*ia, sa), (*ic, -sc)], 0.0),
            ]);
            in_soc[*ia] = true;
            in_soc[*ib] = true;
            in_soc[*ic] = true;
        }
        for (a, _) in in_soc.iter().enumerate().filter(|(_, s)| !**s) {
            qp.ge(vec![(a, 1.0)], 0.0);
        }
    }

    /// `W K̃ W` of the full model for a solution `x`.
    fn kfit(&self, x: &[f64]) -> Matrix6<f64> {
        let mut k = self.kfull0w;
        for (f, col) in self.fit_cols.iter().enumerate() {
            k += col * x[self.vars.fit_var[f]];
        }
        (k + k.transpose()) * 0.5
    }

    /// Added Cartesian stiffness of an oriented contact `i` for a solution `x`.
    fn cartesian(&self, x: &[f64], i: usize) -> Matrix3<f64> {
        let (m, fit_var) = (self.m, &self.vars.fit_var);
        let mut e = Matrix3::zeros();
        for (f, (ci, bk)) in self.vars.fit_cart.iter().enumerate() {
            if *ci == i
                && fit_var[f] > m
                && let Some(bk) = bk
            {
                e += bk * (x[fit_var[f]] / self.fscale[f]);
            }
        }
        e
    }

    /// Fast path, no solver: the minimum-norm least-squares `x = M⁺ b` is what the SOCP selects
    /// when no constraint is active (`t = 0`, least `‖x‖`), so if it satisfies the constraints —
    /// every direct weight ≥ 0, every oriented contact's added Cartesian stiffness diagonally
    /// dominant in one of its frames (then a sum of the plane blocks, explicitly) — it is the
    /// answer. Not with an exact centre (equality rows), nor unless `fast`.
    fn least_norm(&self, fast: bool) -> Option<Vec<f64>> {
        if self.desired.exact_center || !fast {
            return None;
        }
        let (m, fit_var, span) = (self.m, &self.vars.fit_var, &self.span);
        let mut x = vec![0.0; self.nvar];
        for &k in &span.range {
            let c = span.u_full.column(k).dot(&self.b) / span.singular_values[k];
            for (f, &v) in fit_var.iter().enumerate() {
                x[v] += c * span.v_t[(k, f)];
            }
        }
        for (f, &v) in fit_var.iter().enumerate() {
            let i = &self.vars.fit_cart[f].0;
            if v < m && x[v] < 0.0 {
                return None;
            }
            if v > m && self.vars.coord_base[*i] == Some(f) {
                let ei = self.cartesian(&x, *i);
                let tol = 1e-12 * ei.norm();
                let dd = |fr: &Matrix3<f64>| {
                    let y = fr.transpose() * ei * fr;
                    (0..3).all(|a| {
                        y[(a, a)] + tol
                            >= (0..3)
                                .filter(|&b| b != a)
                                .map(|b| y[(a, b)].abs())
                                .sum::<f64>()
                    })
                };
                if !self.columns.contact_frames[*i].iter().any(dd) {
                    return None;
                }
            }
        }
        Some(x)
    }

    /// The least-squares fit: the fast path's `least` if any, else the SOCP. When the solver
    /// stalls with an exact centre, the always-feasible relaxation decides whether the centre
    /// rows can be met at all (rows scaled to unit largest coefficient, dimensionless
    /// right-hand sides): [`StiffnessError::UnreachableCenter`] if not (Eq. 3.39).
    fn first_fit(&self, least: Option<Vec<f64>>) -> Result<Vec<f64>, StiffnessError> {
        let center_scale = self
            .center_rows
            .iter()
            .map(|r| r.1.abs())
            .fold(0.0, f64::max);
        let first = match least {
            Some(x) => Ok(Some(x)),
            None => self.solve(None, false),
        };
        let first = match first {
            // The solver stalled: with an exact centre, ask the always-feasible relaxation
            // whether the centre rows can be met at all (rows scaled to unit largest coefficient,
            // dimensionless right-hand sides).
            Err(StiffnessError::Solver { .. }) if !self.center_rows.is_empty() => {
                match self.solve(None, true) {
                    Ok(Some(xr)) if xr[xr.len() - 1] > CENTER_TOL * (1.0 + center_scale) => {
                        Ok(None)
                    }
                    _ => first,
                }
            }
            r => r,
        };
        let Some(x1) = first? else {
            return Err(StiffnessError::UnreachableCenter);
        };
        Ok(x1)
    }

    /// Stability (Algorithm 3.1 step 3, inside the fit; Thm. 3.2): if the least-squares `K` is
    /// not positive definite, refit under `W K̃ W ⪰ μ I`, in the eigenbasis of the first fit
    /// (where the SDD approximation is exact for the fit itself). The refit is an improvement,
    /// not a requirement: if its solver fails, the step-3 rescaling ([`rescale_for_stability`])
    /// still makes `K` positive definite. Returns the solution and whether it is the refit.
    fn stability_refit(&self, x1: Vec<f64>) -> (Vec<f64>, bool) {
        let e1 = SymmetricEigen::new(self.kfit(&x1));
        if e1.eigenvalues.min() <= 0.0
            && let Ok(Some(x2)) = self.solve(Some((&e1.eigenvectors, STABILITY_MARGIN)), false)
        {
            return (x2, true);
        }
        (x1, false)
    }

    /// Per-contact Cartesian stiffness of a solution `x` (from the fit variables alone: an
    /// oriented contact's split among its plane blocks does not matter), re-diagonalized into
    /// three perpendicular springs (§3.3.3; the frame right-handed, its first axis the one
    /// closest to the normal) and the torsion spring.
    fn contact_stiffnesses(&self, x: &[f64]) -> Vec<ContactStiffness> {
        let (contacts, desired) = (self.contacts, self.desired);
        let mut ks: Vec<ContactStiffness> = contacts
            .iter()
            .map(|_| ContactStiffness::isotropic(desired.k_min, desired.k_min))
            .collect();
        let mut cart: Vec<Matrix3<f64>> = contacts
            .iter()
            .map(|_| Matrix3::identity() * desired.k_min)
            .collect();
        let mut tors: Vec<f64> = vec![desired.k_min; contacts.len()];
        // From the fit variables alone (an oriented contact's split among its plane blocks does
        // not matter).
        for (f, (i, e)) in self.vars.fit_cart.iter().enumerate() {
            let v = x[self.vars.fit_var[f]] / self.fscale[f];
            match e {
                Some(e) => cart[*i] += e * v,
                None => tors[*i] += v.max(0.0),
            }
        }
        for (i, c) in contacts.iter().enumerate() {
            match c.model {
                ContactModel::Frictionless => {
                    let n = c.n.into_inner();
                    ks[i].normal = (n.transpose() * cart[i] * n)[0];
                }
                _ => {
                    let e = SymmetricEigen::new(cart[i]);
                    let mut v = e.eigenvectors;
                    // Keep the frame right-handed and the first column closest to the normal.
                    let n = c.n.into_inner();
                    let mut order = [0usize, 1, 2];
                    order.sort_by(|&a, &b2| {
                        v.column(b2)
                            .dot(&n)
                            .abs()
                            .total_cmp(&v.column(a).dot(&n).abs())
                    });
                    let cols3: Vec<Vector3<f64>> =
                        order.iter().map(|&j| v.column(j).into_owned()).collect();
                    v = Matrix3::from_columns(&cols3);
                    if v.determinant() < 0.0 {
                        v.set_column(2, &(-v.column(2)));
                    }
                    let vals: Vec<f64> = order
                        .iter()
                        .map(|&j| e.eigenvalues[j].max(desired.k_min))
                        .collect();
                    ks[i] = ContactStiffness {
                        normal: vals[0],
                        tangential: [vals[1], vals[2]],
                        torsional: tors[i],
                        frame: Some(v),
                    };
                }
            }
        }
        ks
    }

    /// The result: residuals of the final springs against `K_des` (plain, relative, weighted),
    /// the unreachable directions of `K̃` and the reach of each entry (§3.3.3).
    fn report(
        &self,
        springs: SpringSet,
        stiffness: GraspStiffness,
        stability_constrained: bool,
        stability_scale: f64,
    ) -> Result<DesiredStiffnessResult, StiffnessError> {
        let (l, kd, white, u_n) = (
            self.desired.size,
            self.desired.k,
            &self.white,
            &self.span.u_n,
        );
        let fit = if self.desired.include_kp {
            stiffness.k
        } else {
            stiffness.ks
        };
        let err = normalize(&(fit - kd), l)?;
        let residual = err.norm();
        let relative_residual = residual / self.kdn.norm();
        let weighted_residual = white.vec(&err).norm();
        // Directions no spring reaches, back in K̃ coordinates: x̃ = W Y W ⊥ range ⇒ Y = W⁻¹ x̃ W⁻¹.
        let unreachable: Vec<Matrix6<f64>> = (0..u_n.ncols())
            .map(|k| {
                let y = white.unwhiten(&unvec(&u_n.column(k).into_owned()));
                y / y.norm()
            })
            .collect();
        // Per entry: Independent iff its unit matrix E_ij is in the span (W E_ij W ⊥ every null
        // vector), Unreachable iff no dyad has the entry.
        let reach = upper()
            .map(|(i, j, _)| {
                let touched = self.columns.cols.iter().any(|(_, dy, _)| dy[(i, j)] != 0.0);
                let state = if !touched {
                    ParameterReach::Unreachable
                } else {
                    let mut e = Matrix6::zeros();
                    e[(i, j)] = 1.0;
                    e[(j, i)] = 1.0;
                    let v = white.vec(&e);
                    let out = (u_n.transpose() * &v).norm();
                    if out <= 1e-9 * v.norm() {
                        ParameterReach::Independent
                    } else {
                        ParameterReach::Coupled
                    }
                };
                ((i, j), state)
            })
            .collect();
        Ok(DesiredStiffnessResult {
            springs,
            stiffness,
            residual,
            relative_residual,
            weighted_residual,
            unreachable_residual: self.span.unreachable_residual,
            rank: self.span.rank,
            reach,
            unreachable,
            stability_constrained,
            stability_scale,
        })
    }
}

/// Algorithm 3.1 step 3 applied to the fit: the springs of `ks`; if `Kp` (fixed by the forces)
/// makes `K` indefinite (Thm. 3.2), every stiffness scaled up keeping the forces (`σ₀ ↓`);
/// `K_c` of `Ks` scales, so an exact compliance centre stays exact. Returns the springs, their
/// `K` about `q` and the scale (1 if none).
fn rescale_for_stability(
    contacts: &[PointContact],
    forces: &[ContactForce],
    ks: &[ContactStiffness],
    q: &Point3<f64>,
    l: f64,
) -> Result<(SpringSet, GraspStiffness, f64), StiffnessError> {
    let mut springs = SpringSet::from_contacts(contacts, forces, ks)?;
    let mut stiffness = springs.stiffness(q)?;
    let mut stability_scale = 1.0;
    if !matches!(stiffness.eigen(l)?.stability, Stability::Stable) {
        let sc = required_scale(&stiffness.ks, &(stiffness.kp + stiffness.kc), 0.5, 6);
        if sc.is_finite() && sc > 1.0 {
            let k: Vec<f64> = springs.stiffnesses().iter().map(|k| k * sc).collect();
            springs.set_stiffnesses_keep_forces(&k)?;
            stiffness = springs.stiffness(q)?;
            stability_scale = sc;
        }
    }
    Ok((springs, stiffness, stability_scale))
}

/// The weight of the desired-stiffness fit: `X ↦ W X W`, `W = K̃_des^{-½}`, and the vector of
/// the √2-weighted upper triangle (Euclidean norm = Frobenius norm).
struct Whitening {
    w: Matrix6<f64>,
    w_inv: Matrix6<f64>,
}

impl Whitening {
    fn new(kdn: &Matrix6<f64>) -> Result<Self, StiffnessError> {
        let e = SymmetricEigen::new((kdn + kdn.transpose()) * 0.5);
        let min = e.eigenvalues.min();
        if min.is_nan() || min <= 0.0 {
            return Err(StiffnessError::NotPositiveDefinite {
                min_eigenvalue: min,
                asymmetry: 0.0,
            });
        }
        let v = e.eigenvectors;
        let w = v * Matrix6::from_diagonal(&e.eigenvalues.map(|x| 1.0 / x.sqrt())) * v.transpose();
        let w_inv = v * Matrix6::from_diagonal(&e.eigenvalues.map(f64::sqrt)) * v.transpose();
        Ok(Self { w, w_inv })
    }

    fn vec(&self, x: &Matrix6<f64>) -> nalgebra::DVector<f64> {
        let y = self.w * x * self.w;
        nalgebra::DVector::from_iterator(21, upper().map(|(i, j, s)| s * y[(i, j)]))
    }

    fn unwhiten(&self, x: &Matrix6<f64>) -> Matrix6<f64> {
        self.w_inv * x * self.w_inv
    }
}

/// Whether weight `c` is one of a 2×2 plane block's (oriented layout).
fn in_any_soc(socs: &[[usize; 3]], c: usize) -> bool {
    socs.iter().any(|s| s.contains(&c))
}

/// Inverse of the √2-weighted upper-triangle vectorization.
fn unvec(v: &nalgebra::DVector<f64>) -> Matrix6<f64> {
    let mut x = Matrix6::zeros();
    for (r, (i, j, s)) in upper().enumerate() {
        x[(i, j)] = v[r] / s;
        x[(j, i)] = v[r] / s;
    }
    x
}

/// Whether the synthesized grasp is stable (positive definite `K̃`).
pub fn is_stable(g: &GraspStiffness, size: f64) -> Result<bool, StiffnessError> {
    Ok(matches!(g.eigen(size)?.stability, Stability::Stable))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibrium::{self, EquilibriumOptions, InternalForce};
    use crate::stiffness::SpringRole;
    use crate::stiffness::compliance::{
        compliance_center_2d, compliance_center_3d, compliance_polygon,
    };
    use proptest::prelude::*;

    type PlanarSpring = (Vector2<f64>, Vector2<f64>, f64);

    fn opts(center: Point3<f64>) -> SynthesisOptions {
        SynthesisOptions {
            center,
            scale: StiffnessScale::Mean(1000.0),
            margin: 0.5,
            torsional: 0.05,
        }
    }

    /// Four frictionless pushes on the sides of a 2a × 2b box in equilibrium: ±x pair at
    /// heights y1, y2 with force f, ±y pair at x1, x2 with force g, x2 from the moment balance
    /// f(y1 − y2) + g(x2 − x1) = 0. `None` if x2 leaves the face.
    fn box_springs(
        a: f64,
        b: f64,
        y1: f64,
        y2: f64,
        x1: f64,
        f: f64,
        g: f64,
    ) -> Option<Vec<PlanarSpring>> {
        let x2 = x1 - f * (y1 - y2) / g;
        (x2.abs() < a).then(|| {
            vec![
                (Vector2::new(a, y1), Vector2::x(), f),
                (Vector2::new(-a, y2), -Vector2::x(), f),
                (Vector2::new(x1, b), Vector2::y(), g),
                (Vector2::new(x2, -b), -Vector2::y(), g),
            ]
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]
        /// Algorithm 3.1 on random frictionless box grasps: output PD, compliance centre where
        /// asked (any centroid of the compliance polygon), forces kept (k σ₀ = f).
        #[test]
        fn algorithm_3_1_is_pd_with_requested_center(a in 0.01..0.05f64, b in 0.01..0.05f64,
                                                    y1 in -0.8..0.8f64, y2 in -0.8..0.8f64, x1 in -0.8..0.8f64,
                                                    f in 0.5..5.0f64, g in 0.5..5.0f64, slide in any::<bool>()) {
            let sp = box_springs(a, b, y1 * b, y2 * b, x1 * a, f, g);
            prop_assume!(sp.is_some() && (y1 - y2).abs() > 0.05);
            let sp = sp.unwrap();
            let motion = if slide { TipMotion::Slide } else { TipMotion::Stick };
            let set = SpringSet { linear: sp.iter().map(|(p, k, _)| LinearSpring::planar(*p, *k, 1.0, 0.0, motion).unwrap()).collect(), angular: vec![] };
            let poly = compliance_polygon(&set, Vector2::new(-0.1, -0.1), Vector2::new(0.1, 0.1)).unwrap();
            prop_assert!(!poly.cells.is_empty());
            let c = &poly.cells[0];
            let cen = c.iter().sum::<Vector2<f64>>() / c.len() as f64;
            let o = opts(Point3::new(cen.x, cen.y, 0.0));
            let SynthesisVerdict::Synthesized(r) = synthesize_2d(&sp, motion, &o).unwrap() else { panic!("synthesis failed") };
            let pk = r.stiffness.planar();
            let e = pk.eigen(0.1).unwrap();
            prop_assert_eq!(e.stability, Stability::Stable, "eigenvalues {:?}", e.values);
            let cc = compliance_center_2d(&pk).unwrap();
            prop_assert!((cc.center - cen).norm() < 1e-7, "centre {:?} vs requested {:?}", cc.center, cen);
            for (s, (_, _, f)) in r.springs.linear.iter().zip(&sp) {
                prop_assert!((s.preload() - f).abs() < 1e-9 * f, "force kept: {} vs {}", s.preload(), f);
            }
        }
    }

    #[test]
    fn angular_rescaling_stabilizes_an_inside_out_grasp() {
        // Four frictionless springs pushing outward from inside a square hole (inside-out, Kp < 0
        // for sliding tips), large forces: step 3 must scale k up, keeping f.
        let a = 0.02;
        let sp: Vec<_> = box_springs(a, a, 0.3 * a, -0.2 * a, 0.1 * a, 50.0, 50.0)
            .unwrap()
            .into_iter()
            .map(|(p, k, f)| (p, -k, f))
            .collect();
        let o = SynthesisOptions {
            scale: StiffnessScale::RuleOfThumb { size: 0.06 },
            ..opts(Point3::new(0.0, 0.0, 0.0))
        };
        // Find a reachable centre first.
        let set = SpringSet {
            linear: sp
                .iter()
                .map(|(p, k, _)| LinearSpring::planar(*p, *k, 1.0, 0.0, TipMotion::Slide).unwrap())
                .collect(),
            angular: vec![],
        };
        let poly =
            compliance_polygon(&set, Vector2::new(-0.1, -0.1), Vector2::new(0.1, 0.1)).unwrap();
        let c = &poly.cells[0];
        let cen = c.iter().sum::<Vector2<f64>>() / c.len() as f64;
        let o = SynthesisOptions {
            center: Point3::new(cen.x, cen.y, 0.0),
            ..o
        };
        let SynthesisVerdict::Synthesized(r) = synthesize_2d(&sp, TipMotion::Slide, &o).unwrap()
        else {
            panic!()
        };
        assert!(
            r.angular_scale > 1.0,
            "expected rescaling, got {}",
            r.angular_scale
        );
        let e = r.stiffness.planar().eigen(0.06).unwrap();
        assert_eq!(e.stability, Stability::Stable, "{:?}", e.values);
        // Margin: k_θ ≥ margin · (Ks)_θθ about the centre.
        let pk = r.stiffness.planar();
        assert!(
            pk.k[(2, 2)] >= 0.5 * pk.ks[(2, 2)] * (1.0 - 1e-9),
            "k_θ {} vs Ks_θθ {}",
            pk.k[(2, 2)],
            pk.ks[(2, 2)]
        );
        // Rule of thumb before rescaling: max σ = size/10, after: smaller.
        let smax = r
            .springs
            .linear
            .iter()
            .map(|s| s.compression.abs())
            .fold(0.0, f64::max);
        assert!(
            (smax * r.angular_scale - 0.006).abs() < 1e-9,
            "σ_max {smax} × {}",
            r.angular_scale
        );
    }

    #[test]
    fn unreachable_center_and_unstabilizable_are_verdicts() {
        let sp = box_springs(0.02, 0.02, 0.005, -0.004, 0.003, 1.0, 1.0).unwrap();
        // Far away every ±x spring has the moment sign of o_y and every ±y spring that of −o_x:
        // no positive combination cancels (Eq. 3.13).
        let v = synthesize_2d(&sp, TipMotion::Slide, &opts(Point3::new(5.0, 3.0, 0.0))).unwrap();
        assert_eq!(v, SynthesisVerdict::CenterUnreachable);
        // Collinear opposite pairs: only two lines of action, rank 2.
        let sp2 = box_springs(0.02, 0.02, 0.0, 0.0, 0.0, 1.0, 1.0).unwrap();
        assert_eq!(
            synthesize_2d(&sp2, TipMotion::Slide, &opts(Point3::origin())).unwrap(),
            SynthesisVerdict::NotStabilizable { rank: 2 }
        );
        // Two hard fingers: rank 5.
        let hard = ContactModel::HardFinger { mu: 0.5 };
        let c = [
            PointContact::new(Point3::new(0.0, 0.03, 0.0), Vector3::y(), hard).unwrap(),
            PointContact::new(Point3::new(0.0, -0.03, 0.0), -Vector3::y(), hard).unwrap(),
        ];
        let eq = equilibrium::solve(
            &c,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(2.0),
                ..Default::default()
            },
        )
        .unwrap();
        let v = synthesize_3d(&c, &eq.forces().unwrap().contacts, &opts(Point3::origin())).unwrap();
        assert_eq!(v, SynthesisVerdict::NotStabilizable { rank: 5 });
        assert!(matches!(
            synthesize_2d(
                &sp,
                TipMotion::Slide,
                &SynthesisOptions {
                    margin: 1.5,
                    ..opts(Point3::origin())
                }
            ),
            Err(StiffnessError::InvalidOption { .. })
        ));
    }

    fn ring_contacts(model: ContactModel, n: usize, a: f64) -> Vec<PointContact> {
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                let u = Vector3::new(t.cos(), t.sin(), 0.0);
                PointContact::new(Point3::from(u * a), u, model).unwrap()
            })
            .collect()
    }

    #[test]
    fn algorithm_3_1_springs_are_free_at_their_own_contact() {
        // Algorithm 3.1 takes lines of action, not contact models: every spring is `Free`, the
        // contact index is the spring's own.
        let sp = box_springs(0.03, 0.02, 0.01, -0.01, 0.0, 2.0, 3.0).unwrap();
        // A reachable centre: the centroid of a cell of the compliance polygon.
        let set = SpringSet {
            linear: sp
                .iter()
                .map(|(p, k, _)| LinearSpring::planar(*p, *k, 1.0, 0.0, TipMotion::Slide).unwrap())
                .collect(),
            angular: vec![],
        };
        let poly =
            compliance_polygon(&set, Vector2::new(-0.1, -0.1), Vector2::new(0.1, 0.1)).unwrap();
        let cen = poly.cells[0].iter().sum::<Vector2<f64>>() / poly.cells[0].len() as f64;
        let o = opts(Point3::new(cen.x, cen.y, 0.0));
        let SynthesisVerdict::Synthesized(r) = synthesize_2d(&sp, TipMotion::Slide, &o).unwrap()
        else {
            panic!("synthesis failed")
        };
        for (i, s) in r.springs.linear.iter().enumerate() {
            assert_eq!(
                (s.role, s.contact),
                (SpringRole::Free, Some(i)),
                "spring {i}"
            );
        }
    }

    #[test]
    fn synthesis_3d_springs_are_normal_and_tangent() {
        let c = ring_contacts(
            ContactModel::SoftFinger {
                mu: 0.8,
                mu_t: 0.01,
            },
            3,
            0.03,
        );
        let eq = equilibrium::solve(
            &c,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(6.0),
                ..Default::default()
            },
        )
        .unwrap();
        let f = &eq.forces().unwrap().contacts;
        let SynthesisVerdict::Synthesized(r) =
            synthesize_3d(&c, f, &opts(Point3::origin())).unwrap()
        else {
            panic!("synthesis failed")
        };
        let roles: Vec<_> = r
            .springs
            .linear
            .iter()
            .map(|s| (s.contact, s.role))
            .collect();
        let want: Vec<_> = (0..3)
            .flat_map(|i| {
                [SpringRole::Normal, SpringRole::Tangent, SpringRole::Tangent]
                    .map(|role| (Some(i), role))
            })
            .collect();
        assert_eq!(roles, want);
        let torsion: Vec<_> = r.springs.angular.iter().map(|a| a.contact).collect();
        assert_eq!(torsion, [Some(0), Some(1), Some(2)]);
    }

    #[test]
    fn desired_fit_springs_are_oriented_except_frictionless_normals() {
        // The fit re-diagonalizes every hard/soft contact's Cartesian stiffness into its own
        // frame (`Oriented`), whatever the layout; a frictionless contact keeps its normal.
        let (mut c, f) = planar_three_fingers(1.0);
        for layout in [SpringLayout::Aligned, SpringLayout::Oriented] {
            let d = DesiredStiffness {
                k: Matrix6::from_diagonal(&Vector6::new(900.0, 800.0, 700.0, 2.0, 2.0, 1.5)),
                reference: Point3::origin(),
                size: 0.07,
                k_min: 10.0,
                include_kp: false,
                exact_center: false,
                layout,
            };
            let r = desired_stiffness(&c, &f, &d).unwrap();
            for (j, s) in r.springs.linear.iter().enumerate() {
                assert_eq!(
                    (s.role, s.contact),
                    (SpringRole::Oriented, Some(j / 3)),
                    "{layout:?}"
                );
            }
        }
        // Contact 2 frictionless, the others hold it by friction.
        c[2] = PointContact::new(c[2].p, c[2].n.into_inner(), ContactModel::Frictionless).unwrap();
        let eq = equilibrium::solve(
            &c,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(3.0),
                ..Default::default()
            },
        )
        .unwrap();
        let f = eq.forces().unwrap().contacts.clone();
        let d = DesiredStiffness {
            k: Matrix6::from_diagonal(&Vector6::new(900.0, 800.0, 700.0, 2.0, 2.0, 1.5)),
            reference: Point3::origin(),
            size: 0.07,
            k_min: 10.0,
            include_kp: false,
            exact_center: false,
            layout: SpringLayout::Oriented,
        };
        let r = desired_stiffness(&c, &f, &d).unwrap();
        let roles: Vec<_> = r
            .springs
            .linear
            .iter()
            .map(|s| (s.contact, s.role))
            .collect();
        let o = SpringRole::Oriented;
        let want = [0, 0, 0, 1, 1, 1].map(|i| (Some(i), o));
        assert_eq!(roles[..6], want);
        assert_eq!(roles[6..], [(Some(2), SpringRole::Normal)]);
    }

    #[test]
    fn three_hard_fingers_3d_synthesis() {
        let c = ring_contacts(ContactModel::HardFinger { mu: 0.8 }, 3, 0.03);
        let eq = equilibrium::solve(
            &c,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(6.0),
                ..Default::default()
            },
        )
        .unwrap();
        let f = &eq.forces().unwrap().contacts;
        let SynthesisVerdict::Synthesized(r) =
            synthesize_3d(&c, f, &opts(Point3::origin())).unwrap()
        else {
            panic!()
        };
        let e = r.stiffness.eigen(0.06).unwrap();
        assert_eq!(e.stability, Stability::Stable, "{:?}", e.values);
        let cc = compliance_center_3d(&r.stiffness.k, &Point3::origin()).unwrap();
        assert!(
            cc.center.coords.norm() < 1e-7 && cc.residual < 1e-6,
            "{cc:?}"
        );
    }

    /// Three hard fingers in a plane (the bench grasp) with a desired K of another shape.
    fn planar_three_fingers(scale: f64) -> (Vec<PointContact>, Vec<ContactForce>) {
        let hard = ContactModel::HardFinger { mu: 1.0 };
        let a = 0.02 * scale;
        let c = vec![
            PointContact::new(Point3::new(a, 0.0, 0.0), Vector3::x(), hard).unwrap(),
            PointContact::new(Point3::new(-a, 0.0, 0.0), -Vector3::x(), hard).unwrap(),
            PointContact::new(Point3::new(0.0, a, 0.0), Vector3::y(), hard).unwrap(),
        ];
        let eq = equilibrium::solve(
            &c,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(3.0),
                ..Default::default()
            },
        )
        .unwrap();
        let f = eq.forces().unwrap().contacts.clone();
        (c, f)
    }

    /// A 6×6 stiffness in lengths ×s: K_t / s, K_c, K_r · s (N/m, N/rad, N·m/rad per new unit).
    fn rescale_k(k: &Matrix6<f64>, s: f64) -> Matrix6<f64> {
        let d = Matrix6::from_diagonal(&Vector6::new(
            s.powf(-0.5),
            s.powf(-0.5),
            s.powf(-0.5),
            s.sqrt(),
            s.sqrt(),
            s.sqrt(),
        ));
        d * k * d
    }

    #[test]
    fn oriented_fit_reproduces_a_reachable_target_with_kp() {
        // Target: springs in frames tilted off the contact frames, Kp included. The oriented
        // layout spans every stiffness in one plane of the contact frame, so tilt about the
        // normal only (a rotation in the tangent plane keeps each E in the SDD cone there).
        let (c, f) = planar_three_fingers(1.0);
        let truth: Vec<_> = c
            .iter()
            .enumerate()
            .map(|(i, ci)| {
                let n = ci.n.into_inner();
                let (t1, t2) = ci.tangents();
                let a = 0.3 + 0.4 * i as f64;
                let (u1, u2) = (t1 * a.cos() + t2 * a.sin(), -t1 * a.sin() + t2 * a.cos());
                ContactStiffness {
                    normal: 800.0 + 100.0 * i as f64,
                    tangential: [300.0, 500.0 - 50.0 * i as f64],
                    torsional: 0.0,
                    frame: Some(Matrix3::from_columns(&[n, u1, u2])),
                }
            })
            .collect();
        let target = SpringSet::from_contacts(&c, &f, &truth)
            .unwrap()
            .stiffness(&Point3::origin())
            .unwrap();
        let d = DesiredStiffness {
            k: target.k,
            reference: Point3::origin(),
            size: 0.07,
            k_min: 10.0,
            include_kp: true,
            exact_center: false,
            layout: SpringLayout::Oriented,
        };
        let r = desired_stiffness(&c, &f, &d).unwrap();
        assert!(
            r.weighted_residual < 1e-6 && r.relative_residual < 1e-6,
            "weighted {:e}, relative {:e}",
            r.weighted_residual,
            r.relative_residual
        );
        let err = (r.stiffness.k - target.k).norm() / target.k.norm();
        assert!(err < 1e-6, "K reproduced to {err:e}");
        assert!(!r.stability_constrained && r.stability_scale == 1.0);
    }

    #[test]
    fn least_norm_fast_path_matches_the_socp() {
        // The bench case (unreachable, no active constraint) and a reachable oriented target:
        // the closed-form least-norm solution, when taken, is the SOCP's answer.
        let (c, f) = planar_three_fingers(1.0);
        let mut taken = Vec::new();
        for (k, layout) in [
            (
                Matrix6::from_diagonal(&Vector6::new(2000.0, 2000.0, 1000.0, 0.8, 0.8, 0.8)),
                SpringLayout::Oriented,
            ),
            (
                Matrix6::from_diagonal(&Vector6::new(2000.0, 2000.0, 1000.0, 0.8, 0.8, 0.8)),
                SpringLayout::Aligned,
            ),
            (
                SpringSet::from_contacts(&c, &f, &[ContactStiffness::isotropic(700.0, 0.0); 3])
                    .unwrap()
                    .stiffness(&Point3::origin())
                    .unwrap()
                    .k,
                SpringLayout::Oriented,
            ),
        ] {
            let d = DesiredStiffness {
                k,
                reference: Point3::origin(),
                size: 0.07,
                k_min: 10.0,
                include_kp: true,
                exact_center: false,
                layout,
            };
            let (a, fast) = fit_desired(&c, &f, &d, true).unwrap();
            let (b, _) = fit_desired(&c, &f, &d, false).unwrap();
            let err = (a.stiffness.k - b.stiffness.k).norm() / b.stiffness.k.norm();
            assert!(err < 1e-6, "{layout:?}: K differs by {err:e}");
            assert!(
                (a.weighted_residual - b.weighted_residual).abs()
                    < 1e-6 * b.weighted_residual.max(1.0),
                "{layout:?}: weighted residual {} vs {}",
                a.weighted_residual,
                b.weighted_residual
            );
            taken.push(fast);
        }
        // Bench case oriented: no constraint active; aligned: a weight at its bound (SOCP);
        // reachable oriented: exact.
        assert_eq!(taken, [true, false, true], "fast path taken");
    }

    #[test]
    fn unreachable_target_reports_floor_and_directions() {
        // Three coplanar hard fingers and a diagonal K they cannot make (the bench case).
        let (c, f) = planar_three_fingers(1.0);
        let d = DesiredStiffness {
            k: Matrix6::from_diagonal(&Vector6::new(2000.0, 2000.0, 1000.0, 0.8, 0.8, 0.8)),
            reference: Point3::origin(),
            size: 0.07,
            k_min: 10.0,
            include_kp: true,
            exact_center: false,
            layout: SpringLayout::Oriented,
        };
        let r = desired_stiffness(&c, &f, &d).unwrap();
        assert!(r.rank < 20, "rank {}", r.rank);
        assert_eq!(r.unreachable.len(), 21 - r.rank);
        assert!(
            r.unreachable_residual > 0.1,
            "floor {}",
            r.unreachable_residual
        );
        assert!(
            r.weighted_residual >= r.unreachable_residual * (1.0 - 1e-9),
            "weighted {} below the floor {}",
            r.weighted_residual,
            r.unreachable_residual
        );
        // Every direction is symmetric, unit, mutually orthogonal in the weighted product, and
        // orthogonal to every change a spring at any contact can make (J_iᵀ e J_i).
        let kdn = normalize(&d.k, d.size).unwrap();
        let w2 = kdn.try_inverse().unwrap();
        let ip = |a: &Matrix6<f64>, b: &Matrix6<f64>| (w2 * a * w2 * b).trace();
        for (k, y) in r.unreachable.iter().enumerate() {
            assert!((y - y.transpose()).norm() < 1e-12 && (y.norm() - 1.0).abs() < 1e-12);
            for z in &r.unreachable[..k] {
                let cos = ip(y, z) / (ip(y, y) * ip(z, z)).sqrt();
                assert!(cos.abs() < 1e-8, "directions not orthogonal: {cos:e}");
            }
            for ci in &c {
                let rr = ci.p.coords;
                let mut j = nalgebra::Matrix3x6::zeros();
                j.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&Matrix3::identity());
                j.fixed_view_mut::<3, 3>(0, 3)
                    .copy_from(&(-crate::screw::skew(&rr)));
                for (a, b) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)] {
                    let mut e = Matrix3::zeros();
                    e[(a, b)] = 1.0;
                    e[(b, a)] = 1.0;
                    let dy = normalize(&(j.transpose() * e * j), d.size).unwrap();
                    let cos = ip(y, &dy) / (ip(y, y) * ip(&dy, &dy)).sqrt();
                    assert!(cos.abs() < 1e-8, "direction {k} sees a dyad: cos {cos:e}");
                }
            }
        }
        // The reported reach agrees with the directions: an entry is independent iff its unit
        // matrix is weighted-orthogonal to all of them.
        for ((i, j), state) in &r.reach {
            let mut e = Matrix6::zeros();
            e[(*i, *j)] = 1.0;
            e[(*j, *i)] = 1.0;
            let out: f64 = r
                .unreachable
                .iter()
                .map(|y| ip(y, &e).powi(2) / ip(y, y))
                .sum();
            let indep = out.sqrt() <= 1e-8 * ip(&e, &e).sqrt();
            assert_eq!(
                indep,
                *state == ParameterReach::Independent,
                "entry ({i}, {j}): {state:?} but out-of-span part {out:e}"
            );
        }
    }

    #[test]
    fn desired_fit_is_invariant_under_size_and_units() {
        // Pegs-like (exact centre, stability refit) and the bench case (no refit).
        let (a, h) = (0.01, 0.06);
        let hard = ContactModel::HardFinger { mu: 0.8 };
        let peg = |s: f64| {
            let c = vec![
                PointContact::new(Point3::new(a * s, 0.0, h * s), Vector3::x(), hard).unwrap(),
                PointContact::new(Point3::new(-a * s, 0.0, h * s), -Vector3::x(), hard).unwrap(),
                PointContact::new(Point3::new(0.0, a * s, h * s), Vector3::y(), hard).unwrap(),
            ];
            let eq = equilibrium::solve(
                &c,
                &EquilibriumOptions {
                    internal: InternalForce::TotalNormal(3.0),
                    ..Default::default()
                },
            )
            .unwrap();
            let f = eq.forces().unwrap().contacts.clone();
            (c, f)
        };
        let kd = Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 2.0, 2.0, 1.0));
        for exact in [true, false] {
            let make = |s: f64| {
                if exact {
                    peg(s)
                } else {
                    planar_three_fingers(s)
                }
            };
            let build = |s: f64| {
                let (c, f) = make(s);
                let d = DesiredStiffness {
                    k: rescale_k(&kd, s),
                    reference: Point3::origin(),
                    size: 0.13 * s,
                    k_min: 10.0 / s,
                    include_kp: true,
                    exact_center: exact,
                    layout: SpringLayout::Oriented,
                };
                (desired_stiffness(&c, &f, &d).unwrap(), d)
            };
            let (r1, d1) = build(1.0);
            let (r10, _) = build(10.0);
            let ctx = format!("exact centre {exact}");
            // Springs to the solver's accuracy, 1e-5 of the stiffest; K to 1e-6.
            let kmax = r1.springs.stiffnesses().iter().copied().fold(0.0, f64::max);
            for (k1, k10) in r1
                .springs
                .stiffnesses()
                .iter()
                .zip(r10.springs.stiffnesses())
            {
                assert!(
                    (k10 * 10.0 - k1).abs() < 1e-5 * kmax,
                    "{ctx}: spring {k1} N/m vs {} (×10 units)",
                    k10 * 10.0
                );
            }
            let kback = rescale_k(&r10.stiffness.k, 0.1);
            let err = (kback - r1.stiffness.k).norm() / r1.stiffness.k.norm();
            assert!(err < 1e-6, "{ctx}: K differs by {err:e}");
            for (x1, x10) in [
                (r1.weighted_residual, r10.weighted_residual),
                (r1.relative_residual, r10.relative_residual),
                (r1.unreachable_residual, r10.unreachable_residual),
                (r1.residual, r10.residual * 10.0),
            ] {
                assert!(
                    (x1 - x10).abs() < 1e-6 * x1.max(1e-3),
                    "{ctx}: {x1} vs {x10}"
                );
            }
            assert_eq!(r1.rank, r10.rank, "{ctx}");
            assert_eq!(r1.reach, r10.reach, "{ctx}");
            assert_eq!(r1.stability_constrained, r10.stability_constrained, "{ctx}");
            assert_eq!(
                r1.stability_constrained, exact,
                "{ctx}: refit expected only for the peg"
            );
            // The object size alone does not change the fit (only the N/m residual).
            let d2 = DesiredStiffness {
                size: 3.0 * d1.size,
                ..d1.clone()
            };
            let (c, f) = make(1.0);
            let r2 = desired_stiffness(&c, &f, &d2).unwrap();
            for (k1, k2) in r1
                .springs
                .stiffnesses()
                .iter()
                .zip(r2.springs.stiffnesses())
            {
                assert!(
                    (k1 - k2).abs() < 1e-5 * kmax,
                    "{ctx}: size changed spring {k1} → {k2}"
                );
            }
        }
    }

    /// Regression (pegs.ron, issue #3): the least-squares fit for a decoupled K at the peg's
    /// tip, 6 cm from the fingers, came out indefinite (Kp of the sticking tips, −6.25 N/m about
    /// the peg axis, against a 31 N/m target weighted 10× less than the translations), and
    /// Algorithm 3.1's uniform rescaling then multiplied every spring by 240 (up to 37 kN/m,
    /// relative residual 153). Now the fit is redone under K̃ ⪰ μ K̃_des: stable with that
    /// margin, no rescaling, exact centre kept, and no uniform rescaling of its springs does
    /// better while keeping the margin.
    #[test]
    fn pegs_scenario_fit_is_stable_without_rescaling() {
        let hard = ContactModel::HardFinger { mu: 0.8 };
        let c = [
            PointContact::new(Point3::new(0.02, 0.0, -0.02), Vector3::x(), hard).unwrap(),
            PointContact::new(Point3::new(0.0, 0.02, -0.02), Vector3::y(), hard).unwrap(),
            PointContact::new(Point3::new(-0.02, 0.0, -0.02), -Vector3::x(), hard).unwrap(),
        ];
        let eq = equilibrium::solve(
            &c,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(3.0),
                ..Default::default()
            },
        )
        .unwrap();
        let f = &eq.forces().unwrap().contacts;
        let l = (2.0 * 0.04f64.powi(2) + 0.08f64.powi(2)).sqrt();
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * 300.0));
        k.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * 0.3));
        let q = Point3::new(0.0, 0.0, 0.04);
        let d = DesiredStiffness {
            k,
            reference: q,
            size: l,
            k_min: 0.3,
            include_kp: true,
            exact_center: true,
            layout: SpringLayout::Oriented,
        };
        let r = desired_stiffness(&c, f, &d).unwrap();
        assert!(
            r.stability_constrained && r.stability_scale == 1.0,
            "constrained {} scale {}",
            r.stability_constrained,
            r.stability_scale
        );
        let kdn = normalize(&k, l).unwrap();
        let e = SymmetricEigen::new(kdn);
        let w = e.eigenvectors
            * Matrix6::from_diagonal(&e.eigenvalues.map(|x| 1.0 / x.sqrt()))
            * e.eigenvectors.transpose();
        let wkw = |g: &GraspStiffness| w * g.normalized(l).unwrap() * w;
        let min = SymmetricEigen::new(wkw(&r.stiffness)).eigenvalues.min();
        assert!(
            min >= DESIRED_STABILITY_MARGIN * (1.0 - 1e-6),
            "min eigenvalue of W K̃ W {min}"
        );
        let kc = r.stiffness.k.fixed_view::<3, 3>(0, 3).norm();
        assert!(kc < 1e-6 * r.stiffness.k.norm(), "K_c about the tip {kc}");
        for s in [0.5, 0.9, 1.1, 2.0, 240.0] {
            let mut sp = r.springs.clone();
            let ks: Vec<f64> = sp.stiffnesses().iter().map(|k| k * s).collect();
            sp.set_stiffnesses_keep_forces(&ks).unwrap();
            let g = sp.stiffness(&q).unwrap();
            let x = wkw(&g);
            let res = (x - Matrix6::identity()).norm();
            let margin = SymmetricEigen::new(x).eigenvalues.min();
            assert!(
                margin < DESIRED_STABILITY_MARGIN || res >= r.weighted_residual * (1.0 - 1e-6),
                "springs ×{s}: margin {margin}, weighted residual {res} < {}",
                r.weighted_residual
            );
        }
    }

    /// A compliance centre in the plane of three hard fingers (the cube's +x, +y, −x face
    /// centres, centre at the cube's centre) needs the +y finger's stiffness along the line to
    /// the centre only, which the `k_min I` floor forbids: unreachable. The fit's SOCP stalled
    /// there (Clarabel's NumericalError, reported as a solver failure); the always-feasible
    /// relaxation of the centre rows now turns that into the verdict. Off the plane (as for
    /// the pegs) the same grasp reaches it.
    #[test]
    fn in_plane_compliance_centre_is_unreachable_not_a_solver_failure() {
        let (c, f) = planar_three_fingers(1.0);
        let f = &f;
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * 1000.0));
        k.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * 0.5));
        let desired = |reference: Point3<f64>| DesiredStiffness {
            k,
            reference,
            size: 0.04 * 3f64.sqrt(),
            k_min: 1.0,
            include_kp: true,
            exact_center: true,
            layout: SpringLayout::Oriented,
        };
        assert_eq!(
            desired_stiffness(&c, f, &desired(Point3::origin())).map(|_| ()),
            Err(StiffnessError::UnreachableCenter)
        );
        let q = Point3::new(0.0, 0.0, 0.04);
        let r = desired_stiffness(&c, f, &desired(q)).unwrap();
        let kc = r.stiffness.k.fixed_view::<3, 3>(0, 3).norm();
        assert!(kc < 1e-6 * r.stiffness.k.norm(), "K_c about {q:?}: {kc}");
        // A finite but absurd reference overflows the dyads: an error, not an endless SVD.
        assert!(matches!(
            desired_stiffness(&c, f, &desired(Point3::new(0.0, 0.0, 1e300))),
            Err(StiffnessError::Solver { .. })
        ));
    }

    /// The simulator's `pegs` scenario: three hard fingers near the top of a square peg, the
    /// compliance centre at the peg's tip (thesis Fig. 3.7), a decoupled desired K there.
    #[test]
    fn pegs_desired_stiffness_decoupled_at_the_tip() {
        let (a, h) = (0.01, 0.06);
        let hard = ContactModel::HardFinger { mu: 0.8 };
        // Tip at the origin, contacts on the +x, −x, +y faces at height h.
        let c = [
            PointContact::new(Point3::new(a, 0.0, h), Vector3::x(), hard).unwrap(),
            PointContact::new(Point3::new(-a, 0.0, h), -Vector3::x(), hard).unwrap(),
            PointContact::new(Point3::new(0.0, a, h), Vector3::y(), hard).unwrap(),
        ];
        let eq = equilibrium::solve(
            &c,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(3.0),
                ..Default::default()
            },
        )
        .unwrap();
        let f = &eq.forces().unwrap().contacts;
        let kd = Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 2.0, 2.0, 1.0));
        let mut d = DesiredStiffness {
            k: kd,
            reference: Point3::origin(),
            size: 0.13,
            k_min: 10.0,
            include_kp: true,
            exact_center: true,
            layout: SpringLayout::Aligned,
        };
        // Aligned springs cannot decouple below the contacts (K_c[x][y] = h Σ k k̂ₓ² > 0).
        assert_eq!(
            desired_stiffness(&c, f, &d),
            Err(StiffnessError::UnreachableCenter)
        );
        d.layout = SpringLayout::Oriented;
        let r = desired_stiffness(&c, f, &d).unwrap();
        let kc = r.stiffness.k.fixed_view::<3, 3>(0, 3).norm();
        assert!(
            kc < 1e-6 * r.stiffness.k.fixed_view::<3, 3>(0, 0).norm(),
            "K_c about the tip = {kc}\n{}",
            r.stiffness.k
        );
        let e = r.stiffness.eigen(0.13).unwrap();
        assert_eq!(e.stability, Stability::Stable, "{:?}", e.values);
        assert!(r.rank <= 20, "rank {}", r.rank);
        // Every spring really carries its force: the set is in equilibrium.
        assert!(
            r.springs.wrench().to_vector().norm() < 1e-6,
            "{:?}",
            r.springs.wrench()
        );
        let cc = compliance_center_3d(&r.stiffness.k, &Point3::origin()).unwrap();
        assert!(cc.center.coords.norm() < 1e-6, "centre {:?}", cc.center);
        eprintln!(
            "pegs: relative residual {:.3}, eigenvalues {:?}",
            r.relative_residual, e.values
        );
    }

    #[test]
    fn desired_stiffness_recovers_a_reachable_target_and_counts_parameters() {
        let hard = ContactModel::HardFinger { mu: 0.8 };
        let c: Vec<_> = [
            (0.3, 0.2),
            (2.5, -0.4),
            (4.1, 0.6),
            (1.2, 1.1),
            (5.5, -1.0),
            (3.3, -0.2),
            (0.7, -1.2),
        ]
        .iter()
        .map(|&(az, el): &(f64, f64)| {
            let n = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
            PointContact::new(Point3::from(n * 0.03), n, hard).unwrap()
        })
        .collect();
        let eq = equilibrium::solve(
            &c,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(5.0),
                ..Default::default()
            },
        )
        .unwrap();
        let f = &eq.forces().unwrap().contacts;
        let truth: Vec<_> = (0..c.len())
            .map(|i| ContactStiffness {
                normal: 300.0 + 50.0 * i as f64,
                tangential: [200.0 + 10.0 * i as f64, 400.0 - 20.0 * i as f64],
                torsional: 0.1,
                frame: None,
            })
            .collect();
        let target = SpringSet::from_contacts(&c, f, &truth)
            .unwrap()
            .stiffness(&Point3::origin())
            .unwrap();
        let d = DesiredStiffness {
            k: target.ks,
            reference: Point3::origin(),
            size: 0.06,
            k_min: 10.0,
            include_kp: false,
            exact_center: false,
            layout: SpringLayout::Aligned,
        };
        let r = desired_stiffness(&c, f, &d).unwrap();
        assert!(
            r.relative_residual < 1e-6 && r.weighted_residual < 1e-6,
            "residual {} (weighted {})",
            r.relative_residual,
            r.weighted_residual
        );
        // (The springs themselves are not unique: 21 of them, rank 20.)
        let err = (r.stiffness.ks - target.ks).norm() / target.ks.norm();
        assert!(err < 1e-6, "Ks reproduced to {err:e}");
        // 21 springs, but tr(K_c) ≡ 0: rank 20 (thesis §3.3.3), and the one unreachable
        // direction is the trace of K_c: in the weighted inner product ⟨A, B⟩ = tr(W²A W²B) the
        // direction orthogonal to {tr K_c = 0} is K̃_des Y₀ K̃_des, Y₀ = [[0, I], [I, 0]] / √6.
        assert_eq!(r.rank, 20);
        assert_eq!(r.unreachable.len(), 1);
        assert!(r.unreachable_residual < 1e-9, "{}", r.unreachable_residual);
        let mut y0 = Matrix6::zeros();
        for i in 0..3 {
            y0[(i, i + 3)] = 1.0;
            y0[(i + 3, i)] = 1.0;
        }
        let kdn = normalize(&d.k, d.size).unwrap();
        let y = kdn * y0 * kdn;
        let y = y / y.norm();
        let dev = (r.unreachable[0] - y)
            .norm()
            .min((r.unreachable[0] + y).norm());
        assert!(
            dev < 1e-8,
            "unreachable direction {:.4} vs K̃ Y₀ K̃ {:.4}",
            r.unreachable[0],
            y
        );
        assert!(
            r.reach.iter().any(|(_, s)| *s == ParameterReach::Coupled),
            "the K_c diagonal is coupled by the trace"
        );
        // Bad input.
        let mut bad = d.clone();
        bad.k[(0, 0)] = -1.0;
        assert!(matches!(
            desired_stiffness(&c, f, &bad),
            Err(StiffnessError::NotPositiveDefinite { .. })
        ));
        let mut bad = d.clone();
        bad.k_min = 0.0;
        assert!(matches!(
            desired_stiffness(&c, f, &bad),
            Err(StiffnessError::InvalidStiffness { .. })
        ));
    }
}
