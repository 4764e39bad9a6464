//! Physics steps per second of a representative hand scene: a palm and three fingers of three
//! links (8 mm sphere tips) closing with constant joint torques on a 4 cm, 100 g cube resting on
//! the palm, 1 ms steps. Measured after 500 steps, when the fingers are in contact.
//!
//! Settings: the scenarios' and `SimConfig`'s default (multibody fingers, 2 substeps × 4
//! sweeps), neighbouring multibody settings, and impulse-joint fingers at the old scenario
//! setting 8 × 32 (the fidelity setting before issue #5) and at 4 × 4.
//!
//! Also the shipped hand holding `cube`'s grasp (`hand_scene/cube_held`).
//!
//! `cargo bench --bench sim -- --warm-up-time 1 --measurement-time 3`
//! (its MuJoCo peer: `benches/peers/mujoco_hand.py`).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use graspbench::hand::HandModel;
use graspbench::harness::run::{Execution, object_spec};
use graspbench::harness::setup;
use graspbench::scenario::Scenario;
use graspbench::sim::{
    ArticulationSpec, JointModel, JointSpec, LinkSpec, ObjectSpec, Primitive, ShapeSpec, Sim,
    SimConfig,
};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;
use std::path::PathBuf;

fn hand() -> ArticulationSpec {
    let palm = LinkSpec {
        name: "palm".into(),
        mass: 0.5,
        com_L: Point3::origin(),
        inertia_L: Matrix3::from_diagonal_element(1e-3),
        shapes: vec![ShapeSpec {
            X_LS: Isometry3::identity(),
            shape: Primitive::Box {
                half_extents: Vector3::new(0.07, 0.07, 0.005),
            },
        }],
        finger: None,
        is_fingertip: false,
    };
    let mut links = vec![palm];
    let mut joints = Vec::new();
    let lens = [0.04, 0.03, 0.025];
    let masses = [0.02, 0.015, 0.01];
    for f in 0..3 {
        let phi = f as f64 * 2.0 * std::f64::consts::PI / 3.0;
        let base = Isometry3::from_parts(
            Translation3::new(0.045 * phi.cos(), 0.045 * phi.sin(), 0.005),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi + std::f64::consts::PI),
        );
        for k in 0..3 {
            let (m, len) = (masses[k], lens[k]);
            let it = m * (len * len / 12.0 + 0.006 * 0.006 / 4.0);
            let shape = if k == 2 {
                ShapeSpec {
                    X_LS: Isometry3::translation(0.0, 0.0, len),
                    shape: Primitive::Sphere { radius: 0.008 },
                }
            } else {
                ShapeSpec {
                    X_LS: Isometry3::translation(0.0, 0.0, len / 2.0),
                    shape: Primitive::Capsule {
                        half_length: len / 2.0,
                        radius: 0.004,
                    },
                }
            };
            let idx = links.len();
            links.push(LinkSpec {
                name: format!("f{f}l{k}"),
                mass: m,
                com_L: Point3::new(0.0, 0.0, len / 2.0),
                inertia_L: Matrix3::from_diagonal(&Vector3::new(it, it, m * 1.8e-5)),
                shapes: vec![shape],
                finger: Some(f),
                is_fingertip: k == 2,
            });
            joints.push(JointSpec {
                name: format!("f{f}j{k}"),
                parent: if k == 0 { 0 } else { idx - 1 },
                child: idx,
                X_PJ: if k == 0 {
                    base
                } else {
                    Isometry3::translation(0.0, 0.0, lens[k - 1])
                },
                axis_J: Vector3::y_axis(),
                lower: -1.5,
                upper: 1.5,
                damping: 1e-3,
            });
        }
    }
    ArticulationSpec { links, joints }
}

fn bench_steps(c: &mut Criterion) {
    let spec = hand();
    let cube = ObjectSpec::cuboid(
        Vector3::repeat(0.02),
        0.1,
        Isometry3::translation(0.0, 0.0, 0.0255),
    );
    let tau = [0.02, 0.01, 0.005].repeat(3);
    let mut group = c.benchmark_group("sim_step");
    group.throughput(Throughput::Elements(1));
    let default = SimConfig::default();
    let settings = [
        (default.joints, default.substeps, default.pgs_iterations),
        (JointModel::Multibody, 1, 4),
        (JointModel::Multibody, 4, 4),
        (JointModel::Impulse, 8, 32),
        (JointModel::Impulse, 4, 4),
    ];
    for (joints, substeps, pgs) in settings {
        let cfg = SimConfig {
            joints,
            substeps,
            pgs_iterations: pgs,
            ..SimConfig::default()
        };
        let model = match joints {
            JointModel::Multibody => "multibody",
            _ => "impulse",
        };
        let mut sim = Sim::new(cfg, &spec, Isometry3::identity(), &cube).expect("valid scene");
        for _ in 0..500 {
            sim.set_joint_torques(&tau).expect("torques");
            sim.step().expect("stable");
        }
        assert!(sim.contacts().len() >= 3, "the scene must be in contact");
        group.bench_function(
            BenchmarkId::new(
                "hand_3x3_cube",
                format!("{model}_substeps{substeps}_pgs{pgs}"),
            ),
            |b| {
                b.iter(|| {
                    sim.set_joint_torques(&tau).expect("torques");
                    black_box(sim.step()).expect("stable");
                })
            },
        );
    }
    group.finish();
}

/// The shipped hand (`assets/hand/graspbench_hand.urdf`: cylinder links, sphere tips) holding
/// `cube`'s grasp at rest, the object free, as every protocol runs it: one `Execution::step`
/// (the stiffness controller's tick and tendons, one physics step, the contacts and the wrench
/// for the observer).
fn bench_held_cube(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/cube.ron");
    let scn = Scenario::load(&path).expect("shipped scenario loads");
    let object = setup::build_object(&scn.shape).expect("object");
    let hand = HandModel::load(&scn.urdf, &scn.tendons).expect("hand");
    let plan = setup::plan_grasp(&scn, 0, &object, &hand).expect("plan");
    let mut ex = Execution::new(
        graspbench::harness::sim_config(&scn),
        &hand,
        plan,
        scn.X_WH,
        object_spec(&object, scn.mass, scn.X_WH * scn.X_HO),
        scn.control.servo_rate_hz,
        object.size,
    )
    .expect("execution");
    ex.grasp(true, true, &mut ()).expect("the grasp settles");
    assert!(
        ex.sim.contacts().len() >= 3,
        "the fingers must hold the cube"
    );
    let mut group = c.benchmark_group("hand_scene");
    group.throughput(Throughput::Elements(1));
    group.bench_function("cube_held/execution_step", |b| {
        b.iter(|| black_box(ex.step(&mut ())).expect("stable"))
    });
    group.finish();
}

criterion_group!(benches, bench_steps, bench_held_cube);
criterion_main!(benches);
