"""Exact Markov patterns Struct(C A^g B): residues modulo primes against python-flint.

qigraph computes the patterns exactly from the integer matrices (denominators cleared):
for large plants modulo word-size primes whose product exceeds twice a bound on the
entries, in float64 BLAS (``qigraph.plant._modular_patterns``), for small ones with
python-flint's ``fmpz_mat`` (``_fmpz_patterns``), skipping identity factors B = I, C = I
in both.  Baselines, timed in the same run on the same plants, with the patterns checked
equal:

* ``fmpz``: the recursion X <- A X, pattern of C X, with python-flint's ``fmpz_mat``,
  multiplying by every factor (the exact path before the residues);
* ``DomainMatrix``: the same recursion with sympy's ``DomainMatrix`` over ZZ, with sympy's
  default ground types and (in a child process) its pure-Python ones (first plant only).

Plants: the banded chain of ``benchmarks/check.py`` (A tridiagonal with gains in
{-2, -1, 1, 2}, B = C = I; the plant of ``benchmarks/kernel.py``), a random sparse A with
B = C = I or with dense random B and C, and the banded A scaled by 10^30 (entries past
64 bits).  ``--small`` times both exact paths on small plants, the data behind
``qigraph.plant._MODULAR_WORK``.

Run: ``python benchmarks/markov.py`` (``--quick``: the n = 80 plants only).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np
from check import banded_plant  # the benchmark next door (benchmarks/check.py)

import qigraph as qg
from qigraph import plant as plant_module


def sparse_plant(n: int, seed: int, *, general: bool = False):
    rng = np.random.default_rng(seed)
    A = rng.integers(-2, 3, (n, n)) * (rng.random((n, n)) < 3 / n)
    if not general:
        return A, np.eye(n, dtype=int), np.eye(n, dtype=int)
    return A, rng.integers(-2, 3, (n, n // 2)), rng.integers(-2, 3, (n // 2, n))


def banded(n: int, *, scale: int = 1):
    A = banded_plant(n, rng=np.random.default_rng(0)).A
    A = np.array([[int(x) * scale for x in row] for row in A], dtype=object)
    return A, np.eye(n, dtype=int), np.eye(n, dtype=int)


def with_flint(A, B, C, count):
    import flint

    Af, X, Cf = (flint.fmpz_mat([[int(x) for x in row] for row in M.tolist()])
                 for M in (A, B, C))
    out = []
    for _ in range(count):
        out.append(np.array((Cf * X).entries(), dtype=object).reshape(C.shape[0], B.shape[1]) != 0)
        X = Af * X
    return out


def with_sympy(A, B, C, count):
    from sympy import ZZ
    from sympy.polys.matrices import DomainMatrix

    Ad, X, Cd = (DomainMatrix.from_list([[int(x) for x in row] for row in M.tolist()], ZZ)
                 for M in (A, B, C))
    out = []
    for _ in range(count):
        out.append(np.array((Cd * X).to_list(), dtype=object) != 0)
        X = Ad * X
    return out


def with_qigraph(A, B, C, count):
    return list(qg.Plant(A.tolist(), B.tolist(), C.tolist()).markov_patterns(count))


def forced(path):
    """One exact path of Plant._exact, whatever the dispatch would choose."""
    def run(A, B, C, count):
        ints = [np.array(M.tolist(), dtype=object) for M in (A, B, C)]
        Bi, Ci = (None if plant_module._is_identity(M) else M for M in ints[1:])
        return list(path(ints[0], Bi, Ci, start=0, stop=count))
    return run


def best(fn, *args, repeat=3):
    times, result = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn(*args)
        times.append(time.perf_counter() - t)
    return min(times), max(times), result


def versus(reference: float, seconds: float) -> str:
    ratio = reference / seconds
    return (f"{ratio:6.1f}x faster than fmpz" if ratio >= 1 else
            f"{1 / ratio:6.1f}x slower than fmpz")


def compare(name, A, B, C, count, *, methods, repeat):
    print(f"\n{name}: n = {A.shape[0]}, m = {B.shape[1]}, p = {C.shape[0]}, "
          f"Delta_0..Delta_{count - 1}")
    t_ref, worst, ref = best(with_flint, A, B, C, count, repeat=repeat)
    print(f"  {'fmpz (baseline)':<30} {t_ref:9.4f} s  (spread {worst / t_ref:4.2f})")
    for label, fn in methods:
        t, worst, got = best(fn, A, B, C, count, repeat=repeat)
        assert all(np.array_equal(x, y) for x, y in zip(ref, got, strict=True)), label
        print(f"  {label:<30} {t:9.4f} s  (spread {worst / t:4.2f})   {versus(t_ref, t)}")
    return t_ref


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the n = 80 plants only")
    parser.add_argument("--small", action="store_true",
                        help="both exact paths on small plants (the dispatch threshold)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--only", choices=["sympy"], help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.only == "sympy":
        print(best(with_sympy, *sparse_plant(80, 0), 98)[0])
        return
    import sympy

    qigraph = ("qigraph (residues)", with_qigraph)
    t_ref = compare("random sparse A, B = C = I", *sparse_plant(80, 0), 98,
                    repeat=args.repeat,
                    methods=[qigraph, ("fmpz, identities skipped",
                                       forced(plant_module._fmpz_patterns)),
                             (f"DomainMatrix ({sympy.external.gmpy.GROUND_TYPES})",
                              with_sympy)])
    child = [sys.executable, __file__, "--only", "sympy"]
    t_py = float(subprocess.run(child, env={**os.environ, "SYMPY_GROUND_TYPES": "python"},
                                check=True, capture_output=True, text=True).stdout)
    print(f"  {'DomainMatrix (python)':<30} {t_py:9.4f} s  (child process)  {versus(t_ref, t_py)}")
    compare("banded A, B = C = I", *banded(80), 199, repeat=args.repeat,
            methods=[qigraph, ("fmpz, identities skipped", forced(plant_module._fmpz_patterns))])
    compare("random sparse A, dense B and C", *sparse_plant(80, 0, general=True), 199,
            repeat=args.repeat, methods=[qigraph])
    if not args.quick:
        compare("banded A times 10^30, B = C = I", *banded(40, scale=10**30), 79,
                repeat=args.repeat, methods=[qigraph])
        compare("banded A, B = C = I", *banded(160), 199, repeat=1,
                methods=[qigraph, ("fmpz, identities skipped",
                                   forced(plant_module._fmpz_patterns))])
    if args.small:
        for n, count in ((3, 5), (6, 10), (10, 20), (16, 30), (20, 39)):
            for label, plant in (("banded", banded(n)),
                                 ("random sparse, dense B and C",
                                  sparse_plant(n, 1, general=True))):
                work = n * n * max(plant[1].shape[1], plant[2].shape[0]) * count
                compare(f"{label} (n^2 max(m, p) count = {work}, threshold "
                        f"{plant_module._MODULAR_WORK})", *plant, count, repeat=5,
                        methods=[("residues", forced(plant_module._modular_patterns)),
                                 ("fmpz, identities skipped",
                                  forced(plant_module._fmpz_patterns))])


if __name__ == "__main__":
    main()
