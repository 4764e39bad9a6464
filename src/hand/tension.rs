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
//! Both QPs keep their Clarabel solver between ticks and only update `q` and `b`
//! (presolve off, so data updates are allowed): no setup, no allocation per tick beyond
//! Clarabel's own.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use nalgebra::{Vector3, Vector4};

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

/// A reusable tension distributor for one finger (holds two Clarabel solvers).
pub struct TensionDistributor {
    routing: TendonRouting,
    exact: DefaultSolver<f64>,
    nearest: DefaultSolver<f64>,
    /// Weight of the torque error in the saturated QP, 1/σ_max(R)² (m⁻²).
    w: f64,
    // Vec, not arrays: Clarabel's data-update trait is implemented for Vec<T> (sized);
    // allocated once here and overwritten each tick.
    b_exact: Vec<f64>,
    q: Vec<f64>,
}

impl std::fmt::Debug for TensionDistributor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TensionDistributor")
            .field("routing", &self.routing)
            .finish_non_exhaustive()
    }
}

/// Regularisation of the saturated QP towards t_pre (relative to the torque term): small, so
/// the torque error is minimised first, but non-zero so the minimiser is unique.
const NEAREST_EPS: f64 = 1e-6;

fn settings() -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        // Tensions are O(1–100) N; 1e-10 relative gaps give sub-µN accuracy.
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        ..DefaultSettings::default()
    }
}

fn solver_err(what: &'static str, e: impl std::fmt::Display) -> HandError {
    HandError::Solver {
        what,
        status: e.to_string(),
    }
}

impl TensionDistributor {
    /// Set up both QPs for a routing.
    ///
    /// # Errors
    /// [`HandError::Solver`] if Clarabel rejects the problem data.
    pub fn new(routing: &TendonRouting) -> Result<Self, HandError> {
        let R = routing.R;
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
        let exact = DefaultSolver::new(
            &P,
            &q,
            &A,
            &b_exact,
            &[ZeroConeT(3), NonnegativeConeT(8)],
            settings(),
        )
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
        let nearest = DefaultSolver::new(
            &P2,
            &q,
            &A2,
            &b_exact[3..],
            &[NonnegativeConeT(8)],
            settings(),
        )
        .map_err(|e| solver_err("saturated tension QP setup", e))?;
        Ok(Self {
            routing: routing.clone(),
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
        match self.exact.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let t = self.project(&self.exact.solution.x, "tension QP")?;
                Ok(TensionOutcome::Exact { t })
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                self.saturated(tau, t_pre)
            }
            s => Err(solver_err("tension QP", format!("{s:?}"))),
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
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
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

    /// Interior-point iterates sit inside the box up to the solver tolerance; snap them onto it
    /// (a change of at most ~1e-8 N) and reject anything larger as a numerical failure.
    fn project(&self, x: &[f64], what: &'static str) -> Result<Vector4<f64>, HandError> {
        let (lo, hi) = (self.routing.t_min, self.routing.t_max);
        let t = Vector4::from_iterator(x.iter().copied());
        let c = t.map(|v| v.clamp(lo, hi));
        let moved = (c - t).amax();
        // 1e-6 N: 100× the solver's feasibility tolerance on tensions of O(100) N.
        if !(moved <= 1e-6) {
            return Err(solver_err(what, format!("solution off the bounds by {moved:.3e} N")));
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

    /// Independent reference for the n+1 case: the equality set is the line
    /// t = t_part + s·t_int (t_int the strictly positive internal tension); the objective is a
    /// parabola in s, the bounds an interval of s.
    fn line_reference(r: &TendonRouting, tau: &Vector3<f64>, t_pre: &Vector4<f64>) -> Option<Vector4<f64>> {
        let Rt = r.R.transpose();
        let t_part = Rt.pseudo_inverse(1e-12).unwrap() * tau;
        let n = r.internal;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..4 {
            lo = lo.max((r.t_min - t_part[i]) / n[i]);
            hi = hi.min((r.t_max - t_part[i]) / n[i]);
        }
        if lo > hi {
            return None;
        }
        let s = (n.dot(&(t_pre - t_part)) / n.norm_squared()).clamp(lo, hi);
        Some(t_part + n * s)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]

        #[test]
        fn tensions_never_negative_and_torque_exact_when_feasible(
            tx in -0.8..0.8f64, ty in -1.0..1.0f64, tz in -1.0..1.0f64,
            p0 in 0.0..120.0f64, p1 in 0.0..120.0f64, p2 in 0.0..120.0f64, p3 in 0.0..120.0f64,
        ) {
            let mut d = dist();
            let r = d.routing().clone();
            let tau = Vector3::new(tx, ty, tz);
            let t_pre = Vector4::new(p0, p1, p2, p3);
            let out = d.distribute(&tau, &t_pre).unwrap();
            let t = out.tensions();
            prop_assert!(t.min() >= r.t_min && t.min() >= 0.0 && t.max() <= r.t_max, "t {t}");
            match (out, line_reference(&r, &tau, &t_pre)) {
                (TensionOutcome::Exact { t }, Some(t_ref)) => {
                    prop_assert!((r.torque(&t) - tau).norm() < 1e-7, "Rᵀt {} vs τ {tau}", r.torque(&t));
                    prop_assert!((t - t_ref).amax() < 1e-5, "QP {t} vs line reference {t_ref}");
                }
                (TensionOutcome::Saturated { achieved, requested, .. }, None) => {
                    prop_assert_eq!(requested, tau);
                    prop_assert!((achieved - tau).norm() > 0.0);
                }
                (o, reference) => prop_assert!(false, "QP {o:?} disagrees with reference {reference:?}"),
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
        let TensionOutcome::Saturated { t, achieved, requested } = out else {
            panic!("expected saturation, got {out:?}");
        };
        assert_eq!(requested, tau);
        // flexors at their limit, the torque is the largest achievable in that direction
        assert!((t[0] - r.t_max).abs() < 1e-6 && (t[1] - r.t_max).abs() < 1e-6, "{t}");
        assert!(achieved[1] > 1.0 && achieved[1] < 5.0, "{achieved}");
        assert!(t.min() >= r.t_min);
    }
}
