"""Progress bars for long runs (tqdm), off unless asked for.

Library functions that can run long take ``progress: bool = False``; the command line
passes ``True`` when standard error is a terminal and ``--quiet`` is not given
(:func:`wanted`), so piped and scripted runs stay silent.  Bars go to standard error,
never to standard output, which holds the report.

Examples
--------
>>> with bar(total=3, desc="work", enabled=False) as tick:
...     for _ in range(3):
...         tick(1)
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator

__all__ = ["bar", "wanted"]


def wanted(*, quiet: bool = False, stream=None) -> bool:
    """Whether a command-line run should show progress: not ``quiet`` and standard error
    (or ``stream``) is a terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return not quiet and stream.isatty()
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


@contextlib.contextmanager
def bar(*, total: int | None, desc: str, enabled: bool, unit: str = "it"
        ) -> Iterator[Callable[[int], None]]:
    """A context giving ``tick(n)``, which advances a bar of ``total`` steps by ``n``;
    with ``enabled`` false, ``tick`` does nothing and tqdm is not imported."""
    if not enabled:
        yield lambda n=1: None
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
              dynamic_ncols=True, mininterval=0.25) as progress:
        yield progress.update
