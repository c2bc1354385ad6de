"""Exact Markov patterns Struct(C A^g B): python-flint against sympy's DomainMatrix.

qigraph computes C A^g B exactly as integer matrices (denominators cleared) with
python-flint's ``fmpz_mat``.  This script times the same recursion X <- A X, pattern of
C X with sympy's ``DomainMatrix`` over ZZ, in one run, on a random sparse integer
plant, and checks the patterns agree.  sympy uses python-flint for its integers when it
is installed; the ``python`` ground types (``SYMPY_GROUND_TYPES=python``) are timed in a
child process as well.

Run: ``python benchmarks/markov.py [--n 80] [--count 98]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np


def plant(n: int, seed: int):
    rng = np.random.default_rng(seed)
    A = rng.integers(-2, 3, (n, n)) * (rng.random((n, n)) < 3 / n)
    B = np.eye(n, dtype=int)
    C = np.eye(n, dtype=int)
    return A, B, C


def with_flint(A, B, C, count):
    import flint

    Af, X, Cf = (flint.fmpz_mat(M.tolist()) for M in (A, B, C))
    out = []
    for _ in range(count):
        out.append(np.array((Cf * X).entries(), dtype=object).reshape(C.shape[0], B.shape[1]) != 0)
        X = Af * X
    return out


def with_sympy(A, B, C, count):
    from sympy import ZZ
    from sympy.polys.matrices import DomainMatrix

    Ad, X, Cd = (DomainMatrix.from_list(M.tolist(), ZZ) for M in (A, B, C))
    out = []
    for _ in range(count):
        out.append(np.array((Cd * X).to_list(), dtype=object) != 0)
        X = Ad * X
    return out


def best(fn, *args, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn(*args)
        times.append(time.perf_counter() - t)
    return min(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=80)
    parser.add_argument("--count", type=int, default=98)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", choices=["sympy"], help=argparse.SUPPRESS)
    args = parser.parse_args()
    A, B, C = plant(args.n, args.seed)
    if args.only == "sympy":
        print(best(with_sympy, A, B, C, args.count)[0])
        return
    t_flint, ref = best(with_flint, A, B, C, args.count)
    t_sympy, other = best(with_sympy, A, B, C, args.count)
    assert all((x == y).all() for x, y in zip(ref, other, strict=True))
    env = {**os.environ, "SYMPY_GROUND_TYPES": "python"}
    child = [sys.executable, __file__, "--only", "sympy", "--n", str(args.n),
             "--count", str(args.count), "--seed", str(args.seed)]
    t_py = float(subprocess.run(child, env=env, check=True, capture_output=True,
                                text=True).stdout)
    import sympy

    print(f"n = {args.n}, Delta_0..Delta_{args.count - 1}, seed {args.seed}")
    print(f"  python-flint fmpz_mat           {t_flint:8.3f} s")
    print(f"  sympy DomainMatrix (ZZ, {sympy.external.gmpy.GROUND_TYPES:>6})  {t_sympy:8.3f} s"
          f"   flint is {t_sympy / t_flint:5.1f}x faster")
    print(f"  sympy DomainMatrix (ZZ, python)  {t_py:8.3f} s   flint is {t_py / t_flint:5.1f}x faster")


if __name__ == "__main__":
    main()
