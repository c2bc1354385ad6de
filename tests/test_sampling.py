"""The ``sampling`` method (qigraph.sampling): random exact L, L' in Sparse(S).

A counterexample is checked here independently, with the Fractions of tests.definition:
its L and L' lie in Sparse(S) and L CB L' is nonzero outside S at the reported entry.
"""

from __future__ import annotations

import itertools
import json
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph import sampling
from qigraph.cli import main

from . import definition
from .strategies import cases, examples

FORGETTING = "examples/not-qi-forgetting.toml"
EXAMPLE_1 = "examples/paper-example-1.toml"


def _dense(entries, shape):
    out = [[Fraction(0)] * shape[1] for _ in range(shape[0])]
    for r, c, x in entries:
        out[r][c] = Fraction(x)
    return out


def assert_witness(report, plant, structure):
    """L, L' in Sparse(S), nonzero exactly on S; (L CB L') at the entry is the reported
    nonzero value, where S is zero; its nonzeros outside S are the reported entries."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S = definition.stacked_s(structure)
    w = report.witness
    for entries in (w.L, w.Lprime):
        assert sorted((r, c) for r, c, _ in entries) == sorted(map(tuple, np.argwhere(S).tolist()))
        assert all(1 <= x <= sampling.SAMPLE_RANGE for _, _, x in entries)
    cb = definition.stacked_cb(plant, N)
    outside = definition.product_outside(_dense(w.L, S.shape), cb, _dense(w.Lprime, S.shape), S)
    assert outside[w.entry] == w.value != 0
    assert {(v.k * m + v.a, v.j * p + v.b) for v in report.violations} == set(outside)
    first = report.violations[0]  # a certificate's witness is at its violation's entry
    assert w.entry == (first.k * m + first.a, first.j * p + first.b)


@settings(max_examples=examples(200))
@given(cases(), st.integers(0, 2**32))
def test_one_sample_decides_definition_2(case, seed):
    """One sample finds a counterexample for every non-QI case, and all its violated
    entries; never for a QI case.  Why one suffices: entry (r, c) of L CB L' is the
    polynomial sum_{i,l} L(r,i) CB(i,l) L'(l,c) of degree 2 in the drawn entries, not
    identically zero when (r, c) is violated (distinct monomials L(r,i) L'(l,c), one with
    a coefficient CB(i,l) != 0); by Schwartz-Zippel a draw uniform in 1..R is a root with
    probability <= 2/R = 2^-31, so this test fails spuriously with probability below
    2^-31 times the number of violated entries per example."""
    plant, structure = case.plant, case.structure
    reference = definition.violated_entries(plant, structure)
    report = qg.check(plant, structure, method="sampling", rng=seed, max_violations=None)
    assert report.qi == (not reference) and report.seed == seed and report.samples == 1
    entries = [v.entry for v in report.violations]
    assert entries == sorted(reference)  # one per entry, sorted by entry (DESIGN.md)
    assert report.violated_entries == len(reference)
    capped = qg.check(plant, structure, method="sampling", rng=seed, max_violations=1)
    assert [v.entry for v in capped.violations] == sorted(reference)[:1]
    assert capped.violated_entries == len(reference)
    if reference:
        assert report.miss_probability is None
        assert_witness(report, plant, structure)
        deltas = definition.markov_patterns(plant, structure.horizon)
        for v in report.violations:  # a valid Theorem 1 tuple, read off the sample
            assert structure.block(v.k, v.h)[v.a, v.c] and deltas[v.g][v.c, v.d]
            assert structure.block(v.l, v.j)[v.d, v.b] and not structure.block(v.k, v.j)[v.a, v.b]
    else:
        assert report.witness is None and report.miss_probability == Fraction(1, 2**31)


def test_schwartz_zippel_bound_on_cancelling_entries(monkeypatch):
    """The bound 2/R is loose but the misses are real when paths through CB cancel.
    The polynomial x1 y1 - x2 y2 vanishes on 1..R with probability below 2/R, by
    enumeration for R = 2..6.  And a plant where u^0 and u^1 move y by +1 and -1: the
    violated entries of L CB L' are x_a (y_0 - y_1), zero iff the two drawn entries
    y_0 = L'(0, 0), y_1 = L'(1, 0) are equal, probability exactly 1/R; with R = 4 the
    sampler misses about a quarter of the time (200 seeds: mean 50, sd 6.1)."""
    for R in range(2, 7):
        values = range(1, R + 1)
        zeros = sum(x1 * y1 == x2 * y2 for x1, y1, x2, y2 in itertools.product(values, repeat=4))
        assert Fraction(zeros, R**4) <= Fraction(2, R)
    plant = qg.Plant([[0]], [[1, -1]], [[1]])  # Delta_0 = CB = [1, -1]
    S = np.zeros((2 * 3, 3), dtype=bool)
    S[0, 0] = S[1, 0] = True  # both inputs at time 0 know y_0,
    S[2, 1] = S[3, 1] = True  # at time 1 they know y_1 but no longer y_0: not QI
    structure = qg.InformationStructure.from_stacked(S, horizon=2, inputs=2, outputs=1)
    assert definition.violated_entries(plant, structure) == {(1, 0, 0, 0), (1, 0, 1, 0)}
    monkeypatch.setattr(sampling, "SAMPLE_RANGE", 4)
    reports = [qg.check(plant, structure, method="sampling", rng=seed) for seed in range(200)]
    misses = sum(r.qi for r in reports)
    assert 20 <= misses <= 90
    for r in reports:
        if not r.qi:
            assert_witness(r, plant, structure)
    assert sampling.miss_probability(1) == Fraction(1, 2)


def test_seed_replays_and_rng_kinds():
    problem = qg.load(FORGETTING)
    first = qg.check(problem.plant, problem.structure, method="sampling")
    assert isinstance(first.seed, int)
    again = qg.check(problem.plant, problem.structure, method="sampling", rng=first.seed)
    assert again == first
    gen = qg.check(problem.plant, problem.structure, method="sampling",
                   rng=np.random.default_rng(5))
    assert gen == qg.check(problem.plant, problem.structure, method="sampling",
                           rng=np.random.default_rng(5))
    qi = qg.load(EXAMPLE_1)
    report = qg.check(qi.plant, qi.structure, method="sampling", rng=3, samples=4)
    assert report.qi and report.samples == report.examined == 4 and report.inequalities == 5
    assert report.miss_probability == Fraction(1, 2**124)


def test_to_dict_adds_sampling_fields_only_when_set():
    problem = qg.load(FORGETTING)
    plain = qg.check(problem.plant, problem.structure, method="theorem").to_dict()
    assert not {"seed", "samples", "witness", "miss_probability", "conditions"} & set(plain)
    out = qg.check(problem.plant, problem.structure, method="sampling", rng=1).to_dict()
    assert out["seed"] == 1 and out["samples"] == 1 and "miss_probability" not in out
    assert set(out["witness"]) == {"L", "Lprime", "entry", "value"}
    assert out["witness"]["entry"] == [4, 2]
    qi = qg.load(EXAMPLE_1)
    out = qg.check(qi.plant, qi.structure, method="sampling", rng=1).to_dict()
    assert out["miss_probability"] == "1/2147483648" and "witness" not in out
    json.dumps(out)


@pytest.mark.parametrize("kwargs, message", [
    ({"method": "sampling", "samples": 0}, "samples: expected an integer >= 1"),
    ({"method": "sampling", "rng": "seed"}, "rng: expected None, an integer seed"),
    ({"method": "sampling", "rng": -1}, "rng: expected None, an integer seed"),
    ({"method": "theorem", "rng": 1}, "rng: expected only with method 'sampling'"),
    ({"method": "auto", "samples": 2}, "samples: expected only with method 'sampling'"),
    ({"method": "sampling", "arithmetic": "structural"}, "arithmetic: expected 'exact'"),
])
def test_bad_arguments(kwargs, message):
    problem = qg.load(EXAMPLE_1)
    with pytest.raises(qg.InvalidInputError, match=message):
        qg.check(problem.plant, problem.structure, **kwargs)


def test_cli_sampling(capsys):
    assert main(["check", FORGETTING, "--method", "sampling", "--seed", "7",
                 "--format", "json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "sampling" and out["seed"] == 7 and out["witness"]["entry"] == [4, 2]
    assert main(["check", EXAMPLE_1, "--method", "sampling", "--seed", "7",
                 "--samples", "2"]) == 0
    text = capsys.readouterr().out
    assert "QI (probably)" in text and "2 samples" in text and "seed 7" in text
    assert "1/4611686018427387904" in text
    assert main(["check", EXAMPLE_1, "--seed", "7"]) == 2
    assert "--seed: expected only with --method sampling" in capsys.readouterr().err


def test_witness_entry_is_the_first_violations_entry():
    """Violated entries in block row k = 2: (j, a) = (1, 0) comes first in the stacked
    matrix's row-major order, (0, 1) first in the (k, j, a, b) order of the violations.
    The witness must sit at violations[0]'s entry, as a certificate requires
    (qigraph.verifier rejects a witness entry that is not the violation's)."""
    plant = qg.Plant([[1]], [[1, 1]], [[1]])
    S = np.zeros((2 * 4, 4), dtype=bool)
    S[3, 0] = S[3, 1] = S[4, 0] = S[4, 2] = S[5, 2] = True
    structure = qg.InformationStructure.from_stacked(S, horizon=3, inputs=2, outputs=1)
    expected = [(2, 0, 1, 0), (2, 1, 0, 0), (2, 1, 1, 0)]
    assert sorted(definition.violated_entries(plant, structure)) == expected
    report = qg.check(plant, structure, method="sampling", rng=0)
    assert [v.entry for v in report.violations] == expected
    assert report.witness.entry == (2 * 2 + 1, 0 * 1 + 0)
    assert_witness(report, plant, structure)


def test_drawn_seeds_are_exact_json_numbers_and_replay():
    """A seed drawn from fresh entropy or from a Generator stays below 2**53, so any JSON
    reader keeps it exactly; the recorded seed replays the run."""
    for rng in (None, np.random.default_rng(1)):
        seed = sampling.resolve_seed(rng)
        assert 0 <= seed < 2 ** 53 and float(json.loads(json.dumps(seed))) == seed
    problem = qg.load(FORGETTING)
    first = qg.check(problem.plant, problem.structure, method="sampling")
    again = qg.check(problem.plant, problem.structure, method="sampling", rng=first.seed)
    assert again.seed == first.seed and again.witness == first.witness
