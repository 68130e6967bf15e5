#!/usr/bin/env bash
# README "Screening many scenes", the side-by-side throughput: two builds of physv2a (NEW, OLD)
# alternated R times (default 3) on N generated scenes (default 1000, the four tasks in turn,
# 50 candidates × 100 frames), `screen` with M2 and M3 on 1 and 2 threads; prints each
# configuration's median wall seconds, scenes/s and peak RSS. With ICOUNT=1, also the
# instructions (valgrind's callgrind) of a 1-thread M2 screen of 40 scenes (10 per task) for
# each build, which the VM's drifting clock does not move. With PY=…/bin/python (a venv with
# pyarrow), also whether the two builds' M2 and M3 tables are equal row for row (every column
# but elapsed_ms; with TOL=x, floats within x·max(1, |old|) count as equal, as in
# scripts/run_ab.sh).
# Usage: scripts/screen_ab.sh NEW_BINARY OLD_BINARY
set -euo pipefail
cd "$(dirname "$0")/.."
new=${1:?usage: scripts/screen_ab.sh NEW_BINARY OLD_BINARY}
old=${2:?usage: scripts/screen_ab.sh NEW_BINARY OLD_BINARY}
N="${N:-1000}"
R="${R:-3}"
W="$(mktemp -d)"
trap 'rm -rf "$W"' EXIT
"$new" scene synth --task all --count "$N" --out "$W/scenes" >/dev/null
for _ in $(seq "$R"); do
  for m in m2 m3; do
    for t in 1 2; do
      for b in new old; do
        bin=$new; [ "$b" = old ] && bin=$old
        /usr/bin/time -f "%e %M" -o "$W/time" "$bin" --threads "$t" screen "$W/scenes" --method "$m" --out "$W/$b-$m.parquet" --force 2>/dev/null
        echo "$b $m $t $(cat "$W/time")" >> "$W/runs"
      done
    done
  done
done
python3 - "$W/runs" "$N" <<'PY'
import statistics, sys
rows = {}
for line in open(sys.argv[1]):
    b, m, t, s, k = line.split()
    rows.setdefault((m, t, b), []).append((float(s), int(k)))
n = int(sys.argv[2])
for (m, t, b), v in sorted(rows.items()):
    s = statistics.median(x for x, _ in v)
    k = statistics.median(x for _, x in v)
    print(f"{b:3s} {m} threads={t}: {s:.2f} s median of {len(v)} ({' '.join(f'{x:.2f}' for x, _ in v)}) = {n / s:.1f} scenes/s; peak RSS {k / 1024:.0f} MiB")
PY
if [ -n "${PY:-}" ]; then
  for m in m2 m3; do
    "$PY" - "$W/new-$m.parquet" "$W/old-$m.parquet" "$m" <<'PY'
import os, sys
import pyarrow.parquet as pq
sys.path.insert(0, "scripts")
from tolerance import compare
tol = float(os.environ.get("TOL", "0"))
same = lambda x, y: not compare(x, y, tol)[1]
a, b = (pq.read_table(p).drop_columns(["elapsed_ms"]).to_pylist() for p in sys.argv[1:3])
cols = {}
for x, y in zip(a, b):
    for k in x:
        if not same(x[k], y.get(k)):
            cols[k] = cols.get(k, 0) + 1
diff = sum(not same(x, y) for x, y in zip(a, b)) + abs(len(a) - len(b))
within = f" beyond {tol:g}" if tol else ""
print(f"{sys.argv[3]}: {len(a)} rows, {diff} differ{within}" + (f" (columns: {cols})" if cols else ""))
PY
  done
fi
if [ "${ICOUNT:-0}" = 1 ]; then
  # valgrind is Debian's package (installed if missing, as scripts/gate_instructions.sh does).
  command -v valgrind >/dev/null || (apt-get install -y -q valgrind || (apt-get update -q && apt-get install -y -q valgrind)) >/dev/null
  "$new" scene synth --task all --count 40 --out "$W/s40" >/dev/null
  for b in new old; do
    bin=$new; [ "$b" = old ] && bin=$old
    valgrind --tool=callgrind --callgrind-out-file="$W/cg.out" "$bin" --threads 1 screen "$W/s40" --method m2 --out "$W/cg.parquet" --force 2>"$W/cg.log" >/dev/null
    echo "$b: $(grep -o 'Collected : [0-9]*' "$W/cg.log" | awk '{print $3}') instructions (40 scenes, m2, 1 thread)"
  done
fi
