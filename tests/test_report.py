"""qigraph.report and qigraph.errors: the JSON of a report (DESIGN.md) and the words of a
violation (the paper's signaling reading of Theorem 1)."""

from __future__ import annotations

from pathlib import Path

import pytest

import qigraph as qg

ROOT = Path(__file__).resolve().parents[1]
FORGETTING = ROOT / "examples" / "not-qi-forgetting.toml"


def test_report_to_dict_and_numeric_tolerance():
    problem = qg.load(FORGETTING)
    report = qg.check(problem.plant, problem.structure, arithmetic="numeric", rtol=1e-6)
    out = report.to_dict()
    assert out["qi"] is False and out["arithmetic"] == "numeric" and out["tolerance"] == 1e-6
    assert out["violations"] == [{"k": 2, "h": 2, "g": 0, "j": 0, "a": 0, "c": 1, "d": 0, "b": 2}]
    assert set(out) == {"qi", "method", "arithmetic", "inequalities", "examined", "violations",
                        "violated_entries", "tolerance"}
    exact = qg.check(problem.plant, problem.structure).to_dict()
    assert "tolerance" not in exact and exact["arithmetic"] == "exact"


def test_violation_words():
    v = qg.Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)
    assert v.l == 1 and v.entry == (2, 0, 0, 2)
    assert v.inequality == "S_{2,2} Delta_0 S_{1,0} <= S_{2,0}"
    assert v.to_dict() == {"k": 2, "h": 2, "g": 0, "j": 0, "a": 0, "c": 1, "d": 0, "b": 2}
    assert "input 0 at time 2 does not know output 2 at time 0" in v.describe()


def test_violations_sort_by_entry():
    a = qg.Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)
    b = qg.Violation(k=1, h=1, g=0, j=0, a=1, c=0, d=0, b=0)
    assert sorted([a, b], key=lambda v: v.entry) == [b, a]
    with pytest.raises(AttributeError):
        a.k = 3  # frozen


def test_invalid_input_error_names_source_key_expected_found():
    err = qg.InvalidInputError("B", expected="3 rows", found="2 rows")
    assert str(err) == "B: expected 3 rows, found 2 rows" and err.source is None
    outer = err.within(prefix="plant", source="ex.toml")
    assert str(outer) == "ex.toml: plant.B: expected 3 rows, found 2 rows"
    assert (outer.key, outer.expected, outer.found, outer.source) == (
        "plant.B", "3 rows", "2 rows", "ex.toml")
    assert isinstance(outer, ValueError) and isinstance(outer, qg.QIGraphError)
    assert str(qg.InvalidInputError("", expected="x", found="y").within(prefix="file")) == (
        "file: expected x, found y")
