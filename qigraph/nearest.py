r"""The nearest QI structures: the QI closure of :math:`\mathbf S` and QI sub-structures.

When :math:`\mathrm{Sparse}(\mathbf S)` is not QI with respect to :math:`\mathbf{CB}`,
two structures nearby are:

* the **QI closure** :math:`\bar{\mathbf S}`, the smallest QI structure containing
  :math:`\mathbf S`.  QI structures are closed under intersection (if
  :math:`\mathbf S_1, \mathbf S_2` are QI and :math:`\mathbf S \le \mathbf S_1 \wedge \mathbf S_2`,
  then :math:`(\mathbf S_1 \wedge \mathbf S_2)\boldsymbol\Delta(\mathbf S_1 \wedge \mathbf S_2)
  \le \mathbf S_i\boldsymbol\Delta\mathbf S_i \le \mathbf S_i` for both), so it is unique:
  the least fixpoint of :math:`\mathbf S \leftarrow \mathbf S + \mathbf S\boldsymbol\Delta\mathbf S`
  (Rotkowitz and Martins).  Its added entries are the information that would restore
  convexity (an outer approximation, a larger controller class);
* a **maximal QI sub-structure** :math:`\underline{\mathbf S} \le \mathbf S`: QI, and no
  entry of :math:`\mathbf S` it left out can be added back on its own without losing QI.
  It is *maximal, not necessarily maximum*: another QI sub-structure may keep more
  entries, and different choices give different maximal ones.  :func:`maximum_subset`
  finds one with the most entries by exhaustive search, for small structures (an inner
  approximation: a smaller controller class for which design is convex).

Here :math:`\boldsymbol\Delta = \mathrm{Struct}(\mathbf{CB})` has block :math:`(h, l)`
equal to :math:`\Delta_{h-l-1}` for :math:`l < h`.  Every structure returned has
``kind = "blocks"`` and ``parameters = {"from": <the original kind>}``, except the
closure of a class whose closure stays in the class
(:data:`qigraph.classes.CLASS_CLOSURES`: ``delays``, ``time-varying-delays``), which is
a structure of that class with its parameters.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from . import binary
from .classes import CLASS_CLOSURES
from .errors import InvalidInputError
from .markov import as_patterns
from .plant import ARITHMETICS, NUMERIC_RTOL, Plant, as_plant, require_compatible
from .structure import InformationStructure

__all__ = ["closure", "close_stacked", "maximal_subset", "maximum_subset",
           "MAXIMUM_SUBSET_ENTRIES"]

MAXIMUM_SUBSET_ENTRIES = 18
"""The most entries a structure may have for :func:`maximum_subset`, which examines up to
:math:`2^{\\text{entries}}` sub-structures."""


def close_stacked(S: np.ndarray, deltas, *, horizon: int, inputs: int, outputs: int
                  ) -> np.ndarray:
    r"""The QI closure of a stacked structure, one block row at a time.

    Block row :math:`k` of :math:`\mathbf S\boldsymbol\Delta\mathbf S` is
    :math:`\sum_{h \le k} S_{k,h}\,\varphi_h` with
    :math:`\varphi_h = \sum_{l < h}\Delta_{h-l-1} S_{l,\cdot}`, which involves only block
    rows :math:`l < h \le k`.  So the rows can be closed in time order: row :math:`k` is
    taken to its fixpoint :math:`S_{k,\cdot} \leftarrow S_{k,\cdot} + S_{k,\cdot}\varphi`
    while the rows before it, and hence :math:`\varphi_1..\varphi_k`, are final.  One step
    reaches it: the rows before :math:`k` being closed,
    :math:`\varphi\varphi = \boldsymbol\Delta(\mathbf S\boldsymbol\Delta\mathbf S) \le
    \boldsymbol\Delta\mathbf S = \varphi` on them, so
    :math:`(S_{k,\cdot} + S_{k,\cdot}\varphi)\varphi \le S_{k,\cdot}\varphi`.  Each added
    entry is forced, so the result is the least fixpoint.  The closed rows and
    :math:`\varphi` are kept packed (:class:`qigraph.binary.Packed`) and appended to, one
    block row at a time.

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
    S = np.asarray(S, dtype=bool)
    if N < 2:
        return np.array(S)
    deltas = as_patterns(deltas)
    if deltas.time_varying:  # block row k of bold Delta over columns l < k, as it is
        Delta = deltas.stacked(N, outputs=p, inputs=m)
        row_of_delta = lambda k: Delta[k * p:(k + 1) * p, :k * m]  # noqa: E731
    else:  # the same row from the Toeplitz strip Delta_{N-2} .. Delta_0
        toeplitz = np.concatenate([deltas[g] for g in reversed(range(N - 1))], axis=1)
        row_of_delta = lambda k: toeplitz[:, -m * k:]  # noqa: E731
    # Kept packed, and appended to as the rows are closed: the rows of S and those of phi
    # (block row 0 of phi is zero).  Row l of S has its ones in columns < (l // m + 1) p,
    # so the first k m rows and ceil(k p / 64) words are S_{<k, <k} (the kernel takes
    # them as one contiguous copy, about a 32nd of the kernel's own work on them).
    rows = np.zeros((N * m, -(-N * p // 64)), dtype=np.uint64)
    rows[:m] = binary.pack(S[:m, :N * p])
    phi = np.zeros_like(rows, shape=(N * p, rows.shape[1]))
    for k in range(1, N):
        # phi block row k = sum_l Delta_{k,l} S_{l, .}: rows < k, already closed.
        used = -(-k * p // 64)
        phi[k * p:(k + 1) * p, :used] = binary.or_product(
            binary.Packed.of(np.ascontiguousarray(row_of_delta(k))),
            binary.Packed(np.ascontiguousarray(rows[:m * k, :used]), k * p)).words
        # row <- row + row phi: one step reaches the fixpoint, since phi phi <= phi.
        used = -(-(k + 1) * p // 64)
        reach = binary.Packed(np.ascontiguousarray(phi[:(k + 1) * p, :used]), (k + 1) * p)
        row = binary.pack(S[k * m:(k + 1) * m, :(k + 1) * p])
        rows[k * m:(k + 1) * m, :used] = row | binary.or_product(
            binary.Packed(row, (k + 1) * p), reach).words
    out = np.array(S)  # the closure only adds entries
    step = max(1, (1 << 24) // (N * p))
    for start in range(0, N * m, step):
        stop = min(N * m, start + step)
        out[start:stop, :N * p] |= binary.unpack(rows[start:stop], N * p)
    return out


def closure(plant: Plant, structure: InformationStructure, *, arithmetic: str = "exact",
            rtol: float | None = None) -> InformationStructure:
    r"""The QI closure: the smallest QI structure containing ``structure``.

    .. math::

        \bar{\mathbf S} = \min\{\mathbf S' \ge \mathbf S :
        \mathbf S'\boldsymbol\Delta\mathbf S' \le \mathbf S'\}

    computed by :func:`close_stacked`.  It is unique because QI structures are closed
    under intersection; it equals ``structure`` iff ``structure`` is QI.

    Parameters
    ----------
    plant : Plant
    structure : InformationStructure
    arithmetic : {"exact", "structural", "numeric"}
        How :math:`\Delta_g` is computed.  The structural closure contains the exact one
        and is QI for every plant with the plant's graph.
    rtol : float, optional
        Tolerance of the numeric arithmetic (default :data:`qigraph.NUMERIC_RTOL`).

    Returns
    -------
    InformationStructure
        For a class of :data:`qigraph.classes.CLASS_CLOSURES` (``delays``,
        ``time-varying-delays``), a structure of that class, computed on its
        parameters (the same set of entries: the least QI structure containing a delay
        structure is a delay structure); else ``kind="blocks"``,
        ``parameters={"from": structure.kind}``.

    Examples
    --------
    The paper's Example 1 with :math:`y_0^3` forgotten at time 2: the closure gives it
    back, and nothing else.

    >>> import qigraph as qg
    >>> problem = qg.load("examples/not-qi-forgetting.toml")
    >>> closed = closure(problem.plant, problem.structure)
    >>> np.argwhere(closed.stacked() & ~problem.structure.stacked()).tolist()
    [[4, 2]]
    >>> qg.check(problem.plant, closed).qi, closed.kind
    (True, 'blocks')

    A delay structure stays one: which links must be how fast.

    >>> plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])       # input 0 moves output 1
    >>> closed = closure(plant, qg.delays([[0, "inf"], ["inf", 1]], horizon=4))
    >>> closed.kind, closed.parameters["delays"].tolist()
    ('delays', [[0.0, inf], [2.0, 1.0]])
    """
    deltas = _patterns(plant, structure, arithmetic=arithmetic, rtol=rtol)
    within = CLASS_CLOSURES.get(structure.kind)
    if within is not None and not deltas.time_varying:  # stated with Delta_g
        return within(structure, deltas)
    S = close_stacked(structure.stacked(), deltas, horizon=structure.horizon,
                      inputs=structure.inputs, outputs=structure.outputs)
    return _as_blocks(S, structure)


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
    removals, each update touching only the entries whose tally changes, and the most
    tallied entry is found from a cache of each row's maximum (``docs/performance.rst``
    gives the figures).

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
    S = np.array(structure.stacked())
    tally = _Tally(S, _QITest(deltas, horizon=N, inputs=m, outputs=p))
    removed = sorted(tally.remove_greedily())
    grown = True
    while grown:
        grown = False
        for entry in removed:
            if not S[entry] and tally.addable(entry):
                tally.add(entry)
                grown = True
    return _as_blocks(S, structure)


def maximum_subset(plant: Plant, structure: InformationStructure, *, arithmetic: str = "exact",
                   rtol: float | None = None) -> InformationStructure:
    r"""A QI sub-structure of ``structure`` with the most entries, by exhaustive search.

    Sub-structures are examined by the number of entries removed, 0, 1, 2, ..., each
    size in lexicographic order of the removed stacked entries, and the first QI one is
    returned (the empty structure is QI, so the search ends).

    Parameters
    ----------
    plant, structure, arithmetic, rtol
        As for :func:`closure`.

    Returns
    -------
    InformationStructure
        ``kind="blocks"``, ``parameters={"from": structure.kind}``.

    Raises
    ------
    InvalidInputError
        When ``structure`` has more than :data:`MAXIMUM_SUBSET_ENTRIES` entries.

    Examples
    --------
    >>> import qigraph as qg
    >>> plant = qg.Plant([[0]], [[1]])
    >>> S = qg.InformationStructure.from_blocks({(0, 0): [[1]], (1, 1): [[1]]},
    ...                                        horizon=2, inputs=1, outputs=1)
    >>> int(maximum_subset(plant, S).stacked().sum())
    1
    """
    deltas = _patterns(plant, structure, arithmetic=arithmetic, rtol=rtol)
    entries = [tuple(map(int, e)) for e in np.argwhere(structure.stacked())]
    if len(entries) > MAXIMUM_SUBSET_ENTRIES:
        raise InvalidInputError(
            "structure", expected=f"at most {MAXIMUM_SUBSET_ENTRIES} entries for the exact "
            "search of maximum_subset (use maximal_subset)", found=f"{len(entries)} entries")
    qi = _QITest(deltas, horizon=structure.horizon, inputs=structure.inputs,
                 outputs=structure.outputs)
    full = np.array(structure.stacked())
    for size in range(len(entries) + 1):
        for dropped in combinations(entries, size):
            S = full.copy()
            for e in dropped:
                S[e] = False
            if qi(S):
                return _as_blocks(S, structure)
    raise AssertionError("unreachable: the empty structure is QI")  # pragma: no cover


# -- helpers ----------------------------------------------------------------------------------

def _patterns(plant: Plant, structure: InformationStructure, *, arithmetic: str,
              rtol: float | None) -> tuple[np.ndarray, ...]:
    if arithmetic not in ARITHMETICS:
        raise InvalidInputError("arithmetic", expected="one of " + ", ".join(ARITHMETICS),
                                found=repr(arithmetic))
    plant = as_plant(plant)
    require_compatible(plant, structure)
    return plant.markov_patterns(max(structure.horizon - 1, 0), arithmetic=arithmetic,
                                 rtol=NUMERIC_RTOL if rtol is None else rtol)


def _as_blocks(S: np.ndarray, structure: InformationStructure) -> InformationStructure:
    return InformationStructure(S, horizon=structure.horizon, inputs=structure.inputs,
                                outputs=structure.outputs, kind="blocks",
                                parameters={"from": structure.kind})


class _QITest:
    r"""QI of many stacked structures against one :math:`\boldsymbol\Delta`, through the
    shared kernel: :math:`\mathbf S\boldsymbol\Delta\mathbf S \le \mathbf S` on the causal
    part (block rows and columns :math:`0..N-1`)."""

    def __init__(self, deltas, *, horizon: int, inputs: int, outputs: int):
        N, m, p = horizon, inputs, outputs
        self.N, self.m, self.p = N, m, p
        self.Delta = as_patterns(deltas).stacked(N, outputs=p, inputs=m)

    def _excess(self, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        N, m, p = self.N, self.m, self.p
        causal = S[:N * m, :N * p]
        phi = binary.product(self.Delta, causal)
        return causal, phi

    def __call__(self, S: np.ndarray) -> bool:
        causal, phi = self._excess(S)
        return binary.leq(binary.product(causal, phi), causal)


def _counts(X: np.ndarray, Y: np.ndarray, *, dtype=np.int32) -> np.ndarray:
    """The integer product of two 0/1 (or small nonnegative integer) matrices, through
    float64 BLAS: every partial sum is an integer below :math:`2^{53}` (at most the inner
    dimension times the largest entry), so each count is exact."""
    return (X.astype(np.float64) @ Y.astype(np.float64)).astype(dtype)


_OFF = -(1 << 30)
"""Added to the tallies of the entries outside S, so that none of them is ever the largest."""


class _Tally:
    r"""The greedy removal of :func:`maximal_subset`, with its counts kept up to date.

    On the causal part of :math:`\mathbf S` (changed in place):
    :math:`P = \boldsymbol\Delta\mathbf S` and :math:`R = \mathbf S\boldsymbol\Delta`
    as counts (so :math:`\varphi = \mathrm{Struct}(P)`, and ``chained`` is
    :math:`\mathrm{Struct}(R)`), the number of chains
    :math:`W = \mathbf S\boldsymbol\Delta\mathbf S`, the violated entries
    :math:`E = \mathrm{Struct}(W) \wedge \neg\mathbf S`, and the tallies
    :math:`T = E\varphi^T + \mathrm{Struct}(R)^T E`: :math:`(E\varphi^T)(r, i)` counts
    the violated entries :math:`(r, s)` that the first link :math:`(r, i)` forces,
    :math:`(\mathrm{Struct}(R)^T E)(l, s)` those that the last link :math:`(l, s)` forces.
    Outside :math:`\mathbf S` the tally is shifted by ``_OFF``, so it never wins;
    ``best[r]`` and ``at[r]`` are the largest tally in row :math:`r` and the first column
    that has it.

    Removing :math:`e = (r_0, c_0)` changes :math:`P` in column :math:`c_0` only,
    :math:`R` in row :math:`r_0`, :math:`W` in row :math:`r_0` (by
    :math:`P(c_0, \cdot)`) and column :math:`c_0` (by :math:`R(\cdot, r_0)`; the chain
    through :math:`e` twice would need :math:`\boldsymbol\Delta(c_0, r_0) \ne 0`, which
    causality forbids).  So everything but :math:`E(r_0, c_0)` can only fall:
    :math:`\varphi` loses some :math:`(i, c_0)`, ``chained`` some :math:`(r_0, l)`,
    :math:`E` some entries of row :math:`r_0` and of column :math:`c_0`, and
    :math:`E(r_0, c_0)` is set when a chain still forces it.  Each of these changes
    :math:`T` by a product of two index sets, applied to those entries only
    (:meth:`remove`), so the tallies stay exactly those recomputed from scratch.  A row's
    cached maximum is recomputed only when the entry ``at[r]`` fell, for row
    :math:`r_0`, and where it is in column :math:`c_0`: the only tallies that rise are
    in row :math:`r_0` and column :math:`c_0`.  The counts are int32: those other than
    :math:`W` are at most the sum of the two dimensions of :math:`\mathbf S`, and
    :math:`W` at most their product (int64 when that does not fit).
    """

    def __init__(self, S: np.ndarray, qi: _QITest):
        N, m, p = qi.N, qi.m, qi.p
        self.m = m
        self.S = S[:N * m, :N * p]  # a view: removals change S
        Delta = qi.Delta
        self.Delta, self.DeltaT = Delta, np.ascontiguousarray(Delta.T)
        self.P = _counts(Delta, self.S)
        self.R = _counts(self.S, Delta)
        rows, cols = self.S.shape  # W(r, s) <= cols * rows: int32 unless that overflows
        self.W = _counts(self.S, self.P, dtype=np.int32 if rows * cols < 2**31 else np.int64)
        self.phiT = np.ascontiguousarray((self.P > 0).T)
        self.chained = self.R > 0
        self.E = (self.W > 0) & ~self.S
        self.violated = int(np.count_nonzero(self.E))
        self.T = _counts(self.E, self.phiT) + _counts(self.chained.T, self.E)
        self.T[~self.S] += _OFF
        self.flat = self.T.reshape(-1)
        self.best = self.T.max(axis=1, initial=_OFF)
        self.at = self.T.argmax(axis=1)
        self._mark = np.zeros(self.S.shape[1], dtype=bool)  # scratch: a set of columns
        self._rows = np.zeros(self.S.shape[0], dtype=bool)  # and a set of rows

    def _fall(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Lower the tallies of ``rows x cols`` by one; return the rows whose cached
        maximum was one of them."""
        if not rows.size or not cols.size:
            return rows[:0]
        self.flat[(rows[:, None] * self.T.shape[1] + cols).ravel()] -= 1
        self._mark[cols] = True
        hit = rows[self._mark[self.at[rows]]]
        self._mark[cols] = False
        return hit

    def remove_greedily(self) -> list[tuple[int, int]]:
        """Remove the most-tallied entry (ties: the later in time, then the first in
        stacked order) until no entry is violated; return the removed entries."""
        removed = []
        while self.violated:
            rows = np.flatnonzero(self.best == self.best.max())
            r = int(rows[np.searchsorted(rows, rows[-1] // self.m * self.m)])
            worst = (r, int(self.at[r]))
            self.remove(worst)
            removed.append(worst)
        return removed

    def remove(self, entry: tuple[int, int]) -> None:
        """Remove an entry of :math:`\\mathbf S` and bring every count up to date."""
        r0, c0 = entry
        S, E, T, W = self.S, self.E, self.T, self.W
        S[r0, c0] = False
        T[r0, c0] += _OFF
        W[r0] -= self.P[c0]  # P(c0, .) and R(., r0) do not involve the entry
        W[:, c0] -= self.R[:, r0]
        self.P[:, c0] -= self.DeltaT[r0]
        self.R[r0] -= self.Delta[c0]
        lost_phi = np.flatnonzero(self.phiT[c0] & (self.P[:, c0] == 0))
        lost_chained = np.flatnonzero(self.chained[r0] & (self.R[r0] == 0))
        col = np.flatnonzero(E[:, c0])  # E before the removal: neither holds (r0, c0)
        row = np.flatnonzero(E[r0])
        cleared_col = col[W[col, c0] == 0]
        cleared_row = row[W[r0, row] == 0]
        forced = bool(W[r0, c0] > 0)
        # E phi^T, one change at a time: phi(., c0) loses lost_phi (with the old E(., c0));
        # E(., c0) loses cleared_col; E(r0, .) loses cleared_row; E(r0, c0) is set.
        hits = [self._fall(col, lost_phi)]
        self.phiT[c0, lost_phi] = False
        reach = np.flatnonzero(self.phiT[c0])
        hits.append(self._fall(cleared_col, reach))
        if cleared_row.size:
            T[r0] -= self.phiT[cleared_row].sum(axis=0, dtype=np.int32)
        if forced:
            T[r0, reach] += 1
        # chained^T E likewise: chained(r0, .) loses lost_chained (with the old E(r0, .));
        # E(r0, .) loses cleared_row; E(., c0) loses cleared_col; E(r0, c0) is set.
        hits.append(self._fall(lost_chained, row))
        self.chained[r0, lost_chained] = False
        chained = np.flatnonzero(self.chained[r0])
        hits.append(self._fall(chained, cleared_row))
        if cleared_col.size:
            T[:, c0] -= self.chained[cleared_col].sum(axis=0, dtype=np.int32)
        if forced:
            T[chained, c0] += 1
        E[cleared_col, c0] = False
        E[r0, cleared_row] = False
        E[r0, c0] = forced
        self.violated += forced - cleared_col.size - cleared_row.size
        # The cached maxima: rescan the rows whose maximum fell, row r0 and the rows whose
        # maximum is in column c0; elsewhere a tally rose only in column c0.
        marked = self._rows
        marked[r0] = True
        marked[self.at == c0] = True
        for rows in hits:
            marked[rows] = True
        rescan = np.flatnonzero(marked)
        marked[rescan] = False
        tallies = T[rescan]
        self.at[rescan] = at = tallies.argmax(axis=1)
        self.best[rescan] = tallies[np.arange(rescan.size), at]
        if forced:
            value = T[chained, c0]
            better = (value > self.best[chained]) | (
                (value == self.best[chained]) & (c0 < self.at[chained]))
            self.best[chained[better]], self.at[chained[better]] = value[better], c0

    def addable(self, entry: tuple[int, int]) -> bool:
        r"""Whether :math:`\mathbf S + E_{r,s}` is QI, for a QI :math:`\mathbf S`.

        A violating chain of :math:`\mathbf S' = \mathbf S + E_{r,s}` that did not use
        :math:`(r, s)` would be one of :math:`\mathbf S`, so it uses it as its first
        link, and then :math:`(\boldsymbol\Delta\mathbf S')(s, \cdot) \le
        \mathbf S'(r, \cdot)` must fail, or as its last, and then
        :math:`(\mathbf S'\boldsymbol\Delta)(\cdot, r) \le \mathbf S'(\cdot, s)` must
        fail.  :math:`\boldsymbol\Delta(s, r) = 0` (causality), so these are
        :math:`P(s, \cdot)` and :math:`R(\cdot, r)` of :math:`\mathbf S`."""
        r, s = entry
        row, col = self.S[r].copy(), self.S[:, s].copy()  # of S + E_{r,s}
        row[s] = col[r] = True
        return not ((self.P[s] > 0) & ~row).any() and not ((self.R[:, r] > 0) & ~col).any()

    def add(self, entry: tuple[int, int]) -> None:
        """Add an entry back to :math:`\\mathbf S`, keeping :math:`P` and :math:`R` (all
        that :meth:`addable` reads) up to date."""
        r, s = entry
        self.S[r, s] = True
        self.P[:, s] += self.DeltaT[r]
        self.R[r] += self.Delta[s]
