"""The per-event reporter engine: a plain OpenMM ``Simulation`` of one shell whose
:class:`~openmm_shell.engines.reporters.ExcitationReporter` changes spring parameters at the
exact step of each event.

This is the design card's form: ``CustomBondForce`` springs (Eq. 8), the -3 p V
``CustomCompoundBondForce`` (Eq. 1), the ``FrictionLeapfrogIntegrator`` (Eqs. 5-6, with the
feedback of Eqs. 12-13 on the device) and a reporter, all of which a user's own OpenMM script
can use the same way (README, "Using it from a plain OpenMM script").

The pressure. Without feedback the force applies the Context's parameter
:data:`~openmm_shell.model.forces.PRESSURE`. With feedback the integrator sets that parameter at
the start of each step, p(A) of ``energy1``, the area read-out at the positions of that step;
between two steps the parameter still holds the pressure of the step before. So
:meth:`PerEventEngine.pressures` reads the area read-out from the Context at the current
positions (the same force-group evaluation as ``energy1``) and applies the integrator's feedback
to it: the pressure the next step's force will use, bit for bit (the integrator evaluates the same
law in double from the same energy; tests/test_pressure_readout.py checks it against the parameter
after that step on Reference and CPU).
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from typing import Any

import numpy as np
import openmm as mm
import openmm.app as app

from openmm_shell.engines.base import Engine
from openmm_shell.engines.reporters import ExcitationReporter
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.forces import AREA_GROUP, PRESSURE, shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator
from openmm_shell.model.network import ShellNetwork
from openmm_shell.model.physics import PAPER_PHYSICS, ShellPhysics
from openmm_shell.model.topology import shell_topology


class PerEventEngine(Engine):
    """One shell (R = 1) in an OpenMM ``Simulation`` with per-event excitations.

    Parameters are those of :class:`~openmm_shell.engines.base.Engine`; ``replicas`` must be 1.

    Attributes
    ----------
    simulation : openmm.app.Simulation
    excitations : ExcitationReporter
        Applies the timeline; its ``next_action`` is the position in it.
    """

    name = "per-event"

    def __init__(self, network: ShellNetwork, replicas: int, platform: mm.Platform,
                 properties: dict[str, str] | None = None, *, physics: ShellPhysics = PAPER_PHYSICS,
                 timelines: Sequence[ExcitationTimeline] = ()) -> None:
        super().__init__(network, replicas, platform, properties, physics=physics, timelines=timelines)
        if replicas != 1:
            raise ValueError(f"the per-event engine runs one shell, got replicas = {replicas}")
        p = physics
        self.system = shell_system(network, p.mass, p.spring_law, p.spring_constant, p.pressure,
                                   with_area=p.feedback is not None)
        self.integrator = FrictionLeapfrogIntegrator(p.dt, p.friction, p.feedback, p.temperature, p.noise_seed)
        self.simulation = app.Simulation(shell_topology(network), self.system, self.integrator, platform,
                                         properties or {})
        self.context = self.simulation.context
        self.spring_force = next(f for f in self.system.getForces() if f.getName() == "ShellSprings")
        self._reporter_arguments = (self.spring_force, self.timelines[0], p.excitation, network.rest_lengths,
                                    p.spring_constant, p.dt)
        self.excitations = ExcitationReporter(*self._reporter_arguments)
        self.simulation.reporters = [self.excitations]
        self.set_state(network.positions)

    def pressures(self) -> np.ndarray:
        """The pressure at the current positions, the one the next step's force uses: the Context's
        pressure parameter without feedback, else the integrator's p(A) of the area read-out that
        the next step starts from (read from the Context now): (1,) float64, energy / length^3."""
        feedback = self.integrator.getFeedback()
        if feedback is None:
            return np.array([self.context.getParameter(PRESSURE)])
        area = self.context.getState(getEnergy=True, groups={AREA_GROUP}).getPotentialEnergy()
        return np.array([feedback.pressure(area.value_in_unit(mm.unit.kilojoule_per_mole))])

    def step(self, n_steps: int) -> None:
        # Simulation calls a reporter only after a step: apply what is due now (an excitation
        # at t = 0, or at the step a checkpoint was loaded) before stepping.
        self.excitations.apply_due(self.context, self.step_count)
        self.simulation.step(int(n_steps))
        self.step_count += int(n_steps)

    def counters(self) -> dict[str, Any]:
        return {"excitation_actions": self.excitations.next_action}

    def save_state(self) -> dict[str, Any]:
        """The Context checkpoint (positions, velocities, integrator variables, the pressure;
        base64), the step and the next excitation action (the excited springs follow from it:
        OpenMM checkpoints hold no per-bond parameters)."""
        return {"openmm": base64.b64encode(self.context.createCheckpoint()).decode("ascii"),
                "step": self.step_count, "next_action": self.excitations.next_action}

    def load_state(self, state: dict[str, Any]) -> None:
        self.context.loadCheckpoint(base64.b64decode(state["openmm"]))
        self.step_count = self.simulation.currentStep = int(state["step"])
        self.excitations = ExcitationReporter(*self._reporter_arguments, next_action=int(state["next_action"]))
        self.simulation.reporters = [self.excitations]
        self.excitations.reapply(self.context)  # checkpoints hold no per-bond parameters
