"""Reading a QIReport: ``str(report)`` is the command line's text (one formatter), a short
``repr`` whatever the number of violations, ``_repr_html_`` for notebooks, and
``to_latex``/``check --format latex`` that compile (pdflatex, where installed) and whose
environments balance."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

import qigraph as qg
from tests.cli import ROOT, at_root, run  # noqa: F401 - at_root runs the tests at the root
from tests.test_plot import chain

FORGETTING = "examples/not-qi-forgetting.toml"
EXAMPLE_1 = "examples/paper-example-1.toml"


@pytest.fixture(scope="module")
def big():
    plant, st = chain(20, 40)
    return plant, st, qg.check(plant, st)


@pytest.mark.parametrize("path", [FORGETTING, EXAMPLE_1, "examples/sensing-chain.toml"])
def test_str_is_the_command_lines_text(capsys, path):
    problem = qg.load(ROOT / path)
    report = qg.check(problem.plant, problem.structure)
    code, out, _ = run(capsys, "check", path)
    assert out == report.text(source=path, plant=problem.plant,
                              structure=problem.structure) + "\n"
    listing = re.compile(r"^  Theorem 1's .*:$|^    S_\{.*   (holds|VIOLATED)$")
    without = [line for line in out.splitlines() if not listing.match(line)]
    assert str(report).splitlines() == [without[0].removeprefix(f"{path}: "), *without[1:]]


def test_repr_is_short_with_a_thousand_violations(big):
    _, _, report = big
    assert len(report.violations) == 1000
    assert repr(report) == ("QIReport(qi=False, method='corollary', arithmetic='exact', "
                            f"inequalities={report.inequalities}, "
                            f"examined={report.examined}, violated_entries=1313, "
                            "violations=<1000 listed>)")
    assert len(str(report).splitlines()) == 3 + 2 * 20  # the first 20 spelled out


def test_html_names_the_verdict_escapes_and_caps_the_table(big):
    _, _, report = big
    page = report._repr_html_()
    assert page.count("<tr>") == 1 + 20 and "and 1293 more violated entries" in page
    assert "<=" not in page and "&lt;=" in page
    problem = qg.load(ROOT / EXAMPLE_1)
    ok = qg.check(problem.plant, problem.structure)._repr_html_()
    assert "QI with respect to CB" in ok and "<table>" not in ok


def _balanced(tex: str) -> None:
    stack = []
    for kind, name in re.findall(r"\\(begin|end)\{([^}]*)\}", tex):
        if kind == "begin":
            stack.append(name)
        else:
            assert stack and stack.pop() == name, tex
    assert not stack
    body = re.sub(r"\\[{}$&#%_]", "", tex)
    assert body.count("{") == body.count("}") and body.count("$") % 2 == 0


def test_latex_lists_every_inequality_when_few_and_boxes_the_violated_entry():
    problem = qg.load(ROOT / FORGETTING)
    report = qg.check(problem.plant, problem.structure)
    tex = report.to_latex(problem.plant, problem.structure, source="a_b&c.toml")
    _balanced(tex)
    assert tex.splitlines()[0].endswith("for a_b&c.toml; needs amsmath; indices from 0")
    rows = [line for line in tex.splitlines() if "&\\le" in line]
    assert len(rows) == 5 and sum("violated" in r for r in rows) == 1
    assert tex.count("\\boxed{0}") == report.violated_entries == 1
    assert "S_{2,0} = \\begin{bmatrix} 1 & 1 & \\boxed{0} \\\\ 0 & 0 & 1 \\end{bmatrix}" in tex


def test_latex_of_a_big_structure_states_the_counts_and_lists_only_violations(big):
    plant, st, report = big
    tex = report.to_latex(plant, st, max_listed=7)
    _balanced(tex)
    assert ("Theorem 1 has 111,930 block inequalities; 1,313 entries of $\\mathbf S$ are "
            "violated; the 1,000 violations listed name") in tex
    rows = [line for line in tex.splitlines() if "&\\le" in line]
    assert len(rows) == 7 and all("violated: " in r for r in rows)
    assert tex.count("\\begin{bmatrix}") == 6 and "\\setcounter{MaxMatrixCols}{20}" in tex
    with pytest.raises(qg.InvalidInputError, match="max_listed: expected an integer >= 1"):
        report.to_latex(plant, st, max_listed=0)


def test_check_format_latex_prints_to_latex(capsys):
    problem = qg.load(ROOT / FORGETTING)
    code, out, err = run(capsys, "check", FORGETTING, "--format", "latex")
    report = qg.check(problem.plant, problem.structure)
    assert (code, err) == (1, "")
    assert out == report.to_latex(problem.plant, problem.structure, source=FORGETTING) + "\n"


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="no pdflatex")
def test_latex_compiles(tmp_path, big):
    plant, st, report = big
    problem = qg.load(ROOT / FORGETTING)
    qi = qg.load(ROOT / EXAMPLE_1)
    parts = [qg.check(p.plant, p.structure).to_latex(p.plant, p.structure, source=name)
             for p, name in ((problem, "x_1%.toml"), (qi, "paper & co.toml"))]
    parts.append(report.to_latex(plant, st))
    (tmp_path / "t.tex").write_text("\\documentclass{article}\n\\usepackage{amsmath}\n"
                                    "\\begin{document}\n" + "\n".join(parts)
                                    + "\n\\end{document}\n")
    done = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "t.tex"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-2000:]


def test_explanation_repr_is_short_and_str_is_its_text(big):
    plant, st, _ = big
    why = qg.explain(plant, st)
    assert repr(why) == (f"Explanation(qi=False, method='product', arithmetic='exact', "
                         f"violated_entries=1313, added={len(why.additions)})")
    assert str(why) == why.text()
