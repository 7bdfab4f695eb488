"""Random shells: the network of a spherical Voronoi tessellation (the paper's future work).

The paper builds its network from C60 and proposes "a random network constructed by Voronoi
tessellation of a sphere" to explore the effects of topology. :func:`voronoi_shell` does it:
generator points on the unit sphere (uniform at random, made more regular by Lloyd iterations),
their tessellation by :class:`scipy.spatial.SphericalVoronoi`, and the cells turned into a
network by :func:`~openmm_shell.model.network.polygon_network` (the cells' corners, a centre per
cell, each cell fanned), exactly as C60's polygons are.

With C cells the tessellation has 2C - 4 corners and 3C - 6 edges (every corner is shared by
three cells), so the network has 3C - 4 vertices, 9C - 18 springs and 6C - 12 triangles; C = 32
gives the fullerene's 92 / 270 / 180.
"""

from __future__ import annotations

import sys
from functools import cache

import numpy as np

from openmm_shell.model.network import NetworkError, ShellNetwork, fullerene, polygon_network
from openmm_shell.model.polygons import fan_triangles


@cache
def fullerene_mean_rest_length() -> float:
    """Mean rest length of :func:`~openmm_shell.model.network.fullerene`'s 270 springs (1.388):
    the length a Voronoi shell is scaled to by default, so that p0 = 0.1 means the paper's
    spring tension."""
    return float(fullerene().rest_lengths.mean())


def voronoi_sizes(cells: int) -> tuple[int, int, int]:
    """(vertices, springs, triangles) of a Voronoi shell of ``cells`` cells: 3C - 4, 9C - 18, 6C - 12."""
    return 3 * cells - 4, 9 * cells - 18, 6 * cells - 12


def random_generators(cells: int, seed: int) -> np.ndarray:
    """``cells`` points uniform on the unit sphere (normalised Gaussian vectors), (C, 3) float64,
    from ``numpy.random.default_rng(seed)``."""
    points = np.random.default_rng(seed).standard_normal((cells, 3))
    return points / np.linalg.norm(points, axis=1, keepdims=True)


def tessellation(generators: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """The spherical Voronoi tessellation of unit vectors (C, 3): corners (2C - 4, 3) float64 on
    the unit sphere and C cells, each a list of corner indices in boundary order."""
    from scipy.spatial import SphericalVoronoi  # here: scipy.spatial takes 0.2 s to import

    voronoi = SphericalVoronoi(generators, radius=1.0, center=np.zeros(3))
    voronoi.sort_vertices_of_regions()
    return voronoi.vertices, voronoi.regions


def cell_centroids(generators: np.ndarray, corners: np.ndarray, cells: list[list[int]]) -> np.ndarray:
    """Area centroids of the cells projected onto the unit sphere, (C, 3) float64: each cell fanned
    from its generator into flat triangles, their centroids weighted by area (the Lloyd update)."""
    triangles, _ = fan_triangles(cells, 0)
    a = generators[triangles[:, 0]]
    b, c = corners[triangles[:, 1]], corners[triangles[:, 2]]
    weight = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    moment = np.zeros_like(generators)
    np.add.at(moment, triangles[:, 0], weight[:, None] * (a + b + c) / 3.0)
    return moment / np.linalg.norm(moment, axis=1, keepdims=True)


def lloyd_generators(cells: int, lloyd_iterations: int = 0, seed: int = 0) -> np.ndarray:
    """Random generators (:func:`random_generators`) moved ``lloyd_iterations`` times to the
    centroids of their cells (Lloyd's algorithm on the sphere), (C, 3) float64 unit vectors. A bar
    on stderr shows the iterations of a build that takes more than a second (a big shell)."""
    from tqdm import tqdm

    generators = random_generators(cells, seed)
    for _ in tqdm(range(lloyd_iterations), desc=f"Voronoi shell of {cells} cells: Lloyd iterations", unit="iteration",
                  delay=1.0, leave=False, file=sys.stderr):
        generators = cell_centroids(generators, *tessellation(generators))
    return generators


def tessellation_network(generators: np.ndarray, radius: float | None = None,
                         scale: float | None = None) -> ShellNetwork:
    """The network of the Voronoi tessellation of given generator directions (C, 3).

    Lengths are those of the tessellation of the unit sphere times a factor: ``radius`` (the
    corners then lie on a sphere of that radius), or ``scale``, or by default the one that makes
    the mean rest length equal :func:`fullerene_mean_rest_length`. Rest lengths are the built
    ground-state lengths. Centres are labelled "P<k>" by their cell's number of sides k (PEN and
    HEX for 5 and 6, as the fullerene's), corners "V".
    """
    if radius is not None and scale is not None:
        raise NetworkError("give radius or scale, not both")
    for name, value in (("radius", radius), ("scale", scale)):
        if value is not None and not value > 0:
            raise NetworkError(f"{name} must be positive, got {value!r}")
    generators = np.asarray(generators, dtype=np.float64)
    if generators.ndim != 2 or generators.shape[1] != 3 or len(generators) < 4:
        raise NetworkError(f"generators must have shape (C, 3) with C >= 4, got {generators.shape}")
    generators = generators / np.linalg.norm(generators, axis=1, keepdims=True)
    corners, cells = tessellation(generators)
    names = {5: "PEN", 6: "HEX"}
    centre_kinds = [names.get(len(cell), f"P{len(cell)}") for cell in cells]
    factor = radius if radius is not None else scale
    mean = fullerene_mean_rest_length() if factor is None else None
    return polygon_network(corners * (1.0 if factor is None else factor), cells, centre_kinds=centre_kinds,
                           mean_rest_length=mean)


def voronoi_shell(cells: int, lloyd_iterations: int = 0, seed: int = 0, radius: float | None = None,
                  scale: float | None = None) -> ShellNetwork:
    """A random shell of ``cells`` Voronoi cells: 3C - 4 vertices, 9C - 18 springs, 6C - 12 triangles.

    Parameters
    ----------
    cells : int, >= 4
        Number of generator points, hence of cells (the size of the shell).
    lloyd_iterations : int, >= 0
        Lloyd iterations applied to the uniform random generators (0: a Poisson-Voronoi shell;
        more: more regular cells, tending to a centroidal tessellation).
    seed : int, >= 0
        Seed of the generators: the same seed gives the same network, bit for bit.
    radius, scale : float, optional
        Overrides of the default length scale (see :func:`tessellation_network`).
    """
    for name, value, low in (("cells", cells, 4), ("lloyd_iterations", lloyd_iterations, 0), ("seed", seed, 0)):
        if isinstance(value, bool) or int(value) != value or value < low:
            raise NetworkError(f"{name} must be an integer >= {low}, got {value!r}")
    return tessellation_network(lloyd_generators(int(cells), int(lloyd_iterations), int(seed)), radius, scale)
