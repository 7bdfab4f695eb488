"""The run directory on disk: refusing an occupied one, atomic writes, trimming a half-written
row, the checkpoint to resume from, and the versions a result depends on."""

from __future__ import annotations

import json
import os
import platform as host
import sys
from pathlib import Path
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.run.binlog import BINARY_FILES
from openmm_shell.run.scenes import dump_scene

#: Every file a run directory can hold.
RUN_FILES = ("scene.toml", "area.csv", "events.csv", "summary.json", "checkpoint.json", "topology.pdb",
             "trajectory.dcd", *BINARY_FILES)


class RunError(RuntimeError):
    """A run that cannot start or continue (occupied directory, nothing to resume, ...)."""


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


def resumable_checkpoint(out: Path) -> dict[str, Any]:
    """The last ``checkpoint.json`` of the unfinished run in ``out``; RunError if there is none to resume."""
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
