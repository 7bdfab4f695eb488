"""Excitation windows: each spring's excited intervals [on, off) in steps, for every replica.

The windows come from each replica's excitation timeline
(:class:`~openmm_shell.model.excitations.ExcitationTimeline`); they answer which springs are
excited at a step (:meth:`ExcitationWindows.n_excited`) and which windows overlap a stretch of
steps. How an engine holds them on the device is the engines' concern
(:mod:`openmm_shell.engines.window_uploads`, the native plugin's windows).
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

    def overlapping(self, first: int, last: int) -> np.ndarray:
        """Rows of the windows that overlap the steps ``first .. last`` (on <= last and off > first):
        (K',) int64, in (bond, on) order."""
        lo, hi = np.searchsorted(self._on_sorted, [first - self.longest, last], side="right")
        rows = np.sort(self._by_on[lo:hi])
        return rows[self.off[rows] > first]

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
