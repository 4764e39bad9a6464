//! A thin wrapper over Clarabel ([`crate::solver`]) for the small conic programs of the spatial
//! constructions.

use crate::solver::{Problem, Settings, Status};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use super::RegionsError;

/// Minimizes `q·x` subject to `b − A x ∈ K` (Clarabel's standard form) with `A` given by dense
/// rows. Returns `Ok(None)` when the problem is infeasible, `Err` on numerical failure.
/// Clarabel's default tolerances, at most 100 iterations.
pub(crate) fn minimize(
    q: &[f64],
    rows: &[Vec<f64>],
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Result<Option<Vec<f64>>, RegionsError> {
    let n = q.len();
    let p = CscMatrix::<f64>::zeros((n, n));
    let a = CscMatrix::from(rows);
    let problem = Problem {
        p: &p,
        q,
        a: &a,
        b,
        cones,
    };
    let solver = problem
        .solve(&Settings::QUIET.with_max_iter(100))
        .map_err(|e| RegionsError::Solver {
            status: format!("{e:?}"),
        })?;
    match Status::from(solver.solution.status) {
        Status::Solved => Ok(Some(solver.solution.x.clone())),
        Status::Infeasible => Ok(None),
        Status::Failed(s) => Err(RegionsError::Solver {
            status: format!("{s:?}"),
        }),
    }
}
