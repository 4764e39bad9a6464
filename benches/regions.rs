//! Criterion benchmarks of the independent-region constructions (thesis §2.3.4, §2.4.2–2.4.3).

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::geometry::primitives::{cuboid, regular_polygon};
use graspbench::geometry::{Polygon, Polyhedron};
use graspbench::regions::{
    SpatialModel, four_finger_regions, hard_finger_regions, soft_finger_regions,
    synthesize_spatial, two_finger_regions,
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

criterion_group!(benches, bench);
criterion_main!(benches);
