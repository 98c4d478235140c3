"""A notebook-style tour of ftarm from Python on the UR5: load it, hold it with an LQR, log a
run with a stuck amplifier, read the log back, replay it through the fault monitor, plot the
residuals (when matplotlib is installed) and run a short detection campaign.

The UR5's motors are ASSUMED (fixtures/robots/ur5_assumed_motors.json says how): Universal
Robots publish no motor constants. The log is simulated, written as a CSV and read back through
the column-map reader, as a real log would be.

Run from the repository root:  python python/examples/ur5_fault.py [--quick] [--out DIR]
"""

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

import ftarm

ROOT = Path(__file__).resolve().parents[2]
ROBOT = ROOT / "fixtures" / "robots" / "ur5_assumed_motors.json"
CAMPAIGN = ROOT / "fixtures" / "campaigns" / "ur5.json"
DT = 0.002  # 500 Hz, the UR's RTDE rate


def hold_controller(robot, q_e):
    """LQR on the linearisation at q_e; q̇ from the difference of the measured positions."""
    lin = ftarm.linearise(robot, q_e)
    n = robot.n
    Q = np.diag([1.0 / np.radians(1.0) ** 2] * n + [1.0] * n)
    R = np.eye(n) / 10.0**2
    gain = ftarm.lqr(lin["A"], lin["B"], Q, R)
    print(f"LQR: slowest closed-loop pole {gain['achieved'].real.max():.2f} rad/s")
    K, v_e = gain["K"], lin["v0"]
    state = {"y": None, "commands": []}

    def voltage(t, y):
        qd = np.zeros(n) if state["y"] is None else (y - state["y"]) / DT
        state["y"] = y.copy()
        v = v_e - K @ np.concatenate([y - q_e, qd])
        state["commands"].append(v)
        return v

    return voltage, state["commands"]


def write_log(path, robot, t, q, v):
    """The run as a CSV log: time [s], positions [rad], commanded voltages [V] per joint."""
    header = ["t"] + [f"q_{j}" for j in robot.names] + [f"v_{j}" for j in robot.names]
    rows = np.column_stack([t, q, v])
    np.savetxt(path, rows, delimiter=",", header=",".join(header), comments="")
    return json.dumps({"time": "t[s]", "joints": robot.names, "q": "q_{j}[rad]", "input": "v_{j}[V]"})


def plot(replayed, robot, out):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: plot skipped")
        return None
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    t = replayed["t"]
    for j, name in enumerate(robot.names):
        axes[0].plot(t, replayed["tau_f"][:, j], label=name)
        axes[1].plot(t, replayed["innovation"][:, j] * 1e3)
    axes[0].set_ylabel("fault torque estimate [N·m]")
    axes[1].set_ylabel("innovation [mrad]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    path = out / "ur5_residuals.png"
    fig.savefig(path, dpi=100)
    print(f"residuals plotted: {path}")
    return path


def main(quick=False, out=None):
    out = Path(out or tempfile.mkdtemp(prefix="ftarm-ur5-"))
    out.mkdir(parents=True, exist_ok=True)
    robot = ftarm.Robot.from_file(ROBOT)
    print(robot, "|", robot.import_summary)
    q_e = np.array([0.0, -1.2, 1.4, -1.8, -1.57, 0.0])

    # 1. A run: held at q_e, amplifier 2 stuck at +4 V from t = 0.5 s.
    voltage, commands = hold_controller(robot, q_e)
    fault = {"type": "amplifier_stuck", "joint": 2, "voltage": 4.0, "onset": 0.5}
    run = ftarm.simulate(robot, q_e, np.zeros(robot.n), 1.0, DT, voltage=voltage, faults=[fault])
    print(f"simulated {len(run['t'])} samples; joint 2 drifts {np.degrees(run['q'][-1, 1] - q_e[1]):+.2f}°")

    # 2. The log, written and read back.
    log_path = out / "ur5_run.csv"
    column_map = write_log(log_path, robot, run["t"], run["q"], np.array(commands))
    log = ftarm.read_csv(log_path, column_map)
    print(log)

    # 3. Replay through the voltage-level monitor (the log holds the commanded voltages and no
    #    velocities; a dict of arrays: pandas.DataFrame-ready per column).
    replayed = ftarm.replay_voltage(robot, log)
    k = int(np.argmax(replayed["alarm"])) if replayed["alarm"].any() else None
    if k is None:
        print("no alarm raised")
    else:
        joints = np.flatnonzero(replayed["torque_alarm"][k] | replayed["innovation_alarm"][k]) + 1
        print(f"first alarm at t = {replayed['t'][k]:.3f} s on joint(s) {joints.tolist()}")
    plot(replayed, robot, out)

    # 4. A short campaign (runs and duration cut down from fixtures/campaigns/ur5.json).
    spec = json.loads(CAMPAIGN.read_text())
    spec.update(runs=4 if quick else 40, duration_s=0.6)
    spec["calibration"] = {"runs": 0}
    for fam in spec["families"]:
        fam["onset_s"] = [0.2, 0.4]
    started = time.perf_counter()
    result = ftarm.campaign(robot, spec, out / "campaign", jobs=None, progress=not quick)
    stats = result["stats"]
    print(f"campaign: {result['executed']} runs in {time.perf_counter() - started:.1f} s")
    print(json.dumps({k: stats[k] for k in list(stats)[:6]}, indent=1, default=str)[:800])
    return {"replayed": replayed, "campaign": result, "alarm_index": k}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a 4-run campaign (the smoke test)")
    p.add_argument("--out", help="output folder (default: a new temporary folder)")
    a = p.parse_args()
    main(quick=a.quick, out=a.out)
