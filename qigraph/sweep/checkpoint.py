"""The finished chunks of a sweep on disk, so that a rerun resumes where a run stopped.

A checkpoint is a directory holding

* ``manifest.json``: ``{"format": "qigraph-sweep-checkpoint/1", "digest": ...,
  "architectures": K, "chunk": size}``, where ``digest`` is the SHA-256 of everything
  that determines the verdicts (the plant, the horizon, the family's description, the
  method, the arithmetic and the chunk size: :func:`digest`);
* one file per finished chunk, ``chunk-00000012.bits`` for architectures
  ``12 * size .. 13 * size - 1``: the magic ``QGSW1``, the SHA-256 of the payload, and the
  payload, the chunk's verdicts packed eight to a byte (:func:`numpy.packbits`).

Every file is written atomically (:func:`qigraph.output.write_output`: a temporary file,
fsync, rename), so a run killed at any moment leaves whole chunk files or none.  On
opening, a manifest with another digest (an input changed) makes the old chunk files
stale: they are deleted and the sweep starts over; a chunk file whose length or checksum
is wrong is ignored and its chunk redone.  Nothing else in the directory is touched, and a
directory that holds other files and no manifest is refused.

Examples
--------
>>> import tempfile, numpy as np
>>> with tempfile.TemporaryDirectory() as tmp:
...     store = Checkpoint(tmp + "/c", digest="abc", architectures=10, chunk=4)
...     store.save(1, np.array([True, False, True, True]))
...     again = Checkpoint(tmp + "/c", digest="abc", architectures=10, chunk=4)
...     sorted(again.done), again.load(1).tolist()
([1], [True, False, True, True])
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..output import write_output

__all__ = ["FORMAT", "Checkpoint", "digest"]

FORMAT = "qigraph-sweep-checkpoint/1"
"""The ``format`` of a checkpoint's manifest."""

MANIFEST = "manifest.json"
_MAGIC = b"QGSW1"
_CHUNK_FILE = re.compile(r"chunk-(\d{8,})\.bits")


def digest(tree) -> str:
    """The SHA-256 of a JSON-ready tree, written canonically (sorted keys, no spaces).

    Examples
    --------
    >>> digest({"b": 1, "a": [2]}) == digest({"a": [2], "b": 1})
    True
    """
    text = json.dumps(tree, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode("ascii")).hexdigest()


class Checkpoint:
    """A checkpoint directory for one sweep; created if missing.

    Parameters
    ----------
    directory : path
    digest : str
        What the chunks were computed from (:func:`digest`); another digest in an
        existing manifest discards its chunks.
    architectures : int
        :math:`K`.
    chunk : int
        Architectures per chunk (the last chunk may be shorter).

    Attributes
    ----------
    done : set of int
        The chunks whose verdicts are saved.
    discarded : int
        How many stale chunk files (of another digest) were deleted on opening.

    Raises
    ------
    InvalidInputError
        For a path that is not a directory, or a directory of other files.
    """

    def __init__(self, directory: str | os.PathLike, *, digest: str, architectures: int,
                 chunk: int):
        self.directory = Path(directory)
        self.digest, self.architectures, self.chunk = digest, int(architectures), int(chunk)
        self.chunks = -(-self.architectures // self.chunk)
        self.discarded = 0
        manifest = {"format": FORMAT, "digest": digest, "architectures": self.architectures,
                    "chunk": self.chunk}
        key = "checkpoint"
        if self.directory.exists() and not self.directory.is_dir():
            raise InvalidInputError(key, expected="a directory for the chunks",
                                    found="a file", source=str(self.directory))
        try:
            self.directory.mkdir(exist_ok=True)
            names = os.listdir(self.directory)
        except OSError as exc:
            raise InvalidInputError(key, expected="a directory that can be written",
                                    found=exc.strerror or type(exc).__name__,
                                    source=str(self.directory)) from None
        ours = {n for n in names if n == MANIFEST or _CHUNK_FILE.fullmatch(n)}
        others = sorted(set(names) - ours - {n for n in names if n.startswith(".")})
        old = self._manifest() if MANIFEST in names else None
        if old is None and others:
            raise InvalidInputError(key, expected="a new directory, or one holding a sweep's "
                                    "chunks", found=f"other files ({', '.join(others[:3])})",
                                    source=str(self.directory))
        chunk_files = {int(_CHUNK_FILE.fullmatch(n)[1]) for n in ours if n != MANIFEST}
        if old != manifest:
            for index in sorted(chunk_files):
                self.path(index).unlink(missing_ok=True)
                self.discarded += 1
            chunk_files = set()
            write_output(self.directory / MANIFEST, json.dumps(manifest, indent=1) + "\n",
                         option=key)
        self.done = {i for i in chunk_files if i < self.chunks and self._readable(i)}

    def _manifest(self) -> dict | None:
        try:
            tree = json.loads((self.directory / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        return tree if isinstance(tree, dict) else None

    def path(self, index: int) -> Path:
        """The file of chunk ``index``."""
        return self.directory / f"chunk-{index:08d}.bits"

    def bounds(self, index: int) -> tuple[int, int]:
        """The architectures ``(start, stop)`` of chunk ``index``."""
        start = index * self.chunk
        return start, min(start + self.chunk, self.architectures)

    def _payload(self, index: int) -> bytes | None:
        try:
            data = self.path(index).read_bytes()
        except OSError:
            return None
        start, stop = self.bounds(index)
        head = len(_MAGIC) + 32
        payload = data[head:]
        if data[:len(_MAGIC)] != _MAGIC or len(payload) != -(-(stop - start) // 8) or \
                hashlib.sha256(payload).digest() != data[len(_MAGIC):head]:
            return None
        return payload

    def _readable(self, index: int) -> bool:
        return self._payload(index) is not None

    def load(self, index: int) -> np.ndarray:
        """The saved verdicts of chunk ``index`` (bool, the chunk's length)."""
        payload = self._payload(index)
        if payload is None:
            raise InvalidInputError("checkpoint", expected=f"a whole file for chunk {index}",
                                    found="none", source=str(self.path(index)))
        start, stop = self.bounds(index)
        bits = np.frombuffer(payload, dtype=np.uint8)
        return np.unpackbits(bits, count=stop - start).astype(bool)

    def save(self, index: int, verdicts: np.ndarray) -> None:
        """Write chunk ``index``'s verdicts atomically."""
        start, stop = self.bounds(index)
        verdicts = np.asarray(verdicts, dtype=bool)
        if verdicts.shape != (stop - start,):
            raise ValueError(f"chunk {index} has {stop - start} architectures, "
                             f"not {verdicts.shape}")
        payload = np.packbits(verdicts).tobytes()
        write_output(self.path(index), _MAGIC + hashlib.sha256(payload).digest() + payload,
                     option="checkpoint")
        self.done.add(index)

    def remove(self) -> None:
        """Delete the chunk files and the manifest, and the directory if it is then
        empty (after the results are written elsewhere)."""
        for index in sorted(self.done):
            self.path(index).unlink(missing_ok=True)
        (self.directory / MANIFEST).unlink(missing_ok=True)
        try:
            self.directory.rmdir()
        except OSError:
            pass
