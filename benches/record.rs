//! Cost of recording a run: a 5 s simulation at 1 kHz (5000 steps) logged with decimation 10
//! to both sinks, with a hand of 10 links (palm + 3 fingers × 3 phalanges), 9 joints,
//! 3 tendons, 3 contacts and 3 springs, and 6 phases (3 of them protocols). The simulation
//! itself is not run: the numbers are the recorder's own cost, to compare with the sim's.

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::record::*;
use graspbench::screw::Wrench;
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

const STEPS: u64 = 5000;
const DT: f64 = 1e-3;

#[allow(non_snake_case)]
fn scene() -> Scene {
    let h = 0.02;
    let vertices_O = (0..8)
        .map(|i| {
            let s = |b: usize| if i & b != 0 { h } else { -h };
            Point3::new(s(1), s(2), s(4))
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    let capsule = |hl: f64| {
        vec![LinkShape::new(
            Isometry3::translation(0.0, 0.0, hl),
            Primitive::Capsule {
                half_length: hl,
                radius: 0.006,
            },
        )]
    };
    let mut links = vec![LinkGeometry {
        name: "palm".into(),
        shapes: vec![LinkShape::new(
            Isometry3::identity(),
            Primitive::Box {
                half_extents: Vector3::new(0.04, 0.04, 0.008),
            },
        )],
    }];
    let mut joints = Vec::new();
    let mut fingers = Vec::new();
    for f in 0..3 {
        for (k, hl) in [0.0075, 0.025, 0.0175].iter().enumerate() {
            links.push(LinkGeometry {
                name: format!("f{f}_l{k}"),
                shapes: capsule(*hl),
            });
            joints.push(format!("f{f}_j{k}"));
        }
        fingers.push(FingertipSpec {
            name: format!("f{f}"),
            tip_link: links.len() - 1,
            p_LT: Point3::new(0.0, 0.0, 0.035),
        });
    }
    Scene {
        object: ObjectMesh {
            name: "cube".into(),
            vertices_O,
            triangles,
        },
        links,
        fingers,
        fingertip_radius: 0.008,
        joints,
        tendons: vec!["t0".into(), "t1".into(), "t2".into()],
        ..Scene::default()
    }
}

fn run(cfg: Option<RecordConfig>, scene: &Scene) {
    run_steps(cfg, scene, STEPS)
}

fn run_steps(cfg: Option<RecordConfig>, scene: &Scene, steps: u64) {
    let mut rec = match cfg {
        Some(c) => Recorder::new(c, scene).expect("recorder"),
        None => Recorder::none(),
    };
    let mut links = vec![Isometry3::identity(); scene.links.len()];
    for step in 0..steps {
        let t = step as f64 * DT;
        let at = Stamp::new(step, t);
        if step % 800 == 0 {
            let kind = if (step / 800) % 2 == 1 {
                PhaseKind::Protocol
            } else {
                PhaseKind::Setup
            };
            rec.phase(at, &format!("phase {}", step / 800), kind)
                .expect("phase");
        }
        if !rec.wants_step(step) {
            continue;
        }
        let x_wo = Isometry3::from_parts(
            Translation3::new(1e-3 * t, 0.0, 0.06),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.01 * t),
        );
        for (i, l) in links.iter_mut().enumerate() {
            *l = Isometry3::translation(0.01 * i as f64, 0.0, 0.02 + t * 1e-3);
        }
        let contacts: Vec<ContactSample> = (0..3)
            .map(|f| {
                let a = f as f64 * std::f64::consts::TAU / 3.0;
                let n = Unit::new_normalize(Vector3::new(a.cos(), a.sin(), 0.0));
                ContactSample {
                    finger: f,
                    p_WC: x_wo * Point3::from(n.into_inner() * 0.02),
                    n_W: n,
                    f_W: -n.into_inner() + Vector3::new(0.0, 0.0, 0.1),
                    mu: 0.8,
                    slip: 1e-6 * t,
                }
            })
            .collect();
        let springs: Vec<SpringLine> = contacts
            .iter()
            .map(|c| SpringLine {
                tip_W: c.p_WC,
                direction_W: c.n_W,
                length: 0.01,
            })
            .collect();
        let joints = [0.1 * t; 9];
        let tendons = [1.0, 1.5, 2.0];
        rec.step(&StepFrame {
            X_WL: &links,
            contacts: &contacts,
            joint_angles: &joints,
            tendon_tensions: &tendons,
            restoring: Some(Wrench::new(Vector3::new(0.1, 0.0, 0.0), Vector3::zeros())),
            springs: &springs,
            ..StepFrame::new(at, x_wo)
        })
        .expect("step");
    }
    rec.report("# bench", "{}").expect("report");
    rec.finish().expect("finish");
}

fn bench(c: &mut Criterion) {
    let scene = scene();
    let dir = std::env::temp_dir().join("graspbench-record-bench");
    let mut g = c.benchmark_group("record_5s_1kHz_dec10");
    g.sample_size(10);
    g.bench_function("none", |b| b.iter(|| run(None, &scene)));
    for (name, sinks) in [
        (
            "mcap",
            Sinks {
                mcap: true,
                rerun: false,
            },
        ),
        (
            "rerun",
            Sinks {
                mcap: false,
                rerun: true,
            },
        ),
        (
            "both",
            Sinks {
                mcap: true,
                rerun: true,
            },
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                run(
                    Some(RecordConfig {
                        sinks,
                        ..RecordConfig::new(&dir, name)
                    }),
                    &scene,
                )
            })
        });
    }
    // Fixed cost: open both files, log the scene, 7 phases, report, finish; no steps.
    g.bench_function("both_fixed_cost", |b| {
        b.iter(|| {
            let cfg = RecordConfig::new(&dir, "fixed");
            let mut rec = Recorder::new(cfg, &scene).expect("recorder");
            for k in 0..7 {
                rec.phase(Stamp::new(k, k as f64), "p", PhaseKind::Setup)
                    .expect("phase");
            }
            rec.report("# bench", "{}").expect("report");
            rec.finish().expect("finish");
        })
    });
    g.finish();
    for ext in ["mcap", "rrd"] {
        let p = dir.join(format!("both.{ext}"));
        if let Ok(m) = std::fs::metadata(&p) {
            println!("{}: {} bytes", p.display(), m.len());
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
