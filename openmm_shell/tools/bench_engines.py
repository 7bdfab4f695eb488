"""The engines ``openmm-shell bench`` times on one shell, and the cost of a logged row.

Each engine of the one-shell benchmark is a callable ``advance(n)`` that takes ``n`` steps of one
:class:`Workload` (plain, with feedback, excitations or logging) from a shared
:class:`BenchSetup`: the per-event engine (an OpenMM ``Simulation`` with its area reporter), the
native engine (its rows recorded by the plugin and written by a run's log) and the NumPy
reference. :func:`interleaved_rates` times them in turn; :func:`guard_cost` and
:func:`native_row_cost` measure what a logged row costs.
"""

from __future__ import annotations

import functools
import statistics
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import openmm as mm

from openmm_shell.engines import ENGINES
from openmm_shell.engines.base import wait_for_device
from openmm_shell.engines.records import RowRequest
from openmm_shell.engines.reporters import AreaReporter
from openmm_shell.model.excitations import RESTORE, ExcitationTimeline
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import ShellNetwork
from openmm_shell.model.physics import PAPER_PHYSICS, ShellPhysics
from openmm_shell.model.reference import ReferenceShell
from openmm_shell.run.build import openmm_platform, scene_guard
from openmm_shell.run.guards import ShellGuard
from openmm_shell.run.log import RunLog
from openmm_shell.run.schema import SCHEMA, GuardsSection
from openmm_shell.tools import yardstick


@dataclass(frozen=True)
class Workload:
    """What a benchmarked run does besides integrating: on-device feedback (Eq. 12), non-periodic
    excitations (intervals uniform in [0, 2], t_r = 1) and area logging every ``log_interval`` steps."""

    feedback: bool
    excitations: bool
    logging: bool

    @property
    def label(self) -> str:
        """The workload as a table row shows it ("feedback + excitations", or "plain")."""
        parts = [name for name, on in (("feedback", self.feedback), ("excitations", self.excitations),
                                       ("logging", self.logging)) if on]
        return " + ".join(parts) or "plain"


WORKLOADS = [Workload(f, e, g) for f in (False, True) for e in (False, True) for g in (False, True)]


def negative_feedback(network: ShellNetwork, start: np.ndarray) -> PressureFeedback:
    """Negative feedback (Eq. 12) at the paper's p0 around the area of ``start`` (Amax: the scene's
    default pressure.Amax)."""
    amax = SCHEMA["pressure"]["Amax"][0]
    return PressureFeedback("negative", PAPER_PHYSICS.pressure, network.total_area(start), amax)


def default_guard(network: ShellNetwork) -> ShellGuard:
    """A :class:`ShellGuard` with the scene defaults of the [guards] section (as a run builds it)."""
    return scene_guard(GuardsSection(), network)


#: The two clocks of every timing: wall time, and the CPU time of this process (all its threads),
#: which other processes on a shared machine disturb far less.
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def interleaved_rates(engines: dict[Any, Callable[[int], None]], steps: int, repeats: int,
                      warmup: int, tick: Callable[[], Any] = lambda: None) -> dict[Any, dict[str, list[float]]]:
    """Steps per second of each ``advance(steps)`` in ``engines``, timed in turn ``repeats`` times
    after ``advance(warmup)`` each, so that a change in the machine's load hits all of them alike.
    ``tick()`` is called after each engine's warm-up and timed chunk (a progress bar).

    Returns name -> {"wall": ``repeats`` rates in steps per wall second, "cpu": in steps per second
    of this process's CPU time}.
    """
    for advance in engines.values():
        advance(warmup)
        tick()
    rates: dict[Any, dict[str, list[float]]] = {name: {clock: [] for clock in CLOCKS} for name in engines}
    for _ in range(repeats):
        for name, advance in engines.items():
            start = {clock: read() for clock, read in CLOCKS.items()}
            advance(steps)
            for clock, read in CLOCKS.items():
                rates[name][clock].append(steps / max(read() - start[clock], 1e-9))
            tick()
    return rates


@dataclass
class BenchSetup:
    """What every benchmarked engine shares: the network, its steady state, the schedule, the log."""

    network: ShellNetwork
    start: np.ndarray
    timeline: ExcitationTimeline
    log_interval: int
    log: IO[str]
    log_dir: Path
    dt: float = PAPER_PHYSICS.dt

    @property
    def feedback(self) -> PressureFeedback:
        """Negative feedback (Eq. 12) around the start state's area (:func:`negative_feedback`)."""
        return negative_feedback(self.network, self.start)

    def physics(self, workload: Workload) -> ShellPhysics:
        """The paper's physics at the setup's dt, with :attr:`feedback` when ``workload`` has it."""
        return ShellPhysics(dt=self.dt, feedback=self.feedback if workload.feedback else None)

    def area_reporter(self, pressure_of: Callable, n_excited: Callable[[], int]) -> AreaReporter:
        """An :class:`~openmm_shell.engines.reporters.AreaReporter` logging to the bench's log (no header)."""
        return AreaReporter(self.log, self.log_interval, self.network, self.dt, pressure_of, n_excited,
                            guard=default_guard(self.network), header=False)


def openmm_engine(setup: BenchSetup, workload: Workload, platform: str, precision: str) -> Callable[[int], None]:
    """The :class:`~openmm_shell.engines.per_event.PerEventEngine` (an OpenMM ``Simulation``)
    running ``workload``, the rows written by its reporter; returns its ``step``."""
    physics = setup.physics(workload)
    engine = ENGINES["per-event"](setup.network, 1, *openmm_platform(platform, precision), physics=physics,
                                  timelines=[setup.timeline] if workload.excitations else ())
    engine.set_state(setup.start)
    if workload.logging:
        feedback = physics.feedback
        pressure_of = ((lambda area, state: feedback.pressure(area)) if feedback
                       else (lambda area, state: physics.pressure))
        engine.simulation.reporters.append(setup.area_reporter(pressure_of, lambda: engine.excitations.n_excited))
    return _waiting(engine.step, engine.context)


def _waiting(step: Callable[[int], None], context: mm.Context) -> Callable[[int], None]:
    """``step``, then a wait until its steps have run on a GPU platform (:func:`wait_for_device`)."""
    def step_and_wait(n: int) -> None:
        step(n)
        wait_for_device(context)

    return step_and_wait


def native_engine(setup: BenchSetup, workload: Workload, platform: str, precision: str) -> Callable[[int], None]:
    """The :class:`~openmm_shell.engines.native.NativeEngine` (one shell) running ``workload``: the
    excitations as windows, the feedback inside the force, the rows recorded by the plugin and
    written by a run's :class:`~openmm_shell.run.log.RunLog` (its guards included), as in a run;
    returns its ``step``."""
    timelines = [setup.timeline] if workload.excitations else ()
    engine = ENGINES["native"](setup.network, 1, *openmm_platform(platform, precision),
                               physics=setup.physics(workload), timelines=timelines)
    engine.set_state(setup.start)
    if not workload.logging:
        return _waiting(engine.step, engine.context)
    guard, none = default_guard(setup.network), np.empty(0, np.int64)
    log = RunLog(Path(tempfile.mkdtemp(dir=setup.log_dir)), setup.network, 1, setup.dt,
                 {"triangles": none, "springs": none}, [guard], None)
    request = RowRequest(none, none, guard.bounds)

    def step(n: int) -> None:  # as the run loop: the engine stops after a flagged row, one row at a time while tracking
        end, interval = engine.step_count + n, setup.log_interval
        while engine.step_count < end:
            stop = min(end, (engine.step_count // interval + 1) * interval) if guard.tracking else end
            log.rows(engine.advance(stop - engine.step_count, interval, request), engine)

    return _waiting(step, engine.context)


class NumPyEngine:
    """The NumPy :class:`ReferenceShell` driven like a run: excitations applied at their steps, the
    area logged (same :class:`AreaReporter` and guard) every ``log_interval`` steps."""

    def __init__(self, setup: BenchSetup, workload: Workload) -> None:
        self.setup, self.workload = setup, workload
        physics = setup.physics(workload)
        self.shell = ReferenceShell(setup.network, friction=physics.friction, dt=physics.dt, pressure=physics.pressure,
                                    feedback=physics.feedback)
        self.shell.positions = np.array(setup.start)
        self.excited: set[int] = set()
        self.next_action = 0
        self.reporter = setup.area_reporter(lambda area, state: self.shell.pressure, lambda: len(self.excited))

    def __call__(self, n: int) -> None:
        """Advance ``n`` steps."""
        t, shell = self.setup.timeline, self.shell
        end = shell.step_count + n
        while shell.step_count < end:
            stops = [end]
            if self.workload.excitations:
                self._apply_due()
                if self.next_action < len(t):
                    stops.append(int(t.steps[self.next_action]))
            if self.workload.logging:
                stops.append((shell.step_count // self.setup.log_interval + 1) * self.setup.log_interval)
            shell.step(min(stops) - shell.step_count)
            if self.workload.logging and shell.step_count % self.setup.log_interval == 0:
                self.reporter.write_row(shell.step_count, shell.positions)

    def _apply_due(self) -> None:
        t, rest, ex = self.setup.timeline, self.setup.network.rest_lengths, PAPER_PHYSICS.excitation
        while self.next_action < len(t) and t.steps[self.next_action] <= self.shell.step_count:
            s, action = int(t.springs[self.next_action]), t.actions[self.next_action]
            if action == RESTORE:
                self.shell.set_spring(s, 1.0, rest[s])
                self.excited.discard(s)
            else:
                self.shell.set_spring(s, ex.stiffness, ex.length_factor * rest[s])
                self.excited.add(s)
            self.next_action += 1


def yardstick_steps(setup: BenchSetup, feedback: PressureFeedback | None, n: int) -> None:
    """``n`` steps of the compiled scalar loop (:mod:`openmm_shell.tools.yardstick`) from the steady state."""
    yardstick.run_yardstick(setup.network, setup.start, 1, n, dt=setup.dt, friction=PAPER_PHYSICS.friction,
                            pressure=PAPER_PHYSICS.pressure, feedback=feedback)


def guard_cost(setup: BenchSetup, rows: int = 2000, repeats: int = 5) -> dict[str, float]:
    """CPU-time microseconds per logged row of :meth:`AreaReporter.write_row` without and with the
    :class:`ShellGuard` (the relaxed state, the file in ``setup.log``); medians over ``repeats``."""
    writers = {}
    for name, guard in (("row_us", None), ("row_with_guard_us", default_guard(setup.network))):
        reporter = AreaReporter(setup.log, setup.log_interval, setup.network, setup.dt,
                                lambda a, s: PAPER_PHYSICS.pressure, lambda: 0, guard=guard, header=False)
        writers[name] = functools.partial(_write_rows, reporter, setup.start)
    rates = interleaved_rates(writers, rows, repeats, warmup=rows // 10)
    result = {name: 1e6 / statistics.median(r["cpu"]) for name, r in rates.items()}
    result["guard_us"] = result["row_with_guard_us"] - result["row_us"]
    return result


def native_row_cost(setup: BenchSetup, platforms: list[str], steps: int = 2000, repeats: int = 5) -> dict[str, float]:
    """CPU-time microseconds per logged row of the native engine (one shell, plain workload) on each
    of ``platforms``: the rows recorded by the plugin every ``setup.log_interval`` steps and written
    by a run's RunLog, against the same steps unlogged; medians over ``repeats``."""
    plain = Workload(False, False, False)
    advance: dict[Any, Callable[[int], None]] = {}
    for platform in platforms:
        advance[platform, "logged"] = native_engine(setup, Workload(False, False, True), platform, "double")
        advance[platform, "unlogged"] = native_engine(setup, plain, platform, "double")
    rates = interleaved_rates(advance, steps, repeats, warmup=steps // 10)
    rows = steps / setup.log_interval
    return {platform: 1e6 * steps / rows * statistics.median(
        1 / logged - 1 / unlogged for logged, unlogged in zip(rates[platform, "logged"]["cpu"],
                                                              rates[platform, "unlogged"]["cpu"], strict=True))
            for platform in platforms}


def _write_rows(reporter: AreaReporter, positions: np.ndarray, n: int) -> None:
    for step in range(n):
        reporter.write_row(step, positions)
