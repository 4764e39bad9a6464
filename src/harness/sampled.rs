#![allow(non_snake_case)]
//! The sampled stiffness loop (thesis §3.4.2: "high stiffness requires faster servo rates"):
//! the grasp linearized about its equilibrium as a continuous plant — object, fingers,
//! contacts, series-elastic tendons and dampers — under the controller's zero-order hold, and
//! the spectral radius of the closed loop over one servo period.
//!
//! # The plant between servo ticks
//! The controller (`hand::controller`) sets, at tick k, the motor positions that realize
//! `τ_k = K_θ(θ_s − θ_k)` through tendons of stiffness k_t, and holds them. Between ticks the
//! tendons stretch with the joints, `t(t) = t_k − diag(k_t)·R·(θ(t) − θ_k)`, so the joints
//! feel `τ(t) = v_k − K_P·θ(t)` with `K_P = Rᵀ·diag(k_t)·R` (`TendonRouting::passive_stiffness`)
//! and the held input `v_k = K_P·θ_k + τ_k = (K_P − K_θ)·θ_k + const`. The dampers act at the
//! physics rate (continuous here); there is no delay (the tick uses the state of its own step).
//!
//! # The linearized DAE and its reduction
//! Unknowns `z = (x, y₁ … y_m)`: the object's displacement x about Q (6) and per finger
//! `y = (θ, s, F)` (8, [`FingerLinearization`]). Equations, in deviations from the
//! equilibrium:
//! - the contact rows of every finger, `R_y⁰[0..5]·y + R_x[0..5]·x = 0` (algebraic);
//! - the finger statics become dynamics: `fs·(M_f θ̈ + D θ̇) = fs·(v − K_P θ) + R_y⁰[5..8]·y
//!   + R_x[5..8]·x` (the quasi-static rows with `τ = v − K_P θ − M_f θ̈ − D θ̇`);
//! - the object, `M_Q ẍ = Σ (W_y·y + W_x·x)` (spatial inertia about Q).
//!
//! The contact rows are solved by their null space `z = N·ξ`; the directions of ξ that move
//! neither the object nor a joint are the contact forces that act as multipliers of rigid
//! contacts (sticking tangential forces, and normal forces for rigid contacts), and are removed
//! by projecting the dynamic rows on the left null space of their columns. What remains is
//! `M̄ ξ̈ + C̄ ξ̇ = Ā ξ + B̄ v`, in state space `Ẋ = A X + B v`, `θ = C X`.
//!
//! # The sampled loop
//! Over a servo period T the zero-order hold gives `X_{k+1} = Φ X_k + Γ v_k` with `Φ = e^{AT}`,
//! `Γ = ∫₀ᵀ e^{Aτ} dτ B` (one matrix exponential of the augmented `[[A, B], [0, 0]]`), and the
//! closed loop `X_{k+1} = (Φ + Γ·(K_P − K_θ)·C) X_k`. It is stable iff its spectral radius is
//! below 1. As T → 0 it is the continuous loop, whose static stiffness is the full model's K
//! (test). For a slow servo the plant settles within a period and the loop is the iteration
//! `θ_{k+1} ≈ K_P⁻¹(K_P − K_θ)θ_k`: stable while K_θ < 2 K_P, whatever the rate.

use super::model::FingerLinearization;
use nalgebra::{DMatrix, Matrix3, Matrix6};

/// What one finger brings to the sampled loop.
#[derive(Debug, Clone, Copy)]
pub struct SampledFinger<'a> {
    /// Its equations linearized about the equilibrium.
    pub lin: &'a FingerLinearization,
    /// Joint stiffness of the controller, N·m/rad.
    pub K_theta: Matrix3<f64>,
    /// The tendons' passive joint stiffness `Rᵀ diag(k_t) R`, N·m/rad.
    pub K_passive: Matrix3<f64>,
    /// The finger's joint-space mass matrix, kg·m².
    pub M: Matrix3<f64>,
    /// The joint damping, N·m·s/rad.
    pub D: Matrix3<f64>,
}

/// The continuous plant of the sampled loop in state space.
#[derive(Debug, Clone)]
pub struct SampledPlant {
    /// `Ẋ = A X + B v`.
    pub A: DMatrix<f64>,
    /// Input matrix: the held joint torques v of every finger (3 per finger).
    pub B: DMatrix<f64>,
    /// Joint angles of every finger from the state.
    pub C_theta: DMatrix<f64>,
    /// The object's displacement x from the state.
    pub C_x: DMatrix<f64>,
    /// External wrench on the object (about Q, O axes) into the state derivative.
    pub B_w: DMatrix<f64>,
    /// The tendons' passive stiffness of every finger, block-diagonal (3m × 3m).
    pub K_passive: DMatrix<f64>,
}

/// A null-space basis (columns) of `m`: singular values below `rel` × the largest.
fn null_space(m: &DMatrix<f64>, rel: f64) -> DMatrix<f64> {
    if m.nrows() == 0 {
        return DMatrix::identity(m.ncols(), m.ncols());
    }
    range_of_rows(m, rel).1
}

/// Orthonormal bases of the row space of `m` and of its complement, the null space, by SVD
/// (singular values above and below `rel` × the largest). `m` is padded to square so that the
/// SVD's V spans all of ℝᶜ.
fn range_of_rows(m: &DMatrix<f64>, rel: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let c = m.ncols();
    let mut sq = DMatrix::zeros(m.nrows().max(c), c);
    sq.view_mut((0, 0), m.shape()).copy_from(m);
    let svd = sq.svd(false, true);
    let vt = svd.v_t.expect("v_t was asked for");
    let smax = svd.singular_values.max();
    let (mut keep, mut drop) = (Vec::new(), Vec::new());
    for k in 0..c {
        if svd.singular_values[k] > rel * smax.max(f64::MIN_POSITIVE) {
            keep.push(k);
        } else {
            drop.push(k);
        }
    }
    let pick = |ks: &[usize]| DMatrix::from_fn(c, ks.len(), |i, j| vt[(ks[j], i)]);
    (pick(&keep), pick(&drop))
}

/// Relative singular-value threshold of the reductions.
const RANK_REL: f64 = 1e-10;

impl SampledPlant {
    /// Builds the plant of the grasp: `M_Q` the object's spatial inertia about the model's
    /// reference point (O axes). `None` when the reduced mass matrix is singular.
    pub fn new(fingers: &[SampledFinger<'_>], M_Q: &Matrix6<f64>) -> Option<SampledPlant> {
        let m = fingers.len();
        let n = 6 + 8 * m;
        let nd = 6 + 3 * m;
        // Contact rows G z = 0; dynamic rows  Md z̈ + Cd ż = Ad z + Bd v (+ Ew w).
        let mut G = DMatrix::zeros(5 * m, n);
        let mut Md = DMatrix::zeros(nd, n);
        let mut Cd = DMatrix::zeros(nd, n);
        let mut Ad = DMatrix::zeros(nd, n);
        let mut Bd = DMatrix::zeros(nd, 3 * m);
        let mut Ew = DMatrix::zeros(nd, 6);
        let mut Kp = DMatrix::zeros(3 * m, 3 * m);
        Md.view_mut((0, 0), (6, 6)).copy_from(M_Q);
        for k in 0..6 {
            Ew[(k, k)] = 1.0;
        }
        for (i, f) in fingers.iter().enumerate() {
            let b = f.lin.blocks();
            let yc = 6 + 8 * i; // this finger's y columns
            let rd = 6 + 3 * i; // its statics rows
            G.view_mut((5 * i, yc), (5, 8))
                .copy_from(&b.Ry0.fixed_rows::<5>(0));
            G.view_mut((5 * i, 0), (5, 6))
                .copy_from(&b.Rx.fixed_rows::<5>(0));
            // Statics: fs·M θ̈ + fs·D θ̇ = fs·v − fs·K_P θ + R_y⁰[5..8] y + R_x[5..8] x.
            Md.view_mut((rd, yc), (3, 3)).copy_from(&(f.M * b.fs));
            Cd.view_mut((rd, yc), (3, 3)).copy_from(&(f.D * b.fs));
            let mut ry = b.Ry0.fixed_rows::<3>(5).into_owned();
            for r in 0..3 {
                for c in 0..3 {
                    ry[(r, c)] -= b.fs * f.K_passive[(r, c)];
                }
            }
            Ad.view_mut((rd, yc), (3, 8)).copy_from(&ry);
            Ad.view_mut((rd, 0), (3, 6))
                .copy_from(&b.Rx.fixed_rows::<3>(5));
            Bd.view_mut((rd, 3 * i), (3, 3))
                .copy_from(&(Matrix3::identity() * b.fs));
            // Object: M_Q ẍ = Σ (W_y y + W_x x) + w.
            let mut obj = Ad.view_mut((0, yc), (6, 8));
            obj += b.Wy;
            let mut objx = Ad.view_mut((0, 0), (6, 6));
            objx += b.Wx;
            Kp.view_mut((3 * i, 3 * i), (3, 3)).copy_from(&f.K_passive);
        }
        let N = null_space(&G, RANK_REL);
        // The moving coordinates (x and every θ) of each null-space direction.
        let mut S = DMatrix::zeros(nd, n);
        for k in 0..6 {
            S[(k, k)] = 1.0;
        }
        for i in 0..m {
            for k in 0..3 {
                S[(6 + 3 * i + k, 6 + 8 * i + k)] = 1.0;
            }
        }
        let T = &S * &N;
        let (Vd, Vf) = range_of_rows(&T, RANK_REL);
        let Nd = &N * &Vd;
        let Af = &Ad * (&N * &Vf);
        // Left null space of the multipliers' columns.
        let L = null_space(&Af.transpose(), RANK_REL).transpose();
        let Mbar = &L * (&Md * &Nd);
        let Cbar = &L * (&Cd * &Nd);
        let Abar = &L * (&Ad * &Nd);
        let Bbar = &L * &Bd;
        let Wbar = &L * &Ew;
        let d = Nd.ncols();
        if Mbar.nrows() != d {
            return None;
        }
        let Minv = Mbar.try_inverse()?;
        let mut A = DMatrix::zeros(2 * d, 2 * d);
        A.view_mut((0, d), (d, d))
            .copy_from(&DMatrix::identity(d, d));
        A.view_mut((d, 0), (d, d)).copy_from(&(&Minv * Abar));
        A.view_mut((d, d), (d, d)).copy_from(&(-(&Minv * Cbar)));
        let mut B = DMatrix::zeros(2 * d, 3 * m);
        B.view_mut((d, 0), (d, 3 * m)).copy_from(&(&Minv * Bbar));
        let mut B_w = DMatrix::zeros(2 * d, 6);
        B_w.view_mut((d, 0), (d, 6)).copy_from(&(&Minv * Wbar));
        let mut C_theta = DMatrix::zeros(3 * m, 2 * d);
        let SNd = &S * &Nd;
        C_theta
            .view_mut((0, 0), (3 * m, d))
            .copy_from(&SNd.rows(6, 3 * m));
        let mut C_x = DMatrix::zeros(6, 2 * d);
        C_x.view_mut((0, 0), (6, d)).copy_from(&SNd.rows(0, 6));
        Some(SampledPlant {
            A,
            B,
            C_theta,
            C_x,
            B_w,
            K_passive: Kp,
        })
    }

    /// The sampled loop's gain on the joint angles, `K_P − K_θ` block-diagonal, for the joint
    /// stiffnesses `K_theta` (one per finger).
    pub fn gain(&self, K_theta: &[Matrix3<f64>]) -> DMatrix<f64> {
        let mut g = self.K_passive.clone();
        for (i, k) in K_theta.iter().enumerate() {
            let mut b = g.view_mut((3 * i, 3 * i), (3, 3));
            b -= k;
        }
        g
    }

    /// The continuous closed loop (the servo infinitely fast): `A + B·(K_P − K_θ)·C`.
    pub fn continuous_loop(&self, K_theta: &[Matrix3<f64>]) -> DMatrix<f64> {
        &self.A + &self.B * self.gain(K_theta) * &self.C_theta
    }

    /// The zero-order-hold discretization over `T` s: `(Φ, Γ)`.
    pub fn discretize(&self, T: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let (ns, ni) = (self.A.nrows(), self.B.ncols());
        let mut aug = DMatrix::zeros(ns + ni, ns + ni);
        aug.view_mut((0, 0), (ns, ns)).copy_from(&(&self.A * T));
        aug.view_mut((0, ns), (ns, ni)).copy_from(&(&self.B * T));
        let e = aug.exp();
        (
            e.view((0, 0), (ns, ns)).into_owned(),
            e.view((0, ns), (ns, ni)).into_owned(),
        )
    }

    /// The spectral radius of the sampled closed loop over a servo period `T` s.
    pub fn spectral_radius(&self, K_theta: &[Matrix3<f64>], T: f64) -> f64 {
        let (Phi, Gamma) = self.discretize(T);
        let cl = Phi + Gamma * self.gain(K_theta) * &self.C_theta;
        // A loop whose eigenvalues cannot be computed is not shown stable.
        crate::numeric::eigenvalues(&cl).map_or(f64::INFINITY, |ev| {
            ev.iter().map(|z| z.norm()).fold(0.0, f64::max)
        })
    }
}

/// Largest factor on the joint stiffness the limit search tries.
const MAX_FACTOR: f64 = 1e3;

/// The sampled loop of a planned grasp: the plant at the planned equilibrium with rigid
/// contacts (as the realization's model: the simulator's contact compliance is not known
/// before it runs), every finger's planned joint stiffness and damping, the tendons' passive
/// stiffness and the finger's mass matrix at the touch posture.
pub fn planned(
    hand: &crate::hand::HandModel,
    plan: &super::setup::PlannedGrasp,
    X_HO: &nalgebra::Isometry3<f64>,
    sticking: bool,
    M_Q: &Matrix6<f64>,
) -> Option<PlannedLoop> {
    use super::model::FullModel;
    let model_fingers = plan
        .fingers
        .iter()
        .map(|pf| pf.model_finger(hand, f64::INFINITY, sticking))
        .collect();
    let model = FullModel::new(model_fingers, *X_HO, plan.reference_O).ok()?;
    of_model(&model, hand, plan, M_Q)
}

/// The sampled loop about the equilibrium of `model` (e.g. the settled grasp's, with the
/// simulator's contact stiffness), with the plan's joint stiffness and damping.
pub fn of_model(
    model: &super::model::FullModel,
    hand: &crate::hand::HandModel,
    plan: &super::setup::PlannedGrasp,
    M_Q: &Matrix6<f64>,
) -> Option<PlannedLoop> {
    let lins = model.linearizations();
    let K_passive = hand.tendons.passive_stiffness_all();
    let fingers: Vec<SampledFinger<'_>> = lins
        .iter()
        .zip(&plan.fingers)
        .map(|(lin, pf)| SampledFinger {
            lin,
            K_theta: pf.K_theta,
            K_passive,
            M: pf.mass,
            D: pf.damping,
        })
        .collect();
    let plant = SampledPlant::new(&fingers, M_Q)?;
    Some(PlannedLoop {
        plant,
        K_theta: plan.fingers.iter().map(|pf| pf.K_theta).collect(),
        damping: plan.fingers.iter().map(|pf| pf.damping).collect(),
    })
}

/// The sampled loop of a planned grasp ([`planned`]).
#[derive(Debug, Clone)]
pub struct PlannedLoop {
    /// The plant.
    pub plant: SampledPlant,
    /// Every finger's planned joint stiffness, N·m/rad.
    pub K_theta: Vec<Matrix3<f64>>,
    /// Every finger's planned damping, N·m·s/rad.
    pub damping: Vec<Matrix3<f64>>,
}

impl SampledPlant {
    /// The plant with every finger's damping replaced (its dampers enter `A`'s velocity
    /// block). `D_old`, `D_new`: per finger.
    fn with_damping(&self, D_old: &[Matrix3<f64>], D_new: &[Matrix3<f64>]) -> SampledPlant {
        // A's velocity block is −M̄⁻¹C̄ with C̄ linear in the dampers: rebuilt through B, which
        // carries M̄⁻¹·L·(fs·I) per finger, and C_θ, which reads θ from ξ: the damper's
        // torque −D θ̇ enters exactly as an input v = −D θ̇ would.
        let d = self.A.nrows() / 2;
        let mut A = self.A.clone();
        let C = self.C_theta.columns(0, d).into_owned();
        for (i, (Do, Dn)) in D_old.iter().zip(D_new).enumerate() {
            let dD = Dn - Do;
            let Bi = self.B.columns(3 * i, 3).into_owned();
            let Ci = C.rows(3 * i, 3).into_owned();
            let delta = -(&Bi * DMatrix::from_fn(3, 3, |r, c| dD[(r, c)]) * &Ci);
            let mut v = A.view_mut((0, d), (2 * d, d));
            v += delta;
        }
        SampledPlant { A, ..self.clone() }
    }
}

/// How the damping follows a factor `s` on the joint stiffness in [`limit`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Damping {
    /// Modal damping of the scaled stiffness: `√s·D` (what a scenario with a scaled
    /// stiffness gets).
    Modal,
    /// Unchanged (the servo-limit protocol's switch).
    Fixed,
}

/// The servo analysis of a grasp at a servo period `T`: the spectral radius with the planned
/// joint stiffness `K`, and the factor `s` on every finger's joint stiffness (the damping as
/// `damping` says) at which the radius crosses 1: the first crossing above 1 for a stable loop,
/// the largest stable factor below 1 for an unstable one (`None`: no crossing within
/// [1/`MAX_FACTOR`, `MAX_FACTOR`]).
pub fn limit(
    plant: &SampledPlant,
    K: &[Matrix3<f64>],
    D: &[Matrix3<f64>],
    T: f64,
    damping: Damping,
) -> (f64, Option<f64>) {
    let rho = |s: f64| {
        let Ks: Vec<Matrix3<f64>> = K.iter().map(|k| k * s).collect();
        match damping {
            Damping::Modal => {
                let Ds: Vec<Matrix3<f64>> = D.iter().map(|d| d * s.sqrt()).collect();
                plant.with_damping(D, &Ds).spectral_radius(&Ks, T)
            }
            Damping::Fixed => plant.spectral_radius(&Ks, T),
        }
    };
    let rho1 = rho(1.0);
    let stable = |s: f64| rho(s) < 1.0;
    let step: f64 = if rho1 < 1.0 { 1.25 } else { 0.8 };
    let (mut inside, mut s) = (1.0, 1.0);
    let found = loop {
        let next = s * step;
        if !(1.0 / MAX_FACTOR..=MAX_FACTOR).contains(&next) {
            break None;
        }
        if stable(next) != (rho1 < 1.0) {
            break Some(next);
        }
        (inside, s) = (next, next);
    };
    let Some(mut outside) = found else {
        return (rho1, None);
    };
    // Bisect in log between the last factor on the side of s = 1 and the first beyond.
    for _ in 0..40 {
        let mid = (inside * outside).sqrt();
        if stable(mid) == (rho1 < 1.0) {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    (rho1, Some((inside * outside).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_joint(m: f64, c: f64, k_p: f64) -> SampledPlant {
        SampledPlant {
            A: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -k_p / m, -c / m]),
            B: DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / m]),
            C_theta: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            C_x: DMatrix::zeros(0, 2),
            B_w: DMatrix::zeros(2, 0),
            K_passive: DMatrix::from_element(1, 1, k_p),
        }
    }

    fn radius(p: &SampledPlant, gain: f64, T: f64) -> f64 {
        let (Phi, Gamma) = p.discretize(T);
        let cl = Phi + Gamma * DMatrix::from_element(1, 1, gain) * &p.C_theta;
        cl.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// `m θ̈ = v`, `v_k = −g θ_k`: `Φ_cl = [[1 − gT²/2m, T], [−gT/m, 1]]`, whose determinant
    /// `1 + gT²/2m` exceeds 1: position feedback through a hold never stabilizes an undamped
    /// mass, and the radius of the complex pair is `√det`.
    #[test]
    fn zoh_of_a_double_integrator_matches_its_closed_form() {
        let (m, g) = (2.0, 10.0);
        let p = one_joint(m, 0.0, 0.0);
        for T in [0.01, 0.1, 0.5] {
            let (Phi, Gamma) = p.discretize(T);
            let cl = Phi + Gamma * DMatrix::from_element(1, 1, -g) * &p.C_theta;
            let want =
                DMatrix::from_row_slice(2, 2, &[1.0 - g * T * T / (2.0 * m), T, -g * T / m, 1.0]);
            assert!((&cl - &want).norm() < 1e-12, "{cl} vs {want}");
            let det = 1.0 + g * T * T / (2.0 * m);
            let rho = radius(&p, -g, T);
            assert!(
                (rho - det.sqrt()).abs() < 1e-12,
                "T {T}: ρ = {rho}, √det = {}",
                det.sqrt()
            );
        }
    }

    /// A slow servo on a damped joint with tendon stiffness k_P: the joint settles within a
    /// period, so `θ_{k+1} → (1 − k_θ/k_P)·θ_k`: stable iff `k_θ < 2 k_P`, whatever else.
    #[test]
    fn a_slow_servo_is_stable_below_twice_the_tendon_stiffness() {
        let (m, k_p): (f64, f64) = (1e-3, 10.0);
        let c = 2.0 * (k_p * m).sqrt(); // critically damped on the tendons: τ = 10 ms
        let p = one_joint(m, c, k_p);
        let T = 1.0; // 100 time constants
        for (k_theta, stable) in [
            (0.5, true),
            (1.9 * k_p, true),
            (2.1 * k_p, false),
            (5.0, true),
        ] {
            let rho = radius(&p, k_p - k_theta, T);
            let slow = (1.0 - k_theta / k_p).abs();
            assert!(
                (rho - slow).abs() < 1e-6,
                "k_θ {k_theta}: ρ = {rho}, slow limit {slow}"
            );
            assert_eq!(rho < 1.0, stable, "k_θ {k_theta}: ρ = {rho}");
        }
        // A fast servo is the continuous loop: stable far above 2 k_P.
        assert!(radius(&p, k_p - 5.0 * k_p, 1e-4) < 1.0);
    }
}
