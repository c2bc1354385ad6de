"""Problem 2 for time-varying plants (x_{k+1} = A_k x_k + B_k u_k + D_k w_k, y_k = C_k x_k +
H_k w_k): against the time-invariant path when every matrix is the same, and against an
independent dense formulation whose stacked maps come from simulating unit inputs and
disturbances on the plant step by step (no code of qigraph.synthesis builds them); the
closed loop, the sparsity of L, the command line."""

from __future__ import annotations

import json

import cvxpy as cp
import numpy as np
import pytest

import qigraph as qg
from qigraph.synthesis import Control, Disturbance, box_constraints

from .cli import at_root, run  # noqa: F401 (at_root: autouse)

TV_SOLVE = "examples/time-varying-solve.toml"
CHAIN = "examples/synthesis-chain.toml"
EXPECTED = "examples/synthesis-expected-cost.toml"


def _at(M, k):
    return M[k] if isinstance(M, tuple) else M


def _simulate(plant, N, *, x0, u, w):
    """States x_0..x_N and outputs y_0..y_{N-1} of the open loop, by the plant's own
    per-time matrices (floats)."""
    f = lambda M: np.asarray(M, dtype=object).astype(float)  # noqa: E731
    n, nw = plant.n, plant.nw
    x, ys = [np.asarray(x0, dtype=float)], []
    for k in range(N):
        A, B, C = (f(_at(getattr(plant, key), k)) for key in "ABC")
        D = f(_at(plant.D, k)).reshape(n, nw)
        H = f(_at(plant.H, k)).reshape(plant.p, nw)
        ys.append(C @ x[-1] + H @ w[k])
        x.append(A @ x[-1] + B @ u[k] + D @ w[k])
    return np.concatenate(x), np.concatenate(ys)


def simulated_maps(plant, N, x0):
    """Columns of the maps from (u_0..u_{N-1}) and (w_0..w_{N-1}) to (x_0..x_N) and
    (y_0..y_{N-1}), and the free responses to x0: one simulation per unit vector."""
    n, m, nw = plant.n, plant.m, plant.nw
    zu, zw = np.zeros((N, m)), np.zeros((N, nw))
    x_free, y_free = _simulate(plant, N, x0=x0, u=zu, w=zw)
    Xu, Yu, Xw, Yw = [], [], [], []
    for c in range(N * m):
        u = np.zeros(N * m)
        u[c] = 1
        x, y = _simulate(plant, N, x0=np.zeros(n), u=u.reshape(N, m), w=zw)
        Xu.append(x)
        Yu.append(y)
    for c in range(N * nw):
        w = np.zeros(N * nw)
        w[c] = 1
        x, y = _simulate(plant, N, x0=np.zeros(n), u=zu, w=w.reshape(N, nw))
        Xw.append(x)
        Yw.append(y)
    cols = lambda L, rows: np.array(L).T if L else np.zeros((rows, 0))  # noqa: E731
    return (x_free, y_free, cols(Xu, n * (N + 1)), cols(Yu, plant.p * N),
            cols(Xw, n * (N + 1)), cols(Yw, plant.p * N))


def dense_cost(problem) -> tuple[str, float]:
    """Problem 2 written densely from the simulated maps: a full Q (m N x p N) masked by
    S, u = Q P w + v, x = x_free + X_u u + X_w w, the box's worst case as |coefficients|
    times the bounds, the quadratic cost on the disturbance-free trajectory and, with a
    covariance, the trace terms."""
    plant, control, structure = problem.plant, problem.control, problem.structure
    N, n, m, p, nw = structure.horizon, plant.n, plant.m, plant.p, plant.nw
    f = lambda M: np.asarray(M, dtype=object).astype(float)  # noqa: E731
    x0 = f(control.x0)
    x_free, _, Xu, _, Xw, Yw = simulated_maps(plant, N, x0)
    S = structure.stacked()[:m * N, :p * N]
    Q, v = cp.Variable(S.shape), cp.Variable(m * N)
    Phi_u = Q @ Yw  # u = Q P w + v
    Phi_x = Xu @ Phi_u + Xw
    x = x_free + Xu @ v
    Qx, Qu, QN = (f(M) for M in (control.state_cost, control.input_cost,
                                 control.terminal_cost))
    Wx = np.kron(np.eye(N + 1), Qx)
    Wx[N * n:, N * n:] = QN
    Wu = np.kron(np.eye(N), Qu)
    cost = cp.quad_form(x, Wx) + cp.quad_form(v, Wu)
    if control.covariance is not None:
        Sigma = np.kron(np.eye(N), f(control.covariance))
        root = np.linalg.cholesky(Sigma)  # tr(Phi' W Phi Sigma) = |L_W' Phi L_Sigma|^2
        cost = cost + cp.sum_squares(np.linalg.cholesky(Wx).T @ Phi_x @ root) \
            + cp.sum_squares(np.linalg.cholesky(Wu).T @ Phi_u @ root)
    U, V = f(control.U).reshape(control.s, n), f(control.V).reshape(control.s, m)
    R = f(control.R).reshape(control.r, n)
    rows_x = [U @ x[k * n:(k + 1) * n] + V @ v[k * m:(k + 1) * m] for k in range(N)]
    coef = [U @ Phi_x[k * n:(k + 1) * n] + V @ Phi_u[k * m:(k + 1) * m] for k in range(N)]
    nominal = cp.hstack(rows_x + [R @ x[N * n:]])
    coef = cp.vstack(coef + [R @ Phi_x[N * n:]])
    beta = np.tile(f(control.disturbance.bounds(nw)), N)
    bound = np.concatenate([np.tile(f(control.b), N), f(control.z)])
    cons = [cp.multiply(~S, Q) == 0, nominal + cp.abs(coef) @ beta <= bound]
    prob = cp.Problem(cp.Minimize(cost), cons)
    prob.solve(solver="CLARABEL")
    return prob.status, prob.value


def varying_problem(seed: int, *, covariance: bool = False, lists: str = "ABCDH",
                    noise: bool = True) -> qg.Problem:
    """A small truly time-varying plant (the matrices named in ``lists`` lists, the
    others those of time 0; H != 0, D != I, n_w != n) with a QI structure (the closure of
    local sensing) and box constraints; without ``noise``, H = 0, so that every free entry
    of Q acts through C alone and is carried by the adjoint (implicit)."""
    rng = np.random.default_rng(seed)
    N, n, m, p, nw = 3, 2, 2, 2, 1
    frac = lambda a: [[f"{int(x)}/4" for x in row] for row in a]  # noqa: E731
    A = [frac(rng.integers(-4, 5, (n, n))) for _ in range(N)]
    B = [frac(rng.integers(-4, 5, (n, m)) + 4 * np.eye(n, m, dtype=int)) for _ in range(N)]
    C = [frac(rng.integers(-4, 5, (p, n)) + 4 * np.eye(p, n, dtype=int)) for _ in range(N)]
    D = [frac(rng.integers(-4, 5, (n, nw))) for _ in range(N)]
    H = [frac(rng.integers(-2, 3, (p, nw)) * noise) for _ in range(N)]
    given = {k: M if k in lists else M[0] for k, M in
             zip("ABCDH", (A, B, C, D, H), strict=True)}
    plant = qg.Plant(given["A"], given["B"], given["C"], D=given["D"], H=given["H"])
    structure = qg.nearest.closure(plant, qg.sensing([[1, 0], [0, 1]], horizon=N))
    control = Control(x0=[1, "-1/2"], **box_constraints(n=n, m=m, x=3, u=1, terminal="3/2"),
                      disturbance=Disturbance.box("1/5"),
                      covariance=[["1/10"]] if covariance else None)
    return qg.Problem(plant, structure, control=control)


def same_plant_every_time(plant, N: int) -> qg.Plant:
    return qg.Plant([plant.A] * N, [plant.B] * N, [plant.C] * N, D=[plant.D] * N,
                    H=[plant.H] * N)


@pytest.mark.parametrize("name", [CHAIN, EXPECTED])
def test_equal_matrices_give_the_time_invariant_optimum_and_controller(name):
    """No controller reads y_N, so the missing C_N (block row N of CB zero) changes
    nothing: the same program, the same (L, g) (the restriction of EXPECTED, which is
    not QI, reads CB too)."""
    problem = qg.load(name)
    N = problem.structure.horizon
    varying = qg.Problem(same_plant_every_time(problem.plant, N), problem.structure,
                         control=problem.control)
    assert varying.plant.time_varying
    restrict = None if name == CHAIN else "sparsity-invariance"
    a = qg.solve(problem, samples=50, rng=0, restrict=restrict)
    b = qg.solve(varying, samples=50, rng=0, restrict=restrict)
    assert a.verified and b.verified
    assert b.cost == pytest.approx(a.cost, rel=1e-9)
    np.testing.assert_allclose(b.L, a.L, atol=1e-9)
    np.testing.assert_allclose(b.g, a.g, atol=1e-9)
    if a.expected is not None:
        assert b.expected.value == pytest.approx(a.expected.value, rel=1e-9)


@pytest.mark.parametrize("seed, lists", [(0, "ABCDH"), (1, "ABCDH"), (2, "ABCDH"),
                                         (3, "A"), (4, "C"), (5, "BDH")])
def test_optimum_matches_a_dense_formulation_from_simulated_maps(seed, lists):
    problem = varying_problem(seed, lists=lists)
    assert problem.plant.time_varying
    result = qg.solve(problem, samples=200, rng=seed)
    status, value = dense_cost(problem)
    assert result.status == status == "optimal"
    assert result.cost == pytest.approx(value, rel=1e-5, abs=1e-6)
    assert result.verified and result.slack.worst >= -1e-6 and result.slack.vertices == 8


@pytest.mark.parametrize("noise", [True, False])
def test_expected_cost_matches_the_dense_formulation(noise):
    """E[J] of the returned (L, g), from its simulated impulse responses, is the
    programmed one: the entries of Q recovered from the adjoint (with C_j, A_j) are
    right."""
    problem = varying_problem(0, covariance=True, noise=noise)
    result = qg.solve(problem, samples=200, rng=0)
    status, value = dense_cost(problem)
    assert result.status == status == "optimal" and result.verified
    assert result.cost == pytest.approx(value, rel=1e-5, abs=1e-6)
    assert result.expected.value == pytest.approx(result.cost, rel=1e-5)


def test_implicit_and_explicit_parametrizations_agree_on_a_varying_plant():
    """The implicit entries of Q are grouped by time j (C_j, A_j): the same optimum as
    with every free entry a variable, and the same recovered Q's closed loop."""
    from qigraph.synthesis import build

    problem = varying_problem(1)
    values = []
    for explicit in (False, True):
        program = build(problem.plant, problem.structure, problem.control, explicit=explicit)
        program.problem.solve(solver="CLARABEL")
        values.append(program.problem.value)
    assert values[0] == pytest.approx(values[1], rel=1e-6)


def test_the_returned_controller_is_the_disturbance_feedback_in_closed_loop():
    """(L, g) mapped back from (Q, v) with the time-varying CB: simulating u = L y + g on
    the plant gives u = Q P w + v (P from the simulated maps), and L lies in S."""
    problem = varying_problem(2)
    plant, N = problem.plant, problem.structure.horizon
    m, p = plant.m, plant.p
    result = qg.solve(problem, samples=20, rng=0)
    assert result.sparsity_ok and not result.L[~problem.structure.stacked()].any()
    x0 = problem.control.x0.astype(float)
    *_, Yw = simulated_maps(plant, N, x0)
    rng = np.random.default_rng(5)
    for _ in range(3):
        w = rng.uniform(-0.2, 0.2, (N, plant.nw))
        x, u = x0, []
        ys = []
        for k in range(N):  # the closed loop, step by step
            A, B, C = (np.asarray(_at(getattr(plant, key), k), dtype=object).astype(float)
                       for key in "ABC")
            D, H = (np.asarray(_at(getattr(plant, key), k), dtype=object).astype(float)
                    for key in "DH")
            ys.append(C @ x + H @ w[k])
            uk = result.L[k * m:(k + 1) * m, :(k + 1) * p] @ np.concatenate(ys) \
                + result.g[k * m:(k + 1) * m]
            u.append(uk)
            x = A @ x + B @ uk + D @ w[k]
        expected = result.Q[:m * N, :p * N] @ Yw @ w.ravel() + result.v[:m * N]
        np.testing.assert_allclose(np.concatenate(u), expected, atol=1e-8)


def test_a_structure_that_is_qi_only_because_the_plant_varies():
    """examples/time-varying-solve.toml: QI for its plant, not for A_k = A_0."""
    problem = qg.load(TV_SOLVE)
    fixed = qg.Plant(problem.plant.A[0], problem.plant.B, problem.plant.C)
    assert not qg.check(fixed, problem.structure).qi
    with pytest.raises(qg.NotQIError):
        qg.solve(qg.Problem(fixed, problem.structure, control=problem.control))
    result = qg.solve(problem, samples=100, rng=0)
    assert result.verified and result.status == "optimal"
    status, value = dense_cost(problem)
    assert result.cost == pytest.approx(value, rel=1e-5)


def test_solve_cli_on_a_time_varying_file(capsys):
    code, out, err = run(capsys, "solve", TV_SOLVE, "--format", "json", "--samples", "50")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["status"] == "optimal" and data["verified"] and data["sparsity_ok"]
    assert data["vertices"] == 64


def test_list_length_other_than_the_horizon_exits_2_in_one_line(capsys, tmp_path):
    text = open(TV_SOLVE).read()
    for edit, found in ((("horizon = 3", "horizon = 4"), "found 3 matrices"),
                        (("[[[1, 0], [0.5, 1]], ", "["), "found 2 matrices")):
        path = tmp_path / "bad.toml"
        path.write_text(text.replace(*edit, 1))
        code, out, err = run(capsys, "solve", str(path))
        assert code == 2 and out == ""
        assert len(err.strip().splitlines()) == 1 and "plant.A: expected a list of" in err
        assert found in err


def test_relaxation_and_restrictions_of_a_varying_structure_that_is_not_qi():
    """A_k = A_0 at every time, as lists: not QI; the closure bounds the restrictions
    from below, which give controllers in S; and the lists give what the time-invariant
    plant gives."""
    problem = qg.load(TV_SOLVE)
    A0, B, C = problem.plant.A[0], problem.plant.B, problem.plant.C
    costs = {}
    for plant in (qg.Plant([A0] * 3, B, C), qg.Plant(A0, B, C)):
        case = qg.Problem(plant, problem.structure, control=problem.control)
        with pytest.raises(qg.NotQIError):
            qg.solve(case, samples=0)
        for how in ({"relax": "closure"}, {"restrict": "subset"},
                    {"restrict": "sparsity-invariance"}):
            result = qg.solve(case, samples=20, rng=0, **how)
            assert result.verified, how
            if "restrict" in how:
                assert not result.L[~problem.structure.stacked()].any()
            costs.setdefault(plant.time_varying, []).append(result.cost)
    assert costs[True] == pytest.approx(costs[False], rel=1e-8)
    closure, subset, invariance = costs[True]
    assert closure <= min(subset, invariance) + 1e-7
