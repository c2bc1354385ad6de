"""Time ``check --drops max`` (:func:`qigraph.drops.robust_qi`) on events structures with
10, 30 and 100 receive events, against the enumeration of every realization with at most
``D`` lost receptions, each decided by :func:`qigraph.qi.decide` (the brute force the
reduction lemma replaces), measured in the same run on the same inputs.

The enumeration runs up to the budget the margin needs (``margin + 1`` lost), capped at
``--cap`` realizations; where it does not fit, only the lemma is timed.  Both must agree
on the margin where both run.

Run: ``python benchmarks/drops.py`` (``--repeat R``, ``--cap C``).
"""

from __future__ import annotations

import argparse
import itertools
import random
import time
from math import comb

import qigraph as qg
from qigraph.drops import realize, receive_events, robust_qi
from qigraph.qi import decide

CASES = ((10, 5, 1, 1), (30, 6, 2, 1), (100, 10, 2, 2))
"""(receive events, N, m, p)."""


def instance(receives: int, N: int, m: int, p: int, *, seed: int):
    """A chain plant and a QI events structure: the QI closure of sparse measurements,
    told as events (one reception where a fact appears, a forget where it goes), plus
    backup receptions of known facts up to ``receives`` events."""
    rng = random.Random(seed)
    n = m
    A = [[int(abs(i - j) <= 1) for j in range(n)] for i in range(n)]
    plant = qg.Plant(A, [[int(i == j) for j in range(m)] for i in range(n)],
                     [[int(i == j) for j in range(n)] for i in range(p)])
    base = qg.events(horizon=N, inputs=m, outputs=p,
                     measure=[(k, a, a % p) for k in range(N) for a in range(m)])
    S = qg.closure(plant, base).stacked()
    known = lambda k, a, j, b: bool(S[k * m + a, j * p + b])  # noqa: E731
    measure, receive, forget = [], set(), []
    for k, a, j, b in itertools.product(range(N), range(m), range(N), range(p)):
        if j > k:
            continue
        before = k > j and known(k - 1, a, j, b)
        if known(k, a, j, b) and not before:
            (measure.append((k, a, b)) if k == j else receive.add((k, a, j, b)))
        elif before and not known(k, a, j, b):
            forget.append((k, a, j, b))
    spare = [(k, a, j, b) for k, a, j, b in itertools.product(range(N), range(m), range(N),
                                                              range(p))
             if j < k and known(k, a, j, b) and (k, a, j, b) not in receive]
    rng.shuffle(spare)
    receive |= set(spare[:max(0, receives - len(receive))])
    return plant, qg.events(horizon=N, inputs=m, outputs=p, measure=measure,
                            receive=sorted(receive), forget=forget)


def brute_margin(plant, s, *, cap: int):
    """The margin by enumeration, or None past ``cap`` realizations."""
    events = receive_events(s)
    done = 0
    for size in range(len(events) + 1):
        done += comb(len(events), size)
        if done > cap:
            return None, done
        for lost in itertools.combinations(events, size):
            if not decide(plant, realize(s, lost=lost), method="theorem"):
                return size - 1, done
    return len(events), done


def timed(f, repeat: int):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return out, min(times), max(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cap", type=int, default=20000)
    args = parser.parse_args()
    print(f"{'receives':>8} {'N,m,p':>8} {'margin':>6} {'lemma s (best..worst)':>22} "
          f"{'realizations':>12} {'enumeration s':>14} {'ratio':>8}")
    for receives, N, m, p in CASES:
        plant, s = instance(receives, N, m, p, seed=receives)
        receives = len(receive_events(s))
        r, best, worst = timed(lambda plant=plant, s=s: robust_qi(plant, s, drops="max"), args.repeat)
        (margin, count), b_best, _ = timed(lambda plant=plant, s=s: brute_margin(plant, s, cap=args.cap), 1)
        if margin is not None:
            assert margin == r.margin, (margin, r.margin)
            tail = f"{count:>12} {b_best:>14.3f} {b_best / best:>8.0f}"
        else:
            tail = f"{'> ' + str(args.cap):>12} {'(not run)':>14} {'':>8}"
        print(f"{receives:>8} {f'{N},{m},{p}':>8} {r.margin:>6} "
              f"{f'{best:.4f}..{worst:.4f}':>22} {tail}")


if __name__ == "__main__":
    main()
