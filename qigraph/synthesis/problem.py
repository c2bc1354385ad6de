r"""The paper's Problem 2 as a cvxpy program, solved and mapped back to :math:`(\mathbf L,
\mathbf g)`.

.. math::

    \min_{\mathbf Q, \mathbf v}\ J(x_0, \mathbf v) \quad \text{s.t.} \quad
    F \mathbf v + \max_{\mathbf w \in \mathcal W^{N}} (F \mathbf Q \mathbf P + G)\mathbf w
    \le c, \qquad \mathbf Q \in \mathrm{Sparse}(\mathbf S).

When :math:`\mathrm{Sparse}(\mathbf S)` is QI with respect to :math:`\mathbf{CB}`, the
constraint :math:`\mathbf Q \in -h(\mathcal S, \mathbf{CB})` is exactly
:math:`\mathbf Q \in \mathrm{Sparse}(\mathbf S)` (the paper's Lemma 1 and Theorem 1), so
the program is convex; :func:`solve` checks QI first, exactly.

:math:`\mathbf Q` is parametrized by its free entries only: a vector :math:`q` of
length :math:`\mathrm{nnz}(\mathbf S)` (causality is already in :math:`\mathbf S`).
The coefficients :math:`F\mathbf Q\mathbf P + G` are not formed as a product of
stacked matrices (:math:`F = \mathbf{UB} + \mathbf V` is dense below its diagonal, and
the product has :math:`O(N^3)` terms).  Instead, as in sparse MPC, the disturbance
responses are auxiliary variables tied by the dynamics:

.. math::

    \Phi_u = \mathbf Q \mathbf P, \qquad
    \Phi_{x,k+1} = A \Phi_{x,k} + B \Phi_{u,k} + D E_k, \quad \Phi_{x,0} = 0,
    \qquad F\mathbf Q\mathbf P + G = \mathbf U \Phi_x + \mathbf V \Phi_u,

(:math:`E_k` selects :math:`w_k`), each a sparse equality, keeping only the causal
entries (:math:`x_k` sees :math:`w_{<k}`, :math:`u_k` sees :math:`w_{<k}` and
:math:`w_k` through :math:`H`).  The robust counterparts of
:mod:`~qigraph.synthesis.disturbance` are taken over the coefficients that some
:math:`\mathbf Q \in \mathrm{Sparse}(\mathbf S)` can make nonzero (boolean pattern
of the exact stacked matrices); the others are zero for every controller.
The cost is on the disturbance-free trajectory :math:`\bar{\mathbf x} = \mathbf A x_0 +
\mathbf B \mathbf v`, :math:`\bar{\mathbf u} = \mathbf v`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal

import numpy as np

from ..errors import InvalidInputError, QIGraphError
from . import maps
from .control import _FILE_KEYS
from .disturbance import polytope_vertices, robust_support
from .simulate import SlackReport, resolve_rng, row_label, worst_slack
from .stacked import Stacked

__all__ = ["solve", "build", "robust_slack", "Program", "Synthesis", "NotQIError", "InfeasibleRow",
           "RELAXATIONS", "SPARSITY_TOL", "FEASIBILITY_TOL", "DEFAULT_SOLVER"]

DEFAULT_SOLVER = "CLARABEL"
"""The cvxpy solver used unless another is named."""

SPARSITY_TOL = 1e-6
r"""Relative tolerance of :math:`\mathbf L \in \mathrm{Sparse}(\mathbf S)`: the largest
:math:`|\mathbf L|` outside :math:`\mathbf S` (floating-point residue of the map
:math:`\mathbf Q \mapsto \mathbf L`) must be at most this times :math:`\max(1, \max
|\mathbf L|)`."""

FEASIBILITY_TOL = 1e-6
r"""A constraint row counts as unable to hold when the least total violation (the
elastic program of an infeasible problem) leaves it violated by more than this times
:math:`\max(1, |c_i|)`."""

RELAXATIONS = ("closure", "subset")
"""What :func:`solve` may do with a structure that is not QI: solve in its QI closure
(a lower bound on the cost) or in a maximal QI sub-structure (a feasible controller)."""


class NotQIError(QIGraphError):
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
    q : cvxpy.Variable
        The free entries of :math:`\\mathbf Q`, at stacked ``entries``.
    v : cvxpy.Variable
        :math:`v_0, \\dots, v_{N-1}` stacked (length :math:`mN`).
    entries : tuple of numpy.ndarray
        Rows and columns of the free entries of :math:`\\mathbf Q` (those of
        :math:`\\mathbf S`, in row-major order).
    stacked : Stacked
    excess : cvxpy.Variable or None
        The elastic program's violations (``elastic=True``), else None.
    build_seconds : float
    """

    problem: object
    q: object
    v: object
    entries: tuple
    stacked: Stacked
    excess: object = None
    build_seconds: float = 0.0

    def Q(self) -> np.ndarray:
        """The stacked :math:`\\mathbf Q` at the solution."""
        st = self.stacked
        out = np.zeros(st.CB.shape[::-1])
        out[self.entries] = self.q.value
        return out

    def v_stacked(self) -> np.ndarray:
        """The stacked :math:`\\mathbf v` at the solution (with its zero last block)."""
        m = self.stacked.B.shape[1] // (self.stacked.horizon + 1)
        return np.concatenate([self.v.value, np.zeros(m)])


def _response_operators(plant, control, structure, stacked: Stacked):
    r"""Sparse operators of the disturbance responses (row-major vectorizations, with
    :math:`c_w = N n_w` columns of :math:`\mathbf w`).

    * ``Ky``: :math:`\mathrm{vec}(\Phi_u) = K_y q`, :math:`\Phi_u = \mathbf Q
      \mathbf P` (first :math:`mN` rows): the column of entry :math:`(r, c)` of
      :math:`\mathbf S` is row :math:`c` of :math:`\mathbf P` placed at row :math:`r`;
    * ``Dx, Dy, rhs``: the dynamics :math:`\Phi_{x,k+1} = A\Phi_{x,k} + B\Phi_{u,k}
      + D E_k`, :math:`\Phi_{x,0} = 0`, as :math:`D_x \mathrm{vec}(\Phi_x) + D_y
      \mathrm{vec}(\Phi_u) = \mathrm{rhs}` over :math:`\Phi_{x,1..N}`;
    * ``Mx, My``: the coefficients :math:`U \Phi_{x,k} + V \Phi_{u,k}` (and
      :math:`R \Phi_{x,N}`) of every constraint row, :math:`F\mathbf Q\mathbf P + G`.
    """
    import scipy.sparse as sp

    N, n, m, nw = structure.horizon, plant.n, plant.m, plant.nw
    cw = N * nw
    rows, cols = np.nonzero(structure.stacked())
    exact = stacked.P[:, :cw]
    nz = np.nonzero(exact != 0)  # the exact pattern: no float decides a zero here
    Pr = sp.csr_matrix((stacked.numeric("P")[:, :cw][nz], nz), shape=exact.shape)
    index, data, column = [], [], []
    for t, (r, c) in enumerate(zip(rows.tolist(), cols.tolist(), strict=True)):
        pc = Pr.indices[Pr.indptr[c]:Pr.indptr[c + 1]]
        index.append(r * cw + pc)
        data.append(Pr.data[Pr.indptr[c]:Pr.indptr[c + 1]])
        column.append(np.full(pc.size, t))
    cat = (lambda parts: np.concatenate(parts)) if index else (lambda parts: np.zeros(0))
    Ky = sp.csc_matrix((cat(data), (cat(index).astype(int), cat(column).astype(int))),
                       shape=(m * N * cw, rows.size))
    I_w = sp.eye(cw, format="csr")
    A, B, D = (getattr(plant, k).astype(float) for k in "ABD")
    shift = sp.eye(N, k=-1, format="csr")
    Dx = sp.eye(n * N * cw, format="csr") - sp.kron(sp.kron(shift, A), I_w, format="csr")
    Dy = -sp.kron(sp.kron(sp.eye(N), B), I_w, format="csr")
    rhs = np.zeros((N, n, cw))
    for k in range(N):
        rhs[k, :, k * nw:(k + 1) * nw] = D
    s, r = control.s, control.r
    Ux = sp.lil_matrix((N * s + r, n * N))
    Vy = sp.lil_matrix((N * s + r, m * N))
    Uf, Vf, Rf = (M.astype(float) for M in (control.U, control.V, control.R))
    for k in range(N):
        if k:
            Ux[k * s:(k + 1) * s, (k - 1) * n:k * n] = Uf
        Vy[k * s:(k + 1) * s, k * m:(k + 1) * m] = Vf
    if r:
        Ux[N * s:, (N - 1) * n:] = Rf.reshape(r, n)
    Mx = sp.kron(Ux.tocsr(), I_w, format="csr")
    My = sp.kron(Vy.tocsr(), I_w, format="csr")
    # x_{k} sees w_l for l < k only: the other entries of Phi_x are zero, and so are
    # their equations (0 = 0), so both are left out
    causal = np.flatnonzero(np.broadcast_to(
        (np.arange(N)[None, :] < np.arange(1, N + 1)[:, None])[:, None, :, None],
        (N, n, N, nw)).ravel())
    Dx = Dx[causal][:, causal]
    # u_k sees w_l for l < k, and w_k through H when H is not zero (exactly)
    within = np.arange(N)[None, :] <= np.arange(N)[:, None] - (0 if plant.H.any() else 1)
    seen = np.broadcast_to(within[:, None, :, None], (N, m, N, nw)).ravel().copy()
    seen &= np.diff(Ky.tocsr().indptr) > 0  # entries of Phi_u that no q can move are 0
    seen = np.flatnonzero(seen)
    return (Ky[seen], Dx, Dy[causal][:, seen], rhs.ravel()[causal], Mx[:, causal],
            My[:, seen])


def _coefficient_pattern(stacked: Stacked, structure) -> np.ndarray:
    r"""Which coefficients of :math:`F\mathbf Q\mathbf P + G` (first :math:`N` blocks of
    columns) can be nonzero for some :math:`\mathbf Q \in \mathrm{Sparse}(\mathbf S)`:
    :math:`\mathrm{Struct}(F)\,\mathbf S\,\mathrm{Struct}(\mathbf P) \vee
    \mathrm{Struct}(G)` in boolean arithmetic, from the exact zeros of the stacked
    matrices.  The others are zero for every controller and are left out of the robust
    counterpart (an absolute value of zero only makes the program degenerate)."""
    N = stacked.horizon
    cw = (stacked.G.shape[1] // (N + 1)) * N
    F = (stacked.F != 0).astype(np.int64)
    P = (stacked.P[:, :cw] != 0).astype(np.int64)
    S = structure.stacked().astype(np.int64)
    return ((F @ S @ P) > 0) | (stacked.G[:, :cw] != 0)


def build(plant, structure, control, *, objective: Callable | None = None,
          elastic: bool = False, stacked: Stacked | None = None) -> Program:
    r"""Build Problem 2 for a structure (QI or not: :func:`solve` checks, this does not).

    Parameters
    ----------
    plant : qigraph.Plant
    structure : qigraph.InformationStructure
    control : qigraph.Control
    objective : callable, optional
        ``objective(x, u)`` returns a convex scalar cvxpy expression of the
        disturbance-free states ``x`` (stacked, length :math:`n(N+1)`) and inputs ``u``
        (length :math:`mN`); default the quadratic cost of ``control``.
    elastic : bool
        Minimize the total violation :math:`\sum_i t_i` of
        :math:`F\mathbf v + \max(\dots) \le c + t`, :math:`t \ge 0`, instead (to name the
        rows of an infeasible problem).
    stacked : Stacked, optional
        Reuse the stacked matrices.

    Returns
    -------
    Program
    """
    import cvxpy as cp

    start = time.perf_counter()
    _require_float_range(plant, control)
    N, m, nw = structure.horizon, plant.m, plant.nw
    st = Stacked(plant, control, horizon=N) if stacked is None else stacked
    F, c = st.numeric("F"), st.numeric("c")
    rows, cols = np.nonzero(structure.stacked())
    Ky, Dx, Dy, rhs, Mx, My = _response_operators(plant, control, structure, st)
    pattern = _coefficient_pattern(st, structure)
    if control.disturbance.kind != "box":  # whole blocks a_{i,k}
        pattern = np.repeat(pattern.reshape(st.rows, N, nw).any(axis=2), nw, axis=1)
    chosen = np.flatnonzero(pattern)
    q = cp.Variable(rows.size, name="q")
    v = cp.Variable(m * N, name="v")
    X = cp.Variable(Dx.shape[1], name="state_response")
    Y = cp.Variable(Ky.shape[0], name="input_response")
    dynamics = [Y == Ky @ q, Dx @ X + Dy @ Y == rhs]
    coefficients = Mx[chosen] @ X + My[chosen] @ Y
    support, extra = robust_support(control.disturbance, coefficients, rows=st.rows,
                                    index=chosen, N=N, nw=nw)
    extra = [*dynamics, *extra]
    lhs = F[:, :m * N] @ v + support
    x = st.numeric("A") @ control.x0.astype(float) + st.numeric("B")[:, :m * N] @ v
    excess = None
    if elastic:
        excess = cp.Variable(st.rows, nonneg=True, name="excess")
        constraints = [lhs <= c + excess, *extra]
        goal = cp.sum(excess)
    else:
        constraints = [lhs <= c, *extra]
        goal = _quadratic_cost(control, x, v, N=N) if objective is None else \
            _user_objective(objective, x, v)
    problem = cp.Problem(cp.Minimize(goal), constraints)
    return Program(problem=problem, q=q, v=v, entries=(rows, cols), stacked=st, excess=excess,
                   build_seconds=time.perf_counter() - start)


def _require_float_range(plant, control) -> None:
    """Every number of the plant and of ``control`` as a float, the solver's arithmetic
    (the file is exact, so ``1e400`` is a valid number that no float holds)."""
    d = control.disturbance
    arrays = [(f"plant.{k}", getattr(plant, k)) for k in "ABCDH"] + [
        (f"control.{_FILE_KEYS[k]}", getattr(control, k)) for k in _FILE_KEYS]
    arrays += [(f"control.disturbance.{k}", getattr(d, k)) for k in ("bound", "Hw", "hw")
               if getattr(d, k) is not None]
    for key, M in arrays:
        for index, x in np.ndenumerate(M):
            try:
                float(x)
            except OverflowError:
                where = "".join(f"[{i}]" for i in index)
                about = format(Decimal(x.numerator) / Decimal(x.denominator), ".3e")
                raise InvalidInputError(key + where, expected="a number within floating-point "
                                        "range (|x| <= 1.8e308) for the solver",
                                        found=f"about {about}") from None


def _quadratic_cost(control, x, v, *, N: int):
    import cvxpy as cp
    import scipy.sparse as sp

    Qx = sp.block_diag([control.state_cost.astype(float)] * N
                       + [control.terminal_cost.astype(float)], format="csc")
    Qu = sp.block_diag([control.input_cost.astype(float)] * N, format="csc")
    return cp.quad_form(x, Qx, assume_PSD=True) + cp.quad_form(v, Qu, assume_PSD=True)


def _user_objective(objective, x, v):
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
        cvxpy's status: ``"optimal"``, ``"optimal_inaccurate"``, ``"infeasible"``, ...;
        ``"solver_error"`` when the solver failed.
    cost : float or None
        The optimal cost (a lower bound on the structure's when ``relaxation`` is
        ``"closure"``).
    L, g, Q, v : numpy.ndarray or None
        Stacked controllers: :math:`\mathbf L` ``(m(N+1), p(N+1))`` with exact zeros
        outside the structure solved in, :math:`\mathbf g` ``(m(N+1),)``; and
        :math:`(\mathbf Q, \mathbf v)`.  None unless solved.
    structure : qigraph.InformationStructure
        The QI structure solved in (the given one, its closure, or a sub-structure).
    relaxation : str or None
        None, ``"closure"`` or ``"subset"``.
    margin : float or None
        :math:`\min_i (c - F\mathbf v - \max_{\mathbf w}(F\mathbf Q\mathbf P + G)\mathbf w)_i`
        evaluated at the solution: the programmed worst slack (about 0 on an active row,
        a solver-tolerance negative at worst).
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
    solver : str
    build_seconds, solve_seconds : float
    variables : int
        Scalar decision variables of :math:`(\mathbf Q, \mathbf v)`.
    solver_message : str or None
        Why the solver failed (cvxpy's ``SolverError``) when ``status`` is
        ``"solver_error"``, else None.
    """

    status: str
    cost: float | None
    L: np.ndarray | None
    g: np.ndarray | None
    Q: np.ndarray | None
    v: np.ndarray | None
    structure: object
    relaxation: str | None
    margin: float | None
    sparsity_residual: float | None
    sparsity_tolerance: float
    sparsity_ok: bool | None
    slack: SlackReport | None
    infeasible: tuple = field(default=())
    solver: str = DEFAULT_SOLVER
    build_seconds: float = 0.0
    solve_seconds: float = 0.0
    variables: int = 0
    solver_message: str | None = None

    @property
    def solved(self) -> bool:
        """Whether a controller was found (status optimal or optimal_inaccurate)."""
        return self.L is not None

    def to_dict(self) -> dict:
        """The JSON object of ``qigraph solve --format json`` (DESIGN.md)."""
        lists = lambda X: None if X is None else X.tolist()  # noqa: E731
        out = {"status": self.status, "cost": self.cost, "L": lists(self.L), "g": lists(self.g),
               "Q": lists(self.Q), "v": lists(self.v), "relaxation": self.relaxation,
               "margin": self.margin, "sparsity_residual": self.sparsity_residual,
               "sparsity_tolerance": self.sparsity_tolerance, "sparsity_ok": self.sparsity_ok,
               "solver": self.solver, "build_seconds": self.build_seconds,
               "solve_seconds": self.solve_seconds, "variables": self.variables,
               "solver_message": self.solver_message,
               "infeasible": [r.to_dict() for r in self.infeasible]}
        out.update(self.slack.to_dict() if self.slack else
                   {"worst_slack": None, "worst_row": None, "samples": 0, "vertices": 0,
                    "seed": None})
        return out


def solve(problem, *, solver: str = DEFAULT_SOLVER, relax: str | None = None,
          objective: Callable | None = None, samples: int = 1000, rng=None,
          all_vertices: bool = True) -> Synthesis:
    r"""Solve Problem 2 for a :class:`qigraph.Problem` with a ``control`` and map the
    solution to the structured output feedback :math:`\mathbf u = \mathbf L \mathbf y +
    \mathbf g`.

    Parameters
    ----------
    problem : qigraph.Problem
        With ``problem.control`` set.
    solver : str
        A cvxpy solver name (default Clarabel).
    relax : {None, "closure", "subset"}
        For a structure that is not QI: solve in its QI closure (the cost is a lower
        bound and :math:`\mathbf L` may use information outside the structure) or in a
        maximal QI sub-structure (a feasible, possibly suboptimal, structured controller).
        Without it such a structure raises :class:`NotQIError`.
    objective : callable, optional
        ``objective(x, u)``, a convex cvxpy expression of the disturbance-free
        trajectory; see :func:`build`.
    samples : int
        Disturbance sequences simulated in closed loop (besides every vertex when there
        are at most :data:`~qigraph.synthesis.disturbance.VERTEX_LIMIT`).
    rng : None, int or numpy.random.Generator
        For the sampling; the seed is recorded in ``result.slack.seed``.
    all_vertices : bool
        Also simulate every vertex of :math:`\mathcal W^N` when there are few.

    Returns
    -------
    Synthesis

    Raises
    ------
    NotQIError
        The structure is not QI (exact arithmetic) and ``relax`` is None.
    InvalidInputError
        No ``control``, a bad solver name or ``relax``.

    Examples
    --------
    >>> import qigraph as qg
    >>> result = qg.solve(qg.load("examples/synthesis-chain.toml"), rng=0)
    >>> result.status, round(result.cost, 4), result.sparsity_ok
    ('optimal', 1.809, True)
    >>> result.slack.worst >= -1e-6, result.slack.vertices
    (True, 4096)
    """
    import cvxpy as cp

    from ..qi import check

    control = problem.control
    if control is None:
        raise InvalidInputError("control", expected="a [control] section (Problem 2's data)",
                                found="nothing (missing)")
    if solver.upper() not in cp.installed_solvers():
        raise InvalidInputError("solver", expected="one of the installed cvxpy solvers " +
                                ", ".join(cp.installed_solvers()), found=repr(solver))
    if relax is not None and relax not in RELAXATIONS:
        raise InvalidInputError("relax", expected="None or one of " + ", ".join(RELAXATIONS),
                                found=repr(relax))
    if rng is not None and not isinstance(rng, np.random.Generator):
        resolve_rng(rng)  # a bad seed is refused before the solver runs, not after
    if control.disturbance.kind == "polytope":  # sampling and vertices need it bounded
        try:
            polytope_vertices(control.disturbance.Hw, control.disturbance.hw)
        except InvalidInputError as exc:
            raise exc.within(prefix="control") from None
    plant, structure = problem.plant, problem.structure
    report = check(plant, structure, arithmetic="exact")
    if not report.qi:
        if relax is None:
            raise NotQIError(report)
        from .. import nearest

        structure = (nearest.closure if relax == "closure" else nearest.maximal_subset)(
            plant, structure, arithmetic="exact")
    else:
        relax = None
    program = build(plant, structure, control, objective=objective)
    start = time.perf_counter()
    message = None
    try:
        program.problem.solve(solver=solver.upper())
        status = program.problem.status
    except cp.SolverError as exc:
        status, message = "solver_error", str(exc)
    solve_seconds = time.perf_counter() - start
    common = dict(structure=structure, relaxation=relax, sparsity_tolerance=SPARSITY_TOL,
                  solver=solver.upper(), build_seconds=program.build_seconds,
                  solve_seconds=solve_seconds, variables=program.q.size + program.v.size,
                  solver_message=message)
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        infeasible = ()
        if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            infeasible = _infeasible_rows(plant, structure, control, program, solver=solver)
        return Synthesis(status=status, cost=None, L=None, g=None, Q=None, v=None, margin=None,
                         sparsity_residual=None, sparsity_ok=None, slack=None,
                         infeasible=infeasible, **common)
    st = program.stacked
    Q, v = program.Q(), program.v_stacked()
    CB, CA = st.numeric("CB"), st.numeric("CA")
    L_raw = maps.q_to_l(Q, CB)
    S = structure.stacked()
    residual = float(np.abs(L_raw[~S]).max()) if (~S).any() else 0.0
    L = np.where(S, L_raw, 0.0)
    g = maps.v_to_g(v, L=L, CB=CB, CA=CA)
    slack = worst_slack(plant, control, L=L, g=g, horizon=structure.horizon, samples=samples,
                        rng=rng, all_vertices=all_vertices)
    return Synthesis(status=status, cost=float(program.problem.value), L=L, g=g, Q=Q, v=v,
                     margin=float(robust_slack(control, st, Q=Q, v=v).min()),
                     sparsity_residual=residual,
                     sparsity_ok=residual <= SPARSITY_TOL * max(1.0, float(np.abs(L).max())),
                     slack=slack, **common)


def robust_slack(control, stacked: Stacked, *, Q: np.ndarray, v: np.ndarray) -> np.ndarray:
    r""":math:`c - F\mathbf v - \max_{\mathbf w}(F\mathbf Q\mathbf P + G)\mathbf w`, row by
    row, in floating point (:func:`~qigraph.synthesis.disturbance.support_value`)."""
    from .disturbance import support_value

    st, N = stacked, stacked.horizon
    F, G, P, c = (st.numeric(k) for k in ("F", "G", "P", "c"))
    nw = G.shape[1] // (N + 1)
    a = (F @ Q @ P + G)[:, :N * nw].reshape(st.rows, N, nw)
    support = support_value(control.disturbance, a)
    return c - F @ v - support


def _infeasible_rows(plant, structure, control, program: Program, *, solver: str
                     ) -> tuple[InfeasibleRow, ...]:
    import cvxpy as cp

    elastic = build(plant, structure, control, elastic=True, stacked=program.stacked)
    try:
        elastic.problem.solve(solver=solver.upper())
    except cp.SolverError:
        return ()
    if elastic.excess.value is None:
        return ()
    c = program.stacked.numeric("c")
    out = []
    for i, t in enumerate(elastic.excess.value):
        if t > FEASIBILITY_TOL * max(1.0, abs(c[i])):
            out.append(InfeasibleRow(row=i, label=row_label(i, s=control.s,
                                                            horizon=structure.horizon),
                                     violation=float(t)))
    return tuple(out)
