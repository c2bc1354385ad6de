"""Time-varying plants (issue 14, item 1): every method against Definition 2
(:mod:`tests.definition`, which computes C_h A_{h-1} ... A_{l+1} B_l itself), with exact
cancellations; certificates and the independent verifier; closure, explain, file round
trips and refusals."""

from __future__ import annotations

import json

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.explanation import explain
from qigraph.io import dumps, loads
from qigraph.qi import decide

from . import definition
from .strategies import examples, structures

METHODS = ("theorem", "product", "elementwise", "graph")


@st.composite
def time_varying_cases(draw):
    """A plant whose A, B, C are lists of N matrices (entries -1, 0, 1, so that products
    cancel) or single matrices, and a structure of that horizon."""
    n, m, p, N = (draw(st.integers(1, 3)), draw(st.integers(1, 2)), draw(st.integers(1, 2)),
                  draw(st.integers(1, 4)))
    entry = st.sampled_from([-1, 0, 0, 1])

    def matrix(r, c):
        return draw(st.lists(st.lists(entry, min_size=c, max_size=c), min_size=r, max_size=r))

    def maybe_list(r, c):
        return [matrix(r, c) for _ in range(N)] if draw(st.booleans()) else matrix(r, c)

    A = [matrix(n, n) for _ in range(N)]
    plant = qg.Plant(A, maybe_list(n, m), maybe_list(p, n))
    return plant, draw(structures(m=m, p=p, horizon=N, kind="blocks"))


def _entries(report):
    return {v.entry for v in report.violations}


# A_1 = 0 cuts block (2, 0) only; B = [1, -1]' with C = [1, 1] cancels C B at every time
CANCEL = qg.Plant([[[1, 0], [0, 1]], [[1, 0], [0, 2]], [[1, 0], [0, 1]]], [[1], [-1]],
                  [[1, 1]])


def test_cancellations_are_exact_at_some_times_only():
    blocks = {(h, l): int(CANCEL.markov_block(h, l)[0, 0]) for h in range(1, 4)
              for l in range(h)}  # noqa: E741
    # C B = 0 (cancels); C A_1 B = 1 - 2 = -1; C A_2 B = 0; C A_2 A_1 B = -1; no C_3
    assert blocks == {(1, 0): 0, (2, 1): 0, (2, 0): 1, (3, 2): 0, (3, 1): 0, (3, 0): 0}
    assert CANCEL.markov_parameter(2, 0)[0, 0] == -1
    assert CANCEL.markov_block(1, 0, arithmetic="structural")[0, 0]
    assert definition.block_parameter(CANCEL, 2, 1) == [[0]]
    st_ = qg.sensing([[1]], horizon=3)
    assert qg.check(CANCEL, st_).qi is True  # only Delta_{2,0}: S_{2,2} Delta_{2,0} S_{0,0}
    assert qg.check(CANCEL, st_, arithmetic="structural").qi is True


def test_a_list_of_identical_matrices_is_the_time_invariant_plant():
    A, B, C = [[0, 0], [1, 0]], [[1, 0], [0, 1]], [[1, 0], [0, 1]]
    fixed, listed = qg.Plant(A, B, C), qg.Plant([A] * 4, B, C)
    st_ = qg.sensing([[1, 0], [0, 1]], horizon=4)
    assert listed.time_varying and not fixed.time_varying
    for method in METHODS:
        a, b = (qg.check(x, st_, method=method, max_violations=None) for x in (fixed, listed))
        assert (a.qi, a.violations) == (b.qi, b.violations)
    cb_fixed, cb_listed = fixed.stacked_cb(4), listed.stacked_cb(4)
    assert (cb_fixed[:-2] == cb_listed[:-2]).all()  # block row N: no C_N, zero
    assert not cb_listed[-2:].any()


@settings(max_examples=examples(60), deadline=None)
@given(time_varying_cases())
@example((qg.Plant([[[0]], [[1]], [[1]]], [[1]]), qg.sensing([[1]], horizon=3)))
def test_every_method_agrees_with_definition_2(case):
    plant, structure = case
    expected = definition.violated_entries(plant, structure)
    for method in METHODS:
        report = qg.check(plant, structure, method=method, max_violations=None)
        assert report.qi == (not expected), method
        assert _entries(report) == expected, method
        assert report.violated_entries == len(expected)
    auto = qg.check(plant, structure)
    assert auto.method == "product" and auto.qi == (not expected)
    assert decide(plant, structure) == (not expected)
    inequalities = qg.theorem_inequalities(plant, structure)
    assert all(q.holds for q in inequalities) == (not expected)
    sampled = qg.check(plant, structure, method="sampling", rng=0, samples=4)
    if not expected:
        assert sampled.qi
    else:
        assert _entries(sampled) <= expected
    for v in auto.violations:  # the witness is Theorem 1's, with Delta_{h,l}
        l = v.h - v.g - 1  # noqa: E741
        assert definition.block_parameter(plant, v.h, l)[v.c][v.d] != 0


@settings(max_examples=examples(25), deadline=None)
@given(time_varying_cases())
def test_certificates_closure_and_explain(case):
    plant, structure = case
    cert = json.loads(json.dumps(qg.certify(plant, structure)))
    assert qg.verify(cert).valid
    closed = qg.closure(plant, structure)
    assert definition.is_qi(plant, closed)
    assert (closed.stacked() >= structure.stacked()).all()
    cert = qg.certify(plant, closed)
    assert cert["qi"] and qg.verify(cert).valid
    why = explain(plant, structure)
    assert why.qi == definition.is_qi(plant, structure)
    assert {(int(w["k"]), int(w["j"]), int(w["a"]), int(w["b"])) for w in why.witnesses} == \
        definition.violated_entries(plant, structure)


def test_a_forged_pattern_is_refused_by_the_verifier():
    plant = qg.Plant([[[1]], [[0]], [[1]]], [[1]])
    cert = qg.certify(plant, qg.sensing([[1]], horizon=3))
    assert cert["qi"] and cert["markov_patterns"] == [[[[1]]], [[[0]], [[1]]]]
    cert["markov_patterns"][1][0] = [[1]]
    result = qg.verify(cert)
    assert not result.valid and "Delta_{2,0}" in result.reason and "C_2 A_1 B_0" in result.reason


def test_explain_and_inequalities_name_delta_h_l():
    plant = qg.Plant([[[0, 0], [1, 0]], [[0, 0], [1, 0]], [[0, 0], [0, 0]]], [[1, 0], [0, 1]])
    structure = qg.sensing([[1, 0], [0, 1]], horizon=3)
    text = explain(plant, structure).text()
    assert "Delta_{2,0}" in text and "Delta_1" not in text
    assert str(qg.theorem_inequalities(plant, structure)[3]) == \
        "S_{2,2} Delta_{2,0} S_{0,0} <= S_{2,0}"


def test_file_round_trip_keeps_the_lists():
    plant = qg.Plant([[["1/2"]], [[0]], [[3]]], [[1]], [[[1]], [[2]], [[-1]]], H=[[0]])
    problem = qg.Problem(plant, qg.sensing([[1]], horizon=3))
    tree = problem.to_dict()
    assert tree["plant"]["A"] == [[["1/2"]], [[0]], [[3]]] and tree["plant"]["B"] == [[1]]
    for text, fmt in ((dumps(problem), "toml"), (json.dumps(tree), "json")):
        back = loads(text, format=fmt)
        assert back.plant == plant and back.plant.listed("C") and not back.plant.listed("B")


def test_corollary_refuses_a_time_varying_plant():
    plant = qg.Plant([[[0]], [[1]]], [[1]])
    with pytest.raises(qg.InvalidInputError, match="time-varying plant"):
        qg.check(plant, qg.delays([[1]], horizon=2), method="corollary")
    assert qg.check(plant, qg.delays([[1]], horizon=2)).method == "product"
    with pytest.raises(qg.InvalidInputError, match="use markov_block"):
        plant.markov_pattern(0)
    with pytest.raises(qg.InvalidInputError, match="plant's horizon 2"):
        plant.stacked_cb(3)


def test_numeric_arithmetic_agrees_on_small_integers():
    plant, structure = CANCEL, qg.sensing([[1]], horizon=3)
    numeric = plant.markov_patterns(0, arithmetic="numeric")
    assert numeric == plant.markov_patterns(0)
    assert qg.check(plant, structure, arithmetic="numeric").qi
