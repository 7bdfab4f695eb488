"""Shells from mesh files (meshio): round trips through every format, scale, outward
orientation, and the one-line refusal of each kind of bad mesh, naming the face or edge."""

import meshio
import numpy as np
import pytest

from openmm_shell.model.meshes import read_mesh, write_mesh
from openmm_shell.model.network import NetworkError, icosphere
from openmm_shell.run.scenes import load_scene, scene_network
from openmm_shell.run.schema import SceneError

EXACT_FORMATS = ("ply", "obj", "off", "vtk", "vtu", "msh")


@pytest.fixture(scope="module")
def sphere():
    return icosphere(2, radius=3.0)


@pytest.mark.parametrize("ext", EXACT_FORMATS)
def test_round_trip_keeps_the_network(tmp_path, sphere, ext):
    path = tmp_path / f"shell.{ext}"
    write_mesh(sphere, path)
    back = read_mesh(path)
    np.testing.assert_allclose(back.positions, sphere.positions, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(back.triangles, sphere.triangles)
    np.testing.assert_array_equal(back.springs, sphere.springs)
    np.testing.assert_allclose(back.rest_lengths, sphere.rest_lengths, rtol=0, atol=1e-12)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # meshio's binary-STL size test
def test_stl_round_trip_keeps_the_geometry(tmp_path, sphere):
    """STL stores each facet's corners (float32): meshio merges them back into 162 points, in
    another order, so lengths and areas are compared."""
    path = tmp_path / "shell.stl"
    write_mesh(sphere, path)
    back = read_mesh(path)
    assert (back.n_vertices, back.n_springs, back.n_triangles) == (162, 480, 320)
    np.testing.assert_allclose(np.sort(back.rest_lengths), np.sort(sphere.rest_lengths), rtol=1e-6)
    assert back.total_area() == pytest.approx(sphere.total_area(), rel=1e-6)


def test_scale_and_outward_orientation(tmp_path, sphere):
    """Rest lengths are the file's times scale; an inward-oriented surface is turned outward."""
    path = tmp_path / "inward.ply"
    meshio.write(path, meshio.Mesh(sphere.positions, [("triangle", sphere.triangles[:, ::-1].astype(np.int32))]))
    back = read_mesh(path, scale=2.5)
    np.testing.assert_allclose(back.rest_lengths, 2.5 * sphere.rest_lengths, rtol=1e-14)
    np.testing.assert_array_equal(back.triangles, sphere.triangles[:, ::-1][:, ::-1])
    assert back.total_area() == pytest.approx(2.5**2 * sphere.total_area(), rel=1e-12)


def test_unused_points_and_line_cells_are_dropped(tmp_path, sphere):
    points = np.concatenate([[[9.0, 9.0, 9.0]], sphere.positions])
    cells = [("line", np.array([[0, 1]])), ("triangle", sphere.triangles + 1)]
    meshio.write(tmp_path / "extra.vtu", meshio.Mesh(points, cells))
    back = read_mesh(tmp_path / "extra.vtu")
    np.testing.assert_allclose(back.positions, sphere.positions, atol=1e-12)


def _octahedron():
    points = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    faces = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return points, faces


def _torus(n: int = 8, m: int = 6):
    u, v = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    phi, theta = 2 * np.pi * u.ravel() / n, 2 * np.pi * v.ravel() / m
    points = np.column_stack([(3 + np.cos(theta)) * np.cos(phi), (3 + np.cos(theta)) * np.sin(phi), np.sin(theta)])
    idx = lambda i, j: (i % n) * m + (j % m)  # noqa: E731
    faces = [f for i in range(n) for j in range(m)
             for f in ((idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)), (idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)))]
    return points, np.array(faces)


def _bad_meshes():
    p, f = _octahedron()
    flat = p.copy()
    flat[4] = [0.5, 0.5, 0.0]  # on the segment from +x to +y: face 0 has zero area
    bowtie_p = np.concatenate([p, p[:5] + [0, 0, 2]])  # a second octahedron on top, its -z vertex = vertex 4
    upper = f + 6
    upper[upper == 11] = 4
    bowtie_f = np.concatenate([f, upper])
    return {
        "open": (p, f[1:], r"the surface is open: edge \(0, 2\) belongs to face 3 only"),
        "non-manifold edge": (np.concatenate([p, [[0.3, 0.3, 2.0], [0.6, 0.6, -2.0]]]),
                              np.concatenate([f, [[0, 2, 6], [2, 0, 7]]]),
                              r"non-manifold edge \(0, 2\): shared by faces 0, 4, 8, 9"),
        "inconsistent": (p, np.concatenate([f[:1, ::-1], f[1:]]),
                         r"inconsistent orientation: faces 0 and 4 run along edge \(0, 2\) the same way"),
        "duplicated face": (p, np.concatenate([f, f[[3]][:, [1, 2, 0]]]),
                            r"faces 3 and 8 are the same triangle \(a duplicated face\)"),
        "duplicated vertex": (np.concatenate([p, p[[4]]]),
                              np.where(f == 4, np.where(np.arange(8)[:, None] < 2, 6, 4), f),
                              r"points 4 and 6 coincide \(a duplicated vertex\)"),
        "zero area": (flat, f, r"face 0 \(0, 2, 4\) is degenerate: zero area"),
        "repeated vertex": (p, np.concatenate([f, [[0, 0, 1]]]),
                            r"face 8 \(0, 0, 1\) is degenerate: it repeats a vertex"),
        "non-manifold vertex": (bowtie_p, bowtie_f, r"vertex 4 is not a manifold vertex \(its triangles form 2 fans\)"),
        "torus": (*_torus(), r"Euler characteristic is 0 \(genus 1\): a shell needs 2"),
    }


@pytest.mark.parametrize("case", list(_bad_meshes()))
def test_each_bad_mesh_is_refused_in_one_line_naming_the_fault(tmp_path, case):
    points, faces, message = _bad_meshes()[case]
    path = tmp_path / "bad.vtu"
    meshio.write(path, meshio.Mesh(points, [("triangle", faces)]))
    with pytest.raises(NetworkError, match=message) as info:
        read_mesh(path)
    assert "\n" not in str(info.value) and str(info.value).startswith(str(path))


def test_files_that_hold_no_shell_are_refused(tmp_path):
    p, f = _octahedron()
    meshio.write(tmp_path / "quads.vtu", meshio.Mesh(p, [("quad", np.array([[0, 2, 1, 3]]))]))
    with pytest.raises(NetworkError, match="holds quad faces; only triangles make a shell"):
        read_mesh(tmp_path / "quads.vtu")
    meshio.write(tmp_path / "lines.vtu", meshio.Mesh(p, [("line", np.array([[0, 1]]))]))
    with pytest.raises(NetworkError, match="holds no triangles"):
        read_mesh(tmp_path / "lines.vtu")
    (tmp_path / "junk.ply").write_text("not a mesh\n")
    with pytest.raises(NetworkError, match="cannot read as a mesh"):
        read_mesh(tmp_path / "junk.ply")
    with pytest.raises(NetworkError, match="scale must be positive"):
        read_mesh(tmp_path / "junk.ply", scale=0.0)


def test_scene_reads_a_mesh_file_and_names_network_path(tmp_path, sphere):
    """kind = "file" takes a mesh by its extension (with scale), the built-in scene its shipped
    ellipsoid; a bad mesh is refused naming network.path and the face."""
    write_mesh(sphere, tmp_path / "shell.obj")
    scene = load_scene({"network": {"kind": "file", "path": str(tmp_path / "shell.obj"), "scale": 2.0}})
    np.testing.assert_allclose(scene_network(scene).rest_lengths, 2 * sphere.rest_lengths, rtol=1e-12)
    builtin = scene_network(load_scene("file"))
    assert (builtin.n_vertices, builtin.n_springs, builtin.n_triangles) == (162, 480, 320)
    points, faces, _ = _bad_meshes()["open"]
    meshio.write(tmp_path / "open.ply", meshio.Mesh(points, [("triangle", faces.astype(np.int32))]))
    with pytest.raises(SceneError, match=r"^network.path: not a valid shell network: .*open.ply: the surface is open"):
        load_scene({"network": {"kind": "file", "path": str(tmp_path / "open.ply")}})


def test_a_vtu_that_declares_a_huge_mesh_is_refused_from_its_header(tmp_path, sphere, capsys):
    """A small compressed VTU whose header declares 10^9 points is refused by the memory check
    from the header (its data is never decompressed): one line naming network.path and the size,
    and the process does not grow (a read would allocate gigabytes)."""
    import resource

    path = tmp_path / "bomb.vtu"
    meshio.write(path, meshio.Mesh(sphere.positions, [("triangle", sphere.triangles.astype(np.int32))]),
                 compression="zlib")
    text = path.read_text()
    path.write_text(text.replace(f'NumberOfPoints="{sphere.n_vertices}"', 'NumberOfPoints="1000000000"')
                    .replace(f'NumberOfCells="{sphere.n_triangles}"', 'NumberOfCells="2000000000"'))
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(SceneError) as info:
        load_scene({"network": {"kind": "file", "path": str(path)}})
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert str(info.value).startswith("network.path = ") and "a network of 1e+09 vertices and 3e+09 springs" in str(
        info.value)
    assert grown_kib < 200 * 1024
    assert capsys.readouterr().out == ""


def test_meshio_prints_nothing_its_error_is_in_the_one_line(tmp_path, capsys):
    """meshio prints its readers' errors (stdout) and warnings (stderr): they become the detail of
    the one-line refusal, nothing else is printed."""
    for name, text in (("junk.vtu", "<VTKFile type='UnstructuredGrid'><Bad/></VTKFile>"),
                       ("junk.vtk", "# vtk DataFile Version 4.2\nnothing\n"), ("junk.ply", "ply\nbroken\n")):
        (tmp_path / name).write_text(text)
        with pytest.raises(NetworkError) as info:
            read_mesh(tmp_path / name)
        assert "cannot read as a mesh" in str(info.value) and "\n" not in str(info.value)
        printed = capsys.readouterr()
        assert printed.out == "" and printed.err == ""


def test_a_mesh_file_is_read_once_while_it_is_unchanged(tmp_path, sphere, monkeypatch):
    """Validating a scene and building its network read the file once; an edited file is read again."""
    calls = []
    real = meshio.read
    monkeypatch.setattr(meshio, "read", lambda p, *a, **k: calls.append(p) or real(p, *a, **k))
    path = tmp_path / "shell.obj"
    write_mesh(sphere, path)
    scene = load_scene({"network": {"kind": "file", "path": str(path)}})
    assert scene_network(scene).n_vertices == sphere.n_vertices and len(calls) == 1
    write_mesh(icosphere(1), path)
    assert scene_network(scene).n_vertices == 42 and len(calls) == 2


def test_errors_say_their_indices_are_0_based_and_how_to_find_them_in_an_obj(tmp_path):
    """An OBJ counts from 1: the message says its indices are 0-based and to add 1; the face and
    edge it names, plus one, are the OBJ's face line and point numbers."""
    points, faces, _ = _bad_meshes()["open"]
    meshio.write(tmp_path / "open.obj", meshio.Mesh(points, [("triangle", faces)]))
    with pytest.raises(NetworkError, match=r"edge \(0, 2\) belongs to face 3 only \(0-based indices; add 1 for the "
                                           r"numbers in the \.obj file, which counts from 1\)$"):
        read_mesh(tmp_path / "open.obj")
    obj_faces = [line.split()[1:] for line in (tmp_path / "open.obj").read_text().splitlines()
                 if line.startswith("f ")]
    numbers = {int(v.split("/")[0]) for v in obj_faces[3]}  # face 3 (0-based) is the 4th f line
    assert {0 + 1, 2 + 1} <= numbers
    extra = np.vstack([points, [[9.0, 9.0, 9.0]]])  # a point no face uses: the numbers skip it
    meshio.write(tmp_path / "open.vtu", meshio.Mesh(extra, [("triangle", faces)]))
    with pytest.raises(NetworkError, match=r"\(0-based indices, points counted among those the faces use\)$"):
        read_mesh(tmp_path / "open.vtu")
