r"""The reduction lemma of robust QI under lost packets (``qigraph.drops``), exhaustively.

Statement: for an ``events`` structure, the fewest lost receive events (with at most one
unplanned forget) whose realization is not QI is the fewest that remove one entry
:math:`e = (k, j, a, b)` of :math:`\mathbf S` while a witness of Theorem 1 at :math:`e`
keeps both its left-hand sides; :func:`qigraph.drops.robust_qi` computes it so, and
:func:`qigraph.drops.robust_closure` is the least reliable addition that makes every
realization QI.  Checked here against the enumeration of every realization, each decided
by Definition 2 (:mod:`proofs._definition`), on random small structures.
"""

from __future__ import annotations

import itertools
import random

import numpy as np

from . import ProofResult, Tally, main_for

__all__ = ["run", "smallest_breaking", "random_case", "all_forgets", "definition"]


def all_forgets(structure) -> list[tuple[int, int, int, int]]:
    """Every possible forget event (k, a, j, b) of the structure's sizes."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    return [(k, a, j, b) for k in range(N) for a in range(m) for j in range(k + 1)
            for b in range(p)]


def smallest_breaking(is_qi, structure, *, drops: int | None, faults: int = 0):
    """By enumeration: ``(size, lost, forgotten)`` of a realization with fewest lost
    receive events (then fewest forgets) that is not QI under ``is_qi``, among those with
    at most ``drops`` lost (None: any) and ``faults`` <= 1 forgets; None if all are QI."""
    from qigraph.drops import realize, receive_events

    receives = receive_events(structure)
    top = len(receives) if drops is None else min(drops, len(receives))
    forgets = [()] + ([(f,) for f in all_forgets(structure)] if faults else [])
    for size in range(top + 1):
        for extra in forgets:
            for lost in itertools.combinations(receives, size):
                if not is_qi(realize(structure, lost=lost, forgotten=extra)):
                    return size, lost, extra
    return None


def random_case(rng: random.Random, *, N: int, m: int, p: int, events: int):
    """A random plant (entries in {-1, 0, 1}) and events structure of those sizes."""
    import qigraph as qg

    n = rng.randint(1, 3)
    mat = lambda r, c: [[rng.choice((-1, 0, 0, 1)) for _ in range(c)] for _ in range(r)]  # noqa: E731
    plant = qg.Plant(mat(n, n), mat(n, m), mat(p, n))
    def later():
        k = rng.randrange(N)
        return (k, rng.randrange(m), rng.randint(0, k), rng.randrange(p))
    measure = [(rng.randrange(N), rng.randrange(m), rng.randrange(p))
               for _ in range(rng.randint(0, m * p))]
    receive = [later() for _ in range(events)]
    forget = [later() for _ in range(rng.randint(0, 2))]
    return plant, qg.events(horizon=N, inputs=m, outputs=p, measure=measure,
                            receive=receive, forget=forget)


def definition(plant, horizon: int):
    """``is_qi(structure)`` by Definition 2 (:mod:`proofs._definition`): shares nothing
    with qigraph's checker but the structure's blocks."""
    from ._definition import is_qi, markov_patterns, stacked_delta

    N = horizon
    delta = stacked_delta(markov_patterns(plant.A, plant.B, plant.C, N), N)

    def qi(structure) -> bool:
        S = np.zeros(delta.shape[::-1], dtype=bool)
        m, p = structure.inputs, structure.outputs
        for k in range(N):
            for j in range(k + 1):
                S[k * m:(k + 1) * m, j * p:(j + 1) * p] = structure.block(k, j)
        return bool(is_qi(S, delta))
    return qi


def run(*, quick: bool = False) -> ProofResult:
    """Exhaustive agreement on random small cases (fewer with ``quick``)."""
    from qigraph.drops import robust_closure, robust_qi

    tally = Tally("Robust QI reduction lemma (qigraph.drops)",
                  "the smallest realization with lost receptions (and at most one unplanned "
                  "forget) that breaks QI acts on one fact: it removes one entry of S and "
                  "keeps a witness's left-hand sides")
    rng = random.Random(14)
    cases = 60 if quick else 600
    sizes = [(3, 1, 1), (3, 2, 1), (3, 1, 2), (4, 2, 2)]
    agree = designs = 0
    for i in range(cases):
        N, m, p = sizes[i % len(sizes)]
        plant, st = random_case(rng, N=N, m=m, p=p, events=rng.randint(1, 6))
        qi = definition(plant, N)
        faults = i % 3 == 0
        found = smallest_breaking(qi, st, drops=None, faults=faults)
        r = robust_qi(plant, st, drops="max", faults=int(faults))
        expected_margin = r.receives if found is None else found[0] - 1
        ok = tally.expect(r.margin == expected_margin,
                          f"case {i}: margin {r.margin}, enumeration {expected_margin}")
        if found is not None and ok:
            from qigraph.drops import realize

            broken = realize(st, lost=r.lost, forgotten=r.forgotten)
            ok = tally.expect(len(r.lost) == found[0] and not qi(broken),
                              f"case {i}: breaking set {r.lost} {r.forgotten}")
        agree += ok
        if i % 4 == 0:
            D = rng.randint(0, 2)
            design = robust_closure(plant, st, drops=D, faults=int(faults))
            tally.expect(smallest_breaking(qi, design, drops=D, faults=faults) is None,
                         f"case {i}: the design for D={D} breaks")
            tally.expect(robust_qi(plant, design, drops=D, faults=int(faults)).robust,
                         f"case {i}: design not robust by the lemma")
            designs += 1
    tally.verified.append(f"{agree} of {cases} random events structures (N <= 4, m, p <= 2, up to "
                   "6 receive events, some with one memory fault): margin and a smallest "
                   "breaking set equal the enumeration of every realization decided by "
                   "Definition 2")
    tally.verified.append(f"{designs} robust designs: every realization within the budget is QI "
                   "by Definition 2")
    return tally.done()


if __name__ == "__main__":
    main_for(run)
