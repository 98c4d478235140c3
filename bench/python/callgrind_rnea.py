"""Instruction counts of the stacked ftarm.rnea per state, load-independent (valgrind's
callgrind), for the Panda (n = 7). Runs one stacked call over T states after a warm-up call;
callgrind counts only inside the binding's rnea entry point (--toggle-collect), so Python's
start-up and the array set-up are not counted.

    valgrind --tool=callgrind --toggle-collect='*__pyfunction_rnea*' \\
        --callgrind-out-file=/tmp/cg.rnea VENV/bin/python bench/python/callgrind_rnea.py 6144
    callgrind_annotate /tmp/cg.rnea | head -30

Two runs with different T, both ≥ 1024 (the stacks rayon splits; e.g. 2048 and 6144), give
the per-state count as the difference over the difference in T, free of the call's fixed
cost (the thread pool's start among it). Under callgrind every thread runs in
turn, so the count is the total over rayon's threads (thread time, not wall time).
"""

import sys
from pathlib import Path

import numpy as np

import ftarm

ROBOTS = Path(__file__).resolve().parents[2] / "fixtures" / "robots"


def main():
    t = int(sys.argv[1]) if len(sys.argv) > 1 else 6144
    robot = ftarm.Robot.from_file(ROBOTS / "panda.json")
    rng = np.random.default_rng(2009)
    lim = robot.limits
    q = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random((t, robot.n))
    qd = rng.normal(size=(t, robot.n))
    qdd = rng.normal(size=(t, robot.n))
    ftarm.rnea(robot, q, qd, qdd)


if __name__ == "__main__":
    main()
