//! The eigenvalue regression (graspbench issue 5, item 6).
//!
//! Every shipped scenario runs with `--quick` protocols and must
//! (a) pass its own criteria: the measured eigenvalues of K̃ within the scenario's tolerance of
//!     the full model's (zero eigenvalues in absolute terms against λ_max), and
//! (b) reproduce `tests/golden/<scenario>.ron`: predicted and measured eigenvalues within 0.5%.
//!
//! A mismatch in (b) with (a) still passing means the simulation or the model changed
//! behaviour (a solver setting, the hand, a contact parameter): review the diff, then
//! regenerate with `UPDATE_GOLDEN=1 cargo test --release --test integration`.

use graspbench::harness::{RunOptions, eigen_errors, run_scenario};
use graspbench::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Relative tolerance against the golden values.
const GOLDEN_TOL: f64 = 0.005;
/// Every shipped grasp's measured eigenvalues against the full model's (max relative error).
const FIDELITY_TOL: f64 = 0.001;
/// The measured error against the target within this (relative to 1 + the predicted error)
/// of what the plan predicted: the settled grasp and the contact compliance move it that
/// little.
const TARGET_CONSISTENCY_TOL: f64 = 0.005;

#[derive(Debug, Serialize, Deserialize)]
struct Golden {
    scenario: String,
    grasps: Vec<GoldenGrasp>,
}

#[derive(Debug, Serialize, Deserialize)]
struct GoldenGrasp {
    label: String,
    /// Eigenvalues of K̃ of the full model, ascending, N/m.
    predicted: Vec<f64>,
    /// Measured eigenvalues of K̃, ascending, N/m.
    measured: Vec<f64>,
}

pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `--quick` protocols, with the simulation.
pub(crate) const QUICK: RunOptions = RunOptions {
    quick: true,
    no_sim: false,
    seed: 0,
    region_samples: 0,
};

/// Runs a variant of `cube.ron` (named so in errors) with quick protocols.
fn run_cube_variant(src: &str) -> graspbench::report::Report {
    let scn = Scenario::from_str(src, Path::new("cube.ron")).unwrap_or_else(|e| panic!("{e}"));
    run_scenario(&scn, &QUICK, &mut ()).unwrap_or_else(|e| panic!("{e}"))
}

fn check(name: &str) -> graspbench::report::Report {
    let path = root().join("scenarios").join(format!("{name}.ron"));
    let scn = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: true,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(report.failures.is_empty(), "{name}: {:#?}", report.failures);
    let mut grasps = Vec::new();
    for g in &report.grasps {
        let m = g
            .measured
            .as_ref()
            .unwrap_or_else(|| panic!("{name}/{}: not measured", g.label));
        let c = g.comparison.as_ref().expect("comparison");
        // (a) the scenario's own criterion, with the numbers in the message.
        for (i, e) in c.eigen_rel_err.iter().enumerate() {
            assert!(
                *e <= c.tolerance,
                "{name}/{}: λ{i} measured {:.4} N/m, predicted {:.4} ({:.3}% > {:.1}%)",
                g.label,
                m.eigenvalues[i],
                g.predicted.eigenvalues[i],
                e * 100.0,
                c.tolerance * 100.0
            );
        }
        // The fidelity every shipped grasp reaches (issue 15 item 5; the scenarios' own
        // tolerance is the looser default for user files).
        assert!(
            c.max_rel_err <= FIDELITY_TOL,
            "{name}/{}: measured vs full model {:.4}% > {:.2}%",
            g.label,
            c.max_rel_err * 100.0,
            FIDELITY_TOL * 100.0
        );
        // What the user asked for (issue 15): the compensated realization is never worse than
        // the thesis mapping, and the simulator measures what the plan predicted for it.
        let t = g.predicted.target.as_ref().expect("a target");
        assert_eq!(
            t.realization, "Compensated",
            "{name}: the default realization"
        );
        // The compensation fits the matrix (`harness::realization`: its weighted residual never
        // grows); for the springs' K that has also held per eigenvalue. A desired K with a
        // compliance centre puts the centre first, and its eigenvalues may trade a little
        // (peg_insertion's `centroid`: 0.04% worse at λ0, its matrix residual 0.2% better).
        let worst = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(*b));
        if let (Some(r), Some(r0)) = (t.weighted_residual, t.thesis_mapping_weighted_residual) {
            assert!(
                r <= r0 * (1.0 + 1e-12) + 1e-12,
                "{name}/{}: compensated residual {r} worse than the thesis mapping's {r0}",
                g.label
            );
        }
        assert!(
            t.kind == "desired"
                || worst(&t.predicted_rel_err) <= worst(&t.thesis_mapping_rel_err) + 1e-12,
            "{name}/{}: compensated {:?} worse than the thesis mapping {:?}",
            g.label,
            t.predicted_rel_err,
            t.thesis_mapping_rel_err
        );
        for (i, (m, p)) in c
            .target_rel_err
            .iter()
            .zip(&t.predicted_rel_err)
            .enumerate()
        {
            assert!(
                (m - p).abs() <= TARGET_CONSISTENCY_TOL * (1.0 + p),
                "{name}/{}: λ{i} measured {:.4}% from the target, the plan predicted {:.4}%",
                g.label,
                m * 100.0,
                p * 100.0
            );
        }
        grasps.push(GoldenGrasp {
            label: g.label.clone(),
            predicted: g.predicted.eigenvalues.clone(),
            measured: m.eigenvalues.clone(),
        });
    }
    let golden_path = root().join("tests/golden").join(format!("{name}.ron"));
    let now = Golden {
        scenario: name.into(),
        grasps,
    };
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        let text = ron::ser::to_string_pretty(&now, ron::ser::PrettyConfig::default())
            .expect("serializes");
        std::fs::write(&golden_path, format!("// Eigenvalues of K̃ (N/m) for `{name}` with --quick protocols; regenerate with UPDATE_GOLDEN=1.\n{text}\n"))
            .expect("write golden");
        return report;
    }
    let text = std::fs::read_to_string(&golden_path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with UPDATE_GOLDEN=1 to create it)",
            golden_path.display()
        )
    });
    let golden: Golden =
        ron::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", golden_path.display()));
    assert_eq!(
        golden.grasps.len(),
        now.grasps.len(),
        "{name}: number of grasps changed"
    );
    for (g, n) in golden.grasps.iter().zip(&now.grasps) {
        for (what, old, new) in [
            ("predicted", &g.predicted, &n.predicted),
            ("measured", &g.measured, &n.measured),
        ] {
            let errs = eigen_errors(new, old);
            for (i, e) in errs.iter().enumerate() {
                assert!(
                    *e <= GOLDEN_TOL,
                    "{name}/{}: {what} λ{i} = {:.4} N/m, golden {:.4} ({:.3}% > {:.1}%)",
                    g.label,
                    new[i],
                    old[i],
                    e * 100.0,
                    GOLDEN_TOL * 100.0
                );
            }
        }
    }
    report
}

#[test]
fn every_shipped_scenario_has_a_golden_and_a_test() {
    let mut names: Vec<String> = std::fs::read_dir(root().join("scenarios"))
        .expect("scenarios/")
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let p = e.path();
            if p.extension()? == "ron" {
                Some(p.file_stem()?.to_string_lossy().into_owned())
            } else {
                None
            }
        })
        .collect();
    names.sort();
    assert_eq!(
        names, TESTED,
        "add a #[test] for every scenario in scenarios/"
    );
    for n in &names {
        assert!(
            Path::new(&root().join("tests/golden").join(format!("{n}.ron"))).exists()
                || std::env::var_os("UPDATE_GOLDEN").is_some(),
            "missing tests/golden/{n}.ron"
        );
    }
}

const TESTED: &[&str] = &[
    "cube",
    "cube_kp_unstable",
    "cube_servo",
    "cube_soft_fingers",
    "cube_two_fingers",
    "duck",
    "hex_nut",
    "hexprism",
    "pebble",
    "pebble_soft",
    "peg_insertion",
    "peg_two_point",
    "pegs",
    "tetrahedron",
    "triangle_ring",
    "triangle_ring_friction",
    "triangle_ring_large",
];

/// A mesh scenario with `points: Auto` and no object pose: the search finds a grasp, chooses
/// the pose, and the executed grasp holds and measures within tolerance (`check`).
fn auto_mesh(name: &str) {
    let report = check(name);
    let search = &report.searches[0];
    assert_eq!(search.verdict, "found", "{name}: {:?}", search.reason);
    assert!(search.choose_pose, "{name}: the pose is chosen");
    let executed = search
        .candidates
        .iter()
        .find(|c| c.status == "executed")
        .expect("an executed candidate");
    assert_eq!(executed.executed_as.as_deref(), Some("auto"));
    assert_eq!(report.grasps[0].force_closure.verdict, "force_closure");
}

#[test]
fn duck() {
    auto_mesh("duck");
}

#[test]
fn pebble() {
    auto_mesh("pebble");
}

#[test]
fn hex_nut() {
    auto_mesh("hex_nut");
}

#[test]
fn cube() {
    let report = check("cube");
    // Slip that stabilizes (thesis §4.3.2, Cor. 4.4; issue 16 item 5): after the slip ramp,
    // unloaded and without regrasping, the fingers stick again, K̃ is positive definite, a
    // small release returns, the springs hold less energy than before, and every finger came
    // to rest inside its Cor. 4.2 stick region.
    let a = report.grasps[0].slip[0]
        .after_slip
        .as_ref()
        .expect("the cube slips");
    assert!(a.rest_s.is_some() && a.stuck.iter().all(|s| *s), "{a:#?}");
    assert!(a.positive_definite, "{:?}", a.eigenvalues);
    assert!(a.release.as_ref().is_some_and(|r| r.returned), "{a:#?}");
    assert!(
        a.energy_after_j < a.energy_before_j,
        "energy {} J before, {} J after",
        a.energy_before_j,
        a.energy_after_j
    );
    assert!(a.in_stick_region.iter().all(|r| *r == Some(true)), "{a:#?}");
    assert!(
        a.shift_m.iter().flatten().any(|d| *d > 1e-5),
        "the fingers did slip: {:?}",
        a.shift_m
    );
    // The largest-return search (`stability.doublings`): every axis was tried beyond the
    // protocol's amplitude, and its bracket is consistent with the trials.
    let st = report.grasps[0]
        .stability
        .as_ref()
        .expect("cube runs the stability protocol");
    assert_eq!(st.limits.len(), st.axes.len(), "{:#?}", st.limits);
    for l in &st.limits {
        assert!(
            !l.trials.is_empty(),
            "axis {}: no trial beyond the base amplitude",
            l.axis
        );
        let base = st
            .axes
            .iter()
            .find(|a| a.axis == l.axis)
            .expect("base")
            .amplitude;
        if let Some(r) = l.largest_returned {
            assert!(
                r >= base
                    && l.trials
                        .iter()
                        .chain(&st.axes)
                        .any(|t| t.amplitude == r && t.returned)
            );
        }
        if let (Some(r), Some(f)) = (l.largest_returned, l.first_failed) {
            assert!(f > r, "axis {}: failed at {f} below {r}", l.axis);
        }
    }
}

/// After a protocol that may leave the fingers slipped (here the slip protocol, before the
/// largest-return search), the grasp is executed again from the start; the simulation is
/// deterministic, so every fresh grasp retraces the first one bit for bit, and the recording
/// timeline continues across executions.
#[test]
fn a_fresh_grasp_retraces_the_first_and_continues_the_timeline() {
    use graspbench::harness::run::{Observer, StepSample};
    #[derive(Default)]
    struct Grasps {
        /// Per execution, (X_WO, joints) over its grasp phases.
        runs: Vec<Vec<(nalgebra::Isometry3<f64>, Vec<f64>)>>,
        in_grasp: bool,
        last_step: Option<u64>,
        monotonic: bool,
        steps: u64,
    }
    impl Observer for Grasps {
        fn phase(&mut self, name: &str, _step: u64, _time: f64) {
            if name == "approach" {
                self.runs.push(Vec::new());
            }
            self.in_grasp = matches!(name, "approach" | "close" | "hold" | "release");
        }
        fn step(&mut self, s: &StepSample<'_>) {
            self.monotonic &= self.last_step.is_none_or(|l| s.step > l);
            self.last_step = Some(s.step);
            self.steps += 1;
            if self.in_grasp
                && let Some(r) = self.runs.last_mut()
            {
                r.push((s.X_WO, s.joints.to_vec()));
            }
        }
    }
    let scn = Scenario::load(&root().join("scenarios/cube.ron")).unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: true,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let mut obs = Grasps {
        monotonic: true,
        ..Default::default()
    };
    let report = run_scenario(&scn, &opts, &mut obs).unwrap_or_else(|e| panic!("{e}"));
    let st = report.grasps[0].stability.as_ref().expect("stability");
    assert!(st.regrasps >= 1, "the slip protocol ran before the search");
    assert!(st.limits[0].fresh_grasp, "{:#?}", st.limits[0]);
    assert_eq!(obs.runs.len() as u32, 1 + st.regrasps);
    assert!(obs.monotonic, "the timeline goes back");
    assert_eq!(report.timing.steps, obs.steps, "steps on the timeline");
    let first = &obs.runs[0];
    assert!(!first.is_empty());
    for (k, run) in obs.runs.iter().enumerate().skip(1) {
        assert_eq!(run.len(), first.len(), "execution {k}: grasp length");
        for (i, (a, b)) in run.iter().zip(first).enumerate() {
            assert!(
                a == b,
                "execution {k} differs from the first at grasp step {i}"
            );
        }
    }
}

/// The release along `axis` of grasp `label`.
fn release<'r>(
    report: &'r graspbench::report::Report,
    label: &str,
    axis: usize,
) -> &'r graspbench::report::StabilityAxis {
    let g = report
        .grasps
        .iter()
        .find(|g| g.label == label)
        .unwrap_or_else(|| panic!("no grasp `{label}`"));
    let st = g.stability.as_ref().expect("the stability protocol ran");
    st.axes
        .iter()
        .find(|a| a.axis == axis)
        .unwrap_or_else(|| panic!("{label}: no release along axis {axis}"))
}

/// The lowest measured eigenvalue of grasp `label`'s K̃, N/m.
fn lowest(report: &graspbench::report::Report, label: &str) -> f64 {
    let g = report
        .grasps
        .iter()
        .find(|g| g.label == label)
        .unwrap_or_else(|| panic!("no grasp `{label}`"));
    let m = g.measured.as_ref().expect("measured");
    m.eigenvalues.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Issue 16 item 1: a release that must turn the object away did, at the full model's rate
/// (with the fingers' dynamics) within `tol`.
fn turned_away(a: &graspbench::report::StabilityAxis, tol: f64) {
    let g = a
        .growth
        .as_ref()
        .unwrap_or_else(|| panic!("axis {}: no unstable mode predicted: {a:#?}", a.axis));
    assert!(g.observable && !g.fingers_slid, "axis {}: {g:#?}", a.axis);
    assert!(
        a.peak_ratio >= 3.0,
        "axis {}: moved only {:.2}× the amplitude",
        a.axis,
        a.peak_ratio
    );
    let m = g.measured_rate_per_s.expect("a fitted rate");
    let err = m / g.predicted_rate_per_s - 1.0;
    assert!(
        err.abs() <= tol,
        "axis {}: measured {m:.3} /s, predicted {:.3} /s ({:+.2}%)",
        a.axis,
        g.predicted_rate_per_s,
        100.0 * err
    );
}

/// Thesis Fig. 3.6, measured and seen (issue 16 item 1): the same frictionless points are
/// rotationally stable outside-in (every eigenvalue of the planar K̃ positive; released from a
/// rotation, the ring stays near its equilibrium) and unstable inside-out (one negative;
/// released, the ring turns away at √(−μ) of the full model within 10%).
#[test]
fn triangle_ring() {
    let report = check("triangle_ring");
    let (outside, inside) = (lowest(&report, "outside-in"), lowest(&report, "inside-out"));
    assert!(
        outside > 0.0,
        "outside-in: lowest measured eigenvalue {outside} N/m"
    );
    assert!(
        inside < 0.0,
        "inside-out: lowest measured eigenvalue {inside} N/m"
    );
    let kept = release(&report, "outside-in", 5);
    assert!(kept.bounded && kept.growth.is_none(), "{kept:#?}");
    turned_away(release(&report, "inside-out", 5), 0.1);
    // The planar ring stays in its plane: released along x and y, the inside-out grasp's
    // translations (stable: Ks > 0) come back; out of the plane its contacts above the
    // mid-plane would tilt it.
    for axis in [0, 1] {
        let r = release(&report, "inside-out", axis);
        assert!(
            r.returned && r.residual.abs() < 1e-3 * r.amplitude,
            "{r:#?}"
        );
    }
}

/// Thesis §3.2.2/§3.3.2, "the reverse holds with friction" (issue 16 item 2): sticking
/// fingers with weak tangential springs reverse the signs of `triangle_ring`: the outside-in
/// grasp is unstable in rotation (released, it turns away at the predicted rate), the
/// inside-out grasp stable (released, it swings about its equilibrium and stays near it).
#[test]
fn triangle_ring_friction() {
    let report = check("triangle_ring_friction");
    let (outside, inside) = (lowest(&report, "outside-in"), lowest(&report, "inside-out"));
    assert!(
        outside < 0.0,
        "outside-in: lowest measured eigenvalue {outside} N/m"
    );
    assert!(
        inside > 0.0,
        "inside-out: lowest measured eigenvalue {inside} N/m"
    );
    turned_away(release(&report, "outside-in", 5), 0.1);
    let kept = release(&report, "inside-out", 5);
    assert!(
        kept.growth.is_none() && kept.bounded && kept.crossings >= 2,
        "{kept:#?}"
    );
}

/// Thesis Cor. 4.3 (issue 16 item 6): the frictionless outside-in ring returns from large
/// translations until a fingertip leaves its face, and the full protocol (not `--quick`)
/// brackets and bisects that limit within 10% of the model's (a contact leaving its face at
/// the full model's finger statics, 60 mm); about z it returns from the largest release,
/// 1.5 rad, and the model predicts no limit below it.
#[test]
fn triangle_ring_large() {
    check("triangle_ring_large");
    let path = root().join("scenarios/triangle_ring_large.ron");
    let scn = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: false,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.failures.is_empty(), "{:#?}", report.failures);
    let st = report.grasps[0].stability.as_ref().expect("stability");
    let limit = |axis: usize| st.limits.iter().find(|l| l.axis == axis).expect("searched");
    let x = limit(0);
    let (lo, hi, p) = (
        x.largest_returned.expect("returned"),
        x.first_failed.expect("a failure brackets it"),
        x.predicted.expect("a prediction"),
    );
    assert!(x.bisected && lo >= 0.04 && lo < hi, "{x:#?}");
    assert!((p - 0.06).abs() < 1e-6, "the face's end: {x:#?}");
    assert!(p <= hi && lo <= 1.1 * p, "{x:#?}");
    let rz = limit(5);
    assert_eq!(
        rz.largest_returned,
        Some(graspbench::scenario::MAX_ROTATION_AMPLITUDE_RAD),
        "{rz:#?}"
    );
    assert!(
        rz.first_failed.is_none() && rz.predicted.is_none(),
        "{rz:#?}"
    );
}

/// Issue 16 item 1: a sticking, force-closure grasp that Kp destabilizes (`cube` with weak
/// tangential springs) has a negative measured eigenvalue, and released it turns away.
#[test]
fn cube_kp_unstable() {
    let report = check("cube_kp_unstable");
    let l = lowest(&report, "weak-tangent");
    assert!(l < 0.0, "lowest measured eigenvalue {l} N/m");
    let g = &report.grasps[0];
    assert_eq!(g.force_closure.verdict, "force_closure");
    // About z the mode is strong (λ0) and the fingers stick: the rate is judged. About x it is
    // too slow to be seen in the window (observable: false), and about y the fingers slide as
    // the cube turns away (fingers_slid: true): reported, not judged.
    turned_away(release(&report, "weak-tangent", 5), 0.1);
}

/// Issue 16 item 3 (thesis §3.3.2, Eq. 3.33/3.34, Fig. 3.10): two hard fingers on the cube's
/// ±x faces, finger 1 parked. The grasp does not resist a rotation about P1P2 (x): the full
/// model and the measurement both have one zero eigenvalue (below 1e-6·λ_max, judged by
/// `check`), and a release about x stays where it was left. With 30 N/m tangential springs,
/// Kp = 2·f·d outweighs Ks about y and z: two negative eigenvalues, and released about z the
/// cube turns away at the full model's rate.
#[test]
fn cube_two_fingers() {
    let report = check("cube_two_fingers");
    for label in ["parallel", "flip"] {
        let g = report.grasps.iter().find(|g| g.label == label).unwrap();
        assert_eq!(g.force_closure.verdict, "not_closure", "{label}");
        assert_eq!(
            g.contacts.iter().map(|c| c.finger).collect::<Vec<_>>(),
            [0, 2]
        );
        let m = &g.measured.as_ref().unwrap().eigenvalues;
        assert_eq!(m.iter().filter(|l| **l == 0.0).count(), 1, "{label}: {m:?}");
        let rx = release(&report, label, 3);
        let left = rx
            .neutral_residual
            .expect("a release about P1P2 is neutral");
        assert!(
            (left - rx.amplitude).abs() < 0.05 * rx.amplitude && !rx.returned,
            "{label}: {rx:#?}"
        );
        assert!(
            (rx.residual - left).abs() < 0.25 * rx.amplitude,
            "{label}: {rx:#?}"
        );
    }
    assert!(lowest(&report, "parallel") == 0.0);
    for axis in [4, 5] {
        assert!(release(&report, "parallel", axis).returned);
    }
    let g = report.grasps.iter().find(|g| g.label == "flip").unwrap();
    let m = &g.measured.as_ref().unwrap().eigenvalues;
    assert!(m[0] < 0.0 && m[1] < 0.0 && m[2] == 0.0, "{m:?}");
    turned_away(release(&report, "flip", 5), 0.1);
}

/// Issue 17, Whitney's two-point contact: pushed 40 mm from angular errors (and 1 mm across),
/// every trial inserts, no wedging is predicted, until two-point contact the fingers slide
/// less than 0.05 mm (their contacts move more: the tips roll), and wherever the peg meets the opposite wall (measured
/// or predicted) it does at the depth `two_point_contact` predicts from the full model's
/// compliance, within 10% below the wall's edge (README: 0.01–6.1%), after the one-point
/// contact it predicts (the tip on a wall without lateral error, a wall's edge on the peg's
/// side with it). The tip-centred grasp, which does not turn the peg, meets it in every trial.
/// No jam is predicted and none happens; the two-point phase's force against the insertion
/// at the end is within 50% where the fingers did not slide.
#[test]
fn peg_two_point() {
    let report = check("peg_two_point");
    let (mut compared, mut forces) = (0, 0);
    for g in &report.grasps {
        let ins = g.insertion.as_ref().expect("the insertion protocol ran");
        assert_eq!(ins.trials.len(), 4, "{}", g.label);
        let edge = ins.chamfer_width_m; // 45°: the chamfer is as deep as it is wide
        for t in &ins.trials {
            assert_eq!(t.outcome, "inserted", "{}: {t:#?}", g.label);
            let tp = t.two_point.as_ref().expect("a two-point prediction");
            let until = tp.measured_depth_m.unwrap_or(f64::INFINITY);
            let sliding = t
                .samples
                .iter()
                .filter(|s| s.depth_m <= until)
                .map(|s| s.sliding_m)
                .fold(0.0, f64::max);
            assert!(sliding < 5e-5, "{}: slid {sliding} m", g.label);
            assert!(!tp.wedging_predicted, "{tp:#?}");
            // No jam predicted, none happened; where the fingers did not slide, the two-point
            // phase's force against the insertion at the end within 50% (README: +9% to +44%,
            // measured / predicted − 1; the compliance is the small-motion one, and the tips
            // roll 0.1–0.5 mm).
            assert_eq!(tp.predicted_jam_depth_m, None, "{tp:#?}");
            let slid = t.samples.iter().map(|s| s.sliding_m).fold(0.0, f64::max);
            if let (Some(m), Some(p)) = (
                tp.measured_insertion_force_n,
                tp.predicted_insertion_force_n,
            ) && slid < 5e-5
                && m > 0.05
            {
                assert!((m / p - 1.0).abs() < 0.5, "{}: {m} N vs {p} N", g.label);
                forces += 1;
            }
            assert_eq!(
                tp.predicted_depth_m.is_some(),
                tp.measured_depth_m.is_some(),
                "{}: {tp:#?}",
                g.label
            );
            if g.label == "tip" {
                assert!(tp.measured_depth_m.is_some(), "{t:#?}");
            }
            let Some(e) = tp.rel_err else { continue };
            let d = tp.measured_depth_m.unwrap();
            assert!(d > edge && d < ins.target_depth_m, "{}: {d}", g.label);
            assert!(e.abs() < 0.1, "{}: {tp:#?}", g.label);
            let pinned = if t.lateral_error_m == 0.0 {
                "tip"
            } else {
                "edge"
            };
            assert_eq!(tp.predicted_pinned.as_deref(), Some(pinned), "{tp:#?}");
            compared += 1;
        }
    }
    assert!(compared >= 8, "{compared} trials compared");
    assert!(forces >= 5, "{forces} forces compared");
}

/// Issue 17 (thesis Fig. 3.7): the `pegs` grasp with three compliance centres, pushed into a
/// chamfered square hole (0.5 mm clearance per side). Every trial ends with an outcome and a
/// force profile; with no error the peg enters without touching the hole (no force); the
/// tip-centred grasp inserts from a lateral error inside the chamfer with a small angular
/// error; a jam stops where the chamfer meets the wall or before, against one or two faces.
#[test]
fn peg_insertion() {
    let report = check("peg_insertion");
    for g in &report.grasps {
        let ins = g.insertion.as_ref().expect("the insertion protocol ran");
        assert_eq!(ins.trials.len(), 6, "{}", g.label);
        for t in &ins.trials {
            assert!(
                !t.samples.is_empty() && t.time_s > 0.0,
                "{}: {t:#?}",
                g.label
            );
            assert!(
                ["inserted", "jammed", "slipped", "stuck"].contains(&t.outcome.as_str()),
                "{}",
                t.outcome
            );
            if t.lateral_error_m == 0.0 {
                assert_eq!(t.outcome, "inserted", "{}: {t:#?}", g.label);
                assert!(
                    t.peak_force_n == 0.0,
                    "{}: touched the hole: {}",
                    g.label,
                    t.peak_force_n
                );
            }
            if t.outcome == "jammed" {
                let last = t.samples.last().unwrap();
                assert!(last.insertion_force_n > ins.max_force_n && last.faces_touched >= 1);
                assert!(
                    t.depth_m <= ins.chamfer_width_m + 1e-3,
                    "{}: jammed at {} m",
                    g.label,
                    t.depth_m
                );
            }
        }
    }
    let tip = report.grasps.iter().find(|g| g.label == "tip").unwrap();
    let t = tip
        .insertion
        .as_ref()
        .unwrap()
        .trials
        .iter()
        .find(|t| t.lateral_error_m == 0.002 && t.angular_error_rad > 0.0)
        .unwrap();
    assert_eq!(t.outcome, "inserted", "{t:#?}");
    assert!(t.peak_force_n > 0.0 && t.depth_m >= 0.01);
    // The profile: the depth grows as the hole rises.
    let depths: Vec<f64> = t.samples.iter().map(|s| s.depth_m).collect();
    assert!(depths.windows(2).all(|w| w[1] >= w[0] - 1e-4), "{depths:?}");
    // Whitney's chamfer crossing: within the clearance no contact is predicted; from 2 mm the
    // tip-centred grasp (its fingers holding) meets the prediction within 25% (README: +3%).
    let trials = &tip.insertion.as_ref().unwrap().trials;
    let straight = |e: f64| {
        trials
            .iter()
            .find(|t| t.lateral_error_m == e && t.angular_error_rad == 0.0)
            .and_then(|t| t.chamfer.clone())
            .unwrap()
    };
    assert!(straight(0.0).contact_depth_m.is_none());
    let c = straight(0.002);
    assert!((c.contact_depth_m.unwrap() - 0.0025).abs() < 1e-9, "{c:#?}");
    assert!(
        c.rel_err.unwrap().abs() < 0.25 && c.slip_m.unwrap() < 2.5e-4,
        "{c:#?}"
    );
    assert!(
        trials
            .iter()
            .all(|t| (t.angular_error_rad == 0.0) == t.chamfer.is_some())
    );
}

/// Issue 16 item 4: a soft-finger grasp chosen by the search (Thm 2.4 pairs) on a mesh runs end to
/// end in the simulator: found, executed, measured within tolerance (`check`), every contact
/// a soft one.
#[test]
fn pebble_soft() {
    let report = check("pebble_soft");
    assert_eq!(report.searches[0].verdict, "found");
    let g = &report.grasps[0];
    assert!(
        g.contacts.iter().all(|c| c.model == "soft"),
        "{:?}",
        g.contacts
    );
    assert!(lowest(&report, &g.label) > 0.0);
}

/// Issue 16 items 3 and 4 (thesis Fig. 3.10, grasp G2): two soft fingers on the cube's ±x faces,
/// simulated with the soft pad (`sim::torsion`). The angular springs along P1P2 give the grasp
/// the stiffness about x that two hard fingers lack (`cube_two_fingers`): every eigenvalue is
/// positive, the lowest, about x, is Nguyen's 2·k_t/L² to within the hand's 1.5% and the full
/// model's to `check`'s tolerance, and released about x the cube comes back.
#[test]
fn cube_soft_fingers() {
    let report = check("cube_soft_fingers");
    let g = &report.grasps[0];
    assert_eq!(g.force_closure.verdict, "force_closure");
    let m = &g.measured.as_ref().unwrap().eigenvalues;
    assert!(m[0] > 0.0, "{m:?}");
    let k = &g.measured.as_ref().unwrap().K;
    // About x: the two pads, 2 × 0.05 N·m/rad (within the hand's rolling: 1.5%).
    assert!(
        (k[3][3] / 0.1 - 1.0).abs() < 0.03,
        "K_rx,rx = {} N·m/rad",
        k[3][3]
    );
    for axis in [3, 4, 5] {
        let a = release(&report, "soft-parallel", axis);
        assert!(a.returned && a.neutral_residual.is_none(), "{a:#?}");
    }
}

/// Issue 16 item 7 (thesis §3.4.2: high stiffness needs a fast servo): at 50 Hz the grasp's
/// sampled loop loses stability at a factor on the joint stiffness that `harness::sampled`
/// predicts (the settled grasp, tendons' elasticity, zero-order hold): measured by trials from
/// fresh grasps, within `pass.servo_limit_rel_tol` (10%, judged by `check`).
#[test]
fn cube_servo() {
    let report = check("cube_servo");
    let g = &report.grasps[0];
    let sv = g.servo_limit.as_ref().expect("servo-limit report");
    let (p, m) = (sv.predicted_limit.unwrap(), sv.measured_limit.unwrap());
    assert!((1.5..10.0).contains(&p), "predicted ×{p}");
    let [lo, hi] = sv.bracket.unwrap();
    assert!(lo < m && m < hi && hi / lo < 1.1, "{sv:#?}");
    // The trials bracket it: stable below, unstable above.
    assert!(
        sv.trials.iter().all(|t| t.stable == (t.factor <= lo)),
        "{sv:#?}"
    );
    // The nominal grasp is stable at 50 Hz, with the margin the plan predicts.
    let servo = g.predicted.servo.as_ref().unwrap();
    assert!(servo.stable && servo.continuous_stable && servo.spectral_radius < 1.0);
    assert!(servo.stiffness_limit.unwrap() > 1.0);
}

/// The largest-return search stops at the largest release a scenario may ask for (half the
/// object's size in translation) and says so, instead of reporting the doubled amplitude as
/// the limit.
#[test]
fn the_largest_return_search_stops_at_the_release_bound() {
    // The ring's outside-in grasp comes back from 48 mm along x (frictionless fingers slide,
    // the fingers' dampers settle it); 96 mm is beyond 0.5 sizes (72 mm).
    let src = r#"(
        name: "ring_bound",
        object: (shape: TriangularRing(outer_edge: 0.12, inner_edge: 0.075, height: 0.04),
                 pose: (position: (0.0, 0.0, 0.09), rpy_deg: (0.0, 0.0, -60.0)), mass: 0.1, planar: true),
        contact: (model: Frictionless),
        hand: (urdf: "assets/hand/graspbench_hand.urdf", tendons: "assets/hand/graspbench_hand_strong.tendons.ron"),
        sim: (finger_links_collide: false),
        grasps: [(label: "outside-in", points: [(face: "outer2"), (face: "outer0"), (face: "outer1")],
                  internal_force: 3.0, springs: PerContact(k_normal: 1000.0))],
        protocols: (
            stiffness: None,
            stability: Some((translation: 48e-3, rotation: 0.02, observe_s: 0.3, axes: [0], doublings: 2)),
        ),
    )"#;
    let scn =
        Scenario::from_str(src, &root().join("ring_bound.ron")).unwrap_or_else(|e| panic!("{e}"));
    let report = run_scenario(&scn, &QUICK, &mut ()).unwrap_or_else(|e| panic!("{e}"));
    let st = report.grasps[0].stability.as_ref().unwrap();
    assert!(st.axes[0].returned, "{:#?}", st.axes[0]);
    let l = &st.limits[0];
    assert!(l.trials.is_empty() && l.first_failed.is_none(), "{l:#?}");
    assert_eq!(l.largest_returned, Some(48e-3));
    let why = l.stopped_by.as_deref().unwrap_or_default();
    assert!(why.contains("beyond the largest release"), "{why}");
}

/// Issue 16: `cube` at μ = 0.3 did not return on axis 3 (residual 80%) while its fingers did
/// not slide. The release along x before it had slid the fingers by 4.5 µm (past the slip
/// onset) and left the cube 13 µm off; the rotation was released from that changed grasp and
/// stuck at 78%. A release that slips sticking fingers past the onset now hands the next
/// protocol a fresh grasp, and every axis returns, as the model (K ≻ 0) says.
#[test]
fn cube_at_low_friction_returns_on_every_axis() {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let report = run_cube_variant(&src.replace("mu: 0.8", "mu: 0.3"));
    assert!(report.failures.is_empty(), "{:#?}", report.failures);
    let st = report.grasps[0].stability.as_ref().expect("stability");
    assert_eq!(st.axes.len(), 6);
    for a in &st.axes {
        assert!(
            a.returned,
            "axis {}: residual {:.2}% of the amplitude",
            a.axis,
            100.0 * a.residual / a.amplitude
        );
    }
}

#[test]
fn hexprism() {
    check("hexprism");
}

#[test]
fn pegs() {
    check("pegs");
}

#[test]
fn tetrahedron() {
    check("tetrahedron");
}

#[test]
fn bad_scenarios_are_errors_with_file_line_and_field() {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let bad = src.replace("mu: 0.8", "mu: -0.8");
    let e = Scenario::from_str(&bad, Path::new("cube.ron")).expect_err("μ < 0 must be rejected");
    let msg = e.to_string();
    assert!(
        msg.contains("cube.ron:") && msg.contains("contact.mu"),
        "{msg}"
    );
    let bad = src.replace("Cube(side: 0.04)", "Cube(side: 0.04, sid: 1.0)");
    let msg = Scenario::from_str(&bad, Path::new("cube.ron"))
        .expect_err("unknown field")
        .to_string();
    assert!(msg.contains("sid"), "{msg}");
    // A moment without an axis, and a search too long.
    let hex = std::fs::read_to_string(root().join("scenarios/hexprism.ron")).expect("hexprism.ron");
    let bad = hex.replace("moment_axis_O: Some((0.0, 0.0, 1.0)), ", "");
    let msg = Scenario::from_str(&bad, Path::new("hexprism.ron"))
        .expect_err("a moment needs an axis")
        .to_string();
    assert!(
        msg.contains("hexprism.ron:") && msg.contains("protocols.disturbance.moment_axis_O"),
        "{msg}"
    );
    let bad = src.replace("doublings: 4", "doublings: 40");
    let msg = Scenario::from_str(&bad, Path::new("cube.ron"))
        .expect_err("too many doublings")
        .to_string();
    assert!(
        msg.contains("protocols.stability.doublings") && msg.contains("40"),
        "{msg}"
    );
    // Soft fingers need a torsional spring; other models must not have one.
    let soft = hex.replace(
        "contact: (model: HardFinger, mu: 0.7),",
        "contact: (model: SoftFinger, mu: 0.7, mu_t: 0.005),",
    );
    assert_ne!(soft, hex, "hexprism.ron changed: update this test");
    let msg = Scenario::from_str(&soft, Path::new("hexprism.ron"))
        .expect_err("soft fingers without k_torsion")
        .to_string();
    assert!(
        msg.contains("grasps[0].springs") && msg.contains("k_torsion"),
        "{msg}"
    );
    let with = soft.replace(
        "k_tangent: 600.0)",
        "k_tangent: 600.0, k_torsion: Some(0.01))",
    );
    let scn =
        Scenario::from_str(&with, Path::new("hexprism.ron")).unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: true,
        no_sim: true,
        seed: 0,
        region_samples: 0,
    };
    let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.grasps[0].force_closure.verdict, "force_closure");
    assert!(!report.grasps[0].springs.is_empty());
    let hard_torsion = hex.replace(
        "k_tangent: 600.0)",
        "k_tangent: 600.0, k_torsion: Some(0.01))",
    );
    let msg = Scenario::from_str(&hard_torsion, Path::new("hexprism.ron"))
        .expect_err("k_torsion on hard fingers")
        .to_string();
    assert!(msg.contains("k_torsion"), "{msg}");
}

#[test]
fn a_run_that_fails_midway_reports_the_step_and_the_reason() {
    let scn = Scenario::load(&root().join("tests/fixtures/weak_tendons.ron"))
        .unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: true,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let report =
        run_scenario(&scn, &opts, &mut ()).expect("an execution failure is a report, not an error");
    assert!(!report.pass);
    let f = report.failures.join("; ");
    assert!(
        f.contains("execution failed at step") && f.contains("tendons saturated"),
        "{f}"
    );
}

/// The slip onset counts only motion at the cone's edge, so the contact solver's creep of a
/// sticking finger under faster loading does not fake an onset (at 20 N/s the cube's sticking
/// ±x fingers creep 4.8 µm before they slip; counting it put the "onset" at 0.24 N), and a
/// ramp too fast to be quasi-static fails with the reason.
#[test]
fn slip_onset_ignores_creep_and_a_fast_ramp_is_named() {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let at = |rate: &str| {
        let s = src.replace("rate_n_per_s: 5.0", &format!("rate_n_per_s: {rate}"));
        assert_ne!(s, src, "cube.ron changed: update this test");
        run_cube_variant(&s)
    };
    let r = at("20.0");
    let sl = &r.slip[0];
    let (m, p) = (
        sl.measured_onset_n.expect("slips"),
        sl.predicted_onset_n.expect("Ch. 4"),
    );
    assert!((m - p).abs() < 0.05 * p, "onset {m} N vs {p} N");
    let creep = sl.creep_m.iter().fold(0.0f64, |a, b| a.max(*b));
    assert!(
        creep > 1e-6,
        "the sticking fingers do creep at 20 N/s: {creep}"
    );
    assert!(r.failures.is_empty(), "{:#?}", r.failures);
    let r = at("100.0");
    let f = r.failures.join("; ");
    assert!(
        f.contains("slip onset measured") && f.contains("not quasi-static"),
        "{f}"
    );
}

/// A finger order that would put a finger link inside the object is rejected at planning time,
/// naming the field and the link, and a clear order of the same faces is suggested; that order
/// then runs and passes.
#[test]
fn a_finger_link_inside_the_object_is_a_planning_error_with_a_better_order() {
    let src = r#"(
    name: "triprism",
    description: "Triangular prism, three hard fingers on its sides.",
    object: (shape: TriangularPrism(edge: 0.05, height: 0.04), pose: (position: (0.0, 0.0, 0.09)), mass: 0.05),
    contact: (model: HardFinger, mu: 1.0),
    grasps: [(label: "g", points: [(face: "side0"), (face: "side1"), (face: "side2")], internal_force: 3.0, springs: PerContact(k_normal: 1200.0, k_tangent: 1200.0))],
)"#;
    let scn = Scenario::from_str(src, Path::new("triprism.ron")).unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: true,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let e = run_scenario(&scn, &opts, &mut ()).expect_err("a link inside the object");
    let msg = e.to_string();
    assert!(
        msg.contains("grasps[0].points[")
            && msg.contains("inside the object")
            && msg.contains("are clear"),
        "{msg}"
    );
    // The suggested order: the faces in backquotes after "finger order [".
    let tail = &msg[msg.find("finger order [").expect("an order is suggested")..];
    let faces: Vec<&str> = tail.split('`').skip(1).step_by(2).take(3).collect();
    assert_eq!(faces.len(), 3, "{msg}");
    let fixed = src.replace(
        r#"points: [(face: "side0"), (face: "side1"), (face: "side2")]"#,
        &format!(
            r#"points: [(face: "{}"), (face: "{}"), (face: "{}")]"#,
            faces[0], faces[1], faces[2]
        ),
    );
    let scn =
        Scenario::from_str(&fixed, Path::new("triprism.ron")).unwrap_or_else(|e| panic!("{e}"));
    let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.pass, "{:#?}", report.failures);
}

/// Infeasible is an answer: a box whose two friction fingers cannot carry its weight with the
/// requested squeeze fails with a Farkas certificate in the report, not an input error.
#[test]
fn an_infeasible_grasp_is_a_failed_report_with_a_certificate() {
    let src = r#"(
    name: "box",
    description: "A 5×3×4 cm box, three hard fingers; too little squeeze for its weight.",
    object: (shape: Box(size: (0.05, 0.03, 0.04)), pose: (position: (0.0, 0.0, 0.09), rpy_deg: (0.0, 0.0, 10.0)), mass: 0.12),
    contact: (model: HardFinger, mu: 0.6),
    grasps: [(label: "g", points: [(face: "+x"), (face: "+y"), (face: "-x")], internal_force: 2.0, springs: PerContact(k_normal: 700.0, k_tangent: 500.0))],
    sim: (gravity: (0.0, 0.0, -9.81)),
)"#;
    let scn = Scenario::from_str(src, Path::new("box.ron")).unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: true,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let report = run_scenario(&scn, &opts, &mut ()).expect("infeasible is a report");
    assert!(!report.pass);
    let f = report.failures.join("; ");
    assert!(
        f.contains("infeasible") && f.contains("Farkas certificate"),
        "{f}"
    );
    // With twice the squeeze the same grasp is feasible and passes.
    let more = src.replace("internal_force: 2.0", "internal_force: 4.0");
    let scn = Scenario::from_str(&more, Path::new("box.ron")).unwrap_or_else(|e| panic!("{e}"));
    let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.pass, "{:#?}", report.failures);
}

/// A mesh object (OBJ and STL, in millimetres) behaves exactly as the primitive it describes:
/// the 40 mm cube files give the `cube` scenario's eigenvalues; bad mesh input names the field.
#[test]
fn mesh_objects_match_the_primitive_and_bad_meshes_are_errors() {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let opts = RunOptions {
        quick: true,
        no_sim: false,
        seed: 0,
        region_samples: 0,
    };
    let here = root().join("scenarios/cube_mesh.ron");
    let primitive = run_scenario(
        &Scenario::from_str(&src, &root().join("scenarios/cube.ron")).expect("cube"),
        &opts,
        &mut (),
    )
    .expect("runs");
    for file in ["cube40mm.obj", "cube40mm.stl"] {
        let mesh = src.replace(
            "shape: Cube(side: 0.04),",
            &format!(r#"shape: Mesh(path: "../tests/fixtures/meshes/{file}", scale: 0.001),"#),
        );
        assert_ne!(mesh, src, "cube.ron changed: update this test");
        let scn = Scenario::from_str(&mesh, &here).unwrap_or_else(|e| panic!("{file}: {e}"));
        let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(report.pass, "{file}: {:#?}", report.failures);
        let (a, b) = (
            &report.grasps[0]
                .measured
                .as_ref()
                .expect("measured")
                .eigenvalues,
            &primitive.grasps[0]
                .measured
                .as_ref()
                .expect("measured")
                .eigenvalues,
        );
        for (x, y) in eigen_errors(a, b).iter().zip(a) {
            assert!(
                *x < 1e-6,
                "{file}: eigenvalue {y} differs from the primitive's by {x:e}"
            );
        }
    }
    for (bad, field) in [
        (
            r#"shape: Mesh(path: "../tests/fixtures/meshes/none.obj"),"#,
            "object.shape.path",
        ),
        (r#"shape: Mesh(path: "../README.md"),"#, "object.shape.path"),
        (
            r#"shape: Mesh(path: "../tests/fixtures/meshes/cube40mm.obj", scale: -1.0),"#,
            "object.shape.scale",
        ),
    ] {
        let text = src.replace("shape: Cube(side: 0.04),", bad);
        let msg = Scenario::from_str(&text, &here)
            .expect_err("bad mesh input")
            .to_string();
        assert!(
            msg.contains(field) && msg.contains("cube_mesh.ron:"),
            "{msg}"
        );
    }
}

/// `protocols.stiffness: None` skips the measurement (nothing measured, nothing compared), and
/// a released grasp whose K̃ has a negative eigenvalue is a failure (it would not stay), which
/// holding the object in its fixture turns into a measurement.
#[test]
fn no_stiffness_protocol_measures_nothing_and_unstable_released_grasps_fail() {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let none = src
        .replace(
            "stiffness: Some((translation: [2e-5], rotation: [4e-4], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05)),",
            "stiffness: None,",
        )
        .replace(
            "stability: Some((translation: 2e-4, rotation: 4e-3, observe_s: 0.3, doublings: 4)),",
            "stability: None,",
        )
        .replace("slip: Some((direction_O: (0.0, 0.0, 1.0), rate_n_per_s: 5.0, max_force: 3.0)),", "slip: None,");
    assert!(
        none.contains("stiffness: None")
            && none.contains("stability: None")
            && none.contains("slip: None"),
        "{none}"
    );
    let r = run_cube_variant(&none);
    assert!(
        r.measured.is_none() && r.comparison.is_none(),
        "{:#?}",
        r.measured
    );
    assert!(r.failures.is_empty(), "{:#?}", r.failures);
    // Tangential springs of 1 N/m: Kp of the 3 N squeeze wins, λ0 < 0.
    let soft = none.replace("k_tangent: 1000.0", "k_tangent: 1.0");
    let r = run_cube_variant(&soft);
    assert!(
        r.failures.iter().any(|f| f.contains("unstable")) && r.predicted.eigenvalues[0] < 0.0,
        "{:#?} {:?}",
        r.failures,
        r.predicted.eigenvalues
    );
    let held = soft.replace("mass: 0.1,", "mass: 0.1, hold_in_fixture: true,");
    let r = run_cube_variant(&held);
    assert!(r.failures.is_empty(), "{:#?}", r.failures);
}

/// A grasp point no finger can reach is an input error naming the point (the CLI adds the
/// file, line and column), not a hand error.
#[test]
fn an_unreachable_point_is_an_input_error_naming_the_point() {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let far = src.replace("position: (0.0, 0.0, 0.09)", "position: (0.0, 0.0, 0.3)");
    assert_ne!(far, src, "cube.ron changed: update this test");
    let scn = Scenario::from_str(&far, Path::new("cube.ron")).unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: true,
        no_sim: true,
        seed: 0,
        region_samples: 0,
    };
    match run_scenario(&scn, &opts, &mut ()) {
        Err(graspbench::harness::RunError::Input { field, message }) => {
            assert!(field.starts_with("grasps[0].points["), "{field}: {message}");
            assert!(message.contains("cannot touch"), "{message}");
        }
        other => panic!("expected an input error, got {other:?}"),
    }
}

/// Pulled away from the +y finger, the cube's first Ch. 4 event is that finger losing contact
/// (1.500 N), not a slip; the harness measures the loss (the other fingers slip later, at
/// about 2.0 N, once they carry the load alone) and compares like with like.
#[test]
fn a_predicted_contact_loss_is_compared_with_the_measured_one() {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let pull = src.replace(
        "direction_O: (0.0, 0.0, 1.0)",
        "direction_O: (0.0, -1.0, 0.0)",
    );
    assert_ne!(pull, src, "cube.ron changed: update this test");
    let r = run_cube_variant(&pull);
    let sl = &r.slip[0];
    assert_eq!(
        sl.predicted_event,
        Some(graspbench::slip::EventKind::LossOfContact)
    );
    assert_eq!(sl.predicted_finger, Some(1));
    assert_eq!(sl.measured_contact_loss_finger, Some(1));
    let (p, m) = (
        sl.predicted_onset_n.expect("predicted"),
        sl.measured_contact_loss_n.expect("measured"),
    );
    assert!((m - p).abs() < 0.05 * p, "contact loss {m} N vs {p} N");
    // The full model (the criterion) predicts the same event.
    assert_eq!(
        sl.full_model_event,
        Some(graspbench::slip::EventKind::LossOfContact)
    );
    let f = sl.full_model_onset_n.expect("full model");
    assert!(
        (m - f).abs() < 0.02 * f,
        "contact loss {m} N vs full model {f} N"
    );
    assert!(
        sl.measured_onset_n.is_some_and(|s| s > m),
        "{:?}",
        sl.measured_onset_n
    );
    assert!(r.failures.is_empty(), "{:#?}", r.failures);
}

/// Off-centre contacts tilt the cube a lot under the slip ramp (0.07 rad/N): Nguyen's springs
/// (Ch. 4, first order) put the first slip at 1.20 N, the hand as built (the full model, to
/// all orders) at 1.45 N, and the simulation slips at 1.47 N. The criterion is the full
/// model; Ch. 4 is reported beside it.
#[test]
fn the_slip_criterion_is_the_full_model_and_ch4_is_reported() {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let off = src.replace(
        r#"points: [(face: "+x"), (face: "+y"), (face: "-x")],"#,
        r#"points: [(face: "+x", at_O: Some((0.02, 0.005, 0.01))), (face: "+y", at_O: Some((0.0, 0.02, 0.01))), (face: "-x", at_O: Some((-0.02, 0.005, 0.01)))],"#,
    );
    assert_ne!(off, src, "cube.ron changed: update this test");
    let r = run_cube_variant(&off);
    let sl = &r.slip[0];
    let m = sl.measured_onset_n.expect("slips");
    let f = sl.full_model_onset_n.expect("full model");
    let c = sl.predicted_onset_n.expect("Ch. 4");
    assert!(
        (m - f).abs() < 0.05 * f,
        "measured {m} N vs full model {f} N"
    );
    assert!(
        (m - c).abs() > 0.1 * c,
        "Ch. 4 {c} N is this close to {m} N: update the test"
    );
    assert!(
        !r.failures.iter().any(|x| x.contains("slip onset")),
        "{:#?}",
        r.failures
    );
}
