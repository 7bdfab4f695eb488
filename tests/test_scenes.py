"""Scenes: defaults are the paper's values, ``--set`` overrides, refused inputs (one line naming
the key), and the dump/load round trip."""

from __future__ import annotations

import dataclasses
import re
import tomllib

import numpy as np
import pytest

from openmm_shell import native
from openmm_shell.model.excitations import Excitation
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import icosphere
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.run import resources, scenes, schema
from openmm_shell.run.scenes import BUILTIN_DIR, SceneError, builtin_scenes, dump_scene, load_scene
from openmm_shell.run.schema import ENGINES, NUMBER, SCHEMA, SECTIONS, NetworkSection, Scene

#: (overrides on the built-in scene single-tr1, the key the one-line error must name); checked
#: here through load_scene and in test_cli.py through the command line.
REFUSED = [
    (["nosuch.key=1"], "nosuch"),
    (["run.durations=5.0"], "run.durations"),
    (["integrator.dt=abc"], "integrator.dt"),
    (["integrator.dt=\"0.01\""], "integrator.dt"),
    (["model.mass=true"], "model.mass"),
    (["integrator.dt=0.0"], "integrator.dt"),
    (["integrator.dt=-0.01"], "integrator.dt"),
    (["model.mass=-1.0"], "model.mass"),
    (["model.mass=0"], "model.mass"),
    (["model.friction=-6.0"], "model.friction"),
    (["excitations.lifetime=0.0"], "excitations.lifetime"),
    (["excitations.lifetime=-1.0"], "excitations.lifetime"),
    (["excitations.spring=270"], "excitations.spring"),
    (["excitations.spring=-1"], "excitations.spring"),
    (["excitations.mode=\"explicit\"", "excitations.events=[[0.5, 270]]"], "excitations.events"),
    (["excitations.mode=\"explicit\"", "excitations.events=[[-0.5, 3]]"], "excitations.events"),
    (["excitations.mode=\"explicit\""], "excitations.events"),
    (["output.springs=[0, 270]"], "output.springs"),
    (["output.springs=[-1]"], "output.springs"),
    (["output.springs=\"some\""], "output.springs"),
    (["output.triangles=[180]"], "output.triangles"),
    (["pressure.feedback=\"negative\"", "pressure.A0=700.0", "pressure.Amax=700.0"], "pressure.Amax"),
    (["pressure.feedback=\"positive\"", "pressure.A0=700.0", "pressure.Amax=650.0"], "pressure.Amax"),
    (["excitations.interval_range=[2.0, 1.0]"], "excitations.interval_range"),
    (["excitations.interval_range=[1.0]"], "excitations.interval_range"),
    (["integrator.precision=\"single\""], "integrator.precision"),
    (["integrator.platform=\"CPU\"", "integrator.precision=\"double\""], "integrator.precision"),
    (["integrator.platform=\"Metal\""], "integrator.platform"),
    (["pressure.feedback=\"sideways\""], "pressure.feedback"),
    (["run.seed=1.5"], "run.seed"),
    (["output.interval=0.001"], "output.interval"),
    (["run.duration=0.001"], "run.duration"),  # no step of integrator.dt = 0.01
    (["run.duration"], "run.duration"),
    (["integrator.engine=\"no-such-engine\""], "integrator.engine"),
    (["run.replicas=3", "integrator.engine=\"per-event\""], "integrator.engine"),
    (["run.replicas=3", "output.trajectory_interval=0.5"], "output.trajectory_interval"),
    (["run.replicas=10000000"], "run.replicas"),
    (["network.kind=icosphere", "network.subdivisions=12"], "network.subdivisions"),
    (["excitations.mode=periodic", "excitations.interval=1e-12", "run.duration=1e4"], "excitations.interval"),
    (["run.duration=1e300"], "run.duration"),
    (["run.duration=1e400"], "run.duration"),
    (["integrator.dt=5e-324"], "integrator.dt"),
    (["excitations.start=1e300"], "excitations.start"),
    (["output.interval=1e300"], "output.interval"),
    (["model.mass=nan"], "model.mass"),
    (["model.mass=" + "9" * 400], "model.mass"),
    (["run.seed=9223372036854775808"], "run.seed"),
    (["excitations.interval_range=[0.0, inf]"], "excitations.interval_range"),
    (["excitations.interval_range=[nan, 1.0]"], "excitations.interval_range"),
    (["excitations.events=[[true, 3]]"], "excitations.events"),
    (["excitations.events=[[nan, 3]]"], "excitations.events"),
    (["excitations.events=[[1e300, 3]]"], "excitations.events"),
    (["excitations.events=[3]"], "excitations.events"),
    (["excitations.events=[[]]"], "excitations.events"),
    (["a.b.c=1"], "[a]"),
    (["run.seed.x=1"], "seed.x"),
    (["run.seed"], "--set"),
    (["network.bond_5_6=1e308"], "network.bond_5_6"),
    (["network.kind=icosphere", "network.radius=1e300"], "network.radius"),
    (["network.kind=file", f"network.path=\"{BUILTIN_DIR / 'periodic.toml'}\""], "network.path"),
    (["network.kind=file", f"network.path=\"{BUILTIN_DIR}\""], "network.path"),
    (["network.path=\udcff"], "network.path"),  # a surrogate-escaped byte of the command line
    (["network.kind=file"], "network.path"),  # a file network without a path
    (["guards.min_area_factor=20.0"], "guards.min_area_factor"),  # equal to the maximum (20)
    (["guards.min_area_factor=3.0", "guards.max_area_factor=2.0"], "guards.max_area_factor"),
    (["output.trajectory_interval=0.005"], "output.trajectory_interval"),  # below integrator.dt = 0.01
    (["integrator.dt=0.02", "output.interval=0.1", "output.trajectory_interval=0.01"], "output.trajectory_interval"),
]


@pytest.mark.parametrize("overrides, key", REFUSED, ids=[" ".join(o) for o, _ in REFUSED])
def test_refused_inputs_name_the_key(overrides, key):
    with pytest.raises(SceneError) as error:
        load_scene("single-tr1", overrides)
    message = str(error.value)
    assert key in message and "\n" not in message


def test_one_line_naming_both_keys():
    """Errors about two keys name both; an error is one line whatever it quotes."""
    for overrides, keys in [
        (["run.replicas=3", "integrator.engine=\"per-event\""], ("integrator.engine", "run.replicas")),
        (["run.replicas=3", "output.trajectory_interval=0.5"], ("output.trajectory_interval", "run.replicas")),
        (["run.duration=1e300"], ("run.duration", "integrator.dt")),
    ]:
        with pytest.raises(SceneError) as error:
            load_scene("single-tr1", overrides)
        assert all(key in str(error.value) for key in keys), str(error.value)
    with pytest.raises(SceneError) as error:
        load_scene({"run": {"a\nb\u2028c": 1}})
    assert len(str(error.value).splitlines()) == 1 and "run.'a\\nb\\u2028c'" in str(error.value)
    assert str(SceneError("a\nb\r\nc")) == "a b c"


def test_engine_follows_the_replicas():
    assert {"per-event", "windowed"} <= set(ENGINES)
    expected = ("native", "native") if native.AVAILABLE else ("per-event", "windowed")
    assert load_scene({}).integrator.engine == expected[0]
    assert load_scene({"run": {"replicas": 3}}).integrator.engine == expected[1]
    assert load_scene({"integrator": {"engine": "windowed"}}).integrator.engine == "windowed"  # R = 1


def test_memory_refused_before_anything_is_built(monkeypatch):
    """The estimate admits R = 10^4 on a 24 GiB machine and refuses what cannot fit, naming the
    key, the estimate and the memory available; an absurd icosphere is never built."""
    monkeypatch.setattr(resources, "available_bytes", lambda: 24 * 2**30)
    scene = load_scene({"run": {"replicas": 10**4}, "pressure": {"feedback": "negative"},
                        "excitations": {"mode": "nonperiodic"}, "output": {"springs": "all", "triangles": "all"}})
    assert resources.run_bytes(scene, resources.network_size(scene.network)) < 8 * 2**30
    with pytest.raises(SceneError, match=r"^run\.replicas = 10000000: the run needs about [0-9.e+]+ GiB .*, "
                                         r"this machine has 24 GiB available$"):
        load_scene({"run": {"replicas": 10**7}})
    monkeypatch.setattr(scenes, "icosphere", lambda *args: pytest.fail("the icosphere was built"))
    with pytest.raises(SceneError, match=r"^network\.subdivisions = 12: a network of 1\.68e\+08 vertices"):
        load_scene({"network": {"kind": "icosphere", "subdivisions": 12}})
    with pytest.raises(SceneError, match="network.subdivisions = 9223372036854775807"):
        load_scene({"network": {"kind": "icosphere", "subdivisions": 2**63 - 1}})


def test_memory_estimate_of_a_network_file(tmp_path, monkeypatch):
    """A file network's size is read from the .npz headers; a file that is not a network is
    refused naming network.path."""
    monkeypatch.setattr(resources, "available_bytes", lambda: 24 * 2**30)
    path = tmp_path / "ico.npz"
    icosphere(1).save(path)
    assert resources.network_size(NetworkSection(kind="file", path=str(path))) == resources.NetworkSize(42, 120, 80)
    assert load_scene({"network": {"kind": "file", "path": str(path)}}).network.path == str(path)
    for content in (b"", b"not a zip", (BUILTIN_DIR / "periodic.toml").read_bytes()):
        path.write_bytes(content)
        with pytest.raises(SceneError, match=re.escape("network.path")):
            load_scene({"network": {"kind": "file", "path": str(path)}})


def test_refused_unknown_builtin():
    with pytest.raises(SceneError, match=re.escape("'no-such-scene'")):
        load_scene("no-such-scene")


def test_refused_in_a_file(tmp_path):
    """The same checks apply to a TOML file, and invalid TOML is one line naming the file."""
    path = tmp_path / "bad.toml"
    path.write_text("[model]\nmass = -2.0\n")
    with pytest.raises(SceneError, match=re.escape("model.mass")):
        load_scene(path)
    path.write_text("[model\nmass = 2.0\n")
    with pytest.raises(SceneError, match=re.escape(str(path))) as error:
        load_scene(path)
    assert "\n" not in str(error.value)
    path.write_text("model = 3\n")
    with pytest.raises(SceneError, match=re.escape("[model]")):
        load_scene(path)


def test_defaults_are_the_paper_values():
    scene = load_scene({})
    resolved = scene.to_dict()
    assert resolved.keys() == SCHEMA.keys() and all(resolved[s].keys() == SCHEMA[s].keys() for s in SCHEMA)
    assert scene.integrator.dt == 0.01 and scene.model.friction == 6.0
    assert scene.model.mass == 1.0 and scene.model.spring_constant == 1.0
    assert scene.pressure.value == 0.1 and scene.pressure.Amax == 1100.0
    assert scene.pressure.A0 is None  # measured at t = 0
    ex = scene.excitations
    assert (ex.length_factor, ex.stiffness, ex.lifetime) == (0.5, 10.0, 1.0)
    assert ex.interval == 3.0 and ex.interval_range == (0.0, 2.0)
    assert scene.network.kind == "fullerene" and scene.model.spring_law == "cubic"
    assert load_scene("single-tr3").excitations.lifetime == 3.0


@pytest.mark.parametrize(("duration", "dt"), [(0.001, 0.01), (0.009999, 0.01), (0.5, 0.6)])
def test_a_duration_shorter_than_one_step_is_refused(duration, dt):
    """Before, it ran 0 steps and reported a completed run (and a sweep of such points completed)."""
    with pytest.raises(SceneError) as error:
        load_scene("single-tr1", [f"run.duration={duration}", f"integrator.dt={dt}", f"output.interval={dt}"])
    assert str(error.value) == (f"run.duration = {duration} is shorter than one step (integrator.dt = {dt}): the run "
                                "would take no step; lengthen it or lower integrator.dt")
    assert load_scene("single-tr1", [f"run.duration={dt}", f"integrator.dt={dt}",
                                     f"output.interval={dt}"]).run.duration == dt  # one step runs


def test_set_parsing():
    scene = load_scene("single-tr1", [
        "run.duration=7", "run.seed = 3", "integrator.dt=1e-3", "excitations.lifetime=2.5",
        "pressure.feedback=negative", "excitations.mode=\"periodic\"", "output.springs=[1, 2, 3]",
        "output.triangles=all", "excitations.events=[[0.5, 3], [1, 4]]", "excitations.interval_range=[0, 1.5]",
        "pressure.value=0.05", "pressure.value=0.2",  # the last one wins
    ])
    assert scene.run.duration == 7.0 and type(scene.run.duration) is float
    assert scene.run.seed == 3 and type(scene.run.seed) is int
    assert scene.integrator.dt == 0.001
    assert scene.excitations.lifetime == 2.5
    assert scene.pressure.feedback == "negative"  # a bare word is a string
    assert scene.excitations.mode == "periodic"
    assert scene.output.springs == (1, 2, 3) and scene.output.triangles == "all"
    assert scene.excitations.events == ((0.5, 3), (1, 4))
    assert scene.excitations.interval_range == (0.0, 1.5)
    assert scene.pressure.value == 0.2
    assert scene.output.interval == 0.01  # from the scene file; untouched keys keep it


def test_builtin_scenes_listed_with_descriptions():
    files = sorted(BUILTIN_DIR.glob("*.toml"))
    assert len(files) >= 10
    listed = builtin_scenes()
    assert sorted(listed) == [f.stem for f in files]
    for path in files:
        assert listed[path.stem] == path.read_text().splitlines()[0].lstrip("# ").strip() != ""
        load_scene(path.stem)  # every built-in is valid


def round_trip(tmp_path, scene: Scene) -> Scene:
    """``scene`` written by dump_scene and read back by load_scene."""
    path = tmp_path / "scene.toml"
    path.write_text(dump_scene(scene))
    return load_scene(path)


@pytest.mark.parametrize("name", sorted(p.stem for p in BUILTIN_DIR.glob("*.toml")))
def test_dump_load_round_trip(tmp_path, name):
    scene = load_scene(name, ["pressure.A0=640.5", "output.springs=[3, 7]", "excitations.events=[[0.25, 4]]",
                              "excitations.spring=12"])
    again = round_trip(tmp_path, scene)
    assert again == scene
    assert dump_scene(again) == dump_scene(scene)
    assert round_trip(tmp_path, load_scene(name)) == load_scene(name)  # absent values stay absent


def test_dump_writes_any_string_as_toml(tmp_path):
    """Strings with quotes, backslashes, control characters and unicode survive the round trip
    (the hand-written writer escaped only quotes and backslashes)."""
    scene = load_scene({"network": {"path": "a\"b\\c\nd\te\x00f\u2028g é ✓"}, "pressure": {"A0": 1e-300}})
    assert round_trip(tmp_path, scene) == scene
    assert tomllib.loads(dump_scene(scene))["network"]["path"] == scene.network.path


def test_builtin_name_found_whatever_the_working_directory(tmp_path, monkeypatch):
    """A directory named like a built-in scene (e.g. an earlier run's output) does not hide it."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "single-tr1").mkdir()
    assert load_scene("single-tr1") == load_scene(BUILTIN_DIR / "single-tr1.toml")


def test_output_interval_is_coarse_for_large_ensembles_by_default():
    """0.1 time units between records, 1.0 from 1000 replicas up (a record of 10^4 replicas is 15-30
    MB of positions); an explicit value is kept."""
    assert load_scene({}).output.interval == 0.1
    assert load_scene({"run": {"replicas": 999}}).output.interval == 0.1
    assert load_scene({"run": {"replicas": 1000}}).output.interval == 1.0
    assert load_scene({"run": {"replicas": 1000}, "output": {"interval": 0.2}}).output.interval == 0.2


@pytest.mark.skipif(not native.AVAILABLE, reason=f"native plugin not built: {native.UNAVAILABLE_REASON}")
def test_native_engine_on_a_platform_without_kernels_is_refused():
    """The GPU kernels are optional: a native scene on a platform the plugin has no kernels for is
    refused in one line, and a scene without an engine falls back to the Custom* engines there."""
    missing = [p for p in ("OpenCL", "CUDA") if p not in native.PLATFORMS]
    if not missing:
        pytest.skip("the plugin has kernels for every platform here")
    with pytest.raises(SceneError) as error:
        load_scene({"integrator": {"engine": "native", "platform": missing[0]}})
    assert str(error.value).startswith(f'integrator.engine = "native" has no kernels for integrator.platform = '
                                       f'"{missing[0]}"')
    assert "\n" not in str(error.value)
    assert load_scene({"integrator": {"platform": missing[0]}}).integrator.engine == "per-event"
    assert load_scene({"integrator": {"platform": "Reference"}}).integrator.engine == "native"


@pytest.mark.parametrize("name", ["pressure-step", "icosphere", "voronoi"])
def test_a_resolved_scene_validates_again_to_itself(name):
    """load_scene of a resolved scene (what run_scene gets from a script) gives it back: the
    default-filled keys of other network kinds are not refused."""
    scene = load_scene(name)
    assert load_scene(scene) == scene


@pytest.mark.parametrize(("arrays", "message"), [
    ({"rest_lengths": np.ones(10**6)},
     r"rest_lengths.npy has shape \(1000000,\), expected \(120,\) \(one per spring\)"),
    ({"vertex_kinds": np.full(10**5, "V")}, r"vertex_kinds.npy has shape \(100000,\), expected \(42,\)"),
    ({"vertex_kinds": np.full(42, "V" * 10**4)}, "vertex_kinds.npy holds <U10000, expected labels of at most 64 ch"),
    ({"springs": np.zeros((10**5, 2), dtype=np.int64)}, r"springs.npy has shape \(100000, 2\), expected \(120, 2\)"),
    ({"positions": np.zeros((42, 3), dtype=np.complex128)}, "positions.npy holds complex128, expected numbers"),
])
def test_npz_arrays_that_do_not_fit_their_network_are_refused_from_their_headers(tmp_path, arrays, message):
    """Every array ShellNetwork.load reads is sized from its .npy header before anything is
    loaded: an oversized rest_lengths or vertex_kinds (a memory bomb in a small compressed file)
    is refused in one line naming network.path."""
    from openmm_shell.model.network import icosphere

    sphere = icosphere(1)
    data = {"positions": sphere.positions, "triangles": sphere.triangles, **arrays}
    path = tmp_path / "bomb.npz"
    np.savez_compressed(path, **data)
    with pytest.raises(SceneError, match=r"^network.path '.*: not a network .npz or mesh file \(" + message):
        load_scene({"network": {"kind": "file", "path": str(path)}})


@pytest.mark.parametrize(("overrides", "message"), [
    (["network.lloyd_iterations=1000000000"], r"network.lloyd_iterations out of range \(.*0..1000\): 1000000000"),
    (["network.cells=100000", "network.lloyd_iterations=200"],
     "network.lloyd_iterations = 200 with network.cells = 100000: 2e\\+07 cell-iterations, more than 1e\\+07"),
    (["network.scale=1e-200"], r"network.scale out of range \(length factor, 1e-6..1e6"),
    (["network.scale=1e200"], r"network.scale out of range \(length factor, 1e-6..1e6"),
    (["network.radius=1e-9"], r"network.radius out of range .*1e-6..1e6\): 1e-09"),
])
def test_voronoi_work_and_length_factors_are_bounded(overrides, message):
    """A billion Lloyd iterations (a silent hang before) and a scale that under- or overflows the
    lengths (blamed on the cells' orientation before) are refused in one line naming the key."""
    with pytest.raises(SceneError, match=message):
        load_scene("voronoi", overrides)


def test_the_extreme_length_factors_still_build_a_shell():
    from openmm_shell.run.scenes import scene_network

    unit = scene_network(load_scene("voronoi", ["network.scale=1.0"]))
    for factor in (1e-6, 1e6):
        network = scene_network(load_scene("voronoi", [f"network.scale={factor}"]))
        np.testing.assert_allclose(network.rest_lengths, factor * unit.rest_lengths, rtol=1e-12)
        assert network.total_area() == pytest.approx(factor**2 * unit.total_area(), rel=1e-12)


def test_the_typed_scene_is_the_schema_table():
    """Scene has one section per table of SCHEMA, in its order, and each section's attributes are
    the table's keys in order with its defaults (lists as tuples)."""
    assert [field.name for field in dataclasses.fields(Scene)] == list(SCHEMA)
    for name, keys in SCHEMA.items():
        fields = dataclasses.fields(SECTIONS[name])
        assert [field.name for field in fields] == list(keys)
        defaults = [tuple(default) if isinstance(default, list) else default for default, *_ in keys.values()]
        assert [field.default for field in fields] == defaults
    assert load_scene("periodic") == Scene.from_dict(load_scene("periodic").to_dict())


def test_a_key_is_its_row_of_the_table(monkeypatch):
    """A row added to SCHEMA is a key of the typed scene, defaulted, checked and overridden as the
    table says, with nothing else written."""
    monkeypatch.setitem(SCHEMA["guards"], "max_speed", (50.0, NUMBER, lambda v: v > 0, "stop above this speed"))
    monkeypatch.setitem(SECTIONS, "guards", schema._section("guards"))
    assert load_scene("periodic").guards.max_speed == 50.0
    assert load_scene("periodic", ["guards.max_speed=7"]).guards.max_speed == 7.0
    with pytest.raises(SceneError, match=r"^guards\.max_speed out of range \(stop above this speed\): -1\.0$"):
        load_scene("periodic", ["guards.max_speed=-1"])
    assert "max_speed = 7.0" in dump_scene(load_scene("periodic", ["guards.max_speed=7"]))


def test_a_resolved_scene_is_frozen_and_replace_copies_it():
    scene = load_scene("periodic")
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.run.duration = 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.run = scene.run
    changed = scene.replace(run={"duration": 5.0}, output={"springs": [1, 2]})
    assert (changed.run.duration, changed.output.springs, changed.run.seed) == (5.0, (1, 2), scene.run.seed)
    assert scene.run.duration == 2000.0 and scene.output.springs == ()  # the scene file's
    assert changed.to_dict()["output"]["springs"] == [1, 2]  # as TOML and JSON hold it


def test_the_scene_builds_the_engines_physics():
    """Scene.physics: [model], pressure.value, the excitation, dt, kT and the noise's seed
    (run.seed without integrator.noise_seed); the feedback once A0 is known."""
    scene = load_scene("periodic", ["model.mass=2", "model.spring_law=linear", "model.spring_constant=3",
                                    "model.friction=5", "pressure.value=0.2", "pressure.feedback=negative",
                                    "pressure.Amax=900", "excitations.length_factor=0.4", "excitations.stiffness=7",
                                    "excitations.lifetime=2", "integrator.dt=0.005", "integrator.temperature=0.01",
                                    "run.seed=9"])
    expected = ShellPhysics(mass=2.0, spring_law="linear", spring_constant=3.0, friction=5.0, pressure=0.2,
                            excitation=Excitation(0.4, 7.0, 2.0), dt=0.005, temperature=0.01, noise_seed=9)
    assert scene.physics() == expected  # equilibrating: constant p0
    assert scene.physics(600.0) == dataclasses.replace(expected, feedback=PressureFeedback("negative", 0.2, 600.0,
                                                                                             900.0))
    assert scene.replace(integrator={"noise_seed": 4}).physics().noise_seed == 4
    assert load_scene("periodic").physics(600.0).feedback is None
