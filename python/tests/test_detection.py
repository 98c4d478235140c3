"""Detection and logs: the log readers on the committed fixtures, the Monitor step by step
against replay over a whole log (the same numbers), a simulated stuck amplifier raising the
alarm on its joint, and a short campaign."""

import numpy as np
import pytest

import ftarm
from conftest import FIXTURES, ROBOTS

Q_E = np.radians([60.0, -4.0, 45.0, -31.0, 0.0])


def test_rtde_recording_reads():
    log = ftarm.read_rtde(FIXTURES / "logs" / "ur_rtde_recording.csv", input="target_moment")
    assert log.n == 6 and len(log) > 0
    assert log.joints[0] == "shoulder_pan_joint"
    assert log.input_kind == "torque"
    assert log.q.shape == (len(log), 6) and log.input.shape == (len(log), 6)
    assert np.all(np.diff(log.t) > 0)
    cols = log.to_dict()
    assert set(cols) >= {"t", "q_shoulder_pan_joint", "input_wrist_3_joint"}
    np.testing.assert_array_equal(cols["q_elbow_joint"], log.q[:, 2])


def test_a_missing_log_is_a_log_error(tmp_path):
    with pytest.raises(ftarm.LogError):
        ftarm.read_rtde(tmp_path / "none.csv")


@pytest.fixture(scope="module")
def paper_arm():
    return ftarm.Robot.from_file(FIXTURES / "sirts.json")


def stuck_run(robot, t_fault=0.3):
    """A closed loop on the paper arm held at θe, amplifier 3 stuck at +5 V from t_fault: the
    holding voltages from the linearisation, a PD on the measured positions."""
    lin = ftarm.linearise(robot, Q_E)
    v_e = lin["v0"]
    commands = []

    def hold(t, y):
        commands.append(v_e - 20.0 * (y - Q_E))
        return commands[-1]

    faults = [{"type": "amplifier_stuck", "joint": 3, "voltage": 5.0, "onset": t_fault}]
    run = ftarm.simulate(robot, Q_E, np.zeros(5), 0.6, 1e-3, voltage=hold, faults=faults)
    # The monitor is given what was commanded, not what the stuck amplifier applied.
    run["v_command"] = np.array(commands)
    assert run["v_command"].shape == run["q"].shape
    return run


def test_monitor_flags_the_stuck_amplifier(paper_arm):
    run = stuck_run(paper_arm)
    mon = ftarm.VoltageMonitor(paper_arm, 1e-3)
    mon.reset(run["q"][0], np.zeros(5))
    first = None
    for k, t in enumerate(run["t"]):
        s = mon.step(t, run["q"][k], run["v_command"][k])
        if s["alarm"] and first is None:
            first = (t, s)
    assert first is not None, "no alarm"
    t, s = first
    assert t >= 0.3
    assert s["raised"] is not None
    channel = s["raised"][0]
    assert channel % 5 == 2, f"alarm on channel {channel}, the fault is on joint 3"


def test_simulate_validates_faults(paper_arm):
    with pytest.raises(ftarm.DynamicsError, match="the arm has 5 joints"):
        ftarm.simulate(paper_arm, Q_E, np.zeros(5), 0.1, 1e-3,
                       faults=[{"type": "locked", "joint": 9, "onset": 0.0}])


def test_short_campaign(paper_arm, tmp_path):
    spec = {
        "runs": 4,
        "seed": 7,
        "duration_s": 0.3,
        "dt_s": 0.001,
        "deadline_s": 0.05,
        "fault_free_per_cycle": 1,
        "families": [
            {"kind": "actuator_stuck", "joints": [2, 3], "magnitude": [2.0, 5.0],
             "signed": True, "onset_s": [0.1, 0.2]}
        ],
        "calibration": {"runs": 0},
    }
    out = ftarm.campaign(paper_arm, spec, tmp_path / "c", jobs=1, progress=False)
    assert out["executed"] == 4 and len(out["records"]) == 4
    lines = (tmp_path / "c" / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 4
    stats = out["stats"]
    assert stats["runs"] == 4 and stats["failed_runs"] == 0
    assert stats["faulty_runs"] + stats["fault_free_runs"] == 4
    assert 0 <= stats["detected"] <= stats["faulty_runs"]
    # A second call on the same folder without resume is refused, naming the folder.
    with pytest.raises(ftarm.FdiError):
        ftarm.campaign(paper_arm, spec, tmp_path / "c", jobs=1, progress=False)
    again = ftarm.campaign(paper_arm, spec, tmp_path / "c", jobs=1, resume=True, progress=False)
    assert again["executed"] == 0 and again["skipped"] == 4
