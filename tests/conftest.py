"""Shared fixtures: the Reference platform and the fullerene relaxed at p0 = 0.1."""

import numpy as np
import openmm as mm
import pytest

from openmm_shell.engines import equilibrated_shell
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics

#: Relaxation protocol of Fig. S2: p0 = 0.1, dt = 0.01, friction 6, m = 1, cubic springs, K = 1.
RELAX_PRESSURE, RELAX_DT, RELAX_FRICTION, RELAX_STEPS = 0.1, 0.01, 6.0, 10_000


#: The memory every test's run sees (the machine size CI has), so that no result depends on what
#: happens to be free on the machine at the moment of the call.
TEST_MEMORY_BYTES = 24 * 2**30


@pytest.fixture(scope="session", autouse=True)
def fixed_available_memory():
    """``resources.available_bytes`` pinned to :data:`TEST_MEMORY_BYTES` for the whole session:
    the memory refusal of a scene is the same in every call (hypothesis replays examples)."""
    from openmm_shell.run import resources

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(resources, "available_bytes", lambda: TEST_MEMORY_BYTES)
        yield


@pytest.fixture(scope="session")
def reference_platform() -> mm.Platform:
    """OpenMM's double-precision Reference platform (always named explicitly)."""
    return mm.Platform.getPlatformByName("Reference")


@pytest.fixture(scope="session")
def relaxed_fullerene(reference_platform) -> np.ndarray:
    """(92, 3) float64 positions of the fullerene after 100 time units at p = 0.1 from its
    ground state (total area about 651.08). Read-only."""
    physics = ShellPhysics(friction=RELAX_FRICTION, dt=RELAX_DT, pressure=RELAX_PRESSURE)
    positions, _ = equilibrated_shell(fullerene(), RELAX_STEPS, reference_platform, physics=physics)
    positions.setflags(write=False)
    return positions


def pytest_report_header(config) -> list[str]:
    """Say at the top of every run whether the paper's decay-time checks are in it."""
    from openmm_shell import native

    if native.AVAILABLE:
        return ["native plugin: built; the paper's decay times (tests/test_statistics_slow.py) run by default"]
    return [f"native plugin: not built ({native.UNAVAILABLE_REASON}); the paper's decay times "
            "(tests/test_statistics_slow.py) are marked slow: run them with -m slow"]
