r"""Builders of the paper's classes of information structures and their reduced tests.

=========================== ===================================================== ==============
type                        :math:`S_{k,j}`                                       reduced test
=========================== ===================================================== ==============
``sensing``                 :math:`S`                                             Corollary 1
``sensing-communication``   :math:`Z^{\min(\mathcal D(Z), k-j)} S`                 Corollary 2
``delays``                  :math:`S_{k,l}(a,b) = 1 \iff l \le k - d_{ab}`        Corollary D
``time-varying-delays``     :math:`S_{k,l}(a,b) = 1 \iff l \le k - e_{ab}(k)`     Corollary E
``events``                  what was measured or received and not forgotten       none
=========================== ===================================================== ==============

The reduced tests are the paper's corollaries *with the horizon taken into account*:
Corollary 1 as printed asks :math:`S\Delta_g S \le S` for every :math:`g \le n-1`, but
Theorem 1 only involves :math:`g \le N-2`; for :math:`N \le n` the printed test is
stricter than QI (see ``docs/theory.rst``).  Here :math:`g` runs to
:math:`\min(n, N-1) - 1`, which is exact for every horizon.

The delay classes have reduced tests of their own, derived in ``docs/theory.rst``
("Delay structures"): Corollary D (:func:`delays_test`, and :func:`delays_qi` for many
delay matrices at once) and Corollary E (:func:`time_varying_delays_test`).  They work on
the parameters (delays, first lags, horizon) and never build the stacked
:math:`\mathbf S`.  Their QI closures stay in their class (:data:`CLASS_CLOSURES`):
the least QI structure containing a delay structure is a delay structure.
"""

from __future__ import annotations

import math
import numbers
import operator
from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction

import numpy as np

from . import binary
from .errors import InvalidInputError
from .limits import check_count, check_horizon, check_stacked
from .plant import NUMERIC_RTOL
from .rational import show
from .report import Violation
from .structure import InformationStructure

__all__ = [
    "sensing",
    "sensing_communication",
    "delays",
    "time_varying_delays",
    "events",
    "communication_diameter",
    "sensing_test",
    "sensing_communication_test",
    "first_lags",
    "delays_test",
    "delays_qi",
    "DELAYS_QI_CHUNK",
    "time_varying_delays_test",
    "EntryViolations",
    "delays_closure",
    "time_varying_delays_closure",
    "REDUCED_TESTS",
    "rebuild",
    "CLASS_CLOSURES",
]

INF = math.inf


def sensing(S, *, horizon: int) -> InformationStructure:
    r"""Fixed sensing topology: :math:`S_{k,j} = S` for all :math:`0 \le j \le k \le N-1`.

    Examples
    --------
    >>> st = sensing([[1, 0], [1, 1]], horizon=2)
    >>> st.kind, st.block(1, 0).astype(int).tolist()
    ('sensing', [[1, 0], [1, 1]])
    """
    S = binary.as_binary(S, key="S")
    m, p = S.shape
    N = _horizon(horizon)
    stacked = _zeros(m, p, N)
    for k in range(N):
        for j in range(k + 1):
            stacked[k * m:(k + 1) * m, j * p:(j + 1) * p] = S
    return InformationStructure._of_class(stacked, horizon=N, inputs=m, outputs=p,
                                          kind="sensing", parameters={"S": S})


def sensing_communication(S, Z, *, horizon: int) -> InformationStructure:
    r"""Sensing topology :math:`S` with communication :math:`Z` (Lemma 4).

    :math:`Z(i, l) = 1` iff controller :math:`i` hears controller :math:`l` each step;
    the diagonal is taken as 1 (memory).  ``Z`` may be a binary matrix (nested lists,
    numpy, scipy sparse) or a networkx graph on the inputs ``0..m-1`` whose edge
    ``(l, i)`` says that :math:`l` sends to :math:`i` (both ways for an undirected graph).  Then
    :math:`S_{k,j} = Z^{\min(\mathcal D(Z), k-j)} S`, where :math:`\mathcal D(Z)` is
    :func:`communication_diameter`.

    Examples
    --------
    >>> st = sensing_communication([[1, 0], [0, 1]], [[1, 1], [0, 1]], horizon=3)
    >>> st.parameters["diameter"], st.block(2, 2).astype(int).tolist()
    (1, [[1, 0], [0, 1]])
    >>> st.block(2, 1).astype(int).tolist()
    [[1, 1], [0, 1]]
    """
    S = binary.as_binary(S, key="S")
    m, p = S.shape
    Z = binary.as_binary(_hears(Z, inputs=m), key="Z", shape=(m, m)) | binary.identity(m)
    N = _horizon(horizon)
    D = communication_diameter(Z)
    stacked = _zeros(m, p, N)
    powers = _propagated(S, Z, count=N)
    for k in range(N):
        for j in range(k + 1):
            stacked[k * m:(k + 1) * m, j * p:(j + 1) * p] = powers[k - j]
    return InformationStructure._of_class(stacked, horizon=N, inputs=m, outputs=p,
                                          kind="sensing-communication",
                                          parameters={"S": S, "Z": Z, "diameter": D})


def delays(d, *, horizon: int) -> InformationStructure:
    r"""Fixed delays: :math:`S_{k,l}(a,b) = 1` iff :math:`l \le k - d_{ab}`.

    ``d`` is an ``(m, p)`` matrix of integers :math:`\ge 0` or ``"inf"`` (never known).

    Examples
    --------
    >>> st = delays([[0, 1], ["inf", 2]], horizon=3)
    >>> st.block(2, 0).astype(int).tolist(), st.block(2, 1).astype(int).tolist()
    ([[1, 1], [0, 1]], [[1, 1], [0, 0]])
    """
    N = _horizon(horizon)
    dd = _delay_matrix(d, key="delays")
    return _from_delays([dd] * N, horizon=N, kind="delays", parameters={"delays": dd})


def time_varying_delays(e, *, horizon: int) -> InformationStructure:
    r"""Time-varying delays: :math:`S_{k,l}(a,b) = 1` iff :math:`l \le k - e_{ab}(k)`.

    ``e`` is a list of :math:`N` matrices :math:`e(0), \dots, e(N-1)`, each ``(m, p)``
    with integers :math:`\ge 0` or ``"inf"``.

    Examples
    --------
    >>> st = time_varying_delays([[[0]], [[1]], [[0]]], horizon=3)
    >>> [st.block(1, j)[0, 0].item() for j in range(2)]
    [True, False]
    """
    N = _horizon(horizon)
    if not isinstance(e, list | tuple | np.ndarray):
        raise InvalidInputError("delays", expected=f"a list of {N} delay matrices (one per k)",
                                found=type(e).__name__)
    if len(e) != N:
        raise InvalidInputError("delays", expected=f"a list of {N} delay matrices (one per k)",
                                found=f"a list of {len(e)}")
    mats = [_delay_matrix(ek, key=f"delays[{k}]") for k, ek in enumerate(e)]
    shapes = {m.shape for m in mats}
    if len(shapes) > 1:
        raise InvalidInputError("delays", expected="matrices of one shape",
                                found=f"shapes {sorted(shapes)}")
    return _from_delays(mats, horizon=N, kind="time-varying-delays",
                        parameters={"delays": mats})


def events(*, horizon: int, inputs: int, outputs: int, measure=(), receive=(), forget=()
           ) -> InformationStructure:
    r"""An arbitrary structure told as events: measuring, receiving and forgetting.

    Each controller remembers what it knew one step earlier, unless it forgets it:
    at each time :math:`k`, first the ``forget`` events of time :math:`k` remove facts,
    then the ``measure`` and ``receive`` events of time :math:`k` add them.

    Parameters
    ----------
    horizon, inputs, outputs : int
        :math:`N`, :math:`m`, :math:`p`.
    measure : sequence of (k, a, b)
        Input :math:`a` measures :math:`y^b_k` at time :math:`k`.
    receive : sequence of (k, a, j, b)
        Input :math:`a` receives :math:`y^b_j` at time :math:`k \ge j`.
    forget : sequence of (k, a, j, b)
        From time :math:`k` on, input :math:`a` no longer knows :math:`y^b_j`.

    Examples
    --------
    The information structure of the paper's Example 1, as its text tells it
    (0-based: the paper's :math:`u^2` is input 1, :math:`y^1` is output 0):

    >>> st = events(horizon=3, inputs=2, outputs=3,
    ...     measure=[(0, 1, 0), (1, 0, 0), (1, 1, 0), (2, 0, 1)],
    ...     receive=[(1, 0, 0, 2), (1, 1, 0, 1), (1, 1, 0, 2),
    ...              (2, 0, 1, 2), (2, 0, 0, 0), (2, 0, 0, 1), (2, 1, 1, 1)],
    ...     forget=[(1, 1, 0, 0), (2, 1, 0, 1)])
    >>> st.block(1, 0).astype(int).tolist(), st.block(2, 0).astype(int).tolist()
    ([[0, 0, 1], [0, 1, 1]], [[1, 1, 1], [0, 0, 1]])
    """
    N = _horizon(horizon)
    for name, value in (("inputs", inputs), ("outputs", outputs)):
        check_count(value, key=name, minimum=1)
    m, p = int(inputs), int(outputs)
    stacked = _zeros(m, p, N)
    add = np.zeros((N, m, N, p), dtype=bool)  # add[k, a, j, b]
    drop = np.zeros((N, m, N, p), dtype=bool)
    lists = {}
    for name, items, width in (("measure", measure, 3), ("receive", receive, 4),
                               ("forget", forget, 4)):
        if not isinstance(items, list | tuple | np.ndarray):
            raise InvalidInputError(name, expected="a sequence of events",
                                    found=type(items).__name__)
        lists[name] = []
        for i, item in enumerate(items):
            k, a, j, b = _event(item, key=f"{name}[{i}]", width=width, N=N, m=m, p=p)
            (drop if name == "forget" else add)[k, a, j, b] = True
            lists[name].append((k, a, b) if width == 3 else (k, a, j, b))
    known = np.zeros((m, N, p), dtype=bool)
    for k in range(N):
        known = (known & ~drop[k]) | add[k]
        stacked[k * m:(k + 1) * m, :N * p] = known.reshape(m, N * p)
    return InformationStructure._of_class(stacked, horizon=N, inputs=m, outputs=p,
                                          kind="events", parameters=lists)


def _event(item, *, key: str, width: int, N: int, m: int, p: int) -> tuple[int, int, int, int]:
    fields = "(k, a, b)" if width == 3 else "(k, a, j, b)"
    try:
        values = [int(x) for x in item]
        ok = len(values) == width and all(
            isinstance(x, int | np.integer) and not isinstance(x, bool) for x in item)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidInputError(key, expected=f"{width} integers {fields}", found=repr(item))
    k, a, *rest = values
    j, b = (k, rest[0]) if width == 3 else rest
    if not (0 <= k < N and 0 <= a < m and 0 <= b < p and 0 <= j <= k):
        raise InvalidInputError(
            key, expected=f"{fields} with 0 <= j <= k < {N}, 0 <= a < {m}, 0 <= b < {p}",
            found=repr(list(item)))
    return k, a, j, b


def _hears(Z, *, inputs: int):
    """``Z`` as a matrix: a networkx graph's edge ``(l, i)`` is ``Z[i, l] = 1``."""
    if not (hasattr(Z, "nodes") and hasattr(Z, "edges") and hasattr(Z, "is_directed")):
        return Z
    nodes = list(Z.nodes)
    if any(isinstance(v, bool) or not isinstance(v, int | np.integer) or not 0 <= v < inputs
           for v in nodes):
        raise InvalidInputError("Z", expected=f"a graph on the inputs 0..{inputs - 1}",
                                found=f"nodes {show(nodes)}")
    out = np.zeros((inputs, inputs), dtype=bool)
    for l, i in Z.edges():  # noqa: E741 - l sends to i
        out[i, l] = True
        if not Z.is_directed():
            out[l, i] = True
    return out


def communication_diameter(Z) -> int:
    r""":math:`\mathcal D(Z)`: the least :math:`r` with :math:`Z^r = Z^{r+1}`, for
    :math:`Z \ge I`.

    This is the definition in the paper's source (commented out beside Definition 3)
    and the longest shortest path, counted in edges, between two nodes of the graph of
    :math:`Z` (:func:`qigraph.graph.diameter` computes it that way).  It is the index
    at which the powers stop growing, which is what Lemma 4 needs.  Definition 3's
    wording, "the largest number of nodes" of a path, would count one more; any value
    at least this one gives the same :math:`S_{k,j}`.

    Examples
    --------
    >>> communication_diameter([[1, 0, 0], [1, 1, 0], [0, 1, 1]])
    2
    >>> communication_diameter([[1, 0], [0, 1]])
    0
    """
    Z = binary.as_binary(Z, key="Z")
    if Z.shape[0] != Z.shape[1]:
        raise InvalidInputError("Z", expected="a square matrix (inputs x inputs)",
                                found=f"shape {Z.shape}")
    Z = Z | binary.identity(Z.shape[0])
    r, P = 0, binary.identity(Z.shape[0])
    while True:
        nxt = binary.product(P, Z)
        if np.array_equal(nxt, P):
            return r
        P, r = nxt, r + 1


# -- reduced tests ----------------------------------------------------------------------

def sensing_test(structure: InformationStructure, deltas, *, n: int
                 ) -> tuple[int, list[Violation]]:
    r"""Corollary 1 with the horizon: :math:`S \Delta_g S \le S` for
    :math:`0 \le g \le \min(n, N-1) - 1`.

    A violation of :math:`S\Delta_g S \le S` at :math:`(a, b)` is the Theorem 1
    violation :math:`(k, h, g, j) = (g+1, g+1, g, 0)`.

    Returns
    -------
    inequalities : int
    violations : list of Violation
    """
    S = structure.parameters["S"]
    count = min(n, structure.horizon - 1)
    out = []
    for g in range(count):
        out += _violations(S, deltas[g], S, S, k=g + 1, g=g)
    return count, out


def sensing_communication_test(structure: InformationStructure, deltas, *, n: int
                               ) -> tuple[int, list[Violation]]:
    r"""Corollary 2: :math:`S \Delta_g Z^r S \le Z^{g+r+1} S` for
    :math:`0 \le g \le n-1`, :math:`0 \le r \le \mathcal D(Z)`, :math:`g + r \le N-2`.

    A violation at :math:`(g, r)` is the Theorem 1 violation
    :math:`(k, h, g, j) = (g+r+1, g+r+1, g, 0)`.
    """
    S, Z, D = (structure.parameters[key] for key in ("S", "Z", "diameter"))
    N = structure.horizon
    ZrS = _propagated(S, Z, count=N)
    count, out = 0, []
    for g in range(min(n, N - 1)):
        for r in range(min(D, N - 2 - g) + 1):
            count += 1
            out += _violations(S, deltas[g], ZrS[r], ZrS[g + r + 1], k=g + r + 1, g=g)
    return count, out


def _propagated(S: np.ndarray, Z: np.ndarray, *, count: int) -> list[np.ndarray]:
    r""":math:`Z^r S` for :math:`r = 0, \dots, count-1` (equal to
    :math:`Z^{\min(\mathcal D(Z), r)} S`, as :math:`Z \ge I`)."""
    out = [S]
    while len(out) < count:
        nxt = binary.product(Z, out[-1])
        if np.array_equal(nxt, out[-1]):  # stopped growing: r >= D(Z) from here on
            return (out + [nxt] * count)[:count]
        out.append(nxt)
    return out[:count]


def _violations(S, delta, X, bound, *, k: int, g: int) -> list[Violation]:
    r"""Violations of :math:`S \Delta_g X \le` ``bound``, as Theorem 1 tuples with
    :math:`h = k` and :math:`j = 0`."""
    left = binary.product(S, delta)
    out = []
    for a, b in np.argwhere(binary.excess(binary.product(left, X), bound)):
        d = int(np.flatnonzero(left[a] & X[:, b])[0])
        c = int(np.flatnonzero(S[a] & delta[:, d])[0])
        out.append(Violation(k=k, h=k, g=g, j=0, a=int(a), c=c, d=d, b=int(b)))
    return out


# -- the delay classes: Corollaries D and E, vectorised verdicts, closures ---------------
#
# Notation (docs/theory.rst, "Delay structures"): p_cd is the first lag of input d on
# output c; every delay and every sum of delays is truncated at N, since a delay of N or
# more means "never known within the horizon" (k - l <= N - 1 for every block).

def first_lags(plant, *, horizon: int, arithmetic: str = "exact",
               rtol: float = NUMERIC_RTOL) -> np.ndarray:
    r"""The first lags of a plant within the horizon: the ``(p, m)`` float array

    .. math::

        p_{cd} = 1 + \min\{g \in [0, N-2] : \Delta_g(c, d) = 1\}, \qquad
        p_{cd} = \infty \text{ when there is no such } g,

    the number of steps after which input :math:`d` first moves output :math:`c`.
    Computed from :math:`\Delta_0, \dots, \Delta_{\min(n, N-1) - 1}`: by
    Cayley-Hamilton, an entry :math:`c^\mathsf T A^g b` that vanishes for every
    :math:`g < n` vanishes for every :math:`g`, so the first lag is below :math:`n + 1`
    or infinite.  An exact cancellation can make a lag infinite although the plant's
    graph connects :math:`d` to :math:`c` (``arithmetic="structural"`` gives the graph's
    lags, which are never larger).

    Parameters
    ----------
    plant : Plant
    horizon : int
        :math:`N`.
    arithmetic : {"exact", "structural", "numeric"}
    rtol : float
        The tolerance of the numeric arithmetic.

    Returns
    -------
    ndarray of float, (p, m)

    Examples
    --------
    The chain :math:`u \to x_0 \to x_1 \to y`, with the output reading :math:`x_1` only:

    >>> import qigraph as qg
    >>> plant = qg.Plant([[0, 0], [1, 0]], [[1], [0]], [[0, 1]])
    >>> first_lags(plant, horizon=5).tolist(), first_lags(plant, horizon=2).tolist()
    ([[2.0]], [[inf]])
    """
    N = _horizon(horizon)
    deltas = plant.markov_patterns(min(plant.n, N - 1), arithmetic=arithmetic, rtol=rtol)
    return _lags(deltas, horizon=N, outputs=plant.p, inputs=plant.m, needed=len(deltas))


def _lags(deltas, *, horizon: int, outputs: int, inputs: int, needed: int) -> np.ndarray:
    """First lags from the patterns (the least ``g <= N - 2`` given, plus one)."""
    if len(deltas) < needed:
        raise InvalidInputError("deltas", expected=f"at least {needed} patterns",
                                found=str(len(deltas)))
    P = np.full((outputs, inputs), INF)
    for g in reversed(range(min(len(deltas), horizon - 1))):  # the least g is written last
        P[np.asarray(deltas[g], dtype=bool)] = g + 1
    return P


def _minplus(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The min-plus product of integer matrices and, per entry, the first inner index
    attaining it."""
    sums = X[:, :, None] + Y[None, :, :]
    arg = sums.argmin(axis=1)
    return np.take_along_axis(sums, arg[:, None, :], axis=1)[:, 0, :], arg


def _chains(capped: np.ndarray, lags: np.ndarray, N: int):
    r"""The shortest chains of a delay matrix truncated at :math:`N`:
    :math:`\sigma_{ab} = \min(N, \min_{c,d} \hat d_{ac} + p_{cd} + \hat d_{db})` and a
    :math:`(c, d)` attaining it (the least :math:`d`, then the least :math:`c`)."""
    P = np.minimum(lags, N).astype(np.int64)
    first, via_c = _minplus(capped, P)             # (a, d): min_c d_ac + p_cd
    sigma, via_d = _minplus(first, capped)          # (a, b): min_d (...) + d_db
    c = np.take_along_axis(via_c, via_d, axis=1)    # c of the chain through via_d[a, b]
    return np.minimum(sigma, N), c, via_d


def _truncated(d: np.ndarray, N: int) -> np.ndarray:
    return np.minimum(d, N).astype(np.int64)


def delays_test(structure: InformationStructure, deltas, *, n: int
                ) -> tuple[int, EntryViolations]:
    r"""Corollary D: a delay structure is QI iff, for all inputs :math:`a, d` and outputs
    :math:`b, c`,

    .. math::

        \min(d_{ab}, N) \le d_{ac} + p_{cd} + d_{db},

    with :math:`p_{cd}` the first lag (:func:`first_lags`; :math:`\infty` when input
    :math:`d` never moves output :math:`c` within :math:`g \le N-2`).  Equivalently:
    every chain :math:`d_{ac} + p_{cd} + d_{db}` that fits in the horizon (is at most
    :math:`N - 1`) is at least :math:`d_{ab}`.  The infinite-horizon condition
    :math:`d_{ab} \le d_{ac} + p_{cd} + d_{db}` of the literature is sufficient but
    not necessary: it also asks it of chains of :math:`N` steps or more, and of
    delays :math:`d_{ab} \ge N`, which mean "never" as much as :math:`\infty` does.

    The violated entries of :math:`\mathbf S` are exactly the :math:`(k, j, a, b)` with

    .. math::

        \sigma_{ab} \le k - j < \min(d_{ab}, N), \qquad
        \sigma_{ab} = \min_{c, d}\, (d_{ac} + p_{cd} + d_{db}),

    :math:`N - T` of them for each lag :math:`T = k - j`; each is reported as the
    Theorem 1 violation of a shortest chain (the least :math:`d`, then the least
    :math:`c`, attaining :math:`\sigma_{ab}`), :math:`h = k - d_{ac}`,
    :math:`g = p_{cd} - 1`.  The proof is
    in ``docs/theory.rst`` ("Delay structures"); ``proofs/corollary_delays.py``
    checks it against Definition 2.

    Works on :math:`d`, the first lags and :math:`N` only: :math:`O(m^2 p)` for the
    verdict, plus :math:`O(Nmp)` for the violation counts; the violations themselves
    are made when asked for.

    Parameters
    ----------
    structure : InformationStructure
        Of kind ``"delays"``.
    deltas : sequence of (p, m) binary arrays
        :math:`\Delta_0, \dots, \Delta_{\min(n, N-1)-1}` at least.
    n : int
        The plant's number of states.

    Returns
    -------
    inequalities : int
        The instances of the inequality with a finite lag :math:`p_{cd}`.
    violations : EntryViolations
        One Theorem 1 violation per violated entry, in entry order, made on demand;
        ``len()`` is Theorem 1's count of violated entries.

    Examples
    --------
    Input 0 measures output 0; output 1 is moved by input 0 one step later and is
    known to input 1 after a delay of 1, so input 1 must know output 0 after
    :math:`0 + 1 + 1 = 2` steps.  With :math:`d_{10} = 3` it knows it too late, but only
    from :math:`N = 3` on, when that chain fits in the horizon:

    >>> import qigraph as qg
    >>> plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])        # Delta_0 = [[0, 0], [1, 0]]
    >>> d = [[0, "inf"], [3, 1]]
    >>> [qg.check(plant, qg.delays(d, horizon=N), method="corollary").qi for N in (2, 3)]
    [True, False]
    >>> report = qg.check(plant, qg.delays(d, horizon=3), method="corollary")
    >>> report.violated_entries, report.violations
    (1, (Violation(k=2, h=1, g=0, j=0, a=1, c=1, d=0, b=0),))
    """
    N = structure.horizon
    d = structure.parameters["delays"]
    m, p = d.shape
    lags = _lags(deltas, horizon=N, outputs=p, inputs=m, needed=max(min(n, N - 1), 0))
    capped = _truncated(d, N)
    sigma, via_c, via_d = _chains(capped, lags, N)
    count = m * p * int(np.isfinite(lags).sum())
    times = np.arange(N, dtype=np.int64)
    counts = np.zeros(N, dtype=np.int64)
    for a, b in np.argwhere(sigma < capped):
        counts += np.clip(times - sigma[a, b] + 1, 0, capped[a, b] - sigma[a, b])

    def bounds(k: int) -> tuple[np.ndarray, np.ndarray]:
        return np.maximum(k - capped, -1), k - sigma

    def witness(k: int, j: int, a: int, b: int) -> Violation:
        c, dd = int(via_c[a, b]), int(via_d[a, b])
        return Violation(k=k, h=k - int(capped[a, c]), g=int(lags[c, dd]) - 1, j=j,
                         a=a, c=c, d=dd, b=b)

    return count, EntryViolations(counts, bounds=bounds, witness=witness)


def _latest_known(mats, N: int) -> np.ndarray:
    r""":math:`L_{ab}(k) = k - e_{ab}(k)`, the latest time of output :math:`b` known to
    input :math:`a` at time :math:`k`, or :math:`-1` (nothing), shape ``(N, m, p)``."""
    e = np.stack([np.asarray(x, dtype=float) for x in mats])
    k = np.arange(N, dtype=float)[:, None, None]
    return np.where(e <= k, k - np.minimum(e, N), -1).astype(np.int64)


def _prefix_latest(L: np.ndarray) -> np.ndarray:
    r""":math:`M_{db}(t) = \max_{0 \le l \le t} L_{db}(l)` at index :math:`t + 1`, with
    :math:`M(-1) = -1` at index 0: shape ``(N + 1, m, p)``."""
    out = np.full((L.shape[0] + 1, *L.shape[1:]), -1, dtype=np.int64)
    out[1:] = np.maximum.accumulate(L, axis=0)
    return out


def time_varying_delays_test(structure: InformationStructure, deltas, *, n: int
                             ) -> tuple[int, EntryViolations]:
    r"""Corollary E: a time-varying delay structure is QI iff

    .. math::

        M_{db}\bigl(L_{ac}(k) - p_{cd}\bigr) \le L_{ab}(k)

    for all :math:`k \in [1, N-1]`, inputs :math:`a, d`, outputs :math:`b, c` with a
    finite first lag :math:`p_{cd}` (:func:`first_lags`), where
    :math:`L_{ab}(k) = k - e_{ab}(k)` is the latest time of output :math:`b` that
    input :math:`a` knows at time :math:`k` (:math:`-1` when :math:`e_{ab}(k) > k`:
    nothing), and :math:`M_{db}(t) = \max_{0 \le l \le t} L_{db}(l)` (:math:`-1` for
    :math:`t < 0`) the latest that input :math:`d` knew at some time up to :math:`t`.
    Since information can be forgotten (:math:`L` need not grow with :math:`k`), the
    condition runs over :math:`k`: :math:`O(N m^2 p^2)` work instead of Theorem 1's
    :math:`O(N^3)` block products.

    The violated entries are the :math:`(k, j, a, b)` with
    :math:`L_{ab}(k) < j \le U_{ab}(k) = \max_{c,d} M_{db}(L_{ac}(k) - p_{cd})`; each
    is reported through the first :math:`(c, d)` attaining :math:`U_{ab}(k)` and the
    first time :math:`l` at which input :math:`d` knew :math:`y^b_j`:
    :math:`g = p_{cd} - 1`, :math:`h = l + p_{cd}`.  With constant delays this is
    Corollary D (:func:`delays_test`).  Proof in ``docs/theory.rst``.

    Parameters and returns as for :func:`delays_test`.

    Examples
    --------
    One input, two outputs, :math:`\Delta_0 = [1\ 0]^\mathsf T`: the input moves
    output 0 one step later.  It learns :math:`y^1_0` at time 1; at time 2 it knows
    :math:`y^0_2`, moved by its own decision at time 1, which used :math:`y^1_0`; so
    it must still know :math:`y^1_0` at time 2 (:math:`e_{01}(2) \le 2`):

    >>> import qigraph as qg
    >>> plant = qg.Plant([[0]], [[1]], [[1], [0]])
    >>> e = lambda last: [[[0, "inf"]], [[0, 1]], [[0, last]]]
    >>> qg.check(plant, qg.time_varying_delays(e(2), horizon=3), method="corollary").qi
    True
    >>> qg.check(plant, qg.time_varying_delays(e("inf"), horizon=3),
    ...          method="corollary").violations
    (Violation(k=2, h=2, g=0, j=0, a=0, c=0, d=0, b=1),)
    """
    N = structure.horizon
    mats = structure.parameters["delays"]
    m, p = mats[0].shape
    lags = _lags(deltas, horizon=N, outputs=p, inputs=m, needed=max(min(n, N - 1), 0))
    L = _latest_known(mats, N)
    M = _prefix_latest(L)
    U = np.full(L.shape, -1, dtype=np.int64)
    via_c = np.zeros(L.shape, dtype=np.int64)
    via_d = np.zeros(L.shape, dtype=np.int64)
    pairs = np.argwhere(np.isfinite(lags))
    for c, d in pairs:
        forced = M[np.clip(L[:, :, c] - int(lags[c, d]) + 1, 0, N), d, :]  # (k, a, b)
        better = forced > U
        U[better], via_c[better], via_d[better] = forced[better], c, d
    counts = np.maximum(U - L, 0).sum(axis=(1, 2))

    def bounds(k: int) -> tuple[np.ndarray, np.ndarray]:
        return L[k], U[k]

    def witness(k: int, j: int, a: int, b: int) -> Violation:
        c, dd = int(via_c[k, a, b]), int(via_d[k, a, b])
        lag = int(lags[c, dd])
        latest = L[k, a, c] - lag
        l = int(np.flatnonzero(L[:latest + 1, dd, b] >= j)[0])  # noqa: E741 - the paper's l
        return Violation(k=k, h=l + lag, g=lag - 1, j=j, a=a, c=c, d=dd, b=b)

    return max(N - 1, 0) * m * p * len(pairs), EntryViolations(counts, bounds=bounds,
                                                                 witness=witness)


class EntryViolations(Sequence):
    r"""Theorem 1 violations, one per violated entry :math:`(k, j, a, b)`, in entry
    order, made on demand.

    A reduced test returns this instead of a list because the violated entries can be
    far too many to list (about :math:`N^2 mp/2`: :math:`5 \cdot 10^7` for a 1 x 1
    plant at :math:`N = 10^4`).  ``len()`` is the exact number of violated entries,
    the count of Theorem 1; indexing and slicing make only the violations asked for
    (``check`` takes the first ``max_violations``).

    Parameters
    ----------
    counts : array_like of int, (N,)
        The number of violated entries at each time :math:`k`.
    bounds : callable
        ``bounds(k) -> (lo, hi)``, two ``(m, p)`` integer arrays: at time :math:`k` the
        violated entries of :math:`(a, b)` are those with :math:`lo < j \le hi`.
    witness : callable
        ``witness(k, j, a, b) -> Violation``, a Theorem 1 violation at that entry.

    Examples
    --------
    >>> import qigraph as qg
    >>> plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])
    >>> st = qg.delays([[0, "inf"], ["inf", 0]], horizon=4)
    >>> count, found = delays_test(st, plant.markov_patterns(1), n=1)
    >>> len(found), found[0]
    (6, Violation(k=1, h=1, g=0, j=0, a=1, c=1, d=0, b=0))
    >>> [v.entry for v in found[1:]]
    [(2, 0, 1, 0), (2, 1, 1, 0), (3, 0, 1, 0), (3, 1, 1, 0), (3, 2, 1, 0)]
    """

    def __init__(self, counts, *, bounds: Callable, witness: Callable):
        self._counts = np.asarray(counts, dtype=np.int64)
        self._ends = np.cumsum(self._counts)
        self._bounds, self._witness = bounds, witness

    def __len__(self) -> int:
        return int(self._ends[-1]) if self._ends.size else 0

    def __getitem__(self, index):
        size = len(self)
        if isinstance(index, slice):
            start, stop, step = index.indices(size)
            if step == 1:
                return self._range(start, stop)
            return [self[i] for i in range(start, stop, step)]
        i = operator.index(index)
        i += size if i < 0 else 0
        if not 0 <= i < size:
            raise IndexError(f"violation {index} of {size}")
        return self._range(i, i + 1)[0]

    def __iter__(self):
        for k in np.flatnonzero(self._counts):
            yield from self._at(int(k), 0, None)

    def __repr__(self) -> str:
        return f"EntryViolations({len(self)} violated entries)"

    def _at(self, k: int, first: int, last: int | None) -> list[Violation]:
        """The violations at time ``k``, in entry order, from ``first`` to ``last``."""
        lo, hi = self._bounds(k)
        p = lo.shape[1]
        span = np.maximum(hi - lo, 0).ravel()
        pairs = np.flatnonzero(span)
        reps = span[pairs]
        pair = np.repeat(pairs, reps)
        starts = np.repeat(np.cumsum(reps) - reps, reps)
        j = lo.ravel()[pair] + 1 + (np.arange(pair.size) - starts)
        chosen = np.lexsort((pair, j))[first:last]  # by j, then a, then b
        a, b = np.divmod(pair[chosen], p)
        return [self._witness(k, int(jj), int(aa), int(bb))
                for jj, aa, bb in zip(j[chosen], a, b, strict=True)]

    def _range(self, start: int, stop: int) -> list[Violation]:
        out: list[Violation] = []
        k = int(np.searchsorted(self._ends, start, side="right"))
        while len(out) < stop - start:
            begin = int(self._ends[k - 1]) if k else 0
            first = start + len(out) - begin
            out += self._at(k, first, first + stop - start - len(out))
            k += 1
        return out


DELAYS_QI_CHUNK = 1 << 14
"""Architectures decided at once by :func:`delays_qi`: its temporary arrays take about
20 bytes per delay entry of a chunk (10 MB at :math:`m = 3`, :math:`p = 10`), and chunks
of this size stay in cache (``benchmarks/delays.py``)."""


def delays_qi(delays, first_lags, *, horizon: int) -> np.ndarray:
    r"""Corollary D for many delay matrices at once: one verdict per architecture.

    .. math::

        \mathrm{QI}(d) \iff \hat d_{ab} \le \min_c(\hat d_{ac} + \hat p_{cd}) +
        \hat d_{db} \quad \forall a, d, b, \qquad \hat x = \min(x, N),

    which is :func:`delays_test`'s condition (truncating every term at :math:`N`
    changes no sum below :math:`N`).  Decided with numpy over the architectures, in
    chunks of :data:`DELAYS_QI_CHUNK` (memory stays bounded whatever :math:`K` is), in
    the smallest integer type that holds :math:`3N`; no structure is built.

    Parameters
    ----------
    delays : array_like, (K, m, p)
        One delay matrix per architecture: integers :math:`\ge 0` as floats or ints,
        ``numpy.inf`` for never.
    first_lags : array_like, (p, m)
        :math:`p_{cd} \ge 1` (integral) or ``numpy.inf``, as from :func:`first_lags`;
        lags of :math:`N` or more count as never.
    horizon : int
        :math:`N`.

    Returns
    -------
    ndarray of bool, (K,)

    Raises
    ------
    InvalidInputError
        For a wrong shape, a horizon above :data:`qigraph.limits.MAX_HORIZON`, or a delay
        or lag that is NaN, negative or not integral (naming the first such entry).

    Examples
    --------
    The example of :func:`delays_test` with :math:`d_{10} \in \{1, 2, 3, \infty\}`:

    >>> import numpy as np, qigraph as qg
    >>> plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])
    >>> family = np.array([[[0, np.inf], [d10, 1]] for d10 in (1, 2, 3, np.inf)])
    >>> delays_qi(family, first_lags(plant, horizon=3), horizon=3)
    array([ True,  True, False, False])
    >>> delays_qi(family, first_lags(plant, horizon=2), horizon=2)
    array([ True,  True,  True,  True])
    """
    N = _horizon(horizon)
    arr = np.asarray(delays)
    if arr.ndim != 3 or 0 in arr.shape[1:] or not _real_dtype(arr):
        raise InvalidInputError("delays", expected="a numeric array of shape (K, m, p)",
                                found=f"shape {arr.shape}, dtype {arr.dtype}")
    K, m, p = arr.shape
    lags = np.asarray(first_lags)
    if lags.shape != (p, m) or not _real_dtype(lags):
        raise InvalidInputError("first_lags", expected=f"a numeric array of shape ({p}, {m})",
                                found=f"shape {lags.shape}, dtype {lags.dtype}")
    _require_delays(lags, key="first_lags", least=1)
    dtype = next(t for t in (np.int8, np.int16, np.int32, np.int64)
                 if 3 * N <= np.iinfo(t).max)
    P = np.minimum(lags, N).astype(dtype)
    out = np.empty(K, dtype=bool)
    for start in range(0, K, DELAYS_QI_CHUNK):
        block = arr[start:start + DELAYS_QI_CHUNK]
        with np.errstate(invalid="ignore"):  # NaN and -inf fail the checks below
            truncated = np.minimum(block, N)
            small = truncated.astype(dtype)
        if (small < 0).any() or (block.dtype.kind == "f" and (small != truncated).any()):
            _require_delays(block, key="delays", least=0, offset=start)
        capped = np.ascontiguousarray(small.transpose(1, 2, 0))  # (m, p, chunk)
        # first[a, d] = min_c capped[a, c] + P[c, d]   (m, m, chunk)
        first = capped[:, 0, None, :] + P[0, None, :, None]
        for c in range(1, p):
            np.minimum(first, capped[:, c, None, :] + P[c, None, :, None], out=first)
        # chains[a, b] = min_d first[a, d] + capped[d, b]   (m, p, chunk)
        chains = first[:, 0, None, :] + capped[0, None, :, :]
        for d in range(1, m):
            np.minimum(chains, first[:, d, None, :] + capped[d, None, :, :], out=chains)
        out[start:start + block.shape[0]] = (capped <= chains).reshape(m * p, -1).all(axis=0)
    return out


def _real_dtype(arr: np.ndarray) -> bool:
    return arr.dtype.kind in "iuf"


def _require_delays(values: np.ndarray, *, key: str, least: int, offset: int = 0) -> None:
    """Each value is an integer >= ``least`` or +inf (NaN fails every comparison)."""
    if values.dtype.kind == "f":
        bad = ~(values >= least) | (np.isfinite(values) & (values != np.floor(values)))
    else:
        bad = values < least
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = (index[0] + offset, *index[1:])
        raise InvalidInputError(
            key + "".join(f"[{i}]" for i in where),
            expected=f"an integer >= {least} or inf", found=repr(values[index].item()))


def delays_closure(structure: InformationStructure, deltas) -> InformationStructure:
    r"""The least QI structure containing a delay structure: a delay structure.

    With delays and chains truncated at :math:`N`, the fixpoint of

    .. math::

        \hat d \leftarrow \min\bigl(\hat d,\ \min_{c,d}\, \hat d_{\cdot c} + p_{cd} +
        \hat d_{d \cdot}\bigr),

    a min-plus closure: :math:`\hat d^\star = \hat d \otimes (P \otimes \hat d)^*`.
    One step of it is one step :math:`\mathbf S \leftarrow \mathbf S +
    \mathbf S\boldsymbol\Delta\mathbf S` of the block closure
    (:func:`qigraph.nearest.close_stacked`), which therefore stays in the class; so
    this is the QI closure of :mod:`qigraph.nearest`, and also the least QI delay
    structure containing ``structure`` (``docs/theory.rst``, "Closure within a
    class").  Delays that do not change are kept as given (a delay of :math:`N` or
    more stays, though it means never); a shortened one is below :math:`N`.

    Parameters
    ----------
    structure : InformationStructure
        Of kind ``"delays"``.
    deltas : sequence of (p, m) binary arrays
        :math:`\Delta_0, \dots, \Delta_{N-2}` (or at least the first
        :math:`\min(n, N-1)` of them, by Cayley-Hamilton).

    Returns
    -------
    InformationStructure
        ``kind="delays"``.

    Examples
    --------
    The example of :func:`delays_test`: input 1 must know output 0 after 2 steps.

    >>> import qigraph as qg
    >>> plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])
    >>> closed = delays_closure(qg.delays([[0, "inf"], [3, 1]], horizon=3),
    ...                         plant.markov_patterns(2))
    >>> closed.kind, closed.parameters["delays"].tolist()
    ('delays', [[0.0, inf], [2.0, 1.0]])
    """
    N = structure.horizon
    d = structure.parameters["delays"]
    m, p = d.shape
    lags = _lags(deltas, horizon=N, outputs=p, inputs=m, needed=0)
    given = _truncated(d, N)
    capped = given
    while True:
        grown = np.minimum(capped, _chains(capped, lags, N)[0])
        if np.array_equal(grown, capped):
            break
        capped = grown
    return delays(np.where(capped < given, capped, d), horizon=N)


def time_varying_delays_closure(structure: InformationStructure, deltas
                                ) -> InformationStructure:
    r"""The least QI structure containing a time-varying delay structure: one of its
    class.

    With :math:`L` and :math:`M` as in :func:`time_varying_delays_test`, time by
    time: the row :math:`L(k)` is raised to the fixpoint of
    :math:`L_{ab}(k) \leftarrow \max(L_{ab}(k), \max_{c,d} M_{db}(L_{ac}(k) - p_{cd}))`,
    which involves only rows before :math:`k` through :math:`M`, so the rows can be
    closed in time order.  Each step is one of the block closure's, whose known sets
    stay prefixes :math:`\{j \le L_{ab}(k)\}`: so this is the QI closure, and the least
    QI time-varying delay structure containing ``structure``.  Unchanged delays are kept
    as given; a changed :math:`e_{ab}(k)` becomes :math:`k - L_{ab}(k)`.

    Parameters and returns as for :func:`delays_closure` (``kind="time-varying-delays"``).

    Examples
    --------
    The example of :func:`time_varying_delays_test`: the closure keeps :math:`y^1_0`.

    >>> import qigraph as qg
    >>> plant = qg.Plant([[0]], [[1]], [[1], [0]])
    >>> st = qg.time_varying_delays([[[0, "inf"]], [[0, 1]], [[0, "inf"]]], horizon=3)
    >>> closed = time_varying_delays_closure(st, plant.markov_patterns(2))
    >>> [e.tolist() for e in closed.parameters["delays"]]
    [[[0.0, inf]], [[0.0, 1.0]], [[0.0, 2.0]]]
    """
    N = structure.horizon
    mats = structure.parameters["delays"]
    m, p = mats[0].shape
    P = np.minimum(_lags(deltas, horizon=N, outputs=p, inputs=m, needed=0), N).astype(np.int64)
    given = _latest_known(mats, N)
    L = given.copy()
    M = np.full((N + 1, m, p), -1, dtype=np.int64)
    inputs, outputs = np.arange(m)[None, None, :, None], np.arange(p)[None, None, None, :]
    for k in range(N):
        row = L[k]
        while True:  # M[t + 1] for t = L_ac(k) - p_cd <= k - 1: rows before k only
            t = np.clip(row[:, :, None] - P[None, :, :] + 1, 0, k)        # (a, c, d)
            grown = np.maximum(row, M[t[..., None], inputs, outputs].max(axis=(1, 2)))
            if np.array_equal(grown, row):
                break
            row = grown
        L[k] = row
        M[k + 1] = np.maximum(M[k], row)
    times = np.arange(N, dtype=float)[:, None, None]
    e = np.where(L > given, times - L, np.stack([np.asarray(x, dtype=float) for x in mats]))
    return time_varying_delays(list(e), horizon=N)


REDUCED_TESTS = {
    "sensing": sensing_test,
    "sensing-communication": sensing_communication_test,
    "delays": delays_test,
    "time-varying-delays": time_varying_delays_test,
}
"""Reduced tests by class: ``test(structure, deltas, *, n) -> (count, violations)``;
``violations`` is a list or an :class:`EntryViolations` (one per violated entry, made on
demand)."""

CLASS_CLOSURES = {
    "delays": delays_closure,
    "time-varying-delays": time_varying_delays_closure,
}
"""Closures that stay in their class, by class: ``closure(structure, deltas)`` returns
the least QI structure containing ``structure``, as a structure of the same class.
``sensing`` and ``sensing-communication`` have none: their least QI superset is not of
their class in general, and the least QI superset *within* the class is larger
(``sensing``) or need not exist (``sensing-communication``; ``docs/theory.rst``)."""


# -- helpers ----------------------------------------------------------------------------

def _horizon(horizon) -> int:
    return check_horizon(horizon)


def _zeros(m: int, p: int, N: int) -> np.ndarray:
    """A zero stacked matrix, once its size is within :data:`qigraph.limits.MAX_STACKED_ENTRIES`."""
    check_stacked(inputs=m, outputs=p, horizon=N)
    return np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)


def rebuild(kind: str, parameters, *, horizon: int, inputs: int, outputs: int
            ) -> InformationStructure:
    """The structure of class ``kind`` that ``parameters`` (as in
    :attr:`InformationStructure.parameters`) give at ``horizon``: how the constructor
    checks class data against matrices.

    Examples
    --------
    >>> rebuild("sensing", {"S": [[1]]}, horizon=2, inputs=1, outputs=1) == sensing(
    ...     [[1]], horizon=2)
    True
    >>> rebuild("ring", {}, horizon=2, inputs=1, outputs=1)
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: kind: expected one of sensing, sensing-communication, delays, time-varying-delays, events, found 'ring'
    """
    keys = {"sensing": ("S",), "sensing-communication": ("S", "Z"), "delays": ("delays",),
            "time-varying-delays": ("delays",),
            "events": ("measure", "receive", "forget")}
    if not isinstance(kind, str) or kind not in keys:
        raise InvalidInputError("kind", expected="one of " + ", ".join(keys),
                                found=repr(kind))
    if not isinstance(parameters, Mapping) or any(k not in parameters for k in keys[kind]):
        raise InvalidInputError("parameters", expected=f"a mapping with the keys "
                                f"{', '.join(keys[kind])} of class {kind!r}",
                                found=type(parameters).__name__ if not isinstance(
                                    parameters, Mapping) else f"keys {sorted(parameters)}")
    if kind == "sensing":
        return sensing(parameters["S"], horizon=horizon)
    if kind == "sensing-communication":
        return sensing_communication(parameters["S"], parameters["Z"], horizon=horizon)
    if kind == "delays":
        return delays(parameters["delays"], horizon=horizon)
    if kind == "time-varying-delays":
        return time_varying_delays(list(parameters["delays"]), horizon=horizon)
    return events(horizon=horizon, inputs=inputs, outputs=outputs,
                  **{k: list(parameters[k]) for k in keys["events"]})


def _delay_matrix(d, *, key: str) -> np.ndarray:
    if isinstance(d, np.ndarray):
        rows = d.tolist()
    elif isinstance(d, list | tuple) and all(isinstance(r, list | tuple) for r in d):
        rows = [list(r) for r in d]
    else:
        raise InvalidInputError(key, expected="a matrix of delays (a list of rows)",
                                found=type(d).__name__)
    widths = {len(r) for r in rows}
    if len(rows) == 0 or len(widths) != 1 or 0 in widths:
        raise InvalidInputError(key, expected="a non-empty rectangular matrix",
                                found=f"row lengths {sorted(widths)}")
    out = np.empty((len(rows), widths.pop()), dtype=float)
    for i, row in enumerate(rows):
        for j, x in enumerate(row):
            out[i, j] = _delay(x, key=f"{key}[{i}][{j}]")
    out.flags.writeable = False
    return out


def _delay(x, *, key: str) -> float:
    """A delay as a float: an integral value >= 0 (``2``, ``2.0``, ``Fraction(2)``, as in
    the float arrays of :attr:`InformationStructure.parameters`) or infinity."""
    if isinstance(x, str) and x.strip().lower() in ("inf", "infinity"):
        return INF
    if isinstance(x, numbers.Real) and not isinstance(x, bool | np.bool_):
        floating = isinstance(x, float | np.floating)
        if floating and math.isinf(x) and x > 0:
            return INF
        if (not floating or math.isfinite(x)) and x >= 0 and x == int(x):
            return float(x) if x < 2 ** 53 else INF  # longer than any horizon: never known
    found = str(x) if isinstance(x, Fraction) else repr(x)
    raise InvalidInputError(key, expected='an integer >= 0 or "inf"', found=found)


def _from_delays(mats, *, horizon: int, kind: str, parameters: dict) -> InformationStructure:
    m, p = mats[0].shape
    N = horizon
    stacked = _zeros(m, p, N)
    for k in range(N):
        for l in range(k + 1):  # noqa: E741 - the paper's l
            stacked[k * m:(k + 1) * m, l * p:(l + 1) * p] = l <= k - mats[k]
    return InformationStructure._of_class(stacked, horizon=N, inputs=m, outputs=p, kind=kind,
                                          parameters=parameters)
