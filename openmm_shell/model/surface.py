"""Checks that triangles close an oriented surface, in O(T log T): each a sort of integer keys.

A directed edge (a, b) of a triangle list is encoded as the int64 key ``a * n + b`` (n the
number of vertices), so that sorting keys sorts edges lexicographically. Every check here is a
``np.unique``/``np.searchsorted`` on such keys, or a connected-components pass
(:func:`scipy.sparse.csgraph.connected_components`) over the triangles' corners: none visits
the triangles once per vertex, so networks of 10^6 vertices are checked in seconds.

Each check raises :class:`~openmm_shell.model.network.NetworkError`-compatible ``ValueError``
subclasses through the ``error`` argument, with a one-line message naming the edge, triangle
or vertex at fault.
"""

from __future__ import annotations

import numpy as np


class NetworkError(ValueError):
    """A mesh that is not a valid shell network (open, non-manifold, mis-oriented, ...)."""


def directed_edges(triangles: np.ndarray) -> np.ndarray:
    """The 3T directed edges (a, b), (b, c), (c, a) of triangles (T, 3): (3T, 2) int64, edge
    k of triangle t at row ``k * T + t``."""
    t = np.asarray(triangles, dtype=np.int64)
    return np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])


def unique_sorted(keys: np.ndarray) -> np.ndarray:
    """The distinct values of an int64 array, sorted (a sort and a mask: ``np.unique`` of NumPy
    2.3+ hashes instead, several times slower on 10^6 keys)."""
    keys = np.sort(keys)
    return keys[np.concatenate([[True], keys[1:] != keys[:-1]])] if keys.size else keys


def edges_of(triangles: np.ndarray, n_vertices: int | None = None) -> np.ndarray:
    """The unique undirected edges of triangles, (E, 2) int64, each row sorted, rows sorted."""
    pairs = np.sort(directed_edges(triangles), axis=1)
    n = int(pairs.max()) + 1 if n_vertices is None else int(n_vertices)
    keys = unique_sorted(pairs[:, 0] * n + pairs[:, 1])
    return np.column_stack([keys // n, keys % n])


def check_closed_oriented(triangles: np.ndarray, n_vertices: int, error: type[ValueError]) -> None:
    """Refuse a triangle list that does not close a consistently oriented surface.

    Parameters
    ----------
    triangles : (T, 3) int64 array of vertex indices in [0, n_vertices)
    n_vertices : int
    error : exception class raised with a one-line message

    Raises
    ------
    error
        A triangle repeating a vertex; a directed edge in two triangles (flipped or duplicated
        triangles, or an edge shared by more than two); an edge in one triangle only (open
        surface); a vertex in no triangle; a vertex whose triangles form several fans
        (non-manifold vertex).
    """
    t = np.asarray(triangles, dtype=np.int64)
    bad = np.flatnonzero((t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 0] == t[:, 2]))
    if bad.size:
        raise error(f"triangle {int(bad[0])} {tuple(int(v) for v in t[bad[0]])} repeats a vertex")
    n = int(n_vertices)
    edges = directed_edges(t)
    keys = edges[:, 0] * n + edges[:, 1]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    repeated = np.flatnonzero(sorted_keys[1:] == sorted_keys[:-1])
    if repeated.size:
        first, second = (int(order[repeated[0] + k]) % len(t) for k in (0, 1))
        edge = tuple(int(v) for v in edges[order[repeated[0]]])
        raise error(f"inconsistent orientation: directed edge {edge} appears in triangles {first} and {second} "
                    "(a flipped or duplicated triangle, or an edge of more than two triangles)")
    reverse = edges[:, 1] * n + edges[:, 0]
    where = np.minimum(np.searchsorted(sorted_keys, reverse), len(sorted_keys) - 1)
    lonely = np.flatnonzero(sorted_keys[where] != reverse)
    if lonely.size:
        k = int(lonely[0])
        raise error(f"the surface is not closed: edge {tuple(int(v) for v in edges[k])} belongs to triangle "
                    f"{k % len(t)} only")
    used = np.zeros(n, dtype=bool)
    used[t.ravel()] = True
    if not used.all():
        missing = np.flatnonzero(~used)
        raise error(f"{missing.size} vertices belong to no triangle (vertex {int(missing[0])} the first)")
    # Corner (t, i) at vertex v = t[i] follows its next edge v -> t[i+1] into the triangle that
    # holds the reverse edge t[i+1] -> v: the corner there at v. The corners at v form one cycle
    # per fan of triangles around v; a manifold vertex has exactly one.
    # Row k * T + s is edge k of triangle s, from its corner k; the reverse edge's row j starts at
    # corner j // T of triangle j % T, whose next corner (j // T + 1) % 3 is at v.
    T = len(t)
    corner_next = order[np.searchsorted(sorted_keys, reverse)]  # the row of each edge's reverse
    target = ((corner_next // T + 1) % 3) * T + corner_next % T
    source = np.arange(3 * T)
    from scipy.sparse import coo_matrix  # here: SciPy takes 0.2-0.4 s to import, and a CLI call may need no network
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(3 * T, dtype=np.int8), (source, target)), shape=(3 * T, 3 * T))
    n_fans, labels = connected_components(graph, directed=True, connection="weak")
    if n_fans != n:
        corner_vertex = t.T.ravel()  # corner k * T + s sits at t[s, k]
        fans = np.unique(labels * np.int64(n) + corner_vertex) % n
        counts = np.bincount(fans, minlength=n)
        vertex = int(np.flatnonzero(counts > 1)[0])
        raise error(f"vertex {vertex} is not a manifold vertex (its triangles form {counts[vertex]} fans)")
