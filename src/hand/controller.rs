//! The hand's servo controller: position control for the approach (`move-fingers-to`),
//! joint stiffness control for the grasp (`grasp-at`) — the command sequence of thesis
//! §3.4.2, Fig. 3.12 — at a configurable servo rate with zero-order hold.
//!
//! # What the simulator provides and receives
//! Each physics step the simulator calls [`HandController::update`] with the simulation time
//! (s) and the measured state of every finger ([`HandState`]: joint angles θ, rad, and rates
//! θ̇, rad/s, ordered as [`super::Finger::joints`]). The controller decides whether a servo
//! tick is due (ticks at `k/servo_rate_hz`); if so it computes a new [`HandCommand`] from
//! that state, otherwise it returns the held one (zero-order hold). The simulator applies,
//! per finger joint, either
//! - the tendon-delivered torque [`FingerCommand::torque`] (`= Rᵀt`), held over the servo
//!   period (an ideal torque source), or
//! - series-elastic tendons: each physics step `τ = Rᵀ·k_t·max(0, x_motor − ℓ(θ))` with the
//!   held [`FingerCommand::motor_positions`] and the current θ ([`FingerCommand::tendon_torque`]),
//!   which adds the passive tendon stiffness between ticks like the real hand.
//!
//! # Control laws (per finger, τ in N·m on the joints)
//! - Position: `τ = K_p·(θ_ref(t) − θ) + K_d·(θ̇_ref(t) − θ̇) + τ_g(θ)` along a minimum-jerk
//!   joint trajectory (the thesis' "simple joint interpolation").
//! - Stiffness: `τ = K_θ·(θ_d(t) − θ) − D·θ̇ + τ_g(θ)`, with K_θ and θ_d from
//!   [`super::stiffness_map`] and θ_d ramped (minimum jerk) from the posture at the switch, so
//!   the torque is continuous when the controller switches from position control.
//! - `τ_g = −Σ J_ckᵀ·m_k·g` compensates gravity (g in H; zero disables it).
//!
//! Then the torque is distributed over the tendons ([`super::TensionDistributor`]), and the
//! motor positions that realise those tensions at the measured θ are `x = ℓ(θ) + t/k_t`.

use nalgebra::{Matrix3, Vector3, Vector4};

use super::kinematics::IkSolution;
use super::model::{Finger, HandModel};
use super::stiffness_map::{JointStiffness, TendonBound, tendon_bound};
use super::tendons::TendonRouting;
use super::tension::{TensionDistributor, TensionOutcome};
use super::{HandError, check_finite3, check_finite33};

/// Controller gains and rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Servo rate, Hz, in [50, 1000] (the Stanford/JPL hand ran 50 Hz stiffness loops and
    /// 1 kHz position loops, thesis §3.4.2).
    pub servo_rate_hz: f64,
    /// Gravity in H, m/s² (zero vector: no gravity compensation).
    pub gravity: Vector3<f64>,
    /// Joint damping D in stiffness mode, N·m·s/rad.
    pub damping: Matrix3<f64>,
    /// Position-mode stiffness K_p, N·m/rad.
    pub position_kp: Matrix3<f64>,
    /// Position-mode damping K_d, N·m·s/rad.
    pub position_kd: Matrix3<f64>,
}

impl Default for ControllerConfig {
    /// 1 kHz, g = −9.81 m/s² along H's z (palm up), gains sized for the graspbench fingers.
    /// The joint-space mass matrix has eigenvalues down to ≈ 7e-6 kg·m² (the distal link), so
    /// sampled damping must keep `λ_max(M⁻¹·D)·T` well below 2 and stiffness
    /// `ω_max·T = √λ_max(M⁻¹·K)·T` well below 1 (check with [`HandController::servo_margins`]):
    /// at 1 kHz these defaults give ≈ 0.3–0.5 and ≈ 0.2.
    fn default() -> Self {
        Self {
            servo_rate_hz: 1000.0,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            damping: Matrix3::from_diagonal(&Vector3::new(0.01, 0.008, 0.002)),
            position_kp: Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.3)),
            position_kd: Matrix3::from_diagonal(&Vector3::new(0.01, 0.008, 0.002)),
        }
    }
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

/// The active control mode of one finger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlMode {
    /// Position control along a minimum-jerk joint trajectory (`move-fingers-to`).
    Position {
        /// Start posture, rad.
        from: Vector3<f64>,
        /// Goal posture, rad.
        to: Vector3<f64>,
        /// Trajectory start time, s.
        t_start: f64,
        /// Duration, s (0: a step to the goal).
        duration: f64,
    },
    /// Joint stiffness control (`grasp-at`).
    Stiffness {
        /// Joint stiffness K_θ, N·m/rad.
        K_theta: Matrix3<f64>,
        /// Set point at the start of the ramp, rad.
        from: Vector3<f64>,
        /// Final set point θ_d, rad.
        theta_d: Vector3<f64>,
        /// Ramp start time, s.
        t_start: f64,
        /// Ramp duration, s (0: immediate).
        ramp: f64,
    },
}

/// The command for one finger, held between servo ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerCommand {
    /// Torque the control law asked for, N·m.
    pub torque_requested: Vector3<f64>,
    /// Torque the tendons deliver, `Rᵀt`, N·m (equals the request unless saturated).
    pub torque: Vector3<f64>,
    /// Tendon tensions, N.
    pub tensions: Vector4<f64>,
    /// Motor positions realising the tensions at the measured θ, m.
    pub motor_positions: Vector4<f64>,
    /// Whether the tension distribution saturated (torque not fully delivered).
    pub saturated: bool,
}

impl FingerCommand {
    /// Series-elastic tendon torque at posture θ with the held motor positions:
    /// `τ = Rᵀ·k_t·max(0, x_motor − ℓ(θ))` (for simulators that model the tendons).
    pub fn tendon_torque(&self, routing: &TendonRouting, theta: &Vector3<f64>) -> Vector3<f64> {
        routing.torque(&routing.tensions(&self.motor_positions, theta))
    }
}

/// The command for the hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandCommand {
    /// Servo tick index (`tick / servo_rate_hz` is its scheduled time).
    pub tick: u64,
    /// Time of the measurement it was computed from, s.
    pub time: f64,
    /// Per finger.
    pub fingers: [FingerCommand; 3],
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

/// Minimum-jerk profile s(u) = 10u³ − 15u⁴ + 6u⁵ on u ∈ [0, 1] and its derivative ds/du.
fn min_jerk(u: f64) -> (f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let u2 = u * u;
    (
        u2 * u * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - 2.0 * u + u2),
    )
}

/// Interpolate `from → to` over `[t0, t0 + T]`: (value, rate).
fn ramp(
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    t0: f64,
    T: f64,
    t: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    if T <= 0.0 || t >= t0 + T {
        return (*to, Vector3::zeros());
    }
    if t <= t0 {
        return (*from, Vector3::zeros());
    }
    let (s, ds) = min_jerk((t - t0) / T);
    (from + (to - from) * s, (to - from) * (ds / T))
}

/// The hand's servo controller (see the module docs).
#[derive(Debug)]
pub struct HandController {
    fingers: [Finger; 3],
    routing: TendonRouting,
    config: ControllerConfig,
    modes: [ControlMode; 3],
    distributors: [TensionDistributor; 3],
    t_prev: [Vector4<f64>; 3],
    last_theta: [Vector3<f64>; 3],
    next_tick: u64,
    last_time: f64,
    command: Option<HandCommand>,
}

fn check_time(field: &'static str, t: f64) -> Result<(), HandError> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(HandError::InvalidInput {
            field,
            reason: format!("{t} s is not finite"),
        })
    }
}

impl HandController {
    /// A controller holding every finger at `initial` (position control, zero-length
    /// trajectory), tensions starting at the internal tension scaled to t_min.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] for a servo rate outside [50, 1000] Hz, non-finite gains or
    /// state; joint-limit errors if `initial` is outside the limits; solver setup errors.
    pub fn new(
        hand: &HandModel,
        config: ControllerConfig,
        initial: &HandState,
    ) -> Result<Self, HandError> {
        let r = config.servo_rate_hz;
        if !(r.is_finite() && (50.0..=1000.0).contains(&r)) {
            return Err(HandError::InvalidInput {
                field: "servo_rate_hz",
                reason: format!("{r} Hz; must be within [50, 1000]"),
            });
        }
        check_finite3("gravity", &config.gravity)?;
        check_finite33("damping", &config.damping)?;
        check_finite33("position_kp", &config.position_kp)?;
        check_finite33("position_kd", &config.position_kd)?;
        let fingers: [Finger; 3] = std::array::from_fn(|i| hand.fingers[i].clone());
        for (f, s) in fingers.iter().zip(&initial.fingers) {
            f.check_limits(&s.theta)?;
            check_finite3("theta_dot", &s.theta_dot)?;
        }
        let routing = hand.tendons.clone();
        let d = || TensionDistributor::new(&routing);
        let distributors = [d()?, d()?, d()?];
        let t0 = routing.internal * (routing.t_min / routing.internal.min()).max(1e-3);
        Ok(Self {
            modes: std::array::from_fn(|i| ControlMode::Position {
                from: initial.fingers[i].theta,
                to: initial.fingers[i].theta,
                t_start: 0.0,
                duration: 0.0,
            }),
            last_theta: std::array::from_fn(|i| initial.fingers[i].theta),
            fingers,
            routing,
            config,
            distributors,
            t_prev: [t0; 3],
            next_tick: 0,
            last_time: f64::NEG_INFINITY,
            command: None,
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

    /// The active mode of finger `i`.
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] if `i` ≥ 3.
    pub fn mode(&self, i: usize) -> Result<&ControlMode, HandError> {
        self.modes.get(i).ok_or_else(|| bad_finger(i))
    }

    /// `move-fingers-to`: position control of finger `i` from its last measured posture to
    /// `goal` (rad, within limits) along a minimum-jerk trajectory starting at `t_start` (s)
    /// lasting `duration` (s).
    ///
    /// # Errors
    /// [`HandError::JointLimit`] if the goal is outside the limits; bad input.
    pub fn move_fingers_to(
        &mut self,
        i: usize,
        goal: &Vector3<f64>,
        t_start: f64,
        duration: f64,
    ) -> Result<(), HandError> {
        let f = self.fingers.get(i).ok_or_else(|| bad_finger(i))?;
        f.check_limits(goal)?;
        check_time("t_start", t_start)?;
        check_duration("duration", duration)?;
        self.modes[i] = ControlMode::Position {
            from: self.last_theta[i],
            to: *goal,
            t_start,
            duration,
        };
        Ok(())
    }

    /// `grasp-at`: switch finger `i` to stiffness control with joint stiffness `K_theta`
    /// (N·m/rad) and set point `theta_d` (rad; may lie beyond the contact posture, inside the
    /// object), the set point ramped from the last measured posture over `ramp` s.
    ///
    /// # Errors
    /// Bad input (non-finite, negative ramp, bad finger index).
    pub fn grasp_at(
        &mut self,
        i: usize,
        K_theta: &Matrix3<f64>,
        theta_d: &Vector3<f64>,
        t_start: f64,
        ramp: f64,
    ) -> Result<(), HandError> {
        if i >= 3 {
            return Err(bad_finger(i));
        }
        check_finite33("K_theta", K_theta)?;
        check_finite3("theta_d", theta_d)?;
        check_time("t_start", t_start)?;
        check_duration("ramp", ramp)?;
        self.modes[i] = ControlMode::Stiffness {
            K_theta: *K_theta,
            from: self.last_theta[i],
            theta_d: *theta_d,
            t_start,
            ramp,
        };
        Ok(())
    }

    /// Sampled-loop margins of finger `i` at posture θ under its current mode:
    /// `(ω_max·T, λ_max(M⁻¹·D)·T)` with T the servo period, ω_max = √λ_max(M⁻¹·K) for the
    /// mode's stiffness (K_θ or K_p) and D its damping (D or K_d). A zero-order-held loop
    /// needs both well below 2 (thesis §3.4.2: high stiffness needs fast servo rates).
    ///
    /// # Errors
    /// Bad finger index or non-finite θ.
    pub fn servo_margins(&self, i: usize, theta: &Vector3<f64>) -> Result<(f64, f64), HandError> {
        let f = self.fingers.get(i).ok_or_else(|| bad_finger(i))?;
        check_finite3("theta", theta)?;
        let (K, D) = match &self.modes[i] {
            ControlMode::Position { .. } => (self.config.position_kp, self.config.position_kd),
            ControlMode::Stiffness { K_theta, .. } => (*K_theta, self.config.damping),
        };
        let T = 1.0 / self.config.servo_rate_hz;
        let w = f.max_natural_frequency(theta, &K)?;
        // λ_max(M⁻¹D) = ω_max² for "stiffness" D.
        let d = f.max_natural_frequency(theta, &D)?.powi(2);
        Ok((w * T, d * T))
    }

    /// The control law of finger `i` at time `time` for measured state `s` (pure: no
    /// tick logic, no tension distribution). N·m.
    pub fn control_law(&self, i: usize, time: f64, s: &FingerState) -> Vector3<f64> {
        let c = &self.config;
        let tau_g = self.fingers[i].gravity_torque(&s.theta, &c.gravity);
        match &self.modes[i] {
            ControlMode::Position {
                from,
                to,
                t_start,
                duration,
            } => {
                let (q, qd) = ramp(from, to, *t_start, *duration, time);
                c.position_kp * (q - s.theta) + c.position_kd * (qd - s.theta_dot) + tau_g
            }
            ControlMode::Stiffness {
                K_theta,
                from,
                theta_d,
                t_start,
                ramp: T,
            } => {
                let (qd, _) = ramp(from, theta_d, *t_start, *T, time);
                K_theta * (qd - s.theta) - c.damping * s.theta_dot + tau_g
            }
        }
    }

    /// Call every physics step with the simulation time (s, non-decreasing) and the measured
    /// state. Computes a new command when a servo tick is due (ticks at `k / servo_rate_hz`),
    /// otherwise returns the held command (zero-order hold).
    ///
    /// # Errors
    /// Bad input (non-finite state, time going backwards); solver failures.
    pub fn update(&mut self, time: f64, state: &HandState) -> Result<&HandCommand, HandError> {
        check_time("time", time)?;
        if time < self.last_time {
            return Err(HandError::InvalidInput {
                field: "time",
                reason: format!(
                    "{time} s is before the previous call at {} s",
                    self.last_time
                ),
            });
        }
        self.last_time = time;
        // The tick index of `time`; the 1e-6 slack absorbs rounding of time = n·dt.
        let k = (time * self.config.servo_rate_hz + 1e-6).floor().max(0.0) as u64;
        if self.command.is_none() || k >= self.next_tick {
            let cmd = self.tick(k, time, state)?;
            self.command = Some(cmd);
            self.next_tick = k + 1;
        }
        self.command.as_ref().ok_or_else(|| HandError::Solver {
            what: "controller",
            status: "no command computed".into(),
        })
    }

    /// One servo tick, unconditionally: control law, tension distribution, motor positions.
    ///
    /// # Errors
    /// As [`HandController::update`].
    pub fn tick(&mut self, k: u64, time: f64, state: &HandState) -> Result<HandCommand, HandError> {
        let mut out = [FingerCommand {
            torque_requested: Vector3::zeros(),
            torque: Vector3::zeros(),
            tensions: Vector4::zeros(),
            motor_positions: Vector4::zeros(),
            saturated: false,
        }; 3];
        // Validate everything before touching the controller's memory.
        for s in &state.fingers {
            check_finite3("theta", &s.theta)?;
            check_finite3("theta_dot", &s.theta_dot)?;
        }
        for (i, cmd) in out.iter_mut().enumerate() {
            let s = &state.fingers[i];
            self.last_theta[i] = s.theta;
            let tau = self.control_law(i, time, s);
            let outcome = self.distributors[i].distribute(&tau, &self.t_prev[i])?;
            let t = outcome.tensions();
            self.t_prev[i] = t;
            *cmd = FingerCommand {
                torque_requested: tau,
                torque: self.routing.torque(&t),
                tensions: t,
                motor_positions: self.routing.motor_positions(&s.theta, &t),
                saturated: matches!(outcome, TensionOutcome::Saturated { .. }),
            };
        }
        Ok(HandCommand {
            tick: k,
            time,
            fingers: out,
        })
    }
}

fn bad_finger(i: usize) -> HandError {
    HandError::InvalidInput {
        field: "finger",
        reason: format!("index {i}, the hand has 3 fingers"),
    }
}

fn check_duration(field: &'static str, d: f64) -> Result<(), HandError> {
    if d.is_finite() && d >= 0.0 {
        Ok(())
    } else {
        Err(HandError::InvalidInput {
            field,
            reason: format!("{d} s; must be finite and ≥ 0"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn setup(rate: f64) -> (HandModel, HandController, HandState) {
        let hand = HandModel::graspbench_hand().unwrap();
        let mut st = HandState::default();
        for f in &mut st.fingers {
            f.theta = Vector3::new(0.0, 0.2, 0.4);
        }
        let cfg = ControllerConfig {
            servo_rate_hz: rate,
            ..Default::default()
        };
        let c = HandController::new(&hand, cfg, &st).unwrap();
        (hand, c, st)
    }

    #[test]
    fn zero_order_hold_between_ticks() {
        let (_, mut c, mut st) = setup(100.0);
        let dt = 1e-3;
        let first = *c.update(0.0, &st).unwrap();
        assert_eq!(first.tick, 0);
        let mut ticks = vec![first.tick];
        for n in 1..=35 {
            // state changes every physics step; the command only at 10 ms ticks
            st.fingers[0].theta[1] = 0.2 + 1e-3 * n as f64;
            let cmd = *c.update(n as f64 * dt, &st).unwrap();
            if n % 10 == 0 {
                assert_eq!(cmd.tick, n / 10, "tick due at step {n}");
                assert_ne!(cmd.fingers[0].torque, first.fingers[0].torque);
            } else {
                assert_eq!(cmd.tick, *ticks.last().unwrap(), "held at step {n}");
            }
            ticks.push(cmd.tick);
        }
        assert!(
            c.update(0.01, &st).is_err(),
            "time going backwards is an error"
        );
        let hand = HandModel::graspbench_hand().unwrap();
        for bad in [10.0, 2000.0, f64::NAN] {
            let cfg = ControllerConfig {
                servo_rate_hz: bad,
                ..Default::default()
            };
            assert!(matches!(
                HandController::new(&hand, cfg, &st),
                Err(HandError::InvalidInput {
                    field: "servo_rate_hz",
                    ..
                })
            ));
        }
    }

    #[test]
    fn holding_torque_is_gravity_compensation_and_tendons_deliver_it() {
        let (hand, mut c, st) = setup(1000.0);
        let cmd = *c.update(0.0, &st).unwrap();
        for (i, fc) in cmd.fingers.iter().enumerate() {
            let g = hand.fingers[i].gravity_torque(&st.fingers[i].theta, &c.config().gravity);
            assert!(
                (fc.torque_requested - g).norm() < 1e-15,
                "{} vs {g}",
                fc.torque_requested
            );
            assert!(!fc.saturated);
            assert!((fc.torque - g).norm() < 1e-7, "Rᵀt {} vs τ {g}", fc.torque);
            let r = c.routing();
            assert!(fc.tensions.min() >= r.t_min);
            // motor positions reproduce the tensions through the series-elastic tendons
            let t = r.tensions(&fc.motor_positions, &st.fingers[i].theta);
            assert!((t - fc.tensions).amax() < 1e-9);
            assert!((fc.tendon_torque(r, &st.fingers[i].theta) - fc.torque).norm() < 1e-9);
        }
        // gravity torque is nonzero for a bent finger (so the check above is not vacuous)
        assert!(cmd.fingers[0].torque_requested.norm() > 1e-3);
    }

    /// The thesis' sequence: move-fingers-to the approach points (position control), then
    /// grasp-at (stiffness control) with the planned K_θ and set point; torque continuous at
    /// the switch, and at the contact posture the stiffness law delivers Jᵀf + τ_g.
    #[test]
    fn move_fingers_to_then_grasp_at() {
        let (hand, mut c, mut st) = setup(500.0);
        let c0 = hand.nominal_grasp_centre;
        let normals = [Vector3::x(), Vector3::y(), -Vector3::x()];
        let plans: Vec<FingerGraspPlan> = (0..3)
            .map(|i| {
                let n = normals[i];
                let g = FingerGrasp {
                    p: c0 + 0.02 * n,
                    n,
                    f: -1.0 * n,
                    K_F: Matrix3::identity() * 800.0,
                };
                plan_finger_grasp(&hand.fingers[i], &hand.tendons, &g, 0.01).unwrap()
            })
            .collect();
        for (i, p) in plans.iter().enumerate() {
            assert!(p.tendon_bound.within, "finger {i}: {:?}", p.tendon_bound);
            c.move_fingers_to(i, &p.approach.theta, 0.0, 0.5).unwrap();
        }
        // mid-trajectory the reference moves smoothly; at the end it is the approach posture
        let mid = c.control_law(0, 0.25, &st.fingers[0]);
        assert!(mid.norm() > 0.0);
        for (i, p) in plans.iter().enumerate() {
            st.fingers[i].theta = p.approach.theta;
        }
        let at_end = *c.update(0.6, &st).unwrap();
        for (i, fc) in at_end.fingers.iter().enumerate() {
            let g = hand.fingers[i].gravity_torque(&st.fingers[i].theta, &c.config().gravity);
            assert!(
                (fc.torque_requested - g).norm() < 1e-12,
                "finger {i} at its approach point"
            );
        }
        // switch to stiffness control: first torque equals gravity compensation (continuous)
        for (i, p) in plans.iter().enumerate() {
            c.grasp_at(i, &p.stiffness.K_theta, &p.theta_d, 0.6, 0.2)
                .unwrap();
        }
        let sw = *c.update(0.602, &st).unwrap();
        for (i, fc) in sw.fingers.iter().enumerate() {
            let g = hand.fingers[i].gravity_torque(&st.fingers[i].theta, &c.config().gravity);
            let jump = (fc.torque_requested - g).norm();
            assert!(
                jump < 1e-3 * g.norm().max(1e-3),
                "finger {i}: torque jump {jump:.3e} at switch"
            );
        }
        // at the contact posture after the ramp: τ = Jᵀf + τ_g (the planned contact force)
        for (i, p) in plans.iter().enumerate() {
            st.fingers[i].theta = p.contact.theta;
        }
        let held = *c.update(1.0, &st).unwrap();
        for (i, p) in plans.iter().enumerate() {
            let fi = &hand.fingers[i];
            let g = fi.gravity_torque(&p.contact.theta, &c.config().gravity);
            let J = fi.jacobian_point(&p.contact.theta, &p.contact.p_D_contact);
            let want = J.transpose() * (-1.0 * normals[i]) + g;
            let got = held.fingers[i].torque_requested;
            assert!(
                (got - want).norm() < 1e-9,
                "finger {i}: τ {got} vs Jᵀf + τ_g {want}"
            );
            // and the contact point is on the face
            let pc = fi.forward(&p.contact.theta).X_H_D() * Point3::from(p.contact.p_D_contact);
            assert!((pc.coords - (c0 + 0.02 * normals[i])).norm() < 1e-8);
        }
        // bad requests
        assert!(matches!(
            c.move_fingers_to(1, &Vector3::new(2.0, 0.0, 0.0), 1.0, 0.1),
            Err(HandError::JointLimit { finger: 1, .. })
        ));
        assert!(
            c.grasp_at(3, &Matrix3::identity(), &Vector3::zeros(), 0.0, 0.0)
                .is_err()
        );
    }

    /// Rigid-body dynamics of a free finger (palm fixed): M θ̈ + h(θ, θ̇) = τ − τ_g(θ), with
    /// the Coriolis/centrifugal term from Christoffel symbols of M (∂M/∂θ by central
    /// differences). Semi-implicit Euler at `dt`. Test-only stand-in for the simulator.
    fn accel(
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
        f.mass_matrix(th)
            .cholesky()
            .unwrap()
            .solve(&(tau - f.gravity_torque(th, g) - h))
    }

    /// Run the hand under the controller for `duration` s of physics at `dt`; returns the final
    /// state and the largest |θ − target| of finger 0 over the last 20% of the run.
    fn simulate(
        c: &mut HandController,
        hand: &HandModel,
        st: &mut HandState,
        t0: f64,
        duration: f64,
        dt: f64,
        target: &Vector3<f64>,
    ) -> f64 {
        let steps = (duration / dt).round() as usize;
        let g = c.config().gravity;
        let mut worst_tail: f64 = 0.0;
        for n in 0..steps {
            let t = t0 + n as f64 * dt;
            let cmd = *c.update(t, st).unwrap();
            for i in 0..3 {
                let s = &mut st.fingers[i];
                let a = accel(
                    &hand.fingers[i],
                    &s.theta,
                    &s.theta_dot,
                    &cmd.fingers[i].torque,
                    &g,
                );
                s.theta_dot += a * dt;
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

    #[test]
    fn closed_loop_position_mode_reaches_the_approach_point() {
        let (hand, mut c, mut st) = setup(1000.0);
        let n = Vector3::x();
        let p = hand.nominal_grasp_centre + 0.02 * n;
        let goal = hand.fingers[0].ik_tangent(&p, &n, 0.01).unwrap().theta;
        c.move_fingers_to(0, &goal, 0.0, 0.3).unwrap();
        let hold = st.fingers[1].theta;
        let e = simulate(&mut c, &hand, &mut st, 0.0, 0.8, 1e-4, &goal);
        assert!(e < 1e-4, "tracking error over the last 0.16 s: {e:.3e} rad");
        let drift = (st.fingers[1].theta - hold).amax();
        assert!(
            drift < 1e-4,
            "held finger drifted by {drift:.3e} rad: {} vs {hold}",
            st.fingers[1].theta
        );
        let tip = hand.fingers[0].forward(&st.fingers[0].theta).tip_centre;
        assert!(
            (tip - (p + 0.018 * n)).norm() < 1e-5,
            "tip {tip} vs approach point"
        );
        let (w, d) = c.servo_margins(1, &hold).unwrap();
        assert!(
            w < 0.5 && d < 1.0,
            "default gains at 1 kHz: ω·T {w:.3}, λ(M⁻¹D)·T {d:.3}"
        );
    }

    /// Regression: the first default position gains (K_d = 0.04/0.04/0.02 N·m·s/rad) made a
    /// *held* finger drift by 0.08 rad at 1 kHz — sampled damping on the 7e-6 kg·m² distal
    /// mode had λ(M⁻¹K_d)·T ≈ 3 > 2. `servo_margins` must flag such gains.
    #[test]
    fn servo_margins_flag_unstable_sampled_damping() {
        let hand = HandModel::graspbench_hand().unwrap();
        let mut st = HandState::default();
        for f in &mut st.fingers {
            f.theta = Vector3::new(0.0, 0.2, 0.4);
        }
        let cfg = ControllerConfig {
            position_kp: Matrix3::from_diagonal(&Vector3::new(3.0, 3.0, 1.5)),
            position_kd: Matrix3::from_diagonal(&Vector3::new(0.04, 0.04, 0.02)),
            ..Default::default()
        };
        let mut c = HandController::new(&hand, cfg, &st).unwrap();
        let (_, d) = c.servo_margins(1, &st.fingers[1].theta).unwrap();
        assert!(d > 2.0, "λ(M⁻¹K_d)·T = {d:.3} should exceed 2");
        let hold = st.fingers[1].theta;
        let _ = simulate(&mut c, &hand, &mut st, 0.0, 0.3, 1e-4, &hold);
        let drift = (st.fingers[1].theta - hold).amax();
        assert!(
            drift > 1e-3,
            "expected the sampled loop to misbehave, drift {drift:.3e}"
        );
    }

    /// Thesis §3.4.2: "High stiffness requires faster servo rates". The joint stiffness of a
    /// 1 kN/m fingertip, sampled at 50 Hz, is unstable (ω_max·T ≫ 2); at 1 kHz it settles.
    #[test]
    fn stiffness_mode_needs_a_fast_servo_rate() {
        let hand = HandModel::graspbench_hand().unwrap();
        let n = Vector3::x();
        let g = FingerGrasp {
            p: hand.nominal_grasp_centre + 0.02 * n,
            n,
            f: Vector3::zeros(),
            K_F: Matrix3::identity() * 1000.0,
        };
        let plan = plan_finger_grasp(&hand.fingers[0], &hand.tendons, &g, 0.01).unwrap();
        let K = plan.stiffness.K_theta;
        let w = hand.fingers[0]
            .max_natural_frequency(&plan.contact.theta, &K)
            .unwrap();
        let mut results = Vec::new();
        for rate in [50.0, 1000.0] {
            let mut st = HandState::default();
            for (i, f) in st.fingers.iter_mut().enumerate() {
                f.theta = if i == 0 {
                    plan.contact.theta
                } else {
                    Vector3::new(0.0, 0.2, 0.4)
                };
            }
            let cfg = ControllerConfig {
                servo_rate_hz: rate,
                ..Default::default()
            };
            let mut c = HandController::new(&hand, cfg, &st).unwrap();
            c.grasp_at(0, &K, &plan.contact.theta, 0.0, 0.0).unwrap();
            st.fingers[0].theta += Vector3::new(0.01, -0.01, 0.02); // disturbance
            let e = simulate(&mut c, &hand, &mut st, 0.0, 0.5, 1e-4, &plan.contact.theta);
            results.push((rate, w / rate, e));
        }
        let msg = format!("ω_max {w:.1} rad/s; (rate Hz, ω_max·T, tail error rad): {results:?}");
        assert!(
            results[0].1 > 2.0 && results[0].2 > 0.01,
            "50 Hz must not settle: {msg}"
        );
        assert!(
            results[1].1 < 0.5 && results[1].2 < 1e-4,
            "1 kHz must settle: {msg}"
        );
    }

    #[test]
    fn min_jerk_profile_is_smooth_and_hits_endpoints() {
        let a = Vector3::new(0.0, 0.1, 0.2);
        let b = Vector3::new(0.3, -0.1, 0.9);
        let (q0, v0) = ramp(&a, &b, 1.0, 2.0, 1.0);
        let (q1, v1) = ramp(&a, &b, 1.0, 2.0, 3.0);
        assert_eq!((q0, v0), (a, Vector3::zeros()));
        assert_eq!((q1, v1), (b, Vector3::zeros()));
        // rate is the derivative of the value (FD)
        let (qp, _) = ramp(&a, &b, 1.0, 2.0, 1.7 + 1e-6);
        let (qm, _) = ramp(&a, &b, 1.0, 2.0, 1.7 - 1e-6);
        let (_, v) = ramp(&a, &b, 1.0, 2.0, 1.7);
        assert!(((qp - qm) / 2e-6 - v).norm() < 1e-8);
    }
}
