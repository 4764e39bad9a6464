//! When the fingers slip (thesis §4.2.1, Eq. 4.3, Fig. 4.2): the first event of each finger —
//! slip, torsional slip or loss of contact — along a displacement of the object
//! ([`SlipModel::slip_along`], [`SlipModel::slip_axes`], [`SlipModel::contact_loss_along`]) and
//! under a wrench ramp `λ W` through the quasi-static response `x = K⁻¹ W`
//! ([`SlipModel::displacement_under`], [`SlipModel::wrench_onset`]; the forward problem of
//! Cor. 4.1). Along a ray the first-order state is affine in the scale, so the events are roots
//! of a quadratic; the exact state is searched by bracketing.

use super::{
    ContactSprings, ContactState, ContactStatus, FingerKind, SlipError, SlipModel, check_twist,
    displacement_vector,
};
use crate::screw::{Twist, Wrench};
use crate::stiffness::TipMotion;
use nalgebra::{Rotation3, Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Samples of the exact event function over the search interval before bracketing a root.
const SCAN_SAMPLES: usize = 512;

/// The event ending the stick phase of a finger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum EventKind {
    /// `‖f_t‖ = μ f_n`.
    Slip,
    /// `|τ_n| = μ_t f_n` (soft finger).
    TorsionalSlip,
    /// `f_n = 0`.
    LossOfContact,
}

/// A finger's first event along a path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FingerEvent {
    /// Index of the contact.
    pub contact: usize,
    /// Multiple of the direction at which it happens (≥ 0; 0 = already slipping).
    pub scale: f64,
    /// What happens.
    pub kind: EventKind,
}

/// The first events along a ray `s ↦ s·direction`, `s ≥ 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limit {
    /// The earliest event over all fingers; `None`: no event for `s ≤ searched`.
    pub first: Option<FingerEvent>,
    /// Each finger's first event, in the order of [`SlipModel::fingers`].
    pub per_finger: Vec<Option<FingerEvent>>,
    /// Extent of the search in `s`: `f64::INFINITY` when a closed form proves the absence of
    /// further events.
    pub searched: f64,
}

/// Kinematic model for displacement queries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kinematics {
    /// Finite rigid displacement (Eq. 4.1 as printed, plus the turning of the cone); events by a
    /// bracketed 1-D root find.
    Exact,
    /// First order in the displacement; events in closed form (a quadratic per finger).
    Linear,
}

/// Displacement limits along one axis, both senses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisLimit {
    /// Axis: 0..3 translations x, y, z (m), 3..6 rotations about x, y, z through the reference
    /// point (rad).
    pub axis: usize,
    /// Along `+e_axis`.
    pub positive: Limit,
    /// Along `−e_axis`.
    pub negative: Limit,
}

/// Per-finger first-order model along a direction: `f_n(s) = a0 + a1 s`,
/// `f_t(s) = c0 + c1 s` (tangent coordinates), `τ(s) = tau0 + tau1 s`.
#[derive(Debug, Clone, Copy)]
struct Ray {
    a0: f64,
    a1: f64,
    c0: Vector2<f64>,
    c1: Vector2<f64>,
    tau0: f64,
    tau1: f64,
}

impl SlipModel {
    fn ray(&self, i: usize, x: &Vector6<f64>) -> Ray {
        let (a0, a, c0, cm, tau0, tau) = self.affine(i);
        Ray {
            a0,
            a1: a.dot(x),
            c0,
            c1: cm * x,
            tau0,
            tau1: tau.dot(x),
        }
    }

    /// The largest multiple `s` of the displacement `direction` (about the reference point)
    /// before the first finger slips or loses contact, and which one.
    ///
    /// [`Kinematics::Linear`]: per finger the first root of the quadratic
    /// `‖c₀ + s c₁‖² = μ² (a₀ + s a₁)²` on the cone's upper nappe, the linear torsion and
    /// contact-loss roots; closed form, `searched = ∞`, `max_scale` unused. Along a pure
    /// translation of the planar examples this is Eq. 4.3: `tan ψ(x) = σ_t/(σ_n + x)`,
    /// `tan ψ(y) = tan ψ₀ + y/σ_n` (equal stiffnesses).
    /// [`Kinematics::Exact`]: the exact state of [`SlipModel::contact_state`] sampled at
    /// 512 points of `(0, max_scale]` and every sign change of the event function refined by
    /// bisection to machine precision (Eq. 4.3's `tan ψ(θ) = (σ_t + |p| sin θ)/(σ_n + |p|(cos θ −
    /// 1))` for rotations); for a pure translation with no arc fingers the exact model is the
    /// linear one and the closed form is used. O(n · 512).
    pub fn slip_along(
        &self,
        direction: &Twist,
        max_scale: f64,
        kinematics: Kinematics,
    ) -> Result<Limit, SlipError> {
        check_twist("direction", direction)?;
        if direction.norm() == 0.0 {
            return Err(SlipError::ZeroDirection { field: "direction" });
        }
        self.first_event_along(direction, max_scale, kinematics, true)
    }

    fn has_arcs(&self) -> bool {
        self.springs
            .linear
            .iter()
            .any(|s| matches!(s.motion, TipMotion::Arc { .. }))
    }

    /// Exact event search for finger `i` along `s·direction`.
    fn scan(&self, i: usize, dir: &Twist, s_max: f64, slip: bool) -> Option<FingerEvent> {
        let f = &self.fingers[i];
        let eval = |s: f64| {
            let r = Rotation3::new(dir.rotation * s);
            let st = self.state_exact(i, &r, &(dir.translation * s));
            event_value(f, &st, slip)
        };
        let (v0, k0) = eval(0.0);
        if v0 >= 0.0 {
            return Some(FingerEvent {
                contact: f.contact,
                scale: 0.0,
                kind: k0,
            });
        }
        let mut lo = 0.0;
        for k in 1..=SCAN_SAMPLES {
            let hi = s_max * k as f64 / SCAN_SAMPLES as f64;
            let (vh, _) = eval(hi);
            if vh >= 0.0 {
                let (mut a, mut b) = (lo, hi);
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if m <= a || m >= b {
                        break;
                    }
                    if eval(m).0 >= 0.0 {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                return Some(FingerEvent {
                    contact: f.contact,
                    scale: b,
                    kind: eval(b).1,
                });
            }
            lo = hi;
        }
        None
    }

    /// Displacement limits along the six axes about the reference point, both senses
    /// (Eq. 4.3, Fig. 4.2). Translations: the closed form (exact unless a finger slides on an
    /// arc, then the exact search up to the smallest arc radius). Rotations: the exact search over
    /// angles in `(0, π]`.
    pub fn slip_axes(&self) -> Result<[AxisLimit; 6], SlipError> {
        let r_min = self
            .springs
            .linear
            .iter()
            .filter_map(|s| match s.motion {
                TipMotion::Arc { radius, .. } => Some(radius),
                _ => None,
            })
            .fold(f64::INFINITY, f64::min);
        let mut out = Vec::with_capacity(6);
        for axis in 0..6 {
            let mut e = Vector6::zeros();
            e[axis] = 1.0;
            let t = Twist::from_displacement(&e);
            let s_max = if axis < 3 {
                r_min
            } else {
                std::f64::consts::PI
            };
            let s_max = if s_max.is_finite() { s_max } else { 1.0 };
            out.push(AxisLimit {
                axis,
                positive: self.slip_along(&t, s_max, Kinematics::Exact)?,
                negative: self.slip_along(&(-t), s_max, Kinematics::Exact)?,
            });
        }
        Ok(out.try_into().expect("six axes were pushed"))
    }

    /// The largest multiple of `direction` before a finger loses contact (`f_n = 0`), slips or
    /// not (§4.2.2: "the finger will not lose contact if the normal compression is always
    /// greater than the displacement along the normal"). Linear: closed form `s = −a₀/a₁`;
    /// exact: bracketed root find as in [`SlipModel::slip_along`].
    pub fn contact_loss_along(
        &self,
        direction: &Twist,
        max_scale: f64,
        kinematics: Kinematics,
    ) -> Result<Limit, SlipError> {
        check_twist("direction", direction)?;
        if direction.norm() == 0.0 {
            return Err(SlipError::ZeroDirection { field: "direction" });
        }
        self.first_event_along(direction, max_scale, kinematics, false)
    }

    /// The first finger event along a checked, non-zero `direction`: slip or loss of contact
    /// (`slip`), or loss of contact alone; the closed form when the kinematics are linear (or
    /// the exact model is, for a pure translation without arc fingers), else the bracketed scan
    /// of `(0, max_scale]`.
    fn first_event_along(
        &self,
        direction: &Twist,
        max_scale: f64,
        kinematics: Kinematics,
        slip: bool,
    ) -> Result<Limit, SlipError> {
        let x = displacement_vector(direction);
        let exact_is_linear = direction.rotation == Vector3::zeros() && !self.has_arcs();
        if kinematics == Kinematics::Linear || exact_is_linear {
            let per = (0..self.fingers.len())
                .map(|i| ray_event(&self.fingers[i], &self.ray(i, &x), slip))
                .collect();
            return Ok(limit(per, f64::INFINITY));
        }
        if !(max_scale.is_finite() && max_scale > 0.0) {
            return Err(SlipError::OutOfRange {
                field: "max_scale",
                value: max_scale,
                expected: "finite and > 0",
            });
        }
        let per = (0..self.fingers.len())
            .map(|i| self.scan(i, direction, max_scale, slip))
            .collect();
        Ok(limit(per, max_scale))
    }

    /// Quasi-static displacement under the external wrench `w` (about the reference point):
    /// `x = K⁻¹ W` (equilibrium `−K x + W = 0`, Eq. 3.29; Cor. 4.1). Errors if `K̃` is not
    /// positive definite.
    pub fn displacement_under(&self, w: &Wrench) -> Result<Twist, SlipError> {
        if !w.is_finite() {
            return Err(SlipError::NonFinite { field: "w" });
        }
        let c = self.compliance()?;
        Ok(Twist::from_displacement(&(c * w.to_vector())))
    }

    /// The magnitude `λ` of the external wrench `λ·direction` (about the reference point) at
    /// which the first finger slips or loses contact, quasi-statically: `x = K⁻¹ W`, contact
    /// forces from the springs to first order (the simulator's slip protocol). Closed form per
    /// finger (a quadratic in `λ`); `searched = ∞`. O(n).
    pub fn wrench_onset(&self, direction: &Wrench) -> Result<Limit, SlipError> {
        if !direction.is_finite() {
            return Err(SlipError::NonFinite { field: "direction" });
        }
        if direction.to_vector().norm() == 0.0 {
            return Err(SlipError::ZeroDirection { field: "direction" });
        }
        let x = self.compliance()? * direction.to_vector();
        let per = (0..self.fingers.len())
            .map(|i| ray_event(&self.fingers[i], &self.ray(i, &x), true))
            .collect();
        Ok(limit(per, f64::INFINITY))
    }
}

/// Event function of the exact state: `≥ 0` once the finger slips (or, with `slip == false`,
/// only once it loses contact); the kind of the largest violated condition.
fn event_value(f: &ContactSprings, st: &ContactState, slip: bool) -> (f64, EventKind) {
    if st.status == ContactStatus::Lost {
        return (1.0, EventKind::LossOfContact);
    }
    let mut v = (-st.normal_force, EventKind::LossOfContact);
    if slip && f.kind == FingerKind::Stick {
        let ts = st.tangential_O.norm() - f.mu * st.normal_force;
        if ts > v.0 || (ts == v.0 && ts >= 0.0) {
            v = (ts, EventKind::Slip);
        }
        if f.torsion.is_some() {
            let tt = st.torsion.abs() - f.mu_t * st.normal_force;
            if tt > v.0 {
                v = (tt, EventKind::TorsionalSlip);
            }
        }
    }
    v
}

/// First event of a finger along an affine ray (closed form).
fn ray_event(f: &ContactSprings, r: &Ray, slip: bool) -> Option<FingerEvent> {
    let ev = |scale: f64, kind| {
        Some(FingerEvent {
            contact: f.contact,
            scale,
            kind,
        })
    };
    if r.a0 <= 0.0 {
        return ev(0.0, EventKind::LossOfContact);
    }
    let loss = (r.a1 < 0.0).then(|| -r.a0 / r.a1);
    let mut best: Option<(f64, EventKind)> = loss.map(|s| (s, EventKind::LossOfContact));
    let mut consider = |s: f64, k: EventKind| {
        // Slip ties with contact loss at the apex: report contact loss.
        if best.is_none_or(|(b, _)| s < b * (1.0 - 1e-12)) {
            best = Some((s, k));
        }
    };
    if slip && f.kind == FingerKind::Stick {
        if let Some(s) = cone_exit(r, f.mu) {
            consider(s, EventKind::Slip);
        }
        if f.torsion.is_some() {
            let mut tors = None::<f64>;
            for sign in [1.0, -1.0] {
                // τ0 + τ1 s = sign μ_t (a0 + a1 s)
                let g0 = r.tau0 - sign * f.mu_t * r.a0;
                let g1 = r.tau1 - sign * f.mu_t * r.a1;
                if sign * g0 >= 0.0 {
                    tors = Some(0.0);
                } else if sign * g1 > 0.0 {
                    let s = -g0 / g1;
                    tors = Some(tors.map_or(s, |t: f64| t.min(s)));
                }
            }
            if let Some(s) = tors {
                consider(s, EventKind::TorsionalSlip);
            }
        }
    }
    best.and_then(|(s, k)| ev(s.max(0.0), k))
}

/// First `s ≥ 0` where `‖c₀ + s c₁‖ = μ (a₀ + s a₁)` leaves the cone (upper nappe), `a₀ > 0`.
fn cone_exit(r: &Ray, mu: f64) -> Option<f64> {
    let mu2 = mu * mu;
    let qa = r.c1.norm_squared() - mu2 * r.a1 * r.a1;
    let qb = 2.0 * (r.c0.dot(&r.c1) - mu2 * r.a0 * r.a1);
    let qc = r.c0.norm_squared() - mu2 * r.a0 * r.a0;
    let scale = r.c0.norm_squared() + mu2 * r.a0 * r.a0;
    // Already on/outside the cone: slips now unless the ray heads strictly inside.
    if qc >= -1e-14 * scale {
        let heading_in = qb < 0.0 || (qb == 0.0 && qa < 0.0);
        if qc > 0.0 || !heading_in {
            // Zero tangential load that stays zero (μ = 0 or a pure normal path) never slips.
            if r.c0 == Vector2::zeros() && r.c1 == Vector2::zeros() {
                return None;
            }
            return Some(0.0);
        }
    }
    // Roots of qa s² + qb s + qc (stable form); smallest positive one.
    let roots: Vec<f64> = if qa.abs() <= 1e-14 * (r.c1.norm_squared() + mu2 * r.a1 * r.a1) {
        if qb > 0.0 { vec![-qc / qb] } else { vec![] }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            vec![]
        } else {
            let sq = disc.sqrt();
            let qq = -0.5 * (qb + qb.signum() * sq);
            let mut v = vec![];
            if qq != 0.0 {
                v.push(qc / qq);
                v.push(qq / qa);
            }
            v
        }
    };
    roots
        .into_iter()
        .filter(|&s| s > 0.0 && r.a0 + r.a1 * s >= -1e-12 * r.a0)
        .fold(None, |b: Option<f64>, s| Some(b.map_or(s, |b| b.min(s))))
}

fn limit(per: Vec<Option<FingerEvent>>, searched: f64) -> Limit {
    let first = per
        .iter()
        .flatten()
        .copied()
        .fold(None, |b: Option<FingerEvent>, e| match b {
            Some(b) if b.scale <= e.scale => Some(b),
            _ => Some(e),
        });
    Limit {
        first,
        per_finger: per,
        searched,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactModel, PointContact};
    use crate::slip::fixtures::{cube4, force, planar_finger};
    use crate::stiffness::{ContactStiffness, SpringSet};
    use nalgebra::Point3;

    #[test]
    fn planar_translation_limits_closed_form() {
        // Eq. 4.3 inverted: slip where tan ψ = ±μ.
        let (sn, st, mu, k) = (2e-3, 0.5e-3, 0.6, 500.0);
        let (c, s) = planar_finger(Vector2::new(0.02, 0.01), Vector2::x(), (k, k), (sn, st), mu);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let cases = [
            (Vector3::y(), mu * sn - st),
            (-Vector3::y(), mu * sn + st),
            (-Vector3::x(), sn - st / mu),
        ];
        for (d, want) in cases {
            for kin in [Kinematics::Exact, Kinematics::Linear] {
                let l = m.slip_along(&Twist::translation(d), 1.0, kin).unwrap();
                let e = l.first.unwrap();
                assert!(
                    (e.scale - want).abs() < 1e-15,
                    "{d:?} {kin:?}: {} vs {want}",
                    e.scale
                );
                assert_eq!(e.kind, EventKind::Slip);
                assert_eq!(l.searched, f64::INFINITY);
            }
        }
        // Pushing into the face: tan ψ → 0, never slips.
        let l = m
            .slip_along(&Twist::translation(Vector3::x()), 1.0, Kinematics::Exact)
            .unwrap();
        assert!(l.first.is_none(), "{l:?}");
    }

    /// First sample of `s` (step `h`) where `pred` holds.
    fn scan_first(h: f64, n: usize, pred: impl Fn(f64) -> bool) -> Option<f64> {
        (0..=n).map(|k| k as f64 * h).find(|&s| pred(s))
    }

    #[test]
    fn rotation_limit_matches_brute_force_scan() {
        let (sn, st, mu, k) = (2e-3, 0.5e-3, 0.6, 500.0);
        let (c, s) = planar_finger(
            Vector2::new(0.02, 0.0),
            Vector2::new(1.0, 0.3),
            (k, 0.4 * k),
            (sn, st),
            mu,
        );
        let mut found = 0;
        for q in [Point3::origin(), Point3::new(0.01, -0.02, 0.0)] {
            let m = SlipModel::new(&c, &s, q).unwrap();
            for sign in [1.0, -1.0] {
                let dir = Twist::new(Vector3::z() * sign, Vector3::zeros());
                let l = m.slip_along(&dir, 3.0, Kinematics::Exact).unwrap();
                let h = 1e-5;
                let brute = scan_first(h, 300_000, |th| {
                    m.contact_state(0, &Twist::new(dir.rotation * th, Vector3::zeros()))
                        .unwrap()
                        .status
                        != ContactStatus::Stick
                });
                match (l.first, brute) {
                    (Some(e), Some(b)) => assert!(
                        e.scale <= b && b - e.scale <= h,
                        "q={q:?} sign {sign}: root {} vs scan {b}",
                        e.scale
                    ),
                    (None, None) => {}
                    (e, b) => panic!("q={q:?} sign {sign}: root {e:?} vs scan {b:?}"),
                }
                found += usize::from(l.first.is_some());
            }
        }
        assert!(
            found >= 2,
            "only {found} of 4 rotations slip: the test is too weak"
        );
    }

    #[test]
    fn two_fingers_parallel_faces_limits() {
        // Closed forms for two hard fingers on parallel faces, preload f, springs k:
        // sliding along y both slip at μ σ_n; pulling along +x the −x finger unloads at σ_n.
        let (k, f, mu, a) = (1000.0, 1.0, 0.5, 0.02);
        let hard = ContactModel::HardFinger { mu };
        let contacts = [
            PointContact::new(Point3::new(a, 0.0, 0.0), Vector3::x(), hard).unwrap(),
            PointContact::new(Point3::new(-a, 0.0, 0.0), -Vector3::x(), hard).unwrap(),
        ];
        let forces = [
            force(-Vector3::x() * f, &contacts[0].p),
            force(Vector3::x() * f, &contacts[1].p),
        ];
        let springs = SpringSet::from_contacts(
            &contacts,
            &forces,
            &[ContactStiffness::isotropic(k, 0.0); 2],
        )
        .unwrap();
        let m = SlipModel::new(&contacts, &springs, Point3::origin()).unwrap();
        let sn = f / k;
        let l = m
            .slip_along(&Twist::translation(Vector3::y()), 1.0, Kinematics::Exact)
            .unwrap();
        for e in l.per_finger.iter().flatten() {
            assert!((e.scale - mu * sn).abs() < 1e-15, "{e:?}");
        }
        let l = m
            .contact_loss_along(&Twist::translation(Vector3::x()), 1.0, Kinematics::Exact)
            .unwrap();
        let e = l.first.unwrap();
        assert_eq!((e.contact, e.kind), (1, EventKind::LossOfContact));
        assert!((e.scale - sn).abs() < 1e-15, "{e:?}");
        // In the slip query the same event is reported as contact loss (no tangential load).
        let l = m
            .slip_along(&Twist::translation(Vector3::x()), 1.0, Kinematics::Exact)
            .unwrap();
        assert_eq!(l.first.unwrap().kind, EventKind::LossOfContact);
        // Rotation about the line joining the fingers: tips do not move, never slips.
        let axes = m.slip_axes().unwrap();
        assert!(axes[3].positive.first.is_none(), "{:?}", axes[3]);
        // Two hard fingers leave that rotation unresisted: no quasi-static response.
        assert!(matches!(
            m.wrench_onset(&Wrench::new(Vector3::y(), Vector3::zeros())),
            Err(SlipError::NotStable { .. })
        ));
        // Rotation about z through the centre: exact root vs brute force.
        let e = axes[5].positive.first.unwrap();
        let brute = scan_first(1e-6, 1_000_000, |th| {
            m.contact_states_any_slip(&Twist::new(Vector3::z() * th, Vector3::zeros()))
        })
        .unwrap();
        assert!(
            e.scale <= brute && brute - e.scale <= 1e-6,
            "{} vs {brute}",
            e.scale
        );
    }

    impl SlipModel {
        fn contact_states_any_slip(&self, t: &Twist) -> bool {
            self.fingers
                .iter()
                .any(|f| self.contact_state(f.contact, t).unwrap().status != ContactStatus::Stick)
        }
    }

    #[test]
    fn wrench_onset_matches_scan_of_quasi_static_states() {
        let (c, s) = cube4(1000.0, 1.0, 0.5, 0.02);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let dirs = [
            Wrench::new(Vector3::new(0.3, 1.0, 0.2), Vector3::zeros()),
            Wrench::new(Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.01, 0.0, 0.0)),
            Wrench::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 0.02)),
        ];
        for w in dirs {
            let l = m.wrench_onset(&w).unwrap();
            let e = l.first.unwrap();
            let h = 1e-5;
            let brute = scan_first(h, 1_000_000, |lam| {
                let x = m
                    .displacement_under(&Wrench::from_vector(&(w.to_vector() * lam)))
                    .unwrap();
                m.fingers().iter().any(|f| {
                    m.contact_state_linear(f.contact, &x).unwrap().status != ContactStatus::Stick
                })
            })
            .unwrap();
            assert!(
                e.scale <= brute && brute - e.scale <= h,
                "{w:?}: onset {} N vs scan {brute}",
                e.scale
            );
            // The displacement solves K x = W.
            let x = m.displacement_under(&w).unwrap();
            let r = m.stiffness().k * x.spatial_transpose() - w.to_vector();
            assert!(r.norm() < 1e-9 * w.to_vector().norm(), "residual {r:?}");
        }
    }

    #[test]
    fn soft_finger_torsional_slip() {
        // A soft finger twisted about its normal through the contact point: the tip does not
        // move, τ = −k_τ (σ₀ + θ), slip at |τ| = μ_t f_n.
        let soft = ContactModel::SoftFinger {
            mu: 0.5,
            mu_t: 0.004,
        };
        let c = [PointContact::new(Point3::new(0.0, 0.0, 0.02), Vector3::z(), soft).unwrap()];
        let mut fc = force(-Vector3::z() * 2.0, &c[0].p);
        fc.torsion_O = Vector3::z() * 1e-3; // τ₀ = 1e-3 N·m
        let ks = ContactStiffness::isotropic(1000.0, 0.05);
        let springs = SpringSet::from_contacts(&c, &[fc], &[ks]).unwrap();
        let m = SlipModel::new(&c, &springs, c[0].p).unwrap();
        let (fn0, tau0, kt, mut_) = (2.0, 1e-3, 0.05, 0.004);
        // τ(θ) = τ₀ − k θ reaches −μ_t f_n at θ = (τ₀ + μ_t f_n)/k, and +μ_t f_n at θ < 0.
        let want_pos = (tau0 + mut_ * fn0) / kt;
        let want_neg = (mut_ * fn0 - tau0) / kt;
        for (sign, want) in [(1.0, want_pos), (-1.0, want_neg)] {
            let dir = Twist::new(Vector3::z() * sign, Vector3::zeros());
            for kin in [Kinematics::Exact, Kinematics::Linear] {
                let e = m.slip_along(&dir, 1.0, kin).unwrap().first.unwrap();
                assert_eq!(e.kind, EventKind::TorsionalSlip);
                assert!(
                    (e.scale - want).abs() < 1e-12,
                    "{kin:?} sign {sign}: {} vs {want}",
                    e.scale
                );
            }
        }
    }

    #[test]
    fn frictionless_finger_loses_contact_at_its_compression() {
        let c = [PointContact::new(
            Point3::new(0.02, 0.0, 0.0),
            Vector3::x(),
            ContactModel::Frictionless,
        )
        .unwrap()];
        let springs = SpringSet::from_contacts(
            &c,
            &[force(-Vector3::x() * 1.5, &c[0].p)],
            &[ContactStiffness::isotropic(600.0, 0.0)],
        )
        .unwrap();
        let m = SlipModel::new(&c, &springs, Point3::origin()).unwrap();
        let l = m
            .contact_loss_along(&Twist::translation(-Vector3::x()), 1.0, Kinematics::Exact)
            .unwrap();
        let e = l.first.unwrap();
        assert!((e.scale - 1.5 / 600.0).abs() < 1e-15, "{e:?}");
        // Tangential motion: a sliding finger never slips nor loses contact.
        let l = m
            .slip_along(&Twist::translation(Vector3::y()), 1.0, Kinematics::Exact)
            .unwrap();
        assert!(l.first.is_none());
        assert!(matches!(
            m.stick_cone(0),
            Err(SlipError::NotSticking { contact: 0 })
        ));
    }
}
