//! Three hard fingers (point contacts with friction) on three faces (thesis §2.4.3, Fig. 2.17).

use nalgebra::{Vector2, Vector3};
use std::f64::consts::PI;

use super::lp::maximize_last;
use super::soft_fingers::{
    DiskRegion, PairDisks, chebyshev_center, disks_counter_overlap, pair_disks,
};
use super::{NoRegionReason, Outcome, RegionsError, friction_half_angle};
use crate::geometry::{Face, Polyhedron};

/// The class of a three-hard-finger grasp (thesis §2.4.3, Fig. 2.17): the number of pairs
/// `(i, j)` whose friction cones counter-overlap along the segment joining the contacts, i.e.
/// `Pⱼ − Pᵢ` strictly inside `Cᵢ ∩ −Cⱼ` (cones of half-angle `atan μ` about `−nᵢ`). 0–3; the
/// thesis' four classes are 0, 1, 2, 3 pairs.
pub fn grasp_class(points: &[Vector3<f64>; 3], normals: &[Vector3<f64>; 3], mu: f64) -> u8 {
    let phi = mu.max(0.0).atan();
    let mut class = 0;
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let d = points[j] - points[i];
        if d.norm() > 0.0 && (-normals[i]).angle(&d) < phi && normals[j].angle(&d) < phi {
            class += 1;
        }
    }
    class
}

/// Whether a grasp of the given class (0–3 counter-overlapping pairs) can exist with friction
/// `mu` (thesis §2.4.3): classes 0–2 for any `μ > 0`; the fourth class (3 pairs) only if
/// `μ > tan(π/6)`: the cone at each contact must contain the directions to both other
/// contacts, the largest angle of the contact triangle is ≥ π/3, so `2 atan μ > π/3`.
pub fn hard_finger_class_possible(class: u8, mu: f64) -> bool {
    match class {
        0..=2 => mu > 0.0,
        3 => mu > (PI / 6.0).tan(),
        _ => false,
    }
}

/// Independent regions for three hard fingers (§2.4.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardFingerRegions {
    /// The three faces.
    pub faces: [usize; 3],
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Angular margin, rad.
    pub margin: f64,
    /// Positions (in `faces`) of the counter-overlapping pair the construction is built on.
    pub pair: [usize; 2],
    /// Grasp class guaranteed for every grasp of the regions: the number of pairs of disks whose
    /// cones counter-overlap for all points (1–3).
    pub class: u8,
    /// The three disks, in the order of `faces`.
    pub regions: [DiskRegion; 3],
    /// Common radius, m.
    pub min_radius: f64,
    /// Radius the pair alone would allow (the two-sided-cone optimum), m.
    pub pair_radius: f64,
}

impl HardFingerRegions {
    /// Grasp points: the disk centers (§1.3).
    pub fn grasp_points(&self) -> [Vector3<f64>; 3] {
        self.regions.map(|d| d.p_OC)
    }
}

/// Independent disk regions for three hard fingers on `faces` of `poly`, such that every triple
/// of contacts, one per disk, is force-closure (§2.4.3).
///
/// Construction (classes 1–3 of Fig. 2.17), for each choice of a pair `(i, j)`:
/// 1. The two-sided-cone disks of the pair ([`super::soft_finger_regions`]' program): every
///    `Q − P`, `P ∈ Dᵢ`, `Q ∈ Dⱼ`, lies strictly in `Cᵢ ∩ −Cⱼ`. Two hard fingers squeezing
///    along `PQ` then generate every wrench with zero moment about the line `ℓ = PQ` (any force,
///    any moment ⟂ ℓ).
/// 2. The third finger at `R` must add moments of both signs about `ℓ`: its friction cone must
///    straddle the plane through `ℓ` and `R`, i.e. `|ŵ·n_k| < sin θ` with `w = (Q−P) × (R−P)`.
///    The third center is placed where the plane through the pair's center line contains `n_k`
///    (the deepest point of that line in face `k`, or the face's incenter), and the radius is
///    bounded by the perturbation estimate `‖w − w₀‖ ≤ 2r(‖R₀−P₀‖ + ‖Q₀−P₀‖) + 4r²`
///    (closed form of the quadratic).
///
/// The best pair (largest common radius) is returned. Optimal for the pair; the third region is
/// conservative, not jointly optimal. Class-0 grasps (no counter-overlapping pair, e.g. three
/// fingers on a ball with little friction) are not constructed: such triples get
/// [`NoRegionReason::NoCounterOverlappingPair`].
pub fn hard_finger_regions(
    poly: &Polyhedron,
    faces: [usize; 3],
    mu: f64,
    margin: f64,
) -> Result<Outcome<HardFingerRegions>, RegionsError> {
    hard_finger_regions_with(poly, faces, mu, margin, &mut |i, j| {
        pair_for(poly, i, j, friction_half_angle(mu, margin)?)
    })
}

/// The pair disks for faces `(a, b)` with half-angle `theta` (`None` if there are none).
pub(crate) fn pair_for(
    poly: &Polyhedron,
    a: usize,
    b: usize,
    theta: f64,
) -> Result<PairDisks, RegionsError> {
    let (fa, fb) = (&poly.faces()[a], &poly.faces()[b]);
    if !pair_can_counter_overlap(fa, fb, theta) {
        return Ok(None);
    }
    pair_disks(fa, fb, theta, poly.size())
}

/// Whether the friction cones (half-angle `theta`) of faces `fa`, `fb` can counter-overlap:
/// the angle ψ between `−n_a` and `n_b` is below `2θ` (Lemma 2.4) and the normals are not
/// equal. The test [`pair_for`] applies before it solves the pair program.
pub(crate) fn pair_can_counter_overlap(fa: &Face, fb: &Face, theta: f64) -> bool {
    let psi = (-fa.normal()).angle(&fb.normal());
    !(psi >= 2.0 * theta || PI - psi < 1e-9)
}

/// [`hard_finger_regions`] with the pair computation supplied (so synthesis can cache it).
pub(crate) fn hard_finger_regions_with(
    poly: &Polyhedron,
    faces: [usize; 3],
    mu: f64,
    margin: f64,
    pair: &mut dyn FnMut(usize, usize) -> Result<PairDisks, RegionsError>,
) -> Result<Outcome<HardFingerRegions>, RegionsError> {
    let theta = friction_half_angle(mu, margin)?;
    for &f in &faces {
        if f >= poly.faces().len() {
            return Err(RegionsError::BadIndex {
                field: "faces",
                index: f,
                count: poly.faces().len(),
            });
        }
    }
    let mut best: Option<HardFingerRegions> = None;
    let mut any_pair = false;
    for (pi, pj, pk) in [(0, 1, 2), (0, 2, 1), (1, 2, 0)] {
        let (i, j, k) = (faces[pi], faces[pj], faces[pk]);
        if i == j || i == k || j == k {
            continue;
        }
        let Some((centers, r_pair)) = pair(i, j)? else {
            continue;
        };
        any_pair = true;
        let (fi, fj, fk) = (&poly.faces()[i], &poly.faces()[j], &poly.faces()[k]);
        let p0 = fi.frame().to_3d(&centers[0]);
        let q0 = fj.frame().to_3d(&centers[1]);
        for ck in third_candidates(fk, &p0, &q0) {
            let r_face = inradius_at(fk, &ck);
            let r0 = fk.frame().to_3d(&ck);
            let r_bound = third_finger_radius(&p0, &q0, &r0, &fk.normal(), theta);
            let r = r_pair.min(r_face).min(r_bound) * (1.0 - 1e-9);
            if r <= 1e-9 * poly.size() || best.is_some_and(|b| b.min_radius >= r) {
                continue;
            }
            let mut regions = [
                DiskRegion::new(i, fi, centers[0], r),
                DiskRegion::new(j, fj, centers[1], r),
                DiskRegion::new(k, fk, ck, r),
            ];
            // Restore the input order.
            let mut ordered = regions;
            ordered[pi] = regions[0];
            ordered[pj] = regions[1];
            ordered[pk] = regions[2];
            regions = ordered;
            let class = [(0, 1), (0, 2), (1, 2)]
                .iter()
                .filter(|&&(a, b)| {
                    disks_counter_overlap(
                        &regions[a].p_OC,
                        &regions[a].normal,
                        &regions[b].p_OC,
                        &regions[b].normal,
                        r,
                        theta,
                    )
                })
                .count() as u8;
            best = Some(HardFingerRegions {
                faces,
                mu,
                margin,
                pair: [pi, pj],
                class: class.max(1),
                regions,
                min_radius: r,
                pair_radius: r_pair,
            });
        }
    }
    Ok(match best {
        Some(b) => Outcome::Regions(b),
        None if !any_pair => Outcome::NoRegions(NoRegionReason::NoCounterOverlappingPair),
        None => Outcome::NoRegions(NoRegionReason::NoIndependentRegions),
    })
}

/// Radius of the face's largest disk centered at `c` (face coordinates), ≤ 0 outside.
fn inradius_at(f: &Face, c: &Vector2<f64>) -> f64 {
    f.polygon()
        .edges()
        .map(|e| -e.normal.dot(&(c - e.p_OA)))
        .fold(f64::INFINITY, f64::min)
}

/// Candidate third-finger centers (face coordinates): the deepest point of the face on the line
/// where the plane through `p0 q0` containing the face normal meets the face, and the incenter.
fn third_candidates(f: &Face, p0: &Vector3<f64>, q0: &Vector3<f64>) -> Vec<Vector2<f64>> {
    let mut out = vec![chebyshev_center(f.polygon()).0];
    let l = (q0 - p0).normalize();
    let nu = l.cross(&f.normal());
    if nu.norm() < 1e-9 {
        return out;
    }
    let fr = f.frame();
    // Line {c : g·c = h} in face coordinates.
    let g = Vector2::new(nu.dot(&fr.u), nu.dot(&fr.v));
    let h = nu.dot(&(p0 - fr.origin));
    let c0 = g * (h / g.norm_squared());
    let t = Vector2::new(-g.y, g.x).normalize();
    // Maximize ρ over c = c0 + s t inside the face: 2-variable LP.
    let mut gg = Vec::new();
    let mut hh = Vec::new();
    for e in f.polygon().edges() {
        gg.push([e.normal.dot(&t), 1.0]);
        hh.push(e.normal.dot(&(e.p_OA - c0)));
    }
    gg.push([0.0, -1.0]);
    hh.push(0.0);
    if let Some(x) = maximize_last(&gg, &hh, 1e-12 * f.polygon().scale())
        && x[1] > 0.0
    {
        out.push(c0 + t * x[0]);
    }
    out
}

/// Largest common radius `r` for which every third contact `R ∈ D(r0, r)` adds both signs of
/// moment about every line `PQ`, `P ∈ D(p0, r)`, `Q ∈ D(q0, r)`: the closed-form root of
/// `4r² + 2(a + b) r = ‖w₀‖ sin(θ − γ₀)`, `γ₀ = asin|ŵ₀·n|`, `a = ‖q₀ − p₀‖`, `b = ‖r₀ − p₀‖`
/// (the angle of `w` moves by at most `asin(‖w − w₀‖/‖w₀‖)`). 0 if the centers themselves fail.
fn third_finger_radius(
    p0: &Vector3<f64>,
    q0: &Vector3<f64>,
    r0: &Vector3<f64>,
    n: &Vector3<f64>,
    theta: f64,
) -> f64 {
    let w0 = (q0 - p0).cross(&(r0 - p0));
    let wn = w0.norm();
    if wn <= 0.0 {
        return 0.0;
    }
    let gamma0 = (w0.dot(n) / wn).abs().min(1.0).asin();
    if gamma0 >= theta {
        return 0.0;
    }
    let s = wn * (theta - gamma0).sin();
    let ab = (q0 - p0).norm() + (r0 - p0).norm();
    (-2.0 * ab + (4.0 * ab * ab + 16.0 * s).sqrt()) / 8.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use crate::geometry::primitives::{cuboid, regular_prism, triangular_prism};
    use crate::regions::certify::{Rng, certify_disks, spatial_closure_margin};
    use nalgebra::Point3;
    use proptest::prelude::*;

    #[test]
    fn cube_three_faces_certified() {
        let b = cuboid(0.04, 0.04, 0.04).unwrap();
        let f = ["+x", "-x", "+y"].map(|n| b.face_by_name(n).unwrap());
        for mu in [0.3, 0.5, 1.0] {
            let out = hard_finger_regions(&b, f, mu, 0.02).unwrap();
            let r = out.regions().unwrap_or_else(|| panic!("μ={mu}: {out:?}"));
            assert_eq!(
                r.pair,
                [0, 1],
                "μ={mu}: the ±x pair is the counter-overlapping one"
            );
            assert!(r.min_radius > 0.0 && r.class >= 1);
            let cert = certify_disks(&r.regions, ContactModel::HardFinger { mu }, 10_000);
            assert!(cert.all_closure, "μ={mu}: {cert:?}");
            eprintln!(
                "CERT hard cube μ={mu}: class {}, {} samples, min margin {:.3e}, radii {:?} of face inradius",
                r.class,
                cert.samples,
                cert.min_margin,
                r.regions
                    .map(|d| (d.relative_radius() * 1000.0).round() / 1000.0)
            );
            // Regions relative to faces: report-worthy, and non-trivial.
            assert!(
                r.regions.iter().all(|d| d.relative_radius() > 0.01),
                "μ={mu}: {:?}",
                r.regions
            );
        }
    }

    #[test]
    fn fig_2_17_prisms_certified() {
        // Triangular prism: three side faces, μ = 1 (all pairs can counter-overlap).
        let t = triangular_prism(0.06, 0.04).unwrap();
        let f = ["side0", "side1", "side2"].map(|n| t.face_by_name(n).unwrap());
        let out = hard_finger_regions(&t, f, 1.0, 0.02).unwrap();
        let r = out.regions().unwrap_or_else(|| panic!("{out:?}"));
        let cert = certify_disks(&r.regions, ContactModel::HardFinger { mu: 1.0 }, 10_000);
        assert!(cert.all_closure, "{cert:?}");
        // Hexagonal prism: two opposite sides and a third.
        let h = regular_prism(6, 0.04, 0.05).unwrap();
        let f = ["side0", "side3", "side1"].map(|n| h.face_by_name(n).unwrap());
        let out = hard_finger_regions(&h, f, 0.4, 0.02).unwrap();
        let r = out.regions().unwrap_or_else(|| panic!("{out:?}"));
        let cert = certify_disks(&r.regions, ContactModel::HardFinger { mu: 0.4 }, 10_000);
        assert!(cert.all_closure, "{cert:?}");
    }

    #[test]
    fn class_condition_fourth_class() {
        // Equilateral prism, contacts at the side midpoints: each pair direction is 30° off the
        // inward normals, so all three pairs counter-overlap iff μ > tan(π/6).
        let t = triangular_prism(0.06, 0.04).unwrap();
        let faces: Vec<_> = (0..3).map(|i| t.face(i).unwrap()).collect();
        let p: [Vector3<f64>; 3] = std::array::from_fn(|i| faces[i].centroid());
        let n: [Vector3<f64>; 3] = std::array::from_fn(|i| faces[i].normal());
        let k = (PI / 6.0).tan();
        assert_eq!(grasp_class(&p, &n, k * 1.01), 3);
        assert_eq!(grasp_class(&p, &n, k * 0.99), 0);
        assert!(
            hard_finger_class_possible(3, k * 1.01) && !hard_finger_class_possible(3, k * 0.99)
        );
        // The class-3 grasp is force-closure (independent checker), and so is its class-0
        // counterpart with μ just below (the thesis' ball-like grasp, all contacts pivots lost).
        let contacts = |mu| {
            (0..3)
                .map(|i| {
                    crate::contact::PointContact::new(
                        Point3::from(p[i]),
                        n[i],
                        ContactModel::HardFinger { mu },
                    )
                    .unwrap()
                })
                .collect::<Vec<_>>()
        };
        assert!(spatial_closure_margin(&contacts(k * 1.01)) > 0.0);
        assert!(spatial_closure_margin(&contacts(k * 0.99)) > 0.0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// No grasp is of the fourth class unless μ > tan(π/6).
        #[test]
        fn fourth_class_needs_mu_above_tan_30(seed in 0u64..1_000_000, mu in 0.05f64..1.5) {
            let mut rng = Rng::new(seed);
            let mut r3 = || Vector3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
            let p = [r3(), r3(), r3()];
            // Normals roughly facing away from the centroid (so pairs can counter-overlap).
            let c = (p[0] + p[1] + p[2]) / 3.0;
            let n: [Vector3<f64>; 3] = std::array::from_fn(|i| ((p[i] - c) + 0.3 * r3()).normalize());
            if grasp_class(&p, &n, mu) == 3 {
                prop_assert!(mu > (PI / 6.0).tan(), "class 3 with μ = {}", mu);
            }
        }
    }

    #[test]
    fn degenerate_triples_give_reasons() {
        let b = cuboid(0.04, 0.04, 0.04).unwrap();
        let f = ["+x", "+y", "+z"].map(|n| b.face_by_name(n).unwrap());
        let out = hard_finger_regions(&b, f, 0.5, 0.0).unwrap();
        assert!(
            matches!(
                out,
                Outcome::NoRegions(NoRegionReason::NoCounterOverlappingPair)
            ),
            "{out:?}"
        );
        let out = hard_finger_regions(&b, [0, 0, 1], 0.5, 0.0).unwrap();
        assert!(out.reason().is_some());
        assert!(matches!(
            hard_finger_regions(&b, [0, 1, 42], 0.5, 0.0),
            Err(RegionsError::BadIndex { index: 42, .. })
        ));
        assert!(matches!(
            hard_finger_regions(&b, [0, 1, 2], f64::INFINITY, 0.0),
            Err(RegionsError::InvalidFriction { .. })
        ));
    }
}
