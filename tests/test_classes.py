"""qigraph.classes: the builders of Section 2 and Section 4 (Lemma 4) against the formulas
of DESIGN.md, the communication diameter, and the corollaries with their horizon bound."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.classes import REDUCED_TESTS
from qigraph.errors import InvalidInputError
from qigraph.graph import diameter

from . import definition
from .strategies import as_events, binary_matrices, delay_entries, examples, structures


def bool_matmul(X, Y):
    return (np.asarray(X, dtype=np.int64) @ np.asarray(Y, dtype=np.int64)) > 0


def bool_power(Z, r):
    out = np.eye(Z.shape[0], dtype=bool)
    for _ in range(r):
        out = bool_matmul(out, Z)
    return out


def saturation_index(Z) -> int:
    """The least r with Z^r = Z^{r+1} (Z >= I), by plain numpy powers."""
    r = 0
    while not np.array_equal(bool_power(Z, r), bool_power(Z, r + 1)):
        r += 1
    return r


sizes = st.tuples(st.integers(1, 3), st.integers(1, 3), st.integers(1, 5))


@settings(max_examples=examples(40))
@given(sizes, st.data())
def test_sensing_blocks(size, data):
    """Section 2, item 1: S_{k,j} = S for 0 <= j <= k <= N-1."""
    m, p, N = size
    S = data.draw(binary_matrices(m, p))
    st_ = qg.sensing(S, horizon=N)
    for k in range(N + 1):
        for j in range(N + 1):
            expected = S if j <= k <= N - 1 else np.zeros((m, p), bool)
            assert np.array_equal(st_.block(k, j), expected)
    assert st_.kind == "sensing" and np.array_equal(st_.parameters["S"], S)
    assert (st_.horizon, st_.inputs, st_.outputs) == (N, m, p)


@settings(max_examples=examples(60))
@given(sizes, st.data())
def test_sensing_communication_blocks(size, data):
    """Lemma 4: S_{k,j} = Z^{min(D(Z), k-j)} S with Z's diagonal taken as 1; since the
    powers of Z >= I stop growing at D(Z), this is also Z^{k-j} S."""
    m, p, N = size
    S = data.draw(binary_matrices(m, p))
    Z = data.draw(binary_matrices(m, m))
    st_ = qg.sensing_communication(S, Z, horizon=N)
    Zi = Z | np.eye(m, dtype=bool)
    D = saturation_index(Zi)
    assert st_.parameters["diameter"] == D == qg.communication_diameter(Z)
    assert np.array_equal(st_.parameters["Z"], Zi)
    for k in range(N + 1):
        for j in range(N + 1):
            if j <= k <= N - 1:
                expected = bool_matmul(bool_power(Zi, min(D, k - j)), S)
                assert np.array_equal(expected, bool_matmul(bool_power(Zi, k - j), S))
            else:
                expected = np.zeros((m, p), bool)
            assert np.array_equal(st_.block(k, j), expected), (k, j)


def test_communication_diagonal_is_forced_to_one():
    """Controllers remember (Section 4.2: Z(i, i) = 1): with Z = 0, S_{k,j} = S."""
    S = [[1, 0], [0, 1]]
    st_ = qg.sensing_communication(S, [[0, 0], [0, 0]], horizon=3)
    assert st_.parameters["Z"].tolist() == [[True, False], [False, True]]
    assert st_.parameters["diameter"] == 0
    assert st_ == qg.sensing(S, horizon=3)
    chain = qg.sensing_communication(S, [[0, 0], [1, 0]], horizon=3)
    assert chain.parameters["Z"].tolist() == [[True, False], [True, True]]
    assert chain.block(1, 0).astype(int).tolist() == [[1, 0], [1, 1]]
    assert chain.block(1, 1).astype(int).tolist() == [[1, 0], [0, 1]]


def test_communication_matrix_is_m_by_m_not_m_by_p():
    """Corollary 2 as printed says Z in {0,1}^{m x p}; Z relates controllers to
    controllers (Z(i, j) = 1 iff controller i hears controller j), so it is m x m."""
    S = [[1, 0, 0], [0, 1, 1]]  # m = 2, p = 3
    with pytest.raises(InvalidInputError,
                       match=r"Z: expected shape \(2, 2\), found shape \(2, 3\)"):
        qg.sensing_communication(S, [[1, 0, 0], [0, 1, 0]], horizon=2)
    st_ = qg.sensing_communication(S, [[1, 1], [0, 1]], horizon=2)
    assert st_.block(1, 0).astype(int).tolist() == [[1, 1, 1], [0, 1, 1]]


@settings(max_examples=examples(100))
@given(st.integers(1, 6).flatmap(lambda m: binary_matrices(m, m)))
def test_communication_diameter_equals_networkx_diameter(Z):
    """D(Z): the least r with Z^r = Z^{r+1} equals the longest shortest path (networkx)."""
    assert qg.communication_diameter(Z) == diameter(Z | np.eye(len(Z), dtype=bool))
    assert qg.communication_diameter(Z) == diameter(Z) == saturation_index(
        Z | np.eye(len(Z), dtype=bool))


def test_communication_diameter_of_a_chain_and_a_ring():
    chain = np.eye(4, k=-1, dtype=bool)  # i hears i - 1
    assert qg.communication_diameter(chain) == 3
    ring = chain.copy()
    ring[0, 3] = True
    assert qg.communication_diameter(ring) == 3
    assert qg.communication_diameter(np.ones((4, 4), bool)) == 1


def delay_matrix(draw, m, p):
    return [[draw(delay_entries) for _ in range(p)] for _ in range(m)]


@settings(max_examples=examples(40))
@given(sizes, st.data())
def test_delays_blocks(size, data):
    """Section 2, item 2: S_{k,l}(a, b) = 1 iff l <= k - d_ab; d = "inf" never."""
    m, p, N = size
    d = delay_matrix(data.draw, m, p)
    st_ = qg.delays(d, horizon=N)
    for k in range(N):
        for l in range(N + 1):  # noqa: E741
            for a in range(m):
                for b in range(p):
                    expected = d[a][b] != "inf" and l <= k - d[a][b]
                    assert st_.block(k, l)[a, b] == expected
    assert not st_.block(N, 0).any()
    par = st_.parameters["delays"]
    assert [[math.inf if x == "inf" else x for x in row] for row in d] == par.tolist()


@settings(max_examples=examples(40))
@given(sizes, st.data())
def test_time_varying_delays_blocks(size, data):
    """Section 2, item 3: S_{k,l}(a, b) = 1 iff l <= k - e_ab(k)."""
    m, p, N = size
    e = [delay_matrix(data.draw, m, p) for _ in range(N)]
    st_ = qg.time_varying_delays(e, horizon=N)
    for k in range(N):
        for l in range(N + 1):  # noqa: E741
            for a in range(m):
                for b in range(p):
                    x = e[k][a][b]
                    assert st_.block(k, l)[a, b] == (x != "inf" and l <= k - x)
    if N >= 1:
        fixed = qg.time_varying_delays([e[0]] * N, horizon=N)
        assert fixed == qg.delays(e[0], horizon=N)


def test_delays_accept_inf_spellings_and_integral_values():
    """Delays are integers >= 0 or infinity, in any exact or float spelling; the float
    arrays the builders store as parameters build the same structure again."""
    a = qg.delays([[0, "inf"], [2, 1]], horizon=3)
    assert a == qg.delays([[0, "Infinity"], [2, 1]], horizon=3)
    assert a == qg.delays([[0, math.inf], [2.0, Fraction(1)]], horizon=3)
    assert a == qg.delays(np.array([[0, math.inf], [2, 1]]), horizon=3)
    assert a == qg.delays(np.array([[0, np.inf], [2, 1]], dtype=np.float32), horizon=3)
    assert a == qg.delays(a.parameters["delays"], horizon=3)
    assert qg.delays([[10**60]], horizon=2) == qg.delays([["inf"]], horizon=2)
    tv = qg.time_varying_delays([[[0]], [[1]], [["inf"]]], horizon=3)
    assert qg.time_varying_delays(tv.parameters["delays"], horizon=3) == tv


@pytest.mark.parametrize("call, message", [
    (lambda: qg.delays([[-1]], horizon=2),
     'delays[0][0]: expected an integer >= 0 or "inf", found -1'),
    (lambda: qg.delays([[1.5]], horizon=2),
     'delays[0][0]: expected an integer >= 0 or "inf", found 1.5'),
    (lambda: qg.delays([[Fraction(3, 2)]], horizon=2),
     'delays[0][0]: expected an integer >= 0 or "inf", found 3/2'),
    (lambda: qg.delays([[-math.inf]], horizon=2),
     'delays[0][0]: expected an integer >= 0 or "inf", found -inf'),
    (lambda: qg.delays([[math.nan]], horizon=2),
     'delays[0][0]: expected an integer >= 0 or "inf", found nan'),
    (lambda: qg.delays(np.array([[np.nan]], dtype=np.float32), horizon=2),
     'delays[0][0]: expected an integer >= 0 or "inf", found nan'),
    (lambda: qg.delays([[True]], horizon=2),
     'delays[0][0]: expected an integer >= 0 or "inf", found True'),
    (lambda: qg.delays([["never"]], horizon=2), "delays[0][0]: expected an integer >= 0"),
    (lambda: qg.delays([[0, 1], [0]], horizon=2),
     "delays: expected a non-empty rectangular matrix"),
    (lambda: qg.delays([], horizon=2), "delays: expected a non-empty rectangular matrix"),
    (lambda: qg.delays(3, horizon=2), "delays: expected a matrix of delays (a list of rows)"),
    (lambda: qg.delays([[0]], horizon=0), "horizon: expected an integer >= 1, found 0"),
    (lambda: qg.time_varying_delays([[[0]]], horizon=2),
     "delays: expected a list of 2 delay matrices (one per k), found a list of 1"),
    (lambda: qg.time_varying_delays([[[0]], [[0, 1]]], horizon=2),
     "delays: expected matrices of one shape"),
    (lambda: qg.time_varying_delays([[[0]], [[-2]]], horizon=2),
     'delays[1][0][0]: expected an integer >= 0 or "inf", found -2'),
    (lambda: qg.time_varying_delays(5, horizon=2), "delays: expected a list of 2 delay matrices"),
    (lambda: qg.sensing([[2]], horizon=2), "S: expected entries 0 or 1, found 2"),
    (lambda: qg.sensing([[1]], horizon=2.0), "horizon: expected an integer >= 1, found 2.0"),
    (lambda: qg.sensing_communication([[1]], [[1, 0]], horizon=2), "Z: expected shape (1, 1)"),
])
def test_builder_errors(call, message):
    with pytest.raises(InvalidInputError) as info:
        call()
    assert str(info.value).startswith(message)


def test_reduced_tests_exist_for_the_sensing_and_delay_classes():
    assert set(REDUCED_TESTS) == {"sensing", "sensing-communication", "delays",
                                  "time-varying-delays"}


# -- Corollary 1 as printed versus with the horizon -----------------------------------------

def printed_corollary_1(A, B, C, S) -> bool:
    """Corollary 1 exactly as printed: S Delta_g S <= S for every g in [0, n-1]
    (integer 0/1 plants: C A^g B is exact in int64)."""
    S = np.asarray(S, dtype=np.int64)
    for g in range(A.shape[0]):
        delta = (C @ np.linalg.matrix_power(A, g) @ B) != 0
        if (((S @ delta.astype(np.int64) @ S) > 0) & (S == 0)).any():
            return False
    return True


def zero_one(rows, cols):
    for bits in itertools.product((0, 1), repeat=rows * cols):
        yield np.array(bits, dtype=np.int64).reshape(rows, cols)


def smallest_counterexample(N: int, n: int, m: int, p: int):
    """The first 0/1 plant and sensing S (in enumeration order) for which the printed
    Corollary 1 says "not QI" and Definition 2 says QI; asserts on the way that qigraph's
    corollary agrees with Definition 2 wherever the printed test fails."""
    for A in zero_one(n, n):
        for B in zero_one(n, m):
            for C in zero_one(p, n):
                for S in zero_one(m, p):
                    if printed_corollary_1(A, B, C, S):
                        continue
                    plant = qg.Plant(A.tolist(), B.tolist(), C.tolist())
                    structure = qg.sensing(S, horizon=N)
                    qi = definition.is_qi(plant, structure)
                    assert qg.check(plant, structure, method="corollary").qi == qi
                    if qi:
                        return A.tolist(), B.tolist(), C.tolist(), S.tolist()
    return None


def test_printed_corollary_1_is_stricter_than_qi_for_short_horizons():
    """Corollary 1 as printed tests S Delta_g S <= S for g in [0, n-1], but Theorem 1
    (eq. (binary_small)) only involves g <= h - j - 1 <= N - 2.  For N <= n the printed
    test can reject a QI structure.  Search the 0/1 plants in order of size: there is no
    counterexample with one input or one output (S Delta S <= S is then automatic); the
    smallest is N = 1, n = 1, m = p = 2 (N = 1 has no inequality: everything is QI), and
    the smallest with N >= 2 is N = n = 2, m = p = 2 below.  qigraph's corollary, with g
    up to min(n, N-1) - 1, agrees with Definition 2 on every case the printed test rejects."""
    for m, p in [(1, 1), (1, 2), (2, 1)]:
        assert smallest_counterexample(1, 1, m, p) is None
    assert smallest_counterexample(1, 1, 2, 2) == ([[0]], [[0, 1]], [[0], [1]], [[0, 1], [1, 0]])
    for m, p in [(1, 1), (1, 2), (2, 1)]:
        assert smallest_counterexample(2, 2, m, p) is None
    found = smallest_counterexample(2, 2, 2, 2)
    assert found == ([[0, 0], [1, 0]], [[0, 1], [0, 0]], [[0, 0], [0, 1]], [[0, 1], [1, 0]])


def test_pinned_corollary_1_counterexample():
    """The N = 2 counterexample: Delta_0 = C B = 0 and Delta_1 = C A B = E_{1,1}; with
    S = [[0, 1], [1, 0]], S Delta_1 S = E_{0,0} is not <= S, so the printed Corollary 1
    says "not QI".  But Delta_1 only reaches y_2 = y_N, which no input of the horizon sees:
    for N = 2 the structure is QI by Definition 2, and qigraph's corollary (g <= N-2 = 0)
    says so; for N = 3 it is not QI, by every method."""
    plant = qg.Plant([[0, 0], [1, 0]], [[0, 1], [0, 0]], [[0, 0], [0, 1]])
    S = [[0, 1], [1, 0]]
    assert [d.astype(int).tolist() for d in plant.markov_patterns(2)] == [
        [[0, 0], [0, 0]], [[0, 0], [0, 1]]]
    short = qg.sensing(S, horizon=2)
    assert definition.is_qi(plant, short)
    report = qg.check(plant, short, method="corollary")
    assert report.qi and report.examined == 1  # g in [0, min(n, N-1) - 1] = [0, 0]
    assert qg.check(plant, short).method == "corollary"
    assert all(qg.check(plant, short, method=m).qi for m in ("theorem", "product", "graph"))
    longer = qg.sensing(S, horizon=3)
    assert definition.violated_entries(plant, longer) == {(2, 0, 0, 0)}
    report = qg.check(plant, longer, method="corollary")
    assert not report.qi and report.examined == 2
    assert report.violations == (qg.Violation(k=2, h=2, g=1, j=0, a=0, c=1, d=1, b=0),)


def test_corollary_2_violations_are_theorem_1_tuples():
    """Corollary 2 (eq. (convexity_propagating)): a violation of
    S Delta_g Z^r S <= Z^{g+r+1} S is Theorem 1's (k, h, g, j) = (g+r+1, g+r+1, g, 0)."""
    plant = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])  # x0 -> x1; Delta_0 = I, Delta_1 = E_{1,0}
    st_ = qg.sensing_communication([[1, 0], [0, 1]], [[1, 0], [0, 1]], horizon=3)
    report = qg.check(plant, st_, method="corollary", max_violations=None)
    assert not report.qi
    assert definition.violated_entries(plant, st_) == {v.entry for v in report.violations}
    assert report.violations == (qg.Violation(k=2, h=2, g=1, j=0, a=1, c=1, d=0, b=0),)
    fixed = qg.sensing_communication([[1, 0], [0, 1]], [[1, 0], [1, 1]], horizon=3)
    assert qg.check(plant, fixed, method="corollary").qi and definition.is_qi(plant, fixed)


@settings(max_examples=examples(60))
@given(sizes, st.data())
def test_any_structure_can_be_told_as_events(size, data):
    """Section 2: "controllers may measure, receive, memorize or forget any output
    measurements at any time": every structure, of any class, is some list of events."""
    m, p, N = size
    structure = data.draw(structures(m=m, p=p, horizon=N))
    told = as_events(structure)
    assert told == structure and told.kind == "events"


@settings(max_examples=examples(60), deadline=None)
@given(st.integers(1, 3), st.integers(1, 3), st.integers(1, 7), st.data())
def test_threshold_packed_is_the_prefix_structure(m, p, N, data):
    """The packed builder of the prefix classes, which toggles only the bits that change
    from one block row to the next, against the definition: S_{k,l}(a, b) = 1 iff
    l <= last(k)[a, b], for last-known times that grow, jump, fall and go below -1."""
    from qigraph.classes import _common

    L = np.array(data.draw(st.lists(st.integers(-3, N - 1), min_size=N * m * p,
                                    max_size=N * m * p))).reshape(N, m, p)
    L = np.minimum(L, np.arange(N)[:, None, None])  # causal: l <= k
    got = _common.threshold_packed(lambda ks: L[ks], horizon=N, inputs=m, outputs=p).unpack()
    chunk, _common._CHUNK_BITS = _common._CHUNK_BITS, 1  # one block row at a time
    try:
        rowwise = _common.threshold_packed(lambda ks: L[ks], horizon=N, inputs=m,
                                           outputs=p).unpack()
    finally:
        _common._CHUNK_BITS = chunk
    want = np.zeros(((N + 1) * m, (N + 1) * p), dtype=bool)
    for k in range(N):
        for a in range(m):
            for l in range(N + 1):  # noqa: E741
                for b in range(p):
                    want[k * m + a, l * p + b] = l <= L[k, a, b]
    assert np.array_equal(got, want) and np.array_equal(rowwise, want)
