"""The momentum Monitor (ftarm-fdi's MomentumMonitor) on measured q, qd and tau: the analytic
first-order response of the residual to a constant unexplained torque (De Luca & Mattone 2003:
r_k = 1 - a^(m-1)(1 + a)/2 after a step, a = exp(-K dt), the Rust crate's doctest case), the
alarm at the sample the persistence gives, step by step against replay over the same log
(the same numbers), and the errors."""

import math

import numpy as np
import pytest

import ftarm
from conftest import FIXTURES, ROBOTS

Q = np.array([0.0, -1.2, 1.0, -0.5, 0.3, 0.0])
K, DT, N = 50.0, 1e-3, 200
THRESHOLDS = [0.5] * 6 + [1e-3] * 6


@pytest.fixture(scope="module")
def ur5():
    return ftarm.Robot.from_file(ROBOTS / "ur5.json")


def held_log(ur5):
    """The arm held at rest, logged torque g(q), until the joint 2 sensor reads 1 N·m the arm
    does not feel (from sample 100)."""
    g = ftarm.gravity(ur5, Q)
    t = np.arange(N) * DT
    tau = np.tile(g, (N, 1))
    tau[100:, 1] -= 1.0
    return t, np.tile(Q, (N, 1)), np.zeros((N, 6)), tau


def test_the_residual_is_the_first_order_response_and_the_alarm_its_persistence(ur5):
    t, q, qd, tau = held_log(ur5)
    mon = ftarm.Monitor(ur5, THRESHOLDS, gain_per_s=K, persistence=3, dt=DT)
    assert mon.input == "torque" and mon.n == 6
    raised = []
    for k in range(N):
        s = mon.step(q[k], qd[k], tau[k])
        raised += s["raised"]
    a = math.exp(-K * DT)
    # 100 samples after the step (k = 199): r2 = 1 - a^99 (1 + a) / 2.
    assert abs(s["residual"][1] - (1.0 - a**99 * (1.0 + a) / 2.0)) < 1e-9
    np.testing.assert_allclose(np.delete(s["residual"], 1), 0.0, atol=1e-9)
    # Above 0.5 from 15 samples after the step (t = 0.114 s), raised 2 samples later.
    assert len(raised) == 1 and raised == mon.alarms()
    alarm = raised[0]
    assert alarm["joint"] == 2 and alarm["channel"] == "torque"
    assert alarm["joint_name"] == ur5.names[1]
    assert abs(alarm["time"] - 0.116) < 1e-9
    assert abs(alarm["first_exceeded"] - 0.114) < 1e-9
    assert s["alarm"]


def test_step_by_step_is_replay_over_the_same_log(ur5):
    t, q, qd, tau = held_log(ur5)
    log = ftarm.Log.from_arrays(t, q, qd, tau, "torque", joints=ur5.names)
    assert len(log) == N and log.input_kind == "torque"
    r = ftarm.replay(ur5, log, THRESHOLDS, gain_per_s=K, persistence=3)
    mon = ftarm.Monitor(ur5, THRESHOLDS, gain_per_s=K, persistence=3)
    steps = [mon.step(q[k], qd[k], tau[k], t=t[k]) for k in range(N)]
    np.testing.assert_array_equal(r["residual"], [s["residual"] for s in steps])
    np.testing.assert_array_equal(r["encoder"], [s["encoder"] for s in steps])
    np.testing.assert_array_equal(r["alarm"], [s["alarm"] for s in steps])
    assert r["alarms"] == mon.alarms()
    assert r["residual"].shape == (N, 6) and r["t"].shape == (N,)
    np.testing.assert_array_equal(r["thresholds"], THRESHOLDS)
    assert r["peak_torque_ratio"][1] == pytest.approx(
        abs(r["residual"][:, 1]).max() / 0.5, rel=1e-12
    )


def test_without_thresholds_residuals_only(ur5):
    t, q, qd, tau = held_log(ur5)
    log = ftarm.Log.from_arrays(t, q, qd, tau, joints=ur5.names)
    r = ftarm.replay(ur5, log, gain_per_s=K)
    assert not r["alarm"].any() and r["alarms"] == [] and r["thresholds"] is None
    assert r["residual"][-1, 1] > 0.99


def test_a_thresholds_file_is_checked_against_the_model(ur5, tmp_path):
    file = {
        "joints": ["a", "b", "c", "d", "e", "f"],
        "torque": [0.5] * 6,
        "encoder": [1e-3] * 6,
        "persistence": 3,
        "input": "torque",
        "observer": {"gain_per_s": [K] * 6, "encoder_horizon_s": 0.02},
        "calibration": {},
    }
    with pytest.raises(ftarm.FtarmError):
        ftarm.Monitor(ur5, file)


def test_errors_name_the_argument_and_the_cause(ur5):
    mon = ftarm.Monitor(ur5, THRESHOLDS)
    with pytest.raises(ftarm.ShapeError, match=r"^q: expected shape \(6,\), got \(5,\)$"):
        mon.step(np.zeros(5), np.zeros(6), np.zeros(6), t=0.0)
    with pytest.raises(ftarm.FdiError, match="give the sample's time t"):
        mon.step(Q, np.zeros(6), np.zeros(6))
    mon.step(Q, np.zeros(6), np.zeros(6), t=0.0)
    with pytest.raises(ftarm.FdiError, match="is not after the previous sample"):
        mon.step(Q, np.zeros(6), np.zeros(6), t=0.0)
    with pytest.raises(ftarm.ShapeError, match=r"^thresholds: expected shape \(12,\)"):
        ftarm.Monitor(ur5, [1.0] * 6)
    with pytest.raises(ValueError, match="input: expected"):
        ftarm.Monitor(ur5, input="force")


def test_a_log_of_other_joints_is_refused(ur5):
    t, q, qd, tau = held_log(ur5)
    log = ftarm.Log.from_arrays(t, q, qd, tau)
    with pytest.raises(ftarm.FdiError, match="are not the model's"):
        ftarm.replay(ur5, log, THRESHOLDS)


def test_log_from_arrays_checks_as_the_readers_do():
    t = np.array([0.0, 0.001, 0.0005])
    with pytest.raises(ftarm.LogError):
        ftarm.Log.from_arrays(t, np.zeros((3, 2)))
    with pytest.raises(ftarm.ShapeError, match=r"^qd: expected shape \(3, 2\), got \(3, 3\)$"):
        ftarm.Log.from_arrays(np.arange(3.0), np.zeros((3, 2)), np.zeros((3, 3)))


def test_the_rtde_fixture_replays(ur5):
    log = ftarm.read_rtde(FIXTURES / "logs" / "ur_rtde_recording.csv", input="target_moment")
    r = ftarm.replay(ur5, log)
    assert r["residual"].shape == (len(log), 6)
    assert np.all(np.isfinite(r["residual"]))
