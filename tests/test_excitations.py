"""Active excitations: the seeded schedules, their step timeline, and excitations in runs.

Runs (Reference platform, double): the single-excitation response of Fig. 2a, the number of
simultaneous excitations of Fig. S5, reproducibility of explicit and seeded schedules, and an
OpenMM run with excitations and feedback against the NumPy reference driven by the same events.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from openmm_shell.model.excitations import (
    EXCITE,
    EXTEND,
    PAPER_EXCITATION,
    RESTORE,
    Excitation,
    ExcitationTimeline,
    merged_events,
    nonperiodic_onsets,
    periodic_onsets,
    single_onsets,
)
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene, spring_lengths
from openmm_shell.model.reference import ReferenceShell, feedback_pressure
from openmm_shell.run.build import steps_of
from openmm_shell.run.runner import Run
from openmm_shell.run.scenes import load_scene, scene_network
from openmm_shell.run.schedules import excitation_onsets
from openmm_shell.run.schema import Scene

N_SPRINGS = fullerene().n_springs
REFERENCE = "integrator.platform=\"Reference\""


def run_scene_in(out: Path, scene: str, *overrides: str) -> Path:
    """Run a built-in scene with ``overrides`` on the Reference platform into ``out``."""
    Run.start(load_scene(scene, [REFERENCE, *overrides]), out, progress=False).run()
    return out


def read_area(out: Path) -> np.ndarray:
    """area.csv of a run as a structured array (columns time, area, pressure, n_excited, l_j...)."""
    return np.genfromtxt(out / "area.csv", delimiter=",", names=True)


def read_events(out: Path) -> list[tuple[float, int, str]]:
    """events.csv of a run as (time, spring, action) rows."""
    with open(out / "events.csv") as handle:
        return [(float(t), int(s), a) for t, s, a in csv.reader(handle) if t != "time"]


# --- schedules ---------------------------------------------------------------------------------
def test_periodic_onsets_every_interval():
    onsets = periodic_onsets(1.5, 3.0, 100.0, N_SPRINGS, np.random.default_rng(0))
    np.testing.assert_array_equal(onsets[:, 0], 1.5 + 3.0 * np.arange(33))  # 97.5 is the last before 100
    assert np.array_equal(onsets[:, 1], np.rint(onsets[:, 1]))
    assert 0 <= onsets[:, 1].min() and onsets[:, 1].max() < N_SPRINGS
    # the end is exclusive: an onset exactly at ``duration`` is not part of the run
    np.testing.assert_array_equal(periodic_onsets(0.0, 3.0, 9.0, N_SPRINGS, np.random.default_rng(0))[:, 0],
                                  [0.0, 3.0, 6.0])


def test_periodic_springs_uniform():
    springs = periodic_onsets(0.0, 1.0, 100_000.0, N_SPRINGS, np.random.default_rng(3))[:, 1].astype(int)
    counts = np.bincount(springs, minlength=N_SPRINGS)
    assert len(counts) == N_SPRINGS and counts.min() > 0  # every spring, none beyond the last
    expected = len(springs) / N_SPRINGS
    chi2 = np.sum((counts - expected) ** 2 / expected)
    assert chi2 < (N_SPRINGS - 1) + 5 * np.sqrt(2 * (N_SPRINGS - 1))


@pytest.mark.parametrize("a, b", [(0.0, 2.0), (0.5, 1.5)])
def test_nonperiodic_gaps_uniform(a, b):
    onsets = nonperiodic_onsets(2.0, (a, b), 20_000.0, N_SPRINGS, np.random.default_rng(5))
    assert onsets[0, 0] == 2.0 and onsets[-1, 0] < 20_000.0
    gaps = np.diff(onsets[:, 0])
    assert a <= gaps.min() < a + 0.01 and b - 0.01 < gaps.max() <= b
    n = len(gaps)
    assert abs(gaps.mean() - (a + b) / 2) < 5 * (b - a) / np.sqrt(12 * n)
    assert gaps.var() == pytest.approx((b - a) ** 2 / 12, rel=0.05)
    assert 20_000.0 - onsets[-1, 0] <= b  # the sequence runs to the end


def test_same_seed_same_sequence():
    for schedule in (lambda rng: periodic_onsets(0.0, 3.0, 3000.0, N_SPRINGS, rng),
                     lambda rng: nonperiodic_onsets(0.0, (0.0, 2.0), 3000.0, N_SPRINGS, rng),
                     lambda rng: single_onsets(0.0, None, N_SPRINGS, rng)):
        first, again = schedule(np.random.default_rng(11)), schedule(np.random.default_rng(11))
        np.testing.assert_array_equal(first, again)
    other = nonperiodic_onsets(0.0, (0.0, 2.0), 3000.0, N_SPRINGS, np.random.default_rng(12))
    assert not np.array_equal(other[:100], first[:100])


def test_longer_duration_extends_the_sequence():
    """A prefix does not depend on the duration, across the schedules' internal blocks of 4096."""
    for schedule in (lambda d: periodic_onsets(0.0, 0.5, d, N_SPRINGS, np.random.default_rng(2)),
                     lambda d: nonperiodic_onsets(0.0, (0.0, 2.0), d, N_SPRINGS, np.random.default_rng(2))):
        short, long = schedule(100.0), schedule(20_000.0)
        assert len(long) > 4096 + len(short)
        np.testing.assert_array_equal(long[:len(short)], short)
        assert long[len(short), 0] >= 100.0


def test_single_onset():
    np.testing.assert_array_equal(single_onsets(0.25, 17, N_SPRINGS, np.random.default_rng(0)), [[0.25, 17]])
    drawn = [single_onsets(0.0, None, N_SPRINGS, np.random.default_rng(s))[0, 1] for s in range(200)]
    assert all(0 <= d < N_SPRINGS for d in drawn) and len(set(drawn)) > 100


def test_scene_seed_decides_onsets_whatever_the_feedback():
    """Fig. 5 drives negative and positive feedback with one sequence."""
    def onsets(*overrides):
        return excitation_onsets(load_scene("nonperiodic", ["run.duration=500.0", *overrides]), N_SPRINGS)

    base = onsets("run.seed=4")
    for feedback in ("negative", "positive"):
        np.testing.assert_array_equal(onsets("run.seed=4", f"pressure.feedback=\"{feedback}\""), base)
    assert not np.array_equal(onsets("run.seed=5")[:50], base[:50])


# --- timeline ----------------------------------------------------------------------------------
def test_timeline_merges_redraws_of_an_excited_spring():
    """Spring 5 drawn at 0, 0.5, 1.5 (exactly at the end of the 0.5 lifetime), 2.5, 3.5 is one
    excitation restored at 4.5; drawn again at 4.6 it is a new one. Spring 7's restore at 2.2
    comes before spring 9's excitation at the same step."""
    onsets = np.array([[3.5, 5], [1.2, 7], [0.0, 5], [2.5, 5], [0.5, 5], [4.6, 5], [2.2, 9], [1.5, 5]])
    timeline = ExcitationTimeline.from_onsets(onsets, lifetime=1.0, dt=0.01)
    expected = [(0, 5, EXCITE), (50, 5, EXTEND), (120, 7, EXCITE), (150, 5, EXTEND), (220, 7, RESTORE),
                (220, 9, EXCITE), (250, 5, EXTEND), (320, 9, RESTORE), (350, 5, EXTEND), (450, 5, RESTORE),
                (460, 5, EXCITE), (560, 5, RESTORE)]
    got = list(zip(timeline.steps.tolist(), timeline.springs.tolist(), timeline.actions.tolist(), strict=True))
    assert got == expected
    assert len(timeline) == len(expected)


def test_timeline_rounds_onsets_to_the_step_grid():
    timeline = ExcitationTimeline.from_onsets(np.array([[0.304, 1], [0.996, 2]]), lifetime=3.0, dt=0.01)
    assert timeline.steps.tolist() == [30, 100, 330, 400]
    assert timeline.actions.tolist() == [EXCITE, EXCITE, RESTORE, RESTORE]


def test_timeline_orders_restore_then_excite_then_extend_at_one_step():
    """At one step: restores first, then fresh excitations, then extensions, whatever the spring
    numbers (here in the opposite order): a restore frees its spring before anything is applied."""
    onsets = np.array([[0.0, 20], [0.5, 3], [1.0, 3], [1.0, 5]])  # at 1.0: 20 restored, 5 excited, 3 extended
    timeline = ExcitationTimeline.from_onsets(onsets, lifetime=1.0, dt=0.01)
    got = list(zip(timeline.steps.tolist(), timeline.springs.tolist(), timeline.actions.tolist(), strict=True))
    assert got == [(0, 20, EXCITE), (50, 3, EXCITE), (100, 20, RESTORE), (100, 5, EXCITE), (100, 3, EXTEND),
                   (200, 3, RESTORE), (200, 5, RESTORE)]  # then by spring


def test_timeline_merges_redraws_of_any_spring():
    """A redraw is merged for every spring, not only the lowest-numbered one drawn: spring 8
    redrawn while excited extends; spring 1 beside it is unaffected."""
    timeline = ExcitationTimeline.from_onsets(np.array([[0.0, 1], [0.0, 8], [0.5, 8]]), lifetime=1.0, dt=0.01)
    got = list(zip(timeline.steps.tolist(), timeline.springs.tolist(), timeline.actions.tolist(), strict=True))
    assert got == [(0, 1, EXCITE), (0, 8, EXCITE), (50, 8, EXTEND), (100, 1, RESTORE), (150, 8, RESTORE)]


def test_timeline_lifetime_below_half_a_step_lasts_one_step():
    timeline = ExcitationTimeline.from_onsets(np.array([[0.2, 4]]), lifetime=0.004, dt=0.01)
    assert timeline.steps.tolist() == [20, 21] and timeline.actions.tolist() == [EXCITE, RESTORE]


def test_merged_events_of_two_timelines():
    """Replicas' actions in step order, replica order within a step; no timelines: empty arrays
    of the right kinds."""
    first = ExcitationTimeline.from_onsets(np.array([[0.1, 7], [0.3, 2]]), lifetime=0.1, dt=0.01)
    second = ExcitationTimeline.from_onsets(np.array([[0.1, 1], [0.25, 9]]), lifetime=0.1, dt=0.01)
    steps, replicas, springs, actions = merged_events([first, second])
    assert list(zip(steps.tolist(), replicas.tolist(), springs.tolist(), actions.tolist(), strict=True)) == [
        (10, 0, 7, EXCITE), (10, 1, 1, EXCITE), (20, 0, 7, RESTORE), (20, 1, 1, RESTORE), (25, 1, 9, EXCITE),
        (30, 0, 2, EXCITE), (35, 1, 9, RESTORE), (40, 0, 2, RESTORE)]
    empty = merged_events([])
    assert [len(a) for a in empty] == [0, 0, 0, 0]
    assert [a.dtype.kind for a in empty] == ["i", "i", "i", "U"]


def test_nonperiodic_onset_at_the_duration_is_left_out():
    """Gaps of exactly 1 (a = b): onsets at 0, 1, ..., 4; the one at t = duration = 5 is not in the run."""
    onsets = nonperiodic_onsets(0.0, (1.0, 1.0), 5.0, N_SPRINGS, np.random.default_rng(0))
    np.testing.assert_array_equal(onsets[:, 0], [0.0, 1.0, 2.0, 3.0, 4.0])


@pytest.mark.parametrize("count", [4095, 4096, 4097, 8193])
def test_onsets_across_the_spring_blocks(count):
    """Spring draws come in blocks of 4096: counts around a block's end get one spring per onset,
    the same prefix as a longer schedule."""
    onsets = periodic_onsets(0.0, 1.0, float(count), N_SPRINGS, np.random.default_rng(4))
    assert onsets.shape == (count, 2)
    longer = periodic_onsets(0.0, 1.0, 9000.0, N_SPRINGS, np.random.default_rng(4))
    np.testing.assert_array_equal(onsets, longer[:count])


def test_schedule_excitation_defaults_and_frozen():
    """The paper's excitation (l_eq -> 0.5 l_eq, K_ex = 10, t_r = 1) is the default, and frozen."""
    import dataclasses

    assert Excitation() == PAPER_EXCITATION == Excitation(length_factor=0.5, stiffness=10.0, lifetime=1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        PAPER_EXCITATION.lifetime = 3.0
    assert hash(Excitation()) == hash(PAPER_EXCITATION)
    timeline = ExcitationTimeline.from_onsets(np.array([[0.0, 1]]), 1.0, 0.01)
    with pytest.raises(dataclasses.FrozenInstanceError):
        timeline.steps = np.array([5, 105])


# --- single excitation, Fig. 2a ----------------------------------------------------------------
SINGLE_CASES = [("single-tr1", None), ("single-tr3", None), ("single-tr1", 2), ("single-tr3", 2)]


@pytest.fixture(scope="module")
def single_runs(tmp_path_factory) -> dict:
    """(scene, pinned spring) -> (area.csv, events) of a 7-time-unit run logging every spring.
    Unpinned, the seed picks spring 127 (a spoke); spring 2 is a 6:6 bond."""
    runs = {}
    for scene, spring in SINGLE_CASES:
        pin = [] if spring is None else [f"excitations.spring={spring}"]
        out = run_scene_in(tmp_path_factory.mktemp(scene), scene, "run.duration=7.0", "output.springs=\"all\"",
                           *pin)
        runs[scene, spring] = read_area(out), read_events(out)
    return runs


@pytest.mark.parametrize("scene, spring", SINGLE_CASES)
def test_single_excitation_response(single_runs, scene, spring):
    area, events = single_runs[scene, spring]
    lifetime = 1.0 if scene == "single-tr1" else 3.0
    excited = events[0][1]
    assert events == [(0.0, excited, EXCITE), (lifetime, excited, RESTORE)]
    assert spring is None or excited == spring
    t = area["time"]
    length = area[f"l_{excited}"] / area[f"l_{excited}"][0]  # normalised by the steady length l_s
    away = np.abs(t - lifetime) > 1e-9  # the row at the restore step: test_n_excited_at_action_steps
    np.testing.assert_array_equal(area["n_excited"][away], (t < lifetime)[away])
    lowest = int(np.argmin(length))
    assert length[lowest] < 0.1 and 0.2 <= t[lowest] <= 0.45
    assert 0.4 <= length[np.argmin(np.abs(t - 1.0))] <= 0.6
    if lifetime == 1.0:
        assert np.all(length[t >= 3.0] > 0.9)
    else:
        assert 0.4 <= length[(t >= 2.0) & (t <= 3.0)].mean() < 0.5
        assert np.all(length[(t >= 1.0) & (t <= 3.0)] < 0.6)
        assert np.all(length[t >= 6.0] > 0.9)
    others = [name for name in area.dtype.names if name.startswith("l_") and name != f"l_{excited}"]
    assert min(area[name][-1] / area[name][0] for name in others) > 0.97  # the rest barely moves at the end


@pytest.mark.parametrize("spring", [None, 2])
def test_lifetimes_agree_until_the_restore(single_runs, spring):
    """t_r = 1 and t_r = 3 are the same run up to the step at t = 1 (the restore acts on the
    force of that step, so the row at t = 1 is still common) and differ afterwards."""
    tr1, tr3 = single_runs["single-tr1", spring][0], single_runs["single-tr3", spring][0]
    common = tr1["time"] <= 1.0 + 1e-9
    for name in ("area",) + tuple(n for n in tr1.dtype.names if n.startswith("l_")):
        np.testing.assert_array_equal(tr1[name][common], tr3[name][common])
    assert abs(tr1["area"][common.sum() + 5] - tr3["area"][common.sum() + 5]) > 1e-6


def implied_excited(events: list[tuple[float, int, str]], times: np.ndarray, dt: float = 0.01
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Springs excited at each of ``times`` (R,) by the event log, counting the actions of the
    row's own step (a spring is excited on [onset, end)), and whether a row falls on an action's step."""
    change = np.array([{EXCITE: 1, EXTEND: 0, RESTORE: -1}[a] for _, _, a in events])
    event_steps = np.rint(np.array([t for t, _, _ in events]) / dt).astype(np.int64)
    row_steps = np.rint(times / dt).astype(np.int64)
    implied = np.concatenate([[0], np.cumsum(change)])[np.searchsorted(event_steps, row_steps, side="right")]
    return implied, np.isin(row_steps, event_steps)


# --- many excitations, Fig. S5 -----------------------------------------------------------------
def test_nonperiodic_number_of_excitations(tmp_path):
    """2000 time units of the non-periodic schedule (intervals in [0, 2], t_r = 1): on average
    one spring is excited, almost never more than 5. Started from the ground state (no
    equilibration): the count does not depend on the shape."""
    out = run_scene_in(tmp_path, "nonperiodic", "run.equilibrate=0.0", "run.duration=2000.0", "output.interval=0.1")
    area = read_area(out)
    n = area["n_excited"]
    assert len(n) == 20_001
    assert abs(n.mean() - 1.0) < 0.05
    assert np.mean((n >= 0) & (n <= 5)) >= 0.999
    # Between action steps the column is exactly the count the event log implies (rows at an
    # action's step: test_n_excited_at_action_steps).
    events = read_events(out)
    assert sum(a == EXTEND for _, _, a in events) > 0  # some springs were drawn while excited
    implied, at_action = implied_excited(events, area["time"])
    assert np.mean(at_action) < 0.2
    np.testing.assert_array_equal(n[~at_action], implied[~at_action])


# --- reproducibility ---------------------------------------------------------------------------
EXPLICIT = ["excitations.mode=\"explicit\"", "run.equilibrate=10.0", "run.duration=5.0"]


def test_explicit_events_reproducible(tmp_path):
    scene = [*EXPLICIT, "excitations.events=[[0.5, 10], [0.8, 10], [1.0, 50], [2.0, 10]]", "output.springs=[10, 50]",
             "output.triangles=[0, 7]"]
    first = run_scene_in(tmp_path / "a", "pressure-step", *scene)
    again = run_scene_in(tmp_path / "b", "pressure-step", *scene)
    for name in ("area.csv", "events.csv"):
        assert (first / name).read_bytes() == (again / name).read_bytes()
    # 0.8 re-draws spring 10 while excited (restored once, at 1.8); at 2.0 spring 50's restore is
    # logged before spring 10's fresh excitation.
    assert read_events(first) == [(0.5, 10, EXCITE), (0.8, 10, EXTEND), (1.0, 50, EXCITE), (1.8, 10, RESTORE),
                                  (2.0, 50, RESTORE), (2.0, 10, EXCITE), (3.0, 10, RESTORE)]


def test_n_excited_at_action_steps(tmp_path):
    """A row at the step of an action counts it, as the row at t = 0 counts an excitation at 0
    and as :func:`openmm_shell.analysis.simultaneous_excitations` does: a spring is excited on
    [onset, end of lifetime)."""
    out = run_scene_in(tmp_path, "pressure-step", *EXPLICIT,
                       "excitations.events=[[0.0, 3], [0.5, 10], [0.8, 10], [1.0, 50], [2.0, 10]]")
    area, events = read_area(out), read_events(out)
    implied, at_action = implied_excited(events, area["time"])
    assert at_action.sum() == 7  # rows every 0.1 fall on every action's step: 0, 0.5, 0.8, 1, 1.8, 2, 3
    expected = {0.0: 1, 0.5: 2, 1.0: 2, 1.5: 2, 1.8: 1, 2.0: 1, 3.0: 0}
    for t, count in expected.items():
        assert implied[np.argmin(np.abs(area["time"] - t))] == count
    np.testing.assert_array_equal(area["n_excited"], implied)


FEEDBACK_SCENE = ["run.equilibrate=50.0", "run.duration=40.0", "output.interval=0.1", "output.springs=\"all\""]


@pytest.fixture(scope="module")
def feedback_runs(tmp_path_factory) -> dict:
    """mode -> (scene, run directory, summary) of the built-in feedback scenes, 40 time units."""
    runs = {}
    for mode in ("negative", "positive"):
        scene = load_scene(f"feedback-{mode}", [REFERENCE, *FEEDBACK_SCENE])
        out = tmp_path_factory.mktemp(mode)
        summary = Run.start(scene, out, progress=False).run()
        runs[mode] = scene, out, summary
    return runs


def test_same_seed_same_events_for_both_feedbacks(feedback_runs):
    negative, positive = (read_events(feedback_runs[mode][1]) for mode in ("negative", "positive"))
    excites = [row for row in negative if row[2] == EXCITE]
    assert len(excites) > 20
    assert excites == [row for row in positive if row[2] == EXCITE]
    assert negative == positive


def reference_run(scene: Scene, events: list[tuple[float, int, str]]) -> tuple[float, np.ndarray, np.ndarray]:
    """What the run does, in NumPy: ground state, equilibrate at constant p0, then feedback with
    A0 = the area at t = 0, each event applied before the force evaluation of its step.

    Returns A0, the areas (R,) and spring lengths (R, M) at the output rows."""
    network = scene_network(scene)
    m, p, ex = scene.model, scene.pressure, scene.excitations
    dt = scene.integrator.dt
    shell = ReferenceShell(network, m.spring_law, m.spring_constant, m.mass, m.friction, dt,
                           pressure=p.value)
    shell.step(steps_of(scene.run.equilibrate, dt))
    A0 = shell.area()
    shell.feedback = PressureFeedback(p.feedback, p.value, A0, p.Amax)
    due: dict[int, list[tuple[int, str]]] = {}
    for time_, spring, action in events:
        due.setdefault(steps_of(time_, dt), []).append((spring, action))
    every, total = steps_of(scene.output.interval, dt), steps_of(scene.run.duration, dt)
    areas, lengths = [], []
    for step in range(total + 1):
        for spring, action in due.get(step, []):
            if action == RESTORE:
                shell.set_spring(spring, m.spring_constant, network.rest_lengths[spring])
            else:
                shell.set_spring(spring, ex.stiffness, ex.length_factor * network.rest_lengths[spring])
        if step % every == 0:
            areas.append(shell.area())
            lengths.append(spring_lengths(shell.positions, network.springs))
        if step < total:
            shell.step()
    return A0, np.array(areas), np.array(lengths)


@pytest.mark.parametrize("mode", ["negative", "positive"])
def test_run_with_excitations_and_feedback_matches_reference(feedback_runs, mode):
    scene, out, summary = feedback_runs[mode]
    events = read_events(out)
    dt, total = scene.integrator.dt, steps_of(scene.run.duration, scene.integrator.dt)
    timeline = ExcitationTimeline.from_onsets(excitation_onsets(scene, N_SPRINGS), scene.excitations.lifetime,
                                              dt)
    assert events == [(step * dt, spring, action) for step, spring, action
                      in zip(timeline.steps.tolist(), timeline.springs.tolist(), timeline.actions.tolist(), strict=True)
                      if step <= total]  # the log is the timeline up to the last step
    A0, areas, lengths = reference_run(scene, events)
    area = read_area(out)
    assert summary["A0"] == pytest.approx(A0, rel=1e-12)
    np.testing.assert_allclose(area["area"], areas, rtol=1e-9, atol=0)
    logged_lengths = np.column_stack([area[f"l_{j}"] for j in range(N_SPRINGS)])
    np.testing.assert_allclose(logged_lengths, lengths, rtol=1e-9, atol=0)
    feedback = PressureFeedback(mode, 0.1, A0, 1100.0)
    np.testing.assert_allclose(area["pressure"], feedback_pressure(areas, feedback), rtol=1e-9, atol=0)
    assert np.ptp(area["pressure"]) > 1e-3  # the feedback moved the pressure by more than 1 % of p0


# --- K, m and the excitation's parameters, Fig. S4 ---------------------------------------------
S4_VARIANTS = {"K2": ("single-K2",), "m2": ("single-m2",), "m2-zeta12": ("single-m2", "model.friction=12.0"),
               "Kex25-f0.7": ("single-tr1", "excitations.stiffness=25.0", "excitations.length_factor=0.7",
                              "excitations.spring=2")}


@pytest.mark.parametrize("engine", ["per-event", "windowed", "native"])
@pytest.mark.parametrize("variant", list(S4_VARIANTS))
def test_model_and_excitation_parameters_against_the_reference(tmp_path, variant, engine):
    """K = 2, m = 2 (zeta 6 and 12), K_ex = 25 with l -> 0.7 l: a single excitation on every
    engine against the NumPy reference driven by the logged events, every spring to 1e-9."""
    from openmm_shell import native

    if engine == "native" and not native.AVAILABLE:
        pytest.skip(native.UNAVAILABLE_REASON)
    name, *overrides = S4_VARIANTS[variant]
    scene = load_scene(name, [REFERENCE, *overrides, f'integrator.engine="{engine}"', "run.equilibrate=5.0",
                              "run.duration=1.5"])
    Run.start(scene, tmp_path, progress=False).run()
    events = read_events(tmp_path)
    assert [a for _, _, a in events] == [EXCITE, RESTORE]
    _, areas, lengths = reference_run(scene, events)
    area = read_area(tmp_path)
    np.testing.assert_allclose(area["area"], areas, rtol=1e-9, atol=0)
    logged = np.column_stack([area[f"l_{j}"] for j in range(N_SPRINGS)])
    np.testing.assert_allclose(logged, lengths, rtol=1e-9, atol=0)
    spring = events[0][1]
    assert logged[:, spring].min() < 0.9 * logged[0, spring]  # the excited spring did contract
