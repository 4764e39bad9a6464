//! Simulation parameters and the contact-compliance model they imply.
//!
//! # Contact compliance
//! Rapier's contacts are *soft constraints* (Catto's "soft step"): a contact of natural
//! frequency f and damping ratio ζ behaves, to the solver, as a spring–damper
//! `k = m_eff·ω²`, `c = 2ζ·m_eff·ω` (ω = 2πf) acting on the penetration, where `m_eff` is the
//! effective mass of the contact constraint (a kinematic or fixed side counts as infinite
//! mass). A free body — the object, or a link of an impulse-joint finger, which the solver sees
//! alone — contributes `1/m_b + (r_b × n)ᵀ I_b⁻¹ (r_b × n)`; a multibody link contributes
//! `j·M̃⁻¹·jᵀ` through its whole finger (`j` the generalized Jacobian of the point's normal
//! velocity, `M̃` Rapier's augmented mass matrix, mass + h·damping):
//!
//! ```text
//! 1/m_eff = Σ_b [ 1/m_b + (r_b × n)ᵀ I_b⁻¹ (r_b × n) ]  or  j·M̃⁻¹·jᵀ   (b over the dynamic sides)
//! ```
//!
//! with `r_b` the contact point from body b's centre of mass. The solver's coefficients are
//! `erp/dt = ω/(hω + 2ζ)` and `cfm = 1/(hω(hω + 2ζ))` (h the substep); at a static equilibrium
//! its fixed point gives a penetration `d = F·h·cfm/(m_eff·erp/dt) = F/(m_eff·ω²)`, independent
//! of h and ζ. [`ContactSoftness::stiffness`] returns this `k`,
//! [`Sim::contact_normal_stiffness`](super::Sim::contact_normal_stiffness) evaluates it for a
//! contact. In series with a grasp's virtual springs it is negligible once `k ≫` the spring
//! stiffness (`docs/simulation-fidelity.md`: ≤ 0.06% at 1000×).
//!
//! Measured (`contacts::tests::contact_stiffness_matches_prediction`): an 8 mm fingertip sphere
//! at the end of a 10 g, 5 cm multibody link hinged at its other end (m_eff ≈ I_hinge/ℓ² = m/3,
//! 3.35 g) pressed on a held cube with 0.2 and 1 N: ΔF/Δd = 2.1182e6 N/m at the default 4 kHz
//! (predicted 2.1182e6, 5e-7 apart) — 2100× a 1000 N/m fingertip spring; 3.310e4 N/m at
//! 500 Hz (predicted 3.310e4, 2e-4 apart). With impulse joints the solver sees the link as a
//! free body (m/4 = 2.5 g, 1.5791e6 N/m at 4 kHz, measured before issue #5). Rapier's own contact
//! distance for a ball on the rounded hull is ≈5 nm shallower than the geometric penetration
//! at sub-µm depths (a constant offset, invisible in ΔF/Δd). These figures are with
//! [`SimConfig::friction_in_bias_pass`] off; with it on (the default) friction couples into the
//! normal impulse and F/d departs from `k` by 0.07–0.8% (`contacts::tests`).

#![allow(non_snake_case)]

use super::SimError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Natural frequency and damping ratio of a soft contact (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactSoftness {
    /// Natural frequency f, Hz (> 0).
    pub natural_frequency: f64,
    /// Damping ratio ζ (≥ 0).
    pub damping_ratio: f64,
}

impl ContactSoftness {
    /// Normal stiffness of a contact of effective mass `m_eff` (kg): `k = m_eff·(2πf)²`, N/m
    /// (module docs). Valid while the penetration-correction velocity `k·d·erp/dt/k` stays
    /// below Rapier's `max_corrective_velocity` (3 m/s with the default length unit), i.e.
    /// for any realistic grasp force.
    pub fn stiffness(&self, m_eff: f64) -> f64 {
        let omega = 2.0 * std::f64::consts::PI * self.natural_frequency;
        m_eff * omega * omega
    }

    fn validate(&self, field: &'static str) -> Result<(), SimError> {
        if !(self.natural_frequency.is_finite() && self.natural_frequency > 0.0) {
            return Err(SimError::InvalidConfig {
                field,
                value: self.natural_frequency,
                reason: "natural frequency must be finite and > 0 Hz",
            });
        }
        if !(self.damping_ratio.is_finite() && self.damping_ratio >= 0.0) {
            return Err(SimError::InvalidConfig {
                field,
                value: self.damping_ratio,
                reason: "damping ratio must be finite and ≥ 0",
            });
        }
        Ok(())
    }
}

/// Which collider pairs generate contacts. The hand never collides with itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CollisionFilter {
    /// Whether the palm's shapes collide with the object.
    pub palm: bool,
    /// Whether non-fingertip finger links collide with the object (fingertip links always do).
    pub finger_links: bool,
}

/// How the finger joints are simulated.
///
/// Measured on the scenarios (`scenario <name> --quick`, error of the measured stiffness
/// eigenvalues vs the full model): impulse joints need 8 substeps × 32 sweeps for 0.08–0.15%
/// (1.6% on `pegs`) at ≈2,000–3,000 steps/s, and 4 × 4 gives 54% — loaded chains solved by
/// projected Gauss–Seidel leak torque and creep; multibody fingers give 0.005–0.06% at
/// 2 × 4 (see [`SimConfig::substeps`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointModel {
    /// Reduced coordinates (a Rapier multibody rooted at the palm): the joints hold exactly and
    /// only contacts and joint limits go through the iterative solver, against the fingers'
    /// articulated inertia. Joint damping is Rapier's implicit per-DoF damping. The palm is a
    /// **fixed** body (a kinematic multibody root is integrated twice per substep by Rapier
    /// 0.36.1's staged solver — `world::tests::joint_torque_gives_angular_acceleration`
    /// catches it), so [`Sim::set_palm_pose`](super::Sim::set_palm_pose) moves the hand by
    /// pose updates, without imparting velocity.
    Multibody,
    /// Maximal coordinates (Rapier impulse joints) solved together with the contacts. The palm
    /// is a kinematic body. Needs many solver sweeps under load (see the type docs).
    Impulse,
}

/// Parameters of a [`Sim`](super::Sim). `Default` is the configuration the harness uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// Time step, s (0 < dt ≤ 1e-3).
    pub dt: f64,
    /// How the finger joints are simulated (default [`JointModel::Multibody`]).
    pub joints: JointModel,
    /// Solver substeps per step (Rapier's `num_solver_iterations`, ≥ 1).
    ///
    /// Default 2 (with 4 sweeps). With multibody fingers every setting from 1 × 4 up measures
    /// the scenarios' stiffness to ≤ 0.07% of the full model, but the friction of a *released*
    /// object converges more slowly: the `cube` slip onset (predicted 1.936 N, thesis Ch. 4) is
    /// measured at 1.920 N with 2 × 4, 1.535 N with 2 × 2, 0.785 N with 2 × 1 and 0.115 N with
    /// 1 × 4.
    pub substeps: usize,
    /// Gauss–Seidel sweeps per substep (Rapier's `num_internal_pgs_iterations`, ≥ 1).
    ///
    /// Default 4, not Rapier's 1 (see [`SimConfig::substeps`] for the multibody fingers; with
    /// impulse joints one sweep leaves a pseudo-velocity of ~1e-3 rad/s at rest in a pressed
    /// hold, two cut it 100×, four 4000×).
    pub pgs_iterations: usize,
    /// Stabilization (unbiased relax) sweeps per substep (≥ 1).
    pub stabilization_iterations: usize,
    /// Whether friction is also solved in the biased (penetration-correcting) pass of each
    /// substep, not only in the unbiased relax pass (Rapier's `friction_in_bias_pass`).
    ///
    /// Default `true`: with friction in the relax pass only, a sticking contact under a steady
    /// tangential load creeps (the bias pass moves the bodies with no friction to resist it).
    /// The price: friction then also reacts to the penetration-correction motion, so in a
    /// statically indeterminate hold (a fingertip pressed on a held object, `contacts::tests`)
    /// it carries part of the load and the normal/tangential split depends on the history.
    pub friction_in_bias_pass: bool,
    /// Gravity in the world frame, m/s².
    pub gravity_W: Vector3<f64>,
    /// Coulomb friction coefficient of every hand–object pair (exactly this value: both
    /// colliders carry it with the `Max` combine rule), ≥ 0.
    pub friction: f64,
    /// Softness of contacts between two non-fixed bodies (fingertip–object, also when the object
    /// is kinematic). Default 4 kHz, ζ = 1: `k ≈ 2.1e6 N/m` for a 10 g fingertip link hinged
    /// at 5 cm (module docs).
    pub contact_softness: ContactSoftness,
    /// Softness of contacts with a fixed body (unused by the hand scene, whose palm is
    /// kinematic; kept equal to `contact_softness` by default).
    pub static_contact_softness: ContactSoftness,
    /// Radius by which the object's hull is rounded, m (≥ 0). The hull is first eroded by this
    /// radius so that the rounded shape keeps the nominal faces exactly; only edges and
    /// corners get rounded (Rapier issue #455: sharp hull edges jitter).
    pub round_radius: f64,
    /// Which hand links collide with the object.
    pub collide: CollisionFilter,
    /// Rapier's length unit, m: scales its internal tolerances (prediction distance
    /// `0.02·length_unit`, maximal corrective velocity `3·length_unit` m/s).
    ///
    /// Default 1 (SI). Not smaller: Rapier also caps the *angular* joint-limit correction at
    /// `3·length_unit` rad/s, and with 0.1 a fully curled finger pushed by its torques was
    /// measured to sit 0.2 rad past a limit.
    pub length_unit: f64,
    /// Distance below which Rapier creates speculative contacts, m (> 0). They carry no force
    /// until touching and are dropped by [`Sim::contacts`](super::Sim::contacts); a smaller
    /// value is cheaper. Fingertips closing at v need `prediction_distance > v·dt`.
    pub prediction_distance: f64,
    /// A body faster than this (m/s) is reported as [`SimError::Diverged`].
    pub max_linear_speed: f64,
    /// A body spinning faster than this (rad/s) is reported as [`SimError::Diverged`].
    pub max_angular_speed: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        let contact = ContactSoftness {
            natural_frequency: 4000.0,
            damping_ratio: 1.0,
        };
        Self {
            dt: 1e-3,
            joints: JointModel::Multibody,
            substeps: 2,
            pgs_iterations: 4,
            stabilization_iterations: 1,
            friction_in_bias_pass: true,
            gravity_W: Vector3::new(0.0, 0.0, -9.81),
            friction: 1.0,
            contact_softness: contact,
            static_contact_softness: contact,
            round_radius: 5e-4,
            collide: CollisionFilter {
                palm: true,
                finger_links: true,
            },
            length_unit: 1.0,
            prediction_distance: 2e-3,
            max_linear_speed: 50.0,
            max_angular_speed: 1e4,
        }
    }
}

impl SimConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), SimError> {
        let err = |field: &'static str, value: f64, reason: &'static str| {
            Err(SimError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 1e-3) {
            return err("dt", self.dt, "must be in (0, 1e-3] s");
        }
        if self.substeps == 0 {
            return err("substeps", 0.0, "must be ≥ 1");
        }
        if self.pgs_iterations == 0 {
            return err("pgs_iterations", 0.0, "must be ≥ 1");
        }
        if self.stabilization_iterations == 0 {
            return err(
                "stabilization_iterations",
                0.0,
                "must be ≥ 1 (friction is solved in the relax pass)",
            );
        }
        if let Some(g) = self.gravity_W.iter().find(|g| !g.is_finite()) {
            return err("gravity_W", *g, "must be finite");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return err("friction", self.friction, "must be finite and ≥ 0");
        }
        self.contact_softness.validate("contact_softness")?;
        self.static_contact_softness
            .validate("static_contact_softness")?;
        if !(self.round_radius.is_finite() && self.round_radius >= 0.0) {
            return err(
                "round_radius",
                self.round_radius,
                "must be finite and ≥ 0 m",
            );
        }
        if !(self.length_unit.is_finite() && self.length_unit > 0.0) {
            return err("length_unit", self.length_unit, "must be finite and > 0 m");
        }
        if !(self.prediction_distance.is_finite() && self.prediction_distance > 0.0) {
            return err(
                "prediction_distance",
                self.prediction_distance,
                "must be finite and > 0 m",
            );
        }
        if self.max_linear_speed.is_nan() || self.max_linear_speed <= 0.0 {
            return err("max_linear_speed", self.max_linear_speed, "must be > 0 m/s");
        }
        if self.max_angular_speed.is_nan() || self.max_angular_speed <= 0.0 {
            return err(
                "max_angular_speed",
                self.max_angular_speed,
                "must be > 0 rad/s",
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid() {
        SimConfig::default().validate().expect("default config");
    }

    #[test]
    fn invalid_fields_are_named() {
        type Mutation = Box<dyn Fn(&mut SimConfig)>;
        let cases: Vec<(Mutation, &str)> = vec![
            (Box::new(|c| c.dt = 2e-3), "dt"),
            (Box::new(|c| c.dt = 0.0), "dt"),
            (Box::new(|c| c.substeps = 0), "substeps"),
            (Box::new(|c| c.friction = -0.1), "friction"),
            (Box::new(|c| c.gravity_W.z = f64::NAN), "gravity_W"),
            (
                Box::new(|c| c.contact_softness.natural_frequency = 0.0),
                "contact_softness",
            ),
            (
                Box::new(|c| c.static_contact_softness.damping_ratio = -1.0),
                "static_contact_softness",
            ),
            (Box::new(|c| c.round_radius = -1e-3), "round_radius"),
            (Box::new(|c| c.length_unit = 0.0), "length_unit"),
        ];
        for (mutate, expected) in cases {
            let mut c = SimConfig::default();
            mutate(&mut c);
            match c.validate() {
                Err(SimError::InvalidConfig { field, .. }) => assert_eq!(field, expected),
                other => panic!("expected InvalidConfig({expected}), got {other:?}"),
            }
        }
    }

    /// The closed form k = m·ω² equals the solver's fixed point m·(erp/dt)/(h·cfm) computed
    /// from Rapier's own coefficient formulas, for any substep and damping ratio.
    #[test]
    fn stiffness_matches_rapier_soft_constraint_fixed_point() {
        use rapier3d_f64::dynamics::SpringCoefficients;
        for &(f, zeta, h) in &[
            (2000.0, 1.0, 2.5e-4),
            (60.0, 10.0, 1e-3),
            (500.0, 0.3, 1.25e-4),
        ] {
            let s = SpringCoefficients::new(f, zeta);
            let m = 0.013;
            let fixed_point = m * s.erp_inv_dt(h) / (h * s.cfm_coeff(h));
            let k = ContactSoftness {
                natural_frequency: f,
                damping_ratio: zeta,
            }
            .stiffness(m);
            assert!(
                (fixed_point - k).abs() <= 1e-9 * k,
                "f {f} ζ {zeta} h {h}: solver fixed point {fixed_point} vs m ω² {k}"
            );
        }
    }
}
