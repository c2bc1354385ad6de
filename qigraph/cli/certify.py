"""``qigraph certify FILE --out CERT``: write a certificate of the QI verdict.

Exits 0 when the structure is QI, 1 when it is not (the certificate then holds the
witnesses), 2 on bad input.
"""

from __future__ import annotations

import argparse

from ..errors import InvalidInputError
from . import EXIT_NO, EXIT_OK, report_error, report_unwritable

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Register ``certify`` on the ``argparse`` subparsers ``sub``."""
    cmd = sub.add_parser("certify", help="write a certificate that qigraph verify re-checks",
                         description="Decide QI exactly and write a qigraph-certificate/1 JSON "
                                     "file. Exit 0 if QI, 1 if not QI, 2 on bad input.")
    cmd.add_argument("file", metavar="FILE", help="problem file (TOML or JSON)")
    cmd.add_argument("--out", required=True, metavar="CERT", help="certificate to write (JSON)")
    cmd.set_defaults(run=_certify)


def _certify(args: argparse.Namespace) -> int:
    from ..certificates import certify, write_certificate
    from ..io import load

    try:
        problem = load(args.file)
        cert = certify(problem.plant, problem.structure)
    except InvalidInputError as exc:
        return report_error(exc, path=args.file)
    try:
        write_certificate(cert, args.out)
    except OSError as exc:
        return report_unwritable(exc, option="--out", path=args.out)
    if cert["qi"]:
        print(f"{args.file}: QI; certificate {args.out}: {len(cert['markov_patterns'])} Markov "
              f"patterns and {cert['inequalities']} inequalities of Theorem 1 to recheck")
        return EXIT_OK
    w, v = cert["witness"], cert["violation"]
    print(f"{args.file}: NOT QI; certificate {args.out}: L CB L' = {w['value']} at stacked "
          f"entry {tuple(w['entry'])} = S_{{{v['k']},{v['j']}}}[{v['a']}, {v['b']}], "
          f"outside S; the Youla midpoint maps back outside S there")
    return EXIT_NO
