r"""The ``symbolic`` method: plants whose entries are polynomials in parameters.

A :class:`SymbolicPlant` has entries in :math:`\mathbb Q[\theta_1, \dots, \theta_q]`
(sympy symbols).  Each Markov entry :math:`C A^g B\,(c, d)` is then a polynomial
:math:`p_{g,c,d}(\theta)`, computed exactly in sympy's polynomial ring over
:math:`\mathbb Q`.

*Generic verdict.*  For parameter values off the zero sets of the nonzero
:math:`p_{g,c,d}` (all values but a set of measure zero), :math:`\Delta_g(c,d) = 1` iff
:math:`p_{g,c,d} \not\equiv 0`.  The generic patterns decide QI through Theorem 1.

*Where the verdict changes.*  A particular :math:`\theta` sets :math:`\Delta_g(c,d) = 0`
exactly when some irreducible factor :math:`f` of :math:`p_{g,c,d}` vanishes at
:math:`\theta`.  For each irreducible factor :math:`f` of any nonconstant Markov entry,
the report lists the entries it divides and the verdict of Theorem 1 with those
entries set to zero (:class:`Condition`): the verdict on
:math:`\{f = 0\}` minus the zero sets of the other factors.  That set is not empty
over the complex numbers (:math:`f` divides none of the other factors), but it may have
no real or rational point (:math:`f = a^2 + 1`; :math:`f = a^2 + b^2` when :math:`a`
and :math:`b` are factors too).  Where several factors vanish at once, the entries of
all of them are zero.  Setting entries of
:math:`\Delta_g` to zero removes terms from every product :math:`S\Delta_g S`, so a
generically QI structure stays QI for every value (no condition changes it), and a
generically non-QI one can only become QI or lose violations.

Examples
--------
>>> import sympy, qigraph as qg
>>> a, b = sympy.symbols("a b")
>>> plant = SymbolicPlant([[0, 0], [a * (b - 1), 0]], [[1, 0], [0, 1]])   # C = I
>>> report = qg.check(plant, qg.sensing([[1, 0], [0, 1]], horizon=3), method="symbolic")
>>> report.qi, report.violations
(False, (Violation(k=2, h=2, g=1, j=0, a=1, c=1, d=0, b=0),))
>>> for condition in report.conditions:
...     print(condition.describe())
a = 0: C A^1 B[1, 0] vanishes; the structure becomes QI
b - 1 = 0: C A^1 B[1, 0] vanishes; the structure becomes QI
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from fractions import Fraction

import numpy as np

from .errors import InvalidInputError
from .methods import Method, Outcome, register_method
from .plant import Plant, require_signals
from .qi import check_patterns
from .report import QIReport
from .structure import InformationStructure

__all__ = ["SymbolicPlant", "Condition", "analyze"]


class SymbolicPlant:
    r"""A plant :math:`(A, B, C)` with polynomial entries in sympy symbols.

    Parameters
    ----------
    A : array_like, (n, n)
    B : array_like, (n, m)
    C : array_like, (p, n), optional
        Default :math:`I_n`.  Entries are anything sympy reads as a polynomial with
        rational coefficients: ints, Fractions, rational strings, symbols and
        polynomial expressions in them (not ``1/a``, not floats).

    Attributes
    ----------
    symbols : tuple of sympy.Symbol
        The parameters, sorted by name.
    n, m, p : int

    Examples
    --------
    >>> import sympy
    >>> a = sympy.Symbol("a")
    >>> plant = SymbolicPlant([[a]], [[1, a - 1]])
    >>> plant.symbols, plant.markov_parameters(2)
    ((a,), [[[1, a - 1]], [[a, a**2 - a]]])
    >>> plant.substitute({a: "1/2"}).markov_pattern(1).astype(int).tolist()
    [[1, 1]]
    """

    def __init__(self, A, B, C=None):
        import sympy

        raw = {"A": _expressions(A, "A"), "B": _expressions(B, "B")}
        n = len(raw["A"])
        if n == 0 or any(len(row) != n for row in raw["A"]):
            raise InvalidInputError("A", expected="a non-empty square matrix",
                                    found=f"row lengths {[len(r) for r in raw['A']]}")
        raw["C"] = ([[sympy.Integer(int(i == j)) for j in range(n)] for i in range(n)]
                    if C is None else _expressions(C, "C"))
        _require_shape(raw["B"], "B", rows=n)
        _require_shape(raw["C"], "C", cols=n)
        symbols = set()
        for M in raw.values():
            for row in M:
                for x in row:
                    symbols |= x.free_symbols
        self.symbols = tuple(sorted(symbols, key=lambda s: s.name))
        self._ring = sympy.ring(self.symbols, sympy.QQ)[0]
        self._matrices = {}
        for key, M in raw.items():
            try:
                self._matrices[key] = [[self._ring.from_expr(x) for x in row] for row in M]
            except (ValueError, TypeError, sympy.SympifyError) as exc:
                bad = next(x for row in M for x in row if not _is_polynomial(self._ring, x))
                raise InvalidInputError(
                    key, expected="polynomial entries with rational coefficients",
                    found=str(bad)) from exc
        self._markov: list = []  # C A^g B, g = 0, 1, ...
        self._powers = [self._matrices["B"]]  # A^g B for the next g

    n = property(lambda self: len(self._matrices["A"]), doc="Number of states.")
    m = property(lambda self: len(self._matrices["B"][0]), doc="Number of inputs.")
    p = property(lambda self: len(self._matrices["C"]), doc="Number of outputs.")

    def __repr__(self) -> str:
        names = ", ".join(s.name for s in self.symbols)
        return f"SymbolicPlant(n={self.n}, m={self.m}, p={self.p}, symbols=({names}))"

    def markov_polynomials(self, count: int) -> list[list[list]]:
        r""":math:`C A^g B` for :math:`g < count`, as sympy ring elements (exact)."""
        A, C = self._matrices["A"], self._matrices["C"]
        while len(self._markov) < count:
            self._markov.append(_matmul(C, self._powers[-1]))
            self._powers.append(_matmul(A, self._powers[-1]))
        return self._markov[:count]

    def markov_parameters(self, count: int) -> list:
        r""":math:`C A^g B` for :math:`g < count`, as nested lists of sympy expressions."""
        return [[[x.as_expr() for x in row] for row in M]
                for M in self.markov_polynomials(count)]

    def generic_patterns(self, count: int) -> tuple[np.ndarray, ...]:
        r"""Generic :math:`\Delta_g`: ones where :math:`C A^g B` is not identically zero."""
        return tuple(np.array([[bool(x) for x in row] for row in M], dtype=bool)
                     for M in self.markov_polynomials(count))

    def substitute(self, values: Mapping) -> Plant:
        """The rational :class:`~qigraph.Plant` at parameter ``values`` (a mapping from
        every symbol, or its name, to an exact rational)."""
        import sympy

        from .rational import as_fraction

        given = {(k.name if isinstance(k, sympy.Symbol) else str(k)): v
                 for k, v in values.items()}
        missing = [s.name for s in self.symbols if s.name not in given]
        if missing:
            raise InvalidInputError("values", expected="a value for every symbol",
                                    found=f"none for {', '.join(missing)}")
        unknown = sorted(set(given) - {s.name for s in self.symbols})
        if unknown:
            names = ", ".join(s.name for s in self.symbols) or "none"
            raise InvalidInputError("values", expected=f"only the plant's symbols ({names})",
                                    found=", ".join(unknown))
        point = [(gen, _qq(as_fraction(given[s.name], key=f"values[{s.name}]")))
                 for gen, s in zip(self._ring.gens, self.symbols, strict=True)]

        def at(M):
            return [[_to_fraction(x.evaluate(point) if point else x.get((), 0)) for x in row]
                    for row in M]

        A, B, C = (at(self._matrices[k]) for k in "ABC")
        return Plant(A, B, C)


@dataclass(frozen=True)
class Condition:
    r"""What happens when the irreducible polynomial :math:`f` vanishes.

    Attributes
    ----------
    polynomial : sympy.Expr
        An irreducible factor (over :math:`\mathbb Q`) of some Markov entry.
    entries : tuple of (g, c, d)
        The entries :math:`C A^g B\,(c, d)` it divides (they vanish where it does).
    qi : bool
        Theorem 1's verdict with those entries set to zero.
    violated_entries : int
        Violated entries of :math:`S_{k,j}` then.
    generic_violated_entries : int
        Violated entries for generic values, for comparison.
    """

    polynomial: object
    entries: tuple[tuple[int, int, int], ...]
    qi: bool
    violated_entries: int
    generic_violated_entries: int

    @property
    def changes(self) -> bool:
        """Whether the vanishing changes the violated entries' count."""
        return self.violated_entries != self.generic_violated_entries

    def describe(self) -> str:
        """One line: the condition, the entries that vanish, the effect."""
        where = ", ".join(f"C A^{g} B[{c}, {d}]" for g, c, d in self.entries)
        verb = "vanishes" if len(self.entries) == 1 else "vanish"
        if not self.changes:
            effect = "no change"
        elif self.qi:
            effect = "the structure becomes QI"
        else:
            effect = (f"violated entries {self.generic_violated_entries} -> "
                      f"{self.violated_entries}")
        return f"{self.polynomial} = 0: {where} {verb}; {effect}"

    def to_dict(self) -> dict:
        """JSON: ``polynomial`` (a string), ``entries`` ([g, c, d] lists), ``qi``,
        ``violated_entries``."""
        return {"polynomial": str(self.polynomial), "entries": [list(e) for e in self.entries],
                "qi": self.qi, "violated_entries": self.violated_entries}


def analyze(plant: SymbolicPlant | Plant, structure: InformationStructure, *,
            max_violations: int | None = None) -> QIReport:
    r"""The generic verdict, and a :class:`Condition` per irreducible factor of the
    nonconstant Markov entries (``report.conditions``).

    ``check(plant, structure, method="symbolic")`` calls this; a rational
    :class:`~qigraph.Plant` is read as a plant without symbols (no conditions).

    Examples
    --------
    >>> import sympy, qigraph as qg
    >>> a = sympy.Symbol("a")
    >>> plant = SymbolicPlant([[0, 0], [a, 0]], [[1, 0], [0, 1]])       # x0 -a-> x1
    >>> report = analyze(plant, qg.sensing([[1, 0], [0, 1]], horizon=3))
    >>> report.qi, [c.describe() for c in report.conditions]
    (False, ['a = 0: C A^1 B[1, 0] vanishes; the structure becomes QI'])
    """
    if isinstance(plant, Plant) and plant.time_varying:
        raise InvalidInputError(
            "method", expected="a time-invariant plant for method 'symbolic' (its generic "
            "patterns are Delta_g of polynomial A, B, C)", found="a time-varying plant")
    if isinstance(plant, Plant):
        plant = SymbolicPlant(plant.A.tolist(), plant.B.tolist(), plant.C.tolist())
    if not isinstance(plant, SymbolicPlant):
        raise InvalidInputError("plant", expected="a qigraph.Plant or a SymbolicPlant",
                                found=type(plant).__name__)
    require_signals(structure, inputs=plant.m, outputs=plant.p)
    count_needed = max(structure.horizon - 1, 0)
    polys = plant.markov_polynomials(count_needed)
    deltas = list(plant.generic_patterns(count_needed))
    generic = check_patterns(structure, deltas, method="theorem", max_violations=max_violations)
    factors: dict = {}
    for g, M in enumerate(polys):
        for c, row in enumerate(M):
            for d, x in enumerate(row):
                if x and not x.is_ground:
                    for f, _ in x.factor_list()[1]:
                        factors.setdefault(f.monic(), []).append((g, c, d))  # canonical
    conditions = []
    for f in sorted(factors, key=lambda f: (sum(f.degrees()), str(f.as_expr()))):
        entries = tuple(factors[f])
        vanished = [np.array(D) for D in deltas]
        for g, c, d in entries:
            vanished[g][c, d] = False
        there = check_patterns(structure, vanished, method="theorem", max_violations=1)
        conditions.append(Condition(f.as_expr(), entries, there.qi, there.violated_entries,
                                    generic.violated_entries))
    return replace(generic, method="symbolic", conditions=tuple(conditions))


def _run(plant, structure: InformationStructure, deltas, *, limit: int | None) -> Outcome:
    """The ``symbolic`` method of :func:`qigraph.check`."""
    report = analyze(plant, structure, max_violations=limit)
    return Outcome(report.examined, report.violated_entries, report.violations,
                   {"conditions": report.conditions})


register_method(Method(
    "symbolic", _run, ("block inequality of Theorem 1 on the generic patterns",
                       "block inequalities of Theorem 1 on the generic patterns"),
    "the generic verdict for a plant with polynomial entries, and the conditions under "
    "which it changes", needs_plant=True, arithmetics=("exact",), symbolic_plants=True))


# -- helpers --------------------------------------------------------------------------------

def _expressions(M, key: str) -> list[list]:
    import sympy

    rows = M.tolist() if hasattr(M, "tolist") else M  # numpy arrays, sympy matrices
    if not isinstance(rows, list | tuple) or any(not isinstance(r, list | tuple) for r in rows):
        raise InvalidInputError(key, expected="a matrix (a list of rows)",
                                found=type(M).__name__ if not isinstance(rows, list | tuple)
                                else "a list that is not a list of rows")
    exact = "an exact entry (int, Fraction, rational string or sympy expression)"
    out = []
    for i, row in enumerate(rows):
        out.append([])
        for j, x in enumerate(row):
            if isinstance(x, float | bool | np.floating | np.bool_) or x is None:
                raise InvalidInputError(f"{key}[{i}][{j}]", expected=exact, found=repr(x))
            try:
                value = sympy.Rational(x.numerator, x.denominator) if isinstance(
                    x, Fraction) else sympy.sympify(x, rational=True)
            except (sympy.SympifyError, TypeError) as exc:
                raise InvalidInputError(f"{key}[{i}][{j}]", expected=exact,
                                        found=repr(x)) from exc
            if not isinstance(value, sympy.Expr) or value.has(sympy.Float):
                # a float inside an expression (0.1*a) would be silently rounded to 1/10
                raise InvalidInputError(f"{key}[{i}][{j}]", expected=exact + " without floats",
                                        found=repr(x))
            out[-1].append(value)
    return out


def _require_shape(M: list[list], key: str, *, rows: int | None = None,
                   cols: int | None = None) -> None:
    widths = sorted({len(r) for r in M})
    if not (M and len(widths) == 1 and widths[0] >= 1 and rows in (None, len(M))
            and cols in (None, widths[0])):
        want = f"n = {rows} rows" if rows is not None else f"n = {cols} columns"
        raise InvalidInputError(key, expected=f"a non-empty rectangular matrix with {want}",
                                found=f"{len(M)} rows of lengths {widths}")


def _is_polynomial(ring, x) -> bool:
    try:
        ring.from_expr(x)
    except (ValueError, TypeError):
        return False
    return True


def _matmul(X, Y):
    zero = (X[0][0] if X and X[0] else Y[0][0]).ring.zero
    return [[sum((X[i][t] * Y[t][j] for t in range(len(Y))), zero) for j in range(len(Y[0]))]
            for i in range(len(X))]


def _qq(x: Fraction):
    import sympy

    return sympy.QQ(x.numerator, x.denominator)


def _to_fraction(x) -> Fraction:
    """A ground element of sympy's QQ (flint's fmpq, or a python rational) as a Fraction."""
    return Fraction(str(x))
