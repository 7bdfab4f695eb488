"""One run loop for every engine: equilibrate, log, guard, checkpoint, resume, summarise.

Data flows one way: scene -> network -> engine -> :class:`Run` -> files. A run directory holds
``scene.toml`` (the resolved scene), ``network.npz`` (the network it was built from),
``area.csv``, ``events.csv`` (when the scene has excitations), ``topology.pdb`` +
``trajectory.dcd`` (when asked, R = 1), ``checkpoint.json`` and, at the end, ``summary.json``;
``.lock`` keeps a second process out while one runs (:mod:`openmm_shell.run.lock`).

A checkpoint never records more than is on disk: every data file is flushed and synced (fsync)
before ``checkpoint.json`` is written (atomically), and a resume refuses files shorter than
their checkpoint's sizes.

One run directory is one physical run: every checkpoint records what the run was built from (the
resolved scene and the network's SHA-256, :func:`~openmm_shell.run.files.run_identity`), and a
resume refuses a ``scene.toml`` or network that differs from it. Running longer is asked for
explicitly, ``resume --duration T``, and recorded as an extension.
"""

from __future__ import annotations

import binascii
import json
import time
import weakref
from collections.abc import Callable
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.engines.records import RowRequest, Rows
from openmm_shell.model.excitations import merged_events
from openmm_shell.model.network import ShellNetwork
from openmm_shell.run.build import (
    area_reference,
    create_engine,
    create_platform,
    equilibrate,
    logged_indices,
    scene_guard,
    steps_of,
    timelines,
)
from openmm_shell.run.directory import RunDirectory
from openmm_shell.run.files import (
    NETWORK_COPY,
    RUN_FILES,
    START_AGAIN,
    CompletedRunError,
    RunError,
    check_identity,
    check_sizes,
    checksum,
    extended_scene,
    network_digest,
    prepare_directory,
    recorded_scene,
    refuse_occupied,
    resumable_checkpoint,
    run_identity,
    trim_partial_line,
    versions,
    write_atomic,
)
from openmm_shell.run.guards import BlowUpError, divergence_stops
from openmm_shell.run.lock import lock_run
from openmm_shell.run.log import RunLog
from openmm_shell.run.progress import progress_bar
from openmm_shell.run.scenes import dump_scene, load_scene, scene_network
from openmm_shell.run.schema import NUMBER, SCHEMA, Scene, check_value
from openmm_shell.run.steady import steady_state, warn_if_unsettled
from openmm_shell.run.trajectory import DCDWriter, dcd_atoms, write_topology_pdb

__all__ = ["Run", "CompletedRunError", "RunError", "resume_run", "resumed_run", "run_scene", "start_run"]

#: The longest stretch of steps between two looks at the wall clock (checkpoints, progress).
MAX_CHUNK = 2000
#: Vertex-steps (replicas x vertices x steps) between two looks at the wall clock, at most: a
#: fraction of a second on one core (0.1 s natively), whatever the size of the run (a count of
#: steps, not a time, so that the stretches do not depend on the machine).
LOOK_WORK = 2_000_000


class Run:
    """One scene's run in one directory, on the engine the scene names (``integrator.engine``).

    Build with :meth:`start` (fresh) or :meth:`resume` (from ``checkpoint.json``); then call
    :meth:`run`. Everything the scene does not need is left out: feedback forces only with
    feedback, the event log only with excitations, the trajectory only when asked.
    """

    def __init__(self, scene: Scene, out_dir: str | Path, progress: bool = True,
                 network: ShellNetwork | None = None) -> None:
        self.scene, self.out, self.progress = scene, Path(out_dir), progress
        self.network = scene_network(scene) if network is None else network
        self.platform = create_platform(scene)  # once per run; an absent one is refused before anything is written
        self.dt, self.replicas = scene.integrator.dt, scene.run.replicas
        self.total_steps = steps_of(scene.run.duration, self.dt)
        self.timelines = timelines(scene, self.network)
        self.guards = [scene_guard(scene.guards, self.network) for _ in range(self.replicas)]
        self.info: dict[str, Any] = {}
        self.extensions: list[dict[str, float]] = []  # resume --duration's, recorded in the checkpoints
        self.wall_used = 0.0
        self.dcd: DCDWriter | None = None
        self.unlock = lambda: None  # releases the directory's lock once taken

    # --- starting ----------------------------------------------------------------------------
    @classmethod
    def start(cls, scene: Scene, out_dir: str | Path, overwrite: bool = False,
              progress: bool = True) -> Run:
        """A fresh run: refuses a directory that holds a run unless ``overwrite``; equilibrates
        one shell at p0, copies it to every replica and writes the records of t = 0."""
        out = Path(out_dir)
        refuse_occupied(out, RUN_FILES, overwrite)
        self = cls(scene, out, progress)
        self._hold(lock_run(out))
        try:
            return self._start(overwrite)
        except BaseException:
            self.unlock()
            raise

    def _start(self, overwrite: bool) -> Run:
        scene, out = self.scene, self.out
        refuse_occupied(out, RUN_FILES, overwrite)  # again, now that no other process can start one
        prepare_directory(out, scene, RUN_FILES, self.network)
        samples: list[tuple[float, float]] = []
        try:
            with divergence_stops(lambda: 0, self.dt):  # OpenMM's NaN while equilibrating: as the guard at t = 0
                positions, velocities = equilibrate(scene, self.network, self.progress, samples, self.platform)
            steady = self.network.total_area(positions)
            self.guards[0](0, 0.0, positions, steady)
        except BlowUpError as exc:  # stopped before t = 0: record it as run() records later stops
            message = f"{exc} (while equilibrating for run.equilibrate = {scene.run.equilibrate:g})"
            write_atomic(out / "summary.json", json.dumps({"status": "failed", "error": message, "final_step": 0,
                                                           "final_time": 0.0, "versions": versions(),
                                                           "scene": scene.to_dict()}, indent=2))
            raise BlowUpError(message) from None
        self.info = {**area_reference(scene, steady),
                     "steady_state": steady_state(samples, scene.run.equilibrate)}
        warn_if_unsettled(self.info["steady_state"], scene.run.equilibrate)
        self._build_engine()
        self.engine.set_state(positions, velocities)
        self._open_outputs(resume=None)
        try:
            with divergence_stops(self.engine.context.getStepCount, self.dt):
                self._record(self.engine.row(self.request))
        except BlowUpError as exc:
            self._finish("failed", str(exc), 0.0, 0)
            raise
        self.checkpoint(0.0)  # the equilibrated state at t = 0 is already worth keeping
        return self

    @classmethod
    def resume(cls, out_dir: str | Path, progress: bool = True, duration: float | None = None) -> Run:
        """Continue the run in ``out_dir`` from its last checkpoint: the scene's seeds rebuild
        the same schedules, the checkpoint restores the engine, the guards and the logs (cut
        back to their sizes then).

        Parameters
        ----------
        out_dir : str or Path
            The run directory (``openmm-shell run ... --out DIR``).
        progress : bool
            Show a progress bar while running.
        duration : float, optional
            Extend the run to this simulated time (``resume --duration``): more than its
            ``run.duration`` and at least the time it has reached; a completed run then goes on.
            The new duration is written to ``scene.toml`` and recorded as an extension in the
            checkpoints and the summary (``extensions``).

        Raises
        ------
        CompletedRunError
            If the run has already completed and ``duration`` is None: nothing to do.
        RunError
            If the directory holds no run to resume, if its ``scene.toml`` or network differs from
            what the run was built from (naming each key that differs), or if a file is damaged.
        SceneError
            If ``duration`` is not a finite positive number, or the extended scene is refused.
        """
        if duration is not None:  # checked as the scene key it sets, before the directory is read
            duration = check_value("--duration", duration, NUMBER, SCHEMA["run"]["duration"][2],
                                   "the simulated time to extend the run to")
        out, extend = Path(out_dir), duration is not None
        resumable_checkpoint(out, extend)  # refuse what holds no run before taking its lock
        unlock = lock_run(out)
        try:
            checkpoint = resumable_checkpoint(out, extend)  # read again, now that no other process writes it
            scene, network = recorded_scene(out)
            scene, extensions = check_identity(out, checkpoint, scene, network)
            if extend:
                scene, extension = extended_scene(out, scene, checkpoint["step"], duration)
                extensions = [*extensions, extension]
            self = cls(scene, out, progress, network)
            self.extensions = extensions
            self._hold(unlock)
            self._restore(checkpoint)
            if extend:
                self._extend()
        except BaseException:
            unlock()
            raise
        return self

    def _restore(self, checkpoint: dict[str, Any]) -> None:
        """The engine, the guards and the logs of ``checkpoint``, checked against the files on disk."""
        if checkpoint["step"] > self.total_steps:  # a checkpoint of an earlier version records no scene
            raise RunError(f"{self.out / 'checkpoint.json'} is at t = {checkpoint['step'] * self.dt:g}, past the "
                           f"run.duration = {self.scene.run.duration!r} of its scene.toml: the file was changed "
                           f"since; put its values back, or {START_AGAIN}")
        sizes = dict(checkpoint["sizes"])
        if self.scene.output.trajectory_interval > 0:
            sizes["trajectory.dcd"] = DCDWriter.file_bytes(self.network.n_vertices, checkpoint["dcd_frames"])
            self._check_trajectory_atoms()
        check_sizes(self.out, sizes)
        self.info, self.wall_used = checkpoint["info"], checkpoint["wall_used"]
        try:
            self._build_engine()
            self.engine.load_state(checkpoint["engine"])
            for guard, state in zip(self.guards, checkpoint["inverted_since"], strict=True):
                guard.restore_inverted(state)
            last_areas = None if "last_areas" not in checkpoint else np.array(checkpoint["last_areas"], dtype=float)
            if last_areas is not None and last_areas.shape != (self.replicas,):
                raise ValueError(f"last_areas of {last_areas.shape} replicas")
        except (mm.OpenMMException, binascii.Error, LookupError, TypeError, ValueError) as exc:
            detail = " ".join(str(exc).splitlines()) or type(exc).__name__
            raise RunError(f"{self.out / 'checkpoint.json'}: its state cannot be restored ({detail}); {START_AGAIN}"
                           ) from None
        self._open_outputs(resume=checkpoint)
        self.log.last_areas = last_areas

    def _extend(self) -> None:
        """Record an extension (``resume --duration``) before running on: the completed run's
        summary goes, then a checkpoint records the extended scene, then ``scene.toml`` holds it
        (:func:`~openmm_shell.run.files.check_identity` completes an extension stopped between the
        two)."""
        (self.out / "summary.json").unlink(missing_ok=True)
        self.checkpoint(0.0)
        write_atomic(self.out / "scene.toml", dump_scene(self.scene))

    def _check_trajectory_atoms(self) -> None:
        """Refuse a trajectory of another atom count than the network (a run directory without a
        network copy whose input mesh changed since the run)."""
        path = self.out / "trajectory.dcd"
        if not path.exists():
            return  # check_sizes names it
        with open(path, "rb") as handle:
            header = handle.read(DCDWriter._HEADER)
        if len(header) == DCDWriter._HEADER and dcd_atoms(header) != self.network.n_vertices:
            raise RunError(f"{path} holds frames of {dcd_atoms(header)} atoms, the network has "
                           f"{self.network.n_vertices} vertices: it is not the run's network ({NETWORK_COPY} "
                           f"or the input mesh changed since the run?); {START_AGAIN}")

    @cached_property
    def network_sha256(self) -> str:
        """The SHA-256 of the run's network (:func:`~openmm_shell.run.files.network_digest`)."""
        return network_digest(self.network)

    def _hold(self, release: Callable[[], None]) -> None:
        """Keep the directory's lock until :meth:`run` ends or this Run is dropped unrun."""
        self.unlock = weakref.finalize(self, release)

    def _build_engine(self) -> None:
        self.engine = create_engine(self.scene, self.network, self.info["A0"], self.timelines, self.platform)

    def _open_outputs(self, resume: dict | None) -> None:
        """Open the logs and the trajectory (appending after truncation to the checkpoint's
        sizes on resume)."""
        events = None if self.scene.excitations.mode == "none" else merged_events(self.timelines)
        pick = logged_indices(self.scene, self.network)
        self.log = RunLog(self.out, self.network, self.replicas, self.dt, pick, self.guards, events, resume)
        self.request = RowRequest(pick["triangles"], pick["springs"], self.guards[0].bounds)
        trajectory = self.scene.output.trajectory_interval
        self.frame_interval = steps_of(trajectory, self.dt) if trajectory > 0 else 0
        if self.frame_interval:
            if resume is None:
                write_topology_pdb(self.network, self.engine.positions()[0], self.out / "topology.pdb")
            self.dcd = DCDWriter(self.out / "trajectory.dcd", self.network.n_vertices, self.dt, self.frame_interval,
                                 resume_frames=None if resume is None else resume["dcd_frames"],
                                 first_step=0 if self.scene.output.trajectory_t0 else None)

    # --- running -----------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Integrate every replica to the end of [run] duration, checkpointing on the way;
        returns the summary.

        A :class:`~openmm_shell.run.guards.BlowUpError` stops the run: the files written so far
        stay valid, ``summary.json`` records the failure and the error is raised again. An
        OSError (disk full) keeps every complete row and drops a partial one. The directory's
        lock is released at the end, whatever the end.
        """
        try:
            return self._integrate()
        finally:
            self.unlock()

    def finished(self) -> RunDirectory:
        """:meth:`run`, then the run's directory (:func:`~openmm_shell.run.directory.load_run`), given
        the scene and network in hand rather than read again."""
        self.run()
        return RunDirectory(self.out, (self.scene, self.network))

    def _integrate(self) -> dict[str, Any]:
        run = self.scene.run
        every = steps_of(run.checkpoint_interval, self.dt) or self.total_steps
        wall_every = run.checkpoint_wall or float("inf")
        interval = steps_of(self.scene.output.interval, self.dt)
        look = max(1, min(MAX_CHUNK, LOOK_WORK // (self.replicas * self.network.n_vertices)))
        first_step = self.engine.step_count
        bar = progress_bar(self.total_steps, self.dt, first_step, self.progress)
        started = last_checkpoint = time.perf_counter()
        try:
            while (step := self.engine.step_count) < self.total_steps:
                # Rows are recorded by the engine on the way; one row at a time while a guard tracks an inversion.
                row_stop = interval if any(guard.tracking for guard in self.guards) else 0
                stops = [self.total_steps, step + look] + [(step // k + 1) * k
                                                           for k in (row_stop, every, self.frame_interval) if k]
                with divergence_stops(self.engine.context.getStepCount, self.dt):  # in a step or a row's readout
                    self._record(self.engine.advance(min(stops) - step, interval, self.request))
                    step = self.engine.step_count
                now = time.perf_counter()
                if step % every == 0 or now - last_checkpoint >= wall_every:
                    self.checkpoint(now - started)
                    last_checkpoint = now
                bar.update(step - bar.n)
        except BlowUpError as exc:
            bar.close()
            self._finish("failed", str(exc), time.perf_counter() - started, first_step, exc.step)
            raise
        except OSError:
            bar.close()
            self._close_files(sync=False)
            for name in self.log.files:
                trim_partial_line(self.out / name)
            raise
        bar.close()
        self.checkpoint(time.perf_counter() - started)
        return self._finish("completed", None, time.perf_counter() - started, first_step)

    def _record(self, rows: Rows) -> None:
        """The records up to the engine's step: the guarded area rows the engine recorded, then (when
        it stepped on without an error) a trajectory frame at its interval (at t = 0 only with
        output.trajectory_t0) and the excitation actions due by then."""
        self.log.rows(rows, self.engine)
        if rows.error is not None:
            if len(rows):
                self.log.events_upto(int(rows.steps[-1]))
            raise rows.error
        step = self.engine.step_count
        if (self.dcd is not None and step % self.frame_interval == 0
                and (step > 0 or self.scene.output.trajectory_t0)):
            self.dcd.write(self.engine.positions()[0])
        self.log.events_upto(step)

    def checkpoint(self, wall_this_session: float) -> None:
        """Write ``checkpoint.json`` atomically (temporary file, then rename): the engine's
        state (:meth:`~openmm_shell.engines.base.Engine.save_state`), the events written, A0
        and the steady area, the guards' inverted triangles (per replica: triangle, since) and
        the size of every output file, each replica's area in the last row logged, and what the
        run was built from (``identity``: :func:`~openmm_shell.run.files.run_identity`), with the
        SHA-256 of all that (``sha256``). The data files are synced to the disk first, so the
        checkpoint never records more than is there."""
        self._sync_files()
        payload = {
            "step": self.engine.step_count,
            "engine": self.engine.save_state(),
            "events_written": self.log.events_written,
            "sizes": self.log.sizes(),
            "dcd_frames": 0 if self.dcd is None else self.dcd.frames,
            "info": self.info,
            "inverted_since": [guard.inverted_state() for guard in self.guards],
            "wall_used": self.wall_used + wall_this_session,
            "identity": run_identity(self.scene, self.network_sha256, self.extensions),
        }
        if self.log.last_areas is not None:  # none yet: a checkpoint of an earlier version, resumed at its end
            payload["last_areas"] = self.log.last_areas.tolist()
        payload["sha256"] = checksum(payload)
        write_atomic(self.out / "checkpoint.json", json.dumps(payload))

    def _sync_files(self) -> None:
        """Flush every data file and sync it to the disk (before a checkpoint or summary records it)."""
        self.log.sync()
        if self.dcd is not None:
            self.dcd.sync()

    def _close_files(self, sync: bool = True) -> None:
        """Close every data file, synced first unless ``sync`` is False (a full disk: keep what is there)."""
        try:
            if sync:
                self._sync_files()
        finally:
            self.log.close()
            if self.dcd is not None:
                self.dcd.close()

    def _steady_area(self) -> float | None:
        """A_s, the area relaxed at p0 without excitations: the area at t = 0 after an
        equilibration; for one shell without equilibration, the final area of a run that only
        relaxes (the pressure step), else unknown. An ensemble reports its area at t = 0."""
        if self.scene.run.equilibrate > 0 or self.replicas > 1:
            return self.info.get("steady_area")
        if self.scene.excitations.mode == "none" and self.log.last_areas is not None:
            return float(self.log.last_areas[0])
        return None

    def _finish(self, status: str, message: str | None, wall: float, first_step: int,
                steps: int | None = None) -> dict[str, Any]:
        """Close the files and write ``summary.json``; ``steps``: the steps completed, when they
        differ from the engine's count (a step that raised). The speeds are this session's, or the
        whole run's where the session ran no step (a resume of a run stopped after its last
        checkpoint)."""
        self._close_files()
        steps, engine = self.engine.step_count if steps is None else steps, self.engine
        session, seconds = steps - first_step, wall
        if session == 0:
            session, seconds = steps, self.wall_used + wall
        final = None if self.log.last_areas is None else self.log.last_areas.tolist()
        summary = {
            "status": status,
            "error": message,
            "engine": engine.name,
            "replicas": self.replicas,
            "steady_area": self._steady_area(),
            "steady_state": self.info.get("steady_state"),
            "final_area": final[0] if final is not None and self.replicas == 1 else final,
            "A0": self.info.get("A0"),
            "final_step": steps,
            "final_time": steps * self.dt,
            "replica_steps": steps * self.replicas,
            **engine.counters(),
            "platform": engine.platform_name,
            "precision": engine.precision,
            "steps_per_second": session / seconds if seconds > 0 else None,
            "replica_steps_per_second": session * self.replicas / seconds if seconds > 0 else None,
            "wall_seconds": self.wall_used + wall,
            "versions": versions(),
            "scene": self.scene.to_dict(),
        }
        if self.extensions:
            summary["extensions"] = self.extensions
        write_atomic(self.out / "summary.json", json.dumps(summary, indent=2))
        return summary


def start_run(scene: Scene, out_dir: str | Path, overwrite: bool = False,
              progress: bool = True) -> Run:
    """A started :class:`Run` of a validated scene in ``out_dir`` (see :meth:`Run.start`)."""
    return Run.start(scene, out_dir, overwrite, progress)


def resumed_run(out_dir: str | Path, progress: bool = True, duration: float | None = None) -> Run:
    """The :class:`Run` in ``out_dir`` resumed from its last checkpoint, extended to ``duration``
    if given (see :meth:`Run.resume`)."""
    return Run.resume(out_dir, progress, duration)


def run_scene(scene: str | Path | dict | Scene, out_dir: str | Path, overrides: list[str] | None = None,
              overwrite: bool = False, progress: bool = True) -> RunDirectory:
    """Load, validate and run a scene into ``out_dir``; returns the finished run
    (:func:`~openmm_shell.run.directory.load_run`), which also reads as its summary dict
    (``run["steady_area"]``)."""
    return start_run(load_scene(scene, overrides), out_dir, overwrite, progress).finished()


def resume_run(out_dir: str | Path, progress: bool = True, duration: float | None = None) -> RunDirectory:
    """Continue the run in ``out_dir`` from its last checkpoint; returns the finished run
    (:func:`~openmm_shell.run.directory.load_run`), which also reads as its summary dict.

    Parameters
    ----------
    out_dir : str or Path
        The run directory.
    progress : bool
        Show a progress bar while running.
    duration : float, optional
        Extend the run to this simulated time (``openmm-shell resume DIR --duration T``; see
        :meth:`Run.resume`). Without it, a run that has already completed raises
        :class:`~openmm_shell.run.files.CompletedRunError`.
    """
    return resumed_run(out_dir, progress, duration).finished()
