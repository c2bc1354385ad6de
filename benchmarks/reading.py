"""Benchmark reading a problem file with a large plant matrix: qigraph's reader against the
reader of the previous release, measured in the same run on the same files.

The file holds an n x n matrix A (n = 3,000 by default: 9 million entries), B = a column
of ones, and a sensing structure of horizon 2, written as TOML and as JSON, with entries
either small integers or six-decimal numbers such as ``-0.318027`` (exact: 1/10^6 units).

* ``qigraph``: :func:`qigraph.load` (large TOML arrays read by the JSON parser, float
  literals kept as text, the matrix parsed in numpy passes into integer numerators over
  a common denominator; Fraction objects made only when asked for);
* ``baseline``: the previous reader, kept verbatim below: tomllib or json with a
  ``parse_float`` hook making one Fraction per literal, then one Fraction per entry.

Run: ``python benchmarks/reading.py`` (``--size 1000`` for a quick run; ``--no-baseline``
to skip the slow baseline, which takes minutes at n = 3,000).
"""

from __future__ import annotations

import argparse
import json
import math
import numbers
import tempfile
import time
import tomllib
from fractions import Fraction
from pathlib import Path

import numpy as np

import qigraph as qg

# -- the baseline: the previous release's reader (qigraph 0.1.0, io.py and rational.py) -----

def _baseline_exact_float(text: str):
    try:
        return Fraction(text)
    except ValueError:
        return float(text)


def _baseline_as_fraction(value) -> Fraction:
    if isinstance(value, Fraction):
        return value
    if isinstance(value, numbers.Integral):
        return Fraction(int(value))
    if isinstance(value, str):
        return Fraction(value.strip())
    f = float(value)
    if not math.isfinite(f):
        raise ValueError(f)
    return Fraction(f)


def _baseline_matrix(rows) -> np.ndarray:
    out = np.empty((len(rows), len(rows[0])), dtype=object)
    for i, row in enumerate(rows):
        for j, x in enumerate(row):
            out[i, j] = _baseline_as_fraction(x)
    return out


def baseline_load(path: Path):
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".json":
        tree = json.loads(text, parse_float=_baseline_exact_float)
    else:
        tree = tomllib.loads(text, parse_float=_baseline_exact_float)
    return {key: _baseline_matrix(value) for key, value in tree["plant"].items()}


# -- the files -------------------------------------------------------------------------------

def write_files(folder: Path, n: int, kind: str) -> dict[str, Path]:
    rng = np.random.default_rng(0)
    if kind == "integers":
        A = rng.integers(-9, 10, size=(n, n)).tolist()
        cells = [", ".join(str(x) for x in row) for row in A]
    else:
        A = np.round(rng.standard_normal((n, n)), 6)
        cells = [", ".join(f"{x:.6f}" for x in row) for row in A]
    rows = ",\n  ".join(f"[{c}]" for c in cells)
    B = ", ".join("[1]" for _ in range(n))
    toml = (f"[plant]\nA = [\n  {rows}\n]\nB = [{B}]\n\n[structure]\ntype = \"sensing\"\n"
            f"horizon = 2\nS = [[1{', 0' * (n - 1)}]]\n")
    js = (f'{{"plant": {{"A": [{rows}], "B": [{B}]}}, "structure": {{"type": "sensing", '
          f'"horizon": 2, "S": [[1{", 0" * (n - 1)}]]}}}}')
    out = {"toml": folder / f"{kind}.toml", "json": folder / f"{kind}.json"}
    out["toml"].write_text(toml)
    out["json"].write_text(js)
    return out


def timed(fn, *args) -> tuple[float, object]:
    start = time.perf_counter()
    value = fn(*args)
    return time.perf_counter() - start, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=3000)
    parser.add_argument("--no-baseline", action="store_true")
    args = parser.parse_args()
    n = args.size
    print(f"reading an {n} x {n} plant matrix ({n * n:,} entries)")
    print(f"{'entries':>10} {'format':>6} {'MB':>6} {'qigraph s':>10} {'baseline s':>11} "
          f"{'ratio':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        for kind in ("integers", "decimals"):
            files = write_files(Path(tmp), n, kind)
            for fmt, path in files.items():
                ours, problem = timed(qg.load, path)
                size = path.stat().st_size / 1e6
                if args.no_baseline:
                    print(f"{kind:>10} {fmt:>6} {size:6.0f} {ours:10.2f} {'-':>11} {'-':>7}")
                    continue
                theirs, plant = timed(baseline_load, path)
                same = all(np.array_equal(problem.plant.A[i], plant["A"][i])
                           for i in range(0, n, max(1, n // 50)))
                assert same, "the two readers disagree"
                print(f"{kind:>10} {fmt:>6} {size:6.0f} {ours:10.2f} {theirs:11.2f} "
                      f"{theirs / ours:6.1f}x")


if __name__ == "__main__":
    main()
