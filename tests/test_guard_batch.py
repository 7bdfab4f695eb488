"""The batched pre-screen of the run's guards (run.guards.replicas_to_check): a replica is left out
only when its ShellGuard would pass it without a change of state. Pure NumPy (no OpenMM platform)."""

from __future__ import annotations

import numpy as np

from openmm_shell.model.network import fullerene, triangle_area_vectors
from openmm_shell.run.guards import ShellGuard, replicas_to_check

NETWORK = fullerene()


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
    guards = [ShellGuard(NETWORK, 100.0, 1e6, 5.0) for _ in range(8)]
    guards[7].tracking = True                        # tracked an inversion at the previous row
    assert replicas_to_check(guards, x, areas, pressures, vectors).tolist() == [2, 4, 5, 6, 7]


def test_left_out_replicas_pass_their_guard_unchanged():
    x, vectors = state(5)
    areas = np.linalg.norm(vectors, axis=2).sum(axis=1)
    guards = [ShellGuard(NETWORK, 100.0, 1e6, 5.0) for _ in range(5)]
    assert replicas_to_check(guards, x, areas, np.full(5, 0.1), vectors).size == 0
    for r, guard in enumerate(guards):
        guard(0, 0.0, x[r], float(areas[r]), 0.1, vectors[r])
        assert not guard.tracking and np.all(np.isnan(guard.inverted_since))
