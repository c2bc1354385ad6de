r"""The stacked matrices of the paper's appendix, exactly.

.. math::

    \mathbf x = \mathbf A x_0 + \mathbf B \mathbf u + \mathbf E_D \mathbf w, \qquad
    \mathbf y = \mathbf C \mathbf x + \mathbf H \mathbf w, \qquad
    \mathbf P = \mathbf C \mathbf E_D + \mathbf H,

    F = \mathbf U \mathbf B + \mathbf V, \qquad G = \mathbf U \mathbf E_D, \qquad
    c = \begin{bmatrix} \mathbf 1_N \otimes b \\ z \end{bmatrix} - \mathbf U \mathbf A x_0,

so that the constraints read :math:`F \mathbf u + G \mathbf w \le c`.  Every matrix is
built block by block from the powers :math:`A^g` (no product of stacked matrices is
formed), or for a time-varying plant from the transitions :math:`\Phi(k, j) = A_{k-1}
\cdots A_j` (block :math:`(k, j)` of :math:`\mathbf B` is :math:`\Phi(k, j+1) B_j`, of
:math:`\mathbf C` the diagonal :math:`C_k`; there is no :math:`C_N` or :math:`H_N`, so
block row :math:`N` of :math:`\mathbf C`, :math:`\mathbf H`, :math:`\mathbf P` and
:math:`\mathbf{CB}` is zero, as in :meth:`qigraph.Plant.stacked_cb`: no controller
reads :math:`y_N`): exactly, as numpy object arrays of Fractions, when an attribute is
first read; in floating point by :meth:`Stacked.numeric`, which the solver's checks use, by the same
construction on float copies of the data (so that a large problem never builds
hundreds of thousands of Fractions it does not need).  Vectors :math:`\mathbf u,
\mathbf w` carry the paper's zero last block.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import InvalidInputError

__all__ = ["Stacked", "sequence"]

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
        :math:`\mathbf C \mathbf A x_0`.  Computed exactly on first use.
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
    >>> [str(x) for x in st.c], st.numeric("c").tolist()
    (['4', '3'], [4.0, 3.0])
    """

    def __init__(self, plant, control, *, horizon: int):
        self.plant, self.control, self.horizon = plant, control, horizon
        self.rows = horizon * control.s + control.r
        self._exact: dict[str, np.ndarray] | None = None
        self._numeric: dict[str, np.ndarray] | None = None

    def __getattr__(self, name: str):
        if name in NAMES:  # computed on first use
            if self.__dict__.get("_exact") is None:
                self._exact = _build_any(self.plant, self.control, self.horizon, exact=True)
            return self._exact[name]
        raise AttributeError(name)

    def numeric(self, name: str) -> np.ndarray:
        """The float copy of the stacked matrix ``name`` (one of :data:`NAMES`): rounded
        from the exact one when that was computed, else built in floating point.

        Raises
        ------
        InvalidInputError
            When an entry is beyond floating-point range (powers of :math:`A`, or
            products of the :math:`A_k`).
        """
        if name not in NAMES:
            raise InvalidInputError("name", expected="one of " + ", ".join(NAMES),
                                    found=repr(name))
        if self._numeric is None:
            if self._exact is not None:
                out = {}
                for key, M in self._exact.items():
                    try:
                        out[key] = M.astype(float)
                    except OverflowError:
                        out[key] = np.full(M.shape, np.inf)
            else:
                import warnings

                with warnings.catch_warnings():  # an overflow is refused below
                    warnings.simplefilter("ignore", RuntimeWarning)
                    try:
                        out = _build_any(self.plant, self.control, self.horizon,
                                         exact=False)
                    except OverflowError:  # a number of the data beyond floating point
                        raise InvalidInputError(
                            "plant", expected="numbers within floating-point range (|x| <= "
                            "1.8e308) for the solver", found="a larger one") from None
            for M in out.values():
                M.flags.writeable = False
            self._numeric = out
        out = self._numeric[name]
        if not np.isfinite(out).all():
            raise InvalidInputError(
                "plant", expected="stacked matrices within floating-point range (|x| <= "
                "1.8e308) for the solver", found=f"an entry of {name} (" + (
                    "products of the A_k" if self.plant.time_varying else
                    f"powers of A up to A^{self.horizon}") + ") beyond it")
        return out

    def __repr__(self) -> str:
        return f"Stacked(horizon={self.horizon}, rows={self.rows})"


def sequence(plant, name: str, horizon: int, *, exact: bool = False) -> list[np.ndarray]:
    """The plant's matrix ``name`` at each time :math:`k = 0..N-1` (the same array
    ``N`` times for a matrix that is not a list), as Fractions (``exact``) or floats, in
    its full 2-D shape (also with no disturbance).

    Examples
    --------
    >>> import qigraph as qg
    >>> plant = qg.Plant([[[1]], [["1/2"]]], [[3]])
    >>> [M.tolist() for M in sequence(plant, "A", 2)], sequence(plant, "B", 2, exact=True)[1]
    ([[[1.0]], [[0.5]]], array([[Fraction(3, 1)]], dtype=object))
    """
    shapes = {"A": (plant.n, plant.n), "B": (plant.n, plant.m), "C": (plant.p, plant.n),
              "D": (plant.n, plant.nw), "H": (plant.p, plant.nw)}
    value = getattr(plant, name)
    listed = plant.listed(name)

    def conv(M):
        M = np.asarray(M, dtype=object).reshape(shapes[name])
        return M if exact else M.astype(float)
    if not listed:
        one = conv(value)
        return [one] * horizon
    return [conv(M) for M in value]


def _build_any(plant, control, N: int, *, exact: bool) -> dict[str, np.ndarray]:
    if plant.time_varying:
        return _build_time_varying(plant, control, N, exact=exact)
    return _build(plant, control, N, exact=exact)


def _build_time_varying(plant, control, N: int, *, exact: bool) -> dict[str, np.ndarray]:
    r"""The stacked matrices of a time-varying plant from the transitions
    :math:`\Phi(k, j+1) X_j`, column block by column block (block row :math:`N` of
    :math:`\mathbf C`, :math:`\mathbf H` zero)."""
    n, m, p, nw = plant.n, plant.m, plant.p, plant.nw
    s, r = control.s, control.r
    zeros = _zeros if exact else (lambda rows, cols: np.zeros((rows, cols)))  # noqa: E731
    if exact:
        conv = lambda M: np.asarray(M, dtype=object)  # noqa: E731
        eye = np.array(_identity(n), dtype=object)
    else:
        conv = lambda M: np.asarray(M, dtype=object).astype(float)  # noqa: E731
        eye = np.eye(n)
    A, B, C, D, H = (sequence(plant, k, N, exact=exact) for k in "ABCDH")
    U, V = conv(control.U).reshape(s, n), conv(control.V).reshape(s, m)
    R = conv(control.R).reshape(r, n)
    b, z, x0 = conv(control.b), conv(control.z), conv(control.x0)
    rows = N * s + r

    def row_map(k: int, X: np.ndarray) -> np.ndarray:
        """The constraint rows of time k applied to a state block X."""
        return U.dot(X) if k < N else R.dot(X)

    def rows_of(k: int) -> slice:
        return slice(k * s, (k + 1) * s) if k < N else slice(N * s, rows)

    E, EB, ED = (zeros(n * (N + 1), c * (N + 1)) for c in (n, m, nw))
    Cs, Hs = zeros(p * (N + 1), n * (N + 1)), zeros(p * (N + 1), nw * (N + 1))
    F, G = zeros(rows, m * (N + 1)), zeros(rows, nw * (N + 1))
    P, CB = zeros(p * (N + 1), nw * (N + 1)), zeros(p * (N + 1), m * (N + 1))
    Us, Vs = zeros(rows, n * (N + 1)), zeros(rows, m * (N + 1))
    for k in range(N):
        Cs[k * p:(k + 1) * p, k * n:(k + 1) * n] = C[k]
        Hs[k * p:(k + 1) * p, k * nw:(k + 1) * nw] = H[k]
        P[k * p:(k + 1) * p, k * nw:(k + 1) * nw] = H[k]
        Us[k * s:(k + 1) * s, k * n:(k + 1) * n] = U
        Vs[k * s:(k + 1) * s, k * m:(k + 1) * m] = V
        F[k * s:(k + 1) * s, k * m:(k + 1) * m] = V
    Us[N * s:, N * n:] = R
    for j in range(N):  # Phi(k, j+1) times I, B_j, D_j for k = j+1..N
        X, XB, XD = eye, B[j], D[j]
        for k in range(j + 1, N + 1):
            if k > j + 1:
                X, XB, XD = A[k - 1].dot(X), A[k - 1].dot(XB), A[k - 1].dot(XD)
            E[k * n:(k + 1) * n, j * n:(j + 1) * n] = X
            EB[k * n:(k + 1) * n, j * m:(j + 1) * m] = XB
            ED[k * n:(k + 1) * n, j * nw:(j + 1) * nw] = XD
            F[rows_of(k), j * m:(j + 1) * m] = row_map(k, XB)
            G[rows_of(k), j * nw:(j + 1) * nw] = row_map(k, XD)
            if k < N:
                if not exact:
                    CB[k * p:(k + 1) * p, j * m:(j + 1) * m] = C[k].dot(XB)
                P[k * p:(k + 1) * p, j * nw:(j + 1) * nw] = C[k].dot(XD)
    if exact:  # the one exact source of CB
        CB = plant.stacked_cb(N)
    states = [eye]
    for k in range(N):
        states.append(A[k].dot(states[-1]))
    c = np.concatenate([b - U.dot(states[k].dot(x0)) for k in range(N)]
                       + [z - R.dot(states[N].dot(x0))])
    CA = np.concatenate([C[k].dot(states[k].dot(x0)) for k in range(N)]
                        + [zeros(p, 1)[:, 0]])
    out = {"A": np.vstack(states), "E": E, "B": EB, "E_D": ED, "C": Cs, "H": Hs, "U": Us,
           "V": Vs, "F": F, "G": G, "c": c, "P": P, "CB": CB, "CA": CA}
    for M in out.values():
        M.flags.writeable = False
    return out


def _build(plant, control, N: int, *, exact: bool) -> dict[str, np.ndarray]:
    """Every stacked matrix, in Fractions (``exact``) or floats, by one construction."""
    n, m, p, nw = plant.n, plant.m, plant.p, plant.nw
    s, r = control.s, control.r
    if exact:
        conv = lambda M: np.asarray(M, dtype=object)  # noqa: E731
        zeros = _zeros
        eye = np.array(_identity(n), dtype=object)
    else:
        conv = lambda M: np.asarray(M, dtype=object).astype(float)  # noqa: E731
        zeros = lambda rows, cols: np.zeros((rows, cols))  # noqa: E731
        eye = np.eye(n)
    A, B, C = conv(plant.A), conv(plant.B), conv(plant.C)
    D, H = conv(plant.D).reshape(n, nw), conv(plant.H).reshape(p, nw)
    U, V = conv(control.U).reshape(s, n), conv(control.V).reshape(s, m)
    R = conv(control.R).reshape(r, n)
    b, z, x0 = conv(control.b), conv(control.z), conv(control.x0)
    powers = [eye]
    for _ in range(N):
        powers.append(A.dot(powers[-1]))
    AB = [Ag.dot(B) for Ag in powers]
    AD = [Ag.dot(D) for Ag in powers]
    out = {"A": np.vstack(powers),
           "E": _toeplitz(powers, N=N, rows=n, cols=n, zeros=zeros),
           "B": _toeplitz(AB, N=N, rows=n, cols=m, zeros=zeros),
           "E_D": _toeplitz(AD, N=N, rows=n, cols=nw, zeros=zeros),
           "C": _block_diagonal(C, N + 1, zeros=zeros),
           "H": _block_diagonal(H, N + 1, zeros=zeros)}
    Us, Vs = zeros(N * s + r, n * (N + 1)), zeros(N * s + r, m * (N + 1))
    for k in range(N):
        Us[k * s:(k + 1) * s, k * n:(k + 1) * n] = U
        Vs[k * s:(k + 1) * s, k * m:(k + 1) * m] = V
    Us[N * s:, N * n:] = R
    # F = U B + V, G = U E_D, P = C E_D + H, CB, block by block.
    F, G, P = Vs.copy(), zeros(N * s + r, nw * (N + 1)), out["H"].copy()
    # CB exactly from the plant's cache (the one exact source of Markov parameters)
    CB = plant.stacked_cb(N) if exact else zeros(p * (N + 1), m * (N + 1))
    UAB, UAD = [U.dot(X) for X in AB], [U.dot(X) for X in AD]
    RAB, RAD = [R.dot(X) for X in AB], [R.dot(X) for X in AD]
    CAB, CAD = [C.dot(X) for X in AB], [C.dot(X) for X in AD]
    for k in range(1, N + 1):
        for j in range(k):
            g = k - j - 1
            if not exact:
                CB[k * p:(k + 1) * p, j * m:(j + 1) * m] = CAB[g]
            P[k * p:(k + 1) * p, j * nw:(j + 1) * nw] += CAD[g]
            if k < N:
                F[k * s:(k + 1) * s, j * m:(j + 1) * m] += UAB[g]
                G[k * s:(k + 1) * s, j * nw:(j + 1) * nw] = UAD[g]
            else:
                F[N * s:, j * m:(j + 1) * m] += RAB[g]
                G[N * s:, j * nw:(j + 1) * nw] = RAD[g]
    c = np.concatenate([b - U.dot(powers[k].dot(x0)) for k in range(N)]
                       + [z - R.dot(powers[N].dot(x0))])
    CA = np.concatenate([C.dot(powers[k].dot(x0)) for k in range(N + 1)])
    out.update(U=Us, V=Vs, F=F, G=G, P=P, CB=CB, c=c, CA=CA)
    for M in out.values():
        M.flags.writeable = False
    return out


def _identity(n: int) -> list[list[Fraction]]:
    return [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]


def _toeplitz(blocks: list[np.ndarray], *, N: int, rows: int, cols: int, zeros) -> np.ndarray:
    r"""Block (k, j) = ``blocks[k - j - 1]`` for j < k <= N, else zero (the appendix's
    :math:`\mathbf E` times :math:`I_{N+1} \otimes X`)."""
    out = zeros(rows * (N + 1), cols * (N + 1))
    for k in range(1, N + 1):
        for j in range(k):
            out[k * rows:(k + 1) * rows, j * cols:(j + 1) * cols] = blocks[k - j - 1]
    return out


def _block_diagonal(X: np.ndarray, count: int, *, zeros) -> np.ndarray:
    rows, cols = X.shape
    out = zeros(rows * count, cols * count)
    for k in range(count):
        out[k * rows:(k + 1) * rows, k * cols:(k + 1) * cols] = X
    return out
