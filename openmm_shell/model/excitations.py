"""Active excitations: seeded schedules of spring contractions, applied at exact steps.

An excitation of spring s at time t (section "Active Excitations") sets its rest length to
``length_factor * l_eq`` (paper 0.5) and its stiffness to ``stiffness`` (paper K_ex = 10) for
``lifetime`` time units (paper t_r = 1, or 3 in Fig. 2), then restores l_eq and K.

A spring drawn again while it is still excited stays excited and its lifetime restarts from
the new onset (the log records the draw as ``extend``); it is restored once, at the end of the
last lifetime. Schedules draw from their own generator seeded by the scene's seed, so the same
seed gives the same sequence whatever the feedback or the platform (Fig. 5).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

EXCITE, EXTEND, RESTORE = "excite", "extend", "restore"


@dataclass(frozen=True)
class Excitation:
    """How a spring changes while excited.

    Parameters
    ----------
    length_factor : float
        Excited rest length / l_eq (paper 0.5).
    stiffness : float
        Excited spring constant K_ex (paper 10).
    lifetime : float
        Time t_r before the spring is restored (paper 1), time units.
    """

    length_factor: float = 0.5
    stiffness: float = 10.0
    lifetime: float = 1.0


#: The paper's excitation: l_eq -> 0.5 l_eq, K -> 10, t_r = 1.
PAPER_EXCITATION = Excitation()


def single_onsets(time: float, spring: int | None, n_springs: int, rng: np.random.Generator) -> np.ndarray:
    """One excitation at ``time`` of ``spring`` (or of a random spring when None).

    Returns a (1, 2) float64 array of (time, spring) rows, like every schedule below.
    """
    chosen = int(rng.integers(n_springs)) if spring is None else int(spring)
    return np.array([[time, chosen]], dtype=np.float64)


def periodic_onsets(start: float, interval: float, duration: float, n_springs: int,
                    rng: np.random.Generator) -> np.ndarray:
    """Excitations every ``interval`` (paper dt = 3) from ``start`` until ``duration``, each of a
    uniformly random spring; (K, 2) float64 rows of (time, spring)."""
    times = start + interval * np.arange(int(np.ceil((duration - start) / interval)) + 1)
    times = times[times < duration]
    return np.column_stack([times, _random_springs(rng, n_springs, len(times))])


def nonperiodic_onsets(start: float, interval_range: tuple[float, float], duration: float, n_springs: int,
                       rng: np.random.Generator) -> np.ndarray:
    """Excitations separated by intervals uniform in ``interval_range`` (paper [0, 2]), the first
    at ``start``, each of a uniformly random spring; (K, 2) float64 rows of (time, spring)."""
    gap_rng, spring_rng = rng.spawn(2)  # independent streams: a longer run extends the same sequence
    gaps, time = [], start
    while time < duration:
        block = gap_rng.uniform(*interval_range, size=_BLOCK)
        gaps.append(block)
        time += block.sum()
    times = start + np.concatenate([[0.0], np.cumsum(np.concatenate(gaps))])
    times = times[times < duration]
    return np.column_stack([times, _random_springs(spring_rng, n_springs, len(times))])


_BLOCK = 4096


def _random_springs(rng: np.random.Generator, n_springs: int, count: int) -> np.ndarray:
    """``count`` uniform spring indices as float64, drawn in fixed blocks so that a prefix does
    not depend on ``count``."""
    blocks = [rng.integers(n_springs, size=_BLOCK) for _ in range(-(-count // _BLOCK))]
    return np.concatenate(blocks + [np.empty(0, np.int64)])[:count].astype(np.float64)


@dataclass(frozen=True)
class ExcitationTimeline:
    """The parameter changes of a schedule, on the integrator's step grid.

    Attributes
    ----------
    steps : (K,) int64 array, the step at which each action happens (time = step * dt)
    springs : (K,) int64 array, the spring it acts on
    actions : (K,) str array, ``excite``, ``extend`` or ``restore``
    """

    steps: np.ndarray
    springs: np.ndarray
    actions: np.ndarray

    @classmethod
    def from_onsets(cls, onsets: np.ndarray, lifetime: float, dt: float) -> ExcitationTimeline:
        """Turn (time, spring) onsets into step-indexed actions, merging re-draws of an excited
        spring into one longer excitation (``extend``). Onset time t maps to step round(t / dt)."""
        on = np.rint(onsets[:, 0] / dt).astype(np.int64)
        spring = onsets[:, 1].astype(np.int64)
        life = max(1, int(round(lifetime / dt)))
        order = np.lexsort((on, spring))
        on, spring = on[order], spring[order]
        same = np.r_[False, spring[1:] == spring[:-1]]
        extends = same & (on <= np.r_[0, on[:-1]] + life)  # lifetimes equal: prev end = prev on + life
        # A block of merged onsets ends life steps after its last onset.
        last_in_block = ~np.r_[extends[1:], False][:len(on)]
        steps = np.concatenate([on, on[last_in_block] + life])
        springs = np.concatenate([spring, spring[last_in_block]])
        actions = np.concatenate([np.where(extends, EXTEND, EXCITE), np.full(last_in_block.sum(), RESTORE)])
        # Time order; at one step restores come before excitations (an onset at the exact end of
        # a lifetime was already merged above, so this only orders different springs).
        rank = np.select([actions == RESTORE, actions == EXCITE], [0, 1], 2)
        order = np.lexsort((springs, rank, steps))
        return cls(steps[order], springs[order], actions[order].astype(str))

    def __len__(self) -> int:
        return len(self.steps)


def merged_events(timelines: Sequence[ExcitationTimeline]) -> tuple[np.ndarray, ...]:
    """All replicas' actions in time order (then replica): steps, replicas, springs, actions."""
    parts = [(t.steps, np.full(len(t), r), t.springs, t.actions) for r, t in enumerate(timelines)]
    steps, replicas, springs, actions = (np.concatenate([p[k] for p in parts] + [np.empty(0, d)])
                                         for k, d in enumerate((np.int64, np.int64, np.int64, str)))
    order = np.argsort(steps, kind="stable")
    return steps[order], replicas[order], springs[order], actions[order]
