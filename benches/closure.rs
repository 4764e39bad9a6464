//! Benchmarks of the closure tests (graspbench issue 2, item 5): planar predicates, the
//! exact-cone SOCP, the linearized LP and the Ferrari–Canny ε.

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::closure::{planar, quality, spatial};
use graspbench::contact::{ContactModel, Linearization, PlanarContact, PlanarModel, PointContact};
use nalgebra::{Point3, Vector2, Vector3};
use std::hint::black_box;

fn three_hard_fingers(mu: f64) -> Vec<PointContact> {
    (0..3)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0 + 0.1;
            let n = Vector3::new(a.cos(), a.sin(), 0.2).normalize();
            PointContact::new(Point3::from(n * 0.04), n, ContactModel::HardFinger { mu })
                .expect("valid contact")
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let f = PlanarModel::Friction { mu: 0.4 };
    let p = Vector2::new(-1.0, 0.1);
    let q = Vector2::new(1.0, -0.05);
    let two = [
        PlanarContact::point(p, -Vector2::x(), f).expect("valid"),
        PlanarContact::point(q, Vector2::x(), f).expect("valid"),
    ];
    c.bench_function("planar/cor_2_3_two_friction_points", |b| {
        b.iter(|| {
            planar::two_friction_points(
                black_box(&p),
                &-Vector2::x(),
                0.4,
                black_box(&q),
                &Vector2::x(),
                0.4,
            )
        })
    });
    c.bench_function("planar/geometric_two_friction_contacts", |b| {
        b.iter(|| planar::geometric(black_box(&two)))
    });
    let three: Vec<_> = (0..3)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
            let n = Vector2::new(a.cos(), a.sin());
            PlanarContact::point(n, n, f).expect("valid")
        })
        .collect();
    c.bench_function("planar/geometric_three_friction_contacts", |b| {
        b.iter(|| planar::geometric(black_box(&three)))
    });
    c.bench_function("planar/lp_three_friction_contacts", |b| {
        b.iter(|| planar::lp(black_box(&three)))
    });
    let g = three_hard_fingers(0.5);
    c.bench_function("spatial/exact_three_hard_fingers", |b| {
        b.iter(|| spatial::exact(black_box(&g)))
    });
    assert_eq!(
        spatial::exact_is_closure(&g).ok(),
        spatial::exact(&g).ok().map(|v| v.is_closure()),
        "the verdict bench must agree with the SOCP"
    );
    c.bench_function("spatial/exact_three_hard_fingers_verdict", |b| {
        b.iter(|| spatial::exact_is_closure(black_box(&g)))
    });
    let g2 = &g[..2];
    c.bench_function("spatial/exact_two_hard_fingers_rank_shortcut", |b| {
        b.iter(|| spatial::exact(black_box(g2)))
    });
    c.bench_function("spatial/linearized_m8_three_hard_fingers", |b| {
        b.iter(|| spatial::linearized(black_box(&g), 8, Linearization::Inscribed))
    });
    assert_eq!(
        spatial::linearized_is_closure(&g, 8, Linearization::Inscribed).ok(),
        spatial::linearized(&g, 8, Linearization::Inscribed)
            .ok()
            .map(|v| v.is_closure()),
        "the verdict bench must agree with the LP"
    );
    c.bench_function("spatial/linearized_m8_three_hard_fingers_verdict", |b| {
        b.iter(|| spatial::linearized_is_closure(black_box(&g), 8, Linearization::Inscribed))
    });
    c.bench_function("quality/ferrari_canny_L1_m8_three_hard_fingers", |b| {
        b.iter(|| quality::ferrari_canny(black_box(&g), 8, 0.08, quality::Norm::L1))
    });
    c.bench_function("quality/ferrari_canny_Linf_m4_three_hard_fingers", |b| {
        b.iter(|| quality::ferrari_canny(black_box(&g), 4, 0.08, quality::Norm::LInf))
    });
    c.bench_function("quality/ferrari_canny_Linf_m8_three_hard_fingers", |b| {
        b.iter(|| quality::ferrari_canny(black_box(&g), 8, 0.08, quality::Norm::LInf))
    });
    // Outside the polar enumeration's domain (four hard fingers, p = 6): the 6D hull.
    let mut g4 = g.clone();
    g4.push(
        PointContact::new(
            Point3::new(0.0, 0.0, -0.04),
            -Vector3::z(),
            ContactModel::HardFinger { mu: 0.5 },
        )
        .expect("valid contact"),
    );
    c.bench_function("quality/ferrari_canny_L1_m8_four_hard_fingers_hull", |b| {
        b.iter(|| quality::ferrari_canny(black_box(&g4), 8, 0.08, quality::Norm::L1))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
