"""A run directory read back into Python: :func:`load_run` (``openmm_shell.load_run``, as mdtraj's
``md.load``) gives a :class:`RunDirectory`, whatever wrote the directory (``openmm-shell run``,
:func:`~openmm_shell.run.runner.run_scene`, a sweep's point, the figures' cache) and whether the run
completed, stopped or is still going.

The files it reads (:data:`~openmm_shell.run.files.RUN_FILES`): ``scene.toml`` and ``network.npz``
(the resolved scene and the network it was built from), ``summary.json`` (once the run has ended),
``area.csv`` (a row per logged time and replica), ``events.csv`` (with excitations) and
``topology.pdb`` + ``trajectory.dcd`` (with a trajectory). The logs are read on first use and once.

A run killed or stopped while it wrote may end inside a line or inside a block of R rows (the R
replicas of one time): only complete lines are read, and of ``area.csv`` only complete blocks, so
that every logged time has a row of every replica. Every reader of the logs goes through here.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from copy import copy
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from openmm_shell.run.files import RunError, read_json, recorded_scene
from openmm_shell.run.trajectory import load_trajectory

if TYPE_CHECKING:
    import mdtraj
    import pandas

    from openmm_shell.model.network import ShellNetwork
    from openmm_shell.run.schema import Scene

#: The columns of every ``area.csv`` after ``time`` (and ``replica``), before the logged triangles and springs.
BASE_COLUMNS = ("area", "pressure", "n_excited")


@dataclass(frozen=True)
class Events:
    """The excitation actions of ``events.csv`` (K of them, in time order).

    Attributes
    ----------
    times : (K,) float64 array
        When each action applies, time units.
    replicas : (K,) int64 array
        The replica it acts on (0 in a run of one shell).
    springs : (K,) int64 array
        The spring excited, extended or restored.
    actions : (K,) str array
        ``excite``, ``extend`` or ``restore``.
    """

    times: np.ndarray
    replicas: np.ndarray
    springs: np.ndarray
    actions: np.ndarray


def complete_lines(path: Path) -> tuple[str, int]:
    """The header line of a log (without its newline; "" if it has none yet) and the number of
    complete lines after it (a killed run may have written part of its last line)."""
    with open(path, "rb") as handle:
        header = handle.readline()
        count = sum(chunk.count(b"\n") for chunk in iter(lambda: handle.read(1 << 24), b""))
    return (header[:-1].decode(), count) if header.endswith(b"\n") else ("", 0)


def read_area_log(path: Path, replicas: int) -> tuple[tuple[str, ...], np.ndarray]:
    """The complete blocks of R rows of ``area.csv`` (module docstring).

    Returns
    -------
    names : tuple of str
        The header's columns.
    table : (S, R, C) float64 array
        Row block s (logged time s), replica r, column c; read-only.
    """
    names, count = ("time", *(["replica"] if replicas > 1 else []), *BASE_COLUMNS), 0
    if path.exists():
        header, count = complete_lines(path)
        names = tuple(header.split(",")) if header else names
    if names[:1] != ("time",) or not set(BASE_COLUMNS) <= set(names) or ("replica" in names) != (replicas > 1):
        raise RunError(f"{path} is not the area log of a run of {replicas} replica(s) (header: {','.join(names)})")
    rows = count // replicas * replicas  # a failed or killed run may end inside a block of rows
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, max_rows=rows, ndmin=2) if rows else np.empty((0, 0))
    except ValueError as exc:  # NumPy's message, without its advice on usecols
        raise RunError(f"{path} is damaged ({' '.join(str(exc).split(';')[0].split())})") from None
    if rows and table.shape[1] != len(names):
        raise RunError(f"{path} is damaged (rows of {table.shape[1]} values under a header of {len(names)} columns)")
    table = table.reshape(-1, replicas, len(names))
    if replicas > 1 and not (table[:, :, 1] == np.arange(replicas)).all():
        raise RunError(f"{path} is damaged (its rows are not in blocks of replicas 0 to {replicas - 1})")
    table.flags.writeable = False
    return names, table


def read_events(path: Path) -> Events:
    """The complete lines of ``events.csv`` (no events if the run has no event log)."""
    text = path.read_text() if path.exists() else ""
    lines = text[: text.rfind("\n") + 1].splitlines()  # a killed run may have written part of its last line
    if len(lines) < 2:
        return Events(np.empty(0), np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0, str))
    names, rows = lines[0].split(","), lines[1:]
    try:
        values = np.loadtxt(rows, delimiter=",", usecols=range(len(names) - 1), ndmin=2)  # all but the action
    except ValueError as exc:
        raise RunError(f"{path} is damaged ({' '.join(str(exc).split())})") from None
    replicas = values[:, names.index("replica")] if "replica" in names else np.zeros(len(rows))
    return Events(values[:, 0], replicas.astype(np.int64), values[:, names.index("spring")].astype(np.int64),
                  np.array([row.rpartition(",")[2] for row in rows]))


class RunDirectory(Mapping[str, Any]):
    """A run's directory read back: its scene, summary, logs and trajectory (see :func:`load_run`).

    Arrays are read-only views of the logs, read once (copy one to change it). R is the number of
    replicas (``run.replicas``; 1 in the view of one replica, :meth:`replica`) and S the number of
    logged times (``output.interval`` apart, from t = 0), in time order.

    For the scripts written when :func:`~openmm_shell.run.runner.run_scene` returned the summary
    dict, a RunDirectory also reads as that dict: ``run["steady_area"]`` is
    ``run.summary["steady_area"]``, and ``get``, ``in``, ``keys``, ``items`` and ``dict(run)``
    work on the summary's keys (none while the run has no ``summary.json``). Two RunDirectory
    objects are equal only when they are the same object.

    Attributes
    ----------
    path : Path
        The directory.
    scene : Scene
        The resolved scene (``scene.toml``, :func:`~openmm_shell.run.files.recorded_scene`).
    network : ShellNetwork
        The network the run was built from (its copy ``network.npz``).
    summary : dict or None
        ``summary.json``: status (``completed`` or ``failed``), error, steady area, timings, ...;
        None while the run goes on (or if it was killed).
    replica_index : int or None
        The replica of the run this view shows (:meth:`replica`); None: the whole run.
    """

    def __init__(self, path: str | Path, recorded: tuple[Scene, ShellNetwork] | None = None) -> None:
        """``recorded``: the run's scene and network where the caller holds them already (a
        :class:`~openmm_shell.run.runner.Run` that has just written the directory), else read from
        it (:func:`~openmm_shell.run.files.recorded_scene`)."""
        self.path = Path(path)
        if not self.path.is_dir():
            raise RunError(f"{self.path}: not a directory; load_run takes the --out directory of a run")
        if (self.path / "sweep.toml").exists():
            raise RunError(f"{self.path} is a sweep directory: load one point with load_run('{self.path}/points/NAME')")
        if not (self.path / "scene.toml").exists():
            raise RunError(f"{self.path} holds no run (no scene.toml): load_run takes the --out directory of "
                           "`openmm-shell run SCENE --out DIR`")
        self.scene, self.network = recorded_scene(self.path) if recorded is None else recorded
        summary = self.path / "summary.json"
        self.summary: dict[str, Any] | None = read_json(summary) if summary.exists() else None
        self.replica_index: int | None = None
        self._root, self._start, self._since = self, 0, -np.inf  # the whole run; the first row and time of a view

    def __repr__(self) -> str:
        status = "no summary yet" if self.summary is None else self.summary.get("status")
        view = "" if self.replica_index is None else f", replica {self.replica_index}"
        return f"<RunDirectory {self.path}: {self.scene.run.replicas} replica(s){view}, {status}>"

    # --- the summary, read as a dict ---------------------------------------------------------
    def __getitem__(self, key: str) -> Any:
        if self.summary is None:
            raise KeyError(f"{key!r}: {self.path} has no summary.json (the run is going on, or was killed)")
        return self.summary[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.summary or {})

    def __len__(self) -> int:
        return len(self.summary or {})

    __eq__ = object.__eq__
    __hash__ = object.__hash__

    # --- the area log --------------------------------------------------------------------------
    @cached_property
    def _log(self) -> tuple[tuple[str, ...], np.ndarray]:
        """The whole run's :func:`read_area_log` (read by the root, shared by its views)."""
        return read_area_log(self.path / "area.csv", self.scene.run.replicas)

    @property
    def _table(self) -> np.ndarray:
        """(S, R, C) rows of this view."""
        table = self._root._log[1][self._start:]
        return table if self.replica_index is None else table[:, self.replica_index:self.replica_index + 1]

    @property
    def replicas(self) -> int:
        """R, the replicas of the run (1 in a replica's view)."""
        return 1 if self.replica_index is not None else self.scene.run.replicas

    @property
    def columns(self) -> tuple[str, ...]:
        """The logged columns (:meth:`column`): ``area``, ``pressure``, ``n_excited``, then ``a_<i>``
        per logged triangle i and ``l_<j>`` per logged spring j (``output.triangles``,
        ``output.springs``)."""
        return tuple(name for name in self._root._log[0] if name not in ("time", "replica"))

    @property
    def times(self) -> np.ndarray:
        """(S,) float64 array: the logged times (step times dt), time units."""
        return self._table[:, 0, 0]

    def column(self, name: str) -> np.ndarray:
        """A logged column of every replica.

        Parameters
        ----------
        name : str
            One of :attr:`columns`.

        Returns
        -------
        (R, S) float64 array
            Its value at the S logged times: length^2 for ``area`` and ``a_<i>``, energy /
            length^3 for ``pressure``, length for ``l_<j>``, a count for ``n_excited``.
        """
        if name not in self.columns:
            raise ValueError(f"column {name!r} not in {self.path / 'area.csv'} (columns: {', '.join(self.columns)})")
        return self._table[:, :, self._root._log[0].index(name)].T

    @property
    def areas(self) -> np.ndarray:
        """(R, S) float64 array: each replica's total area A, length^2."""
        return self.column("area")

    @property
    def pressures(self) -> np.ndarray:
        """(R, S) float64 array: the pressure acting on each replica (p0, or the feedback law's of
        its area), energy / length^3."""
        return self.column("pressure")

    @property
    def n_excited(self) -> np.ndarray:
        """(R, S) int64 array: the springs excited in each replica."""
        return self.column("n_excited").astype(np.int64)

    # --- events and frames -------------------------------------------------------------------
    @cached_property
    def _all_events(self) -> Events:
        return read_events(self.path / "events.csv")

    @property
    def events(self) -> Events:
        """The excitation actions of this view's replicas and times (:class:`Events`; none without
        excitations)."""
        events = self._root._all_events
        mine = events.times >= self._since
        if self.replica_index is not None:
            mine &= events.replicas == self.replica_index
        return Events(events.times[mine], events.replicas[mine], events.springs[mine], events.actions[mine])

    @property
    def frames(self) -> mdtraj.Trajectory:
        """The trajectory (``output.trajectory_interval`` > 0, one shell) as an ``mdtraj.Trajectory``:
        positions (F, N, 3) float32 in nm, ``time`` (F,) float64 in time units, each frame's step
        times dt (the time area.csv gives the same step): t0 + k * output.trajectory_interval, with
        t0 = 0 when ``output.trajectory_t0``, else one interval. Read at each call."""
        if not (self.path / "trajectory.dcd").exists():
            raise RunError(f"{self.path}: no trajectory.dcd (run with output.trajectory_interval > 0)")
        trajectory = load_trajectory(self.path, self.scene.integrator.dt)
        return trajectory if self._since == -np.inf else trajectory[trajectory.time >= self._since]

    # --- views -------------------------------------------------------------------------------
    def replica(self, r: int) -> RunDirectory:
        """The view of replica ``r``: the same attributes and methods, with R = 1 (arrays (1, S),
        its own events)."""
        if not 0 <= r < self.replicas:
            raise IndexError(f"replica {r}: the run has replicas 0 to {self.replicas - 1}")
        if self.replica_index is not None:
            return self
        view = copy(self)
        view.replica_index = r
        return view

    def since(self, time: float) -> RunDirectory:
        """The view of the rows, events and frames at times >= ``time`` (time units): what is left
        after discarding the start of the run."""
        view = copy(self)
        view._since = max(self._since, time)
        view._start = self._start + int(np.searchsorted(self.times, time, side="left"))
        return view

    def to_dataframe(self) -> pandas.DataFrame:
        """The rows as a ``pandas.DataFrame``, one per logged time and replica in area.csv's order:
        columns ``time`` (float64, time units), ``replica`` (int64, also for one shell) and
        :attr:`columns` (float64 in their units; ``n_excited`` int64)."""
        import pandas

        first = self.replica_index or 0
        data = {"time": np.repeat(self.times, self.replicas),
                "replica": np.tile(np.arange(first, first + self.replicas), len(self.times))}
        for name in self.columns:
            data[name] = self.n_excited.T.ravel() if name == "n_excited" else self.column(name).T.ravel()
        return pandas.DataFrame(data)


def load_run(path: str | Path) -> RunDirectory:
    """The run in directory ``path`` (:class:`RunDirectory`): a completed run, one stopped by a
    guard, or one still going (its rows so far).

    Raises
    ------
    RunError
        If ``path`` holds no run or a damaged one (a one-line message naming the file).

    Examples
    --------
    >>> import openmm_shell
    >>> run = openmm_shell.load_run("runs/np")            # doctest: +SKIP
    >>> run.areas.shape, run["steady_area"]               # doctest: +SKIP
    ((8, 2001), 651.27...)
    """
    return RunDirectory(path)


__all__ = ["Events", "RunDirectory", "load_run"]
