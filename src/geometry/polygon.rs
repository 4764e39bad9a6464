//! Planar polygons (thesis §2.3: objects of Fig. 1.1, 2.10–2.12) and polygons with holes
//! (the triangular ring of thesis Fig. 3.6).

use nalgebra::{Vector2, Vector3};

use super::error::GeometryError;
use super::sphere::min_enclosing_sphere;

/// Relative tolerance for polygon validation: lengths below `REL_TOL · scale` (scale = bounding
/// box diagonal) count as zero, areas below `REL_TOL · scale²` as zero.
const REL_TOL: f64 = 1e-12;

/// A directed boundary edge of a planar object, with the material on its left.
///
/// The outward unit normal is the tangent turned clockwise by 90°: it points away from the
/// material, i.e. at a finger touching the edge (the contact-frame z of `docs/architecture.md`). For the outer
/// boundary of a CCW polygon this is the usual outward normal; for a hole it points into the hole.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge2 {
    /// Index of the edge within its boundary listing.
    pub index: usize,
    /// Start point, m, object frame.
    pub p_OA: Vector2<f64>,
    /// End point, m, object frame.
    pub p_OB: Vector2<f64>,
    /// Unit tangent from start to end.
    pub tangent: Vector2<f64>,
    /// Outward unit normal (away from the material).
    pub normal: Vector2<f64>,
    /// Length, m.
    pub length: f64,
}

impl Edge2 {
    #[allow(non_snake_case)]
    fn from_segment(index: usize, p_OA: Vector2<f64>, p_OB: Vector2<f64>) -> Self {
        let d = p_OB - p_OA;
        let length = d.norm();
        let tangent = d / length;
        Self {
            index,
            p_OA,
            p_OB,
            tangent,
            normal: Vector2::new(tangent.y, -tangent.x),
            length,
        }
    }

    /// Point at arc length `s` (m) from the start, `0 ≤ s ≤ length` (not clamped).
    pub fn point_at(&self, s: f64) -> Vector2<f64> {
        self.p_OA + self.tangent * s
    }

    /// Arc-length coordinate of the orthogonal projection of `p` onto the edge's line, m.
    pub fn coordinate_of(&self, p: &Vector2<f64>) -> f64 {
        (p - self.p_OA).dot(&self.tangent)
    }

    /// Midpoint of the edge.
    pub fn midpoint(&self) -> Vector2<f64> {
        0.5 * (self.p_OA + self.p_OB)
    }
}

/// A simple planar polygon with counter-clockwise vertices (convex or not).
///
/// Constructed through [`Polygon::new`], which rejects non-finite coordinates, duplicate
/// consecutive vertices, clockwise or zero-area loops and self-intersections. Edge `i` runs from
/// vertex `i` to vertex `i + 1 (mod n)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<Vector2<f64>>,
    scale: f64,
}

impl Polygon {
    /// Validates and builds a polygon from CCW vertices (m, object frame).
    ///
    /// ```
    /// use graspbench::geometry::Polygon;
    /// use nalgebra::Vector2;
    /// let square = Polygon::new(vec![
    ///     Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0),
    ///     Vector2::new(1.0, 1.0), Vector2::new(0.0, 1.0),
    /// ]).unwrap();
    /// assert!((square.area() - 1.0).abs() < 1e-12);
    /// assert!(square.is_convex());
    /// ```
    pub fn new(vertices: Vec<Vector2<f64>>) -> Result<Self, GeometryError> {
        Self::new_named(vertices, "vertices")
    }

    pub(crate) fn new_named(
        vertices: Vec<Vector2<f64>>,
        field: &'static str,
    ) -> Result<Self, GeometryError> {
        let n = vertices.len();
        if n < 3 {
            return Err(GeometryError::TooFewPoints {
                field,
                count: n,
                required: 3,
            });
        }
        if let Some(index) = vertices
            .iter()
            .position(|v| !(v.x.is_finite() && v.y.is_finite()))
        {
            return Err(GeometryError::NonFinite { field, index });
        }
        let (lo, hi) = bounds(&vertices);
        let scale = (hi - lo).norm();
        for i in 0..n {
            let length = (vertices[(i + 1) % n] - vertices[i]).norm();
            if length <= REL_TOL * scale {
                return Err(GeometryError::DegenerateEdge {
                    field,
                    index: i,
                    length,
                });
            }
        }
        let signed_area = signed_area(&vertices);
        if signed_area <= REL_TOL * scale * scale {
            return Err(GeometryError::NotCounterClockwise { field, signed_area });
        }
        // O(n²) test of non-adjacent edge pairs; polygons here have tens of vertices.
        for i in 0..n {
            for j in (i + 2)..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                if segments_intersect(
                    vertices[i],
                    vertices[(i + 1) % n],
                    vertices[j],
                    vertices[(j + 1) % n],
                ) {
                    return Err(GeometryError::SelfIntersecting {
                        field,
                        first: i,
                        second: j,
                    });
                }
            }
        }
        Ok(Self { vertices, scale })
    }

    /// The vertices, CCW, m.
    pub fn vertices(&self) -> &[Vector2<f64>] {
        &self.vertices
    }

    /// Number of vertices (= number of edges).
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// Always `false`: a valid polygon has at least three vertices.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Edge `i` (from vertex `i` to vertex `i + 1 mod n`), or `None` if out of range.
    pub fn edge(&self, i: usize) -> Option<Edge2> {
        let n = self.len();
        (i < n).then(|| Edge2::from_segment(i, self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// All edges in order, with outward unit normals.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = Edge2> + '_ {
        let n = self.len();
        (0..n).map(move |i| Edge2::from_segment(i, self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// Area, m² (shoelace formula).
    pub fn area(&self) -> f64 {
        signed_area(&self.vertices)
    }

    /// Perimeter, m.
    pub fn perimeter(&self) -> f64 {
        self.edges().map(|e| e.length).sum()
    }

    /// Area centroid, m.
    pub fn centroid(&self) -> Vector2<f64> {
        let n = self.len();
        let o = self.vertices[0];
        let mut c = Vector2::zeros();
        let mut a2 = 0.0;
        for i in 0..n {
            let p = self.vertices[i] - o;
            let q = self.vertices[(i + 1) % n] - o;
            let w = cross(p, q);
            a2 += w;
            c += (p + q) * w;
        }
        o + c / (3.0 * a2)
    }

    /// Whether every interior angle is ≤ π (collinear vertices allowed, within tolerance).
    pub fn is_convex(&self) -> bool {
        let n = self.len();
        let tol = REL_TOL * self.scale * self.scale;
        (0..n).all(|i| {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            let c = self.vertices[(i + 2) % n];
            cross(b - a, c - b) >= -tol
        })
    }

    /// Whether `p` is inside the polygon or on its boundary (within `1e-12 ×` its scale).
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        if self.boundary_distance(p) <= REL_TOL * self.scale {
            return true;
        }
        self.winding_number(p) != 0
    }

    /// Whether `p` is strictly inside (farther than `1e-12 ×` scale from the boundary).
    pub fn contains_strictly(&self, p: &Vector2<f64>) -> bool {
        self.boundary_distance(p) > REL_TOL * self.scale && self.winding_number(p) != 0
    }

    /// Distance from `p` to the nearest boundary point, m.
    pub fn boundary_distance(&self, p: &Vector2<f64>) -> f64 {
        self.edges()
            .map(|e| {
                let s = e.coordinate_of(p).clamp(0.0, e.length);
                (e.point_at(s) - p).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Winding number of the boundary around `p` (Sunday's crossing rule).
    fn winding_number(&self, p: &Vector2<f64>) -> i32 {
        let n = self.len();
        let mut w = 0;
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            if a.y <= p.y {
                if b.y > p.y && cross(b - a, p - a) > 0.0 {
                    w += 1;
                }
            } else if b.y <= p.y && cross(b - a, p - a) < 0.0 {
                w -= 1;
            }
        }
        w
    }

    /// The thesis' "size" in the plane: diameter of the minimum enclosing circle, m.
    pub fn size(&self) -> f64 {
        let pts: Vec<Vector3<f64>> = self
            .vertices
            .iter()
            .map(|v| Vector3::new(v.x, v.y, 0.0))
            .collect();
        2.0 * min_enclosing_sphere(&pts).radius
    }

    /// Bounding-box diagonal, m: the length scale of the validation tolerances.
    pub fn scale(&self) -> f64 {
        self.scale
    }
}

/// A polygon with polygonal holes (e.g. the triangular ring of thesis Fig. 3.6).
///
/// Holes are stored as CCW [`Polygon`]s, strictly inside `outer` and pairwise disjoint. The
/// material boundary is [`boundary_edges`](Self::boundary_edges): the outer edges (CCW), then each
/// hole's edges traversed clockwise, so that every edge has the material on its left and its
/// outward normal pointing away from the material — into the hole for hole edges.
#[derive(Debug, Clone, PartialEq)]
pub struct PolygonWithHoles {
    outer: Polygon,
    holes: Vec<Polygon>,
}

impl PolygonWithHoles {
    /// Validates that every hole lies strictly inside `outer`, outside every other hole, and
    /// that no boundaries cross.
    pub fn new(outer: Polygon, holes: Vec<Polygon>) -> Result<Self, GeometryError> {
        for (h, hole) in holes.iter().enumerate() {
            let inside = hole.vertices().iter().all(|v| outer.contains_strictly(v));
            let crosses = boundaries_cross(&outer, hole);
            let overlaps = holes.iter().enumerate().any(|(g, other)| {
                g != h
                    && (boundaries_cross(hole, other)
                        || hole.vertices().iter().any(|v| other.contains(v))
                        || other.vertices().iter().any(|v| hole.contains(v)))
            });
            if !inside || crosses || overlaps {
                return Err(GeometryError::InvalidHole { hole: h });
            }
        }
        Ok(Self { outer, holes })
    }

    /// The outer boundary.
    pub fn outer(&self) -> &Polygon {
        &self.outer
    }

    /// The holes (each stored CCW).
    pub fn holes(&self) -> &[Polygon] {
        &self.holes
    }

    /// All material boundary edges: outer edges `0..n_outer` (CCW), then each hole's edges in
    /// order, traversed clockwise (from hole vertex `i + 1` to `i`), normals into the hole.
    pub fn boundary_edges(&self) -> Vec<Edge2> {
        let mut edges: Vec<Edge2> = self.outer.edges().collect();
        for hole in &self.holes {
            let n = hole.len();
            for i in 0..n {
                let index = edges.len();
                edges.push(Edge2::from_segment(
                    index,
                    hole.vertices[(i + 1) % n],
                    hole.vertices[i],
                ));
            }
        }
        edges
    }

    /// Material area, m².
    pub fn area(&self) -> f64 {
        self.outer.area() - self.holes.iter().map(Polygon::area).sum::<f64>()
    }

    /// Whether `p` is in the material (closed set: boundaries included).
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        self.outer.contains(p) && self.holes.iter().all(|h| !h.contains_strictly(p))
    }

    /// Size: diameter of the outer boundary's minimum enclosing circle, m.
    pub fn size(&self) -> f64 {
        self.outer.size()
    }
}

fn boundaries_cross(a: &Polygon, b: &Polygon) -> bool {
    a.edges().any(|e| {
        b.edges()
            .any(|f| segments_intersect(e.p_OA, e.p_OB, f.p_OA, f.p_OB))
    })
}

fn bounds(v: &[Vector2<f64>]) -> (Vector2<f64>, Vector2<f64>) {
    v.iter().fold(
        (
            Vector2::repeat(f64::INFINITY),
            Vector2::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    )
}

pub(crate) fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

fn signed_area(v: &[Vector2<f64>]) -> f64 {
    let n = v.len();
    let o = v[0];
    0.5 * (1..n - 1)
        .map(|i| cross(v[i] - o, v[i + 1] - o))
        .sum::<f64>()
}

/// Closed-segment intersection test (touching counts as intersecting).
fn segments_intersect(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>, d: Vector2<f64>) -> bool {
    let d1 = cross(b - a, c - a);
    let d2 = cross(b - a, d - a);
    let d3 = cross(d - c, a - c);
    let d4 = cross(d - c, b - c);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: Vector2<f64>, q: Vector2<f64>, r: Vector2<f64>, o: f64| {
        o == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    fn square() -> Polygon {
        Polygon::new(vec![v(0.0, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(0.0, 1.0)]).unwrap()
    }

    #[test]
    fn rectangle_area_centroid_normals() {
        let p = square();
        assert!((p.area() - 2.0).abs() < 1e-14, "area {}", p.area());
        assert!((p.centroid() - v(1.0, 0.5)).norm() < 1e-14);
        let normals: Vec<_> = p.edges().map(|e| e.normal).collect();
        let expected = [v(0.0, -1.0), v(1.0, 0.0), v(0.0, 1.0), v(-1.0, 0.0)];
        for (i, (n, e)) in normals.iter().zip(expected).enumerate() {
            assert!((n - e).norm() < 1e-15, "edge {i}: {n:?} vs {e:?}");
        }
        assert!((p.size() - 5f64.sqrt()).abs() < 1e-12, "size {}", p.size());
        assert!((p.perimeter() - 6.0).abs() < 1e-14);
    }

    #[test]
    fn nonconvex_and_containment() {
        // An L shape.
        let l = Polygon::new(vec![
            v(0.0, 0.0),
            v(2.0, 0.0),
            v(2.0, 1.0),
            v(1.0, 1.0),
            v(1.0, 2.0),
            v(0.0, 2.0),
        ])
        .unwrap();
        assert!(!l.is_convex());
        assert!((l.area() - 3.0).abs() < 1e-14);
        assert!(l.contains(&v(0.5, 1.5)));
        assert!(!l.contains(&v(1.5, 1.5)));
        assert!(l.contains(&v(1.0, 1.5)), "boundary point counts as inside");
        assert!(!l.contains_strictly(&v(1.0, 1.5)));
        assert!(square().is_convex());
    }

    #[test]
    fn invalid_polygons_are_errors() {
        assert!(matches!(
            Polygon::new(vec![v(0.0, 0.0), v(1.0, 0.0)]),
            Err(GeometryError::TooFewPoints { count: 2, .. })
        ));
        assert!(matches!(
            Polygon::new(vec![v(0.0, 0.0), v(1.0, f64::NAN), v(0.0, 1.0)]),
            Err(GeometryError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            Polygon::new(vec![v(0.0, 0.0), v(0.0, 1.0), v(1.0, 0.0)]),
            Err(GeometryError::NotCounterClockwise { .. })
        ));
        assert!(matches!(
            Polygon::new(vec![v(0.0, 0.0), v(1.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)]),
            Err(GeometryError::DegenerateEdge { index: 1, .. })
        ));
        assert!(matches!(
            Polygon::new(vec![v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0)]),
            Err(GeometryError::NotCounterClockwise { .. })
        ));
        // Bow-tie, with positive net area so only the intersection test catches it.
        let bow = Polygon::new(vec![
            v(0.0, 0.0),
            v(3.0, 0.0),
            v(3.0, 3.0),
            v(2.0, -1.0),
            v(1.0, 3.0),
        ]);
        assert!(
            matches!(bow, Err(GeometryError::SelfIntersecting { .. })),
            "{bow:?}"
        );
    }

    #[test]
    fn ring_edges_point_into_the_hole() {
        let outer =
            Polygon::new(vec![v(-2.0, -2.0), v(2.0, -2.0), v(2.0, 2.0), v(-2.0, 2.0)]).unwrap();
        let hole =
            Polygon::new(vec![v(-1.0, -1.0), v(1.0, -1.0), v(1.0, 1.0), v(-1.0, 1.0)]).unwrap();
        let ring = PolygonWithHoles::new(outer.clone(), vec![hole.clone()]).unwrap();
        assert!((ring.area() - 12.0).abs() < 1e-13);
        let edges = ring.boundary_edges();
        assert_eq!(edges.len(), 8);
        for e in &edges {
            // A point just beyond the edge along its normal must be outside the material,
            // a point just before it inside.
            let m = e.midpoint();
            assert!(!ring.contains(&(m + 1e-3 * e.normal)), "edge {}", e.index);
            assert!(ring.contains(&(m - 1e-3 * e.normal)), "edge {}", e.index);
            assert_eq!(e.index, edges.iter().position(|f| f == e).unwrap());
        }
        assert!(!ring.contains(&v(0.0, 0.0)));
        // A hole sticking out of the outer boundary is rejected.
        let big =
            Polygon::new(vec![v(-3.0, -1.0), v(1.0, -1.0), v(1.0, 1.0), v(-3.0, 1.0)]).unwrap();
        assert!(matches!(
            PolygonWithHoles::new(outer.clone(), vec![big]),
            Err(GeometryError::InvalidHole { hole: 0 })
        ));
        assert!(matches!(
            PolygonWithHoles::new(outer, vec![hole.clone(), hole]),
            Err(GeometryError::InvalidHole { .. })
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Star-shaped polygons: area equals the sum of the fan triangles, containment agrees
        /// with a ray-free fan test, normals are unit and outward.
        #[test]
        fn star_polygons(radii in prop::collection::vec(0.2f64..2.0, 3..12), phase in 0.0f64..6.0) {
            let n = radii.len();
            let pts: Vec<_> = radii.iter().enumerate().map(|(i, r)| {
                let t = phase + std::f64::consts::TAU * i as f64 / n as f64;
                v(r * t.cos(), r * t.sin())
            }).collect();
            let p = Polygon::new(pts.clone()).unwrap();
            let fan: f64 = (0..n).map(|i| 0.5 * cross(pts[i], pts[(i + 1) % n])).sum();
            prop_assert!((p.area() - fan).abs() < 1e-12, "area {} vs fan {}", p.area(), fan);
            for e in p.edges() {
                prop_assert!((e.normal.norm() - 1.0).abs() < 1e-14);
                prop_assert!(!p.contains(&(e.midpoint() + 1e-6 * e.normal)));
            }
            prop_assert!(p.contains(&v(0.0, 0.0)));
        }
    }
}
