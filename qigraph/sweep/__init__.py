r"""Sweeps: decide many architectures at once, and find the cheapest QI one.

:func:`sweep` decides every architecture of a family and returns the verdicts in the
family's order.  A family of delay structures (arrays of delays, or a compact
:class:`~qigraph.sweep.families.DelayFamily` of options, links, sensors and actuators) is
decided by Corollary D vectorised over the architectures
(:func:`qigraph.classes.delays_qi`), without building one structure per architecture;
any other family of :class:`~qigraph.InformationStructure`\ s one structure at a time
(:func:`qigraph.qi.decide`).  Chunks of the family run in this process, in local
worker processes, or on a Dask distributed cluster (:mod:`qigraph.sweep.execute`), and
can be saved as they finish so that an interrupted sweep resumes
(:mod:`qigraph.sweep.checkpoint`).  ``docs/sweeps.rst`` is the guide.

``qigraph.sweep``, the attribute of the package :mod:`qigraph`, is the function; the
families are imported from :mod:`qigraph.sweep.families`.

Examples
--------
>>> import numpy as np, qigraph as qg
>>> plant = qg.Plant([[0]], [[1, 0]], [[0], [1]])   # input 0 moves output 1 one step later
>>> family = np.array([[[0, np.inf], [d10, 1]] for d10 in (1, 2, 3, np.inf)])
>>> qg.sweep(plant, family, horizon=3, workers=1)
array([ True,  True, False, False])
>>> [qg.check(plant, qg.delays(d, horizon=3)).qi for d in family]
[True, True, False, False]
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..limits import check_count, check_horizon
from ..plant import ARITHMETICS, as_plant
from ..progress import bar
from .checkpoint import Checkpoint, digest
from .execute import (
    Context,
    SweepError,
    chunk_size,
    default_workers,
    execute,
    stream_pieces,
)
from .families import DelayArrays, DelayFamily, Family, Link, Options, Structures, as_family

__all__ = ["FORMAT", "DelayArrays", "DelayFamily", "Link", "Options", "Structures",
           "SweepError", "SweepRun", "inputs_digest", "run", "sweep"]

FORMAT = "qigraph-sweep/1"
"""The format of a sweep's results (``.npz`` and ``.jsonl``) and of its digest."""


@dataclass(frozen=True)
class SweepRun:
    """What :func:`run` did.

    Attributes
    ----------
    qi : ndarray of bool
        One verdict per architecture, in the family's order.
    chunks : int
        The chunks of the sweep (pieces, for a stream).
    resumed : int
        Chunks read back from the checkpoint rather than decided.
    discarded : int
        Stale chunk files of another input deleted from the checkpoint.
    executor : str
        Where it ran: ``"1 process"``, ``"2 processes"``, ``"Dask (4 workers)"``.
    checkpoint : Checkpoint or None
        The checkpoint holding every chunk (:meth:`Checkpoint.remove` deletes it).
    """

    qi: np.ndarray
    chunks: int
    resumed: int
    discarded: int
    executor: str
    checkpoint: Checkpoint | None = None


def sweep(plant, family, *, horizon: int, method: str = "auto", arithmetic: str = "exact",
          workers: int | None = None, client=None, progress: bool = False,
          checkpoint: str | os.PathLike | None = None) -> np.ndarray:
    r"""Decide whether each architecture of ``family`` is QI: one bool per architecture,
    in the family's order.

    A delay architecture :math:`d` is QI iff (Corollary D, ``docs/theory.rst``)

    .. math::

        \min(d_{ab}, N) \le d_{ac} + p_{cd} + d_{db}
        \qquad \forall a, d \in [0, m-1],\ b, c \in [0, p-1],

    with :math:`p_{cd}` the plant's first lags (:func:`qigraph.classes.first_lags`,
    computed once); it is decided for all architectures of a chunk at once.

    Parameters
    ----------
    plant : Plant
    family
        A :class:`~qigraph.sweep.families.DelayFamily` (or another family of
        :mod:`qigraph.sweep.families`); a numpy array of delays ``(K, m, p)`` (float,
        ``numpy.inf`` for never) or a list of such arrays; a list of
        :class:`~qigraph.InformationStructure`; or any iterable of arrays or of
        structures, consumed once, piece by piece (memory stays bounded).
    horizon : int
        :math:`N`; structures must have it.
    method : str
        ``"auto"`` (default) or ``"corollary"``: Corollary D, vectorised, for delays,
        and :func:`qigraph.qi.decide`'s ``auto`` for structures; any method of
        :func:`qigraph.qi.decide` (``"theorem"``, ``"product"``, ...) builds and decides
        each structure (slow: to cross-check).
    arithmetic : {"exact", "structural", "numeric"}
        For the Markov patterns (the first lags).
    workers : int, optional
        Local worker processes; the CPUs of this process by default.  A family of one
        chunk runs in this process.
    client : distributed.Client, optional
        Run on this Dask cluster instead (``pip install 'qigraph[distributed]'``).
    progress : bool
        A progress bar on standard error (:mod:`qigraph.progress`).
    checkpoint : path, optional
        A directory where each finished chunk is saved
        (:class:`~qigraph.sweep.checkpoint.Checkpoint`); a rerun with the same inputs
        resumes from it.  Not for streams.

    Returns
    -------
    ndarray of bool, (K,)

    Raises
    ------
    InvalidInputError
        For an empty family, mixed shapes or kinds, a NaN, negative or fractional delay,
        a structure of another horizon or size, a bad method or worker count.
    SweepError
        When worker processes keep dying (:mod:`qigraph.sweep.execute`).

    Examples
    --------
    Every subset of three candidate relays from controller 0 to controller 1 (delays
    0, 1 and 2) on the chain :math:`u_0 \to x_0 \to x_1 \leftarrow u_1`, each
    controller measuring its own state: QI exactly when controller 1 learns
    :math:`y^0` within 2 steps, the time :math:`u_0` takes to reach :math:`y^1`, so as
    soon as one relay is present:

    >>> import qigraph as qg
    >>> from qigraph.sweep.families import DelayFamily, Link
    >>> chain = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    >>> family = DelayFamily([[0, "inf"], ["inf", 0]],
    ...                      links=[Link(to=1, source=0, delay=d) for d in (0, 1, 2)])
    >>> qg.sweep(chain, family, horizon=4).astype(int).tolist()
    [0, 1, 1, 1, 1, 1, 1, 1]
    """
    return run(plant, family, horizon=horizon, method=method, arithmetic=arithmetic,
               workers=workers, client=client, progress=progress, checkpoint=checkpoint).qi


def run(plant, family, *, horizon: int, method: str = "auto", arithmetic: str = "exact",
        workers: int | None = None, client=None, progress: bool = False,
        checkpoint: str | os.PathLike | None = None) -> SweepRun:
    """:func:`sweep`, with what it did (:class:`SweepRun`): how many chunks, how many
    resumed from the checkpoint, where it ran.  The parameters are :func:`sweep`'s."""
    from ..qi import deciding_methods

    plant = as_plant(plant)
    from ..plant import Plant

    if not isinstance(plant, Plant):
        raise InvalidInputError("plant", expected="a qigraph.Plant", found=type(plant).__name__)
    N = check_horizon(horizon)
    if method != "auto" and method not in deciding_methods():
        raise InvalidInputError("method", expected="one of " + ", ".join(
            ["auto", *deciding_methods()]), found=repr(method))
    if arithmetic not in ARITHMETICS:
        raise InvalidInputError("arithmetic", expected="one of " + ", ".join(ARITHMETICS),
                                found=repr(arithmetic))
    if client is not None and workers is not None:
        raise InvalidInputError("workers", expected="None with a Dask client (the cluster "
                                "has its workers)", found=repr(workers))
    workers = default_workers() if workers is None else check_count(
        workers, key="workers", minimum=1)
    fam = as_family(family)
    shape = (plant.m, plant.p)
    if isinstance(fam, Family):
        if tuple(fam.shape) != shape:
            raise InvalidInputError("family", expected=f"architectures of (m, p) = {shape} "
                                    "to match the plant", found=f"(m, p) = {tuple(fam.shape)}")
        if isinstance(fam, Structures) and fam.horizon != N:
            raise InvalidInputError("family", expected=f"structures of horizon {N}",
                                    found=f"horizon {fam.horizon}")
        kind = fam.kind
    else:
        fam = _peek(fam)
        kind = fam.kind
    context = _context(plant, kind=kind, horizon=N, method=method, arithmetic=arithmetic)
    if isinstance(fam, _Stream):
        if checkpoint is not None:
            raise InvalidInputError("checkpoint", expected="a family that can be regenerated "
                                    "(a DelayFamily, an array or a list), to resume",
                                    found="a one-pass iterable")
        return _run_stream(context, fam, shape=shape, workers=workers, client=client,
                           progress=progress)
    return _run_indexed(plant, context, fam, workers=workers, client=client,
                        progress=progress, checkpoint=checkpoint)


def _context(plant, *, kind: str, horizon: int, method: str, arithmetic: str) -> Context:
    from ..classes import first_lags

    if kind == "delays" and method == "corollary" and plant.time_varying:
        raise InvalidInputError("method", expected="a time-invariant plant for the delay "
                                "class's reduced test (Corollary D reads Delta_g)",
                                found="a time-varying plant; use method 'auto' or 'product'")
    # a time-varying plant has no first lags: each architecture is decided on its own
    vectorised = kind == "delays" and method in ("auto", "corollary") and not plant.time_varying
    lags = first_lags(plant, horizon=horizon, arithmetic=arithmetic) if vectorised else None
    return Context(kind=kind, horizon=horizon, method=method, arithmetic=arithmetic,
                   lags=lags, plant=None if vectorised else plant)


def inputs_digest(plant, family: Family, *, horizon: int, method: str, arithmetic: str
                  ) -> str:
    """The digest of everything that determines a sweep's verdicts (its checkpoint's)."""
    return digest({"format": FORMAT, "horizon": horizon, "method": method,
                   "arithmetic": arithmetic, "chunk": chunk_size(family),
                   "plant": {key: [M.rows() for M in plant.rational(key)] if plant.listed(key)
                             else plant.rational(key).rows() for key in "ABCDH"},
                   "family": family.describe()})


def _run_indexed(plant, context: Context, family: Family, *, workers: int, client,
                 progress: bool, checkpoint) -> SweepRun:
    K, size = len(family), chunk_size(family)
    chunks = -(-K // size)
    out = np.zeros(K, dtype=bool)
    store = None
    if checkpoint is not None:
        store = Checkpoint(checkpoint, digest=inputs_digest(
            plant, family, horizon=context.horizon, method=context.method,
            arithmetic=context.arithmetic), architectures=K, chunk=size)
        for i in store.done:
            start, stop = store.bounds(i)
            out[start:stop] = store.load(i)
    resumed = len(store.done) if store else 0
    todo = [i for i in range(chunks) if store is None or i not in store.done]
    pieces = ((i, family.piece(i * size, min(K, (i + 1) * size))) for i in todo)

    def saved() -> str:
        if store is None:
            return "nothing is saved (no checkpoint)"
        return (f"{len(store.done)} of {chunks} chunks are saved in {store.directory}: "
                "rerun to resume")

    with bar(total=K, desc="sweep", enabled=progress, unit="arch") as tick:
        tick(sum(min(K, (i + 1) * size) - i * size for i in store.done) if store else 0)

        def on_result(i: int, verdicts: np.ndarray) -> None:
            start, stop = i * size, min(K, (i + 1) * size)
            if verdicts.shape != (stop - start,):
                raise SweepError(f"chunk {i}: expected {stop - start} verdicts, "
                                 f"found {verdicts.shape}")
            out[start:stop] = verdicts
            if store is not None:
                store.save(i, verdicts)
            tick(stop - start)

        executor = execute(context, pieces, on_result=on_result, workers=workers,
                           client=client, describe_saved=saved)
    return SweepRun(qi=out, chunks=chunks, resumed=resumed,
                    discarded=store.discarded if store else 0, executor=executor,
                    checkpoint=store)


class _Stream:
    """A one-pass iterable whose first item has been read (to learn its kind)."""

    def __init__(self, first, rest: Iterator):
        self.first, self.rest = first, rest
        self.kind = "structures" if _is_structure(first) else "delays"

    def __iter__(self):
        yield self.first
        yield from self.rest


def _is_structure(item) -> bool:
    from ..structure import InformationStructure

    return isinstance(item, InformationStructure)


def _peek(items: Iterator) -> _Stream:
    for first in items:
        return _Stream(first, items)
    raise InvalidInputError("family", expected="at least one architecture",
                            found="an empty family")


def _run_stream(context: Context, stream: _Stream, *, shape, workers: int, client,
                progress: bool) -> SweepRun:
    parts: dict[int, np.ndarray] = {}
    with bar(total=None, desc="sweep", enabled=progress, unit="arch") as tick:
        def on_result(offset: int, verdicts: np.ndarray) -> None:
            parts[offset] = verdicts
            tick(len(verdicts))

        executor = execute(context, stream_pieces(iter(stream), shape=shape,
                                                  horizon=context.horizon),
                           on_result=on_result, workers=workers, client=client)
    out = np.concatenate([parts[k] for k in sorted(parts)]) if parts else \
        np.zeros(0, dtype=bool)
    return SweepRun(qi=out, chunks=len(parts), resumed=0, discarded=0, executor=executor)
