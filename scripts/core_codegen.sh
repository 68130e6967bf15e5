#!/usr/bin/env bash
# Does the core's machine code depend on the presentation crates? Builds a core bench binary
# twice — for the core crate alone (`cargo bench -p physv2a-core`) and as CI builds it (the
# whole workspace, `cargo bench --workspace`) — and compares the disassembly of every
# `physv2a_core` function in the two (`objdump -d`, addresses and offsets normalised).
# Usage: scripts/core_codegen.sh [BENCH]   (default: kinematics; also plan, refine, ...)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/physv2a-target}"
bench="${1:-kinematics}"
exe() { cargo bench "$@" --bench "$bench" --no-run --message-format=json 2>/dev/null |
  python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == sys.argv[1]:
        print(m["executable"])' "$bench" | tail -1; }
alone="$(exe -p physv2a-core)"
whole="$(exe --workspace)"
python3 - "$alone" "$whole" <<'PY'
import re, subprocess, sys
from collections import defaultdict

def functions(binary):
    out = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-C", binary],
                         capture_output=True, text=True, check=True).stdout
    funcs, name, body = defaultdict(list), None, None
    for line in out.split("\n"):
        m = re.match(r"^[0-9a-f]+ <(.*)>:$", line)
        if m:
            name = m.group(1) if m.group(1).startswith("physv2a_core::") else None
            body = []
            if name:
                funcs[name].append(body)
        elif name and line.strip():
            ins = re.sub(r"^\s*[0-9a-f]+:\t", "", line)
            ins = re.sub(r"0x[0-9a-f]+", "X", ins)
            ins = re.sub(r"\b[0-9a-f]{4,}\b", "A", ins)
            body.append(re.sub(r"<[^>]*>", "", ins))
    return {k: sorted("\n".join(b) for b in v) for k, v in funcs.items()}

a, b = functions(sys.argv[1]), functions(sys.argv[2])
same = [n for n in a if n in b and a[n] == b[n]]
diff = [n for n in a if n in b and a[n] != b[n]]
only = sorted(set(a) ^ set(b))
print(f"{sys.argv[1]}\n{sys.argv[2]}")
print(f"physv2a_core functions: {len(a)} / {len(b)}; identical {len(same)}, different {len(diff)}, in one only {len(only)}")
for n in diff + only:
    print("  ", n)
sys.exit(1 if diff or only else 0)
PY
