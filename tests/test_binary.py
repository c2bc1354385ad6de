"""qigraph.binary: the boolean kernel against naive loops (the paper's Section 2.1
conventions X + X' := Struct(X + X'), XZ := Struct(XZ), X <= X' entrywise)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from qigraph import binary
from qigraph.errors import InvalidInputError

from .strategies import binary_matrices, examples


def naive_product(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """(XY)(i, j) = 1 iff X(i, t) = Y(t, j) = 1 for some t, by three loops."""
    (rows, inner), cols = X.shape, Y.shape[1]
    assert Y.shape[0] == inner
    out = np.zeros((rows, cols), dtype=bool)
    for i in range(rows):
        for j in range(cols):
            out[i, j] = any(bool(X[i, t]) and bool(Y[t, j]) for t in range(inner))
    return out


needs_kernel = pytest.mark.skipif(binary._bitkernel is None,
                                  reason="the C kernel qigraph._bitkernel is not built")

shapes = st.tuples(st.integers(0, 6), st.integers(0, 6), st.integers(0, 6))


@settings(max_examples=examples(100))
@given(shapes.flatmap(lambda s: st.tuples(binary_matrices(s[0], s[1]),
                                          binary_matrices(s[1], s[2]))))
def test_product_equals_a_naive_triple_loop(pair):
    X, Y = pair
    out = binary.product(X, Y)
    assert out.dtype == bool and out.shape == (X.shape[0], Y.shape[1])
    assert np.array_equal(out, naive_product(X, Y))
    assert np.array_equal(binary.counting_product(X, Y), out)
    if binary._bitkernel is not None:
        assert np.array_equal(binary.packed_product(X, Y), out)


@needs_kernel
@pytest.mark.parametrize("shape", [(0, 5, 3), (4, 0, 3), (4, 5, 0), (1, 1, 1), (3, 7, 9),
                                   (65, 129, 63), (300, 64, 200), (513, 8, 1)])
def test_packed_kernel_on_awkward_shapes(shape):
    """Word and byte boundaries, empty dimensions, and a row count that uses threads."""
    rows, inner, cols = shape
    rng = np.random.default_rng(rows * 1000 + inner + cols)
    for density in (0.02, 0.3, 1.0):
        X = rng.random((rows, inner)) < density
        Y = rng.random((inner, cols)) < density
        # integer matmul (numpy's own loops, not BLAS) as the reference at these sizes
        expected = (X.astype(np.int64) @ Y.astype(np.int64)) > 0
        assert np.array_equal(binary.packed_product(X, Y), expected)


SHAPES = st.integers(1, 140) | st.sampled_from([1, 2, 63, 64, 65])
INNER = st.integers(0, 200) | st.sampled_from([1, 7, 9, 63, 64, 65, 127, 129])
COLUMNS = st.integers(1, 700) | st.sampled_from([1, 63, 64, 65, 511, 512, 513])
KINDS = ("random", "sparse", "dense", "causal", "upper", "banded", "empty")
TILES = st.builds(binary.Tile, st.sampled_from([1, 2, 5, 64, None]),
                  st.sampled_from([8, 16, None]))


def kernel_operand(kind: str, rows: int, cols: int, rng: np.random.Generator) -> np.ndarray:
    """A ``rows x cols`` operand of one kind; ``causal`` (lower), ``upper`` and ``banded``
    scale the diagonal to the shape, as the stacked block-triangular matrices of the
    checker (``upper`` makes rows of B zero in the first columns but not in the last, so
    that some tables are skipped in one band and built in the next)."""
    i = np.arange(rows)[:, None] * max(cols, 1) // max(rows, 1)
    t = np.arange(cols)[None, :]
    if kind == "dense":
        return np.ones((rows, cols), bool)
    if kind == "empty":
        return np.zeros((rows, cols), bool)
    density = {"random": rng.choice([0.05, 0.3, 0.7]), "sparse": 0.01}.get(kind, 0.6)
    X = rng.random((rows, cols)) < density
    if kind == "causal":
        X &= t <= i
    elif kind == "upper":
        X &= t >= i
    elif kind == "banded":
        X &= np.abs(t - i) <= 9
    return X


@needs_kernel
@settings(max_examples=examples(150))
@given(SHAPES, INNER, COLUMNS, st.sampled_from(KINDS), st.sampled_from(KINDS), TILES,
       st.integers(0, 2**32 - 1))
@example(64, 200, 700, "dense", "upper", binary.Tile(64, 8), 0)  # tables skipped, then stale
def test_tiled_kernel_equals_the_counting_product(rows, inner, cols, left, right, tile, seed):
    """Every tile, on random, sparse, dense, triangular, banded and empty operands of odd
    sizes (one row, 63/64/65 columns, inner dimensions off multiples of 8 and 64), gives
    the float32 count product, with the padding bits of the result zero."""
    rng = np.random.default_rng(seed)
    X, Y = kernel_operand(left, rows, inner, rng), kernel_operand(right, inner, cols, rng)
    P = binary.or_product(binary.Packed.of(X), binary.Packed.of(Y), tile=tile)
    assert P.columns == cols and P.words.shape == (rows, -(-cols // 64))
    assert np.array_equal(P.unpack(), binary.counting_product(X, Y))
    assert np.array_equal(P.words, binary.pack(P.unpack()))  # zero padding


@needs_kernel
def test_kernel_overwrites_its_output_and_ignores_bits_past_the_inner_dimension():
    """or_product hands the C kernel an uninitialised output: every word must be written,
    and A's bits at or past `inner` (never set by pack) must not select rows of B."""
    rng = np.random.default_rng(3)
    X, Y = rng.random((70, 100)) < 0.2, rng.random((100, 130)) < 0.2
    A, B = binary.pack(X), binary.pack(Y)
    A[:, 1] |= np.uint64(1) << np.uint64(63)  # inner bit 127, past the 100 columns
    for tile_rows, band in ((8, 8), (70, 16), (1000, 1000)):
        out = np.full((70, B.shape[1]), np.uint64(2**64 - 1))
        binary._bitkernel.or_product(A, B, out, 70, 100, A.shape[1], B.shape[1], tile_rows, band)
        assert np.array_equal(binary.unpack(out, 130), binary.counting_product(X, Y))


@needs_kernel
@pytest.mark.parametrize("args, message", [
    ((5, 0, 8), "tile_rows >= 1"), ((5, 5, 12), "band a positive multiple of 8"),
    ((5, 5, 0), "band a positive multiple of 8"), ((1, 5, 8), "inconsistent sizes"),
])
def test_kernel_rejects_bad_sizes(args, message):
    wa, tile_rows, band = args
    A = np.zeros((4, 5), np.uint64)
    with pytest.raises(ValueError, match=message):
        binary._bitkernel.or_product(A, np.zeros((100, 2), np.uint64), np.zeros((4, 2), np.uint64),
                                     4, 100, wa, 2, tile_rows, band)


@pytest.mark.parametrize("kwargs, message", [
    ({"rows": 0, "words": 8}, "tile.rows: expected None or an integer >= 1, found 0"),
    ({"rows": True, "words": 8}, "tile.rows: expected None or an integer >= 1, found True"),
    ({"rows": 8, "words": 4}, "tile.words: expected None or a positive multiple of 8, found 4"),
    ({"rows": 8, "words": 8.0}, "tile.words: expected None or a positive multiple of 8, found 8.0"),
])
def test_tile_errors_name_key_expected_and_found(kwargs, message):
    with pytest.raises(InvalidInputError) as info:
        binary.Tile(**kwargs)
    assert str(info.value) == message


def test_or_product_rejects_a_tile_that_is_not_a_tile():
    I = binary.Packed.of(np.eye(2, dtype=bool))  # noqa: E741
    with pytest.raises(InvalidInputError, match="tile: expected a qigraph.binary.Tile"):
        binary.or_product(I, I, tile=(8, 8))


def test_or_product_without_the_kernel_is_the_same(monkeypatch):
    """Packed operands, and the BLAS fallback of or_product when no kernel was built."""
    rng = np.random.default_rng(7)
    X, Y = rng.random((300, 130)) < 0.2, rng.random((130, 77)) < 0.2
    expected = (X.astype(np.int64) @ Y.astype(np.int64)) > 0
    A, B = binary.Packed.of(X), binary.Packed.of(Y)
    results = [binary.or_product(A, B), binary.or_product(A, B, tile=binary.Tile(16, 8))]
    monkeypatch.setattr(binary, "_bitkernel", None)
    results.append(binary.or_product(A, B))
    results.append(binary.or_product(A, B, tile=binary.Tile(16, 8)))
    for P in results:
        assert P.columns == 77 and np.array_equal(P.unpack(), expected)
        assert P.count() == int(expected.sum())
        assert np.array_equal(P.column(5), expected[:, 5])
        assert np.array_equal(P.row(299), expected[299])
        assert np.array_equal(P.excess(binary.Packed.of(np.zeros_like(expected))).unpack(),
                              expected)


@given(arrays(bool, st.tuples(st.integers(0, 5), st.integers(0, 200))))
def test_pack_round_trip(X):
    P = binary.pack(X)
    assert P.dtype == np.uint64 and P.shape == (X.shape[0], -(-X.shape[1] // 64))
    assert np.array_equal(binary.unpack(P, X.shape[1]), X)


def test_product_is_exact_when_the_inner_dimension_is_chunked(monkeypatch):
    """The chunked path (inner dimension above EXACT_CHUNK) gives the same product."""
    rng = np.random.default_rng(0)
    X = rng.random((5, 11)) < 0.3
    Y = rng.random((11, 4)) < 0.3
    expected = naive_product(X, Y)
    monkeypatch.setattr(binary, "EXACT_CHUNK", 3)
    assert np.array_equal(binary.counting_product(X, Y), expected)


def test_product_counts_do_not_overflow_into_false_positives():
    """A long inner dimension of ones stays exactly true and zeros stay false."""
    X = np.ones((2, 5000), dtype=bool)
    Y = np.zeros((5000, 3), dtype=bool)
    Y[4999, 0] = True
    assert binary.product(X, Y).astype(int).tolist() == [[1, 0, 0], [1, 0, 0]]


def test_product_accepts_nested_lists_of_bools():
    assert binary.product([[True, False]], [[False], [True]]).tolist() == [[False]]


@settings(max_examples=examples(60))
@given(st.integers(1, 5).flatmap(lambda n: binary_matrices(n, n)), st.integers(0, 9))
def test_power_is_repeated_product_with_identity_at_zero(Z, r):
    expected = np.eye(Z.shape[0], dtype=bool)
    for _ in range(r):
        expected = naive_product(expected, Z)
    assert np.array_equal(binary.power(Z, r), expected)


def test_power_zero_is_identity_even_for_the_zero_matrix():
    assert np.array_equal(binary.power(np.zeros((3, 3), bool), 0), np.eye(3, dtype=bool))
    assert not binary.power(np.zeros((3, 3), bool), 1).any()


@settings(max_examples=examples(60))
@given(st.tuples(st.integers(1, 5), st.integers(1, 5)).flatmap(
    lambda s: st.tuples(binary_matrices(*s), binary_matrices(*s))))
def test_excess_leq_and_add(pair):
    X, Y = pair
    ex = binary.excess(X, Y)
    for i in range(X.shape[0]):
        for j in range(X.shape[1]):
            assert ex[i, j] == (X[i, j] and not Y[i, j])
    assert binary.leq(X, Y) == all(X[i, j] <= Y[i, j] for i in range(X.shape[0])
                                   for j in range(X.shape[1]))
    assert binary.leq(X, X) and binary.leq(X, binary.add([X, Y]))
    assert np.array_equal(binary.add([X, Y]), X | Y)


def test_chain_and_struct():
    S = np.array([[1, 0], [0, 1]], bool)
    D = np.array([[0, 1], [0, 0]], bool)
    assert binary.chain(S, D, S).astype(int).tolist() == [[0, 1], [0, 0]]
    assert binary.struct([[0, -3], [0.5, 0]]).tolist() == [[False, True], [True, False]]
    assert np.array_equal(binary.identity(2), np.eye(2, dtype=bool))


def test_as_binary_accepts_bools_ints_and_float_zeros_and_ones_and_copies():
    src = np.array([[True, False]])
    out = binary.as_binary(src)
    assert out.dtype == bool and out is not src
    assert binary.as_binary([[0, 1]]).tolist() == [[False, True]]
    assert binary.as_binary(np.array([[1.0, 0.0]])).tolist() == [[True, False]]


@pytest.mark.parametrize("value, shape, message", [
    ([[0, 2]], None, "S: expected entries 0 or 1, found 2 at [0, 1]"),
    ([[0, -1]], None, "S: expected entries 0 or 1, found -1 at [0, 1]"),
    ([[0.5]], None, "S: expected entries 0 or 1, found 0.5 at [0, 0]"),
    ([[1, 0], [1]], None, "S: expected a rectangular matrix, found ragged rows"),
    ([1, 0], None, "S: expected a 2-D matrix of 0/1, found a 1-D array"),
    ([[[1]]], None, "S: expected a 2-D matrix of 0/1, found a 3-D array"),
    ([["1", "0"]], None, "S: expected entries 0 or 1, found dtype <U1"),
    ([[None]], None, "S: expected a 2-D matrix of 0/1, found non-numeric or ragged entries"),
    ([[1, 0]], (2, 2), "S: expected shape (2, 2), found shape (1, 2)"),
])
def test_as_binary_errors_name_key_expected_and_found(value, shape, message):
    with pytest.raises(InvalidInputError) as info:
        binary.as_binary(value, key="S", shape=shape)
    assert str(info.value) == message
    assert info.value.key == "S"


@pytest.mark.skipif(not os.environ.get("CI"), reason="only CI promises a compiler")
def test_the_c_kernel_is_built_in_ci():
    """setup.py makes the kernel optional; CI installs with a compiler, so a silent build
    failure there would leave the kernel untested: fail instead."""
    assert binary._bitkernel is not None
