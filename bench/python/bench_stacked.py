"""Stacked ftarm.gravity and ftarm.nle against a Python loop of single calls (Panda, n = 7).

The stacked call takes a (T, 7) array and loops in Rust with the GIL released (the lane
kernel, on AVX2 where the CPU has it: ftarm.SIMD); the loop calls the (7,) form T times.
Medians of wall-clock times; on a loaded machine they are provisional. From the repository
root, with ftarm installed (or PYTHONPATH=python after `maturin develop --release`):

    python bench/python/bench_stacked.py [--states 10000] [--repeats 50]
"""

import argparse
import os
from pathlib import Path

import numpy as np

import ftarm
from bench_rnea import median_time  # the script's own folder is on sys.path

ROOT = Path(__file__).resolve().parents[2]


def main():
    p = argparse.ArgumentParser(description="stacked gravity and nle vs a Python loop")
    p.add_argument("--states", type=int, default=10_000)
    p.add_argument("--repeats", type=int, default=50)
    a = p.parse_args()
    r = ftarm.Robot.from_file(ROOT / "fixtures" / "robots" / "panda.json")
    rng = np.random.default_rng(2009)
    T = a.states
    Q, QD = rng.uniform(-2, 2, (T, r.n)), rng.uniform(-2, 2, (T, r.n))
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"ftarm {ftarm.__version__} on {ftarm.SIMD}; robot {r.name}, T = {T}")
    cases = [
        ("gravity", lambda: ftarm.gravity(r, Q), lambda k: ftarm.gravity(r, Q[k])),
        ("nle", lambda: ftarm.nle(r, Q, QD), lambda k: ftarm.nle(r, Q[k], QD[k])),
    ]
    for name, stacked, one in cases:
        s = median_time(stacked, a.repeats) / T
        loop = median_time(lambda: [one(k) for k in range(T)], max(1, a.repeats // 10)) / T
        print(f"{name:>8}: stacked {s * 1e9:6.0f} ns per state, loop {loop * 1e9:6.0f} ns per "
              f"call, {loop / s:5.1f}x")


if __name__ == "__main__":
    main()
