"""What the built-in structure classes share: the packed builder of structures given by
"latest known time" thresholds, the file fields of binary and delay matrices, and the
violations a reduced test lists on demand."""

from __future__ import annotations

import math
import numbers
import operator
from collections.abc import Callable, Sequence
from fractions import Fraction

import numpy as np

from .. import binary
from ..errors import InvalidInputError
from ..limits import check_horizon, check_stacked
from ..rational import show
from ..report import Violation
from .registry import Field

INF = math.inf

_CHUNK_BITS = 1 << 25
"""The packed builders make at most about this many booleans at a time."""


def horizon_of(horizon) -> int:
    """The horizon, checked against :data:`qigraph.limits.MAX_HORIZON`."""
    return check_horizon(horizon)


def threshold_packed(last: Callable[[np.ndarray], np.ndarray], *, horizon: int, inputs: int,
                     outputs: int) -> binary.Packed:
    r"""The packed stacked :math:`\mathbf S` with :math:`S_{k,l}(a,b) = 1` iff
    :math:`l \le` ``last(ks)[i, a, b]`` for :math:`k` = ``ks[i]`` (``-1`` or less: nothing
    known), for :math:`k < N`, and a zero last block row.

    Every class whose facts, once known, stay known until a time (sensing, sensing with
    communication, the delay classes) is of this form.  Block rows are made and packed a
    chunk at a time, so the booleans of the whole :math:`\mathbf S` never exist at once.

    Examples
    --------
    >>> P = threshold_packed(lambda ks: (ks - 1)[:, None, None], horizon=3, inputs=1,
    ...                      outputs=1)
    >>> P.unpack().astype(int)
    array([[0, 0, 0, 0],
           [1, 0, 0, 0],
           [1, 1, 0, 0],
           [0, 0, 0, 0]])
    """
    N, m, p = horizon, inputs, outputs
    check_stacked(inputs=m, outputs=p, horizon=N)
    width = p * (N + 1)
    W = -(-width // 64)
    words = np.zeros(((N + 1) * m, W), dtype=np.uint64)
    # Row (k, a) differs from row (k - 1, a) where S_{k-1,.}(a, b) and S_{k,.}(a, b) have
    # different prefixes: the j in (min, max] of the two last-known times, at columns
    # j p + b.  Those bits are toggled in a zero array (a few per row when the last-known
    # time grows by one a step, as for fixed delays), then a running XOR down each a's
    # block rows makes the rows themselves.
    before = np.full((m, p), -1, dtype=np.int64)  # row k = -1: nothing known
    step = max(1, _CHUNK_BITS // 8 // max(1, m * p * 4))
    b_of = np.arange(p, dtype=np.int64)
    for k0 in range(0, N, step):
        ks = np.arange(k0, min(N, k0 + step))
        L = np.maximum(np.asarray(last(ks), dtype=np.int64), -1)  # (K, m, p)
        prev = np.concatenate([before[None], L[:-1]])
        lo, hi = np.minimum(prev, L), np.maximum(prev, L)
        count = (hi - lo).ravel()
        if count.any():
            cells = np.flatnonzero(count)
            n = count[cells]
            k_, a, b = np.unravel_index(cells, L.shape)
            starts = np.repeat(lo.ravel()[cells] + 1 - np.cumsum(n) + n, n)
            j = starts + np.arange(int(n.sum()), dtype=np.int64)
            col = j * p + np.repeat(b_of[b], n)
            row = np.repeat((ks[k_] * m + a).astype(np.int64), n)
            np.bitwise_xor.at(words, (row, col >> 6),
                              np.left_shift(np.uint64(1), (col & 63).astype(np.uint64)))
        before = L[-1]
    blocks = words[:N * m].reshape(N, m, W)
    np.bitwise_xor.accumulate(blocks, axis=0, out=blocks)
    return binary.Packed(words, width)


def last_known(delays: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """``k - d`` for fixed delays ``d`` (``-1`` where never known), for each ``k`` of
    ``ks``: shape ``(len(ks), m, p)``."""
    finite = np.isfinite(delays)
    d = np.where(finite, delays, 0).astype(np.int64)
    return np.where(finite[None], ks[:, None, None] - d[None], -1)


# -- file fields -----------------------------------------------------------------------------

def read_binary(value, *, key: str, shape: tuple[int, int], expected: str) -> np.ndarray:
    """A binary matrix of a problem file: rows of 0/1 integers, or (the compact form) rows
    that are strings of 0s and 1s (``"0110"``); integer literals only (``1.0`` is refused).
    """
    if not isinstance(value, list) or any(not isinstance(r, list | str) for r in value):
        raise InvalidInputError(key, expected="a matrix (an array of rows)",
                                found=type(value).__name__)
    if value and all(isinstance(r, str) for r in value):
        return _binary_strings(value, key=key, shape=shape, expected=expected)
    if any(isinstance(r, str) for r in value):
        raise InvalidInputError(key, expected="rows all of one form (arrays or 0/1 strings)",
                                found="both")
    found_shape = (len(value), len(value[0]) if value else 0)
    if found_shape != shape or any(len(r) != shape[1] for r in value):
        lengths = [len(r) for r in value]
        raise InvalidInputError(key, expected=expected,
                                found=f"shape {found_shape}" if len(set(lengths)) <= 1
                                else f"rows of lengths {lengths}")
    if {type(x) for row in value for x in row} <= {int}:  # the usual file: one fast pass
        try:
            array = np.array(value, dtype=np.int64).reshape(shape)
        except OverflowError:  # an integer beyond int64: certainly not 0 or 1, said below
            array = None
        if array is not None and ((array == 0) | (array == 1)).all():
            return array == 1
    for i, row in enumerate(value):
        for j, x in enumerate(row):
            if isinstance(x, bool) or x not in (0, 1) or not isinstance(x, int):
                raise InvalidInputError(f"{key}[{i}][{j}]", expected="0 or 1", found=show(x))
    return np.array(value, dtype=int) == 1


def _binary_strings(rows: list[str], *, key: str, shape: tuple[int, int], expected: str
                    ) -> np.ndarray:
    if len(rows) != shape[0] or any(len(r) != shape[1] for r in rows):
        lengths = sorted({len(r) for r in rows})
        raise InvalidInputError(key, expected=expected, found=f"{len(rows)} rows of "
                                f"{lengths[0] if len(lengths) == 1 else lengths} characters")
    try:
        raw = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8)
    except UnicodeEncodeError:
        raw = None
    if raw is None or not ((raw == 48) | (raw == 49)).all():
        for i, r in enumerate(rows):
            for j, ch in enumerate(r):
                if ch not in "01":
                    raise InvalidInputError(f"{key}[{i}]", expected="a string of 0s and 1s",
                                            found=f"{ch!r} at character {j}")
    return (raw == 49).reshape(shape)


def write_binary(M: np.ndarray) -> list:
    """A binary matrix as a file's value: rows of 0s and 1s, or, for rows longer than 32
    entries, one string of 0s and 1s a row (the compact form)."""
    M = np.asarray(M, dtype=bool)
    if M.shape[1] > 32:
        return ["".join(map(str, row)) for row in M.astype(np.uint8).tolist()]
    return M.astype(int).tolist()


def binary_field(name: str, *, rows: str, doc: str) -> Field:
    """The field ``name``: a binary matrix with ``rows`` (``"inputs"`` or ``"outputs"``)
    rows... of shape (inputs, outputs) or (inputs, inputs)."""
    def read(value, *, key, inputs, outputs, horizon):
        cols = outputs if rows == "outputs" else inputs
        what = "outputs of the plant" if rows == "outputs" else "inputs"
        return read_binary(value, key=key, shape=(inputs, cols),
                           expected=f"shape ({inputs}, {cols}) (inputs x {what})")
    return Field(name, read, write_binary, doc=doc)


def delay_matrix(d, *, key: str) -> np.ndarray:
    """An ``(m, p)`` matrix of delays (integers >= 0, or ``"inf"``) as a read-only float
    array (``inf``: never known)."""
    if isinstance(d, np.ndarray):
        rows = d.tolist()
    elif isinstance(d, list | tuple) and all(isinstance(r, list | tuple) for r in d):
        rows = [list(r) for r in d]
    else:
        raise InvalidInputError(key, expected="a matrix of delays (a list of rows)",
                                found=type(d).__name__)
    widths = {len(r) for r in rows}
    if len(rows) == 0 or len(widths) != 1 or 0 in widths:
        raise InvalidInputError(key, expected="a non-empty rectangular matrix",
                                found=f"row lengths {sorted(widths)}")
    out = np.empty((len(rows), widths.pop()), dtype=float)
    for i, row in enumerate(rows):
        for j, x in enumerate(row):
            out[i, j] = delay(x, key=f"{key}[{i}][{j}]")
    out.flags.writeable = False
    return out


def delay(x, *, key: str) -> float:
    """A delay as a float: an integral value >= 0 (``2``, ``2.0``, ``Fraction(2)``, as in
    the float arrays of :attr:`InformationStructure.parameters`) or infinity."""
    if isinstance(x, str) and x.strip().lower() in ("inf", "infinity"):
        return INF
    if isinstance(x, numbers.Real) and not isinstance(x, bool | np.bool_):
        floating = isinstance(x, float | np.floating)
        if floating and math.isinf(x) and x > 0:
            return INF
        if (not floating or math.isfinite(x)) and x >= 0 and x == int(x):
            return float(x) if x < 2 ** 53 else INF  # longer than any horizon: never known
    found = str(x) if isinstance(x, Fraction) else show(x)
    raise InvalidInputError(key, expected='an integer >= 0 or "inf"', found=found)


def check_delay_shape(value, key: str, *, m: int, p: int) -> None:
    """Refuse a delay matrix (as read from a file) of the wrong shape."""
    if isinstance(value, list) and all(isinstance(r, list) for r in value):
        if len(value) != m or any(len(r) != p for r in value):
            raise InvalidInputError(
                key, expected=f"shape ({m}, {p}) (inputs x outputs of the plant)",
                found=f"{len(value)} rows of lengths {[len(r) for r in value]}")


def write_delays(d: np.ndarray) -> list:
    """A delay matrix as a file's value: integers, ``"inf"`` for never."""
    return [["inf" if math.isinf(x) else int(x) for x in row] for row in np.asarray(d).tolist()]


# -- violations made on demand --------------------------------------------------------------

class EntryViolations(Sequence):
    r"""Theorem 1 violations, one per violated entry :math:`(k, j, a, b)`, in entry
    order, made on demand.

    A reduced test returns this instead of a list because the violated entries can be
    far too many to list (about :math:`N^2 mp/2`: :math:`5 \cdot 10^7` for a 1 x 1
    plant at :math:`N = 10^4`).  ``len()`` is the exact number of violated entries,
    the count of Theorem 1; indexing and slicing make only the violations asked for
    (``check`` takes the first ``max_violations``).

    Parameters
    ----------
    counts : array_like of int, (N,)
        The number of violated entries at each time :math:`k`.
    bounds : callable
        ``bounds(k) -> (lo, hi)``, two ``(m, p)`` integer arrays: at time :math:`k` the
        violated entries of :math:`(a, b)` are those with :math:`lo < j \le hi`.
    witness : callable
        ``witness(k, j, a, b) -> Violation``, a Theorem 1 violation at that entry.

    Examples
    --------
    >>> import qigraph as qg
    >>> from qigraph.classes import delays_test
    >>> plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])
    >>> st = qg.delays([[0, "inf"], ["inf", 0]], horizon=4)
    >>> count, found = delays_test(st, plant.markov_patterns(1), n=1)
    >>> len(found), found[0]
    (6, Violation(k=1, h=1, g=0, j=0, a=1, c=1, d=0, b=0))
    >>> [v.entry for v in found[1:]]
    [(2, 0, 1, 0), (2, 1, 1, 0), (3, 0, 1, 0), (3, 1, 1, 0), (3, 2, 1, 0)]
    """

    def __init__(self, counts, *, bounds: Callable, witness: Callable):
        self._counts = np.asarray(counts, dtype=np.int64)
        self._ends = np.cumsum(self._counts)
        self._bounds, self._witness = bounds, witness

    def __len__(self) -> int:
        return int(self._ends[-1]) if self._ends.size else 0

    def __getitem__(self, index):
        size = len(self)
        if isinstance(index, slice):
            start, stop, step = index.indices(size)
            if step == 1:
                return self._range(start, stop)
            return [self[i] for i in range(start, stop, step)]
        i = operator.index(index)
        i += size if i < 0 else 0
        if not 0 <= i < size:
            raise IndexError(f"violation {index} of {size}")
        return self._range(i, i + 1)[0]

    def __iter__(self):
        for k in np.flatnonzero(self._counts):
            yield from self._at(int(k), 0, None)

    def __repr__(self) -> str:
        return f"EntryViolations({len(self)} violated entries)"

    def _at(self, k: int, first: int, last: int | None) -> list[Violation]:
        """The violations at time ``k``, in entry order, from ``first`` to ``last``."""
        lo, hi = self._bounds(k)
        p = lo.shape[1]
        span = np.maximum(hi - lo, 0).ravel()
        pairs = np.flatnonzero(span)
        reps = span[pairs]
        pair = np.repeat(pairs, reps)
        starts = np.repeat(np.cumsum(reps) - reps, reps)
        j = lo.ravel()[pair] + 1 + (np.arange(pair.size) - starts)
        chosen = np.lexsort((pair, j))[first:last]  # by j, then a, then b
        a, b = np.divmod(pair[chosen], p)
        return [self._witness(k, int(jj), int(aa), int(bb))
                for jj, aa, bb in zip(j[chosen], a, b, strict=True)]

    def _range(self, start: int, stop: int) -> list[Violation]:
        out: list[Violation] = []
        k = int(np.searchsorted(self._ends, start, side="right"))
        while len(out) < stop - start:
            begin = int(self._ends[k - 1]) if k else 0
            first = start + len(out) - begin
            out += self._at(k, first, first + stop - start - len(out))
            k += 1
        return out
