#!/bin/bash
# Merges the n shard folders $OUT/shard-<i>-of-<n> of a sweep into $MERGED: the table an
# unsharded run writes (results.parquet, results.csv, summary.md, figures/). Queued by
# deploy/slurm/submit.sh after the array succeeds. By hand, from the repository root:
#
#   SWEEP=sweeps/cube_mu_force.ron SHARDS=16 sbatch deploy/slurm/merge.sbatch
#
# Environment: SWEEP, OUT, GRASPBENCH_DIR, SWEEP_BIN as in sweep.sbatch; SHARDS (n, required);
# MERGED [$OUT/merged]. Exits 1 when a shard folder is missing or a point is missing from the
# shards (the message names them); rerunning it is safe (it rewrites $MERGED).
#
#SBATCH --job-name=graspbench-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=00:30:00
#SBATCH --output=graspbench-merge-%j.log

set -euo pipefail

die() {
  echo "merge.sbatch: $1" >&2
  exit "${2:-2}"
}

GRASPBENCH_DIR="${GRASPBENCH_DIR:-${SLURM_SUBMIT_DIR:-$PWD}}"
cd "$GRASPBENCH_DIR" || die "cannot enter GRASPBENCH_DIR=$GRASPBENCH_DIR"

SWEEP="${SWEEP:-sweeps/ci_tiny.ron}"
name="$(basename "$SWEEP" .ron)"
OUT="${OUT:-out/sweeps/$name}"
MERGED="${MERGED:-$OUT/merged}"
SWEEP_BIN="${SWEEP_BIN:-${CARGO_TARGET_DIR:-target}/release/sweep}"
n="${SHARDS:?set SHARDS to the number of shards}"
[ -x "$SWEEP_BIN" ] || die "no sweep binary at $SWEEP_BIN (cargo build --release --bin sweep)"

# The n folders by name (not a glob: folders of a run with another n are left out, and a
# missing folder is reported).
dirs=()
missing=()
for ((i = 0; i < n; i++)); do
  d="$OUT/shard-$i-of-$n"
  dirs+=("$d")
  [ -f "$d/points.jsonl" ] || missing+=("$d")
done
if [ "${#missing[@]}" -gt 0 ]; then
  die "no journal in ${#missing[@]} of $n shard folders: ${missing[*]}" 1
fi

echo "$(date -Is) merging $n shards of $SWEEP into $MERGED"
exec "$SWEEP_BIN" merge "${dirs[@]}" --out "$MERGED"
