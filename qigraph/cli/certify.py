"""``qigraph certify FILE --out CERT``: write a certificate of the QI verdict.

Exits 0 when the structure is QI, 1 when it is not (the certificate then holds the
witnesses), 2 on bad input.
"""

from __future__ import annotations

import argparse

from ..errors import InvalidInputError
from . import EXIT_NO, EXIT_OK, report_error, say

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
    from ..certificates import certificate_text, certify
    from ..io import load
    from ..output import check_output, write_output
    from ..rational import show

    try:
        check_output(args.out, option="--out", inputs=[args.file])
        problem = load(args.file)
        cert = certify(problem.plant, problem.structure)
        write_output(args.out, certificate_text(cert), option="--out", inputs=[args.file])
    except InvalidInputError as exc:
        return report_error(exc, path=args.file)
    if cert["qi"]:
        say(f"{args.file}: QI; certificate {args.out}: {len(cert['markov_patterns'])} Markov "
            f"patterns and {cert['inequalities']} inequalities of Theorem 1 to recheck",
            out=args.out)
        return EXIT_OK
    w, v = cert["witness"], cert["violation"]
    value = show(w["value"], quote=False)
    say(f"{args.file}: NOT QI; certificate {args.out}: L CB L' = {value} at stacked entry "
        f"{tuple(w['entry'])} = S_{{{v['k']},{v['j']}}}[{v['a']}, {v['b']}], outside S; the "
        "Youla midpoint maps back outside S there", out=args.out)
    return EXIT_NO
