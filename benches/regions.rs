//! Criterion benchmarks of the independent-region constructions (thesis §2.3.4, §2.4.2–2.4.3).

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::geometry::primitives::{cuboid, regular_polygon};
use graspbench::geometry::{Polygon, Polyhedron};
use graspbench::regions::{
    SpatialModel, four_finger_regions, hard_finger_regions, soft_finger_regions,
    synthesize_spatial, synthesize_spatial_top, two_finger_regions,
};
use nalgebra::{Vector2, Vector3};
use std::hint::black_box;

/// A regular icosahedron (20 faces) of circumradius 0.05 m.
fn icosahedron() -> Polyhedron {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pts = Vec::new();
    for a in [-1.0, 1.0] {
        for b in [-t, t] {
            pts.push(Vector3::new(0.0, a, b));
            pts.push(Vector3::new(a, b, 0.0));
            pts.push(Vector3::new(b, 0.0, a));
        }
    }
    let s = 0.05 / (1.0 + t * t).sqrt();
    Polyhedron::from_points(&pts.iter().map(|p| p * s).collect::<Vec<_>>()).unwrap()
}

/// The hull of 102 points on an ellipsoid (semi-axes 5, 4, 3 cm; splitmix64 directions, seed
/// `seed`): 200 triangular faces, as a mesh hull has.
fn ellipsoid_hull(seed: u64) -> Polyhedron {
    let mut state = seed;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let axes = Vector3::new(0.05, 0.04, 0.03);
    let pts: Vec<_> = (0..102)
        .map(|_| {
            Vector3::new(next(), next(), next())
                .normalize()
                .component_mul(&axes)
        })
        .collect();
    Polyhedron::from_points(&pts).unwrap()
}

/// A sphere-like polyhedron: the hull of a Fibonacci lattice of 102 points on a sphere of
/// radius 5 cm, 200 nearly equal triangles (the hard case for the bounds: every inradius ties).
fn fibonacci_sphere() -> Polyhedron {
    let n = 102;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let pts: Vec<_> = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let rho = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vector3::new(rho * phi.cos(), rho * phi.sin(), z) * 0.05
        })
        .collect();
    Polyhedron::from_points(&pts).unwrap()
}

/// The angular margin the `scenario` binary's region figures use (`cli.rs`), rad.
const MARGIN: f64 = 1e-3;

fn bench_top_k(c: &mut Criterion) {
    let mut g = c.benchmark_group("regions/top16");
    g.sample_size(10);
    for (name, poly) in [
        ("ellipsoid_hull_200", ellipsoid_hull(1)),
        ("fibonacci_sphere_200", fibonacci_sphere()),
    ] {
        assert_eq!(poly.faces().len(), 200, "{name}");
        let model = SpatialModel::HardFingers { mu: 0.8 };
        let s = synthesize_spatial_top(&poly, model, 3, MARGIN, 16).unwrap();
        eprintln!("{name}: hard μ = 0.8, top 16: {}", s.counts);
        g.bench_function(format!("{name}_hard_triples"), |b| {
            b.iter(|| synthesize_spatial_top(black_box(&poly), model, 3, MARGIN, 16).unwrap())
        });
        let model = SpatialModel::SoftFingers { mu: 0.8 };
        let s = synthesize_spatial_top(&poly, model, 2, MARGIN, 16).unwrap();
        eprintln!("{name}: soft μ = 0.8, top 16: {}", s.counts);
        g.bench_function(format!("{name}_soft_pairs"), |b| {
            b.iter(|| synthesize_spatial_top(black_box(&poly), model, 2, MARGIN, 16).unwrap())
        });
    }
    let ico = icosahedron();
    let model = SpatialModel::HardFingers { mu: 0.8 };
    let s = synthesize_spatial_top(&ico, model, 3, MARGIN, 16).unwrap();
    eprintln!("icosahedron: hard μ = 0.8, top 16: {}", s.counts);
    g.bench_function("icosahedron_20_hard_triples", |b| {
        b.iter(|| synthesize_spatial_top(black_box(&ico), model, 3, MARGIN, 16).unwrap())
    });
    g.bench_function("icosahedron_20_hard_triples_exhaustive", |b| {
        b.iter(|| synthesize_spatial(black_box(&ico), model, 3, MARGIN).unwrap())
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    let quad = Polygon::new(vec![
        Vector2::new(0.0, 0.0),
        Vector2::new(0.12, 0.01),
        Vector2::new(0.10, 0.08),
        Vector2::new(0.02, 0.06),
    ])
    .unwrap();
    let (e0, e2) = (quad.edge(0).unwrap(), quad.edge(2).unwrap());
    c.bench_function("regions/2d_two_finger_friction", |b| {
        b.iter(|| two_finger_regions(black_box(&e0), black_box(&e2), 0.5, 0.01).unwrap())
    });
    let pent = regular_polygon(5, 0.05, 0.2).unwrap();
    let e: Vec<_> = pent.edges().collect();
    let quadruple = [e[0], e[1], e[2], e[3]];
    c.bench_function("regions/2d_four_finger_frictionless", |b| {
        b.iter(|| four_finger_regions(black_box(&quadruple), 0.01).unwrap())
    });
    let cube = cuboid(0.04, 0.04, 0.04).unwrap();
    let faces = ["+x", "-x", "+y"].map(|n| cube.face_by_name(n).unwrap());
    c.bench_function("regions/3d_two_soft_fingers_cube", |b| {
        b.iter(|| soft_finger_regions(black_box(&cube), [faces[0], faces[1]], 0.8, 0.01).unwrap())
    });
    c.bench_function("regions/3d_three_hard_fingers_cube", |b| {
        b.iter(|| hard_finger_regions(black_box(&cube), faces, 0.5, 0.01).unwrap())
    });
    let ico = icosahedron();
    assert_eq!(ico.faces().len(), 20);
    c.bench_function("regions/synthesis_20_faces_soft_pairs", |b| {
        b.iter(|| {
            synthesize_spatial(
                black_box(&ico),
                SpatialModel::SoftFingers { mu: 0.5 },
                2,
                0.01,
            )
            .unwrap()
        })
    });
    c.bench_function("regions/synthesis_20_faces_hard_triples", |b| {
        b.iter(|| {
            synthesize_spatial(
                black_box(&ico),
                SpatialModel::HardFingers { mu: 0.5 },
                3,
                0.01,
            )
            .unwrap()
        })
    });
}

criterion_group!(benches, bench, bench_top_k);
criterion_main!(benches);
