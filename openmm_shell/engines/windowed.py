"""The windowed multi-replica engine's Context: R shells, device-side feedback and excitation
windows uploaded chunk by chunk (:mod:`openmm_shell.engines.window_uploads` plans them).

Checkpoints. OpenMM checkpoints hold no per-bond parameters, so :meth:`WindowedEngine.save_state`
adds the window bookkeeping (epoch, chunk end, which windows each bond holds) to the Context
checkpoint, and :meth:`WindowedEngine.load_state` re-uploads those windows: a resumed run continues
bit for bit on the Reference platform.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.engines.base import Engine
from openmm_shell.engines.window_uploads import plan_chunk, slot_values
from openmm_shell.engines.windowed_forces import (
    CLOCK,
    EnsembleIntegrator,
    ensemble_area,
    ensemble_hydrostatic,
    ensemble_springs,
)
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.network import ShellNetwork, stack_indices
from openmm_shell.model.physics import PAPER_PHYSICS, ShellPhysics
from openmm_shell.platforms import ALL_WINDOWS_PLATFORMS

#: Default epoch: the clock and the windows' steps stay below 2^22 + a chunk + the lookahead of
#: the held windows, integers that float32 (24-bit mantissa) holds exactly.
EPOCH_STEPS = 2**22


def platform_slots(platform: str) -> int | None:
    """The ``slots`` a run gives the engine on ``platform``: None (every window held from the
    start) where the platform ``holds_all_windows``
    (:data:`openmm_shell.platforms.ALL_WINDOWS_PLATFORMS`), else 2, reloaded."""
    return None if platform in ALL_WINDOWS_PLATFORMS else 2


def estimated_slots(platform: str, mean_per_bond: float) -> float:
    """The slots per bond the engine will hold on ``platform`` for a schedule of ``mean_per_bond``
    windows per bond on average, before it is drawn: 2, or where every window is held the busiest
    bond's count, about mean + 6 sqrt(mean) + 3 of a Poisson count (at least 1)."""
    if platform_slots(platform) is not None:
        return 2.0
    return max(1.0, math.ceil(min(2.0**64, mean_per_bond + 6 * math.sqrt(mean_per_bond) + 3)))


class WindowedEngine(Engine):
    """R independent copies of a shell in one OpenMM Context, with per-replica feedback and
    excitation windows on the device.

    Parameters
    ----------
    network, replicas, platform, properties, physics, timelines
        As for :class:`~openmm_shell.engines.base.Engine` (``physics.pressure`` is also the
        initial p with feedback).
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

    name = "windowed"

    def __init__(self, network: ShellNetwork, replicas: int, platform: mm.Platform,
                 properties: dict[str, str] | None = None, *, physics: ShellPhysics = PAPER_PHYSICS,
                 timelines: Sequence[ExcitationTimeline] = (), slots: int | None = 2, chunk_steps: int = 1000,
                 epoch_steps: int = EPOCH_STEPS) -> None:
        super().__init__(network, replicas, platform, properties, physics=physics, timelines=timelines)
        if not (isinstance(chunk_steps, int) and 1 <= chunk_steps <= epoch_steps):
            raise ValueError(f"chunk_steps must be an integer in [1, epoch_steps = {epoch_steps}], got {chunk_steps!r}")
        n, m = network.n_vertices, network.n_springs
        self.slots = max(1, self.windows.most_per_bond) if slots is None else slots
        self.chunk_steps = chunk_steps
        p = physics
        system = mm.System()
        for _ in range(replicas * (n + 1)):
            system.addParticle(p.mass)  # probes too: OpenMM leaves massless particles' x unchanged
        self.springs = ensemble_springs(network, replicas, p.spring_law, p.spring_constant, p.excitation, self.slots)
        system.addForce(self.springs)
        system.addForce(ensemble_hydrostatic(network, replicas))
        if p.feedback is not None:
            system.addForce(ensemble_area(network, replicas))
        self.integrator = EnsembleIntegrator(p.dt, p.friction, p.feedback, p.temperature, p.noise_seed)
        self.context = mm.Context(system, self.integrator, platform, properties or {})
        self.integrator.mark_probes(n, replicas)
        self._pairs = stack_indices(network.springs, replicas, n).tolist()
        self._l_eq = np.tile(network.rest_lengths, replicas).tolist()
        self._held_lo = np.zeros(replicas * m, np.int64)  # bond b holds its windows lo <= k < hi
        self._held_hi = np.zeros(replicas * m, np.int64)
        self.epoch_steps, self.epoch = epoch_steps, 0
        self.chunk_end, self.chunks, self.uploads = 0, 0, 0
        self.set_state(network.positions)

    # --- state -------------------------------------------------------------------------------
    def set_state(self, positions: np.ndarray, velocities: np.ndarray | None = None) -> None:
        """Positions (N, 3) or (R, N, 3) and velocities v(-dt/2) (default 0) of the shells, nm
        and nm/ps; each probe gets the pressure acting on them (p, or p(A_r) with feedback)."""
        shells = self._particles(positions)
        x = np.zeros((len(shells) + self.replicas, 3))
        x[: len(shells)] = shells
        feedback = self.physics.feedback
        x[len(shells):, 0] = self.physics.pressure if feedback is None else feedback.pressure(
            self.triangle_areas(self.area_vectors(shells)).sum(axis=1))
        v = np.zeros_like(x)  # a probe at rest stays at rest: it feels no force
        if velocities is not None:
            v[: len(shells)] = self._particles(velocities)
        self.context.setPositions(x)
        self.context.setVelocities(v)

    def pressures(self) -> np.ndarray:
        """The pressure of each replica at the current positions, the one the next step's force
        uses (p, or p(A_r(x(n dt))) with feedback, written by the integrator into the probes), which
        the logged rows read (:meth:`~openmm_shell.engines.base.Engine.row_values`): (R,) float64."""
        x = self.context.getState(getPositions=True).getPositions(asNumpy=True)._value
        return np.asarray(x[self.replicas * self.network.n_vertices:, 0])

    def counters(self) -> dict[str, Any]:
        return {"excitation_windows": len(self.windows.on), "chunks": self.chunks, "window_uploads": self.uploads}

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
        self.chunk_end, bonds, first = plan_chunk(self.windows, start, self.chunk_steps, self.slots, self._held_lo,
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
        values = np.vstack([slot_values(self.windows, bonds, first, self.slots, self.epoch),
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
        """Continue from :meth:`save_state` of a WindowedEngine built with the same arguments: load the
        Context checkpoint and re-upload the windows held at that step."""
        self.context.loadCheckpoint(base64.b64decode(state["openmm"]))
        self.step_count, self.epoch, self.chunk_end, self.chunks, self.uploads = (
            int(state[k]) for k in ("step", "epoch", "chunk_end", "chunks", "uploads"))
        bonds = np.asarray(state["held_bonds"], np.int64)
        emptied = np.setdiff1d(np.flatnonzero(self._held_hi > self._held_lo), bonds)
        self._held_lo[:], self._held_hi[:] = 0, 0
        self._held_lo[bonds], self._held_hi[bonds] = state["held_lo"], state["held_hi"]
        self._write_windows(bonds, self._held_lo[bonds], emptied)
