"""The documentation builds without warnings, and what it shows is real.

* ``sphinx-build -W --keep-going -b html docs <tmp>`` succeeds (numpydoc docstrings
  included);
* the ``>>>`` examples of every ``docs/*.rst`` page run (``doctest.testfile``, from
  the repository root so that ``examples/...`` paths resolve);
* every ``.. code-block:: console`` transcript is re-run: each ``$ command`` line is
  executed in one bash session per block, from the repository root, and its output
  (standard output and standard error together) must equal the lines shown under it.
  Instructions that are not transcripts use ``.. code-block:: bash`` and are not run;
* ``docs/api.rst`` documents every name of ``qigraph.__all__``.
"""

from __future__ import annotations

import doctest
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import qigraph

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.rst"))


def test_docs_build_without_warnings(tmp_path):
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
           "-d", str(tmp_path / "doctrees"), str(DOCS), str(tmp_path / "html")]
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, (
        f"sphinx-build failed (exit {run.returncode}):\n{run.stderr}\n{run.stdout}")
    assert (tmp_path / "html" / "index.html").exists()


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_page_doctests(page, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = doctest.testfile(
        str(page), module_relative=False, report=True, verbose=False,
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"


def console_blocks(text: str) -> list[tuple[int, list[tuple[str, list[str]]]]]:
    """``(line number, [(command, expected output lines), ...])`` per console block."""
    lines = text.splitlines()
    blocks = []
    i = 0
    while i < len(lines):
        if lines[i].strip() == ".. code-block:: console":
            start = i + 1
            i += 1
            while i < len(lines) and not lines[i].strip():
                i += 1
            indent = len(lines[i]) - len(lines[i].lstrip())
            body = []
            while i < len(lines) and (not lines[i].strip() or
                                      len(lines[i]) - len(lines[i].lstrip()) >= indent):
                body.append(lines[i][indent:])
                i += 1
            while body and not body[-1].strip():
                body.pop()
            steps: list[tuple[str, list[str]]] = []
            for line in body:
                if line.startswith("$ "):
                    steps.append((line[2:], []))
                else:
                    assert steps, f"line {start}: output before the first '$ ' command"
                    steps[-1][1].append(line)
            blocks.append((start, steps))
        else:
            i += 1
    return blocks


TRANSCRIPTS = [(page, start, steps) for page in PAGES
               for start, steps in console_blocks(page.read_text(encoding="utf-8"))]


@pytest.mark.parametrize("page, start, steps", TRANSCRIPTS,
                         ids=[f"{p.name}:{s}" for p, s, _ in TRANSCRIPTS])
def test_console_transcripts(page, start, steps):
    marker = "@@qigraph-docs-step@@"
    # Print the marker before each command without clobbering $? (for `echo $?`).
    script = "".join(f"rc=$?\necho {marker}\n(exit $rc)\n{command}\n" for command, _ in steps)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}"
               f"{os.environ.get('PATH', '')}", COLUMNS="80", LC_ALL="C")
    run = subprocess.run(["bash", "-c", script], cwd=ROOT, env=env, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
    outputs = run.stdout.split(marker + "\n")[1:]
    assert len(outputs) == len(steps), run.stdout
    for (command, expected), got in zip(steps, outputs, strict=True):
        assert got.splitlines() == expected, (
            f"{page.name}, block at line {start}: `{command}` printed\n{got}")


def test_api_page_documents_all_public_names():
    text = (DOCS / "api.rst").read_text(encoding="utf-8")
    documented = set(re.findall(r"^\.\. auto(?:class|function|data|exception):: qigraph\.(\w+)$",
                                text, flags=re.M))
    assert set(qigraph.__all__) <= documented, sorted(set(qigraph.__all__) - documented)
