"""``qigraph.plot.tubes``: a Figure returned, no backend switched, axes of the caller's
used, the legend and title that say what is drawn, integer time ticks; ``write_figure``
writes atomically and refuses unknown suffixes."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest

import qigraph as qg
from qigraph.plot import tubes, write_figure

ROOT = Path(__file__).resolve().parents[1]
CHAIN = ROOT / "examples" / "synthesis-chain.toml"


@pytest.fixture(scope="module")
def result():
    return qg.solve(qg.load(CHAIN), samples=10, rng=0)


def test_tubes_returns_a_figure_and_never_switches_the_backend(result, monkeypatch):
    from matplotlib.figure import Figure

    def refuse(*args, **kwargs):
        raise AssertionError("matplotlib.use called")

    monkeypatch.setattr(matplotlib, "use", refuse)
    backend = matplotlib.get_backend()
    fig = tubes(result, samples=20, rng=0, source="chain.toml")
    assert isinstance(fig, Figure) and matplotlib.get_backend() == backend
    visible = [a for a in fig.axes if a.get_visible()]
    assert [a.get_ylabel() for a in visible] == ["x[0]", "u[0]", "x[1]", "u[1]", "x[2]", "u[2]"]
    title = fig._suptitle.get_text()
    assert title.startswith("chain.toml: delays structure, N = 4; box |w_k[i]| <= 1/10")
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts[0] == "closed loop: range over 20 sampled w, seed 0"
    assert "bound on this variable (U x_k + V u_k <= b, k < N)" in texts
    assert "terminal set R x_N <= z (upper; ^ lower)" in texts
    ticks = visible[0].xaxis.get_major_locator().tick_values(0, 4)
    assert np.allclose(ticks, np.round(ticks))  # integer time steps


def test_tubes_draws_into_the_callers_axes(result):
    from matplotlib.figure import Figure

    fig = Figure()
    axes = fig.subplots(6, 1)
    assert tubes(result, ax=axes, samples=5, rng=0) is fig
    assert all(a.lines for a in axes)
    with pytest.raises(qg.InvalidInputError, match="ax: expected 6 axes"):
        tubes(result, ax=axes[:2], samples=5)


def test_write_figure_refuses_unknown_suffixes_and_names_the_path(result, tmp_path):
    fig = tubes(result, samples=5, rng=0)
    target = tmp_path / "tubes.svg"
    write_figure(fig, target)
    assert target.read_text().lstrip().startswith("<?xml")
    with pytest.raises(qg.InvalidInputError, match=r"--plot: expected a picture file ending in "
                       r"\.png, \.pdf, \.svg, found '.*tubes\.gif'"):
        write_figure(fig, tmp_path / "tubes.gif")
    with pytest.raises(qg.InvalidInputError, match=r"^.*missing/tubes\.png: --plot: expected a "
                       "path in an existing directory"):
        write_figure(fig, tmp_path / "missing" / "tubes.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tubes.svg"]  # nothing partial


def test_tubes_of_an_unsolved_synthesis_is_bad_input():
    text = CHAIN.read_text().replace("z = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]",
                                     "z = [0.05, 0.05, 0.05, 0.05, 0.05, 0.05]")
    infeasible = qg.solve(qg.loads(text, source="tight.toml"), samples=5)
    with pytest.raises(qg.InvalidInputError, match="synthesis: expected a solved synthesis"):
        tubes(infeasible)
