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
from hypothesis import given, settings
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
     ["problem.plant.A[0][0]", "decimal exponent of at most 4300", "found '1e-4301'"]),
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
