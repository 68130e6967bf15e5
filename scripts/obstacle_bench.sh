#!/usr/bin/env bash
# The README's obstacle cost: the demo scene with 12 primitive obstacles around the robot (added
# with `scene add-obstacle`, away from its task), against the demo as shipped; prints the median
# over 7 runs of the collision stage's time (ms, summed over the candidates that reach it).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/physv2a-target}"
cargo build --release -q
B="$CARGO_TARGET_DIR/release/physv2a"
D="$(mktemp -d)"
trap 'rm -rf "$D"' EXIT
cp assets/scenes/demo.json "$D/with.json"
for i in $(seq 0 11); do
  read -r x y < <(python3 -c "import math; a = 2 * math.pi * $i / 12 + 0.4; print(f'{1.05 * math.cos(a):.4f} {1.05 * math.sin(a):.4f}')")
  case $((i % 4)) in
    0) shape=(--box 0.2,0.2,0.6) ;;
    1) shape=(--cylinder 0.08,0.5) ;;
    2) shape=(--sphere 0.08) ;;
    3) shape=(--capsule 0.08,0.5) ;;
  esac
  "$B" scene add-obstacle "$D/with.json" --out "$D/with.json" --id "o$i" "${shape[@]}" --pose "$x,$y,0.3,0,0,0,1" >/dev/null
done
for f in assets/scenes/demo.json "$D/with.json"; do
  for r in 1 2 3 4 5 6 7; do "$B" run "$f" --json; done |
    python3 -c "import json, statistics, sys; v = [json.loads(l)['timings_ms']['collision'] for l in sys.stdin]; print('$(basename "$f")', 'collision stage median', round(statistics.median(v), 2), 'ms')"
done
