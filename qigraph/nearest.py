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
from .plant import ARITHMETICS, NUMERIC_RTOL, Plant, require_compatible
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
    if within is not None:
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
