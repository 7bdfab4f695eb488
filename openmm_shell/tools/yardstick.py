"""The benchmark's yardstick: the model as a plain compiled scalar loop, outside OpenMM.

``plugin/benchmarks/ShellYardstick.cpp`` is built with the native plugin (same compiler and flags as
its Reference kernels) into ``libOpenMMShellYardstick.so``: R copies of one shell, one after the
other, cubic springs (Eq. 8), pressure forces (Eq. 1) with constant pressure or area feedback
(Eq. 12) and the friction leapfrog (Eqs. 5-6), no excitations and no output. It is what a standalone
program such as the paper authors' would run, so ``openmm-shell bench`` shows it beside the engines.
"""

from __future__ import annotations

import ctypes
import os

import numpy as np

from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import ShellNetwork

LIBRARY = "libOpenMMShellYardstick.so"
_INT, _DOUBLE = ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double)


def _library() -> ctypes.CDLL | None:
    from openmm_shell import native

    path = os.path.join(native.LIBRARY_DIR, LIBRARY) if native.AVAILABLE else ""
    if not os.path.isfile(path):
        return None
    library = ctypes.CDLL(path)
    library.openmmShellYardstick.restype = ctypes.c_double
    library.openmmShellYardstick.argtypes = [
        ctypes.c_int, ctypes.c_int, _DOUBLE, _DOUBLE, ctypes.c_int, _INT, _DOUBLE, _DOUBLE, ctypes.c_int, _INT,
        ctypes.c_double, ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_double,
        ctypes.c_double, ctypes.c_longlong]
    return library


def available() -> bool:
    """Whether the yardstick was built (it is built with the native plugin)."""
    return _library() is not None


def run_yardstick(network: ShellNetwork, start: np.ndarray, replicas: int, steps: int, *, dt: float = 0.01,
                  friction: float = 6.0, mass: float = 1.0, spring_constant: float = 1.0, pressure: float = 0.1,
                  feedback: PressureFeedback | None = None) -> tuple[float, np.ndarray]:
    """Run ``steps`` steps of ``replicas`` copies of one shell from rest.

    Parameters
    ----------
    network : ShellNetwork
    start : ndarray, shape (N, 3), float64
        Start positions of every copy (length).
    replicas, steps : int
    dt, friction, mass, spring_constant, pressure : float
        Delta (time), zeta (mass / time), m, K (energy / length^2), p without feedback
        (energy / length^3).
    feedback : PressureFeedback, optional
        Eq. (12) with its p0, A0 and Amax; ``pressure`` is then ignored.

    Returns
    -------
    seconds : float
        Wall time of the loop (steady clock).
    positions : ndarray, shape (replicas, N, 3), float64
        Final positions.

    Raises
    ------
    RuntimeError
        When the yardstick was not built (no native plugin).
    """
    library = _library()
    if library is None:
        raise RuntimeError(f"the yardstick is built with the native plugin, and {LIBRARY} is not installed")
    n = network.n_vertices
    x = np.ascontiguousarray(np.tile(np.asarray(start, dtype=np.float64), (replicas, 1)))
    v = np.zeros_like(x)
    springs = np.ascontiguousarray(network.springs, dtype=np.intc)
    triangles = np.ascontiguousarray(network.triangles, dtype=np.intc)
    stiffness = np.full(network.n_springs, float(spring_constant))
    rest = np.ascontiguousarray(network.rest_lengths, dtype=np.float64)
    gain, p, a0, amax = 0, float(pressure), 0.0, 1.0
    if feedback is not None:
        gain, p, a0, amax = int(feedback.gain), feedback.p0, feedback.A0, feedback.Amax
    seconds = library.openmmShellYardstick(
        replicas, n, x.ctypes.data_as(_DOUBLE), v.ctypes.data_as(_DOUBLE), network.n_springs,
        springs.ctypes.data_as(_INT), stiffness.ctypes.data_as(_DOUBLE), rest.ctypes.data_as(_DOUBLE),
        network.n_triangles, triangles.ctypes.data_as(_INT), p, gain, a0, amax, dt, friction, mass, steps)
    return float(seconds), x.reshape(replicas, n, 3)
