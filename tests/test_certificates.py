"""Certificates (DESIGN.md, Certificates): every certificate qigraph writes verifies, and its
claims hold when recomputed by a third party (the definition of :mod:`tests.definition`
for the witness, sympy's exact matrix inverse for the non-convexity witness)."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest
import sympy
from hypothesis import event, given, settings

import qigraph as qg
from qigraph.certificates import FORMAT, certify, write_certificate
from qigraph.cli import main
from qigraph.report import theorem_count

from . import definition
from .strategies import cases, examples

ROOT = Path(__file__).resolve().parents[1]
FORGETTING = ROOT / "examples/not-qi-forgetting.toml"
EXAMPLE_1 = ROOT / "examples/paper-example-1.toml"


def entries_to_matrix(entries, shape) -> list[list[Fraction]]:
    out = [[Fraction(0)] * shape[1] for _ in range(shape[0])]
    for r, s, x in entries:
        out[r][s] = Fraction(x)
    return out


def test_forgetting_certificate_is_the_single_entry_construction():
    """Example 1 with y_0^3 forgotten (examples/not-qi-forgetting.toml): the violation
    (2, 2, 0, 0, 0, 1, 0, 2) gives L = E_{4,7}, L' = E_{2,2} (m = 2, p = 3) and
    L CB L' = (C B)[1, 0] E_{4,2} = E_{4,2}; the midpoint of Q(2 E_{4,7}) = 2 E_{4,7} and
    Q(2 E_{2,2}) = 2 E_{2,2} maps back to E_{4,7} + E_{2,2} - E_{4,2} (hand computation)."""
    problem = qg.load(FORGETTING)
    cert = certify(problem.plant, problem.structure)
    assert cert["format"] == FORMAT and cert["qi"] is False and cert["arithmetic"] == "exact"
    assert cert["problem"] == problem.to_dict()
    assert cert["violation"] == {"k": 2, "h": 2, "g": 0, "j": 0, "a": 0, "c": 1, "d": 0, "b": 2}
    assert cert["witness"] == {"L": [[4, 7, 1]], "Lprime": [[2, 2, 1]], "entry": [4, 2],
                               "value": 1}
    assert cert["nonconvexity"] == {"L1": [[4, 7, 2]], "L2": [[2, 2, 2]], "entry": [4, 2],
                                    "value": -1}
    assert json.loads(json.dumps(cert)) == cert  # JSON-ready as is


def test_qi_certificate_records_the_markov_patterns_and_the_inequalities():
    problem = qg.load(EXAMPLE_1)
    cert = certify(problem.plant, problem.structure)
    assert cert["qi"] is True and "witness" not in cert
    assert cert["inequalities"] == 5  # the paper checks five inequalities by hand
    assert cert["markov_patterns"] == [[[1, 0], [1, 0], [0, 1]], [[0, 1], [1, 0], [1, 0]]]
    assert qg.verify(cert).valid


def test_theorem_count_matches_theorem_inequalities():
    plant = qg.Plant([[1]], [[1]])
    for N in range(1, 7):
        assert theorem_count(N) == len(qg.theorem_inequalities(plant, qg.sensing([[1]],
                                                                                 horizon=N)))


@pytest.mark.parametrize("arithmetic", ["structural", "numeric", "float"])
def test_only_exact_certificates(arithmetic):
    problem = qg.load(FORGETTING)
    with pytest.raises(qg.InvalidInputError, match="arithmetic: expected exact"):
        certify(problem.plant, problem.structure, arithmetic=arithmetic)


def test_mismatched_plant_and_structure_are_bad_input():
    with pytest.raises(qg.InvalidInputError, match="structure: expected blocks of shape"):
        certify(qg.Plant([[0]], [[1, 1]]), qg.sensing([[1]], horizon=2))


def midpoint_maps_back(cb, S, L1, L2):
    """sympy: Q(L) = L (I - CB L)^-1, midpoint, Q (I + CB Q)^-1, with exact inverses."""
    G = sympy.Matrix(cb)
    eye = sympy.eye(G.shape[0])

    def Q(L):
        L = sympy.Matrix(L)
        return L * (eye - G * L).inv()

    M = (Q(L1) + Q(L2)) / 2
    return M * (eye + G * M).inv()


@settings(max_examples=examples(20))
@given(cases())
def test_certificates_of_random_structures_verify(case):
    cert = certify(case.plant, case.structure)
    result = qg.verify(cert)
    assert result.valid, result.reason
    assert cert["qi"] == definition.is_qi(case.plant, case.structure)


@settings(max_examples=examples(40))
@given(cases(modes=("near", "random"), horizons=(3, 4, 2, 5)))
def test_certificates_of_nearly_qi_structures_verify_and_their_claims_hold(case):
    plant, structure = case.plant, case.structure
    cert = certify(plant, structure)
    result = qg.verify(cert)
    assert result.valid, result.reason
    assert cert["qi"] == definition.is_qi(plant, structure)
    event("QI" if cert["qi"] else "not QI")
    if cert["qi"]:
        N = structure.horizon
        assert cert["inequalities"] == theorem_count(N)
        assert cert["markov_patterns"] == [d.astype(int).tolist() for d in
                                           definition.markov_patterns(plant, max(N - 1, 0))]
        return
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    shape = (m * (N + 1), p * (N + 1))
    cb = definition.stacked_cb(plant, N)
    S = definition.stacked_s(structure)
    w = cert["witness"]
    L, Lp = (entries_to_matrix(w[key], shape) for key in ("L", "Lprime"))
    for M in (L, Lp):  # both in Sparse(S)
        assert all(S[r, s] for r, row in enumerate(M) for s, x in enumerate(row) if x)
    outside = definition.product_outside(L, cb, Lp, S)
    assert outside == {tuple(w["entry"]): Fraction(w["value"])}
    nc = cert["nonconvexity"]
    if shape[1] <= 15:  # sympy's inverse, for the small ones
        event("non-convexity checked with sympy")
        K = midpoint_maps_back(cb, S, entries_to_matrix(nc["L1"], shape),
                               entries_to_matrix(nc["L2"], shape))
        r, s = nc["entry"]
        assert not S[r, s] and K[r, s] == sympy.Rational(str(Fraction(nc["value"])))


def test_write_certificate_and_the_cli(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "forgetting.cert.json"
    code = main(["certify", "examples/not-qi-forgetting.toml", "--out", str(out)])
    text, err = capsys.readouterr()
    assert code == 1 and err == ""
    assert text.startswith("examples/not-qi-forgetting.toml: NOT QI; certificate ")
    problem = qg.load(FORGETTING)
    assert json.loads(out.read_text()) == certify(problem.plant, problem.structure)
    code = main(["certify", "examples/paper-example-1.toml", "--out", str(out)])
    text, err = capsys.readouterr()
    assert code == 0 and "QI; certificate" in text
    assert qg.verify(out).valid


def test_certify_cli_bad_input_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant]\nA = [[1]]\n")
    code = main(["certify", str(bad), "--out", str(tmp_path / "c.json")])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(f"qigraph: error: {bad}: structure: expected a value")
    assert not (tmp_path / "c.json").exists()
    code = main(["certify", str(FORGETTING), "--out", str(tmp_path / "no" / "c.json")])
    out, err = capsys.readouterr()
    assert code == 2 and "--out: expected a path in an existing directory" in err


def test_write_certificate_round_trips(tmp_path):
    problem = qg.load(FORGETTING)
    cert = certify(problem.plant, problem.structure)
    write_certificate(cert, tmp_path / "c.json")
    assert json.loads((tmp_path / "c.json").read_text()) == cert


@pytest.mark.parametrize("name", ["not-qi-forgetting", "paper-example-1"])
def test_example_certificates_are_what_certify_writes_and_verify(name):
    """examples/*.cert.json (shown in docs/certificates.rst) do not drift from certify."""
    path = ROOT / "examples" / f"{name}.cert.json"
    problem = qg.load(ROOT / "examples" / f"{name}.toml")
    assert json.loads(path.read_text()) == certify(problem.plant, problem.structure)
    assert qg.verify(path).valid
