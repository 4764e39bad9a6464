//! The distinct face planes of a convex hull, and how many of them a rounded collider can be
//! built from.
//!
//! A hull given by points is triangulated by parry's quickhull; coplanar triangles share a face
//! plane. [`hull_planes()`] lists each plane once. The simulator rounds an object's collider by
//! eroding these planes ([`super::eroded_hull_vertices`], by polar duality), and the scenario
//! bounds the plane count ([`MAX_ERODED_PLANES`]) when it reads an object, because two steps
//! here and there are still quadratic in it.

use super::error::GeometryError;
use nalgebra::Vector3;
use parry3d_f64::math::Vector as PVector;

/// The most distinct face planes a convex hull may have for the simulator to round its
/// collider. The erosion itself is O(F log F) in the plane count F
/// ([`super::eroded_hull_vertices`]), but two steps are quadratic: [`hull_planes()`] compares
/// each hull triangle with the planes found so far (O(T·F), T ≈ 2F triangles), and the
/// erosion tests each plane that the erosion removes against every eroded vertex (O(F·V),
/// V ≈ 2F). 5 000 planes bound both to about 5·10⁷ plane tests, well under a second, done
/// once per object (the shipped meshes in `assets/meshes/` have 188–256). The largest prism
/// has 4 998 sides (n + 2 planes). Scenarios with more planes are rejected when they are read,
/// naming the file, the field and the count.
pub const MAX_ERODED_PLANES: usize = 5_000;

/// The distinct face planes `(n, d)` of the convex hull of `points` (outward unit normal `n`,
/// `n·x = d` on the face), in parry's triangle order, each plane once.
///
/// Triangles with a doubled area below `1e-14 · scale²` (`scale`: the largest distance of a hull
/// vertex from the vertices' centroid) are slivers whose plane the neighbouring triangles carry;
/// two triangles share a plane when their normals agree to `1 − n·m < 1e-10` and their offsets to
/// `1e-10 · scale`. Linear in the hull's triangles times its planes.
///
/// # Errors
/// [`GeometryError::HullFailed`] when parry finds no hull, or the hull has fewer than 4 vertices
/// or 4 distinct planes (not a solid).
pub fn hull_planes(points: &[Vector3<f64>]) -> Result<Vec<(Vector3<f64>, f64)>, GeometryError> {
    let pts: Vec<PVector> = points.iter().map(|p| PVector::new(p.x, p.y, p.z)).collect();
    let (verts, tris) = parry3d_f64::transformation::try_convex_hull(&pts).map_err(|e| {
        GeometryError::HullFailed {
            reason: format!("{e:?}"),
        }
    })?;
    let verts: Vec<Vector3<f64>> = verts
        .into_iter()
        .map(|v| Vector3::new(v.x, v.y, v.z))
        .collect();
    if verts.len() < 4 {
        return Err(GeometryError::HullFailed {
            reason: format!("the hull has {} vertices, a solid needs 4", verts.len()),
        });
    }
    let centroid = verts.iter().sum::<Vector3<f64>>() / verts.len() as f64;
    let scale = verts
        .iter()
        .map(|q| (q - centroid).norm())
        .fold(0.0, f64::max);
    let mut planes: Vec<(Vector3<f64>, f64)> = Vec::new();
    for t in &tris {
        let [a, b, c] = t.map(|i| verts[i as usize]);
        let cr = (b - a).cross(&(c - a));
        let area2 = cr.norm();
        if area2 <= 1e-14 * scale * scale {
            continue; // sliver triangle: its plane is carried by its neighbours
        }
        let mut n = cr / area2;
        if n.dot(&(centroid - a)) > 0.0 {
            n = -n;
        }
        let d = n.dot(&a);
        let dup = planes
            .iter()
            .any(|(m, e)| m.dot(&n) > 1.0 - 1e-10 && (e - d).abs() <= 1e-10 * scale);
        if !dup {
            planes.push((n, d));
        }
    }
    if planes.len() < 4 {
        return Err(GeometryError::HullFailed {
            reason: format!(
                "the hull has {} distinct face planes, a solid needs 4",
                planes.len()
            ),
        });
    }
    Ok(planes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On exact prisms the plane count equals the merged face count of the geometry's own
    /// construction (independent of the hull), n + 2.
    #[test]
    fn prism_planes_are_its_faces() {
        for n in [3, 6, 40, 126, 200, 1000] {
            let p = crate::geometry::primitives::regular_prism(n, 0.02, 0.04).expect("prism");
            let planes = hull_planes(p.vertices()).expect("planes");
            assert_eq!(planes.len(), n + 2, "n = {n}: {} planes", planes.len());
            assert_eq!(p.faces().len(), n + 2);
        }
    }

    #[test]
    fn flat_point_sets_have_no_planes() {
        let flat = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(1.0, 1.0, 0.0),
        ];
        assert!(matches!(
            hull_planes(&flat),
            Err(GeometryError::HullFailed { .. })
        ));
    }
}
