#!/usr/bin/env python3
"""Independent check of the point-cloud obstacles (README "Point clouds") with coal's OcTree
(octomap under it, PyPI `coal`): a seeded cloud of blobs and a thin wall in free space, written
as a binary PLY in a rotated camera frame, added to a scene with `scene add-obstacle
--point-cloud`; at seeded random configurations every body–cloud pair `robot collide --scene`
reports at positive distance is compared with coal's distance from the same body to
`coal.makeOctree(points in the cloud frame, voxel)`.

    python3 -m venv ~/.cache/physv2a-coal-venv && ~/.cache/physv2a-coal-venv/bin/pip install coal numpy
    ~/.cache/physv2a-coal-venv/bin/python scripts/cloud_check.py PHYSV2A_BINARY rm75|panda [N=60] [VOXEL=0.02]

Prints the number of pairs and the largest |ours - coal|; exits 1 when it exceeds 1e-4 m or
when no seeded cloud keeps every point at the robot's home (the comparison needs the same
points on both sides). Not run
by CI (coal is not a project dependency)."""
import json
import math
import os
import random
import subprocess
import sys
import tempfile

import coal
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from obstacle_check import LIMITS, quat_to_rot, shape, transform  # noqa: E402


def cloud(rng):
    pts = []
    for _ in range(6):
        r, a = rng.uniform(0.45, 0.8), rng.uniform(-math.pi, math.pi)
        c = np.array([r * math.cos(a), r * math.sin(a), rng.uniform(0.3, 0.9)])
        s = rng.uniform(0.02, 0.08)
        pts.append(c + np.array([[rng.gauss(0, s) for _ in range(3)] for _ in range(1500)]))
    # A 1 cm wall beside the robot.
    pts.append(np.c_[np.full(3000, -0.55) + [rng.uniform(0, 0.01) for _ in range(3000)],
                     [rng.uniform(-0.4, 0.4) for _ in range(3000)],
                     [rng.uniform(0.2, 0.9) for _ in range(3000)]])
    return np.concatenate(pts)


def main():
    binary, robot = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 60
    voxel = float(sys.argv[4]) if len(sys.argv) > 4 else 0.02
    for seed in range(5, 25):
        rng = random.Random(seed)
        base_pts = cloud(rng)
        # No blob within reach of the arm at its home (the run would remove those points).
        if not run_keeps_all(binary, robot, base_pts, voxel):
            continue
        break
    else:
        print("every seeded cloud had points at the robot's home")
        sys.exit(1)
    check(binary, robot, base_pts, voxel, rng, n)


def run_keeps_all(binary, robot, base_pts, voxel):
    _, _, counts = build(binary, robot, base_pts, voxel)
    return counts["kept"] == len(base_pts)


def build(binary, robot, base_pts, voxel):
    # The camera: rotated and offset; the file holds the points in its frame.
    cq = np.array([0.2, -0.5, 0.3, 0.8])
    cq /= np.linalg.norm(cq)
    cr, cp = quat_to_rot(*cq), np.array([1.1, 0.2, 0.9])
    cam_pts = ((base_pts - cp) @ cr).astype("<f4")
    d = tempfile.mkdtemp()
    ply = os.path.join(d, "cloud.ply")
    with open(ply, "wb") as f:
        f.write(b"ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(cam_pts))
        f.write(b"property float x\nproperty float y\nproperty float z\nend_header\n")
        f.write(cam_pts.tobytes())
    scene = {
        "schema_version": 3, "robot": {"name": robot}, "table_z": -0.5,
        "trajectory": [{"t": 0.0, "pose": {"position": [0.4, 0, 0.1], "quaternion_xyzw": [0, 0, 0, 1]}},
                       {"t": 0.1, "pose": {"position": [0.4, 0, 0.1], "quaternion_xyzw": [0, 0, 0, 1]}}],
    }
    src = os.path.join(d, "scene.json")
    with open(src, "w") as f:
        json.dump(scene, f)
    out = os.path.join(d, "with_cloud.json")
    frame = ",".join("%.17g" % v for v in [*cp, *cq])
    subprocess.run([binary, "scene", "add-obstacle", src, "--out", out, "--point-cloud", ply,
                    "--cloud-frame=" + frame, "--voxel-m", str(voxel), "--id", "cam"],
                   check=True, capture_output=True)
    trace = os.path.join(d, "trace.json")
    subprocess.run([binary, "run", out, "--trace", trace], check=True, capture_output=True)
    counts = next(o for o in json.load(open(trace))["obstacles"] if o["id"] == "cam")["voxels"]["counts"]
    return out, (cam_pts, cr, cp), counts


def check(binary, robot, base_pts, voxel, rng, n):
    out, (cam_pts, cr, cp), counts = build(binary, robot, base_pts, voxel)
    # coal's octree of the same float32 points, in the cloud frame, at the same resolution.
    tree = coal.makeOctree(cam_pts.astype(float), voxel)
    t_cloud = coal.Transform3s(cr, cp)
    worst, count = 0.0, 0
    for _ in range(n):
        q = [rng.uniform(lo, hi) for lo, hi in LIMITS[robot]]
        res = subprocess.run(
            [binary, "robot", "collide", robot, "--scene", out, "--table-z=-0.5",
             "--q=" + ",".join("%.17g" % v for v in q), "--json"],
            capture_output=True, text=True, check=True)
        v = json.loads(res.stdout)
        bodies = {b["label"]: b for b in v["bodies"]}
        for p in v["pairs"]:
            if p["b"] != "obstacle:cam" or p["separation"]["distance"] <= 1e-4:
                continue
            b = bodies[p["a"]]
            if b["geometry"]["type"] not in ("sphere", "capsule", "cylinder", "box"):
                continue
            sa = shape(b["geometry"]["type"], b["geometry"])
            ta = transform(b["position"], b["quaternion_xyzw"])
            r, req = coal.DistanceResult(), coal.DistanceRequest()
            req.gjk_tolerance = 1e-12
            coal.distance(sa, ta, tree, t_cloud, req, r)
            worst = max(worst, abs(r.min_distance - p["separation"]["distance"]))
            count += 1
    print(f"{robot} voxel {voxel} m: {count} body-cloud pairs, max |ours - coal| = {worst:.2e} m "
          f"({counts['kept']} points)")
    sys.exit(1 if worst > 1e-4 or count == 0 else 0)


if __name__ == "__main__":
    main()
