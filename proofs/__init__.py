"""Executable proofs: one script per result of Furieri and Kamgarpour's paper.

Each script ``proofs/<name>.py`` has ``run(*, quick) -> ProofResult``: it checks the
paper's statement, on every case of the sizes it names, against Definition 2
computed exactly by :mod:`proofs._definition` (which shares nothing with
``qigraph.check``) and against qigraph's API.  ``python -m proofs [--quick]`` runs
them all and prints a table; ``python -m proofs.<name> [--quick]`` runs one.

Where the printed statement and the definition disagree in a way that is the
documented correction (``docs/theory.rst``, "What the paper's text misses"), the
script reports it as a finding; any other disagreement fails the script.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

__all__ = ["ProofResult", "SCRIPTS", "Tally", "main_for"]

SCRIPTS = ("lemma_binary", "theorem1", "corollary1", "lemma_encoding", "corollary2",
           "example1", "proposition1", "corollary_delays", "sparsity_invariance",
           "theorem1_time_varying", "robust_drops")
"""The proof scripts, in the paper's order, then the results qigraph adds: Corollaries D
and E (the delay classes), sparsity invariance (:mod:`qigraph.synthesis.invariance`),
Theorem 1 for time-varying plants and the reduction lemma of robust QI under lost packets
(:mod:`qigraph.drops`)."""


@dataclass(frozen=True)
class ProofResult:
    """What one proof script verified.

    Attributes
    ----------
    result : str
        The paper's result, e.g. ``"Theorem 1"``.
    statement : str
        The statement checked, in the paper's words and notation.
    verified : tuple of str
        One line per family of cases: sizes and exact counts.
    findings : tuple of str
        Where the printed text departs from the mathematics, and anything else learned.
    failures : tuple of str
        Disagreements that are not documented corrections; empty iff ``passed``.
    seconds : float
        Wall time of the run.
    """

    result: str
    statement: str
    verified: tuple[str, ...]
    findings: tuple[str, ...] = ()
    failures: tuple[str, ...] = ()
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        """True iff nothing disagreed beyond the documented corrections."""
        return not self.failures

    def __str__(self) -> str:
        lines = [f"{self.result}: {'PASSED' if self.passed else 'FAILED'} "
                 f"({self.seconds:.1f} s)", f"  statement: {self.statement}", "  verified:"]
        lines += [f"    - {v}" for v in self.verified]
        if self.findings:
            lines.append("  findings:")
            lines += [f"    - {f}" for f in self.findings]
        if self.failures:
            lines.append("  FAILURES:")
            lines += [f"    - {f}" for f in self.failures]
        return "\n".join(lines)


@dataclass
class Tally:
    """Collects the lines of a :class:`ProofResult` while a script runs.

    ``expect(condition, message)`` records a failure when ``condition`` is false and
    returns the condition, so a script reads as a list of claims.
    """

    result: str
    statement: str
    verified: list[str] = field(default_factory=list)
    findings: list[str] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    start: float = field(default_factory=time.perf_counter)

    def expect(self, condition: bool, message: str) -> bool:
        if not condition:
            self.failures.append(message)
        return bool(condition)

    def done(self) -> ProofResult:
        return ProofResult(self.result, self.statement, tuple(self.verified),
                           tuple(self.findings), tuple(self.failures),
                           time.perf_counter() - self.start)


def main_for(run) -> None:
    """The ``__main__`` of a proof script: ``run(quick=...)``, print, exit 0 or 1."""
    quick = "--quick" in sys.argv[1:]
    result = run(quick=quick)
    print(result)
    sys.exit(0 if result.passed else 1)
