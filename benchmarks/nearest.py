"""Time ``maximal_subset`` (``closure --subset``) and ``closure`` for growing sizes.

Instances (``benchmarks/common.py``): banded plants, m = p = n, random causal structures
of density 0.05.  Baselines, measured in the same run on the same inputs, are the
functions as they were before issue 15, kept verbatim in ``benchmarks/baseline.py``:

* ``maximal_subset`` recomputing the tallies' sum and its maximum over the whole matrix
  at every removal, and its ``_Tally.remove`` recomputing a row of one tally and a column
  of the other; the removals (in order) and the result are compared with the new ones;
* ``close_stacked`` re-packing the growing prefix of S and of phi at every k, and
  iterating each block row to its fixpoint; the closures are compared.

For each command: the time (best of ``--repeat``, with the worst), the peak traced
memory, the ratio to the baseline up to ``--baseline-rows`` stacked rows, the scaling
exponent, and where it passes 60 s.

Run: ``python benchmarks/nearest.py`` (``--quick`` for the small sizes only).
"""

from __future__ import annotations

import argparse

import baseline
import numpy as np
from common import measure, random_case, summary

from qigraph.nearest import _patterns, _QITest, _Tally, close_stacked, maximal_subset

SUBSET_SIZES = ((10, 20), (10, 40), (20, 40), (20, 60), (20, 80))
"""(m = p = n, N) for ``maximal_subset``: 210 to 1,620 stacked rows."""

CLOSURE_SIZES = ((20, 80), (40, 80), (80, 80), (80, 160), (160, 160))
"""(m = p = n, N) for ``closure``: 1,620 to 25,760 stacked rows."""


def subset_section(sizes, *, seed: int, repeat: int, baseline_rows: int) -> None:
    print("maximal_subset (closure --subset)")
    rows, seconds = [], []
    for m, N in sizes:
        plant, structure = random_case(m, N, seed=seed)
        deltas = _patterns(plant, structure, arithmetic="exact", rtol=None)  # cached after
        timing, inner = measure(lambda p=plant, s=structure: maximal_subset(p, s),
                                repeat=repeat if m * (N + 1) <= 4000 else 1,
                                memory=m * (N + 1) <= 1620)
        entries = int(structure.stacked().sum())
        S = np.array(structure.stacked())
        removed = _Tally(S, _QITest(deltas, horizon=N, inputs=m, outputs=m)).remove_greedily()
        line = (f"  m = p = n = {m:3d}, N = {N:3d} ({m * (N + 1):5d} rows, {entries:7,d} entries,"
                f" {len(removed):6,d} removals, {int(inner.stacked().sum()):7,d} kept): {timing}")
        rows.append(m * (N + 1))
        seconds.append(timing.idle)
        if m * (N + 1) <= baseline_rows:
            old, ref = measure(lambda p=plant, s=structure: baseline.maximal_subset(p, s),
                               repeat=1, memory=False)
            assert np.array_equal(ref.stacked(), inner.stacked())
            S = np.array(structure.stacked())
            assert baseline._Tally(S, baseline._QITest(
                deltas, horizon=N, inputs=m, outputs=m)).remove_greedily() == removed
            line += f"\n      baseline {old}: {old.ratio(timing)}"
        print(line, flush=True)
    print(summary(rows, seconds))


def closure_section(sizes, *, seed: int, repeat: int, baseline_rows: int) -> None:
    print("closure (close_stacked)")
    rows, seconds = [], []
    for m, N in sizes:
        plant, structure = random_case(m, N, seed=seed)
        deltas = _patterns(plant, structure, arithmetic="exact", rtol=None)
        S = structure.stacked()
        timing, closed = measure(
            lambda S=S, d=deltas, N=N, m=m: close_stacked(S, d, horizon=N, inputs=m, outputs=m),
            repeat=repeat if m * (N + 1) <= 10000 else 1)
        fill = closed[:N * m, :N * m].sum() / (m * m * N * (N + 1) / 2)
        line = (f"  m = p = n = {m:3d}, N = {N:3d} ({m * (N + 1):5d} rows, causal fill "
                f"{fill:.2f}): {timing}")
        rows.append(m * (N + 1))
        seconds.append(timing.idle)
        if m * (N + 1) <= baseline_rows:
            old, ref = measure(lambda S=S, d=deltas, N=N, m=m: baseline.close_stacked(
                S, d, horizon=N, inputs=m, outputs=m), repeat=1)
            assert np.array_equal(ref, closed)
            line += (f"\n      baseline {old}: {old.ratio(timing)}, "
                     f"{old.peak / timing.peak:4.1f}x less memory")
        print(line, flush=True)
    print(summary(rows, seconds))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the two smallest sizes only")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline-rows", type=int, default=820,
                        help="run the baseline maximal_subset up to this many stacked rows")
    parser.add_argument("--closure-baseline-rows", type=int, default=12880,
                        help="run the baseline closure up to this many stacked rows")
    args = parser.parse_args()
    subset_section(SUBSET_SIZES[:2] if args.quick else SUBSET_SIZES, seed=args.seed,
                   repeat=args.repeat, baseline_rows=args.baseline_rows)
    closure_section(CLOSURE_SIZES[:2] if args.quick else CLOSURE_SIZES, seed=args.seed,
                    repeat=args.repeat, baseline_rows=args.closure_baseline_rows)


if __name__ == "__main__":
    main()
