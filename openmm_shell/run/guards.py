"""Run-time checks of a configuration: a blow-up stops the run with a message naming what
tripped and which setting to change."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import openmm as mm

from openmm_shell.engines.records import GuardBounds
from openmm_shell.model.geometry import inverted_triangles
from openmm_shell.model.network import ShellNetwork, spring_lengths, triangle_area_vectors


class BlowUpError(RuntimeError):
    """The run produced a state that is not physical; the message says what tripped and what to change.
    ``step``: the steps completed when it tripped, where that differs from the run's last record."""

    def __init__(self, message: str, step: int | None = None) -> None:
        super().__init__(message)
        self.step = step


def diverged(step: int, time_: float) -> BlowUpError:
    """The error of a configuration whose positions (or area) are NaN/Inf at ``step``, time ``time_``."""
    return BlowUpError(f"step {step} (t = {time_:g}): positions are NaN/Inf - the integration diverged; "
                       "lower integrator.dt (stiff excited springs need a smaller step)", step)


@contextmanager
def divergence_stops(step: Callable[[], int], dt: float) -> Iterator[None]:
    """Turn OpenMM's "Particle coordinate is NaN" into the guard's :func:`diverged` error.

    The CPU platform (and OpenMM's other optimised ones) checks the positions before a force
    evaluation and raises ``OpenMMException`` from ``integrator.step()``; the Reference platform
    steps on and the guard finds the NaN at the next logged row. ``step()`` gives the steps
    completed when the exception came (the Context's step count), ``dt`` the time per step.
    """
    try:
        yield
    except mm.OpenMMException as exc:
        if "NaN" not in str(exc):
            raise
        n = step()
        raise diverged(n, n * dt) from None


class ShellGuard:
    """Run-time checks of a configuration: NaN/Inf, runaway or collapsing area, a triangle that
    stays inverted. Called at each logged row; raises :class:`BlowUpError` with what tripped,
    the likely cause and the setting to change.

    With the paper's parameters an excited spring collapses to a few percent of its length and
    a triangle next to it can fold over for a few tenths of a time unit (measured: at most
    0.35 in 300 time units of non-periodic excitation); springs pass through each other in this
    model, so that transient is physics. Only an inversion lasting ``max_inverted_time`` trips.

    Parameters
    ----------
    network : ShellNetwork
    min_area, max_area : float
        Bounds of the total area (length^2).
    max_inverted_time : float
        Longest time a triangle may stay inverted (normal toward the shell's centroid).

    Attributes
    ----------
    bounds : GuardBounds
        The table the checks read (the area bounds, the lowest pressure), which a run also hands to
        its engine's rows (:class:`~openmm_shell.engines.records.RowRequest`), so that the engine
        flags a row by the same bounds.
    """

    def __init__(self, network: ShellNetwork, min_area: float, max_area: float, max_inverted_time: float) -> None:
        self.network, self.bounds = network, GuardBounds(min_area, max_area)
        self.max_inverted_time = max_inverted_time
        self.inverted_since = np.full(network.n_triangles, np.nan)
        self.tracking = False  # some triangle is inverted now
    def inverted_state(self) -> list[list[float]]:
        """[[triangle, since], ...] of the triangles inverted now (for a checkpoint)."""
        return [[int(t), float(self.inverted_since[t])] for t in np.flatnonzero(~np.isnan(self.inverted_since))]

    def restore_inverted(self, state: list[list[float]]) -> None:
        """Restore :meth:`inverted_state` (on resume)."""
        for t, since in state:
            self.inverted_since[int(t)] = since
        self.tracking = bool(state)

    #: A spring stretched this many times the median stretch marks a local divergence (dt too large),
    #: not a swelling: physical responses stay below 2 (a neighbour of an excited spring: 1.4-1.9).
    LOCAL_STRETCH = 5.0

    def __call__(self, step: int, time_: float, positions: np.ndarray, area: float,
                 pressure: float | None = None, area_vectors: np.ndarray | None = None) -> None:
        """Check one configuration: ``positions`` (N, 3), its total ``area``, the ``pressure``
        acting on it and, when the caller has them, its (T, 3) ``area_vectors``."""
        where, bounds = f"step {step} (t = {time_:g})", self.bounds
        if bounds.diverged(positions, area):
            raise diverged(step, time_)
        if pressure is not None and bounds.below_pressure(pressure):
            raise BlowUpError(f"{where}: pressure {pressure:.6g} < {bounds.min_pressure:g} at area {area:.6g} - the "
                              "area feedback drove it negative (positive feedback below A = 2 A0 - Amax, negative "
                              "above Amax) and the shell collapses; raise pressure.Amax or check pressure.A0")
        if bounds.swollen(area):
            stretch = spring_lengths(positions, self.network.springs) / self.network.rest_lengths
            worst = int(np.argmax(stretch))
            if stretch[worst] > self.LOCAL_STRETCH * np.median(stretch):
                raise BlowUpError(f"{where}: area {area:.6g} exceeds {bounds.max_area:.6g} with spring {worst} "
                                  f"{stretch[worst] / np.median(stretch):.3g} x the median stretch - the integration "
                                  "diverged locally; lower integrator.dt (stiff excited springs need a smaller step)")
            raise BlowUpError(f"{where}: area {area:.6g} exceeds {bounds.max_area:.6g} - runaway swelling "
                              "(Hookean springs or too high a pressure); use model.spring_law = \"cubic\", lower "
                              "pressure.value, or raise guards.max_area_factor")
        if bounds.collapsed(area):
            raise BlowUpError(f"{where}: area {area:.6g} below {bounds.min_area:.6g} - the shell collapsed "
                              "(positive feedback drove p toward 0?); raise pressure.Amax, check pressure.A0, "
                              "or lower guards.min_area_factor")
        normals = triangle_area_vectors(positions, self.network.triangles) if area_vectors is None else area_vectors
        inverted = inverted_triangles(positions[None], normals[None], self.network.triangles)[0]
        if not inverted.any() and not self.tracking:
            return
        self.inverted_since[~inverted] = np.nan
        self.inverted_since[inverted & np.isnan(self.inverted_since)] = time_
        self.tracking = bool(inverted.any())
        lasting = time_ - self.inverted_since > self.max_inverted_time
        if np.any(lasting):
            t = int(np.flatnonzero(lasting)[0])
            raise BlowUpError(f"{where}: triangle {t} has stayed inverted since t = {self.inverted_since[t]:g} - "
                              "the network folded; lower integrator.dt or excitations.stiffness, or raise "
                              "guards.max_inverted_time")
