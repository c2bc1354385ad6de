"""A structure class shipped by a separate package, through the entry-point group
``qigraph.classes``: it loads from a problem file, checks, round-trips, and a broken
plug-in warns without breaking qigraph.

The package is a directory on ``PYTHONPATH`` with a ``.dist-info`` folder, which is all
:mod:`importlib.metadata` needs to find an installed distribution; each run is a fresh
process, since the registry loads entry points once per process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

PLUGIN = '''
import qigraph as qg


def ring(*, horizon, inputs, outputs, radius):
    """Input a measures the outputs b within ring distance `radius` of it, always."""
    S = [[int(min(abs(a - b), outputs - abs(a - b)) <= radius) for b in range(outputs)]
         for a in range(inputs)]
    return qg.sensing(S, horizon=horizon)


def register():
    qg.register_class("ring", ring, summary="outputs within ring distance radius")
'''

BROKEN = '''
def register():
    raise RuntimeError("this plug-in is broken")
'''

PROBLEM = '''
[plant]
A = [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
B = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]

[structure]
type = "ring"
horizon = 4
radius = {radius}
'''


def _install(root: Path, name: str, module: str, source: str) -> None:
    (root / f"{module}.py").write_text(source)
    info = root / f"{name.replace('-', '_')}-1.0.dist-info"  # the wheel's spelling
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        f"[qigraph.classes]\n{name} = {module}:register\n")


def _run(root: Path, *argv: str, code: str | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(root), *filter(None, [os.environ.get("PYTHONPATH")])])}
    command = [sys.executable, "-c", code] if code else [sys.executable, "-m", "qigraph",
                                                           *argv]
    return subprocess.run(command, capture_output=True, text=True, env=env, cwd=root,
                          timeout=120)


@pytest.fixture()
def plugin(tmp_path: Path) -> Path:
    _install(tmp_path, "qigraph-ring", "qigraph_ring", PLUGIN)
    for radius in (0, 1):
        (tmp_path / f"ring{radius}.toml").write_text(PROBLEM.format(radius=radius))
    return tmp_path


def test_a_plugin_class_loads_checks_and_round_trips(plugin: Path):
    # On the cycle x0 -> x2 -> x1 -> x0 (A^T), every input moves every output within two
    # steps: only the full ring (radius 1 on three nodes) is QI.
    out = _run(plugin, "check", "ring0.toml", "ring1.toml", "--format", "json")
    assert out.returncode == 1, out.stderr
    lines = [json.loads(line) for line in out.stdout.splitlines()]
    assert [r["qi"] for r in lines] == [False, True]
    theorem = _run(plugin, "check", "ring0.toml", "--method", "theorem", "--format", "json")
    assert json.loads(theorem.stdout)["violated_entries"] == lines[0]["violated_entries"]
    code = textwrap.dedent('''
        import numpy as np, qigraph as qg
        problem = qg.load("ring1.toml")
        assert problem.structure.kind == "ring", problem.structure.kind
        tree = problem.to_dict()["structure"]
        assert tree == {"type": "ring", "horizon": 4, "radius": 1}, tree
        again = qg.loads(qg.dumps(problem), format="toml")
        assert np.array_equal(again.structure.stacked(), problem.structure.stacked())
        assert "ring" in qg.classes.class_names()
        print("ok")
    ''')
    done = _run(plugin, code=code)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr


def test_a_broken_plugin_warns_and_the_rest_works(plugin: Path):
    _install(plugin, "qigraph-broken", "qigraph_broken", BROKEN)
    out = _run(plugin, "check", "ring1.toml")
    assert out.returncode == 0, out.stderr
    assert "qigraph-broken" in out.stderr and "this plug-in is broken" in out.stderr
    assert "Traceback" not in out.stderr


def test_an_unknown_type_names_the_registered_classes(plugin: Path):
    (plugin / "other.toml").write_text(PROBLEM.format(radius=1).replace('"ring"', '"rung"'))
    out = _run(plugin, "check", "other.toml")
    assert out.returncode == 2 and len(out.stderr.splitlines()) == 1, out.stderr
    assert "structure.type" in out.stderr and "ring" in out.stderr and "'rung'" in out.stderr
