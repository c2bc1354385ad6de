"""Benchmark ``qg.check(method="auto")`` on random QI time-varying structures.

Baselines, measured in the same run on the same inputs:

* ``loop``: a straightforward loop over Theorem 1's (k, j, h, g) with numpy block
  products, ``S_kh @ Delta_g @ S_lj`` against ``S_kj``;
* ``dense``: the dense float32 stacked product ``S . Delta . S <= S``.

Markov patterns are computed once (exactly) and shared; their time is printed
separately.  Structures are random time-varying blocks closed row by row under
``S <- S + S Delta S`` (the QI closure, so every instance is QI) on a banded plant, so
that information spreads as it does in a spatially distributed system.

Run: ``python benchmarks/check.py`` (add ``--quick`` for the small size only).
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

import qigraph as qg
from qigraph.nearest import close_stacked


def banded_plant(n: int, *, rng: np.random.Generator) -> qg.Plant:
    """x_{i} driven by x_{i-1}, x_i, x_{i+1} with random nonzero integer gains; B = C = I."""
    A = np.zeros((n, n), dtype=int)
    for i in range(n):
        for j in (i - 1, i, i + 1):
            if 0 <= j < n:
                A[i, j] = rng.choice([-2, -1, 1, 2])
    return qg.Plant(A, np.eye(n, dtype=int))


def closed_structure(deltas, *, N: int, m: int, p: int, density: float,
                     rng: np.random.Generator) -> qg.InformationStructure:
    """A random causal structure closed under S <- S + S Delta S (the QI closure,
    :func:`qigraph.nearest.close_stacked`, one block row at a time)."""
    S = np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)
    for k in range(N):
        S[k * m:(k + 1) * m, :(k + 1) * p] = rng.random((m, (k + 1) * p)) < density
    S = close_stacked(S, deltas, horizon=N, inputs=m, outputs=p)
    return qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=p)


def loop_baseline(structure, deltas) -> bool:
    """Theorem 1 as written: one numpy block product per (k, j, h, g)."""
    N = structure.horizon
    B = structure.blocks().astype(np.int64)
    D = [d.astype(np.int64) for d in deltas]
    qi = True
    for k in range(1, N):
        for j in range(k):
            for h in range(j + 1, k + 1):
                for g in range(h - j):
                    left = (B[k, h] @ D[g] @ B[h - g - 1, j]) > 0
                    qi &= bool(np.all(left <= B[k, j]))
    return qi


def dense_baseline(structure, deltas) -> bool:
    """bold S . bold Delta . bold S <= bold S with dense float32 products."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    Delta = np.zeros((p * (N + 1), m * (N + 1)), dtype=np.float32)
    for h in range(1, N):
        for l in range(h):  # noqa: E741
            Delta[h * p:(h + 1) * p, l * m:(l + 1) * m] = deltas[h - l - 1]
    S = structure.stacked().astype(np.float32)
    return bool(np.all(((S @ Delta) @ S > 0) <= structure.stacked()))


def timed(fn, *, repeat: int):
    """Best wall time over ``repeat`` runs, peak traced memory of one run, and the result."""
    tracemalloc.start()
    result = fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    best = min(_once(fn) for _ in range(repeat))
    return best, peak, result


def _once(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def run(*, m: int, N: int, density: float, seed: int, baselines: tuple[str, ...],
        methods: tuple[str, ...] = (), repeat: int) -> None:
    rng = np.random.default_rng(seed)
    plant = banded_plant(m, rng=rng)
    t = time.perf_counter()
    deltas = plant.markov_patterns(N - 1)
    t_markov = time.perf_counter() - t
    structure = closed_structure(deltas, N=N, m=m, p=m, density=density, rng=rng)
    fill = structure.stacked().sum() / (m * m * N * (N + 1) / 2)
    print(f"\nm = p = n = {m}, N = {N}, stacked rows {m * (N + 1)}, seed {seed}, "
          f"causal fill {fill:.2f}; exact Markov patterns Delta_0..Delta_{N - 2}: "
          f"{t_markov:.3f} s (python-flint)")
    t_auto, mem_auto, report = timed(lambda: qg.check(plant, structure), repeat=repeat)
    assert report.qi, "the closure must be QI"
    print(f"  auto ({report.method}): {t_auto:9.4f} s  peak {mem_auto / 2**20:8.1f} MiB")
    for method in methods:
        t_m, mem_m, rep = timed(lambda method=method: qg.check(plant, structure, method=method),
                                repeat=repeat)
        assert rep.qi, method
        print(f"  method {method:<7}  {t_m:9.4f} s  peak {mem_m / 2**20:8.1f} MiB   "
              f"auto is {t_m / t_auto:6.1f}x faster")
    for name in baselines:
        fn = {"loop": loop_baseline, "dense": dense_baseline}[name]
        t_base, mem_base, qi = timed(lambda fn=fn: fn(structure, deltas), repeat=1)
        assert qi, f"baseline {name} disagrees"
        print(f"  {name:<14}  {t_base:9.4f} s  peak {mem_base / 2**20:8.1f} MiB   "
              f"auto is {t_base / t_auto:6.1f}x faster, {mem_base / max(mem_auto, 1):5.1f}x "
              f"less memory")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="only m = p = 20, N = 40")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    run(m=20, N=40, density=0.01, seed=args.seed, baselines=("loop", "dense"),
        methods=("theorem",), repeat=5)
    if not args.quick:
        run(m=80, N=99, density=0.0005, seed=args.seed, baselines=("dense",), repeat=2)


if __name__ == "__main__":
    main()
