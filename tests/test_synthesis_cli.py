"""``qigraph solve`` (DESIGN.md, Command line): exit 0 solved, 1 refused (not QI,
infeasible), 2 bad input; the JSON object; the plot; the ``[control]`` table read
exactly, written back, and every bad input named with file, key, expected and found."""

from __future__ import annotations

import json
from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest

import qigraph as qg
from qigraph.cli import main

from .cli import ROOT, at_root, run  # noqa: F401 (at_root: autouse)

CHAIN = "examples/synthesis-chain.toml"
NOT_QI = "examples/synthesis-not-qi.toml"


def test_solve_text_report(capsys):
    code, out, err = run(capsys, "solve", CHAIN, "--samples", "100")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == f"{CHAIN}: optimal, cost 1.809"
    assert "the structure is QI (exact arithmetic), so this is the global optimum" in lines[1]
    assert "100 sampled sequences (seed 0) and all 4096 vertices of W^4" in out
    assert "L in Sparse(S): max |L| outside it before zeroing 0 " in out
    assert "    g_3 = [" in out


def test_solve_json_has_the_design_keys_and_shapes(capsys):
    code, out, err = run(capsys, "solve", CHAIN, "--format", "json", "--samples", "10",
                         "--seed", "3")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert {"status", "cost", "L", "g", "Q", "v", "worst_slack", "seed"} <= set(data)
    assert data["status"] == "optimal" and data["seed"] == 3
    m, p, N = 3, 3, 4
    assert np.array(data["L"]).shape == (m * (N + 1), p * (N + 1))
    assert np.array(data["g"]).shape == (m * (N + 1),)
    S = qg.load(CHAIN).structure.stacked()
    assert not np.array(data["L"])[~S].any()
    assert data["worst_slack"] >= -1e-6


def test_plot_is_written(capsys, tmp_path):
    target = tmp_path / "tubes.png"
    code, _, err = run(capsys, "solve", CHAIN, "--plot", str(target), "--samples", "50")
    assert code == 0 and err == ""
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_not_qi_is_refused_with_exit_1_naming_the_violation(capsys):
    code, out, err = run(capsys, "solve", NOT_QI)
    assert code == 1 and err == ""
    assert out.startswith(f"{NOT_QI}: refused: the structure is not QI")
    assert "S_{2,2} Delta_0 S_{1,0} <= S_{2,0} fails at S_{2,0}[0, 2]" in out
    assert "input 0 at time 2 knows output 1 at time 2" in out
    code, out, _ = run(capsys, "solve", NOT_QI, "--format", "json")
    data = json.loads(out)
    assert code == 1 and data["status"] == "not_qi" and data["violations"][0]["k"] == 2


@pytest.mark.parametrize("option, words", [
    (["--relax", "closure"], "the cost is a LOWER BOUND"),
    (["--restrict", "subset"], "a feasible structured controller"),
])
def test_relax_and_restrict(capsys, option, words):
    code, out, err = run(capsys, "solve", NOT_QI, *option, "--samples", "20")
    assert code == 0 and err == ""
    assert words in out.splitlines()[1]


def test_relax_and_restrict_are_exclusive(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["solve", NOT_QI, "--relax", "closure", "--restrict", "subset"])
    assert exc.value.code == 2
    capsys.readouterr()


def test_infeasible_exits_1_and_names_the_rows(capsys, tmp_path):
    text = (ROOT / CHAIN).read_text().replace("z = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]",
                                               "z = [0.05, 0.05, 0.05, 0.05, 0.05, 0.05]")
    path = tmp_path / "tight.toml"
    path.write_text(text)
    code, out, err = run(capsys, "solve", str(path))
    assert code == 1 and err == ""
    assert out.splitlines()[0] == f"{path}: infeasible (solver CLARABEL): no controller"
    assert "6 constraints cannot hold for every disturbance" in out
    assert "row 0 of R x_4 <= z: violated by" in out


def test_control_round_trips_exactly(tmp_path):
    problem = qg.load(ROOT / CHAIN)
    assert problem.control.x0[1] == Fraction(-1, 2)
    assert problem.control.input_cost[0, 0] == Fraction(1, 10)
    for suffix in (".toml", ".json"):
        path = tmp_path / f"again{suffix}"
        qg.dump(problem, path)
        again = qg.load(path)
        assert again.control == problem.control and again.plant == problem.plant
    ball = qg.Problem(problem.plant, problem.structure, control=qg.Control(
        x0=[0, 0, 0], U=[[1, 0, 0]], V=[[0, 0, 0]], b=[1],
        disturbance=qg.Disturbance.ball("1/3")))
    poly = qg.Problem(problem.plant, problem.structure, control=qg.Control(
        x0=[0, 0, 0], U=[[1, 0, 0]], V=[[0, 0, 0]], b=[1],
        disturbance=qg.Disturbance.polytope([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, -1, -1]],
                                            [1, 1, 1, 1])))
    for prob in (ball, poly):
        path = tmp_path / "set.toml"
        qg.dump(prob, path)
        assert qg.load(path).control == prob.control


def test_file_without_control_exits_2(capsys):
    code, out, err = run(capsys, "solve", "examples/paper-example-1.toml")
    assert code == 2 and out == ""
    assert err == ("qigraph: error: examples/paper-example-1.toml: control: expected a "
                   "[control] section (x0, constraints, disturbance) for qigraph solve, "
                   "found nothing (missing)\n")


def test_unknown_solver_exits_2(capsys):
    code, _, err = run(capsys, "solve", CHAIN, "--solver", "NOPE")
    assert code == 2 and "solver: expected one of the installed cvxpy solvers" in err


def test_negative_seed_exits_2_without_a_traceback(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["solve", CHAIN, "--seed", "-1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err == ("qigraph: error: qigraph solve: argument --seed: expected an integer >= 0, "
                   "found '-1' (see qigraph solve --help)\n")


def test_a_solver_that_cannot_take_the_program_says_why(capsys):
    if "SCIPY" not in cp.installed_solvers():
        pytest.skip("SciPy's LP solvers are not available to cvxpy")
    code, out, err = run(capsys, "solve", CHAIN, "--solver", "SCIPY", "--samples", "10")
    assert code == 1 and err == ""
    assert out.splitlines() == [f"{CHAIN}: solver_error (solver SCIPY): no controller",
                                "  the solver says: The solver SCIPY cannot solve this problem."]


def test_solver_banners_do_not_reach_standard_output(capfd):
    """HiGHS prints a banner from C++ on file descriptor 1: the JSON must stay parseable."""
    if "HIGHS" not in cp.installed_solvers():
        pytest.skip("HiGHS is not installed")
    code = main(["solve", CHAIN, "--solver", "HIGHS", "--format", "json", "--samples", "10"])
    out, err = capfd.readouterr()
    assert code == 0
    assert json.loads(out)["status"] == "optimal"
    assert "HiGHS" in err


GOOD = (ROOT / CHAIN).read_text()


def _replace(old: str, new: str) -> str:
    assert old in GOOD, old
    return GOOD.replace(old, new, 1)


BAD_CONTROL = [
    # (the file's text, the message after "qigraph: error: FILE: ")
    (_replace("x0 = [1, -0.5, 0.5]", "x0 = [1, -0.5]"),
     "control.x0: expected 3 entries (n = 3 states of the plant), found 2 entries"),
    (_replace("x0 = [1, -0.5, 0.5]", 'x0 = [1, "a", 0.5]'),
     "control.x0[1]: expected a number or an exact rational string such as \"1/3\", found 'a'"),
    (_replace("x0 = [1, -0.5, 0.5]", "x0 = [1, nan, 0.5]"),
     "control.x0[1]: expected a finite number, found nan"),
    # exact rationals, but beyond the solver's floating point
    (_replace("x0 = [1, -0.5, 0.5]", "x0 = [1, -0.5, 1e400]"),
     "control.x0[2]: expected a number within floating-point range (|x| <= 1.8e308) for the "
     "solver, found about 1.000e+400"),
    (_replace("b = [2, 2, 2, 2, 2, 2, 0.5,", "b = [2, 2, 2, 2, 2, -1e999, 0.5,"),
     "control.constraints.b[5]: expected a number within floating-point range (|x| <= "
     "1.8e308) for the solver, found about -1.000e+999"),
    (_replace("A = [[1, 0, 0], [0.5, 1, 0], [0, 0.5, 1]]", "A = [[1e200, 0, 0], [0.5, 1, 0], "
              "[0, 0.5, 1]]"),
     "plant: expected stacked matrices within floating-point range (|x| <= 1.8e308) for the "
     "solver, found an entry of F (powers of A up to A^4) beyond it"),
    (_replace("U = [[1, 0, 0], [-1, 0, 0],", "U = [[1, 0], [-1, 0, 0],"),
     "control.constraints.U: expected a ? x 3 matrix (s x n, n = 3 states), found rows of "
     "lengths [2, 3]"),
    (_replace("V = [[0, 0, 0], [0, 0, 0],", "V = [[0, 0, 0],"),
     "control.constraints.V: expected a 12 x 3 matrix (s x m, s = 12 rows of U, m = 3 inputs),"
     " found 11 x 3"),
    (_replace("b = [2, 2, 2, 2, 2, 2,", "b = [2, 2, 2, 2, 2,"),
     "control.constraints.b: expected 12 entries (s = 12 rows of U), found 11 entries"),
    (_replace("z = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]\n", ""),
     "control.constraints.z: expected R and z together, found nothing (missing)"),
    (_replace("z = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]", "z = [0.5]"),
     "control.constraints.z: expected 6 entries (r = 6 rows of R), found 1 entries"),
    (_replace("[control.constraints]", "[control.constraints]\nW = 1"),
     "control.constraints.W: expected one of the keys U, V, b, R, z, found unknown key 'W'"),
    (_replace('type = "box"', 'type = "sphere"'),
     "control.disturbance.type: expected one of box, polytope, ball, found 'sphere'"),
    (_replace("bound = 0.1", "bound = -0.1"),
     "control.disturbance.bound: expected a number >= 0, found -1/10"),
    (_replace("bound = 0.1", "bound = [0.1, 0.1]"),
     "control.disturbance.bound: expected 3 entries (n_w = 3 disturbances), found 2 entries"),
    (_replace('type = "box"\nbound = 0.1', 'type = "polytope"\nHw = [[1, 0]]\nhw = [1]'),
     "control.disturbance.Hw: expected a ? x 3 matrix (q x n_w, n_w = 3 disturbances of the "
     "plant), found 1 x 2"),
    (_replace('type = "box"\nbound = 0.1', 'type = "polytope"\nHw = [[1, 0, 0]]\nhw = [-1]'),
     "control.disturbance.hw[0]: expected a number >= 0 (the set must contain w = 0), "
     "found -1"),
    (_replace('type = "box"\nbound = 0.1', 'type = "polytope"\nHw = [[1, 0, 0], [0, 1, 0], '
              '[0, 0, 1]]\nhw = [1, 1, 1]'),
     "control.disturbance: expected a bounded polytope, found an unbounded set {Hw w <= hw}"),
    (_replace('type = "box"\nbound = 0.1', 'type = "ball"\nbound = 1\nHw = 2'),
     "control.disturbance.Hw: expected one of the keys type, bound, found unknown key 'Hw'"),
    (_replace("input = [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]", "input = [[1, 2, 0], [2, 1, 0],"
              " [0, 0, 1]]"),
     "control.cost.input: expected a positive semidefinite matrix (a convex cost), found an "
     "indefinite matrix"),
    (_replace("input = [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]", "input = [[1, 1, 0], [0, 1, 0],"
              " [0, 0, 1]]"),
     "control.cost.input: expected a symmetric matrix, found [0][1] = 1 but [1][0] = 0"),
    (_replace("terminal = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "terminal = [[1, 0], [0, 1]]"),
     "control.cost.terminal: expected a 3 x 3 matrix (n x n, n = 3), found 2 x 2"),
    (_replace("[control]\nx0", "[control]\nu0 = 1\nx0"),
     "control.u0: expected one of the keys x0, constraints, disturbance, cost, found unknown "
     "key 'u0'"),
    (_replace("[control.disturbance]   # |w_k[i]| <= 0.1\ntype = \"box\"\nbound = 0.1\n", ""),
     "control.disturbance: expected a value, found nothing (missing)"),
]


@pytest.mark.parametrize("text, message", BAD_CONTROL, ids=[m.split(":")[0] + str(i) for i, (
    _, m) in enumerate(BAD_CONTROL)])
def test_bad_control_exits_2_with_one_line(capsys, tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    code, out, err = run(capsys, "solve", str(path))
    assert code == 2 and out == ""
    assert err == f"qigraph: error: {path}: {message}\n"


def test_the_text_says_whether_every_constraint_holds_in_closed_loop():
    """The closed-loop verdict follows the simulated worst slack and FEASIBILITY_TOL."""
    import dataclasses

    from qigraph.cli.solve import _text
    from qigraph.synthesis import FEASIBILITY_TOL

    problem = qg.load(CHAIN)
    result = qg.solve(problem, samples=10, rng=0, all_vertices=False)
    assert "every constraint holds (tolerance 1e-06)" in _text(CHAIN, problem, result)
    worse = dataclasses.replace(result, slack=dataclasses.replace(
        result.slack, worst=-10 * FEASIBILITY_TOL))
    assert "a constraint is VIOLATED (tolerance 1e-06)" in _text(CHAIN, problem, worse)
