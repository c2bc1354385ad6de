"""Benchmark building and solving Problem 2 (``qigraph.synthesis.build``) against a
straightforward formulation, measured in the same run on the same inputs.

Plant: a four-state chain x^0 -> x^1 -> x^2 -> x^3 (n = m = p = 4, B = C = I); structure:
communication delays |a - b| (one hop per step), QI; constraints |x_k[i]| <= 5,
|u_k[a]| <= 2, |x_N[i]| <= 1; box disturbance |w_k[i]| <= 0.05; quadratic cost.

* ``qigraph``: Q parametrized by its free entries (a vector of length nnz(S)), the
  coefficients of w one sparse matrix times it, the box's support function as a
  weighted 1-norm of them;
* ``straightforward``: Q a full m(N+1) x p(N+1) variable with ``Q = 0`` outside S as
  equality constraints, the coefficients ``F @ Q @ P + G`` as a cvxpy matrix expression,
  and the absolute values as an explicit auxiliary matrix ``T >= +-(F Q P + G)``.

"build" is constructing the cvxpy problem (and, for qigraph, the stacked matrices);
"solve" is ``problem.solve(solver="CLARABEL")``, which includes cvxpy's compilation.
Both optima are printed and must agree.

Run: ``python benchmarks/solve.py`` (``--horizons 5 10`` for fewer).
"""

from __future__ import annotations

import argparse
import time

import cvxpy as cp
import numpy as np

import qigraph as qg
from qigraph.synthesis import Control, Disturbance, Stacked, build


def chain_problem(N: int) -> qg.Problem:
    n = 4
    A = [[1 if i == j else "1/2" if i == j + 1 else 0 for j in range(n)] for i in range(n)]
    plant = qg.Plant(A, np.eye(n, dtype=int))
    structure = qg.delays([[abs(a - b) for b in range(n)] for a in range(n)], horizon=N)
    eye = np.eye(n, dtype=int)
    zero = np.zeros((2 * n, n), dtype=int)
    control = Control(x0=[1, -1, "1/2", 0], U=np.vstack([eye, -eye, zero]).tolist(),
                      V=np.vstack([zero, eye, -eye]).tolist(), b=[5] * (2 * n) + [2] * (2 * n),
                      R=np.vstack([eye, -eye]).tolist(), z=[1] * (2 * n),
                      disturbance=Disturbance.box("1/20"),
                      input_cost=(np.eye(n) / 10).tolist())
    return qg.Problem(plant, structure, control=control)


def straightforward(problem: qg.Problem) -> cp.Problem:
    plant, structure, control = problem.plant, problem.structure, problem.control
    N, m, nw = structure.horizon, plant.m, plant.nw
    st = Stacked(plant, control, horizon=N)
    F, G, P, c = (st.numeric(k) for k in ("F", "G", "P", "c"))
    S = structure.stacked()
    Q = cp.Variable(S.shape)
    v = cp.Variable(m * (N + 1))
    coeff = F @ Q @ P[:, :N * nw] + G[:, :N * nw]
    T = cp.Variable(coeff.shape)
    beta = np.tile(control.disturbance.bounds(nw).astype(float), N)
    x = st.numeric("A") @ control.x0.astype(float) + st.numeric("B") @ v
    Qx = np.kron(np.eye(N + 1), control.state_cost.astype(float))
    Qu = np.kron(np.eye(N + 1), control.input_cost.astype(float))
    cost = cp.quad_form(x, Qx, assume_PSD=True) + cp.quad_form(v, Qu, assume_PSD=True)
    cons = [cp.multiply(~S, Q) == 0, v[m * N:] == 0, T >= coeff, T >= -coeff,
            F @ v + T @ beta <= c]
    return cp.Problem(cp.Minimize(cost), cons)


def measure(make) -> tuple[float, float, float]:
    start = time.perf_counter()
    prob = make()
    built = time.perf_counter()
    prob.solve(solver="CLARABEL")
    done = time.perf_counter()
    assert prob.status == "optimal", prob.status
    return built - start, done - built, float(prob.value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--horizons", type=int, nargs="+", default=[5, 10, 20])
    args = parser.parse_args()
    print(f"{'N':>3} {'nnz(S)':>7} | {'qigraph build':>13} {'solve':>7} {'total':>7} | "
          f"{'straightforward build':>21} {'solve':>7} {'total':>7} | {'ratio':>6} | optimum")
    for N in args.horizons:
        problem = chain_problem(N)
        plant, structure, control = problem.plant, problem.structure, problem.control
        ours = measure(lambda: build(plant, structure, control).problem)  # noqa: B023
        base = measure(lambda: straightforward(problem))  # noqa: B023
        assert abs(ours[2] - base[2]) <= 1e-5 * max(1.0, abs(base[2])), (ours[2], base[2])
        t_ours, t_base = ours[0] + ours[1], base[0] + base[1]
        print(f"{N:>3} {int(structure.stacked().sum()):>7} | {ours[0]:>12.2f}s {ours[1]:>6.2f}s "
              f"{t_ours:>6.2f}s | {base[0]:>20.2f}s {base[1]:>6.2f}s {t_base:>6.2f}s | "
              f"{t_base / t_ours:>5.1f}x | {ours[2]:.6g}")


if __name__ == "__main__":
    main()
