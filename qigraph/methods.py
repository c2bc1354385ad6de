r"""The methods of :func:`qigraph.check` as objects: :class:`Method`, its :class:`Outcome`,
and the registry they are kept in.

A method is one :class:`Method` in one place: its name, how it runs, what it counts, the
Markov patterns it needs, the options and arithmetics it takes.  :func:`qigraph.check`,
:func:`qigraph.qi.decide`, the command line's ``--method`` choices and its text all derive
from the registry.  Every method returns the same :class:`Outcome`; the report keeps the
size of the question (Theorem 1's block inequalities, the same number whichever method
answered) in ``QIReport.inequalities`` and the method's own work in
``QIReport.examined``, counted in the method's :attr:`Method.unit`.

The exact methods are registered by :mod:`qigraph.qi`, ``sampling`` by
:mod:`qigraph.sampling` and ``symbolic`` by :mod:`qigraph.symbolic`, each with
:func:`register_method`; importing :mod:`qigraph` registers them all.

Examples
--------
>>> import qigraph as qg
>>> from qigraph.methods import get_method, method_names
>>> method_names()
('theorem', 'product', 'elementwise', 'graph', 'corollary', 'sampling', 'symbolic')
>>> get_method("product").unit[1]
'block inequalities Phi_{k,j} <= S_{k,j}'
>>> report = qg.check(qg.Plant([[0]], [[1]]), qg.sensing([[1]], horizon=4), method="product")
>>> report.inequalities, report.examined          # Theorem 1's 15; product's 6 blocks
(15, 6)

A method of one's own is one object; here Definition 2 on single-entry matrices: entry
:math:`(r, s)` is violated when :math:`\mathbf S(r, i)\,\mathbf{CB}(i, l)\,\mathbf S(l, s)
= 1` for some :math:`i, l` while :math:`\mathbf S(r, s) = 0`, and :math:`(i, l)` gives the
Theorem 1 violation; its work is counted in nonzero entries of CB:

>>> import numpy as np
>>> from qigraph.methods import Method, Outcome, register_method, unregister_method
>>> def single_entries(plant, structure, deltas, *, limit):
...     N, m, p = structure.horizon, structure.inputs, structure.outputs
...     S, CB = structure.stacked(), plant.stacked_cb(N) != 0
...     found = []
...     for r, s in np.argwhere((S @ CB @ S) & ~S):
...         i, l = next((i, l) for i in np.flatnonzero(S[r]) for l in np.flatnonzero(CB[i])
...                     if S[l, s])
...         (k, a), (j, b), (h, c), (q, d) = (divmod(int(x), y) for x, y in
...                                           ((r, m), (s, p), (i, p), (l, m)))
...         found.append(qg.Violation(k=k, h=h, g=h - q - 1, j=j, a=a, c=c, d=d, b=b))
...     found.sort(key=lambda v: v.entry)
...     return Outcome(int(CB.sum()), len(found), tuple(found[:limit]))
>>> _ = register_method(Method("single-entries", single_entries, ("entry of CB", "entries of CB"),
...                            "Definition 2 on single-entry L, L'", needs_plant=True))
>>> problem = qg.load("examples/not-qi-forgetting.toml")
>>> report = qg.check(problem.plant, problem.structure, method="single-entries")
>>> report.qi, report.examined, report.violations == qg.check(problem.plant,
...                                                           problem.structure).violations
(False, 18, True)
>>> _ = unregister_method("single-entries")
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from .errors import InvalidInputError
from .plant import ARITHMETICS
from .report import Violation

__all__ = ["Method", "Outcome", "register_method", "unregister_method", "get_method",
           "method_names", "METHODS"]


@dataclass(frozen=True)
class Outcome:
    """What a method found.

    Attributes
    ----------
    examined : int
        The conditions the method examined, in its :attr:`Method.unit`.
    violated : int
        How many entries :math:`(k, j, a, b)` of S are violated (0 for QI).
    violations : tuple of Violation
        One per violated entry, sorted by entry, at most the ``limit`` the method was
        given (none for ``limit=0``); at least one when ``violated`` and ``limit`` is not 0.
    details : Mapping
        Further fields of :class:`qigraph.QIReport` the method fills (``seed``,
        ``samples``, ``miss_probability``, ``witness``, ``conditions``).
    """

    examined: int
    violated: int
    violations: tuple[Violation, ...] = ()
    details: Mapping[str, object] = field(default_factory=dict)


@dataclass(frozen=True)
class Method:
    r"""One method of :func:`qigraph.check`.

    Attributes
    ----------
    name : str
        ``--method NAME`` and ``method=NAME``.
    run : callable
        ``run(plant, structure, deltas, *, limit, **options) -> Outcome``, where
        ``deltas`` are the Markov patterns :math:`\Delta_0, \Delta_1, \dots` (None for a
        method with ``patterns=None``), ``limit`` is how many violations to list (None
        for all, 0 for none: a verdict alone) and ``options`` are the method's own.
    unit : (str, str)
        What :attr:`Outcome.examined` counts, singular and plural.
    summary : str
        One line for the documentation and the command line's help.
    patterns : callable or None
        ``patterns(N, n)``: how many Markov patterns the method needs for horizon
        :math:`N` and :math:`n` states; None when it reads the plant itself.
    needs_plant : bool
        Whether ``run`` uses the plant beyond the patterns (false: it can run on the
        patterns alone, :func:`qigraph.qi.check_patterns`).
    exact : bool
        Whether a verdict of QI is certain (``sampling``'s is probabilistic).
    options : tuple of str
        The keyword options the method takes (``rng``, ``samples``).
    arithmetics : tuple of str
        The arithmetics the method accepts.
    symbolic_plants : bool
        Whether it takes a :class:`qigraph.SymbolicPlant`.
    progress : bool
        Whether ``run`` takes ``progress=True`` to show a bar on standard error
        (:mod:`qigraph.progress`): the methods whose loops can run for minutes.
    """

    name: str
    run: Callable[..., Outcome]
    unit: tuple[str, str]
    summary: str
    patterns: Callable[[int, int], int] | None = None
    needs_plant: bool = False
    exact: bool = True
    options: tuple[str, ...] = ()
    arithmetics: tuple[str, ...] = ARITHMETICS
    symbolic_plants: bool = False
    progress: bool = False

    @property
    def decides(self) -> bool:
        """Whether :func:`qigraph.qi.decide` can run it: exact, on the patterns of a
        rational plant."""
        return self.exact and self.patterns is not None and not self.symbolic_plants


_METHODS: dict[str, Method] = {}

METHODS: Mapping[str, Method] = MappingProxyType(_METHODS)
"""The registered methods by name, in registration order (a live, read-only view)."""


def register_method(method: Method) -> Method:
    """Add ``method`` to the registry (a name is registered once) and return it."""
    if not isinstance(method, Method):
        raise InvalidInputError("method", expected="a qigraph.methods.Method",
                                found=type(method).__name__)
    if method.name in _METHODS or method.name == "auto":
        raise InvalidInputError("method.name", expected="a name not registered yet",
                                found=repr(method.name))
    _METHODS[method.name] = method
    return method


def unregister_method(name: str) -> Method:
    """Remove the registered method ``name`` and return it (for tests and notebooks that
    register a method for a while)."""
    get_method(name)
    return _METHODS.pop(name)


def get_method(name: str) -> Method:
    """The registered method ``name``; an :class:`~qigraph.InvalidInputError` naming the
    choices otherwise."""
    if isinstance(name, str) and name in _METHODS:
        return _METHODS[name]
    from .rational import show

    raise InvalidInputError("method", expected="one of " + ", ".join(["auto", *_METHODS]),
                            found=show(name))


def method_names() -> tuple[str, ...]:
    """The registered methods' names, in registration order."""
    return tuple(_METHODS)
