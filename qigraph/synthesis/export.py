r"""The designed controller as per-time gain arrays, for numpy (``.npz``) and MATLAB
(``.mat``): ``qigraph solve FILE --out controller.npz``.

The arrays (all floats unless said otherwise; :math:`N` the horizon):

``L`` ``(N, N, m, p)``
    ``L[k, j]`` is :math:`L_{k,j}` of :math:`u_k = \sum_{j \le k} L_{k,j} y_j + g_k`
    (zero for :math:`j > k`, and outside the structure);
``g`` ``(N, m)``
    :math:`g_k`;
``Q`` ``(N, N, m, p)``, ``v`` ``(N, m)``
    the disturbance-feedback parameters, :math:`u_k = \sum_j Q_{k,j} \eta_j + v_k`;
``S`` ``(N, N, m, p)``, uint8
    the structure the controller lies in;
``L_stacked`` ``(m(N+1), p(N+1))``, ``g_stacked`` ``(m(N+1),)``
    the paper's stacked :math:`\mathbf L`, :math:`\mathbf g`;
``horizon``, ``cost``, ``verified``, ``status``
    scalars (``status`` a string).

Examples
--------
>>> import io, qigraph as qg
>>> result = qg.solve(qg.load("examples/synthesis-chain.toml"), samples=10, rng=0)
>>> arrays = controller_arrays(result)
>>> arrays["L"].shape, arrays["g"].shape, bool((arrays["L"][2, 1] == result.L_block(2, 1)).all())
((4, 4, 3, 3), (4, 3), True)
>>> sorted(np.load(io.BytesIO(controller_bytes(result, suffix=".npz"))).files)[:4]
['L', 'L_stacked', 'Q', 'S']
"""

from __future__ import annotations

import io

import numpy as np

from ..errors import InvalidInputError

__all__ = ["EXPORT_SUFFIXES", "controller_arrays", "controller_bytes", "export_suffix"]

EXPORT_SUFFIXES = (".npz", ".mat")
"""The file types :func:`controller_bytes` writes, by suffix."""


def export_suffix(path: str, *, option: str = "--out") -> str:
    """The suffix of ``path``, refused unless it is one of :data:`EXPORT_SUFFIXES`."""
    from pathlib import Path

    suffix = Path(str(path)).suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise InvalidInputError(option, expected="a controller file ending in " +
                                " or ".join(EXPORT_SUFFIXES), found=repr(str(path))[:80],
                                source=None)
    return suffix


def _per_time(X: np.ndarray, *, N: int, rows: int, cols: int) -> np.ndarray:
    return np.asarray(X, dtype=float)[:N * rows, :N * cols].reshape(
        N, rows, N, cols).transpose(0, 2, 1, 3).copy()


def controller_arrays(result) -> dict[str, np.ndarray]:
    """The arrays of the module's text for a solved :class:`~qigraph.synthesis.Synthesis`.

    Raises
    ------
    InvalidInputError
        When ``result`` holds no controller.
    """
    if not getattr(result, "solved", False):
        raise InvalidInputError("result", expected="a synthesis with a controller",
                                found=getattr(result, "status", type(result).__name__))
    N, m, p = result.structure.horizon, result.problem.plant.m, result.problem.plant.p
    return {"L": _per_time(result.L, N=N, rows=m, cols=p),
            "g": np.asarray(result.g[:N * m], dtype=float).reshape(N, m),
            "Q": _per_time(result.Q, N=N, rows=m, cols=p),
            "v": np.asarray(result.v[:N * m], dtype=float).reshape(N, m),
            "S": _per_time(result.structure.stacked(), N=N, rows=m, cols=p).astype(np.uint8),
            "L_stacked": np.asarray(result.L, dtype=float),
            "g_stacked": np.asarray(result.g, dtype=float),
            "horizon": np.array(N), "cost": np.array(float(result.cost)),
            "verified": np.array(bool(result.verified)), "status": np.array(result.status)}


def controller_bytes(result, *, suffix: str) -> bytes:
    """The file ``.npz`` (``numpy.savez``) or ``.mat`` (``scipy.io.savemat``) holding
    :func:`controller_arrays`, as bytes for :func:`qigraph.output.write_output`."""
    if suffix not in EXPORT_SUFFIXES:
        raise InvalidInputError("suffix", expected=" or ".join(EXPORT_SUFFIXES),
                                found=repr(suffix)[:40])
    arrays = controller_arrays(result)
    buffer = io.BytesIO()
    if suffix == ".npz":
        np.savez(buffer, **arrays)
    else:
        from scipy.io import savemat

        savemat(buffer, {k: (str(v) if v.dtype.kind == "U" else v) for k, v in arrays.items()},
                do_compression=True)
    return buffer.getvalue()
