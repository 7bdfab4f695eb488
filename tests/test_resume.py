"""Checkpoints, bit-for-bit resume after SIGKILL, valid files after a kill, no silent
overwrite, and clear errors on a full or read-only disk (Reference platform)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import mdtraj
import numpy as np
import pytest

from openmm_shell import native
from openmm_shell.cli import main
from openmm_shell.run.trajectory import DCDWriter

#: Non-periodic excitations + negative feedback + trajectory: every kind of state a resume needs.
SCENE = ["excitations.mode=\"nonperiodic\"", "pressure.feedback=\"negative\"", "run.equilibrate=20.0",
         "run.duration=400.0", "run.checkpoint_interval=7.0", "run.checkpoint_wall=0.0", "output.interval=0.5",
         "output.trajectory_interval=2.0", "output.springs=[3, 100]", "integrator.platform=\"Reference\""]
OUTPUTS = ("area.csv", "events.csv", "trajectory.dcd")


def cli(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "openmm_shell.cli", *args, "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def run_args(out: Path, engine: str = "per-event") -> list[str]:
    scene = [*SCENE, f"integrator.engine=\"{engine}\""]
    return ["run", "pressure-step", "--out", str(out), "--overwrite"] + [a for s in scene for a in ("--set", s)]


@pytest.fixture(scope="module", params=["per-event", "windowed"] + (["native"] if native.AVAILABLE else []))
def uninterrupted(request, tmp_path_factory) -> tuple[str, Path]:
    """(engine, directory) of the uninterrupted run on each engine."""
    out = tmp_path_factory.mktemp(f"whole-{request.param}")
    proc = cli(*run_args(out, request.param))
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return request.param, out


def test_uninterrupted_run_checkpointed(uninterrupted):
    engine, uninterrupted = uninterrupted
    assert json.loads((uninterrupted / "summary.json").read_text())["engine"] == engine
    checkpoint = json.loads((uninterrupted / "checkpoint.json").read_text())
    assert checkpoint["step"] == 40000
    assert json.loads((uninterrupted / "summary.json").read_text())["status"] == "completed"
    assert not list(uninterrupted.glob("*.tmp"))


def test_sigkill_then_resume_is_bit_for_bit(uninterrupted, tmp_path):
    """Kill the run with SIGKILL at several random moments (random progress points, polled, so
    the test does not depend on the machine's speed), resume each time: the output files equal
    the uninterrupted run's byte for byte, on either engine."""
    engine, uninterrupted = uninterrupted
    rng = np.random.default_rng(7)
    total_rows = 801
    targets = np.sort(rng.uniform(0.05, 0.95, size=4)) * total_rows
    out = tmp_path / "killed"
    proc = cli(*run_args(out, engine))
    for target in targets:
        deadline = time.monotonic() + 300  # a hung run fails the test instead of hanging it
        while proc.poll() is None and rows_written(out / "area.csv") < target:
            assert time.monotonic() < deadline, "no progress towards the kill point in 300 s"
            time.sleep(0.005)
        assert proc.poll() is None, "the run ended before its kill point"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for name in OUTPUTS:  # whatever the kill left, every file must parse up to its last record
            assert_valid(out / name)
        proc = cli("resume", str(out)) if (out / "checkpoint.json").exists() else cli(*run_args(out, engine))
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    for name in OUTPUTS:
        assert (out / name).read_bytes() == (uninterrupted / name).read_bytes(), name


def rows_written(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def assert_valid(path: Path) -> None:
    """Every complete record of a killed run's file parses, and the parse holds exactly the
    records on disk: area.csv one row per 0.5 time units from 0, events.csv in time order, the
    DCD's header count, its whole frames and mdtraj's frames all equal (a frame per 2 time units)."""
    if not path.exists():
        return
    if path.suffix == ".csv":
        text = path.read_text()
        lines = text.splitlines()
        complete = text.count("\n") - 1  # rows after the header that end in a newline
        assert all(len(line.split(",")) == len(lines[0].split(",")) for line in lines[1:complete + 1]), path
        if complete < 1:
            return
        rows = np.atleast_1d(np.genfromtxt(path, delimiter=",", names=True, max_rows=complete, dtype=None,
                                           encoding=None))
        assert len(rows) == complete, path
        if path.name == "area.csv":
            np.testing.assert_allclose(rows["time"], 0.5 * np.arange(complete), atol=1e-9)
            assert np.all(np.isfinite(rows["area"])) and np.all(rows["area"] > 0)
        else:
            assert np.all(np.diff(rows["time"]) >= 0) and set(rows["action"]) <= {"excite", "extend", "restore"}
    else:
        top = path.parent / "topology.pdb"
        data = path.read_bytes()
        frame_bytes = 3 * (4 + 4 * 92 + 4)  # x, y, z of 92 atoms as float32, each a Fortran record
        whole = (len(data) - DCDWriter._HEADER) // frame_bytes
        header_count = int(np.frombuffer(data[8:12], "<i4")[0])
        assert header_count == whole, (header_count, whole)  # the count is raised only after a whole frame
        if whole:
            frames = mdtraj.load(str(path), top=str(top))
            assert frames.n_frames == whole and np.all(np.isfinite(frames.xyz))


def test_resume_truncates_partial_records(uninterrupted, tmp_path):
    """A half-written CSV row and a half-written DCD frame after the checkpoint are dropped; a
    completed run extended with `resume --duration` equals the run of that duration."""
    engine, uninterrupted = uninterrupted
    out = tmp_path / "partial"
    proc = cli(*run_args(out, engine), "--set", "run.duration=60.0")
    proc.communicate(timeout=300)
    # Pretend the run wrote half a row and half a frame after its last checkpoint: extend it to 400.
    with open(out / "area.csv", "a") as handle:
        handle.write("123.5,651.0")
    with open(out / "trajectory.dcd", "ab") as handle:
        handle.write(b"\x00" * 100)
    proc = cli("resume", str(out), "--duration", "400")
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    for name in OUTPUTS:
        assert (out / name).read_bytes() == (uninterrupted / name).read_bytes(), name


def test_checkpoint_restores_excited_springs(tmp_path):
    """OpenMM checkpoints hold no per-bond parameters: resume must re-apply excited springs. An
    explicit excitation spans the checkpoint at t = 1.5; the resumed trace equals the whole one."""
    args = ["--set", "excitations.mode=\"explicit\"", "--set", "excitations.events=[[1.0, 7]]",
            "--set", "excitations.lifetime=3.0", "--set", "run.equilibrate=100.0", "--set", "run.duration=6.0",
            "--set", "output.interval=0.01", "--set", "output.springs=[7]", "--quiet"]
    assert main(["run", "pressure-step", "--out", str(tmp_path / "a")] + args) == 0
    assert main(["run", "pressure-step", "--out", str(tmp_path / "b")] + args + ["--set", "run.duration=1.5"]) == 0
    assert json.loads((tmp_path / "b" / "checkpoint.json").read_text())["step"] == 150  # the excitation is on
    assert main(["resume", str(tmp_path / "b"), "--duration", "6", "--quiet"]) == 0
    a = np.genfromtxt(tmp_path / "a" / "area.csv", delimiter=",", names=True)
    b = np.genfromtxt(tmp_path / "b" / "area.csv", delimiter=",", names=True)
    assert a["l_7"].min() < 0.1 * a["l_7"][0]  # the excitation did happen
    assert np.array_equal(a["l_7"], b["l_7"]) and np.array_equal(a["n_excited"], b["n_excited"])
    assert b["n_excited"][b["time"] == 2.0][0] == 1


def test_no_silent_overwrite(tmp_path, capsys):
    args = ["run", "pressure-step", "--out", str(tmp_path), "--set", "run.duration=1.0", "--quiet"]
    assert main(args) == 0
    before = (tmp_path / "area.csv").read_bytes()
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--overwrite" in err[0] and "resume" in err[0]
    assert (tmp_path / "area.csv").read_bytes() == before
    assert main(args + ["--overwrite"]) == 0


def test_resume_of_a_completed_run_has_nothing_to_do_and_of_none_is_refused(tmp_path, capsys):
    """A completed run: one line saying so (and how to extend it), exit 0, nothing written; no run: exit 2."""
    assert main(["run", "pressure-step", "--out", str(tmp_path), "--set", "run.duration=1.0", "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    capsys.readouterr()
    assert main(["resume", str(tmp_path)]) == 0
    assert capsys.readouterr().out == (f"{tmp_path}: the run has already completed (t = 1.0); nothing to do; "
                                       f"extend it with `openmm-shell resume {tmp_path} --duration T`\n")
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert main(["resume", str(tmp_path / "nothing")]) == 2
    assert "no such directory" in capsys.readouterr().err


def mount_tmpfs(path: Path, options: str) -> bool:
    path.mkdir(parents=True, exist_ok=True)
    return subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                          capture_output=True).returncode == 0


@pytest.fixture
def tiny_disk(tmp_path):
    disk = tmp_path / "tiny"
    if not mount_tmpfs(disk, "size=96k"):
        pytest.skip("cannot mount a tmpfs here (needs root); the ENOSPC path is covered by the simulated test")
    yield disk
    subprocess.run(["umount", str(disk)], check=False)


def test_disk_full_clear_error_nothing_lost(tiny_disk, capsys):
    out = tiny_disk / "run"
    code = main(["run", "pressure-step", "--out", str(out), "--set", "run.duration=400.0", "--set",
                 "output.interval=0.01", "--set", "run.checkpoint_interval=0.0", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert len(err) == 1 and "No space left on device" in err[0] and "Traceback" not in err[0]
    text = (out / "area.csv").read_text()
    assert text.endswith("\n")
    rows = np.genfromtxt(out / "area.csv", delimiter=",", names=True)
    assert len(rows) > 100 and np.all(np.diff(rows["time"]) > 0)
    assert np.all(np.isfinite(rows["area"]))


def test_disk_full_simulated(tmp_path, capsys, monkeypatch):
    """ENOSPC raised from a write after 300 rows: one line, exit 1, complete rows kept."""
    from openmm_shell.run.log import RunLog

    original = RunLog._write_rows
    count = {"rows": 0}

    def failing(self, rows, n_excited):
        fit = min(len(rows), 300 - count["rows"])
        count["rows"] += fit
        original(self, rows[:fit], n_excited[:fit])
        if fit < len(rows):
            self.files["area.csv"].write("12.5,65")  # half a row reaches the disk, then the disk is full
            self.files["area.csv"].flush()
            raise OSError(28, "No space left on device", str(tmp_path / "area.csv"))

    monkeypatch.setattr(RunLog, "_write_rows", failing)
    code = main(["run", "pressure-step", "--out", str(tmp_path), "--set", "run.duration=100.0", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "No space left on device" in err[0]
    rows = np.genfromtxt(tmp_path / "area.csv", delimiter=",", names=True)
    assert len(rows) == 300 and rows["time"][-1] == pytest.approx(29.9)


def test_read_only_output(tmp_path, capsys, monkeypatch):
    disk = tmp_path / "ro"
    if not mount_tmpfs(disk, "ro,size=64k"):
        pytest.skip("cannot mount a read-only tmpfs here (needs root)")
    try:
        assert_refused_before_running(disk / "run", capsys, monkeypatch)
    finally:
        subprocess.run(["umount", str(disk)], check=False)


def assert_refused_before_running(out: Path, capsys, monkeypatch) -> None:
    """A read-only output is refused with one line and exit status 1 before any step."""
    from openmm_shell.run import runner

    def no_equilibration(*args, **kwargs):
        raise AssertionError("the run started equilibrating before its directory was checked")

    monkeypatch.setattr(runner, "equilibrate", no_equilibration)
    code = main(["run", "pressure-step", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "Read-only file system" in err[0], err
    assert "Traceback" not in err[0] and "AssertionError" not in err[0]


def test_read_only_output_simulated(tmp_path, capsys, monkeypatch):
    """EROFS raised by the first write into the run directory, as a read-only mount raises it."""
    import errno
    from pathlib import Path as RealPath

    real_mkdir = RealPath.mkdir

    def read_only_mkdir(self, *args, **kwargs):
        if self == tmp_path / "run" or tmp_path / "run" in self.parents:
            raise OSError(errno.EROFS, "Read-only file system", str(self))
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(RealPath, "mkdir", read_only_mkdir)
    assert_refused_before_running(tmp_path / "run", capsys, monkeypatch)
    assert not (tmp_path / "run").exists()


def test_dcd_count_never_exceeds_frames(tmp_path):
    """The header's frame count is raised only after the frame is on disk."""
    path = tmp_path / "t.dcd"
    writer = DCDWriter(path, 4, 0.01, 10)
    x = np.arange(12.0).reshape(4, 3)
    for _ in range(3):
        writer.write(x)
    writer.close()
    data = path.read_bytes()
    count = int(np.frombuffer(data[8:12], "<i4")[0])
    frames = (len(data) - DCDWriter._HEADER) / writer.frame_bytes
    assert count == 3 and frames == 3
    resumed = DCDWriter(path, 4, 0.01, 10, resume_frames=2)
    resumed.close()
    assert (len(path.read_bytes()) - DCDWriter._HEADER) / writer.frame_bytes == 2
