r"""Robust counterparts of :math:`\max_{\mathbf w \in \mathcal W^N} a^\top \mathbf w`,
one row at a time, without enumerating vertices.

The maximum over :math:`\mathbf w = (w_0, \dots, w_{N-1})` with each :math:`w_k \in
\mathcal W` separates into :math:`\sum_k \sigma_{\mathcal W}(a_k)`, the support function
of :math:`\mathcal W` at each block :math:`a_k \in \mathbb R^{n_w}` of the row
(Goulart et al., Section 4.2):

* box :math:`|w[i]| \le \beta_i`: :math:`\sigma(a) = \sum_i \beta_i |a_i|`;
* ball :math:`\|w\|_2 \le \beta`: :math:`\sigma(a) = \beta \|a\|_2`;
* polytope :math:`H_w w \le h_w`: :math:`\sigma(a) = \min \{h_w^\top \lambda :
  H_w^\top \lambda = a,\ \lambda \ge 0\}` (LP duality; exact for a nonempty set).

The program therefore grows like the number of coefficients, polynomially in
:math:`N`.  The helpers below also evaluate :math:`\sigma` and its maximizer on numbers,
sample :math:`\mathcal W` and list its vertices; those are for verification only.
"""

from __future__ import annotations

import functools
import itertools
from fractions import Fraction

import numpy as np

from ..errors import InvalidInputError

__all__ = ["robust_support", "support_value", "maximizer", "sample", "vertices", "polytope_vertices",
           "VERTEX_LIMIT"]

VERTEX_LIMIT = 1 << 16
"""At most this many vertices of :math:`\\mathcal W^N` are enumerated in a check."""


def robust_support(disturbance, coefficients, *, rows: int, index: np.ndarray, N: int,
                   nw: int):
    r"""The cvxpy expression of :math:`\max_{\mathbf w} a_i^\top \mathbf w` per row.

    Parameters
    ----------
    disturbance : qigraph.synthesis.Disturbance
    coefficients : cvxpy.Expression
        The coefficients that can be nonzero: element ``t`` is the coefficient of
        :math:`w_k[e]` in row :math:`i`, where ``index[t]`` is :math:`(iN + k)n_w + e`;
        the others are zero and add nothing.  For a ball or a polytope, ``index`` holds
        whole blocks :math:`a_{i,k}` (all :math:`e`, in order).
    rows, N, nw : int

    Returns
    -------
    support : cvxpy.Expression, (rows,)
    constraints : list
        Extra constraints (the polytope's multipliers); empty otherwise.
    """
    import cvxpy as cp
    import scipy.sparse as sp

    if index.size == 0:
        return cp.Constant(np.zeros(rows)), []
    if disturbance.kind == "box":
        beta = disturbance.bounds(nw).astype(float)
        weights = sp.csr_matrix((beta[index % nw], (index // (N * nw), np.arange(index.size))),
                                shape=(rows, index.size))
        return weights @ cp.abs(coefficients), []
    blocks = index.size // nw
    block_rows = index[::nw] // (N * nw)
    per_block = sp.csr_matrix((np.ones(blocks), (block_rows, np.arange(blocks))),
                              shape=(rows, blocks))
    A = cp.reshape(coefficients, (blocks, nw), order="C")
    if disturbance.kind == "ball":
        beta = float(disturbance.bound[0])
        return beta * (per_block @ cp.norm(A, 2, axis=1)), []
    Hw, hw = disturbance.Hw.astype(float), disturbance.hw.astype(float)
    lam = cp.Variable((blocks, Hw.shape[0]), nonneg=True, name="multipliers")
    return per_block @ (lam @ hw), [lam @ Hw == A]


def support_value(disturbance, a: np.ndarray) -> np.ndarray:
    r""":math:`\sum_k \sigma_{\mathcal W}(a_{i,k})` for ``a`` of shape ``(rows, N, nw)``,
    in floating point (a polytope's through its exact vertices).

    Examples
    --------
    >>> from qigraph.synthesis import Disturbance
    >>> a = np.array([[[3.0, -4.0], [1.0, 0.0]]])
    >>> support_value(Disturbance.box(1), a), support_value(Disturbance.ball(1), a)
    (array([8.]), array([6.]))
    """
    if disturbance.kind == "box":
        beta = disturbance.bounds(a.shape[2]).astype(float)
        return (np.abs(a) * beta).sum(axis=(1, 2))
    if disturbance.kind == "ball":
        return float(disturbance.bound[0]) * np.linalg.norm(a, axis=2).sum(axis=1)
    V = polytope_vertices(disturbance.Hw, disturbance.hw).astype(float)
    return (a @ V.T).max(axis=2).sum(axis=1)


def maximizer(disturbance, a: np.ndarray) -> np.ndarray:
    r"""A maximizer :math:`\mathbf w^\star` of :math:`a_i^\top \mathbf w` for each row:
    shape ``(rows, N, nw)`` like ``a``.

    Box: :math:`\beta \operatorname{sign}(a)`; ball: :math:`\beta a / \|a\|`; polytope:
    the best of its exact vertices (small sets).
    """
    if disturbance.kind == "box":
        beta = disturbance.bounds(a.shape[2]).astype(float)
        return np.where(a >= 0, 1.0, -1.0) * beta
    if disturbance.kind == "ball":
        norm = np.linalg.norm(a, axis=2, keepdims=True)
        safe = np.where(norm > 0, norm, 1.0)
        return float(disturbance.bound[0]) * a / safe
    V = polytope_vertices(disturbance.Hw, disturbance.hw).astype(float)
    return V[(a @ V.T).argmax(axis=2)]


def sample(disturbance, *, count: int, N: int, nw: int, rng: np.random.Generator
           ) -> np.ndarray:
    r"""``count`` disturbance sequences, shape ``(count, N, nw)``, on the boundary where
    the worst case of an affine function lies: random vertices of the box or of the
    polytope, uniform points of the sphere for the ball.
    """
    if disturbance.kind == "box":
        beta = disturbance.bounds(nw).astype(float)
        return rng.choice([-1.0, 1.0], size=(count, N, nw)) * beta
    if disturbance.kind == "ball":
        x = rng.standard_normal((count, N, nw))
        norm = np.linalg.norm(x, axis=2, keepdims=True)
        return float(disturbance.bound[0]) * x / np.where(norm > 0, norm, 1.0)
    V = polytope_vertices(disturbance.Hw, disturbance.hw).astype(float)
    return V[rng.integers(0, len(V), size=(count, N))]


def vertices(disturbance, *, N: int, nw: int) -> np.ndarray | None:
    r"""Every vertex of :math:`\mathcal W^N`, shape ``(count, N, nw)``, or None when
    there are more than :data:`VERTEX_LIMIT` (or the set is a ball, with no vertices).
    """
    if disturbance.kind == "ball":
        return None
    if disturbance.kind == "box":
        V = np.array(list(itertools.product([-1.0, 1.0], repeat=nw))) * \
            disturbance.bounds(nw).astype(float)
    else:
        V = polytope_vertices(disturbance.Hw, disturbance.hw).astype(float)
    if len(V) ** N > VERTEX_LIMIT:
        return None
    return np.array([np.stack(c) for c in itertools.product(V, repeat=N)]).reshape(-1, N, nw)


ENUMERATION_LIMIT = 20_000
r"""A polytope whose :math:`\binom{q}{n_w}` square subsystems are at most this many has
its vertices enumerated by solving each exactly; a larger one's come from qhull
(``scipy.spatial.HalfspaceIntersection``) and are then made exact, each from its active
rows."""


def polytope_vertices(Hw: np.ndarray, hw: np.ndarray) -> np.ndarray:
    r"""The vertices of :math:`\{w : H_w w \le h_w\}`, exactly (Fractions).

    Small sets (:data:`ENUMERATION_LIMIT`): every square subsystem of rows is solved in
    exact arithmetic (python-flint) and its solution kept when it satisfies every row.
    Larger ones (a 40-row polytope in :math:`\mathbb R^6` has 3.8 million subsystems):
    qhull finds the vertices in floating point from an interior point, and each is then
    recomputed exactly from :math:`n_w` independent rows active at it and checked
    exactly against every row (each vertex returned is exact; that none is missing rests
    on qhull, and the tests compare the two ways on smaller sets).  Boundedness is decided exactly: the set (which contains
    0) is bounded iff each :math:`\pm e_i` is a nonnegative combination of the rows of
    :math:`H_w` (a certificate found by an LP and verified in exact arithmetic, or by
    sympy's exact simplex when the LP finds none).

    Raises
    ------
    InvalidInputError
        When the set is unbounded (its recession cone is not zero), or too degenerate
        (empty interior) for qhull and too large to enumerate.

    Examples
    --------
    >>> H = np.array([[1, 0], [0, 1], [-1, -1]], dtype=object)
    >>> sorted(map(tuple, polytope_vertices(H, np.array([1, 1, 1], dtype=object)).tolist()))
    [(Fraction(-2, 1), Fraction(1, 1)), (Fraction(1, 1), Fraction(-2, 1)), (Fraction(1, 1), Fraction(1, 1))]
    """
    return _polytope_vertices(tuple(map(tuple, Hw.tolist())), tuple(hw.tolist()))


@functools.lru_cache(maxsize=16)
def _polytope_vertices(H: tuple, h: tuple) -> np.ndarray:
    """:func:`polytope_vertices` on hashable rows, cached: a solve enumerates the set's
    vertices for the margin, the sampling and the vertex check."""
    import math

    q, nw = len(H), len(H[0])
    if not _bounded(H):
        raise InvalidInputError("disturbance", expected="a bounded polytope",
                                found="an unbounded set {Hw w <= hw}")
    found = None
    if math.comb(q, nw) > ENUMERATION_LIMIT:
        found = _qhull_vertices(H, h)
        if found is None:
            raise InvalidInputError(
                "disturbance", expected=f"a polytope with an interior, or at most "
                f"{ENUMERATION_LIMIT} square subsystems (q choose n_w) to enumerate",
                found=f"{q} rows in R^{nw} and an empty interior")
    if found is None:
        found = _enumerated_vertices(H, h)
    out = np.array(sorted(found), dtype=object).reshape(-1, nw)
    out.flags.writeable = False  # shared by every caller
    return out


def _flint_rows(H: tuple, h: tuple):
    import flint

    q, nw = len(H), len(H[0])
    Hf = flint.fmpq_mat(q, nw, [flint.fmpq(x.numerator, x.denominator) for r in H for x in r])
    hf = [flint.fmpq(x.numerator, x.denominator) for x in h]
    return Hf, hf


def _exact_point(Hf, hf, rows, nw: int):
    """The exact solution of rows ``rows`` held with equality, if it is a point that
    satisfies every row; else None."""
    import flint

    M = flint.fmpq_mat(nw, nw, [Hf[i, j] for i in rows for j in range(nw)])
    try:
        x = M.solve(flint.fmpq_mat(nw, 1, [hf[i] for i in rows]))
    except ZeroDivisionError:  # singular: these rows meet in no single point
        return None
    Hx = Hf * x
    if all(Hx[i, 0] <= hf[i] for i in range(Hf.nrows())):
        return tuple(Fraction(int(x[i, 0].p), int(x[i, 0].q)) for i in range(nw))
    return None


def _enumerated_vertices(H: tuple, h: tuple) -> set:
    q, nw = len(H), len(H[0])
    Hf, hf = _flint_rows(H, h)
    found = set()
    for rows in itertools.combinations(range(q), nw):
        point = _exact_point(Hf, hf, rows, nw)
        if point is not None:
            found.add(point)
    return found


def _qhull_vertices(H: tuple, h: tuple) -> set | None:
    """qhull's vertices made exact, or None when the set has no interior (or qhull
    fails)."""
    import flint
    from scipy.optimize import linprog
    from scipy.spatial import HalfspaceIntersection

    nw = len(H[0])
    Hn = np.array([[float(x) for x in r] for r in H])
    hn = np.array([float(x) for x in h])
    norms = np.linalg.norm(Hn, axis=1)
    # the Chebyshev centre: max r subject to H c + r |H_i| <= h
    lp = linprog(np.r_[np.zeros(nw), -1.0], A_ub=np.c_[Hn, norms], b_ub=hn,
                 bounds=[(None, None)] * nw + [(0, None)], method="highs")
    if lp.status != 0 or lp.x[-1] <= 1e-9 * max(1.0, float(np.abs(hn).max())):
        return None
    try:
        hull = HalfspaceIntersection(np.c_[Hn, -hn], lp.x[:nw])
    except Exception:  # noqa: BLE001 - qhull's QhullError and its precision failures
        return None
    Hf, hf = _flint_rows(H, h)
    scale = max(1.0, float(np.abs(hn).max()))
    found = set()
    for v in hull.intersections:
        active = np.flatnonzero(np.abs(Hn @ v - hn) <= 1e-7 * scale * np.maximum(norms, 1.0))
        # nw independent active rows, chosen exactly
        chosen, rank = [], 0
        for i in active:
            trial = chosen + [int(i)]
            M = flint.fmpq_mat(len(trial), nw, [Hf[r, j] for r in trial for j in range(nw)])
            if M.rank() > rank:
                chosen, rank = trial, rank + 1
            if rank == nw:
                break
        point = _exact_point(Hf, hf, chosen, nw) if rank == nw else None
        if point is None:
            return None  # a float vertex that is no exact vertex: do not guess
        found.add(point)
    return found


def _bounded(H: tuple) -> bool:
    r"""Whether :math:`\{w : H_w w \le h_w\}` (which contains 0) is bounded, exactly:
    :math:`\max \pm w_i` over :math:`\{H_w w \le 0\}` is finite for every :math:`i`,
    i.e. :math:`\pm e_i = H_w^\top y` for some :math:`y \ge 0`.  An LP (HiGHS) proposes
    each :math:`y`, exact arithmetic verifies it on its support; a direction without a
    verified certificate is decided by sympy's exact simplex."""
    for i in range(len(H[0])):
        for sign in (1, -1):
            if not _certified_direction(H, i, sign) and not _exact_direction(H, i, sign):
                return False
    return True


def _certified_direction(H: tuple, i: int, sign: int) -> bool:
    import flint
    from scipy.optimize import linprog

    q, nw = len(H), len(H[0])
    Hn = np.array([[float(x) for x in r] for r in H])
    target = np.zeros(nw)
    target[i] = sign
    lp = linprog(np.ones(q), A_eq=Hn.T, b_eq=target, bounds=[(0, None)] * q, method="highs")
    if lp.status != 0:
        return False
    support = [int(j) for j in np.flatnonzero(lp.x > 1e-12)]
    if not support:
        return False
    # exact: the columns H_J^T; solve H_J^T y = target on an independent subset of rows
    A = flint.fmpq_mat(nw, len(support), [flint.fmpq(H[j][r].numerator, H[j][r].denominator)
                                           for r in range(nw) for j in support])
    b = flint.fmpq_mat(nw, 1, [flint.fmpq(int(target[r])) for r in range(nw)])
    rows, rank = [], 0
    for r in range(nw):
        trial = rows + [r]
        M = flint.fmpq_mat(len(trial), len(support), [A[t, c] for t in trial
                                                       for c in range(len(support))])
        if M.rank() > rank:
            rows, rank = trial, rank + 1
    if rank != len(support):
        return False
    M = flint.fmpq_mat(rank, rank, [A[t, c] for t in rows for c in range(rank)])
    try:
        y = M.solve(flint.fmpq_mat(rank, 1, [b[t, 0] for t in rows]))
    except ZeroDivisionError:
        return False
    if any(y[c, 0] < 0 for c in range(rank)):
        return False
    return all(sum((A[r, c] * y[c, 0] for c in range(rank)), flint.fmpq(0)) == b[r, 0]
               for r in range(nw))


def _exact_direction(H: tuple, i: int, sign: int) -> bool:
    import sympy
    from sympy import symbols
    from sympy.solvers.simplex import UnboundedLPError, lpmax

    q, nw = len(H), len(H[0])
    Hs = sympy.Matrix(q, nw, [sympy.Rational(x.numerator, x.denominator) for r in H for x in r])
    w = symbols(f"w0:{nw}", real=True)
    cone = [sum(Hs[r, j] * w[j] for j in range(nw)) <= 0 for r in range(q)]
    try:
        lpmax(sign * w[i], cone)
    except UnboundedLPError:
        return False
    return True
