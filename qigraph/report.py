r"""Results of a QI check: :class:`Violation` and :class:`QIReport`."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from .rational import format_rational

__all__ = ["Violation", "QIReport", "inequality_text", "plural", "theorem_count",
           "LIST_INEQUALITIES", "LIST_VIOLATIONS"]

LIST_INEQUALITIES = 12
"""The text report lists Theorem 1's inequalities one by one when there are this few."""

LIST_VIOLATIONS = 20
"""The text report spells out at most this many violations (JSON lists them all)."""


def plural(count: int, one: str, many: str) -> str:
    """``count`` with the noun in the right number.

    Examples
    --------
    >>> plural(1, "entry", "entries"), plural(3, "entry", "entries")
    ('1 entry', '3 entries')
    """
    return f"{count} {one if count == 1 else many}"


def inequality_text(k: int, h: int, g: int, j: int, *, time_varying: bool = False) -> str:
    """Theorem 1's inequality for ``(k, h, g, j)`` in the paper's notation; for a
    time-varying plant with :math:`\\Delta_{h,l}`, :math:`l = h - g - 1`.

    Examples
    --------
    >>> inequality_text(2, 2, 1, 0)
    'S_{2,2} Delta_1 S_{0,0} <= S_{2,0}'
    >>> inequality_text(2, 2, 1, 0, time_varying=True)
    'S_{2,2} Delta_{2,0} S_{0,0} <= S_{2,0}'
    """
    delta = f"Delta_{{{h},{h - g - 1}}}" if time_varying else f"Delta_{g}"
    return f"S_{{{k},{h}}} {delta} S_{{{h - g - 1},{j}}} <= S_{{{k},{j}}}"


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

    def pattern(self, *, time_varying: bool = False) -> str:
        """The name of the plant's pattern in the chain: ``Delta_g``, or ``Delta_{h,l}``
        for a time-varying plant."""
        return f"Delta_{{{self.h},{self.l}}}" if time_varying else f"Delta_{self.g}"

    def describe(self, *, time_varying: bool = False) -> str:
        """The signaling chain in words (the paper's interpretation of Theorem 1); the
        plant's pattern is :math:`\\Delta_{h,l}` for a ``time_varying`` plant.

        Examples
        --------
        >>> v = Violation(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)
        >>> v.pattern(), v.pattern(time_varying=True)
        ('Delta_0', 'Delta_{2,1}')
        """
        return (
            f"input {self.a} at time {self.k} knows output {self.c} at time {self.h}; "
            f"that output is moved by input {self.d} at time {self.l} "
            f"({self.pattern(time_varying=time_varying)}[{self.c}, {self.d}] = 1); "
            f"input {self.d} at time {self.l} knew output {self.b} at time {self.j}; "
            f"but input {self.a} at time {self.k} does not know output {self.b} at time {self.j}."
        )


@dataclass(frozen=True, repr=False)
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
        The number of Theorem 1's block inequalities for the structure's horizon
        (:func:`theorem_count`): the size of the question, the same
        whichever method answered.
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
    examined : int
        The method's own work, in its unit (:attr:`qigraph.methods.Method.unit`): block
        inequalities of Theorem 1 (``theorem``, ``symbolic``), block inequalities
        :math:`\\Phi_{k,j} \\le S_{k,j}` (``product``), scalar conditions
        (``elementwise``), information-plant-information paths (``graph``), reduced
        inequalities (``corollary``), sampled pairs (``sampling``).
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
    examined: int = 0
    robust: object | None = None

    def to_dict(self) -> dict:
        """The JSON object of DESIGN.md (without the ``file`` key)."""
        out = {"qi": self.qi, "method": self.method, "arithmetic": self.arithmetic,
               "inequalities": self.inequalities, "examined": self.examined,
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

    # -- reading a report: text (the CLI's), HTML (notebooks), LaTeX (papers) ----------------

    def __repr__(self) -> str:
        listed = len(self.violations)
        shown = "" if self.qi else (f", violated_entries={self.violated_entries}, "
                                    f"violations=<{listed} listed>")
        extra = f", seed={self.seed}, samples={self.samples}" if self.seed is not None else ""
        return (f"QIReport(qi={self.qi}, method={self.method!r}, arithmetic="
                f"{self.arithmetic!r}, inequalities={self.inequalities}, examined={self.examined}"
                f"{shown}{extra})")

    def __str__(self) -> str:
        return self.text()

    def text(self, *, source: str | None = None, plant=None, structure=None) -> str:
        """The report as ``qigraph check`` prints it (``str(report)`` is ``text()``).

        Parameters
        ----------
        source : str, optional
            The file, which starts the first line (as on the command line).
        plant, structure : optional
            The checked problem: with both, Theorem 1's inequalities are listed with
            their verdicts when there are at most :data:`LIST_INEQUALITIES`.

        Examples
        --------
        >>> import qigraph as qg
        >>> problem = qg.load("examples/not-qi-forgetting.toml")
        >>> report = qg.check(problem.plant, problem.structure)
        >>> print(report)  # doctest: +ELLIPSIS
        NOT QI with respect to CB: Problem 2 is not convex
          method product, exact arithmetic, 3 block inequalities Phi_{k,j} <= S_{k,j} examined
          1 violated entry of S:
            S_{2,2} Delta_0 S_{1,0} <= S_{2,0} fails at S_{2,0}[0, 2] (k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)
              input 0 at time 2 knows output 1 at time 2; ...
        """
        return _text(self, source=source, plant=plant, structure=structure)

    def _repr_html_(self) -> str:
        """The report for a notebook: the verdict, the method and the first violations."""
        import html

        lines = self.text().splitlines()
        verdict = html.escape(lines[0])
        colour = "#2ca02c" if self.qi else "#d62728"
        rows = "".join(
            f"<tr><td><code>{html.escape(v.inequality)}</code></td>"
            f"<td><code>S_{{{v.k},{v.j}}}[{v.a}, {v.b}]</code></td>"
            f"<td>{html.escape(v.describe())}</td></tr>"
            for v in self.violations[:LIST_VIOLATIONS])
        more = self.violated_entries - min(len(self.violations), LIST_VIOLATIONS)
        table = "" if self.qi else (
            "<table><tr><th>violated inequality</th><th>entry</th><th>signaling chain</th>"
            f"</tr>{rows}</table>" + (f"<p>and {plural(more, 'more violated entry', 'more violated entries')}"
                                      " (<code>report.violations</code>, "
                                      "<code>report.violated_entries</code>)</p>" if more else ""))
        details = "<br>".join(html.escape(line.strip()) for line in lines[1:2])
        return (f"<div><p><b style='color:{colour}'>{verdict}</b><br>{details}</p>"
                f"{table}</div>")

    def to_latex(self, plant, structure, *, source: str | None = None,
                 max_listed: int = 30) -> str:
        r"""Theorem 1 for a paper: the verdict, the inequalities with their verdicts and
        the blocks :math:`S_{k,j}` as ``bmatrix`` with each violated entry boxed.

        Needs ``amsmath``.  When Theorem 1 has at most ``max_listed`` inequalities they
        are all listed; otherwise their number is stated and only the violated ones the
        report names are listed (at most ``max_listed``).  The blocks shown are all the
        nonzero ones when there are at most 12 of at most 10 x 10, else the blocks of the
        listed violations (at most 6); the counts of what is left out are stated.
        Indices are 0-based, as everywhere in qigraph.

        Parameters
        ----------
        plant, structure
            The problem that was checked.
        source : str, optional
            The file, named in the opening comment.
        max_listed : int
            Inequalities listed at most.

        Examples
        --------
        >>> import qigraph as qg
        >>> problem = qg.load("examples/not-qi-forgetting.toml")
        >>> report = qg.check(problem.plant, problem.structure)
        >>> tex = report.to_latex(problem.plant, problem.structure)
        >>> print(tex.splitlines()[7])
        S_{2,2}\,\Delta_{0}\,S_{1,0} &\le S_{2,0} && \text{violated: } S_{2,0}(0,2) = 0 \\
        >>> "\\boxed{0}" in tex and tex.count("\\begin{bmatrix}") == 6
        True
        """
        return _latex(self, plant, structure, source=source, max_listed=max_listed)


def theorem_count(horizon: int) -> int:
    r"""The number of Theorem 1's block inequalities for horizon :math:`N`: the tuples
    :math:`(k, j, h, g)` with :math:`1 \le k \le N-1`, :math:`0 \le j \le k-1`,
    :math:`j+1 \le h \le k`, :math:`0 \le g \le h-j-1`, which is
    :math:`\sum_{k=1}^{N-1} k(k+1)(k+2)/6 = (N-1)N(N+1)(N+2)/24`
    (``QIReport.inequalities``).

    Examples
    --------
    >>> [theorem_count(N) for N in range(1, 6)], theorem_count(40)
    ([0, 1, 5, 15, 35], 111930)
    >>> theorem_count(10_000)
    416749995832500
    """
    N = horizon
    return (N - 1) * N * (N + 1) * (N + 2) // 24 if N >= 1 else 0


def _listed_inequalities(report, plant, structure) -> list:
    """Theorem 1's inequalities with their outcomes, when there are few and the method
    is not sampling (which reports only what its sample showed)."""
    from .plant import ARITHMETICS, Plant

    if plant is None or structure is None or not isinstance(plant, Plant) or \
            report.method == "sampling" or theorem_count(structure.horizon) > LIST_INEQUALITIES:
        return []
    from .qi import theorem_inequalities

    arithmetic = report.arithmetic if report.arithmetic in ARITHMETICS else "exact"
    return theorem_inequalities(plant, structure, arithmetic=arithmetic,
                                rtol=report.tolerance or 0.0)


def _text(report, *, source, plant, structure) -> str:
    from .methods import get_method
    from .rational import show

    verdict = "QI" if report.qi else "NOT QI"
    if report.arithmetic == "structural":
        meaning = ("for every plant with this graph, convex design is possible" if report.qi
                   else "for generic plants with this graph; exact arithmetic may still find QI")
    else:
        meaning = ("convex design is possible (Problem 2 is convex)" if report.qi
                   else "Problem 2 is not convex")
    if report.method == "sampling":
        meaning = (f"no counterexample in {plural(report.samples, 'sample', 'samples')}; "
                   f"were it not QI, that would have probability <= "
                   f"{show(report.miss_probability)} (Schwartz-Zippel)" if report.qi
                   else "a sampled L, L' in Sparse(S) has L CB L' outside it: "
                        "Problem 2 is not convex")
        verdict = "QI (probably)" if report.qi else verdict
    head = f"{source}: " if source else ""
    lines = [f"{head}{verdict} with respect to CB: {meaning}"]
    if report.seed is not None:
        lines.append(f"  seed {report.seed} (--seed {report.seed} replays it)")
    tol = f", rtol {report.tolerance:g}" if report.tolerance is not None else ""
    lines.append(f"  method {report.method}, {report.arithmetic} arithmetic{tol}, "
                 f"{plural(report.examined, *get_method(report.method).unit)} examined")
    listed = _listed_inequalities(report, plant, structure)
    if listed:
        lines.append(f"  Theorem 1's {plural(len(listed), 'inequality', 'inequalities')}:")
        lines += [f"    {q}   {'holds' if q.holds else 'VIOLATED'}" for q in listed]
    if report.witness is not None:
        w = report.witness
        lines.append(f"  witness: L with {plural(len(w.L), 'entry', 'entries')}, L' with "
                     f"{plural(len(w.Lprime), 'entry', 'entries')}; (L CB L')[{w.entry[0]}, "
                     f"{w.entry[1]}] = {show(w.value)} where S is 0 (--format json lists them)")
    for condition in report.conditions or ():
        lines.append(f"  if {condition.describe()}")
    if not report.qi:
        shown = report.violations[:LIST_VIOLATIONS]
        lines.append(f"  {plural(report.violated_entries, 'violated entry', 'violated entries')}"
                     " of S"
                     + (f"; the first {len(shown)}:" if len(shown) < report.violated_entries
                        else ":"))
        tv = getattr(plant, "time_varying", False)  # Delta_{h,l} rather than Delta_g
        for v in shown:
            lines.append(f"    {inequality_text(v.k, v.h, v.g, v.j, time_varying=tv)} fails at "
                         f"S_{{{v.k},{v.j}}}[{v.a}, {v.b}] "
                         "(" + ", ".join(f"{key}={val}" for key, val in v.to_dict().items()) + ")")
            lines.append(f"      {v.describe(time_varying=tv)}")
    if report.robust is not None:  # check(..., drops=D)
        lines.append(report.robust.describe())
    return "\n".join(lines)




def _tex_inequality(k: int, h: int, g: int, j: int) -> str:
    return rf"S_{{{k},{h}}}\,\Delta_{{{g}}}\,S_{{{h - g - 1},{j}}} &\le S_{{{k},{j}}}"


def _tex_escape(text: str) -> str:
    """``text`` safe in LaTeX's text mode."""
    table = {"\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "$": r"\$", "&": r"\&",
             "#": r"\#", "%": r"\%", "_": r"\_", "^": r"\^{}", "~": r"\~{}"}
    return "".join(table.get(ch, ch) for ch in text)


def _latex(report, plant, structure, *, source, max_listed: int) -> str:
    from . import __version__
    from .plant import as_plant, require_compatible

    if isinstance(max_listed, bool) or not isinstance(max_listed, int) or max_listed < 1:
        from .errors import InvalidInputError

        raise InvalidInputError("max_listed", expected="an integer >= 1",
                                found=repr(max_listed))
    from .symbolic import SymbolicPlant

    symbolic = isinstance(plant, SymbolicPlant)
    if not symbolic:
        plant = as_plant(plant)
        require_compatible(plant, structure)
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    total = theorem_count(N)
    named = {}  # (k, h, g, j) -> the first violated entry the report gives it
    for v in report.violations:
        named.setdefault((v.k, v.h, v.g, v.j), v)
    verdict = ("is quadratically invariant with respect to $\\mathbf{CB}$: Problem 2 is "
               "convex" if report.qi else "is not quadratically invariant with respect to "
               "$\\mathbf{CB}$: Problem 2 is not convex")
    out = [f"% qigraph {__version__}: Theorem 1 (Furieri and Kamgarpour)"
           + (f" for {source}" if source else "") + "; needs amsmath; indices from 0",
           f"$\\mathrm{{Sparse}}(\\mathbf S)$ {verdict} "
           f"({_tex_escape(report.method)} method, {_tex_escape(report.arithmetic)} "
           f"arithmetic; $N = {N}$, $m = {m}$, $p = {p}$).",
           ""]
    listed = []
    if total <= max_listed and report.method != "sampling" and not symbolic:
        from .plant import ARITHMETICS
        from .qi import theorem_inequalities

        arithmetic = report.arithmetic if report.arithmetic in ARITHMETICS else "exact"
        listed = [(q.k, q.h, q.g, q.j, q.holds) for q in theorem_inequalities(
            plant, structure, arithmetic=arithmetic, rtol=report.tolerance or 0.0)]
        out.append(f"Theorem 1's {plural(total, 'inequality', 'inequalities')}:")
    elif named:
        listed = [(*key, False) for key in sorted(named)[:max_listed]]
        shown = len(listed)
        which = (f"the {len(report.violations):,} violations listed name "
                 if len(report.violations) < report.violated_entries else "the violations name ")
        out.append(f"Theorem 1 has {total:,} block inequalities; "
                   f"{report.violated_entries:,} "
                   f"{'entry' if report.violated_entries == 1 else 'entries'} of "
                   f"$\\mathbf S$ {'is' if report.violated_entries == 1 else 'are'} "
                   f"violated; {which}{plural(len(named), 'inequality', 'inequalities')}"
                   + (f", the first {shown} of them:" if shown < len(named) else ":"))
    else:
        out.append(f"Theorem 1's {total:,} block inequalities all hold."
                   if report.qi else "The violated inequalities are not listed by the "
                   f"{_tex_escape(report.method)} method.")
    if listed:
        out.append("\\begin{align*}")
        rows = []
        for k, h, g, j, holds in listed:
            v = named.get((k, h, g, j))
            word = ("\\text{holds}" if holds else
                    f"\\text{{violated: }} S_{{{k},{j}}}({v.a},{v.b}) = 0" if v is not None else
                    "\\text{violated}")
            rows.append(f"{_tex_inequality(k, h, g, j)} && {word}")
        out.append(" \\\\\n".join(rows))
        out.append("\\end{align*}")
    blocks = structure.nonzero_blocks()
    bad = {}
    for v in report.violations:
        bad.setdefault((v.k, v.j), set()).add((v.a, v.b))
    if len(blocks) <= 12 and m <= 10 and p <= 10:
        chosen, words = sorted(set(blocks) | set(bad)), "the nonzero blocks"
    else:
        chosen = sorted(bad)[:6]
        words = (f"{plural(len(chosen), 'block', 'blocks')} with violated entries, of "
                 f"{len(blocks):,} nonzero" if chosen else "")
    if chosen:
        out.append(f"The information structure, {words}; a boxed entry is a violated one "
                   "(0 where Theorem 1 needs 1):")
        if p > 10:
            out.append(f"\\setcounter{{MaxMatrixCols}}{{{p}}}")
        cells = []
        for k, j in chosen:
            S = structure.block(k, j)
            rows = [" & ".join("\\boxed{0}" if (a, b) in bad.get((k, j), ()) else
                               str(int(S[a, b])) for b in range(p)) for a in range(m)]
            cells.append(f"S_{{{k},{j}}} = \\begin{{bmatrix}} " + " \\\\ ".join(rows)
                         + " \\end{bmatrix}")
        per = 3 if p <= 4 else 2 if p <= 7 else 1  # a line of text has room for 12 columns
        lines = [",\\quad ".join(cells[i:i + per]) for i in range(0, len(cells), per)]
        for i, line in enumerate(lines):  # one display each, so that pages can break
            out += ["\\begin{gather*}", line + ("." if i == len(lines) - 1 else ","),
                    "\\end{gather*}"]
    return "\n".join(out)
