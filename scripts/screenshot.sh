#!/usr/bin/env bash
# Renders docs/demo.png from sessions/demo.rrd with the stock Rerun viewer in headless mode on
# the software Vulkan driver (lavapipe). Installs what it needs: the viewer from PyPI
# (rerun-sdk 0.36.3, matching the SDK's minor version) into a venv under $HOME/.cache, and
# Debian's mesa-vulkan-drivers.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${PHYSV2A_RERUN_VENV:-$HOME/.cache/physv2a-rerun-venv}"
# The same persistent build as .ci/run (a bare `cargo run` would rebuild everything in ./target).
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/physv2a-target}"
if [ ! -x "$VENV/bin/rerun" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q "rerun-sdk==0.36.3"
fi
if [ ! -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json ]; then
  (apt-get install -y -q mesa-vulkan-drivers || (apt-get update -q && apt-get install -y -q mesa-vulkan-drivers)) >/dev/null
fi
[ -f sessions/demo.rrd ] || cargo run --release -- demo >/dev/null
"$VENV/bin/rerun" --headless --renderer vulkan --window-size 1600x900 --hide-welcome-screen \
  --screenshot-to docs/demo.png sessions/demo.rrd
echo "wrote docs/demo.png"
