r"""Fixed sensing topology :math:`S`: :math:`S_{k,j} = S` for all
:math:`0 \le j \le k \le N-1`, and its reduced test, Corollary 1 with the horizon."""

from __future__ import annotations

import numpy as np

from .. import binary
from ..structure import InformationStructure
from ._common import INF, binary_field, horizon_of, last_known, threshold_packed
from .delays import corollary_d
from .registry import register_class

__all__ = ["sensing", "sensing_test"]


def sensing(S, *, horizon: int) -> InformationStructure:
    r"""Fixed sensing topology: :math:`S_{k,j} = S` for all :math:`0 \le j \le k \le N-1`.

    Examples
    --------
    >>> st = sensing([[1, 0], [1, 1]], horizon=2)
    >>> st.kind, st.block(1, 0).astype(int).tolist()
    ('sensing', [[1, 0], [1, 1]])
    """
    S = binary.as_binary(S, key="S")
    m, p = S.shape
    N = horizon_of(horizon)
    d = _delays(S)
    return InformationStructure._lazy(
        lambda: threshold_packed(lambda ks: last_known(d, ks), horizon=N, inputs=m,
                                 outputs=p),
        horizon=N, inputs=m, outputs=p, kind="sensing", parameters={"S": S})


def _delays(S: np.ndarray) -> np.ndarray:
    """The delays of the same structure: 0 where :math:`S` is one, never elsewhere."""
    return np.where(S, 0.0, INF)


def sensing_test(structure: InformationStructure, deltas, *, n: int):
    r"""Corollary 1 with the horizon: :math:`S \Delta_g S \le S` for
    :math:`0 \le g \le \min(n, N-1) - 1`.

    The test is the paper's (its count of inequalities is returned); when it fails,
    the violations are Theorem 1's, one per violated entry, from the same structure's
    delays (0 where :math:`S` is one, :math:`\infty` elsewhere) by Corollary D
    (:func:`qigraph.classes.delays_test`), so that ``violated_entries`` is Theorem 1's
    exact count.

    Returns
    -------
    inequalities : int
    violations : list or EntryViolations
    """
    S = structure.parameters["S"]
    count = min(n, structure.horizon - 1)
    holds = all(binary.leq(binary.chain(S, deltas[g], S), S) for g in range(count))
    if holds:
        return count, []
    return count, corollary_d(_delays(S), deltas, horizon=structure.horizon, n=n)[1]


def _strategy(*, inputs: int, outputs: int, horizon: int, density=None):
    from hypothesis import strategies as st

    from ..strategies import binary_matrices

    return st.fixed_dictionaries({"S": binary_matrices(inputs, outputs, density=density)})


def register() -> None:
    """Register the class (:mod:`qigraph.classes` does, in the order of the docs)."""
    register_class("sensing", lambda *, horizon, inputs, outputs, S: sensing(S, horizon=horizon),
                   fields=(binary_field("S", rows="outputs", doc="S (m x p)"),),
                   reduced_test=sensing_test, strategy=_strategy, summary=":math:`S`",
                   test_name="Corollary 1", builtin=True)
