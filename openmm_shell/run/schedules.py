"""Excitation schedules of a scene: onsets drawn from its seed, one independent stream per replica."""

from __future__ import annotations

import numpy as np

from openmm_shell.model.excitations import nonperiodic_onsets, periodic_onsets, single_onsets
from openmm_shell.run.schema import Scene

#: First spawn-key element of the replicas' seeds (see :func:`replica_seeds`).
REPLICA_KEY = 0x7265706C  # "repl"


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


def replica_onsets(scene: Scene, n_springs: int) -> list[np.ndarray]:
    """Each replica's excitation onsets, (K_r, 2) float64 rows of (time, spring), drawn as
    :func:`excitation_onsets` does for one run, from :func:`replica_seeds`."""
    return [excitation_onsets(scene, n_springs, seed) for seed in replica_seeds(scene.run.seed, scene.run.replicas)]


def excitation_onsets(scene: Scene, n_springs: int,
                      seed: int | np.random.SeedSequence | None = None) -> np.ndarray:
    """The scene's excitation onsets, (K, 2) float64 rows of (time, spring), drawn from ``seed``
    (default: run.seed)."""
    ex, duration = scene.excitations, scene.run.duration
    rng = np.random.default_rng(scene.run.seed if seed is None else seed)
    if ex.mode == "single":
        return single_onsets(ex.start, ex.spring, n_springs, rng)
    if ex.mode == "periodic":
        return periodic_onsets(ex.start, ex.interval, duration, n_springs, rng)
    if ex.mode == "nonperiodic":
        return nonperiodic_onsets(ex.start, ex.interval_range, duration, n_springs, rng)
    if ex.mode == "explicit":
        return np.array(sorted(ex.events), dtype=np.float64).reshape(-1, 2)
    return np.empty((0, 2))
