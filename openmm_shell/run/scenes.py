"""Scenes: one TOML file describes one run; defaults are the paper's values.

:func:`load_scene` reads a path or a built-in name, applies ``--set`` overrides, fills the
defaults and refuses unknown keys, wrong types, out-of-range values and runs that would not fit
in this machine's memory with one line naming the key, before anything runs; it returns the typed
:class:`~openmm_shell.run.schema.Scene`. A relative
``network.path`` is read from the scene file's folder (from the current one in an override or a
dict) and the resolved scene holds it absolute. :func:`dump_scene`
writes the resolved scene back as TOML.
"""

from __future__ import annotations

import copy
import tomllib
import zipfile
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from openmm_shell.model.integrator import NATIVE_SEED_LIMIT, OPENMM_SEED_LIMIT, largest_noise_seed
from openmm_shell.model.meshes import read_mesh
from openmm_shell.model.network import ShellNetwork, fullerene, icosphere
from openmm_shell.model.voronoi import voronoi_shell
from openmm_shell.platforms import PRECISIONS
from openmm_shell.run import resources
from openmm_shell.run.schema import (
    COARSE_LOGGING_REPLICAS,
    COARSE_OUTPUT_INTERVAL,
    ICOSPHERE_RADIUS,
    INDEX_LIST,
    KIND_ONLY_KEYS,
    MAX_LLOYD_WORK,
    MAX_STEPS,
    NETWORK_KIND_KEYS,
    OUTPUT_INTERVAL,
    SCHEMA,
    STEP_TIMES,
    Scene,
    SceneError,
    check_value,
    default_engine,
    default_platform,
    finite,
    is_int,
    is_number,
    key_name,
    show,
)

BUILTIN_DIR = Path(__file__).parent / "scenes"
#: Errors that building a network from a scene's [network] section can raise.
NETWORK_ERRORS = (ValueError, ArithmeticError, LookupError, OSError, EOFError, zipfile.BadZipFile)


#: The keys a network that cannot be built (or does not fit) is blamed on, by network.kind.
NETWORK_KEYS = {"fullerene": "network.bond_5_6, network.bond_6_6", "icosphere": "network.radius",
                "voronoi": "network.cells, network.lloyd_iterations, network.seed", "file": "network.path"}
#: The key to lower when a network does not fit in memory, by network.kind.
SIZE_KEYS = {"fullerene": "network.kind", "icosphere": "network.subdivisions", "voronoi": "network.cells",
             "file": "network.path"}


def builtin_scenes() -> dict[str, str]:
    """Built-in scene names -> their one-line description (the file's first comment)."""
    scenes = {}
    for path in sorted(BUILTIN_DIR.glob("*.toml")):
        first = path.read_text().splitlines()[0]
        scenes[path.stem] = first.lstrip("# ").strip()
    return scenes


def load_scene(scene: str | Path | dict | Scene, overrides: list[str] | None = None) -> Scene:
    """Read, override, default-fill and validate a scene.

    Parameters
    ----------
    scene : str, Path, dict or Scene
        A TOML file path, a built-in scene name (see :func:`builtin_scenes`), a nested dict, or a
        resolved scene (validated again, with the overrides).
    overrides : list of str
        ``section.key=value`` items; the value is parsed as TOML (a bare word as a string).

    Returns
    -------
    Scene
        One frozen section per table of :data:`SCHEMA`, every key present (None for "absent").

    Raises
    ------
    SceneError
        One line naming the offending key (or the file, for a file that is not TOML).

    Examples
    --------
    >>> scene = load_scene("single-tr1", ["run.duration=20", "excitations.spring=3"])
    >>> scene.excitations.mode, scene.excitations.spring, scene.run.duration
    ('single', 3, 20.0)
    >>> scene.pressure.value, scene.integrator.dt, scene.model.friction  # the paper's
    (0.1, 0.01, 6.0)
    >>> load_scene("single-tr1", ["run.duration=-1"])
    Traceback (most recent call last):
        ...
    openmm_shell.run.schema.SceneError: run.duration out of range (simulated time after t = 0): -1.0
    """
    data = scene.to_dict() if isinstance(scene, Scene) else scene if isinstance(scene, dict) else read_scene(scene)
    data = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for item in overrides or []:
        _apply_override(data, item)
    return validate(data)


def read_scene(scene: str | Path) -> dict:
    """The tables of a scene file or built-in scene as written, not yet validated, with the relative
    ``network.path`` of a ``kind = "file"`` network made absolute against the scene file's folder (a
    mesh beside the scene file; a path given with ``--set`` or in a dict is read from the current
    directory). :func:`load_scene` of the result with overrides validates it. SceneError for a
    missing or unreadable file."""
    path = Path(scene)
    if not _is_file(path) and _is_file(BUILTIN_DIR / f"{scene}.toml"):
        path = BUILTIN_DIR / f"{scene}.toml"
    if not _is_file(path):
        raise SceneError(f"scene {show(str(scene))}: no such file or built-in scene (see `openmm-shell scenes`)")
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8-sig"))
    except OSError as exc:
        raise SceneError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise SceneError(f"{path}: invalid TOML: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: invalid TOML: {exc}") from None
    except (ValueError, RecursionError):  # tomllib lets these through
        raise SceneError(f"{path}: invalid TOML: an integer of too many digits or arrays nested too deeply") from None
    network = data.get("network")
    if (isinstance(network, dict) and network.get("kind") == "file" and isinstance(network.get("path"), str)
            and network["path"]):
        network["path"] = str(path.parent.absolute() / network["path"])  # an absolute path stays as it is
    return data


def _is_file(path: Path) -> bool:
    """``path.is_file()``, False for a path the system refuses (name too long, no permission)."""
    try:
        return path.is_file()
    except OSError:
        return False


def _apply_override(data: dict, item: str) -> None:
    if not isinstance(item, str):  # argparse hands `--set --` over as an empty list
        raise SceneError(f"--set {show(item)}: expected section.key=value")
    key, sep, text = item.partition("=")
    section, dot, name = key.partition(".")
    section, name = section.strip(), name.strip()
    if not sep or not dot or not section or not name:
        raise SceneError(f"--set {show(item)}: expected section.key=value")
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except (tomllib.TOMLDecodeError, ValueError, RecursionError):
        value = text.strip()
    body = data.setdefault(section, {})
    if not isinstance(body, dict):
        raise SceneError(f"[{key_name(section)}] must be a table, got {show(body)} (--set {show(item)})")
    body[name] = value


def validate(data: dict) -> Scene:
    """Default-fill and check a scene dict: the :class:`~openmm_shell.run.schema.Scene` it
    describes (see :func:`load_scene`)."""
    for section, body in data.items():
        if section not in SCHEMA:
            raise SceneError(f"unknown section [{key_name(section)}] (known: {', '.join(SCHEMA)})")
        if not isinstance(body, dict):
            raise SceneError(f"[{section}] must be a table, got {show(body)}")
        for key in body:
            if key not in SCHEMA[section]:
                raise SceneError(f"unknown key {key_name(section, key)} (known: {', '.join(SCHEMA[section])})")
    _check_kind_keys(data.get("network", {}))
    resolved: dict[str, dict[str, Any]] = {}
    for section, keys in SCHEMA.items():
        resolved[section] = {}
        for key, (default, types, check, what) in keys.items():
            value = copy.deepcopy(data.get(section, {}).get(key, default))
            if value is not None:
                value = check_value(f"{section}.{key}", value, types, check, what)
            resolved[section][key] = value
    _check_relations(resolved)
    scene = Scene.from_dict(resolved)
    _check_built(scene)
    return scene


def _check_kind_keys(network: dict) -> None:
    """Refuse a key of :data:`~openmm_shell.run.schema.KIND_ONLY_KEYS` that the scene's network.kind
    does not read (``cells`` with kind = "icosphere", say). Its default value changes nothing and
    passes, so that a resolved scene validates again."""
    kind = network.get("kind", SCHEMA["network"]["kind"][0])
    for key in KIND_ONLY_KEYS:
        if (key in network and network[key] != SCHEMA["network"][key][0] and isinstance(kind, str)
                and key not in NETWORK_KIND_KEYS.get(kind, (key,))):
            users = " or ".join(f'"{k}"' for k, keys in NETWORK_KIND_KEYS.items() if key in keys)
            raise SceneError(f"network.{key} applies to network.kind = {users}, not {show(kind)}")


def _index_list(name: str, value: Any, count: int | None = None) -> list[int] | str:
    """Check an [output] index list (a list of ints or "all"); with ``count``, also its range."""
    if value == "all":
        return value
    if isinstance(value, str) or not all(is_int(i) for i in value):
        raise SceneError(f"{name} must be a {INDEX_LIST}, got {show(value)}")
    bad = [] if count is None else [i for i in value if not 0 <= i < count]
    if bad:
        raise SceneError(f"{name}: index {show(bad[0])} out of range 0..{count - 1}")
    return value


def _check_native_platform(engine: str, platform: str) -> None:
    """The native engine needs the plugin's kernels for the platform (GPU kernels are optional)."""
    from openmm_shell import native

    if engine == "native" and native.AVAILABLE and platform not in native.PLATFORMS:
        raise SceneError(f"integrator.engine = \"native\" has no kernels for integrator.platform = \"{platform}\" "
                         f"here ({native.GPU_UNAVAILABLE.get(platform, 'unknown platform')}); choose \"windowed\" "
                         f"or \"per-event\", or one of {', '.join(native.PLATFORMS)}")


def _check_noise_seed(s: dict[str, dict[str, Any]]) -> None:
    """At kT > 0, the noise seed (integrator.noise_seed, else run.seed) must be one that the engine gives
    noise of its own, on the run's stream and its equilibration's
    (:func:`~openmm_shell.model.integrator.largest_noise_seed`)."""
    integ = s["integrator"]
    seed = s["run"]["seed"] if integ["noise_seed"] is None else integ["noise_seed"]
    native_largest = largest_noise_seed(NATIVE_SEED_LIMIT)
    if integ["engine"] == "native":
        largest, generator, alternative = native_largest, "its 64-bit seed", ""
    else:
        largest, generator = largest_noise_seed(OPENMM_SEED_LIMIT), "OpenMM's 32-bit random seed"
        alternative = f", or integrator.engine = \"native\" (seeds up to {native_largest})"
    if integ["temperature"] > 0 and seed > largest:
        key = "integrator.noise_seed" + (" (from run.seed)" if integ["noise_seed"] is None else "")
        raise SceneError(f"{key} = {seed}: the {integ['engine']} engine gives its own noise to seeds up to {largest} "
                         f"({generator}, for the run and its equilibration); choose a smaller seed{alternative}")


def _check_relations(s: dict[str, dict[str, Any]]) -> None:
    """Checks between keys and those of list elements, filling the defaults that depend on other keys."""
    net, integ, p, ex, out = s["network"], s["integrator"], s["pressure"], s["excitations"], s["output"]
    replicas = s["run"]["replicas"]
    if net["kind"] == "voronoi" and net["radius"] is not None and net["scale"] is not None:
        raise SceneError("network.radius and network.scale both set: give one length scale for kind = \"voronoi\"")
    if net["kind"] == "file" and not net["path"]:
        raise SceneError("network.path is required when network.kind = \"file\"")
    if net["kind"] == "file":  # a path given by --set or in a dict is read from the current directory
        net["path"] = str(Path(net["path"]).absolute())
        if not _is_file(Path(net["path"])):
            raise SceneError(f"network.path: no such file (or not a file) {show(net['path'], 4096)} (a relative path "
                             "is read from the scene file's folder, or from the current one for --set)")
    if integ["platform"] is None:
        integ["platform"] = default_platform(replicas, integ["engine"])
    if integ["precision"] is None:
        integ["precision"] = PRECISIONS[integ["platform"]][0]
    if integ["precision"] not in PRECISIONS[integ["platform"]]:
        raise SceneError(f"integrator.precision {integ['precision']!r} not available on {integ['platform']} "
                         f"(choose {', '.join(PRECISIONS[integ['platform']])})")
    if integ["engine"] is None:
        integ["engine"] = default_engine(replicas, integ["platform"])
    _check_native_platform(integ["engine"], integ["platform"])
    if integ["engine"] == "per-event" and replicas > 1:
        raise SceneError(f"integrator.engine = \"per-event\" runs one shell: it needs run.replicas = 1, got "
                         f"run.replicas = {replicas} (choose \"windowed\" or leave integrator.engine out)")
    _check_noise_seed(s)
    if out["trajectory_interval"] > 0 and replicas > 1:
        raise SceneError(f"output.trajectory_interval: trajectories are written for run.replicas = 1 only, got "
                         f"run.replicas = {replicas} (set output.trajectory_interval = 0)")
    if p["feedback"] != "none" and p["A0"] is not None and not p["Amax"] > p["A0"]:
        raise SceneError(f"pressure.Amax must be > pressure.A0 (got Amax={p['Amax']!r}, A0={p['A0']!r})")
    rng = ex["interval_range"]
    if len(rng) != 2 or not all(is_number(x) for x in rng):
        raise SceneError(f"excitations.interval_range must be [a, b], got {show(rng)}")
    rng = ex["interval_range"] = [finite("excitations.interval_range", x) for x in rng]
    if not 0 <= rng[0] <= rng[1] or rng[1] <= 0:
        raise SceneError(f"excitations.interval_range needs 0 <= a <= b and b > 0, got {rng!r}")
    if s["guards"]["min_area_factor"] >= s["guards"]["max_area_factor"]:
        raise SceneError("guards.min_area_factor must be < guards.max_area_factor")
    if out["interval"] is None:
        out["interval"] = COARSE_OUTPUT_INTERVAL if replicas >= COARSE_LOGGING_REPLICAS else OUTPUT_INTERVAL
    if s["run"]["duration"] < integ["dt"]:
        raise SceneError(f"run.duration = {s['run']['duration']!r} is shorter than one step (integrator.dt = "
                         f"{integ['dt']!r}): the run would take no step; lengthen it or lower integrator.dt")
    if out["interval"] < integ["dt"]:
        raise SceneError(f"output.interval must be >= integrator.dt ({integ['dt']!r}), got {out['interval']!r}")
    if 0 < out["trajectory_interval"] < integ["dt"]:
        raise SceneError(f"output.trajectory_interval must be 0 or >= integrator.dt, got {out['trajectory_interval']}")
    for section, key in STEP_TIMES:
        _check_steps(f"{section}.{key}", s[section][key], integ["dt"])
    ex["events"] = [_event(event, integ["dt"]) for event in ex["events"]]
    if ex["mode"] == "explicit" and not ex["events"]:
        raise SceneError("excitations.events must list [[time, spring], ...] when excitations.mode = \"explicit\"")
    for key in ("triangles", "springs"):
        _index_list(f"output.{key}", out[key])


def _check_built(scene: Scene) -> None:
    """The checks of a scene whose keys are checked: memory, and those that need the network."""
    net, out, ex = scene.network, scene.output, scene.excitations
    _check_memory(scene)
    work = net.cells * net.lloyd_iterations
    if net.kind == "voronoi" and work > MAX_LLOYD_WORK:
        raise SceneError(f"network.lloyd_iterations = {net.lloyd_iterations} with network.cells = {net.cells}: "
                         f"{work:.3g} cell-iterations, more than {MAX_LLOYD_WORK:.0e} (minutes of tessellations); "
                         "use fewer iterations (a few make the cells regular)")
    network = _network(scene)
    _index_list("output.triangles", out.triangles, network.n_triangles)
    _index_list("output.springs", out.springs, network.n_springs)
    if ex.spring is not None and ex.spring >= network.n_springs:
        raise SceneError(f"excitations.spring {ex.spring} out of range 0..{network.n_springs - 1}")
    for event in ex.events:
        if not event[1] < network.n_springs:
            raise SceneError(f"excitations.events: {list(event)!r} has a spring out of range "
                             f"0..{network.n_springs - 1}")


def _network(scene: Scene) -> ShellNetwork:
    """The scene's network, built; SceneError naming the [network] keys if it cannot be, or if
    its positions or area are not finite."""
    keys = NETWORK_KEYS[scene.network.kind]
    with np.errstate(all="ignore"):  # overflowing sizes are refused below, not warned about
        try:
            network = scene_network(scene)
        except NETWORK_ERRORS as exc:
            detail = exc if isinstance(exc, (ValueError, OSError)) else f"{type(exc).__name__} while building it"
            raise SceneError(f"{keys}: not a valid shell network: {detail}") from None
        if not (np.all(np.isfinite(network.positions)) and np.isfinite(network.total_area())):
            raise SceneError(f"{keys}: not a valid shell network: its positions or area are not finite")
    return network


def _check_steps(name: str, time: float, dt: float) -> None:
    """Refuse a time of more than :data:`MAX_STEPS` steps of ``dt``."""
    if not time / dt <= MAX_STEPS:
        raise SceneError(f"{name} = {time!r} spans {time / dt:.3g} steps of integrator.dt = {dt!r}, more than 2^53")


def _event(event: Any, dt: float) -> list:
    """An explicit excitation [time, spring] checked (time finite, >= 0 and in step range;
    spring >= 0), its time as a float."""
    if not (isinstance(event, list) and len(event) == 2 and is_number(event[0]) and is_int(event[1])):
        raise SceneError(f"excitations.events must be [[time, spring], ...], got {show(event)}")
    time = finite("excitations.events", event[0])
    if time < 0 or event[1] < 0:
        raise SceneError(f"excitations.events: {show(event)} has a negative time or spring")
    _check_steps("excitations.events", time, dt)
    return [time, event[1]]


def _check_memory(scene: Scene) -> None:
    """Refuse a run whose estimated memory (:mod:`~openmm_shell.run.resources`) exceeds what this
    machine has, naming the key to lower: the network's, the schedule's or run.replicas."""
    net, run, ex = scene.network, scene.run, scene.excitations
    try:
        size = resources.network_size(net)
    except NETWORK_ERRORS as exc:
        raise SceneError(f"network.path {show(net.path)}: not a network .npz or mesh file ({exc})") from None
    available, need = resources.available_bytes(), resources.run_bytes(scene, size)
    if need <= available:
        return
    has = f"this machine has {resources.gib(available)} available"
    one_shell = resources.run_bytes(scene, size, replicas=1, with_schedule=False)
    if one_shell > available:
        key = SIZE_KEYS[net.kind]
        value = net.path if net.kind == "file" else getattr(net, key.split(".")[1])
        raise SceneError(f"{key} = {show(value)}: a network of {size.vertices:.3g} vertices and {size.springs:.3g} "
                         f"springs needs about {resources.gib(one_shell)} for one shell, {has}")
    one_replica = resources.run_bytes(scene, size, replicas=1)
    if one_replica > available:
        interval = "excitations.interval_range" if ex.mode == "nonperiodic" else "excitations.interval"
        value = scene.to_dict()["excitations"][interval.split(".")[1]]
        raise SceneError(f"run.duration = {run.duration!r} with {interval} = {show(value)}: "
                         f"about {resources.windows_per_replica(scene):.3g} excitations per replica need about "
                         f"{resources.gib(one_replica)}, {has}")
    raise SceneError(f"run.replicas = {run.replicas}: the run needs about {resources.gib(need)} "
                     f"({resources.mib(one_replica - resources.FIXED_BYTES)} per replica), {has}")


def scene_network(scene: Scene) -> ShellNetwork:
    """The ShellNetwork a scene's [network] section describes.

    A generated network (fullerene, icosphere, voronoi) is built once per process for the same
    keys (:func:`generated_network`; networks are immutable), so validating a scene and running
    it, or validating a sweep's points, do not build it again.
    """
    net = scene.network
    if net.kind != "file":
        return generated_network(net.kind, *(getattr(net, key) for key in NETWORK_KIND_KEYS[net.kind]))
    if Path(net.path).suffix.lower() == ".npz":
        return ShellNetwork.load(net.path)
    return read_mesh(net.path, 1.0 if net.scale is None else net.scale)


@lru_cache(maxsize=8)
def generated_network(kind: str, *keys: Any) -> ShellNetwork:
    """The network of ``kind`` ("fullerene", "icosphere" or "voronoi") for the values of its
    [network] keys, in the order of :data:`~openmm_shell.run.schema.NETWORK_KIND_KEYS`."""
    net = dict(zip(NETWORK_KIND_KEYS[kind], keys, strict=True))
    if kind == "fullerene":
        return fullerene(net["bond_5_6"], net["bond_6_6"])
    if kind == "icosphere":
        return icosphere(net["subdivisions"], ICOSPHERE_RADIUS if net["radius"] is None else net["radius"])
    return voronoi_shell(net["cells"], net["lloyd_iterations"], net["seed"], net["radius"], net["scale"])


def dump_scene(scene: Scene) -> str:
    """The resolved scene as TOML text (absent values omitted); :func:`load_scene` reads it back
    to the same scene."""
    foreign = {("network", key) for key in KIND_ONLY_KEYS if key not in NETWORK_KIND_KEYS[scene.network.kind]}
    return tomli_w.dumps({section: {key: value for key, value in body.items()
                                    if value is not None and (section, key) not in foreign}
                          for section, body in scene.to_dict().items()})
