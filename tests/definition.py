r"""Definition 2 of Furieri and Kamgarpour, for the tests: the project's one oracle,
:mod:`proofs._definition`, read on qigraph objects.

The arithmetic and Definition 2 itself (exact products, :math:`CA^gB`, the stacked
:math:`\mathbf{CB}`, boolean products, the violated entries) are those of
``proofs/_definition.py``, which imports nothing of qigraph; this module only adapts:
the only things read from qigraph objects are the plant's matrices ``plant.A``,
``plant.B``, ``plant.C`` (numpy object arrays of Fraction, or tuples of them for a
time-varying plant) and the blocks ``structure.block(k, j)``.  Nothing here calls
qigraph's checker, its Markov patterns, its stacked matrices or its boolean kernel.  The
time-varying blocks :math:`C_h A_{h-1} \cdots A_{l+1} B_l` are formed here, with the
oracle's exact products.

Definition 2: :math:`\mathcal S = \mathrm{Sparse}(\mathbf S)` is QI with respect to
:math:`\mathbf{CB}` iff :math:`\mathbf L\,\mathbf{CB}\,\mathbf L' \in \mathcal S` for all
:math:`\mathbf L, \mathbf L' \in \mathcal S`.  The map :math:`(\mathbf L, \mathbf L')
\mapsto \mathbf L\,\mathbf{CB}\,\mathbf L'` is bilinear and :math:`\mathcal S` is spanned
by the single-entry matrices :math:`E_{r,i}` with :math:`\mathbf S(r,i) = 1`, so QI holds
iff :math:`E_{r,i}\,\mathbf{CB}\,E_{l,c} = \mathbf{CB}(i,l)\,E_{r,c} \in \mathcal S` for
every such pair, i.e. iff :math:`\mathbf S(r,i) = 1`, :math:`\mathbf{CB}(i,l) \ne 0`,
:math:`\mathbf S(l,c) = 1` imply :math:`\mathbf S(r,c) = 1`.  (Sufficiency: a general
product is a linear combination of these; necessity: take :math:`\mathbf L = E_{r,i}`,
:math:`\mathbf L' = E_{l,c}`.)

Indices follow DESIGN.md: stacked row :math:`r = k m + a`, stacked column
:math:`c = j p + b`; block :math:`(h, l)` of :math:`\mathbf{CB}` is
:math:`C A^{h-l-1} B` for :math:`l < h \le N`, zero otherwise; for a time-varying plant
(its matrices tuples, one per time) :math:`C_h A_{h-1} \cdots A_{l+1} B_l`
(:func:`block_parameter`).

Examples
--------
>>> import qigraph as qg
>>> plant = qg.Plant([[0]], [[1]])
>>> cb = stacked_cb(plant, 2)
>>> [[str(x) for x in row] for row in cb]
[['0', '0', '0'], ['1', '0', '0'], ['0', '1', '0']]
>>> violated_entries(plant, qg.sensing([[1]], horizon=3))
set()
"""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np

from proofs import _definition as oracle

__all__ = [
    "matmul",
    "markov_parameters",
    "markov_patterns",
    "stacked_cb",
    "block_parameter",
    "time_varying",
    "stacked_s",
    "violated_entries",
    "is_qi",
    "product_outside",
    "random_member",
    "single_entry",
    "witness",
    "closure",
    "struct_cb",
]

Matrix = list[list[Fraction]]


# -- exact linear algebra, written out ---------------------------------------------------

def _rows(M) -> Matrix:
    """A qigraph matrix (numpy object array of Fraction) as a list of lists of Fraction."""
    return [[Fraction(x) for x in row] for row in np.asarray(M, dtype=object).tolist()]


matmul = oracle.matmul
"""The exact product of two list-of-lists matrices (:func:`proofs._definition.matmul`).

>>> matmul([[Fraction(1), Fraction(2)]], [[Fraction(3)], [Fraction(1, 2)]])
[[Fraction(4, 1)]]
"""


def markov_parameters(plant, count: int) -> list[Matrix]:
    r""":math:`C A^g B` for :math:`g = 0, \dots, count-1`, exactly."""
    return oracle.markov_parameters(_rows(plant.A), _rows(plant.B), _rows(plant.C), count)


def markov_patterns(plant, count: int) -> list[np.ndarray]:
    r""":math:`\Delta_g = \mathrm{Struct}(C A^g B)` from :func:`markov_parameters`."""
    return [np.array([[x != 0 for x in row] for row in M], dtype=bool).reshape(plant.p, plant.m)
            for M in markov_parameters(plant, count)]


def _at(M, k: int) -> Matrix:
    """A plant matrix at time ``k``: a tuple of matrices (list-valued) or one matrix."""
    return _rows(M[k] if isinstance(M, tuple) else M)


def time_varying(plant) -> bool:
    """Whether some matrix of the plant is a list, one per time."""
    return any(isinstance(getattr(plant, key), tuple) for key in "ABC")


def block_parameter(plant, h: int, l: int) -> Matrix:  # noqa: E741
    r"""Block :math:`(h, l)` of a time-varying plant's :math:`\mathbf{CB}`, exactly:
    :math:`C_h A_{h-1} \cdots A_{l+1} B_l`, the state :math:`x_h` that :math:`u_l` moves
    (:math:`x_{l+1} = B_l u_l`, then :math:`x_{t+1} = A_t x_t`), read by :math:`C_h`."""
    X = _at(plant.B, l)
    for t in range(l + 1, h):
        X = matmul(_at(plant.A, t), X)
    return matmul(_at(plant.C, h), X)


def stacked_cb(plant, horizon: int) -> Matrix:
    r"""The stacked :math:`\mathbf{CB}`, ``p(N+1) x m(N+1)``, exactly.  For a time-varying
    plant block :math:`(h, l)` is :func:`block_parameter` for :math:`h \le N-1` and zero
    for :math:`h = N` (there is no :math:`C_N`)."""
    N, m, p = horizon, plant.m, plant.p
    if not time_varying(plant):
        return oracle.stacked_cb(_rows(plant.A), _rows(plant.B), _rows(plant.C), N)
    zero = [[Fraction(0)] * m for _ in range(p)]
    out = [[Fraction(0)] * (m * (N + 1)) for _ in range(p * (N + 1))]
    for h in range(N + 1):
        for l in range(h):  # noqa: E741 - the paper's l
            block = block_parameter(plant, h, l) if h < N else zero
            for c in range(p):
                for d in range(m):
                    out[h * p + c][l * m + d] = block[c][d]
    return out


def stacked_s(structure) -> np.ndarray:
    r"""The stacked :math:`\mathbf S`, assembled here from ``structure.block(k, j)``."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    out = np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)
    for k in range(N + 1):
        for j in range(N + 1):
            block = np.asarray(structure.block(k, j), dtype=bool)
            for a in range(m):
                for b in range(p):
                    out[k * m + a, j * p + b] = bool(block[a, b])
    return out


# -- Definition 2 --------------------------------------------------------------------------

def violated_entries(plant, structure, *, cb: Matrix | None = None
                     ) -> set[tuple[int, int, int, int]]:
    r"""Entries :math:`(k, j, a, b)` at which Definition 2 fails (empty iff QI).

    ``(r, c)`` is violated iff some single-entry :math:`E_{r,i} \in \mathcal S` and
    :math:`E_{l,c} \in \mathcal S` have :math:`\mathbf{CB}(i,l) \ne 0` while
    :math:`\mathbf S(r, c) = 0`.
    """
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S = stacked_s(structure)
    cb = stacked_cb(plant, N) if cb is None else cb
    out = set()
    for r, c in np.argwhere(oracle.violated(S, struct_cb(cb))).tolist():
        k, a = divmod(r, m)
        j, b = divmod(c, p)
        out.add((k, j, a, b))
    return out


def is_qi(plant, structure) -> bool:
    """Definition 2's verdict."""
    return not violated_entries(plant, structure)


# -- explicit members of Sparse(S) ------------------------------------------------------------

def product_outside(L: Matrix, cb: Matrix, Lp: Matrix, S: np.ndarray) -> dict:
    r"""The entries of :math:`\mathbf L\,\mathbf{CB}\,\mathbf L'` that are nonzero where
    :math:`\mathbf S` is zero, as ``{(r, c): value}`` (empty iff the product is in
    :math:`\mathrm{Sparse}(\mathbf S)`)."""
    P = matmul(matmul(L, cb), Lp)
    return {(r, c): x for r, row in enumerate(P) for c, x in enumerate(row)
            if x != 0 and not S[r, c]}


def random_member(S: np.ndarray, rng: random.Random, *, bound: int = 10**6) -> Matrix:
    r"""A random element of :math:`\mathrm{Sparse}(\mathbf S)` with exact rational entries,
    nonzero exactly where :math:`\mathbf S` is one (numerators in ``[-bound, bound]``,
    denominators in ``[1, 7]``)."""
    out = []
    for row in S:
        out.append([Fraction(rng.choice([-1, 1]) * rng.randint(1, bound), rng.randint(1, 7))
                    if s else Fraction(0) for s in row])
    return out


def single_entry(shape: tuple[int, int], r: int, c: int) -> Matrix:
    """The matrix :math:`E_{r,c}`."""
    out = [[Fraction(0)] * shape[1] for _ in range(shape[0])]
    out[r][c] = Fraction(1)
    return out


def witness(violation, *, m: int, p: int, N: int) -> tuple[Matrix, Matrix, tuple[int, int]]:
    r"""The single-entry witness of a Theorem 1 violation (k, h, g, j, a, c, d, b):
    :math:`\mathbf L = E_{km+a,\,hp+c}`, :math:`\mathbf L' = E_{(h-g-1)m+d,\,jp+b}`, whose
    product through :math:`\mathbf{CB}` is :math:`C A^g B\,(c, d)` at ``(km+a, jp+b)``."""
    v = violation
    shape = (m * (N + 1), p * (N + 1))
    L = single_entry(shape, v.k * m + v.a, v.h * p + v.c)
    Lp = single_entry(shape, (v.h - v.g - 1) * m + v.d, v.j * p + v.b)
    return L, Lp, (v.k * m + v.a, v.j * p + v.b)


# -- QI structures by closure ------------------------------------------------------------------

_bool_product = oracle.bool_product


def closure(S: np.ndarray, delta: np.ndarray) -> np.ndarray:
    r"""The least :math:`\mathbf S^* \ge \mathbf S` with
    :math:`\mathbf S^* \boldsymbol\Delta \mathbf S^* \le \mathbf S^*` (iterate
    :math:`\mathbf S \leftarrow \mathbf S + \mathbf S \boldsymbol\Delta \mathbf S` to its
    fixpoint), in plain numpy boolean arithmetic.

    >>> S = np.array([[1, 0], [0, 1]], bool); D = np.array([[0, 1], [0, 0]], bool)
    >>> closure(S, D).astype(int).tolist()
    [[1, 1], [0, 1]]
    """
    S = np.array(S, dtype=bool)
    while True:
        nxt = S | _bool_product(_bool_product(S, delta), S)
        if np.array_equal(nxt, S):
            return S
        S = nxt


def struct_cb(cb: Matrix) -> np.ndarray:
    r""":math:`\mathrm{Struct}(\mathbf{CB})` as a bool array."""
    return np.array([[x != 0 for x in row] for row in cb], dtype=bool)
