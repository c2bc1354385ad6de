r"""Information structures :math:`S_{k,j}` and their stacked view :math:`\mathbf{S}`.

:math:`S_{k,j}(a, b) = 1` iff input :math:`a` at time :math:`k` knows output
:math:`b` at time :math:`j`, for :math:`0 \le j \le k \le N-1`.  The stacked matrix
:math:`\mathbf S \in \{0,1\}^{m(N+1) \times p(N+1)}` of the paper's appendix,
equation (L), holds :math:`S_{k,j}` at block row :math:`k`, block column :math:`j`, and
zero blocks above the diagonal (causality) and in its last block row and column.
Stacked row :math:`r = k m + a`, stacked column :math:`c = j p + b`.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from . import binary
from .binary import as_binary
from .errors import InvalidInputError
from .limits import check_count, check_horizon, check_stacked

__all__ = ["InformationStructure", "freeze"]


class InformationStructure:
    """A finite-horizon information structure.

    Build one with :meth:`from_blocks`, :meth:`from_stacked` or a class builder of
    :mod:`qigraph.classes` (which records the class and its parameters in
    :attr:`kind` and :attr:`parameters`, so the class's reduced test can be used).

    The stacked matrix is kept bit-packed (:meth:`packed`, one bit an entry); a class
    structure makes it only when something asks for it, so that a reduced test, which
    works on the parameters, never needs it (a 1 x 1 sensing structure at
    :math:`N = 10^4` is decided without its :math:`10^8` entries).

    Attributes
    ----------
    horizon : int
        :math:`N`: inputs :math:`u_0, \\dots, u_{N-1}` are decided.
    inputs, outputs : int
        :math:`m` and :math:`p`.
    kind : str
        ``"blocks"`` for an arbitrary structure, else the class (``"sensing"``, ...).
    parameters : mapping
        The class parameters, as given to its builder (binary matrices as bool arrays),
        read-only.  A structure is immutable, and its class data never contradict its
        matrices: the constructor rebuilds a class structure from its ``parameters`` and
        refuses them if they give other matrices (class builders are trusted).

    Examples
    --------
    >>> S = InformationStructure.from_blocks({(0, 0): [[1, 0]], (1, 0): [[1, 1]]},
    ...                                      horizon=2, inputs=1, outputs=2)
    >>> S.block(1, 0).astype(int)
    array([[1, 1]])
    >>> S.stacked().shape, S.entries()
    ((3, 6), 3)
    """

    __slots__ = ("_packed", "_make", "_bool", "horizon", "inputs", "outputs", "kind",
                 "parameters")

    def __init__(self, stacked: np.ndarray, *, horizon: int, inputs: int, outputs: int,
                 kind: str = "blocks", parameters: Mapping | None = None):
        S = _validated(stacked, horizon=horizon, inputs=inputs, outputs=outputs)
        if kind != "blocks":
            # Class data must not contradict the matrices: rebuild from them and compare.
            from .classes import rebuild

            honest = rebuild(kind, parameters, horizon=int(horizon), inputs=int(inputs),
                             outputs=int(outputs))
            if (honest.inputs, honest.outputs) != (inputs, outputs) or not np.array_equal(
                    honest.stacked(), S):
                raise InvalidInputError(
                    "parameters", expected=f"class data of kind {kind!r} that give the matrices",
                    found="parameters whose structure differs from the stacked S given")
            parameters = honest.parameters
        S.flags.writeable = False
        self._set(horizon=int(horizon), inputs=int(inputs), outputs=int(outputs), kind=kind,
                  parameters=parameters, packed=binary.Packed.of(S), stacked=S)

    @classmethod
    def _lazy(cls, make, *, horizon: int, inputs: int, outputs: int, kind: str,
              parameters: Mapping) -> InformationStructure:
        """A structure of class ``kind`` whose packed stacked matrix ``make()`` builds on
        first use (trusted: a class builder made ``make`` from ``parameters``)."""
        _check_sizes(horizon=horizon, inputs=inputs, outputs=outputs)
        out = cls.__new__(cls)
        out._set(horizon=int(horizon), inputs=int(inputs), outputs=int(outputs), kind=kind,
                 parameters=parameters, make=make)
        return out

    def _set(self, *, horizon: int, inputs: int, outputs: int, kind: str,
             parameters: Mapping | None, packed=None, stacked=None, make=None) -> None:
        for name, value in (("horizon", horizon), ("inputs", inputs), ("outputs", outputs),
                            ("kind", kind), ("parameters", freeze(parameters or {})),
                            ("_packed", packed), ("_bool", stacked), ("_make", make)):
            object.__setattr__(self, name, value)

    def __setattr__(self, name, value):
        raise AttributeError(f"InformationStructure is immutable: cannot set {name!r}")

    def __delattr__(self, name):
        raise AttributeError(f"InformationStructure is immutable: cannot delete {name!r}")

    def __reduce__(self):
        if self.kind != "blocks":  # its parameters are enough, and small
            return (_restore_class, (self.kind, dict(self.parameters), self.horizon,
                                     self.inputs, self.outputs))
        return (_restore_blocks, (self.packed().words, self.horizon, self.inputs,
                                  self.outputs, dict(self.parameters)))

    @classmethod
    def from_blocks(cls, blocks: Mapping, *, horizon: int, inputs: int, outputs: int
                    ) -> InformationStructure:
        """Build a structure from a mapping ``{(k, j): S_kj}``; unlisted blocks are zero.

        Raises
        ------
        InvalidInputError
            For a key outside :math:`0 \\le j \\le k \\le N-1`, a block of the wrong
            shape, or entries other than 0 and 1.

        Examples
        --------
        >>> InformationStructure.from_blocks({(0, 1): [[1]]}, horizon=2, inputs=1, outputs=1)
        Traceback (most recent call last):
            ...
        qigraph.errors.InvalidInputError: blocks[(0, 1)]: expected j <= k (causality), found j = 1 > k = 0
        """
        _check_sizes(horizon=horizon, inputs=inputs, outputs=outputs)
        if not isinstance(blocks, Mapping):
            raise InvalidInputError("blocks", expected="a mapping {(k, j): S_kj}",
                                    found=type(blocks).__name__)
        m, p, N = int(inputs), int(outputs), int(horizon)
        S = np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)
        for key, value in blocks.items():
            k, j = _block_index(key, horizon=N)
            block = as_binary(value, key=f"blocks[{(k, j)}]", shape=(m, p))
            S[k * m:(k + 1) * m, j * p:(j + 1) * p] = block
        return cls(S, horizon=N, inputs=m, outputs=p)

    @classmethod
    def from_stacked(cls, S, *, horizon: int, inputs: int, outputs: int) -> InformationStructure:
        r"""Build a structure from the stacked matrix :math:`\mathbf S`.

        Examples
        --------
        >>> S = np.zeros((4, 4), dtype=int); S[0, 0] = 1
        >>> InformationStructure.from_stacked(S, horizon=1, inputs=2, outputs=2).block(0, 0)
        array([[ True, False],
               [False, False]])
        """
        return cls(S, horizon=horizon, inputs=inputs, outputs=outputs)

    def packed(self) -> binary.Packed:
        r"""The stacked matrix :math:`\mathbf S` bit-packed by rows (:class:`qigraph.binary.Packed`,
        read-only words), made once."""
        if self._packed is None:
            packed = self._make()
            packed.words.flags.writeable = False
            object.__setattr__(self, "_packed", packed)
            object.__setattr__(self, "_make", None)
        return self._packed

    def stacked(self) -> np.ndarray:
        r"""The read-only stacked matrix :math:`\mathbf S`, shape ``(m(N+1), p(N+1))``, as
        booleans (made from :meth:`packed` once)."""
        if self._bool is None:
            S = self.packed().unpack()
            S.flags.writeable = False
            object.__setattr__(self, "_bool", S)
        return self._bool

    def block(self, k: int, j: int) -> np.ndarray:
        """The read-only ``(m, p)`` block :math:`S_{k,j}`, for :math:`0 \\le k, j \\le N`."""
        N, m, p = self.horizon, self.inputs, self.outputs
        if not (0 <= k <= N and 0 <= j <= N):
            raise IndexError(f"block ({k}, {j}) is outside 0..{N}")
        return self.stacked()[k * m:(k + 1) * m, j * p:(j + 1) * p]

    def blocks(self) -> np.ndarray:
        """All blocks as a read-only array ``B[k, j, a, b]`` of shape ``(N+1, N+1, m, p)``."""
        N, m, p = self.horizon, self.inputs, self.outputs
        return self.stacked().reshape(N + 1, m, N + 1, p).transpose(0, 2, 1, 3)

    def nonzero_blocks(self) -> dict[tuple[int, int], np.ndarray]:
        """``{(k, j): S_kj}`` for every block with at least one entry, in order."""
        B = self.blocks()
        return {(int(k), int(j)): B[k, j] for k, j in np.argwhere(B.any(axis=(2, 3)))}

    def entries(self) -> int:
        """The number of ones of :math:`\\mathbf S`: the facts the structure holds."""
        return self.packed().count()

    def issubset(self, other: InformationStructure) -> bool:
        r"""Whether :math:`\mathbf S \le \mathbf S'` (same sizes required)."""
        self._same_shape(other)
        return not (self.packed().words & ~other.packed().words).any()

    def _same_shape(self, other: InformationStructure) -> None:
        mine = (self.horizon, self.inputs, self.outputs)
        theirs = (other.horizon, other.inputs, other.outputs)
        if mine != theirs:
            raise InvalidInputError("structure", expected=f"(horizon, inputs, outputs) = {mine}",
                                    found=str(theirs))

    def __eq__(self, other) -> bool:
        if not isinstance(other, InformationStructure):
            return NotImplemented
        if (self.horizon, self.inputs, self.outputs) != (other.horizon, other.inputs,
                                                        other.outputs):
            return False
        if self.kind == other.kind != "blocks" and _same(self.parameters, other.parameters):
            return True  # one class, the same parameters: the same matrices
        return np.array_equal(self.packed().words, other.packed().words)

    def __hash__(self) -> int:
        return hash((self.horizon, self.inputs, self.outputs, self.packed().words.tobytes()))

    def __repr__(self) -> str:
        return (f"InformationStructure(kind={self.kind!r}, horizon={self.horizon}, "
                f"inputs={self.inputs}, outputs={self.outputs}, entries={self.entries()})")


def _check_sizes(*, horizon, inputs, outputs) -> None:
    check_horizon(horizon)
    check_count(inputs, key="inputs", minimum=1)
    check_count(outputs, key="outputs", minimum=1)
    check_stacked(inputs=inputs, outputs=outputs, horizon=horizon)


def _validated(stacked, *, horizon: int, inputs: int, outputs: int) -> np.ndarray:
    """The stacked matrix as a new bool array, checked: binary, of the right shape, causal,
    with zero last block row and column."""
    _check_sizes(horizon=horizon, inputs=inputs, outputs=outputs)
    m, p, N = int(inputs), int(outputs), int(horizon)
    S = as_binary(stacked, key="S", shape=(m * (N + 1), p * (N + 1)))
    blocks = S.reshape(N + 1, m, N + 1, p)
    noncausal = np.argwhere(np.triu(blocks.any(axis=(1, 3)), k=1))
    if noncausal.size:
        k, j = map(int, noncausal[0])
        raise InvalidInputError(
            f"S block ({k}, {j})", expected="zero blocks for j > k (causality)",
            found=f"nonzero block with j = {j} > k = {k}")
    if blocks[N].any() or blocks[:, :, N].any():
        raise InvalidInputError(
            "S", expected=f"zero last block row and column (block index {N})",
            found="nonzero entries there")
    return S


def freeze(value):
    """A read-only copy of class data: mappings become read-only mappings, arrays
    read-only copies, lists and tuples tuples (recursively).

    Examples
    --------
    >>> par = freeze({"S": np.eye(2, dtype=bool), "events": [[0, 1, 2]]})
    >>> par["events"], par["S"].flags.writeable
    (((0, 1, 2),), False)
    """
    if isinstance(value, Mapping):
        return MappingProxyType({k: freeze(v) for k, v in value.items()})
    if isinstance(value, np.ndarray):
        out = value.copy()
        out.flags.writeable = False
        return out
    if isinstance(value, list | tuple):
        return tuple(freeze(v) for v in value)
    return value


def _same(a, b) -> bool:
    """Whether two frozen class-parameter values are equal (arrays by value)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape \
            and np.array_equal(a, b)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def _restore_class(kind, parameters, horizon, inputs, outputs):
    from .classes import rebuild

    return rebuild(kind, parameters, horizon=horizon, inputs=inputs, outputs=outputs)


def _restore_blocks(words, horizon, inputs, outputs, parameters):
    out = InformationStructure.__new__(InformationStructure)
    out._set(horizon=horizon, inputs=inputs, outputs=outputs, kind="blocks",
             parameters=parameters, packed=binary.Packed(words, outputs * (horizon + 1)))
    return out


def _block_index(key, *, horizon: int) -> tuple[int, int]:
    try:
        k, j = key
        ok = all(isinstance(i, int | np.integer) and not isinstance(i, bool) for i in (k, j))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidInputError(f"blocks[{key!r}]", expected="a key (k, j) of two integers",
                                found=repr(key))
    k, j = int(k), int(j)
    if j > k:
        raise InvalidInputError(f"blocks[{(k, j)}]", expected="j <= k (causality)",
                                found=f"j = {j} > k = {k}")
    if not (0 <= j and k <= horizon - 1):
        raise InvalidInputError(f"blocks[{(k, j)}]",
                                expected=f"0 <= j <= k <= {horizon - 1} (horizon {horizon})",
                                found=f"(k, j) = {(k, j)}")
    return k, j
