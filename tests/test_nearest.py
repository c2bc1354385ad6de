"""The nearest QI structures (qigraph.nearest), against the definition
(:mod:`tests.definition`) and brute force over all supersets and subsets of small
structures."""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.cli import main
from qigraph.nearest import MAXIMUM_SUBSET_ENTRIES, closure, maximal_subset, maximum_subset

from . import definition
from .strategies import cases, examples, plants, structures

ROOT = Path(__file__).resolve().parents[1]
FORGETTING = ROOT / "examples/not-qi-forgetting.toml"
BRUTE_FORCE = 10
"""At most this many free entries are enumerated (2^10 structures)."""


def causal_entries(N: int, m: int, p: int) -> list[tuple[int, int]]:
    return [(k * m + a, j * p + b) for k in range(N) for j in range(k + 1)
            for a in range(m) for b in range(p)]


def as_structure(S: np.ndarray, like: qg.InformationStructure) -> qg.InformationStructure:
    return qg.InformationStructure.from_stacked(S, horizon=like.horizon, inputs=like.inputs,
                                                outputs=like.outputs)


def qi(plant, S, like, cb) -> bool:
    return not definition.violated_entries(plant, as_structure(S, like), cb=cb)


SMALL = ((1, 1, 4), (2, 1, 3), (1, 2, 3), (2, 2, 2), (1, 1, 3), (2, 1, 2))
"""(m, p, N) with at most 12 causal entries."""


@st.composite
def small_cases(draw):
    """A plant with m, p <= 2 and a blocks structure with at most 12 causal entries."""
    m, p, N = draw(st.sampled_from(SMALL))
    plant = draw(plants(m=m, p=p))
    return plant, draw(structures(m=m, p=p, horizon=N, kind="blocks"))


@settings(max_examples=examples(30))
@given(small_cases())
def test_closure_is_the_least_qi_superset_by_brute_force(case):
    plant, structure = case
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    cb = definition.stacked_cb(plant, N)
    closed = closure(plant, structure)
    assert closed.kind == "blocks" and closed.parameters == {"from": "blocks"}
    assert structure.issubset(closed)
    assert definition.is_qi(plant, closed)
    assert (closed == as_structure(structure.stacked(), structure)) == definition.is_qi(
        plant, structure)
    S = structure.stacked()
    free = [e for e in causal_entries(N, m, p) if not S[e]]
    if len(free) > BRUTE_FORCE:
        return
    event(f"supersets enumerated: {2 ** len(free)}")
    for size in range(len(free) + 1):
        for added in combinations(free, size):
            T = np.array(S)
            for e in added:
                T[e] = True
            if qi(plant, T, structure, cb):
                assert not (closed.stacked() & ~T).any(), "closure not inside a QI superset"


@settings(max_examples=examples(40))
@given(cases())
def test_closure_agrees_with_the_definition_closure(case):
    """The row-by-row closure equals the plain fixpoint of S <- S + S Delta S."""
    plant, structure = case.plant, case.structure
    cb = definition.struct_cb(definition.stacked_cb(plant, structure.horizon))
    expected = definition.closure(definition.stacked_s(structure), cb)
    assert np.array_equal(closure(plant, structure).stacked(), expected)


@settings(max_examples=examples(30))
@given(small_cases())
def test_maximal_and_maximum_subsets_by_brute_force(case):
    plant, structure = case
    N = structure.horizon
    cb = definition.stacked_cb(plant, N)
    S = structure.stacked()
    inner = maximal_subset(plant, structure)
    assert inner.kind == "blocks" and inner.issubset(structure)
    assert definition.is_qi(plant, inner)
    for e in map(tuple, np.argwhere(S & ~inner.stacked())):
        T = np.array(inner.stacked())
        T[e] = True
        assert not qi(plant, T, structure, cb), f"entry {e} could be added back"
    entries = [tuple(map(int, e)) for e in np.argwhere(S)]
    if len(entries) > BRUTE_FORCE:
        return
    event(f"subsets enumerated: {2 ** len(entries)}")
    best = 0
    for size in range(len(entries), -1, -1):
        if any(qi(plant, _without(S, dropped), structure, cb)
               for dropped in combinations(entries, len(entries) - size)):
            best = size
            break
    most = maximum_subset(plant, structure)
    assert most.issubset(structure) and definition.is_qi(plant, most)
    assert int(most.stacked().sum()) == best
    assert int(inner.stacked().sum()) <= best


@settings(max_examples=examples(30))
@given(small_cases(), st.data())
def test_the_greedy_tallies_stay_exact_under_removals(case, data):
    """maximal_subset updates its tallies after each removal instead of recomputing them:
    after every removal (in an order drawn here) they equal the tallies counted from the
    violated entries of Definition 2, with plain Python sets, and the cached row maxima
    are those of the tallies."""
    from qigraph.nearest import _OFF, _QITest, _Tally

    plant, structure = case
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    delta = definition.struct_cb(definition.stacked_cb(plant, N))[:N * p, :N * m]
    qi_test = _QITest(plant.markov_patterns(max(N - 1, 0)), horizon=N, inputs=m, outputs=p)
    S = np.array(structure.stacked())
    tally = _Tally(S, qi_test)
    entries = [tuple(map(int, e)) for e in np.argwhere(S)]
    order = data.draw(st.permutations(entries))[:data.draw(st.integers(0, len(entries)))]
    for step in range(len(order) + 1):
        if step:
            tally.remove(order[step - 1])
        T = S[:N * m, :N * p]
        rows, cols = T.shape
        phi = {(i, s) for i in range(cols) for s in range(cols)
               if any(delta[i, l] and T[l, s] for l in range(rows))}  # noqa: E741
        chained = {(r, l) for r in range(rows) for l in range(rows)  # noqa: E741
                   if any(T[r, i] and delta[i, l] for i in range(cols))}
        violated = {(r, s) for r in range(rows) for s in range(cols) if not T[r, s] and any(
            T[r, i] and (i, s) in phi for i in range(cols))}
        assert {tuple(map(int, e)) for e in np.argwhere(tally.E)} == violated
        assert tally.violated == len(violated)
        first = [[sum((r, s) in violated for s in range(cols) if (i, s) in phi)
                  for i in range(cols)] for r in range(rows)]
        last = [[sum((r, s) in violated for r in range(rows) if (r, l) in chained)
                 for s in range(cols)] for l in range(rows)]  # noqa: E741
        assert tally.T.tolist() == [[first[r][c] + last[r][c] + (0 if T[r, c] else _OFF)
                                     for c in range(cols)] for r in range(rows)]
        assert tally.best.tolist() == tally.T.max(axis=1).tolist()
        assert tally.at.tolist() == tally.T.argmax(axis=1).tolist()


def greedy_by_the_rule(plant, structure) -> np.ndarray:
    """maximal_subset's documented rule, recomputed from scratch at every step with plain
    integer matrices from :mod:`tests.definition`: remove the entry of S that is a link of
    the most violated entries (ties: the latest block row, then the first row, then the
    first column), until none is violated; then offer the removed entries back in stacked
    order, in passes, keeping each that leaves the structure QI by Definition 2."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    cb = definition.stacked_cb(plant, N)
    delta = definition.struct_cb(cb)[:N * p, :N * m].astype(np.int64)
    S = definition.stacked_s(structure)
    T = S[:N * m, :N * p]  # a view
    removed = []
    while True:
        phi = (delta @ T) > 0
        chained = (T.astype(np.int64) @ delta) > 0
        E = ((T.astype(np.int64) @ phi) > 0) & ~T
        if not E.any():
            break
        tally = E.astype(np.int64) @ phi.T + chained.T.astype(np.int64) @ E
        tally[~T] = -1
        best = [(r, c) for r, c in zip(*np.nonzero(tally == tally.max()), strict=True)]
        latest = max(r // m for r, _ in best)
        worst = min((r, c) for r, c in best if r // m == latest)
        T[worst] = False
        removed.append(tuple(map(int, worst)))
    grown = True
    while grown:
        grown = False
        for e in sorted(removed):
            if not T[e]:
                T[e] = True
                if definition.violated_entries(plant, as_structure(S, structure), cb=cb):
                    T[e] = False
                else:
                    grown = True
    return S


@st.composite
def medium_cases(draw):
    """A plant and a blocks structure of up to 36 causal entries (many violated)."""
    m, p, N = draw(st.sampled_from(((2, 2, 4), (3, 2, 4), (2, 3, 3), (3, 3, 3), (1, 2, 6))))
    plant = draw(plants(m=m, p=p))
    return plant, draw(structures(m=m, p=p, horizon=N, kind="blocks"))


@settings(max_examples=examples(60))
@given(st.one_of(small_cases(), medium_cases(), cases(modes=("near", "random")).map(
    lambda case: (case.plant, case.structure))))
def test_maximal_subset_follows_its_documented_rule(case):
    """The incremental tallies and the cached maxima pick the same entries as recomputing
    every tally at every step: the same sub-structure."""
    plant, structure = case
    assert np.array_equal(maximal_subset(plant, structure).stacked(),
                          greedy_by_the_rule(plant, structure))


def _without(S, dropped):
    T = np.array(S)
    for e in dropped:
        T[e] = False
    return T


def test_maximal_is_not_always_maximum():
    """Scalar plant A = B = C = 1 (every Delta_g = 1), N = 4, S_{k,j} = 1 for
    (k, j) in {(0,0), (1,0), (1,1), (2,1), (3,0), (3,2), (3,3)}: the greedy maximal
    sub-structure keeps 4 entries, the maximum keeps 5 (found by a seeded search, checked
    by the brute force above)."""
    plant = qg.Plant([[1]], [[1]])
    known = [(0, 0), (1, 0), (1, 1), (2, 1), (3, 0), (3, 2), (3, 3)]
    S = qg.InformationStructure.from_blocks({key: [[1]] for key in known}, horizon=4,
                                            inputs=1, outputs=1)
    inner, most = maximal_subset(plant, S), maximum_subset(plant, S)
    assert definition.is_qi(plant, inner) and definition.is_qi(plant, most)
    assert (int(inner.stacked().sum()), int(most.stacked().sum())) == (4, 5)


def test_maximum_subset_refuses_large_structures():
    plant = qg.Plant([[1]], [[1]])
    big = qg.sensing([[1]], horizon=6)  # 21 entries
    assert int(big.stacked().sum()) > MAXIMUM_SUBSET_ENTRIES
    with pytest.raises(qg.InvalidInputError, match=f"at most {MAXIMUM_SUBSET_ENTRIES} entries"):
        maximum_subset(plant, big)


def test_bad_arguments():
    problem = qg.load(FORGETTING)
    for fn in (closure, maximal_subset, maximum_subset):
        with pytest.raises(qg.InvalidInputError, match="arithmetic: expected one of"):
            fn(problem.plant, problem.structure, arithmetic="float")
        with pytest.raises(qg.InvalidInputError, match="structure: expected blocks of shape"):
            fn(qg.Plant([[0]], [[1, 1]]), qg.sensing([[1]], horizon=2))


def test_structural_closure_contains_the_exact_one():
    problem = qg.load(ROOT / "examples/cancellation.toml")
    exact = closure(problem.plant, problem.structure)
    structural = closure(problem.plant, problem.structure, arithmetic="structural")
    assert exact.issubset(structural)
    assert qg.check(problem.plant, structural, arithmetic="structural").qi


@pytest.mark.parametrize("suffix", [".toml", ".json"])
@pytest.mark.parametrize("subset", [False, True])
def test_closure_cli_writes_a_qi_problem_file(tmp_path, capsys, suffix, subset):
    out = tmp_path / f"near{suffix}"
    argv = ["closure", str(FORGETTING), "--out", str(out)] + (["--subset"] if subset else [])
    assert main(argv) == 0
    text, err = capsys.readouterr()
    assert err == "" and f"wrote {out}" in text
    assert ("removed" if subset else "added") in text
    written, original = qg.load(out), qg.load(FORGETTING)
    assert written.plant == original.plant
    assert qg.check(written.plant, written.structure).qi
    if subset:
        assert written.structure.issubset(original.structure)
    else:
        assert original.structure.issubset(written.structure)
        assert int(written.structure.stacked().sum() - original.structure.stacked().sum()) == 1


def test_closure_cli_bad_input_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\n")
    assert main(["closure", str(bad), "--out", str(tmp_path / "o.toml")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(f"qigraph: error: {bad}: file: expected valid TOML")
    assert not (tmp_path / "o.toml").exists()
    assert main(["closure", str(FORGETTING), "--out", str(tmp_path / "no" / "o.toml")]) == 2
    assert "--out: expected a path in an existing directory" in capsys.readouterr().err


def test_closure_cli_keeps_the_control_section(tmp_path, capsys):
    source = ROOT / "examples/synthesis-not-qi.toml"
    original = qg.load(source)
    assert original.control is not None
    out = tmp_path / "closed.toml"
    assert main(["closure", str(source), "--out", str(out)]) == 0
    capsys.readouterr()
    written = qg.load(out)
    assert written.control is not None
    assert written.to_dict()["control"] == original.to_dict()["control"]
    assert qg.check(written.plant, written.structure).qi


@pytest.mark.parametrize("arithmetic, says", [
    ("exact", "the QI closure, 0 entries added"),
    ("numeric", f"the QI closure (numeric arithmetic, rtol {qg.NUMERIC_RTOL:g}), 0 entries"),
    ("structural", "the QI closure (structural arithmetic: QI for every plant with this graph), "
                   "1 entry added: S_{1,0}[0, 0]")])
def test_closure_cli_names_its_arithmetic(tmp_path, capsys, arithmetic, says):
    """examples/cancellation.toml is QI exactly and numerically, not structurally."""
    source = ROOT / "examples/cancellation.toml"
    assert main(["closure", str(source), "--arithmetic", arithmetic,
                 "--out", str(tmp_path / "o.toml")]) == 0
    assert says in capsys.readouterr().out


def test_closure_cli_maximum_writes_a_qi_substructure_with_the_most_entries(tmp_path, capsys):
    """``--subset --maximum``: QI by Definition 2, inside S, and no QI sub-structure found
    by brute force has more entries; ``--maximum`` alone and large structures exit 2."""
    out = tmp_path / "max.toml"
    assert main(["closure", str(FORGETTING), "--subset", "--maximum", "--out", str(out)]) == 0
    assert "a maximum (most entries) QI sub-structure, 1 entry removed" in capsys.readouterr().out
    original, written = qg.load(FORGETTING), qg.load(out)
    assert written.structure.issubset(original.structure)
    assert definition.is_qi(written.plant, written.structure)
    S = original.structure.stacked()
    kept = int(written.structure.stacked().sum())
    assert kept == int(S.sum()) - 1 and not definition.is_qi(original.plant, original.structure)
    assert main(["closure", str(FORGETTING), "--maximum", "--out", str(out)]) == 2
    assert "--maximum: expected --subset with it" in capsys.readouterr().err
    large = ROOT / "examples/synthesis-chain.toml"
    assert main(["closure", str(large), "--subset", "--maximum", "--out", str(out)]) == 2
    assert f"expected at most {MAXIMUM_SUBSET_ENTRIES} entries" in capsys.readouterr().err
