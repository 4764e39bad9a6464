#!/usr/bin/env bash
# Submits a graspbench sweep to Slurm: an array of N shard tasks (sweep.sbatch), then the
# merge (merge.sbatch), which starts only when every task exited 0.
#
#   deploy/slurm/submit.sh SWEEP N [sbatch options for both jobs...]
#   deploy/slurm/submit.sh sweeps/cube_mu_force.ron 16 --partition=cpu --account=myproj
#
# Environment (defaults in brackets):
#   OUT            output root on a shared filesystem   [out/sweeps/<file name>, in the repo]
#   CPUS_PER_TASK  threads per shard (--cpus-per-task)  [sweep.sbatch's, 8]
#   MEM, TIME      --mem and --time of each shard task  [sweep.sbatch's, 8G and 04:00:00]
#   SWEEP_BIN      the binary to run       [${CARGO_TARGET_DIR:-target}/release/sweep]
#   SWEEP_ARGS     extra sweep options, e.g. "--reports"                     [none]
#   SKIP_CHECK=1   skip validating the sweep with `sweep --check` on this node
#
# The binary is copied to $OUT/bin/sweep and the tasks run that copy, so a rebuild of
# target/ while the array is queued does not change the code a requeued task runs.
# Submitting the same SWEEP, N and OUT again resumes: finished points are skipped.
set -euo pipefail

usage() {
  sed -n '2,9p' "$0" >&2
  exit 2
}
[ "$#" -ge 2 ] || usage
SWEEP="$1"
SHARDS="$2"
shift 2
case "$SHARDS" in
  '' | *[!0-9]* | 0) echo "submit.sh: N must be a positive whole number, got '$SHARDS'" >&2; exit 2 ;;
esac

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
GRASPBENCH_DIR="$(cd "$here/../.." && pwd)"
cd "$GRASPBENCH_DIR"

name="$(basename "$SWEEP" .ron)"
OUT="${OUT:-out/sweeps/$name}"
bin="${SWEEP_BIN:-${CARGO_TARGET_DIR:-target}/release/sweep}"
if [ ! -x "$bin" ]; then
  echo "submit.sh: no sweep binary at $bin; build it first: cargo build --release --bin sweep" >&2
  exit 2
fi

if [ "${SKIP_CHECK:-0}" != 1 ]; then
  # Validates every point (as each task would) and prints "<name>: <P> points, all valid".
  check="$("$bin" "$SWEEP" --check)"
  echo "$check"
  points="$(printf '%s\n' "$check" | sed -n 's/.*: \([0-9][0-9]*\) points, all valid$/\1/p')"
  if [ -n "$points" ] && [ "$SHARDS" -gt "$points" ]; then
    echo "submit.sh: warning: $SHARDS shards for $points points; $((SHARDS - points)) tasks will have nothing to do" >&2
  fi
fi

mkdir -p "$OUT/logs" "$OUT/bin"
OUT="$(cd "$OUT" && pwd)"
# Copy, then rename: a task still running the previous copy keeps its file.
cp "$bin" "$OUT/bin/.sweep.new"
mv -f "$OUT/bin/.sweep.new" "$OUT/bin/sweep"

export SWEEP SHARDS OUT GRASPBENCH_DIR
export SWEEP_BIN="$OUT/bin/sweep"
export SWEEP_ARGS="${SWEEP_ARGS:-}"

array_opts=(--array="0-$((SHARDS - 1))" --output="$OUT/logs/%x-%A_%a.log")
[ -n "${CPUS_PER_TASK:-}" ] && array_opts+=(--cpus-per-task="$CPUS_PER_TASK")
[ -n "${MEM:-}" ] && array_opts+=(--mem="$MEM")
[ -n "${TIME:-}" ] && array_opts+=(--time="$TIME")

# --parsable prints "<jobid>" or "<jobid>;<cluster>".
array_id="$(sbatch --parsable --export=ALL "${array_opts[@]}" "$@" "$here/sweep.sbatch")"
array_id="${array_id%%;*}"
echo "sweep array: job $array_id, $SHARDS tasks, shards in $OUT/shard-<i>-of-$SHARDS"

merge_id="$(sbatch --parsable --export=ALL --dependency="afterok:$array_id" --kill-on-invalid-dep=yes \
  --output="$OUT/logs/%x-%j.log" "$@" "$here/merge.sbatch")"
merge_id="${merge_id%%;*}"
echo "merge: job $merge_id, after all of $array_id succeed; table in $OUT/merged"
echo "logs: $OUT/logs/"
