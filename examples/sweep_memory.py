"""The memory of a long sweep's main process: its resident set size (RSS) when 10 %, 50 % and 100 %
of the points have finished, for a sweep of 10^4 points on a LocalCluster.

The main process is the one that runs ``openmm-shell sweep``: the Dask client and, for a
``LocalCluster``, the scheduler. Its memory must not grow with the points finished or pending
(:func:`openmm_shell.sweep.executor.run_points` holds a bounded window of tasks).

- default: real points, each a run of a 12-vertex icosphere for one step (no equilibration), on the
  Reference platform: the sweep machinery with everything a point does (its directory, summary,
  observables), about 20 ms of work per point;
- ``--stub``: each point is a function that returns a completed outcome at once and writes
  nothing: the sweep machinery alone.

``--budget`` (seconds) and ``--max-rss`` (GB) stop the sweep early, through the same path as
Ctrl-C (finished points are kept), so that a main process that grows cannot take the machine's
memory. Prints the RSS at each milestone reached.

    python examples/sweep_memory.py [--points 10000] [--workers 1] [--stub] [--budget 600] [--max-rss 4]
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

import psutil

from openmm_shell.sweep import executor
from openmm_shell.sweep.command import run_sweep
from openmm_shell.sweep.spec import read_sweep

#: A point as short as a valid run gets: one step of the smallest icosphere, no equilibration.
TINY_SWEEP = """[sweep]
scene = "nonperiodic"
seeds = {seeds}
blocks = 2
[sweep.set]
"integrator.platform" = "Reference"
"network.kind" = "icosphere"
"network.subdivisions" = 0
"run.equilibrate" = 0.0
"run.duration" = 0.01
"""
MILESTONES = (0.1, 0.5, 1.0)


def stub_point(directory: str, scene: dict, discard: float, blocks: int) -> dict:
    """A completed point's outcome at once, its run directory untouched (``--stub``)."""
    return {"status": "completed", "reason": None, "observables": None, "ran": "yes", "from_step": 0,
            "session_seconds": 0.0, "wall_seconds": 0.0, "steps_per_second": None, "worker": f"stub:{os.getpid()}"}


def watch(total: int, budget: float, max_rss: float) -> list[tuple[int, float, float]]:
    """Record the main process's RSS whenever a milestone of ``total`` finished points is reached
    (rows of points finished, RSS in MB, seconds), and stop the sweep past ``budget`` seconds or
    ``max_rss`` GB, by patching :class:`~openmm_shell.sweep.executor.SweepProgress`."""
    process, began = psutil.Process(), time.perf_counter()
    marks = sorted({math.ceil(fraction * total) for fraction in MILESTONES})
    rows = [(0, process.memory_info().rss / 2**20, 0.0)]
    finish = executor.SweepProgress.finish

    def finish_and_measure(bar: executor.SweepProgress, status: str) -> None:
        finish(bar, status)
        finished, rss = bar.done + bar.failed, process.memory_info().rss
        seconds = time.perf_counter() - began
        if finished in marks:
            rows.append((finished, rss / 2**20, seconds))
        if seconds > budget or rss > max_rss * 2**30:
            rows.append((finished, rss / 2**20, seconds))
            raise KeyboardInterrupt  # the sweep's own Ctrl-C path: finished points are kept

    executor.SweepProgress.finish = finish_and_measure
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10_000)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--stub", action="store_true", help="points that return at once (the machinery alone)")
    parser.add_argument("--budget", type=float, default=math.inf, help="stop after this many seconds")
    parser.add_argument("--max-rss", type=float, default=4.0, help="stop when the main process exceeds this, GB")
    parser.add_argument("--out", help="sweep directory (default: a temporary one, removed afterwards)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "tiny.toml"
        path.write_text(TINY_SWEEP.format(seeds=list(range(1, args.points + 1))))
        if args.stub:
            executor.run_point = stub_point
        rows = watch(args.points, args.budget, args.max_rss)
        began = time.perf_counter()
        status = run_sweep(read_sweep(path), Path(args.out or Path(scratch) / "out"), args.workers, progress=False)
        wall = time.perf_counter() - began
    kind = "stub points" if args.stub else "real points (12-vertex icosphere, 1 step, Reference)"
    print(f"{args.points} {kind}, {args.workers} worker(s): exit status {status}, {wall:.1f} s in all")
    print("points finished | main process RSS (MB) | seconds")
    for finished, rss, seconds in rows:
        print(f"{finished:15d} | {rss:20.0f} | {seconds:7.1f}")


if __name__ == "__main__":
    main()
