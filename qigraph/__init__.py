"""qigraph: quadratic invariance of finite-horizon information structures, with proof.

Decides whether optimal robust distributed control under an information structure is
a convex problem (Furieri and Kamgarpour, Theorem 1), several independent ways.

Examples
--------
>>> import qigraph as qg
>>> plant = qg.Plant([[0, 1], [0, 0]], [[0, 0], [1, 0]], D=None)
>>> report = qg.check(plant, qg.sensing([[1, 0], [0, 1]], horizon=3))
>>> report.qi, report.method
(False, 'corollary')
"""

from .classes import (
    communication_diameter,
    delays,
    events,
    sensing,
    sensing_communication,
    time_varying_delays,
)
from .errors import InvalidInputError, QIGraphError
from .io import Problem, dump, load, loads
from .plant import ARITHMETICS, NUMERIC_RTOL, Plant
from .qi import METHODS, Inequality, check, theorem_inequalities
from .report import QIReport, Violation
from .structure import InformationStructure

__version__ = "0.1.0"

__all__ = [
    "ARITHMETICS",
    "METHODS",
    "NUMERIC_RTOL",
    "Inequality",
    "InformationStructure",
    "InvalidInputError",
    "Plant",
    "Problem",
    "QIGraphError",
    "QIReport",
    "Violation",
    "check",
    "communication_diameter",
    "delays",
    "dump",
    "events",
    "load",
    "loads",
    "sensing",
    "sensing_communication",
    "theorem_inequalities",
    "time_varying_delays",
]
