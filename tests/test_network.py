"""The shell network: the triangulated C60 of Fig. 1 / Fig. S1, icospheres, validation,
persistence and the neighbourhoods the paper uses (nn / nnn springs, neighbouring triangles)."""

import itertools

import numpy as np
import pytest

from openmm_shell.model.network import (
    BOND_5_6,
    BOND_6_6,
    NetworkError,
    ShellNetwork,
    enclosed_volume,
    fullerene,
    icosphere,
    triangle_area_vectors,
)

# Exact geometry of the triangulated C60 with bonds b56 (pentagon edge) and b66.
# A regular pentagon of side a has circumradius a / (2 sin 36 deg); the hexagon (equiangular,
# sides alternating b56, b66, D3 symmetry) has all corners at R^2 = (a^2 + b^2 + a b) / 3.
R_PENTAGON = BOND_5_6 / (2 * np.sin(np.pi / 5))
R_HEXAGON = np.sqrt((BOND_5_6**2 + BOND_6_6**2 + BOND_5_6 * BOND_6_6) / 3)


def isosceles_area(base: float, leg: float) -> float:
    return 0.5 * base * np.sqrt(leg**2 - base**2 / 4)


@pytest.fixture(scope="module")
def c60() -> ShellNetwork:
    return fullerene()


def classes(values: np.ndarray, decimals: int = 6) -> dict[float, int]:
    """Distinct values (rounded) -> how many times they occur."""
    keys, counts = np.unique(np.round(values, decimals), return_counts=True)
    return dict(zip(keys.tolist(), counts.tolist(), strict=True))


def degrees(network: ShellNetwork) -> np.ndarray:
    return np.bincount(network.springs.ravel(), minlength=network.n_vertices)


# --- the fullerene -------------------------------------------------------------------------
def test_fullerene_sizes(c60):
    assert (c60.n_vertices, c60.n_springs, c60.n_triangles) == (92, 270, 180)
    assert c60.positions.shape == (92, 3) and c60.triangles.shape == (180, 3) and c60.springs.shape == (270, 2)
    assert c60.n_vertices - c60.n_springs + c60.n_triangles == 2  # Euler characteristic of a sphere
    assert list(c60.vertex_kinds[:60]) == ["C60"] * 60
    assert list(c60.vertex_kinds[60:72]) == ["PEN"] * 12 and list(c60.vertex_kinds[72:]) == ["HEX"] * 20
    # Degrees: C60 atoms 3 bonds + 3 spokes, pentagon centres 5, hexagon centres 6.
    deg = degrees(c60)
    assert np.all(deg[:60] == 6) and np.all(deg[60:72] == 5) and np.all(deg[72:] == 6)


def test_fullerene_spring_classes(c60):
    rest = c60.rest_lengths
    np.testing.assert_array_equal(rest, np.linalg.norm(c60.positions[c60.springs[:, 0]]
                                                       - c60.positions[c60.springs[:, 1]], axis=1))
    expected = {  # rest length -> count (Fig. S1: four classes)
        R_PENTAGON: 60,  # pentagon spokes, ~1.2377
        BOND_6_6: 30,  # 6:6 bonds, 1.40
        R_HEXAGON: 120,  # hexagon spokes, ~1.4276
        BOND_5_6: 60,  # 5:6 bonds (pentagon edges), 1.455
    }
    assert R_PENTAGON == pytest.approx(1.2377, abs=1e-4) and R_HEXAGON == pytest.approx(1.4276, abs=1e-4)
    assert sum(expected.values()) == len(rest)
    for length, count in expected.items():
        members = np.abs(rest - length) < 1e-9
        assert members.sum() == count, (length, members.sum())
    assert len(classes(rest)) == 4
    # Which vertices each class joins: bonds join two C60 atoms, spokes one atom and one centre.
    kinds = c60.vertex_kinds[c60.springs]
    bonds = np.all(kinds == "C60", axis=1)
    assert bonds.sum() == 90
    is_56, is_66 = np.abs(rest[bonds] - BOND_5_6) < 1e-9, np.abs(rest[bonds] - BOND_6_6) < 1e-9
    assert np.all(is_56 ^ is_66) and is_56.sum() == 60
    pen = np.any(kinds == "PEN", axis=1)
    np.testing.assert_allclose(rest[pen], R_PENTAGON, rtol=1e-12)
    np.testing.assert_allclose(rest[np.any(kinds == "HEX", axis=1)], R_HEXAGON, rtol=1e-12)


def test_fullerene_triangle_classes(c60):
    x, tri = c60.positions, c60.triangles
    sides = np.stack([np.linalg.norm(x[tri[:, i]] - x[tri[:, (i + 1) % 3]], axis=1) for i in range(3)], axis=1)
    sides.sort(axis=1)
    # Every triangle is isosceles (two spokes of one polygon) and none is equilateral.
    isosceles = np.isclose(sides[:, 0], sides[:, 1], rtol=1e-12) | np.isclose(sides[:, 1], sides[:, 2], rtol=1e-12)
    assert np.all(isosceles)
    assert not np.any(np.isclose(sides[:, 0], sides[:, 2], rtol=1e-6))
    areas = np.linalg.norm(triangle_area_vectors(x, tri), axis=1)
    expected = [isosceles_area(BOND_5_6, R_PENTAGON), isosceles_area(BOND_5_6, R_HEXAGON),
                isosceles_area(BOND_6_6, R_HEXAGON)]
    for area in expected:
        assert np.sum(np.abs(areas - area) < 1e-9) == 60, area
    assert len(classes(areas)) == 3
    assert c60.total_area() == pytest.approx(60 * sum(expected), rel=1e-12)
    assert c60.total_area() == pytest.approx(149.579, abs=1e-3)  # (NOTES.md's "about 148.9" is loose)


def test_fullerene_is_centred_and_outward(c60):
    x, tri = c60.positions, c60.triangles
    np.testing.assert_allclose(x.mean(axis=0), 0.0, atol=1e-12)
    normals = np.cross(x[tri[:, 1]] - x[tri[:, 0]], x[tri[:, 2]] - x[tri[:, 0]])
    outward = np.einsum("ij,ij->i", normals, x[tri].mean(axis=1))
    assert np.all(outward > 0)
    assert enclosed_volume(x, tri) > 0
    # The triangle sides are exactly the springs.
    edges = {tuple(sorted((int(t[i]), int(t[(i + 1) % 3])))) for t in tri for i in range(3)}
    assert edges == {tuple(s) for s in c60.springs.tolist()}
    assert np.all(c60.springs[:, 0] < c60.springs[:, 1])
    # C60 atoms sit on one sphere (the truncated icosahedron is vertex-transitive).
    radii = np.linalg.norm(x[:60], axis=1)
    np.testing.assert_allclose(radii, radii[0], rtol=1e-12)


def test_fullerene_bond_lengths_are_parameters():
    net = fullerene(bond_5_6=1.45, bond_6_6=1.39)
    rest = net.rest_lengths
    assert np.sum(np.isclose(rest, 1.45, rtol=1e-12)) == 60 and np.sum(np.isclose(rest, 1.39, rtol=1e-12)) == 30
    with pytest.raises(NetworkError):
        fullerene(bond_5_6=0.0)


def test_network_arrays_are_read_only(c60):
    with pytest.raises(ValueError):
        c60.positions[0, 0] = 1.0
    with pytest.raises(ValueError):
        c60.rest_lengths[0] = 1.0


# --- icospheres ----------------------------------------------------------------------------
@pytest.mark.parametrize("s", [0, 1, 2, 3])
def test_icosphere_sizes(s):
    net = icosphere(s, radius=2.5)
    assert (net.n_vertices, net.n_springs, net.n_triangles) == (10 * 4**s + 2, 30 * 4**s, 20 * 4**s)
    np.testing.assert_allclose(np.linalg.norm(net.positions, axis=1), 2.5, rtol=1e-12)
    assert net.n_vertices - net.n_springs + net.n_triangles == 2
    deg = degrees(net)
    assert np.sum(deg == 5) == 12 and np.all((deg == 5) | (deg == 6))
    assert enclosed_volume(net.positions, net.triangles) < 4 / 3 * np.pi * 2.5**3


def test_icosphere_rejects_bad_arguments():
    for bad in (-1, 1.5):
        with pytest.raises(NetworkError):
            icosphere(bad)
    with pytest.raises(NetworkError):
        icosphere(1, radius=0.0)


# --- validation ----------------------------------------------------------------------------
def test_valid_network_is_accepted_from_its_arrays(c60):
    copy = ShellNetwork(c60.positions, c60.triangles, c60.springs, c60.rest_lengths)
    np.testing.assert_array_equal(copy.springs, c60.springs)


@pytest.mark.parametrize("corruption, message", [
    ("missing_triangle", "not closed"),
    ("flipped_triangle", "orientation"),
    ("duplicated_triangle", "orientation"),
    ("inward", "inward"),
    ("duplicate_spring", "listed twice"),
    ("missing_spring", "exactly the edges"),
    ("non_edge_spring", "exactly the edges"),
    ("repeated_vertex", "repeats a vertex"),
    ("bad_rest_length", "rest_lengths"),
    ("vertex_out_of_range", "out of range"),
    ("unused_vertex", "belong to no triangle"),
])
def test_corrupted_mesh_is_refused(c60, corruption, message):
    x, tri, springs = np.array(c60.positions), np.array(c60.triangles), np.array(c60.springs)
    rest = None
    if corruption == "missing_triangle":
        tri = tri[1:]
    elif corruption == "flipped_triangle":
        tri[7] = tri[7, ::-1]
    elif corruption == "duplicated_triangle":
        tri = np.vstack([tri, tri[3]])
    elif corruption == "inward":
        tri = tri[:, ::-1]
    elif corruption == "duplicate_spring":
        springs = np.vstack([springs, springs[10, ::-1]])
    elif corruption == "missing_spring":
        springs = springs[:-1]
    elif corruption == "non_edge_spring":
        adjacency = {tuple(s) for s in springs.tolist()}
        pair = next(p for p in itertools.combinations(range(92), 2) if p not in adjacency)
        springs[0] = pair
    elif corruption == "repeated_vertex":
        tri[0, 1] = tri[0, 0]
    elif corruption == "bad_rest_length":
        rest = np.array(c60.rest_lengths)
        rest[4] = -1.0
    elif corruption == "vertex_out_of_range":
        tri[0, 0] = 92
    elif corruption == "unused_vertex":
        x = np.vstack([x, [[10.0, 0.0, 0.0]]])
    with pytest.raises(NetworkError, match=message):
        ShellNetwork(x, tri, springs, rest)


@pytest.mark.parametrize("bad", [[0, 500], [-1, 5]])
def test_spring_index_out_of_range_is_refused(c60, bad):
    springs = np.array(c60.springs)
    springs[0] = bad
    with pytest.raises(NetworkError, match="out of range"):
        ShellNetwork(c60.positions, c60.triangles, springs)


def test_empty_mesh_is_refused(c60):
    with pytest.raises(NetworkError, match="no triangles"):
        ShellNetwork(c60.positions, np.zeros((0, 3), dtype=int))


def test_network_error_is_a_value_error():
    assert issubclass(NetworkError, ValueError)


# --- persistence ---------------------------------------------------------------------------
def test_save_load_round_trip(c60, tmp_path):
    path = tmp_path / "c60.npz"
    c60.save(path)
    loaded = ShellNetwork.load(path)
    for name in ("positions", "triangles", "springs", "rest_lengths", "vertex_kinds"):
        original, back = getattr(c60, name), getattr(loaded, name)
        assert back.dtype == original.dtype, name
        np.testing.assert_array_equal(back, original, err_msg=name)


def test_load_minimal_and_incomplete_npz(c60, tmp_path):
    np.savez(tmp_path / "minimal.npz", positions=c60.positions, triangles=c60.triangles)
    loaded = ShellNetwork.load(tmp_path / "minimal.npz")
    np.testing.assert_array_equal(loaded.springs, c60.springs)
    np.testing.assert_array_equal(loaded.rest_lengths, c60.rest_lengths)
    np.savez(tmp_path / "broken.npz", positions=c60.positions)
    with pytest.raises(NetworkError, match="triangles"):
        ShellNetwork.load(tmp_path / "broken.npz")


# --- neighbourhoods ------------------------------------------------------------------------
def brute_nn(springs: np.ndarray, s: int) -> set[int]:
    ends = set(springs[s].tolist())
    return {j for j in range(len(springs)) if j != s and ends & set(springs[j].tolist())}


def brute_nnn(springs: np.ndarray, s: int) -> set[int]:
    ends = set(springs[s].tolist())
    nn = brute_nn(springs, s)
    far = {v for j in nn for v in springs[j].tolist()} - ends
    return {j for j in range(len(springs))
            if j != s and j not in nn and far & set(springs[j].tolist()) and not ends & set(springs[j].tolist())}


def test_spring_neighbors_of_a_c60_bond(c60):
    kinds = c60.vertex_kinds[c60.springs]
    bonds = np.flatnonzero(np.all(kinds == "C60", axis=1))
    for s in bonds:
        nn = c60.spring_neighbors(int(s))
        assert len(nn) == 10  # both ends have degree 6: 5 + 5 other springs
        assert s not in nn
        assert nn.dtype == np.int64 and np.all(np.diff(nn) > 0)
        assert set(nn.tolist()) == brute_nn(c60.springs, int(s))
        nnn = c60.spring_next_neighbors(int(s))
        assert set(nnn.tolist()) == brute_nnn(c60.springs, int(s))
        assert not set(nnn.tolist()) & set(nn.tolist())
        is_66 = abs(c60.rest_lengths[s] - BOND_6_6) < 1e-9
        assert len(nnn) == (28 if is_66 else 29)  # brute-force counts, pinned


def test_spring_neighbors_brute_force_on_icosphere():
    net = icosphere(1)
    deg = degrees(net)
    for s in range(net.n_springs):
        a, b = net.springs[s]
        nn = net.spring_neighbors(s)
        assert set(nn.tolist()) == brute_nn(net.springs, s)
        assert len(nn) == deg[a] + deg[b] - 2
        nnn = net.spring_next_neighbors(s)
        assert set(nnn.tolist()) == brute_nnn(net.springs, s)
        assert np.all(np.diff(nnn) > 0)
        assert len(nnn) > 0


def test_spring_neighbors_brute_force_on_fullerene(c60):
    for s in range(0, c60.n_springs, 7):
        assert set(c60.spring_neighbors(s).tolist()) == brute_nn(c60.springs, s)
        assert set(c60.spring_next_neighbors(s).tolist()) == brute_nnn(c60.springs, s)


@pytest.mark.parametrize("make", [fullerene, lambda: icosphere(2)])
def test_triangle_neighbors(make):
    net = make()
    tri = net.triangles
    deg = degrees(net)
    vertex_sets = [set(t.tolist()) for t in tri]
    for i, own in enumerate(vertex_sets):
        shared = np.array([len(own & other) for other in vertex_sets])
        side = net.triangle_side_neighbors(i)
        assert len(side) == 3
        np.testing.assert_array_equal(side, np.flatnonzero(shared == 2))
        vertex = net.triangle_vertex_neighbors(i)
        np.testing.assert_array_equal(vertex, np.flatnonzero(shared == 1))
        # Around each corner v lie deg(v) triangles: this one, its two side neighbours there, and
        # deg(v) - 3 that share only v.
        assert len(vertex) == deg[tri[i]].sum() - 9
        assert i not in side and i not in vertex


def test_triangle_centroid_distances(c60):
    d = c60.triangle_centroid_distances(0)
    centroids = c60.positions[c60.triangles].mean(axis=1)
    assert d.shape == (180,) and d[0] == 0.0
    np.testing.assert_allclose(d, np.linalg.norm(centroids - centroids[0], axis=1), rtol=1e-14)
    scaled = c60.triangle_centroid_distances(0, 2.0 * c60.positions)
    np.testing.assert_allclose(scaled, 2.0 * d, rtol=1e-14)
