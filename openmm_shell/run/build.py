"""From a scene to the parts of its run: the platform, the excitation timelines, the guards,
the equilibrated shell, A0 and the engine."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from functools import partial

import numpy as np
import openmm as mm

from openmm_shell.engines import ENGINES, Engine, equilibrated_shell, relaxed_on
from openmm_shell.engines.windowed import platform_slots
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.integrator import NATIVE_SEED_LIMIT, openmm_seed
from openmm_shell.model.network import ShellNetwork
from openmm_shell.run.files import RunError
from openmm_shell.run.guards import ShellGuard
from openmm_shell.run.progress import progress_bar
from openmm_shell.run.schedules import replica_onsets
from openmm_shell.run.schema import GuardsSection, Scene
from openmm_shell.run.steady import check_window


def steps_of(time_: float, dt: float) -> int:
    """Number of steps in ``time_`` at step ``dt`` (rounded to the nearest step)."""
    return int(round(time_ / dt))


def create_platform(scene: Scene) -> tuple[mm.Platform, dict[str, str]]:
    """The scene's OpenMM platform and its properties (:func:`openmm_platform`): a run creates it
    once and hands it to :func:`equilibrate` and :func:`create_engine`."""
    return openmm_platform(scene.integrator.platform, scene.integrator.precision)


def openmm_platform(name: str, precision: str) -> tuple[mm.Platform, dict[str, str]]:
    """The named OpenMM platform and its properties (Precision where the platform has one);
    RunError naming integrator.platform when OpenMM has no such platform here."""
    try:
        platform = mm.Platform.getPlatformByName(name)
    except Exception:  # OpenMM raises a bare Exception for an unknown platform
        available = [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]
        raise RunError(f"integrator.platform {name!r} is not available here (available: {', '.join(available)})"
                       ) from None
    properties = {"Precision": precision} if "Precision" in platform.getPropertyNames() else {}
    return platform, properties


def scene_guard(guards: GuardsSection, network: ShellNetwork) -> ShellGuard:
    """The run-time checks of a scene's [guards] section (area bounds relative to the ground
    state)."""
    ground = network.total_area()
    return ShellGuard(network, guards.min_area_factor * ground, guards.max_area_factor * ground,
                      guards.max_inverted_time)


def logged_indices(scene: Scene, network: ShellNetwork) -> dict[str, np.ndarray]:
    """The triangles and springs whose areas and lengths [output] asks for, as int64 arrays."""
    picked = {"triangles": scene.output.triangles, "springs": scene.output.springs}
    return {k: np.arange(n) if picked[k] == "all" else np.asarray(picked[k], dtype=np.int64)
            for k, n in (("triangles", network.n_triangles), ("springs", network.n_springs))}


def area_reference(scene: Scene, steady_area: float) -> dict[str, float]:
    """``{"steady_area", "A0"}`` from the area measured at t = 0: A0 is pressure.A0 when given,
    else that area; with feedback, refuses Amax <= A0 (known only after equilibrating)."""
    p = scene.pressure
    A0 = steady_area if p.A0 is None else p.A0
    if p.feedback != "none" and not p.Amax > A0:
        raise RunError(f"pressure.Amax = {p.Amax!r} must exceed A0 = {A0!r}")
    return {"steady_area": steady_area, "A0": A0}


def timelines(scene: Scene, network: ShellNetwork) -> list[ExcitationTimeline]:
    """Each replica's excitation actions on the step grid (replica 0: the scene's seed)."""
    lifetime, dt = scene.excitations.lifetime, scene.integrator.dt
    return [ExcitationTimeline.from_onsets(o, lifetime, dt) for o in replica_onsets(scene, network.n_springs)]


def equilibrate(scene: Scene, network: ShellNetwork, progress: bool = False,
                samples: list[tuple[float, float]] | None = None,
                platform: tuple[mm.Platform, dict[str, str]] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The shell relaxed at constant p0 for [run] equilibrate from its ground state: positions
    (N, 3) nm and velocities (N, 3) nm/ps, the start of every replica.

    A native run relaxes one shell on the native engine on the run's platform (its noise from the
    equilibration's own stream, :func:`~openmm_shell.model.integrator.openmm_seed` stream 1); the
    other engines relax it on the Custom* forces (:func:`~openmm_shell.engines.equilibrated_shell`).

    With ``progress``, a progress bar on stderr; ``samples``, when given, receives (time, total area)
    pairs along the way, among them those that :func:`~openmm_shell.run.steady.steady_state` needs.
    ``platform``: the run's :func:`create_platform` (default: created here)."""
    dt = scene.integrator.dt
    steps = steps_of(scene.run.equilibrate, dt)
    relax = _relaxation(scene, network, create_platform(scene) if platform is None else platform)
    if not (progress or samples is not None):
        return relax(steps)
    bar = progress_bar(steps, dt, enabled=progress, desc=f"equilibrating, t = {steps * dt:g}")
    stops = {*range(max(100, steps // 100), steps, max(100, steps // 100)),
             steps - steps_of(check_window(scene.run.equilibrate), dt)}

    def monitor(step: int, positions: np.ndarray) -> None:
        if samples is not None:
            samples.append((step * dt, network.total_area(positions)))
        bar.update(step - bar.n)

    try:
        return relax(steps, monitor=monitor, monitor_steps=sorted(stops))
    finally:
        bar.close()


def _relaxation(scene: Scene, network: ShellNetwork,
                choice: tuple[mm.Platform, dict[str, str]]) -> Callable[..., tuple[np.ndarray, np.ndarray]]:
    """``relax(steps, monitor=..., monitor_steps=...)`` of :func:`equilibrate` on the run's engine
    and platform."""
    platform, properties = choice
    physics = scene.physics()
    if scene.integrator.engine != "native":
        return partial(equilibrated_shell, network, platform=platform, properties=properties, physics=physics)
    if physics.temperature > 0:  # the equilibration's own noise (the seed is unused at kT = 0)
        physics = dataclasses.replace(physics, noise_seed=openmm_seed(physics.noise_seed, stream=1,
                                                                      limit=NATIVE_SEED_LIMIT))
    return partial(relaxed_on, ENGINES["native"](network, 1, platform, properties, physics=physics))


def create_engine(scene: Scene, network: ShellNetwork, A0: float, schedule: list[ExcitationTimeline],
                  platform: tuple[mm.Platform, dict[str, str]] | None = None) -> Engine:
    """The scene's engine with its physics, the feedback around ``A0`` and one timeline per replica,
    on ``platform`` (the run's :func:`create_platform`; default: created here)."""
    name = scene.integrator.engine
    options = {}
    if name == "windowed":  # every window held from the start on GPUs, 2 per bond reloaded elsewhere
        options["slots"] = platform_slots(scene.integrator.platform)
    return ENGINES[name](network, scene.run.replicas, *(create_platform(scene) if platform is None else platform),
                         physics=scene.physics(A0),
                         timelines=schedule, **options)
