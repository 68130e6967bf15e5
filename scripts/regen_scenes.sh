#!/usr/bin/env bash
# Regenerates the shipped scenes under assets/scenes from the synthetic generator
# (`physv2a scene synth`): book seed 3, bowl seed 2, peg seed 2, tray seed 4, and the demo (the
# tray scene, seed 4, with the id demo-tray-seed4).
# Usage: scripts/regen_scenes.sh BINARY
set -euo pipefail
bin=${1:?usage: scripts/regen_scenes.sh BINARY}
cd "$(dirname "$0")/.."
for spec in book:3 bowl:2 peg:2 tray:4; do
  task=${spec%%:*}; seed=${spec##*:}
  "$bin" scene synth --task "$task" --seed "$seed" --out "assets/scenes/$task.json" >/dev/null
done
python3 - <<'PY'
import json
scene = json.load(open("assets/scenes/tray.json"))
scene["id"] = "demo-tray-seed4"
with open("assets/scenes/demo.json.tmp", "w") as f:
    json.dump(scene, f, indent=2)
    f.write("\n")
PY
mv assets/scenes/demo.json.tmp assets/scenes/demo.json
