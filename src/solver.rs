//! How this crate talks to Clarabel: the settings it solves with (and why), how a solver's
//! status is read, and the per-thread reuse of set-up solvers.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K`. Every conic program of the
//! crate goes through this module:
//!
//! | site | problem | settings |
//! |---|---|---|
//! | `closure::lp` | margin LP / exact-cone SOCP (Thm 2.5) | [`Settings::margin`] ladder, cached per shape |
//! | `equilibrium::conic` | equilibrium, stiffness and slip programs | [`Settings::QUIET`] (200 iterations) |
//! | `regions::conic` | spatial region constructions (§2.3.4) | [`Settings::QUIET`], 100 iterations |
//! | `hand::tendons` | n+1 internal-tension LP (§3.4.2) | [`Settings::QUIET`] |
//! | `hand::tension` | tension-distribution QPs (§3.4.2), kept between ticks | [`Settings::TENSION`] |
//! | `stiffness::psd_fit` | per-finger PSD stiffness fit, one SOCP per change of basis (§3.3.3) | [`Settings::PSD_FIT`] |
//!
//! What a site does with the solution (its error type, which of `x`, `z` it reads) stays with the
//! site; this module only builds the settings, sets solvers up and classifies the status.
//!
//! # Reusing a solver
//! Clarabel's setup (validation, KKT assembly, AMD ordering, symbolic LDLᵀ) depends only on the
//! sparsity pattern of the data. [`DefaultSolver::update_A`], `update_b`, `update_q` overwrite
//! values, and `solve` restarts from Clarabel's default initial point, so an updated solver's
//! iterates — and result — are bit-for-bit those of a fresh one, provided presolve and
//! equilibration are off (presolve forbids data updates; an update would reuse the *old*
//! equilibration scaling). `hand::tension` keeps its two solvers; `closure::lp` keeps the last
//! few per problem shape on each thread ([`with_cached_solver`]).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverError, SolverStatus, SupportedConeT,
};

/// Whether the environment variable `CLOSURE_VERBOSE` is set: print the closure solves' logs.
static CLOSURE_VERBOSE: std::sync::LazyLock<bool> =
    std::sync::LazyLock::new(|| std::env::var("CLOSURE_VERBOSE").is_ok());

/// The settings this crate changes from Clarabel's defaults; everything else is
/// [`DefaultSettings::default`]. Use a named preset ([`Settings::QUIET`], [`Settings::TENSION`],
/// [`Settings::margin`]), adjusted with [`Settings::with_max_iter`] where a site needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Settings {
    /// Print Clarabel's iteration log.
    pub verbose: bool,
    /// Iteration limit (Clarabel's default: 200).
    pub max_iter: u32,
    /// Clarabel's presolve (off is required for data updates).
    pub presolve: bool,
    /// Ruiz equilibration of the data (off is required for bit-identical reuse).
    pub equilibrate: bool,
    /// Iterative refinement of the KKT solves.
    pub refine: bool,
    /// `tol_gap_abs = tol_gap_rel = tol_feas`, or Clarabel's default (1e-8) when `None`.
    pub tol: Option<f64>,
    /// `tol_infeas_abs = tol_infeas_rel`, or Clarabel's default (1e-8) when `None`.
    pub tol_infeas: Option<f64>,
}

impl Settings {
    /// Clarabel's defaults, without printing.
    pub(crate) const QUIET: Self = Self {
        verbose: false,
        max_iter: 200,
        presolve: true,
        equilibrate: true,
        refine: true,
        tol: None,
        tol_infeas: None,
    };

    /// The tension-distribution QPs of `hand::tension`: presolve off, so the solvers can be
    /// kept and updated each servo tick; tensions are O(1–100) N, so 1e-10 gaps and
    /// feasibility give sub-µN accuracy.
    pub(crate) const TENSION: Self = Self {
        presolve: false,
        tol: Some(1e-10),
        ..Self::QUIET
    };

    /// The SOCPs of the per-finger PSD stiffness fit (`stiffness::psd_fit`): data scaled to
    /// O(1), gap and feasibility 1e-9, so that the fit's constraints, checked afterwards to
    /// 1e-9 relative, hold thanks to the fit's own 1e-8 margin.
    pub(crate) const PSD_FIT: Self = Self {
        tol: Some(1e-9),
        ..Self::QUIET
    };

    /// Attempt `attempt` (0, 1 or 2) of the closure margin problems (`closure::lp`), which are
    /// tiny and well scaled: gap / feasibility / infeasibility tolerances of 1e-9 on the first
    /// attempt (the margin threshold `closure::MARGIN_TOL` is 100× larger), without
    /// equilibration or refinement (so attempt 0 can reuse cached solvers); the fallbacks add
    /// equilibration and refinement at 1e-8, then refinement at 1e-7. (1e-8 on the first
    /// attempt saves one of the SOCP's seven iterations, but margins then move by ≈ 1e-8 and
    /// verdicts of grasps that close to the threshold flip under a change of frame.) At most 60
    /// iterations; the log is printed when the environment variable `CLOSURE_VERBOSE` is set
    /// (read once per process).
    pub(crate) fn margin(attempt: usize) -> Self {
        let tol = [1e-9, 1e-8, 1e-7][attempt];
        Self {
            verbose: *CLOSURE_VERBOSE,
            max_iter: 60,
            presolve: false,
            equilibrate: attempt == 1,
            refine: attempt != 0,
            tol: Some(tol),
            tol_infeas: Some(tol),
        }
    }

    /// The same settings with another iteration limit.
    pub(crate) const fn with_max_iter(self, max_iter: u32) -> Self {
        Self { max_iter, ..self }
    }

    /// Clarabel's settings: its defaults with the fields of `self` overwritten.
    pub(crate) fn clarabel(&self) -> DefaultSettings<f64> {
        let mut s = DefaultSettings {
            verbose: self.verbose,
            max_iter: self.max_iter,
            presolve_enable: self.presolve,
            equilibrate_enable: self.equilibrate,
            iterative_refinement_enable: self.refine,
            ..DefaultSettings::default()
        };
        if let Some(t) = self.tol {
            s.tol_gap_abs = t;
            s.tol_gap_rel = t;
            s.tol_feas = t;
        }
        if let Some(t) = self.tol_infeas {
            s.tol_infeas_abs = t;
            s.tol_infeas_rel = t;
        }
        s
    }
}

/// How the crate reads a [`SolverStatus`]: the "almost" statuses (reduced accuracy) count as
/// their full counterparts; anything else is a numerical failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Status {
    /// `Solved` or `AlmostSolved`: `x`, `z` are (near-)optimal.
    Solved,
    /// `PrimalInfeasible` or `AlmostPrimalInfeasible`: `z` is a certificate.
    Infeasible,
    /// Anything else (iteration limit, numerical error, dual infeasible, …).
    Failed(SolverStatus),
}

impl From<SolverStatus> for Status {
    fn from(status: SolverStatus) -> Self {
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Self::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Self::Infeasible
            }
            other => Self::Failed(other),
        }
    }
}

/// The problem data of one solve, borrowed: `P` (upper triangle), `q`, `A`, `b` and the cones
/// of the rows of `A` in order.
#[derive(Clone, Copy)]
pub(crate) struct Problem<'a> {
    /// Quadratic cost, upper triangle.
    pub p: &'a CscMatrix<f64>,
    /// Linear cost.
    pub q: &'a [f64],
    /// Constraint matrix.
    pub a: &'a CscMatrix<f64>,
    /// Right-hand side.
    pub b: &'a [f64],
    /// Cones of the rows of `A`, in order.
    pub cones: &'a [SupportedConeT<f64>],
}

impl Problem<'_> {
    /// A solver set up for this problem (not yet solved).
    pub(crate) fn setup(&self, settings: &Settings) -> Result<DefaultSolver<f64>, SolverError> {
        DefaultSolver::new(
            self.p,
            self.q,
            self.a,
            self.b,
            self.cones,
            settings.clarabel(),
        )
    }

    /// A fresh solver set up for this problem and solved; read its `solution`.
    pub(crate) fn solve(&self, settings: &Settings) -> Result<DefaultSolver<f64>, SolverError> {
        let mut solver = self.setup(settings)?;
        solver.solve();
        Ok(solver)
    }
}

/// A solver set up for one problem *shape*: the settings, the sparsity pattern of `A`, the
/// cones and the cost (`P = 0`).
struct CachedSolver {
    settings: Settings,
    rows: usize,
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    cones: Vec<SupportedConeT<f64>>,
    q: Vec<f64>,
    solver: DefaultSolver<f64>,
}

/// How many problem shapes each thread keeps set up (most recently used first).
const CACHE_SHAPES: usize = 8;

thread_local! {
    static SOLVERS: std::cell::RefCell<Vec<CachedSolver>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Runs `read` on a solved instance of `problem`, reusing a solver set up earlier on this
/// thread for the same settings and shape (see the module docs: the result is bit-for-bit that
/// of a fresh solver). Requires `P = 0` and settings with presolve and equilibration off.
pub(crate) fn with_cached_solver<R>(
    settings: &Settings,
    problem: &Problem<'_>,
    read: impl FnOnce(&DefaultSolver<f64>) -> R,
) -> Result<R, SolverError> {
    let Problem { p, q, a, b, cones } = *problem;
    debug_assert_eq!(p.nnz(), 0, "cached shapes assume P = 0");
    debug_assert!(
        !settings.presolve && !settings.equilibrate,
        "reuse needs presolve and equilibration off"
    );
    SOLVERS.with(|cell| {
        // A re-entrant call (impossible today: nothing in `solve` calls back) would fall back to
        // a fresh solver instead of panicking.
        let Ok(mut cache) = cell.try_borrow_mut() else {
            return Ok(read(&problem.solve(settings)?));
        };
        let hit = cache.iter().position(|c| {
            c.rows == a.m
                && c.colptr == a.colptr
                && c.rowval == a.rowval
                && c.cones == cones
                && c.q == q
                && c.settings == *settings
        });
        let entry = match hit {
            Some(i) => {
                let mut e = cache.remove(i);
                let updated = e
                    .solver
                    .update_A(&a.nzval)
                    .and_then(|()| e.solver.update_b(&b.to_vec()));
                if updated.is_err() {
                    e.solver = problem.setup(settings)?;
                }
                e
            }
            None => CachedSolver {
                settings: *settings,
                rows: a.m,
                colptr: a.colptr.clone(),
                rowval: a.rowval.clone(),
                cones: cones.to_vec(),
                q: q.to_vec(),
                solver: problem.setup(settings)?,
            },
        };
        cache.insert(0, entry);
        cache.truncate(CACHE_SHAPES);
        let solver = &mut cache[0].solver;
        solver.solve();
        Ok(read(solver))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The presets are exactly the settings each site built by hand before this module existed
    /// (compared field by field through `Debug`, which prints every field).
    #[test]
    fn presets_match_the_historical_settings() {
        use clarabel::solver::DefaultSettingsBuilder;
        let dbg = |s: &DefaultSettings<f64>| format!("{s:?}");
        // closure::lp, attempts 0..3.
        for attempt in 0..3 {
            let tol = [1e-9, 1e-8, 1e-7][attempt];
            let old = DefaultSettingsBuilder::default()
                .verbose(std::env::var("CLOSURE_VERBOSE").is_ok())
                .presolve_enable(false)
                .tol_gap_abs(tol)
                .tol_gap_rel(tol)
                .tol_feas(tol)
                .tol_infeas_abs(tol)
                .tol_infeas_rel(tol)
                .equilibrate_enable(attempt == 1)
                .iterative_refinement_enable(attempt != 0)
                .max_iter(60)
                .build()
                .unwrap();
            assert_eq!(dbg(&Settings::margin(attempt).clarabel()), dbg(&old));
        }
        // equilibrium::conic and regions::conic.
        for n in [200, 100] {
            let old = DefaultSettingsBuilder::default()
                .verbose(false)
                .max_iter(n)
                .build()
                .unwrap();
            assert_eq!(dbg(&Settings::QUIET.with_max_iter(n).clarabel()), dbg(&old));
        }
        // hand::tendons.
        let old = DefaultSettings::<f64> {
            verbose: false,
            ..DefaultSettings::default()
        };
        assert_eq!(dbg(&Settings::QUIET.clarabel()), dbg(&old));
        // hand::tension.
        let old = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            ..DefaultSettings::default()
        };
        assert_eq!(dbg(&Settings::TENSION.clarabel()), dbg(&old));
    }

    #[test]
    fn status_classes() {
        use SolverStatus as S;
        assert_eq!(Status::from(S::AlmostSolved), Status::Solved);
        assert_eq!(Status::from(S::AlmostPrimalInfeasible), Status::Infeasible);
        assert_eq!(
            Status::from(S::MaxIterations),
            Status::Failed(S::MaxIterations)
        );
        assert_eq!(
            Status::from(S::DualInfeasible),
            Status::Failed(S::DualInfeasible)
        );
    }
}
