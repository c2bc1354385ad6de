"""The sparse formulation against itself and against the stacked matrices: the two
parametrizations of Q (free entries carried by lambda, or all explicit) give the same
program; the recovered Q satisfies the robust rows as the stacked matrices compute them;
plants without disturbances, with H, with C not square; the exact vertices of large
polytopes; the sparsity-invariance restriction and the bracket."""

from __future__ import annotations

import time
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.synthesis import Control, Disturbance, build, robust_slack
from qigraph.synthesis import disturbance as dist
from qigraph.synthesis.bracket import bracket
from qigraph.synthesis.formulation import directions
from qigraph.synthesis.invariance import patterns, restriction_holds

from .strategies import examples

ROOT = Path(__file__).resolve().parents[1]
CHAIN = ROOT / "examples" / "synthesis-chain.toml"
NOT_QI = ROOT / "examples" / "synthesis-not-qi.toml"
EXPECTED = ROOT / "examples" / "synthesis-expected-cost.toml"
VALUES = st.sampled_from([0, 1, -1, Fraction(1, 2)])


def _matrix(draw, rows, cols):
    return [[draw(VALUES) for _ in range(cols)] for _ in range(rows)]


@st.composite
def problems(draw):
    """Small plants with any C (p may differ from n), D and H, a QI structure (the closure
    of a random sensing one), box bounds and a box disturbance."""
    n, m, p = draw(st.integers(1, 3)), draw(st.integers(1, 2)), draw(st.integers(1, 3))
    nw = draw(st.integers(1, 2))
    N = draw(st.integers(1, 3))
    plant = qg.Plant(_matrix(draw, n, n), _matrix(draw, n, m), _matrix(draw, p, n),
                     D=_matrix(draw, n, nw), H=_matrix(draw, p, nw) if draw(st.booleans())
                     else [[0] * nw for _ in range(p)])
    S = [[int(draw(st.booleans())) for _ in range(p)] for _ in range(m)]
    structure = qg.closure(plant, qg.sensing(S, horizon=N))
    rows = qg.synthesis.box_constraints(n=n, m=m, x=draw(st.sampled_from([3, 10])), u=2,
                                        terminal=draw(st.sampled_from([1, 5])))
    control = Control(x0=[draw(VALUES) for _ in range(n)], **rows,
                      disturbance=Disturbance.box(draw(st.sampled_from(["1/10", "1/2"]))))
    return qg.Problem(plant, structure, control=control)


def _solve(program):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        program.problem.solve(solver="CLARABEL")
    return program.problem.status, program.problem.value


@settings(max_examples=examples(25), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(problems())
def test_implicit_and_explicit_parametrizations_are_the_same_program(problem):
    plant, structure, control = problem.plant, problem.structure, problem.control
    implicit = build(plant, structure, control)
    explicit = build(plant, structure, control, explicit=True)
    (s1, v1), (s2, v2) = _solve(implicit), _solve(explicit)
    assert (s1 == "optimal") == (s2 == "optimal"), (s1, s2)
    if s1 != "optimal":
        return
    assert abs(v1 - v2) <= 1e-6 * max(1.0, abs(v1))
    for program in (implicit, explicit):
        Q = program.Q()
        assert not Q[~structure.stacked()].any()  # Q in Sparse(S), exactly
        # the recovered Q keeps every robust row, as the stacked matrices compute it
        margin = robust_slack(control, program.stacked, Q=Q, v=program.v_stacked())
        assert margin.min() >= -1e-6


def test_a_plant_without_disturbances_is_an_ordinary_program():
    text = CHAIN.read_text().replace("[plant]\n", "[plant]\nD = [[], [], []]\n")
    problem = qg.loads(text, source="no-w.toml")
    assert problem.plant.nw == 0
    result = qg.solve(problem, rng=0)
    assert result.verified and result.slack.vertices == 0 and result.slack.worst >= -1e-6
    assert result.cost == pytest.approx(1.809002, rel=1e-5)  # the constraints were not active
    assert not result.L.any()  # nothing to react to


def test_directions_group_rows_up_to_sign_for_symmetric_sets_only():
    M = np.array([[1, 0], [-2, 0], [0, 3], [0, "3/2"]], dtype=object)
    sym = directions(M, symmetric=True)
    assert [members for _, members in sym] == [[(0, 1.0), (1, -2.0)], [(2, 3.0), (3, 1.5)]]
    assert [members for _, members in directions(M, symmetric=False)] == [
        [(0, 1.0)], [(1, 2.0)], [(2, 3.0), (3, 1.5)]]


def _random_polytope(rng, q, nw):
    H = rng.integers(-4, 5, size=(q, nw))
    h = rng.integers(1, 4, size=q)
    return (np.array([[Fraction(int(x)) for x in r] for r in H], dtype=object),
            np.array([Fraction(int(x)) for x in h], dtype=object))


@pytest.mark.parametrize("seed", range(6))
def test_qhull_vertices_made_exact_equal_the_exhaustive_enumeration(seed):
    H, h = _random_polytope(np.random.default_rng(seed), 10 + seed, 3)
    key = (tuple(map(tuple, H.tolist())), tuple(h.tolist()))
    if not dist._bounded(key[0]):
        pytest.skip("unbounded draw")
    assert dist._qhull_vertices(*key) == dist._enumerated_vertices(*key)


def test_a_forty_row_polytope_in_r6_takes_seconds_not_a_minute():
    H, h = _random_polytope(np.random.default_rng(0), 40, 6)
    start = time.perf_counter()
    V = dist.polytope_vertices(H, h)
    elapsed = time.perf_counter() - start
    Hf, hf, Vf = H.astype(float), h.astype(float), V.astype(float)
    assert all(all(sum(a * x for a, x in zip(row, v, strict=True)) <= b
                   for row, b in zip(H, h, strict=True)) for v in V[:50])  # exact, feasible
    # none missing: in 200 random directions the best vertex is the LP's optimum
    from scipy.optimize import linprog

    for c in np.random.default_rng(1).standard_normal((200, 6)):
        lp = linprog(-c, A_ub=Hf, b_ub=hf, bounds=[(None, None)] * 6, method="highs")
        assert (Vf @ c).max() == pytest.approx(-lp.fun, abs=1e-9)
    print(f"40 x 6 polytope: {len(V)} exact vertices in {elapsed:.1f} s")


def test_boundedness_is_decided_exactly_both_ways():
    box = tuple(tuple(Fraction(x) for x in r) for r in [[1, 0], [-1, 0], [0, 1], [0, -1]])
    assert dist._bounded(box)
    half = box[:3]  # w[1] >= -inf: unbounded below
    assert not dist._bounded(half)
    assert not dist._certified_direction(half, 1, -1) and not dist._exact_direction(half, 1, -1)


@settings(max_examples=examples(60), deadline=None)
@given(st.integers(1, 4), st.integers(1, 4), st.data())
def test_invariance_patterns_meet_the_conditions_of_the_proof(m, p, data):
    S = np.array(data.draw(st.lists(st.lists(st.booleans(), min_size=p, max_size=p),
                                    min_size=m, max_size=m)), dtype=bool)
    T, R = patterns(S)
    assert restriction_holds(T, R, S)
    # R is the largest such pattern: adding any entry breaks T R <= S
    for i, j in zip(*np.nonzero(~R), strict=True):
        more = R.copy()
        more[i, j] = True
        assert not restriction_holds(T, more, S)


def test_sparsity_invariance_gives_a_controller_in_the_structure():
    problem = qg.load(NOT_QI)
    result = qg.solve(problem, restrict="sparsity-invariance", samples=100, rng=0)
    low = qg.solve(problem, relax="closure", samples=10, rng=0)
    assert result.verified and result.restriction == "sparsity-invariance"
    assert result.structure == problem.structure  # L in Sparse(S) itself
    assert not result.L[~problem.structure.stacked()].any() and result.sparsity_ok
    assert result.cost >= low.cost - 1e-6


def test_sparsity_invariance_on_a_qi_structure_solves_it_plainly_and_says_so():
    problem = qg.load(CHAIN)
    result = qg.solve(problem, restrict="sparsity-invariance", samples=10, rng=0)
    assert result.restriction is None and result.verified
    assert result.note.startswith("the structure is QI, so it was solved as it is")
    assert result.cost == pytest.approx(1.809002, rel=1e-5)


def test_sparsity_invariance_can_beat_an_infeasible_subset():
    text = EXPECTED.read_text().replace("terminal = 0.8", "terminal = 0.5")
    b = bracket(qg.loads(text, source="tight.toml"), samples=10, rng=0)
    assert b.results["subset"].status == "infeasible"
    assert b.results["sparsity-invariance"].verified and b.tighter == "sparsity-invariance"
    assert b.lower <= b.upper
    assert "sparsity invariance is the tighter restriction" in b.summary()


def _generated(seed: int) -> qg.Problem:
    """A random three-state, two-input plant with box bounds (the closure of a random
    sensing structure, N = 4): small, so that both ways of choosing rows run fast."""
    rng = np.random.default_rng(seed)
    n, m = 3, 2
    plant = qg.Plant(rng.integers(-1, 2, size=(n, n)).tolist(),
                     rng.integers(-1, 2, size=(n, m)).tolist())
    structure = qg.closure(plant, qg.sensing(rng.integers(0, 2, size=(m, n)).tolist(), horizon=4))
    rows = qg.synthesis.box_constraints(
        n=n, m=m, x=Fraction(int(rng.choice([2, 3, 4])), 2),
        u=Fraction(int(rng.choice([1, 2, 4])), 2), terminal=Fraction(int(rng.choice([1, 2, 6])), 2))
    control = Control(x0=[Fraction(int(x), 2) for x in rng.choice([0, 1, -1], size=n)], **rows,
                      disturbance=Disturbance.box(Fraction(int(rng.choice([1, 2, 3])), 10)))
    return qg.Problem(plant, structure, control=control)


@settings(max_examples=examples(15), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10 ** 6))
@example(13)  # two rounds, optimal
@example(3)  # two rounds, infeasible in the second: infeasible with every row
def test_row_generation_reaches_the_optimum_of_every_row(seed):
    problem = _generated(seed)
    every = qg.solve(problem, rows="all", samples=5, rng=0)
    generated = qg.solve(problem, rows="generate", samples=5, rng=0)
    event(f"rounds {generated.rounds}")
    assert generated.status == every.status
    if every.solved:
        assert generated.verified == every.verified
        assert generated.cost == pytest.approx(every.cost, rel=1e-6, abs=1e-8)
        assert generated.margin >= -1e-6  # every row, in the worst case
    else:  # the rows that cannot hold come from the least-violation program of every row
        assert [r.row for r in generated.infeasible] == [r.row for r in every.infeasible]
