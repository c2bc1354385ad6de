"""Every exact method of :func:`qigraph.check` against Definition 2, and against each other.

The reference is :mod:`tests.definition`: Definition 2 of the paper decided directly on
the exact stacked :math:`\\mathbf{CB}` (Fractions) by bilinearity, sharing no code with
qigraph's checker.
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.classes import REDUCED_TESTS

from .. import definition
from ..strategies import cases, examples, plants, structures
from ..validity import EXACT, assert_report_shape, assert_valid


@settings(max_examples=examples(400))
@given(cases())
def test_every_method_agrees_with_definition_2(case):
    """Theorem 1 (and its stacked, entrywise and graph forms, and the corollaries) decide
    Definition 2: the verdicts agree, and theorem, product, elementwise and graph report
    exactly the entries at which :math:`\\mathbf L\\,\\mathbf{CB}\\,\\mathbf L'` can leave
    Sparse(S); every reported violation is a valid instance of Theorem 1."""
    plant, structure = case.plant, case.structure
    reference = definition.violated_entries(plant, structure)
    event(f"{structure.kind}: {'QI' if not reference else 'not QI'}")
    if case.mode == "closed":
        assert not reference, "a closure (S >= S Delta S) must be QI by Definition 2"
    deltas = definition.markov_patterns(plant, structure.horizon)
    for method in EXACT:
        report = qg.check(plant, structure, method=method, max_violations=None)
        assert_report_shape(report, method=method, horizon=structure.horizon)
        assert {v.entry for v in report.violations} == reference, method
        for v in report.violations:
            assert_valid(v, plant, structure, deltas)
    methods = ["auto"] + (["corollary"] if structure.kind in REDUCED_TESTS else [])
    for method in methods:
        report = qg.check(plant, structure, method=method, max_violations=None)
        assert report.qi == (not reference), method
        if method == "auto":  # the corollary when the class has one, else an exact method
            chosen = ("corollary",) if structure.kind in REDUCED_TESTS else EXACT
            assert report.method in chosen
        assert_report_shape(report, method=report.method if method == "auto" else method,
                            horizon=structure.horizon)
        assert {v.entry for v in report.violations} <= reference
        for v in report.violations:
            assert_valid(v, plant, structure, deltas)
    if structure.kind not in REDUCED_TESTS:
        with pytest.raises(qg.InvalidInputError, match="reduced test"):
            qg.check(plant, structure, method="corollary")


@settings(max_examples=examples(120))
@given(cases(), st.integers(0, 2**32 - 1))
def test_definition_2_with_explicit_matrices(case, seed):
    """The reference itself, against Definition 2 with explicit matrices: for random exact
    L, L' in Sparse(S), L CB L' is nonzero outside S only at violated entries (always), and
    at every violated entry for generic L, L' (a nonzero polynomial of degree 2: by
    Schwartz-Zippel a draw misses with probability below 1e-5, so one retry is allowed);
    and the single-entry witness of every reported violation leaves Sparse(S)."""
    plant, structure = case.plant, case.structure
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    cb = definition.stacked_cb(plant, N)
    S = definition.stacked_s(structure)
    reference = definition.violated_entries(plant, structure, cb=cb)
    expected = {(k * m + a, j * p + b) for k, j, a, b in reference}
    rng = random.Random(seed)
    for _attempt in range(2):
        outside = definition.product_outside(definition.random_member(S, rng), cb,
                                             definition.random_member(S, rng), S)
        assert set(outside) <= expected
        if set(outside) == expected:
            break
    else:
        pytest.fail(f"random L, L' missed violated entries {expected - set(outside)}")
    report = qg.check(plant, structure, method="theorem", max_violations=None)
    for v in report.violations:
        L, Lp, entry = definition.witness(v, m=m, p=p, N=N)
        outside = definition.product_outside(L, cb, Lp, S)
        assert list(outside) == [entry], v
        assert outside[entry] == definition.markov_parameters(plant, v.g + 1)[v.g][v.c][v.d]


@settings(max_examples=examples(150))
@given(cases())
def test_structural_arithmetic_over_approximates_exact(case):
    """Struct(C) Struct(A)^g Struct(B) contains Struct(C A^g B), so every exact violation
    is a structural one and structural QI implies exact QI (DESIGN.md, Arithmetic)."""
    plant, structure = case.plant, case.structure
    N = structure.horizon
    exact = definition.markov_patterns(plant, N)
    for g, pattern in enumerate(plant.markov_patterns(N, arithmetic="structural")):
        assert not (exact[g] & ~pattern).any(), g
    report_s = qg.check(plant, structure, method="theorem", arithmetic="structural",
                        max_violations=None)
    report_e = qg.check(plant, structure, method="theorem", max_violations=None)
    assert report_s.arithmetic == "structural"
    assert {v.entry for v in report_e.violations} <= {v.entry for v in report_s.violations}
    if report_s.qi:
        assert report_e.qi
    deltas = plant.markov_patterns(N, arithmetic="structural")
    for v in report_s.violations:
        assert_valid(v, plant, structure, list(deltas), arithmetic="structural")


@settings(max_examples=examples(60))
@given(plants(rational=False))
def test_numeric_arithmetic_is_exact_on_small_integer_plants(plant):
    """With integer entries in -2..2 and n <= 4, every nonzero C A^g B entry is an integer
    of magnitude >= 1 and its scale |C| |A|^g |B| is far below 1/rtol: the ``numeric``
    pattern equals the exact one (and a float residue of an exact zero is below rtol)."""
    exact = definition.markov_patterns(plant, 5)
    numeric = plant.markov_patterns(5, arithmetic="numeric")
    for g in range(5):
        assert np.array_equal(exact[g], numeric[g]), g


@settings(max_examples=examples(200))
@given(plants(), st.data())
def test_corollaries_with_the_horizon_equal_theorem_1_for_every_horizon(plant, data):
    """Corollaries 1 and 2 with g <= min(n, N-1) - 1 decide QI for every horizon N, also
    N <= n where the printed Corollary 1 (g <= n-1) is stricter than QI; and Corollary D
    (time-varying delays change with N: tests/test_delays.py)."""
    kind = data.draw(st.sampled_from(("sensing", "sensing-communication", "delays")))
    base = data.draw(structures(m=plant.m, p=plant.p, horizon=1, kind=kind))
    par = base.parameters
    for N in range(1, plant.n + 3):
        if kind == "sensing":
            structure = qg.sensing(par["S"], horizon=N)
        elif kind == "delays":
            structure = qg.delays(par["delays"], horizon=N)
        else:
            structure = qg.sensing_communication(par["S"], par["Z"], horizon=N)
        corollary = qg.check(plant, structure, method="corollary")
        theorem = qg.check(plant, structure, method="theorem")
        assert corollary.qi == theorem.qi == definition.is_qi(plant, structure), N
