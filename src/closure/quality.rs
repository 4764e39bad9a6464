//! Grasp quality: the exact-cone margin of [`exact`](super::spatial::exact) and the
//! Ferrari–Canny ε \[Ferrari & Canny 1992\].
//!
//! # Ferrari–Canny ε, as implemented
//! Each contact `i` is replaced by the generators `w_ij` of its `m`-edge **inscribed** pyramid
//! ([`PointContact::linearized`]), each with **unit normal force**, moments about the origin of
//! O divided by the length `L` (pass the object size): `w = (f, m/L)`, all entries in N. Then
//!
//! - **L1** (total normal force ≤ 1): `W₁ = conv({0} ∪ ⋃ᵢ {w_ij})`;
//! - **L∞** (every normal force ≤ 1): `W∞ = ⊕ᵢ conv({0} ∪ {w_ij})` (Minkowski sum);
//!
//! and `ε` is the radius of the largest ball about the origin inside `W`: the smallest
//! distance from the origin to a facet hyperplane, `0` when the grasp is not force closure.
//! Including `0` in each set is what the bounds "≤ 1" mean; for a force-closure grasp it does
//! not change `W₁` (the origin is already interior), and it makes `W∞ ⊇ W₁`. GraspIt! and Dex-Net
//! compute the L1 value with unit normal forces and torques about the centre of mass divided by
//! a length: put O's origin at the centre of mass to compare.
//!
//! Method, in ε's polar form `ε = 1 / max{|v| : v a vertex of W*}`, `W* = {v : h_W(v) ≤ 1}`:
//! - when the grasp has at most three internal-force dimensions (`Σrᵢ − 6 ≤ 3`, `rᵢ` = 3 per
//!   hard finger, 1 per frictionless contact: three hard fingers, two hard fingers and up to
//!   three frictionless contacts, seven to nine frictionless contacts) and no soft finger,
//!   exact vertex enumeration of `W*` through the basic solutions of a `p × Σmᵢ` system
//!   (`closure::polar`; 2,024 3×3 solves for three hard fingers at `m = 8`, no joggle);
//! - otherwise a convex hull (`closure::hull`, beneath–beyond with a 1e-8 relative joggle,
//!   certified and retried with 10× the joggle on failure, up to 1e-5), then the minimum facet
//!   distance. Cost: `O(N·F·6)` for `N = Σmᵢ + 1` points (L1) or `Πᵢ(mᵢ + 1)` points (L∞) and
//!   `F` facets.
//!
//! Both report values within 10 joggles (1e-7 of the points' extent) of zero as 0, and agree
//! to that tolerance on the enumeration's domain (tests). ε is not frame-invariant in general:
//! it depends on the torque reference point (O's origin) and on `L`, by definition.

use super::hull::{JOGGLE, min_facet_distance};
use super::spatial::{self, check_length};
use super::{ClosureError, ClosureVerdict};
use crate::contact::{ContactError, Linearization, PlanarContact, PointContact};
use serde::{Deserialize, Serialize};

/// Which force bound defines the grasp wrench space (Ferrari & Canny 1992).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Norm {
    /// Sum of normal forces ≤ 1: convex hull of the union of the contact wrench sets.
    L1,
    /// Every normal force ≤ 1: Minkowski sum of the contact wrench sets.
    LInf,
}

/// Largest number of points the L∞ Minkowski sum may have before [`ClosureError::TooLarge`].
pub const MAX_HULL_POINTS: usize = 20_000;

/// The exact-cone margin `s*` of the grasp ([module docs of `closure`](super)), `0` when it is
/// not force closure. Dimensionless, frame- and reference-point-invariant.
pub fn exact_margin(contacts: &[PointContact]) -> Result<f64, ClosureError> {
    Ok(spatial::exact(contacts)?.margin().unwrap_or(0.0))
}

fn hull_epsilon<const D: usize>(points: &[[f64; D]]) -> Result<f64, ClosureError> {
    let extent = points
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    // Retry with a larger joggle when the hull fails its certification.
    for k in 0..4 {
        let jog = JOGGLE * 10f64.powi(k);
        if let Some(d) = min_facet_distance(points, jog) {
            // Distances within 10× the joggle of zero are zero (origin on the boundary).
            return Ok(if d > 10.0 * jog * extent { d } else { 0.0 });
        }
    }
    Err(ClosureError::Solver {
        status: clarabel::solver::SolverStatus::NumericalError,
    })
}

fn sets_to_points<const D: usize>(
    sets: &[Vec<[f64; D]>],
    norm: Norm,
) -> Result<Vec<[f64; D]>, ClosureError> {
    match norm {
        Norm::L1 => {
            let mut pts = vec![[0.0; D]];
            for s in sets {
                pts.extend_from_slice(s);
            }
            Ok(pts)
        }
        Norm::LInf => {
            let count = sets
                .iter()
                .try_fold(1usize, |a, s| a.checked_mul(s.len() + 1))
                .unwrap_or(usize::MAX);
            if count > MAX_HULL_POINTS {
                return Err(ClosureError::TooLarge {
                    points: count,
                    limit: MAX_HULL_POINTS,
                });
            }
            let mut pts = vec![[0.0; D]];
            for s in sets {
                let mut next = Vec::with_capacity(pts.len() * (s.len() + 1));
                for p in &pts {
                    next.push(*p);
                    for w in s {
                        next.push(std::array::from_fn(|k| p[k] + w[k]));
                    }
                }
                pts = next;
            }
            Ok(pts)
        }
    }
}

/// The largest coordinate magnitude of the points of `W` (those `sets_to_points` would build).
fn extent<const D: usize>(sets: &[Vec<[f64; D]>], norm: Norm) -> f64 {
    (0..D)
        .map(|k| {
            let (lo, hi) = sets.iter().fold((0.0f64, 0.0f64), |(lo, hi), s| {
                let smin = s.iter().fold(0.0f64, |m, w| m.min(w[k]));
                let smax = s.iter().fold(0.0f64, |m, w| m.max(w[k]));
                match norm {
                    Norm::L1 => (lo.min(smin), hi.max(smax)),
                    Norm::LInf => (lo + smin, hi + smax),
                }
            });
            hi.max(-lo)
        })
        .fold(0.0, f64::max)
}

/// Ferrari–Canny ε of a spatial grasp (module docs for the exact definition): contacts in O,
/// torques about O's origin divided by `length` (m), `m`-edge inscribed pyramids.
///
/// ```
/// use graspbench::closure::quality::{ferrari_canny, Norm};
/// use graspbench::contact::{ContactModel, PointContact};
/// use nalgebra::{Point3, Vector3};
/// let contacts: Vec<_> = (0..3).map(|k| {
///     let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
///     let n = Vector3::new(a.cos(), a.sin(), 0.0);
///     PointContact::new(Point3::from(n * 0.05), n, ContactModel::HardFinger { mu: 0.5 }).unwrap()
/// }).collect();
/// let e1 = ferrari_canny(&contacts, 8, 0.1, Norm::L1).unwrap();
/// let einf = ferrari_canny(&contacts, 8, 0.1, Norm::LInf).unwrap();
/// assert!(e1 > 0.0 && einf >= e1);
/// ```
pub fn ferrari_canny(
    contacts: &[PointContact],
    m: usize,
    length: f64,
    norm: Norm,
) -> Result<f64, ClosureError> {
    spatial::validate(contacts)?;
    check_length(length)?;
    let mut sets = Vec::with_capacity(contacts.len());
    for (index, c) in contacts.iter().enumerate() {
        let ws = c
            .linearized(m, Linearization::Inscribed)
            .map_err(|source| match source {
                ContactError::TooFewEdges { m } => ClosureError::InvalidArgument {
                    field: "m",
                    value: m as f64,
                    reason: "a friction-cone linearization needs at least 3 edges",
                },
                source => ClosureError::InvalidContact { index, source },
            })?;
        sets.push(
            ws.iter()
                .map(|w| {
                    let v = w.to_vector();
                    std::array::from_fn(|k| if k < 3 { v[k] } else { v[k] / length })
                })
                .collect::<Vec<[f64; 6]>>(),
        );
    }
    if let Ok(r) = super::polar::max_polar_norm_sq(contacts, &sets, length, norm) {
        match r {
            None => return Ok(0.0),
            Some(v2) if v2 > 0.0 && v2.is_finite() => {
                // The hull's rule: distances within 10 joggles of the extent are zero.
                let e = 1.0 / v2.sqrt();
                return Ok(if e > 10.0 * JOGGLE * extent(&sets, norm) {
                    e
                } else {
                    0.0
                });
            }
            Some(_) => {}
        }
    }
    hull_epsilon(&sets_to_points(&sets, norm)?)
}

/// Ferrari–Canny ε of a planar grasp: the same construction in the 3-D planar wrench space
/// `(f_x, f_y, m_z/L)`, with the generators of [`PlanarContact::generators`] (unit forces —
/// for a frictionless contact that is the unit normal force), moments about the origin.
pub fn ferrari_canny_planar(
    contacts: &[PlanarContact],
    length: f64,
    norm: Norm,
) -> Result<f64, ClosureError> {
    // Validation through the LP's checks (cheap): reuse the planar validator via `lp`.
    if contacts.is_empty() {
        return Err(ClosureError::EmptyContacts);
    }
    check_length(length)?;
    super::planar::validate(contacts)?;
    let sets: Vec<Vec<[f64; 3]>> = contacts
        .iter()
        .map(|c| {
            c.generators()
                .iter()
                .map(|w| [w.force.x, w.force.y, w.moment / length])
                .collect()
        })
        .collect();
    hull_epsilon(&sets_to_points(&sets, norm)?)
}

/// The verdict of the exact test and ε (L1) in one call, for reports.
pub fn summary(
    contacts: &[PointContact],
    m: usize,
    length: f64,
) -> Result<(ClosureVerdict, f64), ClosureError> {
    Ok((
        spatial::exact(contacts)?,
        ferrari_canny(contacts, m, length, Norm::L1)?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::hull::tests::{brute_force, with_retry};
    use crate::contact::{ContactModel, PlanarModel};
    use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector2, Vector3};
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_1_SQRT_2, PI};

    fn square(mu: f64) -> Vec<PlanarContact> {
        (0..4)
            .map(|k| {
                let n = Vector2::new((k as f64 * PI / 2.0).cos(), (k as f64 * PI / 2.0).sin());
                PlanarContact::point(n, n, PlanarModel::Friction { mu }).unwrap()
            })
            .collect()
    }

    fn face_centres(half: f64, model: ContactModel) -> Vec<PointContact> {
        (0..6)
            .map(|i| {
                let mut n = Vector3::zeros();
                n[i / 2] = if i % 2 == 0 { 1.0 } else { -1.0 };
                PointContact::new(Point3::from(n * half), n, model).unwrap()
            })
            .collect()
    }

    #[test]
    fn planar_square_closed_form() {
        // μ = 1 at the four face centres of [−1, 1]²: the eight generators (unit forces, moments
        // /L) are the vertices of the cube [−1, 1]³/√2 (L = 1), or of [−1,1]²×[−½,½]/√2 (L = 2).
        let e = ferrari_canny_planar(&square(1.0), 1.0, Norm::L1).unwrap();
        assert!((e - FRAC_1_SQRT_2).abs() < 1e-6, "ε = {e}, expected 1/√2");
        let e = ferrari_canny_planar(&square(1.0), 2.0, Norm::L1).unwrap();
        assert!(
            (e - 0.5 * FRAC_1_SQRT_2).abs() < 1e-6,
            "ε = {e}, expected 1/(2√2)"
        );
        // L∞ against brute-force facet enumeration of the 3⁴ Minkowski-sum points.
        let sets: Vec<Vec<[f64; 3]>> = square(0.6)
            .iter()
            .map(|c| {
                c.generators()
                    .iter()
                    .map(|w| [w.force.x, w.force.y, w.moment])
                    .collect()
            })
            .collect();
        let pts = sets_to_points(&sets, Norm::LInf).unwrap();
        assert_eq!(pts.len(), 81);
        let e_inf = ferrari_canny_planar(&square(0.6), 1.0, Norm::LInf).unwrap();
        let bf = brute_force(&pts);
        assert!(
            (e_inf - bf).abs() < 1e-6,
            "L∞ hull {e_inf} vs brute force {bf}"
        );
        let e1 = ferrari_canny_planar(&square(0.6), 1.0, Norm::L1).unwrap();
        assert!(e_inf >= e1 - 1e-12, "L∞ {e_inf} < L1 {e1}");
        // Frictionless: no torque from face-centre normals through the centre.
        assert_eq!(
            ferrari_canny_planar(&square(0.0), 1.0, Norm::L1).unwrap(),
            0.0
        );
    }

    #[test]
    fn cube_with_six_face_centre_contacts() {
        // Frictionless: all lines pass through the centre, no torque: ε = 0.
        let g = face_centres(0.5, ContactModel::Frictionless);
        assert_eq!(ferrari_canny(&g, 4, 0.5, Norm::L1).unwrap(), 0.0);
        // Hard fingers, μ = 1, m = 4: against brute-force facet enumeration of the 25 points.
        let g = face_centres(0.5, ContactModel::HardFinger { mu: 1.0 });
        let e = ferrari_canny(&g, 4, 0.5, Norm::L1).unwrap();
        let mut pts = vec![[0.0; 6]];
        for c in &g {
            for w in c.linearized(4, Linearization::Inscribed).unwrap() {
                let v = w.to_vector();
                pts.push(std::array::from_fn(
                    |k| if k < 3 { v[k] } else { v[k] / 0.5 },
                ));
            }
        }
        let bf = brute_force(&pts);
        assert!(
            e > 0.1 && (e - bf).abs() < 1e-6,
            "hull {e} vs brute force {bf}"
        );
    }

    #[test]
    fn seven_frictionless_contacts_epsilon_matches_brute_force() {
        let f = ContactModel::Frictionless;
        let spec = [
            ([1.0, 0.5, 0.5], [1.0, 0.0, 0.0]),
            ([-1.0, 0.3, 0.2], [-1.0, 0.0, 0.0]),
            ([0.2, 1.0, 0.5], [0.0, 1.0, 0.0]),
            ([0.2, -1.0, 0.0], [0.0, -1.0, 0.0]),
            ([0.1, 0.0, 1.0], [0.0, 0.0, 1.0]),
            ([0.5, -0.5, -1.0], [0.0, 0.0, -1.0]),
            ([1.0, 0.1, -0.5], [1.0, 0.0, 0.0]),
        ];
        let g: Vec<_> = spec
            .iter()
            .map(|(p, n)| PointContact::new(Point3::from(*p), Vector3::from(*n), f).unwrap())
            .collect();
        let e = ferrari_canny(&g, 4, 2.0, Norm::L1).unwrap();
        let mut pts = vec![[0.0; 6]];
        for c in &g {
            let v = c.linearized(4, Linearization::Inscribed).unwrap()[0].to_vector();
            pts.push(std::array::from_fn(
                |k| if k < 3 { v[k] } else { v[k] / 2.0 },
            ));
        }
        let bf = brute_force(&pts);
        assert!(
            e > 0.0 && (e - bf).abs() < 1e-6,
            "hull {e} vs brute force {bf}"
        );
        // Removing a contact leaves six wrenches: no interior, ε = 0.
        assert_eq!(ferrari_canny(&g[1..], 4, 2.0, Norm::L1).unwrap(), 0.0);
    }

    fn grasp() -> impl Strategy<Value = Vec<PointContact>> {
        proptest::collection::vec(
            (
                proptest::array::uniform3(-1.0..1.0f64),
                proptest::array::uniform3(-0.4..0.4f64),
                0.2..1.0f64,
            ),
            3..4,
        )
        .prop_map(|v| {
            v.into_iter()
                .map(|(p, tilt, mu)| {
                    let p = Vector3::from(p);
                    let p = if p.norm() < 1e-3 {
                        Vector3::x()
                    } else {
                        p.normalize()
                    };
                    let n = (p + Vector3::from(tilt)).normalize();
                    PointContact::new(Point3::from(p * 0.05), n, ContactModel::HardFinger { mu })
                        .unwrap()
                })
                .collect()
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(40))]
        /// ε > 0 iff the inscribed linearized LP says FC (same wrench sets), away from the
        /// boundary; L∞ ≥ L1; ε is below the support function in every sampled direction.
        #[test]
        fn epsilon_agrees_with_the_linearized_verdict(g in grasp(), dirs in proptest::collection::vec(proptest::array::uniform6(-1.0..1.0f64), 20)) {
            let m = 6;
            let l = 0.1;
            let e1 = ferrari_canny(&g, m, l, Norm::L1).unwrap();
            let v = spatial::linearized(&g, m, Linearization::Inscribed).unwrap();
            if let Some(s) = v.margin() {
                prop_assert!(s < 1e-4 || e1 > 0.0, "LP margin {s} but ε = {e1}");
            }
            if e1 > 1e-6 {
                prop_assert!(v.is_closure(), "ε = {e1} but LP {v:?}");
            }
            // L∞ with m = 4 keeps the Minkowski sum at 5³ = 125 points.
            let m_inf = 4;
            let e1_4 = ferrari_canny(&g, m_inf, l, Norm::L1).unwrap();
            let einf = ferrari_canny(&g, m_inf, l, Norm::LInf).unwrap();
            prop_assert!(einf >= e1_4 - 1e-9, "L∞ {einf} < L1 {e1_4}");
            // Ball inside the polytope ⇒ ε ≤ h(u) = max_j u·w_j for every unit u (and for L∞,
            // h(u) = Σᵢ max(0, max_j u·w_ij)).
            let lin = |m| -> Vec<Vec<[f64; 6]>> { g.iter().map(|c| c.linearized(m, Linearization::Inscribed).unwrap().iter().map(|w| {
                let v = w.to_vector();
                std::array::from_fn(|k| if k < 3 { v[k] } else { v[k] / l })
            }).collect()).collect() };
            let (sets, sets4) = (lin(m), lin(m_inf));
            for u in &dirs {
                let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
                if n < 1e-3 { continue; }
                let dot = |w: &[f64; 6]| w.iter().zip(u).map(|(a, b)| a * b).sum::<f64>() / n;
                let h1 = sets.iter().flatten().map(dot).fold(0.0, f64::max);
                let hinf: f64 = sets4.iter().map(|s| s.iter().map(dot).fold(0.0, f64::max)).sum();
                prop_assert!(e1 <= h1 + 1e-7, "ε₁ {e1} > h₁(u) {h1}");
                prop_assert!(einf <= hinf + 1e-7, "ε∞ {einf} > h∞(u) {hinf}");
            }
        }

        /// The hull's ε on real grasp wrench sets — degenerate by construction (each hard
        /// finger's generators are coplanar) and here also near-degenerate (contacts squeezed
        /// towards a line or a point, nearly tangent normals) — equals brute-force facet
        /// enumeration of the unjoggled points to within ten joggles.
        #[test]
        fn epsilon_matches_brute_force_on_grasp_wrench_sets(g in grasp(), m in 4usize..7, l in 0.03..0.3f64,
                                                            squeeze in prop_oneof![Just(1.0), 1e-3..1.0f64, 1e-7..1e-3f64],
                                                            axis in 0usize..3) {
            // Squeeze one coordinate of the contact points: towards a plane through O.
            let g: Vec<PointContact> = g.iter().map(|c| {
                let mut p = c.p;
                p[axis] *= squeeze;
                PointContact { p, ..*c }
            }).collect();
            let e = ferrari_canny(&g, m, l, Norm::L1).unwrap();
            let mut pts = vec![[0.0; 6]];
            for c in &g {
                for w in c.linearized(m, Linearization::Inscribed).unwrap() {
                    let v = w.to_vector();
                    pts.push(std::array::from_fn(|k| if k < 3 { v[k] } else { v[k] / l }));
                }
            }
            let bf = brute_force(&pts).max(0.0);
            let extent = pts.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
            let (d, jog) = with_retry(&pts);
            prop_assert!((d.max(0.0) - bf).abs() <= 10.0 * jog * extent,
                "hull {d} vs brute force {bf} (joggle {jog:e}, m = {m}, L = {l}, squeeze {squeeze})");
            // ε (the polar enumeration for three fingers, the hull for four) is the exact
            // value to within the hull's tolerance.
            prop_assert!((e - bf).abs() <= 10.0 * jog * extent,
                "ε {e} vs brute force {bf} (hull {d}, joggle {jog:e})");
        }

        /// For frictionless contacts (no pyramid orientation involved) ε is invariant under a
        /// rotation of the grasp about O's origin and under a common scaling of lengths and L.
        #[test]
        fn epsilon_is_rotation_and_scale_invariant(p in proptest::collection::vec((proptest::array::uniform3(-1.0..1.0f64), proptest::array::uniform3(-1.0..1.0f64)), 7..9),
                                                   r in proptest::array::uniform3(-2.0..2.0f64), k in 0.1..10.0f64) {
            let f = ContactModel::Frictionless;
            let g: Vec<_> = p.iter().filter_map(|(p, n)| {
                let n = Vector3::from(*n);
                (n.norm() > 0.1).then(|| PointContact::new(Point3::from(*p), n.normalize(), f).unwrap())
            }).collect();
            prop_assume!(g.len() >= 7);
            let x = Isometry3::from_parts(Default::default(), UnitQuaternion::new(Vector3::from(r)));
            let rot: Vec<_> = g.iter().map(|c| PointContact::new(x * c.p, x.rotation * c.n.into_inner(), f).unwrap()).collect();
            let sc: Vec<_> = g.iter().map(|c| PointContact::new(Point3::from(c.p.coords * k), c.n.into_inner(), f).unwrap()).collect();
            let e0 = ferrari_canny(&g, 4, 1.0, Norm::L1).unwrap();
            let e1 = ferrari_canny(&rot, 4, 1.0, Norm::L1).unwrap();
            let e2 = ferrari_canny(&sc, 4, k, Norm::L1).unwrap();
            prop_assert!((e0 - e1).abs() < 1e-6 && (e0 - e2).abs() < 1e-6, "ε {e0} rotated {e1} scaled {e2}");
        }
    }

    /// The scaled generator sets of `ferrari_canny` (same construction).
    fn scaled_sets(g: &[PointContact], m: usize, l: f64) -> Vec<Vec<[f64; 6]>> {
        g.iter()
            .map(|c| {
                c.linearized(m, Linearization::Inscribed)
                    .unwrap()
                    .iter()
                    .map(|w| {
                        let v = w.to_vector();
                        std::array::from_fn(|k| if k < 3 { v[k] } else { v[k] / l })
                    })
                    .collect()
            })
            .collect()
    }

    /// A contact set mixing hard fingers (μ possibly tiny or zero) and frictionless contacts,
    /// with `p = Σrᵢ − 6 ≤ 3` internal-force dimensions: the polar enumeration's domain. Half
    /// of the contacts are placed to make force closure likely (hard fingers near a great
    /// circle with near-radial normals and μ ≥ 0.3; frictionless contacts on the faces of a
    /// box), the rest anywhere.
    fn polar_grasp() -> impl Strategy<Value = Vec<PointContact>> {
        let free = (
            proptest::array::uniform3(-1.0..1.0f64),
            proptest::array::uniform3(-0.6..0.6f64),
        )
            .prop_map(|(p, tilt)| {
                let p = Vector3::from(p);
                let p = if p.norm() < 1e-3 {
                    Vector3::x()
                } else {
                    p.normalize()
                };
                (p, (p + Vector3::from(tilt)).normalize())
            });
        let ring = (
            0.0..2.0 * PI,
            -0.3..0.3f64,
            proptest::array::uniform3(-0.2..0.2f64),
        )
            .prop_map(|(a, z, tilt)| {
                let p = Vector3::new(a.cos(), a.sin(), z).normalize();
                (p, (p + Vector3::from(tilt)).normalize())
            });
        let boxed = (0usize..6, -0.9..0.9f64, -0.9..0.9f64).prop_map(|(f, u, v)| {
            let mut n = Vector3::zeros();
            n[f / 2] = if f % 2 == 0 { 1.0 } else { -1.0 };
            let mut p = n;
            p[(f / 2 + 1) % 3] = u;
            p[(f / 2 + 2) % 3] = v;
            (p, n)
        });
        let hard = prop_oneof![
            1 => (free.clone(), prop_oneof![Just(0.0), 1e-4..0.05f64, 0.05..1.5f64]),
            2 => (ring, 0.3..1.5f64),
        ]
        .prop_map(|((p, n), mu)| (p, n, ContactModel::HardFinger { mu }));
        let frictionless =
            prop_oneof![free, boxed].prop_map(|(p, n)| (p, n, ContactModel::Frictionless));
        prop_oneof![
            2 => proptest::collection::vec(hard.clone(), 3),
            1 => (
                proptest::collection::vec(hard, 2),
                proptest::collection::vec(frictionless.clone(), 1..4)
            )
                .prop_map(|(mut a, b)| {
                    a.extend(b);
                    a
                }),
            1 => proptest::collection::vec(frictionless, 7..10),
        ]
        .prop_map(|v| {
            v.into_iter()
                .map(|(p, n, model)| PointContact::new(Point3::from(p * 0.05), n, model).unwrap())
                .collect()
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]
        /// The polar vertex enumeration agrees with the joggled hull (and with brute-force
        /// facet enumeration) on its whole domain: ε to within the hull's tolerance, and the
        /// same zero / non-zero answer away from it.
        #[test]
        fn polar_enumeration_matches_the_hull(g in polar_grasp(), m in 3usize..11, l in 0.02..0.5f64,
                                              squeeze in prop_oneof![3 => Just(1.0), 1 => 1e-6..1.0f64], axis in 0usize..3) {
            let g: Vec<PointContact> = g.iter().map(|c| {
                let mut p = c.p;
                p[axis] *= squeeze;
                PointContact { p, ..*c }
            }).collect();
            let sets = scaled_sets(&g, m, l);
            prop_assert!(super::super::polar::max_polar_norm_sq(&g, &sets, l, Norm::L1).is_ok(), "the fast path applies");
            let e = ferrari_canny(&g, m, l, Norm::L1).unwrap();
            let pts = sets_to_points(&sets, Norm::L1).unwrap();
            let extent = pts.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
            let (d, jog) = with_retry(&pts);
            prop_assert!((e - d.max(0.0)).abs() <= 10.0 * jog * extent,
                "polar ε {e} vs hull {d} (joggle {jog:e}, m = {m}, L = {l})");
            if pts.len() <= 22 {
                // (No facet at all: the points span less than R⁶.)
                let bf = brute_force(&pts);
                let bf = if bf.is_finite() { bf.max(0.0) } else { 0.0 };
                prop_assert!((e - bf).abs() <= 1e-7 * extent, "polar ε {e} vs brute force {bf}");
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(150))]
        /// The same for L∞, against the hull of the Minkowski sum (small m keeps it ≤ 256
        /// points), and ε∞ ≥ ε₁.
        #[test]
        fn polar_enumeration_matches_the_hull_linf(g in polar_grasp(), m in 3usize..5, l in 0.02..0.5f64) {
            let sets = scaled_sets(&g, m, l);
            let pts = sets_to_points(&sets, Norm::LInf).unwrap();
            prop_assume!(pts.len() <= 256);
            prop_assert!(super::super::polar::max_polar_norm_sq(&g, &sets, l, Norm::LInf).is_ok(), "the fast path applies");
            let e = ferrari_canny(&g, m, l, Norm::LInf).unwrap();
            let extent = pts.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
            let (d, jog) = with_retry(&pts);
            prop_assert!((e - d.max(0.0)).abs() <= 10.0 * jog * extent,
                "polar ε∞ {e} vs hull {d} (joggle {jog:e}, m = {m}, L = {l})");
            let e1 = ferrari_canny(&g, m, l, Norm::L1).unwrap();
            prop_assert!(e >= e1 - 1e-12, "ε∞ {e} < ε₁ {e1}");
        }
    }

    #[test]
    fn polar_enumeration_on_symmetric_and_degenerate_grasps() {
        // Exactly symmetric: three fingers at 120° on the equator (many degenerate bases), the
        // Fig. 2.17 ball, and μ = 0 hard fingers (frictionless blocks).
        let ring = |mu: f64, z: f64| -> Vec<PointContact> {
            (0..3)
                .map(|k| {
                    let a = 2.0 * PI * k as f64 / 3.0;
                    let n = Vector3::new(a.cos(), a.sin(), z).normalize();
                    PointContact::new(Point3::from(n * 0.04), n, ContactModel::HardFinger { mu })
                        .unwrap()
                })
                .collect()
        };
        for (g, m) in [
            (ring(0.5, 0.0), 8),
            (ring(0.5, 0.0), 4),
            (ring(0.2, 0.0), 6),
            (ring(1.0, 0.3), 8),
            (ring(0.0, 0.0), 8),
            (ring(0.05, 0.0), 3),
            (ring(0.7, 0.2), 24),
        ] {
            let sets = scaled_sets(&g, m, 0.08);
            assert!(super::super::polar::max_polar_norm_sq(&g, &sets, 0.08, Norm::L1).is_ok());
            let e = ferrari_canny(&g, m, 0.08, Norm::L1).unwrap();
            let pts = sets_to_points(&sets, Norm::L1).unwrap();
            let h = hull_epsilon(&pts).unwrap();
            assert!((e - h).abs() < 1e-6, "m = {m}: polar {e} vs hull {h}");
            if m <= 4 {
                let e = ferrari_canny(&g, m, 0.08, Norm::LInf).unwrap();
                let h = hull_epsilon(&sets_to_points(&sets, Norm::LInf).unwrap()).unwrap();
                assert!((e - h).abs() < 1e-6, "m = {m}: polar ε∞ {e} vs hull {h}");
            }
        }
        // Soft fingers are outside the enumeration's domain: the hull answers.
        let soft: Vec<_> = ring(0.5, 0.0)
            .into_iter()
            .map(|c| PointContact {
                model: ContactModel::SoftFinger {
                    mu: 0.5,
                    mu_t: 0.01,
                },
                ..c
            })
            .collect();
        let sets = scaled_sets(&soft, 4, 0.08);
        assert!(super::super::polar::max_polar_norm_sq(&soft, &sets, 0.08, Norm::L1).is_err());
        assert!(ferrari_canny(&soft, 4, 0.08, Norm::L1).unwrap() > 0.0);
    }

    #[test]
    fn bad_input_is_an_error_naming_the_field() {
        let g = face_centres(0.5, ContactModel::HardFinger { mu: 0.5 });
        assert!(matches!(
            ferrari_canny(&g, 4, 0.0, Norm::L1),
            Err(ClosureError::InvalidArgument {
                field: "length",
                ..
            })
        ));
        assert!(matches!(
            ferrari_canny(&g, 4, f64::NAN, Norm::L1),
            Err(ClosureError::InvalidArgument {
                field: "length",
                ..
            })
        ));
        assert!(matches!(
            ferrari_canny(&g, 2, 1.0, Norm::L1),
            Err(ClosureError::InvalidArgument { field: "m", .. })
        ));
        assert!(matches!(
            ferrari_canny(&g, 8, 1.0, Norm::LInf),
            Err(ClosureError::TooLarge {
                points: 531_441,
                ..
            })
        ));
        assert_eq!(
            ferrari_canny(&[], 8, 1.0, Norm::L1),
            Err(ClosureError::EmptyContacts)
        );
        assert_eq!(
            ferrari_canny_planar(&[], 1.0, Norm::L1),
            Err(ClosureError::EmptyContacts)
        );
        assert_eq!(exact_margin(&g).map(|m| m > 0.0), Ok(true));
    }
}
