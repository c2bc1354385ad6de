"""Fuzzing the reader and the command line with mutated example files: whatever the file,
``qigraph check`` exits 0, 1 or 2, never with a traceback or an internal error, and the
``theorem``, ``auto`` and ``graph`` methods agree wherever the file loads.

Each example is one of the problem files in ``examples/`` (as its exact tree,
:meth:`qigraph.Problem.to_dict`), mutated at one to three places: a value replaced by
another from a pool of hostile values (wrong types, huge and tiny numbers, float literals
beyond range, exponents of 4301 digits), a key deleted or added, an array emptied or
wrapped, a number moved by one.  The file is written as JSON and, when TOML can hold it,
as TOML.  Counts: ``examples(60)`` per run (``QIGRAPH_EXAMPLES_SCALE`` multiplies them;
docs/reliability.rst gives the figures of a long run).
"""

from __future__ import annotations

import json
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph import io
from qigraph.cli import main

from .strategies import examples

ROOT = Path(__file__).resolve().parents[1]
TREES = [qg.load(path).to_dict() for path in sorted((ROOT / "examples").glob("*.toml"))]
RAW = "\ue000raw:"
"""A string value written into the JSON text as it is, unquoted (a number literal JSON
can hold but Python cannot, such as 1e4300)."""

HOSTILE = [None, True, False, -1, 0, 1, 2, 3, 10 ** 30, -(10 ** 400), 0.5, "1/3", "1/0", "x", "",
           "inf", "-2.5e-3", "1e4300", "1e4301", [], [[]], [[1]], [[0, 1], [1]], [1, 2], {},
           {"k": 0}, RAW + "1e4300", RAW + "-1e-4301", RAW + "1e400", RAW + "0.0",
           RAW + "1" + "0" * 5000]


def _paths(tree, prefix=()):
    yield prefix
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(tree, list):
        for i, value in enumerate(tree[:4]):
            yield from _paths(value, (*prefix, i))


def _get(tree, path):
    for key in path:
        tree = tree[key]
    return tree


def _hostile():
    return st.sampled_from(HOSTILE).map(lambda v: json.loads(json.dumps(v)))  # a fresh copy


@st.composite
def mutated(draw):
    tree = json.loads(json.dumps(draw(st.sampled_from(TREES))))
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(tree) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _get(tree, path[:-1]), path[-1]
        op = draw(st.sampled_from(["replace", "delete", "add", "wrap", "bump", "empty"]))
        value = parent[key]
        if op == "replace":
            parent[key] = draw(_hostile())
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(value, dict):
            value[draw(st.sampled_from(["E", "type", "horizon", "S", "extra"]))] = draw(
                _hostile())
        elif op == "wrap":
            parent[key] = [value]
        elif op == "bump" and isinstance(value, int) and not isinstance(value, bool):
            parent[key] = value + draw(st.sampled_from([-1, 1, 2]))
        elif op == "empty" and isinstance(value, list | dict):
            parent[key] = type(value)()
    return tree


def _json_text(tree) -> str:
    text = json.dumps(tree)
    return text.replace(f'"{RAW}', "").replace('_RAW_END"', "") if RAW in text else text


def _raw(tree):
    """Mark the raw values so that :func:`_json_text` can unquote them."""
    if isinstance(tree, dict):
        return {k: _raw(v) for k, v in tree.items()}
    if isinstance(tree, list):
        return [_raw(v) for v in tree]
    if isinstance(tree, str) and tree.startswith(RAW):
        return tree + "_RAW_END"
    return tree


def _check(path: Path, method: str, capsys) -> tuple[int, str]:
    try:
        code = main(["check", str(path), "--method", method, "--format", "json"])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "internal error" not in err, err
    assert code in (0, 1, 2), (code, err)
    if code == 2:
        assert out == "" and len(err.splitlines()) == 1 and err.startswith("qigraph: error: ")
        return code, ""
    assert err == ""
    return code, json.loads(out)["qi"]


@settings(max_examples=examples(60), suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                            HealthCheck.too_slow])
@given(tree=mutated())
def test_a_mutated_file_gives_a_verdict_or_one_clear_error(tmp_path_factory, capsys, tree):
    folder = tmp_path_factory.mktemp("fuzz")
    files = [folder / "f.json"]
    files[0].write_text(_json_text(_raw(tree)), encoding="utf-8")
    plain = json.loads(json.dumps(tree))
    if "null" not in json.dumps(plain) and RAW not in json.dumps(plain) and all(
            isinstance(v, dict) for v in plain.values()):
        try:
            text = io._toml(plain)
        except TypeError:  # a value TOML cannot hold (a table inside an array of arrays)
            text = None
        if text is not None:
            files.append(folder / "f.toml")
            files[1].write_text(text, encoding="utf-8")
    for path in files:
        outcomes = {method: _check(path, method, capsys) for method in ("theorem", "auto", "graph")}
        codes = {code for code, _ in outcomes.values()}
        assert len(codes) == 1 or codes <= {0, 1}, outcomes
        verdicts = {qi for code, qi in outcomes.values() if code != 2}
        assert len(verdicts) <= 1, outcomes
