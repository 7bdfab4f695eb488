"""The native plugin's GPU kernels (plugin/platforms/common) on OpenCL against the Reference platform.

Here OpenCL runs through PoCL on the CPU (Debian's pocl-opencl-icd; `.ci/run` installs it), which
tests the same kernel code that CUDA compiles. OpenCL sums forces in 64-bit fixed point, so it
cannot equal Reference bit for bit; the tolerances below are the deviations measured here (PoCL
3.1, OpenMM 8.6.1; docs/gpu.md) with a margin of 7-20. After 2000 steps of three shells with
windows, both feedback signs, a loose spring and a HarmonicBondForce, the largest relative
deviation of a shell's area was 1.5e-9 (double), 4.9e-8 (mixed) and 5.2e-7 (single). Over 10^5
steps of the paper's shell with feedback and 700 excitations it stays at most 1.1e-9, 1.8e-7 and
5.8e-7 (the Custom* per-event engine on OpenCL, double: 9.4e-8 after 2000 steps).
Platforms: OpenCL (double, mixed, single) and Reference.
"""

from __future__ import annotations

import numpy as np
import openmm as mm
import pytest
from native_systems import build, change_parameters, positions_after, run
from openmm import unit

from openmm_shell import native
from openmm_shell.engines.native import NativeEngine
from openmm_shell.engines.per_event import PerEventEngine
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics

pytestmark = pytest.mark.skipif(
    "OpenCL" not in native.PLATFORMS,
    reason="no OpenCL kernels here: " + native.GPU_UNAVAILABLE.get("OpenCL", native.UNAVAILABLE_REASON))

ShellForce = native.ShellForce
#: Largest relative deviation of a shell's area from Reference after 2000 steps, per precision.
AREA_TOLERANCE_2000 = {"double": 1e-8, "mixed": 1e-6, "single": 1e-5}
#: The same after 10^5 steps of one shell with feedback and excitations.
AREA_TOLERANCE_100000 = {"double": 1e-8, "mixed": 2e-6, "single": 5e-6}
KINDS = ["fullerene", "fullerene", "icosphere"]


def opencl(precision: str) -> dict[str, str]:
    return {"Precision": precision}


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.abs(b)))


@pytest.fixture(scope="module")
def reference_2000():
    system, x0, _ = build(KINDS, gains=[1, -1, 0], loose_springs=1, harmonic=True)
    return system, x0, run(system, x0, "Reference", 2000)


@pytest.mark.parametrize("precision", ["double", "mixed", "single"])
def test_opencl_trajectory_follows_reference(reference_2000, precision):
    """Positions, energy, areas and the on-device feedback pressures after 2000 steps."""
    system, x0, reference = reference_2000
    x, energy, areas, pressures = run(system, x0, "OpenCL", 2000, opencl(precision))
    assert np.max(np.abs(reference[0] - x0)) > 0.1  # it moved
    assert relative(areas, reference[2]) < AREA_TOLERANCE_2000[precision]
    assert relative(pressures, reference[3]) < AREA_TOLERANCE_2000[precision]
    assert np.max(np.abs(x - reference[0])) < 10 * AREA_TOLERANCE_2000[precision] * np.max(np.abs(reference[0]))
    assert energy == pytest.approx(reference[1], rel=10 * AREA_TOLERANCE_2000[precision])


def test_opencl_feedback_and_windows_act_on_the_device(reference_2000):
    """The device's pressures are Eqs. 12-13 of its own areas (to rounding), and dropping the windows
    or the feedback moves the result far outside the OpenCL-Reference deviation."""
    system, x0, reference = reference_2000
    _, _, areas, pressures = run(system, x0, "OpenCL", 2000, opencl("double"))
    force = ShellForce.cast(system.getForce(0))
    for shell, sign in ((0, 1), (1, -1)):
        gain, p0, a0, amax = force.getShellFeedback(shell)
        assert gain == sign
        assert pressures[shell] == pytest.approx(p0 * (1 + gain * (areas[shell] - a0) / (amax - a0)), rel=1e-14)
    assert pressures[2] == force.getShellPressure(2)
    for changed in (build(KINDS, gains=[1, -1, 0], loose_springs=1, harmonic=True, windows=False),
                    build(KINDS, gains=None, loose_springs=1, harmonic=True)):
        other = run(changed[0], changed[1], "OpenCL", 2000, opencl("double"))
        assert relative(other[2], reference[2]) > 1e3 * AREA_TOLERANCE_2000["double"]


def test_opencl_double_beats_the_custom_engine(relaxed_fullerene):
    """The issue's bar: relative area deviation from Reference <= 1e-7 after 2000 steps of the
    relaxed shell with the paper's positive feedback (Eq. 13) and excitations, and no worse than the
    Custom* per-event engine on the same OpenCL platform and precision."""
    network = fullerene()
    feedback = PressureFeedback("positive", 0.1, 651.36, 1100.0)
    onsets = np.array([[1.0, 3], [4.0, 100], [6.5, 3], [9.0, 250], [12.0, 17]])
    physics = dict(physics=ShellPhysics(pressure=0.1, feedback=feedback),
                   timelines=[ExcitationTimeline.from_onsets(onsets, 1.0, 0.01)])
    ends = {}
    for key, engine_class, platform in (("reference", NativeEngine, "Reference"), ("native", NativeEngine, "OpenCL"),
                                        ("custom", PerEventEngine, "OpenCL")):
        properties = opencl("double") if platform == "OpenCL" else {}
        engine = engine_class(network, 1, mm.Platform.getPlatformByName(platform), properties, **physics)
        assert engine.platform_name == platform
        engine.set_state(relaxed_fullerene)
        engine.step(2000)
        ends[key] = network.total_area(engine.positions()[0])
    native_deviation = abs(ends["native"] - ends["reference"]) / ends["reference"]
    custom_deviation = abs(ends["custom"] - ends["reference"]) / ends["reference"]
    assert native_deviation < 1e-7
    assert native_deviation <= custom_deviation


def test_opencl_stays_within_tolerance_over_100000_steps(relaxed_fullerene):
    """10^5 steps (1000 time units) of the relaxed shell with positive feedback and 700 random
    excitations: the area's relative deviation from Reference at 2000 and 10^5 steps, per precision."""
    network = fullerene()
    rng = np.random.default_rng(3)
    onsets = np.c_[np.sort(rng.uniform(0, 1000, 700)), rng.integers(0, network.n_springs, 700)]
    physics = dict(physics=ShellPhysics(pressure=0.1, feedback=PressureFeedback("positive", 0.1, 651.36, 1100.0)),
                   timelines=[ExcitationTimeline.from_onsets(onsets, 1.0, 0.01)])
    areas = {}
    for key, platform in (("reference", "Reference"), ("mixed", "OpenCL"), ("single", "OpenCL")):
        properties = opencl(key) if platform == "OpenCL" else {}
        engine = NativeEngine(network, 1, mm.Platform.getPlatformByName(platform), properties, **physics)
        engine.set_state(relaxed_fullerene)
        areas[key] = []
        for steps in (2000, 100000):
            engine.step(steps - engine.step_count)
            areas[key].append(network.total_area(engine.positions()[0]))
    assert abs(areas["reference"][1] - areas["reference"][0]) > 1.0  # the excitations moved it
    for precision in ("mixed", "single"):
        deviations = np.abs(np.subtract(areas[precision], areas["reference"])) / areas["reference"]
        assert deviations[0] < AREA_TOLERANCE_2000[precision]
        assert deviations[1] < AREA_TOLERANCE_100000[precision]


@pytest.mark.parametrize("precision", ["double", "single"])
def test_opencl_checkpoint_restores_exactly(precision):
    """Run, checkpoint, run on; load the checkpoint and run on again: the same bits (forces are summed
    in fixed point and the area sums in a fixed order, so a run repeats on one device)."""
    system, x0, _ = build(KINDS, gains=[1, -1, 0])
    integrator = native.NativeFrictionLeapfrogIntegrator(0.01, 6.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("OpenCL"), opencl(precision))
    context.setPositions(x0)
    integrator.step(150)
    checkpoint = context.createCheckpoint()
    force = ShellForce.cast(system.getForce(0))
    ends = []
    for _ in range(2):
        context.loadCheckpoint(checkpoint)
        integrator.step(150)  # crosses windows that switch on at steps 20-141 + 5 s and last 60 steps
        state = context.getState(getPositions=True, getVelocities=True)
        ends.append((state.getPositions(asNumpy=True).value_in_unit(unit.nanometer),
                     state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond),
                     force.getShellAreas(context), context.getStepCount()))
    np.testing.assert_array_equal(ends[0][0], ends[1][0])
    np.testing.assert_array_equal(ends[0][1], ends[1][1])
    assert ends[0][2] == ends[1][2]
    assert ends[0][3] == ends[1][3] == 300


def test_opencl_parameter_changes_and_going_back_follow_reference():
    """updateParametersInContext mid-run (a spring, a pressure, a feedback, a new window), then
    setStepCount back to 0 from the start positions: the windows are found again."""
    ends = {}
    for name in ("Reference", "OpenCL"):
        system, x0, _ = build(KINDS)
        ends[name] = run(system, x0, name, 400, opencl("double") if name == "OpenCL" else None,
                         change=change_parameters(1))
    assert ends["OpenCL"][3][2] == 0.2
    assert relative(ends["OpenCL"][2], ends["Reference"][2]) < AREA_TOLERANCE_2000["double"]
    replays = [positions_after(KINDS, "OpenCL", 150, opencl("double"), go_back=back) for back in (False, True)]
    np.testing.assert_array_equal(replays[1], replays[0])


def test_opencl_forces_and_energy_at_fixed_positions_equal_reference():
    """One evaluation: forces to OpenMM's fixed-point resolution (2^-32 per term), energy to 1e-12."""
    system, x0, _ = build(KINDS, gains=[1, -1, 0], loose_springs=1)
    results = []
    for name, properties in (("Reference", {}), ("OpenCL", opencl("double"))):
        context = mm.Context(system, native.NativeFrictionLeapfrogIntegrator(0.01, 6.0),
                             mm.Platform.getPlatformByName(name), properties)
        context.setPositions(x0)
        state = context.getState(getForces=True, getEnergy=True)
        results.append((state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer),
                        state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)))
    assert np.max(np.abs(results[1][0])) > 0.1
    assert np.max(np.abs(results[1][0] - results[0][0])) < 1e-8
    assert results[1][1] == pytest.approx(results[0][1], rel=1e-12)


def test_native_engine_on_opencl_reads_areas_on_the_device():
    """The engine on OpenCL: areas and pressures come from the device and equal those computed from
    the downloaded positions; what crossed to the host is counted."""
    network = fullerene()
    area = network.total_area(network.positions)
    engine = NativeEngine(network, 3, mm.Platform.getPlatformByName("OpenCL"), opencl("double"),
                          physics=ShellPhysics(feedback=PressureFeedback("negative", 0.1, area, 1.7 * area)))
    assert (engine.platform_name, engine.precision, engine.on_device) == ("OpenCL", "double", True)
    engine.step(300)
    before = dict(engine.host_traffic)
    device_areas, device_pressures = engine.areas(), engine.pressures()
    assert engine.host_traffic["calls"] == before["calls"] + 3  # energy, areas, pressures: once for both
    host_areas = np.array([network.total_area(x) for x in engine.positions()])
    np.testing.assert_allclose(device_areas, host_areas, rtol=1e-13)
    np.testing.assert_allclose(device_pressures, engine.physics.feedback.pressure(host_areas), rtol=1e-13)
    assert engine.counters()["host_transfer_bytes"] == engine.host_traffic["bytes"] > 0


def test_gpu_check_runs_on_opencl_at_small_sizes():
    """`bench --gpu` (examples/gpu_check.sh) at small sizes: every part gives its numbers, the native
    engine's deviations are within the tolerances above, and rows past the budget are skipped."""
    from openmm_shell.tools.bench_gpu import gpu_check, gpu_table

    rows = gpu_check("OpenCL", correctness_replicas=2, correctness_steps=100, replica_counts=(3,), windowed_max=3,
                     replica_steps=60, sphere_subdivisions=(1,), sphere_steps=10, precisions=("mixed",),
                     log=lambda line: None)
    parts = {(r["part"], r["engine"], r["precision"]): r for r in rows}
    for precision in ("double", "mixed", "single"):
        assert 0 < parts["correctness", "native", precision]["area_deviation"] < AREA_TOLERANCE_2000[precision]
        assert parts["correctness", "windowed", precision]["area_deviation"] > 0
    assert parts["replicas", "native", "mixed"]["replica_steps_per_second"] > 0
    assert parts["replicas", "windowed", "mixed"]["workload_seconds"] > 0
    assert parts["one big shell", "per-event", "mixed"]["vertices"] == 42
    assert gpu_table(rows).count("\n") == len(rows) + 1
    skipped = gpu_check("OpenCL", correctness_replicas=2, correctness_steps=10, replica_counts=(3,),
                        sphere_subdivisions=(), budget=0.0, log=lambda line: None)
    assert len(skipped) == 6 + 4 and all(r["note"].startswith("skipped") for r in skipped)


def test_an_ensemble_scene_runs_on_opencl_through_the_run_loop(tmp_path):
    """`openmm-shell run` on OpenCL: the native engine by default, the same rows and events as on
    Reference (areas to 1e-7: the equilibration runs on the platform too), the traffic in the summary."""
    from openmm_shell.run.runner import Run
    from openmm_shell.run.scenes import load_scene

    base = {"run": {"equilibrate": 5.0, "duration": 4.0, "replicas": 3}, "pressure": {"feedback": "negative"},
            "excitations": {"mode": "nonperiodic"}}
    Run.start(load_scene(base), tmp_path / "reference", progress=False).run()
    scene = load_scene({**base, "integrator": {"platform": "OpenCL", "precision": "double"}})
    assert scene.integrator.engine == "native"
    summary = Run.start(scene, tmp_path / "opencl", progress=False).run()
    assert (summary["status"], summary["engine"], summary["platform"], summary["precision"]) == \
        ("completed", "native", "OpenCL", "double")
    assert summary["host_transfer_calls"] > 0 and summary["host_transfer_bytes"] > 0
    reference, opencl_rows = (np.loadtxt(tmp_path / name / "area.csv", delimiter=",", skiprows=1)
                              for name in ("reference", "opencl"))
    assert opencl_rows.shape == reference.shape == (3 * 41, 5)
    np.testing.assert_array_equal(opencl_rows[:, [0, 1, 4]], reference[:, [0, 1, 4]])  # time, replica, n_excited
    np.testing.assert_allclose(opencl_rows[:, 2:4], reference[:, 2:4], rtol=1e-7)  # area, pressure
    assert (tmp_path / "opencl" / "events.csv").read_text() == (tmp_path / "reference" / "events.csv").read_text()
