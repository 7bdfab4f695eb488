"""The run directory on disk: refusing an occupied one, atomic and synced writes, trimming a
half-written row, the copy of the network a run was built from, the checkpoint to resume from
(checked against the files on disk), and the versions a result depends on."""

from __future__ import annotations

import hashlib
import json
import os
import platform as host
import sys
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np
import openmm as mm

from openmm_shell.model.network import ShellNetwork
from openmm_shell.run.binlog import BINARY_FILES
from openmm_shell.run.scenes import NETWORK_ERRORS, dump_scene, load_scene, scene_network
from openmm_shell.run.schema import Scene, SceneError, show

#: The copy of the network a run was built from, which resume and export read (never the mesh again).
NETWORK_COPY = "network.npz"
#: Every file a run directory can hold.
RUN_FILES = ("scene.toml", NETWORK_COPY, "area.csv", "events.csv", "summary.json", "checkpoint.json",
             "topology.pdb", "trajectory.dcd", *BINARY_FILES)
#: The keys of checkpoint.json and their JSON types.
CHECKPOINT_KEYS = {"step": int, "engine": dict, "events_written": int, "sizes": dict, "dcd_frames": int,
                   "info": dict, "inverted_since": list, "wall_used": (int, float)}
#: Keys of checkpoint.json that a checkpoint of an earlier version lacks, and their JSON types:
#: ``identity`` (:func:`run_identity`) and ``last_areas`` (each replica's area in the last row logged).
LATER_CHECKPOINT_KEYS = {"identity": dict, "last_areas": list}
#: The keys of a checkpoint's ``identity`` and their JSON types.
IDENTITY_KEYS = {"scene": dict, "scene_sha256": str, "network_sha256": str, "extensions": list}
#: What to do with a run directory that cannot be resumed.
START_AGAIN = "start the run again with `openmm-shell run ... --overwrite`"


class RunError(RuntimeError):
    """A run that cannot start or continue (occupied directory, nothing to resume, ...)."""


class CompletedRunError(RunError):
    """A resume of a run that has already completed, without ``--duration`` to extend it: nothing
    to do (the command line says so and exits 0)."""


def refuse_occupied(out: Path, files: tuple[str, ...], overwrite: bool) -> None:
    """Raise :class:`RunError` if ``out`` holds a run (any of ``files``) and not ``overwrite``."""
    if not overwrite and out.exists() and any((out / f).exists() for f in files):
        raise RunError(f"{out} already holds a run: use --overwrite to replace it, or `openmm-shell resume {out}`")


def prepare_directory(out: Path, scene: Scene, files: tuple[str, ...],
                      network: ShellNetwork) -> None:
    """Create ``out``, clear ``files`` from it and write the resolved ``scene.toml`` and the
    copy of ``network`` (:data:`NETWORK_COPY`)."""
    out.mkdir(parents=True, exist_ok=True)
    for name in files:
        (out / name).unlink(missing_ok=True)
    write_atomic(out / "scene.toml", dump_scene(scene))
    write_atomic(out / NETWORK_COPY, network.save)


def recorded_scene(out: Path, overrides: list[str] | None = None) -> tuple[Scene, ShellNetwork]:
    """The scene of the run in ``out`` (``scene.toml``, with ``--set``-style ``overrides``) and the
    network it was built from: the copy :data:`NETWORK_COPY`, so that an input mesh edited or moved
    since is never read; a run directory without a copy (written before copies were kept) builds it
    from the scene.

    A scene with ``network.kind = "file"`` is validated against the copy; the scene returned
    still names the original ``network.path``.
    """
    copy = out / NETWORK_COPY
    try:
        recorded = tomllib.loads((out / "scene.toml").read_text()).get("network")
    except (OSError, ValueError):  # a damaged scene.toml: load_scene names what is wrong with it
        recorded = None
    by_copy = isinstance(recorded, dict) and recorded.get("kind") == "file" and copy.exists()
    scene = load_scene(out / "scene.toml",
                       ([f"network.path={json.dumps(str(copy))}"] if by_copy else []) + (overrides or []))
    if by_copy:
        scene = scene.replace(network={"path": recorded["path"]})
    if not copy.exists():
        return scene, scene_network(scene)
    try:
        return scene, ShellNetwork.load(copy)
    except NETWORK_ERRORS as exc:
        raise RunError(f"{copy}: the copy of the run's network is damaged ({exc}); {START_AGAIN}") from None


def read_json(path: Path) -> dict[str, Any]:
    """The JSON object in ``path``; RunError naming the file if it is not one (cut off by a crash)."""
    try:
        data = json.loads(path.read_bytes())
    except (ValueError, RecursionError) as exc:
        raise RunError(f"{path} is damaged (not JSON: {exc}); {START_AGAIN}") from None
    if not isinstance(data, dict):
        raise RunError(f"{path} is damaged (not a JSON object); {START_AGAIN}")
    return data


def resumable_checkpoint(out: Path, extend: bool = False) -> dict[str, Any]:
    """The last ``checkpoint.json`` of the unfinished run in ``out``, its keys checked; RunError
    if there is none to resume, if the run stopped, or if a file is damaged, and
    :class:`CompletedRunError` if the run completed, unless ``extend`` (``resume --duration``)."""
    if not out.is_dir():
        raise RunError(f"{out}: no such directory; resume takes the --out directory of a run "
                       "(`openmm-shell run SCENE --out DIR`)")
    if (out / "sweep.toml").exists():
        raise RunError(f"{out} is a sweep directory: run the same `openmm-shell sweep` command again to go on "
                       f"(finished points are kept), or resume one point with `openmm-shell resume {out}/points/NAME`")
    if not (out / "scene.toml").exists():
        raise RunError(f"{out} holds no run (no scene.toml): resume takes the --out directory of "
                       "`openmm-shell run SCENE --out DIR`")
    summary = out / "summary.json"
    if summary.exists():
        try:
            status = read_json(summary)
        except RunError as exc:
            raise RunError(f"{exc} (or delete {summary} to resume from the last checkpoint)") from None
        if status.get("status") == "completed" and not extend:
            raise CompletedRunError(f"{out}: the run has already completed (t = {show(status.get('final_time'))}); "
                                    f"nothing to do; extend it with `openmm-shell resume {out} --duration T`")
        if status.get("status") == "failed":
            raise RunError(f"{out}: the run stopped ({status.get('error')}); a resume would stop again: change "
                           "that setting and start the run again with --overwrite")
    if not (out / "checkpoint.json").exists():
        raise RunError(f"{out}: no checkpoint.json, the run died before its first checkpoint; "
                       "start it again with --overwrite")
    checkpoint = read_json(out / "checkpoint.json")
    if "sha256" in checkpoint and checkpoint["sha256"] != checksum(checkpoint):  # absent: an older checkpoint
        raise RunError(f"{out / 'checkpoint.json'} is damaged (its content does not match its sha256 checksum); "
                       f"{START_AGAIN}")
    later = {key: kind for key, kind in LATER_CHECKPOINT_KEYS.items() if key in checkpoint}
    _check_keys(out / "checkpoint.json", checkpoint, CHECKPOINT_KEYS | later)
    if "identity" in checkpoint:
        _check_keys(out / "checkpoint.json", checkpoint["identity"], IDENTITY_KEYS, "identity.")
    return checkpoint


def _check_keys(path: Path, data: dict[str, Any], keys: dict[str, Any], prefix: str = "") -> None:
    """RunError naming ``path`` and the key if ``data`` lacks one of ``keys`` or holds another JSON type."""
    for key, kind in keys.items():
        if not isinstance(data.get(key), kind) or isinstance(data[key], bool):
            raise RunError(f"{path} is damaged (key {prefix + key!r} missing or not a "
                           f"{getattr(kind, '__name__', 'number')}); {START_AGAIN}")


def run_identity(scene: Scene, network_sha256: str, extensions: list[dict[str, float]]) -> dict[str, Any]:
    """What a run was built from, as its checkpoints record it: the resolved scene (every key,
    :meth:`~openmm_shell.run.schema.Scene.to_dict`), its SHA-256 (:func:`scene_digest`), the
    network's (:func:`network_digest`) and the run's extensions by ``resume --duration`` (each
    ``{"time": reached, "from": duration, "to": duration}``)."""
    return {"scene": scene.to_dict(), "scene_sha256": scene_digest(scene), "network_sha256": network_sha256,
            "extensions": extensions}


def scene_digest(scene: Scene) -> str:
    """The SHA-256 of a resolved scene: of its JSON (:meth:`~openmm_shell.run.schema.Scene.to_dict`)
    with sorted keys."""
    return json_digest(scene.to_dict())


def network_digest(network: ShellNetwork) -> str:
    """The SHA-256 of a network's arrays (each one's name, type, shape and bytes): the same for the
    network built from a scene and for its copy :data:`NETWORK_COPY`."""
    digest = hashlib.sha256()
    for name in ("positions", "triangles", "springs", "rest_lengths", "vertex_kinds"):
        array = np.ascontiguousarray(getattr(network, name))
        digest.update(f"{name} {array.dtype.str} {array.shape}\n".encode())
        digest.update(array.data)
    return digest.hexdigest()


def check_identity(out: Path, checkpoint: dict[str, Any], scene: Scene,
                   network: ShellNetwork) -> tuple[Scene, list[dict[str, float]]]:
    """Refuse a run directory whose ``scene.toml`` or network is not what its checkpoint records
    the run was built from (:func:`run_identity`): one run directory is one physical run. Returns
    the run's scene and its extensions (none for a checkpoint of an earlier version, which records
    no identity).

    A ``scene.toml`` that still holds the duration before the run's last extension (a resume
    ``--duration`` stopped between its checkpoint and its ``scene.toml``) is completed: written
    again from the checkpoint, and the scene returned holds that duration.

    Raises
    ------
    RunError
        One line naming each key that differs (the run's value, then the file's), or the network.
    """
    identity = checkpoint.get("identity")
    if identity is None:
        return scene, []
    recorded, extensions = identity["scene"], identity["extensions"]
    if scene_digest(scene) != identity["scene_sha256"]:
        changes = scene_changes(recorded, scene)
        cut_short = (list(changes) == ["run.duration"] and extensions
                     and scene.run.duration == extensions[-1].get("from"))
        if not cut_short:
            hint = (f" (to extend the run: `openmm-shell resume {out} --duration T`)"
                    if "run.duration" in changes else "")
            listed = ", ".join(f"{key} {show(was)} -> {show(now)}" for key, (was, now) in changes.items())
            raise RunError(f"{out / 'scene.toml'} differs from the run's: {listed}; one run directory is one "
                           f"run: put the run's values back{hint}, or {START_AGAIN}")
        write_atomic(out / "scene.toml", dump_scene(Scene.from_dict(recorded)))
        scene = scene.replace(run={"duration": recorded["run"]["duration"]})
    if network_digest(network) != identity["network_sha256"]:
        source = out / NETWORK_COPY if (out / NETWORK_COPY).exists() else "the network built from its scene"
        raise RunError(f"{source} differs from the network the run was built from (its SHA-256 changed): one run "
                       f"directory is one run: put the run's {NETWORK_COPY} back, or {START_AGAIN}")
    return scene, extensions


def scene_changes(recorded: dict[str, dict[str, Any]], scene: Scene) -> dict[str, tuple]:
    """``section.key`` -> (value in the ``recorded`` scene, a checkpoint's JSON, value in ``scene``)
    for each key whose values differ (as JSON: 1 and 1.0 differ; None for a key one of them lacks)."""
    changes, current = {}, scene.to_dict()
    for section in sorted(set(recorded) | set(current)):
        was, now = recorded.get(section, {}), current.get(section, {})
        for key in sorted(set(was) | set(now)):
            if json.dumps(was.get(key), sort_keys=True) != json.dumps(now.get(key), sort_keys=True):
                changes[f"{section}.{key}"] = (was.get(key), now.get(key))
    return changes


def extended_scene(out: Path, scene: Scene, step: int, duration: float) -> tuple[Scene, dict[str, float]]:
    """The run's ``scene`` with ``run.duration = duration`` (``resume --duration``), validated as a
    scene, and the record of that extension (``{"time": reached, "from": duration, "to": duration}``).

    Raises
    ------
    RunError
        If ``duration`` is not beyond the run's duration and the time it has reached (one line naming
        --duration).
    SceneError
        If the extended scene is refused (its memory, its steps), naming --duration.
    """
    current, reached = scene.run.duration, step * scene.integrator.dt
    if not duration > current or duration < reached:
        raise RunError(f"--duration {duration!r}: must be more than the run's run.duration = {current!r} and at least "
                       f"the time it has reached (t = {reached:g}): a run is extended, never shortened")
    try:
        extended, _ = recorded_scene(out, [f"run.duration={duration!r}"])
    except SceneError as exc:
        raise SceneError(f"--duration {duration!r}: {exc}") from None
    return extended, {"time": reached, "from": current, "to": extended.run.duration}


def checksum(checkpoint: dict[str, Any]) -> str:
    """The SHA-256 of a checkpoint's content (its JSON with sorted keys, the ``sha256`` key left out):
    OpenMM loads some damaged engine states without a word, so the checkpoint carries this."""
    return json_digest({key: value for key, value in checkpoint.items() if key != "sha256"})


def json_digest(data: Any) -> str:
    """The SHA-256 (hex) of ``data`` as JSON with sorted keys."""
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def check_sizes(out: Path, sizes: dict[str, Any]) -> None:
    """Refuse a checkpoint that records more of a file than is on disk: a file that lost writes
    (a crash before its data reached the disk) cannot continue exactly, and cutting it to the
    recorded size would pad it with NUL bytes.

    Parameters
    ----------
    out : Path
    sizes : dict
        File name -> bytes (a checkpoint's ``sizes``, with the DCD's from its frame count).
    """
    for name, size in sizes.items():
        if name not in RUN_FILES or not isinstance(size, int) or isinstance(size, bool) or size < 0:
            raise RunError(f"{out / 'checkpoint.json'} is damaged (size {size!r} of {name!r}); {START_AGAIN}")
        path = out / name
        if not path.exists():
            raise RunError(f"{path} is missing, though checkpoint.json records {size} bytes of it; {START_AGAIN}")
        held = path.stat().st_size
        if held < size:
            raise RunError(f"{path} holds {held} bytes, fewer than the {size} that checkpoint.json records "
                           f"(writes lost in a crash?): the run cannot continue exactly; {START_AGAIN}")


def sync(handle: IO) -> None:
    """Flush ``handle`` and have the operating system write it to the disk (fsync)."""
    handle.flush()
    os.fsync(handle.fileno())


def trim_partial_line(path: Path) -> None:
    """Cut a text file after its last newline (a row half-written when the disk filled up)."""
    with open(path, "r+b") as handle:
        size = handle.seek(0, os.SEEK_END)
        handle.seek(max(0, size - 65536))
        tail = handle.read()
        handle.truncate(size - len(tail) + tail.rfind(b"\n") + 1 if b"\n" in tail else size)


def write_atomic(path: Path, content: str | Callable[[IO[bytes]], None]) -> None:
    """Write ``content`` (text, or a function writing to a binary file) to ``path`` through a
    synced temporary file and a rename, then sync the directory: never half-written, and on disk
    once this returns."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as handle:
            if isinstance(content, str):
                handle.write(content.encode())
            else:
                content(handle)
            sync(handle)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    directory = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(directory)
    finally:
        os.close(directory)


def versions() -> dict[str, str]:
    """Versions of the packages a result depends on."""
    import mdtraj

    from openmm_shell.version import __version__

    return {"openmm_shell": __version__, "openmm": mm.__version__, "numpy": np.__version__,
            "mdtraj": mdtraj.__version__, "python": sys.version.split()[0], "machine": host.platform()}
