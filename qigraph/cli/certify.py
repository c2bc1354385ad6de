"""``qigraph certify FILE... --out CERT``: write a certificate of each QI verdict.

One file: ``--out`` is the certificate (``-`` for standard output).  Several files:
``--out`` is an existing directory, and the certificate of ``NAME.toml`` is
``NAME.cert.json`` there.  Exits 0 when every structure is QI, 1 when some is not (its
certificate then holds the witnesses), 2 on bad input, 3 on an internal error; the
largest over the files.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..errors import InvalidInputError
from . import EXIT_NO, EXIT_OK, report_error, report_internal, say

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Register ``certify`` on the ``argparse`` subparsers ``sub``."""
    cmd = sub.add_parser("certify", help="write a certificate that qigraph verify re-checks",
                         description="Decide QI exactly and write a qigraph-certificate/1 JSON "
                                     "file per problem file. Exit 0 if all are QI, 1 if some "
                                     "are not, 2 on bad input.")
    cmd.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML or JSON)")
    cmd.add_argument("--out", required=True, metavar="CERT",
                     help="the certificate to write (JSON; - for standard output); with "
                          "several files, a directory that gets NAME.cert.json for each")
    cmd.set_defaults(run=_certify)


def _certify(args: argparse.Namespace) -> int:
    from ..output import check_output

    several = len(args.files) > 1
    if several and not os.path.isdir(args.out):
        return report_error(InvalidInputError(
            "--out", expected="an existing directory for the certificates of several files",
            found="no such directory" if not os.path.exists(args.out) else "a file",
            source=args.out), path=args.out)
    targets = [str(Path(args.out) / f"{Path(f).stem}.cert.json") if several else args.out
               for f in args.files]
    seen = {}
    for path, target in zip(args.files, targets, strict=True):
        if target in seen:
            return report_error(InvalidInputError(
                "--out", expected="files of distinct names, one certificate each",
                found=f"two files would both write {Path(target).name}",
                source=args.out), path=args.out)
        seen[target] = path
    try:
        for target in targets:
            check_output(target, option="--out", inputs=args.files)
    except InvalidInputError as exc:
        return report_error(exc, path=args.files[0])
    status = EXIT_OK
    for path, target in zip(args.files, targets, strict=True):
        try:
            status = max(status, _one(path, target, inputs=args.files))
        except InvalidInputError as exc:
            status = max(status, report_error(exc, path=path))
        except Exception as exc:  # noqa: BLE001 - its own status; the next file goes on
            status = max(status, report_internal(exc, path=path))
    return status


def _one(path: str, out: str, *, inputs: list[str]) -> int:
    from ..certificates import certificate_text, certify
    from ..io import load
    from ..output import write_output
    from ..rational import show

    problem = load(path)
    cert = certify(problem.plant, problem.structure)
    write_output(out, certificate_text(cert), option="--out", inputs=inputs)
    if cert["qi"]:
        say(f"{path}: QI; certificate {out}: {len(cert['markov_patterns'])} Markov "
            f"patterns and {cert['inequalities']} inequalities of Theorem 1 to recheck",
            out=out)
        return EXIT_OK
    w, v = cert["witness"], cert["violation"]
    value = show(w["value"], quote=False)
    say(f"{path}: NOT QI; certificate {out}: L CB L' = {value} at stacked entry "
        f"{tuple(w['entry'])} = S_{{{v['k']},{v['j']}}}[{v['a']}, {v['b']}], outside S; the "
        "Youla midpoint maps back outside S there", out=out)
    return EXIT_NO
