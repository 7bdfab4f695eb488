"""The sweep file: read it, expand it into points and validate every point before anything runs.

A sweep file (TOML) has one table, ``[sweep]``::

    [sweep]
    scene = "nonperiodic"        # a built-in scene name, or a path (relative to the sweep file)
    mode = "grid"                # "grid" (all combinations) or "zip" (lists of equal length)
    seeds = [1, 2, 3]            # optional: each point once per seed (sets run.seed)
    discard = 100.0              # optional: time after t = 0 left out of the statistics (default 0)
    blocks = 8                   # optional: blocks of a run for the error of tau_c (default 8)

    [sweep.set]                  # overrides applied to every point
    "run.duration" = 2000.0

    [sweep.vary]                 # a list of values, or a table {start, stop, num} (numpy.linspace, 12 digits)
    "pressure.value" = [0.05, 0.1, 0.2]
    "pressure.feedback" = ["none", "negative"]

Every point is the base scene with the ``set`` and the point's ``vary`` values applied as
``--set`` overrides (:func:`~openmm_shell.run.scenes.load_scene`), validated as the scene
validator validates any scene. Anything wrong raises :class:`SweepError`, one line naming the key.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import re
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from tqdm import tqdm

from openmm_shell.run.scenes import dump_scene, load_scene, read_scene
from openmm_shell.run.schema import SCHEMA, Scene, SceneError, is_int, is_number, key_name, show

#: Built-in sweep files (``openmm-shell sweep NAME``).
BUILTIN_SWEEPS = Path(__file__).resolve().parent / "sweeps"
#: The keys of ``[sweep]``.
SWEEP_KEYS = ("scene", "mode", "seeds", "discard", "blocks", "set", "vary")
#: How ``[vary]`` combines its keys: every combination (``grid``) or their values in step (``zip``).
MODES = ("grid", "zip")
#: Keys that change nothing unless another key of the scene has one of the given values: a key
#: swept where it changes nothing is refused (the base scene does not have it in any real sense).
#: Only values known to ignore the key are listed, so a kind or mode added later is never refused.
INERT_UNLESS: dict[str, tuple[str, tuple[str, ...]]] = {
    "network.subdivisions": ("network.kind", ("fullerene", "file")),
    "network.radius": ("network.kind", ("fullerene", "file")),
    "network.bond_5_6": ("network.kind", ("icosphere", "file")),
    "network.bond_6_6": ("network.kind", ("icosphere", "file")),
    "network.path": ("network.kind", ("fullerene", "icosphere")),
    "pressure.Amax": ("pressure.feedback", ("none",)),
    "excitations.interval": ("excitations.mode", ("none", "single", "nonperiodic", "explicit")),
    "excitations.interval_range": ("excitations.mode", ("none", "single", "periodic", "explicit")),
    "excitations.spring": ("excitations.mode", ("none", "periodic", "nonperiodic", "explicit")),
    "excitations.events": ("excitations.mode", ("none", "single", "periodic", "nonperiodic")),
    "excitations.start": ("excitations.mode", ("none", "explicit")),
    "excitations.lifetime": ("excitations.mode", ("none",)),
    "excitations.length_factor": ("excitations.mode", ("none",)),
    "excitations.stiffness": ("excitations.mode", ("none",)),
    "run.seed": ("excitations.mode", ("none", "explicit")),
}
_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")
#: The most points a sweep may have (values times seeds): each point is a run directory, and every
#: point is validated before any runs; a bigger study is several sweeps.
MAX_POINTS = 10_000


class SweepError(SceneError):
    """A sweep file that cannot run; one line naming the offending key."""


@dataclass(frozen=True)
class Point:
    """One run of a sweep: the swept values, the seed and the validated scene.

    Attributes
    ----------
    values : tuple
        The swept keys' values, in the order of ``Sweep.keys``.
    seed : int
        ``run.seed`` of the point's scene.
    name : str
        The point's directory name under ``DIR/points`` (from the values and the seed).
    scene : Scene
        The resolved, validated scene.
    """

    values: tuple
    seed: int
    name: str
    scene: Scene

    def directory(self, out: str | Path) -> Path:
        """The point's run directory in the sweep directory ``out``."""
        return Path(out) / "points" / self.name


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file.

    Attributes
    ----------
    path : Path
        The sweep file.
    keys : tuple of str
        The swept keys, ``section.key``, in the file's order.
    points : tuple of Point
        Every point, in the fixed order of the results: values in grid (or zip) order, the last key
        fastest, then seed.
    discard : float
        Time after t = 0 left out of the statistics.
    blocks : int
        Blocks each run is cut into for the error of tau_c.
    """

    path: Path
    keys: tuple[str, ...]
    points: tuple[Point, ...]
    discard: float
    blocks: int


def builtin_sweeps() -> dict[str, str]:
    """Built-in sweep names -> their one-line description (the file's first comment)."""
    return {path.stem: path.read_text().splitlines()[0].lstrip("# ").strip()
            for path in sorted(BUILTIN_SWEEPS.glob("*.toml"))}


def sweep_path(sweep: str | Path) -> Path:
    """The sweep file a name on the command line means: a path, else a built-in sweep."""
    path = Path(sweep)
    if not path.is_file() and (BUILTIN_SWEEPS / f"{sweep}.toml").is_file():
        path = BUILTIN_SWEEPS / f"{sweep}.toml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in BUILTIN_SWEEPS.glob("*.toml")))
        raise SweepError(f"sweep file {show(str(sweep))}: no such file or built-in sweep (built-in: {known})")
    return path


def read_sweep(sweep: str | Path) -> Sweep:
    """Read a sweep file (or a built-in sweep name), expand and validate every point.

    Raises
    ------
    SweepError
        One line naming the key: an unknown key, an empty range, a swept key the base scene does
        not have (or that changes nothing in it), lists of unequal length in zip mode, a repeated
        value, or a value the scene validator refuses (the message names the point).
    """
    path = sweep_path(sweep)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, ValueError, RecursionError) as exc:
        raise SweepError(f"{path}: not a readable TOML sweep file: {exc}") from None
    extra = [k for k in data if k != "sweep"]
    if extra or not isinstance(data.get("sweep"), dict):
        what = f"unknown table [{key_name(extra[0])}]" if extra else "no [sweep] table"
        raise SweepError(f"{path}: {what} (a sweep file has one table, [sweep])")
    body = data["sweep"]
    for key in body:
        if key not in SWEEP_KEYS:
            raise SweepError(f"unknown key sweep.{key_name(key)} (known: {', '.join(SWEEP_KEYS)})")
    base = _base_scene(body, path)
    mode = body.get("mode", "grid")
    if mode not in MODES:
        raise SweepError(f"sweep.mode must be one of {', '.join(MODES)}, got {show(mode)}")
    fixed, swept = _table(body, "set"), _table(body, "vary")
    for key in itertools.chain(fixed, swept):
        _check_scene_key(key, base)
    vary = {key: _values(key, spec) for key, spec in swept.items()}
    both = [k for k in vary if k in fixed]
    if both:
        raise SweepError(f"sweep.vary.{key_name(both[0])}: also in [sweep.set]; a key is fixed or swept, not both")
    seeds = _seeds(body, fixed, vary)
    combos = _combinations(mode, vary, 1 if seeds is None else len(seeds))
    points = _points(base, fixed, list(vary), combos, seeds)
    for key in vary:
        _check_changes(key, base, points)
    if seeds is not None and all(p.scene.excitations.mode in ("none", "explicit") for p in points):
        raise SweepError("sweep.seeds: no point draws excitations (excitations.mode), so seeds change nothing")
    discard = body.get("discard", 0.0)
    if not is_number(discard) or not 0 <= discard < min(p.scene.run.duration for p in points):
        raise SweepError(f"sweep.discard must be a time >= 0 and below every point's run.duration, got {show(discard)}")
    blocks = body.get("blocks", 8)
    if not is_int(blocks) or not 2 <= blocks <= 1000:
        raise SweepError(f"sweep.blocks must be an integer in 2..1000, got {show(blocks)}")
    return Sweep(path, tuple(vary), tuple(points), float(discard), blocks)


def _base_scene(body: dict, path: Path) -> str | Path:
    """The base scene the sweep names: a path relative to the sweep file, or as given."""
    scene = body.get("scene")
    if not isinstance(scene, str) or not scene:
        raise SweepError(f"sweep.scene must name a built-in scene or a scene file, got {show(scene)}")
    beside = path.parent / scene
    return beside if beside.is_file() else scene


def _table(body: dict, name: str) -> dict:
    table = body.get(name, {})
    if not isinstance(table, dict):
        raise SweepError(f"sweep.{name} must be a table of \"section.key\" = value, got {show(table)}")
    return table


def _check_scene_key(key: str, base: str | Path) -> None:
    """Refuse a key that is not ``section.key`` of the scene schema."""
    section, _, name = key.partition(".")
    if section not in SCHEMA:
        raise SweepError(f"{_where(key)}: scene {show(str(base))} has no section [{key_name(section)}] "
                         f"(sections: {', '.join(SCHEMA)}; write \"section.key\")")
    if name not in SCHEMA[section]:
        raise SweepError(f"{_where(key)}: scene {show(str(base))} has no key {key_name(section, name)} "
                         f"({section} keys: {', '.join(SCHEMA[section])})")


def _where(key: str) -> str:
    return f"sweep key {key_name(key)}"


def _values(key: str, spec: Any) -> list:
    """The values a [sweep.vary] entry lists: a non-empty list without repeats, or
    ``{start, stop, num}`` expanded by :func:`numpy.linspace` (floats)."""
    where = f"sweep.vary.{key_name(key)}"
    if isinstance(spec, dict):
        unknown = [k for k in spec if k not in ("start", "stop", "num")]
        if unknown:
            raise SweepError(f"{where}: unknown key {key_name(unknown[0])} (a range is {{start, stop, num}})")
        start, stop, num = spec.get("start"), spec.get("stop"), spec.get("num")
        if not (is_number(start) and is_number(stop) and is_int(num)):
            raise SweepError(f"{where}: a range needs numbers start and stop and an integer num, got {show(spec)}")
        if not 1 <= num <= 100_000:
            raise SweepError(f"{where}: empty range (num = {num}; need 1 <= num <= 100000)")
        spec = [float(f"{v:.12g}") for v in np.linspace(start, stop, num)]  # 0.11, not 0.11000000000000001
    if not isinstance(spec, list):
        raise SweepError(f"{where} must be a list of values or a table {{start, stop, num}}, got {show(spec)}")
    if not spec:
        raise SweepError(f"{where}: empty range (an empty list)")
    return spec


def _seeds(body: dict, fixed: dict, vary: dict) -> list[int] | None:
    seeds = body.get("seeds")
    if seeds is None:
        return None
    if "run.seed" in fixed or "run.seed" in vary:
        raise SweepError("sweep.seeds: run.seed is also set or swept; give the seeds in one place")
    if not isinstance(seeds, list) or not seeds:
        raise SweepError(f"sweep.seeds must be a non-empty list of seeds, got {show(seeds)}")
    for i, seed in enumerate(seeds):
        if not is_int(seed) or seed < 0 or seed in seeds[:i]:
            raise SweepError(f"sweep.seeds: {show(seed)} is not a new integer >= 0")
    return seeds


def _combinations(mode: str, vary: dict[str, list], seeds: int) -> list[tuple]:
    """The swept values of every point: all combinations (grid) or the lists side by side (zip).
    The number of points (times ``seeds``) is checked against :data:`MAX_POINTS` before any is
    made."""
    if mode == "grid" or not vary:
        for key, values in vary.items():
            repeated = _first_repeated([toml_value(v) for v in values])
            if repeated is not None:
                raise SweepError(f"sweep.vary.{key_name(key)}: the value {show(values[repeated])} appears twice")
        _check_count(math.prod(len(values) for values in vary.values()) * seeds, "grid")
        return list(itertools.product(*vary.values()))
    lengths = {key: len(values) for key, values in vary.items()}
    first = next(iter(lengths), None)
    for key, n in lengths.items():
        if n != lengths[first]:
            raise SweepError(f"sweep.vary.{key_name(key)}: {n} values, but sweep.vary.{key_name(first)} has "
                             f"{lengths[first]} (sweep.mode = \"zip\" needs lists of equal length)")
    _check_count(lengths[first] * seeds, "zip")
    combos = list(zip(*vary.values(), strict=True))
    texts = [tuple(toml_value(v) for v in combo) for combo in combos]
    repeated = _first_repeated(texts)
    if repeated is not None:
        combo = combos[repeated]
        raise SweepError(f"sweep.vary: point {repeated + 1} repeats point {texts.index(texts[repeated]) + 1} "
                         f"({', '.join(f'{k} = {show(v)}' for k, v in zip(vary, combo, strict=True))})")
    return combos


def _first_repeated(items: list) -> int | None:
    """The index of the first item equal to an earlier one (hashable items, one pass), or None."""
    seen = set()
    for i, item in enumerate(items):
        if item in seen:
            return i
        seen.add(item)
    return None


def _check_count(points: int, mode: str) -> None:
    """Refuse a sweep of more than :data:`MAX_POINTS` points, before they are made."""
    if points > MAX_POINTS:
        raise SweepError(f"sweep.vary: the {mode} has {points:,} points (values x seeds), more than the limit of "
                         f"{MAX_POINTS:,}; split the study into several sweeps or use fewer values")


def toml_value(value: Any) -> str:
    """A value as TOML text (what ``--set section.key=TEXT`` reads back to the same value)."""
    return tomli_w.dumps({"v": value}).partition("=")[2].strip()


def _points(base: str | Path, fixed: dict, keys: list[str], combos: list[tuple],
            seeds: list[int] | None) -> list[Point]:
    """Every point's validated scene; the first refusal raises, naming the point. The base scene
    is read once; a bar on stderr shows the validation of a sweep that takes more than 2 s."""
    overrides = [f"{k}={toml_value(v)}" for k, v in fixed.items()]
    try:
        data = read_scene(base)
    except SceneError as exc:
        raise SweepError(f"sweep.scene: {exc}") from None
    points, names = [], set()
    for values in tqdm(combos, desc="validating the sweep's points", unit="point", delay=2.0, file=sys.stderr,
                       leave=False):
        point_overrides = overrides + [f"{k}={toml_value(v)}" for k, v in zip(keys, values, strict=True)]
        for seed in seeds if seeds is not None else [None]:
            extra = [] if seed is None else [f"run.seed={seed}"]
            label = ", ".join([f"{k} = {toml_value(v)}" for k, v in zip(keys, values, strict=True)]
                              + ([] if seed is None else [f"seed = {seed}"]))
            try:
                scene = load_scene(data, point_overrides + extra)
            except SceneError as exc:
                where = f"sweep point {label}: " if label else ""
                raise SweepError(f"{where}{exc}") from None
            name = point_name(keys, values, scene.run.seed)
            if name in names:
                raise SweepError(f"sweep.vary: two points would share the directory points/{name}")
            names.add(name)
            points.append(Point(tuple(values), scene.run.seed, name, scene))
    return points


def point_name(keys: list[str], values: tuple, seed: int) -> str:
    """A point's directory name: ``key=value,...,seed=S`` with characters other than letters,
    digits and ``._+-`` replaced by ``_`` (a hash instead when that would be too long)."""
    parts = [f"{k}={_UNSAFE.sub('_', toml_value(v)).strip('_')}" for k, v in zip(keys, values, strict=True)]
    name = ",".join(parts + [f"seed={seed}"])
    if len(name) > 200:
        name = "point-" + hashlib.sha1(name.encode()).hexdigest()[:16] + f",seed={seed}"
    return name


def _check_changes(key: str, base: str | Path, points: list[Point]) -> None:
    """Refuse a swept key that changes nothing in every point (:data:`INERT_UNLESS`)."""
    if key not in INERT_UNLESS:
        return
    other, ignoring = INERT_UNLESS[key]
    section, name = other.split(".")
    if all(getattr(getattr(p.scene, section), name) in ignoring for p in points):
        value = getattr(getattr(points[0].scene, section), name)
        raise SweepError(f"{_where(key)}: scene {show(str(base))} does not use it ({other} = {show(value)}), "
                         "so sweeping it changes nothing")


def check_directories(sweep: Sweep, out: str | Path) -> None:
    """Refuse a sweep directory whose point directories hold runs of other scenes (a sweep file
    changed since, or another sweep's directory)."""
    for point in sweep.points:
        scene_file = point.directory(out) / "scene.toml"
        if scene_file.is_file() and scene_file.read_text() != dump_scene(point.scene):
            raise SweepError(f"{scene_file.parent}: holds a run of another scene (was the sweep file changed?); "
                             "choose another --out or remove that directory")
