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

from .certificates import certify, write_certificate
from .classes import (
    communication_diameter,
    delays,
    events,
    register_class,
    sensing,
    sensing_communication,
    time_varying_delays,
)
from .errors import InvalidInputError, QIGraphError
from .explanation import explain
from .graph import time_expanded_graph
from .io import Problem, dump, dumps, load, loads
from .methods import METHODS
from .nearest import closure, maximal_subset, maximum_subset
from .plant import ARITHMETICS, NUMERIC_RTOL, Plant
from .qi import Inequality, check, theorem_inequalities
from .report import QIReport, Violation
from .sampling import Witness
from .structure import InformationStructure
from .sweep import sweep
from .symbolic import SymbolicPlant
from .synthesis import Control, Disturbance, NotQIError, Synthesis, solve
from .verifier import VerifyResult, verify

__version__ = "0.2.0"

__all__ = [
    "ARITHMETICS",
    "METHODS",
    "NUMERIC_RTOL",
    "Inequality",
    "InformationStructure",
    "Control",
    "Disturbance",
    "InvalidInputError",
    "NotQIError",
    "Plant",
    "Problem",
    "QIGraphError",
    "QIReport",
    "SymbolicPlant",
    "Synthesis",
    "Violation",
    "Witness",
    "VerifyResult",
    "certify",
    "check",
    "closure",
    "communication_diameter",
    "delays",
    "dump",
    "events",
    "explain",
    "load",
    "loads",
    "dumps",
    "maximal_subset",
    "maximum_subset",
    "register_class",
    "sensing",
    "sensing_communication",
    "solve",
    "sweep",
    "theorem_inequalities",
    "time_expanded_graph",
    "time_varying_delays",
    "verify",
    "write_certificate",
]
