//! Criterion benchmarks of the geometry module: hull construction and the size (minimum
//! enclosing sphere).

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::geometry::{Polyhedron, min_enclosing_sphere};
use nalgebra::Vector3;
use std::hint::black_box;

fn cloud(n: usize) -> Vec<Vector3<f64>> {
    let mut s = 0x1234_5678_9ABC_DEF0u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..n)
        .map(|_| Vector3::new(next(), next(), next()))
        .collect()
}

fn bench(c: &mut Criterion) {
    let pts = cloud(200);
    c.bench_function("geometry/polyhedron_from_200_points", |b| {
        b.iter(|| Polyhedron::from_points(black_box(&pts)).unwrap())
    });
    c.bench_function("geometry/min_enclosing_sphere_200", |b| {
        b.iter(|| min_enclosing_sphere(black_box(&pts)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
