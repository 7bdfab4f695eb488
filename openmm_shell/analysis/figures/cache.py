"""The run cache of the figures: a scene with its overrides is run once (:class:`RunCache`) and
its logs are read back from its directory (:class:`RunData`)."""

from __future__ import annotations

import hashlib
import importlib.util
from collections.abc import Callable, Sequence
from functools import cached_property
from pathlib import Path

import numpy as np

from openmm_shell import analysis
from openmm_shell.model.excitations import RESTORE
from openmm_shell.run.directory import RunDirectory, load_run
from openmm_shell.run.guards import BlowUpError
from openmm_shell.run.runner import resumed_run, start_run
from openmm_shell.run.scenes import dump_scene, load_scene


class RunData:
    """The files of one run in the cache (finished or stopped by a guard), or of one of its replicas,
    read through :func:`~openmm_shell.run.directory.load_run` (its ``run``, a
    :class:`~openmm_shell.run.directory.RunDirectory`).

    ``bar(name)`` normalises a column by its value at t = 0, the excitation-free steady state
    (bar-A = A/A_s, bar-a = a/a_s, bar-l = l/l_s). A run with R > 1 replicas (``run.replicas``)
    holds R timelines: :attr:`replicas` gives one :class:`RunData` per replica, whose columns and
    onsets are that replica's alone.
    """

    def __init__(self, run: RunDirectory) -> None:
        self.run, self.dir, self.replica = run, run.path, run.replica_index
        self.summary, self.scene = run.summary, run.scene

    @property
    def failed(self) -> bool:
        """True when a guard stopped the run (``summary['error']`` says why)."""
        return self.summary["status"] != "completed"

    @property
    def seed(self) -> int:
        """The run's excitation seed (``run.seed``)."""
        return self.scene.run.seed

    @property
    def label(self) -> str:
        """Which timeline this is: "seed S", or "seed S, replica r" for a replica."""
        return f"seed {self.seed}" + ("" if self.replica is None else f", replica {self.replica}")

    @cached_property
    def replicas(self) -> list[RunData]:
        """One :class:`RunData` per replica of the run (``[self]`` for a run of one shell); the
        replicas share the run's files, read once."""
        count = self.run.replicas
        return [self] if count == 1 else [RunData(self.run.replica(r)) for r in range(count)]

    @cached_property
    def table(self) -> dict[str, np.ndarray]:
        """``area.csv`` (of this replica) as column name -> (n_rows,) float64 array; a run of R > 1
        replicas has rows (time, replica, ...) for every replica at each time, and its ``replica``
        column is left out of each replica's table."""
        run = self.run
        return {"time": np.repeat(run.times, run.replicas), **{name: run.column(name).T.reshape(-1)
                                                               for name in run.columns}}

    @property
    def time(self) -> np.ndarray:
        """(n_rows,) sample times of ``area.csv``, time units."""
        return self.table["time"]

    def bar(self, column: str) -> np.ndarray:
        """(n_rows,) column over its value at t = 0, dimensionless."""
        return analysis.normalised(self.table[column], self.table[column][0])

    def after(self, start: float) -> np.ndarray:
        """(n_rows,) bool mask of the samples at time >= ``start``."""
        return self.time >= start

    @cached_property
    def frames(self) -> np.ndarray:
        """(n_frames, N, 3) float64 positions of ``trajectory.dcd``, length units (nm)."""
        return self.run.frames.xyz.astype(np.float64)

    @cached_property
    def onsets(self) -> tuple[np.ndarray, np.ndarray]:
        """Excitation onsets from ``events.csv`` (``excite`` and ``extend`` rows, of this replica):
        (K,) float64 times and (K,) int64 springs; empty when the run had no excitations."""
        events = self.run.events
        onset = events.actions != RESTORE
        return events.times[onset], events.springs[onset]


#: The packages whose code decides what a run computes: the source of their modules (and the
#: built-in scenes' TOML files) is part of a cached run's key.
RUN_MODULES = ("openmm_shell.model", "openmm_shell.engines", "openmm_shell.run")
#: The files of :data:`RUN_MODULES` that enter the digest.
CODE_SUFFIXES = (".py", ".toml")
PACKAGE = Path(__file__).resolve().parents[2]


def code_files() -> list[tuple[str, Path]]:
    """The files of :data:`RUN_MODULES` as (path relative to the ``openmm_shell`` package, POSIX
    style; path), sorted by the relative path (so the order does not depend on the file system)."""
    files = {}
    for name in RUN_MODULES:
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            raise ImportError(f"{name} is not a package")
        for location in spec.submodule_search_locations:
            for path in Path(location).resolve().rglob("*"):
                if path.suffix in CODE_SUFFIXES and path.is_file() and "__pycache__" not in path.parts:
                    files[path.relative_to(PACKAGE).as_posix()] = path
    return sorted(files.items())


def code_digest() -> str:
    """SHA-256 over the relative path and content of every file of :func:`code_files`: it changes
    when a module of the model, the engines or the runner changes, is added or is removed."""
    digest = hashlib.sha256()
    for relative, path in code_files():
        content = path.read_bytes()
        digest.update(f"{relative}\0{len(content)}\0".encode())
        digest.update(content)
    return digest.hexdigest()


class RunCache:
    """Runs scenes once: a scene with its overrides is run into ``root/<scene>-<hash>`` where the
    hash is that of the resolved scene and of the code of :data:`RUN_MODULES` (:func:`code_digest`;
    so changed defaults or a changed engine run again), resumed from its checkpoint if it was
    interrupted, and read back from there afterwards (once per cache: every figure that asks for
    the run gets the same :class:`RunData`, whose files are read on first use).

    A run stopped by a guard (:class:`~openmm_shell.run.guards.BlowUpError`) is a result too:
    its logs up to the stop are returned with ``failed`` set and the error in its summary.

    The cache writes nothing outside ``root``; a new ``root`` gets a ``.gitignore`` of ``*`` so
    that git leaves a cache inside a checkout (``docs/figures/runs``) untracked.
    """

    def __init__(self, root: Path, log: Callable[[str], None] = print) -> None:
        self.root, self.log = Path(root), log
        self.requested: list[RunData] = []
        self.code = code_digest()
        self._loaded: dict[Path, RunData] = {}

    def run(self, scene: str, overrides: Sequence[str] = ()) -> RunData:
        """The run of built-in ``scene`` with ``--set``-style ``overrides``, running it if needed."""
        resolved = load_scene(scene, list(overrides))
        key = hashlib.sha256((dump_scene(resolved) + self.code).encode()).hexdigest()[:12]
        directory = self.root / f"{scene}-{key}"
        if not (directory / "summary.json").exists():
            self.log(f"      run {scene} {' '.join(overrides)}")
            self._create_root()
            try:
                if (directory / "checkpoint.json").exists():
                    resumed_run(directory, progress=False).run()
                else:
                    start_run(resolved, directory, overwrite=True, progress=False).run()
            except BlowUpError as exc:
                self.log(f"      stopped by a guard: {exc}")
        if directory not in self._loaded:
            self._loaded[directory] = RunData(load_run(directory))
        data = self._loaded[directory]
        self.requested.append(data)
        return data

    def _create_root(self) -> None:
        if not self.root.exists():
            self.root.mkdir(parents=True)
            (self.root / ".gitignore").write_text("# the figures' run cache (openmm-shell figures)\n*\n")


