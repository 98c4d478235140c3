"""The notebook-style example runs end to end (plotting skipped without matplotlib), and
its replay raises the alarm after the fault's onset."""

import importlib.util
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ur5_fault.py"


def test_ur5_fault_example_runs(tmp_path):
    spec = importlib.util.spec_from_file_location("ur5_fault", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main(quick=True, out=tmp_path)
    k = out["alarm_index"]
    assert k is not None, "the stuck amplifier raised no alarm"
    assert out["replayed"]["t"][k] >= 0.5
    assert out["campaign"]["executed"] == 4
