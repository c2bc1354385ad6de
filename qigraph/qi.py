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

Each violated entry :math:`(k, j, a, b)` is listed once, with one witness
:math:`(h, g, c, d)`: ``product`` and ``elementwise`` take the first :math:`(h, c)` in
stacked order, then the first :math:`(h-g-1, d)`; ``theorem`` the first :math:`(h, g)` in
its loop order, then the first :math:`d`, then the first :math:`c`.  These three find the
witnesses of all the violated entries at once, with array operations, and look for none
when nothing exceeds :math:`\mathbf S`.  :func:`decide` is the verdict alone, for callers
that need no evidence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import binary
from .classes import REDUCED_TESTS, EntryViolations
from .errors import InvalidInputError
from .markov import as_patterns
from .methods import METHODS, Method, Outcome, get_method, register_method
from .plant import ARITHMETICS, NUMERIC_RTOL, Plant, as_plant, check_rtol, require_compatible
from .progress import bar
from .rational import show
from .report import QIReport, Violation, inequality_text, theorem_count
from .structure import InformationStructure

__all__ = ["check", "decide", "check_patterns", "deciding_methods", "pattern_methods",
           "Inequality", "theorem_inequalities"]

MAX_VIOLATIONS = 1000
"""Default cap on the violations a report lists (all are counted)."""


def check(plant: Plant, structure: InformationStructure, *, method: str = "auto",
          arithmetic: str = "exact", rtol: float = NUMERIC_RTOL,
          max_violations: int | None = MAX_VIOLATIONS, rng=None,
          samples: int | None = None, drops: int | str | None = None,
          faults: int = 0, progress: bool = False) -> QIReport:
    r"""Decide whether Sparse(S) is QI with respect to :math:`\mathbf{CB}`.

    Parameters
    ----------
    plant : Plant
        Or a :class:`qigraph.SymbolicPlant` with ``method="symbolic"``.
    structure : InformationStructure
        With ``structure.inputs == plant.m`` and ``structure.outputs == plant.p``.
    method : str
        A registered method (:data:`qigraph.methods.METHODS`) or ``"auto"``.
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
    drops : int, "max" or None
        Also decide robust QI when at most this many receive events are lost
        (:func:`qigraph.drops.robust_qi`), in ``report.robust``.
    faults : int
        With ``drops``: at most this many memory faults (unplanned forgets) too.
    progress : bool
        A progress bar on standard error for the methods whose loops can run long
        (``elementwise``, ``graph``: :attr:`qigraph.methods.Method.progress`).

    Returns
    -------
    QIReport
        ``inequalities`` is the number of Theorem 1's block inequalities whichever
        method answered; ``examined`` is the method's own work, in its unit
        (:attr:`qigraph.methods.Method.unit`).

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
    if not isinstance(arithmetic, str) or arithmetic not in ARITHMETICS:
        raise InvalidInputError("arithmetic", expected="one of " + ", ".join(ARITHMETICS),
                                found=show(arithmetic))
    spec = None if method == "auto" else get_method(method)
    rtol = check_rtol(rtol)
    options = {key: value for key, value in (("rng", rng), ("samples", samples))
               if value is not None}
    for key in options:
        if spec is None or key not in spec.options:
            users = [m.name for m in METHODS.values() if key in m.options]
            raise InvalidInputError(key, expected="only with method " + ", ".join(
                repr(name) for name in users), found=f"method {method!r}")
    if spec is not None and arithmetic not in spec.arithmetics:
        raise InvalidInputError("arithmetic", expected=" or ".join(
            repr(a) for a in spec.arithmetics) + f" with method {method!r}",
            found=repr(arithmetic))
    if drops is not None or faults:
        return _with_drops(plant, structure, drops="max" if drops is None else drops,
                           faults=faults, method=method, arithmetic=arithmetic, rtol=rtol,
                           max_violations=max_violations, rng=rng, samples=samples,
                           progress=progress)
    _check_limit(max_violations)
    if spec is None or not spec.symbolic_plants:
        plant = as_plant(plant)
        require_compatible(plant, structure)
    if spec is None:
        spec = _auto(plant, structure)
    deltas = None if spec.patterns is None else plant.markov_patterns(
        spec.patterns(structure.horizon, plant.n), arithmetic=arithmetic, rtol=rtol)
    if progress and spec.progress:
        options["progress"] = True
    out = spec.run(plant, structure, deltas, limit=max_violations, **options)
    if out.violated and not out.violations:  # a method's fault, never a verdict
        raise RuntimeError(f"method {spec.name!r} found {out.violated} violated entries but "
                           "listed none (a report that is not QI lists at least one)")
    return QIReport(
        qi=not out.violated, method=spec.name, arithmetic=arithmetic,
        inequalities=theorem_count(structure.horizon), examined=out.examined,
        violations=tuple(out.violations), violated_entries=out.violated,
        tolerance=float(rtol) if arithmetic == "numeric" else None, **out.details)


def _auto(plant: Plant, structure: InformationStructure) -> Method:
    r"""``auto``: the class's reduced test when it has one (and the plant is time-invariant:
    the reduced tests read :math:`\Delta_g`), else the product test."""
    reduced = structure.kind in REDUCED_TESTS and not plant.time_varying
    return METHODS["corollary" if reduced else "product"]


def deciding_methods() -> tuple[str, ...]:
    """The methods :func:`decide` runs: the exact ones that need only the Markov
    patterns of a rational plant.

    Examples
    --------
    >>> deciding_methods()
    ('theorem', 'product', 'elementwise', 'graph', 'corollary')
    """
    return tuple(name for name, m in METHODS.items() if m.decides)


def decide(plant: Plant, structure: InformationStructure, *, method: str = "auto",
           arithmetic: str = "exact", rtol: float = NUMERIC_RTOL) -> bool:
    r"""Whether Sparse(S) is QI with respect to :math:`\mathbf{CB}`: the verdict alone.

    For callers that decide many structures and need no evidence, such as sweeps over a
    parameter: nothing is listed and no :class:`qigraph.Violation` is built, so a
    structure that is not QI costs about what a QI one does.  The verdict is
    :func:`check`'s, ``decide(plant, S, method=m) == check(plant, S, method=m).qi``; use
    :func:`check` for the violations, the counts and the report of DESIGN.md (a report
    that is not QI always lists at least one violation, which is why this is a separate
    function rather than a ``max_violations=0`` of :func:`check`).

    Parameters
    ----------
    plant : Plant
    structure : InformationStructure
    method : str
        One of :func:`deciding_methods` or ``"auto"`` (as in :func:`check`).
    arithmetic : {"exact", "structural", "numeric"}
    rtol : float
        Relative tolerance of the ``numeric`` arithmetic.

    Returns
    -------
    bool

    Examples
    --------
    >>> import qigraph as qg
    >>> problem = qg.load("examples/not-qi-forgetting.toml")
    >>> decide(problem.plant, problem.structure)
    False
    >>> decide(qg.Plant([[0]], [[1]]), qg.sensing([[1]], horizon=3), method="theorem")
    True
    """
    if method != "auto" and method not in deciding_methods():
        raise InvalidInputError("method", expected="one of " + ", ".join(
            ["auto", *deciding_methods()]), found=show(method))
    if arithmetic not in ARITHMETICS:
        raise InvalidInputError("arithmetic", expected="one of " + ", ".join(ARITHMETICS),
                                found=show(arithmetic))
    require_compatible(plant, structure)
    spec = _auto(plant, structure) if method == "auto" else METHODS[method]
    deltas = plant.markov_patterns(spec.patterns(structure.horizon, plant.n),
                                   arithmetic=arithmetic, rtol=rtol)
    return not spec.run(plant, structure, deltas, limit=0).violated


def _with_drops(plant, structure, *, drops, faults, arithmetic, rtol, **options) -> QIReport:
    """The nominal report with :func:`qigraph.drops.robust_qi` attached."""
    from dataclasses import replace

    from .drops import robust_qi

    robust = robust_qi(plant, structure, drops=drops, faults=faults, arithmetic=arithmetic,
                       rtol=rtol)
    report = check(plant, structure, arithmetic=arithmetic, rtol=rtol, **options)
    return replace(report, robust=robust)


def _check_limit(max_violations) -> None:
    if max_violations is not None and (isinstance(max_violations, bool) or not isinstance(
            max_violations, int) or max_violations < 1):
        raise InvalidInputError("max_violations", expected="an integer >= 1 or None",
                                found=repr(max_violations))


def pattern_methods() -> tuple[str, ...]:
    """The methods :func:`check_patterns` runs: those that need the patterns and nothing
    else of the plant.

    Examples
    --------
    >>> pattern_methods()
    ('theorem', 'product', 'elementwise', 'graph')
    """
    return tuple(name for name, m in METHODS.items() if m.decides and not m.needs_plant)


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
        One of :func:`pattern_methods`.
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
    if method not in pattern_methods():
        raise InvalidInputError("method", expected="one of " + ", ".join(pattern_methods()),
                                found=show(method))
    if not isinstance(structure, InformationStructure):
        raise InvalidInputError("structure", expected="a qigraph.InformationStructure",
                                found=type(structure).__name__)
    _check_limit(max_violations)
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    spec = METHODS[method]
    needed = spec.patterns(N, 0)
    deltas = list(deltas)
    if len(deltas) < needed:
        raise InvalidInputError("deltas", expected=f"at least {needed} patterns for horizon {N}",
                                found=f"{len(deltas)}")
    deltas = [binary.as_binary(D, key=f"deltas[{g}]", shape=(p, m))
              for g, D in enumerate(deltas[:needed])]
    out = spec.run(None, structure, deltas, limit=max_violations)
    return QIReport(qi=not out.violated, method=method, arithmetic=arithmetic,
                    inequalities=theorem_count(N), examined=out.examined,
                    violations=tuple(out.violations), violated_entries=out.violated)


# -- the methods -------------------------------------------------------------------------
# Each returns an Outcome: the conditions examined, the violated entries, the violations
# of the first `limit` violated entries (k, j, a, b) in order, one each; `limit=0`
# (decide) lists none, and the vectorised methods then look for no witness at all.

Found = dict[tuple[int, int, int, int], Violation]


def _first(examined: int, found: Found, limit: int | None) -> Outcome:
    listed = () if limit == 0 else tuple(found[key] for key in sorted(found)[:limit])
    return Outcome(examined, len(found), listed)


def _theorem(plant: Plant, structure: InformationStructure, deltas, *,
             limit: int | None) -> Outcome:
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S, B = structure.stacked(), structure.blocks()
    deltas = as_patterns(deltas)
    count, violated, parts = 0, 0, []
    for k in range(1, N):
        # done[a, j p + b]: entry (k, j, a, b) has its witness, from the first (h, g) in
        # loop order whose block product exceeds S_{k,j} there.
        done = np.zeros((m, k * p), dtype=bool)
        for h in range(1, k + 1):
            S_kh = B[k, h]
            for g in range(h):
                l = h - g - 1  # noqa: E741 - the paper's h - g - 1; j runs over 0..l
                count += l + 1
                D = deltas.block(h, l)
                T = binary.product(S_kh, D)
                if not T.any():
                    continue
                S_l = S[l * m:(l + 1) * m, :(l + 1) * p]
                new = binary.excess(binary.product(T, S_l), S[k * m:(k + 1) * m, :(l + 1) * p])
                new &= ~done[:, :(l + 1) * p]
                if not new.any():
                    continue
                done[:, :(l + 1) * p] |= new
                if limit == 0:
                    continue
                # the witnesses of all the new entries at once: the first d with
                # T[a, d] S_{l,j}[d, b], then the first c with S_{k,h}[a, c] Delta_g[c, d].
                a, col = np.nonzero(new)
                d = np.argmax(T[a] & S_l[:, col].T, axis=1)
                c = np.argmax(S_kh[a] & D[:, d].T, axis=1)
                j, b = np.divmod(col, p)
                parts.append(_table(np.full_like(a, k), np.full_like(a, h), np.full_like(a, g),
                                    j, a, c, d, b))
        violated += int(np.count_nonzero(done))
    return Outcome(count, violated, _violations(_in_order(parts, limit)))


def _product(plant: Plant, structure: InformationStructure, deltas, *,
             limit: int | None) -> Outcome:
    N = structure.horizon
    violated, table = _product_table(structure, deltas, limit=limit)
    return Outcome(N * (N - 1) // 2, violated, _violations(table))


def _product_table(structure: InformationStructure, deltas, *, limit: int | None
                   ) -> tuple[int, np.ndarray]:
    r"""The ``product`` method: how many entries are violated, and the violations of the
    first ``limit`` of them in order (all for None, none for 0) as an integer array, one
    row ``k, h, g, j, a, c, d, b`` per entry.

    The witness of entry :math:`(k, j, a, b)` is the first :math:`(h, c)` in stacked order
    with :math:`\mathbf S(ka, hc)\,\varphi(hc, jb) = 1`, then the first :math:`(l, d)` with
    :math:`\boldsymbol\Delta(hc, ld)\,\mathbf S(ld, jb) = 1`: for all entries at once, the
    lowest common bit of two packed rows."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    if N < 2:
        return 0, _NO_ENTRIES
    S = structure.packed()
    # Only the causal parts take part, packed: phi = bold Delta bold S, block rows
    # h = 1..N-1 over inner blocks l = 0..N-2, with a zero block row h = 0 in front;
    # Phi = bold S phi, block rows k = 1..N-1 over inner blocks h = 0..N-1; then
    # Phi <= S on those rows.  phi also has a zero block row behind, so that every
    # operand is a row range of the packed S with all its columns (a view, no copy):
    # block column N of S is zero.
    Delta = _packed_delta(deltas, N=N, m=m, p=p)
    inner = S.row_range(0, (N - 1) * m)
    words = np.zeros(((N + 1) * p, S.words.shape[1]), np.uint64)
    binary.or_product(Delta, inner, out=words[p:N * p])
    phi = binary.Packed(words, S.columns)
    left = S.row_range(m, N * m)
    excess = binary.or_product(left, phi).excess(left)
    per_k = np.bitwise_count(excess.words).reshape(N - 1, -1).sum(axis=1)
    violated = int(per_k.sum())
    if not violated or limit == 0:
        return violated, _NO_ENTRIES
    total = violated if limit is None else min(limit, violated)
    # The distinct columns j p + b of the entries listed, each column of phi and of S
    # packed once as a row; then the entries block row by block row, in pieces of about
    # _PIECE entries, each written into its rows of the table.
    blocks = int(np.searchsorted(np.cumsum(per_k), total)) + 1
    used = binary.unpack(np.bitwise_or.reduce(excess.words[:blocks * m], axis=0)[None],
                         N * p)[0]
    cols = np.flatnonzero(used)
    at = np.cumsum(used) - 1  # column -> its row in phi_cols and S_cols
    phi_cols, S_cols = _columns(phi, cols), _columns(inner, cols)
    out = np.empty((total, 8), dtype=np.int32)
    filled, q = 0, 0
    while filled < total:
        stop = q + 1 + int(np.searchsorted(np.cumsum(per_k[q + 1:blocks]), _PIECE))
        k, j, a, b = _ones(excess, N=N, m=m, p=p, start=q, stop=min(stop, blocks))
        k, j, a, b = (x[:total - filled] for x in (k, j, a, b))
        # S(ka, hc) phi(hc, jb) = 1 needs j < h <= k; Delta(hc, ld) S(ld, jb) = 1, j <= l < h.
        col = at[j * p + b]
        i = _first_common(left.words, (k - 1) * m + a, phi_cols, col, j * p // 64)
        h, c = np.divmod(i, p)
        moved = _first_common(Delta.words, (h - 1) * p + c, S_cols, col, j * m // 64)
        l, d = np.divmod(moved, m)  # noqa: E741
        for t, column in enumerate((k, h, h - l - 1, j, a, c, d, b)):
            out[filled:filled + k.size, t] = column
        filled, q = filled + k.size, stop
    return violated, out


def _table(*columns: np.ndarray) -> np.ndarray:
    """One row ``k, h, g, j, a, c, d, b`` per entry, int32."""
    out = np.empty((columns[0].size, 8), dtype=np.int32)
    for t, column in enumerate(columns):
        out[:, t] = column
    return out


_NO_ENTRIES = np.zeros((0, 8), dtype=np.int32)

_CHUNK_BYTES = 1 << 24
"""The work arrays of the vectorised listings are cut into pieces of about this size."""

_PIECE = 1 << 17
"""The ``product`` listing finds the witnesses of about this many entries at a time."""


def _ones(excess: binary.Packed, *, N: int, m: int, p: int, start: int, stop: int
          ) -> tuple[np.ndarray, ...]:
    """The ones of block rows ``start + 1 .. stop`` of ``excess`` (block rows k = 1..N-1,
    block columns j = 0..N-1) in the order (k, j, a, b), as four index arrays."""
    bits = binary.unpack(excess.words[start * m:stop * m], N * p).reshape(stop - start, m, N, p)
    at = np.flatnonzero(np.ascontiguousarray(bits.transpose(0, 2, 1, 3)))
    dk, j, a, b = np.unravel_index(at, (stop - start, N, m, p))
    return dk + (start + 1), j, a, b


def _columns(P: binary.Packed, cols: np.ndarray) -> np.ndarray:
    """Columns ``cols`` (sorted, distinct) of a packed matrix, each packed as a row,
    unpacking a few words of every row at a time."""
    if P.rows * cols.size <= _CHUNK_BYTES // 8:  # few: one bit of every row per column
        bits = P.words[:, cols // 64] >> (cols % 64).astype(np.uint64)
        return binary.pack((bits & np.uint64(1)).astype(bool).T)
    out = np.zeros((cols.size, -(-P.rows // 64)), dtype=np.uint64)
    words = cols // 64
    width = P.words.shape[1]
    step = max(1, _CHUNK_BYTES // (64 * max(P.rows, 1)))
    for start in range(0, width, step):
        stop = min(width, start + step)
        lo, hi = np.searchsorted(words, [start, stop])
        if lo < hi:
            bits = binary.unpack(P.words[:, start:stop], 64 * (stop - start))
            out[lo:hi] = binary.pack(bits[:, cols[lo:hi] - 64 * start].T)
    return out


def _first_common(X: np.ndarray, rows: np.ndarray, Y: np.ndarray, at: np.ndarray,
                  start: np.ndarray) -> np.ndarray:
    """For each t, the lowest bit set both in packed row ``X[rows[t]]`` and in
    ``Y[at[t]]``, where there is one at or after word ``start[t]``: the words are walked
    one at a time, for all the entries still without a common bit at once."""
    out = np.empty(rows.size, dtype=np.int64)
    pending = np.arange(rows.size)
    word = start.astype(np.int64)
    x = rows.astype(np.int64) * X.shape[1] + word  # flat indices of the current words
    y = at.astype(np.int64) * Y.shape[1] + word
    X, Y = X.ravel(), Y.ravel()
    while pending.size:
        both = X[x] & Y[y]
        hit = both != 0
        found = both[hit]
        low = found & (~found + np.uint64(1))  # the lowest set bit alone
        out[pending[hit]] = 64 * word[hit] + np.bitwise_count(low - np.uint64(1))
        miss = ~hit
        pending, x, y, word = pending[miss], x[miss] + 1, y[miss] + 1, word[miss] + 1
    return out


def _in_order(parts: list[np.ndarray], limit: int | None) -> np.ndarray:
    """The rows ``k, h, g, j, a, c, d, b`` of ``parts`` (one per entry) sorted by entry
    (k, j, a, b), the first ``limit`` of them."""
    if not parts or limit == 0:
        return _NO_ENTRIES
    table = np.concatenate(parts)
    return table[np.lexsort(table[:, [7, 4, 3, 0]].T)][:limit]


def _violations(table: np.ndarray) -> tuple[Violation, ...]:
    return tuple(Violation(*row) for row in table.tolist())


def _packed_delta(deltas, *, N: int, m: int, p: int) -> binary.Packed:
    r"""Block rows :math:`h = 1..N-1`, block columns :math:`l = 0..N-2` of bold
    :math:`\boldsymbol\Delta` (block :math:`\Delta_{h-l-1}` for :math:`l < h`), packed
    one block row at a time."""
    deltas = as_patterns(deltas)
    if deltas.time_varying:  # no Toeplitz structure: the blocks Delta_{h,l} as they are
        Delta = deltas.stacked(N, outputs=p, inputs=m)[p:, :(N - 1) * m]
        return binary.Packed(binary.pack(Delta), (N - 1) * m)
    # strip block q is Delta_{N-2-q} for q <= N-2, zero after: block row h is the window
    # of blocks N-1-h .. 2N-3-h.
    strip = np.zeros((p, (2 * N - 2) * m), dtype=bool)
    for g in range(N - 1):
        strip[:, (N - 2 - g) * m:(N - 1 - g) * m] = deltas[g]
    words = np.concatenate([binary.pack(strip[:, (N - 1 - h) * m:(2 * N - 2 - h) * m])
                            for h in range(1, N)])
    return binary.Packed(words, (N - 1) * m)


def _elementwise(plant: Plant, structure: InformationStructure, deltas, *,
                 limit: int | None, progress: bool = False) -> Outcome:
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S = structure.stacked()
    ST = np.ascontiguousarray(S.T)
    Delta = as_patterns(deltas).stacked(N + 1, outputs=p, inputs=m)  # bold Delta
    count, parts = 0, []
    done = np.zeros(S.shape, dtype=bool)  # entries with a witness: the first (i, jj)
    nonzeros = np.argwhere(Delta)
    with bar(total=len(nonzeros), desc="elementwise", enabled=progress,
             unit="nonzero") as tick:
        for i, jj in nonzeros:  # S(k,i) Delta(i,jj) S(jj,l) (1 - S(k,l)) = 0
            tick(1)
            rows = np.flatnonzero(ST[i])
            cols = np.flatnonzero(S[jj])
            count += rows.size * cols.size
            grid = np.ix_(rows, cols)
            new = ~(S[grid] | done[grid])
            if not new.any():
                continue
            r, s = np.nonzero(new)
            r, s = rows[r], cols[s]
            done[r, s] = True
            parts.append(np.stack([r, s, np.full_like(r, i), np.full_like(r, jj)], axis=1))
    violated = int(np.count_nonzero(done))
    if not parts or limit == 0:
        return Outcome(count, violated)
    r, s, i, jj = np.concatenate(parts).T
    (k, a), (j, b), (h, c), (l, d) = (  # noqa: E741
        np.divmod(r, m), np.divmod(s, p), np.divmod(i, p), np.divmod(jj, m))
    return Outcome(count, violated, _violations(_in_order(
        [_table(k, h, h - l - 1, j, a, c, d, b)], limit)))


def _graph(plant: Plant, structure: InformationStructure, deltas, *,
           limit: int | None, progress: bool = False) -> Outcome:
    from .graph import from_patterns, path_closure

    return Outcome(*path_closure(from_patterns(structure, deltas), max_violations=limit,
                                 progress=progress))


def _corollary(plant: Plant, structure: InformationStructure, deltas, *,
               limit: int | None) -> Outcome:
    test = REDUCED_TESTS.get(structure.kind)
    if as_patterns(deltas).time_varying:
        raise InvalidInputError(
            "method", expected="a time-invariant plant (the reduced tests of qigraph.classes "
            "are stated with Delta_g = Struct(C A^g B), which a time-varying plant does not "
            "have)", found="a time-varying plant; use method 'theorem', 'product' or 'auto'")
    if test is None:
        raise InvalidInputError(
            "method", expected="a structure of a class with a reduced test ("
            + ", ".join(REDUCED_TESTS) + ")",
            found=f"class {structure.kind!r}; use method 'theorem' or 'auto'")
    count, violations = test(structure, deltas, n=plant.n)
    if isinstance(violations, EntryViolations):  # one per violated entry, in order, on demand
        return Outcome(count, len(violations), tuple(violations[:limit]))
    found: Found = {}
    for v in violations:
        found.setdefault(v.entry, v)
    return _first(count, found, limit)


def _before_last(N: int, n: int) -> int:
    return max(N - 1, 0)  # Delta_0 .. Delta_{N-2}


for _method in (
    Method("theorem", _theorem, ("block inequality of Theorem 1",
                                 "block inequalities of Theorem 1"),
           "Theorem 1: S_{k,h} Delta_g S_{h-g-1,j} <= S_{k,j}, one block product per "
           "(k, h, g)", patterns=_before_last),
    Method("product", _product, ("block inequality Phi_{k,j} <= S_{k,j}",
                                 "block inequalities Phi_{k,j} <= S_{k,j}"),
           "the stacked test bold S bold Delta bold S <= bold S, bit-packed",
           patterns=_before_last),
    Method("elementwise", _elementwise, ("scalar condition", "scalar conditions"),
           "Rotkowitz and Lall's entrywise test, one nonzero of bold Delta at a time",
           patterns=lambda N, n: N, progress=True),
    Method("graph", _graph, ("information-plant-information path",
                             "information-plant-information paths"),
           "path closure on the time-expanded graph", patterns=_before_last, progress=True),
    Method("corollary", _corollary, ("inequality of the class's reduced test",
                                     "inequalities of the class's reduced test"),
           "the reduced test of the structure's class", needs_plant=True,
           patterns=lambda N, n: max(min(n, N - 1), 0)),
):
    register_method(_method)


# -- Theorem 1 spelled out -----------------------------------------------------------------

@dataclass(frozen=True)
class Inequality:
    r"""One inequality :math:`S_{k,h}\Delta_g S_{h-g-1,j} \le S_{k,j}` of Theorem 1."""

    k: int
    h: int
    g: int
    j: int
    holds: bool
    time_varying: bool = False  # written with Delta_{h,l}, l = h - g - 1

    def __str__(self) -> str:
        return inequality_text(self.k, self.h, self.g, self.j, time_varying=self.time_varying)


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
    plant = as_plant(plant)
    require_compatible(plant, structure)
    N = structure.horizon
    deltas = plant.markov_patterns(max(N - 1, 0), arithmetic=arithmetic, rtol=rtol)
    B, tv = structure.blocks(), deltas.time_varying
    return [
        Inequality(k, h, g, j, binary.leq(binary.chain(B[k, h], deltas.block(h, h - g - 1),
                                                       B[h - g - 1, j]), B[k, j]),
                   time_varying=tv)
        for k in range(1, N) for j in range(k) for h in range(j + 1, k + 1)
        for g in range(h - j)
    ]
