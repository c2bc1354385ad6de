"""Checks of reports shared by the tests: is a reported violation a violated instance of
Theorem 1, and is a report well formed (DESIGN.md: one violation per violated entry,
sorted by entry)."""

from __future__ import annotations

import numpy as np

import qigraph as qg
from qigraph.report import theorem_count

__all__ = ["EXACT", "assert_valid", "assert_report_shape"]

EXACT = ("theorem", "product", "elementwise", "graph")
"""The methods that must report exactly Definition 2's violated entries."""


def assert_valid(v: qg.Violation, plant: qg.Plant, structure: qg.InformationStructure,
                 deltas: list[np.ndarray], *, arithmetic: str = "exact") -> None:
    """A reported violation is a violated instance of Theorem 1 (equation (binary_small)):
    the ranges, the three ones and the zero, read from ``structure.block`` and from
    ``plant.markov_pattern`` and from ``deltas`` (recomputed here from Fractions)."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    assert 1 <= v.k <= N - 1, v
    assert 0 <= v.j <= v.k - 1, v
    assert v.j + 1 <= v.h <= v.k, v
    assert 0 <= v.g <= v.h - v.j - 1, v
    assert 0 <= v.a < m and 0 <= v.d < m and 0 <= v.c < p and 0 <= v.b < p, v
    assert structure.block(v.k, v.h)[v.a, v.c], f"S_{{k,h}}[a,c] = 0 in {v}"
    assert plant.markov_pattern(v.g, arithmetic=arithmetic)[v.c, v.d], f"Delta_g[c,d] = 0 in {v}"
    if arithmetic == "exact":
        assert deltas[v.g][v.c, v.d], f"C A^g B [c,d] = 0 exactly in {v}"
    assert structure.block(v.h - v.g - 1, v.j)[v.d, v.b], f"S_{{h-g-1,j}}[d,b] = 0 in {v}"
    assert not structure.block(v.k, v.j)[v.a, v.b], f"S_{{k,j}}[a,b] = 1 in {v}"
    assert v.entry == (v.k, v.j, v.a, v.b) and v.l == v.h - v.g - 1


def assert_report_shape(report: qg.QIReport, *, method: str, horizon: int) -> None:
    """One violation per entry, sorted by entry, counted in ``violated_entries``;
    Theorem 1's count of inequalities whichever the method."""
    entries = [v.entry for v in report.violations]
    assert entries == sorted(set(entries)), "violations must be one per entry, sorted"
    assert report.violated_entries == len(entries)
    assert report.qi == (not entries)
    assert report.method == method and report.arithmetic == "exact"
    assert report.tolerance is None
    assert report.inequalities == theorem_count(horizon)  # the same for every method
    assert isinstance(report.examined, int) and report.examined >= 0
