//! The growth rate of a measured free motion: the fit of `y(t) = a e^{σt} + b e^{−σt} + c`.
//!
//! Released from rest near a saddle of the springs' potential, an unstable mode's coordinate
//! follows `y₀ cosh(σt)` (`stiffness::modes`); released with some velocity or beside a stable
//! mode, `a e^{σt} + b e^{−σt}`; an offset `c` absorbs an equilibrium that is not exactly the
//! hold pose. The fit is separable: for a given σ the three coefficients are linear least
//! squares, so σ is found by a one-dimensional search on the residual (variable projection,
//! Golub & Pereyra 1973): a log-spaced scan, then golden-section refinement.

use nalgebra::{DMatrix, DVector};

/// A fitted exponential growth.
#[derive(Debug, Clone, PartialEq)]
pub struct GrowthFit {
    /// σ, 1/s.
    pub rate_per_s: f64,
    /// The growing term's coefficient `a` (at t = 0), same unit as y.
    pub growing: f64,
    /// The decaying term's coefficient `b`.
    pub decaying: f64,
    /// The offset `c`.
    pub offset: f64,
    /// RMS residual over the largest |y − c| in the window (0: exact).
    pub rel_rms: f64,
    /// The fitted window, s.
    pub window_s: f64,
}

/// Points per decade of the initial scan of σ, and the scan's span in units of 1/T.
const SCAN_PER_DECADE: usize = 40;
const SCAN_LO_T: f64 = 0.05;
const SCAN_HI_T: f64 = 500.0;

/// The residual sum of squares of the best `a e^{σ(t−T)} + b e^{−σt} + c` (the exponentials
/// scaled to at most 1 on [0, T], so the least squares stay well conditioned), and the
/// coefficients in the unscaled form `a e^{σt} + b e^{−σt} + c`.
fn project(t: &[f64], y: &[f64], sigma: f64) -> Option<(f64, [f64; 3])> {
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let T = t1 - t0;
    let A = DMatrix::from_fn(t.len(), 3, |i, j| {
        let s = t[i] - t0;
        match j {
            0 => (sigma * (s - T)).exp(),
            1 => (-sigma * s).exp(),
            _ => 1.0,
        }
    });
    let b = DVector::from_column_slice(y);
    let svd = A.clone().svd(true, true);
    let x = svd.solve(&b, 1e-12).ok()?;
    let r = &A * &x - &b;
    let rss = r.norm_squared();
    let scale_a = (-sigma * T).exp();
    let coef = [x[0] * scale_a, x[1], x[2]];
    (rss.is_finite() && coef.iter().all(|c| c.is_finite())).then_some((rss, coef))
}

/// Fits `y(t) = a e^{σt} + b e^{−σt} + c` (t from the first sample) over the samples, σ in
/// `[0.05/T, 500/T]` (T the window). `None`: fewer than 8 samples, times not increasing, a
/// non-finite sample, or no finite fit. O(n) per evaluation, ~200 evaluations.
pub fn fit_growth(t: &[f64], y: &[f64]) -> Option<GrowthFit> {
    if t.len() != y.len() || t.len() < 8 || t.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    if t.windows(2).any(|w| w[1] <= w[0]) {
        return None;
    }
    let T = t[t.len() - 1] - t[0];
    let (lo, hi) = (SCAN_LO_T / T, SCAN_HI_T / T);
    let n = (SCAN_PER_DECADE as f64 * (hi / lo).log10()).ceil() as usize;
    let grid: Vec<f64> = (0..=n)
        .map(|k| lo * (hi / lo).powf(k as f64 / n as f64))
        .collect();
    let rss: Vec<f64> = grid
        .iter()
        .map(|&s| project(t, y, s).map_or(f64::INFINITY, |p| p.0))
        .collect();
    let best = (0..grid.len()).min_by(|&a, &b| rss[a].total_cmp(&rss[b]))?;
    if !rss[best].is_finite() {
        return None;
    }
    // Golden section on ln σ between the best grid point's neighbours.
    let (log_sigma, _) = crate::numeric::golden_section_min(
        |ls| project(t, y, ls.exp()).map_or(f64::INFINITY, |p| p.0),
        grid[best.saturating_sub(1)].ln(),
        grid[(best + 1).min(grid.len() - 1)].ln(),
        60,
    );
    let sigma = log_sigma.exp();
    let (rss, [ga, gb, gc]) = project(t, y, sigma)?;
    let span = y.iter().fold(0.0f64, |m, v| m.max((v - gc).abs()));
    Some(GrowthFit {
        rate_per_s: sigma,
        growing: ga,
        decaying: gb,
        offset: gc,
        rel_rms: if span > 0.0 {
            (rss / y.len() as f64).sqrt() / span
        } else {
            0.0
        },
        window_s: T,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn samples(T: f64, n: usize, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n)
            .map(|i| 0.3 + T * i as f64 / (n - 1) as f64)
            .collect();
        let y = t.iter().map(|&s| f(s - 0.3)).collect();
        (t, y)
    }

    /// Released from rest: `y₀ cosh(σt)` gives σ, a = b = y₀/2, c = 0.
    #[test]
    fn cosh_from_rest() {
        let (t, y) = samples(0.2, 400, |s| 0.004 * (12.0 * s).cosh());
        let fit = fit_growth(&t, &y).unwrap();
        assert!((fit.rate_per_s - 12.0).abs() < 1e-6 * 12.0, "{fit:?}");
        assert!(
            (fit.growing - 0.002).abs() < 1e-9 && (fit.decaying - 0.002).abs() < 1e-9,
            "{fit:?}"
        );
        assert!(fit.offset.abs() < 1e-9 && fit.rel_rms < 1e-9, "{fit:?}");
    }

    proptest! {
        /// Growth with an offset, a decaying part, a small undamped oscillation (3% of the initial
        /// amplitude, at 3–10 times the growth rate: what the modal projection leaves of the
        /// fingers' own dynamics) and white noise (±1% of it): σ within 3%.
        #[test]
        fn noisy_growth(
            sigma in 3.0..60.0f64,
            y0 in prop_oneof![-0.01..-0.001f64, 0.001..0.01f64],
            v0 in -1.0..1.0f64,
            c in -0.2..0.2f64,
            w in 3.0..10.0f64,
            seed in any::<u64>(),
        ) {
            // Grows to ~20 y0 over the window.
            let T = (40.0f64).ln() / sigma;
            let mut state = seed | 1;
            let mut noise = || {
                state ^= state << 13; state ^= state >> 7; state ^= state << 17;
                (state as f64 / u64::MAX as f64) - 0.5
            };
            let a = 0.5 * y0 * (1.0 + v0 * 0.5);
            let b = y0 - a;
            let (t, y): (Vec<f64>, Vec<f64>) = {
                let (t, y) = samples(T, 300, |s| a * (sigma * s).exp() + b * (-sigma * s).exp() + c * y0 + 0.03 * y0 * (w * sigma * s).sin());
                let y = y.into_iter().map(|v| v + 0.02 * y0 * noise()).collect();
                (t, y)
            };
            let fit = fit_growth(&t, &y).unwrap();
            prop_assert!((fit.rate_per_s / sigma - 1.0).abs() < 0.03, "σ {sigma}, fitted {fit:?}");
        }
    }

    /// A pure oscillation has no growing term worth the name: the fitted growing part stays
    /// small against the signal, or the rate sits at the scan's floor.
    #[test]
    fn oscillation_is_not_growth() {
        let (t, y) = samples(0.3, 300, |s| 0.004 * (40.0 * s).cos());
        let fit = fit_growth(&t, &y).unwrap();
        let grown = (fit.growing * (fit.rate_per_s * fit.window_s).exp()).abs();
        assert!(grown < 0.004 || fit.rel_rms > 0.2, "{fit:?}");
    }

    #[test]
    fn rejects_bad_samples() {
        assert!(fit_growth(&[0.0, 1.0], &[1.0, 2.0]).is_none());
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let mut y = vec![1.0; 10];
        assert!(fit_growth(&t, &y[..9]).is_none());
        y[3] = f64::NAN;
        assert!(fit_growth(&t, &y).is_none());
        let mut t2 = t.clone();
        t2[4] = t2[3];
        assert!(fit_growth(&t2, &[1.0; 10]).is_none());
    }
}
