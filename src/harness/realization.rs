#![allow(non_snake_case)]
//! Hand-aware realization of a target object stiffness: the joint stiffness that gives the hand
//! *as built* the stiffness the synthesis promised.
//!
//! # Why
//! Nguyen's springs (thesis §3.3.1–3.3.2, Eq. 3.30–3.35) are glued at the contacts; the hand
//! realizes them through Eq. 3.14, `K_θ = Jᵀ·K_F·J` (with the Cutkosky–Kao term `−∂(Jᵀf)/∂θ`,
//! `src/hand/stiffness_map.rs`). What the object then feels also carries the rolling of the
//! fingertip spheres and the finger's kinematics under load — the full model of
//! `src/harness/model.rs`, which the simulator measures to a fraction of a percent. Measured
//! against the springs' `K`, that mapping is a few to tens of percent off.
//!
//! # What
//! [`compensate`] chooses each finger's joint stiffness `K_θ,i = K_θ,i⁰ + J_iᵀ·ΔS_i·J_i` (ΔS_i a
//! symmetric 3×3 change of the fingertip's Cartesian stiffness at the contact material point, in
//! H: a 3-joint finger realizes any such change) so that the full model's `K` is as close as it
//! can be to the target: the springs' `K` (`PerContact`) or the desired `K̃` (`ComplianceCenter`,
//! §3.3.3). The set point is re-chosen to keep the planned contact force
//! (`θ_d = θ₀ + K_θ⁻¹·Jᵀ·F₀`), so the equilibrium is unchanged and `K` is a function of the
//! `K_θ,i` alone ([`super::model::FingerLinearization`], exact to first order).
//!
//! The measure is the relative one of the eigenvalue comparisons: with `W = |K̃_t|^{-½}` (the
//! target's absolute value, eigenvalues floored at [`WEIGHT_FLOOR`]·λ_max) the residual
//! `‖W·(K̃ − K̃_t)·W‖_F` bounds every eigenvalue's relative error (Ostrowski: for a positive
//! definite target `λ_k(K) = λ_k(K_t)·(1 + ε_k)` with `|ε_k| ≤ ‖W ΔK̃ W‖₂`). [`compensate`]
//! first fits that matrix, then puts the eigenvalues first (their first-order errors are the
//! diagonal of `W ΔK̃ W` in the target's eigenbasis, with the entries between close eigenvalues,
//! [`CLUSTER_GAP`]), or for a compliance-centre target the decoupling at the centre. Least-norm
//! steps and a small regularization leave directions the object does not feel — the
//! tangential stiffness of a frictionless finger — at their planned values.
//!
//! # What cannot be compensated
//! Three fingers give 18 parameters for the 20 free entries of a spring-like `K̃` (21 less the
//! `tr K_c` identity of §3.3.3); each finger's share is a congruence `G_iᵀ·S·G_i` of its contact
//! map plus a load term, so a target outside `A + span{G_iᵀ·S·G_i}` (`A` the load terms of the
//! hand, which differ from Nguyen's `Kp` by the rolling and kinematic terms) keeps a residual.
//! On the shipped hand that residual is the rolling of the 8 mm tips: it falls with the tip
//! radius (`harness::tests::the_uncompensated_part_scales_with_the_tip_radius`), and internal
//! forces do not reach it. It is minimized and reported ([`Realized::weighted_residual`], the
//! eigenvalue errors in the report). The compensation stays within bounds
//! ([`RealizationStatus::Bounded`]): joint stiffness, the tendons, the matrix error of the thesis
//! mapping, and the target's stability.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Point3, SymmetricEigen};

use crate::stiffness::change_reference;
use crate::stiffness::compliance::inv_sqrt_spd3;
use crate::stiffness::psd_fit::sym3_basis;

use super::model::{FingerLinearization, FullModel};

/// Target eigenvalues below this fraction of the largest are weighted as if they were this
/// large: an error of 0.1% of λ_max in a direction the target does not resist counts as a
/// 100% error there.
pub const WEIGHT_FLOOR: f64 = 1e-3;
/// Gauss–Newton iterations per phase at most.
const MAX_ITERATIONS: usize = 25;
/// Two target eigenvalues closer than this (relative to the larger) form a cluster: the
/// relative error matrix's entry between them moves both at first order, so it is a condition
/// too. Farther apart, an off-diagonal error `e` moves them by about `e²/gap`.
pub const CLUSTER_GAP: f64 = 0.5;
/// The compensated joint stiffness keeps at least this fraction of the thesis mapping's
/// smallest eigenvalue.
pub const JOINT_FLOOR: f64 = 0.25;
/// A thesis mapping that is already indefinite may go this fraction of its norm further.
pub const INDEFINITE_SLACK: f64 = 0.01;
/// … and differs from it by at most this fraction of its norm.
pub const MAX_CHANGE: f64 = 1.0;
/// Levenberg–Marquardt damping of the conditions' step, relative to their largest singular
/// value: conditions the springs barely move are not chased with huge steps.
const LM_DAMPING: f64 = 1e-2;
/// Weight of the conditions against the objective in the step's merit function.
pub const CONDITION_WEIGHT: f64 = 1e3;
/// Weight of the regularization toward the thesis mapping, per unit relative change of a
/// fingertip stiffness.
const REGULARIZATION: f64 = 1e-4;
/// A step that lowers the merit by less than this fraction ends the phase.
const STATIONARY: f64 = 1e-7;
/// Relative singular-value cut of the least-squares step.
const SVD_CUT: f64 = 1e-9;

/// The result of [`compensate`].
#[derive(Debug, Clone)]
pub struct Realized {
    /// Per finger, the joint stiffness to command, N·m/rad (symmetric).
    pub K_theta: Vec<Matrix3<f64>>,
    /// The full model's `K` with them (about the model's reference, O axes).
    pub K: Matrix6<f64>,
    /// The full model's `K` with the starting (thesis) joint stiffness.
    pub K_start: Matrix6<f64>,
    /// `‖W(K̃ − K̃_t)W‖_F` after compensation (dimensionless).
    pub weighted_residual: f64,
    /// The same with the starting joint stiffness.
    pub start_weighted_residual: f64,
    /// `‖K_t^{-½}·K_c·K_r^{-½}‖_F` at the requested compliance centre (target blocks), when one
    /// was requested.
    pub coupling: Option<f64>,
    /// Gauss–Newton iterations taken.
    pub iterations: usize,
    /// Whether the compensation was applied, or why not.
    pub status: RealizationStatus,
}

/// Whether [`compensate`] applied its joint stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RealizationStatus {
    /// Not compensated (`control.realization: Nguyen`): the thesis mapping, assessed.
    ThesisMapping,
    /// The compensated joint stiffness is used.
    Compensated,
    /// The same, but a bound stopped a step: the joint stiffness ([`JOINT_FLOOR`],
    /// [`MAX_CHANGE`], the tendons' passive stiffness: the target would need a finger nearly
    /// without stiffness, a change larger than the springs themselves, or more than the tendons
    /// hold), or the matrix error, which may not exceed the thesis
    /// mapping's (the eigenvalues are not bought with the eigenvectors).
    Bounded,
}

impl RealizationStatus {
    /// For reports: `compensated`, `thesis mapping`, or why the compensation was refused.
    pub fn describe(&self) -> String {
        match self {
            Self::ThesisMapping => "thesis mapping".into(),
            Self::Compensated => "compensated".into(),
            Self::Bounded => "compensated within bounds (joint stiffness, matrix error)".into(),
        }
    }
}

/// Whether a finger's compensated joint stiffness `k` is acceptable against its start `k0`:
/// at least [`JOINT_FLOOR`] of the start's smallest eigenvalue (a finger that loses its contact
/// must still hold its posture; a start that is not positive definite may lose at most [`JOINT_FLOOR`] more, and
/// [`INDEFINITE_SLACK`] of its norm), and
/// changed by at most [`MAX_CHANGE`] of the start (Frobenius), and within the tendons' passive
/// stiffness (`hand::tendon_bound` ratio ≤ 1, or ≤ the start's when that is already above).
fn admissible(k: &Matrix3<f64>, k0: &Matrix3<f64>, passive: &Matrix3<f64>) -> bool {
    let lmin = SymmetricEigen::new(*k).eigenvalues.min();
    let lmin0 = SymmetricEigen::new(*k0).eigenvalues.min();
    // A start that is not positive definite (the thesis mapping of very soft springs under
    // load) may not get worse.
    let floor = if lmin0 > 0.0 {
        JOINT_FLOOR * lmin0
    } else {
        lmin0 * (1.0 + JOINT_FLOOR) - INDEFINITE_SLACK * k0.norm()
    };
    // The tendons bound what the joints can hold (thesis §3.4.2): `K_θ ⪯ Rᵀ·diag(k_t)·R`, or no
    // further beyond it than the thesis mapping already is.
    let ratio =
        |m: &Matrix3<f64>| crate::hand::tendon_bound(m, passive).map_or(f64::INFINITY, |b| b.ratio);
    lmin >= floor && (k - k0).norm() <= MAX_CHANGE * k0.norm() && ratio(k) <= ratio(k0).max(1.0)
}

/// The measures of a realized `K` against the target: the *objective* `W·T·sym(K − K_t)·T·W`
/// as 21 numbers (upper triangle, off-diagonal entries ×√2, so that the Euclidean norm is the
/// Frobenius norm), and the *conditions*: each eigenvalue's relative error on the compared axes
/// (the criterion of the eigenvalue comparisons), and, for a requested compliance centre, its
/// normalized coupling block `K_t^{-½}·K_c·K_r^{-½}` there (target blocks; 9 numbers).
struct Metric<'a> {
    /// `W·T` (applied on both sides).
    WT: Matrix6<f64>,
    target: Matrix6<f64>,
    spec: &'a Target<'a>,
    /// The target's eigenvectors on the axes (columns, in axis coordinates of `K̃`), scaled by
    /// `|λ|^{-½}` (floored): `E = Uᵀ·ΔK̃_axes·U` is the relative error matrix.
    U: DMatrix<f64>,
    /// The entries `(i, j)`, `i ≤ j`, of `E` that are conditions: the diagonal (each eigenvalue's
    /// first-order relative error) and the pairs of close eigenvalues ([`CLUSTER_GAP`]).
    pairs: Vec<(usize, usize)>,
    /// Whether the target is positive definite.
    target_definite: bool,
    /// The target's eigenvalues on the axes, ascending, and their denominators' floor.
    eigs: Vec<f64>,
    eig_floor: f64,
    /// `(K_t^{-½}, K_r^{-½})` of the target at the requested centre.
    center_weights: Option<(Matrix3<f64>, Matrix3<f64>)>,
}

/// What [`compensate`] aims at.
#[derive(Debug, Clone, Copy)]
pub struct Target<'a> {
    /// The target `K` (about `reference_O`, O axes).
    pub K: &'a Matrix6<f64>,
    /// Its reference point, in O.
    pub reference_O: Point3<f64>,
    /// Object size `L` for `K̃`, m.
    pub size: f64,
    /// The coordinates whose eigenvalues are compared (all six, or a planar grasp's three).
    pub axes: &'a [usize],
    /// A requested compliance centre, in O: the coupling there is matched too.
    pub center_O: Option<Point3<f64>>,
}

/// Ascending eigenvalues of `T·sym(K)·T` on `axes` (no zeroing: continuous in `K`).
fn axis_eigenvalues(K: &Matrix6<f64>, size: f64, axes: &[usize]) -> Vec<f64> {
    let sc = |i: usize| if i < 3 { 1.0 } else { 1.0 / size };
    let m = DMatrix::from_fn(axes.len(), axes.len(), |r, c| {
        let (i, j) = (axes[r], axes[c]);
        0.5 * (K[(i, j)] + K[(j, i)]) * sc(i) * sc(j)
    });
    let mut v: Vec<f64> = SymmetricEigen::new(m).eigenvalues.iter().copied().collect();
    v.sort_by(f64::total_cmp);
    v
}

impl<'a> Metric<'a> {
    fn new(spec: &'a Target<'a>) -> Self {
        let mut T = Matrix6::identity();
        for k in 3..6 {
            T[(k, k)] = 1.0 / spec.size;
        }
        let sym = (spec.K + spec.K.transpose()) * 0.5;
        let e = SymmetricEigen::new(T * sym * T);
        let lmax = e.eigenvalues.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let floor = (WEIGHT_FLOOR * lmax).max(f64::MIN_POSITIVE);
        let target_definite = e.eigenvalues.min() > 0.0;
        let w = e.eigenvalues.map(|l| 1.0 / l.abs().max(floor).sqrt());
        let W = e.eigenvectors * Matrix6::from_diagonal(&w) * e.eigenvectors.transpose();
        let (U, pairs) = relative_basis(&sym, spec.size, spec.axes);
        let eigs = axis_eigenvalues(&sym, spec.size, spec.axes);
        let eig_floor =
            (WEIGHT_FLOOR * eigs.iter().fold(0.0f64, |a, b| a.max(b.abs()))).max(f64::MIN_POSITIVE);
        let center_weights = spec.center_O.and_then(|c| {
            let kc = change_reference(&sym, &spec.reference_O, &c);
            Some((
                inv_sqrt_spd3(&kc.fixed_view::<3, 3>(0, 0).into_owned())?,
                inv_sqrt_spd3(&kc.fixed_view::<3, 3>(3, 3).into_owned())?,
            ))
        });
        Self {
            WT: W * T,
            target: sym,
            spec,
            U,
            pairs,
            target_definite,
            eigs,
            eig_floor,
            center_weights,
        }
    }

    /// `λ_min(W·K̃·W)`: the least stiffness of `K` relative to the target's, over all motions.
    fn stability(&self, K: &Matrix6<f64>) -> f64 {
        let m = self.WT * ((K + K.transpose()) * 0.5) * self.WT.transpose();
        SymmetricEigen::new(m).eigenvalues.min()
    }

    /// The objective's linear part applied to `dK`.
    fn objective_of(&self, dK: &Matrix6<f64>) -> DVector<f64> {
        let m = self.WT * ((dK + dK.transpose()) * 0.5) * self.WT.transpose();
        let mut v = DVector::zeros(21);
        let mut k = 0;
        for i in 0..6 {
            for j in i..6 {
                v[k] = if i == j {
                    m[(i, j)]
                } else {
                    m[(i, j)] * std::f64::consts::SQRT_2
                };
                k += 1;
            }
        }
        v
    }

    fn objective(&self, K: &Matrix6<f64>) -> DVector<f64> {
        self.objective_of(&(K - self.target))
    }

    /// The normalized coupling block at the requested centre, linear in `K` (9 numbers).
    fn coupling_of(&self, K: &Matrix6<f64>) -> Vec<f64> {
        match (self.spec.center_O, self.center_weights) {
            (Some(c), Some((wt, wr))) => {
                let kc = change_reference(&((K + K.transpose()) * 0.5), &self.spec.reference_O, &c);
                (wt * kc.fixed_view::<3, 3>(0, 3) * wr)
                    .iter()
                    .copied()
                    .collect()
            }
            _ => Vec::new(),
        }
    }

    /// The conditions, linear in `dK = K − K_t`: for a requested compliance centre, the
    /// normalized coupling there (a compliance-centre target is first a centre, §3.3.3: its
    /// magnitudes are fitted in the least-squares sense, as the springs were); otherwise the
    /// entries `pairs` of the relative error matrix.
    fn conditions_of(&self, dK: &Matrix6<f64>) -> DVector<f64> {
        let axes = self.spec.axes;
        let sc = |i: usize| if i < 3 { 1.0 } else { 1.0 / self.spec.size };
        let d = DMatrix::from_fn(axes.len(), axes.len(), |r, c| {
            let (i, j) = (axes[r], axes[c]);
            0.5 * (dK[(i, j)] + dK[(j, i)]) * sc(i) * sc(j)
        });
        if self.spec.center_O.is_some() {
            return DVector::from_vec(self.coupling_of(dK));
        }
        let E = self.U.transpose() * d * &self.U;
        DVector::from_vec(self.pairs.iter().map(|&(i, j)| E[(i, j)]).collect())
    }

    /// Each eigenvalue's relative error on the axes (ascending order, denominators floored at
    /// [`WEIGHT_FLOOR`]·λ_max as the weights are).
    fn eigen_errors(&self, K: &Matrix6<f64>) -> Vec<f64> {
        axis_eigenvalues(K, self.spec.size, self.spec.axes)
            .iter()
            .zip(&self.eigs)
            .map(|(m, t)| (m - t) / t.abs().max(self.eig_floor))
            .collect()
    }

    fn conditions(&self, K: &Matrix6<f64>) -> DVector<f64> {
        self.conditions_of(&(K - self.target))
    }
}

/// The target's relative basis on `axes` ([`Metric::U`]) and the condition pairs.
fn relative_basis(
    K: &Matrix6<f64>,
    size: f64,
    axes: &[usize],
) -> (DMatrix<f64>, Vec<(usize, usize)>) {
    let sc = |i: usize| if i < 3 { 1.0 } else { 1.0 / size };
    let m = DMatrix::from_fn(axes.len(), axes.len(), |r, c| {
        K[(axes[r], axes[c])] * sc(axes[r]) * sc(axes[c])
    });
    let e = SymmetricEigen::new(m);
    let lmax = e.eigenvalues.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let floor = (WEIGHT_FLOOR * lmax).max(f64::MIN_POSITIVE);
    let mag: Vec<f64> = e.eigenvalues.iter().map(|l| l.abs().max(floor)).collect();
    let mut U = e.eigenvectors.clone();
    for (j, m) in mag.iter().enumerate() {
        U.column_mut(j).scale_mut(1.0 / m.sqrt());
    }
    let n = axes.len();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i..n {
            let (a, b) = (e.eigenvalues[i], e.eigenvalues[j]);
            let gap = (a - b).abs() / mag[i].max(mag[j]);
            if i == j || gap < CLUSTER_GAP {
                pairs.push((i, j));
            }
        }
    }
    (U, pairs)
}

/// The full model's `K` and its derivatives along every finger's six parameters.
fn evaluate(
    lin: &[FingerLinearization],
    K_theta: &[Matrix3<f64>],
    dirs: &[[Matrix3<f64>; 6]],
) -> Option<(Matrix6<f64>, Vec<Matrix6<f64>>)> {
    let mut K = Matrix6::zeros();
    let mut d = Vec::with_capacity(6 * lin.len());
    for ((l, Kt), dk) in lin.iter().zip(K_theta).zip(dirs) {
        let (Ki, di) = l.stiffness_and_derivatives(Kt, dk)?;
        K += Ki;
        d.extend(di);
    }
    Some((K, d))
}

fn full_k(lin: &[FingerLinearization], K_theta: &[Matrix3<f64>]) -> Option<Matrix6<f64>> {
    lin.iter()
        .zip(K_theta)
        .try_fold(Matrix6::zeros(), |acc, (l, k)| Some(acc + l.stiffness(k)?))
}

/// The compensated joint stiffness of the grasp `model` (its fingers' `K_θ` are the start)
/// for `target`. `J[i]`: finger `i`'s contact-point Jacobian at the equilibrium (m/rad): the
/// parameters are the fingertip's Cartesian stiffness changes `ΔS_i`,
/// `K_θ,i = K_θ,i⁰ + J_iᵀ·ΔS_i·J_i`. `None` when the model's equations are singular.
///
/// Two phases. First the matrix alone: Gauss–Newton on the objective (plus a small
/// regularization toward the start, so that directions it does not see keep their values).
/// Then the conditions first (the eigenvalues' first-order errors, or the coupling at a
/// requested centre): each step solves them in the damped least-squares sense and, within the
/// directions that leave them unchanged, minimizes the objective; steps are backtracked on the
/// merit `ρ²‖conditions‖² + ‖objective‖²` (`ρ` = [`CONDITION_WEIGHT`] × (1 + the start's
/// objective), so the conditions come first however far the target is; with the true eigenvalue
/// errors), within the bounds ([`RealizationStatus::Bounded`]).
///
/// With `apply: false` nothing is changed: the result assesses the starting (thesis) mapping
/// against the target ([`RealizationStatus::ThesisMapping`]).
pub fn compensate(
    model: &FullModel,
    start: &[Matrix3<f64>],
    J: &[Matrix3<f64>],
    target: &Target<'_>,
    passive: &Matrix3<f64>,
    apply: bool,
) -> Option<Realized> {
    let n = start.len();
    let lin: Vec<FingerLinearization> = (0..n).map(|i| model.linearize(i)).collect();
    let basis = sym3_basis();
    let dirs: Vec<[Matrix3<f64>; 6]> = J
        .iter()
        .map(|Ji| basis.map(|b| Ji.transpose() * b * Ji))
        .collect();
    let metric = Metric::new(target);
    // Parameters p (cumulative ΔS coefficients on the symmetric basis) and their
    // regularization weights: `REGULARIZATION`·‖ΔS_i‖_F/‖S_i⁰‖_F, so that directions the
    // measures do not see stay where the thesis mapping put them (a unique optimum).
    let reg_w: Vec<f64> = (0..6 * n)
        .map(|k| {
            let (i, a) = (k / 6, k % 6);
            let s0 = J[i].try_inverse().map_or(1.0, |Ji| {
                (Ji.transpose() * start[i] * Ji)
                    .norm()
                    .max(f64::MIN_POSITIVE)
            });
            REGULARIZATION * if a < 3 { 1.0 } else { std::f64::consts::SQRT_2 } / s0
        })
        .collect();
    let theta_of = |p: &DVector<f64>| -> Vec<Matrix3<f64>> {
        (0..n)
            .map(|i| {
                let mut k = start[i];
                for (a, d) in dirs[i].iter().enumerate() {
                    k += d * p[6 * i + a];
                }
                (k + k.transpose()) * 0.5
            })
            .collect()
    };
    // The merit judges the eigenvalues themselves (the steps aim at their first-order errors).
    let merit = |K: &Matrix6<f64>, p: &DVector<f64>, w: f64| {
        let c: f64 = if target.center_O.is_some() {
            metric.coupling_of(K).iter().map(|e| e * e).sum::<f64>()
        } else {
            metric.eigen_errors(K).iter().map(|e| e * e).sum::<f64>()
        };
        let reg: f64 = p.iter().zip(&reg_w).map(|(v, w)| (v * w).powi(2)).sum();
        w * w * c + metric.objective(K).norm_squared() + reg
    };
    let mut p = DVector::zeros(6 * n);
    let mut K_theta: Vec<Matrix3<f64>> = start.to_vec();
    let K_start = full_k(&lin, &K_theta)?;
    // Phase 1 fits the matrix (least squares, no priority), phase 2 the conditions first; a
    // compliance-centre target starts with its centre.
    let start_objective = metric.objective(&K_start).norm();
    let priority = CONDITION_WEIGHT * (1.0 + start_objective);
    let stability_floor = if metric.target_definite {
        metric
            .stability(&K_start)
            .min(crate::stiffness::DESIRED_STABILITY_MARGIN)
    } else {
        f64::NEG_INFINITY
    };
    let mut weight = if target.center_O.is_some() {
        priority
    } else {
        0.0
    };
    let mut phase_iterations = 0;
    let mut phi = merit(&K_start, &p, weight);
    let mut iterations = 0;
    let mut bounded = false;
    while apply && phase_iterations < MAX_ITERATIONS {
        phase_iterations += 1;
        let (K, dK) = evaluate(&lin, &K_theta, &dirs)?;
        let Some(dp) = step(&metric, &K, &dK, &p, &reg_w, weight > 0.0) else {
            break;
        };
        // Backtracking: the largest step 2⁻ᵏ that lowers the merit within the bounds.
        let mut t = 1.0;
        let mut taken = false;
        for _ in 0..30 {
            let pt = &p + &dp * t;
            let trial = theta_of(&pt);
            let within = (0..n).all(|i| admissible(&trial[i], &start[i], passive));
            bounded |= !within;
            if within && let Some(Kt) = full_k(&lin, &trial) {
                let m = merit(&Kt, &pt, weight);
                // Never a worse matrix than the thesis mapping's: the eigenvalues are not bought
                // with the eigenvectors.
                // … nor a less stable one than asked (a positive definite target: at least
                // DESIRED_STABILITY_MARGIN of it in every direction, or the start's margin).
                // (A compliance-centre target puts its centre first: its matrix may change.)
                let no_worse = (target.center_O.is_some()
                    || metric.objective(&Kt).norm() <= start_objective)
                    && metric.stability(&Kt) >= stability_floor;
                bounded |= !no_worse;
                if m < phi && no_worse {
                    taken = phi - m > STATIONARY * phi;
                    K_theta = trial;
                    p = pt;
                    phi = m;
                    break;
                }
            }
            t *= 0.5;
        }
        iterations += 1;
        if !taken || phase_iterations == MAX_ITERATIONS && weight == 0.0 {
            if weight == 0.0 {
                weight = priority;
                phase_iterations = 0;
                phi = merit(&full_k(&lin, &K_theta)?, &p, weight);
                continue;
            }
            break;
        }
    }
    let K = full_k(&lin, &K_theta)?;
    let status = match (apply, bounded) {
        (false, _) => RealizationStatus::ThesisMapping,
        (true, false) => RealizationStatus::Compensated,
        (true, true) => RealizationStatus::Bounded,
    };
    Some(Realized {
        weighted_residual: metric.objective(&K).norm(),
        start_weighted_residual: metric.objective(&K_start).norm(),
        coupling: target.center_O.map(|_| {
            let c = metric.coupling_of(&K);
            c.iter().map(|v| v * v).sum::<f64>().sqrt()
        }),
        K_theta,
        K,
        K_start,
        iterations,
        status,
    })
}

/// One Gauss–Newton step `Δp` from `p`: the damped least-squares solution of the linearized
/// conditions, plus the least squares of the objective (and the regularization `reg_w ∘ p`) in
/// their null space, all in column-scaled parameters. `None` when there is nothing to do.
fn step(
    metric: &Metric<'_>,
    K: &Matrix6<f64>,
    dK: &[Matrix6<f64>],
    p: &DVector<f64>,
    reg_w: &[f64],
    prioritize: bool,
) -> Option<DVector<f64>> {
    let np = dK.len();
    let c = if prioritize {
        metric.conditions(K)
    } else {
        DVector::zeros(0)
    };
    let mut f = metric.objective(K).resize_vertically(21 + np, 0.0);
    for k in 0..np {
        f[21 + k] = reg_w[k] * p[k];
    }
    let m = c.len();
    let mut Ac = DMatrix::zeros(m, np);
    let mut Af = DMatrix::zeros(21 + np, np);
    let mut scale = vec![1.0; np];
    for (k, d) in dK.iter().enumerate() {
        let ck = if prioritize {
            metric.conditions_of(d)
        } else {
            DVector::zeros(0)
        };
        let fk = metric.objective_of(d);
        let s = (ck.norm_squared() + fk.norm_squared()).sqrt();
        scale[k] = if s > 0.0 { s } else { 1.0 };
        Ac.set_column(k, &(ck / scale[k]));
        let mut col = fk.resize_vertically(21 + np, 0.0);
        col[21 + k] = reg_w[k];
        Af.set_column(k, &(col / scale[k]));
    }
    let (z_c, N) = if m == 0 {
        (DVector::zeros(np), DMatrix::identity(np, np))
    } else {
        let svd = Ac.clone().svd(true, true);
        let smax = svd.singular_values.max();
        if smax.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        // Damped least squares: z = V·diag(σ/(σ² + μ))·Uᵀ·(−c).
        let mu = (LM_DAMPING * smax).powi(2);
        let (u, v_t) = (svd.u.as_ref()?, svd.v_t.as_ref()?);
        let filt = svd.singular_values.map(|sv| sv / (sv * sv + mu));
        let z_c = v_t.transpose() * (filt.component_mul(&(u.transpose() * (-&c))));
        (z_c, null_space(&Ac, SVD_CUT * smax))
    };
    let rf = &f + &Af * &z_c;
    let z_n = if N.ncols() > 0 {
        let AN = &Af * &N;
        let s2 = AN.svd(true, true);
        let cut2 = SVD_CUT * s2.singular_values.max().max(f64::MIN_POSITIVE);
        &N * s2.solve(&(-rf), cut2).ok()?
    } else {
        DVector::zeros(np)
    };
    let z = z_c + z_n;
    Some(DVector::from_fn(np, |k, _| z[k] / scale[k]))
}

/// An orthonormal basis of the null space of `A` (singular values ≤ `cut`): the eigenvectors
/// of `Aᵀ·A` with eigenvalues ≤ `cut²`.
fn null_space(A: &DMatrix<f64>, cut: f64) -> DMatrix<f64> {
    let p = A.ncols();
    let e = SymmetricEigen::new(A.transpose() * A);
    let cols: Vec<DVector<f64>> = (0..p)
        .filter(|&k| e.eigenvalues[k] <= cut * cut)
        .map(|k| e.eigenvectors.column(k).into_owned())
        .collect();
    if cols.is_empty() {
        DMatrix::zeros(p, 0)
    } else {
        DMatrix::from_columns(&cols)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bounds on a compensated joint stiffness: the floor on its smallest eigenvalue, the
    /// largest change, and the tendons' passive stiffness (no further beyond it than the start).
    #[test]
    fn admissible_joint_stiffness_keeps_floor_change_and_tendon_bounds() {
        let k0 = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.4, 0.3, 0.2));
        let passive = Matrix3::identity() * 1.0;
        assert!(admissible(&k0, &k0, &passive));
        // Softer than a quarter of the start's smallest eigenvalue.
        let soft = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.4, 0.3, 0.04));
        assert!(!admissible(&soft, &k0, &passive));
        // More than doubled.
        assert!(!admissible(&(k0 * 2.5), &k0, &passive));
        // Beyond the tendons (λ_max 1.2 > 1) while the start is within.
        let stiff = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.2, 0.3, 0.2));
        assert!(!admissible(&stiff, &k0, &passive));
        // A start already beyond the tendons may stay there, not go further.
        let weak = Matrix3::identity() * 0.3;
        assert!(admissible(&(k0 * 0.95), &k0, &weak));
        assert!(!admissible(&(k0 * 1.5), &k0, &weak));
        // An indefinite start may lose a little more, not much.
        let k0i = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.4, 0.3, -0.01));
        let worse = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.4, 0.3, -0.012));
        let much = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.4, 0.3, -0.05));
        assert!(admissible(&worse, &k0i, &passive));
        assert!(!admissible(&much, &k0i, &passive));
    }
}
