r"""Robust QI under lost packets and memory faults: :func:`robust_qi` and :func:`robust_closure`.

An ``events`` structure (:func:`qigraph.events`) says what each input measures, receives
and forgets.  A **drop** is a ``receive`` event that does not happen; a **memory fault**
is an unplanned ``forget``.  A *realization* :math:`\mathbf S(X, Y)` is the structure with
the receive events of :math:`X` lost and the forget events of :math:`Y` added: a lost
reception removes the fact from that time on, until it is received (or measured) again,
or forgotten anyway.  ``measure`` and ``reliable`` events are never lost.  The structure
is **robustly QI to D drops (and F faults)** when every realization with
:math:`|X| \le D` (and :math:`|Y| \le F`) is QI; its **margin** is the largest such
:math:`D`.  Events are sets: a receive event listed twice is one packet.

The reduction lemma (``docs/robustness.rst``, checked by ``proofs/robust_drops.py``)
makes this exact in polynomial time, without enumerating realizations.  Call a fact
:math:`f = (a, j, b)` (input :math:`a` knows :math:`y^b_j`) at time :math:`k > j` an
entry :math:`e = (k, j, a, b)`.  Its *window* is :math:`[\tau, k]`, :math:`\tau` the last
planned forget of :math:`f` at or before :math:`k` (the fact's receptions since then
are what keep it known at :math:`k`).

1. *Monotone*: :math:`X \subseteq X'`, :math:`Y \subseteq Y'` imply
   :math:`\mathbf S(X', Y') \le \mathbf S(X, Y)`.
2. *Local*: losing or forgetting events of a fact changes the entries of that fact only.
3. A violation of Theorem 1 in :math:`\mathbf S(X, Y)` at :math:`e` has left-hand side
   entries :math:`(k, h, a, c)` and :math:`(h-g-1, j, d, b)`; the first is another fact,
   the second is the fact of :math:`e` iff :math:`d = a`.  Keeping only the events of
   :math:`(X, Y)` on the fact of :math:`e` keeps both left-hand sides (by 1 and 2, and
   unchanged for the fact of :math:`e`) and still removes :math:`e`: a smaller
   realization with the same violation.  So a *smallest* breaking realization acts on
   one fact, and its size is the cost of removing one entry :math:`e` whose left-hand
   sides survive:

   * with drops only: every receive event of :math:`f` in the window (impossible when a
     ``measure`` or ``reliable`` event is in it); a witness with :math:`d = a` survives
     iff its time :math:`h-g-1` is before :math:`\tau` (else its own window lies inside
     :math:`e`'s and dies with it);
   * with one fault: forget :math:`f` at time :math:`k` and drop its reception at time
     :math:`k`, if any (impossible with a ``reliable`` one then); every witness survives.

So :func:`robust_qi` costs one stacked product :math:`\mathbf S\boldsymbol\Delta` (and its
product with :math:`\mathbf S`, split by whether :math:`d = a`), :math:`O(N)` array passes
over the :math:`mp(N+1)N` entries, and one check of the breaking realization found:
:math:`O(m^2 p N^3)` bit operations at most, against :math:`\sum_{i \le D}\binom{R}{i}`
QI tests for the enumeration of :math:`R` receive events.

``delays`` structures are read as events: output :math:`b` of time :math:`l` reaches
input :math:`a` in one message received at time :math:`l + d_{ab}` (a measurement when
:math:`d_{ab} = 0`).  Other classes are refused: in ``sensing-communication`` a lost
message on a link carries everything the sender knew, so a drop removes many facts at
once and the lemma's step 3 fails (``docs/robustness.rst`` says why, and what would be
needed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import binary
from .errors import InvalidInputError
from .markov import as_patterns
from .nearest import _patterns  # the exact patterns of a checked plant and structure
from .plant import NUMERIC_RTOL, Plant
from .report import Violation
from .structure import InformationStructure

__all__ = ["RobustQI", "robust_qi", "robust_closure", "as_events", "realize",
           "receive_events", "DROP_CLASSES"]

DROP_CLASSES = ("events", "delays")
"""The structure classes whose realizations under lost receptions are defined."""

_NEVER = np.iinfo(np.int64).max // 4
"""A removal cost that no budget reaches (a measured or reliable fact)."""


@dataclass(frozen=True)
class RobustQI:
    r"""Whether every realization with at most ``drops`` lost receptions (and ``faults``
    memory faults) is QI, and a smallest one that is not.

    Attributes
    ----------
    drops : int or None
        The budget :math:`D` of lost receive events examined; None: any number
        (``--drops max``).
    faults : int
        The budget :math:`F` of unplanned forgets.
    robust : bool
        Every realization within the budgets is QI.
    margin : int
        The largest :math:`D` for which the structure is robustly QI (with ``faults``
        faults): ``-1`` when no realization is QI within the fault budget even with
        every packet delivered, ``receives`` when losing all of them keeps it QI.
    receives : int
        How many (distinct) receive events can be lost.
    lost : tuple of (k, a, j, b)
        A smallest set of lost receive events that breaks QI, sorted (when ``robust``,
        one larger than the budget; empty when none breaks it, or when the nominal
        structure, or a memory fault alone, already does).
    forgotten : tuple of (k, a, j, b)
        The unplanned forgets of that realization (at most one).
    violation : Violation or None
        A violation of Theorem 1 in that realization; None iff no realization breaks.
    """

    drops: int | None
    faults: int
    robust: bool
    margin: int
    receives: int
    lost: tuple[tuple[int, int, int, int], ...] = ()
    forgotten: tuple[tuple[int, int, int, int], ...] = ()
    violation: Violation | None = None

    def to_dict(self) -> dict:
        """The keys ``check --drops`` adds to the JSON line."""
        out = {"robust": self.robust, "drop_budget": "max" if self.drops is None
               else self.drops, "margin": self.margin, "receive_events": self.receives}
        if self.faults:
            out["fault_budget"] = self.faults
        if not self.robust:
            out["drops"] = [list(e) for e in self.lost]
            if self.faults:
                out["forgotten"] = [list(e) for e in self.forgotten]
            out["drop_violation"] = self.violation.to_dict()
        return out

    def describe(self) -> str:
        """The verdict in words, for the text report."""
        budget = ("any number of lost receptions" if self.drops is None
                  else f"{self.drops} lost reception{'s' if self.drops != 1 else ''}")
        if self.faults:
            budget += f" and {self.faults} memory fault{'s' if self.faults != 1 else ''}"
        head = f"robustly QI to {budget}" if self.robust else f"NOT robustly QI to {budget}"
        M = self.margin
        fault = ", with a memory fault" if self.forgotten else ""
        if M == self.receives:
            margin = (f"QI with every one of the {self.receives} receive events lost"
                      if self.receives else "no receive events to lose")
        elif M < 0 and self.forgotten:
            margin = "margin -1: a memory fault breaks it with every packet delivered"
        elif M < 0:
            margin = "margin -1: not QI even with every packet delivered"
        elif M == 0:
            margin = f"margin 0: a single lost reception can break it{fault}"
        else:
            margin = (f"margin {M}: any {M} lost reception{'s' if M > 1 else ''} keep"
                      f"{'' if M > 1 else 's'} it QI, some {M + 1} break it{fault}")
        lines = [f"  {head} ({margin})"]
        if not self.robust and (self.lost or self.forgotten):
            what = [f"input {a} does not receive output {b} of time {j} at time {k}"
                    for k, a, j, b in self.lost]
            what += [f"input {a} forgets output {b} of time {j} at time {k} (memory fault)"
                     for k, a, j, b in self.forgotten]
            if what:
                lines.append("  when " + "; ".join(what) + ":")
            v = self.violation
            lines.append(f"    {v.inequality} fails at S_{{{v.k},{v.j}}}[{v.a}, {v.b}]")
            lines.append(f"      {v.describe()}")
        return "\n".join(lines)


# -- events ---------------------------------------------------------------------------------

def as_events(structure: InformationStructure) -> InformationStructure:
    r"""The structure as an ``events`` structure with the same :math:`\mathbf S`: itself
    for ``events``; for ``delays``, one reception of :math:`y^b_l` by input :math:`a` at
    time :math:`l + d_{ab}` (a measurement when :math:`d_{ab} = 0`).

    Raises
    ------
    InvalidInputError
        For the other classes (see :data:`DROP_CLASSES`).

    Examples
    --------
    >>> import qigraph as qg
    >>> st = as_events(qg.delays([[0, 1]], horizon=2))
    >>> st.parameters["measure"], st.parameters["receive"]
    (((0, 0, 0), (1, 0, 0)), ((1, 0, 0, 1),))
    >>> st == qg.delays([[0, 1]], horizon=2)
    True
    """
    from .classes import events

    if structure.kind == "events":
        return structure
    if structure.kind != "delays":
        raise InvalidInputError(
            "drops", expected="a structure of type " + " or ".join(DROP_CLASSES)
            + " (lost receptions are defined for these; docs/robustness.rst)",
            found=f"type {structure.kind!r}")
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    d = np.asarray(structure.parameters["delays"], dtype=float)
    measure, receive = [], []
    for a in range(m):
        for b in range(p):
            if np.isinf(d[a, b]):
                continue
            delay = int(d[a, b])
            for t in range(delay, N):
                if delay == 0:
                    measure.append((t, a, b))
                else:
                    receive.append((t, a, t - delay, b))
    return events(horizon=N, inputs=m, outputs=p, measure=sorted(measure),
                  receive=sorted(receive))


def receive_events(structure: InformationStructure) -> tuple[tuple[int, int, int, int], ...]:
    """The distinct receive events :math:`(k, a, j, b)` that can be lost, sorted.

    Examples
    --------
    >>> import qigraph as qg
    >>> receive_events(qg.events(horizon=2, inputs=1, outputs=1,
    ...                          receive=[(1, 0, 0, 0), (1, 0, 0, 0)]))
    ((1, 0, 0, 0),)
    """
    return tuple(sorted(set(as_events(structure).parameters["receive"])))


def realize(structure: InformationStructure, *, lost=(), forgotten=()) -> InformationStructure:
    """The realization with the receive events ``lost`` not happening and the forget
    events ``forgotten`` added (memory faults), as an ``events`` structure.

    Examples
    --------
    >>> import qigraph as qg
    >>> st = qg.events(horizon=3, inputs=1, outputs=1, measure=[(0, 0, 0)],
    ...                receive=[(2, 0, 0, 0)], forget=[(1, 0, 0, 0)])
    >>> realize(st, lost=[(2, 0, 0, 0)]).stacked()[:3, 0].astype(int).tolist()
    [1, 0, 0]
    """
    from .classes import events

    st = as_events(structure)
    par = st.parameters
    gone = {tuple(int(x) for x in e) for e in lost}
    unknown = gone - set(par["receive"])
    if unknown:
        raise InvalidInputError("lost", expected="receive events of the structure",
                                found=str(sorted(unknown)[0]))
    return events(horizon=st.horizon, inputs=st.inputs, outputs=st.outputs,
                  measure=list(par["measure"]),
                  receive=[e for e in par["receive"] if e not in gone],
                  forget=list(par["forget"]) + [tuple(e) for e in forgotten],
                  reliable=list(par.get("reliable", ())))


class _Facts:
    """Per entry (time k, input a, time j, output b): known, the window's loseable
    receptions, and whether something unlosable is in it; arrays (N, m, N+1, p)."""

    def __init__(self, st: InformationStructure, *, extra: np.ndarray | None = None):
        N, m, p = st.horizon, st.inputs, st.outputs
        par = st.parameters
        shape = (N, m, N + 1, p)
        recv, fixed, fgt = (np.zeros(shape, bool) for _ in range(3))
        for k, a, j, b in set(par["receive"]):
            recv[k, a, j, b] = True
        for k, a, b in par["measure"]:
            fixed[k, a, k, b] = True
        for k, a, j, b in par.get("reliable", ()):
            fixed[k, a, j, b] = True
        for k, a, j, b in par["forget"]:
            fgt[k, a, j, b] = True
        if extra is not None:  # entries made reliable by a design: received at their time
            fixed |= extra
        self.recv, self.fixed, self.forget = recv, fixed, fgt
        self.count = np.zeros(shape, np.int64)   # loseable receptions in the window
        self.held = np.zeros(shape, bool)        # an unlosable one in the window
        self.tau = np.full(shape, -1, np.int64)  # the window's start (last planned forget)
        count, held = np.zeros((m, N + 1, p), np.int64), np.zeros((m, N + 1, p), bool)
        tau = np.full((m, N + 1, p), -1, np.int64)
        for k in range(N):
            count[fgt[k]], held[fgt[k]], tau[fgt[k]] = 0, False, k
            count += recv[k] & ~fixed[k]
            held |= fixed[k]
            self.count[k], self.held[k], self.tau[k] = count, held, tau
        self.known = (self.count > 0) | self.held
        self.N, self.m, self.p = N, m, p

    def stacked(self) -> np.ndarray:
        N, m, p = self.N, self.m, self.p
        S = np.zeros((m * (N + 1), p * (N + 1)), bool)
        S[:N * m] = self.known.reshape(N * m, (N + 1) * p)
        return S


def _delta(deltas, *, N: int, m: int, p: int) -> np.ndarray:
    """Bold Delta, (p(N+1), m(N+1)): block (h, l) is Delta_{h,l} (Delta_{h-l-1} for a
    time-invariant plant) for l < h <= N-1."""
    D = np.zeros((p * (N + 1), m * (N + 1)), bool)
    D[:p * N, :m * N] = as_patterns(deltas).stacked(N, outputs=p, inputs=m)
    return D


def _threats(facts: _Facts, deltas) -> tuple[np.ndarray, np.ndarray]:
    """Per entry (N, m, N+1, p): whether some witness (h, g, c, d) of Theorem 1 has both
    left-hand sides in S (``any``), and whether one survives the drops that remove the
    entry (``by_drops``: d != a, or d = a at a time before the window)."""
    N, m, p = facts.N, facts.m, facts.p
    S = facts.stacked()
    T = binary.product(S, _delta(deltas, N=N, m=m, p=p))  # (k,a) x (l,d): a knows, d moves
    T4 = T.reshape(N + 1, m, N + 1, m)
    same = np.eye(m, dtype=bool)[None, :, None, :]
    external = binary.product((T4 & ~same).reshape(T.shape), S)
    every = binary.product(T, S)
    # d = a: the earliest time l with T[(k,a),(l,a)] and S[(l,a),(j,b)].
    S4 = S.reshape(N + 1, m, N + 1, p)
    first = np.full((N + 1, m, N + 1, p), _NEVER, np.int64)
    for l in range(N - 1, -1, -1):  # noqa: E741
        hit = T4[:, :, l, :].diagonal(axis1=1, axis2=2)[:, :, None, None] & S4[l][None]
        first[hit] = l
    tau = np.full_like(first, -1)
    tau[:N] = facts.tau
    by_drops = external.reshape(first.shape) | (first < tau)
    return every.reshape(first.shape)[:N], by_drops[:N]


def _budget(value, *, key: str, allow_max: bool) -> int | None:
    if allow_max and value == "max":
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise InvalidInputError(key, expected="an integer >= 0" + (' or "max"' if allow_max
                                                                   else ""), found=repr(value))
    return int(value)


def _costs(facts: _Facts, deltas, *, faults: int) -> tuple[np.ndarray, np.ndarray]:
    """The fewest lost receptions that break QI at each entry (N, m, N+1, p), with no
    fault and (when ``faults``) with one; ``_NEVER`` where impossible."""
    every, by_drops = _threats(facts, deltas)
    N = facts.N
    later = np.arange(N)[:, None, None, None] > np.arange(N + 1)[None, None, :, None]
    every &= later
    by_drops &= later
    known = facts.known
    nominal = every & ~known
    no_fault = np.where(facts.held, _NEVER, facts.count)
    no_fault = np.where(nominal, 0, np.where(by_drops & known, no_fault, _NEVER))
    if not faults:
        return no_fault, np.full_like(no_fault, _NEVER)
    # recv[k] / fixed[k] index (a, j, b) at time k: the reception at the entry's own time
    one_fault = np.where(facts.fixed, _NEVER, (facts.recv & ~facts.fixed).astype(np.int64))
    one_fault = np.where(every & known, one_fault, _NEVER)
    return no_fault, one_fault


def _smallest(no_fault: np.ndarray, one_fault: np.ndarray):
    """``(drops, faults, index)`` of a smallest breaking realization, or None."""
    best = None
    for used, cost in ((0, no_fault), (1, one_fault)):
        flat = cost.reshape(-1)
        i = int(np.argmin(flat))
        if flat[i] < _NEVER and (best is None or (flat[i], used) < best[:2]):
            best = (int(flat[i]), used, np.unravel_index(i, cost.shape))
    return best


def robust_qi(plant: Plant, structure: InformationStructure, *, drops: int | str = "max",
              faults: int = 0, arithmetic: str = "exact", rtol: float = NUMERIC_RTOL
              ) -> RobustQI:
    r"""Whether every realization with at most ``drops`` lost receptions (and ``faults``
    memory faults) is QI; the margin and a smallest breaking realization.

    Exact, by the reduction lemma of the module docstring: the smallest breaking
    realization acts on one fact, so no realization is enumerated.

    Parameters
    ----------
    plant : Plant
    structure : InformationStructure
        Of a class in :data:`DROP_CLASSES`.
    drops : int or "max"
        The budget :math:`D`; ``"max"``: any number (the verdict is then "QI however many
        are lost").
    faults : int
        The budget :math:`F` of unplanned forgets (a smallest breaking realization never
        needs more than one).
    arithmetic : {"exact", "structural", "numeric"}
    rtol : float

    Returns
    -------
    RobustQI

    Examples
    --------
    Input 0 measures :math:`y_0`, forgets it at time 1 but receives it back at times 1
    and 2, and receives :math:`y_1` at time 2:

    >>> import qigraph as qg
    >>> plant = qg.Plant([[0]], [[1]])
    >>> st = qg.events(horizon=3, inputs=1, outputs=1, measure=[(0, 0, 0), (2, 0, 0)],
    ...                receive=[(1, 0, 0, 0), (2, 0, 0, 0), (2, 0, 1, 0)],
    ...                forget=[(1, 0, 0, 0)])
    >>> r = robust_qi(plant, st, drops=1)
    >>> r.robust, r.margin, r.receives
    (True, 1, 3)

    Losing both receptions of :math:`y_0` (times 1 and 2) breaks it:

    >>> r.lost, r.violation
    (((1, 0, 0, 0), (2, 0, 0, 0)), Violation(k=2, h=1, g=0, j=0, a=0, c=0, d=0, b=0))
    """
    D = _budget(drops, key="drops", allow_max=True)
    F = _budget(faults, key="faults", allow_max=False)
    deltas = _patterns(plant, structure, arithmetic=arithmetic, rtol=rtol)
    st = as_events(structure)
    facts = _Facts(st)
    R = len(set(st.parameters["receive"]))
    best = _smallest(*_costs(facts, deltas, faults=F))
    if best is None:
        return RobustQI(drops=D, faults=F, robust=True, margin=R, receives=R)
    cost, used, (k, a, j, b) = best
    k, a, j, b = int(k), int(a), int(j), int(b)
    if used:
        lost = [(k, a, j, b)] if facts.recv[k, a, j, b] and cost else []
        forgotten = [(k, a, j, b)]
    else:
        start = max(int(facts.tau[k, a, j, b]), j)
        lost = [(t, a, j, b) for t in range(start, k + 1)
                if facts.recv[t, a, j, b] and not facts.fixed[t, a, j, b]]
        forgotten = []
    violation = _violation_of(plant, realize(st, lost=lost, forgotten=forgotten),
                              entry=(k, j, a, b), arithmetic=arithmetic, rtol=rtol)
    return RobustQI(drops=D, faults=F, robust=D is not None and cost > D,
                    margin=min(cost - 1, R), receives=R, lost=tuple(sorted(lost)),
                    forgotten=tuple(forgotten), violation=violation)


def _violation_of(plant, realization, *, entry, arithmetic, rtol) -> Violation:
    """The breaking realization's violation at ``entry`` (checked: the lemma's claim)."""
    from .qi import check

    report = check(plant, realization, method="theorem", arithmetic=arithmetic, rtol=rtol,
                   max_violations=None)
    for v in report.violations:
        if v.entry == entry:
            return v
    raise AssertionError(f"the realization that removes entry {entry} is not broken there")


# -- design ---------------------------------------------------------------------------------

def robust_closure(plant: Plant, structure: InformationStructure, *, drops: int | str,
                   faults: int = 0, arithmetic: str = "exact", rtol: float = NUMERIC_RTOL
                   ) -> InformationStructure:
    r"""The least reliable information to add so that every realization is QI.

    Entries are added as ``reliable`` receptions (never lost, remembered until a
    planned forget).  Among all sets of facts whose reliable knowledge makes every
    realization with at most ``drops`` lost receptions (and ``faults`` faults) QI, the
    facts added here are the least (contained in every other): they are the least
    fixpoint of "add every entry that some realization within the budgets breaks, and
    what memory keeps of it".  Each entry added is forced: a realization breaks it while
    both its left-hand sides are known, and adding information keeps them.  The
    reliable events written are the first time of each run of added facts; with
    ``faults``, every time of it (memory may fail, so a fact is kept by being received
    reliably at each step).  With
    ``drops=0`` and no faults it is the QI closure (:func:`qigraph.closure`) as events.

    Parameters
    ----------
    plant, structure, drops, faults, arithmetic, rtol
        As in :func:`robust_qi`.

    Returns
    -------
    InformationStructure
        An ``events`` structure: the given events and the added ``reliable`` ones.

    Examples
    --------
    >>> import qigraph as qg
    >>> plant = qg.Plant([[0]], [[1]])
    >>> st = qg.events(horizon=3, inputs=1, outputs=1, measure=[(0, 0, 0), (2, 0, 0)],
    ...                receive=[(1, 0, 0, 0), (2, 0, 0, 0), (2, 0, 1, 0)],
    ...                forget=[(1, 0, 0, 0)])
    >>> robust_qi(plant, st, drops=2).robust
    False
    >>> design = robust_closure(plant, st, drops=2)
    >>> design.parameters["reliable"]
    ((2, 0, 0, 0),)
    >>> robust_qi(plant, design, drops="max").robust
    True
    """
    from .classes import events

    D = _budget(drops, key="drops", allow_max=True)
    F = _budget(faults, key="faults", allow_max=False)
    deltas = _patterns(plant, structure, arithmetic=arithmetic, rtol=rtol)
    st = as_events(structure)
    N, m, p = st.horizon, st.inputs, st.outputs
    forget = _Facts(st).forget
    # Memory may fail (F > 0): a fact kept only by memory can be forgotten, so each added
    # fact is received reliably at each time; else at the first time of each run.
    receptions = (lambda added: added) if F else (lambda added: _runs(added, forget=forget))
    added = np.zeros((N, m, N + 1, p), bool)
    limit = _NEVER - 1 if D is None else D
    while True:
        no_fault, one_fault = _costs(_Facts(st, extra=receptions(added)), deltas, faults=F)
        broken = (no_fault <= limit) | (one_fault <= limit)
        if not broken.any():
            break
        if not (broken & ~added).any():
            raise AssertionError("robust_closure: an added reliable fact is still broken")
        added = _kept(added | broken, forget)
    starts = receptions(added)
    par = st.parameters
    reliable = sorted(set(par.get("reliable", ())) | {
        (int(k), int(a), int(j), int(b)) for k, a, j, b in np.argwhere(starts)})
    return events(horizon=N, inputs=m, outputs=p, measure=list(par["measure"]),
                  receive=list(par["receive"]), forget=list(par["forget"]),
                  reliable=reliable)


def _kept(added: np.ndarray, forget: np.ndarray) -> np.ndarray:
    """``added`` with what memory keeps of it: a fact stays until its planned forget."""
    out = added.copy()
    for k in range(1, out.shape[0]):
        out[k] |= out[k - 1] & ~forget[k]
    return out


def _runs(added: np.ndarray, *, forget: np.ndarray) -> np.ndarray:
    """The first entry of each run of ``added`` (its reliable reception)."""
    before = np.zeros_like(added)
    before[1:] = added[:-1] & ~forget[1:]
    return added & ~before
