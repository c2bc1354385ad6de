"""Writing output files safely: never over an input, never half-written.

Every file qigraph writes (certificates, problem files, pictures, controllers) goes
through :func:`write_output`:

* ``-`` means standard output;
* a path that is one of the inputs (the same file, compared by device and inode, so a
  different spelling or a hard link is caught too) is refused;
* the data go to a temporary file in the target's directory, which is flushed,
  ``fsync``-ed and renamed over the target (an atomic replacement on POSIX), so a full
  disk, a crash or a kill leaves either the old file or the new one, and no partial
  file; an existing target keeps its permissions.

:func:`check_output` does the refusals alone, so that a command can check its output
paths *before* long work.

Examples
--------
>>> import os, tempfile
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = os.path.join(tmp, "out.txt")
...     write_output(path, "hello\\n", option="--out")
...     open(path).read()
'hello\\n'
>>> write_output("README.md", "x", option="--out", inputs=["./README.md"])
Traceback (most recent call last):
    ...
qigraph.errors.InvalidInputError: README.md: --out: expected a path that is not one of the inputs, found the input ./README.md
"""

from __future__ import annotations

import os
import secrets
import sys
from collections.abc import Iterable
from pathlib import Path

from .errors import InvalidInputError

__all__ = ["STDOUT", "check_output", "write_output"]

STDOUT = "-"
"""The output path that means standard output."""


def check_output(path: str | os.PathLike, *, option: str,
                 inputs: Iterable[str | os.PathLike] = ()) -> None:
    """Refuse an output path that cannot be written or is one of ``inputs``.

    Raises
    ------
    InvalidInputError
        Naming the path and ``option`` (the command-line option or parameter that gave it).
    """
    if str(path) == STDOUT:
        return
    target = Path(path)
    source = str(path)
    try:
        here = os.stat(target)
    except FileNotFoundError:
        here = None
    except OSError as exc:
        raise _unwritable(exc, option=option, source=source) from None
    if here is not None:
        for other in inputs:
            if str(other) == STDOUT:
                continue
            try:
                there = os.stat(other)
            except OSError:
                continue
            if (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino):
                raise InvalidInputError(option, expected="a path that is not one of the inputs",
                                        found=f"the input {other}", source=source)
        if os.path.isdir(target):
            raise InvalidInputError(option, expected="a file path", found="a directory",
                                    source=source)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InvalidInputError(option, expected="a path in an existing directory",
                                found=f"no directory {str(directory)!r}", source=source)
    if not os.access(directory, os.W_OK | os.X_OK):
        raise InvalidInputError(option, expected="a path in a writable directory",
                                found=f"directory {str(directory)!r} is not writable",
                                source=source)


def write_output(path: str | os.PathLike, data: str | bytes, *, option: str,
                 inputs: Iterable[str | os.PathLike] = ()) -> None:
    """Write ``data`` (text as UTF-8) to ``path`` atomically, or to standard output for
    ``-``, after :func:`check_output`.

    Raises
    ------
    InvalidInputError
        For a refused path, or when writing fails (a full disk, say); an existing file
        at ``path`` is then unchanged and no temporary file is left.
    """
    inputs = list(inputs)
    check_output(path, option=option, inputs=inputs)
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    if str(path) == STDOUT:
        sys.stdout.flush()
        out = getattr(sys.stdout, "buffer", None)
        if out is None:  # a text-only stream (as under pytest's capture)
            sys.stdout.write(raw.decode("utf-8", errors="replace"))
        else:
            out.write(raw)
        sys.stdout.flush()
        return
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        mode = os.stat(target).st_mode & 0o7777  # an existing file keeps its permissions
    except OSError:
        mode = None  # a new file gets 0o666 less the umask, from os.open
    fd, tmp = None, None
    try:
        fd, tmp = _create_temporary(directory, target.name)
        if mode is not None:
            os.chmod(tmp, mode)
        with os.fdopen(fd, "wb") as stream:
            fd = None
            stream.write(raw)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, target)
        tmp = None
        _sync_directory(directory)
    except OSError as exc:
        raise _unwritable(exc, option=option, source=str(path)) from None
    finally:
        if fd is not None:
            os.close(fd)
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def _create_temporary(directory: Path, name: str) -> tuple[int, Path]:
    """A new file ``.NAME.XXXXXXXX.tmp`` beside the target, opened for writing."""
    while True:
        tmp = directory / f".{name}.{secrets.token_hex(4)}.tmp"
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), tmp
        except FileExistsError:
            continue


def _unwritable(exc: OSError, *, option: str, source: str) -> InvalidInputError:
    return InvalidInputError(option, expected="a writable file",
                             found=exc.strerror or type(exc).__name__, source=source)


def _sync_directory(directory: Path) -> None:
    """Make the rename durable where the platform allows it (best effort)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
