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
/// `Σ dofᵢ + 1` variables and `7 + Σ rowsᵢ` rows (≈ 6–10 interior-point iterations).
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

/// The force-closure verdict of the `m`-edge linearization, without the margin: the same
/// answer as [`linearized`]`(…).is_closure()`, faster for three hard fingers.
///
/// For three non-collinear point contacts the internal forces are the pairwise compressions
/// along the sides of the contact triangle, `f₁ = t₁₂û₁₂ + t₁₃û₁₃`, `f₂ = −t₁₂û₁₂ + t₂₃û₂₃`,
/// `f₃ = −t₁₃û₁₃ − t₂₃û₂₃` (`ûᵢⱼ` the unit vector from `pᵢ` to `pⱼ`), and three non-collinear
/// points give rank 6. By Thm 2.5 (a strictly positive combination of all the pyramid edges
/// sums to zero) the grasp is force closure iff some `t ∈ R³` puts every `fᵢ` strictly inside
/// its pyramid: an open polyhedral cone in R³. Each pyramid cut by the triangle's plane is a
/// planar wedge bounded by two of its facets, so the cone has six facets; it is non-empty iff
/// the sum of its extreme rays (among the pairwise intersections of those six planes) is
/// strictly inside every facet. That is decided with no solver; within 1e-9 (relative) of a
/// boundary, and for any other contact set, the LP of [`linearized`] decides.
pub fn linearized_is_closure(
    contacts: &[PointContact],
    m: usize,
    kind: Linearization,
) -> Result<bool, ClosureError> {
    validate(contacts)?;
    if let Some(answer) = three_hard_fingers_closure(contacts, m, kind)? {
        return Ok(answer);
    }
    linearized_with(contacts, m, kind, &scaling(contacts)).map(|(v, _)| v.is_closure())
}

/// The force-closure verdict of the exact-cone test, without the margin: the same answer as
/// [`exact`]`(…).is_closure()`, in closed form for three hard fingers.
///
/// As for [`linearized_is_closure`], three non-collinear point contacts are force closure iff
/// some side tensions `t = (t₁₂, t₁₃, t₂₃)` put every contact force `fᵢ(t)` strictly inside its
/// cone (Thm 2.5; the internal forces span exactly the triangle's tensions). Contact `i`'s
/// force depends on two tensions, `fᵢ = x a + y b`, so its cone cut by their plane is
/// `{(x, y) : Q(x, y) = μ²(fᵢ·n)² − ‖fᵢ − (fᵢ·n)n‖² ≥ 0, fᵢ·n ≥ 0}`. `Q` restricted to a plane
/// has at most one positive eigenvalue (the cone's form has one), so the cut is empty but for
/// the apex (no positive eigenvalue), or a wedge bounded by the two rays of `Q = 0` on the side
/// `fᵢ·n > 0` (in `Q`'s eigenbasis, `u √λ₁ = ±v √(−λ₂)`). Each wedge is two half-planes in its
/// two tensions; the six bound an open cone of tensions, non-empty iff the sum of its extreme
/// rays is strictly inside all six (as for [`linearized_is_closure`]). No solver, O(1).
///
/// Within 1e-9 (relative) of a boundary — an eigenvalue of `Q` near 0 or a wedge normal
/// of `fᵢ·n` near 0, or the cone's test — and for any other contact set, the SOCP of [`exact`]
/// decides.
///
/// ```
/// use graspbench::closure::spatial;
/// use graspbench::contact::{ContactModel, PointContact};
/// use nalgebra::{Point3, Vector3};
/// let contacts: Vec<_> = (0..3).map(|k| {
///     let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
///     let n = Vector3::new(a.cos(), a.sin(), 0.0);
///     PointContact::new(Point3::from(n), n, ContactModel::HardFinger { mu: 0.2 }).unwrap()
/// }).collect();
/// assert!(spatial::exact_is_closure(&contacts).unwrap());
/// ```
pub fn exact_is_closure(contacts: &[PointContact]) -> Result<bool, ClosureError> {
    validate(contacts)?;
    if let Some(answer) = three_hard_fingers_exact(contacts) {
        return Ok(answer);
    }
    exact_with(contacts, &scaling(contacts)).map(|(v, _)| v.is_closure())
}

/// The closed-form decision of [`exact_is_closure`] (`None`: not three hard fingers, or too
/// close to a boundary to tell).
fn three_hard_fingers_exact(contacts: &[PointContact]) -> Option<bool> {
    if contacts.len() != 3 {
        return None;
    }
    let f_of_t = side_tensions(contacts)?;
    let mut rows: Vec<Vector3<f64>> = Vec::with_capacity(6);
    for (i, c) in contacts.iter().enumerate() {
        let ContactModel::HardFinger { mu } = c.model else {
            return None;
        };
        if mu <= 0.0 {
            return None;
        }
        let (ja, jb) = TENSION_PAIRS[i];
        let n = c.n.into_inner();
        let (a, b) = (f_of_t[i][ja], f_of_t[i][jb]);
        // Q(w) = wᵀ·form·w for w = (x, y): form = μ² g gᵀ − HᵀH, g = (a·n, b·n), H = [a_t b_t].
        let g = nalgebra::Vector2::new(a.dot(&n), b.dot(&n));
        let (at, bt) = (a - n * g.x, b - n * g.y);
        let gram_t = nalgebra::Matrix2::new(at.dot(&at), at.dot(&bt), at.dot(&bt), bt.dot(&bt));
        let form = g * g.transpose() * (mu * mu) - gram_t;
        let eig = form.symmetric_eigen();
        let (k1, k2) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
            (0, 1)
        } else {
            (1, 0)
        };
        let (l1, l2) = (eig.eigenvalues[k1], eig.eigenvalues[k2]);
        // The form's scale: ‖a‖ = ‖b‖ = 1, so it is O(1 + μ²).
        let tol = WEDGE_TOL * (1.0 + mu * mu);
        if l1.abs() <= tol || l2.abs() <= tol {
            return None; // the plane touches the cone (a ray), or nearly
        }
        if l1 < 0.0 {
            return Some(false); // only the apex: no force of this contact is inside its cone
        }
        let (e1, e2) = (
            eig.eigenvectors.column(k1).into_owned(),
            eig.eigenvectors.column(k2).into_owned(),
        );
        // The wedge's side: Q > 0 along ±e1, and f·n > 0 on one of them.
        let side = g.dot(&e1);
        if side.abs() <= WEDGE_TOL {
            return None;
        }
        let e1 = e1 * side.signum();
        let r1 = e1 * (-l2).sqrt() + e2 * l1.sqrt();
        let r2 = e1 * (-l2).sqrt() - e2 * l1.sqrt();
        // Half-plane normals: perpendicular to one boundary ray, towards the other.
        for (r, other) in [(r1, r2), (r2, r1)] {
            let mut nrm = nalgebra::Vector2::new(-r.y, r.x);
            if nrm.dot(&other) < 0.0 {
                nrm = -nrm;
            }
            let mut row = Vector3::zeros();
            row[ja] = nrm.x;
            row[jb] = nrm.y;
            rows.push(row.normalize());
        }
    }
    tension_cone_open(&rows)
}

/// Relative tolerance of [`linearized_is_closure`]'s geometric decision.
const WEDGE_TOL: f64 = 1e-9;

/// The geometric decision of [`linearized_is_closure`] for three hard fingers (`None`: not
/// that case, or too close to a boundary to tell).
fn three_hard_fingers_closure(
    contacts: &[PointContact],
    m: usize,
    kind: Linearization,
) -> Result<Option<bool>, ClosureError> {
    if contacts.len() != 3
        || !contacts
            .iter()
            .all(|c| matches!(c.model, ContactModel::HardFinger { mu } if mu > 0.0))
    {
        return Ok(None);
    }
    let Some(f_of_t) = side_tensions(contacts) else {
        return Ok(None); // (nearly) collinear: rank conditioning, leave it to the LP
    };
    let mut rows: Vec<Vector3<f64>> = Vec::with_capacity(6);
    for (i, c) in contacts.iter().enumerate() {
        let edges = c
            .linearized(m, kind)
            .map_err(|source| match source {
                ContactError::TooFewEdges { m } => ClosureError::InvalidArgument {
                    field: "m",
                    value: m as f64,
                    reason: "a friction-cone linearization needs at least 3 edges",
                },
                source => ClosureError::InvalidContact { index: i, source },
            })?
            .into_iter()
            .map(|w| w.force)
            .collect::<Vec<_>>();
        // Facet k of the pyramid: inward normal a = e_k × e_{k+1} (edges in angular order).
        let axis: Vector3<f64> = edges.iter().sum();
        let mut b: Vec<Vector3<f64>> = Vec::with_capacity(edges.len());
        for k in 0..edges.len() {
            let mut a = edges[k].cross(&edges[(k + 1) % edges.len()]);
            if a.dot(&axis) < 0.0 {
                a = -a;
            }
            let a = a.normalize();
            // The row a·F_i t, in t coordinates.
            b.push(Vector3::new(
                a.dot(&f_of_t[i][0]),
                a.dot(&f_of_t[i][1]),
                a.dot(&f_of_t[i][2]),
            ));
        }
        // The two binding facets of the planar wedge {t: b_k·t > 0 ∀k} (it lives in the two
        // coordinates contact i uses): the ends of the smallest arc holding every b_k.
        let (ja, jb) = TENSION_PAIRS[i];
        let mut ang: Vec<(f64, usize)> = Vec::with_capacity(b.len());
        for (k, r) in b.iter().enumerate() {
            let (x, y) = (r[ja], r[jb]);
            if x.hypot(y) <= WEDGE_TOL {
                // The triangle's plane lies in (or within rounding of) this facet's plane.
                return Ok(None);
            }
            ang.push((y.atan2(x), k));
        }
        ang.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n = ang.len();
        let (mut gap, mut at) = (ang[0].0 + std::f64::consts::TAU - ang[n - 1].0, 0usize);
        for k in 1..n {
            let g = ang[k].0 - ang[k - 1].0;
            if g > gap {
                gap = g;
                at = k;
            }
        }
        // The normals fill an arc of width TAU − gap; the wedge is non-empty iff that is < π.
        let width = std::f64::consts::TAU - gap;
        if (width - std::f64::consts::PI).abs() <= WEDGE_TOL {
            return Ok(None);
        }
        if width > std::f64::consts::PI {
            return Ok(Some(false));
        }
        let first = ang[at].1;
        let last = ang[(at + n - 1) % n].1;
        rows.push(b[first].normalize());
        rows.push(b[last].normalize());
    }
    Ok(tension_cone_open(&rows))
}

/// Whether the open cone `{t ∈ R³ : rows·t > 0}` of side tensions is non-empty (`None`: within
/// [`WEDGE_TOL`] of the boundary, too close to tell): it is iff the sum of its extreme rays
/// (among the pairwise intersections of the planes) is strictly inside every plane.
fn tension_cone_open(rows: &[Vector3<f64>]) -> Option<bool> {
    // Extreme rays of {t: rows·t ≥ 0} among the pairwise intersections of the planes.
    let mut sum = Vector3::zeros();
    let mut count = 0;
    for k in 0..rows.len() {
        for l in k + 1..rows.len() {
            let r = rows[k].cross(&rows[l]);
            let len = r.norm();
            if len <= WEDGE_TOL {
                continue;
            }
            let r = r / len;
            for cand in [r, -r] {
                if rows.iter().all(|a| a.dot(&cand) >= -WEDGE_TOL) {
                    sum += cand;
                    count += 1;
                }
            }
        }
    }
    if count == 0 {
        return Some(false);
    }
    let sum = sum / sum.norm().max(f64::MIN_POSITIVE);
    let worst = rows
        .iter()
        .map(|a| a.dot(&sum))
        .fold(f64::INFINITY, f64::min);
    if worst.abs() <= 1e3 * WEDGE_TOL {
        return None;
    }
    Some(worst > 0.0)
}

/// The internal forces of three point contacts as side tensions of their triangle: contact
/// `i`'s force is `Σ_j t_j·F[i][j]` for `t = (t₁₂, t₁₃, t₂₃)` (`F[0] = [û₁₂, û₁₃, 0]`,
/// `F[1] = [−û₁₂, 0, û₂₃]`, `F[2] = [0, −û₁₃, −û₂₃]`, `ûᵢⱼ` from `pᵢ` to `pⱼ`). `None` when the
/// points are (nearly) collinear.
fn side_tensions(contacts: &[PointContact]) -> Option<[[Vector3<f64>; 3]; 3]> {
    let p = [contacts[0].p, contacts[1].p, contacts[2].p];
    let d12 = p[1] - p[0];
    let d13 = p[2] - p[0];
    let d23 = p[2] - p[1];
    let scale = d12.norm().max(d13.norm()).max(d23.norm());
    if scale.is_nan() || scale <= 0.0 || d12.cross(&d13).norm() <= 1e-6 * scale * scale {
        return None;
    }
    let (u12, u13, u23) = (d12.normalize(), d13.normalize(), d23.normalize());
    Some([
        [u12, u13, Vector3::zeros()],
        [-u12, Vector3::zeros(), u23],
        [Vector3::zeros(), -u13, -u23],
    ])
}

/// The two tension coordinates contact `i`'s force depends on ([`side_tensions`]).
const TENSION_PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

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
    let gram = gens
        .iter()
        .fold(Matrix6::zeros(), |a, g| a + g * g.transpose());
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
    (angle(&d, &-na) < pa && angle(&-d, &-nb) < pb)
        || (angle(&-d, &-na) < pa && angle(&d, &-nb) < pb)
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
            slack = slack.min(if mu > 0.0 {
                fn_ - ft / mu
            } else {
                f64::NEG_INFINITY
            });
        }
        if tau > 0.0 {
            slack = slack.min(if mu_t > 0.0 {
                fn_ - tau / mu_t
            } else {
                f64::NEG_INFINITY
            });
        }
        min_slack = min_slack.min(slack);
        total_fn += fn_;
        let w = c.wrench(f);
        net += scale_wrench(&w, &s);
    }
    if total_fn.is_nan() || total_fn <= 0.0 || min_slack <= 0.0 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::MARGIN_TOL;
    use nalgebra::{Isometry3, SymmetricEigen, Translation3, Unit, UnitQuaternion};
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn pc(p: [f64; 3], n: [f64; 3], model: ContactModel) -> PointContact {
        let n = Vector3::from(n).normalize();
        PointContact::new(Point3::from(p), n, model).expect("valid test contact")
    }

    fn hard(mu: f64) -> ContactModel {
        ContactModel::HardFinger { mu }
    }

    /// `count` random three-finger grasps around a centre (xorshift from `seed`): points in a
    /// flat box, outward normals jittered from the radial direction (so both verdicts occur),
    /// μ uniform in `[mu_min, mu_min + 1.6]`.
    fn random_three_fingers(seed: u64, count: usize, mu_min: f64) -> Vec<Vec<PointContact>> {
        let mut seed = seed;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        (0..count)
            .map(|_| {
                (0..3)
                    .map(|_| {
                        let p = Vector3::new(rnd(), rnd(), rnd() * 0.3);
                        let n = p.normalize() + Vector3::new(rnd(), rnd(), rnd()) * 0.8;
                        let mu = mu_min + 0.8 * (rnd() + 1.0);
                        pc([p.x, p.y, p.z], [n.x, n.y, n.z], hard(mu))
                    })
                    .collect()
            })
            .collect()
    }

    /// On 3,000 random three-finger grasps around a centre (outward normals jittered from the
    /// radial direction, so both verdicts occur), the geometric path decides nearly all of them
    /// and agrees with the LP wherever the LP's margin is outside its tolerance band.
    #[test]
    fn linearized_verdict_decides_and_agrees_on_random_grasps() {
        fast_path_decides_and_agrees(
            &random_three_fingers(0x2545_f491_4f6c_dd1d, 3000, 0.2),
            |g| three_hard_fingers_closure(g, 8, Linearization::Inscribed).unwrap(),
            |g| linearized_with(g, 8, Linearization::Inscribed, &scaling(g)).unwrap(),
            |margin| (margin - MARGIN_TOL).abs() > 1e-6,
        );
    }

    /// The exact closed form (issue 20 item 1): on 3,000 random three-finger grasps it decides
    /// nearly all of them, and agrees with the SOCP wherever the SOCP's margin is outside its
    /// tolerance band; both verdicts occur.
    #[test]
    fn exact_verdict_decides_and_agrees_with_the_socp_on_random_grasps() {
        fast_path_decides_and_agrees(
            &random_three_fingers(0x9e37_79b9_7f4a_7c15, 3000, 0.05),
            three_hard_fingers_exact,
            |g| {
                let (v, margin) = exact_with(g, &scaling(g)).unwrap();
                assert!(
                    exact_is_closure(g).unwrap() == v.is_closure()
                        || (margin - MARGIN_TOL).abs() <= 1e-6,
                    "exact_is_closure vs SOCP {v:?} (margin {margin})"
                );
                (v, margin)
            },
            |margin| !margin.is_finite() || (margin - MARGIN_TOL).abs() > 1e-6,
        );
    }

    /// On `grasps`, the solver-free verdict `fast` decides at least 99% and agrees with the
    /// solver's `(verdict, raw margin)` wherever `outside_band(margin)`; both verdicts occur
    /// more than 100 times.
    fn fast_path_decides_and_agrees(
        grasps: &[Vec<PointContact>],
        fast: impl Fn(&[PointContact]) -> Option<bool>,
        solver: impl Fn(&[PointContact]) -> (ClosureVerdict, f64),
        outside_band: impl Fn(f64) -> bool,
    ) {
        let (mut decided, mut closure, mut not) = (0, 0, 0);
        for g in grasps {
            let (v, margin) = solver(g);
            if let Some(f) = fast(g) {
                decided += 1;
                if outside_band(margin) {
                    assert_eq!(
                        f,
                        v.is_closure(),
                        "fast {f} vs solver {v:?} (margin {margin}) for {g:?}"
                    );
                }
            }
            if v.is_closure() {
                closure += 1;
            } else {
                not += 1;
            }
        }
        assert!(
            closure > 100 && not > 100,
            "closure {closure}, not {not}: the sample must hold both"
        );
        assert!(
            decided as f64 >= 0.99 * grasps.len() as f64,
            "decided only {decided} of {}",
            grasps.len()
        );
    }

    proptest! {
        /// The closed form agrees with the SOCP outside its tolerance band on arbitrary three
        /// hard fingers (any positions, normals and μ), and never errs where the SOCP is sure.
        #[test]
        fn exact_verdict_agrees_with_the_socp(
            pts in proptest::array::uniform3(proptest::array::uniform3(-1.0..1.0f64)),
            ns in proptest::array::uniform3(proptest::array::uniform3(-1.0..1.0f64)),
            mus in proptest::array::uniform3(0.01..2.0f64),
        ) {
            let mut g = Vec::new();
            for k in 0..3 {
                let n = Vector3::from(ns[k]);
                prop_assume!(n.norm() > 0.1);
                let u = n.normalize();
                g.push(pc(pts[k], [u.x, u.y, u.z], hard(mus[k])));
            }
            let (v, margin) = exact_with(&g, &scaling(&g)).unwrap();
            if let (Some(f), true) = (three_hard_fingers_exact(&g), !margin.is_finite() || (margin - MARGIN_TOL).abs() > 1e-6) {
                prop_assert_eq!(f, v.is_closure(), "closed form {} vs SOCP {:?} (margin {})", f, v, margin);
            }
        }

        /// The thesis' three-point grasp on a ball (Fig. 2.17), normals tilted out of the
        /// equator's plane: the closed form decides it (outside the SOCP's band) and agrees.
        #[test]
        fn exact_verdict_decides_ball_grasps(mu in 0.1..1.2f64, tilt in -0.6..0.6f64) {
            let g: Vec<PointContact> = ball_equator(3, 0.03, hard(mu))
                .into_iter()
                .map(|c| {
                    let n = (c.n.into_inner() + Vector3::z() * tilt).normalize();
                    PointContact::new(c.p, n, c.model).unwrap()
                })
                .collect();
            let (v, margin) = exact_with(&g, &scaling(&g)).unwrap();
            let fast = three_hard_fingers_exact(&g);
            prop_assert!(fast.is_some() || (margin - MARGIN_TOL).abs() <= 1e-6, "undecided: margin {}", margin);
            if let Some(f) = fast {
                prop_assert_eq!(f, v.is_closure());
            }
        }
    }

    /// Every contact's exact cone does non-negative work against the certificate.
    /// σ_max of the length-normalized wrench matrix whose columns are `gens`.
    fn sigma_max(gens: impl IntoIterator<Item = Vector6<f64>>) -> f64 {
        let gram = gens
            .into_iter()
            .fold(Matrix6::zeros(), |acc, g| acc + g * g.transpose());
        SymmetricEigen::new(gram).eigenvalues.max().max(0.0).sqrt()
    }

    /// How far a certificate may fall short of reciprocity, per unit of the twist's
    /// length-normalized size: 1e-6, or, for a certificate of the rank test
    /// (`lp::rank_deficiency6`: the smallest singular vector of the wrench matrix, reciprocal to
    /// every column up to σ_min ≤ `RANK_TOL·σ_max`), `RANK_TOL·σ_max` of the largest wrench
    /// matrix the tests build for these contacts (the exact cones' blocks, the 64-edge
    /// pyramids), times `1 + μ` for a cone's worst generator.
    fn certificate_slack(contacts: &[PointContact]) -> f64 {
        let s = scaling(contacts);
        let exact = sigma_max(
            contacts
                .iter()
                .flat_map(|c| block_cols(&block(c, &s)).to_vec()),
        );
        let pyramids = [Linearization::Inscribed, Linearization::Circumscribed].map(|kind| {
            sigma_max(
                contacts
                    .iter()
                    .flat_map(|c| c.linearized(64, kind).unwrap())
                    .map(|w| scale_wrench(&w, &s)),
            )
        });
        let mu = contacts.iter().map(|c| c.model.mu()).fold(0.0, f64::max);
        (1e-6f64)
            .max(crate::closure::RANK_TOL * exact.max(pyramids[0]).max(pyramids[1]) * (1.0 + mu))
    }

    fn assert_certificate(contacts: &[PointContact], t: &Twist, what: &str) {
        let s = scaling(contacts);
        // Work is compared with the twist's size in length-normalized units.
        let size = t.translation.norm() + t.rotation.norm() * s.length;
        assert!(size > 1e-9, "{what}: certificate is zero: {t:?}");
        let tol = certificate_slack(contacts) * size;
        for (i, c) in contacts.iter().enumerate() {
            let w = min_virtual_work(c, t);
            assert!(
                w >= -tol,
                "{what}: contact {i} does work {w:e} < -{tol:e} against certificate {t:?}"
            );
        }
    }

    fn check(contacts: &[PointContact], v: &ClosureVerdict, what: &str) {
        if let ClosureVerdict::NotClosure { certificate } = v {
            assert_certificate(contacts, certificate, what);
        }
    }

    /// An inscribed-pyramid certificate only has to hold against the pyramid's generators, to
    /// the tolerance of the test that produced it ([`certificate_slack`]).
    fn check_pyramid(contacts: &[PointContact], m: usize, v: &ClosureVerdict) {
        if let ClosureVerdict::NotClosure { certificate: t } = v {
            let size = t.translation.norm() + t.rotation.norm() * scaling(contacts).length;
            let tol = certificate_slack(contacts) * size;
            for (i, c) in contacts.iter().enumerate() {
                for w in c.linearized(m, Linearization::Inscribed).unwrap() {
                    let work = w.virtual_work(t);
                    assert!(
                        work >= -tol,
                        "pyramid generator of contact {i}: work {work:e} < -{tol:e} against {t:?}"
                    );
                }
            }
        }
    }

    fn ball_equator(k: usize, r: f64, model: ContactModel) -> Vec<PointContact> {
        (0..k)
            .map(|i| {
                let a = 2.0 * PI * i as f64 / k as f64;
                let n = [a.cos(), a.sin(), 0.0];
                pc([r * n[0], r * n[1], 0.0], n, model)
            })
            .collect()
    }

    #[test]
    fn three_hard_fingers_on_a_low_friction_ball_are_force_closure() {
        // Fig. 2.17, first class: μ = 0.1 < tan 30°, so no two cones counter-overlap.
        let g = ball_equator(3, 0.04, hard(0.1));
        for pair in [(0, 1), (1, 2), (0, 2)] {
            assert!(
                !two_contact_force_direction_closure(&g[pair.0], &g[pair.1]).unwrap(),
                "cones {pair:?} counter-overlap at μ = 0.1"
            );
        }
        let v = exact(&g).unwrap();
        let margin = v.margin().expect("three hard fingers at 120° are FC");
        // The squeeze f_n = 1/3 each, f_t = 0 is feasible with s = 1/3: the optimum is 1/3.
        assert!(
            (margin - 1.0 / 3.0).abs() < 1e-6,
            "margin {margin}, expected 1/3"
        );
        let lin = linearized(&g, 8, Linearization::Inscribed).unwrap();
        assert!(lin.is_closure(), "inscribed m = 8: {lin:?}");
        // "The ball will slip away if one of the three contact points is removed."
        for skip in 0..3 {
            let two: Vec<_> = (0..3).filter(|&i| i != skip).map(|i| g[i]).collect();
            let v = exact(&two).unwrap();
            assert!(!v.is_closure(), "two fingers without {skip}: {v:?}");
            check(&two, &v, "two of three");
        }
    }

    #[test]
    fn two_hard_fingers_are_never_force_closure() {
        // §2.4.3: no torque about the line joining the two contacts, whatever μ.
        let mut rng = 0x1234_5678u64;
        let mut r = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..200 {
            let p1 = [r(), r(), r()];
            let p2 = [r(), r(), r()];
            let d = Vector3::from(p2) - Vector3::from(p1);
            // Antipodal-ish normals so that the cones do counter-overlap.
            let n1 = (-d + Vector3::new(r(), r(), r()) * 0.2).normalize();
            let n2 = (d + Vector3::new(r(), r(), r()) * 0.2).normalize();
            let g = [pc(p1, n1.into(), hard(2.0)), pc(p2, n2.into(), hard(2.0))];
            let v = exact(&g).unwrap();
            let t = *v.certificate().expect("two hard fingers are never FC");
            assert_certificate(&g, &t, "two hard fingers");
            // The free motion is the rotation about P1P2: both points stay put.
            let v1 = t.velocity_at(&g[0].p).norm();
            let v2 = t.velocity_at(&g[1].p).norm();
            assert!(
                v1 < 1e-6 && v2 < 1e-6 && t.rotation.cross(&d).norm() < 1e-6 * d.norm(),
                "certificate {t:?} is not the rotation about P1P2 (|v1| {v1:e}, |v2| {v2:e})"
            );
            assert!(
                !linearized(&g, 16, Linearization::Circumscribed)
                    .unwrap()
                    .is_closure()
            );
        }
    }

    #[test]
    fn two_soft_fingers_follow_lemma_2_4_and_thm_2_4() {
        let soft = ContactModel::SoftFinger {
            mu: 0.5,
            mu_t: 0.005,
        };
        let phi = 0.5f64.atan();
        // Opposite parallel faces (ψ = 0), segment along the normals: FC.
        let a = pc([-0.05, 0.0, 0.0], [-1.0, 0.0, 0.0], soft);
        let b = pc([0.05, 0.01, 0.0], [1.0, 0.0, 0.0], soft);
        assert!(two_soft_fingers(&a, &b).unwrap());
        let v = exact(&[a, b]).unwrap();
        assert!(v.is_closure(), "{v:?}");
        // Same faces, offset so the segment leaves the cones: not FC, although ψ = 0 < 2φ.
        let off = 0.1 * (phi + 0.05).tan();
        let b2 = pc([0.05, off, 0.0], [1.0, 0.0, 0.0], soft);
        assert!(two_contact_force_direction_closure(&a, &b2).unwrap());
        assert!(!two_soft_fingers(&a, &b2).unwrap());
        let v = exact(&[a, b2]).unwrap();
        assert!(!v.is_closure(), "{v:?}");
        check(&[a, b2], &v, "soft offset");
        // Faces tilted by ψ slightly more than 2φ: not even force-direction closure.
        let psi = 2.0 * phi + 0.02;
        let nb = [psi.cos(), psi.sin(), 0.0];
        let b3 = pc([0.05, 0.0, 0.0], nb, soft);
        assert!(!two_contact_force_direction_closure(&a, &b3).unwrap());
        assert!(!exact(&[a, b3]).unwrap().is_closure());
        // Hard fingers are rejected by Thm 2.4's checker with the field named.
        let h = pc([0.05, 0.0, 0.0], [1.0, 0.0, 0.0], hard(0.5));
        assert!(matches!(
            two_soft_fingers(&a, &h),
            Err(ClosureError::InvalidArgument { field: "model", .. })
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        /// Thm 2.4 against the exact SOCP on random soft-finger pairs, outside a tolerance band
        /// around the cone boundaries.
        #[test]
        fn thm_2_4_agrees_with_the_exact_test(
            p in proptest::array::uniform3(-1.0..1.0f64),
            n1 in proptest::array::uniform3(-1.0..1.0f64),
            n2 in proptest::array::uniform3(-1.0..1.0f64),
            mu in 0.1..1.5f64, mu_t in 0.001..0.05f64,
        ) {
            let n1 = Vector3::from(n1);
            let n2 = Vector3::from(n2);
            prop_assume!(n1.norm() > 0.1 && n2.norm() > 0.1 && Vector3::from(p).norm() > 0.1);
            let soft = ContactModel::SoftFinger { mu, mu_t };
            let a = pc([0.0; 3], n1.normalize().into(), soft);
            let b = pc(p, n2.normalize().into(), soft);
            // Distance of the configuration from the Thm 2.4 boundary, in angle.
            let d = b.p - a.p;
            let phi = mu.atan();
            let gap = |x: &Vector3<f64>, n: &Vector3<f64>| (angle(x, &-n) - phi).abs();
            let band = [gap(&d, &a.n), gap(&-d, &b.n), gap(&-d, &a.n), gap(&d, &b.n)]
                .into_iter().fold(f64::INFINITY, f64::min);
            prop_assume!(band > 1e-3);
            let geo = two_soft_fingers(&a, &b).unwrap();
            let v = exact(&[a, b]).unwrap();
            // Thm 2.4 ⇒ FC always. The converse neglects that torsion (τ₁n₁ + τ₂n₂) can balance
            // a small couple when n₁ ∦ n₂, letting the forces tilt off the segment by up to
            // ≈ μ_t/|P₁P₂| rad: the SOCP is exact, Thm 2.4 is exact only outside that band.
            if geo {
                prop_assert!(v.is_closure(), "Thm 2.4 says FC, SOCP says {:?}", v);
                prop_assert!(two_contact_force_direction_closure(&a, &b).unwrap(), "Lemma 2.4 violated");
            } else if band > 1e-3 + 4.0 * mu_t / d.norm() {
                prop_assert!(!v.is_closure(), "Thm 2.4 says not FC (band {}), SOCP says {:?}", band, v);
            }
            check(&[a, b], &v, "soft pair");
        }
    }

    /// Seven frictionless contacts on the cube [−1, 1]³ (Fig. 2.19): two on +x, one on each
    /// other face, chosen so that the unique zero combination is strictly positive
    /// (α = 1 except α = 2 on −x).
    fn seven_on_cube() -> Vec<PointContact> {
        let f = ContactModel::Frictionless;
        vec![
            pc([1.0, 0.5, 0.5], [1.0, 0.0, 0.0], f),
            pc([-1.0, 0.3, 0.2], [-1.0, 0.0, 0.0], f),
            pc([0.2, 1.0, 0.5], [0.0, 1.0, 0.0], f),
            pc([0.2, -1.0, 0.0], [0.0, -1.0, 0.0], f),
            pc([0.1, 0.0, 1.0], [0.0, 0.0, 1.0], f),
            pc([0.5, -0.5, -1.0], [0.0, 0.0, -1.0], f),
            pc([1.0, 0.1, -0.5], [1.0, 0.0, 0.0], f),
        ]
    }

    #[test]
    fn seven_frictionless_contacts_on_a_cube() {
        let g = seven_on_cube();
        // Independent check of Thm 2.5: the explicit strictly positive zero combination.
        let alpha = [1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        let net: Vector6<f64> = g
            .iter()
            .zip(alpha)
            .map(|(c, a)| c.wrench(&[a]).to_vector())
            .sum();
        assert!(net.norm() < 1e-12, "net wrench {net:?}");
        let v = exact(&g).unwrap();
        let m = v.margin().expect("Fig. 2.19 grasp is FC");
        // Unique zero combination normalized to Σα = 1 gives s* = min α / Σα = 1/8.
        assert!((m - 1.0 / 8.0).abs() < 1e-6, "margin {m}, expected 1/8");
        let lin = linearized(&g, 4, Linearization::Inscribed).unwrap();
        assert!(
            (lin.margin().unwrap() - m).abs() < 1e-6,
            "LP {lin:?} vs SOCP {m}"
        );
        for skip in 0..7 {
            let six: Vec<_> = (0..7).filter(|&i| i != skip).map(|i| g[i]).collect();
            let v = exact(&six).unwrap();
            assert!(!v.is_closure(), "without contact {skip}: {v:?}");
            check(&six, &v, "six of seven");
        }
        // Six face-centre contacts: every line passes through the centre, no torque at all.
        let f = ContactModel::Frictionless;
        let centres: Vec<_> = (0..6)
            .map(|i| {
                let mut n = [0.0; 3];
                n[i / 2] = if i % 2 == 0 { 1.0 } else { -1.0 };
                pc(n, n, f)
            })
            .collect();
        let v = exact(&centres).unwrap();
        assert!(!v.is_closure());
        check(&centres, &v, "face centres");
    }

    fn model_strategy() -> impl Strategy<Value = ContactModel> {
        prop_oneof![
            Just(ContactModel::Frictionless),
            (0.05..1.2f64).prop_map(|mu| ContactModel::HardFinger { mu }),
            (0.05..1.2f64, 0.001..0.05f64)
                .prop_map(|(mu, mu_t)| ContactModel::SoftFinger { mu, mu_t }),
        ]
    }

    /// Random contacts on a sphere of radius 0.05 with normals tilted from the radial direction.
    fn grasp_strategy(k: std::ops::Range<usize>) -> impl Strategy<Value = Vec<PointContact>> {
        proptest::collection::vec(
            (
                proptest::array::uniform3(-1.0..1.0f64),
                proptest::array::uniform3(-0.5..0.5f64),
                model_strategy(),
            ),
            k,
        )
        .prop_map(|v| {
            v.into_iter()
                .map(|(p, tilt, model)| {
                    let p = Vector3::from(p);
                    let p = if p.norm() < 1e-3 {
                        Vector3::x()
                    } else {
                        p.normalize()
                    };
                    let n = (p + Vector3::from(tilt)).normalize();
                    PointContact::new(Point3::from(p * 0.05), n, model).unwrap()
                })
                .collect()
        })
    }

    fn hard_grasp_strategy(k: std::ops::Range<usize>) -> impl Strategy<Value = Vec<PointContact>> {
        (grasp_strategy(k), 0.05..1.2f64).prop_map(|(g, mu)| {
            g.into_iter()
                .map(|c| PointContact {
                    model: hard(mu),
                    ..c
                })
                .collect()
        })
    }

    fn isometry() -> impl Strategy<Value = Isometry3<f64>> {
        (
            proptest::array::uniform3(-3.0..3.0f64),
            proptest::array::uniform3(-2.0..2.0f64),
        )
            .prop_map(|(t, r)| {
                Isometry3::from_parts(
                    Translation3::from(Vector3::from(t)),
                    UnitQuaternion::new(Vector3::from(r)),
                )
            })
    }

    fn moved(g: &[PointContact], x: &Isometry3<f64>) -> Vec<PointContact> {
        g.iter()
            .map(|c| PointContact {
                p: x * c.p,
                n: Unit::new_normalize(x.rotation * c.n.into_inner()),
                model: c.model,
            })
            .collect()
    }

    fn raw_exact(g: &[PointContact]) -> (ClosureVerdict, f64) {
        exact_with(g, &scaling(g)).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        /// Inscribed ⊂ exact ⊂ circumscribed, in verdicts and in margins; and the inscribed
        /// margin converges to the exact one as m grows.
        #[test]
        fn linearized_brackets_the_exact_test(g in grasp_strategy(2..5)) {
            let s = scaling(&g);
            let (ve, me) = exact_with(&g, &s).unwrap();
            check(&g, &ve, "exact");
            let mut last_gap = f64::INFINITY;
            for m in [4usize, 8, 16, 64] {
                let (vi, mi) = linearized_with(&g, m, Linearization::Inscribed, &s).unwrap();
                let (vc, mc) = linearized_with(&g, m, Linearization::Circumscribed, &s).unwrap();
                check_pyramid(&g, m, &vi);
                check(&g, &vc, "circumscribed");
                prop_assert!(!vi.is_closure() || ve.is_closure(), "m = {m}: inscribed FC ({vi:?}) but exact {ve:?}");
                prop_assert!(!ve.is_closure() || vc.is_closure(), "m = {m}: exact FC ({ve:?}) but circumscribed {vc:?}");
                if me.is_finite() && mi.is_finite() && mc.is_finite() {
                    prop_assert!(mi <= me + 1e-7 && me <= mc + 1e-7, "m = {m}: margins {mi} ≤ {me} ≤ {mc} violated");
                    if me > MARGIN_TOL {
                        let gap = me - mi;
                        prop_assert!(gap <= last_gap + 1e-7, "m = {m}: gap {gap} grew from {last_gap}");
                        last_gap = gap;
                    }
                }
            }
            // The 64-edge pyramid is within (1 − cos(π/64)) ≈ 1.2e-3 of the cone.
            if me > 0.01 {
                let vi = linearized(&g, 64, Linearization::Inscribed).unwrap();
                prop_assert!(vi.is_closure(), "exact margin {me} but inscribed(64) {vi:?}");
            }
        }

        /// Verdicts and margins are invariant under a rigid motion of the grasp and under a
        /// change of the reference point; certificates move with the grasp.
        #[test]
        fn verdicts_are_frame_and_reference_invariant(g in grasp_strategy(2..6), x in isometry(),
                                                      q in proptest::array::uniform3(-0.5..0.5f64)) {
            // Reference points up to ten grasp radii away (the public API uses the centroid,
            // which is best conditioned; far reference points only cost accuracy).
            let (v0, m0) = raw_exact(&g);
            let g1 = moved(&g, &x);
            let (v1, m1) = raw_exact(&g1);
            let s2 = Scaling { reference: Point3::from(q), length: 0.37 };
            let (v2, m2) = exact_with(&g, &s2).unwrap();
            // Verdicts are compared outside the tolerance band around the threshold: a margin
            // within 1e-7 of MARGIN_TOL may fall on either side in another frame (solver accuracy).
            let band = |m: f64| m.is_finite() && (m - MARGIN_TOL).abs() < 1e-7;
            if !(band(m0) || band(m1) || band(m2)) {
                prop_assert_eq!(v0.is_closure(), v1.is_closure(), "rigid motion changed {:?} to {:?}", v0, v1);
                prop_assert_eq!(v0.is_closure(), v2.is_closure(), "reference change {:?} to {:?}", v0, v2);
            }
            if let (Some(a), Some(b), Some(c)) = (v0.margin(), v1.margin(), v2.margin()) {
                prop_assert!((a - b).abs() < 1e-6 && (a - c).abs() < 1e-6, "margins {a} {b} {c}");
            }
            if m0.is_finite() && m1.is_finite() {
                prop_assert!((m0 - m1).abs() < 1e-6, "raw margins {m0} vs {m1}");
            }
            if m0.is_finite() && m2.is_finite() {
                prop_assert!((m0 - m2).abs() < 1e-6, "raw margins {m0} vs {m2} (reference {q:?})");
            }
            check(&g, &v0, "original");
            check(&g1, &v1, "moved");
            check(&g, &v2, "other reference");
            if let ClosureVerdict::NotClosure { certificate } = v0 {
                // The certificate carried by the motion is a certificate of the moved grasp.
                assert_certificate(&g1, &certificate.transformed(&x), "transported certificate");
            }
            // The pyramids' orientation follows `tangent_basis`, which is not rotation-equivariant,
            // so the LP is only translation- and reference-invariant.
            let shift = Isometry3::from_parts(x.translation, UnitQuaternion::identity());
            let l0 = linearized(&g, 8, Linearization::Inscribed).unwrap();
            let l1 = linearized(&moved(&g, &shift), 8, Linearization::Inscribed).unwrap();
            prop_assert_eq!(l0.is_closure(), l1.is_closure());
            if let (Some(a), Some(b)) = (l0.margin(), l1.margin()) {
                prop_assert!((a - b).abs() < 1e-6, "LP margins {a} vs {b}");
            }
        }

        /// The geometric three-finger verdict agrees with the LP's, outside the LP's tolerance
        /// band, on random grasps (three hard fingers, any μ, inscribed and circumscribed).
        #[test]
        fn linearized_verdict_agrees_with_the_lp(
            pts in proptest::array::uniform3(proptest::array::uniform3(-1.0..1.0f64)),
            ns in proptest::array::uniform3(proptest::array::uniform3(-1.0..1.0f64)),
            mus in proptest::array::uniform3(0.05..1.5f64),
            m in 3usize..12,
            circ in proptest::bool::ANY,
        ) {
            let mut g = Vec::new();
            for k in 0..3 {
                let n = Vector3::from(ns[k]);
                prop_assume!(n.norm() > 0.1);
                let u = n.normalize();
                g.push(pc(pts[k], [u.x, u.y, u.z], hard(mus[k])));
            }
            let kind = if circ { Linearization::Circumscribed } else { Linearization::Inscribed };
            let (v, margin) = linearized_with(&g, m, kind, &scaling(&g)).unwrap();
            let fast = three_hard_fingers_closure(&g, m, kind).unwrap();
            if let (Some(f), true) = (fast, margin.is_finite() && (margin - MARGIN_TOL).abs() > 1e-6) {
                prop_assert_eq!(f, v.is_closure(), "geometric {} vs LP {:?} (margin {})", f, v, margin);
            }
            prop_assert_eq!(linearized_is_closure(&g, m, kind).unwrap() == v.is_closure() || (margin - MARGIN_TOL).abs() <= 1e-6, true);
        }

        /// Inward-facing hard fingers on a ball (the thesis' three-point grasp): the geometric
        /// path decides them, and agrees.
        #[test]
        fn linearized_verdict_decides_ball_grasps(mu in 0.1..1.2f64, tilt in -0.6..0.6f64) {
            let g = ball_equator(3, 0.03, hard(mu));
            let g: Vec<PointContact> = g
                .into_iter()
                .map(|c| {
                    let n = (c.n.into_inner() + Vector3::z() * tilt).normalize();
                    PointContact::new(c.p, n, c.model).expect("valid")
                })
                .collect();
            let (v, margin) = linearized_with(&g, 8, Linearization::Inscribed, &scaling(&g)).unwrap();
            let fast = three_hard_fingers_closure(&g, 8, Linearization::Inscribed).unwrap();
            prop_assert!(fast.is_some() || (margin - MARGIN_TOL).abs() <= 1e-6, "undecided, margin {margin}");
            if let Some(f) = fast {
                prop_assert!(f == v.is_closure() || (margin - MARGIN_TOL).abs() <= 1e-6, "geometric {f} vs LP {v:?} (margin {margin})");
            }
        }

        /// Cor 2.6: a non-marginal equilibrium of ≥ 3 non-collinear hard fingers is FC; the
        /// checker agrees with the exact test and its margin is a lower bound.
        #[test]
        fn non_marginal_equilibrium_implies_closure(g in hard_grasp_strategy(3..5)) {
            let (v, m) = raw_exact(&g);
            prop_assume!(m.is_finite() && m > 1e-4);
            // The SOCP optimum is a strictly interior equilibrium (margin > 0).
            let s = scaling(&g);
            let blocks: Vec<_> = g.iter().map(|c| block(c, &s)).collect();
            let forces = equilibrium_forces(&blocks, s.length);
            let r = non_marginal_equilibrium(&g, &forces, 1e-6).unwrap();
            let r = r.expect("the SOCP optimum is a non-marginal equilibrium");
            let mr = r.margin().expect("Cor 2.6");
            prop_assert!(v.is_closure() && mr <= m + 1e-6, "checker margin {mr} vs s* {m}");
        }
    }

    /// Local forces (physical units) of the SOCP optimum.
    fn equilibrium_forces(blocks: &[Block], length: f64) -> Vec<Vec<f64>> {
        let x = lp::exact_cone_socp_primal(blocks).expect("SOCP solves");
        let mut out = Vec::new();
        let mut k = 0;
        for b in blocks {
            let n = block_cols(b).len();
            let mut f: Vec<f64> = x[k..k + n].to_vec();
            k += n;
            if let Cone::Soft { .. } = b.cone {
                f[3] *= length; // τ = ℓ τ'
            }
            out.push(f);
        }
        out
    }

    #[test]
    fn collinear_hard_fingers_in_equilibrium_are_not_force_closure() {
        // Cor 2.6 needs non-collinear contacts: rotation about the common line is free.
        let g = [
            pc([-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], hard(1.0)),
            pc([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], hard(1.0)),
            pc([0.5, 0.0, 0.0], [0.0, 1.0, 0.0], hard(1.0)),
        ];
        // Tangential forces (0.25, 0.75) along +y balance the third finger's push (derived by
        // hand: force and z-moment balance).
        let (t1a, t2a) = g[0].tangents();
        let (t1b, t2b) = g[1].tangents();
        let fa = [
            1.0,
            0.25 * Vector3::y().dot(&t1a),
            0.25 * Vector3::y().dot(&t2a),
        ];
        let fb = [
            1.0,
            0.75 * Vector3::y().dot(&t1b),
            0.75 * Vector3::y().dot(&t2b),
        ];
        let forces = vec![fa.to_vec(), fb.to_vec(), vec![1.0, 0.0, 0.0]];
        let net: Vector6<f64> = g
            .iter()
            .zip(&forces)
            .map(|(c, f)| c.wrench(f).to_vector())
            .sum();
        assert!(
            net.norm() < 1e-12,
            "hand-derived equilibrium is off: {net:?}"
        );
        let r = non_marginal_equilibrium(&g, &forces, 1e-9)
            .unwrap()
            .expect("applies");
        let t = *r.certificate().expect("collinear hard fingers are not FC");
        assert_certificate(&g, &t, "collinear");
        assert!(
            t.rotation.cross(&Vector3::x()).norm() < 1e-6,
            "free rotation about x, got {t:?}"
        );
        assert!(!exact(&g).unwrap().is_closure());
        // Off equilibrium, the corollary does not apply.
        let mut bad = forces.clone();
        bad[2][0] = 2.0;
        assert_eq!(non_marginal_equilibrium(&g, &bad, 1e-9).unwrap(), None);
    }

    #[test]
    fn soft_fingers_in_non_marginal_equilibrium_are_force_closure() {
        // Cor 2.5: two distinct soft fingers squeezing along their common normal.
        let soft = ContactModel::SoftFinger {
            mu: 0.4,
            mu_t: 0.002,
        };
        let g = [
            pc([-0.03, 0.0, 0.0], [-1.0, 0.0, 0.0], soft),
            pc([0.03, 0.0, 0.0], [1.0, 0.0, 0.0], soft),
        ];
        let f = vec![vec![2.0, 0.1, -0.2, 0.001], vec![2.0, 0.0, 0.0, 0.0]];
        // Not in equilibrium (tangential + torsion on one side only): does not apply.
        assert_eq!(non_marginal_equilibrium(&g, &f, 1e-9).unwrap(), None);
        let f = vec![vec![2.0, 0.0, 0.0, 0.0], vec![2.0, 0.0, 0.0, 0.0]];
        let v = non_marginal_equilibrium(&g, &f, 1e-9)
            .unwrap()
            .expect("applies");
        assert_eq!(v, ClosureVerdict::ForceClosure { margin: 0.5 });
        assert!(exact(&g).unwrap().is_closure());
    }

    #[test]
    fn zero_friction_reduces_to_frictionless() {
        let g = ball_equator(3, 0.04, hard(0.0));
        let v = exact(&g).unwrap();
        assert!(!v.is_closure());
        check(&g, &v, "μ = 0");
        let v = linearized(&g, 8, Linearization::Circumscribed).unwrap();
        assert!(!v.is_closure());
    }

    #[test]
    fn bad_input_is_an_error_naming_the_field() {
        assert_eq!(exact(&[]), Err(ClosureError::EmptyContacts));
        let good = pc([0.0; 3], [0.0, 0.0, 1.0], hard(0.5));
        let nan = PointContact {
            p: Point3::new(f64::NAN, 0.0, 0.0),
            ..good
        };
        assert!(matches!(
            exact(&[good, nan]),
            Err(ClosureError::InvalidContact {
                index: 1,
                source: ContactError::NonFinite { field: "p" }
            })
        ));
        let long = PointContact {
            n: Unit::new_unchecked(Vector3::new(0.0, 0.0, 2.0)),
            ..good
        };
        assert!(matches!(
            exact(&[long]),
            Err(ClosureError::InvalidContact {
                index: 0,
                source: ContactError::NonUnitNormal { field: "n", .. }
            })
        ));
        let neg = PointContact {
            model: hard(-0.1),
            ..good
        };
        assert!(matches!(
            linearized(&[good, neg], 8, Linearization::Inscribed),
            Err(ClosureError::InvalidContact {
                index: 1,
                source: ContactError::InvalidFriction { field: "mu", .. }
            })
        ));
        assert!(matches!(
            linearized(&[good], 2, Linearization::Inscribed),
            Err(ClosureError::InvalidArgument { field: "m", .. })
        ));
        assert!(matches!(
            vector_closure(&[Wrench::zero()], 0.0),
            Err(ClosureError::InvalidArgument {
                field: "length",
                ..
            })
        ));
        assert!(matches!(
            non_marginal_equilibrium(&[good], &[vec![1.0]], 1e-9),
            Err(ClosureError::LengthMismatch {
                field: "forces[i]",
                expected: 3,
                got: 1
            })
        ));
        assert!(matches!(
            non_marginal_equilibrium(&[good], &[], 1e-9),
            Err(ClosureError::LengthMismatch {
                field: "forces",
                ..
            })
        ));
        // Degenerate but valid input is an answer: all contacts at one point.
        let v = exact(&[good, good, good]).unwrap();
        assert!(!v.is_closure());
    }

    #[test]
    fn vector_closure_of_the_cross_polytope() {
        // ±e_k in R⁶ (as wrenches with unit length): FC with s* = 1/12 (all α equal).
        let mut w = Vec::new();
        for k in 0..6 {
            for s in [-1.0, 1.0] {
                let mut v = Vector6::zeros();
                v[k] = s;
                w.push(Wrench::from_vector(&v));
            }
        }
        let v = vector_closure(&w, 1.0).unwrap();
        assert!((v.margin().unwrap() - 1.0 / 12.0).abs() < 1e-7, "{v:?}");
        w.pop();
        let v = vector_closure(&w, 1.0).unwrap();
        let t = v.certificate().expect("without −e6 not FC");
        // +e6 was removed; the only twist with non-negative work on the rest is −e6 in the
        // (d, δ) pairing: δ_z < 0, everything else zero.
        assert!(t.rotation.z < -0.99 && t.translation.norm() < 1e-6, "{t:?}");
    }
}
