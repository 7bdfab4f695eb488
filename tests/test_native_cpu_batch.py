"""The CPU platform's ShellForce kernel against the Reference platform's, trajectory by trajectory.

Copies of one shell (an ensemble's replicas) run vectorised over shells (CpuShellBatch, blocks of 8
shells); other systems run shell by shell. Both must give the Reference kernel's positions, energies,
areas and pressures bit for bit, with windows, both feedback signs, both spring laws, a partly
filled last block, springs in no shell, OpenMM's own forces beside it, and parameter changes
mid-run; and they must not depend on the number of threads. Platforms: Reference and CPU.
"""

from __future__ import annotations

import numpy as np
import pytest
from native_systems import build, change_parameters, positions_after, run

from openmm_shell import native

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"native plugin not built: {native.UNAVAILABLE_REASON}")

ShellForce = native.ShellForce


def assert_identical(a, b):
    assert np.max(np.abs(a[0] - b[0])) == 0.0
    assert a[1] == b[1]
    np.testing.assert_array_equal(a[2], b[2])
    np.testing.assert_array_equal(a[3], b[3])


CASES = {
    # 13 copies: one full block of 8 and a block of 5; feedback of both signs and none.
    "copies, cubic, feedback": dict(kinds=["fullerene"] * 13, gains=[(-1, 0, 1)[s % 3] for s in range(13)]),
    "copies, hookean": dict(kinds=["fullerene"] * 9, law=ShellForce.Hookean),
    "copies + loose springs + harmonic bond": dict(kinds=["icosphere"] * 6, loose_springs=3, harmonic=True),
    "copies below the batch threshold": dict(kinds=["fullerene"] * 3, gains=[-1, -1, -1]),
    "different shells (shell by shell)": dict(kinds=["fullerene", "icosphere"] * 3, gains=[-1, 1] * 3),
}


@pytest.mark.parametrize("case", list(CASES))
def test_cpu_trajectory_equals_reference(case):
    system, x0, _ = build(**CASES[case])
    reference = run(system, x0, "Reference", 400)
    assert np.max(np.abs(reference[0] - x0)) > 1e-3  # it moved
    assert np.all(np.isfinite(reference[2]))
    assert_identical(run(system, x0, "CPU", 400, properties={"Threads": "1"}), reference)


@pytest.mark.parametrize("min_shells", ["1", None])
def test_batched_cpu_does_not_depend_on_thread_count(monkeypatch, min_shells):
    if min_shells is not None:  # the threaded path whatever the default threshold
        monkeypatch.setenv("OPENMM_SHELL_CPU_MIN_SHELLS", min_shells)
    system, x0, _ = build(["fullerene"] * 40, gains=[-1] * 40)
    one = run(system, x0, "CPU", 300, properties={"Threads": "1"})
    assert_identical(run(system, x0, "CPU", 300, properties={"Threads": "2"}), one)
    assert_identical(run(system, x0, "Reference", 300), one)


def test_batched_cpu_parameter_changes_mid_run_equal_reference():
    """updateParametersInContext mid-run: a spring, a pressure, a feedback and the windows change."""
    results = []
    for name in ("Reference", "CPU"):
        system, x0, _ = build(["fullerene"] * 10)
        properties = {"Threads": "1"} if name == "CPU" else None
        results.append(run(system, x0, name, 400, properties=properties, change=change_parameters(4)))
    assert results[0][3][2] == 0.2
    assert_identical(results[1], results[0])


def test_batched_cpu_going_back_in_steps_replays_windows():
    """setStepCount back to the start: the windows are evaluated again from the start on CPU too."""
    finals = [positions_after(["fullerene"] * 8, name, 150, go_back=True) for name in ("Reference", "CPU")]
    np.testing.assert_array_equal(finals[1], finals[0])
