#!/usr/bin/env python3
"""Independent check of the robot-obstacle distances (README "Scene format", schema 3) with
coal (the maintained successor of hpp-fcl, PyPI `coal`): a seeded scene of primitive obstacles
(boxes, spheres, cylinders, capsules) around a shipped robot, seeded random configurations, and
every pair `robot collide --scene` reports against an obstacle at positive distance compared
with coal's distance between the same two shapes.

    python3 -m venv ~/.cache/physv2a-coal-venv && ~/.cache/physv2a-coal-venv/bin/pip install coal numpy
    ~/.cache/physv2a-coal-venv/bin/python scripts/obstacle_check.py PHYSV2A_BINARY rm75|panda [N=100]

Prints, per shape pair, the number of pairs and the largest |ours - coal|; exits 1 when one
exceeds 1e-6 m. Not run by CI (coal is not a project dependency)."""
import json
import math
import random
import subprocess
import sys
import tempfile

import coal
import numpy as np

LIMITS = {
    "rm75": [(-3.106, 3.106), (-2.2689, 2.2689), (-3.106, 3.106), (-2.356, 2.356),
             (-3.106, 3.106), (-2.234, 2.234), (-6.28, 6.28)],
    "panda": [(-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698),
              (-2.8973, 2.8973), (-0.0175, 3.7525), (-2.8973, 2.8973)],
}


def quat_to_rot(x, y, z, w):
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def shape(kind, g):
    if kind == "sphere":
        return coal.Sphere(g["radius"])
    if kind == "capsule":
        return coal.Capsule(g["radius"], g["length"])
    if kind == "cylinder":
        return coal.Cylinder(g["radius"], g["length"])
    if kind == "box":
        return coal.Box(*g["size"])
    raise ValueError(kind)


def transform(pos, quat):
    return coal.Transform3s(quat_to_rot(*quat), np.array(pos, dtype=float))


def random_obstacles(rng):
    out = []
    for i in range(12):
        kind = ["box", "sphere", "cylinder", "capsule"][i % 4]
        r, a = rng.uniform(0.25, 0.8), rng.uniform(-math.pi, math.pi)
        pos = [r * math.cos(a), r * math.sin(a), rng.uniform(0.05, 0.9)]
        q = [rng.gauss(0, 1) for _ in range(4)]
        n = math.sqrt(sum(v * v for v in q))
        q = [v / n for v in q]
        o = {"id": f"{kind}{i}", "shape": kind,
             "pose": {"position": pos, "quaternion_xyzw": q}}
        if kind == "box":
            o["size_m"] = [rng.uniform(0.02, 0.3) for _ in range(3)]
        else:
            o["radius_m"] = rng.uniform(0.02, 0.1)
            if kind != "sphere":
                o["length_m"] = rng.uniform(0.05, 0.4)
        out.append(o)
    return out


def obstacle_geometry(o):
    k = o["shape"]
    if k == "box":
        return {"size": o["size_m"]}
    g = {"radius": o["radius_m"]}
    if k != "sphere":
        g["length"] = o["length_m"]
    return g


def main():
    binary, robot = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 100
    rng = random.Random(11)
    obstacles = random_obstacles(rng)
    scene = {
        "schema_version": 3, "robot": {"name": robot},
        "trajectory": [{"t": 0.0, "pose": {"position": [0.4, 0, 0.1], "quaternion_xyzw": [0, 0, 0, 1]}},
                       {"t": 0.1, "pose": {"position": [0.4, 0, 0.1], "quaternion_xyzw": [0, 0, 0, 1]}}],
        "obstacles": obstacles,
    }
    by_id = {o["id"]: o for o in obstacles}
    worst, count = {}, {}
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(scene, f)
        path = f.name
    for _ in range(n):
        q = [rng.uniform(lo, hi) for lo, hi in LIMITS[robot]]
        out = subprocess.run(
            [binary, "robot", "collide", robot, "--scene", path,
             "--q=" + ",".join("%.17g" % v for v in q), "--json"],
            capture_output=True, text=True, check=True)
        v = json.loads(out.stdout)
        bodies = {b["label"]: b for b in v["bodies"]}
        for p in v["pairs"]:
            if not p["b"].startswith("obstacle:"):
                continue
            d = p["separation"]["distance"]
            if d <= 1e-4:
                continue
            b = bodies[p["a"]]
            o = by_id[p["b"][len("obstacle:"):]]
            if b["geometry"]["type"] not in ("sphere", "capsule", "cylinder", "box"):
                continue
            sa = shape(b["geometry"]["type"], b["geometry"])
            sb = shape(o["shape"], obstacle_geometry(o))
            ta = transform(b["position"], b["quaternion_xyzw"])
            tb = transform(o["pose"]["position"], o["pose"]["quaternion_xyzw"])
            res = coal.DistanceResult()
            req = coal.DistanceRequest()
            req.gjk_tolerance = 1e-12
            req.gjk_max_iterations = 1000
            coal.distance(sa, ta, sb, tb, req, res)
            key = "-".join(sorted([b["geometry"]["type"], o["shape"]]))
            worst[key] = max(worst.get(key, 0.0), abs(res.min_distance - d))
            count[key] = count.get(key, 0) + 1
    bad = False
    for k in sorted(worst):
        print(f"{robot} {k}: {count[k]} pairs, max |ours - coal| = {worst[k]:.2e} m")
        bad |= worst[k] > 1e-6
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
