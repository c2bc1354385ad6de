r"""Why a structure is not QI, in words and as paths: :func:`explain` (``qg.explain``).

Each violated entry :math:`S_{k,j}(a, b) = 0` of Theorem 1 comes with a signaling chain
(the paper's reading, :meth:`qigraph.Violation.describe`): input :math:`a` at time
:math:`k` knows output :math:`c` at time :math:`h`; that output was moved by input
:math:`d` at time :math:`h-g-1` (:math:`\Delta_g(c, d) = 1`); input :math:`d` then knew
output :math:`b` at time :math:`j`; so input :math:`a` could infer something about
:math:`y_j^b` through its own earlier decisions, yet it does not know :math:`y_j^b`.

On the time-expanded graph (:mod:`qigraph.graph`) the chain is the path

.. math::

    (\mathrm y, b, j) \xrightarrow{\text{information}} (\mathrm u, d, h-g-1)
    \xrightarrow{\text{plant},\ \Delta_g} (\mathrm y, c, h)
    \xrightarrow{\text{information}} (\mathrm u, a, k)

without the direct information edge :math:`(\mathrm y, b, j) \to (\mathrm u, a, k)`.
The QI closure's added entries (:func:`qigraph.closure`) are the information that
would restore convexity.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .nearest import _patterns, close_stacked
from .plant import NUMERIC_RTOL, Plant
from .qi import _product_table
from .report import Violation, plural
from .structure import InformationStructure

__all__ = ["Chain", "Explanation", "explain", "WITNESS", "ENTRY"]

Node = tuple[str, int, int]
"""A node of the time-expanded graph: ``("y", b, t)`` or ``("u", a, t)``."""


@dataclass(frozen=True)
class Chain:
    """One violated entry with the chain that forces it.

    Attributes
    ----------
    violation : Violation
    path : tuple of Node
        The four nodes ``("y", b, j), ("u", d, h-g-1), ("y", c, h), ("u", a, k)`` of the
        information-plant-information path in :func:`qigraph.time_expanded_graph`.
    missing : tuple of Node
        The absent direct edge ``(("y", b, j), ("u", a, k))``.
    """

    violation: Violation
    path: tuple[Node, Node, Node, Node]
    missing: tuple[Node, Node]

    @classmethod
    def of(cls, v: Violation) -> Chain:
        """The chain of a violation.

        Examples
        --------
        >>> Chain.of(Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)).path
        (('y', 2, 0), ('u', 0, 1), ('y', 1, 2), ('u', 0, 2))
        """
        path = (("y", v.b, v.j), ("u", v.d, v.l), ("y", v.c, v.h), ("u", v.a, v.k))
        return cls(v, path, (path[0], path[3]))

    def path_text(self, *, time_varying: bool = False) -> str:
        """The path with its edge kinds, and the missing edge.

        Examples
        --------
        >>> print(Chain.of(Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)).path_text())
        ('y', 2, 0) -information-> ('u', 0, 1) -plant, Delta_0-> ('y', 1, 2) -information-> ('u', 0, 2); no edge ('y', 2, 0) -> ('u', 0, 2)
        """
        y0, u1, y2, u3 = self.path
        delta = self.violation.pattern(time_varying=time_varying)
        return (f"{y0} -information-> {u1} -plant, {delta}-> {y2} "
                f"-information-> {u3}; no edge {self.missing[0]} -> {self.missing[1]}")

    def to_dict(self, *, time_varying: bool = False) -> dict:
        """JSON: the violation, the chain in words, the path and the missing edge."""
        return {"violation": self.violation.to_dict(),
                "chain": self.violation.describe(time_varying=time_varying),
                "path": [list(node) for node in self.path],
                "missing_edge": [list(node) for node in self.missing]}


WITNESS = np.dtype([(name, np.int32) for name in "khgjacdb"])
"""One violation per record, the fields of :class:`qigraph.Violation`."""

ENTRY = np.dtype([(name, np.int32) for name in "kjab"])
"""One entry :math:`S_{k,j}(a, b)` per record."""


@dataclass(frozen=True, eq=False, repr=False)
class Explanation:
    r"""The result of :func:`explain`.

    The violations are kept as one structured array and turned into :class:`Chain`
    objects only when asked for (``chains``, ``blocks()``, ``to_dict()``; ``text()`` builds
    only the chains it prints): a structure with a million violated entries is explained
    in seconds, and its summary printed without building them all.

    Attributes
    ----------
    qi : bool
    method, arithmetic : str
        Of the check that found the violations.
    witnesses : numpy.ndarray of :data:`WITNESS`
        One record ``(k, h, g, j, a, c, d, b)`` per violated entry :math:`(k, j, a, b)`,
        sorted by entry (all of them), with the ``product`` method's witness.
    additions : numpy.ndarray of :data:`ENTRY`
        The entries ``(k, j, a, b)`` the QI closure adds to :math:`\mathbf S`, sorted.
    tolerance : float or None
        The relative tolerance of the ``numeric`` arithmetic, else None.
    time_varying : bool
        Whether the plant varies with time (the chains then name :math:`\Delta_{h,l}`).
    """

    qi: bool
    method: str
    arithmetic: str
    witnesses: np.ndarray
    additions: np.ndarray
    tolerance: float | None = None
    time_varying: bool = False

    @cached_property
    def chains(self) -> tuple[Chain, ...]:
        """One :class:`Chain` per violated entry, sorted by entry (built on first use)."""
        return tuple(Chain.of(Violation(*row)) for row in self.witnesses.tolist())

    @cached_property
    def added(self) -> tuple[tuple[int, int, int, int], ...]:
        """The entries ``(k, j, a, b)`` the QI closure adds, sorted, as tuples."""
        return tuple(self.additions.tolist())

    def _groups(self) -> list[tuple[int, int, int, int]]:
        """``(k, j, start, stop)``: the witnesses of block :math:`(k, j)` are rows
        ``start:stop``, in order."""
        w = self.witnesses
        if not w.size:
            return []
        change = np.flatnonzero((np.diff(w["k"]) != 0) | (np.diff(w["j"]) != 0)) + 1
        starts = np.concatenate([[0], change]).tolist()
        stops = starts[1:] + [w.size]
        return [(int(w["k"][a]), int(w["j"][a]), a, b)
                for a, b in zip(starts, stops, strict=True)]

    def _chains(self, start: int, stop: int) -> list[Chain]:
        return [Chain.of(Violation(*row)) for row in self.witnesses[start:stop].tolist()]

    def blocks(self) -> dict[tuple[int, int], list[Chain]]:
        """The chains grouped by the block :math:`(k, j)` of their missing entry, in order."""
        return {(k, j): self._chains(a, b) for k, j, a, b in self._groups()}

    def to_dict(self) -> dict:
        """JSON: verdict, violations grouped by block with counts, the closure's entries."""
        tolerance = {} if self.tolerance is None else {"tolerance": self.tolerance}
        return {
            "qi": self.qi, "method": self.method, "arithmetic": self.arithmetic, **tolerance,
            "violated_entries": int(self.witnesses.size),
            "blocks": [{"k": k, "j": j, "missing": len(chains),
                        "entries": [{"a": c.violation.a, "b": c.violation.b,
                                     **c.to_dict(time_varying=self.time_varying)}
                                    for c in chains]}
                       for (k, j), chains in self.blocks().items()],
            "closure_adds": [{"k": k, "j": j, "a": a, "b": b}
                             for k, j, a, b in self.additions.tolist()],
        }

    def __repr__(self) -> str:
        return (f"Explanation(qi={self.qi}, method={self.method!r}, arithmetic="
                f"{self.arithmetic!r}, violated_entries={len(self.witnesses)}, "
                f"added={len(self.additions)})")

    def __str__(self) -> str:
        """:meth:`text`, as ``qigraph explain`` prints it after the file name."""
        return self.text()

    def text(self, *, per_block: int = 3, added: int = 20) -> str:
        """The explanation in words: at most ``per_block`` chains spelled out per block and
        ``added`` entries of the closure listed (the rest counted)."""
        how = f"{self.arithmetic} arithmetic" + (
            "" if self.tolerance is None else f", rtol {self.tolerance:g}")
        if self.qi:
            return (f"QI ({how}, method {self.method}): every "
                    "information-plant-information path has its direct information edge; "
                    "nothing to explain")
        groups, tv = self._groups(), self.time_varying
        generic = (" (for generic plants with this graph; exact arithmetic may still find QI)"
                   if self.arithmetic == "structural" else "")
        lines = [f"NOT QI ({how}, method {self.method}): "
                 f"{plural(self.witnesses.size, 'violated entry', 'violated entries')} of S "
                 f"in {plural(len(groups), 'block', 'blocks')}{generic}"]
        for k, j, start, stop in groups:
            missing = stop - start
            lines.append(f"  S_{{{k},{j}}}: {plural(missing, 'missing entry', 'missing entries')}")
            for chain in self._chains(start, min(stop, start + per_block)):
                v = chain.violation
                lines.append(f"    S_{{{k},{j}}}[{v.a}, {v.b}] = 0 but "
                             f"(S_{{{k},{v.h}}} {v.pattern(time_varying=tv)} "
                             f"S_{{{v.l},{j}}})[{v.a}, {v.b}] = 1:")
                lines.append(f"      {v.describe(time_varying=tv)}")
                lines.append(f"      path: {chain.path_text(time_varying=tv)}")
            if missing > per_block:
                lines.append(f"    ... and {missing - per_block} more in this block")
        lines.append("  Information that would restore convexity (the QI closure adds "
                     f"{plural(self.additions.size, 'entry', 'entries')}):")
        for k, j, a, b in self.additions[:added].tolist():
            lines.append(f"    S_{{{k},{j}}}[{a}, {b}]: input {a} at time {k} would know "
                         f"output {b} at time {j}")
        if self.additions.size > added:
            lines.append(f"    ... and {self.additions.size - added} more")
        return "\n".join(lines)


def explain(plant: Plant, structure: InformationStructure, *, arithmetic: str = "exact",
            rtol: float | None = None) -> Explanation:
    r"""Explain the QI verdict: every violated entry's chain and the closure's additions.

    The violations are the ``product`` method's (:func:`qigraph.check` with
    ``method="product"`` lists the same ones, with the same witnesses), found for all
    entries at once; the additions are :func:`qigraph.nearest.close_stacked`'s.

    Parameters
    ----------
    plant : Plant
    structure : InformationStructure
    arithmetic : {"exact", "structural", "numeric"}
    rtol : float, optional
        Tolerance of the numeric arithmetic (default :data:`qigraph.NUMERIC_RTOL`).

    Returns
    -------
    Explanation

    Examples
    --------
    >>> import qigraph as qg
    >>> problem = qg.load("examples/not-qi-forgetting.toml")
    >>> why = explain(problem.plant, problem.structure)
    >>> why.qi, why.added
    (False, ((2, 0, 0, 2),))
    >>> why.witnesses
    array([(2, 2, 0, 0, 0, 1, 0, 2)],
          dtype=[('k', '<i4'), ('h', '<i4'), ('g', '<i4'), ('j', '<i4'), ('a', '<i4'), ('c', '<i4'), ('d', '<i4'), ('b', '<i4')])
    >>> print(why.chains[0].violation.describe())
    input 0 at time 2 knows output 1 at time 2; that output is moved by input 0 at time 1 (Delta_0[1, 0] = 1); input 0 at time 1 knew output 2 at time 0; but input 0 at time 2 does not know output 2 at time 0.
    """
    rtol = NUMERIC_RTOL if rtol is None else rtol
    deltas = _patterns(plant, structure, arithmetic=arithmetic, rtol=rtol)
    violated, table = _product_table(structure, deltas, limit=None)
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    additions = np.zeros(0, dtype=ENTRY)
    if violated:
        S = structure.stacked()
        new = close_stacked(S, deltas, horizon=N, inputs=m, outputs=p) & ~S
        additions = np.empty(int(np.count_nonzero(new)), dtype=ENTRY)
        filled = 0
        for k in range(N + 1):  # (k, j, a, b) in order: block row k with (a, j) swapped
            at = np.flatnonzero(new[k * m:(k + 1) * m].reshape(m, N + 1, p).transpose(1, 0, 2))
            j, a, b = np.unravel_index(at, (N + 1, m, p))
            for name, column in zip("kjab", (k, j, a, b), strict=True):
                additions[name][filled:filled + at.size] = column
            filled += at.size
    return Explanation(qi=not violated, method="product", arithmetic=arithmetic,
                       witnesses=np.ascontiguousarray(table, dtype=np.int32).view(WITNESS)[:, 0],
                       additions=additions,
                       tolerance=float(rtol) if arithmetic == "numeric" else None,
                       time_varying=deltas.time_varying)

