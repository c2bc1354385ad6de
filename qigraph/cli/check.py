"""``qigraph check FILE...``: decide QI for each problem file.

Exits 0 when every file is QI, 1 when some file is not, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..errors import InvalidInputError
from ..rational import show
from ..report import plural
from . import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    EXIT_NO,
    EXIT_OK,
    add_arithmetic,
    add_format,
    error_line,
    internal_line,
    positive,
    report_error,
)

__all__ = ["add_parser"]

LIST_INEQUALITIES = 12
"""The text report lists Theorem 1's inequalities one by one when there are this few."""

LIST_VIOLATIONS = 20
"""The text report spells out at most this many violations (JSON lists them all)."""


def add_parser(sub) -> None:
    """Register ``check`` on the ``argparse`` subparsers ``sub``."""
    from ..qi import MAX_VIOLATIONS, METHODS

    check = sub.add_parser("check", help="decide QI for each problem file",
                           description="Decide QI for each problem file. Exit 0 if all are QI, "
                                       "1 if some are not, 2 on bad input.")
    check.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML or JSON)")
    check.add_argument("--method", default="auto", choices=["auto", *METHODS],
                       help="how QI is decided (default auto: the structure class's reduced "
                            "test where there is one, else the stacked product test); every "
                            "method gives the same verdict (sampling: with a stated error "
                            "probability)")
    add_arithmetic(check)
    add_format(check, "json")
    check.add_argument("--max-violations", type=positive, default=MAX_VIOLATIONS, metavar="N",
                       help=f"violations to list per file, all counted (default {MAX_VIOLATIONS})")
    check.add_argument("--seed", type=_seed, default=None, metavar="N",
                       help="sampling: the seed (default: fresh; the report gives the one used)")
    check.add_argument("--samples", type=positive, default=None, metavar="N",
                       help="sampling: pairs L, L' to draw at most (default 1)")
    check.add_argument("--drops", type=_drop_budget, default=None, metavar="D",
                       help="events and delays structures: also decide whether every "
                            "realization with at most D lost receive events is QI (max: any "
                            "number; the report gives the margin); exit 1 if not")
    check.add_argument("--faults", type=_seed, default=0, metavar="F",
                       help="with --drops: at most F memory faults (unplanned forgets) too")
    check.add_argument("--jobs", type=positive, default=1, metavar="N",
                       help="check the files in N worker processes (default 1); the reports "
                            "keep the order of the files")
    check.set_defaults(run=_check)


def _seed(text: str) -> int:
    """``argparse`` type: an integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {text!r}")
    return value


def _drop_budget(text: str) -> int | str:
    """``argparse`` type: an integer >= 0, or ``max``."""
    if text == "max":
        return text
    try:
        return _seed(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"expected an integer >= 0 or max, found {text!r}") from None


def _check(args: argparse.Namespace) -> int:
    options = {}
    if args.faults and args.drops is None:
        return report_error(InvalidInputError("--faults", expected="--drops with it",
                                              found="--faults alone"), path=args.files[0])
    if args.drops is not None:
        options = {"drops": args.drops, "faults": args.faults}
    if args.method == "sampling":
        options |= {"rng": args.seed, "samples": args.samples}
    elif args.seed is not None or args.samples is not None:
        return report_error(InvalidInputError(
            "--seed" if args.seed is not None else "--samples",
            expected="only with --method sampling", found=f"--method {args.method}"),
            path=args.files[0])
    task = {"method": args.method, "arithmetic": args.arithmetic, "format": args.format,
            "max_violations": args.max_violations, **options}
    status = EXIT_OK
    for code, text in _outcomes(args.files, task, jobs=args.jobs):
        status = max(status, code)
        print(text, file=sys.stderr if code >= EXIT_BAD_INPUT else sys.stdout, flush=True)
    return status


def _outcomes(paths: list[str], task: dict, *, jobs: int):
    """``(status, line)`` for each file, in the order of ``paths``: checked here one after
    the other, or by ``jobs`` worker processes."""
    if jobs == 1 or len(paths) == 1:
        yield from (_one(path, task) for path in paths)
        return
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    with ProcessPoolExecutor(max_workers=min(jobs, len(paths))) as pool:
        futures = [pool.submit(_one, path, task) for path in paths]
        for path, future in zip(paths, futures, strict=True):
            try:
                yield future.result()
            except BrokenProcessPool as exc:  # a worker died (killed, out of memory)
                yield EXIT_INTERNAL, internal_line(exc, path=path)


def _one(path: str, task: dict) -> tuple[int, str]:
    """Check one file: ``(status, the line or report to print)``; never raises."""
    from ..io import load
    from ..qi import check

    options = {k: v for k, v in task.items() if k != "format"}
    try:
        problem = load(path)
        report = check(problem.plant, problem.structure, **options)
        text = (json.dumps({"file": path, **report.to_dict()}) if task["format"] == "json"
                else _text(path, problem, report, arithmetic=task["arithmetic"]))
    except InvalidInputError as exc:
        return EXIT_BAD_INPUT, error_line(exc, path=path)
    except Exception as exc:  # noqa: BLE001 - its own status; the next file is checked
        return EXIT_INTERNAL, internal_line(exc, path=path)
    good = report.qi and (report.robust is None or report.robust.robust)
    return (EXIT_OK if good else EXIT_NO), text


def _text(path: str, problem, report, *, arithmetic: str) -> str:
    from ..qi import theorem_inequalities

    verdict = "QI" if report.qi else "NOT QI"
    if report.arithmetic == "structural":
        meaning = ("for every plant with this graph, convex design is possible" if report.qi
                   else "for generic plants with this graph; exact arithmetic may still find QI")
    else:
        meaning = ("convex design is possible (Problem 2 is convex)" if report.qi
                   else "Problem 2 is not convex")
    if report.method == "sampling":
        meaning = (f"no counterexample in {plural(report.samples, 'sample', 'samples')}; "
                   f"were it not QI, that would have probability <= "
                   f"{show(report.miss_probability)} (Schwartz-Zippel)" if report.qi
                   else "a sampled L, L' in Sparse(S) has L CB L' outside it: "
                        "Problem 2 is not convex")
        verdict = "QI (probably)" if report.qi else verdict
    lines = [f"{path}: {verdict} with respect to CB: {meaning}"]
    if report.seed is not None:
        lines.append(f"  seed {report.seed} (--seed {report.seed} replays it)")
    tol = f", rtol {report.tolerance:g}" if report.tolerance is not None else ""
    lines.append(f"  method {report.method}, {report.arithmetic} arithmetic{tol}, "
                 f"{plural(report.inequalities, *_UNITS[report.method])} examined")
    listed = []  # sampling reports only what its sample showed
    if _theorem_count(problem.structure.horizon) <= LIST_INEQUALITIES and \
            report.method != "sampling":
        listed = theorem_inequalities(problem.plant, problem.structure, arithmetic=arithmetic,
                                      rtol=report.tolerance or 0.0)
    if listed:
        lines.append(f"  Theorem 1's {plural(len(listed), 'inequality', 'inequalities')}:")
        lines += [f"    {q}   {'holds' if q.holds else 'VIOLATED'}" for q in listed]
    if report.witness is not None:
        w = report.witness
        lines.append(f"  witness: L with {plural(len(w.L), 'entry', 'entries')}, L' with "
                     f"{plural(len(w.Lprime), 'entry', 'entries')}; (L CB L')[{w.entry[0]}, "
                     f"{w.entry[1]}] = {show(w.value)} where S is 0 (--format json lists them)")
    for condition in report.conditions or ():
        lines.append(f"  if {condition.describe()}")
    if not report.qi:
        shown = report.violations[:LIST_VIOLATIONS]
        lines.append(f"  {plural(report.violated_entries, 'violated entry', 'violated entries')}"
                     " of S"
                     + (f"; the first {len(shown)}:" if len(shown) < report.violated_entries
                        else ":"))
        for v in shown:
            lines.append(f"    {v.inequality} fails at S_{{{v.k},{v.j}}}[{v.a}, {v.b}] "
                         "(" + ", ".join(f"{key}={val}" for key, val in v.to_dict().items()) + ")")
            lines.append(f"      {v.describe()}")
    if report.robust is not None:
        lines.append(report.robust.describe())
    return "\n".join(lines)


def _theorem_count(N: int) -> int:
    return sum((k - j) * (k - j + 1) // 2 for k in range(1, N) for j in range(k))


_UNITS = {
    "theorem": ("block inequality of Theorem 1", "block inequalities of Theorem 1"),
    "product": ("block inequality Phi_{k,j} <= S_{k,j}", "block inequalities Phi_{k,j} <= S_{k,j}"),
    "elementwise": ("scalar condition", "scalar conditions"),
    "graph": ("information-plant-information path", "information-plant-information paths"),
    "corollary": ("inequality of the class's reduced test",
                  "inequalities of the class's reduced test"),
    "sampling": ("sampled pair L, L'", "sampled pairs L, L'"),
    "symbolic": ("block inequality of Theorem 1 on the generic patterns",
                 "block inequalities of Theorem 1 on the generic patterns"),
}
"""What ``QIReport.inequalities`` counts, by method (singular, plural)."""
