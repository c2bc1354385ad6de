"""The ``qigraph`` command line: one module per command, sharing the exit codes and the
error line.

Exit codes (DESIGN.md): 0 success (every file QI, a certificate valid, a problem solved),
1 a negative answer (not QI, a certificate invalid, a problem refused), 2 bad input: one
line on standard error names the file, the key, expected and found; never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from ..errors import InvalidInputError

__all__ = ["COMMANDS", "EXIT_BAD_INPUT", "EXIT_NO", "EXIT_OK", "main", "plural", "positive",
           "report_error"]

EXIT_OK, EXIT_NO, EXIT_BAD_INPUT = 0, 1, 2

COMMANDS = ("check",)
"""The submodules of :mod:`qigraph.cli`, one per command, in the order ``--help`` lists them.
Each defines ``add_parser(subparsers)``, which registers the command and sets ``run``."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code.

    Examples
    --------
    >>> main(["check", "examples/paper-example-1.toml", "--format", "json"])  # doctest: +SKIP
    0
    """
    parser = argparse.ArgumentParser(
        prog="qigraph",
        description="Decide whether optimal robust distributed control under an information "
                    "structure is convex (quadratic invariance, Furieri and Kamgarpour).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    args = parser.parse_args(argv)
    return args.run(args)


def report_error(exc: InvalidInputError, *, path: str) -> int:
    """Print ``exc`` as the one error line (prefixed by ``path`` when the error names no
    file) and return :data:`EXIT_BAD_INPUT`."""
    text = str(exc) if exc.source else f"{path}: {exc}"
    print(f"qigraph: error: {text}", file=sys.stderr)
    return EXIT_BAD_INPUT


def positive(text: str) -> int:
    """``argparse`` type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, found {text!r}")
    return value


def plural(count: int, one: str, many: str) -> str:
    """``"1 entry"``, ``"3 entries"``."""
    return f"{count} {one if count == 1 else many}"
