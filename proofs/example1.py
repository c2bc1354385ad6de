r"""Example 1: time-varying sensing, communication and forgetting, QI.

The paper: :math:`A = [[0,0,1],[-2,0,0],[0,3,0]]`, :math:`B = [[1,0],[1,0],[0,1]]`,
:math:`C = I_3`, :math:`N = 3`, the structure told in words and encoded by six printed
matrices :math:`S_{k,j}`; with :math:`\Delta_0 = \mathrm{Struct}(CB) = B` and
:math:`\Delta_1 = \mathrm{Struct}(CAB)`, Theorem 1 amounts to five printed
inequalities, each of which holds, so the structure is QI.

Verified: the words, replayed here as events (1-based, as the paper writes them), give
the printed matrices, and so do ``examples/paper-example-1.toml`` and
``examples/paper-example-1-events.toml``; :math:`\Delta_0 = B` and :math:`\Delta_1`
exactly; the five printed inequalities are exactly Theorem 1's instances for
:math:`N = 3` (and qigraph's :func:`qigraph.theorem_inequalities`, in the same order)
and each holds; Definition 2 says QI, independently of :math:`D` and :math:`H`; every
exact qigraph method says QI.  And the remark that forgetting need not break
convexity: the structure forgets twice, and one more forgotten fact can break it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import Tally, main_for
from . import _definition as D

__all__ = ["run", "A", "B", "C", "PRINTED", "INEQUALITIES"]

A = [[0, 0, 1], [-2, 0, 0], [0, 3, 0]]
B = [[1, 0], [1, 0], [0, 1]]
C = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
N, M, P = 3, 2, 3
ROOT = Path(__file__).resolve().parents[1]

PRINTED = {
    (0, 0): [[0, 0, 0], [1, 0, 0]], (1, 0): [[0, 0, 1], [0, 1, 1]],
    (1, 1): [[1, 0, 0], [1, 0, 0]], (2, 0): [[1, 1, 1], [0, 0, 1]],
    (2, 1): [[1, 0, 1], [1, 1, 0]], (2, 2): [[0, 1, 0], [0, 0, 0]],
}
"""The six matrices as printed (rows are u^1, u^2; columns y^1, y^2, y^3)."""

INEQUALITIES = ((1, 1, 0, 0), (2, 1, 0, 0), (2, 2, 0, 0), (2, 2, 1, 0), (2, 2, 0, 1))
"""The printed inequalities as ``(k, h, g, j)``: S_{1,1}Δ_0S_{0,0} <= S_{1,0},
S_{2,1}Δ_0S_{0,0} <= S_{2,0}, S_{2,2}Δ_0S_{1,0} <= S_{2,0}, S_{2,2}Δ_1S_{0,0} <= S_{2,0},
S_{2,2}Δ_0S_{1,1} <= S_{2,1}."""

# The paper's words, 1-based: (time, controller, output) for measuring; (time,
# controller, output time, output) for receiving and forgetting.
MEASURE = ((0, 2, 1), (1, 1, 1), (1, 2, 1), (2, 1, 2))
RECEIVE = ((1, 1, 0, 3), (1, 2, 0, 2), (1, 2, 0, 3), (2, 1, 1, 3), (2, 1, 0, 1), (2, 1, 0, 2),
           (2, 2, 1, 2))
FORGET = ((1, 2, 0, 1), (2, 2, 0, 2))


def _told(forget=FORGET) -> dict:
    """Replay the words: each controller remembers what it knew unless it forgets it."""
    known: set = set()
    blocks = {}
    for k in range(N):
        known -= {(a, j, b) for (t, a, j, b) in forget if t == k}
        known |= {(a, k, b) for (t, a, b) in MEASURE if t == k}
        known |= {(a, j, b) for (t, a, j, b) in RECEIVE if t == k}
        for j in range(k + 1):
            blocks[k, j] = [[int((a, j, b) in known) for b in range(1, P + 1)]
                            for a in range(1, M + 1)]
    return blocks


def _instances(horizon: int):
    return [(k, h, g, j) for k in range(1, horizon) for j in range(k)
            for h in range(j + 1, k + 1) for g in range(h - j)]


def _holds(blocks, deltas, k, h, g, j) -> bool:
    X = np.array(blocks[k, h], bool)
    lhs = D.bool_product(D.bool_product(X, deltas[g]), np.array(blocks[h - g - 1, j], bool))
    return not (lhs & ~np.array(blocks[k, j], bool)).any()


def _qi(blocks, a=A, b=B, c=C) -> bool:
    delta = D.stacked_delta(np.array(D.markov_patterns(a, b, c, N)), N)
    return bool(D.is_qi(D.stacked_s(blocks, N, M, P), delta))


def run(*, quick: bool) -> object:
    import qigraph as qg

    tally = Tally(
        "Example 1",
        "the structure S_{0,0}..S_{2,2} of the text on the 3-state, 2-input plant with "
        "N = 3 passes the five inequalities of Theorem 1, hence is QI (convex design)")
    told = _told()
    tally.expect(told == PRINTED, f"the words give {told}, not the printed matrices")
    for path in ("examples/paper-example-1.toml", "examples/paper-example-1-events.toml"):
        st = qg.load(ROOT / path).structure
        same = all((st.block(k, j) == np.array(S, bool)).all() for (k, j), S in PRINTED.items())
        tally.expect(same, f"{path} does not hold the printed matrices")
    tally.verified.append(
        "the text's 4 measurements, 7 receptions and 2 forgettings, replayed as events, give "
        "exactly the 6 printed S_{k,j}; so do examples/paper-example-1.toml and "
        "examples/paper-example-1-events.toml")
    markov = D.markov_parameters(A, B, C, 3)
    deltas = [np.array([[x != 0 for x in row] for row in G]) for G in markov]
    tally.expect((deltas[0] == np.array(B, bool)).all(), "Delta_0 is not B")
    tally.verified.append(
        f"Delta_0 = Struct(CB) = B; CAB = {[[int(x) for x in r] for r in markov[1]]} exactly, "
        f"Delta_1 = {deltas[1].astype(int).tolist()}")
    instances = _instances(N)
    tally.expect(tuple(instances) == INEQUALITIES,
                 f"Theorem 1's instances {instances} are not the printed five")
    problem = qg.load(ROOT / "examples/paper-example-1.toml")
    api = [(q.k, q.h, q.g, q.j)
           for q in qg.theorem_inequalities(problem.plant, problem.structure)]
    tally.expect(api == list(INEQUALITIES), "qg.theorem_inequalities lists other instances")
    holds = [_holds(PRINTED, deltas, *q) for q in INEQUALITIES]
    tally.expect(all(holds), f"printed inequalities hold: {holds}")
    tally.verified.append(
        "the 5 printed inequalities are exactly Theorem 1's instances for N = 3, in "
        "qg.theorem_inequalities' order, and each holds")
    tally.expect(_qi(PRINTED), "Definition 2 says not QI")
    plant = qg.Plant(A, B, C)
    st = qg.InformationStructure.from_blocks(PRINTED, horizon=N, inputs=M, outputs=P)
    methods = ("theorem", "product", "elementwise", "graph")
    verdicts = {mth: qg.check(plant, st, method=mth).qi for mth in methods}
    tally.expect(all(verdicts.values()), f"qigraph methods: {verdicts}")
    rng = np.random.default_rng(1)
    for _ in range(3):
        nw = int(rng.integers(1, 5))
        Dm = rng.integers(-3, 4, size=(3, nw)).tolist()
        Hm = rng.integers(-3, 4, size=(3, nw)).tolist()
        tally.expect(qg.check(qg.Plant(A, B, C, D=Dm, H=Hm), st).qi,
                     "the verdict depends on D, H")
    tally.verified.append(
        "Definition 2 (exact, stacked) says QI; qg.check says QI with methods "
        + ", ".join(methods) + "; and with 3 random D, H (seed 1): D and H do not matter")
    tally.findings.append("none: the example is correct as printed")
    _forgetting(tally, st)
    return tally.done()


def _forgetting(tally: Tally, st) -> None:
    """Forgetting in Example 1: remembering instead keeps QI?  One more forgotten fact?"""
    for drop in FORGET:
        kept = _told(tuple(f for f in FORGET if f != drop))
        tally.findings.append(
            f"without the forgetting (time {drop[0]}, u^{drop[1]} forgets y_{drop[2]}^"
            f"{drop[3]}) the structure is {'QI' if _qi(kept) else 'NOT QI'}")
    breaking = []
    facts = [(k, j, a, b) for (k, j), S in PRINTED.items() for a in range(M) for b in range(P)
             if S[a][b]]
    for k, j, a, b in facts:
        blocks = {key: [row[:] for row in S] for key, S in PRINTED.items()}
        blocks[k, j][a][b] = 0
        if not _qi(blocks):
            breaking.append(f"u^{a + 1} at time {k} not knowing y_{j}^{b + 1}")
    tally.verified.append(
        f"each of the {len(facts)} known facts removed in turn: {len(breaking)} removals "
        "break QI (" + "; ".join(breaking) + ")")
    tally.expect(bool(breaking), "no single removal breaks QI")


if __name__ == "__main__":
    main_for(run)
