"""The shell network: vertices, springs and outward-oriented triangles.

A :class:`ShellNetwork` is the ground state of the paper's model (section "Construction of
the network"): a closed triangulated surface whose vertices are cross-links and whose triangle
sides are springs, each spring at rest at its ground-state length. Lengths are in the paper's
reduced unit, which the package maps onto OpenMM's nanometre.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from openmm_shell.model.geometry import area_magnitudes as area_magnitudes
from openmm_shell.model.geometry import enclosed_volume as enclosed_volume
from openmm_shell.model.geometry import orient_outward, triangle_areas
from openmm_shell.model.geometry import spring_lengths as spring_lengths
from openmm_shell.model.geometry import triangle_area_vectors as triangle_area_vectors
from openmm_shell.model.polygons import polygon_surface
from openmm_shell.model.surface import NetworkError, check_closed_oriented, edges_of, unique_sorted

#: C60's two bond lengths used by :func:`fullerene` (reduced length units = Angstrom values).
#: Measured values lie in 1.45-1.458 (5:6, pentagon edge) and 1.39-1.401 (6:6): gas-phase
#: electron diffraction gives 1.458/1.401 (Hedberg et al., Science 254, 410, 1991), solid-state
#: NMR 1.45/1.40 (Yannoni et al., J. Am. Chem. Soc. 113, 3190, 1991). 1.455/1.40 lies in that
#: range and gives the relaxed area at p0 = 0.1 closest to the paper's A0 = 651.36 (README).
BOND_5_6 = 1.455
#: C60's 6:6 bond length, shared by two hexagons (see :data:`BOND_5_6`).
BOND_6_6 = 1.40


def stack_indices(index: np.ndarray, replicas: int, n_vertices: int) -> np.ndarray:
    """Vertex indices (K, c) of one shell repeated for R replicas: (R*K, c) int64, replica r's
    rows offset by r * n_vertices (springs (M, 2), triangles (T, 3))."""
    index = np.asarray(index, dtype=np.int64)
    return (index[None] + n_vertices * np.arange(replicas)[:, None, None]).reshape(-1, index.shape[1])


@dataclass(frozen=True, eq=False)
class ShellNetwork:
    """A closed, consistently and outward oriented triangulated shell in its ground state.

    Parameters
    ----------
    positions : (N, 3) float64 array
        Ground-state vertex positions (length units; 1 = 1 nm in OpenMM).
    triangles : (T, 3) int64 array
        Vertex indices ordered so that (b - a) x (c - a) points outward.
    springs : (M, 2) int64 array, optional
        Vertex pairs (lower index first). Default: the triangles' edges, sorted. If given, it
        must be exactly the set of triangle edges.
    rest_lengths : (M,) float64 array, optional
        Equilibrium lengths l_eq of the springs. Default: their ground-state lengths.
    vertex_kinds : (N,) str array, optional
        A label per vertex, used for topology residue names (for the fullerene: "C60",
        "PEN" for pentagon centres and "HEX" for hexagon centres). Default "V".

    Raises
    ------
    NetworkError
        If the surface is not a closed, consistently oriented 2-manifold of Euler
        characteristic 2 enclosing a positive volume, has a degenerate triangle, or the springs
        are not the triangle edges.
    """

    positions: np.ndarray
    triangles: np.ndarray
    springs: np.ndarray = None  # type: ignore[assignment]
    rest_lengths: np.ndarray = None  # type: ignore[assignment]
    vertex_kinds: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        positions = np.array(self.positions, dtype=np.float64)
        triangles = np.array(self.triangles, dtype=np.int64)
        if positions.ndim != 2 or positions.shape[1] != 3:
            raise NetworkError(f"positions must have shape (N, 3), got {positions.shape}")
        if triangles.ndim != 2 or triangles.shape[1] != 3:
            raise NetworkError(f"triangles must have shape (T, 3), got {triangles.shape}")
        if len(triangles) == 0:
            raise NetworkError("the network has no triangles")
        if triangles.min() < 0 or triangles.max() >= len(positions):
            raise NetworkError("triangles refer to a vertex index out of range")
        edges = edges_of(triangles, len(positions))
        springs = edges if self.springs is None else np.array(self.springs, dtype=np.int64)
        if springs.ndim != 2 or springs.shape[1] != 2:
            raise NetworkError(f"springs must have shape (M, 2), got {springs.shape}")
        if springs.size and (springs.min() < 0 or springs.max() >= len(positions)):
            raise NetworkError("springs refer to a vertex index out of range")
        rest = spring_lengths(positions, springs) if self.rest_lengths is None else self.rest_lengths
        rest = np.array(rest, dtype=np.float64)
        kinds = np.full(len(positions), "V") if self.vertex_kinds is None else self.vertex_kinds
        kinds = np.array(kinds, dtype=str)
        for name, value in [("positions", positions), ("triangles", triangles), ("springs", springs),
                            ("rest_lengths", rest), ("vertex_kinds", kinds)]:
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        self._validate(edges)

    def _validate(self, edges: np.ndarray) -> None:
        """The checks of the class docstring, each a sort or a linear pass (O(T log T))."""
        n, t = len(self.positions), len(self.triangles)
        check_closed_oriented(self.triangles, n, NetworkError)
        euler = n - len(edges) + t
        if euler != 2:
            raise NetworkError(f"Euler characteristic is {euler}, a closed shell needs 2")
        areas = triangle_areas(self.positions, self.triangles)
        if np.any(areas <= 1e-12 * np.max(areas)):
            raise NetworkError(f"triangle {int(np.argmin(areas))} is degenerate (zero area)")
        if enclosed_volume(self.positions, self.triangles) <= 0:
            raise NetworkError("triangles are oriented inward: (b - a) x (c - a) must point outward")
        springs = np.sort(self.springs, axis=1)
        keys = unique_sorted(springs[:, 0] * n + springs[:, 1])
        if len(keys) != len(springs):
            raise NetworkError("a spring is listed twice")
        if len(springs) != len(edges) or np.any(keys != edges[:, 0] * n + edges[:, 1]):
            raise NetworkError("springs must be exactly the edges of the triangles")
        if self.rest_lengths.shape != (len(springs),) or np.any(self.rest_lengths <= 0):
            raise NetworkError("rest_lengths must be positive, one per spring")
        if self.vertex_kinds.shape != (n,):
            raise NetworkError("vertex_kinds must have one label per vertex")

    # --- sizes ---------------------------------------------------------------------------
    @property
    def n_vertices(self) -> int:
        """N, the number of vertices (cross-links)."""
        return len(self.positions)

    @property
    def n_springs(self) -> int:
        """M, the number of springs (triangle sides)."""
        return len(self.springs)

    @property
    def n_triangles(self) -> int:
        """T, the number of triangles."""
        return len(self.triangles)

    # --- neighbourhoods the paper uses -----------------------------------------------------
    @cached_property
    def _springs_at_vertex(self) -> list[np.ndarray]:
        """Per vertex, the sorted indices of its springs (one argsort, O(M log M))."""
        ends, index = self.springs.ravel(), np.repeat(np.arange(self.n_springs), 2)
        order = index[np.lexsort((index, ends))]
        return np.split(order, np.cumsum(np.bincount(ends, minlength=self.n_vertices))[:-1])

    def spring_neighbors(self, spring: int) -> np.ndarray:
        """Nearest-neighbour (nn) springs: those sharing a vertex with ``spring``, sorted (int64)."""
        a, b = self.springs[spring]
        nn = np.union1d(self._springs_at_vertex[a], self._springs_at_vertex[b])
        return nn[nn != spring]

    def spring_next_neighbors(self, spring: int) -> np.ndarray:
        """Next-nearest-neighbour (nnn) springs: connected to the far ends of the nn springs
        but not to ``spring`` itself (Fig. 2c), sorted (int64)."""
        nn = self.spring_neighbors(spring)
        ends = np.setdiff1d(np.unique(self.springs[nn]), self.springs[spring])
        nnn = np.unique(np.concatenate([self._springs_at_vertex[v] for v in ends]))
        return np.setdiff1d(nnn, np.append(nn, spring))

    def triangle_side_neighbors(self, triangle: int) -> np.ndarray:
        """Triangles sharing a side (two vertices) with ``triangle``, sorted (int64)."""
        shared = np.isin(self.triangles, self.triangles[triangle]).sum(axis=1)
        return np.flatnonzero(shared == 2)

    def triangle_vertex_neighbors(self, triangle: int) -> np.ndarray:
        """Triangles sharing exactly one vertex (and no side) with ``triangle``, sorted (int64)."""
        shared = np.isin(self.triangles, self.triangles[triangle]).sum(axis=1)
        return np.flatnonzero(shared == 1)

    def triangle_centroid_distances(self, triangle: int, positions: np.ndarray | None = None) -> np.ndarray:
        """Distances r_0j from the centroid of ``triangle`` to every triangle's centroid.

        ``positions`` (N, 3) defaults to the ground state; the paper's r_01 = 0.822 and
        r_05 = 6.718 are distances in the inflated steady state. Returns (T,) float64.
        """
        x = self.positions if positions is None else np.asarray(positions, dtype=np.float64)
        centroids = x[self.triangles].mean(axis=1)
        return np.linalg.norm(centroids - centroids[triangle], axis=1)

    # --- geometry --------------------------------------------------------------------------
    def total_area(self, positions: np.ndarray | None = None) -> float:
        """Total area A = sum of triangle areas (Eq. 2, magnitudes), of ``positions`` (N, 3)."""
        x = self.positions if positions is None else np.asarray(positions, dtype=np.float64)
        return float(triangle_areas(x, self.triangles).sum())

    # --- persistence ---------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write the network to an ``.npz`` file (positions, triangles, springs, rest_lengths,
        vertex_kinds)."""
        np.savez(path, positions=self.positions, triangles=self.triangles, springs=self.springs,
                 rest_lengths=self.rest_lengths, vertex_kinds=self.vertex_kinds)

    @classmethod
    def load(cls, path: str | Path) -> ShellNetwork:
        """Read a network written by :meth:`save`, or any ``.npz`` holding at least ``positions``
        and ``triangles`` (the other arrays then take their defaults)."""
        with np.load(path, allow_pickle=False) as data:
            missing = {"positions", "triangles"} - set(data.files)
            if missing:
                raise NetworkError(f"{path}: missing array(s) {sorted(missing)}")
            return cls(**{k: data[k] for k in data.files
                          if k in ("positions", "triangles", "springs", "rest_lengths", "vertex_kinds")})


def _icosahedron() -> tuple[np.ndarray, np.ndarray]:
    """Icosahedron of edge length 2 centred at the origin: (12, 3) vertices, (20, 3) faces."""
    phi = (1 + np.sqrt(5)) / 2
    v = []
    for s1 in (-1, 1):
        for s2 in (-1, 1):
            v += [(0, s1, s2 * phi), (s1, s2 * phi, 0), (s2 * phi, 0, s1)]
    vertices = np.array(v, dtype=np.float64)
    dist = np.linalg.norm(vertices[:, None] - vertices[None], axis=-1)
    adjacent = np.isclose(dist, 2.0)
    faces = [(i, j, k) for i in range(12) for j in range(i + 1, 12) for k in range(j + 1, 12)
             if adjacent[i, j] and adjacent[j, k] and adjacent[i, k]]
    return vertices, orient_outward(vertices, np.array(faces))


def fullerene(bond_5_6: float = BOND_5_6, bond_6_6: float = BOND_6_6) -> ShellNetwork:
    """The paper's triangulated C60: 92 vertices, 270 springs, 180 triangles (Fig. 1, Fig. S1).

    C60 (a truncated icosahedron) is built by placing two atoms on each icosahedron edge at
    fraction t = b56 / (b66 + 2 b56) from either end, so that pentagon edges have length b56
    and the edges shared by two hexagons b66. Each of the 12 pentagons and 20 hexagons then
    gets a vertex at its centroid joined to its corners. Springs fall into four rest-length
    classes (b56, b66, pentagon spoke, hexagon spoke) and triangles into three isosceles area
    classes.

    Vertices 0-59 are the C60 atoms (kind "C60"), 60-71 the pentagon centres ("PEN") and
    72-91 the hexagon centres ("HEX").

    Parameters
    ----------
    bond_5_6, bond_6_6 : float
        C60's bond lengths (length units); defaults :data:`BOND_5_6`, :data:`BOND_6_6`.

    Returns
    -------
    ShellNetwork
        In its ground state (every spring at its rest length, p = 0).

    Examples
    --------
    >>> network = fullerene()
    >>> network.n_vertices, network.n_springs, network.n_triangles
    (92, 270, 180)
    >>> sorted({round(length, 4) for length in network.rest_lengths.tolist()})  # Fig. S1a
    [1.2377, 1.4, 1.4276, 1.455]
    >>> round(network.total_area(), 3)  # ground-state area A (Eq. 2)
    149.579
    """
    if not (bond_5_6 > 0 and bond_6_6 > 0):
        raise NetworkError("bond lengths must be positive")
    ico, faces = _icosahedron()
    t = bond_5_6 / (bond_6_6 + 2 * bond_5_6)
    scale = (bond_6_6 + 2 * bond_5_6) / 2.0
    ico = ico * scale
    atom = {}  # (a, b) -> index of the atom on edge a-b next to a
    atoms = []
    for a in range(12):
        for b in range(12):
            if a != b and np.isclose(np.linalg.norm(ico[a] - ico[b]), 2 * scale):
                atom[a, b] = len(atoms)
                atoms.append(ico[a] + t * (ico[b] - ico[a]))
    polygons = []
    for a in range(12):  # pentagon around icosahedron vertex a, in fan order
        fan = [f for f in faces if a in f]
        nxt = {int(f[(list(f).index(a) + 1) % 3]): int(f[(list(f).index(a) + 2) % 3]) for f in fan}
        ring, b = [], next(iter(nxt))
        for _ in range(5):
            ring.append(atom[a, b])
            b = nxt[b]
        polygons.append(ring)
    for a, b, c in faces:  # hexagon on each icosahedron face
        polygons.append([atom[a, b], atom[b, a], atom[b, c], atom[c, b], atom[c, a], atom[a, c]])
    return polygon_network(np.array(atoms), polygons, ["C60"] * 60, ["PEN"] * 12 + ["HEX"] * 20)


def polygon_network(points: np.ndarray, polygons: Sequence[Sequence[int]], vertex_kinds: Sequence[str] | None = None,
                    centre_kinds: Sequence[str] | None = None, mean_rest_length: float | None = None) -> ShellNetwork:
    """The network of a closed polygonal surface: its corners, one centre per polygon at the
    centroid of its corners, each polygon fanned into triangles around its centre
    (:func:`~openmm_shell.model.polygons.polygon_surface`, whose parameters these are).

    Returns
    -------
    ShellNetwork
        Vertices 0..V-1 are ``points``, V..V+P-1 the polygon centres in polygon order.
    """
    positions, triangles, kinds = polygon_surface(points, polygons, vertex_kinds, centre_kinds, mean_rest_length)
    return ShellNetwork(positions, triangles, vertex_kinds=kinds)


def icosphere(subdivisions: int = 1, radius: float = 4.0) -> ShellNetwork:
    """A geodesic sphere: an icosahedron whose faces are split into 4**subdivisions triangles,
    vertices projected onto a sphere of ``radius`` (length units).

    Sizes: 10 * 4**s + 2 vertices, 30 * 4**s springs, 20 * 4**s triangles.

    Examples
    --------
    >>> sphere = icosphere(2)
    >>> sphere.n_vertices, sphere.n_springs, sphere.n_triangles
    (162, 480, 320)
    >>> round(sphere.total_area() / (4 * 3.141592653589793 * 4.0**2), 4)  # flat faces: below the sphere's
    0.9812
    """
    if int(subdivisions) != subdivisions or subdivisions < 0:
        raise NetworkError(f"subdivisions must be a non-negative integer, got {subdivisions!r}")
    if not radius > 0:
        raise NetworkError(f"radius must be positive, got {radius!r}")
    vertices, faces = _icosahedron()
    vertices = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    for _ in range(int(subdivisions)):
        vertices, faces = _subdivide(vertices, faces)
    return ShellNetwork(vertices * radius, faces)


def _subdivide(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split each face (a, b, c) into (a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca), with
    the unit-sphere midpoints of the edges appended in the order the faces first meet them:
    (N, 3), (F, 3) -> (N + F * 3 / 2, 3), (4F, 3)."""
    n, f = len(vertices), len(faces)
    sides = np.stack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1).reshape(-1, 2)  # ab, bc, ca
    sides = np.sort(sides, axis=1)
    keys, first, inverse = np.unique(sides[:, 0] * n + sides[:, 1], return_index=True, return_inverse=True)
    rank = np.empty(len(keys), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(keys))  # order of first appearance
    ends = np.column_stack([keys // n, keys % n])[np.argsort(rank)]
    mid = vertices[ends[:, 0]] + vertices[ends[:, 1]]
    mid /= np.sqrt(np.einsum("ij,ij->i", mid, mid))[:, None]
    ab, bc, ca = (n + rank[inverse.reshape(f, 3)[:, k]] for k in range(3))
    a, b, c = faces.T
    new = np.stack([np.column_stack(x) for x in ((a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca))], axis=1)
    return np.concatenate([vertices, mid]), new.reshape(-1, 3)
