//! Running a sweep: points in parallel, a journal for resuming, shards, and merging.
//!
//! The output folder holds `points.jsonl`, the journal: a header line (the sweep's name,
//! fingerprint, point count, shard and table columns), then one line per finished point with
//! its rows, appended and flushed as each point finishes. A rerun reads it, drops a line cut
//! short by a kill, and runs only the points that are missing. The table is written from the
//! journal in point order ([`super::table::write`]), so it does not depend on the order in
//! which points finished.
//!
//! Workers are plain threads taking the next point from a shared counter (points are coarse,
//! 0.1 s to minutes, so there is nothing to steal); each point runs in `catch_unwind`, so a
//! panic is a row with its message, not the end of the sweep.

use super::table::{Column, PointInfo, Row, Status, TableFiles};
use super::{Sweep, SweepError};
use crate::harness::RunOptions;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::io::{BufRead, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// The journal's file name in an output folder.
pub const JOURNAL: &str = "points.jsonl";
/// The journal format's version.
const JOURNAL_VERSION: u32 = 1;

/// A deterministic part of a sweep: the points `i` with `i mod count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether point `i` belongs to this shard.
    pub fn holds(&self, i: u64) -> bool {
        i % self.count == self.index
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// `i/n`, `0 ≤ i < n`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("expected `i/n` (e.g. `0/4`), got `{s}`"))?;
        let parse = |x: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| format!("`{x}` is not a whole number"))
        };
        let (index, count) = (parse(i)?, parse(n)?);
        if count == 0 || index >= count {
            return Err(format!("shard {index}/{count}: needs 0 ≤ i < n"));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct ExecOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// The part of the sweep to run.
    pub shard: Shard,
    /// No progress bar.
    pub quiet: bool,
    /// Also write each point's `report.json` under `points/<index>/`.
    pub reports: bool,
    /// Also write each point's recordings there (implies `reports`).
    pub record: bool,
    /// Discard a journal of another sweep (or shard) in the folder instead of refusing.
    pub restart: bool,
}

/// The journal's first line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Header {
    graspbench_sweep: u32,
    name: String,
    fingerprint: String,
    points: u64,
    shard: Shard,
    columns: Vec<Column>,
}

/// One finished point: a journal line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Record {
    point: u64,
    rows: Vec<Row>,
}

/// What a run or a merge did.
#[derive(Debug, Clone)]
pub struct ExecSummary {
    /// Points of the sweep (all shards).
    pub points: u64,
    /// Points in the table.
    pub done: u64,
    /// Points run now.
    pub ran: u64,
    /// Points found in the journal (resumed).
    pub resumed: u64,
    /// Points that belong in the table but are not in it (a merge of incomplete shards).
    pub missing: Vec<u64>,
    /// The table.
    pub table: TableFiles,
    /// Rows per status, in [`Status`] order.
    pub statuses: Vec<(Status, u64)>,
    /// Wall time, s.
    pub wall_s: f64,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> SweepError + '_ {
    move |source| SweepError::Io {
        path: path.into(),
        source,
    }
}

fn columns(sweep: &Sweep) -> Vec<Column> {
    sweep
        .axes
        .iter()
        .map(|a| Column {
            path: a.path.clone(),
            numeric: a.numeric(),
        })
        .collect()
}

/// Runs the points of `opts.shard` not yet in the journal, then writes the table and the
/// summary. The sweep's points are validated first (all of them, so every shard refuses the
/// same sweep).
pub fn run(sweep: &Sweep, opts: &ExecOptions) -> Result<ExecSummary, SweepError> {
    let t0 = Instant::now();
    let bar = progress(sweep.count(), opts.quiet);
    bar.set_message(format!("{}: validating", sweep.name));
    sweep.validate_points_with(|| bar.inc(1))?;
    bar.finish_and_clear();
    std::fs::create_dir_all(&opts.out).map_err(io_err(&opts.out))?;
    let _lock = lock(&opts.out)?;
    let header = Header {
        graspbench_sweep: JOURNAL_VERSION,
        name: sweep.name.clone(),
        fingerprint: sweep.fingerprint.clone(),
        points: sweep.count(),
        shard: opts.shard,
        columns: columns(sweep),
    };
    let path = opts.out.join(JOURNAL);
    let done = open_journal(&path, &header, opts.restart)?;
    let resumed = done.len() as u64;
    let todo: Vec<u64> = (0..sweep.count())
        .filter(|i| opts.shard.holds(*i) && !done.contains(i))
        .collect();
    let mut journal = std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .map_err(io_err(&path))?;
    let bar = progress(todo.len() as u64, opts.quiet);
    bar.set_message(format!("{} (shard {})", sweep.name, opts.shard));
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel::<Record>();
    let mut written: Result<(), SweepError> = Ok(());
    install_panic_hook();
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1) {
            let tx = tx.clone();
            let (next, stop, todo) = (&next, &stop, &todo);
            s.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = todo.get(k) else { break };
                    if tx.send(run_point(sweep, i, opts)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for rec in rx {
            let line = serde_json::to_string(&rec).expect("a record serializes");
            let w = writeln!(journal, "{line}").and_then(|()| journal.flush());
            if let Err(e) = w {
                written = Err(io_err(&path)(e));
                stop.store(true, Ordering::Relaxed);
                break;
            }
            bar.inc(1);
        }
    });
    bar.finish_and_clear();
    written?;
    let ran = todo.len() as u64;
    let expected: Vec<u64> = (0..sweep.count())
        .filter(|i| opts.shard.holds(*i))
        .collect();
    finish(&opts.out, &header, expected, ran, resumed, t0)
}

/// Combines shard output folders (each run with `--shard i/n` of the same sweep) into `out`:
/// its journal holds every point once, and its table is the one an unsharded run writes.
/// A point found in two folders must have the same rows (the wall time aside).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<ExecSummary, SweepError> {
    let t0 = Instant::now();
    let first = dirs.first().ok_or_else(|| SweepError::Journal {
        path: out.into(),
        message: "merge needs at least one shard folder".into(),
    })?;
    let mut header = read_header(&first.join(JOURNAL))?;
    header.shard = Shard::ALL;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let _lock = lock(out)?;
    let path = out.join(JOURNAL);
    for d in dirs {
        if std::path::absolute(d).ok() == std::path::absolute(out).ok() {
            return Err(SweepError::Journal {
                path: out.into(),
                message: "the merged output folder must not be one of the shard folders".into(),
            });
        }
    }
    let mut merged = std::fs::File::create(&path).map_err(io_err(&path))?;
    writeln!(
        merged,
        "{}",
        serde_json::to_string(&header).expect("serializes")
    )
    .map_err(io_err(&path))?;
    // Per point, a digest of its rows (the wall time aside): duplicates must agree.
    let mut seen: std::collections::BTreeMap<u64, String> = std::collections::BTreeMap::new();
    for d in dirs {
        let p = d.join(JOURNAL);
        let h = read_header(&p)?;
        if h.fingerprint != header.fingerprint || h.points != header.points {
            return Err(SweepError::Journal {
                path: p,
                message: format!(
                    "is a journal of another sweep (`{}`, fingerprint {}…) than {} (`{}`, {}…)",
                    h.name,
                    &h.fingerprint[..12.min(h.fingerprint.len())],
                    first.display(),
                    header.name,
                    &header.fingerprint[..12.min(header.fingerprint.len())]
                ),
            });
        }
        for rec in records(&p)? {
            let (rec, _) = rec?;
            let digest = rows_digest(&rec);
            match seen.get(&rec.point) {
                Some(old) if *old != digest => {
                    return Err(SweepError::Journal {
                        path: p.clone(),
                        message: format!(
                            "point {} differs from its copy in another shard folder",
                            rec.point
                        ),
                    });
                }
                Some(_) => {}
                None => {
                    let line = serde_json::to_string(&rec).expect("serializes");
                    writeln!(merged, "{line}").map_err(io_err(&path))?;
                    seen.insert(rec.point, digest);
                }
            }
        }
    }
    drop(seen);
    merged.flush().map_err(io_err(&path))?;
    let expected: Vec<u64> = (0..header.points).collect();
    finish(out, &header, expected, 0, 0, t0)
}

/// A digest of a record's rows but for their wall time.
fn rows_digest(r: &Record) -> String {
    let rows: Vec<Row> = r
        .rows
        .iter()
        .map(|x| Row {
            wall_s: 0.0,
            ..x.clone()
        })
        .collect();
    super::fingerprint(&[&serde_json::to_string(&rows).expect("rows serialize")])
}

/// Writes the table and the summary from the journal at `dir`.
fn finish(
    dir: &Path,
    header: &Header,
    expected: Vec<u64>,
    ran: u64,
    resumed: u64,
    t0: Instant,
) -> Result<ExecSummary, SweepError> {
    let path = dir.join(JOURNAL);
    // Point order, without holding the rows: (point, byte offset) of every line.
    let mut index: Vec<(u64, u64)> = Vec::new();
    for rec in records(&path)? {
        let (rec, at) = rec?;
        index.push((rec.point, at));
    }
    index.sort_unstable();
    index.dedup_by_key(|(p, _)| *p);
    let have: BTreeSet<u64> = index.iter().map(|(p, _)| *p).collect();
    let missing: Vec<u64> = expected.into_iter().filter(|p| !have.contains(p)).collect();
    let mut file = std::io::BufReader::new(std::fs::File::open(&path).map_err(io_err(&path))?);
    let mut line = String::new();
    let rows = index.iter().flat_map(|&(_, at)| {
        let read = file
            .seek(std::io::SeekFrom::Start(at))
            .and_then(|_| {
                line.clear();
                file.read_line(&mut line)
            })
            .map_err(io_err(&path))
            .and_then(|_| {
                serde_json::from_str::<Record>(&line).map_err(|e| SweepError::Journal {
                    path: path.clone(),
                    message: format!("changed while the table was written: {e}"),
                })
            });
        match read {
            Ok(r) => r.rows.into_iter().map(Ok).collect::<Vec<_>>(),
            Err(e) => vec![Err(e)],
        }
    });
    let mut summary = super::summary::Summary::new(&header.name, &header.columns);
    let table = super::table::write(dir, &header.columns, rows, |r| summary.add(r))?;
    summary.write(dir, &missing)?;
    Ok(ExecSummary {
        points: header.points,
        done: have.len() as u64,
        ran,
        resumed,
        missing,
        table,
        statuses: summary.statuses(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The lock file of an output folder: one sweep (or merge) writes a folder at a time.
pub const LOCK: &str = ".sweep.lock";

/// Takes the output folder's lock (held until the returned file is dropped); another process
/// holding it is an error, not a wait.
fn lock(dir: &Path) -> Result<std::fs::File, SweepError> {
    let path = dir.join(LOCK);
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io_err(&path))?;
    match f.try_lock() {
        Ok(()) => Ok(f),
        Err(std::fs::TryLockError::WouldBlock) => Err(SweepError::Journal {
            path: dir.into(),
            message: "another sweep or merge is writing this folder (it holds .sweep.lock)".into(),
        }),
        Err(std::fs::TryLockError::Error(e)) => Err(io_err(&path)(e)),
    }
}

/// Checks (or creates) the journal at `path` for `header`; returns the points it holds. A
/// last line cut short (a killed run) is removed.
fn open_journal(path: &Path, header: &Header, restart: bool) -> Result<BTreeSet<u64>, SweepError> {
    if path.exists() {
        match read_header(path) {
            Ok(h) if h == *header => {
                let mut done = BTreeSet::new();
                let mut good_end = None;
                for rec in records(path)? {
                    match rec {
                        Ok((rec, _)) => {
                            done.insert(rec.point);
                        }
                        Err(SweepError::Journal { .. }) if good_end.is_none() => {
                            good_end = Some(());
                        }
                        Err(e) => return Err(e),
                    }
                }
                if good_end.is_some() {
                    truncate_partial(path)?;
                }
                return Ok(done);
            }
            Ok(h) if !restart => {
                return Err(SweepError::Journal {
                    path: path.into(),
                    message: format!(
                        "holds the journal of another sweep, shard or build (`{}`, shard {}, {} \
                         points); use another --out, or --restart to discard it",
                        h.name, h.shard, h.points
                    ),
                });
            }
            Err(e) if !restart => return Err(e),
            _ => {}
        }
    }
    let mut f = std::fs::File::create(path).map_err(io_err(path))?;
    writeln!(f, "{}", serde_json::to_string(header).expect("serializes")).map_err(io_err(path))?;
    Ok(BTreeSet::new())
}

fn read_header(path: &Path) -> Result<Header, SweepError> {
    let f = std::fs::File::open(path).map_err(io_err(path))?;
    let mut first = String::new();
    std::io::BufReader::new(f)
        .read_line(&mut first)
        .map_err(io_err(path))?;
    serde_json::from_str(&first).map_err(|e| SweepError::Journal {
        path: path.into(),
        message: format!("line 1 is not a sweep journal's header: {e}"),
    })
}

/// The records of a journal with their byte offsets. A line that does not parse is an error
/// unless it is the last and has no newline (cut short by a kill): then it ends the
/// iteration with a `Journal` error the caller may forgive.
fn records(
    path: &Path,
) -> Result<impl Iterator<Item = Result<(Record, u64), SweepError>> + '_, SweepError> {
    let f = std::fs::File::open(path).map_err(io_err(path))?;
    let mut r = std::io::BufReader::new(f);
    let mut first = String::new();
    let mut at = r.read_line(&mut first).map_err(io_err(path))? as u64;
    let mut line_no = 1usize;
    let mut done = false;
    Ok(std::iter::from_fn(move || {
        if done {
            return None;
        }
        let mut line = String::new();
        let start = at;
        match r.read_line(&mut line) {
            Ok(0) => None,
            Ok(n) => {
                at += n as u64;
                line_no += 1;
                match serde_json::from_str::<Record>(&line) {
                    Ok(rec) => Some(Ok((rec, start))),
                    Err(e) => {
                        done = true;
                        let cut = !line.ends_with('\n');
                        Some(Err(if cut {
                            SweepError::Journal {
                                path: path.into(),
                                message: format!("line {line_no} was cut short"),
                            }
                        } else {
                            SweepError::Io {
                                path: path.into(),
                                source: std::io::Error::other(format!(
                                    "line {line_no} is not a point record: {e}"
                                )),
                            }
                        }))
                    }
                }
            }
            Err(e) => {
                done = true;
                Some(Err(io_err(path)(e)))
            }
        }
    }))
}

/// Removes a last line without its newline.
fn truncate_partial(path: &Path) -> Result<(), SweepError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(io_err(path))?;
    f.set_len(keep as u64).map_err(io_err(path))
}

fn progress(len: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg}  [{bar:30}] {pos}/{len} points  {elapsed_precise}, ETA {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

thread_local! {
    /// Set while this thread runs a sweep point: a panic is recorded, not printed.
    static IN_POINT: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    /// The last recorded panic of this thread: message and location.
    static PANIC: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Installs (once) a panic hook that records panics of sweep points and passes the others to
/// the hook it replaced.
fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_POINT.with(std::cell::Cell::get) {
                let msg = info
                    .payload()
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| info.payload().downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "(no message)".into());
                let at = info
                    .location()
                    .map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
                PANIC.with(|p| *p.borrow_mut() = Some(format!("panicked: {msg}{at}")));
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs point `i`: its rows, whatever happens.
fn run_point(sweep: &Sweep, i: u64, opts: &ExecOptions) -> Record {
    let p = sweep.point(i);
    let t0 = Instant::now();
    let run_opts = RunOptions {
        quick: sweep.quick,
        no_sim: sweep.no_sim,
        seed: p.seed,
        region_samples: 0,
    };
    let info = |wall_s: f64| PointInfo {
        point: i,
        seed: p.seed,
        values: p.values.iter().map(|v| v.label.clone()).collect(),
        numbers: p.values.iter().map(|v| v.number).collect(),
        wall_s,
    };
    let scn = match sweep.scenario(&p) {
        Ok(s) => s,
        Err(e) => {
            return Record {
                point: i,
                rows: vec![Row::point_only(&info(0.0), Status::Invalid, e.to_string())],
            };
        }
    };
    let result = guarded(|| {
        if opts.reports || opts.record {
            let dir = opts.out.join("points").join(i.to_string());
            let record = opts.record && scn.outputs.record && !sweep.no_sim;
            crate::cli::run_and_record(&scn, &run_opts, &dir, record).map_err(|e| match e {
                crate::cli::CliError::Input(e) => Ok(e),
                other => Err(crate::cli::error_chain(&other)),
            })
        } else {
            crate::harness::run_scenario(&scn, &run_opts, &mut ()).map_err(Ok)
        }
    });
    let info = info(t0.elapsed().as_secs_f64());
    let rows = match result {
        Ok(Ok(report)) => Row::from_report(&info, &report, !sweep.no_sim),
        Ok(Err(Ok(e))) => Row::from_error(&info, &e),
        Ok(Err(Err(msg))) => vec![Row::point_only(&info, Status::Error, msg)],
        Err(msg) => vec![Row::point_only(&info, Status::Panic, msg)],
    };
    Record { point: i, rows }
}

/// Runs `f`; a panic is caught and returned as its message and location (not printed).
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    install_panic_hook();
    IN_POINT.with(|f| f.set(true));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    IN_POINT.with(|f| f.set(false));
    r.map_err(|_| {
        PANIC
            .with(|p| p.borrow_mut().take())
            .unwrap_or_else(|| "panicked".into())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_its_message_and_location() {
        assert_eq!(guarded(|| 3), Ok(3));
        let e = guarded(|| -> u8 { panic!("boom {}", 42) }).unwrap_err();
        assert!(
            e.starts_with("panicked: boom 42 at src/sweep/exec.rs:"),
            "{e}"
        );
        let e = guarded(|| -> u8 { std::panic::panic_any(7_i32) }).unwrap_err();
        assert!(e.contains("(no message)"), "{e}");
        // The next point starts clean.
        assert_eq!(guarded(|| "ok"), Ok("ok"));
    }

    #[test]
    fn one_writer_per_output_folder() {
        let dir = std::env::temp_dir().join(format!("graspbench-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = lock(&dir).unwrap();
        let e = lock(&dir).unwrap_err().to_string();
        assert!(e.contains("another sweep"), "{e}");
        drop(held);
        lock(&dir).unwrap();
    }

    #[test]
    fn shards_parse_and_partition() {
        let s: Shard = "1/3".parse().unwrap();
        assert_eq!(s, Shard { index: 1, count: 3 });
        assert_eq!(s.to_string(), "1/3");
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        // Every point in exactly one shard.
        for p in 0..20 {
            let n = (0..3)
                .filter(|i| {
                    Shard {
                        index: *i,
                        count: 3,
                    }
                    .holds(p)
                })
                .count();
            assert_eq!(n, 1);
        }
    }

    #[test]
    fn a_cut_last_line_is_dropped_and_a_bad_middle_line_is_an_error() {
        let dir = std::env::temp_dir().join(format!("graspbench-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(JOURNAL);
        let header = Header {
            graspbench_sweep: JOURNAL_VERSION,
            name: "t".into(),
            fingerprint: "f".into(),
            points: 3,
            shard: Shard::ALL,
            columns: Vec::new(),
        };
        let rec = |i: u64| {
            let info = PointInfo {
                point: i,
                seed: i,
                values: vec![],
                numbers: vec![],
                wall_s: 0.5,
            };
            serde_json::to_string(&Record {
                point: i,
                rows: vec![Row::point_only(&info, Status::Error, "x".into())],
            })
            .unwrap()
        };
        let h = serde_json::to_string(&header).unwrap();
        std::fs::write(&p, format!("{h}\n{}\n{}", rec(0), &rec(1)[..20])).unwrap();
        let done = open_journal(&p, &header, false).unwrap();
        assert_eq!(done.into_iter().collect::<Vec<_>>(), vec![0]);
        assert!(
            std::fs::read_to_string(&p).unwrap().ends_with("}\n"),
            "the cut line is gone"
        );
        std::fs::write(&p, format!("{h}\n{{oops}}\n{}\n", rec(0))).unwrap();
        assert!(open_journal(&p, &header, false).is_err());
        // Another sweep's journal is refused, or discarded with restart.
        let other = Header {
            fingerprint: "g".into(),
            ..header.clone()
        };
        std::fs::write(&p, format!("{h}\n{}\n", rec(0))).unwrap();
        let e = open_journal(&p, &other, false).unwrap_err().to_string();
        assert!(e.contains("--restart"), "{e}");
        assert!(open_journal(&p, &other, true).unwrap().is_empty());
    }
}
