"""Scenes: one TOML file describes one run; defaults are the paper's values.

:func:`load_scene` reads a path or a built-in name, applies ``--set`` overrides, fills the
defaults and refuses unknown keys, wrong types and out-of-range values with one line naming the
key, before anything runs. :func:`dump_scene` writes the resolved scene back as TOML.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from openmm_shell.model.network import ShellNetwork, fullerene, icosphere

BUILTIN_DIR = Path(__file__).parent / "scenes"
PLATFORMS = ("Reference", "CPU", "OpenCL", "CUDA")
#: Precisions each platform can run. Reference is double only; the CPU platform has no
#: Precision property (it computes forces in single precision and integrates in double).
PRECISIONS = {"Reference": ("double",), "CPU": ("mixed",), "OpenCL": ("mixed", "single", "double"),
              "CUDA": ("mixed", "single", "double")}  # the first is the default
INDEX_LIST = "list of indices or \"all\""
NUMBER = (int, float)


class SceneError(ValueError):
    """A scene that cannot run; the message names the offending key."""


def _positive(x: float) -> bool:
    return x > 0


def _non_negative(x: float) -> bool:
    return x >= 0


#: section -> key -> (default, type(s), check or None, description). A default of None means
#: "absent": random spring, measured A0, no network file.
SCHEMA: dict[str, dict[str, tuple[Any, Any, Any, str]]] = {
    "network": {
        "kind": ("fullerene", str, ("fullerene", "icosphere", "file"), "fullerene | icosphere | file"),
        "subdivisions": (2, int, _non_negative, "icosphere subdivisions"),
        "radius": (4.0, NUMBER, _positive, "icosphere radius"),
        "path": (None, str, None, "npz file for kind = \"file\""),
        "bond_5_6": (1.455, NUMBER, _positive, "C60 pentagon-edge bond length"),
        "bond_6_6": (1.40, NUMBER, _positive, "C60 bond shared by two hexagons"),
    },
    "model": {
        "spring_law": ("cubic", str, ("cubic", "linear"), "Eq. (8) cubic | Eq. (3) Hookean"),
        "spring_constant": (1.0, NUMBER, _positive, "K"),
        "mass": (1.0, NUMBER, _positive, "m"),
        "friction": (6.0, NUMBER, _non_negative, "zeta"),
    },
    "pressure": {
        "value": (0.1, NUMBER, _non_negative, "p0"),
        "feedback": ("none", str, ("none", "negative", "positive"), "Eq. (12) negative | Eq. (13) positive"),
        "A0": (None, NUMBER, _positive, "reference area; default: measured steady area at t = 0"),
        "Amax": (1100.0, NUMBER, _positive, "feedback area scale, > A0"),
    },
    "integrator": {
        "dt": (0.01, NUMBER, _positive, "time step"),
        "platform": ("Reference", str, PLATFORMS, "OpenMM platform"),
        "precision": (None, str, ("single", "mixed", "double"), "OpenMM precision; default: the platform's"),
    },
    "run": {
        "equilibrate": (100.0, NUMBER, _non_negative, "time at p0 before t = 0"),
        "duration": (100.0, NUMBER, _positive, "simulated time after t = 0"),
        "seed": (1, int, _non_negative, "seed of the excitation schedule"),
        "replicas": (1, int, _positive, "independent shells in one Context"),
        "checkpoint_interval": (1000.0, NUMBER, _non_negative, "simulated time between checkpoints (0: off)"),
        "checkpoint_wall": (60.0, NUMBER, _non_negative, "wall seconds between checkpoints (0: off)"),
    },
    "excitations": {
        "mode": ("none", str, ("none", "single", "periodic", "nonperiodic", "explicit"), "schedule"),
        "interval": (3.0, NUMBER, _positive, "periodic interval"),
        "interval_range": ([0.0, 2.0], list, None, "nonperiodic interval range [a, b]"),
        "lifetime": (1.0, NUMBER, _positive, "t_r"),
        "length_factor": (0.5, NUMBER, _positive, "excited l_eq / l_eq"),
        "stiffness": (10.0, NUMBER, _positive, "K_ex"),
        "spring": (None, int, _non_negative, "spring of a single excitation; default random"),
        "start": (0.0, NUMBER, _non_negative, "time of the first excitation"),
        "events": ([], list, None, "explicit [[time, spring], ...]"),
    },
    "output": {
        "interval": (0.1, NUMBER, _positive, "area.csv row interval"),
        "triangles": ([], (list, str), None, f"triangle areas to log: {INDEX_LIST}"),
        "springs": ([], (list, str), None, f"spring lengths to log: {INDEX_LIST}"),
        "trajectory_interval": (0.0, NUMBER, _non_negative, "DCD frame interval (0: no trajectory)"),
    },
    "guards": {
        "max_area_factor": (20.0, NUMBER, _positive, "stop when area > factor x ground-state area"),
        "min_area_factor": (0.5, NUMBER, _positive, "stop when area < factor x ground-state area"),
        "max_inverted_time": (5.0, NUMBER, _positive, "stop when a triangle stays inverted this long"),
    },
}


def builtin_scenes() -> dict[str, str]:
    """Built-in scene names -> their one-line description (the file's first comment)."""
    scenes = {}
    for path in sorted(BUILTIN_DIR.glob("*.toml")):
        first = path.read_text().splitlines()[0]
        scenes[path.stem] = first.lstrip("# ").strip()
    return scenes


def load_scene(scene: str | Path | dict, overrides: list[str] | None = None) -> dict[str, dict[str, Any]]:
    """Read, override, default-fill and validate a scene.

    Parameters
    ----------
    scene : str, Path or dict
        A TOML file path, a built-in scene name (see :func:`builtin_scenes`) or a nested dict.
    overrides : list of str
        ``section.key=value`` items; the value is parsed as TOML (a bare word as a string).

    Returns
    -------
    dict
        section -> key -> value, every key of :data:`SCHEMA` present (None for "absent").

    Raises
    ------
    SceneError
        One line naming the offending key.
    """
    if isinstance(scene, dict):
        data = {k: dict(v) if isinstance(v, dict) else v for k, v in scene.items()}
    else:
        path = Path(scene)
        if not path.is_file() and (BUILTIN_DIR / f"{scene}.toml").is_file():
            path = BUILTIN_DIR / f"{scene}.toml"
        if not path.is_file():
            raise SceneError(f"scene {str(scene)!r}: no such file or built-in scene (see `openmm-shell scenes`)")
        try:
            data = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise SceneError(f"{path}: invalid TOML: {exc}") from None
    for item in overrides or []:
        _apply_override(data, item)
    return validate(data)


def _apply_override(data: dict, item: str) -> None:
    key, sep, text = item.partition("=")
    section, dot, name = key.strip().partition(".")
    if not sep or not dot:
        raise SceneError(f"--set {item!r}: expected section.key=value")
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    data.setdefault(section, {})[name] = value


def validate(data: dict) -> dict[str, dict[str, Any]]:
    """Default-fill and check a scene dict (see :func:`load_scene`)."""
    for section, body in data.items():
        if section not in SCHEMA:
            raise SceneError(f"unknown section [{section}] (known: {', '.join(SCHEMA)})")
        if not isinstance(body, dict):
            raise SceneError(f"[{section}] must be a table")
        for key in body:
            if key not in SCHEMA[section]:
                raise SceneError(f"unknown key {section}.{key} (known: {', '.join(SCHEMA[section])})")
    resolved: dict[str, dict[str, Any]] = {}
    for section, keys in SCHEMA.items():
        resolved[section] = {}
        for key, (default, types, check, what) in keys.items():
            value = data.get(section, {}).get(key, default)
            if value is not None:
                value = _check_value(f"{section}.{key}", value, types, check, what)
            resolved[section][key] = value
    _check_relations(resolved)
    return resolved


def _check_value(name: str, value: Any, types: Any, check: Any, what: str) -> Any:
    if isinstance(value, bool) or not isinstance(value, types):
        expected = types.__name__ if isinstance(types, type) else " or ".join(t.__name__ for t in types)
        raise SceneError(f"{name} must be {expected} ({what}), got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise SceneError(f"{name} must be finite, got {value!r}")
    if isinstance(check, tuple) and value not in check:
        raise SceneError(f"{name} must be one of {', '.join(check)}, got {value!r}")
    if callable(check) and not check(value):
        raise SceneError(f"{name} out of range ({what}): {value!r}")
    return float(value) if types is NUMBER else value


def _index_list(name: str, value: Any, count: int) -> list[int] | str:
    if value == "all":
        return value
    if isinstance(value, str) or not all(isinstance(i, int) and not isinstance(i, bool) for i in value):
        raise SceneError(f"{name} must be a {INDEX_LIST}, got {value!r}")
    bad = [i for i in value if not 0 <= i < count]
    if bad:
        raise SceneError(f"{name}: index {bad[0]} out of range 0..{count - 1}")
    return value


def _check_relations(s: dict[str, dict[str, Any]]) -> None:
    """Checks between keys, and those that need the network's size."""
    net, integ, p, ex, out = s["network"], s["integrator"], s["pressure"], s["excitations"], s["output"]
    if net["kind"] == "file" and not net["path"]:
        raise SceneError("network.path is required when network.kind = \"file\"")
    if net["kind"] == "file" and not Path(net["path"]).exists():
        raise SceneError(f"network.path: no such file {net['path']!r}")
    if integ["precision"] is None:
        integ["precision"] = PRECISIONS[integ["platform"]][0]
    if integ["precision"] not in PRECISIONS[integ["platform"]]:
        raise SceneError(f"integrator.precision {integ['precision']!r} not available on {integ['platform']} "
                         f"(choose {', '.join(PRECISIONS[integ['platform']])})")
    if p["feedback"] != "none" and p["A0"] is not None and not p["Amax"] > p["A0"]:
        raise SceneError(f"pressure.Amax must be > pressure.A0 (got Amax={p['Amax']!r}, A0={p['A0']!r})")
    rng = ex["interval_range"]
    if len(rng) != 2 or not all(isinstance(x, NUMBER) and not isinstance(x, bool) for x in rng):
        raise SceneError(f"excitations.interval_range must be [a, b], got {rng!r}")
    if not 0 <= rng[0] <= rng[1] or rng[1] <= 0:
        raise SceneError(f"excitations.interval_range needs 0 <= a <= b and b > 0, got {rng!r}")
    ex["interval_range"] = [float(x) for x in rng]
    if s["guards"]["min_area_factor"] >= s["guards"]["max_area_factor"]:
        raise SceneError("guards.min_area_factor must be < guards.max_area_factor")
    if out["interval"] < integ["dt"]:
        raise SceneError(f"output.interval must be >= integrator.dt ({integ['dt']!r}), got {out['interval']!r}")
    if 0 < out["trajectory_interval"] < integ["dt"]:
        raise SceneError(f"output.trajectory_interval must be 0 or >= integrator.dt, got {out['trajectory_interval']}")
    try:
        network = scene_network(s)
    except ValueError as exc:
        raise SceneError(f"[network]: {exc}") from None
    out["triangles"] = _index_list("output.triangles", out["triangles"], network.n_triangles)
    out["springs"] = _index_list("output.springs", out["springs"], network.n_springs)
    if ex["spring"] is not None and ex["spring"] >= network.n_springs:
        raise SceneError(f"excitations.spring {ex['spring']} out of range 0..{network.n_springs - 1}")
    events = ex["events"]
    for event in events:
        if (not isinstance(event, list) or len(event) != 2 or not isinstance(event[0], NUMBER)
                or isinstance(event[1], bool) or not isinstance(event[1], int)):
            raise SceneError(f"excitations.events must be [[time, spring], ...], got {event!r}")
        if event[0] < 0 or not 0 <= event[1] < network.n_springs:
            raise SceneError(f"excitations.events: {event!r} has a negative time or a spring out of range")
    if ex["mode"] == "explicit" and not events:
        raise SceneError("excitations.events must list [[time, spring], ...] when mode = \"explicit\"")


def scene_network(scene: dict[str, dict[str, Any]]) -> ShellNetwork:
    """The ShellNetwork a scene's [network] section describes."""
    net = scene["network"]
    if net["kind"] == "fullerene":
        return fullerene(net["bond_5_6"], net["bond_6_6"])
    if net["kind"] == "icosphere":
        return icosphere(net["subdivisions"], net["radius"])
    return ShellNetwork.load(net["path"])


def dump_scene(scene: dict[str, dict[str, Any]]) -> str:
    """The resolved scene as TOML text (absent values omitted)."""
    lines = []
    for section, body in scene.items():
        lines.append(f"[{section}]")
        for key, value in body.items():
            if value is not None:
                lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)
