"""The lemmas of the paper, and the facts its proofs use, each as a property.

Extends tests/properties/test_agreement.py (every method against Definition 2 on the
tests' own cases): here the public strategies of qigraph.strategies draw the problems,
and the lemmas are tested on their own.
"""

from __future__ import annotations

from hypothesis import event, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph import binary, strategies
from qigraph.classes import REDUCED_TESTS

from .. import definition
from ..strategies import cases, close, examples, weaken
from ..validity import EXACT

ALL_EXACT = (*EXACT, "symbolic")


@settings(max_examples=examples(150))
@given(strategies.qi_problems())
def test_public_qi_problems_are_qi_by_every_method(problem):
    """Every exact method, the class's reduced test, sampling and Definition 2 agree that
    a drawn QI problem is QI."""
    plant, structure = problem.plant, problem.structure
    assert definition.is_qi(plant, structure)
    methods = [*ALL_EXACT, "sampling"] + (["corollary"] if structure.kind in REDUCED_TESTS
                                          else [])
    for method in methods:
        assert qg.check(plant, structure, method=method).qi, method


@settings(max_examples=examples(150))
@given(strategies.plants(), st.data(), st.integers(0, 10**6), st.integers(0, 2**32))
def test_one_fact_less_every_method_agrees_with_definition_2(plant, data, index, seed):
    """A QI closure with one of the facts the closure added taken out again is often not
    QI; the methods (and one sample) report exactly Definition 2's violated entries,
    whatever the class."""
    original = data.draw(strategies.structures(m=plant.m, p=plant.p))
    structure = weaken(strategies.class_closure(plant, original), index, original)
    reference = definition.violated_entries(plant, structure)
    event(f"{structure.kind}: {'QI' if not reference else 'not QI'}")
    for method in ALL_EXACT:
        report = qg.check(plant, structure, method=method, max_violations=None)
        assert {v.entry for v in report.violations} == reference, method
    sampled = qg.check(plant, structure, method="sampling", rng=seed, max_violations=None)
    assert {v.entry for v in sampled.violations} == reference
    if structure.kind in REDUCED_TESTS:
        assert qg.check(plant, structure, method="corollary").qi == (not reference)


@settings(max_examples=examples(100))
@given(strategies.plants(max_states=3), st.data())
def test_reduced_tests_equal_theorem_1_equal_definition_2_at_every_horizon(plant, data):
    """For each class with a reduced test, the same parameters at every horizon
    N = 1..n+3 (short horizons N <= n included): corollary == theorem == Definition 2.
    For the other classes, theorem == product == Definition 2 at every horizon of a
    delay matrix (the builder is horizon-free)."""
    S = data.draw(strategies.binary_matrices(plant.m, plant.p))
    Z = data.draw(strategies.binary_matrices(plant.m, plant.m))
    d = [[data.draw(st.one_of(st.integers(0, 3), st.just("inf"))) for _ in range(plant.p)]
         for _ in range(plant.m)]
    for N in range(1, plant.n + 4):
        for structure in (qg.sensing(S, horizon=N), qg.sensing_communication(S, Z, horizon=N)):
            qi = definition.is_qi(plant, structure)
            assert qg.check(plant, structure, method="corollary").qi == qi, (structure.kind, N)
            assert qg.check(plant, structure, method="theorem").qi == qi, (structure.kind, N)
        structure = qg.delays(d, horizon=N)
        qi = definition.is_qi(plant, structure)
        assert qg.check(plant, structure, method="theorem").qi == qi
        assert qg.check(plant, structure, method="product").qi == qi


@settings(max_examples=examples(200))
@given(st.data())
def test_monotonicity_lemma(data):
    """Section 2.1: for binary matrices, X <= Y implies ZX <= ZY and XZ <= YZ
    (qigraph.binary's product and order)."""
    r, c, k = (data.draw(st.integers(1, 5)) for _ in range(3))
    Y = data.draw(strategies.binary_matrices(r, c))
    X = Y & data.draw(strategies.binary_matrices(r, c))
    assert binary.leq(X, Y)
    Zl = data.draw(strategies.binary_matrices(k, r))
    Zr = data.draw(strategies.binary_matrices(c, k))
    assert binary.leq(binary.product(Zl, X), binary.product(Zl, Y))
    assert binary.leq(binary.product(X, Zr), binary.product(Y, Zr))


@settings(max_examples=examples(150))
@given(strategies.plants(cancellations=None), st.integers(0, 6))
def test_cayley_hamilton_truncation(plant, extra):
    r"""For g >= n, Delta_g <= Delta_0 + ... + Delta_{n-1}: A^g is a combination of
    I, ..., A^{n-1} (Cayley-Hamilton).  Structurally too: a walk of length g >= n in the
    graph of A contains a path of length <= n - 1 between the same ends.  So
    S Delta_g S <= S for g < n gives it for every g (monotonicity), which is why the
    reduced tests stop at g = n - 1."""
    n = plant.n
    g = n + extra
    for arithmetic in ("exact", "structural"):
        patterns = plant.markov_patterns(g + 1, arithmetic=arithmetic)
        assert binary.leq(patterns[g], binary.add(patterns[:n])), arithmetic
    exact = definition.markov_patterns(plant, g + 1)
    assert binary.leq(exact[g], binary.add(exact[:n]))


@settings(max_examples=examples(100))
@given(strategies.plants(), st.data())
def test_qi_structures_are_closed_under_intersection(plant, data):
    """If S1 and S2 are QI then so is S1 and S2: (S1 & S2) Delta (S1 & S2) <= S_i Delta
    S_i <= S_i for both (monotonicity).  Hence the closure is unique."""
    N = data.draw(st.integers(1, 4))
    kind = data.draw(st.sampled_from(("blocks", "sensing", "delays", "events")))
    first, second = (strategies.class_closure(plant, data.draw(strategies.structures(
        m=plant.m, p=plant.p, horizon=N, kind=kind))) for _ in range(2))
    both = qg.InformationStructure.from_stacked(first.stacked() & second.stacked(), horizon=N,
                                                inputs=plant.m, outputs=plant.p)
    event(f"intersection {'smaller' if both != first and both != second else 'one of them'}")
    assert definition.is_qi(plant, first) and definition.is_qi(plant, second)
    assert definition.is_qi(plant, both)
    assert qg.check(plant, both, method="theorem").qi


@settings(max_examples=examples(100))
@given(cases(modes=("random", "near")), st.integers(0, 2**32))
def test_sampling_finds_a_counterexample_for_every_non_qi_case(case, seed):
    """Section 2's Definition 2, by sampling: one sample decides every case of the
    tests' strategies (random and nearly-QI structures, cancelling plants)."""
    plant, structure = case.plant, case.structure
    qi = definition.is_qi(plant, structure)
    report = qg.check(plant, structure, method="sampling", rng=seed)
    assert report.qi == qi
    if not qi:
        assert report.witness is not None
    assert strategies.class_closure(plant, structure) == close(plant, structure)
