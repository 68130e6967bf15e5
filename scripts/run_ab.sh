#!/usr/bin/env bash
# Whether two builds of physv2a (NEW, OLD) plan the same: `run --json --all-stages` on the 5
# shipped scenes and on 16 generated ones at 30 fps (both robots; tray, bowl, peg, book; seeds 1
# and 3), at the video's timing and under `timing.mode: retime`, compared as JSON with every
# timing (`timings*`, `elapsed*` keys) left out. Prints one line per run and the count that
# differ; exits 1 when any does. With TOL=x (e.g. TOL=1e-6) numbers that differ by at most
# x·max(1, |old|) count as the same (a change of rounding, such as another start of an
# iterative query), and each run prints its largest such difference and the first paths
# that differ beyond it; everything else (verdicts, ids, counts, names) must be equal.
# Usage: [TOL=x] scripts/run_ab.sh NEW_BINARY OLD_BINARY
set -euo pipefail
cd "$(dirname "$0")/.."
new=${1:?usage: scripts/run_ab.sh NEW_BINARY OLD_BINARY}
old=${2:?usage: scripts/run_ab.sh NEW_BINARY OLD_BINARY}
W="$(mktemp -d)"
trap 'rm -rf "$W"' EXIT
echo '{}' > "$W/video.json"
echo '{"timing": {"mode": "retime"}}' > "$W/retime.json"
for r in panda rm75; do
  for t in tray bowl peg book; do
    for s in 1 3; do
      "$new" scene synth --task "$t" --seed "$s" --robot "$r" --fps 30 --out "$W/$r-$t-$s.json" >/dev/null
    done
  done
done
python3 - "$new" "$old" "$W" assets/scenes/*.json <<'PY'
import glob, json, subprocess, sys
new, old, w, shipped = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if "timings" not in k and "elapsed" not in k}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o
def plan(binary, scene, settings):
    r = subprocess.run([binary, "run", scene, "--settings", settings, "--json", "--all-stages"],
                       capture_output=True, text=True)
    return strip(json.loads(r.stdout)) if r.stdout.strip() else ("error", r.returncode, r.stderr)
import os
sys.path.insert(0, "scripts")
from tolerance import compare
tol = float(os.environ.get("TOL", "0"))
generated = sorted(glob.glob(f"{w}/*-*-*.json"))
differ = 0
for settings in ("video", "retime"):
    for scene in shipped + generated:
        a, b = plan(new, scene, f"{w}/{settings}.json"), plan(old, scene, f"{w}/{settings}.json")
        largest, out = compare(a, b, tol) if tol > 0 else (0.0, [])
        same = not out if tol > 0 else a == b
        differ += not same
        name = scene.rsplit('/', 1)[-1]
        note = f" (largest difference within tolerance {largest:.3g})" if tol > 0 else ""
        print(f"{settings} {name}: {'same' if same else 'DIFFERS'}{note}")
        for line in out[:5]:
            print(f"    {line}")
print(f"{differ} of {2 * (len(shipped) + len(generated))} runs differ")
sys.exit(1 if differ else 0)
PY
