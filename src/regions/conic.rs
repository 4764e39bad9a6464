//! A thin wrapper over Clarabel for the small conic programs of the spatial constructions.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::RegionsError;

/// Minimizes `q·x` subject to `b − A x ∈ K` (Clarabel's standard form) with `A` given by dense
/// rows. Returns `Ok(None)` when the problem is infeasible, `Err` on numerical failure.
pub(crate) fn minimize(
    q: &[f64],
    rows: &[Vec<f64>],
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Result<Option<Vec<f64>>, RegionsError> {
    let n = q.len();
    let p = CscMatrix::<f64>::zeros((n, n));
    let a = CscMatrix::from(rows);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(100)
        .build()
        .map_err(|e| RegionsError::Solver {
            status: format!("{e:?}"),
        })?;
    let mut solver =
        DefaultSolver::new(&p, q, &a, b, cones, settings).map_err(|e| RegionsError::Solver {
            status: format!("{e:?}"),
        })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Some(solver.solution.x.clone())),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
        s => Err(RegionsError::Solver {
            status: format!("{s:?}"),
        }),
    }
}
