"""qigraph with the rest of the ecosystem: python-control systems where a plant goes,
networkx graphs and scipy sparse matrices where a binary matrix goes, and one policy for
Python floats."""

from __future__ import annotations

import warnings
from fractions import Fraction

import control
import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp

import qigraph as qg
from qigraph.rational import FloatWarning

from . import definition

CHAIN = ([[0.5, 0, 0], [0.2, 0.5, 0], [0, 0.2, 0.5]], np.eye(3), np.eye(3))


def test_a_discrete_statespace_is_a_plant_with_its_decimals():
    sys = control.ss(*CHAIN, np.zeros((3, 3)), dt=0.1)
    plant = qg.Plant.from_statespace(sys)
    assert plant.A[1, 0] == Fraction(1, 5) and plant.nw == 3
    structure = qg.delays([[abs(a - b) for b in range(3)] for a in range(3)], horizon=4)
    assert qg.check(sys, structure).qi == qg.check(plant, structure).qi is True
    assert definition.is_qi(plant, structure)
    assert qg.certify(sys, structure)["qi"] is True
    assert qg.closure(sys, structure) == qg.closure(plant, structure)


def test_disturbance_inputs_become_d_and_h():
    B = np.hstack([np.eye(3), [[1], [0], [0]]])
    feedthrough = np.zeros((3, 4))
    feedthrough[2, 3] = 0.25
    sys = control.ss(CHAIN[0], B, np.eye(3), feedthrough, dt=True,
                     inputs=["u0", "u1", "u2", "wind"])
    plant = qg.Plant.from_statespace(sys, disturbances=["wind"])
    assert (plant.m, plant.nw) == (3, 1)
    assert plant.D.tolist() == [[1], [0], [0]] and plant.H[2, 0] == Fraction(1, 4)
    assert qg.Plant.from_statespace(sys, disturbances=[3]) == plant


@pytest.mark.parametrize("make, message", [
    (lambda: control.ss(*CHAIN, 0), "expected a discrete-time system (dt True or > 0), found "
                                     "continuous time (dt = 0); discretize it first, e.g. "
                                     "control.sample_system(sys, Ts)"),
    (lambda: control.ss(*CHAIN, np.eye(3), dt=1), "expected no feedthrough from the controlled "
                                                  "inputs"),
])
def test_continuous_time_and_feedthrough_are_refused_with_a_reason(make, message):
    with pytest.raises(qg.InvalidInputError, match="sys: ") as info:
        qg.Plant.from_statespace(make())
    assert message in str(info.value)
    with pytest.raises(qg.InvalidInputError):
        qg.check(make(), qg.sensing(np.eye(3), horizon=2))


def test_unknown_disturbance_inputs_are_refused():
    sys = control.ss(*CHAIN, 0, dt=1)
    for bad in (["wind"], [3], [True], ["u[0]", "u[1]", "u[2]"]):
        with pytest.raises(qg.InvalidInputError, match="disturbances"):
            qg.Plant.from_statespace(sys, disturbances=bad)


def test_a_float_that_is_not_its_decimal_warns_once_naming_it():
    with pytest.warns(FloatWarning) as caught:
        plant = qg.Plant([[0.5, 0.2], [0.1, 0]], [[1.0], [0.3]])
    assert len(caught) == 1
    assert str(caught[0].message).startswith(
        "A[0][1] = 0.2 is a float, read at its exact binary value "
        "3602879701896397/18014398509481984 (and 2 more entries like it); ")
    assert plant.A[0, 1] == Fraction(0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        decimal = qg.Plant([[0.5, 0.2], [0.1, 0]], [[1.0], [0.3]], floats="decimal")
        qg.Plant([[0.5, 0.25], [0, 1]], [[1.0], [0]], C=[[1.0, 0]])  # dyadic: nothing to say
        qg.Plant([[0.5, "0.2"], [0, 1]], [[1], [0]], C=[[1, 0]])
    assert decimal.A[0, 1] == Fraction(1, 5) and decimal.B[1, 0] == Fraction(3, 10)
    with pytest.raises(qg.InvalidInputError, match="floats: expected 'exact' or 'decimal'"):
        qg.Plant([[0.5]], [[1]], floats="round")


def test_decimal_floats_keep_a_cancellation_that_binary_floats_lose():
    """0.1 + 0.2 - 0.3 is 0 in decimals and 2^-54 in binary floats: C B vanishes only
    with the decimals, and the verdict depends on it."""
    A, B, C = [[0, 0, 0]] * 3, [[0.1], [0.2], [-0.3]], [[1, 1, 1]]
    decimal = qg.Plant(A, B, C, floats="decimal")
    with pytest.warns(FloatWarning):
        binary = qg.Plant(A, B, C)
    assert not decimal.markov_pattern(0).any() and binary.markov_pattern(0).any()
    structure = qg.InformationStructure.from_blocks({(0, 0): [[1]], (1, 1): [[1]]},
                                                     horizon=2, inputs=1, outputs=1)
    assert qg.check(decimal, structure).qi and not qg.check(binary, structure).qi


def test_z_as_a_networkx_graph_or_a_sparse_matrix():
    ring = nx.cycle_graph(4, create_using=nx.DiGraph)
    Z = [[1 if i == l or i == (l + 1) % 4 else 0 for l in range(4)] for i in range(4)]  # noqa: E741
    from_graph = qg.sensing_communication(np.eye(4), ring, horizon=5)
    assert from_graph == qg.sensing_communication(np.eye(4), Z, horizon=5)
    assert from_graph == qg.sensing_communication(sp.eye(4, format="csr"), sp.csr_matrix(Z),
                                                  horizon=5)
    path = qg.sensing_communication(np.eye(3), nx.path_graph(3), horizon=3)  # undirected
    assert path.parameters["Z"].astype(int).tolist() == [[1, 1, 0], [1, 1, 1], [0, 1, 1]]
    with pytest.raises(qg.InvalidInputError, match="Z: expected a graph on the inputs 0..2"):
        qg.sensing_communication(np.eye(3), nx.path_graph(4), horizon=2)


def test_the_public_time_expanded_graph_decides_by_path_closure():
    problem = qg.load("examples/not-qi-forgetting.toml")
    G = qg.time_expanded_graph(problem.plant, problem.structure)
    assert isinstance(G, nx.DiGraph) and G.graph["horizon"] == problem.structure.horizon
    missing = [(("y", b, j), ("u", a, k)) for (u, a, k) in [n for n in G if n[0] == "u"]
               for y in G.predecessors(("u", a, k)) for mover in G.predecessors(y)
               for (_, b, j) in G.predecessors(mover)
               if not G.has_edge(("y", b, j), ("u", a, k))]
    assert {(k, j, a, b) for (_, b, j), (_, a, k) in missing} == {
        v.entry for v in qg.check(problem.plant, problem.structure).violations}
