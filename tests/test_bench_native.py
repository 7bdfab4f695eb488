"""The native-engine benchmarks' own numbers: the compiled scalar-loop yardstick against the NumPy
reference, the one-shell bench rows of the native engine, and the paper-workload runner on a tiny
share of the workload. Platform: Reference (the yardstick runs outside OpenMM)."""

from __future__ import annotations

import numpy as np
import pytest

from openmm_shell import native
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.reference import ReferenceShell
from openmm_shell.tools import bench, yardstick
from openmm_shell.tools.bench_workload import PAPER_REPLICA_TIME, PARTS, fastest_identical_platform, run_workload

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"native plugin not built: {native.UNAVAILABLE_REASON}")


@pytest.mark.parametrize("feedback", [None, "negative", "positive"])
def test_yardstick_follows_the_numpy_reference(feedback):
    network = fullerene()
    start = 1.1 * network.positions
    law = None if feedback is None else PressureFeedback(feedback, 0.1, network.total_area(network.positions), 1100.0)
    reference = ReferenceShell(network, pressure=0.1, feedback=law)
    reference.positions = start.copy()
    reference.step(1500)
    seconds, positions = yardstick.run_yardstick(network, start, 3, 1500, pressure=0.1, feedback=law)
    assert seconds > 0
    assert np.max(np.abs(positions - start)) > 0.1  # it moved
    for replica in positions:  # every copy, to round-off (the order of the sums differs)
        assert np.max(np.abs(replica - reference.positions)) < 1e-11 * np.max(np.abs(reference.positions))


def test_one_shell_bench_has_native_rows_on_reference():
    rows, _ = bench.benchmark(["Reference"], steps=20, repeats=1, warmup=5, log_interval=10,
                              workloads=[bench.Workload(False, False, False), bench.Workload(True, True, True)])
    engines = {(r["workload"], r["engine"]) for r in rows}
    assert engines == {("plain", "NumPy"), ("plain", "per-event"), ("plain", "native"), ("plain", "compiled loop"),
                       ("feedback + excitations + logging", "NumPy"),
                       ("feedback + excitations + logging", "per-event"),
                       ("feedback + excitations + logging", "native")}
    assert all(r["steps_per_second"] > 0 and r["ratio"] > 0 for r in rows)


def test_workload_runner_on_a_tiny_share(tmp_path):
    """One run of 4 replicas x 80 time units: its rows, its wall time split into parts, a decay time."""
    fraction = 4 * 80.0 / PAPER_REPLICA_TIME
    row = run_workload(tmp_path, 0.01, replicas=4, platform="Reference", fraction=fraction)
    assert (row["duration"], row["replica_steps"], row["series"], row["platform"]) == (80, 4 * 8000, 4, "Reference")
    lines = (tmp_path / "run" / "area.csv").read_text().splitlines()
    assert len(lines) == 1 + 4 * 81  # header, then 4 replicas x t = 0, 1, ..., 80
    parts = [row[k] for k in PARTS]
    assert all(p > 0 for p in parts) and sum(parts) == pytest.approx(row["wall_seconds"])
    assert 1.0 < row["tau_c"] < 10.0  # C_AA decays within a few time units (paper: 3.5), 4 short series
    with pytest.raises(ValueError, match="too short"):
        run_workload(tmp_path, 0.01, replicas=50, fraction=fraction)


def test_fastest_identical_platform_is_cpu_from_a_block_of_replicas():
    expected = "CPU" if "CPU" in native.PLATFORMS else "Reference"
    assert (fastest_identical_platform(1), fastest_identical_platform(100)) == ("Reference", expected)


@pytest.mark.parametrize("feedback", ["none", "negative"])
def test_tradeoff_runs_agree_between_native_and_per_event_on_reference(feedback):
    """The trade-off's statistics run (non-periodic excitations) on both engines: the same samples to round-off."""
    from openmm_shell.model.physics import ShellPhysics
    from openmm_shell.tools.bench_engines import negative_feedback
    from openmm_shell.tools.simulate import Variant
    from openmm_shell.tools.tradeoff_measure import nonperiodic_run

    network = fullerene()
    steady = bench.relaxed_positions(network, duration=30.0)
    physics = ShellPhysics(feedback=negative_feedback(network, steady) if feedback == "negative" else None)
    runs = [nonperiodic_run(network, steady, physics, Variant(kind=kind), 20.0, seed=2)
            for kind in ("per-event", "native")]
    assert runs[0].stable and runs[1].stable
    np.testing.assert_array_equal(runs[0].times, runs[1].times)
    assert np.ptp(runs[0].areas) > 1.0  # the excitations move the area
    assert np.max(np.abs(runs[1].areas - runs[0].areas)) < 1e-12 * runs[0].areas.max()
    assert np.max(np.abs(runs[1].final - runs[0].final)) < 1e-11
