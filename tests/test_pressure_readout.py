"""The pressure an engine logs is the one its force applies, read from the OpenMM Context, not a
law recomputed on the host (the per-event and windowed engines, on the Reference and CPU
platforms; the native engine's read-out is tested in tests/test_native_records.py).

The value the force applies, read here without the engine's read-out: the per-event engine's
pressure parameter after the next step (the integrator sets it from the area at the start of
that step), the windowed engine's probes (the x coordinate its hydrostatic force reads). The
host's law of the logged area differs from it in the last bits (the device sums the triangle
areas in another order), so an engine that recomputed the law from an area fails the exact
comparisons.
"""

from __future__ import annotations

import numpy as np
import openmm as mm
import pytest

from openmm_shell.engines import ENGINES
from openmm_shell.model.excitations import Excitation, ExcitationTimeline, periodic_onsets
from openmm_shell.model.forces import PRESSURE
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics

NETWORK = fullerene()
FEEDBACK = PressureFeedback("negative", 0.1, 651.0, 1100.0)
EXCITATION = Excitation(0.5, 10.0, 1.0)
DT, ROWS = 0.01, 40
#: The most the device's total area (the area read-out's sum) and the host's (NumPy's sum of
#: :func:`~openmm_shell.model.geometry.area_magnitudes`) may differ, relative: two sums of T
#: positive triangle areas in different orders, each within (T - 1) u of the exact sum (u = eps / 2),
#: and each term rounded differently (observed on the fullerene: up to 25 ulp of the area, 4e-15).
AREA_RELATIVE = NETWORK.n_triangles * np.finfo(float).eps
ENGINE_NAMES = ["per-event", "windowed"]
PLATFORMS = ["Reference", "CPU"]


def platform(name: str) -> mm.Platform:
    if name not in [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]:
        pytest.skip(f"OpenMM has no {name} platform here")
    return mm.Platform.getPlatformByName(name)


def stretched(name: str, platform_name: str, feedback: PressureFeedback | None, relaxed: np.ndarray):
    """An engine whose shells start 10 % larger than the relaxed fullerene (area about 788) and
    relax, with excitations every 0.05 time units (replica r's from r * 0.02), so that each row's
    area and pressure are new: per-event one replica, windowed two."""
    replicas = 1 if name == "per-event" else 2
    timelines = [ExcitationTimeline.from_onsets(periodic_onsets(0.02 * r, 0.05, ROWS * DT, NETWORK.n_springs,
                                                                np.random.default_rng(r)), EXCITATION.lifetime, DT)
                 for r in range(replicas)]
    engine = ENGINES[name](NETWORK, replicas, platform(platform_name),
                           physics=ShellPhysics(feedback=feedback, excitation=EXCITATION, dt=DT), timelines=timelines)
    engine.set_state(1.1 * relaxed)
    return engine


def law_tolerance(feedback: PressureFeedback, areas: np.ndarray, pressures: np.ndarray) -> np.ndarray:
    """How far a pressure applied from the device's area may be from the law of the host's area
    ``areas``: the law's slope |g| p0 / (Amax - A0) times :data:`AREA_RELATIVE` of the area, and
    2 ulp of the pressure for the law's own rounding (in ulp of the pressure: up to about 500 for
    the fullerene near A0, where the slope turns one ulp of the area into two of the pressure)."""
    slope = abs(feedback.gain) * feedback.p0 / (feedback.Amax - feedback.A0)
    return slope * AREA_RELATIVE * areas + 2 * np.spacing(pressures)


def applied_by_next_step(engine) -> np.ndarray:
    """Step once; the pressure of each replica that this step's force used: (R,) float64."""
    if engine.name == "windowed":
        x = engine.context.getState(getPositions=True).getPositions(asNumpy=True)._value
        used = np.array(x[engine.replicas * NETWORK.n_vertices:, 0])
        engine.step(1)
        return used
    engine.step(1)
    return np.array([engine.context.getParameter(PRESSURE)])


def rows(engine) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:data:`ROWS` logged rows, one per step: areas, pressures and the applied pressures, (ROWS, R) each."""
    logged = []
    for _ in range(ROWS):
        areas, pressures = engine.row_values(engine.area_vectors(engine.positions()))
        logged.append((areas, pressures, applied_by_next_step(engine)))
    return tuple(np.array(column) for column in zip(*logged, strict=True))


@pytest.mark.parametrize("platform_name", PLATFORMS)
@pytest.mark.parametrize("name", ENGINE_NAMES)
def test_logged_pressure_is_the_applied_one_and_the_law_of_the_logged_area(relaxed_fullerene, name, platform_name):
    """Every row's pressure equals, bit for bit, the one the next step's force used, and the
    feedback law of the row's area to :func:`law_tolerance`; the host's law of that area is not
    the applied value in every row (so the exact comparison tells them apart)."""
    areas, pressures, applied = rows(stretched(name, platform_name, FEEDBACK, relaxed_fullerene))
    np.testing.assert_array_equal(pressures, applied)
    law = FEEDBACK.pressure(areas)
    assert np.all(np.abs(pressures - law) <= law_tolerance(FEEDBACK, areas, pressures))
    assert np.any(law != applied)
    assert np.all(np.diff(pressures, axis=0) != 0)  # a new pressure every row


@pytest.mark.parametrize("platform_name", PLATFORMS)
@pytest.mark.parametrize("name", ENGINE_NAMES)
def test_without_feedback_the_logged_pressure_is_p(relaxed_fullerene, name, platform_name):
    """Without feedback every row's pressure is the constant p = 0.1, the one the force applied."""
    areas, pressures, applied = rows(stretched(name, platform_name, None, relaxed_fullerene))
    np.testing.assert_array_equal(pressures, np.full_like(areas, 0.1))
    np.testing.assert_array_equal(applied, pressures)


@pytest.mark.parametrize("name", ENGINE_NAMES)
def test_logged_pressure_is_not_a_law_of_the_area_vectors_given(relaxed_fullerene, name):
    """Reference platform: area vectors of another shape (2 % larger) change the logged areas,
    not the pressures, which stay the Context's (a law of the given area is 3e-4 higher)."""
    engine = stretched(name, "Reference", FEEDBACK, relaxed_fullerene)
    engine.step(5)
    vectors = engine.area_vectors(engine.positions())
    areas, pressures = engine.row_values(vectors)
    larger_areas, same_pressures = engine.row_values(1.02**2 * vectors)
    np.testing.assert_allclose(larger_areas, 1.02**2 * areas, rtol=1e-14)
    np.testing.assert_array_equal(same_pressures, pressures)
    assert np.all(np.abs(FEEDBACK.pressure(larger_areas) - pressures) > 1e-4)
    np.testing.assert_array_equal(pressures, applied_by_next_step(engine))


def test_per_event_pressure_follows_the_integrators_feedback(relaxed_fullerene):
    """Reference platform: a feedback changed on the integrator (``setFeedback``) is the one
    logged, as the next step applies it, not the one the engine was built with."""
    engine = stretched("per-event", "Reference", FEEDBACK, relaxed_fullerene)
    engine.step(5)
    changed = PressureFeedback("positive", 0.08, 600.0, 1000.0)
    engine.integrator.setFeedback(changed)
    areas, pressures = engine.row_values(engine.area_vectors(engine.positions()))
    np.testing.assert_array_equal(pressures, applied_by_next_step(engine))
    assert np.all(np.abs(pressures - changed.pressure(areas)) <= law_tolerance(changed, areas, pressures))
    assert abs(pressures[0] - FEEDBACK.pressure(areas[0])) > 1e-3


def test_windowed_pressure_is_the_probes(relaxed_fullerene):
    """Reference platform: pressures written into the probes (off the law) are the ones logged."""
    engine = stretched("windowed", "Reference", FEEDBACK, relaxed_fullerene)
    engine.step(5)
    x = engine.context.getState(getPositions=True).getPositions(asNumpy=True)._value
    x[engine.replicas * NETWORK.n_vertices:, 0] = [0.0731, 0.0412]
    engine.context.setPositions(x)
    _, pressures = engine.row_values(engine.area_vectors(engine.positions()))
    np.testing.assert_array_equal(pressures, [0.0731, 0.0412])
