"""Polygons to networks: fullerene() as the C60 case of polygon_network, spherical Voronoi
shells (counts against 3C - 4 / 9C - 18 / 6C - 12, Euler characteristic, seeds, Lloyd
iterations, length scales) and the tessellation of the icosahedron's 32 directions, whose graph
is the fullerene's."""

from pathlib import Path

import numpy as np
import pytest

from openmm_shell.model.network import NetworkError, _icosahedron, fullerene, polygon_network, triangle_areas
from openmm_shell.model.polygons import fan_triangles, polygon_centroids
from openmm_shell.model.voronoi import (
    fullerene_mean_rest_length,
    lloyd_generators,
    tessellation,
    tessellation_network,
    voronoi_shell,
    voronoi_sizes,
)

BEFORE = Path(__file__).parent / "golden" / "fullerene-before-issue-13.npz"


def test_fullerene_is_unchanged_by_the_polygon_construction():
    """fullerene() through polygon_network gives the arrays recorded before the change (issue 13)."""
    net, before = fullerene(), np.load(BEFORE)
    np.testing.assert_allclose(net.positions, before["positions"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(net.rest_lengths, before["rest_lengths"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(net.triangles, before["triangles"])
    np.testing.assert_array_equal(net.springs, before["springs"])


def test_fan_triangles_and_centroids_of_a_square_and_a_triangle():
    points = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0], [5, 5, 5]], dtype=float)
    triangles, flat = fan_triangles([[0, 1, 2, 3], [1, 4, 2]], first_centre=5)
    np.testing.assert_array_equal(triangles, [[5, 0, 1], [5, 1, 2], [5, 2, 3], [5, 3, 0],
                                              [6, 1, 4], [6, 4, 2], [6, 2, 1]])
    np.testing.assert_array_equal(flat, [0, 1, 2, 3, 1, 4, 2])
    np.testing.assert_allclose(polygon_centroids(points, [[0, 1, 2, 3], [1, 4, 2]]),
                               [[1, 1, 0], [3, 7 / 3, 5 / 3]], atol=1e-15)
    with pytest.raises(NetworkError, match="at least 3 corners"):
        fan_triangles([[0, 1]], 5)


def test_polygon_network_of_a_cube_counts():
    """A cube's 8 corners and 6 squares: 14 vertices, 12 + 24 = 36 springs, 24 triangles."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    net = polygon_network(corners, faces)
    assert (net.n_vertices, net.n_springs, net.n_triangles) == (14, 36, 24)
    assert net.total_area() == pytest.approx(24.0, abs=1e-12)
    assert list(net.vertex_kinds[8:]) == ["CEN"] * 6


@pytest.fixture(scope="module")
def icosahedral():
    """The Voronoi network of the icosahedron's 12 vertex and 20 face-centre directions."""
    ico, faces = _icosahedron()
    return tessellation_network(np.concatenate([ico, ico[faces].mean(axis=1)]))


def test_icosahedral_voronoi_has_the_fullerene_graph(icosahedral):
    """92 / 270 / 180, 12 pentagons and 20 hexagons, and the same graph: matching each vertex to
    the fullerene vertex of nearest direction maps springs onto springs and triangles onto triangles."""
    net, c60 = icosahedral, fullerene()
    assert (net.n_vertices, net.n_springs, net.n_triangles) == (92, 270, 180)
    kinds = dict(zip(*np.unique(net.vertex_kinds, return_counts=True), strict=True))
    assert kinds == {"V": 60, "PEN": 12, "HEX": 20}
    unit = lambda x: x / np.linalg.norm(x, axis=1, keepdims=True)  # noqa: E731
    match = np.argmax(unit(net.positions) @ unit(c60.positions).T, axis=1)
    assert sorted(match) == list(range(92))
    assert np.array_equal(np.char.replace(c60.vertex_kinds[match], "C60", "V"), net.vertex_kinds)
    springs = {tuple(sorted(s)) for s in match[net.springs].tolist()}
    assert springs == {tuple(s) for s in c60.springs.tolist()}
    triangles = {frozenset(t) for t in match[net.triangles].tolist()}
    assert triangles == {frozenset(t) for t in c60.triangles.tolist()}


def test_icosahedral_voronoi_edge_ratio_is_not_c60s(icosahedral):
    """Its 5:6 edges are 1.445 times its 6:6 edges (C60: 1.455 / 1.40 = 1.039); the mean rest
    length is scaled to the fullerene's."""
    net = icosahedral
    corner = net.vertex_kinds == "V"
    ring = net.springs[corner[net.springs].all(axis=1)]
    lengths = np.linalg.norm(net.positions[ring[:, 0]] - net.positions[ring[:, 1]], axis=1)
    short, long_ = np.unique(np.round(lengths, 9), return_counts=True)
    assert list(long_) == [30, 60]  # 30 edges between hexagons, 60 around pentagons
    assert short[1] / short[0] == pytest.approx(1.4451249, abs=1e-6)
    assert net.rest_lengths.mean() == pytest.approx(fullerene_mean_rest_length(), abs=1e-12)
    assert fullerene_mean_rest_length() == pytest.approx(1.388416, abs=1e-6)


@pytest.mark.parametrize("cells", [4, 50, 777])
def test_voronoi_counts_and_euler_characteristic(cells):
    net = voronoi_shell(cells, lloyd_iterations=1, seed=3)
    assert (net.n_vertices, net.n_springs, net.n_triangles) == voronoi_sizes(cells)
    assert net.n_vertices - net.n_springs + net.n_triangles == 2
    centres = net.vertex_kinds != "V"
    assert centres.sum() == cells
    # every corner of the tessellation is shared by three cells: degree 3 + 3 spokes = 6
    degree = np.bincount(net.springs.ravel(), minlength=net.n_vertices)
    assert np.all(degree[~centres] == 6)
    assert degree[centres].sum() == 2 * (3 * cells - 6)  # one spoke per polygon side, 2E sides


def test_voronoi_seed_reproduces_and_changes():
    a, b, c = voronoi_shell(60, 2, seed=7), voronoi_shell(60, 2, seed=7), voronoi_shell(60, 2, seed=8)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.triangles, b.triangles)
    assert not np.allclose(a.positions[:10], c.positions[:10])


def test_lloyd_iterations_make_cells_more_regular():
    """The spread of cell areas (relative std) falls with each Lloyd iteration: Poisson-Voronoi
    cells have a relative spread near 0.53 (on the plane; 0.55 measured here), 10 iterations
    bring it to 0.19."""
    def spread(iterations: int) -> float:
        generators = lloyd_generators(400, iterations, seed=1)
        corners, cells = tessellation(generators)
        net = polygon_network(corners, cells)
        cell = net.triangles.max(axis=1) - len(corners)  # each triangle's centre is its largest index
        areas = np.bincount(cell, weights=triangle_areas(net.positions, net.triangles))
        return float(areas.std() / areas.mean())

    spreads = [spread(k) for k in (0, 1, 2, 10)]
    assert 0.45 < spreads[0] < 0.65
    assert spreads == sorted(spreads, reverse=True)
    assert spreads[-1] < 0.25


def test_voronoi_length_scales():
    default = voronoi_shell(40, seed=2)
    assert default.rest_lengths.mean() == pytest.approx(1.388416, abs=1e-6)
    on_radius = voronoi_shell(40, seed=2, radius=10.0)
    corners = on_radius.vertex_kinds == "V"
    np.testing.assert_allclose(np.linalg.norm(on_radius.positions[corners], axis=1), 10.0, rtol=1e-12)
    scaled = voronoi_shell(40, seed=2, scale=2.0)
    np.testing.assert_allclose(scaled.positions, on_radius.positions / 5.0, rtol=1e-12)
    np.testing.assert_allclose(scaled.rest_lengths / default.rest_lengths, 2.0 / np.linalg.norm(
        default.positions[corners][0]), rtol=1e-9)


@pytest.mark.parametrize("kwargs, match", [({"cells": 3}, "cells"), ({"cells": 10, "lloyd_iterations": -1}, "lloyd"),
                                           ({"cells": 10, "seed": 1.5}, "seed"),
                                           ({"cells": 10, "radius": 1.0, "scale": 1.0}, "not both"),
                                           ({"cells": 10, "scale": 0.0}, "scale")])
def test_voronoi_refuses_bad_arguments(kwargs, match):
    with pytest.raises(NetworkError, match=match):
        voronoi_shell(**kwargs)
