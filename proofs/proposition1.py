r"""Proposition 1 (with Lemmas 1 and 2): Problem 2 is convex iff :math:`\mathcal S` is QI.

**Proposition 1.** Problem 2 is a convex program equivalent to Problem 1 iff
:math:`\mathcal S` is QI with respect to :math:`\mathbf{CB}`; through Lemmas 1 and 2,
iff the set :math:`h(\mathcal S, \mathbf{CB})` of achievable disturbance-feedback gains
is convex, iff it equals :math:`\mathcal S`.  Here :math:`h(X, Y) = -X(I - YX)^{-1}`,
:math:`\mathbf Q = -h(\mathbf L, \mathbf{CB}) = \mathbf L(I - \mathbf{CB}\,\mathbf L)^{-1}`
and :math:`\mathbf L = h(-\mathbf Q, \mathbf{CB}) = \mathbf Q(I + \mathbf{CB}\,\mathbf
Q)^{-1}`, all in exact rational arithmetic.

For every case (below) Definition 2 decides QI (:mod:`proofs._definition`), then:

* **not QI**: from a violated entry :math:`(r, c)` with :math:`\mathbf S(r,i) = 1`,
  :math:`\mathbf{CB}(i,l) \ne 0`, :math:`\mathbf S(l,c) = 1`, the controllers
  :math:`\mathbf L_1 = E_{r,i}` and :math:`\mathbf L_2 = E_{l,c}` lie in
  :math:`\mathcal S`, but the midpoint of their Youla parameters maps back to a
  controller nonzero at :math:`(r, c)`, outside :math:`\mathcal S` (exactly
  :math:`-\mathbf{CB}(i,l)/4` there): :math:`h(\mathcal S, \mathbf{CB})` is not convex.
  Also :math:`\mathbf Q(\mathbf L_1 + \mathbf L_2) \notin \mathcal S`:
  :math:`h(\mathcal S, \mathbf{CB}) \ne \mathcal S`.  The same is tried with random
  dense :math:`\mathbf L_1, \mathbf L_2 \in \mathcal S` (reported, not required);
* **QI**: for random :math:`\mathbf L_1, \mathbf L_2 \in \mathcal S` the parameters
  :math:`\mathbf Q_i` lie in :math:`\mathcal S`, and every convex combination tried maps
  back into :math:`\mathcal S` and round-trips exactly; random :math:`\mathbf Q \in
  \mathcal S` map to controllers in :math:`\mathcal S` (:math:`h(\mathcal S) =
  \mathcal S`).

Cases: every structure and every pattern sequence (realized by
:func:`proofs.theorem1.chain_plant`) of the listed sizes, plus Example 1, Example 1
with one more fact forgotten, and Corollary 1's horizon counterexample at
:math:`N = 2` (QI) and :math:`N = 3` (not QI).
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np

from . import Tally, main_for
from . import _definition as D
from .example1 import PRINTED
from .example1 import A as EA
from .example1 import B as EB
from .example1 import C as EC
from .theorem1 import chain_plant

__all__ = ["run", "youla", "controller", "SEED"]

SIZES_QUICK = ((1, 1, 2), (1, 1, 3), (1, 2, 2), (2, 1, 2))
SIZES_FULL = SIZES_QUICK + ((1, 1, 4), (1, 3, 2), (3, 1, 2))
SEED = 20260
"""Seed of the random members of Sparse(S) (``numpy.random.default_rng``)."""

THETAS = (Fraction(1, 4), Fraction(1, 2), Fraction(3, 4))

STATS = ("qi", "not_qi", "witness", "random_out", "random_explained", "combinations",
         "nilpotent", "literal")


def _h(X: D.Matrix, Y: D.Matrix) -> D.Matrix:
    """The closed-loop map :math:`h(X, Y) = -X(I - YX)^{-1}` (Definition 1)."""
    YX = D.matmul(Y, X)
    inner = D.combine((Fraction(1), D.identity(len(YX))), (Fraction(-1), YX))
    return D.combine((Fraction(-1), D.matmul(X, D.inverse(inner))))


def youla(L: D.Matrix, cb: D.Matrix) -> D.Matrix:
    r""":math:`\mathbf Q = -h(\mathbf L, \mathbf{CB}) = \mathbf L(I - \mathbf{CB}\,\mathbf L)^{-1}`."""
    return D.combine((Fraction(-1), _h(L, cb)))


def controller(Q: D.Matrix, cb: D.Matrix) -> D.Matrix:
    r""":math:`\mathbf L = h(-\mathbf Q, \mathbf{CB}) = \mathbf Q(I + \mathbf{CB}\,\mathbf Q)^{-1}`."""
    return _h(D.combine((Fraction(-1), Q)), cb)


def _single(shape, r: int, c: int) -> D.Matrix:
    out = [[Fraction(0)] * shape[1] for _ in range(shape[0])]
    out[r][c] = Fraction(1)
    return out


def _member(S: np.ndarray, rng: np.random.Generator) -> D.Matrix:
    """A random element of Sparse(S), nonzero exactly on S."""
    out = []
    for row in S:
        out.append([Fraction(int(rng.choice([-1, 1]) * rng.integers(1, 1000)),
                            int(rng.integers(1, 10))) if s else Fraction(0) for s in row])
    return out


def _nilpotent(L: D.Matrix, cb: D.Matrix) -> bool:
    r""":math:`(\mathbf{CB}\,\mathbf L)^{N+1} = 0` (``N + 1`` block rows)."""
    M = D.matmul(cb, L)
    P = M
    for _ in range(len(cb) - 1):
        P = D.matmul(P, M)
    return not any(x != 0 for row in P for x in row)


def _case(S: np.ndarray, cb: D.Matrix, rng, stats: dict, tally: Tally, label: str) -> None:
    pattern = np.array([[x != 0 for x in row] for row in cb], dtype=bool)
    bad = D.violated(S, pattern)
    if bad.any():
        stats["not_qi"] += 1
        r, c = map(int, np.argwhere(bad)[0])
        i, l = next((i, l) for i, l in itertools.product(range(len(cb)), range(len(cb[0])))  # noqa: E741
                    if S[r, i] and pattern[i, l] and S[l, c])
        L1, L2 = _single(S.shape, r, i), _single(S.shape, l, c)
        product = D.matmul(D.matmul(L1, cb), L2)  # Definition 2 itself, not its binary form
        tally.expect(D.outside(product, S) == [(r, c)] and product[r][c] == cb[i][l],
                     f"{label}: E_ri CB E_lc is not CB(i,l) E_rc outside Sparse(S)")
        stats["literal"] += 1
        Q1, Q2 = youla(L1, cb), youla(L2, cb)
        tally.expect(controller(Q1, cb) == L1 and controller(Q2, cb) == L2,
                     f"{label}: the maps L -> Q -> L do not round-trip")
        mid = controller(D.combine((Fraction(1, 2), Q1), (Fraction(1, 2), Q2)), cb)
        out = D.outside(mid, S)
        tally.expect((r, c) in out and mid[r][c] == -cb[i][l] / 4,
                     f"{label}: the midpoint of the witnesses' Youla parameters maps back "
                     f"inside Sparse(S) (outside at {out})")
        tally.expect(bool(D.outside(youla(D.combine((1, L1), (1, L2)), cb), S)),
                     f"{label}: Q(L1 + L2) lies in Sparse(S) although S is not QI")
        stats["witness"] += 1
        L1, L2 = _member(S, rng), _member(S, rng)
        mid = controller(D.combine((Fraction(1, 2), youla(L1, cb)),
                                   (Fraction(1, 2), youla(L2, cb))), cb)
        if D.outside(mid, S):
            stats["random_out"] += 1
        else:  # explained when the pair's difference carries no signal to a violated entry
            diff = D.combine((1, L1), (-1, L2))
            excess = D.matmul(D.matmul(diff, cb), diff)
            stats["random_explained"] += all(excess[a][b] == 0 for a, b in np.argwhere(bad))
    else:
        stats["qi"] += 1
        L1, L2 = _member(S, rng), _member(S, rng)
        tally.expect(not D.outside(D.matmul(D.matmul(L1, cb), L2), S),
                     f"{label}: QI by the binary form, but L1 CB L2 leaves Sparse(S)")
        stats["literal"] += 1
        tally.expect(_nilpotent(L1, cb), f"{label}: CB L is not nilpotent")
        stats["nilpotent"] += 1
        Q1, Q2 = youla(L1, cb), youla(L2, cb)
        tally.expect(not D.outside(Q1, S) and not D.outside(Q2, S),
                     f"{label}: QI but Q(L) leaves Sparse(S)")
        for theta in THETAS:
            Q = D.combine((theta, Q1), (1 - theta, Q2))
            L = controller(Q, cb)
            tally.expect(not D.outside(L, S) and youla(L, cb) == Q,
                         f"{label}: QI but a convex combination maps outside Sparse(S)")
            stats["combinations"] += 1
        Q = _member(S, rng)
        tally.expect(not D.outside(controller(Q, cb), S),
                     f"{label}: QI but L(Q) leaves Sparse(S) for Q in Sparse(S)")


def _layout_structures(m: int, p: int, N: int):
    """Every stacked structure of the size (all blocks S_kj, j <= k <= N-1)."""
    slots = [(k * m + a, j * p + b) for k in range(N) for a in range(m)
             for j in range(k + 1) for b in range(p)]
    for bits in itertools.product((False, True), repeat=len(slots)):
        S = np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)
        for (r, c), bit in zip(slots, bits, strict=True):
            S[r, c] = bit
        yield S


def run(*, quick: bool) -> object:
    tally = Tally(
        "Proposition 1 (with Lemmas 1, 2)",
        "Problem 2 is convex and equivalent to Problem 1 iff Sparse(S) is QI w.r.t. CB, "
        "i.e. iff h(S, CB) is convex iff h(S, CB) = S")
    rng = np.random.default_rng(SEED)
    for m, p, N in (SIZES_QUICK if quick else SIZES_FULL):
        stats = dict.fromkeys(STATS, 0)
        singles = D.all_binary(p, m)
        for idx in itertools.product(range(len(singles)), repeat=N - 1):
            seq = np.array([singles[t] for t in idx] + [np.zeros((p, m), bool)])
            A, B, C = chain_plant(seq)
            cb = D.stacked_cb(A, B, C, N)
            for S in _layout_structures(m, p, N):
                _case(S, cb, rng, stats, tally, f"(m, p, N) = {(m, p, N)}")
        tally.verified.append(_line(f"(m, p, N) = ({m}, {p}, {N}), every structure x every "
                                    f"sequence Delta_0..Delta_{N - 2}", stats))
    stats = dict.fromkeys(STATS, 0)
    named = []
    ex = D.stacked_s(PRINTED, 3, 2, 3)
    named.append(("Example 1", ex, D.stacked_cb(EA, EB, EC, 3), True))
    broken = ex.copy()
    broken[2 * 2 + 0, 0 * 3 + 2] = False  # u^1 at time 2 no longer knows y_0^3
    named.append(("Example 1 with y_0^3 forgotten by u^1 at time 2", broken,
                  D.stacked_cb(EA, EB, EC, 3), False))
    I2 = np.eye(2, dtype=int)
    for N, qi in ((2, True), (3, False)):
        S = D.stacked_s({(k, j): np.eye(2, dtype=bool) for k in range(N) for j in range(k + 1)},
                        N, 2, 2)
        named.append((f"Corollary 1's counterexample, N = {N}", S,
                      D.stacked_cb([[0, 0], [1, 0]], I2, I2, N), qi))
    for label, S, cb, qi in named:
        before = stats["qi"]
        _case(S, cb, rng, stats, tally, label)
        tally.expect((stats["qi"] > before) == qi, f"{label}: QI verdict {not qi}")
    tally.verified.append(_line("named cases (" + "; ".join(x[0] for x in named) + ")",
                                stats))
    tally.verified.append(f"random members of Sparse(S): numpy default_rng(seed={SEED})")
    tally.findings.append(
        "none: on every non-QI case the single-entry witnesses of Definition 2 exhibit "
        "non-convexity exactly (midpoint entry -CB(i,l)/4 outside S), and on every QI case "
        "the combinations tried stay in Sparse(S)")
    tally.findings.append(
        "the power series behind Lemma 2 is finite because CB L (and so L CB) is "
        "nilpotent, (CB L)^(N+1) = 0 (checked on every random L of a QI case), being "
        "strictly block lower triangular; the paper's stated reason, 'the diagonal of LCB "
        "is null', does not by itself give convergence, the triangularity behind it does")
    tally.findings.append(
        "a cross-reference slip: after Proposition 1 the text says h(S, CB), when convex, "
        "equals S 'by Lemma 2' (le:1, equal iff QI); that step is Lemma 1 (le:2, convex "
        "iff equal)")
    return tally.done()


def _line(label: str, stats: dict) -> str:
    others = stats["not_qi"] - stats["random_out"]
    random = (f"random dense L1, L2 also gave a midpoint outside S on {stats['random_out']} of "
              "them" + (f" (on the other {others}, {stats['random_explained']} explained: "
                        "(L1 - L2) CB (L1 - L2), the midpoint's excess to first order, is zero "
                        "at every violated entry)" if others else ""))
    return (f"{label}: {stats['qi'] + stats['not_qi']} cases; Definition 2 literally, in "
            f"exact products, on all {stats['literal']} (E_ri CB E_lc = CB(i,l) E_rc outside "
            "S where the binary form says not QI, L1 CB L2 inside S for the random pair "
            f"where it says QI); {stats['not_qi']} not QI, each "
            f"with an exact non-convexity witness ({stats['witness']}); {random}; {stats['qi']} "
            f"QI, {stats['combinations']} convex combinations of random Youla parameters all "
            f"mapped back into Sparse(S) and round-tripped; (CB L)^(N+1) = 0 on "
            f"{stats['nilpotent']} random L")


if __name__ == "__main__":
    main_for(run)
