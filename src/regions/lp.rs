//! Exact maximization of one coordinate over a small polytope by enumerating its vertices —
//! the "finite number of boundary cases" of thesis §2.3.4.
//!
//! For `N` variables and `m` constraints this solves `C(m, N)` `N × N` systems; the planar region
//! problems have `N ≤ 5`, `m ≤ 12`, i.e. at most 792 tiny solves, which beats a general interior
//! point solver by orders of magnitude at this size. Correctness is cross-checked against
//! Clarabel in the tests of the callers.

use crate::combinatorics::for_each_subset;
use nalgebra::SVector;

/// Maximizes `x[N-1]` subject to `g[i]·x ≤ h[i]`, assuming the feasible set is bounded (callers
/// include bounds that guarantee it). Returns `None` if it is empty.
///
/// Feasibility of a candidate vertex is tested with a tolerance `tol` on each constraint.
pub(crate) fn maximize_last<const N: usize>(
    g: &[[f64; N]],
    h: &[f64],
    tol: f64,
) -> Option<SVector<f64, N>> {
    let m = g.len();
    debug_assert_eq!(m, h.len());
    let mut best: Option<SVector<f64, N>> = None;
    // Every N-subset of the constraints, in lexicographic order (ties keep the first vertex).
    for_each_subset(m, N, |idx| {
        let mut a = [[0.0; N]; N];
        let mut b = [0.0; N];
        for r in 0..N {
            a[r] = g[idx[r]];
            b[r] = h[idx[r]];
        }
        if let Some(x) = solve(a, b)
            && best.is_none_or(|bx| x[N - 1] > bx[N - 1])
            && (0..m).all(|i| {
                let lhs: f64 = (0..N).map(|c| g[i][c] * x[c]).sum();
                lhs <= h[i] + tol
            })
        {
            best = Some(x);
        }
    });
    best
}

/// Gaussian elimination with partial pivoting; `None` if (numerically) singular.
fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<SVector<f64, N>> {
    let scale = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return None;
    }
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            if f != 0.0 {
                let (top, bottom) = a.split_at_mut(r);
                for (x, p) in bottom[0][c..].iter_mut().zip(&top[c][c..]) {
                    *x -= f * p;
                }
                b[r] -= f * b[c];
            }
        }
    }
    let mut x = SVector::<f64, N>::zeros();
    for c in (0..N).rev() {
        let s: f64 = (c + 1..N).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_lp() {
        // max y s.t. x + y ≤ 2, −x + y ≤ 0, y ≥ −1, x ≤ 5: optimum (1, 1).
        let g = [[1.0, 1.0], [-1.0, 1.0], [0.0, -1.0], [1.0, 0.0]];
        let h = [2.0, 0.0, 1.0, 5.0];
        let x = maximize_last(&g, &h, 1e-12).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12,
            "{x}"
        );
        // Infeasible.
        let g = [[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]];
        assert!(maximize_last(&g, &[0.0, -1.0, 1.0, 1.0], 1e-12).is_none());
    }
}
