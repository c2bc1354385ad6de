"""The ``qigraph`` command line.

Exit codes (DESIGN.md): ``check`` exits 0 when every file is QI, 1 when some file is
not, 2 on bad input (an error line names the file, the key, expected and found).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from .errors import InvalidInputError

__all__ = ["main"]

LIST_INEQUALITIES = 12
"""The text report lists Theorem 1's inequalities one by one when there are this few."""

LIST_VIOLATIONS = 20
"""The text report spells out at most this many violations (JSON lists them all)."""

EXIT_OK, EXIT_NOT_QI, EXIT_BAD_INPUT = 0, 1, 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    return args.run(args)


def _parser() -> argparse.ArgumentParser:
    from .plant import ARITHMETICS
    from .qi import MAX_VIOLATIONS, METHODS

    parser = argparse.ArgumentParser(
        prog="qigraph",
        description="Decide whether optimal robust distributed control under an information "
                    "structure is convex (quadratic invariance, Furieri and Kamgarpour).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    check = sub.add_parser("check", help="decide QI for each problem file",
                           description="Decide QI for each problem file. Exit 0 if all are QI, "
                                       "1 if some are not, 2 on bad input.")
    check.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML or JSON)")
    check.add_argument("--method", default="auto", choices=["auto", *METHODS])
    check.add_argument("--arithmetic", default="exact", choices=list(ARITHMETICS))
    check.add_argument("--format", default="text", choices=["text", "json"])
    check.add_argument("--max-violations", type=_positive, default=MAX_VIOLATIONS, metavar="N",
                       help=f"violations to list per file, all counted (default {MAX_VIOLATIONS})")
    check.set_defaults(run=_check)
    return parser


def _check(args: argparse.Namespace) -> int:
    from .io import load
    from .qi import check

    status = EXIT_OK
    for path in args.files:
        try:
            problem = load(path)
            report = check(problem.plant, problem.structure, method=args.method,
                           arithmetic=args.arithmetic, max_violations=args.max_violations)
        except InvalidInputError as exc:
            text = str(exc) if exc.source else f"{path}: {exc}"
            print(f"qigraph: error: {text}", file=sys.stderr)
            status = EXIT_BAD_INPUT
            continue
        if not report.qi and status == EXIT_OK:
            status = EXIT_NOT_QI
        if args.format == "json":
            print(json.dumps({"file": path, **report.to_dict()}))
        else:
            print(_text(path, problem, report, arithmetic=args.arithmetic))
    return status


def _text(path: str, problem, report, *, arithmetic: str) -> str:
    from .qi import theorem_inequalities

    verdict = "QI" if report.qi else "NOT QI"
    if report.arithmetic == "structural":
        meaning = ("for every plant with this graph, convex design is possible" if report.qi
                   else "for generic plants with this graph; exact arithmetic may still find QI")
    else:
        meaning = ("convex design is possible (Problem 2 is convex)" if report.qi
                   else "Problem 2 is not convex")
    lines = [f"{path}: {verdict} with respect to CB: {meaning}"]
    tol = f", rtol {report.tolerance:g}" if report.tolerance is not None else ""
    lines.append(f"  method {report.method}, {report.arithmetic} arithmetic{tol}, "
                 f"{_plural(report.inequalities, *_UNITS[report.method])} examined")
    listed = theorem_inequalities(problem.plant, problem.structure, arithmetic=arithmetic,
                                  rtol=report.tolerance or 0.0) \
        if _theorem_count(problem.structure.horizon) <= LIST_INEQUALITIES else []
    if listed:
        lines.append(f"  Theorem 1's {_plural(len(listed), 'inequality', 'inequalities')}:")
        lines += [f"    {q}   {'holds' if q.holds else 'VIOLATED'}" for q in listed]
    if not report.qi:
        shown = report.violations[:LIST_VIOLATIONS]
        lines.append(f"  {_plural(report.violated_entries, 'violated entry', 'violated entries')}"
                     " of S"
                     + (f"; the first {len(shown)}:" if len(shown) < report.violated_entries
                        else ":"))
        for v in shown:
            lines.append(f"    {v.inequality} fails at S_{{{v.k},{v.j}}}[{v.a}, {v.b}] "
                         "(" + ", ".join(f"{key}={val}" for key, val in v.to_dict().items()) + ")")
            lines.append(f"      {v.describe()}")
    return "\n".join(lines)


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, found {text!r}")
    return value


def _plural(count: int, one: str, many: str) -> str:
    return f"{count} {one if count == 1 else many}"


def _theorem_count(N: int) -> int:
    return sum((k - j) * (k - j + 1) // 2 for k in range(1, N) for j in range(k))


_UNITS = {
    "theorem": ("block inequality of Theorem 1", "block inequalities of Theorem 1"),
    "product": ("block inequality Phi_{k,j} <= S_{k,j}", "block inequalities Phi_{k,j} <= S_{k,j}"),
    "elementwise": ("scalar condition", "scalar conditions"),
    "graph": ("information-plant-information path", "information-plant-information paths"),
    "corollary": ("inequality of the class's reduced test",
                  "inequalities of the class's reduced test"),
}
"""What ``QIReport.inequalities`` counts, by method (singular, plural)."""
