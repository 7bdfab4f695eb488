"""``openmm-shell tradeoff --stability``: the largest stable time step against the model's parameters.

Bisection on dt of a short single-excitation run of the stiffest spring from the steady state
(stable: no :class:`~openmm_shell.run.guards.BlowUpError`, no NaN, no spring stretched beyond
:data:`STRETCH_BOUND` times its steady length), beside the linear estimate of the stiffest mode (see
:func:`analytic_dt`); and the same spring excited while a neighbour's excitation has stretched it
most, the overlap that sets the limit of long non-periodic runs.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from openmm_shell.model.network import ShellNetwork, spring_lengths
from openmm_shell.model.physics import PAPER_PHYSICS, ShellPhysics
from openmm_shell.tools.bench import relaxed_positions
from openmm_shell.tools.simulate import excitation_trace, simulate, stiffest_spring

#: A run is unstable if a spring grows beyond this many times its steady length. The physical
#: response stays below 2: the excited spring shortens and pulls its neighbours longer, by up to
#: 1.41 x at K_ex = 10 and 1.86 x at K_ex = 100 (measured at dt = 0.01), 1.97 x at length factor 0.01.
STRETCH_BOUND = 3.0
#: Parameters scanned one at a time around the paper's values, as ShellPhysics fields (the
#: excitation's stiffness for "stiffness").
STABILITY_SCAN = {"stiffness": (3.0, 10.0, 30.0, 100.0), "mass": (0.5, 1.0, 2.0, 4.0),
                  "friction": (0.0, 2.0, 6.0, 20.0), "pressure": (0.025, 0.05, 0.1, 0.2)}
#: Scene keys of the scanned parameters (for tables).
SCAN_KEYS = {"stiffness": "excitations.stiffness", "mass": "model.mass", "friction": "model.friction",
             "pressure": "pressure.value"}


def _with(physics: ShellPhysics, name: str, value: float) -> ShellPhysics:
    if name == "stiffness":
        return replace(physics, excitation=replace(physics.excitation, stiffness=value))
    return replace(physics, **{name: value})


def analytic_dt(physics: ShellPhysics, stretch: float) -> tuple[float, float]:
    """Linear stability limit of the friction leapfrog for the excited spring's mode.

    The cubic law U = K l^2 s^4 / 4 (s = r/l - 1, Eq. 8) has curvature d2U/dr2 = 3 K s^2: at the
    onset of an excitation (l = f l_eq, K = K_ex) of a spring at r = l_s, s = l_s/(f l_eq) - 1. Its
    two end vertices move against each other with reduced mass mu = m/2: omega^2 = 3 K_ex s^2 / mu.
    On x'' = -omega^2 x the scheme of Eqs. (5)-(6), with a = exp(-g dt), b = exp(-g dt/2), g = zeta/m,
    is x_{n+1} = (1 + a - b omega^2 dt^2) x_n - a x_{n-1}; its roots stay inside the unit circle
    while b omega^2 dt^2 < 2 (1 + a), i.e. omega dt < 2 sqrt(cosh(g dt / 2)). Without friction this
    is the leapfrog limit dt = 2/omega; friction raises it (and for omega < 0.969 g there is no
    limit at all: the scheme is then stable at every dt).

    Parameters
    ----------
    physics : ShellPhysics
    stretch : float
        l_s / l_eq of the excited spring in the steady state.

    Returns
    -------
    (dt_leapfrog, dt_friction) : floats, time units; 2/omega and the smallest root of
    omega dt = 2 sqrt(cosh(g dt/2)) (inf if none).
    """
    strain = stretch / physics.excitation.length_factor - 1.0
    omega = np.sqrt(3.0 * physics.excitation.stiffness * strain**2 / (physics.mass / 2.0))
    g = physics.friction / physics.mass
    grid = np.linspace(0.0, 50.0 / omega, 200_001)[1:]
    unstable = np.flatnonzero(omega * grid >= 2.0 * np.sqrt(np.cosh(g * grid / 2.0)))
    return float(2.0 / omega), float(grid[unstable[0]]) if unstable.size else float("inf")


#: Largest dt the stability search tries (the excitation lifetime is 1: beyond that nothing is resolved).
MAX_SEARCH_DT = 1.28


def is_stable(network: ShellNetwork, steady: np.ndarray, physics: ShellPhysics, dt: float, onsets: np.ndarray,
              duration: float) -> tuple[bool, str]:
    """Excitations ``onsets`` (time, spring) from ``steady`` at step ``dt`` (instead of
    ``physics.dt``): stable if no guard tripped, nothing is NaN and no spring grew beyond
    :data:`STRETCH_BOUND` times its steady length."""
    run = simulate(network, steady, replace(physics, dt=dt), onsets, duration, dt, np.arange(network.n_springs))
    if not run.stable:
        return False, run.error
    stretch = float(np.max(run.lengths / run.lengths[0]))
    if stretch > STRETCH_BOUND:
        return False, f"a spring reached {stretch:.3g} x its steady length"
    return True, "stable"


def largest_stable_dt(network: ShellNetwork, steady: np.ndarray, physics: ShellPhysics, onsets: np.ndarray,
                      duration: float = 3.0, start: float = 0.005, iterations: int = 6) -> tuple[float, float]:
    """Largest stable dt: doubling from ``start`` to the first unstable step (at most
    :data:`MAX_SEARCH_DT`), then ``iterations`` geometric bisections (precision 2^(1/2^iterations):
    1.1 % for 6). Stability need not be monotone in dt; this finds the first loss on the doubling grid.

    Returns (largest stable, smallest unstable) dt; (MAX_SEARCH_DT, inf) if none was unstable.
    """
    low, high = start, start
    while is_stable(network, steady, physics, high, onsets, duration)[0]:
        low, high = high, 2 * high
        if high > MAX_SEARCH_DT * (1 + 1e-9):
            return low, float("inf")
    if high == start:
        return 0.0, start
    for _ in range(iterations):
        middle = float(np.sqrt(low * high))
        stable = is_stable(network, steady, physics, middle, onsets, duration)[0]
        low, high = (middle, high) if stable else (low, middle)
    return low, high


def prestretched_onsets(network: ShellNetwork, steady: np.ndarray, spring: int, dt: float = 0.01
                        ) -> tuple[np.ndarray, float]:
    """The worst overlap of two excitations seen in long runs: a neighbour of ``spring`` excited first,
    then ``spring`` when that has stretched it most. Tries every nearest-neighbour spring (1 time unit
    at ``dt``).

    Returns (2, 2) onsets [(0, neighbour), (t_peak, spring)] and l(t_peak) / l_eq of ``spring``.
    """
    best = (0.0, 0.0, -1)
    for neighbour in network.spring_neighbors(spring):
        run = excitation_trace(network, steady, replace(PAPER_PHYSICS, dt=dt), int(neighbour), 1.0, springs=[spring])
        k = int(np.argmax(run.lengths[:, 0]))
        best = max(best, (float(run.lengths[k, 0]), float(run.times[k]), int(neighbour)))
    length, time_, neighbour = best
    return np.array([[0.0, neighbour], [time_, spring]]), length / network.rest_lengths[spring]


def _stability_row(network: ShellNetwork, steady: np.ndarray, physics: ShellPhysics, onsets: np.ndarray, stretch: float,
                   duration: float, **labels: Any) -> dict[str, Any]:
    leapfrog, with_friction = analytic_dt(physics, stretch)
    low, high = largest_stable_dt(network, steady, physics, onsets, duration)
    return {**labels, "spring": int(onsets[-1, 1]), "onset_strain": stretch / physics.excitation.length_factor - 1.0,
            "dt_leapfrog": leapfrog, "dt_friction": with_friction, "dt_stable": low, "dt_unstable": high,
            "measured_over_analytic": low / with_friction}


def stability_rows(network: ShellNetwork, scan: dict[str, tuple[float, ...]] = STABILITY_SCAN,
                   duration: float = 3.0) -> list[dict[str, Any]]:
    """The stability map: for each scanned parameter value (others at the paper's), the measured
    largest stable dt of the stiffest spring's single excitation beside :func:`analytic_dt`; and a
    last row at the paper's values for the same spring excited while a neighbour's excitation has
    stretched it most (:func:`prestretched_onsets`)."""
    rows, steady_states = [], {}
    for name, values in scan.items():
        for value in values:
            physics = _with(PAPER_PHYSICS, name, value)
            if physics.pressure not in steady_states:
                steady_states[physics.pressure] = relaxed_positions(network, physics.pressure)
            steady = steady_states[physics.pressure]
            spring = stiffest_spring(network, steady)
            stretch = float(spring_lengths(steady, network.springs[[spring]])[0] / network.rest_lengths[spring])
            rows.append(_stability_row(network, steady, physics, np.array([[0.0, spring]]), stretch, duration,
                                       parameter=SCAN_KEYS[name], value=value))
    steady = steady_states.get(PAPER_PHYSICS.pressure, None)
    steady = relaxed_positions(network) if steady is None else steady
    onsets, stretch = prestretched_onsets(network, steady, stiffest_spring(network, steady))
    rows.append(_stability_row(network, steady, PAPER_PHYSICS, onsets, stretch, duration + onsets[-1, 0],
                               parameter=f"neighbour {int(onsets[0, 1])} excited {onsets[-1, 0]:g} before", value=""))
    return rows

