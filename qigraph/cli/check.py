"""``qigraph check FILE...``: decide QI for each problem file.

Exits 0 when every file is QI, 1 when some file is not, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json

from ..errors import InvalidInputError
from ..rational import show
from ..report import plural
from . import EXIT_NO, EXIT_OK, add_arithmetic, add_format, positive, report_error, report_internal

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


def _check(args: argparse.Namespace) -> int:
    from ..io import load
    from ..qi import check

    status = EXIT_OK
    options = {}
    if args.method == "sampling":
        options = {"rng": args.seed, "samples": args.samples}
    elif args.seed is not None or args.samples is not None:
        return report_error(InvalidInputError(
            "--seed" if args.seed is not None else "--samples",
            expected="only with --method sampling", found=f"--method {args.method}"),
            path=args.files[0])
    for path in args.files:
        try:
            problem = load(path)
            report = check(problem.plant, problem.structure, method=args.method,
                           arithmetic=args.arithmetic, max_violations=args.max_violations,
                           **options)
            text = (json.dumps({"file": path, **report.to_dict()}) if args.format == "json"
                    else _text(path, problem, report, arithmetic=args.arithmetic))
        except InvalidInputError as exc:
            status = max(status, report_error(exc, path=path))
            continue
        except Exception as exc:  # noqa: BLE001 - its own status; the next file is checked
            status = max(status, report_internal(exc, path=path))
            continue
        if not report.qi:
            status = max(status, EXIT_NO)
        print(text, flush=True)
    return status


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
