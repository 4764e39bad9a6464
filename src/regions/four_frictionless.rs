//! Four frictionless point contacts on four (or three) edges (thesis §2.3.3–2.3.4: Alg. 2.1,
//! Lemma 2.2, Cor. 2.2, Fig. 2.8, 2.11–2.12).

use nalgebra::{Matrix2, Vector2};

use super::lp::maximize_last;
use super::sector::Sector;
use super::two_friction::EdgeRegion;
use super::{NoRegionReason, Outcome, RegionsError, check_margin};
use crate::geometry::Edge2;
use crate::screw::cross2;

/// How the four contacts are paired (Alg. 2.1 step 1): the lines of force of contacts
/// `first[0]`, `first[1]` meet at `P₁₂`, those of `second[0]`, `second[1]` at `P₃₄`. Entries are
/// positions in the four-edge list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pairing {
    /// Positions of the first pair.
    pub first: [usize; 2],
    /// Positions of the second pair.
    pub second: [usize; 2],
}

/// The three pairings of four contacts.
pub(crate) const PAIRINGS: [Pairing; 3] = [
    Pairing {
        first: [0, 1],
        second: [2, 3],
    },
    Pairing {
        first: [0, 2],
        second: [1, 3],
    },
    Pairing {
        first: [0, 3],
        second: [1, 2],
    },
];

/// Affine map from the arc lengths of a pair of contacts to the intersection `P` of their lines
/// of force: `P = base + k[0]·s_a + k[1]·s_b` (inverse of the two band equations `τ·P = τ·A + s`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct PairMap {
    base: Vector2<f64>,
    k: [Vector2<f64>; 2],
}

impl PairMap {
    fn new(ea: &Edge2, eb: &Edge2) -> Option<Self> {
        let m = Matrix2::new(ea.tangent.x, ea.tangent.y, eb.tangent.x, eb.tangent.y);
        if cross2(&ea.normal, &eb.normal).abs() < 1e-9 {
            return None;
        }
        let inv = m.try_inverse()?;
        let base = inv * Vector2::new(ea.tangent.dot(&ea.p_OA), eb.tangent.dot(&eb.p_OA));
        Some(Self {
            base,
            k: [inv.column(0).into(), inv.column(1).into()],
        })
    }

    fn at(&self, sa: f64, sb: f64) -> Vector2<f64> {
        self.base + self.k[0] * sa + self.k[1] * sb
    }
}

/// The set of all force-closure grasps with four frictionless contacts on four edges
/// (Lemma 2.2): the parallelograms `Π₁₂`, `Π₃₄` and the counter-overlapping sector
/// `C = C₁₂ ∩ −C₃₄`, for one pairing.
///
/// By Cor. 2.2, the grasp is force-closure iff `P₃₄ − P₁₂` lies strictly inside `C` or `−C`
/// (the segment `P₁₂P₃₄` or `P₃₄P₁₂` points out of and into the two cones). By Lemma A.1 the
/// three pairings describe the same set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionlessGraspSet {
    /// The four edges (an edge may appear twice: the three-edge case of §2.3.3).
    pub edges: [Edge2; 4],
    /// The pairing used.
    pub pairing: Pairing,
    /// Sector of forces through `P₁₂` (positive combinations of `−n`), and through `P₃₄`.
    pub pair_cones: [Sector; 2],
    /// `C₁₂ ∩ −C₃₄`, `None` if the sectors do not counter-overlap (Eq. 2.14).
    pub sector: Option<Sector>,
    /// Parallelograms `Π₁₂`, `Π₃₄` (loci of `P₁₂`, `P₃₄`), vertices in order, m.
    pub parallelograms: [[Vector2<f64>; 4]; 2],
    maps: [PairMap; 2],
}

impl FrictionlessGraspSet {
    /// The grasp set for `edges` with the given pairing; `Ok(None)` if a pair has parallel
    /// normals (no intersection point `P₁₂`).
    pub fn new(edges: &[Edge2; 4], pairing: Pairing) -> Result<Option<Self>, RegionsError> {
        for (field, p) in [
            ("pairing.first", pairing.first),
            ("pairing.second", pairing.second),
        ] {
            for &i in &p {
                if i >= 4 {
                    return Err(RegionsError::BadIndex {
                        field,
                        index: i,
                        count: 4,
                    });
                }
            }
        }
        let e = |i: usize| &edges[i];
        let (a, b) = (pairing.first, pairing.second);
        let (Some(m12), Some(m34)) = (
            PairMap::new(e(a[0]), e(a[1])),
            PairMap::new(e(b[0]), e(b[1])),
        ) else {
            return Ok(None);
        };
        let cone = |p: [usize; 2]| Sector::between(&-e(p[0]).normal, &-e(p[1]).normal);
        let (Some(c12), Some(c34)) = (cone(a), cone(b)) else {
            return Ok(None);
        };
        let para = |m: &PairMap, p: [usize; 2]| {
            let (la, lb) = (e(p[0]).length, e(p[1]).length);
            [m.at(0.0, 0.0), m.at(la, 0.0), m.at(la, lb), m.at(0.0, lb)]
        };
        Ok(Some(Self {
            edges: *edges,
            pairing,
            pair_cones: [c12, c34],
            sector: c12.intersect(&c34.negated()),
            parallelograms: [para(&m12, a), para(&m34, b)],
            maps: [m12, m34],
        }))
    }

    /// The points `P₁₂`, `P₃₄` for contacts at arc lengths `s` (m) on the four edges.
    pub fn pair_points(&self, s: &[f64; 4]) -> [Vector2<f64>; 2] {
        let (a, b) = (self.pairing.first, self.pairing.second);
        [
            self.maps[0].at(s[a[0]], s[a[1]]),
            self.maps[1].at(s[b[0]], s[b[1]]),
        ]
    }

    /// Angular margin (rad) of `P₃₄ − P₁₂` inside `±C`: positive iff force-closure (Cor. 2.2).
    pub fn margin(&self, s: &[f64; 4]) -> f64 {
        let Some(c) = self.sector else {
            return f64::NEG_INFINITY;
        };
        let [p12, p34] = self.pair_points(s);
        let d = p34 - p12;
        c.margin(&d).max(c.margin(&-d))
    }

    /// Membership: whether contacts at arc lengths `s` (on the edges) form a force-closure grasp.
    pub fn contains(&self, s: &[f64; 4]) -> bool {
        s.iter()
            .zip(&self.edges)
            .all(|(s, e)| (0.0..=e.length).contains(s))
            && self.margin(s) > 0.0
    }
}

/// Optimal independent regions for four frictionless contacts (thesis §2.3.4, Fig. 2.11–2.12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourFingerRegions {
    /// The grasp set (with the pairing that realized the optimum).
    pub grasps: FrictionlessGraspSet,
    /// Angular margin (rad) kept inside `C`.
    pub margin: f64,
    /// Sector of the two-sided cone (`C` narrowed by the margin, oriented so that
    /// `P₃₄ − P₁₂ ∈ cone` for every grasp of the regions).
    pub cone: Sector,
    /// Vertex `I` of the two-sided cone separating `Π'₁₂` and `Π'₃₄`, m.
    pub vertex: Vector2<f64>,
    /// The four regions, in the order of the input edges.
    pub regions: [EdgeRegion; 4],
    /// Smaller parallelograms `Π'₁₂`, `Π'₃₄` swept by `P₁₂`, `P₃₄` over the regions, m.
    pub sub_parallelograms: [[Vector2<f64>; 4]; 2],
    /// The optimum: common length of the regions (largest minimum length), m.
    pub min_length: f64,
}

impl FourFingerRegions {
    /// The grasp points (region midpoints, §1.3).
    pub fn grasp_points(&self) -> [Vector2<f64>; 4] {
        self.regions.map(|r| r.midpoint())
    }
}

/// Independent regions of largest minimum length for four frictionless point contacts on
/// `edges` (thesis §2.3.4; Alg. 2.1 for the construction of the grasp set).
///
/// Every `(P₁, …, P₄)` in the regions is force-closure with `P₃₄ − P₁₂` at least `margin` (rad)
/// inside `±C` (Cor. 2.2). `margin = 0` gives the thesis' optimum with marginal extreme grasps; use a small
/// positive margin for strict force closure everywhere in the regions. With regions `[tᵢ − r, tᵢ + r]`, `P₁₂` sweeps a parallelogram
/// `Π'₁₂` centered at an affine function of `(t₁, t₂)` with half-diagonals proportional to `r`;
/// "`Π'₃₄ − Π'₁₂ ⊂ C`" is two linear inequalities (one per sector edge). Maximizing `r` is a
/// 5-variable LP with ≤ 11 constraints, solved exactly by enumerating boundary cases (the thesis'
/// pairwise region intersections `Rᵢ ∩ Rⱼ`), for both orientations of the two-sided cone. By
/// Lemma A.1 all pairings with non-parallel pairs describe the same grasp set, hence the same
/// optimum (checked in the tests); the one with the widest sector `C` is used.
///
/// An edge listed twice (the three-edge case with two contacts on one edge, §2.3.3) gets two
/// disjoint regions, and is never paired with itself. O(1): at most 2 × 462 tiny solves.
///
/// Verdicts: no pairing with non-parallel pairs → [`NoRegionReason::ParallelNormals`]; sectors
/// that never counter-overlap → [`NoRegionReason::NoCounterOverlap`]; otherwise, no
/// positive-length solution → [`NoRegionReason::NoIndependentRegions`].
pub fn four_finger_regions(
    edges: &[Edge2; 4],
    margin: f64,
) -> Result<Outcome<FourFingerRegions>, RegionsError> {
    check_margin(margin)?;
    let same = |i: usize, j: usize| edges[i] == edges[j];
    let scale = edges.iter().map(|e| e.length).sum::<f64>()
        + edges
            .iter()
            .map(|e| (e.p_OA - edges[0].p_OA).norm())
            .sum::<f64>();
    let mut any_pairing = false;
    let mut chosen: Option<(FrictionlessGraspSet, Sector)> = None;
    for pairing in PAIRINGS {
        let (a, b) = (pairing.first, pairing.second);
        if same(a[0], a[1]) || same(b[0], b[1]) {
            continue;
        }
        let Some(set) = FrictionlessGraspSet::new(edges, pairing)? else {
            continue;
        };
        any_pairing = true;
        // All valid pairings describe the same grasp set (Lemma A.1); use the one with the
        // widest counter-overlapping sector (best conditioned, and the margin is measured in it).
        if let Some(c) = set.sector.and_then(|c| c.shrunk(margin))
            && chosen.is_none_or(|(_, cc)| c.width > cc.width)
        {
            chosen = Some((set, c));
        }
    }
    let any_overlap = chosen.is_some();
    let mut best: Option<FourFingerRegions> = None;
    if let Some((set, c)) = chosen {
        for cone in [c, c.negated()] {
            if let Some(r) = solve_pairing(edges, &set, &cone, margin, scale)
                && best.is_none_or(|b| r.min_length > b.min_length)
            {
                best = Some(r);
            }
        }
    }
    Ok(match best {
        Some(r) if r.min_length > 1e-9 * scale => Outcome::Regions(r),
        _ if !any_pairing => {
            let first = edges[0].index;
            let second = edges
                .iter()
                .find(|e| cross2(&e.normal, &edges[0].normal).abs() < 1e-9 && **e != edges[0])
                .map_or(edges[1].index, |e| e.index);
            Outcome::NoRegions(NoRegionReason::ParallelNormals { first, second })
        }
        _ if !any_overlap => Outcome::NoRegions(NoRegionReason::NoCounterOverlap),
        _ => Outcome::NoRegions(NoRegionReason::NoIndependentRegions),
    })
}

fn solve_pairing(
    edges: &[Edge2; 4],
    set: &FrictionlessGraspSet,
    cone: &Sector,
    margin: f64,
    scale: f64,
) -> Option<FourFingerRegions> {
    let (a, b) = (set.pairing.first, set.pairing.second);
    let (m12, m34) = (set.maps[0], set.maps[1]);
    let (na, nb) = cone.inward_normals();
    // Quick rejection: if no point of Π₃₄ − Π₁₂ is on the inner side of a sector edge, this
    // orientation has no grasps at all.
    for n in [na, nb] {
        let reach = set.parallelograms[1]
            .iter()
            .flat_map(|q| set.parallelograms[0].iter().map(move |p| n.dot(&(q - p))))
            .fold(f64::NEG_INFINITY, f64::max);
        if reach <= 0.0 {
            return None;
        }
    }
    // x = (t1, t2, t3, t4, r): P12 = base12 + k12[0] t_a0 + k12[1] t_a1, likewise P34.
    let mut g: Vec<[f64; 5]> = Vec::with_capacity(12);
    let mut h: Vec<f64> = Vec::with_capacity(12);
    for n in [na, nb] {
        let mut row = [0.0; 5];
        // n·(P34 − P12) − r Σ|n·k| ≥ 0.
        row[a[0]] += n.dot(&m12.k[0]);
        row[a[1]] += n.dot(&m12.k[1]);
        row[b[0]] -= n.dot(&m34.k[0]);
        row[b[1]] -= n.dot(&m34.k[1]);
        row[4] = m12.k.iter().chain(&m34.k).map(|k| n.dot(k).abs()).sum();
        g.push(row);
        h.push(n.dot(&(m34.base - m12.base)));
    }
    for (i, e) in edges.iter().enumerate() {
        let mut lo = [0.0; 5];
        lo[i] = -1.0;
        lo[4] = 1.0;
        g.push(lo);
        h.push(0.0);
        let mut hi = [0.0; 5];
        hi[i] = 1.0;
        hi[4] = 1.0;
        g.push(hi);
        h.push(e.length);
    }
    // No `r ≥ 0` row: a negative optimum means "no regions" anyway, and leaving it out halves
    // the boundary cases.
    for i in 0..4 {
        for j in i + 1..4 {
            if edges[i] == edges[j] {
                // Disjoint regions on a shared edge: t_i + r ≤ t_j − r.
                let mut row = [0.0; 5];
                row[i] = 1.0;
                row[j] = -1.0;
                row[4] = 2.0;
                g.push(row);
                h.push(0.0);
            }
        }
    }
    let x = maximize_last(&g, &h, 1e-12 * scale)?;
    let r = x[4];
    if r <= 0.0 {
        return None;
    }
    let t = [x[0], x[1], x[2], x[3]];
    let regions: [EdgeRegion; 4] = std::array::from_fn(|i| EdgeRegion {
        edge: edges[i],
        s: [(t[i] - r).max(0.0), (t[i] + r).min(edges[i].length)],
    });
    let sub = |m: &PairMap, p: [usize; 2]| {
        let (ra, rb) = (regions[p[0]].s, regions[p[1]].s);
        [
            m.at(ra[0], rb[0]),
            m.at(ra[1], rb[0]),
            m.at(ra[1], rb[1]),
            m.at(ra[0], rb[1]),
        ]
    };
    let sub_parallelograms = [sub(&m12, a), sub(&m34, b)];
    // Vertex: for each sector edge normal n, n·I mid-way between max n·Π'12 and min n·Π'34.
    let mid = |n: &Vector2<f64>| {
        let hi = sub_parallelograms[0]
            .iter()
            .map(|p| n.dot(p))
            .fold(f64::NEG_INFINITY, f64::max);
        let lo = sub_parallelograms[1]
            .iter()
            .map(|p| n.dot(p))
            .fold(f64::INFINITY, f64::min);
        0.5 * (hi + lo)
    };
    let vertex = Matrix2::new(na.x, na.y, nb.x, nb.y)
        .try_inverse()
        .map(|inv| inv * Vector2::new(mid(&na), mid(&nb)))
        .unwrap_or_else(|| 0.5 * (m12.at(t[a[0]], t[a[1]]) + m34.at(t[b[0]], t[b[1]])));
    Some(FourFingerRegions {
        grasps: *set,
        margin,
        cone: *cone,
        vertex,
        regions,
        sub_parallelograms,
        min_length: 2.0 * r,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::PlanarModel;
    use crate::geometry::Polygon;
    use crate::regions::certify::{Rng, certify_planar, planar_closure_margin};

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    /// An irregular pentagon in the spirit of Fig. 2.11.
    fn pentagon() -> Polygon {
        Polygon::new(vec![
            v(0.0, 0.0),
            v(0.10, -0.01),
            v(0.13, 0.05),
            v(0.06, 0.10),
            v(-0.02, 0.06),
        ])
        .unwrap()
    }

    fn regions_of(p: &Polygon, idx: [usize; 4]) -> Outcome<FourFingerRegions> {
        let edges = idx.map(|i| p.edge(i).unwrap());
        four_finger_regions(&edges, 0.01).unwrap()
    }

    #[test]
    fn fig_2_11_regions_are_certified() {
        let p = pentagon();
        let mut found = 0;
        for idx in [
            [0, 1, 2, 3],
            [0, 1, 3, 4],
            [0, 2, 3, 4],
            [1, 2, 3, 4],
            [0, 1, 2, 4],
        ] {
            let out = regions_of(&p, idx);
            let Outcome::Regions(r) = out else {
                continue;
            };
            found += 1;
            let cert = certify_planar(&r.regions, PlanarModel::Frictionless, 10_000);
            eprintln!(
                "CERT four-finger edges {idx:?}: {} samples, min margin {:.3e}, regions {:?} of their edges",
                cert.samples,
                cert.min_margin,
                r.regions
                    .map(|g| (g.relative_length() * 1000.0).round() / 1000.0)
            );
            assert!(
                cert.all_closure,
                "edges {idx:?}: {cert:?} regions {:?}",
                r.regions
            );
            for reg in &r.regions {
                assert!(reg.length() >= r.min_length - 1e-12);
            }
            // The sub-parallelograms lie inside the full ones' bounding boxes and the cone
            // separates them: every P34 − P12 corner difference is inside the cone.
            for p12 in r.sub_parallelograms[0] {
                for p34 in r.sub_parallelograms[1] {
                    assert!(r.cone.margin(&(p34 - p12)) >= -1e-9);
                }
            }
        }
        assert!(found >= 2, "only {found} edge quadruples have regions");
    }

    #[test]
    fn membership_is_pairing_independent_and_matches_lp() {
        // Lemma A.1: all pairings describe the same grasp set; the independent LP agrees.
        let p = pentagon();
        let edges = [0, 1, 2, 3].map(|i| p.edge(i).unwrap());
        let sets: Vec<_> = PAIRINGS
            .iter()
            .filter_map(|&pr| FrictionlessGraspSet::new(&edges, pr).unwrap())
            .collect();
        assert_eq!(sets.len(), 3);
        let mut rng = Rng::new(7);
        let (mut fc, mut checked) = (0, 0);
        for _ in 0..400 {
            let s: [f64; 4] = std::array::from_fn(|i| rng.next() * edges[i].length);
            let margins: Vec<f64> = sets.iter().map(|set| set.margin(&s)).collect();
            if margins.iter().any(|m| m.abs() < 1e-6) {
                continue;
            }
            checked += 1;
            let verdicts: Vec<bool> = margins.iter().map(|&m| m > 0.0).collect();
            assert!(
                verdicts.iter().all(|&x| x == verdicts[0]),
                "s={s:?}: {margins:?}"
            );
            let contacts: Vec<_> = (0..4)
                .map(|i| (edges[i].point_at(s[i]), edges[i].normal))
                .collect();
            let lp = planar_closure_margin(&contacts, PlanarModel::Frictionless) > 1e-9;
            assert_eq!(lp, verdicts[0], "s={s:?}: margins {margins:?}");
            fc += usize::from(lp);
        }
        assert!(
            fc > 10 && checked - fc > 10,
            "fc {fc} of {checked}: test must see both"
        );
    }

    #[test]
    fn all_pairings_give_the_same_optimum() {
        // Lemma A.1 for regions: with zero margin every valid pairing yields the same optimum.
        let p = pentagon();
        for idx in [[0, 1, 2, 3], [0, 1, 3, 4], [4, 2, 1, 0]] {
            let edges = idx.map(|i| p.edge(i).unwrap());
            let scale = 1.0;
            let mut optima = Vec::new();
            for pr in PAIRINGS {
                let Some(set) = FrictionlessGraspSet::new(&edges, pr).unwrap() else {
                    continue;
                };
                let Some(c) = set.sector else { continue };
                let best = [c, c.negated()]
                    .iter()
                    .filter_map(|cone| solve_pairing(&edges, &set, cone, 0.0, scale))
                    .map(|r| r.min_length)
                    .fold(0.0, f64::max);
                optima.push(best);
            }
            assert_eq!(optima.len(), 3, "{idx:?}");
            for o in &optima {
                assert!(
                    (o - optima[0]).abs() < 1e-9 * optima[0].max(1e-3),
                    "{idx:?}: {optima:?}"
                );
            }
        }
    }

    #[test]
    fn optimum_is_not_beaten_by_random_regions() {
        let p = pentagon();
        let edges = [0, 1, 2, 3].map(|i| p.edge(i).unwrap());
        let Outcome::Regions(best) = four_finger_regions(&edges, 0.0).unwrap() else {
            panic!("no regions");
        };
        let set = best.grasps;
        let mut rng = Rng::new(11);
        let mut best_random = 0.0f64;
        for _ in 0..20_000 {
            let r = rng.next() * 0.5 * best.min_length * 1.2;
            let t: [f64; 4] =
                std::array::from_fn(|i| r + rng.next() * (edges[i].length - 2.0 * r).max(0.0));
            // All 16 corners force-closure with one sign ⇔ the whole box is (convexity).
            let c = set.sector.unwrap();
            let mut signs = [true, true];
            for k in 0..16 {
                let s: [f64; 4] =
                    std::array::from_fn(|i| t[i] + if k >> i & 1 == 1 { r } else { -r });
                let [p12, p34] = set.pair_points(&s);
                signs[0] &= c.margin(&(p34 - p12)) >= 0.0;
                signs[1] &= c.margin(&(p12 - p34)) >= 0.0;
            }
            if signs[0] || signs[1] {
                best_random = best_random.max(2.0 * r);
            }
        }
        assert!(
            best_random <= best.min_length + 1e-12,
            "random {best_random} > optimum {}",
            best.min_length
        );
        assert!(
            best_random > 0.5 * best.min_length,
            "random search too weak: {best_random} vs {}",
            best.min_length
        );
    }

    #[test]
    fn three_edge_case_on_a_triangle() {
        // §2.3.3: a triangle needs two contacts on one edge.
        let tri = crate::geometry::primitives::regular_polygon(3, 0.05, 0.3).unwrap();
        let e: Vec<_> = tri.edges().collect();
        let out = four_finger_regions(&[e[0], e[0], e[1], e[2]], 0.01).unwrap();
        let Outcome::Regions(r) = out else {
            panic!("{out:?}")
        };
        assert!(
            r.regions[0].s[1] <= r.regions[1].s[0] + 1e-12,
            "disjoint on the shared edge: {:?}",
            r.regions
        );
        let cert = certify_planar(&r.regions, PlanarModel::Frictionless, 10_000);
        assert!(cert.all_closure, "{cert:?}");
    }

    #[test]
    fn degenerate_quadruples_give_reasons() {
        let sq = crate::geometry::primitives::rectangle(0.1, 0.1).unwrap();
        let e: Vec<_> = sq.edges().collect();
        // A rectangle does have frictionless force-closure grasps: the pinwheel.
        let out = four_finger_regions(&[e[0], e[1], e[2], e[3]], 0.01).unwrap();
        let r = out.regions().expect("pinwheel regions");
        let cert = certify_planar(&r.regions, PlanarModel::Frictionless, 10_000);
        assert!(cert.all_closure, "{cert:?}");
        // Normals −y, −y, +x, +y do not positively span the plane.
        let out = four_finger_regions(&[e[0], e[0], e[1], e[2]], 0.0).unwrap();
        assert!(out.reason().is_some(), "{out:?}");
        // Two parallel edges only: every pairing pairs parallel normals.
        let out = four_finger_regions(&[e[0], e[2], e[0], e[2]], 0.0).unwrap();
        assert!(
            matches!(
                out,
                Outcome::NoRegions(NoRegionReason::ParallelNormals { .. })
            ),
            "{out:?}"
        );
        // All on one edge: every pairing pairs parallel normals.
        let out = four_finger_regions(&[e[0], e[0], e[0], e[0]], 0.0).unwrap();
        assert!(
            matches!(
                out,
                Outcome::NoRegions(NoRegionReason::ParallelNormals { .. })
            ),
            "{out:?}"
        );
        assert!(matches!(
            four_finger_regions(&[e[0], e[1], e[2], e[3]], -1.0),
            Err(RegionsError::InvalidMargin { .. })
        ));
    }
}
