//! Hand hot paths: one controller tick for three fingers (control law, gravity compensation,
//! tension QP, motor positions) — target ≤ 50 µs — plus the pieces.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use graspbench::hand::damping::modal_damping;
use graspbench::hand::{
    ControllerConfig, FingerGrasp, FingerLaw, HandController, HandModel, HandState,
    TensionDistributor, TensionMethod, plan_finger_grasp,
};
use nalgebra::{Matrix3, Vector3, Vector4};

fn bench(c: &mut Criterion) {
    let hand = HandModel::graspbench_hand().expect("hand loads");
    let c0 = hand.nominal_grasp_centre;
    let normals = [Vector3::x(), Vector3::y(), -Vector3::x()];
    let plans: Vec<_> = (0..3)
        .map(|i| {
            let g = FingerGrasp {
                p: c0 + 0.02 * normals[i],
                n: normals[i],
                f: -normals[i],
                K_F: Matrix3::identity() * 800.0,
            };
            plan_finger_grasp(&hand.fingers[i], &hand.tendons, &g, 0.01).expect("plan")
        })
        .collect();
    let mut st = HandState::default();
    for (i, p) in plans.iter().enumerate() {
        st.fingers[i].theta = p.contact.theta;
    }
    let laws: Vec<FingerLaw> = plans
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mass = hand.fingers[i].mass_matrix(&p.contact.theta);
            FingerLaw {
                K_theta: p.stiffness.K_theta,
                theta_touch: p.contact.theta,
                theta_d: p.theta_d,
                damping: modal_damping(&mass, &p.stiffness.K_theta, 1.0).expect("M is PD"),
                mass,
            }
        })
        .collect();
    let mut ctl = HandController::new(&hand, ControllerConfig::default(), &laws).expect("ctl");
    ctl.grasp_at(0, 0);
    let mut k = 0u64;
    c.bench_function("controller_tick_3_fingers", |b| {
        b.iter(|| {
            k += 1;
            // perturb the state a little each tick so the QP warm path is realistic
            let mut s = st;
            s.fingers[0].theta[1] += 1e-6 * (k % 7) as f64;
            black_box(ctl.tick(k, black_box(&s)).expect("tick"))
        })
    });
    let mut d = TensionDistributor::new(&hand.tendons).expect("dist");
    c.bench_function("tension_qp_one_finger", |b| {
        b.iter(|| {
            black_box(
                d.distribute(
                    black_box(&Vector3::new(0.05, 0.2, 0.1)),
                    &Vector4::repeat(10.0),
                )
                .expect("qp"),
            )
        })
    });
    let mut dq =
        TensionDistributor::with_method(&hand.tendons, TensionMethod::Clarabel).expect("dist");
    c.bench_function("tension_qp_one_finger_clarabel", |b| {
        b.iter(|| {
            black_box(
                dq.distribute(
                    black_box(&Vector3::new(0.05, 0.2, 0.1)),
                    &Vector4::repeat(10.0),
                )
                .expect("qp"),
            )
        })
    });
    let f = &hand.fingers[0];
    let th = plans[0].contact.theta;
    c.bench_function("finger_forward", |b| {
        b.iter(|| black_box(f.forward(black_box(&th))))
    });
    c.bench_function("joint_stiffness", |b| {
        b.iter(|| {
            black_box(f.joint_stiffness(
                black_box(&th),
                &plans[0].contact.p_D_contact,
                &-Vector3::x(),
                &(Matrix3::identity() * 800.0),
            ))
        })
    });
    c.bench_function("ik_tangent", |b| {
        b.iter(|| {
            black_box(f.ik_tangent(black_box(&(c0 + 0.02 * Vector3::x())), &Vector3::x(), 0.0))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
