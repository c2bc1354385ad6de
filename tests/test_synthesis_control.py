"""The ``Control`` data from Python: sizes checked against the plant, exact values, the
exact PSD test against the principal-minor criterion, the disturbance sets."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.synthesis import Control, Disturbance
from qigraph.synthesis.control import is_psd
from qigraph.synthesis.disturbance import polytope_vertices, vertices

from .strategies import examples


def control(**changes):
    data = dict(x0=[1, 0], U=[[1, 0], [0, 0]], V=[[0], [1]], b=[2, 1],
                disturbance=Disturbance.box("1/10"))
    data.update(changes)
    return Control(**data)


def test_problem_checks_the_control_against_the_plant():
    plant = qg.Plant([[1, 0], [0, 1]], [[1], [0]])
    structure = qg.sensing([[1, 1]], horizon=2)
    assert qg.Problem(plant, structure, control=control()).control.b[1] == 1
    with pytest.raises(qg.InvalidInputError,
                       match=r"^control.x0: expected 2 entries \(the plant's states\), found 3"):
        qg.Problem(plant, structure, control=control(x0=[1, 0, 0], U=[[1, 0, 0]], b=[1],
                                                     V=[[1]]))
    with pytest.raises(qg.InvalidInputError, match=r"^control.V: expected 1 columns"):
        qg.Problem(plant, structure, control=control(V=[[0, 0], [1, 0]]))
    with pytest.raises(qg.InvalidInputError, match=r"^control.disturbance.bound: expected a "
                       r"number or 2 entries"):
        qg.Problem(plant, structure, control=control(disturbance=Disturbance.box([1, 1, 1])))
    with pytest.raises(qg.InvalidInputError, match=r"^control: expected a qigraph.Control"):
        qg.Problem(plant, structure, control={"x0": [1, 0]})


def test_control_is_exact_and_validated():
    c = control(x0=[0.1, "1/3"])
    assert c.x0.tolist() == [Fraction(3602879701896397, 36028797018963968), Fraction(1, 3)]
    assert (c.terminal_cost == c.state_cost).all() and c.r == 0
    with pytest.raises(qg.InvalidInputError, match="^R: expected R and z given together"):
        control(z=[1])
    with pytest.raises(qg.InvalidInputError, match=r"^V: expected a 2 x \? matrix"):
        control(V=[[1]])
    with pytest.raises(qg.InvalidInputError, match="^state_cost: expected a symmetric"):
        control(state_cost=[[1, 1], [0, 1]])
    with pytest.raises(qg.InvalidInputError, match="^disturbance: expected a qigraph.Disturbance"):
        control(disturbance=0.1)
    with pytest.raises(qg.InvalidInputError, match="^bound: expected a number >= 0"):
        Disturbance.ball(-1)


def principal_minors_nonnegative(M) -> bool:
    n = len(M)
    S = sympy.Matrix(M)
    return all(S.extract(list(idx), list(idx)).det() >= 0
               for r in range(1, n + 1) for idx in itertools.combinations(range(n), r))


@st.composite
def symmetric(draw):
    n = draw(st.integers(1, 4))
    # a Gram matrix (PSD, often singular) perturbed or not
    k = draw(st.integers(0, n))
    entries = st.sampled_from([0, 1, -1, 2, Fraction(1, 2)])
    X = sympy.Matrix(n, k, draw(st.lists(entries, min_size=n * k, max_size=n * k)))
    M = X * X.T if k else sympy.zeros(n, n)
    if draw(st.booleans()):
        i, j = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
        d = sympy.Rational(draw(st.sampled_from([-1, 1, Fraction(-1, 4)])))
        M[i, j] += d
        if i != j:
            M[j, i] += d
    return [[Fraction(int(x.p), int(x.q)) for x in M.row(i)] for i in range(n)]


@settings(max_examples=examples(80))
@given(symmetric())
def test_exact_psd_test_agrees_with_principal_minors(M):
    assert is_psd(np.array(M, dtype=object)) == principal_minors_nonnegative(M)


def test_polytope_vertices_are_exact_and_boundedness_is_checked():
    square = Disturbance.polytope([[1, 0], [-1, 0], [0, 1], [0, -1]], ["1/2"] * 4)
    V = polytope_vertices(square.Hw, square.hw)
    assert sorted(map(tuple, V.tolist())) == [(Fraction(a, 2), Fraction(b, 2))
                                             for a in (-1, 1) for b in (-1, 1)]
    assert vertices(square, N=2, nw=2).shape == (16, 2, 2)
    assert vertices(Disturbance.ball(1), N=2, nw=2) is None
    assert vertices(Disturbance.box(1), N=17, nw=1) is None  # more than VERTEX_LIMIT
    half = Disturbance.polytope([[1, 0], [0, 1]], [1, 1])
    with pytest.raises(qg.InvalidInputError, match="expected a bounded polytope"):
        polytope_vertices(half.Hw, half.hw)


def test_cross_polytope_has_the_unit_vectors_as_vertices():
    """|w_0| + ... + |w_3| <= 1/2 as 16 rows s.w <= 1/2 (s in {-1, 1}^4): degenerate
    (each vertex lies on 8 facets), its vertices are +-e_i / 2 exactly."""
    signs = [list(s) for s in itertools.product([-1, 1], repeat=4)]
    cross = Disturbance.polytope(signs, ["1/2"] * 16)
    V = polytope_vertices(cross.Hw, cross.hw)
    expected = {tuple(Fraction(sign, 2) if j == i else Fraction(0) for j in range(4))
                for i in range(4) for sign in (-1, 1)}
    assert set(map(tuple, V.tolist())) == expected and len(V) == 8
    assert not V.flags.writeable  # shared by the callers of the cache
