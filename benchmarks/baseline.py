"""Today's algorithms before issue 15, kept verbatim as the baselines of
``benchmarks/explain.py`` and ``benchmarks/nearest.py`` (and of the equivalence checks
there): the per-entry listing loops of the ``theorem``, ``product`` and ``elementwise``
methods, ``explain``, ``close_stacked`` (re-packing the prefix at every k) and
``maximal_subset`` with its whole-matrix argmax and row/column recomputations.

Not part of the package; nothing in ``qigraph`` imports it.
"""

# ruff: noqa: E501, E741

from __future__ import annotations

import numpy as np

from qigraph import binary
from qigraph.explanation import Chain
from qigraph.nearest import _as_blocks, _patterns
from qigraph.plant import Plant
from qigraph.report import Violation
from qigraph.structure import InformationStructure

Found = dict
Outcome = tuple


def _first(found, limit):
    return len(found), [found[key] for key in sorted(found)[:limit]]


def _theorem(plant: Plant, structure: InformationStructure, deltas, *,
             limit: int | None) -> Outcome:
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S, B = structure.stacked(), structure.blocks()
    count, found = 0, {}
    for k in range(1, N):
        for h in range(1, k + 1):
            S_kh = B[k, h]
            for g in range(h):
                l = h - g - 1  # noqa: E741 - the paper's h - g - 1; j runs over 0..l
                count += l + 1
                T = binary.product(S_kh, deltas[g])
                if not T.any():
                    continue
                left = binary.product(T, S[l * m:(l + 1) * m, :(l + 1) * p])
                for a, col in np.argwhere(binary.excess(left, S[k * m:(k + 1) * m, :(l + 1) * p])):
                    j, b = divmod(int(col), p)
                    key = (k, j, int(a), b)
                    if key in found:
                        continue
                    d = int(np.flatnonzero(T[a] & B[l, j][:, b])[0])
                    c = int(np.flatnonzero(S_kh[a] & deltas[g][:, d])[0])
                    found[key] = Violation(k=k, h=h, g=g, j=j, a=int(a), c=c, d=d, b=b)
    return count, *_first(found, limit)


def _product(plant: Plant, structure: InformationStructure, deltas, *,
             limit: int | None) -> Outcome:
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    if N < 2:
        return 0, 0, []
    S = structure.stacked()
    # Only the causal parts take part, packed: phi = bold Delta bold S, block rows
    # h = 1..N-1 over inner blocks l = 0..N-2; Phi = bold S phi, block rows k = 1..N-1
    # over inner blocks h = 1..N-1; then Phi <= S on those rows.
    Delta = _packed_delta(deltas, N=N, m=m, p=p)
    phi = binary.or_product(Delta, binary.Packed.of(S[:(N - 1) * m, :N * p]))
    Phi = binary.or_product(binary.Packed.of(S[m:N * m, p:N * p]), phi)
    excess = Phi.excess(binary.Packed.of(S[m:N * m, :N * p]))
    violations: list[Violation] = []
    for k in range(1, N):  # entries (k, j, a, b) in order, until `limit` are listed
        if limit is not None and len(violations) >= limit:
            break
        block = excess.row_range((k - 1) * m, k * m).unpack().reshape(m, N, p)
        for j, a, b in zip(*(x.tolist() for x in np.nonzero(block.transpose(1, 0, 2))),
                           strict=True):
            if limit is not None and len(violations) >= limit:
                break
            col = j * p + b
            i = np.flatnonzero(S[k * m + a, p:N * p] & phi.column(col))[0]
            h, c = divmod(p + int(i), p)
            moved = np.flatnonzero(Delta.row((h - 1) * p + c) & S[:(N - 1) * m, col])[0]
            l, d = divmod(int(moved), m)  # noqa: E741
            violations.append(Violation(k=k, h=h, g=h - l - 1, j=j, a=a, c=c, d=d, b=b))
    return N * (N - 1) // 2, excess.count(), violations


def _packed_delta(deltas, *, N: int, m: int, p: int) -> binary.Packed:
    r"""Block rows :math:`h = 1..N-1`, block columns :math:`l = 0..N-2` of bold
    :math:`\boldsymbol\Delta` (block :math:`\Delta_{h-l-1}` for :math:`l < h`), packed
    one block row at a time."""
    # strip block q is Delta_{N-2-q} for q <= N-2, zero after: block row h is the window
    # of blocks N-1-h .. 2N-3-h.
    strip = np.zeros((p, (2 * N - 2) * m), dtype=bool)
    for g in range(N - 1):
        strip[:, (N - 2 - g) * m:(N - 1 - g) * m] = deltas[g]
    words = np.concatenate([binary.pack(strip[:, (N - 1 - h) * m:(2 * N - 2 - h) * m])
                            for h in range(1, N)])
    return binary.Packed(words, (N - 1) * m)


def _elementwise(plant: Plant, structure: InformationStructure, deltas, *,
                 limit: int | None) -> Outcome:
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S = structure.stacked()
    Delta = np.zeros((p * (N + 1), m * (N + 1)), dtype=bool)  # bold Delta, blocks (h, l)
    for h in range(1, N + 1):
        for l in range(h):  # noqa: E741
            Delta[h * p:(h + 1) * p, l * m:(l + 1) * m] = deltas[h - l - 1]
    count, found = 0, {}
    for i, jj in np.argwhere(Delta):  # S(k,i) Delta(i,jj) S(jj,l) (1 - S(k,l)) = 0
        rows = np.flatnonzero(S[:, i])
        cols = np.flatnonzero(S[jj, :])
        count += rows.size * cols.size
        missing = ~S[np.ix_(rows, cols)]
        if not missing.any():
            continue
        h, c = divmod(int(i), p)
        l, d = divmod(int(jj), m)  # noqa: E741
        for r, s in np.argwhere(missing):
            (k, a), (j, b) = divmod(int(rows[r]), m), divmod(int(cols[s]), p)
            found.setdefault((k, j, a, b),
                             Violation(k=k, h=h, g=h - l - 1, j=j, a=a, c=c, d=d, b=b))
    return count, *_first(found, limit)


def close_stacked(S: np.ndarray, deltas, *, horizon: int, inputs: int, outputs: int
                  ) -> np.ndarray:
    r"""The QI closure of a stacked structure, one block row at a time.

    Block row :math:`k` of :math:`\mathbf S\boldsymbol\Delta\mathbf S` is
    :math:`\sum_{h \le k} S_{k,h}\,\varphi_h` with
    :math:`\varphi_h = \sum_{l < h}\Delta_{h-l-1} S_{l,\cdot}`, which involves only block
    rows :math:`l < h \le k`.  So the rows can be closed in time order: row :math:`k` is
    iterated to its fixpoint :math:`S_{k,\cdot} \leftarrow S_{k,\cdot} + S_{k,\cdot}\varphi`
    while the rows before it, and hence :math:`\varphi_1..\varphi_k`, are final.  Each
    added entry is forced (the iteration is monotone), so the result is the least
    fixpoint.

    Parameters
    ----------
    S : ndarray of bool, (m(N+1), p(N+1))
        A causal stacked structure with zero last block row and column.
    deltas : sequence of ndarray
        :math:`\Delta_0, \dots, \Delta_{N-2}`, each ``(p, m)``.
    horizon, inputs, outputs : int
        :math:`N`, :math:`m`, :math:`p`.

    Returns
    -------
    ndarray of bool
        A new array, the closure.

    Examples
    --------
    One input, one output, :math:`\Delta_0 = 1`: knowing :math:`y_0` at time 0 and
    :math:`y_1` at time 1 forces knowing :math:`y_0` at time 1.

    >>> S = np.zeros((3, 3), bool); S[0, 0] = S[1, 1] = True
    >>> close_stacked(S, [np.ones((1, 1), bool)], horizon=2, inputs=1, outputs=1).astype(int)
    array([[1, 0, 0],
           [1, 1, 0],
           [0, 0, 0]])
    """
    N, m, p = horizon, inputs, outputs
    S = np.array(S, dtype=bool)
    if N < 2:
        return S
    toeplitz = np.concatenate([deltas[g] for g in reversed(range(N - 1))], axis=1)
    phi = np.zeros((N * p, N * p), dtype=bool)
    for k in range(1, N):
        # phi block row k = sum_g Delta_g S_{k-g-1, .}: rows < k, already closed.
        phi[k * p:(k + 1) * p, :k * p] = binary.product(toeplitz[:, -m * k:], S[:m * k, :k * p])
        row = S[k * m:(k + 1) * m, :(k + 1) * p]
        while True:
            grown = row | binary.product(row[:, p:], phi[p:(k + 1) * p, :(k + 1) * p])
            if np.array_equal(grown, row):
                break
            row = grown
        S[k * m:(k + 1) * m, :(k + 1) * p] = row
    return S


def explain(plant, structure, *, arithmetic="exact", rtol=None):
    """The old ``qigraph.explain``: the product method's per-entry listing, one
    Chain per violation, the closure's additions by a Python loop; returns
    (chains, added)."""
    from qigraph.plant import NUMERIC_RTOL

    rtol = NUMERIC_RTOL if rtol is None else rtol
    N = structure.horizon
    deltas = plant.markov_patterns(max(N - 1, 0), arithmetic=arithmetic, rtol=rtol)
    _, violated, violations = _product(plant, structure, deltas, limit=None)
    chains = tuple(Chain.of(v) for v in violations)
    added = ()
    if violated:
        closed = close_stacked(structure.stacked(), deltas, horizon=N,
                               inputs=structure.inputs, outputs=structure.outputs)
        m, p = structure.inputs, structure.outputs
        added = tuple((int(r) // m, int(s) // p, int(r) % m, int(s) % p) for r, s in
                      np.argwhere(closed & ~structure.stacked()))
        added = tuple(sorted(added))
    return chains, added


def maximal_subset(plant: Plant, structure: InformationStructure, *, arithmetic: str = "exact",
                   rtol: float | None = None) -> InformationStructure:
    r"""A maximal QI sub-structure of ``structure``: maximal, not necessarily maximum.

    Greedy removal guided by violations: while the structure is not QI, every violation
    :math:`(k, h, g, j, a, c, d, b)` names two entries of :math:`\mathbf S` whose chain
    forces the missing :math:`S_{k,j}(a, b)`, namely :math:`S_{k,h}(a, c)` and
    :math:`S_{h-g-1,j}(d, b)`; the entry that is a link of the most violated entries is
    removed
    (ties: the later in time, then the first in stacked order).  Then removed entries
    are offered back, one at a time in stacked order, and kept when the structure stays
    QI, in passes until a pass adds nothing.  So the result :math:`\underline{\mathbf S}`
    is QI, :math:`\underline{\mathbf S} \le \mathbf S`, and for every entry
    :math:`e` of :math:`\mathbf S` not in it, :math:`\underline{\mathbf S} + e` is not QI.
    A QI sub-structure with more entries may exist (:func:`maximum_subset` finds one with
    the most, for small structures).  The tallies are kept up to date through the
    removals rather than recomputed (a few passes over :math:`\mathbf S` per removal):
    about a second for a few thousand entries.

    Parameters
    ----------
    plant, structure, arithmetic, rtol
        As for :func:`closure`.

    Returns
    -------
    InformationStructure
        ``kind="blocks"``, ``parameters={"from": structure.kind}``; ``structure`` itself
        (as blocks) when it is QI.

    Examples
    --------
    >>> import qigraph as qg
    >>> problem = qg.load("examples/not-qi-forgetting.toml")
    >>> inner = maximal_subset(problem.plant, problem.structure)
    >>> qg.check(problem.plant, inner).qi, inner.issubset(problem.structure)
    (True, True)
    >>> int(problem.structure.stacked().sum() - inner.stacked().sum())
    1
    """
    deltas = _patterns(plant, structure, arithmetic=arithmetic, rtol=rtol)
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    qi = _QITest(deltas, horizon=N, inputs=m, outputs=p)
    S = np.array(structure.stacked())
    removed = _Tally(S, qi).remove_greedily()
    removed.sort()
    grown = True
    while grown:
        grown = False
        for entry in removed:
            if S[entry]:
                continue
            if qi.addable(S, entry):
                S[entry] = True
                grown = True
    return _as_blocks(S, structure)


class _QITest:
    r"""QI of many stacked structures against one :math:`\boldsymbol\Delta`, through the
    shared kernel: :math:`\mathbf S\boldsymbol\Delta\mathbf S \le \mathbf S` on the causal
    part (block rows and columns :math:`0..N-1`)."""

    def __init__(self, deltas, *, horizon: int, inputs: int, outputs: int):
        N, m, p = horizon, inputs, outputs
        self.N, self.m, self.p = N, m, p
        Delta = np.zeros((p * N, m * N), dtype=bool)
        for h in range(1, N):
            for l in range(h):  # noqa: E741 - the paper's h - g - 1
                Delta[h * p:(h + 1) * p, l * m:(l + 1) * m] = deltas[h - l - 1]
        self.Delta = Delta

    def _excess(self, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        N, m, p = self.N, self.m, self.p
        causal = S[:N * m, :N * p]
        phi = binary.product(self.Delta, causal)
        return causal, phi

    def __call__(self, S: np.ndarray) -> bool:
        causal, phi = self._excess(S)
        return binary.leq(binary.product(causal, phi), causal)

    def addable(self, S: np.ndarray, entry: tuple[int, int]) -> bool:
        r"""Whether :math:`\mathbf S + E_{r,s}` is QI, for a QI :math:`\mathbf S`.

        A violating chain of :math:`\mathbf S' = \mathbf S + E_{r,s}` that did not use
        :math:`(r, s)` would be one of :math:`\mathbf S`, so it uses it as its first
        link, and then :math:`(\boldsymbol\Delta\mathbf S')(s, \cdot) \le
        \mathbf S'(r, \cdot)` must fail, or as its last, and then
        :math:`(\mathbf S'\boldsymbol\Delta)(\cdot, r) \le \mathbf S'(\cdot, s)` must
        fail."""
        r, s = entry
        N, m, p = self.N, self.m, self.p
        T = S[:N * m, :N * p]
        row, col = T[r].copy(), T[:, s].copy()  # of S + E_{r,s}
        row[s] = col[r] = True
        # The rows l with Delta(s, l) = 1 and the columns i with Delta(i, r) = 1 are not
        # r and s (Delta(s, r) = 0 by causality), so there S + E_{r,s} is S.
        first = T[np.flatnonzero(self.Delta[s])].any(axis=0)
        last = T[:, np.flatnonzero(self.Delta[:, r])].any(axis=1)
        return not (first & ~row).any() and not (last & ~col).any()


def _counts(X: np.ndarray, Y: np.ndarray, *, dtype=np.int32) -> np.ndarray:
    """The integer product of two 0/1 (or small nonnegative integer) matrices, through
    float64 BLAS: every partial sum is an integer below :math:`2^{53}` (at most the inner
    dimension times the largest entry), so each count is exact."""
    return (X.astype(np.float64) @ Y.astype(np.float64)).astype(dtype)


class _Tally:
    r"""The greedy removal of :func:`maximal_subset`, with its counts kept up to date.

    On the causal part of :math:`\mathbf S` (changed in place):
    :math:`P = \boldsymbol\Delta\mathbf S` and :math:`R = \mathbf S\boldsymbol\Delta`
    as counts (so :math:`\varphi = \mathrm{Struct}(P)`), the number of chains
    :math:`W = \mathbf S\boldsymbol\Delta\mathbf S`, the violated entries
    :math:`E = \mathrm{Struct}(W) \wedge \neg\mathbf S`, and the two tallies
    :math:`F = E\varphi^T` (how many violated entries :math:`(r, s)` the first link
    :math:`(r, i)` forces) and :math:`G = \mathrm{Struct}(R)^T E` (likewise for the
    last link :math:`(l, s)`).  An entry's tally is :math:`F + G` where it is in
    :math:`\mathbf S`.

    Removing :math:`e = (r_0, c_0)` changes :math:`P` in column :math:`c_0` only,
    :math:`R` in row :math:`r_0`, :math:`W` in row :math:`r_0` (by
    :math:`P(c_0, \cdot)`) and column :math:`c_0` (by :math:`R(\cdot, r_0)`; the chain
    through :math:`e` twice would need :math:`\boldsymbol\Delta(c_0, r_0) \ne 0`, which
    causality forbids), hence :math:`E` in that row and column; :math:`F` changes in row
    :math:`r_0` and, elsewhere, only through the term :math:`s = c_0`, and :math:`G` in
    column :math:`c_0` and, elsewhere, only through the term :math:`r = r_0`.  So one
    removal costs a few passes over the matrix instead of two matrix products, and
    the removals are the same as recomputing every tally from scratch.  The counts
    other than :math:`W` are at most a dimension of :math:`\mathbf S`, so int32.
    """

    def __init__(self, S: np.ndarray, qi: _QITest):
        N, m, p = qi.N, qi.m, qi.p
        self.m = m
        self.S = S[:N * m, :N * p]  # a view: removals change S
        Delta = qi.Delta
        self.Delta = Delta
        self.P = _counts(Delta, self.S)
        self.R = _counts(self.S, Delta)
        self.W = _counts(self.S, self.P, dtype=np.int64)  # up to rows x columns
        self.phi, self.chained = self.P > 0, self.R > 0
        self.E = (self.W > 0) & ~self.S
        self.F = _counts(self.E, self.phi.T)
        self.G = _counts(self.chained.T, self.E)

    def remove_greedily(self) -> list[tuple[int, int]]:
        """Remove the most-tallied entry (ties: the later in time, then the first in
        stacked order) until no entry is violated; return the removed entries."""
        removed = []
        while self.E.any():
            tally = self.F + self.G
            tally[~self.S] = 0
            best = tally == tally.max()
            rows = np.flatnonzero(best.any(axis=1))
            r = int(rows[np.searchsorted(rows, rows[-1] // self.m * self.m)])
            worst = (r, int(np.argmax(best[r])))
            self.remove(worst)
            removed.append(worst)
        return removed

    def remove(self, entry: tuple[int, int]) -> None:
        r0, c0 = entry
        S, E, F, G = self.S, self.E, self.F, self.G
        S[r0, c0] = False
        self.W[r0] -= self.P[c0]  # P(c0, .) and R(., r0) do not involve the entry
        self.W[:, c0] -= self.R[:, r0]
        self.P[:, c0] -= self.Delta[:, r0]
        self.R[r0] -= self.Delta[c0]
        old_phi, old_chained = self.phi[:, c0].copy(), self.chained[r0].copy()
        old_row, old_col = E[r0].copy(), E[:, c0].copy()
        self.phi[:, c0] = self.P[:, c0] > 0
        self.chained[r0] = self.R[r0] > 0
        E[r0] = (self.W[r0] > 0) & ~S[r0]
        E[:, c0] = (self.W[:, c0] > 0) & ~S[:, c0]
        # F = E phi^T: rows other than r0 change through s = c0 only; row r0 anew.
        F[np.ix_(np.flatnonzero(old_col), np.flatnonzero(old_phi))] -= 1
        F[np.ix_(np.flatnonzero(E[:, c0]), np.flatnonzero(self.phi[:, c0]))] += 1
        F[r0] = self.phi[:, np.flatnonzero(E[r0])].sum(axis=1)
        # G = chained^T E: columns other than c0 change through r = r0 only; column c0 anew.
        G[np.ix_(np.flatnonzero(old_chained), np.flatnonzero(old_row))] -= 1
        G[np.ix_(np.flatnonzero(self.chained[r0]), np.flatnonzero(E[r0]))] += 1
        G[:, c0] = self.chained[np.flatnonzero(E[:, c0])].sum(axis=0)


def check(plant, structure, *, max_violations=1000):
    """``qigraph.check(plant, structure, method="product")`` as it was: the same patterns
    and report, through the per-entry listing of the old ``_product``."""
    from qigraph.plant import require_compatible
    from qigraph.report import QIReport

    require_compatible(plant, structure)
    deltas = plant.markov_patterns(max(structure.horizon - 1, 0))
    count, violated, violations = _product(plant, structure, deltas, limit=max_violations)
    return QIReport(qi=not violated, method="product", arithmetic="exact", inequalities=count,
                    violations=tuple(violations), violated_entries=violated)
