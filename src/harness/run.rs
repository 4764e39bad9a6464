//! Executing a planned grasp in the simulator and running the protocols.
//!
//! # Grasp execution (thesis Fig. 3.12: move-fingers-to, then grasp-at)
//! 1. `approach`: the fingers start at the approach postures (fingertips backed off along the
//!    face normals) and are position-controlled to the touch postures (sphere tangent to the
//!    face at the grasp point) while the object is held in its fixture (kinematic).
//! 2. `close`: switch to joint-space stiffness control `τ = K_θ(θ_d − θ) + τ_g`; the set-point
//!    ramps from the touch posture to θ_d, which loads the planned contact forces.
//! 3. `release`: the fixture lets go (the object becomes dynamic) and the grasp settles.
//!    **Equilibrium criterion**: every joint slower than 1e-4 rad/s, the object slower than
//!    1e-5 m/s and 1e-3 rad/s (about Q), for 20 consecutive steps; failing that within the
//!    time limit is reported, not hidden.
//! 4. `hold`: the object is held kinematically at the settled pose for the protocols.
//!
//! Failures are reported with the step and the reason: object dropped (moved more than a
//! tenth of its size), finger missed its face (no contact, or contact on another face), NaN or
//! explosion (the simulator's divergence check), tendon saturation (the controller's verdict).

use super::RunError;
use super::insertion::InsertionSample;
use super::setup::PlannedGrasp;
use crate::hand::{
    Actuation, ControllerConfig, FingerLaw, FingerState, HandController, HandError, HandModel,
    HandState,
};
use crate::screw::Wrench;
use crate::sim::{ArticulationSpec, JointSpec, LinkSpec, ObjectSpec, ShapeSpec, Sim, SimConfig};
use nalgebra::{Isometry3, Matrix6, Point3, Vector3, Vector6};

/// One sample of the run for observers (recorders): plain data, world frame.
#[derive(Debug, Clone)]
pub struct StepSample<'a> {
    /// Physics step index.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Object pose X_WO.
    pub X_WO: Isometry3<f64>,
    /// Link poses X_WL, in the hand's link order.
    pub link_poses: &'a [Isometry3<f64>],
    /// Joint angles, rad, in the hand's joint order.
    pub joints: &'a [f64],
    /// Joint torques applied, N·m.
    pub torques: &'a [f64],
    /// Tendon tensions per finger (4 each), N.
    pub tensions: &'a [f64],
    /// Contacts.
    pub contacts: &'a [crate::sim::SimContact],
    /// Contact wrench on the object about Q, in O axes (the restoring wrench during protocols).
    pub wrench_O: Wrench,
    /// The reference point Q, in O.
    pub reference_O: Point3<f64>,
}

/// Receives the run as it happens (the recorder implements it; `()` ignores everything).
pub trait Observer {
    /// A protocol phase starts.
    fn phase(&mut self, _name: &str, _step: u64, _time: f64) {}
    /// A physics step finished.
    fn step(&mut self, _s: &StepSample<'_>) {}
    /// After a step: the fixture `name` (the insertion's hole) is at `X_WF`, or gone (`None`).
    #[allow(non_snake_case)]
    fn fixture(&mut self, _name: &str, _step: u64, _time: f64, _X_WF: Option<&Isometry3<f64>>) {}
    /// After a step: a sample of the insertion trial `trial` (`last`: the trial ends there).
    fn insertion(&mut self, _trial: &str, _at: (u64, f64), _s: &InsertionSample, _last: bool) {}
    /// Whether it uses the step samples (`()` does not, and forks then keep none of theirs).
    fn wants_steps(&self) -> bool {
        true
    }
}

impl Observer for () {
    fn wants_steps(&self) -> bool {
        false
    }
}

/// An observer continuing one timeline across executions: each fresh [`Execution`] restarts
/// its simulator's step and time at zero, and [`Continued::advance`] adds the finished one's.
pub struct Continued<'o> {
    inner: &'o mut dyn Observer,
    step0: u64,
    time0: f64,
    restarts: u32,
}

impl<'o> Continued<'o> {
    /// Forwards to `inner`, offsets zero.
    pub fn new(inner: &'o mut dyn Observer) -> Self {
        Self {
            inner,
            step0: 0,
            time0: 0.0,
            restarts: 0,
        }
    }

    /// The execution on `sim` ends: what follows comes after its last step.
    pub fn advance(&mut self, sim: &Sim) {
        self.step0 += sim.steps();
        self.time0 += sim.time();
        self.restarts += 1;
    }

    /// What follows comes `shift` (steps, seconds) later: forks that ran before the current
    /// execution on the timeline (`Execution::fork_each`).
    pub(super) fn skip(&mut self, shift: (u64, f64)) {
        self.step0 += shift.0;
        self.time0 += shift.1;
    }

    /// How many executions ended before the current one.
    pub fn restarts(&self) -> u32 {
        self.restarts
    }

    /// Steps of the executions before the current one.
    pub fn offset(&self) -> u64 {
        self.step0
    }

    /// Steps on the timeline, `sim` being the current execution's simulator.
    pub fn steps(&self, sim: &Sim) -> u64 {
        self.step0 + sim.steps()
    }
}

impl Observer for Continued<'_> {
    fn phase(&mut self, name: &str, step: u64, time: f64) {
        self.inner.phase(name, self.step0 + step, self.time0 + time);
    }

    fn step(&mut self, s: &StepSample<'_>) {
        self.inner.step(&StepSample {
            step: self.step0 + s.step,
            time: self.time0 + s.time,
            ..*s
        });
    }

    #[allow(non_snake_case)]
    fn fixture(&mut self, name: &str, step: u64, time: f64, X_WF: Option<&Isometry3<f64>>) {
        self.inner
            .fixture(name, self.step0 + step, self.time0 + time, X_WF);
    }

    fn insertion(&mut self, trial: &str, at: (u64, f64), s: &InsertionSample, last: bool) {
        let at = (self.step0 + at.0, self.time0 + at.1);
        self.inner.insertion(trial, at, s, last);
    }

    fn wants_steps(&self) -> bool {
        self.inner.wants_steps()
    }
}

/// An observer putting timelines that restart one after the other: each grasp of a scenario
/// simulates from step 0 (its own [`Continued`]), and a step that goes back (below the last
/// one seen) starts a timeline that continues where the last one ended, so that a recording of
/// several grasps shows them in turn rather than on top of each other.
pub struct Sequenced<'o> {
    inner: &'o mut dyn Observer,
    /// Added to the current timeline's stamps.
    offset: (u64, f64),
    /// The current timeline's last stamp, before and after the offset.
    last: (u64, f64),
    last_out: (u64, f64),
}

impl<'o> Sequenced<'o> {
    /// Forwards to `inner`, the first timeline from zero.
    pub fn new(inner: &'o mut dyn Observer) -> Self {
        Self {
            inner,
            offset: (0, 0.0),
            last: (0, 0.0),
            last_out: (0, 0.0),
        }
    }

    fn at(&mut self, step: u64, time: f64) -> (u64, f64) {
        if step < self.last.0 {
            self.offset = self.last_out;
        }
        self.last = (step, time);
        self.last_out = (self.offset.0 + step, self.offset.1 + time);
        self.last_out
    }
}

impl Observer for Sequenced<'_> {
    fn phase(&mut self, name: &str, step: u64, time: f64) {
        let (step, time) = self.at(step, time);
        self.inner.phase(name, step, time);
    }

    fn step(&mut self, s: &StepSample<'_>) {
        let (step, time) = self.at(s.step, s.time);
        self.inner.step(&StepSample { step, time, ..*s });
    }

    #[allow(non_snake_case)]
    fn fixture(&mut self, name: &str, step: u64, time: f64, X_WF: Option<&Isometry3<f64>>) {
        let (step, time) = self.at(step, time);
        self.inner.fixture(name, step, time, X_WF);
    }

    fn insertion(&mut self, trial: &str, at: (u64, f64), s: &InsertionSample, last: bool) {
        let at = self.at(at.0, at.1);
        self.inner.insertion(trial, at, s, last);
    }

    fn wants_steps(&self) -> bool {
        self.inner.wants_steps()
    }
}

/// Builds the simulator's articulation from the hand model, with per-joint damping.
pub fn articulation(hand: &HandModel, damping: &[f64]) -> ArticulationSpec {
    let mut finger_of = vec![None; hand.links.len()];
    let mut tip = vec![false; hand.links.len()];
    for f in &hand.fingers {
        for &l in &f.links {
            finger_of[l] = Some(f.index);
        }
        tip[f.distal_link()] = true;
    }
    let links = hand
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| LinkSpec {
            name: l.name.clone(),
            mass: l.mass,
            com_L: Point3::from(l.com),
            inertia_L: l.inertia,
            shapes: l
                .collisions
                .iter()
                .map(|c| ShapeSpec {
                    X_LS: c.pose,
                    shape: c.shape,
                })
                .collect(),
            finger: finger_of[i],
            is_fingertip: tip[i],
        })
        .collect();
    let joints = hand
        .joints
        .iter()
        .enumerate()
        .map(|(j, jt)| JointSpec {
            name: jt.name.clone(),
            parent: jt.parent_link,
            child: jt.child_link,
            X_PJ: jt.origin,
            axis_J: jt.axis,
            lower: jt.lower,
            upper: jt.upper,
            damping: damping[j],
        })
        .collect();
    ArticulationSpec { links, joints }
}

/// The hand's controller for the planned grasp: per finger, the stiffness law from the touch
/// posture to θ_d with the planned modal damping; gravity `g_H` in H, m/s²; physics step `dt`, s.
fn stiffness_controller(
    hand: &HandModel,
    plan: &PlannedGrasp,
    g_H: Vector3<f64>,
    dt: f64,
    servo_rate_hz: f64,
) -> Result<HandController, RunError> {
    let laws: Vec<FingerLaw> = hand
        .fingers
        .iter()
        .map(|f| {
            plan.law(f.index)
                .ok_or(RunError::FingerNotPlanned { finger: f.index })
        })
        .collect::<Result<_, _>>()?;
    let config = ControllerConfig {
        servo_rate_hz,
        dt,
        gravity: g_H,
    };
    HandController::new(hand, config, &laws).map_err(|e| match e {
        HandError::SingularMass { finger } => RunError::MassMatrixNotInvertible { finger },
        e => e.into(),
    })
}

/// Gives every soft contact of `plan` its pad in `sim` (`sim::TorsionSpring`): the planned
/// torsional stiffness (its angular springs, thesis §2.4.4), critically damped for the
/// object's inertia about the normal, with the contact's μ_t (planning has checked that the
/// explicit pad integrates it at the physics step, `setup::check_torsion`).
fn soft_pads(
    sim: &mut Sim,
    hand: &HandModel,
    plan: &PlannedGrasp,
    object: &ObjectSpec,
) -> Result<(), RunError> {
    for pf in &plan.fingers {
        let crate::contact::ContactModel::SoftFinger { mu_t, .. } = pf.contact.model else {
            continue;
        };
        if pf.k_torsion <= 0.0 {
            continue;
        }
        let n = object.X_WO.rotation * pf.contact.n.into_inner();
        let (_, _, inertia) = sim.object_world_inertia();
        let I_n = n.dot(&(inertia * n));
        let spring = crate::sim::TorsionSpring {
            stiffness: pf.k_torsion,
            damping: 2.0 * (pf.k_torsion * I_n).sqrt(),
            mu_t,
        };
        sim.set_torsion(hand.fingers[pf.index].distal_link(), Some(spring))
            .map_err(RunError::Sim)?;
    }
    Ok(())
}

/// A grasp being executed. A clone is a fork: it continues bit-identically to the original
/// (`Sim`'s and `HandController`'s clones), so protocols can run from one settled state on
/// several cores.
#[derive(Clone)]
pub struct Execution<'h> {
    /// The simulator.
    pub sim: Sim,
    /// The hand.
    pub hand: &'h HandModel,
    /// The plan.
    pub plan: PlannedGrasp,
    /// Palm pose.
    pub X_WH: Isometry3<f64>,
    /// The hand's controller: the stiffness law, its servo ticks and the damper (passive during
    /// the approach, which the simulator's position servo drives).
    pub controller: HandController,
    /// Reference point Q in O.
    pub Q_O: Point3<f64>,
    /// Object size, m.
    pub size: f64,
    last_tau: Vec<f64>,
    /// Actual series-elastic tendon tensions of the last step, per finger, N.
    tensions: Vec<f64>,
    /// Joint angles after the previous physics step, rad (their difference is the joint rate).
    q_prev: Vec<f64>,
    /// The watchdog: the simulator's step count this execution may not reach
    /// ([`Execution::set_step_budget`]; unlimited by default).
    step_limit: u64,
    /// The steps the budget allowed for the run, for the message.
    budget: u64,
    /// The current protocol phase (the last one announced to the observer).
    phase: String,
    /// Whether the watchdog stopped this execution.
    tripped: bool,
}

impl<'h> Execution<'h> {
    /// Builds the world with the fingers at their approach postures and the object in its
    /// fixture (kinematic).
    pub fn new(
        cfg: SimConfig,
        hand: &'h HandModel,
        plan: PlannedGrasp,
        X_WH: Isometry3<f64>,
        object: ObjectSpec,
        servo_rate_hz: f64,
        size: f64,
    ) -> Result<Self, RunError> {
        // The controller splits the modal damping into the joints' own implicit dampers (the
        // largest diagonal share that leaves the rest positive semi-definite) and an explicit
        // coupled remainder it applies every physics step (see `step`).
        let g_H = X_WH.rotation.inverse() * cfg.gravity_W;
        let controller = stiffness_controller(hand, &plan, g_H, cfg.dt, servo_rate_hz)?;
        let mut damping = vec![0.0; hand.joints.len()];
        let mut q0 = vec![0.0; hand.joints.len()];
        for (f, implicit) in hand.fingers.iter().zip(controller.implicit_damping()) {
            let (approach, _) = plan
                .postures(f.index)
                .ok_or(RunError::FingerNotPlanned { finger: f.index })?;
            for k in 0..3 {
                q0[f.joints[k]] = approach[k];
                damping[f.joints[k]] = implicit[k];
            }
        }
        let spec = articulation(hand, &damping);
        let mut sim = Sim::new(cfg, &spec, X_WH, &object).map_err(RunError::Sim)?;
        soft_pads(&mut sim, hand, &plan, &object)?;
        sim.set_object_kinematic(true);
        sim.set_joint_positions(&q0).map_err(RunError::Sim)?;
        let n = hand.joints.len();
        let Q_O = plan.reference_O;
        let nf = hand.fingers.len();
        let q_prev = q0.clone();
        Ok(Self {
            q_prev,
            tensions: vec![0.0; 4 * nf],
            sim,
            hand,
            plan,
            X_WH,
            controller,
            Q_O,
            size,
            last_tau: vec![0.0; n],
            step_limit: u64::MAX,
            budget: u64::MAX,
            phase: String::new(),
            tripped: false,
        })
    }

    /// Arms the watchdog: this execution may take `remaining` physics steps of a run whose
    /// budget is `budget` steps; the step that would exceed it fails with
    /// [`RunError::Execution`] naming the step, the phase and the budget.
    pub fn set_step_budget(&mut self, remaining: u64, budget: u64) {
        self.step_limit = self.sim.steps().saturating_add(remaining);
        self.budget = budget;
    }

    /// Whether the watchdog stopped this execution (its error must end the run: nothing may
    /// carry on past it).
    pub fn watchdog_tripped(&self) -> bool {
        self.tripped
    }

    /// Stops the execution: the run's budget is spent at `step`, in `phase` (the current
    /// phase if `None`).
    pub(super) fn watchdog_at(&mut self, step: u64, phase: Option<String>) -> RunError {
        self.tripped = true;
        RunError::Execution {
            step,
            reason: format!(
                "watchdog: the run's budget of {} physics steps (twice the scenario's \
                 longest protocols, Scenario::simulated_seconds / dt) is spent in phase `{}`: \
                 a phase did not end when its duration said",
                self.budget,
                phase.as_deref().unwrap_or(&self.phase)
            ),
        }
    }

    /// The simulator's step count this execution may not reach (the watchdog).
    pub(super) fn step_limit(&self) -> u64 {
        self.step_limit
    }

    /// Charges `steps` physics steps simulated on other forks of this execution (those that
    /// come before it on the timeline, `fork_each`) to the watchdog's budget.
    pub(super) fn charge(&mut self, steps: u64) {
        self.step_limit = self.step_limit.saturating_sub(steps);
    }

    /// Announces a protocol phase to the observer and remembers it for the watchdog.
    pub(super) fn phase(&mut self, obs: &mut dyn Observer, name: &str) {
        obs.phase(name, self.sim.steps(), self.sim.time());
        name.clone_into(&mut self.phase);
    }

    /// Contact wrench on the object about the (current) reference point, in the current O axes.
    pub fn wrench_O(&self) -> Wrench {
        let X = self.sim.object_pose();
        let Q_W = X * self.Q_O;
        let w = self.sim.object_contact_wrench(&Q_W);
        let r = X.rotation.inverse();
        Wrench::new(r * w.force, r * w.moment)
    }

    /// One physics step with the servo.
    ///
    /// In stiffness mode the controller ([`HandController`]) runs its law: at the servo rate the
    /// joint torque is distributed over each finger's four tendons (t ≥ t_min) and turned into
    /// motor positions `x = ℓ(θ) + t/k_t`, held until the next tick. Every physics step the
    /// series-elastic tendons give the tensions `k_t·max(0, x − ℓ(θ))` at the current posture,
    /// and the joints get `τ = Rᵀt − D'·θ̇`. A torque outside the tendons' reach is an
    /// execution failure (tendon saturated), not a silent clip.
    pub fn step(&mut self, obs: &mut dyn Observer) -> Result<(), RunError> {
        if self.sim.steps() >= self.step_limit {
            return Err(self.watchdog_at(self.sim.steps(), None));
        }
        let q = self.sim.joint_positions();
        let q_prev = std::mem::replace(&mut self.q_prev, q.clone());
        if self.controller.is_active() {
            self.stiffness_step(&q, &q_prev)?;
        }
        self.sim.step().map_err(|e| RunError::Execution {
            step: self.sim.steps(),
            reason: format!("simulation diverged: {e}"),
        })?;
        let links = self.sim.link_poses();
        let joints = self.sim.joint_positions();
        let contacts = self.sim.contacts();
        let tensions = self.tensions.clone();
        obs.step(&StepSample {
            step: self.sim.steps(),
            time: self.sim.time(),
            X_WO: self.sim.object_pose(),
            link_poses: &links,
            joints: &joints,
            torques: &self.last_tau,
            tensions: &tensions,
            contacts: &contacts,
            wrench_O: self.wrench_O(),
            reference_O: self.Q_O,
        });
        Ok(())
    }

    /// The stiffness-control part of a physics step: the controller's command for the measured
    /// joint angles `q` and rates (over the last step, from `q_prev`), applied as joint torques.
    /// A command the tendons cannot realise (saturated, slack) is an execution failure.
    fn stiffness_step(&mut self, q: &[f64], q_prev: &[f64]) -> Result<(), RunError> {
        let dt = self.sim.config().dt;
        let step = self.sim.steps();
        let fingers = &self.hand.fingers;
        let state = HandState {
            fingers: std::array::from_fn(|i| {
                let j = &fingers[i].joints;
                FingerState {
                    theta: Vector3::from_fn(|k, _| q[j[k]]),
                    theta_dot: Vector3::from_fn(|k, _| (q[j[k]] - q_prev[j[k]]) / dt),
                }
            }),
        };
        let cmd = match self.controller.update(step, &state)? {
            Actuation::Torques(cmd) => cmd,
            Actuation::Fault(fault) => {
                return Err(RunError::Execution {
                    step,
                    reason: fault.to_string(),
                });
            }
        };
        let mut tau = vec![0.0; q.len()];
        for (i, (f, fc)) in fingers.iter().zip(&cmd.fingers).enumerate() {
            for k in 0..3 {
                tau[f.joints[k]] = fc.torque[k];
            }
            for k in 0..4 {
                self.tensions[4 * i + k] = fc.tensions[k];
            }
        }
        self.last_tau.clone_from(&tau);
        self.sim.set_joint_torques(&tau).map_err(RunError::Sim)?;
        Ok(())
    }

    fn run_for(&mut self, seconds: f64, obs: &mut dyn Observer) -> Result<(), RunError> {
        let n = (seconds / self.sim.config().dt).round() as u64;
        for _ in 0..n {
            self.step(obs)?;
        }
        Ok(())
    }

    /// Executes approach, close, release and settle; returns the settle time, s.
    pub fn grasp(
        &mut self,
        quick: bool,
        release: bool,
        obs: &mut dyn Observer,
    ) -> Result<f64, RunError> {
        let dt = self.sim.config().dt;
        let (t_move, t_hold, t_ramp, t_settle) = if quick {
            (0.08, 0.02, 0.06, 0.05)
        } else {
            (0.15, 0.05, 0.1, 0.1)
        };
        self.phase(obs, "approach");
        let n = self.hand.joints.len();
        let mut from = vec![0.0; n];
        let mut to = vec![0.0; n];
        for f in &self.hand.fingers {
            let (approach, touch) = self
                .plan
                .postures(f.index)
                .ok_or(RunError::FingerNotPlanned { finger: f.index })?;
            for k in 0..3 {
                from[f.joints[k]] = approach[k];
                to[f.joints[k]] = touch[k];
            }
        }
        let (kp, kd) = (50.0, 0.5);
        let steps = (t_move / dt).round() as u64;
        for i in 0..=steps {
            let s = smoothstep(i as f64 / steps as f64);
            let target: Vec<f64> = from.iter().zip(&to).map(|(a, b)| a + (b - a) * s).collect();
            self.sim
                .set_joint_position_targets(&target, kp, kd)
                .map_err(RunError::Sim)?;
            self.step(obs)?;
        }
        self.run_for(t_hold, obs)?;
        self.phase(obs, "close");
        self.sim.clear_joint_position_targets();
        let steps = (t_ramp / dt).round() as u64;
        self.controller.grasp_at(self.sim.steps(), steps);
        for _ in 0..=steps {
            self.step(obs)?;
        }
        self.run_for(t_settle, obs)?;
        self.check_contacts("close")?;
        if !release {
            self.phase(obs, "hold");
            return Ok(0.0);
        }
        self.phase(obs, "release");
        let X0 = self.sim.object_pose();
        self.sim.set_object_kinematic(false);
        let t0 = self.sim.time();
        let max_t = if quick { 0.4 } else { 1.0 };
        let mut rest = Rest::new(&self.sim);
        while self.sim.time() - t0 < max_t {
            self.step(obs)?;
            let calm = rest.observe(&self.sim, dt);
            let X = self.sim.object_pose();
            let moved = (X.translation.vector - X0.translation.vector).norm();
            if moved > 0.1 * self.size {
                return Err(RunError::Execution {
                    step: self.sim.steps(),
                    reason: format!(
                        "object dropped: moved {:.1} mm from the fixture",
                        moved * 1e3
                    ),
                });
            }
            if calm >= REST_STEPS && self.sim.time() - t0 > 0.05 {
                break;
            }
        }
        let settle = self.sim.time() - t0;
        self.check_contacts("release")?;
        self.phase(obs, "hold");
        self.sim.set_object_kinematic(true);
        let X = self.sim.object_pose();
        self.sim.set_object_target_pose(&X).map_err(RunError::Sim)?;
        Ok(settle)
    }

    /// Checks that every finger touches its planned face.
    pub fn check_contacts(&self, phase: &str) -> Result<(), RunError> {
        let contacts = self.sim.contacts();
        let X = self.sim.object_pose();
        for pf in &self.plan.fingers {
            let tip = self.hand.fingers[pf.index].distal_link();
            let mine: Vec<_> = contacts
                .iter()
                .filter(|c| c.link == tip && c.normal_force > 0.0)
                .collect();
            if mine.is_empty() {
                return Err(RunError::Execution {
                    step: self.sim.steps(),
                    reason: format!(
                        "after {phase}: finger {} missed its face `{}` (no contact)",
                        pf.index, pf.face.0
                    ),
                });
            }
            let n_W = X.rotation * pf.contact.n.into_inner();
            if let Some(c) = mine.iter().find(|c| c.n_W.dot(&n_W) < 0.99) {
                return Err(RunError::Execution {
                    step: self.sim.steps(),
                    reason: format!(
                        "after {phase}: finger {} touches the object with normal {:?}, not its face `{}`",
                        pf.index,
                        c.n_W.into_inner().as_slice(),
                        pf.face.0
                    ),
                });
            }
        }
        Ok(())
    }

    /// Moves the held object to displacement `x` (about Q, O axes of the hold pose) along a
    /// smooth ramp from `x_from`.
    fn ramp_to(
        &mut self,
        X_hold: &Isometry3<f64>,
        x_from: &Vector6<f64>,
        x_to: &Vector6<f64>,
        t: f64,
        obs: &mut dyn Observer,
    ) -> Result<(), RunError> {
        let steps = (t / self.sim.config().dt).round().max(1.0) as u64;
        for i in 1..=steps {
            let s = smoothstep(i as f64 / steps as f64);
            let x = x_from + (x_to - x_from) * s;
            let X = super::model::displaced(X_hold, &self.Q_O, &x);
            self.sim.set_object_target_pose(&X).map_err(RunError::Sim)?;
            self.step(obs)?;
        }
        Ok(())
    }

    fn average_wrench(&mut self, t: f64, obs: &mut dyn Observer) -> Result<Vector6<f64>, RunError> {
        let steps = (t / self.sim.config().dt).round().max(1.0) as u64;
        let mut acc = Vector6::zeros();
        for _ in 0..steps {
            self.step(obs)?;
            acc += self.wrench_O().to_vector();
        }
        Ok(acc / steps as f64)
    }

    /// The stiffness protocol: ± ramps along each axis about Q, for each amplitude pair;
    /// central differences. Returns one K per amplitude pair and the loading/unloading
    /// hysteresis. Every (amplitude, axis) starts from the hold state on a fork of its own, on
    /// all cores (`harness::fork`); they come in that order on the timeline.
    #[allow(clippy::too_many_arguments)]
    pub fn measure_stiffness(
        &mut self,
        amplitudes: &[(f64, f64)],
        axes: &[usize],
        ramp: f64,
        settle: f64,
        average: f64,
        obs: &mut Continued<'_>,
    ) -> Result<(Vec<Matrix6<f64>>, f64), RunError> {
        let X_hold = self.sim.object_pose();
        let jobs: Vec<(usize, f64)> = amplitudes
            .iter()
            .flat_map(|&(at, ar)| axes.iter().map(move |&a| (a, if a < 3 { at } else { ar })))
            .collect();
        let ramps = self.fork_each(&jobs, obs, |ex, &(a, amp), obs| {
            ex.phase(obs, &format!("stiffness axis {a} ±{amp}"));
            ex.stiffness_ramps(&X_hold, a, amp, (ramp, settle, average), obs)
        })?;
        let mut hyst: f64 = 0.0;
        let Ks = (0..amplitudes.len())
            .map(|pair| {
                let mut K = Matrix6::zeros();
                for (j, &a) in axes.iter().enumerate() {
                    let (column, h) = &ramps[pair * axes.len() + j];
                    K.set_column(a, column);
                    hyst = hyst.max(*h);
                }
                K
            })
            .collect();
        Ok((Ks, hyst))
    }

    /// One axis of the stiffness protocol from the hold pose `X_hold`: the wrench averaged at
    /// rest, after a ramp to `+amp`, to `−amp` and back to rest (`times`: ramp, settle and
    /// average, s). Returns the column `−(w₊ − w₋)/(2·amp)` of K and the hysteresis
    /// `|w₁ − w₀| / |w₊ − w₋|`.
    fn stiffness_ramps(
        &mut self,
        X_hold: &Isometry3<f64>,
        a: usize,
        amp: f64,
        (ramp, settle, average): (f64, f64, f64),
        obs: &mut dyn Observer,
    ) -> Result<(Vector6<f64>, f64), RunError> {
        let zero = Vector6::zeros();
        let mut xp = Vector6::zeros();
        xp[a] = amp;
        let w0 = self.average_wrench(average, obs)?;
        self.ramp_to(X_hold, &zero, &xp, ramp, obs)?;
        self.run_for(settle, obs)?;
        let wp = self.average_wrench(average, obs)?;
        self.ramp_to(X_hold, &xp, &(-xp), 2.0 * ramp, obs)?;
        self.run_for(settle, obs)?;
        let wm = self.average_wrench(average, obs)?;
        self.ramp_to(X_hold, &(-xp), &zero, ramp, obs)?;
        self.run_for(settle, obs)?;
        let w1 = self.average_wrench(average, obs)?;
        let span = (wp - wm).norm().max(1e-300);
        Ok((-(wp - wm) / (2.0 * amp), (w1 - w0).norm() / span))
    }
}

/// Result of releasing the object from one displacement (the stability protocol).
#[derive(Debug, Clone)]
pub struct Release {
    /// Displacement along the axis at the end of the observation, m or rad.
    pub residual: f64,
    /// Time after release from which the displacement stays within 10% of the initial one, s.
    pub settle_time: Option<f64>,
    /// Whether the object came back within 10% and stayed.
    pub returned: bool,
    /// Largest net tangential slip of a fingertip over the free motion, m (a release beyond
    /// the stick region slides the fingers, and the object settles elsewhere).
    pub slip: f64,
    /// Largest |displacement along the axis| over the free motion, over the amplitude.
    pub peak_ratio: f64,
    /// How many times the displacement along the axis changed sign (crossed the hold pose).
    pub crossings: u32,
    /// The free motion: time since the release, s, and the displacement `x = (d, δ)` about Q
    /// from the hold pose, in hold-pose O axes, at every physics step.
    pub path: Vec<(f64, Vector6<f64>)>,
}

/// A released object that has moved this many times its release amplitude along the axis
/// has turned away: the observation ends there (the linear regime is long left) and the object
/// is held where it is instead of being brought back through a grasp it has left.
pub const TURNED_AWAY_RATIO: f64 = 20.0;

/// A free rotation beyond this (rad) from where the object was released ends the observation,
/// as a translation of a tenth of the object's size does: the fingers are far from their
/// faces' planned points.
pub const MAX_FREE_ROTATION_RAD: f64 = 0.5;

impl Execution<'_> {
    /// The displacement `x = (d, δ)` of the object about Q from the hold pose, in hold-pose O axes.
    pub fn displacement_from(&self, X_hold: &Isometry3<f64>) -> Vector6<f64> {
        let X = self.sim.object_pose();
        let rel = X_hold.inverse() * X;
        let delta = rel.rotation.scaled_axis();
        let d = (rel * self.Q_O) - self.Q_O;
        Vector6::new(d.x, d.y, d.z, delta.x, delta.y, delta.z)
    }

    /// The stability protocol along one axis: displace the held object by `amp` along `axis`
    /// about Q, release it (dynamic), watch for `observe` s (less if it turns away,
    /// [`TURNED_AWAY_RATIO`]), then hold it again and bring it back to the hold pose (or, if it
    /// turned away, hold it where it is). `note`, if not empty, is added to the phase's name
    /// (what the model predicts of this release).
    pub fn release_from(
        &mut self,
        axis: usize,
        amp: f64,
        observe: f64,
        note: &str,
        obs: &mut dyn Observer,
    ) -> Result<Release, RunError> {
        let X_hold = self.sim.object_pose();
        let note = if note.is_empty() {
            String::new()
        } else {
            format!(" ({note})")
        };
        self.phase(obs, &format!("stability axis {axis} {amp:+e}{note}"));
        let mut x = Vector6::zeros();
        x[axis] = amp;
        self.ramp_to(&X_hold, &Vector6::zeros(), &x, 0.05, obs)?;
        self.run_for(0.02, obs)?;
        self.sim.set_object_kinematic(false);
        let t0 = self.sim.time();
        let mut settle_time = None;
        let mut residual = amp;
        let tips: Vec<usize> = self.hand.fingers.iter().map(|f| f.distal_link()).collect();
        let mut slip_O = vec![Vector3::zeros(); tips.len()];
        let mut slip = 0.0f64;
        let mut peak = amp.abs();
        let mut crossings = 0;
        let mut path = vec![(0.0, self.displacement_from(&X_hold))];
        while self.sim.time() - t0 < observe {
            self.step(obs)?;
            self.accumulate_slip(&tips, &mut slip_O, 0.0);
            slip = slip_O.iter().fold(slip, |m, v| m.max(v.norm()));
            let moved = self.displacement_from(&X_hold);
            path.push((self.sim.time() - t0, moved));
            if moved[axis] * residual < 0.0 {
                crossings += 1;
            }
            residual = moved[axis];
            peak = peak.max(residual.abs());
            let inside = residual.abs() <= 0.1 * amp.abs();
            match (inside, settle_time) {
                (true, None) => settle_time = Some(self.sim.time() - t0),
                (false, Some(_)) => settle_time = None,
                _ => {}
            }
            // Farther from the hold pose than where it was released: a large release (thesis
            // Cor. 4.3) starts far from the hold pose, and may come back all the way.
            if moved.fixed_rows::<3>(0).norm() > x.fixed_rows::<3>(0).norm() + 0.1 * self.size
                || moved.fixed_rows::<3>(3).norm()
                    > x.fixed_rows::<3>(3).norm() + MAX_FREE_ROTATION_RAD
                || residual.abs() > TURNED_AWAY_RATIO * amp.abs()
            {
                break;
            }
        }
        let peak_ratio = peak / amp.abs();
        // Hold again where it is and, unless it turned away, bring it back to the hold pose.
        self.sim.set_object_kinematic(true);
        if peak_ratio < TURNED_AWAY_RATIO {
            let x_now = self.displacement_from(&X_hold);
            self.ramp_to(&X_hold, &x_now, &Vector6::zeros(), 0.05, obs)?;
        } else {
            let X = self.sim.object_pose();
            self.sim.set_object_target_pose(&X).map_err(RunError::Sim)?;
        }
        self.run_for(0.02, obs)?;
        Ok(Release {
            residual,
            settle_time,
            returned: settle_time.is_some(),
            slip,
            peak_ratio,
            crossings,
            path,
        })
    }
}

/// A free object is at rest after this many consecutive calm steps ([`Rest`]).
const REST_STEPS: u32 = 20;

/// The rest criterion of a free object on the grasp: every joint slower than 1e-4 rad/s and
/// the object slower than 1e-5 m/s and 1e-3 rad/s. Joint rates come from the pose history
/// (the solver's reported link velocities carry its stabilization bias and are not the rate of
/// the joint angles).
struct Rest {
    q_prev: Vec<f64>,
    calm: u32,
}

impl Rest {
    fn new(sim: &Sim) -> Self {
        Self {
            q_prev: sim.joint_positions(),
            calm: 0,
        }
    }

    /// After a physics step of `dt` s: the number of consecutive calm steps so far.
    fn observe(&mut self, sim: &Sim, dt: f64) -> u32 {
        let q = sim.joint_positions();
        let qmax = q
            .iter()
            .zip(&self.q_prev)
            .fold(0.0f64, |a, (x, y)| a.max(((x - y) / dt).abs()));
        self.q_prev = q;
        let v = sim.object_velocity();
        if qmax < 1e-4 && v.translation.norm() < 1e-5 && v.rotation.norm() < 1e-3 {
            self.calm += 1;
        } else {
            self.calm = 0;
        }
        self.calm
    }
}

/// How long the unloading after a slip takes, s: the external force falls to zero smoothly.
pub const UNLOAD_S: f64 = 0.05;

/// Longest wait for the object to come to rest after the unloading, s.
pub const UNLOAD_SETTLE_MAX_S: f64 = 0.5;

/// How the slipped grasp came to rest once the load was removed ([`Execution::unload`]; the
/// object is then held where it rests, `sim.object_pose()`).
#[derive(Debug, Clone)]
pub struct Unloaded {
    /// Time from the end of the unloading to rest, s; `None` if it did not come to rest within
    /// [`UNLOAD_SETTLE_MAX_S`].
    pub settle_s: Option<f64>,
}

impl Execution<'_> {
    /// After a slip: the external force `F_O` (through `com_O`) falls smoothly to zero over
    /// [`UNLOAD_S`] with the object free, which then comes to rest (every joint slower than
    /// 1e-4 rad/s, the object slower than 1e-5 m/s and 1e-3 rad/s, for 20 steps, as after the
    /// grasp's release) or not within [`UNLOAD_SETTLE_MAX_S`]; it is then held where it is.
    pub fn unload(
        &mut self,
        F_O: &Vector3<f64>,
        com_O: &Point3<f64>,
        X_hold: &Isometry3<f64>,
        obs: &mut dyn Observer,
    ) -> Result<Unloaded, RunError> {
        self.phase(obs, "slip unload");
        let dt = self.sim.config().dt;
        let steps = (UNLOAD_S / dt).round().max(1.0) as u64;
        for i in 1..=steps {
            let s = 1.0 - smoothstep(i as f64 / steps as f64);
            self.push_step(&(F_O * s), &Vector3::zeros(), com_O, obs)?;
        }
        self.phase(obs, "slip rest");
        let t0 = self.sim.time();
        let mut settle_s = None;
        let mut rest = Rest::new(&self.sim);
        while self.sim.time() - t0 < UNLOAD_SETTLE_MAX_S {
            self.step(obs)?;
            let calm = rest.observe(&self.sim, dt);
            let moved =
                (self.sim.object_pose().translation.vector - X_hold.translation.vector).norm();
            if moved > 0.1 * self.size {
                break;
            }
            if calm >= REST_STEPS {
                settle_s = Some(self.sim.time() - t0);
                break;
            }
        }
        self.sim.set_object_kinematic(true);
        let X_WO = self.sim.object_pose();
        self.sim
            .set_object_target_pose(&X_WO)
            .map_err(RunError::Sim)?;
        Ok(Unloaded { settle_s })
    }

    /// The potential energy of the hand's virtual springs, J: the stiffness law's
    /// `Σ ½ (θ_d − θ)ᵀ K_θ (θ_d − θ)` over the grasping fingers (the springs of §3.2.3 realized
    /// in joint space; the tendons' and contacts' own compliance and the parked fingers left
    /// out).
    pub fn spring_energy(&self) -> f64 {
        let q = self.sim.joint_positions();
        self.plan
            .fingers
            .iter()
            .map(|pf| {
                let j = &self.hand.fingers[pf.index].joints;
                let d = pf.theta_d - Vector3::from_fn(|k, _| q[j[k]]);
                0.5 * (d.transpose() * pf.K_theta * d)[0]
            })
            .sum()
    }

    /// Per grasping finger (contact order), the mean point of its fingertip's contacts with the
    /// object, in O (`None` when it touches nothing).
    pub fn contact_points_O(&self) -> Vec<Option<Point3<f64>>> {
        let X_OW = self.sim.object_pose().inverse();
        let contacts = self.sim.contacts();
        self.plan
            .fingers
            .iter()
            .map(|pf| {
                let f = &self.hand.fingers[pf.index];
                let pts: Vec<Vector3<f64>> = contacts
                    .iter()
                    .filter(|c| c.link == f.distal_link() && c.normal_force > 0.0)
                    .map(|c| (X_OW * c.p_W).coords)
                    .collect();
                (!pts.is_empty())
                    .then(|| Point3::from(pts.iter().sum::<Vector3<f64>>() / pts.len() as f64))
            })
            .collect()
    }
}

/// Result of the slip protocol in one direction.
#[derive(Debug, Clone)]
pub struct SlipRun {
    /// External force magnitude when the first finger slipped, N.
    pub onset: Option<f64>,
    /// That finger.
    pub finger: Option<usize>,
    /// Net tangential slip per finger (norm of the integrated tangential velocity, in O), m.
    pub slip: Vec<f64>,
    /// Largest |f_t|/(μ f_n) per finger.
    pub max_ratio: Vec<f64>,
    /// After the onset, with the onset force held: per finger, where it sticks again.
    pub after: Option<Vec<SlipAfter>>,
    /// After the hold, with `unload`: where the grasp came to rest without the load.
    pub unloaded: Option<Unloaded>,
    /// External force and finger of the first loss of contact during the ramp (a finger with
    /// contact at the start has none for `LOSS_STEPS` steps), if any before the onset.
    pub contact_loss: Option<(f64, usize)>,
    /// Per finger, the net tangential motion during the ramp (up to the onset) while its
    /// friction was inside the cone (`< SLIP_RATIO`): the contact solver's creep of a sticking
    /// contact, m.
    pub creep: Vec<f64>,
}

/// One finger after a slip onset, with the onset force held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipAfter {
    /// Net tangential slip at the end of the hold, m.
    pub slip_m: f64,
    /// Whether it stopped sliding (net slip changed by less than `SLIP_ONSET_M / 10` over the
    /// last 20 ms).
    pub stuck: bool,
}

/// `|(d, L·δ)|`: a displacement's size with rotations weighted by the length `L`, m.
pub fn scaled_norm(x: &Vector6<f64>, L: f64) -> f64 {
    (x.fixed_rows::<3>(0).norm_squared() + L * L * x.fixed_rows::<3>(3).norm_squared()).sqrt()
}

impl Execution<'_> {
    /// One physics step with the wrench (`force_O` through `com_O`, `moment_O`; O axes, N and
    /// N·m) applied to the object; a zero wrench applies nothing.
    fn push_step(
        &mut self,
        force_O: &Vector3<f64>,
        moment_O: &Vector3<f64>,
        com_O: &Point3<f64>,
        obs: &mut dyn Observer,
    ) -> Result<(), RunError> {
        if force_O.norm_squared() + moment_O.norm_squared() > 0.0 {
            let X = self.sim.object_pose();
            let w = Wrench::new(X.rotation * force_O, X.rotation * moment_O);
            self.sim
                .apply_object_wrench(&w, &(X * com_O))
                .map_err(RunError::Sim)?;
        }
        self.step(obs)
    }

    /// Adds the last step's tangential slip of each fingertip (`tips[i]`) to `slip_O[i]`, in O:
    /// the net slip is the tangential velocity's vector integral (integrating its magnitude
    /// would also count the solver's jitter, which goes back and forth). Returns, per finger,
    /// `None` when its tip does not press on the object (no contact with f_n > 1e-9 N), else the
    /// largest current `|f_t| / (μ f_n)` of its contacts (`∞` for μ = 0: any motion slides).
    pub(super) fn accumulate_slip(
        &self,
        tips: &[usize],
        slip_O: &mut [Vector3<f64>],
        mu: f64,
    ) -> Vec<Option<f64>> {
        let dt = self.sim.config().dt;
        let R_OW = self.sim.object_pose().rotation.inverse();
        let mut state = vec![None; tips.len()];
        for c in self.sim.contacts() {
            let Some(i) = tips.iter().position(|t| *t == c.link) else {
                continue;
            };
            slip_O[i] += R_OW * c.sliding_velocity_W * dt;
            if c.normal_force > 1e-9 {
                let r = if mu > 0.0 {
                    c.tangential_force / (mu * c.normal_force)
                } else {
                    f64::INFINITY
                };
                state[i] = Some(state[i].map_or(r, |x: f64| x.max(r)));
            }
        }
        state
    }
}

/// A finger has slipped once its net tangential slip while at the cone's edge exceeds this,
/// m …
pub const SLIP_ONSET_M: f64 = 2e-6;

/// … while its friction is at the cone's edge: `|f_t| ≥ SLIP_RATIO·μ f_n` (sliding contacts
/// of the cube sit at 0.999).
pub const SLIP_RATIO: f64 = 0.95;

/// A finger has lost contact once it has had no contact for this many consecutive steps
/// (the force recorded is the one at the first of them).
pub const LOSS_STEPS: usize = 5;

/// Largest creep of a sticking contact during the slip ramp before the run fails, m (`cube`
/// at 5 N/s: 1.2 µm; 4.8 µm at 20 N/s, 12.5 µm at 50 N/s).
pub const CREEP_MAX_M: f64 = 10e-6;

impl Execution<'_> {
    /// The slip protocol: release the object and push it through its centre of mass with a force
    /// ramping at `rate` N/s along `dir_O` (unit, O axes) until a finger slips or `max_force`;
    /// after an onset, hold that force for `hold` s to see where the fingers stick again; then
    /// hold the object again and bring it back.
    #[allow(clippy::too_many_arguments)]
    pub fn slip_ramp(
        &mut self,
        dir_O: &Vector3<f64>,
        com_O: &Point3<f64>,
        rate: f64,
        max_force: f64,
        mu: f64,
        hold: f64,
        unload: bool,
        obs: &mut dyn Observer,
    ) -> Result<SlipRun, RunError> {
        let X_hold = self.sim.object_pose();
        self.phase(obs, "slip ramp");
        let dt = self.sim.config().dt;
        let n = self.hand.fingers.len();
        let tips: Vec<usize> = self.hand.fingers.iter().map(|f| f.distal_link()).collect();
        let mut slip = vec![0.0; n];
        let mut slip_O = vec![Vector3::zeros(); n];
        let mut max_ratio = vec![0.0f64; n];
        let (mut onset, mut finger) = (None, None);
        // Net slip while at the cone's edge, and the net slip at the previous step.
        let mut edge_O = vec![Vector3::zeros(); n];
        let mut last_O = vec![Vector3::zeros(); n];
        // Contact loss: fingers touching at the start, and for how many steps each has not.
        // (The slip added to the scratch vector is discarded: only who touches matters.)
        let touching0: Vec<bool> = self
            .accumulate_slip(&tips, &mut vec![Vector3::zeros(); n], mu)
            .iter()
            .map(Option::is_some)
            .collect();
        let mut apart = vec![0usize; n];
        let mut loss_force = vec![0.0f64; n];
        let mut contact_loss = None;
        self.sim.set_object_kinematic(false);
        let t0 = self.sim.time();
        loop {
            let f = rate * (self.sim.time() - t0);
            if f > max_force {
                break;
            }
            self.push_step(&(dir_O * f), &Vector3::zeros(), com_O, obs)?;
            let state = self.accumulate_slip(&tips, &mut slip_O, mu);
            for (s, v) in slip.iter_mut().zip(&slip_O) {
                *s = v.norm();
            }
            // Coulomb slip is sliding at the cone's edge. The solver's creep of a sticking
            // contact under fast loading also moves the points (about 2e-4 m/s at 20 N/s on
            // the cube, at |f_t|/(μ f_n) = 0.25), so the onset counts only the motion while at
            // the edge.
            for i in 0..n {
                if mu > 0.0
                    && let Some(r) = state[i]
                {
                    max_ratio[i] = max_ratio[i].max(r);
                }
                if touching0[i] && state[i].is_none() {
                    if apart[i] == 0 {
                        loss_force[i] = f;
                    }
                    apart[i] += 1;
                    if apart[i] == LOSS_STEPS && contact_loss.is_none() {
                        contact_loss = Some((loss_force[i], i));
                    }
                } else {
                    apart[i] = 0;
                }
            }
            for i in 0..n {
                if state[i].is_some_and(|r| r >= SLIP_RATIO) {
                    edge_O[i] += slip_O[i] - last_O[i];
                }
                last_O[i] = slip_O[i];
            }
            if let Some(i) = (0..n).find(|&i| edge_O[i].norm() > SLIP_ONSET_M) {
                onset = Some(f);
                finger = Some(i);
                break;
            }
            let moved =
                (self.sim.object_pose().translation.vector - X_hold.translation.vector).norm();
            if moved > 0.1 * self.size {
                break;
            }
        }
        let creep: Vec<f64> = (0..n).map(|i| (last_O[i] - edge_O[i]).norm()).collect();
        // Where the fingers stick again: after the onset, hold the onset force for `hold` s and
        // keep integrating. A finger has stuck again when its net slip moved less than
        // SLIP_ONSET_M / 10 over the last 20 ms.
        let mut after = None;
        if let Some(f_on) = onset {
            self.phase(obs, "slip hold");
            let steps = (hold / dt).round().max(1.0) as usize;
            let window = ((0.02 / dt).round() as usize).clamp(1, steps);
            let mut history: Vec<Vec<Vector3<f64>>> = Vec::with_capacity(steps);
            for _ in 0..steps {
                self.push_step(&(dir_O * f_on), &Vector3::zeros(), com_O, obs)?;
                self.accumulate_slip(&tips, &mut slip_O, 0.0);
                history.push(slip_O.clone());
                let moved =
                    (self.sim.object_pose().translation.vector - X_hold.translation.vector).norm();
                if moved > 0.1 * self.size {
                    break;
                }
            }
            let last = history.last().cloned().unwrap_or_else(|| slip_O.clone());
            let before = history
                .len()
                .checked_sub(window + 1)
                .map_or_else(|| last.clone(), |k| history[k].clone());
            after = Some(
                (0..n)
                    .map(|i| SlipAfter {
                        slip_m: last[i].norm(),
                        stuck: (last[i] - before[i]).norm() < SLIP_ONSET_M / 10.0,
                    })
                    .collect(),
            );
        }
        let mut unloaded = None;
        if let (true, Some(f_on)) = (unload, onset) {
            unloaded = Some(self.unload(&(dir_O * f_on), com_O, &X_hold, obs)?);
        } else {
            self.sim.set_object_kinematic(true);
            let x_now = self.displacement_from(&X_hold);
            self.ramp_to(&X_hold, &x_now, &Vector6::zeros(), 0.05, obs)?;
        }
        Ok(SlipRun {
            onset,
            finger,
            slip,
            max_ratio,
            after,
            creep,
            contact_loss,
            unloaded,
        })
    }
}

/// The response to one disturbance.
#[derive(Debug, Clone)]
pub struct Response {
    /// Largest translation of Q from the hold pose, m.
    pub peak: f64,
    /// Largest rotation from the hold pose, rad.
    pub peak_rotation: f64,
    /// Displacement `(d, δ)` of Q from the hold pose at the end, m and rad.
    pub last: Vector6<f64>,
    /// Time until the motion stays within 10% of its peak about its final value, s (the
    /// displacement measured as `|(d, L·δ)|` with L the object size).
    pub settle_time: Option<f64>,
}

impl Execution<'_> {
    /// Releases the object and disturbs it with the wrench `(force_O, moment_O)` (O axes, the
    /// force through `com_O`): for the whole observation, or as an impulse (N·s, N·m·s) over the
    /// first step only; then holds it again and brings it back.
    #[allow(clippy::too_many_arguments)]
    pub fn disturb(
        &mut self,
        force_O: &Vector3<f64>,
        moment_O: &Vector3<f64>,
        com_O: &Point3<f64>,
        impulse: bool,
        observe: f64,
        obs: &mut dyn Observer,
    ) -> Result<Response, RunError> {
        let X_hold = self.sim.object_pose();
        let dt = self.sim.config().dt;
        self.phase(
            obs,
            if impulse {
                "disturbance impulse"
            } else {
                "disturbance sustained"
            },
        );
        self.sim.set_object_kinematic(false);
        let t0 = self.sim.time();
        let mut history = Vec::new();
        let mut first = true;
        let L = self.size;
        let scaled = |x: &Vector6<f64>| scaled_norm(x, L);
        while self.sim.time() - t0 < observe {
            let scale = match (impulse, first) {
                (true, true) => 1.0 / dt,
                (true, false) => 0.0,
                (false, _) => 1.0,
            };
            first = false;
            self.push_step(&(force_O * scale), &(moment_O * scale), com_O, obs)?;
            let x = self.displacement_from(&X_hold);
            history.push((self.sim.time() - t0, x));
            if x.fixed_rows::<3>(0).norm() > 0.1 * self.size {
                break;
            }
        }
        let last = history.last().map_or(Vector6::zeros(), |h| h.1);
        let peak = history
            .iter()
            .map(|h| h.1.fixed_rows::<3>(0).norm())
            .fold(0.0, f64::max);
        let peak_rotation = history
            .iter()
            .map(|h| h.1.fixed_rows::<3>(3).norm())
            .fold(0.0, f64::max);
        let band = 0.1
            * history
                .iter()
                .map(|h| scaled(&h.1))
                .fold(0.0, f64::max)
                .max(1e-15);
        let settle_time = history
            .iter()
            .rposition(|h| scaled(&(h.1 - last)) > band)
            .map(|i| history.get(i + 1).map_or(observe, |h| h.0))
            .or(Some(0.0))
            .filter(|t| *t < observe);
        self.sim.set_object_kinematic(true);
        let x_now = self.displacement_from(&X_hold);
        self.ramp_to(&X_hold, &x_now, &Vector6::zeros(), 0.05, obs)?;
        self.run_for(0.02, obs)?;
        Ok(Response {
            peak,
            peak_rotation,
            last,
            settle_time,
        })
    }
}

/// One trial of the servo-limit protocol ([`Execution::servo_trial`]).
#[derive(Debug, Clone)]
pub struct ServoTrial {
    /// The factor on the joint stiffness.
    pub factor: f64,
    /// Whether the loop stayed stable: the kicked motion did not grow and nothing failed.
    pub stable: bool,
    /// The largest joint speed over the last third of the window against the middle third
    /// (above 1: growing).
    pub growth: f64,
    /// Why the execution stopped, if it did (saturated or slack tendons, the object lost).
    pub stopped: Option<String>,
}

/// The fewest servo periods a servo-limit trial watches.
pub const SERVO_TRIAL_TICKS: u64 = 30;

impl Execution<'_> {
    /// The servo-limit trial (thesis §3.4.2): the object released, every finger's joint
    /// stiffness scaled by `factor` (damping and force unchanged,
    /// [`HandController::rescale_stiffness`]), the object kicked by the impulse `impulse_W`
    /// (N·s, world axes) at its centre of mass `com_O`, and the joints watched for `observe` s
    /// (at least [`SERVO_TRIAL_TICKS`] servo periods). The loop is unstable
    /// when the motion grows (the joints' peak speed over the last third above the middle
    /// third's) or the
    /// execution stops (the tendons saturate or go slack, the object is lost). The middle third of
    /// the window is compared with the last, after the kick's fast transients. This execution is
    /// spent afterwards: the next trial needs a fresh grasp.
    pub fn servo_trial(
        &mut self,
        factor: f64,
        impulse_W: &Vector3<f64>,
        com_O: &Point3<f64>,
        observe: f64,
        obs: &mut dyn Observer,
    ) -> Result<ServoTrial, RunError> {
        self.phase(obs, &format!("servo limit ×{factor:.3}"));
        self.sim.set_object_kinematic(false);
        let q0 = self.sim.joint_positions();
        let theta: [Vector3<f64>; 3] = std::array::from_fn(|i| {
            let j = &self.hand.fingers[i].joints;
            Vector3::from_fn(|k, _| q0[j[k]])
        });
        let step = self.sim.steps();
        self.controller.rescale_stiffness(step, factor, &theta)?;
        let dt = self.sim.config().dt;
        // At least SERVO_TRIAL_TICKS servo periods: a slow loop near its limit changes little
        // per period.
        let ticks = (SERVO_TRIAL_TICKS * self.controller.steps_per_tick()) as usize;
        let n = ((observe / dt).round() as usize).max(ticks).max(3);
        let mut dev = Vec::with_capacity(n);
        let mut prev = q0.clone();
        let mut stopped = None;
        for k in 0..n {
            let f_O = if k == 0 {
                self.sim.object_pose().rotation.inverse() * impulse_W / dt
            } else {
                Vector3::zeros()
            };
            let r = self.push_step(&f_O, &Vector3::zeros(), com_O, obs);
            if let Err(e) = r {
                if self.tripped {
                    return Err(e);
                }
                stopped = Some(e.to_string());
                break;
            }
            // The joints' speed: it decays to zero in a stable loop even when the kick moved
            // the equilibrium (a slip, the object's weight), and grows in an unstable one.
            let q = self.sim.joint_positions();
            let d = q
                .iter()
                .zip(&prev)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / dt;
            prev = q;
            dev.push(d);
        }
        // The middle third against the last: the kick's fast transients have died out by then,
        // and what remains is the slowest (or the growing) mode of the sampled loop.
        let third = (dev.len() / 3).max(1);
        let peak = |s: &[f64]| s.iter().copied().fold(0.0, f64::max);
        let growth = if dev.len() >= 3 {
            peak(&dev[dev.len() - third..]) / peak(&dev[third..2 * third]).max(1e-300)
        } else {
            f64::INFINITY
        };
        Ok(ServoTrial {
            factor,
            stable: stopped.is_none() && growth <= 1.0,
            growth,
            stopped,
        })
    }
}

pub use crate::hand::smoothstep;

/// The object's simulator description.
pub fn object_spec(object: &super::setup::Object, mass: f64, X_WO: Isometry3<f64>) -> ObjectSpec {
    let density = mass / object.volume;
    ObjectSpec {
        vertices_O: object
            .poly
            .vertices()
            .iter()
            .map(|v| Point3::from(*v))
            .collect(),
        X_WO,
        mass,
        com_O: object.com,
        inertia_O: object.unit_inertia * density,
        pieces_O: object.pieces.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records the stamps it is given.
    #[derive(Default)]
    struct Stamps(Vec<(String, u64, f64)>);

    impl Observer for Stamps {
        fn phase(&mut self, name: &str, step: u64, time: f64) {
            self.0.push((name.into(), step, time));
        }
        #[allow(non_snake_case)]
        fn fixture(&mut self, name: &str, step: u64, time: f64, _X_WF: Option<&Isometry3<f64>>) {
            self.0.push((name.into(), step, time));
        }
    }

    /// Two grasps, each from step 0: the second starts where the first ended, and what comes
    /// within a timeline keeps its own spacing.
    #[test]
    fn sequenced_timelines_follow_each_other() {
        let mut tape = Stamps::default();
        {
            let mut seq = Sequenced::new(&mut tape);
            seq.phase("a approach", 0, 0.0);
            seq.fixture("hole", 30, 0.03, None);
            seq.phase("a hold", 50, 0.05);
            seq.phase("b approach", 0, 0.0);
            seq.fixture("hole", 20, 0.02, None);
            seq.phase("c approach", 0, 0.0);
        }
        let got: Vec<(u64, f64)> = tape.0.iter().map(|(_, s, t)| (*s, *t)).collect();
        assert_eq!(
            got,
            [
                (0, 0.0),
                (30, 0.03),
                (50, 0.05),
                (50, 0.05),
                (70, 0.07),
                (70, 0.07)
            ]
        );
    }
}
