r"""Sparsity invariance: a convex restriction of Problem 2 for a structure that is not QI.

Furieri, Zheng, Papachristodoulou and Kamgarpour ("Sparsity invariance for convex design
of distributed controllers", IEEE TCNS 2020) write a controller as :math:`K = Y X^{-1}`
and confine :math:`Y` and :math:`X` to binary patterns :math:`T` and :math:`R` chosen so
that every such quotient is sparse.  In this project's finite-horizon parametrization
the controller is recovered from :math:`\mathbf Q` by the paper's (map_Q_to_L),

.. math::

    \mathbf L = \mathbf Q\, X^{-1}, \qquad X = I + \mathbf{CB}\,\mathbf Q,

so :math:`Y = \mathbf Q` and :math:`X` is the closed-loop factor.  The restriction is

.. math::

    \mathbf Q \in \mathrm{Sparse}(T), \qquad \mathbf{CB}\,\mathbf Q \in \mathrm{Sparse}(R),

two linear conditions, so Problem 2 restricted to them is convex.  **Claim**: if
:math:`R` is reflexive and transitive (:math:`I \le R`, :math:`R R \le R` in boolean
arithmetic) and :math:`T R \le \mathbf S`, every :math:`\mathbf Q` in the restriction
gives :math:`\mathbf L \in \mathrm{Sparse}(\mathbf S)`.

*Proof.*  :math:`M = \mathbf{CB}\,\mathbf Q` is strictly block lower triangular
(:math:`\mathbf{CB}` is, :math:`\mathbf Q` is block lower triangular), hence nilpotent,
:math:`M^{N+1} = 0`, and :math:`X^{-1} = \sum_{d=0}^{N} (-M)^d`.  Each power lies in
:math:`\mathrm{Sparse}(R^d) \subseteq \mathrm{Sparse}(R)` (:math:`\mathrm{Struct}(XY) \le
\mathrm{Struct}(X)\mathrm{Struct}(Y)`, and :math:`R^d \le R` by transitivity, :math:`R^0 =
I \le R` by reflexivity), so :math:`X^{-1} \in \mathrm{Sparse}(R)` and :math:`\mathbf L =
\mathbf Q X^{-1} \in \mathrm{Sparse}(T R) \subseteq \mathrm{Sparse}(\mathbf S)`.  (No
Cayley-Hamilton argument is needed: in finite horizon the series is finite.)  Unlike QI,
this holds for every :math:`\mathbf{CB}`; the price is that the restriction may exclude
good controllers.

**Choice of T and R** (the paper's): :math:`T = \mathbf S` and the largest :math:`R` with
:math:`\mathbf S R \le \mathbf S`,

.. math::

    R_{ij} = 1 \iff \mathbf S_{:,i} \le \mathbf S_{:,j}

(every input that knows output :math:`i` also knows output :math:`j`).  Column
containment is a preorder, so :math:`R` is reflexive and transitive, and
:math:`\mathbf S R \le \mathbf S` by construction.  ``proofs/sparsity_invariance.py``
checks the claim for every :math:`\mathbf Q` of the restriction, symbolically, on every
small case.

**A QI structure loses nothing.**  If :math:`\mathbf S` is QI, :math:`\mathbf S(a, i) = 1`
and :math:`(\boldsymbol\Delta \mathbf S)(i, j) = 1` give :math:`(\mathbf S
\boldsymbol\Delta \mathbf S)(a, j) = 1`, so :math:`\mathbf S(a, j) = 1`: hence
:math:`\boldsymbol\Delta \mathbf S \le R` and every :math:`\mathbf Q \in
\mathrm{Sparse}(\mathbf S)` is in the restriction.  The restriction extends the QI
program to every structure; for a QI one :func:`~qigraph.synthesis.solve` solves the
structure plainly (the same program, without the redundant equalities) and says so.
"""

from __future__ import annotations

import numpy as np

__all__ = ["patterns", "restriction_holds"]


def patterns(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""The patterns :math:`(T, R)` of the restriction for the stacked structure ``S``:
    :math:`T = \mathbf S`, :math:`R_{ij} = [\mathbf S_{:,i} \le \mathbf S_{:,j}]`.

    Examples
    --------
    >>> S = np.array([[1, 0], [1, 1]], dtype=bool)   # input 1 knows both outputs
    >>> T, R = patterns(S)
    >>> R.astype(int).tolist()        # column 0 of S = {0, 1} is not inside column 1 = {1}
    [[1, 0], [1, 1]]
    >>> restriction_holds(T, R, S)
    True
    """
    S = np.asarray(S, dtype=bool)
    # R[i, j] = no row a with S[a, i] and not S[a, j]
    outside = S.T.astype(np.int32) @ (~S).astype(np.int32)
    return S.copy(), outside == 0


def restriction_holds(T: np.ndarray, R: np.ndarray, S: np.ndarray) -> bool:
    r"""Whether :math:`(T, R)` meet the claim's conditions: :math:`I \le R`,
    :math:`RR \le R` and :math:`TR \le \mathbf S` (boolean arithmetic)."""
    T, R, S = (np.asarray(X, dtype=bool) for X in (T, R, S))
    product = lambda X, Y: (X.astype(np.int32) @ Y.astype(np.int32)) > 0  # noqa: E731
    return bool(np.diag(R).all() and not (product(R, R) & ~R).any()
                and not (product(T, R) & ~S).any())
