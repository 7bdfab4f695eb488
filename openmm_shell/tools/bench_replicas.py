"""Replica-steps per second of every engine against R, beside the NumPy reference."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell import native
from openmm_shell.engines import ENGINES
from openmm_shell.engines.base import wait_for_device
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import ShellNetwork, fullerene
from openmm_shell.model.reference import BatchedReference
from openmm_shell.platforms import PLATFORMS
from openmm_shell.run.build import equilibrate
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schedules import replica_onsets
from openmm_shell.run.schema import Scene
from openmm_shell.tools.yardstick import available as yardstick_available
from openmm_shell.tools.yardstick import run_yardstick


def replica_scene(steps: int, seed: int = 1) -> Scene:
    """The scene of :func:`benchmark_replicas` (one replica): the paper's statistics run, for
    ``steps`` steps and the warm-up at dt = 0.01."""
    return load_scene({"pressure": {"feedback": "negative"}, "excitations": {"mode": "nonperiodic"},
                       "run": {"duration": (steps + 10) * 0.01 + 1.0, "seed": seed}})


def benchmark_replicas(replica_counts: list[int], platforms: list[str], steps: int, *,
                       engines: tuple[str, ...] = ("windowed",), precision: str | None = None, slots: int | None = 2,
                       seed: int = 1) -> list[dict[str, Any]]:
    """Replica-steps per second of each engine against R, beside the NumPy reference.

    The workload is the paper's statistics run: the fullerene relaxed at p0 = 0.1, non-periodic
    excitations (intervals uniform in [0, 2], t_r = 1) drawn per replica from ``seed``, negative
    feedback (Eq. 12). Each row times ``steps`` steps of one engine (one Context) after 10
    warm-up steps (excitations applied on the way, logging excluded), and
    :class:`~openmm_shell.model.reference.BatchedReference` over all R replicas for
    min(steps, 20000 // R) steps (at least 2), and the compiled scalar loop
    (:mod:`~openmm_shell.tools.yardstick`, feedback without excitations) for min(steps, 200000 // R)
    steps. ``max_relative_deviation`` compares the first
    min(R, 4) replicas with the NumPy reference after the same steps (``max |dx| / max |x|``).
    Platforms of :data:`openmm_shell.platforms.PLATFORMS` absent here are skipped, and so are the
    per-event engine for R > 1 and the native engine where the plugin has no kernels for a platform.

    Parameters
    ----------
    replica_counts : list of int
        R values.
    platforms : list of str
        OpenMM platform names.
    steps : int
        Timed steps per OpenMM measurement.
    engines : tuple of str
        Names of :data:`openmm_shell.engines.ENGINES`.
    precision : str, optional
        Precision where the platform has that property (default "mixed").
    slots : int or None
        Excitation windows per bond of the windowed engine (see
        :class:`~openmm_shell.engines.windowed.WindowedEngine`).
    seed : int
        Seed of the excitation schedules.

    Returns
    -------
    list of dict
        Keys: engine, platform, precision, replicas, steps, seconds, replica_steps_per_second,
        numpy_replica_steps_per_second, compiled_loop_replica_steps_per_second (None where the
        plugin is not built), max_relative_deviation, window_uploads (in the timed
        steps; None for engines without windows to upload).
    """
    unknown = [p for p in platforms if p not in PLATFORMS] + [e for e in engines if e not in ENGINES]
    if unknown:
        raise ValueError(f"platforms and engines: unknown name {unknown[0]!r} "
                         f"(known: {', '.join(PLATFORMS)}; {', '.join(ENGINES)})")
    if not (isinstance(steps, int) and steps >= 1):
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    if any(not (isinstance(r, int) and r >= 1) for r in replica_counts):
        raise ValueError(f"replica_counts must be integers >= 1, got {replica_counts!r}")
    present = {mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())}
    scene = replica_scene(steps, seed)
    network = fullerene()
    start, _ = equilibrate(scene, network)
    physics = scene.physics(network.total_area(start))  # negative feedback around the relaxed area
    feedback = physics.feedback
    rows = []
    for replicas in replica_counts:
        timelines = [ExcitationTimeline.from_onsets(o, 1.0, 0.01) for o in
                     replica_onsets(scene.replace(run={"replicas": replicas}), network.n_springs)]
        check = min(replicas, 4)
        reference = _reference(network, start, feedback, timelines[:check])
        reference.advance(steps + 10)
        numpy_steps = max(2, min(steps, 20000 // replicas))
        numpy_seconds = _timed(_reference(network, start, feedback, timelines).advance, numpy_steps)
        loop_steps = max(2, min(steps, 200000 // replicas))
        loop_rate = (replicas * loop_steps / run_yardstick(network, start, replicas, loop_steps, feedback=feedback)[0]
                     if yardstick_available() else None)
        for engine_name in engines:
            if engine_name == "per-event" and replicas > 1:
                continue
            for name in [p for p in platforms if p in present]:
                if engine_name == "native" and name not in native.PLATFORMS:
                    continue
                platform = mm.Platform.getPlatformByName(name)
                properties = {"Precision": precision or "mixed"} if "Precision" in platform.getPropertyNames() else {}
                options = {"slots": slots} if engine_name == "windowed" else {}
                engine = ENGINES[engine_name](network, replicas, platform, properties, physics=physics,
                                              timelines=timelines, **options)
                engine.set_state(start)
                engine.step(10)
                wait_for_device(engine.context)
                before, began = engine.counters(), time.perf_counter()
                engine.step(steps)
                wait_for_device(engine.context)
                seconds = time.perf_counter() - began
                x = engine.positions()[:check].reshape(-1, 3)
                uploads = engine.counters().get("window_uploads")
                rows.append({"engine": engine_name, "platform": name, "precision": engine.precision,
                             "replicas": replicas, "steps": steps, "seconds": seconds,
                             "window_uploads": None if uploads is None else uploads - before["window_uploads"],
                             "replica_steps_per_second": replicas * steps / seconds,
                             "numpy_replica_steps_per_second": replicas * numpy_steps / numpy_seconds,
                             "compiled_loop_replica_steps_per_second": loop_rate,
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

