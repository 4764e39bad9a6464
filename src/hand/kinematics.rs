//! Finger kinematics: forward kinematics, Jacobians, the geometric-stiffness term
//! ∂(Jᵀf)/∂θ, inverse kinematics of a fingertip tangent to a face, reachability.
//!
//! All quantities in the palm frame H unless named otherwise; θ in rad, lengths in m.
//! For a revolute chain with joint axes `a_k` and axis points `o_k` (in H) the translational
//! Jacobian of a point `p` fixed in the distal link has columns `J_k = a_k × (p − o_k)`
//! (every joint moves the distal link).

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

use super::model::{Finger, axis_rotation};
use super::{HandError, check_finite3};

/// Forward kinematics of one finger at one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerKinematics {
    /// Pose in H of each link frame (= its parent joint frame), base → tip, `X_H_Lk`.
    pub X_H_L: [Isometry3<f64>; 3],
    /// Unit joint axes in H, base → tip.
    pub axes: [Vector3<f64>; 3],
    /// Joint axis points (joint frame origins) in H, m.
    pub origins: [Vector3<f64>; 3],
    /// Fingertip sphere centre in H, m.
    pub tip_centre: Vector3<f64>,
}

/// The translational and angular parts of the spatial Jacobian of a point fixed in the distal
/// link, in H: the distal link's twist is `(δ, d) = (angular·θ̇, linear·θ̇)` (thesis Eq. 2.2
/// ordering: rotation, then displacement of the reference point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialJacobian {
    /// Angular velocity per joint rate, columns `a_k`, rad/rad.
    pub angular: Matrix3<f64>,
    /// Point velocity per joint rate, columns `a_k × (p − o_k)`, m/rad.
    pub linear: Matrix3<f64>,
}

/// A joint-limit violation (or the nearest limit), naming the joint.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitViolation {
    /// Joint index in the finger (0 = abduction).
    pub joint: usize,
    /// Joint name.
    pub name: String,
    /// The angle, rad.
    pub angle: f64,
    /// Lower limit, rad.
    pub lower: f64,
    /// Upper limit, rad.
    pub upper: f64,
}

/// What the reachability analysis found for one target (an answer, not an error).
#[derive(Debug, Clone, PartialEq)]
pub struct Reachability {
    /// Finger index.
    pub finger: usize,
    /// Target fingertip-sphere centre in H, m.
    pub target: Vector3<f64>,
    /// Whether a posture within the joint limits puts the tip centre on the target
    /// (to [`IK_TOLERANCE`]).
    pub reachable: bool,
    /// The chosen posture when reachable; otherwise the closest posture within limits.
    pub theta: Vector3<f64>,
    /// Distance from the tip centre at `theta` to the target, m.
    pub residual_m: f64,
    /// Joint-limit margins `min(θ − lower, upper − θ)` per joint (rad, negative = violated) of
    /// the exact solution on the inward-curling branch if one exists ignoring limits,
    /// otherwise of `theta`.
    pub margins: Vector3<f64>,
    /// The most violated limit of the exact solution, when the target is reachable only
    /// outside the limits.
    pub violated: Option<LimitViolation>,
    /// Smallest singular value of the tip-centre Jacobian at `theta`, m/rad (0 = singular).
    pub sigma_min: f64,
}

/// An inverse-kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles, rad.
    pub theta: Vector3<f64>,
    /// Tip-sphere centre in H, m.
    pub tip_centre: Vector3<f64>,
    /// Distance from the tip centre to the target, m (≤ [`IK_TOLERANCE`]).
    pub residual_m: f64,
    /// Joint-limit margins `min(θ − lower, upper − θ)`, rad (all ≥ 0).
    pub margins: Vector3<f64>,
    /// For a tangent placement: the fingertip material point facing the face (the contact
    /// point when the backoff is zero), in the distal link frame D, m.
    pub p_D_contact: Vector3<f64>,
    /// Smallest singular value of the tip-centre Jacobian, m/rad.
    pub sigma_min: f64,
}

/// Position tolerance of the inverse kinematics, m (10 nm: far below any contact geometry).
pub const IK_TOLERANCE: f64 = 1e-8;

impl FingerKinematics {
    /// Translational Jacobian (3×3, m/rad) of a point `p_H` (given in H at this posture) fixed
    /// in the distal link: columns `a_k × (p − o_k)`.
    pub fn jacobian_point_h(&self, p_H: &Vector3<f64>) -> Matrix3<f64> {
        Matrix3::from_columns(&[0, 1, 2].map(|k| self.axes[k].cross(&(p_H - self.origins[k]))))
    }

    /// Pose of the distal link in H.
    pub fn X_H_D(&self) -> Isometry3<f64> {
        self.X_H_L[2]
    }

    /// A point given in the distal frame D, expressed in H.
    pub fn distal_point(&self, p_D: &Vector3<f64>) -> Vector3<f64> {
        (self.X_H_L[2] * Point3::from(*p_D)).coords
    }
}

/// The fingertip-centre target of a sphere tangent to a face at `p` with outward unit normal
/// `n`, backed off by `backoff` along the normal: `p + (r + backoff)·n`.
pub fn tangent_target(p: &Vector3<f64>, n: &Vector3<f64>, r: f64, backoff: f64) -> Vector3<f64> {
    p + (r + backoff) * n
}

fn check_unit(field: &'static str, n: &Vector3<f64>) -> Result<(), HandError> {
    check_finite3(field, n)?;
    if (n.norm() - 1.0).abs() > 1e-9 {
        return Err(HandError::InvalidInput {
            field,
            reason: format!("not a unit vector (norm {})", n.norm()),
        });
    }
    Ok(())
}

fn sigma_min(J: &Matrix3<f64>) -> f64 {
    J.singular_values().min()
}

impl Finger {
    /// Forward kinematics: pose of every link, the joint axes and points, and the fingertip
    /// centre, in H. `X_H_Lk = X_H_L(k−1) · X_origin_k · Rot(axis_k, θ_k)`. O(1), no allocation.
    pub fn forward(&self, theta: &Vector3<f64>) -> FingerKinematics {
        let mut X = Isometry3::identity();
        let mut X_H_L = [Isometry3::identity(); 3];
        let mut axes = [Vector3::zeros(); 3];
        let mut origins = [Vector3::zeros(); 3];
        for k in 0..3 {
            X *= self.origins[k];
            X.rotation *= axis_rotation(&self.axes[k], theta[k]);
            X_H_L[k] = X;
            axes[k] = X.rotation * self.axes[k].into_inner();
            origins[k] = X.translation.vector;
        }
        let tip_centre = (X * Point3::from(self.p_D_tip)).coords;
        FingerKinematics {
            X_H_L,
            axes,
            origins,
            tip_centre,
        }
    }

    /// Translational Jacobian (3×3, m/rad, in H) of a point fixed in the distal link, given by
    /// its coordinates `p_D` in the distal frame D: `δp = J·δθ`.
    pub fn jacobian_point(&self, theta: &Vector3<f64>, p_D: &Vector3<f64>) -> Matrix3<f64> {
        let k = self.forward(theta);
        k.jacobian_point_h(&k.distal_point(p_D))
    }

    /// Spatial Jacobian of the distal link about a point `p_D` fixed in it (see
    /// [`SpatialJacobian`]).
    pub fn spatial_jacobian(&self, theta: &Vector3<f64>, p_D: &Vector3<f64>) -> SpatialJacobian {
        let k = self.forward(theta);
        SpatialJacobian {
            angular: Matrix3::from_columns(&k.axes),
            linear: k.jacobian_point_h(&k.distal_point(p_D)),
        }
    }

    /// The geometric term `∂(J(θ)ᵀ f)/∂θ` (3×3, N·m/rad) for a point fixed in the distal link
    /// (`p_D`) and a force `f` (N, in H) held constant — the posture dependence of the
    /// Jacobian that \[Cutkosky & Kao 1989\] add to thesis Eq. (3.14).
    ///
    /// With `J_k = a_k × (p − o_k)`: moving joint m rotates everything distal to it, so
    /// `∂J_k/∂θ_m = a_m × J_k` for m ≤ k and `a_k × J_m` for m > k (the latter because p moves
    /// but a_k, o_k do not); hence `H_km = f·(a_min(k,m) × J_max(k,m))`, symmetric.
    pub fn jt_f_derivative(
        &self,
        theta: &Vector3<f64>,
        p_D: &Vector3<f64>,
        f: &Vector3<f64>,
    ) -> Matrix3<f64> {
        let k = self.forward(theta);
        let J = k.jacobian_point_h(&k.distal_point(p_D));
        Matrix3::from_fn(|r, c| {
            let (lo, hi) = (r.min(c), r.max(c));
            f.dot(&k.axes[lo].cross(&J.column(hi).into_owned()))
        })
    }

    /// Joint-limit margins `min(θ − lower, upper − θ)` per joint, rad (negative = violated).
    pub fn limit_margins(&self, theta: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|k, _| (theta[k] - self.lower[k]).min(self.upper[k] - theta[k]))
    }

    /// The most violated joint limit at `theta`, if any.
    pub fn worst_violation(&self, theta: &Vector3<f64>) -> Option<LimitViolation> {
        let m = self.limit_margins(theta);
        let k = m.imin();
        (m[k] < 0.0).then(|| LimitViolation {
            joint: k,
            name: self.joint_names[k].clone(),
            angle: theta[k],
            lower: self.lower[k],
            upper: self.upper[k],
        })
    }

    /// `Err(JointLimit)` naming the finger and the most violated joint, if `theta` is outside
    /// the limits.
    ///
    /// # Errors
    /// [`HandError::JointLimit`]; [`HandError::InvalidInput`] for NaN.
    pub fn check_limits(&self, theta: &Vector3<f64>) -> Result<(), HandError> {
        check_finite3("theta", theta)?;
        match self.worst_violation(theta) {
            None => Ok(()),
            Some(v) => Err(HandError::JointLimit {
                finger: self.index,
                joint: v.name,
                angle: v.angle,
                lower: v.lower,
                upper: v.upper,
            }),
        }
    }

    /// Damped least squares (Levenberg–Marquardt) on the tip centre from one seed; with
    /// `limits`, each step is projected onto the joint box. Returns (θ, residual). Deterministic.
    fn solve_lm(
        &self,
        target: &Vector3<f64>,
        seed: Vector3<f64>,
        limits: bool,
    ) -> (Vector3<f64>, f64) {
        let clamp = |t: Vector3<f64>| {
            if limits {
                t.zip_zip_map(&self.lower, &self.upper, |x, lo, hi| x.clamp(lo, hi))
            } else {
                t
            }
        };
        let mut theta = clamp(seed);
        let mut k = self.forward(&theta);
        let mut e = target - k.tip_centre;
        let mut err = e.norm();
        // Damping in (m/rad)²: 1e-6 ≈ (1 mm/rad)², small against JᵀJ ≈ (5 cm/rad)² away from
        // singularities; adapted by the usual ×0.3 / ×10 rule.
        let mut mu = 1e-6;
        for _ in 0..200 {
            if err < 1e-13 {
                break;
            }
            let J = k.jacobian_point_h(&k.tip_centre);
            let A = J.transpose() * J + Matrix3::identity() * mu;
            let Some(step) = A.cholesky().map(|c| c.solve(&(J.transpose() * e))) else {
                mu *= 10.0;
                continue;
            };
            let cand = clamp(theta + step);
            let kc = self.forward(&cand);
            let ec = target - kc.tip_centre;
            if ec.norm() < err {
                theta = cand;
                k = kc;
                e = ec;
                err = e.norm();
                mu = (mu * 0.3).max(1e-14);
            } else {
                mu *= 10.0;
                if mu > 1e3 {
                    break;
                }
            }
        }
        (theta, err)
    }

    /// Deterministic seeds for the IK: a 3×3×2 grid over the joint ranges, inward-curled.
    fn seeds(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        let mid = (self.lower + self.upper) * 0.5;
        let span = self.upper - self.lower;
        [-0.3, 0.0, 0.3].into_iter().flat_map(move |a| {
            [-0.25, 0.0, 0.25].into_iter().flat_map(move |b| {
                [0.1, 0.35].into_iter().map(move |c| {
                    Vector3::new(
                        mid[0] + a * span[0],
                        mid[1] + b * span[1],
                        (c * span[2]).max(0.2).min(self.upper[2]),
                    )
                })
            })
        })
    }

    /// Reachability of a fingertip-centre target `c` (m, in H): searches the exact solutions
    /// ignoring limits (damped least squares from deterministic seeds), prefers the branch with
    /// the distal joint curled inward (θ₂ > 0) and, among solutions inside the limits, the one
    /// with the largest limit margin; if none is inside, reports the least-violating solution's
    /// worst limit and the closest posture within limits.
    ///
    /// Cost: ≈ 18 seeds × ≤ 200 iterations of a 3×3 solve; allocation-free.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for a non-finite target.
    pub fn reachability_point(&self, c: &Vector3<f64>) -> Result<Reachability, HandError> {
        check_finite3("target", c)?;
        let wrap = |t: Vector3<f64>| {
            t.map(|x| {
                let y = x.rem_euclid(std::f64::consts::TAU);
                if y > std::f64::consts::PI {
                    y - std::f64::consts::TAU
                } else {
                    y
                }
            })
        };
        // Best exact solution, in lexicographic preference: (inside limits, inward branch,
        // largest min margin). `key` is larger-is-better.
        let key = |t: &Vector3<f64>| {
            let m = self.limit_margins(t).min();
            (m >= 0.0, t[2] > 0.0, m)
        };
        let mut best: Option<(Vector3<f64>, f64)> = None;
        for seed in self.seeds() {
            let (t, err) = self.solve_lm(c, seed, false);
            if err > IK_TOLERANCE * 0.1 {
                continue;
            }
            let t = wrap(t);
            let better = match &best {
                None => true,
                Some((b, _)) => key(&t).partial_cmp(&key(b)) == Some(std::cmp::Ordering::Greater),
            };
            if better {
                best = Some((t, err));
            }
        }
        if let Some((t, err)) = best
            && self.limit_margins(&t).min() >= 0.0
        {
            let J = self
                .forward(&t)
                .jacobian_point_h(&self.forward(&t).tip_centre);
            return Ok(Reachability {
                finger: self.index,
                target: *c,
                reachable: true,
                theta: t,
                residual_m: err,
                margins: self.limit_margins(&t),
                violated: None,
                sigma_min: sigma_min(&J),
            });
        }
        // Not reachable within limits: closest posture inside the box.
        let mut closest = (Vector3::zeros(), f64::INFINITY);
        for seed in self.seeds() {
            let (t, err) = self.solve_lm(c, seed, true);
            if err < closest.1 {
                closest = (t, err);
            }
        }
        let k = self.forward(&closest.0);
        let J = k.jacobian_point_h(&k.tip_centre);
        // Projected descent can land on the target at a limit: then it is reachable.
        let reachable = closest.1 <= IK_TOLERANCE;
        let (margins, violated) = match (&best, reachable) {
            (Some((t, _)), false) => (self.limit_margins(t), self.worst_violation(t)),
            _ => (self.limit_margins(&closest.0), None),
        };
        Ok(Reachability {
            finger: self.index,
            target: *c,
            reachable,
            theta: closest.0,
            residual_m: closest.1,
            margins,
            violated,
            sigma_min: sigma_min(&J),
        })
    }

    /// Reachability of a tangent placement: fingertip sphere touching the face through `p`
    /// (m, in H) with outward unit normal `n`, backed off by `backoff` (m) along `n`
    /// (tip centre = p + (r + backoff)·n).
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for non-finite input, a non-unit normal or a negative or
    /// non-finite backoff.
    pub fn reachability(
        &self,
        p: &Vector3<f64>,
        n: &Vector3<f64>,
        backoff: f64,
    ) -> Result<Reachability, HandError> {
        check_finite3("p", p)?;
        check_unit("n", n)?;
        if !(backoff.is_finite() && backoff >= 0.0) {
            return Err(HandError::InvalidInput {
                field: "backoff",
                reason: format!("{backoff} m; must be finite and ≥ 0"),
            });
        }
        self.reachability_point(&tangent_target(p, n, self.tip_radius, backoff))
    }

    /// Inverse kinematics of the tip centre (m, in H), inside the joint limits, inward-curling
    /// branch preferred (see [`Finger::reachability_point`]).
    ///
    /// # Errors
    /// [`HandError::JointLimit`] naming the finger and the joint when the target is reachable
    /// only outside the limits; [`HandError::Unreachable`] otherwise (with the residual of the
    /// closest posture); [`HandError::InvalidInput`] for non-finite input.
    pub fn ik_point(&self, c: &Vector3<f64>) -> Result<IkSolution, HandError> {
        let r = self.reachability_point(c)?;
        self.solution_from(r, &Vector3::zeros())
    }

    /// Inverse kinematics placing the fingertip sphere tangent to a face at grasp point `p`
    /// (m, in H) with the object's outward unit normal `n` (tip centre = p + r·n), or at an
    /// approach point backed off by `backoff` ≥ 0 m along the normal.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// let hand = graspbench::hand::HandModel::graspbench_hand().unwrap();
    /// // finger 0 on the +x face of a 4 cm cube centred 9 cm above the palm
    /// let p: Vector3<f64> = Vector3::new(0.02, 0.0, 0.09);
    /// let sol = hand.finger(0).unwrap().ik_tangent(&p, &Vector3::x(), 0.0).unwrap();
    /// assert!((sol.tip_centre - (p + Vector3::x() * 0.008)).norm() < 1e-8);
    /// ```
    ///
    /// # Errors
    /// As [`Finger::ik_point`] and [`Finger::reachability`].
    pub fn ik_tangent(
        &self,
        p: &Vector3<f64>,
        n: &Vector3<f64>,
        backoff: f64,
    ) -> Result<IkSolution, HandError> {
        let r = self.reachability(p, n, backoff)?;
        self.solution_from(r, n)
    }

    fn solution_from(&self, r: Reachability, n: &Vector3<f64>) -> Result<IkSolution, HandError> {
        if !r.reachable {
            return Err(match r.violated {
                Some(v) => HandError::JointLimit {
                    finger: self.index,
                    joint: v.name,
                    angle: v.angle,
                    lower: v.lower,
                    upper: v.upper,
                },
                None => HandError::Unreachable {
                    finger: self.index,
                    residual_m: r.residual_m,
                },
            });
        }
        let k = self.forward(&r.theta);
        let p_H = k.tip_centre - self.tip_radius * n;
        let p_D_contact = (k.X_H_D().inverse() * Point3::from(p_H)).coords;
        Ok(IkSolution {
            theta: r.theta,
            tip_centre: k.tip_centre,
            residual_m: r.residual_m,
            margins: r.margins,
            p_D_contact,
            sigma_min: r.sigma_min,
        })
    }

    /// The fingertip material point (in D) that faces a surface of outward normal `n_H` at
    /// posture `theta`: `X_H_D⁻¹·(c − r·n)`. At a tangent contact it is the contact point.
    pub fn contact_point_D(&self, theta: &Vector3<f64>, n_H: &Vector3<f64>) -> Vector3<f64> {
        let k = self.forward(theta);
        (k.X_H_D().inverse() * Point3::from(k.tip_centre - self.tip_radius * n_H)).coords
    }

    /// Jacobian (3×3) of the centre of mass of finger link `link` (0..3) — columns
    /// `a_m × (c − o_m)` for joints m ≤ link, zero beyond.
    pub fn jacobian_com(&self, k: &FingerKinematics, link: usize) -> Matrix3<f64> {
        let c = (k.X_H_L[link] * Point3::from(self.coms[link])).coords;
        Matrix3::from_fn(|r, m| {
            if m <= link {
                k.axes[m].cross(&(c - k.origins[m]))[r]
            } else {
                0.0
            }
        })
    }

    /// Joint-space mass matrix (3×3, kg·m²) of the finger at θ (palm fixed):
    /// `M = Σ_k m_k·J_ckᵀ·J_ck + J_ωkᵀ·(R_k·I_k·R_kᵀ)·J_ωk`, J_ωk having columns a_m for m ≤ k.
    pub fn mass_matrix(&self, theta: &Vector3<f64>) -> Matrix3<f64> {
        let k = self.forward(theta);
        let mut M = Matrix3::zeros();
        for l in 0..3 {
            let Jc = self.jacobian_com(&k, l);
            let Jw = Matrix3::from_fn(|r, m| if m <= l { k.axes[m][r] } else { 0.0 });
            let R = k.X_H_L[l].rotation.to_rotation_matrix();
            let I_H = R.matrix() * self.inertias[l] * R.matrix().transpose();
            M += Jc.transpose() * Jc * self.masses[l] + Jw.transpose() * I_H * Jw;
        }
        M
    }

    /// Highest natural frequency (rad/s) of the finger under joint stiffness `K` (N·m/rad) at
    /// θ: `ω_max = √λ_max(M⁻¹·K)` (generalized eigenvalue via the Cholesky factor of M).
    /// Explicitly integrated or sampled springs need `ω_max·Δt` well below 2 (see
    /// `docs/simulation-fidelity.md`, Damping and the control loop); thesis §3.4.2: high stiffness needs fast servo rates.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for a non-finite K; [`HandError::Singular`] if M is not
    /// positive definite (impossible for a validated model).
    pub fn max_natural_frequency(
        &self,
        theta: &Vector3<f64>,
        K: &Matrix3<f64>,
    ) -> Result<f64, HandError> {
        super::check_finite33("K", K)?;
        let M = self.mass_matrix(theta);
        let sigma_min = M.symmetric_eigen().eigenvalues.min();
        let L = M.cholesky().ok_or(HandError::Singular {
            finger: self.index,
            what: "mass matrix",
            sigma_min,
        })?;
        let Linv = L.l().try_inverse().ok_or(HandError::Singular {
            finger: self.index,
            what: "mass matrix",
            sigma_min,
        })?;
        let Ks = (K + K.transpose()) * 0.5;
        let lam = (Linv * Ks * Linv.transpose())
            .symmetric_eigen()
            .eigenvalues
            .max();
        Ok(lam.max(0.0).sqrt())
    }

    /// Gravity-compensation torque (N·m): the joint torque that holds the finger's links
    /// still against gravity `g_H` (m/s², in H): `τ_g = −Σ_k J_ckᵀ·m_k·g`.
    pub fn gravity_torque(&self, theta: &Vector3<f64>, g_H: &Vector3<f64>) -> Vector3<f64> {
        let k = self.forward(theta);
        let mut tau = Vector3::zeros();
        for l in 0..3 {
            tau -= self.jacobian_com(&k, l).transpose() * (self.masses[l] * g_H);
        }
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::super::HandModel;
    use super::*;
    use proptest::prelude::*;

    fn hand() -> HandModel {
        HandModel::graspbench_hand().expect("embedded hand loads")
    }

    fn rel(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
        (a - b).norm() / b.norm().max(1e-300)
    }

    /// Central-difference derivative of a vector function of θ, column by column.
    fn fd(fun: impl Fn(&Vector3<f64>) -> Vector3<f64>, th: &Vector3<f64>, h: f64) -> Matrix3<f64> {
        Matrix3::from_columns(&[0, 1, 2].map(|k| {
            let mut tp = *th;
            let mut tm = *th;
            tp[k] += h;
            tm[k] -= h;
            (fun(&tp) - fun(&tm)) / (2.0 * h)
        }))
    }

    fn in_limits() -> impl Strategy<Value = (usize, Vector3<f64>)> {
        (0usize..3, 0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64).prop_map(|(f, a, b, c)| {
            let h = hand();
            let fi = &h.fingers[f];
            let t = Vector3::new(a, b, c);
            (f, fi.lower + (fi.upper - fi.lower).component_mul(&t))
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn jacobian_matches_finite_differences((f, th) in in_limits(), px in -0.01..0.01f64, pz in 0.0..0.04f64) {
            let h = hand();
            let fi = &h.fingers[f];
            let p_D = Vector3::new(px, 0.3 * px, pz);
            let J = fi.jacobian_point(&th, &p_D);
            let Jfd = fd(|t| fi.forward(t).distal_point(&p_D), &th, 1e-6);
            prop_assert!(rel(&J, &Jfd) < 1e-8, "J {J} vs FD {Jfd}: rel {:.2e}", rel(&J, &Jfd));
            let S = fi.spatial_jacobian(&th, &p_D);
            prop_assert!(rel(&S.linear, &J) < 1e-15);
            // angular part: FD of the distal rotation, ω = vee(Ṙ Rᵀ)
            let R0 = fi.forward(&th).X_H_D().rotation;
            for k in 0..3 {
                let mut tp = th; tp[k] += 1e-6;
                let w = (fi.forward(&tp).X_H_D().rotation * R0.inverse()).scaled_axis() / 1e-6;
                prop_assert!((w - S.angular.column(k)).norm() < 1e-6, "ω {w} vs {}", S.angular.column(k));
            }
        }

        #[test]
        fn jt_f_derivative_matches_finite_differences((f, th) in in_limits(), fx in -3.0..3.0f64, fy in -3.0..3.0f64, fz in -3.0..3.0f64) {
            let h = hand();
            let fi = &h.fingers[f];
            let p_D = fi.p_D_tip + Vector3::new(0.008, 0.0, 0.0);
            let force = Vector3::new(fx, fy, fz);
            let H = fi.jt_f_derivative(&th, &p_D, &force);
            let Hfd = fd(|t| fi.jacobian_point(t, &p_D).transpose() * force, &th, 1e-6);
            let err = (H - Hfd).norm();
            prop_assert!(err < 1e-8 * (1.0 + Hfd.norm()), "H {H} vs FD {Hfd}: |Δ| {err:.2e}");
            prop_assert!((H - H.transpose()).norm() < 1e-15 * (1.0 + H.norm()));
        }

        #[test]
        fn ik_inverts_fk_inside_limits((f, th) in in_limits()) {
            let h = hand();
            let fi = &h.fingers[f];
            let c = fi.forward(&th).tip_centre;
            let r = fi.reachability_point(&c).unwrap();
            prop_assert!(r.reachable, "FK point of an in-limit posture {th} must be reachable: {r:?}");
            let got = fi.forward(&r.theta).tip_centre;
            prop_assert!((got - c).norm() <= IK_TOLERANCE, "residual {:.2e}", (got - c).norm());
            prop_assert!(fi.limit_margins(&r.theta).min() >= 0.0);
        }

        #[test]
        fn gravity_torque_matches_potential_gradient((f, th) in in_limits()) {
            let h = hand();
            let fi = &h.fingers[f];
            let g = Vector3::new(0.3, -1.0, -9.81);
            // V(θ) = −Σ m g·c(θ); the holding torque is +∂V/∂θ.
            let V = |t: &Vector3<f64>| {
                let k = fi.forward(t);
                (0..3).map(|l| -fi.masses[l] * g.dot(&(k.X_H_L[l] * Point3::from(fi.coms[l])).coords)).sum::<f64>()
            };
            let tau = fi.gravity_torque(&th, &g);
            for k in 0..3 {
                let mut tp = th; tp[k] += 1e-6;
                let mut tm = th; tm[k] -= 1e-6;
                let dV = (V(&tp) - V(&tm)) / 2e-6;
                prop_assert!((dV - tau[k]).abs() < 1e-9, "joint {k}: ∂V {dV} vs τ_g {}", tau[k]);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// ½θ̇ᵀMθ̇ equals the kinetic energy Σ ½m|v_c|² + ½ωᵀIω computed from FK by finite
        /// differences along θ̇.
        #[test]
        fn mass_matrix_matches_kinetic_energy((f, th) in in_limits(), a in -1.0..1.0f64, b in -1.0..1.0f64, c in -1.0..1.0f64) {
            let h = hand();
            let fi = &h.fingers[f];
            let qd = Vector3::new(a, b, c);
            let eps = 1e-6;
            let (kp, km, k0) = (fi.forward(&(th + qd * eps)), fi.forward(&(th - qd * eps)), fi.forward(&th));
            let mut T = 0.0;
            for l in 0..3 {
                let com = |k: &FingerKinematics| (k.X_H_L[l] * Point3::from(fi.coms[l])).coords;
                let v = (com(&kp) - com(&km)) / (2.0 * eps);
                let w = (kp.X_H_L[l].rotation * km.X_H_L[l].rotation.inverse()).scaled_axis() / (2.0 * eps);
                let R = k0.X_H_L[l].rotation.to_rotation_matrix();
                let I_H = R.matrix() * fi.inertias[l] * R.matrix().transpose();
                T += 0.5 * fi.masses[l] * v.norm_squared() + 0.5 * w.dot(&(I_H * w));
            }
            let M = fi.mass_matrix(&th);
            let Tm = 0.5 * qd.dot(&(M * qd));
            prop_assert!((T - Tm).abs() <= 1e-8 * T.max(1e-12), "KE {T:.6e} vs ½θ̇ᵀMθ̇ {Tm:.6e}");
            prop_assert!(M.symmetric_eigen().eigenvalues.min() > 0.0);
        }
    }

    /// The documented design goal: the three fingertips reach the faces of objects 3–8 cm in
    /// size centred on the nominal grasp centre, from three sides, with approach points.
    #[test]
    fn fingertips_reach_cube_and_prism_faces_from_three_sides() {
        let h = hand();
        let c0 = h.nominal_grasp_centre;
        let mut failures = Vec::new();
        for size in [0.03, 0.04, 0.06, 0.08] {
            let a = size / 2.0;
            // Cube: finger 0 on +x, finger 1 on +y, finger 2 on −x (the grasp of `docs/simulation-fidelity.md`),
            // at the face centres and at points 30% of the half-width off-centre.
            let faces = [Vector3::x(), Vector3::y(), -Vector3::x()];
            for (f, n) in faces.iter().enumerate() {
                for off in [
                    Vector3::zeros(),
                    Vector3::new(0.0, 0.0, 0.3 * a),
                    n.cross(&Vector3::z()) * 0.3 * a,
                ] {
                    let p = c0 + a * n + off;
                    for backoff in [0.0, 0.01] {
                        let sol = match h.fingers[f].ik_tangent(&p, n, backoff) {
                            Ok(s) => s,
                            Err(e) => {
                                failures.push(format!("cube {size} m, finger {f}, n {n:?}, off {off:?}, backoff {backoff}: {e}"));
                                continue;
                            }
                        };
                        assert!(
                            sol.theta[2] > 0.0,
                            "inward-curl branch expected: {:?}",
                            sol.theta
                        );
                        assert!(
                            sol.sigma_min > 1e-3,
                            "near-singular posture {:?}: σ {}",
                            sol.theta,
                            sol.sigma_min
                        );
                        let want = p + (0.008 + backoff) * n;
                        assert!((sol.tip_centre - want).norm() < IK_TOLERANCE);
                        if backoff == 0.0 {
                            // contact material point sits on the face
                            let k = h.fingers[f].forward(&sol.theta);
                            assert!((k.distal_point(&sol.p_D_contact) - p).norm() < 1e-8);
                        }
                    }
                }
            }
            // Triangular prism (vertical axis) of inradius a, faces towards each finger's side,
            // both orientations (normals at −30/90/210° and at 30/150/270°).
            for rot in [-30.0f64, 30.0] {
                for f in 0..3 {
                    let mut best = None;
                    for face in 0..3 {
                        let ang = (rot + 120.0 * face as f64).to_radians();
                        let n = Vector3::new(ang.cos(), ang.sin(), 0.0);
                        let base = h.fingers[f].origins[0].translation.vector;
                        let d = n.dot(&Vector3::new(base.x, base.y, 0.0).normalize());
                        if best.is_none_or(|(bd, _)| d > bd) {
                            best = Some((d, n));
                        }
                    }
                    let (_, n) = best.unwrap();
                    let p = c0 + a * n;
                    if let Err(e) = h.fingers[f].ik_tangent(&p, &n, 0.0) {
                        failures.push(format!(
                            "prism inradius {a} rot {rot}, finger {f}, n {n:?}: {e}"
                        ));
                    }
                }
            }
        }
        assert!(
            failures.is_empty(),
            "{} unreachable:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }

    #[test]
    fn unreachable_and_limit_violations_name_finger_and_joint() {
        let h = hand();
        // far above the hand
        let e = h.fingers[1]
            .ik_point(&Vector3::new(0.0, 0.0, 0.5))
            .unwrap_err();
        match e {
            HandError::Unreachable { finger, residual_m } => {
                assert_eq!(finger, 1);
                assert!(residual_m > 0.3, "residual {residual_m}");
            }
            other => panic!("expected Unreachable, got {other}"),
        }
        // a point finger 0 reaches only by abducting beyond its ±0.6 rad limit: straight
        // finger swung sideways by 0.9 rad about its abduction axis.
        let fi = &h.fingers[0];
        let beyond = Vector3::new(0.9, 0.2, 0.4);
        let c = fi.forward(&beyond).tip_centre;
        let e = fi.ik_point(&c).unwrap_err();
        match &e {
            HandError::JointLimit {
                finger,
                joint,
                angle,
                upper,
                ..
            } => {
                assert_eq!(*finger, 0);
                assert_eq!(joint, "finger0_abd");
                assert!(angle > upper, "{e}");
            }
            other => panic!("expected JointLimit, got {other}"),
        }
        assert!(e.to_string().contains("finger0_abd"), "{e}");
        let r = fi.reachability_point(&c).unwrap();
        assert!(
            !r.reachable && r.residual_m > 1e-3 && r.margins[0] < 0.0,
            "{r:?}"
        );
        assert!(matches!(
            fi.check_limits(&beyond),
            Err(HandError::JointLimit { joint, .. }) if joint == "finger0_abd"
        ));
        // bad input
        assert!(matches!(
            fi.ik_tangent(&Vector3::zeros(), &Vector3::new(1.0, 1.0, 0.0), 0.0),
            Err(HandError::InvalidInput { field: "n", .. })
        ));
        assert!(matches!(
            fi.ik_point(&Vector3::new(f64::NAN, 0.0, 0.0)),
            Err(HandError::InvalidInput { .. })
        ));
    }

    #[test]
    fn fk_tip_of_straight_and_bent_finger_matches_closed_form() {
        // Independent closed form for the graspbench geometry: in the finger frame (x inward,
        // z up) with abduction α about x, flexions β, γ about y.
        let h = hand();
        for fi in &h.fingers {
            let th: Vector3<f64> = Vector3::new(0.3, 0.4, 0.7);
            let (a, b, g) = (th[0], th[1], th[2]);
            let (l1, l2, l3) = (0.015, 0.05, 0.035);
            // in the plane after abduction: inward u, up w
            let u = l2 * b.sin() + l3 * (b + g).sin();
            let w = l1 + l2 * b.cos() + l3 * (b + g).cos();
            let local = Vector3::new(u, -w * a.sin(), w * a.cos());
            let want = fi.origins[0] * Point3::from(local);
            let got = fi.forward(&th).tip_centre;
            assert!((got - want.coords).norm() < 1e-14, "{got} vs {want}");
        }
    }
}

#[cfg(test)]
mod fk_reference {
    //! FK reference for the yourdfpy cross-check (`tests/hand/check_urdf.py`): link poses and
    //! tip centres at a few configurations, committed as `tests/hand/fk_reference.json`.
    //! The Rust test checks its FK against the file (regenerate with `UPDATE_GOLDEN=1`);
    //! the Python script checks yourdfpy's FK against the same file. A mismatch here means
    //! the Rust kinematics or the URDF changed; regenerate only after reviewing the diff.
    use super::super::HandModel;
    use nalgebra::{Matrix4, Point3, Vector3};
    use serde_json::{Value, json};

    const PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/hand/fk_reference.json");

    fn configurations() -> Vec<[Vector3<f64>; 3]> {
        vec![
            [Vector3::zeros(); 3],
            [
                Vector3::new(0.3, 0.4, 0.7),
                Vector3::new(-0.2, 0.9, 1.2),
                Vector3::new(0.5, -0.6, 0.1),
            ],
            [
                Vector3::new(-0.55, 1.5, 1.8),
                Vector3::new(0.1, -0.9, 0.5),
                Vector3::new(0.0, 0.3, -0.15),
            ],
        ]
    }

    fn reference() -> Value {
        let h = HandModel::graspbench_hand().unwrap();
        let configs: Vec<Value> = configurations()
            .iter()
            .map(|th| {
                let mut joints = serde_json::Map::new();
                let mut tips = serde_json::Map::new();
                for f in &h.fingers {
                    for (name, angle) in f.joint_names.iter().zip(th[f.index].iter()) {
                        joints.insert(name.clone(), json!(angle));
                    }
                    let c = f.forward(&th[f.index]).tip_centre;
                    tips.insert(format!("finger{}", f.index), json!([c.x, c.y, c.z]));
                }
                let poses = h.link_poses(th);
                let mut links = serde_json::Map::new();
                for (l, x) in h.links.iter().zip(&poses) {
                    let m: Matrix4<f64> = x.to_homogeneous();
                    let rows: Vec<Vec<f64>> = (0..4)
                        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
                        .collect();
                    links.insert(l.name.clone(), json!(rows));
                }
                // tip sphere radius and centre in the distal frame, for the Python check
                json!({"joints": joints, "tip_centres": tips, "link_poses": links})
            })
            .collect();
        let tips: Vec<Value> = h
            .fingers
            .iter()
            .map(|f| {
                json!({"distal_link": h.links[f.links[2]].name, "radius": f.tip_radius,
                       "p_D": [f.p_D_tip.x, f.p_D_tip.y, f.p_D_tip.z]})
            })
            .collect();
        json!({"urdf": "assets/hand/graspbench_hand.urdf", "fingertips": tips,
               "configurations": configs})
    }

    #[test]
    fn fk_matches_committed_reference() {
        let want = reference();
        if std::env::var_os("UPDATE_GOLDEN").is_some() {
            std::fs::write(PATH, serde_json::to_string_pretty(&want).unwrap() + "\n").unwrap();
        }
        let text = std::fs::read_to_string(PATH).expect("tests/hand/fk_reference.json");
        let got: Value = serde_json::from_str(&text).unwrap();
        // numbers compared to 1e-12 m (JSON round-trips f64 exactly; slack for platforms)
        fn close(a: &Value, b: &Value, path: &str) {
            match (a, b) {
                (Value::Number(x), Value::Number(y)) => {
                    let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                    assert!((x - y).abs() < 1e-12, "{path}: {x} vs {y}");
                }
                (Value::Array(x), Value::Array(y)) => {
                    assert_eq!(x.len(), y.len(), "{path}");
                    for (i, (p, q)) in x.iter().zip(y).enumerate() {
                        close(p, q, &format!("{path}[{i}]"));
                    }
                }
                (Value::Object(x), Value::Object(y)) => {
                    assert_eq!(x.len(), y.len(), "{path}");
                    for (k, p) in x {
                        close(p, &y[k], &format!("{path}.{k}"));
                    }
                }
                _ => assert_eq!(a, b, "{path}"),
            }
        }
        close(&want, &got, "fk_reference");
        // the tip centre is the distal pose applied to p_D (internal consistency)
        let h = HandModel::graspbench_hand().unwrap();
        for th in configurations() {
            let poses = h.link_poses(&th);
            for f in &h.fingers {
                let c = poses[f.links[2]] * Point3::from(f.p_D_tip);
                assert!((c.coords - f.forward(&th[f.index]).tip_centre).norm() < 1e-15);
            }
        }
    }
}
