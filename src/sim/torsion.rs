//! Soft-finger contacts: torsional friction about the contact normal (thesis §2.3.1, §2.4.4).
//!
//! Rapier's contacts are points with a Coulomb cone: no moment about the normal (a hard
//! finger). A soft finger's rubber pad adds one: an angular spring about the normal, the
//! thesis' soft-finger spring (Eq. 3.30's angular springs), with the torsional Coulomb limit
//! `|m_n| ≤ μ_t·f_n` (μ_t in m, as `ContactModel::SoftFinger`). It is applied here as a
//! moment pair on the object and the fingertip link, per physics step, from the state after
//! the previous one:
//! - the elastic twist `φ` integrates the object's spin relative to the link about the
//!   contact normal `n` (the force-weighted mean of the link's contact normals);
//! - the moment on the object is `m = −k·φ − c·ω_rel`, clamped to `μ_t·f_n` with `f_n` the
//!   link's total normal force; when `k·|φ|` exceeds the limit the pad slides and `φ` is reset
//!   to the limit (Coulomb: the elastic twist never stores more than the limit);
//! - losing contact resets the twist (a new touch starts relaxed).
//!
//! The moment is explicit (one step behind the solver), which is stable while
//! `k·dt²/I < 1` for the smaller of the two bodies' inertias about `n`
//! ([`TorsionSpring::max_stiffness`] states the bound used by the planner); at rest it is the
//! exact spring, so a measured stiffness sees `k` exactly. [`super::Sim::object_contact_wrench`]
//! includes it.

use super::SimError;
use nalgebra::Vector3;

/// A soft contact's pad: torsional stiffness and damping about the normal, and its Coulomb
/// limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsionSpring {
    /// Torsional stiffness, N·m/rad (> 0).
    pub stiffness: f64,
    /// Torsional damping, N·m·s/rad (≥ 0).
    pub damping: f64,
    /// Torsional friction coefficient μ_t, m (≥ 0): the pad slides past `μ_t·f_n`.
    pub mu_t: f64,
}

impl TorsionSpring {
    /// Checks that every field is finite and in range.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: &str, value: f64, reason: &'static str| SimError::InvalidInput {
            what: format!("torsion.{what}"),
            value,
            reason,
        };
        if !(self.stiffness.is_finite() && self.stiffness > 0.0) {
            return Err(bad("stiffness", self.stiffness, "must be finite and > 0"));
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(bad("damping", self.damping, "must be finite and ≥ 0"));
        }
        if !(self.mu_t.is_finite() && self.mu_t >= 0.0) {
            return Err(bad("mu_t", self.mu_t, "must be finite and ≥ 0"));
        }
        Ok(())
    }

    /// The largest stiffness the explicit moment integrates stably for a body of rotational
    /// inertia `inertia` (kg·m²) about the normal at step `dt` (s): `k·dt²/I ≤ 1/4`, a factor
    /// of 16 inside the explicit spring's bound `ω·dt < 2`.
    pub fn max_stiffness(inertia: f64, dt: f64) -> f64 {
        0.25 * inertia / (dt * dt)
    }
}

/// One pad's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TorsionState {
    pub spring: TorsionSpring,
    /// Elastic twist of the object relative to the link about the normal, rad.
    pub phi: f64,
    /// The moment applied on the object at the last step, about `normal_W`, N·m.
    pub moment: f64,
    /// The normal it was applied about (object's outward normal), in W.
    pub normal_W: Vector3<f64>,
    /// `μ_t·f_n` at the last step, N·m.
    pub limit: f64,
    /// Whether the pad slid at the last step.
    pub sliding: bool,
}

impl TorsionState {
    pub fn new(spring: TorsionSpring) -> Self {
        Self {
            spring,
            phi: 0.0,
            moment: 0.0,
            normal_W: Vector3::zeros(),
            limit: 0.0,
            sliding: false,
        }
    }

    /// Lost contact: relaxed, nothing applied.
    pub fn release(&mut self) {
        self.phi = 0.0;
        self.moment = 0.0;
        self.limit = 0.0;
        self.sliding = false;
    }

    /// Advances the pad by `dt` with relative spin `w_rel` (object minus link, about `n_W`,
    /// rad/s) and normal force `f_n` (N); returns the moment on the object about `n_W`, N·m.
    pub fn advance(&mut self, n_W: Vector3<f64>, f_n: f64, w_rel: f64, dt: f64) -> f64 {
        let s = self.spring;
        self.phi += w_rel * dt;
        self.limit = s.mu_t * f_n.max(0.0);
        self.sliding = s.stiffness * self.phi.abs() > self.limit;
        if self.sliding {
            self.phi = self.phi.signum() * self.limit / s.stiffness;
        }
        self.moment = (-s.stiffness * self.phi - s.damping * w_rel).clamp(-self.limit, self.limit);
        self.normal_W = n_W;
        self.moment
    }
}

/// What a soft contact's pad did at the last step ([`super::Sim::torsion`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsionReading {
    /// The moment on the object about the contact normal, N·m.
    pub moment: f64,
    /// The normal (the object's outward normal at the contact), in W.
    pub normal_W: Vector3<f64>,
    /// The Coulomb limit `μ_t·f_n`, N·m.
    pub limit: f64,
    /// The elastic twist, rad.
    pub twist: f64,
    /// Whether the pad slid.
    pub sliding: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pad() -> TorsionState {
        TorsionState::new(TorsionSpring {
            stiffness: 0.1,
            damping: 0.0,
            mu_t: 0.01,
        })
    }

    /// Below the limit the pad is the spring `−k·φ`; past it the moment stays at `μ_t·f_n`
    /// and the twist stops growing; reversing unloads elastically from the limit; losing
    /// contact relaxes it.
    #[test]
    fn the_pad_is_a_spring_with_a_coulomb_limit() {
        let mut p = pad();
        let n = Vector3::z();
        let (f_n, dt) = (2.0, 1e-3);
        // 0.1 rad/s for 0.1 s: φ = 0.01 rad, m = −1e-3 N·m < 0.02 N·m limit.
        for _ in 0..100 {
            p.advance(n, f_n, 0.1, dt);
        }
        assert!((p.phi - 0.01).abs() < 1e-12 && (p.moment + 1e-3).abs() < 1e-12 && !p.sliding);
        // On to 0.3 rad: the spring would give 0.03 > 0.02: it slides at the limit.
        for _ in 0..2900 {
            p.advance(n, f_n, 0.1, dt);
        }
        assert!(p.sliding && (p.moment + 0.02).abs() < 1e-12, "{p:?}");
        assert!(
            (p.phi - 0.2).abs() < 1e-12,
            "the twist is held at μ_t·f_n/k: {}",
            p.phi
        );
        // Back by 0.05 rad: elastic again, from the limit.
        for _ in 0..500 {
            p.advance(n, f_n, -0.1, dt);
        }
        assert!(!p.sliding && (p.moment + 0.015).abs() < 1e-9, "{p:?}");
        // A smaller normal force lowers the limit.
        p.advance(n, 0.5, 0.0, dt);
        assert!(p.sliding && (p.moment + 0.005).abs() < 1e-12, "{p:?}");
        p.release();
        assert_eq!((p.phi, p.moment), (0.0, 0.0));
    }

    /// In the simulator: a 4 × 4 × 2 cm box (0.2 kg) rests on a fixed 5 cm ball (stable: the
    /// ball's radius exceeds the box's centre-of-mass height), a point contact with μ = 0.8,
    /// and a moment about the vertical normal is ramped up. Without a pad the box spins at
    /// once (Rapier's point contact has no torsional friction). With one it holds as the spring
    /// (twist = m/k) until the moment reaches μ_t·f_n = μ_t·m·g, then spins: the onset is
    /// within 2% of the limit, and the pad's moment, part of the contact wrench, balances the
    /// applied one while it holds.
    #[test]
    fn a_pad_holds_a_point_contact_up_to_mu_t_times_the_normal_force() {
        use crate::screw::Wrench;
        use crate::sim::fixtures::palm;
        use crate::sim::{ArticulationSpec, ObjectSpec, Primitive, ShapeSpec, Sim, SimConfig};
        use nalgebra::{Isometry3, Point3};
        let (m, g, mu_t, k) = (0.2, 9.81, 0.004, 1.0);
        let ball = ArticulationSpec {
            links: vec![palm(vec![ShapeSpec {
                X_LS: Isometry3::identity(),
                shape: Primitive::Sphere { radius: 0.05 },
            }])],
            joints: vec![],
        };
        // (the moment when the pad first slides, when the box first spins, worst balance)
        let run = |pad: bool| -> (Option<f64>, Option<f64>, f64) {
            let cube = ObjectSpec::cuboid(
                Vector3::new(0.02, 0.02, 0.01),
                m,
                Isometry3::translation(0.0, 0.0, 0.06),
            );
            let cfg = SimConfig {
                friction: 0.8,
                ..SimConfig::default()
            };
            let mut sim = Sim::new(cfg, &ball, Isometry3::identity(), &cube).unwrap();
            if pad {
                let spring = TorsionSpring {
                    stiffness: k,
                    damping: 2.0 * (k * 5e-5_f64).sqrt(),
                    mu_t,
                };
                sim.set_torsion(0, Some(spring)).unwrap();
            }
            for _ in 0..300 {
                sim.step().unwrap();
            }
            let limit = mu_t * m * g;
            let rate = 0.5 * limit; // N·m/s: the limit in 2 s
            let mut worst_balance = 0.0f64;
            let mut slid = None;
            for i in 0..3000 {
                let t = i as f64 * 1e-3;
                let moment = rate * t;
                let com = sim.object_pose() * cube.com_O;
                let w = Wrench::new(Vector3::zeros(), Vector3::z() * moment);
                sim.apply_object_wrench(&w, &com).unwrap();
                sim.step().unwrap();
                let spin = sim.object_velocity().rotation.z;
                if spin.abs() > 0.05 {
                    return (slid, Some(moment), worst_balance);
                }
                if pad && slid.is_none() && sim.torsion(0).unwrap().sliding {
                    slid = Some(moment);
                }
                if pad && moment > 0.3 * limit && moment < 0.9 * limit {
                    let r = sim.torsion(0).unwrap();
                    let held = sim
                        .object_contact_wrench(&Point3::from(com.coords))
                        .moment
                        .z;
                    worst_balance = worst_balance.max((held + moment).abs() / moment);
                    assert!(!r.sliding, "slid at {moment} N·m: {r:?}");
                    // The twist is about the object's outward normal, −z here.
                    let twist_z = r.twist * r.normal_W.z;
                    assert!(
                        (twist_z - moment / k).abs() < 0.05 * moment / k,
                        "twist {twist_z} vs m/k {}",
                        moment / k
                    );
                }
            }
            (slid, None, worst_balance)
        };
        let limit = mu_t * m * g;
        let (_, bare, _) = run(false);
        // At once: it turns at 0.05 rad/s after 37 ms of the ramp, its inertia alone.
        assert!(
            bare.is_some_and(|m| m < 0.05 * limit),
            "a bare point contact spins at once: {bare:?}"
        );
        let (slid, spun, balance) = run(true);
        let onset = slid.expect("the pad slides past the limit");
        assert!(
            (onset / limit - 1.0).abs() < 0.02,
            "onset {onset} N·m vs μ_t·f_n {limit}"
        );
        let spun = spun.expect("and the box spins");
        assert!(spun > onset && spun < 1.05 * limit, "spins at {spun} N·m");
        assert!(
            balance < 0.05,
            "the pad's moment balances the applied one within {balance}"
        );
    }

    #[test]
    fn bad_springs_are_rejected() {
        let ok = TorsionSpring {
            stiffness: 0.1,
            damping: 0.0,
            mu_t: 0.0,
        };
        assert!(ok.validate().is_ok());
        for (s, what) in [
            (
                TorsionSpring {
                    stiffness: 0.0,
                    ..ok
                },
                "stiffness",
            ),
            (
                TorsionSpring {
                    damping: f64::NAN,
                    ..ok
                },
                "damping",
            ),
            (TorsionSpring { mu_t: -1.0, ..ok }, "mu_t"),
        ] {
            let e = s.validate().unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
        }
    }
}
