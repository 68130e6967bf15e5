#!/usr/bin/env python3
"""Records the golden outputs the refactoring guard (tests/it/golden.rs) compares against.

Usage: scripts/golden.py BINARY [OUT_DIR]   (OUT_DIR defaults to tests/golden)

For every shipped scene under every method it stores `run SCENE --method M --json`; it also
stores the demo's session file (`demo`, run in a temporary directory) and an `eval` report
(`--trials 2`: report.json and report.md). Values that change from run to run are replaced
by `null` textually, keeping every other byte: stage timings (`timings_ms`), the
recording's hash (`rrd_sha256`, which covers the recorded timings) and creation times
(`created`). The Rust test applies
the same normalisation to the current binary's output and compares bytes.

Golden files are re-approved only on purpose, with the diff reviewed in its own commit.
"""
import os
import subprocess
import sys
import tempfile

KEYS = ("timings_ms", "rrd_sha256", "created")
SCENES = ("book", "bowl", "demo", "peg", "tray")
METHODS = ("m0", "m1", "m2", "m3", "no-smask")


def value_end(s, i):
    """Index just past the JSON value starting at s[i]."""
    c = s[i]
    if c in "{[":
        depth, in_str, esc = 0, False, False
        j = i
        while j < len(s):
            ch = s[j]
            if in_str:
                if esc:
                    esc = False
                elif ch == "\\":
                    esc = True
                elif ch == '"':
                    in_str = False
            elif ch == '"':
                in_str = True
            elif ch in "{[":
                depth += 1
            elif ch in "}]":
                depth -= 1
                if depth == 0:
                    return j + 1
            j += 1
        return j
    if c == '"':
        j, esc = i + 1, False
        while j < len(s):
            ch = s[j]
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                return j + 1
            j += 1
        return j
    j = i
    while j < len(s) and s[j] not in ",}]\n":
        j += 1
    return j


def normalise(s):
    for key in KEYS:
        pat = '"%s":' % key
        pos = 0
        while True:
            k = s.find(pat, pos)
            if k < 0:
                break
            i = k + len(pat)
            while i < len(s) and s[i] in " \t":
                i += 1
            if i >= len(s):
                break
            e = value_end(s, i)
            s = s[:i] + "null" + s[e:]
            pos = i + 4
    return s


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    binary = os.path.abspath(sys.argv[1])
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = os.path.abspath(sys.argv[2]) if len(sys.argv) > 2 else os.path.join(root, "tests", "golden")
    os.makedirs(os.path.join(out, "run"), exist_ok=True)
    env = dict(os.environ, RAYON_NUM_THREADS="2")
    for sc in SCENES:
        for m in METHODS:
            scene = os.path.join("assets", "scenes", sc + ".json")
            r = subprocess.run([binary, "run", scene, "--method", m, "--json"], cwd=root,
                               env=env, capture_output=True, text=True, check=True)
            with open(os.path.join(out, "run", "%s.%s.json" % (sc, m)), "w") as f:
                f.write(normalise(r.stdout))
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([binary, "demo"], cwd=d, env=env, capture_output=True, check=True)
        with open(os.path.join(d, "sessions", "demo.session.json")) as f:
            text = f.read()
        with open(os.path.join(out, "demo.session.json"), "w") as f:
            f.write(normalise(text))
        ev = os.path.join(d, "eval")
        subprocess.run([binary, "eval", "--trials", "2", "--out", ev], cwd=root, env=env,
                       capture_output=True, check=True)
        for name in ("report.json", "report.md"):
            with open(os.path.join(ev, name)) as f:
                text = f.read()
            with open(os.path.join(out, "eval." + name), "w") as f:
                f.write(normalise(text))


if __name__ == "__main__":
    main()
