"""Errors: one exception class per crate under ftarm.FtarmError with the crate's one-line
message (the one the CLI prints after 'error: '), and shape errors that name the argument and
the shape expected."""

import json
import os
import subprocess

import numpy as np
import pytest

import ftarm
from conftest import ROBOTS, ROOT

CRATE_ERRORS = [
    "KinematicsError",
    "DynamicsError",
    "ControlError",
    "FdiError",
    "FmeaError",
    "AccommodationError",
    "LogError",
    "IdentError",
    "FtaError",
    "ReportError",
]


@pytest.mark.parametrize("name", CRATE_ERRORS)
def test_every_crate_error_is_an_ftarm_error(name):
    cls = getattr(ftarm, name)
    assert issubclass(cls, ftarm.FtarmError) and issubclass(cls, Exception)
    assert cls.__module__ == "ftarm"


def test_shape_error_is_a_value_error():
    assert issubclass(ftarm.ShapeError, ValueError)


def test_missing_robot_file(tmp_path):
    path = tmp_path / "nope.json"
    with pytest.raises(ftarm.KinematicsError) as e:
        ftarm.Robot.from_file(path)
    assert str(e.value).startswith(f"robot file {path}: cannot read {path}: ")
    assert "\n" not in str(e.value)


def test_unknown_field_names_the_field(tmp_path):
    good = json.loads((ROBOTS / "puma560.json").read_text())
    good["joints"][0]["lenght"] = 1.0
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(good))
    with pytest.raises(ftarm.KinematicsError, match=r"^robot file \S*bad\.json: malformed robot description: unknown field `lenght`"):
        ftarm.Robot.from_file(path)


def test_invalid_value_names_joint_and_field(tmp_path):
    good = json.loads((ROBOTS / "puma560.json").read_text())
    good["joints"][2]["link"]["mass"] = -1.0
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(good))
    with pytest.raises(ftarm.KinematicsError, match=r"^robot file \S*bad\.json: joint 3: field 'link.mass'"):
        ftarm.Robot.from_file(path)


def test_bad_urdf_tip_lists_the_links():
    with pytest.raises(ftarm.KinematicsError, match=r"^URDF \S*ur5_robot\.urdf: tip 'hand' is not a link of the URDF \(its links: "):
        ftarm.Robot.from_urdf(ROBOTS / "ur5_robot.urdf", tip="hand")


def test_dynamics_without_link_data_is_a_dynamics_error():
    robot = ftarm.Robot.from_dh([0.3, 0.0], [0.0, 0.4], [np.pi / 2, 0.0])
    with pytest.raises(ftarm.DynamicsError, match=r"^joint 1: the robot file gives no link inertial parameters$"):
        ftarm.gravity(robot, [0.0, 0.0])


@pytest.fixture(scope="module")
def ur5():
    return ftarm.Robot.from_file(ROBOTS / "ur5.json")


def test_wrong_length_names_argument_and_shape(ur5):
    with pytest.raises(ftarm.ShapeError, match=r"^qd: expected shape \(6,\) or \(T, 6\), got \(5,\)$"):
        ftarm.rnea(ur5, np.zeros(6), np.zeros(5), np.zeros(6))


def test_wrong_rank_names_argument_and_shape(ur5):
    with pytest.raises(ftarm.ShapeError, match=r"^q: expected shape \(6,\) or \(T, 6\), got \(2, 3, 6\)$"):
        ftarm.gravity(ur5, np.zeros((2, 3, 6)))


def test_mismatched_stacks_name_the_argument(ur5):
    with pytest.raises(ftarm.ShapeError, match=r"^qdd: expected shape \(4, 6\) like q, got \(3, 6\)$"):
        ftarm.rnea(ur5, np.zeros((4, 6)), np.zeros((4, 6)), np.zeros((3, 6)))
    with pytest.raises(ftarm.ShapeError, match=r"^tau: expected shape \(6,\) like q, got \(1, 6\)$"):
        ftarm.aba(ur5, np.zeros(6), np.zeros(6), np.zeros((1, 6)))


def test_target_shape(ur5):
    with pytest.raises(ftarm.ShapeError, match=r"^target: expected shape \(4, 4\), got \(3, 4\)$"):
        ur5.ik(np.zeros((3, 4)))


def test_non_finite_input_is_the_crate_error(ur5):
    q = np.zeros(6)
    q[2] = np.nan
    with pytest.raises(ftarm.DynamicsError, match=r"^q\[2\] = NaN is not finite$"):
        ftarm.rnea(ur5, q, np.zeros(6), np.zeros(6))
    with pytest.raises(ftarm.KinematicsError, match=r"^joint 3: value NaN is not finite$"):
        ur5.fk(q)


@pytest.mark.parametrize("states", [50, 3000])  # one thread, and rayon's chunks
def test_a_stack_raises_the_error_of_its_first_failing_state(ur5, states):
    """The stacked call checks each chunk's rows in one scan: the error is still the one the
    single call at the first failing state raises (its arguments in order)."""
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.normal(size=(states, 6)) for _ in range(3))
    k = states - 20
    qdd[k, 0] = np.inf
    qd[k, 5] = np.nan
    q[k + 5, 1] = np.nan
    with pytest.raises(ftarm.DynamicsError) as single:
        ftarm.rnea(ur5, q[k], qd[k], qdd[k])
    assert str(single.value) == "qd[5] = NaN is not finite"
    with pytest.raises(ftarm.DynamicsError, match=r"^qd\[5\] = NaN is not finite$"):
        ftarm.rnea(ur5, q, qd, qdd)
    with pytest.raises(ftarm.DynamicsError, match=r"^q\[1\] = NaN is not finite$"):
        ftarm.gravity(ur5, q)
    with pytest.raises(ftarm.DynamicsError, match=r"^q\[1\] = NaN is not finite$"):
        ftarm.crba(ur5, q)


def test_bad_fmea_names_the_row(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"system": "x", "scale": "1-4", "rows": [
        {"id": "a", "subsystem": "arm/actuators", "component": "Motor", "function": "f",
         "failure_mode": "m", "occurrence": 9, "severity": 1, "detection": 1}]}))
    with pytest.raises(ftarm.FmeaError, match="occurrence"):
        ftarm.Fmea.load(path)


def bad_robot_files(tmp_path):
    """(path, CLI arguments after the path) of robot files the loader refuses, one per cause."""
    good = json.loads((ROBOTS / "puma560.json").read_text())
    misspelt = json.loads(json.dumps(good))
    misspelt["joints"][0]["lenght"] = 1.0
    negative = json.loads(json.dumps(good))
    negative["joints"][2]["link"]["mass"] = -1.0
    files = [(tmp_path / "nope.json", [])]
    for name, value in [("misspelt.json", misspelt), ("negative.json", negative)]:
        (tmp_path / name).write_text(json.dumps(value))
        files.append((tmp_path / name, []))
    files.append((ROBOTS / "ur5_robot.urdf", ["--tip", "hand"]))
    return files


def test_a_bad_robot_file_gives_the_cli_line(tmp_path):
    # The CLI's own binary, built by `cargo test --workspace` (which .ci/run runs first), or
    # the one named by FTARM_BIN: the exception's text is the line it prints after "error: ".
    exe = os.environ.get("FTARM_BIN") or str(ROOT / "target" / "debug" / "ftarm")
    if not os.access(exe, os.X_OK):
        pytest.skip(f"no ftarm binary at {exe} (cargo build -p ftarm-cli, or set FTARM_BIN)")
    for path, extra in bad_robot_files(tmp_path):
        args = [exe, "fk", "--robot", str(path), "--q", "0,0,0,0,0,0", *extra]
        cli = subprocess.run(args, capture_output=True, text=True, timeout=60)
        assert cli.returncode == 2, (path, cli.stderr)
        line = cli.stderr.strip()
        assert line.startswith("error: ") and "\n" not in line, line
        with pytest.raises(ftarm.KinematicsError) as e:
            if extra:
                ftarm.Robot.from_urdf(path, tip=extra[1])
            else:
                ftarm.Robot.from_file(path)
        assert str(e.value) == line[len("error: "):], path
