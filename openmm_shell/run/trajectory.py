"""Trajectory files: the PDB topology with every spring as a CONECT record, and a DCD writer
that stays valid after a kill (each frame on disk before the header counts it)."""

from __future__ import annotations

import os
import struct
import sys
from pathlib import Path

import numpy as np
import openmm as mm
import openmm.app as app
from openmm.unit import nanometer

from openmm_shell.model.network import ShellNetwork
from openmm_shell.model.topology import shell_topology


def write_topology_pdb(network: ShellNetwork, positions: np.ndarray, path: str | Path) -> None:
    """Write the shell at ``positions`` (N, 3) length units (nm) as PDB with CONECT records for
    every spring.

    The header and the CONECT records are written here: OpenMM's ``PDBFile.writeHeader`` stamps
    the file with today's date (a run directory's bytes must depend on its scene only), and OpenMM
    8.6's ``PDBFile.writeFooter`` drops one bond of each atom that has more than four (as every
    vertex of this network has).
    """
    topology = shell_topology(network)
    bonded: list[list[int]] = [[] for _ in range(network.n_vertices)]
    for a, b in network.springs:
        bonded[a].append(int(b) + 1)
        bonded[b].append(int(a) + 1)
    with open(path, "w") as handle:
        handle.write(f"REMARK   1 CREATED WITH OPENMM {mm.Platform.getOpenMMVersion()} BY OPENMM-SHELL\n")
        app.PDBFile.writeModel(topology, np.asarray(positions, dtype=np.float64) * nanometer, handle, keepIds=True)
        for i, partners in enumerate(bonded):
            for k in range(0, len(partners), 4):
                handle.write(f"CONECT{i + 1:5d}" + "".join(f"{j:5d}" for j in sorted(partners)[k:k + 4]) + "\n")
        handle.write("END\n")


def dcd_atoms(header: bytes) -> int:
    """The atom count in the header of a DCD file written by :class:`DCDWriter` (its first
    ``DCDWriter._HEADER`` bytes)."""
    return struct.unpack("<i", header[DCDWriter._HEADER - 8: DCDWriter._HEADER - 4])[0]


#: One AKMA time unit (the DCD header's unit of time), in ps.
AKMA_PS = 0.04888821


class DCDWriter:
    """A CHARMM/OpenMM-style DCD file (float32 Angstrom, as OpenMM writes it) that stays valid
    after a kill: each frame is written and flushed before the header's frame count is raised,
    so the count never exceeds the frames on disk.

    The header carries the time of every frame, as CHARMM defines it: ISTART (the step of the
    first frame), NSAVC (steps between frames) and DELTA (the step, in AKMA units); frame k is at
    step ISTART + k NSAVC. MDAnalysis reads them (``ts.time``, in ps = the model's time unit);
    mdtraj does not (its ``time`` is the frame index): :func:`load_trajectory` sets it.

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
    first_step : int, optional
        The step of the first frame: ``interval`` by default (no frame at t = 0), 0 for a run that
        writes one at t = 0 (``output.trajectory_t0``).
    """

    _HEADER = 4 + 84 + 4 + 4 + 164 + 4 + 4 + 4 + 4

    def __init__(self, path: str | Path, n_atoms: int, dt: float, interval: int,
                 resume_frames: int | None = None, first_step: int | None = None) -> None:
        self.n_atoms, self.interval = n_atoms, interval
        self.first_step = interval if first_step is None else first_step
        self.frame_bytes = 3 * (4 + 4 * n_atoms + 4)
        if resume_frames is None:
            self.frames = 0
            self._file = open(path, "w+b")
            header = struct.pack("<i4c9if", 84, b"C", b"O", b"R", b"D", 0, self.first_step, interval, 0, 0, 0, 0, 0,
                                 0, dt / AKMA_PS)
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
        self._file.seek(20)  # NSTEP: the step of the last frame
        self._file.write(struct.pack("<i", self.first_step + (self.frames - 1) * self.interval if self.frames else 0))
        self._file.flush()

    @classmethod
    def file_bytes(cls, n_atoms: int, frames: int) -> int:
        """The size of a file of ``frames`` frames of ``n_atoms`` atoms."""
        return cls._HEADER + frames * 3 * (4 + 4 * n_atoms + 4)

    def sync(self) -> None:
        """Have the operating system write the file to the disk (fsync; every frame is flushed already)."""
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        """Close the DCD file."""
        self._file.close()

    def __enter__(self) -> DCDWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def dcd_steps(path: str | Path) -> np.ndarray:
    """The step of every frame of a DCD file, from its header: ISTART + k NSAVC for frame k.

    Returns
    -------
    numpy.ndarray
        (frames,) int64, the frames the header counts.
    """
    with open(path, "rb") as handle:
        header = handle.read(20)
    frames, first_step, interval = struct.unpack("<3i", header[8:20])
    return first_step + interval * np.arange(frames, dtype=np.int64)


def dcd_times(path: str | Path) -> np.ndarray:
    """The time of every frame of a DCD file, from its header (ISTART, NSAVC, DELTA).

    Returns
    -------
    numpy.ndarray
        (frames,) float64, in time units (ps); DELTA is float32 in the file, so the times are good to
        about 1e-7 relative.
    """
    with open(path, "rb") as handle:
        header = handle.read(48)
    (delta,) = struct.unpack("<f", header[44:48])
    return dcd_steps(path) * (float(delta) * AKMA_PS)


def load_trajectory(run: str | Path, dt: float | None = None):
    """A run's ``trajectory.dcd`` with its ``topology.pdb`` as an ``mdtraj.Trajectory`` whose
    ``time`` is the simulated time of each frame (in ps = time units; mdtraj's own DCD reader
    gives the frame index).

    Parameters
    ----------
    run : str or Path
        A run directory written with ``output.trajectory_interval`` > 0.
    dt : float, optional
        The run's step (``integrator.dt``): frame k is at its step (:func:`dcd_steps`) times
        ``dt``, exactly the time area.csv gives the same step. Default: the header's DELTA
        (:func:`dcd_times`, float32).

    Returns
    -------
    mdtraj.Trajectory
        Positions in nm (float32, as the DCD holds them), ``time`` (frames,) float64.
    """
    import mdtraj

    run = Path(run)
    sys.stdout.flush()
    saved, devnull = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # mdtraj's DCD plugin prints format notes on the C-level stdout
    try:
        trajectory = mdtraj.load_dcd(str(run / "trajectory.dcd"), top=str(run / "topology.pdb"))
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
    times = dcd_times(run / "trajectory.dcd") if dt is None else dcd_steps(run / "trajectory.dcd") * dt
    trajectory.time = times[: trajectory.n_frames]
    return trajectory
