r"""Families of architectures that a sweep decides, enumerated by index.

A family is a finite sequence of architectures, numbered :math:`0, \dots, K-1`.  The
compact one, :class:`DelayFamily`, never holds its architectures: architecture
:math:`i` is computed from :math:`i` alone, so any range of indices (a *chunk*) is
regenerated on demand, in any process, in any order.  That is what keeps a sweep's
memory bounded whatever :math:`K` is, and what makes resuming and distributing it
simple: a chunk is named by its index range.

=========================== ================================================================
family                      architectures
=========================== ================================================================
:class:`DelayFamily`        a base delay matrix varied along four kinds of dimension: a
                            choice among delay options per entry (:class:`Options`), every
                            subset of candidate links (:class:`Link`), of candidate sensors
                            and of candidate actuators
:class:`DelayArrays`        delay matrices given as arrays of shape ``(K, m, p)``
:class:`Structures`         any :class:`~qigraph.InformationStructure`\ s, in a sequence
=========================== ================================================================

**How a** :class:`DelayFamily` **builds architecture** :math:`i`.  The index is a
mixed-radix number whose digits are, from the most significant: one digit per
:class:`Options` group (which of its delays), then one bit per :class:`Link`, per
candidate sensor and per candidate actuator (1: present), in the order given; the last
digit varies fastest, as in :func:`itertools.product`.  Starting from the base delays
:math:`d`:

1. each :class:`Options` group sets its entry :math:`d_{ab}` to the delay chosen;
2. each present *measurement link* (``Link(to=a, output=b, delay=t)``, a channel from
   sensor :math:`b` to controller :math:`a`) gives :math:`d_{ab} \leftarrow
   \min(d_{ab}, t)`;
3. each candidate sensor that is absent makes its output unknown to everyone:
   :math:`d_{\cdot b} = \infty` (the same as removing the output: a zero column of
   :math:`\mathbf S` takes part in no product);
4. the present *relay links* (``Link(to=a, source=l, delay=t)``: controller :math:`l`
   forwards everything it knows to controller :math:`a`, :math:`t` steps later) close
   :math:`d` under :math:`d_{ab} \leftarrow \min(d_{ab}, t + d_{lb})`, along chains of
   relays (shortest paths, at most :math:`m - 1` hops): the network delays of
   Rotkowitz, Cogill and Lall, again a delay structure;
5. each candidate actuator that is absent leaves its input unused: :math:`d_{a \cdot} =
   \infty` (its controller still relays).

The cost of an architecture is the sum of the costs of its choices: the chosen option of
each group, and each present link, candidate sensor and candidate actuator.  Costs are
exact rationals (a file's ``0.1`` is :math:`1/10`), summed exactly.

Examples
--------
Two controllers and two outputs; controller 1 may measure output 0 itself, late, or
hear it from controller 0 over a link:

>>> from qigraph.sweep.families import DelayFamily, Link, Options
>>> family = DelayFamily([[0, "inf"], ["inf", 0]],
...                      options=[Options(input=1, output=0, delays=[2, "inf"])],
...                      links=[Link(to=1, source=0, delay=1, cost=3)])
>>> len(family)
4
>>> family.delays(0, 4).tolist()
[[[0.0, inf], [2.0, 0.0]], [[0.0, inf], [1.0, 0.0]], [[0.0, inf], [inf, 0.0]], [[0.0, inf], [1.0, 0.0]]]
>>> family.choice(3)
{'options': ['inf'], 'links': [0], 'sensors': [], 'actuators': []}
>>> [str(c) for c in family.costs([0, 1, 2, 3])]
['0', '3', '0', '3']
"""

from __future__ import annotations

import hashlib
import math
import numbers
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import InvalidInputError, require_keys, require_table
from ..limits import MAX_SWEEP_ARCHITECTURES
from ..rational import as_fraction, format_rational, show
from ..structure import InformationStructure

__all__ = ["DelayArrays", "DelayFamily", "Family", "Link", "Options", "Structures",
           "as_family", "check_delay_array", "check_structure", "delay_dtype"]

INF = math.inf


def delay_dtype(horizon: int) -> np.dtype:
    r"""The smallest integer type that holds :math:`3N` (a chain of three truncated
    delays), in which chunks of a :class:`DelayFamily` are generated.

    Examples
    --------
    >>> delay_dtype(9), delay_dtype(100)
    (dtype('int8'), dtype('int16'))
    """
    return np.dtype(next(t for t in (np.int8, np.int16, np.int32, np.int64)
                         if 3 * horizon <= np.iinfo(t).max))


class Family:
    """What every family offers: ``len(family)``, :attr:`shape`, :attr:`kind`,
    :meth:`piece` and :meth:`describe`.

    Attributes
    ----------
    kind : {"delays", "structures"}
        Whether a piece holds delay matrices (decided together by Corollary D) or
        information structures (decided one at a time).
    shape : tuple of int
        ``(m, p)``: the inputs and outputs of the plant the family is for.
    """

    kind: str = "delays"
    shape: tuple[int, int]

    def __len__(self) -> int:  # pragma: no cover - every family defines it
        raise NotImplementedError

    def piece(self, start: int, stop: int):
        """The architectures ``start .. stop - 1``, in a picklable form that a worker
        turns into delays or structures (:func:`qigraph.sweep.execute.decide_piece`)."""
        raise NotImplementedError  # pragma: no cover

    def describe(self) -> dict:
        """A JSON-ready description that determines the family (for result files and the
        checkpoint's hash of the inputs)."""
        raise NotImplementedError  # pragma: no cover


# -- the compact delay family -----------------------------------------------------------

@dataclass(frozen=True)
class Options:
    """One entry's delay options: ``d[input][output]`` is one of ``delays``.

    Parameters
    ----------
    input, output : int
        The entry :math:`(a, b)`.
    delays : sequence
        Integers :math:`\\ge 0` or ``"inf"`` (``math.inf``), at least one.
    cost : sequence of numbers, optional
        The cost of each option (exact rationals, :math:`\\ge 0`); zero by default.
    """

    input: int
    output: int
    delays: tuple
    cost: tuple | None = None


@dataclass(frozen=True)
class Link:
    """A candidate link, present or absent.

    Exactly one of ``output`` and ``source``: ``Link(to=a, output=b, delay=t)`` is a
    measurement channel (controller :math:`a` knows :math:`y^b_j` at time :math:`j + t`);
    ``Link(to=a, source=l, delay=t)`` a relay (controller :math:`l` forwards what it knows
    to controller :math:`a`, :math:`t` steps later).

    Parameters
    ----------
    to : int
        The receiving controller (input) :math:`a`.
    delay : int or "inf"
        :math:`t \\ge 0`.
    output : int, optional
    source : int, optional
    cost : number, optional
        The cost of the link when present (exact rational :math:`\\ge 0`); 1 by default.
    """

    to: int
    delay: object
    output: int | None = None
    source: int | None = None
    cost: object = 1


class DelayFamily(Family):
    r"""Every architecture of a base delay matrix varied along options, links, sensors and
    actuators (the module docstring says how architecture :math:`i` is built).

    :math:`K = \prod_g |\mathrm{options}_g| \cdot 2^{\#\mathrm{links} +
    \#\mathrm{sensors} + \#\mathrm{actuators}}`, at most
    :data:`qigraph.limits.MAX_SWEEP_ARCHITECTURES`.

    Parameters
    ----------
    base : (m, p) matrix
        The base delays: integers :math:`\ge 0` or ``"inf"``.
    options : sequence of Options, optional
        At most one group per entry.
    links : sequence of Link, optional
    sensors : sequence of int, optional
        Candidate outputs, each measured or not (the others are measured).
    actuators : sequence of int, optional
        Candidate inputs, each used or not (the others are used).
    sensor_cost, actuator_cost : number or sequence, optional
        The cost of each output's sensor, and of each input's actuator, when present
        (a number for all, or one per output or input); 1 by default.

    Raises
    ------
    InvalidInputError
        Naming the offending parameter (``options[1].delays[0]``, ``links[2].to``, ...).

    Examples
    --------
    Every subset of two sensors of a one-input, two-output plant:

    >>> family = DelayFamily([[0, 1]], sensors=[0, 1], sensor_cost=[5, "1/2"])
    >>> len(family), family.delays(0, 4).tolist()
    (4, [[[inf, inf]], [[inf, 1.0]], [[0.0, inf]], [[0.0, 1.0]]])
    >>> [str(c) for c in family.costs(range(4))]
    ['0', '1/2', '5', '11/2']
    """

    kind = "delays"

    def __init__(self, base, *, options: Sequence[Options] = (), links: Sequence[Link] = (),
                 sensors: Sequence[int] = (), actuators: Sequence[int] = (),
                 sensor_cost=1, actuator_cost=1):
        self.base = _delay_matrix(base, key="base")
        m, p = self.shape = self.base.shape
        self.options = tuple(_options(o, key=f"options[{i}]", m=m, p=p)
                             for i, o in enumerate(_sequence(options, key="options")))
        seen: dict[tuple[int, int], int] = {}
        for i, o in enumerate(self.options):
            if (o.input, o.output) in seen:
                raise InvalidInputError(f"options[{i}]", expected="each entry in one group",
                                        found=f"entry ({o.input}, {o.output}) also in "
                                              f"options[{seen[o.input, o.output]}]")
            seen[o.input, o.output] = i
        self.links = tuple(_link(x, key=f"links[{i}]", m=m, p=p)
                           for i, x in enumerate(_sequence(links, key="links")))
        self.sensors = _indices(sensors, key="sensors", size=p, what="output")
        self.actuators = _indices(actuators, key="actuators", size=m, what="input")
        self.sensor_cost = _costs(sensor_cost, key="sensor_cost", size=p)
        self.actuator_cost = _costs(actuator_cost, key="actuator_cost", size=m)
        self.radices = tuple([len(o.delays) for o in self.options]
                             + [2] * (len(self.links) + len(self.sensors) + len(self.actuators)))
        count = math.prod(self.radices)
        if count > MAX_SWEEP_ARCHITECTURES:
            raise InvalidInputError(
                "family", expected=f"at most {MAX_SWEEP_ARCHITECTURES} architectures "
                "(qigraph.limits.MAX_SWEEP_ARCHITECTURES)", found=show(count))
        self._count = count
        strides, s = [], 1
        for r in reversed(self.radices):
            strides.append(s)
            s *= r
        self.strides = tuple(reversed(strides))
        self._scale = math.lcm(*(c.denominator for c in self._all_costs()))

    # -- the sequence ------------------------------------------------------------------

    def __len__(self) -> int:
        return self._count

    def __repr__(self) -> str:
        return (f"DelayFamily(shape={self.shape}, options={len(self.options)}, "
                f"links={len(self.links)}, sensors={len(self.sensors)}, "
                f"actuators={len(self.actuators)}: {self._count} architectures)")

    def __eq__(self, other) -> bool:
        return isinstance(other, DelayFamily) and self.describe() == other.describe()

    __hash__ = None

    def piece(self, start: int, stop: int) -> _Range:
        return _Range(self, int(start), int(stop))

    def digits(self, index) -> np.ndarray:
        """The digits of each index, ``(len(radices), len(index))`` int64: the option
        chosen in each group, then 0/1 for each link, candidate sensor and actuator."""
        idx = np.asarray(index, dtype=np.int64).reshape(-1)
        if idx.size and (idx.min() < 0 or idx.max() >= self._count):
            raise InvalidInputError("index", expected=f"indices in 0..{self._count - 1}",
                                    found=show(int(idx.min() if idx.min() < 0 else idx.max())))
        out = np.empty((len(self.radices), idx.size), dtype=np.int64)
        for i, (r, s) in enumerate(zip(self.radices, self.strides, strict=True)):
            if r == 2 and s & (s - 1) == 0:  # a bit
                np.bitwise_and(np.right_shift(idx, s.bit_length() - 1), 1, out=out[i])
            else:
                np.remainder(idx // s, r, out=out[i])
        return out

    def delays(self, start: int, stop: int) -> np.ndarray:
        """Architectures ``start .. stop - 1`` as float delay matrices (``inf`` for never),
        ``(stop - start, m, p)``: for display and tests; sweeps use :meth:`truncated`."""
        digits = self.digits(np.arange(start, stop, dtype=np.int64))
        return np.ascontiguousarray(self._build(digits, dtype=np.dtype(float), never=INF))

    def truncated(self, start: int, stop: int, *, horizon: int) -> np.ndarray:
        r"""Architectures ``start .. stop - 1`` as :math:`\min(d, N)` in
        :func:`delay_dtype` (a delay of :math:`N` or more is the same structure as
        :math:`\infty`), ``(stop - start, m, p)``: what :func:`qigraph.classes.delays_qi`
        decides.  The array is a view of one laid out entry by entry (``(m, p, n)`` in
        memory), the layout in which the vectorised test reads it.

        Examples
        --------
        >>> family = DelayFamily([[0, 7]], options=[Options(0, 0, (0, 1, "inf"))])
        >>> family.truncated(0, 3, horizon=5).tolist()
        [[[0, 5]], [[1, 5]], [[5, 5]]]
        """
        digits = self.digits(np.arange(start, stop, dtype=np.int64))
        return self._build(digits, dtype=delay_dtype(horizon), never=horizon)

    def _build(self, digits: np.ndarray, *, dtype: np.dtype, never) -> np.ndarray:
        """The architectures of ``digits`` (columns), ``(n, m, p)``, a view of an
        ``(m, p, n)`` array: each entry's delays are one contiguous vector."""
        n = digits.shape[1]
        m, p = self.shape
        dtype = np.dtype(dtype)

        def value(x):
            return never if x >= never else x

        def penalty(bits, t) -> np.ndarray:  # t where the bit is 1, never where it is 0
            out = np.full(n, never, dtype=dtype)
            out[bits.astype(bool)] = value(t)
            return out

        def absent(bits) -> np.ndarray:  # 0 where the bit is 1, never where it is 0
            return np.where(bits.astype(bool), dtype.type(0), dtype.type(never))

        D = np.empty((m, p, n), dtype=dtype)
        D[:] = np.minimum(self.base, never).astype(dtype)[:, :, None]
        rows = iter(digits)
        for o in self.options:
            table = np.array([value(x) for x in o.delays], dtype=dtype)
            np.take(table, next(rows), out=D[o.input, o.output])
        link_bits = [next(rows) for _ in self.links]
        for link, bits in zip(self.links, link_bits, strict=True):
            if link.output is not None:
                entry = D[link.to, link.output]
                np.minimum(entry, penalty(bits, link.delay), out=entry)
        for b in self.sensors:  # absent: the column is never known
            np.maximum(D[:, b], absent(next(rows)), out=D[:, b])
        relays = [(x, penalty(bits, x.delay)) for x, bits in zip(self.links, link_bits,
                                                                   strict=True)
                  if x.source is not None]
        via = np.empty((p, n), dtype=dtype)
        for _ in range(m - 1 if relays else 0):  # Bellman-Ford: chains of at most m - 1 hops
            for link, pen in relays:
                np.add(D[link.source], pen, out=via)
                if dtype.kind != "f":
                    np.minimum(via, never, out=via)
                np.minimum(D[link.to], via, out=D[link.to])
        for a in self.actuators:  # absent: the input is not used
            np.maximum(D[a], absent(next(rows)), out=D[a])
        return D.transpose(2, 0, 1)

    def choice(self, index: int) -> dict:
        """What architecture ``index`` chooses: the delay of each options group, the
        present links (their indices) and the present candidate sensors and actuators."""
        digits = self.digits([index])[:, 0].tolist()
        k = len(self.options)
        links = [i for i, on in enumerate(digits[k:k + len(self.links)]) if on]
        k += len(self.links)
        sensors = [b for b, on in zip(self.sensors, digits[k:k + len(self.sensors)],
                                      strict=True) if on]
        k += len(self.sensors)
        actuators = [a for a, on in zip(self.actuators, digits[k:], strict=True) if on]
        return {"options": [_delay_text(o.delays[j]) for o, j in zip(self.options, digits,
                                                                     strict=False)],
                "links": links, "sensors": sensors, "actuators": actuators}

    # -- costs -------------------------------------------------------------------------

    def _all_costs(self) -> Iterator[Fraction]:
        for o in self.options:
            yield from o.cost
        for x in self.links:
            yield x.cost
        yield from self.sensor_cost
        yield from self.actuator_cost

    def _cost_tables(self) -> list[np.ndarray]:
        """Per digit column, the scaled integer cost of each digit value."""
        s = self._scale
        tables = [np.array([int(c * s) for c in o.cost], dtype=object) for o in self.options]
        tables += [np.array([0, int(x.cost * s)], dtype=object) for x in self.links]
        tables += [np.array([0, int(self.sensor_cost[b] * s)], dtype=object)
                   for b in self.sensors]
        tables += [np.array([0, int(self.actuator_cost[a] * s)], dtype=object)
                   for a in self.actuators]
        return tables

    def costs_scaled(self, index) -> tuple[np.ndarray, int]:
        """The exact costs of the architectures ``index`` as integers over a common
        denominator: ``(numerators, denominator)``, int64 when the largest total fits
        (else Python ints in an object array)."""
        tables = self._cost_tables()
        top = sum(max(t.tolist(), default=0) for t in tables)
        dtype = np.int64 if top < 2 ** 62 else object
        digits = self.digits(index)
        out = np.zeros(digits.shape[1], dtype=dtype)
        for row, table in zip(digits, tables, strict=True):
            if any(table.tolist()):
                out += table.astype(dtype)[row]
        return out, self._scale

    def costs(self, index) -> list[Fraction]:
        """The exact cost of each architecture of ``index``."""
        scaled, denominator = self.costs_scaled(index)
        return [Fraction(int(c), denominator) for c in scaled.tolist()]

    # -- as a file's [sweep] table -------------------------------------------------------

    def to_tree(self) -> dict:
        """The ``[sweep]`` table of a problem file that gives this family (with the base
        delays as the ``[structure]``'s), JSON-ready; :meth:`from_tree` reads it back."""
        return {
            "options": [{"input": o.input, "output": o.output,
                         "delays": [_delay_text(x) for x in o.delays],
                         "cost": [format_rational(c) for c in o.cost]} for o in self.options],
            "links": [{"to": x.to, **({"output": x.output} if x.output is not None
                                      else {"source": x.source}),
                       "delay": _delay_text(x.delay), "cost": format_rational(x.cost)}
                      for x in self.links],
            "sensors": list(self.sensors), "actuators": list(self.actuators),
            "cost": {"sensor": [format_rational(c) for c in self.sensor_cost],
                     "actuator": [format_rational(c) for c in self.actuator_cost]},
        }

    def describe(self) -> dict:
        return {"type": "delay-family", "shape": list(self.shape),
                "architectures": self._count,
                "base": [[_delay_text(x) for x in row] for row in self.base.tolist()],
                "sweep": self.to_tree()}

    @classmethod
    def from_tree(cls, tree, *, base) -> DelayFamily:
        """The family of a problem file's ``[sweep]`` table over the ``base`` delays.

        Keys (all optional): ``options`` (tables ``{input, output, delays, cost}``),
        ``links`` (tables ``{to, output | source, delay, cost}``), ``sensors``,
        ``actuators`` (arrays of indices) and ``cost`` (a table ``{link, sensor,
        actuator}``: the default cost of a link, and the costs of sensors and actuators,
        a number or one per output or input).  ``docs/sweeps.rst`` has the format.

        Raises
        ------
        InvalidInputError
            Keyed ``sweep.…``: an unknown key, a cost that is not a number, an index out
            of range.

        Examples
        --------
        >>> DelayFamily.from_tree({"sensors": [1], "colour": 3}, base=[[0, 0]])
        Traceback (most recent call last):
            ...
        qigraph.errors.InvalidInputError: sweep.colour: expected one of the keys options, links, sensors, actuators, cost, found unknown key 'colour'
        """
        try:
            return cls._from_tree(tree, base=base)
        except InvalidInputError as exc:
            raise exc.within(prefix="sweep") from None

    @classmethod
    def _from_tree(cls, tree, *, base) -> DelayFamily:
        tree = require_table(tree, "")
        require_keys(tree, "", required=(),
                     optional=("options", "links", "sensors", "actuators", "cost"))
        cost = require_table(tree.get("cost", {}), "cost")
        require_keys(cost, "cost", required=(), optional=("link", "sensor", "actuator"))
        default_link = _cost(cost.get("link", 1), key="cost.link")
        options = []
        for i, item in enumerate(_array(tree.get("options", []), key="options")):
            key = f"options[{i}]"
            item = require_table(item, key)
            require_keys(item, key, required=("input", "output", "delays"), optional=("cost",))
            options.append(Options(item["input"], item["output"], item["delays"],
                                   item.get("cost")))
        links = []
        for i, item in enumerate(_array(tree.get("links", []), key="links")):
            key = f"links[{i}]"
            item = require_table(item, key)
            require_keys(item, key, required=("to", "delay"),
                         optional=("output", "source", "cost"))
            links.append(Link(item["to"], item["delay"], item.get("output"),
                              item.get("source"), item.get("cost", default_link)))
        m, p = _delay_matrix(base, key="base").shape
        return cls(base, options=options, links=links,
                   sensors=_array(tree.get("sensors", []), key="sensors"),
                   actuators=_array(tree.get("actuators", []), key="actuators"),
                   sensor_cost=_costs(cost.get("sensor", 1), key="cost.sensor", size=p),
                   actuator_cost=_costs(cost.get("actuator", 1), key="cost.actuator", size=m))


@dataclass(frozen=True)
class _Range:
    """Architectures ``start .. stop - 1`` of a :class:`DelayFamily`: a piece is its
    index range, and the worker regenerates it."""

    family: DelayFamily
    start: int
    stop: int

    def __len__(self) -> int:
        return self.stop - self.start


# -- explicit families ------------------------------------------------------------------

class DelayArrays(Family):
    """Delay matrices given as arrays ``(K_i, m, p)`` (float, ``numpy.inf`` for never),
    one family in their order.

    Every value is checked once, here: an array of another ``(m, p)``, a NaN, a negative
    or a fractional delay is refused, naming its index in the family.

    Examples
    --------
    >>> fam = DelayArrays([np.zeros((2, 1, 2)), np.full((1, 1, 2), np.inf)])
    >>> len(fam), fam.shape
    (3, (1, 2))
    >>> DelayArrays([np.zeros((2, 1, 2)), np.zeros((1, 2, 2))])
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: family[1]: expected an array of shape (K, 1, 2) like family[0], found shape (1, 2, 2)
    >>> DelayArrays(np.array([[[0, 1]], [[0, np.nan]]]))
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: family[1][0][1]: expected an integer >= 0 or inf, found nan
    """

    kind = "delays"

    def __init__(self, arrays):
        single = isinstance(arrays, np.ndarray)
        self.arrays: list[np.ndarray] = []
        self._offsets = [0]
        for i, arr in enumerate([arrays] if single else _sequence(arrays, key="family")):
            arr = check_delay_array(arr, key="family" if single else f"family[{i}]",
                                    shape=self.arrays[0].shape[1:] if self.arrays else None)
            self.arrays.append(arr)
            self._offsets.append(self._offsets[-1] + arr.shape[0])
        if not self.arrays or self._offsets[-1] == 0:
            raise InvalidInputError("family", expected="at least one architecture",
                                    found="an empty family")
        self.shape = tuple(int(x) for x in self.arrays[0].shape[1:])
        self._digest: str | None = None

    def __len__(self) -> int:
        return self._offsets[-1]

    def piece(self, start: int, stop: int) -> np.ndarray:
        parts = []
        for arr, offset in zip(self.arrays, self._offsets, strict=False):
            lo, hi = max(start - offset, 0), min(stop - offset, arr.shape[0])
            if lo < hi:
                parts.append(arr[lo:hi])
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def describe(self) -> dict:
        if self._digest is None:
            h = hashlib.sha256()
            for arr in self.arrays:
                h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
            self._digest = h.hexdigest()
        return {"type": "delay-arrays", "shape": list(self.shape),
                "architectures": len(self), "sha256": self._digest}


def check_delay_array(arr, *, key: str, shape: tuple | None) -> np.ndarray:
    """``arr`` as a numeric array ``(K, m, p)`` of delays (integers >= 0 or inf), of the
    given ``(m, p)`` if any; errors name ``key`` and the entry, ``key[i][a][b]``."""
    if not isinstance(arr, np.ndarray):
        raise InvalidInputError(key, expected="a numpy array of shape (K, m, p)",
                                found=type(arr).__name__)
    if arr.dtype.kind not in "iuf" or arr.ndim != 3 or 0 in arr.shape[1:]:
        hint = " (stack single matrices with numpy.stack)" if arr.ndim == 2 else ""
        raise InvalidInputError(key, expected="a numeric array of shape (K, m, p)",
                                found=f"shape {arr.shape}, dtype {arr.dtype}{hint}")
    if shape is not None and arr.shape[1:] != tuple(shape):
        first = key.rsplit("[", 1)[0] + "[0]"
        raise InvalidInputError(key, expected=f"an array of shape (K, {shape[0]}, {shape[1]}) "
                                f"like {first}", found=f"shape {arr.shape}")
    if arr.dtype.kind == "f":
        with np.errstate(invalid="ignore"):
            bad = ~(arr >= 0) | (np.isfinite(arr) & (arr != np.floor(arr)))
    else:
        bad = arr < 0
    if bad.any():
        i, a, b = (int(x) for x in np.argwhere(bad)[0])
        raise InvalidInputError(f"{key}[{i}][{a}][{b}]", expected="an integer >= 0 or inf",
                                found=repr(arr[i, a, b].item()))
    return arr


class Structures(Family):
    """Information structures in a sequence, decided one at a time by
    :func:`qigraph.qi.decide`; all of one horizon and one ``(m, p)``.

    Examples
    --------
    >>> import qigraph as qg
    >>> fam = Structures([qg.sensing([[1]], horizon=2), qg.delays([[1]], horizon=2)])
    >>> len(fam), fam.shape, fam.horizon
    (2, (1, 1), 2)
    """

    kind = "structures"

    def __init__(self, structures: Iterable[InformationStructure]):
        self.structures = list(structures)
        if not self.structures:
            raise InvalidInputError("family", expected="at least one architecture",
                                    found="an empty family")
        first = self.structures[0]
        for i, s in enumerate(self.structures):
            check_structure(s, key=f"family[{i}]", like=first)
        self.shape = (first.inputs, first.outputs)
        self.horizon = first.horizon

    def __len__(self) -> int:
        return len(self.structures)

    def piece(self, start: int, stop: int) -> list[InformationStructure]:
        return self.structures[start:stop]

    def describe(self) -> dict:
        h = hashlib.sha256()
        for s in self.structures:
            h.update(f"{s.kind}:{s.horizon}:{s.inputs}:{s.outputs};".encode())
            h.update(np.packbits(s.stacked()).tobytes())
        return {"type": "structures", "shape": list(self.shape), "horizon": self.horizon,
                "architectures": len(self), "sha256": h.hexdigest()}


def check_structure(s, *, key: str, like: InformationStructure | None) -> None:
    """``s`` is an :class:`InformationStructure` of the horizon and sizes of ``like``."""
    if not isinstance(s, InformationStructure):
        raise InvalidInputError(key, expected="an InformationStructure like family[0]",
                                found=type(s).__name__)
    if like is not None and (s.horizon, s.inputs, s.outputs) != (
            like.horizon, like.inputs, like.outputs):
        raise InvalidInputError(
            key, expected=f"horizon {like.horizon} and (m, p) = ({like.inputs}, "
            f"{like.outputs}) like family[0]",
            found=f"horizon {s.horizon} and (m, p) = ({s.inputs}, {s.outputs})")


def as_family(family) -> Family | Iterator:
    """``family`` as a :class:`Family` when it is one, an array ``(K, m, p)``, or a list
    or tuple of arrays or of structures; any other iterable is returned as an iterator,
    consumed once, piece by piece (a stream: it cannot be resumed).

    Raises
    ------
    InvalidInputError
        For a single structure, a string or mapping, or an empty list.
    """
    if isinstance(family, Family):
        return family
    if isinstance(family, np.ndarray):
        return DelayArrays(family)
    if isinstance(family, InformationStructure):
        raise InvalidInputError("family", expected="an iterable of structures",
                                found="one InformationStructure (put it in a list)")
    if isinstance(family, str | bytes | dict) or not isinstance(family, Iterable):
        raise InvalidInputError("family", expected="structures, delay arrays (K, m, p) or "
                                "a qigraph.sweep family", found=type(family).__name__)
    if isinstance(family, list | tuple):
        if not family:
            raise InvalidInputError("family", expected="at least one architecture",
                                    found="an empty family")
        if isinstance(family[0], InformationStructure):
            return Structures(family)
        return DelayArrays(family)
    return iter(family)


# -- validation helpers -----------------------------------------------------------------

def _sequence(value, *, key: str) -> list:
    if isinstance(value, str | bytes | dict) or not isinstance(value, Iterable):
        raise InvalidInputError(key, expected="a sequence", found=type(value).__name__)
    return list(value)


def _array(value, *, key: str) -> list:
    if not isinstance(value, list):
        raise InvalidInputError(key, expected="an array", found=type(value).__name__)
    return value


def _index(value, *, key: str, size: int, what: str) -> int:
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral) \
            or not 0 <= value < size:
        raise InvalidInputError(key, expected=f"an {what} index in 0..{size - 1}",
                                found=show(value))
    return int(value)


def _indices(values, *, key: str, size: int, what: str) -> tuple[int, ...]:
    out = tuple(_index(v, key=f"{key}[{i}]", size=size, what=what)
                for i, v in enumerate(_sequence(values, key=key)))
    if len(set(out)) != len(out):
        again = next(v for i, v in enumerate(out) if v in out[:i])
        raise InvalidInputError(key, expected=f"each {what} once", found=f"{again} again")
    return out


def _delay(x, *, key: str):
    """A delay: an int >= 0, or ``math.inf`` (from ``"inf"``, ``math.inf``)."""
    if isinstance(x, str) and x.strip().lower() in ("inf", "infinity"):
        return INF
    if isinstance(x, numbers.Real) and not isinstance(x, bool | np.bool_):
        if isinstance(x, float | np.floating) and math.isinf(x) and x > 0:
            return INF
        if (not isinstance(x, float | np.floating) or math.isfinite(x)) and x >= 0 \
                and x == int(x):
            return int(x) if x < 2 ** 53 else INF
    raise InvalidInputError(key, expected='an integer >= 0 or "inf"', found=show(x))


def _delay_text(x):
    return "inf" if x == INF else int(x)


def _delay_matrix(d, *, key: str) -> np.ndarray:
    rows = d.tolist() if isinstance(d, np.ndarray) else d
    if not isinstance(rows, list | tuple) or not rows or \
            not all(isinstance(r, list | tuple) for r in rows):
        raise InvalidInputError(key, expected="a matrix of delays (a list of rows)",
                                found=type(d).__name__)
    widths = sorted({len(r) for r in rows})
    if len(widths) != 1 or widths[0] == 0:
        raise InvalidInputError(key, expected="a non-empty rectangular matrix",
                                found=f"row lengths {widths}")
    out = np.array([[_delay(x, key=f"{key}[{i}][{j}]") for j, x in enumerate(row)]
                    for i, row in enumerate(rows)], dtype=float)
    out.flags.writeable = False
    return out


def _cost(value, *, key: str) -> Fraction:
    if isinstance(value, list | tuple | dict):
        raise InvalidInputError(key, expected="a number >= 0", found=type(value).__name__)
    c = as_fraction(value, key=key)
    if c < 0:
        raise InvalidInputError(key, expected="a number >= 0", found=show(value))
    return c


def _costs(value, *, key: str, size: int) -> tuple[Fraction, ...]:
    if isinstance(value, list | tuple | np.ndarray):
        values = list(value)
        if len(values) != size:
            raise InvalidInputError(key, expected=f"one number, or {size} (one each)",
                                    found=f"{len(values)} numbers")
        return tuple(_cost(v, key=f"{key}[{i}]") for i, v in enumerate(values))
    return (_cost(value, key=key),) * size


def _options(o, *, key: str, m: int, p: int) -> Options:
    if not isinstance(o, Options):
        raise InvalidInputError(key, expected="a qigraph.sweep.families.Options",
                                found=type(o).__name__)
    delays = tuple(_delay(x, key=f"{key}.delays[{i}]")
                   for i, x in enumerate(_sequence(o.delays, key=f"{key}.delays")))
    if not delays:
        raise InvalidInputError(f"{key}.delays", expected="at least one delay",
                                found="none")
    cost = (0,) * len(delays) if o.cost is None else o.cost
    if isinstance(cost, str) or not isinstance(cost, Iterable):
        raise InvalidInputError(f"{key}.cost", expected=f"{len(delays)} numbers (one per "
                                "delay)", found=show(cost))
    cost = _costs(list(cost), key=f"{key}.cost", size=len(delays))
    return Options(_index(o.input, key=f"{key}.input", size=m, what="input"),
                   _index(o.output, key=f"{key}.output", size=p, what="output"), delays, cost)


def _link(x, *, key: str, m: int, p: int) -> Link:
    if not isinstance(x, Link):
        raise InvalidInputError(key, expected="a qigraph.sweep.families.Link",
                                found=type(x).__name__)
    if (x.output is None) == (x.source is None):
        raise InvalidInputError(key, expected="exactly one of output (a measurement link) "
                                "and source (a relay)",
                                found="both" if x.output is not None else "neither")
    to = _index(x.to, key=f"{key}.to", size=m, what="input")
    output = None if x.output is None else _index(x.output, key=f"{key}.output", size=p,
                                                  what="output")
    source = None if x.source is None else _index(x.source, key=f"{key}.source", size=m,
                                                  what="input")
    if source == to:
        raise InvalidInputError(f"{key}.source", expected="another controller than to",
                                found=show(source))
    return Link(to, _delay(x.delay, key=f"{key}.delay"), output, source,
                _cost(x.cost, key=f"{key}.cost"))
