"""The flag of a recorded row (engines.records.flagged_replicas): a replica is left unflagged only
when its ShellGuard would pass it without a change of state. Pure NumPy (no OpenMM platform)."""

from __future__ import annotations

import numpy as np

from openmm_shell.engines.records import GuardBounds, RowRequest, flagged_replicas
from openmm_shell.model.network import fullerene, triangle_area_vectors
from openmm_shell.run.guards import ShellGuard

NETWORK = fullerene()
REQUEST = RowRequest(np.empty(0, np.int64), np.empty(0, np.int64), GuardBounds(100.0, 1e6))


def state(replicas: int):
    rng = np.random.default_rng(3)
    x = np.tile(NETWORK.positions, (replicas, 1, 1)) + 0.01 * rng.standard_normal((replicas, NETWORK.n_vertices, 3))
    vectors = np.stack([triangle_area_vectors(p, NETWORK.triangles) for p in x])
    return x, vectors


def test_flags_exactly_the_replicas_a_guard_must_look_at():
    x, vectors = state(8)
    x[2, 5] = np.nan                                 # not finite
    areas = np.linalg.norm(vectors, axis=2).sum(axis=1)
    areas[4] = 1e9                                   # above max_area
    pressures = np.full(8, 0.1)
    pressures[5] = -0.01                             # negative pressure
    folded = x[6].copy()                             # one vertex pushed through the centre: triangles inverted
    folded[0] = -0.5 * folded[0]
    x[6] = folded
    vectors[6] = triangle_area_vectors(folded, NETWORK.triangles)
    areas[7] = 50.0                                  # below min_area
    flagged = flagged_replicas(x, vectors, areas, pressures, REQUEST, NETWORK.triangles)
    assert np.flatnonzero(flagged).tolist() == [2, 4, 5, 6, 7]


def test_left_out_replicas_pass_their_guard_unchanged():
    x, vectors = state(5)
    areas = np.linalg.norm(vectors, axis=2).sum(axis=1)
    guards = [ShellGuard(NETWORK, 100.0, 1e6, 5.0) for _ in range(5)]
    assert not flagged_replicas(x, vectors, areas, np.full(5, 0.1), REQUEST, NETWORK.triangles).any()
    for r, guard in enumerate(guards):
        guard(0, 0.0, x[r], float(areas[r]), 0.1, vectors[r])
        assert not guard.tracking and np.all(np.isnan(guard.inverted_since))
