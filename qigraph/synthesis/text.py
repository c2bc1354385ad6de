"""The text report of a :class:`~qigraph.synthesis.Synthesis`: what ``qigraph solve``
prints and :meth:`Synthesis.summary` returns.

It says what the solve is worth and no more: "the global optimum" only for a verified
solve of a QI structure (status ``optimal``, the closed loop keeping every constraint,
:math:`\\mathbf L` in its structure); an inaccurate solve, a solver's warning or a
failed check is named as such on its own line.
"""

from __future__ import annotations

import numpy as np

from ..report import plural

__all__ = ["summary", "matrix_text", "SHOW_BLOCKS"]

SHOW_BLOCKS = 12
"""The text report prints at most this many nonzero blocks L_{k,j} (JSON has all of L)."""


def matrix_text(M: np.ndarray, *, tolerance: float = 0.0) -> str:
    """A small matrix in one line, entries of magnitude at most ``tolerance`` as 0.

    Examples
    --------
    >>> matrix_text(np.array([[1.0, 1e-17], [0.25, -2.0]]), tolerance=1e-9)
    '[[1, 0], [0.25, -2]]'
    """
    rows = ["[" + ", ".join(f"{x:.4g}" if abs(x) > tolerance else "0" for x in row) + "]"
            for row in np.atleast_2d(M)]
    return rows[0] if len(rows) == 1 else "[" + ", ".join(rows) + "]"


def _headline(result, where: str) -> list[str]:
    if not result.solved:
        line = f"{where}: {result.status} (solver {result.solver}): no controller"
        if result.time_limit_reached:
            line += f": the time limit of {result.time_limit:g} s was reached"
        return [line]
    if result.verified:
        return [f"{where}: optimal, cost {result.cost:.6g}"]
    if result.status == "optimal_inaccurate":
        return [f"{where}: optimal_inaccurate, cost {result.cost:.6g}: INACCURATE, the solver "
                f"stopped short of its tolerances; the controller is approximate and NOT "
                f"certified optimal"]
    return [f"{where}: {result.status}, cost {result.cost:.6g}, but the checks below FAILED: "
            "NOT a verified controller"]


def _structure_line(result) -> str:
    given, S = result.problem.structure.stacked(), result.structure.stacked()
    if result.relaxation == "closure":
        added = int((S & ~given).sum())
        return (f"  NOT QI: solved in the QI closure ({plural(added, 'entry', 'entries')} "
                "added), so the cost is a LOWER BOUND and L may use information outside the "
                "structure")
    if result.restriction == "subset":
        removed = int((given & ~S).sum())
        return (f"  NOT QI: solved in a maximal QI sub-structure "
                f"({plural(removed, 'entry', 'entries')} removed): a feasible structured "
                "controller, possibly suboptimal (an upper bound on the structure's optimum)")
    if result.restriction == "sparsity-invariance":
        return ("  NOT QI: solved in the sparsity-invariance restriction (Q in Sparse(S), "
                "CB Q in Sparse(R), R = [S_:,i <= S_:,j]): a feasible structured controller, "
                "possibly suboptimal (an upper bound on the structure's optimum)")
    if result.verified:
        return ("  the structure is QI (exact arithmetic), so this is the global optimum over "
                "affine output feedback in the structure")
    return ("  the structure is QI (exact arithmetic), but this solve is not verified, so it "
            "is NOT claimed to be the global optimum")


def summary(result, *, source: str | None = None) -> str:
    """The text report of ``result`` (see the module's text), headed by ``source``."""
    from .problem import DISPLAY_TOL, FEASIBILITY_TOL

    where = source or "problem"
    lines = _headline(result, where)
    if result.note:
        lines.append(f"  note: {result.note}")
    lines += [f"  solver warning: {w}" for w in result.warnings]
    if not result.solved:
        if result.solver_message:
            lines.append(f"  the solver says: {result.solver_message}")
        if result.infeasible:
            lines.append(f"  {plural(len(result.infeasible), 'constraint', 'constraints')} "
                         "cannot hold for every disturbance (least total violation):")
            lines += [f"    {r.label}: violated by {r.violation:.4g}" for r in result.infeasible]
        return "\n".join(lines)
    plant = result.problem.plant
    N, m, p = result.structure.horizon, plant.m, plant.p
    lines.append(_structure_line(result))
    counts = result.counts
    lines.append(f"  {result.variables} variables ({counts.get('free entries', 0)} free entries "
                 f"of Q), solver {result.solver}")
    inside, every = counts.get("robust rows"), counts.get("all robust rows")
    if inside is not None and every is not None and inside < every:
        lines.append(f"  row generation: {inside} of {every} robust rows in the program "
                     f"({plural(result.rounds, 'round', 'rounds')}); every other row holds at "
                     "the solution in the worst case (the margin below), so this is the "
                     "optimum with all of them")
    e = result.expected
    if e is not None:
        lines.append(f"  expected cost E[J]: {result.cost:.6g} programmed, {e.value:.6g} for "
                     f"(L, g) in closed loop (impulse responses), sampled mean {e.mean:.6g} "
                     f"+- {e.standard_error:.2g} over {e.samples} sequences w_k ~ N(0, "
                     f"covariance); disturbance-free part J = {e.nominal:.6g}")
    else:
        lines.append(f"  cost of (L, g) in closed loop: {result.nominal_cost:.6g} (disturbance-"
                     "free trajectory, simulated)")
    sl = result.slack
    over = f"{plural(sl.samples, 'sampled sequence', 'sampled sequences')} (seed {sl.seed})"
    if sl.vertices:
        over += f" and all {sl.vertices} vertices of W^{N}"
    holds = ("every constraint holds" if min(sl.worst, result.margin) >= -FEASIBILITY_TOL
             else "a constraint is VIOLATED") + f" (tolerance {FEASIBILITY_TOL:g})"
    lines.append(f"  worst slack: {result.margin:.3g} programmed, {sl.worst:.3g} in closed loop "
                 f"over {over}: {holds}")
    tol = f"tolerance {result.sparsity_tolerance:g} relative"
    verdict = "ok" if result.sparsity_ok else "EXCEEDED"
    name = {"closure": "the closure", "subset": "the sub-structure"}.get(
        result.relaxation or result.restriction, "S")
    lines.append(f"  L in Sparse({name}): max |L| outside it before zeroing "
                 f"{result.sparsity_residual:.3g} ({tol}): {verdict}")
    scale = DISPLAY_TOL * max(1.0, float(np.abs(result.L).max()))
    blocks = [(k, j) for k in range(N) for j in range(k + 1)
              if (np.abs(result.L[k * m:(k + 1) * m, j * p:(j + 1) * p]) > scale).any()]
    count = plural(len(blocks), "nonzero block", "nonzero blocks")
    lines.append(f"  u_k = sum_j L_{{k,j}} y_j + g_k: {count}"
                 + (f", the first {SHOW_BLOCKS}" if len(blocks) > SHOW_BLOCKS else "")
                 + f" (entries below {DISPLAY_TOL:g} relative shown as 0)")
    for k, j in blocks[:SHOW_BLOCKS]:
        block = result.L[k * m:(k + 1) * m, j * p:(j + 1) * p]
        lines.append(f"    L_{{{k},{j}}} = {matrix_text(block, tolerance=scale)}")
    gscale = DISPLAY_TOL * max(1.0, float(np.abs(result.g).max()))
    for k in range(min(N, SHOW_BLOCKS)):
        lines.append(f"    g_{k} = {matrix_text(result.g[k * m:(k + 1) * m][None, :], tolerance=gscale)}")
    if N > SHOW_BLOCKS:
        lines.append(f"    ... g_{SHOW_BLOCKS} to g_{N - 1} in --format json or --out")
    return "\n".join(lines)
