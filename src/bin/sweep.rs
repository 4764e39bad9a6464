//! `sweep <file.ron>`: run a base scenario over many settings in parallel and write one table
//! (`results.parquet`, `results.csv`), `summary.md` and `figures/*.svg` under `--out`.
//! `sweep merge <dir>… --out <dir>`: combine the outputs of `--shard i/n` runs.
//!
//! Exit code: 0 when every point ran (failing grasps are rows, not errors), 1 when the sweep
//! could not finish (i/o, or a merge missing points), 2 for bad input (the sweep file, the
//! base scenario or a point, named).

use clap::{Parser, Subcommand};
use graspbench::sweep::exec::{self, ExecOptions, ExecSummary, Shard};
use graspbench::sweep::{Sweep, SweepError};
use std::path::PathBuf;
use std::process::ExitCode;

/// Run a graspbench sweep.
#[derive(Parser, Debug)]
#[command(
    version,
    about,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Args {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// Sweep file (`sweeps/<name>.ron`), or a name resolved in `sweeps/`.
    #[arg(required = true)]
    sweep: Option<String>,
    /// Output folder (default `out/sweeps/<name>/`, or `…/<name>/shard-<i>-of-<n>/` with
    /// `--shard`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only the points `p` with `p mod n == i`.
    #[arg(long, value_name = "i/n")]
    shard: Option<Shard>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Also write each point's report.json under `points/<index>/`.
    #[arg(long)]
    reports: bool,
    /// Also write each point's recordings under `points/<index>/`.
    #[arg(long)]
    record: bool,
    /// Discard a journal of another sweep or shard found in the output folder.
    #[arg(long)]
    restart: bool,
    /// Validate every point and print the count; run nothing.
    #[arg(long)]
    check: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Combine shard output folders into the table an unsharded run writes.
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let args = Args::parse();
    let result = match args.command {
        Some(Command::Merge { dirs, out }) => exec::merge(&dirs, &out).map(|s| (s, out)),
        None => run(args.run),
    };
    match result {
        Ok((s, out)) => {
            print_summary(&s, &out);
            if s.missing.is_empty() {
                ExitCode::SUCCESS
            } else {
                eprintln!(
                    "error: {} of {} points are missing from {}",
                    s.missing.len(),
                    s.points,
                    out.display()
                );
                ExitCode::from(1)
            }
        }
        Err(e) => {
            eprintln!("error: {}", graspbench::cli::error_chain(&e));
            let input = matches!(
                e,
                SweepError::Parse { .. }
                    | SweepError::Invalid { .. }
                    | SweepError::Base(_)
                    | SweepError::Point { .. }
                    | SweepError::Journal { .. }
            );
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

fn run(a: RunArgs) -> Result<(ExecSummary, PathBuf), SweepError> {
    let name = a.sweep.expect("clap requires the sweep file");
    let path = resolve(&name);
    if !path.is_file() {
        return Err(SweepError::Invalid {
            path: path.clone(),
            field: "sweep".into(),
            message: format!(
                "no sweep file `{name}` (looked for it as given and in sweeps/ as `{}`)",
                if name.ends_with(".ron") {
                    name.clone()
                } else {
                    format!("{name}.ron")
                }
            ),
        });
    }
    let sweep = Sweep::load(&path)?;
    if a.check {
        sweep.validate_points()?;
        println!("{}: {} points, all valid", sweep.name, sweep.count());
        std::process::exit(0);
    }
    let shard = a.shard.unwrap_or(Shard::ALL);
    let out = a.out.unwrap_or_else(|| {
        let base = PathBuf::from("out").join("sweeps").join(&sweep.name);
        if shard == Shard::ALL {
            base
        } else {
            base.join(format!("shard-{}-of-{}", shard.index, shard.count))
        }
    });
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let opts = ExecOptions {
        out: out.clone(),
        jobs,
        shard,
        quiet: a.quiet,
        reports: a.reports || a.record,
        record: a.record,
        restart: a.restart,
    };
    exec::run(&sweep, &opts).map(|s| (s, out))
}

/// A path as given, else `sweeps/<name>.ron`.
fn resolve(name: &str) -> PathBuf {
    let p = PathBuf::from(name);
    if p.is_file() {
        return p;
    }
    let file = if name.ends_with(".ron") {
        name.to_string()
    } else {
        format!("{name}.ron")
    };
    let here = PathBuf::from("sweeps").join(&file);
    if here.is_file() {
        return here;
    }
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("sweeps")
        .join(&file);
    if crate_dir.is_file() { crate_dir } else { p }
}

fn print_summary(s: &ExecSummary, out: &std::path::Path) {
    let counts: Vec<String> = s
        .statuses
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(st, n)| format!("{n} {}", st.as_str()))
        .collect();
    println!(
        "{} of {} points ({} run now, {} resumed), {} rows: {}; {:.1} s",
        s.done,
        s.points,
        s.ran,
        s.resumed,
        s.table.rows,
        counts.join(", "),
        s.wall_s
    );
    println!(
        "table: {} and {}; summary: {}",
        s.table.parquet.display(),
        s.table.csv.display(),
        out.join("summary.md").display()
    );
}
