r"""The time-expanded graph of a plant and an information structure (networkx).

Nodes are ``("y", b, j)``, output :math:`b` at time :math:`j`, and ``("u", a, k)``,
input :math:`a` at time :math:`k`, for times :math:`0, \dots, N-1`.  Edges:

* information edges ``("y", b, j) -> ("u", a, k)`` where :math:`S_{k,j}(a,b) = 1`,
  with attribute ``kind="information"``;
* plant edges ``("u", d, l) -> ("y", c, h)`` where :math:`l < h` and
  :math:`\Delta_{h-l-1}(c, d) = 1`, with ``kind="plant"`` and ``g = h - l - 1``.

QI is *path closure*: every information-plant-information path
:math:`y_j^b \to u_l^d \to y_h^c \to u_k^a` has the direct information edge
:math:`y_j^b \to u_k^a`.  This is Theorem 1 read on the graph: the path is the chain
:math:`S_{k,h}(a,c)\,\Delta_g(c,d)\,S_{h-g-1,j}(d,b)` and the edge is :math:`S_{k,j}(a,b)`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .markov import as_patterns
from .plant import NUMERIC_RTOL, as_plant, require_compatible
from .report import Violation
from .structure import InformationStructure

if TYPE_CHECKING:  # networkx is imported where a graph is built, not with qigraph
    import networkx as nx

__all__ = ["time_expanded_graph", "from_patterns", "path_closure", "diameter"]


def time_expanded_graph(plant, structure: InformationStructure, *, arithmetic: str = "exact",
                        rtol: float = NUMERIC_RTOL) -> nx.DiGraph:
    r"""The time-expanded graph of ``plant`` and ``structure`` (a networkx ``DiGraph``).

    Nodes ``("y", b, j)`` and ``("u", a, k)``; information edges where
    :math:`S_{k,j}(a, b) = 1` and plant edges where :math:`\Delta_{h-l-1}(c, d) = 1`,
    with their ``kind`` (and ``g``); see the module docstring.  Sparse(S) is QI iff every
    information-plant-information path has its direct information edge.

    Parameters
    ----------
    plant : Plant or control.StateSpace
    structure : InformationStructure
    arithmetic, rtol
        How the Markov patterns are computed, as in :func:`qigraph.check`.

    Examples
    --------
    >>> import qigraph as qg
    >>> G = qg.time_expanded_graph(qg.Plant([[0]], [[1]]), qg.sensing([[1]], horizon=2))
    >>> G.number_of_nodes(), sorted(G.edges(data="kind"))[0]
    (4, (('u', 0, 0), ('y', 0, 1), 'plant'))
    """
    plant = as_plant(plant)
    require_compatible(plant, structure)
    deltas = plant.markov_patterns(max(structure.horizon - 1, 0), arithmetic=arithmetic,
                                   rtol=rtol)
    return from_patterns(structure, deltas)


def from_patterns(structure: InformationStructure, deltas) -> nx.DiGraph:
    r"""The time-expanded graph from a structure and Markov patterns.

    Parameters
    ----------
    structure : InformationStructure
    deltas : sequence of ndarray
        :math:`\Delta_0, \dots, \Delta_{N-2}` (at least), as from
        :meth:`qigraph.Plant.markov_patterns`.

    Examples
    --------
    >>> import qigraph as qg
    >>> st = qg.sensing([[1]], horizon=2)
    >>> G = from_patterns(st, [np.array([[True]])])
    >>> sorted(G.edges(data="kind"))[:2]
    [(('u', 0, 0), ('y', 0, 1), 'plant'), (('y', 0, 0), ('u', 0, 0), 'information')]
    """
    import networkx as nx

    N, m, p = structure.horizon, structure.inputs, structure.outputs
    G = nx.DiGraph(horizon=N, inputs=m, outputs=p)
    G.add_nodes_from((("y", b, t) for t in range(N) for b in range(p)), kind="output")
    G.add_nodes_from((("u", a, t) for t in range(N) for a in range(m)), kind="input")
    for (k, j), block in structure.nonzero_blocks().items():
        if k < N:
            G.add_edges_from(((("y", int(b), j), ("u", int(a), k)) for a, b in np.argwhere(block)),
                             kind="information")
    deltas = as_patterns(deltas)
    for h in range(1, N):
        for l in range(h):  # noqa: E741 - the paper's l = h - g - 1
            g = h - l - 1
            G.add_edges_from(((("u", int(d), l), ("y", int(c), h))
                              for c, d in np.argwhere(deltas.block(h, l))), kind="plant", g=g)
    return G


def path_closure(G: nx.DiGraph, *, max_violations: int | None = None,
                 progress: bool = False) -> tuple[int, int, list[Violation]]:
    """Test path closure of the time-expanded graph ``G`` (with a bar over its input
    nodes when ``progress``).

    Returns
    -------
    paths : int
        Information-plant-information paths examined.
    missing : int
        Number of missing direct edges (violated entries).
    violations : list of Violation
        One per missing edge, with the first path found to it; at most
        ``max_violations``, sorted by entry.

    Examples
    --------
    >>> import qigraph as qg
    >>> st = qg.sensing([[1, 0], [0, 1]], horizon=2)
    >>> G = from_patterns(st, [np.array([[0, 1], [0, 0]], bool)])
    >>> paths, missing, violations = path_closure(G)
    >>> paths, missing, violations[0].entry
    (1, 1, (1, 0, 0, 1))
    """
    from .progress import bar

    pred = G.pred
    found: dict[tuple, Violation] = {}
    paths = 0
    inputs = sorted(n for n in G if n[0] == "u")
    with bar(total=len(inputs), desc="graph", enabled=progress, unit="input") as tick:
        for node in inputs:
            tick(1)
            _, a, k = node
            known = pred[node]
            for y in sorted(known):
                _, c, h = y
                for mover, attrs in sorted(pred[y].items()):
                    _, d, l = mover  # noqa: E741
                    for src in sorted(pred[mover]):
                        paths += 1
                        if src in known:
                            continue
                        _, b, j = src
                        key = (k, j, a, b)
                        if key not in found:
                            found[key] = Violation(k=k, h=h, g=attrs["g"], j=j, a=a, c=c,
                                                   d=d, b=b)
    return paths, len(found), [found[key] for key in sorted(found)[:max_violations]]


def diameter(Z) -> int:
    r"""The longest shortest path, in edges, of the graph of :math:`Z` (networkx).

    Self-loops are ignored; nodes that cannot reach each other do not count.  Equal to
    :func:`qigraph.classes.communication_diameter`, which computes it from boolean powers.

    Examples
    --------
    >>> diameter(np.array([[1, 0, 0], [1, 1, 0], [0, 1, 1]]))
    2
    """
    import networkx as nx

    Z = np.asarray(Z, dtype=bool)
    # Z[i, l] = 1 means i hears l: information flows along the edge l -> i.
    G = nx.DiGraph()
    G.add_nodes_from(range(Z.shape[0]))
    G.add_edges_from((int(l), int(i)) for i, l in np.argwhere(Z) if i != l)  # noqa: E741
    return max((d for _, lengths in nx.all_pairs_shortest_path_length(G)
                for d in lengths.values()), default=0)
