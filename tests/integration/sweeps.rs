//! Sweeps end to end: determinism over thread counts, shards + merge, resuming a killed run,
//! and the table files.

use graspbench::sweep::Sweep;
use graspbench::sweep::exec::{self, ExecOptions, Shard};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("graspbench-sweeps-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Four quick cube points (friction × squeeze); `extra` adds axes.
fn sweep_file(dir: &Path, extra: &str) -> PathBuf {
    let p = dir.join("s.ron");
    std::fs::write(
        &p,
        format!(
            r#"(name: "s", base: "cube", quick: true, axes: [
                (path: "contact.mu", values: List([0.5, 0.8])),
                (path: "grasps[0].internal_force", values: List([2.0, 3.0])),
                {extra}
            ])"#
        ),
    )
    .unwrap();
    p
}

fn opts(out: &Path, jobs: usize, shard: Shard) -> ExecOptions {
    ExecOptions {
        out: out.into(),
        jobs,
        shard,
        quiet: true,
        reports: false,
        record: false,
        restart: false,
    }
}

/// The CSV table without its wall-time column (the one column that is not deterministic).
fn table(dir: &Path) -> Vec<String> {
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.ends_with(",wall_s"), "{header}");
    std::iter::once(header)
        .chain(lines)
        .map(|l| l[..l.rfind(',').unwrap()].to_string())
        .collect()
}

#[test]
fn rows_do_not_depend_on_jobs_or_order_and_shards_merge_to_the_unsharded_table() {
    let d = tmp("determinism");
    let s = Sweep::load(&sweep_file(&d, "")).unwrap();
    let one = exec::run(&s, &opts(&d.join("one"), 1, Shard::ALL)).unwrap();
    exec::run(&s, &opts(&d.join("two"), 2, Shard::ALL)).unwrap();
    assert_eq!((one.done, one.table.rows, one.ran), (4, 4, 4));
    let t = table(&d.join("one"));
    assert_eq!(t.len(), 5);
    assert_eq!(t, table(&d.join("two")), "one thread vs two");
    // Every point ran the simulation and was measured.
    for row in &t[1..] {
        assert!(row.contains(",three-finger,pass,"), "{row}");
    }
    // Two shards (run in the opposite order), merged.
    let b = exec::run(&s, &opts(&d.join("b"), 1, Shard { index: 1, count: 2 })).unwrap();
    let a = exec::run(&s, &opts(&d.join("a"), 2, Shard { index: 0, count: 2 })).unwrap();
    assert_eq!((a.ran, b.ran), (2, 2));
    let m = exec::merge(&[d.join("b"), d.join("a")], &d.join("merged")).unwrap();
    assert!(m.missing.is_empty());
    assert_eq!(
        table(&d.join("merged")),
        t,
        "2 shards + merge = the unsharded table"
    );
    // One shard alone is reported incomplete.
    let half = exec::merge(&[d.join("a")], &d.join("half")).unwrap();
    assert_eq!(half.missing, vec![1, 3]);
    // A journal of another sweep is not merged.
    let other = tmp("determinism-other");
    let s2 = Sweep::load(&sweep_file(
        &other,
        "(path: \"sim.dt\", values: List([1e-4]))",
    ))
    .unwrap();
    exec::run(
        &s2,
        &opts(&other.join("x"), 2, Shard { index: 0, count: 2 }),
    )
    .unwrap();
    let e = exec::merge(&[d.join("a"), other.join("x")], &d.join("bad")).unwrap_err();
    assert!(e.to_string().contains("another sweep"), "{e}");
    // The Parquet file holds the same rows.
    let f = std::fs::File::open(d.join("one/results.parquet")).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let rows: usize = reader.map(|b| b.unwrap().num_rows()).sum();
    assert_eq!(rows, 4);
}

#[test]
fn a_killed_sweep_resumes_to_the_same_table() {
    let d = tmp("resume");
    let file = sweep_file(&d, "");
    let bin = env!("CARGO_BIN_EXE_sweep");
    let run = |out: &Path| {
        std::process::Command::new(bin)
            .arg(&file)
            .args(["--jobs", "1", "--quiet", "--out"])
            .arg(out)
            .output()
            .unwrap()
    };
    let full = run(&d.join("full"));
    assert!(
        full.status.success(),
        "{}",
        String::from_utf8_lossy(&full.stderr)
    );
    // Kill a run (SIGKILL) once its first point is journaled.
    let out = d.join("killed");
    let mut child = std::process::Command::new(bin)
        .arg(&file)
        .args(["--jobs", "1", "--quiet", "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    let journal = out.join(exec::JOURNAL);
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&journal).map_or(0, |s| s.lines().count()) < 2 {
        assert!(t0.elapsed().as_secs() < 120, "no point finished");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let lines = std::fs::read_to_string(&journal).unwrap().lines().count();
    assert!((2..5).contains(&lines), "killed after {lines} lines");
    assert!(!out.join("results.csv").exists(), "killed before the table");
    // Also as if the kill had cut a line short.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&journal)
        .unwrap();
    std::io::Write::write_all(&mut f, b"{\"point\":3,\"rows\":[{\"poi").unwrap();
    let again = run(&out);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let said = String::from_utf8_lossy(&again.stdout);
    assert!(said.contains(&format!("{} resumed", lines - 1)), "{said}");
    assert_eq!(table(&out), table(&d.join("full")));
}

#[test]
fn a_bad_point_exits_2_naming_its_axis_and_value_before_anything_runs() {
    let d = tmp("badpoint");
    let file = sweep_file(
        &d,
        "(path: \"control.servo_rate_hz\", values: List([1000, 5000]))",
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sweep"))
        .arg(&file)
        .args(["--quiet", "--out"])
        .arg(d.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "point 1 (contact.mu = 0.5, grasps[0].internal_force = 2, control.servo_rate_hz = 5000)"
        ) && err.contains("control.servo_rate_hz: must be in [50, 1000] Hz"),
        "{err}"
    );
    assert!(!d.join("out").join(exec::JOURNAL).exists(), "nothing ran");
}

#[test]
fn a_missing_sweep_file_exits_2() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sweep"))
        .args(["no_such_sweep", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no sweep file `no_such_sweep`"), "{err}");
}

#[test]
fn failures_errors_and_unsimulated_points_are_rows() {
    // A grasp the synthesis cannot hold is a row with its reason, not an error;
    // synthesis-only points have no simulated columns.
    let d = tmp("rows");
    let p = d.join("s.ron");
    std::fs::write(
        &p,
        r#"(name: "rows", base: "cube", no_sim: true, axes: [
            (path: "contact.mu", values: List([0.8, 0.05])),
        ])"#,
    )
    .unwrap();
    let s = Sweep::load(&p).unwrap();
    let r = exec::run(&s, &opts(&d.join("out"), 2, Shard::ALL)).unwrap();
    assert_eq!(r.table.rows, 2);
    let mut csv = csv::Reader::from_path(d.join("out/results.csv")).unwrap();
    let header = csv.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    let col = |row: &csv::StringRecord, name: &str| -> String {
        let i = header.iter().position(|h| h == name).unwrap();
        row[i].to_string()
    };
    assert_eq!(col(&rows[0], "force_closure"), "true");
    assert_eq!(col(&rows[0], "status"), "pass");
    assert_eq!(col(&rows[0], "held"), "", "not simulated");
    // μ = 0.05 cannot hold the weight: the synthesis' answer, with its certificate.
    assert_eq!(col(&rows[1], "status"), "fail");
    let why = col(&rows[1], "reason");
    assert!(
        why.starts_with("infeasible:") && why.contains("Farkas"),
        "{why}"
    );
    let summary = std::fs::read_to_string(d.join("out/summary.md")).unwrap();
    assert!(summary.contains("| fail | 1 |"), "{summary}");
    for f in [
        "outcome_0.svg",
        "predicted_vs_measured.svg",
        "confusion.svg",
    ] {
        let svg = std::fs::read_to_string(d.join("out/figures").join(f)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("</svg>"), "{f}");
    }
}
