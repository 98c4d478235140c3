"""Instruction counts of the stacked ftarm.rnea per state, load-independent (valgrind's
callgrind), for the Panda (n = 7): one stacked call over T states (default 3000: split over
rayon's threads, as the 10 000 of bench_rnea.py are).

    valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.rnea \\
        VENV/bin/python bench/python/callgrind_rnea.py 3000
    callgrind_annotate --inclusive=yes /tmp/cg.rnea | grep -E 'run_rows|rnea::rnea|consume_iter'

Divide by T: the inclusive count of the binding's `run_rows` is the per-state loop (kernel and
glue), that of `ftarm_dynamics::rnea::rnea` the kernel alone, rayon's `consume_iter` adds the
per-job scratch. Under callgrind the threads run in turn, so the counts are totals over
rayon's threads (thread time, not wall time).
"""

import sys
from pathlib import Path

import numpy as np

import ftarm

ROBOTS = Path(__file__).resolve().parents[2] / "fixtures" / "robots"


def main():
    t = int(sys.argv[1]) if len(sys.argv) > 1 else 3000
    robot = ftarm.Robot.from_file(ROBOTS / "panda.json")
    rng = np.random.default_rng(2009)
    lim = robot.limits
    q = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random((t, robot.n))
    qd = rng.normal(size=(t, robot.n))
    qdd = rng.normal(size=(t, robot.n))
    ftarm.rnea(robot, q, qd, qdd)


if __name__ == "__main__":
    main()
