"""The memory a scene's run needs, estimated from the scene alone, and the memory this machine has.

:func:`run_bytes` estimates the peak resident memory of a run before anything is built, so that
:func:`~openmm_shell.run.scenes.load_scene` can refuse a run that would not fit (a scene with
``run.replicas = 10000000``, an icosphere of 12 subdivisions). Per replica a run holds the OpenMM
Context (positions, velocities and forces of N shell particles and one probe; M springs with
their per-bond parameters; the T triangles of the hydrostatic force and, with feedback, of the
area read-out), the host copies the run loop uses for logging, and its excitation schedule
(onsets, timeline, windows; about duration / mean interval per replica).

The constants were measured as peak RSS (``resource.getrusage``) of the windowed engine's
Context on the Reference platform (OpenMM 8.6.1, NumPy 2.4, 2 cores, 23 GiB): the fullerene for
R = 100 ... 3000 and slots = 2, 8, 32, icospheres of 3 and 4 subdivisions, a Context of bare
particles, the area read-out added by feedback, and whole ensemble runs with every triangle and
spring logged; :data:`SAFETY` doubles them.
"""

from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from openmm_shell.run.schema import NetworkSection, Scene

#: Bytes per particle: System, Context positions/velocities/forces, host copies (measured 289-293).
PARTICLE_BYTES = 290
#: Bytes per spring besides its parameters: the bond, its index pair and rest length on the host.
BOND_BYTES = 416
#: Bytes per per-bond parameter (the System's copy and the platform's, double each).
PARAMETER_BYTES = 16
#: Bytes per triangle of each triangle force (4-particle compound bond) and its host copies.
TRIANGLE_BYTES = 216
#: Bytes per logged value of a row (total area, pressure, each logged triangle and spring).
LOGGED_BYTES = 45
#: Bytes per replica of the run loop's own state (its guard, its probe, bookkeeping).
REPLICA_BYTES = 15_000
#: Bytes per excitation onset: onsets, timeline actions, windows and the merged event list.
WINDOW_BYTES = 420
#: The interpreter with OpenMM, NumPy and mdtraj loaded (measured about 60 MiB), rounded up.
FIXED_BYTES = 256 * 2**20
#: Margin over the measured constants (fragmentation, transient copies, other platforms).
SAFETY = 2.0
#: Above this, sizes are only known to be absurd (keeps the arithmetic finite).
_HUGE = 2.0**64


@dataclass(frozen=True)
class NetworkSize:
    """Vertices, springs and triangles of a network (floats: an estimate may be astronomical)."""

    vertices: float
    springs: float
    triangles: float


def network_size(network: NetworkSection) -> NetworkSize:
    """The size of the network a [network] section describes, without building it.

    Icosphere: 10 * 4**s + 2 vertices, 30 * 4**s springs, 20 * 4**s triangles; fullerene: 92,
    270, 180; voronoi of C cells: 3C - 4, 9C - 18, 6C - 12; file: the array shapes in the ``.npz``
    headers (springs default to the 3T/2 edges of a closed surface), or a mesh file's triangles.

    Raises
    ------
    OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError
        For ``kind = "file"``: a path that is not an ``.npz`` holding positions and triangles.
    """
    if network.kind == "fullerene":
        return NetworkSize(92, 270, 180)
    if network.kind == "icosphere":
        scale = 4.0 ** min(network.subdivisions, 32)
        return NetworkSize(10 * scale + 2, 30 * scale, 20 * scale)
    if network.kind == "voronoi":
        cells = float(min(network.cells, _HUGE))
        return NetworkSize(3 * cells - 4, 9 * cells - 18, 6 * cells - 12)
    if Path(network.path).suffix.lower() != ".npz":
        from openmm_shell.model.meshes import mesh_size

        return NetworkSize(*mesh_size(network.path))
    shapes = npz_shapes(network.path)
    triangles = _rows(shapes["triangles"])
    return NetworkSize(_rows(shapes["positions"]), _rows(shapes.get("springs", (1.5 * triangles,))), triangles)


#: The arrays of a network ``.npz`` that :meth:`~openmm_shell.model.network.ShellNetwork.load`
#: reads, and the longest label of ``vertex_kinds`` (characters) it accepts.
NPZ_ARRAYS, MAX_KIND_CHARS = ("positions", "triangles", "springs", "rest_lengths", "vertex_kinds"), 64


def npz_shapes(path: str | Path) -> dict[str, tuple[int, ...]]:
    """Shapes of the arrays of :data:`NPZ_ARRAYS` in an ``.npz`` file, read from their headers
    (no array is loaded), after checking that they fit together, so that no array is bigger than
    the network the others describe.

    Raises
    ------
    KeyError
        No positions or triangles array.
    ValueError
        An array of the wrong shape or type for its network: rest_lengths not one per spring,
        vertex_kinds not one short label per vertex, numbers of more than 8 bytes.
    """
    headers = {}
    with zipfile.ZipFile(path) as archive:
        members = set(archive.namelist())
        for name in NPZ_ARRAYS:
            if f"{name}.npy" not in members:
                if name in ("positions", "triangles"):
                    raise KeyError(f"no {name} array")
                continue
            with archive.open(f"{name}.npy") as member:
                version = np.lib.format.read_magic(member)
                read = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
                if version not in read:
                    raise ValueError(f"{name}.npy: unsupported .npy format version {version}")
                shape, _, dtype = read[version](member)
                headers[name] = (tuple(shape), dtype)
    shapes = {name: shape for name, (shape, _) in headers.items()}
    n, t = _rows(shapes["positions"]), _rows(shapes["triangles"])
    expected = {"positions": (n, 3), "triangles": (t, 3), "springs": (1.5 * t, 2), "vertex_kinds": (n,),
                "rest_lengths": (_rows(shapes.get("springs", (1.5 * t,))),)}
    for name, (shape, dtype) in headers.items():
        if name in ("positions", "triangles", "springs") and len(shape) != 2:
            raise ValueError(f"{name}.npy has shape {shape}, expected {len(expected[name])} columns")
        if name in ("rest_lengths", "vertex_kinds", "springs") and tuple(map(float, shape)) != expected[name]:
            what = {"springs": "the 3T/2 edges of the triangles", "rest_lengths": "one per spring",
                    "vertex_kinds": "one per vertex"}[name]
            raise ValueError(f"{name}.npy has shape {shape}, expected {_shape(expected[name])} ({what})")
        if name == "vertex_kinds" and not (dtype.kind in "US" and dtype.itemsize <= 4 * MAX_KIND_CHARS):
            raise ValueError(f"vertex_kinds.npy holds {dtype}, expected labels of at most {MAX_KIND_CHARS} characters")
        if name != "vertex_kinds" and not (dtype.kind in "iuf" and dtype.itemsize <= 8):
            raise ValueError(f"{name}.npy holds {dtype}, expected numbers of at most 8 bytes")
    return shapes


def _shape(shape: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{int(x)}" for x in shape) + ("," if len(shape) == 1 else "") + ")"


def _rows(shape: tuple) -> float:
    return float(shape[0]) if len(shape) else 1.0


def windows_per_replica(scene: Scene) -> float:
    """Excitation onsets of one replica's schedule: about (duration - start) / mean interval."""
    ex, duration = scene.excitations, scene.run.duration
    span = max(0.0, duration - ex.start)
    if ex.mode == "single":
        return 1.0
    if ex.mode == "explicit":
        return float(len(ex.events))
    if ex.mode == "periodic":
        return min(_HUGE, span / ex.interval + 1)
    if ex.mode == "nonperiodic":
        low, high = ex.interval_range
        return min(_HUGE, span / ((low + high) / 2) + 1)
    return 0.0


def slots(scene: Scene, windows: float, springs: float) -> float:
    """Excitation windows per bond the windowed engine will hold for ``windows`` onsets on
    ``springs`` bonds (:func:`~openmm_shell.engines.windowed.estimated_slots`)."""
    from openmm_shell.engines.windowed import estimated_slots  # windowed scenes only: the CLI starts light

    return estimated_slots(scene.integrator.platform, windows / max(springs, 1.0))


def replica_bytes(scene: Scene, size: NetworkSize, with_schedule: bool = True) -> float:
    """Estimated bytes one replica of ``scene`` holds, before the safety factor.

    ``(N + 1) * PARTICLE_BYTES + M * (BOND_BYTES + P * PARAMETER_BYTES)
    + T * TRIANGLE_BYTES * (1 + feedback) + logged * LOGGED_BYTES + REPLICA_BYTES + W * WINDOW_BYTES``
    with P = 1 + 2 * slots parameters per bond (the windowed engine; 2 for the per-event
    engine), logged = 2 + the triangles and springs [output] logs and W the onsets per replica
    (left out with ``with_schedule=False``).
    """
    out = scene.output
    windows = windows_per_replica(scene) if with_schedule else 0.0
    if scene.integrator.engine == "windowed":
        parameters = 1 + 2 * slots(scene, windows, size.springs)
    else:
        parameters = 2.0
    logged = 2 + sum(n if picked == "all" else len(picked) if isinstance(picked, tuple) else 0
                     for picked, n in ((out.triangles, size.triangles), (out.springs, size.springs)))
    feedback = scene.pressure.feedback != "none"
    return ((size.vertices + 1) * PARTICLE_BYTES + size.springs * (BOND_BYTES + parameters * PARAMETER_BYTES)
            + size.triangles * TRIANGLE_BYTES * (2 if feedback else 1) + logged * LOGGED_BYTES + REPLICA_BYTES
            + windows * WINDOW_BYTES)


def run_bytes(scene: Scene, size: NetworkSize, replicas: float | None = None,
              with_schedule: bool = True) -> float:
    """Estimated peak memory of the run, bytes: FIXED_BYTES + SAFETY * R * :func:`replica_bytes`
    (R = ``replicas``, default ``run.replicas``)."""
    replicas = min(_HUGE, scene.run.replicas if replicas is None else replicas)
    return FIXED_BYTES + SAFETY * replicas * replica_bytes(scene, size, with_schedule)


def available_bytes() -> int:
    """Memory this machine can give a run: MemAvailable of /proc/meminfo, else the physical
    memory (``SC_PAGE_SIZE * SC_PHYS_PAGES``)."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def gib(n_bytes: float) -> str:
    """``n_bytes`` as GiB for a message: ``"4.2 GiB"``, ``"3.1e+04 GiB"``."""
    return f"{n_bytes / 2**30:.3g} GiB"


def mib(n_bytes: float) -> str:
    """``n_bytes`` as MiB for a message: ``"0.41 MiB"``."""
    return f"{n_bytes / 2**20:.3g} MiB"
