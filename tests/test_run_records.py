"""A run's records against what the device did and what the scene means, not against the
package's own host formulas (Reference platform unless a test names another).

- the ``pressure`` column of ``area.csv`` against the pressure the device used in the next force
  evaluation: the per-event engine's context parameter, the windowed engine's probes, the native
  force's per-shell pressure;
- the platform and precision in ``summary.json`` against the Context's;
- ``events.csv`` against the scene's schedule: periodic onsets exactly every ``interval``,
  non-periodic gaps uniform on ``interval_range`` (KS), springs uniform (chi-square),
  ``excitations.start`` honoured, lifetimes exact to the step.
"""

from __future__ import annotations

import csv
import types
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from openmm_shell import native
from openmm_shell.engines.base import Engine
from openmm_shell.model.forces import PRESSURE
from openmm_shell.model.network import fullerene
from openmm_shell.run import build
from openmm_shell.run.runner import Run
from openmm_shell.run.scenes import load_scene

REFERENCE = 'integrator.platform="Reference"'
N_SPRINGS = fullerene().n_springs
ENGINES = ["per-event", "windowed",
           pytest.param("native", marks=pytest.mark.skipif(not native.AVAILABLE, reason=native.UNAVAILABLE_REASON))]


def started(tmp_path: Path, scene: str, *overrides: str) -> Run:
    return Run.start(load_scene(scene, list(overrides)), tmp_path, progress=False)


# --- the logged pressure is the device's -------------------------------------------------------
def device_pressure_recorder(engine) -> list[np.ndarray]:
    """Wrap ``engine.step`` so that each one-step call appends the pressure each replica's force
    used in that step, read from the device: (R,) per step, in step order."""
    used: list[np.ndarray] = []
    step = engine.step

    def recording_step(n_steps: int) -> None:
        assert n_steps == 1, "the run is logged every step"
        if engine.name == "windowed":  # the probes hold p(A(x_n)), the input of the next force
            used.append(np.array(engine.pressures()))
        step(n_steps)
        if engine.name == "per-event":  # the integrator set the parameter from A(x_n), then kicked
            used.append(np.array([engine.context.getParameter(PRESSURE)]))
        elif engine.name == "native":  # the force's per-shell pressure at its last evaluation, at x_n
            used.append(np.array(engine.force.getShellPressures(engine.context)))

    engine.step = recording_step
    return used


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("mode", ["negative", "positive"])
def test_logged_pressure_is_the_pressure_the_device_used(tmp_path, engine, mode):
    """Feedback with excitations, every step logged (R = 2, or 1 for per-event): each row's
    pressure equals the one the device's force used at that step, bit for bit (a law recomputed
    from the host's area would differ in the last bits)."""
    replicas = 1 if engine == "per-event" else 2
    run = started(tmp_path, f"feedback-{mode}", REFERENCE, f'integrator.engine="{engine}"', "run.equilibrate=20.0",
                  "run.duration=3.0", "output.interval=0.01", f"run.replicas={replicas}", "run.seed=3")
    if engine == "native":  # step by step through the generic path (its rows are the recorder's: test_fast_records)
        run.engine.advance = types.MethodType(Engine.advance, run.engine)
    used = device_pressure_recorder(run.engine)
    run.run()
    rows = np.genfromtxt(tmp_path / "area.csv", delimiter=",", names=True)
    logged = rows["pressure"].reshape(-1, replicas)  # one row per step and replica
    assert logged.shape == (301, replicas) and len(used) == 300
    np.testing.assert_array_equal(logged[:-1], np.array(used))
    assert np.ptp(logged) > 1e-4  # the excitations moved the area, the feedback the pressure


# --- platform and precision come from the Context ----------------------------------------------
def cpu_or_skip():
    import openmm as mm

    try:
        mm.Platform.getPlatformByName("CPU")
    except mm.OpenMMException:
        pytest.skip("the CPU platform is not present")


@pytest.mark.parametrize("engine", ENGINES)
def test_a_run_asked_for_cpu_ran_on_cpu(tmp_path, engine):
    cpu_or_skip()
    run = started(tmp_path, "pressure-step", 'integrator.platform="CPU"', f'integrator.engine="{engine}"',
                  "run.equilibrate=0.0", "run.duration=0.1")
    summary = run.run()
    assert run.engine.context.getPlatform().getName() == "CPU"
    assert summary["platform"] == "CPU"
    # CPU has no Precision property: single-precision forces, double integration; native: double.
    assert summary["precision"] == ("double" if engine == "native" else "mixed")


def test_summary_reads_the_platform_from_the_context(tmp_path, monkeypatch):
    """A scene asking for CPU whose Context ends up on Reference is reported as Reference: the
    summary is not a copy of the scene."""
    cpu_or_skip()
    import openmm as mm

    reference = mm.Platform.getPlatformByName("Reference")
    monkeypatch.setattr(build, "openmm_platform", lambda name, precision: (reference, {}))
    run = started(tmp_path, "pressure-step", 'integrator.platform="CPU"', 'integrator.engine="per-event"',
                  "run.equilibrate=0.0", "run.duration=0.1")
    summary = run.run()
    assert run.scene.integrator.platform == "CPU"
    assert (summary["platform"], summary["precision"]) == ("Reference", "double")


# --- events.csv means what the scene says ------------------------------------------------------
def read_events(out: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """events.csv as steps (dt = 0.01), springs and actions."""
    with open(out / "events.csv") as handle:
        rows = [row for row in csv.reader(handle)][1:]
    steps = np.rint(np.array([float(t) for t, _, _ in rows]) / 0.01).astype(np.int64)
    return steps, np.array([int(s) for _, s, _ in rows]), np.array([a for _, _, a in rows])


def schedule_run(tmp_path: Path, *overrides: str) -> Path:
    """A run from the ground state (no equilibration), one area row per 10 time units."""
    started(tmp_path, "nonperiodic", REFERENCE, "run.equilibrate=0.0", "output.interval=10.0", *overrides).run()
    return tmp_path


def test_periodic_onsets_exactly_every_interval(tmp_path):
    out = schedule_run(tmp_path, 'excitations.mode="periodic"', "excitations.interval=2.5", "excitations.start=1.5",
                       "run.duration=1000.0")
    steps, springs, actions = read_events(out)
    onsets = steps[actions != "restore"]
    np.testing.assert_array_equal(onsets, 150 + 250 * np.arange(400))  # 1.5, 4.0, ..., 998.5
    assert set(actions) == {"excite", "restore"}  # t_r = 1 < 2.5: never redrawn while excited


@pytest.fixture(scope="module")
def nonperiodic_events(tmp_path_factory):
    """steps, springs, actions and area rows of 4000 time units of non-periodic excitations,
    gaps uniform on [0.5, 1.5], the first at t = 7.25, lifetime 1.37, seed 7."""
    out = schedule_run(tmp_path_factory.mktemp("nonperiodic"), "excitations.interval_range=[0.5, 1.5]",
                       "excitations.start=7.25", "excitations.lifetime=1.37", "run.duration=4000.0", "run.seed=7")
    return (*read_events(out), np.genfromtxt(out / "area.csv", delimiter=",", names=True))


def test_nonperiodic_gaps_uniform_on_the_interval_range(nonperiodic_events):
    steps, _, actions, _ = nonperiodic_events
    gaps = np.diff(steps[actions != "restore"]) * 0.01
    assert len(gaps) > 3900
    assert 0.5 <= gaps.min() < 0.52 and 1.48 < gaps.max() <= 1.5
    # Onsets are rounded to the step (dt = 0.01): a KS distance below 0.005 comes from the rounding.
    result = stats.kstest(gaps, stats.uniform(0.5, 1.0).cdf)
    assert result.pvalue > 0.01, result
    assert stats.kstest(gaps, stats.uniform(0.0, 2.0).cdf).pvalue < 1e-10  # the paper's [0, 2] would fail


def test_excited_springs_uniform(nonperiodic_events):
    _, springs, actions, _ = nonperiodic_events
    drawn = springs[actions != "restore"]
    counts = np.bincount(drawn, minlength=N_SPRINGS)
    assert len(counts) == N_SPRINGS and counts.min() > 0  # every spring, none beyond the last
    assert stats.chisquare(counts).pvalue > 0.01


def test_excitations_start_is_honoured(nonperiodic_events):
    steps, _, actions, area = nonperiodic_events
    assert steps[0] == 725 and actions[0] == "excite"
    assert area["n_excited"][0] == 0  # the row at t = 0: nothing excited before the start


def test_lifetimes_exact_to_the_step(nonperiodic_events):
    """Each spring is restored exactly 137 steps after its last onset; a redraw within that
    lifetime is an ``extend`` and one after it a fresh ``excite``."""
    steps, springs, actions, _ = nonperiodic_events
    assert (actions == "extend").sum() > 0
    for spring in np.unique(springs):
        mine = springs == spring
        excited, last_onset = False, -(10**9)
        for step, action in zip(steps[mine].tolist(), actions[mine].tolist(), strict=True):
            if action == "excite":
                assert not excited and step > last_onset + 137  # an onset at exactly +137 extends
                excited, last_onset = True, step
            elif action == "extend":
                assert excited and step - last_onset <= 137
                last_onset = step
            else:
                assert excited and step == last_onset + 137
                excited = False
        assert not excited or last_onset + 137 > 400_000  # only a lifetime past the end stays open
