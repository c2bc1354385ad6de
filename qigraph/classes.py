r"""Builders of the paper's classes of information structures and their reduced tests.

=========================== ===================================================== ==============
type                        :math:`S_{k,j}`                                       reduced test
=========================== ===================================================== ==============
``sensing``                 :math:`S`                                             Corollary 1
``sensing-communication``   :math:`Z^{\min(\mathcal D(Z), k-j)} S`                 Corollary 2
``delays``                  :math:`S_{k,l}(a,b) = 1 \iff l \le k - d_{ab}`        none
``time-varying-delays``     :math:`S_{k,l}(a,b) = 1 \iff l \le k - e_{ab}(k)`     none
``events``                  what was measured or received and not forgotten       none
=========================== ===================================================== ==============

The reduced tests are the paper's corollaries *with the horizon taken into account*:
Corollary 1 as printed asks :math:`S\Delta_g S \le S` for every :math:`g \le n-1`, but
Theorem 1 only involves :math:`g \le N-2`; for :math:`N \le n` the printed test is
stricter than QI (see ``docs/theory.rst``).  Here :math:`g` runs to
:math:`\min(n, N-1) - 1`, which is exact for every horizon.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from fractions import Fraction

import numpy as np

from . import binary
from .errors import InvalidInputError
from .limits import check_count, check_horizon, check_stacked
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
    "REDUCED_TESTS",
    "rebuild",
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


REDUCED_TESTS = {
    "sensing": sensing_test,
    "sensing-communication": sensing_communication_test,
}
"""Reduced tests by class: ``test(structure, deltas, *, n) -> (count, violations)``."""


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
