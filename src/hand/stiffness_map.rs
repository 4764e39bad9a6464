//! Fingertip ⇄ joint stiffness of a loaded finger (thesis Eq. 3.14 with the geometric term of
//! \[Cutkosky & Kao 1989\]), the stiffness-control set point, and the tendon bound.
//!
//! # Derivation (signs)
//! `f` is the force the finger exerts on the object at a material point P fixed in the
//! distal link (`p_D`); the object pushes the finger with −f. With the control law
//! `τ = K_θ·(θ_d − θ)` the finger is in equilibrium when `J(θ)ᵀ·f = K_θ·(θ_d − θ)`.
//! Push P by δp (δp = J·δθ): the finger must react as a spring of stiffness `K_F`,
//! `δf = −K_F·δp`. Differentiating the equilibrium,
//! `∂(Jᵀf)/∂θ·δθ + Jᵀ·δf = −K_θ·δθ`, so
//!
//! `K_θ = Jᵀ·K_F·J − ∂(Jᵀf)/∂θ`  and conversely  `K_F = J⁻ᵀ·(K_θ + ∂(Jᵀf)/∂θ)·J⁻¹`.
//!
//! Thesis Eq. (3.14) is the first term alone (exact only when f = 0). The geometric term
//! `∂(Jᵀf)/∂θ` is [`Finger::jt_f_derivative`]; it is symmetric, so K_θ is symmetric whenever
//! K_F is. Omitting it makes the real fingertip stiffness `K_F + J⁻ᵀ·∂(Jᵀf)/∂θ·J⁻¹`; the
//! relative size of that error is reported in [`JointStiffness::uncorrected_error`].

use nalgebra::{Matrix3, Vector3};

use super::model::Finger;
use super::{HandError, check_finite3, check_finite33};

/// Joint stiffness of a loaded finger, with its parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointStiffness {
    /// The joint stiffness to command, `K_θ = Jᵀ·K_F·J − ∂(Jᵀf)/∂θ`, N·m/rad.
    pub K_theta: Matrix3<f64>,
    /// Thesis Eq. (3.14) term `Jᵀ·K_F·J`, N·m/rad.
    pub K_jacobian: Matrix3<f64>,
    /// The geometric (load-dependent) term `−∂(Jᵀf)/∂θ`, N·m/rad.
    pub K_geometric: Matrix3<f64>,
    /// The Jacobian of the contact material point, m/rad.
    pub J: Matrix3<f64>,
    /// Relative error ‖ΔK_F‖/‖K_F‖ (Frobenius) of the fingertip stiffness one would get by
    /// commanding `K_jacobian` alone (Eq. 3.14 without the geometric term).
    pub uncorrected_error: f64,
}

/// Whether a joint stiffness can be held passively by the tendons: `K_θ ⪯ Rᵀ·diag(k_t)·R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TendonBound {
    /// Largest generalized eigenvalue λ of `K_θ·v = λ·K_passive·v`: the factor by which the
    /// request exceeds (> 1) or stays within (≤ 1) the tendon stiffness along its worst
    /// direction. Thesis §3.4.2 observed instability above ≈ 2/3.
    pub ratio: f64,
    /// `ratio ≤ 1` (to 1e-9): the request is ⪯ the passive tendon stiffness in the PSD sense.
    pub within: bool,
    /// Smallest eigenvalue of `K_passive − sym(K_θ)`, N·m/rad (negative = exceeded).
    pub min_margin: f64,
}

/// Relative tolerance for treating a matrix as symmetric (1e-9 of its norm: rounding only).
const SYMMETRY_TOL: f64 = 1e-9;
/// σ_min/σ_max below which a Jacobian or stiffness is reported singular.
const SINGULAR_TOL: f64 = 1e-9;

fn check_symmetric(field: &'static str, K: &Matrix3<f64>) -> Result<(), HandError> {
    check_finite33(field, K)?;
    let asym = (K - K.transpose()).norm();
    if asym > SYMMETRY_TOL * K.norm() {
        return Err(HandError::InvalidInput {
            field,
            reason: format!("not symmetric (‖K − Kᵀ‖ = {asym:.3e})"),
        });
    }
    Ok(())
}

fn inverse_checked(
    finger: usize,
    what: &'static str,
    M: &Matrix3<f64>,
) -> Result<Matrix3<f64>, HandError> {
    let sv = M.singular_values();
    let (lo, hi) = (sv.min(), sv.max());
    // `hi.is_nan()` or hi == 0 also count as singular.
    if hi.is_nan() || hi <= 0.0 || lo < SINGULAR_TOL * hi {
        return Err(HandError::Singular {
            finger,
            what,
            sigma_min: lo,
        });
    }
    M.try_inverse().ok_or(HandError::Singular {
        finger,
        what,
        sigma_min: lo,
    })
}

impl Finger {
    /// Joint stiffness that gives the fingertip material point `p_D` (distal frame) the
    /// Cartesian stiffness `K_F` (N/m, in H, symmetric) at the loaded posture θ where the
    /// finger exerts `f` (N, in H) on the object.
    /// Thesis Eq. (3.14) + \[Cutkosky & Kao 1989\]: `K_θ = Jᵀ·K_F·J − ∂(Jᵀf)/∂θ`.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for non-finite input or a non-symmetric K_F;
    /// [`HandError::Singular`] at a singular posture (then K_F is not realisable).
    pub fn joint_stiffness(
        &self,
        theta: &Vector3<f64>,
        p_D: &Vector3<f64>,
        f: &Vector3<f64>,
        K_F: &Matrix3<f64>,
    ) -> Result<JointStiffness, HandError> {
        check_finite3("theta", theta)?;
        check_finite3("p_D", p_D)?;
        check_finite3("f", f)?;
        check_symmetric("K_F", K_F)?;
        let J = self.jacobian_point(theta, p_D);
        let Jinv = inverse_checked(self.index, "contact-point Jacobian", &J)?;
        let H = self.jt_f_derivative(theta, p_D, f);
        let K_jacobian = J.transpose() * K_F * J;
        let K_geometric = -H;
        let dK_F = Jinv.transpose() * H * Jinv;
        Ok(JointStiffness {
            K_theta: K_jacobian + K_geometric,
            K_jacobian,
            K_geometric,
            J,
            uncorrected_error: dK_F.norm() / K_F.norm().max(f64::MIN_POSITIVE),
        })
    }

    /// The reverse map: the Cartesian stiffness (N/m, in H) of the fingertip material point
    /// `p_D` of a finger under joint stiffness `K_theta` at the loaded posture θ with contact
    /// force `f`: `K_F = J⁻ᵀ·(K_θ + ∂(Jᵀf)/∂θ)·J⁻¹`.
    ///
    /// # Errors
    /// [`HandError::Singular`] at a singular posture (J not invertible);
    /// [`HandError::InvalidInput`] for non-finite input or a non-symmetric K_θ.
    pub fn cartesian_stiffness(
        &self,
        theta: &Vector3<f64>,
        p_D: &Vector3<f64>,
        f: &Vector3<f64>,
        K_theta: &Matrix3<f64>,
    ) -> Result<Matrix3<f64>, HandError> {
        check_finite3("theta", theta)?;
        check_finite3("p_D", p_D)?;
        check_finite3("f", f)?;
        check_symmetric("K_theta", K_theta)?;
        let J = self.jacobian_point(theta, p_D);
        let Jinv = inverse_checked(self.index, "contact-point Jacobian", &J)?;
        let H = self.jt_f_derivative(theta, p_D, f);
        Ok(Jinv.transpose() * (K_theta + H) * Jinv)
    }

    /// The stiffness-control set point θ_d such that the law `τ = K_θ·(θ_d − θ)` holds the
    /// finger at θ_eq while it exerts `f_eq` (N, in H, force **on the object**) at `p_D`:
    /// `K_θ·(θ_d − θ_eq) = J(θ_eq)ᵀ·f_eq`. (Gravity is compensated separately.)
    ///
    /// # Errors
    /// [`HandError::Singular`] if K_θ is singular; [`HandError::InvalidInput`] for non-finite
    /// input.
    pub fn set_point(
        &self,
        theta_eq: &Vector3<f64>,
        p_D: &Vector3<f64>,
        f_eq: &Vector3<f64>,
        K_theta: &Matrix3<f64>,
    ) -> Result<Vector3<f64>, HandError> {
        check_finite3("theta_eq", theta_eq)?;
        check_finite3("p_D", p_D)?;
        check_finite3("f_eq", f_eq)?;
        check_finite33("K_theta", K_theta)?;
        let Kinv = inverse_checked(self.index, "joint stiffness K_theta", K_theta)?;
        let tau = self.jacobian_point(theta_eq, p_D).transpose() * f_eq;
        Ok(theta_eq + Kinv * tau)
    }
}

/// Compare a requested joint stiffness with the passive tendon stiffness
/// `K_passive = Rᵀ·diag(k_t)·R` (thesis §3.4.2: the tendons bound the achievable stiffness).
///
/// # Errors
/// [`HandError::InvalidInput`] for non-finite input or a K_passive that is not positive
/// definite.
pub fn tendon_bound(
    K_theta: &Matrix3<f64>,
    K_passive: &Matrix3<f64>,
) -> Result<TendonBound, HandError> {
    check_finite33("K_theta", K_theta)?;
    check_symmetric("K_passive", K_passive)?;
    let Ks = (K_theta + K_theta.transpose()) * 0.5;
    let L = K_passive
        .cholesky()
        .ok_or_else(|| HandError::InvalidInput {
            field: "K_passive",
            reason: "not positive definite".into(),
        })?;
    // λ(L⁻¹·K·L⁻ᵀ) are the generalized eigenvalues of (K, K_passive).
    let Linv = L.l().try_inverse().ok_or_else(|| HandError::InvalidInput {
        field: "K_passive",
        reason: "Cholesky factor not invertible".into(),
    })?;
    let M = Linv * Ks * Linv.transpose();
    let ratio = M.symmetric_eigen().eigenvalues.max();
    let min_margin = (K_passive - Ks).symmetric_eigen().eigenvalues.min();
    Ok(TendonBound {
        ratio,
        within: ratio <= 1.0 + 1e-9,
        min_margin,
    })
}

#[cfg(test)]
mod tests {
    use super::super::HandModel;
    use super::*;
    use nalgebra::Rotation3;

    /// A loaded equilibrium: finger 0 on the +x face of a 4 cm cube at the nominal centre,
    /// pressing with 1.5 N plus 0.4 N of friction, contact material point on the tip sphere.
    fn loaded() -> (
        Finger,
        Vector3<f64>,
        Vector3<f64>,
        Vector3<f64>,
        Matrix3<f64>,
    ) {
        let h = HandModel::graspbench_hand().unwrap();
        let fi = h.fingers[0].clone();
        let n = Vector3::x();
        let p = h.nominal_grasp_centre + 0.02 * n;
        let sol = fi.ik_tangent(&p, &n, 0.0).unwrap();
        // force on the object: into the face (−n) plus tangential friction
        let f = -1.5 * n + Vector3::new(0.0, 0.25, 0.4);
        // an anisotropic SPD fingertip stiffness (N/m), rotated off the axes
        let R = Rotation3::from_euler_angles(0.3, -0.2, 0.5);
        let K_F = R.matrix()
            * Matrix3::from_diagonal(&Vector3::new(1000.0, 600.0, 800.0))
            * R.matrix().transpose();
        (fi, sol.theta, sol.p_D_contact, f, K_F)
    }

    /// Push the contact material point by δp (solve θ with FK), apply τ = K_θ(θ_d − θ), solve
    /// the torque balance Jᵀf = τ for f, and return the measured −∂f/∂p by central
    /// differences.
    fn measured_stiffness(
        fi: &Finger,
        th_eq: &Vector3<f64>,
        p_D: &Vector3<f64>,
        K_theta: &Matrix3<f64>,
        th_d: &Vector3<f64>,
        h: f64,
    ) -> Matrix3<f64> {
        let p_eq = fi.forward(th_eq).distal_point(p_D);
        let force_at = |dp: Vector3<f64>| {
            let target = p_eq + dp;
            let mut th = *th_eq;
            for _ in 0..50 {
                let e = target - fi.forward(&th).distal_point(p_D);
                if e.norm() < 1e-16 {
                    break;
                }
                th += fi.jacobian_point(&th, p_D).try_inverse().unwrap() * e;
            }
            let tau = K_theta * (th_d - th);
            fi.jacobian_point(&th, p_D)
                .transpose()
                .try_inverse()
                .unwrap()
                * tau
        };
        Matrix3::from_columns(&[0, 1, 2].map(|i| {
            let mut d = Vector3::zeros();
            d[i] = h;
            -(force_at(d) - force_at(-d)) / (2.0 * h)
        }))
    }

    #[test]
    fn loaded_equilibrium_fingertip_stiffness_equals_K_F_with_geometric_term() {
        let (fi, th, p_D, f, K_F) = loaded();
        let js = fi.joint_stiffness(&th, &p_D, &f, &K_F).unwrap();
        let th_d = fi.set_point(&th, &p_D, &f, &js.K_theta).unwrap();
        // the set point reproduces the contact force at equilibrium
        let f0 = js.J.transpose().try_inverse().unwrap() * (js.K_theta * (th_d - th));
        assert!((f0 - f).norm() < 1e-12, "equilibrium force {f0} vs {f}");
        let K = measured_stiffness(&fi, &th, &p_D, &js.K_theta, &th_d, 1e-6);
        let err = (K - K_F).norm() / K_F.norm();
        assert!(
            err < 1e-6,
            "with the geometric term: measured {K} vs K_F {K_F}: rel {err:.3e}"
        );

        // Without it (thesis Eq. 3.14 alone) the stiffness is wrong, by the reported amount.
        let th_d0 = fi.set_point(&th, &p_D, &f, &js.K_jacobian).unwrap();
        let K0 = measured_stiffness(&fi, &th, &p_D, &js.K_jacobian, &th_d0, 1e-6);
        let err0 = (K0 - K_F).norm() / K_F.norm();
        eprintln!(
            "fingertip stiffness error: with geometric term {err:.2e}, without {err0:.3e} (predicted {:.3e})",
            js.uncorrected_error
        );
        assert!(
            err0 > 1e-3,
            "the geometric term must matter here: {err0:.3e}"
        );
        assert!(
            (err0 - js.uncorrected_error).abs() < 1e-6,
            "reported uncorrected error {:.6e} vs measured {err0:.6e}",
            js.uncorrected_error
        );
    }

    #[test]
    fn reverse_map_inverts_forward_map_and_matches_measurement() {
        let (fi, th, p_D, f, K_F) = loaded();
        let js = fi.joint_stiffness(&th, &p_D, &f, &K_F).unwrap();
        let back = fi.cartesian_stiffness(&th, &p_D, &f, &js.K_theta).unwrap();
        assert!((back - K_F).norm() < 1e-9 * K_F.norm(), "{back} vs {K_F}");
        // an arbitrary SPD joint stiffness → its fingertip stiffness, measured
        let K_theta = Matrix3::new(3.0, 0.4, 0.1, 0.4, 2.0, 0.3, 0.1, 0.3, 1.0);
        let K_pred = fi.cartesian_stiffness(&th, &p_D, &f, &K_theta).unwrap();
        let th_d = fi.set_point(&th, &p_D, &f, &K_theta).unwrap();
        let K_meas = measured_stiffness(&fi, &th, &p_D, &K_theta, &th_d, 1e-6);
        let err = (K_meas - K_pred).norm() / K_pred.norm();
        assert!(
            err < 1e-6,
            "predicted {K_pred} vs measured {K_meas}: {err:.3e}"
        );
    }

    #[test]
    fn singular_posture_and_bad_input_are_errors() {
        let h = HandModel::graspbench_hand().unwrap();
        let fi = &h.fingers[2];
        // straight finger: the two flexion columns are parallel at the tip → singular J
        let e = fi
            .joint_stiffness(
                &Vector3::zeros(),
                &fi.p_D_tip,
                &Vector3::zeros(),
                &Matrix3::identity(),
            )
            .unwrap_err();
        assert!(matches!(e, HandError::Singular { finger: 2, .. }), "{e}");
        assert!(matches!(
            fi.cartesian_stiffness(
                &Vector3::zeros(),
                &fi.p_D_tip,
                &Vector3::zeros(),
                &Matrix3::identity()
            ),
            Err(HandError::Singular { .. })
        ));
        let th = Vector3::new(0.1, 0.4, 0.9);
        let asym = Matrix3::new(1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(matches!(
            fi.joint_stiffness(&th, &fi.p_D_tip, &Vector3::zeros(), &asym),
            Err(HandError::InvalidInput { field: "K_F", .. })
        ));
        assert!(matches!(
            fi.set_point(&th, &fi.p_D_tip, &Vector3::x(), &Matrix3::zeros()),
            Err(HandError::Singular { .. })
        ));
    }

    #[test]
    fn tendon_bound_reports_requests_beyond_the_tendons() {
        let h = HandModel::graspbench_hand().unwrap();
        let Kp = h.tendons.passive_stiffness_all();
        let half = tendon_bound(&(Kp * 0.5), &Kp).unwrap();
        assert!(half.within && (half.ratio - 0.5).abs() < 1e-12, "{half:?}");
        let over = tendon_bound(&(Kp * 1.5), &Kp).unwrap();
        assert!(
            !over.within && (over.ratio - 1.5).abs() < 1e-12 && over.min_margin < 0.0,
            "{over:?}"
        );
        // a 1 kN/m fingertip at the 4 cm cube posture: within the tendons
        let (fi, th, p_D, f, _) = loaded();
        let js = fi
            .joint_stiffness(&th, &p_D, &f, &(Matrix3::identity() * 1000.0))
            .unwrap();
        let b = tendon_bound(&js.K_theta, &Kp).unwrap();
        assert!(b.within, "1 kN/m must be within the tendons: {b:?}");
        // independent check of `ratio`: Kp·ratio − K is PSD and singular
        let m = (Kp * b.ratio - (js.K_theta + js.K_theta.transpose()) * 0.5)
            .symmetric_eigen()
            .eigenvalues
            .min();
        assert!(m.abs() < 1e-9 * Kp.norm(), "{m}");
    }
}
