r"""Why a structure is not QI, in words and as paths: :func:`explain`.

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

import numpy as np

from .nearest import closure
from .plant import NUMERIC_RTOL, Plant
from .qi import check
from .report import Violation, plural
from .structure import InformationStructure

__all__ = ["Chain", "Explanation", "explain"]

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

    def path_text(self) -> str:
        """The path with its edge kinds, and the missing edge.

        Examples
        --------
        >>> print(Chain.of(Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)).path_text())
        ('y', 2, 0) -information-> ('u', 0, 1) -plant, Delta_0-> ('y', 1, 2) -information-> ('u', 0, 2); no edge ('y', 2, 0) -> ('u', 0, 2)
        """
        y0, u1, y2, u3 = self.path
        return (f"{y0} -information-> {u1} -plant, Delta_{self.violation.g}-> {y2} "
                f"-information-> {u3}; no edge {self.missing[0]} -> {self.missing[1]}")

    def to_dict(self) -> dict:
        """JSON: the violation, the chain in words, the path and the missing edge."""
        return {"violation": self.violation.to_dict(), "chain": self.violation.describe(),
                "path": [list(node) for node in self.path],
                "missing_edge": [list(node) for node in self.missing]}


@dataclass(frozen=True)
class Explanation:
    """The result of :func:`explain`.

    Attributes
    ----------
    qi : bool
    method, arithmetic : str
        Of the check that found the violations.
    chains : tuple of Chain
        One per violated entry :math:`(k, j, a, b)`, sorted by entry (all of them).
    added : tuple of (k, j, a, b)
        The entries the QI closure adds to :math:`\\mathbf S`, sorted.
    tolerance : float or None
        The relative tolerance of the ``numeric`` arithmetic, else None.
    """

    qi: bool
    method: str
    arithmetic: str
    chains: tuple[Chain, ...]
    added: tuple[tuple[int, int, int, int], ...]
    tolerance: float | None = None

    def blocks(self) -> dict[tuple[int, int], list[Chain]]:
        """The chains grouped by the block :math:`(k, j)` of their missing entry, in order."""
        out: dict[tuple[int, int], list[Chain]] = {}
        for chain in self.chains:
            v = chain.violation
            out.setdefault((v.k, v.j), []).append(chain)
        return out

    def to_dict(self) -> dict:
        """JSON: verdict, violations grouped by block with counts, the closure's entries."""
        tolerance = {} if self.tolerance is None else {"tolerance": self.tolerance}
        return {
            "qi": self.qi, "method": self.method, "arithmetic": self.arithmetic, **tolerance,
            "violated_entries": len(self.chains),
            "blocks": [{"k": k, "j": j, "missing": len(chains),
                        "entries": [{"a": c.violation.a, "b": c.violation.b, **c.to_dict()}
                                    for c in chains]}
                       for (k, j), chains in self.blocks().items()],
            "closure_adds": [{"k": k, "j": j, "a": a, "b": b} for k, j, a, b in self.added],
        }

    def text(self, *, per_block: int = 3, added: int = 20) -> str:
        """The explanation in words: at most ``per_block`` chains spelled out per block and
        ``added`` entries of the closure listed (the rest counted)."""
        how = f"{self.arithmetic} arithmetic" + (
            "" if self.tolerance is None else f", rtol {self.tolerance:g}")
        if self.qi:
            return (f"QI ({how}, method {self.method}): every "
                    "information-plant-information path has its direct information edge; "
                    "nothing to explain")
        groups = self.blocks()
        generic = (" (for generic plants with this graph; exact arithmetic may still find QI)"
                   if self.arithmetic == "structural" else "")
        lines = [f"NOT QI ({how}, method {self.method}): "
                 f"{plural(len(self.chains), 'violated entry', 'violated entries')} of S "
                 f"in {plural(len(groups), 'block', 'blocks')}{generic}"]
        for (k, j), chains in groups.items():
            lines.append(f"  S_{{{k},{j}}}: {plural(len(chains), 'missing entry', 'missing entries')}")
            for chain in chains[:per_block]:
                v = chain.violation
                lines.append(f"    S_{{{k},{j}}}[{v.a}, {v.b}] = 0 but "
                             f"(S_{{{k},{v.h}}} Delta_{v.g} S_{{{v.l},{j}}})[{v.a}, {v.b}] = 1:")
                lines.append(f"      {v.describe()}")
                lines.append(f"      path: {chain.path_text()}")
            if len(chains) > per_block:
                lines.append(f"    ... and {len(chains) - per_block} more in this block")
        lines.append("  Information that would restore convexity (the QI closure adds "
                     f"{plural(len(self.added), 'entry', 'entries')}):")
        for k, j, a, b in self.added[:added]:
            lines.append(f"    S_{{{k},{j}}}[{a}, {b}]: input {a} at time {k} would know "
                         f"output {b} at time {j}")
        if len(self.added) > added:
            lines.append(f"    ... and {len(self.added) - added} more")
        return "\n".join(lines)


def explain(plant: Plant, structure: InformationStructure, *, arithmetic: str = "exact",
            rtol: float | None = None) -> Explanation:
    r"""Explain the QI verdict: every violated entry's chain and the closure's additions.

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
    >>> print(why.chains[0].violation.describe())
    input 0 at time 2 knows output 1 at time 2; that output is moved by input 0 at time 1 (Delta_0[1, 0] = 1); input 0 at time 1 knew output 2 at time 0; but input 0 at time 2 does not know output 2 at time 0.
    """
    rtol = NUMERIC_RTOL if rtol is None else rtol
    # "product" lists every violated entry (a class's reduced test need not).
    report = check(plant, structure, method="product", arithmetic=arithmetic, rtol=rtol,
                   max_violations=None)
    chains = tuple(Chain.of(v) for v in report.violations)
    added: tuple[tuple[int, int, int, int], ...] = ()
    if not report.qi:
        closed = closure(plant, structure, arithmetic=arithmetic, rtol=rtol)
        m, p = structure.inputs, structure.outputs
        added = tuple((int(r) // m, int(s) // p, int(r) % m, int(s) % p) for r, s in
                      np.argwhere(closed.stacked() & ~structure.stacked()))
        added = tuple(sorted(added))
    return Explanation(qi=report.qi, method=report.method, arithmetic=report.arithmetic,
                       chains=chains, added=added, tolerance=report.tolerance)
