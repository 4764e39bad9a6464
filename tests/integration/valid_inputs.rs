//! Validation ⇒ a safe run (issue #13): scenarios generated across the documented ranges of
//! their numeric fields, the ends of every range included, either fail validation with a
//! located message or run — synthesis always, a quick simulation for a sample — without a
//! panic and with no non-finite number in the report. The watchdog bounds each run's steps.
//!
//! The scenarios are `scenarios/cube.ron` with its numbers replaced. Synthesis-only cases
//! span every range, `sim.dt` down to its smallest value (`scenario::DT_RANGE_S`); the
//! simulated sample keeps `dt` at the top of its range (1e-3 s) so that a case runs in about a
//! second, and spans the other fields, ends included.

use graspbench::harness::{RunOptions, run_scenario};
use graspbench::report::Report;
use graspbench::scenario::{self, Scenario};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn cube_text() -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/cube.ron");
    std::fs::read_to_string(path).expect("scenarios/cube.ron")
}

/// A value in `[lo, hi]` (`lo > 0`): either end, or log-uniform inside.
fn log_range(lo: f64, hi: f64) -> BoxedStrategy<f64> {
    prop_oneof![
        Just(lo),
        Just(hi),
        (lo.ln()..hi.ln())
            .prop_map(f64::exp)
            .prop_map(move |x| x.clamp(lo, hi)),
    ]
    .boxed()
}

/// A value in `[0, hi]`: either end, or uniform inside.
fn zero_range(hi: f64) -> BoxedStrategy<f64> {
    prop_oneof![Just(0.0), Just(hi), 0.0..hi].boxed()
}

/// The cube's own value (where it is in range) half of the time, else `range`: each case then
/// moves a few fields to their extremes and keeps the others nominal, so that many runs get
/// past the grasp and into the protocols.
fn or_nominal(nominal: f64, range: BoxedStrategy<f64>) -> BoxedStrategy<f64> {
    prop_oneof![Just(nominal), range].boxed()
}

/// The numbers a generated scenario changes.
#[derive(Debug, Clone)]
struct Knobs {
    mu: f64,
    k_normal: f64,
    k_tangent: f64,
    internal_force: f64,
    mass: f64,
    stiffness_scale: f64,
    damping_ratio: f64,
    servo_rate_hz: f64,
    dt: f64,
    /// `contact_hz` as a fraction of its largest value `min(MAX, MAX_CONTACT_HZ_DT / dt)` on a
    /// log scale from `MIN_CONTACT_HZ`: 0 and 1 are the ends.
    contact_hz_t: f64,
}

/// A spring stiffness whose value and scaled value `k·scale` are both in the springs' range
/// (validation checks both), ends included.
fn spring(scale: f64) -> BoxedStrategy<f64> {
    let (lo, hi) = (
        scenario::MIN_STIFFNESS_N_PER_M,
        scenario::MAX_STIFFNESS_N_PER_M,
    );
    // 1e-12 inside, so that rounding in `k·scale` cannot leave the range.
    let (a, b) = (lo.max(lo / scale), hi.min(hi / scale));
    or_nominal(1000.0, log_range(a * (1.0 + 1e-12), b * (1.0 - 1e-12)))
}

fn knobs(dt: BoxedStrategy<f64>) -> impl Strategy<Value = Knobs> {
    let scale = scenario::STIFFNESS_SCALE_RANGE;
    or_nominal(1.0, log_range(scale.0, scale.1)).prop_flat_map(move |s| knobs_scaled(s, dt.clone()))
}

fn knobs_scaled(stiffness_scale: f64, dt: BoxedStrategy<f64>) -> impl Strategy<Value = Knobs> {
    (
        (
            or_nominal(0.8, zero_range(scenario::MAX_MU)),
            spring(stiffness_scale),
            spring(stiffness_scale),
            or_nominal(3.0, log_range(scenario::MIN_FORCE_N, scenario::MAX_FORCE_N)),
            or_nominal(
                0.1,
                log_range(scenario::MASS_RANGE_KG.0, scenario::MASS_RANGE_KG.1),
            ),
        ),
        (
            Just(stiffness_scale),
            or_nominal(1.0, zero_range(scenario::MAX_DAMPING_RATIO)),
            or_nominal(1000.0, log_range(50.0, 1000.0)),
            dt,
            prop_oneof![Just(0.0), Just(1.0), 0.0..1.0f64],
        ),
    )
        .prop_map(
            |(
                (mu, k_normal, k_tangent, internal_force, mass),
                (stiffness_scale, damping_ratio, servo_rate_hz, dt, contact_hz_t),
            )| Knobs {
                mu,
                k_normal,
                k_tangent,
                internal_force,
                mass,
                stiffness_scale,
                damping_ratio,
                servo_rate_hz: servo_rate_hz.min(1.0 / dt),
                dt,
                contact_hz_t,
            },
        )
}

/// The cube scenario with the knobs' numbers (RON floats written with `{:?}`, which round-trip).
fn scenario_text(k: &Knobs) -> String {
    let hz_max = (scenario::MAX_CONTACT_HZ_DT / k.dt).min(1e6);
    let lo = scenario::MIN_CONTACT_HZ;
    let contact_hz = (lo.ln() + k.contact_hz_t * (hz_max.ln() - lo.ln()))
        .exp()
        .clamp(lo, hz_max);
    let text = cube_text();
    let replace = |s: String, from: &str, to: String| {
        assert!(s.contains(from), "cube.ron has no `{from}`");
        s.replace(from, &to)
    };
    let text = replace(text, "mu: 0.8", format!("mu: {:?}", k.mu));
    let text = replace(
        text,
        "k_normal: 1000.0, k_tangent: 1000.0",
        format!("k_normal: {:?}, k_tangent: {:?}", k.k_normal, k.k_tangent),
    );
    let text = replace(
        text,
        "internal_force: 3.0",
        format!("internal_force: {:?}", k.internal_force),
    );
    let text = replace(text, "mass: 0.1", format!("mass: {:?}", k.mass));
    replace(
        text,
        "    contact: (model",
        format!(
            "    control: (servo_rate_hz: {:?}, stiffness_scale: {:?}, damping_ratio: {:?}),\n    sim: (dt: {:?}, contact_hz: {:?}),\n    contact: (model",
            k.servo_rate_hz, k.stiffness_scale, k.damping_ratio, k.dt, contact_hz
        ),
    )
}

/// Every number of the report is finite (RON writes non-finite floats as `NaN`, `inf`).
fn assert_finite(report: &Report, text: &str) {
    let ron = ron::to_string(report).expect("a report serializes");
    for bad in ["NaN", "inf,", "inf)", "inf]", "-inf"] {
        assert!(
            !ron.contains(bad),
            "the report has a non-finite number ({bad}) for\n{text}"
        );
    }
}

/// What became of one generated scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// Validation rejected it (with a located message).
    Rejected,
    /// The run returned an error (an unreachable point, say).
    RunError,
    /// The run returned a report, with this many physics steps.
    Report { steps: u64 },
}

/// Validation either rejects the text with a located message or accepts it; an accepted
/// scenario runs (`Err` is an answer too) without a panic, and its report is finite.
fn check(text: &str, no_sim: bool) -> Outcome {
    let path = Path::new("generated.ron");
    let scn = match Scenario::from_str(text, path) {
        Ok(s) => s,
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("generated.ron:"), "unlocated: {msg}");
            if std::env::var_os("VALID_INPUTS_VERBOSE").is_some() {
                eprintln!("rejected: {msg}");
            }
            return Outcome::Rejected;
        }
    };
    let opts = RunOptions {
        quick: true,
        no_sim,
        seed: 0,
        region_samples: 0,
    };
    match run_scenario(&scn, &opts, &mut ()) {
        Ok(report) => {
            assert_finite(&report, text);
            if std::env::var_os("VALID_INPUTS_VERBOSE").is_some() {
                eprintln!("report: {:?}", report.failures);
            }
            Outcome::Report {
                steps: report.timing.steps,
            }
        }
        Err(_) => Outcome::RunError,
    }
}

/// Runs `cases` generated scenarios through [`check`] and returns their outcomes.
fn run_cases(cases: u32, dt: BoxedStrategy<f64>, no_sim: bool) -> Vec<Outcome> {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    let outcomes = std::cell::RefCell::new(Vec::new());
    runner
        .run(&knobs(dt), |k| {
            outcomes
                .borrow_mut()
                .push(check(&scenario_text(&k), no_sim));
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
    outcomes.into_inner()
}

#[test]
fn accepted_scenarios_synthesize_safely() {
    let dt = log_range(scenario::DT_RANGE_S.0, scenario::DT_RANGE_S.1);
    let out = run_cases(64, dt, true);
    let reports = out
        .iter()
        .filter(|o| matches!(o, Outcome::Report { .. }))
        .count();
    eprintln!("synthesis: {out:?}");
    assert!(
        reports >= 8,
        "only {reports} of 64 generated scenarios reached a report"
    );
}

#[test]
fn accepted_scenarios_simulate_safely() {
    let out = run_cases(8, Just(scenario::DT_RANGE_S.1).boxed(), false);
    let simulated = out
        .iter()
        .filter(|o| matches!(o, Outcome::Report { steps } if *steps > 0))
        .count();
    eprintln!("simulation: {out:?}");
    assert!(
        simulated >= 2,
        "only {simulated} of 8 generated scenarios were simulated"
    );
}

/// The generator reaches both verdicts: the shipped values run, and the ends are accepted.
#[test]
fn the_generator_produces_accepted_scenarios() {
    let k = Knobs {
        mu: 0.8,
        k_normal: 1000.0,
        k_tangent: 1000.0,
        internal_force: 3.0,
        mass: 0.1,
        stiffness_scale: 1.0,
        damping_ratio: 1.0,
        servo_rate_hz: 1000.0,
        dt: 1e-3,
        contact_hz_t: 0.5,
    };
    let scn = Scenario::from_str(&scenario_text(&k), Path::new("generated.ron"))
        .unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions {
        quick: true,
        no_sim: true,
        seed: 0,
        region_samples: 0,
    };
    let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.pass, "{:?}", report.failures);
    let ends = Knobs {
        mu: scenario::MAX_MU,
        damping_ratio: scenario::MAX_DAMPING_RATIO,
        contact_hz_t: 1.0,
        ..k
    };
    Scenario::from_str(&scenario_text(&ends), Path::new("generated.ron"))
        .unwrap_or_else(|e| panic!("{e}"));
}
