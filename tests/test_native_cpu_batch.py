"""The CPU platform's ShellForce kernel against the Reference platform's, trajectory by trajectory.

Copies of one shell (an ensemble's replicas) run vectorised over shells (CpuShellBatch, blocks of 8
shells); other systems run shell by shell. Both must give the Reference kernel's positions, energies,
areas and pressures bit for bit, with windows, both feedback signs, both spring laws, a partly
filled last block, springs in no shell, OpenMM's own forces beside it, and parameter changes
mid-run; and they must not depend on the number of threads. Platforms: Reference and CPU.
"""

from __future__ import annotations

import numpy as np
import openmm as mm
import pytest
from openmm import unit

from openmm_shell import native
from openmm_shell.model.network import fullerene, icosphere

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"native plugin not built: {native.UNAVAILABLE_REASON}")

ShellForce = native.ShellForce
NETWORKS = {"fullerene": fullerene(), "icosphere": icosphere(1)}


def add_shell(force: ShellForce, network, offset: int, pressure: float, stiffness: float = 1.0) -> int:
    shell = force.addShell(pressure)
    for a, b, c in (network.triangles + offset).tolist():
        force.addTriangle(shell, a, b, c)
    for (a, b), length in zip((network.springs + offset).tolist(), network.rest_lengths.tolist(), strict=True):
        force.addSpring(a, b, stiffness, length)
    return shell


def build(kinds: list[str], law=ShellForce.Cubic, gains: list[int] | None = None, loose_springs: int = 0,
          harmonic: bool = False, windows: bool = True):
    """A System of shells (one network per entry of ``kinds``), their start positions and the force."""
    force = ShellForce()
    force.setSpringLaw(law)
    force.setExcitation(10.0, 0.5)
    rng = np.random.default_rng(7)
    positions, offset, spring_index = [], 0, 0
    for s, kind in enumerate(kinds):
        network = NETWORKS[kind]
        add_shell(force, network, offset, pressure=0.05 + 0.01 * s, stiffness=1.0 + 0.1 * (s % 3))
        if gains is not None and gains[s] != 0:
            area = network.total_area(network.positions)
            force.setShellFeedback(s, gains[s], 0.1, area, 1.6 * area)
        if windows:
            for w in range(3):  # three windows per shell, on springs and at steps that differ per shell
                on = 20 + 37 * w + 5 * s
                force.addWindow(spring_index + (11 * s + 53 * w) % network.n_springs, on, on + 60)
        positions.append(network.positions * (1.0 + 0.02 * s) + 0.03 * rng.standard_normal(network.positions.shape)
                         + [40.0 * s, 0.0, 0.0])
        offset += network.n_vertices
        spring_index += network.n_springs
    system = mm.System()
    for _ in range(offset + 2 * loose_springs):
        system.addParticle(1.0)
    for i in range(loose_springs):  # pairs of free particles joined by springs in no shell
        a = offset + 2 * i
        force.addSpring(a, a + 1, 0.5, 1.0)
        positions.append(np.array([[-20.0, 3.0 * i, 0.0], [-18.7, 3.0 * i, 0.2]]))
    system.addForce(force)
    if harmonic:
        bond = mm.HarmonicBondForce()
        bond.addBond(0, offset - 1, 0.5, 50.0)
        system.addForce(bond)
    return system, np.concatenate(positions), force


def run(system, x0, platform_name: str, steps: int, threads: str | None = None, change=None):
    properties = {"Threads": threads} if threads else {}
    integrator = native.NativeFrictionLeapfrogIntegrator(0.01, 6.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties)
    assert context.getPlatform().getName() == platform_name
    context.setPositions(x0)
    integrator.step(steps // 2)
    if change is not None:
        change(context)
    integrator.step(steps - steps // 2)
    state = context.getState(getPositions=True, getEnergy=True)
    force = ShellForce.cast(system.getForce(0))
    return (state.getPositions(asNumpy=True).value_in_unit(unit.nanometer),
            state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole),
            np.array(force.getShellAreas(context)), np.array(force.getShellPressures(context)))


def assert_identical(a, b):
    assert np.max(np.abs(a[0] - b[0])) == 0.0
    assert a[1] == b[1]
    np.testing.assert_array_equal(a[2], b[2])
    np.testing.assert_array_equal(a[3], b[3])


CASES = {
    # 13 copies: one full block of 8 and a block of 5; feedback of both signs and none.
    "copies, cubic, feedback": dict(kinds=["fullerene"] * 13, gains=[(-1, 0, 1)[s % 3] for s in range(13)]),
    "copies, hookean": dict(kinds=["fullerene"] * 9, law=ShellForce.Hookean),
    "copies + loose springs + harmonic bond": dict(kinds=["icosphere"] * 6, loose_springs=3, harmonic=True),
    "copies below the batch threshold": dict(kinds=["fullerene"] * 3, gains=[-1, -1, -1]),
    "different shells (shell by shell)": dict(kinds=["fullerene", "icosphere"] * 3, gains=[-1, 1] * 3),
}


@pytest.mark.parametrize("case", list(CASES))
def test_cpu_trajectory_equals_reference(case):
    system, x0, _ = build(**CASES[case])
    reference = run(system, x0, "Reference", 400)
    assert np.max(np.abs(reference[0] - x0)) > 1e-3  # it moved
    assert np.all(np.isfinite(reference[2]))
    assert_identical(run(system, x0, "CPU", 400, threads="1"), reference)


@pytest.mark.parametrize("min_shells", ["1", None])
def test_batched_cpu_does_not_depend_on_thread_count(monkeypatch, min_shells):
    if min_shells is not None:  # the threaded path whatever the default threshold
        monkeypatch.setenv("OPENMM_SHELL_CPU_MIN_SHELLS", min_shells)
    system, x0, _ = build(["fullerene"] * 40, gains=[-1] * 40)
    one = run(system, x0, "CPU", 300, threads="1")
    assert_identical(run(system, x0, "CPU", 300, threads="2"), one)
    assert_identical(run(system, x0, "Reference", 300), one)


def test_batched_cpu_parameter_changes_mid_run_equal_reference():
    """updateParametersInContext mid-run: a spring, a pressure, a feedback and the windows change."""
    def change(context):
        force = ShellForce.cast(context.getSystem().getForce(0))
        p1, p2, _, length = force.getSpringParameters(300)
        force.setSpringParameters(300, p1, p2, 3.0, 0.8 * length)
        force.setShellPressure(2, 0.2)
        force.setShellFeedback(4, -1, 0.12, 650.0, 1000.0)
        force.addWindow(500, context.getStepCount() + 10, context.getStepCount() + 90)
        force.updateParametersInContext(context)

    results = []
    for name in ("Reference", "CPU"):
        system, x0, _ = build(["fullerene"] * 10)
        results.append(run(system, x0, name, 400, threads="1" if name == "CPU" else None, change=change))
    assert results[0][3][2] == 0.2
    assert_identical(results[1], results[0])


def test_batched_cpu_going_back_in_steps_replays_windows():
    """setStepCount back to the start: the windows are evaluated again from the start on CPU too."""
    finals = []
    for name in ("Reference", "CPU"):
        system, x0, _ = build(["fullerene"] * 8)
        integrator = native.NativeFrictionLeapfrogIntegrator(0.01, 6.0)
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName(name))
        context.setPositions(x0)
        context.getIntegrator().step(150)
        context.setStepCount(0)
        context.setPositions(x0)
        context.setVelocitiesToTemperature(0.0)
        context.getIntegrator().step(150)
        finals.append(context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer))
    np.testing.assert_array_equal(finals[1], finals[0])
