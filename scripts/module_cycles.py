#!/usr/bin/env python3
"""Lists the `use` edges between the modules of every workspace crate and reports cycles.

Usage: scripts/module_cycles.py [--edges] [--depth N]

A module is a file's module path (`crates/core/src/plan/gate.rs` → `core::plan::gate`;
`mod.rs` and `lib.rs` name their folder). An edge A → B is any path in A's code (outside
comments) that names module B: `crate::b::…`, `super::…` resolved against A, or another
workspace crate's `physv2a_x::…`. Edges are collapsed to `--depth` path components below the
crate (default 1: top-level modules such as `plan`, `smask`, `robot`; 2 adds `robot::model`…),
a module's edges to its own descendants or ancestors are not counted (a parent declares its
children, a child may read its parent's items only through this rule being broken, which
`--depth` above the parent shows), and the strongly connected components with more than one
node are printed. Exit code 1 when a cycle is found.
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CRATES = {"physv2a": os.path.join(ROOT, "src")}
for c in sorted(os.listdir(os.path.join(ROOT, "crates"))):
    CRATES["physv2a_" + c] = os.path.join(ROOT, "crates", c, "src")

PATH_RE = re.compile(r"\b(crate|super|self|physv2a_[a-z]+)((?:::[A-Za-z_][A-Za-z0-9_]*)+)")
GROUP_RE = re.compile(r"\b(crate|super|physv2a_[a-z]+)((?:::[A-Za-z_][A-Za-z0-9_]*)*)::\{([^{}]*)\}")


def module_of(crate, src, path):
    rel = os.path.relpath(path, src)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib", "main"):
        rel = rel[:-1]
    return (crate,) + tuple(rel)


def modules(crate, src):
    out = {}
    for d, _, files in os.walk(src):
        for f in files:
            if f.endswith(".rs"):
                p = os.path.join(d, f)
                out[module_of(crate, src, p)] = p
    return out


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(l.split("//", 1)[0] for l in text.split("\n"))


REEXPORT_RE = re.compile(r"^\s*pub use ([A-Za-z_:]+?)(?:::\{([^{}]*)\}|::([A-Za-z_][A-Za-z0-9_]*)(?: as ([A-Za-z_][A-Za-z0-9_]*))?);", re.M)


def reexports(known):
    """(module, name) → (head, rest) of what `pub use` re-exports under that name."""
    out = {}
    for mod, path in known.items():
        text = strip_comments(open(path, encoding="utf-8").read())
        for m in REEXPORT_RE.finditer(text):
            base = m.group(1)
            items = [m.group(3)] if m.group(3) else [i.strip() for i in m.group(2).split(",")]
            for item in items:
                if not item:
                    continue
                src, _, alias = item.partition(" as ")
                name = (alias or m.group(4) or src).strip()
                full = base + "::" + src.strip()
                head, _, rest = full.partition("::")
                if head not in ("crate", "super", "self") and not head.startswith("physv2a_"):
                    head, rest = "self", full
                out[(mod, name)] = (head, "::" + rest)
    return out


REEXPORTS = {}


def resolve(mod, head, rest, known, hops=0):
    """The module that defines what `head::rest` names from module `mod` (following `pub use`
    re-exports)."""
    parts = [p for p in rest.split("::") if p]
    if head == "crate":
        base = (mod[0],)
    elif head == "super":
        base = mod[:-1]
        while parts and parts[0] == "super":
            base, parts = base[:-1], parts[1:]
    elif head == "self":
        base = mod
    else:
        base = (head,)
    best = None
    cand = base
    if cand in known:
        best = cand
    used = 0
    for p in parts:
        cand = cand + (p,)
        if cand in known:
            best, used = cand, used + 1
        else:
            break
    if best is not None and used < len(parts) and hops < 8:
        key = (best, parts[used])
        if key in REEXPORTS:
            h, r = REEXPORTS[key]
            tail = "".join("::" + p for p in parts[used + 1 :])
            again = resolve(best, h, r + tail, known, hops + 1)
            if again is not None:
                return again
    return best


def main():
    depth = 1
    show = "--edges" in sys.argv
    if "--depth" in sys.argv:
        depth = int(sys.argv[sys.argv.index("--depth") + 1])
    known = {}
    for crate, src in CRATES.items():
        known.update(modules(crate, src))
    REEXPORTS.update(reexports(known))
    edges = set()
    for mod, path in known.items():
        text = strip_comments(open(path, encoding="utf-8").read())
        refs = []
        for m in GROUP_RE.finditer(text):
            for item in m.group(3).split(","):
                item = item.strip().split(" as ")[0]
                if item and item != "self":
                    refs.append((m.group(1), m.group(2) + "::" + item.replace(" ", "")))
                elif item == "self":
                    refs.append((m.group(1), m.group(2)))
        for m in PATH_RE.finditer(text):
            refs.append((m.group(1), m.group(2)))
        for head, rest in refs:
            target = resolve(mod, head, rest, known)
            if target is None:
                continue
            a, b = mod[: depth + 1], target[: depth + 1]
            if a == b or a[: len(b)] == b or b[: len(a)] == a:
                continue
            edges.add((a, b))
    name = lambda m: "::".join(m)
    if show:
        for a, b in sorted(edges):
            print(f"{name(a)} -> {name(b)}")
    # Tarjan's strongly connected components.
    graph = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index, low, stack, on, sccs, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    print(f"{len(known)} modules, {len(edges)} edges at depth {depth}")
    for c in sccs:
        print("cycle:", " <-> ".join(name(m) for m in c))
        for a in c:
            for b in sorted(graph[a]):
                if b in c:
                    print(f"   {name(a)} -> {name(b)}")
    if not sccs:
        print("no cycles")
    sys.exit(1 if sccs else 0)


if __name__ == "__main__":
    main()
