//! Tendon tension distribution, once per servo tick (thesis §3.4.2: the Stanford/JPL hand's
//! inner loop controls tendon tensions).
//!
//! Given a joint torque τ and the previous tick's tensions t_pre, solve the Clarabel QP
//!
//! `min ½‖t − t_pre‖²  s.t.  Rᵀt = τ,  t_min ≤ t ≤ t_max`
//!
//! (the smallest change of tension that delivers τ with every tendon taut and within its
//! motor limit; sign convention of [`super::tendons`]). If τ is outside the achievable set the
//! QP is infeasible: that is an answer ([`TensionOutcome::Saturated`]) carrying the tensions
//! of the nearest achievable torque, from a second QP
//! `min ½‖Rᵀt − τ‖²/σ² + ½ε‖t − t_pre‖²  s.t.  t_min ≤ t ≤ t_max`.
//! Never negative tensions: the result is always inside `[t_min, t_max]`, t_min ≥ 0.
//!
//! # Methods ([`TensionMethod`])
//! - [`TensionMethod::Line`] (default): for the n+1 routing (R is 4×3 of rank 3) the equality
//!   set `{t : Rᵀt = τ}` is exactly the line `t_p + s·t_int`, with `t_p = R(RᵀR)⁻¹τ` and
//!   `t_int > 0` the internal tension ([`TendonRouting::internal`]). The bounds cut it to an
//!   interval `[s_lo, s_hi]` (empty ⇔ τ unachievable) and the objective is a parabola in s, so
//!   the QP's minimiser is `s* = clamp(t_intᵀ(t_pre − t_p)/‖t_int‖², s_lo, s_hi)` — the exact
//!   optimum in O(1), no iteration. (≈ 0.1 µs vs ≈ 35 µs for Clarabel on this machine; the
//!   servo tick budget is 50 µs for three fingers.)
//! - [`TensionMethod::Clarabel`]: the same QP solved by Clarabel (the reference the tests
//!   cross-check the line method against).
//!
//! The saturated QP is always solved by Clarabel. Both Clarabel QPs keep their solver between
//! ticks and only update `q` and `b` (presolve off, so data updates are allowed:
//! `solver::Settings::TENSION`, and the reuse rule of `crate::solver`).

use crate::solver::{Problem, Settings, Status};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, ZeroConeT};
use nalgebra::{Matrix4x3, Vector3, Vector4};

use super::tendons::TendonRouting;
use super::{HandError, check_finite3};

/// The result of one tension distribution (an answer, never an error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TensionOutcome {
    /// τ is achievable: `Rᵀt = τ` with all tensions within bounds.
    Exact {
        /// Tensions, N.
        t: Vector4<f64>,
    },
    /// τ is not achievable within `[t_min, t_max]`: the tensions of the nearest achievable
    /// torque (least squares in torque, scaled by R's largest singular value).
    Saturated {
        /// Tensions, N (within bounds).
        t: Vector4<f64>,
        /// The torque these tensions deliver, `Rᵀt`, N·m.
        achieved: Vector3<f64>,
        /// The torque requested, N·m.
        requested: Vector3<f64>,
    },
}

impl TensionOutcome {
    /// The tensions, N.
    pub fn tensions(&self) -> Vector4<f64> {
        match self {
            Self::Exact { t } | Self::Saturated { t, .. } => *t,
        }
    }

    /// Whether the request was saturated.
    pub fn is_saturated(&self) -> bool {
        matches!(self, Self::Saturated { .. })
    }
}

/// How the feasible tension QP is solved (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TensionMethod {
    /// Exact closed form on the line `t_p + s·t_int` (n+1 routings).
    #[default]
    Line,
    /// Clarabel interior-point QP.
    Clarabel,
}

/// A reusable tension distributor for one finger (holds two Clarabel solvers).
pub struct TensionDistributor {
    routing: TendonRouting,
    method: TensionMethod,
    /// `R(RᵀR)⁻¹` (4×3): maps τ to the minimum-norm tensions with Rᵀt = τ.
    R_pinv_T: Matrix4x3<f64>,
    exact: DefaultSolver<f64>,
    nearest: DefaultSolver<f64>,
    /// Weight of the torque error in the saturated QP, 1/σ_max(R)² (m⁻²).
    w: f64,
    // Vec, not arrays: Clarabel's data-update trait is implemented for Vec<T> (sized);
    // allocated once here and overwritten each tick.
    b_exact: Vec<f64>,
    q: Vec<f64>,
}

/// A distributor set up afresh for the same routing and method. Every call overwrites the
/// solvers' `q` and `b` (their `P` and `A` never change, nor the equilibration Clarabel sets
/// up from them), and Clarabel does not warm-start, so a clone distributes bit-identically to
/// the original (`harness::run`'s fork test covers it).
impl Clone for TensionDistributor {
    fn clone(&self) -> Self {
        Self::with_method(&self.routing, self.method)
            .expect("the routing set up this distributor, so it sets up another")
    }
}

impl std::fmt::Debug for TensionDistributor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TensionDistributor")
            .field("routing", &self.routing)
            .field("method", &self.method)
            .finish_non_exhaustive()
    }
}

/// Regularisation of the saturated QP towards t_pre (relative to the torque term): small, so
/// the torque error is minimised first, but non-zero so the minimiser is unique.
const NEAREST_EPS: f64 = 1e-6;

fn solver_err(what: &'static str, e: impl std::fmt::Display) -> HandError {
    HandError::Solver {
        what,
        status: e.to_string(),
    }
}

impl TensionDistributor {
    /// Set up a distributor with the default method ([`TensionMethod::Line`]).
    ///
    /// # Errors
    /// [`HandError::Solver`] if Clarabel rejects the problem data.
    pub fn new(routing: &TendonRouting) -> Result<Self, HandError> {
        Self::with_method(routing, TensionMethod::default())
    }

    /// Set up a distributor with a given method for the feasible QP.
    ///
    /// # Errors
    /// [`HandError::Solver`] if Clarabel rejects the problem data; [`HandError::TendonRank`]
    /// if RᵀR is not invertible (impossible for a validated routing).
    pub fn with_method(routing: &TendonRouting, method: TensionMethod) -> Result<Self, HandError> {
        let R = routing.R;
        let RtR_inv = (R.transpose() * R)
            .try_inverse()
            .ok_or(HandError::TendonRank { rank: 2, joints: 3 })?;
        let R_pinv_T = R * RtR_inv;
        // Exact QP: x = t; A = [Rᵀ; I; −I], cones: zero(3), nonneg(8).
        let P = CscMatrix::identity(4);
        let mut rows: Vec<[f64; 4]> = Vec::with_capacity(11);
        for j in 0..3 {
            rows.push([R[(0, j)], R[(1, j)], R[(2, j)], R[(3, j)]]);
        }
        for s in [1.0, -1.0] {
            for i in 0..4 {
                let mut r = [0.0; 4];
                r[i] = s;
                rows.push(r);
            }
        }
        let A = CscMatrix::from(&rows);
        let mut b_exact = vec![0.0; 11];
        for i in 0..4 {
            b_exact[3 + i] = routing.t_max;
            b_exact[7 + i] = -routing.t_min;
        }
        let q = vec![0.0; 4];
        let exact = Problem {
            p: &P,
            q: &q,
            a: &A,
            b: &b_exact,
            cones: &[ZeroConeT(3), NonnegativeConeT(8)],
        }
        .setup(&Settings::TENSION)
        .map_err(|e| solver_err("tension QP setup", e))?;
        // Nearest QP: P = w·R·Rᵀ + ε·I (upper triangle), A = [I; −I].
        let smax = R.singular_values().max();
        let w = 1.0 / (smax * smax);
        let RRt = R * R.transpose() * w;
        let mut pr: Vec<[f64; 4]> = Vec::with_capacity(4);
        for i in 0..4 {
            let mut r = [0.0; 4];
            for (j, v) in r.iter_mut().enumerate().skip(i) {
                *v = RRt[(i, j)] + if i == j { NEAREST_EPS } else { 0.0 };
            }
            pr.push(r);
        }
        let P2 = CscMatrix::from(&pr);
        let A2 = CscMatrix::from(&rows[3..]);
        let nearest = Problem {
            p: &P2,
            q: &q,
            a: &A2,
            b: &b_exact[3..],
            cones: &[NonnegativeConeT(8)],
        }
        .setup(&Settings::TENSION)
        .map_err(|e| solver_err("saturated tension QP setup", e))?;
        Ok(Self {
            routing: routing.clone(),
            method,
            R_pinv_T,
            exact,
            nearest,
            w,
            b_exact,
            q,
        })
    }

    /// The routing this distributor was built for.
    pub fn routing(&self) -> &TendonRouting {
        &self.routing
    }

    /// Distribute a joint torque `tau` (N·m) over the tendons, staying closest to `t_pre` (N).
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for non-finite input; [`HandError::Solver`] if Clarabel
    /// fails numerically (not for an unachievable torque — that is
    /// [`TensionOutcome::Saturated`]).
    pub fn distribute(
        &mut self,
        tau: &Vector3<f64>,
        t_pre: &Vector4<f64>,
    ) -> Result<TensionOutcome, HandError> {
        check_finite3("tau", tau)?;
        if !t_pre.iter().all(|v| v.is_finite()) {
            return Err(HandError::InvalidInput {
                field: "t_pre",
                reason: format!("not finite: {t_pre:?}"),
            });
        }
        if self.method == TensionMethod::Line {
            return match self.line(tau, t_pre) {
                Some(t) => Ok(TensionOutcome::Exact { t }),
                None => self.saturated(tau, t_pre),
            };
        }
        for i in 0..4 {
            self.q[i] = -t_pre[i];
        }
        self.b_exact[..3].copy_from_slice(tau.as_slice());
        self.exact
            .update_q(&self.q)
            .map_err(|e| solver_err("tension QP update", e))?;
        self.exact
            .update_b(&self.b_exact)
            .map_err(|e| solver_err("tension QP update", e))?;
        self.exact.solve();
        match Status::from(self.exact.solution.status) {
            Status::Solved => {
                let t = self.project(&self.exact.solution.x, "tension QP")?;
                Ok(TensionOutcome::Exact { t })
            }
            Status::Infeasible => self.saturated(tau, t_pre),
            Status::Failed(s) => Err(solver_err("tension QP", format!("{s:?}"))),
        }
    }

    fn saturated(
        &mut self,
        tau: &Vector3<f64>,
        t_pre: &Vector4<f64>,
    ) -> Result<TensionOutcome, HandError> {
        // q = −w·R·τ − ε·t_pre
        let Rtau = self.routing.R * tau;
        for i in 0..4 {
            self.q[i] = -self.w * Rtau[i] - NEAREST_EPS * t_pre[i];
        }
        self.nearest
            .update_q(&self.q)
            .map_err(|e| solver_err("saturated tension QP update", e))?;
        self.nearest.solve();
        match self.nearest.solution.status {
            status if Status::from(status) == Status::Solved => {
                let t = self.project(&self.nearest.solution.x, "saturated tension QP")?;
                Ok(TensionOutcome::Saturated {
                    t,
                    achieved: self.routing.torque(&t),
                    requested: *tau,
                })
            }
            s => Err(solver_err("saturated tension QP", format!("{s:?}"))),
        }
    }

    /// The closed form on the line `t_p + s·t_int` (module docs); `None` if τ is unachievable.
    fn line(&self, tau: &Vector3<f64>, t_pre: &Vector4<f64>) -> Option<Vector4<f64>> {
        let r = &self.routing;
        let n = &r.internal;
        let t_p = self.R_pinv_T * tau;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..4 {
            lo = lo.max((r.t_min - t_p[i]) / n[i]);
            hi = hi.min((r.t_max - t_p[i]) / n[i]);
        }
        // An empty interval by more than rounding (1e-12 N of tension per unit of t_int,
        // max entry 1) means τ is outside the achievable set.
        if lo > hi + 1e-12 * r.t_max {
            return None;
        }
        let s_star = n.dot(&(t_pre - t_p)) / n.norm_squared();
        let s = if lo > hi {
            0.5 * (lo + hi)
        } else {
            s_star.clamp(lo, hi)
        };
        // Rounding can leave a bound violated by ~1e-15 N: snap (never below t_min ≥ 0).
        Some((t_p + n * s).map(|v| v.clamp(r.t_min, r.t_max)))
    }

    /// Interior-point iterates sit inside the box up to the solver tolerance; snap them onto it
    /// (a change of at most ~1e-8 N) and reject anything larger as a numerical failure.
    fn project(&self, x: &[f64], what: &'static str) -> Result<Vector4<f64>, HandError> {
        let (lo, hi) = (self.routing.t_min, self.routing.t_max);
        let t = Vector4::from_iterator(x.iter().copied());
        let c = t.map(|v| v.clamp(lo, hi));
        let moved = (c - t).amax();
        // 1e-6 N: 100× the solver's feasibility tolerance on tensions of O(100) N.
        if moved.is_nan() || moved > 1e-6 {
            return Err(solver_err(
                what,
                format!("solution off the bounds by {moved:.3e} N"),
            ));
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::super::model::GRASPBENCH_HAND_TENDONS;
    use super::*;
    use proptest::prelude::*;

    fn dist() -> TensionDistributor {
        TensionDistributor::new(&TendonRouting::from_ron(GRASPBENCH_HAND_TENDONS).unwrap()).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]

        /// Never negative, within bounds, Rᵀt = τ when achievable; the closed-form line method
        /// and Clarabel agree on the optimum and on feasibility.
        #[test]
        fn tensions_never_negative_and_methods_agree(
            tx in -1.0..1.0f64, ty in -2.0..2.0f64, tz in -2.0..2.0f64,
            p0 in 0.0..120.0f64, p1 in 0.0..120.0f64, p2 in 0.0..120.0f64, p3 in 0.0..120.0f64,
        ) {
            let r = TendonRouting::from_ron(GRASPBENCH_HAND_TENDONS).unwrap();
            let mut line = TensionDistributor::with_method(&r, TensionMethod::Line).unwrap();
            let mut qp = TensionDistributor::with_method(&r, TensionMethod::Clarabel).unwrap();
            let tau = Vector3::new(tx, ty, tz);
            let t_pre = Vector4::new(p0, p1, p2, p3);
            let a = line.distribute(&tau, &t_pre).unwrap();
            let b = qp.distribute(&tau, &t_pre).unwrap();
            for out in [a, b] {
                let t = out.tensions();
                prop_assert!(t.min() >= r.t_min && t.min() >= 0.0 && t.max() <= r.t_max, "t {t}");
                if let TensionOutcome::Exact { t } = out {
                    prop_assert!((r.torque(&t) - tau).norm() < 1e-7, "Rᵀt {} vs τ {tau}", r.torque(&t));
                }
            }
            match (a, b) {
                (TensionOutcome::Exact { t: ta }, TensionOutcome::Exact { t: tb }) => {
                    prop_assert!((ta - tb).amax() < 1e-5, "line {ta} vs Clarabel {tb}");
                }
                (TensionOutcome::Saturated { t: ta, achieved, requested }, TensionOutcome::Saturated { t: tb, .. }) => {
                    prop_assert_eq!(requested, tau);
                    prop_assert!((achieved - tau).norm() > 0.0);
                    prop_assert!((ta - tb).amax() < 1e-5);
                }
                (a, b) => prop_assert!(false, "line {a:?} and Clarabel {b:?} disagree on feasibility"),
            }
        }
    }

    #[test]
    fn unachievable_torque_is_reported_saturated_not_clipped_silently() {
        let mut d = dist();
        let r = d.routing().clone();
        // 5 N·m on the proximal flexion needs ≈ 5/0.008/2 ≈ 300 N per flexor > t_max = 100 N.
        let tau = Vector3::new(0.0, 5.0, 0.0);
        let out = d.distribute(&tau, &Vector4::repeat(10.0)).unwrap();
        let TensionOutcome::Saturated {
            t,
            achieved,
            requested,
        } = out
        else {
            panic!("expected saturation, got {out:?}");
        };
        assert_eq!(requested, tau);
        // flexors at their limit, the torque is the largest achievable in that direction
        assert!(
            (t[0] - r.t_max).abs() < 1e-6 && (t[1] - r.t_max).abs() < 1e-6,
            "{t}"
        );
        assert!(achieved[1] > 1.0 && achieved[1] < 5.0, "{achieved}");
        assert!(t.min() >= r.t_min);
    }
}
