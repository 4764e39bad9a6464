//! Grasp synthesis from shape (thesis §1.3, §2.3.5, Complexity 2.1): enumerate edge/face tuples,
//! build independent regions, rank by the largest minimum region size, return region midpoints.

use std::collections::HashMap;

use nalgebra::{Vector2, Vector3};

use super::four_frictionless::four_finger_regions;
use super::hard_fingers::{hard_finger_regions_with, pair_for};
use super::soft_fingers::{DiskRegion, PairDisks, chebyshev_center, soft_finger_regions};
use super::two_friction::{EdgeRegion, two_finger_regions};
use super::{NoRegionReason, Outcome, RegionsError, check_margin, friction_half_angle};
use crate::contact::PlanarModel;
use crate::geometry::{Edge2, Polyhedron};

/// A tuple of edges or faces without independent regions, with the reason (a verdict).
#[derive(Debug, Clone, PartialEq)]
pub struct TupleVerdict {
    /// Edge or face indices of the tuple.
    pub indices: Vec<usize>,
    /// Why it has no regions.
    pub reason: NoRegionReason,
}

/// A planar grasp: independent regions for every finger.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarGrasp {
    /// Edge index of each finger (the first `c` form the minimal force-closure tuple).
    pub edges: Vec<usize>,
    /// Region of each finger; redundant fingers (beyond the minimal `c`) get whole edges.
    pub regions: Vec<EdgeRegion>,
    /// Smallest region length, m (the ranking key).
    pub min_length: f64,
    /// Region midpoints (§1.3), m.
    pub grasp_points: Vec<Vector2<f64>>,
    /// Vertex of the two-sided cone, m.
    pub vertex: Vector2<f64>,
}

/// Regions, their minimum length (m) and the two-sided cone's vertex (m) of one tuple.
type TupleRegions = (Vec<EdgeRegion>, f64, Vector2<f64>);

/// Result of planar synthesis.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarSynthesis {
    /// All tuples with regions, best first.
    pub ranked: Vec<PlanarGrasp>,
    /// All tuples without, with reasons.
    pub rejected: Vec<TupleVerdict>,
}

impl PlanarSynthesis {
    /// The optimal grasp, if any tuple has regions.
    pub fn best(&self) -> Option<&PlanarGrasp> {
        self.ranked.first()
    }
}

/// Synthesizes `fingers`-finger grasps on a planar object given by its boundary `edges`
/// (e.g. [`crate::geometry::Polygon::edges`] or
/// [`crate::geometry::PolygonWithHoles::boundary_edges`]).
///
/// With friction the minimal tuple is an edge pair (Alg. 2.2); without, a quadruple of edges
/// with at most two contacts per edge (Alg. 2.1 and the three-edge case). Fingers beyond the
/// minimum are redundant (§2.3.5) and go anywhere on the longest edges not in the tuple (whole
/// edges as regions). Grasps are ranked by their smallest region. Cost: `O(m^c)` tuples of
/// `O(1)` each (Complexity 2.1).
pub fn synthesize_planar(
    edges: &[Edge2],
    model: PlanarModel,
    fingers: usize,
    margin: f64,
) -> Result<PlanarSynthesis, RegionsError> {
    model.validate()?;
    check_margin(margin)?;
    let (c, name) = match model {
        PlanarModel::Friction { .. } => (2, "planar friction"),
        PlanarModel::Frictionless => (4, "planar frictionless"),
    };
    if fingers < c {
        return Err(RegionsError::TooFewFingers {
            fingers,
            minimum: c,
            model: name,
        });
    }
    let m = edges.len();
    let mut ranked = Vec::new();
    let mut rejected = Vec::new();
    let mut push = |idx: Vec<usize>, out: Result<Option<TupleRegions>, NoRegionReason>| {
        match out {
            Ok(Some((regions, min_length, vertex))) => {
                let mut used: Vec<usize> = idx.iter().map(|&i| edges[i].index).collect();
                let mut regions = regions;
                let mut min_length = min_length;
                // Redundant fingers: longest edges not in the tuple (reused if too few).
                let mut spare: Vec<&Edge2> =
                    edges.iter().filter(|e| !used.contains(&e.index)).collect();
                if spare.is_empty() {
                    spare = edges.iter().collect();
                }
                spare.sort_by(|a, b| b.length.total_cmp(&a.length));
                for k in 0..fingers - c {
                    let e = spare[k % spare.len()];
                    regions.push(EdgeRegion {
                        edge: *e,
                        s: [0.0, e.length],
                    });
                    used.push(e.index);
                    min_length = min_length.min(e.length);
                }
                ranked.push(PlanarGrasp {
                    edges: used,
                    grasp_points: regions.iter().map(EdgeRegion::midpoint).collect(),
                    regions,
                    min_length,
                    vertex,
                });
            }
            Ok(None) => {}
            Err(reason) => rejected.push(TupleVerdict {
                indices: idx.iter().map(|&i| edges[i].index).collect(),
                reason,
            }),
        }
    };
    match model {
        PlanarModel::Friction { mu } => {
            for i in 0..m {
                for j in i + 1..m {
                    let out = match two_finger_regions(&edges[i], &edges[j], mu, margin)? {
                        Outcome::Regions(r) => {
                            Ok(Some((r.regions.to_vec(), r.min_length, r.vertex)))
                        }
                        Outcome::NoRegions(reason) => Err(reason),
                    };
                    push(vec![i, j], out);
                }
            }
        }
        PlanarModel::Frictionless => {
            for i in 0..m {
                for j in i..m {
                    for k in j..m {
                        for l in k..m {
                            let idx = [i, j, k, l];
                            // At most two contacts per edge.
                            if i == k || j == l {
                                continue;
                            }
                            let quad = idx.map(|q| edges[q]);
                            let out = match four_finger_regions(&quad, margin)? {
                                Outcome::Regions(r) => {
                                    Ok(Some((r.regions.to_vec(), r.min_length, r.vertex)))
                                }
                                Outcome::NoRegions(reason) => Err(reason),
                            };
                            push(idx.to_vec(), out);
                        }
                    }
                }
            }
        }
    }
    ranked.sort_by(|a, b| b.min_length.total_cmp(&a.min_length));
    Ok(PlanarSynthesis { ranked, rejected })
}

/// Spatial contact model for synthesis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpatialModel {
    /// Soft fingers with Coulomb friction μ: two are the minimum (Thm. 2.4).
    SoftFingers {
        /// Coulomb friction coefficient.
        mu: f64,
    },
    /// Hard fingers with Coulomb friction μ: three are the minimum (§2.4.3).
    HardFingers {
        /// Coulomb friction coefficient.
        mu: f64,
    },
}

/// A spatial grasp: disk regions on faces.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialGrasp {
    /// Face of each finger (the first `c` form the minimal tuple).
    pub faces: Vec<usize>,
    /// Region of each finger; redundant fingers get the inscribed disk of a whole face.
    pub regions: Vec<DiskRegion>,
    /// Smallest region radius, m (the ranking key).
    pub min_radius: f64,
    /// Disk centers (§1.3), m.
    pub grasp_points: Vec<Vector3<f64>>,
    /// Hard fingers: the grasp class (1–3 counter-overlapping pairs), see
    /// [`super::hard_finger_regions`].
    pub class: Option<u8>,
}

/// Result of spatial synthesis.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialSynthesis {
    /// All tuples with regions, best first.
    pub ranked: Vec<SpatialGrasp>,
    /// All tuples without, with reasons.
    pub rejected: Vec<TupleVerdict>,
}

impl SpatialSynthesis {
    /// The optimal grasp, if any.
    pub fn best(&self) -> Option<&SpatialGrasp> {
        self.ranked.first()
    }
}

/// Synthesizes `fingers`-finger grasps on a convex polyhedron: every face pair (soft) or triple
/// (hard) is tried, regions built ([`soft_finger_regions`], [`super::hard_finger_regions`]), and
/// ranked by the smallest disk radius. Pair programs are solved once per face pair and shared by
/// all triples; pairs whose cones cannot counter-overlap (Lemma 2.4) are rejected without a
/// solve. Redundant fingers go on the unused faces with the largest inscribed disks.
pub fn synthesize_spatial(
    poly: &Polyhedron,
    model: SpatialModel,
    fingers: usize,
    margin: f64,
) -> Result<SpatialSynthesis, RegionsError> {
    let (mu, c, theta) = spatial_setup(model, fingers, margin)?;
    let nf = poly.faces().len();
    let mut ranked = Vec::new();
    let mut rejected = Vec::new();
    let inscribed = inscribed_disks(poly);
    let mut finish = |faces: Vec<usize>, regions: Vec<DiskRegion>, class: Option<u8>| {
        ranked.push(complete_grasp(
            poly,
            &inscribed,
            fingers - c,
            faces,
            regions,
            class,
        ));
    };
    match model {
        SpatialModel::SoftFingers { .. } => {
            for i in 0..nf {
                for j in i + 1..nf {
                    match soft_finger_regions(poly, [i, j], mu, margin)? {
                        Outcome::Regions(r) => finish(vec![i, j], r.regions.to_vec(), None),
                        Outcome::NoRegions(reason) => rejected.push(TupleVerdict {
                            indices: vec![i, j],
                            reason,
                        }),
                    }
                }
            }
        }
        SpatialModel::HardFingers { .. } => {
            let mut cache: HashMap<(usize, usize), PairDisks> = HashMap::new();
            for i in 0..nf {
                for j in i + 1..nf {
                    for k in j + 1..nf {
                        let mut pair = |a: usize, b: usize| {
                            if let Some(v) = cache.get(&(a, b)) {
                                return Ok(*v);
                            }
                            let v = pair_for(poly, a, b, theta)?;
                            cache.insert((a, b), v);
                            Ok(v)
                        };
                        match hard_finger_regions_with(poly, [i, j, k], mu, margin, &mut pair)? {
                            Outcome::Regions(r) => {
                                finish(vec![i, j, k], r.regions.to_vec(), Some(r.class))
                            }
                            Outcome::NoRegions(reason) => rejected.push(TupleVerdict {
                                indices: vec![i, j, k],
                                reason,
                            }),
                        }
                    }
                }
            }
        }
    }
    ranked.sort_by(|a, b| b.min_radius.total_cmp(&a.min_radius));
    Ok(SpatialSynthesis { ranked, rejected })
}

/// Checks the inputs of spatial synthesis; returns μ, the minimal tuple size `c` of the model
/// and the friction half-angle reduced by the margin.
pub(super) fn spatial_setup(
    model: SpatialModel,
    fingers: usize,
    margin: f64,
) -> Result<(f64, usize, f64), RegionsError> {
    let (mu, c, name) = match model {
        SpatialModel::SoftFingers { mu } => (mu, 2, "soft finger"),
        SpatialModel::HardFingers { mu } => (mu, 3, "hard finger"),
    };
    let theta = friction_half_angle(mu, margin)?;
    if fingers < c {
        return Err(RegionsError::TooFewFingers {
            fingers,
            minimum: c,
            model: name,
        });
    }
    Ok((mu, c, theta))
}

/// Each face's largest inscribed disk: Chebyshev center (face coordinates, m) and radius, m.
pub(super) fn inscribed_disks(poly: &Polyhedron) -> Vec<(Vector2<f64>, f64)> {
    poly.faces()
        .iter()
        .map(|f| chebyshev_center(f.polygon()))
        .collect()
}

/// A grasp from the regions of a minimal tuple: `redundant` further fingers go on the faces not
/// in the tuple with the largest inscribed disks (`inscribed`: each face's Chebyshev center and
/// radius; faces are reused if too few), and the ranking key is the smallest radius of all.
pub(super) fn complete_grasp(
    poly: &Polyhedron,
    inscribed: &[(Vector2<f64>, f64)],
    redundant: usize,
    mut faces: Vec<usize>,
    mut regions: Vec<DiskRegion>,
    class: Option<u8>,
) -> SpatialGrasp {
    let nf = inscribed.len();
    let mut spare: Vec<usize> = (0..nf).filter(|f| !faces.contains(f)).collect();
    if spare.is_empty() {
        spare = (0..nf).collect();
    }
    spare.sort_by(|&a, &b| inscribed[b].1.total_cmp(&inscribed[a].1));
    for k in 0..redundant {
        let f = spare[k % spare.len()];
        regions.push(DiskRegion::new(
            f,
            &poly.faces()[f],
            inscribed[f].0,
            inscribed[f].1,
        ));
        faces.push(f);
    }
    let min_radius = regions
        .iter()
        .map(|d| d.radius)
        .fold(f64::INFINITY, f64::min);
    SpatialGrasp {
        faces,
        grasp_points: regions.iter().map(|d| d.p_OC).collect(),
        regions,
        min_radius,
        class,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use crate::geometry::primitives::{cuboid, rectangle, regular_polygon, triangular_ring};
    use crate::geometry::{Polygon, Polyhedron};
    use crate::regions::certify::{certify_disks, certify_planar};

    #[test]
    fn planar_friction_synthesis_fig_1_1() {
        // Fig. 1.1 (second grasp): two contacts with friction on a polygon.
        let p = Polygon::new(vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(0.12, 0.01),
            Vector2::new(0.10, 0.08),
            Vector2::new(0.02, 0.06),
        ])
        .unwrap();
        let edges: Vec<_> = p.edges().collect();
        let s = synthesize_planar(&edges, PlanarModel::Friction { mu: 0.4 }, 2, 0.02).unwrap();
        let best = s.best().expect("a grasp");
        assert_eq!(
            s.ranked.len() + s.rejected.len(),
            6,
            "all C(4,2) pairs accounted for"
        );
        // Adjacent edges meet at angles far from antipodal: μ = 0.4 is too small for them.
        assert!(
            s.rejected
                .iter()
                .any(|v| matches!(v.reason, NoRegionReason::FrictionTooSmall { .. }))
        );
        let cert = certify_planar(&best.regions, PlanarModel::Friction { mu: 0.4 }, 10_000);
        assert!(cert.all_closure, "{cert:?}");
        for w in s.ranked.windows(2) {
            assert!(w[0].min_length >= w[1].min_length);
        }
        for (g, r) in best.grasp_points.iter().zip(&best.regions) {
            assert!((g - r.midpoint()).norm() < 1e-15);
        }
    }

    #[test]
    fn planar_frictionless_synthesis_and_redundancy() {
        // Fig. 1.1 (first grasp): four frictionless contacts; then six fingers (§2.3.5).
        let p = regular_polygon(5, 0.05, 0.1).unwrap();
        let edges: Vec<_> = p.edges().collect();
        let s = synthesize_planar(&edges, PlanarModel::Frictionless, 4, 0.01).unwrap();
        let best = s.best().expect("a frictionless grasp on a pentagon");
        let cert = certify_planar(&best.regions, PlanarModel::Frictionless, 10_000);
        assert!(cert.all_closure, "{cert:?}");
        let s6 = synthesize_planar(&edges, PlanarModel::Frictionless, 6, 0.01).unwrap();
        let b6 = s6.best().unwrap();
        assert_eq!(b6.regions.len(), 6);
        assert!(b6.min_length <= best.min_length + 1e-15);
        let cert = certify_planar(&b6.regions, PlanarModel::Frictionless, 10_000);
        assert!(
            cert.all_closure,
            "redundant fingers anywhere keep closure: {cert:?}"
        );
        assert!(matches!(
            synthesize_planar(&edges, PlanarModel::Frictionless, 3, 0.0),
            Err(RegionsError::TooFewFingers { minimum: 4, .. })
        ));
    }

    #[test]
    fn ring_inside_out_grasps() {
        // Fig. 3.6's triangular ring: friction grasps exist on the outer boundary
        // (outside-in) and inside the hole (inside-out).
        let ring = triangular_ring(0.1, 0.05).unwrap();
        let edges = ring.boundary_edges();
        let s = synthesize_planar(&edges, PlanarModel::Friction { mu: 1.0 }, 2, 0.02).unwrap();
        let hole_pair = s
            .ranked
            .iter()
            .find(|g| g.edges.iter().all(|&e| e >= 3))
            .expect("an inside-out grasp on the hole");
        let cert = certify_planar(
            &hole_pair.regions,
            PlanarModel::Friction { mu: 1.0 },
            10_000,
        );
        assert!(cert.all_closure, "{cert:?}");
    }

    use crate::regions::certify::Rng;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(6))]
        /// Generalization: on random convex polyhedra every soft-pair and hard-triple region
        /// set found is certified by the exact checker (300 samples each, rims first).
        #[test]
        fn random_polyhedra_regions_are_certified(seed in 0u64..1_000_000, mu in 0.3f64..1.2) {
            let mut rng = Rng::new(seed);
            let pts: Vec<_> = (0..12)
                .map(|_| Vector3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5) * 0.08)
                .collect();
            let poly = Polyhedron::from_points(&pts).unwrap();
            let soft = synthesize_spatial(&poly, SpatialModel::SoftFingers { mu }, 2, 0.02).unwrap();
            prop_assert_eq!(soft.ranked.len() + soft.rejected.len(), poly.faces().len() * (poly.faces().len() - 1) / 2);
            for g in soft.ranked.iter().take(3) {
                let cert = certify_disks(&g.regions, ContactModel::SoftFinger { mu, mu_t: 1e-3 }, 300);
                prop_assert!(cert.all_closure, "soft {:?}: {:?}", g.faces, cert);
            }
            let hard = synthesize_spatial(&poly, SpatialModel::HardFingers { mu }, 3, 0.02).unwrap();
            for g in hard.ranked.iter().take(3) {
                let cert = certify_disks(&g.regions, ContactModel::HardFinger { mu }, 300);
                prop_assert!(cert.all_closure, "hard {:?}: {:?}", g.faces, cert);
            }
        }

        /// Generalization in 2D: random convex polygons, both planar models.
        #[test]
        fn random_polygons_regions_are_certified(seed in 0u64..1_000_000, mu in 0.2f64..1.2) {
            let mut rng = Rng::new(seed);
            let n = 5 + (rng.next() * 4.0) as usize;
            let mut angles: Vec<f64> = (0..n).map(|_| rng.next() * std::f64::consts::TAU).collect();
            angles.sort_by(f64::total_cmp);
            angles.dedup_by(|a, b| (*a - *b).abs() < 0.05);
            prop_assume!(angles.len() >= 4);
            let pts: Vec<_> = angles.iter().map(|t| Vector2::new(t.cos(), t.sin()) * 0.05).collect();
            let Ok(poly) = Polygon::new(pts) else { return Ok(()) };
            let edges: Vec<_> = poly.edges().collect();
            let f = synthesize_planar(&edges, PlanarModel::Friction { mu }, 2, 0.02).unwrap();
            for g in f.ranked.iter().take(3) {
                let cert = certify_planar(&g.regions, PlanarModel::Friction { mu }, 300);
                prop_assert!(cert.all_closure, "friction {:?}: {:?}", g.edges, cert);
            }
            let fl = synthesize_planar(&edges, PlanarModel::Frictionless, 4, 0.02).unwrap();
            for g in fl.ranked.iter().take(3) {
                let cert = certify_planar(&g.regions, PlanarModel::Frictionless, 300);
                prop_assert!(cert.all_closure, "frictionless {:?}: {:?}", g.edges, cert);
            }
        }
    }

    #[test]
    fn spatial_synthesis_on_a_box_and_verdicts() {
        let b = cuboid(0.06, 0.04, 0.03).unwrap();
        let s = synthesize_spatial(&b, SpatialModel::SoftFingers { mu: 0.8 }, 2, 0.02).unwrap();
        let best = s.best().unwrap();
        // The ±z faces have the largest inscribed disks (0.02) but are only 0.03 apart: the
        // cone limits them to 0.03·tan θ/2 ≈ 0.0115 < 0.015, the ±x faces' (face-limited) radius.
        let mut f = best.faces.clone();
        f.sort();
        assert_eq!(f, vec![0, 1], "{best:?}");
        assert!((best.min_radius - 0.015).abs() < 1e-6);
        let z = s.ranked.iter().find(|g| g.faces.contains(&4)).unwrap();
        let theta = 0.8f64.atan() - 0.02;
        assert!(
            (z.min_radius - 0.03 * theta.tan() / 2.0).abs() < 1e-6,
            "{}",
            z.min_radius
        );
        assert_eq!(s.ranked.len(), 3, "the three antipodal pairs");
        assert_eq!(s.rejected.len(), 12);
        let h = synthesize_spatial(&b, SpatialModel::HardFingers { mu: 0.5 }, 3, 0.02).unwrap();
        let best = h.best().unwrap();
        let cert = certify_disks(&best.regions, ContactModel::HardFinger { mu: 0.5 }, 10_000);
        assert!(cert.all_closure, "{cert:?}");
        assert!(
            h.rejected
                .iter()
                .any(|v| v.reason == NoRegionReason::NoCounterOverlappingPair)
        );
        // μ too small for anything but antipodal pairs, μ = 0: nothing at all, with reasons.
        let none = synthesize_spatial(&b, SpatialModel::SoftFingers { mu: 0.0 }, 2, 0.0).unwrap();
        assert!(none.best().is_none() && none.rejected.len() == 15);
        let r = rectangle(0.1, 0.1).unwrap();
        let _ = r;
        let t =
            Polyhedron::from_points(&[Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()])
                .unwrap();
        assert!(matches!(
            synthesize_spatial(&t, SpatialModel::HardFingers { mu: 0.5 }, 2, 0.0),
            Err(RegionsError::TooFewFingers { minimum: 3, .. })
        ));
    }
}
