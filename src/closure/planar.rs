//! Planar force closure (thesis §2.3): the geometric predicates of Thm 2.1 / Cor 2.1
//! (force-direction closure), Thm 2.2 / Cor 2.2 (torque closure by a four-tuple), Cor 2.3 (two
//! friction contacts) and Thm 2.3 (force closure), and an LP over the generating wrenches of
//! [`PlanarContact`]s.
//!
//! Wrenches are `(f_x, f_y, m_z)` (Eq. 2.12) with moments about the origin; every generator of a
//! planar contact is a pure force, so it has a line of action `{x : x × f = m}`.

use super::lp::{self, Decision};
use super::{ClosureError, ClosureVerdict, Scaling, twist2_from_scaled};
use crate::contact::{ContactError, PlanarContact, PlanarModel, UNIT_NORMAL_TOL};
use crate::screw::{Twist2, Wrench2, cross2};
use nalgebra::{Matrix3, Unit, Vector2, Vector3};

/// Validates planar contacts (their fields are public).
pub(crate) fn validate(contacts: &[PlanarContact]) -> Result<(), ClosureError> {
    if contacts.is_empty() {
        return Err(ClosureError::EmptyContacts);
    }
    let unit = |field: &'static str, n: &Unit<Vector2<f64>>| {
        let norm = n.as_ref().norm();
        if !norm.is_finite() {
            Err(ContactError::NonFinite { field })
        } else if (norm - 1.0).abs() > UNIT_NORMAL_TOL {
            Err(ContactError::NonUnitNormal { field, norm })
        } else {
            Ok(())
        }
    };
    let finite = |field: &'static str, p: &Vector2<f64>| {
        if p.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(ContactError::NonFinite { field })
        }
    };
    for (index, c) in contacts.iter().enumerate() {
        let r = match c {
            PlanarContact::Point { p, n, model } => finite("p", p)
                .and_then(|_| unit("n", n))
                .and_then(|_| model.validate()),
            PlanarContact::Edge { ends, n, model } => finite("a", &ends[0])
                .and_then(|_| finite("b", &ends[1]))
                .and_then(|_| unit("n", n))
                .and_then(|_| model.validate()),
            PlanarContact::SoftVertex { p, normals, mu } => finite("p", p)
                .and_then(|_| unit("n1", &normals[0]))
                .and_then(|_| unit("n2", &normals[1]))
                .and_then(|_| PlanarModel::Friction { mu: *mu }.validate()),
        };
        r.map_err(|source| ClosureError::InvalidContact { index, source })?;
    }
    Ok(())
}

fn scaling(contacts: &[PlanarContact]) -> Scaling<Vector2<f64>> {
    let mut sum = Vector2::zeros();
    let mut k = 0.0;
    for c in contacts {
        for p in c.points() {
            sum += p;
            k += 1.0;
        }
    }
    let r = sum / k;
    let l = contacts
        .iter()
        .flat_map(|c| c.points())
        .map(|p| (p - r).norm())
        .fold(0.0, f64::max);
    Scaling {
        reference: r,
        length: if l > 0.0 { l } else { 1.0 },
    }
}

fn scaled(w: &Wrench2, s: &Scaling<Vector2<f64>>) -> Vector3<f64> {
    let w = w.about(&s.reference);
    Vector3::new(w.force.x, w.force.y, w.moment / s.length)
}

/// LP test with explicit scaling: the verdict and the raw signed margin (`NaN` when decided by
/// the rank test alone), plus `σ_min²/σ_max²` of the scaled generator matrix.
pub(crate) fn lp_with(
    contacts: &[PlanarContact],
    s: &Scaling<Vector2<f64>>,
) -> Result<(ClosureVerdict<Twist2>, f64, f64), ClosureError> {
    let mut gens = Vec::with_capacity(4 * contacts.len());
    let mut weights = Vec::with_capacity(4 * contacts.len());
    let mut gram = Matrix3::zeros();
    for c in contacts {
        let g = c.generators();
        let k = g.len() as f64;
        for w in &g {
            let v = scaled(w, s);
            gram += v * v.transpose();
            gens.push(v);
            weights.push(1.0 / k);
        }
    }
    let eig = gram.symmetric_eigenvalues();
    let ratio = eig.min() / eig.max();
    let verdict = |d: Decision<3>| match d {
        Decision::Closure(margin) => ClosureVerdict::ForceClosure { margin },
        Decision::Not(t) => ClosureVerdict::NotClosure {
            certificate: twist2_from_scaled(&t, s),
        },
    };
    if let Some(t) = lp::rank_deficiency3(&gram) {
        return Ok((verdict(Decision::Not(t)), f64::NAN, ratio));
    }
    let raw = lp::vector_closure_lp(&gens, &weights)?;
    Ok((verdict(lp::decide(raw)?), raw.margin, ratio))
}

/// Planar force-closure test by LP over the generating wrenches of the contacts (Thm 2.3,
/// Thm 2.5 with n = 3): force closure iff the generators have rank 3 and a strictly positive
/// combination of them is zero.
///
/// Margin: `max s` with `Σ α_j g_j = 0`, `Σ α_j = 1`, `α_j ≥ s / mᵢ` (`mᵢ` generators of contact
/// `i`, each a unit force as returned by [`PlanarContact::generators`]); certificate: a planar
/// twist about the origin doing non-negative work against every generator.
///
/// ```
/// use graspbench::closure::planar;
/// use graspbench::contact::{PlanarContact, PlanarModel};
/// use nalgebra::Vector2;
/// let f = PlanarModel::Friction { mu: 0.3 };
/// let a = PlanarContact::point(Vector2::new(-1.0, 0.0), -Vector2::x(), f).unwrap();
/// let b = PlanarContact::point(Vector2::new(1.0, 0.0), Vector2::x(), f).unwrap();
/// assert!(planar::lp(&[a, b]).unwrap().is_closure()); // Cor 2.3: PQ inside both cones
/// ```
pub fn lp(contacts: &[PlanarContact]) -> Result<ClosureVerdict<Twist2>, ClosureError> {
    validate(contacts)?;
    lp_with(contacts, &scaling(contacts)).map(|(v, _, _)| v)
}

/// Thm 2.1 / Cor 2.1: a set of planar force directions can generate force in any direction iff
/// three of them, two independent, have a strictly positive zero combination — equivalently
/// their end points draw a non-degenerate triangle strictly containing the origin.
/// Returns the indices of such a triple, or `None`.
///
/// Cost: `O(n³)` triples, each three 2×2 determinants (n is small: two per contact).
pub fn force_direction_closure(forces: &[Vector2<f64>]) -> Option<[usize; 3]> {
    let n = forces.len();
    for i in 0..n {
        for j in i + 1..n {
            let cij = cross2(&forces[i], &forces[j]);
            if cij == 0.0 {
                continue;
            }
            for k in j + 1..n {
                // Origin strictly inside the triangle (f_i, f_j, f_k): the three cross products
                // around it have the same strict sign.
                let cjk = cross2(&forces[j], &forces[k]);
                let cki = cross2(&forces[k], &forces[i]);
                if (cij > 0.0 && cjk > 0.0 && cki > 0.0) || (cij < 0.0 && cjk < 0.0 && cki < 0.0) {
                    return Some([i, j, k]);
                }
            }
        }
    }
    None
}

/// The point where the lines of action of two pure forces meet; `None` if they are parallel.
fn intersection(a: &Wrench2, b: &Wrench2) -> Option<Vector2<f64>> {
    let det = cross2(&a.force, &b.force);
    if det == 0.0 {
        return None;
    }
    // Solve x × f_a = m_a, x × f_b = m_b (Cramer).
    Some(Vector2::new(
        (a.force.x * b.moment - b.force.x * a.moment) / det,
        (a.force.y * b.moment - b.force.y * a.moment) / det,
    ))
}

/// Whether `d` is strictly inside the 2D cone spanned by `f1`, `f2` (not parallel).
fn strictly_inside(d: &Vector2<f64>, f1: &Vector2<f64>, f2: &Vector2<f64>) -> bool {
    let det = cross2(f1, f2);
    let alpha = cross2(d, f2) / det;
    let beta = cross2(f1, d) / det;
    alpha > 0.0 && beta > 0.0
}

/// Thm 2.2 / Cor 2.2 applied to four pure planar forces: the four-tuple is force closure iff
/// (1) three of the four lines of action are neither concurrent nor all parallel, and (2) with
/// `P₁₂`, `P₃₄` the intersections of the lines of the two pairs, the segment `P₁₂P₃₄` (or
/// `P₃₄P₁₂`) points strictly into the cone `C₁₂` of the first pair and out of the cone `C₃₄` of
/// the second (then `P₃₄ − P₁₂ = ±(αf₁ + βf₂) = ∓(γf₃ + δf₄)` with α…δ > 0).
///
/// Condition (1) is tested as: some three of the wrench vectors are linearly independent
/// (three lines through one point, or three parallel lines, have dependent wrenches). For (2),
/// a pairing with non-parallel pairs is chosen (Lemma A.1: all pairings are equivalent); if none
/// exists, three forces are parallel and force-direction closure fails (Cor 2.1).
///
/// This is exact for four forces: with rank 3 the zero combinations form a line, and a strictly
/// positive one exists iff both pair resultants lie on the line `P₁₂P₃₄` with opposite senses.
pub fn four_force_closure(w: &[Wrench2; 4]) -> bool {
    let v: [Vector3<f64>; 4] = w.map(|w| w.to_vector());
    let triples = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
    let independent = triples.iter().any(|t| {
        Matrix3::from_columns(&[v[t[0]], v[t[1]], v[t[2]]])
            .determinant()
            .abs()
            > 1e-14 * v[t[0]].norm() * v[t[1]].norm() * v[t[2]].norm()
    });
    if !independent {
        return false;
    }
    let pairings = [[0, 1, 2, 3], [0, 2, 1, 3], [0, 3, 1, 2]];
    // The pairing whose pairs are farthest from parallel.
    let best = pairings
        .iter()
        .map(|p| {
            let c1 = cross2(&w[p[0]].force, &w[p[1]].force).abs();
            let c2 = cross2(&w[p[2]].force, &w[p[3]].force).abs();
            (c1.min(c2), p)
        })
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let Some((c, p)) = best else { return false };
    if c == 0.0 {
        return false;
    }
    let (a, b, cc, dd) = (&w[p[0]], &w[p[1]], &w[p[2]], &w[p[3]]);
    let (Some(p12), Some(p34)) = (intersection(a, b), intersection(cc, dd)) else {
        return false;
    };
    let d = p34 - p12;
    (strictly_inside(&d, &a.force, &b.force) && strictly_inside(&-d, &cc.force, &dd.force))
        || (strictly_inside(&-d, &a.force, &b.force) && strictly_inside(&d, &cc.force, &dd.force))
}

/// Cor 2.3: two point contacts with friction at `p` and `q` (outward normals `n_p`, `n_q`,
/// coefficients `mu_p`, `mu_q`) form a force-closure grasp iff the segment PQ, or QP, points
/// strictly into and out of the two friction cones: `∠(d, −n_p) < atan μ_p` and
/// `∠(−d, −n_q) < atan μ_q` for `d = ±(q − p)`.
pub fn two_friction_points(
    p: &Vector2<f64>,
    n_p: &Vector2<f64>,
    mu_p: f64,
    q: &Vector2<f64>,
    n_q: &Vector2<f64>,
    mu_q: f64,
) -> bool {
    let d = q - p;
    if d.norm() == 0.0 {
        return false;
    }
    let ang = |u: &Vector2<f64>, v: &Vector2<f64>| cross2(u, v).abs().atan2(u.dot(v));
    let (fp, fq) = (mu_p.atan(), mu_q.atan());
    (ang(&d, &-n_p) < fp && ang(&-d, &-n_q) < fq) || (ang(&-d, &-n_p) < fp && ang(&d, &-n_q) < fq)
}

/// Thm 2.3 by the thesis' geometry: a planar grasp is force closure iff its generating forces
/// have force-direction closure (Thm 2.1) and torque closure, decided as the existence of a
/// four-tuple of generators satisfying [`four_force_closure`] (Thm 2.2 / Cor 2.2, which
/// "subsumes Thm 2.1" for pure forces).
///
/// For two or fewer contacts with at most four generators this is exact. For more generators,
/// the thesis' claim that some four-tuple always witnesses closure is what this predicate
/// relies on; the tests check it against [`lp`] on random three-contact grasps.
///
/// Cost: `O(n⁴)` four-tuples of the `n` generators, with early exit.
pub fn geometric(contacts: &[PlanarContact]) -> Result<bool, ClosureError> {
    validate(contacts)?;
    let gens: Vec<Wrench2> = contacts.iter().flat_map(|c| c.generators()).collect();
    Ok(geometric_generators(&gens))
}

/// [`geometric`] on a list of generating pure forces (moments about the origin).
pub fn geometric_generators(gens: &[Wrench2]) -> bool {
    let dirs: Vec<Vector2<f64>> = gens.iter().map(|g| g.force).collect();
    if force_direction_closure(&dirs).is_none() {
        return false;
    }
    let n = gens.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                for l in k + 1..n {
                    if four_force_closure(&[gens[i], gens[j], gens[k], gens[l]]) {
                        return true;
                    }
                }
            }
        }
    }
    false
}

/// Cor 2.4 as a checker: given non-negative coefficients `coeffs[i][j]` of the generators
/// ([`PlanarContact::generators`]) of contact `i`, if the resulting forces are in equilibrium
/// (net wrench ≤ `tol·Σα`, moments divided by the contact spread) and every coefficient is
/// strictly positive (forces strictly inside their cones), the grasp is force closure provided
/// the generators have rank 3 (Thm 2.5); the margin returned is that of the given distribution,
/// `min_j α_j mᵢ / Σα` — a lower bound on the [`lp`] margin. `Ok(None)` when the corollary does
/// not apply.
pub fn non_marginal_equilibrium(
    contacts: &[PlanarContact],
    coeffs: &[Vec<f64>],
    tol: f64,
) -> Result<Option<ClosureVerdict<Twist2>>, ClosureError> {
    validate(contacts)?;
    if coeffs.len() != contacts.len() {
        return Err(ClosureError::LengthMismatch {
            field: "coeffs",
            expected: contacts.len(),
            got: coeffs.len(),
        });
    }
    let s = scaling(contacts);
    let mut net = Vector3::zeros();
    let mut gram = Matrix3::zeros();
    let mut total = 0.0;
    let mut min_a = f64::INFINITY;
    for (c, a) in contacts.iter().zip(coeffs) {
        let g = c.generators();
        if a.len() != g.len() {
            return Err(ClosureError::LengthMismatch {
                field: "coeffs[i]",
                expected: g.len(),
                got: a.len(),
            });
        }
        for (w, &x) in g.iter().zip(a) {
            if !x.is_finite() {
                return Err(ClosureError::InvalidArgument {
                    field: "coeffs",
                    value: x,
                    reason: "must be finite",
                });
            }
            let v = scaled(w, &s);
            gram += v * v.transpose();
            net += v * x;
            total += x;
            min_a = min_a.min(x * g.len() as f64);
        }
    }
    if !(total > 0.0) || min_a <= 0.0 || net.norm() > tol * total {
        return Ok(None);
    }
    if let Some(t) = lp::rank_deficiency3(&gram) {
        return Ok(Some(ClosureVerdict::NotClosure {
            certificate: twist2_from_scaled(&t, &s),
        }));
    }
    Ok(Some(ClosureVerdict::ForceClosure {
        margin: min_a / total,
    }))
}
