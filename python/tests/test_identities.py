"""Round trips and physics identities: ik∘fk, aba∘rnea, the Jacobian against finite
differences of fk, Ḣ − 2C skew, stacked calls against a Python loop."""

import numpy as np
import pytest

import ftarm
from conftest import FIXTURES, ROBOTS, close

RNG = np.random.default_rng(2009)


@pytest.fixture(scope="module", params=["ur5.json", "panda.json"])
def robot(request):
    return ftarm.Robot.from_file(ROBOTS / request.param)


def random_q(robot, count=None):
    lim = robot.limits.copy()
    lim = np.clip(lim, -np.pi, np.pi)
    size = (robot.n,) if count is None else (count, robot.n)
    return lim[:, 0] + (lim[:, 1] - lim[:, 0]) * RNG.random(size)


def test_aba_inverts_rnea(robot):
    q, qd, qdd = random_q(robot, 20), RNG.normal(size=(20, robot.n)), RNG.normal(size=(20, robot.n))
    tau = ftarm.rnea(robot, q, qd, qdd)
    close("aba(rnea(qdd))", ftarm.aba(robot, q, qd, tau), qdd, tol=1e-9)


def test_rnea_is_h_qdd_plus_nle(robot):
    q, qd, qdd = random_q(robot), RNG.normal(size=robot.n), RNG.normal(size=robot.n)
    H = ftarm.crba(robot, q)
    close("H symmetric", H, H.T, tol=1e-13)
    close(
        "rnea = H qdd + C qd + g",
        ftarm.rnea(robot, q, qd, qdd),
        H @ qdd + ftarm.coriolis(robot, q, qd) @ qd + ftarm.gravity(robot, q),
    )


def test_hdot_minus_2c_is_skew(robot):
    q, qd = random_q(robot), RNG.normal(size=robot.n)
    h = 1e-6
    hdot = (ftarm.crba(robot, q + h * qd) - ftarm.crba(robot, q - h * qd)) / (2 * h)
    n_mat = hdot - 2 * ftarm.coriolis(robot, q, qd)
    close("Hdot - 2C skew", n_mat + n_mat.T, np.zeros_like(n_mat), tol=1e-6)


def test_jacobian_matches_finite_differences_of_fk(robot):
    q = random_q(robot)
    J = robot.jacobian(q)
    h = 1e-7
    for j in range(robot.n):
        e = np.zeros(robot.n)
        e[j] = h
        Tp, Tm = robot.fk(q + e), robot.fk(q - e)
        v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h)
        W = dR @ robot.fk(q)[:3, :3].T
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        close(f"J column {j + 1}", J[:, j], np.concatenate([v, w]), tol=1e-6)


def test_numeric_ik_round_trip(robot):
    for _ in range(3):
        q = random_q(robot)
        target = robot.fk(q)
        sol = robot.ik(target, q0=q + 0.1)
        close("fk(ik(fk(q)))", robot.fk(sol), target, tol=1e-5)
        lim = robot.limits
        assert np.all(sol >= lim[:, 0]) and np.all(sol <= lim[:, 1])


def test_closed_form_ik_round_trip_on_the_paper_arm():
    robot = ftarm.Robot.from_file(FIXTURES / "sirts.json")
    q = np.radians([10.0, 30.0, 45.0, -20.0, 15.0])
    target = robot.fk(q)
    sols = robot.ik_closed(target)
    assert any(np.allclose(s["q"], q, atol=1e-9) for s in sols)
    close("fk(ik(fk(q)))", robot.fk(robot.ik(target)), target, tol=1e-9)


def test_unreachable_target_raises_with_the_best_configuration():
    robot = ftarm.Robot.from_file(ROBOTS / "ur5.json")
    target = np.eye(4)
    target[:3, 3] = [5.0, 0.0, 0.0]  # the UR5 reaches under 1 m
    with pytest.raises(ftarm.KinematicsError, match="IK did not converge") as e:
        robot.ik(target, restarts=2)
    assert len(e.value.best_q) == robot.n
    report = robot.ik_report(target, restarts=2)
    assert not report["converged"] and report["position_error"] > 3.0


def test_stacked_call_equals_a_python_loop():
    robot = ftarm.Robot.from_file(ROBOTS / "panda.json")
    q, qd, qdd = random_q(robot, 50), RNG.normal(size=(50, 7)), RNG.normal(size=(50, 7))
    loop = np.array([ftarm.rnea(robot, a, b, c) for a, b, c in zip(q, qd, qdd)])
    np.testing.assert_array_equal(ftarm.rnea(robot, q, qd, qdd), loop)
    # Non-contiguous and list inputs are read the same.
    np.testing.assert_array_equal(ftarm.gravity(robot, q[::2]), ftarm.gravity(robot, q[::2].copy()))
    np.testing.assert_array_equal(ftarm.gravity(robot, list(q[0])), ftarm.gravity(robot, q[0]))


def test_from_dh_matches_the_robot_file():
    """Corke's Puma 560 typed in Python as standard DH against the robot file's FK."""
    file_robot = ftarm.Robot.from_file(ROBOTS / "puma560.json")
    import json

    spec = json.loads(file_robot.to_json())
    d, a, alpha, off = [], [], [], []
    for j in spec["joints"]:
        p = j["placement"]["dh"]
        d.append(p["d"])
        a.append(p["a"])
        alpha.append(np.radians(p["alpha_deg"]))
        off.append(np.radians(p.get("theta_offset_deg", 0.0)))
    lim = file_robot.limits
    robot = ftarm.Robot.from_dh(d, a, alpha, offset=off, limits=[tuple(r) for r in lim])
    assert robot.n == 6 and not robot.has_dynamics
    q = np.clip(random_q(file_robot), lim[:, 0], lim[:, 1])
    close("DH fk", robot.fk(q), file_robot.fk(q), tol=1e-12)


def test_workspace_points_lie_within_reach():
    robot = ftarm.Robot.from_file(ROBOTS / "ur5.json")
    w = robot.workspace(2000, seed=1)
    assert w["points"].shape == (2000, 3)
    assert w["volume"] > 0
    assert np.all(np.linalg.norm(w["points"], axis=1) < 1.2)


def test_state_derivative_vanishes_at_the_equilibrium():
    """At θe with the holding voltages of the linearisation, ẋ = 0 (paper §4.2); a stack gives
    the single calls' rows."""
    arm = ftarm.Robot.from_file(FIXTURES / "sirts.json")
    q_e = np.radians([60.0, -4.0, 45.0, -31.0, 0.0])
    v_e = ftarm.linearise(arm, q_e)["v0"]
    x_e = np.concatenate([q_e, np.zeros(5)])
    close("xdot at the equilibrium", ftarm.state_derivative(arm, x_e, v_e), np.zeros(10), tol=1e-9)
    X = np.tile(x_e, (3, 1)) + RNG.normal(scale=0.01, size=(3, 10))
    V = np.tile(v_e, (3, 1))
    stacked = ftarm.state_derivative(arm, X, V)
    for k in range(3):
        np.testing.assert_array_equal(stacked[k], ftarm.state_derivative(arm, X[k], V[k]))


def test_parallel_stack_equals_the_sequential_one():
    """Stacks of ≥ 1024 states are split over threads: the same numbers as one by one."""
    robot = ftarm.Robot.from_file(ROBOTS / "ur5.json")
    q, qd, tau = random_q(robot, 3000), RNG.normal(size=(3000, 6)), RNG.normal(size=(3000, 6))
    whole = ftarm.aba(robot, q, qd, tau)
    parts = np.concatenate([ftarm.aba(robot, q[i:i + 500], qd[i:i + 500], tau[i:i + 500])
                            for i in range(0, 3000, 500)])
    np.testing.assert_array_equal(whole, parts)
    H = ftarm.crba(robot, q)
    assert H.shape == (3000, 6, 6)
    np.testing.assert_array_equal(H[1234], ftarm.crba(robot, q[1234]))

    # The stacked rnea (lanes of four states on ftarm.SIMD's vectors, chunks over threads,
    # 2999 = a remainder of three) is the single call's, bit for bit.
    qdd = RNG.normal(size=(2999, 6))
    tau = ftarm.rnea(robot, q[:2999], qd[:2999], qdd)
    for k in (0, 1, 255, 256, 1234, 2995, 2996, 2998):
        np.testing.assert_array_equal(tau[k], ftarm.rnea(robot, q[k], qd[k], qdd[k]))
    # gravity and nle stacked run the same kernel with zero rates: the single calls' values
    # (assert_array_equal takes -0.0 == 0.0, the one difference skipping zero terms can make).
    g, h = ftarm.gravity(robot, q[:2999]), ftarm.nle(robot, q[:2999], qd[:2999])
    for k in range(2999):
        np.testing.assert_array_equal(g[k], ftarm.gravity(robot, q[k]))
        np.testing.assert_array_equal(h[k], ftarm.nle(robot, q[k], qd[k]))
