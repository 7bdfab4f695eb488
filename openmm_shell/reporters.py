"""OpenMM reporters and writers: the area log, DCD trajectories with a PDB topology, progress.

Every writer flushes after each record and can reopen a file at a recorded size (resume), so a
killed run keeps everything up to its last complete record.
"""

from __future__ import annotations

import os
import struct
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO

import numpy as np
import openmm.app as app
from openmm.unit import nanometer

from openmm_shell.network import ShellNetwork, spring_lengths, triangle_area_vectors

#: Atom names per vertex kind: C60 atoms, pentagon centres, hexagon centres, other meshes.
ATOM_NAMES = {"C60": "C", "PEN": "CP", "HEX": "CH", "V": "V"}


class BlowUpError(RuntimeError):
    """The run produced a state that is not physical; the message says what tripped and what to change."""


def shell_topology(network: ShellNetwork) -> app.Topology:
    """An OpenMM Topology of the shell: one residue per vertex, named by its kind (``C60``,
    ``PEN``, ``HEX``; ``V`` for other meshes), and one bond per spring."""
    topology = app.Topology()
    chain = topology.addChain("S")
    atoms = []
    carbon = app.Element.getBySymbol("C")
    for i, kind in enumerate(network.vertex_kinds):
        residue = topology.addResidue(str(kind)[:3], chain, id=str(i + 1))
        atoms.append(topology.addAtom(ATOM_NAMES.get(str(kind), "V"), carbon, residue))
    for a, b in network.springs:
        topology.addBond(atoms[a], atoms[b])
    return topology


def write_topology_pdb(network: ShellNetwork, positions: np.ndarray, path: str | Path) -> None:
    """Write the shell at ``positions`` (N, 3) length units (nm) as PDB with CONECT records for
    every spring.

    The CONECT records are written here: OpenMM 8.6's ``PDBFile.writeFooter`` drops one bond of
    each atom that has more than four (as every vertex of this network has).
    """
    topology = shell_topology(network)
    bonded: list[list[int]] = [[] for _ in range(network.n_vertices)]
    for a, b in network.springs:
        bonded[a].append(int(b) + 1)
        bonded[b].append(int(a) + 1)
    with open(path, "w") as handle:
        app.PDBFile.writeHeader(topology, handle)
        app.PDBFile.writeModel(topology, np.asarray(positions, dtype=np.float64) * nanometer, handle, keepIds=True)
        for i, partners in enumerate(bonded):
            for k in range(0, len(partners), 4):
                handle.write(f"CONECT{i + 1:5d}" + "".join(f"{j:5d}" for j in sorted(partners)[k:k + 4]) + "\n")
        handle.write("END\n")


class DCDWriter:
    """A CHARMM/OpenMM-style DCD file (float32 Angstrom, as OpenMM writes it) that stays valid
    after a kill: each frame is written and flushed before the header's frame count is raised,
    so the count never exceeds the frames on disk.

    Parameters
    ----------
    path : str or Path
    n_atoms : int
    dt : float
        Integrator step (ps), stored in the header in AKMA units as OpenMM does.
    interval : int
        Steps between frames.
    resume_frames : int, optional
        Reopen an existing file keeping only its first ``resume_frames`` frames.
    """

    _HEADER = 4 + 84 + 4 + 4 + 164 + 4 + 4 + 4 + 4

    def __init__(self, path: str | Path, n_atoms: int, dt: float, interval: int,
                 resume_frames: int | None = None) -> None:
        self.n_atoms, self.interval = n_atoms, interval
        self.frame_bytes = 3 * (4 + 4 * n_atoms + 4)
        if resume_frames is None:
            self.frames = 0
            self._file = open(path, "w+b")
            header = struct.pack("<i4c9if", 84, b"C", b"O", b"R", b"D", 0, interval, interval, 0, 0, 0, 0, 0, 0,
                                 dt / 0.04888821)
            header += struct.pack("<13i", 0, 0, 0, 0, 0, 0, 0, 0, 0, 24, 84, 164, 2)
            header += struct.pack("<80s", b"Created by openmm-shell")
            header += struct.pack("<80s", b"Maji-Rabin shell network; coordinates in Angstrom")
            header += struct.pack("<4i", 164, 4, n_atoms, 4)
            self._file.write(header)
        else:
            self.frames = resume_frames
            self._file = open(path, "r+b")
            self._file.truncate(self._HEADER + resume_frames * self.frame_bytes)
            self._write_count()
        self._file.flush()

    def write(self, positions: np.ndarray) -> None:
        """Append one frame of (N, 3) positions in nm (stored as Angstrom float32)."""
        self._file.seek(0, os.SEEK_END)
        length = struct.pack("<i", 4 * self.n_atoms)
        xyz = (10.0 * np.asarray(positions, dtype=np.float64)).astype("<f4")
        for k in range(3):
            self._file.write(length + xyz[:, k].tobytes() + length)
        self._file.flush()
        self.frames += 1
        self._write_count()

    def _write_count(self) -> None:
        self._file.seek(8)
        self._file.write(struct.pack("<i", self.frames))
        self._file.seek(20)
        self._file.write(struct.pack("<i", self.frames * self.interval))
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> DCDWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class TrajectoryReporter:
    """Writes a DCD frame every ``interval`` steps through a :class:`DCDWriter`."""

    def __init__(self, writer: DCDWriter, interval: int) -> None:
        self.writer, self.interval = writer, interval

    def describeNextReport(self, simulation) -> dict:
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions"]}

    def report(self, simulation, state) -> None:
        self.writer.write(state.getPositions(asNumpy=True)._value)


class AreaReporter:
    """Logs time, total area, pressure and the number of excited springs every ``interval``
    steps, optionally chosen triangle areas and spring lengths, as CSV; checks the state.

    Columns: ``time,area,pressure,n_excited`` then ``a_<i>`` per logged triangle and ``l_<j>``
    per logged spring. Floats are written with ``repr`` (round-trip double), one flushed line
    per report.

    Parameters
    ----------
    file : text file
        Open for writing (appending on resume); the header is written when ``header``.
    interval : int
        Steps between rows.
    network : ShellNetwork
    dt : float
        Step size, for the time column.
    pressure_of : callable(area, state) -> float
        The pressure acting on the logged configuration (constant, context parameter, or the
        feedback law of the logged area).
    n_excited : callable() -> int
        Number of springs excited now.
    triangles, springs : (k,) int arrays
        Indices to log.
    guard : callable(step, time, positions, area), optional
        Raises :class:`BlowUpError` on an unphysical state (see :class:`ShellGuard`).
    """

    def __init__(self, file: IO[str], interval: int, network: ShellNetwork, dt: float,
                 pressure_of: Callable, n_excited: Callable[[], int], triangles=(), springs=(),
                 guard: Callable | None = None, header: bool = True) -> None:
        self.file, self.interval, self.network, self.dt = file, interval, network, dt
        self.pressure_of, self.n_excited, self.guard = pressure_of, n_excited, guard
        self.triangles = np.asarray(triangles, dtype=np.int64)
        self.springs = np.asarray(springs, dtype=np.int64)
        self.last_area: float | None = None  # the area of the last row written
        if header:
            columns = ["time", "area", "pressure", "n_excited"]
            columns += [f"a_{i}" for i in self.triangles] + [f"l_{j}" for j in self.springs]
            self.file.write(",".join(columns) + "\n")
            self.file.flush()

    def describeNextReport(self, simulation) -> dict:
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions"]}

    def report(self, simulation, state) -> None:
        self.write_row(simulation.currentStep, state.getPositions(asNumpy=True)._value, state)

    def write_row(self, step: int, positions: np.ndarray, state=None) -> None:
        """Check and log the configuration ``positions`` (N, 3) at ``step``."""
        time_ = step * self.dt
        vectors = triangle_area_vectors(positions, self.network.triangles)
        areas = np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
        area = float(areas.sum())
        pressure = float(self.pressure_of(area, state))
        if self.guard is not None:
            self.guard(step, time_, positions, area, pressure, vectors)
        values = [time_, area, pressure]
        extra = [float(x) for x in areas[self.triangles]]
        extra += [float(x) for x in spring_lengths(positions, self.network.springs[self.springs])]
        self.file.write(",".join(map(repr, values)) + f",{self.n_excited()}"
                        + "".join("," + repr(x) for x in extra) + "\n")
        self.file.flush()
        self.last_area = area


class ShellGuard:
    """Run-time checks of a configuration: NaN/Inf, runaway or collapsing area, a triangle that
    stays inverted. Called at each logged row; raises :class:`BlowUpError` with what tripped,
    the likely cause and the setting to change.

    With the paper's parameters an excited spring collapses to a few percent of its length and
    a triangle next to it can fold over for a few tenths of a time unit (measured: at most
    0.35 in 300 time units of non-periodic excitation); springs pass through each other in this
    model, so that transient is physics. Only an inversion lasting ``max_inverted_time`` trips.

    Parameters
    ----------
    network : ShellNetwork
    min_area, max_area : float
        Bounds of the total area (length^2).
    max_inverted_time : float
        Longest time a triangle may stay inverted (normal toward the shell's centroid).
    """

    def __init__(self, network: ShellNetwork, min_area: float, max_area: float, max_inverted_time: float) -> None:
        self.network, self.min_area, self.max_area = network, min_area, max_area
        self.max_inverted_time = max_inverted_time
        self.inverted_since = np.full(network.n_triangles, np.nan)
        self.tracking = False  # some triangle is inverted now
    def inverted_state(self) -> list[list[float]]:
        """[[triangle, since], ...] of the triangles inverted now (for a checkpoint)."""
        return [[int(t), float(self.inverted_since[t])] for t in np.flatnonzero(~np.isnan(self.inverted_since))]

    def restore_inverted(self, state: list[list[float]]) -> None:
        """Restore :meth:`inverted_state` (on resume)."""
        for t, since in state:
            self.inverted_since[int(t)] = since
        self.tracking = bool(state)

    #: A spring stretched this many times the median stretch marks a local divergence (dt too large),
    #: not a swelling: physical responses stay below 2 (a neighbour of an excited spring: 1.4-1.9).
    LOCAL_STRETCH = 5.0

    def __call__(self, step: int, time_: float, positions: np.ndarray, area: float,
                 pressure: float | None = None, area_vectors: np.ndarray | None = None) -> None:
        """Check one configuration: ``positions`` (N, 3), its total ``area``, the ``pressure``
        acting on it and, when the caller has them, its (T, 3) ``area_vectors``."""
        where = f"step {step} (t = {time_:g})"
        if not np.all(np.isfinite(positions)):
            raise BlowUpError(f"{where}: positions are NaN/Inf - the integration diverged; "
                              "lower integrator.dt (stiff excited springs need a smaller step)")
        if pressure is not None and pressure < 0:
            raise BlowUpError(f"{where}: pressure {pressure:.6g} < 0 at area {area:.6g} - the area feedback drove "
                              "it negative (positive feedback below A = 2 A0 - Amax, negative above Amax) and the "
                              "shell collapses; raise pressure.Amax or check pressure.A0")
        if area > self.max_area:
            stretch = spring_lengths(positions, self.network.springs) / self.network.rest_lengths
            worst = int(np.argmax(stretch))
            if stretch[worst] > self.LOCAL_STRETCH * np.median(stretch):
                raise BlowUpError(f"{where}: area {area:.6g} exceeds {self.max_area:.6g} with spring {worst} "
                                  f"{stretch[worst] / np.median(stretch):.3g} x the median stretch - the integration "
                                  "diverged locally; lower integrator.dt (stiff excited springs need a smaller step)")
            raise BlowUpError(f"{where}: area {area:.6g} exceeds {self.max_area:.6g} - runaway swelling "
                              "(Hookean springs or too high a pressure); use model.spring_law = \"cubic\", lower "
                              "pressure.value, or raise guards.max_area_factor")
        if area < self.min_area:
            raise BlowUpError(f"{where}: area {area:.6g} below {self.min_area:.6g} - the shell collapsed "
                              "(positive feedback drove p toward 0?); raise pressure.Amax, check pressure.A0, "
                              "or lower guards.min_area_factor")
        normals = triangle_area_vectors(positions, self.network.triangles) if area_vectors is None else area_vectors
        # n . (centroid - o) = n . (r_a - o): the normal is perpendicular to the triangle's plane
        corner = positions[self.network.triangles[:, 0]]
        inverted = np.einsum("ij,ij->i", normals, corner - positions.mean(axis=0)) < 0
        if not inverted.any() and not self.tracking:
            return
        self.inverted_since[~inverted] = np.nan
        self.inverted_since[inverted & np.isnan(self.inverted_since)] = time_
        self.tracking = bool(inverted.any())
        lasting = time_ - self.inverted_since > self.max_inverted_time
        if np.any(lasting):
            t = int(np.flatnonzero(lasting)[0])
            raise BlowUpError(f"{where}: triangle {t} has stayed inverted since t = {self.inverted_since[t]:g} - "
                              "the network folded; lower integrator.dt or excitations.stiffness, or raise "
                              "guards.max_inverted_time")


class ProgressReporter:
    """A progress line on ``stream``: simulated time, percentage, steps per second, ETA.

    On a terminal it redraws one line about twice a second; otherwise it prints a line at
    every 10 % so logs stay short.
    """

    def __init__(self, total_steps: int, dt: float, stream: IO[str] = sys.stderr, check_every: int = 500) -> None:
        self.total, self.dt, self.stream, self.check_every = total_steps, dt, stream, check_every
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.start_wall = time.perf_counter()
        self.start_step: int | None = None
        self.last_draw, self.next_decile = 0.0, 1

    def describeNextReport(self, simulation) -> dict:
        return {"steps": self.check_every - simulation.currentStep % self.check_every, "periodic": False,
                "include": []}

    def report(self, simulation, state) -> None:
        step = simulation.currentStep
        if self.start_step is None:
            self.start_step = step - self.check_every
        now = time.perf_counter()
        fraction = min(1.0, step / self.total) if self.total else 1.0
        if self.tty and now - self.last_draw < 0.5 and step < self.total:
            return
        if not self.tty and fraction * 10 < self.next_decile:
            return
        self.next_decile = int(fraction * 10) + 1
        self.last_draw = now
        rate = (step - self.start_step) / max(now - self.start_wall, 1e-9)
        eta = (self.total - step) / rate if rate > 0 else float("inf")
        bar = "#" * int(30 * fraction)
        line = (f"[{bar:<30}] t = {step * self.dt:.6g} / {self.total * self.dt:.6g} ({100 * fraction:5.1f} %) "
                f"{rate:,.0f} steps/s, ETA {_clock(eta)}")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and step >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    if not np.isfinite(seconds):
        return "--:--"
    seconds = int(seconds)
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"
