"""Control against scipy's references (fixtures/reference/lqr/, minted by its mint.py):
the paper arm's linearisation at θe, LQR and Kalman gains; pole placement achieved poles."""

import json

import numpy as np
import pytest

import ftarm
from conftest import FIXTURES

Q_E = np.radians([60.0, -4.0, 45.0, -31.0, 0.0])


@pytest.fixture(scope="module")
def ref():
    return json.loads((FIXTURES / "reference" / "lqr" / "reference.json").read_text())


@pytest.fixture(scope="module")
def arm():
    return ftarm.Robot.from_file(FIXTURES / "sirts.json")


def rel(got, want):
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    return np.max(np.abs(got - want)) / np.max(np.abs(want))


def test_linearisation_is_the_reference_model(arm, ref):
    lin = ftarm.linearise(arm, Q_E)
    assert rel(lin["A"], ref["A"]) < 1e-9
    assert rel(lin["B"], ref["B"]) < 1e-9
    np.testing.assert_array_equal(lin["C"], ref["C"])
    assert np.max(np.abs(lin["drift"])) < 1e-9


def test_lqr_matches_scipy(ref):
    A, B = np.array(ref["A"]), np.array(ref["B"])
    d = ftarm.lqr(A, B, np.diag(ref["q_diag"]), np.diag(ref["r_diag"]))
    assert rel(d["X"], ref["X"]) < 1e-6
    assert rel(d["K"], ref["K"]) < 1e-6
    assert d["max_rel_error"] < 1e-8
    closed = np.linalg.eigvals(A - B @ d["K"])
    assert np.all(closed.real < 0)
    np.testing.assert_allclose(np.sort_complex(d["achieved"]), np.sort_complex(closed), rtol=1e-6)


def test_kalman_matches_scipy(ref):
    A, C = np.array(ref["A"]), np.array(ref["C"])
    d = ftarm.kalman(A, C, np.diag(ref["w_diag"]), np.diag(ref["v_diag"]))
    assert rel(d["L"], ref["L"]) < 1e-6
    assert rel(d["P"], ref["P"]) < 1e-6
    assert np.all(np.linalg.eigvals(A - d["L"] @ C).real < 0)


@pytest.mark.parametrize("method", ["canonical", "robust"])
def test_place_puts_the_poles_where_asked(ref, method):
    A, B = np.array(ref["A"]), np.array(ref["B"])
    poles = []
    for k in range(5):
        w = 20.0 + 5 * k
        poles += [complex(-w, w / 2), complex(-w, -w / 2)]
    d = ftarm.place(A, B, poles, method=method)
    got = np.linalg.eigvals(A - B @ d["K"])
    assert d["max_rel_error"] < 1e-6
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(np.array(poles)), rtol=1e-6)


def test_place_refuses_a_wrong_pole_count(ref):
    A, B = np.array(ref["A"]), np.array(ref["B"])
    with pytest.raises(ftarm.ControlError):
        ftarm.place(A, B, [-1.0, -2.0])
    with pytest.raises(ftarm.ShapeError, match=r"^B: expected shape \(10, c\), got \(9, 5\)$"):
        ftarm.place(A, B[:9], [-1.0] * 10)
