r"""The plant :math:`x_{k+1} = A x_k + B u_k + D w_k,\ y_k = C x_k + H w_k` and its
Markov patterns :math:`\Delta_g = \mathrm{Struct}(C A^g B)`.

Three arithmetics decide which entries of :math:`C A^g B` are zero
(DESIGN.md, Arithmetic):

``"exact"`` (the default)
    :math:`C A^g B` in exact arithmetic: integer matrices after clearing denominators
    (which does not change the zero pattern), for all but small plants modulo enough
    word-size primes that their product exceeds twice a bound on the entries, so that an
    entry is zero exactly when all its residues are (small plants: python-flint integer
    matrices).  An entry that vanishes by cancellation is zero.  Identity factors
    (:math:`B = I`, :math:`C = I`) are not multiplied by.
``"structural"``
    :math:`\mathrm{Struct}(C)\,\mathrm{Struct}(A)^g\,\mathrm{Struct}(B)` in boolean
    arithmetic: walks of length :math:`g` in the graph of the plant.  It contains the
    exact pattern, so QI under it holds for every plant with the same graph.
``"numeric"``
    floating point; an entry is zero when its magnitude is at most ``rtol`` times the
    same entry of :math:`|C|\,|A|^g\,|B|`, the sum of the absolute values of the terms
    it was added from (:data:`NUMERIC_RTOL` unless stated).
"""

from __future__ import annotations

import math
import threading
import warnings
from fractions import Fraction

import numpy as np

from . import binary
from .errors import InvalidInputError
from .limits import check_count, check_horizon
from .markov import MarkovPatterns, TimeVaryingPatterns
from .rational import FloatWarning, RationalMatrix, show
from .structure import InformationStructure

__all__ = ["Plant", "ARITHMETICS", "NUMERIC_RTOL", "as_plant", "check_rtol",
           "require_compatible", "require_signals"]

ARITHMETICS = ("exact", "structural", "numeric")
"""The arithmetics in which Markov patterns can be computed."""

NUMERIC_RTOL = 1e-9
"""Default relative tolerance of the ``numeric`` arithmetic."""

_MODULAR_WORK = 1 << 18
"""Exact patterns are computed from residues (multi-modular) when n * n * max(m, p) times
the number of patterns is at least this, else with python-flint's ``fmpz_mat``, faster for
small plants (``benchmarks/markov.py``)."""


class Plant:
    r"""A discrete-time linear plant with exact rational matrices.

    Entries may be ints, Fractions, sympy Rationals, rational strings, or floats (taken
    at their exact binary value).  The matrices are stored as read-only numpy object
    arrays of :class:`~fractions.Fraction`.

    The names are the paper's (its equation (1)), which differ from python-control's:
    here :math:`D` is how the *disturbance* :math:`w_k` enters the state and :math:`H`
    how it enters the output; the plant has no feedthrough from :math:`u_k` to
    :math:`y_k` (python-control's ``D``), since :math:`\mathbf{CB}` is strictly block
    lower triangular in the paper's model.  Use :meth:`from_statespace` for a
    python-control system.

    Parameters
    ----------
    A : array_like, (n, n)
    B : array_like, (n, m)
        How the controlled inputs :math:`u_k` enter the state.
    C : array_like, (p, n), optional
        Default :math:`I_n`.
    D : array_like, (n, n_w), optional
        How the disturbance :math:`w_k` enters the state (not a feedthrough).  Default
        :math:`I_n`.
    H : array_like, (p, n_w), optional
        How the disturbance enters the output.  Default zero.
    floats : {"exact", "decimal"}
        How Python and numpy floats are read: at their exact binary value (the default;
        a :class:`~qigraph.rational.FloatWarning` names the first float whose binary
        value is not the decimal it prints as, since ``0.2`` then is not ``1/5`` and a
        cancellation may be lost), or as the decimals they print as.

    Attributes
    ----------
    A, B, C, D, H : numpy.ndarray of Fraction
    n, m, p, nw : int
        Numbers of states, inputs, outputs and disturbances.

    Examples
    --------
    The plant of the paper's Example 1:

    >>> plant = Plant([[0, 0, 1], [-2, 0, 0], [0, 3, 0]], [[1, 0], [1, 0], [0, 1]])
    >>> plant.n, plant.m, plant.p
    (3, 2, 3)
    >>> plant.markov_pattern(1).astype(int)
    array([[0, 1],
           [1, 0],
           [1, 0]])

    A Markov parameter that vanishes only by cancellation is zero in exact arithmetic
    but not in structural arithmetic:

    >>> cancel = Plant([[1, 0], [0, 1]], [[1], [-1]], [[1, 1]])
    >>> cancel.markov_pattern(0), cancel.markov_pattern(0, arithmetic="structural")
    (array([[False]]), array([[ True]]))
    """

    def __init__(self, A, B, C=None, *, D=None, H=None, floats: str = "exact"):
        notes: list[str] = []
        given = {"A": A, "B": B, "C": C, "D": D, "H": H}
        lists = {key: value for key, value in given.items() if _is_list_of_matrices(value)}
        horizon = None
        for key, value in lists.items():  # one length N for every list
            if horizon is None:
                horizon, first = len(value), key
            elif len(value) != horizon:
                raise InvalidInputError(
                    key, expected=f"a list of {horizon} matrices, one per time k = 0.."
                    f"{horizon - 1}, as {first}", found=f"{len(value)} matrices")

        def read(key, shape):
            if key not in lists:
                return RationalMatrix.of(given[key], key=key, shape=shape, floats=floats,
                                         notes=notes)
            out = []
            for k, value in enumerate(lists[key]):  # the shape of time 0 holds for every k
                out.append(RationalMatrix.of(value, key=f"{key}[{k}]", shape=shape,
                                             floats=floats, notes=notes))
                shape = out[0].shape
            return tuple(out)

        A = read("A", None)
        n = _first(A).shape[0]
        if _first(A).shape != (n, n):
            raise InvalidInputError("A[0]" if "A" in lists else "A", expected="a square matrix",
                                    found=f"shape {_first(A).shape}")
        if n == 0:
            raise InvalidInputError("A", expected="at least one state", found="an empty matrix")
        B = read("B", (n, None))
        if _first(B).shape[1] == 0:
            raise InvalidInputError("B", expected="at least one input", found="0 columns")
        C = RationalMatrix.identity(n) if C is None else read("C", (None, n))
        if _first(C).shape[0] == 0:
            raise InvalidInputError("C", expected="at least one output", found="0 rows")
        D = RationalMatrix.identity(n) if D is None else read("D", (n, None))
        nw, p = _first(D).shape[1], _first(C).shape[0]
        H = RationalMatrix.zeros(p, nw) if H is None else read("H", (p, nw))
        if notes:
            more = f" (and {len(notes) - 1} more entries like it)" if len(notes) > 1 else ""
            warnings.warn(FloatWarning(
                f"{notes[0]}{more}; pass such numbers as strings or Fractions, or "
                "Plant(..., floats='decimal') to read floats as the decimals they print as"),
                stacklevel=2)
        self._matrices = {"A": A, "B": B, "C": C, "D": D, "H": H}
        self._patterns: dict[tuple[str, float], list[np.ndarray]] = {}
        self._values: list[np.ndarray] | None = None  # exact C A^g B or CB blocks, made once
        self._cb: dict[int, np.ndarray] = {}
        self.horizon = horizon

    time_varying = property(lambda self: self.horizon is not None,
                            doc="Whether some matrix is a list, one per time.")

    A = property(lambda self: self._fractions("A"),
                 doc=":math:`A`, ``(n, n)``, a read-only object array of Fraction (for a "
                 "list-valued :math:`A`, a tuple of them, one per time).")
    B = property(lambda self: self._fractions("B"), doc=":math:`B`, ``(n, m)``.")
    C = property(lambda self: self._fractions("C"), doc=":math:`C`, ``(p, n)``.")
    D = property(lambda self: self._fractions("D"),
                 doc=":math:`D`, ``(n, n_w)``: how the disturbance enters the state.")
    H = property(lambda self: self._fractions("H"),
                 doc=":math:`H`, ``(p, n_w)``: how the disturbance enters the output.")

    def _fractions(self, name: str):
        M = self._matrices[name]
        return M.fractions() if isinstance(M, RationalMatrix) else tuple(
            X.fractions() for X in M)

    @classmethod
    def from_statespace(cls, sys, *, disturbances=None, floats: str = "decimal") -> Plant:
        """A plant from a discrete-time python-control ``StateSpace`` system.

        The system's inputs are the controlled inputs :math:`u`, except those listed in
        ``disturbances``, which become the disturbance :math:`w`: their columns of the
        system's ``B`` are this plant's :math:`D`, and their columns of its feedthrough
        are :math:`H`.  Without ``disturbances``, :math:`D = I` and :math:`H = 0` (the
        defaults of :class:`Plant`).

        Parameters
        ----------
        sys : control.StateSpace
            Discrete time (``dt`` True or positive), with no feedthrough from the
            controlled inputs to the outputs.
        disturbances : sequence of int or str, optional
            Indices or labels of the system's inputs that are disturbances.
        floats : {"decimal", "exact"}
            How the system's float matrices are read (see :class:`Plant`); python-control
            holds floats, and ``"decimal"`` reads ``0.2`` as ``1/5``.

        Raises
        ------
        InvalidInputError
            A continuous-time system (discretize it with ``control.sample_system``), a
            nonzero feedthrough from a controlled input, or an unknown disturbance.

        Examples
        --------
        >>> import control
        >>> sys = control.ss([[0.5, 0], [1, 0.5]], [[1, 0.1], [0, 0]], [[0, 1]], 0, dt=1)
        >>> plant = Plant.from_statespace(sys, disturbances=[1])
        >>> plant.m, plant.nw, plant.A[0, 0], plant.D[0, 0]
        (1, 1, Fraction(1, 2), Fraction(1, 10))
        >>> Plant.from_statespace(control.ss([[0]], [[1]], [[1]], 0))
        Traceback (most recent call last):
            ...
        qigraph.errors.InvalidInputError: sys: expected a discrete-time system (dt True or > 0), found continuous time (dt = 0); discretize it first, e.g. control.sample_system(sys, Ts)
        """
        for name in ("A", "B", "C", "D", "dt"):
            if not hasattr(sys, name):
                raise InvalidInputError("sys", expected="a python-control StateSpace system",
                                        found=f"{type(sys).__name__} without {name!r}")
        dt = sys.dt
        if dt is None or (dt is not True and not dt > 0):
            found = ("continuous time (dt = 0)" if dt == 0 else
                     f"dt = {dt!r} (neither continuous nor discrete)")
            raise InvalidInputError(
                "sys", expected="a discrete-time system (dt True or > 0)",
                found=f"{found}; discretize it first, e.g. control.sample_system(sys, Ts)")
        B, feedthrough = np.asarray(sys.B), np.asarray(sys.D)
        inputs = B.shape[1]
        labels = list(getattr(sys, "input_labels", None) or [])
        chosen = []
        for w in disturbances or ():
            if isinstance(w, str) and w in labels:
                w = labels.index(w)
            if isinstance(w, bool) or not isinstance(w, int | np.integer) or not 0 <= w < inputs:
                raise InvalidInputError("disturbances", expected=f"input indices 0..{inputs - 1}"
                                        + (f" or labels {labels}" if labels else ""),
                                        found=show(w))
            chosen.append(int(w))
        controls = [i for i in range(inputs) if i not in chosen]
        if not controls:
            raise InvalidInputError("disturbances", expected="at least one controlled input",
                                    found="every input listed")
        direct = np.argwhere(feedthrough[:, controls] != 0)
        if direct.size:
            y, u = (int(i) for i in direct[0])
            raise InvalidInputError(
                "sys", expected="no feedthrough from the controlled inputs (the system's D "
                "zero there): in the paper's model y_k = C x_k + H w_k, so u_k cannot act on "
                "y_k and the controller has no algebraic loop",
                found=f"D[{y}][{controls[u]}] = {feedthrough[y, controls[u]]!r}")
        extra = {} if not chosen else {"D": B[:, chosen], "H": feedthrough[:, chosen]}
        return cls(np.asarray(sys.A), B[:, controls], np.asarray(sys.C), floats=floats, **extra)

    def rational(self, name: str, k: int | None = None):
        """The exact matrix ``name`` (one of ``"A"``, ``"B"``, ``"C"``, ``"D"``, ``"H"``)
        as a :class:`~qigraph.rational.RationalMatrix` (integer numerators over a common
        denominator): at time ``k`` when given, else as stored (a tuple of them, one per
        time, when the matrix is a list).

        Examples
        --------
        >>> Plant([["1/2"]], [[1]]).rational("A").numerators.tolist()
        [[1]]
        >>> Plant([[[1]], [[2]]], [[1]]).rational("A", 1).numerators.tolist()
        [[2]]
        """
        if name not in self._matrices:
            raise InvalidInputError("name", expected="one of A, B, C, D, H", found=show(name))
        M = self._matrices[name]
        if k is None or isinstance(M, RationalMatrix):
            return M
        return M[k]

    def listed(self, name: str) -> bool:
        """Whether the matrix ``name`` is a list, one per time."""
        return not isinstance(self._matrices[name], RationalMatrix)

    n = property(lambda self: _first(self._matrices["A"]).shape[0], doc="Number of states.")
    m = property(lambda self: _first(self._matrices["B"]).shape[1], doc="Number of inputs.")
    p = property(lambda self: _first(self._matrices["C"]).shape[0], doc="Number of outputs.")
    nw = property(lambda self: _first(self._matrices["D"]).shape[1],
                  doc="Number of disturbances.")

    def __repr__(self) -> str:
        tail = "" if self.horizon is None else f", horizon={self.horizon}"
        return f"Plant(n={self.n}, m={self.m}, p={self.p}, nw={self.nw}{tail})"

    def __eq__(self, other) -> bool:
        if not isinstance(other, Plant):
            return NotImplemented
        return self._matrices == other._matrices

    __hash__ = None  # mutable caches; equality is by value

    def markov_pattern(self, g: int, *, arithmetic: str = "exact",
                       rtol: float = NUMERIC_RTOL) -> np.ndarray:
        r""":math:`\Delta_g = \mathrm{Struct}(C A^g B)` as a ``(p, m)`` bool array (a
        time-invariant plant; see :meth:`markov_block`)."""
        self._require_invariant("g", what="Delta_g")
        return self.markov_patterns(g + 1, arithmetic=arithmetic, rtol=rtol)[g]

    def _check_block(self, h, l) -> None:  # noqa: E741 - the paper's l
        """Refuse a block (h, l) of CB that is not 0 <= l < h (<= N when time-varying)."""
        if not (isinstance(h, int) and isinstance(l, int) and 0 <= l < h):
            raise InvalidInputError("(h, l)", expected="integers 0 <= l < h",
                                    found=f"{show(h)}, {show(l)}")
        if self.time_varying and h > self.horizon:
            raise InvalidInputError("h", expected=f"at most the horizon {self.horizon}",
                                    found=str(h))

    def markov_block(self, h: int, l: int, *, arithmetic: str = "exact",  # noqa: E741
                     rtol: float = NUMERIC_RTOL) -> np.ndarray:
        r""":math:`\Delta_{h,l}`, the pattern of block :math:`(h, l)` of :math:`\mathbf{CB}`
        (:math:`l < h`): :math:`\Delta_{h-l-1}` for a time-invariant plant,
        :math:`\mathrm{Struct}(C_h A_{h-1} \cdots A_{l+1} B_l)` for a time-varying one.

        Examples
        --------
        >>> plant = Plant([[[1]], [[0]], [[1]]], [[1]])
        >>> [int(plant.markov_block(h, 0)[0, 0]) for h in (1, 2, 3)]
        [1, 0, 0]
        """
        self._check_block(h, l)
        if self.time_varying:
            return self.markov_patterns(0, arithmetic=arithmetic, rtol=rtol).block(h, l)
        return self.markov_patterns(h - l, arithmetic=arithmetic, rtol=rtol)[h - l - 1]

    def markov_patterns(self, count: int, *, arithmetic: str = "exact",
                        rtol: float = NUMERIC_RTOL) -> MarkovPatterns | TimeVaryingPatterns:
        r"""The patterns :math:`\Delta_0, \dots, \Delta_{count-1}` (a
        :class:`~qigraph.markov.MarkovPatterns`, a tuple), or for a time-varying plant
        every :math:`\Delta_{h,l}` of its horizon (a
        :class:`~qigraph.markov.TimeVaryingPatterns`; ``count`` is then not used).

        Results are cached per arithmetic; the returned arrays are read-only.

        Examples
        --------
        >>> plant = Plant([[0, 1], [0, 0]], [[0], [1]], [[1, 0]])
        >>> [int(d[0, 0]) for d in plant.markov_patterns(3)]
        [0, 1, 0]
        """
        if arithmetic not in ARITHMETICS:
            raise InvalidInputError("arithmetic", expected=f"one of {', '.join(ARITHMETICS)}",
                                    found=repr(arithmetic))
        count = check_count(count, key="count", minimum=0)
        if arithmetic == "numeric":
            rtol = check_rtol(rtol)
        key = (arithmetic, rtol if arithmetic == "numeric" else 0.0)
        if self.time_varying:
            if key not in self._patterns:
                self._patterns[key] = TimeVaryingPatterns(_time_varying_patterns(
                    self, arithmetic=arithmetic, rtol=rtol))
            return self._patterns[key]
        cache = self._patterns.setdefault(key, [])
        if len(cache) < count:
            compute = {"exact": self._exact, "structural": self._structural,
                       "numeric": self._numeric}[arithmetic]
            for pattern in compute(start=len(cache), stop=count, rtol=rtol):
                pattern.flags.writeable = False
                cache.append(pattern)
        return MarkovPatterns(cache[:count])

    def markov_parameter(self, h: int, l: int) -> np.ndarray:  # noqa: E741
        r"""Block :math:`(h, l)` of :math:`\mathbf{CB}`, exactly, for :math:`0 \le l < h`:
        :math:`C A^{h-l-1} B`, or :math:`C_h A_{h-1} \cdots A_{l+1} B_l` for a
        time-varying plant (zero for :math:`h = N`, which has no :math:`C_N`).  A
        read-only ``(p, m)`` object array of Fraction, cached: the one exact source of
        Markov parameters (:meth:`stacked_cb`, certificates, sampling and synthesis read
        it).

        Examples
        --------
        >>> Plant([[2]], [[1]], [[3]]).markov_parameter(3, 0)
        array([[Fraction(12, 1)]], dtype=object)
        """
        self._check_block(h, l)
        if self.time_varying:
            if self._values is None:
                self._values = _time_varying_values(self)
            return self._values[h][l]
        g = h - l - 1
        values = self._values = self._values or []
        if len(values) <= g:
            values.extend(_invariant_values(self, start=len(values), stop=max(g + 1,
                                                                           2 * len(values))))
        return values[g]

    def stacked_cb(self, horizon: int) -> np.ndarray:
        r"""The exact stacked matrix :math:`\mathbf{CB}`, shape ``(p(N+1), m(N+1))``.

        Block :math:`(h, l)` is :meth:`markov_parameter` ``(h, l)`` for
        :math:`l < h \le N` and zero otherwise (:math:`\mathbf{CB} = (I \otimes
        C)\,\mathbf E\,(I \otimes B)`, appendix).  Entries are Fractions; the array is
        read-only and cached per horizon.

        Examples
        --------
        >>> Plant([[2]], [[1]]).stacked_cb(2)
        array([[Fraction(0, 1), Fraction(0, 1), Fraction(0, 1)],
               [Fraction(1, 1), Fraction(0, 1), Fraction(0, 1)],
               [Fraction(2, 1), Fraction(1, 1), Fraction(0, 1)]], dtype=object)
        """
        N, m, p = check_horizon(horizon), self.m, self.p
        self._require_horizon(N)
        if N not in self._cb:
            if N and not self.time_varying:
                self.markov_parameter(N, 0)  # C A^g B for every g < N at once
            out = np.full((p * (N + 1), m * (N + 1)), Fraction(0), dtype=object)
            for h in range(1, N + 1):
                for l in range(h):  # noqa: E741
                    out[h * p:(h + 1) * p, l * m:(l + 1) * m] = self.markov_parameter(h, l)
            out.flags.writeable = False
            self._cb[N] = out
        return self._cb[N]

    def stacked_cb_pattern(self, horizon: int, *, arithmetic: str = "exact",
                           rtol: float = NUMERIC_RTOL) -> np.ndarray:
        r""":math:`\boldsymbol\Delta = \mathrm{Struct}(\mathbf{CB})`, block :math:`(h, l)`
        equal to :math:`\Delta_{h,l}` for :math:`l < h \le N`.

        Examples
        --------
        >>> Plant([[0]], [[1]]).stacked_cb_pattern(2).astype(int)
        array([[0, 0, 0],
               [1, 0, 0],
               [0, 1, 0]])
        """
        N = check_horizon(horizon)
        self._require_horizon(N)
        deltas = self.markov_patterns(N, arithmetic=arithmetic, rtol=rtol)
        return deltas.stacked(N + 1, outputs=self.p, inputs=self.m)

    def _require_invariant(self, key: str, *, what: str) -> None:
        if self.time_varying:
            raise InvalidInputError(
                key, expected=f"a time-invariant plant for {what}",
                found=f"a time-varying plant (horizon {self.horizon}); use markov_block(h, l)")

    def _require_horizon(self, N: int) -> None:
        if self.time_varying and N != self.horizon:
            raise InvalidInputError("horizon", expected=f"the plant's horizon {self.horizon} "
                                    "(its matrices are lists of that length)", found=str(N))

    # -- the three arithmetics ------------------------------------------------------
    def _exact(self, *, start: int, stop: int, rtol: float):
        A, B, C = (_integer_matrix(self._matrices[k]) for k in "ABC")
        B, C = (None if _is_identity(M) else M for M in (B, C))
        small = self.n * self.n * max(self.m, self.p) * stop < _MODULAR_WORK
        yield from (_fmpz_patterns if small else _modular_patterns)(A, B, C, start=start,
                                                                   stop=stop)

    def _structural(self, *, start: int, stop: int, rtol: float):
        A, B, C = (self._matrices[k].numerators != 0 for k in "ABC")
        X = binary.chain(binary.power(A, start), B)
        for _ in range(start, stop):
            yield binary.product(C, X)
            X = binary.product(A, X)

    def _numeric(self, *, start: int, stop: int, rtol: float):
        r"""Float patterns, rescaled so that no magnitude overflows.

        :math:`A`, :math:`B`, :math:`C` are scaled by powers of two to a largest entry
        in :math:`[1/2, 1)`, and after each step every column of :math:`A^g B` and of
        its bound :math:`|A|^g|B|` by the power of two that brings the column's largest
        bound there: exact in binary floating point, and neither the zero pattern nor
        the relative test :math:`|x| > \mathrm{rtol}\,\text{bound}` changes.  An entry
        whose bound still underflows to zero where the plant's graph has a walk (so it
        may be nonzero) cannot be decided in floats: that is refused, never taken as
        zero.
        """
        A, B, C = (_unit(self._matrices[k].floats(key=f"plant.{k}")) for k in "ABC")
        walks = self._structural(start=0, stop=stop, rtol=rtol)
        X, bound = B, np.abs(B)
        for g in range(stop):
            walk = next(walks)
            if g >= start:
                value, scale = C @ X, np.abs(C) @ bound
                _refuse_underflow(walk & ~(scale > 0), f"|C| |A|^{g} |B|")
                yield np.abs(value) > rtol * scale
            X, bound = A @ X, np.abs(A) @ bound
            top = bound.max(axis=0, initial=0.0)
            shift = np.where(top > 0, np.frexp(top)[1], 0)
            X, bound = np.ldexp(X, -shift), np.ldexp(bound, -shift)


def check_rtol(rtol) -> float:
    """The numeric arithmetic's relative tolerance as a float: finite and >= 0.

    Examples
    --------
    >>> check_rtol("abc")
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: rtol: expected a finite number >= 0, found 'abc'
    """
    value = None
    if not isinstance(rtol, bool | str):
        try:
            value = float(rtol)
        except (TypeError, ValueError, OverflowError):
            value = None
    if value is None or not (math.isfinite(value) and value >= 0):
        raise InvalidInputError("rtol", expected="a finite number >= 0", found=show(rtol))
    return value


def as_plant(plant) -> Plant:
    """``plant`` itself, or a python-control ``StateSpace`` system converted by
    :meth:`Plant.from_statespace` (no disturbance inputs, floats read as decimals): what
    every function that takes a plant accepts.

    Examples
    --------
    >>> import control
    >>> as_plant(control.ss([[1]], [[1]], [[1]], 0, dt=1))
    Plant(n=1, m=1, p=1, nw=1)
    """
    if isinstance(plant, Plant):
        return plant
    if all(hasattr(plant, name) for name in ("A", "B", "C", "D", "dt")):
        return Plant.from_statespace(plant)
    return plant  # require_compatible names what it is


def require_compatible(plant, structure) -> None:
    """Check that ``plant`` is a :class:`Plant` and ``structure`` an information structure
    whose blocks are ``(m, p)``, as the plant's inputs and outputs.

    Raises
    ------
    InvalidInputError

    Examples
    --------
    >>> import qigraph as qg
    >>> require_compatible(Plant([[0]], [[1, 1]]), qg.sensing([[1]], horizon=2))
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: structure: expected blocks of shape (m, p) = (2, 1) to match the plant, found blocks of shape (1, 1)

    A time-varying plant's lists are as long as the horizon:

    >>> require_compatible(Plant([[[0]], [[1]]], [[1]]), qg.sensing([[1]], horizon=3))
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: plant.A: expected a list of 3 matrices, one per time k = 0..2 (the structure's horizon 3), found 2 matrices
    """
    if not isinstance(plant, Plant):
        raise InvalidInputError("plant", expected="a qigraph.Plant", found=type(plant).__name__)
    require_signals(structure, inputs=plant.m, outputs=plant.p)
    if plant.time_varying and plant.horizon != structure.horizon:
        name = next(k for k in "ABCDH" if plant.listed(k))
        N = structure.horizon
        raise InvalidInputError(
            f"plant.{name}", expected=f"a list of {N} matrices, one per time k = 0..{N - 1} "
            f"(the structure's horizon {N})", found=f"{plant.horizon} matrices")


def require_signals(structure, *, inputs: int, outputs: int) -> None:
    """Check that ``structure`` is an information structure with blocks ``(inputs,
    outputs)``: :func:`require_compatible` for a plant given by its sizes (such as a
    :class:`qigraph.SymbolicPlant`).

    Raises
    ------
    InvalidInputError

    Examples
    --------
    >>> import qigraph as qg
    >>> require_signals(qg.sensing([[1, 1]], horizon=2), inputs=1, outputs=2)
    """
    if not isinstance(structure, InformationStructure):
        raise InvalidInputError("structure", expected="a qigraph.InformationStructure",
                                found=type(structure).__name__)
    if (structure.inputs, structure.outputs) != (inputs, outputs):
        raise InvalidInputError(
            "structure",
            expected=f"blocks of shape (m, p) = {(inputs, outputs)} to match the plant",
            found=f"blocks of shape {(structure.inputs, structure.outputs)}")


def _unit(M: np.ndarray) -> np.ndarray:
    """``M`` scaled by a power of two (exactly) to a largest magnitude in [1/2, 1)."""
    top = np.abs(M).max(initial=0.0)
    return np.ldexp(M, -int(np.frexp(top)[1])) if top > 0 else M


def _integer_matrix(M: RationalMatrix) -> np.ndarray:
    """The numerators of ``M`` (``M`` times its common denominator, which keeps its zero
    pattern; products of them have the patterns of the products), an object array of
    Python ints."""
    return M.numerators


def _is_identity(M: np.ndarray) -> bool:
    return M.shape[0] == M.shape[1] and all(
        x == (i == j) for (i, j), x in np.ndenumerate(M))


# -- exact patterns from residues ---------------------------------------------------------
# Struct(C A^g B) is computed modulo primes p_1, ..., p_K whose product exceeds twice a bound
# M on |C A^g B| (entrywise, for every g needed): an integer x with |x| <= M < p_1 ... p_K
# that every p_i divides is 0, so an entry is zero exactly when all its residues are.
# Residues are float64, and every product is exact whatever the order of summation (BLAS):
# its terms are integers and every partial sum is at most 2**52 in size.  Either A and C
# are used as they are, for all primes at once (their entries are small: "shared"), or
# reduced modulo each prime (p at most sqrt(2**52 / n)); the larger prime bound wins.

_EXACT_FLOATS = 1 << 52
"""Partial sums stay within this size; float64 holds every integer up to 2**53."""

_ONE_THREAD = 1 << 18
"""OpenBLAS runs a product of r x n by n x c on one thread when r*n*c is at most 2**18
(interface/gemm.c); its threads wait for each other when other processes hold the cores
(an 80 x 80 by 80 x 800 product 40 times slower on a loaded 2-core machine), so products
are cut into such blocks."""

_GROUP = 1 << 22
"""At most this many residues of A^g B at once: the primes are taken in groups."""

_PRIMES: dict[int, list[int]] = {}
_PRIMES_LOCK = threading.Lock()


def _primes(limit: int, *, product_above: int) -> list[int]:
    """The largest primes at most ``limit``, descending, until their product exceeds
    ``product_above`` (found once per limit; a prime listed twice would overstate the
    product, hence the lock)."""
    import flint

    with _PRIMES_LOCK:
        primes = _PRIMES.setdefault(limit, [])
        product, count = 1, 0
        while product <= product_above:
            if count == len(primes):
                q = primes[-1] - 1 if primes else limit
                while q > 1 and not flint.fmpz(q).is_prime():
                    q -= 1
                if q < 2:
                    raise ValueError(f"too few primes below {limit}")
                primes.append(q)
            product *= primes[count]
            count += 1
        return primes[:count]


def _entry_bound(A: np.ndarray, B: np.ndarray | None, C: np.ndarray | None, *, count: int
                 ) -> int:
    r"""An upper bound on :math:`|C A^g B|` entrywise for :math:`0 \le g < count`
    (``None``: an identity): :math:`\max_i (|C|\,|A|^g \beta)_i` with
    :math:`\beta_k = \max_j |B_{kj}|`, since :math:`|A^g| \le |A|^g` entrywise."""
    import flint

    n = A.shape[0]
    absA = flint.fmpz_mat(n, n, [abs(x) for x in A.flat])
    b = flint.fmpz_mat(n, 1, [1] * n if B is None else
                       [max((abs(x) for x in row), default=0) for row in B])
    absC = None if C is None else flint.fmpz_mat(*C.shape, [abs(x) for x in C.flat])
    bound = 0
    for g in range(count):
        bound = max(bound, max((b if absC is None else absC * b).entries(), default=0))
        if g + 1 < count:
            b = absA * b
    return int(bound)


def _residues(M: np.ndarray, primes: list[int]) -> np.ndarray:
    """``M mod p`` in ``[0, p)`` for each prime, stacked along axis 1 (``(r, K, c)``), as
    floats."""
    if all(-(1 << 62) < x < (1 << 62) for x in M.flat):
        R = np.mod(M.astype(np.int64)[:, None, :], np.array(primes, dtype=np.int64)[:, None])
    else:
        R = np.stack([(M % q).astype(np.int64) for q in primes], axis=1)
    return R.astype(np.float64)


def _reduce(Y: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``Y mod P`` in place, exactly, for integer-valued ``|Y| + P <= 2**53``.

    Rounding is monotonic and integers of that size are floats, so the float quotient
    ``Y / P`` lies between ``floor(Y / P)`` and ``floor(Y / P) + 1``: its floor times ``P``
    is an exact float within ``P`` of ``Y``, and ``Y`` minus it is in ``[-P, P)``."""
    q = np.floor(Y / P)
    np.multiply(q, P, out=q)
    np.subtract(Y, q, out=Y)
    np.add(Y, P, out=Y, where=Y < 0)
    return Y


def _times(F: np.ndarray, X: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out = F @ X`` (2-D) in blocks of columns that OpenBLAS runs on one thread."""
    step = max(1, _ONE_THREAD // max(1, F.shape[0] * F.shape[1]))
    for s in range(0, X.shape[1], step):
        np.matmul(F, X[:, s:s + step], out=out[:, s:s + step])
    return out


def _fmpz_patterns(A: np.ndarray, B: np.ndarray | None, C: np.ndarray | None, *,
                   start: int, stop: int) -> np.ndarray:
    """:func:`_modular_patterns` in python-flint integer matrices: ``C A^g B`` itself."""
    import flint

    n = A.shape[0]
    m = n if B is None else B.shape[1]
    p = n if C is None else C.shape[0]
    Af, X, Cf = (None if M is None else flint.fmpz_mat(*M.shape, list(M.flat))
                 for M in (A, B, C))
    if X is None:
        X = flint.fmpz_mat(n, n, [int(i == j) for i in range(n) for j in range(n)])
    out = np.zeros((max(stop - start, 0), p, m), dtype=bool)
    for g in range(stop):
        if g >= start:
            entries = (X if Cf is None else Cf * X).entries()
            out[g - start] = np.fromiter(map(bool, entries), bool, len(entries)).reshape(p, m)
        if g + 1 < stop:
            X = Af * X
    return out


def _modular_patterns(A: np.ndarray, B: np.ndarray | None, C: np.ndarray | None, *,
                      start: int, stop: int) -> np.ndarray:
    r""":math:`\mathrm{Struct}(C A^g B)` for ``start <= g < stop``, shape
    ``(stop - start, p, m)``, from the integer matrices ``A``, ``B``, ``C`` (object arrays
    of ints; ``None``: an identity, not multiplied by)."""
    n = A.shape[0]
    m = n if B is None else B.shape[1]
    p = n if C is None else C.shape[0]
    out = np.zeros((max(stop - start, 0), p, m), dtype=bool)
    factors = A.flat if C is None else (*A.flat, *C.flat)
    largest = max(abs(x) for x in factors)
    shared = _EXACT_FLOATS // (n * largest + 1)
    reduced = math.isqrt(_EXACT_FLOATS // n)
    primes = _primes(max(shared, reduced), product_above=2 * _entry_bound(A, B, C, count=stop))
    group = max(1, _GROUP // (n * max(m, p)))
    for first in range(0, len(primes), group):
        q = primes[first:first + group]
        K = len(q)
        P = np.repeat(np.array(q, dtype=np.float64), m)  # the modulus of each column of X
        X = (np.tile(np.eye(n), K) if B is None else _residues(B, q).reshape(n, K * m))
        if shared >= reduced:
            Af = [A.astype(np.float64)] * K
            Cf = None if C is None else [C.astype(np.float64)] * K
        else:
            Af = list(_residues(A, q).transpose(1, 0, 2))
            Cf = None if C is None else list(_residues(C, q).transpose(1, 0, 2))
        Y, Z = np.empty_like(X), None if C is None else np.empty((p, K * m))
        for g in range(stop):
            if g >= start:
                R = X if C is None else _reduce(_apply(Cf, X, Z, m=m), P)
                out[g - start] |= (R.reshape(p, K, m) != 0).any(axis=1)
            if g + 1 < stop:
                X, Y = _reduce(_apply(Af, X, Y, m=m), P), X
    return out


def _apply(F: list[np.ndarray], X: np.ndarray, out: np.ndarray, *, m: int) -> np.ndarray:
    """``out[:, k m:(k+1) m] = F[k] @ X[:, k m:(k+1) m]`` for each prime k; one product
    when the factors are all the same matrix."""
    if all(f is F[0] for f in F):
        return _times(F[0], X, out)
    for k, f in enumerate(F):
        _times(f, X[:, k * m:(k + 1) * m], out[:, k * m:(k + 1) * m])
    return out


# -- time-varying plants and exact values ---------------------------------------------------

def _first(M):
    """A stored matrix, or the first of a list of them (their shapes agree)."""
    return M if isinstance(M, RationalMatrix) else M[0]


def _is_list_of_matrices(value) -> bool:
    """Whether ``value`` is a list of matrices (a 3-D array or nested lists three deep)
    rather than one matrix."""
    if value is None or isinstance(value, RationalMatrix):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 3
    if not isinstance(value, list | tuple):
        return False
    return len(value) > 0 and all(
        isinstance(M, RationalMatrix) or (isinstance(M, np.ndarray) and M.ndim == 2) or (
            isinstance(M, list | tuple) and len(M) > 0 and isinstance(M[0], list | tuple))
        for M in value[:1])


def _at(plant: Plant, name: str, k: int) -> RationalMatrix:
    M = plant._matrices[name]
    return M if isinstance(M, RationalMatrix) else M[k]


def _flint(M: RationalMatrix, *, exact_values: bool):
    """``M`` as a python-flint ``fmpq_mat`` (``exact_values``) or its numerators as an
    ``fmpz_mat`` (the same zero pattern in every product: a positive scale per factor)."""
    import flint

    if exact_values:
        d = M.denominator
        return flint.fmpq_mat(*M.shape, [flint.fmpq(int(x), d) for x in M.numerators.flat])
    return flint.fmpz_mat(*M.shape, [int(x) for x in M.numerators.flat])


def _invariant_values(plant: Plant, *, start: int, stop: int) -> list[np.ndarray]:
    r""":math:`C A^g B` exactly for :math:`start \le g < stop`, as read-only Fraction
    arrays."""
    A, X, C = (_flint(plant.rational(k), exact_values=True) for k in "ABC")
    out = []
    for g in range(stop):
        if g >= start:
            block = np.array([Fraction(int(x.p), int(x.q)) for x in (C * X).entries()],
                             dtype=object).reshape(plant.p, plant.m)
            block.flags.writeable = False
            out.append(block)
        if g + 1 < stop:
            X = A * X
    return out


def _time_varying_values(plant: Plant) -> list[list[np.ndarray]]:
    r"""``values[h][l]`` = :math:`C_h A_{h-1} \cdots A_{l+1} B_l` exactly for
    :math:`l < h \le N-1`, and zero for :math:`h = N` (read-only Fraction arrays)."""
    N, p, m = plant.horizon, plant.p, plant.m
    A = [_flint(_at(plant, "A", k), exact_values=True) for k in range(N)]
    B = [_flint(_at(plant, "B", k), exact_values=True) for k in range(N)]
    C = [_flint(_at(plant, "C", k), exact_values=True) for k in range(N)]
    zero = np.full((p, m), Fraction(0), dtype=object)
    zero.flags.writeable = False
    values = [[None] * h for h in range(N)] + [[zero] * N]
    for l in range(N - 1):  # noqa: E741
        X = B[l]
        for h in range(l + 1, N):
            block = np.array([Fraction(int(x.p), int(x.q)) for x in (C[h] * X).entries()],
                             dtype=object).reshape(p, m)
            block.flags.writeable = False
            values[h][l] = block
            if h + 1 < N:
                X = A[h] * X
    return values


def _time_varying_patterns(plant: Plant, *, arithmetic: str, rtol: float) -> np.ndarray:
    r"""``blocks[h, l]`` = :math:`\Delta_{h,l}` for :math:`l < h \le N-1` in the given
    arithmetic, shape ``(N+1, N+1, p, m)`` (block row :math:`N` zero)."""
    N, p, m = plant.horizon, plant.p, plant.m
    out = np.zeros((N + 1, N + 1, p, m), dtype=bool)
    mats = {name: [_at(plant, name, k) for k in range(N)] for name in "ABC"}
    if arithmetic == "exact":  # integer numerators: the zero pattern of the exact product
        A, B, C = ([_flint(M, exact_values=False) for M in mats[k]] for k in "ABC")
        for l in range(N - 1):  # noqa: E741
            X = B[l]
            for h in range(l + 1, N):
                entries = (C[h] * X).entries()
                out[h, l] = np.fromiter(map(bool, entries), bool, len(entries)).reshape(p, m)
                if h + 1 < N:
                    X = A[h] * X
        return out
    walks = [[M.numerators != 0 for M in mats[k]] for k in "ABC"]
    if arithmetic == "structural":
        A, B, C = walks
        for l in range(N - 1):  # noqa: E741
            X = B[l]
            for h in range(l + 1, N):
                out[h, l] = binary.product(C[h], X)
                if h + 1 < N:
                    X = binary.product(A[h], X)
        return out
    # numeric: as Plant._numeric, one column l at a time, with the relative test against
    # |C_h| |A_{h-1}| ... |B_l| and the columns rescaled by powers of two after each step.
    A, B, C = ([_unit(M.floats(key=f"plant.{k}[{t}]")) for t, M in enumerate(mats[k])]
               for k in "ABC")
    for l in range(N - 1):  # noqa: E741
        X, bound, walk = B[l], np.abs(B[l]), walks[1][l]
        for h in range(l + 1, N):
            value, scale = C[h] @ X, np.abs(C[h]) @ bound
            _refuse_underflow(binary.product(walks[2][h], walk) & ~(scale > 0),
                              f"|C_{h}| |A_{h - 1}| ... |B_{l}|")
            out[h, l] = np.abs(value) > rtol * scale
            if h + 1 < N:
                X, bound, walk = A[h] @ X, np.abs(A[h]) @ bound, binary.product(walks[0][h], walk)
                top = bound.max(axis=0, initial=0.0)
                shift = np.where(top > 0, np.frexp(top)[1], 0)
                X, bound = np.ldexp(X, -shift), np.ldexp(bound, -shift)
    return out


def _refuse_underflow(lost: np.ndarray, bound: str) -> None:
    """Refuse numeric arithmetic where the magnitude bound ``bound`` of a Markov entry
    underflows to 0 although the plant's graph has a walk there (``lost``)."""
    if lost.any():
        c, d = (int(i) for i in np.argwhere(lost)[0])
        raise InvalidInputError(
            "arithmetic", expected="Markov parameters whose magnitudes float64 can hold, "
            "for numeric arithmetic (exact arithmetic has no such limit)",
            found=f"{bound} underflows to 0 at [{c}, {d}], where the plant's graph has a walk")
