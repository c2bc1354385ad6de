"""Robust QI under lost receptions and memory faults (qigraph.drops), against the
enumeration of every realization."""

from __future__ import annotations

import itertools
import json
import random

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import qigraph as qg
from proofs.robust_drops import random_case, smallest_breaking
from qigraph.drops import as_events, realize, receive_events, robust_closure, robust_qi
from qigraph.qi import decide

from . import definition
from .cli import at_root, run  # noqa: F401 - at_root is a fixture

SIZES = [(3, 1, 1), (3, 2, 1), (3, 1, 2), (4, 2, 2), (4, 1, 1)]


def theorem(plant):
    return lambda s: decide(plant, s, method="theorem")


def case(seed: int):
    rng = random.Random(seed)
    N, m, p = SIZES[seed % len(SIZES)]
    return random_case(rng, N=N, m=m, p=p, events=rng.randint(1, 6))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), faults=st.integers(0, 1))
@example(seed=0, faults=0)
@example(seed=3, faults=1)
def test_margin_and_smallest_breaking_set_equal_enumeration(seed, faults):
    plant, s = case(seed)
    found = smallest_breaking(theorem(plant), s, drops=None, faults=faults)
    r = robust_qi(plant, s, drops="max", faults=faults)
    assert r.margin == (r.receives if found is None else found[0] - 1)
    assert r.robust == (found is None)
    if found is not None:
        assert len(r.lost) == found[0]  # no smaller set breaks: the enumeration is by size
        assert not decide(plant, realize(s, lost=r.lost, forgotten=r.forgotten))
        assert r.violation is not None
    for D in range(0, 3):
        assert robust_qi(plant, s, drops=D, faults=faults).robust == (
            smallest_breaking(theorem(plant), s, drops=D, faults=faults) is None)


def test_a_self_witness_survives_only_across_a_planned_forget():
    # one input, one output, Delta_0 = 1: S_{2,1} Delta_0 S_{1,0} <= S_{2,0} has d = a.
    plant = qg.Plant([[0]], [[1]])
    kept = qg.events(horizon=3, inputs=1, outputs=1, measure=[(0, 0, 0), (1, 0, 0)],
                     receive=[(2, 0, 1, 0), (2, 0, 0, 0)])
    # dropping (2,0,0,0) does nothing: y_0 is remembered from time 0
    assert robust_qi(plant, kept, drops="max").margin == 2
    again = qg.events(horizon=3, inputs=1, outputs=1, measure=[(0, 0, 0), (1, 0, 0)],
                      receive=[(2, 0, 1, 0), (2, 0, 0, 0)], forget=[(2, 0, 0, 0)])
    r = robust_qi(plant, again, drops="max")
    assert (r.margin, r.lost) == (0, ((2, 0, 0, 0),))
    assert smallest_breaking(theorem(plant), again, drops=None)[0] == 1


@pytest.mark.parametrize("seed", range(12))
def test_tiny_cases_against_definition_2(seed):
    plant, s = case(seed * 5)  # (3, 1, 1) structures
    oracle = lambda x: definition.is_qi(plant, x)  # noqa: E731
    found = smallest_breaking(oracle, s, drops=None, faults=seed % 2)
    r = robust_qi(plant, s, drops="max", faults=seed % 2)
    assert r.margin == (r.receives if found is None else found[0] - 1)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), D=st.integers(0, 2), faults=st.integers(0, 1))
@example(seed=0, D=0, faults=1)
def test_design_is_robust(seed, D, faults):
    plant, s = case(seed)
    design = robust_closure(plant, s, drops=D, faults=faults)
    assert smallest_breaking(theorem(plant), design, drops=D, faults=faults) is None
    assert design.parameters["receive"] == s.parameters["receive"]
    assert (s.stacked() <= design.stacked()).all()


def reliable_facts(structure, reliable):
    return qg.events(horizon=structure.horizon, inputs=structure.inputs,
                     outputs=structure.outputs, reliable=reliable).stacked()


@pytest.mark.parametrize("seed", [0, 5, 10, 15, 20, 25])
def test_design_is_least(seed):
    """Every reliable addition that makes all realizations QI knows the design's facts."""
    plant, s = case(seed)  # N = 3, m = p = 1: 6 possible reliable receptions
    D = seed % 3
    design = robust_closure(plant, s, drops=D)
    least = reliable_facts(s, design.parameters["reliable"])
    slots = [(k, 0, j, 0) for k in range(3) for j in range(k + 1)]
    for size in range(len(slots) + 1):
        for chosen in itertools.combinations(slots, size):
            other = qg.events(horizon=3, inputs=1, outputs=1, reliable=list(chosen),
                              **{k: list(v) for k, v in s.parameters.items()
                                 if k != "reliable"})
            if smallest_breaking(theorem(plant), other, drops=D) is None:
                assert (least <= reliable_facts(s, chosen)).all(), chosen


def test_drops_zero_design_is_the_closure():
    for seed in range(10):
        plant, s = case(seed)
        design = robust_closure(plant, s, drops=0)
        assert (design.stacked() == qg.closure(plant, s).stacked()).all()


def test_delays_are_read_as_one_message_per_fact():
    plant = qg.Plant([[1]], [[1, 0]], [[1], [1]])
    s = qg.delays([[0, 1], [2, 0]], horizon=4)
    events = as_events(s)
    assert events == s
    r = robust_qi(plant, s, drops="max")
    found = smallest_breaking(theorem(plant), s, drops=None)
    assert r.margin == (r.receives if found is None else found[0] - 1)
    assert len(receive_events(s)) == 3 + 2


@pytest.mark.parametrize("s", [qg.sensing([[1]], horizon=2),
                               qg.InformationStructure.from_blocks({}, horizon=2, inputs=1,
                                                                   outputs=1)])
def test_other_classes_are_refused(s):
    with pytest.raises(qg.InvalidInputError, match="drops: .*found type"):
        robust_qi(qg.Plant([[0]], [[1]]), s, drops=1)


@pytest.mark.parametrize("bad", [-1, "x", 1.5, True])
def test_bad_budgets(bad):
    s = qg.events(horizon=2, inputs=1, outputs=1, receive=[(1, 0, 0, 0)])
    with pytest.raises(qg.InvalidInputError, match="drops"):
        robust_qi(qg.Plant([[0]], [[1]]), s, drops=bad)


EXAMPLE = """[plant]
A = [[0]]
B = [[1]]

[structure]
type = "events"
horizon = 3
measure = [[0, 0, 0], [2, 0, 0]]
receive = [[1, 0, 0, 0], [2, 0, 0, 0], [2, 0, 1, 0]]
forget = [[1, 0, 0, 0]]
"""


def test_cli_json_and_design(capsys, tmp_path):
    path = tmp_path / "ex.toml"
    path.write_text(EXAMPLE)
    code, out, _ = run(capsys, "check", str(path), "--drops", "2", "--format", "json")
    line = json.loads(out)
    assert code == 1 and line["qi"] and not line["robust"] and line["margin"] == 1
    assert line["drops"] == [[1, 0, 0, 0], [2, 0, 0, 0]]
    assert line["drop_violation"]["k"] == 2
    code, out, _ = run(capsys, "check", str(path), "--drops", "1")
    assert code == 0 and "robustly QI to 1 lost reception" in out
    design = tmp_path / "design.toml"
    code, out, _ = run(capsys, "closure", str(path), "--drops", "max", "--out", str(design))
    assert code == 0 and "reliable reception" in out
    code, out, _ = run(capsys, "check", str(design), "--drops", "max", "--format", "json")
    assert code == 0 and json.loads(out)["robust"]


@pytest.mark.parametrize("argv", [
    ["check", "examples/paper-example-1.toml", "--drops", "-1"],
    ["check", "examples/paper-example-1.toml", "--drops", "x"],
    ["check", "examples/paper-example-1.toml", "--faults", "1"],
    ["closure", "examples/paper-example-1.toml", "--drops", "-1", "--out", "-"],
])
def test_cli_bad_budgets_exit_2_in_one_line(capsys, argv):
    try:
        code, out, err = run(capsys, *argv)
    except SystemExit as exc:  # argparse
        code = exc.code
        out, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and not out


def test_cli_refuses_a_class_in_one_line(capsys):
    code, _, err = run(capsys, "check", "examples/sensing-chain.toml", "--drops", "1")
    assert code == 2 and err.count("\n") == 1 and "'sensing'" in err


def test_realize_refuses_unknown_events():
    s = qg.events(horizon=2, inputs=1, outputs=1, receive=[(1, 0, 0, 0)])
    with pytest.raises(qg.InvalidInputError, match="lost"):
        realize(s, lost=[(1, 0, 1, 0)])
    assert np.array_equal(realize(s).stacked(), s.stacked())


@pytest.mark.parametrize("seed", range(10))
def test_time_varying_plants_against_enumeration(seed):
    """The lemma reads bold Delta only; with a time-varying plant (A_k the plant's A at
    even times, zero at odd ones) its blocks are Delta_{h,l}: margin and breaking sets
    against the enumeration decided by Theorem 1 on the same plant."""
    plant, s = case(seed)
    N = s.horizon
    A = [plant.A if k % 2 == 0 else np.zeros_like(plant.A) for k in range(N)]
    varying = qg.Plant(A, plant.B, plant.C)
    assert varying.time_varying
    found = smallest_breaking(theorem(varying), s, drops=None, faults=0)
    r = robust_qi(varying, s, drops="max")
    assert r.margin == (r.receives if found is None else found[0] - 1)
    if found is not None:
        assert not decide(varying, realize(s, lost=r.lost, forgotten=r.forgotten))


def delays_margin_by_messages(is_qi, plant, d, *, horizon: int):
    """The margin of a ``delays`` structure by its own definition, not through
    :func:`as_events`: a message carries output b of time l to input a (arriving at time
    l + d_ab > l); losing it, input a never knows y^b_l. Every set of lost messages, by
    size, each realization built as blocks; -1 if not QI with every message delivered."""
    N = horizon
    m, p = len(d), len(d[0])
    messages = [(l, a, b) for a in range(m) for b in range(p) if d[a][b] not in (0, "inf")
                for l in range(N) if l + d[a][b] <= N - 1]  # noqa: E741
    for size in range(len(messages) + 1):
        for lost in itertools.combinations(messages, size):
            blocks = {}
            for k in range(N):
                for j in range(k + 1):
                    blocks[(k, j)] = [[int(d[a][b] != "inf" and j <= k - d[a][b]
                                           and (j, a, b) not in lost) for b in range(p)]
                                      for a in range(m)]
            s = qg.InformationStructure.from_blocks(blocks, horizon=N, inputs=m, outputs=p)
            if not is_qi(s):
                return size - 1, len(messages)
    return len(messages), len(messages)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), varying=st.booleans())
@example(seed=1, varying=False)
def test_delays_drops_equal_lost_messages(seed, varying):
    """``--drops`` on a ``delays`` structure is the margin over lost messages (one per
    output, time and link), enumerated on the structure's own definition."""
    rng = random.Random(seed)
    N, m, p = rng.choice([(3, 1, 1), (3, 2, 1), (3, 1, 2), (4, 1, 1), (3, 2, 2)])
    d = [[rng.choice([0, 1, 1, 2, "inf"]) for _ in range(p)] for _ in range(m)]
    plant, _ = random_case(rng, N=N, m=m, p=p, events=1)
    if varying:  # A_k: the plant's A at even times, zero at odd ones
        plant = qg.Plant([plant.A if k % 2 == 0 else np.zeros_like(plant.A)
                          for k in range(N)], plant.B, plant.C)
    s = qg.delays(d, horizon=N)
    margin, messages = delays_margin_by_messages(theorem(plant), plant, d, horizon=N)
    r = robust_qi(plant, s, drops="max")
    assert (r.margin, r.receives) == (margin, messages)
    if not r.robust and r.lost:
        assert not decide(plant, realize(s, lost=r.lost))


@pytest.mark.parametrize("seed", range(4))
def test_delays_drops_against_definition_2(seed):
    rng = random.Random(100 + seed)
    d = [[rng.choice([0, 1, 2, "inf"]) for _ in range(2)]]
    plant, _ = random_case(rng, N=3, m=1, p=2, events=1)
    margin, _ = delays_margin_by_messages(lambda x: definition.is_qi(plant, x), plant, d,
                                          horizon=3)
    assert robust_qi(plant, qg.delays(d, horizon=3), drops="max").margin == margin


NOT_QI = EXAMPLE.replace("[[1, 0, 0, 0], [2, 0, 0, 0], [2, 0, 1, 0]]", "[[2, 0, 1, 0]]")
"""Input 0 forgets y_0 at time 1 for good, while it knows y_1 at time 2, which its
decision at time 0 moved: not QI with every packet delivered."""


def test_not_qi_nominally_has_margin_minus_one(capsys, tmp_path):
    path = tmp_path / "nq.toml"
    path.write_text(NOT_QI)
    code, out, _ = run(capsys, "check", str(path), "--drops", "max", "--format", "json")
    line = json.loads(out)
    assert code == 1 and not line["qi"] and not line["robust"]
    assert (line["margin"], line["drops"]) == (-1, [])
    assert line["drop_violation"] == line["violations"][0]
    code, out, _ = run(capsys, "check", str(path), "--drops", "max")
    assert code == 1
    assert "NOT robustly QI to any number of lost receptions (margin -1: not QI even with " \
           "every packet delivered)" in out
    assert out.count("fails at") == 1  # the nominal violation, not repeated


def test_a_fault_alone_has_margin_minus_one():
    # paper Example 1 as events: forgetting y_0^3 at time 2 (a fault) breaks it
    from qigraph.io import load

    problem = load("examples/paper-example-1-events.toml")
    r = robust_qi(problem.plant, problem.structure, drops="max", faults=1)
    assert (r.margin, r.lost, r.forgotten) == (-1, (), ((2, 0, 0, 2),))
    assert "margin -1: a memory fault breaks it with every packet delivered" in r.describe()
    assert robust_qi(problem.plant, problem.structure, drops=0).robust
