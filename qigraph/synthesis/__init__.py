r"""Convex robust synthesis: the paper's Problem 2, solved when the structure is QI, and
mapped back to a structured affine output feedback :math:`\mathbf u = \mathbf L \mathbf y
+ \mathbf g`.

* :mod:`~qigraph.synthesis.control`: the data (initial state, constraints, disturbance
  set, cost), exact;
* :mod:`~qigraph.synthesis.stacked`: the appendix's stacked matrices;
* :mod:`~qigraph.synthesis.disturbance`: robust counterparts by support functions and
  duality;
* :mod:`~qigraph.synthesis.formulation`: Problem 2 as sparse matrices over one vector;
* :mod:`~qigraph.synthesis.problem`: Problem 2 in cvxpy, :func:`solve`;
* :mod:`~qigraph.synthesis.invariance`: the sparsity-invariance restriction for a
  structure that is not QI; :mod:`~qigraph.synthesis.bracket`: the bracket around such
  a structure's optimum;
* :mod:`~qigraph.synthesis.maps`: :math:`\mathbf Q \leftrightarrow \mathbf L`,
  :math:`\mathbf v \leftrightarrow \mathbf g`;
* :mod:`~qigraph.synthesis.simulate`: the closed loop, its worst slack and its cost;
* :mod:`~qigraph.synthesis.text`: the report; :mod:`~qigraph.synthesis.export`: the
  controller's gains for numpy and MATLAB; :func:`qigraph.plot.tubes`: its picture.

No module here imports cvxpy (or scipy) at import time: they are imported when a
program is built.
"""

from .control import DISTURBANCE_TYPES, Control, Disturbance, box_constraints
from .maps import g_to_v, l_to_q, q_to_l, v_to_g
from .problem import (
    DEFAULT_SOLVER,
    DISPLAY_TOL,
    FEASIBILITY_TOL,
    RELAXATIONS,
    RESTRICTIONS,
    SPARSITY_TOL,
    InfeasibleRow,
    NotQIError,
    Program,
    Synthesis,
    build,
    robust_slack,
    solve,
)
from .simulate import CostReport, SlackReport, closed_loop, expected_cost, worst_slack
from .stacked import Stacked

__all__ = ["Control", "Disturbance", "DISTURBANCE_TYPES", "Stacked", "solve", "build",
           "Program", "Synthesis", "NotQIError", "InfeasibleRow", "SlackReport", "CostReport",
           "closed_loop", "worst_slack", "expected_cost", "robust_slack", "q_to_l", "l_to_q",
           "v_to_g", "g_to_v", "box_constraints", "RELAXATIONS", "RESTRICTIONS", "SPARSITY_TOL",
           "FEASIBILITY_TOL", "DISPLAY_TOL", "DEFAULT_SOLVER"]
