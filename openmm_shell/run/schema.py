"""The scene schema: every key with its default, type, check and meaning (defaults are the
paper's values), the checks of a single value, and the typed scene built from the table
(:class:`Scene`, one frozen section per table, whose attributes are its keys).
:mod:`openmm_shell.run.scenes` reads, overrides and validates whole scenes with it."""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

from openmm_shell.model.excitations import Excitation
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.platforms import PLATFORMS

#: Engines that run a scene (``integrator.engine``): "per-event", a plain OpenMM Simulation whose
#: spring parameters change at each event (run.replicas = 1 only); "windowed", R replicas in one
#: Context with excitation windows, both through OpenMM's Custom* forces; "native", the package's
#: C++ plugin. Default: native where the plugin has kernels for the platform, else per-event for run.replicas = 1 and
#: windowed above (:func:`default_engine`).
ENGINES = ("per-event", "windowed", "native")
#: Networks a scene can build (``network.kind``) and the [network] keys each one reads besides
#: ``kind``. A key of :data:`KIND_ONLY_KEYS` given for another kind is refused.
NETWORK_KINDS = ("fullerene", "icosphere", "voronoi", "file")
#: The [network] keys each kind of :data:`NETWORK_KINDS` reads besides ``kind``.
NETWORK_KIND_KEYS = {"fullerene": ("bond_5_6", "bond_6_6"), "icosphere": ("subdivisions", "radius"),
                     "voronoi": ("cells", "lloyd_iterations", "seed", "radius", "scale"), "file": ("path", "scale")}
#: Keys added with the voronoi and file kinds: older scenes never hold them for another kind.
KIND_ONLY_KEYS = ("cells", "lloyd_iterations", "seed", "scale")
#: The icosphere's radius when network.radius is absent.
ICOSPHERE_RADIUS = 4.0


def default_engine(replicas: int, platform: str = "Reference") -> str:
    """The engine a scene without ``integrator.engine`` runs on: native where the plugin has kernels
    for ``platform`` (``openmm_shell.native.PLATFORMS``), else per-event or windowed."""
    from openmm_shell import native

    if platform in native.PLATFORMS:
        return "native"
    return "per-event" if replicas == 1 else "windowed"


#: Replicas from which the native engine's CPU kernels beat Reference (one block of shells, vectorised).
CPU_FROM_REPLICAS = 4


def default_platform(replicas: int, engine: str | None = None) -> str:
    """The platform a scene without ``integrator.platform`` runs on: the fastest whose results equal
    the Reference platform's bit for bit. That is CPU for the native engine (``engine`` "native",
    or None where the plugin is built) from :data:`CPU_FROM_REPLICAS` replicas, where the plugin has
    CPU kernels (the shells vectorised and threaded with Reference's arithmetic); else Reference."""
    from openmm_shell import native

    if engine in (None, "native") and replicas >= CPU_FROM_REPLICAS and "CPU" in native.PLATFORMS:
        return "CPU"
    return "Reference"


#: output.interval when the scene has none: every 0.1 time units, or every 1.0 from
#: COARSE_LOGGING_REPLICAS replicas up (a record of 10^4 replicas downloads 15-30 MB of positions).
OUTPUT_INTERVAL, COARSE_OUTPUT_INTERVAL, COARSE_LOGGING_REPLICAS = 0.1, 1.0, 1000


#: The most steps a time may span: float64 holds every step count exactly up to 2^53.
MAX_STEPS = 2**53
#: TOML integers are 64-bit signed.
INT64 = (-(2**63), 2**63 - 1)
INDEX_LIST = "list of indices or \"all\""
NUMBER = (int, float)


class SceneError(ValueError):
    """A scene that cannot run; the message names the offending key. It is always one line: a
    line break in what it quotes (a path, an error of a library) becomes a space."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).splitlines()))


def _positive(x: float) -> bool:
    return x > 0


#: The range of a length factor (network.radius, network.scale): beyond it areas and volumes
#: (length^2, length^3) leave what float64 resolves well, and a shell fails as "degenerate".
LENGTH_FACTORS = (1e-6, 1e6)
#: The most Lloyd iterations a Voronoi shell takes (a centroidal tessellation is reached long
#: before), and the most cell-iterations (cells x iterations, about 15 us each on 2 cores).
MAX_LLOYD_ITERATIONS, MAX_LLOYD_WORK = 1000, 10**7


def _length_factor(x: float) -> bool:
    return LENGTH_FACTORS[0] <= x <= LENGTH_FACTORS[1]


def _non_negative(x: float) -> bool:
    return x >= 0


#: section -> key -> (default, type(s), check or None, description). A default of None means
#: "absent": random spring, measured A0, no network file, the engine that run.replicas implies.
SCHEMA: dict[str, dict[str, tuple[Any, Any, Any, str]]] = {
    "network": {
        "kind": ("fullerene", str, NETWORK_KINDS, " | ".join(NETWORK_KINDS)),
        "subdivisions": (2, int, _non_negative, "icosphere subdivisions"),
        "radius": (None, NUMBER, _length_factor,
                   "icosphere radius (default 4); voronoi corners' sphere radius; 1e-6..1e6"),
        "path": (None, str, None, "network .npz or mesh file (PLY, OBJ, STL, OFF, VTK, VTU, Gmsh) for kind = \"file\""),
        "bond_5_6": (1.455, NUMBER, _positive, "C60 pentagon-edge bond length"),
        "bond_6_6": (1.40, NUMBER, _positive, "C60 bond shared by two hexagons"),
        "cells": (32, int, lambda c: c >= 4, "voronoi cells (generator points), >= 4"),
        "lloyd_iterations": (5, int, lambda n: 0 <= n <= MAX_LLOYD_ITERATIONS,
                             f"voronoi Lloyd iterations of the random generators, 0..{MAX_LLOYD_ITERATIONS}"),
        "seed": (0, int, _non_negative, "voronoi generators' seed"),
        "scale": (None, NUMBER, _length_factor,
                  "length factor, 1e-6..1e6: voronoi (default: mean rest 1.388), file (default 1)"),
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
        "platform": (None, str, PLATFORMS,
                     "OpenMM platform; default: CPU for the native engine from 4 replicas (the same bits), else "
                     "Reference"),
        "precision": (None, str, ("single", "mixed", "double"), "OpenMM precision; default: the platform's"),
        "engine": (None, str, ENGINES, "native where built, else per-event (R = 1) or windowed"),
        "temperature": (0.0, NUMBER, _non_negative, "kT of the thermal noise (energy); 0: athermal"),
        "noise_seed": (None, int, _non_negative, "seed of the thermal noise; default run.seed"),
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
        "interval": (None, NUMBER, _positive, "area.csv row interval (default 0.1; 1.0 from 1000 replicas)"),
        "triangles": ([], (list, str), None, f"triangle areas to log: {INDEX_LIST}"),
        "springs": ([], (list, str), None, f"spring lengths to log: {INDEX_LIST}"),
        "trajectory_interval": (0.0, NUMBER, _non_negative, "DCD frame interval (0: no trajectory)"),
        "trajectory_t0": (False, bool, None, "also write a DCD frame at t = 0 (the equilibrated state)"),
    },
    "guards": {
        "max_area_factor": (20.0, NUMBER, _positive, "stop when area > factor x ground-state area"),
        "min_area_factor": (0.5, NUMBER, _positive, "stop when area < factor x ground-state area"),
        "max_inverted_time": (5.0, NUMBER, _positive, "stop when a triangle stays inverted this long"),
    },
}
#: Times that are counted in steps of integrator.dt.
STEP_TIMES = (("run", "equilibrate"), ("run", "duration"), ("run", "checkpoint_interval"), ("output", "interval"),
              ("output", "trajectory_interval"), ("excitations", "lifetime"), ("excitations", "start"))
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def show(value: Any, limit: int = 60) -> str:
    """``repr(value)`` for a message, cut to ``limit`` characters (and safe for any value)."""
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an int beyond sys.get_int_max_str_digits(), deep nesting
        text = f"<a {type(value).__name__} too large to show>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def key_name(*parts: Any) -> str:
    """A dotted key as a message shows it: bare parts as they are, others quoted (``run.'a b'``)."""
    return ".".join(p if isinstance(p, str) and _BARE_KEY.fullmatch(p) else show(p, 40) for p in parts)


def check_value(name: str, value: Any, types: Any, check: Any, what: str) -> Any:
    """``value`` checked against a schema entry (types, allowed values or range check), as a float for
    a number; SceneError naming ``name`` otherwise (``what`` is the key's description)."""
    if (isinstance(value, bool) and types is not bool) or not isinstance(value, types):
        expected = types.__name__ if isinstance(types, type) else " or ".join(t.__name__ for t in types)
        raise SceneError(f"{name} must be {expected} ({what}), got {show(value)}")
    if types is int and not INT64[0] <= value <= INT64[1]:
        raise SceneError(f"{name} must be a 64-bit integer, got {show(value)}")
    if types is NUMBER:
        value = finite(name, value)
    if isinstance(value, str) and not encodable(value):
        raise SceneError(f"{name} must be Unicode text (no lone surrogates), got {show(value)}")
    if isinstance(check, tuple) and value not in check:
        raise SceneError(f"{name} must be one of {', '.join(check)}, got {show(value)}")
    if callable(check) and not check(value):
        raise SceneError(f"{name} out of range ({what}): {show(value)}")
    return value


def finite(name: str, value: int | float) -> float:
    """``value`` as a finite float; SceneError naming ``name`` for NaN, inf or an int beyond float."""
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise SceneError(f"{name} must be finite, got {show(value)}")
    return number


def encodable(text: str) -> bool:
    """True when ``text`` encodes as UTF-8 (no lone surrogates)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def is_int(x: Any) -> bool:
    """An int that is not a bool."""
    return isinstance(x, int) and not isinstance(x, bool)


def is_number(x: Any) -> bool:
    """An int or float that is not a bool."""
    return isinstance(x, NUMBER) and not isinstance(x, bool)


#: The attribute type of a key of each SCHEMA type (a number is a float once checked; a list, a tuple).
_ATTRIBUTE_TYPES = {str: str, int: int, NUMBER: float, bool: bool, list: tuple, (list, str): tuple | str}


def _frozen(value: Any) -> Any:
    """A scene value with its lists (and theirs) as tuples."""
    return tuple(_frozen(v) for v in value) if isinstance(value, (list, tuple)) else value


def _thawed(value: Any) -> Any:
    """A section attribute with its tuples as lists again, as TOML and JSON hold it."""
    return [_thawed(v) for v in value] if isinstance(value, (list, tuple)) else value


def _section(name: str) -> type:
    """The frozen dataclass of section ``name`` of :data:`SCHEMA`: one attribute per key, in the
    table's order, its default the table's (a list as a tuple) and its docstring the table's
    descriptions."""
    fields, attributes = [], []
    for key, (default, types, _, what) in SCHEMA[name].items():
        kind = _ATTRIBUTE_TYPES[types]
        fields.append((key, kind if default is not None else kind | None, dataclasses.field(default=_frozen(default))))
        shown = "absent" if default is None else repr(_frozen(default))
        attributes.append(f"{key} : {getattr(kind, '__name__', 'tuple or str')}{' or None' * (default is None)}\n"
                          f"    {what} (default: {shown}).")
    cls = dataclasses.make_dataclass(f"{name.capitalize()}Section", fields, frozen=True)
    cls.__module__ = __name__
    cls.__doc__ = (f"The [{name}] section of a resolved scene, generated from :data:`SCHEMA` (lists as tuples; "
                   "None: absent).\n\nAttributes\n----------\n" + "\n".join(attributes))
    return cls


#: The section dataclass of each section of :data:`SCHEMA`, by name.
SECTIONS: dict[str, type] = {name: _section(name) for name in SCHEMA}
NetworkSection, ModelSection, PressureSection, IntegratorSection = (SECTIONS[name] for name in (
    "network", "model", "pressure", "integrator"))
RunSection, ExcitationsSection, OutputSection, GuardsSection = (SECTIONS[name] for name in (
    "run", "excitations", "output", "guards"))


@dataclasses.dataclass(frozen=True)
class Scene:
    """A resolved scene: one frozen section per table of :data:`SCHEMA`, its attributes the
    section's keys (``scene.run.replicas``, ``scene.pressure.feedback``), every one present
    (None for "absent") and checked. :func:`~openmm_shell.run.scenes.load_scene` builds it.

    Attributes
    ----------
    network, model, pressure, integrator, run, excitations, output, guards
        The sections (:data:`SECTIONS`).
    """

    network: NetworkSection
    model: ModelSection
    pressure: PressureSection
    integrator: IntegratorSection
    run: RunSection
    excitations: ExcitationsSection
    output: OutputSection
    guards: GuardsSection

    @classmethod
    def from_dict(cls, data: dict[str, dict[str, Any]]) -> Scene:
        """The scene of a resolved section -> key -> value dict (:meth:`to_dict`), not checked again
        (:func:`~openmm_shell.run.scenes.load_scene` checks one)."""
        return cls(**{name: SECTIONS[name](**{key: _frozen(value) for key, value in body.items()})
                      for name, body in data.items()})

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """section -> key -> value, lists as lists: the scene as TOML and JSON hold it
        (``scene.toml``, the summary, a checkpoint's identity)."""
        return {field.name: {key: _thawed(value) for key, value in vars(getattr(self, field.name)).items()}
                for field in dataclasses.fields(self)}

    def replace(self, **sections: dict[str, Any]) -> Scene:
        """This scene with some keys changed, by section: ``scene.replace(run={"replicas": 8})``. The
        values are not checked: ``load_scene(scene, overrides)`` checks them."""
        return dataclasses.replace(self, **{name: dataclasses.replace(getattr(self, name), **{
            key: _frozen(value) for key, value in values.items()}) for name, values in sections.items()})

    def physics(self, A0: float | None = None) -> ShellPhysics:
        """The physics the engines integrate: [model], pressure.value, the excitation of
        [excitations], integrator.dt and integrator.temperature, and the noise's seed
        integrator.noise_seed, or run.seed when the scene has none; with ``A0`` (the reference
        area, known after equilibrating) the feedback of pressure.feedback, without it none (the
        equilibration at constant p0)."""
        m, p, ex, integ = self.model, self.pressure, self.excitations, self.integrator
        feedback = None if A0 is None or p.feedback == "none" else PressureFeedback(p.feedback, p.value, A0, p.Amax)
        return ShellPhysics(mass=m.mass, spring_law=m.spring_law, spring_constant=m.spring_constant,
                            friction=m.friction, pressure=p.value, feedback=feedback,
                            excitation=Excitation(ex.length_factor, ex.stiffness, ex.lifetime), dt=integ.dt,
                            temperature=integ.temperature,
                            noise_seed=self.run.seed if integ.noise_seed is None else integ.noise_seed)
