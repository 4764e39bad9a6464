//! Small numerical searches shared across modules (no solver needed), and a bounded
//! eigenvalue decomposition.

use nalgebra::allocator::Allocator;
use nalgebra::{Complex, DefaultAllocator, DimDiff, DimSub, OMatrix, OVector, U1};

/// At most this many QR sweeps per dimension in [`eigenvalues`]. Francis' iteration converges
/// in a few sweeps per eigenvalue where it converges at all; nalgebra's has no exceptional
/// shift, and its `complex_eigenvalues()` iterates without bound on a matrix where the sweeps
/// cycle (a generated scenario's sampled servo loop hung the integration tests that way).
const SCHUR_SWEEPS_PER_DIM: usize = 100;

/// The eigenvalues of a real square matrix, by nalgebra's Schur decomposition with a bounded
/// number of sweeps; `None` if an entry is not finite or the iteration does not converge
/// within [`SCHUR_SWEEPS_PER_DIM`] sweeps per dimension. Use it instead of
/// `complex_eigenvalues()`, which never returns on such a matrix.
pub(crate) fn eigenvalues<D>(m: &OMatrix<f64, D, D>) -> Option<OVector<Complex<f64>, D>>
where
    D: DimSub<U1>,
    DefaultAllocator:
        Allocator<D, D> + Allocator<D> + Allocator<D, DimDiff<D, U1>> + Allocator<DimDiff<D, U1>>,
{
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    if m.iter().all(|x| *x == 0.0) {
        // nalgebra scales by the largest entry first: a zero matrix would become NaNs
        // (dimforge/nalgebra#1291).
        return Some(OVector::<Complex<f64>, D>::zeros_generic(
            m.shape_generic().0,
            nalgebra::Const::<1>,
        ));
    }
    let sweeps = SCHUR_SWEEPS_PER_DIM * m.nrows().max(1);
    nalgebra::linalg::Schur::try_new(m.clone_owned(), f64::EPSILON, sweeps)
        .map(|s| s.complex_eigenvalues())
}

/// Golden-section search for a minimum of `f` on `[a, b]` (unimodal there), `iterations`
/// shrinkings of the bracket by 0.618 each. Returns the better of the last two interior points
/// and its value, `(x, f(x))`. Kiefer (1953).
pub(crate) fn golden_section_min(
    f: impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    iterations: usize,
) -> (f64, f64) {
    let (mut a, mut b) = (a, b);
    let inv_phi = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - inv_phi * (b - a);
    let mut x2 = a + inv_phi * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..iterations {
        if f1 < f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - inv_phi * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + inv_phi * (b - a);
            f2 = f(x2);
        }
    }
    if f1 < f2 { (x1, f1) } else { (x2, f2) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Matrix2, Matrix3};

    /// The bounded decomposition agrees with the closed forms, and refuses what it cannot
    /// decompose instead of iterating forever.
    #[test]
    fn eigenvalues_are_bounded_and_exact() {
        // A rotation by 0.3 rad: e^{±0.3i}.
        let (s, c) = 0.3f64.sin_cos();
        let ev = eigenvalues(&Matrix2::new(c, -s, s, c)).unwrap();
        let mut im: Vec<f64> = ev.iter().map(|z| z.im).collect();
        im.sort_by(f64::total_cmp);
        assert!(
            (im[0] + s).abs() < 1e-14 && (im[1] - s).abs() < 1e-14,
            "{ev:?}"
        );
        assert!(ev.iter().all(|z| (z.re - c).abs() < 1e-14), "{ev:?}");
        // An upper triangular matrix: its diagonal.
        let t = Matrix3::new(1.0, 2.0, 3.0, 0.0, -4.0, 5.0, 0.0, 0.0, 6.0);
        let mut re: Vec<f64> = eigenvalues(&t).unwrap().iter().map(|z| z.re).collect();
        re.sort_by(f64::total_cmp);
        assert_eq!(re, vec![-4.0, 1.0, 6.0]);
        // The matrices that hang `complex_eigenvalues()`: zero (dimforge/nalgebra#1291), and
        // the companion matrix of dimforge/nalgebra#611, whose sweeps cycle.
        let zero = eigenvalues(&nalgebra::Matrix6::<f64>::zeros()).unwrap();
        assert!(zero.iter().all(|z| z.norm() == 0.0), "{zero:?}");
        let mut companion = DMatrix::<f64>::zeros(11, 11);
        companion[(0, 10)] = 1.7748092111017977;
        for i in 0..10 {
            companion[(i + 1, i)] = 1.0;
        }
        // x¹¹ = c: eleven roots of modulus c^(1/11), if the iteration converges at all.
        if let Some(ev) = eigenvalues(&companion) {
            let r = 1.7748092111017977f64.powf(1.0 / 11.0);
            assert!(ev.iter().all(|z| (z.norm() - r).abs() < 1e-9), "{ev:?}");
        }
        // Not finite: refused.
        let mut bad = DMatrix::<f64>::identity(4, 4);
        bad[(1, 2)] = f64::NAN;
        assert!(eigenvalues(&bad).is_none());
        bad[(1, 2)] = f64::INFINITY;
        assert!(eigenvalues(&bad).is_none());
    }

    #[test]
    fn finds_a_parabola_minimum() {
        let (x, v) = golden_section_min(|x| (x - 0.3).powi(2) + 2.0, -1.0, 4.0, 80);
        assert!((x - 0.3).abs() < 1e-7 && (v - 2.0).abs() < 1e-12, "{x} {v}");
    }
}
