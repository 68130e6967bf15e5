#!/usr/bin/env bash
# The README's planning-scene cost: the collision stage's time (ms, summed over the candidates
# that reach it) and the whole run (`timings_ms.total`) of `run SCENE --threads 1 --json`,
# medians of 7 runs alternated between the binaries and settings given, plus the swept check's
# configurations per segment (median, 99th percentile, worst) from the trace.
# Usage: scripts/swept_bench.sh BINARY [OLD_BINARY]
#   BINARY on the shipped demo (with its furniture) with `collision.swept` on and off, and on
#   the demo without obstacles (collision.obstacles: false); OLD_BINARY (a build of an older
#   commit), when given, on that commit's demo scene file from git (`git show REV:...`, set REV).
set -euo pipefail
cd "$(dirname "$0")/.."
new=${1:?usage: scripts/swept_bench.sh BINARY [OLD_BINARY]}
old=${2:-}
D="$(mktemp -d)"
trap 'rm -rf "$D"' EXIT
echo '{}' > "$D/on.json"
echo '{"collision":{"swept":false}}' > "$D/off.json"
echo '{"collision":{"swept":false,"obstacles":false}}' > "$D/bare.json"
runs=("$new|assets/scenes/demo.json|$D/on.json|swept on"
      "$new|assets/scenes/demo.json|$D/off.json|swept off"
      "$new|assets/scenes/demo.json|$D/bare.json|no obstacles, swept off")
if [ -n "$old" ]; then
  git show "${REV:-HEAD~1}:assets/scenes/demo.json" > "$D/old_demo.json"
  runs+=("$old|$D/old_demo.json||old binary, its demo")
  runs+=("$new|$D/old_demo.json|$D/on.json|new binary, old demo, swept on")
fi
for r in 1 2 3 4 5 6 7; do
  for spec in "${runs[@]}"; do
    IFS='|' read -r bin scene settings label <<<"$spec"
    args=(run "$scene" --threads 1 --json)
    [ -n "$settings" ] && args+=(--settings "$settings")
    "$bin" "${args[@]}" | python3 -c "import json, sys; t = json.load(sys.stdin)['timings_ms']; print('$label', t['collision'], t['total'])" >> "$D/times"
  done
done
python3 - "$D/times" <<'PY'
import statistics, sys
rows = {}
for line in open(sys.argv[1]):
    *label, c, t = line.split()
    rows.setdefault(" ".join(label), []).append((float(c), float(t)))
for label, v in rows.items():
    print(f"{label:34s} collision {statistics.median(c for c, _ in v):7.2f} ms   run {statistics.median(t for _, t in v):7.2f} ms")
PY
"$new" run assets/scenes/demo.json --threads 1 --trace "$D/t.json" --json >/dev/null
python3 - "$D/t.json" <<'PY'
import json, statistics, sys
t = json.load(open(sys.argv[1]))
ev = sorted(n for c in t["candidates"] for n in ((c.get("collision") or {}).get("swept_evaluations") or []))
wp = sum(len((c.get("collision") or {}).get("distance") or []) for c in t["candidates"])
print(f"swept: {len(ev)} segments of {wp} checked waypoints; configurations per segment median {statistics.median(ev)}, p99 {ev[int(0.99 * (len(ev) - 1))]}, worst {ev[-1]}")
PY
