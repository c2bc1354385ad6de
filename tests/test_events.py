"""The ``events`` builder: arbitrary structures told as measuring, receiving, forgetting."""

from __future__ import annotations

import numpy as np
import pytest

import qigraph as qg

EXAMPLE_1_EVENTS = dict(
    horizon=3, inputs=2, outputs=3,
    measure=[(0, 1, 0), (1, 0, 0), (1, 1, 0), (2, 0, 1)],
    receive=[(1, 0, 0, 2), (1, 1, 0, 1), (1, 1, 0, 2), (2, 0, 1, 2), (2, 0, 0, 0), (2, 0, 0, 1),
             (2, 1, 1, 1)],
    forget=[(1, 1, 0, 0), (2, 1, 0, 1)],
)


def test_example_1_text_matches_its_matrices():
    """The verbal description of Example 1 builds exactly the paper's S_{k,j}."""
    told = qg.events(**EXAMPLE_1_EVENTS)
    printed = qg.load("examples/paper-example-1.toml").structure
    assert told == printed
    assert qg.load("examples/paper-example-1-events.toml").structure == printed


def test_memory_and_forgetting_semantics():
    st = qg.events(horizon=4, inputs=1, outputs=1, measure=[(0, 0, 0)], forget=[(2, 0, 0, 0)],
                   receive=[(3, 0, 0, 0)])
    known = [bool(st.block(k, 0)[0, 0]) for k in range(4)]
    assert known == [True, True, False, True]  # remembered, forgotten, received again


def test_forget_then_receive_at_the_same_time_keeps_it():
    st = qg.events(horizon=2, inputs=1, outputs=1, measure=[(0, 0, 0)],
                   forget=[(1, 0, 0, 0)], receive=[(1, 0, 0, 0)])
    assert st.block(1, 0)[0, 0]


@pytest.mark.parametrize("kwargs, key", [
    (dict(measure=[(0, 2, 0)]), "measure[0]"),          # input out of range
    (dict(measure=[(0, 0)]), "measure[0]"),             # too short
    (dict(receive=[(0, 0, 1, 0)]), "receive[0]"),       # j > k
    (dict(forget=[(3, 0, 0, 0)]), "forget[0]"),         # k beyond the horizon
    (dict(receive=[(1, 0, 0.5, 0)]), "receive[0]"),     # not an integer
    (dict(measure=[(True, 0, 0)]), "measure[0]"),       # a boolean
])
def test_bad_events(kwargs, key):
    with pytest.raises(qg.InvalidInputError) as info:
        qg.events(horizon=3, inputs=2, outputs=1, **kwargs)
    assert info.value.key == key


def test_round_trip_through_files(tmp_path):
    problem = qg.Problem(qg.Plant(np.eye(3, dtype=int), [[1, 0], [0, 1], [0, 0]]),
                         qg.events(**EXAMPLE_1_EVENTS))
    for name in ("p.toml", "p.json"):
        qg.dump(problem, tmp_path / name)
        again = qg.load(tmp_path / name)
        assert again.structure == problem.structure
        assert again.structure.kind == "events"
