//! The simulated side of one grasp: execute it, build the full model at the settled
//! equilibrium, then run the scenario's protocols in a fixed order (stiffness, stability
//! releases, disturbances, the slip ramp, the largest-return search) on one timeline.
//!
//! A protocol that may leave the fingers slipped (a release the object did not return from,
//! the slip ramp) marks the grasp dirty; the next protocol then starts from a fresh execution
//! of the same plan. The simulation is deterministic, so a fresh grasp settles in the same
//! state as the first.

#![allow(non_snake_case)]

use super::growth::fit_growth;
use super::model::{FingerLinearization, FullModel, ModelFinger, dynamic_stiffness};
use super::sampled;
use super::{MAX_OBSERVE_S, RunError, RunOptions, SETTLE_PERIODS, SimResult, run, setup};
use crate::contact::ContactModel;
use crate::hand::HandModel;
use crate::report::{
    AfterSlipReport, BOUNDED_PEAK_RATIO, DisturbanceReport, GROWTH_FIT_RATIO, GrowthReport,
    InsertionReport, InsertionSampleReport, InsertionTrialReport, ServoLimitReport,
    ServoTrialReport, SlipReport, StabilityAxis, StabilityLimit, StabilityReport,
    TURNED_AWAY_PEAK_RATIO,
};
use crate::scenario::{
    DisturbanceProtocol, Scenario, ServoProtocol, SlipProtocol, StabilityProtocol,
};
use crate::sim::{ObjectSpec, Sim, SimConfig};
use crate::stiffness::modes::{Mode, excited_unstable, is_neutral, modes, neutral_part};
use nalgebra::{DVector, Isometry3, Matrix3, Matrix6, Vector3, Vector6};

/// The watchdog's budget is this many times the scenario's bound on a grasp's simulated time
/// ([`Scenario::simulated_seconds`], itself about five times what the shipped scenarios take).
pub(super) const WATCHDOG_FACTOR: f64 = 2.0;

/// The watchdog's physics-step budget for one grasp of `scn` (all its executions on one
/// timeline): [`WATCHDOG_FACTOR`] × [`Scenario::simulated_seconds`] / dt, plus 1000 steps.
pub(super) fn step_budget(scn: &Scenario) -> u64 {
    let steps = WATCHDOG_FACTOR * scn.simulated_seconds() / scn.sim.dt;
    // Validation caps the bound at MAX_RUN_STEPS, so the cast does not saturate.
    (steps.ceil() as u64).saturating_add(1000)
}

/// Executes `plan` and runs the scenario's protocols on it, within the watchdog's
/// [`step_budget`]. Steps in errors and observations count from the first execution (one
/// timeline across fresh grasps).
pub(super) fn simulate(
    scn: &Scenario,
    opts: &RunOptions,
    object: &setup::Object,
    hand: &HandModel,
    plan: setup::PlannedGrasp,
    axes: &[usize],
    obs: &mut dyn run::Observer,
) -> Result<SimResult, RunError> {
    let budget = step_budget(scn);
    simulate_within(scn, opts, object, hand, plan, axes, obs, budget)
}

/// [`simulate`] with the watchdog's budget given: the run fails with
/// [`RunError::Execution`] (step, phase, budget) at the step that would exceed `budget`
/// physics steps on the timeline; the observer has seen every step before it.
#[allow(clippy::too_many_arguments)]
pub(super) fn simulate_within(
    scn: &Scenario,
    opts: &RunOptions,
    object: &setup::Object,
    hand: &HandModel,
    plan: setup::PlannedGrasp,
    axes: &[usize],
    obs: &mut dyn run::Observer,
    budget: u64,
) -> Result<SimResult, RunError> {
    let mut timeline = run::Continued::new(obs);
    let bench = Grasping {
        scn,
        opts,
        object,
        hand,
        plan: &plan,
        cfg: sim_config(scn),
        ospec: run::object_spec(object, scn.mass, scn.X_WH * scn.X_HO),
        budget,
    };
    simulate_on(&bench, axes, &mut timeline).map_err(|e| match e {
        RunError::Execution { step, reason } => RunError::Execution {
            step: timeline.offset() + step,
            reason,
        },
        e => e,
    })
}

/// The simulator's settings for a scenario.
pub fn sim_config(scn: &Scenario) -> SimConfig {
    let softness = crate::sim::ContactSoftness {
        natural_frequency: scn.sim.contact_hz,
        damping_ratio: 1.0,
    };
    SimConfig {
        dt: scn.sim.dt,
        substeps: scn.sim.substeps,
        pgs_iterations: scn.sim.pgs_iterations,
        gravity_W: scn.sim.gravity,
        friction: scn.contact.mu(),
        contact_softness: softness,
        collide: crate::sim::CollisionFilter {
            palm: true,
            finger_links: scn.sim.finger_links_collide,
        },
        static_contact_softness: softness,
        ..Default::default()
    }
}

/// What every execution of one planned grasp shares.
struct Grasping<'a> {
    scn: &'a Scenario,
    opts: &'a RunOptions,
    object: &'a setup::Object,
    hand: &'a HandModel,
    plan: &'a setup::PlannedGrasp,
    cfg: SimConfig,
    ospec: ObjectSpec,
    /// The watchdog's budget of physics steps for the whole timeline.
    budget: u64,
}

impl<'a> Grasping<'a> {
    /// A fresh execution of the plan, closed and settled. `after`: the simulator of the
    /// execution this one replaces (its steps continue the timeline).
    fn execute(
        &self,
        obs: &mut run::Continued<'_>,
        after: Option<&Sim>,
    ) -> Result<run::Execution<'a>, RunError> {
        if let Some(sim) = after {
            obs.advance(sim);
        }
        let mut ex = run::Execution::new(
            self.cfg.clone(),
            self.hand,
            self.plan.clone(),
            self.scn.X_WH,
            self.ospec.clone(),
            self.scn.control.servo_rate_hz,
            self.object.size,
        )?;
        if self.scn.planar {
            // Planar grasps (thesis Ch. 2–3) move in their plane: the object on a
            // frictionless table, its out-of-plane motion locked.
            ex.sim
                .set_object_planar(&nalgebra::Vector3::z())
                .map_err(RunError::Sim)?;
        }
        ex.set_step_budget(self.budget.saturating_sub(obs.offset()), self.budget);
        ex.grasp(self.opts.quick, !self.scn.hold_in_fixture, obs)?;
        Ok(ex)
    }

    /// `base`, or long enough for SETTLE_PERIODS periods of the grasp's slowest mode (capped at
    /// MAX_OBSERVE_S), whichever is longer; shortened first with `--quick`.
    fn observe_window(&self, base: f64, slowest: Option<f64>) -> f64 {
        let base = if self.opts.quick {
            base.min(0.15)
        } else {
            base
        };
        slowest.map_or(base, |t| base.max((SETTLE_PERIODS * t).min(MAX_OBSERVE_S)))
    }
}

/// The grasp under test: its current execution, and whether a protocol may have left the
/// fingers slipped.
struct Session<'a> {
    g: &'a Grasping<'a>,
    ex: run::Execution<'a>,
    dirty: bool,
}

impl Session<'_> {
    /// Starts over from a fresh grasp when the last protocol may have left the fingers
    /// slipped; says whether it did.
    fn fresh_if_dirty(&mut self, obs: &mut run::Continued<'_>) -> Result<bool, RunError> {
        if !self.dirty {
            return Ok(false);
        }
        self.ex = self.g.execute(obs, Some(&self.ex.sim))?;
        self.dirty = false;
        Ok(true)
    }
}

/// The full model about the settled grasp, its stiffness `K_full` and the settled pose X_HO.
struct Settled {
    full: FullModel,
    K_full: Matrix6<f64>,
    X_HO_eq: Isometry3<f64>,
    /// The time constant of the slowest mode of the fingers on the held object, s
    /// ([`hold_time_constant`]).
    hold_tau: Option<f64>,
}

/// A stiffness ramp settles for at least this many time constants of the slowest mode of the
/// fingers on the held object ([`hold_time_constant`]), so that the mode's share of the
/// ramp's response has decayed to e⁻¹⁰ ≈ 5e-5 before the wrench is averaged.
const SETTLE_TIME_CONSTANTS: f64 = 10.0;

/// The time constant of the slowest mode of the fingers on the held (kinematic) object, s;
/// `None` when no finger can move (or a mode does not decay).
///
/// A sticking fingertip locks its finger (three joints, three constraints), which then moves
/// only as fast as its contact compliance lets it. A frictionless fingertip leaves its finger
/// free to slide and roll along the face: after each displacement of the object the finger
/// relaxes to its new equilibrium along the face at the rate of its controller (joint
/// stiffness and modal damping), which is slow against the contact. Per frictionless finger,
/// the linearized `M θ̈ + D θ̇ + K θ = 0` about the settled posture, with
/// `K = K_θ + k_c·J_cᵀn nᵀJ_c − f_n·∂(J_cᵀn)/∂θ` (the controller, the series contact
/// compliance, and the contact force `f_n·n` on the finger through the tip-sphere centre,
/// Jacobian `J_c`); the slowest decay rate of its eigenvalues gives the time constant.
pub(super) fn hold_time_constant(
    full: &FullModel,
    plan: &setup::PlannedGrasp,
    X_HO: &Isometry3<f64>,
) -> Option<f64> {
    use nalgebra::{Matrix3, Matrix6};
    let mut tau: Option<f64> = None;
    for ((f, e), pf) in full
        .fingers()
        .iter()
        .zip(full.equilibrium())
        .zip(&plan.fingers)
    {
        if f.sticking || !f.k_contact.is_finite() {
            continue;
        }
        let n = X_HO.rotation * f.n_O;
        let fn0 = -e.F_H.dot(&n);
        let jc_n = |th: &Vector3<f64>| {
            let k = f.finger.forward(th);
            k.jacobian_point_h(&k.tip_centre).transpose() * n
        };
        let k0 = f.finger.forward(&f.theta0);
        let Jn = (k0.jacobian_point_h(&k0.tip_centre).transpose() * n).transpose();
        let h = 1e-6;
        let G = Matrix3::from_fn(|r, c| {
            let mut tp = f.theta0;
            let mut tm = f.theta0;
            tp[c] += h;
            tm[c] -= h;
            (jc_n(&tp)[r] - jc_n(&tm)[r]) / (2.0 * h)
        });
        let K = f.K_theta + Jn.transpose() * Jn * f.k_contact - G * fn0;
        let M_inv = f.finger.mass_matrix(&f.theta0).try_inverse()?;
        let mut A = Matrix6::zeros();
        A.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        A.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-M_inv * K));
        A.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-M_inv * pf.damping));
        let rate = crate::numeric::eigenvalues(&A)?
            .iter()
            .map(|s| -s.re)
            .fold(f64::INFINITY, f64::min);
        if !(rate.is_finite() && rate > 0.0) {
            return None;
        }
        tau = Some(tau.map_or(1.0 / rate, |t| t.max(1.0 / rate)));
    }
    tau
}

fn simulate_on(
    g: &Grasping<'_>,
    axes: &[usize],
    obs: &mut run::Continued<'_>,
) -> Result<SimResult, RunError> {
    let (scn, object) = (g.scn, g.object);
    let ex = g.execute(obs, None)?;
    let settled = full_model(g, &ex)?;
    let K_full = settled.K_full;
    // A released object needs time to settle: at least SETTLE_PERIODS periods of its slowest
    // mode on the grasp (rigid object on K_full; the fingers' own inertia is left out), capped.
    let slowest = super::slowest_period(&K_full, object, scn.mass, &g.plan.reference_O, axes);
    let free = FreeMotion::new(g, &settled, axes);
    let mut s = Session {
        g,
        ex,
        dirty: false,
    };
    let StiffnessMeasurement {
        K_measured,
        hysteresis,
        amplitudes,
    } = stiffness_protocol(&mut s, axes, settled.hold_tau, obs)?;
    let mut stability = match &scn.protocols.stability {
        Some(st) => Some(stability_protocol(&mut s, st, &free, slowest, obs)?),
        None => None,
    };
    let disturbance = match &scn.protocols.disturbance {
        Some(d) => disturbance_protocol(&mut s, d, &K_full, slowest, obs)?,
        None => Vec::new(),
    };
    let mut slip = Vec::new();
    if let Some(sl) = &scn.protocols.slip {
        slip.push(slip_protocol(&mut s, sl, &free, &settled, obs)?);
    }
    // The largest-return search runs last; each axis whose predecessor (or the slip protocol)
    // may have left the fingers slipped starts from a fresh grasp.
    if let (Some(st), Some(rep)) = (&scn.protocols.stability, stability.as_mut()) {
        stability_limits(&mut s, st, &free, &settled, rep, slowest, obs)?;
    }
    if let Some(rep) = stability.as_mut() {
        rep.regrasps = obs.restarts();
    }
    // Last: every trial spends its grasp.
    let servo_limit = match &scn.protocols.servo {
        Some(p) => Some(servo_protocol(&mut s, p, &settled, obs)?),
        None => None,
    };
    let insertion = match &scn.protocols.insertion {
        Some(p) => Some(insertion_protocol(&mut s, p, &K_full, obs)?),
        None => None,
    };
    Ok(SimResult {
        K_measured,
        amplitudes,
        hysteresis,
        K_full,
        steps: obs.steps(&s.ex.sim),
        stability,
        slip,
        disturbance,
        servo_limit,
        insertion,
    })
}

/// The full model's lateral compliance at the peg's tip along the insertion's lateral error
/// (m/N; the translational block of `K⁻¹` about the tip: the peg free to turn), and the peg's
/// half-width along it (its support from the tip), for Whitney's chamfer crossing. The error's
/// direction is the hole's x, as `insertion::run_trial` lines the hole up.
fn tip_compliance(
    g: &Grasping<'_>,
    p: &crate::scenario::InsertionProtocol,
    K_full: &nalgebra::Matrix6<f64>,
) -> (Option<f64>, f64) {
    let a = p.axis_O.into_inner();
    let across = p.across_O();
    let u = (across - a * across.dot(&a)).normalize();
    let half_width = g
        .object
        .poly
        .vertices()
        .iter()
        .map(|v| u.dot(&(v - p.tip_O.coords)))
        .fold(f64::NEG_INFINITY, f64::max);
    let c = super::insertion::lateral_compliance(K_full, &g.plan.reference_O, &p.tip_O, &u);
    (c, half_width)
}

/// Whitney's two-point contact for a trial (from the full model's compliance about the tip,
/// turned into the hole's axes at the trial's start) against the depth it was measured at.
#[allow(non_snake_case)]
fn two_point_report(
    g: &Grasping<'_>,
    p: &crate::scenario::InsertionProtocol,
    t: &super::insertion::InsertionTrial,
    half_width: f64,
    K_full: &nalgebra::Matrix6<f64>,
) -> Option<crate::report::TwoPointReport> {
    let C_O = super::insertion::compliance_about(K_full, &g.plan.reference_O, &p.tip_O)?;
    let R = (t.X_WF0.rotation.inverse() * t.X_WO0.rotation).to_rotation_matrix();
    let mut T = nalgebra::Matrix6::zeros();
    T.fixed_view_mut::<3, 3>(0, 0).copy_from(R.matrix());
    T.fixed_view_mut::<3, 3>(3, 3).copy_from(R.matrix());
    let C_F = T * C_O * T.transpose();
    let tip_F = t.X_WF0.inverse() * (t.X_WO0 * p.tip_O);
    let a_F = R * p.axis_O;
    let x = super::insertion::two_point_contact(p, half_width, &tip_F, &a_F, &C_F);
    let dz = p.chamfer_depth();
    let forces = |l: f64| {
        x.and_then(|x| super::insertion::two_point_forces(p, half_width, &tip_F, &a_F, &C_F, &x, l))
    };
    // The jam limit passed within the hole, in 0.1 mm steps from two-point contact.
    let jam = x.and_then(|x| {
        (0..)
            .map(|k| x.depth + 1e-4 * f64::from(k))
            .take_while(|&l| l <= p.depth)
            .find(|&l| forces(l).is_some_and(|f| f.insertion_force > p.max_force))
    });
    let last = t.samples.iter().rfind(|s| s.two_point);
    let at = last.and_then(|s| forces(s.depth).map(|f| (s, f)));
    Some(crate::report::TwoPointReport {
        predicted_depth_m: x.map(|x| x.depth),
        predicted_tilt_rad: x.map(|x| x.tilt),
        predicted_wall_force_n: x.map(|x| x.wall_force),
        predicted_pinned: x.map(|x| {
            match x.pinned {
                super::insertion::OnePoint::Tip => "tip",
                super::insertion::OnePoint::Edge => "edge",
            }
            .to_string()
        }),
        wedging_predicted: x.is_some_and(|x| x.wedging),
        measured_depth_m: t.two_point_depth,
        rel_err: x
            .zip(t.two_point_depth)
            .and_then(|(x, m)| (x.depth > dz).then(|| (m - dz) / (x.depth - dz) - 1.0)),
        predicted_jam_depth_m: jam,
        at_depth_m: at.map(|(s, _)| s.depth),
        predicted_insertion_force_n: at.map(|(_, f)| f.insertion_force),
        measured_insertion_force_n: at.map(|(s, _)| s.insertion_force),
    })
}

/// Whitney's chamfer crossing against a trial's last sample within the chamfer's depth.
fn chamfer_report(
    setup: &crate::scenario::InsertionProtocol,
    t: &super::insertion::InsertionTrial,
    half_width: f64,
    c_lat: Option<f64>,
) -> Option<crate::report::ChamferReport> {
    let c = c_lat?;
    let x = super::insertion::chamfer_crossing(setup, half_width, c, t.errors.lateral);
    let dz = setup.chamfer_depth();
    let at = t
        .samples
        .iter()
        .rfind(|s| s.depth <= dz && s.faces_touched > 0);
    let predicted = |s: &super::insertion::InsertionSample| {
        let d0 = x.contact_depth?;
        let frac = ((s.depth - d0) / (dz - d0)).clamp(0.0, 1.0);
        Some((x.insertion_force * frac, x.lateral_force * frac))
    };
    let pred = at.and_then(predicted);
    Some(crate::report::ChamferReport {
        lateral_stiffness_n_per_m: 1.0 / c,
        contact_depth_m: x.contact_depth,
        lands_on_top: x.lands_on_top,
        at_depth_m: at.map(|s| s.depth),
        predicted_insertion_force_n: pred.map(|p| p.0),
        measured_insertion_force_n: at.map(|s| s.insertion_force),
        predicted_lateral_force_n: pred.map(|p| p.1),
        measured_lateral_force_n: at.map(|s| s.lateral_force),
        rel_err: pred
            .zip(at)
            .and_then(|(p, s)| (p.0 > 0.0).then(|| s.insertion_force / p.0 - 1.0)),
        slip_m: at.map(|s| s.slip),
    })
}

/// The insertion protocol (thesis Fig. 3.7; [`super::insertion`]): one trial per pair of the
/// errors' grid, each from the same settled grasp on a fork of its own (all cores).
fn insertion_protocol(
    s: &mut Session<'_>,
    p: &crate::scenario::InsertionProtocol,
    K_full: &nalgebra::Matrix6<f64>,
    obs: &mut run::Continued<'_>,
) -> Result<InsertionReport, RunError> {
    use super::insertion::{InsertionErrors, run_trial, trial_label};
    let g = s.g;
    let (c_lat, half_width) = tip_compliance(g, p, K_full);
    let grid: Vec<InsertionErrors> = p
        .lateral_errors
        .iter()
        .flat_map(|&lateral| {
            p.angular_errors
                .iter()
                .map(move |&angular| InsertionErrors { lateral, angular })
        })
        .collect();
    s.fresh_if_dirty(obs)?;
    // Every trial spends its grasp.
    s.dirty = true;
    let runs = s.ex.fork_each(&grid, obs, |ex, &e, obs| {
        let label = format!("{} {}", g.plan.label, trial_label(e));
        run_trial(ex, p, e, &label, obs)
    })?;
    let mut trials = Vec::new();
    for (e, t) in grid.iter().zip(runs) {
        let (lateral, angular) = (e.lateral, e.angular);
        let chamfer = (angular == 0.0)
            .then(|| chamfer_report(p, &t, half_width, c_lat))
            .flatten();
        let two_point = two_point_report(g, p, &t, half_width, K_full);
        trials.push(InsertionTrialReport {
            lateral_error_m: lateral,
            angular_error_rad: angular,
            outcome: t.outcome.name().into(),
            reason: t.reason,
            time_s: t.time_s,
            peak_force_n: t.peak_force,
            peak_lateral_force_n: t.peak_lateral_force,
            depth_m: t.depth,
            samples: t
                .samples
                .iter()
                .map(|x| InsertionSampleReport {
                    t_s: x.t,
                    depth_m: x.depth,
                    insertion_force_n: x.insertion_force,
                    lateral_force_n: x.lateral_force,
                    moment_n_m: x.moment,
                    tilt_rad: x.tilt,
                    slip_m: x.slip,
                    sliding_m: x.sliding,
                    faces_touched: x.faces_touched,
                })
                .collect(),
            chamfer,
            two_point,
        });
    }
    Ok(InsertionReport {
        hole_side_m: p.hole_side,
        depth_m: p.depth,
        chamfer_width_m: p.chamfer_width,
        chamfer_angle_rad: p.chamfer_angle,
        target_depth_m: p.target_depth,
        speed_m_per_s: p.speed,
        max_force_n: p.max_force,
        trials,
    })
}

/// Factor between the servo-limit protocol's first trials and the prediction, and of each
/// widening step.
const SERVO_BRACKET: f64 = 1.25;
/// The servo trial's kick: the object's velocity after it, m/s (along the palm's z axis).
const SERVO_KICK_M_PER_S: f64 = 2e-3;

/// The servo-limit protocol (thesis §3.4.2): the factor on every finger's joint stiffness at
/// which the sampled loop at the scenario's servo rate loses stability. Predicted by
/// [`sampled::limit`] about the settled grasp (the simulator's contact stiffness, damping
/// fixed); measured by trials from fresh grasps ([`run::Execution::servo_trial`]): the
/// prediction ÷ and × [`SERVO_BRACKET`], widened until they straddle the limit (at most
/// [`crate::scenario::SERVO_WIDENINGS`] times each way), then bisected.
fn servo_protocol(
    s: &mut Session<'_>,
    p: &ServoProtocol,
    settled: &Settled,
    obs: &mut run::Continued<'_>,
) -> Result<ServoLimitReport, RunError> {
    let g = s.g;
    let hz = g.scn.control.servo_rate_hz;
    let M_Q = super::object_inertia(g.object, g.scn.mass, &g.plan.reference_O);
    let predicted = sampled::of_model(&settled.full, g.hand, g.plan, &M_Q).and_then(|l| {
        sampled::limit(
            &l.plant,
            &l.K_theta,
            &l.damping,
            1.0 / hz,
            sampled::Damping::Fixed,
        )
        .1
    });
    let mut report = ServoLimitReport {
        servo_rate_hz: hz,
        predicted_limit: predicted,
        measured_limit: None,
        bracket: None,
        rel_err: None,
        trials: Vec::new(),
    };
    let Some(f0) = predicted else {
        return Ok(report);
    };
    let impulse_W = g.scn.X_WH.rotation * Vector3::z() * (g.scn.mass * SERVO_KICK_M_PER_S);
    let observe = if g.opts.quick {
        p.observe_s.min(0.2)
    } else {
        p.observe_s
    };
    s.dirty = true;
    let mut trial = |f: f64| -> Result<bool, RunError> {
        s.ex = g.execute(obs, Some(&s.ex.sim))?;
        let t =
            s.ex.servo_trial(f, &impulse_W, &g.object.com, observe, obs)?;
        report.trials.push(ServoTrialReport {
            factor: t.factor,
            stable: t.stable,
            growth: t.growth,
            stopped: t.stopped,
        });
        Ok(t.stable)
    };
    let (mut lo, mut hi) = (f0 / SERVO_BRACKET, f0 * SERVO_BRACKET);
    let mut found = true;
    let mut widen = 0;
    while !trial(lo)? {
        (hi, lo) = (lo, lo / SERVO_BRACKET);
        widen += 1;
        if widen > crate::scenario::SERVO_WIDENINGS {
            found = false;
            break;
        }
    }
    // Widening down moved `hi` onto an unstable factor already.
    let mut hi_known = widen > 0;
    widen = 0;
    while found && !hi_known {
        if !trial(hi)? {
            hi_known = true;
        } else {
            (lo, hi) = (hi, hi * SERVO_BRACKET);
            widen += 1;
            if widen > crate::scenario::SERVO_WIDENINGS {
                found = false;
            }
        }
    }
    if !found {
        return Ok(report);
    }
    for _ in 0..p.bisections {
        let mid = (lo * hi).sqrt();
        if trial(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let m = (lo * hi).sqrt();
    report.measured_limit = Some(m);
    report.bracket = Some([lo, hi]);
    report.rel_err = Some(m / f0 - 1.0);
    Ok(report)
}

/// The full model of the hand as built about the settled equilibrium of `ex` (the fingers'
/// settled postures, their planned laws, the simulator's contact stiffness), and its K.
fn full_model(g: &Grasping<'_>, ex: &run::Execution<'_>) -> Result<Settled, RunError> {
    let X_HO_eq = g.scn.X_WH.inverse() * ex.sim.object_pose();
    let q = ex.sim.joint_positions();
    let contacts = ex.sim.contacts();
    let mut fingers = Vec::new();
    for pf in &g.plan.fingers {
        let f = &g.hand.fingers[pf.index];
        let theta0 = Vector3::from_fn(|k, _| q[f.joints[k]]);
        let kc: Vec<f64> = contacts
            .iter()
            .filter(|c| c.link == f.distal_link() && c.normal_force > 0.0)
            .map(|c| ex.sim.contact_normal_stiffness(c))
            .collect();
        // Several solver contacts of one manifold act in parallel.
        let k_contact = if kc.is_empty() {
            f64::INFINITY
        } else {
            kc.iter().sum::<f64>()
        };
        fingers.push(ModelFinger {
            finger: f.clone(),
            theta0,
            K_theta: pf.K_theta,
            theta_d: pf.theta_d,
            n_O: pf.contact.n.into_inner(),
            k_contact,
            sticking: !matches!(g.scn.contact, ContactModel::Frictionless),
            k_torsion: pf.k_torsion,
        });
    }
    let full = FullModel::new(fingers, X_HO_eq, g.plan.reference_O)?;
    let hold_tau = hold_time_constant(&full, g.plan, &X_HO_eq);
    // Central-difference steps: 1e-6 of the size in translation, 1e-5 rad in rotation.
    let K_full = full.stiffness(1e-6 * g.object.size, 1e-5)?;
    Ok(Settled {
        full,
        K_full,
        X_HO_eq,
        hold_tau,
    })
}

/// What the stiffness measurement gives.
struct StiffnessMeasurement {
    /// Measured K per amplitude pair.
    K_measured: Vec<Matrix6<f64>>,
    /// The hysteresis between the ramps.
    hysteresis: f64,
    /// The (translation, rotation) amplitude pairs measured.
    amplitudes: Vec<(f64, f64)>,
}

/// The stiffness measurement: per amplitude pair (only the first with `--quick`) the measured
/// K, the hysteresis, and the amplitude pairs used. `protocols.stiffness: None` skips the
/// measurement (the model is still reported).
fn stiffness_protocol(
    s: &mut Session<'_>,
    axes: &[usize],
    hold_tau: Option<f64>,
    obs: &mut run::Continued<'_>,
) -> Result<StiffnessMeasurement, RunError> {
    let (scn, quick) = (s.g.scn, s.g.opts.quick);
    let st = scn.protocols.stiffness.clone().unwrap_or_default();
    let (ramp, settle, avg) = if quick {
        (
            st.ramp_s.min(0.03),
            st.settle_s.min(0.06),
            st.average_s.min(0.03),
        )
    } else {
        (st.ramp_s, st.settle_s, st.average_s)
    };
    // The fingers must have relaxed along the faces before the wrench is averaged: at least
    // SETTLE_TIME_CONSTANTS of their slowest mode on the held object, capped.
    let settle = hold_tau.map_or(settle, |t| {
        settle.max((SETTLE_TIME_CONSTANTS * t).min(crate::scenario::MAX_STIFFNESS_SETTLE_S))
    });
    let mut amps: Vec<(f64, f64)> = st
        .translation
        .iter()
        .zip(&st.rotation)
        .map(|(a, b)| (*a, *b))
        .collect();
    if quick {
        amps.truncate(1);
    }
    if scn.protocols.stiffness.is_none() {
        return Ok(StiffnessMeasurement {
            K_measured: Vec::new(),
            hysteresis: 0.0,
            amplitudes: Vec::new(),
        });
    }
    let (K_measured, hysteresis) =
        s.ex.measure_stiffness(&amps, axes, ramp, settle, avg, obs)?;
    Ok(StiffnessMeasurement {
        K_measured,
        hysteresis,
        amplitudes: amps,
    })
}

/// One release per axis (the protocol's axes, or all measured ones) at the protocol's
/// amplitude; the sign of the full model's diagonal term says whether it should return, and
/// the modes of the full model on the object's inertia ([`FreeMotion`]) whether, and how fast,
/// it should turn away.
fn stability_protocol(
    s: &mut Session<'_>,
    st: &StabilityProtocol,
    free: &FreeMotion,
    slowest: Option<f64>,
    obs: &mut run::Continued<'_>,
) -> Result<StabilityReport, RunError> {
    let list: Vec<usize> = if st.axes.is_empty() {
        free.axes.clone()
    } else {
        st.axes.clone()
    };
    let observe = s.g.observe_window(st.observe_s, slowest);
    s.fresh_if_dirty(obs)?;
    let amplitude = |a: usize| if a < 3 { st.translation } else { st.rotation };
    // Every release starts from the same hold state, on a fork of its own (all cores): none
    // sees a grasp an earlier release left. (From the grasp a release left, `cube` at μ = 0.3,
    // released along x, slides its fingers by 4.5 µm and stays 13 µm off; released about x
    // from there it sticks at 78% of the rotation, while from the hold state it returns:
    // `tests/integration/scenarios.rs`.)
    let releases = s.ex.fork_each(&list, obs, |ex, &a, obs| {
        let amp = amplitude(a);
        let window = free.observe_window(a, amp, observe);
        ex.release_from(a, amp, window, &free.note(a, amp), obs)
    })?;
    // What follows continues from the last release, which may have left the grasp: a release
    // the object did not return from, or one that slid sticking fingers past the slip onset.
    if let Some(r) = releases.last() {
        s.dirty = !r.returned || free.slipped(r);
    }
    let out = list
        .iter()
        .zip(&releases)
        .map(|(&a, r)| free.judge(a, amplitude(a), r))
        .collect();
    Ok(StabilityReport {
        axes: out,
        limits: Vec::new(),
        regrasps: 0,
    })
}

/// Fingers that slid by more than this many object sizes during a release have left the
/// grasp that was planned (a sticking release creeps by micrometres).
const SLID_SIZES: f64 = 1e-3;

/// What the full model predicts of a released object's free motion: `K_full`, the modes of
/// `K v = μ M v` on the measured axes (`stiffness::modes`, the object rigid on a massless hand)
/// and, for the growth of an unstable mode, the fingers' own dynamics (their inertia and
/// dampers through [`model::dynamic_stiffness`]).
struct FreeMotion {
    K_full: Matrix6<f64>,
    axes: Vec<usize>,
    modes: Vec<Mode>,
    /// Per mode of `modes`: for an unstable one, its growth rate with the fingers' dynamics and
    /// its shape there ([`dynamic_rate`]), computed once.
    rates: Vec<Option<(f64, Mode)>>,
    /// The object's size L, m.
    size: f64,
    /// Whether the fingertips stick (friction); frictionless ones slide by design.
    sticking: bool,
}

impl FreeMotion {
    fn new(g: &Grasping<'_>, settled: &Settled, axes: &[usize]) -> Self {
        let M = super::object_inertia(g.object, g.scn.mass, &g.plan.reference_O);
        let full = &settled.full;
        let fingers = full
            .linearizations()
            .into_iter()
            .zip(full.fingers())
            .zip(&g.plan.fingers)
            .map(|((lin, f), pf)| {
                (
                    lin,
                    [f.K_theta, f.finger.mass_matrix(&f.theta0), pf.damping],
                )
            })
            .collect::<Vec<_>>();
        // Non-finite or singular inputs leave no prediction (the growth is then not judged).
        let modes = modes(&settled.K_full, &M, axes).unwrap_or_default();
        let rates = (0..modes.len())
            .map(|k| {
                let mu0 = modes[k].mu;
                (mu0 < 0.0 && !is_neutral(&modes, k))
                    .then(|| dynamic_rate(&settled.K_full, &M, axes, &fingers, k, mu0))
                    .flatten()
            })
            .collect();
        Self {
            K_full: settled.K_full,
            axes: axes.to_vec(),
            modes,
            rates,
            size: g.object.size,
            sticking: !matches!(g.scn.contact, ContactModel::Frictionless),
        }
    }

    /// The report of one release along `axis` from `amp`.
    fn judge(&self, axis: usize, amp: f64, r: &run::Release) -> StabilityAxis {
        StabilityAxis {
            axis,
            amplitude: amp,
            returned: r.returned,
            residual: r.residual,
            settle_time_s: r.settle_time,
            max_slip_m: r.slip,
            predicted_stiffness: self.K_full[(axis, axis)],
            peak_ratio: r.peak_ratio,
            bounded: r.peak_ratio <= BOUNDED_PEAK_RATIO,
            crossings: r.crossings,
            growth: self.growth(axis, amp, r),
            neutral_residual: self.neutral_residual(axis, amp),
        }
    }

    /// What of a release along `axis` from `amp` the grasp cannot restore, along the axis:
    /// the release's part on the neutral modes ([`neutral_part`]), when it holds at least a
    /// tenth of the modal amplitude and no unstable mode is excited.
    fn neutral_residual(&self, axis: usize, amp: f64) -> Option<f64> {
        if self.excited(axis, amp).is_some() {
            return None;
        }
        let mut x0 = Vector6::zeros();
        x0[axis] = amp;
        let x = neutral_part(&self.modes, &self.on_axes(&x0), 0.1)?;
        let i = self.axes.iter().position(|&a| a == axis)?;
        Some(x[i])
    }

    /// Sticking fingers slid during the release by more than [`SLID_SIZES`]: the grasp the
    /// model linearizes is gone (frictionless ones slide by design, and the model follows them).
    fn slid(&self, r: &run::Release) -> bool {
        self.sticking && r.slip > SLID_SIZES * self.size
    }

    /// Sticking fingers slipped during the release past the slip onset
    /// ([`run::SLIP_ONSET_M`]): the grasp is no longer the planned one.
    fn slipped(&self, r: &run::Release) -> bool {
        self.sticking && r.slip > run::SLIP_ONSET_M
    }

    fn on_axes(&self, x: &Vector6<f64>) -> DVector<f64> {
        DVector::from_iterator(self.axes.len(), self.axes.iter().map(|&k| x[k]))
    }

    /// The index of the unstable mode a release along `axis` from `amp` excites (holding at
    /// least a tenth of the release's modal amplitude).
    fn excited(&self, axis: usize, amp: f64) -> Option<usize> {
        let mut x0 = Vector6::zeros();
        x0[axis] = amp;
        excited_unstable(&self.modes, &self.on_axes(&x0), 0.1)
    }

    /// Unstable mode `k`'s growth rate with the fingers' dynamics and its shape there.
    fn rate(&self, k: usize) -> Option<(f64, &Mode)> {
        self.rates.get(k)?.as_ref().map(|(s, m)| (*s, m))
    }

    /// What the model predicts of a release along `axis` from `amp`, for the phase's name:
    /// the unstable mode's growth rate if it excites one, else nothing.
    fn note(&self, axis: usize, amp: f64) -> String {
        self.excited(axis, amp)
            .and_then(|k| self.rate(k))
            .map_or(String::new(), |(s, _)| {
                format!("unstable: predicted growth {s:.2} /s")
            })
    }

    /// How long to watch a release along `axis` from `amp` that excites an unstable mode: long
    /// enough for its predicted growth to carry the mode past [`GROWTH_FIT_RATIO`] (with a
    /// margin of 1.5), capped at [`MAX_OBSERVE_S`]; `observe` otherwise or if longer.
    fn observe_window(&self, axis: usize, amp: f64, observe: f64) -> f64 {
        let Some((s, _)) = self.excited(axis, amp).and_then(|k| self.rate(k)) else {
            return observe;
        };
        observe.max(((1.5 * GROWTH_FIT_RATIO).acosh() / s).min(MAX_OBSERVE_S))
    }

    /// The growth of the unstable mode a release along `axis` excites, fitted on the mode's
    /// coordinate `vᵀ M x(t)` while it is within [`GROWTH_FIT_RATIO`] of its initial value.
    fn growth(&self, axis: usize, amp: f64, r: &run::Release) -> Option<GrowthReport> {
        let path = &r.path;
        let k = self.excited(axis, amp)?;
        let quasi_static = self.modes[k].growth_rate()?;
        let (predicted, mode) = self.rate(k)?;
        let mut x0 = Vector6::zeros();
        x0[axis] = amp;
        let y0 = mode.coordinate(&self.on_axes(&x0));
        let (t, y): (Vec<f64>, Vec<f64>) = path
            .iter()
            .map(|(t, x)| (*t, mode.coordinate(&self.on_axes(x))))
            .take_while(|(_, y)| y.abs() <= GROWTH_FIT_RATIO * y0.abs())
            .unzip();
        let fit = fit_growth(&t, &y);
        let scale = mode.shape.amax();
        let measured = fit.as_ref().map(|f| f.rate_per_s);
        Some(GrowthReport {
            predicted_rate_per_s: predicted,
            quasi_static_rate_per_s: quasi_static,
            mode: mode.shape.iter().map(|v| v / scale).collect(),
            measured_rate_per_s: measured,
            rel_err: measured.map(|m| m / predicted - 1.0),
            quasi_static_rel_err: measured.map(|m| m / quasi_static - 1.0),
            fit_rel_rms: fit.as_ref().map(|f| f.rel_rms),
            fit_window_s: fit.as_ref().map(|f| f.window_s),
            // Seen turning away, or watched long enough for the predicted growth to show.
            observable: r.peak_ratio >= TURNED_AWAY_PEAK_RATIO
                || (predicted * path.last().map_or(0.0, |p| p.0)).cosh() >= TURNED_AWAY_PEAK_RATIO,
            fingers_slid: self.slid(r),
        })
    }
}

/// The growth rate `s > 0` of unstable mode `k` (quasi-static `μ_k(0) = mu0 < 0`) with the
/// fingers' dynamics: the root of `μ_k(s) = 0`, `μ_k(s)` the k-th eigenvalue of `K(s) + M s²`
/// relative to `M` on `axes`, where `K(s) = K_full + K_dyn(s) − K_dyn(0)`
/// ([`model::dynamic_stiffness`]; at `s = 0` the quasi-static K). Bisection from
/// `[0, 2√(−mu0)]`, the upper end doubled until it brackets. Also the mode at the root.
fn dynamic_rate(
    K_full: &Matrix6<f64>,
    M: &Matrix6<f64>,
    axes: &[usize],
    fingers: &[(FingerLinearization, [Matrix3<f64>; 3])],
    k: usize,
    mu0: f64,
) -> Option<(f64, Mode)> {
    let K0 = dynamic_stiffness(fingers, 0.0)?;
    let at = |s: f64| -> Option<Vec<Mode>> {
        let K = K_full + dynamic_stiffness(fingers, s)? - K0 + M * (s * s);
        modes(&K, M, axes).ok()
    };
    let (mut lo, mut hi) = (0.0, 2.0 * (-mu0).sqrt());
    let mut doublings = 0;
    while at(hi)?.get(k)?.mu < 0.0 {
        (lo, hi) = (hi, 2.0 * hi);
        doublings += 1;
        if doublings > 20 {
            return None;
        }
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if at(mid)?.get(k)?.mu < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    Some((s, at(s)?.swap_remove(k)))
}

/// One disturbance case: a force and a moment at the centre of mass, as an impulse or
/// sustained.
struct Disturbance {
    kind: &'static str,
    force: Vector3<f64>,
    moment: Vector3<f64>,
    impulse: bool,
    magnitude: f64,
    along: Vector3<f64>,
}

/// Impulses and sustained loads (force and moment) through the centre of mass; a sustained
/// one is compared with the full model's static deflection `K x = W`.
fn disturbance_protocol(
    s: &mut Session<'_>,
    d: &DisturbanceProtocol,
    K_full: &Matrix6<f64>,
    slowest: Option<f64>,
    obs: &mut run::Continued<'_>,
) -> Result<Vec<DisturbanceReport>, RunError> {
    let (object, plan) = (s.g.object, s.g.plan);
    let dir = d.direction_O.into_inner();
    let axis = d
        .moment_axis_O
        .map(|a| a.into_inner())
        .unwrap_or_else(Vector3::zeros);
    let com = object.com;
    let observe = s.g.observe_window(d.observe_s, slowest);
    let zero = Vector3::zeros();
    let case = |kind, force, moment, impulse, magnitude, along| Disturbance {
        kind,
        force,
        moment,
        impulse,
        magnitude,
        along,
    };
    let cases = [
        case(
            "impulse",
            dir * d.impulse_n_s,
            zero,
            true,
            d.impulse_n_s,
            dir,
        ),
        case(
            "sustained",
            dir * d.sustained_n,
            zero,
            false,
            d.sustained_n,
            dir,
        ),
        case(
            "angular_impulse",
            zero,
            axis * d.angular_impulse_n_m_s,
            true,
            d.angular_impulse_n_m_s,
            axis,
        ),
        case(
            "sustained_moment",
            zero,
            axis * d.sustained_n_m,
            false,
            d.sustained_n_m,
            axis,
        ),
    ];
    s.fresh_if_dirty(obs)?;
    let mut out = Vec::new();
    for c in cases {
        if c.magnitude <= 0.0 {
            continue;
        }
        let r =
            s.ex.disturb(&c.force, &c.moment, &com, c.impulse, observe, obs)?;
        // Static deflection of the full model under a sustained wrench: K x = W (W about
        // Q, O axes).
        let scaled = |x: &Vector6<f64>| run::scaled_norm(x, object.size);
        let mut static_rel_err = None;
        let (predicted_m, predicted_rad) = if c.impulse {
            (None, None)
        } else {
            let w = crate::screw::Wrench::from_force_at(c.force, &com).about(&plan.reference_O);
            let w = crate::screw::Wrench::new(w.force, w.moment + c.moment);
            match K_full.try_inverse() {
                Some(ki) => {
                    let x = ki * w.to_vector();
                    static_rel_err = Some(scaled(&(r.last - x)) / scaled(&x).max(1e-300));
                    (
                        Some(x.fixed_rows::<3>(0).norm()),
                        Some(x.fixed_rows::<3>(3).norm()),
                    )
                }
                None => (None, None),
            }
        };
        out.push(DisturbanceReport {
            kind: c.kind.into(),
            direction_O: [c.along.x, c.along.y, c.along.z],
            magnitude: c.magnitude,
            peak_m: r.peak,
            final_m: r.last.fixed_rows::<3>(0).norm(),
            predicted_m,
            peak_rad: r.peak_rotation,
            final_rad: r.last.fixed_rows::<3>(3).norm(),
            predicted_rad,
            static_rel_err,
            settle_time_s: r.settle_time,
        });
    }
    Ok(out)
}

/// The slip ramp: a force along `direction_O` through the centre of mass, ramped until a
/// finger slips or loses contact, then held; with Ch. 4's prediction (Nguyen's springs,
/// first order) and the full model's (the hand as built, to all orders) beside it.
fn slip_protocol(
    s: &mut Session<'_>,
    sl: &SlipProtocol,
    free: &FreeMotion,
    settled: &Settled,
    obs: &mut run::Continued<'_>,
) -> Result<SlipReport, RunError> {
    let (scn, object, plan) = (s.g.scn, s.g.object, s.g.plan);
    let dir = sl.direction_O.into_inner();
    let com = object.com;
    // Ch. 4 prediction (thesis springs, quasi-static x = K⁻¹W, first order).
    let unit = crate::screw::Wrench::from_force_at(dir, &com).about(&plan.reference_O);
    let predicted = crate::slip::SlipModel::new(&plan.contacts, &plan.springs, plan.reference_O)
        .and_then(|m| m.wrench_onset(&unit))
        .ok()
        .and_then(|l| l.first);
    s.fresh_if_dirty(obs)?;
    // The full model's first event under the same ramp (before the ramp: `full` is the
    // model of the settled grasp).
    let X_WO_eq = scn.X_WH * settled.X_HO_eq;
    let weight_O = X_WO_eq.rotation.inverse() * (scn.sim.gravity * scn.mass);
    let full_onset = settled.full.load_onset(
        &settled.K_full,
        &dir,
        &com,
        &weight_O,
        scn.contact.mu(),
        sl.max_force,
        100,
        0.1 * object.size,
    );
    let energy_before = s.ex.spring_energy();
    let r = s.ex.slip_ramp(
        &dir,
        &com,
        sl.rate_n_per_s,
        sl.max_force,
        scn.contact.mu(),
        if s.g.opts.quick { 0.05 } else { 0.2 },
        true,
        obs,
    )?;
    let after_slip = match &r.unloaded {
        Some(u) => Some(after_slip(s, free, settled, u, energy_before, obs)?),
        None => None,
    };
    // The ramp loads the grasp up to (and past) the friction limit.
    s.dirty = true;
    Ok(SlipReport {
        direction_O: [dir.x, dir.y, dir.z],
        predicted_onset_n: predicted.as_ref().map(|e| e.scale),
        predicted_finger: predicted.as_ref().map(|e| e.contact),
        predicted_event: predicted.as_ref().map(|e| e.kind),
        full_model_onset_n: full_onset.as_ref().ok().and_then(|o| o.map(|e| e.0)),
        full_model_finger: full_onset.as_ref().ok().and_then(|o| o.map(|e| e.1)),
        full_model_event: full_onset.as_ref().ok().and_then(|o| o.map(|e| e.2)),
        full_model_error: full_onset.as_ref().err().map(|e| e.to_string()),
        measured_contact_loss_n: r.contact_loss.map(|l| l.0),
        measured_contact_loss_finger: r.contact_loss.map(|l| l.1),
        measured_onset_n: r.onset,
        measured_finger: r.finger,
        slip_m: r.slip,
        max_ratio: r.max_ratio,
        slip_after_hold_m: r
            .after
            .as_ref()
            .map_or_else(Vec::new, |a| a.iter().map(|x| x.slip_m).collect()),
        creep_m: r.creep.clone(),
        stuck_after_hold: r
            .after
            .as_ref()
            .map_or_else(Vec::new, |a| a.iter().map(|x| x.stuck).collect()),
        after_slip,
    })
}

/// Slip that stabilizes (thesis §4.3.2, Cor. 4.4): the grasp where it came to rest after the
/// slip and the unloading, without regrasping. Which fingers stick; the springs' energy before
/// and after; K̃ measured there; a small release along its softest axis; where each finger came
/// to rest against its stick region of Cor. 4.2.
fn after_slip(
    s: &mut Session<'_>,
    free: &FreeMotion,
    settled: &Settled,
    rest: &run::Unloaded,
    energy_before: f64,
    obs: &mut run::Continued<'_>,
) -> Result<AfterSlipReport, RunError> {
    let (scn, plan, size) = (s.g.scn, s.g.plan, s.g.object.size);
    let contacts = s.ex.sim.contacts();
    let stuck =
        s.g.plan
            .fingers
            .iter()
            .map(|pf| {
                let f = &s.g.hand.fingers[pf.index];
                let mine: Vec<_> = contacts
                    .iter()
                    .filter(|c| c.link == f.distal_link())
                    .collect();
                !mine.is_empty() && mine.iter().all(|c| c.sliding_velocity_W.norm() < 1e-5)
            })
            .collect();
    let energy_after = s.ex.spring_energy();
    let points = s.ex.contact_points_O();
    let m = stiffness_protocol(s, &free.axes, settled.hold_tau, obs)?;
    let (eigenvalues, release) = match m.K_measured.first() {
        Some(K) => {
            let eigs = super::normalized_eigenvalues(K, size, &free.axes);
            let Kn = crate::stiffness::normalize(&((K + K.transpose()) * 0.5), size).ok();
            // The softest axis (normalized diagonal) is the one a marginal grasp loses first.
            let axis = *free
                .axes
                .iter()
                .min_by(|&&a, &&b| {
                    let d = |k: usize| Kn.as_ref().map_or(0.0, |m| m[(k, k)]);
                    d(a).total_cmp(&d(b))
                })
                .expect("measured axes");
            let amp = match &scn.protocols.stability {
                Some(st) if axis < 3 => st.translation,
                Some(st) => st.rotation,
                None => {
                    10.0 * if axis < 3 {
                        m.amplitudes[0].0
                    } else {
                        m.amplitudes[0].1
                    }
                }
            };
            let observe = s.g.observe_window(0.3, None);
            let r =
                s.ex.release_from(axis, amp, observe, "after the slip", obs)?;
            (eigs, Some(free.judge(axis, amp, &r)))
        }
        None => (Vec::new(), None),
    };
    let lmax = eigenvalues.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let regions = crate::slip::SlipModel::new(&plan.contacts, &plan.springs, plan.reference_O).ok();
    let in_stick_region = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let region = regions.as_ref()?.stick_region(i).ok()?;
            inside_stick_region(&region, &(*p)?)
        })
        .collect();
    Ok(AfterSlipReport {
        rest_s: rest.settle_s,
        stuck,
        energy_before_j: energy_before,
        energy_after_j: energy_after,
        positive_definite: eigenvalues.first().is_some_and(|l| *l > 1e-6 * lmax),
        eigenvalues,
        release,
        contact_O: points.iter().map(|p| p.map(|p| [p.x, p.y, p.z])).collect(),
        shift_m: points
            .iter()
            .zip(&plan.contacts)
            .map(|(p, c)| p.map(|p| (p - c.p).norm()))
            .collect(),
        in_stick_region,
    })
}

/// Whether `p` (on the face) lies in a stick region: `p − c = a ω₁ + b ω₂` with `ω₁² + ω₂² ≤ 1`
/// (least squares in the face plane). `None` for an unbounded region.
fn inside_stick_region(
    region: &crate::slip::StickRegion,
    p: &nalgebra::Point3<f64>,
) -> Option<bool> {
    match region {
        crate::slip::StickRegion::Ellipse { center_O, axes_O } => {
            let A = nalgebra::Matrix3x2::from_columns(axes_O);
            let w = A.svd(true, true).solve(&(p - center_O), 1e-15).ok()?;
            Some(w.norm_squared() <= 1.0)
        }
        crate::slip::StickRegion::Unbounded => None,
    }
}

/// The largest-return search: along each released axis, the amplitude doubles (at most
/// `doublings` times, once with `--quick`) until the object no longer returns; then, where a
/// returned and a failed amplitude bracket the limit, `bisections` geometric bisections (at
/// most 2 with `--quick`). Each axis also gets the model's predicted limit
/// ([`super::limits::predicted_limit`], thesis Cor. 4.3).
fn stability_limits(
    s: &mut Session<'_>,
    st: &StabilityProtocol,
    free: &FreeMotion,
    settled: &Settled,
    rep: &mut StabilityReport,
    slowest: Option<f64>,
    obs: &mut run::Continued<'_>,
) -> Result<(), RunError> {
    let quick = s.g.opts.quick;
    let doublings = if quick {
        st.doublings.min(1)
    } else {
        st.doublings
    };
    let bisections = if quick {
        st.bisections.min(2)
    } else {
        st.bisections
    };
    let sliding = matches!(s.g.scn.contact, ContactModel::Frictionless);
    let observe = s.g.observe_window(st.observe_s, slowest);
    if doublings == 0 {
        return Ok(());
    }
    for base in rep.axes.clone() {
        let mut limit = StabilityLimit {
            axis: base.axis,
            largest_returned: base.returned.then_some(base.amplitude),
            first_failed: (!base.returned).then_some(base.amplitude),
            trials: Vec::new(),
            stopped_by: None,
            fresh_grasp: false,
            predicted: None,
            predicted_by: None,
            bisected: false,
        };
        // The largest amplitudes a scenario may ask for: the search stops there.
        let bound = if base.axis < 3 {
            crate::scenario::MAX_TRANSLATION_AMPLITUDE_SIZES * s.g.object.size
        } else {
            crate::scenario::MAX_ROTATION_AMPLITUDE_RAD
        };
        // As far as the search can reach: the base amplitude doubled `doublings` times, within
        // the bound.
        let reach = (base.amplitude.abs() * 2f64.powi(doublings as i32 + 1)).min(bound);
        if let Some(p) = super::limits::predicted_limit(
            &settled.full,
            s.g.object,
            s.g.plan,
            sliding,
            base.axis,
            reach,
        ) {
            limit.predicted = Some(p.amplitude);
            limit.predicted_by = Some(p.reason);
        }
        if limit.first_failed.is_none() {
            limit.fresh_grasp = s.fresh_if_dirty(obs)?;
        }
        let mut amp = base.amplitude;
        for _ in 0..doublings {
            if limit.first_failed.is_some() {
                break;
            }
            amp *= 2.0;
            if amp.abs() > bound {
                limit.stopped_by = Some(format!(
                    "the next amplitude, {:.4e}, is beyond the largest release ({bound:.4e})",
                    amp.abs()
                ));
                break;
            }
            limit_trial(s, free, base.axis, amp, observe, &mut limit, obs)?;
        }
        if bisections > 0 {
            bracket_limit(
                s,
                free,
                base.axis,
                (observe, bound),
                bisections,
                &mut limit,
                obs,
            )?;
        }
        rep.limits.push(limit);
    }
    Ok(())
}

/// Factor between the bracket's first releases and the predicted limit, and of each widening.
const LIMIT_BRACKET: f64 = 1.25;
/// Most widenings of the bracket on each side.
const LIMIT_WIDENINGS: usize = 4;

/// Brackets the release limit along `axis` and bisects it: from the predicted limit ÷ and ×
/// [`LIMIT_BRACKET`] (widened until one release returns and one does not) when there is a
/// prediction, else from what the doublings found; then `bisections` geometric bisections.
/// No release goes beyond `bound`.
fn bracket_limit(
    s: &mut Session<'_>,
    free: &FreeMotion,
    axis: usize,
    (observe, bound): (f64, f64),
    bisections: usize,
    limit: &mut StabilityLimit,
    obs: &mut run::Continued<'_>,
) -> Result<(), RunError> {
    let sign = limit.trials.first().map_or(1.0, |t| t.amplitude.signum());
    if let Some(p) = limit.predicted {
        // A returned release at or above `a`; a failed one at or below it.
        let returned =
            |l: &StabilityLimit, a: f64| l.largest_returned.is_some_and(|r| r.abs() >= a);
        let failed = |l: &StabilityLimit, a: f64| l.first_failed.is_some_and(|f| f.abs() <= a);
        let mut a = p / LIMIT_BRACKET;
        for _ in 0..=LIMIT_WIDENINGS {
            if !returned(limit, a) {
                limit_trial(s, free, axis, a * sign, observe, limit, obs)?;
            }
            if returned(limit, a) {
                break;
            }
            a /= LIMIT_BRACKET;
        }
        let mut a = p * LIMIT_BRACKET;
        for _ in 0..=LIMIT_WIDENINGS {
            if a > bound {
                break;
            }
            if !failed(limit, a) {
                limit_trial(s, free, axis, a * sign, observe, limit, obs)?;
            }
            if failed(limit, a) {
                break;
            }
            a *= LIMIT_BRACKET;
        }
    }
    for _ in 0..bisections {
        let (Some(lo), Some(hi)) = (limit.largest_returned, limit.first_failed) else {
            break;
        };
        if hi.abs() <= lo.abs() {
            break;
        }
        let mid = (lo * hi).abs().sqrt() * sign;
        limit_trial(s, free, axis, mid, observe, limit, obs)?;
        limit.bisected = true;
    }
    Ok(())
}

/// One release of the largest-return search at `amp`: it narrows `limit` (the largest returned
/// or the first failed amplitude). A release that stops the execution (e.g. a tendon goes
/// slack as the object is pushed back) is past the limit, and the next starts from a fresh
/// grasp, as does the next after one that slipped the fingers.
fn limit_trial(
    s: &mut Session<'_>,
    free: &FreeMotion,
    axis: usize,
    amp: f64,
    observe: f64,
    limit: &mut StabilityLimit,
    obs: &mut run::Continued<'_>,
) -> Result<(), RunError> {
    s.fresh_if_dirty(obs)?;
    let r = match s
        .ex
        .release_from(axis, amp, observe, &free.note(axis, amp), obs)
    {
        Ok(r) => r,
        // The watchdog ends the run, not just this axis' search.
        Err(e) if s.ex.watchdog_tripped() => return Err(e),
        Err(e) => {
            limit.first_failed = Some(limit.first_failed.map_or(amp, |f| f.min(amp)));
            limit.stopped_by = Some(e.to_string());
            s.dirty = true;
            return Ok(());
        }
    };
    limit.trials.push(free.judge(axis, amp, &r));
    // Back; or, for sliding fingers (nothing damps the released object), swinging about the
    // hold pose within BOUNDED_PEAK_RATIO of the amplitude. A large release that stays where
    // it was left is bounded too, but it does not cross the hold pose.
    let kept = !free.sticking && r.peak_ratio <= BOUNDED_PEAK_RATIO && r.crossings >= 2;
    if r.returned || kept {
        limit.largest_returned = Some(limit.largest_returned.map_or(amp, |l| l.max(amp)));
        s.dirty = free.slipped(&r);
    } else {
        limit.first_failed = Some(limit.first_failed.map_or(amp, |f| f.min(amp)));
        s.dirty = true;
    }
    Ok(())
}
