#!/usr/bin/env bash
# Checks recordings with independent readers (tests/recordings/check.py) in a pinned venv.
#   .ci/check_recordings.sh DIR...              check every .mcap/.rrd under DIR
#   .ci/check_recordings.sh compare RUN_A RUN_B compare two runs
#   .ci/check_recordings.sh selftest F.mcap     broken copies of a good file must be rejected
# The venv lives in $GRASPBENCH_VENV (default ~/.cache/graspbench-venv/.venv-ci) and is reused;
# pip runs again only when tests/recordings/requirements.txt changes.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
req="$root/tests/recordings/requirements.txt"
venv="${GRASPBENCH_VENV:-$HOME/.cache/graspbench-venv/.venv-ci}"
if [ ! -x "$venv/bin/python" ]; then
  mkdir -p "$(dirname "$venv")"
  python3 -m venv "$venv"
fi
stamp="$venv/.graspbench-requirements.sha256"
want="$(sha256sum "$req" | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"
  echo "$want" > "$stamp"
fi
if [ "${1:-}" = "compare" ] || [ "${1:-}" = "selftest" ]; then
  exec "$venv/bin/python" "$root/tests/recordings/check.py" "$@"
fi
exec "$venv/bin/python" "$root/tests/recordings/check.py" check "$@"
