//! A thin wrapper over Clarabel ([`crate::solver`]) for the small conic programs of the spatial
//! constructions.

use crate::solver::{Problem, Settings, Status};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use super::RegionsError;

/// The solves [`minimize`] tries in turn: Clarabel's default tolerances (1e-8) within 100
/// iterations, then, only if that fails, 1e-6 within 400. A random 21-face hull had a region
/// program that stalled at 1e-8 (MaxIterations at 100, NumericalError at 400 and at 1e-7)
/// and solved at 1e-6 in 6 iterations (`proptest-regressions/regions/search.txt`). 1e-6 is
/// three orders below the angular margins the callers ask of their regions (≥ 1e-3 rad), and
/// the property test that found the case certifies the regions it returns by sampling.
const ATTEMPTS: [Settings; 2] = [
    Settings::QUIET.with_max_iter(100),
    Settings {
        tol: Some(1e-6),
        tol_infeas: Some(1e-6),
        ..Settings::QUIET.with_max_iter(400)
    },
];

/// Minimizes `q·x` subject to `b − A x ∈ K` (Clarabel's standard form) with `A` given by dense
/// rows. Returns `Ok(None)` when the problem is infeasible, `Err` on numerical failure of
/// every [`ATTEMPTS`].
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
    let mut failed = String::new();
    for settings in &ATTEMPTS {
        let solver = problem.solve(settings).map_err(|e| RegionsError::Solver {
            status: format!("{e:?}"),
        })?;
        match Status::from(solver.solution.status) {
            Status::Solved => return Ok(Some(solver.solution.x.clone())),
            Status::Infeasible => return Ok(None),
            Status::Failed(s) => failed = format!("{s:?}"),
        }
    }
    Err(RegionsError::Solver { status: failed })
}
