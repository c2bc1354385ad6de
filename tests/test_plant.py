"""qigraph.plant: shapes, defaults, and the Markov patterns Delta_g = Struct(C A^g B)
of the paper's Theorem 1 in each arithmetic."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qigraph as qg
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
