"""OpenMM reporters for a plain ``Simulation``: the per-event excitations and the area log.

:class:`ExcitationReporter` swaps spring parameters at each excitation and restoration (the
per-event engine and the trade-off's Python-side runs step on it); :class:`AreaReporter` logs the
area in the run log's format (:func:`~openmm_shell.engines.records.log_row`), for a user's own
OpenMM script and the benchmarks (a run's own log is written by :class:`~openmm_shell.run.log.RunLog`).
Either attaches to any ``Simulation`` as OpenMM's own reporters do.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import IO

import numpy as np
import openmm as mm

from openmm_shell.engines.records import log_header, log_row
from openmm_shell.model.excitations import RESTORE, Excitation, ExcitationTimeline
from openmm_shell.model.geometry import area_magnitudes, spring_lengths, triangle_area_vectors
from openmm_shell.model.network import ShellNetwork


class AreaReporter:
    """Logs time, total area, pressure and the number of excited springs every ``interval``
    steps, optionally chosen triangle areas and spring lengths, as CSV; checks the state.

    Columns: ``time,area,pressure,n_excited`` then ``a_<i>`` per logged triangle and ``l_<j>``
    per logged spring, as the run's log writes them (:func:`~openmm_shell.engines.records.log_row`:
    floats with ``repr``, which round-trips), one flushed line per report.

    Parameters
    ----------
    file : text file
        Open for writing (appending on resume); the header is written when ``header``.
    interval : int
        Steps between rows.
    network : ShellNetwork
    dt : float
        Step size, for the time column.
    pressure_of : callable(area, state) -> float
        The pressure acting on the logged configuration (constant, context parameter, or the
        feedback law of the logged area).
    n_excited : callable() -> int
        Number of springs excited now.
    triangles, springs : (k,) int arrays
        Indices to log.
    guard : callable(step, time, positions, area), optional
        Raises :class:`~openmm_shell.run.guards.BlowUpError` on an unphysical state (see
        :class:`~openmm_shell.run.guards.ShellGuard`).
    """

    def __init__(self, file: IO[str], interval: int, network: ShellNetwork, dt: float,
                 pressure_of: Callable, n_excited: Callable[[], int], triangles=(), springs=(),
                 guard: Callable | None = None, header: bool = True) -> None:
        self.file, self.interval, self.network, self.dt = file, interval, network, dt
        self.pressure_of, self.n_excited, self.guard = pressure_of, n_excited, guard
        self.triangles = np.asarray(triangles, dtype=np.int64)
        self.springs = np.asarray(springs, dtype=np.int64)
        self.last_area: float | None = None  # the area of the last row written
        if header:
            self.file.write(log_header(False, self.triangles, self.springs))
            self.file.flush()

    def describeNextReport(self, simulation) -> dict:
        """OpenMM reporter protocol: steps to the next row; positions wanted."""
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions"]}

    def report(self, simulation, state) -> None:
        """OpenMM reporter protocol: write the row of ``state`` (and run the guard)."""
        self.write_row(simulation.currentStep, state.getPositions(asNumpy=True)._value, state)

    def write_row(self, step: int, positions: np.ndarray, state=None) -> None:
        """Check and log the configuration ``positions`` (N, 3) at ``step``."""
        time_ = step * self.dt
        vectors = triangle_area_vectors(positions, self.network.triangles)
        areas = area_magnitudes(vectors)
        area = float(areas.sum())
        pressure = float(self.pressure_of(area, state))
        if self.guard is not None:
            self.guard(step, time_, positions, area, pressure, vectors)
        values = [area, pressure, *areas[self.triangles].tolist(),
                  *spring_lengths(positions, self.network.springs[self.springs]).tolist()]
        self.file.write(log_row(time_, None, values, self.n_excited()))
        self.file.flush()
        self.last_area = area


class ExcitationReporter:
    """An OpenMM reporter that applies a timeline's parameter changes at their exact steps.

    At each due step it calls ``setBondParameters`` on the spring force for every action then
    ``updateParametersInContext`` once, before the integrator computes the force at that step,
    and appends ``time,spring,action`` rows to the event log.

    Parameters
    ----------
    spring_force : openmm.CustomBondForce
        The System's spring force (:func:`~openmm_shell.model.forces.spring_force`).
    timeline : ExcitationTimeline
    excitation : Excitation
    rest_lengths : (M,) float64 array
        Unexcited l_eq of each spring.
    spring_constant : float
        Unexcited K.
    dt : float
        Step size, for the logged times.
    event_log : text file, optional
        Receives CSV rows; flushed after each due step.
    next_action : int
        Index of the first action still to apply (resume).

    Notes
    -----
    OpenMM's ``Simulation`` only calls a reporter after at least one step, so an action due at
    the current step (an excitation at t = 0) must be applied with :meth:`apply_due` before
    the first ``simulation.step``.
    """

    def __init__(self, spring_force: mm.CustomBondForce, timeline: ExcitationTimeline, excitation: Excitation,
                 rest_lengths: np.ndarray, spring_constant: float, dt: float, event_log=None,
                 next_action: int = 0) -> None:
        self.spring_force = spring_force
        self.timeline = timeline
        self.excitation = excitation
        self.rest_lengths = np.asarray(rest_lengths, dtype=np.float64)
        self.spring_constant = float(spring_constant)
        self.dt = dt
        self.event_log = event_log
        self.next_action = next_action
        self.excited: set[int] = set()
        self.events_applied = 0
        if next_action:  # resuming: rebuild the set of springs excited at that point
            for s, a in zip(timeline.springs[:next_action], timeline.actions[:next_action], strict=True):
                (self.excited.discard if a == RESTORE else self.excited.add)(int(s))

    @property
    def n_excited(self) -> int:
        """Number of springs excited now."""
        return len(self.excited)

    def describeNextReport(self, simulation) -> dict:
        """OpenMM reporter protocol: steps to the next event (0: none left)."""
        # "positions" although unused: OpenMM's Simulation calls reporters that want positions
        # before those that do not, and the parameter change must precede a row logged at the
        # same step (reporters asking for the same things are called in list order).
        steps = 0 if self.next_action >= len(self.timeline) else int(
            self.timeline.steps[self.next_action] - simulation.currentStep)
        return {"steps": steps, "periodic": False, "include": ["positions"]}

    def report(self, simulation, state=None) -> None:
        """OpenMM reporter protocol: apply the events due at the current step."""
        self.apply_due(simulation.context, simulation.currentStep)

    def reapply(self, context: mm.Context) -> None:
        """Push the current parameters of every excited spring into ``context`` (after loading
        a checkpoint, which does not hold per-bond parameters)."""
        for s in self.excited:
            self._set(s, True)
        self.spring_force.updateParametersInContext(context)

    def apply_due(self, context: mm.Context, step: int) -> None:
        """Apply every action scheduled at or before ``step`` that has not been applied."""
        t = self.timeline
        start = self.next_action
        while self.next_action < len(t) and t.steps[self.next_action] <= step:
            s, action = int(t.springs[self.next_action]), t.actions[self.next_action]
            self._set(s, action != RESTORE)
            (self.excited.discard if action == RESTORE else self.excited.add)(s)
            if self.event_log is not None:
                self.event_log.write(f"{float(t.steps[self.next_action] * self.dt)!r},{s},{action}\n")
            self.next_action += 1
        if self.next_action > start:
            self.spring_force.updateParametersInContext(context)
            self.events_applied += self.next_action - start
            if self.event_log is not None:
                self.event_log.flush()

    def _set(self, spring: int, excited: bool) -> None:
        a, b, _ = self.spring_force.getBondParameters(spring)
        if excited:
            params = [self.excitation.stiffness, self.excitation.length_factor * self.rest_lengths[spring]]
        else:
            params = [self.spring_constant, self.rest_lengths[spring]]
        self.spring_force.setBondParameters(spring, a, b, params)
