"""Time ``explain``, the violation listings of ``check`` and the verdict-only ``decide``.

Instances (``benchmarks/common.py``): banded plants, m = p = n, random causal structures
of density 0.05, which are not QI and violate about a fifth of their entries.  Baselines,
measured in the same run on the same inputs, are the functions as they were before
issue 15, kept verbatim in ``benchmarks/baseline.py``: ``explain`` listing the violations
entry by entry (``Packed.column`` and two ``flatnonzero`` per entry) and building one
``Chain`` per violation, the per-entry listings of ``theorem`` and ``elementwise``, and
``check`` with its per-entry listing of up to 1,000 violations.  Every baseline result is
compared with the new one (the same violations, witnesses and closure entries).

Sections:

* ``explain`` for growing sizes: the time, the peak memory, the number of violated
  entries, the time of the text summary, the scaling exponent and where it passes 60 s;
  the baseline up to ``--baseline-rows`` stacked rows;
* the listings of ``theorem``, ``product`` and ``elementwise`` (every violation) at a
  size where the per-entry loops take seconds;
* a small check that is not QI (m = p = n = 3, N = 6, density 0.3): ``check`` (listing up
  to 1,000), ``check(max_violations=1)``, ``decide``, and the QI closure's ``check`` and
  ``decide``, in microseconds of CPU time per call.

Run: ``python benchmarks/explain.py`` (``--quick`` for the small sizes only).
"""

from __future__ import annotations

import argparse
import time
import timeit

import baseline
from common import measure, random_case, summary

import qigraph as qg
from qigraph.explanation import explain
from qigraph.methods import METHODS
from qigraph.nearest import closure
from qigraph.qi import decide

SIZES = ((10, 40), (20, 40), (20, 80), (40, 80), (40, 160))
"""(m = p = n, N): 410 to 6,440 stacked rows."""


def explain_section(sizes, *, seed: int, repeat: int, baseline_rows: int) -> None:
    print("explain (every violated entry with its chain, and the closure's additions)")
    rows, seconds = [], []
    for m, N in sizes:
        plant, structure = random_case(m, N, seed=seed)
        plant.markov_patterns(N - 1)  # cached: neither side pays for them
        timing, why = measure(lambda p=plant, s=structure: explain(p, s),
                              repeat=repeat if m * (N + 1) <= 4000 else 1)
        text, _ = measure(why.text, repeat=1, memory=False)
        line = (f"  m = p = n = {m:3d}, N = {N:3d} ({m * (N + 1):5d} rows): "
                f"{why.witnesses.size:9,d} violated, explain {timing}, text {text.best:.2g} s")
        rows.append(m * (N + 1))
        seconds.append(timing.idle)
        if m * (N + 1) <= baseline_rows:
            old, (chains, added) = measure(lambda p=plant, s=structure: baseline.explain(p, s),
                                           repeat=1, memory=m * (N + 1) <= 1620)
            assert [c.violation for c in chains] == [c.violation for c in why.chains]
            assert added == why.added
            line += f"\n      baseline {old}: {old.ratio(timing)}"
            if old.peak:
                line += f", {old.peak / timing.peak:4.1f}x less memory"
        print(line, flush=True)
    print(summary(rows, seconds))


def listing_section(*, seed: int, m: int, N: int) -> None:
    plant, structure = random_case(m, N, seed=seed)
    print(f"listing every violation (m = p = n = {m}, N = {N}, {m * (N + 1)} rows)")
    for name in ("theorem", "product", "elementwise"):
        deltas = plant.markov_patterns(METHODS[name].patterns(N, m))
        new_fn = getattr(qg.qi, f"_{name}")
        old_fn = getattr(baseline, f"_{name}")
        new, out = measure(lambda f=new_fn, d=deltas: f(plant, structure, d, limit=None), repeat=1,
                           memory=False)
        old, ref = measure(lambda f=old_fn, d=deltas: f(plant, structure, d, limit=None), repeat=1,
                           memory=False)
        assert out == ref, name
        print(f"  {name:<11} {out[1]:7,d} violated: {new}; baseline {old}: "
              f"{old.ratio(new)}", flush=True)


def small_section(*, seed: int) -> None:
    plant, bad = random_case(3, 6, seed=seed, density=0.3)
    good = closure(plant, bad)
    report = qg.check(plant, bad)
    assert not report.qi and report == baseline.check(plant, bad)
    print(f"a small check (m = p = n = 3, N = 6, {report.violated_entries} violated entries;"
          " CPU microseconds per call, best and worst of 5 x 200)")
    calls = [("check, not QI", lambda: qg.check(plant, bad),
              lambda: baseline.check(plant, bad)),
             ("check(max_violations=1)", lambda: qg.check(plant, bad, max_violations=1),
              lambda: baseline.check(plant, bad, max_violations=1)),
             ("decide, not QI", lambda: decide(plant, bad), None),
             ("check, QI (the closure)", lambda: qg.check(plant, good),
              lambda: baseline.check(plant, good)),
             ("decide, QI", lambda: decide(plant, good), None)]
    for name, fn, old in calls:
        line = f"  {name:<24} {_micro(fn)}"
        if old is not None:
            line += f"   baseline {_micro(old)}"
        print(line, flush=True)


def _micro(fn) -> str:
    times = [t / 200 * 1e6 for t in timeit.repeat(fn, number=200, repeat=5,
                                                     timer=time.process_time)]
    return f"{min(times):6.0f} us (to {max(times):5.0f})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the two smallest sizes only")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline-rows", type=int, default=1620,
                        help="run the baseline explain up to this many stacked rows "
                             "(3240 takes minutes)")
    args = parser.parse_args()
    explain_section(SIZES[:2] if args.quick else SIZES, seed=args.seed, repeat=args.repeat,
                    baseline_rows=args.baseline_rows)
    listing_section(seed=args.seed, m=10, N=10 if args.quick else 20)
    small_section(seed=args.seed)


if __name__ == "__main__":
    main()
