"""Benchmark ``qigraph check`` of class structures at long horizons, end to end.

The cases of the structure-classes issue, each a problem file written by ``qg.dump`` and
checked by ``qigraph check FILE --format json`` in a fresh process (start-up, reading, the
method ``auto`` chose, the JSON line), timed with its peak resident memory:

* ``sensing``, 1 x 1 plant (A = B = C = 1), S = 1, N = 10,000;
* ``delays``, the same plant, delay 2, N = 10,000;
* ``delays``, a 10 x 10 chain (x_i driven by x_{i-1} and x_i, B = C = I), input a knows
  output b from |a - b| steps on, N = 2,000;
* ``events``, the 1 x 1 plant, y_k measured at every k and forgotten three steps later,
  N = 20,000 (not QI: the method is ``product`` on the bit-packed S).

The baseline, measured in the same run on the same structures: the dense path, which
is what ``auto`` did for these classes before the registry kept class structures bit-packed
and lazy: the structure's dense stacked matrix (numpy bools) made into a ``blocks``
structure and checked with ``method="product"``, on the same file in a fresh process
(so both include start-up and reading); it is stopped at ``--budget`` seconds.  Each
figure is the best of two runs (the machine is shared).

Run: ``python benchmarks/long_horizons.py`` (``--quick``: horizons a tenth as long).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import qigraph as qg

_MEASURE = (
    "import resource, subprocess, sys, time\n"
    "t = time.perf_counter()\n"
    "done = subprocess.run(sys.argv[1:], capture_output=True, text=True)\n"
    "t = time.perf_counter() - t\n"
    "rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss\n"
    "print(t, rss, done.returncode)\n"
    "print(done.stdout, end='')\n")


def one_by_one() -> qg.Plant:
    return qg.Plant([[1]], [[1]])


def chain(m: int) -> qg.Plant:
    A = np.eye(m, dtype=int) + np.eye(m, k=-1, dtype=int)
    return qg.Plant(A, np.eye(m, dtype=int))


def cases(scale: float) -> list[tuple[str, qg.Plant, qg.InformationStructure]]:
    N1, N2, N3 = (max(10, int(scale * N)) for N in (10_000, 2_000, 20_000))
    m = 10
    forgetting = qg.events(horizon=N3, inputs=1, outputs=1,
                           measure=[(k, 0, 0) for k in range(N3)],
                           forget=[(k, 0, k - 3, 0) for k in range(3, N3)])
    return [
        (f"sensing 1x1, N = {N1:,}", one_by_one(), qg.sensing([[1]], horizon=N1)),
        (f"delays 1x1, N = {N1:,}", one_by_one(), qg.delays([[2]], horizon=N1)),
        (f"delays 10x10 chain, N = {N2:,}", chain(m),
         qg.delays([[abs(a - b) for b in range(m)] for a in range(m)], horizon=N2)),
        (f"events 1x1, N = {N3:,}", one_by_one(), forgetting),
    ]


def command(path: str) -> tuple[float, float, dict]:
    """``qigraph check PATH --format json`` in a fresh process: seconds, peak MB, JSON."""
    out = subprocess.run([sys.executable, "-c", _MEASURE, sys.executable, "-m", "qigraph",
                          "check", path, "--format", "json"],
                         capture_output=True, text=True, check=True)
    head, body = out.stdout.split("\n", 1)
    seconds, rss, status = head.split()
    if int(status) not in (0, 1):
        raise RuntimeError(f"qigraph check {path} exited {status}")
    return float(seconds), int(rss) / 1024, json.loads(body)


_DENSE = (
    "import sys, numpy as np, qigraph as qg\n"
    "problem = qg.load(sys.argv[1])\n"
    "st = problem.structure\n"
    "S = np.ascontiguousarray(st.stacked())\n"
    "blocks = qg.InformationStructure.from_stacked(S, horizon=st.horizon, inputs=st.inputs,"
    " outputs=st.outputs)\n"
    "print(qg.check(problem.plant, blocks, method='product').qi)\n")


def dense(path: str, *, budget: float) -> tuple[float | None, bool | None]:
    """The dense path on the same file in a fresh process: seconds and verdict, or
    (None, None) past ``budget`` seconds."""
    t = time.perf_counter()
    try:
        out = subprocess.run([sys.executable, "-c", _DENSE, path], capture_output=True,
                             text=True, check=True, timeout=budget)
    except subprocess.TimeoutExpired:
        return None, None
    return time.perf_counter() - t, out.stdout.strip() == "True"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--budget", type=float, default=30.0,
                        help="seconds the dense baseline may take per case (default 30)")
    args = parser.parse_args()
    print(f"{'case':32} {'qigraph check':>12} {'peak':>9} {'dense baseline':>14} "
          f"{'ratio':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, plant, structure in cases(0.1 if args.quick else 1.0):
            path = os.path.join(tmp, "case.toml")
            qg.dump(qg.Problem(plant, structure), path)
            seconds, peak, line = min(command(path) for _ in range(2))
            t_dense, verdict = dense(path, budget=args.budget)
            if t_dense is None:
                base, ratio = f"> {args.budget:.0f} s", f"> {args.budget / seconds:.0f}x"
            else:
                assert verdict == line["qi"], (name, verdict, line["qi"])
                base, ratio = f"{t_dense:.2f} s", f"{t_dense / seconds:.1f}x"
            print(f"{name:32} {seconds:10.2f} s {peak:6.0f} MB {base:>14} {ratio:>8}   "
                  f"{line['method']}, qi={line['qi']}", flush=True)

if __name__ == "__main__":
    main()
