"""Problem 2: the optimum against an independent robust counterpart built by vertex
enumeration (a full Q with masked equalities and one constraint per vertex of W^N, no
duality), the structure of L, the closed loop, polytope and ball sets against sampling
and their exact worst cases, infeasible and non-QI problems."""

from __future__ import annotations

import itertools
from fractions import Fraction
from pathlib import Path

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.synthesis import (
    Control,
    Disturbance,
    NotQIError,
    Stacked,
    closed_loop,
    robust_slack,
    solve,
)
from qigraph.synthesis.disturbance import maximizer, polytope_vertices

from .strategies import cases, examples, plants

ROOT = Path(__file__).resolve().parents[1]
CHAIN = ROOT / "examples" / "synthesis-chain.toml"
NOT_QI = ROOT / "examples" / "synthesis-not-qi.toml"
TOL = 1e-5


def box_control(plant, *, x0, xmax, umax, zmax, bound) -> Control:
    n, m = plant.n, plant.m
    eye_n, eye_m = np.eye(n, dtype=int), np.eye(m, dtype=int)
    U = np.vstack([eye_n, -eye_n, np.zeros((2 * m, n), int)])
    V = np.vstack([np.zeros((2 * n, m), int), eye_m, -eye_m])
    b = [xmax] * (2 * n) + [umax] * (2 * m)
    return Control(x0=x0, U=U.tolist(), V=V.tolist(), b=b, R=np.vstack([eye_n, -eye_n]).tolist(),
                   z=[zmax] * (2 * n), disturbance=Disturbance.box(bound),
                   input_cost=(Fraction(1, 10) * eye_m).tolist())


def vertex_reference(plant, structure, control):
    """Problem 2 without duality: Q a full matrix with Q = 0 outside S, and
    F (Q P w + v) + G w <= c written out at every vertex w of W^N (a box's, or a
    polytope's from its exact vertices)."""
    N, m, nw = structure.horizon, plant.m, plant.nw
    S_ = Stacked(plant, control, horizon=N)
    F, G, P, c = (S_.numeric(k) for k in ("F", "G", "P", "c"))
    Q = cp.Variable(structure.stacked().shape)
    v = cp.Variable(m * (N + 1))
    if control.disturbance.kind == "box":
        beta = control.disturbance.bounds(nw).astype(float)
        W = np.array([np.concatenate([np.array(signs) * np.tile(beta, N), np.zeros(nw)])
                      for signs in itertools.product([-1.0, 1.0], repeat=N * nw)]).T
    else:  # a polytope: every sequence of its exact vertices
        d = control.disturbance
        V = polytope_vertices(d.Hw, d.hw).astype(float)
        W = np.array([np.concatenate([*seq, np.zeros(nw)])
                      for seq in itertools.product(V, repeat=N)]).T
    cons = [cp.multiply(~structure.stacked(), Q) == 0, v[m * N:] == 0,
            F @ (Q @ (P @ W)) + (F @ v)[:, None] + G @ W <= c[:, None]]
    x = S_.numeric("A") @ control.x0.astype(float) + S_.numeric("B") @ v
    Qx = np.kron(np.eye(N + 1), control.state_cost.astype(float))
    Qx[N * plant.n:, N * plant.n:] = control.terminal_cost.astype(float)
    Qu = np.kron(np.eye(N + 1), control.input_cost.astype(float))
    prob = cp.Problem(cp.Minimize(cp.quad_form(x, Qx) + cp.quad_form(v, Qu)), cons)
    try:
        prob.solve(solver="CLARABEL")
    except cp.SolverError:  # Clarabel stalls on some of these redundant vertex programs
        prob.solve(solver="SCS", eps=1e-10, max_iters=200_000)
    return prob.status, prob.value


def design_cost(problem, result) -> float:
    """DESIGN.md's J = sum_{k<N} x_k' state x_k + u_k' input u_k + x_N' terminal x_N, no 1/2,
    on the disturbance-free closed loop u_k = sum_j L_{k,j} y_j + g_k simulated here step
    by step with the returned (L, g): no stacked matrix, no Q, no v."""
    plant, c = problem.plant, problem.control
    A, B, C = (M.astype(float) for M in (plant.A, plant.B, plant.C))
    Qx, Qu, QN = (M.astype(float) for M in (c.state_cost, c.input_cost, c.terminal_cost))
    N, m, p = result.structure.horizon, plant.m, plant.p
    x, ys, cost = c.x0.astype(float), [], 0.0
    for k in range(N):
        ys.append(C @ x)
        u = sum(result.L[k * m:(k + 1) * m, j * p:(j + 1) * p] @ ys[j] for j in range(k + 1))
        u = u + result.g[k * m:(k + 1) * m]
        cost += x @ Qx @ x + u @ Qu @ u
        x = A @ x + B @ u
    return cost + x @ QN @ x


def check_controller(result, structure, problem=None):
    assert result.sparsity_ok and result.sparsity_residual <= 1e-6
    assert not result.L[~structure.stacked()].any()  # exactly zero outside S
    assert result.slack.worst >= -TOL
    assert result.margin >= -TOL
    if problem is not None:  # the reported cost is J of the returned controller
        assert result.cost == pytest.approx(design_cost(problem, result), rel=1e-7, abs=1e-9)


@st.composite
def box_problems(draw):
    small = st.one_of(plants(n=1), plants(n=2))
    case = draw(cases(modes=("closed",), horizons=(1, 2, 3), plant_strategy=small))
    plant = case.plant
    if draw(st.booleans()):  # D and H do not change CB, so the structure stays QI
        nw = draw(st.integers(1, 2))
        entries = st.sampled_from([0, 1, -1, Fraction(1, 2)])
        D = draw(st.lists(st.lists(entries, min_size=nw, max_size=nw), min_size=plant.n,
                          max_size=plant.n))
        H = draw(st.lists(st.lists(entries, min_size=nw, max_size=nw), min_size=plant.p,
                          max_size=plant.p))
        plant = qg.Plant(plant.A, plant.B, plant.C, D=D, H=H)
    x0 = draw(st.lists(st.sampled_from([0, 1, -1, Fraction(1, 2)]), min_size=plant.n,
                       max_size=plant.n))
    # zmax = 1/20 is often infeasible: w_{N-1} reaches x_N after the last input
    control = box_control(plant, x0=x0, xmax=draw(st.sampled_from([5, 10])),
                          umax=draw(st.sampled_from([1, 3])),
                          zmax=draw(st.sampled_from([Fraction(1, 20), 1, 3, 10])),
                          bound=draw(st.sampled_from([Fraction(1, 10), Fraction(1, 2)])))
    return qg.Problem(plant, case.structure, control=control)


@settings(max_examples=examples(12), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(box_problems())
def test_optimum_matches_vertex_enumeration_on_small_box_problems(problem):
    result = solve(problem, samples=50, rng=0)
    status, value = vertex_reference(problem.plant, problem.structure, problem.control)
    event(f"reference {status}")
    event(f"H != 0: {problem.plant.H.any()}")
    assert (status == "optimal") == result.solved, (status, result.status)
    if result.solved:
        assert abs(result.cost - value) <= TOL * max(1.0, abs(value))
        check_controller(result, problem.structure, problem)
        # W^N's vertices were all simulated, and the worst case of a box is a vertex:
        # the closed loop's worst slack is the programmed one.
        assert result.slack.vertices == 2 ** (problem.plant.nw * problem.structure.horizon)
        assert abs(result.slack.worst - result.margin) <= TOL
    else:
        assert result.status == status


def test_chain_example_matches_vertex_enumeration():
    problem = qg.load(CHAIN)
    short = qg.delays(problem.structure.parameters["delays"], horizon=2)
    problem = qg.Problem(problem.plant, short, control=problem.control)
    result = solve(problem, rng=1)
    status, value = vertex_reference(problem.plant, problem.structure, problem.control)
    assert status == result.status == "optimal"
    assert abs(result.cost - value) <= TOL * value
    check_controller(result, problem.structure, problem)
    assert result.slack.seed == 1


def test_chain_example_is_tight_and_feasible_in_closed_loop():
    problem = qg.load(CHAIN)
    result = solve(problem, rng=0)
    assert result.status == "optimal"
    assert result.cost == pytest.approx(1.8090020, rel=1e-5)  # Clarabel, this file
    assert result.slack.vertices == 2 ** 12
    assert abs(result.margin) <= 1e-6  # some constraint is active at the optimum
    check_controller(result, result.structure, problem)


def _with(problem, disturbance):
    c = problem.control
    control = Control(x0=c.x0, U=c.U, V=c.V, b=c.b, R=c.R, z=c.z, disturbance=disturbance,
                      state_cost=c.state_cost, input_cost=c.input_cost,
                      terminal_cost=c.terminal_cost)
    return qg.Problem(problem.plant, problem.structure, control=control)


SETS = {
    "ball": Disturbance.ball(Fraction(1, 8)),
    # a simplex around 0: w >= -0.05 componentwise, sum w <= 0.1
    "polytope": Disturbance.polytope([[-1, 0, 0], [0, -1, 0], [0, 0, -1], [1, 1, 1]],
                                     ["1/20", "1/20", "1/20", "1/10"]),
}


@pytest.mark.parametrize("kind", sorted(SETS))
def test_polytope_and_ball_hold_under_sampling_and_their_worst_case_is_attained(kind):
    problem = _with(qg.load(CHAIN), SETS[kind])
    result = solve(problem, samples=2000, rng=7)
    assert result.status == "optimal"
    check_controller(result, problem.structure, problem)
    # sampling never beats the support function ...
    assert result.slack.worst >= result.margin - 1e-7
    # ... and the support function's maximizer attains it, in the closed loop: the
    # robust counterpart is exact, not conservative.
    st_ = Stacked(problem.plant, problem.control, horizon=4)
    slack = robust_slack(problem.control, st_, Q=result.Q, v=result.v)
    row = int(slack.argmin())
    F, G, P = (st_.numeric(k) for k in ("F", "G", "P"))
    a = (F @ result.Q @ P + G)[row, :4 * 3].reshape(1, 4, 3)
    w = maximizer(problem.control.disturbance, a)
    sim = closed_loop(problem.plant, problem.control, L=result.L, g=result.g, w=w).slack
    assert sim[0, row] == pytest.approx(result.margin, abs=1e-6)
    if kind == "polytope":
        assert result.slack.vertices == 4 ** 4
        assert abs(result.slack.worst - result.margin) <= 1e-6
        status, value = vertex_reference(problem.plant, problem.structure, problem.control)
        assert status == "optimal" and abs(result.cost - value) <= TOL * value
    else:
        assert result.slack.vertices == 0


def test_user_objective_reproduces_the_quadratic_cost():
    problem = qg.load(CHAIN)
    default = solve(problem, samples=10, rng=0)
    custom = solve(problem, samples=10, rng=0,
                   objective=lambda x, u: cp.sum_squares(x) + 0.1 * cp.sum_squares(u))
    assert custom.cost == pytest.approx(default.cost, rel=1e-6)
    l1 = solve(problem, samples=10, rng=0, objective=lambda x, u: cp.norm1(u))
    assert l1.status == "optimal" and l1.cost <= np.abs(default.v).sum() + 1e-6


def test_nonconvex_objective_is_bad_input():
    with pytest.raises(qg.InvalidInputError, match="objective: expected a convex scalar"):
        solve(qg.load(CHAIN), objective=lambda x, u: -cp.sum_squares(x))


def test_infeasible_problem_names_the_rows_that_cannot_hold():
    problem = qg.load(CHAIN)
    c = problem.control
    # |x_N| <= 0.05 while w_{N-1}, |w| <= 0.1, enters x_N with no input left to react
    tight = Control(x0=c.x0, U=c.U, V=c.V, b=c.b, R=c.R, z=["1/20"] * 6,
                    disturbance=c.disturbance)
    result = solve(qg.Problem(problem.plant, problem.structure, control=tight))
    assert result.status == "infeasible" and not result.solved and result.L is None
    labels = {r.label for r in result.infeasible}
    assert labels == {f"row {i} of R x_4 <= z" for i in range(6)}
    # x_N[i] ranges over an interval of width 0.2 at least (w_{N-1}[i] enters it after
    # the last input), so each pair -0.05 <= x_N[i] <= 0.05 is violated by 0.1 in all at
    # least; x_N[0], which input 0 can steer, by exactly 0.1
    excess = [r.violation for r in result.infeasible]
    pairs = [excess[2 * i] + excess[2 * i + 1] for i in range(3)]
    assert all(total >= 0.1 - 1e-6 for total in pairs)
    assert pairs[0] == pytest.approx(0.1, abs=1e-6)


def test_not_qi_is_refused_with_the_violation():
    problem = qg.load(NOT_QI)
    with pytest.raises(NotQIError, match=r"S_\{2,2\} Delta_0 S_\{1,0\} <= S_\{2,0\} fails"):
        solve(problem)


def test_closure_is_a_lower_bound_and_subset_a_feasible_structured_controller():
    problem = qg.load(NOT_QI)
    low = solve(problem, relax="closure", samples=100, rng=0)
    feasible = solve(problem, restrict="subset", samples=100, rng=0)
    assert low.relaxation == "closure" and feasible.restriction == "subset"
    assert low.cost <= feasible.cost + 1e-6
    S = problem.structure.stacked()
    assert (low.structure.stacked() >= S).all() and (feasible.structure.stacked() <= S).all()
    check_controller(feasible, problem.structure, problem)  # in Sparse(S) itself
    check_controller(low, low.structure, problem)
    # the sub-structure's controller is one of the structure's, so the structure's true
    # optimum lies between the two
    status, value = vertex_reference(problem.plant, feasible.structure, problem.control)
    assert status == "optimal" and abs(value - feasible.cost) <= TOL * value


def test_bad_arguments():
    problem = qg.load(CHAIN)
    with pytest.raises(qg.InvalidInputError, match="solver: expected one of the installed"):
        solve(problem, solver="NOPE")
    with pytest.raises(qg.InvalidInputError, match="relax: expected None or one of"):
        solve(problem, relax="hull")
    with pytest.raises(qg.InvalidInputError, match="control: expected a .control. section"):
        solve(qg.load(ROOT / "examples" / "paper-example-1.toml"))
    with pytest.raises(qg.InvalidInputError, match="rng: expected None, an int"):
        solve(problem, rng="seed")
    with pytest.raises(qg.InvalidInputError, match="rng: expected None, an int >= 0 or a "
                       "numpy Generator, found -1"):
        solve(problem, rng=-1)


@pytest.mark.parametrize("seed", range(4))
def test_measurement_noise_and_fewer_disturbances_match_vertex_enumeration(seed):
    """H != 0 and D with n_w != n: w_k reaches u_k within the same step through
    y_k = C x_k + H w_k, and u_k = Q_{k,k} y_k can cancel D w_k (Q_{k,k} = diag(-1, 1/2)).
    Without that, w_{N-1} alone would push x_N out of |x_N| <= 0.3."""
    rng = np.random.default_rng(seed)
    A = rng.integers(-1, 2, size=(2, 2)).tolist()
    plant = qg.Plant(A, [[1, 0], [0, 1]], [[1, 0], [1, 1]], D=[[1], ["1/2"]], H=[[1], [-1]])
    structure = qg.nearest.closure(plant, qg.sensing([[1, 0], [0, 1]], horizon=3))
    control = box_control(plant, x0=[1, -1], xmax=5, umax=3, zmax=Fraction(3, 10),
                          bound=Fraction(1, 2))
    result = solve(qg.Problem(plant, structure, control=control), samples=50, rng=seed)
    status, value = vertex_reference(plant, structure, control)
    assert status == result.status == "optimal"
    assert abs(result.cost - value) <= TOL * max(1.0, value)
    check_controller(result, structure, qg.Problem(plant, structure, control=control))
    assert abs(result.slack.worst - result.margin) <= TOL
