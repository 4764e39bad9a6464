//! Erosion of a convex hull so that rounding it restores the nominal faces.
//!
//! Rapier's `round_convex_hull(points, r)` is the Minkowski sum of the hull with a ball of
//! radius r: it grows the object by r. To keep the object's faces where the caller put them we
//! round the hull's *erosion* `P ⊖ B_r = { x : nᵢ·x ≤ dᵢ − r }` instead: `(P ⊖ B_r) ⊕ B_r` has
//! exactly the faces of P (for every face that survives the erosion) and rounded edges and
//! corners of radius r.

use super::SimError;
use super::convert::p;
use crate::geometry::GeometryError;
use nalgebra::{Point3, Vector3};
use rapier3d_f64::math::Vector;

/// The distinct face planes `(n, d)` (outward unit normal, `n·x = d` on the face) of the hull
/// ([`crate::geometry::hull_planes`], the count the scenario checks against
/// [`crate::geometry::MAX_ERODED_PLANES`]).
#[cfg(test)]
pub(crate) fn hull_planes(points: &[Point3<f64>]) -> Result<Vec<(Vector3<f64>, f64)>, SimError> {
    let pts: Vec<Vector3<f64>> = points.iter().map(|q| q.coords).collect();
    crate::geometry::hull_planes(&pts).map_err(|_| SimError::InvalidObject {
        field: "vertices_O".into(),
        value: points.len() as f64,
        reason: "the convex hull is degenerate",
    })
}

/// Vertices of the hull of `points` eroded by `r ≥ 0` (module docs), found by polar duality
/// ([`crate::geometry::eroded_hull_vertices`]); `points` themselves when `r` is 0.
pub(crate) fn eroded_vertices(points: &[Point3<f64>], r: f64) -> Result<Vec<Vector>, SimError> {
    if r == 0.0 {
        return Ok(points.iter().map(p).collect());
    }
    let pts: Vec<Vector3<f64>> = points.iter().map(|q| q.coords).collect();
    let out = crate::geometry::eroded_hull_vertices(&pts, r).map_err(|e| match e {
        GeometryError::ErodedAway { .. } => SimError::InvalidObject {
            field: "round_radius".into(),
            value: r,
            reason: "the rounding radius erodes the hull to nothing (must be well below the \
                     object's inradius)",
        },
        _ => SimError::InvalidObject {
            field: "vertices_O".into(),
            value: points.len() as f64,
            reason: "the convex hull is degenerate",
        },
    })?;
    Ok(out.iter().map(|x| Vector::new(x.x, x.y, x.z)).collect())
}

#[cfg(test)]
mod tests {
    use super::super::convert::to_na;
    use super::*;
    use rapier3d_f64::parry::shape::RoundShape;

    fn cube(h: f64) -> Vec<Point3<f64>> {
        (0..8)
            .map(|k| {
                let s = |b: usize| if k & b == 0 { -h } else { h };
                Point3::new(s(1), s(2), s(4))
            })
            .collect()
    }

    #[test]
    fn eroded_cube_is_smaller_cube() {
        let v = eroded_vertices(&cube(0.02), 0.001).expect("erodes");
        assert_eq!(v.len(), 8, "{v:?}");
        for q in &v {
            for c in [q.x, q.y, q.z] {
                assert!((c.abs() - 0.019).abs() < 1e-12, "vertex coordinate {c}");
            }
        }
    }

    /// Rounding the eroded hull restores the nominal faces: the support distance along every
    /// face normal equals the original one, for a cube and an irregular tetrahedron.
    #[test]
    fn rounded_eroded_hull_keeps_faces() {
        use rapier3d_f64::parry::shape::ConvexPolyhedron;
        let tet = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.05, 0.0, 0.0),
            Point3::new(0.01, 0.04, 0.0),
            Point3::new(0.02, 0.01, 0.03),
        ];
        for pts in [cube(0.02), tet] {
            let r = 0.0015;
            let eroded = eroded_vertices(&pts, r).expect("erodes");
            let inner = ConvexPolyhedron::from_convex_hull(&eroded).expect("hull");
            let shape = RoundShape {
                inner_shape: inner,
                border_radius: r,
            };
            for (n, d) in hull_planes(&pts).expect("planes") {
                let sup = rapier3d_f64::parry::shape::SupportMap::local_support_point(
                    &shape,
                    Vector::new(n.x, n.y, n.z),
                );
                let h = n.dot(&to_na(sup));
                assert!(
                    (h - d).abs() < 1e-12,
                    "face n {n:?}: support {h} vs nominal {d}"
                );
            }
        }
    }

    #[test]
    fn too_large_radius_is_an_error() {
        assert!(matches!(
            eroded_vertices(&cube(0.02), 0.03),
            Err(SimError::InvalidObject { .. })
        ));
        let flat = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
        ];
        assert!(matches!(
            hull_planes(&flat),
            Err(SimError::InvalidObject { .. })
        ));
    }
}
