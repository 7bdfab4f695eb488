"""Host <-> device traffic of the native engine on a GPU platform, per 1000 steps, by what is read
between chunks of steps: nothing, the areas (the device read-out), or a full record as the run loop
writes it (positions, from which the guards and area.csv rows are made).

Stepping itself transfers nothing: the windows, the feedback and the areas stay on the device
(plugin/platforms/common). The counts are the engine's own calls
(:attr:`~openmm_shell.engines.native.NativeEngine.host_traffic`: each call is one download or upload
of the stated size), not a trace of the driver.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import openmm as mm

from openmm_shell.engines.base import wait_for_device
from openmm_shell.engines.native import NativeEngine
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.platforms import NATIVE_PLATFORMS
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schedules import replica_onsets
from openmm_shell.run.schema import Scene

#: What is read after each chunk, by name.
READOUTS = ("none", "areas", "records")
#: Steps between two read-outs, and chunks timed per read-out, of ``bench --traffic``.
CHUNK_STEPS, CHUNKS = 100, 2


def traffic_scene(replicas: int, chunk_steps: int = CHUNK_STEPS, chunks: int = CHUNKS) -> Scene:
    """The scene of :func:`host_traffic`: the paper's ensemble of ``replicas`` shells, long enough for
    every read-out's chunks."""
    return load_scene({"pressure": {"feedback": "negative"}, "excitations": {"mode": "nonperiodic"},
                       "run": {"replicas": replicas, "duration": (chunks * chunk_steps * len(READOUTS) + 20) * 0.01}})


def host_traffic(platform: str, replicas: int, chunk_steps: int, chunks: int,
                 precision: str = "mixed") -> list[dict[str, Any]]:
    """Transfers and time per 1000 steps of R replicas of the paper's ensemble (negative feedback,
    non-periodic excitations) for each read-out of :data:`READOUTS`.

    Parameters
    ----------
    platform : str
        A GPU platform the plugin has kernels for ("OpenCL", "CUDA").
    replicas : int
        R.
    chunk_steps : int
        Steps between two read-outs (100 = one time unit at dt 0.01).
    chunks : int
        Chunks timed per read-out.
    precision : str
        The Context's ``Precision``.

    Returns
    -------
    list of dict
        Keys: platform, precision, replicas, readout, chunk_steps, calls_per_1000_steps,
        bytes_per_1000_steps, seconds_per_1000_steps (wall time of steps and read-outs; the difference
        from the "none" row is the cost of the read-out).
    """
    network = fullerene()
    scene = traffic_scene(replicas, chunk_steps, chunks)
    timelines = [ExcitationTimeline.from_onsets(o, 1.0, 0.01) for o in replica_onsets(scene, network.n_springs)]
    area = network.total_area(network.positions)
    engine = NativeEngine(network, replicas, mm.Platform.getPlatformByName(platform), {"Precision": precision},
                          physics=ShellPhysics(feedback=PressureFeedback("negative", 0.1, 3.5 * area, 6.0 * area)),
                          timelines=timelines)
    engine.step(10)
    engine.areas()
    reads = {"none": lambda: None, "areas": engine.areas, "records": engine.positions}
    rows = []
    for readout in READOUTS:
        before, began = dict(engine.host_traffic), time.perf_counter()
        for _ in range(chunks):
            engine.step(chunk_steps)
            reads[readout]()
        after = dict(engine.host_traffic)
        wait_for_device(engine.context)  # not counted
        seconds = time.perf_counter() - began
        per_1000 = 1000 / (chunks * chunk_steps)
        rows.append({"platform": platform, "precision": engine.precision, "replicas": replicas, "readout": readout,
                     "chunk_steps": chunk_steps,
                     "calls_per_1000_steps": (after["calls"] - before["calls"]) * per_1000,
                     "bytes_per_1000_steps": (after["bytes"] - before["bytes"]) * per_1000,
                     "seconds_per_1000_steps": seconds * per_1000})
    return rows


def traffic_table(rows: list[dict[str, Any]]) -> str:
    """A Markdown table of :func:`host_traffic` rows."""
    lines = ["| platform | precision | R | read per chunk | chunk (steps) | calls / 1000 steps | MB / 1000 steps "
             "| s / 1000 steps |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        lines.append(f"| {row['platform']} | {row['precision']} | {row['replicas']} | {row['readout']} "
                     f"| {row['chunk_steps']} | {row['calls_per_1000_steps']:g} | "
                     f"{row['bytes_per_1000_steps'] / 1e6:.3f} | {row['seconds_per_1000_steps']:.2f} |")
    return "\n".join(lines)



def run(replicas: int, platforms: list[str], out: Path) -> int:
    """``bench --traffic R``: :func:`host_traffic` on the first GPU platform of ``platforms`` that the
    native engine has kernels for, written to ``out/traffic.md``."""
    from openmm_shell import native
    from openmm_shell.tools.output import machine_line

    gpu = [p for p in platforms if p in native.PLATFORMS and p not in NATIVE_PLATFORMS]
    if not gpu:
        print("--traffic: the native engine has no GPU platform here: "
              + "; ".join(f"{p}: {why}" for p, why in native.GPU_UNAVAILABLE.items()))
        return 1
    rows = host_traffic(gpu[0], replicas, chunk_steps=CHUNK_STEPS, chunks=CHUNKS)
    report = f"{machine_line()}\n\n{traffic_table(rows)}\n"
    (out / "traffic.md").write_text(report)
    print(report + f"\nwrote {out / 'traffic.md'}")
    return 0
