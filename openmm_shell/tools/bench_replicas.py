"""Replica-steps per second of the windowed engine against R, beside the NumPy reference."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.engines.windowed import WindowedEngine
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import ShellNetwork, fullerene
from openmm_shell.model.reference import BatchedReference
from openmm_shell.run.build import equilibrate
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schedules import replica_onsets
from openmm_shell.run.schema import PLATFORMS, PRECISIONS


def benchmark_replicas(replica_counts: list[int], platforms: list[str], steps: int, *,
                       precision: str | None = None, slots: int | None = 2, seed: int = 1) -> list[dict[str, Any]]:
    """Replica-steps per second of the windowed engine (:class:`~openmm_shell.engines.windowed.WindowedEngine`)
    against R, beside the NumPy reference.

    The workload is the paper's statistics run: the fullerene relaxed at p0 = 0.1, non-periodic
    excitations (intervals uniform in [0, 2], t_r = 1) drawn per replica from ``seed``, negative
    feedback (Eq. 12). Each row times ``steps`` steps of one Context after 10 warm-up steps
    (window uploads included and counted, logging excluded), and :class:`BatchedReference` over all R
    replicas for min(steps, 20000 // R) steps (at least 2). ``max_relative_deviation`` compares
    the first min(R, 4) replicas with the NumPy reference after the same steps
    (max |dx| / max |x|). Platforms of :data:`openmm_shell.run.scenes.PLATFORMS` absent here are skipped.

    Parameters
    ----------
    replica_counts : list of int
        R values.
    platforms : list of str
        OpenMM platform names.
    steps : int
        Timed steps per OpenMM measurement.
    precision : str, optional
        Precision where the platform has that property (default "mixed").
    slots : int or None
        Excitation windows per bond (see :class:`~openmm_shell.engines.windowed.WindowedEngine`).
    seed : int
        Seed of the excitation schedules.

    Returns
    -------
    list of dict
        Keys: platform, precision, replicas, slots, steps, seconds, window_uploads,
        replica_steps_per_second, numpy_replica_steps_per_second, max_relative_deviation.
    """
    unknown = [p for p in platforms if p not in PLATFORMS]
    if unknown:
        raise ValueError(f"platforms: unknown platform {unknown[0]!r} (known: {', '.join(PLATFORMS)})")
    if not (isinstance(steps, int) and steps >= 1):
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    if any(not (isinstance(r, int) and r >= 1) for r in replica_counts):
        raise ValueError(f"replica_counts must be integers >= 1, got {replica_counts!r}")
    present = {mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())}
    scene = load_scene({"pressure": {"feedback": "negative"}, "excitations": {"mode": "nonperiodic"},
                        "run": {"duration": (steps + 10) * 0.01 + 1.0, "seed": seed}})
    network = fullerene()
    start, _ = equilibrate(scene, network)
    feedback = PressureFeedback("negative", 0.1, network.total_area(start), 1100.0)
    rows = []
    for name in [p for p in platforms if p in present]:
        platform = mm.Platform.getPlatformByName(name)
        properties = {"Precision": precision or "mixed"} if "Precision" in platform.getPropertyNames() else {}
        for replicas in replica_counts:
            timelines = [ExcitationTimeline.from_onsets(o, 1.0, 0.01) for o in
                         replica_onsets({**scene, "run": {**scene["run"], "replicas": replicas}}, network.n_springs)]
            ensemble = WindowedEngine(network, replicas, platform, properties, feedback=feedback, timelines=timelines,
                                slots=slots)
            ensemble.set_state(start)
            ensemble.step(10)
            uploads, began = ensemble.uploads, time.perf_counter()
            ensemble.step(steps)
            seconds = time.perf_counter() - began
            check = min(replicas, 4)
            reference = _reference(network, start, feedback, timelines[:check])
            reference.advance(steps + 10)
            x = ensemble.positions()[:check].reshape(-1, 3)
            numpy_steps = max(2, min(steps, 20000 // replicas))
            numpy_seconds = _timed(_reference(network, start, feedback, timelines).advance, numpy_steps)
            rows.append({"platform": name, "precision": properties.get("Precision", PRECISIONS[name][0]),
                         "replicas": replicas, "slots": ensemble.slots, "steps": steps, "seconds": seconds,
                         "window_uploads": ensemble.uploads - uploads,
                         "replica_steps_per_second": replicas * steps / seconds,
                         "numpy_replica_steps_per_second": replicas * numpy_steps / numpy_seconds,
                         "max_relative_deviation": float(np.max(np.abs(x - reference.positions))
                                                         / np.max(np.abs(reference.positions)))})
    return rows


def _reference(network: ShellNetwork, start: np.ndarray, feedback: PressureFeedback,
               timelines: list[ExcitationTimeline]) -> BatchedReference:
    reference = BatchedReference(network, len(timelines), timelines=timelines, feedback=feedback)
    reference.positions = np.tile(start, (len(timelines), 1))
    return reference


def _timed(function, *args) -> float:
    began = time.perf_counter()
    function(*args)
    return time.perf_counter() - began

