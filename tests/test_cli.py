"""The ``qigraph check`` command line (DESIGN.md, Command line): exit codes 0 all QI, 1 some
not QI, 2 bad input; ``--format json`` prints one object per line per file; a bad input
gets one message naming the file, the key, what was expected and what was found."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from qigraph.cli import main

from .cli import ROOT, at_root, run  # noqa: F401 (at_root: autouse)

EXAMPLE_1 = "examples/paper-example-1.toml"
FORGETTING = "examples/not-qi-forgetting.toml"
CANCELLATION = "examples/cancellation.toml"
JSON_KEYS = {"file", "qi", "method", "arithmetic", "inequalities", "violations"}


def test_qi_file_exits_0_and_lists_theorem_1(capsys):
    code, out, err = run(capsys, "check", EXAMPLE_1)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == (f"{EXAMPLE_1}: QI with respect to CB: convex design is possible "
                        "(Problem 2 is convex)")
    assert "Theorem 1's 5 inequalities:" in out
    assert "S_{2,2} Delta_1 S_{0,0} <= S_{2,0}   holds" in out
    assert "VIOLATED" not in out


def test_not_qi_file_exits_1_and_names_the_violation(capsys):
    code, out, err = run(capsys, "check", FORGETTING)
    assert code == 1 and err == ""
    assert out.startswith(f"{FORGETTING}: NOT QI with respect to CB")
    assert "S_{2,2} Delta_0 S_{1,0} <= S_{2,0}   VIOLATED" in out
    assert "(k=2, h=2, g=0, j=0, a=0, c=1, d=0, b=2)" in out
    assert "1 violated entry of S:" in out


def test_json_format_is_one_object_per_line_per_file(capsys):
    code, out, err = run(capsys, "check", EXAMPLE_1, FORGETTING, "--format", "json")
    assert code == 1 and err == ""
    lines = out.splitlines()
    assert len(lines) == 2
    first, second = (json.loads(line) for line in lines)
    for obj in (first, second):
        assert JSON_KEYS <= set(obj)
        assert obj["arithmetic"] == "exact" and isinstance(obj["inequalities"], int)
    assert first["file"] == EXAMPLE_1 and first["qi"] is True and first["violations"] == []
    assert second["file"] == FORGETTING and second["qi"] is False
    assert second["violations"] == [{"k": 2, "h": 2, "g": 0, "j": 0, "a": 0, "c": 1, "d": 0,
                                     "b": 2}]


@pytest.mark.parametrize("method", ["auto", "theorem", "product", "elementwise", "graph"])
def test_every_method_from_the_command_line(capsys, method):
    code, out, _ = run(capsys, "check", EXAMPLE_1, FORGETTING, "--method", method,
                       "--format", "json")
    assert code == 1
    objs = [json.loads(line) for line in out.splitlines()]
    assert [o["qi"] for o in objs] == [True, False]
    assert objs[0]["method"] == (method if method != "auto" else objs[0]["method"])
    assert objs[0]["method"] != "auto"


def test_corollary_method_on_a_sensing_file_and_on_a_blocks_file(capsys):
    code, out, _ = run(capsys, "check", "examples/sensing-chain.toml", "--method", "corollary",
                       "--format", "json")
    assert code == 0 and json.loads(out)["method"] == "corollary"
    code, out, err = run(capsys, "check", EXAMPLE_1, "--method", "corollary")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"qigraph: error: {EXAMPLE_1}: method: expected ")
    assert "found class 'blocks'" in err


def test_arithmetic_option(capsys):
    """The cancellation example: QI exactly, not QI structurally (which says what it means)."""
    assert run(capsys, "check", CANCELLATION)[0] == 0
    code, out, _ = run(capsys, "check", CANCELLATION, "--arithmetic", "structural")
    assert code == 1 and "structural arithmetic" in out and "generic plants" in out
    code, out, _ = run(capsys, "check", CANCELLATION, "--arithmetic", "numeric", "--format",
                       "json")
    obj = json.loads(out)
    assert code == 0 and obj["arithmetic"] == "numeric" and obj["tolerance"] == 1e-9


def test_bad_input_wins_over_not_qi_and_good_files_are_still_reported(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\n")
    code, out, err = run(capsys, "check", FORGETTING, str(bad), EXAMPLE_1, "--format", "json")
    assert code == 2
    assert [json.loads(line)["file"] for line in out.splitlines()] == [FORGETTING, EXAMPLE_1]
    assert err.count("\n") == 1 and str(bad) in err
    code, _, _ = run(capsys, "check", str(bad), FORGETTING)
    assert code == 2


def test_usage_errors_exit_2(capsys):
    for argv in (["check"], ["check", EXAMPLE_1, "--method", "nope"],
                 ["check", EXAMPLE_1, "--arithmetic", "float"], ["frobnicate"], []):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("qigraph: error: qigraph") and err.count("\n") == 1
        assert "--help)" in err


def test_python_m_qigraph_entry_point():
    """One real process: ``python -m qigraph check`` runs the command line."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "qigraph", "check", EXAMPLE_1], cwd=ROOT,
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"{EXAMPLE_1}: QI with respect to CB")
    assert proc.stderr == ""


def test_a_reader_closing_the_pipe_early_ends_the_run_quietly():
    """``qigraph check ... | head -n 1``: no BrokenPipeError traceback, exit 141."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    files = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "examples").glob("*.toml"))
    with subprocess.Popen([sys.executable, "-m", "qigraph", "check", *files * 100], cwd=ROOT,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env) as proc:
        proc.stdout.readline()
        proc.stdout.close()
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=120) == 141
    assert "Traceback" not in err and err == ""


def test_version(capsys):
    import qigraph

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out == f"qigraph {qigraph.__version__}\n"


def test_certify_several_files_into_a_directory(capsys, tmp_path):
    code, out, err = run(capsys, "certify", EXAMPLE_1, FORGETTING, "--out", str(tmp_path))
    assert code == 1 and err == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["not-qi-forgetting.cert.json",
                                                          "paper-example-1.cert.json"]
    import qigraph as qg

    assert all(qg.verify(p).valid for p in tmp_path.iterdir())
    assert [line.split(":")[0] for line in out.splitlines()] == [EXAMPLE_1, FORGETTING]
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "paper-example-1.toml").write_text(open(EXAMPLE_1).read())
    code, _, err = run(capsys, "certify", EXAMPLE_1, str(tmp_path / "x" / "paper-example-1.toml"),
                       "--out", str(tmp_path))
    assert code == 2 and "would both write" in err


def test_closure_json_lists_the_added_entries(capsys, tmp_path):
    code, out, err = run(capsys, "closure", FORGETTING, "--out", str(tmp_path / "c.json"),
                         "--format", "json")
    assert code == 0 and err == ""
    summary = json.loads(out)
    assert summary == {"file": FORGETTING, "out": str(tmp_path / "c.json"),
                       "operation": "closure", "arithmetic": "exact", "kind": "blocks",
                       "entries_before": 14, "entries_after": 15, "added": [[2, 0, 0, 2]]}


def test_jobs_check_files_in_worker_processes_in_the_order_given(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\n")
    files = [EXAMPLE_1, str(bad), FORGETTING, CANCELLATION] * 2
    serial = run(capsys, "check", *files, "--format", "json")
    parallel = run(capsys, "check", *files, "--format", "json", "--jobs", "3")
    assert parallel == serial and serial[0] == 2
    assert [json.loads(line)["file"] for line in serial[1].splitlines()] == [
        f for f in files if f != str(bad)]
