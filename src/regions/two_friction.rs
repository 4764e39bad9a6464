//! Two point contacts with friction on two edges (thesis §2.3.3–2.3.4: Cor. 2.3, Lemma 2.3,
//! Algorithm 2.2, Fig. 2.9–2.10).

use nalgebra::{Matrix2, Vector2};

use super::lp::maximize_last;
use super::sector::Sector;
use super::{NoRegionReason, Outcome, RegionsError, friction_half_angle};
use crate::geometry::Edge2;

/// A closed sub-segment `[s[0], s[1]]` (arc length from the edge start, m) of an edge: an
/// independent region of contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeRegion {
    /// The edge.
    pub edge: Edge2,
    /// Arc-length interval on the edge, m, `0 ≤ s[0] ≤ s[1] ≤ edge.length`.
    pub s: [f64; 2],
}

impl EdgeRegion {
    /// Region length, m.
    pub fn length(&self) -> f64 {
        self.s[1] - self.s[0]
    }
    /// Region midpoint (the grasp point of thesis §1.3), m.
    pub fn midpoint(&self) -> Vector2<f64> {
        self.edge.point_at(0.5 * (self.s[0] + self.s[1]))
    }
    /// End points, m.
    pub fn endpoints(&self) -> [Vector2<f64>; 2] {
        [self.edge.point_at(self.s[0]), self.edge.point_at(self.s[1])]
    }
    /// Point at fraction `λ ∈ [0, 1]` of the region.
    pub fn point_at(&self, lambda: f64) -> Vector2<f64> {
        self.edge
            .point_at(self.s[0] + lambda * (self.s[1] - self.s[0]))
    }
    /// Length relative to the whole edge.
    pub fn relative_length(&self) -> f64 {
        self.length() / self.edge.length
    }
}

/// The set of all force-closure grasps with two point contacts with friction on two edges
/// (thesis Lemma 2.3): the two edges and the counter-overlapping sector `C = C₁ ∩ −C₂`.
///
/// By Cor. 2.3, contacts `P₁ ∈ e₁`, `P₂ ∈ e₂` form a force-closure grasp iff the segment `P₁P₂`
/// or `P₂P₁` points strictly into and out of the friction cones `C₁`, `C₂` (forces on the object,
/// about `−nᵢ`): the fingers squeeze (`P₂ − P₁ ∈ int C`) or spread apart (`P₂ − P₁ ∈ −int C`,
/// only possible when each edge faces the other's outside, e.g. inside a hole).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionGraspSet {
    /// The two edges.
    pub edges: [Edge2; 2],
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Friction cone at edge 1 (directions of forces on the object).
    pub cone1: Sector,
    /// Friction cone at edge 2.
    pub cone2: Sector,
    /// Counter-overlapping sector `C₁ ∩ −C₂` (directions of `P₂ − P₁`), `None` if empty.
    pub sector: Option<Sector>,
}

impl FrictionGraspSet {
    /// The grasp set on edges `e1`, `e2` with friction `mu`.
    pub fn new(e1: &Edge2, e2: &Edge2, mu: f64) -> Result<Self, RegionsError> {
        let phi = friction_half_angle(mu, 0.0)?;
        let cone1 = Sector::around(&-e1.normal, phi);
        let cone2 = Sector::around(&-e2.normal, phi);
        Ok(Self {
            edges: [*e1, *e2],
            mu,
            cone1,
            cone2,
            sector: cone1.intersect(&cone2.negated()),
        })
    }

    /// Angular force-closure margin (rad) of the grasp at arc lengths `s1` on edge 1 and `s2` on
    /// edge 2: how far `P₂ − P₁` is inside both friction cones (negative: not force-closure).
    pub fn margin(&self, s1: f64, s2: f64) -> f64 {
        let d = self.edges[1].point_at(s2) - self.edges[0].point_at(s1);
        let squeeze = self.cone1.margin(&d).min(self.cone2.margin(&-d));
        let spread = self.cone1.margin(&-d).min(self.cone2.margin(&d));
        squeeze.max(spread)
    }

    /// Membership: whether the grasp at `(s1, s2)` is force-closure (Cor. 2.3). Points must lie on
    /// the edges (`0 ≤ s ≤ length`); off-edge coordinates are not grasps and return `false`.
    pub fn contains(&self, s1: f64, s2: f64) -> bool {
        let on = |s: f64, e: &Edge2| (0.0..=e.length).contains(&s);
        on(s1, &self.edges[0]) && on(s2, &self.edges[1]) && self.margin(s1, s2) > 0.0
    }
}

/// Optimal independent regions for two point contacts with friction (Algorithm 2.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoFingerRegions {
    /// All force-closure grasps on the two edges.
    pub grasps: FrictionGraspSet,
    /// The angular margin (rad) the construction kept inside each friction cone.
    pub margin: f64,
    /// The sector of the two-sided cone: `±(C₁ ∩ −C₂)` with both cones narrowed by `margin`,
    /// oriented so that `P₂ − P₁ ∈ cone` for every grasp of the regions (`+`: squeeze, `−`:
    /// spread).
    pub cone: Sector,
    /// Vertex `I*` of the optimal two-sided cone `C*(I*, ±C)`, m.
    pub vertex: Vector2<f64>,
    /// The regions cut from the edges by the two-sided cone: `s₁ = e₁ ∩ (I* − C)`,
    /// `s₂ = e₂ ∩ (I* + C)`.
    pub regions: [EdgeRegion; 2],
    /// The optimum: the largest minimum region length over all independent region pairs, m.
    pub min_length: f64,
}

impl TwoFingerRegions {
    /// Alg. 2.2 step 2, the trade-off region: the locus of two-sided-cone vertices `I` for which
    /// the cone `C*(I, ±C)` (this result's oriented `cone`) cuts both edges,
    /// `(e₁ + C) ∩ (e₂ − C)`, as a convex polygon (CCW, m). The unbounded directions are cut off
    /// at `reach` (m) from the edges.
    pub fn tradeoff_region(&self, reach: f64) -> Vec<Vector2<f64>> {
        let (c0, c1) = (self.cone.first_edge(), self.cone.second_edge());
        let [e1, e2] = self.grasps.edges;
        let wedge = |e: &Edge2, s: f64| {
            convex_hull(&[
                e.p_OA,
                e.p_OB,
                e.p_OA + s * reach * c0,
                e.p_OA + s * reach * c1,
                e.p_OB + s * reach * c0,
                e.p_OB + s * reach * c1,
            ])
        };
        clip_convex(&wedge(&e1, 1.0), &wedge(&e2, -1.0))
    }

    /// The grasp points: the region midpoints (thesis §1.3).
    pub fn grasp_points(&self) -> [Vector2<f64>; 2] {
        [self.regions[0].midpoint(), self.regions[1].midpoint()]
    }
}

/// Algorithm 2.2: the independent regions of contact of largest minimum length for two point
/// contacts with friction on edges `e1`, `e2`.
///
/// Every pair `(P₁, P₂) ∈ s₁ × s₂` satisfies Cor. 2.3 with `P₂ − P₁` at least `margin` (rad)
/// inside both friction cones. With `margin = 0` the optimum is the thesis' (closed regions whose extreme
/// grasps are marginal); a small positive margin makes every grasp of the regions strictly
/// force-closure. Regions `s₁, s₂` are independent iff the four end-point
/// differences lie in the sector `C` (the differences of two segments form a parallelogram), iff
/// a two-sided cone `C*(I, ±C)` separates them (Def. 2.7). Maximizing the common half-length `r`
/// of regions centered at `t₁, t₂` is then a 3-variable linear program with 6 constraints —
/// the trade-off of Alg. 2.2 steps 1–3 — solved exactly by enumerating its 20 boundary cases (per orientation of the cone).
/// The vertex `I*` is placed mid-way in the admissible slab of each sector edge, and the regions
/// returned are the cone's cuts of the edges (each at least `min_length` long). O(1).
///
/// Verdicts: identical normals → [`NoRegionReason::ParallelNormals`]; cones that cannot
/// counter-overlap → [`NoRegionReason::FrictionTooSmall`] with the μ needed; counter-overlap but
/// no positive-length regions (edges not facing each other) →
/// [`NoRegionReason::NoIndependentRegions`].
///
/// ```
/// use graspbench::geometry::primitives::rectangle;
/// use graspbench::regions::two_finger_regions;
/// let r = rectangle(0.1, 0.04).unwrap();
/// // Bottom and top edges 0.04 m apart, μ = 0.5: independent segments of length h·μ = 0.02 m
/// // (every segment between them must stay within atan μ of the normal).
/// let out = two_finger_regions(&r.edge(0).unwrap(), &r.edge(2).unwrap(), 0.5, 0.0).unwrap();
/// let regions = out.regions().unwrap();
/// assert!((regions.min_length - 0.02).abs() < 1e-12);
/// ```
pub fn two_finger_regions(
    e1: &Edge2,
    e2: &Edge2,
    mu: f64,
    margin: f64,
) -> Result<Outcome<TwoFingerRegions>, RegionsError> {
    let phi = friction_half_angle(mu, margin)?;
    let grasps = FrictionGraspSet::new(e1, e2, mu)?;
    let (i1, i2) = (e1.index, e2.index);
    // ψ = angle between −n₁ and n₂; the cones counter-overlap iff ψ ≤ 2φ.
    let psi = (-e1.normal).angle(&e2.normal);
    if (std::f64::consts::PI - psi) < 1e-12 {
        return Ok(Outcome::NoRegions(NoRegionReason::ParallelNormals {
            first: i1,
            second: i2,
        }));
    }
    let narrowed = if phi >= 0.0 {
        Sector::around(&-e1.normal, phi).intersect(&Sector::around(&e2.normal, phi))
    } else {
        None
    };
    let Some(cone) = narrowed else {
        let needed = 0.5 * psi + margin;
        return Ok(Outcome::NoRegions(NoRegionReason::FrictionTooSmall {
            first: i1,
            second: i2,
            required_mu: if needed < std::f64::consts::FRAC_PI_2 {
                needed.tan()
            } else {
                f64::INFINITY
            },
            mu,
        }));
    };
    let best = [cone, cone.negated()]
        .iter()
        .filter_map(|c| solve_sense(e1, e2, c))
        .max_by(|x, y| x.2.total_cmp(&y.2));
    let scale = e1.length + e2.length + (e2.p_OA - e1.p_OA).norm();
    let Some((cone, [t1, t2], r)) = best else {
        return Ok(Outcome::NoRegions(NoRegionReason::NoIndependentRegions));
    };
    if r <= 1e-9 * scale {
        return Ok(Outcome::NoRegions(NoRegionReason::NoIndependentRegions));
    }
    let (a, b) = cone.inward_normals();
    // Vertex: for each sector edge normal n, n·I anywhere in [max over s1 of n·p, min over s2 of
    // n·q]; take the middle.
    let mid = |n: &Vector2<f64>| {
        let hi1 = n.dot(&e1.point_at(t1)) + n.dot(&e1.tangent).abs() * r;
        let lo2 = n.dot(&e2.point_at(t2)) - n.dot(&e2.tangent).abs() * r;
        0.5 * (hi1 + lo2)
    };
    let m = Matrix2::new(a.x, a.y, b.x, b.y);
    let rhs = Vector2::new(mid(&a), mid(&b));
    let vertex = m
        .try_inverse()
        .map(|inv| inv * rhs)
        .unwrap_or_else(|| 0.5 * (e1.point_at(t1) + e2.point_at(t2)));
    let cut = |e: &Edge2, sign: f64, t: f64| {
        // Points p = A + s τ with sign·n·(p − I) ≤ 0 for n ∈ {a, b} (sign −1: p ∈ I + C).
        let (mut lo, mut hi) = (0.0f64, e.length);
        for n in [a, b] {
            let k = sign * n.dot(&e.tangent);
            let c = sign * n.dot(&(vertex - e.p_OA));
            if k > 1e-15 {
                hi = hi.min(c / k);
            } else if k < -1e-15 {
                lo = lo.max(c / k);
            }
        }
        // The cut always contains the optimal balanced region; guard against rounding.
        EdgeRegion {
            edge: *e,
            s: [lo.min(t - r).max(0.0), hi.max(t + r).min(e.length)],
        }
    };
    let regions = [cut(e1, 1.0, t1), cut(e2, -1.0, t2)];
    Ok(Outcome::Regions(TwoFingerRegions {
        grasps,
        margin,
        cone,
        vertex,
        regions,
        min_length: 2.0 * r,
    }))
}

/// The program of [`two_finger_regions`] for one orientation of the sector: `(cone, centers, r)`.
fn solve_sense(e1: &Edge2, e2: &Edge2, cone: &Sector) -> Option<(Sector, [f64; 2], f64)> {
    let (a, b) = cone.inward_normals();
    let d12 = e2.p_OA - e1.p_OA;
    // x = (t1, t2, r); constraints g·x ≤ h.
    // No `r ≥ 0` row: a non-positive optimum is reported as "no regions".
    let mut g = [[0.0; 3]; 6];
    let mut h = [0.0; 6];
    for (k, n) in [a, b].iter().enumerate() {
        let (k1, k2) = (n.dot(&e1.tangent), n.dot(&e2.tangent));
        g[k] = [k1, -k2, k1.abs() + k2.abs()];
        h[k] = n.dot(&d12);
    }
    g[2] = [-1.0, 0.0, 1.0];
    g[3] = [1.0, 0.0, 1.0];
    h[3] = e1.length;
    g[4] = [0.0, -1.0, 1.0];
    g[5] = [0.0, 1.0, 1.0];
    h[5] = e2.length;
    let scale = e1.length + e2.length + d12.norm();
    let x = maximize_last(&g, &h, 1e-12 * scale)?;
    Some((*cone, [x[0], x[1]], x[2]))
}

/// Convex hull (Andrew's monotone chain), CCW, collinear points dropped.
fn convex_hull(pts: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Vector2<f64>> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        for q in p.iter() {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(*q);
        }
        hull.pop();
        if pass == 0 {
            p.reverse();
        }
    }
    hull
}

/// Intersection of two convex CCW polygons (Sutherland–Hodgman).
fn clip_convex(subject: &[Vector2<f64>], clip: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let mut out = subject.to_vec();
    let n = clip.len();
    for i in 0..n {
        if out.is_empty() {
            break;
        }
        let (a, b) = (clip[i], clip[(i + 1) % n]);
        let side = |p: &Vector2<f64>| (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
        let input = std::mem::take(&mut out);
        for j in 0..input.len() {
            let (p, q) = (input[j], input[(j + 1) % input.len()]);
            let (sp, sq) = (side(&p), side(&q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                out.push(p + (q - p) * (sp / (sp - sq)));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polygon;
    use crate::regions::certify::{certify_planar, planar_lp_optimum};
    use proptest::prelude::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    /// Brute force over a grid of sub-segment pairs: the largest minimum length of a pair whose
    /// four end-point differences lie in the closed sector.
    fn brute_force(e1: &Edge2, e2: &Edge2, cone: &Sector, n: usize) -> f64 {
        let (a, b) = cone.inward_normals();
        let g1: Vec<f64> = (0..n)
            .map(|i| e1.length * i as f64 / (n - 1) as f64)
            .collect();
        let g2: Vec<f64> = (0..n)
            .map(|i| e2.length * i as f64 / (n - 1) as f64)
            .collect();
        let tol = 1e-12 * (e1.length + e2.length);
        let ok = |s1: f64, s2: f64| {
            let d = e2.point_at(s2) - e1.point_at(s1);
            a.dot(&d) >= -tol && b.dot(&d) >= -tol
        };
        let mut best = 0.0f64;
        for i0 in 0..n {
            for i1 in i0..n {
                let l1 = g1[i1] - g1[i0];
                if l1 <= best {
                    continue;
                }
                for j0 in 0..n {
                    for j1 in j0..n {
                        let l = l1.min(g2[j1] - g2[j0]);
                        if l > best
                            && ok(g1[i0], g2[j0])
                            && ok(g1[i0], g2[j1])
                            && ok(g1[i1], g2[j0])
                            && ok(g1[i1], g2[j1])
                        {
                            best = l;
                        }
                    }
                }
            }
        }
        best
    }

    fn edge(a: Vector2<f64>, b: Vector2<f64>, index: usize) -> Edge2 {
        // Through a triangle with the third vertex far on the material side.
        let t = (b - a).normalize();
        let c = 0.5 * (a + b) + Vector2::new(-t.y, t.x);
        let mut e = Polygon::new(vec![a, b, c]).unwrap().edge(0).unwrap();
        e.index = index;
        e
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        /// Alg. 2.2's optimum equals a brute-force search over a grid of segment pairs (within
        /// the grid spacing), and Clarabel's solution of the same program.
        #[test]
        fn algorithm_2_2_matches_brute_force(
            a1 in (-1.0f64..1.0, -1.0f64..1.0), a2 in (-1.0f64..1.0, -1.0f64..1.0),
            ang1 in 0.0f64..std::f64::consts::TAU, ang2 in 0.0f64..std::f64::consts::TAU, l1 in 0.2f64..1.5, l2 in 0.2f64..1.5,
            mu in 0.1f64..1.5,
        ) {
            let p1 = v(a1.0, a1.1);
            let p2 = v(a2.0, a2.1);
            let e1 = edge(p1, p1 + l1 * v(ang1.cos(), ang1.sin()), 0);
            let e2 = edge(p2, p2 + l2 * v(ang2.cos(), ang2.sin()), 1);
            let out = two_finger_regions(&e1, &e2, mu, 0.0).unwrap();
            let n = 41;
            let h = l1.max(l2) / (n - 1) as f64;
            let reference = planar_lp_optimum(&e1, &e2, mu);
            match &out {
                Outcome::Regions(r) => {
                    let bf = brute_force(&e1, &e2, &r.cone, n);
                    prop_assert!(bf <= r.min_length + 1e-9, "brute {} > optimum {}", bf, r.min_length);
                    prop_assert!(bf >= r.min_length - 2.0 * h - 1e-9, "brute {} ≪ optimum {} (h {})", bf, r.min_length, h);
                    prop_assert!((reference - r.min_length).abs() < 1e-6, "clarabel {} vs {}", reference, r.min_length);
                    prop_assert!(r.regions[0].length() >= r.min_length - 1e-12);
                    prop_assert!(r.regions[1].length() >= r.min_length - 1e-12);
                    // Independence of the returned cuts: all four end-point differences in C.
                    for p in r.regions[0].endpoints() {
                        for q in r.regions[1].endpoints() {
                            prop_assert!(r.cone.margin(&(q - p)) >= -1e-9, "margin {}", r.cone.margin(&(q - p)));
                        }
                    }
                }
                Outcome::NoRegions(reason) => {
                    if let Some(cone) = Sector::around(&-e1.normal, mu.atan())
                        .intersect(&Sector::around(&e2.normal, mu.atan())) {
                        let bf = brute_force(&e1, &e2, &cone, n).max(brute_force(&e1, &e2, &cone.negated(), n));
                        prop_assert!(bf < 2.0 * h, "no regions ({:?}) but brute force finds {}", reason, bf);
                    }
                    prop_assert!(reference < 1e-6, "clarabel finds {} but verdict {:?}", reference, reason);
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        /// The same comparison on edges that roughly face each other, so that regions exist in
        /// most cases (the generic test above mostly exercises verdicts).
        #[test]
        fn algorithm_2_2_matches_brute_force_facing(
            a1 in (-1.0f64..1.0, -1.0f64..1.0), ang in 0.0f64..std::f64::consts::TAU, tilt in -0.6f64..0.6,
            shift in -0.8f64..0.8, gap in 0.2f64..1.5, l1 in 0.2f64..1.5, l2 in 0.2f64..1.5,
            mu in 0.1f64..1.2,
        ) {
            let p1 = v(a1.0, a1.1);
            let t1 = v(ang.cos(), ang.sin());
            let inward = v(-t1.y, t1.x);
            let e1 = edge(p1, p1 + l1 * t1, 0);
            let start = p1 + (shift + l2) * t1 + gap * inward;
            let t2 = -v((ang + tilt).cos(), (ang + tilt).sin());
            let e2 = edge(start, start + l2 * t2, 1);
            let out = two_finger_regions(&e1, &e2, mu, 0.0).unwrap();
            let n = 41;
            let h = l1.max(l2) / (n - 1) as f64;
            let reference = planar_lp_optimum(&e1, &e2, mu);
            match &out {
                Outcome::Regions(r) => {
                    let bf = brute_force(&e1, &e2, &r.cone, n);
                    prop_assert!(bf <= r.min_length + 1e-9, "brute {} > optimum {}", bf, r.min_length);
                    prop_assert!(bf >= r.min_length - 2.0 * h - 1e-9, "brute {} ≪ optimum {} (h {})", bf, r.min_length, h);
                    prop_assert!((reference - r.min_length).abs() < 1e-6, "clarabel {} vs {}", reference, r.min_length);
                }
                Outcome::NoRegions(reason) => {
                    prop_assert!(reference < 1e-6, "clarabel finds {} but verdict {:?}", reference, reason);
                    if tilt.abs() < 1e-3 && shift < l1 - 0.05 && shift + l2 > 0.05 {
                        prop_assert!(false, "parallel facing overlapping edges must have regions: {:?}", reason);
                    }
                }
            }
        }
    }

    #[test]
    fn certified_on_thesis_like_examples() {
        // Fig. 1.1 / 2.10: two non-parallel edges of a quadrilateral, μ = 0.3 … 0.8.
        let quad = Polygon::new(vec![
            v(0.0, 0.0),
            v(0.12, 0.01),
            v(0.10, 0.08),
            v(0.02, 0.06),
        ])
        .unwrap();
        for mu in [0.3, 0.5, 0.8] {
            let e1 = quad.edge(0).unwrap();
            let e2 = quad.edge(2).unwrap();
            let out = two_finger_regions(&e1, &e2, mu, 0.02).unwrap();
            let r = out.regions().unwrap_or_else(|| panic!("μ={mu}: {out:?}"));
            // The vertex of the two-sided cone lies between the edges (inside the object).
            assert!(quad.contains(&r.vertex), "μ={mu}: vertex {:?}", r.vertex);
            let report = certify_planar(
                &[r.regions[0], r.regions[1]],
                crate::contact::PlanarModel::Friction { mu },
                10_000,
            );
            assert!(report.all_closure, "μ={mu}: {report:?}");
            eprintln!(
                "CERT two-finger μ={mu}: {} samples, min margin {:.3e}, regions {:.3}/{:.3} of their edges",
                report.samples,
                report.min_margin,
                r.regions[0].relative_length(),
                r.regions[1].relative_length()
            );
            assert!(report.min_margin > 0.0);
            assert!(
                r.regions[0].relative_length() > 0.05 && r.regions[1].relative_length() > 0.05,
                "μ={mu}: {:?}",
                r.regions
            );
        }
    }

    #[test]
    fn tradeoff_region_contains_the_optimal_vertex() {
        let quad = Polygon::new(vec![
            v(0.0, 0.0),
            v(0.12, 0.01),
            v(0.10, 0.08),
            v(0.02, 0.06),
        ])
        .unwrap();
        let out =
            two_finger_regions(&quad.edge(0).unwrap(), &quad.edge(2).unwrap(), 0.4, 0.0).unwrap();
        let r = out.regions().unwrap();
        let region = r.tradeoff_region(1.0);
        assert!(region.len() >= 3, "{region:?}");
        let poly = Polygon::new(region.clone()).unwrap();
        assert!(
            poly.contains(&r.vertex),
            "I* = {:?} outside {region:?}",
            r.vertex
        );
        // Definition check on a grid: inside ⇔ the cone from I cuts both edges.
        let (a, b) = r.cone.inward_normals();
        let cuts = |i: &Vector2<f64>, e: &Edge2, s: f64| {
            (0..=200).any(|k| {
                let d = s * (e.point_at(e.length * k as f64 / 200.0) - i);
                a.dot(&d) >= 0.0 && b.dot(&d) >= 0.0
            })
        };
        let [e1, e2] = r.grasps.edges;
        for gx in 0..=20 {
            for gy in 0..=20 {
                let i = v(-0.05 + 0.01 * gx as f64, -0.05 + 0.01 * gy as f64);
                if poly.boundary_distance(&i) < 2e-3 {
                    continue;
                }
                assert_eq!(
                    poly.contains(&i),
                    cuts(&i, &e1, -1.0) && cuts(&i, &e2, 1.0),
                    "I = {i:?}"
                );
            }
        }
    }

    #[test]
    fn parallel_facing_edges_closed_form() {
        // Facing parallel edges at distance h: regions of length h·μ (the segments may shear by
        // at most h·tan φ), limited by the edges' overlap.
        for (h, mu, w) in [(0.04, 0.5, 0.1), (0.1, 0.3, 0.2), (0.05, 1.0, 0.03)] {
            let r = crate::geometry::primitives::rectangle(w, h).unwrap();
            let out =
                two_finger_regions(&r.edge(0).unwrap(), &r.edge(2).unwrap(), mu, 0.0).unwrap();
            let got = out.regions().unwrap().min_length;
            let expected = (h * mu).min(w);
            assert!(
                (got - expected).abs() < 1e-12,
                "h={h} μ={mu} w={w}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn larger_friction_gives_larger_regions() {
        let quad = Polygon::new(vec![
            v(0.0, 0.0),
            v(0.12, 0.01),
            v(0.10, 0.08),
            v(0.02, 0.06),
        ])
        .unwrap();
        let (e1, e2) = (quad.edge(0).unwrap(), quad.edge(2).unwrap());
        let mut last = 0.0;
        for mu in [0.2, 0.3, 0.5, 0.8, 1.2] {
            let l = match two_finger_regions(&e1, &e2, mu, 0.0).unwrap() {
                Outcome::Regions(r) => r.min_length,
                Outcome::NoRegions(_) => 0.0,
            };
            assert!(l >= last - 1e-15, "μ={mu}: {l} < {last}");
            last = l;
        }
        assert!(last > 0.0);
    }

    #[test]
    fn membership_agrees_with_independent_checker() {
        let quad = Polygon::new(vec![
            v(0.0, 0.0),
            v(0.12, 0.01),
            v(0.10, 0.08),
            v(0.02, 0.06),
        ])
        .unwrap();
        let (e1, e2) = (quad.edge(0).unwrap(), quad.edge(2).unwrap());
        let set = FrictionGraspSet::new(&e1, &e2, 0.4).unwrap();
        let mut disagreements = 0;
        for i in 0..=30 {
            for j in 0..=30 {
                let (s1, s2) = (e1.length * i as f64 / 30.0, e2.length * j as f64 / 30.0);
                let m = set.margin(s1, s2);
                if m.abs() < 1e-6 {
                    continue; // marginal grasps: either answer is right to rounding
                }
                let lp = crate::regions::certify::planar_closure_margin(
                    &[(e1.point_at(s1), e1.normal), (e2.point_at(s2), e2.normal)],
                    crate::contact::PlanarModel::Friction { mu: 0.4 },
                ) > 1e-9;
                if lp != set.contains(s1, s2) {
                    disagreements += 1;
                }
            }
        }
        assert_eq!(disagreements, 0);
    }

    #[test]
    fn degenerate_pairs_give_reasons() {
        let sq = crate::geometry::primitives::rectangle(0.1, 0.1).unwrap();
        let e0 = sq.edge(0).unwrap();
        // Same edge: identical normals.
        assert!(matches!(
            two_finger_regions(&e0, &e0, 0.5, 0.0).unwrap(),
            Outcome::NoRegions(NoRegionReason::ParallelNormals { .. })
        ));
        // Adjacent (perpendicular) edges: ψ = π/2, need μ > tan(π/4) = 1.
        match two_finger_regions(&e0, &sq.edge(1).unwrap(), 0.9, 0.0).unwrap() {
            Outcome::NoRegions(NoRegionReason::FrictionTooSmall { required_mu, .. }) => {
                assert!((required_mu - 1.0).abs() < 1e-12, "{required_mu}")
            }
            other => panic!("{other:?}"),
        }
        // μ = 1.2 on adjacent edges: regions exist near the corner.
        assert!(
            two_finger_regions(&e0, &sq.edge(1).unwrap(), 1.2, 0.0)
                .unwrap()
                .regions()
                .is_some()
        );
        // Opposite edges offset so they do not face each other, μ = 0: no regions.
        let a = edge(v(0.0, 0.0), v(1.0, 0.0), 0);
        let b = edge(v(3.0, 1.0), v(2.0, 1.0), 1);
        assert!(matches!(
            two_finger_regions(&a, &b, 0.1, 0.0).unwrap(),
            Outcome::NoRegions(NoRegionReason::NoIndependentRegions)
        ));
        assert!(matches!(
            two_finger_regions(&a, &b, -0.1, 0.0),
            Err(RegionsError::InvalidFriction { .. })
        ));
        assert!(matches!(
            two_finger_regions(&a, &b, 0.5, f64::NAN),
            Err(RegionsError::InvalidMargin { .. })
        ));
    }
}
