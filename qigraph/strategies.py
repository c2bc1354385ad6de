r"""Hypothesis strategies for plants, information structures and QI problems.

For use in your own test suite (``import qigraph.strategies``; the top-level package
does not import hypothesis).  Every strategy draws its sizes first, from ranges that
start at the smallest value, so hypothesis shrinks a failure towards few states, few
inputs and outputs, a short horizon and sparse zero-one matrices.

:func:`plants`
    exact rational plants with controllable sizes, entries and sparsity, optionally
    with a Markov parameter that vanishes only by cancellation;
:func:`structures`
    structures of each registered class (the six of DESIGN.md, ``blocks``, ``sensing``,
    ``sensing-communication``, ``delays``, ``time-varying-delays``, ``events``, and any
    class registered with a strategy), drawn by the class's own strategy;
:func:`qi_problems`
    :class:`qigraph.Problem` objects that are QI, made by closing a random structure
    under :math:`\mathbf S \leftarrow \mathbf S + \mathbf S\boldsymbol\Delta\mathbf S`
    within its class (:func:`class_closure`).

Examples
--------
>>> from hypothesis import given
>>> import qigraph as qg
>>> from qigraph import strategies
>>> @given(strategies.qi_problems(max_states=2, max_horizon=3))
... def test_qi(problem):
...     assert qg.check(problem.plant, problem.structure).qi
>>> test_qi()
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import strategies as st

from . import binary
from .classes import classes, events, get_class, sensing, sensing_communication
from .classes.registry import class_closures, make
from .errors import InvalidInputError
from .io import Problem
from .nearest import close_stacked
from .plant import Plant
from .structure import InformationStructure

__all__ = [
    "KINDS",
    "SMALL_RATIONALS",
    "small_rationals",
    "binary_matrices",
    "plants",
    "structures",
    "structure_kinds",
    "class_closure",
    "qi_problems",
]

KINDS = ("blocks", "sensing", "sensing-communication", "delays", "time-varying-delays",
         "events")
"""The built-in structure classes (DESIGN.md, structure types); :func:`structures` draws
every registered class with a strategy (:func:`structure_kinds`)."""


SMALL_RATIONALS = tuple(Fraction(x) for x in (1, -1, 2, -2, 3, -3, "1/2", "-1/2", "1/3",
                                               "-2/3", "3/2", "-5/4"))
"""The values :func:`small_rationals` draws, the first ones most readily."""


def small_rationals() -> st.SearchStrategy[Fraction]:
    """Nonzero exact rationals from :data:`SMALL_RATIONALS` (shrinks towards 1).

    One choice per entry keeps drawing and shrinking fast.

    Examples
    --------
    >>> from hypothesis import find
    >>> find(small_rationals(), lambda x: x < 0)
    Fraction(-1, 1)
    """
    return st.sampled_from(SMALL_RATIONALS)


def _density(density: float | None) -> st.SearchStrategy[int]:
    """The density in tenths: drawn (shrinking towards sparse) or fixed."""
    if density is None:
        return st.integers(1, 10)
    if not (isinstance(density, int | float) and 0 <= density <= 1):
        raise InvalidInputError("density", expected="a number in [0, 1]", found=repr(density))
    return st.just(round(10 * density))


@st.composite
def binary_matrices(draw, rows: int, cols: int, *, density: float | None = None) -> np.ndarray:
    """A ``rows x cols`` bool array; each entry is one with probability ``density``
    (drawn in tenths when None).  Shrinks towards the zero matrix.

    Examples
    --------
    >>> from hypothesis import find
    >>> find(binary_matrices(2, 2), lambda X: X.sum() == 2).astype(int).tolist()
    [[0, 0], [1, 1]]
    """
    tenths = draw(_density(density))
    cells = draw(st.lists(st.integers(0, 9), min_size=rows * cols, max_size=rows * cols))
    return np.array([x >= 10 - tenths for x in cells], dtype=bool).reshape(rows, cols)


@st.composite
def _sparse(draw, rows: int, cols: int, *, grid: tuple[int, int], entries, tenths: int
            ) -> list[list]:
    """The top-left ``rows x cols`` corner of a drawn ``grid``: every cell of the grid is
    drawn whatever the sizes, so that when hypothesis shrinks a size the entries that
    remain keep their values (shrinking sizes does not reinterpret the rest)."""
    cells = [[(draw(st.integers(0, 9)), draw(entries)) for _ in range(grid[1])]
             for _ in range(grid[0])]
    return [[x if u >= 10 - tenths else Fraction(0) for u, x in row[:cols]]
            for row in cells[:rows]]


def _size(value: int | None, upper: int, name: str) -> st.SearchStrategy[int]:
    if value is None:
        return st.integers(1, upper)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InvalidInputError(name, expected="an integer >= 1 or None", found=repr(value))
    return st.just(value)


@st.composite
def plants(draw, *, n: int | None = None, m: int | None = None, p: int | None = None,
           entries: st.SearchStrategy | None = None, density: float | None = None,
           cancellations: bool | None = False, max_states: int = 4,
           max_signals: int = 3) -> Plant:
    r"""Plants :math:`(A, B, C)` with exact rational entries.

    Parameters
    ----------
    n, m, p : int, optional
        States, inputs and outputs; drawn from ``1..max_states`` and ``1..max_signals``
        (small first) when None.
    entries : SearchStrategy, optional
        The nonzero entries (exact: ints, Fractions); :func:`small_rationals` by default.
    density : float in [0, 1], optional
        The probability that an entry is nonzero; drawn (in tenths) when None.
    cancellations : bool or None
        True: :math:`C A^g B\,(0, 0) = 0` for every :math:`g` by cancellation although
        :math:`\mathrm{Struct}(C)\,\mathrm{Struct}(B)\,(0, 0) = 1`, so the exact and
        structural patterns differ (needs :math:`n \ge 2`; ``n`` is then drawn from
        ``2..max_states``).  None: drawn.  False (default): no construction.
    max_states, max_signals : int
        Upper ends of the drawn sizes.

    Examples
    --------
    >>> from hypothesis import find
    >>> plant = find(plants(cancellations=True), lambda plant: True)
    >>> bool(plant.markov_pattern(0)[0, 0])
    False
    >>> bool(plant.markov_pattern(0, arithmetic="structural")[0, 0])
    True
    """
    entries = small_rationals() if entries is None else entries
    if cancellations is None:
        cancellations = draw(st.booleans())
    if cancellations and n is not None and n < 2:
        raise InvalidInputError("n", expected="n >= 2 for a cancellation", found=repr(n))
    fixed_n, fixed_m, fixed_p = n is not None, m is not None, p is not None
    n = draw(_size(n, max_states, "n") if not cancellations or n is not None
             else st.integers(2, max(2, max_states)))
    m = draw(_size(m, max_signals, "m"))
    p = draw(_size(p, max_signals, "p"))
    tenths = draw(_density(density))
    grid_n = n if fixed_n else max(max_states, n)
    grid_m, grid_p = (m if fixed_m else max_signals), (p if fixed_p else max_signals)
    A = draw(_sparse(n, n, grid=(grid_n, grid_n), entries=entries, tenths=tenths))
    B = draw(_sparse(n, m, grid=(grid_n, grid_m), entries=entries, tenths=tenths))
    C = draw(_sparse(p, n, grid=(grid_p, grid_n), entries=entries, tenths=tenths))
    if cancellations:
        # v = e_0 - e_1 is an eigenvector of A (eigenvalue lam), column 0 of B is beta v,
        # row 0 of C starts (gamma, gamma): C A^g B (0, 0) = gamma lam^g beta (1 - 1) = 0.
        lam = draw(st.one_of(st.just(Fraction(0)), entries))
        beta, gamma = draw(entries.filter(bool)), draw(entries.filter(bool))
        for i in range(n):
            A[i][0] = A[i][1] = A[i][0] if i >= 2 else Fraction(0)
        A[0][0] = A[1][1] = lam
        for i in range(n):
            B[i][0] = beta if i == 0 else -beta if i == 1 else Fraction(0)
        C[0][0] = C[0][1] = gamma
    return Plant(A, B, C)


def structure_kinds() -> tuple[str, ...]:
    """The registered structure classes :func:`structures` can draw: those with a
    strategy (:func:`qigraph.register_class`'s ``strategy=``), in registration order.

    Examples
    --------
    >>> structure_kinds()
    ('blocks', 'sensing', 'sensing-communication', 'delays', 'time-varying-delays', 'events')
    """
    return tuple(name for name, spec in classes().items() if spec.strategy is not None)


@st.composite
def structures(draw, *, m: int | None = None, p: int | None = None,
               horizon: int | None = None, kind: str | None = None,
               density: float | None = None, max_signals: int = 3,
               max_horizon: int = 5) -> InformationStructure:
    """Information structures of one registered class.

    The parameters come from the class's own strategy (each built-in class has one; a
    class registered with ``strategy=`` is drawn like them), the structure from its
    builder, exactly as a problem file's ``[structure]`` table would make it.

    Parameters
    ----------
    m, p : int, optional
        Inputs and outputs (drawn from ``1..max_signals`` when None).
    horizon : int, optional
        :math:`N`, drawn from ``1..max_horizon`` when None.
    kind : str, optional
        One of :func:`structure_kinds`; drawn when None.
    density : float in [0, 1], optional
        Density of the binary matrices (``S``, ``Z``, blocks); drawn when None.
    max_signals, max_horizon : int
        Upper ends of the drawn sizes.

    Examples
    --------
    >>> from hypothesis import find
    >>> st_ = find(structures(kind="delays", m=1, p=2, horizon=3), lambda s: True)
    >>> st_.kind, st_.parameters["delays"].tolist()
    ('delays', [[inf, inf]])
    """
    m = draw(_size(m, max_signals, "m"))
    p = draw(_size(p, max_signals, "p"))
    N = draw(_size(horizon, max_horizon, "horizon"))
    kinds = structure_kinds()
    if kind is None:
        kind = draw(st.sampled_from(kinds))
    elif kind not in kinds:
        raise InvalidInputError("kind", expected="one of " + ", ".join(kinds), found=repr(kind))
    spec = get_class(kind)
    parameters = draw(spec.strategy(inputs=m, outputs=p, horizon=N, density=density))
    return make(spec, parameters, horizon=N, inputs=m, outputs=p)


def class_closure(plant: Plant, structure: InformationStructure) -> InformationStructure:
    r"""A QI structure of the same class that contains ``structure``; the least one,
    except for ``sensing-communication``.

    A class whose QI closure stays in the class registers it (``closure=`` of
    :func:`qigraph.register_class`: ``delays`` and ``time-varying-delays``), and that is
    used.  ``sensing`` and ``sensing-communication`` keep :math:`S` (and :math:`Z`) of
    their form, which the QI closure does not in general, so they have no registered
    closure; here ``sensing``: :math:`S \leftarrow S + \sum_{g \le N-2} S\Delta_g S`,
    the least QI sensing structure above :math:`S` (QI iff :math:`S\Delta_g S \le S` for
    those :math:`g`).  ``sensing-communication`` (same :math:`Z`):
    :math:`S \leftarrow S + \sum_{g + r \le N-2} S\Delta_g Z^r S`, after which
    :math:`S\Delta_g Z^r S \le S \le Z^{g+r+1}S`, so Corollary 2 holds.  That is
    sufficient, not necessary: a structure that is already QI can grow (Corollary 2 only
    asks :math:`S\Delta_g Z^r S \le Z^{g+r+1}S`), so the result need not be the least
    QI structure of the class.  ``events`` structures are closed as blocks and told as
    events again; any other class (``blocks`` and a user's class without a closure)
    becomes the fixpoint of :math:`\mathbf S \leftarrow \mathbf S +
    \mathbf S\boldsymbol\Delta\mathbf S` (:func:`qigraph.nearest.close_stacked`) as a
    ``blocks`` structure, as is every structure on a time-varying plant.  The Markov
    patterns are exact.

    Examples
    --------
    >>> import qigraph as qg
    >>> plant = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])       # x0 -> x1
    >>> closed = class_closure(plant, qg.sensing([[1, 0], [0, 1]], horizon=3))
    >>> closed.parameters["S"].astype(int).tolist(), qg.check(plant, closed).qi
    ([[1, 0], [1, 1]], True)
    """
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    kind = structure.kind
    deltas = plant.markov_patterns(max(N - 1, 0))
    varying = plant.time_varying  # the in-class closures read Delta_g: blocks instead
    closure = None if varying else class_closures().get(kind)
    if closure is not None:
        return closure(structure, deltas)
    if kind in ("sensing", "sensing-communication") and not varying:
        return _sensing_closure(structure, deltas)
    S = close_stacked(structure.stacked(), deltas, horizon=N, inputs=m, outputs=p)
    out = InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=p)
    return _as_events(out) if kind == "events" else out


def _sensing_closure(structure: InformationStructure, deltas) -> InformationStructure:
    N, m = structure.horizon, structure.inputs
    S = structure.parameters["S"]
    Z = structure.parameters.get("Z")
    powers = [binary.identity(m)]
    for _ in range(N if Z is not None else 0):
        powers.append(binary.product(powers[-1], Z))
    while True:
        if Z is None:
            terms = [binary.chain(S, deltas[g], S) for g in range(N - 1)]
        else:
            terms = [binary.chain(S, deltas[g], powers[r], S)
                     for g in range(N - 1) for r in range(N - 1 - g)]
        nxt = binary.add([S, *terms])
        if np.array_equal(nxt, S):
            break
        S = nxt
    return sensing(S, horizon=N) if Z is None else sensing_communication(S, Z, horizon=N)


def _as_events(structure: InformationStructure) -> InformationStructure:
    """``structure`` told as events: at each time, forget what is no longer known,
    measure (j = k) or receive (j < k) what is newly known."""
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    blocks = structure.blocks()
    measure, receive, forget = [], [], []
    known = np.zeros((m, N, p), dtype=bool)
    for k in range(N):
        now = blocks[k, :N].transpose(1, 0, 2)
        forget += [(k, int(a), int(j), int(b)) for a, j, b in np.argwhere(known & ~now)]
        for a, j, b in np.argwhere(now & ~known):
            if j == k:
                measure.append((k, int(a), int(b)))
            else:
                receive.append((k, int(a), int(j), int(b)))
        known = now
    return events(horizon=N, inputs=m, outputs=p, measure=measure, receive=receive,
                  forget=forget)


@st.composite
def qi_problems(draw, *, kind: str | None = None, plant_strategy=None,
                max_states: int = 4, max_signals: int = 3, max_horizon: int = 5) -> Problem:
    """QI problems: a plant (:func:`plants`, or ``plant_strategy``) and the
    :func:`class_closure` of a random structure of ``kind`` (drawn from :data:`KINDS` when
    None), as a :class:`qigraph.Problem` (``to_dict()`` is the problem file's tree).

    Examples
    --------
    >>> from hypothesis import find
    >>> import qigraph as qg
    >>> problem = find(qi_problems(kind="sensing", max_states=1, max_signals=1),
    ...                lambda pr: pr.structure.horizon == 3)
    >>> problem.to_dict()["structure"]
    {'type': 'sensing', 'horizon': 3, 'S': [[0]]}
    """
    strategy = plant_strategy if plant_strategy is not None else plants(
        max_states=max_states, max_signals=max_signals)
    plant = draw(strategy)
    structure = draw(structures(m=plant.m, p=plant.p, kind=kind, max_horizon=max_horizon))
    return Problem(plant, class_closure(plant, structure))
