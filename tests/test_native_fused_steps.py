"""Many steps per call on the CPU platform against the Reference platform's step-by-step kernels.

A System of replica shells and nothing else is stepped by ``FrictionLeapfrogIntegrator.step(k)`` block
by block on the CPU platform, each thread taking its blocks through all k steps. The end states
(positions, velocities, areas and pressures of the last evaluation) must equal the Reference
platform's bit for bit, with windows, feedback, thermal noise and a partly filled last block, for
any split of the steps into calls and any number of threads; Systems it does not handle (a particle
outside the shells, another force) step as before. Platforms: Reference and CPU.
"""

from __future__ import annotations

import numpy as np
import openmm as mm
import pytest
from native_systems import build
from openmm import unit

from openmm_shell import native

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"native plugin not built: {native.UNAVAILABLE_REASON}")


def end_state(system, x0, platform_name: str, chunks: list[int], threads: str = "1", kT: float = 0.3):
    """Positions and velocities (nm, nm/ps) after the steps of ``chunks`` (one step(k) call each), and
    the areas and pressures the kernel recorded in its last evaluation (no evaluation after the steps)."""
    integrator = native.NativeFrictionLeapfrogIntegrator(0.01, 6.0)
    integrator.setTemperature(kT)
    integrator.setNoiseSeed(11)
    properties = {"Threads": threads} if platform_name == "CPU" else {}
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties)
    context.setPositions(x0)
    for k in chunks:
        integrator.step(k)
    force = native.ShellForce.cast(system.getForce(0))
    areas, pressures = np.array(force.getShellAreas(context)), np.array(force.getShellPressures(context))
    state = context.getState(getPositions=True, getVelocities=True)
    assert context.getStepCount() == sum(chunks)
    assert state.getTime().value_in_unit(unit.picosecond) == pytest.approx(0.01 * sum(chunks), rel=1e-12)
    return (state.getPositions(asNumpy=True).value_in_unit(unit.nanometer),
            state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond), areas, pressures)


def assert_identical(a, b):
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("kT", [0.0, 0.3])
def test_fused_steps_equal_reference_step_by_step(kT):
    """13 fullerenes (a full block of 8 and a block of 5), feedback of both signs, windows that open
    and close inside one call: any split of 300 steps and 1 or 2 threads give Reference's bits."""
    system, x0, _ = build(["fullerene"] * 13, gains=[(-1, 0, 1)[s % 3] for s in range(13)])
    reference = end_state(system, x0, "Reference", [1] * 300, kT=kT)
    assert np.max(np.abs(reference[0] - x0)) > 1e-3  # it moved
    for chunks, threads in (([300], "1"), ([300], "2"), ([37, 1, 200, 62], "2"), ([1] * 300, "1")):
        assert_identical(end_state(system, x0, "CPU", chunks, threads, kT=kT), reference)


def test_noise_of_fused_steps_is_thermal():
    """The noise reaches the shells: with kT > 0 the end state differs from the athermal one."""
    system, x0, _ = build(["fullerene"] * 8)
    athermal = end_state(system, x0, "CPU", [100], kT=0.0)
    thermal = end_state(system, x0, "CPU", [100], kT=0.3)
    assert np.max(np.abs(thermal[1] - athermal[1])) > 1e-2


def test_systems_the_fused_steps_do_not_handle_step_as_before():
    """A free particle beside the shells, or a CMMotionRemover: CPU still equals Reference."""
    system, x0, _ = build(["fullerene"] * 9)
    system.addParticle(1.0)
    x_free = np.concatenate([x0, [[-30.0, 0.0, 0.0]]])
    assert_identical(end_state(system, x_free, "CPU", [150], "2"), end_state(system, x_free, "Reference", [150]))
    system, x0, _ = build(["fullerene"] * 9)
    system.addForce(mm.CMMotionRemover(7))
    assert_identical(end_state(system, x0, "CPU", [150], "2"), end_state(system, x0, "Reference", [150]))
