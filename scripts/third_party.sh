#!/usr/bin/env bash
# The README's "Your robot" table: five unedited arms from PyPI's example-robot-data (installed
# into a venv under the cache, as scripts/test does), each through the whole pipeline with its
# tool: `qgmm train` (200,000 samples, timed), `scene synth --robot` for the tray and bowl tasks
# (seed 3), `run --method m3 --record` (timed, survivors printed), and a screenshot of the tray
# recording in the stock Rerun viewer (docs/robot_<name>.png; scripts/screenshot.sh's viewer).
# Usage: scripts/third_party.sh [OUTDIR]   (default: sessions/third_party)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/physv2a-target}"
OUT="${1:-sessions/third_party}"
mkdir -p "$OUT"
ERD_VENV="${PHYSV2A_ERD_VENV:-$HOME/.cache/physv2a-erd-venv}"
if ! "$ERD_VENV/bin/python" -c "import importlib.metadata as m; m.version('example-robot-data')" 2>/dev/null; then
  python3 -m venv "$ERD_VENV" && "$ERD_VENV/bin/pip" install -q "example-robot-data==6.0.0"
fi
R="$("$ERD_VENV/bin/python" -c "import glob, sys; print(glob.glob(sys.prefix + '/lib/python3*/site-packages/cmeel.prefix/share/example-robot-data/robots')[0])")"
VIEWER="${PHYSV2A_RERUN_VENV:-$HOME/.cache/physv2a-rerun-venv}/bin/rerun"
cargo build --release -q
B="$CARGO_TARGET_DIR/release/physv2a"
now() { date +%s.%N; }
arm() {
  local name=$1 urdf=$R/$2; shift 2
  local t0 t1
  t0=$(now)
  "$B" qgmm train --robot "$urdf" "$@" --samples 200000 --out "$OUT/$name.qgmm.json" >/dev/null 2>&1
  t1=$(now)
  printf '{"qgmm_model": "%s"}' "$OUT/$name.qgmm.json" > "$OUT/$name.settings.json"
  for task in tray bowl; do
    "$B" scene synth --task "$task" --robot "$urdf" "$@" --seed 3 --out "$OUT/${name}_$task.json" >/dev/null
    local r0 r1 line
    r0=$(now)
    line=$("$B" run "$OUT/${name}_$task.json" --settings "$OUT/$name.settings.json" --method m3 \
      --package-path "$R" --record "$OUT/${name}_$task.rrd" 2>/dev/null | grep '^funnel' || true)
    r1=$(now)
    printf '%s\t%s\ttrain %.1f s\trun %.2f s\t%s\trrd %s kB\n' "$name" "$task" \
      "$(awk "BEGIN{print $t1 - $t0}")" "$(awk "BEGIN{print $r1 - $r0}")" "$line" \
      "$(( $(stat -c %s "$OUT/${name}_$task.rrd") / 1024 ))"
  done
  if [ -x "$VIEWER" ]; then
    "$VIEWER" --headless --renderer vulkan --window-size 1600x900 --hide-welcome-screen \
      --screenshot-to "docs/robot_$name.png" "$OUT/${name}_tray.rrd" >/dev/null 2>&1 || true
    # Half size (the viewer renders at 2x): what the README shows, at a tenth of the bytes.
    python3 -c "from PIL import Image; im = Image.open('docs/robot_$name.png').convert('RGB'); im.resize((im.width // 2, im.height // 2), Image.LANCZOS).save('docs/robot_$name.png', optimize=True)" 2>/dev/null || true
  fi
}
arm xarm7 xarm_description/urdf/xarm7.urdf
arm ur5 ur_description/urdf/ur5_robot.urdf --tip tool0
arm panda panda_description/urdf/panda.urdf --tip panda_hand --tcp-offset 0,0,0.1034,0,0,0,1
arm kinova kinova_description/robots/kinova.urdf --tip j2s6s200_end_effector
arm z1 z1_description/urdf/z1.urdf --tip gripperStator --tcp-offset 0.12,0,0,0,0.7071068,0,0.7071068
