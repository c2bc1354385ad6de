"""``qigraph closure FILE [--subset [--maximum]] --out FILE``: write the nearest QI structure.

Without ``--subset``, the QI closure (the smallest QI structure containing S); with it,
a maximal QI sub-structure (maximal, not necessarily maximum); with ``--maximum`` too, a
QI sub-structure with the most entries, by exact search (small structures only).  The output is a problem
file with the same plant (and ``[control]`` section, if any), TOML or JSON by its
extension.  Exits 0 when written, 2 on bad input.

The closure of a ``delays`` or ``time-varying-delays`` structure is written as a structure of
its class (the least QI structure containing one is one), and the summary names the delays
that had to be shortened: which links must be how fast.  Other class structures are
written as blocks, and the summary says why for ``sensing`` and ``sensing-communication``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..errors import InvalidInputError
from ..report import plural
from . import EXIT_OK, add_arithmetic, add_format, report_error, say

__all__ = ["add_parser"]

LIST_CHANGES = 10
"""The summary line names at most this many added or removed entries."""


def add_parser(sub) -> None:
    """Register ``closure`` on the ``argparse`` subparsers ``sub``."""
    cmd = sub.add_parser("closure", help="write the nearest QI structure as a problem file",
                         description="Write the QI closure of the structure (or, with --subset, "
                                     "a maximal QI sub-structure) as a problem file with the "
                                     "same plant. Exit 0 written, 2 on bad input.")
    cmd.add_argument("file", metavar="FILE", help="problem file (TOML or JSON)")
    cmd.add_argument("--subset", action="store_true",
                     help="a maximal QI sub-structure instead of the closure")
    cmd.add_argument("--maximum", action="store_true",
                     help="with --subset: a QI sub-structure with the most entries, by exact "
                          "search (structures of at most 18 entries)")
    cmd.add_argument("--drops", type=_budget, default=None, metavar="D",
                     help="events and delays structures: the least reliable receptions to "
                          "add so that every realization with at most D lost receive events "
                          "is QI (max: any number), written as reliable events")
    cmd.add_argument("--faults", type=_faults, default=0, metavar="F",
                     help="with --drops: robust to F memory faults too")
    add_arithmetic(cmd)
    add_format(cmd, "json")
    cmd.add_argument("--out", required=True, metavar="FILE",
                     help="problem file to write (.toml or .json; - for TOML on standard "
                          "output)")
    cmd.set_defaults(run=_closure)


def _closure(args: argparse.Namespace) -> int:
    from ..io import Problem, dumps, format_of, load
    from ..nearest import closure, maximal_subset, maximum_subset
    from ..output import check_output, write_output
    from ..plant import NUMERIC_RTOL

    if args.drops is not None or args.faults:
        return _robust(args)
    if args.maximum and not args.subset:
        return report_error(InvalidInputError("--maximum", expected="--subset with it",
                                              found="--maximum alone"), path=args.file)
    try:
        fmt = format_of(args.out)
        check_output(args.out, option="--out", inputs=[args.file])
        problem = load(args.file)
        build = (maximum_subset if args.maximum else maximal_subset) if args.subset else closure
        structure = build(problem.plant, problem.structure, arithmetic=args.arithmetic)
        out = Problem(problem.plant, structure, control=problem.control)
        write_output(args.out, dumps(out, format=fmt), option="--out", inputs=[args.file])
    except InvalidInputError as exc:
        return report_error(exc, path=args.file)
    before, after = int(problem.structure.stacked().sum()), int(structure.stacked().sum())
    changed = problem.structure.stacked() ^ structure.stacked()
    m, p = structure.inputs, structure.outputs
    entries = [(int(r) // m, int(s) // p, int(r) % m, int(s) % p)
               for r, s in zip(*changed.nonzero(), strict=True)]
    if args.format == "json":
        operation = ("maximum_subset" if args.maximum else "maximal_subset") if args.subset \
            else "closure"
        say(json.dumps({"file": args.file, "out": args.out, "operation": operation,
                        "arithmetic": args.arithmetic, "kind": structure.kind,
                        "entries_before": before, "entries_after": after,
                        "removed" if args.subset else "added": [list(e) for e in entries]}),
            out=args.out)
        return EXIT_OK
    names = [f"S_{{{k},{j}}}[{a}, {b}]" for k, j, a, b in entries]
    how = {"exact": "", "structural": " (structural arithmetic: QI for every plant with "
           "this graph)", "numeric": f" (numeric arithmetic, rtol {NUMERIC_RTOL:g})"}
    if args.subset:
        kind = "maximum (most entries)" if args.maximum else "maximal"
        what = (f"a {kind} QI sub-structure{how[args.arithmetic]}, "
                f"{plural(before - after, 'entry', 'entries')} removed")
    else:
        what = (f"the QI closure{how[args.arithmetic]}{_as_class(problem.structure, structure)}, "
                f"{plural(after - before, 'entry', 'entries')} added")
    if names:
        what += ": " + _listed(names)
    if structure.kind in ("delays", "time-varying-delays"):
        shortened = _shortened(problem.structure.parameters["delays"],
                               structure.parameters["delays"])
        if shortened:
            what += "; delays shortened: " + _listed(shortened)
    say(f"{args.file}: wrote {args.out}: {what}", out=args.out)
    return EXIT_OK


_FALLBACK = {
    "sensing": "as blocks (the least QI sensing structure containing it is larger in "
               "general)",
    "sensing-communication": "as blocks (the sensing-communication class has no least QI "
                             "superset in general)",
}
"""Why the closure of a class structure is written as blocks (``docs/theory.rst``,
"Closure within a class")."""


def _budget(text: str):
    from .check import _drop_budget

    return _drop_budget(text)


def _faults(text: str) -> int:
    from .check import _seed

    return _seed(text)


def _robust(args: argparse.Namespace) -> int:
    """``closure --drops D``: :func:`qigraph.drops.robust_closure` as a problem file."""
    from ..drops import robust_closure
    from ..io import Problem, dumps, format_of, load
    from ..output import check_output, write_output

    try:
        if args.drops is None:
            raise InvalidInputError("--faults", expected="--drops with it",
                                    found="--faults alone")
        if args.subset:
            raise InvalidInputError("--subset", expected="no --subset with --drops",
                                    found="both")
        fmt = format_of(args.out)
        check_output(args.out, option="--out", inputs=[args.file])
        problem = load(args.file)
        design = robust_closure(problem.plant, problem.structure, drops=args.drops,
                                faults=args.faults, arithmetic=args.arithmetic)
        write_output(args.out, dumps(Problem(problem.plant, design, control=problem.control),
                                     format=fmt), option="--out", inputs=[args.file])
    except InvalidInputError as exc:
        return report_error(exc, path=args.file)
    before = set(problem.structure.parameters.get("reliable", ()))
    added = [e for e in design.parameters["reliable"] if e not in before]
    if args.format == "json":
        say(json.dumps({"file": args.file, "out": args.out, "operation": "robust_closure",
                        "arithmetic": args.arithmetic, "drops": args.drops,
                        "faults": args.faults, "kind": design.kind,
                        "reliable_added": [list(e) for e in added]}), out=args.out)
        return EXIT_OK
    budget = ("any number of lost receptions" if args.drops == "max"
              else plural(args.drops, "lost reception", "lost receptions"))
    faults = " and " + plural(args.faults, "memory fault", "memory faults") if args.faults else ""
    names = [f"input {a} gets output {b} of time {j} at time {k}" for k, a, j, b in added]
    what = (f"{plural(len(added), 'reliable reception', 'reliable receptions')} added, the "
            f"least that keep QI with {budget}{faults}")
    say(f"{args.file}: wrote {args.out}: {what}" + (": " + _listed(names) if names else ""),
        out=args.out)
    return EXIT_OK


def _as_class(given, closed) -> str:
    if closed.kind == given.kind and given.kind != "blocks":
        return (f", as a {given.kind} structure (the least QI structure containing a "
                f"{given.kind} structure is one)")
    reason = _FALLBACK.get(given.kind)
    return f", {reason}" if reason else ""


def _shortened(before, after) -> list[str]:
    """``delays[a][b] x -> y`` (``delays[k][a][b]`` for time-varying delays) for each
    delay the closure changed."""
    old, new = np.asarray(before, dtype=float), np.asarray(after, dtype=float)
    return [f"delays{''.join(f'[{i}]' for i in index)} {_delay(old[index])} -> "
            f"{_delay(new[index])}" for index in map(tuple, np.argwhere(old != new))]


def _delay(x: float) -> str:
    return "inf" if np.isinf(x) else str(int(x))


def _listed(names: list[str]) -> str:
    return ", ".join(names[:LIST_CHANGES]) + (
        f" and {len(names) - LIST_CHANGES} more" if len(names) > LIST_CHANGES else "")
