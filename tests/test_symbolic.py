"""The ``symbolic`` method (qigraph.symbolic): the generic verdict and the conditions
under which it changes, against exact checks at substituted rational values."""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest
import sympy
from hypothesis import event, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.qi import check_patterns, pattern_methods
from qigraph.symbolic import SymbolicPlant, analyze

from . import definition
from .strategies import examples, structures

a, b = sympy.symbols("a b")
ENTRIES = (0, 0, 0, 1, -1, 2, a, b, a - b, a * b, a + 1, b**2 - 2)


@st.composite
def symbolic_cases(draw):
    n, m, p = (draw(st.integers(1, 3)) for _ in range(3))
    cell = st.sampled_from(ENTRIES)
    A, B, C = ([[draw(cell) for _ in range(cols)] for _ in range(rows)]
               for rows, cols in ((n, n), (n, m), (p, n)))
    structure = draw(structures(m=m, p=p, horizon=draw(st.integers(1, 4))))
    return SymbolicPlant(A, B, C), structure


def _factor_vanishes(condition, point) -> bool:
    return condition.polynomial.subs(point) == 0


@settings(max_examples=examples(100))
@given(symbolic_cases(), st.lists(st.integers(-2, 2), min_size=2, max_size=2),
       st.lists(st.fractions(min_value=1, max_denominator=10**6), min_size=2, max_size=2))
def test_conditions_predict_the_exact_verdict(case, small, generic):
    """At a point where no listed polynomial vanishes, the exact patterns are the generic
    ones and the verdict is the generic verdict; where some vanish, exactly the entries
    they divide are zero, and where one vanishes its condition's verdict is the exact one
    (Definition 2 on the substituted plant, computed independently)."""
    plant, structure = case
    report = analyze(plant, structure, max_violations=None)
    N = structure.horizon
    generic_patterns = plant.generic_patterns(max(N - 1, 0))
    for values in (small, generic):
        point = {a: sympy.Rational(values[0]), b: sympy.Rational(values[1])}
        exact = plant.substitute({s: point[s] for s in plant.symbols})
        patterns = definition.markov_patterns(exact, max(N - 1, 0))
        vanishing = [c for c in report.conditions if _factor_vanishes(c, point)]
        expected = [np.array(D) for D in generic_patterns]
        for c in vanishing:
            for g, cc, d in c.entries:
                expected[g][cc, d] = False
        assert all(np.array_equal(x, y) for x, y in zip(patterns, expected, strict=True))
        qi = definition.is_qi(exact, structure)
        event(f"{len(vanishing)} vanishing; generic {'QI' if report.qi else 'not QI'}, "
              f"here {'QI' if qi else 'not QI'}")
        if not vanishing:
            assert qi == report.qi
        elif len({c.entries for c in vanishing}) == 1:
            assert qi == vanishing[0].qi
            assert len(definition.violated_entries(exact, structure)) == vanishing[0].violated_entries
    if report.qi:  # fewer ones in Delta only remove terms: nothing changes a QI verdict
        assert not any(c.changes for c in report.conditions)
    assert report.violated_entries == len(
        {v.entry for v in report.violations})


@settings(max_examples=examples(50))
@given(symbolic_cases())
def test_generic_verdict_equals_the_verdict_at_random_rationals(case):
    """Generic means: off a measure-zero set.  At a point with large random rationals
    (no listed polynomial vanishes there) the exact check agrees with the generic one."""
    plant, structure = case
    report = qg.check(plant, structure, method="symbolic")
    rng = np.random.default_rng(0)
    point = {s: sympy.Rational(int(rng.integers(1, 10**9)), int(rng.integers(1, 10**9)))
             for s in plant.symbols}
    assert not any(c.polynomial.subs(point) == 0 for c in report.conditions)
    exact = qg.check(plant.substitute(point), structure, method="theorem")
    assert exact.qi == report.qi and exact.violated_entries == report.violated_entries


def test_rational_plant_has_no_conditions():
    problem = qg.load("examples/not-qi-forgetting.toml")
    report = qg.check(problem.plant, problem.structure, method="symbolic")
    theorem = qg.check(problem.plant, problem.structure, method="theorem")
    assert report.conditions == () and report.qi == theorem.qi
    assert report.violations == theorem.violations and report.method == "symbolic"
    assert json.loads(json.dumps(report.to_dict()))["conditions"] == []


def test_cancellation_by_parameters():
    """C A^g B (0, 0) = (a - b) ... : the structure is generically not QI and becomes QI
    exactly on a = b; to_dict spells the condition out."""
    plant = SymbolicPlant([[0, 0], [1, 0]], [[a, 0], [b, 1]], [[1, 0], [-1, 1]])
    structure = qg.sensing([[1, 0], [0, 1]], horizon=2)
    report = qg.check(plant, structure, method="symbolic")
    assert plant.markov_parameters(1) == [[[a, 0], [b - a, 1]]]
    assert not report.qi
    [condition] = [c for c in report.conditions if c.changes]
    assert condition.polynomial == a - b and condition.entries == ((0, 1, 0),) and condition.qi
    assert condition.to_dict() == {"polynomial": "a - b", "entries": [[0, 1, 0]], "qi": True,
                                   "violated_entries": 0}
    assert qg.check(plant.substitute({"a": 3, "b": 3}), structure).qi
    assert not qg.check(plant.substitute({"a": 3, "b": Fraction(1, 2)}), structure).qi


@pytest.mark.parametrize("call, message", [
    (lambda: SymbolicPlant([[1 / a]], [[1]]), "A: expected polynomial entries"),
    (lambda: SymbolicPlant([[0.5]], [[1]]), r"A\[0\]\[0\]: expected an exact entry"),
    (lambda: SymbolicPlant([[0.1 * a]], [[1]]), r"A\[0\]\[0\]: expected an exact entry .*"
     "without floats, found 0.1"),
    (lambda: SymbolicPlant([[a]], [[sympy.Float(2)]]), r"B\[0\]\[0\]: expected an exact"),
    (lambda: SymbolicPlant([[None]], [[1]]), r"A\[0\]\[0\]: expected an exact entry"),
    (lambda: SymbolicPlant([[a]], [[1]]).substitute({"a": 1, "b": 2}),
     r"values: expected only the plant's symbols \(a\), found b"),
    (lambda: SymbolicPlant([[0, 1]], [[1]]), "A: expected a non-empty square matrix"),
    (lambda: SymbolicPlant([[a]], [[1], [1]]), "B: expected a non-empty rectangular matrix with n = 1 rows"),
    (lambda: SymbolicPlant([[a]], [[1]], [[1, 0]]), "C: expected a non-empty rectangular matrix"
     " with n = 1 columns"),
    (lambda: SymbolicPlant([[a]], [[1]]).substitute({}), "values: expected a value for every"),
    (lambda: analyze(SymbolicPlant([[a]], [[1]]), qg.sensing([[1, 1]], horizon=2)),
     "structure: expected blocks of shape"),
    (lambda: qg.check(SymbolicPlant([[a]], [[1]]), qg.sensing([[1]], horizon=2),
                      method="symbolic", arithmetic="numeric"), "arithmetic: expected 'exact'"),
])
def test_bad_input(call, message):
    with pytest.raises(qg.InvalidInputError, match=message):
        call()


def test_check_patterns_is_check_on_the_plants_patterns():
    """The public path the symbolic method decides through (qigraph.qi.check_patterns):
    given a rational plant's exact patterns, every method it runs reports what check
    reports on the plant."""
    for path in ("examples/not-qi-forgetting.toml", "examples/paper-example-1.toml",
                 "examples/sensing-communication-ring.toml"):
        problem = qg.load(path)
        N = problem.structure.horizon
        deltas = problem.plant.markov_patterns(N)
        for method in pattern_methods():
            got = check_patterns(problem.structure, deltas, method=method, max_violations=None)
            want = qg.check(problem.plant, problem.structure, method=method, max_violations=None)
            assert got == want, (path, method)
    st = qg.sensing([[1, 1]], horizon=3)
    for call, message in (
            (lambda: check_patterns(st, [[[1]]]), "deltas: expected at least 2 patterns"),
            (lambda: check_patterns(st, [[[1], [1]]] * 2, method="corollary"),
             "method: expected one of theorem"),
            (lambda: check_patterns(st, [[[1, 1]]] * 2), r"deltas\[0\]: expected"),
            (lambda: check_patterns("S", [[[1]]]), "structure: expected")):
        with pytest.raises(qg.InvalidInputError, match=message):
            call()
