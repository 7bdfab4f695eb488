"""The plugin's ``ShellForce`` built from the package's model: a network in, a force out (as
HOOMD-blue's mesh potentials take a mesh), with the model's spring laws, its
:class:`~openmm_shell.model.integrator.PressureFeedback` and its
:class:`~openmm_shell.model.excitations.Excitation`. The triangles and springs go in with one array
call each (``ShellForce.addTriangles``, ``ShellForce.addSprings``), so a shell of 10^6 vertices
needs no loop in Python.
"""

from __future__ import annotations

import numpy as np
import openmm as mm

from openmm_shell.model.excitations import PAPER_EXCITATION, Excitation
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import ShellNetwork

#: The ``ShellForce`` law (its attribute name) of each spring law of the model: the cubic Eq. (8)
#: and the Hookean Eq. (3), named as :func:`~openmm_shell.model.forces.spring_force` names them.
SPRING_LAWS = {"cubic": "Cubic", "linear": "Hookean"}


def shell_force(network: ShellNetwork, pressure: float = 0.0, spring_law: str = "cubic",
                feedback: PressureFeedback | None = None, replicas: int = 1, spring_constant: float = 1.0,
                excitation: Excitation = PAPER_EXCITATION) -> mm.Force:
    """The network's springs and pressure as one native ``ShellForce`` (Eqs. 1, 8 or 3, 12-13).

    Shell 0 holds particles 0 .. N-1 in the network's vertex order; with ``replicas`` R > 1 the
    force also holds R - 1 copies (``ShellForce.addShellCopies``): replica r is shell r, particles
    r*N .. (r+1)*N - 1, triangles r*T .. and springs r*M .. (the numbering of the native engine's
    windows). The force has no excitation windows (``addWindow`` adds them); a System using it
    needs R*N particles.

    Parameters
    ----------
    network : ShellNetwork
    pressure : float
        p of every shell (energy / length^3) when ``feedback`` is None; with feedback, p0 is the
        feedback's and this value is not used.
    spring_law : {"cubic", "linear"}
        The cubic law Eq. (8) or Hooke's law Eq. (3), as in
        :func:`~openmm_shell.model.forces.spring_force`.
    feedback : PressureFeedback, optional
        Area feedback p(A) = p0 (1 + g (A - A0) / (Amax - A0)) of each shell from its own area,
        evaluated by the force (on the Custom* path the same object goes to the integrator,
        :class:`~openmm_shell.model.integrator.FrictionLeapfrogIntegrator`).
    replicas : int
        R >= 1 shells.
    spring_constant : float
        K of every spring, energy / length^2.
    excitation : Excitation
        K_ex and the length factor of an excited spring (its lifetime is the windows' business).

    Returns
    -------
    openmm.Force
        An ``openmm_shell.native.ShellForce``.
    """
    from openmm_shell.native.shellplugin import ShellForce

    if spring_law not in SPRING_LAWS:
        raise ValueError(f"spring_law must be one of {sorted(SPRING_LAWS)}, got {spring_law!r}")
    if feedback is not None and not isinstance(feedback, PressureFeedback):
        raise TypeError(f"feedback must be an openmm_shell.PressureFeedback(mode, p0, A0, Amax), got {feedback!r}")
    if not (isinstance(replicas, int) and replicas >= 1):
        raise ValueError(f"replicas must be an integer >= 1, got {replicas!r}")
    force = ShellForce()
    force.setSpringLaw(getattr(ShellForce, SPRING_LAWS[spring_law]))
    force.setExcitation(excitation.stiffness, excitation.length_factor)
    shell = force.addShell(pressure)
    if feedback is not None:
        force.setShellFeedback(shell, int(feedback.gain), feedback.p0, feedback.A0, feedback.Amax)
    force.addTriangles(shell, network.triangles)
    force.addSprings(network.springs, np.full(network.n_springs, float(spring_constant)), network.rest_lengths)
    force.addShellCopies(shell, replicas - 1, network.n_vertices)
    return force
