//! The hand's servo controller: joint stiffness control for the grasp (`grasp-at`, the command
//! of thesis §3.4.2, Fig. 3.12) at a configurable servo rate with zero-order hold, driving the
//! hand's series-elastic tendons, with modal joint damping at the physics rate. This is the one
//! control law of the crate: the harness executes it in the simulator (`harness::run`), and the
//! tests below execute it against a rigid-body model of the free fingers. The approach
//! (`move-fingers-to`) is not part of it: the simulator's own joint position servo moves the
//! fingers there.
//!
//! # What the simulator provides and receives
//! Each physics step (index `step`, Δt = [`ControllerConfig::dt`]) the simulator calls
//! [`HandController::update`] with the measured state of every finger ([`HandState`]: joint
//! angles θ, rad, and rates θ̇, rad/s, ordered as [`super::Finger::joints`]) and applies the
//! joint torques [`FingerCommand::torque`] it returns. It also gives the joints the implicit
//! dampers of [`HandController::implicit_damping`] (the diagonal share of the damping below).
//! The controller is pure: state in, command out; nothing in it knows the simulator.
//!
//! # The law (per finger, τ in N·m on the joints)
//! - **Servo tick** — every `max(1, round(1/(servo_rate_hz·Δt)))` physics steps from the switch
//!   to stiffness control ([`HandController::grasp_at`]): `τ = K_θ(θ_s − θ) + τ_g(θ)`, with the
//!   set point `θ_s = θ_touch + (θ_d − θ_touch)·b` ramped by `b = smoothstep(s / ramp)` over the
//!   first `ramp` physics steps `s` (so the torque at the switch is exactly `τ_g`), and the
//!   gravity compensation `τ_g = −Σ J_ckᵀ·m_k·g` (g in H). τ is distributed over the four
//!   tendons ([`super::TensionDistributor`], from the last tick's tensions `t_pre`, t ≥ t_min)
//!   and realised as the motor positions `x = ℓ(θ) + t/k_t`, held until the next tick
//!   (zero-order hold).
//! - **Physics step** — the series-elastic tendons pull with `t = k_t·max(0, x − ℓ(θ))` at the
//!   current posture, and the joints get `τ = Rᵀt − D'·θ̇`.
//! - **Damping** — each finger's modal damping D ([`super::damping::modal_damping`]) is split
//!   ([`super::damping::split_damping`]) into the largest diagonal share, which the joints apply
//!   implicitly, and a coupled remainder, applied every physics step through the discrete-time
//!   filter `D' = D(I + Δt·M⁻¹D)⁻¹` ([`super::damping::discrete_damper`]) so it cannot overshoot.
//!
//! A torque outside the tendons' reach (saturated) or a tendon that goes slack between ticks
//! cannot be realised: [`HandController::update`] answers it with a [`ControlFault`], not a
//! silent clip.
//!
//! # Servo rate (thesis §3.4.2: "high stiffness requires faster servo rates")
//! The stiffness term is sampled and held: it needs `ω_max·T` well below 2, with
//! `ω_max = √λ_max(M⁻¹·K_θ)` and T the servo period ([`HandController::servo_margins`]). The
//! damper runs at the physics rate, and its filter keeps `λ_max(M⁻¹·D')·Δt` below 1.

use nalgebra::{Matrix3, Vector3, Vector4};

use super::damping::{discrete_damper, split_damping};
use super::kinematics::IkSolution;
use super::model::{Finger, HandModel};
use super::stiffness_map::{JointStiffness, TendonBound, tendon_bound};
use super::tendons::TendonRouting;
use super::tension::{TensionDistributor, TensionOutcome};
use super::{HandError, check_finite3, check_finite33};

/// Controller rates and gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Servo rate, Hz, in [50, 1000] (the Stanford/JPL hand ran 50 Hz stiffness loops and
    /// 1 kHz position loops, thesis §3.4.2).
    pub servo_rate_hz: f64,
    /// Physics step Δt, s (the rate of the tendons and of the damper).
    pub dt: f64,
    /// Gravity in H, m/s² (zero vector: no gravity compensation).
    pub gravity: Vector3<f64>,
}

impl Default for ControllerConfig {
    /// 1 kHz servo on a 1 kHz physics step (the scenario defaults), g = −9.81 m/s² along H's z
    /// (palm up).
    fn default() -> Self {
        Self {
            servo_rate_hz: 1000.0,
            dt: 1e-3,
            gravity: Vector3::new(0.0, 0.0, -9.81),
        }
    }
}

/// One finger's stiffness law: what [`HandController::grasp_at`] executes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerLaw {
    /// Joint stiffness K_θ, N·m/rad.
    pub K_theta: Matrix3<f64>,
    /// Set point at the start of the ramp (the touch posture), rad.
    pub theta_touch: Vector3<f64>,
    /// Final set point θ_d, rad (may lie beyond the touch posture, inside the object).
    pub theta_d: Vector3<f64>,
    /// Modal joint damping D, N·m·s/rad (symmetric PSD; see [`super::damping::modal_damping`]).
    pub damping: Matrix3<f64>,
    /// Joint-space mass matrix M the damper's discrete-time filter is designed for, kg·m².
    pub mass: Matrix3<f64>,
}

/// Measured state of one finger.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FingerState {
    /// Joint angles, rad.
    pub theta: Vector3<f64>,
    /// Joint rates, rad/s.
    pub theta_dot: Vector3<f64>,
}

/// Measured state of the hand.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HandState {
    /// Per finger.
    pub fingers: [FingerState; 3],
}

/// The active control mode (all fingers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlMode {
    /// No torque: the fingers are moved by the simulator's joint position servo (the approach).
    Passive,
    /// Joint stiffness control (`grasp-at`).
    Stiffness {
        /// Physics step of the switch (the first servo tick).
        start: u64,
        /// Physics steps of the set-point ramp from the touch posture to θ_d (0: immediate).
        ramp_steps: u64,
    },
}

/// The command for one finger.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FingerCommand {
    /// Torque the law asked for at the last servo tick, N·m.
    pub torque_requested: Vector3<f64>,
    /// Tendon tensions distributed at the last servo tick (the next tick's `t_pre`), N.
    pub tensions_commanded: Vector4<f64>,
    /// Motor positions held since the last servo tick, m.
    pub motor_positions: Vector4<f64>,
    /// Series-elastic tendon tensions at the current posture, `k_t·max(0, x − ℓ(θ))`, N.
    pub tensions: Vector4<f64>,
    /// Joint torque to apply this physics step, `Rᵀt − D'·θ̇`, N·m.
    pub torque: Vector3<f64>,
}

/// The command for the hand.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HandCommand {
    /// Physics step of the last servo tick.
    pub tick_step: u64,
    /// Servo ticks so far.
    pub ticks: u64,
    /// Per finger.
    pub fingers: [FingerCommand; 3],
}

/// Why the law could not be realised by the tendons.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlFault {
    /// At a servo tick, the requested torque is outside the tendons' reach.
    Saturated {
        /// Finger index.
        finger: usize,
        /// Torque requested, N·m.
        requested: Vector3<f64>,
        /// Nearest torque the tendons deliver within their bounds, N·m.
        achieved: Vector3<f64>,
        /// Lower tension bound, N.
        t_min: f64,
        /// Upper tension bound, N.
        t_max: f64,
    },
    /// Between servo ticks a tendon went slack (zero tension: the finger moved faster than the
    /// servo tracks it) and lost the joint torque it carried.
    Slack {
        /// Finger index.
        finger: usize,
        /// Tendon index.
        tendon: usize,
        /// Its tension at the last servo tick, N.
        commanded: f64,
        /// Its tension now, N.
        now: f64,
    },
}

impl std::fmt::Display for ControlFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Saturated {
                finger,
                requested,
                achieved,
                t_min,
                t_max,
            } => write!(
                f,
                "finger {finger}: tendons saturated: joint torque {:?} N·m requested, {:?} reachable within [{}, {}] N",
                requested.as_slice(),
                achieved.as_slice(),
                t_min,
                t_max
            ),
            Self::Slack {
                finger,
                tendon,
                commanded,
                now,
            } => write!(
                f,
                "finger {finger}: tendon {tendon} went slack (commanded {commanded:.3} N at the last servo tick, {now} N now)"
            ),
        }
    }
}

/// What one physics step of the controller produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Actuation<'a> {
    /// The torques to apply.
    Torques(&'a HandCommand),
    /// The law cannot be realised (the execution fails).
    Fault(ControlFault),
}

/// The C¹ ramp `3s² − 2s³` of `s` clamped to [0, 1]: the set-point blend (and the harness's
/// object and approach ramps).
pub fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// One finger's grasp target: where to touch, how hard, how stiff.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerGrasp {
    /// Grasp point on the object's face, m, in H.
    pub p: Vector3<f64>,
    /// Outward unit normal of the face at p, in H.
    pub n: Vector3<f64>,
    /// Force the finger exerts on the object at equilibrium, N, in H (e.g. −f_n·n + friction).
    pub f: Vector3<f64>,
    /// Desired Cartesian stiffness of the fingertip material point in contact, N/m, in H.
    pub K_F: Matrix3<f64>,
}

/// Everything the controller needs to execute one finger's grasp (thesis Fig. 3.12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerGraspPlan {
    /// Approach posture (tip backed off along the normal): end of position control.
    pub approach: IkSolution,
    /// Contact posture (tip tangent to the face at p).
    pub contact: IkSolution,
    /// Joint stiffness at the contact posture (with the geometric term).
    pub stiffness: JointStiffness,
    /// Stiffness-control set point: `K_θ·(θ_d − θ_contact) = Jᵀ·f`.
    pub theta_d: Vector3<f64>,
    /// The request against the passive tendon stiffness.
    pub tendon_bound: TendonBound,
}

/// Plan one finger's grasp: IK to the approach and contact points, joint stiffness with the
/// geometric term, set point, tendon bound.
///
/// # Errors
/// IK errors (naming finger and joint), singular postures, bad input.
pub fn plan_finger_grasp(
    finger: &Finger,
    routing: &TendonRouting,
    grasp: &FingerGrasp,
    backoff: f64,
) -> Result<FingerGraspPlan, HandError> {
    let approach = finger.ik_tangent(&grasp.p, &grasp.n, backoff)?;
    let contact = finger.ik_tangent(&grasp.p, &grasp.n, 0.0)?;
    let stiffness =
        finger.joint_stiffness(&contact.theta, &contact.p_D_contact, &grasp.f, &grasp.K_F)?;
    let theta_d = finger.set_point(
        &contact.theta,
        &contact.p_D_contact,
        &grasp.f,
        &stiffness.K_theta,
    )?;
    let tendon_bound = tendon_bound(&stiffness.K_theta, &routing.passive_stiffness_all())?;
    Ok(FingerGraspPlan {
        approach,
        contact,
        stiffness,
        theta_d,
        tendon_bound,
    })
}

/// The hand's servo controller (see the module docs).
#[derive(Debug, Clone)]
pub struct HandController {
    fingers: [Finger; 3],
    routing: TendonRouting,
    config: ControllerConfig,
    laws: [FingerLaw; 3],
    /// Per finger, the diagonal share of D the joints apply implicitly, N·m·s/rad.
    implicit: [Vector3<f64>; 3],
    /// Per finger, the discrete-time coupled remainder `D'`, N·m·s/rad.
    dampers: [Matrix3<f64>; 3],
    /// Physics steps per servo tick.
    every: u64,
    /// One tension QP for the three fingers (its data are overwritten at every call).
    distributor: TensionDistributor,
    mode: ControlMode,
    /// Physics step of the next servo tick.
    next_tick: u64,
    /// The last physics step seen by [`HandController::update`].
    last_step: Option<u64>,
    command: HandCommand,
}

fn bad_finger(i: usize) -> HandError {
    HandError::InvalidInput {
        field: "finger",
        reason: format!("index {i}, the hand has 3 fingers"),
    }
}

impl HandController {
    /// A passive controller (no torque until [`HandController::grasp_at`]) for the hand with one
    /// stiffness law per finger: splits each finger's damping into its implicit diagonal share
    /// and the discrete-time coupled remainder, and starts the tensions at the routing's internal
    /// tension.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for a servo rate outside [50, 1000] Hz, a non-positive Δt,
    /// non-finite gravity or laws, not one law per finger, or a mass matrix that is not
    /// invertible (field `mass`); solver setup errors.
    pub fn new(
        hand: &HandModel,
        config: ControllerConfig,
        laws: &[FingerLaw],
    ) -> Result<Self, HandError> {
        let r = config.servo_rate_hz;
        if !(r.is_finite() && (50.0..=1000.0).contains(&r)) {
            return Err(HandError::InvalidInput {
                field: "servo_rate_hz",
                reason: format!("{r} Hz; must be within [50, 1000]"),
            });
        }
        if !(config.dt.is_finite() && config.dt > 0.0) {
            return Err(HandError::InvalidInput {
                field: "dt",
                reason: format!("{} s; must be finite and > 0", config.dt),
            });
        }
        check_finite3("gravity", &config.gravity)?;
        let laws: [FingerLaw; 3] = laws.try_into().map_err(|_| HandError::InvalidInput {
            field: "laws",
            reason: format!("{} laws for the hand's 3 fingers", laws.len()),
        })?;
        let mut implicit = [Vector3::zeros(); 3];
        let mut dampers = [Matrix3::zeros(); 3];
        for (i, l) in laws.iter().enumerate() {
            check_finite33("K_theta", &l.K_theta)?;
            check_finite3("theta_touch", &l.theta_touch)?;
            check_finite3("theta_d", &l.theta_d)?;
            check_finite33("damping", &l.damping)?;
            check_finite33("mass", &l.mass)?;
            let (d, explicit) = split_damping(&l.damping);
            implicit[i] = d;
            dampers[i] = discrete_damper(&explicit, &l.mass, config.dt)
                .ok_or(HandError::SingularMass { finger: i })?;
        }
        let every = ((1.0 / (config.servo_rate_hz * config.dt)).round() as u64).max(1);
        let routing = hand.tendons.clone();
        let distributor = TensionDistributor::new(&routing)?;
        let fingers: [Finger; 3] = std::array::from_fn(|i| hand.fingers[i].clone());
        let mut command = HandCommand::default();
        for fc in &mut command.fingers {
            fc.tensions_commanded = routing.internal;
        }
        Ok(Self {
            fingers,
            routing,
            config,
            laws,
            implicit,
            dampers,
            every,
            distributor,
            mode: ControlMode::Passive,
            next_tick: 0,
            last_step: None,
            command,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The tendon routing.
    pub fn routing(&self) -> &TendonRouting {
        &self.routing
    }

    /// The active mode.
    pub fn mode(&self) -> ControlMode {
        self.mode
    }

    /// Whether stiffness control is active (else the controller applies no torque).
    pub fn is_active(&self) -> bool {
        matches!(self.mode, ControlMode::Stiffness { .. })
    }

    /// Physics steps per servo tick: `max(1, round(1/(servo_rate_hz·Δt)))`.
    pub fn steps_per_tick(&self) -> u64 {
        self.every
    }

    /// Per finger, the diagonal share of its damping that the joints must apply implicitly
    /// (the simulator's joint dampers), N·m·s/rad, ordered as [`super::Finger::joints`].
    pub fn implicit_damping(&self) -> &[Vector3<f64>; 3] {
        &self.implicit
    }

    /// The last command.
    pub fn command(&self) -> &HandCommand {
        &self.command
    }

    /// `grasp-at`: switch every finger to stiffness control at physics step `step` (the first
    /// servo tick), the set point ramping from the touch posture to θ_d over `ramp_steps`
    /// physics steps.
    pub fn grasp_at(&mut self, step: u64, ramp_steps: u64) {
        self.mode = ControlMode::Stiffness {
            start: step,
            ramp_steps,
        };
        self.next_tick = step;
    }

    /// Scales every finger's joint stiffness by `factor` (> 0) from physics step `step` on
    /// (a servo tick then, no ramp), each set point re-chosen so that the law's torque at the
    /// finger's joint angles `theta` is unchanged: `θ_d' = θ + K_θ'⁻¹·K_θ(θ_s − θ)`. The
    /// damping is unchanged. The servo-limit protocol's switch (`harness::run`).
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for a factor that is not finite and positive, passive
    /// control, or a joint stiffness that is singular.
    pub fn rescale_stiffness(
        &mut self,
        step: u64,
        factor: f64,
        theta: &[Vector3<f64>; 3],
    ) -> Result<(), HandError> {
        if !(factor.is_finite() && factor > 0.0 && self.is_active()) {
            return Err(HandError::InvalidInput {
                field: "factor",
                reason: format!("{factor}: must be finite and > 0, in stiffness mode"),
            });
        }
        let b = self.blend(step);
        for (i, th) in theta.iter().enumerate() {
            check_finite3("theta", th)?;
            let l = &self.laws[i];
            let held = l.K_theta * (l.theta_touch + (l.theta_d - l.theta_touch) * b - th);
            let K = l.K_theta * factor;
            let set = th
                + K.try_inverse().ok_or(HandError::InvalidInput {
                    field: "K_theta",
                    reason: format!("finger {i}: singular"),
                })? * held;
            let l = &mut self.laws[i];
            l.K_theta = K;
            l.theta_d = set;
            l.theta_touch = set;
        }
        self.mode = ControlMode::Stiffness {
            start: step,
            ramp_steps: 0,
        };
        self.next_tick = step;
        Ok(())
    }

    /// The set-point blend b ∈ [0, 1] at physics step `step`: `smoothstep((step − start) /
    /// ramp_steps)` (0 when passive, 1 for an immediate switch).
    pub fn blend(&self, step: u64) -> f64 {
        match self.mode {
            ControlMode::Passive => 0.0,
            ControlMode::Stiffness { ramp_steps: 0, .. } => 1.0,
            ControlMode::Stiffness { start, ramp_steps } => {
                smoothstep(step.saturating_sub(start) as f64 / ramp_steps as f64)
            }
        }
    }

    /// The law of finger `i` (see the module docs) at set-point blend `b` for the joint angles
    /// θ: `K_θ(θ_touch + (θ_d − θ_touch)·b − θ) + τ_g(θ)`, N·m.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] if `i` ≥ 3.
    pub fn control_law(
        &self,
        i: usize,
        b: f64,
        theta: &Vector3<f64>,
    ) -> Result<Vector3<f64>, HandError> {
        if i >= 3 {
            return Err(bad_finger(i));
        }
        Ok(self.law(i, b, theta))
    }

    fn law(&self, i: usize, b: f64, th: &Vector3<f64>) -> Vector3<f64> {
        let l = &self.laws[i];
        let target = l.theta_touch + (l.theta_d - l.theta_touch) * b;
        l.K_theta * (target - th) + self.fingers[i].gravity_torque(th, &self.config.gravity)
    }

    /// Sampled-loop margins of finger `i` at posture θ: `(ω_max·T, λ_max(M⁻¹·D')·Δt)` with
    /// `ω_max = √λ_max(M⁻¹·K_θ)`, T the servo period (`steps_per_tick·Δt`), D' the coupled
    /// damper and M the free finger's mass matrix at θ. The held stiffness term needs the first
    /// well below 2 (thesis §3.4.2: high stiffness needs fast servo rates); the second is the
    /// damper's, applied every physics step.
    ///
    /// # Errors
    /// Bad finger index or non-finite θ.
    pub fn servo_margins(&self, i: usize, theta: &Vector3<f64>) -> Result<(f64, f64), HandError> {
        let f = self.fingers.get(i).ok_or_else(|| bad_finger(i))?;
        check_finite3("theta", theta)?;
        let T = self.every as f64 * self.config.dt;
        let w = f.max_natural_frequency(theta, &self.laws[i].K_theta)?;
        // λ_max(M⁻¹D) = ω_max² for "stiffness" D.
        let d = f.max_natural_frequency(theta, &self.dampers[i])?.powi(2);
        Ok((w * T, d * self.config.dt))
    }

    /// One servo tick at physics step `step`, unconditionally: per finger, the law at the
    /// step's blend, the tension distribution from the last tick's tensions, and the motor
    /// positions realising them at the measured θ (held until the next tick). Stops at the first
    /// finger whose torque saturates the tendons.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] when passive (no law to sample); solver failures, and the
    /// distributor's rejection of a non-finite torque (from a non-finite state).
    pub fn tick(
        &mut self,
        step: u64,
        state: &HandState,
    ) -> Result<Option<ControlFault>, HandError> {
        if !self.is_active() {
            return Err(HandError::InvalidInput {
                field: "mode",
                reason: "passive: no stiffness law to sample (grasp_at first)".into(),
            });
        }
        let b = self.blend(step);
        self.command.tick_step = step;
        self.command.ticks += 1;
        for i in 0..3 {
            let th = state.fingers[i].theta;
            let tau = self.law(i, b, &th);
            let fc = &mut self.command.fingers[i];
            fc.torque_requested = tau;
            let out = self.distributor.distribute(&tau, &fc.tensions_commanded)?;
            if let TensionOutcome::Saturated {
                requested,
                achieved,
                ..
            } = out
            {
                return Ok(Some(ControlFault::Saturated {
                    finger: i,
                    requested,
                    achieved,
                    t_min: self.routing.t_min,
                    t_max: self.routing.t_max,
                }));
            }
            let t = out.tensions();
            fc.tensions_commanded = t;
            fc.motor_positions = self.routing.motor_positions(&th, &t);
        }
        Ok(None)
    }

    /// Call every physics step `step` (non-decreasing) with the measured state: runs a servo
    /// tick when one is due (zero-order hold between them), then the series-elastic tendon
    /// tensions at the current posture and the joint torques `Rᵀt − D'·θ̇`. Passive: the zero
    /// command. Stops at the first finger with a slack tendon.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for a step before the previous call's; as
    /// [`HandController::tick`].
    pub fn update(&mut self, step: u64, state: &HandState) -> Result<Actuation<'_>, HandError> {
        if let Some(last) = self.last_step
            && step < last
        {
            return Err(HandError::InvalidInput {
                field: "step",
                reason: format!("{step} is before the previous call's {last}"),
            });
        }
        self.last_step = Some(step);
        if !self.is_active() {
            return Ok(Actuation::Torques(&self.command));
        }
        if step >= self.next_tick {
            self.next_tick = step + self.every;
            if let Some(fault) = self.tick(step, state)? {
                return Ok(Actuation::Fault(fault));
            }
        }
        for i in 0..3 {
            let s = &state.fingers[i];
            let fc = &mut self.command.fingers[i];
            let t = self.routing.tensions(&fc.motor_positions, &s.theta);
            if let Some(k) = (0..4).find(|&k| t[k] <= 0.0) {
                return Ok(Actuation::Fault(ControlFault::Slack {
                    finger: i,
                    tendon: k,
                    commanded: fc.tensions_commanded[k],
                    now: t[k],
                }));
            }
            fc.tensions = t;
            fc.torque = self.routing.torque(&t) - self.dampers[i] * s.theta_dot;
        }
        Ok(Actuation::Torques(&self.command))
    }
}

#[cfg(test)]
mod tests {
    use super::super::damping::modal_damping;
    use super::*;
    use nalgebra::Point3;

    const NORMALS: [Vector3<f64>; 3] = [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(-1.0, 0.0, 0.0),
    ];

    /// Plans for the three fingers on the faces of a 4 cm cube about the nominal grasp centre,
    /// pressing with `f_n` N at fingertip stiffness `k` N/m.
    fn plans(hand: &HandModel, f_n: f64, k: f64) -> Vec<FingerGraspPlan> {
        let c0 = hand.nominal_grasp_centre;
        (0..3)
            .map(|i| {
                let n = NORMALS[i];
                let g = FingerGrasp {
                    p: c0 + 0.02 * n,
                    n,
                    f: -f_n * n,
                    K_F: Matrix3::identity() * k,
                };
                plan_finger_grasp(&hand.fingers[i], &hand.tendons, &g, 0.01).unwrap()
            })
            .collect()
    }

    /// The stiffness laws of `plans`, touching at the contact postures, with modal damping of
    /// ratio `zeta` for the free fingers' mass matrices there.
    fn laws(hand: &HandModel, plans: &[FingerGraspPlan], zeta: f64) -> Vec<FingerLaw> {
        plans
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mass = hand.fingers[i].mass_matrix(&p.contact.theta);
                let K_theta = p.stiffness.K_theta;
                FingerLaw {
                    K_theta,
                    theta_touch: p.contact.theta,
                    theta_d: p.theta_d,
                    damping: modal_damping(&mass, &K_theta, zeta).unwrap(),
                    mass,
                }
            })
            .collect()
    }

    /// The hand at the touch postures of `laws`, at rest.
    fn at_touch(laws: &[FingerLaw]) -> HandState {
        let mut st = HandState::default();
        for (s, l) in st.fingers.iter_mut().zip(laws) {
            s.theta = l.theta_touch;
        }
        st
    }

    fn config(servo_rate_hz: f64, dt: f64) -> ControllerConfig {
        ControllerConfig {
            servo_rate_hz,
            dt,
            ..Default::default()
        }
    }

    fn torques(a: Actuation<'_>) -> HandCommand {
        match a {
            Actuation::Torques(c) => *c,
            Actuation::Fault(f) => panic!("unexpected fault: {f}"),
        }
    }

    #[test]
    fn zero_order_hold_between_ticks() {
        let hand = HandModel::graspbench_hand().unwrap();
        let laws = laws(&hand, &plans(&hand, 1.0, 800.0), 1.0);
        let mut st = at_touch(&laws);
        // 100 Hz servo on a 1 kHz physics step: a tick every 10 steps.
        let mut c = HandController::new(&hand, config(100.0, 1e-3), &laws).unwrap();
        assert_eq!(c.steps_per_tick(), 10);
        // Passive: no torque, and nothing to sample.
        let idle = torques(c.update(0, &st).unwrap());
        assert!(idle.fingers.iter().all(|f| f.torque == Vector3::zeros()));
        assert!(
            c.tick(0, &st).is_err(),
            "passive controller has no law to tick"
        );
        c.grasp_at(5, 0);
        let mut prev = torques(c.update(5, &st).unwrap());
        assert_eq!((prev.tick_step, prev.ticks), (5, 1));
        for n in 6..=40u64 {
            // the state changes every physics step; the law's command only at the ticks
            st.fingers[0].theta[1] = laws[0].theta_touch[1] + 1e-4 * (n - 5) as f64;
            let cmd = torques(c.update(n, &st).unwrap());
            let due = (n - 5) % 10 == 0;
            assert_eq!(cmd.tick_step, n - (n - 5) % 10, "tick at step {n}");
            let (a, b) = (&cmd.fingers[0], &prev.fingers[0]);
            if due {
                assert_ne!(a.torque_requested, b.torque_requested, "step {n}");
                assert_ne!(a.motor_positions, b.motor_positions, "step {n}");
            } else {
                assert_eq!(a.torque_requested, b.torque_requested, "held at step {n}");
                assert_eq!(a.motor_positions, b.motor_positions, "held at step {n}");
                // the tendons act at the physics rate: their tension follows θ between ticks
                assert_ne!(a.tensions, b.tensions, "step {n}");
            }
            prev = cmd;
        }
        assert!(
            c.update(12, &st).is_err(),
            "a step going backwards is an error"
        );
        for bad in [10.0, 2000.0, f64::NAN] {
            assert!(matches!(
                HandController::new(&hand, config(bad, 1e-3), &laws),
                Err(HandError::InvalidInput {
                    field: "servo_rate_hz",
                    ..
                })
            ));
        }
        assert!(HandController::new(&hand, config(100.0, 1e-3), &laws[..2]).is_err());
    }

    /// At the switch (blend 0, at the touch posture) the law asks exactly for the gravity
    /// compensation, so the torque is continuous; the tendons deliver it, and the held motor
    /// positions reproduce the commanded tensions through the series-elastic tendons. After the
    /// ramp, at the contact posture, it delivers Jᵀf + τ_g: the planned contact force.
    #[test]
    fn switch_delivers_gravity_compensation_and_the_ramp_the_contact_force() {
        let hand = HandModel::graspbench_hand().unwrap();
        let plans = plans(&hand, 1.0, 800.0);
        let laws = laws(&hand, &plans, 1.0);
        let st = at_touch(&laws);
        let mut c = HandController::new(&hand, config(500.0, 1e-3), &laws).unwrap();
        c.grasp_at(0, 100);
        let cmd = torques(c.update(0, &st).unwrap());
        let g = c.config().gravity;
        let r = c.routing();
        for (i, fc) in cmd.fingers.iter().enumerate() {
            let tau_g = hand.fingers[i].gravity_torque(&st.fingers[i].theta, &g);
            assert_eq!(fc.torque_requested, tau_g, "finger {i}: τ at the switch");
            assert!(
                (fc.torque - tau_g).norm() < 1e-7,
                "Rᵀt {} vs τ_g {tau_g}",
                fc.torque
            );
            assert!(fc.tensions_commanded.min() >= r.t_min);
            assert!((fc.tensions - fc.tensions_commanded).amax() < 1e-9);
        }
        // gravity torque is nonzero for a bent finger (so the check above is not vacuous)
        assert!(cmd.fingers[0].torque_requested.norm() > 1e-3);
        // mid-ramp the set point is between the two postures, at the end it is θ_d
        assert!((c.blend(50) - 0.5).abs() < 1e-12 && c.blend(100) == 1.0 && c.blend(900) == 1.0);
        let held = torques(c.update(200, &st).unwrap());
        for (i, p) in plans.iter().enumerate() {
            let fi = &hand.fingers[i];
            let tau_g = fi.gravity_torque(&p.contact.theta, &g);
            let J = fi.jacobian_point(&p.contact.theta, &p.contact.p_D_contact);
            let want = J.transpose() * (-NORMALS[i]) + tau_g;
            let got = held.fingers[i].torque_requested;
            assert!(
                (got - want).norm() < 1e-9,
                "finger {i}: τ {got} vs Jᵀf + τ_g {want}"
            );
            assert_eq!(got, c.control_law(i, 1.0, &p.contact.theta).unwrap());
            // and the contact point is on the face
            let pc = fi.forward(&p.contact.theta).X_H_D() * Point3::from(p.contact.p_D_contact);
            assert!((pc.coords - (hand.nominal_grasp_centre + 0.02 * NORMALS[i])).norm() < 1e-8);
        }
        assert!(c.control_law(3, 1.0, &Vector3::zeros()).is_err());
    }

    /// Rigid-body dynamics of a free finger (palm fixed): M θ̈ + h(θ, θ̇) = τ − τ_g(θ), with
    /// the Coriolis/centrifugal term from Christoffel symbols of M (∂M/∂θ by central
    /// differences). Test-only stand-in for the simulator.
    fn accel_rhs(
        f: &Finger,
        th: &Vector3<f64>,
        thd: &Vector3<f64>,
        tau: &Vector3<f64>,
        g: &Vector3<f64>,
    ) -> Vector3<f64> {
        let eps = 1e-6;
        let dM: Vec<Matrix3<f64>> = (0..3)
            .map(|k| {
                let mut p = *th;
                let mut m = *th;
                p[k] += eps;
                m[k] -= eps;
                (f.mass_matrix(&p) - f.mass_matrix(&m)) / (2.0 * eps)
            })
            .collect();
        let h = Vector3::from_fn(|i, _| {
            let mut s = 0.0;
            for j in 0..3 {
                for k in 0..3 {
                    s += (dM[k][(i, j)] - 0.5 * dM[i][(j, k)]) * thd[j] * thd[k];
                }
            }
            s
        });
        tau - f.gravity_torque(th, g) - h
    }

    /// Runs the free hand under the controller for `steps` physics steps from step `s0`, the
    /// joints' implicit dampers integrated implicitly as a simulator does: `(M + Δt·diag(d))·θ̇⁺
    /// = M·θ̇ + Δt·(τ − τ_g − h)`, then `θ⁺ = θ + Δt·θ̇⁺`. Returns the largest |θ − target| of
    /// finger 0 over the last 20% of the run, ∞ if it diverged or the law faulted.
    fn simulate(
        c: &mut HandController,
        hand: &HandModel,
        st: &mut HandState,
        s0: u64,
        steps: u64,
        target: &Vector3<f64>,
    ) -> f64 {
        let (g, dt) = (c.config().gravity, c.config().dt);
        let implicit = *c.implicit_damping();
        let mut worst_tail: f64 = 0.0;
        for n in 0..steps {
            let cmd = match c.update(s0 + n, st).unwrap() {
                Actuation::Torques(cmd) => *cmd,
                Actuation::Fault(_) => return f64::INFINITY,
            };
            for (i, (f, s)) in hand.fingers.iter().zip(st.fingers.iter_mut()).enumerate() {
                let M = f.mass_matrix(&s.theta);
                let rhs = accel_rhs(f, &s.theta, &s.theta_dot, &cmd.fingers[i].torque, &g);
                let A = M + Matrix3::from_diagonal(&implicit[i]) * dt;
                s.theta_dot = A.cholesky().unwrap().solve(&(M * s.theta_dot + rhs * dt));
                s.theta += s.theta_dot * dt;
            }
            let e = (st.fingers[0].theta - target).amax();
            // diverged: non-finite or a full turn away (the test integrator has no limits)
            if !e.is_finite() || e > std::f64::consts::PI {
                return f64::INFINITY;
            }
            if n >= steps * 4 / 5 {
                worst_tail = worst_tail.max(e);
            }
        }
        worst_tail
    }

    /// Closed loop: the free fingers follow the set point from the touch posture to θ_d (no
    /// object stops them) and settle there.
    #[test]
    fn closed_loop_stiffness_mode_settles_at_the_set_point() {
        let hand = HandModel::graspbench_hand().unwrap();
        let laws = laws(&hand, &plans(&hand, 0.2, 300.0), 1.0);
        let mut st = at_touch(&laws);
        let mut c = HandController::new(&hand, config(1000.0, 1e-4), &laws).unwrap();
        c.grasp_at(0, 1000);
        let e = simulate(&mut c, &hand, &mut st, 0, 5000, &laws[0].theta_d);
        assert!(e < 1e-4, "tracking error over the last 0.1 s: {e:.3e} rad");
        for (i, (s, l)) in st.fingers.iter().zip(&laws).enumerate() {
            let d = (s.theta - l.theta_d).amax();
            assert!(d < 1e-4, "finger {i} {:.3e} rad from θ_d", d);
        }
    }

    /// Regression (the sampled damping the controller had before it took over the harness's
    /// law): joint damping K_d = 0.04/0.04/0.02 N·m·s/rad sampled at 1 kHz made a *held* finger
    /// drift by 0.08 rad — on the 7e-6 kg·m² distal mode λ(M⁻¹D)·T ≈ 3 > 2. The damping is now
    /// applied every physics step, its diagonal share implicitly and its coupled remainder
    /// through the filter `D(I + Δt·M⁻¹D)⁻¹`: a damping that sampled would be unstable holds
    /// the finger, and `servo_margins` reports the damper's margin below 1.
    #[test]
    fn damping_that_sampling_would_destabilise_holds_the_finger() {
        let hand = HandModel::graspbench_hand().unwrap();
        // Heavy damping (ζ = 30) of a held finger: set point at the touch posture.
        let mut laws = laws(&hand, &plans(&hand, 0.0, 300.0), 30.0);
        for l in &mut laws {
            l.theta_d = l.theta_touch;
        }
        let mut st = at_touch(&laws);
        let hold = st.fingers[1].theta;
        let f = &hand.fingers[1];
        let T = 1e-3;
        let sampled = f
            .max_natural_frequency(&hold, &laws[1].damping)
            .unwrap()
            .powi(2)
            * T;
        assert!(sampled > 2.0, "λ(M⁻¹D)·T = {sampled:.3} should exceed 2");
        let mut c = HandController::new(&hand, config(1000.0, 1e-4), &laws).unwrap();
        let (w, d) = c.servo_margins(1, &hold).unwrap();
        assert!(w < 0.5 && d < 1.0, "ω·T {w:.3}, λ(M⁻¹D')·Δt {d:.3}");
        c.grasp_at(0, 0);
        st.fingers[1].theta_dot = Vector3::new(0.5, -0.5, 1.0); // a kick
        let _ = simulate(&mut c, &hand, &mut st, 0, 3000, &laws[0].theta_d);
        let drift = (st.fingers[1].theta - hold).amax();
        assert!(drift < 1e-4, "held finger drifted by {drift:.3e} rad");
        assert!(st.fingers[1].theta_dot.amax() < 1e-3);
    }

    /// Thesis §3.4.2: "High stiffness requires faster servo rates". The joint stiffness of a
    /// 1 kN/m fingertip, sampled at 50 Hz (ω_max·T ≫ 2), has not settled 0.5 s after a
    /// disturbance (the planned modal damping, implicit on the diagonal, keeps it from
    /// diverging, but it is still ~10% of the kick); at 1 kHz it is gone to rounding. The same
    /// criterion (tail error 1e-4 rad) judges both.
    #[test]
    fn stiffness_mode_needs_a_fast_servo_rate() {
        let hand = HandModel::graspbench_hand().unwrap();
        let laws = laws(&hand, &plans(&hand, 0.0, 1000.0), 1.0);
        let target = laws[0].theta_touch;
        let mut results = Vec::new();
        for rate in [50.0, 1000.0] {
            let mut st = at_touch(&laws);
            let mut c = HandController::new(&hand, config(rate, 1e-4), &laws).unwrap();
            let (w, _) = c.servo_margins(0, &target).unwrap();
            c.grasp_at(0, 0);
            st.fingers[0].theta += Vector3::new(0.01, -0.01, 0.02); // disturbance
            let e = simulate(&mut c, &hand, &mut st, 0, 5000, &target);
            results.push((rate, w, e));
        }
        let msg = format!("(rate Hz, ω_max·T, tail error rad): {results:?}");
        assert!(
            results[0].1 > 2.0 && results[0].2 > 1e-4,
            "50 Hz must not settle: {msg}"
        );
        assert!(
            results[1].1 < 0.5 && results[1].2 < 1e-4,
            "1 kHz must settle: {msg}"
        );
    }

    #[test]
    fn smoothstep_ramp_hits_its_endpoints() {
        assert_eq!((smoothstep(-1.0), smoothstep(0.0)), (0.0, 0.0));
        assert_eq!((smoothstep(1.0), smoothstep(2.0)), (1.0, 1.0));
        assert_eq!(smoothstep(0.5), 0.5);
        // C¹: zero slope at both ends (one-sided differences)
        let h = 1e-6;
        assert!(smoothstep(h) / h < 1e-5 && (1.0 - smoothstep(1.0 - h)) / h < 1e-5);
    }
}
