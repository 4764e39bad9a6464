//! Joint damping for the stiffness-controlled fingers.
//!
//! A finger under the joint stiffness `K_θ` gets the modal ("double diagonalization") damping of
//! [`modal_damping`], so every mode settles at the same damping ratio. The simulator can damp
//! each joint implicitly but not couple them, so [`split_damping`] gives the joints the largest
//! diagonal share and leaves a positive semi-definite coupled remainder, which the controller
//! ([`super::HandController`]) applies once per physics step through the filter of
//! [`discrete_damper`].

use nalgebra::{Matrix3, Vector3};

/// Modal joint damping for the joint stiffness `K` and mass matrix `M`:
/// `D = 2ζ·L·(L⁻¹·K·L⁻ᵀ)^½·Lᵀ` with `M = L·Lᵀ` (the "double diagonalization" design of
/// Albu-Schäffer et al., ICRA 2003). Every mode of the undamped finger `(M, K)` gets the damping
/// ratio ζ, so a soft mode — a near-singular finger whose tip barely moves along one joint-space
/// direction, as when a straight finger reaches through a ring's hole — settles in a time set by
/// its own frequency instead of being held back by dampers sized for the stiff joints. Negative
/// eigenvalues of `K` (an unstable finger on its own) get no damping. `None` when `M` is not
/// positive definite.
pub fn modal_damping(M: &Matrix3<f64>, K: &Matrix3<f64>, zeta: f64) -> Option<Matrix3<f64>> {
    let L = M.cholesky()?.l();
    let L_inv = L.try_inverse()?;
    let A = L_inv * K * L_inv.transpose();
    let e = nalgebra::SymmetricEigen::new((A + A.transpose()) * 0.5);
    let root = Matrix3::from_diagonal(&e.eigenvalues.map(|l| l.max(0.0).sqrt()));
    let S = e.eigenvectors * root * e.eigenvectors.transpose();
    let D = L * S * L.transpose() * (2.0 * zeta);
    Some((D + D.transpose()) * 0.5)
}

/// Splits a symmetric PSD joint damping `D` into a diagonal part `β·diag(D)` for the joints'
/// implicit dampers and the explicit remainder `D − β·diag(D)`, with the largest
/// `β = min(1, λ_min(diag(D)^-½·D·diag(D)^-½))` that keeps the remainder positive semi-definite.
/// The implicit part keeps stiff joints stable at the physics rate (an explicit spring needs
/// `ω·Δt < 2`, implicit damping widens that); the remainder restores the coupling, so no mode is
/// damped more than `D` asks — a diagonal damper alone over-damps the soft modes of a
/// near-singular finger by orders of magnitude.
pub fn split_damping(D: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let d = D.diagonal();
    if d.iter().any(|x| x.is_nan() || *x <= 0.0) {
        return (Vector3::zeros(), *D);
    }
    let s = d.map(|x| 1.0 / x.sqrt());
    let S = Matrix3::from_diagonal(&s) * D * Matrix3::from_diagonal(&s);
    let beta = nalgebra::SymmetricEigen::new((S + S.transpose()) * 0.5)
        .eigenvalues
        .min()
        .clamp(0.0, 1.0);
    let implicit = d * beta;
    (implicit, D - Matrix3::from_diagonal(&implicit))
}

/// The modal damper `D` as applied once per physics step from the last step's joint rate:
/// `D' = D·(I + Δt·M⁻¹·D)⁻¹ = (D⁻¹ + Δt·M⁻¹)⁻¹`. It equals `D` for modes slower than `1/Δt`
/// and saturates at `M/Δt` for faster ones, so the explicit damper can never overshoot
/// (`Δt·λ(M⁻¹D') < 1` for the free finger; contact only adds inertia). `None` when `M` is
/// singular.
pub fn discrete_damper(D: &Matrix3<f64>, M: &Matrix3<f64>, dt: f64) -> Option<Matrix3<f64>> {
    let M_inv = M.try_inverse()?;
    let Dp = D * (Matrix3::identity() + M_inv * D * dt).try_inverse()?;
    Some((Dp + Dp.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A random symmetric positive-definite 3×3 matrix `A·Aᵀ + ε·I` with entries of `scale`.
    fn spd(a: [f64; 9], scale: f64, eps: f64) -> Matrix3<f64> {
        let A = Matrix3::from_row_slice(&a) * scale;
        A * A.transpose() + Matrix3::identity() * (eps * scale * scale)
    }

    /// Eigenvalues of the first-order system `ẋ = [[0, I], [−M⁻¹K, −M⁻¹D]]·x`.
    fn poles(M: &Matrix3<f64>, K: &Matrix3<f64>, D: &Matrix3<f64>) -> Vec<nalgebra::Complex<f64>> {
        let Mi = M.try_inverse().expect("M invertible");
        let mut A = nalgebra::Matrix6::<f64>::zeros();
        A.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        A.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-Mi * K));
        A.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-Mi * D));
        A.complex_eigenvalues().iter().copied().collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// Every mode of (M, K) gets damping ratio ζ: the poles of the damped system are
        /// `ω_i·(−ζ ± i·√(1 − ζ²))`, with `ω_i² ` the generalized eigenvalues of (K, M) computed
        /// independently as the eigenvalues of `M⁻¹K`.
        #[test]
        fn modal_damping_gives_every_mode_the_ratio(
            a in proptest::array::uniform9(-1.0..1.0f64),
            b in proptest::array::uniform9(-1.0..1.0f64),
            zeta in 0.1..0.9f64,
        ) {
            let M = spd(a, 0.01, 0.05);
            let K = spd(b, 2.0, 0.05);
            let D = modal_damping(&M, &K, zeta).expect("M is PD");
            let Mi = M.try_inverse().expect("M invertible");
            let mut w2: Vec<f64> = (Mi * K).complex_eigenvalues().iter().map(|z| z.re).collect();
            w2.sort_by(f64::total_cmp);
            let mut got: Vec<(f64, f64)> = poles(&M, &K, &D)
                .iter()
                .filter(|z| z.im > 0.0)
                .map(|z| (z.norm(), -z.re / z.norm()))
                .collect();
            got.sort_by(|x, y| x.0.total_cmp(&y.0));
            prop_assert_eq!(got.len(), 3);
            for (k, (w, z)) in got.iter().enumerate() {
                let expect = w2[k].sqrt();
                prop_assert!((w - expect).abs() <= 1e-6 * expect, "mode {k}: |pole| {w} vs ω {expect}");
                prop_assert!((z - zeta).abs() <= 1e-6, "mode {k}: damping ratio {z} vs {zeta}");
            }
            prop_assert!((D - D.transpose()).norm() <= 1e-12 * D.norm());
        }
    }

    #[test]
    fn modal_damping_rejects_an_indefinite_mass_and_leaves_unstable_modes_undamped() {
        let K = Matrix3::identity();
        assert!(modal_damping(&-Matrix3::identity(), &K, 1.0).is_none());
        // K with one negative eigenvalue: that mode gets no damping.
        let M = Matrix3::identity();
        let K = Matrix3::from_diagonal(&Vector3::new(4.0, 1.0, -1.0));
        let D = modal_damping(&M, &K, 1.0).expect("M is PD");
        let expect = Matrix3::from_diagonal(&Vector3::new(4.0, 2.0, 0.0));
        assert!((D - expect).norm() < 1e-12, "D = {D}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        /// The split is exact, its diagonal part non-negative, its remainder PSD, and β is the
        /// largest such share: below 1 the remainder is singular.
        #[test]
        fn split_damping_is_exact_psd_and_maximal(a in proptest::array::uniform9(-1.0..1.0f64)) {
            let D = spd(a, 0.05, 1e-3);
            let (d, R) = split_damping(&D);
            prop_assert!((Matrix3::from_diagonal(&d) + R - D).norm() <= 1e-15 * D.norm());
            prop_assert!(d.iter().all(|x| *x >= 0.0), "diagonal part {d}");
            let eig = nalgebra::SymmetricEigen::new(R).eigenvalues;
            prop_assert!(eig.min() >= -1e-12 * D.norm(), "remainder eigenvalues {eig}");
            let beta = d[0] / D[(0, 0)];
            if beta < 1.0 - 1e-12 {
                prop_assert!(eig.min().abs() <= 1e-9 * D.norm(), "β = {beta} not maximal: {eig}");
            }
        }

        /// The discrete damper is symmetric, equals D as Δt → 0, and never overshoots:
        /// `Δt·λ_max(M⁻¹·D') < 1` however large D is.
        #[test]
        fn discrete_damper_is_bounded(
            a in proptest::array::uniform9(-1.0..1.0f64),
            b in proptest::array::uniform9(-1.0..1.0f64),
            big in 0.0..6.0f64,
        ) {
            let M = spd(a, 0.01, 0.05);
            let D = spd(b, 0.01 * 10f64.powf(big), 0.05);
            let dt = 1e-3;
            let Dp = discrete_damper(&D, &M, dt).expect("invertible");
            prop_assert!((Dp - Dp.transpose()).norm() <= 1e-9 * Dp.norm());
            let rate = (M.try_inverse().expect("M") * Dp).complex_eigenvalues();
            // Δt·λ = Δt·μ/(1 + Δt·μ) for each eigenvalue μ of M⁻¹D: below 1 in exact arithmetic,
            // within rounding of 1 once the mode saturates (Δt·μ ≈ 10⁷ at the largest `big`,
            // where forming (I + Δt·M⁻¹D)⁻¹ and the non-symmetric eigensolve cost ~10⁻¹⁰).
            for z in rate.iter() {
                prop_assert!(z.re * dt < 1.0 + 1e-8 && z.re > -1e-9, "Δt·λ = {}", z.re * dt);
            }
            let tiny = 1e-9 / (M.try_inverse().expect("M").norm() * D.norm());
            let small = discrete_damper(&D, &M, tiny).expect("invertible");
            prop_assert!((small - D).norm() <= 1e-6 * D.norm(), "Δt → 0: {small} vs {D}");
        }
    }

    /// Without the coupled remainder, the implicit diagonal part alone would over-damp a soft
    /// mode; with it, the soft mode settles as `D` asks. Here: a two-joint-like mode with a
    /// near-zero stiffness along (1, −1, 0).
    #[test]
    fn split_keeps_soft_modes_fast() {
        let v = Vector3::new(1.0, -1.0, 0.0).normalize();
        let K = Matrix3::identity() * 5.0 - v * v.transpose() * 4.99;
        let M = Matrix3::identity() * 1e-4;
        let D = modal_damping(&M, &K, 1.0).expect("PD");
        let (d, _) = split_damping(&D);
        let soft_d = (v.transpose() * Matrix3::from_diagonal(&d) * v)[0];
        let want = (v.transpose() * D * v)[0];
        assert!(
            soft_d <= want * (1.0 + 1e-12),
            "implicit part {soft_d} > modal {want}"
        );
        // A diagonal damper sized per joint (the old design) would give this mode
        // D_jj ≈ 2√(K_jj·M_jj) each: far more than critical.
        let diag_old = 2.0 * (K[(0, 0)] * M[(0, 0)]).sqrt();
        assert!(diag_old > 5.0 * want, "old {diag_old} vs modal {want}");
    }
}
