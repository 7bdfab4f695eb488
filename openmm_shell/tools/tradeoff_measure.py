"""The measurements of ``openmm-shell tradeoff``: each setting's runs (relaxation, single-excitation
trace, non-periodic statistics run), their errors against the gold run (trace, area trace, area
PDF, decay time tau of C_AA), the gold seed-to-seed scatter, the costs, and the rows of the dt
ladder, the hydrostatic and feedback variants and the area-log intervals.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from openmm_shell.analysis.statistics import autocorrelation, fit_decay_time, pdf
from openmm_shell.model.network import ShellNetwork
from openmm_shell.model.physics import PAPER_PHYSICS, ShellPhysics
from openmm_shell.platforms import PRECISIONS
from openmm_shell.run.build import steps_of
from openmm_shell.run.runner import start_run
from openmm_shell.run.scenes import load_scene
from openmm_shell.tools.bench import nonperiodic_schedule
from openmm_shell.tools.bench_engines import negative_feedback
from openmm_shell.tools.simulate import NO_ONSETS, ON_DEVICE, Trace, Variant, excitation_trace, simulate

#: The gold setting's step (Reference platform, double precision: :data:`~openmm_shell.tools.simulate.ON_DEVICE`).
GOLD_DT = 0.0025
#: The gold setting's physics: the paper's at :data:`GOLD_DT`.
GOLD_PHYSICS = replace(PAPER_PHYSICS, dt=GOLD_DT)
#: Sampling interval of the non-periodic runs: a multiple of every dt of the ladder.
SAMPLE_TIME = 0.16
#: Samples before this time are dropped from PDFs and correlations (the area leaves A_s after the
#: first excitations over a few decay times).
BURN_IN = 20.0
#: PDF bins (common to the two runs compared) and the longest lag of C_AA, time units.
PDF_BINS, MAX_LAG_TIME = 40, 40.0
#: Python-side update periods (steps) compared with the on-device forms.
PYTHON_EVERY = (1, 10, 100)
#: Area-log intervals (time units) whose cost is measured.
LOG_INTERVALS = (0.01, 0.1, 1.0)
#: Each cost is the median over this many timed runs, made in turn with those it is compared with.
COST_REPEATS = 5
#: The ladder rows' keys and their table headings.
LADDER_COLUMNS = {"engine": "engine", "platform": "platform", "precision": "precision", "dt": "dt", "status": "status",
                  "steady_error": "steady area rel. error", "trace_error": "l(t) max dev. (l_s)",
                  "area_trace_error": "A(t) max dev. (A_s)", "pdf_l1": "PDF L1", "tau": "tau",
                  "tau_error": "tau rel. error", "seconds_per_time": "wall s / time unit",
                  "cpu_seconds_per_time": "CPU s / time unit"}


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


def nonperiodic_run(network: ShellNetwork, start: np.ndarray, physics: ShellPhysics, variant: Variant,
                    duration: float, seed: int) -> Trace:
    """The paper's non-periodic excitations from ``start``, sampled every :data:`SAMPLE_TIME`."""
    return simulate(network, start, physics, nonperiodic_schedule(network, duration, seed), duration, SAMPLE_TIME,
                    variant=variant)


def trace_error(run: Trace, gold: Trace) -> float:
    """Max ``|l(t)/l_s - l_gold(t)/l_s,gold|`` of the first sampled spring at the run's sample times
    (the gold run sampled every one of its steps, on a grid that contains them)."""
    gold_dt = gold.times[1] - gold.times[0]
    index = np.rint(run.times / gold_dt).astype(np.int64)
    keep = index < len(gold.times)
    run_bar = run.lengths[:, 0] / run.lengths[0, 0]
    gold_bar = gold.lengths[:, 0] / gold.lengths[0, 0]
    return float(np.max(np.abs(run_bar[keep] - gold_bar[index[keep]])))


def area_trace_error(run: Trace, gold: Trace) -> float:
    """Max ``|A(t) - A_gold(t)| / A_gold(0)`` at the common sample times (both sampled on one grid)."""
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


def measure(network: ShellNetwork, physics: ShellPhysics, variant: Variant, lengths: Lengths, spring: int,
            seed: int = 1) -> Measured:
    """Relax from the ground state, then the excitation trace and the non-periodic run from there."""
    relax = simulate(network, network.positions, physics, NO_ONSETS, lengths.relax, lengths.relax, variant=variant)
    if not relax.stable:
        return Measured(error=f"unstable (relaxation): {relax.error}")
    result = Measured(steady_area=float(relax.areas[-1]), steady=relax.final)
    result.trace = excitation_trace(network, relax.final, physics, spring, lengths.trace, variant=variant)
    if not result.trace.stable:
        result.error = f"unstable (single excitation): {result.trace.error}"
        return result
    result.nonperiodic = nonperiodic_run(network, relax.final, physics, variant, lengths.nonperiodic, seed)
    if not result.nonperiodic.stable:
        result.error = f"unstable (non-periodic): {result.nonperiodic.error}"
    return result


# --- the trade-off -------------------------------------------------------------------------------
def gold_scatter(network: ShellNetwork, gold: Measured, lengths: Lengths) -> dict[str, float]:
    """Seed-to-seed scatter at the gold setting: mean L1 distance of seeds 2.. to seed 1's PDF, and
    the standard deviation (ddof 1) of tau over all seeds relative to their mean."""
    others = [nonperiodic_run(network, gold.steady, GOLD_PHYSICS, ON_DEVICE, lengths.nonperiodic, seed)
              for seed in range(2, lengths.seeds + 1)]
    taus = np.array([decay_time(run) for run in [gold.nonperiodic, *others]])
    return {"seeds": lengths.seeds, "pdf_l1": float(np.mean([pdf_distance(run, gold.nonperiodic) for run in others])),
            "tau_mean": float(taus.mean()), "tau_relative_std": float(taus.std(ddof=1) / taus.mean())}


def costs_in_turn(network: ShellNetwork, start: np.ndarray, settings: dict[Any, tuple[ShellPhysics, Variant]],
                  duration: float, repeats: int = COST_REPEATS) -> dict[Any, dict[str, float]]:
    """Seconds per simulated time unit of a non-periodic run (seed 1, ``duration``) of each setting,
    as {"seconds_per_time": wall, "cpu_seconds_per_time": CPU time of this process}: medians of
    ``repeats`` runs made in turn with the other settings', so that a change in the machine's load
    hits all alike. nan where the run is unstable."""
    spent: dict[Any, list[tuple[float, float]]] = {key: [] for key in settings}
    for _ in range(repeats):
        for key, (physics, variant) in settings.items():
            run = nonperiodic_run(network, start, physics, variant, duration, seed=1)
            spent[key].append((run.wall / duration, run.cpu / duration) if run.stable else (np.nan, np.nan))
    return {key: dict(zip(("seconds_per_time", "cpu_seconds_per_time"), np.median(np.array(s), axis=0).tolist(),
                          strict=True)) for key, s in spent.items()}


def ladder_rows(network: ShellNetwork, gold: Measured, engines: list[tuple[str, str, str]], dts: list[float],
                lengths: Lengths, spring: int) -> list[dict[str, Any]]:
    """One row per (engine, platform, precision, dt), up to the first unstable dt of each engine
    (engine: :class:`~openmm_shell.tools.simulate.Variant`'s ``kind``)."""
    rows = []
    gold_tau = decay_time(gold.nonperiodic)
    for kind, platform, precision in engines:
        for dt in dts:
            physics, variant = replace(PAPER_PHYSICS, dt=dt), Variant(platform, precision, kind=kind)
            m = (gold if (physics, variant) == (GOLD_PHYSICS, ON_DEVICE)
                 else measure(network, physics, variant, lengths, spring))
            row: dict[str, Any] = dict.fromkeys(LADDER_COLUMNS, np.nan)
            row.update(engine=kind, platform=platform, precision=precision, dt=dt, status=m.error or "stable",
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
    stable = {i: (replace(PAPER_PHYSICS, dt=r["dt"]), Variant(r["platform"], r["precision"], kind=r["engine"]))
              for i, r in enumerate(rows) if r["status"] == "stable"}
    costs = costs_in_turn(network, gold.steady, stable, lengths.timing)
    for i, cost in costs.items():
        rows[i].update(cost)
    return rows


def hydrostatic_rows(network: ShellNetwork, gold: Measured, lengths: Lengths, spring: int,
                     dt: float = 0.01) -> list[dict[str, Any]]:
    """The on-device -3pV force against Eq. (1) from NumPy every k steps, at ``dt``: trace error
    against the gold run and against the on-device form at the same dt, area-trace error of a
    non-periodic run against the on-device form, and cost (:func:`costs_in_turn`)."""
    physics = replace(PAPER_PHYSICS, dt=dt)
    rows, device, variants = [], {}, {k: Variant(hydrostatic_every=k) for k in (0, *PYTHON_EVERY)}
    for k, variant in variants.items():
        trace = excitation_trace(network, gold.steady, physics, spring, lengths.trace, variant=variant)
        run = nonperiodic_run(network, gold.steady, physics, variant, lengths.variants, seed=1)
        device = device or {"trace": trace, "run": run}
        rows.append({"hydrostatic": "on device (-3pV)" if k == 0 else f"NumPy Eq. 1 every {k} steps", "every": k,
                     "status": run.error or trace.error or "stable",
                     "trace_error_vs_gold": trace_error(trace, gold.trace) if trace.stable else np.nan,
                     "trace_error_vs_device": trace_error(trace, device["trace"]) if trace.stable else np.nan,
                     "area_trace_error_vs_device": area_trace_error(run, device["run"]) if run.stable else np.nan})
    costs = costs_in_turn(network, gold.steady, {k: (physics, v) for k, v in variants.items()}, lengths.timing)
    for row in rows:
        row.update(costs[row["every"]])
    return rows


def feedback_rows(network: ShellNetwork, steady: np.ndarray, lengths: Lengths, dt: float = 0.01
                  ) -> list[dict[str, Any]]:
    """Negative feedback (Eq. 12) updated on device every step against from Python every k steps:
    a non-periodic run each, compared with the on-device one (area trace, mean area, PDF), and cost
    (:func:`costs_in_turn`)."""
    physics, rows, device = replace(PAPER_PHYSICS, dt=dt, feedback=negative_feedback(network, steady)), [], None
    variants = {k: Variant(feedback_every=k) for k in (0, *PYTHON_EVERY)}
    for k, variant in variants.items():
        run = nonperiodic_run(network, steady, physics, variant, lengths.variants, seed=1)
        device = device or run
        rows.append({"feedback": "on device, every step" if k == 0 else f"Python setParameter every {k} steps",
                     "every": k, "status": run.error or "stable",
                     "area_trace_error": area_trace_error(run, device),
                     "mean_area_error": abs(run.areas.mean() - device.areas.mean()) / device.areas.mean(),
                     "pdf_l1": pdf_distance(run, device)})
    costs = costs_in_turn(network, steady, {k: (physics, v) for k, v in variants.items()}, lengths.timing)
    for row in rows:
        row.update(costs[row["every"]])
    return rows


def logging_rows(lengths: Lengths, platform: str = "Reference", repeats: int = COST_REPEATS) -> list[dict[str, Any]]:
    """Cost of the area log (with its guard) by interval, through the run loop (`openmm_shell.run.runner`;
    non-periodic scene, no equilibration, checkpoint only at the end; ``lengths.timing`` long), against
    one row at the end of the run only. Medians of ``repeats`` runs of each interval made in turn."""
    intervals = (*LOG_INTERVALS, lengths.timing)
    spent: dict[float, list[tuple[float, float]]] = {interval: [] for interval in intervals}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(repeats):
            for interval in intervals:
                scene = load_scene("nonperiodic", [f"run.duration={lengths.timing}", "run.equilibrate=0",
                                                   f"output.interval={interval}", "run.checkpoint_interval=0",
                                                   "run.checkpoint_wall=0", f"integrator.platform={platform}",
                                                   f"integrator.precision={PRECISIONS[platform][0]}"])
                run = start_run(scene, Path(tmp) / f"{interval}-{repeat}", overwrite=False, progress=False)
                began = time.process_time()
                wall = run.run()["wall_seconds"]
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

