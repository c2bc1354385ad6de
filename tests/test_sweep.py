"""Sweeps (:mod:`qigraph.sweep`, ``qigraph sweep``): the compact families against an
independent enumeration, the vectorised verdicts against Theorem 1 and Definition 2,
``--cheapest`` against brute force, resuming, local worker processes and a Dask cluster,
and bad input.

References: :func:`reference_delays` rebuilds every architecture of a
:class:`~qigraph.sweep.families.DelayFamily` from :func:`itertools.product` and the rules
of the module docstring of :mod:`qigraph.sweep.families`, written out with Python floats
(relays closed by iterating to a fixed point, not by bounded Bellman-Ford);
``qg.check(..., method="theorem")`` and :mod:`tests.definition` decide each one.
"""

from __future__ import annotations

import importlib
import importlib.util
import itertools
import json
import math
import os
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.errors import InvalidInputError
from qigraph.io import load_sections
from qigraph.sweep import DelayFamily, Link, Options, SweepError, run
from qigraph.sweep.checkpoint import Checkpoint

from . import definition
from .cli import ROOT, at_root  # noqa: F401 (at_root: autouse)
from .cli import run as cli
from .strategies import examples, plants

INF = math.inf
execute_module = importlib.import_module("qigraph.sweep.execute")  # the package's
# attribute ``execute`` is the function of that name
EXAMPLE = "examples/sweeps/platoon.toml"


def example_family() -> tuple[qg.Problem, DelayFamily]:
    problem, extra = load_sections(EXAMPLE, sections=("sweep",))
    return problem, DelayFamily.from_tree(extra["sweep"],
                                          base=problem.structure.parameters["delays"])


def reference_delays(family: DelayFamily) -> list[tuple[list[list[float]], Fraction]]:
    """Every architecture of ``family`` with its cost, in the family's order, built from
    its parameters alone."""
    m, p = family.shape
    out = []
    choices = [range(len(o.delays)) for o in family.options]
    bits = [(0, 1)] * (len(family.links) + len(family.sensors) + len(family.actuators))
    for digits in itertools.product(*choices, *bits):
        digits = list(digits)
        d = [[float(x) for x in row] for row in family.base.tolist()]
        cost = Fraction(0)
        for o in family.options:
            j = digits.pop(0)
            d[o.input][o.output] = float(o.delays[j])
            cost += o.cost[j]
        present = [digits.pop(0) for _ in family.links]
        for link, on in zip(family.links, present, strict=True):
            cost += link.cost if on else 0
            if on and link.output is not None:
                d[link.to][link.output] = min(d[link.to][link.output], float(link.delay))
        for b in family.sensors:
            on = digits.pop(0)
            cost += family.sensor_cost[b] if on else 0
            if not on:
                for a in range(m):
                    d[a][b] = INF
        changed = True
        while changed:  # relays: to a fixed point
            changed = False
            for link, on in zip(family.links, present, strict=True):
                if on and link.source is not None:
                    for b in range(p):
                        via = float(link.delay) + d[link.source][b]
                        if via < d[link.to][b]:
                            d[link.to][b], changed = via, True
        for a in family.actuators:
            on = digits.pop(0)
            cost += family.actuator_cost[a] if on else 0
            if not on:
                d[a] = [INF] * p
        out.append((d, cost))
    return out


def truncate(d: list[list[float]], N: int) -> list[list]:
    return [[x if x < N else "inf" for x in row] for row in d]


@st.composite
def families(draw, m: int, p: int) -> DelayFamily:
    """A small family over (m, p): options on up to two entries, up to three links
    (measurements, and relays when m > 1), candidate sensors and actuators, with costs."""
    delay = st.sampled_from((0, 1, 2, 3, "inf"))
    base = [[draw(delay) for _ in range(p)] for _ in range(m)]
    entries = draw(st.lists(st.tuples(st.integers(0, m - 1), st.integers(0, p - 1)),
                            max_size=2, unique=True))
    options = []
    for a, b in entries:
        delays = draw(st.lists(delay, min_size=1, max_size=3))
        cost = draw(st.lists(st.integers(0, 3), min_size=len(delays), max_size=len(delays)))
        options.append(Options(a, b, delays, cost))
    links = []
    for _ in range(draw(st.integers(0, 3))):
        to = draw(st.integers(0, m - 1))
        t = draw(st.sampled_from((0, 1, 2, "inf")))
        cost = draw(st.sampled_from((1, 2, "1/2")))
        if m > 1 and draw(st.booleans()):
            source = draw(st.integers(0, m - 1).filter(lambda s, to=to: s != to))
            links.append(Link(to=to, source=source, delay=t, cost=cost))
        else:
            links.append(Link(to=to, output=draw(st.integers(0, p - 1)), delay=t, cost=cost))
    sensors = draw(st.lists(st.integers(0, p - 1), unique=True, max_size=p))
    actuators = draw(st.lists(st.integers(0, m - 1), unique=True, max_size=m))
    return DelayFamily(base, options=options, links=links, sensors=sensors,
                       actuators=actuators, sensor_cost=draw(st.sampled_from((1, "3/2"))),
                       actuator_cost=[draw(st.integers(0, 2)) for _ in range(m)])


@st.composite
def plants_and_families(draw):
    plant = draw(plants(n=draw(st.integers(1, 3)), m=draw(st.integers(1, 2)),
                        p=draw(st.integers(1, 2))))
    return plant, draw(families(plant.m, plant.p)), draw(st.integers(1, 4))


# -- the compact families ----------------------------------------------------------------

@settings(max_examples=examples(40))
@given(plants_and_families(), st.randoms(use_true_random=False))
def test_a_delay_family_is_its_enumeration_and_its_verdicts_are_definition_2(case, rnd):
    """Every architecture and cost of a family as the reference builds them, the
    truncated delays as min(d, N), and the vectorised verdicts of a sample of them as
    Definition 2's (all of them as Theorem 1's)."""
    plant, family, N = case
    reference = reference_delays(family)
    assert len(family) == len(reference)
    K = len(family)
    assert family.delays(0, K).tolist() == [d for d, _ in reference]
    assert family.costs(range(K)) == [c for _, c in reference]
    assert family.truncated(0, K, horizon=N).tolist() == \
        np.minimum(np.array([d for d, _ in reference]), N).astype(int).tolist()
    verdicts = qg.sweep(plant, family, horizon=N, workers=1)
    theorem = [qg.check(plant, qg.delays(truncate(d, N), horizon=N), method="theorem").qi
               for d, _ in reference]
    assert verdicts.tolist() == theorem
    for i in sorted(rnd.sample(range(K), min(K, 6))):
        assert verdicts[i] == definition.is_qi(plant, qg.delays(truncate(reference[i][0], N),
                                                                 horizon=N))


def test_the_example_family_is_its_enumeration_and_theorem_1():
    problem, family = example_family()
    N = problem.structure.horizon
    reference = reference_delays(family)
    assert len(family) == 2 ** 10 and family.delays(0, 1024).tolist() == [d for d, _ in reference]
    verdicts = qg.sweep(problem.plant, family, horizon=N, workers=1)
    rng = np.random.default_rng(11)
    for i in rng.choice(len(family), size=120, replace=False).tolist():
        structure = qg.delays(truncate(reference[i][0], N), horizon=N)
        assert verdicts[i] == qg.check(problem.plant, structure, method="theorem").qi, i


def test_the_benchmark_family_agrees_with_theorem_1_on_a_random_sample(monkeypatch):
    """The benchmark's platoon family (m = 3, p = 10, N = 9; its quick size, 746,496
    architectures), swept, against Theorem 1 on 40 random architectures."""
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    spec = importlib.util.spec_from_file_location("sweep_benchmark", ROOT / "benchmarks/sweep.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    plant, family = bench.platoon(), bench.family(quick=True)
    assert (plant.m, plant.p, len(family)) == (3, 10, 3 ** 6 * 2 ** 10)
    verdicts = qg.sweep(plant, family, horizon=bench.N, workers=1)
    assert 0 < verdicts.sum() < len(family)
    rng = np.random.default_rng(2026)
    sample = rng.choice(len(family), size=40, replace=False)
    sample = np.concatenate([sample, rng.choice(np.flatnonzero(verdicts), size=10)])
    for i in sample.tolist():
        d = family.delays(i, i + 1)[0].tolist()
        report = qg.check(plant, qg.delays(truncate(d, bench.N), horizon=bench.N),
                          method="theorem")
        assert report.qi == verdicts[i], i


def test_options_links_sensors_actuators_by_hand():
    """The four kinds of dimension on one small case, each verdict known by hand:
    plant u0 -> x0 -> x1 <- u1, each controller measuring its own state (lag 1 from
    its own input, 2 from u0 to y1)."""
    chain = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    N = 4
    # controller 1 must know y0 within 2 steps (the lag of u0 on y1): delay 0, 1, 2 QI
    family = DelayFamily([[0, "inf"], ["inf", 0]],
                         options=[Options(1, 0, (0, 1, 2, 3, "inf"))])
    assert qg.sweep(chain, family, horizon=N).tolist() == [True, True, True, False, False]
    # a relay 0 -> 1 of delay t gives d10 = t
    family = DelayFamily([[0, "inf"], ["inf", 0]],
                         links=[Link(to=1, source=0, delay=t) for t in (3, 2)])
    assert qg.sweep(chain, family, horizon=N).tolist() == [False, True, False, True]
    # without the sensor y0, or without the actuator u0, nothing travels: QI
    family = DelayFamily([[0, "inf"], ["inf", 0]], sensors=[0], actuators=[0])
    assert qg.sweep(chain, family, horizon=N).tolist() == [True, True, True, False]


def test_families_of_structures_arrays_and_streams():
    """A list of structures, a generator of them, an array (K, m, p), a list and a
    generator of arrays: the same verdicts as qg.check one at a time."""
    chain = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    N = 3
    rng = np.random.default_rng(5)
    arrays = rng.choice(np.array([0, 1, 2, INF]), size=(300, 2, 2))
    expected = [qg.check(chain, qg.delays(truncate(d.tolist(), N), horizon=N)).qi
                for d in arrays]
    assert qg.sweep(chain, arrays, horizon=N).tolist() == expected
    assert qg.sweep(chain, [arrays[:100], arrays[100:]], horizon=N).tolist() == expected
    assert qg.sweep(chain, (a for a in (arrays[:7], arrays[7:])), horizon=N,
                    workers=2).tolist() == expected
    assert qg.sweep(chain, arrays, horizon=N, method="theorem").tolist() == expected
    structures = [qg.sensing([list(S[:2]), list(S[2:])], horizon=N)
                  for S in itertools.product((0, 1), repeat=4)]
    expected = [qg.check(chain, s).qi for s in structures]
    assert qg.sweep(chain, structures, horizon=N).tolist() == expected
    assert qg.sweep(chain, iter(structures), horizon=N, workers=2).tolist() == expected
    assert qg.sweep(chain, structures * 3, horizon=N, workers=2,
                    method="theorem").tolist() == expected * 3


# -- the command line --------------------------------------------------------------------

def test_the_example_through_the_command_line(capsys, tmp_path):
    problem, family = example_family()
    verdicts = qg.sweep(problem.plant, family, horizon=problem.structure.horizon, workers=1)
    out = tmp_path / "r.npz"
    code, stdout, err = cli(capsys, "sweep", EXAMPLE, "--out", str(out), "--workers", "2")
    assert (code, err) == (0, "")
    assert stdout == (f"{EXAMPLE}: 1,024 architectures: {verdicts.sum():,} QI, "
                      f"{1024 - verdicts.sum():,} not QI (horizon 8, Corollary D, exact "
                      f"arithmetic); wrote {out}\n")
    with np.load(out) as data:
        assert data["qi"].tolist() == verdicts.tolist()
        top = json.loads(str(data["sweep"]))
    assert top["format"] == "qigraph-sweep/1" and top["architectures"] == 1024
    assert top["qi"] == verdicts.sum() and top["family"] == family.describe()
    assert sorted(os.listdir(tmp_path)) == ["r.npz"]  # the checkpoint is gone
    lines = tmp_path / "r.jsonl"
    assert cli(capsys, "sweep", EXAMPLE, "--out", str(lines))[0] == 0
    rows = [json.loads(x) for x in lines.read_text().splitlines()]
    assert rows[0] == top | {"file": EXAMPLE}
    reference = reference_delays(family)
    for i, row in enumerate(rows[1:]):
        assert row["index"] == i and row["qi"] == verdicts[i]
        assert Fraction(row["cost"]) == reference[i][1]
        assert row["delays"] == [["inf" if x == INF else int(x) for x in r]
                                 for r in reference[i][0]]


def test_cheapest_is_the_brute_force_least_cost(capsys, tmp_path):
    """--cheapest 5 lists the five QI architectures of least exact cost (ties by index),
    each decided here by qg.check and costed by the reference enumeration."""
    problem, family = example_family()
    N = problem.structure.horizon
    reference = reference_delays(family)
    qi = [qg.check(problem.plant, qg.delays(truncate(d, N), horizon=N)).qi
          for d, _ in reference]
    ranked = sorted((c, i) for i, (_, c) in enumerate(reference) if qi[i])
    code, out, _ = cli(capsys, "sweep", EXAMPLE, "--out", str(tmp_path / "r.npz"),
                       "--cheapest", "5", "--workers", "1")
    lines = out.splitlines()
    least = ranked[0][0]
    ties = sum(1 for c, _ in ranked if c == least)
    assert code == 0 and lines[1] == (f"cheapest QI architectures: least cost {least}, "
                                      f"{ties} architecture{'s' * (ties > 1)} at that cost")
    listed = [(Fraction(x.split("cost ")[1].split(":")[0]), int(x.split()[0][1:]))
              for x in lines[2:]]
    assert listed == ranked[:5]
    assert lines[2].endswith("d[1][6] = 1, d[2][7] = 1; links 0->1 (delay 3), 1->2 (delay 3)")


def test_no_qi_architecture_to_list(capsys, tmp_path):
    path = tmp_path / "f.toml"
    path.write_text('[plant]\nA = [[0, 0], [1, 0]]\nB = [[1, 0], [0, 1]]\n[structure]\n'
                    'type = "delays"\nhorizon = 4\ndelays = [[0, "inf"], [3, 0]]\n'
                    '[sweep]\noptions = [{input = 1, output = 0, delays = [3, 4]}]\n')
    code, out, err = cli(capsys, "sweep", str(path), "--out", str(tmp_path / "r.npz"),
                         "--cheapest")
    assert (code, err) == (0, "")
    assert out.splitlines()[1:] == ["no QI architecture: none to list"]


# -- resuming ----------------------------------------------------------------------------

def small_chunks(monkeypatch) -> None:
    """Chunks of 1024 architectures (the least), so that the example has one per link
    pattern of its first two links."""
    monkeypatch.setattr(execute_module, "SWEEP_CHUNK", 1024)


def larger_family() -> tuple[qg.Plant, DelayFamily, int]:
    problem, family = example_family()
    tree = family.to_tree()
    tree["sensors"] = [0, 1, 6]
    return problem.plant, DelayFamily.from_tree(tree, base=family.base.tolist()), \
        problem.structure.horizon


class Stop(Exception):
    pass


def test_an_interrupted_sweep_resumes_from_its_saved_chunks(monkeypatch, tmp_path):
    small_chunks(monkeypatch)
    plant, family, N = larger_family()
    whole = qg.sweep(plant, family, horizon=N, workers=1)
    store = tmp_path / "chunks"
    saves = []
    original = Checkpoint.save

    def save(self, index, verdicts):
        if len(saves) == 3:
            raise Stop
        saves.append(index)
        original(self, index, verdicts)

    monkeypatch.setattr(Checkpoint, "save", save)
    with pytest.raises(Stop):
        run(plant, family, horizon=N, workers=1, checkpoint=store)
    monkeypatch.setattr(Checkpoint, "save", original)
    again = run(plant, family, horizon=N, workers=2, checkpoint=store)
    assert (again.chunks, again.resumed, again.discarded) == (8, 3, 0)
    assert np.array_equal(again.qi, whole)
    # a corrupt chunk file is redone; a changed input discards every chunk
    (store / "chunk-00000001.bits").write_bytes(b"QGSW1 broken")
    again = run(plant, family, horizon=N, workers=1, checkpoint=store)
    assert again.resumed == 7 and np.array_equal(again.qi, whole)
    changed = run(plant, family, horizon=N + 1, workers=1, checkpoint=store)
    assert (changed.resumed, changed.discarded) == (0, 8)
    assert np.array_equal(changed.qi, qg.sweep(plant, family, horizon=N + 1, workers=1))
    changed.checkpoint.remove()
    assert not store.exists()


def test_the_command_line_resumes_with_the_same_out(monkeypatch, capsys, tmp_path):
    small_chunks(monkeypatch)
    plant, family, N = larger_family()
    problem = qg.Problem(plant, qg.delays(family.base.tolist(), horizon=N)).to_dict()
    path = tmp_path / "f.json"
    path.write_text(json.dumps(problem | {"sweep": family.to_tree()}))
    out = tmp_path / "r.npz"
    module = Checkpoint
    original = module.save
    count = []

    def save(self, index, verdicts):
        if len(count) == 5:
            raise KeyboardInterrupt
        count.append(index)
        original(self, index, verdicts)

    monkeypatch.setattr(module, "save", save)
    code, stdout, err = cli(capsys, "sweep", str(path), "--out", str(out), "--workers", "1")
    assert (code, stdout, err) == (130, "", "qigraph: interrupted\n")
    assert not out.exists() and len(os.listdir(f"{out}.chunks")) == 6  # and the manifest
    monkeypatch.setattr(module, "save", original)
    code, stdout, err = cli(capsys, "sweep", str(path), "--out", str(out))
    assert code == 0 and stdout.splitlines()[1] == f"resumed 5 of 8 chunks from {out}.chunks"
    with np.load(out) as data:
        assert np.array_equal(data["qi"], qg.sweep(plant, family, horizon=N))
    assert sorted(os.listdir(tmp_path)) == ["f.json", "r.npz"]


# -- executors ---------------------------------------------------------------------------

def test_a_worker_that_dies_is_replaced_and_its_chunk_redone(monkeypatch, tmp_path):
    """A worker process killed while deciding a chunk: the pool restarts and the result
    is the whole sweep's; a worker that dies every time stops the sweep with a
    SweepError saying what is saved."""
    small_chunks(monkeypatch)
    plant, family, N = larger_family()
    whole = qg.sweep(plant, family, horizon=N, workers=1)
    marker = tmp_path / "died"
    decide = execute_module._decide

    def dying(context, piece):
        if getattr(piece, "start", None) == 3 * 1024 and not marker.exists():
            marker.write_text("once")
            os._exit(9)
        return decide(context, piece)

    monkeypatch.setattr(execute_module, "_decide", dying)
    if execute_module.threading.active_count() > 1:
        pytest.skip("threads are running: the pool would spawn, not fork this patch")
    assert np.array_equal(qg.sweep(plant, family, horizon=N, workers=2), whole)
    assert marker.exists()

    def always(context, piece):
        if getattr(piece, "start", None) == 3 * 1024:
            os._exit(9)
        return decide(context, piece)

    monkeypatch.setattr(execute_module, "_decide", always)
    with pytest.raises(SweepError, match=r"ended abruptly .* 3 times.* chunks are saved in"):
        qg.sweep(plant, family, horizon=N, workers=2, checkpoint=tmp_path / "c")


def test_a_dask_local_cluster_gives_the_local_verdicts(capsys, tmp_path):
    distributed = pytest.importorskip("distributed")
    plant, family, N = larger_family()
    local = qg.sweep(plant, family, horizon=N, workers=1)
    arrays = family.delays(0, 700)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp://", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert np.array_equal(qg.sweep(plant, family, horizon=N, client=client), local)
        assert np.array_equal(qg.sweep(plant, [arrays[:300], arrays[300:]], horizon=N,
                                       client=client), local[:700])
        problem, _ = example_family()
        code, out, err = cli(capsys, "sweep", EXAMPLE, "--out", str(tmp_path / "r.npz"),
                             "--scheduler", cluster.scheduler_address)
        assert (code, err) == (0, "")
    with np.load(tmp_path / "r.npz") as data:
        assert np.array_equal(data["qi"], qg.sweep(problem.plant, example_family()[1],
                                                    horizon=problem.structure.horizon))


def test_a_port_that_is_not_a_scheduler_fails_within_the_timeout(monkeypatch, capsys, tmp_path):
    import socket
    import time

    monkeypatch.setattr("qigraph.cli.sweep.SCHEDULER_TIMEOUT", 0.5)
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        start = time.monotonic()
        code, out, err = cli(capsys, "sweep", EXAMPLE, "--out", str(tmp_path / "r.npz"),
                             "--scheduler", address)
        assert time.monotonic() - start < 10
    assert (code, out) == (2, "")
    assert err == (f"qigraph: error: {EXAMPLE}: --scheduler: expected a reachable Dask "
                   f"scheduler (tcp://host:port), found {address}: no Dask scheduler answered "
                   "within 0.5 s (TimeoutError)\n")
    assert os.listdir(tmp_path) == []


# -- bad input ---------------------------------------------------------------------------

CHAIN = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])

BAD = [
    # (name, family, keywords, message)
    ("empty list", [], {}, "family: expected at least one architecture, found an empty family"),
    ("empty array", np.zeros((0, 2, 2)), {}, "family: expected at least one architecture"),
    ("empty generator", iter([]), {}, "family: expected at least one architecture"),
    ("mixed shapes", [np.zeros((2, 2, 2)), np.zeros((1, 2, 3))], {},
     "family[1]: expected an array of shape (K, 2, 2) like family[0], found shape (1, 2, 3)"),
    ("mixed shapes in a stream", iter([np.zeros((2, 2, 2)), np.zeros((1, 3, 2))]), {},
     "family[1]: expected an array of shape (K, 2, 2) like family[0], found shape (1, 3, 2)"),
    ("mixed kinds in a stream", iter([np.zeros((2, 2, 2)), qg.delays([[0, 0]] * 2, horizon=3)]),
     {}, "family[1]: expected items of one kind, delay arrays (K, m, p) like family[0]"),
    ("NaN", np.array([[[0, 1], [2, np.nan]]]), {},
     "family[0][1][1]: expected an integer >= 0 or inf, found nan"),
    ("negative", np.array([[[0, 1], [2, 0]], [[0, -1], [2, 0]]]), {},
     "family[1][0][1]: expected an integer >= 0 or inf, found -1"),
    ("fractional", np.array([[[0, 1.5], [2, 0]]]), {},
     "family[0][0][1]: expected an integer >= 0 or inf, found 1.5"),
    ("-inf", np.array([[[0, -np.inf], [2, 0]]]), {}, "found -inf"),
    ("the plant's size", np.zeros((1, 2, 3)), {},
     "family: expected architectures of (m, p) = (2, 2) to match the plant, found (m, p) = (2, 3)"),
    ("a matrix", np.zeros((2, 2)), {}, "stack single matrices with numpy.stack"),
    ("one structure", qg.delays([[0, 0]] * 2, horizon=3), {},
     "family: expected an iterable of structures, found one InformationStructure"),
    ("another horizon", [qg.delays([[0, 0]] * 2, horizon=4)], {},
     "family: expected structures of horizon 3, found horizon 4"),
    ("structures of two sizes", [qg.delays([[0, 0]] * 2, horizon=3), qg.delays([[0]], horizon=3)],
     {}, "family[1]: expected horizon 3 and (m, p) = (2, 2) like family[0]"),
    ("a string", "abc", {}, "family: expected structures, delay arrays (K, m, p)"),
    ("workers 0", np.zeros((1, 2, 2)), {"workers": 0}, "workers: expected an integer >= 1"),
    ("a bad method", np.zeros((1, 2, 2)), {"method": "fast"}, "method: expected one of auto"),
    ("a checkpoint for a stream", iter([np.zeros((1, 2, 2))]), {"checkpoint": "x"},
     "checkpoint: expected a family that can be regenerated"),
]


@pytest.mark.parametrize("name, family, keywords, message", BAD, ids=[r[0] for r in BAD])
def test_bad_input_names_the_key_expected_and_found(name, family, keywords, message):
    with pytest.raises(InvalidInputError) as info:
        qg.sweep(CHAIN, family, horizon=3, **keywords)
    assert message in str(info.value)


BAD_FAMILIES = [
    (dict(base=[[0, -1]]), 'base[0][1]: expected an integer >= 0 or "inf", found -1'),
    (dict(base=[[0, 1], [0]]), "base: expected a non-empty rectangular matrix"),
    (dict(base=[[0]], options=[Options(0, 0, (1,)), Options(0, 0, (2,))]),
     "options[1]: expected each entry in one group, found entry (0, 0) also in options[0]"),
    (dict(base=[[0]], options=[Options(0, 0, (1, 2), (1,))]),
     "options[0].cost: expected one number, or 2 (one each), found 1 numbers"),
    (dict(base=[[0]], options=[Options(0, 1, (1,))]),
     "options[0].output: expected an output index in 0..0, found 1"),
    (dict(base=[[0]], links=[Link(to=0, delay=1)]),
     "links[0]: expected exactly one of output (a measurement link) and source"),
    (dict(base=[[0], [0]], links=[Link(to=0, source=0, delay=1)]),
     "links[0].source: expected another controller than to, found 0"),
    (dict(base=[[0]], links=[Link(to=0, output=0, delay=1, cost=-1)]),
     "links[0].cost: expected a number >= 0, found -1"),
    (dict(base=[[0]], sensors=[0, 0]), "sensors: expected each output once, found 0 again"),
    (dict(base=[[0]], actuators=[1]), "actuators[0]: expected an input index in 0..0, found 1"),
    (dict(base=[[0] * 41], sensors=range(41)),
     "family: expected at most 1099511627776 architectures (qigraph.limits."
     "MAX_SWEEP_ARCHITECTURES), found 2199023255552"),
]


@pytest.mark.parametrize("keywords, message", BAD_FAMILIES, ids=[m.split(":")[0] for _, m in
                                                                 BAD_FAMILIES])
def test_a_bad_delay_family_names_its_parameter(keywords, message):
    with pytest.raises(InvalidInputError) as info:
        DelayFamily(keywords.pop("base"), **keywords)
    assert message in str(info.value)


def test_a_family_round_trips_through_its_sweep_table():
    _, family = example_family()
    again = DelayFamily.from_tree(json.loads(json.dumps(family.to_tree())),
                                  base=family.base.tolist())
    assert again == family and len(again) == 1024
    assert Path(EXAMPLE).read_text().count("[[sweep.links]]") == len(family.links)


def test_a_progress_bar_goes_to_standard_error_when_asked(capsys):
    problem, family = example_family()
    qi = qg.sweep(problem.plant, family, horizon=8, progress=True)
    out, err = capsys.readouterr()
    assert out == "" and "sweep: " in err and "/1024" in err and int(qi.sum()) == 538
    qg.sweep(problem.plant, family, horizon=8)
    assert capsys.readouterr() == ("", "")


def test_a_time_varying_plant_is_swept_one_structure_at_a_time():
    """A time-varying plant has no first lags: auto decides each architecture with the
    product test (the verdicts of qg.check), and the reduced test is refused."""
    N = 4
    A = [[[0, 0], [1, 0]], [[0, 0], [0, 0]], [[0, 0], [1, 0]], [[1, 0], [0, 1]]]
    plant = qg.Plant(A, [[1, 0], [0, 1]])
    rng = np.random.default_rng(7)
    family = rng.choice(np.array([0, 1, 2, np.inf]), size=(40, 2, 2))
    got = qg.sweep(plant, family, horizon=N, workers=1)
    want = [qg.check(plant, qg.delays(np.minimum(d, N).tolist(), horizon=N)).qi
            for d in family]
    assert got.tolist() == want and 0 < sum(want) < len(want)
    with pytest.raises(qg.InvalidInputError, match="time-invariant plant"):
        qg.sweep(plant, family, horizon=N, method="corollary", workers=1)
