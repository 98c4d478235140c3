"""Fault trees from Python (ftarm-fta): the two-train system by hand (P = 0.646 exactly, four
minimal cut sets, rare event 1.2), SCRAM's own test inputs against the values its tests
assert (crates/fta/tests/expected/scram.json, the Rust tests' reference; the inputs are read
from ../shared/data/fta/scram/, never copied into the repository), and the errors."""

import json
import math

import pytest

import ftarm
from conftest import ROOT

SCRAM = ROOT.parent / "shared" / "data" / "fta" / "scram"
EXPECTED = json.loads((ROOT / "crates" / "fta" / "tests" / "expected" / "scram.json").read_text())

TWO_TRAINS = """<opsa-mef><define-fault-tree name="TwoTrains">
  <define-gate name="Top"><and><gate name="T1"/><gate name="T2"/></and></define-gate>
  <define-gate name="T1"><or><basic-event name="V1"/><basic-event name="P1"/></or></define-gate>
  <define-gate name="T2"><or><basic-event name="V2"/><basic-event name="P2"/></or></define-gate>
  <define-basic-event name="V1"><float value="0.4"/></define-basic-event>
  <define-basic-event name="V2"><float value="0.5"/></define-basic-event>
  <define-basic-event name="P1"><float value="0.6"/></define-basic-event>
  <define-basic-event name="P2"><float value="0.7"/></define-basic-event>
</define-fault-tree></opsa-mef>"""


def test_two_trains_by_hand():
    ft = ftarm.FaultTree.from_text(TWO_TRAINS, name="two-train.xml")
    # P(T1) = 1 - (1 - 0.4)(1 - 0.6) = 0.76, P(T2) = 1 - 0.5·0.3 = 0.85, P = 0.646.
    assert abs(ft.probability - 0.646) < 1e-15
    assert ft.top == "Top" and ft.coherent and ft.model == "TwoTrains"
    assert sorted(ft.events) == ["P1", "P2", "V1", "V2"]
    sets = sorted(sorted(s) for s in ft.minimal_cut_sets())
    assert sets == [["P1", "P2"], ["P1", "V2"], ["P2", "V1"], ["V1", "V2"]]
    assert ft.cut_set_count() == 4 and ft.cut_sets_by_order() == [0, 0, 4]
    assert abs(ft.rare_event() - 1.2) < 1e-12
    # The min-cut upper bound 1 - Π(1 - P(C)) over the four products.
    mcub = 1 - (1 - 0.42) * (1 - 0.3) * (1 - 0.28) * (1 - 0.2)
    assert abs(ft.mcub() - mcub) < 1e-12
    imp = {r["event"]: r for r in ft.importance()}
    # Birnbaum of V1: P(top | V1) - P(top | not V1) = 0.85 - 0.6·0.85.
    assert abs(imp["V1"]["birnbaum"] - 0.4 * 0.85) < 1e-12
    s = ft.summary()
    assert s["probability"] == ft.probability and s["cut_sets"] == 4


def scram_cases():
    return [c for c in EXPECTED["cases"] if "p" in c or "mcs" in c]


@pytest.mark.parametrize("case", scram_cases(), ids=lambda c: c["name"])
def test_scram_reference(case):
    paths = [SCRAM / p for p in case["inputs"]]
    if not all(p.exists() for p in paths):
        pytest.skip(f"SCRAM's inputs are not in {SCRAM}")
    ft = ftarm.FaultTree.load(paths if len(paths) > 1 else paths[0])
    if "p" in case:
        rel, ab = case.get("p_rel"), case.get("p_abs")
        tol = rel * abs(case["p"]) if rel is not None else ab
        assert abs(ft.probability - case["p"]) <= tol, (ft.probability, case["p"])
    if "mcs" in case:
        got = sorted(sorted(s) for s in ft.minimal_cut_sets(max_sets=100_000))
        assert got == sorted(sorted(s) for s in case["mcs"])
    # SCRAM's importance of a non-coherent tree is over its prime implicants; the binding's
    # importance() is over the minimal cut sets, so only the coherent cases are compared.
    table = {} if case.get("prime_implicants") else case.get("importance", {})
    for event, want in table.items():
        r = {x["event"]: x for x in ft.importance()}[event]
        occ, mif, cif, dif, raw, rrw = want
        rel = case["importance_rel"]
        assert r["occurrence"] == occ
        for name, got, w in [("dif", r["diagnostic"], dif), ("mif", r["birnbaum"], mif),
                             ("cif", r["criticality"], cif), ("raw", r["raw"], raw),
                             ("rrw", r["rrw"], rrw)]:
            assert math.isclose(got, w, rel_tol=rel), (event, name, got, w)


def test_errors_are_the_crate_exception_with_the_cli_line(tmp_path):
    bad = TWO_TRAINS.replace('<basic-event name="P2"/>', '<basic-event name="P3"/>')
    with pytest.raises(ftarm.FtaError, match="gate `T2` refers to undefined basic event `P3`"):
        ftarm.FaultTree.from_text(bad, name="bad.xml")
    with pytest.raises(ftarm.FtaError):
        ftarm.FaultTree.load(tmp_path / "none.xml")
    ft = ftarm.FaultTree.from_text(TWO_TRAINS)
    with pytest.raises(ftarm.FtaError, match="more than max_sets = 2"):
        ft.minimal_cut_sets(max_sets=2)
    with pytest.raises(ftarm.FtaError, match="mission_time"):
        ftarm.FaultTree.from_text(TWO_TRAINS, mission_time=-1.0)
