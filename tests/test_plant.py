"""qigraph.plant: shapes, defaults, and the Markov patterns Delta_g = Struct(C A^g B)
of the paper's Theorem 1 in each arithmetic."""

from __future__ import annotations

import math
import re
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph import plant as plant_module
from qigraph.errors import InvalidInputError

from . import definition
from .strategies import any_plants, cancellation_plants, examples

CANCELLATION = dict(A=[[1, 0], [0, 1]], B=[[1], [-1]], C=[[1, 1]])


@pytest.mark.parametrize("kwargs, message", [
    (dict(A=[[1, 0]], B=[[1]]), "A: expected a square matrix, found shape (1, 2)"),
    (dict(A=[[1], [0]], B=[[1]]), "A: expected a square matrix, found shape (2, 1)"),
    (dict(A=[], B=[]), "A: expected at least one state, found an empty matrix"),
    (dict(A=[[0, 1], [0, 0]], B=[[1]]), "B: expected 2 rows, found 1 rows"),
    (dict(A=[[0]], B=[[]]), "B: expected at least one input, found 0 columns"),
    (dict(A=[[0, 1], [0, 0]], B=[[1], [0]], C=[[1]]), "C: expected 2 columns, found 1 columns"),
    (dict(A=[[0]], B=[[1]], C=[]), "C: expected 1 columns, found 0 columns"),
    (dict(A=[[0, 1], [0, 0]], B=[[1], [0]], D=[[1, 0]]), "D: expected 2 rows, found 1 rows"),
    (dict(A=[[0]], B=[[1]], H=[[0, 0]]), "H: expected 1 columns, found 2 columns"),
    (dict(A=[[0]], B=[[1]], C=[[1], [1]], H=[[0]]), "H: expected 2 rows, found 1 rows"),
    (dict(A=[[0]], B=[[1]], D=[[1, 1]], H=[[0]]), "H: expected 2 columns, found 1 columns"),
    (dict(A=[[float("nan")]], B=[[1]]), "A[0][0]: expected a finite number, found nan"),
    (dict(A=[[0]], B=[[True]]), "B[0][0]: expected a number, found boolean True"),
    (dict(A=[[0]], B=[[1, 2], [3]]), "B: expected rows of equal length"),
])
def test_shapes_and_entries_are_validated_with_messages(kwargs, message):
    A, B = kwargs.pop("A"), kwargs.pop("B")
    C = kwargs.pop("C", None)
    with pytest.raises(InvalidInputError) as info:
        qg.Plant(A, B, C, **kwargs)
    assert str(info.value).startswith(message)


def test_defaults_are_c_identity_d_identity_h_zero():
    plant = qg.Plant([[0, 1, 0], [0, 0, 1], [0, 0, 0]], [[1], [0], [0]])
    assert (plant.n, plant.m, plant.p, plant.nw) == (3, 1, 3, 3)
    eye = [[Fraction(int(i == j)) for j in range(3)] for i in range(3)]
    assert plant.C.tolist() == eye and plant.D.tolist() == eye
    assert plant.H.tolist() == [[0] * 3] * 3
    wide = qg.Plant([[0]], [[1]], [[1], [2]], D=[[1, 2, 3, 4]])
    assert wide.H.shape == (2, 4) and not wide.H.any() and wide.nw == 4
    for M in (plant.A, plant.B, plant.C, plant.D, plant.H):
        assert M.dtype == object and all(type(x) is Fraction for x in M.flat)
        assert not M.flags.writeable


def test_entries_are_exact():
    plant = qg.Plant([["1/3"]], [[0.1]], [[Fraction(2, 4)]])
    assert plant.A[0, 0] == Fraction(1, 3)
    assert plant.B[0, 0] == Fraction(0.1)  # a Python float: its exact binary value
    assert plant.C[0, 0] == Fraction(1, 2)


def test_equality_is_by_value():
    assert qg.Plant([[0]], [[1]]) == qg.Plant([[0.0]], [["1"]])
    assert qg.Plant([[0]], [[1]]) != qg.Plant([[0]], [[1]], D=[[1, 1]])
    assert qg.Plant([[0]], [[1]]) != qg.Plant([[1]], [[1]])
    assert repr(qg.Plant([[0]], [[1]])) == "Plant(n=1, m=1, p=1, nw=1)"


def test_cancellation_plant_in_each_arithmetic():
    """C = [1 1], B = [1; -1]: C A^g B = 0 for every g by cancellation.  Exact and numeric
    see zero; structural, which assumes every path of the graph has a nonzero gain,
    sees one."""
    plant = qg.Plant(**CANCELLATION)
    for g in range(4):
        assert plant.markov_pattern(g).tolist() == [[False]]
        assert plant.markov_pattern(g, arithmetic="numeric").tolist() == [[False]]
        assert plant.markov_pattern(g, arithmetic="structural").tolist() == [[True]]


def test_numeric_arithmetic_ignores_a_float_residue_but_exact_does_not_need_to():
    """0.1 + 0.2 - 0.3 leaves 5.6e-17 in floating point; in the exact arithmetic the
    (rational) entries 1/10, 2/10 and -3/10 cancel exactly."""
    cancel = qg.Plant([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [["1/10"], ["2/10"], ["-3/10"]],
                      [[1, 1, 1]])
    assert cancel.markov_pattern(0).tolist() == [[False]]
    assert cancel.markov_pattern(0, arithmetic="numeric").tolist() == [[False]]
    assert cancel.markov_pattern(0, arithmetic="numeric", rtol=0.0).tolist() == [[True]]
    assert cancel.markov_pattern(0, arithmetic="structural").tolist() == [[True]]


@settings(max_examples=examples(60))
@given(cancellation_plants())
def test_generated_cancellation_plants_cancel_exactly(plant):
    for g in range(4):
        assert not plant.markov_pattern(g)[0, 0]
    assert plant.markov_pattern(0, arithmetic="structural")[0, 0]


@settings(max_examples=examples(60))
@given(any_plants(), st.integers(0, 6))
def test_markov_patterns_equal_direct_fraction_powers(plant, count):
    expected = definition.markov_patterns(plant, count)
    got = plant.markov_patterns(count)
    assert len(got) == count
    for g in range(count):
        assert got[g].dtype == bool and got[g].shape == (plant.p, plant.m)
        assert np.array_equal(got[g], expected[g]), g
        assert np.array_equal(plant.markov_pattern(g), expected[g])
        assert not got[g].flags.writeable


def test_markov_patterns_are_cached_and_extended_consistently():
    """Asking for a few patterns, then more, gives the same as asking for all at once."""
    A, B, C = [[0, 1, 0], [0, 0, 1], [1, 0, 0]], [[1], [0], [0]], [[1, 0, 0]]
    first = qg.Plant(A, B, C)
    first.markov_patterns(2)
    first.markov_patterns(2, arithmetic="structural")
    fresh = qg.Plant(A, B, C)
    for arithmetic in qg.ARITHMETICS:
        assert [d.tolist() for d in first.markov_patterns(7, arithmetic=arithmetic)] == [
            d.tolist() for d in fresh.markov_patterns(7, arithmetic=arithmetic)]
    assert [int(d[0, 0]) for d in fresh.markov_patterns(7)] == [1, 0, 0, 1, 0, 0, 1]


def test_markov_patterns_reject_bad_arguments():
    plant = qg.Plant([[0]], [[1]])
    with pytest.raises(InvalidInputError, match="arithmetic: expected one of exact"):
        plant.markov_patterns(2, arithmetic="float")
    with pytest.raises(InvalidInputError, match="count: expected an integer >= 0"):
        plant.markov_patterns(-1)
    with pytest.raises(InvalidInputError, match="rtol: expected a finite number >= 0"):
        plant.markov_patterns(2, arithmetic="numeric", rtol=float("nan"))


@settings(max_examples=examples(40))
@given(any_plants(), st.integers(1, 5))
def test_stacked_cb_equals_the_block_formula(plant, N):
    """Block (h, l) of bold CB is C A^{h-l-1} B for l < h <= N, zero otherwise
    (CB = (I kron C) E (I kron B), appendix)."""
    cb = plant.stacked_cb(N)
    assert cb.shape == (plant.p * (N + 1), plant.m * (N + 1))
    assert cb.tolist() == definition.stacked_cb(plant, N)
    assert all(type(x) is Fraction for x in cb.flat)
    pattern = plant.stacked_cb_pattern(N)
    assert np.array_equal(pattern, definition.struct_cb(definition.stacked_cb(plant, N)))
    structural = plant.stacked_cb_pattern(N, arithmetic="structural")
    assert not (pattern & ~structural).any()


def test_stacked_cb_of_the_appendix_by_kronecker_products():
    """bold CB = (I_{N+1} kron C) E (I_{N+1} kron B) with E of the appendix, built here
    with numpy object arrays for a 2-state plant."""
    A = np.array([[Fraction(1, 2), 1], [0, -1]], dtype=object)
    B = np.array([[1], [2]], dtype=object)
    C = np.array([[1, -1]], dtype=object)
    N, n = 3, 2
    E = np.zeros((n * (N + 1), n * (N + 1)), dtype=object)
    for i in range(N + 1):
        for j in range(i):
            E[i * n:(i + 1) * n, j * n:(j + 1) * n] = np.linalg.matrix_power(A, i - j - 1) \
                if i - j - 1 else np.eye(n, dtype=int).astype(object)
    eye = np.eye(N + 1, dtype=int).astype(object)
    expected = np.kron(eye, C).dot(E).dot(np.kron(eye, B))
    got = qg.Plant(A, B, C).stacked_cb(N)
    assert got.tolist() == [[Fraction(x) for x in row] for row in expected.tolist()]


# -- the two exact paths: residues modulo primes, and python-flint integer matrices --------

def exact_paths(plant: qg.Plant, count: int) -> list[np.ndarray]:
    """The patterns of both exact paths of Plant._exact, whatever the dispatch would pick,
    with and without the identity factors dropped."""
    A, B, C = (plant_module._integer_matrix(plant.rational(k)) for k in "ABC")
    B_, C_ = (None if plant_module._is_identity(M) else M for M in (B, C))
    factors = [(B, C)] + ([(B_, C_)] if B_ is None or C_ is None else [])
    return [path(A, b, c, start=0, stop=count)
            for path in (plant_module._modular_patterns, plant_module._fmpz_patterns)
            for b, c in factors]


def fmpz_reference(A, B, C, count: int) -> list[np.ndarray]:
    """Struct(C A^g B) in python-flint integer matrices, with nothing left out: the exact
    path as it was before the residues (rational entries scaled to integers)."""
    import flint

    def integers(M):
        M = [[Fraction(x) for x in row] for row in M]
        scale = math.lcm(*(x.denominator for row in M for x in row))
        return flint.fmpz_mat([[int(x * scale) for x in row] for row in M])

    Af, X, Cf = integers(A), integers(B), integers(C)
    out = []
    for _ in range(count):
        out.append(np.array((Cf * X).entries(), dtype=object).reshape(len(C), len(B[0])) != 0)
        X = Af * X
    return out


@settings(max_examples=examples(80))
@given(any_plants(), st.integers(0, 7), st.booleans())
def test_both_exact_paths_equal_direct_fraction_powers(plant, count, identity_b):
    """Random plants, one in four cancelling exactly; B = I and C = I (factors that are not
    multiplied by) are drawn too."""
    if identity_b:
        plant = qg.Plant(plant.A, np.eye(plant.n, dtype=int), plant.C)
    expected = np.array(definition.markov_patterns(plant, count), dtype=bool).reshape(
        count, plant.p, plant.m)
    for got in exact_paths(plant, count):
        assert got.dtype == bool and np.array_equal(got, expected)


@settings(max_examples=examples(30))
@given(cancellation_plants(), st.sampled_from([10**6, -(3**40), 2**61 + 1]),
       st.sampled_from([Fraction(1, 3**30), Fraction(10**25, 7), 1]))
def test_huge_entries_and_cancellation_agree_with_fmpz(plant, big, scale):
    """Entries far past 64 bits and denominators that scale them further: many primes, the
    object-array residues, and primes reduced one by one (A's entries too large to share),
    with an entry that cancels to zero at every g among entries of hundreds of digits."""
    A = plant.A.copy()
    A[0, 0] = A[1, 1] = Fraction(big)  # still the eigenvalue of e_0 - e_1
    plant = qg.Plant(A * scale, plant.B, plant.C)
    expected = fmpz_reference(plant.A, plant.B, plant.C, 12)
    for got in exact_paths(plant, 12):
        assert np.array_equal(got, np.array(expected))
        assert not got[:, 0, 0].any()  # cancels at every g


@pytest.mark.parametrize("group, one_thread", [(1, 1), (3, 5), (1 << 22, 1 << 18)])
def test_modular_path_in_groups_of_primes_and_blocks_of_columns(monkeypatch, group,
                                                                one_thread):
    """A banded plant like the benchmarks' (B = C = I), then with general B and C, and with
    A too large to share across primes; primes taken in groups and products in blocks."""
    rng = np.random.default_rng(5)
    n = 12
    A = np.diag(rng.choice([-2, -1, 1, 2], n)) + np.diag(rng.choice([-1, 1], n - 1), 1) \
        + np.diag(rng.choice([-1, 2], n - 1), -1)
    B, C = rng.integers(-2, 3, (n, 4)), rng.integers(-2, 3, (3, n))
    cases = [(A, np.eye(n, dtype=int), np.eye(n, dtype=int)), (A, B, C),
             (A * 10**12, B, C * 10**12)]
    monkeypatch.setattr(plant_module, "_GROUP", group)
    monkeypatch.setattr(plant_module, "_ONE_THREAD", one_thread)
    for a, b, c in cases:
        plant = qg.Plant(a, b, c)
        expected = fmpz_reference(a.tolist(), b.tolist(), c.tolist(), 30)
        for got in exact_paths(plant, 30):
            assert np.array_equal(got, np.array(expected))


def test_the_dispatch_takes_residues_for_large_plants_and_both_give_the_fmpz_patterns():
    """m = p = n = 20 over 39 patterns is above _MODULAR_WORK (the residues), n = 3 below."""
    rng = np.random.default_rng(1)
    for n, count in ((20, 39), (3, 6)):
        A = rng.integers(-2, 3, (n, n)) * (rng.random((n, n)) < 3 / n)
        plant = qg.Plant(A, np.eye(n, dtype=int))
        modular = n * n * n * count >= plant_module._MODULAR_WORK
        assert modular == (n == 20)
        expected = fmpz_reference(A.tolist(), np.eye(n, dtype=int).tolist(),
                                  np.eye(n, dtype=int).tolist(), count)
        assert np.array_equal(np.array(plant.markov_patterns(count)), np.array(expected))


@settings(max_examples=examples(60))
@given(any_plants(), st.integers(1, 6))
def test_entry_bound_bounds_every_markov_parameter(plant, count):
    """The bound of the residues, with identity factors given or left out (None)."""
    A, B, C = (plant_module._integer_matrix(plant.rational(k)) for k in "ABC")
    bound = plant_module._entry_bound(A, B, C, count=count)
    if plant_module._is_identity(C):
        assert plant_module._entry_bound(A, B, None, count=count) == bound
    X = B
    for _ in range(count):
        assert all(abs(int(x)) <= bound for x in (C.dot(X)).flat)
        X = A.dot(X)


@settings(max_examples=examples(200))
@given(st.integers(2, 1 << 52), st.integers(-(1 << 53), 1 << 53),
       st.sampled_from([None, -3, 0, 1, -1]), st.integers(-1, 1))
def test_reduce_is_exact_mod_p_up_to_the_float_bound(P, y, k, d):
    """Y mod P for |Y| + P <= 2**53, drawn anywhere or next to a multiple of P (k = -1:
    the largest multiple in range)."""
    if k is not None:
        y = (k if k >= 0 else k + 1 - (1 << 53) // P if k == -1 else k) * P + d
    assume(abs(y) + P <= 1 << 53)
    assert float(y) == y  # every such integer is a float
    assert plant_module._reduce(np.array([float(y)]), np.array([float(P)]))[0] == y % P


def test_primes_are_the_largest_below_the_limit_until_their_product_exceeds():
    primes = plant_module._primes(100, product_above=10**6)
    assert primes == [97, 89, 83, 79]  # 97 * 89 * 83 = 716539 <= 10**6
    assert plant_module._primes(100, product_above=0) == []


@pytest.mark.parametrize("listed, bound", [(False, "|C| |A|^1 |B|"),
                                           (True, "|C_2| |A_1| ... |B_0|")])
def test_numeric_arithmetic_refuses_a_markov_bound_that_underflows(listed, bound):
    """|C| |A| |B| = 1e-300 * 1e-300 underflows where the graph has a walk: refused, never
    read as a zero pattern (time-invariant and time-varying plants alike)."""
    A = [[0, "1e-300"], ["1e-300", "1e300"]]
    plant = qg.Plant([A] * 4 if listed else A, [[1], [0]], [[0, 1]])
    with pytest.raises(qg.InvalidInputError, match=re.escape(f"{bound} underflows to 0")):
        qg.check(plant, qg.sensing([[1]], horizon=4), arithmetic="numeric")
