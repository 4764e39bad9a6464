//! What the `scenario` binary does, as a library (so tests run it without a subprocess).

use crate::harness::{self, RunError, RunOptions};
use crate::report::Report;
use crate::scenario::Scenario;
use std::fmt::Write;
use std::path::Path;

/// Errors of a CLI run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// The scenario cannot be run as written.
    #[error("{0}")]
    Input(#[source] RunError),
    /// The recorder failed.
    #[error("recording: {0}")]
    Record(#[source] crate::record::RecordError),
    /// Writing outputs failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// The message of `e` followed by each of its causes (`Error::source`, outermost first) that
/// the message does not already quote, separated by `: `. Most errors of the crate embed their
/// cause (`"simulator: {0}"`); this adds the rest, e.g. the operating system's reason behind an
/// i/o error.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let m = c.to_string();
        if !msg.contains(&m) {
            msg.push_str(": ");
            msg.push_str(&m);
        }
        cause = c.source();
    }
    msg
}

/// Runs a scenario, writes `report.json` (and `<name>.mcap` / `<name>.rrd` when `record`) into
/// `out`. The recordings are finalized on every path, failures included.
pub fn run_and_record(
    scn: &Scenario,
    opts: &RunOptions,
    out: &Path,
    record: bool,
) -> Result<Report, CliError> {
    std::fs::create_dir_all(out).map_err(|source| CliError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let mut obs = if record {
        Some(RecordingObserver::new(scn, opts, out).map_err(CliError::Record)?)
    } else {
        None
    };
    let result = match obs.as_mut() {
        Some(o) => harness::run_scenario(scn, opts, o),
        None => harness::run_scenario(scn, opts, &mut ()),
    };
    let report = match result {
        Ok(r) => r,
        Err(e) => {
            if let Some(o) = obs {
                o.finish(None).map_err(CliError::Record)?;
            }
            return Err(CliError::Input(e));
        }
    };
    if let Some(o) = obs {
        o.finish(Some(&report)).map_err(CliError::Record)?;
    }
    if scn.outputs.svg {
        write_region_figures(scn, out)?;
        write_insertion_figures(&report, out)?;
    }
    let path = out.join("report.json");
    let json = serde_json::to_string_pretty(&report).expect("report serializes");
    std::fs::write(&path, json).map_err(|source| CliError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Ok(report)
}

/// Writes `insertion_map.svg` (each trial's outcome at its errors, per grasp) and
/// `insertion_force.svg` (the force against depth) when a grasp ran the insertion protocol.
fn write_insertion_figures(report: &Report, out: &Path) -> Result<(), CliError> {
    for (name, write) in [
        (
            "insertion_map.svg",
            crate::insertion_map::write_success_map
                as fn(&Path, &str, &[crate::report::GraspReport]) -> Result<bool, String>,
        ),
        (
            "insertion_force.svg",
            crate::insertion_map::write_force_profile,
        ),
    ] {
        let path = out.join(name);
        write(&path, &report.scenario, &report.grasps).map_err(|e| CliError::Io {
            path: path.display().to_string(),
            source: std::io::Error::other(e),
        })?;
    }
    Ok(())
}

/// The terminal summary: predicted vs measured eigenvalues of K̃, errors, pass/fail, timings.
pub fn summary_table(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scenario {}  object {} (L = {:.1} mm)",
        r.scenario,
        r.object.name,
        r.object.size_m * 1e3
    );
    for g in &r.grasps {
        let _ = writeln!(
            s,
            "\ngrasp `{}`  force closure: {}",
            g.label, g.force_closure.verdict
        );
        if let Some(f) = &g.predicted.desired_fit {
            let _ = writeln!(
                s,
                "  springs fitted to the desired K (Eq. 3.37): relative residual {:.3} (unreachable {:.3}), rank {}/21, stiffest {:.0} N/m{}; {} fit used (scalar springs {:.3}, PSD fingertips {}{}), tendon ratio {}",
                f.weighted_residual,
                f.unreachable_residual,
                f.rank,
                f.max_spring_n_per_m,
                if f.stability_constrained {
                    ", refitted for stability"
                } else {
                    ""
                },
                f.fit,
                f.scalar_weighted_residual,
                f.psd_weighted_residual
                    .map_or("infeasible".into(), |v| format!("{v:.3}")),
                if f.psd_weighted_residual.is_some() && !f.psd_within_tendons {
                    ", none within the tendons"
                } else {
                    ""
                },
                f.tendon_ratio.map_or("-".into(), |v| format!("{v:.2}"))
            );
        }
        write_eigenvalues(&mut s, g);
        if let Some(st) = &g.stability {
            write_stability(&mut s, st);
        }
        for sl in &g.slip {
            write_slip(&mut s, sl);
        }
        for d in &g.disturbance {
            write_disturbance(&mut s, d);
        }
        if let Some(ins) = &g.insertion {
            write_insertion(&mut s, ins);
        }
        for f in &g.failures {
            let _ = writeln!(s, "  FAILURE: {f}");
        }
    }
    for search in &r.searches {
        write_search(&mut s, search, &r.grasps);
    }
    let _ = writeln!(
        s,
        "\ntiming: synthesis {:.3} s, simulation {:.3} s, {} steps ({:.0} steps/s)  =>  {}",
        r.timing.synthesis_s,
        r.timing.sim_s,
        r.timing.steps,
        r.timing.steps_per_s,
        if r.pass { "PASS" } else { "FAIL" }
    );
    s
}

/// The grasp search of an `Auto` grasp: the candidates tried, why each was rejected, and,
/// for each executed one, predicted against measured.
fn write_search(
    s: &mut String,
    search: &crate::report::SearchReport,
    grasps: &[crate::report::GraspReport],
) {
    let _ = writeln!(
        s,
        "\ngrasp search `{}` ({}, ranked by the smallest region radius{}): {}",
        search.grasp,
        search.model,
        if search.choose_pose {
            ", object pose chosen"
        } else {
            ""
        },
        search.counts
    );
    let _ = writeln!(
        s,
        "  {:>2}  {:<24} {:>5} {:>9} {:>7} {:>7} {:>6} {:>6}  status",
        "#", "faces", "class", "r_min mm", "margin", "ε", "joint", "f_use"
    );
    let opt = |v: Option<f64>, w: usize| {
        v.map_or_else(|| format!("{:>w$}", "-"), |x| format!("{x:>w$.3}"))
    };
    for c in &search.candidates {
        let status = match (&c.executed_as, &c.reason) {
            (Some(l), _) => format!("executed as `{l}`"),
            (None, Some(why)) => format!("rejected: {why}"),
            (None, None) => c.status.clone(),
        };
        let _ = writeln!(
            s,
            "  {:>2}  {:<24} {:>5} {:>9.2} {} {} {} {}  {}",
            c.rank,
            c.faces.join(" "),
            c.class.map_or("-".to_string(), |k| k.to_string()),
            c.min_radius * 1e3,
            opt(c.margin, 7),
            opt(c.epsilon, 7),
            opt(c.joint_margin, 6),
            opt(c.friction_use, 6),
            status
        );
    }
    if let Some(why) = &search.reason {
        let _ = writeln!(s, "  no grasp: {why}");
    }
    if !search.region_samples.is_empty() {
        let held = search.region_samples.iter().filter(|r| r.pass).count();
        let _ = writeln!(
            s,
            "  region samples (placements across the chosen regions): {held}/{} pass",
            search.region_samples.len()
        );
        for r in &search.region_samples {
            let _ = writeln!(
                s,
                "    {:<16} ρ {:<18} {:<14} returned {:<4} λmin meas {}  {}",
                r.label,
                r.rho
                    .iter()
                    .map(|x| format!("{x:.2}"))
                    .collect::<Vec<_>>()
                    .join(" "),
                r.force_closure,
                r.returned.map_or("-", |b| if b { "yes" } else { "no" }),
                opt(r.lambda_min_measured, 10),
                if r.pass { "PASS" } else { "FAIL" }
            );
        }
    }
    let executed: Vec<&crate::report::GraspReport> = search
        .candidates
        .iter()
        .filter_map(|c| c.executed_as.as_ref())
        .filter_map(|l| grasps.iter().find(|g| &g.label == l))
        .collect();
    if executed.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "  predicted vs measured: {:<16} {:>13} {:>10} {:>8} | {:>5} {:>8} {:>10}",
        "grasp", "closure", "λmin K̃", "stable", "held", "returned", "λmin meas"
    );
    for g in executed {
        let lmin = |v: &[f64]| v.first().copied();
        let stable = lmin(&g.predicted.eigenvalues).map(|l| l > 0.0);
        let returned = g
            .stability
            .as_ref()
            .map(|st| st.axes.iter().all(|a| a.returned));
        let held = g.measured.is_some() && !g.failures.iter().any(|f| f.contains("execution"));
        let _ = writeln!(
            s,
            "  {:>22} {:<16} {:>13} {} {:>8} | {:>5} {:>8} {}",
            "",
            g.label,
            g.force_closure.verdict,
            opt(lmin(&g.predicted.eigenvalues), 10),
            stable.map_or("-", |b| if b { "yes" } else { "no" }),
            if held { "yes" } else { "no" },
            returned.map_or("-", |b| if b { "yes" } else { "no" }),
            opt(g.measured.as_ref().and_then(|m| lmin(&m.eigenvalues)), 10),
        );
    }
}

/// The eigenvalue table of one grasp: the full model (or Nguyen's K without a simulation),
/// measured, and Nguyen's Ks ± Kp, with the errors and the verdict.
fn write_eigenvalues(s: &mut String, g: &crate::report::GraspReport) {
    if !g.predicted.eigenvalues.is_empty() {
        let _ = writeln!(
            s,
            "  eigenvalues of K̃ (N/m)   full model     measured    error       target    error   Nguyen Ks±Kp   error"
        );
    }
    let n = g.predicted.eigenvalues.len();
    let at = |v: Option<&Vec<f64>>, i: usize| v.and_then(|v| v.get(i)).copied();
    for i in 0..n {
        let p = g.predicted.eigenvalues[i];
        let t = at(Some(&g.predicted.thesis_eigenvalues), i).unwrap_or(f64::NAN);
        let target = at(g.predicted.target.as_ref().map(|t| &t.eigenvalues), i);
        let tgt = target.map_or("-".into(), |v| format!("{v:.3}"));
        match (&g.measured, &g.comparison) {
            (Some(m), Some(c)) => {
                let te = at(Some(&c.target_rel_err), i)
                    .map_or("-".into(), |e| format!("{:.2}%", e * 100.0));
                let _ = writeln!(
                    s,
                    "  λ{i}                    {p:>12.3} {:>12.3} {:>7.2}% {tgt:>12} {te:>8}  {t:>12.3} {:>7.2}%",
                    m.eigenvalues[i],
                    c.eigen_rel_err[i] * 100.0,
                    c.thesis_rel_err[i] * 100.0
                );
            }
            _ => {
                let _ = writeln!(
                    s,
                    "  λ{i}                    {p:>12.3}            -        - {tgt:>12}        -  {t:>12.3}"
                );
            }
        }
    }
    write_target(s, g);
    if let Some(c) = &g.comparison {
        let _ = writeln!(
            s,
            "  max error {:.3}% (tolerance {:.1}%): {}",
            c.max_rel_err * 100.0,
            c.tolerance * 100.0,
            if c.pass { "PASS" } else { "FAIL" }
        );
    }
}

/// What the user asked for against what they got: the realization, its error at the plan
/// and as measured, and where the measured K is decoupled.
fn write_target(s: &mut String, g: &crate::report::GraspReport) {
    let Some(t) = &g.predicted.target else {
        return;
    };
    let worst = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(*b)) * 100.0;
    let plan = if t.predicted_rel_err.is_empty() {
        String::new()
    } else {
        format!(
            "; at the plan {:.3}% (thesis mapping {:.3}%)",
            worst(&t.predicted_rel_err),
            worst(&t.thesis_mapping_rel_err)
        )
    };
    let _ = write!(
        s,
        "  target: {} K, realization {} ({}){plan}",
        t.kind, t.realization, t.status,
    );
    match &g.comparison {
        Some(c) => {
            let _ = writeln!(s, ", measured {:.3}%", c.max_target_rel_err * 100.0);
        }
        None => {
            let _ = writeln!(s);
        }
    }
    if let Some(m) = &g.measured
        && let Some(c) = m.compliance_center_O
    {
        let cp = m.coupling.as_ref();
        let _ = writeln!(
            s,
            "  measured compliance centre ({:.4}, {:.4}, {:.4}) m{}, coupling {}{}",
            c[0],
            c[1],
            c[2],
            m.compliance_center_error_m
                .map_or(String::new(), |e| format!(
                    ", {:.2} mm from the requested",
                    e * 1e3
                )),
            cp.and_then(|c| c.at_center)
                .map_or("-".into(), |v| format!("{v:.2e}")),
            cp.and_then(|c| c.at_requested)
                .map_or(String::new(), |v| format!(
                    " ({v:.2e} at the requested centre)"
                ))
        );
    }
}

/// The insertion trials, one line each.
fn write_insertion(s: &mut String, ins: &crate::report::InsertionReport) {
    let inserted = ins
        .trials
        .iter()
        .filter(|t| t.outcome == "inserted")
        .count();
    let _ = writeln!(
        *s,
        "  insertion into a {:.1} mm hole ({:.1} mm chamfer): {inserted}/{} inserted to {:.1} mm",
        ins.hole_side_m * 1e3,
        ins.chamfer_width_m * 1e3,
        ins.trials.len(),
        ins.target_depth_m * 1e3
    );
    for t in &ins.trials {
        let whitney = t
            .chamfer
            .as_ref()
            .and_then(|c| {
                let (p, m, d) = (
                    c.predicted_insertion_force_n?,
                    c.measured_insertion_force_n?,
                    c.at_depth_m?,
                );
                Some(format!(
                    "; chamfer at {:.2} mm: {m:.3} N, Whitney {p:.3} N",
                    d * 1e3
                ))
            })
            .unwrap_or_default();
        let mm = |d: Option<f64>| d.map_or("none".to_string(), |d| format!("{:.2} mm", d * 1e3));
        let two = t
            .two_point
            .as_ref()
            // A prediction beyond where the trial went is not compared.
            .filter(|x| {
                x.measured_depth_m.is_some() || x.predicted_depth_m.is_some_and(|d| d <= t.depth_m)
            })
            .map(|x| {
                let force = match (
                    x.at_depth_m,
                    x.measured_insertion_force_n,
                    x.predicted_insertion_force_n,
                ) {
                    (Some(d), Some(m), Some(p)) => {
                        format!(", at {:.2} mm {m:.3} N against, Whitney {p:.3} N", d * 1e3)
                    }
                    _ => String::new(),
                };
                let wedge = if x.wedging_predicted {
                    " (wedging)"
                } else {
                    ""
                };
                format!(
                    "; two-point contact at {}, Whitney {}{wedge}{force}",
                    mm(x.measured_depth_m),
                    mm(x.predicted_depth_m),
                )
            })
            .unwrap_or_default();
        let _ = writeln!(
            *s,
            "    e {:+.2} mm, θ {:+.2}°: {} in {:.2} s, peak {:.3} N along, {:.3} N across ({}){whitney}{two}",
            t.lateral_error_m * 1e3,
            t.angular_error_rad.to_degrees(),
            t.outcome,
            t.time_s,
            t.peak_force_n,
            t.peak_lateral_force_n,
            t.reason
        );
    }
}

/// The releases and the largest-return search.
fn write_stability(s: &mut String, st: &crate::report::StabilityReport) {
    let back = st.axes.iter().filter(|a| a.returned).count();
    let neutral = st
        .axes
        .iter()
        .filter(|a| a.neutral_residual.is_some())
        .count();
    let away = st
        .axes
        .iter()
        .filter(|a| a.growth.as_ref().is_some_and(|g| g.observable))
        .count();
    let mut also = Vec::new();
    if neutral > 0 {
        also.push(format!("{neutral} on a neutral mode (no stiffness: stays)"));
    }
    if away > 0 {
        also.push(format!("{away} on an unstable mode (turns away)"));
    }
    let also = if also.is_empty() {
        String::new()
    } else {
        format!("; {}", also.join(", "))
    };
    let _ = writeln!(
        *s,
        "  stability: returned after release on {back}/{} axes{also}",
        st.axes.len()
    );
    for l in &st.limits {
        let u = if l.axis < 3 { "mm" } else { "mrad" };
        let fmt = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{:.2} {u}", v * 1e3));
        let _ = writeln!(
            s,
            "    axis {}: returns from {}, not from {}{}",
            l.axis,
            fmt(l.largest_returned),
            fmt(l.first_failed),
            l.stopped_by
                .as_ref()
                .map_or(String::new(), |e| format!(" (search stopped: {e})"))
        );
    }
}

/// The name of a finger event.
fn event_name(k: Option<crate::slip::EventKind>) -> &'static str {
    match k {
        Some(crate::slip::EventKind::LossOfContact) => "loss of contact",
        Some(crate::slip::EventKind::TorsionalSlip) => "torsional slip",
        _ => "slip",
    }
}

/// One slip ramp: measured onset, Ch. 4's and the full model's predictions, contact loss,
/// creep and the hold.
fn write_slip(s: &mut String, sl: &crate::report::SlipReport) {
    let fmt = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{v:.3} N"));
    let _ = writeln!(
        *s,
        "  slip along {:?}: onset measured {} (finger {:?}), first event predicted (Ch. 4) {} (finger {:?}, {})",
        sl.direction_O,
        fmt(sl.measured_onset_n),
        sl.measured_finger,
        fmt(sl.predicted_onset_n),
        sl.predicted_finger,
        event_name(sl.predicted_event)
    );
    match (&sl.full_model_error, sl.full_model_onset_n) {
        (Some(e), _) => {
            let _ = writeln!(
                s,
                "    full model: no prediction ({e}); Ch. 4 is the criterion"
            );
        }
        (None, Some(p)) => {
            let _ = writeln!(
                s,
                "    full model (the criterion): first event {p:.3} N (finger {:?}, {})",
                sl.full_model_finger,
                event_name(sl.full_model_event)
            );
        }
        (None, None) => {
            let _ = writeln!(
                s,
                "    full model (the criterion): no event up to the max force"
            );
        }
    }
    if let Some(l) = sl.measured_contact_loss_n {
        let _ = writeln!(
            s,
            "    contact lost at {l:.3} N (finger {:?})",
            sl.measured_contact_loss_finger
        );
    }
    if !sl.creep_m.is_empty() {
        let per: Vec<String> = sl
            .creep_m
            .iter()
            .enumerate()
            .map(|(i, m)| format!("{i} {:.2} µm", m * 1e6))
            .collect();
        let _ = writeln!(
            s,
            "    creep while sticking (before the onset): finger {}",
            per.join(", ")
        );
    }
    if !sl.slip_after_hold_m.is_empty() {
        let per: Vec<String> = sl
            .slip_after_hold_m
            .iter()
            .zip(&sl.stuck_after_hold)
            .enumerate()
            .map(|(i, (m, st))| {
                format!(
                    "{i} {:.1} µm{}",
                    m * 1e6,
                    if *st { " (stuck)" } else { " (still sliding)" }
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "    onset force held: net slip of finger {}",
            per.join(", ")
        );
    }
    if let Some(a) = &sl.after_slip {
        write_after_slip(s, a);
    }
}

/// Slip that stabilizes: the grasp at rest after the slip, without regrasping.
fn write_after_slip(s: &mut String, a: &crate::report::AfterSlipReport) {
    let count = |v: &[Option<bool>]| v.iter().filter(|x| **x == Some(true)).count();
    let release = a.release.as_ref().map_or("no release".into(), |r| {
        format!(
            "released about axis {}: {}",
            r.axis,
            if r.returned {
                "returned"
            } else {
                "did not return"
            }
        )
    });
    let _ = writeln!(
        s,
        "    after the slip, unloaded, at rest{}: {}/{} fingers stuck, K̃ {} (λ0 {}), {release}, springs' energy {:.4} → {:.4} mJ, {}/{} contacts in their Cor. 4.2 stick regions",
        a.rest_s.map_or(" (not within 0.5 s)".into(), |t| format!(
            " after {:.0} ms",
            t * 1e3
        )),
        a.stuck.iter().filter(|x| **x).count(),
        a.stuck.len(),
        if a.positive_definite {
            "positive definite"
        } else {
            "not positive definite"
        },
        a.eigenvalues
            .first()
            .map_or("—".into(), |l| format!("{l:.3} N/m")),
        a.energy_before_j * 1e3,
        a.energy_after_j * 1e3,
        count(&a.in_stick_region),
        a.in_stick_region.len(),
    );
}

/// The verdict of a report as the first lines of the Rerun report view: PASS or FAIL with the
/// failures, one per line.
fn verdict_markdown(rep: &Report) -> String {
    if rep.failures.is_empty() {
        format!("**PASS**: `{}`, every criterion met.", rep.scenario)
    } else {
        let list: Vec<String> = rep.failures.iter().map(|f| format!("- {f}")).collect();
        format!(
            "**FAIL**: `{}`, {} failure(s):\n\n{}",
            rep.scenario,
            rep.failures.len(),
            list.join("\n")
        )
    }
}

/// One disturbance response.
fn write_disturbance(s: &mut String, d: &crate::report::DisturbanceReport) {
    let _ = writeln!(
        *s,
        "  disturbance {} {:.3e} along {:?}: peak {:.1} µm / {:.3} mrad, final {:.2} µm / {:.4} mrad{}, settles in {}",
        d.kind,
        d.magnitude,
        d.direction_O,
        d.peak_m * 1e6,
        d.peak_rad * 1e3,
        d.final_m * 1e6,
        d.final_rad * 1e3,
        match (d.predicted_m, d.predicted_rad) {
            (Some(p), Some(r)) =>
                format!(" (K⁻¹W predicts {:.2} µm / {:.4} mrad)", p * 1e6, r * 1e3),
            (Some(p), None) => format!(" (K⁻¹W predicts {:.2} µm)", p * 1e6),
            _ => String::new(),
        },
        d.settle_time_s
            .map_or("—".into(), |t| format!("{:.0} ms", t * 1e3))
    );
}

/// Feeds the harness's plain data to the MCAP/Rerun recorder.
struct RecordingObserver {
    rec: crate::record::Recorder,
    hand_fingers: Vec<[usize; 3]>,
    tips: Vec<usize>,
    mu: f64,
    slip: Vec<f64>,
    tendon_count: usize,
    zero_tensions: Vec<f64>,
    last_time: f64,
    last_step: u64,
    /// Object pose at the first logged step of the current phase (for the scalar plots).
    phase_pose: Option<nalgebra::Isometry3<f64>>,
    /// The scene's fixtures, by name.
    fixtures: Vec<String>,
    error: Option<crate::record::RecordError>,
}

impl RecordingObserver {
    fn new(
        scn: &Scenario,
        opts: &RunOptions,
        out: &Path,
    ) -> Result<Self, crate::record::RecordError> {
        use crate::record::{self as r, ObjectMesh};
        let object = harness::setup::build_object(&scn.shape).ok();
        let hand = crate::hand::HandModel::load(&scn.urdf, &scn.tendons).ok();
        let mut scene = r::Scene::default();
        if let Some(o) = &object {
            let mesh = o.poly.triangle_mesh();
            scene.object = ObjectMesh {
                name: o.name.clone(),
                vertices_O: mesh
                    .vertices
                    .iter()
                    .map(|v| nalgebra::Point3::from(*v))
                    .collect(),
                triangles: mesh.triangles.clone(),
            };
        }
        let mut hand_fingers = Vec::new();
        let mut tips = Vec::new();
        if let Some(h) = &hand {
            scene.set_hand(h);
            for f in &h.fingers {
                hand_fingers.push(f.joints);
                tips.push(f.distal_link());
            }
        }
        if let Some(p) = &scn.protocols.insertion {
            let (vertices, triangles) = harness::insertion::hole_mesh(p);
            scene.fixtures.push(r::FixtureMesh {
                name: harness::insertion::HOLE.into(),
                vertices_X: vertices,
                triangles,
            });
            scene.insertion = true;
        }
        let fixtures = scene.fixtures.iter().map(|f| f.name.clone()).collect();
        let mut cfg = r::RecordConfig::new(out, scn.name.clone());
        cfg.seed = opts.seed;
        cfg.decimation = scn.outputs.decimation as u64;
        let rec = r::Recorder::new(cfg, &scene)?;
        let scene_tendons = scene.tendons.len();
        let n = tips.len();
        let tendon_count = scene_tendons;
        Ok(Self {
            tendon_count,
            zero_tensions: vec![0.0; tendon_count],
            rec,
            hand_fingers,
            tips,
            mu: scn.contact.mu(),
            slip: vec![0.0; n],
            last_time: 0.0,
            last_step: 0,
            phase_pose: None,
            fixtures,
            error: None,
        })
    }

    fn keep(&mut self, r: Result<impl Sized, crate::record::RecordError>) {
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }

    fn finish(mut self, report: Option<&Report>) -> Result<(), crate::record::RecordError> {
        use crate::record::Stamp;
        let at = Stamp::new(self.last_step, self.last_time);
        if let Some(rep) = report {
            for g in &rep.grasps {
                if let Some(m) = &g.measured {
                    let r = self.rec.eigenvalues(
                        at,
                        &format!("K~ {}", g.label),
                        &g.predicted.eigenvalues,
                        &m.eigenvalues,
                    );
                    self.keep(r);
                }
            }
            // Wall-clock timings would make two identical runs record differently.
            let mut rep = rep.clone();
            rep.timing = Default::default();
            let json = serde_json::to_string(&rep).unwrap_or_else(|_| "{}".into());
            // The verdict first: the report view opens at its top.
            let md = format!(
                "{}\n\n```\n{}\n```",
                verdict_markdown(&rep),
                summary_table(&rep)
            );
            let r = self.rec.report(&md, &json);
            self.keep(r);
        }
        let _ = self.hand_fingers.len();
        let r = self.rec.finish();
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        r.map(|_| ())
    }
}

impl harness::run::Observer for RecordingObserver {
    fn phase(&mut self, name: &str, step: u64, time: f64) {
        use crate::record::{PhaseKind, Stamp};
        let kind = if name.starts_with("stiffness") || name.starts_with("insertion") {
            PhaseKind::Protocol
        } else {
            PhaseKind::Setup
        };
        let at = Stamp::new(step, time);
        // A fixture belongs to the phase that posed it (an insertion trial): the next phase
        // starts from a fresh grasp without it.
        for i in 0..self.fixtures.len() {
            let r = self.rec.fixture_pose(at, i, None);
            self.keep(r);
        }
        let r = self.rec.phase(at, name, kind);
        self.keep(r);
        self.phase_pose = None;
    }

    #[allow(non_snake_case)]
    fn fixture(
        &mut self,
        name: &str,
        step: u64,
        time: f64,
        X_WF: Option<&nalgebra::Isometry3<f64>>,
    ) {
        if let Some(i) = self.fixtures.iter().position(|f| f == name) {
            let r = self
                .rec
                .fixture_pose(crate::record::Stamp::new(step, time), i, X_WF);
            self.keep(r);
        }
    }

    fn insertion(
        &mut self,
        trial: &str,
        (step, time): (u64, f64),
        s: &harness::insertion::InsertionSample,
        last: bool,
    ) {
        let frame = crate::record::InsertionFrame {
            trial,
            depth: s.depth,
            insertion_force: s.insertion_force,
            lateral_force: s.lateral_force,
            moment: s.moment,
            tilt: s.tilt,
            slip: s.slip.is_finite().then_some(s.slip),
            last,
        };
        let r = self
            .rec
            .insertion(crate::record::Stamp::new(step, time), &frame);
        self.keep(r);
    }

    fn step(&mut self, s: &harness::run::StepSample<'_>) {
        use crate::record::{ContactSample, Stamp, StepFrame};
        let dt = s.time - self.last_time;
        self.last_time = s.time;
        self.last_step = s.step;
        let mut contacts = Vec::with_capacity(s.contacts.len());
        for c in s.contacts {
            let Some(finger) = self.tips.iter().position(|t| *t == c.link) else {
                continue;
            };
            self.slip[finger] += c.sliding_velocity_W.norm() * dt.max(0.0);
            contacts.push(ContactSample {
                finger,
                p_WC: c.p_W,
                n_W: c.n_W,
                f_W: c.force_on_object_W,
                mu: self.mu,
                slip: self.slip[finger],
            });
        }
        if !self.rec.wants_step(s.step) {
            return;
        }
        // The restoring wrench on O about its origin, in W.
        let rot = s.X_WO.rotation;
        let w = s.wrench_O.about(&(-s.reference_O.coords).into());
        let restoring = crate::screw::Wrench::new(rot * w.force, rot * w.moment);
        let frame = StepFrame {
            X_WL: s.link_poses,
            contacts: &contacts,
            joint_angles: s.joints,
            tendon_tensions: if s.tensions.len() == self.tendon_count {
                s.tensions
            } else {
                &self.zero_tensions
            },
            restoring: Some(restoring),
            ..StepFrame::new(Stamp::new(s.step, s.time), s.X_WO)
        };
        let r = self.rec.step(&frame);
        self.keep(r);
        // How far the object has moved within the phase: the response to a protocol's
        // perturbation (the `scalars` plot).
        let start = *self.phase_pose.get_or_insert(s.X_WO);
        let at = Stamp::new(s.step, s.time);
        let moved = (s.X_WO.translation.vector - start.translation.vector).norm();
        let turned = s.X_WO.rotation.angle_to(&start.rotation);
        let r = self
            .rec
            .scalar(at, "object displacement in phase (m)", moved);
        self.keep(r);
        let r = self
            .rec
            .scalar(at, "object rotation in phase (rad)", turned);
        self.keep(r);
    }
}

/// Writes `<label>_regions.svg` for every three-hard-finger grasp on a convex object: the
/// independent regions of its three faces (thesis §2.4.3, Fig. 2.17) in a projected view, with
/// the planned grasp points. Grasps for which the faces admit no regions get no figure (the
/// reason is printed).
fn write_region_figures(scn: &Scenario, out: &Path) -> Result<(), CliError> {
    let crate::contact::ContactModel::HardFinger { mu } = scn.contact else {
        return Ok(());
    };
    let Ok(object) = harness::setup::build_object(&scn.shape) else {
        return Ok(());
    };
    if !object.pieces.is_empty() {
        return Ok(());
    }
    for g in &scn.grasps {
        let faces: Option<Vec<usize>> = g
            .points
            .placed()
            .iter()
            .map(|p| object.poly.face_by_name(&p.face))
            .collect();
        let Some(faces) = faces.filter(|f| f.len() == 3) else {
            continue;
        };
        match crate::regions::hard_finger_regions(
            &object.poly,
            [faces[0], faces[1], faces[2]],
            mu,
            1e-3,
        ) {
            Ok(crate::regions::Outcome::Regions(r)) => {
                let svg = crate::regions::svg::spatial_figure(
                    &object.poly,
                    &r.regions,
                    &nalgebra::Vector3::new(1.0, -1.4, 1.1),
                    mu,
                    &format!(
                        "{} — {}: independent regions, class {}",
                        scn.name, g.label, r.class
                    ),
                );
                let path = out.join(format!("{}_regions.svg", g.label));
                std::fs::write(&path, svg).map_err(|source| CliError::Io {
                    path: path.display().to_string(),
                    source,
                })?;
            }
            Ok(crate::regions::Outcome::NoRegions(reason)) => {
                eprintln!(
                    "note: grasp `{}`: no independent regions on its faces: {reason:?}",
                    g.label
                );
            }
            Err(e) => eprintln!("note: grasp `{}`: regions: {e}", g.label),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    enum Outer {
        #[error("simulator: {0}")]
        Quoting(#[source] Inner),
        #[error("recording: i/o error")]
        Hiding(#[source] Inner),
    }

    #[derive(Debug, thiserror::Error)]
    #[error("inner failed")]
    struct Inner(#[source] std::io::Error);

    #[test]
    fn error_chain_adds_only_the_causes_not_quoted() {
        let io = || std::io::Error::other("File name too long");
        assert_eq!(
            error_chain(&Outer::Quoting(Inner(io()))),
            "simulator: inner failed: File name too long"
        );
        assert_eq!(
            error_chain(&Outer::Hiding(Inner(io()))),
            "recording: i/o error: inner failed: File name too long"
        );
        let plain = std::io::Error::other("plain");
        assert_eq!(error_chain(&plain), "plain");
    }
}
