r"""Running a sweep: chunks of a family decided in this process, in local worker
processes, or on a Dask distributed cluster.

A sweep is cut into *pieces* (the chunks of :func:`chunk_size` architectures of an
indexed family, or consecutive slices of a stream).  A worker receives a piece and the
:class:`Context` (the first lags, the horizon, the method), decides it with
:func:`decide_piece`, and returns its verdicts; the parent writes them into the result
in the family's order, whatever order they arrive in, and, with a checkpoint, saves
each finished chunk (:class:`~qigraph.sweep.checkpoint.Checkpoint`).  At most a few
pieces per worker are in flight at once, so memory stays bounded whatever :math:`K` is.

**Failures.**  A piece's verdicts are kept only when its worker returned them whole, so
a count is never made of partial results.  A local worker process that dies (killed,
out of memory) breaks its pool: the pool is started again and every piece that had not
returned is decided again, at most :data:`qigraph.limits.SWEEP_RESTARTS` times; then
:class:`SweepError` says how many chunks are saved.  A worker process whose sweep is
killed ends within a second or so (it watches its parent) rather than linger.  On Dask
the scheduler itself moves the tasks of a lost worker to the others; a task that kills
its workers repeatedly (Dask's ``allowed-failures``), or a cluster left with no worker
for :data:`NO_WORKERS_TIMEOUT` seconds, stops the sweep with :class:`SweepError`.
"""

from __future__ import annotations

import itertools
import os
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from .. import limits
from ..errors import InvalidInputError, QIGraphError
from ..plant import Plant
from ..structure import InformationStructure
from .families import Family, _Range, check_delay_array, check_structure

__all__ = ["NO_WORKERS_TIMEOUT", "STRUCTURES_CHUNK", "SWEEP_CHUNK", "Context", "SweepError",
           "chunk_size", "decide_piece", "default_workers", "execute", "stream_pieces"]

SWEEP_CHUNK = 1 << 18
"""Architectures per chunk of a delay family (262,144: about 8 MB of truncated delays
at m = 3, p = 10, generated and decided in a few tens of milliseconds); fewer for
matrices larger than 32 entries, so that a chunk of float delays stays within 64 MB."""

STRUCTURES_CHUNK = 64
"""Structures per chunk of a family of structures (each is decided on its own)."""

NO_WORKERS_TIMEOUT = 30.0
"""Seconds a Dask sweep waits with no worker in the cluster before it stops."""

_POLL = 1.0


class SweepError(QIGraphError, RuntimeError):
    """A sweep could not finish: worker processes kept dying, or a Dask cluster lost its
    workers.  No verdict is returned; with a checkpoint, the finished chunks are saved
    and a rerun resumes from them.

    Attributes
    ----------
    saved, chunks : int or None
        The chunks saved in the checkpoint, and all of them (None without one).
    """

    def __init__(self, message: str, *, saved: int | None = None, chunks: int | None = None):
        self.saved, self.chunks = saved, chunks
        super().__init__(message)


class _InputError(Exception):
    """An :class:`InvalidInputError` raised in a worker, in a form that pickles."""

    def __init__(self, key: str, expected: str, found: str):
        super().__init__(key, expected, found)

    def error(self) -> InvalidInputError:
        return InvalidInputError(self.args[0], expected=self.args[1], found=self.args[2])


@dataclass(frozen=True)
class Context:
    """What a worker needs besides its piece.

    Attributes
    ----------
    kind : {"delays", "structures"}
    horizon : int
    method : str
        ``"auto"``, ``"corollary"`` (both: Corollary D on the delays, vectorised, for a
        delay family) or another method of :func:`qigraph.qi.decide`.
    arithmetic : str
    lags : ndarray or None
        The first lags ``(p, m)`` (:func:`qigraph.classes.first_lags`), for delays.
    plant : Plant or None
        For the methods that build each structure.
    """

    kind: str
    horizon: int
    method: str
    arithmetic: str
    lags: np.ndarray | None
    plant: Plant | None

    @property
    def vectorised(self) -> bool:
        """Whether delays are decided by Corollary D on the first lags (a time-invariant
        plant, method auto or corollary), else one structure at a time."""
        return self.lags is not None


def decide_piece(context: Context, piece) -> np.ndarray:
    """The verdicts of one piece: a delay family's index range, an array of delays
    ``(n, m, p)``, or a list of structures.  What every worker runs."""
    try:
        return _decide(context, piece)
    except InvalidInputError as exc:  # pickles badly: carried as its three fields
        raise _InputError(exc.key, exc.expected, exc.found) from None


def _decide(context: Context, piece) -> np.ndarray:
    from ..classes import delays, delays_qi
    from ..qi import decide

    N = context.horizon
    if context.kind == "delays":
        d = piece.family.truncated(piece.start, piece.stop, horizon=N) \
            if isinstance(piece, _Range) else piece
        if context.vectorised:
            return delays_qi(d, context.lags, horizon=N)
        return np.array([decide(context.plant, delays(np.minimum(x, N).tolist(), horizon=N),
                                method=context.method, arithmetic=context.arithmetic)
                         for x in d], dtype=bool)
    return np.array([decide(context.plant, s, method=context.method,
                            arithmetic=context.arithmetic) for s in piece], dtype=bool)


def chunk_size(family: Family) -> int:
    """The architectures per chunk of ``family``: :data:`SWEEP_CHUNK` for delays (less
    for matrices of more than 32 entries), :data:`STRUCTURES_CHUNK` for structures.

    Examples
    --------
    >>> from qigraph.sweep.families import DelayFamily
    >>> chunk_size(DelayFamily([[0] * 10] * 3)), chunk_size(DelayFamily([[0] * 100] * 10))
    (262144, 8388)
    """
    if family.kind == "structures":
        return STRUCTURES_CHUNK
    m, p = family.shape
    return max(1024, min(SWEEP_CHUNK, (1 << 23) // (m * p)))


def stream_pieces(items: Iterator, *, shape: tuple[int, int] | None, horizon: int
                  ) -> Iterator[tuple[int, object]]:
    """``(offset, piece)`` for a family given as a one-pass iterable of delay arrays
    ``(K_i, m, p)`` or of structures, checked as they come: one kind, one shape, one
    horizon, valid delays.  ``shape`` is the plant's ``(m, p)``.

    Raises
    ------
    InvalidInputError
        Naming ``family[i]``, the i-th item; for an empty iterable too.
    """
    offset, kind, buffer, first = 0, None, [], None
    for i, item in enumerate(items):
        key = f"family[{i}]"
        this = "structures" if isinstance(item, InformationStructure) else "delays"
        if kind is None:
            kind = this
        elif this != kind:
            raise InvalidInputError(key, expected="items of one kind, "
                                    + ("structures" if kind == "structures" else
                                       "delay arrays (K, m, p)") + " like family[0]",
                                    found=type(item).__name__)
        if kind == "structures":
            check_structure(item, key=key, like=first)
            if first is None:
                first = item
                _require_shape((item.inputs, item.outputs), shape)
                if item.horizon != horizon:
                    raise InvalidInputError(key, expected=f"horizon {horizon}",
                                            found=f"horizon {item.horizon}")
            buffer.append(item)
            if len(buffer) == STRUCTURES_CHUNK:
                yield offset, buffer
                offset, buffer = offset + len(buffer), []
            continue
        arr = check_delay_array(item, key=key, shape=first)
        if first is None:
            _require_shape(arr.shape[1:], shape)
            first = arr.shape[1:]
        step = chunk_size(_Shaped(arr.shape[1:]))
        for start in range(0, arr.shape[0], step):
            piece = arr[start:start + step]
            yield offset, piece
            offset += piece.shape[0]
    if buffer:
        yield offset, buffer
        offset += len(buffer)
    if offset == 0:
        raise InvalidInputError("family", expected="at least one architecture",
                                found="an empty family")


class _Shaped:
    kind = "delays"

    def __init__(self, shape):
        self.shape = tuple(shape)


def _require_shape(shape, expected) -> None:
    if expected is not None and tuple(shape) != tuple(expected):
        raise InvalidInputError("family", expected=f"architectures of (m, p) = "
                                f"{tuple(expected)} to match the plant",
                                found=f"(m, p) = {tuple(shape)}")


# -- executors ---------------------------------------------------------------------------

Result = Callable[[int, np.ndarray], None]


def execute(context: Context, pieces: Iterable[tuple[int, object]], *, on_result: Result,
            workers: int = 1, client=None, describe_saved: Callable[[], str] | None = None
            ) -> str:
    """Decide every ``(key, piece)`` and call ``on_result(key, verdicts)`` for each, in
    this process (``workers=1``), in ``workers`` local processes, or on the Dask
    ``client``; return a short name of the executor used.

    Raises
    ------
    SweepError
        When workers keep dying (see the module docstring); ``describe_saved()`` adds
        what is saved to the message.
    """
    if client is not None:
        _dask(context, pieces, on_result=on_result, client=client,
              describe_saved=describe_saved)
        return f"Dask ({_dask_workers(client)} workers)"
    source = iter(pieces)
    head = list(itertools.islice(source, 2))
    pieces = itertools.chain(head, source)
    if workers <= 1 or len(head) < 2:  # one piece: no pool to start
        for key, piece in pieces:
            on_result(key, _checked(decide_piece, context, piece))
        return "1 process"
    _pool(context, pieces, on_result=on_result, workers=workers, describe_saved=describe_saved)
    return f"{workers} processes"


def _checked(fn, *args):
    try:
        return fn(*args)
    except _InputError as exc:
        raise exc.error() from None


def _pool(context: Context, pieces, *, on_result: Result, workers: int,
          describe_saved) -> None:
    import multiprocessing  # here, not at import: 25 ms of every qigraph start-up
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    source = iter(pieces)
    redo: deque = deque()
    deaths = 0
    # fork (no start-up, no re-import of the caller's script) unless a thread runs here,
    # which a forked child could find holding a lock; then spawn
    method = "fork" if threading.active_count() == 1 and \
        "fork" in multiprocessing.get_all_start_methods() else "spawn"
    spawn = multiprocessing.get_context(method)
    while True:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=spawn,
                                   initializer=_watch_parent, initargs=(os.getpid(),))
        inflight: dict = {}
        broken = False
        try:
            while True:
                while len(inflight) < 2 * workers and not broken:
                    item = redo.popleft() if redo else next(source, None)
                    if item is None:
                        break
                    try:
                        inflight[pool.submit(decide_piece, context, item[1])] = item
                    except BrokenProcessPool:  # a worker died since the last wait
                        redo.appendleft(item)
                        broken = True
                if not inflight and not broken:
                    return
                done, _ = wait(inflight, return_when=FIRST_COMPLETED) if inflight else \
                    (set(), set())
                for future in done:
                    item = inflight.pop(future)
                    exc = future.exception()
                    if isinstance(exc, BrokenProcessPool):
                        broken = True
                        redo.append(item)
                    elif isinstance(exc, _InputError):
                        raise exc.error() from None
                    elif exc is not None:
                        raise exc
                    else:
                        on_result(item[0], future.result())
                if broken:
                    redo.extend(inflight.values())
                    inflight.clear()
                    break
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        deaths += 1
        if deaths > limits.SWEEP_RESTARTS:
            saved = f"; {describe_saved()}" if describe_saved else ""
            raise SweepError(f"a worker process ended abruptly (killed, or out of memory) "
                             f"{deaths} times, the pool was restarted "
                             f"{limits.SWEEP_RESTARTS} times (qigraph.limits.SWEEP_RESTARTS)"
                             f"{saved}")


def _watch_parent(parent: int) -> None:
    """In a worker process: end it when the sweep's process is gone (killed with
    SIGKILL, say), rather than wait forever for pieces that will never come."""
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(_POLL)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="qigraph-sweep-parent").start()


def _dask_workers(client) -> int:
    return len(client.scheduler_info(n_workers=-1).get("workers", {}))


def _dask(context: Context, pieces, *, on_result: Result, client, describe_saved) -> None:
    from distributed import KilledWorker
    from distributed import wait as dask_wait

    shared = client.scatter(context, broadcast=True, hash=False)
    source = iter(pieces)
    inflight: dict = {}
    lonely_since = None
    try:
        while True:
            window = 2 * max(1, _dask_workers(client))
            while len(inflight) < window:
                item = next(source, None)
                if item is None:
                    break
                piece = item[1]
                if not isinstance(piece, _Range):  # data, not an index range: send it once
                    piece = client.scatter(piece, hash=False)
                inflight[client.submit(decide_piece, shared, piece, pure=False)] = item
            if not inflight:
                return
            try:
                done = dask_wait(list(inflight), timeout=_POLL,
                                 return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = set()
            for future in done:
                item = inflight.pop(future)
                if future.status == "error":
                    exc = future.exception()
                    if isinstance(exc, KilledWorker):
                        saved = f"; {describe_saved()}" if describe_saved else ""
                        raise SweepError(f"Dask workers died deciding the architectures "
                                         f"from {item[0]} on ({exc}){saved}") from None
                    if isinstance(exc, _InputError):
                        raise exc.error() from None
                    raise exc
                on_result(item[0], future.result())
                future.release()
            if done:
                lonely_since = None
            elif _dask_workers(client) == 0:
                lonely_since = lonely_since or time.monotonic()
                if time.monotonic() - lonely_since > NO_WORKERS_TIMEOUT:
                    saved = f"; {describe_saved()}" if describe_saved else ""
                    raise SweepError(f"the Dask cluster has had no worker for "
                                     f"{NO_WORKERS_TIMEOUT:g} s{saved}")
    finally:
        for future in inflight:
            future.cancel()
        shared.release()


def default_workers() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
