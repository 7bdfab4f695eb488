"""The native engine (the C++ plugin) against the independent NumPy reference and the Custom*
engines, on the Reference and CPU platforms; skipped with the reason when the plugin is not built."""

from __future__ import annotations

import json

import numpy as np
import openmm as mm
import pytest

from openmm_shell import native
from openmm_shell.cli import main
from openmm_shell.engines import ENGINES
from openmm_shell.model.excitations import Excitation, ExcitationTimeline, nonperiodic_onsets
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.model.reference import BatchedReference

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"native plugin not built: {native.UNAVAILABLE_REASON}")

NETWORK = fullerene()
DT, STEPS = 0.01, 10_000
EXCITATION = Excitation(0.5, 10.0, 1.0)
FEEDBACKS = {"constant": None, "negative": PressureFeedback("negative", 0.1, 651.0, 1100.0),
             "positive": PressureFeedback("positive", 0.1, 651.0, 1100.0)}


def timelines(replicas: int, steps: int = STEPS) -> list[ExcitationTimeline]:
    """A different non-periodic schedule per replica (seeds 10, 11, ...)."""
    return [ExcitationTimeline.from_onsets(nonperiodic_onsets(0.0, (0.0, 2.0), steps * DT, NETWORK.n_springs,
                                                              np.random.default_rng(10 + r)), 1.0, DT)
            for r in range(replicas)]


def engine(name: str, platform: mm.Platform, schedule: list[ExcitationTimeline], feedback, start, **options):
    built = ENGINES[name](NETWORK, len(schedule), platform,
                          physics=ShellPhysics(feedback=feedback, excitation=EXCITATION, dt=DT), timelines=schedule,
                          **options)
    built.set_state(start)
    return built


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("mode, replicas", [("constant", 1), ("negative", 1), ("positive", 1), ("negative", 7),
                                            ("constant", 7)])
def test_native_matches_numpy_reference(reference_platform, relaxed_fullerene, mode, replicas):
    """Reference platform, double, 10^4 steps of windows with different schedules: 1e-10 relative."""
    schedule = timelines(replicas)
    built = engine("native", reference_platform, schedule, FEEDBACKS[mode], relaxed_fullerene)
    built.step(4321)
    built.step(STEPS - 4321)
    reference = BatchedReference(NETWORK, replicas, EXCITATION, schedule, feedback=FEEDBACKS[mode], dt=DT,
                                 pressure=0.1)
    reference.positions = np.tile(relaxed_fullerene, (replicas, 1))
    reference.advance(STEPS)
    x = built.positions().reshape(-1, 3)
    assert relative(x, reference.positions) < 1e-10
    assert relative(built.velocities().reshape(-1, 3), reference.velocities) < 1e-10
    np.testing.assert_allclose(built.areas(), reference.replica_areas(), rtol=1e-10)
    assert np.ptp(built.areas()) > (1.0 if replicas > 1 else -1.0)  # different schedules, different shells


@pytest.mark.parametrize("name, replicas", [("per-event", 1), ("windowed", 7)])
def test_native_matches_custom_engines(reference_platform, relaxed_fullerene, name, replicas):
    schedule = timelines(replicas, 3000)
    a = engine("native", reference_platform, schedule, FEEDBACKS["negative"], relaxed_fullerene)
    b = engine(name, reference_platform, schedule, FEEDBACKS["negative"], relaxed_fullerene)
    a.step(3000)
    b.step(3000)
    assert relative(a.positions(), b.positions()) < 1e-11
    np.testing.assert_allclose(a.pressures(), b.pressures(), rtol=1e-11)


def test_native_save_state_continues_bit_for_bit(reference_platform, relaxed_fullerene):
    schedule = timelines(3, 2000)
    whole = engine("native", reference_platform, schedule, FEEDBACKS["positive"], relaxed_fullerene)
    whole.step(777)
    state = json.loads(json.dumps(whole.save_state()))
    whole.step(1000)
    resumed = engine("native", reference_platform, schedule, FEEDBACKS["positive"], relaxed_fullerene)
    resumed.load_state(state)
    resumed.step(1000)
    np.testing.assert_array_equal(resumed.positions(), whole.positions())


def test_native_cpu_independent_of_threads(relaxed_fullerene):
    """CPU platform: 1 and 2 threads give the same bits (a fixed order of the sums)."""
    cpu = mm.Platform.getPlatformByName("CPU")
    schedule = timelines(16, 1000)
    runs = []
    for threads in ("1", "2"):
        built = ENGINES["native"](NETWORK, 16, cpu, {"Threads": threads},
                                  physics=ShellPhysics(feedback=FEEDBACKS["negative"], excitation=EXCITATION, dt=DT),
                                  timelines=schedule)
        built.set_state(relaxed_fullerene)
        built.step(1000)
        runs.append(built.positions())
    np.testing.assert_array_equal(runs[0], runs[1])


def test_native_cpu_matches_reference(reference_platform, relaxed_fullerene):
    schedule = timelines(4, 1000)
    a = engine("native", reference_platform, schedule, FEEDBACKS["negative"], relaxed_fullerene)
    b = engine("native", mm.Platform.getPlatformByName("CPU"), schedule, FEEDBACKS["negative"], relaxed_fullerene)
    a.step(1000)
    b.step(1000)
    assert relative(b.positions(), a.positions()) < 1e-6


SCENES = ("pressure-step", "single-tr1", "single-tr3", "single-p005", "single-K2", "single-m2", "periodic",
          "nonperiodic", "feedback-negative", "feedback-positive")


@pytest.mark.parametrize("scene, overrides", [(name, []) for name in SCENES]
                         + [("feedback-positive", ["run.replicas=3"]), ("nonperiodic", ["run.replicas=2"]),
                            ("pressure-step", ["output.trajectory_interval=1.0"])])
def test_scenes_run_on_native(tmp_path, scene, overrides):
    """Every built-in scene, Reference platform: the rows agree with the Custom* engines' to rounding."""
    args = ["--set", "run.equilibrate=2.0", "--set", "run.duration=4.0", "--quiet"]
    args += [a for o in overrides for a in ("--set", o)]
    assert main(["run", scene, "--out", str(tmp_path / "native"), "--set", "integrator.engine=\"native\""] + args) == 0
    custom = "windowed" if any(o.startswith("run.replicas") for o in overrides) else "per-event"
    assert main(["run", scene, "--out", str(tmp_path / custom), "--set", f"integrator.engine=\"{custom}\""] + args) == 0
    summary = json.loads((tmp_path / "native" / "summary.json").read_text())
    assert summary["engine"] == "native" and summary["status"] == "completed"
    a, b = (np.genfromtxt(tmp_path / name / "area.csv", delimiter=",", names=True) for name in ("native", custom))
    assert a.dtype.names == b.dtype.names
    for column in a.dtype.names:
        np.testing.assert_allclose(a[column], b[column], rtol=1e-10, atol=1e-12, err_msg=column)
