"""The bindings against the committed references the Rust tests use
(fixtures/reference/real_robots.json, minted by fixtures/reference/mint_real_robots.py from
Pinocchio 4.1 and the Robotics Toolbox 1.5): FK, H, C, C·q̇, g, τ and q̈ to 1e-9."""

import numpy as np
import pytest

import ftarm
from conftest import ROBOTS, close

VIA_FILE = {"ur5": "ur5.json", "ur10": "ur10.json", "panda": "panda.json"}


def load(key, entry):
    path = ROBOTS / VIA_FILE.get(key, entry["urdf"])
    return ftarm.Robot.from_file(path)


def robot_keys():
    import json
    from conftest import FIXTURES

    ref = json.loads((FIXTURES / "reference" / "real_robots.json").read_text())
    return list(ref["robots"])


@pytest.mark.parametrize("key", robot_keys())
def test_urdf_robot_agrees_with_pinocchio(key, reference):
    entry = reference["robots"][key]
    robot = load(key, entry)
    assert robot.names == entry["joints"]
    for k, s in enumerate(entry["states"]):
        what = f"{key} state {k}"
        q, qd, qdd = (np.array(s[x]) for x in ("q", "qd", "qdd"))
        close(f"{what} X_0E", robot.fk(q), s["X_0E"])
        close(f"{what} H (crba)", ftarm.crba(robot, q), s["H"])
        close(f"{what} H (inertia)", ftarm.inertia(robot, q), s["H"])
        close(f"{what} C", ftarm.coriolis(robot, q, qd), s["C"])
        close(f"{what} C·qd", ftarm.nle(robot, q, qd) - ftarm.gravity(robot, q), s["Cqd"])
        close(f"{what} g", ftarm.gravity(robot, q), s["g"])
        close(f"{what} tau (rnea)", ftarm.rnea(robot, q, qd, qdd), s["tau"])
        close(f"{what} qdd (aba)", ftarm.aba(robot, q, qd, s["tau_fd"]), s["qdd_fd"])
        close(
            f"{what} qdd (forward_dynamics)",
            ftarm.forward_dynamics(robot, q, qd, s["tau_fd"]),
            s["qdd_fd"],
        )


@pytest.mark.parametrize("key", ["ur5", "panda"])
def test_stacked_calls_equal_single_calls(key, reference):
    """The (T, n) form gives, row by row, the reference numbers (and so the single calls)."""
    entry = reference["robots"][key]
    robot = load(key, entry)
    st = entry["states"]
    q, qd, qdd, tau = (np.array([s[x] for s in st]) for x in ("q", "qd", "qdd", "tau_fd"))
    close("stacked rnea", ftarm.rnea(robot, q, qd, qdd), [s["tau"] for s in st])
    close("stacked gravity", ftarm.gravity(robot, q), [s["g"] for s in st])
    close("stacked crba", ftarm.crba(robot, q), [s["H"] for s in st])
    close("stacked coriolis", ftarm.coriolis(robot, q, qd), [s["C"] for s in st])
    close("stacked aba", ftarm.aba(robot, q, qd, tau), [s["qdd_fd"] for s in st])
    close("stacked fk", robot.fk(q), [s["X_0E"] for s in st])
    assert robot.jacobian(q).shape == (len(st), 6, robot.n)


def test_puma560_agrees_with_the_robotics_toolbox(reference):
    p = reference["puma560"]
    robot = ftarm.Robot.from_file(ROBOTS / "puma560.json")
    for k, s in enumerate(p["states"]):
        q, qd, qdd = (np.array(s[x]) for x in ("q", "qd", "qdd"))
        close(f"puma state {k} H", ftarm.crba(robot, q), s["H"])
        close(f"puma state {k} C", ftarm.coriolis(robot, q, qd), s["C"])
        close(f"puma state {k} g", ftarm.gravity(robot, q), s["g"])
        close(f"puma state {k} tau", ftarm.rnea(robot, q, qd, qdd), s["tau"])
        close(f"puma state {k} X_0E", robot.fk(q), s["X_0E"])
