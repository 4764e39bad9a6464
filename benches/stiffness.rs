//! Hot paths of the stiffness module: Ks + Kp for three hard fingers, Algorithm 3.1 with four
//! springs (closed-form step 2), and the desired-stiffness fit (named "QP" for continuity: an
//! SOCP, or its closed-form least-norm solution when no constraint is active — the oriented
//! case here; the pegs case has an exact centre and a stability refit, two SOCPs).
use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::contact::{ContactModel, PointContact};
use graspbench::equilibrium::{self, EquilibriumOptions, InternalForce};
use graspbench::stiffness::{
    ContactStiffness, DesiredStiffness, SpringLayout, SpringSet, StiffnessScale, SynthesisOptions,
    TipMotion, desired_stiffness, synthesize_2d,
};
use nalgebra::{Matrix6, Point3, Vector2, Vector3, Vector6};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let hard = ContactModel::HardFinger { mu: 1.0 };
    let a = 0.02;
    let contacts = [
        PointContact::new(Point3::new(a, 0.0, 0.0), Vector3::x(), hard).unwrap(),
        PointContact::new(Point3::new(-a, 0.0, 0.0), -Vector3::x(), hard).unwrap(),
        PointContact::new(Point3::new(0.0, a, 0.0), Vector3::y(), hard).unwrap(),
    ];
    let eq = equilibrium::solve(
        &contacts,
        &EquilibriumOptions {
            internal: InternalForce::TotalNormal(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    let forces = eq.forces().unwrap().contacts.clone();
    let ks = [ContactStiffness::isotropic(1000.0, 0.0); 3];
    let springs = SpringSet::from_contacts(&contacts, &forces, &ks).unwrap();
    c.bench_function("Ks+Kp three hard fingers", |b| {
        b.iter(|| {
            black_box(&springs)
                .stiffness(black_box(&Point3::origin()))
                .unwrap()
        })
    });

    let sp = vec![
        (Vector2::new(a, 0.005), Vector2::x(), 1.0),
        (Vector2::new(-a, -0.004), -Vector2::x(), 1.0),
        (Vector2::new(0.003, a), Vector2::y(), 1.0),
        (Vector2::new(0.003 - 0.009, -a), -Vector2::y(), 1.0),
    ];
    let o = SynthesisOptions {
        center: Point3::new(0.0005, 0.0005, 0.0),
        scale: StiffnessScale::Mean(1000.0),
        margin: 0.5,
        torsional: 0.05,
    };
    c.bench_function("Algorithm 3.1, four springs", |b| {
        b.iter(|| synthesize_2d(black_box(&sp), TipMotion::Slide, black_box(&o)).unwrap())
    });

    let d = DesiredStiffness {
        k: Matrix6::from_diagonal(&Vector6::new(2000.0, 2000.0, 1000.0, 0.8, 0.8, 0.8)),
        reference: Point3::origin(),
        size: 0.07,
        k_min: 10.0,
        include_kp: true,
        exact_center: false,
        layout: SpringLayout::Aligned,
    };
    c.bench_function("desired-K QP, three hard fingers (aligned)", |b| {
        b.iter(|| {
            desired_stiffness(black_box(&contacts), black_box(&forces), black_box(&d)).unwrap()
        })
    });
    let d2 = DesiredStiffness {
        layout: SpringLayout::Oriented,
        ..d
    };
    c.bench_function("desired-K QP, three hard fingers (oriented)", |b| {
        b.iter(|| {
            desired_stiffness(black_box(&contacts), black_box(&forces), black_box(&d2)).unwrap()
        })
    });
    // pegs.ron: compliance centre at the peg's tip, 6 cm from the fingers.
    let peg = [
        PointContact::new(Point3::new(0.02, 0.0, -0.02), Vector3::x(), hard).unwrap(),
        PointContact::new(Point3::new(0.0, 0.02, -0.02), Vector3::y(), hard).unwrap(),
        PointContact::new(Point3::new(-0.02, 0.0, -0.02), -Vector3::x(), hard).unwrap(),
    ];
    let peg_eq = equilibrium::solve(
        &peg,
        &EquilibriumOptions {
            internal: InternalForce::TotalNormal(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    let peg_forces = peg_eq.forces().unwrap().contacts.clone();
    let d3 = DesiredStiffness {
        k: Matrix6::from_diagonal(&Vector6::new(300.0, 300.0, 300.0, 0.3, 0.3, 0.3)),
        reference: Point3::new(0.0, 0.0, 0.04),
        size: 0.098,
        k_min: 0.3,
        include_kp: true,
        exact_center: true,
        layout: SpringLayout::Oriented,
    };
    c.bench_function("desired-K, pegs (exact centre, stability refit)", |b| {
        b.iter(|| {
            desired_stiffness(black_box(&peg), black_box(&peg_forces), black_box(&d3)).unwrap()
        })
    });
    c.bench_function("equilibrium, three hard fingers", |b| {
        b.iter(|| {
            equilibrium::solve(
                black_box(&contacts),
                &EquilibriumOptions {
                    internal: InternalForce::TotalNormal(3.0),
                    ..Default::default()
                },
            )
            .unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
