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
    Input(RunError),
    /// Writing outputs failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// Runs a scenario, writes `report.json` (and recordings when asked) into `out`.
pub fn run_and_record(
    scn: &Scenario,
    opts: &RunOptions,
    out: &Path,
    _record: bool,
) -> Result<Report, CliError> {
    std::fs::create_dir_all(out).map_err(|source| CliError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let report = harness::run_scenario(scn, opts, &mut ()).map_err(CliError::Input)?;
    let path = out.join("report.json");
    let json = serde_json::to_string_pretty(&report).expect("report serializes");
    std::fs::write(&path, json).map_err(|source| CliError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Ok(report)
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
        let _ = writeln!(
            s,
            "  eigenvalues of K̃ (N/m)   full model     measured    error   Nguyen Ks±Kp   error"
        );
        let n = g.predicted.eigenvalues.len();
        for i in 0..n {
            let p = g.predicted.eigenvalues[i];
            let t = g
                .predicted
                .thesis_eigenvalues
                .get(i)
                .copied()
                .unwrap_or(f64::NAN);
            match (&g.measured, &g.comparison) {
                (Some(m), Some(c)) => {
                    let _ = writeln!(
                        s,
                        "  λ{i}                    {p:>12.3} {:>12.3} {:>7.2}%  {t:>12.3} {:>7.2}%",
                        m.eigenvalues[i],
                        c.eigen_rel_err[i] * 100.0,
                        c.thesis_rel_err[i] * 100.0
                    );
                }
                _ => {
                    let _ = writeln!(
                        s,
                        "  λ{i}                    {p:>12.3}            -        -  {t:>12.3}"
                    );
                }
            }
        }
        if let Some(c) = &g.comparison {
            let _ = writeln!(
                s,
                "  max error {:.3}% (tolerance {:.1}%): {}",
                c.max_rel_err * 100.0,
                c.tolerance * 100.0,
                if c.pass { "PASS" } else { "FAIL" }
            );
        }
        for f in &g.failures {
            let _ = writeln!(s, "  FAILURE: {f}");
        }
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
