"""Corollaries 1 and 2 against Theorem 1, through the harness of qigraph.testing.

Each reduced test is written out here with numpy integer products on the exact patterns
of tests.definition (Fractions), independently of qigraph.classes, and also taken as
qigraph implements it (``method="corollary"``); the harness looks for the smallest
plant and parameters where it disagrees with Theorem 1 and must find none.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import strategies as st

import qigraph as qg
from qigraph import strategies
from qigraph.testing import find_disagreement

from . import definition
from .strategies import examples


def _leq_product(*factors, bound) -> bool:
    out = np.asarray(factors[0], dtype=np.int64)
    for X in factors[1:]:
        out = ((out @ np.asarray(X, dtype=np.int64)) > 0).astype(np.int64)
    return not (out.astype(bool) & ~np.asarray(bound, dtype=bool)).any()


def corollary_1(plant, params) -> bool:
    """Corollary 1 with the horizon: S Delta_g S <= S for g in [0, min(n, N-1) - 1]."""
    S, N = params["S"], params["horizon"]
    deltas = definition.markov_patterns(plant, max(N - 1, 0))
    return all(_leq_product(S, deltas[g], S, bound=S) for g in range(min(plant.n, N - 1)))


def corollary_2(plant, params, *, r_max: int | None = None) -> bool:
    """Corollary 2 (eq. (17)) as printed: S Delta_g Z^r S <= Z^{g+r+1} S for g in
    [0, n-1], r in [0, D(Z)], g + r <= N - 2, with Z >= I and D(Z) the least r with
    Z^r = Z^{r+1}; only r <= r_max when given (a deliberately weakened test)."""
    S, N = params["S"], params["horizon"]
    m = S.shape[0]
    Z = np.asarray(params["Z"], dtype=bool) | np.eye(m, dtype=bool)
    powers = [np.eye(m, dtype=bool)]
    while len(powers) < 2 or not np.array_equal(powers[-1], powers[-2]):
        powers.append((powers[-1].astype(np.int64) @ Z.astype(np.int64)) > 0)
    D = len(powers) - 2

    def power(r):
        return powers[min(r, D)]

    def ZS(r):
        return (power(r).astype(np.int64) @ S.astype(np.int64)) > 0

    deltas = definition.markov_patterns(plant, max(N - 1, 0))
    r_top = D if r_max is None else min(D, r_max)
    return all(_leq_product(S, deltas[g], ZS(r), bound=ZS(g + r + 1))
               for g in range(plant.n) for r in range(r_top + 1) if g + r <= N - 2)


def sensing_params(plant):
    return st.fixed_dictionaries({"S": strategies.binary_matrices(plant.m, plant.p),
                                  "horizon": st.integers(1, plant.n + 2)})


def communication_params(plant):
    return st.fixed_dictionaries({"S": strategies.binary_matrices(plant.m, plant.p),
                                  "Z": strategies.binary_matrices(plant.m, plant.m),
                                  "horizon": st.integers(1, plant.n + 3)})


def build_sensing(p):
    return qg.sensing(p["S"], horizon=p["horizon"])


def build_communication(p):
    return qg.sensing_communication(p["S"], p["Z"], horizon=p["horizon"])


def test_corollary_1_with_the_horizon_agrees_with_theorem_1():
    for conjecture in (corollary_1,
                       lambda plant, p: qg.check(plant, build_sensing(p), method="corollary").qi):
        assert find_disagreement(build_sensing, conjecture, plants=strategies.plants(),
                                 params=sensing_params, max_examples=examples(300),
                                 rng=0) is None


COMMUNICATION_PLANTS = (strategies.plants(), strategies.plants(n=1, m=3, p=2))
"""Plants for Corollary 2: all small sizes, and one input more than outputs with n = 1,
where the communication terms r >= 1 decide (the first strategy rarely draws such a
case: 3000 examples of it miss the weakened test below, 300 of the second find it)."""


def test_corollary_2_agrees_with_theorem_1():
    """Corollary 2 as printed already bounds g + r by N - 2: no correction needed."""
    for conjecture in (corollary_2, lambda plant, p: qg.check(
            plant, build_communication(p), method="corollary").qi):
        for plants in COMMUNICATION_PLANTS:
            assert find_disagreement(build_communication, conjecture, plants=plants,
                                     params=communication_params,
                                     max_examples=examples(300), rng=0) is None


R_0_COUNTEREXAMPLE = (qg.Plant([[0]], [[1, 0, 0]], [[0], [1]]),
                      {"S": np.array([[0, 0], [0, 1], [1, 0]], bool),
                       "Z": np.array([[0, 0, 1], [0, 0, 0], [0, 0, 0]], bool),
                       "horizon": 3})
"""Corollary 2 without its communication terms (r = 0 only) says QI, Theorem 1 says not:
input 0 hears input 2 (Z[0, 2] = 1), so at time 1 input 0 knows y^0_0 (S[2, 0] = 1);
input 0 moves output 1 one step later (Delta_0[1, 0] = 1), which input 1 measures at
time 2, but input 1 never learns y^0_0.  Found by the search below and pinned here."""


def test_corollary_2_without_its_communication_terms_is_wrong():
    plant, params = R_0_COUNTEREXAMPLE
    assert corollary_2(plant, params, r_max=0)
    assert not corollary_2(plant, params)
    structure = build_communication(params)
    assert not qg.check(plant, structure, method="theorem").qi
    assert definition.violated_entries(plant, structure)


@pytest.mark.search
def test_the_harness_tells_corollary_2_from_its_r_0_part():
    """Power check: the same search finds that Corollary 2 without its communication
    terms (r = 0 only) is wrong, so "no disagreement" above is not for lack of cases."""
    found = find_disagreement(build_communication,
                              lambda plant, p: corollary_2(plant, p, r_max=0),
                              plants=COMMUNICATION_PLANTS[1], params=communication_params,
                              max_examples=examples(300), rng=0)
    assert found is not None and found.conjecture and not found.theorem
    assert definition.violated_entries(found.plant, found.structure)
