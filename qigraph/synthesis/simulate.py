r"""The closed loop :math:`u_k = \sum_{j \le k} L_{k,j} y_j + g_k` simulated step by step
on the plant (not through the stacked matrices; a time-varying plant with its
:math:`A_k, B_k, C_k, D_k, H_k` at each time), and its worst constraint slack.

The slack of a row is :math:`b - U x_k - V u_k` (or :math:`z - R x_N`): nonnegative
means the constraint holds.  The worst slack is taken over sampled disturbance
sequences (on the boundary of :math:`\mathcal W`, where the worst case of the affine
closed loop lies) and, when there are at most
:data:`~qigraph.synthesis.disturbance.VERTEX_LIMIT` of them, over every vertex of
:math:`\mathcal W^N`: the worst case over a polytope is attained at a vertex, so this
check is exhaustive.  Samples are drawn and simulated :data:`BATCH` at a time, so memory
stays bounded whatever their number (at most :data:`~qigraph.limits.MAX_SAMPLES`).

The cost of the closed loop is computed the same way, independently of the program:
:math:`J` of the disturbance-free trajectory, and with a covariance :math:`\Sigma`

.. math::

    \mathbb E[J] = J(\bar x, \bar u) + \sum_{k \le N} \operatorname{tr}(\Phi_{x,k}^\top
    W_k \Phi_{x,k} \Sigma_N) + \sum_{k < N} \operatorname{tr}(\Phi_{u,k}^\top Q_u
    \Phi_{u,k} \Sigma_N)

from the closed loop's responses :math:`\Phi_{x,k}, \Phi_{u,k}` to each impulse
:math:`w_l = e_i` (simulated), :math:`\Sigma_N = I_N \otimes \Sigma`; and as a sample
mean over Gaussian sequences :math:`w_k \sim \mathcal N(0, \Sigma)` (any i.i.d.
zero-mean law with covariance :math:`\Sigma` has the same expected cost, as the closed
loop is affine).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .disturbance import sample, vertices

__all__ = ["closed_loop", "worst_slack", "ClosedLoop", "SlackReport", "resolve_rng", "row_label",
           "CostReport", "Cost", "expected_cost", "sampled_cost", "trajectory_cost", "BATCH"]

BATCH = 4096
"""Disturbance sequences drawn and simulated at a time."""


def resolve_rng(rng) -> tuple[np.random.Generator, int | None]:
    """``(generator, seed)`` from None (a fresh seed, recorded), an int, or a Generator
    (seed unknown: None)."""
    if isinstance(rng, np.random.Generator):
        return rng, None
    if rng is None:
        seed = int(np.random.SeedSequence().entropy % (1 << 63))
    elif isinstance(rng, int | np.integer) and not isinstance(rng, bool) and rng >= 0:
        seed = int(rng)
    else:
        from ..errors import InvalidInputError

        raise InvalidInputError("rng", expected="None, an int >= 0 or a numpy Generator",
                                found=repr(rng) if isinstance(rng, int | np.integer)
                                else type(rng).__name__)
    return np.random.default_rng(seed), seed


class ClosedLoop(NamedTuple):
    """Simulated closed-loop trajectories (see :func:`closed_loop`)."""

    x: np.ndarray
    """States, ``(count, N+1, n)``."""
    u: np.ndarray
    """Inputs, ``(count, N, m)``."""
    slack: np.ndarray
    """Constraint slacks, ``(count, Ns + r)``."""


def closed_loop(plant, control, *, L: np.ndarray, g: np.ndarray, w: np.ndarray,
                x0: np.ndarray | None = None) -> ClosedLoop:
    r"""Simulate ``w.shape[0]`` disturbance sequences at once.

    Parameters
    ----------
    plant : qigraph.Plant
    control : qigraph.Control
    L, g : numpy.ndarray
        Stacked, shapes ``(m(N+1), p(N+1))`` and ``(m(N+1),)``.
    w : numpy.ndarray, (count, N, nw)
    x0 : numpy.ndarray, (n,), optional
        Instead of ``control.x0``.

    Returns
    -------
    ClosedLoop
        ``x`` ``(count, N+1, n)``, ``u`` ``(count, N, m)`` and ``slack``
        ``(count, Ns + r)``:
        Row :math:`k s + i` is row :math:`i` of :math:`U x_k + V u_k \le b`, row
        :math:`N s + i` row :math:`i` of :math:`R x_N \le z`.
    """
    from .stacked import sequence

    n, m, p, nw = plant.n, plant.m, plant.p, plant.nw
    U = control.U.astype(float).reshape(control.s, n)
    V, b = control.V.astype(float).reshape(control.s, m), control.b.astype(float)
    R, z = control.R.astype(float).reshape(control.r, n), control.z.astype(float)
    count, N = w.shape[:2]
    w = w.reshape(count, N, nw)
    A, B, C, D, H = (sequence(plant, k, N) for k in "ABCDH")  # at each time k < N
    x = np.empty((count, N + 1, n))
    u = np.empty((count, N, m))
    y = np.empty((count, N, p))
    x[:, 0] = control.x0.astype(float) if x0 is None else x0
    for k in range(N):
        y[:, k] = x[:, k] @ C[k].T + w[:, k] @ H[k].T
        Lk = L[k * m:(k + 1) * m, :(k + 1) * p]
        u[:, k] = y[:, :k + 1].reshape(count, -1) @ Lk.T + g[k * m:(k + 1) * m]
        x[:, k + 1] = x[:, k] @ A[k].T + u[:, k] @ B[k].T + w[:, k] @ D[k].T
    slack = np.concatenate(
        [(b - x[:, :N] @ U.T - u @ V.T).reshape(count, -1), z - x[:, N] @ R.T], axis=1)
    return ClosedLoop(x=x, u=u, slack=slack)


@dataclass(frozen=True)
class SlackReport:
    """The worst closed-loop slack found.

    Attributes
    ----------
    worst : float
        The smallest slack over every simulated sequence and row (``inf`` with no rows).
    row : int or None
        The stacked constraint row where it occurs.
    samples : int
        Sampled sequences.
    vertices : int
        Vertices of :math:`\\mathcal W^N` simulated (0 when there were too many, or for a
        ball).
    seed : int or None
        The seed of the sampling (None when a Generator was passed).
    """

    worst: float
    row: int | None
    samples: int
    vertices: int
    seed: int | None

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"worst_slack": self.worst, "worst_row": self.row, "samples": self.samples,
                "vertices": self.vertices, "seed": self.seed}


def worst_slack(plant, control, *, L: np.ndarray, g: np.ndarray, horizon: int,
                samples: int = 1000, rng=None, all_vertices: bool = True,
                batch: int = BATCH) -> SlackReport:
    r"""The worst slack of the closed loop over sampled disturbances and, when there are
    few, every vertex of :math:`\mathcal W^N`.

    Examples
    --------
    >>> import qigraph as qg
    >>> from qigraph.synthesis import Control, Disturbance
    >>> plant = qg.Plant([[1]], [[1]])
    >>> ctl = Control(x0=[0], U=[[1], [-1]], V=[[0], [0]], b=[1, 1], R=[[1], [-1]],
    ...               z=[1, 1], disturbance=Disturbance.box("1/2"))
    >>> L, g = np.zeros((2, 2)), np.zeros(2)     # u_0 = 0, so x_1 = w_0
    >>> rep = worst_slack(plant, ctl, L=L, g=g, horizon=1, samples=10, rng=0)
    >>> rep.worst, rep.vertices
    (0.5, 2)
    """
    rng, seed = resolve_rng(rng)
    dist, nw, N = control.disturbance, plant.nw, horizon
    worst, row = np.inf, None

    def visit(w):
        nonlocal worst, row
        slack = closed_loop(plant, control, L=L, g=g, w=w).slack
        if slack.size and slack.min() < worst:
            worst = float(slack.min())
            row = int(np.unravel_index(slack.argmin(), slack.shape)[1])

    if nw == 0:  # one sequence, the only one: no disturbance
        visit(np.zeros((1, N, 0)))
    else:
        for start in range(0, samples, batch):  # drawn a batch at a time: bounded memory
            visit(sample(dist, count=min(batch, samples - start), N=N, nw=nw, rng=rng))
    V = vertices(dist, N=N, nw=nw) if (all_vertices and nw) else None
    if V is not None:
        for start in range(0, len(V), batch):
            visit(V[start:start + batch])
    return SlackReport(worst=worst, row=row, samples=samples,
                       vertices=0 if V is None else len(V), seed=seed)


def trajectory_cost(control, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    r""":math:`J = \sum_{k<N} x_k^\top Q_x x_k + u_k^\top Q_u u_k + x_N^\top Q_N x_N` of
    each trajectory (``x`` ``(count, N+1, n)``, ``u`` ``(count, N, m)``)."""
    Qx, Qu, QN = (M.astype(float) for M in (control.state_cost, control.input_cost,
                                           control.terminal_cost))
    X, Xn = x[:, :-1], x[:, -1]
    return (np.einsum("cki,ij,ckj->c", X, Qx, X) + np.einsum("cka,ab,ckb->c", u, Qu, u)
            + np.einsum("ci,ij,cj->c", Xn, QN, Xn))


@dataclass(frozen=True)
class Cost:
    """:func:`expected_cost`'s answer.

    Attributes
    ----------
    value : float
        :math:`J` of the disturbance-free closed loop, plus the trace terms with a
        covariance.
    """

    value: float


def expected_cost(plant, control, *, L: np.ndarray, g: np.ndarray, horizon: int,
                  covariance=None) -> Cost:
    r"""The cost of the closed loop :math:`(\mathbf L, \mathbf g)`: :math:`J` on its
    disturbance-free trajectory and, given ``covariance`` :math:`\Sigma`, :math:`\mathbb
    E[J]` from its simulated impulse responses (the formula above).

    Examples
    --------
    >>> import qigraph as qg
    >>> from qigraph.synthesis import Control, Disturbance
    >>> plant = qg.Plant([[1]], [[1]])
    >>> ctl = Control(x0=[1], U=[[1]], V=[[0]], b=[9], disturbance=Disturbance.box(1))
    >>> L, g = np.zeros((2, 2)), np.zeros(2)           # u_0 = 0: x_1 = x_0 + w_0
    >>> expected_cost(plant, ctl, L=L, g=g, horizon=1).value        # 1 + 1
    2.0
    >>> expected_cost(plant, ctl, L=L, g=g, horizon=1, covariance=[[4]]).value   # + 4
    6.0
    """
    N, nw = horizon, plant.nw
    nominal = closed_loop(plant, control, L=L, g=g, w=np.zeros((1, N, nw)))
    value = float(trajectory_cost(control, nominal.x, nominal.u)[0])
    if covariance is None or nw == 0:
        return Cost(value=value)
    Sigma = np.asarray(covariance, dtype=object).astype(float).reshape(nw, nw)
    impulses = np.eye(N * nw).reshape(N * nw, N, nw)
    response = closed_loop(plant, control, L=L, g=np.zeros_like(g), w=impulses,
                           x0=np.zeros(plant.n))
    # E[J] - J(mean) = sum over k of tr(Phi_k' W Phi_k (I_N kron Sigma))
    big = np.kron(np.eye(N), Sigma)
    Qx, Qu, QN = (M.astype(float) for M in (control.state_cost, control.input_cost,
                                           control.terminal_cost))
    trace = 0.0
    for k in range(N + 1):
        Phi = response.x[:, k, :].T  # n x (N nw): column c is the response to impulse c
        W = Qx if k < N else QN
        trace += float(np.sum((W @ Phi @ big) * Phi))
        if k < N:
            Phu = response.u[:, k, :].T
            trace += float(np.sum((Qu @ Phu @ big) * Phu))
    return Cost(value=value + trace)


def sampled_cost(plant, control, *, L: np.ndarray, g: np.ndarray, horizon: int,
                 samples: int, rng, batch: int = BATCH) -> tuple[float, float]:
    r"""The mean cost of the closed loop over ``samples`` sequences :math:`w_k \sim
    \mathcal N(0, \Sigma)` (``control.covariance``), and its standard error."""
    rng, _ = resolve_rng(rng)
    N, nw = horizon, plant.nw
    Sigma = control.covariance.astype(float)
    vals, vecs = np.linalg.eigh(Sigma)
    factor = vecs * np.sqrt(np.clip(vals, 0.0, None))
    total = squares = 0.0
    for start in range(0, samples, batch):
        count = min(batch, samples - start)
        w = rng.standard_normal((count, N, nw)) @ factor.T
        run = closed_loop(plant, control, L=L, g=g, w=w)
        J = trajectory_cost(control, run.x, run.u)
        total += float(J.sum())
        squares += float((J ** 2).sum())
    if samples == 0:
        return float("nan"), float("nan")
    mean = total / samples
    spread = max(squares / samples - mean ** 2, 0.0)
    return mean, float(np.sqrt(spread / max(samples - 1, 1)))


@dataclass(frozen=True)
class CostReport:
    r"""The expected cost of a returned controller, checked outside the program.

    Attributes
    ----------
    value : float
        :math:`\mathbb E[J]` of :math:`(\mathbf L, \mathbf g)` from its simulated
        impulse responses.
    nominal : float
        :math:`J` of its disturbance-free trajectory.
    mean, standard_error : float
        The sampled mean cost over ``samples`` Gaussian sequences, and its standard error.
    samples : int
    """

    value: float
    nominal: float
    mean: float
    standard_error: float
    samples: int

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"value": self.value, "nominal": self.nominal, "mean": self.mean,
                "standard_error": self.standard_error, "samples": self.samples}


def row_label(row: int, *, s: int, horizon: int) -> str:
    """Words for stacked constraint row ``row``.

    Examples
    --------
    >>> row_label(5, s=2, horizon=3), row_label(6, s=2, horizon=3)
    ('row 1 of U x_2 + V u_2 <= b', 'row 0 of R x_3 <= z')
    """
    if row < s * horizon:
        k, i = divmod(row, s)
        return f"row {i} of U x_{k} + V u_{k} <= b"
    return f"row {row - s * horizon} of R x_{horizon} <= z"
