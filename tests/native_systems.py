"""Systems of native ShellForce shells for the platform-against-Reference tests
(test_native_cpu_batch, test_native_opencl): several shells with windows, feedback, loose springs
and OpenMM's own forces beside them, and a runner that returns a trajectory's end state.
"""

from __future__ import annotations

import numpy as np
import openmm as mm
from openmm import unit

from openmm_shell import native
from openmm_shell.model.network import fullerene, icosphere

ShellForce = native.ShellForce
NETWORKS = {"fullerene": fullerene(), "icosphere": icosphere(1)}


def add_shell(force: ShellForce, network, offset: int, pressure: float, stiffness: float = 1.0) -> int:
    shell = force.addShell(pressure)
    force.addTriangles(shell, network.triangles + offset)
    force.addSprings(network.springs + offset, np.full(network.n_springs, stiffness), network.rest_lengths)
    return shell


def build(kinds: list[str], law=None, gains: list[int] | None = None, loose_springs: int = 0,
          harmonic: bool = False, windows: bool = True):
    """A System of shells (one network per entry of ``kinds``), their start positions and the force."""
    force = ShellForce()
    force.setSpringLaw(ShellForce.Cubic if law is None else law)
    force.setExcitation(10.0, 0.5)
    rng = np.random.default_rng(7)
    positions, offset, spring_index = [], 0, 0
    for s, kind in enumerate(kinds):
        network = NETWORKS[kind]
        add_shell(force, network, offset, pressure=0.05 + 0.01 * s, stiffness=1.0 + 0.1 * (s % 3))
        if gains is not None and gains[s] != 0:
            area = network.total_area(network.positions)
            force.setShellFeedback(s, gains[s], 0.1, area, 8.0 * area)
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


def run(system, x0, platform_name: str, steps: int, properties: dict[str, str] | None = None, change=None):
    """Positions (nm), energy (kJ/mol), shell areas and pressures after ``steps`` steps of the native
    leapfrog (dt 0.01, zeta 6) on the named platform; ``change(context)`` is called halfway."""
    integrator = native.FrictionLeapfrogIntegrator(0.01, 6.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties or {})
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


def change_parameters(feedback_shell: int):
    """A ``change(context)`` for :func:`run`: updateParametersInContext after changing spring 300
    (K 3, rest length x 0.8), shell 2's pressure (0.2), the feedback of ``feedback_shell``
    (negative, p0 0.12, A0 650, Amax 1000) and adding a window of spring 500 10 steps ahead."""
    def change(context):
        force = ShellForce.cast(context.getSystem().getForce(0))
        p1, p2, _, length = force.getSpringParameters(300)
        force.setSpringParameters(300, p1, p2, 3.0, 0.8 * length)
        force.setShellPressure(2, 0.2)
        force.setShellFeedback(feedback_shell, -1, 0.12, 650.0, 1000.0)
        force.addWindow(500, context.getStepCount() + 10, context.getStepCount() + 90)
        force.updateParametersInContext(context)

    return change


def positions_after(kinds: list[str], platform_name: str, steps: int, properties: dict[str, str] | None = None,
                    go_back: bool = False) -> np.ndarray:
    """Positions (nm) after ``steps`` steps of :func:`build` (kinds) from its start; with ``go_back``,
    first ``steps`` steps, then setStepCount(0) and the start positions with zero velocities again
    (so that the windows must be found again from the start)."""
    system, x0, _ = build(kinds)
    integrator = native.FrictionLeapfrogIntegrator(0.01, 6.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties or {})
    context.setPositions(x0)
    if go_back:
        integrator.step(steps)
        context.setStepCount(0)
        context.setPositions(x0)
        context.setVelocities(np.zeros_like(x0))
    integrator.step(steps)
    return context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
