#!/usr/bin/env bash
# The sweep's parallel speed-up and overhead (issue #18; README "Sweeps"): runs a sweep with
# --jobs 1 and --jobs N (default: all cores) on fresh output folders and prints the wall times,
# the speed-up, the executor's overhead against the points' own wall times (Σ wall_s), whether
# the two tables agree (all columns but wall_s), and the peak memory. The executor is measured
# with each point's protocols on one thread (RAYON_NUM_THREADS=1: no forks in parallel, see
# src/harness/fork.rs); a last run gives --jobs 1 with the forks on all cores, the default.
#   tools/bench_sweep.sh [sweep] [N]      # default: cube_mu_force, nproc
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
sweep="${1:-cube_mu_force}"
jobs="${2:-$(nproc)}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/graspbench-target}"
cargo build --release --quiet --bin sweep
bin="$CARGO_TARGET_DIR/release/sweep"
work="$(mktemp -d)"
run() {
  RAYON_NUM_THREADS="${2:-1}" /usr/bin/time -f "%e %M" -o "$work/time.$1${2:-}" "$bin" "$sweep" \
    --quiet --jobs "$1" --out "$work/j$1${2:-}" > /dev/null
}
run 1
run "$jobs"
run 1 "$jobs"
python3 - "$work" "$jobs" <<'PY'
import csv, sys
work, jobs = sys.argv[1], sys.argv[2]
def load(j):
    wall, rss = open(f"{work}/time.{j}").read().split()
    rows = list(csv.DictReader(open(f"{work}/j{j}/results.csv")))
    return float(wall), int(rss), rows
w1, m1, r1 = load(1)
wn, mn, rn = load(jobs)
own = sum(float(r["wall_s"]) for r in r1)
strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
print(f"{len(r1)} rows; --jobs 1: {w1:.2f} s ({m1 / 1024:.1f} MB); --jobs {jobs}: {wn:.2f} s ({mn / 1024:.1f} MB)")
print(f"speed-up {w1 / wn:.2f}x; executor overhead at --jobs 1: {100 * (w1 - own) / own:.2f}% of the points' own {own:.2f} s")
wf, mf, rf = load(f"1{jobs}")
print(f"--jobs 1 with the protocols' forks on {jobs} threads: {wf:.2f} s ({mf / 1024:.1f} MB)")
print("tables agree" if strip(r1) == strip(rn) == strip(rf) else "TABLES DIFFER")
PY
rm -rf "$work"
