r"""The classes of information structures: builders, reduced tests, closures, and the
registry that makes each class one object in one place.

.. qigraph-classes-table::

Each class is a :class:`StructureClass` in the registry of :mod:`qigraph.classes.registry`:
the file reader and writer, :func:`qigraph.check` (``auto`` uses a class's reduced test,
``corollary`` requires one), the command line's messages, :mod:`qigraph.strategies`, the
table above (in the docs) and the tests all read it.  The six built-in classes are
registered with :func:`register_class`, exactly as a user's class is; a separate package
ships one through the entry-point group ``qigraph.classes``.

The reduced tests are the paper's corollaries *with the horizon taken into account*:
Corollary 1 as printed asks :math:`S\Delta_g S \le S` for every :math:`g \le n-1`, but
Theorem 1 only involves :math:`g \le N-2`; for :math:`N \le n` the printed test is
stricter than QI (see ``docs/theory.rst``).  Here :math:`g` runs to
:math:`\min(n, N-1) - 1`, which is exact for every horizon.  The delay classes have
reduced tests of their own, derived in ``docs/theory.rst`` ("Delay structures"):
Corollary D (:func:`delays_test`, and :func:`delays_qi` for many delay matrices at once)
and Corollary E (:func:`time_varying_delays_test`).  All of them work on the parameters
and never build the stacked :math:`\mathbf S`; the QI closures of the delay classes stay
in their class (:data:`CLASS_CLOSURES`).

Sensing and sensing with communication are delay structures too (input :math:`a`
knows :math:`y^b_j` from :math:`j + d_{ab}` on, with :math:`d_{ab}` 0 or never, or the
least :math:`r` with :math:`(Z^r S)(a, b) = 1`): their structures are built that way,
and when their corollary fails, their violations, one per violated entry, come from
Corollary D.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping

from . import blocks as _blocks
from . import delays as _delays
from . import events as _events
from . import sensing as _sensing
from . import sensing_communication as _sensing_communication
from . import time_varying_delays as _time_varying_delays
from ._common import EntryViolations
from .delays import (
    DELAYS_QI_CHUNK,
    corollary_d,
    delays,
    delays_closure,
    delays_qi,
    delays_test,
    first_lags,
)
from .events import events
from .registry import (
    ENTRY_POINT_GROUP,
    Field,
    StructureClass,
    class_closures,
    class_names,
    classes,
    get_class,
    rebuild,
    reduced_tests,
    register_class,
    unregister_class,
)
from .sensing import sensing, sensing_test
from .sensing_communication import (
    communication_diameter,
    sensing_communication,
    sensing_communication_test,
)
from .time_varying_delays import (
    time_varying_delays,
    time_varying_delays_closure,
    time_varying_delays_test,
)

__all__ = [
    "sensing",
    "sensing_communication",
    "delays",
    "time_varying_delays",
    "events",
    "communication_diameter",
    "sensing_test",
    "sensing_communication_test",
    "first_lags",
    "delays_test",
    "corollary_d",
    "delays_qi",
    "DELAYS_QI_CHUNK",
    "time_varying_delays_test",
    "EntryViolations",
    "delays_closure",
    "time_varying_delays_closure",
    "REDUCED_TESTS",
    "CLASS_CLOSURES",
    "ENTRY_POINT_GROUP",
    "Field",
    "StructureClass",
    "register_class",
    "unregister_class",
    "get_class",
    "classes",
    "class_names",
    "rebuild",
    "reduced_tests",
    "class_closures",
]

for _module in (_blocks, _sensing, _sensing_communication, _delays, _time_varying_delays,
                _events):
    _module.register()


class _RegistryView(Mapping):
    """A read-only, live view of one attribute of the registered classes."""

    def __init__(self, read: Callable[[], dict], doc: str):
        self._read = read
        self.__doc__ = doc

    def __getitem__(self, name: str):
        return self._read()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._read())

    def __len__(self) -> int:
        return len(self._read())

    def __repr__(self) -> str:
        return f"{{{', '.join(repr(k) for k in self)}}}"


REDUCED_TESTS: Mapping[str, Callable] = _RegistryView(
    reduced_tests, "The reduced tests of the registered classes that have one, by name: "
    "``test(structure, deltas, *, n) -> (count, violations)``.")
"""Reduced tests by class (a live view of the registry):
``test(structure, deltas, *, n) -> (count, violations)``; ``violations`` is a list or an
:class:`EntryViolations` (one per violated entry, made on demand)."""

CLASS_CLOSURES: Mapping[str, Callable] = _RegistryView(
    class_closures, "The closures that stay in their class, by name.")
"""Closures that stay in their class, by class (a live view of the registry):
``closure(structure, deltas)`` returns the least QI structure containing ``structure``,
as a structure of the same class.  ``sensing`` and ``sensing-communication`` have none:
their least QI superset is not of their class in general, and the least QI superset
*within* the class is larger (``sensing``) or need not exist (``sensing-communication``;
``docs/theory.rst``)."""
