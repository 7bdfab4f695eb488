"""The native plugin's ShellForce and friction leapfrog in a plain OpenMM script (README)."""

import openmm as mm

import openmm_shell as shell
from openmm_shell import native

network = shell.fullerene()
system = mm.System()
for _ in range(network.n_vertices):
    system.addParticle(1.0)
force = native.ShellForce()  # the springs of Eq. (8) and -3 p V of Eq. (1) in one force
outer = force.addShell(0.1)  # p0 = 0.1; setShellFeedback(outer, -1, p0, A0, Amax) for Eq. (12)
for a, b, c in network.triangles.tolist():
    force.addTriangle(outer, a, b, c)
for (a, b), rest_length in zip(network.springs.tolist(), network.rest_lengths.tolist(), strict=True):
    force.addSpring(a, b, 1.0, rest_length)  # K = 1, l_eq
system.addForce(force)
integrator = native.NativeFrictionLeapfrogIntegrator(0.01, 6.0)  # Eqs. (5)-(6): dt, friction
context = mm.Context(system, integrator, mm.Platform.getPlatformByName("Reference"))
context.setPositions(network.positions)
integrator.step(10_000)
positions = context.getState(getPositions=True).getPositions(asNumpy=True)._value
print(f"area after 100 time units at p0 = 0.1: {network.total_area(positions):.4f}")
