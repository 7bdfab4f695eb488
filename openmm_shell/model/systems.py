"""The shell for a plain OpenMM script in one call: its ``System``, ``Topology`` and positions, as
openmmtools' test systems give them, built on the model's Custom* forces or on the native plugin's
``ShellForce``."""

from __future__ import annotations

import openmm as mm
import openmm.app as app
from openmm import unit

from openmm_shell.model.forces import particle_system, shell_system
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import ShellNetwork
from openmm_shell.model.topology import shell_topology

#: The forces :func:`shell_setup` can build the System on: "custom", the model's ``CustomBondForce``
#: and ``CustomCompoundBondForce`` (:func:`~openmm_shell.model.forces.shell_system`); "native", one
#: ``ShellForce`` of the plugin (:func:`openmm_shell.native.builders.shell_force`).
ENGINES = ("custom", "native")


def shell_setup(network: ShellNetwork, engine: str = "custom", *, mass: float = 1.0, pressure: float = 0.0,
                spring_law: str = "cubic", spring_constant: float = 1.0,
                feedback: PressureFeedback | None = None) -> tuple[mm.System, app.Topology, unit.Quantity]:
    """The shell's ``(system, topology, positions)``, ready for ``app.Simulation`` and ``setPositions``.

    Parameters
    ----------
    network : ShellNetwork
    engine : {"custom", "native"}
        The forces of the System (:data:`ENGINES`). "native" needs the plugin
        (``openmm_shell.native.AVAILABLE``) and its integrator
        (``openmm_shell.native.FrictionLeapfrogIntegrator``), or any OpenMM integrator.
    mass, pressure, spring_law, spring_constant
        m per vertex, p (energy / length^3), Eq. (8) "cubic" or Eq. (3) "linear", K.
    feedback : PressureFeedback, optional
        Area feedback, Eqs. (12)-(13). "native": the force applies it. "custom": the System gets
        the area read-out the feedback needs, and the same object goes to the integrator
        (``openmm_shell.FrictionLeapfrogIntegrator(..., feedback=feedback)``), which applies it.

    Returns
    -------
    system : openmm.System
        One particle of ``mass`` per vertex, in the network's order; "custom": the springs, the
        pressure term (and the area read-out with feedback) as in
        :func:`~openmm_shell.model.forces.shell_system`; "native": one ``ShellForce``.
    topology : openmm.app.Topology
        :func:`~openmm_shell.model.topology.shell_topology`: a residue per vertex, a bond per spring.
    positions : openmm.unit.Quantity
        The ground state, (N, 3) in nm (a copy of ``network.positions``).

    Examples
    --------
    >>> import openmm_shell as shell
    >>> system, topology, positions = shell.shell_setup(shell.fullerene(), pressure=0.1)
    >>> system.getNumParticles(), system.getNumForces(), topology.getNumBonds(), positions.shape
    (92, 2, 270, (92, 3))
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {list(ENGINES)}, got {engine!r}")
    if engine == "custom":
        system = shell_system(network, mass, spring_law, spring_constant, pressure, with_area=feedback is not None)
    else:
        from openmm_shell import native

        if not native.AVAILABLE:
            raise RuntimeError(f"the native engine is not available: {native.UNAVAILABLE_REASON}")
        system = particle_system(network, mass)
        system.addForce(native.shell_force(network, pressure=pressure, spring_law=spring_law, feedback=feedback,
                                           spring_constant=spring_constant))
    return system, shell_topology(network), unit.Quantity(network.positions.copy(), unit.nanometer)
