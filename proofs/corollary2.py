r"""Corollary 2 (sensing and communication) against Definition 2, exhaustively small.

**Corollary 2.** With :math:`S_{k,j} = Z^{\min(\mathcal D(Z), k-j)}S` (Lemma 4),
Problem 2 is convex (QI) iff :math:`S\Delta_gZ^rS \le Z^{g+r+1}S` for all
:math:`g \in [0, n-1]`, :math:`r \in [0, \mathcal D(Z)]` with :math:`g + r \le N-2`.

Enumerated: every plant with entries in a small set (:mod:`proofs._plants`), every
:math:`S \in \{0,1\}^{m\times p}`, every :math:`Z \in \{0,1\}^{m\times m}` with
:math:`Z \ge I`, every horizon :math:`N \in [1, n + \mathcal D(Z) + 2]`.  Each case is
decided by the printed test (with :math:`\mathcal D(Z)` and with Definition 3's literal
:math:`\mathcal D(Z) + 1`), by Definition 2 on the stacked matrices built from Lemma 4's
formula (:mod:`proofs._definition`), and, within a budget, by qigraph's
``check(method="corollary")`` and ``method="theorem"``.
"""

from __future__ import annotations

import numpy as np

from . import Tally, main_for
from . import _definition as D
from ._plants import family
from .lemma_encoding import communication_topologies, diameter_by_powers

__all__ = ["run", "FAMILIES_QUICK", "FAMILIES_FULL"]

FAMILIES_QUICK = ((1, 1, 1, (-1, 0, 1)), (2, 2, 1, (-1, 0, 1)), (1, 2, 2, (-1, 0, 1)),
                  (1, 2, 3, (-1, 0, 1)), (1, 3, 2, (-1, 0, 1)), (2, 2, 2, (0, 1)),
                  (2, 2, 3, (0, 1)))
r"""``(n, m, p, values)`` in quick mode.  With one input or one output every structure of
the class is QI (:math:`S\Delta_gZ^rS` is :math:`S` times a scalar, or :math:`Z^{g+r+1}S`
times one), so those families are kept to one each."""

FAMILIES_FULL = FAMILIES_QUICK + ((2, 2, 2, (-1, 0, 1)), (2, 3, 2, (0, 1)),
                                  (1, 3, 3, (-1, 0, 1)), (3, 2, 2, (0, 1)))
"""``(n, m, p, values)`` in the full run."""

API_LIMIT = {True: 3_000, False: 100_000}
"""Most (sequence, S, Z, N) cases per family sent through qigraph.check."""


def _conditions(S, ZrS, patterns, *, n: int, r_max: int) -> dict:
    r"""Whether :math:`S\Delta_gZ^rS \le Z^{g+r+1}S` holds, per ``(g, r)``, batched over
    the pattern sequences; ``ZrS[r]`` is :math:`Z^rS`."""
    out = {}
    for g in range(n):
        SD = D.bool_product(S, patterns[:, g])
        for r in range(r_max + 1):
            left = D.bool_product(SD, ZrS[r])
            out[g, r] = ~(left & ~ZrS[g + r + 1]).any(axis=(1, 2))
    return out


def _printed(conditions: dict, *, n: int, N: int, diameter: int, size: int) -> np.ndarray:
    """(17) as printed: every ``(g, r)`` with ``g <= n-1``, ``r <= diameter``,
    ``g + r <= N-2``."""
    ok = np.ones(size, dtype=bool)
    for g in range(n):
        for r in range(diameter + 1):
            if g + r <= N - 2:
                ok &= conditions[g, r]
    return ok


def _stacked(ZrS, N: int, diameter: int) -> np.ndarray:
    m, p = ZrS[0].shape
    blocks = {(k, j): ZrS[min(diameter, k - j)] for k in range(N) for j in range(k + 1)}
    return D.stacked_s(blocks, N, m, p)


def run(*, quick: bool) -> object:
    import qigraph as qg

    tally = Tally(
        "Corollary 2",
        "with S_{k,j} = Z^min(D(Z),k-j) S, Problem 2 is convex iff S Delta_g Z^r S <= "
        "Z^(g+r+1) S for all g in [0,n-1], r in [0,D(Z)] with g + r <= N-2")
    total = weak_total = 0
    for n, m, p, values in (FAMILIES_QUICK if quick else FAMILIES_FULL):
        Zs = communication_topologies(m)
        diameters = [diameter_by_powers(Z) for Z in Zs]
        n_max = n + max(diameters) + 2
        fam = family(n, m, p, values, n_max)
        w = fam.weight
        cases = bad = literal_bad = weak_bad = api = qi = 0
        budget = API_LIMIT[quick]
        plants = None
        deltas = {N: D.stacked_delta(fam.patterns[:, :N], N) for N in range(1, n_max + 1)}
        for Z, d in zip(Zs, diameters, strict=True):
            powers = [D.bool_power(Z, r) for r in range(n + d + 3)]
            for S in D.all_binary(m, p):
                ZrS = [D.bool_product(P, S) for P in powers]
                conditions = _conditions(S, ZrS, fam.patterns, n=n, r_max=d + 1)
                for N in range(1, n + d + 3):
                    printed = _printed(conditions, n=n, N=N, diameter=d, size=len(w))
                    literal = _printed(conditions, n=n, N=N, diameter=d + 1, size=len(w))
                    weak = _printed(conditions, n=n, N=N, diameter=0, size=len(w))
                    definition = D.is_qi(_stacked(ZrS, N, d), deltas[N])
                    cases += int(w.sum())
                    qi += int(w[definition].sum())
                    bad += int(w[printed != definition].sum())
                    literal_bad += int(w[literal != definition].sum())
                    weak_bad += int(w[weak != definition].sum())
                    for u in np.flatnonzero(printed != definition)[:1]:
                        tally.expect(False, f"Corollary 2 differs from Definition 2 at (n, m, "
                                     f"p, N) = {(n, m, p, N)}, S = {S.astype(int).tolist()}, "
                                     f"Z = {Z.astype(int).tolist()}, plant "
                                     f"{[x[u].tolist() for x in fam.example]}")
                    if budget >= len(w):
                        budget -= len(w)
                        st = qg.sensing_communication(S, Z, horizon=N)
                        if plants is None:
                            plants = [qg.Plant(*(x[u] for x in fam.example))
                                      for u in range(len(w))]
                        for u, plant in enumerate(plants):
                            for method in ("corollary", "theorem"):
                                got = qg.check(plant, st, method=method).qi
                                tally.expect(got == bool(definition[u]),
                                             f"qg.check({method}) differs from Definition 2 "
                                             f"at (n, m, p, N) = {(n, m, p, N)}")
                            api += 1
        total += cases
        weak_total += weak_bad
        tally.expect(literal_bad == 0, f"reading D(Z) as Definition 3 literally (+1) changes "
                     f"{literal_bad} verdicts at (n, m, p) = {(n, m, p)}")
        tally.verified.append(
            f"{fam.label()} ({len(w)} distinct pattern sequences) x {2 ** (m * p)} S x "
            f"{len(Zs)} Z >= I x N in 1..n+D(Z)+2 = {cases} cases, {qi} QI: printed "
            f"Corollary 2 = Definition 2 on all ({bad} disagreements), also with D(Z) + 1"
            + (f"; {api} (sequence, S, Z, N) also through qg.check corollary+theorem"
               if api else ""))
    tally.verified.append(f"{total} (plant, S, Z, N) cases in all")
    tally.expect(weak_total > 0, "the enumeration cannot tell r = 0 alone from (17)")
    tally.verified.append(
        f"power check: the same test with r = 0 only (no communication terms) disagrees "
        f"with Definition 2 on {weak_total} of these cases")
    tally.findings.append(
        "none in the test itself: (17) as printed equals Definition 2 on every case "
        "(its g + r <= N - 2 already accounts for the horizon, unlike Corollary 1)")
    tally.findings.append(
        "typo in the statement: Z in {0,1}^(m x p) must be m x m (Z^r S and Z >= I_m "
        "need it square); the last line of the necessity proof drops the final S of "
        "Z^(g*+r*+1) S")
    return tally.done()


if __name__ == "__main__":
    main_for(run)
