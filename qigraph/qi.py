r"""Deciding quadratic invariance: :func:`check` and its methods.

:math:`\mathcal S = \mathrm{Sparse}(\mathbf S)` is QI with respect to :math:`\mathbf{CB}`
when :math:`\mathbf{L}\,\mathbf{CB}\,\mathbf{L}' \in \mathcal S` for all
:math:`\mathbf L, \mathbf L' \in \mathcal S` (Definition 2).  Each method below decides
it on its own:

``theorem``
    Theorem 1: :math:`S_{k,h}\Delta_g S_{h-g-1,j} \le S_{k,j}` for
    :math:`k \in [1, N-1]`, :math:`j \in [0, k-1]`, :math:`h \in [j+1, k]`,
    :math:`g \in [0, h-j-1]`, one block product per :math:`(k, h, g)` against all
    :math:`j` at once.
``product``
    the stacked test :math:`\mathbf S \boldsymbol\Delta \mathbf S \le \mathbf S`
    (equation (binary_big)), two products of the causal parts, kept bit-packed.
``elementwise``
    Rotkowitz and Lall's entrywise test
    :math:`\mathbf S(k,i)\boldsymbol\Delta(i,j)\mathbf S(j,l)(1-\mathbf S(k,l)) = 0`, one
    nonzero :math:`\boldsymbol\Delta(i,j)` at a time.
``graph``
    path closure on the time-expanded graph (:mod:`qigraph.graph`).
``corollary``
    the reduced test of the structure's class (:mod:`qigraph.classes`); an error for a
    class without one.
``sampling``
    Definition 2 on random exact :math:`\mathbf L, \mathbf L' \in \mathcal S`
    (:mod:`qigraph.sampling`): a counterexample is certain, its absence is
    probabilistic with a stated bound.
``symbolic``
    the generic verdict for a plant with polynomial entries in parameters, and the
    polynomial conditions under which it changes (:mod:`qigraph.symbolic`).
``auto``
    the corollary when the class has one, else ``product``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import binary
from .classes import REDUCED_TESTS, EntryViolations
from .errors import InvalidInputError
from .plant import ARITHMETICS, NUMERIC_RTOL, Plant, require_compatible
from .report import QIReport, Violation, inequality_text
from .structure import InformationStructure

__all__ = ["check", "check_patterns", "METHODS", "PATTERN_METHODS", "Inequality",
           "theorem_inequalities"]

MAX_VIOLATIONS = 1000
"""Default cap on the violations a report lists (all are counted)."""


def check(plant: Plant, structure: InformationStructure, *, method: str = "auto",
          arithmetic: str = "exact", rtol: float = NUMERIC_RTOL,
          max_violations: int | None = MAX_VIOLATIONS, rng=None,
          samples: int | None = None) -> QIReport:
    r"""Decide whether Sparse(S) is QI with respect to :math:`\mathbf{CB}`.

    Parameters
    ----------
    plant : Plant
        Or a :class:`qigraph.SymbolicPlant` with ``method="symbolic"``.
    structure : InformationStructure
        With ``structure.inputs == plant.m`` and ``structure.outputs == plant.p``.
    method : str
        One of :data:`METHODS` or ``"auto"``.
    arithmetic : {"exact", "structural", "numeric"}
        How the Markov patterns :math:`\Delta_g` are computed.
    rtol : float
        Relative tolerance of the ``numeric`` arithmetic, recorded in the report.
    max_violations : int or None
        How many violations to list (they are all counted); None lists all.
    rng : None, int or numpy.random.Generator
        ``sampling`` only: the randomness (the seed used is ``report.seed``).
    samples : int, optional
        ``sampling`` only: at most this many pairs are drawn
        (:data:`qigraph.sampling.DEFAULT_SAMPLES` by default).

    Returns
    -------
    QIReport

    Examples
    --------
    The paper's Example 1 is QI; its five inequalities of Theorem 1 hold:

    >>> import qigraph as qg
    >>> plant = qg.Plant([[0, 0, 1], [-2, 0, 0], [0, 3, 0]], [[1, 0], [1, 0], [0, 1]])
    >>> st = qg.InformationStructure.from_blocks({
    ...     (0, 0): [[0, 0, 0], [1, 0, 0]], (1, 0): [[0, 0, 1], [0, 1, 1]],
    ...     (1, 1): [[1, 0, 0], [1, 0, 0]], (2, 0): [[1, 1, 1], [0, 0, 1]],
    ...     (2, 1): [[1, 0, 1], [1, 1, 0]], (2, 2): [[0, 1, 0], [0, 0, 0]]},
    ...     horizon=3, inputs=2, outputs=3)
    >>> report = qg.check(plant, st, method="theorem")
    >>> report.qi, report.inequalities
    (True, 5)

    Forgetting :math:`y_0^3` at time 2 breaks it:

    >>> blocks = st.nonzero_blocks(); blocks[(2, 0)] = [[1, 1, 0], [0, 0, 1]]
    >>> bad = qg.InformationStructure.from_blocks(blocks, horizon=3, inputs=2, outputs=3)
    >>> qg.check(plant, bad).violations[0]
    Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)

    Random :math:`\mathbf L, \mathbf L'` in Sparse(S) find it too, with a witness:

    >>> report = qg.check(plant, bad, method="sampling", rng=0)
    >>> report.qi, report.samples, report.seed, report.witness.entry
    (False, 1, 0, (4, 2))
    >>> qg.check(plant, st, method="sampling", rng=0).miss_probability
    Fraction(1, 2147483648)
    """
    if method != "auto" and method not in METHODS:
        raise InvalidInputError("method", expected="one of " + ", ".join(["auto", *METHODS]),
                                found=repr(method))
    if arithmetic not in ARITHMETICS:
        raise InvalidInputError("arithmetic", expected="one of " + ", ".join(ARITHMETICS),
                                found=repr(arithmetic))
    if method != "sampling" and (rng is not None or samples is not None):
        raise InvalidInputError("rng" if rng is not None else "samples",
                                expected="only with method 'sampling'", found=f"method {method!r}")
    if method in ("sampling", "symbolic") and arithmetic != "exact":
        raise InvalidInputError("arithmetic", expected=f"'exact' with method {method!r}",
                                found=repr(arithmetic))
    if method == "symbolic":
        from .symbolic import analyze

        _check_limit(max_violations)
        return analyze(plant, structure, max_violations=max_violations)
    require_compatible(plant, structure)
    _check_limit(max_violations)
    if method == "sampling":
        return _sampling(plant, structure, rng=rng, samples=samples, limit=max_violations)
    if method == "auto":
        method = "corollary" if structure.kind in REDUCED_TESTS else "product"
    spec = METHODS[method]
    deltas = plant.markov_patterns(spec.patterns(structure.horizon, plant.n),
                                   arithmetic=arithmetic, rtol=rtol)
    count, violated, violations = spec.run(plant, structure, deltas, limit=max_violations)
    return QIReport(
        qi=not violated, method=method, arithmetic=arithmetic, inequalities=count,
        violations=tuple(violations), violated_entries=violated,
        tolerance=float(rtol) if arithmetic == "numeric" else None)


def _check_limit(max_violations) -> None:
    if max_violations is not None and (isinstance(max_violations, bool) or not isinstance(
            max_violations, int) or max_violations < 1):
        raise InvalidInputError("max_violations", expected="an integer >= 1 or None",
                                found=repr(max_violations))


def _sampling(plant: Plant, structure: InformationStructure, *, rng, samples: int | None,
              limit: int | None) -> QIReport:
    from .sampling import DEFAULT_SAMPLES, miss_probability, sample

    out = sample(plant, structure, rng=rng, limit=limit,
                 samples=DEFAULT_SAMPLES if samples is None else samples)
    found = out.witness is not None
    return QIReport(
        qi=not found, method="sampling", arithmetic="exact", inequalities=out.samples,
        violations=out.violations, violated_entries=out.violated_entries,
        seed=out.seed, samples=out.samples, witness=out.witness,
        miss_probability=None if found else miss_probability(out.samples))


PATTERN_METHODS = ("theorem", "product", "elementwise", "graph")
"""The methods :func:`check_patterns` runs: those that need the patterns and nothing else
of the plant."""


def check_patterns(structure: InformationStructure, deltas, *, method: str = "theorem",
                   arithmetic: str = "exact", max_violations: int | None = MAX_VIOLATIONS
                   ) -> QIReport:
    r"""Decide QI from the Markov patterns :math:`\Delta_g` alone, without a plant.

    QI depends on the plant only through :math:`\Delta_0, \Delta_1, \dots`; this is for
    callers that have the patterns but no rational plant, such as the generic patterns
    of a :class:`qigraph.SymbolicPlant` (:mod:`qigraph.symbolic`).

    Parameters
    ----------
    structure : InformationStructure
    deltas : sequence of (p, m) binary matrices
        :math:`\Delta_0, \Delta_1, \dots`; at least :math:`N - 1` of them
        (:math:`N` for ``elementwise``); extra ones are not used.
    method : str
        One of :data:`PATTERN_METHODS`.
    arithmetic : str
        How the patterns were computed, recorded in the report.
    max_violations : int or None
        As in :func:`check`.

    Returns
    -------
    QIReport

    Examples
    --------
    The chain :math:`x_0 \to x_1` with :math:`B = C = I` has :math:`\Delta_0 = I` and
    :math:`\Delta_1 = A`; sensing :math:`S = I` over :math:`N = 3` is not QI:

    >>> import qigraph as qg
    >>> report = check_patterns(qg.sensing([[1, 0], [0, 1]], horizon=3),
    ...                         [[[1, 0], [0, 1]], [[0, 0], [1, 0]]])
    >>> report.qi, report.violations
    (False, (Violation(k=2, h=2, g=1, j=0, a=1, c=1, d=0, b=0),))
    """
    if method not in PATTERN_METHODS:
        raise InvalidInputError("method", expected="one of " + ", ".join(PATTERN_METHODS),
                                found=repr(method))
    if not isinstance(structure, InformationStructure):
        raise InvalidInputError("structure", expected="a qigraph.InformationStructure",
                                found=type(structure).__name__)
    _check_limit(max_violations)
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    needed = METHODS[method].patterns(N, 0)
    deltas = list(deltas)
    if len(deltas) < needed:
        raise InvalidInputError("deltas", expected=f"at least {needed} patterns for horizon {N}",
                                found=f"{len(deltas)}")
    deltas = [binary.as_binary(D, key=f"deltas[{g}]", shape=(p, m))
              for g, D in enumerate(deltas[:needed])]
    count, violated, violations = METHODS[method].run(None, structure, deltas,
                                                       limit=max_violations)
    return QIReport(qi=not violated, method=method, arithmetic=arithmetic, inequalities=count,
                    violations=tuple(violations), violated_entries=violated)


# -- the methods -------------------------------------------------------------------------
# Each returns (conditions examined, violated entries, the violations of the first `limit`
# violated entries (k, j, a, b) in order, one each).

Found = dict[tuple[int, int, int, int], Violation]
Outcome = tuple[int, int, list[Violation]]


def _first(found: Found, limit: int | None) -> tuple[int, list[Violation]]:
    return len(found), [found[key] for key in sorted(found)[:limit]]


def _theorem(plant: Plant, structure: InformationStructure, deltas, *,
             limit: int | None) -> Outcome:
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S, B = structure.stacked(), structure.blocks()
    count, found = 0, {}
    for k in range(1, N):
        for h in range(1, k + 1):
            S_kh = B[k, h]
            for g in range(h):
                l = h - g - 1  # noqa: E741 - the paper's h - g - 1; j runs over 0..l
                count += l + 1
                T = binary.product(S_kh, deltas[g])
                if not T.any():
                    continue
                left = binary.product(T, S[l * m:(l + 1) * m, :(l + 1) * p])
                for a, col in np.argwhere(binary.excess(left, S[k * m:(k + 1) * m, :(l + 1) * p])):
                    j, b = divmod(int(col), p)
                    key = (k, j, int(a), b)
                    if key in found:
                        continue
                    d = int(np.flatnonzero(T[a] & B[l, j][:, b])[0])
                    c = int(np.flatnonzero(S_kh[a] & deltas[g][:, d])[0])
                    found[key] = Violation(k=k, h=h, g=g, j=j, a=int(a), c=c, d=d, b=b)
    return count, *_first(found, limit)


def _product(plant: Plant, structure: InformationStructure, deltas, *,
             limit: int | None) -> Outcome:
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    if N < 2:
        return 0, 0, []
    S = structure.stacked()
    # Only the causal parts take part, packed: phi = bold Delta bold S, block rows
    # h = 1..N-1 over inner blocks l = 0..N-2; Phi = bold S phi, block rows k = 1..N-1
    # over inner blocks h = 1..N-1; then Phi <= S on those rows.
    Delta = _packed_delta(deltas, N=N, m=m, p=p)
    phi = binary.or_product(Delta, binary.Packed.of(S[:(N - 1) * m, :N * p]))
    Phi = binary.or_product(binary.Packed.of(S[m:N * m, p:N * p]), phi)
    excess = Phi.excess(binary.Packed.of(S[m:N * m, :N * p]))
    violations: list[Violation] = []
    for k in range(1, N):  # entries (k, j, a, b) in order, until `limit` are listed
        if limit is not None and len(violations) >= limit:
            break
        block = excess.row_range((k - 1) * m, k * m).unpack().reshape(m, N, p)
        for j, a, b in zip(*(x.tolist() for x in np.nonzero(block.transpose(1, 0, 2))),
                           strict=True):
            if limit is not None and len(violations) >= limit:
                break
            col = j * p + b
            i = np.flatnonzero(S[k * m + a, p:N * p] & phi.column(col))[0]
            h, c = divmod(p + int(i), p)
            moved = np.flatnonzero(Delta.row((h - 1) * p + c) & S[:(N - 1) * m, col])[0]
            l, d = divmod(int(moved), m)  # noqa: E741
            violations.append(Violation(k=k, h=h, g=h - l - 1, j=j, a=a, c=c, d=d, b=b))
    return N * (N - 1) // 2, excess.count(), violations


def _packed_delta(deltas, *, N: int, m: int, p: int) -> binary.Packed:
    r"""Block rows :math:`h = 1..N-1`, block columns :math:`l = 0..N-2` of bold
    :math:`\boldsymbol\Delta` (block :math:`\Delta_{h-l-1}` for :math:`l < h`), packed
    one block row at a time."""
    # strip block q is Delta_{N-2-q} for q <= N-2, zero after: block row h is the window
    # of blocks N-1-h .. 2N-3-h.
    strip = np.zeros((p, (2 * N - 2) * m), dtype=bool)
    for g in range(N - 1):
        strip[:, (N - 2 - g) * m:(N - 1 - g) * m] = deltas[g]
    words = np.concatenate([binary.pack(strip[:, (N - 1 - h) * m:(2 * N - 2 - h) * m])
                            for h in range(1, N)])
    return binary.Packed(words, (N - 1) * m)


def _elementwise(plant: Plant, structure: InformationStructure, deltas, *,
                 limit: int | None) -> Outcome:
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S = structure.stacked()
    Delta = np.zeros((p * (N + 1), m * (N + 1)), dtype=bool)  # bold Delta, blocks (h, l)
    for h in range(1, N + 1):
        for l in range(h):  # noqa: E741
            Delta[h * p:(h + 1) * p, l * m:(l + 1) * m] = deltas[h - l - 1]
    count, found = 0, {}
    for i, jj in np.argwhere(Delta):  # S(k,i) Delta(i,jj) S(jj,l) (1 - S(k,l)) = 0
        rows = np.flatnonzero(S[:, i])
        cols = np.flatnonzero(S[jj, :])
        count += rows.size * cols.size
        missing = ~S[np.ix_(rows, cols)]
        if not missing.any():
            continue
        h, c = divmod(int(i), p)
        l, d = divmod(int(jj), m)  # noqa: E741
        for r, s in np.argwhere(missing):
            (k, a), (j, b) = divmod(int(rows[r]), m), divmod(int(cols[s]), p)
            found.setdefault((k, j, a, b),
                             Violation(k=k, h=h, g=h - l - 1, j=j, a=a, c=c, d=d, b=b))
    return count, *_first(found, limit)


def _graph(plant: Plant, structure: InformationStructure, deltas, *,
           limit: int | None) -> Outcome:
    from .graph import path_closure, time_expanded_graph

    return path_closure(time_expanded_graph(structure, deltas), max_violations=limit)


def _corollary(plant: Plant, structure: InformationStructure, deltas, *,
               limit: int | None) -> Outcome:
    test = REDUCED_TESTS.get(structure.kind)
    if test is None:
        raise InvalidInputError(
            "method", expected="a structure of a class with a reduced test ("
            + ", ".join(REDUCED_TESTS) + ")",
            found=f"class {structure.kind!r}; use method 'theorem' or 'auto'")
    count, violations = test(structure, deltas, n=plant.n)
    if isinstance(violations, EntryViolations):  # one per violated entry, in order, on demand
        return count, len(violations), list(violations[:limit])
    found: Found = {}
    for v in violations:
        found.setdefault(v.entry, v)
    return count, *_first(found, limit)


@dataclass(frozen=True)
class _Method:
    run: Callable | None  # None: check() runs the method itself
    patterns: Callable[[int, int], int]  # (horizon N, states n) -> patterns Delta_g needed


METHODS: dict[str, _Method] = {
    "theorem": _Method(_theorem, lambda N, n: max(N - 1, 0)),
    "product": _Method(_product, lambda N, n: max(N - 1, 0)),
    "elementwise": _Method(_elementwise, lambda N, n: N),
    "graph": _Method(_graph, lambda N, n: max(N - 1, 0)),
    "corollary": _Method(_corollary, lambda N, n: max(min(n, N - 1), 0)),
    "sampling": _Method(None, lambda N, n: 0),
    "symbolic": _Method(None, lambda N, n: max(N - 1, 0)),
}
"""The methods of :func:`check`, by name (``sampling`` and ``symbolic`` are run by
:mod:`qigraph.sampling` and :mod:`qigraph.symbolic`)."""


# -- Theorem 1 spelled out -----------------------------------------------------------------

@dataclass(frozen=True)
class Inequality:
    r"""One inequality :math:`S_{k,h}\Delta_g S_{h-g-1,j} \le S_{k,j}` of Theorem 1."""

    k: int
    h: int
    g: int
    j: int
    holds: bool

    def __str__(self) -> str:
        return inequality_text(self.k, self.h, self.g, self.j)


def theorem_inequalities(plant: Plant, structure: InformationStructure, *,
                         arithmetic: str = "exact", rtol: float = NUMERIC_RTOL
                         ) -> list[Inequality]:
    """Every inequality of Theorem 1 in the paper's order (k, j, h, g), with its outcome.

    Examples
    --------
    >>> import qigraph as qg
    >>> st = qg.sensing([[1]], horizon=3)
    >>> [str(q) for q in theorem_inequalities(qg.Plant([[0]], [[1]]), st)]
    ['S_{1,1} Delta_0 S_{0,0} <= S_{1,0}', 'S_{2,1} Delta_0 S_{0,0} <= S_{2,0}', 'S_{2,2} Delta_0 S_{1,0} <= S_{2,0}', 'S_{2,2} Delta_1 S_{0,0} <= S_{2,0}', 'S_{2,2} Delta_0 S_{1,1} <= S_{2,1}']
    """
    N = structure.horizon
    deltas = plant.markov_patterns(max(N - 1, 0), arithmetic=arithmetic, rtol=rtol)
    B = structure.blocks()
    return [
        Inequality(k, h, g, j, binary.leq(binary.chain(B[k, h], deltas[g], B[h - g - 1, j]),
                                          B[k, j]))
        for k in range(1, N) for j in range(k) for h in range(j + 1, k + 1)
        for g in range(h - j)
    ]
