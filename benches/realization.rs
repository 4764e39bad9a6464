//! The hand-aware stiffness realization (issue 15): a grasp's plan with the thesis mapping and
//! with the compensation — the difference is the compensation (target ≤ 1 ms) — on the cube
//! (per-contact springs) and on pegs (a compliance centre), and the per-finger linearization
//! of the full model it rests on.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::hand::HandModel;
use graspbench::harness::setup::{build_object, plan_grasp};
use graspbench::scenario::{Realization, Scenario};

fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.ron"));
    Scenario::load(&path).expect("shipped scenario loads")
}

fn bench(c: &mut Criterion) {
    for name in ["cube", "pegs"] {
        let mut scn = scenario(name);
        let object = build_object(&scn.shape).expect("object");
        let hand = HandModel::load(&scn.urdf, &scn.tendons).expect("hand");
        for mode in [Realization::Nguyen, Realization::Compensated] {
            scn.control.realization = mode;
            c.bench_function(&format!("plan_grasp_{name}_{}", mode.name()), |b| {
                b.iter(|| black_box(plan_grasp(black_box(&scn), 0, &object, &hand).expect("plan")))
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
