r"""Problem 2 as a few sparse matrices over one variable vector: the formulation that
:func:`~qigraph.synthesis.build` hands to cvxpy.

Nothing here forms a product of stacked matrices.  Every closed-loop quantity is a
variable tied to its neighbours by the plant's own equations, so that each row of every
matrix has a number of terms bounded by the plant's sparsity, not by :math:`N`:

* **Q by its free entries** :math:`q` (those of :math:`\mathbf S`, or of the pattern
  :math:`T` of a restriction), the only decision variables besides :math:`\mathbf v`.
* **The input response** :math:`\Phi_u = \mathbf Q \mathbf P` by an adjoint recursion
  along each row :math:`r = (k, a)` of :math:`\mathbf Q`:

  .. math::

      \lambda_{r,k-1} = C^\top Q_{r,k}^\top, \quad
      \lambda_{r,l} = A^\top \lambda_{r,l+1} + C^\top Q_{r,l+1}^\top, \qquad
      \Phi_u[r, (l, \cdot)] = \lambda_{r,l}^\top D + Q_{r,l} H,

  so that :math:`\lambda_{r,l} = \sum_{j=l+1}^{k} (A^\top)^{j-l-1} C^\top Q_{r,j}^\top`,
  which is right because :math:`\mathbf P_{(j,\cdot),(l,\cdot)} = C A^{j-l-1} D` for
  :math:`j > l` and :math:`H` for :math:`j = l`.  Forming :math:`\mathbf Q \mathbf P`
  directly would give each free entry a column as long as a row of :math:`\mathbf P`,
  and the interior-point factorization a dense block per row of :math:`\mathbf Q`.
* **The state response** by the forward dynamics along each disturbance column
  :math:`(l, e)`: :math:`\Phi_x[l+1] = D_{:,e} + B \Phi_u[l]`,
  :math:`\Phi_x[k+1] = A \Phi_x[k] + B \Phi_u[k]`; the disturbance-free trajectory by
  :math:`\bar x_{k+1} = A \bar x_k + B v_k`, :math:`\bar x_0 = x_0`.
* **Robust counterparts** over the coefficients :math:`U_i \Phi_x[k] + V_i \Phi_u[k]`
  (row :math:`i` of :math:`F\mathbf Q\mathbf P + G`, column by column), once per
  distinct direction of a constraint row: :math:`x_k[i] \le \beta` and :math:`-x_k[i]
  \le \beta` share their absolute values (a box and a ball are symmetric; for a
  polytope only positive multiples share).
* **Only what can be nonzero**: a response entry is a variable only when some
  :math:`\mathbf Q \in \mathrm{Sparse}(\mathbf S)` can make it nonzero, by the same
  recursions on the exact zero patterns of the plant (a structural zero is an exact
  zero); an entry of :math:`q` that no disturbance reaches is zero.

With a covariance :math:`\Sigma` the objective is the expected cost, which adds

.. math::

    \sum_{k=1}^{N} \sum_{l<k} \operatorname{tr}(\Phi_x[k,l]^\top W_k \Phi_x[k,l]\,
    \Sigma) + \sum_{k=0}^{N-1} \sum_{l \le k} \operatorname{tr}(\Phi_u[k,l]^\top Q_u
    \Phi_u[k,l]\, \Sigma)

(:math:`W_k = Q_x` for :math:`k < N`, :math:`W_N = Q_N`; :math:`\Phi[k,l]` the block
from :math:`w_l` to :math:`x_k` or :math:`u_k`): block by block the quadratic form
:math:`\mathrm{vec}^\top (W \otimes \Sigma)\, \mathrm{vec}` of responses that are affine
in :math:`q`.

For a time-varying plant every recursion takes the matrices of its step:
:math:`\lambda_{r,l} = A_{l+1}^\top \lambda_{r,l+1} + C_{l+1}^\top Q_{r,l+1}^\top`,
:math:`\Phi_u[r, (l, \cdot)] = \lambda_{r,l}^\top D_l + Q_{r,l} H_l`,
:math:`\Phi_x[k+1] = A_k \Phi_x[k] + B_k \Phi_u[k]` (with :math:`D_l` in column
:math:`l`), :math:`\bar x_{k+1} = A_k \bar x_k + B_k v_k`; the equalities of the implicit
entries of :math:`\mathbf Q` at time :math:`j` (and their recovery) use :math:`C_j` and
:math:`A_j`, so they are grouped by :math:`j` as well when :math:`C` varies (its null
space), while a varying :math:`A_j` only gives each member its own coefficients.  A time-invariant plant is the same code with
one matrix seen :math:`N` times (a broadcast view, no copy).

This module imports numpy and scipy, not cvxpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Formulation", "formulate", "directions"]


@dataclass(frozen=True, eq=False)
class Formulation:
    r"""Problem 2 over one vector :math:`z`:

    .. math::

        \min_z\ z^\top P z + \text{constant} \quad \text{s.t.} \quad
        A_{eq} z = b_{eq}, \quad A_{in} z \le b_{in}, \quad
        z_{t_c} \ge \|X_c z\|_2 \ \text{(a ball's cones)},

    whose first :attr:`robust_rows` inequality rows are the stacked robust constraints
    :math:`F \mathbf v + \max_{\mathbf w}(F \mathbf Q \mathbf P + G) \mathbf w \le c`
    (those of :attr:`robust_index`), row for row.

    Attributes
    ----------
    size : int
        Length of :math:`z`.
    segments : dict of str to slice
        Where each block of :math:`z` lies: ``q``, ``v``, ``xbar`` (:math:`\bar x_1,
        \dots, \bar x_N`), ``lam``, ``phiu``, ``phix``, ``support`` and, for the
        least-violation program, ``excess``.
    entries : tuple of numpy.ndarray
        Rows and columns in the stacked :math:`\mathbf Q` of the entries of ``q``.  The
        other free entries of :math:`\mathbf Q` that act through :math:`C` only are
        carried by :math:`\lambda` (see :meth:`Q`); the rest are zero.
    P : scipy.sparse.csr_matrix
        Symmetric positive semidefinite, ``(size, size)``.
    constant : float
        The cost's constant, :math:`x_0^\top Q_x x_0`.
    A_eq, A_in : scipy.sparse.csr_matrix
    b_eq, b_in : numpy.ndarray
    robust_rows : int
        The robust rows in the program: :math:`Ns + r`, or fewer with ``rows``.
    robust_index : numpy.ndarray
        Which stacked rows they are, in order.
    cones : tuple or None
        For a ball, ``(heads, X)``: the indices in :math:`z` of the cones' heads, and a
        sparse matrix whose rows, :math:`n_w` at a time, are the cones' bodies.
    counts : dict of str to int
        Sizes for the report.
    """

    size: int
    segments: dict
    entries: tuple
    P: object
    constant: float
    A_eq: object
    b_eq: np.ndarray
    A_in: object
    b_in: np.ndarray
    robust_rows: int
    cones: tuple | None = None
    counts: dict = field(default_factory=dict)
    recovery: object = None
    robust_index: np.ndarray | None = None

    def Q(self, z: np.ndarray) -> np.ndarray:
        r"""The stacked :math:`\mathbf Q` of a solution :math:`z`: the entries in ``q``
        as they are, the others that act through :math:`C` by least squares from
        :math:`C_I^\top q_I = \lambda_{r,l} - A^\top \lambda_{r,l+1} - C_E^\top q_E`
        (exact when :math:`z` satisfies the equalities), zero elsewhere."""
        return self.recovery.Q(z)


def _floats(M) -> np.ndarray:
    return np.asarray(M, dtype=object).astype(float)


def _pattern(M) -> np.ndarray:
    """The exact zero pattern of a rational matrix (no float decides a zero)."""
    return np.asarray(np.asarray(M, dtype=object) != 0, dtype=bool)


def _bool_product(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Boolean matrix product over the last axis of ``X`` and the first of ``Y``."""
    return np.matmul(X.astype(np.int32), Y.astype(np.int32)) > 0


class _Block:
    """Rows of one sparse matrix, as COO triplets with local row numbers, and their
    right-hand side."""

    def __init__(self, rows: int, rhs: np.ndarray | None = None):
        self.count = rows
        self.rhs = np.zeros(rows) if rhs is None else rhs
        self._r, self._c, self._v = [], [], []

    def add(self, rows, cols, vals) -> None:
        rows = np.asarray(rows, dtype=np.int64).ravel()
        cols = np.asarray(cols, dtype=np.int64).ravel()
        self._r.append(rows)
        self._c.append(cols)
        self._v.append(np.broadcast_to(np.asarray(vals, dtype=float), rows.shape).ravel())

    def add_matrix(self, rows: np.ndarray, M, *, scale: float = 1.0,
                   col_offset: int = 0) -> None:
        """Row ``rows[i]`` gets ``scale`` (or ``scale[i]``) times row ``i`` of the sparse
        ``M``."""
        coo = M.tocoo()
        scale = np.asarray(scale, dtype=float)
        self.add(np.asarray(rows)[coo.row], coo.col + col_offset,
                 (scale[coo.row] if scale.ndim else scale) * coo.data)

    def take(self, rows: np.ndarray) -> _Block:
        """Rows ``rows`` only, renumbered in that order."""
        out = _Block(rows.size, self.rhs[rows])
        where = np.full(self.count, -1, dtype=np.int64)
        where[rows] = np.arange(rows.size)
        for r, c, v in zip(self._r, self._c, self._v, strict=True):
            keep = where[r] >= 0
            out.add(where[r][keep], c[keep], v[keep])
        return out

    def without_empty_rows(self) -> _Block:
        """The same rows less those that hold no term (``0 = 0``)."""
        if not self._r:
            return _Block(0)
        rows = np.concatenate(self._r)
        live = np.unique(rows[np.concatenate(self._v) != 0])
        out = _Block(live.size, self.rhs[live])
        where = np.full(self.count, -1, dtype=np.int64)
        where[live] = np.arange(live.size)
        for r, c, v in zip(self._r, self._c, self._v, strict=True):
            keep = where[r] >= 0
            out.add(where[r][keep], c[keep], v[keep])
        return out

    def matrix(self, cols: int):
        import scipy.sparse as sp

        if not self._r:
            return sp.csr_matrix((self.count, cols))
        cat = np.concatenate
        return sp.csr_matrix((cat(self._v), (cat(self._r), cat(self._c))),
                             shape=(self.count, cols))


def _link(block: _Block, target: np.ndarray, source: np.ndarray, value, *,
          row_offset: int) -> None:
    """Add ``value`` (a number, or an array broadcast to ``target``'s shape: one per
    time) at (row of ``target``, ``source``) wherever both are present and it is not
    zero."""
    value = np.broadcast_to(np.asarray(value, dtype=float), target.shape)
    keep = (target >= 0) & (source >= 0) & (value != 0)
    block.add(target[keep] - row_offset, source[keep], value[keep])


def _stack(matrices: list[np.ndarray], convert, *, varying: bool) -> np.ndarray:
    """``(N, rows, cols)``: ``convert`` of the matrix of each time, or for a
    time-invariant plant (every matrix the same) of the first only, as a read-only
    broadcast view."""
    if varying:
        return np.stack([convert(M) for M in matrices])
    one = convert(matrices[0])
    return np.broadcast_to(one, (len(matrices),) + one.shape)


def _per_time_product(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    r"""``out[k, a, l] = X[k, a, l] @ Y[l]`` in boolean arithmetic, for ``X`` of shape
    ``(N, m, N, c)`` and ``Y`` of shape ``(N, c, d)`` (the time :math:`l` of the
    plant's matrix is the column block's)."""
    N, m, L, c = X.shape
    Z = np.matmul(X.transpose(2, 0, 1, 3).reshape(L, N * m, c).astype(np.int32),
                  Y.astype(np.int32)) > 0
    return Z.reshape(L, N, m, Y.shape[2]).transpose(1, 2, 0, 3)


def directions(M: np.ndarray, *, symmetric: bool) -> list[tuple[np.ndarray, list]]:
    r"""Group the rows of the exact matrix ``M`` by direction: rows that are positive
    multiples of each other (or any nonzero multiples, when ``symmetric``) share one.

    Returns a list of ``(direction, members)`` with ``members`` a list of ``(row,
    scale)``: row ``row`` of ``M`` is ``scale`` times ``direction`` (floats), exactly as
    rationals.

    Examples
    --------
    >>> M = np.array([[1, 0], [-2, 0], [0, 3]], dtype=object)
    >>> [(d.tolist(), members) for d, members in directions(M, symmetric=True)]
    [([1.0, 0.0], [(0, 1.0), (1, -2.0)]), ([0.0, 1.0], [(2, 3.0)])]
    >>> len(directions(M, symmetric=False))
    3
    """
    from fractions import Fraction

    groups: dict[tuple, list] = {}
    order: list[tuple] = []
    for i, row in enumerate(np.asarray(M, dtype=object)):
        row = [Fraction(x) for x in row]
        lead = next((x for x in row if x != 0), Fraction(0))
        scale = (lead if symmetric else abs(lead)) if lead != 0 else Fraction(1)
        key = tuple(x / scale for x in row)
        if key not in groups:
            groups[key] = []
            order.append(key)
        groups[key].append((i, float(scale)))
    return [(np.array([float(x) for x in key]), groups[key]) for key in order]


def formulate(plant, control, S: np.ndarray, *, horizon: int, covariance=None,
              restriction: tuple | None = None, elastic: bool = False,
              explicit: bool = False, rows: np.ndarray | None = None) -> Formulation:
    r"""The sparse matrices of Problem 2 (see the module's text).

    Parameters
    ----------
    plant : qigraph.Plant
    control : qigraph.Control
    S : numpy.ndarray of bool, ``(m(N+1), p(N+1))``
        Where :math:`\mathbf Q` may be nonzero.
    horizon : int
    covariance : numpy.ndarray, ``(nw, nw)``, optional
        :math:`\Sigma`: the objective becomes the expected cost.
    restriction : (numpy.ndarray, numpy.ndarray), optional
        ``(R, CB)``: also require :math:`\mathbf{CB}\,\mathbf Q \in \mathrm{Sparse}(R)`,
        with ``R`` boolean ``(p(N+1), p(N+1))`` and ``CB`` the exact stacked
        :math:`\mathbf{CB}` (the sparsity-invariance restriction,
        :mod:`~qigraph.synthesis.invariance`).
    elastic : bool
        One more variable :math:`t_i \ge 0` per robust row, which reads :math:`\dots
        \le c_i + t_i` (segment ``excess``): the least-violation program.
    explicit : bool
        Make every free entry of :math:`\mathbf Q` a variable (as a restriction does),
        instead of leaving those that act through :math:`C` alone to
        :math:`\lambda` (the same program, larger; for tests).
    rows : numpy.ndarray of bool, ``(Ns + r,)``, optional
        Only these robust rows (row generation, :func:`~qigraph.synthesis.solve`); by
        default all.

    Returns
    -------
    Formulation
    """
    import scipy.sparse as sp

    from .stacked import sequence

    N, n, m, p, nw = horizon, plant.n, plant.m, plant.p, plant.nw
    varying = plant.time_varying
    # every matrix at each time k < N, (N, rows, cols): the same one N times (a view,
    # no copy) for a time-invariant plant; patterns exact per time
    exact = {k: sequence(plant, k, N, exact=True) for k in "ABCDH"}
    A, B, C, D, H = (_stack(exact[k], _floats, varying=varying) for k in "ABCDH")
    dist = control.disturbance
    live = _live_disturbances(dist, nw)
    Ap, Bp, Cp = (_stack(exact[k], _pattern, varying=varying) for k in "ABC")
    Dp, Hp = (_stack(exact[k], lambda M: _pattern(M) & live, varying=varying)  # w[e] = 0
              for k in "DH")

    # ---- patterns: which entries some Q in Sparse(S) can make nonzero ----
    Sb = np.asarray(S, dtype=bool)[:N * m, :N * p].reshape(N, m, N, p)  # k < N, j < N
    below = np.arange(N)[None, :] < np.arange(N)[:, None]  # [k, l]: l < k
    upto = np.arange(N)[None, :] <= np.arange(N)[:, None]  # [k, l]: l <= k
    lamP = np.zeros((N, m, N, n), dtype=bool)
    for l in range(N - 2, -1, -1):  # noqa: E741 - the paper's time index
        step = (_bool_product(lamP[:, :, l + 1], Ap[l + 1])
                | _bool_product(Sb[:, :, l + 1], Cp[l + 1]))
        lamP[:, :, l] = step & below[:, l, None, None]
    uP = (_per_time_product(lamP, Dp) | _per_time_product(Sb, Hp)) & upto[:, None, :, None]
    xP = np.zeros((N + 1, n, N, nw), dtype=bool)
    for k in range(N):  # x_{k+1} from x_k (A), u_k (B) and, in column l = k, w_k (D)
        step = _bool_product(Ap[k], xP[k].reshape(n, N * nw))
        step |= _bool_product(Bp[k], uP[k].reshape(m, N * nw))
        step = step.reshape(n, N, nw)
        step[:, k, :] |= Dp[k]
        xP[k + 1] = step

    # ---- the free entries of Q (those that some disturbance reaches) ----
    rows_q, cols_q = np.nonzero(np.asarray(S, dtype=bool))
    inside = (rows_q < N * m) & (cols_q < N * p)
    rows_q, cols_q = rows_q[inside], cols_q[inside]
    kq, aq = np.divmod(rows_q, m)
    jq, bq = np.divmod(cols_q, p)
    through_c = Cp.any(axis=2)[jq, bq] & (jq >= 1)
    through_h = Hp.any(axis=2)[jq, bq]
    used = through_c | through_h
    if restriction is not None or explicit:
        used[:] = True  # the restriction's equalities speak of every free entry
    # an entry that acts only through C (not H) need not be a variable: lambda carries it
    implicit = through_c & ~through_h if (restriction is None and not explicit) else \
        np.zeros(rows_q.size, dtype=bool)
    impl = np.zeros((N, m, N, p), dtype=bool)
    impl[kq[implicit], aq[implicit], jq[implicit], bq[implicit]] = True
    keep = used & ~implicit
    entries = (rows_q[keep], cols_q[keep])
    kq, aq, jq, bq = (x[keep] for x in (kq, aq, jq, bq))

    # ---- the layout of z ----
    segments: dict[str, slice] = {}
    end = 0

    def segment(name: str, size: int) -> slice:
        nonlocal end
        segments[name] = slice(end, end + size)
        end += size
        return segments[name]

    qs = segment("q", kq.size)
    q_pos = np.full((N, m, N, p), -1, dtype=np.int64)
    q_pos[kq, aq, jq, bq] = qs.start + np.arange(kq.size)
    vs = segment("v", m * N)
    xs = segment("xbar", n * N)
    ls = segment("lam", int(lamP.sum()))
    lam_col = _columns(lamP, ls.start)
    # Phi_u = lambda^T D + Q H over z; an entry with several terms is a variable of its own
    u_index = _columns(uP, 0)
    nu = int(uP.sum())
    expr = _Block(nu)
    for i, e in zip(*np.nonzero(Dp.any(axis=0)), strict=True):  # D_l in column l
        _link(expr, u_index[..., e], lam_col[..., i], D[:, i, e][None, None, :],
              row_offset=0)
    for b, e in zip(*np.nonzero(Hp.any(axis=0)), strict=True):  # H_j, j = l
        sel = np.flatnonzero(bq == b)
        _link(expr, u_index[kq[sel], aq[sel], jq[sel], e], qs.start + sel, H[jq[sel], b, e],
              row_offset=0)
    expr = expr.matrix(end).tocsr()
    terms = np.diff(expr.indptr)
    own = np.flatnonzero(terms > 1)
    us = segment("phiu", own.size)
    px = segment("phix", int(xP.sum()))
    x_col = _columns(xP, px.start)
    fixed = end  # the responses end here; the supports follow
    Mu = _Block(nu)
    one = np.flatnonzero(terms == 1)
    Mu.add_matrix(one, expr[one])
    Mu.add(own, us.start + np.arange(own.size), 1.0)
    Mu = Mu.matrix(fixed).tocsr()

    equalities: list[_Block] = []
    # (Phi_u variables) phi - (lambda^T D + Q H) = 0
    blk = _Block(own.size)
    blk.add(np.arange(own.size), us.start + np.arange(own.size), 1.0)
    blk.add_matrix(np.arange(own.size), expr[own], scale=-1.0)
    equalities.append(blk)
    # (lambda) lambda_{r,l} - A^T lambda_{r,l+1} - C_E^T q_E lies in the range of C_I^T,
    # the columns of the implicit entries: nu^T (...) = 0 for nu in the null space of C_I
    # (a time-varying C: grouped by j too, for the null space of C_j; a time-varying A
    # gives each member its own A_j)
    groups = _implicit_groups(impl, N=N, m=m, by_time=plant.listed("C"))
    a_varies = plant.listed("A")
    recovery = []
    for key, (ks_, as_, js_) in groups.items():
        hidden = np.frombuffer(key, dtype=bool)[:p]  # the implicit outputs b of (k, a, j)
        t = int(js_[0])  # the group's j: its C_j is every member's
        Cj = C[t]
        if hidden.any():
            recovery.append((ks_, as_, js_, np.flatnonzero(hidden), np.linalg.pinv(Cj[hidden].T),
                             A if a_varies else A[0], Cj))
            Nf = _floats(_null_space(exact["C"][t][hidden])).reshape(-1, n)
        else:
            Nf = np.eye(n)
        if Nf.shape[0] == 0:  # C_I^T spans R^n: nothing to require
            continue
        NCt = Nf @ Cj.T
        rows_each = Nf.shape[0]
        blk = _Block(ks_.size * rows_each)
        base = np.arange(ks_.size) * rows_each
        for v_, i in zip(*np.nonzero(Nf), strict=True):  # lambda_{r,l}, l = j - 1
            _pair_add(blk, base + v_, lam_col[ks_, as_, js_ - 1, i], Nf[v_, i])
        if a_varies:  # (Nf A_j^T)[v, i] for each member's j
            NAt = np.einsum("vc,tic->tvi", Nf, A)  # (N, rows_each, n)
            for v_, i in zip(*np.nonzero(NAt[np.unique(js_)].any(axis=0)), strict=True):
                _pair_add(blk, base + v_, lam_col[ks_, as_, js_, i], -NAt[js_, v_, i])
        else:
            NAt = Nf @ A[0].T
            for v_, i in zip(*np.nonzero(NAt), strict=True):  # lambda_{r,l+1} (j <= k < N)
                _pair_add(blk, base + v_, lam_col[ks_, as_, js_, i], -NAt[v_, i])
        for v_, b in zip(*np.nonzero(NCt), strict=True):  # the explicit entries
            _pair_add(blk, base + v_, q_pos[ks_, as_, js_, b], -NCt[v_, b])
        equalities.append(blk.without_empty_rows())
    # (Phi_x) x[k] - A x[k-1] - B Phi_u[k-1] = D[:, e] in column l = k - 1
    blk = _Block(px.stop - px.start)
    blk.add(np.arange(blk.count), px.start + np.arange(blk.count), 1.0)
    for i, ip in zip(*np.nonzero(Ap.any(axis=0)), strict=True):  # A_k: x_{k+1} from x_k
        _link(blk, x_col[1:, i], x_col[:-1, ip], -A[:, i, ip][:, None, None],
              row_offset=px.start)
    for i, a in zip(*np.nonzero(Bp.any(axis=0)), strict=True):
        target, source = x_col[1:, i], u_index[:, a]
        scale = np.broadcast_to(-B[:, i, a][:, None, None], target.shape)
        keep = (target >= 0) & (source >= 0) & (scale != 0)
        blk.add_matrix(target[keep] - px.start, Mu[source[keep]], scale=scale[keep])
    for k in range(N):
        cols = x_col[k + 1, :, k, :]
        keep = cols >= 0
        blk.rhs[cols[keep] - px.start] = D[k][keep]
    equalities.append(blk)
    # (xbar) xbar_{k+1} - A xbar_k - B v_k = 0, with A x0 on the right for k = 0
    x0 = _floats(control.x0)
    blk = _Block(n * N)
    blk.add(np.arange(n * N), xs.start + np.arange(n * N), 1.0)
    ks = np.arange(1, N)
    for i, ip in zip(*np.nonzero(Ap.any(axis=0)), strict=True):
        at = ks[Ap[ks, i, ip]]
        blk.add(at * n + i, xs.start + (at - 1) * n + ip, -A[at, i, ip])
    ks = np.arange(N)
    for i, a in zip(*np.nonzero(Bp.any(axis=0)), strict=True):
        at = ks[Bp[ks, i, a]]
        blk.add(at * n + i, vs.start + at * m + a, -B[at, i, a])
    blk.rhs[:n] = A[0] @ x0
    equalities.append(blk)

    # ---- coefficients of the robust rows, once per direction and time ----
    symmetric = dist.kind in ("box", "ball")
    s, r = control.s, control.r
    path = directions(np.hstack([np.asarray(control.U, dtype=object).reshape(s, n),
                                 np.asarray(control.V, dtype=object).reshape(s, m)]),
                      symmetric=symmetric)
    final = directions(np.asarray(control.R, dtype=object).reshape(r, n), symmetric=symmetric)
    parts, tables, count = [], [], 0
    whole = dist.kind != "box"  # a ball or a polytope needs each block a_{i,l} whole
    wanted = np.ones(s * N + r, dtype=bool) if rows is None else np.asarray(rows, dtype=bool)
    for kind, groups in (("path", path), ("terminal", final)):
        for direction, everyone in groups:
            for k in (range(N) if kind == "path" else (N,)):
                members = [(rho, sigma) for rho, sigma in everyone
                           if wanted[k * s + rho if kind == "path" else N * s + rho]]
                if not members:
                    continue
                block_rows, labels = _coefficients(
                    direction, k=k, N=N, n=n, nw=nw, x_col=x_col, u_index=u_index, Mu=Mu,
                    inputs=kind == "path", whole=whole, cols=fixed)
                tables.append((kind, members, k, count, labels))
                parts.append(block_rows)
                count += labels.size
    Coef = sp.vstack(parts, format="csr") if parts else sp.csr_matrix((0, fixed))

    # ---- supports: a variable per coefficient (box), per block (ball), h_w-weighted
    # multipliers per block (polytope) ----
    qh = dist.Hw.shape[0] if dist.kind == "polytope" else 1
    nblocks = count // nw if (whole and nw) else count
    sup = segment("support", nblocks * qh)
    # rows that share a direction (x_k[i] <= 2 and -x_k[i] <= 2) share one total
    # tau = sum of supports: each support then meets one row, not two (less fill)
    shared = [i for i, (_, members, _, _, labels) in enumerate(tables)
              if len(members) > 1 and labels.size]
    tot = segment("totals", len(shared))
    total_of = dict(zip(shared, tot.start + np.arange(len(shared)), strict=True))
    rows_total = s * N + r
    exc = segment("excess", rows_total) if elastic else None
    size = end

    U, V = _floats(control.U).reshape(s, n), _floats(control.V).reshape(s, m)
    b, R, zt = _floats(control.b), _floats(control.R).reshape(r, n), _floats(control.z)
    beta = _floats(dist.bounds(nw)) if dist.kind == "box" and nw else np.zeros(nw)
    robust = _Block(rows_total)
    totals = _Block(len(shared))
    for index, (kind, members, k, first, labels) in enumerate(tables):
        if dist.kind == "box":
            heads = sup.start + first + np.arange(labels.size)
            weights = beta[labels % nw] if nw else np.zeros(0)
        else:
            blocks = first // nw + np.arange(labels.size // nw) if nw else np.zeros(0, int)
            if dist.kind == "ball":
                heads, weights = sup.start + blocks, np.full(blocks.size, float(dist.bound[0]))
            else:
                heads = (sup.start + blocks[:, None] * qh + np.arange(qh)).ravel()
                weights = np.tile(_floats(dist.hw), blocks.size)
        if index in total_of:  # tau - sum_c w_c support_c = 0
            row = total_of[index] - tot.start
            totals.add(np.full(heads.size + 1, row), np.append(heads, total_of[index]),
                       np.append(-weights, 1.0))
            heads, weights = np.array([total_of[index]]), np.ones(1)
        for rho, sigma in members:
            row = k * s + rho if kind == "path" else N * s + rho
            robust.add(np.full(heads.size, row), heads, abs(sigma) * weights)
            if kind == "path":
                robust.rhs[row] = b[rho] - (U[rho] @ x0 if k == 0 else 0.0)
                if k:
                    nz = np.flatnonzero(U[rho])
                    robust.add(np.full(nz.size, row), xs.start + (k - 1) * n + nz, U[rho, nz])
                nz = np.flatnonzero(V[rho])
                robust.add(np.full(nz.size, row), vs.start + k * m + nz, V[rho, nz])
            else:
                robust.rhs[row] = zt[rho]
                nz = np.flatnonzero(R[rho])
                robust.add(np.full(nz.size, row), xs.start + (N - 1) * n + nz, R[rho, nz])
    equalities.append(totals)
    if elastic:
        robust.add(np.arange(rows_total), exc.start + np.arange(rows_total), -1.0)
        blk = _Block(rows_total)
        blk.add(np.arange(rows_total), exc.start + np.arange(rows_total), -1.0)
    robust_index = np.flatnonzero(wanted)
    robust = robust.take(robust_index)  # the rows left out hold no term, but their b
    inequalities = [robust] + ([blk] if elastic else [])
    cones = None
    if dist.kind == "box" and count:  # coef - t <= 0 and -coef - t <= 0
        for sign in (1.0, -1.0):
            blk = _Block(count)
            blk.add_matrix(np.arange(count), Coef, scale=sign)
            blk.add(np.arange(count), sup.start + np.arange(count), -1.0)
            inequalities.append(blk)
    elif dist.kind == "ball" and count:
        X = sp.hstack([Coef, sp.csr_matrix((count, size - fixed))], format="csr")
        cones = (sup.start + np.arange(nblocks), X)
    elif dist.kind == "polytope" and count:  # H_w^T mu - a = 0 per block, mu >= 0
        Hw = _floats(dist.Hw)
        blk = _Block(count)
        blk.add_matrix(np.arange(count), Coef, scale=-1.0)
        bl = np.arange(nblocks)
        for h, e in zip(*np.nonzero(Hw), strict=True):
            blk.add(bl * nw + e, sup.start + bl * qh + h, Hw[h, e])
        equalities.append(blk)
        blk = _Block(nblocks * qh)
        blk.add(np.arange(blk.count), sup.start + np.arange(blk.count), -1.0)
        inequalities.append(blk)

    # ---- the sparsity-invariance restriction: CB Q is zero outside R ----
    if restriction is not None and entries[0].size:
        Rpat, CB = restriction
        equalities.append(_outside_pattern(Rpat, CB, *entries, q_start=qs.start))

    A_eq = sp.vstack([e.matrix(size) for e in equalities], format="csr")
    b_eq = np.concatenate([e.rhs for e in equalities])
    A_in = sp.vstack([e.matrix(size) for e in inequalities], format="csr")
    b_in = np.concatenate([e.rhs for e in inequalities])
    P, constant = _cost(control, covariance, N=N, n=n, m=m, nw=nw, size=size, segments=segments,
                        xP=xP, uP=uP, Mu=Mu, x0=x0)
    counts = {"free entries": int(rows_q.size), "variables of Q": int(kq.size),
              "robust rows": int(robust_index.size), "all robust rows": int(rows_total),
              "responses": (ls.stop - ls.start) + (us.stop - us.start) + (px.stop - px.start),
              "supports": sup.stop - sup.start, "equalities": A_eq.shape[0],
              "inequalities": A_in.shape[0]}
    rec = _Recovery(shape=(m * (N + 1), p * (N + 1)), entries=entries, q=qs, lam=ls,
                    lamP=lamP, q_pos=q_pos, groups=tuple(recovery), m=m, p=p)
    return Formulation(size=size, segments=segments, entries=entries, P=P,
                       constant=constant, A_eq=A_eq, b_eq=b_eq, A_in=A_in, b_in=b_in,
                       robust_rows=robust_index.size, cones=cones, counts=counts, recovery=rec,
                       robust_index=robust_index)


def _live_disturbances(dist, nw: int) -> np.ndarray:
    """Which components of :math:`w_k` can be nonzero (a box bound of zero, or a ball of
    radius zero, fixes them at zero)."""
    if dist.kind == "box":
        return np.asarray(dist.bounds(nw) != 0, dtype=bool) if nw else np.zeros(0, bool)
    if dist.kind == "ball":
        return np.full(nw, dist.bound[0] != 0)
    return np.ones(nw, dtype=bool)


def _columns(pattern: np.ndarray, start: int) -> np.ndarray:
    """Consecutive indices from ``start`` at the true entries of ``pattern`` (row-major),
    -1 elsewhere."""
    out = np.full(pattern.shape, -1, dtype=np.int64)
    out[pattern] = start + np.arange(int(pattern.sum()))
    return out


def _coefficients(direction: np.ndarray, *, k: int, N: int, n: int, nw: int,
                  x_col: np.ndarray, u_index: np.ndarray, Mu, inputs: bool, whole: bool,
                  cols: int):
    r"""The coefficients of :math:`w_l[e]` in ``direction`` :math:`\cdot (x_k, u_k)`, as
    rows over :math:`z`, for the :math:`(l, e)` that can be nonzero (every :math:`e` of
    such an :math:`l` when ``whole``); and their labels :math:`l n_w + e`."""
    blk = _Block(N * nw)
    for i in np.flatnonzero(direction[:n]):
        c = x_col[k, i]
        keep = c >= 0
        blk.add(np.flatnonzero(keep.ravel()), c[keep], direction[i])
    if inputs:
        for a in np.flatnonzero(direction[n:]):
            ui = u_index[k, a]
            keep = ui >= 0
            blk.add_matrix(np.flatnonzero(keep.ravel()), Mu[ui[keep]], scale=direction[n + a])
    M = blk.matrix(cols).tocsr()
    present = np.diff(M.indptr) > 0
    if whole and nw:
        present = np.repeat(present.reshape(N, nw).any(axis=1), nw)
    labels = np.flatnonzero(present)
    return M[labels], labels


def _outside_pattern(R: np.ndarray, CB: np.ndarray, rows_q: np.ndarray, cols_q: np.ndarray,
                     *, q_start: int) -> _Block:
    r""":math:`(\mathbf{CB}\,\mathbf Q)_{i,j} = \sum_t \mathbf{CB}_{i, r_t} q_t [c_t = j]
    = 0` for every :math:`(i, j)` outside ``R`` that some term reaches (exact zeros of
    ``CB`` decide which)."""
    import scipy.sparse as sp

    nz = np.nonzero(np.asarray(CB, dtype=object) != 0)
    CBs = sp.csc_matrix((_floats(np.asarray(CB, dtype=object)[nz]), nz), shape=CB.shape)
    part = CBs[:, rows_q].tocoo()  # (i, t) -> CB[i, r_t]
    i, t, value = part.row, part.col, part.data
    j = cols_q[t]
    keep = ~np.asarray(R, dtype=bool)[i, j]
    i, j, t, value = i[keep], j[keep], t[keep], value[keep]
    key = i.astype(np.int64) * CB.shape[0] + j
    rows, local = np.unique(key, return_inverse=True)
    blk = _Block(rows.size)
    blk.add(local, q_start + t, value)
    return blk


def _cost(control, covariance, *, N: int, n: int, m: int, nw: int, size: int, segments: dict,
          xP: np.ndarray, uP: np.ndarray, Mu, x0: np.ndarray):
    r"""The objective :math:`z^\top P z + x_0^\top Q_x x_0`: the disturbance-free cost
    on :math:`(\bar x, \mathbf v)` and, with a covariance, the trace terms."""
    import scipy.sparse as sp

    Qx, Qu, QN = (_floats(M) for M in (control.state_cost, control.input_cost,
                                        control.terminal_cost))
    xs, vs = segments["xbar"], segments["v"]
    blocks = [sp.csr_matrix((xs.start, xs.start))]
    P = sp.block_diag([sp.csr_matrix((vs.start, vs.start)),  # q
                       sp.kron(sp.eye(N), Qu),  # v
                       sp.block_diag([sp.kron(sp.eye(N - 1), Qx), sp.csr_matrix(QN)]),  # xbar
                       sp.csr_matrix((size - xs.stop, size - xs.stop))], format="csr")
    del blocks
    if covariance is not None and nw:
        Sigma = _floats(covariance)
        px = segments["phix"]
        weights = [sp.csr_matrix((n * N * nw, n * N * nw))] + [
            sp.kron(Qx if k < N else QN, sp.kron(sp.eye(N), Sigma)) for k in range(1, N + 1)]
        Kx = sp.block_diag(weights, format="csr")
        present = np.flatnonzero(xP.ravel())
        Kx = Kx[present][:, present]
        P = P + sp.block_diag([sp.csr_matrix((px.start, px.start)), Kx,
                               sp.csr_matrix((size - px.stop, size - px.stop))], format="csr")
        Ku = sp.block_diag([sp.kron(Qu, sp.kron(sp.eye(N), Sigma))] * N, format="csr")
        present = np.flatnonzero(uP.ravel())
        Ku = Ku[present][:, present]
        Mz = sp.hstack([Mu, sp.csr_matrix((Mu.shape[0], size - Mu.shape[1]))], format="csr")
        P = P + (Mz.T @ Ku @ Mz)
    P = ((P + P.T) * 0.5).tocsr()
    return P, float(x0 @ Qx @ x0)


def _pair_add(block: _Block, rows: np.ndarray, cols: np.ndarray, value) -> None:
    """Add ``value`` (or ``value[i]``) at (``rows[i]``, ``cols[i]``) wherever
    ``cols[i]`` is a variable (and, for an array, ``value[i]`` is not zero)."""
    keep = cols >= 0
    if np.ndim(value):
        keep &= value != 0
        value = value[keep]
    block.add(rows[keep], cols[keep], value)


def _implicit_groups(impl: np.ndarray, *, N: int, m: int, by_time: bool = False) -> dict:
    r"""The triples :math:`(k, a, j)`, :math:`1 \le j \le k < N`, grouped by the set of
    outputs :math:`b` whose entry :math:`Q_{(k,a),(j,b)}` is implicit (and by :math:`j`
    when ``by_time``: a time-varying plant's :math:`C_j`): ``{bytes of the
    boolean mask, then j's one-hot when by_time: (k, a, j) arrays}``."""
    ks, as_, js = np.nonzero(np.broadcast_to(
        (np.arange(N)[None, :] <= np.arange(N)[:, None])[:, None, :]
        & (np.arange(N) >= 1)[None, None, :], (N, m, N)))
    masks = impl[ks, as_, js]
    if by_time:
        masks = np.hstack([masks, np.eye(N, dtype=bool)[js]])
    keys, inverse = np.unique(masks, axis=0, return_inverse=True)
    inverse = np.asarray(inverse).ravel()
    return {keys[g].tobytes(): (ks[inverse == g], as_[inverse == g], js[inverse == g])
            for g in range(keys.shape[0])}


def _null_space(M: np.ndarray) -> np.ndarray:
    r"""A basis of :math:`\{\nu : M \nu = 0\}` as the rows of an exact matrix (rational
    row reduction).

    Examples
    --------
    >>> _null_space(np.array([[1, 1, 0]], dtype=object)).tolist()
    [[Fraction(-1, 1), Fraction(1, 1), Fraction(0, 1)], [Fraction(0, 1), Fraction(0, 1), Fraction(1, 1)]]
    """
    from fractions import Fraction

    rows = [[Fraction(x) for x in row] for row in np.asarray(M, dtype=object)]
    cols = len(rows[0]) if rows else 0
    pivots, r = [], 0
    for c in range(cols):
        pivot = next((i for i in range(r, len(rows)) if rows[i][c] != 0), None)
        if pivot is None:
            continue
        rows[r], rows[pivot] = rows[pivot], rows[r]
        lead = rows[r][c]
        rows[r] = [x / lead for x in rows[r]]
        for i in range(len(rows)):
            if i != r and rows[i][c] != 0:
                f = rows[i][c]
                rows[i] = [x - f * y for x, y in zip(rows[i], rows[r], strict=True)]
        pivots.append(c)
        r += 1
    basis = []
    for free in (c for c in range(cols) if c not in pivots):
        v = [Fraction(0)] * cols
        v[free] = Fraction(1)
        for i, c in enumerate(pivots):
            v[c] = -rows[i][free]
        basis.append(v)
    return np.array(basis, dtype=object).reshape(len(basis), cols)


@dataclass(frozen=True, eq=False)
class _Recovery:
    """What :meth:`Formulation.Q` needs."""

    shape: tuple
    entries: tuple
    q: slice
    lam: slice
    lamP: np.ndarray
    q_pos: np.ndarray
    groups: tuple
    m: int
    p: int

    def Q(self, z: np.ndarray) -> np.ndarray:
        out = np.zeros(self.shape)
        out[self.entries] = z[self.q]
        if not self.groups:
            return out
        lam = np.zeros(self.lamP.shape)
        lam[self.lamP] = z[self.lam]
        q_full = np.zeros(self.q_pos.shape)
        has = self.q_pos >= 0
        q_full[has] = z[self.q_pos[has]]
        for ks, as_, js, hidden, pinv, A, C in self.groups:  # j <= k < N: lambda_{r,j} exists
            after = (lam[ks, as_, js] @ A if A.ndim == 2 else  # A_j, one per member
                     np.einsum("ri,rij->rj", lam[ks, as_, js], A[js]))
            rho = lam[ks, as_, js - 1] - after - q_full[ks, as_, js] @ C
            out[(ks * self.m + as_)[:, None], (js * self.p)[:, None] + hidden[None, :]] = \
                rho @ pinv.T
        return out
