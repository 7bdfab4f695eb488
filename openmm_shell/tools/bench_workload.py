"""The wall time of the paper's statistics workload, run the way a user runs it (``openmm-shell bench --workload``).

The workload is the paper's: 9·10^5 replica-time units (9·10^7 replica-steps at dt = 0.01) of the
fullerene with negative area feedback (Eq. 12) and non-periodic excitations, logged every 1 time
unit. It runs as one ordinary ``openmm-shell run feedback-negative`` with ``replicas`` shells in one
Context on the native engine and the fastest platform whose results are the Reference platform's
(:func:`fastest_identical_platform`). The wall time counts everything a user waits for (starting
Python, building the Context, equilibration, logging, checkpoints) and is split into start-up,
equilibration, stepping and logging (:mod:`openmm_shell.tools.bench_timed_run`). The decay time
of C_AA (Eq. 11) is then pooled over every replica, after discarding the first ``discard`` time units.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from openmm_shell.analysis.ensembles import ensemble_series
from openmm_shell.analysis.statistics import decay_time_with_error
from openmm_shell.platforms import NATIVE_PLATFORMS
from openmm_shell.run.directory import load_run
from openmm_shell.run.options import Checked, Number, OptionError, bound
from openmm_shell.tools.output import machine_line, markdown_table, write_csv

#: The paper's statistics: 9·10^5 time units of one shell (9·10^7 steps at dt = 0.01).
PAPER_REPLICA_TIME = 9.0e5
#: Time units discarded at the start of each replica's series (feedback and excitations settle).
DISCARD = 50.0
#: The wall time the whole workload should take on a 2-core machine (s).
TARGET_SECONDS = 60.0
#: Parts of the wall time, as :mod:`~openmm_shell.tools.bench_timed_run` reports them.
PARTS = ("start_up", "equilibration", "stepping", "logging")
#: The time units each replica must run more than: the discarded start and ten rows of logging at
#: every 1 time unit (:func:`run_workload`); and those the long single run needs at least: ten blocks
#: of 100 after the discarded start (its decay-time fit needs three lags above 1/e in each block;
#: blocks of 50 have too few).
MIN_DURATION, MIN_SINGLE_RUN = DISCARD + 10 * 1.0, DISCARD + 10 * 100.0
#: The limits of the --workload options: time steps (from 10^3 to 10^5 steps a time unit; at most
#: 8 of them), replicas, threads, the share of the workload, the long single run's time units.
WORKLOAD_DT = Number(float, 1e-3, 0.1)
WORKLOAD_REPLICAS, WORKLOAD_THREADS = Number(int, 1, 10**5), Number(int, 1, 1024)
WORKLOAD_FRACTION = Number(float, 0.0, 1.0, low_open=True)
SINGLE_RUN = Number(float, 0.0, PAPER_REPLICA_TIME, unit="time units")


def fastest_identical_platform(replicas: int) -> str:
    """The fastest platform whose native results equal the Reference platform's bit for bit: a
    scene's default platform for the native engine (:func:`~openmm_shell.run.schema.default_platform`)."""
    from openmm_shell.run.schema import default_platform

    return default_platform(replicas, "native")


def run_workload(out: Path, dt: float, replicas: int, platform: str | None = None, threads: int | None = None,
                 fraction: float = 1.0, log_interval: float = 1.0) -> dict[str, Any]:
    """Run the workload (or ``fraction`` of it) as one run; return its wall time, split, and pooled decay time.

    Parameters
    ----------
    out : Path
        Directory for the run (``out/run``); replaced if present.
    dt : float
        integrator.dt (time).
    replicas : int
        Shells in the run's Context.
    platform : str, optional
        integrator.platform; default :func:`fastest_identical_platform`.
    threads : int, optional
        CPU platform threads (OPENMM_CPU_THREADS); default one per core.
    fraction : float
        Share of the paper's replica-time to run, in (0, 1].
    log_interval : float
        output.interval (time).

    Returns
    -------
    dict
        dt, platform, threads, replicas, duration (time units per replica), replica_steps,
        wall_seconds and its parts start_up, equilibration, stepping and logging (s),
        replica_steps_per_second, tau_c and tau_c_error (time units), series, and the command.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
    if replicas < 1 or (threads is not None and threads < 1):
        raise ValueError(f"replicas and threads must be >= 1, got {replicas}, {threads}")
    platform = platform or fastest_identical_platform(replicas)
    threads = threads or os.cpu_count() or 1
    duration = round(PAPER_REPLICA_TIME * fraction / replicas)
    if duration <= DISCARD + 10 * log_interval:
        raise ValueError(f"each replica would run {duration} time units, too short to measure a decay time "
                         f"after discarding {DISCARD}: use fewer replicas or a larger fraction")
    out.mkdir(parents=True, exist_ok=True)
    timings = out / "timings.json"
    command = ["run", "feedback-negative", "--out", str(out / "run"), "--overwrite", "--quiet",
               "--set", f"run.replicas={replicas}", "--set", f"run.duration={duration}",
               "--set", f"integrator.dt={dt}", "--set", "run.seed=1", "--set", f"integrator.platform={platform}",
               "--set", "integrator.engine=native", "--set", f"output.interval={log_interval}"]
    env = {**os.environ, "OPENMM_CPU_THREADS": str(threads)}
    began = time.perf_counter()
    process = subprocess.run([sys.executable, "-m", "openmm_shell.tools.bench_timed_run", str(timings), *command],
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.perf_counter() - began
    if process.returncode != 0:
        raise RuntimeError(f"the workload run failed (exit {process.returncode}): {process.stdout.strip()[-300:]}")
    parts = json.loads(timings.read_text())
    parts["start_up"] = wall - parts["equilibration"] - parts["stepping"] - parts["logging"]
    series = ensemble_series(out / "run", discard=DISCARD)[1]
    fit, _ = decay_time_with_error(series, log_interval)
    replica_steps = replicas * round(duration / dt)
    return {"dt": dt, "platform": platform, "threads": threads, "replicas": replicas, "duration": duration,
            "replica_steps": replica_steps, "wall_seconds": wall, **{k: parts[k] for k in PARTS},
            "replica_steps_per_second": replica_steps / wall, "tau_c": float(fit.tau),
            "tau_c_error": float(fit.stderr), "series": len(series), "command": " ".join(command)}


def whole_workload_seconds(row: dict[str, Any]) -> float:
    """The wall time of a :func:`run_workload` row extrapolated to the whole workload (s): its start-up
    and equilibration, and its stepping and logging scaled to the whole replica-time."""
    scale = PAPER_REPLICA_TIME / (row["replicas"] * row["duration"])
    return row["start_up"] + row["equilibration"] + scale * (row["stepping"] + row["logging"])


def workload_table(rows: list[dict[str, Any]]) -> str:
    """The workload rows as Markdown: the wall time and its parts, and the whole workload's extrapolated."""
    return markdown_table(
        ["dt", "engine / platform / precision", "threads", "replicas", "time units per replica", "replica-steps",
         "wall (s)", "start-up (s)", "equilibration (s)", "stepping (s)", "logging (s)", "replica-steps/s",
         "whole workload (s, extrapolated)", "tau_c"],
        [[r["dt"], f"native / {r['platform']} / double", r["threads"], r["replicas"], r["duration"],
          r["replica_steps"], r["wall_seconds"], *(r[k] for k in PARTS), r["replica_steps_per_second"],
          whole_workload_seconds(r), f"{r['tau_c']:.3f} ± {r['tau_c_error']:.3f}"] for r in rows])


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
    blocks = np.array_split(load_run(out).since(DISCARD).areas[0], 10)
    fit, _ = decay_time_with_error(blocks, log_interval)
    return {"duration": duration, "dt": dt, "wall_seconds": wall, "tau_c": float(fit.tau),
            "tau_c_error": float(fit.stderr)}


def add_workload_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``--workload`` options of ``openmm-shell bench``."""
    workload = parser.add_argument_group("the paper's whole statistics workload (instead of the tables)")
    workload.add_argument("--workload", action="store_true",
                          help="time 9·10^5 replica-time units of feedback-negative as one run")
    workload.add_argument("--workload-dt", action=Checked, check=WORKLOAD_DT, most=8, nargs="+", default=[0.01],
                          help="time steps (default: the paper's 0.01)")
    workload.add_argument("--workload-replicas", action=Checked, check=WORKLOAD_REPLICAS, default=100,
                          help="replicas (default 100; each runs 9·10^5 x --workload-fraction / replicas time units, "
                               f"more than {bound(MIN_DURATION)})")
    workload.add_argument("--workload-platform", choices=NATIVE_PLATFORMS, default=None,
                          help="platform (default: the fastest whose results are the Reference platform's)")
    workload.add_argument("--workload-threads", action=Checked, check=WORKLOAD_THREADS, default=None,
                          help="CPU platform threads (default: one per core)")
    workload.add_argument("--workload-fraction", action=Checked, check=WORKLOAD_FRACTION, default=1.0,
                          help="share of the workload to run (default 1)")
    workload.add_argument("--single-run", action=Checked, check=SINGLE_RUN, default=0.0, metavar="DURATION",
                          help=f"also run one shell this long (0 or at least {bound(MIN_SINGLE_RUN)}), to compare its "
                               "decay time (default 0: no)")


def check_workload(args: argparse.Namespace) -> None:
    """:class:`~openmm_shell.run.options.OptionError` naming the options for a workload whose replicas
    would each run less than :data:`MIN_DURATION`, or a single run shorter than :data:`MIN_SINGLE_RUN`."""
    duration = round(PAPER_REPLICA_TIME * args.workload_fraction / args.workload_replicas)
    if duration <= MIN_DURATION:
        raise OptionError(f"--workload-replicas = {args.workload_replicas} with --workload-fraction = "
                          f"{args.workload_fraction!r}: each replica would run {duration} time units, not "
                          f"more than {bound(MIN_DURATION)} (the first {bound(DISCARD)} are discarded); use fewer "
                          "replicas or a larger fraction")
    if 0 < args.single_run < MIN_SINGLE_RUN:
        raise OptionError(f"--single-run = {args.single_run!r}: fewer than {bound(MIN_SINGLE_RUN)} time units "
                          f"(the first {bound(DISCARD)} are discarded, the rest split into 10 blocks of at least 100); "
                          "0 runs none")


def workload_main(args: argparse.Namespace, out: Path) -> int:
    """``--workload``: the paper's statistics workload at each --workload-dt as one run, then the long
    single run; the profile of a step when the whole workload would take over TARGET_SECONDS."""
    rows = []
    for dt in args.workload_dt:
        print(f"workload at dt = {dt:g}: {args.workload_fraction:g} of 9·10^5 replica-time units, "
              f"{args.workload_replicas} replicas in one run ...", flush=True)
        rows.append(run_workload(out / "workload" / f"dt_{dt:g}", dt, args.workload_replicas, args.workload_platform,
                                 args.workload_threads, args.workload_fraction))
    write_csv(out / "workload.csv", rows)
    text = [f"{machine_line()}; the paper's statistics workload (negative feedback, non-periodic excitations, "
            f"{args.workload_fraction:g} of 9·10^5 replica-time units, logged every 1.0), one run", "",
            workload_table(rows), "", f"It ran: openmm-shell {rows[0]['command']}"]
    slow = [r for r in rows if whole_workload_seconds(r) > TARGET_SECONDS]
    if slow:
        from openmm_shell.tools.bench_profile import time_split

        r = slow[0]
        split = time_split(min(r["replicas"], 104), r["platform"], 1000, repeats=3)
        text += ["", f"Target {TARGET_SECONDS:g} s for the whole workload missed at dt = {r['dt']:g}. Profile of one "
                 f"step on {r['platform']} (CPU us per replica-step, one thread): the whole step "
                 f"{split['step_us']:.3f} (`openmm-shell bench --profile` splits it by function); the run's parts "
                 "are above."]
    if args.single_run:
        single = long_single_run(out / "workload" / "single", args.single_run, args.workload_dt[-1],
                                 args.workload_platform or fastest_identical_platform(1))
        text += ["", f"One shell for {single['duration']:g} time units (dt {single['dt']:g}): "
                 f"tau_c = {single['tau_c']:.3f} ± {single['tau_c_error']:.3f} (error of 10 blocks), "
                 f"{single['wall_seconds']:.0f} s"]
    (out / "workload.md").write_text("\n".join(text) + "\n")
    print("\n".join(text))
    return 0
