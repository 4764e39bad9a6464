//! Per-finger positive-semidefinite stiffness fit (thesis §3.3.3, Eq. 3.37).
//!
//! [`desired_stiffness`](super::desired_stiffness) fits a desired object stiffness with scalar
//! springs on offered directions. A finger with three joints can realize *any* symmetric
//! positive semi-definite 3×3 fingertip stiffness `S` (active stiffness, Fig. 3.7), so here
//! every finger's `S_i ⪰ s_min I` is a decision variable:
//!
//! ```text
//! min ‖W (sym K − K_target) W‖_F   over S_i ⪰ s_min I,
//!     K = K₀ + Σ_i L_i(S_i)                         (L_i linear, Nguyen: Eq. 3.30–3.35)
//!     lower_i ⪯ J_iᵀ S_i J_i + offset_i ⪯ upper_i   (joint stiffness, when given)
//!     W K W ⪰ μ I                                   (stability, Thm. 3.2, when given)
//!     ⟨E_j, sym K⟩_F = b_j                          (e.g. the exact compliance centre, Eq. 3.38)
//! ```
//!
//! a semidefinite program. Clarabel, the crate's only solver, is used without its SDP feature
//! (which needs system BLAS/LAPACK), so every PSD constraint `X ⪰ 0` is imposed by the
//! *iterative change of basis* of Ahmadi & Hall ("DSOS and SDSOS optimization: more tractable
//! alternatives to sum of squares and semidefinite optimization", 2019, §4, iterative basis
//! pursuit): `X = U M Uᵀ` with `M` scaled diagonally dominant (SDD) — a sum of 2×2 PSD blocks on
//! coordinate pairs, `[[a, b], [b, c]] ⪰ 0 ⇔ ‖(2b, a − c)‖ ≤ a + c`, a second-order cone — and
//! `U` the eigenvectors of the previous iterate's `X`. The previous iterate is then `U Λ Uᵀ`
//! with `Λ` diagonal, so it stays feasible and the residual can only decrease from one SOCP to
//! the next. The first basis is that of the given start point; if it admits no feasible point,
//! a phase 1 (`X + τ I ⪰ 0`, minimize `τ`, bases updated the same way) looks for one.
//!
//! Every iterate lies in the SDP's feasible set (an inner approximation, with a margin of 1e-8
//! in the scaled constraints): the fitted `S_i` are realizable and the residual is an *upper
//! bound* on the SDP optimum. `Infeasible` means the phase 1 stalled above zero: for the SDP
//! that is strong evidence, not a certificate (except when the equalities alone are
//! inconsistent, or `lower ⋠ upper`).

use super::StiffnessError;
use super::matrix::position_term;
use super::synthesis::{contact_jacobian, upper};
use crate::contact::{ContactModel, PointContact};
use crate::equilibrium::{Conic, ContactForce, Outcome};
use crate::solver::Settings;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Point3, SymmetricEigen};
use serde::{Deserialize, Serialize};

/// Joint-space limits of one finger: its joint stiffness `K_θ(S) = Jᵀ S J + offset` (thesis
/// Eq. 3.14, with `offset` e.g. the Cutkosky–Kao geometric term) must satisfy
/// `lower ⪯ K_θ ⪯ upper` (PSD order) when given.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Finger Jacobian (fingertip velocity in O = `J θ̇`).
    pub J: Matrix3<f64>,
    /// Constant part of the joint stiffness (symmetrized).
    pub offset: Matrix3<f64>,
    /// `K_θ ⪰ lower` (symmetric), if any.
    pub lower: Option<Matrix3<f64>>,
    /// `K_θ ⪯ upper` (symmetric), if any.
    pub upper: Option<Matrix3<f64>>,
}

/// One finger of the fit: how its fingertip stiffness `S` enters the object stiffness, and its
/// bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PsdFinger {
    /// Images of S's six symmetric basis matrices E00, E11, E22, E01+E10, E02+E20, E12+E21: the
    /// finger adds `Σ_k s_k·basis[k]` to K (a general linear map Sym3 → Sym6), where
    /// `S = Σ_k s_k E_k`, i.e. `s = (S00, S11, S22, S01, S02, S12)`.
    pub basis: [Matrix6<f64>; 6],
    /// `S ⪰ s_min I` (`s_min ≥ 0`).
    pub s_min: f64,
    /// Joint-stiffness limits, if any.
    pub joint: Option<JointLimits>,
    /// Starting `S` (symmetric; may be infeasible): the first SDD basis is its eigenbasis.
    pub start: Matrix3<f64>,
}

/// The fit of [`psd_fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PsdFitProblem {
    /// Fixed part of K (symmetrized), e.g. the preload term of [`nguyen_map`].
    pub k0: Matrix6<f64>,
    /// Target K (symmetric).
    pub target: Matrix6<f64>,
    /// W, symmetric positive definite: minimize ‖W·(sym K − target)·W‖_F.
    pub weight: Matrix6<f64>,
    /// The fingers.
    pub fingers: Vec<PsdFinger>,
    /// μ ≥ 0: require `W·K·W ⪰ μ·I` (6×6, same SDD-basis treatment), if any.
    pub stability: Option<f64>,
    /// `⟨E, sym K⟩_F = b` exactly (e.g. the compliance-centre rows `K_ij = 0`, `i < 3 ≤ j`).
    pub equalities: Vec<(Matrix6<f64>, f64)>,
}

/// Answer of [`psd_fit`].
#[allow(clippy::large_enum_variant)] // returned once per fit; boxing buys nothing
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PsdFitVerdict {
    /// A feasible fit.
    Fitted(PsdFit),
    /// No feasible point found.
    Infeasible {
        /// Which constraint and by how much.
        reason: String,
    },
}

/// A feasible fit.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PsdFit {
    /// Per finger, its fingertip stiffness `S_i` (in the axes of the basis, O for
    /// [`nguyen_map`]).
    pub S: Vec<Matrix3<f64>>,
    /// `sym K` of the fit.
    pub K: Matrix6<f64>,
    /// `‖W (K − target) W‖_F`: an upper bound on the SDP optimum.
    pub weighted_residual: f64,
    /// Second-order-cone programs solved (phase 1 and change-of-basis iterations).
    pub iterations: usize,
    /// Smallest eigenvalue over all PSD constraints, each relative to the larger of its two
    /// sides' spectral norms (≥ 0 up to the solver's 1e-9 tolerance).
    pub min_slack: f64,
}

/// Most SOCPs of each phase.
const MAX_ITERATIONS: usize = 40;
/// Stop when an iteration improves the residual by less than this, relatively.
const REL_IMPROVEMENT: f64 = 1e-7;
/// Margin of every scaled PSD constraint: `X − δ I = U M Uᵀ`, so that `X ⪰ 0` survives the
/// solver's residuals.
const MARGIN: f64 = 1e-8;
/// Feasibility an accepted iterate must meet (relative).
const FEAS_TOL: f64 = 1e-9;

/// The six basis images of one finger ([`PsdFinger::basis`]).
pub type FingerBasis = [Matrix6<f64>; 6];

/// What the change-of-basis iterations found: the best feasible `ŝ` and the residual of each
/// accepted iterate.
type Descent = Option<(Vec<f64>, Vec<f64>)>;

/// A sparse row `(column, coefficient)` and its right-hand side.
type Row = (Vec<(usize, f64)>, f64);

/// The equalities `K_c = 0` about the reference point (an exact compliance centre there,
/// thesis Eq. 3.38): eight rows `⟨E, sym K⟩ = 0`, the trace row left out because `tr K_c`
/// vanishes for any springs (§3.3.3).
pub fn compliance_center_rows() -> Vec<(Matrix6<f64>, f64)> {
    let mut rows = Vec::with_capacity(8);
    for i in 0..3 {
        for j in 3..6 {
            if (i, j) != (2, 5) {
                let mut m = Matrix6::zeros();
                m[(i, j)] = 0.5;
                m[(j, i)] = 0.5;
                rows.push((m, 0.0));
            }
        }
    }
    rows
}

/// `W = K^{-½}` of a symmetric positive definite desired `K`: the weight of the relative
/// residual `‖W (K − K_des) W‖_F`.
pub fn relative_weight(k_des: &Matrix6<f64>) -> Matrix6<f64> {
    let e = SymmetricEigen::new(*k_des);
    e.eigenvectors
        * Matrix6::from_diagonal(&e.eigenvalues.map(|x| 1.0 / x.sqrt()))
        * e.eigenvectors.transpose()
}

/// The six symmetric basis matrices `E00, E11, E22, E01+E10, E02+E20, E12+E21` of Sym3.
pub(crate) fn sym3_basis() -> [Matrix3<f64>; 6] {
    let mut out = [Matrix3::zeros(); 6];
    for (k, (i, j)) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
        .into_iter()
        .enumerate()
    {
        out[k][(i, j)] = 1.0;
        out[k][(j, i)] = 1.0;
    }
    out
}

/// Coordinates of a symmetric `S` in [`sym3_basis`]: `(S00, S11, S22, S01, S02, S12)`.
fn sym3_coords(s: &Matrix3<f64>) -> [f64; 6] {
    [
        s[(0, 0)],
        s[(1, 1)],
        s[(2, 2)],
        0.5 * (s[(0, 1)] + s[(1, 0)]),
        0.5 * (s[(0, 2)] + s[(2, 0)]),
        0.5 * (s[(1, 2)] + s[(2, 1)]),
    ]
}

/// `S = Σ s_k E_k`.
fn sym3_from(s: &[f64]) -> Matrix3<f64> {
    Matrix3::new(s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2])
}

fn sym6(m: &Matrix6<f64>) -> Matrix6<f64> {
    (m + m.transpose()) * 0.5
}

/// `vec(W X W)` on the √2-weighted upper triangle (Euclidean norm = Frobenius norm).
fn wvec(w: &Matrix6<f64>, x: &Matrix6<f64>) -> DVector<f64> {
    let y = w * sym6(x) * w;
    DVector::from_iterator(21, upper().map(|(i, j, s)| s * y[(i, j)]))
}

/// Nguyen's model (thesis Eq. 3.30–3.35, springs glued at the contacts): per contact `i` at
/// `p_i` with force `F_i`, the images of the basis of `S_i` (the contact's 3×3 Cartesian
/// stiffness `K_F,i`, in O axes) about `reference`: `Jᵢᵀ E_k Jᵢ`, `Jᵢ = [I, −[pᵢ − q]×]` —
/// and `k0`, the preload term `Kp` (rotational block), which does not depend on the
/// stiffnesses: `Σ (rᵢ·Fᵢ) I − sym(rᵢ Fᵢᵀ)` over sticking tips (hard and soft fingers, `−Kp` of
/// Eq. 3.35 in the crate's sign convention), with the opposite sign for frictionless (sliding)
/// tips, as [`SpringSet::stiffness`](super::SpringSet::stiffness) computes it. A frictionless
/// contact has one spring along its normal `n`: its images are `(nᵀ E_k n) Jᵀ n nᵀ J`, so only
/// `nᵀ S n` matters. A soft finger's torsion spring `k_t (0, n)(0, n)ᵀ` is not part of `S`:
/// add it to `k0` if wanted.
pub fn nguyen_map(
    contacts: &[PointContact],
    forces: &[ContactForce],
    reference: &Point3<f64>,
) -> Result<(Matrix6<f64>, Vec<FingerBasis>), StiffnessError> {
    if forces.len() != contacts.len() {
        return Err(StiffnessError::DimensionMismatch {
            what: "forces",
            expected: contacts.len(),
            got: forces.len(),
        });
    }
    if !reference.coords.iter().all(|v| v.is_finite()) {
        return Err(StiffnessError::NonFinite {
            what: "reference point",
            index: 0,
        });
    }
    let e = sym3_basis();
    let mut k0 = Matrix6::zeros();
    let mut bases = Vec::with_capacity(contacts.len());
    for (i, (c, f)) in contacts.iter().zip(forces).enumerate() {
        let force = f.force_O;
        if !(force.iter().all(|v| v.is_finite())
            && c.p.coords.iter().all(|v| v.is_finite())
            && c.n.iter().all(|v| v.is_finite()))
        {
            return Err(StiffnessError::NonFinite {
                what: "contact",
                index: i,
            });
        }
        let r = c.p - reference;
        let j = contact_jacobian(&r);
        let n = c.n.into_inner();
        let (sign, basis) = match c.model {
            ContactModel::Frictionless => {
                let ft = force - n * force.dot(&n);
                if ft.norm() > 1e-9 * (1.0 + force.norm()) {
                    return Err(StiffnessError::TangentialOnFrictionless { index: i });
                }
                let nn = j.transpose() * n * n.transpose() * j;
                (-1.0, e.map(|ek| nn * (n.transpose() * ek * n)[0]))
            }
            ContactModel::HardFinger { .. } | ContactModel::SoftFinger { .. } => {
                (1.0, e.map(|ek| j.transpose() * ek * j))
            }
        };
        let mut rot = k0.fixed_view_mut::<3, 3>(3, 3);
        rot += position_term(&r, &force) * sign;
        bases.push(basis);
    }
    Ok((k0, bases))
}

fn finite6(m: &Matrix6<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

fn finite3(m: &Matrix3<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// `‖X − Xᵀ‖ / ‖X‖` (0 for zero).
fn asymmetry3(m: &Matrix3<f64>) -> f64 {
    (m - m.transpose()).norm() / m.norm().max(1e-300)
}

/// Rejects malformed input (module docs of [`psd_fit`]).
fn validate(p: &PsdFitProblem) -> Result<(), StiffnessError> {
    let nonfinite = |what, index| Err(StiffnessError::NonFinite { what, index });
    if !finite6(&p.k0) {
        return nonfinite("k0", 0);
    }
    if !finite6(&p.target) {
        return nonfinite("target", 0);
    }
    if !finite6(&p.weight) {
        return nonfinite("weight", 0);
    }
    let sym_err = |m: &Matrix6<f64>| (m - m.transpose()).norm() / m.norm().max(1e-300);
    let tasym = sym_err(&p.target);
    if tasym > 1e-9 {
        return Err(StiffnessError::InvalidOption {
            field: "target (asymmetry)",
            value: tasym,
        });
    }
    let wasym = sym_err(&p.weight);
    let wmin = SymmetricEigen::new(sym6(&p.weight)).eigenvalues.min();
    if wasym > 1e-9 || wmin.is_nan() || wmin <= 0.0 {
        return Err(StiffnessError::NotPositiveDefinite {
            min_eigenvalue: wmin,
            asymmetry: wasym,
        });
    }
    if p.fingers.is_empty() {
        return Err(StiffnessError::NoSprings);
    }
    if let Some(mu) = p.stability
        && !(mu.is_finite() && mu >= 0.0)
    {
        return Err(StiffnessError::InvalidOption {
            field: "stability",
            value: mu,
        });
    }
    for (i, f) in p.fingers.iter().enumerate() {
        if !f.basis.iter().all(finite6) || !finite3(&f.start) {
            return nonfinite("finger", i);
        }
        if !(f.s_min.is_finite() && f.s_min >= 0.0) {
            return Err(StiffnessError::InvalidStiffness {
                index: i,
                stiffness: f.s_min,
            });
        }
        if let Some(jl) = &f.joint {
            let bounds = [jl.lower, jl.upper];
            if !finite3(&jl.J) || !finite3(&jl.offset) || !bounds.iter().flatten().all(finite3) {
                return nonfinite("joint limits of finger", i);
            }
            for b in bounds.iter().flatten() {
                let a = asymmetry3(b);
                if a > 1e-9 {
                    return Err(StiffnessError::InvalidOption {
                        field: "joint bound (asymmetry)",
                        value: a,
                    });
                }
            }
        }
    }
    for (j, (e, b)) in p.equalities.iter().enumerate() {
        if !finite6(e) || !b.is_finite() {
            return nonfinite("equality", j);
        }
    }
    Ok(())
}

/// One PSD constraint `X(x) ⪰ 0`, affine in the scaled finger coordinates, scaled to O(1).
struct PsdConstraint {
    /// What it is, for the reasons of [`PsdFitVerdict::Infeasible`].
    what: String,
    n: usize,
    constant: DMatrix<f64>,
    /// `(variable, coefficient matrix)`.
    terms: Vec<(usize, DMatrix<f64>)>,
}

impl PsdConstraint {
    fn at(&self, x: &[f64]) -> DMatrix<f64> {
        let mut m = self.constant.clone();
        for (v, a) in &self.terms {
            m += a * x[*v];
        }
        (&m + m.transpose()) * 0.5
    }

    /// The next SDD basis: the orthonormal eigenvectors `V` of `X(x)`. Then `X(x) + σ I =
    /// V (Λ + σ I) Vᵀ` for every shift `σ` (the margin, phase 1's `τ`), with `Λ + σ I`
    /// diagonal, hence SDD where non-negative: the iterate stays feasible. (Only `V` matters:
    /// `D M D` is SDD for every SDD `M` and positive diagonal `D`, so a factor `V Λ^½` spans
    /// the same cone.)
    fn basis_at(&self, x: &[f64]) -> DMatrix<f64> {
        SymmetricEigen::new(self.at(x)).eigenvectors
    }
}

fn dm3(m: &Matrix3<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(3, 3, m.as_slice())
}

fn dm6(m: &Matrix6<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, 6, m.as_slice())
}

/// The fit in scaled variables `ŝ` (`S_i = c_i Σ_k ŝ_ik E_k`, `c_i` such that each finger's
/// largest basis image moves the weighted residual by O(1)).
struct Prepared {
    fingers: usize,
    /// `c_i`.
    scale: Vec<f64>,
    /// `vec(W (sym K₀ − target) W)`.
    g0: DVector<f64>,
    /// Columns `c_i vec(W basis_ik W)`, 21 × 6F.
    g: DMatrix<f64>,
    /// Equalities in `ŝ`, rows scaled to unit largest coefficient.
    eq_rows: Vec<Row>,
    cons: Vec<PsdConstraint>,
    /// The start point in `ŝ`.
    start: Vec<f64>,
}

impl Prepared {
    /// Scales the problem. `Err(reason)`: an equality no finger moves is violated by `K₀`.
    fn new(p: &PsdFitProblem) -> Result<Self, String> {
        let nf = p.fingers.len();
        let w = sym6(&p.weight);
        let g0 = wvec(&w, &(p.k0 - p.target));
        let mut g = DMatrix::zeros(21, 6 * nf);
        let mut scale = vec![1.0; nf];
        for (i, f) in p.fingers.iter().enumerate() {
            let cols: Vec<DVector<f64>> = f.basis.iter().map(|b| wvec(&w, b)).collect();
            let big = cols.iter().map(|c| c.norm()).fold(0.0, f64::max);
            if big > 0.0 {
                scale[i] = 1.0 / big;
            }
            for (k, c) in cols.iter().enumerate() {
                g.set_column(6 * i + k, &(c * scale[i]));
            }
        }
        let k0s = sym6(&p.k0);
        let mut eq_rows = Vec::new();
        for (j, (e, b)) in p.equalities.iter().enumerate() {
            let e = sym6(e);
            let mut row = Vec::new();
            for (i, f) in p.fingers.iter().enumerate() {
                for (k, bk) in f.basis.iter().enumerate() {
                    let v = e.dot(&sym6(bk)) * scale[i];
                    row.push((6 * i + k, v));
                }
            }
            let rhs = b - e.dot(&k0s);
            let big = row.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
            let size = e.norm() * k0s.norm() + b.abs();
            if big > 0.0 {
                let row: Vec<(usize, f64)> = row
                    .into_iter()
                    .filter(|r| r.1 != 0.0)
                    .map(|(c, v)| (c, v / big))
                    .collect();
                eq_rows.push((row, rhs / big));
            } else if rhs.abs() > FEAS_TOL * size.max(1e-300) {
                return Err(format!(
                    "equality {j} cannot hold: no finger moves ⟨E, K⟩ and K₀ gives {} ≠ {b}",
                    e.dot(&k0s)
                ));
            }
        }
        let cons = Self::constraints(p, &scale);
        let start = p
            .fingers
            .iter()
            .zip(&scale)
            .flat_map(|(f, c)| sym3_coords(&f.start).map(|v| v / c))
            .collect();
        Ok(Self {
            fingers: nf,
            scale,
            g0,
            g,
            eq_rows,
            cons,
            start,
        })
    }

    /// The PSD constraints, scaled: `S_i/c_i − (s_min/c_i) I`, `±(K_θ − bound)/d_i` with
    /// `d_i = c_i ‖J‖²`, `W K W − μ I`.
    fn constraints(p: &PsdFitProblem, scale: &[f64]) -> Vec<PsdConstraint> {
        let e = sym3_basis();
        let w = sym6(&p.weight);
        let mut cons = Vec::new();
        for (i, f) in p.fingers.iter().enumerate() {
            let c = scale[i];
            cons.push(PsdConstraint {
                what: format!("S_{i} ⪰ s_min I"),
                n: 3,
                constant: DMatrix::identity(3, 3) * (-f.s_min / c),
                terms: (0..6).map(|k| (6 * i + k, dm3(&e[k]))).collect(),
            });
            let Some(jl) = &f.joint else { continue };
            let jn = jl.J.norm_squared();
            let d = if jn > 0.0 { c * jn } else { 1.0 };
            let off = (jl.offset + jl.offset.transpose()) * 0.5;
            for (bound, sign, name) in [(jl.lower, 1.0, "⪰ lower"), (jl.upper, -1.0, "⪯ upper")]
            {
                let Some(b) = bound else { continue };
                cons.push(PsdConstraint {
                    what: format!("joint stiffness of finger {i} {name}"),
                    n: 3,
                    constant: dm3(&((off - b) * (sign / d))),
                    terms: (0..6)
                        .map(|k| {
                            (
                                6 * i + k,
                                dm3(&(jl.J.transpose() * e[k] * jl.J * (sign * c / d))),
                            )
                        })
                        .collect(),
                });
            }
        }
        if let Some(mu) = p.stability {
            let mut terms = Vec::new();
            for (i, f) in p.fingers.iter().enumerate() {
                for (k, b) in f.basis.iter().enumerate() {
                    terms.push((6 * i + k, dm6(&(w * sym6(b) * w * scale[i]))));
                }
            }
            cons.push(PsdConstraint {
                what: "W K W ⪰ μ I".into(),
                n: 6,
                constant: dm6(&(w * sym6(&p.k0) * w - Matrix6::identity() * mu)),
                terms,
            });
        }
        cons
    }

    /// `‖W (K − target) W‖_F` at `ŝ`.
    fn objective(&self, x: &[f64]) -> f64 {
        let s = DVector::from_column_slice(&x[..6 * self.fingers]);
        (&self.g0 + &self.g * s).norm()
    }

    /// Whether `ŝ` meets every constraint to [`FEAS_TOL`] (scaled units, relative).
    fn feasible(&self, x: &[f64]) -> bool {
        let eq_ok = self.eq_rows.iter().all(|(row, rhs)| {
            let v: f64 = row.iter().map(|(c, a)| a * x[*c]).sum();
            let size: f64 = row.iter().map(|(c, a)| (a * x[*c]).abs()).sum::<f64>() + rhs.abs();
            (v - rhs).abs() <= FEAS_TOL * size.max(1e-300)
        });
        eq_ok
            && self.cons.iter().all(|c| {
                let e = SymmetricEigen::new(c.at(x)).eigenvalues;
                let big = e.amax().max(c.constant.norm());
                e.min() >= -FEAS_TOL * big.max(1e-300)
            })
    }

    /// One SOCP in the bases `bases` (one per constraint). Phase 1: minimize `τ ≥ −1` with
    /// `X_c + τ I − δ I` SDD in its basis; otherwise minimize the residual with `X_c − δ I` SDD.
    /// `None` if infeasible.
    fn step(
        &self,
        bases: &[DMatrix<f64>],
        phase1: bool,
    ) -> Result<Option<Vec<f64>>, StiffnessError> {
        let ns = 6 * self.fingers;
        let aux = ns; // t (phase 2) or τ (phase 1)
        let mut offsets = Vec::with_capacity(self.cons.len());
        let mut nvar = ns + 1;
        for c in &self.cons {
            offsets.push(nvar);
            nvar += 3 * c.n * (c.n - 1) / 2;
        }
        let mut qp = Conic::new(nvar);
        qp.linear(aux, 1.0);
        if phase1 {
            qp.ge(vec![(aux, 1.0)], -1.0);
        } else {
            let mut cone: Vec<Row> = vec![(vec![(aux, 1.0)], 0.0)];
            for r in 0..21 {
                let row = (0..ns)
                    .filter(|&j| self.g[(r, j)] != 0.0)
                    .map(|j| (j, self.g[(r, j)]))
                    .collect();
                cone.push((row, self.g0[r]));
            }
            qp.soc(cone);
        }
        let mut eqs = self.eq_rows.clone();
        let mut socs = Vec::new();
        for ((c, u), &base) in self.cons.iter().zip(bases).zip(&offsets) {
            // `X − δ I = U M Uᵀ` with `U` orthogonal ⇔ `Uᵀ X U − δ I = M`: each off-diagonal
            // entry of `M` is one block's `b`, each diagonal entry a sum of the blocks' `a`, `c`.
            let rot = |m: &DMatrix<f64>| {
                let r = u.transpose() * m * u;
                (&r + r.transpose()) * 0.5
            };
            let terms: Vec<(usize, DMatrix<f64>)> =
                c.terms.iter().map(|(v, m)| (*v, rot(m))).collect();
            let constant = rot(&c.constant);
            let pairs: Vec<(usize, usize)> = (0..c.n)
                .flat_map(|a| (a + 1..c.n).map(move |b| (a, b)))
                .collect();
            for a in 0..c.n {
                for b in a..c.n {
                    let mut row: Vec<(usize, f64)> = terms
                        .iter()
                        .filter(|(_, m)| m[(a, b)] != 0.0)
                        .map(|(v, m)| (*v, m[(a, b)]))
                        .collect();
                    if phase1 && a == b {
                        row.push((aux, 1.0));
                    }
                    for (k, &(i, j)) in pairs.iter().enumerate() {
                        let v = base + 3 * k;
                        if a == b && a == i {
                            row.push((v, -1.0));
                        } else if a == b && a == j {
                            row.push((v + 2, -1.0));
                        } else if (i, j) == (a, b) {
                            row.push((v + 1, -1.0));
                        }
                    }
                    let diag = if a == b { MARGIN } else { 0.0 };
                    eqs.push((row, diag - constant[(a, b)]));
                }
            }
            for k in 0..pairs.len() {
                let v = base + 3 * k;
                socs.push(vec![
                    (vec![(v, 1.0), (v + 2, 1.0)], 0.0),
                    (vec![(v + 1, 2.0)], 0.0),
                    (vec![(v, 1.0), (v + 2, -1.0)], 0.0),
                ]);
            }
        }
        qp.eq(eqs);
        for s in socs {
            qp.soc(s);
        }
        match qp.solve_with(&Settings::PSD_FIT)? {
            Outcome::Solved { x, .. } => Ok(Some(x)),
            Outcome::Infeasible { .. } => Ok(None),
        }
    }

    fn bases_at(&self, x: &[f64]) -> Vec<DMatrix<f64>> {
        self.cons.iter().map(|c| c.basis_at(x)).collect()
    }

    /// Phase 1 from the start point's bases: a strictly feasible `ŝ`, or the reason none was
    /// found.
    fn phase1(&self, solves: &mut usize) -> Result<Result<Vec<f64>, String>, StiffnessError> {
        let mut bases = self.bases_at(&self.start);
        let mut prev = f64::INFINITY;
        let mut last = self.start.clone();
        for _ in 0..MAX_ITERATIONS {
            *solves += 1;
            let Some(x) = self.step(&bases, true)? else {
                return Ok(Err("the equalities cannot hold together".into()));
            };
            last.clone_from(&x);
            let tau = x[6 * self.fingers];
            if tau < 0.0 && self.feasible(&x) {
                return Ok(Ok(x));
            }
            if prev - tau < REL_IMPROVEMENT * prev.abs().max(1e-3) {
                break;
            }
            prev = prev.min(tau);
            bases = self.bases_at(&x);
        }
        let worst = self
            .cons
            .iter()
            .map(|c| (SymmetricEigen::new(c.at(&last)).eigenvalues.min(), &c.what))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or("none", |w| w.1.as_str());
        Ok(Err(format!(
            "no S_i meets every PSD constraint: phase 1 stalled after {solves} SOCPs with \
             scaled violation {prev:.3e}, worst at `{worst}`"
        )))
    }

    /// The change-of-basis iterations from a feasible `x` (or, with `x = None`, from the start
    /// point's bases). Returns the best feasible `ŝ` and the residual after each accepted
    /// iterate.
    fn descend(&self, x: Option<Vec<f64>>, solves: &mut usize) -> Result<Descent, StiffnessError> {
        let mut history = Vec::new();
        let mut best: Option<(Vec<f64>, f64)> = x.map(|x| {
            let f = self.objective(&x);
            history.push(f);
            (x, f)
        });
        let mut bases = match &best {
            Some((x, _)) => self.bases_at(x),
            None => self.bases_at(&self.start),
        };
        for _ in 0..MAX_ITERATIONS {
            *solves += 1;
            let step = match self.step(&bases, false) {
                Ok(Some(x)) => x,
                // The previous iterate is feasible in these bases: infeasibility or a failure
                // here is numerical, and the best iterate stands.
                Ok(None) | Err(_) if best.is_some() => break,
                // From the start point's bases: phase 1 decides (and reports a failure).
                Ok(None) | Err(_) => return Ok(None),
            };
            let f = self.objective(&step);
            if !self.feasible(&step) {
                if best.is_some() {
                    break;
                }
                bases = self.bases_at(&step);
                continue;
            }
            let prev = best.as_ref().map_or(f64::INFINITY, |b| b.1);
            if f > prev {
                break;
            }
            history.push(f);
            bases = self.bases_at(&step);
            best = Some((step, f));
            if (prev.is_finite() && prev - f <= REL_IMPROVEMENT * prev) || f < 1e-12 {
                break;
            }
        }
        Ok(best.map(|(x, _)| (x, history)))
    }
}

/// What [`fit`] found: the best feasible `ŝ`'s fit and the residual of each accepted iterate.
struct Trace {
    fit: PsdFit,
    #[cfg_attr(not(test), allow(dead_code))] // read by the monotonicity test
    history: Vec<f64>,
}

/// [`psd_fit`] with the residual of every accepted iterate (non-increasing).
fn fit(p: &PsdFitProblem) -> Result<Result<Trace, String>, StiffnessError> {
    validate(p)?;
    for (i, f) in p.fingers.iter().enumerate() {
        if let Some(JointLimits {
            lower: Some(lo),
            upper: Some(up),
            ..
        }) = &f.joint
        {
            let gap = SymmetricEigen::new(up - lo).eigenvalues.min();
            if gap < 0.0 {
                return Ok(Err(format!(
                    "finger {i}: lower ⋠ upper (λ_min(upper − lower) = {gap:.3e})"
                )));
            }
        }
    }
    let prep = match Prepared::new(p) {
        Ok(prep) => prep,
        Err(reason) => return Ok(Err(reason)),
    };
    let mut solves = 0;
    let mut found = prep.descend(None, &mut solves)?;
    if found.is_none() {
        let x = match prep.phase1(&mut solves)? {
            Ok(x) => x,
            Err(reason) => return Ok(Err(reason)),
        };
        found = prep.descend(Some(x), &mut solves)?;
    }
    let Some((x, history)) = found else {
        return Err(StiffnessError::Solver {
            status: "no feasible iterate after phase 1".into(),
        });
    };
    Ok(Ok(Trace {
        fit: report(p, &prep, &x, solves),
        history,
    }))
}

/// The fit of `ŝ` in the problem's units.
fn report(p: &PsdFitProblem, prep: &Prepared, x: &[f64], iterations: usize) -> PsdFit {
    let s: Vec<Matrix3<f64>> = (0..prep.fingers)
        .map(|i| sym3_from(&x[6 * i..6 * i + 6]) * prep.scale[i])
        .collect();
    let k = stiffness_of(p, &s);
    let w = sym6(&p.weight);
    let weighted_residual = (w * (k - p.target) * w).norm();
    PsdFit {
        min_slack: min_slack(p, &s, &k),
        S: s,
        K: k,
        weighted_residual,
        iterations,
    }
}

/// `sym K = sym(K₀ + Σ_i Σ_k s_ik basis_ik)`.
fn stiffness_of(p: &PsdFitProblem, s: &[Matrix3<f64>]) -> Matrix6<f64> {
    let mut k = p.k0;
    for (f, si) in p.fingers.iter().zip(s) {
        for (b, v) in f.basis.iter().zip(sym3_coords(si)) {
            k += b * v;
        }
    }
    sym6(&k)
}

/// Smallest eigenvalue over all PSD constraints, each over the larger spectral norm of its two
/// sides.
fn min_slack(p: &PsdFitProblem, s: &[Matrix3<f64>], k: &Matrix6<f64>) -> f64 {
    let rel3 = |a: &Matrix3<f64>, b: &Matrix3<f64>| {
        let e = SymmetricEigen::new(a - b).eigenvalues.min();
        let big = a.norm().max(b.norm()).max(1e-300);
        e / big
    };
    let mut out = f64::INFINITY;
    for (f, si) in p.fingers.iter().zip(s) {
        out = out.min(rel3(si, &(Matrix3::identity() * f.s_min)));
        if let Some(jl) = &f.joint {
            let kt = jl.J.transpose() * si * jl.J + (jl.offset + jl.offset.transpose()) * 0.5;
            if let Some(lo) = jl.lower {
                out = out.min(rel3(&kt, &lo));
            }
            if let Some(up) = jl.upper {
                out = out.min(rel3(&up, &kt));
            }
        }
    }
    if let Some(mu) = p.stability {
        let w = sym6(&p.weight);
        let wkw = w * k * w;
        let e = SymmetricEigen::new(wkw - Matrix6::identity() * mu)
            .eigenvalues
            .min();
        out = out.min(e / wkw.norm().max(mu).max(1e-300));
    }
    out
}

/// The per-finger PSD stiffness fit (thesis §3.3.3, Eq. 3.37, with each finger's fingertip
/// stiffness `S_i ⪰ s_min I` free, Fig. 3.7): see the [module docs](self) for the program.
/// Solved by iterative change of basis with scaled-diagonally-dominant cones (Ahmadi & Hall):
/// one Clarabel SOCP per basis, at most 40 (plus at most 40 of phase 1), stopping when the
/// residual improves by less than 1e-7 relatively. The result is *feasible* for the SDP (an
/// inner approximation, every constraint with a 1e-8 scaled margin), so its
/// `weighted_residual` is an upper bound on the SDP optimum.
///
/// `Err` for malformed input: non-finite entries ([`StiffnessError::NonFinite`]), `W` not
/// symmetric positive definite ([`StiffnessError::NotPositiveDefinite`]), an asymmetric target
/// or bound or a negative μ ([`StiffnessError::InvalidOption`]), `s_min < 0`
/// ([`StiffnessError::InvalidStiffness`]), no fingers ([`StiffnessError::NoSprings`]); and
/// [`StiffnessError::Solver`] if Clarabel fails before any feasible iterate. An empty feasible
/// set is [`PsdFitVerdict::Infeasible`].
pub fn psd_fit(p: &PsdFitProblem) -> Result<PsdFitVerdict, StiffnessError> {
    Ok(match fit(p)? {
        Ok(t) => PsdFitVerdict::Fitted(t.fit),
        Err(reason) => PsdFitVerdict::Infeasible { reason },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use crate::screw::Wrench;
    use crate::stiffness::{ContactStiffness, DESIRED_STABILITY_MARGIN, SpringSet};
    use nalgebra::{Rotation3, Vector3, Vector6};
    use proptest::prelude::*;

    /// Independent check that a fit meets every constraint of `p` to `tol` relative (each PSD
    /// constraint's smallest eigenvalue over the larger norm of its sides; each equality over
    /// `‖E‖‖K‖ + |b|`), and that `K` and the residual are those of its `S`.
    fn check_feasible(p: &PsdFitProblem, fit: &PsdFit, tol: f64) -> Result<(), String> {
        let psd = |what: String, a: Matrix3<f64>, b: Matrix3<f64>| {
            let e = SymmetricEigen::new(a - b).eigenvalues.min();
            let big = a.norm().max(b.norm()).max(1e-300);
            if e < -tol * big {
                Err(format!("{what}: λ_min {e:e} (scale {big:e})"))
            } else {
                Ok(())
            }
        };
        let mut k = p.k0;
        for (i, (f, s)) in p.fingers.iter().zip(&fit.S).enumerate() {
            if asymmetry3(s) > 1e-12 {
                return Err(format!("S_{i} asymmetric"));
            }
            psd(format!("S_{i} ⪰ s_min"), *s, Matrix3::identity() * f.s_min)?;
            let c = [
                s[(0, 0)],
                s[(1, 1)],
                s[(2, 2)],
                s[(0, 1)],
                s[(0, 2)],
                s[(1, 2)],
            ];
            for (b, v) in f.basis.iter().zip(c) {
                k += b * v;
            }
            if let Some(jl) = &f.joint {
                let kt = jl.J.transpose() * s * jl.J + (jl.offset + jl.offset.transpose()) * 0.5;
                if let Some(lo) = jl.lower {
                    psd(format!("joint {i} lower"), kt, lo)?;
                }
                if let Some(up) = jl.upper {
                    psd(format!("joint {i} upper"), up, kt)?;
                }
            }
        }
        let k = (k + k.transpose()) * 0.5;
        if (k - fit.K).norm() > 1e-12 * k.norm() {
            return Err("K is not that of S".into());
        }
        let w = p.weight;
        if let Some(mu) = p.stability {
            let wkw = w * k * w;
            let e = SymmetricEigen::new(wkw - Matrix6::identity() * mu)
                .eigenvalues
                .min();
            if e < -tol * wkw.norm().max(mu) {
                return Err(format!("stability: λ_min {e:e}"));
            }
        }
        for (j, (e, b)) in p.equalities.iter().enumerate() {
            let v = e.dot(&k);
            if (v - b).abs() > tol * (e.norm() * k.norm() + b.abs()) {
                return Err(format!("equality {j}: {v:e} ≠ {b:e}"));
            }
        }
        let res = (w * (k - p.target) * w).norm();
        if (res - fit.weighted_residual).abs() > 1e-12 * (1.0 + res) {
            return Err(format!("residual {res} vs {}", fit.weighted_residual));
        }
        Ok(())
    }

    #[derive(serde::Deserialize)]
    struct Case {
        name: String,
        optimum: Option<f64>,
        problem: PsdFitProblem,
    }

    #[derive(serde::Deserialize)]
    struct Cases {
        cases: Vec<Case>,
    }

    /// Against a real SDP (`tests/fixtures/psd_fit/make_fixtures.py`: CVXPY + Clarabel with PSD
    /// cones): every fit is feasible to 1e-9 and within 1e-4 relative (+1e-9) of the optimum;
    /// the SDP's infeasible cases are `Infeasible` here too.
    #[test]
    fn psd_fit_matches_the_sdp_fixtures() {
        let cases: Cases =
            serde_json::from_str(include_str!("../../tests/fixtures/psd_fit/cases.json"))
                .expect("fixtures parse");
        assert!(cases.cases.len() >= 20);
        let mut worst: f64 = 0.0;
        let mut iters = Vec::new();
        for c in &cases.cases {
            let t0 = std::time::Instant::now();
            let v = psd_fit(&c.problem).unwrap_or_else(|e| panic!("{}: {e}", c.name));
            let dt = t0.elapsed();
            match (c.optimum, v) {
                (Some(opt), PsdFitVerdict::Fitted(fit)) => {
                    check_feasible(&c.problem, &fit, 1e-9)
                        .unwrap_or_else(|e| panic!("{}: infeasible fit: {e}", c.name));
                    let gap = (fit.weighted_residual - opt) / opt;
                    println!(
                        "{}: SDP {opt:.9} fit {:.9} gap {gap:+.2e} iterations {} min_slack {:.1e} ({dt:.1?})",
                        c.name, fit.weighted_residual, fit.iterations, fit.min_slack
                    );
                    assert!(
                        (fit.weighted_residual - opt).abs() <= 1e-4 * opt + 1e-9,
                        "{}: residual {} vs SDP optimum {opt} (gap {gap:e})",
                        c.name,
                        fit.weighted_residual
                    );
                    worst = worst.max(gap.abs());
                    iters.push(fit.iterations);
                }
                (None, PsdFitVerdict::Infeasible { reason }) => {
                    println!("{}: infeasible as the SDP: {reason} ({dt:.1?})", c.name);
                }
                (opt, v) => panic!("{}: SDP {opt:?}, fit {v:?}", c.name),
            }
        }
        iters.sort_unstable();
        println!(
            "max relative gap {worst:.2e}; iterations median {} max {}",
            iters[iters.len() / 2],
            iters[iters.len() - 1]
        );
    }

    fn force(c: &PointContact, f: Vector3<f64>, tau: f64) -> ContactForce {
        let torsion = c.n.into_inner() * tau;
        ContactForce {
            local: [0.0; 4],
            force_O: f,
            torsion_O: torsion,
            wrench_O: Wrench::from_force_at(f, &c.p) + Wrench::pure_moment(torsion),
            ratio: 0.0,
        }
    }

    fn unit(v: [f64; 3]) -> Vector3<f64> {
        let v = Vector3::from(v);
        if v.norm() < 1e-3 {
            Vector3::z()
        } else {
            v.normalize()
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// `nguyen_map` is `SpringSet::stiffness` for the same `K_F` (random frames and
        /// stiffnesses per contact, hard, soft and frictionless contacts, random forces), to
        /// 1e-9 relative; a soft finger's torsion spring is the only difference.
        #[test]
        fn nguyen_map_matches_spring_set(
            pts in prop::collection::vec(prop::array::uniform3(-0.05..0.05f64), 3),
            ns in prop::collection::vec(prop::array::uniform3(-1.0..1.0f64), 3),
            fs in prop::collection::vec(prop::array::uniform3(-2.0..2.0f64), 3),
            rots in prop::collection::vec(prop::array::uniform3(-3.0..3.0f64), 3),
            ks in prop::collection::vec(prop::array::uniform3(10.0..2000.0f64), 3),
            models in prop::collection::vec(0..3usize, 3),
            q in prop::array::uniform3(-0.05..0.05f64),
        ) {
            let q = Point3::from(Vector3::from(q));
            let mut contacts = Vec::new();
            let mut forces = Vec::new();
            let mut stiff = Vec::new();
            let mut kf = Vec::new();
            for i in 0..3 {
                let model = [
                    ContactModel::HardFinger { mu: 1.0 },
                    ContactModel::SoftFinger { mu: 1.0, mu_t: 0.01 },
                    ContactModel::Frictionless,
                ][models[i]];
                let n = unit(ns[i]);
                let c = PointContact::new(Point3::from(Vector3::from(pts[i])), n, model).unwrap();
                let f = Vector3::from(fs[i]);
                let f = if models[i] == 2 { n * f.dot(&n) } else { f };
                forces.push(force(&c, f, 0.01));
                let r = *Rotation3::new(Vector3::from(rots[i])).matrix();
                let s = r * Matrix3::from_diagonal(&Vector3::from(ks[i])) * r.transpose();
                stiff.push(ContactStiffness {
                    normal: if models[i] == 2 { (n.transpose() * s * n)[0] } else { ks[i][0] },
                    tangential: [ks[i][1], ks[i][2]],
                    torsional: 0.5,
                    frame: if models[i] == 2 { None } else { Some(r) },
                });
                kf.push(s);
                contacts.push(c);
            }
            let springs = SpringSet::from_contacts(&contacts, &forces, &stiff).unwrap();
            let g = springs.stiffness(&q).unwrap();
            let (k0, bases) = nguyen_map(&contacts, &forces, &q).unwrap();
            let mut k = k0;
            for (i, (b, s)) in bases.iter().zip(&kf).enumerate() {
                for (bk, v) in b.iter().zip(sym3_coords(s)) {
                    k += bk * v;
                }
                if models[i] == 1 {
                    let n = contacts[i].n.into_inner();
                    let a = Vector6::new(0.0, 0.0, 0.0, n.x, n.y, n.z);
                    k += a * a.transpose() * 0.5;
                }
            }
            prop_assert!((k - g.k).norm() <= 1e-9 * g.k.norm(), "{} vs {}", k, g.k);
            prop_assert!((k0 - g.kp).norm() <= 1e-9 * g.k.norm().max(1e-300));
        }
    }

    /// A random fit: random congruence maps `S ↦ Aᵀ S A` (A 3×6), `k0` small, optional joint
    /// limits and stability.
    fn random_problem(seed: u64, reachable: bool) -> (PsdFitProblem, Vec<Matrix3<f64>>) {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut rnd = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let e = sym3_basis();
        let mut fingers = Vec::new();
        let mut truth = Vec::new();
        let mut k = Matrix6::from_fn(|_, _| 0.0);
        for _ in 0..3 {
            let a = nalgebra::Matrix3x6::from_fn(|_, _| rnd());
            let basis = e.map(|ek| a.transpose() * ek * a);
            let m = Matrix3::from_fn(|_, _| rnd());
            let s = m * m.transpose() + Matrix3::identity() * 0.1;
            for (b, v) in basis.iter().zip(sym3_coords(&s)) {
                k += b * v;
            }
            truth.push(s);
            fingers.push(PsdFinger {
                basis,
                s_min: 0.05,
                joint: None,
                start: Matrix3::identity(),
            });
        }
        let noise = Matrix6::from_fn(|_, _| rnd());
        let target = if reachable {
            k
        } else {
            k + (noise + noise.transpose()) * 0.5
        };
        let p = PsdFitProblem {
            k0: Matrix6::zeros(),
            target,
            weight: Matrix6::identity(),
            fingers,
            stability: (!reachable && seed.is_multiple_of(2)).then_some(0.05),
            equalities: Vec::new(),
        };
        (p, truth)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// The residual of the accepted iterates never increases, and the fit is feasible.
        #[test]
        fn psd_fit_residual_never_increases(seed in 0u64..10_000) {
            let (p, _) = random_problem(seed, false);
            let t = fit(&p).unwrap().unwrap();
            for w in t.history.windows(2) {
                prop_assert!(w[1] <= w[0], "{:?}", t.history);
            }
            let last = *t.history.last().unwrap();
            prop_assert!((last - t.fit.weighted_residual).abs() <= 1e-12 * last);
            check_feasible(&p, &t.fit, 1e-9).map_err(TestCaseError::fail)?;
        }

        /// A target built from random `S_i ⪰ s_min I` is fitted to ~0.
        #[test]
        fn psd_fit_reaches_a_reachable_target(seed in 0u64..10_000) {
            let (p, _) = random_problem(seed, true);
            let PsdFitVerdict::Fitted(f) = psd_fit(&p).unwrap() else {
                return Err(TestCaseError::fail("infeasible"));
            };
            prop_assert!(f.weighted_residual <= 1e-6 * p.target.norm(), "{}", f.weighted_residual);
            check_feasible(&p, &f, 1e-9).map_err(TestCaseError::fail)?;
        }

        /// `lower ⪰ upper` (strictly somewhere) is infeasible, whatever the rest.
        #[test]
        fn psd_fit_infeasible_joint_bounds(seed in 0u64..10_000, gap in 1e-3..10.0f64) {
            let (mut p, _) = random_problem(seed, false);
            let j = Matrix3::identity() * 0.05;
            let up = Matrix3::identity() * 0.01;
            p.fingers[1].joint = Some(JointLimits {
                J: j,
                offset: Matrix3::zeros(),
                lower: Some(up + Matrix3::identity() * gap),
                upper: Some(up),
            });
            let v = psd_fit(&p).unwrap();
            prop_assert!(matches!(v, PsdFitVerdict::Infeasible { .. }), "{:?}", v);
        }
    }

    /// Joint limits that are consistent but together with `s_min` leave nothing: `upper` below
    /// `Jᵀ s_min J` — phase 1 reports the joint bound.
    #[test]
    fn psd_fit_phase1_reports_infeasible_joint_cap() {
        let (mut p, _) = random_problem(7, false);
        p.fingers[0].joint = Some(JointLimits {
            J: Matrix3::identity(),
            offset: Matrix3::zeros(),
            lower: None,
            upper: Some(Matrix3::identity() * 0.01),
        });
        match psd_fit(&p).unwrap() {
            PsdFitVerdict::Infeasible { reason } => {
                assert!(reason.contains("joint stiffness of finger 0"), "{reason}");
            }
            v => panic!("{v:?}"),
        }
    }

    #[test]
    fn psd_fit_rejects_bad_input() {
        let (p, _) = random_problem(1, false);
        let mut q = p.clone();
        q.weight[(0, 0)] = -1.0;
        assert!(matches!(
            psd_fit(&q),
            Err(StiffnessError::NotPositiveDefinite { .. })
        ));
        let mut q = p.clone();
        q.target[(0, 1)] = f64::NAN;
        assert!(matches!(psd_fit(&q), Err(StiffnessError::NonFinite { .. })));
        let mut q = p.clone();
        q.fingers[2].s_min = -1.0;
        assert!(matches!(
            psd_fit(&q),
            Err(StiffnessError::InvalidStiffness { index: 2, .. })
        ));
        let mut q = p.clone();
        q.fingers.clear();
        assert!(matches!(psd_fit(&q), Err(StiffnessError::NoSprings)));
        let mut q = p;
        q.stability = Some(-0.1);
        assert!(matches!(
            psd_fit(&q),
            Err(StiffnessError::InvalidOption { .. })
        ));
        let c = [
            PointContact::new(Point3::origin(), Vector3::x(), ContactModel::Frictionless).unwrap(),
        ];
        assert!(matches!(
            nguyen_map(&c, &[], &Point3::origin()),
            Err(StiffnessError::DimensionMismatch { .. })
        ));
    }

    /// The pegs problem of the shipped scenario (`scenarios/pegs.ron`), as the harness builds
    /// it: contacts and equilibrium forces of `plan_grasp`, desired `K` and `W = K_des^{-½}`
    /// (equal to the harness's `K̃_des^{-½}` on `T K T`) of `compliance_center_springs`.
    pub(crate) fn pegs_problem(exact_center: bool) -> (PsdFitProblem, f64) {
        use crate::harness::setup;
        use crate::scenario::{Scenario, SpringSynthesis};
        use crate::stiffness::{DesiredStiffness, SpringLayout, desired_stiffness};
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/pegs.ron");
        let scn = Scenario::load(&path).expect("pegs loads");
        let object = setup::build_object(&scn.shape).expect("object");
        let hand = crate::hand::HandModel::load(&scn.urdf, &scn.tendons).expect("hand");
        let plan = setup::plan_grasp(&scn, 0, &object, &hand).expect("plan");
        let SpringSynthesis::ComplianceCenter(cc) = &scn.grasps[0].springs else {
            panic!("pegs synthesizes a compliance centre");
        };
        let s = scn.control.stiffness_scale;
        let kd = crate::harness::synthesis::desired_matrix(cc, s);
        let k_min = 1e-3 * cc.k_translation * s;
        let d = DesiredStiffness {
            k: kd,
            reference: plan.reference_O,
            size: object.size,
            k_min,
            include_kp: true,
            exact_center,
            layout: SpringLayout::Oriented,
        };
        let today = desired_stiffness(&plan.contacts, &plan.forces.contacts, &d).expect("fit");
        if exact_center {
            let shipped = plan.desired_fit.expect("synthesized").weighted_residual;
            assert!((shipped - today.weighted_residual).abs() <= 1e-12 * shipped);
        }
        let (k0, bases) =
            nguyen_map(&plan.contacts, &plan.forces.contacts, &plan.reference_O).unwrap();
        let w = relative_weight(&kd);
        let equalities = if exact_center {
            compliance_center_rows()
        } else {
            Vec::new()
        };
        let p = PsdFitProblem {
            k0,
            target: kd,
            weight: w,
            fingers: bases
                .into_iter()
                .map(|basis| PsdFinger {
                    basis,
                    s_min: k_min,
                    joint: None,
                    start: Matrix3::identity() * cc.k_translation * s,
                })
                .collect(),
            stability: Some(DESIRED_STABILITY_MARGIN),
            equalities,
        };
        (p, today.weighted_residual)
    }

    /// On the shipped pegs grasp the PSD fit is no worse than today's oriented-spring fit, with
    /// and without the exact compliance centre.
    #[test]
    fn psd_fit_pegs_is_not_worse_than_oriented_springs() {
        for exact in [true, false] {
            let (p, today) = pegs_problem(exact);
            let t0 = std::time::Instant::now();
            let PsdFitVerdict::Fitted(f) = psd_fit(&p).unwrap() else {
                panic!("pegs infeasible");
            };
            let dt = t0.elapsed();
            check_feasible(&p, &f, 1e-9).unwrap();
            let mut free = p.clone();
            free.stability = None;
            let PsdFitVerdict::Fitted(g) = psd_fit(&free).unwrap() else {
                panic!("pegs infeasible without stability");
            };
            println!(
                "pegs exact centre {exact}: today {today:.9}, PSD fit {:.9} ({} SOCPs, {dt:.1?}, \
                 min slack {:.1e}); without the stability margin {:.9} ({} SOCPs)",
                f.weighted_residual, f.iterations, f.min_slack, g.weighted_residual, g.iterations
            );
            // Not worse, up to the fit's 1e-8 feasibility margin (today's stability refit
            // holds its SDD cut only to the solver's tolerance).
            assert!(
                f.weighted_residual <= today * (1.0 + 1e-6),
                "PSD fit {} worse than today's {today}",
                f.weighted_residual
            );
        }
    }
}
