r"""Sparsity invariance in finite horizon: every :math:`\mathbf Q` of the restriction maps
to a controller in :math:`\mathrm{Sparse}(\mathbf S)`.

**Claim** (Furieri, Zheng, Papachristodoulou and Kamgarpour, IEEE TCNS 2020, in this
project's parametrization; :mod:`qigraph.synthesis.invariance`).  Let :math:`T =
\mathbf S` and :math:`R_{ij} = 1` iff column :math:`i` of :math:`\mathbf S` is contained
in column :math:`j`.  For every :math:`\mathbf Q \in \mathrm{Sparse}(T)` with
:math:`\mathbf{CB}\,\mathbf Q \in \mathrm{Sparse}(R)`, the controller :math:`\mathbf L =
\mathbf Q(I + \mathbf{CB}\,\mathbf Q)^{-1}` (the paper's (map_Q_to_L)) lies in
:math:`\mathrm{Sparse}(\mathbf S)`, whatever :math:`\mathbf{CB}`.

For every case below the script, sharing nothing with qigraph but the function under
test:

1. builds :math:`R` itself (column containment) and checks the conditions of the proof:
   :math:`I \le R`, :math:`RR \le R`, :math:`TR \le \mathbf S` (boolean products);
   and that ``qigraph.synthesis.invariance.patterns`` returns the same :math:`(T, R)`;
2. computes the restriction exactly, a basis :math:`B_1, \dots, B_d` of the subspace
   :math:`\{\mathbf Q \in \mathrm{Sparse}(T) : (\mathbf{CB}\,\mathbf Q)_{ij} = 0\
   \forall (i, j) \notin R\}` (rational null space); and checks that the equalities
   qigraph's formulation hands the solver
   (``qigraph.synthesis.formulation._outside_pattern``) define the same subspace;
3. takes the generic member :math:`\mathbf Q(\alpha) = \sum_t \alpha_t B_t` with
   :math:`\alpha` symbolic (python-flint multivariate polynomials over
   :math:`\mathbb Q`), forms :math:`\mathbf L(\alpha) = \mathbf Q \sum_{d=0}^{N}
   (-\mathbf{CB}\,\mathbf Q)^d` (exact: :math:`\mathbf{CB}\,\mathbf Q` is strictly block
   lower triangular, so the series ends), checks :math:`\mathbf L(\alpha)(I +
   \mathbf{CB}\,\mathbf Q(\alpha)) = \mathbf Q(\alpha)` as polynomials, and checks that
   every entry of :math:`\mathbf L(\alpha)` outside :math:`\mathbf S` is the zero
   polynomial: the claim for *every* :math:`\mathbf Q` of the restriction, not samples.

Also: on every QI case the restriction is all of :math:`\mathrm{Sparse}(\mathbf S)`
(the finding below says why).

**Power check**: the same symbolic test with :math:`R` replaced by all ones (no
condition on :math:`\mathbf{CB}\,\mathbf Q`, i.e. :math:`\mathbf Q \in
\mathrm{Sparse}(\mathbf S)` alone) must fail on the structures that are not QI
(Definition 2, :mod:`proofs._definition`) and hold on the QI ones (Lemma 1): so the test
can fail, and the restriction is what makes it pass.

Cases: every causal structure :math:`\mathbf S` and every sequence of Markov parameters
:math:`CA^gB` (:math:`g < N`) with entries in the listed values (cancellations
included), for the listed :math:`(m, p, N)`.  :math:`\mathbf{CB}` needs no plant: any
sequence is some plant's.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np

from . import Tally, main_for
from . import _definition as D

__all__ = ["run", "column_containment", "restriction_basis", "SIZES_QUICK", "SIZES_FULL"]

SIZES_QUICK = (((1, 1, 2), (-1, 0, 1)), ((1, 1, 3), (0, 1)), ((1, 2, 2), (0, 1)),
               ((2, 1, 2), (0, 1)))
"""``((m, p, N), values of the Markov parameters' entries)`` of the CI profile."""

SIZES_FULL = SIZES_QUICK + (((1, 1, 3), (-1, 0, 1)), ((1, 1, 3), (-1, 0, 1, 2)),
                            ((1, 2, 2), (-1, 0, 1)),
                            ((2, 1, 2), (-1, 0, 1)), ((1, 1, 4), (0, 1)), ((1, 3, 2), (0, 1)),
                            ((3, 1, 2), (0, 1)))


def column_containment(S: np.ndarray) -> np.ndarray:
    r""":math:`R_{ij} = [\mathbf S_{:,i} \le \mathbf S_{:,j}]`, entry by entry."""
    cols = S.shape[1]
    return np.array([[all(S[a, j] or not S[a, i] for a in range(S.shape[0]))
                      for j in range(cols)] for i in range(cols)], dtype=bool)


def _null_space(M: list[list[Fraction]], cols: int) -> list[list[Fraction]]:
    """A basis of {x : M x = 0} (columns returned as lists), by exact elimination."""
    rows = [list(r) for r in M]
    pivots, r = [], 0
    for c in range(cols):
        pivot = next((i for i in range(r, len(rows)) if rows[i][c] != 0), None)
        if pivot is None:
            continue
        rows[r], rows[pivot] = rows[pivot], rows[r]
        lead = rows[r][c]
        rows[r] = [x / lead for x in rows[r]]
        for i in range(len(rows)):
            if i != r and rows[i][c] != 0:
                f = rows[i][c]
                rows[i] = [x - f * y for x, y in zip(rows[i], rows[r], strict=True)]
        pivots.append(c)
        r += 1
    basis = []
    for free in (c for c in range(cols) if c not in pivots):
        v = [Fraction(0)] * cols
        v[free] = Fraction(1)
        for i, c in enumerate(pivots):
            v[c] = -rows[i][free]
        basis.append(v)
    return basis


def restriction_basis(S: np.ndarray, R: np.ndarray, cb: D.Matrix):
    r"""The free entries :math:`(r_t, c_t)` of :math:`T = \mathbf S`, the equalities
    :math:`(\mathbf{CB}\,\mathbf Q)_{ij} = 0` for :math:`(i, j) \notin R` as rows over
    them, and a basis of their null space."""
    entries = [tuple(map(int, rc)) for rc in np.argwhere(S)]
    rows = []
    for i, j in itertools.product(range(len(cb)), range(S.shape[1])):
        if R[i, j]:
            continue
        row = [cb[i][r] if c == j else Fraction(0) for r, c in entries]
        if any(x != 0 for x in row):
            rows.append(row)
    return entries, rows, _null_space(rows, len(entries))


def _rank(rows: list[list[Fraction]], cols: int) -> int:
    return cols - len(_null_space(rows, cols))


def _symbolic_member(S: np.ndarray, entries, basis):
    import flint

    d = len(basis)
    names = tuple(f"a{t}" for t in range(max(d, 1)))
    ctx = flint.fmpq_mpoly_ctx.get(names, "lex")
    gens = ctx.gens()
    zero = ctx.from_dict({})
    Q = [[zero for _ in range(S.shape[1])] for _ in range(S.shape[0])]
    for t, (r, c) in enumerate(entries):
        term = zero
        for s, b in enumerate(basis):
            if b[t] != 0:
                term = term + gens[s] * flint.fmpq(b[t].numerator, b[t].denominator)
        Q[r][c] = term
    return ctx, Q


def _mul(X, Y, zero):
    return [[sum((X[i][t] * Y[t][j] for t in range(len(Y)) if not (X[i][t].is_zero()
                                                                  or Y[t][j].is_zero())),
                 zero) for j in range(len(Y[0]))] for i in range(len(X))]


def _controller(Q, cb, ctx):
    """:math:`\\mathbf L = \\mathbf Q \\sum_d (-\\mathbf{CB}\\,\\mathbf Q)^d`, and
    :math:`I + \\mathbf{CB}\\,\\mathbf Q`, as polynomial matrices."""
    import flint

    zero = ctx.from_dict({})
    CB = [[ctx.from_dict({}) + flint.fmpq(x.numerator, x.denominator) for x in row]
          for row in cb]
    M = _mul(CB, Q, zero)  # p(N+1) x p(N+1)
    size = len(M)
    neg = [[-x for x in row] for row in M]
    power = [[(zero + 1) if i == j else zero for j in range(size)] for i in range(size)]
    series = [row[:] for row in power]
    for _ in range(size):
        power = _mul(power, neg, zero)
        if all(x.is_zero() for row in power for x in row):
            break
        series = [[a + b for a, b in zip(r1, r2, strict=True)] for r1, r2 in zip(series, power,
                                                                                    strict=True)]
    L = _mul(Q, series, zero)
    X = [[((zero + 1) if i == j else zero) + M[i][j] for j in range(size)] for i in range(size)]
    return L, X


def _markov_sequences(p: int, m: int, N: int, values):
    for flat in itertools.product(values, repeat=p * m * N):
        yield [[[Fraction(flat[(g * p + c) * m + d]) for d in range(m)] for c in range(p)]
               for g in range(N)]


def _stacked_cb(markov, p: int, m: int, N: int) -> D.Matrix:
    out = [[Fraction(0)] * (m * (N + 1)) for _ in range(p * (N + 1))]
    for h, l in itertools.product(range(N + 1), repeat=2):  # noqa: E741
        if l < h:
            for c, d in itertools.product(range(p), range(m)):
                out[h * p + c][l * m + d] = markov[h - l - 1][c][d]
    return out


def _structures(m: int, p: int, N: int):
    positions = [(k * m + a, j * p + b) for k in range(N) for j in range(k + 1)
                 for a in range(m) for b in range(p)]
    for bits in itertools.product((False, True), repeat=len(positions)):
        S = np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)
        for (r, c), on in zip(positions, bits, strict=True):
            S[r, c] = on
        yield S


def run(*, quick: bool) -> object:
    from qigraph.synthesis.formulation import _outside_pattern
    from qigraph.synthesis.invariance import patterns

    tally = Tally("Sparsity invariance (finite horizon)",
                  "for T = S and R_ij = [S_:,i <= S_:,j], every Q in Sparse(T) with CB Q in "
                  "Sparse(R) gives L = Q (I + CB Q)^-1 in Sparse(S), for every CB")
    stats = dict(cases=0, structures=0, conditions=0, same_patterns=0, same_subspace=0,
                 symbolic=0, inverse=0, qi=0, qi_full=0, not_qi=0, power_caught=0,
                 power_qi_held=0, trivial=0, dims=0)
    for (m, p, N), values in (SIZES_QUICK if quick else SIZES_FULL):
        size_cases = 0
        for S in _structures(m, p, N):
            stats["structures"] += 1
            T, R = S, column_containment(S)
            Tq, Rq = patterns(S)
            stats["same_patterns"] += tally.expect(
                (Tq == T).all() and (Rq == R).all(),
                f"(m, p, N) = {(m, p, N)}: qigraph's patterns differ from column containment")
            eye = np.eye(R.shape[0], dtype=bool)
            ok = (R >= eye).all() and not (D.bool_product(R, R) & ~R).any() \
                and not (D.bool_product(T, R) & ~S).any()
            stats["conditions"] += tally.expect(ok, f"{(m, p, N)}: R not reflexive and "
                                                "transitive, or T R not within S")
            for markov in _markov_sequences(p, m, N, values):
                cb = _stacked_cb(markov, p, m, N)
                stats["cases"] += 1
                size_cases += 1
                label = f"(m, p, N) = {(m, p, N)}, S = {S.astype(int).tolist()}, CB = {cb}"
                entries, rows, basis = restriction_basis(S, R, cb)
                # qigraph's equalities: the same subspace (same rank, each of ours in its span)
                if entries:
                    rq = np.array([e[0] for e in entries])
                    cq = np.array([e[1] for e in entries])
                    cb_exact = np.array(cb, dtype=object)
                    block = _outside_pattern(R, cb_exact, rq, cq, q_start=0)
                    M = block.matrix(len(entries)).toarray()
                    theirs = [[Fraction(float(x)) for x in row] for row in M]  # exact
                    same = (_rank(theirs, len(entries)) == _rank(rows, len(entries))
                            == _rank(theirs + rows, len(entries)))
                else:
                    same = True
                stats["same_subspace"] += tally.expect(
                    same, f"{label}: qigraph's restriction equalities define another subspace")
                stats["dims"] += len(basis)
                if not basis:
                    stats["trivial"] += 1
                ctx, Q = _symbolic_member(S, entries, basis)
                L, X = _controller(Q, cb, ctx)
                zero = ctx.from_dict({})
                back = _mul(L, X, zero)
                stats["inverse"] += tally.expect(
                    all((a - b).is_zero() for r1, r2 in zip(back, Q, strict=True)
                        for a, b in zip(r1, r2, strict=True)),
                    f"{label}: L (I + CB Q) != Q")
                out = [(r, c) for r, row in enumerate(L) for c, x in enumerate(row)
                       if not S[r, c] and not x.is_zero()]
                stats["symbolic"] += tally.expect(not out, f"{label}: L outside S at {out[:3]}")
                # power check: Q in Sparse(S) alone (R all ones)
                delta = np.array([[x != 0 for x in row] for row in cb], dtype=bool)
                qi = bool(D.is_qi(S, delta))
                full = [list(v) for v in np.eye(len(entries), dtype=int).astype(object)]
                full = [[Fraction(int(x)) for x in row] for row in full]
                ctx2, Q2 = _symbolic_member(S, entries, full)
                L2, _ = _controller(Q2, cb, ctx2)
                leaks = any(not S[r, c] and not x.is_zero() for r, row in enumerate(L2)
                            for c, x in enumerate(row))
                if qi:
                    stats["qi"] += 1
                    stats["power_qi_held"] += tally.expect(
                        not leaks, f"{label}: QI, but some Q in Sparse(S) maps outside S")
                    stats["qi_full"] += tally.expect(
                        len(basis) == len(entries),
                        f"{label}: QI, yet the restriction is smaller than Sparse(S)")
                else:
                    stats["not_qi"] += 1
                    stats["power_caught"] += tally.expect(
                        leaks, f"{label}: not QI, yet no Q in Sparse(S) maps outside S")
        tally.verified.append(f"(m, p, N) = {(m, p, N)}, Markov entries in {set(values)}: "
                              f"{size_cases:,} cases")
    tally.verified += [
        f"{stats['structures']:,} structures: R reflexive and transitive and T R <= S on "
        f"all {stats['conditions']:,}; qigraph's patterns equal column containment on "
        f"{stats['same_patterns']:,}",
        f"{stats['cases']:,} (S, CB) cases: qigraph's restriction equalities define the "
        f"script's subspace on {stats['same_subspace']:,}; L(alpha) (I + CB Q(alpha)) = "
        f"Q(alpha) as polynomials on {stats['inverse']:,}; L(alpha) in Sparse(S) identically, "
        f"for every Q of the restriction, on {stats['symbolic']:,} (total dimension "
        f"{stats['dims']:,}; {stats['trivial']:,} restrictions are {{0}})",
        f"power check: with R = all ones (Q in Sparse(S) alone), L leaves S on all "
        f"{stats['power_caught']:,} of {stats['not_qi']:,} non-QI cases and stays in S on all "
        f"{stats['power_qi_held']:,} of {stats['qi']:,} QI cases (Lemma 1)"]
    tally.verified.append(
        f"for a QI structure the restriction is all of Sparse(S): on all {stats['qi_full']:,} "
        f"of {stats['qi']:,} QI cases")
    tally.findings.append(
        "for a QI structure the restriction loses nothing: if S(a,i) = 1 and (Struct(CB) S)"
        "(i,j) = 1 then (S Struct(CB) S)(a,j) = 1, so S(a,j) = 1 by QI; hence Struct(CB) S "
        "<= R and CB Q is in Sparse(R) for every Q in Sparse(S). Sparsity invariance with "
        "this (T, R) extends the QI program to every structure; qigraph still solves a QI "
        "structure plainly (the same program, without the redundant equalities)")
    return tally.done()


if __name__ == "__main__":
    main_for(run)
