r"""Theorem 1 for time-varying plants, exhaustively: every structure and every set of
block patterns :math:`\Delta_{h,l}`.

**Theorem 1 (time-varying).** For :math:`x_{k+1} = A_k x_k + B_k u_k + D_k w_k`,
:math:`y_k = C_k x_k + H_k w_k`, :math:`\mathcal S` is QI with respect to
:math:`\mathbf{CB}` iff :math:`S_{k,h}\Delta_{h,l}S_{l,j} \le S_{k,j}` for all
:math:`k \in [1, N-1]`, :math:`j \in [0, k-1]`, :math:`h \in [j+1, k]`,
:math:`l \in [j, h-1]`, where :math:`\Delta_{h,l} = \mathrm{Struct}(C_h A_{h-1} \cdots
A_{l+1} B_l)`.  (The paper's proof never uses that block :math:`(h, l)` depends on
:math:`h - l` only: it writes :math:`\mathbf S \boldsymbol\Delta \mathbf S \le \mathbf S`
block by block.  With :math:`l = h - g - 1` these are the time-invariant inequalities.)

What is enumerated, for each size :math:`(m, p, N)`:

* every structure: all :math:`2^{mpN(N+1)/2}` choices of the blocks :math:`S_{k,j}`,
  :math:`0 \le j \le k \le N-1`;
* every pattern set: all :math:`2^{pmN(N-1)/2}` choices of :math:`\Delta_{h,l}`,
  :math:`0 \le l < h \le N-1` (block row :math:`N` is zero: no :math:`C_N`, and
  :math:`\mathbf S`'s last block column is zero anyway).  Every such set is the pattern
  set of a time-varying plant (:func:`chain_plant`), so this covers every plant as far
  as QI can tell plants apart.

For each case the violated entries of Definition 2 (:math:`\mathbf S\boldsymbol\Delta
\mathbf S \le \mathbf S` by integer products of the stacked matrices, batched over all
structures) equal the entries at which the inequalities above fail: equal sets, not just
verdicts.  On a budget of cases qigraph's ``check`` (``theorem``, ``product``,
``elementwise``, ``graph``) on :func:`chain_plant`'s plant lists the same entries, and
the plant's exact patterns are the enumerated set.
"""

from __future__ import annotations

import itertools

import numpy as np

from . import Tally, main_for

__all__ = ["run", "chain_plant", "SIZES_QUICK", "SIZES_FULL"]

SIZES_QUICK = ((1, 1, 1), (1, 1, 2), (1, 1, 3), (1, 1, 4), (1, 2, 2), (2, 1, 2), (1, 2, 3),
               (2, 1, 3))
"""``(m, p, N)`` in quick mode."""

SIZES_FULL = SIZES_QUICK + ((2, 2, 2), (1, 1, 5), (1, 3, 2), (3, 1, 2))
"""``(m, p, N)`` in the full run."""

API_LIMIT = {True: 300, False: 3000}
"""Cases per size sent through qigraph.check, by quick."""


def chain_plant(blocks: dict, *, N: int, m: int, p: int):
    r"""A time-varying plant (lists A, B, C of N matrices) whose exact patterns are
    ``blocks`` (``{(h, l): (p, m) bool}``, the others zero).

    One state per one of :math:`\Delta_{h,l}(c, d)`: :math:`B_l` puts :math:`u_l^d` into
    it, :math:`A_t` keeps it for :math:`l < t < h` and clears it at :math:`t = h`, and only
    :math:`C_h` reads it, into output :math:`c`.  Entries are 0 or 1, so nothing cancels.
    (An isolated extra state keeps :math:`n \ge 1`.)
    """
    ones = [(h, l, c, d) for (h, l), M in sorted(blocks.items())  # noqa: E741
            for c, d in zip(*np.nonzero(M), strict=True)]
    n = len(ones) + 1
    A = np.zeros((N, n, n), dtype=np.int64)
    B = np.zeros((N, n, m), dtype=np.int64)
    C = np.zeros((N, p, n), dtype=np.int64)
    for s, (h, l, c, d) in enumerate(ones, start=1):  # noqa: E741
        B[l, s, d] = 1
        for t in range(l + 1, h):
            A[t, s, s] = 1
        C[h, c, s] = 1
    return [M.tolist() for M in A], [M.tolist() for M in B], [M.tolist() for M in C]


def _all_structures(m: int, p: int, N: int) -> np.ndarray:
    """Every structure as a stacked bool array, ``(count, m(N+1), p(N+1))``."""
    cells = [(k * m + a, j * p + b) for k in range(N) for j in range(k + 1)
             for a in range(m) for b in range(p)]
    count = 1 << len(cells)
    bits = ((np.arange(count)[:, None] >> np.arange(len(cells))[None, :]) & 1).astype(bool)
    S = np.zeros((count, m * (N + 1), p * (N + 1)), dtype=bool)
    for t, (r, c) in enumerate(cells):
        S[:, r, c] = bits[:, t]
    return S


def _pattern_sets(m: int, p: int, N: int):
    """Every set of blocks Delta_{h,l}, l < h <= N-1: the stacked bold Delta and the dict."""
    places = [(h, l) for h in range(1, N) for l in range(h)]  # noqa: E741
    for bits in itertools.product((False, True), repeat=len(places) * p * m):
        blocks = {hl: np.array(bits[t * p * m:(t + 1) * p * m], dtype=bool).reshape(p, m)
                  for t, hl in enumerate(places)}
        Delta = np.zeros((p * (N + 1), m * (N + 1)), dtype=bool)
        for (h, l), M in blocks.items():  # noqa: E741
            Delta[h * p:(h + 1) * p, l * m:(l + 1) * m] = M
        yield Delta, blocks


def _definition(S: np.ndarray, Delta: np.ndarray) -> np.ndarray:
    """Definition 2's violated entries for every structure: (S Delta S) & ~S."""
    Si = S.astype(np.int32)
    return ((Si @ Delta.astype(np.int32) @ Si) > 0) & ~S


def _theorem(S: np.ndarray, blocks: dict, *, m: int, p: int, N: int) -> np.ndarray:
    """The entries at which the time-varying inequalities fail, for every structure."""
    out = np.zeros_like(S)
    for k in range(1, N):
        for j in range(k):
            for h in range(j + 1, k + 1):
                for l in range(j, h):  # noqa: E741
                    S_kh = S[:, k * m:(k + 1) * m, h * p:(h + 1) * p].astype(np.int32)
                    S_lj = S[:, l * m:(l + 1) * m, j * p:(j + 1) * p].astype(np.int32)
                    fail = (S_kh @ blocks[h, l].astype(np.int32) @ S_lj) > 0
                    out[:, k * m:(k + 1) * m, j * p:(j + 1) * p] |= (
                        fail & ~S[:, k * m:(k + 1) * m, j * p:(j + 1) * p])
    return out


def run(*, quick: bool) -> object:
    import qigraph as qg

    tally = Tally(
        "Theorem 1, time-varying",
        "S is QI w.r.t. CB iff S_{k,h} Delta_{h,l} S_{l,j} <= S_{k,j} for all k in "
        "[1, N-1], j in [0, k-1], h in [j+1, k], l in [j, h-1], with Delta_{h,l} = "
        "Struct(C_h A_{h-1} ... A_{l+1} B_l)")
    rng = np.random.default_rng(0)
    for m, p, N in (SIZES_QUICK if quick else SIZES_FULL):
        S = _all_structures(m, p, N)
        sets = list(_pattern_sets(m, p, N))
        budget = API_LIMIT[quick]
        cases = api = 0
        per_set = max(1, budget // max(len(sets), 1))
        for Delta, blocks in sets:
            definition = _definition(S, Delta)
            theorem = _theorem(S, blocks, m=m, p=p, N=N)
            bad = np.flatnonzero((definition != theorem).any(axis=(1, 2)))
            cases += len(S)
            tally.expect(bad.size == 0, f"(m, p, N) = {(m, p, N)}: {bad.size} structures "
                         "where the inequalities and Definition 2 differ")
            if api >= budget:
                continue
            A, B, C = chain_plant(blocks, N=N, m=m, p=p)
            plant = qg.Plant(A, B, C)
            got = plant.markov_patterns(0)
            tally.expect(all(np.array_equal(got.block(h, l), M)
                             for (h, l), M in blocks.items()),  # noqa: E741
                         f"the chain plant's patterns differ at (m, p, N) = {(m, p, N)}")
            for u in rng.choice(len(S), size=min(per_set, len(S)), replace=False):
                st = qg.InformationStructure.from_stacked(S[u], horizon=N, inputs=m,
                                                          outputs=p)
                expected = {(int(r) // m, int(c) // p, int(r) % m, int(c) % p)
                            for r, c in np.argwhere(definition[u])}
                for method in ("theorem", "product", "elementwise", "graph"):
                    report = qg.check(plant, st, method=method, max_violations=None)
                    tally.expect({v.entry for v in report.violations} == expected,
                                 f"qg.check({method}) differs from Definition 2 at "
                                 f"(m, p, N) = {(m, p, N)}")
                api += 1
        tally.verified.append(f"(m, p, N) = {(m, p, N)}: {len(S)} structures x {len(sets)} pattern "
                       f"sets = {cases} cases, entry sets equal; {api} through qigraph.check "
                       "(4 methods) on chain plants")
    return tally.done()


if __name__ == "__main__":
    main_for(run)
