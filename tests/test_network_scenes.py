"""[network] kinds in scenes: fullerene | icosphere | voronoi | file, the keys each reads, a
one-line refusal naming each bad key, a built-in scene per kind, and a short run of the Voronoi
scene on the Reference platform."""

import json
import tomllib

import numpy as np
import pytest

from openmm_shell.cli import main
from openmm_shell.model.voronoi import voronoi_shell
from openmm_shell.run import resources
from openmm_shell.run.scenes import builtin_scenes, dump_scene, load_scene, scene_network
from openmm_shell.run.schema import NETWORK_KINDS, SceneError

#: Built-in scene of each kind -> (vertices, springs, triangles).
BUILTIN = {"periodic": (92, 270, 180), "icosphere": (642, 1920, 1280), "voronoi": (596, 1782, 1188),
           "file": (162, 480, 320)}


@pytest.mark.parametrize("name", list(BUILTIN))
def test_each_kind_has_a_builtin_scene(name):
    assert name in builtin_scenes()
    scene = load_scene(name)
    net = scene_network(scene)
    assert (net.n_vertices, net.n_springs, net.n_triangles) == BUILTIN[name]
    assert net.n_vertices - net.n_springs + net.n_triangles == 2
    size = resources.network_size(scene.network)
    assert (size.vertices, size.springs, size.triangles) == BUILTIN[name]
    assert load_scene(tomllib.loads(dump_scene(scene))) == scene
    assert {load_scene(n).network.kind for n in BUILTIN} == set(NETWORK_KINDS)


def test_matched_builtin_scenes_keep_the_mean_rest_length():
    """The icosphere and Voronoi scenes are matched to the fullerene's mean rest length (1.388)."""
    for name in ("icosphere", "voronoi"):
        assert scene_network(load_scene(name)).rest_lengths.mean() == pytest.approx(1.388416, rel=1e-4)


def test_voronoi_scene_builds_the_seeded_network():
    scene = load_scene({"network": {"kind": "voronoi", "cells": 50, "lloyd_iterations": 2, "seed": 4,
                                    "radius": 6.0}})
    np.testing.assert_array_equal(scene_network(scene).positions, voronoi_shell(50, 2, 4, radius=6.0).positions)
    icosphere = scene_network(load_scene({"network": {"kind": "icosphere"}}))  # radius absent: 4
    np.testing.assert_allclose(np.linalg.norm(icosphere.positions, axis=1), 4.0, rtol=1e-12)


@pytest.mark.parametrize("network, message", [
    ({"kind": "torus"}, r"^network.kind must be one of fullerene, icosphere, voronoi, file, got 'torus'$"),
    ({"kind": "voronoi", "cells": 3}, r"^network.cells out of range .*: 3$"),
    ({"kind": "voronoi", "cells": 40.0}, r"^network.cells must be int"),
    ({"kind": "voronoi", "cells": True}, r"^network.cells must be int"),
    ({"kind": "voronoi", "lloyd_iterations": -1}, r"^network.lloyd_iterations out of range"),
    ({"kind": "voronoi", "seed": -2}, r"^network.seed out of range"),
    ({"kind": "voronoi", "scale": 0}, r"^network.scale out of range"),
    ({"kind": "voronoi", "radius": "big"}, r"^network.radius must be int or float"),
    ({"kind": "voronoi", "radius": 2.0, "scale": 2.0}, r"^network.radius and network.scale both set"),
    ({"kind": "voronoi", "cells": 10**11}, r"^network.cells = 100000000000: a network of 3e\+11 vertices"),
    ({"kind": "icosphere", "cells": 100}, r"^network.cells applies to network.kind = \"voronoi\", not 'icosphere'$"),
    ({"lloyd_iterations": 3}, r"^network.lloyd_iterations applies to network.kind = \"voronoi\", not 'fullerene'$"),
    ({"kind": "fullerene", "scale": 2.0}, r"^network.scale applies to network.kind = \"voronoi\" or \"file\""),
    ({"kind": "file", "path": "/nonexistent/mesh.ply"}, r"^network.path: no such file"),
    ({"kind": "file", "path": "x.ply", "cells": 5}, r"^network.cells applies to"),
])
def test_bad_network_keys_are_refused_in_one_line(network, message):
    with pytest.raises(SceneError, match=message) as info:
        load_scene({"network": network})
    assert "\n" not in str(info.value)


def test_voronoi_scene_runs_on_reference(tmp_path):
    """A short run of the built-in Voronoi scene on the Reference platform logs the shell's area:
    at t = 0 after equilibrating at p0 it exceeds the ground-state area."""
    out = tmp_path / "run"
    args = ["run", "voronoi", "--out", str(out), "--quiet", "--platform", "Reference",
            "--set", "run.equilibrate=1.0", "--set", "run.duration=0.5", "--set", "network.cells=40"]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    ground = scene_network(load_scene("voronoi", ["network.cells=40"])).total_area()
    assert summary["status"] == "completed" and summary["platform"] == "Reference"
    assert summary["steady_area"] > ground
