"""``qigraph solve FILE``: solve Problem 2 and map it back to the structured controller
(L, g).

Exits 0 when solved, 1 when refused (the structure is not QI and no ``--relax closure``
or ``--restrict subset`` was given; or the problem is infeasible or the solver failed),
2 on bad input (including a file without ``[control]``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys

import numpy as np

from ..errors import InvalidInputError
from ..report import plural
from . import EXIT_NO, EXIT_OK, positive, report_error

__all__ = ["add_parser"]

SHOW_BLOCKS = 12
"""The text report prints at most this many nonzero blocks L_{k,j} (JSON has all of L)."""


def add_parser(sub) -> None:
    """Register ``solve`` on the ``argparse`` subparsers ``sub``."""
    solve = sub.add_parser(
        "solve", help="solve Problem 2 (robust synthesis) and map it back to (L, g)",
        description="Solve the paper's Problem 2 for a problem file with a [control] section "
                    "and print the structured controller u = L y + g. Exit 0 if solved, 1 if "
                    "refused (not QI, infeasible), 2 on bad input.")
    solve.add_argument("file", metavar="FILE", help="a problem file (TOML or JSON) with [control]")
    solve.add_argument("--format", default="text", choices=["text", "json"])
    solve.add_argument("--plot", metavar="FILE", help="write the state and input tubes (PNG, "
                       "PDF, SVG: by the suffix)")
    solve.add_argument("--solver", default="CLARABEL", metavar="NAME",
                       help="a cvxpy solver (default CLARABEL)")
    how = solve.add_mutually_exclusive_group()
    how.add_argument("--relax", choices=["closure"],
                     help="for a structure that is not QI: solve in its QI closure (a lower "
                          "bound on the cost)")
    how.add_argument("--restrict", choices=["subset"],
                     help="for a structure that is not QI: solve in a maximal QI "
                          "sub-structure (a feasible structured controller)")
    solve.add_argument("--samples", type=positive, default=1000, metavar="N",
                       help="disturbance sequences simulated in closed loop (default 1000), "
                            "besides every vertex when there are few")
    solve.add_argument("--seed", type=_seed, default=0,
                       help="seed of the sampling, an integer >= 0 (default 0)")
    solve.set_defaults(run=_solve)


def _solve(args: argparse.Namespace) -> int:
    from ..io import load
    from ..synthesis import NotQIError, solve

    path = args.file
    try:
        problem = load(path)
        if problem.control is None:
            raise InvalidInputError("control", expected="a [control] section (x0, constraints, "
                                    "disturbance) for qigraph solve", found="nothing (missing)",
                                    source=path)
        with _solver_output_to_stderr():
            result = solve(problem, solver=args.solver, relax=args.relax or args.restrict,
                           samples=args.samples, rng=args.seed)
    except NotQIError as exc:
        if args.format == "json":
            print(json.dumps({"file": path, "status": "not_qi", **exc.report.to_dict()}))
        else:
            print(f"{path}: refused: {exc}")
            print("  use --relax closure (a lower bound) or --restrict subset (a feasible "
                  "controller in a QI sub-structure)")
        return EXIT_NO
    except InvalidInputError as exc:
        return report_error(exc, path=path)
    if args.plot and result.solved:
        from ..synthesis.plot import plot_tubes

        try:
            plot_tubes(problem, result, path=args.plot, samples=args.samples, rng=args.seed)
        except InvalidInputError as exc:
            return report_error(exc, path=path)
    if args.format == "json":
        print(json.dumps({"file": path, **result.to_dict()}))
    else:
        print(_text(path, problem, result))
    if args.plot and not result.solved:
        print(f"  no plot written: no controller ({result.status})")
    return EXIT_OK if result.solved else EXIT_NO


def _seed(text: str) -> int:
    """``argparse`` type: an integer >= 0 (numpy's seeds)."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {text!r}")
    return value


@contextlib.contextmanager
def _solver_output_to_stderr():
    """Send what solvers print on file descriptor 1 (HiGHS prints a banner from C++ on
    every solve, whatever cvxpy's ``verbose``) to descriptor 2: standard output is the
    report, and ``--format json`` must stay one JSON object."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no descriptor 1: nothing to protect
        saved = None
    if saved is None:
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _text(path: str, problem, result) -> str:
    from ..synthesis import FEASIBILITY_TOL

    N = result.structure.horizon
    m, p = problem.plant.m, problem.plant.p
    if not result.solved:
        lines = [f"{path}: {result.status} (solver {result.solver}): no controller"]
        if result.solver_message:
            lines.append(f"  the solver says: {result.solver_message}")
        if result.infeasible:
            lines.append(f"  {plural(len(result.infeasible), 'constraint', 'constraints')} "
                         "cannot hold for every disturbance (least total violation):")
            lines += [f"    {r.label}: violated by {r.violation:.4g}" for r in result.infeasible]
        return "\n".join(lines)
    lines = [f"{path}: {result.status}, cost {result.cost:.6g}"]
    S0, S = problem.structure.stacked(), result.structure.stacked()
    if result.relaxation == "closure":
        added = int((S & ~S0).sum())
        lines.append(f"  NOT QI: solved in the QI closure ({plural(added, 'entry', 'entries')} "
                     "added), so the cost is a LOWER BOUND and L may use information outside "
                     "the structure")
    elif result.relaxation == "subset":
        removed = int((S0 & ~S).sum())
        lines.append(f"  NOT QI: solved in a maximal QI sub-structure "
                     f"({plural(removed, 'entry', 'entries')} removed): a feasible structured "
                     "controller, possibly suboptimal")
    else:
        lines.append("  the structure is QI (exact arithmetic), so this is the global optimum "
                     "over affine output feedback in the structure")
    lines.append(f"  {result.variables} decision variables ({int(S.sum())} free entries of Q), "
                 f"solver {result.solver}")
    sl = result.slack
    over = f"{plural(sl.samples, 'sampled sequence', 'sampled sequences')} (seed {sl.seed})"
    if sl.vertices:
        over += f" and all {sl.vertices} vertices of W^{N}"
    holds = ("every constraint holds" if sl.worst >= -FEASIBILITY_TOL
             else "a constraint is VIOLATED") + f" (tolerance {FEASIBILITY_TOL:g})"
    lines.append(f"  worst slack: {result.margin:.3g} programmed, {sl.worst:.3g} in closed loop "
                 f"over {over}: {holds}")
    tol = f"tolerance {result.sparsity_tolerance:g} relative"
    verdict = "ok" if result.sparsity_ok else "EXCEEDED"
    name = {"closure": "the closure", "subset": "the sub-structure"}.get(result.relaxation, "S")
    lines.append(f"  L in Sparse({name}): max |L| outside it before zeroing "
                 f"{result.sparsity_residual:.3g} ({tol}): {verdict}")
    blocks = [(k, j) for k in range(N) for j in range(k + 1)
              if np.any(result.L[k * m:(k + 1) * m, j * p:(j + 1) * p])]
    count = plural(len(blocks), "nonzero block", "nonzero blocks")
    lines.append(f"  u_k = sum_j L_(k,j) y_j + g_k: {count}"
                 + (f", the first {SHOW_BLOCKS}" if len(blocks) > SHOW_BLOCKS else ""))
    for k, j in blocks[:SHOW_BLOCKS]:
        block = result.L[k * m:(k + 1) * m, j * p:(j + 1) * p]
        lines.append(f"    L_({k},{j}) = {_matrix(block)}")
    for k in range(N):
        lines.append(f"    g_{k} = {_matrix(result.g[k * m:(k + 1) * m][None, :])}")
    return "\n".join(lines)


def _matrix(M: np.ndarray) -> str:
    rows = ["[" + ", ".join(f"{x:.4g}" if x else "0" for x in row) + "]" for row in M]
    return rows[0] if len(rows) == 1 else "[" + ", ".join(rows) + "]"
