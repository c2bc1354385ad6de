"""Time ``check --drops max`` (:func:`qigraph.drops.robust_qi`) on events structures with
10, 30 and 100 receive events and intermediate margins, against the enumeration of every
realization with at most ``margin + 1`` lost receptions, each decided by
:func:`qigraph.qi.decide` (the brute force the reduction lemma replaces), measured in the
same run on the same inputs.

The instances (:func:`instance`): ``m`` subsystems in a chain, each input reaching its own
and its neighbours' outputs through an ``s``-step delay line (``Delta_{s-1}``
tridiagonal, the others zero); each controller measures its own output and receives every
other output ``y^b_j`` over a lossy network, sent at times ``j + 1, ..., j + r`` with ``r``
drawn per fact from ``copies``.  Such a structure is QI (a one-step delays structure), and
its margin is the fewest copies of a fact needed within the horizon, minus one.

The enumeration decides every realization up to the margin and those of size
``margin + 1`` up to the first that breaks (the column ``realizations`` counts them); it
is skipped where it could decide more than ``--cap`` (default 200,000); both must agree on the margin
where both run.  The lemma is timed ``--repeat`` times, the enumeration
``--brute-repeat`` times; the table gives best..worst and the ratio of the medians (and
its range: best enumeration over worst lemma .. worst over best).

Run: ``python benchmarks/drops.py`` (``--repeat R``, ``--brute-repeat B``, ``--cap C``).
"""

from __future__ import annotations

import argparse
import itertools
import random
import statistics
import time
from math import comb

import numpy as np

import qigraph as qg
from qigraph.drops import realize, receive_events, robust_qi
from qigraph.qi import decide

CASES = ((10, 2, 4, 3, (2, 3), 2), (30, 2, 7, 4, (3, 4), 2), (100, 3, 8, 4, (2, 4), 100),
         (100, 3, 7, 4, (3, 4), 6))
"""(receive events, m, N, s, copies, seed): seeds chosen for the count of receive events."""


def instance(*, m: int, N: int, s: int, copies: tuple[int, int], seed: int):
    """The chain plant with ``s``-step input delay lines and the events structure of
    redundant receptions described in the module docstring."""
    rng = random.Random(seed)
    n = m * s
    A, B, C = np.zeros((n, n), int), np.zeros((n, m), int), np.zeros((m, n), int)
    for a in range(m):
        B[a * s, a] = 1
        for i in range(s - 1):
            A[a * s + i + 1, a * s + i] = 1
        for c in range(max(0, a - 1), min(m, a + 2)):
            C[c, a * s + s - 1] = 1
    plant = qg.Plant(A.tolist(), B.tolist(), C.tolist())
    measure = [(k, a, a) for k in range(N) for a in range(m)]
    receive = []
    for a, b in itertools.product(range(m), range(m)):
        if a != b:
            for j in range(N):
                r = rng.randint(*copies)
                receive += [(t, a, j, b) for t in range(j + 1, min(j + r, N - 1) + 1)]
    return plant, qg.events(horizon=N, inputs=m, outputs=m, measure=measure, receive=receive)


def realizations(receives: int, margin: int) -> int:
    """How many realizations the enumeration decides at most to find the margin."""
    return sum(comb(receives, size) for size in range(min(margin + 1, receives) + 1))


def brute_margin(plant, s) -> tuple[int, int]:
    """The margin by enumeration (the size of the smallest breaking set, minus one), and
    how many realizations were decided (every one up to the margin, then those of size
    margin + 1 up to the first that breaks)."""
    events = receive_events(s)
    decided = 0
    for size in range(len(events) + 1):
        for lost in itertools.combinations(events, size):
            decided += 1
            if not decide(plant, realize(s, lost=lost), method="theorem"):
                return size - 1, decided
    return len(events), decided


def timed(f, repeat: int):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return out, times


def span(times: list[float]) -> str:
    return f"{min(times):.4f}..{max(times):.4f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--brute-repeat", type=int, default=3)
    parser.add_argument("--cap", type=int, default=200000)
    args = parser.parse_args()
    print(f"{'receives':>8} {'N,m,s':>7} {'margin':>6} {'lemma s':>15} {'realizations':>12} "
          f"{'enumeration s':>15} {'ratio (range)':>20}")
    for _, m, N, s, copies, seed in CASES:
        plant, st = instance(m=m, N=N, s=s, copies=copies, seed=seed)
        receives = len(receive_events(st))
        robust_qi(plant, st, drops="max")  # warm-up: Markov patterns cached, imports done
        r, lemma = timed(lambda plant=plant, st=st: robust_qi(plant, st, drops="max"),
                         args.repeat)
        count = realizations(receives, r.margin)
        if count <= args.cap:
            (margin, count), brute = timed(lambda plant=plant, st=st: brute_margin(plant, st),
                                           args.brute_repeat)
            assert margin == r.margin, (margin, r.margin)
            ratio = statistics.median(brute) / statistics.median(lemma)
            tail = (f"{count:>12} {span(brute):>15} "
                    f"{f'{ratio:.0f} ({min(brute) / max(lemma):.0f}..{max(brute) / min(lemma):.0f})':>20}")
        else:
            tail = f"{count:>12} {f'(> cap {args.cap})':>15} {'':>20}"
        print(f"{receives:>8} {f'{N},{m},{s}':>7} {r.margin:>6} {span(lemma):>15} {tail}",
              flush=True)


if __name__ == "__main__":
    main()
