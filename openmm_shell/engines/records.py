"""The rows an engine records for a run's log: what a row holds (:class:`RowRequest`), a batch of
rows (:class:`Rows`), the one table of bounds a row is checked against (:class:`GuardBounds`), the
flag that sends a replica's row to the run's full checks, and the one text format of a row of
``area.csv`` (:func:`log_header`, :func:`log_row`), which the run's log and
:class:`~openmm_shell.engines.reporters.AreaReporter` both write.

An engine records rows while it steps (:meth:`~openmm_shell.engines.base.Engine.advance`): each
replica's area and pressure as its force applied them, the areas of chosen triangles and the
lengths of chosen springs. A replica is *flagged* in a row when the run's guard
(:class:`~openmm_shell.run.guards.ShellGuard`) might not pass it unchanged: a position, the area or
the pressure not finite, a pressure below the bounds' (a negative one), the area outside the
bounds, or a triangle that points inward. The engine stops after the first row with a flagged
replica, so that the run can check that row in full with the engine at its positions; every other
row is written as it is (a study's hook sees each row with the engine at it, and the engine goes
on). The host engines flag with :func:`flagged_replicas`, the native one in C++ (the plugin's
``ShellRecorder``, handed the same :class:`GuardBounds`), and the guard tests exactly: all three
read that one table.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from openmm_shell.model.geometry import inverted_triangles


@dataclass(frozen=True)
class GuardBounds:
    """The one table of what a logged configuration is checked against: the host engines' flag
    (:func:`flagged_replicas`), the native engine's (the plugin's ``ShellRecorder``, handed these
    values) and the guard's exact test (:class:`~openmm_shell.run.guards.ShellGuard`) all read it,
    the checks through its methods. A configuration passes when its positions and its area are
    finite, its pressure is at least ``min_pressure``, its area lies in [min_area, max_area] and no
    triangle stays inverted too long (the guard's own time bound).

    Every method takes arrays of any number of configurations (or one) and answers for each.

    Attributes
    ----------
    min_area, max_area : float
        Bounds of the total area, length^2.
    min_pressure : float
        The lowest pressure that passes, energy / length^3 (0: a negative pressure fails).
    inversion_margin : float
        The relative margin of the plugin's inward test: it flags a triangle within that margin of
        edge-on (``n . (r_a - o) <= margin * |a_i n_i|_1 * (|r_a|_1 + |o|_1)``, 1-norms), which makes its flag a
        superset of the exact test n . (r_a - o) < 0 of the host
        (:func:`~openmm_shell.model.geometry.inverted_triangles`) whatever the order in which it sums
        the centroid o.
    """

    min_area: float
    max_area: float
    min_pressure: float = 0.0
    inversion_margin: float = 1e-8

    def diverged(self, positions: np.ndarray, areas: np.ndarray | float) -> np.ndarray:
        """Configurations with a position or the area not finite: positions (..., N, 3), areas (...)."""
        return ~np.isfinite(positions).all(axis=(-2, -1)) | ~np.isfinite(areas)

    def below_pressure(self, pressures: np.ndarray | float) -> np.ndarray:
        """Configurations whose pressure is below ``min_pressure`` (a NaN is not)."""
        return np.less(pressures, self.min_pressure)

    def swollen(self, areas: np.ndarray | float) -> np.ndarray:
        """Configurations whose area exceeds ``max_area`` (a NaN does not)."""
        return np.greater(areas, self.max_area)

    def collapsed(self, areas: np.ndarray | float) -> np.ndarray:
        """Configurations whose area is below ``min_area`` (a NaN is not)."""
        return np.less(areas, self.min_area)


@dataclass(frozen=True)
class RowRequest:
    """What a logged row holds beside each replica's area and pressure, and the bounds that flag it.

    Attributes
    ----------
    triangles : (kt,) int64 array
        The network's triangles whose areas a row holds.
    springs : (ks,) int64 array
        The network's springs whose lengths a row holds.
    bounds : GuardBounds
        The run's guard's bounds, which flag a replica (:func:`flagged_replicas`).
    """

    triangles: np.ndarray
    springs: np.ndarray
    bounds: GuardBounds


@dataclass(frozen=True)
class Rows:
    """S recorded rows of R replicas, in step order.

    Attributes
    ----------
    steps : (S,) int64 array
        The step count of each row.
    areas, pressures : (S, R) float64 arrays
        Each replica's total area (length^2) and the pressure acting on it (energy / length^3).
    flagged : (S, R) bool array
        Replicas that the run must check in full (only the last row can have one, unless the rows
        were handed to a hook: :meth:`~openmm_shell.engines.base.Engine.advance`).
    triangle_areas : (S, R, kt) float64 array
        The areas a_i of the requested triangles, length^2.
    spring_lengths : (S, R, ks) float64 array
        The lengths of the requested springs, length.
    error : Exception or None
        What stopped the stepping after these rows (OpenMM refusing a NaN position), to be raised
        once they are written.
    """

    steps: np.ndarray
    areas: np.ndarray
    pressures: np.ndarray
    flagged: np.ndarray
    triangle_areas: np.ndarray
    spring_lengths: np.ndarray
    error: Exception | None = None

    def __len__(self) -> int:
        return len(self.steps)

    @classmethod
    def join(cls, rows: list[Rows], replicas: int, request: RowRequest | None,
             error: Exception | None = None) -> Rows:
        """The rows of several batches, one after the other (none: an empty batch, of no triangle
        and no spring without a request)."""
        if not rows:
            empty = np.empty((0, replicas))
            kt, ks = (0, 0) if request is None else (len(request.triangles), len(request.springs))
            return cls(np.empty(0, np.int64), empty, empty, empty.astype(bool), np.empty((0, replicas, kt)),
                       np.empty((0, replicas, ks)), error)
        return cls(*(np.concatenate([getattr(r, name) for r in rows]) for name in
                     ("steps", "areas", "pressures", "flagged", "triangle_areas", "spring_lengths")), error)

    def __getitem__(self, part: slice) -> Rows:
        """The rows of a slice (without the error)."""
        return Rows(self.steps[part], self.areas[part], self.pressures[part], self.flagged[part],
                    self.triangle_areas[part], self.spring_lengths[part])


def flagged_replicas(positions: np.ndarray, area_vectors: np.ndarray, areas: np.ndarray, pressures: np.ndarray,
                     request: RowRequest, triangles: np.ndarray) -> np.ndarray:
    """Which replicas a row flags (see the module's docstring), found for all replicas at once with the
    guard's own criteria (the request's :class:`GuardBounds` and
    :func:`~openmm_shell.model.geometry.inverted_triangles`), and a pressure that is not finite.

    Parameters
    ----------
    positions : (R, N, 3) float64 array, length
    area_vectors : (R, T, 3) float64 array, the outward a_i n_i of each triangle, length^2
    areas, pressures : (R,) float64 arrays, length^2 and energy / length^3
    request : RowRequest
        Its bounds.
    triangles : (T, 3) int array
        The network's triangles.

    Returns
    -------
    (R,) bool array
    """
    bounds = request.bounds
    flagged = bounds.diverged(positions, areas) | ~np.isfinite(pressures) | bounds.below_pressure(pressures)
    flagged |= bounds.swollen(areas) | bounds.collapsed(areas)
    return flagged | inverted_triangles(positions, area_vectors, triangles).any(axis=1)


def log_header(replicated: bool, triangles: Sequence[int] = (), springs: Sequence[int] = ()) -> str:
    """The header line of ``area.csv``: ``time``, ``replica`` (when ``replicated``, R > 1), ``area``,
    ``pressure``, ``n_excited``, then ``a_<i>`` per logged triangle and ``l_<j>`` per logged spring.

    >>> log_header(True, [0, 7], [3])
    'time,replica,area,pressure,n_excited,a_0,a_7,l_3\\n'
    """
    columns = ["time", *(["replica"] if replicated else []), "area", "pressure", "n_excited"]
    return ",".join(columns + [f"a_{i}" for i in triangles] + [f"l_{j}" for j in springs]) + "\n"


def log_row(time: float, replica: int | None, values: Sequence[float], n_excited: int) -> str:
    """One line of ``area.csv`` (columns of :func:`log_header`): floats are written with ``repr``, so
    that they read back exactly.

    Parameters
    ----------
    time : float
        The row's time (its step times dt), time units.
    replica : int or None
        The replica (None: a run of one shell, no replica column).
    values : sequence of float
        The area (length^2), the pressure (energy / length^3), then the logged triangles' areas
        (length^2) and springs' lengths (length).
    n_excited : int
        Springs excited at that time.

    >>> log_row(0.5, 2, [650.25, 0.1, 2.0], 3)
    '0.5,2,650.25,0.1,3,2.0\\n'
    """
    return (f"{time!r}," + ("" if replica is None else f"{replica},") + f"{values[0]!r},{values[1]!r},{n_excited}"
            + "".join(f",{v!r}" for v in values[2:]) + "\n")
