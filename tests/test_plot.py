"""``qigraph.plot.structure`` and ``qigraph.plot.graph`` and ``qigraph plot``: a Figure
returned, the caller's axes used, no backend switched, the violated entries drawn where
the report puts them, big structures aggregated, and the command's paths checked before
any work."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

import qigraph as qg
from qigraph.plot import ENTRY_VIEW_LIMIT, graph, structure
from tests.cli import ROOT, at_root, run  # noqa: F401 - at_root runs the tests at the root

FORGETTING = "examples/not-qi-forgetting.toml"
EXAMPLE_1 = "examples/paper-example-1.toml"


@pytest.fixture
def no_backend_switch(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("matplotlib.use called")

    monkeypatch.setattr(matplotlib, "use", refuse)
    backend = matplotlib.get_backend()
    yield
    assert matplotlib.get_backend() == backend


def chain(n: int, N: int, *, fast: tuple[int, int] | None = (5, 0)):
    """A chain plant with hop-distance delays, the pair ``fast`` at delay 1 (not QI)."""
    A = np.eye(n, k=-1, dtype=int)
    d = [[abs(a - b) for b in range(n)] for a in range(n)]
    if fast is not None:
        d[fast[0]][fast[1]] = 1
    return qg.Plant(A.tolist(), np.eye(n, dtype=int).tolist()), qg.delays(d, horizon=N)


@pytest.mark.parametrize("draw", [structure, graph])
def test_returns_a_figure_reuses_the_callers_axes_and_keeps_the_backend(draw,
                                                                       no_backend_switch):
    problem = qg.load(ROOT / FORGETTING)
    fig = draw(problem.plant, problem.structure)
    assert isinstance(fig, Figure)
    mine = Figure()
    ax = mine.subplots()
    assert draw(problem.plant, problem.structure, ax=ax) is mine and mine.axes == [ax]
    with pytest.raises(qg.InvalidInputError, match="ax: expected one matplotlib Axes"):
        draw(problem.plant, problem.structure, ax=[ax, ax])


def test_structure_marks_exactly_the_violated_entries_in_red():
    problem = qg.load(ROOT / FORGETTING)
    fig = structure(problem.plant, problem.structure, source="f.toml")
    ax = fig.axes[0]
    rgb = ax.images[0].get_array()
    red = {tuple(int(i) for i in rc) for rc in np.argwhere(
        np.all(np.isclose(rgb, matplotlib.colors.to_rgb("#d62728")), axis=2))}
    (v,) = qg.check(problem.plant, problem.structure).violations
    m, p = problem.structure.inputs, problem.structure.outputs
    assert red == {(v.k * m + v.a, v.j * p + v.b)}
    assert ax.get_title() == ("f.toml: blocks structure, N = 3, m = 2 inputs, p = 3 outputs; "
                              "NOT QI: 1 violated entry")
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0", "1", "2"]
    assert "violated: Theorem 1 needs a 1" in [t.get_text() for t in ax.get_legend().texts]


def test_a_big_structure_is_drawn_block_by_block_with_the_violated_blocks_outlined():
    plant, st = chain(20, 12)
    assert 20 * 12 > ENTRY_VIEW_LIMIT
    report = qg.check(plant, st, max_violations=None)
    ax = structure(plant, st, report=report).axes[0]
    assert ax.images[0].get_array().shape[:2] == (12, 12)
    outlined = {(int(r.get_y()), int(r.get_x())) for r in ax.patches}
    assert outlined == {(v.k, v.j) for v in report.violations}
    ticks = [int(t.get_text()) for t in ax.get_yticklabels()]
    assert ticks == list(range(12))
    partial = qg.check(plant, st, max_violations=1)
    with pytest.raises(qg.InvalidInputError, match="report: expected every violation listed"):
        structure(plant, st, report=partial)


def test_graph_draws_the_first_or_the_given_chain_and_its_missing_edge():
    problem = qg.load(ROOT / FORGETTING)
    report = qg.check(problem.plant, problem.structure)
    ax = graph(problem.plant, problem.structure).axes[0]
    arrows = [a for a in ax.texts if a.arrow_patch is not None and not a.get_text()]
    assert len(arrows) == 4  # three chain edges and the missing one
    v = report.violations[0]
    labels = [a.get_text() for a in ax.texts if a.get_text()]
    assert labels == [f"$y_{{{v.j}}}^{{{v.b}}}$", f"$u_{{{v.l}}}^{{{v.d}}}$",
                      f"$y_{{{v.h}}}^{{{v.c}}}$", f"$u_{{{v.k}}}^{{{v.a}}}$"]
    other = qg.Violation(k=2, h=1, g=0, j=0, a=1, c=0, d=1, b=0)
    title = graph(problem.plant, problem.structure, violation=other).axes[0].get_title()
    assert "chain of S_{2,0}[1, 0]" in title and "given violation" in title
    with pytest.raises(qg.InvalidInputError, match="violation: expected indices within"):
        graph(problem.plant, problem.structure,
              violation=qg.Violation(k=5, h=1, g=0, j=0, a=0, c=0, d=0, b=0))


def test_graph_of_a_qi_structure_has_no_chain_and_integer_time_ticks():
    problem = qg.load(ROOT / EXAMPLE_1)
    ax = graph(problem.plant, problem.structure).axes[0]
    assert not [a for a in ax.texts if a.arrow_patch is not None]
    assert "QI: every information-plant-information path" in ax.get_title()
    assert list(ax.get_xticks()) == [0, 1, 2]
    assert len(ax.collections) == 4  # information, plant, outputs, inputs


def test_a_big_graph_draws_only_the_chain_around_its_times():
    plant, st = chain(20, 40)
    fig = graph(plant, st)
    ax = fig.axes[0]
    assert len(ax.collections) == 2  # the nodes only: 240,000 edges are not drawn
    texts = [t.get_text() for t in fig.legends[0].texts]
    assert any("too many to draw" in t for t in texts)
    assert "(times 0..5 shown)" in ax.get_title()


def test_cli_plot_writes_pictures_and_exits_0(capsys, tmp_path):
    out = tmp_path / "s.png"
    code, stdout, err = run(capsys, "plot", FORGETTING, "--out", str(out))
    assert (code, err) == (0, "")
    assert stdout == f"{FORGETTING}: wrote {out}: the S blocks (NOT QI, 1 violated)\n"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    svg = tmp_path / "g.svg"
    code, stdout, err = run(capsys, "plot", EXAMPLE_1, "--graph", "--out", str(svg))
    assert code == 0 and "the time-expanded graph (QI)" in stdout
    assert b"<svg" in svg.read_bytes()[:400]


@pytest.mark.parametrize("out, message", [
    ("{dir}/x.gif", "--out: expected a picture file ending in .png, .pdf, .svg, found"),
    ("-", "--out: expected a picture file ending in .png, .pdf, .svg, found '-'"),
    ("{dir}/none/x.png", "--out: expected a path in an existing directory"),
    ("{dir}", "--out: expected a picture file"),
])
def test_cli_plot_refuses_bad_paths_before_reading_the_file(capsys, tmp_path, out, message):
    missing = str(tmp_path / "missing.toml")  # never read: the path is refused first
    code, stdout, err = run(capsys, "plot", missing, "--out", out.replace("{dir}", str(tmp_path)))
    assert code == 2 and stdout == "" and len(err.splitlines()) == 1
    assert message in err


def test_cli_plot_refuses_to_write_over_its_input_and_bad_files(capsys, tmp_path):
    target = tmp_path / "p.png"
    target.write_bytes(b"")
    code, _, err = run(capsys, "plot", str(target), "--out", str(target))
    assert code == 2 and "not one of the inputs" in err
    code, _, err = run(capsys, "plot", str(tmp_path / "missing.toml"), "--out",
                       str(tmp_path / "ok.png"))
    assert code == 2 and err.startswith("qigraph: error: ") and not (tmp_path / "ok.png").exists()


def test_pictures_of_a_time_varying_plant_draw_its_delta_hl_edges():
    """A time-varying plant is drawn from its blocks Delta_{h,l} (it has no Delta_g), and
    the legend says so."""
    problem = qg.load("examples/time-varying.toml")
    plant, st = problem.plant, problem.structure
    fig = graph(plant, st)
    legends = [*fig.legends, fig.axes[0].get_legend()]
    labels = [t.get_text() for legend in legends if legend for t in legend.get_texts()]
    assert any("Delta_{h,l}" in label for label in labels)
    expected = sum(int(plant.markov_block(h, l).sum())
                   for h in range(1, st.horizon) for l in range(h))  # noqa: E741
    assert expected > 0
    assert isinstance(structure(plant, st), Figure)
