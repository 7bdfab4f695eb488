"""Excitation windows: each spring's excited intervals [on, off) in steps, for every replica.

Excitations on the device. A spring's constant and rest length switch with step functions of
the clock ``ensemble_clock`` (a context parameter the integrator advances by one each step)
between the unexcited K, l_eq and the excited K_ex, f l_eq inside windows [on, off) (steps)
held in per-bond parameters: ``slots`` windows per bond, its k-th window in slot k % slots.
The run goes in chunks; at a chunk's start every bond whose windows in the chunk are not all
held is reloaded with its next ``slots`` windows (one ``setBondParameters``), and one
``updateParametersInContext`` uploads them, so a bond costs a host call per ``slots``
excitations, not per event. A chunk ends early at a window its bond cannot hold. The force at
step n uses the windows active at step n, as
:class:`~openmm_shell.engines.reporters.ExcitationReporter` does. The clock counts from an epoch
that restarts every :data:`~openmm_shell.engines.windowed.EPOCH_STEPS`, so that it stays an exact
integer in single precision.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from openmm_shell.model.excitations import EXCITE, RESTORE, ExcitationTimeline

#: Steps per replica in the keys of :meth:`ExcitationWindows.n_excited` (a run is shorter than 2^40 steps).
KEY_SPAN = 1 << 40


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
    _keys: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, init=False, repr=False,
                                                            compare=False)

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
    def _on_sorted(self) -> np.ndarray:
        return self.on[self._by_on]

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
        lo, hi = np.searchsorted(self._on_sorted, [first - self.longest, last], side="right")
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

    def _replica_keys(self, n_springs: int) -> tuple[np.ndarray, np.ndarray]:
        """The windows' on and off steps keyed by replica, each sorted: ``r * KEY_SPAN + step``."""
        if n_springs not in self._keys:
            base = (self.bonds // n_springs) * KEY_SPAN
            self._keys[n_springs] = (np.sort(base + self.on), np.sort(base + self.off))
        return self._keys[n_springs]

    def n_excited(self, replicas: int, n_springs: int, steps: np.ndarray) -> np.ndarray:
        """Number of excited springs of each replica at ``steps`` (S,) int: (S, R) int64.

        Two binary searches per replica and step in the windows' sorted on and off steps (sorted
        once per network), so a row costs the same at any point of a long run."""
        steps = np.asarray(steps, dtype=np.int64)
        on, off = self._replica_keys(n_springs)
        keys = np.arange(replicas, dtype=np.int64)[None, :] * KEY_SPAN + steps[:, None]
        return np.searchsorted(on, keys, side="right") - np.searchsorted(off, keys, side="right")

def simultaneous_excitations(onsets: np.ndarray, lifetime: float | np.ndarray, times: np.ndarray) -> np.ndarray:
    """Number of excitations active at each time; an excitation is active on [onset, onset + lifetime).

    Parameters
    ----------
    onsets : (K,) array
        Onset times of the excitations, time units, in any order.
    lifetime : float or (K,) array
        Excitation lifetime t_r (the paper's t_r = 1), time units.
    times : (...,) array
        Sample times, time units.

    Returns
    -------
    (...,) int64 array, shape of ``times``: number of active excitations at each time.
    """
    onsets = np.asarray(onsets, dtype=np.float64)
    starts, ends = np.sort(onsets), np.sort(onsets + lifetime)
    times = np.asarray(times, dtype=np.float64)
    return np.searchsorted(starts, times, side="right") - np.searchsorted(ends, times, side="right")
