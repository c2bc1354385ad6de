"""The executable proofs (``proofs/``) in their quick profile, and the runner's contract.

Each script checks one result of the paper exhaustively on small sizes against an
independent Definition 2; here each must pass, and say what it verified.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import proofs
from proofs import ProofResult
from proofs import __main__ as runner
from proofs import _definition as D
from proofs.theorem1 import chain_plant


@pytest.mark.parametrize("name", proofs.SCRIPTS)
def test_proof_script_passes_in_quick_mode(name):
    result = importlib.import_module(f"proofs.{name}").run(quick=True)
    assert isinstance(result, ProofResult)
    assert result.passed, str(result)
    assert result.verified and result.statement
    assert str(result).startswith(f"{result.result}: PASSED")


def test_runner_exits_nonzero_when_a_script_fails(monkeypatch, capsys):
    failing = ProofResult("Example 1", "s", ("v",), failures=("it broke",))
    monkeypatch.setattr(importlib.import_module("proofs.example1"), "run",
                        lambda *, quick: failing)
    assert runner.main(["--quick", "example1"]) == 1
    out = capsys.readouterr().out
    assert "it broke" in out and "FAILED" in out and "0 of 1 passed" in out


def test_runner_table_lists_each_script(capsys):
    assert runner.main(["--quick", "example1", "lemma_encoding"]) == 0
    out = capsys.readouterr().out
    assert "proofs/example1.py" in out and "proofs/lemma_encoding.py" in out
    assert "2 of 2 passed (quick profile" in out


def test_runner_rejects_unknown_names(capsys):
    with pytest.raises(SystemExit) as exc:
        runner.main(["nonsense"])
    assert exc.value.code == 2


def test_independent_definition_on_the_documented_horizon_counterexample():
    # docs/theory.rst: n = 2, A = [[0, 0], [1, 0]], B = C = I, S = I: QI for N = 2, not N = 3
    A, I2 = [[0, 0], [1, 0]], np.eye(2, dtype=int)
    for N, qi in ((2, True), (3, False)):
        S = D.stacked_s({(k, j): np.eye(2, dtype=bool) for k in range(N) for j in range(k + 1)},
                        N, 2, 2)
        delta = D.stacked_delta(np.array(D.markov_patterns(A, I2, I2, N)), N)
        assert bool(D.is_qi(S, delta)) is qi


def test_chain_plant_realizes_every_pattern_sequence():
    for seq in (np.zeros((2, 2, 1), bool), np.array([[[1], [0]], [[1], [1]]], bool)):
        A, B, C = chain_plant(seq)
        got = D.markov_patterns(A, B, C, len(seq) + 2)
        assert all((g == s).all() for g, s in zip(got, seq, strict=False))
        assert not any(g.any() for g in got[len(seq):])


def test_exact_inverse_and_cancellation():
    from fractions import Fraction

    M = [[Fraction(2), Fraction(1)], [Fraction(1), Fraction(1)]]
    assert D.matmul(M, D.inverse(M)) == D.identity(2)
    with pytest.raises(ZeroDivisionError):
        D.inverse([[Fraction(1), Fraction(1)], [Fraction(1), Fraction(1)]])
    # C A^0 B = 1 - 1 = 0: exact arithmetic sees the cancellation
    assert not D.markov_patterns([[1, 0], [0, 1]], [[1], [-1]], [[1, 1]], 1)[0].any()
