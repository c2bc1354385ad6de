r"""Definition 2 and the exact arithmetic the proofs need, written out independently:
the project's one oracle, which ``tests/definition.py`` reads on qigraph objects.

Nothing here imports qigraph: plants are plain matrices of Python ints or
:class:`~fractions.Fraction`, structures are stacked bool arrays, and boolean products
are integer matrix products of 0/1 arrays (counts of nonnegative terms: no
cancellation, no tolerance).

**Definition 2.** :math:`\mathcal S = \mathrm{Sparse}(\mathbf S)` is QI with respect to
:math:`\mathbf{CB}` iff :math:`\mathbf L\,\mathbf{CB}\,\mathbf L' \in \mathcal S` for all
:math:`\mathbf L, \mathbf L' \in \mathcal S`.

It is decided exactly by the single-entry argument: the map
:math:`(\mathbf L, \mathbf L') \mapsto \mathbf L\,\mathbf{CB}\,\mathbf L'` is bilinear and
:math:`\mathcal S` is spanned by the :math:`E_{r,i}` with :math:`\mathbf S(r,i) = 1`, and
:math:`E_{r,i}\,\mathbf{CB}\,E_{l,c} = \mathbf{CB}(i,l)\,E_{r,c}`.  So QI fails at
:math:`(r, c)` iff :math:`\mathbf S(r,c) = 0` and there are :math:`i, l` with
:math:`\mathbf S(r,i) = 1`, :math:`\mathbf{CB}(i,l) \ne 0` and :math:`\mathbf S(l,c) = 1`
(necessity: take :math:`\mathbf L = E_{r,i}`, :math:`\mathbf L' = E_{l,c}`; sufficiency:
every product is a linear combination of these).  In matrix form, with the
boolean product, :math:`\mathbf S\,\mathrm{Struct}(\mathbf{CB})\,\mathbf S \le \mathbf S`.
Note that the product is of :math:`\mathrm{Struct}(\mathbf{CB})`, not of
:math:`\mathbf{CB}`: :math:`\mathrm{Struct}(\mathbf S\,\mathbf{CB}\,\mathbf S)` with
real :math:`\mathbf{CB}` can cancel where some :math:`\mathbf L, \mathbf L'` do not.

Indices: stacked row :math:`r = km + a`, column :math:`c = jp + b`; block
:math:`(h, l)` of :math:`\mathbf{CB}` is :math:`CA^{h-l-1}B` for :math:`l < h \le N`.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np

__all__ = [
    "Matrix",
    "all_binary",
    "EXACT_INNER",
    "bool_product",
    "bool_power",
    "markov_parameters",
    "markov_patterns",
    "batched_markov_patterns",
    "stacked_cb",
    "stacked_delta",
    "stacked_s",
    "violated",
    "is_qi",
    "matmul",
    "identity",
    "inverse",
    "combine",
    "outside",
]

Matrix = list[list[Fraction]]


# -- binary matrices ------------------------------------------------------------------

def all_binary(rows: int, cols: int) -> np.ndarray:
    """Every ``rows x cols`` binary matrix, shape ``(2**(rows*cols), rows, cols)``;
    matrix ``t`` has entry ``(i, j)`` equal to bit ``i*cols + j`` of ``t``."""
    t = np.arange(2 ** (rows * cols), dtype=np.int64)[:, None]
    bits = (t >> np.arange(rows * cols)) & 1
    return bits.astype(bool).reshape(-1, rows, cols)


EXACT_INNER = 1 << 24
"""float32 holds every integer up to 2**24 exactly, whatever the order of summation."""


def bool_product(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    r"""Boolean product :math:`XY := \mathrm{Struct}(XY)` of 0/1 arrays (batched over
    leading axes).

    Each entry of the 0/1 product is a count of index pairs, an integer between 0 and
    the inner dimension; in float32 (BLAS) such sums are exact while the inner
    dimension is below :data:`EXACT_INNER`, so ``count > 0`` is exact.
    """
    X, Y = np.asarray(X), np.asarray(Y)
    if X.shape[-1] >= EXACT_INNER:
        raise ValueError("bool_product: inner dimension too large for exact float32 counts")
    return np.matmul(X.astype(np.float32), Y.astype(np.float32)) > 0


def bool_power(Z: np.ndarray, r: int) -> np.ndarray:
    r"""Boolean power :math:`Z^r` with :math:`Z^0 = I`, by repeated products."""
    out = np.broadcast_to(np.eye(Z.shape[-1], dtype=bool), Z.shape).copy()
    for _ in range(r):
        out = bool_product(out, Z)
    return out


# -- the plant, exactly ----------------------------------------------------------------

def _exact(M) -> Matrix:
    return [[Fraction(x) for x in row] for row in np.asarray(M, dtype=object).tolist()]


def matmul(X: Matrix, Y: Matrix) -> Matrix:
    """Exact product of two list-of-lists matrices."""
    cols = range(len(Y[0])) if Y else range(0)
    return [[sum((row[t] * Y[t][j] for t in range(len(Y))), Fraction(0)) for j in cols]
            for row in X]


def markov_parameters(A, B, C, count: int) -> list[Matrix]:
    r""":math:`CA^gB` for :math:`g = 0, \dots, count-1`, in exact arithmetic."""
    A, X, C = _exact(A), _exact(B), _exact(C)
    out = []
    for _ in range(count):
        out.append(matmul(C, X))
        X = matmul(A, X)
    return out


def markov_patterns(A, B, C, count: int) -> list[np.ndarray]:
    r""":math:`\Delta_g = \mathrm{Struct}(CA^gB)`, exactly, as bool arrays."""
    return [np.array([[x != 0 for x in row] for row in M], dtype=bool)
            for M in markov_parameters(A, B, C, count)]


def batched_markov_patterns(A: np.ndarray, B: np.ndarray, C: np.ndarray, count: int
                            ) -> np.ndarray:
    r""":math:`\Delta_g` for a batch of integer plants, shape ``(batch, count, p, m)``.

    ``A, B, C`` are int64 arrays ``(batch, n, n)``, ``(batch, n, m)``, ``(batch, p, n)``.
    Integer products are exact as long as nothing overflows; the bound
    :math:`|CA^gB| \le n^{g+1} M^{g+2}` (``M`` the largest entry) is checked first.
    """
    n = A.shape[-1]
    M = int(max(np.abs(A).max(initial=0), np.abs(B).max(initial=0),
                np.abs(C).max(initial=0), 1))
    if n ** count * M ** (count + 1) >= 2 ** 62:
        raise OverflowError("int64 could overflow: use markov_patterns")
    out = np.empty((A.shape[0], count, C.shape[1], B.shape[2]), dtype=bool)
    X = B.astype(np.int64)
    for g in range(count):
        out[:, g] = np.matmul(C, X) != 0
        X = np.matmul(A, X)
    return out


def stacked_cb(A, B, C, horizon: int) -> Matrix:
    r"""The exact :math:`\mathbf{CB}`, :math:`p(N+1) \times m(N+1)`."""
    N = horizon
    markov = markov_parameters(A, B, C, N)
    p, m = len(_exact(C)), len(_exact(B)[0])
    out = [[Fraction(0)] * (m * (N + 1)) for _ in range(p * (N + 1))]
    for h, l in itertools.product(range(N + 1), repeat=2):  # noqa: E741
        if l < h:
            for c, d in itertools.product(range(p), range(m)):
                out[h * p + c][l * m + d] = markov[h - l - 1][c][d]
    return out


def stacked_delta(deltas, horizon: int) -> np.ndarray:
    r""":math:`\mathrm{Struct}(\mathbf{CB})` from :math:`\Delta_0, \dots, \Delta_{N-1}`
    (batched: ``deltas`` of shape ``(..., N, p, m)``); block :math:`(h, l)` is
    :math:`\Delta_{h-l-1}` for :math:`l < h \le N`."""
    deltas = np.asarray(deltas, dtype=bool)
    *lead, count, p, m = deltas.shape
    N = horizon
    if count < N:
        raise ValueError(f"stacked_delta: {N} patterns needed, {count} given")
    out = np.zeros((*lead, p * (N + 1), m * (N + 1)), dtype=bool)
    for h in range(1, N + 1):
        for l in range(h):  # noqa: E741
            out[..., h * p:(h + 1) * p, l * m:(l + 1) * m] = deltas[..., h - l - 1, :, :]
    return out


def stacked_s(blocks, horizon: int, m: int, p: int) -> np.ndarray:
    r"""The stacked :math:`\mathbf S` from ``blocks[(k, j)]`` (missing blocks zero)."""
    N = horizon
    out = np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)
    for (k, j), X in blocks.items():
        if not 0 <= j <= k <= N - 1:
            raise ValueError(f"stacked_s: block ({k}, {j}) outside 0 <= j <= k <= N-1")
        out[k * m:(k + 1) * m, j * p:(j + 1) * p] = np.asarray(X, dtype=bool)
    return out


def violated(S: np.ndarray, delta: np.ndarray) -> np.ndarray:
    r"""Entries at which Definition 2 fails: :math:`\mathbf S\,\boldsymbol\Delta\,
    \mathbf S` (boolean) and not :math:`\mathbf S`; batched over leading axes.

    ``S`` is the stacked structure, ``delta`` is :math:`\mathrm{Struct}(\mathbf{CB})`
    (see the module docstring for why this is exactly Definition 2).
    """
    S = np.asarray(S, dtype=bool)
    return bool_product(bool_product(S, delta), S) & ~S


def is_qi(S: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Definition 2's verdict (batched)."""
    return ~violated(S, delta).any(axis=(-2, -1))


# -- exact matrices for the Youla maps ----------------------------------------------------

def identity(n: int) -> Matrix:
    return [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]


def combine(*terms: tuple[Fraction, Matrix]) -> Matrix:
    r""":math:`\sum_t \alpha_t X_t` for ``terms = ((alpha, X), ...)``."""
    rows, cols = len(terms[0][1]), len(terms[0][1][0])
    return [[sum((a * X[i][j] for a, X in terms), Fraction(0)) for j in range(cols)]
            for i in range(rows)]


def inverse(M: Matrix) -> Matrix:
    """Exact inverse by Gauss-Jordan elimination over the rationals.

    Raises
    ------
    ZeroDivisionError
        If ``M`` is singular.
    """
    n = len(M)
    work = [list(row) + identity(n)[i] for i, row in enumerate(M)]
    for col in range(n):
        pivot = next((r for r in range(col, n) if work[r][col] != 0), None)
        if pivot is None:
            raise ZeroDivisionError("singular matrix")
        work[col], work[pivot] = work[pivot], work[col]
        scale = work[col][col]
        work[col] = [x / scale for x in work[col]]
        for r in range(n):
            if r != col and work[r][col] != 0:
                f = work[r][col]
                work[r] = [x - f * y for x, y in zip(work[r], work[col], strict=True)]
    return [row[n:] for row in work]


def outside(X: Matrix, S: np.ndarray) -> list[tuple[int, int]]:
    r"""Entries where :math:`X` is nonzero and :math:`\mathbf S` is zero (empty iff
    :math:`X \in \mathrm{Sparse}(\mathbf S)`)."""
    return [(r, c) for r, row in enumerate(X) for c, x in enumerate(row)
            if x != 0 and not S[r, c]]
