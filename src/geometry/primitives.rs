//! Primitive objects with validated parameters (SI meters) and stable, named faces.
//!
//! Face naming (look faces up with [`Polyhedron::face_by_name`]; indices are in this order):
//! - [`cuboid`], [`square_peg`]: `"+x", "-x", "+y", "-y", "+z", "-z"` (indices 0–5), named by
//!   their outward normal.
//! - [`prism`], [`regular_prism`], [`triangular_prism`], [`triangular_ring_prism`]:
//!   `"side0" … "side{n-1}"` (index `i`: the face over base edge `i`, from base vertex `i` to
//!   `i + 1`), then `"top"` (+z, index n) and `"bottom"` (−z, index n + 1).
//! - [`regular_tetrahedron`]: `"face0" … "face3"`, face `i` opposite vertex `i`.
//!
//! Every solid is centered: the box and prisms on their centroid's axis with z ∈ [−h/2, h/2],
//! the tetrahedron on its centroid.

use std::f64::consts::TAU;

use nalgebra::{Vector2, Vector3};

use super::error::GeometryError;
use super::polygon::{Polygon, PolygonWithHoles};
use super::polyhedron::Polyhedron;

fn positive(name: &'static str, value: f64) -> Result<f64, GeometryError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GeometryError::InvalidParameter {
            name,
            value,
            requirement: "must be finite and > 0",
        })
    }
}

/// A box with side lengths `a`, `b`, `c` (m) along x, y, z, centered at the origin.
///
/// Vertex `i` has coordinates `(±a/2, ±b/2, ±c/2)` with the sign of x/y/z set by bit 0/1/2 of
/// `i`. Faces `"+x", "-x", "+y", "-y", "+z", "-z"`.
///
/// ```
/// use graspbench::geometry::primitives::cuboid;
/// let b = cuboid(0.04, 0.04, 0.04).unwrap();
/// let top = b.face(b.face_by_name("+z").unwrap()).unwrap();
/// assert!((top.normal().z - 1.0).abs() < 1e-15);
/// ```
pub fn cuboid(a: f64, b: f64, c: f64) -> Result<Polyhedron, GeometryError> {
    let h = Vector3::new(positive("a", a)?, positive("b", b)?, positive("c", c)?) / 2.0;
    let vertices = (0..8)
        .map(|i| {
            Vector3::new(
                if i & 1 == 0 { -h.x } else { h.x },
                if i & 2 == 0 { -h.y } else { h.y },
                if i & 4 == 0 { -h.z } else { h.z },
            )
        })
        .collect();
    let faces = vec![
        vec![1, 3, 7, 5],
        vec![0, 4, 6, 2],
        vec![2, 6, 7, 3],
        vec![0, 1, 5, 4],
        vec![4, 5, 7, 6],
        vec![0, 2, 3, 1],
    ];
    let names = ["+x", "-x", "+y", "-y", "+z", "-z"]
        .map(String::from)
        .to_vec();
    Polyhedron::from_faces(vertices, faces, Some(names))
}

/// A square peg: a `side × side × length` box (m), long along z. Faces as [`cuboid`].
pub fn square_peg(side: f64, length: f64) -> Result<Polyhedron, GeometryError> {
    cuboid(positive("side", side)?, side, positive("length", length)?)
}

/// Extrusion of a convex CCW polygon in the xy-plane along z, z ∈ [−height/2, height/2].
///
/// Vertices: base vertex `i` at the bottom is vertex `i`, at the top `n + i`. Faces
/// `"side0" … "side{n-1}"`, `"top"`, `"bottom"` (see the module docs).
pub fn prism(base: &Polygon, height: f64) -> Result<Polyhedron, GeometryError> {
    let h = positive("height", height)? / 2.0;
    if !base.is_convex() {
        return Err(GeometryError::InvalidParameter {
            name: "base",
            value: base.area(),
            requirement: "base polygon must be convex",
        });
    }
    let n = base.len();
    let mut vertices: Vec<Vector3<f64>> = base
        .vertices()
        .iter()
        .map(|p| Vector3::new(p.x, p.y, -h))
        .collect();
    vertices.extend(base.vertices().iter().map(|p| Vector3::new(p.x, p.y, h)));
    let mut faces: Vec<Vec<usize>> = (0..n)
        .map(|i| vec![i, (i + 1) % n, n + (i + 1) % n, n + i])
        .collect();
    faces.push((n..2 * n).collect());
    faces.push((0..n).rev().collect());
    let mut names: Vec<String> = (0..n).map(|i| format!("side{i}")).collect();
    names.push("top".into());
    names.push("bottom".into());
    Polyhedron::from_faces(vertices, faces, Some(names))
}

/// A regular polygon with `n ≥ 3` vertices on a circle of radius `circumradius` (m) about the
/// origin, vertex `k` at angle `phase + 2πk/n` (rad), CCW.
pub fn regular_polygon(n: usize, circumradius: f64, phase: f64) -> Result<Polygon, GeometryError> {
    if n < 3 {
        return Err(GeometryError::InvalidCount {
            name: "n",
            value: n,
            min: 3,
        });
    }
    let r = positive("circumradius", circumradius)?;
    if !phase.is_finite() {
        return Err(GeometryError::InvalidParameter {
            name: "phase",
            value: phase,
            requirement: "must be finite",
        });
    }
    Polygon::new(
        (0..n)
            .map(|k| {
                let t = phase + TAU * k as f64 / n as f64;
                Vector2::new(r * t.cos(), r * t.sin())
            })
            .collect(),
    )
}

/// An axis-aligned `a × b` rectangle (m) centered at the origin; edge 0 is the bottom (−y) edge.
pub fn rectangle(a: f64, b: f64) -> Result<Polygon, GeometryError> {
    let (x, y) = (positive("a", a)? / 2.0, positive("b", b)? / 2.0);
    Polygon::new(vec![
        Vector2::new(-x, -y),
        Vector2::new(x, -y),
        Vector2::new(x, y),
        Vector2::new(-x, y),
    ])
}

/// A regular `n`-prism (`n ≥ 3`): base vertices on a circle of radius `circumradius` (m), vertex
/// `k` at angle `2πk/n` from +x, extruded `height` (m) along z. Faces as [`prism`].
pub fn regular_prism(
    n: usize,
    circumradius: f64,
    height: f64,
) -> Result<Polyhedron, GeometryError> {
    prism(&regular_polygon(n, circumradius, 0.0)?, height)
}

/// A prism over an equilateral triangle of side `side` (m), `height` (m) along z; the triangle's
/// vertex 0 lies on +x. Faces as [`prism`].
pub fn triangular_prism(side: f64, height: f64) -> Result<Polyhedron, GeometryError> {
    regular_prism(3, positive("side", side)? / 3f64.sqrt(), height)
}

/// A regular tetrahedron with edge length `edge` (m), centered at its centroid; vertices at
/// `(±1, ±1, ±1)·edge/(2√2)` with an even number of minus signs, in the order
/// `(+,+,+), (+,−,−), (−,+,−), (−,−,+)`. Face `"face{i}"` is opposite vertex `i`.
pub fn regular_tetrahedron(edge: f64) -> Result<Polyhedron, GeometryError> {
    let s = positive("edge", edge)? / (2.0 * 2f64.sqrt());
    let vertices: Vec<Vector3<f64>> =
        [(1., 1., 1.), (1., -1., -1.), (-1., 1., -1.), (-1., -1., 1.)]
            .iter()
            .map(|&(x, y, z)| Vector3::new(x, y, z) * s)
            .collect();
    let faces = (0..4)
        .map(|i| {
            let mut f: Vec<usize> = (0..4).filter(|&j| j != i).collect();
            let (a, b, c) = (vertices[f[0]], vertices[f[1]], vertices[f[2]]);
            // Wind CCW seen from outside: the normal must point away from the centroid (origin).
            if (b - a).cross(&(c - a)).dot(&a) < 0.0 {
                f.swap(1, 2);
            }
            f
        })
        .collect();
    let names = (0..4).map(|i| format!("face{i}")).collect();
    Polyhedron::from_faces(vertices, faces, Some(names))
}

/// The planar triangular ring of thesis Fig. 3.6: an equilateral triangle of side `outer_side`
/// (m) with a concentric equilateral hole of side `inner_side < outer_side`, same orientation,
/// both centered at the origin with vertex 0 on +y.
///
/// Boundary edges ([`PolygonWithHoles::boundary_edges`]): 0–2 outer (normals outward), 3–5 the
/// hole's (normals into the hole); edge `3 + i` is parallel to outer edge `i`.
pub fn triangular_ring(
    outer_side: f64,
    inner_side: f64,
) -> Result<PolygonWithHoles, GeometryError> {
    let outer_side = positive("outer_side", outer_side)?;
    let inner_side = positive("inner_side", inner_side)?;
    if inner_side >= outer_side {
        return Err(GeometryError::InvalidParameter {
            name: "inner_side",
            value: inner_side,
            requirement: "must be smaller than outer_side",
        });
    }
    let phase = TAU / 4.0;
    let outer = regular_polygon(3, outer_side / 3f64.sqrt(), phase)?;
    let hole = regular_polygon(3, inner_side / 3f64.sqrt(), phase)?;
    PolygonWithHoles::new(outer, vec![hole])
}

/// The outer triangle of [`triangular_ring`] extruded `thickness` (m) along z, for 3D use
/// (its convex hull; the hole is not part of a convex polyhedron). Faces as [`prism`]:
/// `"side{i}"` lies over outer ring edge `i`.
pub fn triangular_ring_prism(outer_side: f64, thickness: f64) -> Result<Polyhedron, GeometryError> {
    let outer = regular_polygon(
        3,
        positive("outer_side", outer_side)? / 3f64.sqrt(),
        TAU / 4.0,
    )?;
    prism(&outer, thickness)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn face_normal(p: &Polyhedron, name: &str) -> Vector3<f64> {
        p.face(p.face_by_name(name).unwrap()).unwrap().normal()
    }

    #[test]
    fn cuboid_faces_are_named_by_normal() {
        let b = cuboid(1.0, 2.0, 3.0).unwrap();
        for (name, n) in [
            ("+x", Vector3::x()),
            ("-x", -Vector3::x()),
            ("+y", Vector3::y()),
            ("-y", -Vector3::y()),
            ("+z", Vector3::z()),
            ("-z", -Vector3::z()),
        ] {
            assert!((face_normal(&b, name) - n).norm() < 1e-15, "{name}");
        }
        assert!((b.volume() - 6.0).abs() < 1e-14);
        assert!((b.size() - 14f64.sqrt()).abs() < 1e-12);
        assert_eq!(b.face_by_name("nope"), None);
        let peg = square_peg(0.02, 0.1).unwrap();
        assert!((face_normal(&peg, "+z") - Vector3::z()).norm() < 1e-15);
        assert!((peg.volume() - 0.02 * 0.02 * 0.1).abs() < 1e-18);
    }

    #[test]
    fn prisms_and_tetrahedron() {
        for n in 3..9 {
            let (r, h) = (0.5, 0.8);
            let p = regular_prism(n, r, h).unwrap();
            let area = 0.5 * n as f64 * r * r * (TAU / n as f64).sin();
            assert!((p.volume() - area * h).abs() < 1e-13, "n={n}");
            assert_eq!(p.faces().len(), n + 2);
            for i in 0..n {
                let mid = (i as f64 + 0.5) * TAU / n as f64;
                let expect = Vector3::new(mid.cos(), mid.sin(), 0.0);
                assert!((face_normal(&p, &format!("side{i}")) - expect).norm() < 1e-12);
            }
            assert!((face_normal(&p, "top") - Vector3::z()).norm() < 1e-15);
            assert!((face_normal(&p, "bottom") + Vector3::z()).norm() < 1e-15);
        }
        let e = 0.1;
        let t = regular_tetrahedron(e).unwrap();
        let vol = e.powi(3) / (6.0 * 2f64.sqrt());
        assert!(
            (t.volume() - vol).abs() < 1e-15 * vol.max(1.0),
            "{} vs {vol}",
            t.volume()
        );
        // Circumradius of the regular tetrahedron: e·√(3/8).
        assert!((t.size() - 2.0 * e * (3.0f64 / 8.0).sqrt()).abs() < 1e-14);
        for i in 0..4 {
            let n = face_normal(&t, &format!("face{i}"));
            assert!(
                n.dot(&t.vertices()[i]) < 0.0,
                "face{i} must face away from vertex {i}"
            );
        }
        let tp = triangular_prism(0.1, 0.02).unwrap();
        assert!((tp.volume() - 3f64.sqrt() / 4.0 * 0.01 * 0.02).abs() < 1e-16);
    }

    #[test]
    fn ring_of_fig_3_6() {
        let ring = triangular_ring(0.1, 0.05).unwrap();
        let s3 = 3f64.sqrt();
        assert!((ring.area() - s3 / 4.0 * (0.01 - 0.0025)).abs() < 1e-15);
        let edges = ring.boundary_edges();
        for i in 0..3 {
            assert!(
                (edges[i].normal + edges[3 + i].normal).norm() < 1e-12,
                "hole edge {} must face outer edge {i} (normal into the hole)",
                3 + i
            );
        }
        let prism = triangular_ring_prism(0.1, 0.01).unwrap();
        for (i, e) in edges.iter().take(3).enumerate() {
            let n = face_normal(&prism, &format!("side{i}"));
            assert!((n.xy() - e.normal).norm() < 1e-12);
        }
    }

    #[test]
    fn invalid_parameters_are_errors() {
        assert!(matches!(
            cuboid(1.0, -1.0, 1.0),
            Err(GeometryError::InvalidParameter { name: "b", .. })
        ));
        assert!(matches!(
            cuboid(f64::NAN, 1.0, 1.0),
            Err(GeometryError::InvalidParameter { name: "a", .. })
        ));
        assert!(matches!(
            regular_prism(2, 1.0, 1.0),
            Err(GeometryError::InvalidCount { name: "n", .. })
        ));
        assert!(matches!(
            regular_tetrahedron(0.0),
            Err(GeometryError::InvalidParameter { name: "edge", .. })
        ));
        assert!(matches!(
            triangular_ring(0.1, 0.2),
            Err(GeometryError::InvalidParameter {
                name: "inner_side",
                ..
            })
        ));
        assert!(matches!(
            square_peg(0.01, f64::INFINITY),
            Err(GeometryError::InvalidParameter { name: "length", .. })
        ));
    }
}
