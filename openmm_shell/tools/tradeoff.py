"""``openmm-shell tradeoff``: the error of cheaper settings against their cost, and (``--stability``)
the largest stable time step as a function of the model's parameters.

Trade-off. For a ladder of time steps and every platform/precision present, four observables are
compared with a gold run (dt = 0.0025, Reference, double), each beside the wall time per simulated
time unit:

* the steady area A_s after relaxing from the ground state at p0 (relative error);
* the single-excitation trace: the normalised length l(t)/l_s of the excited spring (the stiffest
  spring: largest steady stretch l_s/l_eq), maximum deviation over t in [0, 5] at the run's steps;
* the area PDF of a non-periodic run (the same onsets in time units; L1 distance of the two
  densities on common bins, in [0, 2]) and the decay time tau of its C_AA (Eq. 11), with the
  seed-to-seed scatter of both at the gold setting: a dt-induced error below that scatter is noise;
* the area trace of the same run (maximum |A - A_gold| / A_s at common times).

The same measures compare the hydrostatic force computed from Python (NumPy Eq. 1 pushed into a
``CustomExternalForce`` every k steps) with the on-device -3pV form, the feedback pressure set from
Python every k steps (``context.setParameter``) with the on-device update every step, and the cost
of the area log's interval (through :class:`~openmm_shell.run.runner.ShellRun`, as a user runs it).

Stability. Bisection on dt of a short single-excitation run of the stiffest spring from the steady
state (stable: no :class:`~openmm_shell.run.guards.BlowUpError`, no NaN, no spring stretched beyond
``STRETCH_BOUND`` times its steady length), beside the linear estimate of the stiffest mode (see
:func:`analytic_dt`); and the same spring excited while a neighbour's excitation has stretched it
most, the overlap that sets the limit of long non-periodic runs.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.analysis.statistics import autocorrelation, fit_decay_time, pdf
from openmm_shell.engines.reporters import ExcitationReporter
from openmm_shell.model.excitations import Excitation, ExcitationTimeline
from openmm_shell.model.forces import PRESSURE, shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import ShellNetwork, fullerene, spring_lengths
from openmm_shell.model.reference import hydrostatic_forces
from openmm_shell.run.guards import BlowUpError
from openmm_shell.run.runner import ShellRun, steps_of
from openmm_shell.run.scenes import PLATFORMS, PRECISIONS, load_scene
from openmm_shell.tools.bench import (
    CLOCKS,
    PAPER_EXCITATION,
    default_guard,
    machine_line,
    make_platform,
    markdown_table,
    nonperiodic_schedule,
    present_platforms,
    relaxed_positions,
    write_csv,
)

HELP = "error against cost of dt, precision, pressure placement and logging; --stability: largest stable dt"

#: The gold setting's step (Reference platform, double precision).
GOLD_DT = 0.0025
#: Default dt ladder: doublings from the gold step; 0.16 lies past the stability limit (about 0.14).
LADDER = (0.0025, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16)
#: Sampling interval of the non-periodic runs: a multiple of every dt of the ladder.
SAMPLE_TIME = 0.16
#: Samples before this time are dropped from PDFs and correlations (the area leaves A_s after the
#: first excitations over a few decay times).
BURN_IN = 20.0
#: PDF bins (common to the two runs compared) and the longest lag of C_AA, time units.
PDF_BINS, MAX_LAG_TIME = 40, 40.0
#: A run is unstable if a spring grows beyond this many times its steady length. The physical
#: response stays below 2: the excited spring shortens and pulls its neighbours longer, by up to
#: 1.41 x at K_ex = 10 and 1.86 x at K_ex = 100 (measured at dt = 0.01), 1.97 x at length factor 0.01.
STRETCH_BOUND = 3.0
#: Python-side update periods (steps) compared with the on-device forms.
PYTHON_EVERY = (1, 10, 100)
#: Area-log intervals (time units) whose cost is measured.
LOG_INTERVALS = (0.01, 0.1, 1.0)
#: Each cost is the median over this many timed runs, made in turn with those it is compared with.
COST_REPEATS = 5
#: Tolerances of the recommendation: excited-spring trace (in l_s) and feedback area trace (in A_s).
TRACE_TOLERANCE, AREA_TOLERANCE = 0.02, 1e-3


@dataclass(frozen=True)
class Lengths:
    """Simulated time of each measurement, time units.

    ``relax``: relaxation from the ground state (steady area); ``trace``: single-excitation trace;
    ``nonperiodic``: statistics run (PDF, tau) and ``seeds`` independent gold runs of that length for
    the scatter; ``variants``: the pressure-placement runs; ``timing``: each of the runs that give
    the costs (:func:`costs_in_turn`) and each log-interval run.
    """

    relax: float
    trace: float
    nonperiodic: float
    seeds: int
    variants: float
    timing: float


#: ``--quick``: a couple of minutes here. 200 time units hold about 30 decay times of C_AA (tau ~ 6),
#: enough to see the dt-induced errors against a seed scatter of about 20 % in tau.
QUICK = Lengths(relax=150.0, trace=5.0, nonperiodic=200.0, seeds=3, variants=50.0, timing=20.0)
#: Default (about 6 minutes on a quiet 2-core machine): 1000 time units (about 170 decay times: seed
#: scatter of tau about 8 %), 4 seeds; the relaxation of 200 time units converges the steady area to
#: round-off (the gap to the plateau shrinks 6-fold per 10 time units).
FULL = Lengths(relax=200.0, trace=5.0, nonperiodic=1000.0, seeds=4, variants=200.0, timing=30.0)


@dataclass(frozen=True)
class Physics:
    """The model's parameters (paper values by default); ``feedback`` "none" or as in Eqs. (12)-(13)
    with A0 = the area of the starting state."""

    pressure: float = 0.1
    mass: float = 1.0
    friction: float = 6.0
    spring_constant: float = 1.0
    excitation: Excitation = PAPER_EXCITATION
    feedback: str = "none"
    Amax: float = 1100.0


@dataclass(frozen=True)
class Engine:
    """How the model is integrated.

    ``hydrostatic_every`` k > 0: the hydrostatic force is a ``CustomExternalForce`` whose per-vertex
    forces are recomputed from Python (NumPy Eq. 1) every k steps (0: the on-device -3pV force).
    ``feedback_every`` k > 0: the feedback pressure is set from Python every k steps (0: on device,
    every step).
    """

    dt: float
    platform: str = "Reference"
    precision: str = "double"
    hydrostatic_every: int = 0
    feedback_every: int = 0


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
        return self.error is None


NO_ONSETS = np.empty((0, 2))


def _positions(context: mm.Context) -> np.ndarray:
    return np.array(context.getState(getPositions=True).getPositions(asNumpy=True)._value, dtype=np.float64)


@dataclass
class _PythonSide:
    """The Python-computed parts of an :class:`Engine`: the feedback pressure (Eqs. 12-13, from the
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


def _build(network: ShellNetwork, start: np.ndarray, physics: Physics, engine: Engine
           ) -> tuple[mm.Context, mm.Integrator, mm.CustomBondForce, _PythonSide]:
    """Context, integrator, spring force and Python side of one run."""
    feedback = None
    if physics.feedback != "none":
        feedback = PressureFeedback(physics.feedback, physics.pressure, network.total_area(start), physics.Amax)
    on_device = feedback is not None and engine.feedback_every == 0
    system = shell_system(network, physics.mass, "cubic", physics.spring_constant, physics.pressure,
                          with_area=on_device)
    hydrostatic = None
    if engine.hydrostatic_every:
        system.removeForce(next(i for i, f in enumerate(system.getForces()) if f.getName() == "ShellHydrostatic"))
        hydrostatic = mm.CustomExternalForce("-(shell_hx*x+shell_hy*y+shell_hz*z)")  # force = (hx, hy, hz)
        for name in ("shell_hx", "shell_hy", "shell_hz"):
            hydrostatic.addPerParticleParameter(name)
        for i in range(network.n_vertices):
            hydrostatic.addParticle(i, [0.0, 0.0, 0.0])
        system.addForce(hydrostatic)
    integrator = FrictionLeapfrogIntegrator(engine.dt, physics.friction, feedback if on_device else None)
    context = mm.Context(system, integrator, *make_platform(engine.platform, engine.precision))
    context.setPositions(start)
    springs = next(f for f in system.getForces() if f.getName() == "ShellSprings")
    python = _PythonSide(network, context, physics.pressure, feedback, 0 if feedback is None else engine.feedback_every,
                         hydrostatic, engine.hydrostatic_every)
    return context, integrator, springs, python


def simulate(network: ShellNetwork, start: np.ndarray, physics: Physics, engine: Engine, onsets: np.ndarray,
             duration: float, sample_time: float, springs: np.ndarray | list[int] = ()) -> Trace:
    """Run the model from ``start`` (at rest) for ``duration`` and sample it every ``sample_time``.

    Parameters
    ----------
    network : ShellNetwork
    start : (N, 3) float64 positions, length
    physics, engine : Physics, Engine
    onsets : (K, 2) float64 (time, spring) excitation onsets, mapped to steps round(t / dt)
    duration, sample_time : float, time units (``sample_time`` is rounded to whole steps)
    springs : (J,) int, springs whose lengths are sampled

    Returns
    -------
    Trace
        With ``error`` set (and the samples so far) when the guard (scene defaults of [guards])
        tripped or OpenMM refused a NaN state.
    """
    dt = engine.dt
    context, integrator, spring_force, python = _build(network, start, physics, engine)
    timeline = ExcitationTimeline.from_onsets(onsets, physics.excitation.lifetime, dt)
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
                area = network.total_area(positions)
                guard(step, step * dt, positions, area)
                samples.append((step * dt, area, spring_lengths(positions, network.springs[springs])))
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
    spent = {clock: read() - began[clock] for clock, read in CLOCKS.items()}
    times, areas, lengths = (np.array(x) for x in zip(*samples, strict=True)) if samples else (
        np.empty(0), np.empty(0), np.empty((0, springs.size)))
    return Trace(times, areas, lengths.reshape(len(times), springs.size), positions, spent["wall"], spent["cpu"],
                 error)


# --- the measures ------------------------------------------------------------------------------
def excitation_trace(network: ShellNetwork, start: np.ndarray, physics: Physics, engine: Engine, spring: int,
                     duration: float, springs: np.ndarray | list[int] | None = None) -> Trace:
    """A single excitation of ``spring`` at t = 0, sampled every step (``springs`` default: it alone)."""
    return simulate(network, start, physics, engine, np.array([[0.0, spring]]), duration, engine.dt,
                    [spring] if springs is None else springs)


def nonperiodic_run(network: ShellNetwork, start: np.ndarray, physics: Physics, engine: Engine,
                    duration: float, seed: int) -> Trace:
    """The paper's non-periodic excitations from ``start``, sampled every :data:`SAMPLE_TIME`."""
    return simulate(network, start, physics, engine, nonperiodic_schedule(network, duration, seed), duration,
                    SAMPLE_TIME)


def stiffest_spring(network: ShellNetwork, steady: np.ndarray) -> int:
    """The spring of largest steady stretch l_s / l_eq: largest strain, hence stiffness, when excited."""
    return int(np.argmax(spring_lengths(steady, network.springs) / network.rest_lengths))


def trace_error(run: Trace, gold: Trace) -> float:
    """Max |l(t)/l_s - l_gold(t)/l_s,gold| of the first sampled spring at the run's sample times
    (the gold run sampled every one of its steps, on a grid that contains them)."""
    gold_dt = gold.times[1] - gold.times[0]
    index = np.rint(run.times / gold_dt).astype(np.int64)
    keep = index < len(gold.times)
    run_bar = run.lengths[:, 0] / run.lengths[0, 0]
    gold_bar = gold.lengths[:, 0] / gold.lengths[0, 0]
    return float(np.max(np.abs(run_bar[keep] - gold_bar[index[keep]])))


def area_trace_error(run: Trace, gold: Trace) -> float:
    """Max |A(t) - A_gold(t)| / A_gold(0) at the common sample times (both sampled on one grid)."""
    n = min(len(run.times), len(gold.times))
    return float(np.max(np.abs(run.areas[:n] - gold.areas[:n])) / gold.areas[0])


def _statistics_window(run: Trace) -> np.ndarray:
    """The normalised area bar-A = A / A_s after :data:`BURN_IN`, (S',) float64."""
    return run.areas[run.times >= BURN_IN] / run.areas[0]


def pdf_distance(a: Trace, b: Trace) -> float:
    """L1 distance of the two runs' bar-A densities on common bins (0: same, 2: disjoint)."""
    x, y = _statistics_window(a), _statistics_window(b)
    edges = np.linspace(min(x.min(), y.min()), max(x.max(), y.max()), PDF_BINS + 1)
    return float(np.sum(np.abs(pdf(x, edges)[1] - pdf(y, edges)[1]) * np.diff(edges)))


def decay_time(run: Trace) -> float:
    """tau of an exponential fit to C_AA (Eq. 11) of bar-A, time units."""
    x = _statistics_window(run)
    sample = run.times[1] - run.times[0]
    c = autocorrelation(x, min(x.size - 1, int(MAX_LAG_TIME / sample)))
    return fit_decay_time(sample * np.arange(c.size), c).tau


@dataclass
class Measured:
    """One setting's runs: relaxation (steady area and state), single-excitation trace, non-periodic
    statistics run; ``error`` names the first unstable run (the later ones are not run)."""

    steady_area: float = np.nan
    steady: np.ndarray | None = None
    trace: Trace | None = None
    nonperiodic: Trace | None = None
    error: str | None = None


def measure(network: ShellNetwork, physics: Physics, engine: Engine, lengths: Lengths, spring: int,
            seed: int = 1) -> Measured:
    """Relax from the ground state, then the excitation trace and the non-periodic run from there."""
    relax = simulate(network, network.positions, physics, engine, NO_ONSETS, lengths.relax, lengths.relax)
    if not relax.stable:
        return Measured(error=f"unstable (relaxation): {relax.error}")
    result = Measured(steady_area=float(relax.areas[-1]), steady=relax.final)
    result.trace = excitation_trace(network, relax.final, physics, engine, spring, lengths.trace)
    if not result.trace.stable:
        result.error = f"unstable (single excitation): {result.trace.error}"
        return result
    result.nonperiodic = nonperiodic_run(network, relax.final, physics, engine, lengths.nonperiodic, seed)
    if not result.nonperiodic.stable:
        result.error = f"unstable (non-periodic): {result.nonperiodic.error}"
    return result


# --- the trade-off -------------------------------------------------------------------------------
def gold_scatter(network: ShellNetwork, gold: Measured, lengths: Lengths) -> dict[str, float]:
    """Seed-to-seed scatter at the gold setting: mean L1 distance of seeds 2.. to seed 1's PDF, and
    the standard deviation (ddof 1) of tau over all seeds relative to their mean."""
    others = [nonperiodic_run(network, gold.steady, Physics(), Engine(GOLD_DT), lengths.nonperiodic, seed)
              for seed in range(2, lengths.seeds + 1)]
    taus = np.array([decay_time(run) for run in [gold.nonperiodic, *others]])
    return {"seeds": lengths.seeds, "pdf_l1": float(np.mean([pdf_distance(run, gold.nonperiodic) for run in others])),
            "tau_mean": float(taus.mean()), "tau_relative_std": float(taus.std(ddof=1) / taus.mean())}


def costs_in_turn(network: ShellNetwork, start: np.ndarray, settings: dict[Any, tuple[Physics, Engine]],
                  duration: float, repeats: int = COST_REPEATS) -> dict[Any, dict[str, float]]:
    """Seconds per simulated time unit of a non-periodic run (seed 1, ``duration``) of each setting,
    as {"seconds_per_time": wall, "cpu_seconds_per_time": CPU time of this process}: medians of
    ``repeats`` runs made in turn with the other settings', so that a change in the machine's load
    hits all alike. nan where the run is unstable."""
    spent: dict[Any, list[tuple[float, float]]] = {key: [] for key in settings}
    for _ in range(repeats):
        for key, (physics, engine) in settings.items():
            run = nonperiodic_run(network, start, physics, engine, duration, seed=1)
            spent[key].append((run.wall / duration, run.cpu / duration) if run.stable else (np.nan, np.nan))
    return {key: dict(zip(("seconds_per_time", "cpu_seconds_per_time"), np.median(np.array(s), axis=0).tolist(),
                          strict=True)) for key, s in spent.items()}


def ladder_rows(network: ShellNetwork, gold: Measured, engines: list[tuple[str, str]], dts: list[float],
                lengths: Lengths, spring: int) -> list[dict[str, Any]]:
    """One row per (platform, precision, dt), up to the first unstable dt of each engine."""
    rows = []
    gold_tau = decay_time(gold.nonperiodic)
    for platform, precision in engines:
        for dt in dts:
            engine = Engine(dt, platform, precision)
            m = gold if engine == Engine(GOLD_DT) else measure(network, Physics(), engine, lengths, spring)
            row: dict[str, Any] = dict.fromkeys(LADDER_COLUMNS, np.nan)
            row.update(platform=platform, precision=precision, dt=dt, status=m.error or "stable",
                       steady_error=abs(m.steady_area - gold.steady_area) / gold.steady_area)
            if m.error is None:
                tau = decay_time(m.nonperiodic)
                row.update(trace_error=trace_error(m.trace, gold.trace),
                           area_trace_error=area_trace_error(m.nonperiodic, gold.nonperiodic),
                           pdf_l1=pdf_distance(m.nonperiodic, gold.nonperiodic), tau=tau,
                           tau_error=abs(tau - gold_tau) / gold_tau)
            rows.append(row)
            if m.error is not None:
                break
    stable = {i: Engine(r["dt"], r["platform"], r["precision"]) for i, r in enumerate(rows) if r["status"] == "stable"}
    costs = costs_in_turn(network, gold.steady, {i: (Physics(), e) for i, e in stable.items()}, lengths.timing)
    for i, cost in costs.items():
        rows[i].update(cost)
    return rows


def hydrostatic_rows(network: ShellNetwork, gold: Measured, lengths: Lengths, spring: int,
                     dt: float = 0.01) -> list[dict[str, Any]]:
    """The on-device -3pV force against Eq. (1) from NumPy every k steps, at ``dt``: trace error
    against the gold run and against the on-device form at the same dt, area-trace error of a
    non-periodic run against the on-device form, and cost (:func:`costs_in_turn`)."""
    rows, device, engines = [], {}, {k: Engine(dt, hydrostatic_every=k) for k in (0, *PYTHON_EVERY)}
    for k, engine in engines.items():
        trace = excitation_trace(network, gold.steady, Physics(), engine, spring, lengths.trace)
        run = nonperiodic_run(network, gold.steady, Physics(), engine, lengths.variants, seed=1)
        device = device or {"trace": trace, "run": run}
        rows.append({"hydrostatic": "on device (-3pV)" if k == 0 else f"NumPy Eq. 1 every {k} steps", "every": k,
                     "status": run.error or trace.error or "stable",
                     "trace_error_vs_gold": trace_error(trace, gold.trace) if trace.stable else np.nan,
                     "trace_error_vs_device": trace_error(trace, device["trace"]) if trace.stable else np.nan,
                     "area_trace_error_vs_device": area_trace_error(run, device["run"]) if run.stable else np.nan})
    costs = costs_in_turn(network, gold.steady, {k: (Physics(), e) for k, e in engines.items()}, lengths.timing)
    for row in rows:
        row.update(costs[row["every"]])
    return rows


def feedback_rows(network: ShellNetwork, steady: np.ndarray, lengths: Lengths, dt: float = 0.01
                  ) -> list[dict[str, Any]]:
    """Negative feedback (Eq. 12) updated on device every step against from Python every k steps:
    a non-periodic run each, compared with the on-device one (area trace, mean area, PDF), and cost
    (:func:`costs_in_turn`)."""
    physics, rows, device = Physics(feedback="negative"), [], None
    engines = {k: Engine(dt, feedback_every=k) for k in (0, *PYTHON_EVERY)}
    for k, engine in engines.items():
        run = nonperiodic_run(network, steady, physics, engine, lengths.variants, seed=1)
        device = device or run
        rows.append({"feedback": "on device, every step" if k == 0 else f"Python setParameter every {k} steps",
                     "every": k, "status": run.error or "stable",
                     "area_trace_error": area_trace_error(run, device),
                     "mean_area_error": abs(run.areas.mean() - device.areas.mean()) / device.areas.mean(),
                     "pdf_l1": pdf_distance(run, device)})
    costs = costs_in_turn(network, steady, {k: (physics, e) for k, e in engines.items()}, lengths.timing)
    for row in rows:
        row.update(costs[row["every"]])
    return rows


def logging_rows(lengths: Lengths, platform: str = "Reference", repeats: int = COST_REPEATS) -> list[dict[str, Any]]:
    """Cost of the area log (with its guard) by interval, through ShellRun (non-periodic scene, no
    equilibration, checkpoint only at the end; ``lengths.timing`` long), against one row at the end
    of the run only. Medians of ``repeats`` runs of each interval made in turn."""
    intervals = (*LOG_INTERVALS, lengths.timing)
    spent: dict[float, list[tuple[float, float]]] = {interval: [] for interval in intervals}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(repeats):
            for interval in intervals:
                scene = load_scene("nonperiodic", [f"run.duration={lengths.timing}", "run.equilibrate=0",
                                                   f"output.interval={interval}", "run.checkpoint_interval=0",
                                                   "run.checkpoint_wall=0", f"integrator.platform={platform}",
                                                   f"integrator.precision={PRECISIONS[platform][0]}"])
                shell_run = ShellRun.start(scene, Path(tmp) / f"{interval}-{repeat}", progress=False)
                began = time.process_time()
                wall = shell_run.run()["wall_seconds"]
                spent[interval].append((wall, time.process_time() - began))
    rows = []
    for interval in intervals:
        wall, cpu = np.median(np.array(spent[interval]), axis=0) / lengths.timing
        rows.append({"output_interval": interval, "rows": steps_of(lengths.timing, interval) + 1,
                     "seconds_per_time": float(wall), "cpu_seconds_per_time": float(cpu)})
    for row in rows:
        row["overhead"] = row["seconds_per_time"] / rows[-1]["seconds_per_time"] - 1.0
        row["cpu_overhead"] = row["cpu_seconds_per_time"] / rows[-1]["cpu_seconds_per_time"] - 1.0
    return rows


def recommendations(ladder: list[dict[str, Any]], scatter: dict[str, float], hydro: list[dict[str, Any]],
                    feedback: list[dict[str, Any]], logging: list[dict[str, Any]]) -> list[str]:
    """Recommended settings, each with the numbers behind it (from the Reference rows of the ladder).

    Trajectories: the largest dt whose excited-spring trace and area trace stay within
    :data:`TRACE_TOLERANCE` l_s and :data:`AREA_TOLERANCE` A_s of the gold run. Statistics: the largest
    dt whose PDF and tau errors lie below the gold seed scatter and that is at most half the
    smallest unstable dt seen (a longer run meets more, and more extreme, excitation overlaps).
    """
    reference = [r for r in ladder if r["platform"] == "Reference"]
    stable = [r for r in reference if r["status"] == "stable"]
    unstable = [r for r in ladder if r["status"] != "stable"]
    limit = min((r["dt"] for r in unstable), default=float("inf"))
    lines = []
    trajectory = [r for r in stable if r["trace_error"] <= TRACE_TOLERANCE and r["area_trace_error"] <= AREA_TOLERANCE]
    statistics = [r for r in stable if r["pdf_l1"] <= scatter["pdf_l1"]
                  and r["tau_error"] <= scatter["tau_relative_std"] and r["dt"] <= limit / 2]
    paper = next((r for r in stable if r["dt"] == 0.01), None)
    for purpose, rows, why in (
            ("Trajectories (Fig. 2 shapes, A(t) of one run)", trajectory,
             lambda r: f"l(t) within {r['trace_error']:.3g} l_s and A(t) within {r['area_trace_error']:.2g} A_s of "
                       f"the gold run (tolerances {TRACE_TOLERANCE:g}, {AREA_TOLERANCE:g})"),
            ("Statistics (PDFs, correlation times)", statistics,
             lambda r: f"PDF L1 {r['pdf_l1']:.3g} and tau error {100 * r['tau_error']:.2g} % below the seed scatter "
                       f"({scatter['pdf_l1']:.3g}, {100 * scatter['tau_relative_std']:.2g} % over {scatter['seeds']} "
                       f"seeds), and at most half the first unstable dt ({limit:g})")):
        if rows:
            best = max(rows, key=lambda r: r["dt"])
            speed = "" if paper is None else (
                f", {paper['cpu_seconds_per_time'] / best['cpu_seconds_per_time']:.3g}x the speed of dt = 0.01")
            lines.append(f"{purpose}: integrator.dt = {best['dt']:g}: {why(best)}; "
                         f"{best['cpu_seconds_per_time']:.3g} CPU s per time unit{speed}.")
        else:
            lines.append(f"{purpose}: no dt of the ladder meets the criteria; use the gold dt = {GOLD_DT:g}.")
    if paper is not None:
        lines.append(f"The paper's dt = 0.01: l(t) within {paper['trace_error']:.3g} l_s, A(t) within "
                     f"{paper['area_trace_error']:.2g} A_s, PDF L1 {paper['pdf_l1']:.3g}, tau error "
                     f"{100 * paper['tau_error']:.2g} %.")
    if unstable:
        first = min(unstable, key=lambda r: r["dt"])
        lines.append(f"dt = {first['dt']:g} is unstable ({first['status'].split(': ', 1)[0]}: "
                     f"{first['status'].split(': ', 1)[-1][:40]}...); see `openmm-shell tradeoff --stability`.")
    engines = {(r["platform"], r["precision"]) for r in ladder}
    if len(engines) > 1 and paper is not None:
        costs = {f"{r['platform']} ({r['precision']})": r["seconds_per_time"] for r in ladder
                 if r["dt"] == 0.01 and r["status"] == "stable"}
        fastest = min(costs, key=costs.get)
        lines.append("Platform: " + fastest + " is the fastest here at dt = 0.01 (" + ", ".join(
            f"{name} {cost:.3g}" for name, cost in costs.items()) + " s per time unit).")
    lines.append(_variant_line("Hydrostatic force", "the on-device -3pV form", hydro, "trace_error_vs_device",
                               "l_s", TRACE_TOLERANCE))
    lines.append(_variant_line("Feedback", "the on-device update every step", feedback, "area_trace_error", "A_s",
                               AREA_TOLERANCE))
    overheads = ", ".join(f"every {r['output_interval']:g}: +{100 * r['cpu_overhead']:.3g} %" for r in logging[:-1])
    lines.append(f"Logging: each row costs CPU time (against a run that logs only its end: {overheads}); set "
                 "output.interval no finer than the analysis needs (0.1, the default, resolves tau ~ 6 with 60 "
                 "samples per decay time).")
    return lines


def _variant_line(what: str, default: str, rows: list[dict[str, Any]], key: str, unit: str,
                  tolerance: float) -> str:
    """The on-device form (``rows[0]``) against the Python variants: the cheapest variant within
    ``tolerance`` that saves at least 10 % of the CPU time, if any, with every variant's numbers."""
    device, variants = rows[0], [r for r in rows[1:] if r["status"] == "stable"]
    ratio = {r["every"]: r["cpu_seconds_per_time"] / device["cpu_seconds_per_time"] for r in variants}
    numbers = "; ".join(f"every {r['every']} steps {ratio[r['every']]:.2g}x the CPU time, error {r[key]:.2g} {unit}"
                        for r in variants)
    good = [r for r in variants if r[key] <= tolerance and ratio[r["every"]] < 0.9]
    if not good:
        return f"{what}: keep {default} (from Python: {numbers})."
    best = min(good, key=lambda r: ratio[r["every"]])
    return (f"{what}: on CPU-only platforms, from Python every {best['every']} steps saves "
            f"{100 * (1 - ratio[best['every']]):.2g} % of the CPU time at an error of {best[key]:.2g} {unit} "
            f"(tolerance {tolerance:g}); on a GPU keep {default}, since each Python update is a host round trip "
            f"(from Python: {numbers}).")


# --- the stability map -------------------------------------------------------------------------
#: Parameters scanned one at a time around the paper's values, as Physics fields.
STABILITY_SCAN = {"stiffness": (3.0, 10.0, 30.0, 100.0), "mass": (0.5, 1.0, 2.0, 4.0),
                  "friction": (0.0, 2.0, 6.0, 20.0), "pressure": (0.025, 0.05, 0.1, 0.2)}
#: Scene keys of the scanned parameters (for tables).
SCAN_KEYS = {"stiffness": "excitations.stiffness", "mass": "model.mass", "friction": "model.friction",
             "pressure": "pressure.value"}


def _with(physics: Physics, name: str, value: float) -> Physics:
    if name == "stiffness":
        return replace(physics, excitation=replace(physics.excitation, stiffness=value))
    return replace(physics, **{name: value})


def analytic_dt(physics: Physics, stretch: float) -> tuple[float, float]:
    """Linear stability limit of the friction leapfrog for the excited spring's mode.

    The cubic law U = K l^2 s^4 / 4 (s = r/l - 1, Eq. 8) has curvature d2U/dr2 = 3 K s^2: at the
    onset of an excitation (l = f l_eq, K = K_ex) of a spring at r = l_s, s = l_s/(f l_eq) - 1. Its
    two end vertices move against each other with reduced mass mu = m/2: omega^2 = 3 K_ex s^2 / mu.
    On x'' = -omega^2 x the scheme of Eqs. (5)-(6), with a = exp(-g dt), b = exp(-g dt/2), g = zeta/m,
    is x_{n+1} = (1 + a - b omega^2 dt^2) x_n - a x_{n-1}; its roots stay inside the unit circle
    while b omega^2 dt^2 < 2 (1 + a), i.e. omega dt < 2 sqrt(cosh(g dt / 2)). Without friction this
    is the leapfrog limit dt = 2/omega; friction raises it (and for omega < 0.969 g there is no
    limit at all: the scheme is then stable at every dt).

    Parameters
    ----------
    physics : Physics
    stretch : float
        l_s / l_eq of the excited spring in the steady state.

    Returns
    -------
    (dt_leapfrog, dt_friction) : floats, time units; 2/omega and the smallest root of
    omega dt = 2 sqrt(cosh(g dt/2)) (inf if none).
    """
    strain = stretch / physics.excitation.length_factor - 1.0
    omega = np.sqrt(3.0 * physics.excitation.stiffness * strain**2 / (physics.mass / 2.0))
    g = physics.friction / physics.mass
    grid = np.linspace(0.0, 50.0 / omega, 200_001)[1:]
    unstable = np.flatnonzero(omega * grid >= 2.0 * np.sqrt(np.cosh(g * grid / 2.0)))
    return float(2.0 / omega), float(grid[unstable[0]]) if unstable.size else float("inf")


#: Largest dt the stability search tries (the excitation lifetime is 1: beyond that nothing is resolved).
MAX_SEARCH_DT = 1.28


def is_stable(network: ShellNetwork, steady: np.ndarray, physics: Physics, dt: float, onsets: np.ndarray,
              duration: float) -> tuple[bool, str]:
    """Excitations ``onsets`` (time, spring) from ``steady`` at step ``dt``: stable if no guard tripped,
    nothing is NaN and no spring grew beyond :data:`STRETCH_BOUND` times its steady length."""
    run = simulate(network, steady, physics, Engine(dt), onsets, duration, dt, np.arange(network.n_springs))
    if not run.stable:
        return False, run.error
    stretch = float(np.max(run.lengths / run.lengths[0]))
    if stretch > STRETCH_BOUND:
        return False, f"a spring reached {stretch:.3g} x its steady length"
    return True, "stable"


def largest_stable_dt(network: ShellNetwork, steady: np.ndarray, physics: Physics, onsets: np.ndarray,
                      duration: float = 3.0, start: float = 0.005, iterations: int = 6) -> tuple[float, float]:
    """Largest stable dt: doubling from ``start`` to the first unstable step (at most
    :data:`MAX_SEARCH_DT`), then ``iterations`` geometric bisections (precision 2^(1/2^iterations):
    1.1 % for 6). Stability need not be monotone in dt; this finds the first loss on the doubling grid.

    Returns (largest stable, smallest unstable) dt; (MAX_SEARCH_DT, inf) if none was unstable.
    """
    low, high = start, start
    while is_stable(network, steady, physics, high, onsets, duration)[0]:
        low, high = high, 2 * high
        if high > MAX_SEARCH_DT * (1 + 1e-9):
            return low, float("inf")
    if high == start:
        return 0.0, start
    for _ in range(iterations):
        middle = float(np.sqrt(low * high))
        stable = is_stable(network, steady, physics, middle, onsets, duration)[0]
        low, high = (middle, high) if stable else (low, middle)
    return low, high


def prestretched_onsets(network: ShellNetwork, steady: np.ndarray, spring: int, dt: float = 0.01
                        ) -> tuple[np.ndarray, float]:
    """The worst overlap of two excitations seen in long runs: a neighbour of ``spring`` excited first,
    then ``spring`` when that has stretched it most. Tries every nearest-neighbour spring (1 time unit
    at ``dt``).

    Returns (2, 2) onsets [(0, neighbour), (t_peak, spring)] and l(t_peak) / l_eq of ``spring``.
    """
    best = (0.0, 0.0, -1)
    for neighbour in network.spring_neighbors(spring):
        run = excitation_trace(network, steady, Physics(), Engine(dt), int(neighbour), 1.0, springs=[spring])
        k = int(np.argmax(run.lengths[:, 0]))
        best = max(best, (float(run.lengths[k, 0]), float(run.times[k]), int(neighbour)))
    length, time_, neighbour = best
    return np.array([[0.0, neighbour], [time_, spring]]), length / network.rest_lengths[spring]


def _stability_row(network: ShellNetwork, steady: np.ndarray, physics: Physics, onsets: np.ndarray, stretch: float,
                   duration: float, **labels: Any) -> dict[str, Any]:
    leapfrog, with_friction = analytic_dt(physics, stretch)
    low, high = largest_stable_dt(network, steady, physics, onsets, duration)
    return {**labels, "spring": int(onsets[-1, 1]), "onset_strain": stretch / physics.excitation.length_factor - 1.0,
            "dt_leapfrog": leapfrog, "dt_friction": with_friction, "dt_stable": low, "dt_unstable": high,
            "measured_over_analytic": low / with_friction}


def stability_rows(network: ShellNetwork, scan: dict[str, tuple[float, ...]] = STABILITY_SCAN,
                   duration: float = 3.0) -> list[dict[str, Any]]:
    """The stability map: for each scanned parameter value (others at the paper's), the measured
    largest stable dt of the stiffest spring's single excitation beside :func:`analytic_dt`; and a
    last row at the paper's values for the same spring excited while a neighbour's excitation has
    stretched it most (:func:`prestretched_onsets`)."""
    rows, steady_states = [], {}
    for name, values in scan.items():
        for value in values:
            physics = _with(Physics(), name, value)
            if physics.pressure not in steady_states:
                steady_states[physics.pressure] = relaxed_positions(network, physics.pressure)
            steady = steady_states[physics.pressure]
            spring = stiffest_spring(network, steady)
            stretch = float(spring_lengths(steady, network.springs[[spring]])[0] / network.rest_lengths[spring])
            rows.append(_stability_row(network, steady, physics, np.array([[0.0, spring]]), stretch, duration,
                                       parameter=SCAN_KEYS[name], value=value))
    steady = steady_states.get(Physics().pressure, None)
    steady = relaxed_positions(network) if steady is None else steady
    onsets, stretch = prestretched_onsets(network, steady, stiffest_spring(network, steady))
    rows.append(_stability_row(network, steady, Physics(), onsets, stretch, duration + onsets[-1, 0],
                               parameter=f"neighbour {int(onsets[0, 1])} excited {onsets[-1, 0]:g} before", value=""))
    return rows


# --- output --------------------------------------------------------------------------------------
def _fmt_rows(rows: list[dict[str, Any]], keys: list[str]) -> list[list[Any]]:
    return [[row.get(k, "") if not isinstance(row.get(k), float) or np.isfinite(row.get(k)) else "-" for k in keys]
            for row in rows]


LADDER_COLUMNS = {"platform": "platform", "precision": "precision", "dt": "dt", "status": "status",
                  "steady_error": "steady area rel. error", "trace_error": "l(t) max dev. (l_s)",
                  "area_trace_error": "A(t) max dev. (A_s)", "pdf_l1": "PDF L1", "tau": "tau",
                  "tau_error": "tau rel. error", "seconds_per_time": "wall s / time unit",
                  "cpu_seconds_per_time": "CPU s / time unit"}


def tradeoff_report(ladder: list[dict[str, Any]], scatter: dict[str, float], hydro: list[dict[str, Any]],
                    feedback: list[dict[str, Any]], logging: list[dict[str, Any]], lengths: Lengths,
                    spring: int) -> str:
    """The trade-off as Markdown: tables, seed scatter and recommendations."""
    short = [dict(r, status=r["status"] if r["status"] == "stable" else r["status"].split(":")[0]) for r in ladder]
    text = [f"{machine_line()}. Gold: dt = {GOLD_DT}, Reference, double. Lengths (time units): relaxation "
            f"{lengths.relax:g}, single-excitation trace {lengths.trace:g} (spring {spring}), non-periodic "
            f"{lengths.nonperiodic:g} (sampled every {SAMPLE_TIME}, statistics after t = {BURN_IN:g}), "
            f"{lengths.seeds} gold seeds; variants {lengths.variants:g}; costs: median of {COST_REPEATS} runs of "
            f"{lengths.timing:g} made in turn.", "",
            markdown_table(list(LADDER_COLUMNS.values()), _fmt_rows(short, list(LADDER_COLUMNS))), "",
            f"Seed-to-seed scatter at the gold setting ({scatter['seeds']} seeds): PDF L1 {scatter['pdf_l1']:.3g} "
            f"(mean over seeds 2.. against seed 1), tau = {scatter['tau_mean']:.3g} with relative standard deviation "
            f"{scatter['tau_relative_std']:.3g}. dt-induced errors below these are not resolved by runs this long.",
            "", "Hydrostatic force (dt = 0.01, Reference):", "",
            markdown_table(["hydrostatic", "status", "l(t) vs gold", "l(t) vs on-device", "A(t) vs on-device",
                            "wall s / time unit", "CPU s / time unit"],
                           _fmt_rows(hydro, ["hydrostatic", "status", "trace_error_vs_gold", "trace_error_vs_device",
                                             "area_trace_error_vs_device", "seconds_per_time",
                                             "cpu_seconds_per_time"])), "",
            "Negative feedback, Eq. (12) (dt = 0.01, Reference, non-periodic excitations):", "",
            markdown_table(["feedback", "status", "A(t) max dev. (A_s)", "mean area rel. diff.", "PDF L1",
                            "wall s / time unit", "CPU s / time unit"],
                           _fmt_rows(feedback, ["feedback", "status", "area_trace_error", "mean_area_error", "pdf_l1",
                                                "seconds_per_time", "cpu_seconds_per_time"])), "",
            "Area log (ShellRun, dt = 0.01, Reference; the last row logs only at the end):", "",
            markdown_table(["output.interval", "rows", "wall s / time unit", "overhead (wall)", "CPU s / time unit",
                            "overhead (CPU)"],
                           _fmt_rows(logging, ["output_interval", "rows", "seconds_per_time", "overhead",
                                               "cpu_seconds_per_time", "cpu_overhead"])), "",
            "Recommended settings:", ""]
    text += [f"- {line}" for line in recommendations(ladder, scatter, hydro, feedback, logging)]
    return "\n".join(text) + "\n"


STABILITY_COLUMNS = {"parameter": "parameter", "value": "value", "spring": "spring", "onset_strain": "onset strain s",
                     "dt_leapfrog": "2/omega", "dt_friction": "analytic (with friction)",
                     "dt_stable": "largest stable dt", "dt_unstable": "smallest unstable dt",
                     "measured_over_analytic": "measured / analytic"}


def stability_report(rows: list[dict[str, Any]]) -> str:
    """The stability map as Markdown."""
    return (f"{machine_line()}. Single excitation of the stiffest spring from the steady state, 3 time units, "
            f"Reference double; stable = no guard trip, no NaN, no spring beyond {STRETCH_BOUND:g} x its steady "
            "length. "
            "Other parameters at the paper's values (K_ex 10, m 1, zeta 6, p0 0.1, length factor 0.5).\n\n"
            + markdown_table(list(STABILITY_COLUMNS.values()), _fmt_rows(rows, list(STABILITY_COLUMNS))) + "\n")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_pareto(ladder: list[dict[str, Any]], scatter: dict[str, float], hydro: list[dict[str, Any]],
                feedback: list[dict[str, Any]], path: Path) -> None:
    """Error against cost (wall seconds per time unit), one panel per observable (PNG)."""
    plt = _pyplot()
    panels = [("steady_error", "steady area, rel. error", None), ("trace_error", "l(t) max deviation (l_s)", None),
              ("pdf_l1", "area PDF L1", scatter["pdf_l1"]),
              ("tau_error", "tau rel. error", scatter["tau_relative_std"])]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    floor = 1e-16
    for ax, (key, title, noise) in zip((axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]), panels, strict=True):
        for platform, precision in dict.fromkeys((r["platform"], r["precision"]) for r in ladder):
            rows = [r for r in ladder if r["platform"] == platform and r["precision"] == precision
                    and r["status"] == "stable" and r["dt"] != GOLD_DT]
            ax.plot([r["cpu_seconds_per_time"] for r in rows], [max(r[key], floor) for r in rows], "o-",
                    label=f"{platform} ({precision})")
            for r in rows:
                ax.annotate(f"{r['dt']:g}", (r["cpu_seconds_per_time"], max(r[key], floor)), fontsize=7)
        if noise is not None:
            ax.axhline(noise, color="gray", ls="--", label="seed scatter (gold)")
        ax.set(xscale="log", yscale="log", title=title, xlabel="CPU s per time unit")
        ax.legend(fontsize=7)
    for ax, rows, key, title, label in ((axes[1, 2], hydro, "trace_error_vs_device", "hydrostatic from NumPy every k",
                                         "hydrostatic"),
                                        (axes[0, 2], feedback, "area_trace_error", "feedback from Python every k",
                                         "feedback")):
        for r in rows:
            ax.plot(r["cpu_seconds_per_time"], max(r[key], floor), "s")
            ax.annotate(r[label].split(" every ")[-1] if r["every"] else "device", (r["cpu_seconds_per_time"],
                                                                                  max(r[key], floor)), fontsize=7)
        ax.set(xscale="log", yscale="log", title=title, xlabel="CPU s per time unit",
               ylabel="max deviation from on-device form")
    from matplotlib.ticker import NullFormatter

    for ax in axes.flat:
        ax.xaxis.set_minor_formatter(NullFormatter())  # the log axes' minor labels overlap
    fig.suptitle(f"openmm-shell tradeoff (error floor {floor:g} = identical): {machine_line()}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_stability(rows: list[dict[str, Any]], path: Path) -> None:
    """Measured largest stable dt and the analytic estimates against each scanned parameter (PNG)."""
    plt = _pyplot()
    rows = [r for r in rows if r["parameter"] in SCAN_KEYS.values()]
    keys = list(dict.fromkeys(r["parameter"] for r in rows))
    fig, axes = plt.subplots(1, len(keys), figsize=(3.6 * len(keys), 3.6))
    for ax, key in zip(np.atleast_1d(axes), keys, strict=True):
        sub = [r for r in rows if r["parameter"] == key]
        x = [r["value"] for r in sub]
        ax.plot(x, [r["dt_stable"] for r in sub], "o-", label="measured (largest stable)")
        ax.plot(x, [r["dt_leapfrog"] for r in sub], "--", label="2/omega")
        ax.plot(x, [r["dt_friction"] for r in sub], ":", label="analytic with friction")
        ax.set(xlabel=key, ylabel="dt", yscale="log")
        ax.legend(fontsize=7)
    fig.suptitle("largest stable dt, single excitation of the stiffest spring", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- command line --------------------------------------------------------------------------------
def _dt_list(text: str) -> list[float]:
    try:
        values = sorted(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--dts must be comma-separated numbers, got {text!r}") from None
    for dt in values:
        ratio = SAMPLE_TIME / dt if dt > 0 else 0.0
        if not (dt > 0 and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1):
            raise argparse.ArgumentTypeError(f"--dts: {dt!r} must divide the sampling interval {SAMPLE_TIME}")
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="tradeoff", help="output directory (default tradeoff)")
    parser.add_argument("--quick", action="store_true",
                        help=f"short runs (a couple of minutes): non-periodic {QUICK.nonperiodic:g} time units, "
                             f"{QUICK.seeds} seeds (default {FULL.nonperiodic:g}, {FULL.seeds})")
    parser.add_argument("--stability", action="store_true", help="the stability map instead of the trade-off")
    parser.add_argument("--platforms", nargs="+", choices=PLATFORMS, help="platforms to try (default: all present)")
    parser.add_argument("--dts", type=_dt_list, default=list(LADDER),
                        help=f"comma-separated dt ladder, each dividing {SAMPLE_TIME} (default "
                             + ",".join(map(str, LADDER)) + ")")


def main(args: argparse.Namespace) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    network = fullerene()
    platforms, absent = present_platforms(args.platforms)
    for name in absent:
        print(f"{name}: not present here, skipped")
    if args.stability:
        rows = stability_rows(network)
        write_csv(out / "stability.csv", rows)
        plot_stability(rows, out / "stability.png")
        report = stability_report(rows)
        (out / "stability.md").write_text(report)
        print(report + f"\nwrote {out / 'stability.csv'}, {out / 'stability.md'}, {out / 'stability.png'}")
        return 0
    lengths = QUICK if args.quick else FULL
    began = time.perf_counter()
    steady = relaxed_positions(network)
    spring = stiffest_spring(network, steady)
    gold = measure(network, Physics(), Engine(GOLD_DT), lengths, spring)
    if gold.error is not None:
        print(f"openmm-shell: error: the gold run failed: {gold.error}", file=sys.stderr)
        return 3
    scatter = gold_scatter(network, gold, lengths)
    engines = [(p, q) for p in platforms for q in PRECISIONS[p]]
    ladder = ladder_rows(network, gold, engines, args.dts, lengths, spring)
    hydro = hydrostatic_rows(network, gold, lengths, spring)
    feedback = feedback_rows(network, gold.steady, lengths)
    logging = logging_rows(lengths)
    report = tradeoff_report(ladder, scatter, hydro, feedback, logging, lengths, spring)
    for name, rows in (("tradeoff_dt", ladder), ("tradeoff_scatter", [scatter]), ("tradeoff_hydrostatic", hydro),
                       ("tradeoff_feedback", feedback), ("tradeoff_logging", logging)):
        write_csv(out / f"{name}.csv", rows)
    plot_pareto(ladder, scatter, hydro, feedback, out / "tradeoff.png")
    (out / "tradeoff.md").write_text(report)
    print(report + f"\n{time.perf_counter() - began:.0f} s; wrote {out}/tradeoff*.csv, tradeoff.md, tradeoff.png")
    return 0
