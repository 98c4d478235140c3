"""Identification from Python (ftarm-ident through the report crate, as `ftarm identify`): a
round trip. A 3-joint modified-DH arm moves along a sum of sines; its torques are ftarm's RNEA
(stacked); from that log the identified robot predicts the torques of held-out states to the
filter's accuracy (the torques depend on the base parameters only, which the fit recovers),
and the report says what the CLI's says. Then the errors."""

import numpy as np
import pytest

import ftarm

T_END, RATE = 12.0, 1000.0


@pytest.fixture(scope="module")
def arm():
    inertia = [np.diag([0.02, 0.03, 0.025]), np.diag([0.01, 0.05, 0.045]), np.diag([0.004, 0.02, 0.02])]
    return ftarm.Robot.from_dh(
        d=[0.3, 0.0, 0.0],
        a=[0.0, 0.0, 0.4],
        alpha=[0.0, np.pi / 2, 0.0],
        modified=True,
        names=["j1", "j2", "j3"],
        mass=[3.0, 2.0, 1.2],
        com=[(0.0, 0.0, -0.1), (0.2, 0.0, 0.02), (0.15, 0.01, 0.0)],
        inertia=inertia,
    )


def motion(t, phase=0.0):
    """q, qd, qdd (T, 3) of a sum of two sines per joint (exciting every joint)."""
    w = np.array([0.9, 1.3, 1.7]) * 2 * np.pi / 4
    amp = np.array([1.0, 0.7, 0.9])
    x = np.outer(t, w) + phase
    q = amp * (np.sin(x) + 0.4 * np.sin(2.3 * x + 0.5))
    qd = amp * w * (np.cos(x) + 0.92 * np.cos(2.3 * x + 0.5))
    qdd = -amp * w**2 * (np.sin(x) + 2.116 * np.sin(2.3 * x + 0.5))
    return q, qd, qdd


def log_of(arm, t, phase=0.0):
    q, qd, qdd = motion(t, phase)
    tau = ftarm.rnea(arm, q, qd, qdd)
    return ftarm.Log.from_arrays(t, q, qd, tau, "torque", joints=arm.names), (q, qd, qdd, tau)


def test_the_identified_robot_predicts_held_out_torques(arm, tmp_path):
    t = np.arange(int(T_END * RATE)) / RATE
    fit_log, _ = log_of(arm, t)
    check_log, _ = log_of(arm, t, phase=1.0)
    r = ftarm.identify(arm, [fit_log], [check_log], out=tmp_path / "id")
    assert {"robot.json", "report.json", "report.md"} <= set(r["files"])
    assert (tmp_path / "id" / "robot.json").exists()
    rep = r["report"]
    assert 0 < rep["base_parameters"] < rep["standard_parameters"]
    assert [lg["role"] for lg in rep["logs"]] == ["identification", "validation"]
    assert [lg["log"] for lg in rep["logs"]] == ["#1", "validation #1"]
    identified = r["robot"]
    assert identified.n == 3 and identified.names == arm.names
    # Held-out states (another phase, inside the same motion range).
    q, qd, qdd = motion(np.linspace(0.5, 3.5, 200), phase=2.0)
    want = ftarm.rnea(arm, q, qd, qdd)
    got = ftarm.rnea(identified, q, qd, qdd)
    scale = np.abs(want).max(axis=0)
    err = np.abs(got - want).max(axis=0) / scale
    assert np.all(err < 1e-3), err
    for lg in rep["logs"]:
        assert np.all(np.array(lg["rms_percent_of_range"]) < 0.1), lg


def test_a_joint_that_never_moves_is_refused(arm):
    t = np.arange(3000) / RATE
    q, qd, qdd = motion(t)
    q[:, 2], qd[:, 2], qdd[:, 2] = 0.3, 0.0, 0.0
    tau = ftarm.rnea(arm, q, qd, qdd)
    log = ftarm.Log.from_arrays(t, q, qd, tau, joints=arm.names)
    with pytest.raises(ftarm.IdentError, match="joint 3"):
        ftarm.identify(arm, [log])


def test_a_current_log_is_refused_naming_it(arm):
    t = np.arange(3000) / RATE
    q, qd, qdd = motion(t)
    log = ftarm.Log.from_arrays(t, q, qd, np.zeros_like(q), "current", joints=arm.names)
    with pytest.raises(ftarm.IdentError, match="^log #1: its input is a Current"):
        ftarm.identify(arm, [log])
