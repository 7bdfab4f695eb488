"""Relaxation to the inflated steady state (SI "Relaxation to steady state", Fig. S2), and the
runaway of Hookean springs under the same pressure (why the paper uses the cubic law, Eq. 8)."""

import numpy as np
import openmm as mm
import pytest
from openmm import unit

from openmm_shell.model.forces import AREA_GROUP, shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator
from openmm_shell.model.network import fullerene

NETWORK = fullerene()
P0, DT, FRICTION = 0.1, 0.01, 6.0
A0_PAPER = 651.36
RECORD_EVERY = 10  # steps: the area every 0.1 time units


def area_trace(platform: mm.Platform, spring_law: str, n_records: int, every: int = RECORD_EVERY) -> np.ndarray:
    """Total area at t = 0, every*dt, 2*every*dt, ... from the ground state at p = P0 (m = 1, K = 1)."""
    integrator = FrictionLeapfrogIntegrator(DT, FRICTION)
    system = shell_system(NETWORK, mass=1.0, spring_law=spring_law, spring_constant=1.0, pressure=P0, with_area=True)
    context = mm.Context(system, integrator, platform)
    context.setPositions(NETWORK.positions)

    def area() -> float:
        energy = context.getState(getEnergy=True, groups={AREA_GROUP}).getPotentialEnergy()
        return energy.value_in_unit(unit.kilojoule_per_mole)

    areas = [area()]
    for _ in range(n_records):
        integrator.step(every)
        areas.append(area())
    return np.array(areas)


@pytest.fixture(scope="module")
def cubic_trace(reference_platform) -> tuple[np.ndarray, np.ndarray]:
    areas = area_trace(reference_platform, "cubic", 1000)  # 100 time units
    return DT * RECORD_EVERY * np.arange(len(areas)), areas


def first_time_within(t: np.ndarray, areas: np.ndarray, target: float, tolerance: float) -> float:
    inside = np.abs(areas - target) / target < tolerance
    assert inside.any()
    return float(t[np.argmax(inside)])


def test_relaxation_plateau(cubic_trace):
    t, areas = cubic_trace
    assert areas[0] == pytest.approx(NETWORK.total_area(), rel=1e-12)
    plateau = areas[t >= 90].mean()
    assert plateau == pytest.approx(A0_PAPER, rel=1e-2)  # the paper's A0 = 651.36
    assert plateau == pytest.approx(651.08, abs=0.05)  # this network's value (NOTES.md, b56 = 1.455)
    assert np.std(areas[t >= 90]) < 1e-3  # a plateau, not a drift
    # Inflation from rest under constant pressure with friction 6 is overdamped: monotone growth.
    assert np.all(np.diff(areas) > 0)
    assert areas[t == 10.0][0] == pytest.approx(241.83, abs=0.1)  # pinned: midway up the curve


def test_relaxed_fixture_is_the_plateau(relaxed_fullerene, cubic_trace):
    _, areas = cubic_trace
    assert NETWORK.total_area(relaxed_fullerene) == pytest.approx(areas[-1], rel=1e-12)  # same protocol
    assert NETWORK.total_area(relaxed_fullerene) == pytest.approx(651.08, abs=0.05)


def test_relaxation_time(cubic_trace):
    t, areas = cubic_trace
    # The paper: "it takes about 40 - 50 time units to reach a steady state". Within 1 % of
    # A0 = 651.36 first at t = 45.1 (measured), within 0.5 % at 49.2.
    assert 40.0 <= first_time_within(t, areas, A0_PAPER, 1e-2) <= 50.0
    assert 45.0 <= first_time_within(t, areas, A0_PAPER, 5e-3) <= 55.0
    # Within 0.1 % of 651.36 first at t = 60.7 (measured): the plateau, 651.08, lies 0.043 %
    # below the paper's A0, so the last stretch of the exponential approach takes a while.
    assert 55.0 <= first_time_within(t, areas, A0_PAPER, 1e-3) <= 65.0
    # Within 0.1 % of its own plateau first at t = 57.6 (measured): inside the 40-60 window.
    assert 40.0 <= first_time_within(t, areas, areas[-1], 1e-3) <= 60.0
    # Halfway (in area) from the ground state to the plateau at t = 19.5 (measured).
    halfway = areas[0] + 0.5 * (areas[-1] - areas[0])
    assert 17.0 < t[np.argmax(areas > halfway)] < 22.0


def test_hookean_springs_run_away(reference_platform, cubic_trace):
    """Eq. (3) springs under p = 0.1: no steady state, the area grows ever faster and blows up
    (measured: A(10) = 209, A(100) = 905, A(140) = 8699, NaN by t = 150)."""
    areas = area_trace(reference_platform, "linear", 14, every=1000)  # every 10 time units up to 140
    cubic_t, cubic = cubic_trace
    growth_early = areas[2] - areas[1]  # t = 10 -> 20
    growth_late = areas[10] - areas[9]  # t = 90 -> 100
    cubic_late = cubic[cubic_t >= 90][-1] - cubic[cubic_t >= 90][0]
    assert np.all(np.diff(areas) > 0)
    assert growth_late > 2 * growth_early  # accelerating (measured 148 vs 59)
    assert cubic_late < 1e-2  # while the cubic network has stopped
    assert areas[10] > 1.3 * A0_PAPER  # already well past the cubic steady state at t = 100
    assert areas[14] > 5 * A0_PAPER  # and blowing up by t = 140
    assert np.all(np.diff(areas[8:], 2) > 0)  # convex: every interval grows more than the last
