"""An independent NumPy implementation of the model, for cross-checking OpenMM.

Written from the paper's force formulas, not from the OpenMM energy expressions: the spring
force is Eq. (8) (or Eq. 3), the hydrostatic force Eq. (1) summed over the triangles at each
vertex, the update Eqs. (5)-(6), the feedback Eqs. (12)-(13) (:func:`feedback_pressure`). It
shares nothing with :mod:`openmm_shell.model.forces` or :mod:`openmm_shell.model.integrator`: a
feedback is read only for its four numbers (mode, p0, A0, Amax), never for its law.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace
from typing import Protocol

import numpy as np

from openmm_shell.model.excitations import PAPER_EXCITATION, RESTORE, Excitation, ExcitationTimeline, merged_events
from openmm_shell.model.network import ShellNetwork, stack_indices, triangle_areas


class FeedbackParameters(Protocol):
    """The numbers of an area-pressure feedback (e.g. a
    :class:`~openmm_shell.model.integrator.PressureFeedback`): ``mode`` ("negative", "positive" or
    "none"), ``p0`` (energy / length^3), ``A0`` and ``Amax`` (length^2)."""

    mode: str
    p0: float
    A0: float
    Amax: float


def feedback_pressure(area: float | np.ndarray, feedback: FeedbackParameters) -> float | np.ndarray:
    """The pressure of Eq. (12) or Eq. (13) at total area ``area`` (float or (R,) float64, length^2).

    Eq. (12), negative feedback: p = p0 (1 - (A - A0) / (Amax - A0)).
    Eq. (13), positive feedback: p = p0 (1 + (A - A0) / (Amax - A0)).
    Mode "none": p = p0. Returns a float or an (R,) float64 array, energy / length^3.
    """
    growth = (np.asarray(area, dtype=np.float64) - feedback.A0) / (feedback.Amax - feedback.A0)
    if feedback.mode == "negative":
        p = feedback.p0 * (1.0 - growth)  # Eq. (12)
    elif feedback.mode == "positive":
        p = feedback.p0 * (1.0 + growth)  # Eq. (13)
    elif feedback.mode == "none":
        p = np.full_like(growth, feedback.p0)
    else:
        raise ValueError(f"unknown feedback mode {feedback.mode!r}")
    return float(p) if p.ndim == 0 else p


def spring_forces(positions: np.ndarray, springs: np.ndarray, stiffness: np.ndarray,
                  rest_lengths: np.ndarray, spring_law: str = "cubic") -> np.ndarray:
    """Total spring force on each vertex, Eq. (4) with Eq. (8) ("cubic") or Eq. (3) ("linear").

    Parameters
    ----------
    positions : (N, 3) float64, length
    springs : (M, 2) int, vertex pairs (k, q)
    stiffness : (M,) float64, K per spring
    rest_lengths : (M,) float64, l_eq per spring
    spring_law : {"cubic", "linear"}

    Returns
    -------
    (N, 3) float64, force.

    Notes
    -----
    A spring of length exactly r = 0 exerts no force here, as in OpenMM's ``CustomBondForce``
    (which returns zero force at r = 0). The law's magnitude there is finite (K l_eq for the
    cubic law) but its direction r_hat is undefined; 0/0 would give NaN.
    """
    d = positions[springs[:, 0]] - positions[springs[:, 1]]
    r = np.linalg.norm(d, axis=1)
    if spring_law == "cubic":
        magnitude = -stiffness * rest_lengths * (r / rest_lengths - 1.0) ** 3  # Eq. (8)
    elif spring_law == "linear":
        magnitude = -stiffness * (r - rest_lengths)  # Eq. (3)
    else:
        raise ValueError(f"unknown spring_law {spring_law!r}")
    per_length = np.divide(magnitude, r, out=np.zeros_like(r), where=r > 0)  # r = 0: no force, as OpenMM
    f_kq = per_length[:, None] * d
    return _scatter(len(positions), springs[:, 0], f_kq) - _scatter(len(positions), springs[:, 1], f_kq)


def hydrostatic_forces(positions: np.ndarray, triangles: np.ndarray, pressure: float) -> np.ndarray:
    """Eq. (1): F_k = p sum_{triangles i at k} a_i n_i, with a_i n_i = (b - a) x (c - a) / 2.

    positions (N, 3) float64, triangles (T, 3) int outward-oriented; returns (N, 3) float64.
    """
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    area_vectors = 0.5 * np.cross(b - a, c - a)
    n = len(positions)
    total = sum(_scatter(n, triangles[:, i], area_vectors) for i in range(3))
    return pressure * total


def total_area(positions: np.ndarray, triangles: np.ndarray) -> float:
    """A = sum_i a_i (Eq. 2, magnitudes) for positions (N, 3)."""
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


def _scatter(n: int, index: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Sum rows of ``values`` (K, 3) into an (n, 3) array at rows ``index`` (K,)."""
    return np.stack([np.bincount(index, weights=values[:, j], minlength=n) for j in range(3)], axis=1)


class ReferenceShell:
    """The shell integrated in NumPy with the friction leapfrog of Eqs. (5)-(6).

    Parameters
    ----------
    network : ShellNetwork
    spring_law : {"cubic", "linear"}
    spring_constant : float
        K of every spring at the start.
    mass, friction, dt : float
        m, zeta and Delta; gamma = zeta / m.
    pressure : float
        Constant pressure p (ignored when ``feedback`` is given).
    feedback : FeedbackParameters, optional
        Pressure from the current area each step, Eqs. (12)-(13), by :func:`feedback_pressure`.

    Attributes
    ----------
    positions : (N, 3) float64 array, x(n dt)
    velocities : (N, 3) float64 array, v((n - 1/2) dt)
    stiffness, rest_lengths : (M,) float64 arrays, the springs' current K and l_eq
    pressure : float, the pressure of the last force evaluation
    step_count : int
    """

    def __init__(self, network: ShellNetwork, spring_law: str = "cubic", spring_constant: float = 1.0,
                 mass: float = 1.0, friction: float = 6.0, dt: float = 0.01, pressure: float = 0.0,
                 feedback: FeedbackParameters | None = None) -> None:
        self.springs = np.asarray(network.springs)
        self.triangles = np.asarray(network.triangles)
        self.spring_law = spring_law
        self.positions = np.array(network.positions, dtype=np.float64)
        self.velocities = np.zeros_like(self.positions)
        self.stiffness = np.full(network.n_springs, float(spring_constant))
        self.rest_lengths = np.array(network.rest_lengths, dtype=np.float64)
        self.mass, self.friction, self.dt = float(mass), float(friction), float(dt)
        self.pressure = float(pressure)
        self.feedback = feedback
        self.step_count = 0

    def area(self) -> float:
        """Total area of the current positions."""
        return total_area(self.positions, self.triangles)

    def forces(self) -> np.ndarray:
        """Springs + hydrostatic force at the current positions, (N, 3) float64; with feedback
        it first sets ``pressure`` from the current area."""
        if self.feedback is not None:
            self.pressure = float(feedback_pressure(self.area(), self.feedback))
        return (spring_forces(self.positions, self.springs, self.stiffness, self.rest_lengths, self.spring_law)
                + hydrostatic_forces(self.positions, self.triangles, self.pressure))

    def set_spring(self, index: int, stiffness: float, rest_length: float) -> None:
        """Change one spring's K and l_eq (an excitation or its restoration)."""
        self.stiffness[index] = stiffness
        self.rest_lengths[index] = rest_length

    def step(self, n: int = 1) -> None:
        """Advance ``n`` steps of Eqs. (5)-(6)."""
        gamma = self.friction / self.mass
        decay = np.exp(-gamma * self.dt)
        weight = np.exp(-0.5 * gamma * self.dt) * self.dt / self.mass
        for _ in range(n):
            self.velocities = decay * self.velocities + weight * self.forces()
            self.positions = self.positions + self.dt * self.velocities
            self.step_count += 1


class BatchedReference(ReferenceShell):
    """:class:`~openmm_shell.model.reference.ReferenceShell` over R replicas at once: its NumPy
    formulas on the R shells stacked as one (R*N, 3) array, with per-replica feedback and
    per-event excitations (applied at their exact steps, independently of the device windows).

    Parameters
    ----------
    network : ShellNetwork
    replicas : int
    excitation : Excitation
    timelines : sequence of R ExcitationTimeline, optional
    **model
        ``spring_law``, ``spring_constant``, ``mass``, ``friction``, ``dt``, ``pressure``,
        ``feedback`` as for ReferenceShell.

    Attributes
    ----------
    positions, velocities : (R*N, 3) float64 arrays
    pressure : float, or (R,) float64 array with feedback
    """

    def __init__(self, network: ShellNetwork, replicas: int, excitation: Excitation = PAPER_EXCITATION,
                 timelines: Sequence[ExcitationTimeline] = (), **model) -> None:
        n, m = network.n_vertices, network.n_springs
        stacked = SimpleNamespace(  # the arrays of ShellNetwork that ReferenceShell reads
            positions=np.tile(network.positions, (replicas, 1)), n_springs=replicas * m,
            springs=stack_indices(network.springs, replicas, n),
            triangles=stack_indices(network.triangles, replicas, n),
            rest_lengths=np.tile(network.rest_lengths, replicas))
        super().__init__(stacked, **model)
        self.replicas, self.excitation = replicas, excitation
        self.unexcited = (self.stiffness.copy(), self.rest_lengths.copy())
        steps, replica, springs, actions = merged_events(timelines)
        self.actions = (steps, replica * m + springs, actions != RESTORE)

    def replica_areas(self) -> np.ndarray:
        """Total area of each replica, (R,) float64."""
        return triangle_areas(self.positions, self.triangles).reshape(self.replicas, -1).sum(axis=1)

    def forces(self) -> np.ndarray:
        if self.feedback is None:
            return super().forces()
        self.pressure = feedback_pressure(self.replica_areas(), self.feedback)
        per_vertex = np.repeat(self.pressure, len(self.positions) // self.replicas)[:, None]
        return (spring_forces(self.positions, self.springs, self.stiffness, self.rest_lengths, self.spring_law)
                + hydrostatic_forces(self.positions, self.triangles, per_vertex))

    def advance(self, n_steps: int) -> None:
        """``n_steps`` steps, each after applying the excitation actions due at it."""
        steps, bonds, excited = self.actions
        for _ in range(n_steps):
            lo, hi = np.searchsorted(steps, [self.step_count, self.step_count + 1])
            b, on = bonds[lo:hi], excited[lo:hi]
            self.stiffness[b] = np.where(on, self.excitation.stiffness, self.unexcited[0][b])
            self.rest_lengths[b] = np.where(on, self.excitation.length_factor, 1.0) * self.unexcited[1][b]
            self.step(1)


