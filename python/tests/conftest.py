"""Shared fixtures: the repository's fixtures/ folder and the reference numbers."""

import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"
ROBOTS = FIXTURES / "robots"
TOL = 1e-9


def close(what, ours, ref, tol=TOL):
    """|a - b| <= tol * max(1, max|b|) entrywise (the Rust tests' rule), naming what differs."""
    ours = np.asarray(ours, dtype=float)
    ref = np.asarray(ref, dtype=float)
    assert ours.shape == ref.shape, f"{what}: shape {ours.shape} vs {ref.shape}"
    scale = max(1.0, float(np.max(np.abs(ref)))) if ref.size else 1.0
    err = float(np.max(np.abs(ours - ref))) if ref.size else 0.0
    assert err <= tol * scale, f"{what}: off by {err:e} (scale {scale})"


@pytest.fixture(scope="session")
def reference():
    """fixtures/reference/real_robots.json (Pinocchio 4.1 and the Robotics Toolbox)."""
    return json.loads((FIXTURES / "reference" / "real_robots.json").read_text())
