"""The model's forces as plain OpenMM ``Force`` objects.

Any OpenMM script can add these to its own ``System``. Quantities are plain floats in the
paper's reduced units, which map one to one onto OpenMM's (length nm, time ps, mass amu,
energy kJ/mol).

Force groups: the integrator of this package moves particles with the forces of
:data:`DYNAMICS_GROUP` only (``f0``), so the total-area "energy" of :func:`area_force` can sit
in :data:`AREA_GROUP` as a read-out without pushing on anything.
"""

from __future__ import annotations

import openmm as mm

from openmm_shell.model.network import ShellNetwork

#: Force group of the springs and the hydrostatic term (the integrator integrates ``f0``).
DYNAMICS_GROUP = 0
#: Force group whose "energy" is the total area, read by feedback and logging.
AREA_GROUP = 1
#: Global context parameter holding the hydrostatic pressure p (namespaced).
PRESSURE = "shell_pressure"
#: Per-spring parameter names of :func:`spring_force`.
STIFFNESS, REST_LENGTH = "stiffness", "rest_length"

#: Spring energies whose derivative is the restoring law: cubic Eq. (8), Hookean Eq. (3).
#: The cubic one: U = K l^2 (r/l - 1)^4 / 4, so -dU/dr = -K l (r/l - 1)^3 (Eq. 8).
SPRING_ENERGIES = {
    "cubic": f"0.25*{STIFFNESS}*{REST_LENGTH}^2*(r/{REST_LENGTH}-1)^4",
    "linear": f"0.5*{STIFFNESS}*(r-{REST_LENGTH})^2",
}

#: -3 p V summed over triangles: V = (1/6) sum r1 . (r2 x r3) for an outward-oriented closed
#: surface, and dV/dr_k = (1/3) sum_{T at k} a_T n_T, so -grad(-3 p V) is exactly Eq. (1).
#: A single term depends on the origin; only the sum over the closed surface is meaningful.
HYDROSTATIC_ENERGY = f"-0.5*{PRESSURE}*(x1*(y2*z3-z2*y3)+y1*(z2*x3-x2*z3)+z1*(x2*y3-y2*x3))"

#: Area of one triangle, ``0.5 |(r2 - r1) x (r3 - r1)|``.
AREA_EXPRESSION = ("0.5*sqrt(cx*cx+cy*cy+cz*cz);"
                   "cx=(y2-y1)*(z3-z1)-(z2-z1)*(y3-y1);"
                   "cy=(z2-z1)*(x3-x1)-(x2-x1)*(z3-z1);"
                   "cz=(x2-x1)*(y3-y1)-(y2-y1)*(x3-x1)")


def spring_force(network: ShellNetwork, spring_law: str = "cubic", spring_constant: float = 1.0) -> mm.CustomBondForce:
    """The springs as a ``CustomBondForce`` with per-spring ``stiffness`` K and ``rest_length`` l_eq.

    Bond i joins ``network.springs[i]``; its parameters are (``spring_constant``,
    ``network.rest_lengths[i]``) and can be changed with ``setBondParameters`` followed by
    ``updateParametersInContext`` (active excitations).

    Parameters
    ----------
    network : ShellNetwork
    spring_law : {"cubic", "linear"}
        "cubic" is the paper's nonlinear law Eq. (8); "linear" the Hookean Eq. (3), which runs
        away under pressure.
    spring_constant : float
        K, energy / length^2.
    """
    if spring_law not in SPRING_ENERGIES:
        raise ValueError(f"spring_law must be one of {sorted(SPRING_ENERGIES)}, got {spring_law!r}")
    force = mm.CustomBondForce(SPRING_ENERGIES[spring_law])
    force.addPerBondParameter(STIFFNESS)
    force.addPerBondParameter(REST_LENGTH)
    for (a, b), rest in zip(network.springs, network.rest_lengths, strict=True):
        force.addBond(int(a), int(b), [float(spring_constant), float(rest)])
    force.setName("ShellSprings")
    force.setForceGroup(DYNAMICS_GROUP)
    return force


def hydrostatic_force(network: ShellNetwork, pressure: float = 0.0) -> mm.CustomCompoundBondForce:
    """The hydrostatic force of Eq. (1) as the exact energy -3 p V over the triangles.

    The pressure is the global context parameter :data:`PRESSURE`, so it can change during a
    run (``context.setParameter``) or be set by the feedback of the integrator.

    Parameters
    ----------
    network : ShellNetwork
    pressure : float
        Initial p, energy / length^3: the paper's p of Eq. (1), one third of the pressure
        difference Delta P of E = -Delta P V that Mem3DG and HOOMD-blue use (docs/model.md).

    Returns
    -------
    openmm.CustomCompoundBondForce
        One three-particle bond per triangle, energy -3 p V with V = (1/6) sum r_a . (r_b x r_c).

    Examples
    --------
    The energy is -3 p V, so the force at p is the osmotic force of Delta P = 3 p:

    >>> import openmm as mm
    >>> from openmm_shell.model.network import enclosed_volume, fullerene
    >>> network = fullerene()
    >>> system = mm.System()
    >>> for _ in range(network.n_vertices):
    ...     _ = system.addParticle(1.0)
    >>> _ = system.addForce(hydrostatic_force(network, pressure=0.1))
    >>> context = mm.Context(system, mm.VerletIntegrator(0.01), mm.Platform.getPlatformByName("Reference"))
    >>> context.setPositions(network.positions)
    >>> energy = context.getState(getEnergy=True).getPotentialEnergy().value_in_unit(mm.unit.kilojoule_per_mole)
    >>> volume = enclosed_volume(network.positions, network.triangles)
    >>> round(volume, 4), round(energy / (-0.1 * volume), 12)
    (163.5285, 3.0)
    """
    force = mm.CustomCompoundBondForce(3, HYDROSTATIC_ENERGY)
    force.addGlobalParameter(PRESSURE, float(pressure))
    for tri in network.triangles:
        force.addBond([int(i) for i in tri], [])
    force.setName("ShellHydrostatic")
    force.setForceGroup(DYNAMICS_GROUP)
    return force


def area_force(network: ShellNetwork, group: int = AREA_GROUP) -> mm.CustomCompoundBondForce:
    """A read-out whose energy is the total area A (sum of triangle areas, Eq. 2).

    It sits in force group ``group`` (not :data:`DYNAMICS_GROUP`), so the integrator reads it
    as ``energy1`` without its gradient acting on the particles. Note that a plain
    ``getState(getEnergy=True)`` sums all groups: ask for ``groups={DYNAMICS_GROUP}``.
    """
    if group == DYNAMICS_GROUP:
        raise ValueError(f"the area read-out must not be in the dynamics group {DYNAMICS_GROUP}")
    force = mm.CustomCompoundBondForce(3, AREA_EXPRESSION)
    for tri in network.triangles:
        force.addBond([int(i) for i in tri], [])
    force.setName("ShellArea")
    force.setForceGroup(group)
    return force


def particle_system(network: ShellNetwork, mass: float = 1.0, replicas: int = 1) -> mm.System:
    """A ``System`` of ``replicas`` * N particles of ``mass``, one per vertex of each replica
    (replica r: particles r*N .. (r+1)*N - 1), and no force."""
    if not mass > 0:
        raise ValueError(f"mass must be positive, got {mass!r}")
    system = mm.System()
    for _ in range(replicas * network.n_vertices):
        system.addParticle(float(mass))
    return system


def shell_system(network: ShellNetwork, mass: float = 1.0, spring_law: str = "cubic",
                 spring_constant: float = 1.0, pressure: float = 0.0, with_area: bool = False) -> mm.System:
    """A ``System`` of the shell: one particle of ``mass`` per vertex, springs and pressure,
    and the area read-out only when ``with_area`` (feedback needs it; logging does not)."""
    system = particle_system(network, mass)
    system.addForce(spring_force(network, spring_law, spring_constant))
    system.addForce(hydrostatic_force(network, pressure))
    if with_area:
        system.addForce(area_force(network))
    return system
