"""The native engine's areas and pressures come from the plugin's own evaluation (Reference and CPU
platforms, shell by shell and vectorised over shells) and equal the NumPy reference's at the current
positions to 1e-12, also after steps taken many at a time, and after a change of state."""

from __future__ import annotations

import numpy as np
import openmm as mm
import pytest

from openmm_shell import native
from openmm_shell.engines.native import NativeEngine
from openmm_shell.model.excitations import Excitation, ExcitationTimeline, nonperiodic_onsets
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.model.reference import feedback_pressure, total_area

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"native plugin not built: {native.UNAVAILABLE_REASON}")

NETWORK = fullerene()
DT = 0.01


def numpy_records(engine: NativeEngine, feedback: PressureFeedback) -> tuple[np.ndarray, np.ndarray]:
    """Each replica's area (Eq. 2) and pressure (Eq. 12) from the engine's positions, in NumPy."""
    areas = np.array([total_area(x, NETWORK.triangles) for x in engine.positions()])
    return areas, feedback_pressure(areas, feedback)


@pytest.mark.parametrize("platform, replicas", [("Reference", 3), ("CPU", 3), ("CPU", 11)])
def test_areas_and_pressures_from_the_kernels_equal_numpy(platform, replicas):
    feedback = PressureFeedback("negative", 0.1, 651.0, 1100.0)
    schedule = [ExcitationTimeline.from_onsets(nonperiodic_onsets(0.0, (0.0, 2.0), 20.0, NETWORK.n_springs,
                                                                  np.random.default_rng(3 + r)), 1.0, DT)
                for r in range(replicas)]
    engine = NativeEngine(NETWORK, replicas, mm.Platform.getPlatformByName(platform),
                          {"Threads": "2"} if platform == "CPU" else {},
                          physics=ShellPhysics(feedback=feedback, excitation=Excitation(0.5, 10.0, 1.0), dt=DT),
                          timelines=schedule)
    rng = np.random.default_rng(5)
    engine.set_state(NETWORK.positions * 1.05 + 0.02 * rng.standard_normal((replicas, NETWORK.n_vertices, 3)))
    for steps in (0, 150, 1, 849):
        engine.step(steps)
        areas, pressures = numpy_records(engine, feedback)
        np.testing.assert_allclose(engine.areas(), areas, rtol=1e-12, atol=0)
        np.testing.assert_allclose(engine.pressures(), pressures, rtol=1e-12, atol=0)
    assert np.ptp(engine.areas()) > 1.0  # the replicas differ: each area is its own shell's
    engine.set_state(NETWORK.positions)  # a new state: read again, not the cached values
    np.testing.assert_allclose(engine.areas(), np.full(replicas, total_area(NETWORK.positions, NETWORK.triangles)),
                               rtol=1e-12)
