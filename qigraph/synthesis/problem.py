r"""The paper's Problem 2 as a cvxpy program, solved and mapped back to :math:`(\mathbf L,
\mathbf g)`.

.. math::

    \min_{\mathbf Q, \mathbf v}\ J(x_0, \mathbf v) \quad \text{s.t.} \quad
    F \mathbf v + \max_{\mathbf w \in \mathcal W^{N}} (F \mathbf Q \mathbf P + G)\mathbf w
    \le c, \qquad \mathbf Q \in \mathrm{Sparse}(\mathbf S).

When :math:`\mathrm{Sparse}(\mathbf S)` is QI with respect to :math:`\mathbf{CB}`, the
constraint :math:`\mathbf Q \in -h(\mathcal S, \mathbf{CB})` is exactly
:math:`\mathbf Q \in \mathrm{Sparse}(\mathbf S)` (the paper's Lemma 1 and Theorem 1), so
the program is convex; :func:`solve` checks QI first, exactly.  For a structure that is
not QI it solves, on request, in the QI closure (a lower bound), in a maximal QI
sub-structure, or in the sparsity-invariance restriction
(:mod:`~qigraph.synthesis.invariance`), the last two feasible controllers in the
structure.

The program is built by :mod:`~qigraph.synthesis.formulation` as a few sparse matrices
over one variable vector (cvxpy then only copies them): no product of stacked matrices
is formed.  With ``[control.cost] covariance`` the objective is the expected cost.

After the solve, nothing the solver says is taken on trust: the controller
:math:`(\mathbf L, \mathbf g)` is simulated on the plant (:mod:`~qigraph.synthesis.simulate`),
its distance from :math:`\mathrm{Sparse}(\mathbf S)` is measured, and only a solve with
status ``optimal`` whose closed-loop check passes is called the optimum
(:attr:`Synthesis.verified`).
"""

from __future__ import annotations

import numbers
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError, QIGraphError
from ..limits import MAX_SAMPLES
from . import maps
from .control import show
from .disturbance import polytope_vertices
from .simulate import (
    CostReport,
    SlackReport,
    expected_cost,
    resolve_rng,
    row_label,
    sampled_cost,
    worst_slack,
)
from .stacked import Stacked

__all__ = ["solve", "build", "robust_slack", "Program", "Synthesis", "NotQIError", "InfeasibleRow",
           "RELAXATIONS", "RESTRICTIONS", "SPARSITY_TOL", "FEASIBILITY_TOL", "DISPLAY_TOL",
           "DEFAULT_SOLVER", "TIME_LIMIT_OPTIONS", "ROWS", "ROW_GENERATION_ROWS",
           "ROW_GENERATION_ROUNDS", "NEAR"]

ROWS = ("auto", "all", "generate")
"""How :func:`solve` chooses the robust rows of its program: ``"all"`` at once,
``"generate"`` by row generation, ``"auto"`` by generation above
:data:`ROW_GENERATION_ROWS` rows."""

DEFAULT_SOLVER = "CLARABEL"
"""The cvxpy solver used unless another is named."""

SPARSITY_TOL = 1e-6
r"""Relative tolerance of :math:`\mathbf L \in \mathrm{Sparse}(\mathbf S)`: the largest
:math:`|\mathbf L|` outside :math:`\mathbf S` (floating-point residue of the map
:math:`\mathbf Q \mapsto \mathbf L`) must be at most this times :math:`\max(1, \max
|\mathbf L|)`."""

FEASIBILITY_TOL = 1e-6
r"""A constraint counts as holding in closed loop when its worst simulated slack is at
least :math:`-` this; and a row counts as unable to hold when the least total violation
(the elastic program of an infeasible problem) leaves it violated by more than this times
:math:`\max(1, |c_i|)`."""

DISPLAY_TOL = 1e-9
r"""In printed controllers, an entry of magnitude at most this times :math:`\max(1,
\max|\mathbf L|)` is shown as 0 (solver residue); the arrays keep the values."""

RELAXATIONS = ("closure",)
"""What :func:`solve` may relax a structure that is not QI to: its QI closure (a lower
bound on the cost, a controller that may use more information)."""

RESTRICTIONS = ("subset", "sparsity-invariance")
"""What :func:`solve` may restrict a structure that is not QI to: a maximal QI
sub-structure, or the sparsity-invariance restriction; both give feasible controllers
in the structure, possibly suboptimal."""

TIME_LIMIT_OPTIONS = {"CLARABEL": "time_limit", "SCS": "time_limit_secs",
                      "OSQP": "time_limit", "HIGHS": "time_limit"}
"""The option through which each solver takes a time limit in seconds."""

ROW_GENERATION_ROWS = 400
r"""Problems with more robust rows (:math:`Ns + r`) than this are solved by row
generation (:func:`solve`, ``rows="generate"``): the rows whose constraint can be near
active first, the others added when the solution violates them."""

ROW_GENERATION_ROUNDS = 4
"""Rounds of row generation before the program with every row is solved instead."""

NEAR = 0.2
r"""A row enters row generation's first program when its disturbance-free slack, less
the part of its support that no controller can change, is below this times
:math:`\max(1, |b_i|)` (its own bound); after a round, a row left out enters when its
worst-case slack at the solution is below a fifth of that."""


class NotQIError(QIGraphError, ValueError):
    """The structure is not QI, so Problem 2 is not convex; carries the QI report.

    Attributes
    ----------
    report : qigraph.QIReport
    """

    def __init__(self, report):
        self.report = report
        v = report.violations[0]
        super().__init__(
            f"the structure is not QI with respect to CB, so Problem 2 is not convex: "
            f"{v.inequality} fails at S_{{{v.k},{v.j}}}[{v.a}, {v.b}]: {v.describe()}")


@dataclass(frozen=True)
class InfeasibleRow:
    """A constraint row that cannot hold: its violation in the least-violation program.

    Attributes
    ----------
    row : int
        Stacked row of :math:`F \\mathbf v + \\max(\\dots) \\le c`.
    label : str
        The row in words (``"row 1 of U x_2 + V u_2 <= b"``).
    violation : float
        By how much it is violated at best (in the elastic program's optimum).
    """

    row: int
    label: str
    violation: float

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"row": self.row, "label": self.label, "violation": self.violation}


@dataclass(frozen=True, eq=False)
class Program:
    """Problem 2 built in cvxpy, before it is solved.

    Attributes
    ----------
    problem : cvxpy.Problem
    z : cvxpy.Variable
        The one variable vector (:class:`~qigraph.synthesis.formulation.Formulation`).
    formulation : qigraph.synthesis.formulation.Formulation
    stacked : Stacked
    build_seconds : float
    """

    problem: object
    z: object
    formulation: object
    stacked: Stacked
    build_seconds: float = 0.0

    @property
    def variables(self) -> int:
        """Scalar variables of the program (responses and supports included)."""
        return self.formulation.size

    def Q(self) -> np.ndarray:
        """The stacked :math:`\\mathbf Q` at the solution."""
        return self.formulation.Q(self.z.value)

    def v_stacked(self) -> np.ndarray:
        """The stacked :math:`\\mathbf v` at the solution (with its zero last block)."""
        m = self.stacked.plant.m
        return np.concatenate([self.z.value[self.formulation.segments["v"]], np.zeros(m)])

    def excess(self) -> np.ndarray | None:
        """The elastic program's violations per robust row, or None."""
        where = self.formulation.segments.get("excess")
        return None if where is None or self.z.value is None else self.z.value[where]


def build(plant, structure, control, *, objective: Callable | None = None,
          elastic: bool = False, stacked: Stacked | None = None,
          restriction: np.ndarray | None = None, explicit: bool = False,
          rows: np.ndarray | None = None) -> Program:
    r"""Build Problem 2 for a structure (QI or not: :func:`solve` checks, this does not).

    Parameters
    ----------
    plant : qigraph.Plant
    structure : qigraph.InformationStructure
    control : qigraph.Control
    objective : callable, optional
        ``objective(x, u)`` returns a convex scalar cvxpy expression of the
        disturbance-free states ``x`` (stacked, length :math:`n(N+1)`) and inputs ``u``
        (length :math:`mN`); default the quadratic cost of ``control`` (its expectation
        when ``control.covariance`` is set, which ``objective`` cannot be combined with).
    elastic : bool
        Minimize the total violation :math:`\sum_i t_i` of
        :math:`F\mathbf v + \max(\dots) \le c + t`, :math:`t \ge 0`, instead (to name the
        rows of an infeasible problem).
    stacked : Stacked, optional
        Reuse the stacked matrices.
    restriction : numpy.ndarray of bool, optional
        :math:`R`: also require :math:`\mathbf{CB}\,\mathbf Q \in \mathrm{Sparse}(R)`
        (:mod:`~qigraph.synthesis.invariance`).
    explicit : bool
        Every free entry of :math:`\mathbf Q` a variable
        (:func:`~qigraph.synthesis.formulation.formulate`).
    rows : numpy.ndarray of bool, optional
        Only these robust rows (row generation); by default all.

    Returns
    -------
    Program
    """
    import cvxpy as cp

    from .formulation import formulate

    start = time.perf_counter()
    _require_float_range(plant)
    N = structure.horizon
    st = Stacked(plant, control, horizon=N) if stacked is None else stacked
    st.numeric("F")  # refuses powers of A beyond floating point before anything is built
    if objective is not None and control.covariance is not None:
        raise InvalidInputError("objective", expected="no objective with a covariance (the "
                                "expected cost is the quadratic cost's)",
                                found="both an objective and control.cost.covariance")
    pair = None if restriction is None else (np.asarray(restriction, dtype=bool), st.CB)
    f = formulate(plant, control, structure.stacked(), horizon=N,
                  covariance=control.covariance, restriction=pair, elastic=elastic,
                  explicit=explicit, rows=rows)
    z = cp.Variable(f.size, name="z")
    constraints = []
    if f.A_eq.shape[0]:
        constraints.append(f.A_eq @ z == f.b_eq)
    if f.A_in.shape[0]:
        constraints.append(f.A_in @ z <= f.b_in)
    if f.cones is not None:
        heads, X = f.cones
        constraints.append(cp.SOC(z[heads], cp.reshape(X @ z, (heads.size, plant.nw),
                                                         order="C"), axis=1))
    if elastic:
        goal = cp.sum(z[f.segments["excess"]])
    elif objective is not None:
        xs, vs = f.segments["xbar"], f.segments["v"]
        x = cp.hstack([cp.Constant(control.x0.astype(float)), z[xs]])
        goal = _user_objective(objective, x, z[vs])
    else:
        goal = cp.quad_form(z, f.P, assume_PSD=True) + f.constant
    problem = cp.Problem(cp.Minimize(goal), constraints)
    return Program(problem=problem, z=z, formulation=f, stacked=st,
                   build_seconds=time.perf_counter() - start)


def _require_float_range(plant) -> None:
    """Every number of the plant as a float, the solver's arithmetic (the file is
    exact, so ``1e400`` is a valid number that no float holds); ``[control]`` is checked
    when it is read."""
    for key in "ABCDH":
        for index, x in np.ndenumerate(getattr(plant, key)):
            try:
                float(x)
            except OverflowError:
                where = "".join(f"[{i}]" for i in index)
                raise InvalidInputError(f"plant.{key}{where}", expected="a number within "
                                        "floating-point range (|x| <= 1.8e308) for the solver",
                                        found=show(x)) from None


def _user_objective(objective, x, v):
    if not callable(objective):
        raise InvalidInputError("objective", expected="None or a callable objective(x, u)",
                                found=type(objective).__name__)
    try:
        goal = objective(x, v)
    except Exception as exc:  # noqa: BLE001 - the user's code; say what went wrong
        raise InvalidInputError("objective", expected="a callable objective(x, u) returning "
                                "a cvxpy expression", found=f"{type(exc).__name__}: {exc}"
                                ) from None
    if not hasattr(goal, "is_convex") or goal.size != 1 or not goal.is_convex():
        raise InvalidInputError("objective", expected="a convex scalar cvxpy expression",
                                found=repr(goal)[:80])
    return goal


@dataclass(frozen=True, eq=False)
class Synthesis:
    r"""The outcome of :func:`solve`.

    Attributes
    ----------
    status : str
        cvxpy's status: ``"optimal"``, ``"optimal_inaccurate"``, ``"infeasible"``,
        ``"user_limit"``, ...; ``"solver_error"`` when the solver failed.
    verified : bool
        The honest verdict: status ``"optimal"``, :math:`\mathbf L` within
        :data:`SPARSITY_TOL` of its structure, and every constraint holding within
        :data:`FEASIBILITY_TOL` both in the worst case computed from the stacked matrices
        (``margin``) and in the simulated closed loop (``slack``).  Only then is ``cost``
        the optimum (of the structure solved in).
    cost : float or None
        The programmed optimal value: :math:`J` on the disturbance-free trajectory, or
        :math:`\mathbb E[J]` with a covariance (a lower bound on the structure's when
        ``relaxation`` is ``"closure"``).
    nominal_cost : float or None
        :math:`J` of the disturbance-free closed loop of :math:`(\mathbf L, \mathbf g)`,
        simulated.
    expected : CostReport or None
        With a covariance: :math:`\mathbb E[J]` of the returned :math:`(\mathbf L,
        \mathbf g)` from its simulated impulse responses, and the sampled mean.
    L, g, Q, v : numpy.ndarray or None
        Stacked controllers: :math:`\mathbf L` ``(m(N+1), p(N+1))`` with exact zeros
        outside the structure, :math:`\mathbf g` ``(m(N+1),)``; and :math:`(\mathbf Q,
        \mathbf v)`.  None unless the solver returned a point.
    problem : qigraph.Problem
        What was solved (the given structure in ``problem.structure``).
    structure : qigraph.InformationStructure
        The structure :math:`\mathbf L` lies in: the given one, its closure, or a
        sub-structure.
    relaxation : str or None
        None or ``"closure"``.
    restriction : str or None
        None, ``"subset"`` or ``"sparsity-invariance"``.
    note : str or None
        Why a requested relaxation or restriction was not used (the structure is QI).
    margin : float or None
        :math:`\min_i (c - F\mathbf v - \max_{\mathbf w}(F\mathbf Q\mathbf P + G)\mathbf w)_i`
        at the solution, from the stacked matrices (about 0 on an active row).
    sparsity_residual : float or None
        :math:`\max |\mathbf L|` outside the structure before those entries are zeroed.
    sparsity_tolerance : float
        :data:`SPARSITY_TOL`.
    sparsity_ok : bool or None
        ``sparsity_residual <= sparsity_tolerance * max(1, max|L|)``.
    slack : SlackReport or None
        The closed loop's worst slack, simulated on the plant with the returned
        :math:`(\mathbf L, \mathbf g)`.
    infeasible : tuple of InfeasibleRow
        When infeasible: the rows that cannot hold together.
    warnings : tuple of str
        What the solver or cvxpy warned about during the solve.
    solver : str
    solver_message : str or None
        Why the solver failed (cvxpy's ``SolverError``), else None.
    time_limit : float or None
        The time limit given, in seconds.
    time_limit_reached : bool
    build_seconds, solve_seconds, check_seconds : float
        Summed over the rounds of row generation.
    rounds : int
        Programs solved (more than one with row generation).
    variables : int
        Scalar variables of the program.
    counts : dict
        Sizes of the program (:attr:`~qigraph.synthesis.formulation.Formulation.counts`).
    """

    status: str
    cost: float | None
    L: np.ndarray | None
    g: np.ndarray | None
    Q: np.ndarray | None
    v: np.ndarray | None
    problem: object
    structure: object
    relaxation: str | None = None
    restriction: str | None = None
    note: str | None = None
    verified: bool = False
    nominal_cost: float | None = None
    expected: CostReport | None = None
    margin: float | None = None
    sparsity_residual: float | None = None
    sparsity_tolerance: float = SPARSITY_TOL
    sparsity_ok: bool | None = None
    slack: SlackReport | None = None
    infeasible: tuple = field(default=())
    warnings: tuple = field(default=())
    solver: str = DEFAULT_SOLVER
    solver_message: str | None = None
    time_limit: float | None = None
    time_limit_reached: bool = False
    build_seconds: float = 0.0
    solve_seconds: float = 0.0
    check_seconds: float = 0.0
    rounds: int = 1
    variables: int = 0
    counts: dict = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        """Whether the solver returned a controller (verified or not: see
        :attr:`verified`)."""
        return self.L is not None

    @property
    def horizon(self) -> int:
        return self.structure.horizon

    def L_block(self, k: int, j: int) -> np.ndarray:
        r"""The gain :math:`L_{k,j}` (``m x p``) of :math:`u_k = \sum_{j \le k} L_{k,j}
        y_j + g_k`.

        Raises
        ------
        InvalidInputError
            Without a controller, or for indices outside :math:`0 \le j \le k < N`.
        """
        if self.L is None:
            raise InvalidInputError("L", expected="a solved synthesis", found=self.status)
        N, m, p = self.horizon, self.problem.plant.m, self.problem.plant.p
        for name, value in (("k", k), ("j", j)):
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise InvalidInputError(name, expected="an integer", found=repr(value)[:40])
        if not 0 <= j <= k < N:
            raise InvalidInputError("(k, j)", expected=f"0 <= j <= k < N = {N}",
                                    found=f"({k}, {j})")
        out = self.L[k * m:(k + 1) * m, j * p:(j + 1) * p].copy()
        out.flags.writeable = False
        return out

    def summary(self, *, source: str | None = None) -> str:
        """The report of ``qigraph solve`` (text), headed by ``source`` (a file name)."""
        from .text import summary

        return summary(self, source=source)

    def __str__(self) -> str:
        return self.summary()

    def __repr__(self) -> str:
        cost = "None" if self.cost is None else f"{self.cost:.6g}"
        how = self.relaxation or self.restriction
        return (f"Synthesis(status={self.status!r}, verified={self.verified}, cost={cost}, "
                f"horizon={self.horizon}" + (f", {how}" if how else "") + ")")

    def to_dict(self) -> dict:
        """The JSON object of ``qigraph solve --format json`` (DESIGN.md)."""
        lists = lambda X: None if X is None else X.tolist()  # noqa: E731
        out = {"status": self.status, "verified": self.verified, "cost": self.cost,
               "nominal_cost": self.nominal_cost, "L": lists(self.L), "g": lists(self.g),
               "Q": lists(self.Q), "v": lists(self.v), "relaxation": self.relaxation,
               "restriction": self.restriction, "note": self.note, "margin": self.margin,
               "sparsity_residual": self.sparsity_residual,
               "sparsity_tolerance": self.sparsity_tolerance, "sparsity_ok": self.sparsity_ok,
               "solver": self.solver, "solver_message": self.solver_message,
               "warnings": list(self.warnings), "time_limit": self.time_limit,
               "time_limit_reached": self.time_limit_reached,
               "build_seconds": self.build_seconds, "solve_seconds": self.solve_seconds,
               "check_seconds": self.check_seconds, "rounds": self.rounds,
               "variables": self.variables,
               "counts": dict(self.counts),
               "infeasible": [r.to_dict() for r in self.infeasible]}
        out.update(self.slack.to_dict() if self.slack else
                   {"worst_slack": None, "worst_row": None, "samples": 0, "vertices": 0,
                    "seed": None})
        out["expected"] = self.expected.to_dict() if self.expected else None
        return out


def _count(value, key: str, *, minimum: int, maximum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidInputError(key, expected=f"an integer from {minimum} to {maximum}",
                                found=repr(value)[:40] if isinstance(value, str | float)
                                else type(value).__name__)
    if not minimum <= value <= maximum:
        raise InvalidInputError(key, expected=f"an integer from {minimum} to {maximum}",
                                found=str(value) if abs(value) < 10 ** 30 else "a larger one")
    return int(value)


def _seconds(value, key: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidInputError(key, expected="None or a number of seconds > 0",
                                found=repr(value)[:40] if isinstance(value, str)
                                else type(value).__name__)
    value = float(value)
    if not (value > 0 and np.isfinite(value)):
        raise InvalidInputError(key, expected="a number of seconds > 0", found=repr(value))
    return value


def _check_arguments(problem, *, solver, relax, restrict, samples, rng, all_vertices,
                     time_limit, solver_options, verbose, progress, objective=None):
    """Every argument of :func:`solve` checked before any work (InvalidInputError)."""
    import cvxpy as cp

    from ..io import Problem

    if not isinstance(problem, Problem):
        raise InvalidInputError("problem", expected="a qigraph.Problem (qg.load(FILE) or "
                                "qg.Problem(plant, structure, control=...))",
                                found=type(problem).__name__)
    if problem.control is None:
        raise InvalidInputError("control", expected="a [control] section (Problem 2's data)",
                                found="nothing (missing)")
    if not isinstance(solver, str):
        raise InvalidInputError("solver", expected="a cvxpy solver name (one of "
                                + ", ".join(cp.installed_solvers()) + ")",
                                found=type(solver).__name__)
    if solver.upper() not in cp.installed_solvers():
        raise InvalidInputError("solver", expected="one of the installed cvxpy solvers " +
                                ", ".join(cp.installed_solvers()), found=repr(solver)[:40])
    if relax == "subset":
        raise InvalidInputError("relax", expected='None or "closure" (a sub-structure is a '
                                'restriction: restrict="subset")', found="'subset'")
    if relax is not None and relax not in RELAXATIONS:
        raise InvalidInputError("relax", expected="None or one of " + ", ".join(RELAXATIONS),
                                found=repr(relax)[:40])
    if restrict is not None and restrict not in RESTRICTIONS:
        raise InvalidInputError("restrict", expected="None or one of " +
                                ", ".join(RESTRICTIONS), found=repr(restrict)[:40])
    if relax is not None and restrict is not None:
        raise InvalidInputError("relax", expected="relax or restrict, not both",
                                found=f"relax={relax!r}, restrict={restrict!r}")
    _count(samples, "samples", minimum=0, maximum=MAX_SAMPLES)
    if objective is not None and not callable(objective):
        raise InvalidInputError("objective", expected="None or a callable objective(x, u)",
                                found=type(objective).__name__)
    if rng is not None and not isinstance(rng, np.random.Generator):
        resolve_rng(rng)  # a bad seed is refused before the solver runs, not after
    for key, value in (("all_vertices", all_vertices), ("verbose", verbose),
                       ("progress", progress)):
        if not isinstance(value, bool | np.bool_):
            raise InvalidInputError(key, expected="True or False", found=type(value).__name__)
    limit = _seconds(time_limit, "time_limit")
    if limit is not None and solver.upper() not in TIME_LIMIT_OPTIONS:
        raise InvalidInputError("time_limit", expected="a solver that takes a time limit ("
                                + ", ".join(TIME_LIMIT_OPTIONS) + ")", found=solver.upper())
    if solver_options is not None:
        if not isinstance(solver_options, Mapping) or not all(
                isinstance(k, str) and k.isidentifier() for k in solver_options):
            raise InvalidInputError("solver_options", expected="a mapping of option names "
                                    "to values", found=type(solver_options).__name__)
    return limit


def solve(problem, *, solver: str = DEFAULT_SOLVER, relax: str | None = None,
          restrict: str | None = None, objective: Callable | None = None,
          samples: int = 1000, rng=None, all_vertices: bool = True,
          time_limit: float | None = None, solver_options: Mapping | None = None,
          verbose: bool = False, progress: bool = False, rows: str = "auto") -> Synthesis:
    r"""Solve Problem 2 for a :class:`qigraph.Problem` with a ``control`` and map the
    solution to the structured output feedback :math:`\mathbf u = \mathbf L \mathbf y +
    \mathbf g`; then check it in closed loop.

    Parameters
    ----------
    problem : qigraph.Problem
        With ``problem.control`` set.
    solver : str
        A cvxpy solver name (default Clarabel).
    relax : {None, "closure"}
        For a structure that is not QI: solve in its QI closure (the cost is a lower
        bound and :math:`\mathbf L` may use information outside the structure).
    restrict : {None, "subset", "sparsity-invariance"}
        For a structure that is not QI: solve in a maximal QI sub-structure, or in the
        sparsity-invariance restriction (:mod:`~qigraph.synthesis.invariance`): feasible,
        possibly suboptimal, controllers in the structure.  Without ``relax`` or
        ``restrict`` such a structure raises :class:`NotQIError`; for a QI structure they
        are not needed, the structure is solved as it is and ``note`` says so.
    objective : callable, optional
        ``objective(x, u)``, a convex cvxpy expression of the disturbance-free
        trajectory; see :func:`build`.
    samples : int
        Disturbance sequences simulated in closed loop, from 0 to
        :data:`~qigraph.limits.MAX_SAMPLES` (besides every vertex when there are at most
        :data:`~qigraph.synthesis.disturbance.VERTEX_LIMIT`); with a covariance, also the
        number of Gaussian sequences of the sampled mean cost.
    rng : None, int or numpy.random.Generator
        For the sampling; the seed is recorded in ``result.slack.seed``.
    all_vertices : bool
        Also simulate every vertex of :math:`\mathcal W^N` when there are few.
    time_limit : float, optional
        Seconds the solver may take (:data:`TIME_LIMIT_OPTIONS`).
    solver_options : mapping, optional
        Passed to the solver through cvxpy (``{"max_iter": 400}``).
    verbose : bool
        Let the solver print its log.
    progress : bool
        A progress bar on standard error (:mod:`qigraph.progress`).
    rows : {"auto", "all", "generate"}
        The robust rows of the program (:data:`ROWS`).  Row generation solves with the
        rows that can be near active (:data:`NEAR`), checks every row at the solution in
        the worst case (from the stacked matrices), adds those it violates and solves
        again, at most :data:`ROW_GENERATION_ROUNDS` times before taking every row.  The
        last program is a relaxation whose optimum satisfies every row, so it is the
        optimum of the whole: the same answer, from smaller programs (rows far from
        active, such as generous state bounds, are what make large programs slow to
        factorize).

    Returns
    -------
    Synthesis

    Raises
    ------
    NotQIError
        The structure is not QI (exact arithmetic) and neither ``relax`` nor
        ``restrict`` is given.
    InvalidInputError
        No ``control``, or any bad argument.

    Examples
    --------
    >>> import qigraph as qg
    >>> result = qg.solve(qg.load("examples/synthesis-chain.toml"), rng=0)
    >>> result.status, result.verified, round(result.cost, 4), result.sparsity_ok
    ('optimal', True, 1.809, True)
    >>> result.slack.worst >= -1e-6, result.slack.vertices
    (True, 4096)
    """
    import cvxpy as cp

    from ..progress import bar
    from ..qi import check

    limit = _check_arguments(problem, solver=solver, relax=relax, restrict=restrict,
                             samples=samples, rng=rng, all_vertices=all_vertices,
                             time_limit=time_limit, solver_options=solver_options,
                             verbose=verbose, progress=progress, objective=objective)
    if rows not in ROWS:
        raise InvalidInputError("rows", expected="one of " + ", ".join(ROWS),
                                found=repr(rows)[:40])
    control = problem.control
    if control.disturbance.kind == "polytope":  # sampling and vertices need it bounded
        try:
            polytope_vertices(control.disturbance.Hw, control.disturbance.hw)
        except InvalidInputError as exc:
            raise exc.within(prefix="control") from None
    plant, structure = problem.plant, problem.structure
    solver = solver.upper()
    with bar(total=4, desc=f"qigraph solve ({solver})", enabled=progress, unit="step") as tick:
        report = check(plant, structure, arithmetic="exact")
        note, R = None, None
        if not report.qi:
            if relax is None and restrict is None:
                raise NotQIError(report)
            from .. import nearest

            if relax == "closure":
                structure = nearest.closure(plant, structure, arithmetic="exact")
            elif restrict == "subset":
                structure = nearest.maximal_subset(plant, structure, arithmetic="exact")
            else:
                from .invariance import patterns

                _, R = patterns(structure.stacked())
        elif relax is not None or restrict is not None:
            note = (f"the structure is QI, so it was solved as it is (no {relax or restrict} "
                    "needed: its optimum is the global one)")
            relax = restrict = None
        tick(1)
        _require_float_range(plant)
        st = Stacked(plant, control, horizon=structure.horizon)
        st.numeric("F")  # powers of A beyond floating point are refused here, once
        mask = None
        if rows == "generate" or (rows == "auto" and st.rows > ROW_GENERATION_ROWS):
            mask = _near_rows(structure, control, st, solver=solver)
        options = dict(solver_options or {})
        rounds, built, seconds, caught = 0, 0.0, 0.0, ()
        while True:
            program = build(plant, structure, control, objective=objective, restriction=R,
                            stacked=st, rows=mask)
            if limit is not None:  # what is left of it (rounds of row generation)
                options[TIME_LIMIT_OPTIONS[solver]] = max(limit - seconds, 1e-9)
            status, message, lines, spent = _run(program.problem, solver=solver,
                                                 options=options, verbose=verbose,
                                                 refresh=tick if progress else None)
            rounds, built, seconds = rounds + 1, built + program.build_seconds, seconds + spent
            caught += tuple(x for x in lines if x not in caught)
            mask = _more_rows(mask, program, control, st, status=status, rounds=rounds)
            if mask is None:
                break
        tick(1)
        common = dict(problem=problem, structure=structure, relaxation=relax,
                      restriction=restrict, note=note, solver=solver,
                      solver_message=message, warnings=caught, time_limit=limit,
                      time_limit_reached=bool(limit is not None and status == cp.USER_LIMIT
                                              and seconds >= 0.9 * limit),
                      build_seconds=built, solve_seconds=seconds, rounds=rounds,
                      variables=program.variables, counts=dict(program.formulation.counts))
        value = program.z.value
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or value is None \
                or not np.isfinite(value).all():
            infeasible = ()
            if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
                infeasible = _infeasible_rows(plant, structure, control, program,
                                              solver=solver, restriction=R)
            return Synthesis(status=status, cost=None, L=None, g=None, Q=None, v=None,
                             infeasible=infeasible, **common)
        start = time.perf_counter()
        Q, v = program.Q(), program.v_stacked()
        CB, CA = st.numeric("CB"), st.numeric("CA")
        L_raw = maps.q_to_l(Q, CB)
        S = structure.stacked()
        residual = float(np.abs(L_raw[~S]).max()) if (~S).any() else 0.0
        L = np.where(S, L_raw, 0.0)
        g = maps.v_to_g(v, L=L, CB=CB, CA=CA)
        N = structure.horizon
        slack = worst_slack(plant, control, L=L, g=g, horizon=N, samples=samples, rng=rng,
                            all_vertices=all_vertices)
        nominal = expected_cost(plant, control, L=L, g=g, horizon=N, covariance=None).value
        expected = None
        if control.covariance is not None:
            exact = expected_cost(plant, control, L=L, g=g, horizon=N,
                                  covariance=control.covariance)
            stream = rng if slack.seed is None else np.random.default_rng([slack.seed, 1])
            mean = sampled_cost(plant, control, L=L, g=g, horizon=N, samples=samples,
                                rng=stream)  # its own stream, apart from the slack's
            expected = CostReport(value=exact.value, nominal=nominal, mean=mean[0],
                                  standard_error=mean[1], samples=samples)
        margin = float(robust_slack(control, st, Q=Q, v=v).min()) if st.rows else np.inf
        sparsity_ok = residual <= SPARSITY_TOL * max(1.0, float(np.abs(L).max()))
        verified = bool(status == cp.OPTIMAL and sparsity_ok and margin >= -FEASIBILITY_TOL
                        and slack.worst >= -FEASIBILITY_TOL)
        tick(1)
        return Synthesis(status=status, cost=float(program.problem.value), L=L, g=g, Q=Q,
                         v=v, verified=verified, nominal_cost=nominal, expected=expected,
                         margin=margin, sparsity_residual=residual, sparsity_ok=sparsity_ok,
                         slack=slack, check_seconds=time.perf_counter() - start, **common)


def _near_rows(structure, control, st: Stacked, *, solver: str) -> np.ndarray | None:
    r"""Row generation's first rows: those whose disturbance-free slack at the
    disturbance-free optimum, less the part of their support that no :math:`\mathbf Q
    \in \mathrm{Sparse}(\mathbf S)` can change, is below :data:`NEAR` times
    :math:`\max(1, |b_i|)`.  None (every row) when that small program fails.  A guess
    only: the rounds that follow make the answer exact whatever it is."""
    import warnings

    import cvxpy as cp
    import scipy.sparse as sp

    from .disturbance import support_value

    N, m = st.horizon, st.plant.m
    nw = st.plant.nw
    F, G, P, c = (st.numeric(k) for k in ("F", "G", "P", "c"))
    Ax, Bx = st.numeric("A"), st.numeric("B")
    v = cp.Variable(m * N)
    x = Ax @ control.x0.astype(float) + Bx[:, :m * N] @ v

    Qx = sp.block_diag([control.state_cost.astype(float)] * N
                       + [control.terminal_cost.astype(float)], format="csc")
    Qu = sp.block_diag([control.input_cost.astype(float)] * N, format="csc")
    nominal = cp.Problem(cp.Minimize(cp.quad_form(x, Qx, assume_PSD=True)
                                     + cp.quad_form(v, Qu, assume_PSD=True)),
                         [F[:, :m * N] @ v <= c])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            nominal.solve(solver=solver)
        except cp.SolverError:
            return None
    if nominal.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or v.value is None:
        return None
    slack = c - F[:, :m * N] @ v.value
    unavoidable = np.zeros(st.rows)
    if nw and control.disturbance.kind != "polytope":  # a lower bound on box and ball
        cw = N * nw
        reach = (np.abs(F) > 0).astype(np.float32) @ structure.stacked().astype(np.float32)
        reach = (reach > 0).astype(np.float32) @ (np.abs(P[:, :cw]) > 0).astype(np.float32)
        fixed = np.where(reach > 0, 0.0, G[:, :cw]).reshape(st.rows, N, nw)
        unavoidable = support_value(control.disturbance, fixed)
    near = slack - unavoidable < NEAR * _bound_scale(control, N)
    return None if near.all() else near


def _bound_scale(control, N: int) -> np.ndarray:
    r""":math:`\max(1, |b_i|)` per stacked row (:math:`|z_i|` for the terminal rows): the
    size of each constraint's own bound (not of :math:`c`, which also holds
    :math:`U A^k x_0`)."""
    bounds = np.concatenate([np.tile(control.b.astype(float), N), control.z.astype(float)])
    return np.maximum(1.0, np.abs(bounds))


def _more_rows(mask, program, control, st: Stacked, *, status: str, rounds: int):
    """After a round of row generation: the next rows, or None to stop (every row was in
    the program, the solve failed, or the solution keeps every row)."""
    import cvxpy as cp

    if mask is None:
        return None
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or program.z.value is None:
        # infeasible with fewer rows is infeasible with all; a failure is reported as is
        return None
    margin = robust_slack(control, st, Q=program.Q(), v=program.v_stacked())
    scale = _bound_scale(control, st.horizon)
    out = ~mask & (margin < -FEASIBILITY_TOL)
    if not out.any():
        return None
    if rounds >= ROW_GENERATION_ROUNDS:
        return np.ones_like(mask)
    more = mask | out | (~mask & (margin < NEAR / 5 * scale))
    return np.ones_like(mask) if more.all() else more


def _run(problem, *, solver: str, options: dict, verbose: bool, refresh=None):
    """Solve, catching cvxpy's warnings as report lines: ``(status, message, warnings,
    seconds)``."""
    import threading
    import warnings

    import cvxpy as cp

    stop = threading.Event()
    if refresh is not None:  # keep the bar's clock moving while the solver runs
        def beat():
            while not stop.wait(0.5):
                refresh(0)
        threading.Thread(target=beat, daemon=True).start()
    message = None
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            problem.solve(solver=solver, verbose=verbose, **options)
            status = problem.status
        except cp.SolverError as exc:
            status, message = "solver_error", str(exc)
        except TypeError as exc:  # cvxpy passes unknown options on; solvers refuse them
            stop.set()
            raise InvalidInputError("solver_options", expected=f"options that {solver} takes",
                                    found=str(exc)[:160]) from None
        except ValueError as exc:
            stop.set()
            raise InvalidInputError("solver_options", expected=f"options that {solver} takes",
                                    found=str(exc)[:160]) from None
    stop.set()
    seconds = time.perf_counter() - start
    lines = []
    for w in caught:
        text = " ".join(str(w.message).split())
        if text and text not in lines:
            lines.append(text)
    return status, message, tuple(lines), seconds


def robust_slack(control, stacked: Stacked, *, Q: np.ndarray, v: np.ndarray) -> np.ndarray:
    r""":math:`c - F\mathbf v - \max_{\mathbf w}(F\mathbf Q\mathbf P + G)\mathbf w`, row by
    row, in floating point (:func:`~qigraph.synthesis.disturbance.support_value`), from
    the stacked matrices: independent of the program's formulation."""
    from .disturbance import support_value

    st, N = stacked, stacked.horizon
    F, G, P, c = (st.numeric(k) for k in ("F", "G", "P", "c"))
    nw = G.shape[1] // (N + 1)
    a = (F @ Q @ P + G)[:, :N * nw].reshape(st.rows, N, nw)
    support = support_value(control.disturbance, a) if nw else np.zeros(st.rows)
    return c - F @ v - support


def _infeasible_rows(plant, structure, control, program: Program, *, solver: str,
                     restriction=None) -> tuple[InfeasibleRow, ...]:
    import warnings

    import cvxpy as cp

    elastic = build(plant, structure, control, elastic=True, stacked=program.stacked,
                    restriction=restriction)
    with warnings.catch_warnings():  # the verdict is the program's; this only names rows
        warnings.simplefilter("ignore")
        try:
            elastic.problem.solve(solver=solver)
        except cp.SolverError:
            return ()
    excess = elastic.excess()
    if excess is None:
        return ()
    c = program.stacked.numeric("c")
    out = []
    for i, t in enumerate(excess):
        if t > FEASIBILITY_TOL * max(1.0, abs(c[i])):
            out.append(InfeasibleRow(row=i, label=row_label(i, s=control.s,
                                                            horizon=structure.horizon),
                                     violation=float(t)))
    return tuple(out)
