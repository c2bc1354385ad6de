r"""Results of a QI check: :class:`Violation` and :class:`QIReport`."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Violation", "QIReport", "inequality_text"]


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
        inequalities (``corollary``).
    violations : tuple of Violation
        One violation per violated entry :math:`(k, j, a, b)`, sorted by entry, at most
        ``max_violations`` of them.  Empty iff ``qi``.
    violated_entries : int
        How many entries are violated in all (may exceed ``len(violations)``).
    tolerance : float or None
        The relative tolerance of the ``numeric`` arithmetic, else None.
    """

    qi: bool
    method: str
    arithmetic: str
    inequalities: int
    violations: tuple[Violation, ...] = ()
    violated_entries: int = 0
    tolerance: float | None = None

    def to_dict(self) -> dict:
        """The JSON object of DESIGN.md (without the ``file`` key)."""
        out = {"qi": self.qi, "method": self.method, "arithmetic": self.arithmetic,
               "inequalities": self.inequalities,
               "violations": [v.to_dict() for v in self.violations],
               "violated_entries": self.violated_entries}
        if self.tolerance is not None:
            out["tolerance"] = self.tolerance
        return out
