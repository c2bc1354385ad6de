"""What the command-line tests share: the repository root as working directory (the
examples are named as in the docs, ``examples/...``) and one call of the command line."""

from __future__ import annotations

from pathlib import Path

import pytest

from qigraph.cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def at_root(monkeypatch):
    """Run each test of the importing module from the repository root."""
    monkeypatch.chdir(ROOT)


def run(capsys, *argv) -> tuple[int, str, str]:
    """``qigraph ARGV...`` in process: (exit code, stdout, stderr)."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err
