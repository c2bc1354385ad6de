r"""The stacked matrices of the paper's appendix, exactly.

.. math::

    \mathbf x = \mathbf A x_0 + \mathbf B \mathbf u + \mathbf E_D \mathbf w, \qquad
    \mathbf y = \mathbf C \mathbf x + \mathbf H \mathbf w, \qquad
    \mathbf P = \mathbf C \mathbf E_D + \mathbf H,

    F = \mathbf U \mathbf B + \mathbf V, \qquad G = \mathbf U \mathbf E_D, \qquad
    c = \begin{bmatrix} \mathbf 1_N \otimes b \\ z \end{bmatrix} - \mathbf U \mathbf A x_0,

so that the constraints read :math:`F \mathbf u + G \mathbf w \le c`.  Every matrix is
built block by block from the exact powers :math:`A^g` (no product of stacked matrices
is formed), as numpy object arrays of Fractions; :meth:`Stacked.numeric` gives the float
copies handed to the solver.  Vectors :math:`\mathbf u, \mathbf w` carry the paper's zero
last block.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import InvalidInputError

__all__ = ["Stacked"]

NAMES = ("A", "E", "B", "E_D", "C", "H", "U", "V", "F", "G", "c", "P", "CB", "CA")
"""The stacked matrices, as attributes of :class:`Stacked`."""


def _zeros(rows: int, cols: int) -> np.ndarray:
    return np.full((rows, cols), Fraction(0), dtype=object)


class Stacked:
    r"""The appendix's stacked matrices for a plant, a horizon and constraints.

    Parameters
    ----------
    plant : qigraph.Plant
    control : qigraph.Control
    horizon : int

    Attributes
    ----------
    A, E, B, E_D, C, H, U, V, F, G, c, P, CB, CA : numpy.ndarray of Fraction
        As in the appendix; ``CB`` is :math:`\mathbf{C}\mathbf{B}` and ``CA`` the vector
        :math:`\mathbf C \mathbf A x_0`.
    rows : int
        :math:`Ns + r`, the number of constraint rows.

    Examples
    --------
    >>> import qigraph as qg
    >>> from qigraph.synthesis import Control, Disturbance
    >>> plant = qg.Plant([[2]], [[1]])
    >>> ctl = Control(x0=[1], U=[[1]], V=[[0]], b=[5], disturbance=Disturbance.box(1))
    >>> st = Stacked(plant, ctl, horizon=2)
    >>> st.B.astype(int)
    array([[0, 0, 0],
           [1, 0, 0],
           [2, 1, 0]])
    >>> [str(x) for x in st.c]
    ['4', '3']
    """

    def __init__(self, plant, control, *, horizon: int):
        N = horizon
        n, m, p, nw = plant.n, plant.m, plant.p, plant.nw
        s, r = control.s, control.r
        A, B, C, D, H = plant.A, plant.B, plant.C, plant.D, plant.H
        powers = [np.array(_identity(n), dtype=object)]
        for _ in range(N):
            powers.append(A.dot(powers[-1]))
        AB = [Ag.dot(B) for Ag in powers]
        AD = [Ag.dot(D) for Ag in powers]
        self.horizon, self.rows = N, N * s + r
        self.A = np.vstack(powers)
        self.E = _toeplitz(powers, N=N, rows=n, cols=n)
        self.B = _toeplitz(AB, N=N, rows=n, cols=m)
        self.E_D = _toeplitz(AD, N=N, rows=n, cols=nw)
        self.C = _block_diagonal(C, N + 1)
        self.H = _block_diagonal(H, N + 1)
        self.U = _zeros(N * s + r, n * (N + 1))
        self.V = _zeros(N * s + r, m * (N + 1))
        for k in range(N):
            self.U[k * s:(k + 1) * s, k * n:(k + 1) * n] = control.U
            self.V[k * s:(k + 1) * s, k * m:(k + 1) * m] = control.V
        self.U[N * s:, N * n:] = control.R
        # F = U B + V, G = U E_D, P = C E_D + H, CB, block by block.
        self.F = self.V.copy()
        self.G = _zeros(N * s + r, nw * (N + 1))
        self.P = self.H.copy()
        self.CB = _zeros(p * (N + 1), m * (N + 1))
        UAB = [control.U.dot(X) for X in AB]
        UAD = [control.U.dot(X) for X in AD]
        RAB = [control.R.dot(X) for X in AB]
        RAD = [control.R.dot(X) for X in AD]
        CAB = [C.dot(X) for X in AB]
        CAD = [C.dot(X) for X in AD]
        for k in range(1, N + 1):
            for j in range(k):
                g = k - j - 1
                self.CB[k * p:(k + 1) * p, j * m:(j + 1) * m] = CAB[g]
                self.P[k * p:(k + 1) * p, j * nw:(j + 1) * nw] += CAD[g]
                if k < N:
                    self.F[k * s:(k + 1) * s, j * m:(j + 1) * m] += UAB[g]
                    self.G[k * s:(k + 1) * s, j * nw:(j + 1) * nw] = UAD[g]
                else:
                    self.F[N * s:, j * m:(j + 1) * m] += RAB[g]
                    self.G[N * s:, j * nw:(j + 1) * nw] = RAD[g]
        x0 = control.x0
        self.c = np.concatenate(
            [control.b - control.U.dot(powers[k].dot(x0)) for k in range(N)]
            + [control.z - control.R.dot(powers[N].dot(x0))])
        self.CA = np.concatenate([C.dot(powers[k].dot(x0)) for k in range(N + 1)])
        for name in NAMES:
            getattr(self, name).flags.writeable = False
        self._numeric: dict[str, np.ndarray] = {}

    def numeric(self, name: str) -> np.ndarray:
        """The float copy of the stacked matrix ``name`` (one of :data:`NAMES`), cached."""
        if name not in self._numeric:
            try:
                out = getattr(self, name).astype(float)
            except OverflowError:
                raise InvalidInputError(
                    "plant", expected="stacked matrices within floating-point range (|x| <= "
                    "1.8e308) for the solver", found=f"an entry of {name} (powers of A up to "
                    f"A^{self.horizon}) beyond it") from None
            out.flags.writeable = False
            self._numeric[name] = out
        return self._numeric[name]

    def __repr__(self) -> str:
        return f"Stacked(horizon={self.horizon}, rows={self.rows})"


def _identity(n: int) -> list[list[Fraction]]:
    return [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]


def _toeplitz(blocks: list[np.ndarray], *, N: int, rows: int, cols: int) -> np.ndarray:
    """Block (k, j) = ``blocks[k - j - 1]`` for j < k <= N, else zero (the appendix's
    :math:`\\mathbf E` times :math:`I_{N+1} \\otimes X`)."""
    out = _zeros(rows * (N + 1), cols * (N + 1))
    for k in range(1, N + 1):
        for j in range(k):
            out[k * rows:(k + 1) * rows, j * cols:(j + 1) * cols] = blocks[k - j - 1]
    return out


def _block_diagonal(X: np.ndarray, count: int) -> np.ndarray:
    rows, cols = X.shape
    out = _zeros(rows * count, cols * count)
    for k in range(count):
        out[k * rows:(k + 1) * rows, k * cols:(k + 1) * cols] = X
    return out
