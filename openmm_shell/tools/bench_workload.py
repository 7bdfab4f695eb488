"""The wall time of the paper's statistics workload, run the way a user runs it (``openmm-shell bench --workload``).

The workload is the paper's: 9·10^5 replica-time units (9·10^7 replica-steps at dt = 0.01) of the
fullerene with negative area feedback (Eq. 12) and non-periodic excitations, logged every 1 time
unit. It runs as ``processes`` ordinary ``openmm-shell run feedback-negative`` runs in parallel, each
with ``replicas`` shells in one Context and its own seed, on the native engine (the scene default
where the plugin is built). The wall time counts everything a user waits for: starting Python,
building the Contexts, equilibration, logging, checkpoints. The decay time of C_AA (Eq. 11) is
then pooled over every replica of every process, after discarding the first ``discard`` time units.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from openmm_shell.analysis.ensembles import ensemble_series
from openmm_shell.analysis.statistics import decay_time_with_error
from openmm_shell.engines.native import NATIVE_PLATFORMS
from openmm_shell.tools.output import machine_line, markdown_table, positive_int, write_csv

#: The paper's statistics: 9·10^5 time units of one shell (9·10^7 steps at dt = 0.01).
PAPER_REPLICA_TIME = 9.0e5
#: Time units discarded at the start of each replica's series (feedback and excitations settle).
DISCARD = 50.0


def run_workload(out: Path, dt: float, processes: int, replicas: int, platform: str = "Reference",
                 threads: int = 1, fraction: float = 1.0, log_interval: float = 1.0) -> dict[str, Any]:
    """Run the workload (or ``fraction`` of it) and return its wall time and pooled decay time.

    Parameters
    ----------
    out : Path
        Directory for the runs (``out/process_<k>``); replaced if present.
    dt : float
        integrator.dt (time).
    processes, replicas : int
        Parallel runs, and shells in each run's Context.
    platform : str
        integrator.platform of every run.
    threads : int
        CPU platform threads per run (OPENMM_CPU_THREADS).
    fraction : float
        Share of the paper's replica-time to run, in (0, 1].
    log_interval : float
        output.interval (time).

    Returns
    -------
    dict
        dt, platform, threads, processes, replicas, duration (time units per replica),
        replica_steps, wall_seconds, replica_steps_per_second, tau_c and tau_c_error (time units),
        and the command of process 0.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
    if processes < 1 or replicas < 1 or threads < 1:
        raise ValueError(f"processes, replicas and threads must be >= 1, got {processes}, {replicas}, {threads}")
    duration = round(PAPER_REPLICA_TIME * fraction / (processes * replicas))
    if duration <= DISCARD + 10 * log_interval:
        raise ValueError(f"each replica would run {duration} time units, too short to measure a decay time "
                         f"after discarding {DISCARD}: use fewer processes or replicas, or a larger fraction")
    commands = [[sys.executable, "-m", "openmm_shell.cli", "run", "feedback-negative", "--out",
                 str(out / f"process_{k}"), "--overwrite", "--quiet", "--set", f"run.replicas={replicas}",
                 "--set", f"run.duration={duration}", "--set", f"integrator.dt={dt}", "--set", f"run.seed={k + 1}",
                 "--set", f"integrator.platform={platform}", "--set", f"output.interval={log_interval}"]
                for k in range(processes)]
    env = {**os.environ, "OPENMM_CPU_THREADS": str(threads)}
    began = time.perf_counter()
    running = [subprocess.Popen(c, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
               for c in commands]
    outputs = [p.communicate()[0] for p in running]
    wall = time.perf_counter() - began
    for process, output in zip(running, outputs, strict=True):
        if process.returncode != 0:
            raise RuntimeError(f"a workload run failed (exit {process.returncode}): {output.strip()[-300:]}")
    series = [row for k in range(processes) for row in ensemble_series(out / f"process_{k}", discard=DISCARD)[1]]
    fit, _ = decay_time_with_error(series, log_interval)
    replica_steps = processes * replicas * round(duration / dt)
    return {"dt": dt, "platform": platform, "threads": threads, "processes": processes, "replicas": replicas,
            "duration": duration, "replica_steps": replica_steps, "wall_seconds": wall,
            "replica_steps_per_second": replica_steps / wall, "tau_c": float(fit.tau), "tau_c_error": float(fit.stderr),
            "series": len(series), "command": " ".join(commands[0][1:])}


def workload_table(rows: list[dict[str, Any]]) -> str:
    """The workload rows as Markdown, with the wall time extrapolated to the whole workload."""
    return markdown_table(
        ["dt", "platform", "threads", "processes x replicas", "time units per replica", "replica-steps",
         "wall (s)", "replica-steps/s", "whole workload (s, extrapolated)", "tau_c"],
        [[r["dt"], r["platform"], r["threads"], f"{r['processes']} x {r['replicas']}", r["duration"],
          r["replica_steps"], r["wall_seconds"], r["replica_steps_per_second"],
          r["wall_seconds"] * PAPER_REPLICA_TIME / (r["processes"] * r["replicas"] * r["duration"]),
          f"{r['tau_c']:.3f} ± {r['tau_c_error']:.3f}"] for r in rows])


def long_single_run(out: Path, duration: float, dt: float = 0.01, platform: str = "Reference",
                    log_interval: float = 1.0) -> dict[str, Any]:
    """One shell for ``duration`` time units (the comparison for the pooled decay time), on the same
    engine: its wall time and its tau_c with the error of its blocks (10 blocks)."""
    began = time.perf_counter()
    subprocess.run([sys.executable, "-m", "openmm_shell.cli", "run", "feedback-negative", "--out", str(out),
                    "--overwrite", "--quiet", "--set", f"run.duration={duration}", "--set", f"integrator.dt={dt}",
                    "--set", "run.seed=1000", "--set", f"integrator.platform={platform}",
                    "--set", f"output.interval={log_interval}"], check=True, capture_output=True)
    wall = time.perf_counter() - began
    table = np.loadtxt(out / "area.csv", delimiter=",", skiprows=1, usecols=(0, 1), ndmin=2)
    blocks = np.array_split(table[table[:, 0] >= DISCARD, 1], 10)
    fit, _ = decay_time_with_error(blocks, log_interval)
    return {"duration": duration, "dt": dt, "wall_seconds": wall, "tau_c": float(fit.tau),
            "tau_c_error": float(fit.stderr)}


def add_workload_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``--workload`` options of ``openmm-shell bench``."""
    workload = parser.add_argument_group("the paper's whole statistics workload (instead of the tables)")
    workload.add_argument("--workload", action="store_true",
                          help="time 9·10^5 replica-time units of feedback-negative as parallel runs")
    workload.add_argument("--workload-dt", type=float, nargs="+", default=[0.02, 0.01],
                          help="time steps (default: 0.02, the trade-off's statistics step, and the paper's 0.01)")
    workload.add_argument("--workload-processes", type=positive_int, default=os.cpu_count() or 1,
                          help="parallel runs (default: one per core)")
    workload.add_argument("--workload-replicas", type=positive_int, default=50, help="replicas per run (default 50)")
    workload.add_argument("--workload-platform", choices=NATIVE_PLATFORMS, default="CPU",
                          help="platform of every run (default CPU: the vectorised kernels)")
    workload.add_argument("--workload-threads", type=positive_int, default=1,
                          help="CPU threads per run (default 1)")
    workload.add_argument("--workload-fraction", type=float, default=1.0,
                          help="share of the workload to run, in (0, 1] (default 1)")
    workload.add_argument("--single-run", type=float, default=0.0, metavar="DURATION",
                          help="also run one shell this long, to compare its decay time (default: no)")


def workload_main(args: argparse.Namespace, out: Path) -> int:
    """``--workload``: the paper's statistics workload at each --workload-dt, then the long single run."""
    rows = [run_workload(out / "workload" / f"dt_{dt:g}", dt, args.workload_processes, args.workload_replicas,
                         args.workload_platform, args.workload_threads, args.workload_fraction)
            for dt in args.workload_dt]
    write_csv(out / "workload.csv", rows)
    text = [f"{machine_line()}; the paper's statistics workload (negative feedback, non-periodic excitations, "
            f"{args.workload_fraction:g} of 9·10^5 replica-time units, logged every 1.0), native engine", "",
            workload_table(rows), "", f"Process 0 ran: {rows[0]['command']}"]
    if args.single_run:
        single = long_single_run(out / "workload" / "single", args.single_run, args.workload_dt[-1],
                                 args.workload_platform)
        text += ["", f"One shell for {single['duration']:g} time units (dt {single['dt']:g}): "
                 f"tau_c = {single['tau_c']:.3f} ± {single['tau_c_error']:.3f} (error of 10 blocks), "
                 f"{single['wall_seconds']:.0f} s"]
    (out / "workload.md").write_text("\n".join(text) + "\n")
    print("\n".join(text))
    return 0


