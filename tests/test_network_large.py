"""Large shells: the O(T log T) surface checks against a per-vertex brute force, icosphere sizes
up to 6 subdivisions against the formulas, the vectorised subdivision against the recursive
midpoint construction, and the springs per vertex."""

import numpy as np
import pytest

from openmm_shell.model.network import NetworkError, ShellNetwork, _icosahedron, icosphere
from openmm_shell.model.surface import check_closed_oriented, edges_of, unique_sorted


def fans(triangles: np.ndarray, vertex: int) -> int:
    """Number of fans (link cycles) of ``vertex``, walked one triangle at a time (brute force)."""
    nxt = {}
    for tri in triangles[np.any(triangles == vertex, axis=1)].tolist():
        k = tri.index(vertex)
        nxt[tri[(k + 1) % 3]] = tri[(k + 2) % 3]
    cycles, seen = 0, set()
    for start in nxt:
        if start in seen:
            continue
        cycles += 1
        walk = start
        while walk not in seen:
            seen.add(walk)
            walk = nxt[walk]
    return cycles


def recursive_icosphere(s: int) -> tuple[np.ndarray, np.ndarray]:
    """The icosphere built face by face with a midpoint cache (the construction before issue 13)."""
    vertices, faces = _icosahedron()
    vertices = list(vertices / np.linalg.norm(vertices, axis=1, keepdims=True))
    def mid(cache, i, j):
        key = (min(i, j), max(i, j))
        if key not in cache:
            m = vertices[i] + vertices[j]
            cache[key] = len(vertices)
            vertices.append(m / np.linalg.norm(m))
        return cache[key]

    for _ in range(s):
        cache, new = {}, []
        for a, b, c in faces:
            ab, bc, ca = mid(cache, a, b), mid(cache, b, c), mid(cache, c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = np.array(new)
    return np.array(vertices), faces


@pytest.mark.parametrize("s", [1, 3])
def test_vectorised_icosphere_matches_the_recursive_construction(s):
    vertices, faces = recursive_icosphere(s)
    net = icosphere(s, radius=1.0)
    np.testing.assert_array_equal(net.triangles, faces)
    np.testing.assert_allclose(net.positions, vertices, rtol=0, atol=1e-15)


@pytest.mark.parametrize("s", [4, 5, 6])
def test_large_icosphere_counts_and_euler(s):
    net = icosphere(s)
    assert (net.n_vertices, net.n_springs, net.n_triangles) == (10 * 4**s + 2, 30 * 4**s, 20 * 4**s)
    assert net.n_vertices - net.n_springs + net.n_triangles == 2
    degree = np.bincount(net.springs.ravel())
    assert np.sum(degree == 5) == 12 and np.sum(degree == 6) == net.n_vertices - 12


def test_edges_of_matches_a_set_of_pairs():
    net = icosphere(2)
    pairs = {tuple(sorted(e)) for t in net.triangles.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    np.testing.assert_array_equal(edges_of(net.triangles), sorted(pairs))
    np.testing.assert_array_equal(unique_sorted(np.array([5, 1, 5, 3, 1])), [1, 3, 5])
    assert unique_sorted(np.array([], dtype=np.int64)).size == 0


def _two_spheres_at_a_vertex():
    """Two octahedra touching at one vertex: closed, consistent, but vertex 4 has two fans."""
    p = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    f = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    upper = f + 6
    upper[upper == 11] = 4
    return np.concatenate([p, p[:5] + [0, 0, 2]]), np.concatenate([f, upper])


def test_manifold_check_agrees_with_the_brute_force():
    points, triangles = _two_spheres_at_a_vertex()
    counts = [fans(triangles, v) for v in range(len(points))]
    assert counts == [1, 1, 1, 1, 2, 1, 1, 1, 1, 1, 1]
    with pytest.raises(NetworkError, match=r"^vertex 4 is not a manifold vertex \(its triangles form 2 fans\)$"):
        check_closed_oriented(triangles, len(points), NetworkError)
    with pytest.raises(NetworkError, match="vertex 4 is not a manifold vertex"):
        ShellNetwork(points, triangles)
    sphere = icosphere(3)
    assert all(fans(sphere.triangles, v) == 1 for v in range(0, sphere.n_vertices, 37))
    check_closed_oriented(sphere.triangles, sphere.n_vertices, NetworkError)


def test_springs_at_vertex_match_the_brute_force():
    net = icosphere(3)
    for v in range(0, net.n_vertices, 11):
        np.testing.assert_array_equal(net._springs_at_vertex[v], np.flatnonzero(np.any(net.springs == v, axis=1)))


def test_bench_sizes_tables_count_what_they_build():
    """bench --sizes: the build row of icosphere(2) has the formula's counts; the steps rows name
    every engine on Reference for the fullerene (rates are not asserted: wall clock)."""
    from openmm_shell.tools.bench_sizes import build_costs, step_rates

    (row,) = build_costs([("icosphere", 2)])
    assert (row["vertices"], row["springs"], row["triangles"]) == (162, 480, 320)
    assert row["peak_bytes"] > 162 * 8 * 3  # at least the positions
    rows = step_rates([], ["Reference"], engines=("per-event", "windowed"), seconds=0.01)
    assert [(r["engine"], r["platform"], r["vertices"]) for r in rows] == [("per-event", "Reference", 92),
                                                                           ("windowed", "Reference", 92)]
    assert all(r["steps"] >= 1 for r in rows)
