"""qigraph.rational: every number is read exactly (DESIGN.md, Arithmetic)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from qigraph.errors import InvalidInputError
from qigraph.rational import as_fraction, as_rational_matrix, format_rational, show

from .strategies import examples


@pytest.mark.parametrize("value, expected", [
    (0, Fraction(0)),
    (-7, Fraction(-7)),
    (10**30, Fraction(10**30)),
    (np.int64(-3), Fraction(-3)),
    (np.int8(5), Fraction(5)),
    (Fraction(2, 6), Fraction(1, 3)),
    ("1/3", Fraction(1, 3)),
    (" -4/6 ", Fraction(-2, 3)),
    ("-2.5e-3", Fraction(-1, 400)),
    ("0.1", Fraction(1, 10)),
    ("7", Fraction(7)),
    (sympy.Rational(1, 3), Fraction(1, 3)),
    (sympy.Rational(-22, 7), Fraction(-22, 7)),
    (sympy.Integer(4), Fraction(4)),
    (0.5, Fraction(1, 2)),
    (-0.0, Fraction(0)),
])
def test_as_fraction_is_exact(value, expected):
    out = as_fraction(value)
    assert type(out) is Fraction and out == expected


def test_a_float_is_taken_at_its_exact_binary_value():
    """The Python float 0.1 is 3602879701896397 / 2**55, not 1/10."""
    assert as_fraction(0.1) == Fraction(3602879701896397, 36028797018963968)
    assert as_fraction(0.1) != Fraction(1, 10)
    assert as_fraction(np.float64(0.1)) == Fraction(0.1)
    assert as_fraction(np.float32(0.1)) == Fraction(float(np.float32(0.1)))


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_every_finite_float_round_trips(x):
    assert float(as_fraction(x)) == x and as_fraction(x) == Fraction(x)


@pytest.mark.parametrize("value, found", [
    (float("nan"), "nan"),
    (float("inf"), "inf"),
    (float("-inf"), "-inf"),
    (np.float64("nan"), "nan"),
    (True, "boolean True"),
    (False, "boolean False"),
    (np.bool_(True), "boolean"),
    ("1/0", "'1/0'"),
    ("one", "'one'"),
    ("", "''"),
    ("nan", "'nan'"),
    ("inf", "'inf'"),
    (None, "NoneType"),
    ([1], "list"),
    (1 + 2j, "complex"),
    (sympy.Symbol("x"), "symbolic expression x"),
    (sympy.sqrt(2), "symbolic expression sqrt(2)"),
])
def test_as_fraction_rejects_non_numbers_and_non_finite_values(value, found):
    with pytest.raises(InvalidInputError) as info:
        as_fraction(value, key="plant.A[0][1]")
    message = str(info.value)
    assert message.startswith("plant.A[0][1]: expected ")
    assert f"found {found}" in message
    assert info.value.key == "plant.A[0][1]"


def test_sympy_irrational_numbers_are_rejected_not_rounded():
    """sqrt(2) is a sympy expression, not a Rational: it must not become a float."""
    with pytest.raises(InvalidInputError):
        as_fraction(sympy.pi)


def test_as_rational_matrix_reads_lists_arrays_and_sympy_matrices():
    out = as_rational_matrix([[1, "1/2"], [0.25, sympy.Rational(2, 3)]], key="B")
    assert out.dtype == object and out.shape == (2, 2)
    assert out.tolist() == [[1, Fraction(1, 2)], [Fraction(1, 4), Fraction(2, 3)]]
    assert all(type(x) is Fraction for x in out.flat)
    assert not out.flags.writeable
    assert as_rational_matrix(np.array([[1, 2]]), key="B").tolist() == [[1, 2]]
    assert as_rational_matrix(sympy.Matrix([[1, sympy.Rational(1, 2)]]), key="B").tolist() == [
        [1, Fraction(1, 2)]]
    assert as_rational_matrix([], key="B").shape == (0, 0)


@pytest.mark.parametrize("value, shape, message", [
    ([[1, 2], [3]], None, "B: expected rows of equal length, found row lengths [1, 2]"),
    ([[1, 2]], (3, None), "B: expected 3 rows, found 1 rows"),
    ([[1, 2]], (None, 3), "B: expected 3 columns, found 2 columns"),
    (5, None, "B: expected a matrix (a list of rows), found int"),
    ([1, 2], None,
     "B: expected a matrix (a list of rows), found a list that is not a list of rows"),
    (np.zeros(3), None, "B: expected a 2-D matrix, found a 1-D array"),
    ([[1, "x"]], None, "B[0][1]: expected a number or an exact rational string"),
    ([[1, float("nan")]], None, "B[0][1]: expected a finite number, found nan"),
])
def test_as_rational_matrix_errors(value, shape, message):
    with pytest.raises(InvalidInputError, match=None) as info:
        as_rational_matrix(value, key="B", shape=shape)
    assert str(info.value).startswith(message)


@pytest.mark.parametrize("x, expected", [
    (Fraction(3), 3), (Fraction(-1, 3), "-1/3"), (Fraction(0), 0), (Fraction(5, 2), "5/2"),
])
def test_format_rational_is_exact_and_reads_back(x, expected):
    out = format_rational(x)
    assert out == expected and type(out) is type(expected)
    assert as_fraction(out) == x


# -- the number policy at every length, and the fast matrix path -----------------------------

literals = st.builds(
    lambda sign, whole, frac, exp: f"{sign}{whole}{'.' + frac if frac else ''}"
                                   f"{'e' + str(exp) if exp is not None else ''}",
    st.sampled_from(["", "-", "+"]), st.from_regex(r"0|[1-9][0-9]{0,12}", fullmatch=True),
    st.from_regex(r"[0-9]{0,8}", fullmatch=True),
    st.none() | st.integers(-4300, 4300))


@given(st.lists(st.lists(literals | st.integers(-10 ** 20, 10 ** 20), min_size=3, max_size=3),
                min_size=1, max_size=4))
def test_the_fast_matrix_path_reads_every_literal_exactly(rows):
    """Float literals as a file's parser hands them over (FloatText) and ints, read by the
    vectorised path, equal one Fraction per entry."""
    from qigraph.rational import FloatText, RationalMatrix
    given_rows = [[FloatText(x) if isinstance(x, str) else x for x in row] for row in rows]
    M = RationalMatrix.of(given_rows, key="A")
    assert M.fractions().tolist() == [[Fraction(x) for x in row] for row in rows]
    assert M == RationalMatrix.of([[Fraction(x) for x in row] for row in rows], key="A")


@pytest.mark.parametrize("value", [10 ** 4300, -(10 ** 5000) + 7, Fraction(1, 3 ** 6000),
                                   Fraction(10 ** 9999 - 1, 7)],
                         ids=["10^4300", "-10^5000+7", "1/3^6000", "(10^9999-1)/7"])
def test_values_beyond_4300_digits_are_written_and_read_back_exactly(value):
    text = format_rational(Fraction(value))
    assert as_fraction(text) == value
    assert len(show(value)) < 60


def test_a_number_beyond_max_digits_is_refused_with_a_short_message():
    with pytest.raises(InvalidInputError) as info:
        as_fraction(10 ** 10000, key="A[0][0]")
    assert "at most 10000 digits" in str(info.value) and len(str(info.value)) < 140
    with pytest.raises(InvalidInputError, match="at most 10000 digits"):
        as_rational_matrix([["1" * 10001]], key="A")


@settings(max_examples=examples(40), deadline=None)
@given(st.lists(st.one_of(
    st.integers(-10 ** 12, 10 ** 12),
    st.builds(lambda m, f, e: f"{m}.{f}e{e}", st.integers(-999, 999), st.integers(0, 99999),
              st.integers(-30, 30)),
    st.builds(lambda m, f: f"{m}.{f}", st.integers(-10 ** 6, 10 ** 6), st.integers(0, 10 ** 6))),
    min_size=1, max_size=60), st.integers(1, 9))
def test_vectorised_decimals_in_chunks_are_exact(values, chunk):
    """The vectorised parse of ints and decimal literals, a few at a time, equals Fraction
    of each text."""
    from qigraph import rational

    saved, rational._DECIMALS_CHUNK = rational._DECIMALS_CHUNK, chunk
    try:
        out = rational._decimals(values)
    finally:
        rational._DECIMALS_CHUNK = saved
    assert out is not None
    numerators, denominator = out
    assert [Fraction(int(x), denominator) for x in numerators] == [Fraction(v) for v in values]
