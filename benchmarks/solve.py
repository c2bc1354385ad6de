"""Benchmark Problem 2 end to end (``qigraph.solve``: QI check, build, solve, map back,
closed-loop check) against a straightforward formulation, measured in the same run on
the same inputs, each case in a process of its own (its time and peak memory).

Plant: an n-state chain x^0 -> x^1 -> ... (A = I + 1/2 below the diagonal, B = C = D =
I, n = m = p); structure: one step of delay per hop of distance, d(a, b) = |a - b| (QI);
box constraints |x_k[i]| <= 5, |u_k[a]| <= 1/2 (``--umax``) for k < N and |x_N[i]| <=
1/10 on the terminal state; box disturbance |w_k[i]| <= 1/20; quadratic cost (input
weight 1/10).  The first input bounds and the terminal bounds are active at the optimum.

* ``qigraph``: ``qg.solve(problem, samples=1000, rng=0)`` (the sparse formulation of
  ``qigraph.synthesis.formulation``, with row generation above 400 robust rows), with
  its timings split into build, solve (cvxpy and Clarabel, summed over the rounds) and
  check;
* ``all-rows``: the same with ``rows="all"``: every robust row in one program;
* ``time-varying``: the same as ``qigraph`` on the same chain given as a time-varying
  plant (``A`` and ``B`` lists of N equal matrices): the per-time path of the stacked
  matrices, the formulation and the closed-loop check, on the same program;
* ``explicit``: the same sparse program with every free entry of Q a variable (the
  ``explicit=True`` form), solved by cvxpy and Clarabel;
* ``straightforward``: Q a full m(N+1) x p(N+1) variable with ``Q = 0`` outside S as
  equalities, the coefficients ``F @ Q @ P + G`` as a cvxpy matrix expression, and the
  absolute values as an explicit matrix ``T >= +-(F Q P + G)``; run only while it fits
  (``--memory`` GB of address space, ``--timeout`` seconds).

Every optimum is printed; those that finish must agree.

Run: ``python benchmarks/solve.py`` (the table of the docs), ``--cases 10x40`` for one
size, ``--repeat 3`` to see the spread on a shared machine.  ``--write FILE n N`` writes
the chain problem as a problem file, for the command line end to end:
``python benchmarks/solve.py --write /tmp/chain.toml 10 40`` then
``/usr/bin/time -v qigraph solve /tmp/chain.toml``.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

DEFAULT_CASES = ("4x5", "4x10", "4x20", "10x10", "10x20", "10x40", "2x20", "6x20", "8x20")


UMAX = "1/2"
"""The input bound |u_k[a]| <= UMAX (``--umax``; 1/5 makes the input bounds active along
the whole horizon, a harder program: about three times the interior-point iterations)."""


def chain_problem(n: int, N: int, umax: str | None = None):
    import qigraph as qg
    from qigraph.synthesis import Control, Disturbance, box_constraints

    A = [[1 if i == j else "1/2" if i == j + 1 else 0 for j in range(n)] for i in range(n)]
    plant = qg.Plant(A, np.eye(n, dtype=int))
    structure = qg.delays([[abs(a - b) for b in range(n)] for a in range(n)], horizon=N)
    control = Control(x0=([1, -1, "1/2", 0] * n)[:n],
                      **box_constraints(n=n, m=n, x=5, u=umax or UMAX, terminal="1/10"),
                      disturbance=Disturbance.box("1/20"),
                      input_cost=(np.eye(n) / 10).tolist())
    return qg.Problem(plant, structure, control=control)


def straightforward(problem):
    import cvxpy as cp

    from qigraph.synthesis import Stacked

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


def one(method: str, n: int, N: int, umax: str) -> dict:
    """One case in this process: timings in seconds, the optimum, the status."""
    import warnings

    import cvxpy  # noqa: F401 - imported before the clock starts, for every method
    import scipy.sparse  # noqa: F401

    import qigraph as qg
    from qigraph.synthesis import build

    warnings.simplefilter("ignore")
    start = time.perf_counter()
    problem = chain_problem(n, N, umax)
    peak = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # noqa: E731 MB
    if method == "time-varying":
        plant = problem.plant
        problem = qg.Problem(qg.Plant([plant.A] * N, [plant.B] * N), problem.structure,
                             control=problem.control)
    if method in ("qigraph", "all-rows", "time-varying"):
        r = qg.solve(problem, samples=1000, rng=0,
                     rows="all" if method == "all-rows" else "auto")
        return {"build": r.build_seconds, "solve": r.solve_seconds, "check": r.check_seconds,
                "total": time.perf_counter() - start, "cost": r.cost, "status": r.status,
                "verified": r.verified, "variables": r.variables, "rss_mb": peak(),
                "rows": f"{r.counts['robust rows']}/{r.counts['all robust rows']}",
                "rounds": r.rounds}
    if method == "explicit":
        program = build(problem.plant, problem.structure, problem.control, explicit=True)
        prob, variables = program.problem, program.variables
    else:
        prob = straightforward(problem)
        variables = sum(v.size for v in prob.variables())
    built = time.perf_counter()
    prob.solve(solver="CLARABEL")
    done = time.perf_counter()
    return {"build": built - start, "solve": done - built, "check": 0.0, "total": done - start,
            "cost": prob.value, "status": prob.status, "verified": None, "variables": variables,
            "rss_mb": peak()}


def measure(method: str, n: int, N: int, *, umax: str, memory_gb: float, timeout: float
            ) -> dict:
    """:func:`one` in a child process limited to ``memory_gb`` of address space."""
    limit = int(memory_gb * 2 ** 30)

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    start = time.perf_counter()
    try:
        done = subprocess.run([sys.executable, __file__, "--one", method, str(n), str(N), umax],
                              capture_output=True, text=True, timeout=timeout,
                              preexec_fn=cap if method == "straightforward" else None)
    except subprocess.TimeoutExpired:
        return {"failed": f"> {timeout:.0f} s"}
    wall = time.perf_counter() - start
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["?"])[-1]
        why = f"> {memory_gb:g} GB" if "MemoryError" in done.stderr or "Unable to allocate" \
            in done.stderr or "bad_alloc" in done.stderr else tail[:60]
        return {"failed": why}
    out = json.loads(done.stdout.strip().splitlines()[-1])
    out["wall"] = wall
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=list(DEFAULT_CASES), metavar="NxN",
                        help="sizes n x N (default: the table of the docs)")
    parser.add_argument("--methods", nargs="+", default=["qigraph", "all-rows", "explicit",
                                                         "straightforward"],
                        help="qigraph, all-rows, time-varying, explicit, straightforward")
    parser.add_argument("--repeat", type=int, default=1, help="runs of qigraph per case")
    parser.add_argument("--memory", type=float, default=4.0,
                        help="GB of address space for the straightforward formulation")
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--umax", default=UMAX, help=f"the input bound (default {UMAX})")
    parser.add_argument("--one", nargs=4, metavar=("METHOD", "n", "N", "UMAX"),
                        help=argparse.SUPPRESS)
    parser.add_argument("--write", nargs=3, metavar=("FILE", "n", "N"),
                        help="write the n-state chain with horizon N as a problem file")
    args = parser.parse_args()
    if args.write:
        import qigraph as qg

        qg.dump(chain_problem(int(args.write[1]), int(args.write[2]), args.umax), args.write[0])
        print(f"wrote {args.write[0]}")
        return
    if args.one:
        print(json.dumps(one(args.one[0], int(args.one[1]), int(args.one[2]), args.one[3])))
        return
    print("each case in its own process: RSS is its peak (ru_maxrss); wall includes start-up")
    print(f"{'n':>3} {'N':>3} {'method':<16} {'variables':>9} {'build':>7} {'solve':>8} "
          f"{'check':>6} {'total':>8} {'wall':>8} {'RSS MB':>7}  status, optimum")
    for case in args.cases:
        n, N = map(int, case.lower().split("x"))
        reference = None
        for method in args.methods:
            runs = args.repeat if method in ("qigraph", "all-rows", "time-varying") else 1
            for _ in range(runs):
                r = measure(method, n, N, umax=args.umax, memory_gb=args.memory,
                            timeout=args.timeout)
                if "failed" in r:
                    print(f"{n:>3} {N:>3} {method:<16} {'':>9} {'':>7} {'':>8} {'':>6} "
                          f"{'':>8} {'':>8} {'':>7}  did not finish: {r['failed']}")
                    continue
                if reference is None and r["cost"] is not None:
                    reference = r["cost"]
                elif r["cost"] is not None and reference is not None:
                    assert abs(r["cost"] - reference) <= 1e-5 * max(1.0, abs(reference)), (
                        method, r["cost"], reference)
                flag = "" if r["verified"] in (None, True) else " NOT verified"
                if "rows" in r:
                    flag += f" ({r['rows']} rows, {r['rounds']} round{'s' * (r['rounds'] > 1)})"
                print(f"{n:>3} {N:>3} {method:<16} {r['variables']:>9} {r['build']:>6.2f}s "
                      f"{r['solve']:>7.2f}s {r['check']:>5.2f}s {r['total']:>7.2f}s "
                      f"{r['wall']:>7.2f}s {r['rss_mb']:>7.0f}  {r['status']}, "
                      f"{'no optimum' if r['cost'] is None else format(r['cost'], '.6g')}"
                      f"{flag}", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    main()
