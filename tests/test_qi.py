"""qigraph.qi: check(), Theorem 1's inequalities, and the paper's Example 1."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

import qigraph as qg
from qigraph import binary
from qigraph.classes import REDUCED_TESTS

from . import definition
from .strategies import cases, examples
from .validity import assert_valid

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE_1 = ROOT / "examples" / "paper-example-1.toml"
FORGETTING = ROOT / "examples" / "not-qi-forgetting.toml"
ALL_METHODS = ("auto", *qg.METHODS)


def bool_chain(*Xs):
    out = np.asarray(Xs[0], dtype=np.int64)
    for X in Xs[1:]:
        out = (out @ np.asarray(X, dtype=np.int64) > 0).astype(np.int64)
    return out.astype(bool)


def methods_for(structure, plant=None):
    """The methods that take the case: corollary only for a class with a reduced test and
    a time-invariant plant; symbolic only for a time-invariant plant (both refuse
    time-varying ones)."""
    varying = getattr(plant, "time_varying", False)
    reduced = structure.kind in REDUCED_TESTS and not varying
    return [m for m in ALL_METHODS
            if (m != "corollary" or reduced) and (m != "symbolic" or not varying)]


# -- the paper's Example 1 -----------------------------------------------------------------

def test_example_1_matrices_are_the_papers():
    """Example 1: A, B, C = I_3, N = 3 and the six blocks S_{k,j} as printed."""
    problem = qg.load(EXAMPLE_1)
    plant, st = problem.plant, problem.structure
    assert plant.A.tolist() == [[0, 0, 1], [-2, 0, 0], [0, 3, 0]]
    assert plant.B.tolist() == [[1, 0], [1, 0], [0, 1]]
    assert plant.C.tolist() == np.eye(3, dtype=int).tolist()
    assert st.horizon == 3
    printed = {(0, 0): [[0, 0, 0], [1, 0, 0]], (1, 0): [[0, 0, 1], [0, 1, 1]],
               (1, 1): [[1, 0, 0], [1, 0, 0]], (2, 0): [[1, 1, 1], [0, 0, 1]],
               (2, 1): [[1, 0, 1], [1, 1, 0]], (2, 2): [[0, 1, 0], [0, 0, 0]]}
    assert {k: v.astype(int).tolist() for k, v in st.nonzero_blocks().items()} == printed


def test_example_1_markov_patterns():
    """Example 1: Delta_0 = Struct(CB) = B and Delta_1 = Struct(CAB)."""
    plant = qg.load(EXAMPLE_1).plant
    d0, d1 = plant.markov_patterns(2)
    assert d0.astype(int).tolist() == [[1, 0], [1, 0], [0, 1]]
    assert d1.astype(int).tolist() == [[0, 1], [1, 0], [1, 0]]
    assert [d.tolist() for d in definition.markov_patterns(plant, 2)] == [d0.tolist(), d1.tolist()]


def test_example_1_has_exactly_the_papers_five_inequalities_all_holding():
    """Example 1 lists the inequalities of Theorem 1 (eq. (binary_small)) for N = 3:
    S_{1,1} D_0 S_{0,0} <= S_{1,0}, S_{2,1} D_0 S_{0,0} <= S_{2,0}, S_{2,2} D_0 S_{1,0} <=
    S_{2,0}, S_{2,2} D_1 S_{0,0} <= S_{2,0}, S_{2,2} D_0 S_{1,1} <= S_{2,1}; "each of the
    inequalities above holds"."""
    problem = qg.load(EXAMPLE_1)
    inequalities = qg.theorem_inequalities(problem.plant, problem.structure)
    assert [(q.k, q.h, q.g, q.j) for q in inequalities] == [
        (1, 1, 0, 0), (2, 1, 0, 0), (2, 2, 0, 0), (2, 2, 1, 0), (2, 2, 0, 1)]
    assert [str(q) for q in inequalities] == [
        "S_{1,1} Delta_0 S_{0,0} <= S_{1,0}",
        "S_{2,1} Delta_0 S_{0,0} <= S_{2,0}",
        "S_{2,2} Delta_0 S_{1,0} <= S_{2,0}",
        "S_{2,2} Delta_1 S_{0,0} <= S_{2,0}",
        "S_{2,2} Delta_0 S_{1,1} <= S_{2,1}",
    ]
    assert all(q.holds for q in inequalities)
    deltas = definition.markov_patterns(problem.plant, 2)
    B = problem.structure.block
    for q in inequalities:  # each one, by hand
        lhs = bool_chain(B(q.k, q.h), deltas[q.g], B(q.h - q.g - 1, q.j))
        assert not (lhs & ~B(q.k, q.j)).any()


def test_example_1_is_qi_by_every_method_and_by_definition_2():
    """Example 1 is QI: convex design is possible (Proposition 1)."""
    problem = qg.load(EXAMPLE_1)
    assert definition.is_qi(problem.plant, problem.structure)
    for method in ("auto", "theorem", "product", "elementwise", "graph"):
        report = qg.check(problem.plant, problem.structure, method=method)
        assert report.qi and report.violations == () and report.violated_entries == 0, method
    assert qg.check(problem.plant, problem.structure, method="theorem").inequalities == 5
    # Theorem 1's count is the size of the question whichever method answers it; each
    # method's own work is `examined`, in the unit its Method object names.
    reports = {m: qg.check(problem.plant, problem.structure, method=m,
                           **({"rng": 0} if m == "sampling" else {}))
               for m in qg.METHODS if m != "corollary"}
    assert {r.inequalities for r in reports.values()} == {5}
    assert {m: r.examined for m, r in reports.items()} == {
        "theorem": 5, "product": 3, "elementwise": 3, "graph": 3, "sampling": 1,
        "symbolic": 5}
    with pytest.raises(qg.InvalidInputError, match="reduced test"):
        qg.check(problem.plant, problem.structure, method="corollary")
    assert qg.check(problem.plant, problem.structure, arithmetic="structural").qi
    assert qg.check(problem.plant, problem.structure, arithmetic="numeric").qi


def test_forgetting_y0_3_at_time_2_breaks_example_1():
    """With u^1 forgetting y_0^3 at time 2, S_{2,2} Delta_0 S_{1,0} <= S_{2,0} fails at
    (a, b) = (0, 2): u^1 at time 2 knows y_2^2, which u^1 moved at time 1 while knowing
    y_0^3 (0-based: k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)."""
    problem = qg.load(FORGETTING)
    plant, st = problem.plant, problem.structure
    expected = qg.Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)
    assert definition.violated_entries(plant, st) == {(2, 0, 0, 2)}
    for method in ("auto", "theorem", "product", "elementwise", "graph"):
        report = qg.check(plant, st, method=method)
        assert not report.qi, method
        assert report.violations == (expected,), method
        assert report.violated_entries == 1
    failing = [str(q) for q in qg.theorem_inequalities(plant, st) if not q.holds]
    assert failing == ["S_{2,2} Delta_0 S_{1,0} <= S_{2,0}"]
    L, Lp, entry = definition.witness(expected, m=2, p=3, N=3)
    cb = definition.stacked_cb(plant, 3)
    assert definition.product_outside(L, cb, Lp, definition.stacked_s(st)) == {entry: 1}
    assert entry == (2 * 2 + 0, 0 * 3 + 2)


EXAMPLE_VERDICTS = [
    ("paper-example-1.toml", True, True),
    ("paper-example-1-events.toml", True, True),
    ("not-qi-forgetting.toml", False, False),
    ("cancellation.toml", True, False),
    ("delays-chain.toml", True, True),
    ("sensing-chain.toml", True, True),
    ("sensing-communication-ring.toml", True, True),
    ("time-varying-delays-chain.toml", True, True),
    ("synthesis-chain.toml", True, True),
    ("synthesis-not-qi.toml", False, False),
    ("synthesis-expected-cost.toml", False, False),
    ("time-varying.toml", True, True),
    ("drops-retransmission.toml", True, True),
    ("drops-no-retransmission.toml", True, True),
    ("time-varying-solve.toml", True, True),
]
"""Every bundled example with its verdict in exact and in structural arithmetic."""


@pytest.mark.parametrize("name, exact, structural", EXAMPLE_VERDICTS)
def test_examples_verdicts(name, exact, structural):
    path = ROOT / "examples" / name
    problem = qg.load(path)
    assert definition.is_qi(problem.plant, problem.structure) == exact
    for method in methods_for(problem.structure, problem.plant):
        assert qg.check(problem.plant, problem.structure, method=method).qi == exact, method
    report = qg.check(problem.plant, problem.structure, arithmetic="structural")
    assert report.qi == structural and report.arithmetic == "structural"


def test_every_example_has_a_verdict_test():
    names = {p.name for p in (ROOT / "examples").glob("*.toml")}
    tested = {name for name, _, _ in EXAMPLE_VERDICTS}
    assert names <= tested, f"add {sorted(names - tested)} to test_examples_verdicts"


def test_sensing_communication_ring_needs_its_communication():
    """Section 4.1: on a strongly connected plant no sparse fixed sensing is QI; the ring
    example becomes QI only thanks to Z (Corollary 2)."""
    problem = qg.load(ROOT / "examples" / "sensing-communication-ring.toml")
    S = problem.structure.parameters["S"]
    alone = qg.sensing(S, horizon=problem.structure.horizon)
    assert not qg.check(problem.plant, alone).qi
    assert not definition.is_qi(problem.plant, alone)
    assert qg.check(problem.plant, problem.structure).method == "corollary"


# -- check() --------------------------------------------------------------------------------

def test_check_validates_its_arguments():
    plant = qg.Plant([[0]], [[1]])
    st = qg.sensing([[1]], horizon=2)
    with pytest.raises(qg.InvalidInputError, match="method: expected one of auto, theorem"):
        qg.check(plant, st, method="sampling-typo")
    with pytest.raises(qg.InvalidInputError, match="arithmetic: expected one of exact"):
        qg.check(plant, st, arithmetic="float")
    with pytest.raises(qg.InvalidInputError, match="plant: expected a qigraph.Plant"):
        qg.check("plant", st)
    with pytest.raises(qg.InvalidInputError, match="structure: expected a qigraph"):
        qg.check(plant, np.ones((3, 3)))
    with pytest.raises(qg.InvalidInputError, match=r"expected blocks of shape \(m, p\) = \(1, 1\)"):
        qg.check(plant, qg.sensing([[1, 1]], horizon=2))


def test_max_violations_caps_the_list_but_not_the_count():
    plant = qg.Plant([[0, 0], [0, 0]], [[1, 1], [1, 1]])  # Delta_0 dense
    st = qg.sensing(np.eye(2, dtype=bool), horizon=3)
    full = qg.check(plant, st, method="theorem", max_violations=None)
    expected = definition.violated_entries(plant, st)
    assert {v.entry for v in full.violations} == expected and len(expected) > 2
    for method in ("theorem", "product", "elementwise", "graph"):
        capped = qg.check(plant, st, method=method, max_violations=2)
        assert len(capped.violations) == 2 and capped.violated_entries == len(expected)
        assert [v.entry for v in capped.violations] == sorted(expected)[:2]
        assert not capped.qi


@pytest.mark.parametrize("N", range(1, 7))
def test_theorem_inequalities_follow_the_theorems_ranges(N):
    """k in [1, N-1], j in [0, k-1], h in [j+1, k], g in [0, h-j-1], in that nesting
    (k, j, h, g): sum over k, j of (k-j)(k-j+1)/2 inequalities."""
    plant = qg.Plant([[0]], [[1]])
    st = qg.sensing([[1]], horizon=N)
    got = [(q.k, q.j, q.h, q.g) for q in qg.theorem_inequalities(plant, st)]
    expected = [(k, j, h, g) for k in range(1, N) for j in range(k) for h in range(j + 1, k + 1)
                for g in range(h - j)]
    assert got == expected
    assert len(got) == sum((k - j) * (k - j + 1) // 2 for k in range(1, N) for j in range(k))
    assert qg.check(plant, st, method="theorem").inequalities == len(got)


def test_horizon_one_has_no_inequality_and_is_always_qi():
    """N = 1: Theorem 1's k ranges over [1, 0], empty; L CB L' is always zero since u_0
    can only know y_0, which no input moves."""
    plant = qg.Plant([[0, 0], [0, 0]], [[1, 1], [1, 1]])
    st = qg.InformationStructure.from_blocks({(0, 0): [[1, 0], [0, 1]]}, horizon=1, inputs=2,
                                             outputs=2)
    assert definition.is_qi(plant, st)
    for method in ("auto", "theorem", "product", "elementwise", "graph"):
        report = qg.check(plant, st, method=method)
        assert report.qi, method
    assert qg.theorem_inequalities(plant, st) == []
    assert qg.check(plant, qg.sensing([[1, 0], [0, 1]], horizon=1), method="corollary").qi


# -- the stacked product on each kernel backend ----------------------------------------

BACKENDS = ("packed", "counting")


def _force(backend, monkeypatch):
    """The C kernel everywhere, or BLAS counts everywhere (as without a compiler)."""
    if backend == "packed":
        if binary._bitkernel is None:
            pytest.skip("the C kernel qigraph._bitkernel is not built")
        monkeypatch.setattr(binary, "PACKED_WORK", 0)
    else:
        monkeypatch.setattr(binary, "_bitkernel", None)


@pytest.mark.parametrize("backend", BACKENDS)
@settings(max_examples=examples(100))
@given(case=cases())
def test_product_method_on_each_backend(backend, case):
    """``product`` decides S Delta S <= S (eq. (binary_big)) with the bit-packed kernel and
    with BLAS counts alike: the violated entries are exactly Definition 2's."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        _force(backend, monkeypatch)
        report = qg.check(case.plant, case.structure, method="product", max_violations=None)
    reference = definition.violated_entries(case.plant, case.structure)
    assert {v.entry for v in report.violations} == reference
    deltas = definition.markov_patterns(case.plant, case.structure.horizon)
    for v in report.violations:
        assert_valid(v, case.plant, case.structure, deltas)


def _known_cases():
    for path in sorted((ROOT / "examples").glob("*.toml")):
        problem = qg.load(path)
        yield path.stem, problem.plant, problem.structure
    chain = qg.Plant([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.eye(3, dtype=int).tolist())
    for N in (3, 4, 5):  # violations with g = 1, 2 only: S Delta_g S, g >= 1, leaves I
        yield f"chain-{N}", chain, qg.sensing(np.eye(3, dtype=bool), horizon=N)
        yield f"chain-lower-{N}", chain, qg.sensing(np.tril(np.ones((3, 3), bool)), horizon=N)


@pytest.mark.parametrize("backend", BACKENDS)
def test_product_on_known_cases(backend, monkeypatch):
    """Every example, and chains whose only violations have g >= 1, on each backend."""
    _force(backend, monkeypatch)
    for name, plant, structure in _known_cases():
        report = qg.check(plant, structure, method="product", max_violations=None)
        assert {v.entry for v in report.violations} == definition.violated_entries(
            plant, structure), name


# -- which witness each method lists, and the verdict alone ------------------------------

def witnesses_by_the_rule(plant, structure, method):
    """The violation each method lists for each violated entry, by brute force over the
    blocks read with ``structure.block`` and the patterns of :mod:`tests.definition`:
    ``product`` and ``elementwise`` take the first (h, c), then the first (l, d), in
    stacked order; ``theorem`` the first (h, g) in its loop order (h, then g), then the
    first d, then the first c."""
    N = structure.horizon
    deltas = definition.markov_patterns(plant, N)
    B = structure.block
    out = []
    for k, j, a, b in sorted(definition.violated_entries(plant, structure)):
        chains = [(h, g, c, d) for h in range(j + 1, k + 1) for g in range(h - j)
                  for c in range(structure.outputs) for d in range(structure.inputs)
                  if B(k, h)[a, c] and deltas[g][c, d] and B(h - g - 1, j)[d, b]]
        if method == "theorem":
            h, g, c, d = min(chains, key=lambda x: (x[0], x[1], x[3], x[2]))
        else:
            h, g, c, d = min(chains, key=lambda x: (x[0], x[2], x[0] - x[1] - 1, x[3]))
        out.append(qg.Violation(k=k, h=h, g=g, j=j, a=a, c=c, d=d, b=b))
    return out


@settings(max_examples=examples(60))
@given(case=cases(modes=("near", "random")))
def test_each_method_lists_the_witness_of_its_rule(case):
    """Every violated entry at once, and the first few: the listed violations are those
    of the documented rule (the vectorised listings find the same witnesses as the
    per-entry loops they replaced); ``decide`` gives the same verdict."""
    plant, structure = case.plant, case.structure
    for method in ("theorem", "product", "elementwise"):
        expected = witnesses_by_the_rule(plant, structure, method)
        report = qg.check(plant, structure, method=method, max_violations=None)
        assert list(report.violations) == expected, method
        assert report.violated_entries == len(expected)
        capped = qg.check(plant, structure, method=method, max_violations=3)
        assert list(capped.violations) == expected[:3], method
        assert capped.violated_entries == len(expected)
        assert qg.qi.decide(plant, structure, method=method) == (not expected)
    for method in ("auto", "graph") + (("corollary",) if structure.kind in REDUCED_TESTS
                                       else ()):
        assert qg.qi.decide(plant, structure, method=method) == qg.check(
            plant, structure, method=method).qi


def test_the_listing_in_small_pieces(monkeypatch):
    """The vectorised listing cuts its work into pieces (``_CHUNK_BYTES``, ``_PIECE``):
    with pieces of a few bytes and entries the violations are the same, on several words
    per row."""
    from qigraph import qi

    rng = np.random.default_rng(3)
    n = 9  # 72 stacked columns: two words per packed row
    plant = qg.Plant(np.eye(n, k=-1, dtype=int) + np.eye(n, dtype=int), np.eye(n, dtype=int))
    blocks = {(k, j): rng.random((n, n)) < 0.1 for k in range(8) for j in range(k + 1)}
    st = qg.InformationStructure.from_blocks(blocks, horizon=8, inputs=n, outputs=n)
    whole = qg.check(plant, st, method="product", max_violations=None)
    assert whole.violated_entries > 100
    assert list(whole.violations) == witnesses_by_the_rule(plant, st, "product")
    monkeypatch.setattr(qi, "_CHUNK_BYTES", 8)
    monkeypatch.setattr(qi, "_PIECE", 5)
    assert qg.check(plant, st, method="product", max_violations=None) == whole
    assert qg.check(plant, st, method="product", max_violations=150).violations == (
        whole.violations[:150])


def test_decide_validates_its_arguments():
    plant = qg.Plant([[0]], [[1]])
    st = qg.sensing([[1]], horizon=2)
    with pytest.raises(qg.InvalidInputError, match="method: expected one of auto, theorem"):
        qg.qi.decide(plant, st, method="sampling")
    with pytest.raises(qg.InvalidInputError, match="arithmetic: expected one of exact"):
        qg.qi.decide(plant, st, arithmetic="float")
    with pytest.raises(qg.InvalidInputError, match=r"expected blocks of shape \(m, p\)"):
        qg.qi.decide(plant, qg.sensing([[1, 1]], horizon=2))
    assert qg.qi.decide(plant, st) and qg.qi.decide(plant, st, arithmetic="structural")


def test_progress_bars_of_the_long_methods_go_to_stderr_only(capsys):
    """elementwise and graph show a bar on standard error when asked; the report is the
    same; the other methods take the flag and show nothing."""
    problem = qg.load(EXAMPLE_1)
    for method in ("elementwise", "graph", "product", "theorem"):
        quiet = qg.check(problem.plant, problem.structure, method=method)
        shown = qg.check(problem.plant, problem.structure, method=method, progress=True)
        assert shown == quiet
        out, err = capsys.readouterr()
        assert out == ""
        assert (method in err) == (method in ("elementwise", "graph")), (method, err)
    assert [m for m, spec in qg.METHODS.items() if spec.progress] == ["elementwise", "graph"]


def test_a_registered_method_that_lists_no_violation_is_an_error_not_a_verdict():
    """A report that is not QI lists at least one violation (DESIGN.md): a method that
    counts violated entries without listing one is refused as the method's fault."""
    from qigraph.methods import Method, Outcome, register_method, unregister_method

    register_method(Method("mute", lambda plant, structure, deltas, *, limit: Outcome(1, 1),
                           ("thing", "things"), "counts without listing", needs_plant=True))
    try:
        problem = qg.load(EXAMPLE_1)
        with pytest.raises(RuntimeError, match="'mute' found 1 violated entries but listed"):
            qg.check(problem.plant, problem.structure, method="mute")
        with pytest.raises(qg.InvalidInputError, match="a name not registered yet"):
            register_method(Method("mute", lambda *a, **k: None, ("x", "x"), ""))
    finally:
        unregister_method("mute")
    assert "mute" not in qg.METHODS
