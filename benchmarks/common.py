"""What ``benchmarks/explain.py`` and ``benchmarks/nearest.py`` share: the random
structures of issue 15, timing with its spread and peak memory, and the size at which a
command passes a time budget.

The instances: banded plants (``benchmarks/check.py``: x_i driven by x_{i-1}, x_i,
x_{i+1}, B = C = I, so m = p = n) and random causal structures of density 0.05, one
independent coin per causal entry.  Stacked rows are m (N + 1).
"""

from __future__ import annotations

import math
import time
import tracemalloc
from dataclasses import dataclass

import numpy as np
from check import banded_plant  # the benchmark next door (benchmarks/check.py)

import qigraph as qg

DENSITY = 0.05


def random_case(m: int, N: int, *, seed: int, density: float = DENSITY
                ) -> tuple[qg.Plant, qg.InformationStructure]:
    """A banded plant with m = p = n and a random causal structure over horizon N."""
    rng = np.random.default_rng(seed)
    plant = banded_plant(m, rng=rng)
    S = np.zeros((m * (N + 1), m * (N + 1)), dtype=bool)
    for k in range(N):
        S[k * m:(k + 1) * m, :(k + 1) * m] = rng.random((m, (k + 1) * m)) < density
    return plant, qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=m)


@dataclass(frozen=True)
class Timing:
    """Wall and CPU times of ``repeat`` runs, and the peak traced memory of one more.

    The machine is shared: the wall time of a run grows with the other engineers' load,
    its CPU time (``time.process_time``, all threads) much less, so both are printed."""

    best: float
    worst: float
    cpu: float  # the CPU time of the run with the best wall time
    peak: float | None  # bytes (tracemalloc, which numpy reports its buffers to)

    @property
    def idle(self) -> float:
        """An estimate of the wall time on an idle machine: the smaller of the wall and
        the CPU time (the CPU time of single-threaded code is its time on an idle core;
        threaded code's wall time is below its CPU time)."""
        return min(self.best, self.cpu)

    def ratio(self, new: Timing) -> str:
        """How many times ``new`` is faster than this, in wall and in CPU time."""
        return f"{self.best / new.best:5.1f}x faster (cpu {self.cpu / new.cpu:.1f}x)"

    def __str__(self) -> str:
        spread = "" if self.worst == self.best else f" (to {self.worst:.3g})"
        memory = "" if self.peak is None else f", peak {self.peak / 2**20:7.1f} MiB"
        return f"{self.best:8.3g} s{spread}, cpu {self.cpu:.3g} s{memory}"


def measure(fn, *, repeat: int, memory: bool = True) -> tuple[Timing, object]:
    """Time ``fn()`` ``repeat`` times, then trace one run's peak memory (unless
    ``memory`` is false: tracing slows down code that builds many Python objects)."""
    runs, out = [], None
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        out = fn()
        runs.append((time.perf_counter() - wall, time.process_time() - cpu))
    peak = None
    if memory:
        tracemalloc.start()
        fn()
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    best = min(runs)
    return Timing(best[0], max(runs)[0], best[1], peak), out


def exponent(sizes: list[int], seconds: list[float]) -> float:
    """The least-squares slope of log(time) against log(size), over the last three."""
    x, y = np.log(sizes[-3:]), np.log(seconds[-3:])
    return float(np.polyfit(x, y, 1)[0]) if len(x) > 1 else math.nan


def passes(sizes: list[int], seconds: list[float], *, budget: float = 60.0) -> str:
    """Where the time (:attr:`Timing.idle`) passes ``budget``: measured, or extrapolated
    from the last size with the fitted exponent."""
    for size, t in zip(sizes, seconds, strict=True):
        if t > budget:
            return f"passes {budget:g} s by {size} rows (measured)"
    alpha = exponent(sizes, seconds)
    if not alpha > 0:
        return "no growth to extrapolate from"
    return (f"passes {budget:g} s near {sizes[-1] * (budget / seconds[-1]) ** (1 / alpha):,.0f}"
            f" rows (extrapolated with exponent {alpha:.2f})")


def summary(sizes: list[int], seconds: list[float]) -> str:
    """The scaling exponent and where the time passes 60 s, in one line."""
    return (f"  scaling exponent {exponent(sizes, seconds):.2f} (time against stacked rows, the "
            f"last {min(3, len(sizes))} sizes, idle-machine estimate); {passes(sizes, seconds)}")
