"""``qigraph plot FILE --out PICTURE [--graph]``: draw the information structure (the S
blocks with the violated entries in red, :func:`qigraph.plot.structure`) or, with
``--graph``, the time-expanded graph with the first violation's signaling chain
(:func:`qigraph.plot.graph`).

The picture's format is its suffix (``.png``, ``.pdf``, ``.svg``); the path is checked
before any work.  Exits 0 when written, 2 on bad input.
"""

from __future__ import annotations

import argparse

from ..errors import InvalidInputError
from . import EXIT_OK, add_arithmetic, report_error, say

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Register ``plot`` on the ``argparse`` subparsers ``sub``."""
    from ..plot import FIGURE_SUFFIXES

    suffixes = ", ".join(FIGURE_SUFFIXES)
    cmd = sub.add_parser("plot", help="draw the S blocks (or the time-expanded graph) with "
                                      "the violations marked",
                         description="Draw the information structure: the blocks S_{k,j} on a "
                                     "k x j grid with the violated entries in red, or with "
                                     "--graph the time-expanded graph with the first "
                                     "violation's signaling chain. Exit 0 written, 2 on bad "
                                     "input.")
    cmd.add_argument("file", metavar="FILE", help="problem file (TOML or JSON)")
    cmd.add_argument("--out", required=True, metavar="PICTURE",
                     help=f"picture to write, its format by suffix ({suffixes})")
    cmd.add_argument("--graph", action="store_true",
                     help="draw the time-expanded graph (time on the x axis) instead of the "
                          "S blocks")
    add_arithmetic(cmd)
    cmd.set_defaults(run=_plot)


def _plot(args: argparse.Namespace) -> int:
    from ..io import load
    from ..output import check_output
    from ..plot import figure_suffix, graph, structure, write_figure
    from ..qi import check

    try:
        figure_suffix(args.out, option="--out")
        check_output(args.out, option="--out", inputs=[args.file])
        problem = load(args.file)
        report = check(problem.plant, problem.structure, arithmetic=args.arithmetic,
                       max_violations=1 if args.graph else None)
        draw = graph if args.graph else structure
        fig = draw(problem.plant, problem.structure, report=report,
                   arithmetic=args.arithmetic, source=args.file)
        write_figure(fig, args.out, option="--out", inputs=[args.file])
    except InvalidInputError as exc:
        return report_error(exc, path=args.file)
    what = "the time-expanded graph" if args.graph else "the S blocks"
    verdict = "QI" if report.qi else f"NOT QI, {report.violated_entries} violated"
    say(f"{args.file}: wrote {args.out}: {what} ({verdict})", out=args.out)
    return EXIT_OK
