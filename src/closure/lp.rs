//! Clarabel plumbing shared by the planar and spatial tests: the margin LP over generating
//! vectors (Thm 2.5) and the exact-cone SOCP, both assembled directly in CSC form.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K`. Both problems below maximize the
//! margin `s` (variable last), so `q = (0, …, 0, −1)`, `P = 0`. Rows: the equilibrium rows and the
//! normalization row form one zero cone, followed by the contact cones. The multipliers `z` of
//! the first `D` rows are the certificate twist (see the module docs of [`super`]).
//!
//! Settings: [`Settings::margin`] (where the tolerances come from). Performance: a grasp's
//! problems are tiny (≈ 10–30 variables), so Clarabel's setup (KKT assembly, AMD ordering,
//! symbolic factorization) is ≈ 15–25 % of a solve. Each thread keeps the last few set-up
//! solvers keyed by problem shape and only overwrites their values
//! ([`solver::with_cached_solver`]); the result is bit-for-bit that of a fresh solver (tested). The
//! remaining cost is the interior-point iterations themselves (a few µs each here, 7 for the SOCP
//! of three hard fingers, 9 for their m = 8 pyramid LP), which bounds what any formulation through
//! Clarabel can reach.

use super::{ClosureError, MARGIN_TOL, RANK_TOL};
use crate::solver::{self, Settings, Status};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{SMatrix, SVector, SymmetricEigen, Vector6};

/// What a margin problem returned.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Raw<const D: usize> {
    /// The optimal margin `s*`, or `−∞` when no internal force exists at all.
    pub margin: f64,
    /// The multipliers of the equilibrium rows (certificate, scaled coordinates).
    pub dual: SVector<f64, D>,
}

/// A decided closure question in scaled coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Decision<const D: usize> {
    /// Force closure with this margin.
    Closure(f64),
    /// Not closure; unit certificate in scaled coordinates.
    Not(SVector<f64, D>),
}

fn solve<const D: usize>(
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Result<Raw<D>, ClosureError> {
    solve_primal(a, b, cones).map(|(r, _)| r)
}

/// Solves a margin problem whose first cone is `ZeroConeT(D + 1)` (equilibrium rows, then the
/// normalization row) and whose second is non-negative.
///
/// When the equality-normalized problem stalls (it is ill-conditioned when every internal force
/// has nearly zero total normal force, so the normalized one is huge), the normalization is
/// relaxed to `Σ f_n ≤ 1` — moving its row into the non-negative cone. That problem is always
/// feasible (`c = 0, s = 0`) and compact, its optimum is `max(s*, 0)`, and its dual gives the same
/// certificate (`λ = 0` at `s* = 0`), so only the signed margin of non-closure grasps is lost.
fn solve_primal<const D: usize>(
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Result<(Raw<D>, Vec<f64>), ClosureError> {
    let n = a.n;
    let p = CscMatrix::zeros((n, n));
    let mut q = vec![0.0; n];
    q[n - 1] = -1.0;
    let mut last = SolverStatus::Unsolved;
    for attempt in 0..2 {
        match solve_once::<D>(&p, &q, a, b, cones, attempt)? {
            Ok(r) => return Ok(r),
            Err(status) => last = status,
        }
    }
    let mut relaxed = cones.to_vec();
    if let (SupportedConeT::ZeroConeT(z), SupportedConeT::NonnegativeConeT(nn)) =
        (&cones[0], &cones[1])
    {
        relaxed[0] = SupportedConeT::ZeroConeT(z - 1);
        relaxed[1] = SupportedConeT::NonnegativeConeT(nn + 1);
        for attempt in 0..3 {
            match solve_once::<D>(&p, &q, a, b, &relaxed, attempt)? {
                Ok(r) => return Ok(r),
                Err(status) => last = status,
            }
        }
    }
    Err(ClosureError::Solver { status: last })
}

type Attempt<const D: usize> = Result<(Raw<D>, Vec<f64>), SolverStatus>;

fn solve_once<const D: usize>(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    attempt: usize,
) -> Result<Attempt<D>, ClosureError> {
    if attempt == 0 {
        with_cached_solver(p, q, a, b, cones, |solver| read_solution::<D>(solver, a.n))
    } else {
        let mut solver = new_solver(p, q, a, b, cones, attempt)?;
        solver.solve();
        Ok(read_solution::<D>(&solver, a.n))
    }
}

/// A solver set up with the settings of `attempt` ([`Settings::margin`]).
fn new_solver(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    attempt: usize,
) -> Result<DefaultSolver<f64>, ClosureError> {
    solver::Problem { p, q, a, b, cones }
        .setup(&Settings::margin(attempt))
        .map_err(setup_error)
}

fn setup_error(e: clarabel::solver::SolverError) -> ClosureError {
    ClosureError::SolverSetup {
        message: e.to_string(),
    }
}

fn read_solution<const D: usize>(solver: &DefaultSolver<f64>, n: usize) -> Attempt<D> {
    let sol = &solver.solution;
    let dual = SVector::<f64, D>::from_fn(|i, _| sol.z[i]);
    match Status::from(sol.status) {
        Status::Solved => Ok((
            Raw {
                margin: sol.x[n - 1],
                dual,
            },
            sol.x.clone(),
        )),
        Status::Infeasible => Ok((
            Raw {
                margin: f64::NEG_INFINITY,
                dual,
            },
            Vec::new(),
        )),
        Status::Failed(status) => Err(status),
    }
}

/// Runs `read` on a solved instance of the problem with the attempt-0 settings, reusing a
/// solver set up earlier on this thread for the same shape ([`solver::with_cached_solver`]:
/// bit-for-bit a fresh solver's result, tested below). Attempt 0 disables presolve and
/// equilibration, which the reuse needs; the fallbacks always set up fresh solvers.
fn with_cached_solver<R>(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    read: impl FnOnce(&DefaultSolver<f64>) -> R,
) -> Result<R, ClosureError> {
    let problem = solver::Problem { p, q, a, b, cones };
    solver::with_cached_solver(&Settings::margin(0), &problem, read).map_err(setup_error)
}

macro_rules! rank_deficiency_fn {
    ($name:ident, $d:literal) => {
        /// Rank test of the Gram matrix `Σ g gᵀ` of the (scaled) generators: `None` when full
        /// rank, else the unit eigenvector of the smallest eigenvalue (a twist reciprocal to every
        /// generator up to the rank tolerance [`RANK_TOL`] on singular values).
        pub(crate) fn $name(gram: &SMatrix<f64, $d, $d>) -> Option<SVector<f64, $d>> {
            let eig = SymmetricEigen::new(*gram);
            let (mut imin, mut imax) = (0, 0);
            for i in 0..$d {
                if eig.eigenvalues[i] < eig.eigenvalues[imin] {
                    imin = i;
                }
                if eig.eigenvalues[i] > eig.eigenvalues[imax] {
                    imax = i;
                }
            }
            let lmax = eig.eigenvalues[imax];
            if lmax.is_nan() || lmax <= 0.0 || eig.eigenvalues[imin] <= RANK_TOL * RANK_TOL * lmax {
                Some(eig.eigenvectors.column(imin).into_owned())
            } else {
                None
            }
        }
    };
}
rank_deficiency_fn!(rank_deficiency3, 3);
rank_deficiency_fn!(rank_deficiency6, 6);

/// Turns a solved margin problem into a decision.
pub(crate) fn decide<const D: usize>(raw: Raw<D>) -> Result<Decision<D>, ClosureError> {
    if raw.margin > MARGIN_TOL {
        return Ok(Decision::Closure(raw.margin));
    }
    let norm = raw.dual.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(ClosureError::Solver {
            status: SolverStatus::NumericalError,
        });
    }
    Ok(Decision::Not(raw.dual / norm))
}

/// Lower bound on the margin variable: `s ≥ −S_LOWER`. It makes the feasible set compact (so
/// infeasibility is always detected cleanly and the optimum exists) without changing the
/// verdict; a margin of exactly `−S_LOWER` means "at least that far from closure".
const S_LOWER: f64 = 1.0;

/// The margin LP over generating vectors `g_j` with weights `w_j > 0` (Thm 2.5):
/// `max s  s.t.  Σ α_j g_j = 0,  Σ α_j = 1,  α_j ≥ w_j s`.
///
/// With `w_j = 1/mᵢ` for the `mᵢ` generators of contact `i` (whose mean is the unit normal push
/// `eᵢ`), this is exactly the margin problem with the pyramid as the contact's cone.
///
/// Size: `N + 1` variables, `D + 1 + N` rows, `(D + 2)·N + N` non-zeros at most.
pub(crate) fn vector_closure_lp<const D: usize>(
    gens: &[SVector<f64, D>],
    weights: &[f64],
) -> Result<Raw<D>, ClosureError> {
    let (a, b, cones) = build_lp(gens, weights);
    solve::<D>(&a, &b, &cones)
}

fn build_lp<const D: usize>(gens: &[SVector<f64, D>], weights: &[f64]) -> Problem {
    debug_assert_eq!(gens.len(), weights.len());
    let nn = gens.len();
    // Rows: D equilibrium + 1 normalization (zero cone), N margins + 1 bound s ≥ −1 (≥ 0).
    let rows = D + 2 + nn;
    let cols = nn + 1;
    let mut colptr = Vec::with_capacity(cols + 1);
    let mut rowval = Vec::with_capacity((D + 3) * nn);
    let mut nzval = Vec::with_capacity((D + 3) * nn);
    colptr.push(0);
    for (j, g) in gens.iter().enumerate() {
        for r in 0..D {
            if g[r] != 0.0 {
                rowval.push(r);
                nzval.push(g[r]);
            }
        }
        rowval.push(D);
        nzval.push(1.0);
        rowval.push(D + 1 + j);
        nzval.push(-1.0);
        colptr.push(rowval.len());
    }
    for (j, w) in weights.iter().enumerate() {
        rowval.push(D + 1 + j);
        nzval.push(*w);
    }
    rowval.push(D + 1 + nn);
    nzval.push(-1.0);
    colptr.push(rowval.len());
    let a = CscMatrix::new(rows, cols, colptr, rowval, nzval);
    let mut b = vec![0.0; rows];
    b[D] = 1.0;
    b[D + 1 + nn] = S_LOWER;
    let cones = vec![
        SupportedConeT::ZeroConeT(D + 1),
        SupportedConeT::NonnegativeConeT(nn + 1),
    ];
    (a, b, cones)
}

/// The cone of one contact in the exact SOCP, in local coordinates ordered
/// `(f_n, [f_t1, f_t2], [τ'])` where `τ' = τ/ℓ` (so its column is a unit pure moment).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Cone {
    /// `f_n ≥ s` (frictionless, or μ = 0 and no torsion).
    Normal,
    /// `‖f_t‖ ≤ μ (f_n − s)`.
    Friction {
        /// μ.
        mu: f64,
    },
    /// Friction plus `|τ'| ≤ μ_t' (f_n − s)`, `μ_t' = μ_t/ℓ`.
    Soft {
        /// μ.
        mu: f64,
        /// μ_t / ℓ.
        mu_t: f64,
    },
    /// μ = 0 with torsion: `|τ'| ≤ μ_t' (f_n − s)`.
    Torsion {
        /// μ_t / ℓ.
        mu_t: f64,
    },
}

impl Cone {
    fn ncols(&self) -> usize {
        match self {
            Cone::Normal => 1,
            Cone::Friction { .. } => 3,
            Cone::Soft { .. } => 4,
            Cone::Torsion { .. } => 2,
        }
    }
    fn nn_rows(&self) -> usize {
        match self {
            Cone::Normal => 1,
            Cone::Friction { .. } => 0,
            Cone::Soft { .. } | Cone::Torsion { .. } => 2,
        }
    }
    fn soc_rows(&self) -> usize {
        match self {
            Cone::Friction { .. } | Cone::Soft { .. } => 3,
            _ => 0,
        }
    }
}

/// One contact of the exact SOCP: its cone and the scaled wrench columns of its local
/// coordinates (only the first `cone.ncols()` are used).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Block {
    pub cone: Cone,
    pub cols: [Vector6<f64>; 4],
}

/// The exact-cone margin SOCP (module docs of [`super`]):
/// `max s  s.t.  Σ Gᵢ cᵢ = 0,  Σ f_n,ᵢ = 1,  cᵢ − s eᵢ ∈ Kᵢ`.
///
/// Rows: 7 equality rows, then the bound `s ≥ −1` and the non-negative rows of all contacts,
/// then one 3-dimensional second-order cone per frictional contact.
pub(crate) fn exact_cone_socp(blocks: &[Block]) -> Result<Raw<6>, ClosureError> {
    let (a, b, cones) = build_exact(blocks);
    solve::<6>(&a, &b, &cones)
}

/// The primal solution `(c₁, …, c_k, s)` of [`exact_cone_socp`] (empty if infeasible).
#[cfg(test)]
pub(crate) fn exact_cone_socp_primal(blocks: &[Block]) -> Result<Vec<f64>, ClosureError> {
    let (a, b, cones) = build_exact(blocks);
    solve_primal::<6>(&a, &b, &cones).map(|(_, x)| x)
}

type Problem = (CscMatrix<f64>, Vec<f64>, Vec<SupportedConeT<f64>>);

fn build_exact(blocks: &[Block]) -> Problem {
    // One extra non-negative row (the first): the bound s ≥ −S_LOWER.
    let n_nn: usize = 1 + blocks.iter().map(|b| b.cone.nn_rows()).sum::<usize>();
    let n_soc: usize = blocks.iter().map(|b| b.cone.soc_rows()).sum();
    let nvar: usize = blocks.iter().map(|b| b.cone.ncols()).sum::<usize>() + 1;
    let rows = 7 + n_nn + n_soc;
    let mut colptr = Vec::with_capacity(nvar + 1);
    let mut rowval = Vec::with_capacity(nvar * 9);
    let mut nzval = Vec::with_capacity(nvar * 9);
    // The s column: collected while walking the contacts, appended last.
    let mut s_col: Vec<(usize, f64)> = Vec::with_capacity(n_nn + n_soc / 3);
    s_col.push((7, -1.0));
    colptr.push(0);
    let mut nn_row = 8;
    let mut soc_row = 7 + n_nn;
    let push_g = |rowval: &mut Vec<usize>, nzval: &mut Vec<f64>, g: &Vector6<f64>| {
        for r in 0..6 {
            if g[r] != 0.0 {
                rowval.push(r);
                nzval.push(g[r]);
            }
        }
    };
    for blk in blocks {
        match blk.cone {
            Cone::Normal => {
                // slack = f_n − s ≥ 0.
                push_g(&mut rowval, &mut nzval, &blk.cols[0]);
                rowval.extend([6, nn_row]);
                nzval.extend([1.0, -1.0]);
                colptr.push(rowval.len());
                s_col.push((nn_row, 1.0));
                nn_row += 1;
            }
            Cone::Friction { mu } | Cone::Soft { mu, .. } => {
                // SOC slack = (μ (f_n − s), f_t1, f_t2).
                let mu_t = match blk.cone {
                    Cone::Soft { mu_t, .. } => Some(mu_t),
                    _ => None,
                };
                push_g(&mut rowval, &mut nzval, &blk.cols[0]);
                rowval.push(6);
                nzval.push(1.0);
                if let Some(mt) = mu_t {
                    // NN slack = μ_t (f_n − s) ∓ τ'.
                    rowval.extend([nn_row, nn_row + 1]);
                    nzval.extend([-mt, -mt]);
                }
                rowval.push(soc_row);
                nzval.push(-mu);
                colptr.push(rowval.len());
                for k in 1..3 {
                    push_g(&mut rowval, &mut nzval, &blk.cols[k]);
                    rowval.push(soc_row + k);
                    nzval.push(-1.0);
                    colptr.push(rowval.len());
                }
                if let Some(mt) = mu_t {
                    push_g(&mut rowval, &mut nzval, &blk.cols[3]);
                    rowval.extend([nn_row, nn_row + 1]);
                    nzval.extend([1.0, -1.0]);
                    colptr.push(rowval.len());
                    s_col.push((nn_row, mt));
                    s_col.push((nn_row + 1, mt));
                    nn_row += 2;
                }
                s_col.push((soc_row, mu));
                soc_row += 3;
            }
            Cone::Torsion { mu_t } => {
                push_g(&mut rowval, &mut nzval, &blk.cols[0]);
                rowval.extend([6, nn_row, nn_row + 1]);
                nzval.extend([1.0, -mu_t, -mu_t]);
                colptr.push(rowval.len());
                push_g(&mut rowval, &mut nzval, &blk.cols[1]);
                rowval.extend([nn_row, nn_row + 1]);
                nzval.extend([1.0, -1.0]);
                colptr.push(rowval.len());
                s_col.push((nn_row, mu_t));
                s_col.push((nn_row + 1, mu_t));
                nn_row += 2;
            }
        }
    }
    // CSC needs increasing row indices within a column: NN rows precede SOC rows and each group
    // was pushed in increasing order, but interleaved per contact; sort.
    s_col.sort_unstable_by_key(|&(r, _)| r);
    for (r, v) in s_col {
        rowval.push(r);
        nzval.push(v);
    }
    colptr.push(rowval.len());
    debug_assert_eq!(colptr.len(), nvar + 1);
    let a = CscMatrix::new(rows, nvar, colptr, rowval, nzval);
    let mut b = vec![0.0; rows];
    b[6] = 1.0;
    b[7] = S_LOWER;
    let mut cones = Vec::with_capacity(2 + n_soc / 3);
    cones.push(SupportedConeT::ZeroConeT(7));
    cones.push(SupportedConeT::NonnegativeConeT(n_nn));
    for _ in 0..n_soc / 3 {
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    (a, b, cones)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Solves with a fresh solver (no cache) and returns the full primal and dual solution.
    fn fresh(
        a: &CscMatrix<f64>,
        b: &[f64],
        cones: &[SupportedConeT<f64>],
    ) -> (SolverStatus, Vec<f64>, Vec<f64>) {
        let n = a.n;
        let p = CscMatrix::zeros((n, n));
        let mut q = vec![0.0; n];
        q[n - 1] = -1.0;
        let mut s = new_solver(&p, &q, a, b, cones, 0).unwrap();
        s.solve();
        (
            s.solution.status,
            s.solution.x.clone(),
            s.solution.z.clone(),
        )
    }

    fn cached(
        a: &CscMatrix<f64>,
        b: &[f64],
        cones: &[SupportedConeT<f64>],
    ) -> (SolverStatus, Vec<f64>, Vec<f64>) {
        let n = a.n;
        let p = CscMatrix::zeros((n, n));
        let mut q = vec![0.0; n];
        q[n - 1] = -1.0;
        with_cached_solver(&p, &q, a, b, cones, |s| {
            (
                s.solution.status,
                s.solution.x.clone(),
                s.solution.z.clone(),
            )
        })
        .unwrap()
    }

    fn blocks_strategy() -> impl Strategy<Value = Vec<Block>> {
        let block = (
            proptest::array::uniform6(-1.0..1.0f64),
            proptest::array::uniform6(-1.0..1.0f64),
            proptest::array::uniform6(-1.0..1.0f64),
            0.0..1.0f64,
        )
            .prop_map(|(c0, c1, c2, mu)| Block {
                // μ < 0.1 becomes a frictionless block: two shapes share one cache.
                cone: if mu < 0.1 {
                    Cone::Normal
                } else {
                    Cone::Friction { mu }
                },
                cols: [c0.into(), c1.into(), c2.into(), Vector6::zeros()],
            });
        proptest::collection::vec(block, 2..5)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// A cached solver updated with new values returns bit-for-bit what a fresh solver
        /// returns: status, primal and dual, for LPs and SOCPs of repeated and changing shapes
        /// (whatever their status), interleaved so that every cache entry is reused.
        #[test]
        fn cached_solver_is_bitwise_fresh(list in proptest::collection::vec(blocks_strategy(), 6),
                                          gens in proptest::collection::vec(proptest::collection::vec(proptest::array::uniform6(-1.0..1.0f64), 7..9), 6)) {
            for (blocks, g) in list.iter().zip(&gens) {
                let (a, b, cones) = build_exact(blocks);
                prop_assert_eq!(fresh(&a, &b, &cones), cached(&a, &b, &cones));
                let g: Vec<Vector6<f64>> = g.iter().map(|x| Vector6::from(*x)).collect();
                let w = vec![1.0; g.len()];
                let (a, b, cones) = build_lp(&g, &w);
                prop_assert_eq!(fresh(&a, &b, &cones), cached(&a, &b, &cones));
            }
        }

    }
}
