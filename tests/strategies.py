"""Hypothesis strategies for the tests: small plants and structures of every class.

Shared with the package: the binary matrices and the structures of every registered
class come from :mod:`qigraph.strategies` (each class's parameters drawn by the strategy
registered with it), so what users put in their own regression tests is what these tests
run on.  Kept here, where independence is the point:

* the closures of :func:`close` and :func:`weaken` (modes ``"closed"`` and ``"near"`` of
  :func:`cases`) are computed with plain numpy booleans and the Markov patterns of
  :mod:`tests.definition`, not with qigraph's checker or closure, so a QI case is QI by
  an argument the package does not make;
* the plants: ``n`` in 1..4 states favouring two, ``m`` and ``p`` in 1..3, small integer
  entries in -2..2 with a drawn sparsity, sometimes rationals, sometimes without ``C``
  (the identity), and :func:`cancellation_plants`, whose Markov parameter vanishes only
  by cancellation, built differently from ``qigraph.strategies.plants(cancellations=True)``.

Horizons ``N`` in 1..5 (short horizons included: ``N = 1`` has no inequality at all,
``N <= n`` is where the printed Corollary 1 is wrong).  Random structures are rarely QI,
so :func:`cases` also closes a random structure into a QI one of the same class (mode
``"closed"``), and weakens such a closure by one fact (mode ``"near"``: nearly QI, often
violated at a single entry).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from hypothesis import strategies as st

import qigraph as qg
from qigraph import strategies as public

from . import definition

EXAMPLES_SCALE = int(os.environ.get("QIGRAPH_EXAMPLES_SCALE", "1"))
"""Multiplies every test's ``max_examples``: ``QIGRAPH_EXAMPLES_SCALE=20`` for a long run."""


def examples(n: int) -> int:
    """``n`` hypothesis examples, times :data:`EXAMPLES_SCALE`."""
    return n * EXAMPLES_SCALE

__all__ = [
    "KINDS",
    "Case",
    "binary_matrices",
    "plants",
    "cancellation_plants",
    "any_plants",
    "structures",
    "cases",
    "delay_entries",
    "close",
    "weaken",
    "as_events",
    "HORIZONS",
    "MODES",
]

KINDS = ("blocks", "sensing", "sensing-communication", "delays", "time-varying-delays",
         "events")
"""The structure classes of DESIGN.md."""

INTEGERS = (0, 1, -1, 2, -2)
RATIONALS = (Fraction(1, 2), Fraction(-1, 3), Fraction(3, 2), Fraction(-2, 3))
STATES = (2, 1, 3, 4, 2, 3)  # hypothesis favours the first: not the trivial n = 1
SIGNALS = (2, 1, 3, 2, 3)  # inputs and outputs: one input or one output makes QI likely


@dataclass(frozen=True)
class Case:
    """A plant and a structure, built in ``mode`` (see :data:`MODES`)."""

    plant: qg.Plant
    structure: qg.InformationStructure
    mode: str

    def __repr__(self) -> str:  # readable falsifying examples
        return (f"Case(A={_show(self.plant.A)}, B={_show(self.plant.B)}, "
                f"C={_show(self.plant.C)}, kind={self.structure.kind!r}, "
                f"horizon={self.structure.horizon}, parameters={_show_par(self.structure)}, "
                f"blocks={_show_blocks(self.structure)}, "
                f"mode={self.mode!r})")


def _show(M) -> list:
    return [[str(x) for x in row] for row in M]


def _show_blocks(structure) -> dict:
    return {k: v.astype(int).tolist() for k, v in structure.nonzero_blocks().items()}


def _show_par(structure) -> dict:
    out = {}
    for key, value in structure.parameters.items():
        if isinstance(value, np.ndarray):
            out[key] = value.tolist() if value.dtype != bool else value.astype(int).tolist()
        elif isinstance(value, list):
            out[key] = [v.tolist() for v in value]
        else:
            out[key] = value
    return out


# -- matrices ------------------------------------------------------------------------------

def binary_matrices(rows: int, cols: int) -> st.SearchStrategy[np.ndarray]:
    """A ``rows x cols`` bool array with a drawn density (shrinks towards zero): the
    package's :func:`qigraph.strategies.binary_matrices`."""
    return public.binary_matrices(rows, cols)


@st.composite
def _matrices(draw, rows: int, cols: int, *, rational: bool) -> list[list]:
    zeros = draw(st.integers(0, 3))  # extra weight on zero: sparsity
    pool = (0,) * zeros + INTEGERS + (RATIONALS if rational else ())
    cells = draw(st.lists(st.sampled_from(pool), min_size=rows * cols, max_size=rows * cols))
    return [cells[i * cols:(i + 1) * cols] for i in range(rows)]


@st.composite
def plants(draw, *, n: int | None = None, m: int | None = None, p: int | None = None,
           rational: bool | None = None, identity_c: bool | None = None) -> qg.Plant:
    """A small plant: ``n`` in 1..4, ``m`` and ``p`` in 1..3, entries in -2..2 (and
    sometimes 1/2, -1/3, 3/2, -2/3)."""
    n = draw(st.sampled_from(STATES)) if n is None else n
    m = draw(st.sampled_from(SIGNALS)) if m is None else m
    rational = draw(st.booleans()) if rational is None else rational
    if identity_c is None:
        identity_c = p is None and n <= 3 and draw(st.integers(0, 3)) == 0
    A = draw(_matrices(n, n, rational=rational))
    B = draw(_matrices(n, m, rational=rational))
    if identity_c:
        return qg.Plant(A, B)
    p = draw(st.sampled_from(SIGNALS)) if p is None else p
    C = draw(_matrices(p, n, rational=rational))
    return qg.Plant(A, B, C)


@st.composite
def cancellation_plants(draw) -> qg.Plant:
    r"""A plant with :math:`C A^g B\,(0, 0) = 0` for every :math:`g` by cancellation
    although :math:`\mathrm{Struct}(C)\mathrm{Struct}(B)\,(0, 0) = 1`.

    :math:`v = e_0 - e_1` is an eigenvector of :math:`A` (eigenvalue :math:`\lambda`),
    :math:`B` has column 0 equal to :math:`\beta v` and :math:`C` has row 0 equal to
    :math:`(\gamma, \gamma, *)`, so :math:`C A^g B\,(0,0) = \gamma\lambda^g\beta(1-1) = 0`.
    The smallest instance is :math:`A = I`, :math:`B = [1; -1]`, :math:`C = [1\ 1]`.
    """
    n = draw(st.integers(2, 4))
    m = draw(st.integers(1, 3))
    p = draw(st.integers(1, 3))
    nonzero = st.sampled_from((1, -1, 2, -2, Fraction(1, 2)))
    lam = draw(st.sampled_from(INTEGERS))
    A = [[Fraction(0)] * n for _ in range(n)]
    A[0][0] = A[1][1] = Fraction(lam)
    rest = draw(_matrices(n - 2, n - 2, rational=False)) if n > 2 else []
    u = draw(_matrices(n - 2, 1, rational=False)) if n > 2 else []
    for i in range(n - 2):
        A[2 + i][0] = A[2 + i][1] = Fraction(u[i][0])
        for j in range(n - 2):
            A[2 + i][2 + j] = Fraction(rest[i][j])
    B = draw(_matrices(n, m, rational=False))
    beta = draw(nonzero)
    B = [[beta if (i, j) == (0, 0) else -beta if (i, j) == (1, 0)
          else (0 if j == 0 else B[i][j]) for j in range(m)] for i in range(n)]
    C = draw(_matrices(p, n, rational=False))
    gamma = draw(nonzero)
    C[0][0] = C[0][1] = gamma
    return qg.Plant(A, B, C)


def any_plants() -> st.SearchStrategy[qg.Plant]:
    """:func:`plants` and, one time in four, :func:`cancellation_plants`."""
    return st.one_of(plants(), plants(), plants(), cancellation_plants())


# -- structures ------------------------------------------------------------------------------

delay_entries = st.sampled_from((0, 1, 2, 3, "inf"))


def structures(*, m: int, p: int, horizon: int, kind: str | None = None
               ) -> st.SearchStrategy[qg.InformationStructure]:
    """A random structure of ``kind`` (drawn from the registered classes if None): the
    package's :func:`qigraph.strategies.structures`, which draws each class's parameters
    with the strategy registered with it."""
    return public.structures(m=m, p=p, horizon=horizon, kind=kind)


def as_events(structure: qg.InformationStructure) -> qg.InformationStructure:
    """Any structure told as events: at each time k, forget what S_{k,.} no longer
    holds, measure (j = k) or receive (j < k) what it newly holds."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    blocks = structure.blocks()
    measure, receive, forget = [], [], []
    known = np.zeros((m, N, p), dtype=bool)
    for k in range(N):
        now = blocks[k, :N].transpose(1, 0, 2)  # [a, j, b]
        for a, j, b in np.argwhere(known & ~now):
            forget.append((k, int(a), int(j), int(b)))
        for a, j, b in np.argwhere(now & ~known):
            if j == k:
                measure.append((k, int(a), int(b)))
            else:
                receive.append((k, int(a), int(j), int(b)))
        known = now
    return qg.events(horizon=N, inputs=m, outputs=p, measure=measure, receive=receive,
                     forget=forget)


def _bool_product(X, Y):
    return (np.asarray(X, dtype=np.int64) @ np.asarray(Y, dtype=np.int64)) > 0


def close(plant: qg.Plant, structure: qg.InformationStructure) -> qg.InformationStructure:
    r"""A QI structure of the same class containing ``structure``.

    ``blocks``, ``delays`` and ``time-varying-delays``: the fixpoint of
    :math:`\mathbf S \leftarrow \mathbf S + \mathbf S\boldsymbol\Delta\mathbf S` (a delay
    structure stays one: the closure is still "known from some time on"), mapped back to
    delays.  ``sensing``: :math:`S \leftarrow S + \sum_{g \le N-2} S\Delta_g S`.
    ``sensing-communication``: :math:`S \leftarrow S + \sum S\Delta_g Z^r S` over
    :math:`g + r \le N - 2`, which makes :math:`S\Delta_g Z^r S \le S \le Z^{g+r+1} S`.
    """
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    kind = structure.kind
    deltas = definition.markov_patterns(plant, max(N - 1, 0))
    if kind == "sensing":
        S = structure.parameters["S"].copy()
        while True:
            nxt = S.copy()
            for g in range(N - 1):
                nxt |= _bool_product(_bool_product(S, deltas[g]), S)
            if np.array_equal(nxt, S):
                return qg.sensing(S, horizon=N)
            S = nxt
    if kind == "sensing-communication":
        S = structure.parameters["S"].copy()
        Z = np.asarray(structure.parameters["Z"], dtype=bool) | np.eye(m, dtype=bool)
        powers = [np.eye(m, dtype=bool)]
        for _ in range(N):
            powers.append(_bool_product(powers[-1], Z))
        while True:
            nxt = S.copy()
            for g in range(N - 1):
                for r in range(N - 1 - g):
                    nxt |= _bool_product(_bool_product(S, deltas[g]), _bool_product(powers[r], S))
            if np.array_equal(nxt, S):
                return qg.sensing_communication(S, Z, horizon=N)
            S = nxt
    cb = definition.struct_cb(definition.stacked_cb(plant, N))
    S = definition.closure(definition.stacked_s(structure), cb)
    if kind == "blocks":
        return qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=p)
    if kind == "events":
        out = as_events(qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=p))
        assert np.array_equal(out.stacked(), S), "any structure can be told as events"
        return out
    blocks = S.reshape(N + 1, m, N + 1, p)
    if kind == "delays":
        d = [[min((k - j for k in range(N) for j in range(k + 1) if blocks[k, a, j, b]),
                  default=math.inf) for b in range(p)] for a in range(m)]
        d = [["inf" if x == math.inf else x for x in row] for row in d]
        out = qg.delays(d, horizon=N)
    else:
        e = [[["inf" if not blocks[k, a, :k + 1, b].any()
               else k - max(j for j in range(k + 1) if blocks[k, a, j, b])
               for b in range(p)] for a in range(m)] for k in range(N)]
        out = qg.time_varying_delays(e, horizon=N)
    assert np.array_equal(out.stacked(), S), "the closure of a delay structure is one"
    return out


HORIZONS = (3, 1, 2, 4, 5, 3, 4, 5, 2)
"""Horizons drawn by :func:`cases` (1..5, weighted away from the trivial N = 1)."""

MODES = ("random", "closed", "near")
"""How :func:`cases` builds a structure: at random, closed into a QI one, or closed and
then weakened by one fact (one entry dropped, one delay lengthened): nearly QI."""

_MODE_WEIGHTS = ("random", "near", "closed", "random", "near")  # near: half of them not QI


def weaken(structure: qg.InformationStructure, index: int,
           original: qg.InformationStructure | None = None) -> qg.InformationStructure:
    """``structure`` with one fact removed (chosen by ``index``), in its own class.

    With ``original`` (a structure that ``structure`` is the closure of), a fact that the
    closure added is removed when there is one: the chain that forced it is still there,
    so the result is usually not QI."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    kind, par = structure.kind, structure.parameters

    def pick(candidates, preferred):
        chosen = [c for c in candidates if c in preferred] or candidates
        return chosen[index % len(chosen)] if chosen else None

    if kind in ("sensing", "sensing-communication"):
        S = par["S"].copy()
        added = set() if original is None else {
            tuple(map(int, x)) for x in np.argwhere(S & ~original.parameters["S"])}
        entry = pick([tuple(map(int, x)) for x in np.argwhere(S)], added)
        if entry is None:
            return structure
        S[entry] = False
        if kind == "sensing":
            return qg.sensing(S, horizon=N)
        return qg.sensing_communication(S, par["Z"], horizon=N)
    if kind in ("delays", "time-varying-delays"):
        mats = [par["delays"]] if kind == "delays" else list(par["delays"])
        before = None if original is None else (
            [original.parameters["delays"]] if kind == "delays"
            else list(original.parameters["delays"]))
        finite = [(t, int(a), int(b)) for t, M in enumerate(mats)
                  for a, b in np.argwhere(np.isfinite(M))]
        shortened = set() if before is None else {
            (t, a, b) for t, a, b in finite if mats[t][a, b] < before[t][a, b]}
        entry = pick(finite, shortened)
        if entry is None:
            return structure
        t, a, b = entry
        rows = [[["inf" if math.isinf(x) else int(x) for x in row] for row in M] for M in mats]
        rows[t][a][b] += 1
        if kind == "delays":
            return qg.delays(rows[0], horizon=N)
        return qg.time_varying_delays(rows, horizon=N)
    S = np.array(structure.stacked())
    added = set() if original is None else {
        tuple(map(int, x)) for x in np.argwhere(S & ~original.stacked())}
    entry = pick([tuple(map(int, x)) for x in np.argwhere(S)], added)
    if entry is None:
        return structure
    S[entry] = False
    out = qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=p)
    return as_events(out) if kind == "events" else out


@st.composite
def cases(draw, *, kinds=KINDS, modes=MODES, horizons=HORIZONS, plant_strategy=None) -> Case:
    """A plant, a horizon from ``horizons`` and a structure of one of ``kinds``, built in
    one of ``modes`` (see :data:`MODES`)."""
    plant = draw(any_plants() if plant_strategy is None else plant_strategy)
    N = draw(st.sampled_from(horizons))
    structure = draw(structures(m=plant.m, p=plant.p, horizon=N,
                                kind=draw(st.sampled_from(kinds))))
    mode = draw(st.sampled_from([m for m in _MODE_WEIGHTS if m in modes]))
    original = structure
    if mode != "random":
        structure = close(plant, structure)
    if mode == "near":
        structure = weaken(structure, draw(st.integers(0, 10**6)), original)
    return Case(plant, structure, mode)
