"""``qigraph explain`` and :func:`qigraph.explain`: every violated entry gets its
chain, the chain is a real path of the time-expanded graph without the direct edge, the
grouping counts are right, and the closure's additions are listed."""

from __future__ import annotations

import json

import numpy as np
from hypothesis import given, settings

import qigraph as qg
from qigraph.cli import main
from qigraph.explanation import Chain, explain
from qigraph.graph import from_patterns

from . import definition
from .cli import ROOT, at_root  # noqa: F401 (at_root: autouse)
from .strategies import cases, examples

FORGETTING = "examples/not-qi-forgetting.toml"
EXAMPLE_1 = "examples/paper-example-1.toml"


@settings(max_examples=examples(40))
@given(cases(modes=("near", "random")))
def test_chains_are_paths_without_the_direct_edge(case):
    plant, structure = case.plant, case.structure
    why = explain(plant, structure)
    expected = definition.violated_entries(plant, structure)
    assert why.qi == (not expected)
    assert [c.violation.entry for c in why.chains] == sorted(expected)
    assert [c.violation for c in why.chains] == list(qg.check(
        plant, structure, method="product", max_violations=None).violations)
    assert why.witnesses.size == len(expected) and why.witnesses.dtype.names == tuple("khgjacdb")
    deltas = definition.markov_patterns(plant, max(structure.horizon - 1, 0))
    G = from_patterns(structure, deltas)
    for chain in why.chains:
        nodes = chain.path
        kinds = [G.edges[u, v]["kind"] for u, v in zip(nodes, nodes[1:], strict=False)]
        assert kinds == ["information", "plant", "information"]
        assert G.edges[nodes[1], nodes[2]]["g"] == chain.violation.g
        assert not G.has_edge(*chain.missing) and chain.missing == (nodes[0], nodes[3])
    groups = why.blocks()
    assert [c for chains in groups.values() for c in chains] == list(why.chains)
    assert all(c.violation.k == k and c.violation.j == j
               for (k, j), chains in groups.items() for c in chains)
    closed = definition.closure(definition.stacked_s(structure),
                                definition.struct_cb(definition.stacked_cb(plant,
                                                                           structure.horizon)))
    m, p = structure.inputs, structure.outputs
    added = sorted((r // m, s // p, r % m, s % p) for r, s in
                   map(tuple, np.argwhere(closed & ~definition.stacked_s(structure))))
    assert list(why.added) == added
    assert expected <= set(why.added)  # every violated entry is information the closure adds
    obj = why.to_dict()
    assert json.loads(json.dumps(obj)) == obj
    assert obj["violated_entries"] == len(expected)
    assert [(b["k"], b["j"], b["missing"]) for b in obj["blocks"]] == [
        (k, j, len(c)) for (k, j), c in groups.items()]


def test_forgetting_text(capsys):
    code = main(["explain", FORGETTING])
    out, err = capsys.readouterr()
    assert code == 1 and err == ""
    assert out.splitlines() == [
        f"{FORGETTING}: NOT QI (exact arithmetic, method product): 1 violated entry of S in "
        "1 block",
        "  S_{2,0}: 1 missing entry",
        "    S_{2,0}[0, 2] = 0 but (S_{2,2} Delta_0 S_{1,0})[0, 2] = 1:",
        "      input 0 at time 2 knows output 1 at time 2; that output is moved by input 0 at "
        "time 1 (Delta_0[1, 0] = 1); input 0 at time 1 knew output 2 at time 0; but input 0 at "
        "time 2 does not know output 2 at time 0.",
        "      path: ('y', 2, 0) -information-> ('u', 0, 1) -plant, Delta_0-> ('y', 1, 2) "
        "-information-> ('u', 0, 2); no edge ('y', 2, 0) -> ('u', 0, 2)",
        "  Information that would restore convexity (the QI closure adds 1 entry):",
        "    S_{2,0}[0, 2]: input 0 at time 2 would know output 2 at time 0",
    ]


def test_json_and_qi_exit_codes(capsys):
    assert main(["explain", EXAMPLE_1, "--format", "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["qi"] is True and obj["blocks"] == [] and obj["closure_adds"] == []
    assert main(["explain", FORGETTING, "--format", "json"]) == 1
    obj = json.loads(capsys.readouterr().out)
    assert obj["file"] == FORGETTING and obj["violated_entries"] == 1
    assert obj["blocks"][0]["entries"][0]["path"] == [["y", 2, 0], ["u", 0, 1], ["y", 1, 2],
                                                      ["u", 0, 2]]
    assert obj["closure_adds"] == [{"k": 2, "j": 0, "a": 0, "b": 2}]
    assert main(["explain", EXAMPLE_1]) == 0
    assert "nothing to explain" in capsys.readouterr().out


def test_many_violations_are_grouped_and_counted(capsys, tmp_path):
    """A delayed chain that forgets everything from the past: many missing entries per block,
    three spelled out, the rest counted."""
    plant = qg.Plant([[1, 1], [0, 1]], [[1, 0], [0, 1]])
    structure = qg.InformationStructure.from_blocks(
        {(k, k): [[1, 1], [1, 1]] for k in range(5)}, horizon=5, inputs=2, outputs=2)
    why = explain(plant, structure)
    counts = {key: len(c) for key, c in why.blocks().items()}
    assert sum(counts.values()) == len(definition.violated_entries(plant, structure))
    assert max(counts.values()) == 4
    path = tmp_path / "forgetful.json"
    qg.dump(qg.Problem(plant, structure), path)
    assert main(["explain", str(path), "--per-block", "1"]) == 1
    out = capsys.readouterr().out
    assert out.count("... and 3 more in this block") == sum(1 for c in counts.values() if c == 4)


def test_chain_of_a_violation():
    v = qg.Violation(k=3, h=2, g=1, j=0, a=1, c=0, d=2, b=1)
    chain = Chain.of(v)
    assert chain.path == (("y", 1, 0), ("u", 2, 0), ("y", 0, 2), ("u", 1, 3))
    assert chain.to_dict()["chain"] == v.describe()


def test_bad_input_exits_2(capsys, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("[]")
    assert main(["explain", str(bad)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(f"qigraph: error: {bad}: file: expected a table")


def test_structural_arithmetic_says_what_it_means(capsys):
    """examples/cancellation.toml: QI exactly, not QI structurally (a cancellation)."""
    assert main(["explain", "examples/cancellation.toml"]) == 0
    capsys.readouterr()
    assert main(["explain", "examples/cancellation.toml", "--arithmetic", "structural"]) == 1
    out = capsys.readouterr().out
    assert "NOT QI (structural arithmetic" in out and "generic plants" in out


def test_numeric_arithmetic_names_its_tolerance(capsys):
    assert main(["explain", "examples/cancellation.toml", "--arithmetic", "numeric"]) == 0
    assert f"(numeric arithmetic, rtol {qg.NUMERIC_RTOL:g}, method" in capsys.readouterr().out
    assert main(["explain", FORGETTING, "--arithmetic", "numeric", "--format", "json"]) == 1
    assert json.loads(capsys.readouterr().out)["tolerance"] == qg.NUMERIC_RTOL
    assert "tolerance" not in explain(*_problem(FORGETTING)).to_dict()


def _problem(path):
    problem = qg.load(path)
    return problem.plant, problem.structure
