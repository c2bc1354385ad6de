"""The ``qigraph check`` command line (DESIGN.md, Command line): exit codes 0 all QI, 1 some
not QI, 2 bad input; ``--format json`` prints one object per line per file; a bad input
gets one message naming the file, the key, what was expected and what was found."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from qigraph.cli import main

from .cli import ROOT, at_root, run  # noqa: F401 (at_root: autouse)

EXAMPLE_1 = "examples/paper-example-1.toml"
FORGETTING = "examples/not-qi-forgetting.toml"
CANCELLATION = "examples/cancellation.toml"
JSON_KEYS = {"file", "qi", "method", "arithmetic", "inequalities", "violations"}


def test_qi_file_exits_0_and_lists_theorem_1(capsys):
    code, out, err = run(capsys, "check", EXAMPLE_1)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == (f"{EXAMPLE_1}: QI with respect to CB: convex design is possible "
                        "(Problem 2 is convex)")
    assert "Theorem 1's 5 inequalities:" in out
    assert "S_{2,2} Delta_1 S_{0,0} <= S_{2,0}   holds" in out
    assert "VIOLATED" not in out


def test_not_qi_file_exits_1_and_names_the_violation(capsys):
    code, out, err = run(capsys, "check", FORGETTING)
    assert code == 1 and err == ""
    assert out.startswith(f"{FORGETTING}: NOT QI with respect to CB")
    assert "S_{2,2} Delta_0 S_{1,0} <= S_{2,0}   VIOLATED" in out
    assert "(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)" in out
    assert "1 violated entry of S:" in out


def test_json_format_is_one_object_per_line_per_file(capsys):
    code, out, err = run(capsys, "check", EXAMPLE_1, FORGETTING, "--format", "json")
    assert code == 1 and err == ""
    lines = out.splitlines()
    assert len(lines) == 2
    first, second = (json.loads(line) for line in lines)
    for obj in (first, second):
        assert JSON_KEYS <= set(obj)
        assert obj["arithmetic"] == "exact" and isinstance(obj["inequalities"], int)
    assert first["file"] == EXAMPLE_1 and first["qi"] is True and first["violations"] == []
    assert second["file"] == FORGETTING and second["qi"] is False
    assert second["violations"] == [{"k": 2, "h": 2, "g": 0, "j": 0, "a": 0, "c": 1, "d": 0,
                                     "b": 2}]


@pytest.mark.parametrize("method", ["auto", "theorem", "product", "elementwise", "graph"])
def test_every_method_from_the_command_line(capsys, method):
    code, out, _ = run(capsys, "check", EXAMPLE_1, FORGETTING, "--method", method,
                       "--format", "json")
    assert code == 1
    objs = [json.loads(line) for line in out.splitlines()]
    assert [o["qi"] for o in objs] == [True, False]
    assert objs[0]["method"] == (method if method != "auto" else objs[0]["method"])
    assert objs[0]["method"] != "auto"


def test_corollary_method_on_a_sensing_file_and_on_a_blocks_file(capsys):
    code, out, _ = run(capsys, "check", "examples/sensing-chain.toml", "--method", "corollary",
                       "--format", "json")
    assert code == 0 and json.loads(out)["method"] == "corollary"
    code, out, err = run(capsys, "check", EXAMPLE_1, "--method", "corollary")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"qigraph: error: {EXAMPLE_1}: method: expected ")
    assert "found class 'blocks'" in err


def test_arithmetic_option(capsys):
    """The cancellation example: QI exactly, not QI structurally (which says what it means)."""
    assert run(capsys, "check", CANCELLATION)[0] == 0
    code, out, _ = run(capsys, "check", CANCELLATION, "--arithmetic", "structural")
    assert code == 1 and "structural arithmetic" in out and "generic plants" in out
    code, out, _ = run(capsys, "check", CANCELLATION, "--arithmetic", "numeric", "--format",
                       "json")
    obj = json.loads(out)
    assert code == 0 and obj["arithmetic"] == "numeric" and obj["tolerance"] == 1e-9


def test_bad_input_wins_over_not_qi_and_good_files_are_still_reported(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\n")
    code, out, err = run(capsys, "check", FORGETTING, str(bad), EXAMPLE_1, "--format", "json")
    assert code == 2
    assert [json.loads(line)["file"] for line in out.splitlines()] == [FORGETTING, EXAMPLE_1]
    assert err.count("\n") == 1 and str(bad) in err
    code, _, _ = run(capsys, "check", str(bad), FORGETTING)
    assert code == 2


def test_usage_errors_exit_2(capsys):
    for argv in (["check"], ["check", EXAMPLE_1, "--method", "nope"],
                 ["check", EXAMPLE_1, "--arithmetic", "float"], ["frobnicate"], []):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2
        assert "usage:" in capsys.readouterr().err


def test_python_m_qigraph_entry_point():
    """One real process: ``python -m qigraph check`` runs the command line."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "qigraph", "check", EXAMPLE_1], cwd=ROOT,
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"{EXAMPLE_1}: QI with respect to CB")
    assert proc.stderr == ""


def test_a_reader_closing_the_pipe_early_ends_the_run_quietly():
    """``qigraph check ... | head -n 1``: no BrokenPipeError traceback, exit 141."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    files = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "examples").glob("*.toml"))
    with subprocess.Popen([sys.executable, "-m", "qigraph", "check", *files * 100], cwd=ROOT,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env) as proc:
        proc.stdout.readline()
        proc.stdout.close()
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=120) == 141
    assert "Traceback" not in err and err == ""

# -- one table of bad inputs -------------------------------------------------------------------

PLANT = """[plant]
A = [[0, 1], [0, 0]]
B = [[0], [1]]
C = [[1, 0], [0, 1]]
"""
BLOCKS = """[structure]
type = "blocks"
horizon = 2

[[structure.blocks]]
k = 0
j = 0
S = [[1, 0]]
"""
GOOD = PLANT + "\n" + BLOCKS


def plant_with(line_from: str, line_to: str) -> str:
    assert line_from in GOOD
    return GOOD.replace(line_from, line_to)


def structure(body: str) -> str:
    return PLANT + "\n[structure]\n" + body


JSON_GOOD = {"plant": {"A": [[0, 1], [0, 0]], "B": [[0], [1]]},
             "structure": {"type": "sensing", "horizon": 2, "S": [[1, 0]]}}

BAD_INPUTS = [
    # (name, file name, content, substrings the message must contain besides the file name)
    ("A not square", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [[0, 1]]"),
     ["plant.A", "expected a square matrix", "found shape (1, 2)"]),
    ("A ragged", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [[0, 1], [0]]"),
     ["plant.A", "expected rows of equal length", "found row lengths [1, 2]"]),
    ("A not a matrix", "f.toml", plant_with("A = [[0, 1], [0, 0]]", 'A = "identity"'),
     ["plant.A", "expected a matrix", "found str"]),
    ("B rows", "f.toml", plant_with("B = [[0], [1]]", "B = [[0]]"),
     ["plant.B", "expected 2 rows", "found 1 rows"]),
    ("C columns", "f.toml", plant_with("C = [[1, 0], [0, 1]]", "C = [[1], [0]]"),
     ["plant.C", "expected 2 columns", "found 1 columns"]),
    ("D rows", "f.toml", plant_with("C = [[1, 0], [0, 1]]", "C = [[1, 0], [0, 1]]\nD = [[1, 0]]"),
     ["plant.D", "expected 2 rows", "found 1 rows"]),
    ("H shape", "f.toml", plant_with("C = [[1, 0], [0, 1]]", "C = [[1, 0], [0, 1]]\nH = [[0, 0]]"),
     ["plant.H", "expected 2 rows", "found 1 rows"]),
    ("S non-binary", "f.toml", plant_with("S = [[1, 0]]", "S = [[2, 0]]"),
     ["structure.blocks[0].S[0][0]", "expected 0 or 1", "found 2"]),
    ("S fractional", "f.toml", plant_with("S = [[1, 0]]", "S = [[0.5, 0]]"),
     ["structure.blocks[0].S[0][0]", "expected 0 or 1", "found 0.5"]),
    ("S shape", "f.toml", plant_with("S = [[1, 0]]", "S = [[1]]"),
     ["structure.blocks[0].S", "expected shape (1, 2)", "found shape (1, 1)"]),
    ("S boolean", "f.toml", plant_with("S = [[1, 0]]", "S = [[true, 0]]"),
     ["structure.blocks[0].S[0][0]", "expected 0 or 1", "found True"]),
    ("j > k", "f.toml", plant_with("k = 0\nj = 0", "k = 0\nj = 1"),
     ["structure.blocks[0]", "expected j <= k (causality)", "found k = 0, j = 1"]),
    ("block outside horizon", "f.toml", plant_with("k = 0\nj = 0", "k = 2\nj = 0"),
     ["structure.blocks[0]", "expected 0 <= j <= k <= 1 (horizon 2)", "found k = 2, j = 0"]),
    ("block index not integer", "f.toml", plant_with("k = 0\nj = 0", "k = 1.0\nj = 0"),
     ["structure.blocks[0].k", "expected an integer", "found 1"]),
    ("duplicate block", "f.toml", GOOD + "\n[[structure.blocks]]\nk = 0\nj = 0\nS = [[0, 1]]\n",
     ["structure.blocks[1]", "expected each block (k, j) listed once", "found block (0, 0) again"]),
    ("block missing S", "f.toml", plant_with("S = [[1, 0]]\n", ""),
     ["structure.blocks[0].S", "expected a value", "found nothing (missing)"]),
    ("blocks not an array", "f.toml", structure('type = "blocks"\nhorizon = 2\nblocks = 3\n'),
     ["structure.blocks", "expected an array of tables", "found int"]),
    ("NaN in TOML", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [[nan, 1], [0, 0]]"),
     ["plant.A[0][0]", "expected a finite number", "found nan"]),
    ("NaN in JSON", "f.json", json.dumps(JSON_GOOD).replace('"A": [[0, 1]', '"A": [[NaN, 1]'),
     ["plant.A[0][0]", "expected a finite number", "found NaN"]),
    ("inf in TOML", "f.toml", plant_with("B = [[0], [1]]", "B = [[inf], [1]]"),
     ["plant.B[0][0]", "expected a finite number", "found inf"]),
    ("-inf in JSON", "f.json", json.dumps(JSON_GOOD).replace('"B": [[0]', '"B": [[-Infinity]'),
     ["plant.B[0][0]", "expected a finite number", "found -Infinity"]),
    ("boolean in plant", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [[true, 1], [0, 0]]"),
     ["plant.A[0][0]", "expected a number", "found boolean True"]),
    ("boolean in JSON plant", "f.json", json.dumps(JSON_GOOD).replace('"B": [[0]', '"B": [[false]'),
     ["plant.B[0][0]", "expected a number", "found boolean False"]),
    ("bad rational string", "f.toml",
     plant_with("A = [[0, 1], [0, 0]]", 'A = [["1/x", 1], [0, 0]]'),
     ["plant.A[0][0]", 'expected a number or an exact rational string such as "1/3"',
      "found '1/x'"]),
    ("zero denominator", "f.toml", plant_with("A = [[0, 1], [0, 0]]", 'A = [["1/0", 1], [0, 0]]'),
     ["plant.A[0][0]", "expected a nonzero denominator", "found '1/0'"]),
    ("unknown top-level key", "f.toml", GOOD + "\n[control2]\nx = 1\n",
     ["control2", "expected one of the keys plant, structure", "found unknown key 'control2'"]),
    ("unknown plant key", "f.toml", plant_with("B = [[0], [1]]", "B = [[0], [1]]\nE = [[1]]"),
     ["plant.E", "expected one of the keys A, B, C, D, H", "found unknown key 'E'"]),
    ("unknown structure key", "f.toml", plant_with("horizon = 2", "horizon = 2\nS = [[1, 0]]"),
     ["structure.S", "expected one of the keys", "found unknown key 'S'"]),
    ("unknown structure type", "f.toml", plant_with('type = "blocks"', 'type = "ring"'),
     ["structure.type", "expected one of blocks, sensing", "found 'ring'"]),
    ("structure type not a string", "f.toml", plant_with('type = "blocks"', 'type = ["blocks"]'),
     ["structure.type", "expected one of blocks", "found ['blocks']"]),
    ("structure type missing", "f.toml", plant_with('type = "blocks"\n', ""),
     ["structure.type", "expected one of blocks", "found no type"]),
    ("missing structure", "f.toml", PLANT,
     ["structure", "expected a value", "found nothing (missing)"]),
    ("missing plant.B", "f.toml", plant_with("B = [[0], [1]]\n", ""),
     ["plant.B", "expected a value", "found nothing (missing)"]),
    ("plant not a table", "f.json", json.dumps({**JSON_GOOD, "plant": [[0]]}),
     ["plant", "expected a table", "found list"]),
    ("horizon 0", "f.toml", plant_with("horizon = 2", "horizon = 0"),
     ["structure.horizon", "expected an integer >= 1", "found 0"]),
    ("horizon -1", "f.toml", plant_with("horizon = 2", "horizon = -1"),
     ["structure.horizon", "expected an integer >= 1", "found -1"]),
    ("horizon string", "f.toml", plant_with("horizon = 2", 'horizon = "3"'),
     ["structure.horizon", "expected an integer >= 1", "found '3'"]),
    ("horizon 2.5", "f.toml", plant_with("horizon = 2", "horizon = 2.5"),
     ["structure.horizon", "expected an integer >= 1", "found 2.5"]),
    ("horizon true", "f.json", json.dumps(JSON_GOOD).replace('"horizon": 2', '"horizon": true'),
     ["structure.horizon", "expected an integer >= 1", "found True"]),
    ("horizon beyond the cap", "f.toml", plant_with("horizon = 2", "horizon = 1000000000"),
     ["structure.horizon", "expected an integer <= 1000000 (qigraph.limits.MAX_HORIZON)",
      "found 1000000000"]),
    ("horizon beyond memory", "f.toml", plant_with("horizon = 2", "horizon = 100000"),
     ["structure.horizon", "stacked S has at most 4294967296 entries",
      "found 100000 (S would be"]),
    ("horizon missing", "f.toml", plant_with("horizon = 2\n", ""),
     ["structure.horizon", "expected a value", "found nothing (missing)"]),
    ("delays negative", "f.toml", structure('type = "delays"\nhorizon = 2\ndelays = [[-1, 0]]\n'),
     ["structure.delays[0][0]", 'expected an integer >= 0 or "inf"', "found -1"]),
    ("delays non-integer", "f.toml",
     structure('type = "delays"\nhorizon = 2\ndelays = [[1.5, 0]]\n'),
     ["structure.delays[0][0]", 'expected an integer >= 0 or "inf"', "found 1.5"]),
    ("delays word", "f.toml", structure('type = "delays"\nhorizon = 2\ndelays = [["never", 0]]\n'),
     ["structure.delays[0][0]", 'expected an integer >= 0 or "inf"', "found 'never'"]),
    ("delays shape", "f.toml", structure('type = "delays"\nhorizon = 2\ndelays = [[0]]\n'),
     ["structure.delays", "expected shape (1, 2)", "found 1 rows of lengths [1]"]),
    ("time-varying delays count", "f.toml",
     structure('type = "time-varying-delays"\nhorizon = 2\ndelays = [[[0, 0]]]\n'),
     ["structure.delays", "expected a list of 2 delay matrices (one per k)", "found a list of 1"]),
    ("time-varying delays shape", "f.toml",
     structure('type = "time-varying-delays"\nhorizon = 2\ndelays = [[[0, 0]], [[0]]]\n'),
     ["structure.delays[1]", "expected shape (1, 2)", "found 1 rows of lengths [1]"]),
    ("Z shape", "f.toml",
     structure('type = "sensing-communication"\nhorizon = 2\nS = [[1, 0]]\nZ = [[1, 0], [0, 1]]\n'),
     ["structure.Z", "expected shape (1, 1) (inputs x inputs)", "found shape (2, 2)"]),
    ("Z non-binary", "f.toml",
     structure('type = "sensing-communication"\nhorizon = 2\nS = [[1, 0]]\nZ = [[3]]\n'),
     ["structure.Z[0][0]", "expected 0 or 1", "found 3"]),
    ("sensing S shape", "f.toml", structure('type = "sensing"\nhorizon = 2\nS = [[1], [0]]\n'),
     ["structure.S", "expected shape (1, 2)", "found shape (2, 1)"]),
    ("event out of range", "f.toml",
     structure('type = "events"\nhorizon = 2\nmeasure = [[0, 5, 0]]\n'),
     ["structure.measure[0]", "expected (k, a, b) with", "found [0, 5, 0]"]),
    ("events not an array", "f.toml", structure('type = "events"\nhorizon = 2\nforget = 3\n'),
     ["structure.forget", "expected an array of events", "found int"]),
    ("invalid TOML", "f.toml", "[plant\nA = 1\n", ["file", "expected valid TOML", "found"]),
    ("invalid JSON", "f.json", '{"plant": {"A": [[0]]', ["file", "expected valid JSON", "found"]),
    ("JSON not an object", "f.json", "[1, 2]",
     ["file", "expected a table at the top level", "found list"]),
    ("undecodable bytes", "f.toml", b"\xff\xfe[plant]\n",
     ["file", "expected UTF-8 text", "found undecodable bytes"]),
    ("nonexistent file", "missing.toml", None,
     ["file", "expected a readable file", "found No such file or directory"]),
    ("directory", "folder.toml", "<directory>", ["file", "expected a readable file", "found"]),
    ("huge exponent in TOML", "f.toml", plant_with("A = [[0, 1], [0, 0]]",
                                                    "A = [[0, 1e-100000000], [0, 0]]"),
     ["plant.A[0][1]", "exponent of at most 4300", "found 1e-100000000"]),
    ("huge exponent in a string", "f.toml", plant_with("A = [[0, 1], [0, 0]]",
                                                       'A = [[0, "1e99999999"], [0, 0]]'),
     ["plant.A[0][1]", "exponent of at most 4300", "found '1e99999999'"]),
    ("huge exponent in JSON", "f.json",
     json.dumps(JSON_GOOD).replace('"A": [[0, 1]', '"A": [[0, 1e-100000000]'),
     ["plant.A[0][1]", "exponent of at most 4300"]),
    ("5000-digit integer", "f.json",
     json.dumps(JSON_GOOD).replace('"A": [[0, 1]', '"A": [[0, ' + "7" * 5000 + "]"),
     ["file", "expected valid JSON of readable size", "found an integer of more than"]),
    ("5000-digit integer in TOML", "f.toml",
     plant_with("A = [[0, 1], [0, 0]]", "A = [[0, " + "7" * 5000 + "], [0, 0]]"),
     ["file", "expected valid TOML of readable size", "found an integer of more than"]),
    ("JSON key repeated", "f.json",
     json.dumps(JSON_GOOD).replace('"B": [[0], [1]]', '"B": [[0], [1]], "B": [[1], [1]]'),
     ["B", "expected each key once in its object", "found the key again"]),
    ("JSON nested too deeply", "f.json", '{"plant": ' + "[" * 100000 + "]" * 100000 + "}",
     ["file", "of readable size", "found arrays or tables nested too deeply"]),
]


@pytest.mark.parametrize("name, filename, content, expected", BAD_INPUTS,
                         ids=[row[0] for row in BAD_INPUTS])
def test_bad_input_exits_2_with_one_clear_message(capsys, tmp_path, name, filename, content,
                                                  expected):
    path = tmp_path / filename
    if content == "<directory>":
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content, encoding="utf-8")
    for fmt in ("text", "json"):
        code, out, err = run(capsys, "check", str(path), "--format", fmt)
        assert code == 2, (name, out, err)
        assert out == ""
        assert "Traceback" not in err
        lines = err.splitlines()
        assert len(lines) == 1, err
        message = lines[0]
        assert message.startswith(f"qigraph: error: {path}: "), message
        assert "expected" in message and "found" in message, message
        for part in expected:
            assert part in message, (part, message)


def test_the_good_file_of_the_table_is_good(capsys, tmp_path):
    """The bad inputs above are one edit away from valid files."""
    for name, text in (("good.toml", GOOD), ("good.json", json.dumps(JSON_GOOD)),
                       ("sc.toml", structure('type = "sensing-communication"\nhorizon = 2\n'
                                             'S = [[1, 0]]\nZ = [[1]]\n')),
                       ("tv.toml", structure('type = "time-varying-delays"\nhorizon = 2\n'
                                             'delays = [[[0, 0]], [[0, "inf"]]]\n'))):
        (tmp_path / name).write_text(text)
        code, out, err = run(capsys, "check", str(tmp_path / name))
        assert code in (0, 1) and err == "", (name, err)
