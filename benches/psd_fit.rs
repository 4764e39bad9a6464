//! The per-finger PSD stiffness fit (`stiffness::psd_fit`, thesis §3.3.3) on the shipped pegs
//! grasp, as `cargo test psd_fit_pegs` sets it up: three hard fingers, the desired RCC
//! stiffness at the peg's tip, `W = K_des^{-½}`, the stability margin, with and without the
//! exact compliance-centre rows.
use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::harness::setup;
use graspbench::scenario::{Scenario, SpringSynthesis};
use graspbench::stiffness::psd_fit::{compliance_center_rows, relative_weight};
use graspbench::stiffness::{
    DESIRED_STABILITY_MARGIN, PsdFinger, PsdFitProblem, nguyen_map, psd_fit,
};
use nalgebra::Matrix3;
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
    let kd = graspbench::harness::synthesis::desired_matrix(cc, s);
    let (k0, bases) = nguyen_map(&plan.contacts, &plan.forces.contacts, &plan.reference_O).unwrap();
    let equalities = if exact_center {
        compliance_center_rows()
    } else {
        Vec::new()
    };
    PsdFitProblem {
        k0,
        target: kd,
        weight: relative_weight(&kd),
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
