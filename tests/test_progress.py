"""``qigraph.progress``: a bar on standard error only when asked for, labelled by the step
under way; ``python -m proofs`` shows one on a terminal and none when piped or quiet; and
deciding QI needs neither the solver stack nor matplotlib (the light install of the
quickstart)."""

from __future__ import annotations

import io

import proofs.__main__ as proofs_main
from qigraph.progress import Tick, bar, wanted


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_bar_draws_on_standard_error_only_when_enabled(capsys):
    with bar(total=2, desc="work", enabled=False) as tick:
        tick(1)
        tick.describe("step 2")
        tick(1)
    assert capsys.readouterr() == ("", "")
    with bar(total=2, desc="work", enabled=True, unit="step") as tick:
        assert isinstance(tick, Tick)
        tick.describe("step 1")
        tick(2)
    out, err = capsys.readouterr()
    assert out == "" and "work" in err  # the label it started with; leave=False erases it at the end


def test_wanted_needs_a_terminal_and_no_quiet():
    assert wanted(stream=Terminal()) and not wanted(stream=Terminal(), quiet=True)
    assert not wanted(stream=io.StringIO())


def test_proofs_show_a_bar_on_a_terminal_and_none_when_quiet(capsys, monkeypatch):
    monkeypatch.setattr(proofs_main.sys, "stderr", Terminal())
    seen = []
    real = proofs_main.bar

    def spy(**kwargs):
        seen.append(kwargs["enabled"])
        return real(**{**kwargs, "enabled": False})

    monkeypatch.setattr(proofs_main, "bar", spy)
    assert proofs_main.main(["--quick", "example1"]) == 0
    assert proofs_main.main(["--quick", "--quiet", "example1"]) == 0
    assert seen == [True, False]
    assert "1 of 1 passed (quick profile" in capsys.readouterr().out


def test_deciding_qi_imports_neither_the_solver_stack_nor_matplotlib():
    """What docs/quickstart.rst promises to a light install (``--no-deps`` plus the core)."""
    import subprocess
    import sys

    from tests.cli import ROOT

    code = ("import sys, qigraph as qg; from qigraph.cli import main; "
            "p = qg.load('examples/not-qi-forgetting.toml'); qg.check(p.plant, p.structure); "
            "qg.explain(p.plant, p.structure); qg.certify(p.plant, p.structure); "
            "print(sorted(m for m in ('cvxpy', 'clarabel', 'matplotlib') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.stdout == "[]\n", done.stderr
