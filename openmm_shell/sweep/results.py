"""A sweep's results: the physics of each point's run, ``results.csv``, ``timings.csv`` and plots.

The observables of one run (:func:`point_observables`), from its ``area.csv`` after the time
``discard`` and its ``summary.json``:

* ``steady_area``: A_s, the area relaxed at p0 without excitations (the run's area at t = 0);
* ``mean_A_bar``, ``std_A_bar``, ``skewness_A_bar``: mean, standard deviation and skewness
  E[(x - m)^3] / std^3 of the PDF of bar-A = A / A_s (Fig. 3b), all samples pooled;
* ``tau_c``, ``tau_c_err``: the decay time of C_AA (Eq. 11) fitted by
  :func:`~openmm_shell.analysis.statistics.fit_decay_time` on the whole run (the mean over replicas
  for an ensemble), and its standard error from the scatter of the same fit over ``blocks`` equal
  blocks of the run (:func:`~openmm_shell.analysis.statistics.decay_time_with_error`, batch means:
  blocks much longer than tau_c are nearly independent, unlike the lags of one correlation);
* ``mean_n_excited``, ``max_n_excited``: the number of springs excited at the logged times;
* ``steady_state``: ``settled``, ``not settled`` (the area was still changing when the
  equilibration ended: ``steady_area`` and the A-bar statistics are off; raise ``run.equilibrate``)
  or ``not checked`` (no equilibration), from summary.json (:mod:`openmm_shell.run.steady`).

``results.csv`` holds no wall times, so a sweep interrupted and finished later writes the same bytes
as one never interrupted; ``timings.csv`` has them.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from itertools import cycle
from pathlib import Path
from typing import Any

import numpy as np

from openmm_shell.analysis.plotting import COLORS, new_figure, save, style
from openmm_shell.analysis.statistics import autocorrelation, decay_time_with_error, fit_decay_time
from openmm_shell.run.directory import RunDirectory, load_run
from openmm_shell.run.files import write_atomic
from openmm_shell.sweep.spec import Sweep, toml_value

#: The physics columns of ``results.csv``, in order.
OBSERVABLES = ("steady_area", "mean_A_bar", "std_A_bar", "skewness_A_bar", "tau_c", "tau_c_err", "mean_n_excited",
               "max_n_excited")
#: The column after them: the equilibration's steady-state check (module docstring).
STEADY_STATE = "steady_state"
#: Axis labels of the plots.
LABELS = {"steady_area": r"$A_s$", "mean_A_bar": r"mean $\bar A$", "std_A_bar": r"std $\bar A$",
          "skewness_A_bar": r"skewness of $\bar A$", "tau_c": r"$\tau_c$", "mean_n_excited": r"mean $n_{ex}$",
          "max_n_excited": r"max $n_{ex}$"}
#: Colours after the paper's, for sweeps with more curves.
MORE_COLORS = ("tab:purple", "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan")
TIMING_COLUMNS = ("point", "status", "ran", "from_step", "session_seconds", "wall_seconds", "steps_per_second",
                  "worker")


def area_series(run: RunDirectory, discard: float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:
    """Areas and excitation counts of a run's ``area.csv`` (one shell or an ensemble).

    Returns
    -------
    interval : float
        Time between logged rows, time units.
    areas : (R, S) float64 array
        Total area A of each replica at the S logged times t >= ``discard``, length^2.
    n_excited : (R, S) int64 array
        Springs excited at those times.
    """
    times = run.times
    interval = float(times[1] - times[0]) if len(times) > 1 else float("nan")
    kept = run.since(discard)
    return interval, kept.areas, kept.n_excited


def skewness(samples: np.ndarray) -> float:
    """Skewness E[(x - m)^3] / std^3 of the samples (any shape, pooled); nan for constant samples."""
    x = np.ravel(samples).astype(np.float64)
    deviation = x - x.mean()
    spread = np.sqrt(np.mean(deviation**2))
    return float(np.mean(deviation**3) / spread**3) if spread > 0 else float("nan")


def decay_time(series: Sequence[np.ndarray], interval: float, blocks: int) -> tuple[float, float]:
    """tau_c of C_AA over ``series`` (R arrays (S,), one per replica) and its batch-means error.

    tau_c is the mean over replicas of :func:`fit_decay_time` of each whole series; its error is the
    standard error of the fits over ``blocks`` equal blocks of every series (R * blocks fits). Lags
    up to half a block are computed; the fit stops where C falls to 1/e. (nan, nan) where a fit
    fails (C does not decay, too few samples), as for a run without fluctuations.
    """
    try:
        length = min(len(s) for s in series) // blocks
        max_lag = max(length // 2, 3)
        whole = [fit_decay_time(interval * np.arange(max_lag + 1), autocorrelation(s, max_lag)).tau for s in series]
        parts = [s[i * length:(i + 1) * length] for s in series for i in range(blocks)]
        pooled, _ = decay_time_with_error(parts, interval, max_lag)
    except ValueError:
        return float("nan"), float("nan")
    return float(np.mean(whole)), pooled.stderr


def point_observables(run_dir: str | Path, discard: float, blocks: int) -> dict[str, float | int | str]:
    """The observables of :data:`OBSERVABLES` and :data:`STEADY_STATE` for the completed run in
    ``run_dir`` (module docstring)."""
    run = load_run(run_dir)
    settled = (run.summary.get("steady_state") or {}).get("settled")
    steady = run.summary["steady_area"]
    interval, areas, excited = area_series(run, discard)
    a_bar = areas / (np.nan if steady is None else steady)
    with np.errstate(invalid="ignore", divide="ignore"):
        tau, tau_err = decay_time(list(a_bar), interval, blocks)
    return {"steady_area": np.nan if steady is None else float(steady), "mean_A_bar": float(a_bar.mean()),
            "std_A_bar": float(a_bar.std()), "skewness_A_bar": skewness(a_bar), "tau_c": tau, "tau_c_err": tau_err,
            "mean_n_excited": float(excited.mean()), "max_n_excited": int(excited.max()),
            STEADY_STATE: "not checked" if settled is None else "settled" if settled else "not settled"}


def _cell(value: Any) -> str:
    """A value as results.csv writes it: floats round-trip (repr), strings as they are, lists as TOML."""
    if isinstance(value, float):
        return repr(value)
    return value if isinstance(value, str) else toml_value(value) if isinstance(value, list) else str(value)


def results_table(sweep: Sweep, outcomes: dict[str, dict[str, Any]]) -> str:
    """``results.csv`` as text: a row per point and seed in the sweep's fixed order; columns the
    swept keys, ``seed``, :data:`OBSERVABLES`, :data:`STEADY_STATE`, ``status`` (completed, failed,
    missing), ``reason`` (the one-line error of a failed point) and ``dir`` (the point's run
    directory, relative).

    ``outcomes`` maps point names to ``{"status", "reason", "observables"}``.
    """
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([*sweep.keys, "seed", *OBSERVABLES, STEADY_STATE, "status", "reason", "dir"])
    for point in sweep.points:
        outcome = outcomes.get(point.name, {"status": "missing", "reason": "not run"})
        physics = outcome.get("observables") or {}
        columns = (*OBSERVABLES, STEADY_STATE)
        writer.writerow([*map(_cell, point.values), point.seed, *(_cell(physics.get(k, "")) for k in columns),
                         outcome["status"], outcome.get("reason") or "", f"points/{point.name}"])
    return buffer.getvalue()


def write_results(sweep: Sweep, out: Path, outcomes: dict[str, dict[str, Any]]) -> Path:
    """Write ``out/results.csv`` (:func:`results_table`) atomically; returns its path."""
    path = Path(out) / "results.csv"
    table = results_table(sweep, outcomes)
    if not (path.is_file() and path.read_text() == table):  # unchanged: its plots stay valid (write_plots)
        write_atomic(path, table)
    return path


#: The timings of the session that ran a point, which a later invocation that did not run it keeps.
SESSION_COLUMNS = ("from_step", "session_seconds", "worker")


def write_timings(sweep: Sweep, out: Path, outcomes: dict[str, dict[str, Any]]) -> Path:
    """Write ``out/timings.csv``: per point its status, whether this invocation ran it, the step it
    started from (> 0: resumed from a checkpoint), the wall seconds of the session that ran it and
    of the whole run, the steps per second of its last session and the worker that ran it. A point
    this invocation did not run keeps the :data:`SESSION_COLUMNS` of the previous ``timings.csv``."""
    path = Path(out) / "timings.csv"
    previous = {row["point"]: row for row in read_results(path)} if path.is_file() else {}
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(TIMING_COLUMNS)
    for point in sweep.points:
        outcome = outcomes.get(point.name, {"status": "missing"})
        if outcome.get("ran") == "no" and point.name in previous:
            outcome = {**outcome, **{k: previous[point.name].get(k, "") for k in SESSION_COLUMNS}}
        writer.writerow([point.name, outcome["status"], *(_cell(outcome.get(k, "")) for k in TIMING_COLUMNS[2:])])
    write_atomic(path, buffer.getvalue())
    return path


def read_results(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``results.csv`` as dicts of strings."""
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return float("nan")


def _determined(rows: list[dict[str, str]], other: str, key: str) -> bool:
    """Whether each value of ``key`` comes with a single value of ``other`` in ``rows``."""
    pairs = {(r[key], r[other]) for r in rows}
    return len(pairs) == len({k for k, _ in pairs})


def plot_against(rows: list[dict[str, str]], keys: Sequence[str], key: str, observables: Sequence[str],
                 path: Path, log_scale: Sequence[str] = ()) -> Path:
    """Plot each of ``observables`` against the swept ``key``, one panel each, one curve per
    combination of the other swept keys (except those that ``key`` determines, as a key zipped
    with it); the mean over seeds, with error bars: for tau_c its
    errors combined (sqrt(sum err^2) / n), else the standard error over seeds (two or more).

    Parameters
    ----------
    rows : list of dict
        :func:`read_results` rows (failed points are left out).
    keys : the swept keys; key : the one on the x axis; observables : names of :data:`OBSERVABLES`.
    path : the PNG to write.
    log_scale : observables drawn on a logarithmic axis.
    """
    done = [r for r in rows if r["status"] == "completed"]
    others = [k for k in keys if k != key and not _determined(rows, k, key)]
    xs = list(dict.fromkeys(r[key] for r in rows))
    numeric = all(not np.isnan(_number(x)) for x in xs)
    if numeric:
        xs.sort(key=_number)
    groups = list(dict.fromkeys(tuple(r[k] for k in others) for r in rows))
    with style():
        fig, axes = new_figure(ncols=min(len(observables), 3), nrows=-(-len(observables) // 3))
        for ax, name in zip(axes, observables, strict=False):
            for colour, group in zip(cycle(COLORS + MORE_COLORS), groups, strict=False):
                mean, err, at = [], [], []
                for x in xs:
                    picked = [r for r in done if r[key] == x and tuple(r[k] for k in others) == group]
                    values = np.array([_number(r[name]) for r in picked])
                    if not values.size or np.all(np.isnan(values)):
                        continue
                    at.append(_number(x) if numeric else xs.index(x))
                    mean.append(np.nanmean(values))
                    if name == "tau_c":
                        err.append(np.sqrt(np.nansum(np.array([_number(r["tau_c_err"]) for r in picked]) ** 2))
                                   / values.size)
                    else:
                        err.append(values.std(ddof=1) / np.sqrt(values.size) if values.size > 1 else 0.0)
                text = ", ".join(f"{k} = {v}" for k, v in zip(others, group, strict=True))
                ax.errorbar(at, mean, yerr=err, color=colour, marker="o", markersize=3, capsize=2, label=text or None)
            ax.set_xlabel(key)
            ax.set_ylabel(LABELS.get(name, name))
            if name in log_scale:
                from matplotlib.ticker import ScalarFormatter

                ax.set_yscale("log")
                ax.yaxis.set_major_formatter(ScalarFormatter())
                ax.yaxis.set_minor_formatter(ScalarFormatter())
            if not numeric:
                ax.set_xticks(range(len(xs)), xs)
        if others:
            fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper")
        for ax in axes[len(observables):]:
            ax.set_visible(False)
        return save(fig, path)


def write_plots(sweep: Sweep, out: Path) -> list[Path]:
    """``out/plots/<key>.png`` for each swept key: every observable against it (:func:`plot_against`).
    A plot newer than ``results.csv`` is kept as it is (it shows the same results)."""
    results = Path(out) / "results.csv"
    rows = read_results(results)
    (Path(out) / "plots").mkdir(exist_ok=True)
    names = [n for n in OBSERVABLES if n != "tau_c_err"]
    paths = [Path(out) / "plots" / f"{key}.png" for key in sweep.keys]
    return [path if path.is_file() and path.stat().st_mtime_ns >= results.stat().st_mtime_ns
            else plot_against(rows, sweep.keys, key, names, path) for key, path in zip(sweep.keys, paths, strict=True)]
