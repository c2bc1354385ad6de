r"""The closed loop :math:`u_k = \sum_{j \le k} L_{k,j} y_j + g_k` simulated step by step
on the plant (not through the stacked matrices), and its worst constraint slack.

The slack of a row is :math:`b - U x_k - V u_k` (or :math:`z - R x_N`): nonnegative
means the constraint holds.  The worst slack is taken over sampled disturbance
sequences (on the boundary of :math:`\mathcal W`, where the worst case of the affine
closed loop lies) and, when there are at most
:data:`~qigraph.synthesis.disturbance.VERTEX_LIMIT` of them, over every vertex of
:math:`\mathcal W^N`: the worst case over a polytope is attained at a vertex, so this
check is exhaustive.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .disturbance import sample, vertices

__all__ = ["closed_loop", "worst_slack", "ClosedLoop", "SlackReport", "resolve_rng", "row_label"]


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


def closed_loop(plant, control, *, L: np.ndarray, g: np.ndarray, w: np.ndarray
                ) -> ClosedLoop:
    r"""Simulate ``w.shape[0]`` disturbance sequences at once.

    Parameters
    ----------
    plant : qigraph.Plant
    control : qigraph.Control
    L, g : numpy.ndarray
        Stacked, shapes ``(m(N+1), p(N+1))`` and ``(m(N+1),)``.
    w : numpy.ndarray, (count, N, nw)

    Returns
    -------
    ClosedLoop
        ``x`` ``(count, N+1, n)``, ``u`` ``(count, N, m)`` and ``slack``
        ``(count, Ns + r)``:
        Row :math:`k s + i` is row :math:`i` of :math:`U x_k + V u_k \le b`, row
        :math:`N s + i` row :math:`i` of :math:`R x_N \le z`.
    """
    A, B, C, D, H = (getattr(plant, k).astype(float) for k in "ABCDH")
    U, V, b = control.U.astype(float), control.V.astype(float), control.b.astype(float)
    R, z = control.R.astype(float).reshape(control.r, plant.n), control.z.astype(float)
    count, N, _ = w.shape
    m, p = plant.m, plant.p
    x = np.empty((count, N + 1, plant.n))
    u = np.empty((count, N, m))
    y = np.empty((count, N, p))
    x[:, 0] = control.x0.astype(float)
    for k in range(N):
        y[:, k] = x[:, k] @ C.T + w[:, k] @ H.T
        Lk = L[k * m:(k + 1) * m, :(k + 1) * p]
        u[:, k] = y[:, :k + 1].reshape(count, -1) @ Lk.T + g[k * m:(k + 1) * m]
        x[:, k + 1] = x[:, k] @ A.T + u[:, k] @ B.T + w[:, k] @ D.T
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
                batch: int = 4096) -> SlackReport:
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
        for start in range(0, len(w), batch):
            slack = closed_loop(plant, control, L=L, g=g, w=w[start:start + batch]).slack
            if slack.size and slack.min() < worst:
                worst = float(slack.min())
                row = int(np.unravel_index(slack.argmin(), slack.shape)[1])

    if samples:
        visit(sample(dist, count=samples, N=N, nw=nw, rng=rng))
    V = vertices(dist, N=N, nw=nw) if all_vertices else None
    if V is not None:
        visit(V)
    return SlackReport(worst=worst, row=row, samples=samples,
                       vertices=0 if V is None else len(V), seed=seed)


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
