//! Criterion benchmarks of the geometry module: hull construction, the size (minimum
//! enclosing sphere), and the erosion for the simulator's rounded collider on the largest
//! shipped mesh (`assets/meshes/`, by hull planes).

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::geometry::{Polyhedron, eroded_hull_vertices, hull_planes, min_enclosing_sphere};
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

/// The shipped mesh whose hull has the most face planes, as hull vertices in m, with its name
/// and plane count.
fn largest_mesh() -> (String, usize, Vec<Vector3<f64>>) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/meshes");
    let mut best = (String::new(), 0, Vec::new());
    for entry in std::fs::read_dir(dir).expect("assets/meshes") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "obj") {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("mesh");
        let pts: Vec<Vector3<f64>> = text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                Vector3::new(c[0], c[1], c[2]) * 1e-3
            })
            .collect();
        let hull = Polyhedron::from_points(&pts).unwrap().vertices().to_vec();
        let planes = hull_planes(&hull).unwrap().len();
        if planes > best.1 {
            best = (path.display().to_string(), planes, hull);
        }
    }
    best
}

fn bench(c: &mut Criterion) {
    let (name, planes, hull) = largest_mesh();
    eprintln!("erosion bench: {name}, {planes} face planes");
    c.bench_function("geometry/eroded_hull_vertices_largest_mesh", |b| {
        b.iter(|| eroded_hull_vertices(black_box(&hull), 5e-4).unwrap())
    });
    // The scenario's bound: 2502 points on a 2 cm sphere, a hull of 5000 triangular faces.
    let n = 2502;
    let sphere: Vec<Vector3<f64>> = (0..n)
        .map(|k| {
            let z = 1.0 - (2 * k + 1) as f64 / n as f64;
            let t = k as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            let r = (1.0 - z * z).sqrt();
            Vector3::new(r * t.cos(), r * t.sin(), z) * 0.02
        })
        .collect();
    c.bench_function("geometry/eroded_hull_vertices_5000_planes", |b| {
        b.iter(|| eroded_hull_vertices(black_box(&sphere), 5e-4).unwrap())
    });
    c.bench_function("geometry/hull_planes_5000_planes", |b| {
        b.iter(|| hull_planes(black_box(&sphere)).unwrap())
    });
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
