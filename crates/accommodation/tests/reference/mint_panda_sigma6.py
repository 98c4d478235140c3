#!/usr/bin/env python3
"""Mints crates/accommodation/tests/reference/panda_sigma6.json: the Panda's pose-task
fault-tolerance measure per locked joint, by Pinocchio, for crates/accommodation/tests/it/redundant.rs
(which needs no Python).

The Panda URDF (fixtures/robots/panda.urdf) is reduced to the chain base -> panda_hand_tcp with
`pinocchio.buildReducedModel`, the fingers welded at their neutral position (0), as ftarm's import
does (and as fixtures/reference/mint_real_robots.py). At each configuration the tool's geometric
Jacobian is Pinocchio's frame Jacobian of panda_hand_tcp in LOCAL_WORLD_ALIGNED, rows [v; w] (the
TCP's linear velocity, then the angular velocity, in base axes): ftarm's Chain::jacobian. The pose
task scales the angular rows by a length L = 0.5 m, and the measure for joint k is sigma_6 of that
6x7 matrix with column k removed (Maciejewski 1990): 0 where locking k loses a tool direction.

Configurations: `generic` at fixed fractions of each joint's range (all sigma_6 > 0), then the same
with theta5 = 0, where joints 4 and 6 are parallel and a lock on either leaves sigma_6 = 0, and two
seeded random ones (numpy default_rng(13)), each also with theta5 = 0.

Run from the repository root:
  /work/venv/bin/python crates/accommodation/tests/reference/mint_panda_sigma6.py
"""

import json
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(HERE))))
URDF = os.path.join(ROOT, "fixtures", "robots", "panda.urdf")
OUT = os.path.join(HERE, "panda_sigma6.json")
TIP = "panda_hand_tcp"
LENGTH = 0.5
# The fractions of each joint's range that crates/accommodation/tests/it/redundant.rs uses.
GENERIC = [0.55, 0.6, 0.45, 0.4, 0.57, 0.6, 0.52]


def chain_joints(model, tip_frame):
    j = model.frames[tip_frame].parentJoint
    ids = []
    while j != 0:
        ids.append(j)
        j = model.parents[j]
    return list(reversed(ids))


def sigma6_per_joint(model, data, fid, q):
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    j = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()
    j[3:, :] *= LENGTH
    healthy = float(np.linalg.svd(j, compute_uv=False)[5])
    per = []
    for k in range(j.shape[1]):
        s = np.linalg.svd(np.delete(j, k, axis=1), compute_uv=False)
        per.append(float(s[5]))
    return healthy, per


def main():
    full = pin.buildModelFromUrdf(URDF)
    tip_id = full.getFrameId(TIP)
    on_chain = set(chain_joints(full, tip_id))
    lock = [j for j in range(1, full.njoints) if j not in on_chain]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    data = model.createData()
    fid = model.getFrameId(TIP)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    assert model.nv == 7
    rng = np.random.default_rng(13)
    cases = [("generic", lo + np.array(GENERIC) * (hi - lo))]
    for i in range(2):
        cases.append((f"random{i + 1}", rng.uniform(lo, hi)))
    out_cases = []
    for name, q in cases:
        for suffix, qq in [("", q.copy()), (" theta5=0", q.copy())]:
            if suffix:
                qq[4] = 0.0
            healthy, per = sigma6_per_joint(model, data, fid, qq)
            out_cases.append({
                "name": name + suffix,
                "q": [float(x) for x in qq],
                "sigma6_healthy": healthy,
                "sigma6_per_joint": per,
            })
    doc = {
        "source": "Pinocchio " + pin.__version__ + ", crates/accommodation/tests/reference/mint_panda_sigma6.py",
        "urdf": "fixtures/robots/panda.urdf",
        "tip": TIP,
        "length_m": LENGTH,
        "joints": [model.names[j] for j in range(1, model.njoints)],
        "cases": out_cases,
    }
    with open(OUT, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    print(f"wrote {OUT}")
    for c in out_cases:
        print(c["name"], ["%.3g" % s for s in c["sigma6_per_joint"]])


if __name__ == "__main__":
    main()
