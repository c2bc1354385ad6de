r"""Arbitrary structures given block by block: the ``blocks`` class.

In a problem file, ``blocks = [{k, j, S}, ...]`` lists the nonzero blocks
:math:`S_{k,j}` (unlisted blocks are zero); or, compactly for large structures,
``stacked = [...]`` holds the rows of the stacked :math:`\mathbf S`
(:math:`m(N+1)` rows of :math:`p(N+1)` entries, each row an array of 0/1 or a string of
0s and 1s), which is what :func:`qigraph.dump` writes for structures of more than 64
stacked rows.
"""

from __future__ import annotations

from ..errors import InvalidInputError, require_keys, require_table
from ..rational import show
from ..structure import InformationStructure
from ._common import read_binary, write_binary
from .registry import Field, register_class

__all__ = ["COMPACT_ROWS"]

COMPACT_ROWS = 64
"""A ``blocks`` structure with more stacked rows than this is written as ``stacked``
strings, one a row, instead of a list of blocks."""


def _read_blocks(items, *, key, inputs, outputs, horizon) -> dict:
    m, p, N = inputs, outputs, horizon
    if not isinstance(items, list):
        raise InvalidInputError(key, expected="an array of tables {k, j, S}",
                                found=type(items).__name__)
    out = {}
    for i, item in enumerate(items):
        where = f"{key}[{i}]"
        item = require_table(item, where)
        require_keys(item, where, required=("k", "j", "S"), optional=())
        k, j = item["k"], item["j"]
        for name, value in (("k", k), ("j", j)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise InvalidInputError(f"{where}.{name}", expected="an integer",
                                        found=show(value))
        if j > k:
            raise InvalidInputError(where, expected="j <= k (causality)",
                                    found=f"k = {show(k)}, j = {show(j)}")
        if not (0 <= j and k <= N - 1):
            raise InvalidInputError(where, expected=f"0 <= j <= k <= {N - 1} (horizon {N})",
                                    found=f"k = {show(k)}, j = {show(j)}")
        if (k, j) in out:
            raise InvalidInputError(where, expected="each block (k, j) listed once",
                                    found=f"block ({k}, {j}) again")
        out[(k, j)] = read_binary(item["S"], key=f"{where}.S", shape=(m, p),
                                  expected=f"shape ({m}, {p}) (inputs x outputs of the plant)")
    return out


def _read_stacked(rows, *, key, inputs, outputs, horizon):
    shape = (inputs * (horizon + 1), outputs * (horizon + 1))
    return read_binary(rows, key=key, shape=shape,
                       expected=f"shape {shape} (the stacked S: m(N+1) x p(N+1))")


def _build(*, horizon: int, inputs: int, outputs: int, blocks=None, stacked=None
           ) -> InformationStructure:
    if (blocks is None) == (stacked is None):
        raise InvalidInputError("blocks", expected="one of the keys blocks (a list of "
                                "blocks) and stacked (the rows of the stacked S)",
                                found="both" if blocks is not None else "neither")
    if stacked is not None:
        return InformationStructure.from_stacked(stacked, horizon=horizon, inputs=inputs,
                                                 outputs=outputs)
    return InformationStructure.from_blocks(blocks, horizon=horizon, inputs=inputs,
                                            outputs=outputs)


def _write(structure: InformationStructure) -> dict:
    if structure.inputs * (structure.horizon + 1) > COMPACT_ROWS:
        return {"stacked": write_binary(structure.stacked())}
    return {"blocks": [{"k": k, "j": j, "S": write_binary(block)}
                       for (k, j), block in structure.nonzero_blocks().items()]}


def _strategy(*, inputs: int, outputs: int, horizon: int, density=None):
    from hypothesis import strategies as st

    from ..strategies import binary_matrices

    keys = [(k, j) for k in range(horizon) for j in range(k + 1)]
    return st.fixed_dictionaries({"blocks": st.fixed_dictionaries(
        {key: binary_matrices(inputs, outputs, density=density) for key in keys})})


def register() -> None:
    """Register the class (:mod:`qigraph.classes` does, in the order of the docs)."""
    register_class(
        "blocks", _build,
        fields=(Field("blocks", _read_blocks, None, required=False,
                      doc="blocks = [{k, j, S}, ...] (unlisted blocks are zero)"),
                Field("stacked", _read_stacked, None, required=False,
                      doc="or the rows of the stacked S, 0/1 arrays or strings")),
        strategy=_strategy, summary="as listed; j > k is a causality error", write_tree=_write,
        builtin=True)
