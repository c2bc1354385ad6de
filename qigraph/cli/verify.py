"""``qigraph verify CERT``: re-check a certificate independently of the checker.

Exits 0 when the certificate is valid, 1 when it is invalid (the first failed check is
printed), 2 when it cannot be read.
"""

from __future__ import annotations

import argparse

from ..errors import InvalidInputError
from . import EXIT_NO, EXIT_OK, report_error

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Register ``verify`` on the ``argparse`` subparsers ``sub``."""
    cmd = sub.add_parser("verify", help="re-check a certificate in exact arithmetic",
                         description="Re-check a qigraph-certificate/1 file from its embedded "
                                     "problem, with code independent of the checker. Exit 0 "
                                     "valid, 1 invalid, 2 unreadable.")
    cmd.add_argument("certificate", metavar="CERT", help="certificate file (JSON)")
    cmd.add_argument("--verbose", "-v", action="store_true", help="list every check")
    cmd.set_defaults(run=_verify)


def _verify(args: argparse.Namespace) -> int:
    from ..verifier import verify

    try:
        result = verify(args.certificate)
    except InvalidInputError as exc:
        return report_error(exc, path=args.certificate)
    if args.verbose:
        for check in result.checks[:-1] if not result.valid else result.checks:
            print(f"  ok: {check}")
    if result.valid:
        print(f"{args.certificate}: valid: {result.reason}")
        return EXIT_OK
    print(f"{args.certificate}: INVALID: {result.reason}")
    return EXIT_NO
