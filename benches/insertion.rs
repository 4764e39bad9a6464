//! Wall time of one peg-in-hole insertion trial (issue 17, target ≤ 2 s): `peg_insertion`'s
//! tip-centred grasp with one trial (2 mm lateral, 1° angular error; it inserts) and no other
//! protocol, run as `scenario --quick` runs it: plan, a fresh grasp executed (approach, close,
//! release, settle), the hole pushed 12 mm. Without the trial (`insertion: None`) beside it,
//! so the trial's own share is the difference.
//!
//! `cargo bench --bench insertion -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::harness::{RunOptions, run_scenario};
use graspbench::scenario::Scenario;

fn scenario() -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/peg_insertion.ron");
    let mut scn = Scenario::load(&path).expect("shipped scenario loads");
    scn.grasps.truncate(1);
    scn.protocols.stiffness = None;
    let ins = scn
        .protocols
        .insertion
        .as_mut()
        .expect("an insertion protocol");
    ins.lateral_errors = vec![0.002];
    ins.angular_errors = vec![1f64.to_radians()];
    scn
}

fn bench(c: &mut Criterion) {
    let opts = RunOptions {
        quick: true,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let with = scenario();
    let mut without = with.clone();
    without.protocols.insertion = None;
    let mut g = c.benchmark_group("insertion");
    g.sample_size(10);
    g.bench_function("grasp_and_one_trial", |b| {
        b.iter(|| black_box(run_scenario(black_box(&with), &opts, &mut ()).expect("runs")))
    });
    g.bench_function("grasp_only", |b| {
        b.iter(|| black_box(run_scenario(black_box(&without), &opts, &mut ()).expect("runs")))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
