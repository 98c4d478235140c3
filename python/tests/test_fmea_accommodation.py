"""FMEA ranking as records (Table 1 of the paper), locked-joint IK and the Supervisor."""

import numpy as np
import pytest

import ftarm
from conftest import FIXTURES

Q_E = np.radians([60.0, -4.0, 45.0, -31.0, 0.0])


def test_fmea_ranks_by_rpn():
    f = ftarm.Fmea.load(FIXTURES / "fmea" / "sirts.json")
    rows = f.rows()
    assert len(f) == len(rows) > 0
    for r in rows:
        assert r["rpn"] == r["occurrence"] * r["severity"] * r["detection"]
    ranked = f.rank()
    assert [r["rank"] for r in ranked] == list(range(1, len(rows) + 1))
    rpns = [r["rpn"] for r in ranked]
    assert rpns == sorted(rpns, reverse=True)
    for r in ranked:
        assert r["critical"] == (r["rpn"] > f.threshold)
    assert f.summary()["critical"] == [r["id"] for r in ranked if r["critical"]]


def test_fmea_csv_and_json_agree():
    a = ftarm.Fmea.load(FIXTURES / "fmea" / "actuators.json").rank()
    b = ftarm.Fmea.load(FIXTURES / "fmea" / "actuators.csv").rank()
    assert [r["id"] for r in a] == [r["id"] for r in b]


@pytest.fixture(scope="module")
def paper_arm():
    return ftarm.Robot.from_file(FIXTURES / "sirts.json")


def test_locked_ik_keeps_the_lock_and_reaches_what_it_says(paper_arm):
    target = paper_arm.fk(Q_E)
    sol = ftarm.locked_ik(paper_arm, target, (3, Q_E[2]), "pose")
    assert sol["q"][2] == pytest.approx(Q_E[2], abs=1e-12)
    reached = paper_arm.fk(sol["q"])
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) == pytest.approx(sol["position_error"], abs=1e-9)
    assert sol["position_error"] < 1e-6


def test_locked_ik_refuses_an_unreachable_pose(paper_arm):
    target = paper_arm.fk(Q_E)
    with pytest.raises(ftarm.AccommodationError):
        ftarm.locked_ik(paper_arm, target, (3, Q_E[2] + 0.5), "pose")
    best = ftarm.locked_ik(paper_arm, target, (3, Q_E[2] + 0.5), "position")
    assert best["q"][2] == pytest.approx(Q_E[2] + 0.5, abs=1e-12)


def test_supervisor_locks_the_stuck_joint(paper_arm):
    faults = [{"type": "amplifier_stuck", "joint": 3, "voltage": 5.0, "onset": 0.5}]
    sup = ftarm.Supervisor(paper_arm, Q_E, faults)
    while sup.plan() is None:
        tick = sup.step()
        assert tick["t"] < 5.0, "no re-plan within 5 s"
    names = [e["event"] for e in sup.events()]
    assert names[:3] == ["fault_detected", "power_cut", "brake_engaged"]
    assert sup.locked[0] == 3
