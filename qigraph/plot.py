"""Figures (matplotlib, imported only here).

Each function returns a :class:`matplotlib.figure.Figure` and takes ``ax=`` to draw into
axes of the caller's; none calls ``matplotlib.use`` or touches pyplot's global state (a
new figure is a bare :class:`~matplotlib.figure.Figure`), so a notebook's backend is left
alone.  :func:`write_figure` saves one through :func:`qigraph.output.write_output`
(atomic, never over an input).

* :func:`tubes`: the closed loop of a solved synthesis, each state and input over
  sampled disturbances, with the bounds that constrain it.
"""

from __future__ import annotations

import io
from fractions import Fraction
from pathlib import Path

import numpy as np

from .errors import InvalidInputError

__all__ = ["tubes", "write_figure", "single_variable_bounds", "FIGURE_SUFFIXES",
           "figure_suffix"]

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
"""The picture formats written, by suffix."""


def figure_suffix(path, *, option: str = "--plot") -> str:
    """The suffix of ``path``, refused unless it is one of :data:`FIGURE_SUFFIXES`."""
    suffix = Path(str(path)).suffix.lower()
    if suffix not in FIGURE_SUFFIXES:
        raise InvalidInputError(option, expected="a picture file ending in " +
                                ", ".join(FIGURE_SUFFIXES), found=repr(str(path))[:80])
    return suffix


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


def _disturbance_words(d) -> str:
    from .synthesis.control import show

    if d.kind == "box":
        values = sorted({show(x) for x in d.bound})
        return "box |w_k[i]| <= " + (values[0] if len(values) == 1 else "(" + ", ".join(
            show(x) for x in d.bound) + ")")
    if d.kind == "ball":
        return f"ball ||w_k|| <= {show(d.bound[0])}"
    return f"polytope Hw w_k <= hw ({d.Hw.shape[0]} rows)"


def _structure_words(result) -> str:
    s = result.problem.structure
    words = f"{s.kind} structure, N = {s.horizon}"
    words += {"closure": ", solved in its QI closure (a lower bound)",
              "subset": ", solved in a maximal QI sub-structure",
              "sparsity-invariance": ", solved in the sparsity-invariance restriction"}.get(
        result.relaxation or result.restriction, "")
    return words


def tubes(synthesis, *, ax=None, samples: int = 1000, rng=None, source: str | None = None):
    r"""The closed loop of ``synthesis`` (a solved :class:`~qigraph.synthesis.Synthesis`):
    for each state and input, the range over ``samples`` sampled disturbance sequences,
    the disturbance-free trajectory, and the bounds on that variable alone (dashed red:
    :math:`U x_k + V u_k \le b` for :math:`k < N`; red triangles at :math:`k = N`: the
    terminal set :math:`R x_N \le z`).

    Parameters
    ----------
    synthesis : qigraph.Synthesis
    ax : sequence of matplotlib Axes, optional
        ``n + m`` axes: the states' then the inputs'.  By default a new figure with the
        states on the left and the inputs on the right.
    samples : int
    rng : None, int or numpy.random.Generator
    source : str, optional
        The file, named in the title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import qigraph as qg
    >>> result = qg.solve(qg.load("examples/synthesis-chain.toml"), samples=10, rng=0)
    >>> fig = tubes(result, samples=50, rng=0)
    >>> len([a for a in fig.axes if a.get_visible()])
    6
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import MaxNLocator

    from .synthesis.disturbance import sample
    from .synthesis.simulate import closed_loop, resolve_rng

    if not getattr(synthesis, "solved", False):
        raise InvalidInputError("synthesis", expected="a solved synthesis (with a controller)",
                                found=getattr(synthesis, "status", type(synthesis).__name__))
    problem = synthesis.problem
    plant, control = problem.plant, problem.control
    N, n, m, nw = synthesis.structure.horizon, plant.n, plant.m, plant.nw
    gen, seed = resolve_rng(rng)
    w = sample(control.disturbance, count=samples, N=N, nw=nw, rng=gen) if nw else \
        np.zeros((1, N, 0))
    run = closed_loop(plant, control, L=synthesis.L, g=synthesis.g, w=w)
    nominal = closed_loop(plant, control, L=synthesis.L, g=synthesis.g, w=np.zeros((1, N, nw)))
    if ax is None:
        rows = max(n, m)
        fig = Figure(figsize=(10, 1.5 * rows + 1.6), layout="constrained")
        grid = fig.subplots(rows, 2, sharex=True, squeeze=False)
        axes = [grid[i, 0] for i in range(n)] + [grid[a, 1] for a in range(m)]
        for i in range(n, rows):
            grid[i, 0].set_visible(False)
        for a in range(m, rows):
            grid[a, 1].set_visible(False)
        bottoms = [grid[n - 1, 0], grid[m - 1, 1]]
    else:
        axes = list(np.ravel(ax)) if not hasattr(ax, "plot") else [ax]
        if len(axes) < n + m:
            raise InvalidInputError("ax", expected=f"{n + m} axes (n + m: states, then inputs)",
                                    found=f"{len(axes)}")
        fig = axes[0].figure
        bottoms = [axes[n - 1], axes[n + m - 1]]
    steps = np.arange(N + 1)
    for i in range(n):
        a = axes[i]
        a.fill_between(steps, run.x[:, :, i].min(axis=0), run.x[:, :, i].max(axis=0),
                       alpha=0.3, color="C0", linewidth=0)
        a.plot(steps, nominal.x[0, :, i], "k-", lw=1)
        lo, hi = single_variable_bounds(control.U, control.V, control.b, i)
        for value in lo + hi:
            a.plot(steps[:N], [value] * N, "r--", lw=1)
        tlo, thi = single_variable_bounds(control.R, np.zeros((control.r, 0)), control.z, i)
        for value in thi:
            a.plot([N], [value], "rv", ms=6)
        for value in tlo:
            a.plot([N], [value], "r^", ms=6)
        a.set_ylabel(f"x[{i}]")
    held = lambda values: np.append(values, values[-1])  # noqa: E731 - u_k on [k, k+1)
    for j in range(m):
        a = axes[n + j]
        a.fill_between(steps, held(run.u[:, :, j].min(axis=0)), held(run.u[:, :, j].max(axis=0)),
                       alpha=0.3, step="post", color="C0", linewidth=0)
        a.step(steps, held(nominal.u[0, :, j]), "k-", lw=1, where="post")
        lo, hi = single_variable_bounds(control.V, control.U, control.b, j)
        for value in lo + hi:
            a.plot(steps, [value] * (N + 1), "r--", lw=1)
        a.set_ylabel(f"u[{j}]")
    for a in axes[:n + m]:
        a.xaxis.set_major_locator(MaxNLocator(integer=True))
        a.set_xlim(-0.25, N + 0.25)  # room for the terminal set's triangles at k = N
    for a in bottoms:
        a.set_xlabel("time step k")
    count = f"{samples} sampled w" + (f", seed {seed}" if seed is not None else "")
    handles = [Patch(color="C0", alpha=0.3, label=f"closed loop: range over {count}"),
               Line2D([], [], color="k", lw=1, label="w = 0 (disturbance-free)"),
               Line2D([], [], color="r", ls="--", lw=1, label="bound on this variable "
                      "(U x_k + V u_k <= b, k < N)"),
               Line2D([], [], color="r", marker="v", ls="", label="terminal set R x_N <= z "
                      "(upper; ^ lower)")]
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    outside = isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)
    fig.legend(handles=handles, loc="outside lower center" if outside else "lower center",
               ncol=2, fontsize="small", frameon=False)
    status = "optimal" if synthesis.verified else f"{synthesis.status}, NOT verified"
    head = f"{source}: " if source else ""
    fig.suptitle(f"{head}{_structure_words(synthesis)}; {_disturbance_words(control.disturbance)}"
                 f"\n{status}, cost {synthesis.cost:.4g}", fontsize="medium")
    return fig


def write_figure(fig, path, *, option: str = "--plot", inputs=()) -> None:
    """Save ``fig`` to ``path`` (format by suffix, :data:`FIGURE_SUFFIXES`) atomically
    through :func:`qigraph.output.write_output`; errors name ``path``."""
    from .output import write_output

    suffix = figure_suffix(path, option=option)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=suffix[1:])
    write_output(path, buffer.getvalue(), option=option, inputs=inputs)
