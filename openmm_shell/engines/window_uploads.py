"""Excitation windows on the device, slot by slot: what the windowed engine uploads and when.

A spring's constant and rest length switch with step functions of the clock ``ensemble_clock``
(a context parameter the integrator advances by one each step) between the unexcited K, l_eq
and the excited K_ex, f l_eq inside windows [on, off) (steps) held in per-bond parameters:
``slots`` windows per bond, its k-th window in slot k % slots. The run goes in chunks; at a
chunk's start every bond whose windows in the chunk are not all held is reloaded with its next
``slots`` windows (one ``setBondParameters``), and one ``updateParametersInContext`` uploads
them, so a bond costs a host call per ``slots`` excitations, not per event. A chunk ends early
at a window its bond cannot hold. The force at step n uses the windows active at step n, as
:class:`~openmm_shell.engines.reporters.ExcitationReporter` does. The clock counts from an epoch
that restarts every :data:`~openmm_shell.engines.windowed.EPOCH_STEPS`, so that it stays an exact
integer in single precision.
"""

from __future__ import annotations

import numpy as np

from openmm_shell.model.windows import ExcitationWindows


def plan_chunk(windows: ExcitationWindows, start: int, max_steps: int, slots: int, loaded_lo: np.ndarray,
               loaded_hi: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """What to load for the chunk that starts at step ``start``.

    Each bond has ``slots`` slots; its k-th window lives in slot k % slots, and bond b holds
    its windows ``loaded_lo[b] <= k < loaded_hi[b]``. A bond whose windows in the chunk are
    not all held is reloaded with its first unexpired window and the ones after it (up to
    ``slots``); the chunk ends at ``start + max_steps``, or earlier at the onset of a window
    that its bond cannot hold.

    Parameters
    ----------
    windows : ExcitationWindows
    start : int
        The chunk's first step.
    max_steps : int
        Longest chunk, steps (>= 1).
    slots : int
        Windows a bond holds at once.
    loaded_lo, loaded_hi : (n_bonds,) int64 arrays
        The ordinals of the windows each bond holds now: ``loaded_lo <= k < loaded_hi``.

    Returns
    -------
    end : int
        First step after the chunk.
    bonds : (B,) int64 array
        Bonds to reload, sorted.
    first : (B,) int64 array
        Their first window to hold (ordinal).
    """
    rows = windows.overlapping(start, start + max_steps - 1)
    if len(rows) == 0:
        return start + max_steps, np.empty(0, np.int64), np.empty(0, np.int64)
    bonds, k = windows.bonds[rows], windows.ordinal[rows]
    starts = np.flatnonzero(np.r_[True, bonds[1:] != bonds[:-1]])  # one group of rows per bond
    group = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(rows)]))
    missing = (k < loaded_lo[bonds]) | (k >= loaded_hi[bonds])
    reload = np.add.reduceat(missing, starts) > 0
    held_hi = np.where(reload[group], k[starts][group] + slots, loaded_hi[bonds])
    end = int(min(start + max_steps, np.min(windows.on[rows][k >= held_hi], initial=start + max_steps)))
    return end, bonds[starts][reload], k[starts][reload]


def slot_values(windows: ExcitationWindows, bonds: np.ndarray, first: np.ndarray, slots: int,
                origin: int) -> np.ndarray:
    """Per-bond parameters holding windows ``first .. first + slots - 1`` of ``bonds``.

    Parameters
    ----------
    windows : ExcitationWindows
    bonds, first : (B,) int64 arrays
        The bonds to load and the ordinal of the first window each holds.
    slots : int
        Windows a bond holds at once.
    origin : int
        The step the values count from (the clock's epoch).

    Returns
    -------
    (B, 2 * slots) float64 array
        (on, off) of slot j at columns 2j, 2j + 1 in steps from ``origin``; a slot without a
        window holds the empty window (-1, -1).
    """
    values = np.full((len(bonds), 2 * slots), -1.0)
    start, count = np.searchsorted(windows.bonds, bonds), windows.count(bonds)
    for j in range(slots):
        k = first + j
        has = k < count
        row, slot = start[has] + k[has], k[has] % slots
        values[np.flatnonzero(has), 2 * slot] = windows.on[row] - origin
        values[np.flatnonzero(has), 2 * slot + 1] = windows.off[row] - origin
    return values
