r"""The independent verifier of ``qigraph-certificate/1`` certificates.

:func:`verify` shares nothing with the checker but the file reader: the embedded problem
is read by :func:`qigraph.loads` (and a certificate file within
:data:`qigraph.limits.MAX_INPUT_BYTES` by :func:`qigraph.limits.read_text`), and of the
objects it returns only the exact matrices :math:`A, B, C` (numpy object arrays of
Fraction) and the stacked :math:`\mathbf S` (a numpy boolean array, of which only its
bytes are read) are used.  Everything else is written out here in plain Python, with no
numpy, no python-flint and nothing of qigraph.binary, qigraph.qi or the plant's methods:

* the Markov parameters :math:`C A^g B` as integer matrices
  :math:`C_{int} A_{int}^g B_{int}` (each of :math:`A, B, C` times the lcm of its
  denominators, so :math:`C A^g B = C_{int} A_{int}^g B_{int} / (c\,a^g b)` with the same
  zeros), propagated one step at a time, :math:`X \leftarrow A_{int} X`, over the
  nonzero entries of each row of :math:`A_{int}` and :math:`C_{int}` only; for a
  time-varying plant (lists of matrices, one per time) the blocks
  :math:`C_h A_{h-1} \cdots A_{l+1} B_l` the same way, one column :math:`l` at a time, each
  time's matrix over its own lcm (:class:`_TimeVaryingMarkov`), and the rows of
  :math:`\mathrm{Struct}(\mathbf{CB})` as ORs of the blocks :math:`\Delta_{h,l}` shifted
  into place;
* the QI test of Definition 2, :math:`\mathrm{Struct}(\mathbf S\,\mathbf{CB}\,\mathbf S)
  \le \mathbf S`, as two boolean products of Python integer bit masks (see
  :func:`_bool_product`): :math:`\mathbf T = \mathrm{Struct}(\mathbf{CB})\,\mathbf S`, whose
  left rows are built by the block Toeplitz recurrence
  :math:`\mathbf{CB}_{h+1,c} = (\mathbf{CB}_{h,c} \ll m) \mid \Delta_h[c]` (block
  :math:`(h, l)` of :math:`\mathbf{CB}` is :math:`C A^{h-l-1} B`), and then
  :math:`\mathbf S\,\mathbf T`; each product reads a left row a byte at a time (a byte
  selects among eight right rows): a run of full bytes costs two look-ups in a sparse
  table of ORs of consecutive blocks of eight rows, every other nonzero byte one look-up
  in a table of the 256 ORs of its eight rows (the method of the Four Russians), a zero
  byte nothing, with C-level iterators; no dense matrix, no Fraction;
* for a not-QI claim, sparse exact products with :class:`~fractions.Fraction` for
  :math:`\mathbf L\,\mathbf{CB}\,\mathbf L'`, the Youla map
  :math:`Q(\mathbf L) = \mathbf L(I - \mathbf{CB}\,\mathbf L)^{-1}` and its inverse
  :math:`\mathbf Q(I + \mathbf{CB}\,\mathbf Q)^{-1}` as finite Neumann series
  (:math:`\mathbf{CB}\,\mathbf L` is strictly block lower triangular, hence nilpotent, for
  causal :math:`\mathbf L`);
* exact conversions between decimal text and integers of any length (:func:`_parse_digits`,
  :func:`_digits`), by divide and conquer over chunks of at most :data:`_CHUNK` digits, so
  that values beyond Python's limit on integer string conversion
  (``sys.get_int_max_str_digits()``, 4300 by default, never changed here) are read and
  written exactly, and every message abbreviates long values (:func:`_show_number`:
  ``12345678901234567890... (4801 digits)``).

Values in the witness and non-convexity (``value`` and the entries of the sparse
matrices) are integers (JSON literals of any length) or strings ``"p/q"``,
``"-12"``, ``"2.5e-3"`` of any length; the embedded problem is read as the problem reader
reads a problem file (from a file, its JSON text is handed to :func:`qigraph.loads`
exactly as written), so its number policy is the reader's.

A certificate that cannot be read (not JSON, a key repeated in an object, a missing key,
a wrong ``format``, a ``[control]`` section in the problem, an entry that is not
``[row, col, value]`` with an index in range and an int or ``"p/q"`` value, a number
whose decimal exponent exceeds :data:`MAX_EXPONENT`) raises
:class:`~qigraph.errors.InvalidInputError`; one that can be read but proves nothing gets
``valid = False`` and the first failed check in ``reason``.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from fractions import Fraction
from functools import reduce
from itertools import compress, repeat
from operator import add, mul, or_
from pathlib import Path

from .errors import InvalidInputError
from .io import loads
from .limits import read_text

__all__ = ["VerifyResult", "verify", "MAX_EXPONENT"]

FORMAT = "qigraph-certificate/1"
"""The certificate format this verifier reads (kept apart from the writer on purpose)."""

MAX_EXPONENT = 4300
"""The largest decimal exponent, in size, of a value written like ``"1e-5"`` in the
witness or the non-convexity evidence: ``"1e100000000"`` is short to write but a hundred
million digits to compute with.  (The embedded problem follows the problem reader's own
bound, :data:`qigraph.rational.MAX_EXPONENT`.)"""

_EXPONENT = f"an exact number with a decimal exponent of at most {MAX_EXPONENT} in size"

_CHUNK = 512
"""Digits converted by one ``int()`` or ``str()`` call: below 640, the smallest limit
that ``sys.set_int_max_str_digits`` accepts, so conversions work whatever it is set to."""

_SHORT = 10 ** 30
"""Integers of at most 30 digits are shown whole in messages."""

Sparse = dict[int, dict[int, Fraction]]
"""A sparse exact matrix: row -> column -> nonzero value."""


@dataclass(frozen=True)
class VerifyResult:
    """The outcome of :func:`verify`.

    Attributes
    ----------
    valid : bool
        Whether every check passed: the certificate proves its claim.
    reason : str
        The first failed check, said plainly; or a summary of what was proved.
    checks : tuple of str
        The checks done, in order, each as a sentence; when ``valid`` is false the last
        one is the check that failed.
    """

    valid: bool
    reason: str
    checks: tuple[str, ...]


class _Failed(Exception):
    """A check failed: the certificate is readable but does not prove its claim."""


def verify(certificate: dict | str | Path) -> VerifyResult:
    r"""Re-check a certificate from its embedded problem, in exact arithmetic.

    Not QI: the claimed violation :math:`(k,h,g,j,a,c,d,b)` holds (recomputed
    :math:`(C A^g B)(c,d) \ne 0`); :math:`\mathbf L, \mathbf L' \in \mathrm{Sparse}(\mathbf S)`;
    :math:`\mathbf L\,\mathbf{CB}\,\mathbf L'` is nonzero at ``entry``, where
    :math:`\mathbf S` is 0; :math:`\mathbf L_1, \mathbf L_2 \in \mathrm{Sparse}(\mathbf S)`
    and :math:`\tfrac12(Q(\mathbf L_1) + Q(\mathbf L_2))` maps back to a matrix nonzero at
    the nonconvexity ``entry``, where :math:`\mathbf S` is 0.  QI: the recorded Markov
    patterns equal :math:`\mathrm{Struct}(C A^g B)`, the number of Theorem 1's
    inequalities is right, and :math:`\mathrm{Struct}(\mathbf S\,\mathbf{CB}\,\mathbf S)
    \le \mathbf S` (Definition 2 on single-entry matrices).

    Parameters
    ----------
    certificate : dict or path
        The certificate tree, or a JSON file holding it.  A tree is read as the JSON
        text it stands for: a float ``0.1`` in its problem means 1/10, as in a file, and
        a float witness value is refused.

    Returns
    -------
    VerifyResult

    Raises
    ------
    InvalidInputError
        The certificate cannot be read; the message names the file and the key.

    Examples
    --------
    >>> import qigraph as qg
    >>> problem = qg.load("examples/not-qi-forgetting.toml")
    >>> cert = qg.certify(problem.plant, problem.structure)
    >>> result = verify(cert)
    >>> result.valid, result.checks[0]
    (True, 'the violation (k, h, g, j) = (2, 2, 0, 0) is within the ranges of Theorem 1')
    >>> cert["witness"]["value"] = 2          # a wrong value
    >>> verify(cert).reason
    "L CB L' at (4, 2) is 1, not the claimed 2"
    >>> cert["witness"]["value"] = 10 ** 5000  # beyond Python's digit limit: read exactly
    >>> verify(cert).reason
    "L CB L' at (4, 2) is 1, not the claimed 10000000000000000000... (5001 digits)"
    """
    source = None
    if isinstance(certificate, str | Path):
        source = str(certificate)
        try:
            tree = _read(Path(certificate))
        except InvalidInputError as exc:
            raise exc.within(source=source) from None
    else:
        tree = certificate
    try:
        cert = _Certificate(tree)
    except InvalidInputError as exc:
        if source is not None and exc.key.startswith("problem.file"):
            try:  # the problem's JSON text is malformed: say where in the whole file
                _parse(read_text(Path(certificate)))
            except InvalidInputError as whole:
                raise whole.within(source=source) from None
        raise exc.within(source=source) from None
    del tree  # from a file, it holds the problem's text
    checks: list[str] = []
    try:
        summary = cert.run(checks)
    except _Failed as failed:
        checks.append(str(failed))
        return VerifyResult(valid=False, reason=str(failed), checks=tuple(checks))
    return VerifyResult(valid=True, reason=summary, checks=tuple(checks))


# -- numbers of any length -----------------------------------------------------------------

_POWERS: dict[int, int] = {}


def _pow10(k: int) -> int:
    """``10**k``, remembered for the chunk sizes of the divide and conquer."""
    if k not in _POWERS:
        _POWERS[k] = 10 ** k
    return _POWERS[k]


def _parse_digits(text: str) -> int:
    """The integer written by the decimal digits ``text`` (no sign), of any length.

    Examples
    --------
    >>> _parse_digits("0042")
    42
    >>> _parse_digits("1" + "0" * 5000) == 10 ** 5000
    True
    """
    if len(text) <= _CHUNK:
        return int(text)
    k = _CHUNK
    while 2 * k < len(text):
        k *= 2
    return _parse_digits(text[:-k]) * _pow10(k) + _parse_digits(text[-k:])


def _digits(n: int) -> str:
    """The decimal digits of ``n >= 0``, of any length.

    Examples
    --------
    >>> _digits(42), _digits(10 ** 5000) == "1" + "0" * 5000
    ('42', True)
    """
    if n < _pow10(_CHUNK):
        return str(n)
    k = _CHUNK
    while n >= _pow10(2 * k):
        k *= 2
    high, low = divmod(n, _pow10(k))  # 1 <= high < 10**k
    return _digits(high) + _digits(low).rjust(k, "0")


def _int_text(n: int) -> str:
    """``str(n)`` for an integer of any length."""
    return "-" + _digits(-n) if n < 0 else _digits(n)


def _abbreviated(n: int) -> str:
    """``n`` in full when short, else its first 20 digits and its number of digits."""
    sign, n = ("-", -n) if n < 0 else ("", n)
    if n < _SHORT:
        return sign + str(n)
    # floor(n / 10**e), of 22 or 23 digits: for a long n from the leading 128 bits of P
    # (at most the quotient, and within 2 of it), then corrected exactly
    e = int((n.bit_length() - 1) * 0.3010299956639812) - 21
    P = 10 ** e
    s = P.bit_length() - 128
    if s <= 0:
        lead = n // P
    else:
        lead = (n >> s) // ((P >> s) + 1)
        while (lead + 1) * P <= n:
            lead += 1
    digits = str(lead)
    return f"{sign}{digits[:20]}... ({e + len(digits)} digits)"


def _show_number(x: int | Fraction) -> str:
    """An exact value for a message, long integers abbreviated.

    Examples
    --------
    >>> _show_number(Fraction(-3, 4)), _show_number(10 ** 4800)
    ('-3/4', '10000000000000000000... (4801 digits)')
    >>> _show_number(Fraction(1, 3 ** 100))
    '1/51537752073201133103... (48 digits)'
    """
    if isinstance(x, Fraction):
        if x.denominator == 1:
            return _abbreviated(x.numerator)
        return f"{_abbreviated(x.numerator)}/{_abbreviated(x.denominator)}"
    return _abbreviated(x)


def _differing(x: Fraction, y: Fraction) -> str:
    """``x`` and ``y`` for a message saying they differ, with their difference when the
    abbreviations of two long values look alike."""
    shown, other = _show_number(x), _show_number(y)
    if shown == other:
        return f"{shown}, not the claimed {other} (they differ by {_show_number(x - y)})"
    return f"{shown}, not the claimed {other}"


_NUMBER = re.compile(r"""
    (?P<sign>[-+]?)
    (?=\d|\.\d)
    (?P<num>\d*|\d+(?:_\d+)*)
    (?:
        /(?P<den>\d+(?:_\d+)*)
    |
        (?:\.(?P<dec>\d*|\d+(?:_\d+)*))?
        (?:[eE](?P<exp>[-+]?\d+(?:_\d+)*))?
    )
""", re.VERBOSE)
"""What :class:`~fractions.Fraction` reads from a string: ``"-3/4"``, ``"2.5e-3"``."""


def _exact(text: str, key: str) -> Fraction:
    """The exact value written by ``text`` (as :class:`~fractions.Fraction` reads it,
    but of any length), or an error at ``key``."""
    match = _NUMBER.fullmatch(text.strip())
    if match is None:
        raise InvalidInputError(key, expected='an integer or an exact rational string "p/q"',
                                found=_show(text))
    sign, num, den, dec, exp = match.group("sign", "num", "den", "dec", "exp")
    if exp is not None:
        digits = exp.lstrip("+-").replace("_", "").lstrip("0")
        if len(digits) > len(str(MAX_EXPONENT)) or int(digits or 0) > MAX_EXPONENT:
            raise InvalidInputError(key, expected=_EXPONENT, found=_show(text))
    numerator = _parse_digits((num + (dec or "")).replace("_", "") or "0")
    if sign == "-":
        numerator = -numerator
    if den is not None:
        denominator = _parse_digits(den.replace("_", ""))
        if not denominator:
            raise InvalidInputError(key, expected='an integer or an exact rational string '
                                    '"p/q"', found=_show(text))
        return Fraction(numerator, denominator)
    shift = (int(exp.replace("_", "")) if exp is not None else 0) - len((dec or "").replace(
        "_", ""))
    if shift >= 0:
        return Fraction(numerator * 10 ** shift)
    return Fraction(numerator, 10 ** -shift)


# -- reading -------------------------------------------------------------------------------

class _FloatText(str):
    """A JSON number with a fraction or exponent, kept as its text."""


@dataclass(frozen=True)
class _ProblemText:
    """The embedded problem's JSON text, exactly as in the certificate file, and the keys
    of its top-level object."""

    text: str
    keys: tuple[str, ...]


def _json_int(text: str) -> int:
    """A JSON integer literal of any length (``json``'s ``parse_int`` hook)."""
    if len(text) <= _CHUNK:
        return int(text)
    return -_parse_digits(text[1:]) if text.startswith("-") else _parse_digits(text)


def _bad_constant(name: str):
    raise InvalidInputError("file", expected="finite numbers", found=name)


def _unique_keys(pairs: list[tuple[str, object]]) -> dict:
    """A JSON object, refusing a repeated key (json keeps the last one silently, so a
    reader of the file and the verifier could see different values)."""
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise InvalidInputError(key, expected="each key once in an object",
                                    found=f"{key!r} twice")
        out[key] = value
    return out


_DECODER = json.JSONDecoder(parse_float=_FloatText, parse_constant=_bad_constant,
                            object_pairs_hook=_unique_keys)
_LONG_DECODER = json.JSONDecoder(parse_float=_FloatText, parse_int=_json_int,
                                 parse_constant=_bad_constant, object_pairs_hook=_unique_keys)
_SPACE = re.compile(r"[ \t\n\r]*")
_TOKEN = re.compile(r'[^"{}]*+(?:("[^"\\]*+(?:\\.[^"\\]*+)*+")|([{}]))', re.DOTALL)
"""Everything up to the next JSON string or brace, matched where the last one ended (never
searched for: a search would try again after every character of an unterminated string,
in quadratic time)."""


def _read(path: Path) -> dict:
    """The certificate file's tree, its problem as text when the file is a JSON object."""
    text = read_text(path)  # the file reader, shared with the checker
    tree = _split(text)
    return _parse(text) if tree is None else tree


def _parse(text: str) -> dict:
    """The whole certificate text, parsed as one JSON value; errors name the file."""
    try:
        return _LONG_DECODER.decode(text)
    except json.JSONDecodeError as exc:
        raise InvalidInputError("file", expected="a JSON certificate",
                                found=f"{exc.msg} at line {exc.lineno} column {exc.colno}"
                                ) from None
    except RecursionError:
        raise InvalidInputError("file", expected="a JSON certificate",
                                found="arrays or objects nested too deeply") from None


def _split(text: str) -> dict | None:
    """The certificate's top-level object with its ``problem`` kept as text
    (:class:`_ProblemText`), so that only the problem reader parses it; None when the
    text is anything but a well-formed JSON object (then :func:`_parse` says what)."""
    try:
        pos = _SPACE.match(text).end()
        if text[pos:pos + 1] != "{":
            return None
        pos = _SPACE.match(text, pos + 1).end()
        pairs = []
        while text[pos:pos + 1] == '"':
            key, pos = _DECODER.scan_once(text, pos)
            pos = _SPACE.match(text, pos).end()
            if text[pos:pos + 1] != ":":
                return None
            pos = _SPACE.match(text, pos + 1).end()
            if key == "problem" and text[pos:pos + 1] == "{":
                value, pos = _object_text(text, pos)
            else:
                value, pos = _scan(text, pos)
            pairs.append((key, value))
            pos = _SPACE.match(text, pos).end()
            if text[pos:pos + 1] == "}":
                if _SPACE.match(text, pos + 1).end() != len(text):
                    return None
                return _unique_keys(pairs)
            if text[pos:pos + 1] != ",":
                return None
            pos = _SPACE.match(text, pos + 1).end()
        return None
    except Exception:  # noqa: BLE001 - anything wrong: the whole parse reports it
        return None


def _scan(text: str, pos: int):
    """The JSON value at ``pos`` and where it ends; integer literals of any length."""
    try:
        return _DECODER.scan_once(text, pos)
    except ValueError as exc:
        if type(exc) is not ValueError:  # a JSONDecodeError or an InvalidInputError
            raise
        return _LONG_DECODER.scan_once(text, pos)  # an integer beyond the digit limit


def _object_text(text: str, start: int) -> tuple[_ProblemText, int]:
    """The JSON object starting at ``start``, as text, and where it ends."""
    depth, keys, pos = 0, [], start
    while token := _TOKEN.match(text, pos):
        pos = token.end()
        string, brace = token.group(1, 2)
        if brace == "{":
            depth += 1
        elif brace == "}":
            depth -= 1
            if not depth:
                return _ProblemText(text[start:token.end()], tuple(keys)), token.end()
        elif depth == 1:
            after = _SPACE.match(text, token.end()).end()
            if text[after:after + 1] == ":":
                keys.append(json.loads(string))
    raise ValueError("an object without its end")


def _show(x) -> str:
    try:
        text = repr(str(x)) if isinstance(x, _FloatText) else repr(x)
    except ValueError:  # an integer beyond Python's digit limit, inside
        text = _safe_repr(x)
    return text if len(text) <= 80 else text[:60] + f"... ({len(text)} characters)"


def _safe_repr(x) -> str:
    if isinstance(x, int) and not isinstance(x, bool):
        return _show_number(x)
    if isinstance(x, list | tuple):
        return "[" + ", ".join(_safe_repr(v) for v in x[:10]) + (", ...]" if len(x) > 10
                                                                 else "]")
    if isinstance(x, dict):
        items = list(x.items())
        return "{" + ", ".join(f"{k!r}: {_safe_repr(v)}" for k, v in items[:10]) + (
            ", ...}" if len(items) > 10 else "}")
    return repr(x)


def _table(tree, key: str, *, required: tuple[str, ...], optional: tuple[str, ...] = ()
           ) -> dict:
    if not isinstance(tree, dict):
        raise InvalidInputError(key or "certificate", expected="a JSON object",
                                found=type(tree).__name__)
    prefix = f"{key}." if key else ""
    for name in required:
        if name not in tree:
            raise InvalidInputError(prefix + name, expected="a value", found="nothing (missing)")
    for name in tree:
        if name not in required and name not in optional:
            raise InvalidInputError(prefix + str(name),
                                    expected="one of the keys " + ", ".join(required + optional),
                                    found=f"unknown key {name!r}")
    return tree


def _integer(x, key: str, *, below: int | None = None) -> int:
    if isinstance(x, bool) or not isinstance(x, int):
        raise InvalidInputError(key, expected="an integer", found=_show(x))
    if x < 0 or (below is not None and x >= below):
        bound = f"0..{below - 1}" if below is not None else ">= 0"
        raise InvalidInputError(key, expected=f"an index in {bound}", found=_show_number(x))
    return x


def _value(x, key: str) -> Fraction:
    """An exact value: an int, or a string such as ``"-3/4"`` (not a JSON float)."""
    if isinstance(x, int) and not isinstance(x, bool):
        return Fraction(x)
    if isinstance(x, str) and not isinstance(x, _FloatText):
        return _exact(x, key)
    raise InvalidInputError(key, expected='an integer or an exact rational string "p/q"',
                            found=_show(x))


_NOT_JSON = 'a JSON tree (numbers, strings, lists, objects)'


def _problem_text(tree: dict) -> str:
    """The problem tree as the JSON text it stands for (a Fraction as ``"p/q"``)."""
    def default(x):
        if isinstance(x, Fraction):
            return f"{x.numerator}/{x.denominator}"
        raise InvalidInputError("problem", expected=_NOT_JSON, found=f"a {type(x).__name__}")
    try:
        return json.dumps(tree, default=default, ensure_ascii=False)
    except InvalidInputError:
        raise
    except ValueError:  # an integer beyond Python's digit limit (or a circular tree)
        try:
            return _json_text(tree)
        except RecursionError:
            raise InvalidInputError("problem", expected=_NOT_JSON,
                                    found="a tree nested too deeply or circular") from None


def _json_text(x) -> str:
    """JSON text of a tree holding integers of any length, written as integer literals."""
    if isinstance(x, dict):
        return "{" + ", ".join(f"{json.dumps(k if isinstance(k, str) else _json_text(k))}: "
                               f"{_json_text(v)}" for k, v in x.items()) + "}"
    if isinstance(x, list | tuple):
        return "[" + ", ".join(map(_json_text, x)) + "]"
    if isinstance(x, int) and not isinstance(x, bool):
        return _int_text(x)
    if isinstance(x, Fraction):
        return json.dumps(f"{_int_text(x.numerator)}/{_int_text(x.denominator)}")
    if x is None or isinstance(x, str | bool | float):
        return json.dumps(x, ensure_ascii=False)
    raise InvalidInputError("problem", expected=_NOT_JSON, found=f"a {type(x).__name__}")


_BITS = bytes.maketrans(b"\x00\x01", b"01")
_ROWS_AT_ONCE = 1024


def _row_masks(stacked) -> list[int]:
    """The rows of a 0/1 matrix as bit masks (bit ``s`` of row ``r`` is entry (r, s)), from
    its bytes: one byte per entry, row after row."""
    rows, cols = stacked.shape
    out = []
    for r0 in range(0, rows, _ROWS_AT_ONCE):
        raw = stacked[r0:r0 + _ROWS_AT_ONCE].astype(bool, copy=False).tobytes()
        out += [int(raw[r * cols:(r + 1) * cols].translate(_BITS)[::-1] or b"0", 2)
                for r in range(min(_ROWS_AT_ONCE, rows - r0))]
    return out


def _mask(values) -> int:
    """The bit mask of the nonzero entries of a sequence (bit ``d`` for entry ``d``)."""
    return int(bytes(map(bool, values)).translate(_BITS)[::-1] or b"0", 2)


def _lowest(mask: int) -> int:
    return (mask & -mask).bit_length() - 1


class _Markov:
    r"""The Markov parameters :math:`C A^g B`, exactly, one :math:`g` after another."""

    def __init__(self, A: list[list], B: list[list], C: list[list], *, m: int, keep: bool):
        (self.A, self.a), (self.B, self.b), (self.C, self.c) = (
            _integer_matrix(M) for M in (A, B, C))
        self.m, self.keep = m, keep
        self._sparse_A, self._sparse_C = _sparse_rows(self.A), _sparse_rows(self.C)
        self.patterns: list[list[int]] = []  # Delta_g, as one m-bit mask per output c
        self.values: list[list[list[int]]] = []  # C_int A_int^g B_int, if keep
        self._next = self.B  # A_int^g B_int for the next g

    def extend(self, count: int) -> None:
        """Compute :math:`\\Delta_g` (and, with ``keep``, the values) for ``g < count``."""
        while len(self.patterns) < count:
            M = _combine(self._sparse_C, self._next, self.m)
            self.patterns.append([_mask(row) for row in M])
            if self.keep:
                self.values.append(M)
            self._next = _combine(self._sparse_A, self._next, self.m)

    def value(self, g: int, c: int, d: int) -> Fraction:
        r""":math:`(C A^g B)(c, d)`, exactly."""
        if g < len(self.values):
            x = self.values[g][c][d]
        else:  # not kept: computed again
            X = self.B
            for _ in range(g):
                X = _combine(self._sparse_A, X, self.m)
            x = _combine(self._sparse_C[c:c + 1], X, self.m)[0][d]
        return Fraction(x, self.c * self.a ** g * self.b)


class _TimeVaryingMarkov:
    r"""The blocks :math:`C_h A_{h-1} \cdots A_{l+1} B_l` of a time-varying plant, exactly:
    column :math:`l` at a time, :math:`X \leftarrow A_{t,int} X` from :math:`B_{l,int}`, each
    matrix an integer matrix over the lcm of its denominators (kept apart, per time)."""

    def __init__(self, A: list, B: list, C: list, *, m: int):
        self.N, self.m = len(A), m
        self.A = [(_sparse_rows(M), s) for M, s in map(_integer_matrix, A)]
        self.B = [_integer_matrix(M) for M in B]
        self.C = [(_sparse_rows(M), s) for M, s in map(_integer_matrix, C)]
        self._columns: dict[int, list] = {}  # l -> [(C_int ... B_int, scale) for h > l]
        self._masks: dict[tuple[int, int], list[int]] = {}

    def _column(self, l: int) -> list:  # noqa: E741
        if l not in self._columns:
            X, scale = self.B[l]
            out = []
            for h in range(l + 1, self.N):
                rows, c = self.C[h]
                out.append((_combine(rows, X, self.m), scale * c))
                if h + 1 < self.N:
                    rows, a = self.A[h]
                    X, scale = _combine(rows, X, self.m), scale * a
            self._columns[l] = out
        return self._columns[l]

    def row(self, h: int, l: int, c: int) -> list[Fraction]:  # noqa: E741
        """Row ``c`` of block :math:`(h, l)`, :math:`l < h`, exactly (zero for h = N)."""
        if h >= self.N:
            return [Fraction(0)] * self.m
        M, scale = self._column(l)[h - l - 1]
        return [Fraction(x, scale) for x in M[c]]

    def masks(self, h: int, l: int) -> list[int]:  # noqa: E741
        r""":math:`\Delta_{h,l}` as one m-bit mask per output."""
        if (h, l) not in self._masks:
            if h >= self.N:
                return [0] * len(self.C[0][0])
            self._masks[h, l] = [_mask(row) for row in self._column(l)[h - l - 1][0]]
        return self._masks[h, l]


def _block_name(h: int, l: int) -> str:  # noqa: E741
    """``C_h A_{h-1} ... A_{l+1} B_l`` written out for short products."""
    middle = [f"A_{t}" for t in range(h - 1, l, -1)]
    if len(middle) > 2:
        middle = [middle[0], "...", middle[-1]]
    return " ".join([f"C_{h}", *middle, f"B_{l}"])


def _integer_matrix(rows: list[list]) -> tuple[list[list[int]], int]:
    """``rows`` times the lcm of their denominators, as ints, and that lcm."""
    rows = [[Fraction(x) for x in row] for row in rows]
    scale = math.lcm(*(x.denominator for row in rows for x in row))
    return [[x.numerator * (scale // x.denominator) for x in row] for row in rows], scale


def _sparse_rows(M: list[list[int]]) -> list[list[tuple[int, int]]]:
    return [[(k, x) for k, x in enumerate(row) if x] for row in M]


def _combine(P: list[list[tuple[int, int]]], X: list[list[int]], width: int
             ) -> list[list[int]]:
    """The integer product :math:`P X`, ``P`` given by the nonzero entries of its rows:
    each row of the product a combination of rows of ``X`` (a row times 1 is shared)."""
    out = []
    for terms in P:
        if not terms:
            out.append([0] * width)
            continue
        (k, x), *rest = terms
        row = X[k] if x == 1 else [x * y for y in X[k]]
        for k, x in rest:
            row = list(map(add, row, X[k] if x == 1 else map(mul, X[k], repeat(x))))
        out.append(row)
    return out


_GROUP = 64
"""Byte positions whose tables :func:`_bool_product` holds at once (64 x 256 ORs)."""

_RUN = 4
_FULL = re.compile(rb"\xff{%d,}" % _RUN)
"""A run of at least :data:`_RUN` full bytes (shorter ones are cheaper looked up)."""


def _bool_product(left: list[int], right: list[int]) -> list[int]:
    """The boolean product of two 0/1 matrices given by their rows as bit masks: row ``i``
    of the result is the OR of the rows ``right[l]`` for the bits ``l`` of ``left[i]``.

    Every bit of ``left`` must index a row of ``right``.  A left row is read a byte at a
    time (byte position ``q`` selects among the right rows ``8q .. 8q+7``):

    * a run of :data:`_RUN` or more full bytes (0xff), from position ``a`` to ``b``, costs
      two look-ups and two ORs in a sparse table of the ORs of ``2**j`` consecutive 8-row
      blocks (built with one OR per entry), so that dense rows cost their number of runs;
    * every other nonzero byte costs one look-up and one OR, in a table of the 256 ORs of
      the rows ``8q .. 8q+7`` (each entry one OR from a smaller one): the method of the
      Four Russians; the tables of :data:`_GROUP` positions are held at once;
    * zero bytes cost nothing.

    Examples
    --------
    >>> _bool_product([0b011, 0b100, 0], [0b0001, 0b0010, 0b1000])
    [3, 8, 0]
    """
    right = right + [0] * (-len(right) % 8)
    positions = len(right) // 8
    out = [0] * len(left)
    lefts = []
    sparse: list[list[int]] = []  # sparse[j][q]: OR of the rows 8q .. 8(q + 2**j) - 1
    for i, x in enumerate(left):
        if not x:
            continue
        b = x.to_bytes((x.bit_length() + 7) // 8, "little")
        if b"\xff" * _RUN in b:
            if not sparse:
                sparse.append([reduce(or_, right[8 * q:8 * q + 8]) for q in range(positions)])
                while 2 ** len(sparse) <= positions:
                    row, half = sparse[-1], 2 ** (len(sparse) - 1)
                    sparse.append(list(map(or_, row[:len(row) - half], row[half:])))
            acc, rest = 0, bytearray(b)
            for run in _FULL.finditer(b):
                a, e = run.span()
                j = (e - a).bit_length() - 1
                acc |= sparse[j][a] | sparse[j][e - 2 ** j]
                rest[a:e] = bytes(e - a)
            out[i] = acc
            b = bytes(rest).rstrip(b"\x00")
        if b:
            lefts.append((i, b))
    for g0 in range(0, positions, _GROUP):
        lefts = [(i, b) for i, b in lefts if len(b) > g0]
        if not lefts:
            break
        g1 = min(g0 + _GROUP, positions)
        flat: list[int] = []
        for q in range(g0, g1):
            table = [0]
            for x in right[8 * q:8 * q + 8]:
                table += [y | x for y in table]
            flat += table
        look = flat.__getitem__
        offsets = range(0, 256 * (g1 - g0), 256)
        for i, b in lefts:
            part = b[g0:g1]
            out[i] = reduce(or_, map(look, map(add, compress(offsets, part),
                                               filter(None, part))), out[i])
    return out


class _Certificate:
    """A read certificate: the problem's A, B, C, S and the claimed evidence."""

    def __init__(self, tree):
        if isinstance(tree, dict) and "format" in tree and tree["format"] != FORMAT:
            raise InvalidInputError("format", expected=repr(FORMAT), found=_show(tree["format"]))
        top = _table(tree, "", required=("format", "problem", "qi", "arithmetic"),
                     optional=("method", "violation", "witness", "nonconvexity",
                               "markov_patterns", "inequalities"))
        if top["format"] != FORMAT:
            raise InvalidInputError("format", expected=repr(FORMAT), found=_show(top["format"]))
        if not isinstance(top["qi"], bool):
            raise InvalidInputError("qi", expected="true or false", found=_show(top["qi"]))
        if top["arithmetic"] != "exact":
            raise InvalidInputError("arithmetic", expected="'exact'",
                                    found=_show(top["arithmetic"]))
        raw = top["problem"]
        if not isinstance(raw, dict | _ProblemText):
            raise InvalidInputError("problem", expected="a JSON object (a problem tree)",
                                    found=type(raw).__name__)
        if "control" in (raw.keys if isinstance(raw, _ProblemText) else raw):
            raise InvalidInputError("problem.control", expected="no [control] section (a "
                                    "certificate is about the plant and the structure only)",
                                    found="a [control] section")
        if top.get("method") is not None and not isinstance(top["method"], str):
            raise InvalidInputError("method", expected="the checker's method name, a string",
                                    found=_show(top["method"]))
        text = raw.text if isinstance(raw, _ProblemText) else _problem_text(raw)
        try:
            problem = loads(text, format="json")
        except InvalidInputError as exc:
            raise exc.within(prefix="problem") from None
        plant, structure = problem.plant, problem.structure
        self.N, self.m, self.p = structure.horizon, plant.m, plant.p
        self.qi = top["qi"]  # the QI test needs the patterns only, not the values
        A, B, C = plant.A, plant.B, plant.C
        self.varying = any(isinstance(M, tuple) for M in (A, B, C))  # lists, one per time
        if self.varying:
            A, B, C = ([X.tolist() for X in M] if isinstance(M, tuple) else [M.tolist()] * self.N
                       for M in (A, B, C))
            self.markov = _TimeVaryingMarkov(A, B, C, m=self.m)
        else:
            self.markov = _Markov(A.tolist(), B.tolist(), C.tolist(), m=self.m,
                                  keep=not self.qi)
        self.rows, self.cols = self.m * (self.N + 1), self.p * (self.N + 1)
        self._stacked = structure.stacked()
        if tuple(self._stacked.shape) != (self.rows, self.cols):
            raise InvalidInputError("problem.structure", expected=f"a stacked S of shape "
                                    f"({self.rows}, {self.cols})",
                                    found=f"shape {tuple(self._stacked.shape)}")
        self._masks: dict[int, int] = {}
        self._cb_rows: dict[int, dict[int, Fraction]] = {}
        if self.qi:
            self._read_qi(top)
        else:
            self._read_not_qi(top)

    # reading the evidence
    def _read_qi(self, top: dict) -> None:
        for name in ("violation", "witness", "nonconvexity"):
            if name in top:
                raise InvalidInputError(name, expected="no such key in a QI certificate",
                                        found="a value")
        for name in ("markov_patterns", "inequalities"):
            if name not in top:
                raise InvalidInputError(name, expected="a value (QI certificate)",
                                        found="nothing (missing)")
        patterns = top["markov_patterns"]
        if not isinstance(patterns, list):
            raise InvalidInputError("markov_patterns", expected="an array of 0/1 matrices",
                                    found=type(patterns).__name__)
        if self.varying:  # row h - 1 holds Delta_{h,0} .. Delta_{h,h-1}
            self.patterns = []
            for t, row in enumerate(patterns):
                if not isinstance(row, list) or len(row) != t + 1:
                    raise InvalidInputError(
                        f"markov_patterns[{t}]", expected=f"a list of {t + 1} 0/1 matrices "
                        f"(Delta_{{{t + 1},l}} for l = 0..{t}, a time-varying plant)",
                        found=_show(row))
                self.patterns.append([self._pattern(M, f"markov_patterns[{t}][{l}]")
                                      for l, M in enumerate(row)])  # noqa: E741
        else:
            self.patterns = [self._pattern(M, f"markov_patterns[{g}]")
                             for g, M in enumerate(patterns)]
        inequalities = top["inequalities"]
        if isinstance(inequalities, bool) or not isinstance(inequalities, int):
            raise InvalidInputError("inequalities", expected="an integer",
                                    found=_show(inequalities))
        self.inequalities = inequalities

    def _pattern(self, M, key: str) -> list[int]:
        """A recorded 0/1 pattern, ``(p, m)``, as one m-bit mask per output."""
        if not isinstance(M, list) or len(M) != self.p or any(
                not isinstance(row, list) or len(row) != self.m for row in M):
            raise InvalidInputError(key, expected=f"a {self.p} x {self.m} 0/1 matrix "
                                    "(outputs x inputs)", found=_show(M))
        for c, row in enumerate(M):
            if set(map(type, row)) <= {int} and row.count(0) + row.count(1) == self.m:
                continue  # the usual row: ints 0 and 1, checked at C speed
            for d, x in enumerate(row):
                if isinstance(x, bool) or not isinstance(x, int) or x not in (0, 1):
                    raise InvalidInputError(f"{key}[{c}][{d}]", expected="0 or 1",
                                            found=_show(x))
        return [_mask(row) for row in M]

    def _read_not_qi(self, top: dict) -> None:
        for name in ("markov_patterns", "inequalities"):
            if name in top:
                raise InvalidInputError(name, expected="no such key in a not-QI certificate",
                                        found="a value")
        for name in ("violation", "witness", "nonconvexity"):
            if name not in top:
                raise InvalidInputError(name, expected="a value (not-QI certificate)",
                                        found="nothing (missing)")
        v = _table(top["violation"], "violation", required=tuple("khgjacdb"))
        sizes = {"a": self.m, "d": self.m, "c": self.p, "b": self.p}
        self.violation = {name: _integer(v[name], f"violation.{name}", below=sizes.get(name))
                          for name in "khgjacdb"}
        w = _table(top["witness"], "witness", required=("L", "Lprime", "entry"),
                   optional=("value",))
        self.L = self._matrix(w["L"], "witness.L")
        self.Lprime = self._matrix(w["Lprime"], "witness.Lprime")
        self.entry = self._entry(w["entry"], "witness.entry")
        self.value = _value(w["value"], "witness.value") if "value" in w else None
        n = _table(top["nonconvexity"], "nonconvexity", required=("L1", "L2", "entry"),
                   optional=("value",))
        self.L1 = self._matrix(n["L1"], "nonconvexity.L1")
        self.L2 = self._matrix(n["L2"], "nonconvexity.L2")
        self.nc_entry = self._entry(n["entry"], "nonconvexity.entry")
        self.nc_value = _value(n["value"], "nonconvexity.value") if "value" in n else None

    def _entry(self, value, key: str) -> tuple[int, int]:
        if not isinstance(value, list) or len(value) != 2:
            raise InvalidInputError(key, expected="[row, col]", found=_show(value))
        return (_integer(value[0], f"{key}[0]", below=self.rows),
                _integer(value[1], f"{key}[1]", below=self.cols))

    def _matrix(self, value, key: str) -> Sparse:
        if not isinstance(value, list):
            raise InvalidInputError(key, expected="an array of entries [row, col, value]",
                                    found=type(value).__name__)
        out: Sparse = {}
        for t, item in enumerate(value):
            where = f"{key}[{t}]"
            if not isinstance(item, list) or len(item) != 3:
                raise InvalidInputError(where, expected="an entry [row, col, value]",
                                        found=_show(item))
            r = _integer(item[0], f"{where}[0]", below=self.rows)
            s = _integer(item[1], f"{where}[1]", below=self.cols)
            x = _value(item[2], f"{where}[2]")
            if s in out.get(r, {}):
                raise InvalidInputError(where, expected="each position listed once",
                                        found=f"({r}, {s}) again")
            if x:
                out.setdefault(r, {})[s] = x
        return out

    # the structure, as bit masks
    def in_s(self, r: int, s: int) -> bool:
        """Whether :math:`\\mathbf S(r, s) = 1`."""
        if r not in self._masks:
            self._masks[r] = _row_masks(self._stacked[r:r + 1])[0]
        return bool(self._masks[r] >> s & 1)

    # exact arithmetic, written out
    def cb_row(self, i: int) -> dict[int, Fraction]:
        r"""Row :math:`i` of :math:`\mathbf{CB}`, nonzero entries only, as Fractions
        (block :math:`(h, l)` is :math:`C A^{h-l-1} B` for :math:`l < h`)."""
        if i not in self._cb_rows and self.varying:
            (h, c), m = divmod(i, self.p), self.m
            self._cb_rows[i] = {l * m + d: x for l in range(min(h, self.N))  # noqa: E741
                                for d, x in enumerate(self.markov.row(h, l, c)) if x}
        if i not in self._cb_rows:
            (h, c), m, markov = divmod(i, self.p), self.m, self.markov
            markov.extend(h)
            row = {}
            for l in range(h):  # noqa: E741 - the paper's l
                g = h - l - 1
                scale = markov.c * markov.a ** g * markov.b
                for d, x in enumerate(markov.values[g][c]):
                    if x:
                        row[l * m + d] = Fraction(x, scale)
            self._cb_rows[i] = row
        return self._cb_rows[i]

    def times_cb(self, X: Sparse) -> Sparse:
        r""":math:`X\,\mathbf{CB}` for :math:`X` with :math:`p(N+1)` columns."""
        out: Sparse = {}
        for r, row in X.items():
            acc: dict[int, Fraction] = {}
            for i, x in row.items():
                for l, y in self.cb_row(i).items():  # noqa: E741
                    acc[l] = acc.get(l, Fraction(0)) + x * y
            acc = {l: v for l, v in acc.items() if v}  # noqa: E741
            if acc:
                out[r] = acc
        return out

    def youla(self, L: Sparse) -> Sparse:
        r""":math:`Q(\mathbf L) = \mathbf L(I - \mathbf{CB}\,\mathbf L)^{-1}
        = \sum_t (\mathbf L\,\mathbf{CB})^t\,\mathbf L`."""
        return self._neumann(L, sign=1, name="L CB")

    def back(self, Q: Sparse) -> Sparse:
        r""":math:`\mathbf Q(I + \mathbf{CB}\,\mathbf Q)^{-1}
        = \sum_t (-\mathbf Q\,\mathbf{CB})^t\,\mathbf Q`."""
        return self._neumann(Q, sign=-1, name="Q CB")

    def _neumann(self, X: Sparse, *, sign: int, name: str) -> Sparse:
        total: Sparse = {}
        term = X
        for _ in range(self.N + 2):
            if not term:
                return total
            total = _add(total, term)
            term = _scale(_matmul_sparse(self.times_cb(term), X), sign)
        raise _Failed(f"{name} is not nilpotent: (I -+ CB X)^-1 has no finite Neumann series "
                      "(the matrix is not causal)")

    def where(self, r: int, s: int) -> str:
        (k, a), (j, b) = divmod(r, self.m), divmod(s, self.p)
        return f"input {a} at time {k}, output {b} at time {j}"

    # the checks
    def run(self, checks: list[str]) -> str:
        if self.qi:
            return self._run_qi(checks)
        return self._run_not_qi(checks)

    def _run_not_qi(self, checks: list[str]) -> str:
        N, m, p = self.N, self.m, self.p
        v = self.violation
        k, h, g, j, a, c, d, b = (v[x] for x in "khgjacdb")
        l = h - g - 1  # noqa: E741

        def need(ok: bool, passed: str, failed: str) -> None:
            if not ok:
                raise _Failed(failed)
            checks.append(passed)

        ranges = 1 <= k <= N - 1 and 0 <= j <= k - 1 and j + 1 <= h <= k and 0 <= g <= h - j - 1
        need(ranges, f"the violation (k, h, g, j) = {(k, h, g, j)} is within the ranges of "
             "Theorem 1", f"the violation (k, h, g, j) = {(k, h, g, j)} is outside the ranges "
             f"of Theorem 1 for horizon {N} (1 <= k <= N-1, 0 <= j <= k-1, j+1 <= h <= k, "
             "0 <= g <= h-j-1)")
        if self.varying:
            x = self.markov.row(h, l, c)[d] if 0 <= l < h < N else Fraction(0)
            product, pattern = f"({_block_name(h, l)})", f"Delta_{{{h},{l}}}"
        else:
            self.markov.extend(g + 1)
            x = self.markov.value(g, c, d)
            product, pattern = f"(C A^{g} B)", f"Delta_{g}"
        need((k * m + a) in range(self.rows) and self.in_s(k * m + a, h * p + c),
             f"S_{{{k},{h}}}[{a}, {c}] = 1",
             f"the violation claims S_{{{k},{h}}}[{a}, {c}] = 1, but it is 0")
        need(x != 0, f"{product}[{c}, {d}] = {_show_number(x)} is nonzero",
             f"the violation claims {pattern}[{c}, {d}] = 1, but {product}[{c}, {d}] = 0")
        need(self.in_s(l * m + d, j * p + b), f"S_{{{l},{j}}}[{d}, {b}] = 1",
             f"the violation claims S_{{{l},{j}}}[{d}, {b}] = 1, but it is 0")
        need(not self.in_s(k * m + a, j * p + b), f"S_{{{k},{j}}}[{a}, {b}] = 0",
             f"the violation claims S_{{{k},{j}}}[{a}, {b}] = 0, but it is 1")
        need(self.entry == (k * m + a, j * p + b),
             f"the witness entry {self.entry} is the violated entry (k m + a, j p + b)",
             f"the witness entry {self.entry} is not the violated entry (k m + a, j p + b) = "
             f"{(k * m + a, j * p + b)}")
        for name, M in (("L", self.L), ("L'", self.Lprime)):
            self._inside(M, name, checks)
        product = _matmul_sparse(self.times_cb(self.L), self.Lprime)
        self._outside(product, self.entry, "witness", "L CB L'", self.value, checks)
        for name, M in (("L1", self.L1), ("L2", self.L2)):
            self._inside(M, name, checks)
        midpoint = _scale(_add(self.youla(self.L1), self.youla(self.L2)), Fraction(1, 2))
        checks.append("Q(L1) = L1 (I - CB L1)^-1 and Q(L2) computed as finite Neumann series")
        K = self.back(midpoint)
        self._outside(K, self.nc_entry, "nonconvexity", "Q (I + CB Q)^-1 at the midpoint "
                      "Q = (Q(L1) + Q(L2))/2", self.nc_value, checks)
        return (f"not QI, proved: L CB L' is nonzero outside S at {self.entry}, and the "
                "midpoint of Q(L1) and Q(L2) maps back outside S at "
                f"{self.nc_entry}: the set of Youla parameters is not convex "
                f"({len(checks)} checks)")

    def _inside(self, M: Sparse, name: str, checks: list[str]) -> None:
        for r in sorted(M):
            for s in sorted(M[r]):
                if not self.in_s(r, s):
                    raise _Failed(f"{name} is not in Sparse(S): {name}({r}, {s}) = "
                                  f"{_show_number(M[r][s])} but S({r}, {s}) = 0 "
                                  f"({self.where(r, s)})")
        count = sum(len(row) for row in M.values())
        checks.append(f"{name} is in Sparse(S) ({count} nonzero "
                      f"{'entry' if count == 1 else 'entries'})")

    def _outside(self, M: Sparse, entry: tuple[int, int], what: str, name: str,
                 claimed: Fraction | None, checks: list[str]) -> None:
        r, s = entry
        if self.in_s(r, s):
            raise _Failed(f"{what} entry {entry} is not outside S: S{entry} = 1 "
                          f"({self.where(r, s).replace(', output', ' knows output')})")
        checks.append(f"{what} entry {entry} is outside S ({self.where(r, s)})")
        x = M.get(r, {}).get(s, Fraction(0))
        if not x:
            raise _Failed(f"{name} is zero at the {what} entry {entry}")
        if claimed is not None and x != claimed:
            raise _Failed(f"{name} at {entry} is {_differing(x, claimed)}")
        checks.append(f"{name} = {_show_number(x)} at {entry}, nonzero")

    def _run_qi(self, checks: list[str]) -> str:
        N = self.N
        if self.varying:
            return self._run_qi_varying(checks)
        if len(self.patterns) != max(N - 1, 0):
            raise _Failed(f"{len(self.patterns)} Markov patterns recorded, expected "
                          f"Delta_0..Delta_{N - 2} ({max(N - 1, 0)}) for horizon {N}")
        markov = self.markov
        markov.extend(N - 1)
        for g, (claimed, computed) in enumerate(zip(self.patterns, markov.patterns[:N - 1],
                                                          strict=True)):
            for c, (x, y) in enumerate(zip(claimed, computed, strict=True)):
                if x != y:
                    d = _lowest(x ^ y)
                    raise _Failed(f"recorded Delta_{g}[{c}, {d}] = {x >> d & 1}, but "
                                  f"(C A^{g} B)[{c}, {d}] = "
                                  f"{_show_number(markov.value(g, c, d))}")
        checks.append(f"the {len(self.patterns)} recorded Markov patterns equal "
                      "Struct(C A^g B), recomputed exactly")
        self._check_count(checks)
        return self._definition2(checks, self._toeplitz_rows)

    def _check_count(self, checks: list[str]) -> None:
        """The recorded number of Theorem 1's inequalities, against the sum over
        1 <= k <= N-1, 0 <= j < k, j < h <= k of the h - j values of g."""
        N = self.N
        count = (N - 1) * N * (N + 1) * (N + 2) // 24
        if self.inequalities != count:
            raise _Failed(f"{_show_number(self.inequalities)} inequalities recorded, but "
                          f"Theorem 1 has {count} for horizon {N}")
        checks.append(f"Theorem 1 has {count} block inequalities for horizon {N}, as recorded")

    def _toeplitz_rows(self, blocks: int) -> list[int]:
        m, p, markov = self.m, self.p, self.markov
        markov.extend(blocks - 1)  # Delta_g for g < h <= blocks - 1
        cb_rows, row = [], [0] * p
        for h in range(blocks):  # row (h, c) of Struct(CB): blocks (h, l) = Delta_{h-l-1}
            if h:
                row = [(x << m) | y for x, y in zip(row, markov.patterns[h - 1], strict=True)]
            cb_rows += row
        return cb_rows

    def _run_qi_varying(self, checks: list[str]) -> str:
        N, markov = self.N, self.markov
        if len(self.patterns) != max(N - 1, 0):
            raise _Failed(f"{len(self.patterns)} rows of Markov patterns recorded, expected "
                          f"{max(N - 1, 0)} (h = 1..{N - 1}) for horizon {N}")
        for h, recorded in enumerate(self.patterns, start=1):
            for l, claimed in enumerate(recorded):  # noqa: E741
                computed = markov.masks(h, l)
                for c, (x, y) in enumerate(zip(claimed, computed, strict=True)):
                    if x != y:
                        d = _lowest(x ^ y)
                        raise _Failed(f"recorded Delta_{{{h},{l}}}[{c}, {d}] = {x >> d & 1}, "
                                      f"but ({_block_name(h, l)})[{c}, {d}] = "
                                      f"{_show_number(markov.row(h, l, c)[d])}")
        checks.append(f"the {N * (N - 1) // 2} recorded Markov patterns equal "
                      "Struct(C_h A_{h-1} ... A_{l+1} B_l), recomputed exactly")
        self._check_count(checks)
        return self._definition2(checks, self._varying_rows)

    def _varying_rows(self, blocks: int) -> list[int]:
        m, p, markov = self.m, self.p, self.markov
        cb_rows = []
        for h in range(blocks):  # row (h, c) of Struct(CB): the OR of Delta_{h,l} << l m
            row = [0] * p
            for l in range(min(h, self.N)):  # noqa: E741
                for c, mask in enumerate(markov.masks(h, l)):
                    row[c] |= mask << (l * m)
            cb_rows += row
        return cb_rows

    def _definition2(self, checks: list[str], cb_rows) -> str:
        p = self.p
        # Definition 2 on single-entry matrices: S(r,i) CB(i,l) S(l,s) = 1 => S(r,s) = 1,
        # i.e. Struct(S CB S) <= S, as S (Struct(CB) S) with T = Struct(CB) S.
        masks = _row_masks(self._stacked)
        used = reduce(or_, masks, 0).bit_length()  # rows of T that S can select
        blocks = -(-used // p)  # block rows h of CB needed
        T = _bool_product(cb_rows(blocks), masks)
        for r, (reach, mask) in enumerate(zip(_bool_product(masks, T), masks, strict=True)):
            extra = reach & ~mask
            if extra:
                s = _lowest(extra)
                raise _Failed(f"the structure is not QI: S CB S is nonzero at {(r, s)} where "
                              f"S is 0 ({self.where(r, s)})")
        checks.append("Struct(S CB S) <= S (Definition 2), by boolean products of bit masks")
        return (f"QI, proved: the recomputed Markov patterns give Struct(S CB S) <= S "
                f"({len(checks)} checks)")


def _matmul_sparse(X: Sparse, Y: Sparse) -> Sparse:
    out: Sparse = {}
    for r, row in X.items():
        acc: dict[int, Fraction] = {}
        for t, x in row.items():
            for s, y in Y.get(t, {}).items():
                acc[s] = acc.get(s, Fraction(0)) + x * y
        acc = {s: v for s, v in acc.items() if v}
        if acc:
            out[r] = acc
    return out


def _add(X: Sparse, Y: Sparse) -> Sparse:
    out = {r: dict(row) for r, row in X.items()}
    for r, row in Y.items():
        target = out.setdefault(r, {})
        for s, y in row.items():
            v = target.get(s, Fraction(0)) + y
            if v:
                target[s] = v
            else:
                target.pop(s, None)
        if not target:
            del out[r]
    return out


def _scale(X: Sparse, factor) -> Sparse:
    return {r: {s: x * factor for s, x in row.items()} for r, row in X.items()} if factor else {}
