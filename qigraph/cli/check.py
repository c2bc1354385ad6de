"""``qigraph check FILE...``: decide QI for each problem file.

Exits 0 when every file is QI, 1 when some file is not, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..errors import InvalidInputError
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



def add_parser(sub) -> None:
    """Register ``check`` on the ``argparse`` subparsers ``sub``."""
    from ..methods import METHODS
    from ..qi import MAX_VIOLATIONS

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
    add_format(check, "json", "latex")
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
    check.add_argument("--quiet", action="store_true",
                       help="no progress bar (one is shown on a terminal for the elementwise "
                            "and graph methods, which can run for minutes)")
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
    from ..progress import wanted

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
            "max_violations": args.max_violations, **options,
            "progress": args.jobs == 1 and wanted(quiet=args.quiet)}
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
        if task["format"] == "json":
            text = json.dumps({"file": path, **report.to_dict()})
        elif task["format"] == "latex":
            text = report.to_latex(problem.plant, problem.structure, source=path)
        else:
            text = report.text(source=path, plant=problem.plant, structure=problem.structure)
    except InvalidInputError as exc:
        return EXIT_BAD_INPUT, error_line(exc, path=path)
    except Exception as exc:  # noqa: BLE001 - its own status; the next file is checked
        return EXIT_INTERNAL, internal_line(exc, path=path)
    good = report.qi and (report.robust is None or report.robust.robust)
    return (EXIT_OK if good else EXIT_NO), text

