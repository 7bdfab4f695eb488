"""VTU time series for ParaView and OVITO: a run's frames read back through meshio hold the DCD's
positions, each triangle's area and each spring's length and rest length (Reference platform)."""

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from openmm_shell.cli import main
from openmm_shell.model.network import spring_lengths, triangle_areas
from openmm_shell.run.export import dcd_positions, export_run
from openmm_shell.run.scenes import load_scene, scene_network
from openmm_shell.run.trajectory import DCDWriter


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "voronoi", "--out", str(out), "--quiet", "--platform", "Reference", "--set",
                 "network.cells=40", "--set", "run.equilibrate=1.0", "--set", "run.duration=2.0", "--set",
                 "output.trajectory_interval=0.5"]) == 0
    return out


def test_export_round_trip(run_dir):
    pvd = export_run(run_dir)
    network = scene_network(load_scene(run_dir / "scene.toml"))
    frames = dcd_positions(run_dir / "trajectory.dcd", network.n_vertices)
    assert frames.shape == (4, 116, 3)
    entries = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    assert [float(e.get("timestep")) for e in entries] == [0.5, 1.0, 1.5, 2.0]
    for k, entry in enumerate(entries):
        mesh = meshio.read(run_dir / entry.get("file"))
        np.testing.assert_allclose(mesh.points, frames[k], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(mesh.cells_dict["triangle"], network.triangles)
        np.testing.assert_array_equal(mesh.cells_dict["line"], network.springs)
        np.testing.assert_allclose(mesh.cell_data["area"][0], triangle_areas(frames[k], network.triangles), rtol=1e-12)
        np.testing.assert_allclose(mesh.cell_data["length"][1], spring_lengths(frames[k], network.springs),
                                   rtol=1e-12)
        assert np.isnan(mesh.cell_data["area"][1]).all() and np.isnan(mesh.cell_data["length"][0]).all()
    ground = meshio.read(run_dir / "network.vtu")
    np.testing.assert_allclose(ground.cell_data["rest_length"][1], network.rest_lengths, rtol=1e-15)
    # the last frame is the run's final area (area.csv, float32 positions: 1e-5)
    final_area = float((run_dir / "area.csv").read_text().splitlines()[-1].split(",")[1])
    assert meshio.read(run_dir / entries[-1].get("file")).cell_data["area"][0].sum() == pytest.approx(final_area,
                                                                                                       rel=1e-5)
    assert not list(run_dir.glob("**/*.tmp*"))


def test_export_every_and_refusals(run_dir, tmp_path, capsys):
    assert main(["export", str(run_dir), "--every", "3"]) == 0
    entries = ET.parse(run_dir / "trajectory.pvd").getroot().find("Collection").findall("DataSet")
    assert [e.get("file") for e in entries] == ["frames/frame_000000.vtu", "frames/frame_000003.vtu"]
    assert main(["export", str(tmp_path)]) == 2
    assert "no scene.toml" in capsys.readouterr().err
    (tmp_path / "scene.toml").write_text((run_dir / "scene.toml").read_text())
    assert main(["export", str(tmp_path)]) == 2
    assert "no trajectory.dcd" in capsys.readouterr().err


def export_copy(run_dir, tmp_path):
    """A copy of the run directory without its export (a fresh one for each attack)."""
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(run_dir, out, ignore=shutil.ignore_patterns("frames", "*.pvd", "network.vtu"))
    return out


@pytest.mark.parametrize("size", [0, 3, 100, DCDWriter._HEADER - 1])
def test_truncated_dcd_refused_in_one_line(run_dir, tmp_path, capsys, size):
    """A DCD cut inside its header (a disk that filled while creating it): one stderr line that says
    it is truncated (not a wrong atom count), exit 2, nothing on stdout."""
    out = export_copy(run_dir, tmp_path)
    with open(out / "trajectory.dcd", "r+b") as handle:
        handle.truncate(size)
    assert main(["export", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1 and "Traceback" not in captured.err
    assert "trajectory.dcd is truncated" in lines[0] and f"{size} bytes" in lines[0] and "atom" not in lines[0]


def test_failed_export_leaves_no_temporary_frame(run_dir, tmp_path, capsys, monkeypatch):
    """The disk fills while the third frame is written (part of it reaches the disk): exit 1, one
    stderr line naming the error, and the documented frames/frame_*.vtu glob finds only whole frames
    (no temporary file left anywhere)."""
    out = export_copy(run_dir, tmp_path)
    real_write, calls = meshio.write, []

    def filling(path, mesh, **kwargs):
        calls.append(path)
        if len(calls) == 4:  # network.vtu, then frames 0 and 1
            with open(path, "wb") as handle:
                handle.write(b"<?xml")
            raise OSError(28, "No space left on device")
        real_write(path, mesh, **kwargs)

    monkeypatch.setattr(meshio, "write", filling)
    assert main(["export", str(out)]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "No space left on device" in lines[0], lines
    frames = sorted(p.name for p in out.glob("frames/frame_*.vtu"))
    assert frames == ["frame_000000.vtu", "frame_000001.vtu"]
    for name in frames:
        assert meshio.read(out / "frames" / name).points.shape == (116, 3)
    assert not [p for p in out.rglob("*") if "tmp" in p.name]


def exported_times(pvd) -> list[float]:
    return [float(e.get("timestep")) for e in ET.parse(pvd).getroot().find("Collection").findall("DataSet")]


def test_frame_times_start_at_zero_with_a_frame_at_t0(tmp_path):
    """With output.trajectory_t0 the DCD's first frame is the state at t = 0: the PVD labels it 0 and
    the last one the run's duration (they were 0.5 and duration + interval), as the DCD header does."""
    from openmm_shell.run.trajectory import dcd_times

    out = tmp_path / "t0"
    assert main(["run", "pressure-step", "--out", str(out), "--quiet", "--platform", "Reference", "--set",
                 "run.equilibrate=0.0", "--set", "run.duration=2.0", "--set", "output.trajectory_interval=0.5",
                 "--set", "output.trajectory_t0=true"]) == 0
    assert exported_times(export_run(out)) == [0.0, 0.5, 1.0, 1.5, 2.0]
    np.testing.assert_allclose(dcd_times(out / "trajectory.dcd"), [0.0, 0.5, 1.0, 1.5, 2.0], rtol=1e-6)
    first = meshio.read(out / "frames" / "frame_000000.vtu").points
    np.testing.assert_allclose(first, dcd_positions(out / "trajectory.dcd", 92)[0], rtol=0, atol=1e-12)


def set_frame_count(path, count: int) -> None:
    """Write ``count`` into a DCD header's frame count (bytes 8-12, as DCDWriter keeps it)."""
    import struct

    with open(path, "r+b") as handle:
        handle.seek(8)
        handle.write(struct.pack("<i", count))


@pytest.mark.parametrize(("count", "keep", "message"), [
    (6, 4, "its header counts 6 frames but the file holds 4 whole ones"),
    (4, 2, "its header counts 4 frames but the file holds 2 whole ones"),
    (0, 0, "its header counts 0 frames (the file holds 0 whole ones"),
    (-3, 4, "its header counts -3 frames (the file holds 4 whole ones"),
])
def test_a_dcd_that_counts_frames_it_does_not_hold_is_refused(run_dir, tmp_path, capsys, count, keep, message):
    """A header that counts more frames than the file holds (a copy cut short), or none (a header and
    no frame), is refused in one line naming the file and both counts, exit 2, nothing written
    (these were exported with exit 0: the frames the file held, or an empty series)."""
    out = export_copy(run_dir, tmp_path)
    dcd = out / "trajectory.dcd"
    with open(dcd, "r+b") as handle:
        handle.truncate(DCDWriter.file_bytes(116, keep))
    set_frame_count(dcd, count)
    assert main(["export", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == f"openmm-shell export: error: {dcd}: {message}" + (
        "; a run stopped before its first frame, or killed while writing it): no frames to export\n" if count < 1
        else " (cut short after it was written, e.g. a copy that did not finish): nothing exported\n")
    assert not (out / "trajectory.pvd").exists() and not (out / "frames").exists()


def test_a_torn_frame_after_the_counted_ones_is_left_out(run_dir, tmp_path):
    """Bytes of a frame that a kill cut short after the counted frames (the writer raises the count
    after each whole frame) are not a frame: the counted frames are exported."""
    out = export_copy(run_dir, tmp_path)
    with open(out / "trajectory.dcd", "ab") as handle:
        handle.write(b"\0" * 100)
    assert exported_times(export_run(out)) == [0.5, 1.0, 1.5, 2.0]


def test_a_sparser_export_removes_the_stale_frames_of_an_earlier_one(run_dir, tmp_path):
    """--every 2 after a full export: frames/frame_*.vtu holds the two frames it wrote, not the four
    of the first export (a viewer's file sequence picked up the stale ones); files the export does
    not name so are left alone."""
    out = export_copy(run_dir, tmp_path)
    assert main(["export", str(out)]) == 0
    assert sorted(p.name for p in out.glob("frames/frame_*.vtu")) == [f"frame_{k:06d}.vtu" for k in range(4)]
    others = ["notes.txt", "frame_1.vtu", "frame_000001.vtu.bak", "frame_000001.vtk"]
    for name in others:
        (out / "frames" / name).write_text("mine")
    assert main(["export", str(out), "--every", "2"]) == 0
    assert sorted(p.name for p in out.glob("frames/frame_*.vtu")) == ["frame_000000.vtu", "frame_000002.vtu",
                                                                       "frame_1.vtu"]
    assert exported_times(out / "trajectory.pvd") == [0.5, 1.5]
    assert all((out / "frames" / name).read_text() == "mine" for name in others)


@pytest.mark.parametrize(("argv", "message"), [
    (["--every", "0"], "--every = 0: must be an integer in [1, 1e9]"),
    (["--every", "1e3"], "--every = 1e3: must be an integer in [1, 1e9]"),
    (["--every", "99999999999"], "--every = 99999999999: must be an integer in [1, 1e9]"),
])
def test_every_out_of_its_limits_is_refused_in_one_line(run_dir, capsys, argv, message):
    with pytest.raises(SystemExit) as exit_:
        main(["export", str(run_dir), *argv])
    assert exit_.value.code == 2 and capsys.readouterr().err == f"openmm-shell export: error: {message}\n"
