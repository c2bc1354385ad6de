"""``qigraph sweep FILE --out RESULTS``: decide every architecture of a family, and find
the cheapest QI ones.

FILE is a problem file whose ``[structure]`` is a ``delays`` structure (the base
architecture) with a ``[sweep]`` section that varies it (per-entry delay options,
candidate links, sensors and actuators, and their costs:
:meth:`qigraph.sweep.DelayFamily.from_tree`, ``docs/sweeps.rst``).  The command prints
the counts, writes every verdict to RESULTS, and with ``--cheapest K`` lists the K QI
architectures of least total cost.  Exits 0 when done, 2 on bad input (the file, an
option, an unreachable ``--scheduler``), 3 when the sweep cannot finish (worker
processes keep dying: the finished chunks are kept, and the same command resumes).

Results (``docs/sweeps.rst``, "Result files"):

* ``.npz``: ``qi``, one bool per architecture, and ``sweep``, a JSON text (the header);
* ``.jsonl`` (or ``-``, standard output): the header on the first line, then one line
  per architecture: ``{"index", "qi", "cost", "options", "links", "sensors",
  "actuators", "delays"}``.

The header is ``{"format": "qigraph-sweep/1", "file", "architectures", "qi",
"horizon", "method", "arithmetic", "family", "problem"}``: ``family`` is the family's
description (:meth:`~qigraph.sweep.DelayFamily.describe`) and ``problem`` the base
problem's tree.

**Resuming.**  While it runs, the sweep saves each finished chunk in ``RESULTS.chunks/``
(:mod:`qigraph.sweep.checkpoint`), with a manifest holding a hash of the inputs; a rerun
with the same ``--out`` decides only the chunks missing there, and a changed input
starts over.  The directory is removed once RESULTS is written.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from fractions import Fraction

import numpy as np

from ..errors import InvalidInputError
from ..limits import MAX_SWEEP_LINES, MAX_SWEEP_LISTED, SCHEDULER_TIMEOUT
from . import EXIT_INTERNAL, EXIT_OK, add_arithmetic, positive, report_error, say

__all__ = ["add_parser", "cheapest_lines", "connect", "describe_choice", "header", "jsonl_lines",
           "npz_bytes"]

FORMATS = (".npz", ".jsonl")
"""The extensions of ``--out`` (``-`` writes JSON lines to standard output)."""


def add_parser(sub) -> None:
    """Register ``sweep`` on the ``argparse`` subparsers ``sub``."""
    from ..qi import deciding_methods

    cmd = sub.add_parser("sweep", help="decide every architecture of a family; the cheapest QI",
                         description="Decide every architecture of the [sweep] family of a "
                                     "delay structure, write the verdicts, and list the QI "
                                     "architectures of least cost. Exit 0 done, 2 on bad "
                                     "input, 3 if the sweep cannot finish (rerun to resume).")
    cmd.add_argument("file", metavar="FILE", help="problem file (TOML or JSON) with [sweep]")
    cmd.add_argument("--out", required=True, metavar="RESULTS",
                     help="results: .npz (a bool per architecture) or .jsonl (a line per "
                          "architecture; - for standard output); a rerun with the same "
                          "--out resumes")
    where = cmd.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive, metavar="N",
                       help="local worker processes (default: the CPU count)")
    where.add_argument("--scheduler", metavar="ADDR",
                       help="run on this Dask scheduler (tcp://host:8786) instead; needs "
                            "pip install 'qigraph[distributed]'")
    cmd.add_argument("--cheapest", type=positive, nargs="?", const=1, metavar="K",
                     help="list the K QI architectures of least total cost (default 1, at "
                          f"most {MAX_SWEEP_LISTED})")
    cmd.add_argument("--method", default="auto", choices=["auto", *deciding_methods()],
                     help="auto (default) and corollary: Corollary D, vectorised; another "
                          "method builds and decides each structure (slow: to cross-check)")
    add_arithmetic(cmd)
    cmd.add_argument("--quiet", action="store_true", help="no progress bar")
    cmd.set_defaults(run=_sweep)


def _sweep(args: argparse.Namespace) -> int:
    from ..progress import wanted
    from ..sweep import SweepError, run

    client = None
    try:
        problem, family = _read(args)
        if args.scheduler is not None:
            client = connect(args.scheduler)
        checkpoint = None if args.out == "-" else args.out + ".chunks"
        N = problem.structure.horizon
        try:
            result = run(problem.plant, family, horizon=N, method=args.method,
                         arithmetic=args.arithmetic, workers=args.workers, client=client,
                         progress=wanted(quiet=args.quiet), checkpoint=checkpoint)
        except SweepError as exc:
            print(f"qigraph: sweep stopped: {args.file}: {exc}", file=sys.stderr)
            return EXIT_INTERNAL
        top = header(args, problem, family, result.qi)
        from ..output import write_output

        data = npz_bytes(top, result.qi) if args.out.endswith(".npz") else \
            "".join(jsonl_lines(top, family, result.qi))
        write_output(args.out, data, option="--out", inputs=[args.file])
    except InvalidInputError as exc:
        return report_error(exc, path=args.file)
    finally:
        if client is not None:
            client.close()
    if result.checkpoint is not None:
        result.checkpoint.remove()
    K, count = len(family), int(result.qi.sum())
    method = "Corollary D" if args.method in ("auto", "corollary") else f"method {args.method}"
    lines = [f"{args.file}: {_many(K, 'architecture')}: {count:,} QI, {K - count:,} not QI "
             f"(horizon {N}, {method}, {args.arithmetic} arithmetic); wrote {args.out}"]
    if result.resumed or result.discarded:
        lines.append(f"resumed {result.resumed} of {_many(result.chunks, 'chunk')} from "
                     f"{checkpoint}" + (f" ({_many(result.discarded, 'stale chunk')} of "
                                        "other inputs discarded)" if result.discarded else ""))
    if args.cheapest:
        lines += cheapest_lines(family, result.qi, count=args.cheapest)
    say("\n".join(lines), out=args.out)
    return EXIT_OK


def _read(args):
    from ..io import load_sections
    from ..output import check_output
    from ..sweep import DelayFamily

    if args.out != "-" and not args.out.endswith(FORMATS):
        raise InvalidInputError("--out", expected="a .npz or .jsonl file (or - for JSON lines "
                                "on standard output)", found=repr(args.out), source=args.out)
    check_output(args.out, option="--out", inputs=[args.file])
    if args.cheapest is not None and args.cheapest > MAX_SWEEP_LISTED:
        raise InvalidInputError("--cheapest", expected=f"an integer <= {MAX_SWEEP_LISTED} "
                                "(qigraph.limits.MAX_SWEEP_LISTED)", found=str(args.cheapest),
                                source=args.file)
    problem, extra = load_sections(args.file, sections=("sweep",))
    if "sweep" not in extra:
        raise InvalidInputError("sweep", expected="a [sweep] section describing the family",
                                found="nothing (missing)", source=args.file)
    if problem.structure.kind != "delays":
        raise InvalidInputError("structure.type", expected="delays (the base architecture "
                                "that [sweep] varies)", found=repr(problem.structure.kind),
                                source=args.file)
    try:
        family = DelayFamily.from_tree(extra["sweep"],
                                       base=problem.structure.parameters["delays"])
    except InvalidInputError as exc:
        raise exc.within(source=args.file) from None
    if not args.out.endswith(".npz") and len(family) > MAX_SWEEP_LINES:
        raise InvalidInputError("--out", expected=f"at most {MAX_SWEEP_LINES} architectures "
                                "for JSON lines (qigraph.limits.MAX_SWEEP_LINES; write .npz)",
                                found=f"{len(family)} architectures", source=args.out)
    return problem, family


def connect(address: str):
    """A Dask ``distributed.Client`` of the scheduler at ``address``, or an
    :class:`InvalidInputError` (naming ``--scheduler`` and the address) within about
    :data:`qigraph.limits.SCHEDULER_TIMEOUT` seconds: the address is first tried with a
    plain connection (a refused port fails at once), then with Dask's handshake, so that
    a port that is not a scheduler fails too, before a client is made."""
    import asyncio
    import re
    import socket

    def fail(found: str) -> InvalidInputError:
        return InvalidInputError("--scheduler", expected="a reachable Dask scheduler "
                                 "(tcp://host:port)", found=f"{address}: {found}")

    try:
        from distributed import Client
        from distributed.comm import connect as dask_connect
    except ImportError:
        raise InvalidInputError("--scheduler", expected="the distributed extra (pip install "
                                "'qigraph[distributed]')", found="no module distributed"
                                ) from None
    match = re.fullmatch(r"(?:(tcp|tls|ws|wss)://)?\[?([^\[\]/]+?)\]?:(\d{1,5})", address)
    if match is None:
        raise fail("not an address of the form tcp://host:port")
    host, port = match[2], int(match[3])
    if match[1] in (None, "tcp"):
        try:
            socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT).close()
        except OSError as exc:
            raise fail(exc.strerror or str(exc) or type(exc).__name__) from None

    async def handshake() -> None:
        comm = await dask_connect(address, timeout=SCHEDULER_TIMEOUT)
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(handshake(), SCHEDULER_TIMEOUT + 1))
    except (OSError, TimeoutError, ValueError, EOFError) as exc:
        raise fail(f"no Dask scheduler answered within {SCHEDULER_TIMEOUT:g} s "
                   f"({type(exc).__name__})") from None
    return Client(address, timeout=SCHEDULER_TIMEOUT, set_as_default=False)


# -- results ------------------------------------------------------------------------------

def header(args, problem, family, qi: np.ndarray) -> dict:
    """The header of the result files (the module docstring)."""
    from ..sweep import FORMAT

    return {"format": FORMAT, "file": args.file, "architectures": len(family),
            "qi": int(qi.sum()), "horizon": problem.structure.horizon,
            "method": "corollary" if args.method == "auto" else args.method,
            "arithmetic": args.arithmetic, "family": family.describe(),
            "problem": problem.to_dict()}


def npz_bytes(top: dict, qi: np.ndarray) -> bytes:
    """The ``.npz`` file: ``qi`` (bool, K) and ``sweep`` (the header, a JSON text)."""
    buffer = io.BytesIO()
    np.savez_compressed(buffer, qi=np.asarray(qi, dtype=bool), sweep=np.array(json.dumps(top)))
    return buffer.getvalue()


LINES_CHUNK = 1 << 14


def jsonl_lines(top: dict, family, qi: np.ndarray):
    """The ``.jsonl`` file, line by line: the header, then one object per architecture."""
    from ..rational import format_rational

    yield json.dumps(top) + "\n"
    for start in range(0, len(family), LINES_CHUNK):
        stop = min(start + LINES_CHUNK, len(family))
        costs, denominator = family.costs_scaled(np.arange(start, stop))
        delays = family.delays(start, stop)
        for i in range(start, stop):
            line = {"index": i, "qi": bool(qi[i]),
                    "cost": format_rational(Fraction(int(costs[i - start]), denominator)),
                    **family.choice(i), "delays": _rows(delays[i - start])}
            yield json.dumps(line) + "\n"


def _rows(d: np.ndarray) -> list[list]:
    return [["inf" if np.isinf(x) else int(x) for x in row] for row in d.tolist()]


def cheapest_lines(family, qi: np.ndarray, *, count: int) -> list[str]:
    """The ``--cheapest`` listing: the ``count`` QI architectures of least exact cost
    (ties by index), each with its choices in words."""
    index = np.flatnonzero(qi)
    if index.size == 0:
        return ["no QI architecture: none to list"]
    costs, denominator = family.costs_scaled(index)
    order = np.lexsort((index, costs)) if costs.dtype != object else \
        np.array(sorted(range(index.size), key=lambda i: (costs[i], index[i])))
    least = costs[order[0]]
    ties = int((costs == least).sum())
    lines = [f"cheapest QI architectures: least cost {_cost(least, denominator)}, "
             f"{_many(ties, 'architecture')} at that cost"]
    for i in order[:count]:
        lines.append(f"  #{int(index[i])}  cost {_cost(costs[i], denominator)}: "
                     f"{describe_choice(family, int(index[i]))}")
    return lines


def _many(count: int, noun: str) -> str:
    return f"{count:,} {noun}{'' if count == 1 else 's'}"


def _cost(scaled, denominator: int) -> str:
    c = Fraction(int(scaled), denominator)
    return str(c.numerator) if c.denominator == 1 else f"{c.numerator}/{c.denominator}"


def describe_choice(family, index: int) -> str:
    """Architecture ``index``'s choices in words: ``d[1][6] = 1; links 0->1 (delay 3);
    sensors y6; actuators u0``, or ``the base architecture``."""
    choice = family.choice(index)
    parts = []
    if family.options:
        parts.append(", ".join(f"d[{o.input}][{o.output}] = {x}"
                               for o, x in zip(family.options, choice["options"], strict=True)))
    if family.links:
        links = [family.links[i] for i in choice["links"]]
        parts.append("links " + (", ".join(
            f"{x.source if x.source is not None else f'y{x.output}'}->{x.to} "
            f"(delay {'inf' if x.delay == float('inf') else x.delay})" for x in links)
            if links else "none"))
    if family.sensors:
        parts.append("sensors " + (", ".join(f"y{b}" for b in choice["sensors"]) or "none"))
    if family.actuators:
        parts.append("actuators " + (", ".join(f"u{a}" for a in choice["actuators"])
                                     or "none"))
    return "; ".join(parts) or "the base architecture"
