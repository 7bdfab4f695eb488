"""A run directory that survives: damaged files refused in one line, a copy of the network that
resume and export read (never the input mesh again), checkpoints that never record more than is
on disk (lost writes refused, never padded), and one process at a time (Reference platform)."""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from openmm_shell.cli import main
from openmm_shell.model.network import ShellNetwork, icosphere
from openmm_shell.run.files import RunError, checksum
from openmm_shell.run.lock import lock_run
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.trajectory import DCDWriter

#: Events, feedback and a trajectory: every file a checkpoint records. Checkpoints every 0.5.
SCENE = ["excitations.mode=\"nonperiodic\"", "excitations.interval_range=[0.2, 0.6]", "pressure.feedback=\"negative\"",
         "run.equilibrate=5.0", "run.checkpoint_interval=0.5", "run.checkpoint_wall=0.0", "output.interval=0.05",
         "output.trajectory_interval=0.1", "output.springs=[3]", "integrator.platform=\"Reference\""]
DATA = ("area.csv", "events.csv", "trajectory.dcd")


def run_args(out: Path, duration: float, *extra: str) -> list[str]:
    return ["run", "pressure-step", "--out", str(out), "--quiet"] + [
        a for s in [*SCENE, f"run.duration={duration}", *extra] for a in ("--set", s)]


def one_line(capsys, *needles: str) -> str:
    """The single stderr line of a refusal, holding every needle, with no traceback."""
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert all(n in lines[0] for n in needles), (needles, lines[0])
    return lines[0]


def unfinish(out: Path, duration: float) -> None:
    """Make a completed run look like one killed after its last checkpoint, to be continued to ``duration``."""
    scene = (out / "scene.toml").read_text()
    (out / "scene.toml").write_text(scene.replace("duration = 1.0\n", f"duration = {duration}\n"))
    (out / "summary.json").unlink()


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> tuple[Path, Path]:
    """(whole, cut): the uninterrupted run to t = 2, and a run to t = 1 left unfinished (its last
    checkpoint at t = 1, to be continued to 2)."""
    base = tmp_path_factory.mktemp("runs")
    assert main(run_args(base / "whole", 2.0)) == 0
    assert main(run_args(base / "cut", 1.0)) == 0
    unfinish(base / "cut", 2.0)
    return base / "whole", base / "cut"


@pytest.fixture
def cut(runs, tmp_path) -> Path:
    """A fresh copy of the unfinished run."""
    return Path(shutil.copytree(runs[1], tmp_path / "cut"))


def checkpoint_of(out: Path) -> dict:
    return json.loads((out / "checkpoint.json").read_text())


def contents(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file() and p.name != ".lock"}


def test_the_unfinished_run_resumes_bit_for_bit(runs, cut, capsys):
    """The baseline of the attacks below: the copy resumes to the uninterrupted run's bytes."""
    assert main(["resume", str(cut), "--quiet"]) == 0
    for name in DATA:
        assert (cut / name).read_bytes() == (runs[0] / name).read_bytes(), name


# --- damaged files: one line naming the file, nothing changed --------------------------------
def truncate_half(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def edit_checkpoint(change, seal: bool = True):
    """An attack that changes the checkpoint's content; ``seal``: with its checksum recomputed (the
    checks behind the checksum: a checkpoint written wrong), else kept (damage after writing)."""
    def attack(out: Path) -> None:
        checkpoint = checkpoint_of(out)
        change(checkpoint)
        if seal:
            checkpoint["sha256"] = checksum(checkpoint)
        (out / "checkpoint.json").write_text(json.dumps(checkpoint))
    return attack


def garbage_state(checkpoint: dict) -> None:
    checkpoint["engine"]["openmm"] = base64.b64encode(b"\x07" * 300).decode()


def cut_state(checkpoint: dict) -> None:
    """Half the OpenMM checkpoint, then filler: OpenMM loads this without a word."""
    state = base64.b64decode(checkpoint["engine"]["openmm"])
    checkpoint["engine"]["openmm"] = base64.b64encode(state[: len(state) // 2] + b"\x07" * 50).decode()


def other_network(out: Path) -> None:
    icosphere(1).save(out / "network.npz")  # 42 vertices, where the fullerene has 60


DAMAGE = {
    "checkpoint truncated": (lambda out: truncate_half(out / "checkpoint.json"), "checkpoint.json"),
    "summary truncated": (lambda out: (out / "summary.json").write_text('{"status": "comp'), "summary.json"),
    "checkpoint missing a key": (edit_checkpoint(lambda c: c.pop("sizes")), "'sizes'"),
    "checkpoint not an object": (lambda out: (out / "checkpoint.json").write_text("[1, 2]"), "checkpoint.json"),
    "engine state corrupt": (edit_checkpoint(garbage_state), "cannot be restored"),
    "engine state cut after writing": (edit_checkpoint(cut_state, seal=False), "sha256 checksum"),
    "a size changed after writing": (edit_checkpoint(lambda c: c["sizes"].update({"area.csv": 10}), seal=False),
                                     "sha256 checksum"),
    "engine state not base64": (edit_checkpoint(lambda c: c["engine"].update(openmm="#!")), "cannot be restored"),
    "engine state missing a key": (edit_checkpoint(lambda c: c["engine"].pop("step")), "cannot be restored"),
    "negative size": (edit_checkpoint(lambda c: c["sizes"].update({"area.csv": -5})), "size -5"),
    "size of a foreign file": (edit_checkpoint(lambda c: c["sizes"].update({"../x": 0})), "'../x'"),
    "inverted triangles of another R": (edit_checkpoint(lambda c: c.update(inverted_since=[[], []])),
                                        "cannot be restored"),
    "network of another vertex count": (other_network, "not the run's network"),
    "network copy truncated": (lambda out: truncate_half(out / "network.npz"), "network.npz"),
}


@pytest.mark.parametrize("attack", DAMAGE)
def test_damaged_run_directory_refused_in_one_line(cut, capsys, attack):
    damage, needle = DAMAGE[attack]
    damage(cut)
    before = contents(cut)
    assert main(["resume", str(cut), "--quiet"]) == 2
    one_line(capsys, needle, "openmm-shell: error:")
    assert contents(cut) == before  # nothing written, nothing cut


def test_resume_of_a_stopped_run_says_why_in_one_line(runs, cut, capsys):
    summary = {"status": "failed", "error": "step 8 (t = 1.2): positions are NaN/Inf - lower integrator.dt"}
    (cut / "summary.json").write_text(json.dumps(summary))
    assert main(["resume", str(cut)]) == 2
    one_line(capsys, "run stopped", "integrator.dt", "--overwrite")


def test_write_error_without_a_file_name_names_the_directory(tmp_path, capsys, monkeypatch):
    """A full disk raised by a write of an open file carries no file name: the line names the run directory."""
    from openmm_shell.run.log import RunLog

    def full(self, *args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(RunLog, "rows", full)
    assert main(run_args(tmp_path / "run", 1.0)) == 1
    one_line(capsys, "No space left on device", f"(a file in {tmp_path / 'run'})")


# --- crash consistency -------------------------------------------------------------------------
def test_checkpoint_never_records_more_than_is_synced(tmp_path, monkeypatch):
    """Every size a checkpoint records (and the DCD's frames) was on disk, synced by fsync, before
    checkpoint.json replaced the last one: a power loss cannot leave a checkpoint ahead of its data."""
    synced: dict[str, int] = {}
    replaced = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        real_fsync(fd)
        path = Path(os.readlink(f"/proc/self/fd/{fd}"))
        synced[path.name] = os.fstat(fd).st_size

    def replace(src, dst):
        if Path(dst).name == "checkpoint.json":
            checkpoint = json.loads(Path(src).read_text())
            assert synced.get("checkpoint.json.tmp") == Path(src).stat().st_size
            for name, size in checkpoint["sizes"].items():
                assert synced.get(name, -1) >= size, (name, size, synced.get(name))
            assert synced["trajectory.dcd"] >= DCDWriter.file_bytes(60, checkpoint["dcd_frames"])
            replaced.append(checkpoint["step"])
        real_replace(src, dst)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    assert main(run_args(tmp_path / "run", 1.0)) == 0
    assert replaced == [0, 50, 100, 100]  # t = 0, every 0.5, and the end


@pytest.mark.parametrize("lost", [1, 40, "all"])
def test_lost_writes_are_refused_never_padded(cut, capsys, lost):
    """Lost writes after a crash (the last bytes of each data file below the checkpoint's sizes
    gone, as a disk that did not keep what it acknowledged leaves them): resume refuses in one line
    naming the file, pads nothing with NUL bytes and leaves every file as it was."""
    checkpoint = checkpoint_of(cut)
    recorded = dict(checkpoint["sizes"], **{"trajectory.dcd": DCDWriter.file_bytes(60, checkpoint["dcd_frames"])})
    for name in DATA if lost == "all" else DATA[:1]:
        with open(cut / name, "r+b") as handle:
            handle.truncate(recorded[name] - (40 if lost == "all" else lost))
    before = contents(cut)
    assert main(["resume", str(cut), "--quiet"]) == 2
    one_line(capsys, "area.csv", f"fewer than the {recorded['area.csv']}", "--overwrite")
    assert contents(cut) == before
    assert all(b"\x00" not in (cut / name).read_bytes() for name in ("area.csv", "events.csv"))


@pytest.mark.parametrize("name", DATA)
def test_each_short_file_is_named(cut, capsys, name):
    checkpoint = checkpoint_of(cut)
    size = (DCDWriter.file_bytes(60, checkpoint["dcd_frames"]) if name == "trajectory.dcd"
            else checkpoint["sizes"][name])
    with open(cut / name, "r+b") as handle:
        handle.truncate(size - 1)
    assert main(["resume", str(cut), "--quiet"]) == 2
    one_line(capsys, str(cut / name), f"holds {size - 1} bytes")


def test_torn_writes_after_the_checkpoint_continue_exactly(runs, cut):
    """What a crash may lose with the writes ordered (data synced before each checkpoint): bytes
    after the checkpoint's sizes, torn anywhere. Resume cuts them and continues: the final files
    equal the uninterrupted run's, no row missing or twice, no NUL byte."""
    rng = np.random.default_rng(3)
    checkpoint = checkpoint_of(cut)
    recorded = dict(checkpoint["sizes"], **{"trajectory.dcd": DCDWriter.file_bytes(60, checkpoint["dcd_frames"])})
    whole = {name: (runs[0] / name).read_bytes() for name in DATA}
    for name in DATA:  # the crashed run had written past its checkpoint: part of the next rows, torn
        data = (cut / name).read_bytes()
        extra = whole[name][len(data): len(data) + 4000]
        (cut / name).write_bytes(data + extra[: int(rng.integers(1, len(extra)))])
    assert all((cut / name).stat().st_size > recorded[name] for name in DATA)
    assert main(["resume", str(cut), "--quiet"]) == 0
    for name in DATA:
        assert (cut / name).read_bytes() == whole[name], name
    assert b"\x00" not in (cut / "area.csv").read_bytes()


# --- self-contained: the network copy, paths resolved against the scene file ---------------------
MESH_SCENE = """[network]
kind = "file"
path = "{path}"

[integrator]
platform = "Reference"

[run]
equilibrate = 0.0
duration = {duration}
checkpoint_interval = 0.5
checkpoint_wall = 0.0

[output]
trajectory_interval = 0.5
"""


@pytest.fixture
def mesh_inputs(tmp_path, monkeypatch) -> Path:
    """inputs/shell.npz (an icosphere of 162 vertices) beside inputs/scene.toml, which names it
    by a relative path; the current directory is elsewhere."""
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    icosphere(2, 5.0).save(inputs / "shell.npz")
    for name, duration in (("scene.toml", 2.0), ("half.toml", 1.0)):
        (inputs / name).write_text(MESH_SCENE.format(path="shell.npz", duration=duration))
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    return inputs


def test_relative_mesh_path_is_read_beside_the_scene_and_stored_absolute(mesh_inputs, tmp_path):
    assert main(["run", str(mesh_inputs / "scene.toml"), "--out", "run", "--quiet"]) == 0
    stored = load_scene(tmp_path / "elsewhere" / "run" / "scene.toml")["network"]["path"]
    assert stored == str(mesh_inputs / "shell.npz")
    copy, original = ShellNetwork.load("run/network.npz"), ShellNetwork.load(mesh_inputs / "shell.npz")
    for key in ("positions", "triangles", "springs", "rest_lengths", "vertex_kinds"):
        assert np.array_equal(getattr(copy, key), getattr(original, key)), key


def test_missing_mesh_message_says_where_it_looked(mesh_inputs, capsys):
    (mesh_inputs / "gone.toml").write_text(MESH_SCENE.format(path="sub/gone.npz", duration=1.0))
    assert main(["run", str(mesh_inputs / "gone.toml"), "--out", "run", "--quiet"]) == 2
    one_line(capsys, "network.path", str(mesh_inputs / "sub" / "gone.npz"))


def test_edited_mesh_never_changes_a_run(mesh_inputs, tmp_path, monkeypatch):
    """After the run, the input mesh is edited (same vertex count, moved vertices; then another
    vertex count; then removed) and the current directory changes: resume continues the original
    shell (its files equal an uninterrupted run's) and export writes the original network."""
    from openmm_shell.run.export import export_run

    assert main(["run", str(mesh_inputs / "scene.toml"), "--out", str(tmp_path / "whole"), "--quiet"]) == 0
    assert main(["run", str(mesh_inputs / "half.toml"), "--out", str(tmp_path / "cut"), "--quiet"]) == 0
    unfinish(tmp_path / "cut", 2.0)
    original = ShellNetwork.load(mesh_inputs / "shell.npz")
    icosphere(2, 6.0).save(mesh_inputs / "shell.npz")  # same 162 vertices, another radius
    monkeypatch.chdir(tmp_path)
    assert main(["resume", str(tmp_path / "cut"), "--quiet"]) == 0
    for name in ("area.csv", "trajectory.dcd"):
        assert (tmp_path / "cut" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name
    icosphere(3, 5.0).save(mesh_inputs / "shell.npz")  # 642 vertices
    import meshio

    export_run(tmp_path / "cut")
    np.testing.assert_array_equal(meshio.read(tmp_path / "cut" / "network.vtu").points, original.positions)
    (mesh_inputs / "shell.npz").unlink()
    assert main(["export", str(tmp_path / "cut")]) == 0


# --- one process at a time ---------------------------------------------------------------------
def test_second_process_refused_naming_the_first(tmp_path, capsys):
    """A run in another process holds its directory (its flocks on the directory and on .lock):
    resume, run --overwrite and lock_run here are refused in one line naming its PID, and still
    when .lock is deleted or replaced (before, a second writer was let in: area.csv then held NUL
    bytes and a time going backwards); it runs on undisturbed; once it is killed (SIGKILL, no
    clean-up), the operating system has released the lock."""
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "openmm_shell.cli", *run_args(out, 1e5)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while not ((out / "checkpoint.json").exists() and (out / ".lock").read_text().strip() == str(proc.pid)):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.poll() else ""
            time.sleep(0.01)
        assert main(["resume", str(out), "--quiet"]) == 2
        one_line(capsys, f"{out} is in use by process {proc.pid}")
        assert main(run_args(out, 1.0) + ["--overwrite"]) == 2
        one_line(capsys, f"{out} is in use by process {proc.pid}")
        for attack in ("deleted", "replaced by a new file"):  # neither releases the run's lock
            (out / ".lock").unlink(missing_ok=True)
            if attack != "deleted":
                (out / ".lock").write_text("")
            with pytest.raises(RunError, match=f"{out} is in use by another process"):
                lock_run(out)
            assert main(["resume", str(out), "--quiet"]) == 2
            one_line(capsys, f"{out} is in use by another process")
            assert main(run_args(out, 1.0) + ["--overwrite"]) == 2
            one_line(capsys, f"{out} is in use by another process")
        rows = (out / "area.csv").read_bytes().count(b"\n")
        time.sleep(0.5)
        assert proc.poll() is None and (out / "area.csv").read_bytes().count(b"\n") > rows  # still running
    finally:
        proc.kill()
        proc.wait()
    lock_run(out)()  # taken and released at once: the killed process holds nothing
    assert b"\x00" not in (out / "area.csv").read_bytes()


def test_short_binary_log_is_refused(tmp_path, capsys):
    """A big shell's per-triangle log (triangle_areas.npy, 1280 areas per row) that lost its last
    record's bytes below the checkpoint's size is refused like the CSV logs."""
    out = tmp_path / "run"
    assert main(["run", "pressure-step", "--out", str(out), "--quiet", "--set", "network.kind=\"icosphere\"",
                 "--set", "network.subdivisions=3", "--set", "output.triangles=\"all\"", "--set", "run.duration=1.0",
                 "--set", "run.checkpoint_interval=0.5", "--set", "integrator.platform=\"Reference\""]) == 0
    unfinish(out, 2.0)
    size = checkpoint_of(out)["sizes"]["triangle_areas.npy"]
    assert size == (out / "triangle_areas.npy").stat().st_size == 256 + 11 * 8 * (1 + 1280)  # t = 0, 0.1, .., 1
    with open(out / "triangle_areas.npy", "r+b") as handle:
        handle.truncate(size - 8)
    assert main(["resume", str(out), "--quiet"]) == 2
    one_line(capsys, "triangle_areas.npy", f"fewer than the {size}")


def test_run_directory_without_a_network_copy_resumes_from_its_scene(runs, cut):
    """A run directory written before network copies were kept builds the network from its scene."""
    (cut / "network.npz").unlink()
    assert main(["resume", str(cut), "--quiet"]) == 0
    for name in DATA:
        assert (cut / name).read_bytes() == (runs[0] / name).read_bytes(), name


def test_missing_data_file_is_named(cut, capsys):
    (cut / "events.csv").unlink()
    assert main(["resume", str(cut), "--quiet"]) == 2
    one_line(capsys, str(cut / "events.csv"), "is missing", "--overwrite")


def test_changed_mesh_without_a_network_copy_is_refused(mesh_inputs, tmp_path, capsys):
    """A run directory written before network copies were kept reads its input mesh again: one that
    changed its vertex count since (162 -> 642) is refused in one line, not continued."""
    out = tmp_path / "cut"
    assert main(["run", str(mesh_inputs / "half.toml"), "--out", str(out), "--quiet"]) == 0
    unfinish(out, 2.0)
    (out / "network.npz").unlink()
    icosphere(3, 5.0).save(mesh_inputs / "shell.npz")
    before = contents(out)
    assert main(["resume", str(out), "--quiet"]) == 2
    one_line(capsys, "frames of 162 atoms", "642 vertices", "--overwrite")
    assert contents(out) == before
