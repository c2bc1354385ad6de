"""qigraph.graph: the time-expanded graph and path closure (Theorem 1 read on a graph:
the path y_j^b -> u_{h-g-1}^d -> y_h^c -> u_k^a needs the edge y_j^b -> u_k^a)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings

import qigraph as qg
from qigraph.graph import from_patterns, path_closure

from . import definition
from .strategies import cases, examples


@settings(max_examples=examples(40))
@given(cases())
def test_nodes_edges_and_attributes(case):
    plant, structure = case.plant, case.structure
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    deltas = definition.markov_patterns(plant, max(N - 1, 0))
    G = from_patterns(structure, deltas)
    assert G.number_of_nodes() == N * (m + p)
    assert {n for n in G if n[0] == "y"} == {("y", b, t) for b in range(p) for t in range(N)}
    assert {n for n in G if n[0] == "u"} == {("u", a, t) for a in range(m) for t in range(N)}
    assert all(G.nodes[n]["kind"] == ("output" if n[0] == "y" else "input") for n in G)
    information = {(("y", b, j), ("u", a, k)) for k in range(N) for j in range(N)
                   for a in range(m) for b in range(p) if structure.block(k, j)[a, b]}
    plant_edges = {(("u", d, l), ("y", c, h)): h - l - 1 for h in range(N) for l in range(h)  # noqa: E741
                   for c in range(p) for d in range(m) if deltas[h - l - 1][c, d]}
    assert G.number_of_edges() == len(information) + len(plant_edges)
    for u, v, attrs in G.edges(data=True):
        if attrs["kind"] == "information":
            assert (u, v) in information and "g" not in attrs
        else:
            assert attrs["kind"] == "plant" and plant_edges[(u, v)] == attrs["g"]
    assert G.graph == {"horizon": N, "inputs": m, "outputs": p}


def test_path_closure_on_a_tiny_hand_case():
    """One input, one output, N = 3, x_{k+1} = u_k, y = x: Delta_0 = 1, Delta_1 = 0.

    ``harmless``: u_1 knows y_0 (moved by no input) and u_2 knows y_1 (moved by u_0,
    which knew nothing): no information-plant-information path at all.  ``bad`` adds
    "u_0 knows y_0": the path y_0 -> u_0 -> y_1 -> u_2 needs the edge y_0 -> u_2, which is
    missing.  ``good`` adds that edge."""
    plant = qg.Plant([[0]], [[1]])
    deltas = plant.markov_patterns(2)
    assert [int(d[0, 0]) for d in deltas] == [1, 0]
    harmless = qg.InformationStructure.from_blocks(
        {(1, 0): [[1]], (2, 1): [[1]]}, horizon=3, inputs=1, outputs=1)
    paths, missing, violations = path_closure(from_patterns(harmless, deltas))
    assert (paths, violations, missing) == (0, [], 0)
    bad = qg.InformationStructure.from_blocks(
        {(0, 0): [[1]], (1, 0): [[1]], (2, 1): [[1]]}, horizon=3, inputs=1, outputs=1)
    paths, missing, violations = path_closure(from_patterns(bad, deltas))
    # y_0 -> u_0 -> y_1 -> u_2 is the one path; y_0 -> u_2 is missing
    assert paths == 1 and missing == 1
    assert violations == [qg.Violation(k=2, h=1, g=0, j=0, a=0, c=0, d=0, b=0)]
    good = qg.InformationStructure.from_blocks(
        {(0, 0): [[1]], (1, 0): [[1]], (2, 1): [[1]], (2, 0): [[1]]},
        horizon=3, inputs=1, outputs=1)
    paths, missing, violations = path_closure(from_patterns(good, deltas))
    assert (paths, violations, missing) == (1, [], 0)
    assert definition.violated_entries(plant, bad) == {(2, 0, 0, 0)}
    assert definition.is_qi(plant, good) and definition.is_qi(plant, harmless)


def test_path_closure_counts_every_path_and_caps_the_list():
    """Full knowledge of a 2 x 2 plant with Delta_0 dense: closed, and every path counted."""
    plant = qg.Plant([[0, 0], [0, 0]], [[1, 1], [1, 1]])
    deltas = plant.markov_patterns(1)
    full = qg.sensing(np.ones((2, 2), bool), horizon=2)
    paths, missing, violations = path_closure(from_patterns(full, deltas))
    # u_1^a knows y_1^c (2 x 2), y_1^c is moved by u_0^d (2), u_0^d knows y_0^b (2): 16 paths
    assert (paths, violations, missing) == (16, [], 0)
    diag = qg.sensing(np.eye(2, dtype=bool), horizon=2)
    paths, missing, violations = path_closure(from_patterns(diag, deltas),
                                              max_violations=1)
    assert missing == 2 and len(violations) == 1
    assert violations[0].entry == (1, 0, 0, 1)
    assert {v.entry for v in path_closure(from_patterns(diag, deltas))[2]} == \
        definition.violated_entries(plant, diag)
