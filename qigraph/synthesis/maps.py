r"""The maps between the output-feedback controller :math:`(\mathbf L, \mathbf g)` and the
disturbance-feedback controller :math:`(\mathbf Q, \mathbf v)` (the paper's equations
(map_Q_to_L) and (map_L_to_Q)).

With :math:`\mathbf u = \mathbf L \mathbf y + \mathbf g` and
:math:`\mathbf y = \mathbf C \mathbf A x_0 + \mathbf{CB}\, \mathbf u + \mathbf P \mathbf w`,

.. math::

    \mathbf Q = \mathbf L (I - \mathbf{CB}\,\mathbf L)^{-1}, \qquad
    \mathbf v = \mathbf Q (\mathbf{CB}\, \mathbf g + \mathbf{CA} x_0) + \mathbf g,

    \mathbf L = \mathbf Q (I + \mathbf{CB}\,\mathbf Q)^{-1}, \qquad
    \mathbf g = \mathbf v - \mathbf L (\mathbf{CB}\, \mathbf v + \mathbf{CA} x_0),

and then :math:`\mathbf u = \mathbf Q \mathbf P \mathbf w + \mathbf v`.  Because
:math:`\mathbf{CB}` is strictly block lower triangular and :math:`\mathbf L, \mathbf Q`
are block lower triangular, :math:`I \pm \mathbf{CB}\,\mathbf X` is unit lower
triangular entry by entry: the inverses are substitutions, exact on Fractions (object
arrays) and stable on floats.
"""

from __future__ import annotations

import numpy as np

__all__ = ["q_to_l", "l_to_q", "v_to_g", "g_to_v"]


def _right_solve_unit_lower(X: np.ndarray, T: np.ndarray) -> np.ndarray:
    r""":math:`X T^{-1}` for unit lower triangular :math:`T`."""
    if X.dtype != object:
        from scipy.linalg import solve_triangular

        return solve_triangular(T.T, X.T, lower=False, unit_diagonal=True).T
    out = np.array(X, dtype=object)
    for j in range(T.shape[0] - 1, -1, -1):
        for i in range(j + 1, T.shape[0]):
            if T[i, j] != 0:
                out[:, j] = out[:, j] - out[:, i] * T[i, j]
    return out


def _identity_like(CB: np.ndarray, X: np.ndarray) -> np.ndarray:
    size = CB.shape[0]
    if X.dtype == object or CB.dtype == object:
        out = np.zeros((size, size), dtype=object)
        for i in range(size):
            out[i, i] = 1
        return out
    return np.eye(size)


def q_to_l(Q: np.ndarray, CB: np.ndarray) -> np.ndarray:
    r""":math:`\mathbf L = \mathbf Q (I + \mathbf{CB}\,\mathbf Q)^{-1}`.

    Examples
    --------
    >>> from fractions import Fraction
    >>> CB = np.array([[0, 0], [1, 0]], dtype=object)
    >>> Q = np.array([[Fraction(1, 2), 0], [3, 1]], dtype=object)
    >>> L = q_to_l(Q, CB); L.tolist()
    [[Fraction(1, 2), 0], [Fraction(5, 2), 1]]
    >>> bool((l_to_q(L, CB) == Q).all())
    True
    """
    return _right_solve_unit_lower(Q, _identity_like(CB, Q) + CB.dot(Q))


def l_to_q(L: np.ndarray, CB: np.ndarray) -> np.ndarray:
    r""":math:`\mathbf Q = \mathbf L (I - \mathbf{CB}\,\mathbf L)^{-1}`."""
    return _right_solve_unit_lower(L, _identity_like(CB, L) - CB.dot(L))


def v_to_g(v: np.ndarray, *, L: np.ndarray, CB: np.ndarray, CA: np.ndarray) -> np.ndarray:
    r""":math:`\mathbf g = \mathbf v - \mathbf L (\mathbf{CB}\, \mathbf v + \mathbf{CA} x_0)`
    (``CA`` is the vector :math:`\mathbf{CA} x_0`)."""
    return v - L.dot(CB.dot(v) + CA)


def g_to_v(g: np.ndarray, *, Q: np.ndarray, CB: np.ndarray, CA: np.ndarray) -> np.ndarray:
    r""":math:`\mathbf v = \mathbf Q (\mathbf{CB}\, \mathbf g + \mathbf{CA} x_0) + \mathbf g`."""
    return Q.dot(CB.dot(g) + CA) + g
