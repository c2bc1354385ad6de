"""Figures (matplotlib, imported only here).

Each function returns a :class:`matplotlib.figure.Figure` and takes ``ax=`` to draw into
axes of the caller's; none calls ``matplotlib.use`` or touches pyplot's global state (a
new figure is a bare :class:`~matplotlib.figure.Figure`), so a notebook's backend is left
alone.  :func:`write_figure` saves one through :func:`qigraph.output.write_output`
(atomic, never over an input).

* :func:`structure`: the blocks :math:`S_{k,j}` on a k x j grid, the entries Theorem 1
  needs but S lacks (the violated entries) in red; big structures are drawn block by
  block (the share of ones, the blocks with violations outlined).
* :func:`graph`: the time-expanded graph (:func:`qigraph.time_expanded_graph`), time on
  the x axis, with a violation's signaling chain and its missing edge highlighted.
* :func:`tubes`: the closed loop of a solved synthesis, each state and input over
  sampled disturbances, with the bounds that constrain it.
"""

from __future__ import annotations

import io
from fractions import Fraction
from pathlib import Path

import numpy as np

from .errors import InvalidInputError
from .report import plural

__all__ = ["structure", "graph", "tubes", "write_figure", "single_variable_bounds",
           "FIGURE_SUFFIXES", "figure_suffix", "ENTRY_VIEW_LIMIT", "EDGE_DRAW_LIMIT",
           "ZOOM_HORIZON"]

ENTRY_VIEW_LIMIT = 160
""":func:`structure` draws single entries while :math:`mN` and :math:`pN` are at most this
(a screen has room for about one entry per pixel pair); above, one cell per block."""

ZOOM_HORIZON = 12
""":func:`graph` shows all times up to this horizon; above, the chain's times (two steps
either side), as 40 steps leave a four-node chain a few pixels wide."""

EDGE_DRAW_LIMIT = 3000
""":func:`graph` draws every edge while there are at most this many; above, only the
highlighted chain (the count is stated), as thousands of lines are a grey wash."""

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


def _axes(ax, *, figsize):
    """``(figure, axes)``: the caller's axes, or a new bare Figure with one axes."""
    if ax is not None:
        if not hasattr(ax, "plot"):
            raise InvalidInputError("ax", expected="one matplotlib Axes",
                                    found=type(ax).__name__)
        return ax.figure, ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots()


def _report(plant, structure, report, *, arithmetic: str):
    from .qi import check

    if report is None:
        report = check(plant, structure, arithmetic=arithmetic, max_violations=None)
    return report


def _time_step(N: int) -> int:
    """Label every time up to 12 steps, else about ten labels at round steps."""
    if N <= 12:
        return 1
    return next(s for s in (2, 5, 10, 20, 25, 50, 100, 200, 500, 1000, 10 ** 9) if N / s <= 10)


def _verdict_words(report) -> str:
    if report.qi:
        return "QI"
    return "NOT QI: " + plural(report.violated_entries, "violated entry", "violated entries")


def structure(plant, structure, *, ax=None, report=None, arithmetic: str = "exact",
              source: str | None = None):
    r"""The information structure: the blocks :math:`S_{k,j}` for the decided times
    :math:`0 \le j \le k \le N-1` on a k x j grid (input :math:`a` at time :math:`k` down,
    output :math:`b` at time :math:`j` across), the ones dark, and in red the violated
    entries: the zeros :math:`S_{k,j}(a, b) = 0` that Theorem 1 needs to be ones.

    While :math:`mN` and :math:`pN` are at most :data:`ENTRY_VIEW_LIMIT` each entry is a
    cell; above, each block is one cell whose grey is its share of ones, and the blocks
    holding violated entries are outlined in red.

    Parameters
    ----------
    plant : Plant or control.StateSpace
    structure : InformationStructure
    ax : matplotlib Axes, optional
        Drawn into (its figure is returned); by default a new figure.
    report : QIReport, optional
        A report of :func:`qigraph.check` with every violation listed
        (``max_violations=None``), to avoid checking again.
    arithmetic : {"exact", "structural", "numeric"}
        As in :func:`qigraph.check`, when ``report`` is not given.
    source : str, optional
        The file, named in the title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import qigraph as qg
    >>> problem = qg.load("examples/not-qi-forgetting.toml")
    >>> fig = structure(problem.plant, problem.structure)
    >>> fig.axes[0].get_title()
    'blocks structure, N = 3, m = 2 inputs, p = 3 outputs; NOT QI: 1 violated entry'
    """
    import matplotlib.colors as mcolors
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle

    from .plant import as_plant, require_compatible

    plant = as_plant(plant)
    require_compatible(plant, structure)
    report = _report(plant, structure, report, arithmetic=arithmetic)
    if report.violated_entries > len(report.violations):
        raise InvalidInputError("report", expected="every violation listed (check with "
                                "max_violations=None)", found=f"{len(report.violations)} of "
                                f"{report.violated_entries}")
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    fig, ax = _axes(ax, figsize=(7.5, 7))
    S = np.asarray(structure.stacked()[:m * N, :p * N], dtype=bool)
    entrywise = m * N <= ENTRY_VIEW_LIMIT and p * N <= ENTRY_VIEW_LIMIT
    one, zero, future, red = (np.array(mcolors.to_rgb(c)) for c in
                              ("#30475e", "white", "#e8e8e8", "#d62728"))
    if entrywise:
        rgb = np.where(S[:, :, None], one, zero)
        rows, cols = np.arange(m * N) // m, np.arange(p * N) // p
        rgb[cols[None, :] > rows[:, None]] = future
        for v in report.violations:
            rgb[v.k * m + v.a, v.j * p + v.b] = red
        ax.imshow(rgb, interpolation="nearest", aspect="auto",
                  extent=(0, p * N, m * N, 0))
        for t in range(1, N):
            ax.axhline(t * m, color="#999999", lw=0.6)
            ax.axvline(t * p, color="#999999", lw=0.6)
        rowsize, colsize = m, p
    else:
        share = S.reshape(N, m, N, p).mean(axis=(1, 3))
        rgb = one[None, None] * share[:, :, None] + zero[None, None] * (1 - share[:, :, None])
        k, j = np.indices((N, N))
        rgb[j > k] = future
        ax.imshow(rgb, interpolation="nearest", aspect="auto", extent=(0, N, N, 0))
        bad = {(v.k, v.j) for v in report.violations}
        for k, j in bad:
            ax.add_patch(Rectangle((j, k), 1, 1, fill=False, edgecolor=red, lw=1.2))
        rowsize, colsize = 1, 1
    step = _time_step(N)
    ax.set_xticks([(t + 0.5) * colsize for t in range(0, N, step)],
                  [str(t) for t in range(0, N, step)])
    ax.set_yticks([(t + 0.5) * rowsize for t in range(0, N, step)],
                  [str(t) for t in range(0, N, step)])
    ax.tick_params(length=0)
    ax.set_xlabel(f"block column j (output time); {p} outputs b across each block")
    ax.set_ylabel(f"block row k (input time); {m} inputs a down each block")
    head = f"{source}: " if source else ""
    ax.set_title(f"{head}{structure.kind} structure, N = {N}, m = {m} inputs, p = {p} "
                 f"outputs; {_verdict_words(report)}", fontsize="medium", wrap=True)
    if entrywise:
        handles = [Patch(facecolor=one, label="S_{k,j}(a, b) = 1: known"),
                   Patch(facecolor=zero, edgecolor="#999999", label="0: not known"),
                   Patch(facecolor=red, label="violated: Theorem 1 needs a 1")]
    else:
        handles = [Patch(facecolor=one * 0.5 + zero * 0.5, label=f"share of ones in the "
                         f"{m} x {p} block (dark: all)"),
                   Line2D([], [], color=red, marker="s", ls="", mfc="none",
                          label="block with violated entries")]
    handles.append(Patch(facecolor=future, label="j > k: the future (always 0)"))
    ax.legend(handles=handles, loc="upper right", fontsize="small", framealpha=0.95)
    return fig


def graph(plant, structure, *, violation=None, ax=None, report=None,
          arithmetic: str = "exact", source: str | None = None):
    r"""The time-expanded graph (:func:`qigraph.time_expanded_graph`): outputs
    :math:`y_t^b` in the upper band and inputs :math:`u_t^a` in the lower band, at their
    time :math:`t` on the x axis (an input a little right of its time: :math:`u_t` is
    decided after :math:`y_t` is measured); information edges (:math:`S_{k,j}(a,b) = 1`) and plant
    edges (:math:`\Delta_{h-l-1}(c,d) = 1`) in light colours, and one violation's
    signaling chain :math:`y_j^b \to u_l^d \to y_h^c \to u_k^a` drawn thick with its
    missing edge :math:`y_j^b \to u_k^a` dashed red.

    Beyond :data:`EDGE_DRAW_LIMIT` edges only the chain is drawn (the legend counts the
    rest); beyond a horizon of :data:`ZOOM_HORIZON` the chain's times are shown.

    Parameters
    ----------
    plant : Plant or control.StateSpace
    structure : InformationStructure
    violation : Violation, optional
        The chain to highlight; by default the report's first violation (none if QI).
    ax : matplotlib Axes, optional
        Drawn into (its figure is returned); by default a new figure.
    report : QIReport, optional
        A report of :func:`qigraph.check`, to avoid checking again.
    arithmetic : {"exact", "structural", "numeric"}
        How the plant edges (the Markov patterns) are computed, as in :func:`qigraph.check`.
    source : str, optional
        The file, named in the title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import qigraph as qg
    >>> problem = qg.load("examples/not-qi-forgetting.toml")
    >>> fig = graph(problem.plant, problem.structure)
    >>> fig.axes[0].get_title().splitlines()[2]
    'chain of S_{2,0}[0, 2]: y_0^2 -> u_1^0 -> y_2^1 -> u_2^0, no edge y_0^2 -> u_2^0'
    """
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    from .plant import as_plant, require_compatible
    from .report import Violation

    plant = as_plant(plant)
    require_compatible(plant, structure)
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    if violation is not None and not isinstance(violation, Violation):
        raise InvalidInputError("violation", expected="a qigraph.Violation",
                                found=type(violation).__name__)
    if violation is None:
        if report is None:
            from .qi import check

            report = check(plant, structure, arithmetic=arithmetic, max_violations=1)
        violation = report.violations[0] if report.violations else None
    elif not (0 <= violation.j < violation.k < N and max(violation.a, violation.d) < m
              and max(violation.b, violation.c) < p):
        raise InvalidInputError("violation", expected=f"indices within N = {N}, m = {m}, "
                                f"p = {p}", found=repr(violation))
    deltas = plant.markov_patterns(max(N - 1, 0), arithmetic=arithmetic)
    gap = 1.0
    y_of = lambda b: m + gap + (p - 1 - b)  # noqa: E731 - outputs above, output 0 on top
    u_of = lambda a: m - 1 - a  # noqa: E731 - inputs below, input 0 on top
    late = 0.3  # u_t is drawn right of y_t: it is decided after y_t is measured
    fig, ax = _axes(ax, figsize=(min(7.5 + 0.2 * N, 16), min(3.5 + 0.3 * (m + p), 10)))
    S = np.asarray(structure.stacked()[:m * N, :p * N], dtype=bool)
    info = np.argwhere(S)  # rows k*m + a, columns j*p + b
    if deltas.time_varying:  # Delta_{h,l} block by block
        plant_edges = [(l, int(d), h, int(c)) for h in range(1, N) for l in range(h)  # noqa: E741
                       for c, d in np.argwhere(deltas.block(h, l))]
    else:
        plant_edges = [(h - g - 1, int(d), h, int(c)) for g in range(N - 1)
                       for c, d in np.argwhere(deltas[g]) for h in range(g + 1, N)]
    edges = len(info) + len(plant_edges)
    drawn, sparse = edges <= EDGE_DRAW_LIMIT, edges <= 200
    if drawn:
        rows, cols = info[:, 0], info[:, 1]
        seg_info = [((j, y_of(b)), (k + late, u_of(a))) for k, a, j, b in
                    zip(rows // m, rows % m, cols // p, cols % p, strict=True)]
        seg_plant = [((l + late, u_of(d)), (h, y_of(c))) for l, d, h, c in plant_edges]  # noqa: E741
        ax.add_collection(LineCollection(seg_info, colors="#6baed6", lw=0.7 if sparse else 0.5,
                                       alpha=0.8 if sparse else 0.35))
        ax.add_collection(LineCollection(seg_plant, colors="#fdae6b", lw=0.7 if sparse else 0.5,
                                       alpha=0.9 if sparse else 0.5))
    small = N * (m + p) <= 400
    times = np.arange(N)
    ax.scatter(np.repeat(times, p), np.tile([y_of(b) for b in range(p)], N),
               s=18 if small else 4, color="#555555", zorder=3)
    ax.scatter(np.repeat(times, m) + late, np.tile([u_of(a) for a in range(m)], N),
               s=18 if small else 4, color="#555555", marker="s", zorder=3)
    if violation is not None:
        v = violation
        path = [(v.j, y_of(v.b)), (v.l + late, u_of(v.d)), (v.h, y_of(v.c)),
                (v.k + late, u_of(v.a))]
        for (x0, y0), (x1, y1), colour in zip(path[:-1], path[1:], ("#08519c", "#d94801", "#08519c"),
                                              strict=True):
            ax.annotate("", xy=(x1, y1), xytext=(x0, y0), zorder=4,
                        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2.2,
                                    "shrinkA": 4, "shrinkB": 4})
        ax.annotate("", xy=path[3], xytext=path[0], zorder=4,
                    arrowprops={"arrowstyle": "-|>", "color": "#d62728", "lw": 1.8,
                                "ls": "--", "shrinkA": 4, "shrinkB": 4})
        for (x, y), text in zip(path, (f"$y_{{{v.j}}}^{{{v.b}}}$", f"$u_{{{v.l}}}^{{{v.d}}}$",
                                       f"$y_{{{v.h}}}^{{{v.c}}}$", f"$u_{{{v.k}}}^{{{v.a}}}$"),
                                strict=True):
            ax.annotate(text, (x, y), xytext=(5, 5), textcoords="offset points", zorder=5,
                        fontsize="medium", color="black",
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                              "alpha": 0.8})
    first, last = 0, N - 1
    if violation is not None and N > ZOOM_HORIZON:  # the chain's times, two steps around
        first, last = max(violation.j - 2, 0), min(violation.k + 2, N - 1)
    step = _time_step(last - first + 1)
    ax.set_xticks(range(first, last + 1, step))
    ax.set_xlim(first - 0.4, last + late + 0.4)
    ax.set_ylim(-0.8, m + gap + p - 0.2)
    if m + p <= 24:
        ax.set_yticks([u_of(a) for a in range(m)] + [y_of(b) for b in range(p)],
                      [f"u[{a}]" for a in range(m)] + [f"y[{b}]" for b in range(p)])
    else:
        ax.set_yticks([(m - 1) / 2, m + gap + (p - 1) / 2],
                      [f"inputs u[0..{m - 1}]", f"outputs y[0..{p - 1}]"])
    ax.set_xlabel("time step t")
    ax.tick_params(axis="y", length=0)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    head = f"{source}: " if source else ""
    verdict = ("QI: every information-plant-information path has its direct edge"
               if report is not None and report.qi else
               _verdict_words(report) if report is not None else "the given violation")
    window = f" (times {first}..{last} shown)" if (first, last) != (0, N - 1) else ""
    lines = [f"{head}time-expanded graph: {structure.kind} structure, N = {N}, m = {m} "
             f"inputs, p = {p} outputs{window}", verdict]
    if violation is not None:
        v = violation
        lines.append(f"chain of S_{{{v.k},{v.j}}}[{v.a}, {v.b}]: y_{v.j}^{v.b} -> "
                     f"u_{v.l}^{v.d} -> y_{v.h}^{v.c} -> u_{v.k}^{v.a}, no edge "
                     f"y_{v.j}^{v.b} -> u_{v.k}^{v.a}")
    title = "\n".join(lines)
    ax.set_title(title, fontsize="medium")
    rest = (lambda count: "" if drawn else f" ({count} edges, too many to draw)")  # noqa: E731
    delta = "Delta_{h,l}" if getattr(plant, "time_varying", False) else "Delta_{h-l-1}"
    handles = [Line2D([], [], color="#6baed6", lw=1.5, label="information y_j^b -> u_k^a "
                      f"(S_{{k,j}}(a,b) = 1){rest(len(info))}"),
               Line2D([], [], color="#fdae6b", lw=1.5, label="plant u_l^d -> y_h^c "
                      f"({delta}(c,d) = 1){rest(len(plant_edges))}")]
    if violation is not None:
        handles += [Line2D([], [], color="#08519c", lw=2.2, label="chain: information"),
                    Line2D([], [], color="#d94801", lw=2.2, label="chain: plant"),
                    Line2D([], [], color="#d62728", lw=1.8, ls="--",
                           label="missing edge: S_{k,j}(a,b) = 0")]
    if _constrained(fig):
        fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize="small",
                   frameon=False)
    else:
        ax.legend(handles=handles, fontsize="small", loc="best")
    return fig


def _constrained(fig) -> bool:
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    return isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)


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
