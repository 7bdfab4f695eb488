"""Ensembles of independent shells in one OpenMM Context (openmm_shell.ensemble) against the
single run and the independent NumPy implementation (ReferenceShell), and their checkpoints and
bit-for-bit resume, on the Reference platform."""

import base64
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from openmm_shell.analysis.ensembles import ensemble_series, pooled_decay_time
from openmm_shell.analysis.statistics import decay_time_with_error
from openmm_shell.engines.window_uploads import plan_chunk, slot_values
from openmm_shell.engines.windowed import WindowedEngine
from openmm_shell.model.excitations import RESTORE, Excitation, ExcitationTimeline
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.model.reference import BatchedReference, ReferenceShell, feedback_pressure
from openmm_shell.model.windows import ExcitationWindows
from openmm_shell.run.build import equilibrate
from openmm_shell.run.log import RunLog
from openmm_shell.run.runner import Run
from openmm_shell.run.scenes import SceneError, load_scene
from openmm_shell.run.schedules import REPLICA_KEY, excitation_onsets, replica_onsets, replica_seeds
from openmm_shell.tools.bench_replicas import benchmark_replicas

NETWORK = fullerene()
M = NETWORK.n_springs
DT, LIFETIME = 0.01, 1.0
EXCITATION = Excitation(0.5, 10.0, LIFETIME)
A0, AMAX = 651.36, 1100.0


def timeline(onsets) -> ExcitationTimeline:
    return ExcitationTimeline.from_onsets(np.asarray(onsets, dtype=np.float64).reshape(-1, 2), LIFETIME, DT)


def per_event_reference(start, timeline_, steps, feedback=None) -> ReferenceShell:
    """One shell in NumPy with the timeline's actions applied before the force of their step,
    as ExcitationReporter does in a single run."""
    shell = ReferenceShell(NETWORK, dt=DT, pressure=0.1, feedback=feedback)
    shell.positions = np.array(start, dtype=np.float64)
    k = 0
    for n in range(steps):
        while k < len(timeline_) and timeline_.steps[k] <= n:
            s = int(timeline_.springs[k])
            if timeline_.actions[k] == RESTORE:
                shell.set_spring(s, 1.0, NETWORK.rest_lengths[s])
            else:
                shell.set_spring(s, EXCITATION.stiffness, EXCITATION.length_factor * NETWORK.rest_lengths[s])
            k += 1
        shell.step(1)
    return shell


def relative(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


# --- one Context of R replicas against R NumPy references -------------------------------------
def replica_timelines() -> list[ExcitationTimeline]:
    """Four different schedules: two random non-periodic ones, a spring drawn again while excited
    (extend) and again soon after its restore (two windows of one bond in a chunk), and none."""
    scene = load_scene({"excitations": {"mode": "nonperiodic"}, "run": {"duration": 12.0, "replicas": 2, "seed": 7}})
    random = [ExcitationTimeline.from_onsets(o, LIFETIME, DT) for o in replica_onsets(scene, M)]
    crafted = timeline([[0.0, 5], [0.3, 5], [1.7, 5], [2.0, 9], [2.004, 100], [3.0, 5], [4.5, 9]])
    return random + [crafted, timeline(np.empty((0, 2)))]


@pytest.mark.parametrize("feedback_mode, slots, chunk_steps, epoch_steps", [
    ("negative", 1, 50, 2**22), ("positive", 2, 1000, 2**22), ("none", 3, 333, 400), ("negative", 1, 500, 2**22)])
def test_replicas_match_per_replica_numpy_references(reference_platform, relaxed_fullerene, feedback_mode, slots,
                                                     chunk_steps, epoch_steps):
    steps = 1200
    feedback = None if feedback_mode == "none" else PressureFeedback(feedback_mode, 0.1, A0, AMAX)
    timelines = replica_timelines()
    ensemble = WindowedEngine(NETWORK, len(timelines), reference_platform,
                              physics=ShellPhysics(feedback=feedback, excitation=EXCITATION), timelines=timelines,
                              slots=slots, chunk_steps=chunk_steps, epoch_steps=epoch_steps)
    ensemble.set_state(relaxed_fullerene)
    ensemble.step(700)
    ensemble.step(steps - 700)  # a second call continues mid-chunk
    x, v, p = ensemble.positions(), ensemble.velocities(), ensemble.pressures()
    areas = ensemble.areas()
    assert np.ptp(areas) > 1.0  # the replicas did follow different schedules
    for r, t in enumerate(timelines):
        reference = per_event_reference(relaxed_fullerene, t, steps, feedback)
        assert relative(x[r], reference.positions) < 1e-10
        assert np.max(np.abs(v[r] - reference.velocities)) * DT / np.max(np.abs(reference.positions)) < 1e-10
        assert areas[r] == pytest.approx(reference.area(), rel=1e-10)
        # the device's feedback law, p(A) of the current area (the next step's pressure)
        expected = 0.1 if feedback is None else feedback_pressure(reference.area(), feedback)
        assert p[r] == pytest.approx(expected, rel=1e-10)
    if epoch_steps < steps:  # the clock restarted: every held window was rewritten
        assert ensemble.epoch > 0
    if chunk_steps == 500:  # spring 5 of the crafted replica needs a new chunk for each of its windows
        assert ensemble.chunks > -(-steps // chunk_steps)  # more chunks than [0, 500), [500, 1000), [1000, 1200)


def test_batched_reference_matches_reference_shells(relaxed_fullerene):
    timelines = replica_timelines()[1:]
    feedback = PressureFeedback("negative", 0.1, A0, AMAX)
    batched = BatchedReference(NETWORK, len(timelines), EXCITATION, timelines, dt=DT, pressure=0.1, feedback=feedback)
    batched.positions = np.tile(relaxed_fullerene, (len(timelines), 1))
    batched.advance(400)
    x = batched.positions.reshape(len(timelines), -1, 3)
    for r, t in enumerate(timelines):
        reference = per_event_reference(relaxed_fullerene, t, 400, feedback)
        assert relative(x[r], reference.positions) < 1e-12
        assert batched.pressure[r] == pytest.approx(reference.pressure, rel=1e-12)


def test_excitation_windows_fill_slots_and_end_chunks():
    crafted = timeline([[0.0, 5], [0.2, 9], [1.5, 5], [1.6, 5]])  # spring 5: [0, 100) and [150, 260)
    windows = ExcitationWindows.from_timelines([timeline(np.empty((0, 2))), crafted], M)
    np.testing.assert_array_equal(windows.bonds, [M + 5, M + 5, M + 9])
    np.testing.assert_array_equal(windows.on, [0, 150, 20])
    np.testing.assert_array_equal(windows.off, [100, 260, 120])
    np.testing.assert_array_equal(windows.ordinal, [0, 1, 0])
    nothing = np.zeros(2 * M, np.int64)
    end, bonds, first = plan_chunk(windows, 0, 1000, 1, nothing, nothing)
    assert end == 150  # the second window of bond M + 5 cannot share its only slot
    np.testing.assert_array_equal(bonds, [M + 5, M + 9])
    np.testing.assert_array_equal(slot_values(windows, bonds, first, 1, origin=0), [[0, 100], [20, 120]])
    end, bonds, first = plan_chunk(windows, 0, 1000, 2, nothing, nothing)
    assert end == 1000
    np.testing.assert_array_equal(slot_values(windows, bonds, first, 2, origin=0), [[0, 100, 150, 260],
                                                                                  [20, 120, -1, -1]])
    held_lo, held_hi = nothing.copy(), nothing.copy()
    held_hi[[M + 5, M + 9]] = 1  # after the first chunk with one slot
    end, bonds, first = plan_chunk(windows, 150, 1000, 1, held_lo, held_hi)
    np.testing.assert_array_equal(bonds, [M + 5])  # spring 9's window has expired
    assert end == 1150 and first.tolist() == [1]
    np.testing.assert_array_equal(slot_values(windows, bonds, first, 1, origin=100), [[50, 160]])
    held_hi[M + 5] = 2  # with two slots, both windows were loaded at once: nothing to reload
    end, bonds, first = plan_chunk(windows, 150, 1000, 2, held_lo, held_hi)
    assert end == 1150 and len(bonds) == 0
    counts = windows.n_excited(2, M, np.array([0, 19, 20, 100, 119, 120, 150, 259, 260]))
    np.testing.assert_array_equal(counts[:, 0], 0)
    np.testing.assert_array_equal(counts[:, 1], [1, 1, 2, 1, 1, 0, 1, 1, 0])


# --- scenes: the single run, seeds, pooled statistics ------------------------------------------
def small_scene(**sections) -> dict:
    base = {"run": {"equilibrate": 5.0, "duration": 4.0}, "pressure": {"feedback": "negative"},
            "output": {"interval": 0.1, "springs": [3, 7], "triangles": [0, 5]}}
    for name, body in sections.items():
        base[name] = {**base.get(name, {}), **body}
    return load_scene(base)


def test_identical_event_lists_give_the_single_run(tmp_path):
    events = {"mode": "explicit", "events": [[0.0, 3], [0.5, 3], [1.2, 100], [1.25, 7], [2.0, 3]]}
    Run.start(small_scene(excitations=events), tmp_path / "single", progress=False).run()
    summary = Run.start(small_scene(excitations=events, run={"replicas": 3}), tmp_path / "ensemble",
                                progress=False).run()
    assert summary["status"] == "completed" and summary["replica_steps"] == 3 * 400
    single = np.loadtxt(tmp_path / "single" / "area.csv", delimiter=",", skiprows=1)
    rows = np.loadtxt(tmp_path / "ensemble" / "area.csv", delimiter=",", skiprows=1)
    header = (tmp_path / "ensemble" / "area.csv").read_text().splitlines()[0]
    assert header == "time,replica,area,pressure,n_excited,a_0,a_5,l_3,l_7"
    assert single[:, 3].max() == 3  # three springs excited at once at t = 1.3
    for r in range(3):
        mine = np.delete(rows[rows[:, 1] == r], 1, axis=1)
        assert mine.shape == single.shape
        np.testing.assert_allclose(mine, single, rtol=1e-10, atol=0)
    single_events = (tmp_path / "single" / "events.csv").read_text().splitlines()[1:]
    ensemble_events = [line.split(",") for line in (tmp_path / "ensemble" / "events.csv").read_text().splitlines()[1:]]
    for r in range(3):
        assert [f"{t},{s},{a}" for t, rep, s, a in ensemble_events if rep == str(r)] == single_events


def test_replica_seeds_are_independent_and_reproducible():
    scene = load_scene({"excitations": {"mode": "nonperiodic"}, "run": {"duration": 2000.0, "replicas": 5}})
    onsets = replica_onsets(scene, M)
    np.testing.assert_array_equal(onsets[0], excitation_onsets(scene, M))  # replica 0 is the single run
    for again, first in zip(replica_onsets(scene, M), onsets, strict=True):
        np.testing.assert_array_equal(again, first)
    more = replica_onsets(scene.replace(run={"replicas": 8}), M)
    for r in range(5):  # adding replicas changes none of the existing ones
        np.testing.assert_array_equal(more[r], onsets[r])
    other_seed = replica_onsets(scene.replace(run={"seed": 2}), M)
    assert not np.array_equal(other_seed[1], onsets[1])
    assert [s.spawn_key for s in replica_seeds(1, 3)] == [(), (REPLICA_KEY, 1), (REPLICA_KEY, 2)]
    # Independence: equal springs at equal positions of two sequences happen with probability
    # 1/M, and the gaps between onsets are uncorrelated across replicas.
    n = min(len(o) for o in onsets)
    assert n > 1900
    pairs = [(a, b) for a in range(5) for b in range(a + 1, 5)]
    matches = sum(int(np.sum(onsets[a][:n, 1] == onsets[b][:n, 1])) for a, b in pairs)
    expected = len(pairs) * n / M
    assert abs(matches - expected) < 4 * np.sqrt(expected)
    gaps = [np.diff(o[:n, 0]) for o in onsets]
    for a, b in pairs:
        assert abs(np.corrcoef(gaps[a], gaps[b])[0, 1]) < 4 / np.sqrt(n)


def test_pooling_excludes_equilibration(tmp_path):
    scene = small_scene(run={"equilibrate": 20.0, "duration": 40.0, "replicas": 3},
                        excitations={"mode": "nonperiodic"}, output={"springs": [], "triangles": []})
    summary = Run.start(scene, tmp_path, progress=False).run()
    assert summary["replica_steps"] == 3 * 4000  # equilibration steps are not counted
    times, areas = ensemble_series(tmp_path)
    np.testing.assert_allclose(times, 0.1 * np.arange(401), atol=1e-12)  # nothing logged before t = 0
    relaxed, _ = equilibrate(scene, NETWORK)
    assert NETWORK.total_area(relaxed) > 2.5 * NETWORK.total_area()  # 20 time units at p0: far from the ground state
    np.testing.assert_allclose(areas[:, 0], NETWORK.total_area(relaxed), rtol=1e-12)
    assert len({tuple(a) for a in areas[:, 1:].round(9)}) == 3  # different schedules, different series
    kept_times, kept = ensemble_series(tmp_path, discard=10.0)
    assert kept_times[0] == pytest.approx(10.0) and kept.shape == (3, 301)
    np.testing.assert_array_equal(kept, areas[:, 100:])
    pooled, taus = pooled_decay_time(tmp_path, discard=10.0)
    expected, expected_taus = decay_time_with_error(list(areas[:, 100:]), 0.1)
    np.testing.assert_allclose(taus, expected_taus, rtol=1e-12)
    assert pooled.tau == pytest.approx(expected.tau, rel=1e-12)
    assert pooled.stderr == pytest.approx(expected.stderr, rel=1e-9)
    assert 0 < pooled.tau < 40
    _, pressures = ensemble_series(tmp_path, "pressure", discard=10.0)
    law = PressureFeedback("negative", 0.1, summary["A0"], AMAX)
    np.testing.assert_allclose(pressures, feedback_pressure(kept, law), rtol=1e-12)


def test_benchmark_rows_agree_with_numpy():
    rows = benchmark_replicas([1, 3], ["Reference", "CUDA"], steps=30)
    reference_rows = [row for row in rows if row["platform"] == "Reference"]
    assert [row["replicas"] for row in reference_rows] == [1, 3]
    for row in reference_rows:
        assert row["precision"] == "double"
        assert row["max_relative_deviation"] < 1e-10
        assert row["replica_steps_per_second"] > 0 and row["numpy_replica_steps_per_second"] > 0


# --- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, key", [({"replicas": 0}, "replicas"), ({"slots": 0}, "slots"),
                                         ({"chunk_steps": 0}, "chunk_steps"),
                                         ({"timelines": [timeline(np.empty((0, 2)))]}, "timelines")])
def test_bad_ensemble_arguments_name_the_argument(reference_platform, kwargs, key):
    arguments = {"replicas": 2, **kwargs}
    with pytest.raises(ValueError, match=key):
        WindowedEngine(NETWORK, arguments.pop("replicas"), reference_platform, **arguments)


def test_unsupported_scene_keys_and_platforms_are_refused(tmp_path):
    with pytest.raises(SceneError, match="output.trajectory_interval"):
        small_scene(run={"replicas": 2}, output={"trajectory_interval": 1.0})
    with pytest.raises(ValueError, match="platforms"):
        benchmark_replicas([1], ["Cuda"], steps=1)


def test_cli_dispatches_replicas_to_the_ensemble(tmp_path):
    """`openmm-shell run SCENE --set run.replicas=R` runs R shells: R rows per logged time, and
    replica 0 repeats the single run's excitation sequence."""
    from openmm_shell.cli import main

    common = ["--set", "run.duration=4.0", "--set", "run.equilibrate=20.0", "--set", "output.interval=1.0",
              "--quiet"]
    assert main(["run", "nonperiodic", "--out", str(tmp_path / "ens"), "--set", "run.replicas=3"] + common) == 0
    assert main(["run", "nonperiodic", "--out", str(tmp_path / "one")] + common) == 0
    rows = np.genfromtxt(tmp_path / "ens" / "area.csv", delimiter=",", names=True)
    assert len(rows) == 3 * 5 and sorted(set(rows["replica"].astype(int))) == [0, 1, 2]
    single = np.genfromtxt(tmp_path / "one" / "area.csv", delimiter=",", names=True)
    np.testing.assert_allclose(rows["area"][rows["replica"] == 0], single["area"], rtol=1e-12)


# --- checkpoints and resume ------------------------------------------------------------------
@pytest.mark.parametrize("slots, chunk_steps, epoch_steps", [(1, 333, 400), (2, 1000, 2**22)])
def test_saved_state_restores_excitation_windows_exactly(reference_platform, relaxed_fullerene, slots, chunk_steps,
                                                         epoch_steps):
    """OpenMM checkpoints hold no per-bond parameters: load_state re-uploads the windows held at
    the checkpoint (taken mid-chunk while springs are excited), and the continuation equals the
    uninterrupted ensemble bit for bit; the Context checkpoint alone does not."""
    timelines = replica_timelines()
    physics = ShellPhysics(feedback=PressureFeedback("negative", 0.1, A0, AMAX), excitation=EXCITATION)
    arguments = {"physics": physics, "timelines": timelines, "slots": slots, "chunk_steps": chunk_steps,
                 "epoch_steps": epoch_steps}

    def built() -> WindowedEngine:
        ensemble = WindowedEngine(NETWORK, len(timelines), reference_platform, **arguments)
        ensemble.set_state(relaxed_fullerene)
        return ensemble

    def windows(ensemble: WindowedEngine) -> list:
        return [list(ensemble.springs.getBondParameters(b)[2]) for b in range(ensemble.springs.getNumBonds())]

    whole = built()
    whole.step(517)
    assert whole.n_excited(np.array([517])).sum() >= 2 and whole.chunk_end > 517
    state = json.loads(json.dumps(whole.save_state()))  # what checkpoint.json holds
    restored = built()
    restored.load_state(state)
    assert windows(restored) == windows(whole)
    assert sum(row[1:] != [-1.0] * (2 * slots) for row in windows(whole)) >= 2  # windows were held
    context_only = built()
    context_only.context.loadCheckpoint(base64.b64decode(state["openmm"]))
    context_only.step_count, context_only.epoch, context_only.chunk_end = 517, whole.epoch, whole.chunk_end
    for ensemble in (whole, restored, context_only):
        ensemble.step(683)
    assert whole.epoch == restored.epoch and (whole.epoch > 0) == (epoch_steps < 1200)
    np.testing.assert_array_equal(restored.positions(), whole.positions())
    np.testing.assert_array_equal(restored.velocities(), whole.velocities())
    np.testing.assert_array_equal(restored.pressures(), whole.pressures())
    assert (restored.chunks, restored.uploads) == (whole.chunks, whole.uploads)
    assert relative(context_only.positions(), whole.positions()) > 1e-4  # without the windows it drifts away


#: Three replicas, non-periodic excitations, negative feedback; checkpoints every 2.37 time units
#: fall between logged rows (0.2) and inside chunks (1000 steps).
KILL_SCENE = ["run.replicas=3", "pressure.feedback=\"negative\"", "run.equilibrate=20.0", "run.duration=100.0",
              "run.checkpoint_interval=2.37", "run.checkpoint_wall=0.0", "output.interval=0.2",
              "output.springs=[3, 100]", "output.triangles=[0]", "integrator.platform=\"Reference\"",
              "integrator.engine=\"windowed\""]
KILL_OUTPUTS = ("area.csv", "events.csv")


def cli(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "openmm_shell.cli", *args, "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def kill_run_args(out: Path) -> list[str]:
    return ["run", "nonperiodic", "--out", str(out), "--overwrite"] + [a for s in KILL_SCENE for a in ("--set", s)]


def lines_written(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def test_ensemble_sigkill_then_resume_is_byte_identical(tmp_path):
    """SIGKILL an ensemble run at random progress points (polled on area.csv, so independent of
    the machine's speed), `openmm-shell resume` each time: area.csv and events.csv equal an
    uninterrupted run's byte for byte."""
    whole = tmp_path / "whole"
    proc = cli(*kill_run_args(whole))
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    total_lines = lines_written(whole / "area.csv")
    assert total_lines == 1 + 3 * 501
    assert json.loads((whole / "checkpoint.json").read_text())["step"] == 10000
    out = tmp_path / "killed"
    proc = cli(*kill_run_args(out))
    for target in np.sort(np.random.default_rng(11).uniform(0.1, 0.9, size=2)) * total_lines:
        deadline = time.monotonic() + 300  # a hung run fails the test instead of hanging it
        while proc.poll() is None and lines_written(out / "area.csv") < target:
            assert time.monotonic() < deadline, "no progress towards the kill point in 300 s"
            time.sleep(0.005)
        assert proc.poll() is None, "the run ended before its kill point"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        rows = [line.split(",") for line in (out / "area.csv").read_text().splitlines()]
        assert all(len(row) == len(rows[0]) == 8 for row in rows[:-1])  # every complete row is whole
        proc = cli("resume", str(out)) if (out / "checkpoint.json").exists() else cli(*kill_run_args(out))
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    for name in KILL_OUTPUTS:
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name
    assert json.loads((out / "summary.json").read_text())["window_uploads"] == \
        json.loads((whole / "summary.json").read_text())["window_uploads"]


def test_ensemble_disk_full_trims_rows_and_resumes(tmp_path, capsys, monkeypatch):
    """An OSError mid-row (disk full) exits 1 with one line and leaves whole rows only; the run
    then resumes from its checkpoint to the uninterrupted run's bytes, and a completed run is
    not resumed again."""
    from openmm_shell.cli import main

    args = ["--set", "run.replicas=3", "--set", "run.equilibrate=5.0", "--set", "run.duration=4.0",
            "--set", "run.checkpoint_interval=1.0", "--set", "run.checkpoint_wall=0.0",
            "--set", "excitations.mode=\"nonperiodic\"",
            "--set", "output.springs=[3]", "--quiet"]
    assert main(["run", "feedback-negative", "--out", str(tmp_path / "whole")] + args) == 0
    write_rows = RunLog._write_rows

    def failing(self, rows, n_excited):
        fit = int(np.sum(rows.steps < 250))
        write_rows(self, rows[:fit], n_excited[:fit])
        if fit < len(rows):
            self.files["area.csv"].write("2.5,0,65")  # half a row reaches the disk, then it is full
            self.files["area.csv"].flush()
            raise OSError(28, "No space left on device", self.files["area.csv"].name)

    monkeypatch.setattr(RunLog, "_write_rows", failing)
    capsys.readouterr()
    assert main(["run", "feedback-negative", "--out", str(tmp_path / "full")] + args) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0]
    text = (tmp_path / "full" / "area.csv").read_text()
    assert text.endswith("\n") and text.count("\n") == 1 + 3 * 25  # rows up to t = 2.4
    assert json.loads((tmp_path / "full" / "checkpoint.json").read_text())["step"] == 200
    monkeypatch.setattr(RunLog, "_write_rows", write_rows)
    assert main(["resume", str(tmp_path / "full"), "--quiet"]) == 0
    for name in KILL_OUTPUTS:
        assert (tmp_path / "full" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name
    capsys.readouterr()
    assert main(["resume", str(tmp_path / "full")]) == 0
    assert "already completed (t = 4.0); nothing to do" in capsys.readouterr().out
