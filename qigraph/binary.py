r"""The bit-level kernel: binary matrices and the paper's operations on them.

Binary matrices are numpy arrays of ``bool``.  Following Section 2.1 of the paper,
for binary :math:`X, \hat X, Z`

.. math::

    X + \hat X := \mathrm{Struct}(X + \hat X), \qquad
    XZ := \mathrm{Struct}(XZ), \qquad
    X \le \hat X \iff X(i,j) \le \hat X(i,j)\ \forall i, j.

Every QI method in qigraph goes through :func:`product` and :func:`excess`.

The boolean product is computed exactly, one of two ways:

* :func:`packed_product`: rows packed into 64-bit words and combined with bitwise OR
  by a C kernel (``qigraph/_bitkernel.c``, the method of the Four Russians, computed in
  cache-sized tiles: :class:`Tile`), which skips zero bytes and zero tables, so causal
  and sparse operands cost little;
* :func:`counting_product`: the 0/1 operands multiplied in ``float32`` by BLAS, so
  each entry of the result is the *count* of index pairs with
  ``X[i,l] = Y[l,j] = 1``.  Counts are integers no larger than the inner dimension,
  and ``float32`` represents every integer up to :math:`2^{24}` exactly, whatever the
  order of summation; the inner dimension is cut into chunks of at most
  :data:`EXACT_CHUNK` so the bound always holds, and ``count > 0`` is exact.

:func:`product` takes the kernel for large products when it was compiled and BLAS
otherwise.  Large computations keep their matrices packed (:class:`Packed`,
:func:`or_product`): an eighth of the memory of ``bool`` arrays.  There is no tolerance
anywhere in this module.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError

__all__ = [
    "EXACT_CHUNK",
    "as_binary",
    "struct",
    "product",
    "counting_product",
    "packed_product",
    "Packed",
    "or_product",
    "Tile",
    "DEFAULT_TILE",
    "pack",
    "unpack",
    "chain",
    "add",
    "leq",
    "excess",
    "identity",
    "power",
]

EXACT_CHUNK = 1 << 24
"""Largest inner dimension of one float32 product whose counts are exact."""

PACKED_WORK = 1 << 21
"""Products with at least this many ``rows * inner * columns`` use the bit-packed kernel."""

_THREADS = max(1, min(8, os.cpu_count() or 1))

try:  # the C kernel is optional (setup.py); pack() assumes little-endian words
    from . import _bitkernel
except ImportError:  # pragma: no cover - depends on the installation
    _bitkernel = None
if sys.byteorder != "little":  # pragma: no cover
    _bitkernel = None


def as_binary(value, *, key: str = "matrix", shape: tuple[int, int] | None = None) -> np.ndarray:
    """Validate a binary matrix and return it as a new 2-D ``bool`` array.

    Parameters
    ----------
    value : array_like
        Nested lists, an array or a scipy sparse matrix of 0/1 integers or booleans.
    key : str
        Name used in the error message.
    shape : tuple of int, optional
        The required shape.

    Raises
    ------
    InvalidInputError
        If ``value`` is not a 2-D array of zeros and ones of the right shape.

    Examples
    --------
    >>> as_binary([[0, 1], [1, 0]])
    array([[False,  True],
           [ True, False]])
    >>> as_binary([[0, 2]], key="S")
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: S: expected entries 0 or 1, found 2 at [0, 1]
    """
    if hasattr(value, "toarray") and hasattr(value, "nnz"):  # a scipy sparse matrix
        value = value.toarray()
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        raise InvalidInputError(key, expected="a rectangular matrix", found="ragged rows") from None
    if arr.dtype == object or arr.ndim != 2:
        raise InvalidInputError(
            key, expected="a 2-D matrix of 0/1", found=_describe(arr)
        ) from None
    if shape is not None and arr.shape != tuple(shape):
        raise InvalidInputError(key, expected=f"shape {tuple(shape)}", found=f"shape {arr.shape}")
    if arr.dtype == bool:
        return arr.copy()
    if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        raise InvalidInputError(key, expected="entries 0 or 1", found=f"dtype {arr.dtype}")
    bad = (arr != 0) & (arr != 1)
    if bad.any():
        i, j = map(int, np.argwhere(bad)[0])
        raise InvalidInputError(key, expected="entries 0 or 1", found=f"{arr[i, j].item()!r} at [{i}, {j}]")
    return arr == 1


def _describe(arr: np.ndarray) -> str:
    return "non-numeric or ragged entries" if arr.dtype == object else f"a {arr.ndim}-D array"


def struct(Y) -> np.ndarray:
    r"""Return :math:`\mathrm{Struct}(Y)`, the pattern of nonzero entries of ``Y``.

    ``Y`` is taken exactly as given: an entry is nonzero when it compares unequal
    to zero.  Use :class:`qigraph.Plant` for patterns of Markov parameters, which
    are computed in exact arithmetic.

    Examples
    --------
    >>> struct([[0, 2], [-1, 0]])
    array([[False,  True],
           [ True, False]])
    """
    return np.asarray(Y) != 0


def product(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    r"""Boolean product :math:`XY := \mathrm{Struct}(XY)` of two binary matrices.

    Large products go to the bit-packed kernel (:func:`packed_product`), small ones
    to BLAS (:func:`counting_product`); both are exact, the choice is only speed.

    Examples
    --------
    >>> X = np.array([[1, 0], [1, 1]], bool)
    >>> product(X, X).astype(int)
    array([[1, 0],
           [1, 1]])
    """
    X = np.asarray(X, dtype=bool)
    Y = np.asarray(Y, dtype=bool)
    if X.ndim != 2 or Y.ndim != 2 or X.shape[1] != Y.shape[0]:
        raise ValueError(f"product: shapes {X.shape} and {Y.shape} do not chain")
    if _bitkernel is not None and X.shape[0] * X.shape[1] * Y.shape[1] >= PACKED_WORK:
        return packed_product(X, Y)
    return counting_product(X, Y)


def counting_product(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """The boolean product through float32 BLAS: ``count > 0``, with exact counts.

    Examples
    --------
    >>> counting_product(np.ones((2, 3), bool), np.eye(3, dtype=bool)).all()
    np.True_
    """
    X = np.asarray(X, dtype=bool)
    Y = np.asarray(Y, dtype=bool)
    out = np.zeros((X.shape[0], Y.shape[1]), dtype=bool)
    for start in range(0, X.shape[1], EXACT_CHUNK):
        stop = start + EXACT_CHUNK
        out |= (X[:, start:stop].astype(np.float32) @ Y[start:stop].astype(np.float32)) > 0
    return out


def packed_product(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """The boolean product through the bit-packed C kernel (method of the Four Russians).

    Raises
    ------
    RuntimeError
        If the kernel ``qigraph._bitkernel`` was not compiled at installation.

    Examples
    --------
    >>> X = np.random.default_rng(0).random((70, 130)) < 0.1
    >>> Y = np.random.default_rng(1).random((130, 90)) < 0.1
    >>> bool((packed_product(X, Y) == counting_product(X, Y)).all()) if _bitkernel else True
    True
    """
    if _bitkernel is None:
        raise RuntimeError("the bit-packed kernel qigraph._bitkernel is not built")
    return or_product(Packed.of(X), Packed.of(Y)).unpack()


@dataclass(frozen=True)
class Packed:
    """A binary matrix with its rows packed into 64-bit words (see :func:`pack`).

    The padding bits past ``columns`` are zero.  A :math:`8000 \times 8000` matrix takes
    8 MB, an eighth of its ``bool`` array.

    Examples
    --------
    >>> P = Packed.of(np.array([[1, 0, 1], [0, 1, 0]], bool))
    >>> P.words.tolist(), P.rows, P.count(), P.column(1).tolist()
    ([[5], [2]], 2, 3, [False, True])
    """

    words: np.ndarray
    columns: int

    @classmethod
    def of(cls, X: np.ndarray) -> Packed:
        """Pack a bool matrix."""
        return cls(pack(X), np.shape(X)[1])

    @property
    def rows(self) -> int:
        return self.words.shape[0]

    def unpack(self) -> np.ndarray:
        """The matrix as a bool array."""
        return unpack(self.words, self.columns)

    def row_range(self, start: int, stop: int) -> Packed:
        """Rows ``start`` to ``stop - 1`` (a view)."""
        return Packed(self.words[start:stop], self.columns)

    def row(self, i: int) -> np.ndarray:
        """Row ``i`` as a bool vector."""
        return unpack(self.words[i:i + 1], self.columns)[0]

    def column(self, j: int) -> np.ndarray:
        """Column ``j`` as a bool vector."""
        return ((self.words[:, j // 64] >> np.uint64(j % 64)) & np.uint64(1)).astype(bool)

    def prefix(self, columns: int) -> Packed:
        """The first ``columns`` columns, as a new C-contiguous packed matrix.

        Examples
        --------
        >>> Packed.of(np.array([[1, 1, 1]], bool)).prefix(2).unpack().tolist()
        [[True, True]]
        """
        if not 0 <= columns <= self.columns:
            raise ValueError(f"prefix: {columns} columns of {self.columns}")
        words = np.array(self.words[:, :-(-columns // 64)], order="C")
        if columns % 64:
            words[:, -1] &= np.uint64((1 << (columns % 64)) - 1)
        return Packed(words, columns)

    def excess(self, other: Packed) -> Packed:
        """``self & ~other``: the entries where ``self`` exceeds ``other`` (see :func:`excess`),
        made a few thousand rows at a time (no temporary of the whole size)."""
        out = np.empty_like(self.words)
        step = max(1, (1 << 21) // max(1, self.words.shape[1]))
        for i in range(0, self.rows, step):
            np.invert(other.words[i:i + step], out=out[i:i + step])
            out[i:i + step] &= self.words[i:i + step]
        return Packed(out, self.columns)

    def count(self) -> int:
        """The number of ones."""
        return int(np.bitwise_count(self.words).sum())


@dataclass(frozen=True)
class Tile:
    """How the C kernel blocks a product (``qigraph/_bitkernel.c``): the output is computed
    in tiles of ``rows`` rows by ``words`` 64-bit words, ``None`` taking the whole
    dimension.

    For each 64-bit word of the inner dimension the kernel builds the eight tables of its
    bytes for the tile's columns (``8 * 256 * words`` words, meant to stay in L2) and ORs
    them into every row of the tile, so a tile is read and written once per 64 inner
    indices.  The result does not depend on the tile, only the speed and the work memory
    (about ``rows * (words + 1.5 * nonzero words of a row of A)`` words per thread) do.

    Examples
    --------
    >>> DEFAULT_TILE
    Tile(rows=8192, words=48)
    >>> Tile(rows=64, words=12)
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: tile.words: expected None or a positive multiple of 8, found 12
    """

    rows: int | None
    words: int | None

    def __post_init__(self):
        if self.rows is not None and not (_is_int(self.rows) and self.rows >= 1):
            raise InvalidInputError("tile.rows", expected="None or an integer >= 1",
                                    found=repr(self.rows))
        if self.words is not None and not (_is_int(self.words) and self.words >= 8
                                           and self.words % 8 == 0):
            raise InvalidInputError("tile.words", expected="None or a positive multiple of 8",
                                    found=repr(self.words))


def _is_int(x) -> bool:
    return isinstance(x, int | np.integer) and not isinstance(x, bool | np.bool_)


DEFAULT_TILE = Tile(rows=8192, words=48)
"""The tile :func:`or_product` uses unless told: the fastest measured by
``benchmarks/kernel.py`` on the products of ``check(method="product")`` on a machine with
2 MiB of L2 per core (the tables take 768 KiB)."""


def or_product(A: Packed, B: Packed, *, tile: Tile = DEFAULT_TILE,
               out: np.ndarray | None = None) -> Packed:
    """The boolean product of two packed matrices, packed.

    Uses the C kernel when it was built, sharing the rows of ``A`` out among threads (the
    kernel releases the GIL), each computing its rows in tiles (:class:`Tile`); else
    :func:`counting_product`.  ``out``, a C-contiguous uint64 array of ``A.rows`` rows of
    ``B``'s words (such as a row range of a larger array), receives the words instead of
    a new array.

    Examples
    --------
    >>> I = Packed.of(np.eye(3, dtype=bool))
    >>> (or_product(I, I).unpack() == np.eye(3, dtype=bool)).all()
    np.True_
    """
    if A.columns != B.rows:
        raise ValueError(f"or_product: {A.columns} columns do not chain with {B.rows} rows")
    if not isinstance(tile, Tile):
        raise InvalidInputError("tile", expected="a qigraph.binary.Tile",
                                found=type(tile).__name__)
    rows, wb = A.rows, B.words.shape[1]
    if out is None:
        out = np.empty((rows, wb), dtype=np.uint64)
    elif out.shape != (rows, wb) or out.dtype != np.uint64 or not out.flags.c_contiguous:
        raise ValueError(f"or_product: out must be C-contiguous uint64 of shape {(rows, wb)}")
    if _bitkernel is None:
        out[...] = pack(counting_product(A.unpack(), B.unpack()))
        return Packed(out, B.columns)
    threads = max(1, min(_THREADS, rows // 256))
    bounds = np.linspace(0, rows, threads + 1).astype(int).tolist()
    tile_rows = max(1, rows) if tile.rows is None else int(tile.rows)
    band = max(8, -(-wb // 8) * 8) if tile.words is None else int(tile.words)
    a, b = np.ascontiguousarray(A.words), np.ascontiguousarray(B.words)

    def run(lo: int, hi: int) -> None:
        _bitkernel.or_product(a[lo:hi], b, out[lo:hi], hi - lo, A.columns, a.shape[1], wb,
                              tile_rows, band)

    if threads == 1:
        run(0, rows)
    else:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(run, bounds[:-1], bounds[1:]))
    return Packed(out, B.columns)


def pack(X: np.ndarray) -> np.ndarray:
    """Pack the rows of a bool matrix into little-endian 64-bit words.

    Bit ``i`` of row ``r`` is bit ``i % 64`` of word ``i // 64``.

    Examples
    --------
    >>> pack(np.array([[1, 0, 1]], bool))
    array([[5]], dtype=uint64)
    """
    X = np.asarray(X, dtype=bool)
    if X.ndim != 2:
        raise ValueError(f"pack: expected a 2-D array, found {X.ndim}-D")
    words = -(-X.shape[1] // 64)
    out = np.zeros((X.shape[0], 8 * words), dtype=np.uint8)
    out[:, :-(-X.shape[1] // 8)] = np.packbits(X, axis=1, bitorder="little")
    return out.view("<u8")


def unpack(P: np.ndarray, columns: int) -> np.ndarray:
    """Inverse of :func:`pack`: the first ``columns`` bits of each row as bool.

    Examples
    --------
    >>> unpack(np.array([[5]], dtype=np.uint64), 3)
    array([[ True, False,  True]])
    """
    bits = np.unpackbits(np.ascontiguousarray(P).view(np.uint8), axis=1, count=columns,
                         bitorder="little")
    return bits.view(bool)


def chain(*factors: np.ndarray) -> np.ndarray:
    """Boolean product of several binary matrices, left to right.

    Examples
    --------
    >>> S = np.array([[1, 0], [0, 1]], bool)
    >>> D = np.array([[0, 1], [0, 0]], bool)
    >>> chain(S, D, S).astype(int)
    array([[0, 1],
           [0, 0]])
    """
    out = factors[0]
    for factor in factors[1:]:
        out = product(out, factor)
    return np.asarray(out, dtype=bool)


def add(matrices: Iterable[np.ndarray]) -> np.ndarray:
    """Boolean sum (entrywise or) of binary matrices of one shape.

    Examples
    --------
    >>> add([np.eye(2, dtype=bool), np.ones((2, 2), bool)]).all()
    np.True_
    """
    it = iter(matrices)
    out = np.array(next(it), dtype=bool)
    for m in it:
        out |= m
    return out


def leq(X: np.ndarray, Y: np.ndarray) -> bool:
    r"""Return whether :math:`X \le Y` entrywise.

    Examples
    --------
    >>> leq(np.eye(2, dtype=bool), np.ones((2, 2), bool))
    True
    """
    return not excess(X, Y).any()


def excess(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    r"""Entries where :math:`X` exceeds :math:`Y`: ``X & ~Y``.

    These are the entries that make :math:`X \nleq Y`.

    Examples
    --------
    >>> np.argwhere(excess(np.ones((2, 2), bool), np.eye(2, dtype=bool))).tolist()
    [[0, 1], [1, 0]]
    """
    return np.asarray(X, dtype=bool) & ~np.asarray(Y, dtype=bool)


def identity(n: int) -> np.ndarray:
    """The binary identity matrix :math:`I_n`."""
    return np.eye(n, dtype=bool)


def power(Z: np.ndarray, r: int) -> np.ndarray:
    r"""Boolean power :math:`Z^r`, with :math:`Z^0 = I`.

    Examples
    --------
    >>> Z = np.array([[1, 0, 0], [1, 1, 0], [0, 1, 1]], bool)
    >>> power(Z, 2).astype(int)
    array([[1, 0, 0],
           [1, 1, 0],
           [1, 1, 1]])
    """
    out = identity(Z.shape[0])
    base = np.asarray(Z, dtype=bool)
    while r:
        if r & 1:
            out = product(out, base)
        r >>= 1
        if r:
            base = product(base, base)
    return out
