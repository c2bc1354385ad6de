"""``qigraph solve FILE``: solve Problem 2 and map it back to the structured controller
(L, g).

Exits 0 when solved and verified (status optimal, every constraint holding in the
simulated closed loop, L in its structure); 1 when refused (the structure is not QI and
no ``--relax``, ``--restrict`` or ``--bracket`` was given), infeasible, stopped by the
solver or the time limit, inaccurate, or when a check fails; 2 on bad input (including
a file without ``[control]``).  Output paths (``--plot``, ``--out``) are checked before
the solve and written atomically.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys

from ..errors import InvalidInputError
from ..limits import MAX_SAMPLES
from . import EXIT_NO, EXIT_OK, report_error

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Register ``solve`` on the ``argparse`` subparsers ``sub``."""
    solve = sub.add_parser(
        "solve", help="solve Problem 2 (robust synthesis) and map it back to (L, g)",
        description="Solve the paper's Problem 2 for a problem file with a [control] section "
                    "and print the structured controller u = L y + g. Exit 0 if solved and "
                    "verified, 1 if refused (not QI, infeasible, inaccurate, time limit, a "
                    "check failed), 2 on bad input.")
    solve.add_argument("file", metavar="FILE", help="a problem file (TOML or JSON) with [control]")
    solve.add_argument("--format", default="text", choices=["text", "json"],
                       help="the report: text (default) or one JSON object")
    solve.add_argument("--plot", metavar="FILE", help="write the state and input tubes "
                       "(.png, .pdf or .svg)")
    solve.add_argument("--out", metavar="FILE", help="write the controller's per-time gains "
                       "L[k, j], g[k] (.npz for numpy, .mat for MATLAB)")
    solve.add_argument("--solver", default="CLARABEL", metavar="NAME",
                       help="a cvxpy solver (default CLARABEL)")
    solve.add_argument("--solver-option", action="append", default=[], metavar="KEY=VALUE",
                       type=_option, help="passed to the solver (repeatable; VALUE is read as "
                       "an integer, a number, true/false, or else text)")
    solve.add_argument("--time-limit", type=_seconds, metavar="SECONDS",
                       help="stop the solver after this many seconds (reported as such)")
    solve.add_argument("--verbose", action="store_true", help="print the solver's log (on "
                       "standard error)")
    solve.add_argument("--quiet", action="store_true", help="no progress bar")
    how = solve.add_mutually_exclusive_group()
    how.add_argument("--relax", choices=["closure"],
                     help="for a structure that is not QI: solve in its QI closure (a lower "
                          "bound on the cost)")
    how.add_argument("--restrict", choices=["subset", "sparsity-invariance"],
                     help="for a structure that is not QI: solve in a maximal QI "
                          "sub-structure, or in the sparsity-invariance restriction "
                          "(a feasible structured controller)")
    how.add_argument("--bracket", action="store_true",
                     help="for a structure that is not QI: solve all three and print the "
                          "bracket around its optimum")
    solve.add_argument("--samples", type=_samples, default=1000, metavar="N",
                       help="disturbance sequences simulated in closed loop (default 1000, at "
                            f"most {MAX_SAMPLES}), besides every vertex when there are few")
    solve.add_argument("--seed", type=_seed, default=0,
                       help="seed of the sampling, an integer >= 0 (default 0)")
    solve.set_defaults(run=_solve)


def _solve(args: argparse.Namespace) -> int:
    from ..io import load
    from ..output import check_output, write_output
    from ..progress import wanted
    from ..synthesis import NotQIError, solve

    path = args.file
    try:
        if args.plot:
            from ..plot import figure_suffix

            figure_suffix(args.plot)
            check_output(args.plot, option="--plot", inputs=[path])
        if args.out:
            from ..synthesis.export import export_suffix

            export_suffix(args.out)
            check_output(args.out, option="--out", inputs=[path])
        problem = load(path)
        if problem.control is None:
            raise InvalidInputError("control", expected="a [control] section (x0, constraints, "
                                    "disturbance) for qigraph solve", found="nothing (missing)",
                                    source=path)
        options = dict(solver=args.solver, samples=args.samples, rng=args.seed,
                       time_limit=args.time_limit, solver_options=dict(args.solver_option),
                       verbose=args.verbose, progress=wanted(quiet=args.quiet))
        with _solver_output_to_stderr():
            if args.bracket:
                from ..synthesis.bracket import bracket

                outcome = bracket(problem, **options)
            else:
                outcome = solve(problem, relax=args.relax, restrict=args.restrict, **options)
    except NotQIError as exc:
        if args.format == "json":
            print(json.dumps({"file": path, "status": "not_qi", **exc.report.to_dict()}))
        else:
            print(f"{path}: refused: {exc}")
            print("  use --relax closure (a lower bound), --restrict subset or --restrict "
                  "sparsity-invariance (feasible controllers in the structure), or --bracket "
                  "(all three)")
        return EXIT_NO
    except InvalidInputError as exc:
        return report_error(exc, path=path)
    if args.bracket:
        results = list(outcome.results.values())
        main = outcome.results.get("plain") or min(
            (r for r in results[1:] if r.verified), key=lambda r: r.cost, default=results[1])
        ok = all(r.verified for r in results)
    else:
        main, ok = outcome, outcome.verified
    written = []
    try:
        if args.plot and main.solved:
            from ..plot import tubes, write_figure

            write_figure(tubes(main, samples=max(args.samples, 1), rng=args.seed, source=path),
                         args.plot, inputs=[path])
            written.append(f"  wrote {args.plot}: the closed-loop tubes")
        if args.out and main.solved:
            from ..synthesis.export import controller_bytes, export_suffix

            write_output(args.out, controller_bytes(main, suffix=export_suffix(args.out)),
                         option="--out", inputs=[path])
            written.append(f"  wrote {args.out}: the controller's gains"
                           + ("" if main.verified else " (NOT verified: see above)"))
    except InvalidInputError as exc:
        return report_error(exc, path=path)
    if args.format == "json":
        print(json.dumps({"file": path, **outcome.to_dict()}))
    else:
        print(outcome.summary(source=path))
        for line in written:
            print(line)
        for option, value in (("plot", args.plot), ("out", args.out)):
            if value and not main.solved:
                print(f"  no {option} written: no controller ({main.status})")
    return EXIT_OK if ok else EXIT_NO


def _seed(text: str) -> int:
    """``argparse`` type: an integer >= 0 (numpy's seeds)."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {text!r}")
    return value


def _samples(text: str) -> int:
    """``argparse`` type: an integer from 0 to :data:`~qigraph.limits.MAX_SAMPLES`."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not 0 <= value <= MAX_SAMPLES:
        shown = text if len(text) <= 30 else text[:27] + "..."
        raise argparse.ArgumentTypeError(f"expected an integer from 0 to {MAX_SAMPLES} "
                                         f"(qigraph.limits.MAX_SAMPLES), found {shown!r}")
    return value


def _seconds(text: str) -> float:
    """``argparse`` type: a number of seconds > 0."""
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is None or not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a number of seconds > 0, found {text!r}")
    return value


def _option(text: str) -> tuple[str, object]:
    """``argparse`` type: ``KEY=VALUE``, the value an int, a float, a bool or text."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE with KEY an option name, "
                                         f"found {text!r}")
    raw = raw.strip()
    value: object = raw
    if raw.lower() in ("true", "false"):
        value = raw.lower() == "true"
    else:
        for kind in (int, float):
            try:
                value = kind(raw)
                break
            except ValueError:
                continue
    return key, value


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
