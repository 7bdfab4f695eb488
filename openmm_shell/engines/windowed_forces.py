"""The forces and integrator of the windowed engine: R shells in one System, with per-replica
pressure feedback and excitation windows on the device.

Layout. Replica r owns shell particles ``r*N .. r*N + N - 1`` and one *probe* particle
``R*N + r``. The replicas share one origin: no force couples two replicas, and superposing
them keeps coordinates small, so that the per-triangle terms of -3pV (which grow as ``|r|^2`` and
cancel over a closed surface) lose no precision on single/mixed-precision GPUs.

Feedback on the device. The probe is a scratch register in the positions array. Its x
coordinate holds the replica's pressure p_r, read by the hydrostatic force: energy -3 p_r V_r
over the replica's triangles with p_r = x of the probe entering through :func:`frozen` (value
kept, derivative 0), so the force on the shell is exactly p_r sum a_i n_i of Eq. (1) and the
probe feels nothing (at rest, it stays put). A read-out in force group
:data:`~openmm_shell.model.forces.AREA_GROUP`, energy -x_probe * frozen(A_r), puts the replica's area
A_r into the probe's x force component and pushes no shell. After each drift the integrator
writes p_r = p(A_r) (Eqs. 12-13) from that force into the probe, for the next step's force:
each replica's pressure follows its own area, and no value leaves the device. (A conservative
energy of A and V cannot do this: any E(A, V) with dE/dV = -3 p(A) has dE/dA != 0.)
"""

from __future__ import annotations

import numpy as np
import openmm as mm

from openmm_shell.model.excitations import Excitation
from openmm_shell.model.forces import (
    AREA_EXPRESSION,
    AREA_GROUP,
    DYNAMICS_GROUP,
    HYDROSTATIC_ENERGY,
    PRESSURE,
    REST_LENGTH,
    SPRING_ENERGIES,
    STIFFNESS,
)
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import ShellNetwork, stack_indices

#: Context parameter: steps since the current epoch began (see :class:`~openmm_shell.engines.windowed.WindowedEngine`).
CLOCK = "ensemble_clock"
#: Global parameters of the ensemble springs: unexcited K, excited K_ex and l_eq factor.
SPRING_CONSTANT, EXCITED_STIFFNESS, LENGTH_FACTOR = "ensemble_k", "ensemble_k_excited", "ensemble_length_factor"
#: Per-DOF integrator variable: 1 on each probe's x DOF, else 0.
PRESSURE_DOF = "ensemble_pressure_dof"
#: x * 2^60 is an integer for every double |x| >= 2^-8 (and every float |x| >= 2^-37), so
#: floor(x * 2^60) / 2^60 is x itself (else within 2^-60) with derivative 0 (see :func:`frozen`).
_FREEZE = float(2**60)


def ensemble_springs(network: ShellNetwork, replicas: int, spring_law: str, spring_constant: float,
                     excitation: Excitation, slots: int = 2) -> mm.CustomBondForce:
    """The springs of R replicas with device-side excitation windows.

    Bond ``r * M + s`` is spring s of replica r, with per-bond parameters (l_eq, on_0, off_0,
    ..., on_{slots-1}, off_{slots-1}). Inside a window (``on_k <= clock < off_k``) the spring
    has K_ex and ``length_factor * l_eq``, else K and l_eq: the energy of Eq. (8) (or Eq. 3)
    from :data:`~openmm_shell.model.forces.SPRING_ENERGIES` with those values.
    """
    if not (isinstance(slots, int) and slots >= 1):
        raise ValueError(f"slots must be an integer >= 1, got {slots!r}")
    if spring_law not in SPRING_ENERGIES:
        raise ValueError(f"spring_law must be one of {sorted(SPRING_ENERGIES)}, got {spring_law!r}")
    inside = "+".join(f"step({CLOCK}-on{k})*(1-step({CLOCK}-off{k}))" for k in range(slots))
    force = mm.CustomBondForce(f"{SPRING_ENERGIES[spring_law]}; {STIFFNESS}=select(w, {EXCITED_STIFFNESS}, "
                               f"{SPRING_CONSTANT}); {REST_LENGTH}=l_eq*select(w, {LENGTH_FACTOR}, 1); w={inside}")
    for name, value in ((CLOCK, 0.0), (SPRING_CONSTANT, spring_constant), (EXCITED_STIFFNESS, excitation.stiffness),
                        (LENGTH_FACTOR, excitation.length_factor)):
        force.addGlobalParameter(name, float(value))
    force.addPerBondParameter("l_eq")
    for k in range(slots):
        force.addPerBondParameter(f"on{k}")
        force.addPerBondParameter(f"off{k}")
    idle = [-1.0] * (2 * slots)
    pairs = stack_indices(network.springs, replicas, network.n_vertices)
    for (a, b), rest in zip(pairs.tolist(), np.tile(network.rest_lengths, replicas).tolist(), strict=True):
        force.addBond(a, b, [rest] + idle)
    force.setName("EnsembleSprings")
    force.setForceGroup(DYNAMICS_GROUP)
    return force


def frozen(name: str) -> str:
    """An expression equal to the variable ``name`` whose derivative is 0: forces do not flow
    through it. The area read-out uses it so that the shells feel nothing, the hydrostatic force
    so that the probe feels nothing."""
    return f"floor({name}*{_FREEZE!r})/{_FREEZE!r}"


def _replica_triangles(network: ShellNetwork, replicas: int, expression: str, group: int,
                       name: str) -> mm.CustomCompoundBondForce:
    """A 4-particle compound bond per triangle of each replica: its 3 vertices, then its probe."""
    force = mm.CustomCompoundBondForce(4, expression)
    triangles = stack_indices(network.triangles, replicas, network.n_vertices)
    probes = replicas * network.n_vertices + np.repeat(np.arange(replicas), network.n_triangles)
    for particles in np.column_stack([triangles, probes]).tolist():
        force.addBond(particles, [])
    force.setName(name)
    force.setForceGroup(group)
    return force


def ensemble_hydrostatic(network: ShellNetwork, replicas: int) -> mm.CustomCompoundBondForce:
    """-3 p_r V_r of each replica (Eq. 1 as in :func:`~openmm_shell.model.forces.hydrostatic_force`)
    with p_r the x coordinate of the replica's probe particle (frozen: no force on the probe)."""
    return _replica_triangles(network, replicas, f"{HYDROSTATIC_ENERGY.replace(PRESSURE, 'p_r')}; p_r={frozen('x4')}",
                              DYNAMICS_GROUP, "EnsembleHydrostatic")


def ensemble_area(network: ShellNetwork, replicas: int) -> mm.CustomCompoundBondForce:
    """Area read-out in :data:`~openmm_shell.model.forces.AREA_GROUP`: energy -x_probe * A_r, so the
    x force on replica r's probe is its total area A_r (Eq. 2) and the shells feel nothing."""
    expression = f"-x4*{frozen('area')}; area={AREA_EXPRESSION}"
    return _replica_triangles(network, replicas, expression, AREA_GROUP, "EnsembleArea")


class EnsembleIntegrator(FrictionLeapfrogIntegrator):
    """The friction leapfrog of Eqs. (5)-(6) for every replica, then per-replica feedback
    (Eqs. 12-13) written into the probes, then the excitation clock.

    Each step: v <- exp(-gamma dt) v + exp(-gamma dt / 2) dt f0 / m and x <- x + dt v (the
    probes feel no force and rest, so they stay put); with feedback, probe x <- p(A_r) of the new
    positions from the area read-out ``f1`` (the pressure of the next step's force; the
    first one is written by :meth:`~openmm_shell.engines.windowed.WindowedEngine.set_state`); clock <- clock + 1. Call
    :meth:`mark_probes` once the Context exists.

    Parameters
    ----------
    dt, friction : float
        Delta and zeta, as for :class:`~openmm_shell.model.integrator.FrictionLeapfrogIntegrator`.
    feedback : PressureFeedback, optional
        The same law for every replica, each driven by its own area.
    temperature, noise_seed
        kT and the noise's seed, as for the base class; the probes feel no noise.
    """

    def __init__(self, dt: float, friction: float, feedback: PressureFeedback | None = None,
                 temperature: float = 0.0, noise_seed: int = 0) -> None:
        super().__init__(dt, friction, temperature=temperature, noise_seed=noise_seed)
        self._feedback = feedback  # setFeedback/getFeedback of the base class act on the globals below
        self.addPerDofVariable(PRESSURE_DOF, 0.0)
        if feedback is not None:
            for name, value in (("p0", feedback.p0), ("gain", feedback.gain), ("A0", feedback.A0),
                                ("Amax", feedback.Amax)):
                self.addGlobalVariable(f"feedback_{name}", value)
            self.addComputePerDof("x", f"select({PRESSURE_DOF}, feedback_p0*(1+feedback_gain*(f{AREA_GROUP}"
                                       "-feedback_A0)/(feedback_Amax-feedback_A0)), x)")
        self.addComputeGlobal(CLOCK, f"{CLOCK}+1")

    def mark_probes(self, n_vertices: int, replicas: int) -> None:
        """Mark the x DOF of each probe, the last R particles (in a Context), and, with kT > 0,
        hold the probes athermal."""
        probe_x = np.zeros((replicas * (n_vertices + 1), 3))
        probe_x[replicas * n_vertices:, 0] = 1.0
        self.setPerDofVariableByName(PRESSURE_DOF, [mm.Vec3(*row) for row in probe_x.tolist()])
        if self.temperature > 0:
            thermal = np.ones_like(probe_x)
            thermal[replicas * n_vertices:] = 0.0
            self.setPerDofVariableByName("thermal", [mm.Vec3(*row) for row in thermal.tolist()])


