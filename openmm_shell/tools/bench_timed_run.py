"""One ordinary ``openmm-shell run`` with its wall time split by part, for ``bench --workload``.

``python -m openmm_shell.tools.bench_timed_run TIMINGS.json run SCENE ...`` runs the command line
after ``TIMINGS.json`` through :func:`openmm_shell.cli.main`, as ``openmm-shell`` does, and writes
to TIMINGS.json the seconds spent in each part: ``equilibration`` (the run's equilibration),
``stepping`` (the engine's :meth:`~openmm_shell.engines.base.Engine.advance`: its steps and the rows
it records on the way, in C++ for the native engine), ``logging`` (the rows' checks and writing,
trajectory frames, checkpoints and the summary) and
``in_process`` (from the start of this module to the end of the run). What the process spent
before (the interpreter's start) the caller measures from outside.
"""

from __future__ import annotations

import functools
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

BEGAN = time.perf_counter()


def timed(function: Callable[..., Any], totals: dict[str, float], part: str) -> Callable[..., Any]:
    """``function`` adding its wall time to ``totals[part]`` at each call."""
    @functools.wraps(function)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        began = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            totals[part] += time.perf_counter() - began

    return wrapper


def timed_main(argv: list[str]) -> tuple[int, dict[str, float]]:
    """Run ``openmm-shell`` with ``argv``; its exit status and the seconds of each part."""
    from openmm_shell import cli
    from openmm_shell.run import runner

    totals = {"equilibration": 0.0, "stepping": 0.0, "logging": 0.0}
    runner.equilibrate = timed(runner.equilibrate, totals, "equilibration")
    for name in ("_record", "checkpoint", "_finish"):
        setattr(runner.Run, name, timed(getattr(runner.Run, name), totals, "logging"))
    build_engine = runner.Run._build_engine

    def build_timed_engine(run: runner.Run) -> None:
        build_engine(run)
        run.engine.advance = timed(run.engine.advance, totals, "stepping")

    runner.Run._build_engine = build_timed_engine
    status = cli.main(argv)
    totals["in_process"] = time.perf_counter() - BEGAN
    return status, totals


if __name__ == "__main__":
    code, parts = timed_main(sys.argv[2:])
    Path(sys.argv[1]).write_text(json.dumps(parts))
    sys.exit(code)
