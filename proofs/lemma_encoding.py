r"""Lemma 4: the sensing-and-communication structure is :math:`S_{k,j} = Z^{\min(\mathcal
D(Z), k-j)} S`.

**Lemma 4** (``le:sparsity constraints``).  With sensing topology :math:`S \in
\{0,1\}^{m\times p}` and communication topology :math:`Z \in \{0,1\}^{m\times m}`,
:math:`Z \ge I` (controllers remember), the information structure in which every
controller passes on everything it has measured or received is encoded by
:math:`S_{k,j} = Z^{\min(\mathcal D(Z), k-j)}S`.

Checked against the structure *as the text describes it*, simulated: at time
:math:`k` controller :math:`a` knows what it measures now (:math:`S`) and everything
known at time :math:`k-1` by the controllers it hears (:math:`Z(a, i) = 1`, itself
included).  For every :math:`S`, every :math:`Z \ge I` and every horizon up to
:math:`N_{max}`, every block of the simulation is compared with
:math:`Z^{\min(D, k-j)}S` for three readings of the diameter :math:`D`: the least
:math:`r` with :math:`Z^r = Z^{r+1}` (the paper's commented-out formal definition), the
longest shortest path counted in edges (breadth-first search, written here), and
Definition 3 read literally (the number of *nodes* of that path, one more), and with
qigraph's :func:`qigraph.sensing_communication` and
:func:`qigraph.communication_diameter`.  Also checked: the growing-powers facts the
proof uses, :math:`Z^rX \le Z^{r+1}X` and :math:`Z^sX = Z^{s+1}X` for
:math:`s \ge \mathcal D(Z)`.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from . import Tally, main_for
from . import _definition as D

__all__ = ["run", "communication_topologies", "simulate", "diameter_by_powers",
           "diameter_by_paths"]

SIZES_QUICK = ((1, 1), (1, 2), (2, 1), (2, 2), (2, 3), (3, 1), (3, 2))
SIZES_FULL = SIZES_QUICK + ((1, 3), (3, 3), (4, 1))


def communication_topologies(m: int) -> np.ndarray:
    """Every :math:`Z \\in \\{0,1\\}^{m\\times m}` with :math:`Z \\ge I`: ``2**(m(m-1))``."""
    Z = D.all_binary(m, m)
    return Z[np.all(np.diagonal(Z, axis1=1, axis2=2), axis=1)]


def simulate(S: np.ndarray, Z: np.ndarray, horizon: int) -> np.ndarray:
    """Who knows what, by propagation: ``K[k, a, j, b]`` for ``0 <= j <= k < horizon``.

    ``S`` may be batched ``(..., m, p)``; ``Z`` is ``(m, m)``.
    """
    S = np.asarray(S, dtype=bool)
    *lead, m, p = S.shape
    K = np.zeros((horizon, *lead, m, horizon, p), dtype=bool)
    for k in range(horizon):
        if k:
            for a in range(m):  # everything the controllers a hears knew at k - 1
                heard = np.flatnonzero(Z[a])
                K[k, ..., a, :, :] = K[k - 1][..., heard, :, :].any(axis=-3)
        K[k, ..., :, k, :] |= S  # what a measures now
    return K


def diameter_by_powers(Z: np.ndarray) -> int:
    """Least ``r`` with ``Z^r = Z^(r+1)``."""
    r = 0
    while not np.array_equal(D.bool_power(Z, r), D.bool_power(Z, r + 1)):
        r += 1
    return r


def diameter_by_paths(Z: np.ndarray) -> int:
    """Longest shortest path, in edges, over connected pairs (edge ``i -> a`` iff
    ``Z[a, i]``), by breadth-first search."""
    m = len(Z)
    longest = 0
    for source in range(m):
        dist = {source: 0}
        queue = deque([source])
        while queue:
            i = queue.popleft()
            for a in np.flatnonzero(Z[:, i]):
                if int(a) not in dist:
                    dist[int(a)] = dist[i] + 1
                    queue.append(int(a))
        longest = max(longest, *dist.values())
    return longest


def run(*, quick: bool) -> object:
    import qigraph as qg

    tally = Tally(
        "Lemma 4 (the (S, Z) encoding)",
        "S_{k,j} = Z^min(D(Z), k-j) S encodes sensing S with communication Z >= I, every "
        "controller propagating all it knows")
    total_blocks = 0
    for m, p in (SIZES_QUICK if quick else SIZES_FULL):
        Ss = D.all_binary(m, p)
        Zs = communication_topologies(m)
        N = m + 2  # beyond every diameter (D <= m - 1)
        pairs = blocks = api = 0
        for Z in Zs:
            d_pow, d_path = diameter_by_powers(Z), diameter_by_paths(Z)
            tally.expect(d_pow == d_path == qg.communication_diameter(Z),
                         f"diameters differ for Z = {Z.astype(int).tolist()}: powers "
                         f"{d_pow}, paths {d_path}, qigraph {qg.communication_diameter(Z)}")
            K = simulate(Ss, Z, N)  # (N, |S|, m, N, p)
            for reading in (d_pow, d_pow + 1):  # formal definition, Definition 3 literally
                for k in range(N):
                    for j in range(k + 1):
                        formula = D.bool_product(D.bool_power(Z, min(reading, k - j)), Ss)
                        ok = (K[k, :, :, j, :] == formula).all(axis=(1, 2))
                        tally.expect(ok.all(), f"Lemma 4 fails at Z = {Z.astype(int).tolist()}"
                                     f", D = {reading}, (k, j) = {(k, j)}")
                        blocks += len(Ss) if reading == d_pow else 0
            for r in range(N):
                lo = D.bool_product(D.bool_power(Z, r), Ss)
                hi = D.bool_product(D.bool_power(Z, r + 1), Ss)
                tally.expect(not (lo & ~hi).any(), "Z^r X <= Z^(r+1) X fails")
                if r >= d_pow:
                    tally.expect((lo == hi).all(), "Z^s X = Z^(s+1) X fails for s >= D")
            for i, S in enumerate(Ss):
                st = qg.sensing_communication(S, Z, horizon=N)
                same = all((st.block(k, j) == K[k, i, :, j, :]).all()
                           for k in range(N) for j in range(k + 1))
                tally.expect(same, f"qg.sensing_communication differs from the simulation at"
                             f" S = {S.astype(int).tolist()}, Z = {Z.astype(int).tolist()}")
                api += 1
            pairs += len(Ss)
        total_blocks += blocks
        tally.verified.append(
            f"(m, p) = ({m}, {p}): {len(Ss)} S x {len(Zs)} Z >= I = {pairs} pairs, horizon "
            f"{N} (and every shorter one, its prefix): {blocks} blocks S_kj simulated = "
            f"Z^min(D, k-j) S for D from powers, from paths and D + 1; {api} structures "
            "equal qg.sensing_communication")
    tally.verified.append(f"{total_blocks} blocks in all; growing powers Z^r X <= Z^(r+1) X "
                          "and Z^s X = Z^(s+1) X (s >= D) on every (S, Z, r < horizon)")
    tally.findings.append(
        "Definition 3's wording (the number of nodes of the longest shortest path) gives D + "
        "1, not the D of the formal definition in the source; the encoding is the same for "
        "any value >= D, so the lemma holds under either reading")
    tally.findings.append(
        "the proof's 'Z >= I_n' should read Z >= I_m (Z is m x m)")
    return tally.done()


if __name__ == "__main__":
    main_for(run)
