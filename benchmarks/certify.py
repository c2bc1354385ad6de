"""Time ``certify``, ``verify`` and ``closure`` for growing m = p = n and horizon N.

Plants are banded (``benchmarks/check.py``: x_i driven by x_{i-1}, x_i, x_{i+1}, B = C = I).
For each size two structures are timed:

* ``random``: a random causal structure (density 0.05), not QI: the certificate holds the
  single-entry witness and the non-convexity witness, and ``verify`` recomputes the
  Markov parameters and the Neumann series exactly;
* ``closed``: its QI closure: the certificate records the Markov patterns and ``verify``
  redoes the whole QI test (Definition 2 with bit masks) from its own exact Markov
  parameters, the expensive case.

``closure`` is timed on the random structure, and ``maximal_subset`` too while the
structure has at most ``SUBSET_ENTRIES`` entries (it removes entries one at a time,
updating its tallies, and then offers each removed entry back).  Each time is the best of
``--repeat`` runs (``maximal_subset``: one run); the table says where each stays under a
second.

Run: ``python benchmarks/certify.py`` (``--quick`` for the two smallest sizes).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from check import banded_plant  # the benchmark next door (benchmarks/check.py)

import qigraph as qg
from qigraph.nearest import closure, maximal_subset

SIZES = ((5, 10), (10, 20), (20, 20), (20, 40), (40, 40), (40, 80))
"""(m = p = n, N)."""

SUBSET_ENTRIES = 5000


def best(fn, *, repeat: int) -> tuple[float, object]:
    out, times = None, []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def run(*, m: int, N: int, seed: int, repeat: int) -> None:
    rng = np.random.default_rng(seed)
    plant = banded_plant(m, rng=rng)
    S = np.zeros((m * (N + 1), m * (N + 1)), dtype=bool)
    for k in range(N):
        S[k * m:(k + 1) * m, :(k + 1) * m] = rng.random((m, (k + 1) * m)) < 0.05
    random = qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=m)
    t_closure, closed = best(lambda: closure(plant, random), repeat=repeat)
    row = [f"m = p = n = {m:3d}, N = {N:3d}", f"closure {t_closure:7.3f} s"]
    if int(S.sum()) <= SUBSET_ENTRIES:
        t_subset, _ = best(lambda: maximal_subset(plant, random), repeat=1)
        row.append(f"maximal_subset ({int(S.sum())} entries) {t_subset:7.3f} s")
    for name, structure in (("random", random), ("closed", closed)):
        t_cert, cert = best(lambda s=structure: qg.certify(plant, s), repeat=repeat)
        t_ver, result = best(lambda c=cert: qg.verify(c), repeat=repeat)
        assert result.valid, result.reason
        verdict = "QI" if cert["qi"] else "not QI"
        row.append(f"{name} ({verdict}): certify {t_cert:7.3f} s, verify {t_ver:7.3f} s")
    print("  ".join(row), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    for m, N in SIZES[:2] if args.quick else SIZES:
        run(m=m, N=N, seed=args.seed, repeat=args.repeat)


if __name__ == "__main__":
    main()
