"""A crash is never a verdict, and no file is ever lost (docs/reliability.rst): an
unexpected exception exits 3 with one line and the run goes on with the next file; an
output is written whole or not at all, and never over an input."""

from __future__ import annotations

import errno
import os

import pytest

import qigraph as qg
import qigraph.explanation
import qigraph.output
import qigraph.qi
from qigraph.cli import EXIT_INTERNAL
from qigraph.output import write_output

from .cli import at_root, run  # noqa: F401 (at_root: autouse)

EXAMPLE_1 = "examples/paper-example-1.toml"
FORGETTING = "examples/not-qi-forgetting.toml"


def test_an_internal_error_exits_3_and_the_next_file_is_checked(capsys, monkeypatch, tmp_path):
    crashing = tmp_path / "crash.toml"
    crashing.write_text(open(EXAMPLE_1).read())
    real = qigraph.qi.check

    def check(plant, structure, **options):
        if structure.nonzero_blocks() and plant.n == 3 and options.get("method") == "auto" \
                and check.calls == 0:
            check.calls += 1
            raise RuntimeError("injected fault")
        return real(plant, structure, **options)

    check.calls = 0
    monkeypatch.setattr(qigraph.qi, "check", check)
    code, out, err = run(capsys, "check", str(crashing), FORGETTING, "--format", "json")
    assert code == EXIT_INTERNAL
    assert err == (f"qigraph: internal error: {crashing}: RuntimeError: injected fault "
                   "(please report it; this is not a verdict)\n")
    assert out.count("\n") == 1 and f'"file": "{FORGETTING}"' in out and '"qi": false' in out


def test_an_internal_error_wins_over_bad_input_and_not_qi(capsys, monkeypatch, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\n")
    monkeypatch.setattr(qigraph.qi, "check", _raise(MemoryError()))
    code, out, err = run(capsys, "check", str(bad), EXAMPLE_1)
    assert code == EXIT_INTERNAL and out == ""
    first, second = err.splitlines()
    assert first.startswith(f"qigraph: error: {bad}: file: expected valid TOML")
    assert second == (f"qigraph: internal error: {EXAMPLE_1}: MemoryError "
                      "(please report it; this is not a verdict)")


@pytest.mark.parametrize("argv, target", [
    (["explain", FORGETTING], (qigraph.explanation, "explain")),
    (["certify", FORGETTING, "--out", "{dir}/c.json"], (qigraph.qi, "check")),
    (["closure", FORGETTING, "--out", "{dir}/c.toml"], (qg.nearest, "closure")),
])
def test_every_command_exits_3_on_an_internal_error(capsys, monkeypatch, tmp_path, argv, target):
    monkeypatch.setattr(*target, _raise(ZeroDivisionError("boom")))
    if target[1] == "check":
        monkeypatch.setattr(qg.certificates, "check", _raise(ZeroDivisionError("boom")))
    code, out, err = run(capsys, *(a.replace("{dir}", str(tmp_path)) for a in argv))
    assert code == EXIT_INTERNAL and out == ""
    assert err == (f"qigraph: internal error: {FORGETTING}: ZeroDivisionError: boom "
                   "(please report it; this is not a verdict)\n")
    assert list(tmp_path.iterdir()) == []


def _raise(exc: BaseException):
    def fail(*args, **kwargs):
        raise exc
    return fail


# -- outputs -------------------------------------------------------------------------------

def _no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("where", ["fsync", "write", "replace"])
def test_a_failed_write_leaves_the_old_output_and_no_partial_file(monkeypatch, tmp_path, where):
    target = tmp_path / "out.json"
    target.write_text("old\n")
    os.chmod(target, 0o640)
    if where == "fsync":
        monkeypatch.setattr(os, "fsync", _no_space)
    elif where == "replace":
        monkeypatch.setattr(os, "replace", _no_space)
    else:
        real = os.fdopen

        class HalfWrite:
            def __init__(self, stream):
                self.stream = stream

            def __enter__(self):
                return self

            def __exit__(self, *exc):
                self.stream.close()

            def write(self, data):
                self.stream.write(data[:len(data) // 2])
                _no_space()

        monkeypatch.setattr(os, "fdopen", lambda fd, mode: HalfWrite(real(fd, mode)))
    with pytest.raises(qg.InvalidInputError, match="--out: expected a writable file, found No "
                                                   "space left on device"):
        write_output(target, "new " * 100000, option="--out")
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_an_interrupt_during_the_rename_leaves_the_old_output(monkeypatch, tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old\n")
    monkeypatch.setattr(os, "replace", _raise(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        write_output(target, "new\n", option="--out")
    assert target.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_a_full_disk_during_certify_keeps_the_old_certificate(capsys, monkeypatch, tmp_path):
    cert = tmp_path / "c.json"
    cert.write_text("previous certificate\n")
    monkeypatch.setattr(os, "fsync", _no_space)
    code, out, err = run(capsys, "certify", FORGETTING, "--out", str(cert))
    assert code == 2 and out == ""
    assert err == (f"qigraph: error: {cert}: --out: expected a writable file, found No space "
                   "left on device\n")
    assert cert.read_text() == "previous certificate\n"
    assert [p.name for p in tmp_path.iterdir()] == ["c.json"]


def test_an_output_keeps_its_permissions_and_a_new_one_follows_the_umask(tmp_path):
    old = tmp_path / "old.txt"
    old.write_text("x")
    os.chmod(old, 0o604)
    write_output(old, "y", option="--out")
    assert old.read_text() == "y" and (os.stat(old).st_mode & 0o777) == 0o604
    mask = os.umask(0o027)
    try:
        write_output(tmp_path / "new.txt", "z", option="--out")
    finally:
        os.umask(mask)
    assert (os.stat(tmp_path / "new.txt").st_mode & 0o777) == 0o640


@pytest.mark.parametrize("link", ["hard", "symbolic"])
def test_an_output_that_is_an_input_under_another_name_is_refused(capsys, tmp_path, link):
    problem = tmp_path / "p.toml"
    problem.write_text(open(FORGETTING).read())
    other = tmp_path / "other.toml"
    (os.link if link == "hard" else os.symlink)(problem, other)
    code, out, err = run(capsys, "closure", str(problem), "--out", str(other))
    assert code == 2 and "--out: expected a path that is not one of the inputs" in err
    assert problem.read_text() == open(FORGETTING).read()


def test_out_dash_writes_the_file_to_standard_output_and_the_summary_to_standard_error(capsys):
    code, out, err = run(capsys, "certify", FORGETTING, "--out", "-")
    assert code == 1 and out.startswith("{\n") and '"qi": false' in out
    assert err.startswith(f"{FORGETTING}: NOT QI; certificate -: ")
    assert qg.verify(qg.certify(*_problem(FORGETTING))).valid


def _problem(path):
    problem = qg.load(path)
    return problem.plant, problem.structure
