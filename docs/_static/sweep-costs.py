"""Draw ``docs/_static/sweep-costs.png`` (docs/sweeps.rst): the architectures of
``examples/sweeps/platoon.toml`` by exact total cost, QI and not QI, with the cheapest
QI architecture marked.  Run from the repository root:
``python docs/_static/sweep-costs.py``."""

from __future__ import annotations

from fractions import Fraction

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import qigraph as qg  # noqa: E402
from qigraph.io import load_sections  # noqa: E402
from qigraph.sweep import DelayFamily  # noqa: E402

problem, extra = load_sections("examples/sweeps/platoon.toml", sections=("sweep",))
family = DelayFamily.from_tree(extra["sweep"], base=problem.structure.parameters["delays"])
qi = qg.sweep(problem.plant, family, horizon=problem.structure.horizon)
costs = family.costs(range(len(family)))
levels = sorted(set(costs))
yes = np.array([sum(1 for c, q in zip(costs, qi, strict=True) if c == x and q) for x in levels])
no = np.array([sum(1 for c, q in zip(costs, qi, strict=True) if c == x and not q)
               for x in levels])
x = np.array([float(c) for c in levels])

fig, ax = plt.subplots(figsize=(7, 3.6), dpi=120)
ax.bar(x, yes, width=0.4, color="#2a7f62", label=f"QI ({qi.sum()})")
ax.bar(x, no, width=0.4, bottom=yes, color="#c9c9c9", label=f"not QI ({(~qi).sum()})")
cheapest = min(c for c, q in zip(costs, qi, strict=True) if q)
ax.annotate(f"cheapest QI: cost {cheapest}\n(slow radars, two 3-step links)",
            xy=(float(cheapest), yes[levels.index(cheapest)] + no[levels.index(cheapest)]),
            xytext=(float(cheapest) - 0.9, 50), arrowprops={"arrowstyle": "->"}, fontsize=9)
ax.set_xlabel("total cost of the architecture (radars, links)")
ax.set_ylabel("architectures")
ax.set_title("examples/sweeps/platoon.toml: 1,024 architectures, horizon 8", fontsize=10)
ax.set_xticks([float(c) for c in levels if c.denominator == 1])
ax.legend(frameon=False)
ax.spines[["top", "right"]].set_visible(False)
fig.tight_layout()
fig.savefig("docs/_static/sweep-costs.png")
assert cheapest == Fraction(1)
