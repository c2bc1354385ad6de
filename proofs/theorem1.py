r"""Theorem 1, exhaustively: every structure and every Markov pattern sequence.

**Theorem 1.** :math:`\mathcal S` is QI with respect to :math:`\mathbf{CB}` iff
:math:`S_{k,h}\Delta_gS_{h-g-1,j} \le S_{k,j}` for all :math:`k \in [1, N-1]`,
:math:`j \in [0, k-1]`, :math:`h \in [j+1, k]`, :math:`g \in [0, h-j-1]`.

What is enumerated, for each size :math:`(m, p, N)`:

* every structure: all :math:`2^{mpN(N+1)/2}` choices of the blocks
  :math:`S_{k,j} \in \{0,1\}^{m\times p}`, :math:`0 \le j \le k \le N-1`;
* every plant as far as QI can tell plants apart: QI depends on the plant only through
  :math:`\mathrm{Struct}(\mathbf{CB})`, i.e. through :math:`(\Delta_0, \dots,
  \Delta_{N-1})`, and every sequence of binary matrices is the pattern sequence of a
  plant (:func:`chain_plant`).  All :math:`2^{pm(N-1)}` sequences
  :math:`(\Delta_0, \dots, \Delta_{N-2})` are enumerated; Definition 2 is evaluated
  with :math:`\Delta_{N-1}` all zeros and all ones, and since :math:`\mathbf S
  \boldsymbol\Delta \mathbf S` is monotone in :math:`\boldsymbol\Delta` (Lemma 3),
  agreement at both ends is agreement for every :math:`\Delta_{N-1}`.

For each case the violated entries of Definition 2 (:math:`\mathbf S\boldsymbol\Delta
\mathbf S \le \mathbf S`, bit-parallel over structures, independent of the theorem's
blocks) are compared with the entries at which the printed inequalities fail: equal sets,
not just equal verdicts.  On the smaller sizes qigraph's ``check(method="theorem")`` and
``method="product"`` on plants realizing each sequence are compared with the same sets,
and the bit-parallel definition with the dense one of :mod:`proofs._definition`.
A second part enumerates small plants with entries in :math:`\{-1, 0, 1\}`
(cancellations included) and checks that their exact patterns, computed independently
and by qigraph, agree and lie in the enumerated set.
"""

from __future__ import annotations

import itertools

import numpy as np

from . import Tally, main_for
from . import _definition as D

__all__ = ["run", "chain_plant", "SIZES_QUICK", "SIZES_FULL"]

SIZES_QUICK = ((1, 1, 1), (1, 1, 2), (1, 1, 3), (1, 1, 4), (1, 1, 5), (1, 2, 2), (2, 1, 2),
               (1, 2, 3), (2, 1, 3), (2, 2, 2), (1, 3, 2), (3, 1, 2))
"""``(m, p, N)`` in quick mode."""

SIZES_FULL = SIZES_QUICK + ((1, 1, 6), (1, 2, 4), (2, 1, 4), (1, 3, 3), (3, 1, 3), (2, 3, 2),
                            (3, 2, 2), (2, 2, 3))
"""``(m, p, N)`` in the full run."""

BY_SYMMETRY = {(2, 2, 3)}
r"""Sizes run on one pattern sequence per orbit of the relabelings of inputs and outputs:
permuting inputs (rows of every :math:`S_{k,j}`, columns of every :math:`\Delta_g`) and
outputs (columns of :math:`S_{k,j}`, rows of :math:`\Delta_g`) maps Theorem 1's
inequalities and Definition 2 to themselves and the structures onto the structures, so
every structure against one sequence of an orbit covers every structure against all of
it.  (16.7 million structures x 256 sequences would be 4.3e9 cases.)"""

API_LIMIT = {True: 20_000, False: 300_000}
"""Most (structure, sequence) cases per size sent through qigraph.check, by quick."""

CHUNK = 1 << 18


def chain_plant(deltas) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""A plant whose exact pattern sequence is ``deltas`` (then zero).

    One chain of :math:`g+1` states per one of :math:`\Delta_g(c, d)`: input :math:`d`
    enters its first state, :math:`A` shifts along it, output :math:`c` reads its last.
    All entries are 0 or 1, so nothing cancels and :math:`CA^tB(c,d)` counts the
    chains of :math:`t+1` states from :math:`d` to :math:`c`.  (An isolated extra state
    keeps :math:`n \ge 1`.)
    """
    deltas = np.asarray(deltas, dtype=bool)
    count, p, m = deltas.shape
    chains = [(g, c, d) for g in range(count) for c in range(p) for d in range(m)
              if deltas[g, c, d]]
    n = sum(g + 1 for g, _, _ in chains) + 1
    A = np.zeros((n, n), dtype=np.int64)
    B = np.zeros((n, m), dtype=np.int64)
    C = np.zeros((p, n), dtype=np.int64)
    start = 1
    for g, c, d in chains:
        B[start, d] = 1
        for t in range(g):
            A[start + t + 1, start + t] = 1
        C[c, start + g] = 1
        start += g + 1
    return A, B, C


class _Layout:
    """Bit layout of a structure index: row ``r = k m + a`` holds bits ``c = j p + b``,
    ``j <= k``, at offset ``offset[r]`` of the index."""

    def __init__(self, m: int, p: int, N: int):
        self.m, self.p, self.N = m, p, N
        self.offset, self.width = [], []
        bit = 0
        for k in range(N):
            for _ in range(m):
                self.offset.append(bit)
                self.width.append((k + 1) * p)
                bit += (k + 1) * p
        self.bits = bit

    def rows(self, s: np.ndarray) -> list[np.ndarray]:
        return [(s >> o) & ((1 << w) - 1) for o, w in zip(self.offset, self.width, strict=True)]

    def dense(self, s: int) -> np.ndarray:
        """The stacked bool matrix of structure ``s``."""
        m, p, N = self.m, self.p, self.N
        S = np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)
        for r, (o, w) in enumerate(zip(self.offset, self.width, strict=True)):
            for c in range(w):
                S[r, c] = (s >> (o + c)) & 1
        return S


def _definition_bits(rows: list[np.ndarray], delta: np.ndarray, N: int, m: int, p: int
                     ) -> list[np.ndarray]:
    r"""Violated entries of :math:`\mathbf S\boldsymbol\Delta\mathbf S \le \mathbf S`, one
    bit mask per stacked row; ``delta`` is the full stacked :math:`\boldsymbol\Delta`."""
    zero = np.zeros_like(rows[0])
    M = m * N  # rows of S beyond M (block N) are zero
    phi = []  # row i of Delta S
    for i in range(p * (N + 1)):
        acc = zero
        for l in np.flatnonzero(delta[i, :M]):  # noqa: E741
            acc = acc | rows[l]
        phi.append(acc)
    out = []
    for r in range(M):
        reach = zero
        for i in range(p * N):
            if phi[i] is zero:
                continue
            reach = reach | (phi[i] & (0 - ((rows[r] >> i) & 1)))
        out.append(reach & ~rows[r])
    return out


def _tables(deltas: np.ndarray, m: int, p: int) -> list[np.ndarray]:
    r"""For each :math:`g`, the bits of :math:`X\Delta_gY` for all blocks ``X, Y``,
    indexed by ``x << mp | y`` (bit ``a p + b`` is entry ``(a, b)``)."""
    X = D.all_binary(m, p)
    weights = 1 << np.arange(m * p, dtype=np.int64)
    out = []
    for delta in deltas:
        XD = D.bool_product(X, delta)  # (2^mp, m, m)
        prod = D.bool_product(XD[:, None], X[None, :])  # (2^mp, 2^mp, m, p)
        out.append((prod.reshape(-1, m * p) * weights).sum(axis=1).astype(np.uint32))
    return out


def _instances(N: int):
    return [(k, h, g, j) for k in range(1, N) for j in range(k) for h in range(j + 1, k + 1)
            for g in range(h - j)]


def _theorem_bits(rows, tables, N: int, m: int, p: int, *, g_max: int | None = None
                  ) -> list[np.ndarray]:
    """Entries at which the printed inequalities of Theorem 1 fail, as row bit masks
    (only the instances with ``g < g_max`` when given: a deliberately weakened test)."""
    pmask = (1 << p) - 1
    block = {}
    for k in range(N):
        for j in range(k + 1):
            acc = np.zeros_like(rows[0])
            for a in range(m):
                acc = acc | (((rows[k * m + a] >> (j * p)) & pmask) << (a * p))
            block[k, j] = acc
    out = [np.zeros_like(rows[0]) for _ in range(m * N)]
    for k, h, g, j in _instances(N):
        if g_max is not None and g >= g_max:
            continue
        x, y, z = block[k, h], block[h - g - 1, j], block[k, j]
        fail = tables[g][(x << (m * p)) | y] & ~z
        for a in range(m):
            out[k * m + a] |= ((fail >> (a * p)) & pmask) << (j * p)
    return out


def _sequences(m: int, p: int, count: int):
    """Every sequence of ``count`` binary ``p x m`` matrices."""
    single = D.all_binary(p, m)
    for idx in itertools.product(range(len(single)), repeat=count):
        yield np.array([single[i] for i in idx], dtype=bool).reshape(count, p, m)


def _orbits(seqs: list[np.ndarray], m: int, p: int) -> tuple[list[np.ndarray], list[int]]:
    """One representative per orbit under relabeling inputs and outputs, with the orbit
    sizes (they add up to ``len(seqs)``)."""
    perms = [(list(a), list(b)) for a in itertools.permutations(range(m))
             for b in itertools.permutations(range(p))]
    orbit: dict[bytes, list] = {}
    for seq in seqs:
        images = {seq[:, b][:, :, a].tobytes() for a, b in perms}
        key = min(images)
        orbit.setdefault(key, [seq, 0])[1] += 1
    return [v[0] for v in orbit.values()], [v[1] for v in orbit.values()]


def _exhaustive(m: int, p: int, N: int, tally: Tally, *, api_limit: int,
                symmetric: bool = False) -> dict:
    lay = _Layout(m, p, N)
    structures = 1 << lay.bits
    seqs = list(_sequences(m, p, N - 1))
    weights = [1] * len(seqs)
    if symmetric:
        seqs, weights = _orbits(seqs, m, p)
    full, empty = np.ones((1, p, m), bool), np.zeros((1, p, m), bool)
    stats = {"cases": 0, "checked": 0, "qi": 0, "api": 0, "mismatch": 0, "weak": 0}
    per_case = len(_instances(N))
    for lo in range(0, structures, CHUNK):
        s = np.arange(lo, min(structures, lo + CHUNK), dtype=np.uint32)
        rows = lay.rows(s)
        for seq, weight in zip(seqs, weights, strict=True):
            tables = _tables(seq, m, p)
            theorem = _theorem_bits(rows, tables, N, m, p)
            verdicts = []
            for last in (empty, full):
                delta = D.stacked_delta(np.concatenate([seq, last]), N)
                definition = _definition_bits(rows, delta, N, m, p)
                same = np.ones(len(s), dtype=bool)
                for t, d in zip(theorem, definition, strict=True):
                    same &= t == d
                bad = int((~same).sum())
                if bad:
                    stats["mismatch"] += bad
                    first = int(s[np.flatnonzero(~same)[0]])
                    tally.expect(False, f"(m, p, N) = {(m, p, N)}: structure {first} with "
                                 f"Delta = {seq.astype(int).tolist()} : theorem and "
                                 "definition violate different entries")
                verdicts.append(definition)
            qi = np.ones(len(s), dtype=bool)
            for d in verdicts[1]:
                qi &= d == 0
            if N >= 3 and not symmetric:  # power check: drop every instance with g >= 1
                weak = np.ones(len(s), dtype=bool)
                for t in _theorem_bits(rows, tables, N, m, p, g_max=1):
                    weak &= t == 0
                stats["weak"] += int((weak != qi).sum()) * weight
            stats["cases"] += len(s) * weight
            stats["checked"] += len(s)
            stats["qi"] += int(qi.sum()) * weight
    stats["instances"] = per_case
    stats["structures"], stats["sequences"] = structures, sum(weights)
    stats["orbits"] = len(seqs) if symmetric else 0
    if structures * len(seqs) <= api_limit:
        _against_api(lay, seqs, tally, stats)
    return stats


def _against_api(lay: _Layout, seqs, tally: Tally, stats: dict) -> None:
    """qigraph's theorem and product methods, and the dense definition, on every case."""
    import qigraph as qg

    m, p, N = lay.m, lay.p, lay.N
    dense = [lay.dense(s) for s in range(1 << lay.bits)]
    structures = [qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=p)
                  for S in dense]
    rows = lay.rows(np.arange(1 << lay.bits, dtype=np.uint32))
    for seq in seqs:
        full = np.concatenate([seq, np.ones((1, p, m), bool)])
        A, B, C = chain_plant(full)
        plant = qg.Plant(A, B, C)
        mine = D.markov_patterns(A, B, C, N + 1)
        theirs = plant.markov_patterns(N + 1)
        tally.expect(all((x == full[g]).all() for g, x in enumerate(mine[:N]))
                     and not mine[N].any(), f"chain plant of {full.tolist()} is wrong")
        tally.expect(all((x == y).all() for x, y in zip(mine, theirs, strict=True)),
                     "qigraph's exact Markov patterns differ from the independent ones")
        delta = D.stacked_delta(full, N)
        cb = D.stacked_cb(A, B, C, N)
        tally.expect((delta == np.array([[x != 0 for x in r] for r in cb])).all(),
                     "stacked_delta differs from Struct(CB)")
        bits = _definition_bits(rows, delta, N, m, p)
        unpacked = np.zeros((len(dense), *dense[0].shape), dtype=bool)
        for r, mask in enumerate(bits):
            for c in range(p * N):
                unpacked[:, r, c] = (mask >> c) & 1
        tally.expect((unpacked == D.violated(np.array(dense), delta)).all(),
                     f"bit-parallel and dense definitions differ at (m, p, N) = {(m, p, N)}")
        for S, st in zip(dense, structures, strict=True):
            expected = {tuple(map(int, e)) for e in np.argwhere(D.violated(S, delta))}
            for method in ("theorem", "product"):
                report = qg.check(plant, st, method=method, max_violations=None)
                got = {(v.k * m + v.a, v.j * p + v.b) for v in report.violations}
                if not tally.expect(got == expected and report.qi == (not expected),
                                    f"qg.check({method}) differs from Definition 2 at "
                                    f"(m, p, N) = {(m, p, N)}, Delta = {full.tolist()}, "
                                    f"S = {S.astype(int).tolist()}"):
                    return
            stats["api"] += 1


def _plants(tally: Tally, sizes) -> list[str]:
    """Every plant with entries in {-1, 0, 1} of the given ``(n, m, p)``: exact patterns,
    independent vs qigraph, and how many distinct sequences and cancellations occur."""
    import qigraph as qg

    lines = []
    for n, m, p in sizes:
        N = n + 2
        shapes = [(n, n), (n, m), (p, n)]
        sizes_ = [a * b for a, b in shapes]
        values = np.array(list(itertools.product((-1, 0, 1), repeat=sum(sizes_))),
                          dtype=np.int64)
        cuts = np.cumsum([0] + sizes_)
        A, B, C = (values[:, cuts[i]:cuts[i + 1]].reshape(-1, *shapes[i]) for i in range(3))
        exact = D.batched_markov_patterns(A, B, C, N)
        walks = D.batched_markov_patterns(np.abs(A), np.abs(B), np.abs(C), N)
        cancel = int((exact != walks).any(axis=(1, 2, 3)).sum())
        distinct = len({e.tobytes() for e in exact})
        agree = 0
        for i in range(len(values)):
            plant = qg.Plant(A[i], B[i], C[i])
            agree += all((x == y).all() for x, y in
                         zip(plant.markov_patterns(N), exact[i], strict=True))
        tally.expect(agree == len(values), f"(n, m, p) = {(n, m, p)}: qigraph's exact "
                     f"patterns differ from the independent ones on {len(values) - agree}")
        lines.append(f"{len(values)} plants (n, m, p) = {(n, m, p)}, entries in {{-1, 0, 1}}: "
                     f"patterns Delta_0..Delta_{N - 1} exact two ways, all agree; "
                     f"{distinct} distinct sequences, {cancel} plants with a cancellation "
                     "(exact pattern below the walk pattern)")
    return lines


def _deltas(N: int) -> str:
    return {1: "no Delta enters", 2: "Delta_0"}.get(N, f"Delta_0..Delta_{N - 2}")


def _plural(count: int, one: str, many: str) -> str:
    return f"{count} {one if count == 1 else many}"


def run(*, quick: bool) -> object:
    tally = Tally(
        "Theorem 1",
        "Sparse(S) is QI w.r.t. CB iff S_{k,h} Delta_g S_{h-g-1,j} <= S_{k,j} for all "
        "k in [1,N-1], j in [0,k-1], h in [j+1,k], g in [0,h-j-1]")
    total = weak = 0
    for m, p, N in (SIZES_QUICK if quick else SIZES_FULL):
        st = _exhaustive(m, p, N, tally, api_limit=API_LIMIT[quick],
                         symmetric=(m, p, N) in BY_SYMMETRY)
        total += st["cases"]
        weak += st["weak"]
        if (m, p, N) == (2, 2, 2):  # the symmetry reduction, checked where both are cheap
            sym = _exhaustive(m, p, N, tally, api_limit=0, symmetric=True)
            tally.expect((sym["cases"], sym["qi"]) == (st["cases"], st["qi"]),
                         "the symmetry reduction changes the counts at (2, 2, 2)")
        expected_instances = sum((k - j) * (k - j + 1) // 2 for k in range(1, N)
                                 for j in range(k))
        tally.expect(st["instances"] == expected_instances, "instance count formula")
        api = (f"; all {st['api']} also through qg.check theorem+product and the dense "
               "definition" if st["api"] else "")
        if st["orbits"]:
            api += (f"; by symmetry: {st['checked']} cases run (one sequence per orbit of "
                    f"input/output relabelings, {st['orbits']} orbits)")
        tally.verified.append(
            f"(m, p, N) = ({m}, {p}, {N}): {st['structures']} structures x "
            f"{st['sequences']} sequences ({_deltas(N)}) = {st['cases']} cases, "
            f"{_plural(st['instances'], 'inequality', 'inequalities')} each, {st['qi']} QI; "
            f"violated entries identical in every case{api}")
    tally.verified.append(f"{total} (structure, pattern sequence) cases in all, "
                          "each with Delta_{N-1} at both extremes; the symmetry reduction "
                          "reproduces the case and QI counts of (2, 2, 2) exactly")
    tally.expect(weak > 0, "the enumeration cannot tell Theorem 1 from its g = 0 part")
    tally.verified.append(f"power check: Theorem 1 without its instances g >= 1 gets the "
                          f"verdict wrong on {weak} of the N >= 3 cases")
    tally.verified += _plants(tally, ((1, 1, 1), (2, 1, 1), (1, 2, 2)) if quick else
                              ((1, 1, 1), (2, 1, 1), (1, 2, 2), (2, 1, 2), (2, 2, 1),
                               ))
    tally.findings.append(
        "none: the printed inequalities fail at exactly the entries where Definition 2 "
        "fails; only Delta_0..Delta_{N-2} matter (Delta_{N-1} meets the zero last block "
        "column of S)")
    tally.findings.append(
        f"instances per horizon: sum_(k,j) (k-j)(k-j+1)/2 = "
        f"{[len(_instances(N)) for N in range(1, 7)]} for N = 1..6")
    return tally.done()


if __name__ == "__main__":
    main_for(run)
