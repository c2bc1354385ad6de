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
EXPECTED = "examples/synthesis-expected-cost.toml"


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
    assert "--restrict sparsity-invariance" in out and "--bracket" in out
    assert "S_{2,2} Delta_0 S_{1,0} <= S_{2,0} fails at S_{2,0}[0, 2]" in out
    assert "input 0 at time 2 knows output 1 at time 2" in out
    code, out, _ = run(capsys, "solve", NOT_QI, "--format", "json")
    data = json.loads(out)
    assert code == 1 and data["status"] == "not_qi" and data["violations"][0]["k"] == 2


@pytest.mark.parametrize("option, words", [
    (["--relax", "closure"], "the cost is a LOWER BOUND"),
    (["--restrict", "subset"], "a feasible structured controller"),
    (["--restrict", "sparsity-invariance"], "solved in the sparsity-invariance restriction"),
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
     "control.u0: expected one of the keys x0, constraints, disturbance, bounds, cost, found "
     "unknown key 'u0'"),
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
    """The closed-loop verdict follows the simulated worst slack and FEASIBILITY_TOL; a
    failed check is never called the optimum."""
    import dataclasses

    from qigraph.synthesis import FEASIBILITY_TOL

    problem = qg.load(CHAIN)
    result = qg.solve(problem, samples=10, rng=0, all_vertices=False)
    assert "every constraint holds (tolerance 1e-06)" in result.summary(source=CHAIN)
    worse = dataclasses.replace(result, verified=False, slack=dataclasses.replace(
        result.slack, worst=-10 * FEASIBILITY_TOL))
    text = worse.summary(source=CHAIN)
    assert "a constraint is VIOLATED (tolerance 1e-06)" in text
    assert "but the checks below FAILED: NOT a verified controller" in text.splitlines()[0]
    assert "global optimum" not in text.replace("NOT claimed to be the global optimum", "")


def test_an_inaccurate_solve_is_reported_as_such_with_the_solver_warning(capsys):
    code, out, err = run(capsys, "solve", CHAIN, "--samples", "10", "--solver-option",
                         "tol_gap_abs=1e-30", "--solver-option", "tol_gap_rel=1e-30",
                         "--solver-option", "tol_feas=1e-30", "--solver-option", "max_iter=60")
    assert code == 1 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith(f"{CHAIN}: optimal_inaccurate, cost 1.809: INACCURATE")
    assert lines[1].startswith("  solver warning: Solution may be inaccurate.")
    assert "NOT claimed to be the global optimum" in out
    assert "so this is the global optimum" not in out


def test_time_limit_reached_is_reported_as_such(capsys):
    problem = qg.load(CHAIN)
    result = qg.solve(problem, time_limit=1e-6, samples=10)
    assert result.status == "user_limit" and result.time_limit_reached and not result.solved
    assert result.summary(source=CHAIN).splitlines()[0] == (
        f"{CHAIN}: user_limit (solver CLARABEL): no controller: the time limit of 1e-06 s "
        "was reached")
    code, out, err = run(capsys, "solve", CHAIN, "--time-limit", "0.000001", "--format", "json")
    data = json.loads(out)
    assert code == 1 and data["time_limit_reached"] and data["time_limit"] == 1e-6


def test_verbose_prints_the_solver_log_on_standard_error():
    """In a process of its own: cvxpy's log handler holds the real standard output."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "qigraph", "solve", CHAIN, "--verbose",
                           "--samples", "10", "--format", "json"], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert done.returncode == 0 and json.loads(done.stdout)["verified"] is True
    assert "Clarabel" in done.stderr and "iter" in done.stderr


def test_bracket_prints_the_bracket_and_which_restriction_is_tighter(capsys):
    code, out, err = run(capsys, "solve", EXPECTED, "--bracket", "--samples", "50")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith(f"{EXPECTED}: NOT QI: the structure's optimum")
    assert lines[1] == "  QI closure (lower bound): cost 1.72198 (verified)"
    assert lines[2] == "  maximal QI sub-structure (feasible: upper bound): cost 1.74065 (verified)"
    assert lines[3] == "  sparsity invariance (feasible: upper bound): cost 1.74259 (verified)"
    assert lines[4].startswith("  bracket: 1.72198 <= optimum <= 1.74065 (gap 0.0187)")
    assert lines[4].endswith("the sub-structure is the tighter restriction")
    code, out, _ = run(capsys, "solve", EXPECTED, "--bracket", "--samples", "10", "--format",
                       "json")
    data = json.loads(out)
    assert code == 0 and data["tighter"] == "subset" and data["lower"] <= data["upper"]
    assert set(data["results"]) == {"closure", "subset", "sparsity-invariance"}


def test_a_qi_structure_is_solved_plainly_and_says_so(capsys):
    for option in (["--restrict", "sparsity-invariance"], ["--relax", "closure"], ["--bracket"]):
        code, out, err = run(capsys, "solve", CHAIN, *option, "--samples", "10")
        assert code == 0 and err == ""
        assert "the structure is QI" in out and "1.809" in out
        assert "sparsity-invariance restriction" not in out and "LOWER BOUND" not in out


def test_expected_cost_is_reported_beside_the_sampled_mean(capsys):
    code, out, _ = run(capsys, "solve", EXPECTED, "--relax", "closure", "--samples", "4000")
    assert code == 0
    line = next(x for x in out.splitlines() if "expected cost E[J]" in x)
    assert line.startswith("  expected cost E[J]: 1.72198 programmed, 1.72198 for (L, g) in "
                           "closed loop (impulse responses), sampled mean ")
    assert "over 4000 sequences w_k ~ N(0, covariance); disturbance-free part J = 1.57814" in line


def test_controller_is_exported_to_npz_and_mat(capsys, tmp_path):
    from scipy.io import loadmat

    problem = qg.load(CHAIN)
    result = qg.solve(problem, samples=10, rng=0)
    for suffix in (".npz", ".mat"):
        target = tmp_path / f"controller{suffix}"
        code, out, err = run(capsys, "solve", CHAIN, "--samples", "10", "--out", str(target))
        assert code == 0 and err == "" and f"wrote {target}: the controller's gains" in out
        data = np.load(target) if suffix == ".npz" else loadmat(target)
        assert data["L"].shape == (4, 4, 3, 3) and data["g"].shape == (4, 3)
        assert np.allclose(data["L"][2, 1], result.L_block(2, 1), atol=1e-8)
        assert np.allclose(np.squeeze(data["L_stacked"]), result.L, atol=1e-8)
        assert not data["L"][:, :, :, :][~data["S"].astype(bool)].any()


def test_plot_is_written_atomically_and_its_path_checked_before_the_solve(capsys, tmp_path,
                                                                          monkeypatch):
    import qigraph.synthesis as synthesis

    calls = []
    monkeypatch.setattr(synthesis, "solve", lambda *a, **k: calls.append(1))
    target = tmp_path / "no" / "such" / "dir" / "tubes.png"
    code, out, err = run(capsys, "solve", CHAIN, "--plot", str(target))
    assert code == 2 and out == "" and not calls
    assert err.startswith(f"qigraph: error: {target}: --plot: expected a path in an existing "
                          "directory")


BAD_ARGUMENTS = [
    # (argv after "solve", exit status, a substring of the one error line)
    ([CHAIN, "--plot", "tubes.gif"], 2, "--plot: expected a picture file ending in .png, .pdf, "
                                        ".svg, found 'tubes.gif'"),
    ([CHAIN, "--out", "gains.txt"], 2, "--out: expected a controller file ending in .npz or "
                                       ".mat, found 'gains.txt'"),
    ([CHAIN, "--out", CHAIN + ".npz"], 0, ""),  # checked: a new file next to the input is fine
    ([CHAIN, "--out", "examples"], 2, "expected a controller file ending in .npz or .mat"),
    ([CHAIN, "--samples", "1000000000"], 2, "argument --samples: expected an integer from 0 "
                                            "to 10000000 (qigraph.limits.MAX_SAMPLES)"),
    ([CHAIN, "--samples", "-1"], 2, "argument --samples: expected an integer from 0"),
    ([CHAIN, "--samples", "x"], 2, "argument --samples: expected an integer from 0"),
    ([CHAIN, "--samples", "2.5"], 2, "argument --samples: expected an integer from 0"),
    ([CHAIN, "--seed", "-1"], 2, "argument --seed: expected an integer >= 0, found '-1'"),
    ([CHAIN, "--time-limit", "0"], 2, "argument --time-limit: expected a number of seconds > 0"),
    ([CHAIN, "--time-limit", "nan"], 2, "argument --time-limit: expected a number of seconds"),
    ([CHAIN, "--time-limit", "x"], 2, "argument --time-limit: expected a number of seconds"),
    ([CHAIN, "--solver-option", "max_iter"], 2, "argument --solver-option: expected KEY=VALUE"),
    ([CHAIN, "--solver-option", "=3"], 2, "argument --solver-option: expected KEY=VALUE"),
    ([CHAIN, "--solver-option", "nonsense=3"], 2, "solver_options: expected options that "
                                                  "CLARABEL takes, found Clarabel: unrecognized "
                                                  "solver setting 'nonsense'"),
    ([CHAIN, "--solver-option", "max_iter=x"], 2, "solver_options: expected options that "
                                                  "CLARABEL takes"),
    ([CHAIN, "--solver", "NOPE"], 2, "solver: expected one of the installed cvxpy solvers"),
    ([CHAIN, "--solver", "OSQP", "--time-limit", "1"], 0, ""),
    ([CHAIN, "--solver", "SCIPY", "--time-limit", "1"], 2, "time_limit: expected a solver that "
                                                           "takes a time limit"),
    ([CHAIN, "--restrict", "hull"], 2, "argument --restrict: invalid choice: 'hull'"),
    ([CHAIN, "--relax", "subset"], 2, "argument --relax: invalid choice: 'subset'"),
    ([CHAIN, "--relax", "closure", "--bracket"], 2, "not allowed with argument"),
    ([NOT_QI, "--samples", "10"], 1, ""),
]


@pytest.mark.parametrize("argv, status, words", BAD_ARGUMENTS,
                         ids=[" ".join(a[1:]) for a, _, _ in BAD_ARGUMENTS])
def test_bad_arguments_table(capsys, tmp_path, monkeypatch, argv, status, words):
    argv = [a if not a.endswith(".npz") else str(tmp_path / "gains.npz") for a in argv]
    try:
        code = main(["solve", *argv])
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    assert code == status, (out, err)
    if words:  # the last line (argparse prints its usage first)
        assert words in err.strip().splitlines()[-1] and "Traceback" not in err


BAD_FILES = [
    # (an edit of the chain example, a substring of the one error line); exit 2 for all
    (("[plant]\n", "[plant]\nD = [[], [], []]\n"), None),  # no disturbances: solved (exit 0)
    (("bound = 0.1", "bound = -1e4300"),
     "control.disturbance.bound: expected a number within floating-point range (|x| <= "
     "1.8e308) for the solver, found about -1.000e+4300"),
    (("input = [[0.1, 0, 0]", "input = [[1e4300, 0, 0]"),
     "control.cost.input[0][0]: expected a number within floating-point range (|x| <= 1.8e308)"
     " for the solver, found about 1.000e+4300"),
    (("input = [[0.1, 0, 0]", "input = [[1e-4300, 0, 0]"), None),  # tiny: a float, 0
    (("terminal = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "terminal = [[1, 0, 0], [0, 1, 0], "
      "[0, 0, 1]]\ncovariance = [[1, 0], [0, 1]]"),
     "control.cost.covariance: expected a 3 x 3 matrix (n_w x n_w, n_w = 3), found 2 x 2"),
    (("terminal = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "terminal = [[1, 0, 0], [0, 1, 0], "
      "[0, 0, 1]]\ncovariance = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]"),
     "control.cost.covariance: expected a positive semidefinite matrix (a covariance), found "
     "an indefinite matrix"),
    (("terminal = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "terminal = [[1, 0, 0], [0, 1, 0], "
      "[0, 0, 1]]\ncovariance = [[1, 1, 0], [0, 1, 0], [0, 0, 1]]"),
     "control.cost.covariance: expected a symmetric matrix, found [0][1] = 1 but [1][0] = 0"),
    (("terminal = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "terminal = [[1, 0, 0], [0, 1, 0], "
      "[0, 0, 1]]\ncovariance = [[1e400, 0, 0], [0, 1, 0], [0, 0, 1]]"),
     "control.cost.covariance[0][0]: expected a number within floating-point range"),
    (("terminal = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "terminal = [[1, 0, 0], [0, 1, 0], "
      "[0, 0, 1]]\ncovariance = 1"),
     "control.cost.covariance: expected a matrix (an array of rows), found int"),
    (("[control.disturbance]", "[control.bounds]\nx = [1, 2]\n[control.disturbance]"),
     "control.bounds.x: expected 3 entries (one per entry, 3), found 2 entries"),
    (("[control.disturbance]", "[control.bounds]\nu = -1\n[control.disturbance]"),
     "control.bounds.u: expected a number >= 0, found -1"),
    (("[control.disturbance]", "[control.bounds]\nterminal = \"x\"\n[control.disturbance]"),
     "control.bounds.terminal: expected a number or an exact rational string"),
    (("[control.disturbance]", "[control.bounds]\ny = 1\n[control.disturbance]"),
     "control.bounds.y: expected one of the keys x, u, terminal, found unknown key 'y'"),
    (("[control.disturbance]", "[control.bounds]\nx = 1e999\n[control.disturbance]"),
     "control.bounds.x: expected a number within floating-point range"),
    (("A = [[1, 0, 0], [0.5, 1, 0], [0, 0.5, 1]]", "A = [[1e4300, 0, 0], [0.5, 1, 0], "
      "[0, 0.5, 1]]"),
     "plant.A[0][0]: expected a number within floating-point range (|x| <= 1.8e308) for the "
     "solver, found about 1.000e+4300"),
    (('type = "box"\nbound = 0.1', 'type = "polytope"\nHw = [[1, 0, 0], [-1, 0, 0]]\n'
      'hw = [1, 1]'),
     "control.disturbance: expected a bounded polytope, found an unbounded set {Hw w <= hw}"),
]


@pytest.mark.parametrize("edit, message", BAD_FILES, ids=[e[1][:30] for e, _ in BAD_FILES])
def test_bad_files_table(capsys, tmp_path, edit, message):
    path = tmp_path / "bad.toml"
    path.write_text(_replace(*edit))
    code, out, err = run(capsys, "solve", str(path), "--samples", "20")
    if message is None:
        assert code == 0 and err == "" and out.startswith(f"{path}: optimal")
    else:
        assert code == 2 and out == ""
        assert err.startswith(f"qigraph: error: {path}: ") and message in err
        assert len(err.splitlines()) == 1 and len(err) < 400


def test_bounds_table_makes_the_rows_of_the_general_form():
    general = qg.load(CHAIN)
    text = GOOD[:GOOD.index("[control.constraints]")] + (
        "[control.bounds]\nx = 2\nu = 0.5\nterminal = 0.5\n\n"
        + GOOD[GOOD.index("[control.disturbance]"):])
    bounds = qg.loads(text, source="b.toml")
    for key in ("U", "V", "b", "R", "z"):
        mine, theirs = getattr(bounds.control, key), getattr(general.control, key)
        assert sorted(map(tuple, np.atleast_2d(mine).tolist())) == \
            sorted(map(tuple, np.atleast_2d(theirs).tolist())), key
    assert qg.solve(bounds, samples=10).cost == pytest.approx(1.809, rel=1e-4)


def _chain():
    return qg.load(ROOT / CHAIN)


def _solved():
    return qg.solve(_chain(), samples=5, rng=0)


def _control(**changes):
    data = dict(x0=[1], U=[[1]], V=[[1]], b=[1], disturbance=qg.Disturbance.box(1))
    data.update(changes)
    return qg.Control(**data)


API_CASES = [
    # (a call of the public synthesis API, a substring of the InvalidInputError's message)
    ("solve(None)", lambda: qg.solve(None), "problem: expected a qigraph.Problem"),
    ("solve(solver=None)", lambda: qg.solve(_chain(), solver=None),
     "solver: expected a cvxpy solver name"),
    ("solve(solver=3)", lambda: qg.solve(_chain(), solver=3), "found int"),
    ("solve(solver='NOPE')", lambda: qg.solve(_chain(), solver="NOPE"),
     "solver: expected one of the installed cvxpy solvers"),
    ("solve(samples=-1)", lambda: qg.solve(_chain(), samples=-1),
     "samples: expected an integer from 0 to 10000000, found -1"),
    ("solve(samples='x')", lambda: qg.solve(_chain(), samples="x"), "found 'x'"),
    ("solve(samples=2.5)", lambda: qg.solve(_chain(), samples=2.5), "found 2.5"),
    ("solve(samples=True)", lambda: qg.solve(_chain(), samples=True), "found bool"),
    ("solve(samples=10**9)", lambda: qg.solve(_chain(), samples=10 ** 9), "found 1000000000"),
    ("solve(samples=10**40)", lambda: qg.solve(_chain(), samples=10 ** 40), "a larger one"),
    ("solve(rng=-1)", lambda: qg.solve(_chain(), rng=-1), "rng: expected None, an int >= 0"),
    ("solve(rng='s')", lambda: qg.solve(_chain(), rng="s"), "found str"),
    ("solve(relax='subset')", lambda: qg.solve(_chain(), relax="subset"),
     'relax: expected None or "closure" (a sub-structure is a restriction: restrict="subset")'),
    ("solve(relax='hull')", lambda: qg.solve(_chain(), relax="hull"),
     "relax: expected None or one of closure"),
    ("solve(restrict='x')", lambda: qg.solve(_chain(), restrict="x"),
     "restrict: expected None or one of subset, sparsity-invariance"),
    ("solve(relax, restrict)", lambda: qg.solve(_chain(), relax="closure", restrict="subset"),
     "relax: expected relax or restrict, not both"),
    ("solve(time_limit=0)", lambda: qg.solve(_chain(), time_limit=0),
     "time_limit: expected a number of seconds > 0"),
    ("solve(time_limit=inf)", lambda: qg.solve(_chain(), time_limit=float("inf")),
     "time_limit: expected a number of seconds > 0"),
    ("solve(time_limit='1')", lambda: qg.solve(_chain(), time_limit="1"),
     "time_limit: expected None or a number of seconds > 0"),
    ("solve(SCIPY, time_limit)", lambda: qg.solve(_chain(), solver="SCIPY", time_limit=1),
     "time_limit: expected a solver that takes a time limit"),
    ("solve(solver_options=5)", lambda: qg.solve(_chain(), solver_options=5),
     "solver_options: expected a mapping of option names to values"),
    ("solve(solver_options={'1x': 1})", lambda: qg.solve(_chain(), solver_options={"1x": 1}),
     "solver_options: expected a mapping of option names"),
    ("solve(solver_options=bad)", lambda: qg.solve(_chain(), solver_options={"nonsense": 1}),
     "solver_options: expected options that CLARABEL takes"),
    ("solve(all_vertices=1)", lambda: qg.solve(_chain(), all_vertices=1),
     "all_vertices: expected True or False, found int"),
    ("solve(verbose='yes')", lambda: qg.solve(_chain(), verbose="yes"),
     "verbose: expected True or False"),
    ("solve(progress=None)", lambda: qg.solve(_chain(), progress=None),
     "progress: expected True or False"),
    ("solve(objective=5)", lambda: qg.solve(_chain(), objective=5),
     "objective: expected None or a callable objective(x, u), found int"),
    ("solve(objective raises)", lambda: qg.solve(_chain(), objective=lambda x, u: 1 / 0),
     "objective: expected a callable objective(x, u) returning a cvxpy expression, found "
     "ZeroDivisionError"),
    ("solve(objective, covariance)", lambda: qg.solve(qg.load(ROOT / EXPECTED), relax="closure",
                                                      objective=lambda x, u: x[0] ** 2),
     "objective: expected no objective with a covariance"),
    ("Control(R=5, z=[1])", lambda: _control(R=5, z=[1]),
     "R: expected a matrix (an array of rows), found int"),
    ("Control(R=[[1]], z=5)", lambda: _control(R=[[1]], z=5), "z: expected a vector"),
    ("Control(R only)", lambda: _control(R=[[1]]), "z: expected R and z given together"),
    ("Control(x0=None)", lambda: _control(x0=None), "x0: expected a vector"),
    ("Control(U=3)", lambda: _control(U=3), "U: expected a matrix"),
    ("Control(disturbance=None)", lambda: _control(disturbance=None),
     "disturbance: expected a qigraph.Disturbance, found NoneType"),
    ("Control(state_cost='x')", lambda: _control(state_cost="x"), "state_cost: expected a matrix"),
    ("Control(covariance indefinite)", lambda: _control(covariance=[[1, 2], [2, 1]]),
     "covariance: expected a positive semidefinite matrix (a covariance)"),
    ("Control(covariance 1 x 2)", lambda: _control(covariance=[[1, 0]]),
     "covariance: expected a square n_w x n_w matrix, found 1 x 2"),
    ("Control(covariance 1e400)", lambda: _control(covariance=[["1e400"]]),
     "covariance[0][0]: expected a number within floating-point range"),
    ("Control(b=1e4300)", lambda: _control(b=["-1e4300"]),
     "b[0]: expected a number within floating-point range (|x| <= 1.8e308) for the solver, "
     "found about -1.000e+4300"),
    ("Problem(covariance 2 x 2 for nw = 1)", lambda: qg.Problem(
        qg.Plant([[1]], [[1]]), qg.sensing([[1]], horizon=2),
        control=_control(covariance=[[1, 0], [0, 1]])),
     "control.covariance: expected a 1 x 1 matrix (n_w = 1 disturbances of the plant), found "
     "2 x 2"),
    ("Disturbance.box(None)", lambda: qg.Disturbance.box(None), "bound: expected a number"),
    ("Disturbance.box(-1e4300)", lambda: qg.Disturbance.box("-1e4300"),
     "bound: expected a number within floating-point range"),
    ("Disturbance.box([])", lambda: qg.Disturbance.box([]), "bound: expected a number or a vector"),
    ("Disturbance.ball([1])", lambda: qg.Disturbance.ball([1]), "bound: expected a number"),
    ("Disturbance.ball(-1)", lambda: qg.Disturbance.ball(-1), "bound: expected a number >= 0"),
    ("Disturbance.polytope(None, [1])", lambda: qg.Disturbance.polytope(None, [1]),
     "Hw: expected a matrix"),
    ("Disturbance.polytope([[1]], None)", lambda: qg.Disturbance.polytope([[1]], None),
     "hw: expected a vector"),
    ("box_constraints(x=[1])", lambda: qg.synthesis.box_constraints(n=2, m=1, x=[1]),
     "x: expected 2 entries (one per entry, 2), found 1 entries"),
    ("box_constraints(u=-1)", lambda: qg.synthesis.box_constraints(n=2, m=1, u=-1),
     "u: expected a number >= 0, found -1"),
    ("L_block(4, 0)", lambda: _solved().L_block(4, 0),
     "(k, j): expected 0 <= j <= k < N = 4, found (4, 0)"),
    ("L_block(0, 1)", lambda: _solved().L_block(0, 1), "expected 0 <= j <= k < N = 4"),
    ("L_block('a', 0)", lambda: _solved().L_block("a", 0), "k: expected an integer, found 'a'"),
    ("controller_bytes(.txt)", lambda: __import__(
        "qigraph.synthesis.export", fromlist=["x"]).controller_bytes(_solved(), suffix=".txt"),
     "suffix: expected .npz or .mat, found '.txt'"),
    ("tubes(None)", lambda: __import__("qigraph.plot", fromlist=["x"]).tubes(None),
     "synthesis: expected a solved synthesis"),
    ("bracket(relax=...)", lambda: __import__(
        "qigraph.synthesis.bracket", fromlist=["x"]).bracket(_chain(), relax="closure"),
     "relax: expected no relax or restrict (bracket solves all three)"),
    ("bracket(samples=-1)", lambda: __import__(
        "qigraph.synthesis.bracket", fromlist=["x"]).bracket(_chain(), samples=-1),
     "samples: expected an integer from 0"),
]


@pytest.mark.parametrize("name, call, words", API_CASES, ids=[c[0] for c in API_CASES])
def test_bad_arguments_of_the_python_api_raise_invalid_input(name, call, words):
    with pytest.raises(qg.InvalidInputError) as exc:
        call()
    assert isinstance(exc.value, ValueError)
    assert words in str(exc.value), str(exc.value)
    assert len(str(exc.value)) < 400


def test_not_qi_error_is_also_a_value_error():
    with pytest.raises(ValueError, match="the structure is not QI with respect to CB"):
        qg.solve(qg.load(ROOT / NOT_QI))
    assert issubclass(qg.NotQIError, qg.QIGraphError) and issubclass(qg.NotQIError, ValueError)


def test_progress_bar_goes_to_standard_error(capsys):
    result = qg.solve(_chain(), samples=5, rng=0, progress=True)
    out, err = capsys.readouterr()
    assert result.verified and out == ""
    assert "qigraph solve (CLARABEL)" in err


def test_readable_python_results():
    result = _solved()
    assert repr(result) == "Synthesis(status='optimal', verified=True, cost=1.809, horizon=4)"
    assert str(result) == result.summary() and result.summary(source=CHAIN).startswith(
        f"{CHAIN}: optimal, cost 1.809\n")
    block = result.L_block(2, 1)
    assert block.shape == (3, 3) and not block.flags.writeable
    assert (block == result.L[6:9, 3:6]).all()
    # solver residue below DISPLAY_TOL is printed as 0, the arrays keep it
    import dataclasses

    noisy = result.L.copy()
    noisy[3, 4] = 1e-17  # in block L_{1,1}, which is printed
    text = dataclasses.replace(result, L=noisy).summary()
    line = next(x for x in text.splitlines() if x.startswith("    L_{1,1} = "))
    assert line == result.summary().splitlines()[[y.startswith("    L_{1,1}") for y in
                                                  result.summary().splitlines()].index(True)]
    assert "e-17" not in text and noisy[3, 4] == 1e-17
