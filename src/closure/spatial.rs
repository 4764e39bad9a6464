//! Spatial force closure (thesis §2.4): vector closure by LP (Thm 2.5), the exact-cone SOCP,
//! two soft fingers (Lemma 2.4, Thm 2.4) and non-marginal equilibria (Cor 2.5–2.6).
//!
//! All functions take contacts in the object frame O and return certificates as twists about
//! the origin of O. Edge and face contacts enter as their vertex point contacts
//! ([`Contact::points`](crate::contact::Contact::points), thesis Fig. 2.14).

use super::lp::{self, Block, Cone, Decision};
use super::{ClosureError, ClosureVerdict, Scaling, twist_from_scaled};
use crate::contact::{ContactError, ContactModel, Linearization, PointContact, UNIT_NORMAL_TOL};
use crate::screw::{Twist, Wrench};
use nalgebra::{Matrix6, Point3, Vector3, Vector6};

/// Validates every contact (the fields are public, so a contact may have been built without
/// [`PointContact::new`]).
pub(crate) fn validate(contacts: &[PointContact]) -> Result<(), ClosureError> {
    if contacts.is_empty() {
        return Err(ClosureError::EmptyContacts);
    }
    for (index, c) in contacts.iter().enumerate() {
        let err = |source| ClosureError::InvalidContact { index, source };
        if !c.p.coords.iter().all(|x| x.is_finite()) {
            return Err(err(ContactError::NonFinite { field: "p" }));
        }
        let norm = c.n.as_ref().norm();
        if !norm.is_finite() {
            return Err(err(ContactError::NonFinite { field: "n" }));
        }
        if (norm - 1.0).abs() > UNIT_NORMAL_TOL {
            return Err(err(ContactError::NonUnitNormal { field: "n", norm }));
        }
        c.model.validate().map_err(err)?;
    }
    Ok(())
}

/// Centroid of the contact points and their largest distance from it (1 if all coincide).
pub(crate) fn scaling(contacts: &[PointContact]) -> Scaling<Point3<f64>> {
    let k = contacts.len() as f64;
    let r = Point3::from(contacts.iter().map(|c| c.p.coords).sum::<Vector3<f64>>() / k);
    let l = contacts
        .iter()
        .map(|c| (c.p - r).norm())
        .fold(0.0, f64::max);
    Scaling {
        reference: r,
        length: if l > 0.0 { l } else { 1.0 },
    }
}

/// The scaled wrench `(f, (p − r) × f / ℓ)` of a force `f` at `p`.
fn scaled_force(f: &Vector3<f64>, p: &Point3<f64>, s: &Scaling<Point3<f64>>) -> Vector6<f64> {
    let m = (p - s.reference).cross(f) / s.length;
    Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

/// The exact-cone block of a contact: its cone (degenerate coefficients reduce the model:
/// μ = 0 drops the tangential coordinates, μ_t = 0 the torsion) and scaled wrench columns.
fn block(c: &PointContact, s: &Scaling<Point3<f64>>) -> Block {
    let n = c.n.into_inner();
    let (t1, t2) = c.tangents();
    let torsion = Vector6::new(0.0, 0.0, 0.0, n.x, n.y, n.z);
    let normal = scaled_force(&-n, &c.p, s);
    let (mu, mu_t) = (c.model.mu(), c.model.mu_t());
    let z = Vector6::zeros();
    match c.model {
        ContactModel::Frictionless => Block {
            cone: Cone::Normal,
            cols: [normal, z, z, z],
        },
        _ if mu > 0.0 && mu_t > 0.0 => Block {
            cone: Cone::Soft {
                mu,
                mu_t: mu_t / s.length,
            },
            cols: [
                normal,
                scaled_force(&t1, &c.p, s),
                scaled_force(&t2, &c.p, s),
                torsion,
            ],
        },
        _ if mu > 0.0 => Block {
            cone: Cone::Friction { mu },
            cols: [
                normal,
                scaled_force(&t1, &c.p, s),
                scaled_force(&t2, &c.p, s),
                z,
            ],
        },
        _ if mu_t > 0.0 => Block {
            cone: Cone::Torsion {
                mu_t: mu_t / s.length,
            },
            cols: [normal, torsion, z, z],
        },
        _ => Block {
            cone: Cone::Normal,
            cols: [normal, z, z, z],
        },
    }
}

fn block_cols(b: &Block) -> &[Vector6<f64>] {
    let k = match b.cone {
        Cone::Normal => 1,
        Cone::Friction { .. } => 3,
        Cone::Soft { .. } => 4,
        Cone::Torsion { .. } => 2,
    };
    &b.cols[..k]
}

fn verdict(d: Decision<6>, s: &Scaling<Point3<f64>>) -> ClosureVerdict {
    match d {
        Decision::Closure(margin) => ClosureVerdict::ForceClosure { margin },
        Decision::Not(t) => ClosureVerdict::NotClosure {
            certificate: twist_from_scaled(&t, s),
        },
    }
}

/// Exact-cone test with an explicit scaling; returns the verdict and the raw signed margin
/// (`NaN` when decided by the rank test alone).
pub(crate) fn exact_with(
    contacts: &[PointContact],
    s: &Scaling<Point3<f64>>,
) -> Result<(ClosureVerdict, f64), ClosureError> {
    let mut blocks = Vec::with_capacity(contacts.len());
    let mut gram = Matrix6::zeros();
    for c in contacts {
        let b = block(c, s);
        for g in block_cols(&b) {
            gram += g * g.transpose();
        }
        blocks.push(b);
    }
    if let Some(t) = lp::rank_deficiency6(&gram) {
        return Ok((verdict(Decision::Not(t), s), f64::NAN));
    }
    let raw = lp::exact_cone_socp(&blocks)?;
    Ok((verdict(lp::decide(raw)?, s), raw.margin))
}

/// Exact force-closure test with the true (quadratic) friction cones, by SOCP (Clarabel).
///
/// Decides Thm 2.3 for point contacts with the exact cones of thesis §2.4.1 (Fig. 2.13):
/// force closure iff the wrench matrix has rank 6 and some internal force lies strictly inside
/// every cone (the relative-interior form of Thm 2.5). Returns the margin `s*` defined in the
/// [module docs](super) or a certificate twist (from the SOCP dual, or the null vector of the
/// wrench matrix when its rank is deficient).
///
/// Cost: one 6×6 symmetric eigen-decomposition and, if the rank is full, one SOCP with
/// `Σ dofᵢ + 1` variables and `7 + Σ rowsᵢ` rows (≈ 10 interior-point iterations).
///
/// ```
/// use graspbench::closure::spatial;
/// use graspbench::contact::{ContactModel, PointContact};
/// use nalgebra::{Point3, Vector3};
/// // Three hard fingers at 120° on the equator of a unit ball, μ = 0.2 (Fig. 2.17, class 1).
/// let contacts: Vec<_> = (0..3).map(|k| {
///     let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
///     let n = Vector3::new(a.cos(), a.sin(), 0.0);
///     PointContact::new(Point3::from(n), n, ContactModel::HardFinger { mu: 0.2 }).unwrap()
/// }).collect();
/// assert!(spatial::exact(&contacts).unwrap().is_closure());
/// assert!(!spatial::exact(&contacts[..2]).unwrap().is_closure()); // two hard fingers: never
/// ```
pub fn exact(contacts: &[PointContact]) -> Result<ClosureVerdict, ClosureError> {
    validate(contacts)?;
    exact_with(contacts, &scaling(contacts)).map(|(v, _)| v)
}

/// Linearized test with explicit scaling; returns the verdict and raw signed margin.
pub(crate) fn linearized_with(
    contacts: &[PointContact],
    m: usize,
    kind: Linearization,
    s: &Scaling<Point3<f64>>,
) -> Result<(ClosureVerdict, f64), ClosureError> {
    let mut gens = Vec::with_capacity(contacts.len() * 2 * m);
    let mut weights = Vec::with_capacity(contacts.len() * 2 * m);
    let mut gram = Matrix6::zeros();
    for (index, c) in contacts.iter().enumerate() {
        let ws = c.linearized(m, kind).map_err(|source| match source {
            ContactError::TooFewEdges { m } => ClosureError::InvalidArgument {
                field: "m",
                value: m as f64,
                reason: "a friction-cone linearization needs at least 3 edges",
            },
            source => ClosureError::InvalidContact { index, source },
        })?;
        let k = ws.len() as f64;
        for w in ws {
            let g = scale_wrench(&w, s);
            gram += g * g.transpose();
            gens.push(g);
            weights.push(1.0 / k);
        }
    }
    if let Some(t) = lp::rank_deficiency6(&gram) {
        return Ok((verdict(Decision::Not(t), s), f64::NAN));
    }
    let raw = lp::vector_closure_lp(&gens, &weights)?;
    Ok((verdict(lp::decide(raw)?, s), raw.margin))
}

fn scale_wrench(w: &Wrench, s: &Scaling<Point3<f64>>) -> Vector6<f64> {
    let w = w.about(&s.reference);
    let m = w.moment / s.length;
    Vector6::new(w.force.x, w.force.y, w.force.z, m.x, m.y, m.z)
}

/// Force-closure test with `m`-edge pyramids replacing the friction cones, by LP (Thm 2.5).
///
/// The generating wrenches are those of [`PointContact::linearized`] (one per frictionless
/// contact, `m` per hard finger, `2m` per soft finger, each with unit normal force). The
/// margin is the module's `s*` with the pyramid as the contact's cone (LP:
/// `α_j ≥ s / mᵢ` for the `mᵢ` generators of contact `i`), so
/// inscribed margin ≤ exact margin ≤ circumscribed margin.
/// [`Linearization::Inscribed`] is conservative (never claims closure the exact test denies);
/// [`Linearization::Circumscribed`] is permissive (never denies what the exact test claims).
///
/// Cost: one LP with `N + 1` variables and `7 + N` rows, `N = Σ mᵢ`.
pub fn linearized(
    contacts: &[PointContact],
    m: usize,
    kind: Linearization,
) -> Result<ClosureVerdict, ClosureError> {
    validate(contacts)?;
    linearized_with(contacts, m, kind, &scaling(contacts)).map(|(v, _)| v)
}

/// Vector closure of an arbitrary set of wrenches (Thm 2.5, after Goldman & Tucker): the
/// wrenches positively span R⁶ iff six of them are independent and a strictly positive
/// combination of them is zero. Moments are about the origin of O; `length` (m, > 0) is the
/// scale dividing moments for the rank and margin computations (use the object's size).
///
/// The margin is the LP's `s*` with unit weights: `max s, Σ α_j W_j = 0, Σ α_j = 1, α_j ≥ s`.
pub fn vector_closure(wrenches: &[Wrench], length: f64) -> Result<ClosureVerdict, ClosureError> {
    if wrenches.is_empty() {
        return Err(ClosureError::EmptyContacts);
    }
    check_length(length)?;
    if let Some(i) = wrenches.iter().position(|w| !w.is_finite()) {
        return Err(ClosureError::InvalidArgument {
            field: "wrenches",
            value: i as f64,
            reason: "wrench at this index is not finite",
        });
    }
    let s = Scaling {
        reference: Point3::origin(),
        length,
    };
    let gens: Vec<_> = wrenches.iter().map(|w| scale_wrench(w, &s)).collect();
    let gram = gens.iter().fold(Matrix6::zeros(), |a, g| a + g * g.transpose());
    if let Some(t) = lp::rank_deficiency6(&gram) {
        return Ok(verdict(Decision::Not(t), &s));
    }
    let raw = lp::vector_closure_lp(&gens, &vec![1.0; gens.len()])?;
    Ok(verdict(lp::decide(raw)?, &s))
}

pub(crate) fn check_length(length: f64) -> Result<(), ClosureError> {
    if length.is_finite() && length > 0.0 {
        Ok(())
    } else {
        Err(ClosureError::InvalidArgument {
            field: "length",
            value: length,
            reason: "must be finite and > 0 (m)",
        })
    }
}

/// The least virtual work `W·t` over the wrenches `W` of the contact's exact cone with unit
/// normal force (Def. 2.1): `y_n − μ‖y_t‖ − μ_t|y_τ|`, where `y = Gᵀt` are the works of the
/// unit local coordinates. Non-negative iff `t` is reciprocal or repelling to the whole cone
/// (Def. 2.2): the test a certificate must pass. `t` is about the origin of O.
pub fn min_virtual_work(contact: &PointContact, t: &Twist) -> f64 {
    let n = contact.n.into_inner();
    let (t1, t2) = contact.tangents();
    let v = t.velocity_at(&contact.p);
    let y_n = -n.dot(&v);
    let y_t = t1.dot(&v).hypot(t2.dot(&v));
    let y_tau = n.dot(&t.rotation);
    y_n - contact.model.mu() * y_t - contact.model.mu_t() * y_tau.abs()
}

/// Half-angle φ = atan μ of a contact's friction cone, rad.
fn half_angle(c: &PointContact) -> f64 {
    c.model.mu().atan()
}

/// Lemma 2.4: two frictional contacts are force-direction closure (their friction cones
/// positively span all force directions) iff the angle ψ between the contact planes is
/// strictly less than the sum of the cone half-angles (`ψ < 2φ` for equal μ). Here
/// `ψ = ∠(n₁, −n₂)`: 0 for two parallel, opposite faces. Proof sketch: the cones span R³ iff
/// they counter-overlap (`C₁ ∩ −C₂` has an interior); otherwise a plane separates them.
pub fn two_contact_force_direction_closure(
    a: &PointContact,
    b: &PointContact,
) -> Result<bool, ClosureError> {
    validate(&[*a, *b])?;
    let psi = angle(&a.n.into_inner(), &-b.n.into_inner());
    Ok(psi < half_angle(a) + half_angle(b))
}

fn angle(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.cross(v).norm().atan2(u.dot(v))
}

/// Thm 2.4 (Cor 2.3 in space): two soft-finger contacts (μ > 0, μ_t > 0) are force closure
/// iff the segment P₁P₂ (or P₂P₁) points strictly into and out of the friction cones at P₁
/// and P₂, i.e. `∠(d, −n₁) < φ₁` and `∠(−d, −n₂) < φ₂` for `d = ±(P₂ − P₁)/|P₂ − P₁|`.
/// (This implies ψ < φ₁ + φ₂, Lemma 2.4.)
///
/// Returns an [`ClosureError::InvalidArgument`] if either contact is not a soft finger with
/// positive coefficients (for hard fingers the answer is always no: §2.4.3).
pub fn two_soft_fingers(a: &PointContact, b: &PointContact) -> Result<bool, ClosureError> {
    validate(&[*a, *b])?;
    for c in [a, b] {
        if !matches!(c.model, ContactModel::SoftFinger { mu, mu_t } if mu > 0.0 && mu_t > 0.0) {
            return Err(ClosureError::InvalidArgument {
                field: "model",
                value: c.model.mu(),
                reason: "Thm 2.4 needs two soft fingers with μ > 0 and μ_t > 0",
            });
        }
    }
    Ok(segment_in_both_cones(a, b))
}

/// Whether the segment between two contacts points strictly into one friction cone and out of
/// the other (the condition of Cor 2.3 / Thm 2.4).
fn segment_in_both_cones(a: &PointContact, b: &PointContact) -> bool {
    let d = b.p - a.p;
    if d.norm() == 0.0 {
        return false;
    }
    let (na, nb) = (a.n.into_inner(), b.n.into_inner());
    let (pa, pb) = (half_angle(a), half_angle(b));
    // Squeeze (forces along d at a, −d at b) or stretch (−d at a, d at b).
    (angle(&d, &-na) < pa && angle(&-d, &-nb) < pb) || (angle(&-d, &-na) < pa && angle(&d, &-nb) < pb)
}

/// Cor 2.4–2.6 (non-marginal equilibrium ⇒ force closure) as a checker.
///
/// `forces[i]` are the local force coordinates of contact `i` as in
/// [`PointContact::wrench`]: `(f_n)`, `(f_n, f_t1, f_t2)` or `(f_n, f_t1, f_t2, τ_n)`.
/// If the forces are in equilibrium (net wrench ≤ `tol` relative to `Σ f_n`, with moments
/// divided by the contact spread ℓ) and strictly inside every cone, the corollaries apply and
/// the grasp is force closure provided the wrench matrix has rank 6 — the thesis' counting
/// argument (two distinct soft fingers, Cor 2.5; three distinct hard fingers, Cor 2.6) is the
/// generic case; three *collinear* hard fingers have rank 5 and are not force closure, which
/// this checker reports with the free rotation as certificate.
///
/// Returns `Ok(None)` when the corollaries do not apply (not in equilibrium, or a force on or
/// outside its cone), `Ok(Some(verdict))` otherwise. The margin is that of the given force
/// distribution: `minᵢ sᵢ / Σ f_n` with `sᵢ` the largest `s` with `cᵢ − s eᵢ ∈ Kᵢ` — a lower
/// bound on the optimal `s*` of [`exact`].
pub fn non_marginal_equilibrium(
    contacts: &[PointContact],
    forces: &[Vec<f64>],
    tol: f64,
) -> Result<Option<ClosureVerdict>, ClosureError> {
    validate(contacts)?;
    if forces.len() != contacts.len() {
        return Err(ClosureError::LengthMismatch {
            field: "forces",
            expected: contacts.len(),
            got: forces.len(),
        });
    }
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(ClosureError::InvalidArgument {
            field: "tol",
            value: tol,
            reason: "must be finite and ≥ 0",
        });
    }
    let s = scaling(contacts);
    let mut net = Vector6::zeros();
    let mut total_fn = 0.0;
    let mut min_slack = f64::INFINITY;
    let mut gram = Matrix6::zeros();
    for (i, (c, f)) in contacts.iter().zip(forces).enumerate() {
        let dof = c.model.dof();
        if f.len() != dof {
            return Err(ClosureError::LengthMismatch {
                field: "forces[i]",
                expected: dof,
                got: f.len(),
            });
        }
        if let Some(j) = f.iter().position(|x| !x.is_finite()) {
            return Err(ClosureError::InvalidArgument {
                field: "forces",
                value: (i * 4 + j) as f64,
                reason: "non-finite entry (value = 4·contact + coordinate)",
            });
        }
        let b = block(c, &s);
        for g in block_cols(&b) {
            gram += g * g.transpose();
        }
        let fn_ = f[0];
        let ft = if dof >= 3 { f[1].hypot(f[2]) } else { 0.0 };
        let tau = if dof == 4 { f[3].abs() } else { 0.0 };
        let (mu, mu_t) = (c.model.mu(), c.model.mu_t());
        // Largest s with (f_n − s, f_t, τ) in the cone.
        let mut slack = fn_;
        if ft > 0.0 {
            slack = slack.min(if mu > 0.0 { fn_ - ft / mu } else { f64::NEG_INFINITY });
        }
        if tau > 0.0 {
            slack = slack.min(if mu_t > 0.0 { fn_ - tau / mu_t } else { f64::NEG_INFINITY });
        }
        min_slack = min_slack.min(slack);
        total_fn += fn_;
        let w = c.wrench(f);
        net += scale_wrench(&w, &s);
    }
    if !(total_fn > 0.0) || min_slack <= 0.0 {
        return Ok(None);
    }
    if net.norm() > tol * total_fn {
        return Ok(None);
    }
    if let Some(t) = lp::rank_deficiency6(&gram) {
        return Ok(Some(verdict(Decision::Not(t), &s)));
    }
    Ok(Some(ClosureVerdict::ForceClosure {
        margin: min_slack / total_fn,
    }))
}
