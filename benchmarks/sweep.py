"""Benchmark sweeps: ten million platoon architectures through ``qg.sweep`` and
``qigraph sweep``, against a ``qg.check`` loop on a sample of them, in one run.

The family (:func:`family`): the platoon of ``benchmarks/delays.py`` (m = 3 followers,
p = 10 outputs), N = 9; each follower knows its own position and velocity at once; six
entries (the spacings and relative velocities the followers may measure, and two
positions they may get from the roadside) have delay options {0, 1, inf}; the six
vehicle-to-vehicle relays (delay 1) are each present or absent, and eight sensors are
each present or absent: 3^6 * 2^6 * 2^8 = 11,943,936 architectures.

Printed, each the best of a few runs with the spread (the machine is shared):

* ``qg.sweep`` with 1 and with 2 worker processes: seconds and architectures/s, end
  to end (generating every architecture from its index, Corollary D vectorised);
* ``qigraph sweep FILE --out X.npz`` in a fresh process: seconds end to end (start-up,
  reading the file, the sweep, writing the results);
* a loop of ``qg.check(plant, qg.delays(d, horizon=9))`` (method auto, which is the
  delay class's reduced test on one structure) and of ``method="theorem"`` on a random
  sample: per architecture, and the ratio to the sweep; the verdicts must agree.

Run: ``python benchmarks/sweep.py`` (``--quick``: a family 16 times smaller, a smaller
sample).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from delays import platoon  # the benchmark next door (benchmarks/delays.py)

import qigraph as qg
from qigraph.sweep import DelayFamily, Link, Options

N = 9


def family(*, quick: bool) -> DelayFamily:
    base = np.full((3, 10), math.inf)
    for i in range(3):
        base[i, i] = base[i, 3 + i] = 0
    options = [Options(i, b, (0, 1, "inf"), (2, 1, 0))
               for i, b in ((1, 6), (1, 8), (2, 7), (2, 9), (1, 0), (2, 1))]
    links = [Link(to=a, source=s, delay=1) for a in range(3) for s in range(3) if a != s]
    sensors = [0, 1, 2, 6, 7, 8, 9, 5][:4 if quick else 8]
    return DelayFamily(base, options=options, links=links, sensors=sensors,
                       sensor_cost=[0, 0, 0, 0, 0, 0, 2, 2, 2, 2])


def best(fn, *, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), times, out


def spread(times: list[float]) -> str:
    return ", ".join(f"{t:.2f}" for t in times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    plant, fam = platoon(), family(quick=args.quick)
    K = len(fam)
    print(f"platoon family: m = 3, p = 10, N = {N}, K = {K:,} architectures "
          f"({len(fam.options)} options groups, {len(fam.links)} relays, "
          f"{len(fam.sensors)} sensors); {os.cpu_count()} CPUs")
    verdicts = None
    sweep_time = {}
    for workers in (1, 2):
        t, runs, verdicts = best(lambda w=workers: qg.sweep(plant, fam, horizon=N, workers=w),
                                 repeat=3)
        sweep_time[workers] = t
        print(f"  qg.sweep, {workers} worker{'s' if workers > 1 else ' '}  {t:7.2f} s "
              f"({K / t:12,.0f} architectures/s; runs {spread(runs)} s); "
              f"{int(verdicts.sum()):,} QI")
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "platoon.json")
        tree = qg.Problem(plant, qg.delays(fam.base, horizon=N)).to_dict()
        tree["sweep"] = fam.to_tree()
        with open(path, "w") as f:
            json.dump(tree, f)
        out = os.path.join(tmp, "results.npz")
        cmd = [sys.executable, "-m", "qigraph", "sweep", path, "--out", out, "--quiet"]

        def cli():
            if os.path.exists(out):
                os.remove(out)
            subprocess.run(cmd, check=True, capture_output=True)
            return np.load(out)["qi"]

        t, runs, got = best(cli, repeat=3)
        assert np.array_equal(got, verdicts), "qigraph sweep disagrees with qg.sweep"
        print(f"  qigraph sweep --out X.npz {t:7.2f} s end to end in a new process (runs "
              f"{spread(runs)} s; {os.path.getsize(out) / 1e6:.1f} MB written); same verdicts")
    rng = np.random.default_rng(args.seed)
    sample = np.sort(rng.choice(K, size=100 if args.quick else 300, replace=False))
    fast = min(sweep_time.values())
    for method in ("auto", "theorem"):
        count = len(sample) if method == "auto" else len(sample) // 3
        picked = sample[:count]
        t0 = time.perf_counter()
        got = [qg.check(plant, qg.delays(fam.delays(i, i + 1)[0], horizon=N),
                        method=method).qi for i in picked]
        per = (time.perf_counter() - t0) / count
        assert got == verdicts[picked].tolist(), f"qg.check {method} disagrees"
        print(f"  qg.check loop, method {method:<7} on {count} of them: {per * 1e3:7.3f} ms each "
              f"({K * per / 3600:8.1f} h for the family): the sweep is "
              f"{per * K / fast:10,.0f}x faster per architecture; verdicts agree")


if __name__ == "__main__":
    main()
