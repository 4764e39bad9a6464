//! Cor. 4.1 (thesis §4.2.1): the stiffness scale for which no finger slips under a bounded
//! disturbance, computed in O(n) from the support function of the bound
//! ([`SlipModel::stiffness_scale`]).
//!
//! # Which scale
//! Scaling every stiffness by `s` *keeping the forces* (`σ₀ → σ₀/s`, Algorithm 3.1) scales the
//! response to a load by `1/s` and `K_F` by `s`, so the force change at the fingers,
//! `K_F (d + δ × r)`, is unchanged: for loads whose response is a pure translation the slip
//! onset does not depend on `s` at all (the test `onset_is_independent_of_keep_force_scale`),
//! and otherwise only through `Kp` and the cone turning. The lever that keeps fingers stuck is the
//! preload: scaling the stiffnesses *keeping the compressions* (the bias positions of the hand,
//! §4.2.2) scales `F₀` by `s` while the force change under a given load stays the same, so the
//! onset load scales by `s` and a finite scale always exists. That is the scale
//! [`SlipModel::stiffness_scale`] returns.

use super::{EventKind, FingerKind, SlipError, SlipModel, maximize_on_circle};
use crate::screw::Wrench;
use nalgebra::{Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// A bound on the external disturbance wrench (about the model's reference point), for
/// Cor. 4.1. Both are symmetric about zero.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum WrenchBound {
    /// `|f_j| ≤ half_width.force_j`, `|m_j| ≤ half_width.moment_j`.
    Box {
        /// Half-widths, N and N·m (≥ 0).
        half_width: Wrench,
    },
    /// `‖f‖ ≤ force` and `‖m‖ ≤ moment`.
    Ball {
        /// Force radius, N (≥ 0).
        force: f64,
        /// Moment radius, N·m (≥ 0).
        moment: f64,
    },
}

impl WrenchBound {
    fn validate(&self) -> Result<(), SlipError> {
        let vals: Vec<f64> = match self {
            WrenchBound::Box { half_width } => half_width.to_vector().iter().copied().collect(),
            WrenchBound::Ball { force, moment } => vec![*force, *moment],
        };
        for v in vals {
            if !v.is_finite() {
                return Err(SlipError::NonFinite { field: "bound" });
            }
            if v < 0.0 {
                return Err(SlipError::OutOfRange {
                    field: "bound",
                    value: v,
                    expected: "≥ 0",
                });
            }
        }
        Ok(())
    }

    /// Support function `h(v) = max_{W ∈ B} v·W` and its maximizer, `v = (v_f, v_m)`.
    fn support(&self, v: &Vector6<f64>) -> (f64, Vector6<f64>) {
        match self {
            WrenchBound::Box { half_width } => {
                let h = half_width.to_vector();
                let w = Vector6::from_fn(|i, _| h[i] * v[i].signum());
                (v.dot(&w), w)
            }
            WrenchBound::Ball { force, moment } => {
                let vf = v.fixed_rows::<3>(0).into_owned();
                let vm = v.fixed_rows::<3>(3).into_owned();
                let wf = if vf.norm() > 0.0 {
                    vf * (*force / vf.norm())
                } else {
                    Vector3::zeros()
                };
                let wm = if vm.norm() > 0.0 {
                    vm * (*moment / vm.norm())
                } else {
                    Vector3::zeros()
                };
                let w = Vector6::new(wf.x, wf.y, wf.z, wm.x, wm.y, wm.z);
                (force * vf.norm() + moment * vm.norm(), w)
            }
        }
    }
}

/// Result of [`SlipModel::stiffness_scale`] (Cor. 4.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StiffnessScale {
    /// Smallest factor `s` on every stiffness (compressions kept, so preloads scale by `s`) for
    /// which no finger slips or loses contact under any wrench of the bound (to first order);
    /// `< 1` means the current springs have margin. 0 for a zero bound.
    pub scale: f64,
    /// Each finger's own smallest scale, in the order of [`SlipModel::fingers`].
    pub per_finger: Vec<f64>,
    /// The finger that sets the scale (`None` for a zero bound).
    pub critical_contact: Option<usize>,
    /// The worst wrench of the bound for that finger.
    pub critical_wrench: Wrench,
    /// What it does there.
    pub kind: EventKind,
}

impl SlipModel {
    /// Cor. 4.1: the smallest scale `s` of every stiffness (compressions kept, preloads `s F₀`)
    /// for which no finger slips or loses contact under any disturbance of `bound`, to first
    /// order (module docs: the force at finger `i` is `s F₀ + G W` with `G = J K⁻¹` independent of
    /// `s`). Per finger and unit tangent `e`, sticking needs
    /// `s (μ f_n₀ − e·f_t₀) ≥ h_B(Gᵀ(e − μ n̂_c))`, `h_B` the support function of the bound, so
    /// `s = max_e h_B(·)/(μ f_n₀ − e·f_t₀)`: for planar fingers `e = ±t`, else a 1-D maximization
    /// over the tangent circle (720 samples refined by golden section). Torsion and contact loss
    /// likewise. O(n).
    pub fn stiffness_scale(&self, bound: &WrenchBound) -> Result<StiffnessScale, SlipError> {
        bound.validate()?;
        let c = self.compliance()?;
        let mut per_finger = Vec::with_capacity(self.fingers.len());
        let mut best: (f64, Option<usize>, Vector6<f64>, EventKind) =
            (0.0, None, Vector6::zeros(), EventKind::Slip);
        for i in 0..self.fingers.len() {
            let f = &self.fingers[i];
            let (a0, a, c0, cm, tau0, tau) = self.affine(i);
            // Gradients with respect to W: x = C W.
            let ga = c.transpose() * a;
            let gt = c.transpose() * tau;
            let gc0 = c.transpose() * cm.row(0).transpose();
            let gc1 = c.transpose() * cm.row(1).transpose();
            let mut cands: Vec<(f64, Vector6<f64>, EventKind)> = Vec::new();
            // Contact loss: s a0 + ga·W ≥ 0.
            {
                let (h, w) = bound.support(&(-ga));
                cands.push((ratio_scale(h, a0), w, EventKind::LossOfContact));
            }
            if f.kind == FingerKind::Stick {
                let mu = f.mu;
                let eval = |phi: f64| {
                    let e = Vector2::new(phi.cos(), phi.sin());
                    let v = gc0 * e.x + gc1 * e.y - ga * mu;
                    let (h, w) = bound.support(&v);
                    (ratio_scale(h, mu * a0 - e.dot(&c0)), w)
                };
                // The samples include φ = 0 and π, so planar loads on planar fingers are exact.
                let (phi, _) = maximize_on_circle(|p| eval(p).0);
                let (s, w) = eval(phi);
                cands.push((s, w, EventKind::Slip));
                if f.torsion.is_some() {
                    for sign in [1.0, -1.0] {
                        let (h, w) = bound.support(&(gt * sign - ga * f.mu_t));
                        cands.push((
                            ratio_scale(h, f.mu_t * a0 - sign * tau0),
                            w,
                            EventKind::TorsionalSlip,
                        ));
                    }
                }
            }
            let (s, w, kind) =
                cands
                    .into_iter()
                    .fold((0.0, Vector6::zeros(), EventKind::Slip), |b, c| {
                        if c.0 > b.0 { c } else { b }
                    });
            per_finger.push(s);
            if s > best.0 {
                best = (s, Some(f.contact), w, kind);
            }
        }
        Ok(StiffnessScale {
            scale: best.0,
            per_finger,
            critical_contact: best.1,
            critical_wrench: Wrench::from_vector(&best.2),
            kind: best.3,
        })
    }
}

/// `h / den` for a needed scale `s·den ≥ h` (`den > 0` when the equilibrium sticks strictly);
/// a non-positive `den` with a positive `h` means no scale suffices (∞).
fn ratio_scale(h: f64, den: f64) -> f64 {
    if h <= 0.0 {
        0.0
    } else if den > 0.0 {
        h / den
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::screw::Twist;
    use crate::slip::fixtures::cube4;
    use crate::slip::{ContactStatus, Kinematics};
    use crate::stiffness::SpringSet;
    use nalgebra::Point3;
    use proptest::prelude::*;

    /// A copy with every stiffness multiplied by `s`, keeping the compressions.
    fn scaled_keep_compressions(set: &SpringSet, s: f64) -> SpringSet {
        let mut out = set.clone();
        for l in &mut out.linear {
            l.stiffness *= s;
        }
        for a in &mut out.angular {
            a.stiffness *= s;
        }
        out
    }

    #[test]
    fn onset_is_independent_of_keep_force_scale() {
        // Derivation (module docs): scaling k by s keeping forces gives K(s) = s Ks + Kp; a pure
        // force at the centre of this symmetric grasp has a pure-translation response, on which
        // Kp does not act, so x(s) = x(1)/s and K_F(s) x(s) = K_F x(1): the onset is unchanged.
        let (c, s) = cube4(1000.0, 1.0, 0.5, 0.02);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let w = Wrench::new(Vector3::new(0.2, 1.0, -0.4), Vector3::zeros());
        let x = m.displacement_under(&w).unwrap();
        assert!(
            x.rotation.norm() < 1e-12 * x.translation.norm(),
            "response {x:?}"
        );
        let base = m.wrench_onset(&w).unwrap().first.unwrap().scale;
        for sc in [0.1, 0.5, 3.0, 20.0] {
            let mut s2 = s.clone();
            let k: Vec<f64> = s2.stiffnesses().iter().map(|k| k * sc).collect();
            s2.set_stiffnesses_keep_forces(&k).unwrap();
            let m2 = SlipModel::new(&c, &s2, Point3::origin()).unwrap();
            let on = m2.wrench_onset(&w).unwrap().first.unwrap().scale;
            assert!(
                (on - base).abs() < 1e-9 * base,
                "scale {sc}: {on} N vs {base} N"
            );
        }
    }

    fn box_vertices(h: &Wrench) -> Vec<Wrench> {
        let hv = h.to_vector();
        (0..64)
            .map(|b| {
                Wrench::from_vector(&Vector6::from_fn(|i, _| {
                    if b >> i & 1 == 1 { hv[i] } else { -hv[i] }
                }))
            })
            .collect()
    }

    fn all_stick(m: &SlipModel, ws: &[Wrench]) -> bool {
        ws.iter().all(|w| {
            let x = m.displacement_under(w).unwrap();
            m.fingers().iter().all(|f| {
                m.contact_state_linear(f.contact, &x).unwrap().status == ContactStatus::Stick
            })
        })
    }

    #[test]
    fn stiffness_scale_box_matches_vertex_enumeration() {
        // Cor. 4.1 for a box of disturbances: the worst case is at a vertex (the violation is
        // convex in W), so bisection on s over the 64 vertices is an independent reference.
        let (c, s) = cube4(800.0, 1.0, 0.6, 0.025);
        let m = SlipModel::new(&c, &s, Point3::new(0.002, 0.001, -0.003)).unwrap();
        let half = Wrench::new(
            Vector3::new(0.8, 0.5, 0.3),
            Vector3::new(0.004, 0.002, 0.006),
        );
        let res = m
            .stiffness_scale(&WrenchBound::Box { half_width: half })
            .unwrap();
        let verts = box_vertices(&half);
        let at = |sc: f64| {
            SlipModel::new(&c, &scaled_keep_compressions(&s, sc), m.reference_O()).unwrap()
        };
        let (mut lo, mut hi) = (1e-3f64, 1e3f64);
        for _ in 0..60 {
            let mid = (lo * hi).sqrt();
            if all_stick(&at(mid), &verts) {
                hi = mid
            } else {
                lo = mid
            }
        }
        assert!(
            (res.scale - hi).abs() < 1e-6 * hi,
            "support-function scale {} vs vertex bisection {hi}",
            res.scale
        );
        // The scale is linear in the bound.
        let half2 = Wrench::from_vector(&(half.to_vector() * 3.0));
        let res2 = m
            .stiffness_scale(&WrenchBound::Box { half_width: half2 })
            .unwrap();
        assert!((res2.scale - 3.0 * res.scale).abs() < 1e-9 * res.scale);
        // Zero bound needs no stiffness.
        let z = m
            .stiffness_scale(&WrenchBound::Ball {
                force: 0.0,
                moment: 0.0,
            })
            .unwrap();
        assert_eq!(z.scale, 0.0);
    }

    #[test]
    fn stiffness_scale_ball_critical_wrench_is_on_the_cone() {
        let (c, s) = cube4(800.0, 1.0, 0.6, 0.025);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let bound = WrenchBound::Ball {
            force: 0.7,
            moment: 0.003,
        };
        let res = m.stiffness_scale(&bound).unwrap();
        let m2 = SlipModel::new(
            &c,
            &scaled_keep_compressions(&s, res.scale),
            Point3::origin(),
        )
        .unwrap();
        let x = m2.displacement_under(&res.critical_wrench).unwrap();
        let st = m2
            .contact_state_linear(res.critical_contact.unwrap(), &x)
            .unwrap();
        assert!(
            (st.ratio - 1.0).abs() < 1e-6,
            "ratio at the critical wrench {}",
            st.ratio
        );
        // No sampled wrench of the ball makes any finger slip at a slightly larger scale.
        let m3 = SlipModel::new(
            &c,
            &scaled_keep_compressions(&s, res.scale * (1.0 + 1e-6)),
            Point3::origin(),
        )
        .unwrap();
        let mut ws = Vec::new();
        for i in 0..400 {
            let u = (i as f64 * 0.618_034).fract() * 2.0 - 1.0;
            let ph = i as f64 * 2.399_963;
            let r = (1.0 - u * u).sqrt();
            let fdir = Vector3::new(r * ph.cos(), r * ph.sin(), u);
            let mdir =
                Vector3::new((1.3 * ph).sin(), (0.7 * ph).cos(), (2.1 * ph).sin()).normalize();
            ws.push(Wrench::new(fdir * 0.7, mdir * 0.003));
        }
        assert!(
            all_stick(&m3, &ws),
            "a sampled wrench slips at scale {}",
            res.scale
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        /// Scaling every stiffness by s keeping the forces scales every translational slip
        /// limit by 1/s (exact: F = F₀ − s K_F d).
        #[test]
        fn keep_force_scale_scales_translation_limits(
            sc in 0.1..10.0f64, dx in -1.0..1.0f64, dy in -1.0..1.0f64, dz in -1.0..1.0f64,
        ) {
            prop_assume!(dx.abs() + dy.abs() + dz.abs() > 0.1);
            let (c, s) = cube4(900.0, 1.0, 0.5, 0.02);
            let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
            let mut s2 = s.clone();
            let k: Vec<f64> = s2.stiffnesses().iter().map(|k| k * sc).collect();
            s2.set_stiffnesses_keep_forces(&k).unwrap();
            let m2 = SlipModel::new(&c, &s2, Point3::origin()).unwrap();
            let d = Twist::translation(Vector3::new(dx, dy, dz));
            let a = m.slip_along(&d, 1.0, Kinematics::Exact).unwrap().first.unwrap();
            let b = m2.slip_along(&d, 1.0, Kinematics::Exact).unwrap().first.unwrap();
            prop_assert!((b.scale * sc - a.scale).abs() < 1e-9 * a.scale, "{} · {} vs {}", b.scale, sc, a.scale);
            prop_assert_eq!(a.contact, b.contact);
        }

        /// Scaling every stiffness by s keeping the compressions scales the onset load by s
        /// (module docs: the forces are s F₀ + G W with G independent of s).
        #[test]
        fn keep_compression_scale_scales_onset(
            sc in 0.1..10.0f64, fx in -1.0..1.0f64, fy in -1.0..1.0f64, mz in -0.02..0.02f64,
            qx in -0.005..0.005f64,
        ) {
            prop_assume!(fx.abs() + fy.abs() + mz.abs() > 0.05);
            let (c, s) = cube4(900.0, 1.0, 0.5, 0.02);
            let q = Point3::new(qx, 0.0, 0.0);
            let m = SlipModel::new(&c, &s, q).unwrap();
            let m2 = SlipModel::new(&c, &scaled_keep_compressions(&s, sc), q).unwrap();
            let w = Wrench::new(Vector3::new(fx, fy, 0.0), Vector3::new(0.0, 0.0, mz));
            let a = m.wrench_onset(&w).unwrap().first.unwrap();
            let b = m2.wrench_onset(&w).unwrap().first.unwrap();
            prop_assert!((b.scale - sc * a.scale).abs() < 1e-8 * sc * a.scale, "{} vs {} · {}", b.scale, sc, a.scale);
        }
    }
}
