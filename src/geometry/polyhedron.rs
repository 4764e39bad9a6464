//! Convex polyhedra with planar convex faces (thesis §2.4: the objects of Fig. 2.15, 2.17).

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Vector2, Vector3};
use parry3d_f64::math::Vector as PVector;

use super::error::GeometryError;
use super::polygon::Polygon;
use super::sphere::{Sphere, min_enclosing_sphere};

/// Hull triangles are merged into one face when all their vertices lie within
/// `MERGE_TOL · size` of the plane of the face's seed (largest) triangle.
pub const MERGE_TOL: f64 = 1e-9;
/// Points closer than `WELD_TOL ·` (bounding-box diagonal of the input) are one vertex: before
/// the hull, [`Polyhedron::from_points`] moves each such point onto the first point of its
/// cluster. Scanned and exported meshes repeat a corner once per triangle with rounding noise
/// (1e-13 m on a 4 cm part); welded, they give the hull of the clean corners. 1e-9 is the
/// dimension tolerance of the same function, and far above double rounding (≈ 1e-16).
pub const WELD_TOL: f64 = 1e-9;
/// Validation tolerance, relative to size: a face vertex may be `PLANARITY_TOL · size` off the
/// face plane, and a vertex of the solid that far outside any face plane.
pub const PLANARITY_TOL: f64 = 1e-8;
/// A face with area below `AREA_TOL · size²` is degenerate.
pub const AREA_TOL: f64 = 1e-12;

/// A right-handed orthonormal frame on a face: origin at the face centroid, `normal` the outward
/// unit normal, `u` along the face's first edge, `v = normal × u`.
///
/// Maps face-local 2D coordinates `(x, y)` to `origin + x·u + y·v` and back; a polygon that is
/// CCW in face coordinates is CCW seen from outside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceFrame {
    /// Origin (face area centroid), m, object frame.
    pub origin: Vector3<f64>,
    /// First in-plane unit axis.
    pub u: Vector3<f64>,
    /// Second in-plane unit axis, `normal × u`.
    pub v: Vector3<f64>,
    /// Outward unit normal, `u × v`.
    pub normal: Vector3<f64>,
}

impl FaceFrame {
    /// Face-local 2D coordinates (m) → point in the object frame.
    pub fn to_3d(&self, q: &Vector2<f64>) -> Vector3<f64> {
        self.origin + q.x * self.u + q.y * self.v
    }

    /// Point in the object frame → face-local 2D coordinates of its orthogonal projection, m.
    pub fn to_2d(&self, p: &Vector3<f64>) -> Vector2<f64> {
        let d = p - self.origin;
        Vector2::new(d.dot(&self.u), d.dot(&self.v))
    }
}

/// A planar convex face of a [`Polyhedron`].
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    vertices: Vec<usize>,
    normal: Vector3<f64>,
    offset: f64,
    centroid: Vector3<f64>,
    area: f64,
    frame: FaceFrame,
    polygon: Polygon,
    name: Option<String>,
}

impl Face {
    /// Vertex indices, CCW seen from outside.
    pub fn vertices(&self) -> &[usize] {
        &self.vertices
    }
    /// Outward unit normal.
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }
    /// Plane offset `d` (m): the face plane is `{x : normal·x = d}`.
    pub fn offset(&self) -> f64 {
        self.offset
    }
    /// Area centroid, m.
    pub fn centroid(&self) -> Vector3<f64> {
        self.centroid
    }
    /// Area, m².
    pub fn area(&self) -> f64 {
        self.area
    }
    /// Face-local frame (origin at the centroid).
    pub fn frame(&self) -> &FaceFrame {
        &self.frame
    }
    /// The face as a CCW polygon in face-local coordinates ([`FaceFrame::to_2d`]).
    pub fn polygon(&self) -> &Polygon {
        &self.polygon
    }
    /// The face's name, for primitives (see [`super::primitives`]).
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }
    /// Signed distance of `p` from the face plane, m (positive outside).
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        self.normal.dot(p) - self.offset
    }
}

/// An edge of a [`Polyhedron`]: two vertices and the two faces it separates.
///
/// The edge runs `vertices[0] → vertices[1]` CCW in `faces[0]` (and the other way in `faces[1]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PolyhedronEdge {
    /// End vertices.
    pub vertices: [usize; 2],
    /// Adjacent faces.
    pub faces: [usize; 2],
}

/// Mass properties of the uniform-density solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Volume, m³.
    pub volume: f64,
    /// Center of mass, m, object frame.
    pub centroid: Vector3<f64>,
    /// Inertia tensor about the centroid, per unit density, m⁵ (multiply by ρ in kg/m³).
    pub unit_inertia: Matrix3<f64>,
}

impl MassProperties {
    /// Mass for a density in kg/m³.
    pub fn mass(&self, density: f64) -> f64 {
        density * self.volume
    }
    /// Inertia tensor about the centroid (kg·m², object-frame axes) for a density in kg/m³.
    pub fn inertia(&self, density: f64) -> Matrix3<f64> {
        density * self.unit_inertia
    }
}

/// A triangle mesh for rendering: face fans, outward (CCW) winding.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, m.
    pub vertices: Vec<Vector3<f64>>,
    /// Triangles as vertex-index triples, CCW seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// For each triangle, the index of the polyhedron face it belongs to.
    pub face_of_triangle: Vec<usize>,
}

/// A convex polyhedron with planar convex faces, outward normals and stable face indices.
///
/// Build one from points ([`Polyhedron::from_points`]), from an explicit face list
/// ([`Polyhedron::from_faces`]) or with a [`super::primitives`] constructor.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyhedron {
    vertices: Vec<Vector3<f64>>,
    faces: Vec<Face>,
    edges: Vec<PolyhedronEdge>,
    mass: MassProperties,
    sphere: Sphere,
}

impl Polyhedron {
    /// The convex hull of `points` (m), with coplanar hull triangles merged into faces.
    ///
    /// Points within [`WELD_TOL`]` ·` (bounding-box diagonal) of each other are welded first
    /// (a noisy mesh that repeats its corners gives the hull of the clean corners); an input
    /// without such near-duplicates reaches the hull unchanged.
    ///
    /// Uses parry's quickhull (`parry3d_f64::transformation::try_convex_hull`). Adjacent hull
    /// triangles are merged when their vertices lie within [`MERGE_TOL`]` · size` of the plane of
    /// the face's largest triangle; points on hull edges or inside faces are dropped (a vertex
    /// is kept only if at least three faces meet at it). Face order follows parry's output and is
    /// deterministic for a given input, but not meaningful; primitives name their faces.
    ///
    /// Errors: fewer than 4 points, a non-finite coordinate, points spanning fewer than 3
    /// dimensions (within `1e-9 ×` their bounding-box diagonal), or a degenerate hull face.
    ///
    /// ```
    /// use graspbench::geometry::Polyhedron;
    /// use nalgebra::Vector3;
    /// let mut pts = vec![];
    /// for i in 0..8 {
    ///     pts.push(Vector3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64));
    /// }
    /// pts.push(Vector3::new(0.5, 0.5, 0.5)); // interior point: dropped
    /// let cube = Polyhedron::from_points(&pts).unwrap();
    /// assert_eq!((cube.vertices().len(), cube.faces().len(), cube.edges().len()), (8, 6, 12));
    /// assert!((cube.volume() - 1.0).abs() < 1e-12);
    /// ```
    pub fn from_points(points: &[Vector3<f64>]) -> Result<Self, GeometryError> {
        const FIELD: &str = "points";
        if points.len() < 4 {
            return Err(GeometryError::TooFewPoints {
                field: FIELD,
                count: points.len(),
                required: 4,
            });
        }
        if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(GeometryError::NonFinite {
                field: FIELD,
                index,
            });
        }
        check_dimension(points, FIELD)?;
        let input: Vec<PVector> = weld(points)
            .iter()
            .map(|p| PVector::new(p.x, p.y, p.z))
            .collect();
        let (hv, tris) = parry3d_f64::transformation::try_convex_hull(&input).map_err(|e| {
            GeometryError::HullFailed {
                reason: format!("{e:?}"),
            }
        })?;
        let hv: Vec<Vector3<f64>> = hv.iter().map(|p| Vector3::new(p.x, p.y, p.z)).collect();
        let size = 2.0 * min_enclosing_sphere(&hv).radius;
        let loops = merge_coplanar(&hv, &tris, MERGE_TOL * size)?;
        // Keep only vertices where ≥ 3 faces meet; drop them from the loops they appear in.
        let mut incidence = vec![0usize; hv.len()];
        for l in &loops {
            for &i in l {
                incidence[i] += 1;
            }
        }
        let mut remap = vec![usize::MAX; hv.len()];
        let mut vertices = Vec::new();
        for (i, &c) in incidence.iter().enumerate() {
            if c >= 3 {
                remap[i] = vertices.len();
                vertices.push(hv[i]);
            }
        }
        let faces: Vec<Vec<usize>> = loops
            .iter()
            .map(|l| {
                l.iter()
                    .filter(|&&i| remap[i] != usize::MAX)
                    .map(|&i| remap[i])
                    .collect()
            })
            .collect();
        Self::from_faces(vertices, faces, None)
    }

    /// Builds and validates a convex polyhedron from vertices (m) and face loops (vertex indices,
    /// CCW seen from outside), with optional unique face names.
    ///
    /// Validates: finite vertices; every face has ≥ 3 distinct in-range indices, is planar
    /// (within [`PLANARITY_TOL`]` · size`), convex, and has area above [`AREA_TOL`]` · size²`;
    /// every directed edge is matched by exactly one opposite edge (closed 2-manifold); every
    /// vertex lies on the inner side of every face plane (convex solid, outward normals).
    pub fn from_faces(
        vertices: Vec<Vector3<f64>>,
        faces: Vec<Vec<usize>>,
        names: Option<Vec<String>>,
    ) -> Result<Self, GeometryError> {
        if vertices.len() < 4 {
            return Err(GeometryError::TooFewPoints {
                field: "vertices",
                count: vertices.len(),
                required: 4,
            });
        }
        if let Some(index) = vertices
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(GeometryError::NonFinite {
                field: "vertices",
                index,
            });
        }
        if faces.len() < 4 {
            return Err(GeometryError::TooFewPoints {
                field: "faces",
                count: faces.len(),
                required: 4,
            });
        }
        if let Some(names) = &names {
            if names.len() != faces.len() {
                return Err(GeometryError::BadFaceNames {
                    reason: format!("{} names for {} faces", names.len(), faces.len()),
                });
            }
            for (i, n) in names.iter().enumerate() {
                if names[..i].contains(n) {
                    return Err(GeometryError::BadFaceNames {
                        reason: format!("name {n:?} repeated"),
                    });
                }
            }
        }
        let sphere = min_enclosing_sphere(&vertices);
        let size = 2.0 * sphere.radius;
        let mut built = Vec::with_capacity(faces.len());
        for (f, lp) in faces.iter().enumerate() {
            let name = names.as_ref().map(|n| n[f].clone());
            built.push(build_face(&vertices, f, lp, name, size)?);
        }
        // Closed 2-manifold: each directed edge once, its reverse exactly once elsewhere.
        let mut directed: HashMap<(usize, usize), usize> = HashMap::new();
        for (f, face) in built.iter().enumerate() {
            let n = face.vertices.len();
            for k in 0..n {
                let (a, b) = (face.vertices[k], face.vertices[(k + 1) % n]);
                if directed.insert((a, b), f).is_some() {
                    return Err(GeometryError::NotClosed { face: f, a, b });
                }
            }
        }
        let mut edges = Vec::with_capacity(directed.len() / 2);
        for (f, face) in built.iter().enumerate() {
            let n = face.vertices.len();
            for k in 0..n {
                let (a, b) = (face.vertices[k], face.vertices[(k + 1) % n]);
                let Some(&g) = directed.get(&(b, a)) else {
                    return Err(GeometryError::NotClosed { face: f, a, b });
                };
                if a < b {
                    edges.push(PolyhedronEdge {
                        vertices: [a, b],
                        faces: [f, g],
                    });
                }
            }
        }
        for (f, face) in built.iter().enumerate() {
            for (vertex, p) in vertices.iter().enumerate() {
                let distance = face.signed_distance(p);
                if distance > PLANARITY_TOL * size {
                    return Err(GeometryError::NotConvex {
                        face: f,
                        vertex,
                        distance,
                    });
                }
            }
        }
        let mass = mass_properties(&vertices, &built);
        Ok(Self {
            vertices,
            faces: built,
            edges,
            mass,
            sphere,
        })
    }

    /// Vertices, m, object frame.
    pub fn vertices(&self) -> &[Vector3<f64>] {
        &self.vertices
    }
    /// Faces, by stable index.
    pub fn faces(&self) -> &[Face] {
        &self.faces
    }
    /// Face `i`, or `None` if out of range.
    pub fn face(&self, i: usize) -> Option<&Face> {
        self.faces.get(i)
    }
    /// Index of the face with the given name (primitives; see [`super::primitives`]).
    pub fn face_by_name(&self, name: &str) -> Option<usize> {
        self.faces.iter().position(|f| f.name() == Some(name))
    }
    /// Edges: vertex pairs with their two adjacent faces.
    pub fn edges(&self) -> &[PolyhedronEdge] {
        &self.edges
    }
    /// The thesis' "size": diameter of the minimum enclosing (circumscribed) sphere, m,
    /// computed exactly by Welzl's algorithm ([`super::min_enclosing_sphere`]); rigid-motion
    /// invariant.
    pub fn size(&self) -> f64 {
        2.0 * self.sphere.radius
    }
    /// The minimum enclosing sphere.
    pub fn bounding_sphere(&self) -> Sphere {
        self.sphere
    }
    /// Volume, m³.
    pub fn volume(&self) -> f64 {
        self.mass.volume
    }
    /// Center of mass of the uniform solid, m.
    pub fn centroid(&self) -> Vector3<f64> {
        self.mass.centroid
    }
    /// Volume, centroid and unit-density inertia tensor.
    pub fn mass_properties(&self) -> MassProperties {
        self.mass
    }

    /// Support point: index and position of a vertex maximizing `direction · p`.
    pub fn support(&self, direction: &Vector3<f64>) -> (usize, Vector3<f64>) {
        let mut best = (0, f64::NEG_INFINITY);
        for (i, p) in self.vertices.iter().enumerate() {
            let s = direction.dot(p);
            if s > best.1 {
                best = (i, s);
            }
        }
        (best.0, self.vertices[best.0])
    }

    /// Whether `p` is inside or on the boundary (within [`PLANARITY_TOL`]` · size`).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        let tol = PLANARITY_TOL * self.size();
        self.faces.iter().all(|f| f.signed_distance(p) <= tol)
    }

    /// A triangle mesh (fan triangulation of every face) for rendering.
    pub fn triangle_mesh(&self) -> TriangleMesh {
        let mut triangles = Vec::new();
        let mut face_of_triangle = Vec::new();
        for (f, face) in self.faces.iter().enumerate() {
            let v = &face.vertices;
            for k in 1..v.len() - 1 {
                triangles.push([v[0] as u32, v[k] as u32, v[k + 1] as u32]);
                face_of_triangle.push(f);
            }
        }
        TriangleMesh {
            vertices: self.vertices.clone(),
            triangles,
            face_of_triangle,
        }
    }

    /// The same polyhedron moved by the rigid motion `X` (face indices and names kept).
    #[allow(non_snake_case)]
    pub fn transformed(&self, X: &Isometry3<f64>) -> Result<Self, GeometryError> {
        let vertices = self
            .vertices
            .iter()
            .map(|p| X.transform_point(&(*p).into()).coords)
            .collect();
        let faces = self.faces.iter().map(|f| f.vertices.clone()).collect();
        let names = self
            .faces
            .iter()
            .map(|f| f.name.clone())
            .collect::<Option<Vec<_>>>();
        Self::from_faces(vertices, faces, names)
    }
}

/// Rejects point sets spanning fewer than three dimensions.
/// `points` with each one moved onto the first earlier point within [`WELD_TOL`]` ·`
/// (bounding-box diagonal), if any (greedy clustering in input order, found through a grid of
/// that cell size, O(n)). Order and count are kept; points farther apart are returned as given.
fn weld(points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let (lo, hi) = points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    let tol = WELD_TOL * (hi - lo).norm();
    if !(tol > 0.0 && tol.is_finite()) {
        return points.to_vec();
    }
    let cell = |p: &Vector3<f64>| ((p - lo) / tol).map(|c| c.floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut out: Vec<Vector3<f64>> = Vec::with_capacity(points.len());
    for p in points {
        let c = cell(p);
        let mut rep = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = [c.x + dx, c.y + dy, c.z + dz];
                    if let Some(r) = grid.get(&key).and_then(|v| {
                        v.iter()
                            .copied()
                            .filter(|&r| (out[r] - *p).norm() <= tol)
                            .min()
                    }) {
                        rep = Some(rep.map_or(r, |q: usize| q.min(r)));
                    }
                }
            }
        }
        match rep {
            Some(r) => out.push(out[r]),
            None => {
                grid.entry([c.x, c.y, c.z]).or_default().push(out.len());
                out.push(*p);
            }
        }
    }
    out
}

fn check_dimension(points: &[Vector3<f64>], field: &'static str) -> Result<(), GeometryError> {
    let (lo, hi) = points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    let scale = (hi - lo).norm();
    let tol = 1e-9 * scale;
    let p0 = points[0];
    let far = |f: &dyn Fn(&Vector3<f64>) -> f64| {
        points
            .iter()
            .map(|p| (f(p), *p))
            .fold(
                (f64::NEG_INFINITY, p0),
                |a, b| if b.0 > a.0 { b } else { a },
            )
    };
    let (d1, p1) = far(&|p| (p - p0).norm());
    if d1 <= tol {
        return Err(GeometryError::Degenerate {
            field,
            dimension: 0,
            extent: d1.max(0.0),
        });
    }
    let t = (p1 - p0) / d1;
    let (d2, p2) = far(&|p| {
        let d = p - p0;
        (d - t * d.dot(&t)).norm()
    });
    if d2 <= tol {
        return Err(GeometryError::Degenerate {
            field,
            dimension: 1,
            extent: d2.max(0.0),
        });
    }
    let n = t.cross(&(p2 - p0)).normalize();
    let (d3, _) = far(&|p| (p - p0).dot(&n).abs());
    if d3 <= tol {
        return Err(GeometryError::Degenerate {
            field,
            dimension: 2,
            extent: d3.max(0.0),
        });
    }
    Ok(())
}

/// Groups hull triangles into planar faces (region growing from the largest triangle) and
/// returns each face's boundary loop, CCW seen from outside.
fn merge_coplanar(
    v: &[Vector3<f64>],
    tris: &[[u32; 3]],
    tol: f64,
) -> Result<Vec<Vec<usize>>, GeometryError> {
    let t: Vec<[usize; 3]> = tris
        .iter()
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect();
    let raw: Vec<Vector3<f64>> = t
        .iter()
        .map(|t| (v[t[1]] - v[t[0]]).cross(&(v[t[2]] - v[t[0]])))
        .collect();
    let mut by_edge: HashMap<(usize, usize), usize> = HashMap::new();
    for (i, tri) in t.iter().enumerate() {
        for k in 0..3 {
            by_edge.insert((tri[k], tri[(k + 1) % 3]), i);
        }
    }
    let mut order: Vec<usize> = (0..t.len()).collect();
    order.sort_by(|&a, &b| raw[b].norm().total_cmp(&raw[a].norm()));
    let mut cluster = vec![usize::MAX; t.len()];
    let mut loops = Vec::new();
    for &seed in &order {
        if cluster[seed] != usize::MAX {
            continue;
        }
        let c = loops.len();
        let n = raw[seed].normalize();
        let d = n.dot(&v[t[seed][0]]);
        cluster[seed] = c;
        let mut members = vec![seed];
        let mut stack = vec![seed];
        while let Some(i) = stack.pop() {
            for k in 0..3 {
                let (a, b) = (t[i][k], t[i][(k + 1) % 3]);
                let Some(&j) = by_edge.get(&(b, a)) else {
                    continue;
                };
                if cluster[j] == usize::MAX
                    && raw[j].dot(&n) > 0.0
                    && t[j].iter().all(|&q| (n.dot(&v[q]) - d).abs() <= tol)
                {
                    cluster[j] = c;
                    members.push(j);
                    stack.push(j);
                }
            }
        }
        // Boundary: directed edges whose reverse is not in the cluster.
        let mut next: HashMap<usize, usize> = HashMap::new();
        for &i in &members {
            for k in 0..3 {
                let (a, b) = (t[i][k], t[i][(k + 1) % 3]);
                let inner = by_edge.get(&(b, a)).is_some_and(|&j| cluster[j] == c);
                if !inner && next.insert(a, b).is_some() {
                    return Err(GeometryError::HullFailed {
                        reason: format!("merged face {c} is not a disk"),
                    });
                }
            }
        }
        let Some(&start) = next.keys().min() else {
            return Err(GeometryError::HullFailed {
                reason: format!("merged face {c} has no boundary"),
            });
        };
        let mut lp = vec![start];
        let mut cur = next[&start];
        while cur != start {
            if lp.len() > next.len() {
                return Err(GeometryError::HullFailed {
                    reason: format!("merged face {c} boundary is not one loop"),
                });
            }
            lp.push(cur);
            cur = next[&cur];
        }
        if lp.len() != next.len() {
            return Err(GeometryError::HullFailed {
                reason: format!("merged face {c} has several boundary loops"),
            });
        }
        loops.push(lp);
    }
    Ok(loops)
}

fn build_face(
    vertices: &[Vector3<f64>],
    f: usize,
    lp: &[usize],
    name: Option<String>,
    size: f64,
) -> Result<Face, GeometryError> {
    if lp.len() < 3 {
        return Err(GeometryError::DegenerateFace { face: f, area: 0.0 });
    }
    for (k, &i) in lp.iter().enumerate() {
        if i >= vertices.len() || lp[..k].contains(&i) {
            return Err(GeometryError::BadFaceIndex { face: f, index: i });
        }
    }
    let p: Vec<Vector3<f64>> = lp.iter().map(|&i| vertices[i]).collect();
    let n = p.len();
    // Fan from p[0]: Newell normal (twice the vector area) and area centroid.
    let mut twice_area = Vector3::zeros();
    let mut first = Vector3::zeros();
    for k in 1..n - 1 {
        let w = (p[k] - p[0]).cross(&(p[k + 1] - p[0]));
        twice_area += w;
        first += w.norm() * (p[0] + p[k] + p[k + 1]) / 3.0;
    }
    let area = 0.5 * twice_area.norm();
    if area.is_nan() || area <= AREA_TOL * size * size {
        return Err(GeometryError::DegenerateFace { face: f, area });
    }
    let normal = twice_area.normalize();
    let offset = p.iter().map(|q| normal.dot(q)).sum::<f64>() / n as f64;
    for (k, q) in p.iter().enumerate() {
        let deviation = normal.dot(q) - offset;
        if deviation.abs() > PLANARITY_TOL * size {
            return Err(GeometryError::NonPlanarFace {
                face: f,
                vertex: lp[k],
                deviation,
            });
        }
    }
    for k in 0..n {
        let e0 = p[(k + 1) % n] - p[k];
        let e1 = p[(k + 2) % n] - p[(k + 1) % n];
        if e0.cross(&e1).dot(&normal) < -PLANARITY_TOL * e0.norm() * e1.norm() {
            return Err(GeometryError::NonConvexFace {
                face: f,
                vertex: lp[(k + 1) % n],
            });
        }
    }
    let fan_weight: f64 = (1..n - 1)
        .map(|k| (p[k] - p[0]).cross(&(p[k + 1] - p[0])).norm())
        .sum();
    let centroid_raw = first / fan_weight;
    // Project the centroid onto the plane to remove the (tolerated) non-planarity.
    let centroid = centroid_raw - normal * (normal.dot(&centroid_raw) - offset);
    let e = p[1] - p[0];
    let u = (e - normal * e.dot(&normal)).normalize();
    let v = normal.cross(&u);
    let frame = FaceFrame {
        origin: centroid,
        u,
        v,
        normal,
    };
    let polygon = Polygon::new_named(p.iter().map(|q| frame.to_2d(q)).collect(), "face")
        .map_err(|_| GeometryError::DegenerateFace { face: f, area })?;
    Ok(Face {
        vertices: lp.to_vec(),
        normal,
        offset,
        centroid,
        area,
        frame,
        polygon,
        name,
    })
}

/// Volume, centroid and inertia by decomposition into tetrahedra from the vertex mean `r`:
/// for a tetrahedron `(r, r+a, r+b, r+c)` with `D = a·(b×c)`, the volume is `D/6`, the first
/// moment `D/24 (a+b+c)` and the second moment `∫xxᵀ = D/120 (aaᵀ + bbᵀ + ccᵀ + ssᵀ)`,
/// `s = a+b+c` (the canonical-tetrahedron covariance mapped linearly). Inertia is
/// `tr(C) I − C` of the second moment `C` about the centroid.
fn mass_properties(vertices: &[Vector3<f64>], faces: &[Face]) -> MassProperties {
    let r = vertices.iter().sum::<Vector3<f64>>() / vertices.len() as f64;
    let mut vol = 0.0;
    let mut first = Vector3::zeros();
    let mut second = Matrix3::zeros();
    for face in faces {
        let v = &face.vertices;
        let a = vertices[v[0]] - r;
        for k in 1..v.len() - 1 {
            let b = vertices[v[k]] - r;
            let c = vertices[v[k + 1]] - r;
            let d = a.dot(&b.cross(&c));
            let s = a + b + c;
            vol += d / 6.0;
            first += d / 24.0 * s;
            second += d / 120.0
                * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
        }
    }
    let g = first / vol;
    let c_cm = second - vol * g * g.transpose();
    MassProperties {
        volume: vol,
        centroid: r + g,
        unit_inertia: Matrix3::identity() * c_cm.trace() - c_cm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use proptest::prelude::*;

    fn check_invariants(p: &Polyhedron) -> Result<(), TestCaseError> {
        let l = p.size();
        let (v, e, f) = (p.vertices().len(), p.edges().len(), p.faces().len());
        prop_assert_eq!(
            v as i64 - e as i64 + f as i64,
            2,
            "Euler: V={} E={} F={}",
            v,
            e,
            f
        );
        for (fi, face) in p.faces().iter().enumerate() {
            prop_assert!((face.normal().norm() - 1.0).abs() < 1e-12);
            for (vi, q) in p.vertices().iter().enumerate() {
                let d = face.signed_distance(q);
                prop_assert!(
                    d <= 1e-8 * l,
                    "vertex {} is {:e} outside face {}",
                    vi,
                    d,
                    fi
                );
            }
            for &vi in face.vertices() {
                let d = face.signed_distance(&p.vertices()[vi]);
                prop_assert!(d.abs() <= 1e-8 * l, "face {} not planar: {:e}", fi, d);
            }
            prop_assert!(face.polygon().is_convex(), "face {} not convex", fi);
            prop_assert!((face.polygon().area() - face.area()).abs() <= 1e-9 * face.area());
            // Frame round trip.
            let q = face.frame().to_3d(&Vector2::new(0.3 * l, -0.2 * l));
            prop_assert!((face.frame().to_3d(&face.frame().to_2d(&q)) - q).norm() < 1e-12 * l);
            prop_assert!((face.frame().u.cross(&face.frame().v) - face.normal()).norm() < 1e-12);
        }
        for edge in p.edges() {
            for &fi in &edge.faces {
                let fv = p.faces()[fi].vertices();
                prop_assert!(fv.contains(&edge.vertices[0]) && fv.contains(&edge.vertices[1]));
            }
        }
        // Divergence theorem: Σ area · (n · centroid) / 3 = volume.
        let vol: f64 = p
            .faces()
            .iter()
            .map(|f| f.area() * f.normal().dot(&f.centroid()) / 3.0)
            .sum();
        prop_assert!(
            (vol - p.volume()).abs() <= 1e-9 * p.volume(),
            "{} vs {}",
            vol,
            p.volume()
        );
        prop_assert!(p.contains(&p.centroid()));
        Ok(())
    }

    #[test]
    fn box_mass_properties_match_closed_form() {
        let (a, b, c) = (0.3, 0.5, 0.7);
        let mut pts = vec![];
        for i in 0..8 {
            pts.push(Vector3::new(
                if i & 1 == 0 { 1.0 } else { 1.0 + a },
                if i & 2 == 0 { -2.0 } else { -2.0 + b },
                if i & 4 == 0 { 0.5 } else { 0.5 + c },
            ));
        }
        let p = Polyhedron::from_points(&pts).unwrap();
        check_invariants(&p).unwrap();
        let m = p.mass_properties();
        assert!((m.volume - a * b * c).abs() < 1e-14, "volume {}", m.volume);
        let expected_c = Vector3::new(1.0 + a / 2.0, -2.0 + b / 2.0, 0.5 + c / 2.0);
        assert!((m.centroid - expected_c).norm() < 1e-14, "{:?}", m.centroid);
        let rho = 2700.0;
        let mass = rho * a * b * c;
        let ix = mass * (b * b + c * c) / 12.0;
        let iy = mass * (a * a + c * c) / 12.0;
        let iz = mass * (a * a + b * b) / 12.0;
        let i = m.inertia(rho);
        let expected = Matrix3::from_diagonal(&Vector3::new(ix, iy, iz));
        assert!(
            (i - expected).norm() < 1e-12 * ix,
            "inertia {i} expected {expected}"
        );
        assert!((p.size() - (a * a + b * b + c * c).sqrt()).abs() < 1e-12);
        assert_eq!(p.faces().len(), 6);
        assert_eq!(p.triangle_mesh().triangles.len(), 12);
        let (_, s) = p.support(&Vector3::new(1.0, 1.0, 1.0));
        assert!((s - Vector3::new(1.0 + a, -2.0 + b, 0.5 + c)).norm() < 1e-15);
    }

    #[test]
    fn coplanar_duplicate_and_noisy_points_merge_into_box_faces() {
        // Corners (twice), face centers, edge midpoints, and 1e-13 jitter: still a box with
        // 8 vertices, 12 edges and 6 quadrilateral faces.
        let mut pts = Vec::new();
        let mut k = 0u32;
        let mut jitter = || {
            k += 1;
            1e-13 * ((k as f64 * 12.9898).sin() * 43758.5453).fract()
        };
        for x in [-1.0, 0.0, 1.0] {
            for y in [-1.0, 0.0, 1.0] {
                for z in [-1.0, 0.0, 1.0] {
                    if x == 0.0 && y == 0.0 && z == 0.0 {
                        continue;
                    }
                    let p = Vector3::new(
                        x * 0.02 + jitter(),
                        y * 0.03 + jitter(),
                        z * 0.01 + jitter(),
                    );
                    pts.push(p);
                    if [x, y, z].iter().all(|c| *c != 0.0) {
                        pts.push(p);
                    }
                }
            }
        }
        let p = Polyhedron::from_points(&pts).unwrap();
        assert_eq!(
            (p.vertices().len(), p.edges().len(), p.faces().len()),
            (8, 12, 6),
            "{:?}",
            p.faces()
                .iter()
                .map(|f| f.vertices().len())
                .collect::<Vec<_>>()
        );
        assert!(p.faces().iter().all(|f| f.vertices().len() == 4));
        assert!((p.volume() - 0.04 * 0.06 * 0.02).abs() < 1e-15);
    }

    #[test]
    fn tetrahedron_mass_properties_match_closed_form() {
        // Unit right tetrahedron: V = 1/6, centroid 1/4, second moment about origin
        // ∫x² = 1/60, ∫xy = 1/120.
        let pts = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
        let p = Polyhedron::from_points(&pts).unwrap();
        let m = p.mass_properties();
        assert!((m.volume - 1.0 / 6.0).abs() < 1e-15);
        assert!((m.centroid - Vector3::repeat(0.25)).norm() < 1e-15);
        let c0 = Matrix3::from_fn(|i, j| if i == j { 1.0 / 60.0 } else { 1.0 / 120.0 });
        let c = c0 - m.volume * m.centroid * m.centroid.transpose();
        let expected = Matrix3::identity() * c.trace() - c;
        assert!(
            (m.unit_inertia - expected).norm() < 1e-15,
            "{}",
            m.unit_inertia
        );
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let v = Vector3::new;
        assert!(matches!(
            Polyhedron::from_points(&[v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.)]),
            Err(GeometryError::TooFewPoints { count: 3, .. })
        ));
        let coplanar = [
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(0., 1., 0.),
            v(1., 1., 0.),
            v(0.3, 0.2, 0.),
        ];
        assert!(matches!(
            Polyhedron::from_points(&coplanar),
            Err(GeometryError::Degenerate { dimension: 2, .. })
        ));
        let collinear = [v(0., 0., 0.), v(1., 1., 1.), v(2., 2., 2.), v(3., 3., 3.)];
        assert!(matches!(
            Polyhedron::from_points(&collinear),
            Err(GeometryError::Degenerate { dimension: 1, .. })
        ));
        let same = [v(1., 2., 3.); 5];
        assert!(matches!(
            Polyhedron::from_points(&same),
            Err(GeometryError::Degenerate { dimension: 0, .. })
        ));
        let nan = [
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(0., f64::NAN, 0.),
            v(0., 0., 1.),
        ];
        assert!(matches!(
            Polyhedron::from_points(&nan),
            Err(GeometryError::NonFinite { index: 2, .. })
        ));
        let inf = [
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(0., 1., 0.),
            v(0., 0., f64::INFINITY),
        ];
        assert!(matches!(
            Polyhedron::from_points(&inf),
            Err(GeometryError::NonFinite { index: 3, .. })
        ));
        // Explicit faces: inward winding, open surface, bad index, non-planar face.
        let verts = vec![v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.), v(0., 0., 1.)];
        let good = vec![vec![0, 2, 1], vec![0, 1, 3], vec![1, 2, 3], vec![0, 3, 2]];
        assert!(Polyhedron::from_faces(verts.clone(), good.clone(), None).is_ok());
        let inward: Vec<Vec<usize>> = good
            .iter()
            .map(|f| f.iter().rev().copied().collect())
            .collect();
        assert!(matches!(
            Polyhedron::from_faces(verts.clone(), inward, None),
            Err(GeometryError::NotConvex { .. })
        ));
        let mut open = good.clone();
        open[3] = vec![0, 3, 1];
        assert!(matches!(
            Polyhedron::from_faces(verts.clone(), open, None),
            Err(GeometryError::NotClosed { .. })
        ));
        let mut bad = good.clone();
        bad[0] = vec![0, 2, 7];
        assert!(matches!(
            Polyhedron::from_faces(verts.clone(), bad, None),
            Err(GeometryError::BadFaceIndex { face: 0, index: 7 })
        ));
        let dup_names = Some(vec!["a".into(), "a".into(), "b".into(), "c".into()]);
        assert!(matches!(
            Polyhedron::from_faces(verts, good, dup_names),
            Err(GeometryError::BadFaceNames { .. })
        ));
    }

    fn cloud() -> impl Strategy<Value = Vec<Vector3<f64>>> {
        prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 6..40).prop_map(|v| {
            v.into_iter()
                .map(|(x, y, z)| Vector3::new(x, y, z))
                .collect()
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn hull_of_random_cloud_is_valid(pts in cloud()) {
            let p = Polyhedron::from_points(&pts).unwrap();
            check_invariants(&p)?;
            // Every input point is inside the hull.
            for q in &pts {
                prop_assert!(p.contains(q));
            }
        }

        #[test]
        fn size_and_mass_are_rigid_motion_invariant(
            pts in cloud(),
            axis in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            angle in -3.0f64..3.0,
            t in (-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0),
        ) {
            let p = Polyhedron::from_points(&pts).unwrap();
            let axis = Vector3::new(axis.0, axis.1, axis.2);
            prop_assume!(axis.norm() > 1e-3);
            let x = Isometry3::from_parts(
                Translation3::new(t.0, t.1, t.2),
                UnitQuaternion::from_scaled_axis(axis.normalize() * angle),
            );
            let moved: Vec<_> = pts.iter().map(|q| x.transform_point(&(*q).into()).coords).collect();
            let q = Polyhedron::from_points(&moved).unwrap();
            prop_assert!((p.size() - q.size()).abs() <= 1e-9 * p.size(), "size {} vs {}", p.size(), q.size());
            prop_assert!((p.volume() - q.volume()).abs() <= 1e-9 * p.volume());
            prop_assert!((x.transform_point(&p.centroid().into()).coords - q.centroid()).norm() <= 1e-9);
            let r = x.rotation.to_rotation_matrix();
            let rotated = r.matrix() * p.mass_properties().unit_inertia * r.matrix().transpose();
            prop_assert!((rotated - q.mass_properties().unit_inertia).norm() <= 1e-9 * rotated.norm());
            prop_assert_eq!(p.faces().len(), q.faces().len());
            let moved_p = p.transformed(&x).unwrap();
            prop_assert!((moved_p.size() - p.size()).abs() <= 1e-9 * p.size());
        }
    }
}
