r"""Results of a QI check: :class:`Violation` and :class:`QIReport`."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from .rational import format_rational

__all__ = ["Violation", "QIReport", "inequality_text", "plural"]


def plural(count: int, one: str, many: str) -> str:
    """``count`` with the noun in the right number.

    Examples
    --------
    >>> plural(1, "entry", "entries"), plural(3, "entry", "entries")
    ('1 entry', '3 entries')
    """
    return f"{count} {one if count == 1 else many}"


def inequality_text(k: int, h: int, g: int, j: int) -> str:
    """Theorem 1's inequality for ``(k, h, g, j)`` in the paper's notation.

    Examples
    --------
    >>> inequality_text(2, 2, 1, 0)
    'S_{2,2} Delta_1 S_{0,0} <= S_{2,0}'
    """
    return f"S_{{{k},{h}}} Delta_{g} S_{{{h - g - 1},{j}}} <= S_{{{k},{j}}}"


@dataclass(frozen=True, order=True)
class Violation:
    r"""A violated instance of Theorem 1, with the entries that violate it.

    :math:`S_{k,h}(a,c) = 1`, :math:`\Delta_g(c,d) = 1`, :math:`S_{h-g-1,j}(d,b) = 1`
    and :math:`S_{k,j}(a,b) = 0`, with :math:`1 \le k \le N-1`, :math:`0 \le j \le k-1`,
    :math:`j+1 \le h \le k` and :math:`0 \le g \le h-j-1`.  All indices are 0-based.

    Examples
    --------
    >>> v = Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)
    >>> v.entry
    (2, 0, 0, 2)
    >>> print(v.describe())
    input 0 at time 2 knows output 1 at time 2; that output is moved by input 0 at time 1 (Delta_0[1, 0] = 1); input 0 at time 1 knew output 2 at time 0; but input 0 at time 2 does not know output 2 at time 0.
    """

    k: int
    h: int
    g: int
    j: int
    a: int
    c: int
    d: int
    b: int

    @property
    def l(self) -> int:  # noqa: E743 - the paper's h - g - 1
        """Time :math:`h - g - 1` of the input that moved the output."""
        return self.h - self.g - 1

    @property
    def entry(self) -> tuple[int, int, int, int]:
        """The entry :math:`(k, j, a, b)` of :math:`S_{k,j}` that would have to be 1."""
        return (self.k, self.j, self.a, self.b)

    @property
    def inequality(self) -> str:
        """The violated inequality in the paper's notation."""
        return inequality_text(self.k, self.h, self.g, self.j)

    def to_dict(self) -> dict[str, int]:
        """The JSON object of DESIGN.md: keys k, h, g, j, a, c, d, b."""
        return {name: getattr(self, name) for name in "khgjacdb"}

    def describe(self) -> str:
        """The signaling chain in words (the paper's interpretation of Theorem 1)."""
        return (
            f"input {self.a} at time {self.k} knows output {self.c} at time {self.h}; "
            f"that output is moved by input {self.d} at time {self.l} "
            f"(Delta_{self.g}[{self.c}, {self.d}] = 1); "
            f"input {self.d} at time {self.l} knew output {self.b} at time {self.j}; "
            f"but input {self.a} at time {self.k} does not know output {self.b} at time {self.j}."
        )


@dataclass(frozen=True)
class QIReport:
    """The verdict of :func:`qigraph.check` and its evidence.

    Attributes
    ----------
    qi : bool
        Whether Sparse(S) is quadratically invariant with respect to CB.
    method : str
        The method that decided (``auto`` names the one it chose).
    arithmetic : str
        ``"exact"``, ``"structural"`` or ``"numeric"``.
    inequalities : int
        How many conditions the method examined, in the method's own unit: block
        inequalities of Theorem 1 (``theorem``), block inequalities
        :math:`\\Phi_{k,j} \\le S_{k,j}` (``product``), scalar conditions
        (``elementwise``), information-plant-information paths (``graph``), reduced
        inequalities (``corollary``), sampled pairs (``sampling``), block inequalities
        of Theorem 1 on the generic patterns (``symbolic``).
    violations : tuple of Violation
        One violation per violated entry :math:`(k, j, a, b)`, sorted by entry, at most
        ``max_violations`` of them.  Empty iff ``qi``.
    violated_entries : int
        How many entries are violated in all (may exceed ``len(violations)``).
    tolerance : float or None
        The relative tolerance of the ``numeric`` arithmetic, else None.
    seed : int or None
        ``sampling``: the seed that replays the run (``check(..., rng=seed)``).
    samples : int or None
        ``sampling``: how many pairs :math:`\\mathbf L, \\mathbf L'` were drawn.
    miss_probability : Fraction or None
        ``sampling`` without a counterexample: an upper bound on the probability of
        that outcome were Sparse(S) not QI, :math:`(2/R)^{samples}`
        (:func:`qigraph.sampling.miss_probability`); ``qi`` is then a probabilistic
        verdict.  None after a counterexample, which is certain.
    witness : qigraph.sampling.Witness or None
        ``sampling``: the counterexample :math:`\\mathbf L, \\mathbf L'`.
    conditions : tuple of qigraph.symbolic.Condition or None
        ``symbolic``: for each irreducible factor of a Markov entry, what vanishing does.
    robust : qigraph.drops.RobustQI or None
        ``check(..., drops=D)``: robust QI under lost receptions (and memory faults).
    """

    qi: bool
    method: str
    arithmetic: str
    inequalities: int
    violations: tuple[Violation, ...] = ()
    violated_entries: int = 0
    tolerance: float | None = None
    seed: int | None = None
    samples: int | None = None
    miss_probability: Fraction | None = None
    witness: object | None = None
    conditions: tuple | None = None
    robust: object | None = None

    def to_dict(self) -> dict:
        """The JSON object of DESIGN.md (without the ``file`` key)."""
        out = {"qi": self.qi, "method": self.method, "arithmetic": self.arithmetic,
               "inequalities": self.inequalities,
               "violations": [v.to_dict() for v in self.violations],
               "violated_entries": self.violated_entries}
        if self.tolerance is not None:
            out["tolerance"] = self.tolerance
        if self.seed is not None:
            out["seed"], out["samples"] = self.seed, self.samples
        if self.miss_probability is not None:
            out["miss_probability"] = format_rational(self.miss_probability)
        if self.witness is not None:
            out["witness"] = self.witness.to_dict()
        if self.conditions is not None:
            out["conditions"] = [c.to_dict() for c in self.conditions]
        if self.robust is not None:
            out.update(self.robust.to_dict())
        return out
