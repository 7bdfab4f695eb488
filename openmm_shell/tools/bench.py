"""``openmm-shell bench``: steps per second of the engine beside the NumPy reference.

Every OpenMM platform present (Reference, CPU, OpenCL, CUDA) and every precision it supports
(:data:`openmm_shell.platforms.PRECISIONS`) runs the paper's network (fullerene, dt 0.01, friction 6,
p0 0.1, from the relaxed state) with and without negative feedback (Eq. 12, on device), non-periodic
excitations and area logging (for the per-event engine its
:class:`~openmm_shell.engines.reporters.AreaReporter` with a
:class:`~openmm_shell.run.guards.ShellGuard`; for the native engine the rows the plugin records,
written by a run's :class:`~openmm_shell.run.log.RunLog`), the way the run loop
(`openmm_shell.run.runner`) drives them. The NumPy
:class:`~openmm_shell.model.reference.ReferenceShell` runs each workload in the same process; the
ratio of the two rates is the figure to quote (absolute rates depend on the machine and on whatever
else it runs). Each rate is the median of ``--repeats`` timed chunks after a warm-up.
"""

from __future__ import annotations

import argparse
import functools
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import openmm as mm
from tqdm import tqdm

from openmm_shell import native
from openmm_shell.engines import ENGINES, equilibrated_shell
from openmm_shell.model.excitations import (
    ExcitationTimeline,
    nonperiodic_onsets,
)
from openmm_shell.model.network import ShellNetwork, fullerene
from openmm_shell.model.physics import PAPER_PHYSICS, ShellPhysics
from openmm_shell.platforms import DEVICE_PLATFORMS, HOST_PLATFORMS, NATIVE_PLATFORMS, PLATFORMS, PRECISIONS
from openmm_shell.run.options import Checked, Number, Numbers, OptionError, Text, bound, refuse_unless_it_fits
from openmm_shell.run.scenes import load_scene
from openmm_shell.tools import bench_gpu, bench_sizes, bench_traffic, yardstick
from openmm_shell.tools.bench_engines import (
    WORKLOADS,
    BenchSetup,
    NumPyEngine,
    Workload,
    guard_cost,
    interleaved_rates,
    native_engine,
    native_row_cost,
    openmm_engine,
    yardstick_steps,
)
from openmm_shell.tools.bench_profile import profile_report
from openmm_shell.tools.bench_replicas import benchmark_replicas, replica_scene
from openmm_shell.tools.bench_report import bench_table, guard_table, plot, replica_table
from openmm_shell.tools.bench_workload import add_workload_arguments, check_workload, workload_main
from openmm_shell.tools.output import machine_line, write_csv

HELP = "steps per second on every OpenMM platform and precision present, beside the NumPy reference"

#: Relaxation to the steady state at p0: the fixed point F = 0 of Eqs. (5)-(6) does not depend on
#: dt, mass or friction, so it is reached at dt = 0.02; after 150 time units the area has
#: converged to round-off (measured: the gap to the plateau falls 6-fold per 10 time units).
RELAX_DT, RELAX_TIME = 0.02, 150.0


#: The platforms of ``bench --quick`` (OpenCL's and CUDA's first Context takes seconds), and its
#: steps per chunk, repeats and warm-up steps.
QUICK_PLATFORMS, QUICK_STEPS = HOST_PLATFORMS, (300, 2, 50)

#: The limits of the options: steps of a chunk or a warm-up, rows between logged rows, repeats, and
#: the R of --replicas and --traffic (memory permitting); --sizes in vertices (the icospheres and
#: Voronoi shells of the build table go to 2.6e6 vertices).
STEPS, REPEATS = Number(int, 1, 10**6), Number(int, 1, 1000)
REPLICA_COUNT = Number(int, 1, 10**7)
SIZES = Number(float, 92, 3e6, unit="vertices")
#: The most steps one engine takes in one workload (--warmup + --repeats x --steps; the NumPy
#: reference runs about 10^4 a second), and the most replica-steps of one --replicas row (R x --steps).
MAX_ENGINE_STEPS, MAX_REPLICA_STEPS = 10**7, 10**10


def present_platforms(wanted: list[str] | None = None) -> tuple[list[str], list[str]]:
    """The OpenMM platforms of :data:`~openmm_shell.platforms.PLATFORMS` present here, and those absent.

    ``wanted`` restricts the list (names as in PLATFORMS); order follows PLATFORMS.
    """
    here = {mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())}
    names = [p for p in PLATFORMS if wanted is None or p in wanted]
    return [p for p in names if p in here], [p for p in names if p not in here]


def relaxed_positions(network: ShellNetwork, pressure: float = PAPER_PHYSICS.pressure, spring_constant: float = 1.0,
                      duration: float = RELAX_TIME, dt: float = RELAX_DT) -> np.ndarray:
    """Steady state of the shell at constant ``pressure`` (no excitations), relaxed from the ground
    state on the Reference platform (friction 6, m 1).

    Returns (N, 3) float64 positions, length units.
    """
    positions, _ = equilibrated_shell(network, int(round(duration / dt)), mm.Platform.getPlatformByName("Reference"),
                                      physics=ShellPhysics(spring_constant=spring_constant, dt=dt, pressure=pressure))
    return positions


def nonperiodic_schedule(network: ShellNetwork, duration: float, seed: int = 1) -> np.ndarray:
    """The paper's non-periodic onsets (intervals uniform in [0, 2]) from t = 0 to ``duration``:
    (K, 2) float64 rows of (time, spring), the same in time units whatever the step."""
    return nonperiodic_onsets(0.0, (0.0, 2.0), duration, network.n_springs, np.random.default_rng(seed))


def benchmark(platforms: list[str], steps: int, repeats: int, warmup: int, log_interval: int,
              workloads: list[Workload] = WORKLOADS, network: ShellNetwork | None = None,
              dt: float = PAPER_PHYSICS.dt, progress: bool = False) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """Steps per second of every (platform, precision) and of NumPy for each workload.

    The engines of one workload are timed in turn (:func:`interleaved_rates`); a rate is the median
    over repeats, a ratio the median of the per-repeat ratios to NumPy, by wall and by CPU time.
    With ``progress``, a bar on stderr counts the timed chunks, naming the workload.

    Returns
    -------
    rows : list of dict
        One per (engine, workload): engine ("NumPy", "per-event" or "native"), platform, precision, workload,
        feedback, excitations, logging (bools), steps_per_second, numpy_steps_per_second, ratio
        (wall clock), cpu_steps_per_second, cpu_ratio (per CPU-second of this process).
    guard : dict
        :func:`guard_cost` of the same setup, and under "native_row_us" :func:`native_row_cost` per
        platform with native kernels.
    """
    network = fullerene() if network is None else network
    start = relaxed_positions(network)
    total = warmup + repeats * steps
    rows: list[dict[str, Any]] = []
    engines = [("NumPy", "numpy", "double")] + [("per-event", p, q) for p in platforms for q in PRECISIONS[p]]
    engines += [("native", p, "double" if p in NATIVE_PLATFORMS else q) for p in platforms if p in native.PLATFORMS
                for q in PRECISIONS[p][:1 if p in NATIVE_PLATFORMS else None]]
    with tempfile.TemporaryFile("w+") as log, tempfile.TemporaryDirectory() as log_dir:
        timeline = ExcitationTimeline.from_onsets(nonperiodic_schedule(network, (total + 1) * dt),
                                                  PAPER_PHYSICS.excitation.lifetime, dt)
        setup = BenchSetup(network, start, timeline, log_interval, log, Path(log_dir), dt)
        bar = tqdm(total=len(workloads) * (len(engines) + 1) * (repeats + 1), unit="chunk", file=sys.stderr,
                   disable=not progress, desc="bench")
        for workload in workloads:
            bar.set_postfix_str(workload.label)
            build = {"NumPy": lambda s, w, *_: NumPyEngine(s, w), "per-event": openmm_engine,
                     "native": native_engine}
            advance = {(engine, name, precision): build[engine](setup, workload, name, precision)
                       for engine, name, precision in engines}
            if yardstick.available() and not (workload.excitations or workload.logging):
                advance[("compiled loop", "none (C++)", "double")] = functools.partial(
                    yardstick_steps, setup, setup.feedback if workload.feedback else None)
            bar.total += (len(advance) - len(engines) - 1) * (repeats + 1)  # the compiled loop, or not
            rates = interleaved_rates(advance, steps, repeats, warmup, bar.update)
            numpy_rates = {clock: np.array(r) for clock, r in rates[engines[0]].items()}
            for key in advance:
                engine, name, precision = key
                wall, cpu = np.array(rates[key]["wall"]), np.array(rates[key]["cpu"])
                rows.append({"engine": engine, "platform": name, "precision": precision, "workload": workload.label,
                             "feedback": workload.feedback, "excitations": workload.excitations,
                             "logging": workload.logging, "steps_per_second": float(np.median(wall)),
                             "numpy_steps_per_second": float(np.median(numpy_rates["wall"])),
                             "ratio": float(np.median(wall / numpy_rates["wall"])),
                             "cpu_steps_per_second": float(np.median(cpu)),
                             "cpu_ratio": float(np.median(cpu / numpy_rates["cpu"]))})
        bar.close()
        guard = guard_cost(setup)
        guard["native_row_us"] = native_row_cost(setup, [p for p in platforms if p in native.PLATFORMS])
    return rows, guard


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell bench``."""
    parser.add_argument("--out", default="bench", action=Checked, check=Text(),
                        help="directory for bench.csv, bench.md, bench.png (default bench)")
    parser.add_argument("--steps", action=Checked, check=STEPS, default=1500,
                        help="steps per timed chunk (default 1500)")
    parser.add_argument("--repeats", action=Checked, check=REPEATS, default=5,
                        help="timed chunks per engine, in turn with the others; the median is reported (default 5)")
    parser.add_argument("--warmup", action=Checked, check=STEPS, default=200, help="untimed steps first (default 200)")
    parser.add_argument("--log-interval", action=Checked, check=STEPS, default=10,
                        help="steps between logged rows in the logging workloads (default 10 = 0.1 time units)")
    parser.add_argument("--platforms", nargs="+", choices=PLATFORMS, help="platforms to try (default: all present)")
    parser.add_argument("--quick", action="store_true", help="a first look in about half a minute: the plain and the "
                        f"full workload, {' and '.join(QUICK_PLATFORMS)} unless --platforms, {QUICK_STEPS[0]} steps x "
                        f"{QUICK_STEPS[1]} repeats")
    parser.add_argument("--replicas", action=Checked, check=Numbers(REPLICA_COUNT, 16), metavar="N,N,...",
                        help="also time N shells in one Context on every engine (openmm_shell.tools.bench_replicas)")
    parser.add_argument("--engines", nargs="+", choices=sorted(ENGINES), default=sorted(ENGINES),
                        help="engines timed with --replicas (default: all; per-event runs R = 1 only)")
    add_workload_arguments(parser)
    parser.add_argument("--profile", action="store_true",
                        help="instead of the tables: a profile of one native step (time split, and callgrind "
                             "instruction counts where valgrind is installed)")
    parser.add_argument("--gpu", choices=DEVICE_PLATFORMS, help="instead: the GPU check on this platform "
                        "(openmm_shell.tools.bench_gpu; what examples/gpu_check.sh runs)")
    parser.add_argument("--traffic", action=Checked, check=REPLICA_COUNT, metavar="R",
                        help="instead: host <-> device transfers per 1000 steps of R replicas on the native engine's "
                             "GPU platform (openmm_shell.tools.bench_traffic)")
    parser.add_argument("--sizes", action=Checked, check=SIZES, metavar="N", help="instead: build cost and steps/s of "
                        "shells of 92 to N vertices on every engine and platform (openmm_shell.tools.bench_sizes)")
    parser.epilog = (f"Together: at most {bound(MAX_ENGINE_STEPS)} steps per engine and workload (--warmup + "
                     f"--repeats x --steps) and {bound(MAX_REPLICA_STEPS)} replica-steps per --replicas row (N x "
                     "--steps); the shells of --replicas, --traffic and --sizes must fit in this machine's memory "
                     "(the estimate by which `openmm-shell run` refuses run.replicas); all checked before any work.")


def check_arguments(args: argparse.Namespace) -> None:
    """:class:`~openmm_shell.run.options.OptionError` naming the options for a bench beyond
    :data:`MAX_ENGINE_STEPS` or :data:`MAX_REPLICA_STEPS`, or whose shells (--replicas on each engine
    but per-event, which runs R = 1; --traffic; the largest icosphere of --sizes) would not fit in
    this machine's memory (:func:`~openmm_shell.run.options.refuse_unless_it_fits`)."""
    from openmm_shell.tools.bench_sizes import icosphere_subdivisions
    from openmm_shell.tools.bench_traffic import traffic_scene

    steps = args.warmup + args.repeats * args.steps
    if steps > MAX_ENGINE_STEPS:
        raise OptionError(f"--warmup + --repeats x --steps = {args.warmup} + {args.repeats} x {args.steps} = {steps} "
                          f"steps per engine and workload, more than {bound(MAX_ENGINE_STEPS)}; lower one")
    if args.replicas:
        largest = max(args.replicas)
        if largest * args.steps > MAX_REPLICA_STEPS:
            raise OptionError(f"--replicas {largest} x --steps {args.steps} = {largest * args.steps:.3g} replica-steps "
                              f"per row, more than {bound(MAX_REPLICA_STEPS)}; lower one")
        scene = replica_scene(args.steps)
        for engine in sorted(set(args.engines) - {"per-event"}):
            refuse_unless_it_fits("--replicas", largest, scene.replace(integrator={"engine": engine}), largest)
    if args.traffic:
        refuse_unless_it_fits("--traffic", args.traffic, traffic_scene(1), args.traffic)
    if args.sizes:
        network = {"kind": "icosphere", "subdivisions": icosphere_subdivisions(args.sizes)}
        refuse_unless_it_fits("--sizes", args.sizes, load_scene({}).replace(network=network), 1)
    if args.workload:
        check_workload(args)


def main(args: argparse.Namespace) -> int:
    """``openmm-shell bench``: time the engines, print the tables, write them under ``--out``."""
    if args.quick:
        args.steps, args.repeats, args.warmup = QUICK_STEPS
    check_arguments(args)
    if args.workload or args.profile:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        if args.workload:
            return workload_main(args, out)
        report = f"{machine_line()}\n\n" + profile_report(replicas=50, steps=2000)
        (out / "profile.md").write_text(report)
        print(report + f"\nwrote {out / 'profile.md'}")
        return 0
    platforms, absent = present_platforms(args.platforms)
    for name in absent:
        print(f"{name}: not present here, skipped")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.sizes:
        return bench_sizes.run(out, args.sizes, platforms, tuple(args.engines))
    if args.traffic:
        return bench_traffic.run(args.traffic, platforms, out)
    if args.gpu:
        return bench_gpu.run(args.gpu, out)
    workloads = WORKLOADS
    if args.quick:
        for name in [p for p in platforms if not args.platforms and p not in QUICK_PLATFORMS]:
            print(f"{name}: left out by --quick (name it with --platforms)")
        platforms = [p for p in platforms if args.platforms or p in QUICK_PLATFORMS]
        workloads = [WORKLOADS[0], WORKLOADS[-1]]
    rows, guard = benchmark(platforms, args.steps, args.repeats, args.warmup, args.log_interval, workloads,
                            progress=True)
    caption = (f"{machine_line()}; fullerene (92 vertices), dt {PAPER_PHYSICS.dt}, median of {args.repeats} x "
               f"{args.steps} steps after {args.warmup}; logging every {args.log_interval} steps")
    text = [caption, "", bench_table(rows), "", "Cost of a logged row:", "",
            guard_table(guard, rows, args.log_interval)]
    write_csv(out / "bench.csv", rows)
    plot(rows, out / "bench.png")
    if args.replicas:
        replica_rows = benchmark_replicas(args.replicas, platforms, args.steps, engines=tuple(args.engines))
        write_csv(out / "replicas.csv", replica_rows)
        text += ["", "Replicas in one Context:", "", replica_table(replica_rows)]
    (out / "bench.md").write_text("\n".join(text) + "\n")
    print("\n".join(text))
    print(f"\nwrote {out / 'bench.csv'}, {out / 'bench.md'}, {out / 'bench.png'}")
    return 0
