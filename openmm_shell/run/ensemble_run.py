"""A scene with replicas run through the windowed engine into a directory."""

from __future__ import annotations

import json
import time
from pathlib import Path
from types import SimpleNamespace
from typing import IO, Any

import numpy as np
import openmm as mm

from openmm_shell.engines.windowed import Ensemble
from openmm_shell.model.excitations import Excitation, ExcitationTimeline, merged_events
from openmm_shell.model.forces import shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import ShellNetwork, spring_lengths
from openmm_shell.run.guards import BlowUpError
from openmm_shell.run.progress import ProgressReporter
from openmm_shell.run.runner import (
    RunError,
    area_reference,
    create_platform,
    logged_indices,
    prepare_directory,
    refuse_occupied,
    resumable_checkpoint,
    scene_guard,
    steps_of,
    trim_partial_line,
    versions,
    write_atomic,
)
from openmm_shell.run.scenes import load_scene, scene_network
from openmm_shell.run.schedules import replica_onsets

#: Platforms where an ensemble run holds every window from the start (no host work per event).
GPU_PLATFORMS = ("CUDA", "OpenCL")
#: Run-directory files of an ensemble run.
ENSEMBLE_FILES = ("scene.toml", "area.csv", "events.csv", "summary.json", "checkpoint.json")


def equilibrated_shell(scene: dict[str, dict[str, Any]], network: ShellNetwork) -> tuple[np.ndarray, np.ndarray]:
    """One shell relaxed at p0 for [run] equilibrate from its ground state, as the single run
    does: positions (N, 3) nm and velocities (N, 3) nm/ps. All replicas start from it."""
    m, integ = scene["model"], scene["integrator"]
    system = shell_system(network, m["mass"], m["spring_law"], m["spring_constant"], scene["pressure"]["value"])
    integrator = FrictionLeapfrogIntegrator(integ["dt"], m["friction"])
    context = mm.Context(system, integrator, *create_platform(scene))
    context.setPositions(network.positions)
    integrator.step(steps_of(scene["run"]["equilibrate"], integ["dt"]))
    state = context.getState(getPositions=True, getVelocities=True)
    return (np.asarray(state.getPositions(asNumpy=True)._value),
            np.asarray(state.getVelocities(asNumpy=True)._value))


class EnsembleRun:
    """A scene with ``run.replicas`` = R run as R replicas of one Context into a directory.

    Build with :meth:`start` (fresh) or :meth:`resume` (from ``checkpoint.json``), then call
    :meth:`run`. Files: ``scene.toml``; ``area.csv`` with columns
    ``time,replica,area,pressure,n_excited`` (then ``a_<i>``, ``l_<j>`` as asked by [output]),
    one row per replica and logged time, rows ordered by time then replica; ``events.csv``
    (``time,replica,spring,action``) with excitations; ``checkpoint.json`` as for a single run
    (at t = 0, every [run] checkpoint_interval of simulated time and checkpoint_wall seconds, at
    the end); ``summary.json``. Times start at t = 0, after the equilibration (which is run once
    on a single shell and copied to every replica). Trajectories are not written.

    Parameters
    ----------
    scene : dict
        A validated scene with ``run.replicas`` = R.
    out_dir : path
    progress : bool
        Draw a progress line.
    info : dict, optional
        ``steady_area`` and ``A0`` of a checkpoint (resume). Without it the shell is equilibrated
        here and the run starts from it.
    """

    def __init__(self, scene: dict[str, dict[str, Any]], out_dir: str | Path, progress: bool = True,
                 info: dict[str, float] | None = None) -> None:
        if scene["output"]["trajectory_interval"] > 0:
            raise RunError("output.trajectory_interval: trajectories are not written for run.replicas > 1")
        self.scene, self.out, self.progress = scene, Path(out_dir), progress
        self.network = scene_network(scene)
        m, p, integ, run, ex = (scene[k] for k in ("model", "pressure", "integrator", "run", "excitations"))
        self.dt, self.replicas = integ["dt"], run["replicas"]
        self.total_steps = steps_of(run["duration"], self.dt)
        self.initial: tuple[np.ndarray, np.ndarray] | None = None  # a fresh run's equilibrated shell
        if info is None:
            self.initial = equilibrated_shell(scene, self.network)
            info = area_reference(scene, self.network.total_area(self.initial[0]))
        self.steady_area, self.A0 = info["steady_area"], info["A0"]
        self.feedback = None
        if p["feedback"] != "none":
            self.feedback = PressureFeedback(p["feedback"], p["value"], self.A0, p["Amax"])
        excitation = Excitation(ex["length_factor"], ex["stiffness"], ex["lifetime"])
        self.timelines = [ExcitationTimeline.from_onsets(o, ex["lifetime"], self.dt)
                          for o in replica_onsets(scene, self.network.n_springs)]
        self.ensemble = Ensemble(self.network, self.replicas, *create_platform(scene), mass=m["mass"],
                                 spring_law=m["spring_law"], spring_constant=m["spring_constant"],
                                 friction=m["friction"], dt=self.dt, pressure=p["value"], feedback=self.feedback,
                                 excitation=excitation, timelines=self.timelines,
                                 slots=None if integ["platform"] in GPU_PLATFORMS else 2)
        self.guards = [scene_guard(scene, self.network) for _ in range(self.replicas)]
        self.events = merged_events(self.timelines)
        self.events_written = 0
        self.pick = logged_indices(scene, self.network)
        self.files: dict[str, IO[str]] = {}
        self.wall_used = 0.0

    # --- starting ----------------------------------------------------------------------------
    @classmethod
    def start(cls, scene: dict[str, dict[str, Any]], out_dir: str | Path, overwrite: bool = False,
              progress: bool = True) -> EnsembleRun:
        """A fresh ensemble run; refuses a directory that holds a run unless ``overwrite``."""
        out = Path(out_dir)
        refuse_occupied(out, ENSEMBLE_FILES, overwrite)
        self = cls(scene, out, progress)
        self.ensemble.set_state(*self.initial)
        prepare_directory(out, scene, ENSEMBLE_FILES)
        self.files["area.csv"] = open(out / "area.csv", "w")
        columns = ["time", "replica", "area", "pressure", "n_excited"]
        columns += [f"a_{i}" for i in self.pick["triangles"]] + [f"l_{j}" for j in self.pick["springs"]]
        self.files["area.csv"].write(",".join(columns) + "\n")
        if scene["excitations"]["mode"] != "none":
            self.files["events.csv"] = open(out / "events.csv", "w")
            self.files["events.csv"].write("time,replica,spring,action\n")
        self._log(0)
        self.checkpoint(0.0)  # the equilibrated state at t = 0
        return self

    @classmethod
    def resume(cls, out_dir: str | Path, progress: bool = True) -> EnsembleRun:
        """Continue the ensemble run in ``out_dir`` from its last checkpoint: the scene's seeds
        rebuild the same schedules, the checkpoint restores the Context, the windows held at
        its step, the guards and the logs (cut back to their sizes then)."""
        out = Path(out_dir)
        checkpoint = resumable_checkpoint(out)
        self = cls(load_scene(out / "scene.toml"), out, progress, checkpoint["info"])
        self.ensemble.load_state(checkpoint["ensemble"])
        self.events_written, self.wall_used = checkpoint["events_written"], checkpoint["wall_used"]
        for guard, state in zip(self.guards, checkpoint["inverted_since"], strict=True):
            guard.restore_inverted(state)
        for name, size in checkpoint["sizes"].items():
            with open(out / name, "r+b") as handle:  # drop rows written after the checkpoint
                handle.truncate(size)
            self.files[name] = open(out / name, "a")
        return self

    # --- running -----------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Integrate every replica to the end of [run] duration, checkpointing on the way;
        returns the summary. A :class:`~openmm_shell.run.guards.BlowUpError` of any replica
        stops the run (the summary records it, the error is raised again); an OSError (disk
        full) leaves every complete row and drops a partial one."""
        interval = steps_of(self.scene["output"]["interval"], self.dt)
        every = steps_of(self.scene["run"]["checkpoint_interval"], self.dt) or self.total_steps
        wall_every = self.scene["run"]["checkpoint_wall"] or float("inf")
        progress = ProgressReporter(self.total_steps, self.dt, check_every=interval) if self.progress else None
        first_step = self.ensemble.step_count
        started = last_checkpoint = time.perf_counter()
        try:
            while self.ensemble.step_count < self.total_steps:
                step = self.ensemble.step_count
                self.ensemble.step(min(self.total_steps, (step // interval + 1) * interval,
                                       (step // every + 1) * every, step + 2000) - step)
                step = self.ensemble.step_count
                if step % interval == 0:  # rows at multiples of the interval, as in a single run
                    self._log(step)
                elif "events.csv" in self.files:
                    self._write_events(step)
                now = time.perf_counter()
                if step % every == 0 or now - last_checkpoint >= wall_every:
                    self.checkpoint(now - started)
                    last_checkpoint = now
                if progress is not None:
                    progress.report(SimpleNamespace(currentStep=step), None)
        except BlowUpError as exc:
            self._finish("failed", str(exc), time.perf_counter() - started, first_step)
            raise
        except OSError:
            self._close_files()
            for name in self.files:
                trim_partial_line(self.out / name)
            raise
        self.checkpoint(time.perf_counter() - started)
        return self._finish("completed", None, time.perf_counter() - started, first_step)

    def checkpoint(self, wall_this_session: float) -> None:
        """Write ``checkpoint.json`` atomically: :meth:`Ensemble.save_state` (the Context and the
        excitation windows held), the events written, A0 and the steady area, the guards'
        inverted triangles (per replica: triangle, since) and the size of every output file."""
        for handle in self.files.values():
            handle.flush()
        payload = {
            "step": self.ensemble.step_count,
            "ensemble": self.ensemble.save_state(),
            "events_written": self.events_written,
            "info": {"steady_area": self.steady_area, "A0": self.A0},
            "inverted_since": [guard.inverted_state() for guard in self.guards],
            "sizes": {name: handle.tell() for name, handle in self.files.items()},
            "wall_used": self.wall_used + wall_this_session,
        }
        write_atomic(self.out / "checkpoint.json", json.dumps(payload))

    def _log(self, step: int) -> None:
        """Check every replica at ``step`` with its guard, then log its row and the events up to ``step``."""
        x = self.ensemble.positions()
        areas = self.ensemble.triangle_areas(x)
        total = areas.sum(axis=1)
        t = step * self.dt
        pressure = (np.full(self.replicas, self.scene["pressure"]["value"]) if self.feedback is None
                    else self.feedback.pressure(total))
        for r, guard in enumerate(self.guards):
            try:
                guard(step, t, x[r], float(total[r]), float(pressure[r]))
            except BlowUpError as exc:
                raise BlowUpError(f"replica {r}: {exc}") from None
        values = np.column_stack([total, pressure, areas[:, self.pick["triangles"]],
                                  spring_lengths(x, self.network.springs[self.pick["springs"]])]).tolist()
        excited = self.ensemble.n_excited(np.array([step]))[0].tolist()
        self.files["area.csv"].write("".join(
            f"{t!r},{r},{row[0]!r},{row[1]!r},{excited[r]}" + "".join(f",{v!r}" for v in row[2:]) + "\n"
            for r, row in enumerate(values)))
        self.files["area.csv"].flush()
        if "events.csv" in self.files:
            self._write_events(step)

    def _write_events(self, step: int) -> None:
        """Append the excitation actions of every replica due at or before ``step``, in time order."""
        steps, replicas, springs, actions = self.events
        upto = int(np.searchsorted(steps, step, side="right"))
        rows = zip(steps[self.events_written:upto].tolist(), replicas[self.events_written:upto].tolist(),
                   springs[self.events_written:upto].tolist(), actions[self.events_written:upto].tolist(), strict=True)
        self.files["events.csv"].write("".join(f"{float(n * self.dt)!r},{r},{sp},{a}\n" for n, r, sp, a in rows))
        self.files["events.csv"].flush()
        self.events_written = upto

    def _close_files(self) -> None:
        for handle in self.files.values():
            try:
                handle.close()
            except OSError:  # a full disk can refuse the final flush; complete rows are on disk
                pass

    def _finish(self, status: str, message: str | None, wall: float, first_step: int) -> dict[str, Any]:
        self._close_files()
        integ, steps = self.scene["integrator"], self.ensemble.step_count
        session = steps - first_step
        summary = {
            "status": status,
            "error": message,
            "replicas": self.replicas,
            "steady_area": self.steady_area,
            "A0": self.A0,
            "final_step": steps,
            "final_time": steps * self.dt,
            "replica_steps": steps * self.replicas,
            "excitation_windows": len(self.ensemble.windows.on),
            "chunks": self.ensemble.chunks,
            "window_uploads": self.ensemble.uploads,
            "platform": integ["platform"],
            "precision": integ["precision"],
            "steps_per_second": session / wall if wall > 0 else None,
            "replica_steps_per_second": session * self.replicas / wall if wall > 0 else None,
            "wall_seconds": self.wall_used + wall,
            "versions": versions(),
            "scene": self.scene,
        }
        write_atomic(self.out / "summary.json", json.dumps(summary, indent=2))
        return summary


def run_ensemble(scene: str | Path | dict, out_dir: str | Path, overrides: list[str] | None = None,
                 overwrite: bool = False, progress: bool = True) -> dict[str, Any]:
    """Load, validate and run a scene with replicas into ``out_dir``; returns the summary dict."""
    return EnsembleRun.start(load_scene(scene, overrides), out_dir, overwrite, progress).run()


