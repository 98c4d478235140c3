"""ftarm.rnea from Python against pin.rnea, side by side in one run (issue 24's speed figures).

1. One call at n = 7 (the Panda): ftarm.rnea(robot, q, qd, qdd) against
   pin.rnea(model, data, q, v, a), each timed over many calls from Python, the median of
   repeats, per call. Both include the numpy-to-native conversion a user pays.
2. The stacked call over T = 10 000 states, ftarm.rnea(robot, Q, QD, QDD) with (T, 7) arrays
   (looped in Rust, GIL released), against a Python loop of single ftarm.rnea calls (and, for
   reference, a Python loop of pin.rnea).

Needs a Python with ftarm and pin (Pinocchio) installed; the results of both are checked to
agree to 1e-9 first. Run from the repository root:

    VENV/bin/python bench/python/bench_rnea.py [--repeats 15] [--calls 20000]

Wall-clock timings: on a loaded machine they are provisional; the script prints the load.
"""

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import ftarm

try:
    import pinocchio as pin
except ImportError:  # pragma: no cover - the script says what it needs
    pin = None

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "fixtures" / "robots"
T = 10_000


def pin_panda():
    """The Panda's URDF in Pinocchio, fingers locked at 0 (as fixtures/reference/mint_real_robots.py)."""
    full = pin.buildModelFromUrdf(str(ROBOTS / "panda.urdf"))
    tip = full.getFrameId("panda_hand_tcp")
    j = full.frames[tip].parentJoint
    chain = set()
    while j != 0:
        chain.add(j)
        j = full.parents[j]
    lock = [j for j in range(1, full.njoints) if j not in chain]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    return model, model.createData()


def per_call(fn, calls, repeats):
    """Median over `repeats` of the time of one call, each repeat timing `calls` calls [s]."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls)
    return statistics.median(times)


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    p = argparse.ArgumentParser(description="ftarm.rnea vs pin.rnea from Python")
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--calls", type=int, default=20_000)
    a = p.parse_args()

    robot = ftarm.Robot.from_file(ROBOTS / "panda.json")
    rng = np.random.default_rng(2009)
    lim = robot.limits
    Q = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random((T, robot.n))
    QD = rng.normal(size=(T, robot.n))
    QDD = rng.normal(size=(T, robot.n))
    q, qd, qdd = Q[0].copy(), QD[0].copy(), QDD[0].copy()

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} (1, 5, 15 min); python {platform.python_version()}")
    print(f"ftarm {ftarm.__version__} (stacked kernel on {ftarm.SIMD}); robot {robot.name}, n = {robot.n}")
    rows = []

    if pin is not None:
        model, data = pin_panda()
        ref = np.array([pin.rnea(model, data, Q[k], QD[k], QDD[k]) for k in range(200)])
        ours = ftarm.rnea(robot, Q[:200], QD[:200], QDD[:200])
        err = np.max(np.abs(ours - ref)) / max(1.0, np.max(np.abs(ref)))
        print(f"agreement with pin over 200 states: {err:.1e} (relative)")
        assert err < 1e-9, err
        t_pin = per_call(lambda: pin.rnea(model, data, q, qd, qdd), a.calls, a.repeats)
        rows.append(("pin.rnea, one call", t_pin))
    else:
        print("pin (Pinocchio) not installed: its rows are skipped")
        t_pin = None

    t_one = per_call(lambda: ftarm.rnea(robot, q, qd, qdd), a.calls, a.repeats)
    rows.append(("ftarm.rnea, one call", t_one))

    t_stack = median_time(lambda: ftarm.rnea(robot, Q, QD, QDD), a.repeats)
    loop_repeats = max(3, a.repeats // 3)
    t_loop = median_time(
        lambda: [ftarm.rnea(robot, Q[k], QD[k], QDD[k]) for k in range(T)], loop_repeats
    )
    rows.append((f"ftarm.rnea, stacked (T = {T}), per state", t_stack / T))
    rows.append((f"ftarm.rnea, Python loop over T = {T}, per state", t_loop / T))
    if pin is not None:
        t_pin_loop = median_time(
            lambda: [pin.rnea(model, data, Q[k], QD[k], QDD[k]) for k in range(T)], loop_repeats
        )
        rows.append((f"pin.rnea, Python loop over T = {T}, per state", t_pin_loop / T))

    print()
    print(f"{'what':<52} {'median':>12}")
    for name, t in rows:
        print(f"{name:<52} {t * 1e6:>9.3f} µs")
    print()
    if t_pin is not None:
        print(f"one call: ftarm / pin = {t_one / t_pin:.2f} (target ≤ 1)")
    print(f"stacked vs Python loop of single calls: {t_loop / t_stack:.1f}× faster (target ≥ 10×)")
    print(f"whole stack of {T}: {t_stack * 1e3:.2f} ms; Python loop: {t_loop * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
