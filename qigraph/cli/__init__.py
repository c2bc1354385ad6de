"""The ``qigraph`` command line: one module per command, sharing the exit codes and the
error line.

Exit codes (DESIGN.md): 0 success (every file QI, a certificate valid, a problem solved),
1 a negative answer (not QI, a certificate invalid, a problem refused), 2 bad input: one
line on standard error names the file, the key, expected and found; never a traceback.
3 an internal error: anything unexpected (a bug, memory exhausted) is its own status,
never 1, so that a script never reads a crash as a verdict; one line on standard error
names the file, says "internal error" and gives the exception, and a command over
several files goes on with the next one.  When files end differently, the status is the
largest: 3 over 2 over 1 over 0.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence

from .. import __version__
from ..errors import InvalidInputError

__all__ = ["COMMANDS", "EXIT_BAD_INPUT", "EXIT_BROKEN_PIPE", "EXIT_INTERNAL", "EXIT_NO",
           "EXIT_OK", "add_arithmetic", "add_format", "error_line", "internal_line", "main",
           "positive", "report_error", "report_internal", "say"]

EXIT_OK, EXIT_NO, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
EXIT_BROKEN_PIPE = 128 + 13
EXIT_INTERRUPTED = 128 + 2

COMMANDS = ("check", "certify", "verify", "explain", "closure", "plot", "solve", "sweep")
"""The submodules of :mod:`qigraph.cli`, one per command, in the order ``--help`` lists them.
Each defines ``add_parser(subparsers)``, which registers the command and sets ``run``."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code.

    A reader that closes the pipe early (``qigraph check ... | head``) ends the run quietly
    with the shell's code for SIGPIPE, 141.
    """
    parser = _Parser(
        prog="qigraph",
        description="Decide whether optimal robust distributed control under an information "
                    "structure is convex (quadratic invariance, Furieri and Kamgarpour).")
    parser.add_argument("--version", action="version", version=f"qigraph {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            status = args.run(args)
        sys.stdout.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:
        print("qigraph: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - a crash must never read as a verdict
        path = getattr(args, "file", None) or getattr(args, "certificate", None) or \
            " ".join(getattr(args, "files", None) or ()) or args.command
        return report_internal(exc, path=path)
    return status


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning on the command line is one line, ``qigraph: warning: ...``, after what
    was printed so far."""
    sys.stdout.flush()
    text = str(message).removeprefix("qigraph: ")
    print(f"qigraph: warning: {text}", file=sys.stderr, flush=True)


class _Parser(argparse.ArgumentParser):
    """argparse with the one-line error of every other bad input (exit 2): the option,
    what is wrong, and where the help is."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"qigraph: error: {self.prog}: {message} "
                                  f"(see {self.prog} --help)\n")


def internal_line(exc: BaseException, *, path: str) -> str:
    """The one line for an unexpected exception while working on ``path``."""
    text = str(exc).splitlines()[0] if str(exc) else ""
    if len(text) > 200:
        text = text[:160] + f"... ({len(text)} characters)"
    return (f"qigraph: internal error: {path}: {type(exc).__name__}"
            + (f": {text}" if text else "") + " (please report it; this is not a verdict)")


def report_internal(exc: BaseException, *, path: str) -> int:
    """Print :func:`internal_line` on standard error and return :data:`EXIT_INTERNAL`."""
    print(internal_line(exc, path=path), file=sys.stderr)
    return EXIT_INTERNAL


def error_line(exc: InvalidInputError, *, path: str) -> str:
    """The one error line of ``exc`` (prefixed by ``path`` when the error names no file)."""
    return f"qigraph: error: {str(exc) if exc.source else f'{path}: {exc}'}"


def report_error(exc: InvalidInputError, *, path: str) -> int:
    """Print :func:`error_line` on standard error and return :data:`EXIT_BAD_INPUT`."""
    print(error_line(exc, path=path), file=sys.stderr)
    return EXIT_BAD_INPUT


def add_arithmetic(cmd) -> None:
    """The ``--arithmetic`` option, the same on every command."""
    from ..plant import ARITHMETICS, NUMERIC_RTOL

    cmd.add_argument("--arithmetic", default="exact", choices=list(ARITHMETICS),
                     help="how the Markov patterns Struct(C A^g B) are computed: exact "
                          "(default; rational arithmetic, cancellations are zeros), structural "
                          "(the plant's graph: QI then holds for every plant with it) or "
                          f"numeric (floats, relative tolerance {NUMERIC_RTOL:g})")


def add_format(cmd, *formats: str) -> None:
    """The ``--format`` option: ``text`` (default) and ``formats``."""
    what = {"json": "json: one JSON object per file, on one line",
            "latex": "latex: Theorem 1's inequalities and the S blocks for a paper"}
    cmd.add_argument("--format", default="text", choices=["text", *formats],
                     help="text (default): a report to read; "
                          + "; ".join(what[f] for f in formats))


def say(text: str, *, out: str) -> None:
    """Print a command's summary line: on standard output, or on standard error when the
    command's output file ``out`` is standard output (``-``), which then holds only the
    file."""
    print(text, file=sys.stderr if out == "-" else sys.stdout)


def positive(text: str) -> int:
    """``argparse`` type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, found {text!r}")
    return value

