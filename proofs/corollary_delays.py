r"""Corollaries D and E (delay structures) and closure within a class, against Definition 2.

**Corollary D** (``docs/theory.rst``, "Delay structures").  With fixed delays,
:math:`S_{k,l}(a,b) = 1` iff :math:`l \le k - d_{ab}`, Problem 2 is convex (QI) iff
:math:`\min(d_{ab}, N) \le d_{ac} + p_{cd} + d_{db}` for all inputs :math:`a, d` and
outputs :math:`b, c`, where :math:`p_{cd} = 1 + \min\{g \le N-2 : \Delta_g(c,d) = 1\}`
(:math:`\infty` if none); the violated entries are exactly the :math:`(k, j, a, b)` with
:math:`\sigma_{ab} \le k - j < \min(d_{ab}, N)`,
:math:`\sigma_{ab} = \min_{c,d}(d_{ac} + p_{cd} + d_{db})`.

**Corollary E.**  With time-varying delays, :math:`L_{ab}(k) = k - e_{ab}(k)` (or
:math:`-1`) and :math:`M_{db}(t) = \max_{l \le t} L_{db}(l)`: QI iff
:math:`M_{db}(L_{ac}(k) - p_{cd}) \le L_{ab}(k)`; the violated entries are the
:math:`(k, j, a, b)` with :math:`L_{ab}(k) < j \le \max_{c,d} M_{db}(L_{ac}(k) - p_{cd})`.

**Closure.**  The least QI structure containing a (time-varying) delay structure is one
(so it is also the least QI superset within the class), with delays given by the
min-plus closure :math:`\hat d \leftarrow \min(\hat d, \hat d \otimes P \otimes \hat d)`
truncated at :math:`N`.  For ``sensing-communication`` a least QI superset within the
class need not exist.

What is enumerated, for each size :math:`(m, p, N)`:

* every delay matrix with entries in :math:`\{0, \dots, N, \infty\}` (so that a delay
  of :math:`N`, which means never, appears beside :math:`\infty`); for time-varying
  delays every :math:`e(k)` with entries in :math:`\{0, \dots, k+1, \infty\}` (quick) or
  :math:`\{0, \dots, k, \infty\}` (the larger sizes);
* every pattern sequence :math:`\Delta_0, \dots, \Delta_{N-2}` (each the pattern of a
  plant, :func:`proofs.theorem1.chain_plant`; :math:`\Delta_{N-1}` never matters);
* and every plant with entries in a small set (:mod:`proofs._plants`, cancellations
  included), with the first lags taken, as qigraph does, from
  :math:`\Delta_0..\Delta_{\min(n,N-1)-1}` only (Cayley-Hamilton).

For each case, Definition 2's violated entries (:mod:`proofs._definition`, on stacked
matrices built here from the class's definition) are compared with the corollary's
(computed here from its statement, not by qigraph): equal sets, so equal verdicts and
equal counts.  qigraph's :func:`qigraph.classes.delays_qi` decides every case too, and,
within a budget, ``qg.check(method="corollary")`` (its violated-entry count and every
listed violation) and the closures of :func:`qigraph.closure`.  The block closure
(least fixpoint of :math:`\mathbf S \leftarrow \mathbf S + \mathbf S\boldsymbol\Delta
\mathbf S`, computed here) is compared with the min-plus closure and with the least QI
delay structure containing the input, found by enumerating the class.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from . import Tally, main_for
from . import _definition as D
from ._plants import family
from .lemma_encoding import communication_topologies, diameter_by_powers
from .theorem1 import _orbits, chain_plant  # one relabeling-orbit helper for both scripts

__all__ = ["run", "SIZES_QUICK", "SIZES_FULL", "TV_SIZES_QUICK", "TV_SIZES_FULL",
           "FAMILIES_QUICK", "FAMILIES_FULL", "delay_stacked", "corollary_d_violated",
           "infinite_horizon", "block_closure", "minplus_closure"]

INF = math.inf

SIZES_QUICK = ((1, 1, 1), (1, 1, 2), (1, 1, 3), (1, 1, 4), (1, 2, 2), (2, 1, 2), (1, 2, 3),
               (2, 1, 3), (2, 2, 1), (2, 2, 2), (2, 2, 3))
"""``(m, p, N)`` of fixed delays in quick mode."""

SIZES_FULL = SIZES_QUICK + ((1, 1, 6), (1, 2, 5), (2, 1, 5), (1, 3, 3), (3, 1, 3), (2, 2, 4),
                            (2, 3, 3))
r"""``(m, p, N)`` of fixed delays in the full run.  (3, 2, 3) is left out: transposing
(:math:`d \to d^\mathsf T`, :math:`\Delta_g \to \Delta_g^\mathsf T`) maps the class at
:math:`(m, p)` onto the class at :math:`(p, m)`, and a run of both gave identical counts."""

TV_SIZES_QUICK = ((1, 1, 3), (1, 2, 2), (2, 1, 2), (1, 2, 3), (2, 1, 3), (2, 2, 2))
"""``(m, p, N)`` of time-varying delays in quick mode, :math:`e_{ab}(k) \\in
\\{0..k+1, \\infty\\}`."""

TV_SIZES_FULL = TV_SIZES_QUICK + ((1, 1, 5), (1, 2, 4), (2, 1, 4), (2, 2, 3))
"""Adds sizes with :math:`e_{ab}(k) \\in \\{0..k, \\infty\\}` (values above :math:`k`
are :math:`\\infty` at time :math:`k`, as the quick sizes check)."""

FAMILIES_QUICK = ((1, 2, 2, (-1, 0, 1)), (2, 2, 2, (0, 1)), (2, 2, 2, (-1, 1)))
r"""``(n, m, p, values)`` of real plants in quick mode (entries in :math:`\{-1, 1\}`: many
cancellations; with one input or one output every delay structure is QI, so those
families would test nothing)."""

FAMILIES_FULL = FAMILIES_QUICK + ((2, 2, 2, (-1, 0, 1)), (2, 3, 2, (-1, 1)))
"""``(n, m, p, values)`` in the full run."""

API_LIMIT = {True: 1_500, False: 15_000}
"""Most cases per size sent through ``qg.check`` and ``qg.closure``."""

BY_SYMMETRY = {(2, 3, 3), (2, 2, 3, "tv")}
r"""Sizes run on one pattern sequence per orbit of the relabelings of inputs and outputs
(:func:`proofs.theorem1._orbits`), weighted by the orbit's size: relabeling maps the delay
matrices enumerated onto themselves, Definition 2 and the corollaries to themselves."""

CLOSURE_LIMIT = 50_000
"""Most time-varying delay sequences per size whose block closure is computed."""

LEAST_LIMIT = 700
"""Most delay matrices per size for the enumeration of the least QI superset in the
class (pairs of matrices: quadratic)."""


# -- the class, from its definition ------------------------------------------------------

def delay_matrices(m: int, p: int, values) -> np.ndarray:
    """Every ``m x p`` matrix with entries in ``values``, shape ``(K, m, p)`` float."""
    grid = np.array(list(itertools.product(values, repeat=m * p)), dtype=float)
    return grid.reshape(-1, m, p)


def delay_stacked(d: np.ndarray, N: int) -> np.ndarray:
    r"""Stacked :math:`\mathbf S` of delay matrices ``(K, m, p)``: entry
    :math:`(km + a, lp + b)` is 1 iff :math:`k \le N - 1` and :math:`l \le k - d_{ab}`."""
    return tv_stacked(np.repeat(d[:, None], N, axis=1), N)


def tv_stacked(e: np.ndarray, N: int) -> np.ndarray:
    r"""Stacked :math:`\mathbf S` of time-varying delays ``(K, N, m, p)``: entry
    :math:`(km + a, lp + b)` is 1 iff :math:`l \le k - e_{ab}(k)`."""
    K, _, m, p = e.shape
    k = np.arange(N)[None, :, None, None, None]
    l = np.arange(N + 1)[None, None, None, None, :]  # noqa: E741 - the paper's l
    known = l <= k - e[..., None]                      # (K, k, a, b, l)
    out = np.zeros((K, N + 1, m, N + 1, p), dtype=bool)
    out[:, :N] = known.transpose(0, 1, 2, 4, 3)
    return out.reshape(K, m * (N + 1), p * (N + 1))


def lags(seq: np.ndarray, N: int) -> np.ndarray:
    r""":math:`p_{cd} = 1 + \min\{g \le N - 2 : \Delta_g(c, d)\}`, :math:`\infty` if none,
    from ``seq`` ``(count, p, m)`` (batched over leading axes)."""
    seq = np.asarray(seq, dtype=bool)[..., :max(N - 1, 0), :, :]
    g = np.arange(1, seq.shape[-3] + 1, dtype=float)[:, None, None]
    return np.where(seq, g, INF).min(axis=-3, initial=INF)


def _sigma(d: np.ndarray, P: np.ndarray) -> np.ndarray:
    r""":math:`\min_{c,d} d_{ac} + p_{cd} + d_{db}`, batched over ``d`` ``(K, m, p)``."""
    total = d[:, :, :, None, None] + P[None, None, :, :, None] + d[:, None, None, :, :]
    return total.min(axis=(2, 3))


def corollary_d_violated(d: np.ndarray, P: np.ndarray, N: int) -> np.ndarray:
    r"""The entries Corollary D says are violated, as stacked bool arrays
    ``(K, m(N+1), p(N+1))``: :math:`\sigma_{ab} \le k - j < \min(d_{ab}, N)`."""
    K, m, p = d.shape
    sigma = _sigma(d, P)[:, None, :, None, :]
    cap = np.minimum(d, N)[:, None, :, None, :]
    T = (np.arange(N + 1)[:, None] - np.arange(N + 1)[None, :])[None, :, None, :, None]
    live = (np.arange(N + 1) < N)[None, :, None, None, None]
    out = live & (sigma <= T) & (T < cap)
    return out.reshape(K, m * (N + 1), p * (N + 1))


def infinite_horizon(d: np.ndarray, P: np.ndarray) -> np.ndarray:
    r"""The literature's condition :math:`d_{ab} \le d_{ac} + p_{cd} + d_{db}` for all
    :math:`a, b, c, d`, without the horizon."""
    return (d <= _sigma(d, P)).all(axis=(1, 2))


def block_closure(S: np.ndarray, delta: np.ndarray) -> np.ndarray:
    r"""Least fixpoint of :math:`\mathbf S \leftarrow \mathbf S + \mathbf S
    \boldsymbol\Delta\mathbf S`, batched over ``S``."""
    S = np.array(S, dtype=bool)
    while True:
        grown = S | D.bool_product(D.bool_product(S, delta), S)
        if np.array_equal(grown, S):
            return S
        S = grown


def minplus_closure(d: np.ndarray, P: np.ndarray, N: int) -> np.ndarray:
    r"""Fixpoint of :math:`\hat d \leftarrow \min(\hat d, \sigma(\hat d))`, everything
    truncated at :math:`N` (:math:`N` = never), batched."""
    capped = np.minimum(d, N)
    while True:
        grown = np.minimum(capped, np.minimum(_sigma(capped, P), N))
        if np.array_equal(grown, capped):
            return capped
        capped = grown


def _delta(seq: np.ndarray, N: int) -> np.ndarray:
    p, m = seq.shape[-2:]
    return D.stacked_delta(np.concatenate([seq, np.zeros((1, p, m), bool)]), N)


def _weighted(seqs: np.ndarray, symmetric: bool) -> tuple[list, list[int]]:
    """The sequences with weight 1, or one per relabeling orbit with its size."""
    if not symmetric:
        return list(seqs), [1] * len(seqs)
    return _orbits(list(seqs), seqs.shape[-1], seqs.shape[-2])


def _orbit_note(seqs, weights) -> str:
    return f" (by symmetry: one per orbit, {len(seqs)} run)" if len(seqs) < sum(weights) else ""


def _sequences(m: int, p: int, N: int) -> np.ndarray:
    count = max(N - 1, 0)
    if count == 0:
        return np.zeros((1, 0, p, m), dtype=bool)
    return D.all_binary(count, p * m).reshape(-1, count, p, m)


# -- Corollary D on every pattern sequence -----------------------------------------------------

def _fixed(m: int, p: int, N: int, tally: Tally, *, quick: bool, stats: dict) -> None:
    import qigraph as qg
    from qigraph.classes import delays_qi

    values = [*range(N + 1), INF]
    d = delay_matrices(m, p, values)
    S = delay_stacked(d, N)
    capped = np.minimum(d, N)
    budget = API_LIMIT[quick]
    seqs, weights = _weighted(_sequences(m, p, N), (m, p, N) in BY_SYMMETRY)
    cases = qi_count = lit_bad = weak_bad = repr_bad = api = closures = least = 0
    closure_bad = least_bad = 0
    distinct = np.unique(capped.reshape(len(d), -1), axis=0, return_index=True)[1]
    # pairs (i, j) with S(d_j) containing S(d_i), for the least-superset enumeration
    few = distinct[:LEAST_LIMIT] if len(distinct) <= LEAST_LIMIT else None
    if few is not None:
        flat = capped[few].reshape(len(few), -1)
        contains = (flat[None, :, :] <= flat[:, None, :]).all(axis=2)  # [i, j]: S_i <= S_j
    for seq, w in zip(seqs, weights, strict=True):
        delta = _delta(seq, N)
        P = lags(seq, N)
        violated = D.violated(S, delta)
        definition = ~violated.any(axis=(1, 2))
        predicted = corollary_d_violated(d, P, N)
        wrong = np.flatnonzero((predicted != violated).any(axis=(1, 2)))
        for i in wrong[:1]:
            tally.expect(False, f"Corollary D's violated entries differ from Definition 2 at "
                         f"(m, p, N) = {(m, p, N)}, d = {d[i].tolist()}, "
                         f"Delta = {seq.astype(int).tolist()}")
        stats["mismatch"] += len(wrong) * w
        got = delays_qi(d, P, horizon=N)
        stats["vectorised_bad"] += int((got != definition).sum()) * w
        literature = infinite_horizon(d, P)
        lit_bad += int((literature != definition).sum()) * w
        stats["literature_claims_qi_wrongly"] += int((literature & ~definition).sum()) * w
        if lit_bad and stats["smallest_literature"] is None:
            i = int(np.flatnonzero(literature != definition)[0])
            stats["smallest_literature"] = (m, p, N, d[i].tolist(), seq.astype(int).tolist())
        # a delay of N or more means never: the structure, and Corollary D, cannot tell
        as_inf = np.where(d >= N, INF, d)
        repr_bad += int((infinite_horizon(as_inf, P) != literature).sum()) * w
        if N >= 3:  # power check: first lags of Delta_0 alone
            weak = ~corollary_d_violated(d, lags(seq[:1], 2), N).any(axis=(1, 2))
            weak_bad += int((weak != definition).sum()) * w
        # the closure: block closure = delay structure of the min-plus closure
        closed = block_closure(S[distinct], delta)
        star = minplus_closure(d[distinct], P, N)
        same = (closed == delay_stacked(star, N)).all(axis=(1, 2))
        closure_bad += int((~same).sum()) * w
        closures += len(distinct) * w
        if few is not None:  # least QI delay superset by enumeration = the closure
            ok = definition[few]
            for i in range(len(few)):
                above = np.flatnonzero(contains[i] & ok)
                best = flat[above].max(axis=0)  # intersection of delay structures
                if not np.array_equal(best, star[i].ravel()):
                    least_bad += w
            least += len(few) * w
        cases += len(d) * w
        qi_count += int(definition.sum()) * w
        if budget >= len(d):
            budget -= len(d)
            api += _api_fixed(qg, d, seq, N, violated, tally)
    stats["cases"] += cases
    stats["literature"] += lit_bad
    stats["weak"] += weak_bad
    stats["closure_bad"] += closure_bad
    stats["least_bad"] += least_bad
    stats["representation"] += repr_bad
    tally.expect(closure_bad == 0, f"the block closure is not the min-plus closure's delay "
                 f"structure in {closure_bad} cases at (m, p, N) = {(m, p, N)}")
    tally.expect(least_bad == 0, f"the least QI delay superset is not the closure in "
                 f"{least_bad} cases at (m, p, N) = {(m, p, N)}")
    tally.verified.append(
        f"(m, p, N) = {(m, p, N)}: {len(d)} delay matrices in {{0..{N}, inf}} x "
        f"{sum(weights)} sequences{_orbit_note(seqs, weights)} = {cases} cases, {qi_count} "
        f"QI: Corollary D's violated "
        f"entries = Definition 2's on all; infinite-horizon condition wrong on {lit_bad}; "
        f"closure = min-plus closure on {closures} (distinct structure, sequence)"
        + (f", least QI delay superset by enumeration on {least}" if least else "")
        + (f"; {api} cases through qg.check and qg.closure" if api else ""))


def _plant(qg, seq, *, m: int, p: int):
    """A plant realizing the lag sequence ``seq`` (a one-state plant with B = C = 0 when no
    input ever moves an output)."""
    if seq.size and seq.any():
        return qg.Plant(*chain_plant(seq))
    return qg.Plant([[0]], np.zeros((1, m), int), np.zeros((p, 1), int))


def _api_fixed(qg, d, seq, N: int, violated: np.ndarray, tally: Tally) -> int:
    """qg.check(corollary) and qg.closure on a plant realizing ``seq``."""
    m, p = d.shape[1:]
    plant = _plant(qg, seq, m=m, p=p)
    delta = _delta(seq, N)
    for i, x in enumerate(d):
        st = qg.delays(x, horizon=N)
        report = qg.check(plant, st, method="corollary", max_violations=None)
        rows, cols = np.nonzero(violated[i])
        entries = sorted((int(r) // m, int(c) // p, int(r) % m, int(c) % p)
                         for r, c in zip(rows, cols, strict=True))
        tally.expect(report.violated_entries == len(entries) and
                     [v.entry for v in report.violations] == entries,
                     f"qg.check(corollary) lists other entries than Definition 2 at "
                     f"(m, p, N) = {(m, p, N)}, d = {x.tolist()}")
        for v in report.violations[:3]:
            tally.expect(_valid(v, st, seq), f"invalid Theorem 1 violation {v} at "
                         f"d = {x.tolist()}, Delta = {seq.astype(int).tolist()}")
        closed = qg.closure(plant, st)
        tally.expect(closed.kind == "delays" and np.array_equal(
            closed.stacked(), block_closure(st.stacked(), delta)),
            f"qg.closure differs from the block closure at d = {x.tolist()}")
    return len(d)


def _valid(v, st, seq) -> bool:
    B = st.blocks()
    return (1 <= v.k < st.horizon and 0 <= v.j < v.k and v.j + 1 <= v.h <= v.k
            and 0 <= v.g <= v.h - v.j - 1 and bool(B[v.k, v.h][v.a, v.c])
            and bool(seq[v.g][v.c, v.d]) and bool(B[v.h - v.g - 1, v.j][v.d, v.b])
            and not B[v.k, v.j][v.a, v.b])


# -- Corollary D on real plants (Cayley-Hamilton, cancellations) -----------------------------------

def _plants(n: int, m: int, p: int, values, tally: Tally, stats: dict) -> None:
    from qigraph.classes import delays_qi

    horizons = range(1, n + 4)
    fam = family(n, m, p, values, max(horizons))
    w = fam.weight
    A, B, C = (np.abs(x) for x in fam.example)  # the graph of one plant per sequence
    walks = D.batched_markov_patterns(A, B, C, max(horizons))
    cases = qi = graph_differs = 0
    for N in horizons:
        d = delay_matrices(m, p, [*range(N + 1), INF])
        S = delay_stacked(d, N)
        for u, seq in enumerate(fam.patterns):
            short = lags(seq[:min(n, N - 1)], N)  # what qigraph's corollary is given
            full = lags(seq, N)
            tally.expect(np.array_equal(short, full), f"first lags need more than n patterns "
                         f"(Cayley-Hamilton) for plant {[x[u].tolist() for x in fam.example]}")
            definition = D.is_qi(S, _delta(seq[:max(N - 1, 0)], N))
            bad = int((delays_qi(d, short, horizon=N) != definition).sum())
            stats["plants_bad"] += bad * int(w[u])
            cases += len(d) * int(w[u])
            qi += int(definition.sum()) * int(w[u])
            graph = delays_qi(d, lags(walks[u], N), horizon=N)
            graph_differs += int((graph != definition).sum())
            stats["graph_claims_qi_wrongly"] += int((graph & ~definition).sum())
    stats["plant_cases"] += cases
    stats["graph_differs"] += graph_differs
    tally.verified.append(
        f"{fam.label()} ({len(w)} distinct sequences, {fam.cancellations} plants with a "
        f"cancellation) x every delay matrix in {{0..N, inf}} x N in 1..{n + 3}: {cases} "
        f"cases, {qi} QI, delays_qi with the lags of Delta_0..Delta_(min(n,N-1)-1) = "
        f"Definition 2 on all; with the lags of the plant's graph instead it differs on "
        f"{graph_differs} (representative plant, d, N)")


# -- Corollary E ---------------------------------------------------------------------------------

def tv_matrices(m: int, p: int, N: int, *, beyond: bool) -> np.ndarray:
    """Every ``e(0..N-1)`` with entries of ``e(k)`` in ``{0..k(+1), inf}``, ``(K, N, m, p)``."""
    per_k = [delay_matrices(m, p, [*range(k + 1 + beyond), INF]) for k in range(N)]
    index = np.array(list(itertools.product(*[range(len(x)) for x in per_k])))
    return np.stack([per_k[k][index[:, k]] for k in range(N)], axis=1)


def corollary_e_violated(e: np.ndarray, P: np.ndarray, N: int) -> np.ndarray:
    r"""The entries Corollary E says are violated: :math:`L_{ab}(k) < j \le U_{ab}(k)`."""
    K, _, m, p = e.shape
    k = np.arange(N)[None, :, None, None]
    L = np.where(e <= k, k - np.minimum(e, N), -1).astype(np.int64)   # (K, N, m, p)
    M = np.concatenate([np.full((K, 1, m, p), -1), np.maximum.accumulate(L, axis=1)], axis=1)
    U = np.full(L.shape, -1)
    for c, dd in itertools.product(range(p), range(m)):
        if math.isfinite(P[c, dd]):
            t = np.clip(L[:, :, :, c] - int(P[c, dd]) + 1, 0, N)       # (K, N, a)
            forced = np.take_along_axis(M[:, :, dd, :], t.reshape(K, -1)[:, :, None], axis=1)
            U = np.maximum(U, forced.reshape(K, N, m, p))
    j = np.arange(N + 1)[None, None, None, :, None]
    out = np.zeros((K, N + 1, m, N + 1, p), dtype=bool)
    out[:, :N] = (L[:, :, :, None, :] < j) & (j <= U[:, :, :, None, :])
    return out.reshape(K, m * (N + 1), p * (N + 1))


def _time_varying(m: int, p: int, N: int, tally: Tally, *, quick: bool, beyond: bool,
                  stats: dict) -> None:
    import qigraph as qg

    e = tv_matrices(m, p, N, beyond=beyond)
    S = tv_stacked(e, N)
    seqs, weights = _weighted(_sequences(m, p, N), (m, p, N, "tv") in BY_SYMMETRY)
    budget = API_LIMIT[quick] // 2
    closures = len(e) <= CLOSURE_LIMIT
    cases = qi_count = api = prefix_bad = 0
    for seq, w in zip(seqs, weights, strict=True):
        delta = _delta(seq, N)
        violated = D.violated(S, delta)
        predicted = corollary_e_violated(e, lags(seq, N), N)
        wrong = np.flatnonzero((predicted != violated).any(axis=(1, 2)))
        for i in wrong[:1]:
            tally.expect(False, f"Corollary E's violated entries differ from Definition 2 at "
                         f"(m, p, N) = {(m, p, N)}, e = {e[i].tolist()}, "
                         f"Delta = {seq.astype(int).tolist()}")
        stats["tv_mismatch"] += len(wrong) * w
        if closures:  # the block closure's known sets are prefixes {j <= L}: one of the class
            closed = block_closure(S, delta).reshape(len(e), N + 1, m, N + 1, p)[:, :N, :, :N]
            known = closed.transpose(0, 1, 2, 4, 3)                   # (K, k, a, b, j)
            prefix = (known[..., 1:] <= known[..., :-1]).all(axis=(1, 2, 3, 4))
            prefix_bad += int((~prefix).sum()) * w
        cases += len(e) * w
        qi_count += int((~violated.any(axis=(1, 2))).sum()) * w
        if budget >= len(e):
            budget -= len(e)
            api += _api_tv(qg, e, seq, N, violated, tally)
    stats["tv_cases"] += cases
    tally.expect(prefix_bad == 0, f"the block closure of {prefix_bad} time-varying delay "
                 f"structures is not one, at (m, p, N) = {(m, p, N)}")
    top = "k+1" if beyond else "k"
    tally.verified.append(
        f"time-varying (m, p, N) = {(m, p, N)}: {len(e)} delay sequences e(k) in "
        f"{{0..{top}, inf}} x {sum(weights)} sequences{_orbit_note(seqs, weights)} = "
        f"{cases} cases, {qi_count} QI: "
        f"Corollary E's violated entries = Definition 2's on all"
        + ("; the block closure is a time-varying delay structure on all" if closures else "")
        + (f"; {api} cases through qg.check and qg.closure" if api else ""))


def _api_tv(qg, e, seq, N: int, violated: np.ndarray, tally: Tally) -> int:
    m, p = e.shape[2:]
    plant = _plant(qg, seq, m=m, p=p)
    delta = _delta(seq, N)
    for i, x in enumerate(e):
        st = qg.time_varying_delays(list(x), horizon=N)
        report = qg.check(plant, st, method="corollary", max_violations=None)
        tally.expect(report.violated_entries == int(violated[i].sum()),
                     f"qg.check(corollary) counts other entries than Definition 2 at "
                     f"(m, p, N) = {(m, p, N)}, e = {x.tolist()}")
        for v in report.violations[:3]:
            tally.expect(_valid(v, st, seq), f"invalid Theorem 1 violation {v} at "
                         f"e = {x.tolist()}, Delta = {seq.astype(int).tolist()}")
        closed = qg.closure(plant, st)
        tally.expect(closed.kind == "time-varying-delays" and np.array_equal(
            closed.stacked(), block_closure(st.stacked(), delta)),
            f"qg.closure differs from the block closure at e = {x.tolist()}")
    return len(e)


# -- sensing-communication: no least QI superset within the class -----------------------------------

def _sc_stacked(S: np.ndarray, Z: np.ndarray, N: int) -> np.ndarray:
    m, p = S.shape
    r = diameter_by_powers(Z)
    blocks = {(k, j): D.bool_product(D.bool_power(Z, min(r, k - j)), S)
              for k in range(N) for j in range(k + 1)}
    return D.stacked_s(blocks, N, m, p)


def _sc_class(m: int, p: int, N: int) -> tuple[np.ndarray, list]:
    """The distinct structures of the class (every S, every Z >= I), with one (S, Z) each."""
    seen: dict[bytes, int] = {}
    members, params = [], []
    for Z in communication_topologies(m):
        for S in D.all_binary(m, p):
            st = _sc_stacked(S, Z, N)
            if st.tobytes() not in seen:
                seen[st.tobytes()] = len(members)
                members.append(st)
                params.append((S, Z))
    return np.array(members), params


def _least_missing(members: np.ndarray, qi: np.ndarray) -> np.ndarray:
    """For each member, whether its QI supersets in the class have no least element."""
    flat = members.reshape(len(members), -1).astype(np.float32)
    contains = (flat @ (1 - flat).T) == 0          # [i, j]: member i <= member j
    sups = contains & qi[None, :]
    inter = (sups.astype(np.float32) @ (1 - flat)) == 0   # intersection of the supersets
    equal = ((inter.astype(np.float32) @ (1 - flat).T) == 0) & \
            (((1 - inter).astype(np.float32) @ flat.T) == 0)
    return ~(equal & sups).any(axis=1)


COUNTEREXAMPLE = {
    "A": [[0, 0], [1, 0]], "B": [[1, 0, 0], [0, 0, 0]], "C": [[0, 1], [0, 0]],
    "S": [[0, 1], [1, 0], [0, 0]], "Z": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "N": 3,
    "minimal": ([[1, 0, 0], [1, 1, 0], [0, 0, 1]], [[1, 0, 0], [0, 1, 1], [1, 0, 1]])}
"""``docs/theory.rst``'s counterexample: :math:`\\Delta_0 = 0`, :math:`\\Delta_1 = E_{00}`
(input 0 moves output 0 two steps later); two minimal QI supersets with the same
:math:`S` and different :math:`Z`."""


FIXED_Z = {"deltas": [[[0, 0, 1], [0, 0, 0]], [[0, 0, 0], [0, 0, 0]]],
           "S": [[1, 0], [0, 0], [0, 1]], "Z": [[1, 1, 0], [0, 1, 0], [0, 0, 1]], "N": 3}
r"""A counterexample with :math:`Z` fixed (input 0 hears input 1; input 2 moves output 0 one
step later): the QI structures :math:`(S', Z)`, :math:`S' \ge S`, have no least one."""


def _fixed_z(tally: Tally) -> None:
    c = FIXED_Z
    S, Z = (np.array(c[k], dtype=bool) for k in ("S", "Z"))
    N = c["N"]
    delta = _delta(np.array(c["deltas"], dtype=bool), N)
    above = [T for T in D.all_binary(*S.shape) if not (S & ~T).any()
             and D.is_qi(_sc_stacked(T, Z, N), delta)]
    minimal = [T for T in above if not any((U <= T).all() and (U != T).any() for U in above)]
    meet = np.logical_and.reduce(minimal)
    tally.expect(len(minimal) >= 2 and not D.is_qi(_sc_stacked(meet, Z, N), delta),
                 "the fixed-Z counterexample has a least QI superset")
    tally.verified.append(
        f"sensing-communication with Z = {c['Z']} fixed, Delta_0 = {c['deltas'][0]}, "
        f"Delta_1 = 0, S = {c['S']}, N = {N}: {len(above)} QI (S' >= S, Z), "
        f"{len(minimal)} minimal ({', '.join(str(T.astype(int).tolist()) for T in minimal)}), "
        "whose meet is not QI: no least")


def _sensing_communication(tally: Tally, *, quick: bool) -> None:
    import qigraph as qg

    c = COUNTEREXAMPLE
    N = c["N"]
    S, Z = (np.array(c[k], dtype=bool) for k in ("S", "Z"))
    m, p = S.shape
    seq = np.array(D.markov_patterns(c["A"], c["B"], c["C"], N - 1))
    members, params = _sc_class(m, p, N)
    delta = _delta(seq, N)
    qi = D.is_qi(members, delta)
    base = _sc_stacked(S, Z, N)
    above = [i for i in range(len(members)) if qi[i] and not (base & ~members[i]).any()]
    minimal = [i for i in above if not any(j != i and not (members[j] & ~members[i]).any()
                                           for j in above)]
    found = sorted(tuple(map(tuple, params[i][1].astype(int).tolist())) for i in minimal)
    want = sorted(tuple(map(tuple, x)) for x in c["minimal"])
    tally.expect(found == want and all(np.array_equal(params[i][0], S) for i in minimal),
                 f"the counterexample's minimal QI supersets are {found}, not {want}")
    plant = qg.Plant(c["A"], c["B"], c["C"])
    for i in minimal:
        st = qg.sensing_communication(params[i][0], params[i][1], horizon=N)
        tally.expect(qg.check(plant, st, method="corollary").qi, "a minimal superset is not QI")
    block = block_closure(base, delta)
    in_class = any(np.array_equal(block, x) for x in members)
    tally.expect(not in_class, "the block closure of the counterexample is in the class")
    tally.verified.append(
        f"sensing-communication counterexample (m, p, N) = {(m, p, N)}, Delta_0 = 0, "
        f"Delta_1 = E_00, S = {c['S']}, Z = I: of the {len(members)} structures of the class, "
        f"{len(above)} are QI supersets, with {len(minimal)} minimal ones (Z = "
        f"{' and '.join(map(str, c['minimal']))}): no least; the block closure is not in the "
        "class")
    _fixed_z(tally)
    sizes = ((2, 2, 2), (2, 2, 3)) if quick else ((2, 2, 2), (2, 2, 3), (2, 3, 3), (2, 2, 4),
                                                   (3, 2, 2), (3, 2, 3))
    for m, p, N in sizes:
        members, _ = _sc_class(m, p, N)
        seqs = _sequences(m, p, N)
        missing = cases = 0
        for seq in seqs:
            none = _least_missing(members, D.is_qi(members, _delta(seq, N)))
            missing += int(none.sum())
            cases += len(members)
        tally.verified.append(
            f"sensing-communication (m, p, N) = {(m, p, N)}: {len(members)} structures x "
            f"{len(seqs)} sequences = {cases} cases; {missing} without a least QI superset "
            "in the class")
        if (m, p, N) == (3, 2, 3):
            tally.expect(missing > 0, "no counterexample at (3, 2, 3)")
        elif m < 3:
            tally.expect(missing == 0, f"a counterexample at (m, p, N) = {(m, p, N)}")


def run(*, quick: bool) -> object:
    tally = Tally(
        "Corollary D (delays)",
        "with S_{k,l}(a,b) = 1 iff l <= k - d_ab, Problem 2 is convex iff min(d_ab, N) <= "
        "d_ac + p_cd + d_db for all a, b, c, d (p_cd the first lag within g <= N-2); the "
        "violated entries are sigma_ab <= k - j < min(d_ab, N); Corollary E for "
        "time-varying delays; the closure of a (time-varying) delay structure is one")
    stats = dict.fromkeys(("cases", "mismatch", "vectorised_bad", "literature", "weak",
                           "representation", "closure_bad", "least_bad", "plant_cases",
                           "plants_bad", "tv_cases", "tv_mismatch",
                           "literature_claims_qi_wrongly", "graph_differs",
                           "graph_claims_qi_wrongly"), 0)
    stats["smallest_literature"] = None
    for m, p, N in (SIZES_QUICK if quick else SIZES_FULL):
        _fixed(m, p, N, tally, quick=quick, stats=stats)
    tally.expect(stats["vectorised_bad"] == 0,
                 f"delays_qi differs from Definition 2 on {stats['vectorised_bad']} cases")
    tally.expect(stats["literature_claims_qi_wrongly"] == 0,
                 "the infinite-horizon condition calls a non-QI structure QI")
    tally.expect(stats["literature"] > 0, "the enumeration cannot tell the horizon matters")
    tally.expect(stats["weak"] > 0, "the enumeration cannot tell later lags matter")
    for n, m, p, values in (FAMILIES_QUICK if quick else FAMILIES_FULL):
        _plants(n, m, p, values, tally, stats)
    tally.expect(stats["plants_bad"] == 0, f"Corollary D with Cayley-Hamilton lags differs "
                 f"from Definition 2 on {stats['plants_bad']} plant cases")
    tally.expect(stats["graph_claims_qi_wrongly"] == 0,
                 "the graph's lags call a non-QI structure QI")
    for m, p, N in TV_SIZES_QUICK:
        _time_varying(m, p, N, tally, quick=quick, beyond=True, stats=stats)
    if not quick:
        for m, p, N in TV_SIZES_FULL[len(TV_SIZES_QUICK):]:
            _time_varying(m, p, N, tally, quick=quick, beyond=False, stats=stats)
    _sensing_communication(tally, quick=quick)
    tally.verified.append(
        f"{stats['cases']} (delay matrix, sequence) cases, {stats['plant_cases']} "
        f"(plant, delay matrix, N) cases, {stats['tv_cases']} time-varying cases in all")
    tally.verified.append(
        f"power check: first lags of Delta_0 alone (later lags ignored) disagree with "
        f"Definition 2 on {stats['weak']} cases")
    *size, d, seq = stats["smallest_literature"] or (None,) * 5
    tally.findings.append(
        f"the infinite-horizon condition d_ab <= d_ac + p_cd + d_db (the literature's, "
        f"without the horizon) is sufficient but not necessary: wrong on "
        f"{stats['literature']} cases, every one 'not QI' where the structure is QI, because "
        f"it also asks it of chains of N steps or more and of delays >= N; first at "
        f"(m, p, N) = {tuple(size)}, d = {d}, Delta = {seq}")
    tally.findings.append(
        f"a delay of N or more means never, as inf does, but the infinite-horizon condition "
        f"tells them apart: replacing each delay >= N by inf changes its verdict on "
        f"{stats['representation']} cases (Corollary D's min(d_ab, N) cannot)")
    tally.findings.append(
        f"first lags must come from the exact Markov parameters: with the lags of the "
        f"plant's graph (propagation delays), an exact cancellation makes the test wrong on "
        f"{stats['graph_differs']} (plant, d, N) cases, always 'not QI' where it is QI")
    tally.findings.append(
        "the QI closure of a delay structure is the delay structure of the min-plus closure "
        "(truncated at N), hence the least QI superset within the class; the same for "
        "time-varying delays; sensing-communication has no least QI superset within its "
        "class in general (smallest found: m = 3, p = 2, N = 3)")
    return tally.done()


if __name__ == "__main__":
    main_for(run)
