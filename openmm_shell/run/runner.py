"""Running a scene: build what it needs, equilibrate, run with reporters, checkpoint, resume.

Data flows one way: scene -> network -> System, integrator, Simulation -> output files. A run
directory holds ``scene.toml`` (the resolved scene), ``area.csv``, ``events.csv`` (when the
scene has excitations), ``topology.pdb`` + ``trajectory.dcd`` (when asked), ``checkpoint.json``
and, at the end, ``summary.json``.
"""

from __future__ import annotations

import base64
import json
import os
import platform as host
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import openmm as mm
import openmm.app as app

from openmm_shell.engines.reporters import AreaReporter, ExcitationReporter, TrajectoryReporter
from openmm_shell.model.excitations import Excitation, ExcitationTimeline
from openmm_shell.model.forces import shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import ShellNetwork
from openmm_shell.model.topology import shell_topology
from openmm_shell.run.guards import BlowUpError, ShellGuard
from openmm_shell.run.progress import ProgressReporter
from openmm_shell.run.scenes import dump_scene, load_scene, scene_network
from openmm_shell.run.schedules import excitation_onsets
from openmm_shell.run.trajectory import DCDWriter, write_topology_pdb

RUN_FILES = ("scene.toml", "area.csv", "events.csv", "summary.json", "checkpoint.json", "topology.pdb",
             "trajectory.dcd")


class RunError(RuntimeError):
    """A run that cannot start or continue (occupied directory, nothing to resume, ...)."""


def steps_of(time_: float, dt: float) -> int:
    """Number of steps in ``time_`` at step ``dt`` (rounded to the nearest step)."""
    return int(round(time_ / dt))


def create_platform(scene: dict[str, dict[str, Any]]) -> tuple[mm.Platform, dict[str, str]]:
    """The named OpenMM platform and its properties (Precision where the platform has one)."""
    name, precision = scene["integrator"]["platform"], scene["integrator"]["precision"]
    try:
        platform = mm.Platform.getPlatformByName(name)
    except Exception:  # OpenMM raises a bare Exception for an unknown platform
        available = [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]
        raise RunError(f"integrator.platform {name!r} is not available here (available: {', '.join(available)})"
                       ) from None
    properties = {"Precision": precision} if "Precision" in platform.getPropertyNames() else {}
    return platform, properties


def scene_guard(scene: dict[str, dict[str, Any]], network: ShellNetwork) -> ShellGuard:
    """The run-time checks of a scene's [guards] section (area bounds relative to the ground
    state)."""
    ground, g = network.total_area(), scene["guards"]
    return ShellGuard(network, g["min_area_factor"] * ground, g["max_area_factor"] * ground, g["max_inverted_time"])


def logged_indices(scene: dict[str, dict[str, Any]], network: ShellNetwork) -> dict[str, np.ndarray]:
    """The triangles and springs whose areas and lengths [output] asks for, as int64 arrays."""
    output = scene["output"]
    return {k: np.arange(n) if output[k] == "all" else np.asarray(output[k], dtype=np.int64)
            for k, n in (("triangles", network.n_triangles), ("springs", network.n_springs))}


def area_reference(scene: dict[str, dict[str, Any]], steady_area: float) -> dict[str, float]:
    """``{"steady_area", "A0"}`` from the area measured at t = 0: A0 is pressure.A0 when given,
    else that area; with feedback, refuses Amax <= A0 (known only after equilibrating)."""
    p = scene["pressure"]
    A0 = steady_area if p["A0"] is None else p["A0"]
    if p["feedback"] != "none" and not p["Amax"] > A0:
        raise RunError(f"pressure.Amax = {p['Amax']!r} must exceed A0 = {A0!r}")
    return {"steady_area": steady_area, "A0": A0}


def refuse_occupied(out: Path, files: tuple[str, ...], overwrite: bool) -> None:
    """Raise :class:`RunError` if ``out`` holds a run (any of ``files``) and not ``overwrite``."""
    if not overwrite and out.exists() and any((out / f).exists() for f in files):
        raise RunError(f"{out} already holds a run: use --overwrite to replace it, or `openmm-shell resume {out}`")


def prepare_directory(out: Path, scene: dict[str, dict[str, Any]], files: tuple[str, ...]) -> None:
    """Create ``out``, clear ``files`` from it and write the resolved ``scene.toml``."""
    out.mkdir(parents=True, exist_ok=True)
    for name in files:
        (out / name).unlink(missing_ok=True)
    (out / "scene.toml").write_text(dump_scene(scene))


class ShellRun:
    """One scene's run in one directory.

    Build with :meth:`start` (fresh) or :meth:`resume` (from ``checkpoint.json``); then call
    :meth:`run`. Everything the scene does not need is left out: the area read-out force only
    with feedback, the event log only with excitations, the trajectory only when asked.
    """

    def __init__(self, scene: dict[str, dict[str, Any]], out_dir: str | Path, progress: bool = True) -> None:
        self.scene, self.out = scene, Path(out_dir)
        self.progress = progress
        self.network: ShellNetwork = scene_network(scene)
        m, p, integ, run = scene["model"], scene["pressure"], scene["integrator"], scene["run"]
        self.dt = integ["dt"]
        self.total_steps = steps_of(run["duration"], self.dt)
        self.feedback_mode = p["feedback"]
        self.system = shell_system(self.network, m["mass"], m["spring_law"], m["spring_constant"], p["value"],
                                   with_area=self.feedback_mode != "none")
        feedback = None
        if self.feedback_mode != "none":  # held at p0 while equilibrating; A0 set at t = 0
            feedback = PressureFeedback("none", p["value"], 0.0, p["Amax"])
        self.integrator = FrictionLeapfrogIntegrator(self.dt, m["friction"], feedback)
        platform, properties = create_platform(scene)
        self.simulation = app.Simulation(shell_topology(self.network), self.system, self.integrator, platform,
                                         properties)
        self.spring_force = next(f for f in (self.system.getForce(i) for i in range(self.system.getNumForces()))
                                 if f.getName() == "ShellSprings")
        ex = scene["excitations"]
        self.excitation = Excitation(ex["length_factor"], ex["stiffness"], ex["lifetime"])
        self.timeline = ExcitationTimeline.from_onsets(excitation_onsets(scene, self.network.n_springs),
                                                       ex["lifetime"], self.dt)
        self.guard = scene_guard(scene, self.network)
        self.files: dict[str, Any] = {}
        self.info: dict[str, Any] = {}
        self.wall_used = 0.0

    # --- starting ----------------------------------------------------------------------------
    @classmethod
    def start(cls, scene: dict[str, dict[str, Any]], out_dir: str | Path, overwrite: bool = False,
              progress: bool = True) -> ShellRun:
        """A fresh run: refuses a directory that holds a run unless ``overwrite``."""
        out = Path(out_dir)
        refuse_occupied(out, RUN_FILES, overwrite)
        self = cls(scene, out, progress)
        prepare_directory(out, scene, RUN_FILES)
        try:
            self._equilibrate()
            self._open_outputs(resume=None)
            self.excitations.apply_due(self.simulation.context, 0)
            state = self.simulation.context.getState(getPositions=True)
            self.area_reporter.write_row(0, state.getPositions(asNumpy=True)._value)
        except BlowUpError as exc:  # stopped before t = 0: record it as run() records later stops
            self._close_files()
            write_atomic(out / "summary.json", json.dumps({"status": "failed", "error": str(exc), "final_step": 0,
                                                           "final_time": 0.0, **self.info, "versions": versions(),
                                                           "scene": scene}, indent=2))
            raise
        self.checkpoint(0.0)  # the equilibrated state at t = 0 is already worth keeping
        return self

    @classmethod
    def resume(cls, out_dir: str | Path, progress: bool = True) -> ShellRun:
        """Continue the run in ``out_dir`` from its last checkpoint."""
        out = Path(out_dir)
        checkpoint = resumable_checkpoint(out)
        self = cls(load_scene(out / "scene.toml"), out, progress)
        self.simulation.context.loadCheckpoint(base64.b64decode(checkpoint["openmm"]))
        self.info = checkpoint["info"]
        self.wall_used = checkpoint["wall_used"]
        self.guard.restore_inverted(checkpoint["inverted_since"])
        self._set_feedback(self.info["A0"])
        self._open_outputs(resume=checkpoint)
        self.excitations.reapply(self.simulation.context)  # checkpoints hold no per-bond parameters
        return self

    def _equilibrate(self) -> None:
        """Relax at constant p0 for [run] equilibrate, then start the clock at t = 0."""
        context = self.simulation.context
        context.setPositions(self.network.positions)
        self.integrator.step(steps_of(self.scene["run"]["equilibrate"], self.dt))
        context.setTime(0.0)
        self.simulation.currentStep = 0
        positions = context.getState(getPositions=True).getPositions(asNumpy=True)._value
        steady = self.network.total_area(positions)
        try:
            self.guard(0, 0.0, positions, steady)
        except BlowUpError as exc:
            raise BlowUpError(f"{exc} (while equilibrating for run.equilibrate = "
                              f"{self.scene['run']['equilibrate']:g})") from None
        self.info = area_reference(self.scene, steady)
        self._set_feedback(self.info["A0"])

    def _set_feedback(self, A0: float) -> None:
        p = self.scene["pressure"]
        self.feedback = None
        if self.feedback_mode != "none":
            self.feedback = PressureFeedback(self.feedback_mode, p["value"], A0, p["Amax"])
            self.integrator.setFeedback(self.feedback)

    def _open_outputs(self, resume: dict | None) -> None:
        """Open the logs (appending after truncation to the checkpoint's sizes on resume) and
        build the reporters."""
        out, sizes = self.out, (resume or {}).get("sizes", {})
        for name in ("area.csv", "events.csv"):
            if resume is not None and name in sizes:
                with open(out / name, "r+b") as handle:  # drop rows written after the checkpoint
                    handle.truncate(sizes[name])
            if name == "events.csv" and self.scene["excitations"]["mode"] == "none":
                continue
            self.files[name] = open(out / name, "a" if resume is not None else "w")
        if resume is None and "events.csv" in self.files:
            self.files["events.csv"].write("time,spring,action\n")
            self.files["events.csv"].flush()
        self.excitations = ExcitationReporter(self.spring_force, self.timeline, self.excitation,
                                              self.network.rest_lengths, self.scene["model"]["spring_constant"],
                                              self.dt, self.files.get("events.csv"),
                                              next_action=(resume or {}).get("next_action", 0))
        output = self.scene["output"]
        pick = logged_indices(self.scene, self.network)
        p0 = self.scene["pressure"]["value"]
        pressure_of = (lambda area, state: p0) if self.feedback is None else (
            lambda area, state: self.feedback.pressure(area))
        self.area_reporter = AreaReporter(self.files["area.csv"], steps_of(output["interval"], self.dt),
                                          self.network, self.dt, pressure_of, lambda: self.excitations.n_excited,
                                          pick["triangles"], pick["springs"], self.guard, header=resume is None)
        self.simulation.reporters = [self.excitations, self.area_reporter]
        if output["trajectory_interval"] > 0:
            interval = steps_of(output["trajectory_interval"], self.dt)
            if resume is None:
                state = self.simulation.context.getState(getPositions=True)
                write_topology_pdb(self.network, state.getPositions(asNumpy=True)._value, out / "topology.pdb")
            self.dcd = DCDWriter(out / "trajectory.dcd", self.network.n_vertices, self.dt, interval,
                                 resume_frames=None if resume is None else resume["dcd_frames"])
            self.simulation.reporters.append(TrajectoryReporter(self.dcd, interval))
        if self.progress:
            self.simulation.reporters.append(ProgressReporter(self.total_steps, self.dt))

    # --- running -----------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Integrate to the end of [run] duration, checkpointing on the way; returns the summary.

        A :class:`~openmm_shell.run.guards.BlowUpError` stops the run: the files written so far
        stay valid, ``summary.json`` records the failure and the error is raised again.
        """
        run = self.scene["run"]
        every = steps_of(run["checkpoint_interval"], self.dt) or self.total_steps
        wall_every = run["checkpoint_wall"] or float("inf")
        started = last_checkpoint = time.perf_counter()
        first_step = self.simulation.currentStep
        try:
            while self.simulation.currentStep < self.total_steps:
                step = self.simulation.currentStep
                chunk = min(self.total_steps, (step // every + 1) * every, step + 2000) - step
                self.simulation.step(chunk)
                now = time.perf_counter()
                if self.simulation.currentStep % every == 0 or now - last_checkpoint >= wall_every:
                    self.checkpoint(now - started)
                    last_checkpoint = now
        except BlowUpError as exc:
            self._finish("failed", str(exc), time.perf_counter() - started, first_step)
            raise
        except OSError:  # disk full or unwritable: keep every complete row, drop a partial one
            self._close_files()
            for name in self.files:
                trim_partial_line(self.out / name)
            raise
        self.checkpoint(time.perf_counter() - started)
        return self._finish("completed", None, time.perf_counter() - started, first_step)

    def checkpoint(self, wall_this_session: float) -> None:
        """Write ``checkpoint.json`` atomically (temporary file, then rename): the OpenMM state,
        integrator variables and parameters, the next excitation action (the excited springs
        follow from it), the feedback's A0, the guard's inverted triangles and the size of every
        output file."""
        for handle in self.files.values():
            handle.flush()
        payload = {
            "step": self.simulation.currentStep,
            "openmm": base64.b64encode(self.simulation.context.createCheckpoint()).decode("ascii"),
            "next_action": self.excitations.next_action,
            "sizes": {name: handle.tell() for name, handle in self.files.items()},
            "dcd_frames": self.dcd.frames if hasattr(self, "dcd") else 0,
            "info": self.info,
            "inverted_since": self.guard.inverted_state(),
            "wall_used": self.wall_used + wall_this_session,
        }
        write_atomic(self.out / "checkpoint.json", json.dumps(payload))

    def _close_files(self) -> None:
        for handle in self.files.values():
            try:
                handle.close()
            except OSError:  # a full disk can refuse the final flush; complete rows are on disk
                pass
        if hasattr(self, "dcd"):
            self.dcd.close()

    def _steady_area(self) -> float | None:
        """A_s, the area relaxed at p0 without excitations: the area at t = 0 after an
        equilibration, or the final area of a run that only relaxes (the pressure step)."""
        if self.scene["run"]["equilibrate"] > 0:
            return self.info.get("steady_area")
        if self.scene["excitations"]["mode"] == "none" and hasattr(self, "area_reporter"):
            return self.area_reporter.last_area
        return None

    def _finish(self, status: str, message: str | None, wall: float, first_step: int) -> dict[str, Any]:
        self._close_files()
        steps = self.simulation.currentStep - first_step
        integ = self.scene["integrator"]
        summary = {
            "status": status,
            "error": message,
            "steady_area": self._steady_area(),
            "final_area": self.area_reporter.last_area if hasattr(self, "area_reporter") else None,
            "A0": self.info.get("A0"),
            "final_step": self.simulation.currentStep,
            "final_time": self.simulation.currentStep * self.dt,
            "excitation_actions": self.excitations.next_action,
            "platform": integ["platform"],
            "precision": integ["precision"],
            "steps_per_second": steps / wall if wall > 0 else None,
            "wall_seconds": self.wall_used + wall,
            "versions": versions(),
            "scene": self.scene,
        }
        write_atomic(self.out / "summary.json", json.dumps(summary, indent=2))
        return summary


def resumable_checkpoint(out: Path) -> dict[str, Any]:
    """The last ``checkpoint.json`` of the unfinished run in ``out``; RunError if there is none to resume."""
    if not (out / "scene.toml").exists():
        raise RunError(f"{out} holds no run (no scene.toml)")
    summary = out / "summary.json"
    if summary.exists() and json.loads(summary.read_text()).get("status") == "completed":
        raise RunError(f"{out}: the run has already completed")
    if not (out / "checkpoint.json").exists():
        raise RunError(f"{out}: no checkpoint.json, the run died before its first checkpoint; "
                       "start it again with --overwrite")
    return json.loads((out / "checkpoint.json").read_text())


def trim_partial_line(path: Path) -> None:
    """Cut a text file after its last newline (a row half-written when the disk filled up)."""
    with open(path, "r+b") as handle:
        size = handle.seek(0, os.SEEK_END)
        handle.seek(max(0, size - 65536))
        tail = handle.read()
        handle.truncate(size - len(tail) + tail.rfind(b"\n") + 1 if b"\n" in tail else size)


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename (never half-written)."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def versions() -> dict[str, str]:
    """Versions of the packages a result depends on."""
    import mdtraj

    from openmm_shell import __version__

    return {"openmm_shell": __version__, "openmm": mm.__version__, "numpy": np.__version__,
            "mdtraj": mdtraj.__version__, "python": sys.version.split()[0], "machine": host.platform()}


def start_run(scene: dict[str, dict[str, Any]], out_dir: str | Path, overwrite: bool = False,
              progress: bool = True):
    """A started run of a validated scene: a :class:`ShellRun`, or for ``run.replicas`` > 1 an
    :class:`~openmm_shell.ensemble.EnsembleRun` (R shells in one Context)."""
    if scene["run"]["replicas"] > 1:
        from openmm_shell.run.ensemble_run import EnsembleRun  # ensemble builds on this module

        return EnsembleRun.start(scene, out_dir, overwrite, progress)
    return ShellRun.start(scene, out_dir, overwrite, progress)


def run_scene(scene: str | Path | dict, out_dir: str | Path, overrides: list[str] | None = None,
              overwrite: bool = False, progress: bool = True) -> dict[str, Any]:
    """Load, validate and run a scene into ``out_dir``; returns the summary dict."""
    return start_run(load_scene(scene, overrides), out_dir, overwrite, progress).run()


def resumed_run(out_dir: str | Path, progress: bool = True):
    """The run in ``out_dir`` resumed from its last checkpoint: a :class:`ShellRun`, or for
    ``run.replicas`` > 1 in its scene.toml an :class:`~openmm_shell.ensemble.EnsembleRun`."""
    scene = Path(out_dir) / "scene.toml"
    if scene.exists() and load_scene(scene)["run"]["replicas"] > 1:
        from openmm_shell.run.ensemble_run import EnsembleRun  # ensemble builds on this module

        return EnsembleRun.resume(out_dir, progress)
    return ShellRun.resume(out_dir, progress)


def resume_run(out_dir: str | Path, progress: bool = True) -> dict[str, Any]:
    """Continue the run in ``out_dir`` from its last checkpoint; returns the summary dict."""
    return resumed_run(out_dir, progress).run()

