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
