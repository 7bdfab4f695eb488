"""Runs that fail clearly: a tripped guard stops the run through the CLI (openmm_shell.cli.main, exit
status 3) with one line naming the step, the time, what tripped and the setting to change; every
file written so far stays valid; summary.json records the failure; and checking changes nothing
in a run it does not stop. (The guard's cost per logged row is measured by ``openmm-shell bench``,
not here.)"""

import contextlib
import csv
import io
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from openmm_shell import native
from openmm_shell.cli import main
from openmm_shell.run.scenes import load_scene

#: The stiffest spring of the fullerene at p0 = 0.1 (largest steady stretch; see test_extremes).
STIFFEST = 9
#: One line: "openmm-shell: run stopped: step N (t = T): what tripped - cause; the setting to change".
LINE = re.compile(r"^openmm-shell: run stopped: step (\d+) \(t = ([0-9.e+-]+)\): (.+?) - (.+)$")


def run_cli(args: list[str], capsys) -> tuple[int, str, str]:
    status = main(args)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def stop_line(err: str) -> re.Match:
    """The single stderr line of a stopped run, parsed."""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    match = LINE.match(lines[0])
    assert match, lines[0]
    return match


@pytest.fixture(scope="module")
def hookean_run(tmp_path_factory) -> tuple[Path, int, str, str]:
    """Hookean springs (Eq. 3) at p0 = 0.1 with periodic excitations, two springs and a triangle
    logged: the area passes 20 x the ground state's at t = 135.9 (measured) and the guard stops the
    run. Returns the directory, the exit status, stdout and stderr."""
    out = tmp_path_factory.mktemp("hookean")
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = main(["run", "periodic", "--out", str(out), "--set", "model.spring_law=linear",
                       "--set", "run.equilibrate=0", "--set", "run.duration=300", "--set", "output.springs=[5, 9]",
                       "--set", "output.triangles=[0]", "--set", "run.checkpoint_wall=0", "--quiet"])
    return out, status, stdout.getvalue(), stderr.getvalue()


def test_runaway_stops_with_one_line_and_status_3(hookean_run):
    _, status, stdout, err = hookean_run
    assert status == 3
    assert stdout == ""
    step, time_, what, cause = stop_line(err).groups()
    assert int(step) == 13590 and float(time_) == pytest.approx(135.9)  # measured; 10 steps per row
    assert what.startswith("area 3001") and "exceeds 2991.59" in what  # 20 x the ground-state area 149.58
    assert "model.spring_law" in cause


def test_files_stay_valid_after_a_stop(hookean_run):
    out, status, _, err = hookean_run
    assert status == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and err.strip() == f"openmm-shell: run stopped: {summary['error']}"
    step = int(LINE.match("openmm-shell: run stopped: " + summary["error"]).group(1))
    assert summary["final_step"] == step and summary["final_time"] == pytest.approx(step * 0.01)
    header = (out / "area.csv").read_text().splitlines()[0].split(",")
    assert header == ["time", "area", "pressure", "n_excited", "a_0", "l_5", "l_9"]
    rows = np.loadtxt(out / "area.csv", delimiter=",", skiprows=1)  # parses completely
    assert rows.shape == (step // 10, len(header))  # every row up to the one that tripped
    np.testing.assert_allclose(rows[:, 0], 0.1 * np.arange(step // 10), atol=1e-9)
    assert np.all(np.isfinite(rows)) and rows[-1, 1] < 20 * rows[0, 1]
    with open(out / "events.csv") as handle:
        events = list(csv.DictReader(handle))
    assert events and all(row["action"] in ("excite", "restore") for row in events)
    times = [float(row["time"]) for row in events]
    assert times == sorted(times) and times[-1] <= step * 0.01
    assert len([row for row in events if row["action"] == "excite"]) == int(step * 0.01 // 3) + 1  # every 3
    checkpoint = json.loads((out / "checkpoint.json").read_text())
    assert checkpoint["step"] == 0  # the only checkpoint before the stop: t = 0 (interval 1000, no wall clock)
    assert all(size <= (out / name).stat().st_size for name, size in checkpoint["sizes"].items())
    assert load_scene(out / "scene.toml").model.spring_law == "linear"


def test_divergence_names_the_time_step(tmp_path, capsys):
    """dt = 0.15, past the stability limit of the paper's excitation (0.142): positions are NaN at the
    first logged row after the excitation (every 10 steps here) and the line names integrator.dt."""
    status, _, err = run_cli(["run", "single-tr1", "--out", str(tmp_path / "run"), "--set", "integrator.dt=0.15",
                              "--set", "output.interval=1.5", "--set", f"excitations.spring={STIFFEST}",
                              "--set", "run.duration=5", "--quiet"], capsys)
    assert status == 3
    step, time_, what, cause = stop_line(err).groups()
    assert (int(step), float(time_)) == (10, 1.5)
    assert "NaN" in what and "integrator.dt" in cause
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["error"] in err


def test_checking_changes_nothing(tmp_path, capsys):
    """A run the guard does not stop writes the same bytes whatever the guards' limits."""
    base = ["single-tr1", "--set", f"excitations.spring={STIFFEST}", "--set", "run.equilibrate=20",
            "--set", "run.duration=5", "--quiet"]
    loose = ["--set", "guards.max_area_factor=1000", "--set", "guards.min_area_factor=0.001",
             "--set", "guards.max_inverted_time=1000"]
    for name, extra in (("default", []), ("loose", loose)):
        status, _, _ = run_cli(["run", base[0], "--out", str(tmp_path / name), *base[1:], *extra], capsys)
        assert status == 0
    assert (tmp_path / "default" / "area.csv").read_bytes() == (tmp_path / "loose" / "area.csv").read_bytes()
    rows = np.loadtxt(tmp_path / "default" / "area.csv", delimiter=",", skiprows=1)
    assert rows.shape[0] == 501 and np.ptp(rows[:, 1]) > 1.0  # the excitation did move the area


EQUILIBRATION_BLOWUP = ["pressure-step", "--set", "model.friction=0", "--set", "integrator.dt=0.6",
                        "--set", "output.interval=0.6", "--set", "run.equilibrate=100", "--quiet"]


def test_divergence_while_equilibrating_stops_with_one_line(tmp_path, capsys):
    """Undamped at dt = 0.6 the network itself is unstable (its fastest mode, omega^2 = 21.3, allows
    dt < 0.43): the run stops during equilibration."""
    status, _, err = run_cli(["run", EQUILIBRATION_BLOWUP[0], "--out", str(tmp_path / "run"),
                              *EQUILIBRATION_BLOWUP[1:]], capsys)
    assert status == 3
    _, _, what, cause = stop_line(err).groups()
    assert "NaN" in what and "integrator.dt" in cause
    assert load_scene(tmp_path / "run" / "scene.toml").integrator.dt == 0.6  # what was written is valid


def test_divergence_while_equilibrating_writes_a_failed_summary(tmp_path, capsys):
    run_cli(["run", EQUILIBRATION_BLOWUP[0], "--out", str(tmp_path / "run"), *EQUILIBRATION_BLOWUP[1:]], capsys)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "failed" and "integrator.dt" in summary["error"]


CPU_ENGINES = ["per-event", "windowed", pytest.param("native", marks=pytest.mark.skipif(
    not native.AVAILABLE or "CPU" not in native.PLATFORMS, reason="the native plugin has no CPU kernels here"))]


@pytest.mark.parametrize("engine", CPU_ENGINES)
def test_divergence_on_cpu_ends_as_on_reference(tmp_path, capsys, engine):
    """The CPU platform raises OpenMM's "Particle coordinate is NaN" from integrator.step() instead
    of stepping on: the run ends as on Reference (test_divergence_names_the_time_step): one line
    naming integrator.dt, exit 3, a failed summary at the step the NaN appeared, every file valid,
    and a resume answered in one line."""
    out = tmp_path / "run"
    status, _, err = run_cli(["run", "single-tr1", "--out", str(out), "--platform", "CPU", "--set",
                              f"integrator.engine=\"{engine}\"", "--set", "integrator.dt=0.15", "--set",
                              "output.interval=1.5", "--set", f"excitations.spring={STIFFEST}", "--set",
                              "run.duration=5", "--quiet"], capsys)
    assert status == 3
    step, time_, what, cause = stop_line(err).groups()
    assert 1 <= int(step) <= 10 and float(time_) == pytest.approx(0.15 * int(step))  # Reference sees it at 10
    assert "NaN" in what and "integrator.dt" in cause
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and err.strip() == f"openmm-shell: run stopped: {summary['error']}"
    assert (summary["final_step"], summary["platform"], summary["engine"]) == (int(step), "CPU", engine)
    rows = np.loadtxt(out / "area.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape[0] == 1 and np.all(np.isfinite(rows))  # the row of t = 0, before the excitation diverged
    assert json.loads((out / "checkpoint.json").read_text())["step"] == 0
    assert main(["resume", str(out)]) == 2
    line = capsys.readouterr().err.strip().splitlines()
    assert len(line) == 1 and "run stopped" in line[0] and "integrator.dt" in line[0] and "--overwrite" in line[0]


def test_divergence_while_equilibrating_on_cpu_ends_as_on_reference(tmp_path, capsys):
    status, _, err = run_cli(["run", EQUILIBRATION_BLOWUP[0], "--out", str(tmp_path / "run"), "--platform", "CPU",
                              *EQUILIBRATION_BLOWUP[1:]], capsys)
    assert status == 3
    step, _, what, cause = stop_line(err).groups()
    assert step == "0" and "NaN" in what and "integrator.dt" in cause and "while equilibrating" in cause
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["status"] == "failed"


def test_overflowing_shell_stops_without_numpy_warnings(tmp_path, capsys):
    """Undamped at dt = 0.6 without equilibration the positions reach about 1e300 at step 13 (t = 7.8,
    measured): the areas overflow to inf/NaN while the positions are still finite. The guard's line
    is all that is printed (no RuntimeWarning: here they are errors)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        status, _, err = run_cli(["run", "pressure-step", "--out", str(tmp_path / "run"), "--set",
                                  "model.friction=0", "--set", "integrator.dt=0.6", "--set", "output.interval=7.8",
                                  "--set", "integrator.platform=\"Reference\"", "--quiet"], capsys)
    assert status == 3
    step, _, what, cause = stop_line(err).groups()
    assert step == "13" and "NaN/Inf" in what and "integrator.dt" in cause
