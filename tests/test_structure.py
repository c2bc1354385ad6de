"""qigraph.structure: blocks S_{k,j} and the stacked S of the paper's appendix, eq. (L)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.errors import InvalidInputError

from . import definition
from .strategies import binary_matrices, examples, structures

IS = qg.InformationStructure


@st.composite
def block_maps(draw):
    m, p, N = draw(st.integers(1, 3)), draw(st.integers(1, 3)), draw(st.integers(1, 4))
    keys = draw(st.sets(st.sampled_from([(k, j) for k in range(N) for j in range(k + 1)])))
    return {key: draw(binary_matrices(m, p)) for key in sorted(keys)}, m, p, N


@settings(max_examples=examples(60))
@given(block_maps())
def test_from_blocks_and_from_stacked_round_trip(args):
    """Stacked row k m + a, column j p + b holds S_{k,j}[a, b]; unlisted blocks, blocks
    above the diagonal and the last block row and column are zero."""
    blocks, m, p, N = args
    st_ = IS.from_blocks(blocks, horizon=N, inputs=m, outputs=p)
    S = st_.stacked()
    assert S.shape == (m * (N + 1), p * (N + 1)) and S.dtype == bool
    for k in range(N + 1):
        for j in range(N + 1):
            expected = blocks.get((k, j), np.zeros((m, p), bool))
            for a in range(m):
                for b in range(p):
                    assert S[k * m + a, j * p + b] == expected[a, b]
            assert np.array_equal(st_.block(k, j), expected)
            assert np.array_equal(st_.blocks()[k, j], expected)
    again = IS.from_stacked(S, horizon=N, inputs=m, outputs=p)
    assert again == st_ and hash(again) == hash(st_)
    assert np.array_equal(definition.stacked_s(again), S)
    nonzero = {key: v for key, v in blocks.items() if v.any()}
    got = st_.nonzero_blocks()
    assert list(got) == sorted(nonzero) and all(np.array_equal(got[k], nonzero[k]) for k in got)
    assert st_.kind == "blocks" and st_.parameters == {}
    assert IS.from_blocks(got, horizon=N, inputs=m, outputs=p) == st_


def test_views_are_read_only():
    st_ = IS.from_blocks({(0, 0): [[1]]}, horizon=2, inputs=1, outputs=1)
    for view in (st_.stacked(), st_.block(0, 0), st_.blocks()):
        with pytest.raises(ValueError):
            view[0, 0] = False


def test_blocks_accept_bools_ints_numpy_and_nested_lists():
    a = IS.from_blocks({(0, 0): [[True, False]]}, horizon=1, inputs=1, outputs=2)
    b = IS.from_blocks({(0, 0): np.array([[1, 0]])}, horizon=1, inputs=1, outputs=2)
    c = IS.from_blocks({(np.int64(0), 0): ((1, 0),)}, horizon=1, inputs=1, outputs=2)
    assert a == b == c


@pytest.mark.parametrize("blocks, horizon, message", [
    ({(0, 1): [[1]]}, 2, "blocks[(0, 1)]: expected j <= k (causality), found j = 1 > k = 0"),
    ({(2, 0): [[1]]}, 2, "blocks[(2, 0)]: expected 0 <= j <= k <= 1 (horizon 2), found"),
    ({(1, -1): [[1]]}, 2, "blocks[(1, -1)]: expected 0 <= j <= k <= 1"),
    ({(0, 0): [[2]]}, 2, "blocks[(0, 0)]: expected entries 0 or 1, found 2 at [0, 0]"),
    ({(0, 0): [[1, 0]]}, 2, "blocks[(0, 0)]: expected shape (1, 1), found shape (1, 2)"),
    ({(0,): [[1]]}, 2, "blocks[(0,)]: expected a key (k, j) of two integers"),
    ({(0, 0.0): [[1]]}, 2, "blocks[(0, 0.0)]: expected a key (k, j) of two integers"),
    ({(True, 0): [[1]]}, 2, "blocks[(True, 0)]: expected a key (k, j) of two integers"),
    ({}, 0, "horizon: expected an integer >= 1, found 0"),
    ({}, True, "horizon: expected an integer >= 1, found True"),
    ({}, 1.0, "horizon: expected an integer >= 1, found 1.0"),
])
def test_from_blocks_errors(blocks, horizon, message):
    with pytest.raises(InvalidInputError) as info:
        IS.from_blocks(blocks, horizon=horizon, inputs=1, outputs=1)
    assert str(info.value).startswith(message)


@pytest.mark.parametrize("inputs, outputs, message", [
    (0, 1, "inputs: expected an integer >= 1, found 0"),
    (1, -1, "outputs: expected an integer >= 1, found -1"),
])
def test_sizes_are_validated(inputs, outputs, message):
    with pytest.raises(InvalidInputError, match=message.replace("(", r"\(")):
        IS.from_blocks({}, horizon=1, inputs=inputs, outputs=outputs)


def test_from_stacked_rejects_noncausal_last_block_and_non_binary():
    S = np.zeros((4, 4), dtype=int)  # N = 1, m = p = 2
    S[0, 2] = 1  # block (0, 1): above the diagonal and in the last block column
    with pytest.raises(InvalidInputError,
                       match=r"S block \(0, 1\): expected zero blocks for j > k"):
        IS.from_stacked(S, horizon=1, inputs=2, outputs=2)
    S = np.zeros((4, 4), dtype=int)
    S[3, 0] = 1  # block (1, 0): the last block row
    with pytest.raises(InvalidInputError, match="S: expected zero last block row and column"):
        IS.from_stacked(S, horizon=1, inputs=2, outputs=2)
    S = np.zeros((6, 6), dtype=int)  # N = 2
    S[4, 4] = 1  # block (2, 2): last block row and column, on the diagonal
    with pytest.raises(InvalidInputError, match="zero last block row and column"):
        IS.from_stacked(S, horizon=2, inputs=2, outputs=2)
    S = np.zeros((4, 4), dtype=int)
    S[0, 0] = 3
    with pytest.raises(InvalidInputError, match="S: expected entries 0 or 1, found 3"):
        IS.from_stacked(S, horizon=1, inputs=2, outputs=2)
    with pytest.raises(InvalidInputError,
                       match=r"S: expected shape \(4, 4\), found shape \(4, 3\)"):
        IS.from_stacked(np.zeros((4, 3)), horizon=1, inputs=2, outputs=2)


def test_block_index_range():
    st_ = IS.from_blocks({(1, 0): [[1]]}, horizon=2, inputs=1, outputs=1)
    assert st_.block(2, 2).shape == (1, 1)  # the zero last block is addressable
    with pytest.raises(IndexError):
        st_.block(3, 0)
    with pytest.raises(IndexError):
        st_.block(0, -1)


def test_issubset_and_equality():
    small = IS.from_blocks({(1, 0): [[1, 0]]}, horizon=2, inputs=1, outputs=2)
    big = IS.from_blocks({(1, 0): [[1, 1]], (0, 0): [[0, 1]]}, horizon=2, inputs=1, outputs=2)
    assert small.issubset(big) and not big.issubset(small) and small.issubset(small)
    assert small != big and small != "S"
    other = IS.from_blocks({}, horizon=3, inputs=1, outputs=2)
    with pytest.raises(InvalidInputError, match="structure: expected"):
        small.issubset(other)
    assert "entries=1" in repr(small)


@settings(max_examples=examples(40))
@given(st.integers(1, 3), st.integers(1, 3), st.integers(1, 4), st.data())
def test_every_class_builds_a_causal_structure(m, p, N, data):
    """Whatever the class, S is causal (zero above the block diagonal) with a zero last
    block row and column, as the stacked L of eq. (L) requires."""
    st_ = data.draw(structures(m=m, p=p, horizon=N))
    B = st_.blocks()
    for k in range(N + 1):
        for j in range(N + 1):
            if j > k or k == N or j == N:
                assert not B[k, j].any()
