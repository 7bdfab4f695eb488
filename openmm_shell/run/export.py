"""Export a run for ParaView and OVITO: the network and its trajectory as a VTU time series.

:func:`export_run` reads a run directory's ``scene.toml`` (the network) and ``trajectory.dcd``
and writes, beside them, ``network.vtu`` (the ground state, with each spring's rest length),
one ``frames/frame_<k>.vtu`` per DCD frame and ``trajectory.pvd``, the collection that gives
each frame its time (from t = 0 with ``output.trajectory_t0``, else from one trajectory interval).
Frames of an earlier export that this one does not write (``--every 2`` after a full export) are
removed: only files named as the export names its frames, ``frames/frame_<digits>.vtu``, so that a
viewer's file sequence holds this export's frames alone. Every file holds the shell's triangles
and its springs (as line cells) with the fields ``area`` (per triangle, length^2), ``length``
and ``rest_length`` (per spring, length units); a field is NaN on the cells it does not describe.

Why VTU + PVD rather than XDMF: meshio writes XDMF time series with their data in HDF5 (h5py,
one more dependency) and one file that a killed export leaves half-written; a VTU file per
frame is self-contained, each written to a hidden temporary name (``frames/.frame_<k>.vtu.tmp``,
removed if the write fails) and renamed, so every frame on disk is whole. ParaView opens the
``.pvd`` as a time series; OVITO can open the numbered ``.vtu`` files as a file sequence (its
VTK XML reader; neither viewer is installed here: the tests read the files back with meshio).
"""

from __future__ import annotations

import os
import re
import struct
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from openmm_shell.model.network import ShellNetwork, spring_lengths, triangle_areas
from openmm_shell.run.files import recorded_scene
from openmm_shell.run.trajectory import DCDWriter, dcd_atoms


def shell_mesh(network: ShellNetwork, positions: np.ndarray):
    """The shell at ``positions`` (N, 3), length units, as a ``meshio.Mesh``: a triangle block
    (T cells) and a line block (the M springs), cell fields area, length and rest_length."""
    import meshio

    t, m = network.n_triangles, network.n_springs
    nan_t, nan_m = np.full(t, np.nan), np.full(m, np.nan)
    return meshio.Mesh(np.asarray(positions, dtype=np.float64),
                       [("triangle", network.triangles.astype(np.int32)), ("line", network.springs.astype(np.int32))],
                       cell_data={"area": [triangle_areas(positions, network.triangles), nan_m],
                                  "length": [nan_t, spring_lengths(positions, network.springs)],
                                  "rest_length": [nan_t, network.rest_lengths]})


def _write_atomic(mesh, path: Path) -> None:
    import meshio

    _replace_atomic(path, lambda tmp: meshio.write(tmp, mesh, file_format="vtu"))


def _replace_atomic(path: Path, write) -> None:
    """Write ``path`` by ``write(tmp)`` to the hidden ``.<name>.tmp`` beside it, then rename;
    the temporary file is removed if the write fails."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


#: The name of an exported frame (``frames/frame_000012.vtu``), by which stale frames are found.
FRAME_NAME = re.compile(r"frame_\d{6,}\.vtu")


def dcd_positions(path: str | Path, n_atoms: int) -> np.ndarray:
    """The frames of a DCD file written by :class:`~openmm_shell.run.trajectory.DCDWriter` (no unit
    cell; float32 Angstrom), as (F, N, 3) float64 nm: those its header counts (the writer raises the
    count after each whole frame, so bytes of a torn frame after them are ignored).

    Raises
    ------
    ValueError
        One line naming the file: a header cut short or not a DCD one, frames of another atom
        count, a header that counts no frame, or more frames than the file holds."""
    frame_bytes = 3 * (4 + 4 * n_atoms + 4)
    with open(path, "rb") as handle:
        header = handle.read(DCDWriter._HEADER)
        if len(header) < DCDWriter._HEADER or header[4:8] != b"CORD":
            what = f"{len(header)} bytes, shorter than its {DCDWriter._HEADER}-byte header" if len(
                header) < DCDWriter._HEADER else "no DCD header"
            raise ValueError(f"{path} is truncated or not a DCD file ({what}; a disk that filled up, or a run "
                             "killed while creating it): no frames to export")
        counted = struct.unpack("<i", header[8:12])[0]
        atoms = dcd_atoms(header)
        if atoms != n_atoms:
            raise ValueError(f"{path}: frames of {atoms} atoms, the network has {n_atoms} vertices")
        data = np.fromfile(handle, dtype="<f4")
    held = data.size * 4 // frame_bytes
    if counted < 1:
        raise ValueError(f"{path}: its header counts {counted} frames (the file holds {held} whole ones; a run stopped "
                         "before its first frame, or killed while writing it): no frames to export")
    if counted > held:
        raise ValueError(f"{path}: its header counts {counted} frames but the file holds {held} whole ones (cut short "
                         "after it was written, e.g. a copy that did not finish): nothing exported")
    blocks = data[: counted * frame_bytes // 4].reshape(counted, 3, n_atoms + 2)[:, :, 1:-1]
    return blocks.transpose(0, 2, 1).astype(np.float64) / 10.0


def export_run(run_dir: str | Path, every: int = 1) -> Path:
    """Write the VTU time series of the run in ``run_dir``; returns the path of ``trajectory.pvd``.

    Parameters
    ----------
    run_dir : str or Path
        A run directory with ``scene.toml`` and (for frames) ``trajectory.dcd``.
    every : int
        Export every ``every``-th frame (1: all).

    Raises
    ------
    FileNotFoundError
        If the directory has no scene.toml or no trajectory.dcd (run with output.trajectory_interval > 0).
    ValueError
        If the DCD is truncated, counts no frame or more frames than it holds, or holds another
        number of atoms (:func:`dcd_positions`).
    RunError, SceneError
        If the run directory is damaged (see :func:`~openmm_shell.run.files.recorded_scene`).

    The network is the run's copy (``network.npz``), not the input mesh read again.
    """
    run = Path(run_dir)
    if not (run / "scene.toml").exists():
        raise FileNotFoundError(f"{run}: no scene.toml, not a run directory")
    if not (run / "trajectory.dcd").exists():
        raise FileNotFoundError(f"{run}: no trajectory.dcd (run with output.trajectory_interval > 0)")
    if not (isinstance(every, int) and every >= 1):
        raise ValueError(f"every must be an integer >= 1, got {every!r}")
    scene, network = recorded_scene(run)
    _write_atomic(shell_mesh(network, network.positions), run / "network.vtu")
    frames = dcd_positions(run / "trajectory.dcd", network.n_vertices)
    interval, first = scene.output.trajectory_interval, 0 if scene.output.trajectory_t0 else 1
    (run / "frames").mkdir(exist_ok=True)
    entries, written = [], set()
    for k in range(0, len(frames), every):
        name = f"frame_{k:06d}.vtu"
        _write_atomic(shell_mesh(network, frames[k]), run / "frames" / name)
        written.add(name)
        entries.append(f'    <DataSet timestep="{(k + first) * interval!r}" part="0" '
                       f'file={quoteattr("frames/" + name)}/>')
    pvd = run / "trajectory.pvd"
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
            + "".join(e + "\n" for e in entries) + "  </Collection>\n</VTKFile>\n")
    _replace_atomic(pvd, lambda tmp: tmp.write_text(text))
    for path in (run / "frames").iterdir():  # frames of an earlier export that this one does not list
        if FRAME_NAME.fullmatch(path.name) and path.name not in written:
            path.unlink()
    return pvd
