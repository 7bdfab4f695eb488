"""A bare run of the shell model for the trade-off and stability tools: the physics the engines
take (:class:`~openmm_shell.model.physics.ShellPhysics`) and how it is integrated (:class:`Variant`:
engine, platform, precision, and the hydrostatic force or feedback pressure computed from Python
every k steps instead of on device), sampled into a :class:`Trace`. Excitations are applied at
their steps and the run stops at the first guard trip (scene defaults of [guards]) or NaN.
Without a Python-computed part the run is stepped by the package's engines
(:meth:`~openmm_shell.engines.base.Engine.advance`, sampled by its hook); the Python-side variants,
which no engine has (they are what the trade-off measures), step a bare Context in a loop of their own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import openmm as mm

from openmm_shell.engines import ENGINES, Engine
from openmm_shell.engines.records import Rows
from openmm_shell.engines.reporters import ExcitationReporter
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.forces import PRESSURE, shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import ShellNetwork, spring_lengths
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.model.reference import hydrostatic_forces
from openmm_shell.platforms import PRECISIONS
from openmm_shell.run.build import openmm_platform, steps_of
from openmm_shell.run.guards import BlowUpError
from openmm_shell.tools.bench_engines import CLOCKS, default_guard


@dataclass(frozen=True)
class Variant:
    """How a bare run integrates its physics (whose ``dt`` is the step).

    ``hydrostatic_every`` k > 0: the hydrostatic force is a ``CustomExternalForce`` whose per-vertex
    forces are recomputed from Python (NumPy Eq. 1) every k steps (0: the on-device -3pV force).
    ``feedback_every`` k > 0: the feedback pressure is set from Python every k steps (0: on device,
    every step). ``kind`` "per-event": the Custom* forces and CustomIntegrator (parameters changed
    at each event; :class:`~openmm_shell.engines.per_event.PerEventEngine` without a Python side);
    "native": the plugin's ShellForce and integrator (windows, feedback in the force; double
    precision whatever ``precision`` says, and neither Python-side variant).
    """

    platform: str = "Reference"
    precision: str = "double"
    hydrostatic_every: int = 0
    feedback_every: int = 0
    kind: str = "per-event"


#: The plain variant: the per-event engine on Reference in double, nothing from Python.
ON_DEVICE = Variant()


@dataclass
class Trace:
    """Samples of one run.

    Attributes
    ----------
    times : (S,) float64, time units
    areas : (S,) float64, total area, length^2
    lengths : (S, J) float64, lengths of the sampled springs, length
    final : (N, 3) float64, positions at the end (or when the run stopped)
    wall, cpu : float, wall and process CPU seconds spent integrating and sampling
    error : str or None, why the run stopped early (unstable)
    """

    times: np.ndarray
    areas: np.ndarray
    lengths: np.ndarray
    final: np.ndarray
    wall: float
    cpu: float
    error: str | None = None

    @property
    def stable(self) -> bool:
        """True when the run finished without blowing up."""
        return self.error is None


NO_ONSETS = np.empty((0, 2))


def _positions(context: mm.Context) -> np.ndarray:
    return np.array(context.getState(getPositions=True).getPositions(asNumpy=True)._value, dtype=np.float64)


@dataclass
class _PythonSide:
    """The Python-computed parts of a :class:`Variant`: the feedback pressure (Eqs. 12-13, from the
    area every ``feedback_every`` steps) and/or the hydrostatic forces (Eq. 1, every
    ``hydrostatic_every`` steps), refreshed from the positions of that step. 0: not from Python."""

    network: ShellNetwork
    context: mm.Context
    pressure: float
    feedback: PressureFeedback | None
    feedback_every: int
    hydrostatic: mm.CustomExternalForce | None
    hydrostatic_every: int

    @property
    def periods(self) -> list[int]:
        """The update periods in use, steps."""
        return [k for k in (self.feedback_every, self.hydrostatic_every) if k]

    def update(self, step: int, positions: np.ndarray) -> None:
        if self.feedback_every and step % self.feedback_every == 0:
            self.pressure = float(self.feedback.pressure(self.network.total_area(positions)))
            if self.hydrostatic is None:
                self.context.setParameter(PRESSURE, self.pressure)
        if self.hydrostatic_every and step % self.hydrostatic_every == 0:
            forces = hydrostatic_forces(positions, self.network.triangles, self.pressure)  # Eq. (1)
            for i, f in enumerate(forces):
                self.hydrostatic.setParticleParameters(i, i, f.tolist())
            self.hydrostatic.updateParametersInContext(self.context)


def _sample(samples: list, guard, network: ShellNetwork, springs: np.ndarray, step: int, dt: float,
            positions: np.ndarray) -> None:
    """Guard the configuration at ``step`` and append its (time, area, spring lengths) sample."""
    area = network.total_area(positions)
    guard(step, step * dt, positions, area)
    samples.append((step * dt, area, spring_lengths(positions, network.springs[springs])))


def _trace(samples: list, springs: np.ndarray, positions: np.ndarray, began: dict[str, float],
           error: str | None) -> Trace:
    """The :class:`Trace` of a run's samples, its final positions and the clocks since ``began``."""
    spent = {clock: read() - began[clock] for clock, read in CLOCKS.items()}
    times, areas, lengths = (np.array(x) for x in zip(*samples, strict=True)) if samples else (
        np.empty(0), np.empty(0), np.empty((0, springs.size)))
    return Trace(times, areas, lengths.reshape(len(times), springs.size), positions, spent["wall"], spent["cpu"],
                 error)


def _build(network: ShellNetwork, start: np.ndarray, physics: ShellPhysics, variant: Variant
           ) -> tuple[mm.Context, mm.Integrator, mm.CustomBondForce, _PythonSide]:
    """Context, integrator, spring force and Python side of one run."""
    feedback = physics.feedback
    on_device = feedback is not None and variant.feedback_every == 0
    system = shell_system(network, physics.mass, physics.spring_law, physics.spring_constant, physics.pressure,
                          with_area=on_device)
    hydrostatic = None
    if variant.hydrostatic_every:
        system.removeForce(next(i for i, f in enumerate(system.getForces()) if f.getName() == "ShellHydrostatic"))
        hydrostatic = mm.CustomExternalForce("-(shell_hx*x+shell_hy*y+shell_hz*z)")  # force = (hx, hy, hz)
        for name in ("shell_hx", "shell_hy", "shell_hz"):
            hydrostatic.addPerParticleParameter(name)
        for i in range(network.n_vertices):
            hydrostatic.addParticle(i, [0.0, 0.0, 0.0])
        system.addForce(hydrostatic)
    integrator = FrictionLeapfrogIntegrator(physics.dt, physics.friction, feedback if on_device else None,
                                            physics.temperature, physics.noise_seed)
    context = mm.Context(system, integrator, *openmm_platform(variant.platform, variant.precision))
    context.setPositions(start)
    springs = next(f for f in system.getForces() if f.getName() == "ShellSprings")
    python = _PythonSide(network, context, physics.pressure, feedback,
                         0 if feedback is None else variant.feedback_every, hydrostatic, variant.hydrostatic_every)
    return context, integrator, springs, python


def simulate(network: ShellNetwork, start: np.ndarray, physics: ShellPhysics, onsets: np.ndarray, duration: float,
             sample_time: float, springs: np.ndarray | list[int] = (), variant: Variant = ON_DEVICE) -> Trace:
    """Run the model from ``start`` (at rest) for ``duration`` and sample it every ``sample_time``.

    Parameters
    ----------
    network : ShellNetwork
    start : (N, 3) float64 positions, length
    physics : ShellPhysics
        The model, its feedback (A0 chosen by the caller, e.g. the area of ``start``), its
        excitation and its step ``dt``.
    onsets : (K, 2) float64 (time, spring) excitation onsets, mapped to steps round(t / dt)
    duration, sample_time : float, time units (``sample_time`` is rounded to whole steps)
    springs : (J,) int, springs whose lengths are sampled
    variant : Variant
        How it is integrated (default: the per-event engine on Reference, double, all on device).

    Returns
    -------
    Trace
        With ``error`` set (and the samples so far) when the guard (scene defaults of [guards])
        tripped or OpenMM refused a NaN state.
    """
    dt = physics.dt
    timeline = ExcitationTimeline.from_onsets(onsets, physics.excitation.lifetime, dt)
    if not (variant.hydrostatic_every or variant.feedback_every):
        return _simulate_engine(network, start, physics, variant, timeline, duration, sample_time, springs)
    if variant.kind == "native":
        raise ValueError("the native engine computes the pressure and the feedback in its force, not from Python")
    context, integrator, spring_force, python = _build(network, start, physics, variant)
    excitations = ExcitationReporter(spring_force, timeline, physics.excitation, network.rest_lengths,
                                     physics.spring_constant, dt)
    guard = default_guard(network)
    springs = np.asarray(springs, dtype=np.int64)
    total, every = steps_of(duration, dt), max(1, steps_of(sample_time, dt))
    samples: list[tuple[float, float, np.ndarray]] = []
    step, positions, error = 0, np.array(start, dtype=np.float64), None
    began = {clock: read() for clock, read in CLOCKS.items()}
    try:
        while True:
            if step % every == 0:
                _sample(samples, guard, network, springs, step, dt, positions)
            if step >= total:
                break
            excitations.apply_due(context, step)
            python.update(step, positions)
            stops = [total, (step // every + 1) * every] + [(step // k + 1) * k for k in python.periods]
            if excitations.next_action < len(timeline):
                stops.append(int(timeline.steps[excitations.next_action]))
            target = min(stops)
            integrator.step(target - step)
            step = target
            if step % every == 0 or step >= total or any(step % k == 0 for k in python.periods):
                positions = _positions(context)
    except (BlowUpError, mm.OpenMMException) as exc:
        error = str(exc).splitlines()[0]
    return _trace(samples, springs, positions, began, error)


def _simulate_engine(network: ShellNetwork, start: np.ndarray, physics: ShellPhysics, variant: Variant,
                     timeline: ExcitationTimeline, duration: float, sample_time: float,
                     springs: np.ndarray | list[int]) -> Trace:
    """:func:`simulate` through the package's engine of ``variant.kind`` (per-event: the excitations
    by its reporter, the feedback on the device; native: windows, the feedback in the force, in the
    platform's default precision)."""
    precision = PRECISIONS[variant.platform][0] if variant.kind == "native" else variant.precision
    shell = ENGINES[variant.kind](network, 1, *openmm_platform(variant.platform, precision), physics=physics,
                                  timelines=[timeline])
    shell.set_state(start)
    guard, springs = default_guard(network), np.asarray(springs, dtype=np.int64)
    total, every = steps_of(duration, physics.dt), max(1, steps_of(sample_time, physics.dt))
    samples: list[tuple[float, float, np.ndarray]] = []
    positions, error = np.array(start, dtype=np.float64), None

    def sample(at: Engine, _row: Rows | None) -> None:  # as simulate() samples, at every multiple of sample_time
        nonlocal positions
        positions = at.positions()[0]
        _sample(samples, guard, network, springs, at.step_count, physics.dt, positions)

    began = {clock: read() for clock, read in CLOCKS.items()}
    try:
        _sample(samples, guard, network, springs, 0, physics.dt, positions)
        stopped = shell.advance(total, every, None, sample).error
        if stopped is not None:
            raise stopped
        if shell.step_count % every:  # the end between two samples
            positions = shell.positions()[0]
    except (BlowUpError, mm.OpenMMException) as exc:
        error = str(exc).splitlines()[0]
    return _trace(samples, springs, positions, began, error)


def excitation_trace(network: ShellNetwork, start: np.ndarray, physics: ShellPhysics, spring: int, duration: float,
                     springs: np.ndarray | list[int] | None = None, variant: Variant = ON_DEVICE) -> Trace:
    """A single excitation of ``spring`` at t = 0, sampled every step (``springs`` default: it alone)."""
    return simulate(network, start, physics, np.array([[0.0, spring]]), duration, physics.dt,
                    [spring] if springs is None else springs, variant)


def stiffest_spring(network: ShellNetwork, steady: np.ndarray) -> int:
    """The spring of largest steady stretch l_s / l_eq: largest strain, hence stiffness, when excited."""
    return int(np.argmax(spring_lengths(steady, network.springs) / network.rest_lengths))
