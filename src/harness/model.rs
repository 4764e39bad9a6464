#![allow(non_snake_case)]
//! Predicted object stiffness of the simulated grasp: the *full* quasi-static model of the hand
//! holding the object, and the *thesis* model (ideal springs glued at the contacts).
//!
//! # The full model
//! A quasi-static linearization of the rigid system — computed from the hand model and the
//! control law alone, never from the simulator's contact solver (`docs/simulation-fidelity.md`): for a small
//! displacement `x = (d, δ)` of the object about the reference point Q (in O axes), each finger
//! `i` settles to a posture θᵢ, a contact location sᵢ on the face and a contact force Fᵢ (on the
//! object, in H) satisfying, per finger (8 equations, 8 unknowns):
//! 1. **Contact geometry** (3): the fingertip sphere (centre c(θ), radius r) touches the
//!    displaced face at the displaced material point `p(s)`, with series normal compliance
//!    `k_c`: `c(θ) = p(s) + (r − (f_n − f_n0)/k_c)·n(x)`.
//! 2. **Sticking with rolling** (2): the finger material point that was in contact and the
//!    object material point that was in contact have no relative *tangential* displacement.
//!    This holonomic statement agrees with rolling without slipping to first order, which is
//!    all a stiffness needs; the contact point itself migrates (`s ≠ 0`) as the sphere rolls.
//! 3. **Finger statics under the controller** (3): `K_θ(θ_d − θ) = J_q(θ)ᵀ·F`, with `J_q` the
//!    Jacobian of the finger material point at the current contact (the geometric term
//!    ∂(Jᵀf)/∂θ of Cutkosky & Kao is therefore included exactly, not linearized away).
//!
//! The object wrench is `W = Σ (Fᵢ, (qᵢ − Q') × Fᵢ)` about the displaced reference point,
//! expressed in the displaced O axes, and `K = −∂W/∂x` by central differences of converged
//! Newton solves (per-finger 8×8 systems, Jacobians by central differences).
//!
//! # The thesis model
//! Nguyen's model (thesis §3.3.1–3.3.2, Eq. 3.30–3.35): at each contact point a spring set with
//! the fingertip's Cartesian stiffness `K_F`, glued to the object, its base fixed in space,
//! preloaded with the equilibrium force. Its `K = Ks − Kp` (sticking fingers). It ignores the
//! finger kinematics under load, rolling and contact compliance: the difference between the two
//! is what those terms buy.

use crate::hand::Finger;
use crate::screw::Wrench;
use nalgebra::{
    Isometry3, Matrix3, Point3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3, Vector6,
};

/// A finger's contact force on the object and the object's outward normal there.
pub type ForceAndNormal = (Vector3<f64>, Vector3<f64>);

/// Relative extra load within which a slip event followed by the finger's loss of contact
/// counts as the loss ([`FullModel::load_onset`]).
const UNLOADING: f64 = 0.02;

/// Errors of the quasi-static model.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// Newton did not converge for a finger at a displacement.
    #[error(
        "full model: finger {finger} did not converge at displacement {x:?} (residual {residual:e})"
    )]
    NoConvergence {
        /// Finger index.
        finger: usize,
        /// The displacement (d, δ).
        x: [f64; 6],
        /// Final residual norm.
        residual: f64,
    },
    /// No equilibrium of the loaded object was found along a load ramp.
    #[error("full model: no equilibrium under a load of {load:.4} N ({reason})")]
    NoLoadSolution {
        /// The load, N.
        load: f64,
        /// Why.
        reason: &'static str,
    },
    /// A finger Jacobian is singular at the equilibrium.
    #[error("full model: finger {finger} is at a singular posture (σ_min = {sigma:e})")]
    Singular {
        /// Finger index.
        finger: usize,
        /// Smallest singular value of J_q, m/rad.
        sigma: f64,
    },
}

/// One finger of the grasp as the model sees it.
#[derive(Debug, Clone)]
pub struct ModelFinger {
    /// The finger's kinematics.
    pub finger: Finger,
    /// Equilibrium posture, rad.
    pub theta0: Vector3<f64>,
    /// Joint stiffness of the controller, N·m/rad.
    pub K_theta: Matrix3<f64>,
    /// Controller set-point θ_d, rad.
    pub theta_d: Vector3<f64>,
    /// Outward normal of the touched face, in O.
    pub n_O: Vector3<f64>,
    /// Series normal contact stiffness, N/m (`f64::INFINITY` for rigid contact).
    pub k_contact: f64,
    /// Whether the tip sticks (friction). A frictionless tip instead carries no tangential
    /// force and slides: equations 2 become `F·tⱼ = 0`.
    pub sticking: bool,
    /// Torsional stiffness of a soft finger's contact patch about the normal, N·m/rad (0 for
    /// a hard finger): the angular spring of thesis §2.4.4 / Eq. 3.30 between the object and
    /// the distal link, passive (a three-joint finger cannot control its tip's spin).
    pub k_torsion: f64,
}

/// Per-finger equilibrium quantities derived by the model.
#[derive(Debug, Clone, Copy)]
pub struct FingerEquilibrium {
    /// Fingertip centre, in H.
    pub c_H: Vector3<f64>,
    /// Contact point (finger material point facing the face), in H.
    pub q_H: Vector3<f64>,
    /// The same point in O.
    pub p_O: Point3<f64>,
    /// Contact force on the object, N, in H.
    pub F_H: Vector3<f64>,
    /// The contact's material point on the finger, in the distal frame D (the sticking rows
    /// follow it).
    pub q_D: Point3<f64>,
    /// The distal link's orientation in H at the equilibrium (a soft contact's torsion is the
    /// spin of the object relative to it).
    pub R_HD0: UnitQuaternion<f64>,
}

/// One finger's equations linearized about the grasp's equilibrium ([`FullModel::linearize`]):
/// `R_y·δy + R_x·x = 0` for the unknowns `y = (θ, s, F)` and the object displacement `x`, and the
/// finger's wrench `δw = W_y·δy + W_x·x` (about the displaced reference, displaced O axes). The
/// joint stiffness enters only the statics rows, as `−fs·K_θ·δθ` (the set point is re-chosen to
/// keep the equilibrium force, `θ_d = θ₀ + K_θ⁻¹·Jᵀ·F₀`), so the finger's share of `K` is
/// `K_i(K_θ) = −W_x + W_y·(R_y⁰ − fs·E·K_θ·P)⁻¹·R_x` with `E`, `P` the statics rows and the joint
/// columns: exact to first order for any `K_θ`, and cheap (one 8×8 solve).
#[derive(Debug, Clone, Copy)]
pub struct FingerLinearization {
    /// `∂R/∂y` without the controller's `−fs·K_θ` block.
    Ry0: SMatrix<f64, 8, 8>,
    /// `∂R/∂x`.
    Rx: SMatrix<f64, 8, 6>,
    /// `∂w/∂y`.
    Wy: SMatrix<f64, 6, 8>,
    /// `∂w/∂x` at fixed `y`.
    Wx: nalgebra::Matrix6<f64>,
    /// Row scale of the statics equations.
    fs: f64,
}

/// The blocks of a [`FingerLinearization`] ([`FingerLinearization::blocks`]).
#[derive(Debug, Clone, Copy)]
pub struct LinearizationBlocks<'a> {
    /// `∂R/∂y` without the controller's `−fs·K_θ`: rows 0..3 the contact geometry, 3..5
    /// sticking (or, frictionless, no tangential force), 5..8 the statics `fs·(τ − JᵀF)`;
    /// columns θ (0..3), the contact's face coordinates s (3..5), the contact force F (5..8).
    pub Ry0: &'a SMatrix<f64, 8, 8>,
    /// `∂R/∂x`.
    pub Rx: &'a SMatrix<f64, 8, 6>,
    /// `∂w/∂y`: the finger's wrench on the object (about the displaced reference, displaced O
    /// axes).
    pub Wy: &'a SMatrix<f64, 6, 8>,
    /// `∂w/∂x` at fixed `y`.
    pub Wx: &'a nalgebra::Matrix6<f64>,
    /// Row scale of the statics equations.
    pub fs: f64,
}

impl FingerLinearization {
    /// The blocks of the linearized equations, for dynamic analyses that add the finger's
    /// inertia and its control law to the statics rows (`super::sampled`).
    pub fn blocks(&self) -> LinearizationBlocks<'_> {
        LinearizationBlocks {
            Ry0: &self.Ry0,
            Rx: &self.Rx,
            Wy: &self.Wy,
            Wx: &self.Wx,
            fs: self.fs,
        }
    }

    fn Ry(&self, K_theta: &Matrix3<f64>) -> SMatrix<f64, 8, 8> {
        let mut Ry = self.Ry0;
        for r in 0..3 {
            for c in 0..3 {
                Ry[(5 + r, c)] -= self.fs * K_theta[(r, c)];
            }
        }
        Ry
    }

    /// The finger's share of the object stiffness `K` (about the model's reference, O axes)
    /// under joint stiffness `K_theta`; `None` if the finger's equations are singular there.
    pub fn stiffness(&self, K_theta: &Matrix3<f64>) -> Option<nalgebra::Matrix6<f64>> {
        let lu = self.Ry(K_theta).lu();
        let dy = lu.solve(&self.Rx)?;
        Some(self.Wy * dy - self.Wx)
    }

    /// `K_i(K_θ)` and its derivatives along the joint-stiffness directions `dK`:
    /// `∂K_i = W_y·A⁻¹·(fs·E·dK·P)·A⁻¹·R_x`, `A = R_y(K_θ)`.
    pub fn stiffness_and_derivatives(
        &self,
        K_theta: &Matrix3<f64>,
        dK: &[Matrix3<f64>],
    ) -> Option<(nalgebra::Matrix6<f64>, Vec<nalgebra::Matrix6<f64>>)> {
        let A = self.Ry(K_theta);
        let dy = A.lu().solve(&self.Rx)?;
        let K = self.Wy * dy - self.Wx;
        let left = A.transpose().lu().solve(&self.Wy.transpose())?.transpose(); // W_y·A⁻¹
        let derivs = dK
            .iter()
            .map(|d| {
                // (fs·E·dK·P)·dy has rows 5..8 = fs·dK·dy[0..3, :].
                let mut m = SMatrix::<f64, 8, 6>::zeros();
                let block = d * dy.fixed_rows::<3>(0) * self.fs;
                m.fixed_rows_mut::<3>(5).copy_from(&block);
                left * m
            })
            .collect();
        Some((K, derivs))
    }
}

/// The full quasi-static model of a grasp.
#[derive(Debug, Clone)]
pub struct FullModel {
    fingers: Vec<ModelFinger>,
    eq: Vec<FingerEquilibrium>,
    /// Object pose in H at equilibrium.
    pub X_HO0: Isometry3<f64>,
    /// Reference point Q, in O.
    pub reference_O: Point3<f64>,
}

type Y = SVector<f64, 8>;

impl FullModel {
    /// Builds the model about the equilibrium (`X_HO0`, each finger's θ0); the equilibrium
    /// contact forces follow from the controller law and the finger statics.
    pub fn new(
        fingers: Vec<ModelFinger>,
        X_HO0: Isometry3<f64>,
        reference_O: Point3<f64>,
    ) -> Result<Self, ModelError> {
        let mut eq = Vec::with_capacity(fingers.len());
        for (i, f) in fingers.iter().enumerate() {
            let k = f.finger.forward(&f.theta0);
            let n_H = X_HO0.rotation * f.n_O;
            let c_H = k.tip_centre;
            let q_H = c_H - f.finger.tip_radius * n_H;
            let J = k.jacobian_point_h(&q_H);
            let sigma = J.singular_values().min();
            let tau = f.K_theta * (f.theta_d - f.theta0);
            let F_H = J
                .transpose()
                .try_inverse()
                .filter(|_| sigma > 1e-9)
                .ok_or(ModelError::Singular { finger: i, sigma })?
                * tau;
            eq.push(FingerEquilibrium {
                c_H,
                q_H,
                p_O: X_HO0.inverse() * Point3::from(q_H),
                F_H,
                q_D: k.X_H_D().inverse() * Point3::from(q_H),
                R_HD0: k.X_H_D().rotation,
            });
        }
        Ok(Self {
            fingers,
            eq,
            X_HO0,
            reference_O,
        })
    }

    /// The equilibrium quantities per finger.
    pub fn equilibrium(&self) -> &[FingerEquilibrium] {
        &self.eq
    }

    /// The fingers as the model sees them.
    pub fn fingers(&self) -> &[ModelFinger] {
        &self.fingers
    }

    /// Object pose in H after the displacement `x = (d, δ)` about Q (in O axes):
    /// `p ↦ Q + R(δ)(p − Q) + d` in O coordinates.
    pub fn displaced_pose(&self, x: &Vector6<f64>) -> Isometry3<f64> {
        displaced(&self.X_HO0, &self.reference_O, x)
    }

    fn residual(&self, i: usize, y: &Y, X: &Isometry3<f64>) -> Y {
        let f = &self.fingers[i];
        let e = &self.eq[i];
        let theta = Vector3::new(y[0], y[1], y[2]);
        let F = Vector3::new(y[5], y[6], y[7]);
        let n = X.rotation * f.n_O;
        let (t1o, t2o) = crate::contact::tangent_basis(&f.n_O);
        let (t1, t2) = (X.rotation * t1o, X.rotation * t2o);
        let k = f.finger.forward(&theta);
        let c = k.tip_centre;
        let r = f.finger.tip_radius;
        let fn0 = -e.F_H.dot(&(self.X_HO0.rotation * f.n_O));
        let fnn = -F.dot(&n);
        let comp = if f.k_contact.is_finite() {
            (fnn - fn0) / f.k_contact
        } else {
            0.0
        };
        let p = X * (e.p_O + t1o * y[3] + t2o * y[4]);
        let geo = c - p.coords - n * (r - comp);
        // Sticking: material points that were in contact keep their tangential coincidence.
        let u_f = (k.X_H_D() * e.q_D).coords - e.q_H;
        let u_o = (X * e.p_O).coords - e.q_H;
        let rel = if f.sticking {
            u_f - u_o
        } else {
            // Frictionless: no tangential force (scaled to metres like the sticking rows).
            F * (1e-3 / (1.0 + e.F_H.norm()))
        };
        // Statics at the current contact material point.
        let q = c - n * r;
        let J = k.jacobian_point_h(&q);
        // The soft contact's torsion moment on the object loads the distal link oppositely;
        // the angular Jacobian's columns are the joint axes.
        let M = self.torsion_moment_H(i, &k, X);
        let J_w = Matrix3::from_columns(&k.axes);
        let stat = f.K_theta * (f.theta_d - theta) - J.transpose() * F - J_w.transpose() * M;
        // Scale rows to comparable magnitudes: metres vs newton-metres.
        let fs = 1.0 / (1.0 + e.F_H.norm());
        Y::from_column_slice(&[
            geo.x,
            geo.y,
            geo.z,
            t1.dot(&rel),
            t2.dot(&rel),
            stat.x * fs,
            stat.y * fs,
            stat.z * fs,
        ])
    }

    fn solve_finger(
        &self,
        i: usize,
        X: &Isometry3<f64>,
        x: &Vector6<f64>,
    ) -> Result<Y, ModelError> {
        let e = &self.eq[i];
        let f = &self.fingers[i];
        let mut y = Y::zeros();
        y.fixed_rows_mut::<3>(0).copy_from(&f.theta0);
        y.fixed_rows_mut::<3>(5).copy_from(&e.F_H);
        let scale = Y::from_column_slice(&[1e-6, 1e-6, 1e-6, 1e-9, 1e-9, 1e-6, 1e-6, 1e-6]);
        let mut res = self.residual(i, &y, X);
        for _ in 0..30 {
            if res.norm() < 1e-15 {
                break;
            }
            let mut jac = SMatrix::<f64, 8, 8>::zeros();
            for j in 0..8 {
                let h = scale[j] * (1.0 + y[j].abs());
                let mut yp = y;
                let mut ym = y;
                yp[j] += h;
                ym[j] -= h;
                let col = (self.residual(i, &yp, X) - self.residual(i, &ym, X)) / (2.0 * h);
                jac.set_column(j, &col);
            }
            let step = jac.lu().solve(&(-res)).ok_or(ModelError::NoConvergence {
                finger: i,
                x: x.as_slice().try_into().unwrap_or([f64::NAN; 6]),
                residual: res.norm(),
            })?;
            y += step;
            res = self.residual(i, &y, X);
        }
        if res.norm().is_nan() || res.norm() >= 1e-12 {
            return Err(ModelError::NoConvergence {
                finger: i,
                x: x.as_slice().try_into().unwrap_or([f64::NAN; 6]),
                residual: res.norm(),
            });
        }
        Ok(y)
    }

    /// The contact wrench on the object after displacement `x`, about the displaced reference
    /// point, in the displaced O axes.
    pub fn wrench(&self, x: &Vector6<f64>) -> Result<Wrench, ModelError> {
        let X = self.displaced_pose(x);
        let Q = X * self.reference_O;
        let mut w = Wrench::zero();
        for i in 0..self.fingers.len() {
            let y = self.solve_finger(i, &X, x)?;
            w = w + self.finger_wrench_H(i, &y, &X, &Q);
        }
        let Rt = X.rotation.inverse();
        Ok(Wrench::new(Rt * w.force, Rt * w.moment))
    }

    /// Where each finger touches its face after displacement `x`, in O: a sticking contact
    /// stays at its material point, a frictionless one slides to where its finger's statics
    /// put it (the tangential unknowns `s` of the module docs).
    pub fn contact_points_O(&self, x: &Vector6<f64>) -> Result<Vec<Point3<f64>>, ModelError> {
        let X = self.displaced_pose(x);
        (0..self.fingers.len())
            .map(|i| {
                let y = self.solve_finger(i, &X, x)?;
                let (t1o, t2o) = crate::contact::tangent_basis(&self.fingers[i].n_O);
                Ok(self.eq[i].p_O + t1o * y[3] + t2o * y[4])
            })
            .collect()
    }

    /// Finger `i`'s wrench on the object for the unknowns `y = (θ, s, F)` with the object at
    /// `X`, about `Q` (in H), in H axes.
    fn finger_wrench_H(&self, i: usize, y: &Y, X: &Isometry3<f64>, Q: &Point3<f64>) -> Wrench {
        let theta = Vector3::new(y[0], y[1], y[2]);
        let F = Vector3::new(y[5], y[6], y[7]);
        let n = X.rotation * self.fingers[i].n_O;
        let k = self.fingers[i].finger.forward(&theta);
        let q = k.tip_centre - n * self.fingers[i].finger.tip_radius;
        let M = self.torsion_moment_H(i, &k, X);
        Wrench::from_force_at(F, &Point3::from(q)).about(Q) + Wrench::new(Vector3::zeros(), M)
    }

    /// A soft contact's torsion moment on the object, in H: `−k_t·φ·n` with `φ` the spin of
    /// the object relative to the distal link about the normal `n` since the equilibrium,
    /// `φ = n·(rotvec(R·R₀ᵀ) − rotvec(R_D·R_D0ᵀ))`. Zero for a hard finger.
    fn torsion_moment_H(
        &self,
        i: usize,
        k: &crate::hand::FingerKinematics,
        X: &Isometry3<f64>,
    ) -> Vector3<f64> {
        let f = &self.fingers[i];
        if f.k_torsion == 0.0 {
            return Vector3::zeros();
        }
        let n = X.rotation * f.n_O;
        let spin_O = (X.rotation * self.X_HO0.rotation.inverse()).scaled_axis();
        let spin_D = (k.X_H_D().rotation * self.eq[i].R_HD0.inverse()).scaled_axis();
        -n * (f.k_torsion * n.dot(&(spin_O - spin_D)))
    }

    /// Finger `i`'s equations linearized about the equilibrium (the implicit-function theorem on
    /// the 8 equations of the module doc), with its joint stiffness kept apart so that the
    /// finger's share of `K` can be evaluated for any `K_θ` ([`FingerLinearization`]).
    /// Jacobians by central differences of the residual and of the wrench.
    pub fn linearize(&self, i: usize) -> FingerLinearization {
        let f = &self.fingers[i];
        let e = &self.eq[i];
        let mut y0 = Y::zeros();
        y0.fixed_rows_mut::<3>(0).copy_from(&f.theta0);
        y0.fixed_rows_mut::<3>(5).copy_from(&e.F_H);
        let X0 = self.X_HO0;
        let Q0 = X0 * self.reference_O;
        let Rt0 = X0.rotation.inverse();
        let in_O = |w: Wrench| Wrench::new(Rt0 * w.force, Rt0 * w.moment).to_vector();
        let scale = Y::from_column_slice(&[1e-6, 1e-6, 1e-6, 1e-7, 1e-7, 1e-6, 1e-6, 1e-6]);
        let mut Ry = SMatrix::<f64, 8, 8>::zeros();
        let mut Wy = SMatrix::<f64, 6, 8>::zeros();
        for j in 0..8 {
            let h = scale[j] * (1.0 + y0[j].abs());
            let (mut yp, mut ym) = (y0, y0);
            yp[j] += h;
            ym[j] -= h;
            Ry.set_column(
                j,
                &((self.residual(i, &yp, &X0) - self.residual(i, &ym, &X0)) / (2.0 * h)),
            );
            let dw = in_O(self.finger_wrench_H(i, &yp, &X0, &Q0))
                - in_O(self.finger_wrench_H(i, &ym, &X0, &Q0));
            Wy.set_column(j, &(dw / (2.0 * h)));
        }
        let mut Rx = SMatrix::<f64, 8, 6>::zeros();
        let mut Wx = nalgebra::Matrix6::zeros();
        for a in 0..6 {
            let h = if a < 3 { 1e-7 } else { 1e-6 };
            let mut xp = Vector6::zeros();
            xp[a] = h;
            let (Xp, Xm) = (self.displaced_pose(&xp), self.displaced_pose(&(-xp)));
            Rx.set_column(
                a,
                &((self.residual(i, &y0, &Xp) - self.residual(i, &y0, &Xm)) / (2.0 * h)),
            );
            // The wrench in the displaced axes, about the displaced reference point.
            let w = |X: &Isometry3<f64>| {
                let w = self.finger_wrench_H(i, &y0, X, &(X * self.reference_O));
                let Rt = X.rotation.inverse();
                Wrench::new(Rt * w.force, Rt * w.moment).to_vector()
            };
            Wx.set_column(a, &((w(&Xp) - w(&Xm)) / (2.0 * h)));
        }
        // The statics rows are `fs·(K_θ(θ_d − θ) − JᵀF)` with θ_d holding the equilibrium
        // force, so `∂/∂θ` carries `−fs·K_θ`: take it out.
        let fs = 1.0 / (1.0 + e.F_H.norm());
        let mut Ry0 = Ry;
        for r in 0..3 {
            for c in 0..3 {
                Ry0[(5 + r, c)] += fs * f.K_theta[(r, c)];
            }
        }
        FingerLinearization {
            Ry0,
            Rx,
            Wy,
            Wx,
            fs,
        }
    }

    /// Per finger, after the displacement `x`: the contact force on the object and the object's
    /// outward normal at the contact, both in the displaced O axes.
    pub fn finger_forces(&self, x: &Vector6<f64>) -> Result<Vec<ForceAndNormal>, ModelError> {
        let X = self.displaced_pose(x);
        let Rt = X.rotation.inverse();
        (0..self.fingers.len())
            .map(|i| {
                let y = self.solve_finger(i, &X, x)?;
                Ok((Rt * Vector3::new(y[5], y[6], y[7]), self.fingers[i].n_O))
            })
            .collect()
    }

    /// The first finger event under a ramped load, quasi-statically and to all orders in the
    /// displacement: the object is loaded by `λ·f_O` through `c_O` (a force fixed in the
    /// object's axes, as the slip protocol pushes) on top of its weight `weight_O` (fixed in
    /// the world, given in the equilibrium's O axes, at `c_O`), and for each `λ` the
    /// displacement solves `W(x) − W(0) + E(x, λ) − E(0, 0) = 0`
    /// (Newton with `K`, the model's stiffness, as the Jacobian, continued from the previous
    /// `λ`). A finger's event is `f_n ≤ 0` (loss of contact) or, for a sticking finger,
    /// `‖f_t‖ ≥ μ f_n` (slip); it is bracketed on a grid of `steps` loads up to `max` N and
    /// bisected. `None`: no event up to `max`; an error when no equilibrium is found on the
    /// way (Newton fails, or the object moves more than `limit_m`).
    /// The thesis' Ch. 4 prediction ([`crate::slip::SlipModel`]) is the first-order version of
    /// this with Nguyen's springs.
    #[allow(clippy::too_many_arguments)]
    pub fn load_onset(
        &self,
        K: &nalgebra::Matrix6<f64>,
        f_O: &Vector3<f64>,
        c_O: &Point3<f64>,
        weight_O: &Vector3<f64>,
        mu: f64,
        max: f64,
        steps: usize,
        limit_m: f64,
    ) -> Result<Option<(f64, usize, crate::slip::EventKind)>, ModelError> {
        use crate::slip::EventKind;
        let Some(Kinv) = K.try_inverse() else {
            return Ok(None);
        };
        let zero = Vector6::zeros();
        let w0 = self.wrench(&zero)?.to_vector();
        let arm = c_O - self.reference_O;
        let ext = |x: &Vector6<f64>, lam: f64| -> Vector6<f64> {
            let Rt = UnitQuaternion::from_scaled_axis(Vector3::new(x[3], x[4], x[5])).inverse();
            let f = f_O * lam + Rt * weight_O;
            let m = arm.cross(&f);
            Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
        };
        let e0 = ext(&zero, 0.0);
        let scale = f_O.norm() * max + weight_O.norm() + 1e-9;
        // `Ok(None)`: Newton did not converge (or left the displacement limit).
        let solve = |lam: f64, x0: &Vector6<f64>| -> Result<Option<Vector6<f64>>, ModelError> {
            let mut x = *x0;
            for _ in 0..40 {
                let r = self.wrench(&x)?.to_vector() - w0 + ext(&x, lam) - e0;
                if r.norm() <= 1e-10 * scale {
                    return Ok(Some(x));
                }
                x += Kinv * r;
                if !x.iter().all(|v| v.is_finite()) || x.fixed_rows::<3>(0).norm() > limit_m {
                    return Ok(None);
                }
            }
            Ok(None)
        };
        // Smallest margin over the fingers: (margin, finger, kind); < 0 is an event.
        let margin = |x: &Vector6<f64>| -> Result<(f64, usize, EventKind), ModelError> {
            let mut best = (f64::INFINITY, 0, EventKind::Slip);
            for (i, (F, n)) in self.finger_forces(x)?.iter().enumerate() {
                let fnn = -F.dot(n);
                let ft = (F + n * fnn).norm();
                let scale_i = F.norm() + 1e-12;
                if fnn / scale_i < best.0 {
                    best = (fnn / scale_i, i, EventKind::LossOfContact);
                }
                if self.fingers[i].sticking {
                    let g = (mu * fnn - ft) / scale_i;
                    if g < best.0 {
                        best = (g, i, EventKind::Slip);
                    }
                }
            }
            Ok(best)
        };
        let mut x = zero;
        let mut lam_prev = 0.0;
        for k in 1..=steps {
            let lam = max * k as f64 / steps as f64;
            let Some(xk) = solve(lam, &x)? else {
                return Err(ModelError::NoLoadSolution {
                    load: lam,
                    reason: "Newton did not converge, or the object moved more than the limit",
                });
            };
            if margin(&xk)?.0 < 0.0 {
                // Bisect in (lam_prev, lam].
                let (mut lo, mut hi, mut x_lo) = (lam_prev, lam, x);
                for _ in 0..14 {
                    let mid = 0.5 * (lo + hi);
                    match solve(mid, &x_lo)? {
                        Some(xm) if margin(&xm)?.0 >= 0.0 => {
                            lo = mid;
                            x_lo = xm;
                        }
                        _ => hi = mid,
                    }
                }
                let xe = solve(hi, &x_lo)?.unwrap_or(xk);
                let (_, i, mut kind) = margin(&xe)?;
                // A finger unloading to zero reaches its cone's edge just before f_n = 0 (its
                // tangential force does not vanish with it): when it loses contact within 2%
                // more load, the event is the loss.
                if kind == EventKind::Slip
                    && let Some(x2) = solve(hi * (1.0 + UNLOADING), &xe)?
                {
                    let (F, n) = self.finger_forces(&x2)?[i];
                    if -F.dot(&n) <= 0.0 {
                        kind = EventKind::LossOfContact;
                    }
                }
                return Ok(Some((hi, i, kind)));
            }
            x = xk;
            lam_prev = lam;
        }
        Ok(None)
    }

    /// `K = −∂W/∂x` (6×6, blocks N/m, N/rad, N·m/m, N·m/rad) by central differences with steps
    /// `h_t` (m) and `h_r` (rad).
    pub fn stiffness(&self, h_t: f64, h_r: f64) -> Result<nalgebra::Matrix6<f64>, ModelError> {
        central_stiffness(|x| self.wrench(x), h_t, h_r)
    }

    /// Every finger's [`FullModel::linearize`], in finger order.
    pub fn linearizations(&self) -> Vec<FingerLinearization> {
        (0..self.fingers.len()).map(|i| self.linearize(i)).collect()
    }
}

/// The dynamic stiffness `K(s)` of the fingers on the object for motions `x(t) = x̂ e^{st}`
/// (s real, 1/s): each finger's equations of motion `M_f θ̈ + C_f θ̇ = K_θ(θ_d − θ) − JᵀF` add
/// `−(M_f s² + C_f s) δθ` to its statics rows exactly where the joint stiffness enters, so
/// `K_i(s)` is the finger's quasi-static share ([`FingerLinearization::stiffness`]) under the
/// joint "stiffness" `K_θ + M_f s² + C_f s`; `K(0)` is the quasi-static `K`. `fingers`: per
/// finger, its linearization and `(K_θ, M_f, C_f)` (N·m/rad, kg·m², N·m·s/rad). `None` when a
/// finger's equations are singular at this `s`.
pub fn dynamic_stiffness(
    fingers: &[(FingerLinearization, [Matrix3<f64>; 3])],
    s: f64,
) -> Option<nalgebra::Matrix6<f64>> {
    fingers
        .iter()
        .try_fold(nalgebra::Matrix6::zeros(), |K, (lin, [K_theta, M, C])| {
            Some(K + lin.stiffness(&(K_theta + M * (s * s) + C * s))?)
        })
}

/// `p ↦ Q + R(δ)(p − Q) + d` composed after `X_HO0` (displacement in O axes about Q).
pub fn displaced(X_HO0: &Isometry3<f64>, Q: &Point3<f64>, x: &Vector6<f64>) -> Isometry3<f64> {
    let d = Vector3::new(x[0], x[1], x[2]);
    let delta = Vector3::new(x[3], x[4], x[5]);
    let D = Translation3::from(Q.coords + d)
        * UnitQuaternion::from_scaled_axis(delta)
        * Translation3::from(-Q.coords);
    X_HO0 * D
}

/// Central-difference stiffness `K = −∂W/∂x` of a wrench function of the displacement.
pub fn central_stiffness<E>(
    mut w: impl FnMut(&Vector6<f64>) -> Result<Wrench, E>,
    h_t: f64,
    h_r: f64,
) -> Result<nalgebra::Matrix6<f64>, E> {
    let mut K = nalgebra::Matrix6::zeros();
    for a in 0..6 {
        let h = if a < 3 { h_t } else { h_r };
        let mut xp = Vector6::zeros();
        xp[a] = h;
        let wp = w(&xp)?.to_vector();
        let wm = w(&(-xp))?.to_vector();
        K.set_column(a, &(-(wp - wm) / (2.0 * h)));
    }
    Ok(K)
}

/// One ideal spring set of the thesis model: Cartesian stiffness `K_F` (N/m, in O axes) at a
/// point glued to the object, base fixed in space, preloaded with the force `F0` (N, on the
/// object, in O axes).
#[derive(Debug, Clone, Copy)]
pub struct GluedSpring {
    /// Contact point in O.
    pub p_O: Point3<f64>,
    /// Cartesian stiffness in O axes.
    pub K_F: Matrix3<f64>,
    /// Preload force on the object, in O axes.
    pub F0: Vector3<f64>,
}

/// The thesis model's contact wrench for displacement `x` (about the displaced reference, in the
/// displaced O axes): `Fᵢ = F0ᵢ − K_Fᵢ·(pᵢ(x) − pᵢ)` at the displaced material points — the exact
/// potential of sticking springs (thesis Eq. 3.19 with tips glued to the object).
pub fn glued_wrench(springs: &[GluedSpring], Q: &Point3<f64>, x: &Vector6<f64>) -> Wrench {
    let X = displaced(&Isometry3::identity(), Q, x);
    let Qd = X * Q;
    let mut w = Wrench::zero();
    for s in springs {
        let p = X * s.p_O;
        let F = s.F0 - s.K_F * (p - s.p_O);
        w = w + Wrench::from_force_at(F, &p).about(&Qd);
    }
    let Rt = X.rotation.inverse();
    Wrench::new(Rt * w.force, Rt * w.moment)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::screw::skew;

    #[test]
    fn glued_springs_match_ks_minus_kp_closed_form() {
        // Three springs with preloads in equilibrium; compare the numeric stiffness with
        // Ks − Kp (`docs/architecture.md`, Conventions) about Q.
        let Q = Point3::new(0.01, -0.02, 0.005);
        let pts = [
            Point3::new(0.02, 0.0, 0.0),
            Point3::new(-0.02, 0.0, 0.0),
            Point3::new(0.0, 0.02, 0.01),
        ];
        let F0 = [
            Vector3::new(-1.0, 0.2, 0.0),
            Vector3::new(1.0, 0.3, 0.0),
            Vector3::new(0.0, -0.5, 0.0),
        ];
        let Ks_f = [
            Matrix3::from_diagonal(&Vector3::new(1000.0, 800.0, 600.0)),
            Matrix3::from_diagonal(&Vector3::new(900.0, 700.0, 500.0)),
            Matrix3::new(1000.0, 100.0, 0.0, 100.0, 500.0, 50.0, 0.0, 50.0, 700.0),
        ];
        let springs: Vec<_> = (0..3)
            .map(|i| GluedSpring {
                p_O: pts[i],
                K_F: Ks_f[i],
                F0: F0[i],
            })
            .collect();
        let K =
            central_stiffness(|x| Ok::<_, ()>(glued_wrench(&springs, &Q, x)), 1e-6, 1e-6).unwrap();
        // Closed form (displaced axes, displaced reference): Ks = Σ Sᵢ K_F Sᵢᵀ with
        // Sᵢ = [I; [rᵢ]×]; the preloads add −[rᵢ]×[Fᵢ]× to the rotational block (whose symmetric
        // part is the sticking Kp term of Eq. 3.31–3.35) and −[Fᵢ]× to the force/rotation block (the
        // force seen in rotated axes).
        let mut Kexp = nalgebra::Matrix6::zeros();
        for i in 0..3 {
            let r = pts[i] - Q;
            let mut S = SMatrix::<f64, 6, 3>::zeros();
            S.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&Matrix3::identity());
            S.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&r));
            Kexp += S * Ks_f[i] * S.transpose();
            let mut rr = Kexp.fixed_view_mut::<3, 3>(3, 3);
            rr -= skew(&r) * skew(&F0[i]);
            let mut fr = Kexp.fixed_view_mut::<3, 3>(0, 3);
            fr -= skew(&F0[i]);
        }
        let err = (K - Kexp).norm() / Kexp.norm();
        assert!(
            err < 1e-8,
            "numeric vs closed form: rel err {err:e}\n{K}\n{Kexp}"
        );
    }

    fn finger_setup(radius: f64, geometric_correction: bool) -> (ModelFinger, GluedSpring) {
        let hand = crate::hand::HandModel::graspbench_hand().expect("shipped hand loads");
        let mut finger = hand.finger(0).expect("finger 0").clone();
        finger.tip_radius = radius;
        let theta0 = (finger.lower + finger.upper) * 0.5 + Vector3::new(0.05, 0.1, 0.2);
        let k = finger.forward(&theta0);
        // Face normal: pointing from the grasp centre at the fingertip.
        let n = (k.tip_centre - hand.nominal_grasp_centre).normalize();
        let q = k.tip_centre - n * radius;
        let (t1, _) = crate::contact::tangent_basis(&n);
        let F0 = -n * 1.5 + t1 * 0.3;
        let K_F = Matrix3::new(900.0, 50.0, 0.0, 50.0, 700.0, -40.0, 0.0, -40.0, 1100.0);
        let J = k.jacobian_point_h(&q);
        let p_D = (k.X_H_D().inverse() * Point3::from(q)).coords;
        let H = finger.jt_f_derivative(&theta0, &p_D, &F0);
        let K_theta = J.transpose() * K_F * J
            - if geometric_correction {
                H
            } else {
                Matrix3::zeros()
            };
        let theta_d = theta0 + K_theta.try_inverse().expect("PD") * (J.transpose() * F0);
        (
            ModelFinger {
                finger,
                theta0,
                K_theta,
                theta_d,
                n_O: n,
                k_contact: f64::INFINITY,
                sticking: true,
                k_torsion: 0.0,
            },
            GluedSpring {
                p_O: Point3::from(q),
                K_F,
                F0,
            },
        )
    }

    #[test]
    fn full_model_with_point_tip_equals_glued_springs() {
        // With a zero-radius tip (no rolling), rigid contact and the Cutkosky–Kao correction,
        // the finger realizes exactly the Cartesian spring K_F: both models must agree.
        let (mf, spring) = finger_setup(0.0, true);
        let Q = Point3::new(0.0, 0.0, 0.08);
        let model = FullModel::new(vec![mf], Isometry3::identity(), Q).expect("model");
        let F = model.equilibrium()[0].F_H;
        assert!(
            (F - spring.F0).norm() < 1e-9,
            "equilibrium force {F:?} vs {:?}",
            spring.F0
        );
        let K = model.stiffness(1e-6, 1e-5).expect("converges");
        let Kg =
            central_stiffness(|x| Ok::<_, ()>(glued_wrench(&[spring], &Q, x)), 1e-6, 1e-5).unwrap();
        let err = (K - Kg).norm() / Kg.norm();
        assert!(
            err < 1e-6,
            "full vs glued: rel err {err:e}\nfull {K}\nglued {Kg}"
        );
    }

    #[test]
    fn without_the_geometric_correction_the_models_differ() {
        let (mf, spring) = finger_setup(0.0, false);
        let Q = Point3::new(0.0, 0.0, 0.08);
        let model = FullModel::new(vec![mf], Isometry3::identity(), Q).expect("model");
        let K = model.stiffness(1e-6, 1e-5).expect("converges");
        let Kg =
            central_stiffness(|x| Ok::<_, ()>(glued_wrench(&[spring], &Q, x)), 1e-6, 1e-5).unwrap();
        let err = (K - Kg).norm() / Kg.norm();
        assert!(
            err > 1e-4,
            "the uncorrected finger should not realize K_F exactly: {err:e}"
        );
    }

    #[test]
    fn rolling_effect_vanishes_with_the_tip_radius() {
        // Rolling moves the point where the contact force acts on the finger by r·φ × n as the
        // distal link turns by φ: Check that the model's departure from the glued springs is
        // non-zero, shrinks with r and vanishes for a point tip.
        let dev = |r: f64| {
            let (mf, spring) = finger_setup(r, true);
            let Q = Point3::new(0.0, 0.0, 0.08);
            let model = FullModel::new(vec![mf], Isometry3::identity(), Q).expect("model");
            let K = model.stiffness(1e-6, 1e-5).expect("converges");
            let Kg = central_stiffness(|x| Ok::<_, ()>(glued_wrench(&[spring], &Q, x)), 1e-6, 1e-5)
                .unwrap();
            (K - Kg).norm() / Kg.norm()
        };
        let (a, b, c) = (dev(0.008), dev(0.004), dev(1e-5));
        assert!(a > 1e-4, "rolling should change the stiffness: {a:e}");
        assert!(
            a > b && b > c,
            "deviation must shrink with r: {a:e} (8 mm) {b:e} (4 mm) {c:e} (10 µm)"
        );
        assert!(
            c < 2e-5,
            "at r = 10 µm the sphere is a point: deviation {c:e}"
        );
    }

    #[test]
    fn frictionless_finger_normal_stiffness_is_the_schur_complement() {
        // A frictionless point tip with a Cartesian stiffness not aligned with the normal
        // slides until it carries no tangential force: along the normal the object sees
        // 1/(nᵀK_F⁻¹n) = k_nn − k_nt k_tt⁻¹ k_tn, not k_nn (a translation does not turn the
        // face, so the preload adds nothing).
        let (mut mf, spring) = finger_setup(0.0, true);
        let n = mf.n_O;
        // Normal preload only, as a frictionless contact requires; the set-point realizes it.
        let F0 = -n * 1.5;
        let k = mf.finger.forward(&mf.theta0);
        let q = Point3::from(k.tip_centre);
        let J = k.jacobian_point_h(&q.coords);
        let p_D = (k.X_H_D().inverse() * q).coords;
        let H = mf.finger.jt_f_derivative(&mf.theta0, &p_D, &F0);
        mf.K_theta = J.transpose() * spring.K_F * J - H;
        mf.theta_d = mf.theta0 + mf.K_theta.try_inverse().expect("PD") * (J.transpose() * F0);
        mf.sticking = false;
        let model =
            FullModel::new(vec![mf], Isometry3::identity(), Point3::origin()).expect("model");
        let K = model.stiffness(1e-6, 1e-5).expect("converges");
        let kt = K.fixed_view::<3, 3>(0, 0).into_owned();
        let got = (n.transpose() * kt * n)[0];
        let schur = 1.0 / (n.transpose() * spring.K_F.try_inverse().expect("PD") * n)[0];
        let k_nn = (n.transpose() * spring.K_F * n)[0];
        assert!(
            (got - schur).abs() < 1e-5 * schur && (k_nn - schur).abs() > 1e-3 * schur,
            "normal stiffness {got} vs Schur complement {schur} (k_nn {k_nn})"
        );
        // Nothing tangential: the translational block is the rank-one schur·n nᵀ.
        let rest = (kt - n * n.transpose() * schur).norm();
        assert!(
            rest < 1e-5 * schur,
            "tangential stiffness left: {rest:e}\n{kt}"
        );
    }
}
