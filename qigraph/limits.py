r"""The documented limits on what qigraph reads and computes, in one place.

Every limit here is enforced at the boundary (the file reader, the builders, the
command line), with an :class:`~qigraph.errors.InvalidInputError` that names the key,
the limit and what was found; inside the library the validated objects are trusted.
``docs/reliability.rst`` lists them with their reasons.

Examples
--------
>>> from io import BytesIO
>>> read_bounded(BytesIO(b"x" * 10), limit=8, source="big.toml")
Traceback (most recent call last):
    ...
qigraph.errors.InvalidInputError: big.toml: file: expected at most 8 bytes (qigraph.limits.MAX_INPUT_BYTES), found more
"""

from __future__ import annotations

import numbers
import os
from pathlib import Path

from .errors import InvalidInputError

__all__ = ["MAX_INPUT_BYTES", "MAX_HORIZON", "MAX_STACKED_ENTRIES", "MAX_PAIRS", "MAX_SAMPLES",
           "MAX_SWEEP_ARCHITECTURES", "MAX_SWEEP_LINES", "MAX_SWEEP_LISTED",
           "SCHEDULER_TIMEOUT", "SWEEP_RESTARTS",
           "check_count", "check_horizon", "check_stacked", "read_bounded", "read_text"]

MAX_INPUT_BYTES = 512 * 2 ** 20
"""The largest problem or certificate file read, in bytes (512 MiB).  A stream such as
``/dev/zero`` is refused after this many bytes, in well under a second, instead of
growing until memory runs out.  A 3,000 x 3,000 plant matrix of 12-character decimals
takes about 110 MB."""

MAX_HORIZON = 10 ** 6
"""The largest horizon :math:`N` accepted anywhere (files and builders)."""

MAX_STACKED_ENTRIES = 2 ** 32
r"""The most entries :math:`m(N+1) \cdot p(N+1)` of a stacked :math:`\mathbf S`
(:math:`2^{32}`, 4 GiB as booleans): a structure beyond it is refused before anything is
allocated."""

MAX_PAIRS = 1000
r"""The most pairs :math:`\mathbf L, \mathbf L'` the ``sampling`` method draws: one
already misses a structure that is not QI with probability at most :math:`2^{-31}`, and
1,000 with at most :math:`2^{-31000}` (whose exact value, in the report, has 9,300
digits)."""

MAX_SAMPLES = 10 ** 7
"""The most disturbance sequences ``qigraph solve`` simulates (``--samples``).  They are
drawn and simulated 4,096 at a time, so memory stays bounded (a few MB at n = 10,
N = 40); the cap bounds the time (about a minute per million sequences at that size)."""

MAX_SWEEP_ARCHITECTURES = 2 ** 40
r"""The most architectures of one sweep family (about :math:`1.1 \cdot 10^{12}`, a day and
a half at ten million a second): indices stay far inside int64, and a family that
would take years is refused when it is read, not after."""

MAX_SWEEP_LINES = 10 ** 6
"""The most architectures ``qigraph sweep --out X.jsonl`` writes, one JSON line each
(about 150 bytes a line); larger sweeps write ``.npz``, one bool each."""

MAX_SWEEP_LISTED = 1000
"""The most architectures ``qigraph sweep --cheapest K`` lists."""

SCHEDULER_TIMEOUT = 5.0
"""Seconds ``qigraph sweep --scheduler ADDR`` waits for the Dask scheduler to answer
before it gives up (exit 2, naming the address) instead of hanging."""

SWEEP_RESTARTS = 2
"""How many times a local sweep restarts its pool of worker processes after one dies
(killed, out of memory), redoing only the unfinished chunks; one more death stops the
sweep with an error that says how many chunks are saved."""

_CHUNK = 1 << 20


def check_count(value, *, key: str, minimum: int = 0, maximum: int | None = None,
                cap: str | None = None) -> int:
    """``value`` as an int if it is an integer (not a bool) in ``minimum..maximum``.

    ``cap`` names the limit's constant in the message.

    Examples
    --------
    >>> check_count(3, key="samples", minimum=1)
    3
    >>> check_count(2.5, key="samples", minimum=1)
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: samples: expected an integer >= 1, found 2.5
    """
    from .rational import show

    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidInputError(key, expected=f"an integer >= {minimum}", found=show(value))
    if value < minimum:
        raise InvalidInputError(key, expected=f"an integer >= {minimum}", found=show(value))
    if maximum is not None and value > maximum:
        limit = f" ({cap})" if cap else ""
        raise InvalidInputError(key, expected=f"an integer <= {maximum}{limit}",
                                found=show(value))
    return int(value)


def check_horizon(horizon, *, key: str = "horizon") -> int:
    """The horizon :math:`N` as an int in ``1..MAX_HORIZON``.

    Examples
    --------
    >>> check_horizon(10 ** 30)
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: horizon: expected an integer <= 1000000 (qigraph.limits.MAX_HORIZON), found 1000000000000000000000000000000
    """
    return check_count(horizon, key=key, minimum=1, maximum=MAX_HORIZON,
                       cap="qigraph.limits.MAX_HORIZON")


def check_stacked(*, inputs: int, outputs: int, horizon: int, key: str = "horizon") -> None:
    r"""Refuse sizes whose stacked :math:`\mathbf S` exceeds :data:`MAX_STACKED_ENTRIES`.

    Examples
    --------
    >>> check_stacked(inputs=1, outputs=1, horizon=10 ** 5)
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: horizon: expected a horizon whose stacked S has at most 4294967296 entries (qigraph.limits.MAX_STACKED_ENTRIES), found 100000 (S would be 100001 x 100001)
    """
    rows, cols = inputs * (horizon + 1), outputs * (horizon + 1)
    if rows * cols > MAX_STACKED_ENTRIES:
        raise InvalidInputError(
            key, expected=f"a horizon whose stacked S has at most {MAX_STACKED_ENTRIES} "
            "entries (qigraph.limits.MAX_STACKED_ENTRIES)",
            found=f"{horizon} (S would be {rows} x {cols})")


def read_bounded(stream, *, limit: int | None = None, source: str | None = None) -> bytes:
    """Read a binary stream to its end, refusing it once it passes ``limit`` bytes
    (:data:`MAX_INPUT_BYTES` by default).

    Raises
    ------
    InvalidInputError
        ``file: expected at most LIMIT bytes``, naming ``source``.
    """
    limit = MAX_INPUT_BYTES if limit is None else limit
    parts, size = [], 0
    while True:
        chunk = stream.read(min(_CHUNK, limit + 1 - size))
        if not chunk:
            return b"".join(parts)
        parts.append(chunk)
        size += len(chunk)
        if size > limit:
            raise InvalidInputError("file", expected=f"at most {limit} bytes "
                                    "(qigraph.limits.MAX_INPUT_BYTES)", found="more",
                                    source=source)


def read_text(path: str | os.PathLike, *, limit: int | None = None) -> str:
    """The UTF-8 text of the file at ``path``, read within ``limit`` bytes
    (:data:`MAX_INPUT_BYTES` by default).

    Raises
    ------
    InvalidInputError
        For a file that cannot be opened, is a directory, is too large or is not UTF-8,
        naming the file.

    Examples
    --------
    >>> read_text("examples/paper-example-1.toml").startswith("#")
    True
    >>> read_text("no/such/file.toml")
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: no/such/file.toml: file: expected a readable file, found No such file or directory
    """
    source = str(path)
    try:
        with open(Path(path), "rb") as stream:
            data = read_bounded(stream, limit=limit, source=source)
    except OSError as exc:
        found = exc.strerror or type(exc).__name__
        raise InvalidInputError("file", expected="a readable file", found=found,
                                source=source) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidInputError("file", expected="UTF-8 text",
                                found=f"undecodable bytes at byte {exc.start}",
                                source=source) from None
    return text.replace("\r\n", "\n").replace("\r", "\n")  # universal newlines, as open()
