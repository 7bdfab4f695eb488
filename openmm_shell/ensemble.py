"""Ensembles: R independent shells in one OpenMM Context, each with its own excitations,
feedback pressure and logs.

Layout. Replica r owns shell particles ``r*N .. r*N + N - 1`` and one *probe* particle
``R*N + r``. The replicas share one origin: no force couples two replicas, and superposing
them keeps coordinates small, so that the per-triangle terms of -3pV (which grow as |r|^2 and
cancel over a closed surface) lose no precision on single/mixed-precision GPUs.

Feedback on the device. The probe is a scratch register in the positions array. Its x
coordinate holds the replica's pressure p_r, read by the hydrostatic force: energy -3 p_r V_r
over the replica's triangles with p_r = x of the probe entering through :func:`frozen` (value
kept, derivative 0), so the force on the shell is exactly p_r sum a_i n_i of Eq. (1) and the
probe feels nothing (at rest, it stays put). A read-out in force group
:data:`~openmm_shell.forces.AREA_GROUP`, energy -x_probe * frozen(A_r), puts the replica's area
A_r into the probe's x force component and pushes no shell. After each drift the integrator
writes p_r = p(A_r) (Eqs. 12-13) from that force into the probe, for the next step's force:
each replica's pressure follows its own area, and no value leaves the device. (A conservative
energy of A and V cannot do this: any E(A, V) with dE/dV = -3 p(A) has dE/dA != 0.)

Excitations on the device. A spring's constant and rest length switch with step functions of
the clock ``ensemble_clock`` (a context parameter the integrator advances by one each step)
between the unexcited K, l_eq and the excited K_ex, f l_eq inside windows [on, off) (steps)
held in per-bond parameters: ``slots`` windows per bond, its k-th window in slot k % slots.
The run goes in chunks; at a chunk's start every bond whose windows in the chunk are not all
held is reloaded with its next ``slots`` windows (one ``setBondParameters``), and one
``updateParametersInContext`` uploads them, so a bond costs a host call per ``slots``
excitations, not per event. A chunk ends early at a window its bond cannot hold. The force at
step n uses the windows active at step n, as
:class:`~openmm_shell.excitations.ExcitationReporter` does. The clock counts from an epoch that
restarts every :data:`EPOCH_STEPS`, so that it stays an exact integer in single precision.

Checkpoints. OpenMM checkpoints hold no per-bond parameters, so :meth:`Ensemble.save_state`
adds the window bookkeeping (epoch, chunk end, which windows each bond holds) to the Context
checkpoint, and :meth:`Ensemble.load_state` re-uploads those windows: a resumed run continues
bit for bit on the Reference platform.

Seeds. Replica 0 draws its excitations from the scene's seed (the single run's sequence);
replica r >= 1 from ``numpy.random.SeedSequence(seed, spawn_key=(REPLICA_KEY, r))``, independent
of the others and of R.
"""

from __future__ import annotations

import base64
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import SimpleNamespace
from typing import IO, Any

import numpy as np
import openmm as mm

from openmm_shell.analysis import DecayFit, decay_time_with_error, simultaneous_excitations
from openmm_shell.excitations import EXCITE, RESTORE, Excitation, ExcitationTimeline
from openmm_shell.forces import (
    AREA_EXPRESSION,
    AREA_GROUP,
    DYNAMICS_GROUP,
    HYDROSTATIC_ENERGY,
    PRESSURE,
    REST_LENGTH,
    SPRING_ENERGIES,
    STIFFNESS,
    shell_system,
)
from openmm_shell.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.network import ShellNetwork, fullerene, spring_lengths, triangle_areas
from openmm_shell.reference import ReferenceShell, hydrostatic_forces, spring_forces
from openmm_shell.reporters import BlowUpError, ProgressReporter
from openmm_shell.run import (
    RunError,
    area_reference,
    create_platform,
    excitation_onsets,
    logged_indices,
    prepare_directory,
    refuse_occupied,
    resumable_checkpoint,
    scene_guard,
    steps_of,
    trim_partial_line,
    versions,
    write_atomic,
)
from openmm_shell.scenes import PLATFORMS, PRECISIONS, load_scene, scene_network

#: Context parameter: steps since the current epoch began (see :class:`Ensemble`).
CLOCK = "ensemble_clock"
#: Default epoch: the clock and the windows' steps stay below 2^22 + a chunk + the lookahead of
#: the held windows, integers that float32 (24-bit mantissa) holds exactly.
EPOCH_STEPS = 2**22
#: Global parameters of the ensemble springs: unexcited K, excited K_ex and l_eq factor.
SPRING_CONSTANT, EXCITED_STIFFNESS, LENGTH_FACTOR = "ensemble_k", "ensemble_k_excited", "ensemble_length_factor"
#: Per-DOF integrator variable: 1 on each probe's x DOF, else 0.
PRESSURE_DOF = "ensemble_pressure_dof"
#: x * 2^60 is an integer for every double |x| >= 2^-8 (and every float |x| >= 2^-37), so
#: floor(x * 2^60) / 2^60 is x itself (else within 2^-60) with derivative 0 (see :func:`frozen`).
_FREEZE = float(2**60)
#: First spawn-key element of the replicas' seeds (see :func:`replica_seeds`).
REPLICA_KEY = 0x7265706C  # "repl"
#: The paper's excitation: l_eq -> 0.5 l_eq, K -> 10, t_r = 1.
PAPER_EXCITATION = Excitation()
#: Platforms where an ensemble run holds every window from the start (no host work per event).
GPU_PLATFORMS = ("CUDA", "OpenCL")
#: Run-directory files of an ensemble run.
ENSEMBLE_FILES = ("scene.toml", "area.csv", "events.csv", "summary.json", "checkpoint.json")


# --- seeds and excitation windows ------------------------------------------------------------
def replica_seeds(seed: int, replicas: int) -> list[np.random.SeedSequence]:
    """Seeds of R replicas: ``SeedSequence(seed)`` for replica 0 (the single run's sequence),
    ``SeedSequence(seed, spawn_key=(REPLICA_KEY, r))`` for replica r >= 1.

    Distinct spawn keys give independent streams; replica r's seed does not depend on R. The
    key :data:`REPLICA_KEY` keeps them apart from the children (0,), (1,), ... that a single
    run's schedule may spawn from its own seed (non-periodic onsets do)."""
    if replicas < 1:
        raise ValueError(f"replicas must be >= 1, got {replicas!r}")
    return [np.random.SeedSequence(seed)] + [np.random.SeedSequence(seed, spawn_key=(REPLICA_KEY, r))
                                             for r in range(1, replicas)]


def replica_onsets(scene: dict[str, dict[str, Any]], n_springs: int) -> list[np.ndarray]:
    """Each replica's excitation onsets, (K_r, 2) float64 rows of (time, spring), drawn as
    :func:`openmm_shell.run.excitation_onsets` does for one run, from :func:`replica_seeds`."""
    onsets = []
    for seed in replica_seeds(scene["run"]["seed"], scene["run"]["replicas"]):
        onsets.append(excitation_onsets({**scene, "run": {**scene["run"], "seed": seed}}, n_springs))
    return onsets


def _merged_events(timelines: Sequence[ExcitationTimeline]) -> tuple[np.ndarray, ...]:
    """All replicas' actions in time order (then replica): steps, replicas, springs, actions."""
    parts = [(t.steps, np.full(len(t), r), t.springs, t.actions) for r, t in enumerate(timelines)]
    steps, replicas, springs, actions = (np.concatenate([p[k] for p in parts] + [np.empty(0, d)])
                                         for k, d in enumerate((np.int64, np.int64, np.int64, str)))
    order = np.argsort(steps, kind="stable")
    return steps[order], replicas[order], springs[order], actions[order]


@dataclass(frozen=True)
class ExcitationWindows:
    """The excitation windows of all replicas: bond ``r * M + s`` (spring s of replica r) is
    excited for the steps n with ``on <= n < off``.

    Attributes
    ----------
    bonds, on, off : (K,) int64 arrays, sorted by bond, then by ``on`` (a bond's windows are
        disjoint, so its k-th window is row ``first(bond) + k``)
    """

    bonds: np.ndarray
    on: np.ndarray
    off: np.ndarray

    @classmethod
    def from_timelines(cls, timelines: Sequence[ExcitationTimeline], n_springs: int) -> ExcitationWindows:
        """Windows from each replica's timeline (an ``excite`` opens one, the spring's next
        ``restore`` closes it; ``extend`` only lengthens it)."""
        bonds, on, off = [np.empty(0, np.int64)], [np.empty(0, np.int64)], [np.empty(0, np.int64)]
        for r, t in enumerate(timelines):
            opened, closed = t.actions == EXCITE, t.actions == RESTORE
            first = np.lexsort((t.steps[opened], t.springs[opened]))  # pair them spring by spring
            last = np.lexsort((t.steps[closed], t.springs[closed]))
            bonds.append(r * n_springs + t.springs[opened][first])
            on.append(t.steps[opened][first])
            off.append(t.steps[closed][last])
        bonds, on, off = (np.concatenate(a) for a in (bonds, on, off))
        order = np.lexsort((on, bonds))
        return cls(bonds[order], on[order], off[order])

    @cached_property
    def _by_on(self) -> np.ndarray:
        return np.argsort(self.on, kind="stable")

    @cached_property
    def ordinal(self) -> np.ndarray:
        """(K,) int64: k for a bond's k-th window."""
        return np.arange(len(self.bonds)) - np.searchsorted(self.bonds, self.bonds)

    def count(self, bonds: np.ndarray) -> np.ndarray:
        """Number of windows of each of ``bonds`` (B,): (B,) int64."""
        return np.searchsorted(self.bonds, bonds, side="right") - np.searchsorted(self.bonds, bonds)

    @cached_property
    def most_per_bond(self) -> int:
        """The largest number of windows of one bond (0 without windows)."""
        return int(np.max(self.ordinal, initial=-1)) + 1

    @cached_property
    def longest(self) -> int:
        """Steps of the longest window (0 without windows)."""
        return int(np.max(self.off - self.on, initial=0))

    def _overlapping(self, first: int, last: int) -> np.ndarray:
        """Rows of the windows with on <= last and off > first, in (bond, on) order."""
        on = self.on[self._by_on]
        lo, hi = np.searchsorted(on, [first - self.longest, last], side="right")
        rows = np.sort(self._by_on[lo:hi])
        return rows[self.off[rows] > first]

    def plan(self, start: int, max_steps: int, slots: int, loaded_lo: np.ndarray,
             loaded_hi: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
        """What to load for the chunk that starts at step ``start``.

        Each bond has ``slots`` slots; its k-th window lives in slot k % slots, and bond b holds
        its windows ``loaded_lo[b] <= k < loaded_hi[b]``. A bond whose windows in the chunk are
        not all held is reloaded with its first unexpired window and the ones after it (up to
        ``slots``); the chunk ends at ``start + max_steps``, or earlier at the onset of a window
        that its bond cannot hold.

        Returns
        -------
        end : int
            First step after the chunk.
        bonds : (B,) int64 array
            Bonds to reload, sorted.
        first : (B,) int64 array
            Their first window to hold (ordinal).
        """
        rows = self._overlapping(start, start + max_steps - 1)
        if len(rows) == 0:
            return start + max_steps, np.empty(0, np.int64), np.empty(0, np.int64)
        bonds, k = self.bonds[rows], self.ordinal[rows]
        starts = np.flatnonzero(np.r_[True, bonds[1:] != bonds[:-1]])  # one group of rows per bond
        group = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(rows)]))
        missing = (k < loaded_lo[bonds]) | (k >= loaded_hi[bonds])
        reload = np.add.reduceat(missing, starts) > 0
        held_hi = np.where(reload[group], k[starts][group] + slots, loaded_hi[bonds])
        end = int(min(start + max_steps, np.min(self.on[rows][k >= held_hi], initial=start + max_steps)))
        return end, bonds[starts][reload], k[starts][reload]

    def slot_values(self, bonds: np.ndarray, first: np.ndarray, slots: int, origin: int) -> np.ndarray:
        """Per-bond parameters holding windows ``first .. first + slots - 1`` of ``bonds``:
        (B, 2 * slots) float64, (on, off) of slot j at columns 2j, 2j + 1 in steps from
        ``origin``; a slot without a window holds the empty window (-1, -1)."""
        values = np.full((len(bonds), 2 * slots), -1.0)
        start, count = np.searchsorted(self.bonds, bonds), self.count(bonds)
        for j in range(slots):
            k = first + j
            has = k < count
            row, slot = start[has] + k[has], k[has] % slots
            values[np.flatnonzero(has), 2 * slot] = self.on[row] - origin
            values[np.flatnonzero(has), 2 * slot + 1] = self.off[row] - origin
        return values

    def n_excited(self, replicas: int, n_springs: int, steps: np.ndarray) -> np.ndarray:
        """Number of excited springs of each replica at ``steps`` (S,) int: (S, R) int64."""
        steps = np.asarray(steps, dtype=np.int64)
        near = self._overlapping(int(steps.min()), int(steps.max()))
        span = int(max(np.max(self.off[near], initial=0), steps.max())) + 1
        keys = (self.bonds[near] // n_springs) * span  # replica r's windows lie in [r*span, (r+1)*span)
        times = np.arange(replicas)[None, :] * span + steps[:, None]
        return simultaneous_excitations(keys + self.on[near], self.off[near] - self.on[near], times)


# --- forces, integrator, context -------------------------------------------------------------
def stack_indices(index: np.ndarray, replicas: int, n_vertices: int) -> np.ndarray:
    """Vertex indices (K, c) of one shell repeated for R replicas: (R*K, c) int64, replica r's
    rows offset by r * n_vertices (springs (M, 2), triangles (T, 3))."""
    index = np.asarray(index, dtype=np.int64)
    return (index[None] + n_vertices * np.arange(replicas)[:, None, None]).reshape(-1, index.shape[1])


def ensemble_springs(network: ShellNetwork, replicas: int, spring_law: str, spring_constant: float,
                     excitation: Excitation, slots: int = 2) -> mm.CustomBondForce:
    """The springs of R replicas with device-side excitation windows.

    Bond ``r * M + s`` is spring s of replica r, with per-bond parameters (l_eq, on_0, off_0,
    ..., on_{slots-1}, off_{slots-1}). Inside a window (``on_k <= clock < off_k``) the spring
    has K_ex and ``length_factor * l_eq``, else K and l_eq: the energy of Eq. (8) (or Eq. 3)
    from :data:`~openmm_shell.forces.SPRING_ENERGIES` with those values.
    """
    if not (isinstance(slots, int) and slots >= 1):
        raise ValueError(f"slots must be an integer >= 1, got {slots!r}")
    if spring_law not in SPRING_ENERGIES:
        raise ValueError(f"spring_law must be one of {sorted(SPRING_ENERGIES)}, got {spring_law!r}")
    inside = "+".join(f"step({CLOCK}-on{k})*(1-step({CLOCK}-off{k}))" for k in range(slots))
    force = mm.CustomBondForce(f"{SPRING_ENERGIES[spring_law]}; {STIFFNESS}=select(w, {EXCITED_STIFFNESS}, "
                               f"{SPRING_CONSTANT}); {REST_LENGTH}=l_eq*select(w, {LENGTH_FACTOR}, 1); w={inside}")
    for name, value in ((CLOCK, 0.0), (SPRING_CONSTANT, spring_constant), (EXCITED_STIFFNESS, excitation.stiffness),
                        (LENGTH_FACTOR, excitation.length_factor)):
        force.addGlobalParameter(name, float(value))
    force.addPerBondParameter("l_eq")
    for k in range(slots):
        force.addPerBondParameter(f"on{k}")
        force.addPerBondParameter(f"off{k}")
    idle = [-1.0] * (2 * slots)
    pairs = stack_indices(network.springs, replicas, network.n_vertices)
    for (a, b), rest in zip(pairs.tolist(), np.tile(network.rest_lengths, replicas).tolist(), strict=True):
        force.addBond(a, b, [rest] + idle)
    force.setName("EnsembleSprings")
    force.setForceGroup(DYNAMICS_GROUP)
    return force


def frozen(name: str) -> str:
    """An expression equal to the variable ``name`` whose derivative is 0: forces do not flow
    through it. The area read-out uses it so that the shells feel nothing, the hydrostatic force
    so that the probe feels nothing."""
    return f"floor({name}*{_FREEZE!r})/{_FREEZE!r}"


def _replica_triangles(network: ShellNetwork, replicas: int, expression: str, group: int,
                       name: str) -> mm.CustomCompoundBondForce:
    """A 4-particle compound bond per triangle of each replica: its 3 vertices, then its probe."""
    force = mm.CustomCompoundBondForce(4, expression)
    triangles = stack_indices(network.triangles, replicas, network.n_vertices)
    probes = replicas * network.n_vertices + np.repeat(np.arange(replicas), network.n_triangles)
    for particles in np.column_stack([triangles, probes]).tolist():
        force.addBond(particles, [])
    force.setName(name)
    force.setForceGroup(group)
    return force


def ensemble_hydrostatic(network: ShellNetwork, replicas: int) -> mm.CustomCompoundBondForce:
    """-3 p_r V_r of each replica (Eq. 1 as in :func:`~openmm_shell.forces.hydrostatic_force`)
    with p_r the x coordinate of the replica's probe particle (frozen: no force on the probe)."""
    return _replica_triangles(network, replicas, f"{HYDROSTATIC_ENERGY.replace(PRESSURE, 'p_r')}; p_r={frozen('x4')}",
                              DYNAMICS_GROUP, "EnsembleHydrostatic")


def ensemble_area(network: ShellNetwork, replicas: int) -> mm.CustomCompoundBondForce:
    """Area read-out in :data:`~openmm_shell.forces.AREA_GROUP`: energy -x_probe * A_r, so the
    x force on replica r's probe is its total area A_r (Eq. 2) and the shells feel nothing."""
    expression = f"-x4*{frozen('area')}; area={AREA_EXPRESSION}"
    return _replica_triangles(network, replicas, expression, AREA_GROUP, "EnsembleArea")


class EnsembleIntegrator(FrictionLeapfrogIntegrator):
    """The friction leapfrog of Eqs. (5)-(6) for every replica, then per-replica feedback
    (Eqs. 12-13) written into the probes, then the excitation clock.

    Each step: v <- exp(-gamma dt) v + exp(-gamma dt / 2) dt f0 / m and x <- x + dt v (the
    probes feel no force and rest, so they stay put); with feedback, probe x <- p(A_r) of the new
    positions from the area read-out ``f1`` (the pressure of the next step's force; the
    first one is written by :meth:`Ensemble.set_state`); clock <- clock + 1. Call
    :meth:`mark_probes` once the Context exists.

    Parameters
    ----------
    dt, friction : float
        Delta and zeta, as for :class:`~openmm_shell.integrator.FrictionLeapfrogIntegrator`.
    feedback : PressureFeedback, optional
        The same law for every replica, each driven by its own area.
    """

    def __init__(self, dt: float, friction: float, feedback: PressureFeedback | None = None) -> None:
        super().__init__(dt, friction)
        self._feedback = feedback  # setFeedback/getFeedback of the base class act on the globals below
        self.addPerDofVariable(PRESSURE_DOF, 0.0)
        if feedback is not None:
            for name, value in (("p0", feedback.p0), ("gain", feedback.gain), ("A0", feedback.A0),
                                ("Amax", feedback.Amax)):
                self.addGlobalVariable(f"feedback_{name}", value)
            self.addComputePerDof("x", f"select({PRESSURE_DOF}, feedback_p0*(1+feedback_gain*(f{AREA_GROUP}"
                                       "-feedback_A0)/(feedback_Amax-feedback_A0)), x)")
        self.addComputeGlobal(CLOCK, f"{CLOCK}+1")

    def mark_probes(self, n_vertices: int, replicas: int) -> None:
        """Mark the x DOF of each probe, the last R particles (in a Context)."""
        probe_x = np.zeros((replicas * (n_vertices + 1), 3))
        probe_x[replicas * n_vertices:, 0] = 1.0
        self.setPerDofVariableByName(PRESSURE_DOF, [mm.Vec3(*row) for row in probe_x.tolist()])


class Ensemble:
    """R independent copies of a shell in one OpenMM Context.

    Parameters
    ----------
    network : ShellNetwork
    replicas : int
        R >= 1.
    platform : openmm.Platform
    properties : dict, optional
        Platform properties (e.g. ``{"Precision": "mixed"}``).
    mass, spring_law, spring_constant, friction, dt
        The model, as for a single shell.
    pressure : float
        p of every replica without feedback (and the initial p with it).
    feedback : PressureFeedback, optional
        Per-replica feedback p_r = p(A_r).
    excitation : Excitation
        K_ex, length factor (the lifetime is in the timelines).
    timelines : sequence of R ExcitationTimeline, optional
        Each replica's excitations (steps counted from 0). Default: none.
    slots : int or None
        Excitation windows each bond holds (>= 1). None: as many as the busiest bond has, so
        that the whole schedule is loaded in the first chunk and never again (costs one pair
        of step functions per slot and bond in every force evaluation).
    chunk_steps : int
        Longest chunk between window uploads, steps (>= 1).
    epoch_steps : int
        The clock restarts from 0 at the first chunk that would take it past this (all held
        windows are then rewritten), so that it stays an exact integer in single precision.
    """

    def __init__(self, network: ShellNetwork, replicas: int, platform: mm.Platform,
                 properties: dict[str, str] | None = None, *, mass: float = 1.0, spring_law: str = "cubic",
                 spring_constant: float = 1.0, friction: float = 6.0, dt: float = 0.01, pressure: float = 0.1,
                 feedback: PressureFeedback | None = None, excitation: Excitation = PAPER_EXCITATION,
                 timelines: Sequence[ExcitationTimeline] = (), slots: int | None = 2, chunk_steps: int = 1000,
                 epoch_steps: int = EPOCH_STEPS) -> None:
        if not (isinstance(replicas, int) and replicas >= 1):
            raise ValueError(f"replicas must be an integer >= 1, got {replicas!r}")
        if not (isinstance(chunk_steps, int) and 1 <= chunk_steps <= epoch_steps):
            raise ValueError(f"chunk_steps must be an integer in [1, epoch_steps = {epoch_steps}], got {chunk_steps!r}")
        if timelines and len(timelines) != replicas:
            raise ValueError(f"timelines: need one per replica ({replicas}), got {len(timelines)}")
        if not mass > 0:
            raise ValueError(f"mass must be positive, got {mass!r}")
        n, m = network.n_vertices, network.n_springs
        self.windows = ExcitationWindows.from_timelines(timelines, m)
        slots = max(1, self.windows.most_per_bond) if slots is None else slots
        self.network, self.replicas, self.slots, self.chunk_steps = network, replicas, slots, chunk_steps
        self.pressure, self.feedback = float(pressure), feedback
        system = mm.System()
        for _ in range(replicas * (n + 1)):
            system.addParticle(float(mass))  # probes too: OpenMM leaves massless particles' x unchanged
        self.springs = ensemble_springs(network, replicas, spring_law, spring_constant, excitation, slots)
        system.addForce(self.springs)
        system.addForce(ensemble_hydrostatic(network, replicas))
        if feedback is not None:
            system.addForce(ensemble_area(network, replicas))
        self.integrator = EnsembleIntegrator(dt, friction, feedback)
        self.context = mm.Context(system, self.integrator, platform, properties or {})
        self.integrator.mark_probes(n, replicas)
        self._pairs = stack_indices(network.springs, replicas, n).tolist()
        self._triangles = stack_indices(network.triangles, replicas, n)
        self._l_eq = np.tile(network.rest_lengths, replicas).tolist()
        self._held_lo = np.zeros(replicas * m, np.int64)  # bond b holds its windows lo <= k < hi
        self._held_hi = np.zeros(replicas * m, np.int64)
        self.epoch_steps, self.epoch = epoch_steps, 0
        self.step_count, self.chunk_end, self.chunks, self.uploads = 0, 0, 0, 0
        self.set_state(network.positions)

    # --- state -------------------------------------------------------------------------------
    def set_state(self, positions: np.ndarray, velocities: np.ndarray | None = None) -> None:
        """Positions (N, 3) or (R, N, 3) and velocities v(-dt/2) (default 0) of the shells, nm
        and nm/ps; each probe gets the pressure acting on them (p, or p(A_r) with feedback)."""
        r, n = self.replicas, self.network.n_vertices
        x = np.zeros((r * (n + 1), 3))
        x[: r * n] = np.broadcast_to(positions, (r, n, 3)).reshape(-1, 3)
        shells = x[: r * n].reshape(r, n, 3)
        x[r * n:, 0] = self.pressure if self.feedback is None else self.feedback.pressure(
            self.triangle_areas(shells).sum(axis=1))
        v = np.zeros_like(x)  # a probe at rest stays at rest: it feels no force
        if velocities is not None:
            v[: r * n] = np.broadcast_to(velocities, (r, n, 3)).reshape(-1, 3)
        self.context.setPositions(x)
        self.context.setVelocities(v)

    def positions(self) -> np.ndarray:
        """Shell positions x(n dt), (R, N, 3) float64, nm."""
        x = self.context.getState(getPositions=True).getPositions(asNumpy=True)._value
        return np.asarray(x[: self.replicas * self.network.n_vertices]).reshape(self.replicas, -1, 3)

    def velocities(self) -> np.ndarray:
        """Shell velocities v((n - 1/2) dt), (R, N, 3) float64, nm/ps."""
        v = self.context.getState(getVelocities=True).getVelocities(asNumpy=True)._value
        return np.asarray(v[: self.replicas * self.network.n_vertices]).reshape(self.replicas, -1, 3)

    def triangle_areas(self, positions: np.ndarray) -> np.ndarray:
        """Triangle areas a_i of each replica for positions (R, N, 3): (R, T) float64."""
        return triangle_areas(positions.reshape(-1, 3), self._triangles).reshape(self.replicas, -1)

    def pressures(self) -> np.ndarray:
        """The pressure of each replica at the current positions, the one the next step's force
        uses (p, or p(A_r(x(n dt))) with feedback): (R,) float64."""
        x = self.context.getState(getPositions=True).getPositions(asNumpy=True)._value
        return np.asarray(x[self.replicas * self.network.n_vertices:, 0])

    # --- stepping ----------------------------------------------------------------------------
    def step(self, n_steps: int) -> None:
        """Advance every replica ``n_steps`` steps, uploading excitation windows chunk by chunk."""
        target = self.step_count + int(n_steps)
        while self.step_count < target:
            if self.step_count == self.chunk_end:
                self._upload_chunk()
            k = min(target, self.chunk_end) - self.step_count
            self.integrator.step(k)
            self.step_count += k

    def _upload_chunk(self) -> None:
        """Load the windows that the chunk starting now needs (one ``setBondParameters`` per
        reloaded bond, one upload) and set the clock to the steps since the epoch."""
        start = self.step_count
        stale = np.empty(0, np.int64)
        if start + self.chunk_steps - self.epoch > self.epoch_steps:  # restart the clock near 0
            stale = np.flatnonzero(self._held_hi > 0)
            self._held_lo[stale] = self._held_hi[stale] = 0
            self.epoch = start
        self.chunk_end, bonds, first = self.windows.plan(start, self.chunk_steps, self.slots, self._held_lo,
                                                         self._held_hi)
        self.chunks += 1
        self._held_lo[bonds] = first
        self._held_hi[bonds] = np.minimum(first + self.slots, self.windows.count(bonds))
        if self._write_windows(bonds, first, np.setdiff1d(stale, bonds)):  # stale: held for the old epoch
            self.uploads += 1
        self.context.setParameter(CLOCK, float(start - self.epoch))

    def _write_windows(self, bonds: np.ndarray, first: np.ndarray, emptied: np.ndarray) -> bool:
        """Load windows ``first .. first + slots - 1`` into ``bonds`` (relative to the epoch) and
        the empty window into ``emptied``, then upload them; False if there was nothing to do."""
        values = np.vstack([self.windows.slot_values(bonds, first, self.slots, self.epoch),
                            np.full((len(emptied), 2 * self.slots), -1.0)])
        for bond, row in zip(np.r_[bonds, emptied].tolist(), values.tolist(), strict=True):
            a, b = self._pairs[bond]
            self.springs.setBondParameters(bond, a, b, [self._l_eq[bond], *row])
        if len(values):
            self.springs.updateParametersInContext(self.context)
        return len(values) > 0

    # --- checkpoints -------------------------------------------------------------------------
    def save_state(self) -> dict[str, Any]:
        """Everything that continues the run exactly, as JSON-ready values: the Context
        checkpoint (positions, velocities, the probes' pressures, the clock; base64) and the
        window bookkeeping (step, epoch, chunk end, held windows), since OpenMM checkpoints hold
        no per-bond parameters."""
        held = np.flatnonzero(self._held_hi > self._held_lo)
        return {"openmm": base64.b64encode(self.context.createCheckpoint()).decode("ascii"),
                "step": self.step_count, "epoch": self.epoch, "chunk_end": self.chunk_end, "chunks": self.chunks,
                "uploads": self.uploads, "held_bonds": held.tolist(), "held_lo": self._held_lo[held].tolist(),
                "held_hi": self._held_hi[held].tolist()}

    def load_state(self, state: dict[str, Any]) -> None:
        """Continue from :meth:`save_state` of an Ensemble built with the same arguments: load the
        Context checkpoint and re-upload the windows held at that step."""
        self.context.loadCheckpoint(base64.b64decode(state["openmm"]))
        self.step_count, self.epoch, self.chunk_end, self.chunks, self.uploads = (
            int(state[k]) for k in ("step", "epoch", "chunk_end", "chunks", "uploads"))
        bonds = np.asarray(state["held_bonds"], np.int64)
        emptied = np.setdiff1d(np.flatnonzero(self._held_hi > self._held_lo), bonds)
        self._held_lo[:], self._held_hi[:] = 0, 0
        self._held_lo[bonds], self._held_hi[bonds] = state["held_lo"], state["held_hi"]
        self._write_windows(bonds, self._held_lo[bonds], emptied)

    def n_excited(self, steps: np.ndarray) -> np.ndarray:
        """Excited springs of each replica at ``steps`` (S,): (S, R) int64."""
        return self.windows.n_excited(self.replicas, self.network.n_springs, steps)


# --- NumPy reference over replicas -----------------------------------------------------------
class BatchedReference(ReferenceShell):
    """:class:`~openmm_shell.reference.ReferenceShell` over R replicas at once: its NumPy
    formulas on the R shells stacked as one (R*N, 3) array, with per-replica feedback and
    per-event excitations (applied at their exact steps, independently of the device windows).

    Parameters
    ----------
    network : ShellNetwork
    replicas : int
    excitation : Excitation
    timelines : sequence of R ExcitationTimeline, optional
    **model
        ``spring_law``, ``spring_constant``, ``mass``, ``friction``, ``dt``, ``pressure``,
        ``feedback`` as for ReferenceShell.

    Attributes
    ----------
    positions, velocities : (R*N, 3) float64 arrays
    pressure : float, or (R,) float64 array with feedback
    """

    def __init__(self, network: ShellNetwork, replicas: int, excitation: Excitation = PAPER_EXCITATION,
                 timelines: Sequence[ExcitationTimeline] = (), **model) -> None:
        n, m = network.n_vertices, network.n_springs
        stacked = SimpleNamespace(  # the arrays of ShellNetwork that ReferenceShell reads
            positions=np.tile(network.positions, (replicas, 1)), n_springs=replicas * m,
            springs=stack_indices(network.springs, replicas, n),
            triangles=stack_indices(network.triangles, replicas, n),
            rest_lengths=np.tile(network.rest_lengths, replicas))
        super().__init__(stacked, **model)
        self.replicas, self.excitation = replicas, excitation
        self.unexcited = (self.stiffness.copy(), self.rest_lengths.copy())
        steps, replica, springs, actions = _merged_events(timelines)
        self.actions = (steps, replica * m + springs, actions != RESTORE)

    def replica_areas(self) -> np.ndarray:
        """Total area of each replica, (R,) float64."""
        return triangle_areas(self.positions, self.triangles).reshape(self.replicas, -1).sum(axis=1)

    def forces(self) -> np.ndarray:
        if self.feedback is None:
            return super().forces()
        self.pressure = self.feedback.pressure(self.replica_areas())
        per_vertex = np.repeat(self.pressure, len(self.positions) // self.replicas)[:, None]
        return (spring_forces(self.positions, self.springs, self.stiffness, self.rest_lengths, self.spring_law)
                + hydrostatic_forces(self.positions, self.triangles, per_vertex))

    def advance(self, n_steps: int) -> None:
        """``n_steps`` steps, each after applying the excitation actions due at it."""
        steps, bonds, excited = self.actions
        for _ in range(n_steps):
            lo, hi = np.searchsorted(steps, [self.step_count, self.step_count + 1])
            b, on = bonds[lo:hi], excited[lo:hi]
            self.stiffness[b] = np.where(on, self.excitation.stiffness, self.unexcited[0][b])
            self.rest_lengths[b] = np.where(on, self.excitation.length_factor, 1.0) * self.unexcited[1][b]
            self.step(1)


# --- a scene's ensemble run ------------------------------------------------------------------
def equilibrated_shell(scene: dict[str, dict[str, Any]], network: ShellNetwork) -> tuple[np.ndarray, np.ndarray]:
    """One shell relaxed at p0 for [run] equilibrate from its ground state, as the single run
    does: positions (N, 3) nm and velocities (N, 3) nm/ps. All replicas start from it."""
    m, integ = scene["model"], scene["integrator"]
    system = shell_system(network, m["mass"], m["spring_law"], m["spring_constant"], scene["pressure"]["value"])
    integrator = FrictionLeapfrogIntegrator(integ["dt"], m["friction"])
    context = mm.Context(system, integrator, *create_platform(scene))
    context.setPositions(network.positions)
    integrator.step(steps_of(scene["run"]["equilibrate"], integ["dt"]))
    state = context.getState(getPositions=True, getVelocities=True)
    return (np.asarray(state.getPositions(asNumpy=True)._value),
            np.asarray(state.getVelocities(asNumpy=True)._value))


class EnsembleRun:
    """A scene with ``run.replicas`` = R run as R replicas of one Context into a directory.

    Build with :meth:`start` (fresh) or :meth:`resume` (from ``checkpoint.json``), then call
    :meth:`run`. Files: ``scene.toml``; ``area.csv`` with columns
    ``time,replica,area,pressure,n_excited`` (then ``a_<i>``, ``l_<j>`` as asked by [output]),
    one row per replica and logged time, rows ordered by time then replica; ``events.csv``
    (``time,replica,spring,action``) with excitations; ``checkpoint.json`` as for a single run
    (at t = 0, every [run] checkpoint_interval of simulated time and checkpoint_wall seconds, at
    the end); ``summary.json``. Times start at t = 0, after the equilibration (which is run once
    on a single shell and copied to every replica). Trajectories are not written.

    Parameters
    ----------
    scene : dict
        A validated scene with ``run.replicas`` = R.
    out_dir : path
    progress : bool
        Draw a progress line.
    info : dict, optional
        ``steady_area`` and ``A0`` of a checkpoint (resume). Without it the shell is equilibrated
        here and the run starts from it.
    """

    def __init__(self, scene: dict[str, dict[str, Any]], out_dir: str | Path, progress: bool = True,
                 info: dict[str, float] | None = None) -> None:
        if scene["output"]["trajectory_interval"] > 0:
            raise RunError("output.trajectory_interval: trajectories are not written for run.replicas > 1")
        self.scene, self.out, self.progress = scene, Path(out_dir), progress
        self.network = scene_network(scene)
        m, p, integ, run, ex = (scene[k] for k in ("model", "pressure", "integrator", "run", "excitations"))
        self.dt, self.replicas = integ["dt"], run["replicas"]
        self.total_steps = steps_of(run["duration"], self.dt)
        self.initial: tuple[np.ndarray, np.ndarray] | None = None  # a fresh run's equilibrated shell
        if info is None:
            self.initial = equilibrated_shell(scene, self.network)
            info = area_reference(scene, self.network.total_area(self.initial[0]))
        self.steady_area, self.A0 = info["steady_area"], info["A0"]
        self.feedback = None
        if p["feedback"] != "none":
            self.feedback = PressureFeedback(p["feedback"], p["value"], self.A0, p["Amax"])
        excitation = Excitation(ex["length_factor"], ex["stiffness"], ex["lifetime"])
        self.timelines = [ExcitationTimeline.from_onsets(o, ex["lifetime"], self.dt)
                          for o in replica_onsets(scene, self.network.n_springs)]
        self.ensemble = Ensemble(self.network, self.replicas, *create_platform(scene), mass=m["mass"],
                                 spring_law=m["spring_law"], spring_constant=m["spring_constant"],
                                 friction=m["friction"], dt=self.dt, pressure=p["value"], feedback=self.feedback,
                                 excitation=excitation, timelines=self.timelines,
                                 slots=None if integ["platform"] in GPU_PLATFORMS else 2)
        self.guards = [scene_guard(scene, self.network) for _ in range(self.replicas)]
        self.events = _merged_events(self.timelines)
        self.events_written = 0
        self.pick = logged_indices(scene, self.network)
        self.files: dict[str, IO[str]] = {}
        self.wall_used = 0.0

    # --- starting ----------------------------------------------------------------------------
    @classmethod
    def start(cls, scene: dict[str, dict[str, Any]], out_dir: str | Path, overwrite: bool = False,
              progress: bool = True) -> EnsembleRun:
        """A fresh ensemble run; refuses a directory that holds a run unless ``overwrite``."""
        out = Path(out_dir)
        refuse_occupied(out, ENSEMBLE_FILES, overwrite)
        self = cls(scene, out, progress)
        self.ensemble.set_state(*self.initial)
        prepare_directory(out, scene, ENSEMBLE_FILES)
        self.files["area.csv"] = open(out / "area.csv", "w")
        columns = ["time", "replica", "area", "pressure", "n_excited"]
        columns += [f"a_{i}" for i in self.pick["triangles"]] + [f"l_{j}" for j in self.pick["springs"]]
        self.files["area.csv"].write(",".join(columns) + "\n")
        if scene["excitations"]["mode"] != "none":
            self.files["events.csv"] = open(out / "events.csv", "w")
            self.files["events.csv"].write("time,replica,spring,action\n")
        self._log(0)
        self.checkpoint(0.0)  # the equilibrated state at t = 0
        return self

    @classmethod
    def resume(cls, out_dir: str | Path, progress: bool = True) -> EnsembleRun:
        """Continue the ensemble run in ``out_dir`` from its last checkpoint: the scene's seeds
        rebuild the same schedules, the checkpoint restores the Context, the windows held at
        its step, the guards and the logs (cut back to their sizes then)."""
        out = Path(out_dir)
        checkpoint = resumable_checkpoint(out)
        self = cls(load_scene(out / "scene.toml"), out, progress, checkpoint["info"])
        self.ensemble.load_state(checkpoint["ensemble"])
        self.events_written, self.wall_used = checkpoint["events_written"], checkpoint["wall_used"]
        for guard, state in zip(self.guards, checkpoint["inverted_since"], strict=True):
            guard.restore_inverted(state)
        for name, size in checkpoint["sizes"].items():
            with open(out / name, "r+b") as handle:  # drop rows written after the checkpoint
                handle.truncate(size)
            self.files[name] = open(out / name, "a")
        return self

    # --- running -----------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Integrate every replica to the end of [run] duration, checkpointing on the way;
        returns the summary. A :class:`~openmm_shell.reporters.BlowUpError` of any replica
        stops the run (the summary records it, the error is raised again); an OSError (disk
        full) leaves every complete row and drops a partial one."""
        interval = steps_of(self.scene["output"]["interval"], self.dt)
        every = steps_of(self.scene["run"]["checkpoint_interval"], self.dt) or self.total_steps
        wall_every = self.scene["run"]["checkpoint_wall"] or float("inf")
        progress = ProgressReporter(self.total_steps, self.dt, check_every=interval) if self.progress else None
        first_step = self.ensemble.step_count
        started = last_checkpoint = time.perf_counter()
        try:
            while self.ensemble.step_count < self.total_steps:
                step = self.ensemble.step_count
                self.ensemble.step(min(self.total_steps, (step // interval + 1) * interval,
                                       (step // every + 1) * every, step + 2000) - step)
                step = self.ensemble.step_count
                if step % interval == 0:  # rows at multiples of the interval, as in a single run
                    self._log(step)
                elif "events.csv" in self.files:
                    self._write_events(step)
                now = time.perf_counter()
                if step % every == 0 or now - last_checkpoint >= wall_every:
                    self.checkpoint(now - started)
                    last_checkpoint = now
                if progress is not None:
                    progress.report(SimpleNamespace(currentStep=step), None)
        except BlowUpError as exc:
            self._finish("failed", str(exc), time.perf_counter() - started, first_step)
            raise
        except OSError:
            self._close_files()
            for name in self.files:
                trim_partial_line(self.out / name)
            raise
        self.checkpoint(time.perf_counter() - started)
        return self._finish("completed", None, time.perf_counter() - started, first_step)

    def checkpoint(self, wall_this_session: float) -> None:
        """Write ``checkpoint.json`` atomically: :meth:`Ensemble.save_state` (the Context and the
        excitation windows held), the events written, A0 and the steady area, the guards'
        inverted triangles (per replica: triangle, since) and the size of every output file."""
        for handle in self.files.values():
            handle.flush()
        payload = {
            "step": self.ensemble.step_count,
            "ensemble": self.ensemble.save_state(),
            "events_written": self.events_written,
            "info": {"steady_area": self.steady_area, "A0": self.A0},
            "inverted_since": [guard.inverted_state() for guard in self.guards],
            "sizes": {name: handle.tell() for name, handle in self.files.items()},
            "wall_used": self.wall_used + wall_this_session,
        }
        write_atomic(self.out / "checkpoint.json", json.dumps(payload))

    def _log(self, step: int) -> None:
        """Check every replica at ``step`` with its guard, then log its row and the events up to ``step``."""
        x = self.ensemble.positions()
        areas = self.ensemble.triangle_areas(x)
        total = areas.sum(axis=1)
        t = step * self.dt
        pressure = (np.full(self.replicas, self.scene["pressure"]["value"]) if self.feedback is None
                    else self.feedback.pressure(total))
        for r, guard in enumerate(self.guards):
            try:
                guard(step, t, x[r], float(total[r]), float(pressure[r]))
            except BlowUpError as exc:
                raise BlowUpError(f"replica {r}: {exc}") from None
        values = np.column_stack([total, pressure, areas[:, self.pick["triangles"]],
                                  spring_lengths(x, self.network.springs[self.pick["springs"]])]).tolist()
        excited = self.ensemble.n_excited(np.array([step]))[0].tolist()
        self.files["area.csv"].write("".join(
            f"{t!r},{r},{row[0]!r},{row[1]!r},{excited[r]}" + "".join(f",{v!r}" for v in row[2:]) + "\n"
            for r, row in enumerate(values)))
        self.files["area.csv"].flush()
        if "events.csv" in self.files:
            self._write_events(step)

    def _write_events(self, step: int) -> None:
        """Append the excitation actions of every replica due at or before ``step``, in time order."""
        steps, replicas, springs, actions = self.events
        upto = int(np.searchsorted(steps, step, side="right"))
        rows = zip(steps[self.events_written:upto].tolist(), replicas[self.events_written:upto].tolist(),
                   springs[self.events_written:upto].tolist(), actions[self.events_written:upto].tolist(), strict=True)
        self.files["events.csv"].write("".join(f"{float(n * self.dt)!r},{r},{sp},{a}\n" for n, r, sp, a in rows))
        self.files["events.csv"].flush()
        self.events_written = upto

    def _close_files(self) -> None:
        for handle in self.files.values():
            try:
                handle.close()
            except OSError:  # a full disk can refuse the final flush; complete rows are on disk
                pass

    def _finish(self, status: str, message: str | None, wall: float, first_step: int) -> dict[str, Any]:
        self._close_files()
        integ, steps = self.scene["integrator"], self.ensemble.step_count
        session = steps - first_step
        summary = {
            "status": status,
            "error": message,
            "replicas": self.replicas,
            "steady_area": self.steady_area,
            "A0": self.A0,
            "final_step": steps,
            "final_time": steps * self.dt,
            "replica_steps": steps * self.replicas,
            "excitation_windows": len(self.ensemble.windows.on),
            "chunks": self.ensemble.chunks,
            "window_uploads": self.ensemble.uploads,
            "platform": integ["platform"],
            "precision": integ["precision"],
            "steps_per_second": session / wall if wall > 0 else None,
            "replica_steps_per_second": session * self.replicas / wall if wall > 0 else None,
            "wall_seconds": self.wall_used + wall,
            "versions": versions(),
            "scene": self.scene,
        }
        write_atomic(self.out / "summary.json", json.dumps(summary, indent=2))
        return summary


def run_ensemble(scene: str | Path | dict, out_dir: str | Path, overrides: list[str] | None = None,
                 overwrite: bool = False, progress: bool = True) -> dict[str, Any]:
    """Load, validate and run a scene with replicas into ``out_dir``; returns the summary dict."""
    return EnsembleRun.start(load_scene(scene, overrides), out_dir, overwrite, progress).run()


# --- pooled statistics -----------------------------------------------------------------------
def ensemble_series(run_dir: str | Path, column: str = "area", discard: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """One column of an ensemble run's ``area.csv`` as a series per replica.

    Parameters
    ----------
    run_dir : path
        Directory of an :class:`EnsembleRun`.
    column : str
        ``area``, ``pressure``, ``n_excited``, ``a_<i>`` or ``l_<j>``.
    discard : float
        Rows at times < ``discard`` are dropped (time after t = 0 to let excitations and feedback
        reach their steady regime; the equilibration before t = 0 is never logged).

    Returns
    -------
    times : (S,) float64 array, time units
    values : (R, S) float64 array, unit of the column
    """
    path = Path(run_dir) / "area.csv"
    with open(path) as handle:
        header = handle.readline().strip().split(",")
    if column not in header:
        raise ValueError(f"column {column!r} not in {path} (columns: {', '.join(header)})")
    table = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(0, 1, header.index(column)), ndmin=2)
    replicas = int(table[:, 1].max()) + 1
    rows = len(table) // replicas * replicas  # a failed run may end inside a block of rows
    table = table[:rows].reshape(-1, replicas, 3)
    keep = table[:, 0, 0] >= discard
    return table[keep, 0, 0], table[keep, :, 2].T


def pooled_decay_time(run_dir: str | Path, column: str = "area", discard: float = 0.0, max_lag: int | None = None,
                      window: tuple[float, float] | None = None,
                      threshold: float = np.exp(-1.0)) -> tuple[DecayFit, np.ndarray]:
    """Decay time of a column's auto-correlation (Eq. 11 for the area) pooled over the
    replicas: :func:`~openmm_shell.analysis.decay_time_with_error` of :func:`ensemble_series`.

    Each replica's series must be much longer than the decay time: the estimator subtracts each
    series' own mean, which biases C(tau) low by a fraction of order tau_c / duration.

    Returns
    -------
    pooled : DecayFit
        Mean tau_c over replicas and its standard error, time units.
    taus : (R,) float64 array
        Each replica's tau_c.
    """
    times, values = ensemble_series(run_dir, column, discard)
    if len(times) < 2:
        raise ValueError(f"discard = {discard!r} leaves {len(times)} logged times; need at least 2")
    return decay_time_with_error(list(values), float(times[1] - times[0]), max_lag, window, threshold)


# --- benchmarks ------------------------------------------------------------------------------
def benchmark_replicas(replica_counts: list[int], platforms: list[str], steps: int, *,
                       precision: str | None = None, slots: int | None = 2, seed: int = 1) -> list[dict[str, Any]]:
    """Replica-steps per second of :class:`Ensemble` against R, beside the NumPy reference.

    The workload is the paper's statistics run: the fullerene relaxed at p0 = 0.1, non-periodic
    excitations (intervals uniform in [0, 2], t_r = 1) drawn per replica from ``seed``, negative
    feedback (Eq. 12). Each row times ``steps`` steps of one Context after 10 warm-up steps
    (window uploads included and counted, logging excluded), and :class:`BatchedReference` over all R
    replicas for min(steps, 20000 // R) steps (at least 2). ``max_relative_deviation`` compares
    the first min(R, 4) replicas with the NumPy reference after the same steps
    (max |dx| / max |x|). Platforms of :data:`openmm_shell.scenes.PLATFORMS` absent here are skipped.

    Parameters
    ----------
    replica_counts : list of int
        R values.
    platforms : list of str
        OpenMM platform names.
    steps : int
        Timed steps per OpenMM measurement.
    precision : str, optional
        Precision where the platform has that property (default "mixed").
    slots : int or None
        Excitation windows per bond (see :class:`Ensemble`).
    seed : int
        Seed of the excitation schedules.

    Returns
    -------
    list of dict
        Keys: platform, precision, replicas, slots, steps, seconds, window_uploads,
        replica_steps_per_second, numpy_replica_steps_per_second, max_relative_deviation.
    """
    unknown = [p for p in platforms if p not in PLATFORMS]
    if unknown:
        raise ValueError(f"platforms: unknown platform {unknown[0]!r} (known: {', '.join(PLATFORMS)})")
    if not (isinstance(steps, int) and steps >= 1):
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    if any(not (isinstance(r, int) and r >= 1) for r in replica_counts):
        raise ValueError(f"replica_counts must be integers >= 1, got {replica_counts!r}")
    present = {mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())}
    scene = load_scene({"pressure": {"feedback": "negative"}, "excitations": {"mode": "nonperiodic"},
                        "run": {"duration": (steps + 10) * 0.01 + 1.0, "seed": seed}})
    network = fullerene()
    start, _ = equilibrated_shell(scene, network)
    feedback = PressureFeedback("negative", 0.1, network.total_area(start), 1100.0)
    rows = []
    for name in [p for p in platforms if p in present]:
        platform = mm.Platform.getPlatformByName(name)
        properties = {"Precision": precision or "mixed"} if "Precision" in platform.getPropertyNames() else {}
        for replicas in replica_counts:
            timelines = [ExcitationTimeline.from_onsets(o, 1.0, 0.01) for o in
                         replica_onsets({**scene, "run": {**scene["run"], "replicas": replicas}}, network.n_springs)]
            ensemble = Ensemble(network, replicas, platform, properties, feedback=feedback, timelines=timelines,
                                slots=slots)
            ensemble.set_state(start)
            ensemble.step(10)
            uploads, began = ensemble.uploads, time.perf_counter()
            ensemble.step(steps)
            seconds = time.perf_counter() - began
            check = min(replicas, 4)
            reference = _reference(network, start, feedback, timelines[:check])
            reference.advance(steps + 10)
            x = ensemble.positions()[:check].reshape(-1, 3)
            numpy_steps = max(2, min(steps, 20000 // replicas))
            numpy_seconds = _timed(_reference(network, start, feedback, timelines).advance, numpy_steps)
            rows.append({"platform": name, "precision": properties.get("Precision", PRECISIONS[name][0]),
                         "replicas": replicas, "slots": ensemble.slots, "steps": steps, "seconds": seconds,
                         "window_uploads": ensemble.uploads - uploads,
                         "replica_steps_per_second": replicas * steps / seconds,
                         "numpy_replica_steps_per_second": replicas * numpy_steps / numpy_seconds,
                         "max_relative_deviation": float(np.max(np.abs(x - reference.positions))
                                                         / np.max(np.abs(reference.positions)))})
    return rows


def _reference(network: ShellNetwork, start: np.ndarray, feedback: PressureFeedback,
               timelines: list[ExcitationTimeline]) -> BatchedReference:
    reference = BatchedReference(network, len(timelines), timelines=timelines, feedback=feedback)
    reference.positions = np.tile(start, (len(timelines), 1))
    return reference


def _timed(function, *args) -> float:
    began = time.perf_counter()
    function(*args)
    return time.perf_counter() - began
