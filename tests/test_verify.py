"""The independent verifier (DESIGN.md, Certificates): it rejects every kind of tampering,
it is sound (whenever it accepts, the claim holds by Definition 2), unreadable
certificates get exit 2 with one line naming the file and the key, and it imports nothing
of the checker."""

from __future__ import annotations

import ast
import copy
import json
from pathlib import Path

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.cli import main

from . import definition
from .strategies import examples, plants, structures

ROOT = Path(__file__).resolve().parents[1]
FORGETTING = qg.load(ROOT / "examples/not-qi-forgetting.toml")
EXAMPLE_1 = qg.load(ROOT / "examples/paper-example-1.toml")
NOT_QI = qg.certify(FORGETTING.plant, FORGETTING.structure)
QI = qg.certify(EXAMPLE_1.plant, EXAMPLE_1.structure)


def tampered(cert: dict, edit) -> dict:
    out = copy.deepcopy(cert)
    edit(out)
    return out


def with_blocks(problem: qg.Problem, changes: dict) -> dict:
    """The problem tree of ``problem`` with blocks (k, j) replaced by ``changes``."""
    blocks = {key: value.astype(int).tolist()
              for key, value in problem.structure.nonzero_blocks().items()}
    blocks.update(changes)
    st_ = qg.InformationStructure.from_blocks(blocks, horizon=3, inputs=2, outputs=3)
    return qg.Problem(problem.plant, st_).to_dict()


def set_(path, value):
    def edit(cert):
        target = cert
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return edit


def test_untouched_certificates_are_valid():
    for cert in (NOT_QI, QI):
        result = qg.verify(cert)
        assert result.valid, result.reason
        assert result.checks and "proved" in result.reason


# Each kind of tampering, and the check that must catch it (a substring of the reason).
TAMPERING = [
    ("witness L entry moved outside S", NOT_QI, set_(("witness", "L"), [[4, 2, 1]]),
     "L is not in Sparse(S): L(4, 2) = 1 but S(4, 2) = 0"),
    ("witness L' entry moved outside S", NOT_QI, set_(("witness", "Lprime"), [[2, 0, 1]]),
     "L' is not in Sparse(S)"),
    ("witness L moved to another entry of S", NOT_QI, set_(("witness", "L"), [[4, 0, 1]]),
     "L CB L' is zero at the witness entry (4, 2)"),
    ("witness entry zero", NOT_QI, set_(("witness", "L"), [[4, 7, 0]]),
     "L CB L' is zero at the witness entry"),
    ("witness value wrong", NOT_QI, set_(("witness", "value"), "1/2"),
     "L CB L' at (4, 2) is 1, not the claimed 1/2"),
    ("witness entry moved inside S", NOT_QI, set_(("witness", "entry"), [4, 0]),
     "the witness entry (4, 0) is not the violated entry"),
    ("violation entry and witness moved inside S", NOT_QI,
     lambda c: (c["violation"].update(b=0), c["witness"].update(entry=[4, 0])),
     "the violation claims S_{1,0}[0, 0] = 1, but it is 0"),
    ("violation with a zero Markov entry", NOT_QI, lambda c: c["violation"].update(d=1),
     "the violation claims Delta_0[1, 1] = 1, but (C A^0 B)[1, 1] = 0"),
    ("violation outside Theorem 1's ranges", NOT_QI, lambda c: c["violation"].update(g=2),
     "outside the ranges of Theorem 1"),
    ("nonconvexity L1 outside S", NOT_QI, set_(("nonconvexity", "L1"), [[4, 2, 2]]),
     "L1 is not in Sparse(S)"),
    ("nonconvexity L2 halved away", NOT_QI, set_(("nonconvexity", "L2"), []),
     "is zero at the nonconvexity entry"),
    ("nonconvexity value wrong", NOT_QI, set_(("nonconvexity", "value"), 1),
     "is -1, not the claimed 1"),
    ("nonconvexity entry inside S", NOT_QI, set_(("nonconvexity", "entry"), [4, 7]),
     "nonconvexity entry (4, 7) is not outside S"),
    ("plant altered: C B (1, 0) = 0", NOT_QI, set_(("problem", "plant", "B"),
                                                   [[1, 0], [0, 0], [0, 1]]),
     "the violation claims Delta_0[1, 0] = 1, but (C A^0 B)[1, 0] = 0"),
    ("structure altered: the missing fact given back", NOT_QI,
     set_(("problem",), with_blocks(FORGETTING, {(2, 0): [[1, 1, 1], [0, 0, 1]]})),
     "the violation claims S_{2,0}[0, 2] = 0, but it is 1"),
    ("structure altered: the chain's first link removed", NOT_QI,
     set_(("problem",), with_blocks(FORGETTING, {(2, 2): [[0, 0, 0], [0, 0, 0]]})),
     "the violation claims S_{2,2}[0, 1] = 1, but it is 0"),
    ("claim of non-QI for a QI structure", NOT_QI, set_(("problem",), EXAMPLE_1.to_dict()),
     "the violation claims S_{2,0}[0, 2] = 0, but it is 1"),
    ("claim of QI for a non-QI structure", QI, set_(("problem",), FORGETTING.to_dict()),
     "the structure is not QI: S CB S is nonzero at (4, 2) where S is 0"),
    ("claim of QI with a Markov pattern edited so that the test passes", QI,
     lambda c: (c.update(problem=FORGETTING.to_dict()),
                c["markov_patterns"][0][1].__setitem__(0, 0)),
     "recorded Delta_0[1, 0] = 0, but (C A^0 B)[1, 0] = 1"),
    ("witness L with an extra entry outside S", NOT_QI,
     set_(("witness", "L"), [[4, 7, 1], [4, 2, 5]]),
     "L is not in Sparse(S): L(4, 2) = 5 but S(4, 2) = 0"),
    ("Markov pattern bit flipped", QI, set_(("markov_patterns", 0, 0, 1), 1),
     "recorded Delta_0[0, 1] = 1, but (C A^0 B)[0, 1] = 0"),
    ("Markov pattern dropped", QI, lambda c: c["markov_patterns"].pop(),
     "1 Markov patterns recorded, expected Delta_0..Delta_1 (2)"),
    ("inequality count wrong", QI, set_(("inequalities",), 4),
     "4 inequalities recorded, but Theorem 1 has 5"),
]


@pytest.mark.parametrize("name, cert, edit, reason", TAMPERING, ids=[t[0] for t in TAMPERING])
def test_tampering_is_rejected(name, cert, edit, reason):
    result = qg.verify(tampered(cert, edit))
    assert not result.valid, name
    assert reason in result.reason, result.reason
    assert result.checks[-1] == result.reason


@settings(max_examples=examples(60))
@given(st.data())
def test_verify_is_sound(data):
    """A certificate for one structure, its problem swapped for another of the same sizes
    (and sometimes its witness moved): whenever verify accepts, the claim is true by
    Definition 2; for the untouched certificate it always accepts."""
    plant = data.draw(plants())
    N = data.draw(st.sampled_from((2, 3, 4)))
    first = data.draw(structures(m=plant.m, p=plant.p, horizon=N, kind="blocks"))
    second = data.draw(structures(m=plant.m, p=plant.p, horizon=N, kind="blocks"))
    cert = qg.certify(plant, first)
    assert qg.verify(cert).valid
    cert["problem"] = qg.Problem(plant, second).to_dict()
    if not cert["qi"] and data.draw(st.booleans()):
        rows, cols = plant.m * (N + 1), plant.p * (N + 1)
        cert["witness"]["L"] = [[data.draw(st.integers(0, rows - 1)),
                                 data.draw(st.integers(0, cols - 1)), 1]]
    result = qg.verify(cert)
    if result.valid:
        assert cert["qi"] == definition.is_qi(plant, second), result.reason


# -- unreadable certificates: exit 2, one line naming the file and the key -----------------

def text_of(cert) -> str:
    return json.dumps(cert)


def edit_text(cert, edit) -> str:
    return text_of(tampered(cert, edit))


BAD_FILES = [
    # (name, content, substrings of the message besides the file name)
    ("not JSON", '{"format": ', ["file", "expected a JSON certificate", "found Expecting value"]),
    ("not an object", "[1, 2]", ["certificate", "expected a JSON object", "found list"]),
    ("NaN", text_of(NOT_QI).replace('"value": 1', '"value": NaN'),
     ["file", "expected finite numbers", "found NaN"]),
    ("missing format", edit_text(NOT_QI, lambda c: c.pop("format")),
     ["format", "expected a value", "found nothing (missing)"]),
    ("wrong format", edit_text(NOT_QI, set_(("format",), "qigraph-certificate/2")),
     ["format", "expected 'qigraph-certificate/1'", "found 'qigraph-certificate/2'"]),
    ("unknown key", edit_text(NOT_QI, set_(("extra",), 1)),
     ["extra", "expected one of the keys", "found unknown key 'extra'"]),
    ("qi not a boolean", edit_text(NOT_QI, set_(("qi",), "no")),
     ["qi", "expected true or false", "found 'no'"]),
    ("structural arithmetic", edit_text(NOT_QI, set_(("arithmetic",), "structural")),
     ["arithmetic", "expected 'exact'", "found 'structural'"]),
    ("missing problem", edit_text(NOT_QI, lambda c: c.pop("problem")),
     ["problem", "expected a value", "found nothing (missing)"]),
    ("problem not an object", edit_text(NOT_QI, set_(("problem",), [1])),
     ["problem", "expected a JSON object", "found list"]),
    ("problem with a bad plant", edit_text(NOT_QI, set_(("problem", "plant", "A"), [[0, 1]])),
     ["problem.plant.A", "expected a square matrix", "found shape (1, 2)"]),
    ("missing witness", edit_text(NOT_QI, lambda c: c.pop("witness")),
     ["witness", "expected a value (not-QI certificate)", "found nothing (missing)"]),
    ("missing nonconvexity key", edit_text(NOT_QI, lambda c: c["nonconvexity"].pop("L2")),
     ["nonconvexity.L2", "expected a value", "found nothing (missing)"]),
    ("violation key missing", edit_text(NOT_QI, lambda c: c["violation"].pop("h")),
     ["violation.h", "expected a value", "found nothing (missing)"]),
    ("violation index out of range", edit_text(NOT_QI, lambda c: c["violation"].update(a=2)),
     ["violation.a", "expected an index in 0..1", "found 2"]),
    ("witness not a list", edit_text(NOT_QI, set_(("witness", "L"), {"4": 7})),
     ["witness.L", "expected an array of entries [row, col, value]", "found dict"]),
    ("entry of two items", edit_text(NOT_QI, set_(("witness", "L"), [[4, 7]])),
     ["witness.L[0]", "expected an entry [row, col, value]", "found [4, 7]"]),
    ("row out of range", edit_text(NOT_QI, set_(("witness", "L"), [[8, 7, 1]])),
     ["witness.L[0][0]", "expected an index in 0..7", "found 8"]),
    ("column out of range", edit_text(NOT_QI, set_(("witness", "Lprime"), [[2, 12, 1]])),
     ["witness.Lprime[0][1]", "expected an index in 0..11", "found 12"]),
    ("negative index", edit_text(NOT_QI, set_(("nonconvexity", "entry"), [-1, 2])),
     ["nonconvexity.entry[0]", "expected an index in 0..7", "found -1"]),
    ("entry not a pair", edit_text(NOT_QI, set_(("witness", "entry"), [4])),
     ["witness.entry", "expected [row, col]", "found [4]"]),
    ("float value", edit_text(NOT_QI, set_(("witness", "L"), [[4, 7, 0.5]])),
     ["witness.L[0][2]", 'expected an integer or an exact rational string "p/q"', "found '0.5'"]),
    ("bad value string", edit_text(NOT_QI, set_(("witness", "L"), [[4, 7, "one"]])),
     ["witness.L[0][2]", "expected an integer or an exact rational string", "found 'one'"]),
    ("zero denominator", edit_text(NOT_QI, set_(("nonconvexity", "L1"), [[4, 7, "2/0"]])),
     ["nonconvexity.L1[0][2]", "expected an integer or an exact rational", "found '2/0'"]),
    ("boolean value", edit_text(NOT_QI, set_(("witness", "value"), True)),
     ["witness.value", "expected an integer or an exact rational", "found True"]),
    ("boolean index", edit_text(NOT_QI, set_(("witness", "L"), [[True, 7, 1]])),
     ["witness.L[0][0]", "expected an integer", "found True"]),
    ("duplicate entry", edit_text(NOT_QI, set_(("witness", "L"), [[4, 7, 1], [4, 7, 1]])),
     ["witness.L[1]", "expected each position listed once", "found (4, 7) again"]),
    ("QI certificate with a witness", edit_text(QI, set_(("witness",), NOT_QI["witness"])),
     ["witness", "expected no such key in a QI certificate"]),
    ("QI certificate without patterns", edit_text(QI, lambda c: c.pop("markov_patterns")),
     ["markov_patterns", "expected a value (QI certificate)", "found nothing (missing)"]),
    ("Markov pattern of the wrong shape", edit_text(QI, set_(("markov_patterns", 0), [[1, 0]])),
     ["markov_patterns[0]", "expected a 3 x 2 0/1 matrix", "found [[1, 0]]"]),
    ("Markov pattern not binary", edit_text(QI, set_(("markov_patterns", 0, 0, 0), 2)),
     ["markov_patterns[0][0][0]", "expected 0 or 1", "found 2"]),
    ("inequalities not an integer", edit_text(QI, set_(("inequalities",), "5")),
     ["inequalities", "expected an integer", "found '5'"]),
    ("repeated key", text_of(NOT_QI).replace('"qi": false', '"qi": true, "qi": false'),
     ["qi", "expected each key once in an object", "found 'qi' twice"]),
    ("index beyond Python's digit limit",  # read exactly, and said in 20 digits
     text_of(NOT_QI).replace('"L": [[4,', '"L": [[4' + "0" * 5000 + ","),
     ["witness.L[0][0]", "expected an index in 0..7",
      "found 40000000000000000000... (5001 digits)"]),
    ("nested too deeply", "[" * 100_000 + "]" * 100_000,
     ["file", "expected a JSON certificate", "found arrays or objects nested too deeply"]),
    ("huge exponent in a value", edit_text(NOT_QI, set_(("witness", "value"), "1e4301")),
     ["witness.value", "expected an exact number with a decimal exponent of at most 4300",
      "found '1e4301'"]),
    ("huge exponent in the problem",
     edit_text(NOT_QI, set_(("problem", "plant", "A", 0, 0), "1e-4301")),
     ["problem.plant.A[0][0]", "decimal exponent of at most 4300", "found '1e-4301'"]),
    ("huge exponent in other decimal digits",  # Fraction reads every Unicode digit
     edit_text(NOT_QI, set_(("problem", "plant", "A", 0, 0), "\u0661e\u0664\u0663\u0660\u0662")),
     ["problem.plant.A[0][0]", "decimal exponent of at most 4300"]),
    ("huge exponent in a float literal of the problem",
     text_of(NOT_QI).replace('"A": [[0, 0, 1]', '"A": [[1e-4301, 0, 1]'),
     ["problem.plant.A[0][0]", "decimal exponent of at most 4300", "found 1e-4301"]),
    ("a [control] section", edit_text(NOT_QI, set_(("problem", "control"), {"x0": [1, 0, 0]})),
     ["problem.control", "expected no [control] section", "found a [control] section"]),
    ("method not a string", edit_text(NOT_QI, set_(("method",), {"x": 1})),
     ["method", "expected the checker's method name, a string", "found {'x': 1}"]),
    ("undecodable bytes", b"\xff\xfe{}", ["file", "expected UTF-8 text"]),
    ("nonexistent file", None, ["file", "expected a readable file", "found No such file"]),
]


@pytest.mark.parametrize("name, content, expected", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_unreadable_certificates_exit_2(tmp_path, capsys, name, content, expected):
    path = tmp_path / "cert.json"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content, encoding="utf-8")
    code = main(["verify", str(path)])
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (name, out)
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert err.startswith(f"qigraph: error: {path}: "), err
    for part in expected:
        assert part in err, (part, err)
    with pytest.raises(qg.InvalidInputError):
        qg.verify(path)


def test_a_tree_that_is_not_json_is_bad_input():
    """verify(dict) reads the tree as the JSON text it stands for: an object that has no
    JSON text (a numpy array) is bad input, not a TypeError."""
    import numpy as np

    cert = tampered(NOT_QI, set_(("problem", "plant", "A"), np.zeros((3, 3), int)))
    with pytest.raises(qg.InvalidInputError, match="problem: expected a JSON tree"):
        qg.verify(cert)


def test_exponents_up_to_the_bound_are_read_exactly():
    cert = tampered(NOT_QI, set_(("problem", "plant", "A", 0, 2), "1e4300"))
    assert qg.verify(cert).valid


def test_cli_exit_codes_and_messages(tmp_path, capsys):
    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    good.write_text(json.dumps(NOT_QI))
    bad.write_text(json.dumps(tampered(QI, set_(("problem",), FORGETTING.to_dict()))))
    assert main(["verify", str(good)]) == 0
    out, err = capsys.readouterr()
    assert out.startswith(f"{good}: valid: not QI, proved") and err == ""
    assert main(["verify", str(bad)]) == 1
    out, err = capsys.readouterr()
    assert out == f"{bad}: INVALID: the structure is not QI: S CB S is nonzero at (4, 2) " \
                  "where S is 0 (input 0 at time 2, output 2 at time 0)\n" and err == ""
    assert main(["verify", "--verbose", str(good)]) == 0
    out, _ = capsys.readouterr()
    assert out.count("  ok: ") == len(qg.verify(good).checks)


def test_the_verifier_imports_nothing_of_the_checker():
    """verifier.py imports only the standard library (no numpy), qigraph.errors and the
    file reader (qigraph.io, and qigraph.limits for the bounded read)."""
    tree = ast.parse((ROOT / "qigraph" / "verifier.py").read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            imported.add(("." * node.level) + (node.module or ""))
        elif isinstance(node, ast.Import):
            imported.update(alias.name for alias in node.names)
    assert imported <= {"__future__", "json", "math", "operator", "dataclasses", "fractions",
                        "functools", "itertools", "pathlib", "re", ".errors", ".io",
                        ".limits"}, imported
    attributes = {node.attr for node in ast.walk(tree) if isinstance(node, ast.Attribute)}
    assert not attributes & {"markov_pattern", "markov_patterns", "stacked_cb",
                             "stacked_cb_pattern", "blocks", "block", "nonzero_blocks"}


# -- values of any length: read exactly, abbreviated in messages (issue 9) -----------------

def long_certificate(*, horizon: int = 50) -> dict:
    """A not-QI certificate whose witness value has thousands of digits: A = [[1e100]],
    B = C = [[1]], blocks (0, 0) and (N-1, N-1), so L CB L' = (C A^(N-2) B) = 10^(100(N-2))
    at (N-1, 0).  qg.certify writes it for A = [[2]]; A and the values are set here."""
    N = horizon
    plant = qg.Plant([[2]], [[1]])
    structure = qg.InformationStructure.from_blocks({(0, 0): [[1]], (N - 1, N - 1): [[1]]},
                                                    horizon=N, inputs=1, outputs=1)
    cert = qg.certify(plant, structure)
    cert["problem"]["plant"]["A"] = [["1e100"]]
    cert["witness"]["value"] = 10 ** (100 * (N - 2))
    cert["nonconvexity"]["value"] = -10 ** (100 * (N - 2))
    return cert


LONG = long_certificate()
TEN_4800 = "1" + "0" * 4800  # the witness value, 4801 digits


def as_text(cert: dict, **values: str) -> str:
    """``cert`` as JSON text, with the witness and nonconvexity values written as the given
    literal texts (json.dumps cannot write an integer beyond Python's digit limit)."""
    tree = copy.deepcopy(cert)
    tree["witness"]["value"], tree["nonconvexity"]["value"] = 111111, 222222
    text = json.dumps(tree)
    return text.replace("111111", values["witness"]).replace("222222", values["nonconvexity"])


def test_a_witness_of_4801_digits_verifies():
    result = qg.verify(LONG)
    assert result.valid, result.reason
    assert "(C A^48 B)[0, 0] = 10000000000000000000... (4801 digits) is nonzero" in result.checks
    assert "Q (I + CB Q)^-1 at the midpoint Q = (Q(L1) + Q(L2))/2 = -10000000000000000000... " \
           "(4801 digits) at (49, 0), nonzero" in result.checks
    assert max(map(len, result.checks)) < 200


@pytest.mark.parametrize("witness, nonconvexity", [
    (TEN_4800, "-" + TEN_4800),                                  # JSON integer literals
    (f'"{TEN_4800}"', f'"-{TEN_4800}"'),                         # digit strings
    (f'"{TEN_4800}0/10"', f'"-{TEN_4800}/1"'),                   # "p/q" strings, unreduced
    (f'"+{TEN_4800}.000"', f'"-{TEN_4800[:501]}e4300"'),         # decimal and exponent forms
], ids=["integers", "strings", "rationals", "decimals"])
def test_long_values_are_read_exactly_in_every_form(tmp_path, capsys, witness, nonconvexity):
    path = tmp_path / "long.cert.json"
    path.write_text(as_text(LONG, witness=witness, nonconvexity=nonconvexity))
    assert qg.verify(path).valid
    assert main(["verify", str(path)]) == 0
    out, err = capsys.readouterr()
    assert out.startswith(f"{path}: valid: not QI, proved") and err == ""


@pytest.mark.parametrize("witness, nonconvexity, reason", [
    (TEN_4800[:2400] + "1" + TEN_4800[2401:], "-" + TEN_4800,
     "L CB L' at (49, 0) is 10000000000000000000... (4801 digits), not the claimed "
     "10000000000000000000... (4801 digits) (they differ by -10000000000000000000... "
     "(2401 digits))"),
    (TEN_4800, f'"-{TEN_4800[:-1]}3"',
     "at (49, 0) is -10000000000000000000... (4801 digits), not the claimed "
     "-10000000000000000000... (4801 digits) (they differ by 3)"),
    (f'"{TEN_4800}/3"', "-" + TEN_4800,
     "L CB L' at (49, 0) is 10000000000000000000... (4801 digits), not the claimed "
     "10000000000000000000... (4801 digits)/3"),
    ("2" + TEN_4800[1:], "-" + TEN_4800,
     "L CB L' at (49, 0) is 10000000000000000000... (4801 digits), not the claimed "
     "20000000000000000000... (4801 digits)"),
], ids=["one digit of the witness", "last digit of the nonconvexity", "a denominator",
        "the first digit"])
def test_a_long_value_with_one_digit_changed_is_invalid(tmp_path, capsys, witness,
                                                        nonconvexity, reason):
    path = tmp_path / "long.cert.json"
    path.write_text(as_text(LONG, witness=witness, nonconvexity=nonconvexity))
    result = qg.verify(path)
    assert not result.valid and reason in result.reason, result.reason
    assert main(["verify", str(path)]) == 1
    out, err = capsys.readouterr()
    assert out == f"{path}: INVALID: {result.reason}\n" and err == ""
    assert len(out) < 300


def test_a_plant_changed_in_a_late_digit_is_caught():
    cert = tampered(LONG, set_(("problem", "plant", "A"), [["10000000000000000000001e78"]]))
    result = qg.verify(cert)  # A = 1e100 + 1e78: A^48 is 1e4800 + 48e4778 + ...
    assert not result.valid
    assert result.reason.startswith("L CB L' at (49, 0) is 10000000000000000000... (4801 "
                                    "digits), not the claimed"), result.reason


def test_a_plant_holding_1e4300_verifies(capsys, tmp_path):
    """Issue 9: verify of a valid certificate whose plant holds "1e4300" exited 1."""
    plant = qg.Plant([[2]], [[1]])
    structure = qg.InformationStructure.from_blocks({(0, 0): [[1]], (2, 2): [[1]]},
                                                    horizon=3, inputs=1, outputs=1)
    cert = qg.certify(plant, structure)
    cert["problem"]["plant"]["A"] = [["1e4300"]]
    cert["witness"]["value"] = "1e4300"
    cert["nonconvexity"]["value"] = "-1" + "0" * 4300
    path = tmp_path / "big.cert.json"
    path.write_text(json.dumps(cert))
    assert main(["verify", "--verbose", str(path)]) == 0
    out, err = capsys.readouterr()
    assert "  ok: (C A^1 B)[0, 0] = 10000000000000000000... (4301 digits) is nonzero\n" in out
    assert err == "" and max(map(len, out.splitlines())) < 300
    cert["nonconvexity"]["value"] = "-1" + "0" * 4299 + "1"
    assert not qg.verify(cert).valid


def test_long_rationals_in_the_sparse_matrices():
    """L = x E_{49,49} with x = 7^6000 / 3^6000, both parts beyond Python's digit limit:
    L CB L' = x 10^4800 at (49, 0); written here with the decimal module, not with the
    verifier's own conversions."""
    from decimal import Decimal

    p, q = (str(Decimal(b ** 6000)) for b in (7, 3))
    assert len(p) > 4300 and len(q) > 2800
    x = f"{p}/{q}"
    cert = tampered(LONG, set_(("witness", "L"), [[49, 49, x]]))
    cert["witness"]["value"] = f"{p}{'0' * 4800}/{q}"
    assert qg.verify(cert).valid, qg.verify(cert).reason
    changed = tampered(cert, set_(("witness", "L"), [[49, 49, f"{p[:-1]}{(int(p[-1]) + 1) % 10}"
                                                      f"/{q}"]]))
    result = qg.verify(changed)
    assert not result.valid and "not the claimed" in result.reason, result.reason
    outside = tampered(cert, set_(("witness", "L"), [[49, 0, x]]))
    reason = qg.verify(outside).reason
    assert reason.startswith(f"L is not in Sparse(S): L(49, 0) = {p[:20]}... ({len(p)} "
                             f"digits)/{q[:20]}... ({len(q)} digits) but S(49, 0) = 0"), reason


def test_the_digit_limit_is_neither_needed_nor_changed():
    import sys

    before = sys.get_int_max_str_digits()
    try:
        sys.set_int_max_str_digits(640)  # the smallest limit Python allows
        assert qg.verify(LONG).valid
        assert sys.get_int_max_str_digits() == 640
    finally:
        sys.set_int_max_str_digits(before)


def test_a_long_integer_where_a_count_goes_is_said_short():
    result = qg.verify(tampered(QI, set_(("inequalities",), 5 * 10 ** 5000)))
    assert result.reason == "50000000000000000000... (5001 digits) inequalities recorded, " \
                            "but Theorem 1 has 5 for horizon 3"


def test_a_long_integer_in_a_problem_tree_is_the_readers_to_judge():
    """A Python int beyond the digit limit in the problem is written as the JSON integer
    literal it stands for, and the problem reader decides: bad input naming the problem, or
    a result; never a crash."""
    cert = tampered(NOT_QI, set_(("problem", "plant", "A", 0, 0), 10 ** 5000))
    try:
        result = qg.verify(cert)
    except qg.InvalidInputError as exc:
        assert exc.key.startswith("problem"), exc
    else:
        assert not result.valid


@settings(max_examples=examples(100))
@given(st.integers(0, 10 ** 12000) | st.integers(0, 10 ** 700) | st.integers(0, 10 ** 32),
       st.integers(0, 3000))
@example(10 ** 30 - 1, 0)
@example(10 ** 30, 0)
@example(10 ** 1024, 1)
@example(10 ** 1024 - 1, 0)
def test_digit_conversions_of_any_length(n, zeros):
    """The verifier's own conversions against the decimal module (exact at any length),
    across chunk boundaries, and with leading zeros."""
    from decimal import Decimal

    from qigraph.verifier import _digits, _parse_digits, _show_number

    text = str(Decimal(n))
    assert _digits(n) == text
    assert _parse_digits("0" * zeros + text) == n
    shown = _show_number(-n)
    if len(text) <= 30:
        assert shown == str(-n)
    else:
        assert shown == f"-{text[:20]}... ({len(text)} digits)"


def test_abbreviations_at_every_length_and_power_boundary():
    from decimal import Decimal

    from qigraph.verifier import _show_number

    for k in range(25, 400):
        for n in (10 ** k - 1, 10 ** k, 10 ** k + 1, 2 ** k, 3 ** k, 7 ** k - 1):
            text = str(Decimal(n))
            expected = text if len(text) <= 30 else f"{text[:20]}... ({len(text)} digits)"
            assert _show_number(n) == expected, n


# -- the fast paths against the definition ---------------------------------------------------

@settings(max_examples=examples(100))
@given(st.integers(1, 40), st.integers(0, 700), st.integers(1, 2 ** 10), st.data())
def test_bool_product_is_the_boolean_product(rows, inner, group, data):
    """The Four-Russians product, with its runs of full bytes (dense rows), against sets,
    across byte and table-group boundaries (the group size is drawn small, so that small
    matrices cross several groups)."""
    import qigraph.verifier as V

    density = data.draw(st.sampled_from((0.02, 0.3, 0.9, 0.99, 1.0)))
    rng = __import__("random").Random(data.draw(st.integers(0, 2 ** 32)))
    width = data.draw(st.integers(1, 200))
    right = [sum(1 << s for s in range(width) if rng.random() < density) for _ in range(inner)]
    left = [sum(1 << l for l in range(inner) if rng.random() < density)  # noqa: E741
            for _ in range(rows)]
    saved = V._GROUP
    try:
        V._GROUP = 1 + group % 70
        out = V._bool_product(left, right)
    finally:
        V._GROUP = saved
    expected = [0] * rows
    for i, x in enumerate(left):
        for l in range(inner):  # noqa: E741
            if x >> l & 1:
                expected[i] |= right[l]
    assert out == expected


@settings(max_examples=examples(100))
@given(st.data())
def test_the_qi_test_finds_the_definitions_first_violation(data):
    """A QI certificate (for the closure of a drawn structure), its problem swapped for
    the structure itself or a weakened closure: verify accepts exactly when Definition 2
    holds, and otherwise names the first violated entry (row-major), as the definition
    does."""
    from .strategies import cases

    case = data.draw(cases(modes=("random", "near"), horizons=(1, 2, 3, 4, 6)))
    plant, structure = case.plant, case.structure
    cert = qg.certify(plant, qg.closure(plant, structure))
    assert cert["qi"] and qg.verify(cert).valid
    cert["problem"] = qg.Problem(plant, structure).to_dict()
    result = qg.verify(cert)
    violated = definition.violated_entries(plant, structure)
    assert result.valid == (not violated), result.reason
    if violated:
        m, p = plant.m, plant.p
        r, s = min((k * m + a, j * p + b) for k, j, a, b in violated)
        assert f"S CB S is nonzero at {(r, s)} where S is 0" in result.reason, result.reason


@settings(max_examples=examples(60))
@given(st.data())
def test_the_markov_patterns_are_the_definitions(data):
    """Recorded patterns with one bit flipped are caught at that bit, with the exact value
    of C A^g B there (Markov parameters propagated over the nonzeros of A and C, against
    tests/definition.py's dense Fraction products)."""
    from .strategies import any_plants

    plant = data.draw(any_plants())
    N = data.draw(st.integers(2, 7))
    structure = qg.closure(plant, data.draw(structures(m=plant.m, p=plant.p, horizon=N,
                                                       kind="blocks")))
    cert = qg.certify(plant, structure)
    assert qg.verify(cert).valid
    g = data.draw(st.integers(0, N - 2))
    c, d = data.draw(st.integers(0, plant.p - 1)), data.draw(st.integers(0, plant.m - 1))
    cert["markov_patterns"][g][c][d] ^= 1
    value = definition.markov_parameters(plant, g + 1)[g][c][d]
    assert qg.verify(cert).reason == (
        f"recorded Delta_{g}[{c}, {d}] = {cert['markov_patterns'][g][c][d]}, but "
        f"(C A^{g} B)[{c}, {d}] = {value}")


def test_a_larger_qi_certificate_crosses_the_table_groups():
    """m = 12, N = 45 (552 rows: more than one group of byte positions), a closed banded
    structure: valid; with one entry of S removed, verify names the first violated entry
    that Definition 2 finds (here with numpy integer products of the stacked matrices)."""
    import numpy as np

    rng = np.random.default_rng(1)
    m, N = 12, 45
    plant = qg.Plant(np.eye(m, dtype=int) + np.eye(m, k=1, dtype=int), np.eye(m, dtype=int))
    S = np.zeros((m * (N + 1), m * (N + 1)), dtype=bool)
    for k in range(N):
        lo = max(0, k - 3)
        S[k * m:(k + 1) * m, lo * m:(k + 1) * m] = rng.random((m, (k + 1 - lo) * m)) < 0.3
    closed = qg.closure(plant, qg.InformationStructure.from_stacked(S, horizon=N, inputs=m,
                                                                    outputs=m))
    cert = qg.certify(plant, closed)
    assert qg.verify(cert).valid
    stacked = closed.stacked().copy()
    r, s = map(int, np.argwhere(stacked[m * 30:])[5])
    stacked[m * 30 + r, s] = False
    weaker = qg.InformationStructure.from_stacked(stacked, horizon=N, inputs=m, outputs=m)
    cert["problem"] = qg.Problem(plant, weaker).to_dict()
    # A = I + J (J the shift): A^g = sum_i binom(g, i) J^i, so Delta_g is 1 iff 0 <= d - c <= g
    offset = np.subtract.outer(np.arange(m), np.arange(m))  # c - d
    deltas = [(-offset >= 0) & (-offset <= g) for g in range(N)]
    cb = np.zeros((m * (N + 1), m * (N + 1)), dtype=np.int64)
    for h in range(N + 1):
        for l in range(h):  # noqa: E741 - the paper's l
            cb[h * m:(h + 1) * m, l * m:(l + 1) * m] = deltas[h - l - 1]
    S_int = stacked.astype(np.int64)
    outside = ((S_int @ cb @ S_int) > 0) & ~stacked
    assert outside.any()
    first = tuple(map(int, np.argwhere(outside)[0]))
    result = qg.verify(cert)
    assert not result.valid
    assert f"S CB S is nonzero at {first} where S is 0" in result.reason, result.reason


# -- reading: the problem handed to the reader as its own text --------------------------------

@pytest.mark.parametrize("dump", [
    lambda c: json.dumps(c, indent=2),
    lambda c: json.dumps(dict(reversed(list(c.items()))), separators=(",", ":")),
    lambda c: json.dumps(c).replace('"problem"', '"\\u0070roblem"'),
    lambda c: "\n\t " + json.dumps(c) + " \r\n",
], ids=["indented", "problem last, compact", "escaped key", "surrounding space"])
def test_any_json_layout_reads_the_same(tmp_path, dump):
    for cert in (NOT_QI, QI, tampered(NOT_QI, set_(("problem", "structure", "blocks", 0,
                                                     "comment"), "{not a brace}"))):
        path = tmp_path / "cert.json"
        path.write_text(dump(cert))
        try:
            expected = qg.verify(cert)
        except qg.InvalidInputError as exc:
            with pytest.raises(qg.InvalidInputError) as found:
                qg.verify(path)
            assert str(found.value) == f"{path}: {exc}"
        else:
            assert qg.verify(path) == expected


MALFORMED_PROBLEM = [
    # (name, edit of the JSON text, substrings of the one-line message)
    ("a missing value inside the problem", lambda t: t.replace('"A": [[0, 0, 1]', '"A": [[0,, 1]'),
     ["file: expected a JSON certificate, found Expecting value at line 1 column"]),
    ("a [control] section with an escaped key",
     lambda t: t.replace('"structure":', '"c\\u006fntrol": {}, "structure":'),
     ["problem.control: expected no [control] section"]),
    ("an unclosed problem", lambda t: t[:t.index('"qi"')], ["file: expected a JSON certificate"]),
    ("a repeated problem", lambda t: t.replace('"qi":', '"problem": {}, "qi":'),
     ["problem: expected each key once in an object"]),
    ("trailing data", lambda t: t + " {}", ["file: expected a JSON certificate, found Extra data"]),
]


@pytest.mark.parametrize("name, edit, expected", MALFORMED_PROBLEM,
                         ids=[b[0] for b in MALFORMED_PROBLEM])
def test_a_malformed_problem_is_located_in_the_file(tmp_path, capsys, name, edit, expected):
    path = tmp_path / "cert.json"
    path.write_text(edit(text_of(NOT_QI)))
    assert main(["verify", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and "Traceback" not in err, err
    for part in expected:
        assert part in err, (part, err)
