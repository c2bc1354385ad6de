r"""The data of the paper's Problem 1 besides the plant and the structure: the initial
state, the polytopic constraints, the disturbance set and the cost (DESIGN.md,
``[control]``).

.. math::

    U x_k + V u_k \le b \quad (0 \le k \le N-1), \qquad R x_N \le z, \qquad
    w_k \in \mathcal W \quad \text{for every } w_k,

    J = \sum_{k<N} \bar x_k^\top Q_x \bar x_k + \bar u_k^\top Q_u \bar u_k
        + \bar x_N^\top Q_N \bar x_N

on the disturbance-free trajectory :math:`(\bar x, \bar u)`; with a ``covariance``
:math:`\Sigma` of the :math:`w_k` (i.i.d., mean zero), the objective is its
expectation :math:`\mathbb E[J]` (:mod:`~qigraph.synthesis.formulation`).  Every number
is exact (Fractions) and, being meant for the solver, within floating-point range: a
number beyond it is refused when it is read.  This module does not import cvxpy.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import InvalidInputError, require_keys, require_table
from ..rational import as_fraction, format_rational

__all__ = ["Control", "Disturbance", "DISTURBANCE_TYPES", "is_psd", "box_constraints",
           "show", "FLOAT_RANGE"]

FLOAT_RANGE = "a number within floating-point range (|x| <= 1.8e308) for the solver"
"""What every number of ``[control]`` must be (the solver's arithmetic is floating point)."""

_SHOWN_DIGITS = 40


def show(x: Fraction) -> str:
    """``x`` for a message: exact when short, else its magnitude (a number of thousands of
    digits is never turned into text).

    Examples
    --------
    >>> show(Fraction(-1, 3)), show(Fraction(10) ** 5000), show(-Fraction(1, 10 ** 400))
    ('-1/3', 'about 1.000e+5000', 'about -1.000e-400')
    """
    x = Fraction(x)
    if max(x.numerator.bit_length(), x.denominator.bit_length()) <= _SHOWN_DIGITS * 3.32:
        return str(format_rational(x))
    return "about " + _magnitude(x)


def _magnitude(x: Fraction) -> str:
    """``x`` in scientific notation with 4 significant digits, from exact arithmetic."""
    import math

    if x == 0:
        return "0"
    sign, a = ("-" if x < 0 else ""), abs(x)
    e = int(math.floor(math.log10(a.numerator) - math.log10(a.denominator)))
    mantissa = float(a / Fraction(10) ** e)
    if mantissa >= 10:  # log10 rounded down across a power of ten
        e, mantissa = e + 1, mantissa / 10
    elif mantissa < 1:
        e, mantissa = e - 1, mantissa * 10
    return f"{sign}{mantissa:.3f}e{e:+d}"


def _number(value, key: str) -> Fraction:
    """One exact number of ``[control]``, refused beyond floating-point range."""
    x = as_fraction(value, key=key)
    try:
        float(x)
    except OverflowError:
        raise InvalidInputError(key, expected=FLOAT_RANGE, found="about " + _magnitude(x)
                                ) from None
    return x

DISTURBANCE_TYPES = ("box", "polytope", "ball")
"""The disturbance sets :math:`\\mathcal W` for each :math:`w_k`."""


def _vector(value, key: str, *, length: int | None = None, what: str = "") -> np.ndarray:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, list | tuple) or any(isinstance(x, list | tuple) for x in value):
        raise InvalidInputError(key, expected="a vector (an array of numbers)",
                                found=type(value).__name__ if not isinstance(value, list | tuple)
                                else "an array of arrays")
    if length is not None and len(value) != length:
        raise InvalidInputError(key, expected=f"{length} entries{what}",
                                found=f"{len(value)} entries")
    out = np.array([_number(x, f"{key}[{i}]") for i, x in enumerate(value)],
                   dtype=object).reshape(len(value))
    out.flags.writeable = False
    return out


def _matrix(value, key: str, *, rows: int | None, cols: int | None, what: str = ""
            ) -> np.ndarray:
    if isinstance(value, np.ndarray) and value.ndim == 2 and value.shape[0] == 0:
        if cols is not None and value.shape[1] != cols:
            raise InvalidInputError(key, expected=f"a ? x {cols} matrix{what}",
                                    found=f"0 x {value.shape[1]}")
        if rows not in (None, 0):
            raise InvalidInputError(key, expected=f"a {rows} x ? matrix{what}",
                                    found=f"0 x {value.shape[1]}")
        return np.zeros(value.shape, dtype=object)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, list | tuple) or any(not isinstance(r, list | tuple) for r in value):
        raise InvalidInputError(key, expected="a matrix (an array of rows)",
                                found=type(value).__name__ if not isinstance(value, list | tuple)
                                else "an array that is not an array of rows")
    lengths = sorted({len(r) for r in value})
    shown = [("?" if rows is None else str(rows)), ("?" if cols is None else str(cols))]
    expected = f"a {shown[0]} x {shown[1]} matrix{what}"
    if len(lengths) > 1:
        raise InvalidInputError(key, expected=expected, found=f"rows of lengths {lengths}")
    ncols = lengths[0] if lengths else (cols or 0)  # no rows: any width
    if (rows is not None and len(value) != rows) or (cols is not None and ncols != cols):
        raise InvalidInputError(key, expected=expected, found=f"{len(value)} x {ncols}")
    out = np.empty((len(value), ncols), dtype=object)
    for i, row in enumerate(value):
        for j, x in enumerate(row):
            out[i, j] = _number(x, f"{key}[{i}][{j}]")
    out.flags.writeable = False
    return out


def is_psd(M: np.ndarray) -> bool:
    """Whether the symmetric rational matrix ``M`` is positive semidefinite, exactly.

    Symmetric Gaussian elimination on diagonal pivots: a negative pivot, or a zero pivot
    with a nonzero row, means an indefinite matrix.

    Examples
    --------
    >>> is_psd(np.array([[1, 1], [1, 1]], dtype=object)), is_psd(np.array([[0, 1], [1, 0]]))
    (True, False)
    """
    A = [[Fraction(x) for x in row] for row in M]
    n = len(A)
    for i in range(n):
        d = A[i][i]
        if d < 0:
            return False
        if d == 0:
            if any(A[i][j] != 0 for j in range(i, n)):
                return False
            continue
        for r in range(i + 1, n):
            f = A[r][i] / d
            if f:
                for c in range(i, n):
                    A[r][c] -= f * A[i][c]
    return True


@dataclass(frozen=True, eq=False)
class Disturbance:
    r"""The set :math:`\mathcal W` that each :math:`w_k` lies in.

    Build one with :meth:`box`, :meth:`ball` or :meth:`polytope`.  Every set contains
    :math:`w = 0` (the cost is on the disturbance-free trajectory).

    Attributes
    ----------
    kind : {"box", "polytope", "ball"}
    bound : numpy.ndarray of Fraction or None
        ``box``: :math:`|w_k[i]| \le` ``bound[i]`` (one entry means the same bound for
        every component); ``ball``: one entry, :math:`\|w_k\|_2 \le` ``bound[0]``.
    Hw, hw : numpy.ndarray of Fraction or None
        ``polytope``: :math:`H_w w_k \le h_w`.

    Examples
    --------
    >>> Disturbance.box("1/10").bounds(2)
    array([Fraction(1, 10), Fraction(1, 10)], dtype=object)
    >>> Disturbance.polytope([[1, 1]], [-1])
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: hw[0]: expected a number >= 0 (the set must contain w = 0), found -1
    """

    kind: str
    bound: np.ndarray | None = None
    Hw: np.ndarray | None = None
    hw: np.ndarray | None = None

    @classmethod
    def box(cls, bound) -> Disturbance:
        """:math:`|w_k[i]| \\le` ``bound`` (a number, or one per component)."""
        if isinstance(bound, list | tuple | np.ndarray):
            values = _vector(bound, "bound")
        else:
            values = np.array([_number(bound, "bound")], dtype=object)
        if values.size == 0:
            raise InvalidInputError("bound", expected="a number or a vector", found="[]")
        _nonnegative(values, "bound")
        return cls("box", bound=values)

    @classmethod
    def ball(cls, bound) -> Disturbance:
        """:math:`\\|w_k\\|_2 \\le` ``bound``."""
        value = _number(bound, "bound")
        values = np.array([value], dtype=object)
        _nonnegative(values, "bound")
        return cls("ball", bound=values)

    @classmethod
    def polytope(cls, Hw, hw) -> Disturbance:
        """:math:`H_w w_k \\le h_w`, with :math:`h_w \\ge 0` so that :math:`0 \\in \\mathcal W`.

        The set must be bounded for sampling and vertex checks; the robust counterpart
        (LP duality) is exact either way.
        """
        H = _matrix(Hw, "Hw", rows=None, cols=None)
        h = _vector(hw, "hw", length=H.shape[0], what=" (one per row of Hw)")
        if H.shape[0] == 0 or H.shape[1] == 0:
            raise InvalidInputError("Hw", expected="a nonempty matrix", found=f"{H.shape}")
        for i, x in enumerate(h):
            if x < 0:
                raise InvalidInputError(f"hw[{i}]", expected="a number >= 0 (the set must "
                                        "contain w = 0)", found=show(x))
        return cls("polytope", Hw=H, hw=h)

    def bounds(self, nw: int) -> np.ndarray:
        """The box's bound per component, for ``nw`` disturbances."""
        if self.kind != "box":
            raise InvalidInputError("disturbance.type", expected="box", found=self.kind)
        return self.bound if self.bound.size == nw else np.array(
            [self.bound[0]] * nw, dtype=object)

    def require_size(self, nw: int) -> None:
        """Check that the set lives in :math:`\\mathbb R^{n_w}` (the plant's disturbances)."""
        if self.kind == "box" and self.bound.size not in (1, nw):
            raise InvalidInputError("bound", expected=f"a number or {nw} entries (one per "
                                    "disturbance of the plant)", found=f"{self.bound.size} entries")
        if self.kind == "polytope" and self.Hw.shape[1] != nw:
            raise InvalidInputError("Hw", expected=f"{nw} columns (one per disturbance of the "
                                    "plant)", found=f"{self.Hw.shape[1]} columns")

    def to_dict(self) -> dict:
        """The ``[control.disturbance]`` table."""
        if self.kind == "polytope":
            return {"type": "polytope", "Hw": _rows(self.Hw), "hw": _list(self.hw)}
        bound = self.bound
        return {"type": self.kind,
                "bound": format_rational(bound[0]) if bound.size == 1 else _list(bound)}


def _nonnegative(values: np.ndarray, key: str) -> None:
    for i, x in enumerate(values):
        if x < 0:
            where = key if values.size == 1 else f"{key}[{i}]"
            raise InvalidInputError(where, expected="a number >= 0", found=show(x))


def _rows(M: np.ndarray) -> list[list]:
    return [[format_rational(x) for x in row] for row in M]


def _list(v: np.ndarray) -> list:
    return [format_rational(x) for x in v]


class Control:
    r"""Initial state, constraints, disturbance set and cost of Problem 1.

    All keyword-only.  ``R`` and ``z`` (the terminal set :math:`R x_N \le z`) are
    optional and go together.  The cost matrices default to identities, the terminal
    one to ``state_cost``; each must be symmetric positive semidefinite (checked
    exactly), and so must ``covariance``.  :func:`box_constraints` writes the rows of
    bounds :math:`|x_k[i]| \le \beta_i`, :math:`|u_k[a]| \le \mu_a`, :math:`|x_N[i]|
    \le \zeta_i`.

    Parameters
    ----------
    x0 : array_like, (n,)
    U : array_like, (s, n)
    V : array_like, (s, m)
    b : array_like, (s,)
    disturbance : Disturbance
    R : array_like, (r, n), optional
    z : array_like, (r,), optional
    state_cost : array_like, (n, n), optional
    input_cost : array_like, (m, m), optional
    terminal_cost : array_like, (n, n), optional
    covariance : array_like, (nw, nw), optional
        :math:`\Sigma = \mathbb E[w_k w_k^\top]` of i.i.d. zero-mean disturbances: the
        objective becomes the expected cost :math:`\mathbb E[J]`.

    Attributes
    ----------
    x0, U, V, b, R, z, state_cost, input_cost, terminal_cost : numpy.ndarray of Fraction
    covariance : numpy.ndarray of Fraction or None
    disturbance : Disturbance
    n, m, s, r : int

    Examples
    --------
    >>> c = Control(x0=[1, 0], U=[[1, 0], [-1, 0], [0, 0], [0, 0]], V=[[0], [0], [1], [-1]],
    ...             b=[2, 2, 1, 1], disturbance=Disturbance.box("1/10"))
    >>> c.n, c.m, c.s, c.r
    (2, 1, 4, 0)
    >>> Control(x0=[1], U=[[1]], V=[[1]], b=[1, 2], disturbance=Disturbance.ball(1))
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: b: expected 1 entries (one per row of U), found 2 entries
    """

    def __init__(self, *, x0, U, V, b, disturbance: Disturbance, R=None, z=None,
                 state_cost=None, input_cost=None, terminal_cost=None, covariance=None):
        self.x0 = _vector(x0, "x0")
        n = self.x0.size
        if n == 0:
            raise InvalidInputError("x0", expected="at least one state", found="[]")
        what = f" (s x n, n = {n} entries of x0)"
        self.U = _matrix(U, "U", rows=None, cols=n, what=what)
        s = self.U.shape[0]
        self.V = _matrix(V, "V", rows=s, cols=None,
                         what=f" (s x m, s = {s} rows of U)")
        m = self.V.shape[1]
        if m == 0:
            raise InvalidInputError("V", expected="at least one column (input)",
                                    found="0 columns")
        self.b = _vector(b, "b", length=s, what=" (one per row of U)")
        if (R is None) != (z is None):
            raise InvalidInputError("R" if R is None else "z",
                                    expected="R and z given together", found="only one of them")
        if R is None:
            R, z = np.zeros((0, n), dtype=object), []
        self.R = _matrix(R, "R", rows=None, cols=n, what=f" (r x n, n = {n} entries of x0)")
        self.z = _vector(z, "z", length=self.R.shape[0], what=" (one per row of R)")
        if not isinstance(disturbance, Disturbance):
            raise InvalidInputError("disturbance", expected="a qigraph.Disturbance",
                                    found=type(disturbance).__name__)
        self.disturbance = disturbance
        eye = lambda k: _matrix(np.eye(k, dtype=int).tolist(), "eye", rows=k, cols=k)  # noqa: E731
        self.state_cost = eye(n) if state_cost is None else _matrix(
            state_cost, "state_cost", rows=n, cols=n, what=f" (n x n, n = {n})")
        self.input_cost = eye(m) if input_cost is None else _matrix(
            input_cost, "input_cost", rows=m, cols=m, what=f" (m x m, m = {m})")
        self.terminal_cost = self.state_cost if terminal_cost is None else _matrix(
            terminal_cost, "terminal_cost", rows=n, cols=n, what=f" (n x n, n = {n})")
        self.covariance = None
        if covariance is not None:
            self.covariance = _matrix(covariance, "covariance", rows=None, cols=None,
                                      what=" (n_w x n_w)")
            rows, cols = self.covariance.shape
            if rows != cols or rows == 0:
                raise InvalidInputError("covariance", expected="a square n_w x n_w matrix",
                                        found=f"{rows} x {cols}")
        costs = [("state_cost", self.state_cost), ("input_cost", self.input_cost),
                 ("terminal_cost", self.terminal_cost)]
        if self.covariance is not None:
            costs.append(("covariance", self.covariance))
        for key, M in costs:
            if not np.array_equal(M, M.T):
                i, j = np.argwhere(M != M.T)[0]
                raise InvalidInputError(key, expected="a symmetric matrix",
                                        found=f"[{i}][{j}] = {show(M[i, j])} but "
                                        f"[{j}][{i}] = {show(M[j, i])}")
            if not is_psd(M):
                what = "(a covariance)" if key == "covariance" else "(a convex cost)"
                raise InvalidInputError(key, expected=f"a positive semidefinite matrix {what}",
                                        found="an indefinite matrix")

    n = property(lambda self: self.x0.size, doc="Number of states.")
    m = property(lambda self: self.V.shape[1], doc="Number of inputs.")
    s = property(lambda self: self.U.shape[0], doc="Rows of :math:`U x_k + V u_k \\le b`.")
    r = property(lambda self: self.R.shape[0], doc="Rows of :math:`R x_N \\le z`.")

    def require_compatible(self, plant) -> None:
        """Check the sizes against ``plant`` (states, inputs, disturbances)."""
        if self.n != plant.n:
            raise InvalidInputError("x0", expected=f"{plant.n} entries (the plant's states)",
                                    found=f"{self.n} entries")
        if self.m != plant.m:
            raise InvalidInputError("V", expected=f"{plant.m} columns (the plant's "
                                    "inputs)", found=f"{self.m} columns")
        try:
            self.disturbance.require_size(plant.nw)
        except InvalidInputError as exc:
            raise exc.within(prefix="disturbance") from None
        if self.covariance is not None and self.covariance.shape[0] != plant.nw:
            size = self.covariance.shape[0]
            raise InvalidInputError("covariance", expected=f"a {plant.nw} x {plant.nw} matrix "
                                    f"(n_w = {plant.nw} disturbances of the plant)",
                                    found=f"{size} x {size}")

    @classmethod
    def from_dict(cls, tree, *, plant) -> Control:
        """Build from the ``[control]`` table of a problem file, checked against ``plant``.

        Keys of errors are relative to ``control``.
        """
        n, m, nw = plant.n, plant.m, plant.nw
        required = ("x0", "disturbance") if "bounds" in tree else \
            ("x0", "constraints", "disturbance")
        require_keys(tree, "", required=required, optional=tuple(
            k for k in ("constraints", "bounds", "cost") if k not in required))
        x0 = _vector(tree["x0"], "x0", length=n, what=f" (n = {n} states of the plant)")
        U, V = np.zeros((0, n), dtype=object), np.zeros((0, m), dtype=object)
        b = np.zeros(0, dtype=object)
        R, z = np.zeros((0, n), dtype=object), np.zeros(0, dtype=object)
        if "constraints" in tree:
            cons = require_table(tree["constraints"], "constraints")
            require_keys(cons, "constraints", required=("U", "V", "b"), optional=("R", "z"))
            U = _matrix(cons["U"], "constraints.U", rows=None, cols=n,
                        what=f" (s x n, n = {n} states)")
            s = U.shape[0]
            V = _matrix(cons["V"], "constraints.V", rows=s, cols=m,
                        what=f" (s x m, s = {s} rows of U, m = {m} inputs)")
            b = _vector(cons["b"], "constraints.b", length=s, what=f" (s = {s} rows of U)")
            if "R" in cons or "z" in cons:
                if "R" not in cons or "z" not in cons:
                    missing = "R" if "R" not in cons else "z"
                    raise InvalidInputError(f"constraints.{missing}",
                                            expected="R and z together",
                                            found="nothing (missing)")
                R = _matrix(cons["R"], "constraints.R", rows=None, cols=n,
                            what=f" (r x n, n = {n} states)")
                z = _vector(cons["z"], "constraints.z", length=R.shape[0],
                            what=f" (r = {R.shape[0]} rows of R)")
        if "bounds" in tree:
            bounds = require_table(tree["bounds"], "bounds")
            require_keys(bounds, "bounds", required=(), optional=("x", "u", "terminal"))
            try:
                rows = box_constraints(n=n, m=m, **bounds)
            except InvalidInputError as exc:
                raise exc.within(prefix="bounds") from None
            U, V = np.vstack([U, rows["U"]]), np.vstack([V, rows["V"]])
            b = np.concatenate([b, rows["b"]])
            R, z = np.vstack([R, rows["R"]]), np.concatenate([z, rows["z"]])
        disturbance = _disturbance(require_table(tree["disturbance"], "disturbance"), nw=nw)
        cost = require_table(tree.get("cost", {}), "cost")
        require_keys(cost, "cost", required=(),
                     optional=("state", "input", "terminal", "covariance"))
        costs = {}
        for key, size in (("state", n), ("input", m), ("terminal", n), ("covariance", nw)):
            if key in cost:
                letter = {"input": "m", "covariance": "n_w"}.get(key, "n")
                name = "covariance" if key == "covariance" else f"{key}_cost"
                costs[name] = _matrix(cost[key], f"cost.{key}", rows=size, cols=size,
                                      what=f" ({letter} x {letter}, {letter} = {size})")
        try:
            return cls(x0=x0, U=U, V=V, b=b, R=R, z=z, disturbance=disturbance, **costs)
        except InvalidInputError as exc:
            key = _FILE_KEYS.get(exc.key, exc.key)
            raise InvalidInputError(key, expected=exc.expected, found=exc.found) from None

    def to_dict(self) -> dict:
        """The ``[control]`` table, JSON-ready, exact."""
        cons = {"U": _rows(self.U), "V": _rows(self.V), "b": _list(self.b)}
        if self.r:
            cons.update({"R": _rows(self.R), "z": _list(self.z)})
        cost = {"state": _rows(self.state_cost), "input": _rows(self.input_cost),
                "terminal": _rows(self.terminal_cost)}
        if self.covariance is not None:
            cost["covariance"] = _rows(self.covariance)
        return {"x0": _list(self.x0), "constraints": cons,
                "disturbance": self.disturbance.to_dict(), "cost": cost}

    def __eq__(self, other) -> bool:
        if not isinstance(other, Control):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None

    def __repr__(self) -> str:
        return (f"Control(n={self.n}, m={self.m}, s={self.s}, r={self.r}, "
                f"disturbance={self.disturbance.kind!r})")


_FILE_KEYS = {"x0": "x0", "U": "constraints.U", "V": "constraints.V", "b": "constraints.b",
              "R": "constraints.R", "z": "constraints.z", "state_cost": "cost.state",
              "input_cost": "cost.input", "terminal_cost": "cost.terminal",
              "covariance": "cost.covariance"}
"""File keys (relative to ``control``) of the constructor's array parameters."""


def box_constraints(*, n: int, m: int, x=None, u=None, terminal=None) -> dict:
    r"""The rows of the bounds :math:`|x_k[i]| \le x_i` and :math:`|u_k[a]| \le u_a`
    (:math:`k < N`) and :math:`|x_N[i]| \le \text{terminal}_i`, as the keyword arguments
    ``U, V, b, R, z`` of :class:`Control` (the ``[control.bounds]`` table).

    Each bound is a number (the same for every entry) or one number per entry, at least
    0; a bound not given adds no rows.  The rows are :math:`+e_i` then :math:`-e_i` for
    each entry in turn.

    Examples
    --------
    >>> rows = box_constraints(n=2, m=1, x=2, u="1/2", terminal=[1, 3])
    >>> rows["U"].astype(int).tolist(), rows["V"].astype(int).tolist()
    ([[1, 0], [-1, 0], [0, 1], [0, -1], [0, 0], [0, 0]], [[0], [0], [0], [0], [1], [-1]])
    >>> [str(x) for x in rows["b"]], [str(x) for x in rows["z"]]
    (['2', '2', '2', '2', '1/2', '1/2'], ['1', '1', '3', '3'])
    >>> Control(x0=[0, 0], **rows, disturbance=Disturbance.box(1)).s
    6
    """
    def entries(value, key: str, size: int) -> np.ndarray:
        if isinstance(value, list | tuple | np.ndarray):
            out = _vector(value, key, length=size, what=f" (one per entry, {size})")
            _nonnegative(out, key)
            return out
        x = _number(value, key)
        _nonnegative(np.array([x], dtype=object), key)
        return np.array([x] * size, dtype=object)

    out = {"U": np.zeros((0, n), dtype=object), "V": np.zeros((0, m), dtype=object),
           "b": np.zeros(0, dtype=object), "R": np.zeros((0, n), dtype=object),
           "z": np.zeros(0, dtype=object)}
    for key, size, where in (("x", n, "U"), ("u", m, "V"), ("terminal", n, "R")):
        value = {"x": x, "u": u, "terminal": terminal}[key]
        if value is None:
            continue
        bound = entries(value, key, size)
        signed = np.zeros((2 * size, size), dtype=object)
        for i in range(size):
            signed[2 * i, i], signed[2 * i + 1, i] = Fraction(1), Fraction(-1)
        signed[signed == 0] = Fraction(0)
        if where == "R":
            out["R"] = np.vstack([out["R"], signed])
            out["z"] = np.concatenate([out["z"], np.repeat(bound, 2)])
            continue
        other = np.full((2 * size, m if where == "U" else n), Fraction(0), dtype=object)
        mine, theirs = ("U", "V") if where == "U" else ("V", "U")
        out[mine] = np.vstack([out[mine], signed])
        out[theirs] = np.vstack([out[theirs], other])
        out["b"] = np.concatenate([out["b"], np.repeat(bound, 2)])
    return out


def _disturbance(tree: dict, *, nw: int) -> Disturbance:
    kind = tree.get("type")
    if kind not in DISTURBANCE_TYPES:
        raise InvalidInputError("disturbance.type",
                                expected="one of " + ", ".join(DISTURBANCE_TYPES),
                                found=repr(kind) if kind is not None else "no type")
    try:
        if kind == "polytope":
            require_keys(tree, "", required=("type", "Hw", "hw"), optional=())
            Hw = _matrix(tree["Hw"], "Hw", rows=None, cols=nw,
                         what=f" (q x n_w, n_w = {nw} disturbances of the plant)")
            out = Disturbance.polytope(Hw, tree["hw"])
        else:
            require_keys(tree, "", required=("type", "bound"), optional=())
            bound = tree["bound"]
            if kind == "box" and isinstance(bound, list):
                _vector(bound, "bound", length=nw, what=f" (n_w = {nw} disturbances)")
            out = Disturbance.box(bound) if kind == "box" else Disturbance.ball(bound)
        out.require_size(nw)
    except InvalidInputError as exc:
        raise exc.within(prefix="disturbance") from None
    return out




