r"""Time-varying delays: :math:`S_{k,l}(a,b) = 1` iff :math:`l \le k - e_{ab}(k)`, and their
exact reduced test, Corollary E (``docs/theory.rst``, "Delay structures"), with the
closure, which stays in the class."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..report import Violation
from ..structure import InformationStructure
from ._common import (
    EntryViolations,
    check_delay_shape,
    delay_matrix,
    horizon_of,
    threshold_packed,
    write_delays,
)
from .delays import _lags
from .registry import Field, register_class

__all__ = ["time_varying_delays", "time_varying_delays_test", "time_varying_delays_closure"]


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
    N = horizon_of(horizon)
    if not isinstance(e, list | tuple | np.ndarray):
        raise InvalidInputError("delays", expected=f"a list of {N} delay matrices (one per k)",
                                found=type(e).__name__)
    if len(e) != N:
        raise InvalidInputError("delays", expected=f"a list of {N} delay matrices (one per k)",
                                found=f"a list of {len(e)}")
    mats = [delay_matrix(ek, key=f"delays[{k}]") for k, ek in enumerate(e)]
    shapes = {m.shape for m in mats}
    if len(shapes) > 1:
        raise InvalidInputError("delays", expected="matrices of one shape",
                                found=f"shapes {sorted(shapes)}")
    m, p = mats[0].shape
    latest = _latest_known(mats, N)
    return InformationStructure._lazy(
        lambda: threshold_packed(lambda ks: latest[ks], horizon=N, inputs=m, outputs=p),
        horizon=N, inputs=m, outputs=p, kind="time-varying-delays",
        parameters={"delays": mats})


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


def _read(value, *, key, inputs, outputs, horizon):
    if isinstance(value, list) and len(value) == horizon:
        for k, e in enumerate(value):
            check_delay_shape(e, f"{key}[{k}]", m=inputs, p=outputs)
    return value


def _build(*, horizon: int, inputs: int, outputs: int, **parameters) -> InformationStructure:
    e = parameters["delays"]
    return time_varying_delays(list(e) if isinstance(e, tuple) else e, horizon=horizon)


def _strategy(*, inputs: int, outputs: int, horizon: int, density=None):
    from hypothesis import strategies as st

    delay = st.one_of(st.just("inf"), st.integers(0, horizon))
    row = st.lists(delay, min_size=outputs, max_size=outputs)
    matrix = st.lists(row, min_size=inputs, max_size=inputs)
    return st.fixed_dictionaries({"delays": st.lists(matrix, min_size=horizon,
                                                     max_size=horizon)})


def register() -> None:
    """Register the class (:mod:`qigraph.classes` does, in the order of the docs)."""
    register_class("time-varying-delays", _build,
                   fields=(Field("delays", _read, lambda mats: [write_delays(e) for e in mats],
                                 doc="delays (N matrices m x p, e(k))"),),
                   reduced_test=time_varying_delays_test, closure=time_varying_delays_closure,
                   strategy=_strategy, summary=r":math:`S_{k,l}(a,b) = 1 \iff l \le k - e_{ab}(k)`",
                   test_name="Corollary E", builtin=True)
