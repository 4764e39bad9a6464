//! The per-finger PSD stiffness fit (`stiffness::psd_fit`, thesis §3.3.3) on the shipped pegs
//! grasp, as `cargo test psd_fit_pegs` sets it up: three hard fingers, the desired RCC
//! stiffness at the peg's tip, `W = K_des^{-½}`, the stability margin, with and without the
//! exact compliance-centre rows.
use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::harness::setup;
use graspbench::scenario::{Scenario, SpringSynthesis};
use graspbench::stiffness::{
    DESIRED_STABILITY_MARGIN, PsdFinger, PsdFitProblem, nguyen_map, psd_fit,
};
use nalgebra::{Matrix3, Matrix6, SymmetricEigen};
use std::hint::black_box;

fn pegs(exact_center: bool) -> PsdFitProblem {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/pegs.ron");
    let scn = Scenario::load(&path).unwrap();
    let object = setup::build_object(&scn.shape).unwrap();
    let hand = graspbench::hand::HandModel::load(&scn.urdf, &scn.tendons).unwrap();
    let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
    let SpringSynthesis::ComplianceCenter(cc) = &scn.grasps[0].springs else {
        panic!("pegs synthesizes a compliance centre");
    };
    let s = scn.control.stiffness_scale;
    let mut kd = Matrix6::zeros();
    kd.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * (cc.k_translation * s)));
    kd.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * (cc.k_rotation * s)));
    let (k0, bases) = nguyen_map(&plan.contacts, &plan.forces.contacts, &plan.reference_O).unwrap();
    let e = SymmetricEigen::new(kd);
    let w = e.eigenvectors
        * Matrix6::from_diagonal(&e.eigenvalues.map(|x| 1.0 / x.sqrt()))
        * e.eigenvectors.transpose();
    let mut equalities = Vec::new();
    if exact_center {
        for i in 0..3 {
            for j in 3..6 {
                if (i, j) != (2, 5) {
                    let mut m = Matrix6::zeros();
                    m[(i, j)] = 0.5;
                    m[(j, i)] = 0.5;
                    equalities.push((m, 0.0));
                }
            }
        }
    }
    PsdFitProblem {
        k0,
        target: kd,
        weight: w,
        fingers: bases
            .into_iter()
            .map(|basis| PsdFinger {
                basis,
                s_min: 1e-3 * cc.k_translation * s,
                joint: None,
                start: Matrix3::identity() * cc.k_translation * s,
            })
            .collect(),
        stability: Some(DESIRED_STABILITY_MARGIN),
        equalities,
    }
}

fn bench(c: &mut Criterion) {
    for exact in [true, false] {
        let p = pegs(exact);
        let name = format!("psd_fit pegs, exact centre {exact}");
        c.bench_function(&name, |b| b.iter(|| psd_fit(black_box(&p)).unwrap()));
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
