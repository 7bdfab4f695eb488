"""Trajectories: topology.pdb + trajectory.dcd of a run read by mdtraj (frames, bonds, residue
names, coordinates), the simulated time of each frame in MDAnalysis and mdtraj, the frame at t = 0
(output.trajectory_t0), and DCDWriter's truncation on resume (Reference platform)."""

from __future__ import annotations

import struct
from collections import Counter

import mdtraj
import numpy as np
import pytest

from openmm_shell.model.network import fullerene, spring_lengths, triangle_areas
from openmm_shell.run.runner import Run
from openmm_shell.run.scenes import SceneError, load_scene
from openmm_shell.run.trajectory import DCDWriter, dcd_times, load_trajectory, write_topology_pdb

NETWORK = fullerene()
#: 5 time units with a frame and a row every 0.5: 10 frames (none at t = 0), 11 rows.
SCENE = ["integrator.platform=\"Reference\"", "run.equilibrate=10.0", "run.duration=5.0", "output.interval=0.5",
         "output.trajectory_interval=0.5", "output.springs=\"all\""]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(run directory, final positions (92, 3) nm from the Context, area.csv) of single-tr1."""
    out = tmp_path_factory.mktemp("trajectory")
    shell_run = Run.start(load_scene("single-tr1", SCENE), out, progress=False)
    shell_run.run()
    state = shell_run.engine.context.getState(getPositions=True)
    final = np.array(state.getPositions(asNumpy=True)._value)
    return out, final, np.genfromtxt(out / "area.csv", delimiter=",", names=True)


def test_frames_topology_and_coordinates(run):
    out, final, area = run
    trajectory = mdtraj.load(str(out / "trajectory.dcd"), top=str(out / "topology.pdb"))
    assert trajectory.n_frames == 10 and trajectory.n_atoms == NETWORK.n_vertices
    top = trajectory.topology
    bonds = {tuple(sorted((a.index, b.index))) for a, b in top.bonds}
    assert top.n_bonds == 270 and bonds == {tuple(s) for s in NETWORK.springs.tolist()}
    assert Counter(r.name for r in top.residues) == {"C60": 60, "HEX": 20, "PEN": 12}
    assert [r.name for r in top.residues] == [str(k) for k in NETWORK.vertex_kinds]
    # the last frame is the final state (float32 Angstrom in the file, nm from mdtraj)
    scale = np.abs(final).max()
    assert np.max(np.abs(trajectory.xyz[-1] - final)) < 1e-6 * scale
    # every frame is the configuration of the area.csv row at its time (rows 1..10: t = 0.5, ..., 5)
    frames = trajectory.xyz.astype(np.float64)
    areas = np.array([triangle_areas(x, NETWORK.triangles).sum() for x in frames])
    np.testing.assert_allclose(areas, area["area"][1:], rtol=1e-6)
    lengths = spring_lengths(frames, NETWORK.springs)
    logged = np.column_stack([area[f"l_{j}"] for j in range(NETWORK.n_springs)])[1:]
    np.testing.assert_allclose(lengths, logged, rtol=1e-5)
    assert not np.allclose(frames[0], frames[-1], atol=1e-3)  # the shell moved: the frames differ


def test_topology_pdb_holds_the_start(run):
    """topology.pdb holds the configuration at t = 0 (PDB: 0.001 Angstrom = 1e-4 nm)."""
    out, _, area = run
    start = mdtraj.load(str(out / "topology.pdb"))
    assert start.n_frames == 1
    lengths = spring_lengths(start.xyz[0].astype(np.float64), NETWORK.springs)
    logged = np.array([area[f"l_{j}"][0] for j in range(NETWORK.n_springs)])
    np.testing.assert_allclose(lengths, logged, rtol=0, atol=3e-4)
    assert triangle_areas(start.xyz[0].astype(np.float64), NETWORK.triangles).sum() == pytest.approx(
        area["area"][0], rel=1e-4)


def frame_count(path) -> int:
    """The frame count in a DCD header."""
    with open(path, "rb") as handle:
        handle.seek(8)
        return struct.unpack("<i", handle.read(4))[0]


def test_dcd_resume_truncates_to_the_given_frames(tmp_path):
    rng = np.random.default_rng(0)
    written = [NETWORK.positions + rng.normal(scale=0.1, size=NETWORK.positions.shape) for _ in range(5)]
    path, pdb = tmp_path / "t.dcd", tmp_path / "t.pdb"
    write_topology_pdb(NETWORK, NETWORK.positions, pdb)
    with DCDWriter(path, NETWORK.n_vertices, 0.01, 10) as writer:
        for x in written:
            writer.write(x)
    full_size = path.stat().st_size
    np.testing.assert_allclose(mdtraj.load(str(path), top=str(pdb)).xyz, np.array(written), rtol=1e-6, atol=1e-6)

    DCDWriter(path, NETWORK.n_vertices, 0.01, 10, resume_frames=3).close()
    kept = mdtraj.load(str(path), top=str(pdb))
    assert kept.n_frames == 3 and frame_count(path) == 3
    np.testing.assert_allclose(kept.xyz, np.array(written[:3]), rtol=1e-6, atol=1e-6)

    more = [NETWORK.positions * 1.5, NETWORK.positions * 2.0]
    with DCDWriter(path, NETWORK.n_vertices, 0.01, 10, resume_frames=3) as writer:
        for x in more:
            writer.write(x)
    resumed = mdtraj.load(str(path), top=str(pdb))
    assert resumed.n_frames == 5 and frame_count(path) == 5 and path.stat().st_size == full_size
    np.testing.assert_allclose(resumed.xyz, np.array(written[:3] + more), rtol=1e-6, atol=1e-6)


def test_frame_times_in_mdanalysis_and_mdtraj(run):
    """The header's ISTART, NSAVC and DELTA give frame k the time 0.5 (k + 1): MDAnalysis reads
    them itself, mdtraj through load_trajectory; both match area.csv's times of the same rows."""
    out, _, area = run
    expected = area["time"][1:]
    np.testing.assert_allclose(expected, 0.5 * np.arange(1, 11), rtol=1e-12)
    np.testing.assert_allclose(dcd_times(out / "trajectory.dcd"), expected, rtol=1e-7)
    loaded = load_trajectory(out)
    np.testing.assert_allclose(loaded.time, expected, rtol=1e-7)
    assert loaded.n_frames == 10
    mda = pytest.importorskip("MDAnalysis", reason="MDAnalysis not installed (the docs extra)")
    universe = mda.Universe(str(out / "topology.pdb"), str(out / "trajectory.dcd"))
    np.testing.assert_allclose([ts.time for ts in universe.trajectory], expected, rtol=1e-7)
    assert universe.trajectory.dt == pytest.approx(0.5, rel=1e-7)
    np.testing.assert_allclose(universe.trajectory[-1].positions / 10.0, loaded.xyz[-1], atol=1e-6)


def test_trajectory_t0_adds_the_start_as_first_frame(tmp_path):
    """output.trajectory_t0 = true: 11 frames at t = 0, 0.5, ..., 5; the first is the t = 0 state of
    area.csv's first row, and both readers give it t = 0. A non-boolean is refused naming the key."""
    out = tmp_path / "t0"
    Run.start(load_scene("single-tr1", [*SCENE, "output.trajectory_t0=true"]), out, progress=False).run()
    area = np.genfromtxt(out / "area.csv", delimiter=",", names=True)
    loaded = load_trajectory(out)
    assert loaded.n_frames == 11
    np.testing.assert_allclose(loaded.time, area["time"], rtol=1e-7, atol=1e-12)
    assert loaded.time[0] == 0.0
    areas = [triangle_areas(x, NETWORK.triangles).sum() for x in loaded.xyz.astype(np.float64)]
    np.testing.assert_allclose(areas, area["area"], rtol=1e-6)
    mda = pytest.importorskip("MDAnalysis", reason="MDAnalysis not installed (the docs extra)")
    universe = mda.Universe(str(out / "topology.pdb"), str(out / "trajectory.dcd"))
    np.testing.assert_allclose([ts.time for ts in universe.trajectory], area["time"], rtol=1e-7, atol=1e-12)


def test_trajectory_t0_must_be_a_boolean():
    with pytest.raises(SceneError, match=r"output\.trajectory_t0 must be bool"):
        load_scene("single-tr1", ["output.trajectory_t0=1"])
