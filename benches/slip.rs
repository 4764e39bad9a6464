//! Slip analysis hot paths (thesis Ch. 4) on four hard fingers holding a cube.
use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::contact::{ContactModel, PointContact};
use graspbench::equilibrium::ContactForce;
use graspbench::screw::{Twist, Wrench};
use graspbench::slip::{Kinematics, SlipModel, WrenchBound};
use graspbench::stiffness::{ContactStiffness, SpringSet};
use nalgebra::{Point3, Vector3};
use std::hint::black_box;

fn model() -> SlipModel {
    let hard = ContactModel::HardFinger { mu: 0.5 };
    let ns = [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y()];
    let contacts: Vec<PointContact> = ns
        .iter()
        .map(|n| PointContact::new(Point3::from(n * 0.02), *n, hard).unwrap())
        .collect();
    let forces: Vec<ContactForce> = contacts
        .iter()
        .map(|c| {
            let v = -c.n.into_inner();
            ContactForce {
                local: [1.0, 0.0, 0.0, 0.0],
                force_O: v,
                torsion_O: Vector3::zeros(),
                wrench_O: Wrench::from_force_at(v, &c.p),
                ratio: 0.0,
            }
        })
        .collect();
    let springs = SpringSet::from_contacts(
        &contacts,
        &forces,
        &[ContactStiffness::isotropic(1000.0, 0.0); 4],
    )
    .unwrap();
    SlipModel::new(&contacts, &springs, Point3::origin()).unwrap()
}

fn bench(c: &mut Criterion) {
    let m = model();
    let w = Wrench::new(Vector3::new(0.3, 1.0, 0.2), Vector3::zeros());
    c.bench_function("slip/wrench_onset", |b| {
        b.iter(|| m.wrench_onset(black_box(&w)).unwrap())
    });
    let rot = Twist::new(Vector3::new(0.2, 0.1, 1.0), Vector3::zeros());
    c.bench_function("slip/slip_along_exact_rotation", |b| {
        b.iter(|| {
            m.slip_along(black_box(&rot), 1.0, Kinematics::Exact)
                .unwrap()
        })
    });
    c.bench_function("slip/slip_axes", |b| b.iter(|| m.slip_axes().unwrap()));
    let bound = WrenchBound::Ball {
        force: 1.0,
        moment: 0.01,
    };
    c.bench_function("slip/stiffness_scale_ball", |b| {
        b.iter(|| m.stiffness_scale(black_box(&bound)).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
