"""Exact rational numbers and matrices, as read from Python objects and files.

ints, :class:`fractions.Fraction`, sympy Rationals and numpy integers are exact;
a float is taken at its exact binary value (``0.1`` as a Python float is
``3602879701896397/36028797018963968``).  Problem files are read before any float
is formed, so that the literal ``0.1`` in a file means ``1/10``; see
:mod:`qigraph.io`.  Strings such as ``"1/3"`` or ``"-2.5e-3"`` are exact rationals.
"""

from __future__ import annotations

import math
import numbers
from fractions import Fraction

import numpy as np

from .errors import InvalidInputError

__all__ = ["MAX_EXPONENT", "as_fraction", "as_rational_matrix", "exponent_ok", "format_rational"]


MAX_EXPONENT = 4300
"""The largest decimal exponent, in size, of a number written like ``"1e-5"``:
``"1e100000000"`` is short to write but a hundred million digits to compute with (4300 is
Python's own limit on the digits of an integer read from text)."""


def exponent_ok(text: str) -> bool:
    """Whether the decimal exponent of ``text`` (``"2.5e-3"``) is at most
    :data:`MAX_EXPONENT` in size; text without one, or not a number at all, passes.

    Examples
    --------
    >>> exponent_ok("1e-5"), exponent_ok("1/3"), exponent_ok("1e100000000")
    (True, True, False)
    """
    _, e, exponent = text.strip().lower().partition("e")
    try:
        return not e or abs(int(exponent)) <= MAX_EXPONENT
    except ValueError:  # not an exponent, or one of more than 4300 digits
        return not exponent.strip().lstrip("+-").isdigit()


def as_fraction(value, *, key: str = "value") -> Fraction:
    """Convert one number to an exact :class:`~fractions.Fraction`.

    Examples
    --------
    >>> as_fraction("1/3"), as_fraction("-2.5e-3"), as_fraction(2)
    (Fraction(1, 3), Fraction(-1, 400), Fraction(2, 1))
    >>> as_fraction(0.5)
    Fraction(1, 2)
    >>> as_fraction(float("nan"), key="plant.A[0][0]")
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: plant.A[0][0]: expected a finite number, found nan
    """
    if isinstance(value, bool | np.bool_):
        raise InvalidInputError(key, expected="a number", found=f"boolean {value!r}")
    if isinstance(value, Fraction):
        return value
    if isinstance(value, numbers.Integral):
        return Fraction(int(value))
    if isinstance(value, str):
        if not exponent_ok(value):
            raise InvalidInputError(
                key, expected=f"a number with a decimal exponent of at most {MAX_EXPONENT} "
                "in size", found=repr(value) if len(value) <= 40 else repr(value[:40] + "..."))
        try:
            out = Fraction(value.strip())
        except (ValueError, ZeroDivisionError):
            raise InvalidInputError(
                key, expected='a number or an exact rational string such as "1/3"',
                found=repr(value),
            ) from None
        return out
    if isinstance(value, numbers.Real):
        if hasattr(value, "p") and hasattr(value, "q"):  # sympy Rational and Integer
            return Fraction(int(value.p), int(value.q))
        f = float(value)
        if not math.isfinite(f):
            raise InvalidInputError(key, expected="a finite number", found=repr(f))
        return Fraction(f)
    found = type(value).__name__
    if hasattr(value, "free_symbols"):
        found = f"symbolic expression {value}"
    raise InvalidInputError(key, expected="a number", found=found)


def as_rational_matrix(value, *, key: str, shape: tuple[int | None, int | None] | None = None
                       ) -> np.ndarray:
    """Convert a matrix to a 2-D numpy object array of Fractions.

    ``shape`` may hold ``None`` for a free dimension.

    Examples
    --------
    >>> as_rational_matrix([[1, "1/2"]], key="B")
    array([[Fraction(1, 1), Fraction(1, 2)]], dtype=object)
    >>> as_rational_matrix([[1, 2]], key="B", shape=(3, None))
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: B: expected 3 rows, found 1 rows
    """
    rows = _rows(value, key)
    width = {len(r) for r in rows}
    if len(width) > 1:
        raise InvalidInputError(key, expected="rows of equal length",
                                found=f"row lengths {sorted(width)}")
    ncols = width.pop() if width else 0
    if shape is not None:
        if shape[0] is not None and len(rows) != shape[0]:
            raise InvalidInputError(key, expected=f"{shape[0]} rows", found=f"{len(rows)} rows")
        if shape[1] is not None and ncols != shape[1]:
            raise InvalidInputError(key, expected=f"{shape[1]} columns", found=f"{ncols} columns")
    out = np.empty((len(rows), ncols), dtype=object)
    for i, row in enumerate(rows):
        for j, x in enumerate(row):
            out[i, j] = as_fraction(x, key=f"{key}[{i}][{j}]")
    out.flags.writeable = False
    return out


def _rows(value, key: str) -> list:
    if isinstance(value, np.ndarray):
        if value.ndim != 2:
            raise InvalidInputError(key, expected="a 2-D matrix", found=f"a {value.ndim}-D array")
        return [list(r) for r in value]
    if hasattr(value, "tolist") and hasattr(value, "shape"):  # sympy and flint matrices
        return [list(r) for r in value.tolist()]
    if not isinstance(value, list | tuple) or any(not isinstance(r, list | tuple) for r in value):
        raise InvalidInputError(key, expected="a matrix (a list of rows)",
                                found=type(value).__name__ if not isinstance(value, list | tuple)
                                else "a list that is not a list of rows")
    return [list(r) for r in value]


def format_rational(x: Fraction) -> int | str:
    """An exact JSON value for ``x``: an int, or a string ``"p/q"``.

    Examples
    --------
    >>> format_rational(Fraction(3)), format_rational(Fraction(-1, 3))
    (3, '-1/3')
    """
    return int(x) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"
