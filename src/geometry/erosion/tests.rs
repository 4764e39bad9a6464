//! The dual erosion against the plane-triple enumeration it replaced (kept here as the
//! reference): the same vertices, bit for bit and in the same order, on random hulls, on
//! symmetric hulls with vertices of four and more planes, on every primitive and on the
//! shipped meshes.

use super::*;
use crate::geometry::{Polyhedron, primitives};

/// The enumeration the simulator used up to graspbench issue 14: every plane triple
/// intersected and tested against every plane, O(F⁴).
fn reference(points: &[Vector3<f64>], r: f64) -> Option<Vec<Vector3<f64>>> {
    let planes = hull_planes(points).ok()?;
    let scale = planes
        .iter()
        .map(|(_, d)| d.abs())
        .fold(0.0, f64::max)
        .max(r);
    let tol = 1e-10 * scale;
    let shifted: Vec<(Vector3<f64>, f64)> = planes.iter().map(|(n, d)| (*n, d - r)).collect();
    let mut out: Vec<Vector3<f64>> = Vec::new();
    let f = shifted.len();
    for i in 0..f {
        for j in (i + 1)..f {
            for k in (j + 1)..f {
                let m = Matrix3::from_rows(&[
                    shifted[i].0.transpose(),
                    shifted[j].0.transpose(),
                    shifted[k].0.transpose(),
                ]);
                if m.determinant().abs() < 1e-9 {
                    continue;
                }
                let Some(x) = m
                    .try_inverse()
                    .map(|mi| mi * Vector3::new(shifted[i].1, shifted[j].1, shifted[k].1))
                else {
                    continue;
                };
                let inside = shifted.iter().all(|(n, d)| n.dot(&x) <= d + tol);
                if inside && !out.iter().any(|y| (y - x).norm() <= tol) {
                    out.push(x);
                }
            }
        }
    }
    let pts: Vec<PVector> = out.iter().map(|x| PVector::new(x.x, x.y, x.z)).collect();
    if out.len() < 4 || parry3d_f64::transformation::try_convex_hull(&pts).is_err() {
        return None;
    }
    Some(out)
}

/// Asserts that both erosions agree bit for bit (or both find nothing).
fn assert_same(what: &str, points: &[Vector3<f64>], r: f64) -> usize {
    let old = reference(points, r);
    let new = eroded_hull_vertices(points, r).ok();
    match (&old, &new) {
        (Some(a), Some(b)) => {
            assert_eq!(
                a.len(),
                b.len(),
                "{what}, r = {r:e}: {} vs {} vertices",
                a.len(),
                b.len()
            );
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                let bits = |v: &Vector3<f64>| v.map(f64::to_bits);
                assert_eq!(
                    bits(x),
                    bits(y),
                    "{what}, r = {r:e}: vertex {k}: {x:?} vs {y:?}"
                );
            }
            a.len()
        }
        (None, None) => 0,
        _ => panic!(
            "{what}, r = {r:e}: reference {:?} vertices, dual {:?}",
            old.map(|v| v.len()),
            new.map(|v| v.len())
        ),
    }
}

fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random hulls compared by default; the environment variable `EROSION_SEEDS` overrides it
/// (the change was checked with 20 000).
const SEEDS: u64 = 3000;

#[test]
fn random_hulls_erode_as_the_enumeration_did() {
    let seeds: u64 = std::env::var("EROSION_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEEDS);
    let mut compared = 0;
    for seed in 0..seeds {
        let mut next = rng(seed);
        let n = 5 + (next() * 60.0) as usize;
        // Anisotropic clouds, 1–6 cm, some squashed.
        let ext = Vector3::new(
            0.01 + 0.05 * next(),
            0.01 + 0.05 * next(),
            0.01 + 0.05 * next(),
        );
        let pts: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5).component_mul(&ext))
            .collect();
        let r = [1e-4, 5e-4, 2e-3, 6e-3][seed as usize % 4];
        if assert_same(&format!("seed {seed}"), &pts, r) > 0 {
            compared += 1;
        }
    }
    assert!(
        compared > seeds as usize * 2 / 3,
        "only {compared} of {seeds} random hulls survived erosion"
    );
}

/// Vertices where four or more planes meet (the dual hull triangulates their facet).
#[test]
fn symmetric_hulls_erode_as_the_enumeration_did() {
    let a = 0.02;
    let octahedron: Vec<Vector3<f64>> = [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
    ]
    .iter()
    .map(|v| v * a)
    .collect();
    let cone = |n: usize, apexes: &[f64]| {
        let mut p: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                Vector3::new(a * t.cos(), a * t.sin(), 0.0)
            })
            .collect();
        p.extend(apexes.iter().map(|z| Vector3::new(0.0, 0.0, *z)));
        p
    };
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut icosahedron = Vec::new();
    for s in [-1.0, 1.0] {
        for t in [-1.0, 1.0] {
            icosahedron.push(Vector3::new(0.0, s, t * phi) * a / 2.0);
            icosahedron.push(Vector3::new(s, t * phi, 0.0) * a / 2.0);
            icosahedron.push(Vector3::new(t * phi, 0.0, s) * a / 2.0);
        }
    }
    let cases = [
        ("octahedron", octahedron),
        ("square pyramid", cone(4, &[0.03])),
        ("40-gon pyramid", cone(40, &[0.03])),
        ("24-gon bipyramid", cone(24, &[0.03, -0.02])),
        ("icosahedron", icosahedron),
    ];
    for (what, pts) in &cases {
        for r in [1e-4, 5e-4, 2e-3] {
            assert!(
                assert_same(what, pts, r) > 0,
                "{what}, r = {r}: eroded away"
            );
        }
    }
}

#[test]
fn every_primitive_erodes_as_the_enumeration_did() {
    let shapes: Vec<(String, Polyhedron)> = [
        ("cube".to_string(), primitives::cuboid(0.04, 0.04, 0.04)),
        ("box".to_string(), primitives::cuboid(0.05, 0.03, 0.02)),
        ("square peg".to_string(), primitives::square_peg(0.04, 0.12)),
        (
            "tetrahedron".to_string(),
            primitives::regular_tetrahedron(0.06),
        ),
        (
            "triangular prism".to_string(),
            primitives::triangular_prism(0.05, 0.03),
        ),
        (
            "triangular ring prism".to_string(),
            primitives::triangular_ring_prism(0.12, 0.02),
        ),
    ]
    .into_iter()
    .chain([3, 4, 6, 17, 40, 126].map(|n| {
        (
            format!("{n}-prism"),
            primitives::regular_prism(n, 0.02, 0.04),
        )
    }))
    .map(|(w, p)| (w, p.expect("primitive")))
    .collect();
    for (what, poly) in &shapes {
        for r in [5e-4, 1e-3] {
            assert!(
                assert_same(what, poly.vertices(), r) > 0,
                "{what} eroded away"
            );
        }
    }
}

/// The shipped meshes (`assets/meshes/`, millimetres), as a scenario builds their hull.
fn shipped_mesh_hulls() -> Vec<(String, Polyhedron)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/meshes");
    let mut out = Vec::new();
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("assets/meshes")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    for path in files {
        // The generator writes `v x y z` lines only (no `w`, no colours).
        let text = std::fs::read_to_string(&path).expect("mesh file");
        let pts: Vec<Vector3<f64>> = text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l
                    .split_whitespace()
                    .map(|x| x.parse().expect("number"))
                    .collect();
                Vector3::new(c[0], c[1], c[2]) * 1e-3
            })
            .collect();
        let poly = Polyhedron::from_points(&pts).expect("hull");
        out.push((path.display().to_string(), poly));
    }
    out
}

#[test]
fn shipped_meshes_erode_as_the_enumeration_did() {
    let meshes = shipped_mesh_hulls();
    assert!(meshes.len() >= 3, "{} meshes", meshes.len());
    for (what, poly) in &meshes {
        let planes = hull_planes(poly.vertices()).expect("planes").len();
        assert!(planes > 128, "{what}: only {planes} planes");
        assert!(
            assert_same(what, poly.vertices(), 5e-4) > 0,
            "{what} eroded away"
        );
    }
}

/// A radius that leaves nothing is an error, and so is a non-positive or non-finite one.
#[test]
fn a_radius_beyond_the_inradius_is_eroded_away() {
    let cube = primitives::cuboid(0.04, 0.04, 0.04).expect("cube");
    for r in [0.03, 0.02, 0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                eroded_hull_vertices(cube.vertices(), r),
                Err(GeometryError::ErodedAway { .. })
            ),
            "r = {r}"
        );
    }
}

/// A thin slab whose vertex centroid sits near a face: the interior point comes from the LP
/// and the result is still the enumeration's.
#[test]
fn an_off_centre_centroid_falls_back_to_the_inscribed_ball() {
    // Many vertices crowded near the top face pull the centroid up against it.
    let mut pts = vec![
        Vector3::new(-0.03, -0.03, 0.0),
        Vector3::new(0.03, -0.03, 0.0),
        Vector3::new(0.0, 0.04, 0.0),
    ];
    for k in 0..60 {
        let t = std::f64::consts::TAU * k as f64 / 60.0;
        pts.push(Vector3::new(0.01 * t.cos(), 0.01 * t.sin(), 0.004));
    }
    let planes = hull_planes(&pts).expect("planes");
    let c = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    let r = 1e-3;
    let slack: Vec<f64> = planes.iter().map(|(n, d)| d - r - n.dot(&c)).collect();
    let lo = slack.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = slack.iter().copied().fold(0.0, f64::max);
    assert!(
        lo <= 0.01 * hi,
        "the centroid is not off centre: slack {lo:e} of {hi:e}"
    );
    assert!(assert_same("slab", &pts, r) > 0);
}
