#!/usr/bin/env bash
# Renders every shipped scenario's Rerun recording headless and checks the images are not blank
# (issue 19 item 3). Writes docs/figures/rerun_<scenario>.png (1200×750). Not part of CI: a
# software-rendered viewer takes 10–20 s per recording.
#
# Needs the Debian packages xvfb, mesa-vulkan-drivers, libgl1-mesa-dri (apt-get install -y …);
# installs rerun-sdk==0.36.3 and pillow into ~/.cache/graspbench-venv/.venv-shots.
# Facts behind the flags: docs/simulation-fidelity.md, "Looking at a recording headless".
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/graspbench-target}"
venv="$HOME/.cache/graspbench-venv/.venv-shots"
if [ ! -x "$venv/bin/rerun" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "rerun-sdk==0.36.3" "pillow==11.3.0"
fi
export XDG_RUNTIME_DIR="$(mktemp -d)"; chmod 700 "$XDG_RUNTIME_DIR"
display=":97"
Xvfb "$display" -screen 0 1600x1000x24 -extension Composite >/dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true' EXIT
sleep 2
out="$(mktemp -d)"
cargo build --release --quiet --bin scenario
for f in scenarios/*.ron; do
  name="$(basename "$f" .ron)"
  "$CARGO_TARGET_DIR/release/scenario" "$name" --quick --out "$out/$name" >/dev/null
  rm -rf "$HOME/.local/share/rerun"
  # The viewer exits non-zero after saving (a known panic on exit in 0.36.3): check the file.
  DISPLAY="$display" timeout 180 "$venv/bin/rerun" --renderer vulkan --window-size 1600x1000 \
    --screenshot-to "$out/$name.png" "$out/$name/$name.rrd" >"$out/$name.log" 2>&1 || true
  "$venv/bin/python" - "$out/$name.png" "docs/figures/rerun_$name.png" <<'PY'
import sys
from PIL import Image, ImageStat
src, dst = sys.argv[1], sys.argv[2]
im = Image.open(src).convert("RGB")
# Not blank: the 3D view (left half, below the tab strip) has real contrast.
w, h = im.size
scene = im.crop((int(0.13 * w), int(0.06 * h), int(0.53 * w), int(0.74 * h)))
sd = sum(ImageStat.Stat(scene).stddev) / 3
if sd < 10:
    sys.exit(f"{src}: the scene view is blank (pixel std {sd:.1f})")
im.resize((1200, 750), Image.LANCZOS).save(dst, optimize=True)
print(f"{dst}: scene pixel std {sd:.1f}")
PY
done
