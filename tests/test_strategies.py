"""qigraph.strategies: the public hypothesis strategies, checked against Definition 2 and
against the tests' own, independent closure (tests/strategies.py)."""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import find, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph import strategies

from . import definition
from .strategies import close, examples


@settings(max_examples=examples(60))
@given(st.data())
def test_plants_have_the_requested_sizes_and_exact_entries(data):
    n, m, p = (data.draw(st.one_of(st.none(), st.integers(1, 3))) for _ in range(3))
    plant = data.draw(strategies.plants(n=n, m=m, p=p))
    for want, got in ((n, plant.n), (m, plant.m), (p, plant.p)):
        assert want is None or want == got
    assert 1 <= plant.n <= 4 and 1 <= plant.m <= 3 and 1 <= plant.p <= 3
    for M in (plant.A, plant.B, plant.C):
        assert all(isinstance(x, Fraction) for x in M.flat)


@settings(max_examples=examples(30))
@given(st.data())
def test_density_zero_and_one(data):
    empty = data.draw(strategies.plants(density=0))
    assert not any(x for M in (empty.A, empty.B, empty.C) for x in M.flat)
    full = data.draw(strategies.plants(density=1))  # small_rationals() are nonzero
    assert all(x for M in (full.A, full.B, full.C) for x in M.flat)
    assert not data.draw(strategies.binary_matrices(2, 3, density=0)).any()
    assert data.draw(strategies.binary_matrices(2, 3, density=1)).all()


@settings(max_examples=examples(40))
@given(strategies.plants(cancellations=True, entries=st.sampled_from([1, -2, Fraction(1, 3)])))
def test_cancellation_plants_cancel(plant):
    """C A^g B (0, 0) = 0 exactly for every g, while Struct(C) Struct(B) (0, 0) = 1."""
    exact = definition.markov_parameters(plant, plant.n + 2)
    assert all(M[0][0] == 0 for M in exact)
    assert plant.markov_pattern(0, arithmetic="structural")[0, 0]
    assert all(isinstance(x, Fraction) for x in plant.A.flat)


@pytest.mark.parametrize("kind", strategies.KINDS)
@settings(max_examples=examples(15))
@given(data=st.data())
def test_structures_of_each_kind(kind, data):
    m, p, N = (data.draw(st.integers(1, 3)) for _ in range(3))
    structure = data.draw(strategies.structures(kind=kind, m=m, p=p, horizon=N))
    assert structure.kind == kind
    assert (structure.inputs, structure.outputs, structure.horizon) == (m, p, N)


def _draw(strategy):
    return find(strategy, lambda x: True)


def test_bad_arguments_raise():
    with pytest.raises(qg.InvalidInputError, match="kind: expected one of blocks"):
        _draw(strategies.structures(kind="ring", m=1, p=1, horizon=1))
    with pytest.raises(qg.InvalidInputError, match="density"):
        _draw(strategies.plants(density=2))
    with pytest.raises(qg.InvalidInputError, match="n: expected an integer"):
        _draw(strategies.plants(n=0))
    with pytest.raises(qg.InvalidInputError, match="n >= 2 for a cancellation"):
        _draw(strategies.plants(n=1, cancellations=True))


@settings(max_examples=examples(80))
@given(strategies.qi_problems())
def test_qi_problems_are_qi_by_definition_2_and_round_trip(problem):
    """Every drawn problem is QI by Definition 2 (computed independently), and its
    ``to_dict()`` is a problem file that reads back to the same plant and structure."""
    assert definition.is_qi(problem.plant, problem.structure)
    back = qg.loads(json.dumps(problem.to_dict()), format="json")
    assert back.plant == problem.plant and back.structure == problem.structure
    assert back.structure.kind == problem.structure.kind


@settings(max_examples=examples(80))
@given(strategies.plants(max_states=3), st.data())
def test_class_closure_agrees_with_the_tests_closure(plant, data):
    """The public closure (qigraph's kernel) and the tests' (tests.definition's Fractions
    and plain numpy) give the same QI structure of the class; for the classes closed
    under the stacked closure it is the least QI structure containing the drawn one."""
    structure = data.draw(strategies.structures(m=plant.m, p=plant.p, max_horizon=4))
    closed = strategies.class_closure(plant, structure)
    assert closed == close(plant, structure)
    assert closed.kind == structure.kind and structure.issubset(closed)
    assert strategies.class_closure(plant, closed) == closed  # QI: its own closure
    if structure.kind not in ("sensing", "sensing-communication"):
        assert np.array_equal(closed.stacked(), close(plant, qg.InformationStructure.from_stacked(
            structure.stacked(), horizon=structure.horizon, inputs=plant.m,
            outputs=plant.p)).stacked())


def test_sensing_communication_closure_is_qi_but_not_always_least():
    """The docstring's caveat, pinned: Delta_0 = [[0, 0], [0, 1]] (input 1 moves output
    1), S = I, Z = [[1, 0], [1, 1]] (input 1 hears input 0), N = 3.  S Delta_0 Z S =
    [[0, 0], [1, 1]] <= Z S: Corollary 2 holds, the structure is QI; but it is not <= S,
    so the closure adds S[1, 0]."""
    plant = qg.Plant([[0]], [[0, 1]], [[0], [1]])
    structure = qg.sensing_communication([[1, 0], [0, 1]], [[1, 0], [1, 1]], horizon=3)
    assert definition.is_qi(plant, structure)
    closed = strategies.class_closure(plant, structure)
    assert definition.is_qi(plant, closed) and structure.issubset(closed)
    assert closed.parameters["S"].astype(int).tolist() == [[1, 0], [1, 1]]


@pytest.mark.search
def test_shrinking_gives_small_examples():
    """Sizes are drawn first, small first, from grids that do not move when a size
    shrinks, and entries shrink to zero or to 1: the shrunk plant with a nonzero C A B
    has exactly the three entries that make it, all equal to 1; the shrunk QI problem
    with three facts is the smallest closure that has them."""
    plant = find(strategies.plants(), lambda plant: plant.markov_pattern(1).any())
    nonzero = [x for M in (plant.A, plant.B, plant.C) for x in M.flat if x]
    assert nonzero == [1, 1, 1]
    problem = find(strategies.qi_problems(kind="sensing", max_states=2, max_horizon=3),
                   lambda pr: pr.structure.stacked().sum() >= 3)
    tree = problem.to_dict()  # e.g. S = [[1]] with N = 2, or S = [[1, 1, 1]] with N = 1
    assert problem.structure.stacked().sum() == 3 and problem.structure.horizon <= 2
    assert not any(x for key in "ABC" for row in tree["plant"][key] for x in row)
    S = find(strategies.binary_matrices(3, 3), lambda S: S[2, 2])
    assert np.argwhere(S).tolist() == [[2, 2]]
