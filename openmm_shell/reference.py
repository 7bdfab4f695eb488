"""An independent NumPy implementation of the model, for cross-checking OpenMM.

Written from the paper's force formulas, not from the OpenMM energy expressions: the spring
force is Eq. (8) (or Eq. 3), the hydrostatic force Eq. (1) summed over the triangles at each
vertex, the update Eqs. (5)-(6), the feedback Eqs. (12)-(13). It shares nothing with
:mod:`openmm_shell.forces` or :mod:`openmm_shell.integrator` but the network's arrays.
"""

from __future__ import annotations

import numpy as np

from openmm_shell.integrator import PressureFeedback
from openmm_shell.network import ShellNetwork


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
    feedback : PressureFeedback, optional
        Pressure from the current area each step, Eqs. (12)-(13).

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
                 feedback: PressureFeedback | None = None) -> None:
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
            self.pressure = float(self.feedback.pressure(self.area()))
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
