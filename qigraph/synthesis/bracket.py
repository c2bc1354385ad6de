r"""The bracket around the optimum of a structure that is not QI.

For a structure :math:`\mathbf S` that is not QI, Problem 1's optimum over affine output
feedback in :math:`\mathrm{Sparse}(\mathbf S)` is a non-convex problem's.  Three convex
programs bound it:

* the **QI closure** :math:`\bar{\mathbf S} \ge \mathbf S` (more information): its
  optimum is a **lower bound**;
* a **maximal QI sub-structure** :math:`\underline{\mathbf S} \le \mathbf S`, and
* the **sparsity-invariance restriction** (:mod:`~qigraph.synthesis.invariance`):
  each gives a controller in :math:`\mathrm{Sparse}(\mathbf S)`, so its cost is an
  **upper bound**; the smaller of the two is the tighter.

.. math::

    J(\bar{\mathbf S}) \le J^\star(\mathbf S) \le
    \min\{J(\underline{\mathbf S}),\ J_{\mathrm{SI}}(\mathbf S)\}.

A bound counts only when its solve is verified (:attr:`Synthesis.verified`).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Bracket", "bracket", "PARTS", "EQUAL_RTOL"]

PARTS = (("closure", "relax", "closure"), ("subset", "restrict", "subset"),
         ("sparsity-invariance", "restrict", "sparsity-invariance"))
"""The three programs: (name, the keyword of :func:`~qigraph.synthesis.solve`, its value)."""

EQUAL_RTOL = 1e-6
"""Two upper bounds within this relative difference (of :math:`\\max(1, |J|)`) are equal."""


@dataclass(frozen=True, eq=False)
class Bracket:
    r"""The three solves of :func:`bracket`, or the one plain solve of a QI structure.

    Attributes
    ----------
    qi : bool
        The structure is QI: ``results`` holds one solve, ``"plain"``, its global optimum.
    results : dict of str to Synthesis
        ``"closure"``, ``"subset"``, ``"sparsity-invariance"`` (or ``"plain"``).
    """

    qi: bool
    results: dict

    @property
    def lower(self) -> float | None:
        """The verified lower bound (the closure's cost), or None."""
        r = self.results.get("plain") or self.results["closure"]
        return r.cost if r.verified else None

    @property
    def upper(self) -> float | None:
        """The smallest verified upper bound (a feasible controller's cost), or None."""
        if self.qi:
            return self.lower
        costs = [self.results[k].cost for k in ("subset", "sparsity-invariance")
                 if self.results[k].verified]
        return min(costs) if costs else None

    @property
    def tighter(self) -> str | None:
        """Which restriction gives the smaller verified upper bound: ``"subset"``,
        ``"sparsity-invariance"`` or ``"equal"``; None when neither is verified or the
        structure is QI."""
        if self.qi:
            return None
        a, b = (self.results[k] for k in ("subset", "sparsity-invariance"))
        if not (a.verified or b.verified):
            return None
        if a.verified and b.verified:
            if abs(a.cost - b.cost) <= EQUAL_RTOL * max(1.0, abs(a.cost), abs(b.cost)):
                return "equal"
            return "subset" if a.cost < b.cost else "sparsity-invariance"
        return "subset" if a.verified else "sparsity-invariance"

    def summary(self, *, source: str | None = None) -> str:
        """The text of ``qigraph solve --bracket``."""
        where = source or "problem"
        if self.qi:
            r = self.results["plain"]
            return (f"{where}: the structure is QI, so there is nothing to bracket: it was "
                    "solved as it is\n" + r.summary(source=source))
        lines = [f"{where}: NOT QI: the structure's optimum over affine output feedback is "
                 "bracketed by three convex programs"]
        words = {"closure": "QI closure (lower bound)",
                 "subset": "maximal QI sub-structure (feasible: upper bound)",
                 "sparsity-invariance": "sparsity invariance (feasible: upper bound)"}
        for name, _, _ in PARTS:
            r = self.results[name]
            if r.solved:
                state = "verified" if r.verified else f"{r.status}, NOT verified"
                lines.append(f"  {words[name]}: cost {r.cost:.6g} ({state})")
            else:
                lines.append(f"  {words[name]}: {r.status}, no controller")
        low, high = self.lower, self.upper
        if low is not None and high is not None:
            gap = high - low
            lines.append(f"  bracket: {low:.6g} <= optimum <= {high:.6g} (gap {gap:.3g}); "
                         + {"equal": "both restrictions give the same bound",
                            "subset": "the sub-structure is the tighter restriction",
                            "sparsity-invariance": "sparsity invariance is the tighter "
                                                   "restriction"}[self.tighter])
        else:
            lines.append("  bracket: incomplete (a bound is missing or not verified)")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready: the bounds and every solve's object."""
        return {"qi": self.qi, "lower": self.lower, "upper": self.upper,
                "tighter": self.tighter,
                "results": {k: r.to_dict() for k, r in self.results.items()}}


def bracket(problem, **options) -> Bracket:
    r"""Solve ``problem`` in its QI closure, a maximal QI sub-structure and the
    sparsity-invariance restriction (or once, plainly, when the structure is QI).

    ``options`` are :func:`~qigraph.synthesis.solve`'s, but for ``relax`` and
    ``restrict``.

    Examples
    --------
    >>> import qigraph as qg
    >>> b = bracket(qg.load("examples/synthesis-expected-cost.toml"), samples=10, rng=0)
    >>> b.qi, b.lower <= b.upper, b.tighter
    (False, True, 'subset')
    """
    from ..errors import InvalidInputError
    from ..qi import check
    from .problem import _check_arguments, solve

    for key in ("relax", "restrict"):
        if key in options:
            raise InvalidInputError(key, expected="no relax or restrict (bracket solves all "
                                    "three)", found=repr(options[key])[:40])
    probe = {k: options[k] for k in ("solver", "samples", "rng", "all_vertices", "time_limit",
                                     "solver_options", "verbose", "progress") if k in options}
    defaults = dict(solver="CLARABEL", samples=1000, rng=None, all_vertices=True,
                    time_limit=None, solver_options=None, verbose=False, progress=False)
    _check_arguments(problem, relax=None, restrict=None, **{**defaults, **probe})
    if check(problem.plant, problem.structure, arithmetic="exact").qi:
        return Bracket(qi=True, results={"plain": solve(problem, **options)})
    results = {name: solve(problem, **{key: value}, **options) for name, key, value in PARTS}
    return Bracket(qi=False, results=results)
