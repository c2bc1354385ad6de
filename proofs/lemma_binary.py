r"""Lemma 3 (the binary-matrix lemma) and the binary-matrix facts the proofs rely on.

**Lemma 3** (``le:binaries``).  Let :math:`X, Y \in \{0,1\}^{m\times n}`,
:math:`Z \in \{0,1\}^{p\times m}`, :math:`Z' \in \{0,1\}^{n\times p}`.  Then
:math:`X \le Y` implies :math:`ZX \le ZY` and :math:`XZ' \le YZ'`, with the products of
Section 2.1, :math:`XZ := \mathrm{Struct}(XZ)`.

Checked on every quadruple of binary matrices of the listed sizes, and with it the
facts the paper uses without naming them: a binary sum is below :math:`W` iff every
addend is (last step of Theorem 1's proof); the binary product is associative and
distributes over the binary sum (the expansion (14) of :math:`\mathbf S\boldsymbol\Delta
\mathbf S`); :math:`\mathrm{Struct}(XY) \le \mathrm{Struct}(X)\,\mathrm{Struct}(Y)` for
real :math:`X, Y`, with equality for nonnegative entries (the step from
:math:`CA^vB` to :math:`\sum_i \Delta_i` in the Cayley-Hamilton arguments); and
qigraph's :func:`qigraph.binary.product` and :func:`qigraph.binary.leq` agree with the
independent products of :mod:`proofs._definition`.
"""

from __future__ import annotations

import itertools

import numpy as np

from . import Tally, main_for
from . import _definition as D

__all__ = ["run"]

DIMS_QUICK = tuple(itertools.product((1, 2, 3), repeat=3))
DIMS_FULL = DIMS_QUICK + ((2, 4, 3), (3, 4, 2), (4, 2, 3), (4, 3, 2))


def _pack(X: np.ndarray) -> np.ndarray:
    """Binary matrices ``(..., r, c)`` as integers (bit ``i*c + j``)."""
    flat = X.reshape(*X.shape[:-2], -1).astype(np.int64)
    return (flat << np.arange(flat.shape[-1])).sum(axis=-1)


def _below_pairs(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(x, y)`` of every pair with :math:`X \\le Y`: ``3 ** (rows*cols)`` pairs."""
    x = np.arange(2 ** (rows * cols))
    xs, ys = np.meshgrid(x, x, indexing="ij")
    keep = (xs & ~ys) == 0
    return xs[keep], ys[keep]


def _monotone(m: int, n: int, p: int) -> tuple[int, int]:
    """Violations of Lemma 3 over every (X <= Y, Z) and (X <= Y, Z'); and the count."""
    X = D.all_binary(m, n)
    xs, ys = _below_pairs(m, n)
    Z = D.all_binary(p, m)
    Zp = D.all_binary(n, p)
    left = _pack(D.bool_product(Z[:, None], X[None]))  # (|Z|, |X|): ZX
    right = _pack(D.bool_product(X[:, None], Zp[None]))  # (|X|, |Z'|): XZ'
    bad = int(((left[:, xs] & ~left[:, ys]) != 0).sum())
    bad += int(((right[xs] & ~right[ys]) != 0).sum())
    return bad, len(xs) * (len(Z) + len(Zp))


def _sums(r: int, c: int) -> tuple[int, int]:
    """Violations of ``X1 + X2 <= W  iff  X1 <= W and X2 <= W``, over all triples."""
    v = np.arange(2 ** (r * c))
    a, b, w = np.meshgrid(v, v, v, indexing="ij")
    lhs = ((a | b) & ~w) == 0
    rhs = ((a & ~w) == 0) & ((b & ~w) == 0)
    return int((lhs != rhs).sum()), lhs.size


def _algebra(d: int) -> tuple[int, int]:
    """Violations of associativity and distributivity over all triples of d x d.

    Matrix ``t`` of :func:`proofs._definition.all_binary` packs to ``t``, so the table
    ``T[x, y]`` of packed products is also a table of indices."""
    X = D.all_binary(d, d)
    T = _pack(D.bool_product(X[:, None], X[None]))  # T[x, y] = XY
    v = np.arange(len(X))
    bad = total = 0
    for z in v:
        left = T[T[:, :, None], z][:, :, 0]  # (XY)Z over all x, y
        right = T[:, T[:, z]]  # X(YZ)
        bad += int((left != right).sum())
        total += left.size
    for y2 in v:
        lhs = T[:, v | y2]  # X(Y + Y')
        rhs = T | T[:, y2][:, None]  # XY + XY'
        bad += int((lhs != rhs).sum())
        total += lhs.size
    return bad, total


def _struct_of_real(r: int, k: int, c: int) -> tuple[int, int, int, int]:
    """Struct(XY) <= Struct(X) Struct(Y) over X, Y with entries in {-1, 0, 1}; equality
    for entries in {0, 1}.  Returns (violations, pairs, strict cases, pairs in {0,1})."""
    vals = np.array(list(itertools.product((-1, 0, 1), repeat=r * k)), dtype=np.int64)
    wals = np.array(list(itertools.product((-1, 0, 1), repeat=k * c)), dtype=np.int64)
    X, Y = vals.reshape(-1, r, k), wals.reshape(-1, k, c)
    real = np.matmul(X[:, None], Y[None]) != 0
    binary = D.bool_product((X != 0)[:, None], (Y != 0)[None])
    bad = int((real & ~binary).any(axis=(2, 3)).sum())
    strict = int((binary & ~real).any(axis=(2, 3)).sum())
    nonneg = (X >= 0).all(axis=(1, 2))[:, None] & (Y >= 0).all(axis=(1, 2))[None]
    bad += int(((real != binary).any(axis=(2, 3)) & nonneg).sum())
    return bad, real.shape[0] * real.shape[1], strict, int(nonneg.sum())


def _against_qigraph(r: int, k: int, c: int) -> tuple[int, int]:
    from qigraph import binary

    X, Y = D.all_binary(r, k), D.all_binary(k, c)
    bad = total = 0
    for x in X:
        for y in Y:
            mine = D.bool_product(x, y)
            bad += not np.array_equal(binary.product(x, y), mine)
            total += 1
    W = D.all_binary(r, c)
    for u, v in itertools.product(W, repeat=2):
        bad += binary.leq(u, v) != (not (u & ~v).any())
        total += 1
    return bad, total


def run(*, quick: bool) -> object:
    tally = Tally(
        "Lemma 3 (binary matrices)",
        "X <= Y implies ZX <= ZY and XZ' <= YZ' (X, Y m x n; Z p x m; Z' n x p; "
        "XZ := Struct(XZ))")
    cases = 0
    for m, n, p in (DIMS_QUICK if quick else DIMS_FULL):
        bad, count = _monotone(m, n, p)
        cases += count
        tally.expect(bad == 0, f"Lemma 3 fails {bad} times at (m, n, p) = {(m, n, p)}")
    dims = DIMS_QUICK if quick else DIMS_FULL
    tally.verified.append(
        f"Lemma 3 on every (X <= Y, Z) and (X <= Y, Z') for (m, n, p) in {len(dims)} sizes "
        f"(all of {{1,2,3}}^3{'' if quick else ' and four with a 4'}): {cases} cases, "
        "no violation")
    for r, c in ((2, 2), (2, 3), (3, 2)):
        bad, count = _sums(r, c)
        tally.expect(bad == 0, f"binary sum rule fails at {r}x{c}")
        tally.verified.append(f"X1 + X2 <= W iff X1 <= W and X2 <= W: all {count} triples "
                              f"of {r}x{c} binary matrices")
    for d in (2, 3):
        bad, count = _algebra(d)
        tally.expect(bad == 0, f"associativity or distributivity fails at {d}x{d}")
        tally.verified.append(f"(XY)Z = X(YZ) and X(Y + Y') = XY + XY': all {count} cases "
                              f"of {d}x{d} binary matrices")
    for r, k, c in (((2, 2, 2),) if quick else ((2, 2, 2), (2, 3, 2))):
        bad, count, strict, nonneg = _struct_of_real(r, k, c)
        tally.expect(bad == 0, f"Struct(XY) <= Struct(X)Struct(Y) fails at {(r, k, c)}")
        tally.expect(strict > 0, "no cancellation found")
        tally.verified.append(
            f"Struct(XY) <= Struct(X) Struct(Y) for all {count} pairs X ({r}x{k}), Y "
            f"({k}x{c}) with entries in {{-1,0,1}}, equality on the {nonneg} nonnegative "
            f"pairs; strict (cancellation) on {strict}")
    for r, k, c in ((2, 2, 2), (2, 3, 2), (3, 2, 3)):
        bad, count = _against_qigraph(r, k, c)
        tally.expect(bad == 0, f"qigraph.binary disagrees at {(r, k, c)}")
        tally.verified.append(f"qigraph.binary.product and leq agree with the independent "
                              f"boolean product: {count} cases at sizes {(r, k, c)}")
    tally.findings.append(
        "none: Lemma 3 holds; the one property of binary products the paper uses beyond "
        "it is Struct(XY) <= Struct(X)Struct(Y), which is where cancellation enters "
        "(the Cayley-Hamilton step gives Delta_v <= sum of Delta_i, not equality)")
    return tally.done()


if __name__ == "__main__":
    main_for(run)
