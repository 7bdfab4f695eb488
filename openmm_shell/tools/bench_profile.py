"""A profile of one step of the native engine (``openmm-shell bench --profile``).

Two views of the paper's statistics workload (R relaxed fullerenes, negative feedback, non-periodic
excitation windows):

- **time**: microseconds per shell-step of the whole step, and of the same particles' step in a
  Context without the ``ShellForce`` (the integrator and the platform's own per-step work, step by
  step). Where the CPU platform takes many steps per call (replica shells and nothing else), that
  per-step work is skipped, so the difference is not the force's share there; the instructions
  show the split. Minimum over repeats, CPU time of this process, one thread.
- **instructions**: where the instructions of a step go, by function, counted by valgrind's
  callgrind in a child process (exact and repeatable on a busy machine; valgrind runs the AVX2
  clone of the vectorised loops, as it has no AVX-512). Skipped with a reason where valgrind is
  absent.
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.engines.native import NativeEngine
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.network import fullerene
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schedules import replica_onsets
from openmm_shell.tools.output import markdown_table

#: Function-name fragments (as callgrind_annotate prints them) -> what they are, in table order.
PARTS = (("computeLanes", "springs, area, volume, pressure forces (vectorised lanes)"),
         ("CpuShellBatch::stepBlock", "many steps per call: lanes leapfrog, windows, noise, gather / scatter (self)"),
         ("CpuShellBatch::computeBlock", "gather / scatter of a block of shells (self)"),
         ("ReferenceShellForce::computeShell", "springs, area, volume, pressure forces (shell by shell)"),
         ("beginEvaluation", "excitation windows"),
         ("IntegrateFrictionLeapfrogStepKernel::execute(", "friction leapfrog, Eqs. (5)-(6)"),
         ("CpuCalcForcesAndEnergyKernel::beginComputation", "CPU platform: before the forces"),
         ("CpuCalcForcesAndEnergyKernel::finishComputation", "CPU platform: after the forces"))
STEP = "FrictionLeapfrogIntegrator::step"
#: Parts that run on the CPU platform's thread pool, outside the calling thread's step.
POOL_PARTS = ("CpuCalcForcesAndEnergyKernel::beginComputation", "CpuCalcForcesAndEnergyKernel::finishComputation")


def _properties(platform: str) -> dict[str, str]:
    return {"Threads": "1"} if platform == "CPU" else {}  # one thread: CPU time is the step's time


def workload_engine(replicas: int, platform: str, steps: int) -> NativeEngine:
    """The native engine of the statistics workload, from the ground state, with windows for ``steps``."""
    network = fullerene()
    scene = load_scene({"pressure": {"feedback": "negative"}, "excitations": {"mode": "nonperiodic"},
                        "run": {"duration": 2 * steps * 0.01 + 1.0, "seed": 1, "replicas": replicas}})
    timelines = [ExcitationTimeline.from_onsets(o, 1.0, 0.01) for o in replica_onsets(scene, network.n_springs)]
    engine = NativeEngine(network, replicas, mm.Platform.getPlatformByName(platform), _properties(platform),
                          physics=scene.physics(network.total_area(network.positions)), timelines=timelines)
    engine.set_state(network.positions)
    return engine


def bare_step(replicas: int, platform: str) -> Callable[[int], None]:
    """``step(n)`` of the workload's particles and native integrator in a Context without any force."""
    from openmm_shell import native

    positions = np.tile(fullerene().positions, (replicas, 1))
    system = mm.System()
    for _ in range(len(positions)):
        system.addParticle(1.0)
    context = mm.Context(system, native.NativeFrictionLeapfrogIntegrator(0.01, 6.0),
                         mm.Platform.getPlatformByName(platform), _properties(platform))
    context.setPositions(positions)
    return functools.partial(_step, context)  # holds the Context, which the integrator needs


def _step(context: mm.Context, n: int) -> None:
    context.getIntegrator().step(n)


def time_split(replicas: int, platform: str, steps: int, repeats: int = 5) -> dict[str, float]:
    """CPU microseconds per shell-step of the whole step and of the step without the force."""
    result = {}
    for key, advance in (("step_us", lambda: workload_engine(replicas, platform, steps * (repeats + 1)).step),
                         ("without_force_us", lambda: bare_step(replicas, platform))):
        step = advance()
        step(steps // 10 + 1)
        best = float("inf")
        for _ in range(repeats):
            began = time.process_time()
            step(steps)
            best = min(best, time.process_time() - began)
        result[key] = 1e6 * best / (steps * replicas)
    return result


def instruction_split(replicas: int, platform: str, steps: int) -> dict[str, Any]:
    """Instructions per shell-step by part (:data:`PARTS`), from callgrind; {"skipped": reason} without valgrind."""
    valgrind, annotate = shutil.which("valgrind"), shutil.which("callgrind_annotate")
    if valgrind is None or annotate is None:
        return {"skipped": "valgrind (callgrind) is not installed"}
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "callgrind.out"
        script = ("from openmm_shell.tools.bench_profile import workload_engine\n"
                  f"workload_engine({replicas}, {platform!r}, {steps}).step({steps})\n")
        subprocess.run([valgrind, "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-c", script],
                       check=True, capture_output=True, env={**os.environ, "OPENMM_CPU_THREADS": "1"})
        text = subprocess.run([annotate, "--inclusive=yes", "--threshold=100", str(out)], check=True,
                              capture_output=True, text=True).stdout
    counts: dict[str, int] = {}
    for line in text.splitlines():
        fields = line.split()
        if len(fields) < 2 or not fields[0].replace(",", "").isdigit():
            continue
        for fragment in (STEP,) + tuple(p for p, _ in PARTS):
            if fragment in line and fragment not in counts:
                counts[fragment] = int(fields[0].replace(",", ""))
    shell_steps = replicas * (steps + 1)  # set_state evaluates once more
    per = {fragment: n / shell_steps for fragment, n in counts.items()}
    if "CpuShellBatch::computeBlock" in per:  # computeBlock's own work: its inclusive count less the lanes'
        per["CpuShellBatch::computeBlock"] -= per.get("computeLanes", 0.0)
    if "CpuShellBatch::stepBlock" in per:  # stepBlock's own work: less the lanes' forces
        per["CpuShellBatch::stepBlock"] -= per.get("computeLanes", 0.0)
    return {"step": per.get(STEP, float("nan")), "parts": {p: per[p] for p, _ in PARTS if p in per}}


def profile_report(replicas: int, steps: int, platforms: tuple[str, ...] = ("Reference", "CPU")) -> str:
    """The Markdown profile of one step on each platform."""
    lines = [f"Profile of one step: native engine, {replicas} fullerenes, negative feedback, non-periodic windows", ""]
    times = {p: time_split(replicas, p, steps) for p in platforms}
    lines += [markdown_table(["platform", "step (CPU us / shell-step)", "step without ShellForce (step by step)"],
                             [[p, t["step_us"], t["without_force_us"]] for p, t in times.items()]), ""]
    for p in platforms:
        split = instruction_split(replicas, p, max(20, steps // 20))
        if "skipped" in split:
            lines += [f"Instructions on {p}: skipped, {split['skipped']}.", ""]
            continue
        parts = {fragment: n for fragment, n in split["parts"].items() if n >= 1.0}  # drop mere symbol matches
        pool = sum(n for fragment, n in parts.items() if fragment in POOL_PARTS)
        total = split["step"] + pool
        rows = [[label, parts[fragment], 100 * parts[fragment] / total]
                for fragment, label in PARTS if fragment in parts]
        rows.append(["the whole step", total, 100.0])
        lines += [f"Instructions per shell-step on {p} (callgrind, 1 thread; the platform's own work before and after "
                  "the forces runs on its thread pool, counted beside the calling thread's step):", "",
                  markdown_table(["part", "instructions / shell-step", "% of the step"], rows), ""]
    return "\n".join(lines)
