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
``kind = "blocks"`` and ``parameters = {"from": <the original kind>}``.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from . import binary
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
        ``kind="blocks"``, ``parameters={"from": structure.kind}``.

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
    """
    deltas = _patterns(plant, structure, arithmetic=arithmetic, rtol=rtol)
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
    the most, for small structures).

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
    removed: list[tuple[int, int]] = []
    while True:
        tally = qi.tally(S)
        if tally is None:
            break
        best = tally.max()
        candidates = np.argwhere(tally == best)  # in stacked order
        times = candidates[:, 0] // m
        worst = tuple(int(x) for x in candidates[int(np.argmax(times == times.max()))])
        S[worst] = False
        removed.append(worst)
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
        T = np.array(S[:N * m, :N * p])
        T[r, s] = True
        first = T[np.flatnonzero(self.Delta[s])].any(axis=0)
        last = T[:, np.flatnonzero(self.Delta[:, r])].any(axis=1)
        return not (first & ~T[r]).any() and not (last & ~T[:, s]).any()

    def tally(self, S: np.ndarray) -> np.ndarray | None:
        r"""For each entry of :math:`\mathbf S`, the number of violated entries it is a link
        of; None when there is none (QI).

        :math:`(r, s)` is violated when :math:`\mathbf S(r, s) = 0` but
        :math:`\mathbf S(r, i)\,\boldsymbol\Delta(i, l)\,\mathbf S(l, s) = 1` for some
        :math:`i, l`.  A first link :math:`(r, i)` forces the violated :math:`(r, s)` with
        :math:`\varphi(i, s) = 1`, :math:`\varphi = \boldsymbol\Delta\mathbf S`; a last
        link :math:`(l, s)` those with :math:`(\mathbf S\boldsymbol\Delta)(r, l) = 1`.
        The counts are products of 0/1 matrices in float64 restricted to the violated
        rows and columns: sums of ones below :math:`2^{53}`, hence exact."""
        causal, phi = self._excess(S)
        E = binary.excess(binary.product(causal, phi), causal)
        if not E.any():
            return None
        rows, cols = np.flatnonzero(E.any(axis=1)), np.flatnonzero(E.any(axis=0))
        Ef = E[np.ix_(rows, cols)].astype(np.float64)
        out = np.zeros(S.shape, dtype=np.int64)
        left = Ef @ phi[:, cols].T.astype(np.float64)  # (r, i): sum_s E(r, s) phi(i, s)
        out[rows, :causal.shape[1]] += (left * causal[rows]).astype(np.int64)
        chained = binary.product(causal[rows], self.Delta)  # (S Delta)(r, l), r violated
        right = chained.T.astype(np.float64) @ Ef  # (l, s): sum_r (S Delta)(r, l) E(r, s)
        out[:causal.shape[0], cols] += (right * causal[:, cols]).astype(np.int64)
        return out
