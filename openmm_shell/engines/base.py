"""What every engine offers: one OpenMM ``Context`` holding R >= 1 shells of one network.

An engine is built with the network, the number of replicas R, an OpenMM platform, the physics
of a scene (:class:`~openmm_shell.model.physics.ShellPhysics`: mass, springs, friction, dt,
pressure or feedback, the excitation, the thermal noise) and one excitation timeline per
replica. It applies its timelines itself, per event or by windows, so that :meth:`Engine.step`
is all a run loop calls between two records. :meth:`Engine.advance` is the one loop that steps
an engine and records: the rows of a run's log, and a study's hook (:data:`RowHook`) at each row.
The run (:class:`~openmm_shell.run.runner.Run`) reads positions, areas and pressures from it and
keeps its state in checkpoints through :meth:`Engine.save_state` / :meth:`Engine.load_state`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.engines.records import RowRequest, Rows, flagged_replicas
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.forces import shell_system
from openmm_shell.model.geometry import area_magnitudes, spring_lengths, triangle_area_vectors
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, openmm_seed
from openmm_shell.model.network import ShellNetwork, stack_indices
from openmm_shell.model.physics import PAPER_PHYSICS, ShellPhysics
from openmm_shell.model.windows import ExcitationWindows
from openmm_shell.platforms import HOST_PLATFORMS, PRECISIONS

#: What a study sees at each row of :meth:`Engine.advance`: ``hook(engine, row)``, the engine at the
#: row's step and state, and the row recorded there (a :class:`Rows` of one row; None without a request).
RowHook = Callable[["Engine", "Rows | None"], None]


class Engine(ABC):
    """R independent shells of one network in one OpenMM Context.

    Parameters
    ----------
    network : ShellNetwork
    replicas : int
        R >= 1.
    platform : openmm.Platform
    properties : dict, optional
        Platform properties (e.g. ``{"Precision": "mixed"}``).
    physics : ShellPhysics
        m, the spring law and K, zeta, Delta, p or the per-replica feedback p_r = p(A_r)
        (Eqs. 12-13), K_ex and the length factor of an excitation (its lifetime is in the
        timelines), kT and the noise's seed. Default: the paper's, athermal.
    timelines : sequence of R ExcitationTimeline, optional
        Each replica's excitation actions, steps counted from 0. Default: none.

    Attributes
    ----------
    name : str
        The engine's name in scenes (``integrator.engine``) and summaries.
    physics : ShellPhysics
    context : openmm.Context
    windows : ExcitationWindows
        The timelines' excited intervals.
    step_count : int
        Steps taken since t = 0.
    """

    name = ""

    def __init__(self, network: ShellNetwork, replicas: int, platform: mm.Platform,
                 properties: dict[str, str] | None = None, *, physics: ShellPhysics = PAPER_PHYSICS,
                 timelines: Sequence[ExcitationTimeline] = ()) -> None:
        if not (isinstance(replicas, int) and replicas >= 1):
            raise ValueError(f"replicas must be an integer >= 1, got {replicas!r}")
        if timelines and len(timelines) != replicas:
            raise ValueError(f"timelines: need one per replica ({replicas}), got {len(timelines)}")
        self.network, self.replicas, self.physics = network, replicas, physics
        self.timelines = (list(timelines)
                          or [ExcitationTimeline.from_onsets(np.empty((0, 2)), 1.0, physics.dt)] * replicas)
        self.windows = ExcitationWindows.from_timelines(self.timelines, network.n_springs)
        self.step_count = 0
        self._triangles = stack_indices(network.triangles, replicas, network.n_vertices)
        self.context: mm.Context  # set by the subclass

    # --- identity ----------------------------------------------------------------------------
    @property
    def platform_name(self) -> str:
        """The platform the Context runs on (read from the Context)."""
        return self.context.getPlatform().getName()

    @property
    def precision(self) -> str:
        """The Context's precision: its ``Precision`` property, or what the platform computes in
        (Reference: double; CPU: mixed, single-precision forces and double integration)."""
        platform = self.context.getPlatform()
        if "Precision" in platform.getPropertyNames():
            return platform.getPropertyValue(self.context, "Precision")
        return PRECISIONS[platform.getName()][0] if platform.getName() in PRECISIONS else "unknown"

    def counters(self) -> dict[str, Any]:
        """Engine-specific counts for the run's summary (host calls, uploads, actions)."""
        return {}

    # --- state -------------------------------------------------------------------------------
    def _particles(self, positions: np.ndarray) -> np.ndarray:
        """(R*N, 3) shell positions from (N, 3) or (R, N, 3)."""
        n = self.network.n_vertices
        return np.broadcast_to(positions, (self.replicas, n, 3)).reshape(-1, 3)

    def set_state(self, positions: np.ndarray, velocities: np.ndarray | None = None) -> None:
        """Positions (N, 3) or (R, N, 3) and velocities v(-dt/2) (default 0) of the shells, nm
        and nm/ps (an (N, 3) array is copied to every replica)."""
        x = self._particles(positions)
        self.context.setPositions(x)
        self.context.setVelocities(np.zeros_like(x) if velocities is None else self._particles(velocities))

    def _shells(self, values: np.ndarray) -> np.ndarray:
        rn = self.replicas * self.network.n_vertices
        return np.asarray(values[:rn]).reshape(self.replicas, -1, 3)

    def positions(self) -> np.ndarray:
        """Shell positions x(n dt), (R, N, 3) float64, nm."""
        return self._shells(self.context.getState(getPositions=True).getPositions(asNumpy=True)._value)

    def velocities(self) -> np.ndarray:
        """Shell velocities v((n - 1/2) dt), (R, N, 3) float64, nm/ps."""
        return self._shells(self.context.getState(getVelocities=True).getVelocities(asNumpy=True)._value)

    def area_vectors(self, positions: np.ndarray) -> np.ndarray:
        """Outward area vectors a_i n_i of every triangle for positions (R, N, 3): (R, T, 3) float64."""
        return triangle_area_vectors(positions.reshape(-1, 3), self._triangles).reshape(self.replicas, -1, 3)

    def triangle_areas(self, area_vectors: np.ndarray) -> np.ndarray:
        """Triangle areas a_i = ``|a_i n_i|`` from :meth:`area_vectors` (R, T, 3): (R, T) float64, length^2
        (:func:`~openmm_shell.model.geometry.area_magnitudes`, as the area reporter computes them)."""
        return area_magnitudes(area_vectors)

    def areas(self) -> np.ndarray:
        """Total area A_r of each replica now (Eq. 2): (R,) float64, length^2."""
        return self.triangle_areas(self.area_vectors(self.positions())).sum(axis=1)

    def n_excited(self, steps: np.ndarray) -> np.ndarray:
        """Excited springs of each replica at ``steps`` (S,) by the timelines: (S, R) int64."""
        return self.windows.n_excited(self.replicas, self.network.n_springs, steps)

    def row_values(self, area_vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Total area A_r and pressure p_r of each replica for a logged row at the current positions,
        given their :meth:`area_vectors` (R, T, 3): two (R,) float64 arrays, length^2 and energy /
        length^3. Here the sum of :meth:`triangle_areas` and :meth:`pressures`, the pressure the
        engine's force applies (read from its Context), not a law of that sum."""
        return self.triangle_areas(area_vectors).sum(axis=1), self.pressures()

    @abstractmethod
    def pressures(self) -> np.ndarray:
        """The pressure of each replica at the current positions, the one the next step's force
        uses (p, or p(A_r) with feedback): (R,) float64, energy / length^3, read from the engine's
        Context (where its force takes it), not a law evaluated on the host."""

    @abstractmethod
    def step(self, n_steps: int) -> None:
        """Advance every replica ``n_steps`` steps, applying the excitation timelines on the way."""

    # --- records -----------------------------------------------------------------------------
    def row(self, request: RowRequest) -> Rows:
        """One row of the current state (:mod:`~openmm_shell.engines.records`), computed on the host
        from the positions: their :meth:`area_vectors`, :meth:`row_values` and the requested
        triangle areas and spring lengths."""
        positions = self.positions()
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # a diverging shell: the guards say so
            vectors = self.area_vectors(positions)
            areas, pressures = self.row_values(vectors)
            triangles = self.triangle_areas(vectors[:, request.triangles])
            springs = spring_lengths(positions, self.network.springs[request.springs])
            flagged = flagged_replicas(positions, vectors, areas, pressures, request, self.network.triangles)
        return Rows(np.array([self.step_count]), areas[None], pressures[None], flagged[None], triangles[None],
                    springs[None])

    def advance(self, n_steps: int, interval: int, request: RowRequest | None, hook: RowHook | None = None, *,
                origin: int = 0) -> Rows:
        """Take ``n_steps`` steps, stopping whenever the step count reaches ``origin`` plus a multiple of
        ``interval`` (a run's rows: multiples of its output interval) to record a :meth:`row` of
        ``request`` (none when it is None) and to call ``hook(self, row)`` (``row`` None without a
        request), when given. This is the one loop that steps an engine and records what a run or a
        study needs.

        Without a hook, the stepping stops after the first row with a flagged replica, so that the
        caller can check that row in full with the engine at its positions. A hook is called with
        the engine at its row's state (it reads the positions, checks what it must: the guard raises)
        and the stepping goes on. An OpenMMException from a step or a row (a NaN position refused)
        ends the stepping: it comes back as the rows' ``error``; an exception from the hook is
        raised (the rows before it are lost)."""
        rows, target = [], self.step_count + n_steps
        while self.step_count < target:
            try:
                self.step(min(target, origin + ((self.step_count - origin) // interval + 1) * interval)
                          - self.step_count)
                if (self.step_count - origin) % interval:
                    continue
                row = None if request is None else self.row(request)
            except mm.OpenMMException as exc:
                return Rows.join(rows, self.replicas, request, exc)
            if row is not None:
                rows.append(row)
            if hook is not None:
                hook(self, row)
            elif row is not None and row.flagged.any():
                break
        return Rows.join(rows, self.replicas, request)

    @abstractmethod
    def save_state(self) -> dict[str, Any]:
        """Everything that continues the run exactly, as JSON-ready values."""

    @abstractmethod
    def load_state(self, state: dict[str, Any]) -> None:
        """Continue from :meth:`save_state` of an engine built with the same arguments."""


def wait_for_device(context: mm.Context) -> None:
    """Return when every step queued in ``context`` has run: GPU platforms (OpenCL, CUDA) queue
    their kernels and return at once, so a timer must wait for them (by reading the energy, one
    force evaluation). Reference and CPU run each step before returning: nothing to wait for."""
    if context.getPlatform().getName() not in HOST_PLATFORMS:
        context.getState(getEnergy=True)


def equilibrated_shell(network: ShellNetwork, steps: int, platform: mm.Platform,
                       properties: dict[str, str] | None = None, *, physics: ShellPhysics = PAPER_PHYSICS,
                       monitor: Callable[[int, np.ndarray], None] | None = None,
                       monitor_steps: Sequence[int] = ()) -> tuple[np.ndarray, np.ndarray]:
    """One shell of ``physics`` relaxed at its constant pressure (and kT, with its noise) for
    ``steps`` steps from its ground state, in a Context of its own: positions (N, 3) nm and
    velocities v(-dt/2) (N, 3) nm/ps. Every engine starts its replicas from it; the feedback and
    the excitation of ``physics`` are not used.

    ``monitor(step, positions)``, when given, is called at each of ``monitor_steps`` below ``steps``
    and at ``steps`` (positions (N, 3) nm): for a progress bar and the steady-state check."""
    p = physics
    system = shell_system(network, p.mass, p.spring_law, p.spring_constant, p.pressure)
    integrator = FrictionLeapfrogIntegrator(p.dt, p.friction, temperature=p.temperature, noise_seed=p.noise_seed)
    if p.temperature > 0:
        integrator.setRandomNumberSeed(openmm_seed(p.noise_seed, stream=1))
    context = mm.Context(system, integrator, platform, properties or {})
    context.setPositions(network.positions)
    advance_monitored(integrator.step, lambda: np.asarray(context.getState(getPositions=True)
                                                          .getPositions(asNumpy=True)._value),
                      steps, monitor, monitor_steps)
    state = context.getState(getPositions=True, getVelocities=True)
    return (np.asarray(state.getPositions(asNumpy=True)._value),
            np.asarray(state.getVelocities(asNumpy=True)._value))


def relaxed_on(engine: Engine, steps: int, monitor: Callable[[int, np.ndarray], None] | None = None,
               monitor_steps: Sequence[int] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Replica 0 of ``engine`` after ``steps`` more steps from its state: positions (N, 3) nm and
    velocities v(-dt/2) (N, 3) nm/ps, with ``monitor`` as in :func:`equilibrated_shell`. An
    engine built without feedback or timelines relaxes at constant pressure, as
    :func:`equilibrated_shell` does on the Custom* forces."""
    advance_monitored(engine.step, lambda: engine.positions()[0], steps, monitor, monitor_steps)
    return engine.positions()[0], engine.velocities()[0]


def advance_monitored(advance: Callable[[int], None], positions: Callable[[], np.ndarray], steps: int,
                      monitor: Callable[[int, np.ndarray], None] | None, monitor_steps: Sequence[int]) -> None:
    """``advance(n)`` through ``steps`` steps, calling ``monitor(step, positions())`` at each of
    ``monitor_steps`` below ``steps`` and at ``steps`` (when a monitor is given)."""
    done = 0
    for stop in sorted({s for s in monitor_steps if 0 < s < steps} | {steps}) if monitor else [steps]:
        advance(stop - done)
        done = stop
        if monitor is not None:
            monitor(done, positions())
