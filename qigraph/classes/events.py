r"""Arbitrary structures told as events: measuring, receiving and forgetting."""

from __future__ import annotations

import numpy as np

from .. import binary
from ..errors import InvalidInputError
from ..limits import check_count, check_stacked
from ..rational import show
from ..structure import InformationStructure
from ._common import horizon_of
from .registry import Field, register_class

__all__ = ["events"]

NAMES = ("measure", "receive", "forget", "reliable")
"""The kinds of events, and the keys of an ``events`` table (``reliable``: receptions
that are never lost, :mod:`qigraph.drops`)."""


def events(*, horizon: int, inputs: int, outputs: int, measure=(), receive=(), forget=(),
           reliable=()) -> InformationStructure:
    r"""An arbitrary structure told as events: measuring, receiving and forgetting.

    Each controller remembers what it knew one step earlier, unless it forgets it:
    at each time :math:`k`, first the ``forget`` events of time :math:`k` remove facts,
    then the ``measure`` and ``receive`` events of time :math:`k` add them.

    Parameters
    ----------
    horizon, inputs, outputs : int
        :math:`N`, :math:`m`, :math:`p`.
    measure : sequence of (k, a, b)
        Input :math:`a` measures :math:`y^b_k` at time :math:`k`.
    receive : sequence of (k, a, j, b)
        Input :math:`a` receives :math:`y^b_j` at time :math:`k \ge j`.
    forget : sequence of (k, a, j, b)
        From time :math:`k` on, input :math:`a` no longer knows :math:`y^b_j`.
    reliable : sequence of (k, a, j, b)
        Receptions like ``receive`` over a channel that never loses them: the same
        structure, but :mod:`qigraph.drops` never drops them (``qigraph closure --drops``
        writes its design as these).

    Examples
    --------
    The information structure of the paper's Example 1, as its text tells it
    (0-based: the paper's :math:`u^2` is input 1, :math:`y^1` is output 0):

    >>> st = events(horizon=3, inputs=2, outputs=3,
    ...     measure=[(0, 1, 0), (1, 0, 0), (1, 1, 0), (2, 0, 1)],
    ...     receive=[(1, 0, 0, 2), (1, 1, 0, 1), (1, 1, 0, 2),
    ...              (2, 0, 1, 2), (2, 0, 0, 0), (2, 0, 0, 1), (2, 1, 1, 1)],
    ...     forget=[(1, 1, 0, 0), (2, 1, 0, 1)])
    >>> st.block(1, 0).astype(int).tolist(), st.block(2, 0).astype(int).tolist()
    ([[0, 0, 1], [0, 1, 1]], [[1, 1, 1], [0, 0, 1]])
    """
    N = horizon_of(horizon)
    for name, value in (("inputs", inputs), ("outputs", outputs)):
        check_count(value, key=name, minimum=1)
    m, p = int(inputs), int(outputs)
    check_stacked(inputs=m, outputs=p, horizon=N)
    changes: dict[int, list[tuple[bool, int, int, int]]] = {}  # k -> (adds, a, j, b)
    lists = {}
    for name, items, width in (("measure", measure, 3), ("receive", receive, 4),
                               ("forget", forget, 4), ("reliable", reliable, 4)):
        if not isinstance(items, list | tuple | np.ndarray):
            raise InvalidInputError(name, expected="a sequence of events",
                                    found=type(items).__name__)
        lists[name] = []
        for i, item in enumerate(items):
            k, a, j, b = _event(item, key=f"{name}[{i}]", width=width, N=N, m=m, p=p)
            changes.setdefault(k, []).append((name != "forget", a, j, b))
            lists[name].append((k, a, b) if width == 3 else (k, a, j, b))
    return InformationStructure._lazy(lambda: _packed(changes, N=N, m=m, p=p), horizon=N,
                                      inputs=m, outputs=p, kind="events", parameters=lists)


def _packed(changes: dict, *, N: int, m: int, p: int) -> binary.Packed:
    """The packed stacked matrix: what each input knows, step by step (forgetting first,
    then measuring and receiving), one block row packed per time that changes it."""
    width = p * (N + 1)
    words = np.zeros((m * (N + 1), -(-width // 64)), dtype=np.uint64)
    known = np.zeros((m, width), dtype=bool)
    for k in range(N):
        events = changes.get(k)
        if events:
            for adds in (False, True):
                chosen = [(a, j * p + b) for add, a, j, b in events if add is adds]
                if chosen:
                    rows, cols = np.array(chosen).T
                    known[rows, cols] = adds
            words[k * m:(k + 1) * m] = binary.pack(known)
        elif k:
            words[k * m:(k + 1) * m] = words[(k - 1) * m:k * m]
    return binary.Packed(words, width)


def _event(item, *, key: str, width: int, N: int, m: int, p: int) -> tuple[int, int, int, int]:
    fields = "(k, a, b)" if width == 3 else "(k, a, j, b)"
    try:
        values = [int(x) for x in item]
        ok = len(values) == width and all(
            isinstance(x, int | np.integer) and not isinstance(x, bool) for x in item)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidInputError(key, expected=f"{width} integers {fields}", found=show(item))
    k, a, *rest = values
    j, b = (k, rest[0]) if width == 3 else rest
    if not (0 <= k < N and 0 <= a < m and 0 <= b < p and 0 <= j <= k):
        raise InvalidInputError(
            key, expected=f"{fields} with 0 <= j <= k < {N}, 0 <= a < {m}, 0 <= b < {p}",
            found=show(list(item)))
    return k, a, j, b


def _read(value, *, key, inputs, outputs, horizon):
    if not isinstance(value, list):
        raise InvalidInputError(key, expected="an array of events", found=type(value).__name__)
    return value


def _build(*, horizon: int, inputs: int, outputs: int, **parameters) -> InformationStructure:
    return events(horizon=horizon, inputs=inputs, outputs=outputs,
                  **{name: list(parameters.get(name, ())) for name in NAMES})


def _strategy(*, inputs: int, outputs: int, horizon: int, density=None):
    from hypothesis import strategies as st

    N, m, p = horizon, inputs, outputs
    k = st.integers(0, N - 1)
    a, b = st.integers(0, m - 1), st.integers(0, p - 1)
    later = k.flatmap(lambda k: st.tuples(st.just(k), a, st.integers(0, k), b))
    return st.fixed_dictionaries({"measure": st.lists(st.tuples(k, a, b), max_size=2 * m * p),
                                  "receive": st.lists(later, max_size=2 * m * p),
                                  "forget": st.lists(later, max_size=m * p)})


def _write(structure: InformationStructure) -> dict:
    """The events of a file; ``reliable`` only when there are some (files written before
    it existed stay as they were)."""
    par = structure.parameters
    return {name: [list(e) for e in par.get(name, ())] for name in NAMES
            if name != "reliable" or par.get(name)}


def register() -> None:
    """Register the class (:mod:`qigraph.classes` does, in the order of the docs)."""
    register_class(
        "events", _build,
        fields=tuple(Field(name, _read, lambda items: [list(e) for e in items], required=False,
                           default=(), doc=doc)
                     for name, doc in (("measure", "measure = [[k, a, b], ...]"),
                                       ("receive", "receive = [[k, a, j, b], ...]"),
                                       ("forget", "forget = [[k, a, j, b], ...]"),
                                     ("reliable", "reliable = [[k, a, j, b], ...] (never "
                                                  "lost)"))),
        strategy=_strategy, summary="what was measured or received and not forgotten",
        write_tree=_write,
        builtin=True)
