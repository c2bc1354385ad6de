"""The delay classes: Corollaries D and E against Theorem 1 at every horizon, the
vectorised verdicts of ``delays_qi``, and the closures that stay in their class.

Theorem 1 (``method="theorem"``) and :mod:`tests.definition` are the references; the
exhaustive small-size proof against Definition 2 is ``proofs/corollary_delays.py``.
"""

from __future__ import annotations

import itertools
import math
import types

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph import strategies as public
from qigraph.classes import (
    DELAYS_QI_CHUNK,
    EntryViolations,
    delays_closure,
    delays_qi,
    delays_test,
    first_lags,
    time_varying_delays_test,
)
from qigraph.nearest import close_stacked, closure
from qigraph.testing import disagreement, find_disagreement

from . import definition
from .cli import at_root, run  # noqa: F401 (at_root: autouse)
from .strategies import any_plants, examples
from .validity import assert_report_shape, assert_valid

HORIZONS = range(1, 7)
"""Every horizon from 1 (no inequality at all) to 6."""

#: a delay entry: short, at the horizon's edge, beyond every horizon drawn, or never
delay_entries = st.sampled_from((0, 1, 2, 3, 4, 6, "inf"))


@st.composite
def delay_matrices(draw, m: int, p: int) -> list[list]:
    return [[draw(delay_entries) for _ in range(p)] for _ in range(m)]


def assert_same_as_theorem(plant, structure) -> qg.QIReport:
    """Corollary (through ``check``) and Theorem 1: the verdict, Theorem 1's count of
    violated entries, the same entries listed in the same order, each a valid Theorem 1
    violation; and a capped list is Theorem 1's first entries."""
    theorem = qg.check(plant, structure, method="theorem", max_violations=None)
    corollary = qg.check(plant, structure, method="corollary", max_violations=None)
    assert_report_shape(corollary, method="corollary", horizon=structure.horizon)
    assert corollary.qi == theorem.qi
    assert corollary.violated_entries == theorem.violated_entries
    assert [v.entry for v in corollary.violations] == [v.entry for v in theorem.violations]
    deltas = definition.markov_patterns(plant, max(structure.horizon - 1, 0))
    for v in corollary.violations:
        assert_valid(v, plant, structure, deltas)
    capped = qg.check(plant, structure, method="corollary", max_violations=2)
    assert capped.violated_entries == theorem.violated_entries
    assert [v.entry for v in capped.violations] == [v.entry for v in theorem.violations[:2]]
    assert qg.check(plant, structure).method == "corollary"  # auto prefers it
    return theorem


# -- Corollary D ----------------------------------------------------------------------------

@settings(max_examples=examples(80))
@given(any_plants(), st.data())
def test_corollary_d_equals_theorem_1_at_every_horizon(plant, data):
    """One delay matrix at N = 1..6: short horizons included, delays at N, beyond N and
    infinite, and plants whose Markov parameter vanishes by cancellation."""
    d = data.draw(delay_matrices(plant.m, plant.p))
    for N in HORIZONS:
        structure = qg.delays(d, horizon=N)
        theorem = assert_same_as_theorem(plant, structure)
        assert theorem.qi == definition.is_qi(plant, structure)
        verdict = delays_qi(np.array([structure.parameters["delays"]]),
                            first_lags(plant, horizon=N), horizon=N)
        assert verdict.tolist() == [theorem.qi]


def test_corollary_d_is_exact_where_the_infinite_horizon_condition_is_not():
    """d_10 = 3 against the chain 0 + 1 + 1 = 2: the chain fits from N = 3 on.  The
    infinite-horizon condition d_ab <= d_ac + p_cd + d_db says "not QI" at N = 2 too, and
    for d_10 = N it differs from d_10 = inf, which mean the same structure."""
    plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])   # Delta_0 = [[0, 0], [1, 0]]
    assert [assert_same_as_theorem(plant, qg.delays([[0, "inf"], [3, 1]], horizon=N)).qi
            for N in HORIZONS] == [True, True, False, False, False, False]
    assert qg.delays([[0, "inf"], [2, 1]], horizon=2) == qg.delays([[0, "inf"], ["inf", 1]],
                                                                  horizon=2)

    def infinite_horizon(plant, d):
        lags = first_lags(plant, horizon=100)
        D = np.asarray([[math.inf if x == "inf" else x for x in row] for row in d], float)
        return all(D[a, b] <= D[a, c] + lags[c, dd] + D[dd, b]
                   for a, dd in itertools.product(range(plant.m), repeat=2)
                   for b, c in itertools.product(range(plant.p), repeat=2))

    found = disagreement(lambda d: qg.delays(d, horizon=2), infinite_horizon, plant,
                         [[0, "inf"], [3, 1]])
    assert found is not None and (found.conjecture, found.theorem) == (False, True)
    assert disagreement(lambda d: qg.delays(d, horizon=2), infinite_horizon, plant,
                        [[0, "inf"], [2, 1]]) is None  # d_10 = N: the condition holds
    found = disagreement(lambda d: qg.delays(d, horizon=2), infinite_horizon, plant,
                         [[0, "inf"], ["inf", 1]])
    assert (found.conjecture, found.theorem) == (False, True)  # the same structure


def test_corollary_d_sees_a_lag_that_cancels():
    """C A^g B (0, 0) = 1 - 1 = 0 for every g (A = I), although the plant's graph connects
    input 0 to output 0: the exact first lag p_00 is infinite, the structural one is 1.
    Input 1 knows y^0 at once and input 0 knows y^1 at once, so the structural chain
    d_10 + p_00 + d_01 = 1 asks input 1 to know y^1 after one step; exactly, nothing does."""
    plant = qg.Plant([[1, 0], [0, 1]], [[1, 0], [-1, 0]], [[1, 1], [1, 0]])
    assert first_lags(plant, horizon=4).tolist() == [[math.inf, math.inf], [1.0, math.inf]]
    assert first_lags(plant, horizon=4, arithmetic="structural").tolist() == [
        [1.0, math.inf], [1.0, math.inf]]
    d = [["inf", 0], [0, "inf"]]
    for N in HORIZONS:
        structure = qg.delays(d, horizon=N)
        assert_same_as_theorem(plant, structure)
        exact = qg.check(plant, structure, method="corollary").qi
        structural = qg.check(plant, structure, method="corollary", arithmetic="structural")
        assert (exact, structural.qi) == (True, N == 1)
        assert structural.violated_entries == qg.check(
            plant, structure, method="theorem", arithmetic="structural").violated_entries


def test_corollary_d_works_on_the_parameters_only():
    """No stacked matrix: a stand-in with only ``horizon`` and ``parameters`` is enough,
    at N = 10,000 for a 1 x 1 plant and N = 2,000 for a 10 x 10 chain.  The count of
    violated entries is the closed form sum_{T = sigma}^{min(d, N) - 1} (N - T)."""
    plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])
    N = 10_000
    stand_in = types.SimpleNamespace(horizon=N, parameters={
        "delays": np.array([[0, math.inf], [math.inf, 0]])})
    count, found = delays_test(stand_in, plant.markov_patterns(1), n=1)
    assert len(found) == sum(N - T for T in range(1, N)) == N * (N - 1) // 2
    assert found[0] == qg.Violation(k=1, h=1, g=0, j=0, a=1, c=1, d=0, b=0)
    assert found[-1].entry == (N - 1, N - 2, 1, 0)
    chain = qg.Plant(np.diag([1] * 9, -1), np.eye(10, dtype=int))  # x_0 -> x_1 -> ... x_9
    N = 2_000
    d = np.full((10, 10), math.inf)
    np.fill_diagonal(d, 0)
    d[np.arange(1, 10), np.arange(9)] = 1  # each node hears its predecessor one step late
    stand_in = types.SimpleNamespace(horizon=N, parameters={"delays": d})
    count, found = delays_test(stand_in, chain.markov_patterns(10), n=10)
    assert len(found) > 0 and found[0].entry == (3, 0, 2, 0)  # 1 + 1 + 1 = 3 steps
    d = np.tril(np.subtract.outer(np.arange(10), np.arange(10)).astype(float))
    d[np.triu_indices(10, 1)] = math.inf  # node a hears node b < a after a - b steps
    stand_in.parameters["delays"] = d
    assert len(delays_test(stand_in, chain.markov_patterns(10), n=10)[1]) == 0


def test_entry_violations_index_like_a_list():
    plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])
    structure = qg.delays([[0, "inf"], [4, 0]], horizon=6)
    _, found = delays_test(structure, plant.markov_patterns(1), n=1)
    listed = qg.check(plant, structure, method="theorem", max_violations=None).violations
    assert isinstance(found, EntryViolations) and len(found) == len(listed) > 4
    assert list(found) == list(found[:]) == [found[i] for i in range(len(found))]
    assert [v.entry for v in found] == [v.entry for v in listed]
    assert found[-1] == found[len(found) - 1] and found[1:6:2] == list(found)[1:6:2]
    assert found[3:2] == [] and found[-2:] == list(found)[-2:]
    with pytest.raises(IndexError):
        found[len(found)]


# -- Corollary E ----------------------------------------------------------------------------

@settings(max_examples=examples(60))
@given(any_plants(), st.data())
def test_corollary_e_equals_theorem_1_at_every_horizon(plant, data):
    """Time-varying delays e(0..N-1), forgetting included (e(k+1) > e(k) + 1)."""
    e = [data.draw(delay_matrices(plant.m, plant.p)) for _ in range(max(HORIZONS))]
    for N in HORIZONS:
        structure = qg.time_varying_delays(e[:N], horizon=N)
        assert_same_as_theorem(plant, structure)
        constant = qg.time_varying_delays([e[0]] * N, horizon=N)  # Corollary D's case
        assert qg.check(plant, constant, method="corollary").violated_entries == \
            qg.check(plant, qg.delays(e[0], horizon=N), method="corollary").violated_entries


def test_corollary_e_is_linear_in_the_horizon():
    """A stand-in without a stacked matrix, 2 x 2 at N = 2,000."""
    plant = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    N = 2_000
    slow = [[[0, math.inf], [1 + k % 3, 0]] for k in range(N)]
    stand_in = types.SimpleNamespace(horizon=N, parameters={"delays": [np.array(x) for x in slow]})
    _, found = time_varying_delays_test(stand_in, plant.markov_patterns(2), n=2)
    assert len(found) > 0
    v = found[0]
    structure = qg.time_varying_delays(slow[:v.k + 1], horizon=v.k + 1)
    assert_valid(v, plant, structure, plant.markov_patterns(v.k))


# -- the vectorised verdicts ------------------------------------------------------------

@settings(max_examples=examples(30))
@given(any_plants(), st.integers(1, 6), st.integers(0, 2**32 - 1))
def test_delays_qi_agrees_with_theorem_1_on_a_family(plant, N, seed):
    """A random family with entries in {0..N+1, inf}, decided at once, against a
    ``check(method="theorem")`` loop."""
    rng = np.random.default_rng(seed)
    choices = np.array([*range(N + 2), math.inf])
    family = rng.choice(choices, size=(25, plant.m, plant.p))
    verdicts = delays_qi(family, first_lags(plant, horizon=N), horizon=N)
    assert verdicts.dtype == bool and verdicts.shape == (25,)
    expected = [qg.check(plant, qg.delays(d, horizon=N), method="theorem").qi for d in family]
    assert verdicts.tolist() == expected


def test_delays_qi_chunks_and_integer_input():
    """More than one chunk, ints as well as floats, the longest horizon accepted."""
    plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])
    rng = np.random.default_rng(7)
    family = rng.integers(0, 5, size=(2 * DELAYS_QI_CHUNK + 3, 2, 2))
    lags = first_lags(plant, horizon=4)
    got = delays_qi(family, lags, horizon=4)
    assert np.array_equal(got, delays_qi(family.astype(float), lags, horizon=4))
    distinct = {tuple(d.ravel()): v for d, v in zip(family, got, strict=True)}
    for key, verdict in list(distinct.items())[:40]:
        d = np.array(key).reshape(2, 2)
        assert verdict == qg.check(plant, qg.delays(d, horizon=4), method="theorem").qi
    huge = qg.limits.MAX_HORIZON  # int32 sums
    assert delays_qi(np.array([[[0, math.inf], [huge - 1, 1]]]), lags, horizon=huge).tolist() \
        == [False]
    with pytest.raises(qg.InvalidInputError, match="horizon: expected an integer <= 1000000"):
        delays_qi(np.zeros((1, 2, 2)), lags, horizon=huge + 1)
    assert delays_qi(np.zeros((0, 2, 2)), lags, horizon=4).shape == (0,)


@pytest.mark.parametrize("delays, lags, message", [
    (np.zeros((3, 2)), np.ones((2, 2)), "delays: expected a numeric array of shape (K, m, p)"),
    (np.array([[["0"]]]), np.ones((1, 1)), "delays: expected a numeric array"),
    (np.zeros((2, 1, 2)), np.ones((1, 1)), "first_lags: expected a numeric array of shape (2, 1)"),
    (np.array([[[0.0]], [[np.nan]]]), np.ones((1, 1)), "delays[1][0][0]: expected an integer >= 0 or inf, found nan"),
    (np.array([[[-1]]]), np.ones((1, 1)), "delays[0][0][0]: expected an integer >= 0 or inf, found -1"),
    (np.array([[[0.5]]]), np.ones((1, 1)), "delays[0][0][0]: expected an integer >= 0 or inf, found 0.5"),
    (np.array([[[-np.inf]]]), np.ones((1, 1)), "delays[0][0][0]: expected an integer >= 0 or inf"),
    (np.zeros((1, 1, 1)), np.zeros((1, 1)), "first_lags[0][0]: expected an integer >= 1 or inf, found 0.0"),
])
def test_delays_qi_bad_input(delays, lags, message):
    with pytest.raises(qg.InvalidInputError) as info:
        delays_qi(delays, lags, horizon=3)
    assert str(info.value).startswith(message)


def test_delays_qi_names_the_architecture_of_a_later_chunk():
    family = np.zeros((DELAYS_QI_CHUNK + 5, 1, 1))
    family[DELAYS_QI_CHUNK + 2, 0, 0] = np.nan
    with pytest.raises(qg.InvalidInputError, match=rf"delays\[{DELAYS_QI_CHUNK + 2}\]\[0\]\[0\]"):
        delays_qi(family, np.ones((1, 1)), horizon=3)


# -- closures within the class ----------------------------------------------------------------

@settings(max_examples=examples(50))
@given(any_plants(), st.data())
def test_delays_closure_is_the_block_closure_and_a_delay_structure(plant, data):
    d = data.draw(delay_matrices(plant.m, plant.p))
    for N in HORIZONS:
        structure = qg.delays(d, horizon=N)
        closed = closure(plant, structure)
        cb = definition.struct_cb(definition.stacked_cb(plant, N))
        assert closed.kind == "delays"
        assert np.array_equal(closed.stacked(), definition.closure(structure.stacked(), cb))
        assert definition.is_qi(plant, closed) and structure.issubset(closed)
        assert (closed == structure) == definition.is_qi(plant, structure)
        given_d, closed_d = structure.parameters["delays"], closed.parameters["delays"]
        changed = given_d != closed_d
        assert (closed_d[changed] < np.minimum(given_d[changed], N)).all()  # shortened only


@settings(max_examples=examples(40))
@given(any_plants(), st.data())
def test_time_varying_delays_closure_is_the_block_closure(plant, data):
    N = data.draw(st.sampled_from(HORIZONS))
    e = [data.draw(delay_matrices(plant.m, plant.p)) for _ in range(N)]
    structure = qg.time_varying_delays(e, horizon=N)
    closed = closure(plant, structure)
    cb = definition.struct_cb(definition.stacked_cb(plant, N))
    assert closed.kind == "time-varying-delays"
    assert np.array_equal(closed.stacked(), definition.closure(structure.stacked(), cb))
    assert definition.is_qi(plant, closed)


@pytest.mark.parametrize("m, p, N", [(1, 2, 3), (2, 1, 3), (2, 2, 2), (2, 2, 3)])
def test_delays_closure_is_least_among_qi_delay_structures_by_enumeration(m, p, N):
    """Every delay matrix in {0..N-1, inf}^(m x p) against a few plants: the closure is
    contained in every QI delay structure that contains the input."""
    plants = [qg.Plant([[0]], np.ones((1, m), int), np.ones((p, 1), int)),
              qg.Plant([[0, 0], [1, 0]], [[1] * m, [0] * m], [[0, 1]] * p),
              qg.Plant([[1, 0], [0, 1]], [[1] * m, [-1] * m], [[1, 1]] + [[0, 1]] * (p - 1))]
    values = [*range(N), math.inf]
    matrices = [np.array(x, float).reshape(m, p) for x in itertools.product(values, repeat=m * p)]
    for plant in plants:
        structures = [qg.delays(d, horizon=N) for d in matrices]
        qi = [qg.check(plant, s, method="theorem").qi for s in structures]
        deltas = plant.markov_patterns(max(N - 1, 0))
        for s in structures:
            closed = delays_closure(s, deltas)
            for t, ok in zip(structures, qi, strict=True):
                if ok and s.issubset(t):
                    assert closed.issubset(t)


def test_the_strategies_closure_agrees():
    """``qigraph.strategies.class_closure`` (through the stacked closure) and the
    closure on the parameters give the same structure."""
    plant = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    for d in ([[0, "inf"], ["inf", 0]], [[2, 3], [0, "inf"]]):
        structure = qg.delays(d, horizon=5)
        deltas = plant.markov_patterns(4)
        assert public.class_closure(plant, structure) == delays_closure(structure, deltas)
        assert np.array_equal(delays_closure(structure, deltas).stacked(), close_stacked(
            structure.stacked(), deltas, horizon=5, inputs=2, outputs=2))


# -- the harness ---------------------------------------------------------------------------------

def test_find_disagreement_finds_none_for_corollary_d():
    """The harness, with the corollary as a user's conjecture: no disagreement with
    Theorem 1 in its search (a property; the exhaustive proof is proofs/)."""
    def params(plant):
        return st.fixed_dictionaries({"d": delay_matrices(plant.m, plant.p),
                                      "horizon": st.integers(1, 5)})

    def corollary(plant, par):
        N = par["horizon"]
        D = np.array([[math.inf if x == "inf" else x for x in row] for row in par["d"]])
        return bool(delays_qi(D[None], first_lags(plant, horizon=N), horizon=N)[0])

    assert find_disagreement(lambda par: qg.delays(par["d"], horizon=par["horizon"]),
                             corollary, plants=public.plants(max_states=2, max_signals=2),
                             params=params, max_examples=examples(150), rng=3) is None


# -- the command line ---------------------------------------------------------------------------

def test_closure_cli_writes_a_delay_structure_and_the_links_to_shorten(tmp_path, capsys):
    source = tmp_path / "slow.toml"
    source.write_text('[plant]\nA = [[0]]\nB = [[1, 0]]\nC = [[0], [1]]\n\n[structure]\n'
                      'type = "delays"\nhorizon = 4\ndelays = [[0, "inf"], ["inf", 1]]\n')
    out = tmp_path / "fast.toml"
    code, stdout, _ = run(capsys, "closure", str(source), "--out", str(out))
    assert code == 0
    assert "as a delays structure" in stdout and "delays shortened: delays[1][0] inf -> 2" in stdout
    assert 'type = "delays"' in out.read_text()
    assert 'delays = [[0, "inf"], [2, 1]]' in out.read_text()
    code, stdout, _ = run(capsys, "check", str(out))
    assert code == 0 and "method corollary" in stdout


def test_closure_cli_says_why_sensing_communication_is_written_as_blocks(tmp_path, capsys):
    out = tmp_path / "o.toml"
    code, stdout, _ = run(capsys, "closure", "examples/sensing-communication-ring.toml",
                          "--out", str(out))
    assert code == 0
    assert "as blocks (the sensing-communication class has no least QI superset" in stdout
    assert 'type = "blocks"' in out.read_text()
