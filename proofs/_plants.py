"""Every small plant with entries in a finite set, grouped by Markov pattern sequence.

QI depends on a plant only through its patterns :math:`\\Delta_g`, so an exhaustive
run over plants computes each plant's patterns exactly (int64 products, checked
against overflow in :func:`proofs._definition.batched_markov_patterns`) and then works
once per distinct pattern sequence, weighting it by how many plants share it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from . import _definition as D

__all__ = ["Family", "family"]

CHUNK = 1 << 16


@dataclass(frozen=True)
class Family:
    """All plants ``(A, B, C)`` of one size with entries in ``values``.

    Attributes
    ----------
    n, m, p : int
    values : tuple of int
    plants : int
        How many plants (``len(values) ** (n*n + n*m + p*n)``).
    patterns : numpy.ndarray
        Distinct pattern sequences, ``(U, count, p, m)`` bool.
    weight : numpy.ndarray
        How many plants have each sequence, ``(U,)``.
    example : tuple of numpy.ndarray
        One plant per sequence: ``A (U, n, n)``, ``B (U, n, m)``, ``C (U, p, n)``.
    cayley_hamilton : int
        Plants for which :math:`\\Delta_v \\le \\sum_{i<n} \\Delta_i` was checked for every
        :math:`v \\in [n, count-1]`; all of them, or the claim failed.
    cancellations : int
        Plants whose exact pattern is strictly below the walk pattern
        :math:`\\mathrm{Struct}(|C||A|^g|B|)` for some :math:`g`.
    """

    n: int
    m: int
    p: int
    values: tuple[int, ...]
    plants: int
    patterns: np.ndarray
    weight: np.ndarray
    example: tuple[np.ndarray, np.ndarray, np.ndarray]
    cayley_hamilton: int
    cancellations: int

    def label(self) -> str:
        vals = "{" + ", ".join(map(str, self.values)) + "}"
        return f"{self.plants} plants (n, m, p) = ({self.n}, {self.m}, {self.p}) in {vals}"


def family(n: int, m: int, p: int, values: tuple[int, ...], count: int) -> Family:
    """Enumerate the family and its patterns :math:`\\Delta_0..\\Delta_{count-1}`."""
    shapes = [(n, n), (n, m), (p, n)]
    sizes = [a * b for a, b in shapes]
    cuts = np.cumsum([0] + sizes)
    total = len(values) ** sum(sizes)
    seen: dict[bytes, int] = {}
    patterns, weight, examples = [], [], []
    ch_ok = cancellations = 0
    it = itertools.product(values, repeat=sum(sizes))
    done = 0
    while done < total:
        block = np.array(list(itertools.islice(it, CHUNK)), dtype=np.int64)
        done += len(block)
        A, B, C = (block[:, cuts[i]:cuts[i + 1]].reshape(-1, *shapes[i]) for i in range(3))
        pat = D.batched_markov_patterns(A, B, C, count)
        walks = D.batched_markov_patterns(np.abs(A), np.abs(B), np.abs(C), count)
        cancellations += int((pat != walks).any(axis=(1, 2, 3)).sum())
        low = pat[:, :n].any(axis=1)  # sum of Delta_0..Delta_{n-1}
        ch = ~(pat[:, n:] & ~low[:, None]).any(axis=(1, 2, 3))
        ch_ok += int(ch.sum())
        keys = pat.reshape(len(pat), -1)
        for i, key in enumerate(map(bytes, np.packbits(keys, axis=1))):
            u = seen.get(key)
            if u is None:
                seen[key] = u = len(patterns)
                patterns.append(pat[i])
                weight.append(0)
                examples.append((A[i], B[i], C[i]))
            weight[u] += 1
    ex = tuple(np.array([e[i] for e in examples]) for i in range(3))
    return Family(n, m, p, tuple(values), total, np.array(patterns), np.array(weight),
                  ex, ch_ok, cancellations)
