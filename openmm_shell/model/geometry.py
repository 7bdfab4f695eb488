"""The geometry of a triangulated shell: area vectors and areas of triangles (Eq. 2), spring
lengths, the enclosed volume and the outward orientation. Arrays in, arrays out: no network
object, so that every module of the model can use it."""

from __future__ import annotations

import numpy as np


def triangle_area_vectors(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area vectors a_i n_i of triangles (Eq. 2 summand).

    Parameters
    ----------
    positions : (..., N, 3) float64 array, length units
    triangles : (T, 3) int array of vertex indices

    Returns
    -------
    (..., T, 3) float64 array: 0.5 (b - a) x (c - a), area times outward unit normal.
    """
    a = positions[..., triangles[:, 0], :]
    u = positions[..., triangles[:, 1], :] - a
    v = positions[..., triangles[:, 2], :] - a
    # the cross product by components: np.cross costs several times more on arrays this small
    cross = np.empty_like(u)
    cross[..., 0] = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    cross[..., 1] = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    cross[..., 2] = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return 0.5 * cross


def area_magnitudes(area_vectors: np.ndarray) -> np.ndarray:
    """Triangle areas a_i = ``|a_i n_i|`` of area vectors (..., T, 3): (..., T) float64, length^2.

    The one norm of the package: the engines, the area reporter and :func:`triangle_areas` all
    use it, so that their areas agree to the last bit."""
    return np.linalg.norm(area_vectors, axis=-1)


def triangle_areas(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Areas a_i of triangles, (..., T) float64, length^2 units."""
    return area_magnitudes(triangle_area_vectors(positions, triangles))


def spring_lengths(positions: np.ndarray, springs: np.ndarray) -> np.ndarray:
    """Lengths ``|r_k - r_q|`` of springs, (M,) float64 (positions (..., N, 3) broadcast)."""
    return np.linalg.norm(positions[..., springs[:, 0], :] - positions[..., springs[:, 1], :], axis=-1)


def enclosed_volume(positions: np.ndarray, triangles: np.ndarray) -> float:
    """Volume enclosed by an outward-oriented closed surface, (1/6) sum r_a . (r_b x r_c)."""
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def inverted_triangles(positions: np.ndarray, area_vectors: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Which triangles of each shell point inward: n . (r_a - o) < 0, o the shell's centroid
    (n is perpendicular to the triangle's plane, so any corner r_a gives n . (centroid - o)).

    Parameters
    ----------
    positions : (R, N, 3) float64 array, length units
    area_vectors : (R, T, 3) float64 array, a_i n_i, length^2
    triangles : (T, 3) int array

    Returns
    -------
    (R, T) bool array
        Each row is computed alone (row-wise sums), so one shell's answer does not depend on R.
    """
    offsets = positions[:, triangles[:, 0]] - positions.mean(axis=1)[:, None, :]
    dots = np.einsum("ij,ij->i", area_vectors.reshape(-1, 3), offsets.reshape(-1, 3))
    return dots.reshape(len(positions), -1) < 0


def orient_outward(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Triangles (T, 3) int64 with those whose normal points toward the origin flipped (valid
    for surfaces star-shaped about the origin), for positions (N, 3) float64."""
    normals = triangle_area_vectors(positions, triangles)
    inward = np.einsum("ij,ij->i", normals, positions[triangles].mean(axis=1)) < 0
    triangles = triangles.copy()
    triangles[inward] = triangles[inward][:, ::-1]
    return triangles
