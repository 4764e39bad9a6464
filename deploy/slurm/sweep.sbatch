#!/bin/bash
# One shard of a graspbench sweep per Slurm array task: task i of n runs
# `sweep $SWEEP --shard i/n --out $OUT/shard-i-of-n`.
#
# Normally submitted by deploy/slurm/submit.sh (which also queues the merge). By hand, from
# the repository root:
#
#   SWEEP=sweeps/cube_mu_force.ron sbatch --array=0-15 deploy/slurm/sweep.sbatch
#
# N, the number of shards, is the size of the array: --array=0-(N-1) (the line below is the
# default, N = 8; a --array on the command line overrides it). n is taken from
# SLURM_ARRAY_TASK_COUNT, or from SHARDS when set -- set SHARDS to rerun only some tasks,
# e.g. `SHARDS=16 sbatch --array=3,11 deploy/slurm/sweep.sbatch`.
#
# Environment (defaults in brackets):
#   SWEEP           sweep file or name in sweeps/            [sweeps/ci_tiny.ron]
#   OUT             output root, on a filesystem every node shares; relative paths are
#                   relative to GRASPBENCH_DIR               [out/sweeps/<file name>]
#   SHARDS          n                                        [SLURM_ARRAY_TASK_COUNT]
#   GRASPBENCH_DIR  repository root (working directory: scenarios/ and assets/ are read
#                   from it)                                 [the submission directory]
#   SWEEP_BIN       the sweep binary          [${CARGO_TARGET_DIR:-target}/release/sweep]
#   SWEEP_ARGS      extra sweep options, e.g. "--reports" or "--restart"        [none]
#   MAX_REQUEUES    self-requeues before giving up                              [10]
#
# Resuming: each shard's journal (points.jsonl) keeps finished points, so a task that is
# requeued (preemption, node failure, `scontrol requeue`) or resubmitted with the same
# SWEEP/OUT/n runs only the points it is missing. Near the time limit (--signal below) the
# task stops the sweep and requeues itself.
#
#SBATCH --job-name=graspbench-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --signal=B:USR1@300
#SBATCH --output=graspbench-sweep-%A_%a.log

set -euo pipefail

die() {
  echo "sweep.sbatch: $*" >&2
  exit 2
}

GRASPBENCH_DIR="${GRASPBENCH_DIR:-${SLURM_SUBMIT_DIR:-$PWD}}"
cd "$GRASPBENCH_DIR" || die "cannot enter GRASPBENCH_DIR=$GRASPBENCH_DIR"
[ -d scenarios ] || die "$GRASPBENCH_DIR is not the graspbench repository root (no scenarios/)"

SWEEP="${SWEEP:-sweeps/ci_tiny.ron}"
name="$(basename "$SWEEP" .ron)"
OUT="${OUT:-out/sweeps/$name}"
SWEEP_BIN="${SWEEP_BIN:-${CARGO_TARGET_DIR:-target}/release/sweep}"
MAX_REQUEUES="${MAX_REQUEUES:-10}"
read -r -a extra <<<"${SWEEP_ARGS:-}"

[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || die "not an array task: submit with sbatch --array=0-<N-1>"
i="$SLURM_ARRAY_TASK_ID"
if [ -n "${SHARDS:-}" ]; then
  n="$SHARDS"
else
  n="${SLURM_ARRAY_TASK_COUNT:?no SLURM_ARRAY_TASK_COUNT (old Slurm?): set SHARDS=<N>}"
  lo="${SLURM_ARRAY_TASK_MIN:-0}"
  hi="${SLURM_ARRAY_TASK_MAX:-$((n - 1))}"
  # Without SHARDS, the array must be exactly 0..n-1 (not a subset, no step).
  if [ "$lo" != 0 ] || [ "$hi" != "$((n - 1))" ]; then
    die "array is not 0-$((n - 1)) (min $lo, max $hi, $n tasks); set SHARDS=<N>"
  fi
fi
[ "$i" -lt "$n" ] || die "task $i is outside shards 0..$((n - 1))"
[ -x "$SWEEP_BIN" ] || die "no sweep binary at $SWEEP_BIN (cargo build --release --bin sweep)"

dir="$OUT/shard-$i-of-$n"
jobs="${SLURM_CPUS_PER_TASK:-$(nproc)}"
task="${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
echo "$(date -Is) task $task on $(hostname): shard $i/$n of $SWEEP, $jobs threads, out $dir (restart ${SLURM_RESTART_COUNT:-0})"

pid=""
# shellcheck disable=SC2317 # called by the trap
requeue() {
  echo "$(date -Is) time limit near: stopping shard $i/$n"
  if [ -n "$pid" ]; then
    kill -TERM "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  fi
  if [ "${SLURM_RESTART_COUNT:-0}" -ge "$MAX_REQUEUES" ]; then
    echo "requeued ${SLURM_RESTART_COUNT:-0} times already (MAX_REQUEUES=$MAX_REQUEUES); giving up" >&2
    exit 1
  fi
  echo "requeueing $task; the journal in $dir resumes it"
  scontrol requeue "$task"
  exit 0
}
trap requeue USR1

# In the background so that the trap runs as soon as the signal comes (bash runs traps
# between commands; `wait` returns on a signal).
"$SWEEP_BIN" "$SWEEP" --shard "$i/$n" --out "$dir" --jobs "$jobs" --quiet ${extra[@]+"${extra[@]}"} &
pid=$!
rc=0
wait "$pid" || rc=$?
case "$rc" in
  0) echo "$(date -Is) shard $i/$n done" ;;
  2) echo "bad input (sweep file, base scenario, a point, or a journal of another sweep or shard in $dir: use another OUT or SWEEP_ARGS=--restart)" >&2 ;;
  *) echo "shard $i/$n failed with exit code $rc; resubmit to resume" >&2 ;;
esac
exit "$rc"
