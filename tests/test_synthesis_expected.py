r"""The expected cost E[J] (``[control.cost] covariance``) against an independent
formulation: a full Q masked by S, the closed-loop maps Phi_u = Q P and
Phi_x = E_B Q P + E_D formed as dense cvxpy expressions from the stacked matrices, the
trace terms as Frobenius norms ``|W^(1/2) Phi Sigma_N^(1/2)|^2``, and the robust rows
with explicit absolute values.  Also: the returned controller's E[J] from its simulated
impulse responses, and the sampled mean within its standard error."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import cvxpy as cp
import numpy as np
import pytest

import qigraph as qg
from qigraph.synthesis import Control, Disturbance, Stacked, expected_cost

ROOT = Path(__file__).resolve().parents[1]
EXPECTED = ROOT / "examples" / "synthesis-expected-cost.toml"
CHAIN = ROOT / "examples" / "synthesis-chain.toml"


def _root(M: np.ndarray) -> np.ndarray:
    vals, vecs = np.linalg.eigh(M)
    return (vecs * np.sqrt(np.clip(vals, 0, None))) @ vecs.T


def dense_expected(problem, structure) -> tuple[str, float]:
    """Problem 2 with E[J], written out densely (shares no code with the formulation)."""
    plant, control = problem.plant, problem.control
    N, n, m, nw = structure.horizon, plant.n, plant.m, plant.nw
    st = Stacked(plant, control, horizon=N)
    F, G, P, c, EB, ED, Ax = (st.numeric(k) for k in ("F", "G", "P", "c", "B", "E_D", "A"))
    cw = N * nw
    S = structure.stacked()
    Q = cp.Variable(S.shape)
    v = cp.Variable(m * (N + 1))
    Phi_u = Q @ P[:, :cw]
    Phi_x = EB @ Phi_u + ED[:, :cw]
    x = Ax @ control.x0.astype(float) + EB @ v
    Qx, Qu, QN = (M.astype(float) for M in (control.state_cost, control.input_cost,
                                           control.terminal_cost))
    Wx = np.kron(np.eye(N + 1), Qx)
    Wx[N * n:, N * n:] = QN
    Wu = np.kron(np.eye(N + 1), Qu)
    Wu[N * m:, N * m:] = 0  # u_N = 0
    Sigma = np.kron(np.eye(N), control.covariance.astype(float))
    root = _root(Sigma)
    cost = (cp.quad_form(x, Wx) + cp.quad_form(v, Wu)
            + cp.sum_squares(_root(Wx) @ Phi_x @ root) + cp.sum_squares(_root(Wu) @ Phi_u @ root))
    coef = F @ Q @ P[:, :cw] + G[:, :cw]
    T = cp.Variable(coef.shape)
    beta = np.tile(control.disturbance.bounds(nw).astype(float), N)
    cons = [cp.multiply(~S, Q) == 0, v[m * N:] == 0, T >= coef, T >= -coef,
            F @ v + T @ beta <= c]
    prob = cp.Problem(cp.Minimize(cost), cons)
    prob.solve(solver="CLARABEL")
    return prob.status, prob.value


def with_covariance(problem, covariance) -> qg.Problem:
    c = problem.control
    control = Control(x0=c.x0, U=c.U, V=c.V, b=c.b, R=c.R, z=c.z, disturbance=c.disturbance,
                      state_cost=c.state_cost, input_cost=c.input_cost,
                      terminal_cost=c.terminal_cost, covariance=covariance)
    return qg.Problem(problem.plant, problem.structure, control=control)


def noisy_plant_problem() -> qg.Problem:
    """H != 0 (w_k reaches u_k through y_k), n_w != n, a full covariance."""
    plant = qg.Plant([[1, "1/2"], [0, "9/10"]], [[1, 0], [0, 1]], [[1, 0], [1, 1]],
                     D=[[1], ["1/2"]], H=[["1/2"], [-1]])
    structure = qg.nearest.closure(plant, qg.sensing([[1, 0], [0, 1]], horizon=3))
    eye = np.eye(2, dtype=int)
    control = Control(x0=[1, -1], U=np.vstack([eye, -eye, 0 * eye, 0 * eye]).tolist(),
                      V=np.vstack([0 * eye, 0 * eye, eye, -eye]).tolist(), b=[3] * 4 + [2] * 4,
                      R=np.vstack([eye, -eye]).tolist(), z=["1/2"] * 4,
                      disturbance=Disturbance.box("1/5"),
                      input_cost=[["1/10", 0], [0, "1/10"]], covariance=[["1/50"]])
    return qg.Problem(plant, structure, control=control)


CASES = {
    "chain, diagonal covariance": lambda: with_covariance(
        qg.load(CHAIN), [["1/100", 0, 0], [0, "1/100", 0], [0, 0, "1/100"]]),
    "chain, full covariance": lambda: with_covariance(
        qg.load(CHAIN), [["1/50", "1/100", 0], ["1/100", "1/50", "1/200"], [0, "1/200", "1/50"]]),
    "noisy outputs": noisy_plant_problem,
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_expected_cost_matches_the_dense_formulation(name):
    problem = CASES[name]()
    result = qg.solve(problem, samples=4000, rng=3)
    status, value = dense_expected(problem, result.structure)
    assert result.verified and status == "optimal"
    assert result.cost == pytest.approx(value, rel=1e-6, abs=1e-8)
    # the returned (L, g), evaluated outside the program: impulse responses ...
    assert result.expected.value == pytest.approx(result.cost, rel=1e-6)
    # ... and the sampled mean, within five standard errors
    e = result.expected
    assert abs(e.mean - e.value) <= 5 * e.standard_error
    assert e.nominal < e.value  # the trace terms are positive here


def test_the_disturbance_free_cost_is_the_covariance_free_optimum_part():
    """E[J] = J(disturbance-free) + trace terms; with Sigma = 0 they vanish."""
    problem = with_covariance(qg.load(CHAIN), [[0, 0, 0], [0, 0, 0], [0, 0, 0]])
    result = qg.solve(problem, samples=10, rng=0)
    assert result.cost == pytest.approx(1.809002, rel=1e-5)
    assert result.expected.value == pytest.approx(result.expected.nominal, rel=1e-9)


def test_information_now_has_a_price():
    """The example of the docs: the closure, a maximal QI subset and sparsity invariance
    cost the same without the covariance and differ with it."""
    from qigraph.synthesis.bracket import bracket

    problem = qg.load(EXPECTED)
    b = bracket(problem, samples=10, rng=0)
    costs = {k: r.cost for k, r in b.results.items()}
    assert costs["closure"] < costs["subset"] < costs["sparsity-invariance"]
    assert costs["closure"] == pytest.approx(1.72198049, rel=1e-6)
    assert b.lower == costs["closure"] and b.upper == costs["subset"] and b.tighter == "subset"
    free = with_covariance(problem, None)
    nominal = {k: r.cost for k, r in bracket(free, samples=10, rng=0).results.items()}
    assert max(nominal.values()) - min(nominal.values()) <= 1e-6
    assert nominal["closure"] == pytest.approx(b.results["closure"].expected.nominal, rel=1e-6)


def test_expected_cost_of_a_closed_loop_by_hand():
    """x_{k+1} = x_k + u_k + w_k, u_k = -y_k (L = -1 on the diagonal), N = 2: x_1 = w_0,
    u_1 = -w_0, x_2 = w_1; E[J] = x0^2 + u0^2 + E[x1^2 + u1^2 + x2^2] = 1 + 1 + 3 s."""
    plant = qg.Plant([[1]], [[1]])
    ctl = Control(x0=[1], U=[[1]], V=[[0]], b=[9], disturbance=Disturbance.box(1),
                  covariance=[[Fraction(1, 4)]])
    L = np.diag([-1.0, -1.0, 0.0])
    g = np.zeros(3)
    assert expected_cost(plant, ctl, L=L, g=g, horizon=2, covariance=ctl.covariance).value == \
        pytest.approx(2 + 3 / 4)
