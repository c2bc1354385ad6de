"""Benchmark the delay class's reduced test (Corollary D) against Theorem 1.

Two parts, each against a baseline measured in the same run:

* **many architectures**: :func:`qigraph.classes.delays_qi` on a platoon-like family
  (m = 3 followers, p = 10 outputs, N = 9: about ten million architectures in the full
  run), against a loop of ``qg.check(plant, qg.delays(d, horizon=N), method="theorem")``
  on a sample of the same family (and, to separate the per-call overhead, the same loop
  with ``method="corollary"``).  The verdicts of the sample must agree.
* **long horizons**: :func:`qigraph.classes.delays_test` on the parameters alone, for a
  1 x 1 plant at N = 10,000 and a 10 x 10 chain at N = 2,000, against
  ``qg.check(method="product")`` (the method ``auto`` used for delays before) on the
  same structures at horizons it can reach, where building the structure
  (``qg.delays``, not lazy yet) is timed apart.

Timings are the best of a few runs (the machine is shared: see the spread printed).
Run: ``python benchmarks/delays.py`` (``--quick``: a tenth of the family, shorter
horizons).
"""

from __future__ import annotations

import argparse
import math
import time
import types

import numpy as np

import qigraph as qg
from qigraph.classes import delays_qi, delays_test, first_lags


def platoon() -> qg.Plant:
    r"""Three followers, each a double integrator (position, velocity) driven by its own
    input; ten outputs: the three positions and velocities, the two spacings
    :math:`x_{i-1} - x_i` and the two relative velocities.  First lags: 1 (velocities),
    2 (positions and spacings), never (another follower's own outputs)."""
    A = np.zeros((6, 6), dtype=int)
    B = np.zeros((6, 3), dtype=int)
    for i in range(3):
        A[2 * i, 2 * i] = A[2 * i, 2 * i + 1] = A[2 * i + 1, 2 * i + 1] = 1
        B[2 * i + 1, i] = 1
    C = np.zeros((10, 6), dtype=int)
    for i in range(3):
        C[i, 2 * i] = C[3 + i, 2 * i + 1] = 1
    for i in (1, 2):
        C[5 + i, 2 * (i - 1)], C[5 + i, 2 * i] = 1, -1
        C[7 + i, 2 * (i - 1) + 1], C[7 + i, 2 * i + 1] = 1, -1
    return qg.Plant(A, B, C)


def family(K: int, *, rng: np.random.Generator) -> np.ndarray:
    """K architectures: each follower knows its own position and velocity at once; every
    other delay is drawn from {0, 1, 2, 3, inf} with probabilities 0.4, 0.3, 0.2, 0.05,
    0.05 (a sensor, a link and its latency, or none); about 0.5 % are QI."""
    options = np.array([0, 1, 2, 3, math.inf])
    d = options[rng.choice(len(options), size=(K, 3, 10), p=[0.4, 0.3, 0.2, 0.05, 0.05])]
    for i in range(3):
        d[:, i, i] = d[:, i, 3 + i] = 0
    return d


def best(fn, *, repeat: int) -> tuple[float, list[float], object]:
    times, result = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return min(times), times, result


def many(*, K: int, sample: int, N: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    plant = platoon()
    lags = first_lags(plant, horizon=N)
    d = family(K, rng=rng)
    t_vec, spread, verdicts = best(lambda: delays_qi(d, lags, horizon=N), repeat=3)
    print(f"\nplatoon family: m = 3, p = 10, N = {N}, K = {K:,} architectures, seed {seed}")
    print(f"  delays_qi           {t_vec:8.3f} s  ({K / t_vec:12,.0f} architectures/s; "
          f"runs {', '.join(f'{x:.3f}' for x in spread)} s); {verdicts.mean():.4f} QI")
    picked = rng.choice(K, size=sample, replace=False)
    for method in ("theorem", "corollary"):
        t0 = time.perf_counter()
        got = [qg.check(plant, qg.delays(d[i], horizon=N), method=method).qi for i in picked]
        t_loop = time.perf_counter() - t0
        assert got == verdicts[picked].tolist(), f"{method} disagrees with delays_qi"
        per = t_loop / sample
        print(f"  qg.check {method:<10} loop on {sample} of them: {per * 1e3:7.3f} ms each "
              f"({1 / per:9,.0f}/s): delays_qi is {per * K / t_vec:9,.0f}x faster per "
              f"architecture; verdicts agree")


def long_horizons(*, horizons_product: tuple[int, ...], big: tuple[int, int]) -> None:
    one = qg.Plant([[0]], [[1, 0]], [[0], [1]])
    d_one = np.array([[0, math.inf], [math.inf, 1]])
    n = 10
    chain = qg.Plant(np.diag([1] * (n - 1), -1), np.eye(n, dtype=int))
    d_chain = np.full((n, n), math.inf)
    np.fill_diagonal(d_chain, 0)
    d_chain[np.arange(1, n), np.arange(n - 1)] = 1
    print("\nlong horizons (delays_test on the parameters; check(product) on built structures)")
    for name, plant, d, N_big in (("1 x 2 plant, 2 x 2 delays", one, d_one, big[0]),
                                  ("10 x 10 chain", chain, d_chain, big[1])):
        deltas = plant.markov_patterns(min(plant.n, N_big - 1))
        stand_in = types.SimpleNamespace(horizon=N_big, parameters={"delays": d})
        t_red, spread, (count, found) = best(
            lambda s=stand_in, x=deltas, n=plant.n: delays_test(s, x, n=n), repeat=5)
        t_list, _, first = best(lambda f=found: f[:1000], repeat=3)
        print(f"  {name}, N = {N_big:,}: delays_test {t_red * 1e3:8.2f} ms (runs "
              f"{', '.join(f'{x * 1e3:.1f}' for x in spread)} ms), {len(found):,} violated "
              f"entries; the first 1,000 violations in {t_list * 1e3:.1f} ms")
        for N in horizons_product:
            t0 = time.perf_counter()
            structure = qg.delays(d, horizon=N)
            t_build = time.perf_counter() - t0
            t_prod, _, rep = best(
                lambda s=structure, x=plant: qg.check(x, s, method="product"), repeat=2)
            t_cor, _, cor = best(
                lambda s=structure, x=plant: qg.check(x, s, method="corollary"), repeat=3)
            assert rep.qi == cor.qi and rep.violated_entries == cor.violated_entries
            print(f"    N = {N:5}: build {t_build:7.3f} s; check product {t_prod:8.3f} s, "
                  f"corollary {t_cor * 1e3:7.2f} ms: {t_prod / t_cor:8,.0f}x faster, same "
                  f"{rep.violated_entries:,} violated entries")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.quick:
        many(K=1_000_000, sample=100, N=9, seed=args.seed)
        long_horizons(horizons_product=(100, 200), big=(10_000, 2_000))
    else:
        many(K=10_000_000, sample=300, N=9, seed=args.seed)
        long_horizons(horizons_product=(100, 200, 400), big=(10_000, 2_000))


if __name__ == "__main__":
    main()
