"""The run's logs: ``area.csv`` (one row per logged time and replica, checked by the guards
first) and ``events.csv`` (the excitation actions in time order).

With one replica the columns are ``time,area,pressure,n_excited`` and ``time,spring,action``;
with R > 1 a ``replica`` column follows ``time`` in both. Then come ``a_<i>`` for the logged
triangles and ``l_<j>`` for the logged springs. Floats are written with ``repr`` (they
round-trip exactly), a row by :func:`~openmm_shell.engines.records.log_row`. Rows are written
through the files' buffers and flushed in batches (when a buffer fills, and always before
:meth:`RunLog.sizes` reports them to a checkpoint), so a killed run keeps valid files up to its last
complete row on disk and a checkpoint never records more than is there (a reader keeps the complete
blocks of R rows: :class:`~openmm_shell.run.directory.RunDirectory`). A big shell's run that logs
more than :data:`~openmm_shell.run.binlog.BINARY_VALUES` areas and lengths per row writes them to
``triangle_areas.npy`` and ``spring_lengths.npy`` instead (:mod:`openmm_shell.run.binlog`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import IO

import numpy as np

from openmm_shell.engines.base import Engine
from openmm_shell.engines.records import Rows, log_header, log_row
from openmm_shell.model.geometry import triangle_area_vectors
from openmm_shell.model.network import ShellNetwork
from openmm_shell.run.binlog import BINARY_FILES, BINARY_VALUES, BinaryLog
from openmm_shell.run.guards import BlowUpError, ShellGuard


class RunLog:
    """The open ``area.csv`` and, with excitations, ``events.csv`` of a run directory.

    Parameters
    ----------
    out : Path
        The run directory.
    network : ShellNetwork
    replicas : int
    dt : float
        Step size, for the time columns.
    pick : dict
        ``{"triangles": (k,) int64, "springs": (k,) int64}``: what to log beside the area.
    guards : list of R ShellGuard
        Checks of each replica's configuration before its row is written.
    events : tuple of (K,) arrays, or None
        Steps, replicas, springs and actions of every excitation action in time order
        (:func:`~openmm_shell.model.excitations.merged_events`); None: no event log.
    resume : dict, optional
        ``{"sizes": {file: bytes}, "events_written": int}`` of a checkpoint: the files are cut
        back to those sizes and appended to. Without it they are created with their headers.
    """

    def __init__(self, out: Path, network: ShellNetwork, replicas: int, dt: float, pick: dict[str, np.ndarray],
                 guards: list[ShellGuard], events: tuple[np.ndarray, ...] | None, resume: dict | None = None) -> None:
        self.network, self.replicas, self.dt, self.pick, self.guards = network, replicas, dt, pick, guards
        self.events = events
        self.replica_column = replicas > 1
        self.events_written = 0 if resume is None else resume["events_written"]
        self.last_areas: np.ndarray | None = None  # each replica's area in the last row written
        self.files: dict[str, IO[str]] = {}
        self.binary: dict[str, BinaryLog] = {}
        if len(pick["triangles"]) + len(pick["springs"]) > BINARY_VALUES:
            for name, key in zip(BINARY_FILES, ("triangles", "springs"), strict=True):
                self.binary[name] = BinaryLog(out / name, replicas, len(pick[key]),
                                              None if resume is None else resume["sizes"][name])
        names = ["area.csv"] + ([] if events is None else ["events.csv"])
        for name in names:
            if resume is not None:
                with open(out / name, "r+b") as handle:  # drop rows written after the checkpoint
                    handle.truncate(resume["sizes"][name])
            self.files[name] = open(out / name, "a" if resume is not None else "w")
        if resume is None:
            logged = {} if self.binary else {"triangles": pick["triangles"], "springs": pick["springs"]}
            self._write("area.csv", log_header(self.replica_column, **logged))
            if events is not None:
                replica = ["replica"] if self.replica_column else []
                self._write("events.csv", ",".join(["time", *replica, "spring", "action"]) + "\n")

    def _write(self, name: str, text: str) -> None:
        self.files[name].write(text)  # flushed with its batch (see sizes)

    def rows(self, rows: Rows, engine: Engine) -> None:
        """Write the rows an engine recorded (:meth:`~openmm_shell.engines.base.Engine.advance`).

        Only the last row can hold a flagged replica. Its flagged replicas, and those whose guard
        tracks an inversion, first pass their guards in full, with the positions of ``engine``,
        which is at that row, and their area vectors; a guard that trips raises
        :class:`BlowUpError` after the rows before it are written (and the events up to them). The
        excited springs of each row come from the engine's windows.
        """
        if not len(rows):
            return
        n_excited = engine.n_excited(rows.steps)
        last = len(rows) - 1
        check = rows.flagged[last] | np.array([guard.tracking for guard in self.guards])
        if not check.any():
            self._write_rows(rows, n_excited)
            return
        self._write_rows(rows[:last], n_excited[:last])
        replicas = np.flatnonzero(check)
        positions = engine.positions()[replicas]
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # a diverging shell: the guards say so
            vectors = triangle_area_vectors(positions, self.network.triangles)
        step = int(rows.steps[last])
        for k, r in enumerate(replicas.tolist()):
            try:
                self.guards[r](step, step * self.dt, positions[k], float(rows.areas[last, r]),
                               float(rows.pressures[last, r]), vectors[k])
            except BlowUpError as exc:
                if last:
                    self.events_upto(int(rows.steps[last - 1]))
                raise BlowUpError(f"replica {r}: {exc}" if self.replica_column else str(exc)) from None
        self._write_rows(rows[last:], n_excited[last:])

    def _write_rows(self, rows: Rows, n_excited: np.ndarray) -> None:
        """Append rows to area.csv (and the binary logs), without checks."""
        if not len(rows):
            return
        times = (rows.steps * self.dt).tolist()
        columns = [rows.areas[..., None], rows.pressures[..., None]]
        if self.binary:
            for t, triangles, springs in zip(times, rows.triangle_areas, rows.spring_lengths, strict=True):
                for log, block in zip(self.binary.values(), (triangles, springs), strict=True):
                    log.append(t, block)
        else:
            columns += [rows.triangle_areas, rows.spring_lengths]
        values = np.concatenate(columns, axis=2).tolist()
        excited = np.asarray(n_excited).tolist()
        replica = self.replica_column
        self._write("area.csv", "".join(log_row(t, r if replica else None, row, excited[i][r])
                                        for i, t in enumerate(times) for r, row in enumerate(values[i])))
        self.last_areas = rows.areas[-1]

    def events_upto(self, step: int) -> None:
        """Append the excitation actions due at or before ``step`` not yet written."""
        if self.events is None:
            return
        steps, replicas, springs, actions = self.events
        upto = int(np.searchsorted(steps, step, side="right"))
        if upto == self.events_written:
            return
        part = slice(self.events_written, upto)
        rows = zip(steps[part].tolist(), replicas[part].tolist(), springs[part].tolist(), actions[part].tolist(),
                   strict=True)
        self._write("events.csv", "".join(f"{float(n * self.dt)!r}," + (f"{r}," if self.replica_column else "")
                                          + f"{s},{a}\n" for n, r, s, a in rows))
        self.events_written = upto

    def sizes(self) -> dict[str, int]:
        """Bytes of each log written so far (flushed)."""
        for handle in self.files.values():
            handle.flush()
        return {name: handle.tell() for name, handle in self.files.items()} | {
            name: log.size() for name, log in self.binary.items()}

    def sync(self) -> dict[str, int]:
        """Flush every log and sync it to the disk (fsync); returns :meth:`sizes`."""
        sizes = self.sizes()
        for handle in [*self.files.values(), *self.binary.values()]:
            os.fsync(handle.fileno())
        return sizes

    def close(self) -> None:
        """Close every log file (errors on close are ignored: the rows are already flushed)."""
        for handle in [*self.files.values(), *self.binary.values()]:
            try:
                handle.close()
            except OSError:  # a full disk can refuse the final flush; complete rows are on disk
                pass
