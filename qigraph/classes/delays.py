r"""Fixed delays: :math:`S_{k,l}(a,b) = 1` iff :math:`l \le k - d_{ab}`, and their exact
reduced test, Corollary D (derived in ``docs/theory.rst``, "Delay structures"), for one
structure (:func:`delays_test`) and for many delay matrices at once (:func:`delays_qi`),
with the closure, which stays in the class (:func:`delays_closure`).  All of it works on
the parameters (delays, first lags, horizon) and never builds the stacked
:math:`\mathbf S`."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..plant import NUMERIC_RTOL
from ..report import Violation
from ..structure import InformationStructure
from ._common import (
    INF,
    EntryViolations,
    delay_matrix,
    horizon_of,
    last_known,
    threshold_packed,
    write_delays,
)
from .registry import Field, register_class

__all__ = ["delays", "first_lags", "delays_test", "corollary_d", "delays_qi",
           "DELAYS_QI_CHUNK", "delays_closure"]


def delays(d, *, horizon: int) -> InformationStructure:
    r"""Fixed delays: :math:`S_{k,l}(a,b) = 1` iff :math:`l \le k - d_{ab}`.

    ``d`` is an ``(m, p)`` matrix of integers :math:`\ge 0` or ``"inf"`` (never known).

    Examples
    --------
    >>> st = delays([[0, 1], ["inf", 2]], horizon=3)
    >>> st.block(2, 0).astype(int).tolist(), st.block(2, 1).astype(int).tolist()
    ([[1, 1], [0, 1]], [[1, 1], [0, 0]])
    """
    N = horizon_of(horizon)
    dd = delay_matrix(d, key="delays")
    m, p = dd.shape
    return InformationStructure._lazy(
        lambda: threshold_packed(lambda ks: last_known(dd, ks), horizon=N, inputs=m,
                                 outputs=p),
        horizon=N, inputs=m, outputs=p, kind="delays", parameters={"delays": dd})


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
    N = horizon_of(horizon)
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
    return corollary_d(structure.parameters["delays"], deltas, horizon=structure.horizon, n=n)


def corollary_d(d: np.ndarray, deltas, *, horizon: int, n: int
                ) -> tuple[int, EntryViolations]:
    """Corollary D on its parameters: the delay matrix ``d`` (floats, ``inf`` never), the
    patterns and the horizon (see :func:`delays_test`)."""
    N = horizon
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
    N = horizon_of(horizon)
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


def _read(value, *, key, inputs, outputs, horizon):
    from ._common import check_delay_shape

    check_delay_shape(value, key, m=inputs, p=outputs)
    return delay_matrix(value, key=key)


def _strategy(*, inputs: int, outputs: int, horizon: int, density=None):
    from hypothesis import strategies as st

    delay = st.one_of(st.just("inf"), st.integers(0, horizon))  # shrinks to "never known"
    row = st.lists(delay, min_size=outputs, max_size=outputs)
    return st.fixed_dictionaries({"delays": st.lists(row, min_size=inputs, max_size=inputs)})


def _build(*, horizon: int, inputs: int, outputs: int, **parameters) -> InformationStructure:
    return delays(parameters["delays"], horizon=horizon)


def register() -> None:
    """Register the class (:mod:`qigraph.classes` does, in the order of the docs)."""
    register_class("delays", _build,
                   fields=(Field("delays", _read, write_delays,
                                 doc='delays (m x p; integers >= 0 or "inf")'),),
                   reduced_test=delays_test, closure=delays_closure, strategy=_strategy,
                   summary=r":math:`S_{k,l}(a,b) = 1 \iff l \le k - d_{ab}`",
                   test_name="Corollary D", builtin=True)
