"""qigraph.testing: the harness that checks a conjectured reduced test against Theorem 1."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import strategies as st

import qigraph as qg
from qigraph import binary, strategies
from qigraph.testing import Disagreement, disagreement, find_disagreement

from . import definition


def printed_corollary_1(plant, params) -> bool:
    """Corollary 1 as printed: S Delta_g S <= S for every g in [0, n-1]."""
    S = binary.as_binary(params["S"])
    return all(binary.leq(binary.chain(S, plant.markov_pattern(g), S), S)
               for g in range(plant.n))


def build_sensing(params):
    return qg.sensing(params["S"], horizon=params["horizon"])


def sensing_params(low: int):
    def draw(plant):
        return st.fixed_dictionaries({"S": strategies.binary_matrices(plant.m, plant.p),
                                      "horizon": st.integers(low, plant.n + 1)})
    return draw


@pytest.mark.search
def test_finds_the_printed_corollary_1_horizon_bug():
    """Over all small sizes the harness shrinks to the smallest disagreement of all,
    N = 1 (no inequality: everything is QI) with n = 1, m = p = 2; asked for N >= 2 on
    n = m = p = 2 (the least sizes with a counterexample, docs/theory.rst) it finds
    N = 2 <= n.  Both are QI by Definition 2, computed independently."""
    found = find_disagreement(build_sensing, printed_corollary_1,
                              plants=strategies.plants(max_states=2, max_signals=2),
                              params=sensing_params(1), rng=0)
    assert isinstance(found, Disagreement) and found.seed == 0
    assert (found.plant.n, found.plant.m, found.plant.p, found.structure.horizon) == (1, 2, 2, 1)
    assert found.conjecture is False and found.theorem is True and found.violations == ()
    assert definition.is_qi(found.plant, found.structure)
    found = find_disagreement(build_sensing, printed_corollary_1,
                              plants=strategies.plants(n=2, m=2, p=2), params=sensing_params(2),
                              rng=1)
    assert found.structure.horizon == 2 and not found.conjecture and found.theorem
    assert definition.is_qi(found.plant, found.structure)
    nonzero = [x for M in (found.plant.A, found.plant.B, found.plant.C) for x in M.flat if x]
    assert nonzero == [1, 1, 1]  # shrunk: C A B has one entry, through one path
    assert "the conjecture says not QI, Theorem 1 says QI: n=2" in found.describe()


def test_the_smallest_counterexample_is_a_disagreement():
    """The search below shrinks to N = 1 with n = 1, m = p = 2: no inequality, so QI,
    while the printed Corollary 1 asks S Delta_0 S <= S, and Delta_0 is all ones
    (pinned here)."""
    plant = qg.Plant([[1]], [[1, 1]], [[1], [1]])
    params = {"S": np.array([[0, 1], [1, 0]], bool), "horizon": 1}
    found = disagreement(build_sensing, printed_corollary_1, plant, params)
    assert found is not None and found.conjecture is False and found.theorem is True
    assert found.violations == () and definition.is_qi(plant, found.structure)


def test_the_docs_counterexample_is_a_disagreement():
    """docs/theory.rst: n = 2, A = [[0, 0], [1, 0]], B = C = I, S = I, N = 2."""
    plant = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    params = {"S": np.eye(2, dtype=bool), "horizon": 2}
    found = disagreement(build_sensing, printed_corollary_1, plant, params)
    assert found is not None and not found.conjecture and found.theorem
    assert disagreement(build_sensing, printed_corollary_1, plant, {**params, "horizon": 3}) is None


def test_reports_theorem_violations_and_the_seed():
    plant = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    found = disagreement(lambda S: qg.sensing(S, horizon=3), lambda plant, S: True, plant,
                         [[1, 0], [0, 1]])
    assert found.theorem is False and found.violations == (
        qg.Violation(k=2, h=2, g=1, j=0, a=1, c=1, d=0, b=0),)
    assert "e.g. input 1 at time 2 knows output 1" in found.describe()
    small = strategies.plants(max_states=1, max_signals=2)
    a, b = (find_disagreement(build_sensing, lambda plant, p: False, plants=small,
                              params=sensing_params(1), rng=5) for _ in range(2))
    assert a.describe() == b.describe() and a.seed == 5 and a.theorem and not a.conjecture


def test_none_when_the_conjecture_is_theorem_1():
    found = find_disagreement(
        build_sensing, lambda plant, p: qg.check(plant, build_sensing(p), method="product").qi,
        plants=strategies.plants(max_states=2), params=sensing_params(1), max_examples=50, rng=0)
    assert found is None


def test_a_numpy_bool_verdict_is_a_verdict():
    """A conjecture written with numpy returns numpy's bool, ``(X <= S).all()``."""
    plant = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    params = {"S": np.eye(2, dtype=bool), "horizon": 3}
    found = disagreement(build_sensing, lambda plant, p: np.True_, plant, params)
    assert found is not None and found.conjecture is True and found.theorem is False


@pytest.mark.parametrize("builder, conjecture, message", [
    (lambda p: "not a structure", lambda plant, p: True, "builder: expected a function"),
    (build_sensing, lambda plant, p: 1, "conjecture: expected a function returning a bool"),
])
def test_bad_callables(builder, conjecture, message):
    plant = qg.Plant([[0]], [[1]])
    with pytest.raises(qg.InvalidInputError, match=message):
        disagreement(builder, conjecture, plant, {"S": [[1]], "horizon": 2})


def test_bad_max_examples():
    with pytest.raises(qg.InvalidInputError, match="max_examples"):
        find_disagreement(build_sensing, printed_corollary_1, plants=strategies.plants(),
                          params=sensing_params(1), max_examples=0)
