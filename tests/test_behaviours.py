"""Behaviours of a run that no other test pins with numbers (Reference platform unless a test
names another): an explicit pressure.A0 and the refusal of Amax <= A0 measured; the network
kinds and the C60 bond lengths in scenes, run against the NumPy reference; checkpoints by the
wall clock (a fake clock); resume on the CPU platform; the guard's inverted-triangle record
across a resume; the progress bar; Ctrl-C.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import openmm as mm
import pytest

from openmm_shell import native
from openmm_shell.cli import main
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene, icosphere
from openmm_shell.model.reference import ReferenceShell, feedback_pressure
from openmm_shell.run import runner
from openmm_shell.run.files import RunError
from openmm_shell.run.runner import Run
from openmm_shell.run.scenes import load_scene, scene_network
from openmm_shell.run.schema import Scene

REFERENCE = 'integrator.platform="Reference"'
ENGINES = ["per-event", "windowed",
           pytest.param("native", marks=pytest.mark.skipif(not native.AVAILABLE, reason=native.UNAVAILABLE_REASON))]


def area_rows(out: Path) -> np.ndarray:
    return np.genfromtxt(out / "area.csv", delimiter=",", names=True)


# --- pressure.A0 ---------------------------------------------------------------------------------
def test_feedback_run_with_an_explicit_A0(tmp_path):
    """Negative feedback around A0 = 640 (below the steady area 651.08 after 100 time units): the
    run completes with A0 = 640 in its summary, the pressure at t = 0 is p0 (1 - (651.08 - 640) /
    (1100 - 640)) = 0.09759 and every row follows Eq. (12) around 640, not around the steady area."""
    summary = Run.start(load_scene("feedback-negative", [REFERENCE, "pressure.A0=640.0", "run.duration=5.0"]),
                        tmp_path, progress=False).run()
    assert summary["status"] == "completed" and summary["A0"] == 640.0
    assert summary["steady_area"] == pytest.approx(651.08, abs=0.01)
    rows = area_rows(tmp_path)
    assert rows["pressure"][0] == pytest.approx(0.1 * (1 - (summary["steady_area"] - 640.0) / 460.0), rel=1e-12)
    assert rows["pressure"][0] == pytest.approx(0.09759, abs=1e-5)
    law = PressureFeedback("negative", 0.1, 640.0, 1100.0)
    np.testing.assert_allclose(rows["pressure"], feedback_pressure(rows["area"], law), rtol=1e-12)


def test_amax_not_above_the_measured_A0_is_refused(tmp_path):
    """Amax = 600 passes the scene checks (A0 unknown until the shell has relaxed) and is refused
    once A0 = 651.08 is measured, naming pressure.Amax, before any row is written."""
    scene = load_scene("feedback-negative", [REFERENCE, "pressure.Amax=600.0", "run.equilibrate=100.0"])
    with pytest.raises(RunError, match=r"^pressure\.Amax = 600\.0 must exceed A0 = 651\.0"):
        Run.start(scene, tmp_path, progress=False)
    assert not (tmp_path / "area.csv").exists() or len((tmp_path / "area.csv").read_text().splitlines()) <= 1


# --- networks in scenes --------------------------------------------------------------------------
def reference_relaxation(network, steps: int, pressure: float = 0.1) -> float:
    shell = ReferenceShell(network, dt=0.01, pressure=pressure)
    shell.step(steps)
    return shell.area()


@pytest.mark.parametrize("network_keys", [
    ['network.kind="icosphere"', "network.subdivisions=1", "network.radius=3.0"],
    ["network.bond_5_6=1.45", "network.bond_6_6=1.40"],
    ["network.bond_5_6=1.458", "network.bond_6_6=1.401"],
], ids=["icosphere", "c60-1.45-1.40", "c60-1.458-1.401"])
def test_scene_networks_run_as_the_reference_says(tmp_path, network_keys):
    """A pressure step of 5 time units on the scene's network: the area logged at t = 5 equals the
    NumPy reference's on the same network to 1e-10; the network is the one the keys describe."""
    scene = load_scene("pressure-step", [REFERENCE, "run.duration=5.0", *network_keys])
    network = scene_network(scene)
    net = scene.network
    expected = (icosphere(1, 3.0) if net.kind == "icosphere" else fullerene(net.bond_5_6, net.bond_6_6))
    np.testing.assert_array_equal(network.positions, expected.positions)
    np.testing.assert_array_equal(network.springs, expected.springs)
    if net.kind == "fullerene":  # the bond lengths set the ground-state area (NOTES: 148.911 for 1.45/1.40)
        assert len(set(np.round(network.rest_lengths, 9))) == 4
    if network_keys[0] == "network.bond_5_6=1.45":
        assert network.total_area() == pytest.approx(148.911, abs=1e-3)
    Run.start(scene, tmp_path, progress=False).run()
    rows = area_rows(tmp_path)
    assert rows["area"][0] == pytest.approx(expected.total_area(), rel=1e-12)
    assert rows["area"][-1] == pytest.approx(reference_relaxation(expected, 500), rel=1e-10)


def test_file_network_in_a_scene(tmp_path):
    """network.kind = "file": the saved icosphere comes back array for array and runs as it does
    when built directly."""
    path = tmp_path / "shell.npz"
    icosphere(1, 3.0).save(path)
    scene = load_scene("pressure-step", [REFERENCE, "run.duration=5.0", 'network.kind="file"',
                                         f'network.path="{path}"'])
    network = scene_network(scene)
    original = icosphere(1, 3.0)
    for name in ("positions", "springs", "triangles", "rest_lengths"):
        np.testing.assert_array_equal(getattr(network, name), getattr(original, name))
    Run.start(scene, tmp_path / "run", progress=False).run()
    assert area_rows(tmp_path / "run")["area"][-1] == pytest.approx(reference_relaxation(original, 500), rel=1e-10)


# --- checkpoints by the wall clock ---------------------------------------------------------------
@pytest.mark.parametrize(("wall", "expected"), [(0.0, [1000, 1000]), (5.0, [*range(50, 1001, 50), 1000])])
def test_wall_clock_checkpoints(tmp_path, monkeypatch, wall, expected):
    """A fake clock that advances 1 s at each look: with checkpoint_wall = 5 a checkpoint every
    fifth look (one look per 10-step row), with 0 only at the end (the last step and the close);
    no checkpoint by simulated time (checkpoint_interval = 0)."""
    monkeypatch.setattr(runner, "MAX_CHUNK", 10)  # one look per 10-step row
    run = Run.start(load_scene("pressure-step", [REFERENCE, "run.equilibrate=0.0", "run.duration=10.0",
                                                 "run.checkpoint_interval=0.0", f"run.checkpoint_wall={wall}"]),
                    tmp_path, progress=False)
    clock = iter(range(10_000))
    monkeypatch.setattr(runner, "time", SimpleNamespace(perf_counter=lambda: float(next(clock))))
    steps = []
    checkpoint = run.checkpoint
    run.checkpoint = lambda wall_time: (steps.append(run.engine.step_count), checkpoint(wall_time))
    summary = run.run()
    assert steps == expected
    assert json.loads((tmp_path / "checkpoint.json").read_text())["step"] == 1000
    assert summary["wall_seconds"] == 102.0  # 100 looks, the final checkpoint's and the summary's


# --- resume --------------------------------------------------------------------------------------
class StopError(Exception):
    """Raised from a checkpoint to end a run as a kill would, right after the checkpoint."""


def stopped_after_checkpoints(scene: Scene, out: Path, count: int) -> None:
    run = Run.start(scene, out, progress=False)
    taken = []
    checkpoint = run.checkpoint

    def stop_after(wall_time):
        checkpoint(wall_time)
        taken.append(run.engine.step_count)
        if len(taken) == count:
            raise StopError

    run.checkpoint = stop_after
    with pytest.raises(StopError):
        run.run()


@pytest.mark.parametrize("engine", ENGINES)
def test_resume_on_the_cpu_platform_bit_for_bit(tmp_path, engine):
    """Feedback and non-periodic excitations on CPU: stopped after its second checkpoint and
    resumed, the run's files equal the uninterrupted run's byte for byte."""
    try:
        mm.Platform.getPlatformByName("CPU")
    except mm.OpenMMException:
        pytest.skip("the CPU platform is not present")
    overrides = ['integrator.platform="CPU"', f'integrator.engine="{engine}"', "run.equilibrate=5.0",
                 "run.duration=6.0", "run.checkpoint_interval=1.7", "run.checkpoint_wall=0.0",
                 'excitations.mode="nonperiodic"', "output.springs=[3]"]
    scene = load_scene("feedback-negative", overrides)
    Run.start(scene, tmp_path / "whole", progress=False).run()
    stopped_after_checkpoints(load_scene("feedback-negative", overrides), tmp_path / "cut", 2)
    assert json.loads((tmp_path / "cut" / "checkpoint.json").read_text())["step"] == 340
    summary = runner.resume_run(tmp_path / "cut", progress=False)
    assert summary["status"] == "completed" and summary["platform"] == "CPU"
    for name in ("area.csv", "events.csv"):
        assert (tmp_path / "cut" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name


def test_inverted_triangle_record_survives_a_resume(tmp_path):
    """A triangle inverted since t = 0.3 at the checkpoint is still timed from 0.3 after the
    resume: the guard trips max_inverted_time after 0.3, not after the resume."""
    scene = load_scene("pressure-step", [REFERENCE, "run.equilibrate=0.0", "run.duration=3.0",
                                         "guards.max_inverted_time=1.0"])
    run = Run.start(scene, tmp_path, progress=False)
    run.guards[0].restore_inverted([[60, 0.3]])
    run.checkpoint(0.0)
    resumed = Run.resume(tmp_path, progress=False)
    assert resumed.guards[0].inverted_state() == [[60, 0.3]] and resumed.guards[0].tracking
    guard = resumed.guards[0]
    folded = np.array(resumed.engine.positions()[0])
    centre, b, c = resumed.network.triangles[60]
    middle = 0.5 * (folded[b] + folded[c])
    folded[centre] = middle + 0.3 * (middle - folded[centre])
    guard(130, 1.3, folded, resumed.network.total_area(folded))  # inverted for exactly 1.0: not beyond
    with pytest.raises(Exception, match=r"triangle 60 has stayed inverted since t = 0.3"):
        guard(131, 1.31, folded, resumed.network.total_area(folded))


# --- progress and Ctrl-C -------------------------------------------------------------------------
def test_progress_bar_counts_the_steps(tmp_path, capsys):
    """Without --quiet the bar on stderr ends at the run's step count and names its end time."""
    assert main(["run", "pressure-step", "--out", str(tmp_path), "--set", REFERENCE, "--set", "run.duration=2.0"]) == 0
    err = capsys.readouterr().err
    final = err.replace("\r", "\n").strip().splitlines()[-1]
    assert final.startswith("t_end = 2: 100%") and "200/200" in final, final


def test_ctrl_c_exits_130_with_valid_files(tmp_path):
    """SIGINT mid-run: exit status 130 with one line, whole rows only (times 0, 0.1, ...), and a
    resume starts from the last checkpoint with the files cut back to it."""
    args = ["run", "nonperiodic", "--out", str(tmp_path), "--quiet", "--set", REFERENCE, "--set", "run.equilibrate=0",
            "--set", "run.duration=20000.0", "--set", "run.checkpoint_interval=5.0", "--set", "run.checkpoint_wall=0"]
    proc = subprocess.Popen([sys.executable, "-m", "openmm_shell.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)

    def rows_now() -> int:
        log = tmp_path / "area.csv"
        return log.read_bytes().count(b"\n") - 1 if log.exists() else 0

    deadline = time.monotonic() + 300
    while rows_now() < 200:  # 20 time units
        assert proc.poll() is None and time.monotonic() < deadline, "the run did not reach t = 20"
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["openmm-shell: interrupted; files are valid up to the last row, continue "
                                        "with `openmm-shell resume DIR`"]
    assert (tmp_path / "area.csv").read_text().endswith("\n")
    rows = area_rows(tmp_path)
    np.testing.assert_allclose(rows["time"], 0.1 * np.arange(len(rows)), atol=1e-9)
    assert np.all(np.isfinite(rows["area"])) and 200 <= len(rows) < 200_001
    step = json.loads((tmp_path / "checkpoint.json").read_text())["step"]
    assert step % 500 == 0 and 10 * (len(rows) - 1) - 500 <= step <= 10 * (len(rows) - 1)  # the last one taken
    resumed = Run.resume(tmp_path, progress=False)
    assert resumed.engine.step_count == step
    resumed.log.close()
    assert len(area_rows(tmp_path)) == step // 10 + 1
