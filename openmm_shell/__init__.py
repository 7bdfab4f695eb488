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
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.model.systems import shell_setup
from openmm_shell.model.topology import shell_topology
from openmm_shell.version import __version__ as __version__

#: The run's entry points, imported on first use (``openmm_shell.run_scene(...)``,
#: ``openmm_shell.load_run(DIR)`` as mdtraj's ``md.load``), so that ``import openmm_shell`` costs no
#: more than the model.
RUN_ENTRY_POINTS = ("load_run", "load_scene", "run_scene", "resume_run", "start_run")


def __getattr__(name: str) -> object:
    """:func:`~openmm_shell.run.directory.load_run`, :func:`~openmm_shell.run.scenes.load_scene`,
    :func:`~openmm_shell.run.runner.run_scene`, :func:`~openmm_shell.run.runner.resume_run` and
    :func:`~openmm_shell.run.runner.start_run`, imported when first asked for."""
    if name == "load_run":
        from openmm_shell.run.directory import load_run as value
    elif name == "load_scene":
        from openmm_shell.run.scenes import load_scene as value
    elif name in RUN_ENTRY_POINTS:
        from openmm_shell.run import runner

        value = getattr(runner, name)
    else:
        raise AttributeError(f"module 'openmm_shell' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *RUN_ENTRY_POINTS})

__all__ = [
    "AREA_GROUP",
    "DYNAMICS_GROUP",
    "PRESSURE",
    "FrictionLeapfrogIntegrator",
    "NetworkError",
    "PressureFeedback",
    "ShellNetwork",
    "ShellPhysics",
    "area_force",
    "fullerene",
    "hydrostatic_force",
    "icosphere",
    "load_run",
    "load_scene",
    "resume_run",
    "run_scene",
    "shell_setup",
    "shell_system",
    "shell_topology",
    "spring_force",
    "start_run",
]
