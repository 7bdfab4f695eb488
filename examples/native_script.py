"""The native plugin's ShellForce and friction leapfrog in a plain OpenMM script (README)."""

import openmm as mm
import openmm.app as app
from openmm import unit

import openmm_shell as shell
from openmm_shell import native

network = shell.fullerene()
system, topology, positions = shell.shell_setup(network, engine="native", pressure=0.1)  # one ShellForce
integrator = native.FrictionLeapfrogIntegrator(dt=0.01, friction=6.0)  # Eqs. (5)-(6) in C++
simulation = app.Simulation(topology, system, integrator, mm.Platform.getPlatformByName("Reference"))
simulation.context.setPositions(positions)
simulation.step(10_000)
positions = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
print(f"area after 100 time units at p0 = 0.1: {network.total_area(positions):.4f}")
