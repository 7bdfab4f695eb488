"""Shells from mesh files: any closed triangulated surface that ``meshio`` reads (PLY, OBJ, STL,
OFF, VTK/VTU, Gmsh, ...).

:func:`read_mesh` takes the file's triangles (line and vertex cells, such as Gmsh's physical
curves and points, are ignored; points no triangle uses are dropped), makes springs of the
triangle edges at the file's lengths times ``scale``, and turns a consistently oriented surface
outward. A surface that cannot be a shell is refused with one line naming the face (its index
among the file's triangles) or the edge (a pair of the file's point indices) at fault.
:func:`write_mesh` writes a network (or a configuration of it) back.
"""

from __future__ import annotations

import contextlib
import io
from functools import lru_cache
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from openmm_shell.model.network import NetworkError, ShellNetwork, enclosed_volume, triangle_areas
from openmm_shell.model.surface import check_closed_oriented, directed_edges

#: meshio's 2-D cell types other than triangles: a file holding them is refused (not split).
POLYGON_CELLS = ("quad", "quad8", "quad9", "polygon", "triangle6", "triangle7")
#: VTK's XML formats, whose headers declare the mesh's size (:func:`vtk_xml_size`).
VTK_XML = (".vtu", ".vtp")


def read_triangles(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The points (N, 3) float64 and triangles (T, 3) int64 of a mesh file, as meshio reads them
    (read-only arrays; a file is read once per process while its size and time stamp stay).

    Raises
    ------
    NetworkError
        A file meshio cannot read, one without triangles or with other polygons, or 2-D points.
    """
    stat = Path(path).stat()
    return _read_triangles(str(Path(path).resolve()), stat.st_size, stat.st_mtime_ns)


@lru_cache(maxsize=2)
def _read_triangles(path: str, size: int, mtime_ns: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`read_triangles` of a file of this ``size`` and ``mtime_ns`` (the cache key)."""
    import meshio

    said = io.StringIO()  # meshio prints its readers' errors and warnings: they go into the one-line error
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            mesh = meshio.read(path)
    except (Exception, SystemExit) as exc:  # meshio raises ReadError, KeyError... by format; its PLY reader exits
        detail = " ".join(said.getvalue().split()) or f"{type(exc).__name__}: {exc}"
        raise NetworkError(f"{path}: cannot read as a mesh: {detail}") from None
    others = sorted({block.type for block in mesh.cells if block.type in POLYGON_CELLS})
    if others:
        raise NetworkError(f"{path}: holds {', '.join(others)} faces; only triangles make a shell")
    blocks = [block.data for block in mesh.cells if block.type == "triangle"]
    if not blocks:
        raise NetworkError(f"{path}: holds no triangles")
    points = np.asarray(mesh.points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise NetworkError(f"{path}: points must be 3-D, got shape {points.shape}")
    triangles = np.concatenate(blocks).astype(np.int64)
    for array in (points, triangles):
        array.setflags(write=False)
    return points, triangles


def check_mesh(points: np.ndarray, triangles: np.ndarray) -> bool:
    """Refuse a triangle mesh that cannot be a shell, naming the face or edge; True if it is
    consistently oriented but inward (its faces must all be flipped).

    Parameters
    ----------
    points : (N, 3) float64 array, length units
    triangles : (T, 3) int64 array of indices into ``points``, all of them used

    Raises
    ------
    NetworkError
        In this order: a degenerate face (repeated vertex or zero area), two faces on the same
        three vertices (duplicated), coincident points, an edge of one face only (open), an edge
        of three or more faces (non-manifold edge), two faces that run along their shared edge
        the same way (inconsistent orientation), a non-manifold vertex, Euler characteristic != 2.
        Edges are checked before vertices: a non-manifold edge before an open one.
    """
    t = triangles
    repeats = np.flatnonzero((t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 0] == t[:, 2]))
    if repeats.size:
        face = tuple(map(int, t[repeats[0]]))
        raise NetworkError(f"face {int(repeats[0])} {face} is degenerate: it repeats a vertex")
    areas = triangle_areas(points, t)
    flat = np.flatnonzero(areas <= 1e-12 * areas.max())
    if flat.size:
        raise NetworkError(f"face {int(flat[0])} {tuple(map(int, t[flat[0]]))} is degenerate: zero area")
    n = len(points)
    _first_repeat(np.sort(t, axis=1), "faces {} and {} are the same triangle (a duplicated face)")
    _first_repeat(points, "points {} and {} coincide (a duplicated vertex)")
    undirected = np.sort(directed_edges(t), axis=1)
    keys = undirected[:, 0] * n + undirected[:, 1]
    order = np.argsort(keys, kind="stable")
    keys_sorted = keys[order]
    starts = np.flatnonzero(np.concatenate([[True], keys_sorted[1:] != keys_sorted[:-1]]))
    counts = np.diff(np.append(starts, len(keys)))
    faces = order % len(t)
    for count, problem in ((3, "non-manifold edge {}: shared by faces {}"),
                           (1, "the surface is open: edge {} belongs to face {} only")):
        hit = np.flatnonzero(counts == 1) if count == 1 else np.flatnonzero(counts >= 3)
        if hit.size:
            k = starts[hit[0]]
            edge = tuple(map(int, undirected[order[k]]))
            shared = ", ".join(str(int(f)) for f in np.sort(faces[k:k + counts[hit[0]]]))
            raise NetworkError(problem.format(edge, shared))
    directed = directed_edges(t)
    same_way = directed[order[starts], 0] == directed[order[starts + 1], 0]
    if same_way.any():
        k = starts[np.flatnonzero(same_way)[0]]
        edge = tuple(map(int, undirected[order[k]]))
        pair = sorted((int(faces[k]), int(faces[k + 1])))
        raise NetworkError(f"inconsistent orientation: faces {pair[0]} and {pair[1]} run along edge {edge} "
                           "the same way")
    check_closed_oriented(t, n, NetworkError)
    euler = n - len(starts) + len(t)
    if euler != 2:
        raise NetworkError(f"Euler characteristic is {euler} (genus {(2 - euler) // 2}): a shell needs 2, a sphere's")
    return enclosed_volume(points, t) < 0


def _first_repeat(rows: np.ndarray, message: str) -> None:
    """Raise NetworkError(message.format(i, j)) for the first two equal rows i < j of ``rows``."""
    order = np.lexsort(rows.T[::-1])
    same = np.flatnonzero(np.all(rows[order[1:]] == rows[order[:-1]], axis=1))
    if same.size:
        i, j = sorted((int(order[same[0]]), int(order[same[0] + 1])))
        raise NetworkError(message.format(i, j))


def read_mesh(path: str | Path, scale: float = 1.0) -> ShellNetwork:
    """The shell network of a closed triangulated surface in a mesh file.

    Parameters
    ----------
    path : str or Path
        Any format meshio reads, chosen by the file's extension.
    scale : float, > 0
        Factor on every length: positions and rest lengths are the file's times ``scale``.

    Returns
    -------
    ShellNetwork
        Vertices: the file's points that triangles use, in file order; triangles: the file's,
        all flipped if the surface was oriented inward; springs: the triangle edges, at rest at
        their lengths.
    """
    if not scale > 0:
        raise NetworkError(f"scale must be positive, got {scale!r}")
    points, triangles = read_triangles(path)
    if triangles.min() < 0 or triangles.max() >= len(points):
        raise NetworkError(f"{path}: a face refers to a point index out of range")
    used = np.zeros(len(points), dtype=bool)
    used[triangles.ravel()] = True
    renumber = np.cumsum(used) - 1
    points, triangles = points[used], renumber[triangles]
    try:
        inward = check_mesh(points, triangles)
    except NetworkError as exc:
        raise NetworkError(f"{path}: {exc} ({index_note(path, bool(used.all()))})") from None
    if inward:
        triangles = triangles[:, ::-1].copy()
    return ShellNetwork(points * scale, triangles)


#: Mesh formats whose files number their points from 1 (Wavefront OBJ, Medit .mesh).
ONE_BASED = (".obj", ".mesh")


def index_note(path: str | Path, all_points_used: bool) -> str:
    """How :func:`read_mesh`'s messages number faces and points: from 0, faces in file order, points
    among those the faces use when the file has others; for a 1-based format, how to find them there."""
    note = "0-based indices" + ("" if all_points_used else ", points counted among those the faces use")
    if Path(path).suffix.lower() in ONE_BASED:
        note += f"; add 1 for the numbers in the {Path(path).suffix.lower()} file, which counts from 1"
    return note


def write_mesh(network: ShellNetwork, path: str | Path, positions: np.ndarray | None = None) -> None:
    """Write the shell's triangles at ``positions`` (N, 3), default the ground state, to any
    format meshio writes (by extension); :func:`read_mesh` reads it back to the same network."""
    import meshio

    x = network.positions if positions is None else np.asarray(positions, dtype=np.float64)
    meshio.write(path, meshio.Mesh(x, [("triangle", np.asarray(network.triangles, dtype=np.int32))]))


def mesh_size(path: str | Path) -> tuple[float, float, float]:
    """(vertices, springs, triangles) of a mesh file's shell, read without the checks: the points
    its triangles use, 3T/2 edges and T triangles. A VTK XML file (``.vtu``, ``.vtp``) is sized
    from its header (its points and cells, an upper bound) without decompressing its data, so a
    small compressed file that declares a huge mesh is refused before it is read."""
    if Path(path).suffix.lower() in VTK_XML:
        declared = vtk_xml_size(path)
        if declared is not None:
            points, cells = declared
            return points, 1.5 * cells, cells
    points, triangles = read_triangles(path)
    return float(len(np.unique(triangles))), 1.5 * len(triangles), float(len(triangles))


def vtk_xml_size(path: str | Path) -> tuple[float, float] | None:
    """(points, cells) that the pieces of a VTK XML file declare, read from the opening tags of
    its ``Piece`` elements (inline data is parsed as text, not decoded; appended data is not
    read); None if the file is not such XML."""
    points = cells = 0.0
    try:
        for _, element in ElementTree.iterparse(path, events=("start",)):
            if element.tag == "AppendedData":
                break
            if element.tag == "Piece":
                points += float(element.get("NumberOfPoints", 0))
                cells += sum(float(element.get(key, 0)) for key in ("NumberOfCells", "NumberOfPolys", "NumberOfStrips"))
    except (ElementTree.ParseError, OSError, ValueError):  # raw appended data is not XML: the pieces came before
        pass
    return (points, cells) if points or cells else None
