//! Erosion of a convex hull by a ball: the vertices of `{ x : nᵢ·x ≤ dᵢ − r }`.
//!
//! The simulator rounds an object's collider by rounding the hull's *erosion* (`sim::hull`), so
//! that `(P ⊖ B_r) ⊕ B_r` keeps the faces of P. A vertex of the eroded solid is the intersection
//! of three of its planes. Enumerating every plane triple and testing it against every plane is
//! O(F⁴) in the plane count F; [`eroded_hull_vertices`] finds the same vertices by polar
//! duality instead.
//!
//! # Polar duality
//! With c strictly inside the eroded solid and `hᵢ = dᵢ − r − nᵢ·c > 0`, the solid is
//! `{ c + y : qᵢ·y ≤ 1 }` with the dual points `qᵢ = nᵢ / hᵢ`. Its vertices are the facets of
//! the convex hull of the `qᵢ`, and the planes through a vertex are the dual points on that
//! facet; a plane whose dual point lies inside the dual hull does not touch the solid
//! [Preparata & Shamos 1985, §3.3.2 (duality), §7.2.5 (intersection of half-spaces)].
//!
//! # The same numbers as the plane-triple enumeration
//! Goldens and recordings compare the collider bit for bit, so the vertices are the ones the
//! enumeration this replaced found (up to graspbench issue 14), in its order. It took every
//! triple `i < j < k` whose normals' determinant is at least `1e-9` in magnitude, computed
//! `x = M⁻¹ (d − r)` (`M`: the normals' rows), kept x when it satisfied every plane within
//! `tol = 1e-10 · scale` and was not within `tol` of a vertex kept before. Near-degenerate
//! hulls (four planes almost through a point, almost parallel facets on meshes) make it keep
//! more than one point per vertex, and ill-conditioned triples land up to ≈ 2e-3 · scale from
//! the vertex. Here the dual hull's facets (triangles grouped when they share a vertex within
//! `tol`) give the vertices; every triple of the planes of a vertex and its neighbours is
//! intersected with the same formula, kept when it lies within `1e-2 · scale` of that vertex
//! and satisfies the planes of the vertex's two-ring within `tol` (and in every other vertex
//! where it was tried), and the kept points are sorted by triple and deduplicated as before.
//! A unit test compares the two on 3 000 random hulls (20 000 when the change was made),
//! symmetric hulls, every primitive and the shipped meshes: identical bits, identical order.
//! Vertices with more than [`MAX_ENUMERATED`] planes around them (impossible below the old
//! 128-plane limit) take only the first non-singular triple of their own planes.

use super::error::GeometryError;
use super::hull_planes::hull_planes;
use crate::solver::{Problem, Settings, Status};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT::NonnegativeConeT;
use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::Vector as PVector;
use std::collections::HashMap;

/// A plane triple whose unit normals' determinant is below this in magnitude is singular (the
/// planes meet in a line or not at all): its intersection is not used.
const SINGULAR_DET: f64 = 1e-9;

/// A plane whose dual point parry left off the dual hull joins the vertices it passes within
/// `NEAR_REL · scale` of (candidates only: the triple test decides), far above the rounding of
/// a vertex computed from an ill-conditioned triple.
const NEAR_REL: f64 = 1e-6;

/// The most planes around one vertex (its own and its neighbours') whose triples are all
/// enumerated; above it, the vertex is the first non-singular triple of its own planes. Every
/// hull the simulator could round before this module (at most 128 planes in all) is below it.
const MAX_ENUMERATED: usize = 128;

/// A cluster records the triples whose intersection lies within `LOCAL_REL · scale` of its
/// vertex: the enumeration also kept intersections of ill-conditioned triples that satisfy
/// every plane within its tolerance, up to ≈ 2.3e-3 · scale from the vertex on the shipped hex
/// nut (almost parallel chamfer facets); 1e-2 leaves a factor 4.
const LOCAL_REL: f64 = 1e-2;

/// The vertices of the convex hull of `points` eroded by `r > 0`: the solid
/// `{ x : nᵢ·x ≤ dᵢ − r }` over the hull's distinct face planes ([`hull_planes()`]), in m, in
/// the frame of `points` (module docs for the order and the formula).
///
/// Cost: the planes, O(T·F) for T hull triangles and F planes ([`hull_planes()`]); the dual
/// hull, O(F log F) expected (parry's quickhull); per vertex, the triples of the k planes
/// around it tested on its two-ring, O(k³·k₂), a constant (k ≈ 6) in general position. Planes
/// that do not touch the eroded solid (faces the erosion removed) are each tested against
/// every vertex, O(F·V) at worst; the scenario bounds F ([`super::MAX_ERODED_PLANES`]).
///
/// # Examples
/// ```
/// use graspbench::geometry::eroded_hull_vertices;
/// use nalgebra::Vector3;
/// let cube: Vec<Vector3<f64>> = (0..8)
///     .map(|k| Vector3::new((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64) * 0.04)
///     .collect();
/// let eroded = eroded_hull_vertices(&cube, 0.001).unwrap();
/// assert_eq!(eroded.len(), 8);
/// assert!(eroded.iter().all(|v| v.iter().all(|c| (c - 0.001).abs() < 1e-12 || (c - 0.039).abs() < 1e-12)));
/// ```
///
/// # Errors
/// - [`GeometryError::HullFailed`] when the hull of `points` is not a solid.
/// - [`GeometryError::ErodedAway`] when `r` is not positive and finite, or the erosion leaves
///   no solid (`r` not well below the hull's inradius).
pub fn eroded_hull_vertices(
    points: &[Vector3<f64>],
    r: f64,
) -> Result<Vec<Vector3<f64>>, GeometryError> {
    if !(r.is_finite() && r > 0.0) {
        return Err(GeometryError::ErodedAway { radius: r });
    }
    let planes = hull_planes(points)?;
    let centroid = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let out = erode_planes(&planes, centroid, r).ok_or(GeometryError::ErodedAway { radius: r })?;
    let pts: Vec<PVector> = out.iter().map(|x| PVector::new(x.x, x.y, x.z)).collect();
    // The eroded polytope must still be a solid.
    if out.len() < 4 || parry3d_f64::transformation::try_convex_hull(&pts).is_err() {
        return Err(GeometryError::ErodedAway { radius: r });
    }
    Ok(out)
}

/// The eroded planes' intersection `M⁻¹ e` of the triple `t`, when its determinant passes
/// [`SINGULAR_DET`] (the enumeration's formula, bit for bit).
fn intersect(shifted: &[(Vector3<f64>, f64)], t: [usize; 3]) -> Option<Vector3<f64>> {
    let [i, j, k] = t;
    let m = Matrix3::from_rows(&[
        shifted[i].0.transpose(),
        shifted[j].0.transpose(),
        shifted[k].0.transpose(),
    ]);
    if m.determinant().abs() < SINGULAR_DET {
        return None;
    }
    m.try_inverse()
        .map(|mi| mi * Vector3::new(shifted[i].1, shifted[j].1, shifted[k].1))
}

/// The vertices of `{ x : n·x ≤ d − r }` (module docs), or `None` when no point is strictly
/// inside it. `centroid` is tried as the interior point first.
fn erode_planes(
    planes: &[(Vector3<f64>, f64)],
    centroid: Vector3<f64>,
    r: f64,
) -> Option<Vec<Vector3<f64>>> {
    let scale = planes
        .iter()
        .map(|(_, d)| d.abs())
        .fold(0.0, f64::max)
        .max(r);
    let tol = 1e-10 * scale;
    let shifted: Vec<(Vector3<f64>, f64)> = planes.iter().map(|(n, d)| (*n, d - r)).collect();
    let c = interior_point(&shifted, centroid, scale)?;
    let dual: Vec<PVector> = shifted
        .iter()
        .map(|(n, e)| {
            let h = e - n.dot(&c);
            PVector::new(n.x / h, n.y / h, n.z / h)
        })
        .collect();
    let (hull_pts, tris) = parry3d_f64::transformation::try_convex_hull(&dual).ok()?;
    // parry returns the hull's points (copies of its input): back to plane indices by their bits,
    // the first plane winning a tie.
    let bits = |q: &PVector| [q.x.to_bits(), q.y.to_bits(), q.z.to_bits()];
    let mut index: HashMap<[u64; 3], usize> = HashMap::with_capacity(dual.len());
    for (i, q) in dual.iter().enumerate() {
        index.entry(bits(q)).or_insert(i);
    }
    let tris: Vec<[usize; 3]> = tris
        .iter()
        .map(|t| t.map(|k| index[&bits(&hull_pts[k as usize])]))
        .collect();
    let (mut clusters, neighbours) = facet_clusters(&shifted, &tris, tol);
    add_untouched_planes(&shifted, &tris, &mut clusters, NEAR_REL * scale);
    let mut tried: Vec<Candidate> = Vec::new();
    for (ci, cl) in clusters.iter().enumerate() {
        let ring = |c: usize| {
            let mut r = clusters[c].planes.clone();
            for &nb in &neighbours[c] {
                r.extend_from_slice(&clusters[nb].planes);
            }
            r.sort_unstable();
            r.dedup();
            r
        };
        let one = ring(ci);
        if one.len() > MAX_ENUMERATED {
            if let Some((key, x)) = first_vertex(&shifted, &cl.planes, tol) {
                tried.push(Candidate {
                    key,
                    x,
                    inside: true,
                });
            }
            continue;
        }
        let mut two = one.clone();
        for &nb in &neighbours[ci] {
            two.extend(ring(nb));
        }
        two.sort_unstable();
        two.dedup();
        let Some(centre) = cl.estimate else { continue };
        let near = Near {
            centre,
            radius: LOCAL_REL * scale,
        };
        enumerate_triples(&shifted, &one, &two, near, tol, &mut tried);
    }
    // A triple counts when it passed wherever it was tried (each test covers the planes near its
    // point), in the enumeration's order.
    tried.sort_by_key(|c| c.key);
    let mut kept: Vec<Vector3<f64>> = Vec::new();
    for group in tried.chunk_by(|a, b| a.key == b.key) {
        if group.iter().all(|c| c.inside) {
            kept.push(group[0].x);
        }
    }
    Some(dedup_within(kept.into_iter(), tol))
}

/// A plane triple's intersection and whether it satisfied the planes it was tested against.
struct Candidate {
    key: [usize; 3],
    x: Vector3<f64>,
    inside: bool,
}

/// The ball around a vertex in which its cluster's triples are recorded.
#[derive(Clone, Copy)]
struct Near {
    centre: Vector3<f64>,
    radius: f64,
}

/// Every non-singular triple of `planes` (sorted) whose intersection lies in `near`: the
/// intersection, tested against `test` within `tol` (the enumeration's test, on the planes that
/// pass near the point). Intersections elsewhere belong to other vertices' clusters.
fn enumerate_triples(
    shifted: &[(Vector3<f64>, f64)],
    planes: &[usize],
    test: &[usize],
    near: Near,
    tol: f64,
    out: &mut Vec<Candidate>,
) {
    let k = planes.len();
    for a in 0..k {
        for b in (a + 1)..k {
            for c in (b + 1)..k {
                let key = [planes[a], planes[b], planes[c]];
                let Some(x) = intersect(shifted, key) else {
                    continue;
                };
                if (x - near.centre).norm() > near.radius {
                    continue;
                }
                let inside = test
                    .iter()
                    .all(|&i| shifted[i].0.dot(&x) <= shifted[i].1 + tol);
                out.push(Candidate { key, x, inside });
            }
        }
    }
}

/// A strictly interior point of `{ x : n·x ≤ e }`: `centroid` when its smallest slack is at
/// least 1% of its largest (the dual points then span at most a factor 100), otherwise the
/// centre of the largest inscribed ball (an LP). `None` when that ball's radius is below
/// `1e-9 · scale`: nothing is left.
fn interior_point(
    shifted: &[(Vector3<f64>, f64)],
    centroid: Vector3<f64>,
    scale: f64,
) -> Option<Vector3<f64>> {
    let slack = |x: Vector3<f64>| shifted.iter().map(move |(n, e)| e - n.dot(&x));
    let lo = slack(centroid).fold(f64::INFINITY, f64::min);
    let hi = slack(centroid).fold(0.0, f64::max);
    if lo > 0.01 * hi {
        return Some(centroid);
    }
    // Chebyshev centre: max t s.t. n·x + t ≤ e, t ≤ scale; variables (x, y, z, t).
    let mut rows: Vec<[f64; 4]> = shifted.iter().map(|(n, _)| [n.x, n.y, n.z, 1.0]).collect();
    rows.push([0.0, 0.0, 0.0, 1.0]);
    let mut b: Vec<f64> = shifted.iter().map(|(_, e)| *e).collect();
    b.push(scale);
    let a = CscMatrix::from(&rows);
    let p = CscMatrix::zeros((4, 4));
    let cones = [NonnegativeConeT(rows.len())];
    let problem = Problem {
        p: &p,
        q: &[0.0, 0.0, 0.0, -1.0],
        a: &a,
        b: &b,
        cones: &cones,
    };
    let solver = problem.solve(&Settings::QUIET).ok()?;
    if Status::from(solver.solution.status) != Status::Solved {
        return None;
    }
    let x = &solver.solution.x;
    let c = Vector3::new(x[0], x[1], x[2]);
    // The LP's own t is only as accurate as its tolerances: measure the slack at c.
    let lo = slack(c).fold(f64::INFINITY, f64::min);
    (lo > 1e-9 * scale).then_some(c)
}

/// The planes through one vertex of the eroded solid, sorted and distinct.
struct Cluster {
    planes: Vec<usize>,
    /// The vertex, from one of the cluster's triangles (for the untouched-plane test).
    estimate: Option<Vector3<f64>>,
}

/// Groups the dual hull's triangles into facets: two triangles sharing an edge are one facet
/// when the planes of one pass within `tol` of the other's vertex (a vertex of four or more
/// planes is triangulated by the dual hull; parry's own tolerance may also split a facet).
///
/// Returns the clusters and, for each, the clusters it shares a dual edge with (the vertices
/// joined to it by an edge of the eroded solid).
fn facet_clusters(
    shifted: &[(Vector3<f64>, f64)],
    tris: &[[usize; 3]],
    tol: f64,
) -> (Vec<Cluster>, Vec<Vec<usize>>) {
    let est: Vec<Option<Vector3<f64>>> = tris.iter().map(|t| intersect(shifted, *t)).collect();
    let near = |x: &Vector3<f64>, t: &[usize; 3]| {
        t.iter()
            .all(|&i| (shifted[i].1 - shifted[i].0.dot(x)).abs() <= tol)
    };
    let mut parent: Vec<usize> = (0..tris.len()).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    let mut edges: HashMap<(usize, usize), usize> = HashMap::with_capacity(3 * tris.len());
    for (ti, t) in tris.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let Some(ui) = edges.insert((a.min(b), a.max(b)), ti) else {
                continue;
            };
            let same = est[ti].is_some_and(|x| near(&x, &tris[ui]))
                || est[ui].is_some_and(|x| near(&x, t));
            if same {
                let (ra, rb) = (root(&mut parent, ti), root(&mut parent, ui));
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut by_root: HashMap<usize, usize> = HashMap::new();
    let mut clusters: Vec<Cluster> = Vec::new();
    for ti in 0..tris.len() {
        let rt = root(&mut parent, ti);
        let ci = *by_root.entry(rt).or_insert_with(|| {
            clusters.push(Cluster {
                planes: Vec::new(),
                estimate: None,
            });
            clusters.len() - 1
        });
        clusters[ci].planes.extend_from_slice(&tris[ti]);
        clusters[ci].estimate = clusters[ci].estimate.or(est[ti]);
    }
    for cl in &mut clusters {
        cl.planes.sort_unstable();
        cl.planes.dedup();
    }
    let of = |t: usize, parent: &mut Vec<usize>| by_root[&root(parent, t)];
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); clusters.len()];
    let mut seen: HashMap<(usize, usize), usize> = HashMap::with_capacity(3 * tris.len());
    for (ti, t) in tris.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let Some(ui) = seen.insert((a.min(b), a.max(b)), ti) else {
                continue;
            };
            let (ca, cb) = (of(ti, &mut parent), of(ui, &mut parent));
            if ca != cb {
                neighbours[ca].push(cb);
                neighbours[cb].push(ca);
            }
        }
    }
    for nb in &mut neighbours {
        nb.sort_unstable();
        nb.dedup();
    }
    (clusters, neighbours)
}

/// Adds every plane whose dual point is not a vertex of the dual hull to the clusters whose
/// vertex it passes within `tol` of: parry drops dual points within its own tolerance of a
/// facet, and those planes pass through (or next to) that facet's vertex.
fn add_untouched_planes(
    shifted: &[(Vector3<f64>, f64)],
    tris: &[[usize; 3]],
    clusters: &mut [Cluster],
    tol: f64,
) {
    let mut on_hull = vec![false; shifted.len()];
    for &i in tris.iter().flatten() {
        on_hull[i] = true;
    }
    for (i, (n, e)) in shifted.iter().enumerate() {
        if on_hull[i] {
            continue;
        }
        for cl in clusters.iter_mut() {
            if cl.estimate.is_some_and(|x| (e - n.dot(&x)).abs() <= tol) {
                cl.planes.push(i);
                cl.planes.sort_unstable();
            }
        }
    }
}

/// The lexicographically first triple of `planes` (sorted) that is non-singular and whose
/// intersection satisfies every plane of the cluster within `tol`, and that intersection: the
/// vertex of a cluster too large to enumerate ([`MAX_ENUMERATED`]).
fn first_vertex(
    shifted: &[(Vector3<f64>, f64)],
    planes: &[usize],
    tol: f64,
) -> Option<([usize; 3], Vector3<f64>)> {
    let k = planes.len();
    for a in 0..k {
        for b in (a + 1)..k {
            for c in (b + 1)..k {
                let t = [planes[a], planes[b], planes[c]];
                let Some(x) = intersect(shifted, t) else {
                    continue;
                };
                if planes
                    .iter()
                    .all(|&i| shifted[i].0.dot(&x) <= shifted[i].1 + tol)
                {
                    return Some((t, x));
                }
            }
        }
    }
    None
}

/// `points` in order, each dropped when it is within `tol` of one kept before it (a grid of
/// cell `tol`, so linear in the count).
fn dedup_within(points: impl Iterator<Item = Vector3<f64>>, tol: f64) -> Vec<Vector3<f64>> {
    let cell = |x: &Vector3<f64>| x.map(|c| (c / tol).floor() as i64);
    let mut grid: HashMap<Vector3<i64>, Vec<usize>> = HashMap::new();
    let mut out: Vec<Vector3<f64>> = Vec::new();
    for x in points {
        let g = cell(&x);
        let mut dup = false;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = g + Vector3::new(dx, dy, dz);
                    if let Some(list) = grid.get(&key)
                        && list.iter().any(|&j| (out[j] - x).norm() <= tol)
                    {
                        dup = true;
                        break 'search;
                    }
                }
            }
        }
        if !dup {
            grid.entry(g).or_default().push(out.len());
            out.push(x);
        }
    }
    out
}

#[cfg(test)]
mod tests;
