"""Every bad input in one table (issue: a crash is never a verdict): a file's text, or a
command line, and the status and the one-line message it must give.

Each row runs the command line in process.  A bad input exits 2 with exactly one line on
standard error, ``qigraph: error: <file or command>: <key>: expected ..., found ...``, and
nothing on standard output; never a traceback.  The file rows run ``qigraph check`` in
both output formats; the command-line rows run what they say.
"""

from __future__ import annotations

import json

import pytest

import qigraph.limits
from qigraph.cli import main

from .cli import at_root  # noqa: F401 (at_root: autouse)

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

FILE_ROWS = [
    # (name, file name, content, substrings the message must contain besides the file name)
    ("A not square", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [[0, 1]]"),
     ["plant.A", "expected a square matrix", "found shape (1, 2)"]),
    ("A ragged", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [[0, 1], [0]]"),
     ["plant.A", "expected rows of equal length", "found row lengths [1, 2]"]),
    ("A not a matrix", "f.toml", plant_with("A = [[0, 1], [0, 0]]", 'A = "identity"'),
     ["plant.A", "expected a matrix", "found str"]),
    ("B rows", "f.toml", plant_with("B = [[0], [1]]", "B = [[0]]"),
     ["plant.B", "expected 2 rows", "found 1 rows"]),
    ("A list longer than the horizon", "f.toml",
     plant_with("A = [[0, 1], [0, 0]]", "A = [[[0, 1], [0, 0]], [[0, 1], [0, 0]], [[1, 1], [0, 0]]]"),
     ["plant.A", "expected a list of 2 matrices, one per time k = 0..1 (the structure's horizon "
      "2)", "found 3 matrices"]),
    ("B list shorter than A's", "f.toml",
     plant_with("B = [[0], [1]]", "B = [[[0], [1]]]").replace(
         "A = [[0, 1], [0, 0]]", "A = [[[0, 1], [0, 0]], [[0, 0], [0, 0]]]"),
     ["plant.B", "expected a list of 2 matrices, one per time k = 0..1, as A",
      "found 1 matrices"]),
    ("A shapes across k", "f.toml",
     plant_with("A = [[0, 1], [0, 0]]", "A = [[[0, 1], [0, 0]], [[0, 1, 0], [0, 0, 0], [0, 0, 0]]]"),
     ["plant.A[1]", "expected 2 rows", "found 3 rows"]),
    ("C shapes across k", "f.toml",
     plant_with("C = [[1, 0], [0, 1]]", "C = [[[1, 0], [0, 1]], [[1, 0]]]"),
     ["plant.C[1]", "expected 2 rows", "found 1 rows"]),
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

BIG = "1" + "0" * 12000
"""An integer of 12,001 digits, written as a string (TOML's own integers stop at 4,300)."""

FILE_ROWS += [
    # the plant
    ("A empty", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = []"),
     ["plant.A", "expected at least one state"]),
    ("B without columns", "f.toml", plant_with("B = [[0], [1]]", "B = [[], []]"),
     ["plant.B", "expected at least one input", "found 0 columns"]),
    ("C without rows", "f.toml", plant_with("C = [[1, 0], [0, 1]]", "C = []"),
     ["plant.C", "expected 2 columns", "found 0 columns"]),
    ("A a table", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = {x = 1}"),
     ["plant.A", "expected a matrix", "found dict"]),
    ("A a list of numbers", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [0, 1]"),
     ["plant.A", "expected a matrix", "found a list that is not a list of rows"]),
    ("A a string entry", "f.toml", plant_with("A = [[0, 1], [0, 0]]", 'A = [["x", 1], [0, 0]]'),
     ["plant.A[0][0]", "exact rational string", "found 'x'"]),
    ("A an inf string", "f.toml", plant_with("A = [[0, 1], [0, 0]]", 'A = [["inf", 1], [0, 0]]'),
     ["plant.A[0][0]", "exact rational string", "found 'inf'"]),
    ("A with 12001 digits", "f.toml",
     plant_with("A = [[0, 1], [0, 0]]", f'A = [[0, "{BIG}"], [0, 0]]'),
     ["plant.A[0][1]", "expected a number of at most 10000 digits", "(12003 characters)"]),
    ("A with a 12001-digit denominator", "f.toml",
     plant_with("A = [[0, 1], [0, 0]]", f'A = [[0, "1/{BIG}"], [0, 0]]'),
     ["plant.A[0][1]", "at most 10000 digits"]),
    ("A with a 10001-digit mantissa", "f.toml",
     plant_with("A = [[0, 1], [0, 0]]", "A = [[0, 1." + "1" * 10001 + "], [0, 0]]"),
     ["plant.A[0][1]", "at most 10000 digits", "characters)"]),
    ("exponent 4301", "f.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [[0, 1e4301], [0, 0]]"),
     ["plant.A[0][1]", "exponent of at most 4300", "found 1e4301"]),
    ("exponent 4301 in a string", "f.toml",
     plant_with("A = [[0, 1], [0, 0]]", 'A = [[0, "-2.5E-4301"], [0, 0]]'),
     ["plant.A[0][1]", "exponent of at most 4300", "found '-2.5E-4301'"]),
    ("D not a matrix", "f.toml", plant_with("C = [[1, 0], [0, 1]]", "C = [[1, 0], [0, 1]]\nD = 3"),
     ["plant.D", "expected a matrix", "found int"]),
    ("H columns", "f.toml", plant_with("C = [[1, 0], [0, 1]]", "C = [[1, 0], [0, 1]]\nH = [[0], [0]]"),
     ["plant.H", "expected 2 columns", "found 1 columns"]),
    ("plant missing A", "f.toml", plant_with("A = [[0, 1], [0, 0]]\n", ""),
     ["plant.A", "expected a value", "found nothing (missing)"]),
    ("plant missing B", "f.toml", plant_with("B = [[0], [1]]\n", ""),
     ["plant.B", "expected a value", "found nothing (missing)"]),
    ("plant not a table", "f.json", json.dumps({**JSON_GOOD, "plant": 3}),
     ["plant", "expected a table", "found int"]),
    ("plant null", "f.json", json.dumps({**JSON_GOOD, "plant": None}),
     ["plant", "expected a table", "found NoneType"]),
    ("plant missing", "f.json", json.dumps({"structure": JSON_GOOD["structure"]}),
     ["plant", "expected a value", "found nothing (missing)"]),
    ("structure missing", "f.json", json.dumps({"plant": JSON_GOOD["plant"]}),
     ["structure", "expected a value", "found nothing (missing)"]),
    ("structure not a table", "f.json", json.dumps({**JSON_GOOD, "structure": [1]}),
     ["structure", "expected a table", "found list"]),
    ("empty file", "f.toml", "", ["plant", "expected a value", "found nothing (missing)"]),
    ("JSON at the top a list", "f.json", "[1, 2]",
     ["file", "expected a table at the top level", "found list"]),
    ("JSON at the top a number", "f.json", "3",
     ["file", "expected a table at the top level", "found int"]),
    ("JSON key repeated deep", "f.json",
     json.dumps(JSON_GOOD).replace('"horizon": 2', '"horizon": 2, "horizon": 3'),
     ["structure.horizon", "expected each key once in its object"]),
    ("JSON key repeated at the top", "f.json",
     json.dumps(JSON_GOOD)[:-1] + ', "plant": {}}',
     ["plant: expected each key once in its object"]),
    ("TOML key repeated", "f.toml", GOOD.replace("B = [[0], [1]]", "B = [[0], [1]]\nB = [[1], [1]]"),
     ["file", "expected valid TOML"]),
    ("not UTF-8", "f.toml", b"[plant]\nA = [[\xff]]\n",
     ["file", "expected UTF-8 text", "found undecodable bytes at byte"]),
    ("a directory", "f.toml", "<directory>", ["file", "expected a readable file"]),
    ("a missing file", "f.toml", None,
     ["file", "expected a readable file", "found No such file or directory"]),
    # the structure
    ("type missing", "f.toml", structure("horizon = 2\nS = [[1, 0]]\n"),
     ["structure.type", "expected one of blocks, sensing", "found no type"]),
    ("type unknown", "f.toml", structure('type = "ring"\nhorizon = 2\n'),
     ["structure.type", "expected one of blocks, sensing", "found 'ring'"]),
    ("type a number", "f.toml", structure("type = 3\nhorizon = 2\n"),
     ["structure.type", "found 3"]),
    ("horizon 0", "f.toml", plant_with("horizon = 2", "horizon = 0"),
     ["structure.horizon", "expected an integer >= 1", "found 0"]),
    ("horizon negative", "f.toml", plant_with("horizon = 2", "horizon = -3"),
     ["structure.horizon", "expected an integer >= 1", "found -3"]),
    ("horizon a string", "f.toml", plant_with("horizon = 2", 'horizon = "2"'),
     ["structure.horizon", "expected an integer >= 1", "found '2'"]),
    ("horizon 2.0", "f.toml", plant_with("horizon = 2", "horizon = 2.0"),
     ["structure.horizon", "expected an integer >= 1", "found 2.0"]),
    ("horizon 1e4300", "f.toml", plant_with("horizon = 2", "horizon = 1e4300"),
     ["structure.horizon", "expected an integer >= 1", "found 1e4300"]),
    ("horizon 10^30", "f.toml", plant_with("horizon = 2", "horizon = 1" + "0" * 30),
     ["structure.horizon", "expected an integer <= 1000000", "found 1" + "0" * 30]),
    ("horizon with 4000 digits", "f.toml", plant_with("horizon = 2", "horizon = " + "9" * 4000),
     ["structure.horizon", "expected an integer <= 1000000", "(an integer of 4000 digits)"]),
    ("horizon missing in sensing", "f.toml", structure('type = "sensing"\nS = [[1, 0]]\n'),
     ["structure.horizon", "expected a value", "found nothing (missing)"]),
    ("structure key unknown", "f.toml", structure('type = "sensing"\nhorizon = 2\nS = [[1, 0]]\n'
                                                  "Z = [[1]]\n"),
     ["structure.Z", "expected one of the keys type, horizon, S", "found unknown key 'Z'"]),
    ("block k negative", "f.toml", plant_with("k = 0\nj = 0", "k = -1\nj = 0"),
     ["structure.blocks[0]", "expected j <= k (causality)", "found k = -1, j = 0"]),
    ("block j huge", "f.toml", plant_with("k = 0\nj = 0", "k = 0\nj = " + "9" * 50),
     ["structure.blocks[0]", "expected j <= k (causality)", "found k = 0, j = 9999"]),
    ("block index 1e4300", "f.toml", plant_with("k = 0\nj = 0", "k = 1e4300\nj = 0"),
     ["structure.blocks[0].k", "expected an integer", "found 1e4300"]),
    ("block S entry 1e4300", "f.toml", plant_with("S = [[1, 0]]", "S = [[1e4300, 0]]"),
     ["structure.blocks[0].S[0][0]", "expected 0 or 1", "found 1e4300"]),
    ("block S entry huge integer", "f.toml", plant_with("S = [[1, 0]]", "S = [[" + "9" * 400 + ", 0]]"),
     ["structure.blocks[0].S[0][0]", "expected 0 or 1", "(an integer of 400 digits)"]),
    ("block S entry a string", "f.toml", plant_with("S = [[1, 0]]", 'S = [["1", 0]]'),
     ["structure.blocks[0].S[0][0]", "expected 0 or 1", "found '1'"]),
    ("block not a table", "f.toml", structure('type = "blocks"\nhorizon = 2\nblocks = [1]\n'),
     ["structure.blocks[0]", "expected a table", "found int"]),
    ("block key unknown", "f.toml", plant_with("S = [[1, 0]]", "S = [[1, 0]]\nl = 1"),
     ["structure.blocks[0].l", "expected one of the keys k, j, S", "found unknown key 'l'"]),
    ("block S ragged", "f.toml", plant_with("S = [[1, 0]]", "S = [[1, 0], [1]]"),
     ["structure.blocks[0].S", "expected shape (1, 2)", "found rows of lengths [2, 1]"]),
    ("sensing S missing", "f.toml", structure('type = "sensing"\nhorizon = 2\n'),
     ["structure.S", "expected a value", "found nothing (missing)"]),
    ("sensing S shape", "f.toml", structure('type = "sensing"\nhorizon = 2\nS = [[1], [0]]\n'),
     ["structure.S", "expected shape (1, 2)", "found shape (2, 1)"]),
    ("sensing S 1e4300", "f.toml", structure('type = "sensing"\nhorizon = 2\nS = [[1e4300, 0]]\n'),
     ["structure.S[0][0]", "expected 0 or 1", "found 1e4300"]),
    ("sensing S 1.0", "f.toml", structure('type = "sensing"\nhorizon = 2\nS = [[1.0, 0]]\n'),
     ["structure.S[0][0]", "expected 0 or 1", "found 1.0"]),
    ("sensing S a string", "f.toml", structure('type = "sensing"\nhorizon = 2\nS = "all"\n'),
     ["structure.S", "expected a matrix (an array of rows)", "found str"]),
    ("sensing horizon too long", "f.toml", structure('type = "sensing"\nhorizon = 70000\nS = [[1, 0]]\n'),
     ["structure.horizon", "stacked S has at most 4294967296 entries",
      "found 70000 (S would be 70001 x 140002)"]),
    ("Z missing", "f.toml", structure('type = "sensing-communication"\nhorizon = 2\nS = [[1, 0]]\n'),
     ["structure.Z", "expected a value", "found nothing (missing)"]),
    ("Z shape", "f.toml", structure('type = "sensing-communication"\nhorizon = 2\nS = [[1, 0]]\n'
                                    "Z = [[1, 0]]\n"),
     ["structure.Z", "expected shape (1, 1) (inputs x inputs)", "found shape (1, 2)"]),
    ("Z entry 2", "f.toml", structure('type = "sensing-communication"\nhorizon = 2\nS = [[1, 0]]\n'
                                      "Z = [[2]]\n"),
     ["structure.Z[0][0]", "expected 0 or 1", "found 2"]),
    ("Z entry 1e4300", "f.toml", structure('type = "sensing-communication"\nhorizon = 2\n'
                                           "S = [[1, 0]]\nZ = [[1e4300]]\n"),
     ["structure.Z[0][0]", "expected 0 or 1", "found 1e4300"]),
    ("delays missing", "f.toml", structure('type = "delays"\nhorizon = 2\n'),
     ["structure.delays", "expected a value", "found nothing (missing)"]),
    ("delays negative", "f.toml", structure('type = "delays"\nhorizon = 2\ndelays = [[-1, 0]]\n'),
     ["structure.delays[0][0]", 'expected an integer >= 0 or "inf"', "found -1"]),
    ("delays a word", "f.toml", structure('type = "delays"\nhorizon = 2\ndelays = [["never", 0]]\n'),
     ["structure.delays[0][0]", 'expected an integer >= 0 or "inf"', "found 'never'"]),
    ("delays 2.0", "f.toml", structure('type = "delays"\nhorizon = 2\ndelays = [[2.0, 0]]\n'),
     ["structure.delays[0][0]", 'expected an integer >= 0 or "inf"', "found 2.0"]),
    ("delays 1e4300 string", "f.toml",
     structure('type = "delays"\nhorizon = 2\ndelays = [["1e4300", 0]]\n'),
     ["structure.delays[0][0]", 'expected an integer >= 0 or "inf"', "found '1e4300'"]),
    ("delays shape", "f.toml", structure('type = "delays"\nhorizon = 2\ndelays = [[0]]\n'),
     ["structure.delays", "expected shape (1, 2)"]),
    ("delays not a matrix", "f.toml", structure('type = "delays"\nhorizon = 2\ndelays = 3\n'),
     ["structure.delays", "expected a matrix of delays", "found int"]),
    ("time-varying delays a string", "f.toml",
     structure('type = "time-varying-delays"\nhorizon = 2\ndelays = "0"\n'),
     ["structure.delays", "expected a list of 2 delay matrices (one per k)", "found str"]),
    ("time-varying delays a table", "f.toml",
     structure('type = "time-varying-delays"\nhorizon = 2\ndelays = {a = 1}\n'),
     ["structure.delays", "expected a list of 2 delay matrices", "found dict"]),
    ("time-varying delays entry shape", "f.toml",
     structure('type = "time-varying-delays"\nhorizon = 2\ndelays = [[[0, 0]], [[0]]]\n'),
     ["structure.delays[1]", "expected shape (1, 2)"]),
    ("time-varying delays entry", "f.toml",
     structure('type = "time-varying-delays"\nhorizon = 2\ndelays = [[[0, 0]], [[0, -2]]]\n'),
     ["structure.delays[1][0][1]", 'expected an integer >= 0 or "inf"', "found -2"]),
    ("events not an array", "f.toml", structure('type = "events"\nhorizon = 2\nmeasure = 5\n'),
     ["structure.measure", "expected an array of events", "found int"]),
    ("events key unknown", "f.toml", structure('type = "events"\nhorizon = 2\nsend = []\n'),
     ["structure.send", "expected one of the keys type, horizon, measure, receive, forget"]),
    ("measure width", "f.toml", structure('type = "events"\nhorizon = 2\nmeasure = [[0, 0]]\n'),
     ["structure.measure[0]", "expected 3 integers (k, a, b)", "found [0, 0]"]),
    ("measure floats", "f.toml", structure('type = "events"\nhorizon = 2\nmeasure = [[0.0, 0, 0]]\n'),
     ["structure.measure[0]", "expected 3 integers (k, a, b)", "found [0.0, 0, 0]"]),
    ("measure 1e4300", "f.toml", structure('type = "events"\nhorizon = 2\nmeasure = [[1e4300, 0, 0]]\n'),
     ["structure.measure[0]", "expected 3 integers (k, a, b)", "found [1e4300, 0, 0]"]),
    ("measure huge index", "f.toml",
     structure('type = "events"\nhorizon = 2\nmeasure = [[0, ' + "9" * 500 + ", 0]]\n"),
     ["structure.measure[0]", "0 <= a < 1", "characters)"]),
    ("receive from the future", "f.toml",
     structure('type = "events"\nhorizon = 2\nreceive = [[0, 0, 1, 0]]\n'),
     ["structure.receive[0]", "0 <= j <= k < 2", "found [0, 0, 1, 0]"]),
    ("forget an unknown output", "f.toml",
     structure('type = "events"\nhorizon = 2\nforget = [[1, 0, 0, 5]]\n'),
     ["structure.forget[0]", "0 <= b < 2", "found [1, 0, 0, 5]"]),
    ("an event not a list", "f.toml", structure('type = "events"\nhorizon = 2\nreceive = [3]\n'),
     ["structure.receive[0]", "expected 4 integers (k, a, j, b)", "found 3"]),
    # [control], read by every command
    ("control not a table", "f.json", json.dumps({**JSON_GOOD, "control": 3}),
     ["control", "expected a table", "found int"]),
    ("control unknown key", "f.toml", GOOD + "\n[control]\nx1 = [0, 0]\n",
     ["control.x1", "expected one of the keys"]),
]


ARGV_ROWS = [
    # (name, files written in the test's directory, the command line ({dir} is that
    #  directory), exit status, substrings of the one line on standard error)
    ("no command", {}, [], 2, ["qigraph: error: qigraph: the following arguments are required"]),
    ("unknown command", {}, ["prove", "x"], 2, ["invalid choice: 'prove'"]),
    ("check without files", {}, ["check"], 2,
     ["qigraph check: the following arguments are required: FILE"]),
    ("check --method unknown", {"g.toml": GOOD}, ["check", "{dir}/g.toml", "--method", "nope"], 2,
     ["argument --method: invalid choice: 'nope'", "(see qigraph check --help)"]),
    ("check --arithmetic unknown", {"g.toml": GOOD},
     ["check", "{dir}/g.toml", "--arithmetic", "float"], 2, ["argument --arithmetic"]),
    ("check --format unknown", {"g.toml": GOOD}, ["check", "{dir}/g.toml", "--format", "xml"], 2,
     ["argument --format: invalid choice: 'xml'"]),
    ("check --max-violations 0", {"g.toml": GOOD},
     ["check", "{dir}/g.toml", "--max-violations", "0"], 2,
     ["argument --max-violations: expected an integer >= 1, found '0'"]),
    ("check --max-violations a word", {"g.toml": GOOD},
     ["check", "{dir}/g.toml", "--max-violations", "all"], 2, ["found 'all'"]),
    ("check --seed negative", {"g.toml": GOOD},
     ["check", "{dir}/g.toml", "--method", "sampling", "--seed", "-1"], 2,
     ["argument --seed: expected an integer >= 0"]),
    ("check --seed without sampling", {"g.toml": GOOD}, ["check", "{dir}/g.toml", "--seed", "3"], 2,
     ["--seed: expected only with --method sampling, found --method auto"]),
    ("check --samples without sampling", {"g.toml": GOOD},
     ["check", "{dir}/g.toml", "--samples", "3"], 2, ["--samples: expected only with --method"]),
    ("check --samples 0", {"g.toml": GOOD},
     ["check", "{dir}/g.toml", "--method", "sampling", "--samples", "0"], 2,
     ["argument --samples: expected an integer >= 1"]),
    ("check --samples beyond the cap", {"g.toml": GOOD},
     ["check", "{dir}/g.toml", "--method", "sampling", "--samples", "1000000000000"], 2,
     ["samples: expected an integer <= 1000 (qigraph.limits.MAX_PAIRS)"]),
    ("check numeric beyond float range", {"b.toml": plant_with("A = [[0, 1], [0, 0]]",
                                                              "A = [[0, 1e400], [0, 0]]")},
     ["check", "{dir}/b.toml", "--arithmetic", "numeric"], 2,
     ["plant.A[0][1]: expected a number within the float range", "(an integer of 401 digits)"]),
    ("check corollary of a blocks file", {"g.toml": GOOD},
     ["check", "{dir}/g.toml", "--method", "corollary"], 2,
     ["method: expected a structure of a class with a reduced test"]),
    ("certify without --out", {"g.toml": GOOD}, ["certify", "{dir}/g.toml"], 2,
     ["the following arguments are required: --out"]),
    ("certify over its input", {"g.toml": GOOD}, ["certify", "{dir}/g.toml", "--out", "{dir}/g.toml"],
     2, ["--out: expected a path that is not one of the inputs"]),
    ("certify over its input spelled otherwise", {"g.toml": GOOD},
     ["certify", "{dir}/g.toml", "--out", "{dir}/./g.toml"], 2, ["not one of the inputs"]),
    ("certify into a directory", {"g.toml": GOOD}, ["certify", "{dir}/g.toml", "--out", "{dir}"], 2,
     ["--out: expected a file path, found a directory"]),
    ("certify into a missing directory", {"g.toml": GOOD},
     ["certify", "{dir}/g.toml", "--out", "{dir}/no/c.json"], 2,
     ["--out: expected a path in an existing directory"]),
    ("certify numeric beyond float range is not asked", {"b.toml": "[plant\n"},
     ["certify", "{dir}/b.toml", "--out", "{dir}/c.json"], 2, ["file: expected valid TOML"]),
    ("closure --maximum alone", {"g.toml": GOOD},
     ["closure", "{dir}/g.toml", "--maximum", "--out", "{dir}/o.toml"], 2,
     ["--maximum: expected --subset with it"]),
    ("closure to YAML", {"g.toml": GOOD}, ["closure", "{dir}/g.toml", "--out", "{dir}/o.yaml"], 2,
     ["--out: expected a .toml or .json file, found extension '.yaml'"]),
    ("closure without an extension", {"g.toml": GOOD},
     ["closure", "{dir}/g.toml", "--out", "{dir}/o"], 2, ["found no extension"]),
    ("closure over its input", {"g.toml": GOOD}, ["closure", "{dir}/g.toml", "--out", "{dir}/g.toml"],
     2, ["--out: expected a path that is not one of the inputs"]),
    ("closure into a missing directory", {"g.toml": GOOD},
     ["closure", "{dir}/g.toml", "--out", "{dir}/no/o.toml"], 2, ["an existing directory"]),
    ("closure --subset --maximum too large", {"e.toml": structure(
        'type = "sensing"\nhorizon = 5\nS = [[1, 1]]\n')},
     ["closure", "{dir}/e.toml", "--subset", "--maximum", "--out", "{dir}/o.toml"], 2,
     ["at most 18 entries for the exact search"]),
    ("closure --arithmetic unknown", {"g.toml": GOOD},
     ["closure", "{dir}/g.toml", "--arithmetic", "x", "--out", "{dir}/o.toml"], 2,
     ["argument --arithmetic"]),
    ("explain --per-block 0", {"g.toml": GOOD}, ["explain", "{dir}/g.toml", "--per-block", "0"], 2,
     ["argument --per-block: expected an integer >= 1"]),
    ("explain --format unknown", {"g.toml": GOOD}, ["explain", "{dir}/g.toml", "--format", "html"],
     2, ["argument --format"]),
    ("explain a bad file", {"b.toml": "[plant\n"}, ["explain", "{dir}/b.toml"], 2,
     ["file: expected valid TOML"]),
    ("explain numeric beyond float range", {"b.toml": plant_with("A = [[0, 1], [0, 0]]",
                                                                "A = [[0, 1e400], [0, 0]]")},
     ["explain", "{dir}/b.toml", "--arithmetic", "numeric"], 2, ["float range"]),
    ("verify a missing file", {}, ["verify", "{dir}/c.json"], 2, ["expected a readable file"]),
    ("verify a directory", {}, ["verify", "{dir}"], 2, ["expected a readable file"]),
    ("verify not JSON", {"c.json": "{"}, ["verify", "{dir}/c.json"], 2,
     ["file: expected a JSON certificate"]),
    ("verify a JSON list", {"c.json": "[]"}, ["verify", "{dir}/c.json"], 2, ["expected"]),
    ("verify a repeated key", {"c.json": '{"format": "qigraph-certificate/1", "format": "x"}'},
     ["verify", "{dir}/c.json"], 2, ["expected each key once in an object"]),
    ("verify not UTF-8", {"c.json": b"\xff\xfe"}, ["verify", "{dir}/c.json"], 2,
     ["expected UTF-8 text"]),
    ("solve without [control]", {"g.toml": GOOD}, ["solve", "{dir}/g.toml"], 2,
     ["control: expected a [control] section"]),
    ("solve --relax unknown", {"g.toml": GOOD}, ["solve", "{dir}/g.toml", "--relax", "hull"], 2,
     ["argument --relax: invalid choice: 'hull'"]),
    ("solve --relax and --restrict", {"g.toml": GOOD},
     ["solve", "{dir}/g.toml", "--relax", "closure", "--restrict", "subset"], 2,
     ["not allowed with argument"]),
    ("solve --samples negative", {"g.toml": GOOD}, ["solve", "{dir}/g.toml", "--samples", "-1"],
     2, ["argument --samples: expected an integer from 0 to 10000000"]),
    ("solve --seed negative", {"g.toml": GOOD}, ["solve", "{dir}/g.toml", "--seed", "-5"], 2,
     ["argument --seed: expected an integer >= 0"]),
    ("solve a bad file", {"b.toml": "[plant\n"}, ["solve", "{dir}/b.toml"], 2,
     ["file: expected valid TOML"]),
]


SWEEP = structure('type = "delays"\nhorizon = 2\ndelays = [[0, "inf"]]\n') + "\n[sweep]\n"
"""A ``qigraph sweep`` file: the delay structure and an empty ``[sweep]``, to which rows add."""

ARGV_ROWS += [
    ("sweep without --out", {"s.toml": SWEEP}, ["sweep", "{dir}/s.toml"], 2,
     ["the following arguments are required: --out"]),
    ("sweep --out of another format", {"s.toml": SWEEP},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.csv"], 2,
     ["--out: expected a .npz or .jsonl file (or - for JSON lines on standard output)"]),
    ("sweep --out over its input", {"s.npz": SWEEP},
     ["sweep", "{dir}/s.npz", "--out", "{dir}/s.npz"], 2,
     ["--out: expected a path that is not one of the inputs"]),
    ("sweep --workers 0", {"s.toml": SWEEP}, ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz",
                                              "--workers", "0"], 2,
     ["argument --workers: expected an integer >= 1, found '0'"]),
    ("sweep --workers and --scheduler", {"s.toml": SWEEP},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz", "--workers", "2", "--scheduler",
      "tcp://127.0.0.1:1"], 2, ["not allowed with argument"]),
    ("sweep --cheapest beyond the cap", {"s.toml": SWEEP},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz", "--cheapest", "1001"], 2,
     ["--cheapest: expected an integer <= 1000 (qigraph.limits.MAX_SWEEP_LISTED), found 1001"]),
    ("sweep an unreachable scheduler", {"s.toml": SWEEP},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz", "--scheduler", "tcp://127.0.0.1:1"], 2,
     ["s.toml: --scheduler: expected a reachable Dask scheduler (tcp://host:port), found "
      "tcp://127.0.0.1:1: Connection refused"]),
    ("sweep a scheduler that is no address", {"s.toml": SWEEP},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz", "--scheduler", "localhost"], 2,
     ["--scheduler: expected a reachable Dask scheduler", "found localhost: not an address"]),
    ("sweep without [sweep]", {"s.toml": GOOD}, ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"],
     2, ["sweep: expected a [sweep] section describing the family, found nothing (missing)"]),
    ("sweep of a blocks structure", {"s.toml": GOOD + "\n[sweep]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["structure.type: expected delays (the base architecture that [sweep] varies), "
      "found 'blocks'"]),
    ("sweep not a table", {"s.json": json.dumps({
        **JSON_GOOD, "structure": {"type": "delays", "horizon": 2, "delays": [[0, 0]]},
        "sweep": 3})},
     ["sweep", "{dir}/s.json", "--out", "{dir}/r.npz"], 2, ["sweep: expected a table, found int"]),
    ("sweep key unknown", {"s.toml": SWEEP + "colour = 3\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.colour: expected one of the keys options, links, sensors, actuators, cost"]),
    ("sweep option delay negative",
     {"s.toml": SWEEP + "options = [{input = 0, output = 1, delays = [0, -1]}]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ['sweep.options[0].delays[1]: expected an integer >= 0 or "inf", found -1']),
    ("sweep option delay NaN",
     {"s.toml": SWEEP + "options = [{input = 0, output = 1, delays = [nan]}]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ['sweep.options[0].delays[0]: expected an integer >= 0 or "inf", found nan']),
    ("sweep option without delays",
     {"s.toml": SWEEP + "options = [{input = 0, output = 1, delays = []}]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.options[0].delays: expected at least one delay, found none"]),
    ("sweep option entry out of range",
     {"s.toml": SWEEP + "options = [{input = 0, output = 2, delays = [1]}]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.options[0].output: expected an output index in 0..1, found 2"]),
    ("sweep option costs of another length",
     {"s.toml": SWEEP + "options = [{input = 0, output = 1, delays = [1, 2], cost = [1]}]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.options[0].cost: expected one number, or 2 (one each), found 1 numbers"]),
    ("sweep option key unknown",
     {"s.toml": SWEEP + "options = [{input = 0, output = 1, delay = [1]}]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2, ["sweep.options[0]"]),
    ("sweep link of both kinds",
     {"s.toml": SWEEP + "links = [{to = 0, output = 1, source = 0, delay = 1}]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.links[0]: expected exactly one of output (a measurement link) and source (a "
      "relay), found both"]),
    ("sweep link without a delay", {"s.toml": SWEEP + "links = [{to = 0, output = 1}]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.links[0].delay: expected a value, found nothing (missing)"]),
    ("sweep link cost a word",
     {"s.toml": SWEEP + 'links = [{to = 0, output = 1, delay = 1, cost = "cheap"}]\n'},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.links[0].cost: expected a number or an exact rational string"]),
    ("sweep link cost negative", {"s.toml": SWEEP + "cost = {link = -1}\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.cost.link: expected a number >= 0, found -1"]),
    ("sweep sensor twice", {"s.toml": SWEEP + "sensors = [1, 1]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.sensors: expected each output once, found 1 again"]),
    ("sweep actuator out of range", {"s.toml": SWEEP + "actuators = [1]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.actuators[0]: expected an input index in 0..0, found 1"]),
    ("sweep sensor costs of another length", {"s.toml": SWEEP + "cost = {sensor = [1]}\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["sweep.cost.sensor: expected one number, or 2 (one each), found 1 numbers"]),
    ("sweep too many architectures", {"s.toml": SWEEP + "links = [" + ", ".join(
        ["{to = 0, output = 1, delay = 1}"] * 41) + "]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.npz"], 2,
     ["family: expected at most 1099511627776 architectures"]),
    ("sweep too many lines", {"s.toml": SWEEP + "links = [" + ", ".join(
        ["{to = 0, output = 1, delay = 1}"] * 21) + "]\n"},
     ["sweep", "{dir}/s.toml", "--out", "{dir}/r.jsonl"], 2,
     ["--out: expected at most 1000000 architectures for JSON lines"]),
]


@pytest.mark.parametrize("name, filename, content, expected", FILE_ROWS,
                         ids=[row[0] for row in FILE_ROWS])
def test_a_bad_file_exits_2_with_one_clear_message(capsys, tmp_path, name, filename, content,
                                                   expected):
    path = tmp_path / filename
    if content == "<directory>":
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content, encoding="utf-8")
    for fmt in ("text", "json"):
        code, out, err = _run(capsys, ["check", str(path), "--format", fmt])
        assert code == 2 and out == "", (name, out, err)
        message = _one_line(err)
        assert message.startswith(f"qigraph: error: {path}: "), message
        assert "expected" in message and "found" in message, message
        for part in expected:
            assert part in message, (part, message)


@pytest.mark.parametrize("name, files, argv, status, expected", ARGV_ROWS,
                         ids=[row[0] for row in ARGV_ROWS])
def test_a_bad_command_line_exits_2_with_one_clear_message(capsys, tmp_path, name, files, argv,
                                                           status, expected):
    for filename, content in files.items():
        (tmp_path / filename).write_bytes(content if isinstance(content, bytes)
                                          else content.encode("utf-8"))
    code, out, err = _run(capsys, [a.replace("{dir}", str(tmp_path)) for a in argv])
    assert code == status and out == "", (name, code, out, err)
    message = _one_line(err)
    assert message.startswith("qigraph: error: "), message
    for part in expected:
        assert part in message, (part, message)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(files), "an output was left"


def test_the_good_files_of_the_table_are_good(capsys, tmp_path):
    """The bad inputs above are one edit away from valid files."""
    for name, text in (("good.toml", GOOD), ("good.json", json.dumps(JSON_GOOD)),
                       ("sc.toml", structure('type = "sensing-communication"\nhorizon = 2\n'
                                             'S = [[1, 0]]\nZ = [[1]]\n')),
                       ("tv.toml", structure('type = "time-varying-delays"\nhorizon = 2\n'
                                             'delays = [[[0, 0]], [[0, "inf"]]]\n')),
                       ("ev.toml", structure('type = "events"\nhorizon = 2\n'
                                             "measure = [[0, 0, 0]]\nreceive = [[1, 0, 0, 1]]\n"
                                             "forget = [[1, 0, 0, 0]]\n")),
                       ("big.toml", plant_with("A = [[0, 1], [0, 0]]", "A = [[0, 1e4300], [0, 0]]"))):
        (tmp_path / name).write_text(text)
        code, out, err = _run(capsys, ["check", str(tmp_path / name)])
        assert code in (0, 1) and err == "", (name, err)


def test_a_stream_is_refused_within_the_input_limit(capsys, monkeypatch):
    """``qigraph check /dev/zero``: exit 2 once MAX_INPUT_BYTES are read (here lowered to
    one MiB, so the test is quick; docs/reliability.rst has the real figure)."""
    monkeypatch.setattr(qigraph.limits, "MAX_INPUT_BYTES", 2 ** 20)
    for argv in (["check", "/dev/zero"], ["verify", "/dev/urandom"], ["explain", "/dev/zero"]):
        code, out, err = _run(capsys, argv)
        assert code == 2 and out == ""
        assert "file: expected at most 1048576 bytes (qigraph.limits.MAX_INPUT_BYTES), found " \
               "more" in _one_line(err)


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(err: str) -> str:
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    return lines[0]
