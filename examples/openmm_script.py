"""Plain OpenMM: build the paper's shell, add its forces and integrator to a Simulation, relax
it at p0 = 0.1 and print the area (README's example; tests/test_examples.py runs it)."""

import openmm as mm
import openmm.app as app
from openmm import unit

import openmm_shell as shell

network = shell.fullerene()  # 92 vertices, 270 springs, 180 triangles
system = mm.System()
for _ in range(network.n_vertices):
    system.addParticle(1.0)  # m = 1 (amu)
system.addForce(shell.spring_force(network, spring_law="cubic", spring_constant=1.0))  # Eq. (8)
system.addForce(shell.hydrostatic_force(network, pressure=0.1))  # Eq. (1), exactly -3 p V
integrator = shell.FrictionLeapfrogIntegrator(dt=0.01, friction=6.0)  # Eqs. (5)-(6)
simulation = app.Simulation(shell.shell_topology(network), system, integrator,
                            mm.Platform.getPlatformByName("Reference"))
simulation.context.setPositions(network.positions)  # the ground state at p = 0
simulation.step(10_000)  # 100 time units (1 time unit = 1 ps)
positions = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
print(f"area after 100 time units at p0 = 0.1: {network.total_area(positions):.4f}")
