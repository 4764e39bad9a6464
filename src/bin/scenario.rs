//! `scenario <name or path>`: plan, simulate and measure a grasp scenario; print predicted vs
//! measured stiffness; write `report.json` (and the recordings) under `--out`.
//!
//! Exit code: 0 when the scenario's pass criteria hold, 1 when they fail, 2 for bad input.

use clap::Parser;
use graspbench::harness::RunOptions;
use graspbench::report::Report;
use graspbench::scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;

/// Run a graspbench scenario.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Scenario name (resolved in `scenarios/`) or path to a `.ron` file.
    scenario: String,
    /// Output directory (default `out/<name>/`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Short protocols (for CI).
    #[arg(long)]
    quick: bool,
    /// Synthesis only: no simulation.
    #[arg(long)]
    no_sim: bool,
    /// Do not write MCAP / Rerun recordings.
    #[arg(long)]
    no_record: bool,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// For each `Auto` grasp, also execute N placements sampled across the independent regions
    /// of the chosen candidate (rims and interiors; thesis §1.3: every placement inside the
    /// regions is force closure) and report each one.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=1000))]
    region_samples: u16,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let scn = match Scenario::resolve(&args.scenario).and_then(|p| Scenario::load(&p)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}", graspbench::cli::error_chain(&e));
            return ExitCode::from(2);
        }
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
    let opts = RunOptions {
        quick: args.quick,
        no_sim: args.no_sim,
        seed: args.seed,
        region_samples: usize::from(args.region_samples),
    };
    let record = !args.no_record && scn.outputs.record && !args.no_sim;
    let result = graspbench::cli::run_and_record(&scn, &opts, &out, record);
    match result {
        Ok(report) => {
            print_summary(&report);
            if report.pass {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(graspbench::cli::CliError::Input(e)) => {
            // Point at the field in the file when the error names one.
            let at = match &e {
                graspbench::harness::RunError::Input { field, .. } => {
                    // The field, or its nearest enclosing field written in the file.
                    std::fs::read_to_string(&scn.path)
                        .ok()
                        .and_then(|src| graspbench::scenario::locate_nearest(&src, field))
                        .map_or(String::new(), |l| format!(":{}:{}", l.line, l.col))
                }
                _ => String::new(),
            };
            eprintln!(
                "error: {}{at}: {}",
                scn.path.display(),
                graspbench::cli::error_chain(&e)
            );
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {}", graspbench::cli::error_chain(&e));
            ExitCode::from(1)
        }
    }
}

fn print_summary(r: &Report) {
    println!("{}", graspbench::cli::summary_table(r));
}
