"""qigraph.io: problem files (TOML or JSON, one tree), read exactly as written."""

from __future__ import annotations

import itertools
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

import qigraph as qg

from .strategies import cases, examples

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))

TOML = """
[plant]
A = [[0, 0.1], ["1/3", -2.5e-3]]
B = [[1], [0]]
C = [[1, 0]]
D = [[1], [2]]
H = [[0.5]]

[structure]
type = "delays"
horizon = 3
delays = [["inf"]]
"""

JSON = """
{"plant": {"A": [[0, 0.1], ["1/3", -2.5e-3]], "B": [[1], [0]], "C": [[1, 0]],
           "D": [[1], [2]], "H": [[0.5]]},
 "structure": {"type": "delays", "horizon": 3, "delays": [["inf"]]}}
"""


def same_problem(a: qg.Problem, b: qg.Problem) -> None:
    assert a.plant == b.plant
    assert a.structure == b.structure
    assert a.structure.kind == b.structure.kind
    assert a.to_dict() == b.to_dict()
    assert json.dumps(a.to_dict(), sort_keys=True) == json.dumps(b.to_dict(), sort_keys=True)


def test_toml_and_json_of_one_problem_load_equal(tmp_path):
    (tmp_path / "p.toml").write_text(TOML)
    (tmp_path / "p.json").write_text(JSON)
    toml, js = qg.load(tmp_path / "p.toml"), qg.load(tmp_path / "p.json")
    same_problem(toml, js)
    same_problem(qg.loads(TOML), qg.loads(JSON, format="json"))
    assert toml.control is None


def test_float_literals_are_read_exactly_in_toml_and_json():
    """DESIGN.md: the literal 0.1 means 1/10, -2.5e-3 means -1/400, nothing passes
    through a binary float (0.1 as a float is 3602879701896397 / 2**55)."""
    for problem in (qg.loads(TOML), qg.loads(JSON, format="json")):
        A = problem.plant.A
        assert A[0, 1] == Fraction(1, 10) and A[0, 1] != Fraction(0.1)
        assert A[1, 0] == Fraction(1, 3)
        assert A[1, 1] == Fraction(-1, 400)
        assert problem.plant.H[0, 0] == Fraction(1, 2)


def test_literals_beyond_the_float_range_are_exact():
    text = TOML.replace("0.1", "1e400").replace("-2.5e-3", "1e-400")
    A = qg.loads(text).plant.A
    assert A[0, 1] == 10**400 and A[1, 1] == Fraction(1, 10**400)


def test_the_exact_zero_pattern_of_literals_is_kept():
    """0.1 + 0.2 - 0.3 = 0 exactly when read from a file (in floats it is 5.6e-17)."""
    text = """
[plant]
A = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
B = [[0.1], [0.2], [-0.3]]
C = [[1, 1, 1]]
[structure]
type = "sensing"
horizon = 2
S = [[1]]
"""
    plant = qg.loads(text).plant
    assert not plant.markov_pattern(0).any()


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_every_example_round_trips(path, suffix, tmp_path):
    problem = qg.load(path)
    out = tmp_path / f"copy{suffix}"
    qg.dump(problem, out)
    again = qg.load(out)
    same_problem(problem, again)
    assert again.structure.parameters.keys() == problem.structure.parameters.keys()
    if suffix == ".json":
        assert json.loads(out.read_text()) == problem.to_dict()


_counter = itertools.count()


@settings(max_examples=examples(60))
@given(cases())
def test_every_structure_type_round_trips_in_toml_and_json(tmp_path_factory, case):
    problem = qg.Problem(case.plant, case.structure)
    tree = problem.to_dict()
    assert tree["structure"]["type"] == case.structure.kind
    folder = tmp_path_factory.getbasetemp()
    for suffix in (".toml", ".json"):
        path = folder / f"case{next(_counter)}{suffix}"
        qg.dump(problem, path)
        again = qg.load(path)
        same_problem(problem, again)
        for key, value in case.structure.parameters.items():
            other = again.structure.parameters[key]
            if isinstance(value, list):
                assert len(value) == len(other)
                assert all(np.array_equal(np.asarray(x), np.asarray(y))
                           for x, y in zip(value, other, strict=True))
            else:
                assert np.array_equal(np.asarray(value), np.asarray(other))
    assert qg.loads(json.dumps(tree), format="json").to_dict() == tree


def test_round_trip_of_rationals_and_of_a_plant_without_disturbance(tmp_path):
    plant = qg.Plant([["1/3", 0.5]] * 2, [[1], ["-7/2"]], D=np.zeros((2, 0)))
    problem = qg.Problem(plant, qg.sensing([[1, 0]], horizon=2))
    assert problem.to_dict()["plant"]["A"] == [["1/3", "1/2"], ["1/3", "1/2"]]
    assert problem.to_dict()["plant"]["H"] == [[], []]
    for suffix in (".toml", ".json"):
        qg.dump(problem, tmp_path / f"p{suffix}")
        same_problem(problem, qg.load(tmp_path / f"p{suffix}"))


def test_empty_blocks_structure_round_trips(tmp_path):
    problem = qg.Problem(qg.Plant([[0]], [[1]]),
                         qg.InformationStructure.from_blocks({}, horizon=2, inputs=1, outputs=1))
    assert problem.to_dict()["structure"] == {"type": "blocks", "horizon": 2, "blocks": []}
    for suffix in (".toml", ".json"):
        qg.dump(problem, tmp_path / f"p{suffix}")
        same_problem(problem, qg.load(tmp_path / f"p{suffix}"))


def test_problem_validates_its_parts():
    plant = qg.Plant([[0]], [[1, 0]])
    with pytest.raises(qg.InvalidInputError, match="structure: expected blocks of shape"):
        qg.Problem(plant, qg.sensing([[1]], horizon=2))
    with pytest.raises(qg.InvalidInputError, match="plant: expected a qigraph.Plant"):
        qg.Problem("plant", qg.sensing([[1]], horizon=2))
    with pytest.raises(qg.InvalidInputError, match="structure: expected a qigraph"):
        qg.Problem(plant, None)


def test_loads_errors_name_source_key_expected_and_found():
    with pytest.raises(qg.InvalidInputError) as info:
        qg.loads(TOML.replace('"inf"', "-1"), source="mine.toml")
    err = info.value
    assert err.source == "mine.toml" and err.key == "structure.delays[0][0]"
    assert str(err) == ('mine.toml: structure.delays[0][0]: expected an integer >= 0 or "inf", '
                        "found -1")
    with pytest.raises(qg.InvalidInputError, match="format: expected toml or json"):
        qg.loads(TOML, format="yaml")


def test_the_fast_reader_of_large_toml_reads_what_tomllib_reads():
    """Large numeric arrays and compact binary rows go through JSON; the tree must be
    tomllib's, with trailing commas, plus signs, exponents, strings and comments that
    look like arrays, and arrays JSON cannot read (underscores, inf) left to tomllib."""
    import tomllib

    from qigraph.io import _FAST_TOML_BYTES, _numeric_arrays, toml_loads
    from qigraph.rational import FloatText

    n = _FAST_TOML_BYTES // 16 + 1
    ints = "[" + ", ".join(f"{'+' if i % 7 == 0 and i >= n // 2 else ''}{i - n // 2}" for i in range(n)) + ",]"
    floats = "[" + ", ".join(f"{i}.5e-3" for i in range(n)) + "]"
    rows = "[\n" + ",\n".join(f'  "{format(i, "b").zfill(40)}"' for i in range(n // 8)) + ",\n]"
    text = "\n".join([
        '# a comment with [1, 2, 3] in it',
        'title = "not an [array], and = [1]"',
        f"[plant]\nA = {ints}\nB = {floats}",
        f"[structure]\nstacked = {rows}",
        "under = [" + ", ".join(["1_000"] * n) + "]",
        "mixed = [" + ", ".join(["1", "inf"] * (n // 2)) + "]",
        "nested = [[1, 2], [3, 4]]",
    ])
    assert len(text) > _FAST_TOML_BYTES
    assert len(list(_numeric_arrays(text))) == 3  # A, B and the rows take the fast path
    assert toml_loads(text) == tomllib.loads(text, parse_float=FloatText)
    broken = text.replace("B = [0.5e-3", "B = [0.5e-3, , ")
    with pytest.raises(tomllib.TOMLDecodeError):
        tomllib.loads(broken)
    with pytest.raises(tomllib.TOMLDecodeError):
        toml_loads(broken)


def test_large_plant_decimals_are_exact_and_integer_fields_still_refuse_floats(tmp_path):
    """The fast reader keeps a large plant matrix's float literals as plain text for the
    vectorised exact parse; the values are those of the small-file path, and a float
    literal where an integer belongs is refused as before, in a large array too."""
    from qigraph.io import _FAST_TOML_BYTES, _numeric_arrays

    n = 96
    rng = np.random.default_rng(3)
    values = [[f"{x:.6f}" for x in row] for row in rng.uniform(-1, 1, (n, n))]
    values[0][0], values[0][1], values[1][0] = "1e-3", "-2.5E+2", "7"

    def matrix(rows):
        return "[" + ",\n".join("[" + ", ".join(row) + "]" for row in rows) + "]"

    ones = [["1"] * n for _ in range(n)]
    eye = [["1" if i == j else "0" for j in range(n)] for i in range(n)]
    text = (f"[plant]\nA = {matrix(values)}\nB = {matrix(eye)}\n"
            f"[structure]\ntype = \"sensing\"\nhorizon = 2\nS = {matrix(ones)}\n")
    paths = [path for _, _, path in _numeric_arrays(text)]
    assert paths == ["plant.A", "plant.B", "structure.S"]
    plant = qg.loads(text).plant
    assert plant.A[0][0] == Fraction(1, 1000) and plant.A[0][1] == -250 and plant.A[1][0] == 7
    assert all(plant.A[i][j] == Fraction(values[i][j]) for i in range(n) for j in range(n))
    ones[0][0] = "1.0"
    bad = text.replace(f"S = {matrix([['1'] * n for _ in range(n)])}", f"S = {matrix(ones)}")
    assert len(bad) > _FAST_TOML_BYTES and bad != text
    with pytest.raises(qg.InvalidInputError, match=r"structure\.S\[0\]\[0\].*found 1\.0"):
        qg.loads(bad)


def test_json_float_literals_are_exact_and_strings_stay_strings():
    """The JSON reader tags float literals instead of making one FloatText each: a plant
    matrix of literals is read exactly, a string in it is read as the string it is (or
    refused as one), and a float where an integer belongs is refused as written."""
    tree = {"plant": {"A": [[0.5, -2.5e-3], [1, 3]], "B": [[1], [0]]},
            "structure": {"type": "sensing", "horizon": 2, "S": [[1, 1]]}}
    plant = qg.loads(json.dumps(tree), format="json").plant
    assert plant.A.tolist() == [[Fraction(1, 2), Fraction(-1, 400)], [1, 3]]
    tree["plant"]["A"][1][0] = "1/3"
    assert qg.loads(json.dumps(tree), format="json").plant.A[1][0] == Fraction(1, 3)
    tree["plant"]["A"][1][0] = "."
    with pytest.raises(qg.InvalidInputError, match=r"plant\.A\[1\]\[0\].*found '\.'"):
        qg.loads(json.dumps(tree), format="json")
    tree["plant"]["A"][1][0] = 1e-5
    tree["structure"]["horizon"] = 2.0
    with pytest.raises(qg.InvalidInputError, match=r"structure\.horizon.*found 2\.0"):
        qg.loads(json.dumps(tree), format="json")
    tree["structure"]["horizon"] = 2
    text = json.dumps(tree).replace('"type"', '"note": "\\u0000x", "type"')
    with pytest.raises(qg.InvalidInputError, match="note"):  # the escape's path, same answer
        qg.loads(text, format="json")
