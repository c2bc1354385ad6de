r"""The Markov patterns of a plant: :math:`\Delta_{h,l} = \mathrm{Struct}(\mathbf{CB}_{h,l})`,
what every QI method reads of the plant.

Block :math:`(h, l)` of the stacked :math:`\mathbf{CB}` (:math:`l < h`) is

* :math:`C A^{h-l-1} B` for a time-invariant plant, so that
  :math:`\Delta_{h,l} = \Delta_{h-l-1}` with :math:`\Delta_g = \mathrm{Struct}(C A^g B)`;
  these are a :class:`MarkovPatterns`, a tuple indexed by :math:`g`;
* :math:`C_h A_{h-1} \cdots A_{l+1} B_l` for a time-varying plant (:math:`x_{k+1} = A_k x_k
  + B_k u_k + D_k w_k`, :math:`y_k = C_k x_k + H_k w_k`); these are a
  :class:`TimeVaryingPatterns`, indexed by :math:`(h, l)` only.

Both have :meth:`~MarkovPatterns.block` and :meth:`~MarkovPatterns.stacked`, so that a
method written with them decides both kinds of plants; the time-invariant one keeps its
:math:`g`-indexed form (and speed) for the methods that use the Toeplitz structure.
:func:`as_patterns` turns a plain list :math:`\Delta_0, \Delta_1, \dots` into a
:class:`MarkovPatterns`.
"""

from __future__ import annotations

import numpy as np

from .errors import InvalidInputError

__all__ = ["MarkovPatterns", "TimeVaryingPatterns", "as_patterns"]


class MarkovPatterns(tuple):
    r""":math:`\Delta_0, \dots, \Delta_{G-1}` of a time-invariant plant, a tuple of
    ``(p, m)`` bool arrays with :math:`\Delta_{h,l} = \Delta_{h-l-1}`.

    Examples
    --------
    >>> deltas = MarkovPatterns([np.eye(1, dtype=bool), np.zeros((1, 1), bool)])
    >>> deltas.time_varying, int(deltas.block(2, 1)[0, 0]), int(deltas.block(2, 0)[0, 0])
    (False, 1, 0)
    >>> deltas.stacked(3, outputs=1, inputs=1).astype(int)
    array([[0, 0, 0],
           [1, 0, 0],
           [0, 1, 0]])
    """

    __slots__ = ()
    time_varying = False

    def block(self, h: int, l: int) -> np.ndarray:  # noqa: E741
        r""":math:`\Delta_{h,l} = \Delta_{h-l-1}`, for :math:`l < h`."""
        return self[h - l - 1]

    def stacked(self, blocks: int, *, outputs: int, inputs: int) -> np.ndarray:
        r"""Block rows and columns :math:`0..\text{blocks}-1` of
        :math:`\boldsymbol\Delta = \mathrm{Struct}(\mathbf{CB})` (block :math:`(h, l)` is
        :math:`\Delta_{h,l}` for :math:`l < h`, zero otherwise), blocks ``(outputs,
        inputs)``; needs :math:`\Delta_0..\Delta_{\text{blocks}-2}`."""
        p, m = outputs, inputs
        out = np.zeros((p * blocks, m * blocks), dtype=bool)
        for h in range(1, blocks):
            for l in range(h):  # noqa: E741
                out[h * p:(h + 1) * p, l * m:(l + 1) * m] = self[h - l - 1]
        return out


class TimeVaryingPatterns:
    r""":math:`\Delta_{h,l} = \mathrm{Struct}(C_h A_{h-1} \cdots A_{l+1} B_l)` of a
    time-varying plant over horizon :math:`N`, for :math:`0 \le l < h \le N`.

    Block row :math:`N` is zero: the plant has :math:`C_0..C_{N-1}` and no :math:`C_N`
    (no controller reads :math:`y_N`; the last block column of :math:`\mathbf S` is zero).
    There is no :math:`\Delta_g`: indexing by ``g`` raises.

    Parameters
    ----------
    blocks : ndarray of bool, ``(N + 1, N + 1, p, m)``
        ``blocks[h, l]`` is :math:`\Delta_{h,l}` (zero for :math:`l \ge h`).

    Examples
    --------
    >>> import qigraph as qg
    >>> plant = qg.Plant([[[1]], [[0]], [[1]]], [[1]])   # A_1 = 0 cuts every path through time 2
    >>> deltas = plant.markov_patterns(2)
    >>> deltas.time_varying, deltas.horizon
    (True, 3)
    >>> deltas.stacked(3, outputs=1, inputs=1).astype(int)
    array([[0, 0, 0],
           [1, 0, 0],
           [0, 1, 0]])
    >>> deltas[0]
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: deltas: expected Delta_g of a time-invariant plant, found a time-varying plant, whose patterns are Delta_{h,l} = deltas.block(h, l)
    """

    __slots__ = ("blocks",)
    time_varying = True

    def __init__(self, blocks: np.ndarray):
        blocks = np.asarray(blocks, dtype=bool)
        blocks.flags.writeable = False
        self.blocks = blocks

    horizon = property(lambda self: self.blocks.shape[0] - 1, doc="The horizon :math:`N`.")

    def block(self, h: int, l: int) -> np.ndarray:  # noqa: E741
        r""":math:`\Delta_{h,l}`, for :math:`0 \le l < h \le N`."""
        return self.blocks[h, l]

    def stacked(self, blocks: int, *, outputs: int, inputs: int) -> np.ndarray:
        r"""Block rows and columns :math:`0..\text{blocks}-1` of
        :math:`\boldsymbol\Delta` (:math:`\text{blocks} \le N + 1`; ``outputs`` and
        ``inputs`` are the plant's :math:`p` and :math:`m`, as in
        :meth:`MarkovPatterns.stacked`)."""
        _, _, p, m = self.blocks.shape
        return np.ascontiguousarray(
            self.blocks[:blocks, :blocks].transpose(0, 2, 1, 3).reshape(p * blocks, m * blocks))

    def __getitem__(self, g):
        raise InvalidInputError(
            "deltas", expected="Delta_g of a time-invariant plant",
            found="a time-varying plant, whose patterns are Delta_{h,l} = deltas.block(h, l)")

    def __len__(self) -> int:
        return self.horizon

    def __eq__(self, other) -> bool:
        return isinstance(other, TimeVaryingPatterns) and np.array_equal(self.blocks,
                                                                          other.blocks)

    __hash__ = None

    def __repr__(self) -> str:
        N, _, p, m = self.blocks.shape
        return f"TimeVaryingPatterns(horizon={N - 1}, outputs={p}, inputs={m})"


def as_patterns(deltas) -> MarkovPatterns | TimeVaryingPatterns:
    """``deltas`` itself when it is a :class:`MarkovPatterns` or
    :class:`TimeVaryingPatterns`, else the sequence :math:`\\Delta_0, \\Delta_1, \\dots` as
    a :class:`MarkovPatterns` of bool arrays.

    Examples
    --------
    >>> as_patterns([[[1]]]).block(1, 0).tolist()
    [[True]]
    """
    if isinstance(deltas, MarkovPatterns | TimeVaryingPatterns):
        return deltas
    return MarkovPatterns(np.asarray(D, dtype=bool) for D in deltas)
