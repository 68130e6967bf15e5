#!/usr/bin/env bash
# Instructions the gate executes on a scene (default: the demo; further arguments go to `run`,
# e.g. `--settings FILE`), counted by callgrind on one
# thread: repeatable to the instruction for the same binary and inputs, whatever else this
# machine is doing (wall-clock benchmarks on this VM vary by ±25 %). Prints the inclusive count
# of `gate::evaluate` (every candidate, every stage) and of its main parts (the IK attempt, FK,
# the collision stage: `CollisionContext::evaluate`, swept checks included;
# the eigenvalues and RNEA appear under their AVX versions' names where the CPU has AVX).
# Needs valgrind (Debian's package; installed if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/physv2a-target}"
command -v valgrind >/dev/null || (apt-get install -y -q valgrind || (apt-get update -q && apt-get install -y -q valgrind)) >/dev/null
cargo build --release -q
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$out" \
  "$CARGO_TARGET_DIR/release/physv2a" run "${1:-assets/scenes/demo.json}" "${@:2}" --threads 1 >/dev/null 2>&1
callgrind_annotate --inclusive=yes "$out" 2>/dev/null |
  grep -E "gate::evaluate |solve_sequence |ik::attempt|kinematics::fk_chain|sym6::eigenvalues|qgmm_stage |gate::stage_dynamics |CollisionContext::evaluate |retime::topp_ra " |
  sed -E 's/ *\[.*\]$//'
