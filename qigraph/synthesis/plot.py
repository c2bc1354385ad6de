"""A figure of the closed loop: the tube of each state and input over sampled
disturbances, the disturbance-free trajectory, and the bounds that constrain that one
variable alone (matplotlib, Agg backend, imported only here)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import InvalidInputError
from .disturbance import sample
from .simulate import closed_loop, resolve_rng

__all__ = ["plot_tubes", "single_variable_bounds"]


def single_variable_bounds(M: np.ndarray, other: np.ndarray, rhs: np.ndarray, index: int
                           ) -> tuple[list[float], list[float]]:
    """The bounds on variable ``index`` alone in rows ``M x + other y <= rhs``: the rows
    whose only nonzero is ``M[r, index]`` (exact zeros), as (lower bounds, upper bounds).

    Examples
    --------
    >>> M = np.array([[2, 0], [-1, 0], [1, 1]], dtype=object)
    >>> single_variable_bounds(M, np.zeros((3, 0), dtype=object), np.array([4, 1, 1]), 0)
    ([-1.0], [2.0])
    """
    lower, upper = [], []
    for r in range(M.shape[0]):
        if other[r].any() or M[r, index] == 0 or np.count_nonzero(M[r]) != 1:
            continue
        value = float(Fraction(rhs[r]) / Fraction(M[r, index]))
        (upper if M[r, index] > 0 else lower).append(value)
    return lower, upper


def plot_tubes(problem, result, *, path, samples: int = 1000, rng=None) -> None:
    """Write the state and input tubes of ``result`` (a solved
    :class:`~qigraph.synthesis.Synthesis`) for ``problem`` to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plant, control = problem.plant, problem.control
    N, n, m = result.structure.horizon, plant.n, plant.m
    rng, seed = resolve_rng(rng)
    w = sample(control.disturbance, count=samples, N=N, nw=plant.nw, rng=rng)
    tube = closed_loop(plant, control, L=result.L, g=result.g, w=w)
    x, u = tube.x, tube.u
    nominal = closed_loop(plant, control, L=result.L, g=result.g, w=np.zeros((1, N, plant.nw)))
    x0, u0 = nominal.x, nominal.u
    fig, axes = plt.subplots(n + m, 1, figsize=(6, 1.8 * (n + m)), sharex=True,
                             squeeze=False)
    for i in range(n):
        ax = axes[i, 0]
        steps = np.arange(N + 1)
        ax.fill_between(steps, x[:, :, i].min(axis=0), x[:, :, i].max(axis=0), alpha=0.3,
                        label="closed loop, sampled w")
        ax.plot(steps, x0[0, :, i], "k-", lw=1, label="w = 0")
        lo, hi = single_variable_bounds(control.U, control.V, control.b, i)
        for value in lo + hi:
            ax.plot(steps[:N], [value] * N, "r--", lw=1)
        tlo, thi = single_variable_bounds(control.R, np.zeros((control.r, 0)), control.z, i)
        for value in tlo + thi:
            ax.plot([N], [value], "rv" if value in thi else "r^")
        ax.set_ylabel(f"x[{i}]")
    held = lambda values: np.append(values, values[-1])  # noqa: E731 - u_k on [k, k+1)
    for a in range(m):
        ax = axes[n + a, 0]
        steps = np.arange(N + 1)
        ax.fill_between(steps, held(u[:, :, a].min(axis=0)), held(u[:, :, a].max(axis=0)),
                        alpha=0.3, step="post")
        ax.step(steps, held(u0[0, :, a]), "k-", lw=1, where="post")
        lo, hi = single_variable_bounds(control.V, control.U, control.b, a)
        for value in lo + hi:
            ax.plot(steps, [value] * (N + 1), "r--", lw=1)
        ax.set_ylabel(f"u[{a}]")
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("k")
    title = f"{result.status}, cost {result.cost:.4g}; {samples} samples (seed {seed})"
    if result.relaxation:
        title += f"; {result.relaxation} of S"
    fig.suptitle(title, fontsize="small")
    fig.tight_layout()
    try:
        fig.savefig(path)
    except (OSError, ValueError) as exc:
        raise InvalidInputError("--plot", expected="a writable image path (.png, .pdf, .svg)",
                                found=str(exc)) from None
    finally:
        plt.close(fig)
