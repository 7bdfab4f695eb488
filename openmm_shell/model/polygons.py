"""Polygons to a shell network: the paper's construction of the network from C60.

The paper (section "Construction of the network") turns the 12 pentagons and 20 hexagons of
C60 into a triangulated shell by adding a vertex at the centroid of each polygon and joining it
to the polygon's corners. :func:`polygon_surface` does this for any closed polygonal surface,
and :func:`~openmm_shell.model.network.polygon_network` makes a network of it:
:func:`~openmm_shell.model.network.fullerene` is its C60 case and
:func:`~openmm_shell.model.voronoi.voronoi_shell` its case for a spherical Voronoi tessellation.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from openmm_shell.model.geometry import orient_outward, spring_lengths
from openmm_shell.model.surface import NetworkError, edges_of


def fan_triangles(polygons: Sequence[Sequence[int]], first_centre: int) -> tuple[np.ndarray, np.ndarray]:
    """Fan each polygon around a new centre vertex.

    Parameters
    ----------
    polygons : P sequences of vertex indices, each a ring in boundary order (length >= 3)
    first_centre : int
        Index of polygon 0's centre; polygon p's centre is ``first_centre + p``.

    Returns
    -------
    triangles : (sum of ring lengths, 3) int64 array
        ``(centre_p, ring[i], ring[i + 1])`` for each polygon p in order, then i in ring order.
    flat : (sum of ring lengths,) int64 array
        The rings concatenated (polygon p's corners at ``flat[offsets[p]:offsets[p + 1]]``).
    """
    sizes = np.fromiter((len(ring) for ring in polygons), dtype=np.int64, count=len(polygons))
    if sizes.size == 0 or sizes.min() < 3:
        raise NetworkError("every polygon needs at least 3 corners")
    flat = np.fromiter((int(v) for ring in polygons for v in ring), dtype=np.int64, count=int(sizes.sum()))
    owner = np.repeat(np.arange(len(sizes)), sizes)
    start = np.repeat(np.cumsum(sizes) - sizes, sizes)
    position = np.arange(len(flat)) - start
    following = flat[start + (position + 1) % sizes[owner]]
    return np.column_stack([first_centre + owner, flat, following]), flat


def polygon_centroids(points: np.ndarray, polygons: Sequence[Sequence[int]]) -> np.ndarray:
    """The vertex centroids (mean of the corners) of polygons, (P, 3) float64, length units.

    Polygons of equal size are averaged together; each mean adds the corners in ring order, as
    ``np.mean(points[ring], axis=0)`` does, so the result does not depend on the grouping.
    """
    points = np.asarray(points, dtype=np.float64)
    sizes = np.array([len(ring) for ring in polygons])
    centroids = np.empty((len(polygons), 3))
    for size in np.unique(sizes):
        members = np.flatnonzero(sizes == size)
        rings = np.array([polygons[p] for p in members], dtype=np.int64)
        centroids[members] = np.mean(points[rings], axis=1)
    return centroids


def polygon_surface(points: np.ndarray, polygons: Sequence[Sequence[int]], vertex_kinds: Sequence[str] | None = None,
                    centre_kinds: Sequence[str] | None = None, mean_rest_length: float | None = None
                    ) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The network of a closed polygonal surface: its corners, one centre per polygon at the
    centroid of its corners, and each polygon fanned into triangles around its centre.

    With V corners, P polygons and E polygon edges (V - E + P = 2), the network has V + P
    vertices, E + sum(ring lengths) = 3E springs and 2E triangles. Springs are the triangle
    edges at their ground-state lengths; triangles are turned outward (the surface must be
    star-shaped about the origin, as a sphere's tessellation is).

    Parameters
    ----------
    points : (V, 3) float64 array, length units
        The polygons' corners.
    polygons : P sequences of indices into ``points``, each ring in boundary order
    vertex_kinds : V labels, optional (default "V")
    centre_kinds : P labels, optional (default "CEN")
    mean_rest_length : float, optional
        Scale the built shell (about the origin) so that its springs' mean rest length is this
        (length units); default: the lengths of ``points``.

    Returns
    -------
    positions : (V + P, 3) float64 array, length units
        Vertices 0..V-1 are ``points``, V..V+P-1 the polygon centres in polygon order.
    triangles : (2E, 3) int64 array
        Turned outward.
    vertex_kinds : list of V + P str
        The arguments of :class:`~openmm_shell.model.network.ShellNetwork`, which builds the network.
    """
    points = np.asarray(points, dtype=np.float64)
    triangles, _ = fan_triangles(polygons, len(points))
    positions = np.concatenate([points, polygon_centroids(points, polygons)])
    if mean_rest_length is not None:
        edges = edges_of(triangles, len(positions))
        positions = positions * (mean_rest_length / float(spring_lengths(positions, edges).mean()))
    kinds = list(vertex_kinds) if vertex_kinds is not None else ["V"] * len(points)
    kinds += list(centre_kinds) if centre_kinds is not None else ["CEN"] * len(polygons)
    return positions, orient_outward(positions, triangles), kinds
