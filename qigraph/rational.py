r"""Exact rational numbers and matrices, as read from Python objects and files: the one
number policy.

**Reading.**  ints, :class:`fractions.Fraction`, sympy Rationals and numpy integers are
exact; a float is taken at its exact binary value (``0.1`` as a Python float is
``3602879701896397/36028797018963968``).  Problem files are read before any float is
formed: a float literal such as ``0.1`` reaches this module as its text
(:class:`FloatText`) and means ``1/10``; strings such as ``"1/3"`` or ``"-2.5e-3"`` are
exact rationals.  Every number must have a decimal exponent of at most
:data:`MAX_EXPONENT` in size and, once exact, at most :data:`MAX_DIGITS` decimal digits in
its numerator and in its denominator; anything else (``nan``, ``inf``, ``1e100000000``,
a symbol) is refused with :class:`~qigraph.errors.InvalidInputError`, naming the entry.

**Writing.**  :func:`format_rational` writes any exact value, of any size: an integer of
at most :data:`TEXT_DIGITS` digits as an int, anything else as a string (``"-1/3"``,
or the digits of a longer integer), so every JSON or TOML reader (Python's included,
whose integer parser stops at 4,300 digits) reads it back exactly.  Long digit strings
are converted with python-flint, never through Python's limited ``int``/``str``
conversions, and never by changing ``sys.set_int_max_str_digits`` (library code leaves
global state alone).

**Messages.**  :func:`show` gives a short text of any value for an error message:
long values are abbreviated to their first digits and their length.

**Matrices.**  :class:`RationalMatrix` holds an exact matrix as integer numerators over
one common denominator: the form exact computations want (python-flint integer
matrices), compact, and fast to build from large files; its
:meth:`~RationalMatrix.fractions` view is made on first use.
"""

from __future__ import annotations

import math
import numbers
import re
from fractions import Fraction

import numpy as np

from .errors import InvalidInputError

__all__ = ["FLOATS", "MAX_DIGITS", "MAX_EXPONENT", "TEXT_DIGITS", "FloatText", "FloatWarning",
           "ParsedFloats", "RationalMatrix", "as_fraction", "as_rational_matrix", "exponent_ok", "float_note",
           "format_rational", "int_text", "show"]


MAX_EXPONENT = 4300
"""The largest decimal exponent, in size, of a number written like ``"1e-5"``:
``"1e100000000"`` is short to write but a hundred million digits to compute with (4300 is
Python's own limit on the digits of an integer read from text)."""

MAX_DIGITS = 10_000
"""The most decimal digits of the numerator, and of the denominator, of an exact number
read (from a file or the Python API): enough for every value a file can write with an
exponent of :data:`MAX_EXPONENT`, and a bound on the cost of exact arithmetic."""

TEXT_DIGITS = 4300
"""Integers of at most this many digits are written as JSON or TOML integers; longer
ones as strings (Python's own parsers refuse integer literals beyond 4,300 digits)."""

_LIMIT = 10 ** MAX_DIGITS
_TEXT_LIMIT = 10 ** TEXT_DIGITS

_NUMBER = re.compile(r"""
    \s*(?P<sign>[-+]?)(?=\d|\.\d)
    (?P<num>\d*|\d+(?:_\d+)*)
    (?:
        (?:/(?P<denom>\d+(?:_\d+)*))?
      | (?:\.(?P<decimal>\d+(?:_\d+)*|))?(?:[eE](?P<exp>[-+]?\d+(?:_\d+)*))?
    )\s*\Z""", re.VERBOSE)
"""The exact rational strings: what :class:`fractions.Fraction` reads from text."""


class FloatText(str):
    """The text of a float literal of a problem file (``0.1``, ``2.5e-3``), kept as
    written until it is used, so that it is read exactly, and so that a field that takes
    integers can refuse it (``horizon = 2.0``) naming it as written.

    Examples
    --------
    >>> x = FloatText("2.0")
    >>> x, as_fraction(x)
    (2.0, Fraction(2, 1))
    """

    __slots__ = ()

    def __repr__(self) -> str:
        return str(self)


def exponent_ok(text: str) -> bool:
    """Whether the decimal exponent of ``text`` (``"2.5e-3"``) is at most
    :data:`MAX_EXPONENT` in size; text without one, or not a number at all, passes.

    Examples
    --------
    >>> exponent_ok("1e-5"), exponent_ok("1/3"), exponent_ok("1e100000000")
    (True, True, False)
    """
    _, e, exponent = text.strip().lower().partition("e")
    if not e:
        return True
    digits = exponent.strip().lstrip("+-").replace("_", "")
    if not digits.isdigit():
        return True  # not an exponent: whoever reads the text refuses it
    return len(digits.lstrip("0")) <= len(str(MAX_EXPONENT)) and int(digits) <= MAX_EXPONENT


def int_text(x: int) -> str:
    """The decimal digits of an integer of any size.

    Examples
    --------
    >>> int_text(-120), len(int_text(10 ** 5000))
    ('-120', 5001)
    """
    if -_TEXT_LIMIT < x < _TEXT_LIMIT:
        return str(x)
    import flint

    return str(flint.fmpz(x))


def _text_int(digits: str) -> int:
    """The integer of a string of decimal digits (and underscores) of any length."""
    digits = digits.replace("_", "")
    if len(digits) <= TEXT_DIGITS:
        return int(digits) if digits else 0
    import flint

    return int(flint.fmpz(digits))


def show(x, *, limit: int = 40, quote: bool = True) -> str:
    """A short text of ``x`` for a message: its ``repr`` (``str`` for a Fraction, and for
    a string when ``quote`` is false), abbreviated past ``limit`` characters to its
    beginning and its length.

    Examples
    --------
    >>> show(Fraction(1, 3)), show("1/3"), show(2.0), show("1/3", quote=False)
    ('1/3', "'1/3'", '2.0', '1/3')
    >>> show(10 ** 5000)
    '10000000000000000000... (an integer of 5001 digits)'
    """
    if isinstance(x, Fraction):
        if x.denominator == 1:
            return show(x.numerator, limit=limit)
        text = f"{int_text(x.numerator)}/{int_text(x.denominator)}"
    elif isinstance(x, int) and not isinstance(x, bool):
        text = int_text(x)
        if len(text) > limit:
            return f"{text[:20]}... (an integer of {len(text.lstrip('-'))} digits)"
    elif isinstance(x, FloatText) or (isinstance(x, str) and not quote):
        text = str(x)
    else:
        text = repr(x)
    if len(text) <= limit:
        return text
    return f"{text[:20]}... ({len(text)} characters)"


def as_fraction(value, *, key: str = "value", floats: str = "exact") -> Fraction:
    """Convert one number to an exact :class:`~fractions.Fraction` (the module's policy).

    ``floats`` says how a Python or numpy float is read: ``"exact"``, at its exact
    binary value (``0.1`` is ``3602879701896397/36028797018963968``), or ``"decimal"``,
    as the shortest decimal that prints as it (``0.1`` is ``1/10``).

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
    >>> as_fraction(10 ** 12000, key="plant.A[0][0]")
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: plant.A[0][0]: expected a number of at most 10000 digits, found 10000000000000000000... (an integer of 12001 digits)
    """
    if isinstance(value, bool | np.bool_):
        raise InvalidInputError(key, expected="a number", found=f"boolean {value!r}")
    if isinstance(value, Fraction):
        out = value
    elif isinstance(value, numbers.Integral):
        out = Fraction(int(value))
    elif isinstance(value, str):
        out = _parse(value, key=key)
    elif isinstance(value, numbers.Real):
        if hasattr(value, "p") and hasattr(value, "q"):  # sympy Rational and Integer
            out = Fraction(int(value.p), int(value.q))
        else:
            f = float(value)
            if not math.isfinite(f):
                raise InvalidInputError(key, expected="a finite number", found=repr(f))
            out = Fraction(f) if _check_floats(floats) == "exact" else Fraction(_decimal(value))
    else:
        found = type(value).__name__
        if hasattr(value, "free_symbols"):
            found = show(f"symbolic expression {value}", limit=80).strip("'\"")
        raise InvalidInputError(key, expected="a number", found=found)
    if not (-_LIMIT < out.numerator < _LIMIT and out.denominator < _LIMIT):
        raise InvalidInputError(key, expected=f"a number of at most {MAX_DIGITS} digits",
                                found=show(out))
    return out


FLOATS = ("exact", "decimal")
"""How Python and numpy floats are read (:func:`as_fraction`, ``floats=``)."""


class FloatWarning(UserWarning):
    """A Python float was read at its exact binary value, which is not the decimal it
    prints as (``0.2`` is ``3602879701896397/18014398509481984``): a cancellation the
    decimals would have had may be missing.  Write such numbers as strings (``"0.2"``)
    or Fractions, or read floats as decimals with ``floats="decimal"``."""


def _check_floats(floats) -> str:
    if floats not in FLOATS:
        raise InvalidInputError("floats", expected="'exact' or 'decimal'", found=show(floats))
    return floats


def _decimal(value) -> str:
    """The shortest decimal that prints as the float ``value`` (numpy's own for numpy
    floats, so that float32 0.1 is 0.1)."""
    return str(value) if isinstance(value, np.floating) else repr(float(value))


def float_note(value, *, key: str) -> str | None:
    """If ``value`` is a float whose exact binary value is not the decimal it prints as,
    the sentence that says so; else None.

    Examples
    --------
    >>> print(float_note(0.2, key="plant.A[0][0]"))
    plant.A[0][0] = 0.2 is a float, read at its exact binary value 3602879701896397/18014398509481984
    >>> float_note(0.5, key="A[0][0]") is None
    True
    """
    if not isinstance(value, float | np.floating) or not math.isfinite(value):
        return None
    exact = Fraction(float(value))
    if exact == Fraction(_decimal(value)):
        return None
    return f"{key} = {_decimal(value)} is a float, read at its exact binary value {show(exact)}"


def _parse(text: str, *, key: str) -> Fraction:
    """An exact rational string (or float literal) as a Fraction."""
    if not exponent_ok(text):
        raise InvalidInputError(
            key, expected=f"a number with a decimal exponent of at most {MAX_EXPONENT} in size",
            found=show(text))
    match = _NUMBER.match(text)
    if match is None:
        expected = ("a finite number" if isinstance(text, FloatText)
                    else 'a number or an exact rational string such as "1/3"')
        raise InvalidInputError(key, expected=expected, found=show(text))
    num, denom = match["num"], match["denom"]
    decimal, exp = match["decimal"] or "", match["exp"]
    if len(num) + len(decimal) > MAX_DIGITS or (denom and len(denom) > MAX_DIGITS):
        raise InvalidInputError(key, expected=f"a number of at most {MAX_DIGITS} digits",
                                found=show(text))
    numerator = _text_int(num + decimal)
    if denom is not None:
        denominator = _text_int(denom)
        if denominator == 0:
            raise InvalidInputError(key, expected="a nonzero denominator", found=show(text))
    else:
        shift = int(exp.replace("_", "")) if exp else 0
        shift -= len(decimal.replace("_", ""))
        numerator, denominator = ((numerator * 10 ** shift, 1) if shift >= 0
                                  else (numerator, 10 ** -shift))
    out = Fraction(numerator, denominator)
    return -out if match["sign"] == "-" else out


def format_rational(x: Fraction) -> int | str:
    """An exact JSON (or TOML) value for ``x``: an int of at most :data:`TEXT_DIGITS`
    digits, else a string ``"p/q"`` or the digits of a longer integer.

    Examples
    --------
    >>> format_rational(Fraction(3)), format_rational(Fraction(-1, 3))
    (3, '-1/3')
    >>> len(format_rational(Fraction(10 ** 4300)))
    4301
    """
    if x.denominator == 1:
        n = x.numerator
        return int(n) if -_TEXT_LIMIT < n < _TEXT_LIMIT else int_text(n)
    return f"{int_text(x.numerator)}/{int_text(x.denominator)}"


# -- matrices --------------------------------------------------------------------------------

class RationalMatrix:
    r"""An exact rational matrix: integer numerators over one common denominator.

    Build one with :meth:`of`, which validates any matrix-like input entry by entry
    under the module's policy (fast paths for integer and float-literal matrices).  The
    numerators are reduced: their gcd with :attr:`denominator` is 1.

    Attributes
    ----------
    numerators : numpy.ndarray of int (object dtype), read-only
    denominator : int
        At least 1.
    shape : tuple of int

    Examples
    --------
    >>> M = RationalMatrix.of([[1, "1/2"], [FloatText("0.25"), 3]], key="A")
    >>> M.denominator, M.numerators.tolist()
    (4, [[4, 2], [1, 12]])
    >>> M.fractions()[0, 1]
    Fraction(1, 2)
    >>> M == RationalMatrix.of([[1, 0.5], [0.25, 3]], key="A")
    True
    """

    __slots__ = ("numerators", "denominator", "_fractions")

    def __init__(self, numerators: np.ndarray, denominator: int = 1):
        numerators = np.asarray(numerators, dtype=object)
        if numerators.ndim != 2:
            raise ValueError("RationalMatrix: numerators must be 2-D")
        g = math.gcd(denominator, *numerators.ravel().tolist()) if numerators.size else \
            denominator
        if g > 1:
            numerators = np.array([x // g for x in numerators.ravel().tolist()],
                                  dtype=object).reshape(numerators.shape)
            denominator //= g
        numerators.flags.writeable = False
        self.numerators = numerators
        self.denominator = int(denominator)
        self._fractions = None

    @classmethod
    def of(cls, value, *, key: str, shape: tuple[int | None, int | None] | None = None,
           floats: str = "exact", notes: list | None = None) -> RationalMatrix:
        """Validate and convert a matrix (nested lists, a numpy, sympy or flint matrix, or
        a :class:`RationalMatrix`) to an exact :class:`RationalMatrix`.

        ``shape`` may hold ``None`` for a free dimension.  ``floats`` is as for
        :func:`as_fraction`; with ``"exact"``, the :func:`float_note` of every float
        entry whose binary value is not its decimal is appended to ``notes`` (when given),
        so that the caller can warn once (:class:`FloatWarning`).

        Raises
        ------
        InvalidInputError
            Naming the entry (``key[i][j]``), expected versus found.

        Examples
        --------
        >>> RationalMatrix.of([[1, 2]], key="B", shape=(3, None))
        Traceback (most recent call last):
            ...
        qigraph.errors.InvalidInputError: B: expected 3 rows, found 1 rows
        """
        if isinstance(value, RationalMatrix):
            out = value
        else:
            flat, rows, cols = _flatten(value, key)
            out = _from_flat(flat, rows, cols, key=key, floats=_check_floats(floats),
                             notes=notes, parsed=isinstance(value, ParsedFloats))
        r, c = out.shape
        if shape is not None:
            if shape[0] is not None and r != shape[0]:
                raise InvalidInputError(key, expected=f"{shape[0]} rows", found=f"{r} rows")
            if shape[1] is not None and c != shape[1]:
                raise InvalidInputError(key, expected=f"{shape[1]} columns",
                                        found=f"{c} columns")
        return out

    @classmethod
    def zeros(cls, rows: int, cols: int) -> RationalMatrix:
        """The zero matrix."""
        return cls(np.zeros((rows, cols), dtype=object) * 0)

    @classmethod
    def identity(cls, n: int) -> RationalMatrix:
        """The identity :math:`I_n`."""
        out = np.zeros((n, n), dtype=object) * 0
        for i in range(n):
            out[i, i] = 1
        return cls(out)

    @property
    def shape(self) -> tuple[int, int]:
        return self.numerators.shape

    def fractions(self) -> np.ndarray:
        """The read-only numpy object array of :class:`~fractions.Fraction` (made once)."""
        if self._fractions is None:
            d = self.denominator
            out = np.empty(self.shape, dtype=object)
            flat = out.reshape(-1)
            if d == 1:
                for i, x in enumerate(self.numerators.ravel().tolist()):
                    flat[i] = Fraction(x)
            else:
                for i, x in enumerate(self.numerators.ravel().tolist()):
                    flat[i] = Fraction(x, d)
            out.flags.writeable = False
            self._fractions = out
        return self._fractions

    def floats(self, *, key: str) -> np.ndarray:
        """The nearest float64 matrix.

        Raises
        ------
        InvalidInputError
            For an entry beyond the float range (it would become infinite), naming it.
        """
        d = self.denominator
        out = np.empty(self.shape, dtype=float)
        flat = out.reshape(-1)
        for i, x in enumerate(self.numerators.ravel().tolist()):
            try:
                flat[i] = x / d
            except OverflowError:
                r, c = divmod(i, max(self.shape[1], 1))
                raise InvalidInputError(f"{key}[{r}][{c}]", expected="a number within the "
                                        "float range (|x| < 1.8e308) for numeric arithmetic",
                                        found=show(Fraction(x, d))) from None
        return out

    def rows(self) -> list[list[int | str]]:
        """The matrix as rows of exact JSON values (:func:`format_rational`)."""
        if self.denominator == 1 and all(-_TEXT_LIMIT < x < _TEXT_LIMIT
                                         for x in self.numerators.ravel().tolist()):
            return self.numerators.tolist()
        return [[format_rational(x) for x in row] for row in self.fractions()]

    def __eq__(self, other) -> bool:
        if not isinstance(other, RationalMatrix):
            return NotImplemented
        return (self.shape == other.shape and self.denominator == other.denominator
                and np.array_equal(self.numerators, other.numerators))

    __hash__ = None

    def __repr__(self) -> str:
        return f"RationalMatrix(shape={self.shape}, denominator={show(self.denominator)})"


def as_rational_matrix(value, *, key: str, shape: tuple[int | None, int | None] | None = None
                       ) -> np.ndarray:
    """Convert a matrix to a read-only 2-D numpy object array of Fractions.

    Examples
    --------
    >>> as_rational_matrix([[1, "1/2"]], key="B")
    array([[Fraction(1, 1), Fraction(1, 2)]], dtype=object)
    """
    return RationalMatrix.of(value, key=key, shape=shape).fractions()


def _flatten(value, key: str) -> tuple[list, int, int]:
    """The entries of a matrix-like ``value`` in row order, with its shape."""
    if isinstance(value, np.ndarray):
        if value.ndim != 2:
            raise InvalidInputError(key, expected="a 2-D matrix", found=f"a {value.ndim}-D array")
        return value.ravel().tolist() if value.dtype != object else list(value.ravel()), \
            *value.shape
    if hasattr(value, "tolist") and hasattr(value, "shape") and not isinstance(value, list):
        value = value.tolist()  # sympy and flint matrices
    if not isinstance(value, list | tuple) or any(not isinstance(r, list | tuple) for r in value):
        raise InvalidInputError(key, expected="a matrix (a list of rows)",
                                found=type(value).__name__ if not isinstance(value, list | tuple)
                                else "a list that is not a list of rows")
    widths = {len(r) for r in value}
    if len(widths) > 1:
        raise InvalidInputError(key, expected="rows of equal length",
                                found=f"row lengths {sorted(widths)}")
    cols = widths.pop() if widths else 0
    flat = [x for row in value for x in row]
    return flat, len(value), cols


class ParsedFloats(list):
    """A matrix (a list of rows) read by a JSON or TOML parser whose ``str`` entries are
    the texts of float literals, already checked by the parser: :mod:`qigraph.io`'s
    reader of large files makes them for the plant's matrices, to spare one
    :class:`FloatText` object per entry (about 1.6 µs each).  A string of such a file's
    matrix is read exactly like a float literal of the same text, so nothing else
    changes."""

    __slots__ = ()


def _from_flat(flat: list, rows: int, cols: int, *, key: str, floats: str = "exact",
               notes: list | None = None, parsed: bool = False) -> RationalMatrix:
    kinds = set(map(type, flat))
    if kinds <= {int}:
        if flat and not (-_LIMIT < min(flat) and max(flat) < _LIMIT):
            i = next(i for i, x in enumerate(flat) if not -_LIMIT < x < _LIMIT)
            as_fraction(flat[i], key=_entry(key, i, cols))  # raises, naming the entry
        return RationalMatrix(np.array(flat, dtype=object).reshape(rows, cols))
    if kinds <= {int, FloatText} or (parsed and kinds <= {int, str}):
        fast = _decimals(flat)
        if fast is not None:
            numerators, denominator = fast
            return RationalMatrix(numerators.reshape(rows, cols), denominator)
    if parsed:  # the general path says what is wrong with a literal, as it was written
        flat = [FloatText(x) if type(x) is str else x for x in flat]
    values = [as_fraction(x, key=_entry(key, i, cols), floats=floats)
              for i, x in enumerate(flat)]
    if notes is not None and floats == "exact" and kinds & {float, np.float64, np.float32,
                                                            np.float16, np.longdouble}:
        notes.extend(note for i, x in enumerate(flat)
                     if (note := float_note(x, key=_entry(key, i, cols))) is not None)
    denominator = math.lcm(*(x.denominator for x in values)) if values else 1
    numerators = np.array([x.numerator * (denominator // x.denominator) for x in values],
                          dtype=object).reshape(rows, cols)
    return RationalMatrix(numerators, denominator)


def _entry(key: str, i: int, cols: int) -> str:
    r, c = divmod(i, max(cols, 1))
    return f"{key}[{r}][{c}]"


_DIGIT_CAP = 18
"""Decimal literals with at most this many mantissa digits take the vectorised path
(their mantissas fit in int64)."""


_DECIMALS_CHUNK = 1 << 16
""":func:`_decimals` parses this many literals at a time (their columns stay in cache)."""


def _horner(chunk: np.ndarray) -> tuple[np.ndarray, ...] | None:
    """The digits of a chunk of literals (rows of bytes, zero-padded): mantissa,
    exponent, their digit counts, the fraction digits and the exponent's sign; None if a
    byte is not of a decimal literal."""
    count, width = chunk.shape
    c = np.ascontiguousarray(chunk.T)  # one row a column
    digit = (c >= ord("0")) & (c <= ord("9"))
    is_e = (c == ord("e")) | (c == ord("E"))
    dot = c == ord(".")
    allowed = digit | is_e | dot | (c == ord("+")) | (c == ord("-")) | (c == 0)
    if not allowed.all():
        return None
    # Horner over the columns: m <- 10 m + digit for the digits before the exponent,
    # e likewise after it; the fraction digits are the mantissa digits after the dot.
    m = np.zeros(count, dtype=np.int64)
    e = np.zeros(count, dtype=np.int64)
    mantissa_digits = np.zeros(count, dtype=np.int64)
    exponent_digits = np.zeros(count, dtype=np.int64)
    fraction_digits = np.zeros(count, dtype=np.int64)
    seen_e = np.zeros(count, dtype=bool)
    seen_dot = np.zeros(count, dtype=bool)
    minus_e = np.zeros(count, dtype=bool)
    for j in range(width):
        d = c[j].astype(np.int64) - ord("0")
        in_mantissa = digit[j] & ~seen_e
        in_exponent = digit[j] & seen_e
        m = np.where(in_mantissa, m * 10 + d, m)
        e = np.where(in_exponent, e * 10 + d, e)
        mantissa_digits += in_mantissa
        exponent_digits += in_exponent
        fraction_digits += in_mantissa & seen_dot
        if j:
            minus_e |= is_e[j - 1] & (c[j] == ord("-"))
        seen_e |= is_e[j]
        seen_dot |= dot[j]
    return m, e, mantissa_digits, exponent_digits, fraction_digits, minus_e


def _decimals(flat: list) -> tuple[np.ndarray, int] | None:
    r"""The exact values of a list of ints and float literals, vectorised: numerators
    (object ints) over a common power of ten; None where a literal needs the general
    path (underscores, ``inf``/``nan``, long mantissas, huge exponents).

    A float literal of a JSON or TOML file has already been checked by its parser, so
    it is ``[-+]?d+(.d+)?([eE][-+]?d+)?``: its value is
    :math:`\pm m \cdot 10^{t}` with :math:`m` the digits and :math:`t` the exponent less
    the number of fraction digits.
    """
    try:
        raw = np.array(flat, dtype="S")  # ints as their decimal text
    except (UnicodeEncodeError, ValueError, OverflowError):
        return None
    width = raw.dtype.itemsize
    if width == 0 or width > 40:
        return None
    count = len(flat)
    bytes_ = raw.view(np.uint8).reshape(count, width)
    parts = []
    for lo in range(0, count, _DECIMALS_CHUNK):  # a chunk's columns stay in cache
        part = _horner(bytes_[lo:lo + _DECIMALS_CHUNK])
        if part is None:
            return None  # underscores, inf, nan: the general path says what is wrong
        parts.append(part)
    m, e, mantissa_digits, exponent_digits, fraction_digits, minus_e = (
        np.concatenate(column) for column in zip(*parts, strict=True))
    first = bytes_[:, 0]
    if mantissa_digits.max(initial=0) > _DIGIT_CAP or \
            exponent_digits.max(initial=0) > len(str(MAX_EXPONENT)):
        return None
    e = np.where(minus_e, -e, e)
    if np.abs(e).max(initial=0) > MAX_EXPONENT:
        return None
    t = e - fraction_digits
    sign = np.where(first == ord("-"), -1, 1)
    shift = int(max(0, -t.min(initial=0)))
    scale = t + shift  # numerator = m * 10^scale over 10^shift
    signed = sign * m
    low, high = int(scale.min(initial=0)), int(scale.max(initial=0))
    if high <= 18 and int(np.abs(signed).max(initial=0)) * 10 ** high < 2 ** 63:
        numerators = (signed * np.power(10, scale, dtype=np.int64)).astype(object)
    elif low == high:
        numerators = signed.astype(object) * 10 ** high
    else:
        distinct, where = np.unique(scale, return_inverse=True)
        factors = np.array([10 ** int(s) for s in distinct], dtype=object)
        numerators = signed.astype(object) * factors[where]
    return numerators, 10 ** shift
