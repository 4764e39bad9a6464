//! Fast tests of the harness' seams without a simulator: planning on a primitive, the
//! judgements (comparison, stability, slip, stability of a released grasp), and the report
//! assembly. The simulated side is covered end to end by `tests/integration/`.

use super::*;
use crate::contact::ContactModel;
use crate::hand::HandModel;
use crate::stiffness::SpringRole;
use nalgebra::Vector3;
use std::path::PathBuf;

fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.ron"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn no_sim() -> RunOptions {
    RunOptions {
        quick: true,
        no_sim: true,
        seed: 0,
        region_samples: 0,
    }
}

/// The cube's plan, built as `run_scenario` builds it: contacts at the face centres named in
/// the file, forces that balance the weight in O, one contact per spring, postures per finger.
#[test]
fn planning_the_cube_without_a_simulator() {
    let scn = scenario("cube");
    let object = setup::build_object(&scn.shape).unwrap();
    let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
    let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
    let half = 0.02;
    let expect = [
        Vector3::new(half, 0.0, 0.0),
        Vector3::new(0.0, half, 0.0),
        Vector3::new(-half, 0.0, 0.0),
    ];
    assert_eq!(plan.contacts.len(), 3);
    for (c, p) in plan.contacts.iter().zip(&expect) {
        assert!((c.p.coords - p).norm() < 1e-12, "contact at {:?}", c.p);
        assert!(
            (c.n.into_inner() - p / half).norm() < 1e-12,
            "normal {:?}",
            c.n
        );
    }
    // Equilibrium in O: the planned finger forces and the weight sum to a zero wrench about
    // the centre of mass.
    let X_WO = scn.X_WH * scn.X_HO;
    let weight_O = X_WO.rotation.inverse() * (scn.sim.gravity * scn.mass);
    let com = object.com;
    let mut force = weight_O;
    let mut moment = Vector3::zeros();
    for (f, c) in plan.fingers.iter().zip(&plan.contacts) {
        force += f.F_O;
        moment += (c.p - com).cross(&f.F_O);
    }
    assert!(force.norm() < 1e-6, "net force {force:?}");
    assert!(moment.norm() < 1e-7, "net moment {moment:?}");
    // Hard fingers: a normal and two tangent springs per contact, each knowing its contact.
    assert_eq!(plan.springs.linear.len(), 9);
    for (j, s) in plan.springs.linear.iter().enumerate() {
        let c = s.contact.expect("every planned spring models a contact");
        assert_eq!(c, j / 3, "spring {j}");
        let want = if j % 3 == 0 {
            SpringRole::Normal
        } else {
            SpringRole::Tangent
        };
        assert_eq!(s.role, want, "spring {j}");
        assert_eq!(spring_report(j, s).unwrap().kind, want.name());
    }
    for (i, f) in plan.fingers.iter().enumerate() {
        assert_eq!(f.index, i);
        assert!(f.theta_touch.iter().all(|x| x.is_finite()));
        // The set-point loads the planned force: it differs from the touch posture.
        assert!((f.theta_d - f.theta_touch).norm() > 0.0, "finger {i}");
    }
}

/// Fewer fingers than the hand has (thesis §3.3.2): the two grasping fingers are the ones the
/// file names, each on its own point; the third is parked where every one of its shapes is at
/// least the required clearance from the cube, held there by a stiffness law whose set point is
/// the parked posture (no force); every hand finger has a law and postures, in hand order.
#[test]
fn a_two_finger_grasp_parks_the_third_finger_clear_of_the_object() {
    let scn = scenario("cube_two_fingers");
    let object = setup::build_object(&scn.shape).unwrap();
    let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
    let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
    assert_eq!(
        plan.fingers.iter().map(|f| f.index).collect::<Vec<_>>(),
        [0, 2]
    );
    assert_eq!(plan.contacts.len(), 2);
    assert!(
        (plan.contacts[0].p.x - 0.02).abs() < 1e-12 && (plan.contacts[1].p.x + 0.02).abs() < 1e-12
    );
    assert_eq!(plan.parked.len(), 1);
    let p = &plan.parked[0];
    assert_eq!(p.index, 1);
    let need = (setup::PARK_CLEARANCE_SIZES * object.size).max(setup::PARK_CLEARANCE_MIN_M);
    assert!(
        p.clearance_m >= need,
        "parked {} m from the cube, needs {need}",
        p.clearance_m
    );
    // Its clearance, measured again with the simulator's shapes at the planned postures.
    let mut theta = [p.theta; 3];
    for f in &plan.fingers {
        theta[f.index] = f.theta_touch;
    }
    let X_WL: Vec<_> = hand
        .link_poses(&theta)
        .into_iter()
        .map(|x| scn.X_WH * x)
        .collect();
    let spec = run::articulation(&hand, &vec![0.0; hand.joints.len()]);
    let X_WO = scn.X_WH * scn.X_HO;
    let ospec = run::object_spec(&object, scn.mass, X_WO);
    for which in [
        crate::sim::ClearanceShapes::FingerLinks,
        crate::sim::ClearanceShapes::Fingertips,
    ] {
        for c in crate::sim::link_clearances(&spec, &X_WL, &ospec, &X_WO, which, 1.0).unwrap() {
            if hand.fingers[1].links.contains(&c.link) {
                assert!(c.distance >= p.clearance_m - 1e-12, "{c:?}");
            }
        }
    }
    let law = plan.law(1).unwrap();
    assert_eq!(law.theta_d, p.theta);
    assert_eq!(law.theta_touch, p.theta);
    assert!(law.K_theta.cholesky().is_some() && law.damping.cholesky().is_some());
    assert_eq!(plan.postures(1), Some((p.theta, p.theta)));
    let f2 = plan.grasping(2).unwrap();
    assert_eq!(plan.postures(2), Some((f2.theta_approach, f2.theta_touch)));
    assert_eq!(plan.law(2).unwrap().theta_d, f2.theta_d);
    assert!(plan.grasping(1).is_none() && plan.postures(3).is_none());
    // Finger 1 on the +x face (point 0) puts its distal link in the cube: the error names the
    // point, not the finger.
    let mut wrong = scn.clone();
    wrong.grasps[0].fingers = vec![1, 2];
    let e = setup::plan_grasp(&wrong, 0, &object, &hand)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("grasps[0].points[0]") && e.contains("finger 1 at face `+x`"),
        "{e}"
    );
    // Two hard fingers: six springs, five independent (thesis Eq. 3.33): Nguyen's K has one
    // zero eigenvalue, about P1P2 (x).
    assert_eq!(plan.springs.linear.len(), 6);
    let K = plan.springs.stiffness(&plan.reference_O).unwrap().k;
    let e = normalized_eigenvalues(&K, object.size, &SPATIAL_AXES);
    assert_eq!(e.iter().filter(|l| **l == 0.0).count(), 1, "{e:?}");
    assert!(K[(3, 3)].abs() < 1e-9 * K.norm(), "K_rx,rx = {}", K[(3, 3)]);
    // Eq. 3.33/3.34 in closed form, about the cube's centre: (k₂ + k₅)·d² − 2·f·d about y and
    // z (tangential springs at ±d, Kp = 2·f·d), for both grasps.
    for gi in 0..2 {
        let plan = setup::plan_grasp(&scn, gi, &object, &hand).unwrap();
        let crate::scenario::SpringSynthesis::PerContact { k_tangent, .. } = scn.grasps[gi].springs
        else {
            panic!("per-contact springs")
        };
        let (d, f) = (0.02, scn.grasps[gi].internal_force / 2.0);
        let K = plan.springs.stiffness(&plan.reference_O).unwrap().k;
        let want = 2.0 * k_tangent * d * d - 2.0 * f * d;
        for a in [4, 5] {
            assert!(
                (K[(a, a)] - want).abs() < 1e-9,
                "grasp {gi} K[{a}][{a}] = {} vs {want}",
                K[(a, a)]
            );
        }
    }
}

/// A soft finger's pad stiffer than its explicit moment can integrate at the physics step
/// (k·dt²/I > 1/4 for the cube's inertia about the normal, 2.7e-5 kg·m²: 6.7 N·m/rad) is refused
/// at planning, naming the springs and the bound; the shipped 0.05 N·m/rad plans.
#[test]
fn a_soft_pad_too_stiff_for_the_step_is_refused() {
    let scn = scenario("cube_soft_fingers");
    let object = setup::build_object(&scn.shape).unwrap();
    let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
    let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
    assert!(
        plan.fingers
            .iter()
            .all(|f| (f.k_torsion - 0.05).abs() < 1e-12)
    );
    let mut stiff = scn.clone();
    if let crate::scenario::SpringSynthesis::PerContact { k_torsion, .. } =
        &mut stiff.grasps[0].springs
    {
        *k_torsion = Some(10.0);
    }
    let e = setup::plan_grasp(&stiff, 0, &object, &hand)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("grasps[0].springs") && e.contains("6.667e0"),
        "{e}"
    );
}

/// Synthesis only: the report carries the plan and Nguyen's K, with the full model's and the
/// measured sides empty, and passes.
#[test]
fn a_synthesis_only_report() {
    let scn = scenario("cube");
    let r = run_scenario(&scn, &no_sim(), &mut ()).unwrap();
    assert!(r.pass, "{:?}", r.failures);
    assert_eq!(r.grasps.len(), 1);
    assert_eq!(r.contacts.len(), 3);
    assert_eq!(r.springs.len(), 9);
    assert_eq!(r.force_closure.verdict, "force_closure");
    assert_eq!(r.predicted.eigenvalues, r.predicted.thesis_eigenvalues);
    assert_eq!(r.predicted.eigenvalues.len(), 6);
    assert!(r.measured.is_none() && r.comparison.is_none());
    assert_eq!((r.timing.steps, r.timing.steps_per_s), (0, 0.0));
}

/// Infeasible is an answer: with μ = 0.05 nothing holds the cube's weight; the grasp fails
/// with the Farkas certificate in its failure, and the run is not an error.
#[test]
fn an_infeasible_grasp_is_a_failed_report() {
    let mut scn = scenario("cube");
    scn.contact = ContactModel::HardFinger { mu: 0.05 };
    let r = run_scenario(&scn, &no_sim(), &mut ()).unwrap();
    assert!(!r.pass);
    assert_eq!(r.grasps[0].force_closure.verdict, "unknown");
    assert_eq!(r.failures.len(), 1, "{:?}", r.failures);
    assert!(
        r.failures[0].contains("Farkas certificate"),
        "{}",
        r.failures[0]
    );
    assert!(r.grasps[0].contacts.is_empty() && r.grasps[0].springs.is_empty());
}

#[test]
fn the_comparison_treats_predicted_zeros_against_the_largest_eigenvalue() {
    let c = compare_eigenvalues(
        &[0.001, 10.0, 20.2],
        &[0.0, 10.0, 20.0],
        &[0.0, 9.0, 20.0],
        &[0.0, 10.0, 25.0],
        0.02,
    );
    assert_eq!(c.eigen_rel_err.len(), 3);
    // Against the target: λ0 against λ_max (25), λ2 relative.
    assert!((c.target_rel_err[0] - 0.001 / 25.0).abs() < 1e-15);
    assert!((c.target_rel_err[2] - 4.8 / 25.0).abs() < 1e-12);
    assert!((c.max_target_rel_err - 4.8 / 25.0).abs() < 1e-12);
    assert!((c.eigen_rel_err[0] - 0.001 / 20.0).abs() < 1e-15);
    assert_eq!(c.eigen_rel_err[1], 0.0);
    assert!((c.eigen_rel_err[2] - 0.01).abs() < 1e-12);
    assert!((c.thesis_rel_err[1] - 1.0 / 9.0).abs() < 1e-12);
    assert!((c.max_rel_err - 0.01).abs() < 1e-12);
    assert!(c.pass);
    assert_eq!(comparison_failure("g", &c), None);
    let strict = compare_eigenvalues(&[0.001, 10.0, 20.2], &[0.0, 10.0, 20.0], &[], &[], 0.005);
    assert!(!strict.pass);
    let msg = comparison_failure("g", &strict).unwrap();
    assert!(msg.contains("1.00% > 0.50%"), "{msg}");
    // A predicted value under the zero threshold is a zero too.
    let tiny = 0.5 * ZERO_EIGENVALUE_REL * 20.0;
    let z = compare_eigenvalues(&[0.01, 20.0], &[tiny, 20.0], &[], &[], 1.0);
    assert!((z.eigen_rel_err[0] - (0.01 - tiny).abs() / 20.0).abs() < 1e-15);
}

#[test]
fn a_released_grasp_must_be_stable_beyond_round_off() {
    assert!(unstable_failure("g", &[-1e-9, 1.0, 100.0], "the full model's", None).is_none());
    let msg = unstable_failure("g", &[-2.5, 1.0, 100.0], "the full model's", None).unwrap();
    assert!(
        msg.contains("λ0 = -2.500") && msg.contains("hold_in_fixture"),
        "{msg}"
    );
    assert!(unstable_failure("g", &[], "Nguyen's", None).is_none());
}

fn axis(predicted_stiffness: f64, returned: bool, max_slip_m: f64) -> StabilityAxis {
    StabilityAxis {
        axis: 0,
        amplitude: 2e-4,
        returned,
        residual: 0.5,
        settle_time_s: None,
        predicted_stiffness,
        max_slip_m,
        peak_ratio: 1.0,
        bounded: true,
        crossings: 0,
        growth: None,
        neutral_residual: None,
    }
}

fn stability(axes: Vec<StabilityAxis>) -> StabilityReport {
    StabilityReport {
        axes,
        limits: Vec::new(),
        regrasps: 0,
    }
}

#[test]
fn only_a_stable_axis_must_return() {
    let st = stability;
    let judge = |r: &StabilityReport| stability_failures("g", r, false, 0.1);
    assert!(judge(&st(vec![axis(100.0, true, 0.0)])).is_empty());
    // Predicted unstable: not returning is what the thesis says.
    assert!(judge(&st(vec![axis(-5.0, false, 0.0)])).is_empty());
    let f = judge(&st(vec![axis(100.0, false, 0.0)]));
    assert_eq!(f.len(), 1);
    assert!(!f[0].contains("slid"), "{}", f[0]);
    let f = judge(&st(vec![axis(100.0, false, 5.0 * run::SLIP_ONSET_M)]));
    assert!(f[0].contains("beyond the stick region"), "{}", f[0]);
    // Sliding fingers: a bounded oscillation is stable (energy is conserved), an unbounded
    // motion is not.
    let sliding = |r: &StabilityReport| stability_failures("g", r, true, 0.1);
    assert!(sliding(&st(vec![axis(100.0, false, 0.0)])).is_empty());
    let mut far = axis(100.0, false, 0.0);
    (far.peak_ratio, far.bounded) = (2.5, false);
    assert_eq!(sliding(&st(vec![far])).len(), 1);
    // Sticking fingers: an undamped oscillation about the hold pose is stable; staying away
    // from it is not.
    let mut swinging = axis(100.0, false, 0.0);
    swinging.crossings = 12;
    assert!(judge(&st(vec![swinging.clone()])).is_empty());
    swinging.bounded = false;
    assert_eq!(judge(&st(vec![swinging])).len(), 1);
}

/// A release onto a neutral mode must stay where the model leaves it: bounded, its residual
/// within `NEUTRAL_RESIDUAL_TOL` of the amplitude from the predicted one; one that comes back
/// (a stiffness the model does not have) or runs away fails.
#[test]
fn a_neutral_release_must_stay_where_it_was_left() {
    let judge = |a: StabilityAxis| stability_failures("g", &stability(vec![a]), false, 0.1);
    let stays = StabilityAxis {
        amplitude: 4e-3,
        residual: 3.9e-3,
        neutral_residual: Some(4e-3),
        ..axis(0.0, false, 0.0)
    };
    assert!(judge(stays.clone()).is_empty());
    let came_back = StabilityAxis {
        residual: 1e-4,
        returned: true,
        ..stays.clone()
    };
    let f = judge(came_back);
    assert!(f.len() == 1 && f[0].contains("neutral mode"), "{f:?}");
    let ran = StabilityAxis {
        residual: 9e-3,
        peak_ratio: 2.3,
        bounded: false,
        ..stays
    };
    assert_eq!(judge(ran).len(), 1);
}

/// A predicted zero eigenvalue must be measured as zero (below the noise floor); a nonzero
/// prediction is left to the comparison.
#[test]
fn a_neutral_mode_must_measure_zero() {
    assert!(neutral_failures("g", &[0.0, 150.0, 2000.0], &[0.0, 151.0, 2001.0]).is_empty());
    let f = neutral_failures("g", &[0.3, 150.0, 2000.0], &[0.0, 151.0, 2001.0]);
    assert!(
        f.len() == 1 && f[0].contains("λ0") && f[0].contains("noise floor"),
        "{f:?}"
    );
    assert!(neutral_failures("g", &[0.3, 150.0], &[0.31, 151.0]).is_empty());
}

fn unstable_release(peak_ratio: f64, measured: Option<f64>) -> StabilityAxis {
    StabilityAxis {
        peak_ratio,
        bounded: peak_ratio <= BOUNDED_PEAK_RATIO,
        growth: Some(GrowthReport {
            predicted_rate_per_s: 20.0,
            quasi_static_rate_per_s: 22.0,
            mode: vec![0.0, 0.0, 1.0],
            measured_rate_per_s: measured,
            rel_err: measured.map(|m| m / 20.0 - 1.0),
            quasi_static_rel_err: measured.map(|m| m / 22.0 - 1.0),
            fit_rel_rms: measured.map(|_| 1e-3),
            fit_window_s: measured.map(|_| 0.1),
            observable: true,
            fingers_slid: false,
        }),
        ..axis(-0.05, false, 0.0)
    }
}

/// An unstable release must turn away at the predicted rate; the largest-return search's
/// unstable trials are judged alike.
#[test]
fn an_unstable_release_must_turn_away_at_the_predicted_rate() {
    let judge = |a: StabilityAxis| stability_failures("g", &stability(vec![a]), true, 0.1);
    assert!(judge(unstable_release(9.0, Some(21.0))).is_empty());
    assert!(judge(unstable_release(9.0, Some(18.5))).is_empty());
    let f = judge(unstable_release(9.0, Some(23.0)));
    assert!(f.len() == 1 && f[0].contains("+15.0% off"), "{f:?}");
    let f = judge(unstable_release(9.0, Some(17.0)));
    assert!(f.len() == 1 && f[0].contains("-15.0% off"), "{f:?}");
    let f = judge(unstable_release(1.2, Some(20.0)));
    assert!(f.len() == 1 && f[0].contains("did not turn away"), "{f:?}");
    let f = judge(unstable_release(9.0, None));
    assert!(f.len() == 1 && f[0].contains("no growth rate"), "{f:?}");
    // Too slow to be seen within the window: not judged; the fingers slid: only turning away
    // is judged.
    let mut slow = unstable_release(1.2, Some(20.0));
    slow.growth.as_mut().unwrap().observable = false;
    assert!(judge(slow).is_empty());
    let mut slid = unstable_release(9.0, Some(60.0));
    slid.growth.as_mut().unwrap().fingers_slid = true;
    assert!(judge(slid.clone()).is_empty());
    slid.peak_ratio = 1.5;
    assert_eq!(judge(slid).len(), 1);
    let mut rep = stability(Vec::new());
    rep.limits.push(StabilityLimit {
        axis: 5,
        largest_returned: None,
        first_failed: Some(0.008),
        trials: vec![unstable_release(1.0, Some(20.0))],
        stopped_by: None,
        fresh_grasp: false,
        predicted: None,
        predicted_by: None,
        bisected: false,
    });
    assert_eq!(stability_failures("g", &rep, true, 0.1).len(), 1);
}

/// A bisected release limit (thesis Cor. 4.3) must bracket the prediction within the
/// tolerance; one not bisected, or without a prediction, is not judged.
#[test]
fn a_bisected_release_limit_must_match_its_prediction() {
    let limit = |lo: Option<f64>, hi: Option<f64>, predicted: Option<f64>, bisected: bool| {
        let mut rep = stability(Vec::new());
        rep.limits.push(StabilityLimit {
            axis: 0,
            largest_returned: lo,
            first_failed: hi,
            trials: Vec::new(),
            stopped_by: None,
            fresh_grasp: false,
            predicted,
            predicted_by: Some("a contact leaves its face".into()),
            bisected,
        });
        limit_failures("g", &rep, 0.1).len()
    };
    // Inside [61.7, 64] mm, or within 10% of it.
    assert_eq!(limit(Some(0.0617), Some(0.064), Some(0.062), true), 0);
    assert_eq!(limit(Some(0.0617), Some(0.064), Some(0.060), true), 0);
    assert_eq!(limit(Some(0.0617), Some(0.064), Some(0.069), true), 0);
    // Beyond 10% on either side.
    assert_eq!(limit(Some(0.0617), Some(0.064), Some(0.050), true), 1);
    assert_eq!(limit(Some(0.0617), Some(0.064), Some(0.080), true), 1);
    // Every release returned: only the largest bounds it.
    assert_eq!(limit(Some(0.0617), None, Some(0.2), true), 0);
    assert_eq!(limit(Some(0.0617), None, Some(0.05), true), 1);
    // Not bisected, or nothing predicted: not judged.
    assert_eq!(limit(Some(0.0617), Some(0.064), Some(0.050), false), 0);
    assert_eq!(limit(Some(0.0617), Some(0.064), None, true), 0);
}

fn slip(full: Option<(f64, EventKind)>, onset: Option<f64>, loss: Option<f64>) -> SlipReport {
    SlipReport {
        direction_O: [0.0, 0.0, 1.0],
        predicted_onset_n: Some(1.0),
        predicted_finger: Some(0),
        predicted_event: Some(EventKind::Slip),
        full_model_onset_n: full.map(|f| f.0),
        full_model_finger: full.map(|_| 0),
        full_model_event: full.map(|f| f.1),
        full_model_error: None,
        measured_contact_loss_n: loss,
        measured_contact_loss_finger: loss.map(|_| 0),
        measured_onset_n: onset,
        measured_finger: onset.map(|_| 0),
        slip_m: vec![0.0; 3],
        max_ratio: vec![0.5; 3],
        slip_after_hold_m: Vec::new(),
        creep_m: vec![0.0; 3],
        stuck_after_hold: Vec::new(),
        after_slip: None,
    }
}

/// Like with like: a predicted slip against the measured onset, a predicted loss of contact
/// against the measured loss; the full model is the criterion, Ch. 4 only when it failed.
#[test]
fn slip_is_judged_like_with_like() {
    let criteria = SlipCriteria {
        max_force: 3.0,
        rate_n_per_s: 5.0,
        onset_rel_tol: 0.05,
    };
    let k = Matrix6::identity() * 1000.0;
    let judge = |s: SlipReport| slip_failures("g", &[s], &criteria, &k, 0.1);
    assert!(judge(slip(Some((2.0, EventKind::Slip)), Some(2.05), None)).is_empty());
    let f = judge(slip(Some((2.0, EventKind::Slip)), Some(2.5), None));
    assert!(
        f[0].contains("slip onset measured 2.500 N, predicted 2.000 N by the full model"),
        "{}",
        f[0]
    );
    // A predicted loss of contact is compared with the measured loss, not the onset.
    let loss = slip(Some((2.0, EventKind::LossOfContact)), Some(0.5), Some(2.02));
    assert!(judge(loss).is_empty());
    let f = judge(slip(Some((2.0, EventKind::LossOfContact)), None, None));
    assert!(f[0].contains("no contact loss up to 3.000 N"), "{}", f[0]);
    // Nothing predicted but an event measured well below the ramp's end.
    let f = judge(slip(None, Some(1.0), None));
    assert!(f[0].contains("predicts no finger event"), "{}", f[0]);
    // The full model failed: Ch. 4 (1.0 N, slip) is the criterion.
    let mut ch4 = slip(None, Some(1.02), None);
    ch4.full_model_error = Some("no equilibrium".into());
    assert!(judge(ch4).is_empty());
    // Creep while sticking beyond the limit.
    let mut creep = slip(Some((2.0, EventKind::Slip)), Some(2.0), None);
    creep.creep_m = vec![0.0, 2.0 * run::CREEP_MAX_M, 0.0];
    let f = judge(creep);
    assert!(f[0].contains("finger 1 crept"), "{}", f[0]);
}

/// The report's top level is the first grasp's, its failures every grasp's, and the timing
/// the sum.
#[test]
fn assembling_a_report_of_two_grasps() {
    let scn = scenario("cube");
    let object = setup::build_object(&scn.shape).unwrap();
    let ok = run_scenario(&scn, &no_sim(), &mut ()).unwrap().grasps[0].clone();
    let why = InfeasibleGrasp::OutsideFrictionCone {
        label: "second".into(),
        worst_ratio: 1.5,
    };
    let bad = infeasible_grasp("second", &why);
    let failure = format!("infeasible: {why}");
    assert_eq!(bad.failures, vec![failure.clone()]);
    let clock = Clock {
        synthesis_s: 0.5,
        sim_s: 2.0,
        steps: 1000,
    };
    let r = assemble_report("two", &object, vec![ok.clone(), bad], &clock);
    assert!(!r.pass);
    assert_eq!(r.failures, vec![failure]);
    assert_eq!(r.grasps.len(), 2);
    assert_eq!(r.contacts.len(), ok.contacts.len());
    assert_eq!(r.force_closure.verdict, ok.force_closure.verdict);
    assert_eq!(r.object.size_m, object.size);
    assert_eq!(r.timing.steps_per_s, 500.0);
}

/// Records what a recorder would get: every step index and every phase.
#[derive(Default)]
struct Tape {
    steps: Vec<u64>,
    phases: Vec<(String, u64)>,
}

impl run::Observer for Tape {
    fn phase(&mut self, name: &str, step: u64, _time: f64) {
        self.phases.push((name.into(), step));
    }
    fn step(&mut self, s: &run::StepSample<'_>) {
        self.steps.push(s.step);
    }
}

/// The watchdog: with a budget of 300 physics steps the cube's run stops at step 300, in the
/// `close` phase (approach 151 steps, hold 50, close 101), with an execution failure naming
/// the step, the phase and the budget; the observer (the recorder) has every step up to it,
/// none missing. The shipped scenarios' budgets are far above what they take.
#[test]
fn the_watchdog_stops_a_run_at_its_step_budget_with_the_recording_complete() {
    let scn = scenario("cube");
    let object = setup::build_object(&scn.shape).unwrap();
    let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
    let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
    let axes: Vec<usize> = (0..6).collect();
    let mut tape = Tape::default();
    let opts = RunOptions {
        quick: false,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let r = protocols::simulate_within(&scn, &opts, &object, &hand, plan, &axes, &mut tape, 300);
    match r {
        Err(RunError::Execution { step, reason }) => {
            assert_eq!(step, 300, "{reason}");
            assert!(
                reason.contains("watchdog") && reason.contains("`close`") && reason.contains("300"),
                "{reason}"
            );
        }
        Err(e) => panic!("expected the watchdog, got {e}"),
        Ok(_) => panic!("expected the watchdog to stop the run"),
    }
    assert_eq!(tape.steps, (1..=300).collect::<Vec<u64>>());
    let names: Vec<&str> = tape.phases.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(names, ["approach", "close"]);
    // The real budget: twice the bound, which the cube's full run (25 513 steps) stays under.
    let budget = protocols::step_budget(&scn);
    assert!(budget > 4 * 25_513, "budget {budget} steps");
}

/// The cube's quick run on `threads` threads, watched by a [`Tape`], within `budget` steps.
fn cube_on_threads(threads: usize, budget: Option<u64>) -> (Result<SimResult, RunError>, Tape) {
    let scn = scenario("cube");
    let object = setup::build_object(&scn.shape).unwrap();
    let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
    let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
    let opts = RunOptions {
        quick: true,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let budget = budget.unwrap_or_else(|| protocols::step_budget(&scn));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut tape = Tape::default();
        let r = protocols::simulate_within(
            &scn,
            &opts,
            &object,
            &hand,
            plan,
            &SPATIAL_AXES,
            &mut tape,
            budget,
        );
        (r, tape)
    })
}

/// The protocols that run on forks of one settled state (the stiffness axes, the stability
/// releases: `harness::fork`) give bit-identical results on one thread and on two, and the
/// same timeline: every step once, in order, the phases in the serial order.
#[test]
fn forked_protocols_do_not_depend_on_the_threads() {
    let (one, tape_one) = cube_on_threads(1, None);
    let (two, tape_two) = cube_on_threads(2, None);
    let (one, two) = (one.unwrap(), two.unwrap());
    assert_eq!(one.K_measured, two.K_measured);
    assert_eq!(one.hysteresis.to_bits(), two.hysteresis.to_bits());
    assert_eq!(one.steps, two.steps);
    let json = |r: &SimResult| serde_json::to_string(&r.stability).unwrap();
    assert_eq!(json(&one), json(&two));
    assert_eq!(tape_one.steps, (1..=one.steps).collect::<Vec<u64>>());
    assert_eq!(tape_one.steps, tape_two.steps);
    assert_eq!(tape_one.phases, tape_two.phases);
    let names: Vec<String> = tape_one.phases.iter().map(|p| p.0.clone()).collect();
    let axis = |a: usize| {
        names
            .iter()
            .position(|n| n.starts_with(&format!("stiffness axis {a} ")))
    };
    let axes: Vec<usize> = (0..6)
        .map(|a| axis(a).expect("every axis is measured"))
        .collect();
    assert!(axes.windows(2).all(|w| w[0] < w[1]), "{names:?}");
    assert!(
        names.iter().any(|n| n.starts_with("stability axis 5")),
        "{names:?}"
    );
}

/// The grasp search scores its pose grid and refines its best poses on all cores: the duck's
/// search (and its synthesis-only report) is the same on one thread and on two.
#[test]
fn the_grasp_search_does_not_depend_on_the_threads() {
    let scn = scenario("duck");
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut r = pool.install(|| run_scenario(&scn, &no_sim(), &mut ()).unwrap());
        r.timing = Default::default();
        for s in &mut r.searches {
            s.search_s = 0.0;
        }
        serde_json::to_string(&r).unwrap()
    };
    let one = on(1);
    assert!(one.contains("\"verdict\":\"found\""), "{one}");
    assert_eq!(one, on(2));
}

/// The watchdog counts a fork's steps after those of the forks before it: a budget that runs
/// out within the third stiffness axis stops the run at that step, in that axis' phase, with
/// every step before it observed, on two threads as on one.
#[test]
fn the_watchdog_charges_the_forks_in_their_order() {
    let (_, tape) = cube_on_threads(1, None);
    let start = |a: usize| {
        tape.phases
            .iter()
            .find(|p| p.0.starts_with(&format!("stiffness axis {a} ")))
            .map(|p| p.1)
            .unwrap()
    };
    let budget = (start(2) + start(3)) / 2;
    for threads in [1, 2] {
        let (r, tape) = cube_on_threads(threads, Some(budget));
        match r {
            Err(RunError::Execution { step, reason }) => {
                assert_eq!(step, budget, "{reason}");
                assert!(reason.contains("`stiffness axis 2 "), "{reason}");
            }
            Err(e) => panic!("expected the watchdog, got {e}"),
            Ok(_) => panic!("expected the watchdog to stop the run"),
        }
        assert_eq!(tape.steps, (1..=budget).collect::<Vec<u64>>());
        assert_eq!(tape.phases.last().unwrap().1, start(2));
    }
}

/// The full model of a plan at its planned equilibrium, with the plan's joint stiffness.
fn planned_model(
    scn: &Scenario,
    hand: &HandModel,
    plan: &setup::PlannedGrasp,
    k_contact: f64,
) -> model::FullModel {
    let sticking = !matches!(scn.contact, ContactModel::Frictionless);
    let fingers = plan
        .fingers
        .iter()
        .map(|pf| pf.model_finger(hand, k_contact, sticking))
        .collect();
    model::FullModel::new(fingers, scn.X_HO, plan.reference_O).unwrap()
}

/// The implicit-function linearization of every finger sums to the full model's central-
/// difference stiffness (converged Newton solves at ±h), with rigid and compliant contacts,
/// on a sticking and a frictionless grasp; and its derivative along a joint-stiffness
/// direction matches a finite difference of it.
#[test]
fn finger_linearization_matches_the_full_models_central_differences() {
    for (name, k_contact) in [
        ("cube", f64::INFINITY),
        ("cube", 2e6),
        ("triangle_ring", f64::INFINITY),
        ("tetrahedron", 5e5),
    ] {
        let scn = scenario(name);
        let object = setup::build_object(&scn.shape).unwrap();
        let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
        let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
        let full = planned_model(&scn, &hand, &plan, k_contact);
        let K_fd = full.stiffness(1e-6 * object.size, 1e-5).unwrap();
        let mut K_lin = Matrix6::zeros();
        for (i, pf) in plan.fingers.iter().enumerate() {
            K_lin += full.linearize(i).stiffness(&pf.K_theta).unwrap();
        }
        let err = (K_lin - K_fd).norm() / K_fd.norm();
        assert!(
            err < 1e-6,
            "{name} k_c {k_contact}: rel err {err:e}\n{K_lin}\n{K_fd}"
        );
        // Derivative along a joint-stiffness direction of finger 0.
        let lin = full.linearize(0);
        let K0 = plan.fingers[0].K_theta;
        let dK = nalgebra::Matrix3::new(1.0, 0.3, 0.0, 0.3, 0.5, -0.2, 0.0, -0.2, 0.8) * 1e-2;
        let (_, d) = lin.stiffness_and_derivatives(&K0, &[dK]).unwrap();
        let h = 1e-3;
        let fd = (lin.stiffness(&(K0 + dK * h)).unwrap() - lin.stiffness(&(K0 - dK * h)).unwrap())
            / (2.0 * h);
        let err = (d[0] - fd).norm() / fd.norm().max(1e-300);
        assert!(err < 1e-6, "{name}: derivative rel err {err:e}");
    }
}

/// The compensated realization brings the full model (rigid contacts, at the plan) closer to
/// the springs' K on the shipped per-contact grasps than the thesis mapping, never worse, and
/// leaves the equilibrium unchanged: every finger still exerts its planned force.
#[test]
fn compensation_reaches_the_springs_k_in_the_full_model() {
    for name in ["cube", "tetrahedron", "hexprism", "triangle_ring"] {
        let scn = scenario(name);
        let object = setup::build_object(&scn.shape).unwrap();
        let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
        for gi in 0..scn.grasps.len() {
            let plan = setup::plan_grasp(&scn, gi, &object, &hand).unwrap();
            let r = plan.realization.as_ref().expect("realized");
            assert_ne!(
                r.status,
                realization::RealizationStatus::ThesisMapping,
                "{name}"
            );
            let axes: &[usize] = if scn.planar {
                &PLANAR_AXES
            } else {
                &SPATIAL_AXES
            };
            let t = normalized_eigenvalues(&plan.target_K, object.size, axes);
            let after = eigen_errors(&normalized_eigenvalues(&r.K, object.size, axes), &t);
            let before = eigen_errors(&normalized_eigenvalues(&r.K_start, object.size, axes), &t);
            let worst = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(*b));
            eprintln!(
                "{name}[{gi}]: thesis mapping {:.3}% → compensated {:.4}% (residual {:.2e} → {:.2e}, {} it)",
                worst(&before) * 100.0,
                worst(&after) * 100.0,
                r.start_weighted_residual,
                r.weighted_residual,
                r.iterations
            );
            // Never worse than the thesis mapping, in the eigenvalues or the matrix; the planar
            // frictionless ring (3 compared eigenvalues) is met exactly.
            assert!(worst(&after) <= worst(&before) + 1e-12, "{name}[{gi}]");
            assert!(
                r.weighted_residual <= r.start_weighted_residual * (1.0 + 1e-9),
                "{name}[{gi}]"
            );
            if scn.planar {
                assert!(
                    worst(&after) < 1e-5,
                    "{name}[{gi}]: {:.4}%",
                    worst(&after) * 100.0
                );
            }
            // Same forces: the model built from the compensated plan has the planned forces.
            let full = planned_model(&scn, &hand, &plan, f64::INFINITY);
            for (e, pf) in full.equilibrium().iter().zip(&plan.fingers) {
                let F_O = scn.X_HO.rotation.inverse() * e.F_H;
                assert!(
                    (F_O - pf.F_O).norm() < 1e-9 * (1.0 + pf.F_O.norm()),
                    "{name}"
                );
            }
        }
    }
}

/// What no joint stiffness compensates is the tips' rolling: on the cube, the compensated
/// error at the plan falls with the fingertip radius (8 → 4 → 2 → 0.5 mm: 1.45, 0.93, 0.64,
/// 0.16% when written) and is under 0.2% at 0.5 mm.
#[test]
fn the_uncompensated_part_scales_with_the_tip_radius() {
    let mut scn = scenario("cube");
    // Small tips leave the distal link's cylinder nearer the face than the tip.
    scn.sim.finger_links_collide = false;
    let object = setup::build_object(&scn.shape).unwrap();
    let mut errs = Vec::new();
    for r in [0.008, 0.004, 0.002, 0.0005] {
        let mut hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
        for f in &mut hand.fingers {
            f.tip_radius = r;
        }
        let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
        let t = normalized_eigenvalues(&plan.target_K, object.size, &SPATIAL_AXES);
        let e = eigen_errors(
            &normalized_eigenvalues(
                &plan.realization.as_ref().expect("realized").K,
                object.size,
                &SPATIAL_AXES,
            ),
            &t,
        );
        errs.push(e.iter().fold(0.0f64, |a, b| a.max(*b)));
    }
    eprintln!("compensated error by tip radius 8/4/2/0.5 mm: {errs:?}");
    for k in 0..3 {
        assert!(
            errs[k + 1] < 0.75 * errs[k],
            "smaller tips, smaller error: {errs:?}"
        );
    }
    assert!(errs[3] < 2e-3, "{errs:?}");
}

/// The slowest mode of the fingers on the held object, which sets the stiffness ramps' settle:
/// frictionless fingers slide along the faces after each displacement (the simulated
/// `triangle_ring` relaxes with a time constant of 19–23 ms, and its quick 60 ms settle read
/// λ0 0.2–0.3% off the full model); sticking fingers are locked by their contacts.
#[test]
fn the_hold_time_constant_is_the_sliding_fingers_relaxation() {
    let tau = |name: &str, gi: usize| {
        let mut scn = scenario(name);
        // The traced relaxation was of the thesis mapping's gains.
        scn.control.realization = crate::scenario::Realization::Nguyen;
        let object = setup::build_object(&scn.shape).unwrap();
        let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
        let plan = setup::plan_grasp(&scn, gi, &object, &hand).unwrap();
        let sticking = !matches!(scn.contact, ContactModel::Frictionless);
        let fingers = plan
            .fingers
            .iter()
            .map(|pf| pf.model_finger(&hand, 2e6, sticking))
            .collect();
        let full = model::FullModel::new(fingers, scn.X_HO, plan.reference_O).unwrap();
        protocols::hold_time_constant(&full, &plan, &scn.X_HO)
    };
    for gi in 0..2 {
        let t = tau("triangle_ring", gi).expect("frictionless fingers relax");
        assert!(
            (0.015..0.04).contains(&t),
            "triangle_ring grasp {gi}: τ = {t} s"
        );
    }
    assert_eq!(tau("cube", 0), None);
}

/// A plan whose full model could not be assessed keeps the thesis mapping and says so: no
/// error arrays, no residuals (null in the report, not NaN).
#[test]
fn an_unassessed_realization_is_reported_as_such() {
    let scn = scenario("cube");
    let object = setup::build_object(&scn.shape).unwrap();
    let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
    let mut plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
    plan.realization = Err("finger 1 is at a singular posture".into());
    let t = target_report(&scn, 0, &plan, object.size, &SPATIAL_AXES);
    assert!(
        t.status.starts_with("not assessed: finger 1"),
        "{}",
        t.status
    );
    assert!(t.predicted_rel_err.is_empty() && t.thesis_mapping_rel_err.is_empty());
    assert_eq!((t.weighted_residual, t.iterations), (None, 0));
    let json = serde_json::to_value(&t).unwrap();
    assert!(json["weighted_residual"].is_null());
    assert_eq!(t.eigenvalues.len(), 6);
}

fn after_slip(positive: bool, returned: bool, before: f64, after: f64) -> AfterSlipReport {
    AfterSlipReport {
        rest_s: Some(0.2),
        stuck: vec![true; 3],
        energy_before_j: before,
        energy_after_j: after,
        eigenvalues: vec![if positive { 50.0 } else { -1.0 }, 100.0, 200.0],
        positive_definite: positive,
        release: Some(axis(100.0, returned, 0.0)),
        contact_O: vec![None; 3],
        shift_m: vec![None; 3],
        in_stick_region: vec![None; 3],
    }
}

/// Slip that stabilizes: K̃ ≻ 0 at rest, the small release returns, the energy did not grow;
/// each breach is its own failure.
#[test]
fn after_a_slip_the_grasp_must_be_stable_and_lower_in_energy() {
    assert!(after_slip_failures("g", &after_slip(true, true, 2.0, 1.9), false, 0.1).is_empty());
    let f = after_slip_failures("g", &after_slip(false, false, 2.0, 2.1), false, 0.1);
    assert_eq!(f.len(), 3, "{f:#?}");
    assert!(
        f[0].contains("not positive definite")
            && f[1].contains("after the slip")
            && f[2].contains("energy grew")
    );
}

/// The sampled loop's plant (`sampled::SampledPlant`, the DAE reduced by its contact
/// constraints) under an infinitely fast servo has the full model's static stiffness:
/// `−C_x·A_cl⁻¹·B_w = K⁻¹`, on sticking grasps of three shapes.
#[test]
fn the_continuous_sampled_loop_has_the_full_models_stiffness() {
    for name in ["cube", "tetrahedron", "hexprism"] {
        let scn = scenario(name);
        let object = setup::build_object(&scn.shape).unwrap();
        let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
        let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
        let M_Q = object_inertia(&object, scn.mass, &plan.reference_O);
        let sampled::PlannedLoop {
            plant, K_theta: K, ..
        } = sampled::planned(&hand, &plan, &scn.X_HO, true, &M_Q).unwrap();
        assert_eq!(
            plant.A.nrows(),
            12,
            "{name}: rigid sticking contacts leave the 6 DOF"
        );
        let A_cl = plant.continuous_loop(&K);
        let compliance = -(&plant.C_x * A_cl.clone().try_inverse().unwrap() * &plant.B_w);
        let K_model = planned_model(&scn, &hand, &plan, f64::INFINITY)
            .stiffness(1e-6 * object.size, 1e-5)
            .unwrap();
        let K_dyn = nalgebra::Matrix6::from_fn(|r, c| compliance[(r, c)])
            .try_inverse()
            .unwrap();
        let err = (K_dyn - K_model).norm() / K_model.norm();
        assert!(
            err < 1e-4,
            "{name}: relative error {err:e}\n{K_dyn}\n{K_model}"
        );
        // And every mode of the continuous loop decays (the grasp is stable and damped).
        let re = A_cl
            .complex_eigenvalues()
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(re < 0.0, "{name}: max Re λ = {re}");
    }
}

/// The cube's sampled loop at the servo rates and stiffness scales where the simulator held and
/// where it lost the grasp (`sweeps/cube_servo_stiffness.ron`): printed for the record.
#[test]
fn sampled_loop_limits_of_the_cube() {
    let scn = scenario("cube");
    let object = setup::build_object(&scn.shape).unwrap();
    let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
    let plan = setup::plan_grasp(&scn, 0, &object, &hand).unwrap();
    let M_Q = object_inertia(&object, scn.mass, &plan.reference_O);
    let sampled::PlannedLoop {
        plant,
        K_theta: K,
        damping: D,
    } = sampled::planned(&hand, &plan, &scn.X_HO, true, &M_Q).unwrap();
    for hz in [50.0, 100.0, 200.0, 500.0, 1000.0] {
        let (rho, lim) = sampled::limit(&plant, &K, &D, 1.0 / hz, sampled::Damping::Modal);
        eprintln!("{hz} Hz: rho {rho:.4}, limit {lim:?}");
    }
}
