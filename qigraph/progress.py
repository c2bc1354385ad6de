"""Progress bars for long runs (tqdm), off unless asked for.

Library functions that can run long take ``progress: bool = False``; the command line
passes ``True`` when standard error is a terminal and ``--quiet`` is not given
(:func:`wanted`), so piped and scripted runs stay silent.  Bars go to standard error,
never to standard output, which holds the report.

Examples
--------
>>> with bar(total=3, desc="work", enabled=False) as tick:
...     for step in range(3):
...         tick.describe(f"step {step}")
...         tick(1)
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator

__all__ = ["bar", "wanted", "Tick"]


def wanted(*, quiet: bool = False, stream=None) -> bool:
    """Whether a command-line run should show progress: not ``quiet`` and standard error
    (or ``stream``) is a terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return not quiet and stream.isatty()
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


class Tick:
    """What :func:`bar` gives: ``tick(n)`` advances the bar by ``n`` steps and
    ``tick.describe(text)`` changes its label; both do nothing when the bar is off."""

    def __init__(self, progress=None):
        self._progress = progress

    def __call__(self, n: int = 1) -> None:
        if self._progress is not None:
            self._progress.update(n)

    def describe(self, text: str) -> None:
        """Label the bar with ``text`` (the step under way)."""
        if self._progress is not None:
            self._progress.set_description_str(text, refresh=False)


@contextlib.contextmanager
def bar(*, total: int | None, desc: str, enabled: bool, unit: str = "it") -> Iterator[Tick]:
    """A context giving ``tick`` (a :class:`Tick`): ``tick(n)`` advances a bar of
    ``total`` steps by ``n``; with ``enabled`` false, ``tick`` does nothing and tqdm is not
    imported."""
    if not enabled:
        yield Tick()
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
              dynamic_ncols=True, mininterval=0.25) as progress:
        yield Tick(progress)
