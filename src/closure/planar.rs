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
/// **Caveat (found by the tests):** the "only if" of Thm 2.1 fails for two antiparallel pairs
/// `{±u, ±v}` — e.g. four frictionless contacts on the four sides of a rectangle — which
/// positively span the plane although no three of them do (a minimal positive basis of R² has
/// 3 *or 4* elements, Steinitz). [`spans_all_directions`] is the exact test.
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

/// Exact force-direction closure: the directions positively span the plane iff the largest
/// angular gap between consecutive directions (sorted by angle) is strictly less than π —
/// Thm 2.1 corrected to include the four-element positive bases `{±u, ±v}` (see
/// [`force_direction_closure`]). Zero vectors are ignored. Cost: `O(n log n)`.
pub fn spans_all_directions(forces: &[Vector2<f64>]) -> bool {
    let mut angles: Vec<f64> = forces
        .iter()
        .filter(|f| f.x != 0.0 || f.y != 0.0)
        .map(|f| f.y.atan2(f.x))
        .collect();
    if angles.len() < 3 {
        return false;
    }
    angles.sort_by(f64::total_cmp);
    let wrap = angles[0] + 2.0 * std::f64::consts::PI - angles[angles.len() - 1];
    let gap = angles.windows(2).map(|w| w[1] - w[0]).fold(wrap, f64::max);
    gap < std::f64::consts::PI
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
/// have force-direction closure ([`spans_all_directions`], Thm 2.1 corrected) and torque
/// closure, decided as the existence of a four-tuple of generators satisfying
/// [`four_force_closure`] (Thm 2.2 / Cor 2.2, which "subsumes Thm 2.1" for pure forces).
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
    if !spans_all_directions(&dirs) {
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
    if total.is_nan() || total <= 0.0 || min_a <= 0.0 || net.norm() > tol * total {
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn dir(a: f64) -> Vector2<f64> {
        Vector2::new(a.cos(), a.sin())
    }

    fn point(p: (f64, f64), angle: f64, mu: f64) -> PlanarContact {
        let model = if mu > 0.0 {
            PlanarModel::Friction { mu }
        } else {
            PlanarModel::Frictionless
        };
        PlanarContact::point(Vector2::new(p.0, p.1), dir(angle), model).expect("valid contact")
    }

    /// Every generator does non-negative work against the certificate, to the accuracy a
    /// "not closure" verdict has: its margin may be up to MARGIN_TOL, and near rank loss the
    /// dual (the certificate) is that much less accurate, so the work may be down to
    /// `−10·MARGIN_TOL` per unit certificate.
    fn assert_certificate(contacts: &[PlanarContact], t: &Twist2) {
        let size = t.translation.norm() + t.rotation.abs() * scaling(contacts).length;
        assert!(size > 1e-12, "zero certificate {t:?}");
        for (i, c) in contacts.iter().enumerate() {
            for g in c.generators() {
                let w = g.virtual_work(t);
                assert!(
                    w >= -10.0 * crate::closure::MARGIN_TOL * size,
                    "contact {i}: work {w:e} against certificate {t:?}"
                );
            }
        }
    }

    /// Outcome of one agreement check: compared (true) or inside the tolerance band (false).
    fn agree(contacts: &[PlanarContact]) -> Result<bool, TestCaseError> {
        let (v, margin, ratio) = lp_with(contacts, &scaling(contacts)).unwrap();
        if let ClosureVerdict::NotClosure { certificate } = &v {
            assert_certificate(contacts, certificate);
        }
        let geo = geometric(contacts).unwrap();
        // Tolerance band: margin within 1e-6 of zero, or the generators within 1e-4 (in
        // singular-value ratio) of losing rank.
        let ambiguous =
            ratio < 1e-8 || (margin.is_finite() && margin.abs() < 1e-6) || margin.is_nan();
        if ambiguous {
            return Ok(false);
        }
        prop_assert_eq!(
            geo,
            v.is_closure(),
            "geometric {} vs LP {:?} (margin {}, rank ratio {:e}) for {:?}",
            geo,
            v,
            margin,
            ratio,
            contacts
        );
        Ok(true)
    }

    fn mu_strategy() -> impl Strategy<Value = f64> {
        prop_oneof![Just(0.0), 0.0..1.5f64]
    }

    /// A coordinate pair in [−1, 1]²; a third of the time nearly on the x-axis (points nearly
    /// collinear across contacts).
    fn xy() -> impl Strategy<Value = (f64, f64)> {
        prop_oneof![
            2 => (-1.0..1.0f64, -1.0..1.0f64),
            1 => (-1.0..1.0f64, -1e-5..1e-5f64),
        ]
    }

    /// A normal angle: uniform, or within 1e-4 of a multiple of π/2 (nearly parallel normals).
    fn angle() -> impl Strategy<Value = f64> {
        prop_oneof![
            2 => 0.0..2.0 * PI,
            1 => (0..4, -1e-4..1e-4f64).prop_map(|(k, e)| k as f64 * PI / 2.0 + e),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2500))]

        /// Cor 2.3 vs Thm 2.3 geometry vs LP: two point contacts with friction.
        #[test]
        fn two_friction_points_agree(p in xy(), q in xy(), a in angle(), b in angle(),
                                     mu_p in 0.01..1.5f64, mu_q in 0.01..1.5f64) {
            let g = [point(p, a, mu_p), point(q, b, mu_q)];
            let p = Vector2::new(p.0, p.1);
            let q = Vector2::new(q.0, q.1);
            // Cor 2.3 is the same statement as the four-tuple test: compare away from the boundary.
            let d = q - p;
            let gap = |u: &Vector2<f64>, n: f64, mu: f64| {
                let n = dir(n);
                (cross2(u, &-n).abs().atan2(u.dot(&-n)) - mu.atan()).abs()
            };
            let band = [gap(&d, a, mu_p), gap(&-d, b, mu_q), gap(&-d, a, mu_p), gap(&d, b, mu_q)]
                .into_iter().fold(f64::INFINITY, f64::min);
            if band > 1e-9 && d.norm() > 1e-9 {
                let cor = two_friction_points(&p, &dir(a), mu_p, &q, &dir(b), mu_q);
                prop_assert_eq!(cor, geometric(&g).unwrap(), "Cor 2.3 vs four-tuple geometry");
            }
            agree(&g)?;
        }

        /// Four frictionless point contacts (Thm 2.2 / Cor 2.2 exactly).
        #[test]
        fn four_frictionless_points_agree(p in proptest::array::uniform4(xy()), a in proptest::array::uniform4(angle())) {
            let g: Vec<_> = (0..4).map(|i| point(p[i], a[i], 0.0)).collect();
            agree(&g)?;
        }

        /// One friction point and either two frictionless points or a frictionless edge.
        #[test]
        fn mixed_contacts_agree(p in proptest::array::uniform3(xy()), a in proptest::array::uniform3(angle()),
                                mu in 0.01..1.5f64, edge in any::<bool>(), len in 0.01..1.0f64) {
            let mut g = vec![point(p[0], a[0], mu)];
            if edge {
                let n = dir(a[1]);
                let t = Vector2::new(-n.y, n.x) * len;
                let c = Vector2::new(p[1].0, p[1].1);
                g.push(PlanarContact::edge(c - t, c + t, n, PlanarModel::Frictionless).unwrap());
            } else {
                g.push(point(p[1], a[1], 0.0));
                g.push(point(p[2], a[2], 0.0));
            }
            agree(&g)?;
        }

        /// Three friction contacts (six generators): the thesis' claim that a four-tuple always
        /// witnesses closure (Thm 2.2 "iff"), against the LP.
        #[test]
        fn three_friction_points_agree(p in proptest::array::uniform3(xy()), a in proptest::array::uniform3(angle()),
                                       mu in proptest::array::uniform3(mu_strategy())) {
            let g: Vec<_> = (0..3).map(|i| point(p[i], a[i], mu[i])).collect();
            agree(&g)?;
        }

        /// Thm 2.1 / Cor 2.1 triple search vs the equivalent angular-gap test (directions
        /// positively span the plane iff no gap between consecutive directions is ≥ π).
        #[test]
        fn force_direction_closure_matches_the_angular_gap(angles in proptest::collection::vec(0.0..2.0 * PI, 1..8)) {
            let mut s = angles.clone();
            s.sort_by(f64::total_cmp);
            let mut gap: f64 = s[0] + 2.0 * PI - s[s.len() - 1];
            for w in s.windows(2) { gap = gap.max(w[1] - w[0]); }
            prop_assume!((gap - PI).abs() > 1e-9);
            let dirs: Vec<_> = angles.iter().map(|&a| dir(a)).collect();
            let t = force_direction_closure(&dirs);
            prop_assert_eq!(spans_all_directions(&dirs), gap < PI, "gap {}", gap);
            prop_assert_eq!(t.is_some(), gap < PI, "gap {} but triple {:?}", gap, t);
            if let Some([i, j, k]) = t {
                // The witness: strictly positive barycentric coordinates of the origin.
                let m = nalgebra::Matrix3::new(dirs[i].x, dirs[j].x, dirs[k].x, dirs[i].y, dirs[j].y, dirs[k].y, 1.0, 1.0, 1.0);
                let l = m.lu().solve(&Vector3::new(0.0, 0.0, 1.0)).unwrap();
                prop_assert!(l.iter().all(|&x| x > 0.0), "barycentric {l:?}");
            }
        }
    }

    #[test]
    fn enough_random_grasps_were_compared() {
        // Runs after (or alongside) the proptests above in the same binary; the count is only
        // meaningful when they have run, so re-run one batch here to be independent of order.
        let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(2000));
        let n = AtomicUsize::new(0);
        runner
            .run(
                &(
                    proptest::array::uniform4(xy()),
                    proptest::array::uniform4(angle()),
                ),
                |(p, a)| {
                    let g: Vec<_> = (0..4).map(|i| point(p[i], a[i], 0.0)).collect();
                    if agree(&g)? {
                        n.fetch_add(1, Ordering::Relaxed);
                    }
                    Ok(())
                },
            )
            .unwrap();
        let n = n.load(Ordering::Relaxed);
        assert!(
            n > 1000,
            "only {n} of 2000 four-contact grasps were outside the tolerance band"
        );
    }

    #[test]
    fn thm_2_1_misses_two_antiparallel_pairs() {
        // {±x, ±y} positively span the plane, but no three of them do.
        let d = [Vector2::x(), -Vector2::x(), Vector2::y(), -Vector2::y()];
        assert_eq!(force_direction_closure(&d), None);
        assert!(spans_all_directions(&d));
    }

    #[test]
    fn four_frictionless_contacts_on_a_rectangle_can_be_force_closure() {
        // §2.3.3 claims four frictionless contacts need three non-parallel edges. That follows
        // from Thm 2.1's three-tuple, which misses {±u, ±v}: a "pinwheel" on a rectangle is FC.
        // Forces +y at (−0.5, −0.5), −x at (1, 0.4), −y at (0.1, 0.5), +x at (−1, 0.2):
        // the y-pair makes a clockwise couple (−0.6 α), the x-pair a counter-clockwise one
        // (+0.2 β), so α = 1, β = 3 balances — a strictly positive zero combination of four
        // wrenches of rank 3 (Thm 2.5).
        let g = [
            point((-0.5, -0.5), -PI / 2.0, 0.0),
            point((1.0, 0.4), 0.0, 0.0),
            point((0.1, 0.5), PI / 2.0, 0.0),
            point((-1.0, 0.2), PI, 0.0),
        ];
        let w: Vec<Vector3<f64>> = g.iter().map(|c| c.generators()[0].to_vector()).collect();
        let net = w[0] + w[1] * 3.0 + w[2] + w[3] * 3.0;
        assert!(net.norm() < 1e-12, "hand-derived equilibrium: {net:?}");
        assert!(lp(&g).unwrap().is_closure());
        assert!(geometric(&g).unwrap());
        // What does hold on a rectangle: the two couples must have opposite senses. Moving the
        // x-pair so its couple is also clockwise breaks closure.
        let g = [
            g[0].clone(),
            point((1.0, 0.2), 0.0, 0.0),
            g[2].clone(),
            point((-1.0, 0.4), PI, 0.0),
        ];
        let v = lp(&g).unwrap();
        assert!(!v.is_closure(), "{v:?}");
        assert_certificate(&g, v.certificate().unwrap());
        assert!(!geometric(&g).unwrap());
        // Four frictionless contacts with only two force directions (two pairs on parallel
        // edges pushing the same way) never close.
        let mut rng = 7u64;
        let mut r = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..300 {
            let g = [
                point((2.0 * r() - 1.0, -0.5), -PI / 2.0, 0.0),
                point((2.0 * r() - 1.0, -0.5), -PI / 2.0, 0.0),
                point((1.0, r() - 0.5), 0.0, 0.0),
                point((-1.0, r() - 0.5), PI, 0.0),
            ];
            let v = lp(&g).unwrap();
            assert!(!v.is_closure(), "{g:?}: {v:?}");
            assert_certificate(&g, v.certificate().unwrap());
        }
    }

    #[test]
    fn four_frictionless_contacts_on_a_triangle() {
        let mut rng = 11u64;
        let mut r = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        // On a triangle (three edge directions), four contacts can be FC; every FC grasp found
        // uses all three directions.
        let verts = [
            Vector2::new(0.0, 0.0),
            Vector2::new(2.0, 0.0),
            Vector2::new(0.5, 1.5),
        ];
        let on_edge = |e: usize, u: f64| -> (PlanarContact, usize) {
            let (a, b) = (verts[e], verts[(e + 1) % 3]);
            let t = (b - a).normalize();
            let n = Vector2::new(t.y, -t.x); // outward for a counter-clockwise triangle
            let p = a + (b - a) * u;
            (
                PlanarContact::point(p, n, PlanarModel::Frictionless).unwrap(),
                e,
            )
        };
        let mut found = 0;
        for _ in 0..2000 {
            let picks: Vec<_> = (0..4)
                .map(|_| on_edge((r() * 3.0) as usize % 3, 0.05 + 0.9 * r()))
                .collect();
            let g: Vec<_> = picks.iter().map(|x| x.0.clone()).collect();
            let v = lp(&g).unwrap();
            if v.is_closure() {
                found += 1;
                let mut edges: Vec<_> = picks.iter().map(|x| x.1).collect();
                edges.sort();
                edges.dedup();
                assert_eq!(edges.len(), 3, "FC with edges {edges:?}");
                assert!(geometric(&g).unwrap());
            } else {
                assert_certificate(&g, v.certificate().unwrap());
            }
        }
        assert!(found > 0, "no four-contact FC grasp found on the triangle");
    }

    #[test]
    fn cor_2_3_closed_cases() {
        let mu = 0.3;
        // Antipodal squeeze: FC, and the LP margin is 1/2 (each generator 1/4 ≥ s/2).
        let g = [point((-1.0, 0.0), PI, mu), point((1.0, 0.0), 0.0, mu)];
        let v = lp(&g).unwrap();
        assert!((v.margin().unwrap() - 0.5).abs() < 1e-7, "{v:?}");
        // Offset so that the segment makes an angle just above atan μ with the normals: not FC.
        let h = 2.0 * (mu.atan() + 0.01).tan();
        let g = [point((-1.0, 0.0), PI, mu), point((1.0, h), 0.0, mu)];
        assert!(!two_friction_points(
            &Vector2::new(-1.0, 0.0),
            &dir(PI),
            mu,
            &Vector2::new(1.0, h),
            &dir(0.0),
            mu
        ));
        let v = lp(&g).unwrap();
        assert!(!v.is_closure());
        assert_certificate(&g, v.certificate().unwrap());
        // Just below: FC.
        let h = 2.0 * (mu.atan() - 0.01).tan();
        let g = [point((-1.0, 0.0), PI, mu), point((1.0, h), 0.0, mu)];
        assert!(lp(&g).unwrap().is_closure() && geometric(&g).unwrap());
    }

    #[test]
    fn non_marginal_equilibrium_checker() {
        // Cor 2.4: two friction contacts squeezing, each force the sum of its two cone edges.
        let g = [point((-1.0, 0.0), PI, 0.5), point((1.0, 0.0), 0.0, 0.5)];
        let v = non_marginal_equilibrium(&g, &[vec![1.0, 1.0], vec![1.0, 1.0]], 1e-12).unwrap();
        let m = v.expect("applies").margin().expect("FC");
        assert!((m - 0.5).abs() < 1e-12, "{m}");
        let lp_margin = lp(&g).unwrap().margin().unwrap();
        assert!(m <= lp_margin + 1e-9, "{m} > {lp_margin}");
        // A marginal force (one edge coefficient zero) does not satisfy the corollary.
        assert_eq!(
            non_marginal_equilibrium(&g, &[vec![1.0, 0.0], vec![0.0, 1.0]], 1e-12).unwrap(),
            None
        );
        // Frictionless antipodal pair in equilibrium: rank 2, not FC (free rotation).
        let g = [point((-1.0, 0.0), PI, 0.0), point((1.0, 0.0), 0.0, 0.0)];
        let v = non_marginal_equilibrium(&g, &[vec![1.0], vec![1.0]], 1e-12)
            .unwrap()
            .unwrap();
        assert_certificate(&g, v.certificate().unwrap());
    }

    #[test]
    fn bad_input_is_an_error_naming_the_field() {
        assert_eq!(lp(&[]), Err(ClosureError::EmptyContacts));
        let bad = PlanarContact::Point {
            p: Vector2::new(0.0, f64::INFINITY),
            n: Unit::new_normalize(Vector2::x()),
            model: PlanarModel::Frictionless,
        };
        let good = point((0.0, 0.0), 0.0, 0.2);
        assert!(matches!(
            lp(&[good.clone(), bad]),
            Err(ClosureError::InvalidContact {
                index: 1,
                source: ContactError::NonFinite { field: "p" }
            })
        ));
        let bad = PlanarContact::SoftVertex {
            p: Vector2::zeros(),
            normals: [
                Unit::new_normalize(Vector2::x()),
                Unit::new_unchecked(Vector2::new(0.0, 3.0)),
            ],
            mu: 0.1,
        };
        assert!(matches!(
            geometric(&[bad]),
            Err(ClosureError::InvalidContact {
                index: 0,
                source: ContactError::NonUnitNormal { field: "n2", .. }
            })
        ));
        let bad = PlanarContact::Point {
            p: Vector2::zeros(),
            n: Unit::new_normalize(Vector2::x()),
            model: PlanarModel::Friction { mu: f64::NAN },
        };
        assert!(matches!(
            lp(&[bad]),
            Err(ClosureError::InvalidContact {
                index: 0,
                source: ContactError::InvalidFriction { field: "mu", .. }
            })
        ));
        assert!(matches!(
            non_marginal_equilibrium(&[good], &[vec![1.0]], 0.0),
            Err(ClosureError::LengthMismatch {
                field: "coeffs[i]",
                expected: 2,
                got: 1
            })
        ));
    }
}
