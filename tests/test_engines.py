"""The engine interface: both engines against the NumPy reference and each other, exact
continuation through save_state/load_state, platform and precision read from the Context, and
the scene key that picks an engine (Reference and CPU platforms)."""

from __future__ import annotations

import json

import numpy as np
import openmm as mm
import pytest

from openmm_shell import native
from openmm_shell.cli import main
from openmm_shell.engines import ENGINES, PerEventEngine
from openmm_shell.model.excitations import Excitation, ExcitationTimeline, nonperiodic_onsets
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.model.reference import BatchedReference, feedback_pressure
from openmm_shell.run.schema import default_engine

NETWORK = fullerene()
DT, STEPS = 0.01, 2000
EXCITATION = Excitation(0.5, 10.0, 1.0)
#: The engines built here (the native one where its plugin is).
BUILT = sorted(name for name in ENGINES if name != "native" or native.AVAILABLE)
FEEDBACK = PressureFeedback("negative", 0.1, 651.0, 1100.0)


def timeline(seed: int = 3) -> ExcitationTimeline:
    onsets = nonperiodic_onsets(0.0, (0.0, 2.0), STEPS * DT, NETWORK.n_springs, np.random.default_rng(seed))
    return ExcitationTimeline.from_onsets(onsets, EXCITATION.lifetime, DT)


def build(name: str, platform: mm.Platform, feedback: PressureFeedback | None = FEEDBACK, start=None):
    engine = ENGINES[name](NETWORK, 1, platform, physics=ShellPhysics(feedback=feedback, excitation=EXCITATION, dt=DT),
                           timelines=[timeline()])
    if start is not None:
        engine.set_state(start)
    return engine


@pytest.mark.parametrize("name", BUILT)
@pytest.mark.parametrize("feedback", [None, FEEDBACK], ids=["constant", "negative"])
def test_engine_matches_numpy_reference(reference_platform, relaxed_fullerene, name, feedback):
    """Reference platform, double: 2000 steps of non-periodic excitations, to 1e-10."""
    engine = build(name, reference_platform, feedback, relaxed_fullerene)
    engine.step(777)
    engine.step(STEPS - 777)
    reference = BatchedReference(NETWORK, 1, EXCITATION, [timeline()], feedback=feedback, dt=DT, pressure=0.1)
    reference.positions = relaxed_fullerene.copy()
    reference.advance(STEPS)
    x = engine.positions()
    assert x.shape == (1, NETWORK.n_vertices, 3) and engine.velocities().shape == x.shape
    scale = np.max(np.abs(reference.positions))
    assert np.max(np.abs(x[0] - reference.positions)) / scale < 1e-10
    assert np.max(np.abs(engine.velocities()[0] - reference.velocities)) * DT / scale < 1e-10
    assert engine.areas()[0] == pytest.approx(reference.replica_areas()[0], rel=1e-12)
    expected = 0.1 if feedback is None else feedback_pressure(reference.replica_areas()[0], feedback)
    assert engine.pressures()[0] == pytest.approx(expected, rel=1e-10)
    assert engine.step_count == STEPS
    excited = engine.n_excited(np.array([STEPS]))[0, 0]
    assert excited == len(reference.stiffness[reference.stiffness != 1.0])  # springs with K_ex now


def test_engines_agree(reference_platform, relaxed_fullerene):
    """The two engines' force expressions differ, so they agree to rounding, not bit for bit."""
    a, b = (build(name, reference_platform, FEEDBACK, relaxed_fullerene) for name in ("per-event", "windowed"))
    a.step(STEPS)
    b.step(STEPS)
    assert np.max(np.abs(a.positions() - b.positions())) / np.max(np.abs(a.positions())) < 1e-11


@pytest.mark.parametrize("name", BUILT)
def test_save_state_continues_bit_for_bit(reference_platform, relaxed_fullerene, name):
    """Saved mid-excitation and loaded into a fresh engine: the next 700 steps are identical."""
    whole = build(name, reference_platform, FEEDBACK, relaxed_fullerene)
    whole.step(503)
    state = json.loads(json.dumps(whole.save_state()))  # what a checkpoint file holds
    whole.step(700)
    resumed = build(name, reference_platform, FEEDBACK)
    resumed.load_state(state)
    assert resumed.step_count == 503
    resumed.step(700)
    np.testing.assert_array_equal(resumed.positions(), whole.positions())
    np.testing.assert_array_equal(resumed.velocities(), whole.velocities())


@pytest.mark.parametrize("platform_name, precision", [("Reference", "double"), ("CPU", "mixed")])
def test_platform_and_precision_come_from_the_context(platform_name, precision):
    engine = build("windowed", mm.Platform.getPlatformByName(platform_name))
    assert (engine.platform_name, engine.precision) == (platform_name, precision)
    assert engine.context.getPlatform().getName() == platform_name


@pytest.mark.parametrize(("values", "message"), [
    ({"mass": 0.0}, "mass must be positive, got 0.0"),
    ({"temperature": -1.0}, "temperature must be finite and non-negative, got -1.0"),
    ({"temperature": float("inf")}, "temperature must be finite and non-negative, got inf"),
    ({"noise_seed": -1}, "noise_seed must be an integer >= 0, got -1"),
    ({"noise_seed": 1.5}, "noise_seed must be an integer >= 0, got 1.5")])
def test_physics_refuses_bad_values_in_one_line(values, message):
    """What an engine built from Python refuses before any Context exists (a scene's keys are checked
    at load)."""
    with pytest.raises(ValueError) as error:
        ShellPhysics(**values)
    assert str(error.value) == message


def test_per_event_engine_runs_one_shell(reference_platform):
    with pytest.raises(ValueError, match="replicas = 2"):
        PerEventEngine(NETWORK, 2, reference_platform)


SHORT = ["--set", "run.equilibrate=2.0", "--set", "run.duration=3.0", "--quiet"]


@pytest.mark.parametrize("overrides, engine", [([], default_engine(1)), (["run.replicas=2"], default_engine(2)),
                                               (["integrator.engine=\"windowed\""], "windowed")])
def test_scene_picks_the_engine(tmp_path, overrides, engine):
    """Reference by default; the summary names the engine that ran and the platform the Context used."""
    args = [a for o in overrides for a in ("--set", o)]
    assert main(["run", "feedback-negative", "--out", str(tmp_path)] + SHORT + args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert (summary["engine"], summary["platform"], summary["precision"]) == (engine, "Reference", "double")


def test_windowed_engine_with_one_shell_logs_as_the_per_event_engine(tmp_path):
    """Same scene, R = 1: the same columns and events, areas within rounding."""
    for name in ("per-event", "windowed"):
        assert main(["run", "feedback-negative", "--out", str(tmp_path / name), "--set",
                     f"integrator.engine=\"{name}\""] + SHORT) == 0
    a, b = ((tmp_path / name / "area.csv").read_text().splitlines() for name in ("per-event", "windowed"))
    assert a[0] == b[0] == "time,area,pressure,n_excited"
    np.testing.assert_allclose(np.loadtxt(a[1:], delimiter=","), np.loadtxt(b[1:], delimiter=","), rtol=1e-11)
    events = [(tmp_path / name / "events.csv").read_text() for name in ("per-event", "windowed")]
    assert events[0] == events[1] and events[0].count("\n") > 3


@pytest.mark.parametrize("name", BUILT)
def test_cpu_platform_runs_on_cpu(tmp_path, name):
    """The summary's platform and precision are the Context's: OpenMM's CPU platform is mixed for
    the Custom* forces; the native plugin's kernels compute in double there too."""
    assert main(["run", "periodic", "--out", str(tmp_path), "--platform", "CPU", "--set",
                 f"integrator.engine=\"{name}\""] + SHORT) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert (summary["engine"], summary["platform"]) == (name, "CPU")
    assert summary["precision"] == ("double" if name == "native" else "mixed")


def test_ensemble_summary_has_final_area_per_replica(tmp_path):
    assert main(["run", "nonperiodic", "--out", str(tmp_path), "--set", "run.replicas=3"] + SHORT) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    rows = np.genfromtxt(tmp_path / "area.csv", delimiter=",", names=True)
    last = rows[rows["time"] == rows["time"].max()]
    assert summary["final_area"] == last["area"].tolist() and len(set(summary["final_area"])) == 3


def test_progress_goes_to_stderr(tmp_path, capsys):
    """tqdm on a non-terminal stderr: a final line at 100 % with the step count, nothing on stdout but the result."""
    assert main(["run", "pressure-step", "--out", str(tmp_path), "--set", "run.duration=5.0"]) == 0
    captured = capsys.readouterr()
    assert "100%" in captured.err and "500/500" in captured.err
    assert captured.out.count("\n") == 1 and captured.out.startswith("steady area")
