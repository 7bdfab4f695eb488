"""The GPU check: the native and Custom* engines on a GPU platform against Reference, and their speed.

``openmm-shell bench --gpu CUDA`` (what ``examples/gpu_check.sh`` runs on a machine with an NVIDIA
GPU) writes one table, ``gpu_check.md``:

1. correctness: 16 replicas of the paper's ensemble (negative feedback, non-periodic excitations,
   different per replica) for 2000 steps in each precision, on the native and windowed engines, against
   the native engine on Reference: the largest relative deviation of an area and of a position;
2. speed: replica-steps/s of R = 10^3, 10^4, 10^5 replicas (native; windowed to 10^4) in mixed and
   double precision, with the wall time of the paper's whole statistics workload (9*10^7 replica-steps);
3. one big icosphere shell (10^6 vertices and more) on the native and per-event engines: steps/s.

The native engine's rows (2 and 3) come first, the Custom* engines' after them.

Rows that would start after ``budget`` seconds are skipped and say so, so that the check ends inside a
GPU lease. On OpenCL (PoCL here) the same code runs at small sizes as a test.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.engines import ENGINES
from openmm_shell.engines.base import Engine, wait_for_device
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.network import ShellNetwork, fullerene, icosphere
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.run.build import equilibrate
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schedules import replica_onsets

#: The paper's statistics workload: 100 runs of 9*10^4 time units at dt 0.01.
WORKLOAD_REPLICA_STEPS = 9e7


class GpuCheck:
    """The paper's ensemble (fullerene relaxed at p0 = 0.1, negative feedback, non-periodic
    excitations drawn per replica) for up to ``max_replicas`` replicas and ``steps`` steps."""

    def __init__(self, max_replicas: int, steps: int) -> None:
        self.network = fullerene()
        scene = load_scene({"pressure": {"feedback": "negative"}, "excitations": {"mode": "nonperiodic"},
                            "run": {"duration": (steps + 20) * 0.01}})
        self.start, _ = equilibrate(scene, self.network)
        self.physics = scene.physics(self.network.total_area(self.start))  # negative feedback around it
        ensemble = scene.replace(run={"replicas": max_replicas})  # no run: no memory check
        self.timelines = [ExcitationTimeline.from_onsets(o, 1.0, 0.01)
                          for o in replica_onsets(ensemble, self.network.n_springs)]

    def engine(self, name: str, replicas: int, platform: str, precision: str | None) -> Engine:
        """An engine of R replicas started at the relaxed shell."""
        properties = {"Precision": precision} if precision else {}
        engine = ENGINES[name](self.network, replicas, mm.Platform.getPlatformByName(platform), properties,
                               physics=self.physics, timelines=self.timelines[:replicas])
        engine.set_state(self.start)
        return engine


def _deviations(engine: Engine, reference: Engine) -> tuple[float, float]:
    areas, reference_areas = engine.areas(), reference.areas()
    x, x_reference = engine.positions(), reference.positions()
    return (float(np.max(np.abs(areas - reference_areas) / reference_areas)),
            float(np.max(np.abs(x - x_reference)) / np.max(np.abs(x_reference))))


def _timed(engine: Engine, steps: int) -> float:
    """Seconds for ``steps`` steps after 10 warm-up steps, the device waited for."""
    engine.step(10)
    wait_for_device(engine.context)
    began = time.perf_counter()
    engine.step(steps)
    wait_for_device(engine.context)
    return time.perf_counter() - began


def gpu_check(platform: str, *, correctness_replicas: int = 16, correctness_steps: int = 2000,
              replica_counts: tuple[int, ...] = (1000, 10000, 100000), windowed_max: int = 10000,
              replica_steps: float = 2e7, sphere_subdivisions: tuple[int, ...] = (8, 9), sphere_steps: int = 200,
              precisions: tuple[str, ...] = ("mixed", "double"), budget: float = 420.0,
              log: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """Run the check; one dict per row of the table (see :func:`gpu_table`).

    Parameters
    ----------
    platform : str
        "CUDA" or "OpenCL".
    correctness_replicas, correctness_steps : int
        The ensemble compared with Reference in each precision.
    replica_counts : tuple of int
        R of the speed rows; the windowed engine only up to ``windowed_max``.
    replica_steps : float
        Replica-steps timed per speed row (steps = max(20, replica_steps / R)).
    sphere_subdivisions : tuple of int
        Icosphere subdivisions of the big-shell rows (8: 655,362 vertices; 9: 2,621,442).
    sphere_steps : int
        Steps timed per big-shell row.
    precisions : tuple of str
        Precisions of the speed rows.
    budget : float
        Seconds after which the remaining rows are skipped.
    log : callable
        Called with each finished row's line (progress).
    """
    began = time.perf_counter()
    longest = max(correctness_steps, *(max(20, int(replica_steps / r)) for r in replica_counts))
    check = GpuCheck(max((*replica_counts, correctness_replicas)), longest + 20)
    rows: list[dict[str, Any]] = []

    def add(row: dict[str, Any]) -> None:
        rows.append(row)
        log(" ".join(f"{k}={v}" for k, v in row.items()))

    def over_budget(what: dict[str, Any]) -> bool:
        if time.perf_counter() - began > budget:
            add({**what, "note": f"skipped: the {budget:.0f} s budget was spent"})
            return True
        return False

    reference = check.engine("native", correctness_replicas, "Reference", None)
    reference.step(correctness_steps)
    for engine_name in ("native", "windowed"):
        for precision in ("double", "mixed", "single"):
            what = {"part": "correctness", "engine": engine_name, "platform": platform, "precision": precision,
                    "replicas": correctness_replicas, "steps": correctness_steps}
            if over_budget(what):
                continue
            engine = check.engine(engine_name, correctness_replicas, platform, precision)
            engine.step(correctness_steps)
            area_deviation, position_deviation = _deviations(engine, reference)
            add({**what, "area_deviation": area_deviation, "position_deviation": position_deviation})
    # The native engine first (the targets), then the Custom* engines, whose Systems take longest to build.
    spheres = {subdivisions: icosphere(subdivisions) for subdivisions in sphere_subdivisions}
    for native_first in (True, False):
        for replicas in replica_counts:
            steps = max(20, int(replica_steps / replicas))  # as in `longest`
            engine_name = "native" if native_first else "windowed"
            if engine_name == "windowed" and replicas > windowed_max:
                continue
            for precision in precisions:
                what = {"part": "replicas", "engine": engine_name, "platform": platform, "precision": precision,
                        "replicas": replicas, "steps": steps}
                if over_budget(what):
                    continue
                built = time.perf_counter()
                engine = check.engine(engine_name, replicas, platform, precision)
                build_seconds = time.perf_counter() - built
                rate = replicas * steps / _timed(engine, steps)
                add({**what, "build_seconds": build_seconds, "replica_steps_per_second": rate,
                     "workload_seconds": WORKLOAD_REPLICA_STEPS / rate})
                del engine
        for network in spheres.values():
            for precision in ("mixed", "double"):
                engine_name = "native" if native_first else "per-event"
                what = {"part": "one big shell", "engine": engine_name, "platform": platform, "precision": precision,
                        "replicas": 1, "vertices": network.n_vertices, "steps": sphere_steps}
                if over_budget(what):
                    continue
                add({**what, **_big_shell_rate(network, engine_name, platform, precision, sphere_steps)})
    return rows


def _big_shell_rate(network: ShellNetwork, engine_name: str, platform: str, precision: str,
                    steps: int) -> dict[str, float]:
    """Build time and steps/s of one shell of ``network`` at constant p = 0.02 (no feedback), from
    its ground state."""
    built = time.perf_counter()
    engine = ENGINES[engine_name](network, 1, mm.Platform.getPlatformByName(platform), {"Precision": precision},
                                  physics=ShellPhysics(pressure=0.02))
    build_seconds = time.perf_counter() - built
    return {"build_seconds": build_seconds, "steps_per_second": steps / _timed(engine, steps)}


def gpu_table(rows: list[dict[str, Any]]) -> str:
    """One Markdown table of :func:`gpu_check` rows."""
    header = ("| part | engine | platform | precision | R | vertices | steps | build s | replica-steps/s "
              "| 9e7 workload s | steps/s | max rel dA vs Reference | max rel dx vs Reference | note |")
    lines = [header, "|" + " --- |" * (header.count("|") - 1)]

    def cell(row: dict[str, Any], key: str, form: str) -> str:
        return format(row[key], form) if key in row else ""

    for row in rows:
        lines.append("| " + " | ".join([
            row["part"], row["engine"], row["platform"], row["precision"], str(row["replicas"]),
            str(row.get("vertices", 92)), str(row["steps"]), cell(row, "build_seconds", ".1f"),
            cell(row, "replica_steps_per_second", ",.0f"), cell(row, "workload_seconds", ".1f"),
            cell(row, "steps_per_second", ",.0f"), cell(row, "area_deviation", ".1e"),
            cell(row, "position_deviation", ".1e"), row.get("note", "")]) + " |")
    return "\n".join(lines)


def run(platform: str, out: Path, **options: Any) -> int:
    """``bench --gpu``: the check on ``platform``, written to ``out/gpu_check.md``."""
    from openmm_shell.tools.output import machine_line

    rows = gpu_check(platform, **options)
    report = f"{machine_line()}; platform {platform}\n\n{gpu_table(rows)}\n"
    (out / "gpu_check.md").write_text(report)
    print("\n" + report + f"\nwrote {out / 'gpu_check.md'}")
    return 0
