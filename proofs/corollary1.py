r"""Corollary 1 (fixed sensing), as printed and as corrected, against Definition 2.

**Corollary 1.** With :math:`S_{k,j} = S` for all :math:`0 \le j \le k \le N-1`,
Problem 2 is convex (QI) iff :math:`S\Delta_gS \le S` for all :math:`g \in [0, n-1]`.

Enumerated: every plant with entries in a small set (:mod:`proofs._plants`), every
sensing matrix :math:`S \in \{0,1\}^{m\times p}`, every horizon :math:`N \in [1, n+2]`.
Each case is decided four ways: the printed test (:math:`g \in [0, n-1]`), the
corrected test (:math:`g \in [0, \min(n, N-1) - 1]`, ``docs/theory.rst``), Definition 2
on the stacked matrices (:mod:`proofs._definition`), and qigraph's
``check(method="corollary")`` and ``method="theorem"`` (once per distinct pattern
sequence).  Also checked on every plant: the Cayley-Hamilton step of the proof,
:math:`\Delta_v \le \sum_{i=0}^{n-1}\Delta_i` for :math:`v \in [n, n+2]`.

The documented finding: the printed test ignores the horizon and is stricter than QI
for :math:`N \le n`; its smallest counterexample with :math:`N \ge 2` is :math:`n = 2`,
:math:`A = [[0,0],[1,0]]`, :math:`B = C = I`, :math:`S = I`, :math:`N = 2`.  The script
fails on any disagreement other than "printed says not QI, definition says QI, with
:math:`N \le n`", and on any disagreement of the corrected test.
"""

from __future__ import annotations

import numpy as np

from . import Tally, main_for
from . import _definition as D
from ._plants import family

__all__ = ["run", "FAMILIES_QUICK", "FAMILIES_FULL"]

FAMILIES_QUICK = ((1, 1, 1, (-1, 0, 1)), (1, 1, 2, (-1, 0, 1)), (1, 2, 1, (-1, 0, 1)),
                  (1, 2, 2, (-1, 0, 1)), (2, 1, 1, (-1, 0, 1)), (2, 1, 2, (-1, 0, 1)),
                  (2, 2, 1, (-1, 0, 1)), (2, 2, 2, (0, 1)))
"""``(n, m, p, values)`` in quick mode."""

FAMILIES_FULL = FAMILIES_QUICK[:-1] + ((2, 2, 2, (-1, 0, 1)), (3, 1, 1, (0, 1)),
                                       (3, 2, 1, (0, 1)), (3, 1, 2, (0, 1)),
                                       (1, 3, 3, (-1, 0, 1)), (2, 3, 1, (-1, 0, 1)),
                                       (3, 2, 2, (0, 1)))
"""``(n, m, p, values)`` in the full run."""

API_LIMIT = {True: 4_000, False: 200_000}
"""Most (sequence, S, N) triples per family sent through qigraph.check."""


def _printed(S, patterns, g_max: int) -> np.ndarray:
    """:math:`S\\Delta_gS \\le S` for :math:`g \\in [0, g_{max}-1]`, batched over the
    pattern sequences."""
    ok = np.ones(len(patterns), dtype=bool)
    for g in range(g_max):
        ok &= ~(D.bool_product(D.bool_product(S, patterns[:, g]), S) & ~S).any(axis=(1, 2))
    return ok


def _sensing_stacked(S, N: int) -> np.ndarray:
    m, p = S.shape
    return D.stacked_s({(k, j): S for k in range(N) for j in range(k + 1)}, N, m, p)


def run(*, quick: bool) -> object:
    import qigraph as qg

    tally = Tally(
        "Corollary 1",
        "with S_{k,j} = S for all j <= k, Problem 2 is convex iff S Delta_g S <= S for "
        "all g in [0, n-1]")
    disagreements = []  # (n, m, p, N, weight, S, example index, family)
    total_cases = 0
    for n, m, p, values in (FAMILIES_QUICK if quick else FAMILIES_FULL):
        fam = family(n, m, p, values, n + 3)
        tally.expect(fam.cayley_hamilton == fam.plants,
                     f"Cayley-Hamilton step fails for {fam.plants - fam.cayley_hamilton} "
                     f"plants of (n, m, p) = {(n, m, p)}")
        cases = printed_bad = corrected_bad = api = 0
        horizons = range(1, n + 3)
        budget = API_LIMIT[quick]
        for S in D.all_binary(m, p):
            printed = _printed(S, fam.patterns, n)
            for N in horizons:
                corrected = _printed(S, fam.patterns, min(n, N - 1))
                delta = D.stacked_delta(fam.patterns[:, :N], N)
                definition = D.is_qi(_sensing_stacked(S, N), delta)
                w = fam.weight
                cases += int(w.sum())
                corrected_bad += int(w[corrected != definition].sum())
                for u in np.flatnonzero(printed != definition):
                    printed_bad += int(w[u])
                    disagreements.append((n, m, p, N, int(w[u]), S, u, fam,
                                          bool(printed[u]), bool(definition[u])))
                if budget >= len(fam.weight):
                    budget -= len(fam.weight)
                    st = qg.sensing(S, horizon=N)
                    for u in range(len(fam.weight)):
                        plant = qg.Plant(*(x[u] for x in fam.example))
                        for method in ("corollary", "theorem"):
                            got = qg.check(plant, st, method=method).qi
                            tally.expect(got == bool(definition[u]),
                                         f"qg.check({method}) differs from Definition 2 "
                                         f"at (n, m, p, N) = {(n, m, p, N)}, S = "
                                         f"{S.astype(int).tolist()}")
                        api += 1
        total_cases += cases
        tally.expect(corrected_bad == 0, f"corrected test disagrees with Definition 2 on "
                     f"{corrected_bad} cases of (n, m, p) = {(n, m, p)}")
        tally.verified.append(
            f"{fam.label()}, {len(fam.weight)} distinct pattern sequences, "
            f"{fam.cancellations} with a cancellation; x {2 ** (m * p)} S x N in 1..{n + 2}"
            f" = {cases} cases: corrected test = Definition 2 on all; printed test wrong "
            f"on {printed_bad}; Cayley-Hamilton step holds for all {fam.plants} plants"
            + (f"; {api} (sequence, S, N) also through qg.check corollary+theorem"
               if api else ""))
    tally.verified.append(f"{total_cases} (plant, S, N) cases in all")
    _classify(tally, disagreements)
    _documented(tally)
    return tally.done()


def _classify(tally: Tally, disagreements) -> None:
    wrong_way = [d for d in disagreements if d[8] or not d[9] or d[3] > d[0]]
    tally.expect(not wrong_way, f"{len(wrong_way)} disagreements of the printed test are not "
                 "'stricter for N <= n' (e.g. " + (str(wrong_way[0][:4]) if wrong_way else "")
                 + ")")
    weight = sum(d[4] for d in disagreements)
    where = ", ".join(f"N = {N}, n = {n}" for N, n in sorted({(d[3], d[0])
                                                             for d in disagreements}))
    tally.findings.append(
        f"the printed Corollary 1 disagrees with Definition 2 on {weight} enumerated cases, "
        f"every one with N <= n and the printed test saying NOT QI where the structure is "
        f"QI (it happens at {where})")
    long = [d for d in disagreements if d[3] >= 2]
    if tally.expect(bool(long), "no disagreement with N >= 2 found"):
        smallest = min((d[0], d[3], d[1] + d[2]) for d in long)
        tally.expect(smallest == (2, 2, 4), f"smallest N >= 2 disagreement is {smallest}")
        small_mp = [d for d in long if min(d[1], d[2]) == 1 or d[0] == 1]
        tally.expect(not small_mp, "a disagreement with N >= 2 and n = 1 or min(m, p) = 1")
        tally.findings.append(
            "smallest disagreement with N >= 2: n = 2, m = p = 2, N = 2 (none with n = 1 or "
            "min(m, p) = 1, for any enumerated N); "
            f"{sum(d[4] for d in long if d[:4] == (2, 2, 2, 2))} such (plant, S) cases "
            "among the enumerated plants")
    tally.findings.append(
        "corrected test g in [0, min(n, N-1) - 1] (qigraph's sensing_test) agrees with "
        "Definition 2 on every case; the two coincide for N >= n + 1")


def _documented(tally: Tally) -> None:
    """The two counterexamples of docs/theory.rst, checked directly."""
    import qigraph as qg

    for A, B, C, S, N in (([[0, 0], [1, 0]], np.eye(2, dtype=int), np.eye(2, dtype=int),
                           np.eye(2, dtype=bool), 2),
                          ([[1]], [[1, 1]], [[1], [1]], np.eye(2, dtype=bool), 1)):
        n = len(A)
        pats = np.array(D.markov_patterns(A, B, C, max(n, N)))
        printed = bool(_printed(S, pats[None], n)[0])
        definition = bool(D.is_qi(_sensing_stacked(S, N), D.stacked_delta(pats[None, :N], N)
                                  )[0])
        plant = qg.Plant(A, B, C)
        api = qg.check(plant, qg.sensing(S, horizon=N), method="corollary").qi
        tally.expect(not printed and definition and api,
                     f"documented counterexample A = {A}, N = {N} is not one")
        later = qg.check(plant, qg.sensing(S, horizon=n + 1)).qi
        tally.findings.append(
            f"documented counterexample A = {np.asarray(A).tolist()}, "
            f"B = {np.asarray(B).tolist()}, C = {np.asarray(C).tolist()}, S = I, N = {N}: "
            f"printed test says not QI, Definition 2 and qg.check say QI; with N = {n + 1} "
            f"qg.check says {'QI' if later else 'not QI'}")


if __name__ == "__main__":
    main_for(run)
