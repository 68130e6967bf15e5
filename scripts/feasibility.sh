#!/usr/bin/env bash
# The README's per-task feasibility figure: of the synthetic scenes of seeds FIRST..LAST (default
# 100..119), how many per task have at least one candidate passing the gate (`run --json`, M2,
# the funnel's last count).
# Usage: scripts/feasibility.sh BINARY [FIRST LAST]
set -euo pipefail
bin=${1:?usage: scripts/feasibility.sh BINARY [FIRST LAST]}
first=${2:-100}
last=${3:-119}
D="$(mktemp -d)"
trap 'rm -rf "$D"' EXIT
for task in book bowl peg tray; do
  n=0
  for s in $(seq "$first" "$last"); do
    "$bin" scene synth --task "$task" --seed "$s" --out "$D/s.json" >/dev/null
    k=$("$bin" run "$D/s.json" --json | python3 -c 'import json, sys; print(json.load(sys.stdin)["funnel"][-1]["remaining"])')
    [ "$k" -gt 0 ] && n=$((n + 1))
  done
  echo "$task: $n of $((last - first + 1)) scenes with a survivor"
done
