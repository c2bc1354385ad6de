"""Time the bit kernel on the two products of ``check(method="product")``.

The structure is the QI delay structure of issue 15: input ``a`` knows output ``b`` of
time ``j`` from time ``j + |a - b|``, on the banded plant of ``benchmarks/check.py``
(A tridiagonal, B = C = I, m = p = n).  ``qi._product`` multiplies the causal parts,
packed: ``phi = Delta S`` (block rows 1..N-1 of bold Delta against block rows 0..N-2 of
bold S), then ``Phi = S phi``.  Both products are timed here on exactly those operands,
built block row by block row so that the large sizes fit in memory:

* ``kernel``: :func:`qigraph.binary.or_product` with its default tile
  (:data:`qigraph.binary.DEFAULT_TILE`);
* ``untiled``: the same kernel with one tile covering the whole output
  (``Tile(rows=None, words=None)``): the eight tables of each inner word are built over
  the whole width, and every output row is read and written once per inner word;
* ``float32``: :func:`qigraph.binary.counting_product`, dense float32 BLAS.  The full
  product takes minutes and gigabytes at these sizes, so it is timed on a
  ``--sample`` x ``--sample`` block of the output (all of the inner dimension) and scaled
  by the number of such blocks: BLAS does the same work whatever the entries.

``words`` is the work of the plain method of the Four Russians: for every nonzero byte of
a row of the left operand, one OR of a whole output row (``words per row`` 64-bit words).
words/s divides it by each method's time, so the rates compare methods on one measure;
the kernel skips more than zero bytes (tables whose eight rows are zero in a tile's
columns), so its rate can exceed any memory bandwidth.  Times are the best of
``--repeat`` runs (wall clock, both cores), with the spread; the results are checked equal.

``--sweep`` times a few tiles (the data behind ``DEFAULT_TILE``); ``--profile`` profiles a
whole ``qg.check(method="product")`` at m = 80 (16,080 stacked rows).

Run: ``python benchmarks/kernel.py`` (``--quick``: m = 80 only).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from check import banded_plant  # the benchmark next door (benchmarks/check.py)

import qigraph as qg
from qigraph import binary

SIZES = (80, 160)
"""m = p = n; N = 200."""

HORIZON = 200


def delay_rows(k: int, *, m: int, N: int, start: int, stop: int) -> np.ndarray:
    """Block row ``k`` of the stacked delay structure, columns ``start:stop``, packed."""
    a = np.arange(m)
    distance = np.abs(a[:, None] - a[None, :])
    row = np.zeros((m, (N + 1) * m), dtype=bool)
    for j in range(k + 1):
        row[:, j * m:(j + 1) * m] = distance <= k - j
    return binary.pack(row[:, start:stop])


def operands(m: int, *, N: int = HORIZON):
    """The operands of ``qi._product`` for the delay structure: bold Delta (block rows
    1..N-1, columns 0..N-2), bold S block rows 0..N-2 (columns 0..N-1) and block rows
    1..N-1 (columns 1..N-1), packed."""
    deltas = banded_plant(m, rng=np.random.default_rng(0)).markov_patterns(N - 1)
    Delta = np.concatenate([
        binary.pack(np.hstack([deltas[h - l - 1] if l < h else np.zeros((m, m), bool)
                               for l in range(N - 1)]))  # noqa: E741
        for h in range(1, N)])
    S0 = np.concatenate([delay_rows(k, m=m, N=N, start=0, stop=N * m) for k in range(N - 1)])
    S1 = np.concatenate([delay_rows(k, m=m, N=N, start=m, stop=N * m) for k in range(1, N)])
    return (binary.Packed(Delta, (N - 1) * m), binary.Packed(S0, N * m),
            binary.Packed(S1, (N - 1) * m))


def work(A: binary.Packed, B: binary.Packed) -> int:
    """Word ORs of the plain Four Russians: nonzero bytes of A times words per row of B."""
    nonzero = np.count_nonzero(A.words.view(np.uint8)[:, :-(-A.columns // 8)])
    return int(nonzero) * B.words.shape[1]


def best(fn, *, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), max(times), out


def float32_estimate(A: binary.Packed, B: binary.Packed, *, sample: int, repeat: int) -> float:
    """Seconds of the whole counting_product, from a sample x sample block of its output."""
    rows, cols = min(sample, A.rows), min(sample, B.columns)
    X = binary.unpack(A.words[:rows], A.columns)
    Y = binary.unpack(B.words[:, :-(-cols // 64)], cols)
    seconds = best(lambda: binary.counting_product(X, Y), repeat=repeat)[0]
    return seconds * (A.rows / rows) * (B.columns / cols)


def line(name: str, seconds: float, spread: float, words: int, reference: float) -> str:
    ratio = f"{seconds / reference:6.1f}x the kernel's time" if name != "kernel" else ""
    return (f"    {name:<9} {seconds:9.3f} s  (spread {spread:4.2f})  {words / seconds:9.3g} "
            f"words/s  {ratio}")


def run(m: int, *, repeat: int, sample: int, sweep: bool) -> None:
    Delta, S0, S1 = operands(m)
    print(f"\nm = p = n = {m}, N = {HORIZON}: {m * (HORIZON + 1)} stacked rows")
    phi = None
    for name, (A, B) in (("phi = Delta S", (Delta, S0)), ("Phi = S phi", (S1, None))):
        B = phi if B is None else B
        words = work(A, B)
        print(f"  {name}: {A.rows} x {A.columns} times {B.rows} x {B.columns} "
              f"({B.words.shape[1]} words per row), {words:.3g} words")
        t, worst, out = best(lambda A=A, B=B: binary.or_product(A, B), repeat=repeat)
        print(line("kernel", t, worst / t, words, t))
        t_u, worst_u, untiled = best(
            lambda A=A, B=B: binary.or_product(A, B, tile=binary.Tile(None, None)),
            repeat=repeat)
        assert np.array_equal(out.words, untiled.words), "the tiles disagree"
        print(line("untiled", t_u, worst_u / t_u, words, t))
        t_f = float32_estimate(A, B, sample=sample, repeat=repeat)
        print(line("float32", t_f, 1.0, words, t) + f" (from {sample} x {sample})")
        if sweep:
            for tile in (binary.Tile(2048, 48), binary.Tile(4096, 32), binary.Tile(8192, 32),
                         binary.Tile(8192, 64), binary.Tile(16384, 48), binary.Tile(None, 48),
                         binary.Tile(8192, 16), binary.Tile(8192, 128)):
                t_s, worst_s, other = best(lambda A=A, B=B, tile=tile: binary.or_product(
                    A, B, tile=tile), repeat=repeat)
                assert np.array_equal(out.words, other.words), tile
                print(line(f"{tile.rows or 'all'}x{tile.words}", t_s, worst_s / t_s, words, t))
        if phi is None:
            phi = out
    # the kernel against BLAS on the last 64 rows and first 1024 columns of phi
    X = binary.unpack(Delta.words[-64:], Delta.columns)
    expected = binary.counting_product(X, binary.unpack(S0.words[:, :16], 1024))
    assert np.array_equal(binary.unpack(phi.words[-64:, :16], 1024), expected)


def profile() -> None:
    import cProfile
    import pstats

    m, N = 80, HORIZON
    plant = banded_plant(m, rng=np.random.default_rng(0))
    d = [[abs(a - b) for b in range(m)] for a in range(m)]
    t = time.perf_counter()
    structure = qg.delays(d, horizon=N)
    print(f"\nqg.delays at m = {m}, N = {N}: {time.perf_counter() - t:.2f} s")
    t = time.perf_counter()
    plant.markov_patterns(N - 1)
    print(f"exact Markov patterns: {time.perf_counter() - t:.2f} s")
    t = time.perf_counter()
    report = qg.check(plant, structure, method="product")
    print(f"qg.check(method='product'): {time.perf_counter() - t:.2f} s, qi = {report.qi}")
    profiler = cProfile.Profile()
    profiler.runcall(qg.check, plant, structure, method="product")
    pstats.Stats(profiler).sort_stats("tottime").print_stats(12)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="m = 80 only")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sample", type=int, default=2048)
    parser.add_argument("--sweep", action="store_true", help="time a few tiles as well")
    parser.add_argument("--profile", action="store_true",
                        help="profile qg.check(method='product') at m = 80")
    args = parser.parse_args()
    print(f"kernel compiled: {binary._bitkernel is not None}; default {binary.DEFAULT_TILE}")
    for m in SIZES[:1] if args.quick else SIZES:
        run(m, repeat=args.repeat, sample=args.sample, sweep=args.sweep)
    if args.profile:
        profile()


if __name__ == "__main__":
    main()
