r"""A harness for new classes of information structures: a conjectured reduced test
against Theorem 1.

Someone proposing a class (a *builder*, parameters -> structure) and a simple test for
QI on it (a *conjecture*, (plant, parameters) -> bool) wants the smallest plant and
parameters on which the conjecture and Theorem 1 (``qg.check(method="theorem")``,
which decides Definition 2) disagree.  :func:`find_disagreement` searches with
hypothesis and shrinks what it finds; the strategies of :mod:`qigraph.strategies` draw
sizes small-first, so the shrunk example is small.  Shrinking stops at a *local*
minimum: no smaller size or simpler entry that hypothesis tries still disagrees.  That
is usually the smallest disagreement, but not a proof of it; an exhaustive enumeration
of the small sizes (as in ``proofs/``) is.

Examples
--------
Conjecture: "a sensing structure is QI iff :math:`S\Delta_g S \le S` for
:math:`g \le n - 1`" (the printed Corollary 1).  The harness finds its horizon bug:

>>> import qigraph as qg
>>> from hypothesis import strategies as st
>>> from qigraph import binary, strategies
>>> def printed(plant, params):
...     S = binary.as_binary(params["S"])
...     return all(binary.leq(binary.chain(S, plant.markov_pattern(g), S), S)
...                for g in range(plant.n))
>>> def params(plant):
...     return st.fixed_dictionaries({
...         "S": strategies.binary_matrices(plant.m, plant.p),
...         "horizon": st.integers(1, plant.n + 1)})
>>> found = find_disagreement(lambda p: qg.sensing(p["S"], horizon=p["horizon"]), printed,
...                           plants=strategies.plants(max_states=1, max_signals=2),
...                           params=params, rng=0)
>>> found.conjecture, found.theorem, found.params["horizon"], found.plant.n
(False, True, 1, 1)
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError
from .plant import Plant
from .qi import check
from .report import Violation
from .sampling import resolve_seed
from .structure import InformationStructure

__all__ = ["Disagreement", "find_disagreement", "disagreement"]


@dataclass(frozen=True)
class Disagreement:
    """A plant and parameters on which a conjectured test and Theorem 1 differ.

    Attributes
    ----------
    plant : Plant
    params : object
        The parameters, as drawn.
    structure : InformationStructure
        ``builder(params)``.
    conjecture : bool
        The conjectured test's verdict (True: QI).
    theorem : bool
        Theorem 1's verdict (equal to Definition 2's).
    violations : tuple of Violation
        Theorem 1's violations when it says not QI.
    seed : int or None
        The seed of the search that found it (replays with ``rng=seed``).
    """

    plant: Plant
    params: object
    structure: InformationStructure
    conjecture: bool
    theorem: bool
    violations: tuple[Violation, ...]
    seed: int | None = None

    def describe(self) -> str:
        """The disagreement in words."""
        say = {True: "QI", False: "not QI"}
        text = (f"the conjecture says {say[self.conjecture]}, Theorem 1 says "
                f"{say[self.theorem]}: n={self.plant.n}, m={self.plant.m}, p={self.plant.p}, "
                f"N={self.structure.horizon}, A={_rows(self.plant.A)}, B={_rows(self.plant.B)}, "
                f"C={_rows(self.plant.C)}, params={self.params!r}")
        if self.violations:
            text += f"; e.g. {self.violations[0].describe()}"
        return text


def disagreement(builder: Callable, conjecture: Callable, plant: Plant, params
                 ) -> Disagreement | None:
    """Compare ``conjecture(plant, params)`` with Theorem 1 on ``builder(params)``.

    Returns
    -------
    Disagreement or None
        None when they agree.

    Examples
    --------
    >>> import qigraph as qg
    >>> plant = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])
    >>> always_qi = lambda plant, S: True
    >>> disagreement(lambda S: qg.sensing(S, horizon=3), always_qi, plant, [[1, 0], [0, 1]]
    ...              ).violations
    (Violation(k=2, h=2, g=1, j=0, a=1, c=1, d=0, b=0),)
    """
    structure = builder(params)
    if not isinstance(structure, InformationStructure):
        raise InvalidInputError("builder", expected="a function returning an "
                                "InformationStructure", found=type(structure).__name__)
    guess = conjecture(plant, params)
    if not isinstance(guess, bool | np.bool_):  # numpy's bool: (X <= S).all()
        raise InvalidInputError("conjecture", expected="a function returning a bool",
                                found=type(guess).__name__)
    guess = bool(guess)
    report = check(plant, structure, method="theorem")
    if guess == report.qi:
        return None
    return Disagreement(plant, params, structure, guess, report.qi, report.violations)


def find_disagreement(builder: Callable, conjecture: Callable, *, plants, params,
                      max_examples: int = 1000, rng=None) -> Disagreement | None:
    """A disagreement between ``conjecture`` and Theorem 1, shrunk by hypothesis.

    Parameters
    ----------
    builder : callable
        ``params -> InformationStructure``.
    conjecture : callable
        ``(plant, params) -> bool``, True for "QI".
    plants : SearchStrategy of Plant
        For instance :func:`qigraph.strategies.plants`.
    params : SearchStrategy or callable
        The parameters, or ``plant -> SearchStrategy`` when they depend on the plant's
        sizes (usually: ``S`` is ``m x p``).
    max_examples : int
        Examples to try before concluding there is none.
    rng : None, int or numpy.random.Generator
        The search's randomness; the seed is recorded in the result.

    Returns
    -------
    Disagreement or None
        Shrunk by hypothesis to a local minimum (small sizes first, then entries); None
        if ``max_examples`` examples found none (which is evidence, not proof, that the
        conjecture holds on the strategies' sizes).
    """
    from hypothesis import HealthCheck, find, settings
    from hypothesis import strategies as st
    from hypothesis.errors import NoSuchExample

    if isinstance(max_examples, bool) or not isinstance(max_examples, int) or max_examples < 1:
        raise InvalidInputError("max_examples", expected="an integer >= 1",
                                found=repr(max_examples))
    seed = resolve_seed(rng)
    pairs = plants.flatmap(lambda plant: st.tuples(
        st.just(plant), params(plant) if callable(params) else params))
    config = settings(max_examples=max_examples, database=None, deadline=None,
                      suppress_health_check=list(HealthCheck))
    try:
        plant, drawn = find(pairs, lambda pair: disagreement(builder, conjecture, *pair)
                            is not None, settings=config, random=random.Random(seed))
    except NoSuchExample:
        return None
    found = disagreement(builder, conjecture, plant, drawn)
    return Disagreement(found.plant, found.params, found.structure, found.conjecture,
                        found.theorem, found.violations, seed)


def _rows(M) -> list[list[str]]:
    return [[str(x) for x in row] for row in M]
