#!/usr/bin/env python3
"""Independent check of the inverse dynamics (`physv2a robot torque`, README "Inverse
dynamics") with Pinocchio's `rnea` (PyPI `pin`): seeded random (q, dq, ddq) within the joint
limits for a shipped robot or any URDF, Pinocchio's model built from the same URDF (joints off
the chain, such as fingers, at 0 with zero velocity and acceleration, as physv2a holds them),
gravity -9.81 m/s^2 along z in both, and the largest |ours - Pinocchio| over the chain joints.

    python3 -m venv ~/.cache/physv2a-coal-venv && ~/.cache/physv2a-coal-venv/bin/pip install pin numpy
    ~/.cache/physv2a-coal-venv/bin/python scripts/dynamics_check.py PHYSV2A_BINARY rm75|panda|URDF [N=50] [PHYSV2A_ARGS...]

(PHYSV2A_ARGS, after the robot: e.g. `--tip tool0 --package-path DIR` for a URDF with two
leaf links and `package://` meshes.)

Exits 1 when it exceeds 1e-9 (relative to 1 + |tau|). Not run by CI (Pinocchio is not a
project dependency)."""
import json
import os
import random
import subprocess
import sys

import numpy as np
import pinocchio as pin


def main():
    binary, robot = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 50
    extra = sys.argv[4:]
    root = os.path.join(os.path.dirname(__file__), "..")
    urdf = robot if robot.endswith(".urdf") else os.path.join(root, "assets", "robots", robot + ".urdf")
    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    info = json.loads(subprocess.run([binary, "robot", "info", robot, *extra, "--json"],
                                     capture_output=True, text=True, check=True).stdout)
    joints = [j["name"] for j in info["joints"]]
    lims = [(j["lower"], j["upper"]) for j in info["joints"]]
    rng = random.Random(3)
    worst = 0.0
    for _ in range(n):
        q = [rng.uniform(max(lo, -3.0), min(hi, 3.0)) for lo, hi in lims]
        dq = [rng.uniform(-2, 2) for _ in joints]
        ddq = [rng.uniform(-5, 5) for _ in joints]
        out = json.loads(subprocess.run(
            [binary, "robot", "torque", robot, *extra, "--q=" + ",".join("%.17g" % v for v in q),
             "--dq=" + ",".join("%.17g" % v for v in dq),
             "--ddq=" + ",".join("%.17g" % v for v in ddq), "--json"],
            capture_output=True, text=True, check=True).stdout)
        pq, pv, pa = pin.neutral(model), np.zeros(model.nv), np.zeros(model.nv)
        for k, name in enumerate(joints):
            jid = model.getJointId(name)
            j = model.joints[jid]
            if j.nq == 2:  # a continuous joint: (cos q, sin q)
                pq[j.idx_q], pq[j.idx_q + 1] = np.cos(q[k]), np.sin(q[k])
            else:
                pq[j.idx_q] = q[k]
            pv[model.joints[jid].idx_v] = dq[k]
            pa[model.joints[jid].idx_v] = ddq[k]
        tau = pin.rnea(model, data, pq, pv, pa)
        for k, name in enumerate(joints):
            t = tau[model.joints[model.getJointId(name)].idx_v]
            worst = max(worst, abs(t - out["tau"][k]) / (1.0 + abs(t)))
    print(f"{robot}: {n} random (q, dq, ddq), max |ours - pinocchio| / (1 + |tau|) = {worst:.2e}")
    sys.exit(1 if worst > 1e-9 else 0)


if __name__ == "__main__":
    main()
