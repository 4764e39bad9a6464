//! A small dense-row builder over Clarabel (`min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K`),
//! shared by the equilibrium, stiffness and slip modules. Rows are added cone by cone, in the
//! order Clarabel will see them; the builder only assembles the sparse matrices and maps the
//! solver status to an outcome. It is not a solver: settings and status classes are those of
//! [`crate::solver`].

use crate::solver::{Problem, Settings, Status};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

/// One sparse row: `(column, coefficient)` pairs and its right-hand side.
type Row = (Vec<(usize, f64)>, f64);

/// A conic program under construction.
#[derive(Debug, Clone)]
pub(crate) struct Conic {
    n: usize,
    /// Upper-triangular entries of P `(row, col, value)` with `row ≤ col`; duplicates add.
    p: Vec<(usize, usize, f64)>,
    q: Vec<f64>,
    rows: Vec<Row>,
    cones: Vec<SupportedConeT<f64>>,
}

/// What the solver concluded.
#[allow(dead_code)] // `z`/`obj` are read by some callers only.
#[derive(Debug, Clone)]
pub(crate) enum Outcome {
    /// Optimal (or almost optimal) primal `x`, duals `z` and objective value.
    Solved { x: Vec<f64>, z: Vec<f64>, obj: f64 },
    /// Primal infeasible: `z` is the certificate (`Aᵀz = 0`, `bᵀz < 0`, `z ∈ K*`).
    Infeasible { z: Vec<f64> },
}

/// The solver neither solved the problem nor proved it infeasible.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SolverFailure {
    pub status: String,
}

impl Conic {
    /// A problem in `n` variables with zero objective.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            p: Vec::new(),
            q: vec![0.0; n],
            rows: Vec::new(),
            cones: Vec::new(),
        }
    }

    /// Adds `c` to the linear objective coefficient of variable `j`.
    pub fn linear(&mut self, j: usize, c: f64) {
        self.q[j] += c;
    }

    /// Adds `v` to `P[i][j]` and `P[j][i]` (i.e. the term `v·x_i·x_j` for `i ≠ j`, `½v·x_i²`
    /// for `i = j`).
    pub fn quad(&mut self, i: usize, j: usize, v: f64) {
        let (a, b) = if i <= j { (i, j) } else { (j, i) };
        self.p.push((a, b, v));
    }

    /// Equality rows `a·x = b`.
    pub fn eq(&mut self, rows: Vec<Row>) {
        if rows.is_empty() {
            return;
        }
        let m = rows.len();
        self.rows.extend(rows);
        self.cones.push(SupportedConeT::ZeroConeT(m));
    }

    /// Inequality rows `a·x ≤ b` (slack `b − a·x ≥ 0`).
    pub fn le(&mut self, rows: Vec<Row>) {
        if rows.is_empty() {
            return;
        }
        let m = rows.len();
        self.rows.extend(rows);
        self.cones.push(SupportedConeT::NonnegativeConeT(m));
    }

    /// `a·x ≥ b` for one row.
    pub fn ge(&mut self, a: Vec<(usize, f64)>, b: f64) {
        let neg = a.into_iter().map(|(j, v)| (j, -v)).collect();
        self.le(vec![(neg, -b)]);
    }

    /// Second-order cone `‖(u₁ … u_k)‖ ≤ u₀` where each `u` is an affine expression
    /// `e·x + c` given as `(e, c)`.
    pub fn soc(&mut self, exprs: Vec<Row>) {
        let m = exprs.len();
        // s = b − A x = u  ⇒  A = −e, b = c.
        for (e, c) in exprs {
            let a = e.into_iter().map(|(j, v)| (j, -v)).collect();
            self.rows.push((a, c));
        }
        self.cones.push(SupportedConeT::SecondOrderConeT(m));
    }

    /// Number of constraint rows so far (the index of the next row's dual in `z`).
    #[allow(dead_code)]
    pub fn rows(&self) -> usize {
        self.rows.len()
    }

    fn csc(m: usize, n: usize, mut t: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
        t.sort_by_key(|e| (e.1, e.0));
        let mut colptr = vec![0usize; n + 1];
        let mut rowval = Vec::with_capacity(t.len());
        let mut nzval: Vec<f64> = Vec::with_capacity(t.len());
        let mut last: Option<(usize, usize)> = None;
        for (r, c, v) in t {
            if last == Some((r, c)) {
                if let Some(x) = nzval.last_mut() {
                    *x += v;
                }
                continue;
            }
            rowval.push(r);
            nzval.push(v);
            colptr[c + 1] += 1;
            last = Some((r, c));
        }
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        CscMatrix::new(m, n, colptr, rowval, nzval)
    }

    /// Solves with Clarabel's default tolerances (suited to forces of order 1e-3–1e3 N) and at
    /// most 200 iterations ([`Settings::QUIET`]).
    pub fn solve(self) -> Result<Outcome, SolverFailure> {
        self.solve_with(&Settings::QUIET.with_max_iter(200))
    }

    /// Solves with the given settings.
    pub fn solve_with(self, settings: &Settings) -> Result<Outcome, SolverFailure> {
        let m = self.rows.len();
        let p = Self::csc(self.n, self.n, self.p);
        let mut at = Vec::new();
        let mut b = Vec::with_capacity(m);
        for (i, (row, bi)) in self.rows.into_iter().enumerate() {
            for (j, v) in row {
                if v != 0.0 {
                    at.push((i, j, v));
                }
            }
            b.push(bi);
        }
        let a = Self::csc(m, self.n, at);
        let problem = Problem {
            p: &p,
            q: &self.q,
            a: &a,
            b: &b,
            cones: &self.cones,
        };
        let solver = problem.solve(settings).map_err(|e| SolverFailure {
            status: format!("setup: {e}"),
        })?;
        let s = &solver.solution;
        match Status::from(s.status) {
            Status::Solved => Ok(Outcome::Solved {
                x: s.x.clone(),
                z: s.z.clone(),
                obj: s.obj_val,
            }),
            Status::Infeasible => Ok(Outcome::Infeasible { z: s.z.clone() }),
            Status::Failed(other) => Err(SolverFailure {
                status: format!("{other:?}"),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_socp_matches_closed_form() {
        // min x₀ s.t. ‖(x₁, x₂)‖ ≤ x₀, x₁ = 3, x₂ = 4  ⇒  x₀ = 5.
        let mut c = Conic::new(3);
        c.linear(0, 1.0);
        c.eq(vec![(vec![(1, 1.0)], 3.0), (vec![(2, 1.0)], 4.0)]);
        c.soc(vec![
            (vec![(0, 1.0)], 0.0),
            (vec![(1, 1.0)], 0.0),
            (vec![(2, 1.0)], 0.0),
        ]);
        match c.solve().expect("solves") {
            Outcome::Solved { x, .. } => assert!((x[0] - 5.0).abs() < 1e-6, "x0 = {}", x[0]),
            o => panic!("unexpected {o:?}"),
        }
    }

    #[test]
    fn infeasible_lp_gives_certificate() {
        // x ≥ 1 and x ≤ 0.
        let mut c = Conic::new(1);
        c.ge(vec![(0, 1.0)], 1.0);
        c.le(vec![(vec![(0, 1.0)], 0.0)]);
        assert!(matches!(c.solve(), Ok(Outcome::Infeasible { .. })));
    }

    #[test]
    fn qp_matches_closed_form() {
        // min ½(x−2)² = ½x² − 2x, x ≤ 1 ⇒ x = 1.
        let mut c = Conic::new(1);
        c.quad(0, 0, 1.0);
        c.linear(0, -2.0);
        c.le(vec![(vec![(0, 1.0)], 1.0)]);
        match c.solve().expect("solves") {
            Outcome::Solved { x, .. } => assert!((x[0] - 1.0).abs() < 1e-6, "x = {}", x[0]),
            o => panic!("unexpected {o:?}"),
        }
    }
}
