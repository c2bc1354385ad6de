r"""The ``sampling`` method: Definition 2 tested on random members of Sparse(S).

Draw :math:`\mathbf L, \mathbf L' \in \mathrm{Sparse}(\mathbf S)` with independent
integer entries, uniform in :math:`\{1, \dots, R\}` (:data:`SAMPLE_RANGE`) where
:math:`\mathbf S` is one, compute :math:`\mathbf L\,\mathbf{CB}\,\mathbf L'` exactly
(python-flint integer matrices, :math:`\mathbf{CB}` scaled by the lcm of its
denominators, which does not change the zero pattern) and look for a nonzero entry
where :math:`\mathbf S` is zero.

What a verdict means:

* **counterexample found**: certain.  :math:`\mathbf L` and :math:`\mathbf L'` are in
  Sparse(S) and their product leaves it, so Sparse(S) is not QI (Definition 2); the
  report carries them (:class:`Witness`) and, for each entry found outside
  :math:`\mathbf S`, the Theorem 1 violation read off the sample's support.
* **none found**: probabilistic.  Entry :math:`(r, c)` of the product is the
  polynomial :math:`\sum_{i,l} \mathbf L(r,i)\,\mathbf{CB}(i,l)\,\mathbf L'(l,c)` of
  degree 2 in the drawn entries.  If :math:`(r, c)` is a violated entry (some
  :math:`\mathbf S(r,i) = 1`, :math:`\mathbf{CB}(i,l) \ne 0`, :math:`\mathbf S(l,c) = 1`,
  :math:`\mathbf S(r,c) = 0`) the polynomial is not identically zero: its monomials
  :math:`\mathbf L(r,i)\mathbf L'(l,c)` are distinct for distinct :math:`(i, l)`, with
  coefficients :math:`\mathbf{CB}(i,l)`, one of them nonzero.  By the
  Schwartz-Zippel lemma one sample misses it with probability at most :math:`2/R`, and
  :math:`s` independent samples with probability at most :math:`(2/R)^s`
  (:func:`miss_probability`).  A QI structure never yields a counterexample: the
  product is then in Sparse(S) for every :math:`\mathbf L, \mathbf L'`.

Randomness is explicit: ``rng`` is None (fresh entropy), an int seed, or a numpy
Generator (a seed is drawn from it); the seed actually used is recorded, so
``check(..., method="sampling", rng=report.seed)`` replays the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from . import binary
from .errors import InvalidInputError
from .limits import MAX_PAIRS, check_count
from .methods import Method, register_method
from .methods import Outcome as MethodOutcome
from .plant import Plant
from .rational import format_rational
from .report import Violation
from .structure import InformationStructure

__all__ = ["SAMPLE_RANGE", "DEFAULT_SAMPLES", "Witness", "Outcome", "miss_probability",
           "resolve_seed", "sample"]

SAMPLE_RANGE = 2 ** 32
""":math:`R`: entries of :math:`\\mathbf L, \\mathbf L'` are uniform in ``1..R``."""

DEFAULT_SAMPLES = 1
"""Samples drawn by default: one already misses a non-QI structure with probability at
most :math:`2/R = 2^{-31}`."""


@dataclass(frozen=True)
class Witness:
    r"""Two members of Sparse(S) whose product through :math:`\mathbf{CB}` leaves it.

    Attributes
    ----------
    L, Lprime : tuple of (row, col, int)
        Sparse entry lists over the stacked indices (row :math:`km + a`, column
        :math:`jp + b`), as in a certificate's witness.
    entry : (int, int)
        An entry of :math:`\mathbf L\,\mathbf{CB}\,\mathbf L'` that is nonzero where
        :math:`\mathbf S` is zero.
    value : Fraction
        That entry's exact value.
    """

    L: tuple[tuple[int, int, int], ...]
    Lprime: tuple[tuple[int, int, int], ...]
    entry: tuple[int, int]
    value: Fraction

    def to_dict(self) -> dict:
        """The certificate's ``witness`` object: ``L``, ``Lprime``, ``entry``, ``value``."""
        return {"L": [list(x) for x in self.L], "Lprime": [list(x) for x in self.Lprime],
                "entry": list(self.entry), "value": format_rational(self.value)}


@dataclass(frozen=True)
class Outcome:
    """What :func:`sample` found.

    Attributes
    ----------
    samples : int
        Samples drawn (it stops at the first counterexample).
    seed : int
        The seed that replays the run.
    violations : tuple of Violation
        One per entry the counterexample put outside S, sorted by entry (empty when
        none was found).
    witness : Witness or None
        The counterexample.
    violated_entries : int
        How many entries the counterexample put outside S (every violated entry, unless
        the sample hit a zero of one of their polynomials: probability at most
        :math:`2/R` each).
    """

    samples: int
    seed: int
    violations: tuple[Violation, ...]
    witness: Witness | None
    violated_entries: int = 0


def miss_probability(samples: int) -> Fraction:
    r"""Upper bound :math:`(2/R)^s` on the probability that ``samples`` samples find no
    counterexample although Sparse(S) is not QI (Schwartz-Zippel, degree 2).

    Examples
    --------
    >>> miss_probability(1)
    Fraction(1, 2147483648)
    """
    return Fraction(2, SAMPLE_RANGE) ** samples


def resolve_seed(rng) -> int:
    """The seed to use for ``rng``: None draws one from fresh entropy, an int is used as
    it is, a numpy Generator gives one draw.  Drawn seeds are below :math:`2^{53}`, so
    JSON readers in any language keep them exactly.

    Examples
    --------
    >>> resolve_seed(7), resolve_seed(np.random.default_rng(0)) == resolve_seed(
    ...     np.random.default_rng(0))
    (7, True)
    """
    if rng is None:  # 53 bits: a JSON number that every reader keeps exactly
        return int(np.random.SeedSequence().entropy) % 2 ** 53
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(0, 2 ** 53))
    if isinstance(rng, int | np.integer) and not isinstance(rng, bool) and rng >= 0:
        return int(rng)
    raise InvalidInputError("rng", expected="None, an integer seed >= 0 or a numpy Generator",
                            found=repr(rng))


def sample(plant: Plant, structure: InformationStructure, *, rng=None,
           samples: int = DEFAULT_SAMPLES, limit: int | None = None) -> Outcome:
    r"""Look for :math:`\mathbf L, \mathbf L' \in \mathrm{Sparse}(\mathbf S)` with
    :math:`\mathbf L\,\mathbf{CB}\,\mathbf L' \notin \mathrm{Sparse}(\mathbf S)`.

    Parameters
    ----------
    plant : Plant
    structure : InformationStructure
    rng : None, int or numpy.random.Generator
        The randomness; the seed used is in the outcome.
    samples : int
        At most this many pairs are drawn.
    limit : int or None
        How many violations to list (None: all the counterexample shows).

    Returns
    -------
    Outcome

    Examples
    --------
    >>> import qigraph as qg
    >>> chain = qg.Plant([[0, 0], [1, 0]], [[1, 0], [0, 1]])   # x0 -> x1, C = I
    >>> out = sample(chain, qg.sensing([[1, 0], [0, 1]], horizon=3), rng=1)
    >>> out.samples, out.violations, out.witness.entry
    (1, (Violation(k=2, h=2, g=1, j=0, a=1, c=1, d=0, b=0),), (5, 0))
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise InvalidInputError("samples", expected="an integer >= 1", found=repr(samples))
    import flint

    seed = resolve_seed(rng)
    generator = np.random.default_rng(seed)
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    S = structure.stacked()
    cb = plant.stacked_cb(N)
    scale = math.lcm(*(x.denominator for x in cb.flat))
    CB = flint.fmpz_mat(*cb.shape, [x.numerator * (scale // x.denominator) for x in cb.flat])
    support = np.flatnonzero(S)
    for drawn in range(1, samples + 1):
        (L, Lv), (Lp, Lpv) = (_member(S.shape, support, generator, flint) for _ in range(2))
        values = np.array((L * CB * Lp).entries(), dtype=object).reshape(S.shape)
        outside = np.argwhere((values != 0) & ~S)
        if outside.size:
            # sorted by entry (k, j, a, b), as every method reports them; the witness's
            # entry is the first violation's, as a certificate requires
            order = sorted(map(tuple, outside.tolist()),
                           key=lambda rc: (rc[0] // m, rc[1] // p, rc[0] % m, rc[1] % p))
            r, c = order[0]
            witness = Witness(_entries(support, Lv, S.shape), _entries(support, Lpv, S.shape),
                              (r, c), Fraction(int(values[r, c]), scale))
            listed = order if limit is None else order[:limit]
            delta = cb != 0
            through = binary.product(delta, S)  # (i, c): some l with CB(i,l) != 0, S(l,c) = 1
            violations = tuple(_violation(S, delta, through, r, c, m=m, p=p) for r, c in listed)
            return Outcome(drawn, seed, violations, witness, len(outside))
    return Outcome(samples, seed, (), None)


def _member(shape: tuple[int, int], support: np.ndarray, generator, flint):
    """A random member of Sparse(S): entries uniform in ``1..R`` on ``support`` (flat
    indices of the ones of S), as a flint matrix and the drawn values."""
    values = generator.integers(1, SAMPLE_RANGE, size=len(support), endpoint=True)
    dense = np.zeros(shape[0] * shape[1], dtype=np.int64)
    dense[support] = values
    return flint.fmpz_mat(*shape, dense.tolist()), values


def _entries(support: np.ndarray, values: np.ndarray, shape: tuple[int, int]
             ) -> tuple[tuple[int, int, int], ...]:
    cols = shape[1]
    return tuple((i // cols, i % cols, x) for i, x in zip(support.tolist(), values.tolist(),
                                                           strict=True))


def _violation(S: np.ndarray, delta: np.ndarray, through: np.ndarray, r: int, c: int, *,
               m: int, p: int) -> Violation:
    r"""The Theorem 1 violation behind a nonzero :math:`(r, c)` outside :math:`\mathbf S`:
    a term :math:`\mathbf L(r,i)\,\mathbf{CB}(i,l)\,\mathbf L'(l,c) \ne 0`, read off the
    support (the sampled entries are nonzero exactly where :math:`\mathbf S` is one); the
    first :math:`i`, then the first :math:`l`."""
    i = int(np.flatnonzero(S[r] & through[:, c])[0])
    l = int(np.flatnonzero(delta[i] & S[:, c])[0])  # noqa: E741
    (k, a), (h, cc) = divmod(r, m), divmod(i, p)
    (t, d), (j, b) = divmod(l, m), divmod(c, p)
    return Violation(k=k, h=h, g=h - t - 1, j=j, a=a, c=cc, d=d, b=b)


def _run(plant: Plant, structure: InformationStructure, deltas, *, limit: int | None,
         rng=None, samples: int | None = None) -> MethodOutcome:
    """The ``sampling`` method of :func:`qigraph.check`."""
    samples = DEFAULT_SAMPLES if samples is None else check_count(
        samples, key="samples", minimum=1, maximum=MAX_PAIRS, cap="qigraph.limits.MAX_PAIRS")
    out = sample(plant, structure, rng=rng, limit=limit, samples=samples)
    found = out.witness is not None
    return MethodOutcome(out.samples, out.violated_entries, tuple(out.violations), {
        "seed": out.seed, "samples": out.samples, "witness": out.witness,
        "miss_probability": None if found else miss_probability(out.samples)})


register_method(Method(
    "sampling", _run, ("sampled pair L, L'", "sampled pairs L, L'"),
    "Definition 2 on random exact L, L' in Sparse(S): a counterexample is certain, its "
    "absence probabilistic with a stated bound", exact=False, needs_plant=True,
    options=("rng", "samples"), arithmetics=("exact",)))
