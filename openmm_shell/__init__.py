"""openmm-shell: the Maji-Rabin network model of active elastic shells swollen by hydrostatic
pressure, on OpenMM.

Reduced units map one to one onto OpenMM's: length 1 nm, time 1 ps, mass 1 amu, energy 1 kJ/mol.
"""

from openmm_shell.model.forces import (
    AREA_GROUP,
    DYNAMICS_GROUP,
    PRESSURE,
    area_force,
    hydrostatic_force,
    shell_system,
    spring_force,
)
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import NetworkError, ShellNetwork, fullerene, icosphere
from openmm_shell.model.topology import shell_topology

__version__ = "0.1.0"

__all__ = [
    "AREA_GROUP",
    "DYNAMICS_GROUP",
    "PRESSURE",
    "FrictionLeapfrogIntegrator",
    "NetworkError",
    "PressureFeedback",
    "ShellNetwork",
    "area_force",
    "fullerene",
    "hydrostatic_force",
    "icosphere",
    "shell_system",
    "shell_topology",
    "spring_force",
]
