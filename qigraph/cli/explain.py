"""``qigraph explain FILE``: each violation's signaling chain in words, grouped by block,
with its path in the time-expanded graph and the information that would restore convexity.

Exits 0 when the structure is QI, 1 when it is not, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json

from ..errors import InvalidInputError
from . import EXIT_NO, EXIT_OK, add_arithmetic, add_format, positive, report_error

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Register ``explain`` on the ``argparse`` subparsers ``sub``."""
    cmd = sub.add_parser("explain", help="each violation's signaling chain in words",
                         description="Explain why a structure is not QI: the signaling chain "
                                     "of each violated entry, grouped by block, its path in the "
                                     "time-expanded graph, and the entries the QI closure adds. "
                                     "Exit 0 if QI, 1 if not QI, 2 on bad input.")
    cmd.add_argument("file", metavar="FILE", help="problem file (TOML or JSON)")
    add_format(cmd, "json")
    add_arithmetic(cmd)
    cmd.add_argument("--per-block", type=positive, default=3, metavar="N",
                     help="chains spelled out per block in text (all are counted; default 3)")
    cmd.set_defaults(run=_explain)


def _explain(args: argparse.Namespace) -> int:
    from ..explanation import explain
    from ..io import load

    try:
        problem = load(args.file)
        why = explain(problem.plant, problem.structure, arithmetic=args.arithmetic)
    except InvalidInputError as exc:
        return report_error(exc, path=args.file)
    if args.format == "json":
        print(json.dumps({"file": args.file, **why.to_dict()}))
    else:
        print(f"{args.file}: {why.text(per_block=args.per_block)}")
    return EXIT_OK if why.qi else EXIT_NO
