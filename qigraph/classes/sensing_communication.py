r"""Sensing topology :math:`S` with communication :math:`Z`:
:math:`S_{k,j} = Z^{\min(\mathcal D(Z), k-j)} S` (the paper's Lemma 4), and its reduced
test, Corollary 2."""

from __future__ import annotations

import numpy as np

from .. import binary
from ..errors import InvalidInputError
from ..rational import show
from ..structure import InformationStructure
from ._common import INF, binary_field, horizon_of, last_known, threshold_packed
from .delays import corollary_d
from .registry import register_class

__all__ = ["sensing_communication", "communication_diameter", "sensing_communication_test"]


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
    N = horizon_of(horizon)
    D = communication_diameter(Z)
    d = _delays(S, Z)
    return InformationStructure._lazy(
        lambda: threshold_packed(lambda ks: last_known(d, ks), horizon=N, inputs=m,
                                 outputs=p),
        horizon=N, inputs=m, outputs=p, kind="sensing-communication",
        parameters={"S": S, "Z": Z, "diameter": D})


def _delays(S: np.ndarray, Z: np.ndarray) -> np.ndarray:
    r"""The delays of the same structure: the least :math:`r` with
    :math:`(Z^r S)(a, b) = 1` (:math:`\infty` when none), since :math:`Z \ge I` makes the
    powers grow: input :math:`a` knows :math:`y^b_j` from time :math:`j + r` on."""
    d = np.full(S.shape, INF)
    X = S
    for r in range(S.shape[0] + 1):
        d[X & np.isinf(d)] = r
        nxt = binary.product(Z, X)
        if np.array_equal(nxt, X):
            break
        X = nxt
    return d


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


def sensing_communication_test(structure: InformationStructure, deltas, *, n: int):
    r"""Corollary 2: :math:`S \Delta_g Z^r S \le Z^{g+r+1} S` for
    :math:`0 \le g \le n-1`, :math:`0 \le r \le \mathcal D(Z)`, :math:`g + r \le N-2`.

    The test is the paper's (its count of inequalities is returned); when it fails, the
    violations are Theorem 1's, one per violated entry, from the same structure's delays
    (the least :math:`r` with :math:`(Z^r S)(a, b) = 1`) by Corollary D
    (:func:`qigraph.classes.delays_test`), so that ``violated_entries`` is Theorem 1's
    exact count.
    """
    S, Z, D = (structure.parameters[key] for key in ("S", "Z", "diameter"))
    N = structure.horizon
    ZrS = _propagated(S, Z, count=N)
    count, holds = 0, True
    for g in range(min(n, N - 1)):
        for r in range(min(D, N - 2 - g) + 1):
            count += 1
            holds = holds and binary.leq(binary.chain(S, deltas[g], ZrS[r]), ZrS[g + r + 1])
    if holds:
        return count, []
    return count, corollary_d(_delays(S, Z), deltas, horizon=N, n=n)[1]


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


def _strategy(*, inputs: int, outputs: int, horizon: int, density=None):
    from hypothesis import strategies as st

    from ..strategies import binary_matrices

    return st.fixed_dictionaries({"S": binary_matrices(inputs, outputs, density=density),
                                  "Z": binary_matrices(inputs, inputs, density=density)})


def register() -> None:
    """Register the class (:mod:`qigraph.classes` does, in the order of the docs)."""
    register_class(
        "sensing-communication",
        lambda *, horizon, inputs, outputs, S, Z: sensing_communication(S, Z, horizon=horizon),
        fields=(binary_field("S", rows="outputs", doc="S (m x p)"),
                binary_field("Z", rows="inputs", doc="Z (m x m), Z[i][l] = 1 iff i hears l each "
                             "step; diagonal taken as 1")),
        reduced_test=sensing_communication_test, strategy=_strategy,
        summary=r":math:`Z^{\min(\mathcal D(Z), k-j)} S`", test_name="Corollary 2", builtin=True)
