r"""The independent verifier of ``qigraph-certificate/1`` certificates.

:func:`verify` shares nothing with the checker but the file reader: the embedded problem
is read by :func:`qigraph.loads`, and of the objects it returns only the exact matrices
:math:`A, B, C` (numpy object arrays of Fraction) and the stacked :math:`\mathbf S` are
used.  Everything else is written out here in plain Python: the Markov parameters
:math:`C A^g B` with :class:`~fractions.Fraction` products, :math:`\mathbf{CB}` entry by
entry, sparse exact matrix products for :math:`\mathbf L\,\mathbf{CB}\,\mathbf L'`, the
Youla map :math:`Q(\mathbf L) = \mathbf L(I - \mathbf{CB}\,\mathbf L)^{-1}` and its
inverse :math:`\mathbf Q(I + \mathbf{CB}\,\mathbf Q)^{-1}` as finite Neumann series
(:math:`\mathbf{CB}\,\mathbf L` is strictly block lower triangular, hence nilpotent, for
causal :math:`\mathbf L`), and the QI test of Definition 2 as boolean products of Python
integer bit masks.  No qigraph.binary, qigraph.qi, markov_pattern or python-flint.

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
import operator
import re
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from .errors import InvalidInputError
from .io import loads
from .limits import read_text

__all__ = ["VerifyResult", "verify", "MAX_EXPONENT"]

FORMAT = "qigraph-certificate/1"
"""The certificate format this verifier reads (kept apart from the writer on purpose)."""

MAX_EXPONENT = 4300
"""The largest decimal exponent, in size, of a value written like ``"1e-5"``, here and
in the embedded problem: ``"1e100000000"`` is short to write but a hundred million
digits to compute with (4300 is Python's own limit on the digits of an integer literal)."""

_EXPONENT = f"an exact number with a decimal exponent of at most {MAX_EXPONENT} in size"
_LONG_EXPONENT = re.compile(r"[\d.][eE][+-]?\d{" + str(len(str(MAX_EXPONENT))) + ",}")
"""An exponent with as many digits as :data:`MAX_EXPONENT` or more, in JSON text: a
fast scan, so that only a suspect problem tree is walked value by value."""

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
    """
    source = None
    if isinstance(certificate, str | Path):
        source = str(certificate)
        tree = _read(Path(certificate))
    else:
        tree = certificate
    try:
        cert = _Certificate(tree)
    except InvalidInputError as exc:
        raise exc.within(source=source) from None
    checks: list[str] = []
    try:
        summary = cert.run(checks)
    except _Failed as failed:
        checks.append(str(failed))
        return VerifyResult(valid=False, reason=str(failed), checks=tuple(checks))
    return VerifyResult(valid=True, reason=summary, checks=tuple(checks))


# -- reading -------------------------------------------------------------------------------

class _FloatText(str):
    """A JSON number with a fraction or exponent, kept as its text."""


def _read(path: Path) -> dict:
    text = read_text(path)  # the file reader, shared with the checker
    try:
        return json.loads(text, parse_float=_FloatText, parse_constant=_bad_constant,
                          object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise InvalidInputError("file", expected="a JSON certificate",
                                found=f"{exc.msg} at line {exc.lineno} column {exc.colno}",
                                source=str(path)) from None
    except InvalidInputError as exc:
        raise exc.within(source=str(path)) from None
    except ValueError as exc:  # an integer literal beyond Python's digit limit
        raise InvalidInputError("file", expected="a JSON certificate", found=str(exc).split(
            ";")[0], source=str(path)) from None
    except RecursionError:
        raise InvalidInputError("file", expected="a JSON certificate",
                                found="arrays or objects nested too deeply",
                                source=str(path)) from None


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


def _show(x) -> str:
    text = repr(str(x)) if isinstance(x, _FloatText) else repr(x)
    return text if len(text) <= 80 else text[:60] + f"... ({len(text)} characters)"


def _exponent_ok(text: str) -> bool:
    """Whether the decimal exponent of ``text`` (as in ``"1e-5"``) is at most
    :data:`MAX_EXPONENT` in size; text without one, or not a number at all, passes here."""
    _, e, exponent = text.strip().lower().partition("e")
    try:
        return not e or abs(int(exponent)) <= MAX_EXPONENT
    except ValueError:
        return True


def _bounded_strings(tree, key: str) -> None:
    """Refuse, anywhere in ``tree``, a number written with a huge decimal exponent."""
    stack = [(tree, key)]
    while stack:
        value, where = stack.pop()
        if isinstance(value, dict):
            stack.extend((v, f"{where}.{k}") for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((v, f"{where}[{t}]") for t, v in enumerate(value))
        elif isinstance(value, str) and not _exponent_ok(value):
            raise InvalidInputError(where, expected=_EXPONENT, found=_show(value))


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
        raise InvalidInputError(key, expected=f"an index in {bound}", found=str(x))
    return x


def _value(x, key: str) -> Fraction:
    """An exact value: an int, or a string such as ``"-3/4"`` (not a JSON float)."""
    if isinstance(x, int) and not isinstance(x, bool):
        return Fraction(x)
    if isinstance(x, str) and not isinstance(x, _FloatText):
        if not _exponent_ok(x):
            raise InvalidInputError(key, expected=_EXPONENT, found=_show(x))
        try:
            return Fraction(x.strip())
        except (ValueError, ZeroDivisionError):
            pass
    raise InvalidInputError(key, expected='an integer or an exact rational string "p/q"',
                            found=_show(x))


def _jsonable(tree):
    """The problem tree as JSON text: float literals as their (exact) text."""
    def default(x):
        if isinstance(x, Fraction):
            return f"{x.numerator}/{x.denominator}"
        raise InvalidInputError("problem", expected="a JSON tree (numbers, strings, lists, "
                                "objects)", found=f"a {type(x).__name__}")
    return json.dumps(tree, default=default, ensure_ascii=False)  # \d sees every digit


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
        if not isinstance(top["problem"], dict):
            raise InvalidInputError("problem", expected="a JSON object (a problem tree)",
                                    found=type(top["problem"]).__name__)
        if "control" in top["problem"]:
            raise InvalidInputError("problem.control", expected="no [control] section (a "
                                    "certificate is about the plant and the structure only)",
                                    found="a [control] section")
        if top.get("method") is not None and not isinstance(top["method"], str):
            raise InvalidInputError("method", expected="the checker's method name, a string",
                                    found=_show(top["method"]))
        text = _jsonable(top["problem"])
        if _LONG_EXPONENT.search(text):  # then find it, to name its key
            _bounded_strings(top["problem"], "problem")
        try:
            problem = loads(text, format="json")
        except InvalidInputError as exc:
            raise exc.within(prefix="problem") from None
        plant, structure = problem.plant, problem.structure
        self.N, self.m, self.p = structure.horizon, plant.m, plant.p
        # Integer matrices and their scales: A = A_int / a etc., so that
        # C A^g B = (C_int A_int^g B_int) / (c a^g b), with the same zeros.
        (self.A, self.a), (self.B, self.b), (self.C, self.c) = (
            _integer_matrix(M.tolist()) for M in (plant.A, plant.B, plant.C))
        self._markov: list[list[list[int]]] = []
        self._next = self.B  # A_int^g B_int for the next g
        self._cb_rows: dict[int, dict[int, Fraction]] = {}
        self.rows, self.cols = self.m * (self.N + 1), self.p * (self.N + 1)
        stacked = structure.stacked()
        self.S = [set(row.nonzero()[0].tolist()) for row in stacked]
        self.qi = top["qi"]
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
        self.patterns = []
        for g, M in enumerate(patterns):
            key = f"markov_patterns[{g}]"
            if not isinstance(M, list) or len(M) != self.p or any(
                    not isinstance(row, list) or len(row) != self.m for row in M):
                raise InvalidInputError(key, expected=f"a {self.p} x {self.m} 0/1 matrix "
                                        "(outputs x inputs)", found=_show(M))
            for c, row in enumerate(M):
                for d, x in enumerate(row):
                    if isinstance(x, bool) or x not in (0, 1) or not isinstance(x, int):
                        raise InvalidInputError(f"{key}[{c}][{d}]", expected="0 or 1",
                                                found=_show(x))
            self.patterns.append([[x == 1 for x in row] for row in M])
        inequalities = top["inequalities"]
        if isinstance(inequalities, bool) or not isinstance(inequalities, int):
            raise InvalidInputError("inequalities", expected="an integer",
                                    found=_show(inequalities))
        self.inequalities = inequalities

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

    # exact arithmetic, written out
    def markov(self, count: int) -> list[list[list[int]]]:
        r"""The integer matrices :math:`C_{int} A_{int}^g B_{int}`, :math:`g < count`: the
        Markov parameters :math:`C A^g B` times :math:`c\,a^g b`, so with the same zeros."""
        while len(self._markov) < count:
            self._markov.append(_matmul(self.C, self._next))
            self._next = _matmul(self.A, self._next)
        return self._markov[:count]

    def markov_value(self, g: int, c: int, d: int) -> Fraction:
        r""":math:`(C A^g B)(c, d)`, exactly."""
        return Fraction(self.markov(g + 1)[g][c][d], self.c * self.a ** g * self.b)

    def cb_support(self, i: int) -> list[int]:
        r"""The columns :math:`l` where row :math:`i` of :math:`\mathbf{CB}` is nonzero
        (block :math:`(h, l')` is :math:`C A^{h-l'-1} B` for :math:`l' < h`)."""
        h, c = divmod(i, self.p)
        markov = self.markov(h)
        return [l * self.m + d for l in range(h) for d in range(self.m)  # noqa: E741
                if markov[h - l - 1][c][d]]

    def cb_row(self, i: int) -> dict[int, Fraction]:
        r"""Row :math:`i` of :math:`\mathbf{CB}`, nonzero entries only, as Fractions."""
        if i not in self._cb_rows:
            m = self.m
            self._cb_rows[i] = {
                col: self.markov_value(i // self.p - col // m - 1, i % self.p, col % m)
                for col in self.cb_support(i)}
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
        x = self.markov_value(g, c, d)
        need((k * m + a) in range(self.rows) and (h * p + c) in self.S[k * m + a],
             f"S_{{{k},{h}}}[{a}, {c}] = 1",
             f"the violation claims S_{{{k},{h}}}[{a}, {c}] = 1, but it is 0")
        need(x != 0, f"(C A^{g} B)[{c}, {d}] = {x} is nonzero",
             f"the violation claims Delta_{g}[{c}, {d}] = 1, but (C A^{g} B)[{c}, {d}] = 0")
        need((j * p + b) in self.S[l * m + d], f"S_{{{l},{j}}}[{d}, {b}] = 1",
             f"the violation claims S_{{{l},{j}}}[{d}, {b}] = 1, but it is 0")
        need((j * p + b) not in self.S[k * m + a], f"S_{{{k},{j}}}[{a}, {b}] = 0",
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
                if s not in self.S[r]:
                    raise _Failed(f"{name} is not in Sparse(S): {name}({r}, {s}) = {M[r][s]} "
                                  f"but S({r}, {s}) = 0 ({self.where(r, s)})")
        count = sum(len(row) for row in M.values())
        checks.append(f"{name} is in Sparse(S) ({count} nonzero "
                      f"{'entry' if count == 1 else 'entries'})")

    def _outside(self, M: Sparse, entry: tuple[int, int], what: str, name: str,
                 claimed: Fraction | None, checks: list[str]) -> None:
        r, s = entry
        if s in self.S[r]:
            raise _Failed(f"{what} entry {entry} is not outside S: S{entry} = 1 "
                          f"({self.where(r, s).replace(', output', ' knows output')})")
        checks.append(f"{what} entry {entry} is outside S ({self.where(r, s)})")
        x = M.get(r, {}).get(s, Fraction(0))
        if not x:
            raise _Failed(f"{name} is zero at the {what} entry {entry}")
        if claimed is not None and x != claimed:
            raise _Failed(f"{name} at {entry} is {x}, not the claimed {claimed}")
        checks.append(f"{name} = {x} at {entry}, nonzero")

    def _run_qi(self, checks: list[str]) -> str:
        N, m, p = self.N, self.m, self.p
        if len(self.patterns) != max(N - 1, 0):
            raise _Failed(f"{len(self.patterns)} Markov patterns recorded, expected "
                          f"Delta_0..Delta_{N - 2} ({max(N - 1, 0)}) for horizon {N}")
        for g, (claimed, M) in enumerate(zip(self.patterns, self.markov(N - 1), strict=True)):
            for c in range(p):
                for d in range(m):
                    if claimed[c][d] != (M[c][d] != 0):
                        raise _Failed(f"recorded Delta_{g}[{c}, {d}] = {int(claimed[c][d])}, "
                                      f"but (C A^{g} B)[{c}, {d}] = {self.markov_value(g, c, d)}")
        checks.append(f"the {len(self.patterns)} recorded Markov patterns equal "
                      "Struct(C A^g B), recomputed exactly")
        count = sum(1 for k in range(1, N) for j in range(k) for h in range(j + 1, k + 1)
                    for _ in range(h - j))
        if self.inequalities != count:
            raise _Failed(f"{self.inequalities} inequalities recorded, but Theorem 1 has {count} "
                          f"for horizon {N}")
        checks.append(f"Theorem 1 has {count} block inequalities for horizon {N}, as recorded")
        # Definition 2 on single-entry matrices: S(r,i) CB(i,l) S(l,s) = 1 => S(r,s) = 1.
        masks = [sum(1 << s for s in row) for row in self.S]
        phi = []
        for i in range(self.cols):
            acc = 0
            for l in self.cb_support(i) if i < N * p else ():  # noqa: E741
                acc |= masks[l]
            phi.append(acc)
        for r in range(self.rows):
            reach = 0
            for i in self.S[r]:
                reach |= phi[i]
            extra = reach & ~masks[r]
            if extra:
                s = (extra & -extra).bit_length() - 1
                raise _Failed(f"the structure is not QI: S CB S is nonzero at {(r, s)} where "
                              f"S is 0 ({self.where(r, s)})")
        checks.append("Struct(S CB S) <= S (Definition 2), by boolean products of bit masks")
        return (f"QI, proved: the recomputed Markov patterns give Struct(S CB S) <= S "
                f"({len(checks)} checks)")


def _integer_matrix(rows: list[list[Fraction]]) -> tuple[list[list[int]], int]:
    """``rows`` times the lcm of their denominators, as ints, and that lcm."""
    scale = math.lcm(*(Fraction(x).denominator for row in rows for x in row))
    return [[int(Fraction(x) * scale) for x in row] for row in rows], scale


def _matmul(X: list[list[int]], Y: list[list[int]]) -> list[list[int]]:
    cols = list(zip(*Y, strict=True))
    return [[sum(map(operator.mul, row, col)) for col in cols] for row in X]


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
