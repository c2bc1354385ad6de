"""Time ``certify``, ``verify`` and ``closure`` for growing m = p = n and horizon N.

Plants are banded (``benchmarks/check.py``: x_i driven by x_{i-1}, x_i, x_{i+1}, B = C = I).
For each size two structures are timed:

* ``random``: a random causal structure (density 0.05), not QI: the certificate holds the
  single-entry witness and the non-convexity witness, and ``verify`` recomputes the
  Markov parameters and the Neumann series exactly;
* ``closed``: its QI closure: the certificate records the Markov patterns and ``verify``
  redoes the whole QI test (Definition 2 with bit masks) from its own exact Markov
  parameters, the expensive case.

``closure`` is timed on the random structure, and ``maximal_subset`` too while the
structure has at most ``SUBSET_ENTRIES`` entries (it removes entries one at a time,
updating its tallies, and then offers each removed entry back).  Each time is the best of
``--repeat`` runs (``maximal_subset``: one run).

Then ``verify`` at scale (``SCALE_SIZES``: 6,440 and 12,880 stacked rows): each
certificate is written to a file and ``qigraph.verify(path)`` is run in a child process,
which reports its wall and CPU times (best of ``--repeat``; the CPU time is the steadier
figure on a shared machine) and its peak resident memory; the baseline
is the verifier of commit ``BASELINE`` (read from git, the algorithm before the bit-mask
products: Fraction-free integer Markov matrices, but the whole CB support row by row and
one OR per nonzero of S CB S), in the same kind of child, once.  ``reader`` is the
shared problem reader alone (``qigraph.loads`` of the embedded problem's JSON text), the
part of ``verify`` that is not the verifier's own.

Run: ``python benchmarks/certify.py`` (``--quick`` for the two smallest sizes and a small
scale test; ``--scale-only`` for the scale table).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from check import banded_plant  # the benchmark next door (benchmarks/check.py)

import qigraph as qg
from qigraph.nearest import closure, maximal_subset

SIZES = ((5, 10), (10, 20), (20, 20), (20, 40), (40, 40), (40, 80))
"""(m = p = n, N)."""

SCALE_SIZES = ((40, 160), (80, 160))
"""(m = p = n, N) for ``verify`` at scale: 6,440 and 12,880 stacked rows, m (N + 1)."""

QUICK_SCALE_SIZES = ((20, 40),)

BASELINE = "af8d172"
"""The commit whose ``qigraph/verifier.py`` is the baseline."""

SUBSET_ENTRIES = 5000
ROOT = Path(__file__).resolve().parents[1]


def best(fn, *, repeat: int) -> tuple[float, object]:
    out, times = None, []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def structures(*, m: int, N: int, seed: int):
    rng = np.random.default_rng(seed)
    plant = banded_plant(m, rng=rng)
    S = np.zeros((m * (N + 1), m * (N + 1)), dtype=bool)
    for k in range(N):
        S[k * m:(k + 1) * m, :(k + 1) * m] = rng.random((m, (k + 1) * m)) < 0.05
    random = qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=m)
    return plant, random, S


def run(*, m: int, N: int, seed: int, repeat: int) -> None:
    plant, random, S = structures(m=m, N=N, seed=seed)
    t_closure, closed = best(lambda: closure(plant, random), repeat=repeat)
    row = [f"m = p = n = {m:3d}, N = {N:3d}", f"closure {t_closure:7.3f} s"]
    if int(S.sum()) <= SUBSET_ENTRIES:
        t_subset, _ = best(lambda: maximal_subset(plant, random), repeat=1)
        row.append(f"maximal_subset ({int(S.sum())} entries) {t_subset:7.3f} s")
    for name, structure in (("random", random), ("closed", closed)):
        t_cert, cert = best(lambda s=structure: qg.certify(plant, s), repeat=repeat)
        t_ver, result = best(lambda c=cert: qg.verify(c), repeat=repeat)
        assert result.valid, result.reason
        verdict = "QI" if cert["qi"] else "not QI"
        row.append(f"{name} ({verdict}): certify {t_cert:7.3f} s, verify {t_ver:7.3f} s")
    print("  ".join(row), flush=True)


# -- verify at scale, in child processes ---------------------------------------------------

def baseline_verify():
    """The ``verify`` of commit :data:`BASELINE`, loaded from git as a module of qigraph."""
    source = subprocess.run(["git", "show", f"{BASELINE}:qigraph/verifier.py"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "verifier_baseline.py"
        path.write_text(source)
        spec = importlib.util.spec_from_file_location("qigraph._verifier_baseline", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # for its dataclass
        spec.loader.exec_module(module)
    return module.verify


def child(what: str, path: str, repeat: int) -> None:
    """Run one measurement and print it as JSON: seconds (best), verdict, peak RSS."""
    if what == "reader":
        with open(path, encoding="utf-8") as f:
            text = json.dumps(json.load(f)["problem"])
        fn = lambda: qg.loads(text, format="json")  # noqa: E731
    else:
        verify = qg.verify if what == "new" else baseline_verify()
        fn = lambda: verify(path)  # noqa: E731
    times = []
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        out = fn()
        times.append((time.perf_counter() - wall, time.process_time() - cpu))
    valid = out.valid if what != "reader" else True
    print(json.dumps({"seconds": min(t[0] for t in times), "cpu": min(t[1] for t in times),
                      "valid": valid,
                      "reason": out.reason[:60] if what != "reader" else "",
                      "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))


def measure(what: str, path: Path, repeat: int) -> dict:
    out = subprocess.run([sys.executable, __file__, "--child", what, str(path),
                          "--repeat", str(repeat)], capture_output=True, text=True,
                         cwd=Path(__file__).parent)
    if out.returncode:
        return {"error": out.stderr.strip().splitlines()[-1]}
    return json.loads(out.stdout)


def scale(*, m: int, N: int, seed: int, repeat: int, baseline: bool, folder: Path) -> None:
    plant, random, _ = structures(m=m, N=N, seed=seed)
    closed = closure(plant, random)
    for name, structure in (("closed", closed), ("random", random)):
        cert = qg.certify(plant, structure)
        path = folder / f"{name}-{m}-{N}.cert.json"
        path.write_text(json.dumps(cert))
        verdict = "QI" if cert["qi"] else "not QI"
        print(f"verify {name} ({verdict}), m = p = n = {m}, N = {N}, {m * (N + 1)} rows, "
              f"{path.stat().st_size / 2**20:.0f} MiB", flush=True)
        new = measure("new", path, repeat)
        reader = measure("reader", path, repeat)
        assert new.get("valid"), new
        print(f"  new       {new['seconds']:8.2f} s  (cpu {new['cpu']:7.2f} s)  peak "
              f"{new['rss'] / 2**30:5.2f} GiB   best of {repeat}; the shared reader alone "
              f"{reader['seconds']:.2f} s (cpu {reader['cpu']:.2f} s), peak "
              f"{reader['rss'] / 2**30:.2f} GiB", flush=True)
        if baseline:
            old = measure("baseline", path, 1)
            if "error" in old:
                print(f"  baseline  failed: {old['error']}", flush=True)
                continue
            assert old["valid"], old
            print(f"  baseline  {old['seconds']:8.2f} s  (cpu {old['cpu']:7.2f} s)  peak "
                  f"{old['rss'] / 2**30:5.2f} GiB   one run; new is "
                  f"{old['seconds'] / new['seconds']:.1f}x faster "
                  f"(cpu {old['cpu'] / new['cpu']:.1f}x), {old['rss'] / new['rss']:.1f}x less "
                  "memory", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--scale-only", action="store_true")
    parser.add_argument("--no-baseline", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--child", nargs=2, metavar=("WHAT", "PATH"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child, repeat=args.repeat)
        return
    if not args.scale_only:
        for m, N in SIZES[:2] if args.quick else SIZES:
            run(m=m, N=N, seed=args.seed, repeat=args.repeat)
    with tempfile.TemporaryDirectory() as folder:
        for m, N in QUICK_SCALE_SIZES if args.quick else SCALE_SIZES:
            scale(m=m, N=N, seed=args.seed, repeat=args.repeat, baseline=not args.no_baseline,
                  folder=Path(folder))


if __name__ == "__main__":
    main()
