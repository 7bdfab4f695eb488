"""A run directory that survives: damaged files refused in one line, a copy of the network that
resume and export read (never the input mesh again), checkpoints that never record more than is
on disk (lost writes refused, never padded), one physical run per directory (a changed scene or
network refused, naming what changed; `resume --duration` to extend it), a summary written by a
resume at the very end, and one process at a time, whatever happens to the lock file (Reference
platform)."""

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
from test_behaviours import stopped_after_checkpoints

from openmm_shell.cli import main
from openmm_shell.model.network import ShellNetwork, icosphere
from openmm_shell.run import runner
from openmm_shell.run.files import RunError, checksum
from openmm_shell.run.lock import lock_run
from openmm_shell.run.scenes import dump_scene, load_scene
from openmm_shell.run.schema import Scene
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


def killed_at_one(scene: Scene, out: Path) -> None:
    """Run ``scene`` (checkpoints every 0.5) into ``out`` and end it as a kill right after its
    checkpoint at t = 1 would (the second one it runs to, after t = 0.5)."""
    stopped_after_checkpoints(scene, out, 2)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> tuple[Path, Path]:
    """(whole, cut): the uninterrupted run to t = 2, and the same run killed after its checkpoint
    at t = 1."""
    base = tmp_path_factory.mktemp("runs")
    assert main(run_args(base / "whole", 2.0)) == 0
    killed_at_one(load_scene("pressure-step", [*SCENE, "run.duration=2.0"]), base / "cut")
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
    "network of another vertex count": (other_network, "differs from the network the run was built from"),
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


# --- one run directory, one physical run --------------------------------------------------------
def edit_scene(out: Path, **changes) -> None:
    """Write ``out/scene.toml`` again with ``changes`` ({"section__key": value}), as an editor would."""
    scene = load_scene(out / "scene.toml")
    for name, value in changes.items():
        section, key = name.split("__")
        scene = scene.replace(**{section: {key: value}})
    (out / "scene.toml").write_text(dump_scene(scene))


def as_previous_version(out: Path) -> None:
    """Make ``out``'s checkpoint one the previous version wrote: no identity, no last areas, sealed."""
    checkpoint = checkpoint_of(out)
    for key in ("identity", "last_areas"):
        checkpoint.pop(key)
    checkpoint["sha256"] = checksum(checkpoint)
    (out / "checkpoint.json").write_text(json.dumps(checkpoint))


def test_a_changed_scene_is_refused_naming_each_key(cut, capsys):
    """Another temperature, pressure and time step in scene.toml make another physical system:
    resume refuses it in one line that names each key with the run's value and the file's, and
    changes nothing (before, area.csv went on with the other system)."""
    edit_scene(cut, integrator__temperature=0.5, pressure__value=0.2, integrator__dt=0.02)
    before = contents(cut)
    assert main(["resume", str(cut), "--quiet"]) == 2
    assert one_line(capsys) == (
        f"openmm-shell: error: {cut / 'scene.toml'} differs from the run's: integrator.dt 0.01 -> 0.02, "
        "integrator.temperature 0.0 -> 0.5, pressure.value 0.1 -> 0.2; one run directory is one run: put the "
        "run's values back, or start the run again with `openmm-shell run ... --overwrite`")
    assert contents(cut) == before


@pytest.mark.parametrize("duration", [0.5, 4.0])
def test_a_changed_duration_is_refused_pointing_to_resume_duration(cut, capsys, duration):
    """A duration shortened below the time reached (t = 1), or lengthened, in scene.toml is refused:
    extending a run is asked for with --duration."""
    edit_scene(cut, run__duration=duration)
    assert main(["resume", str(cut), "--quiet"]) == 2
    one_line(capsys, f"differs from the run's: run.duration 2.0 -> {duration}; ",
             f"(to extend the run: `openmm-shell resume {cut} --duration T`)")


def test_a_changed_network_copy_is_refused(cut, capsys):
    """network.npz replaced by another shell of the same vertex count (1% larger): refused by its
    SHA-256 (the trajectory's atom count does not tell)."""
    copy = ShellNetwork.load(cut / "network.npz")
    ShellNetwork(copy.positions * 1.01, copy.triangles, copy.springs, copy.rest_lengths,
                 copy.vertex_kinds).save(cut / "network.npz")
    before = contents(cut)
    assert main(["resume", str(cut), "--quiet"]) == 2
    one_line(capsys, f"{cut / 'network.npz'} differs from the network the run was built from", "--overwrite")
    assert contents(cut) == before


def test_a_checkpoint_of_the_previous_version_resumes(runs, cut):
    """A checkpoint without an identity (written before they were recorded) resumes to the
    uninterrupted run's bytes; the checkpoints written since record the scene."""
    as_previous_version(cut)
    assert main(["resume", str(cut), "--quiet"]) == 0
    for name in DATA:
        assert (cut / name).read_bytes() == (runs[0] / name).read_bytes(), name
    assert checkpoint_of(cut)["identity"]["scene"] == load_scene(cut / "scene.toml").to_dict()


def test_a_previous_version_checkpoint_past_its_duration_is_refused(cut, capsys):
    """Without an identity to compare with, a scene.toml whose duration (0.5) is below the checkpoint's
    time (t = 1) is still refused (before, the run "completed" at t = 1 for a duration of 0.5)."""
    as_previous_version(cut)
    edit_scene(cut, run__duration=0.5)
    assert main(["resume", str(cut), "--quiet"]) == 2
    one_line(capsys, "checkpoint.json is at t = 1, past the run.duration = 0.5 of its scene.toml", "--overwrite")


@pytest.fixture(scope="module")
def short(tmp_path_factory) -> Path:
    """The run of `runs`, completed at t = 1."""
    out = tmp_path_factory.mktemp("short") / "run"
    assert main(run_args(out, 1.0)) == 0
    return out


def test_resume_duration_extends_a_completed_run_bit_for_bit(runs, short, tmp_path, capsys):
    """`resume DIR --duration 2` of a run completed at t = 1 gives the files of the run to t = 2,
    records the extension (summary, checkpoint, scene.toml), and a resume then has nothing to do."""
    out = Path(shutil.copytree(short, tmp_path / "run"))
    assert main(["resume", str(out), "--duration", "2", "--quiet"]) == 0
    for name in DATA:
        assert (out / name).read_bytes() == (runs[0] / name).read_bytes(), name
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["status"], summary["final_time"]) == ("completed", 2.0)
    assert summary["extensions"] == [{"time": 1.0, "from": 1.0, "to": 2.0}]
    identity = checkpoint_of(out)["identity"]
    assert identity["extensions"] == summary["extensions"]
    assert identity["scene"] == load_scene(out / "scene.toml").to_dict()
    assert identity["scene"]["run"]["duration"] == 2.0
    capsys.readouterr()
    assert main(["resume", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == (f"{out}: the run has already completed (t = 2.0); nothing to do; "
                                                   f"extend it with `openmm-shell resume {out} --duration T`\n")


@pytest.mark.parametrize(("value", "message"), [
    ("0.5", "--duration 0.5: must be more than the run's run.duration = 1.0 and at least the time it has reached "
            "(t = 1): a run is extended, never shortened"),
    ("1.0", "--duration 1.0: must be more than the run's run.duration = 1.0"),
    ("nan", "--duration must be finite, got nan"),
    ("-inf", "--duration must be finite, got -inf"),
    ("-1", "--duration out of range (the simulated time to extend the run to): -1.0"),
    ("two", "--duration must be int or float (the simulated time to extend the run to), got 'two'"),
    ("1e300", "--duration 1e+300: run.duration = 1e+300 spans 1e+302 steps of integrator.dt = 0.01, more than 2^53"),
])
def test_resume_duration_refused_in_one_line(short, capsys, value, message):
    before = contents(short)
    assert main(["resume", str(short), f"--duration={value}", "--quiet"]) == 2
    one_line(capsys, f"openmm-shell: error: {message}")
    assert contents(short) == before


def test_an_extension_stopped_before_scene_toml_is_completed(runs, short, tmp_path, monkeypatch):
    """A kill between the extension's checkpoint and its scene.toml leaves the old duration in the
    file: the next resume recognises the extension cut short, completes it and runs on to t = 2."""
    from test_behaviours import StopError

    out = Path(shutil.copytree(short, tmp_path / "run"))

    def killed(scene):
        raise StopError

    monkeypatch.setattr(runner, "dump_scene", killed)
    with pytest.raises(StopError):
        runner.Run.resume(out, progress=False, duration=2.0)
    monkeypatch.undo()
    assert load_scene(out / "scene.toml").run.duration == 1.0 and not (out / "summary.json").exists()
    assert checkpoint_of(out)["identity"]["scene"]["run"]["duration"] == 2.0
    assert main(["resume", str(out), "--quiet"]) == 0
    for name in DATA:
        assert (out / name).read_bytes() == (runs[0] / name).read_bytes(), name
    assert load_scene(out / "scene.toml").run.duration == 2.0


def test_a_resume_at_the_very_end_writes_the_runs_summary(short, tmp_path):
    """summary.json deleted (as its own damage message advises), or a kill after the last
    checkpoint (t = 1 of 1) and before the summary: the resume writes the summary of the run, with
    its final area and a speed (the whole run's: this session ran no step), nothing null that the
    uninterrupted run's has (before: final_area null, steps_per_second 0.0)."""
    original = json.loads((short / "summary.json").read_text())
    deleted = Path(shutil.copytree(short, tmp_path / "deleted"))
    (deleted / "summary.json").unlink()
    killed = tmp_path / "killed"
    killed_at_one(load_scene("pressure-step", [*SCENE, "run.duration=1.0"]), killed)
    assert checkpoint_of(killed)["step"] == 100 and not (killed / "summary.json").exists()
    same = ("status", "error", "engine", "replicas", "steady_area", "steady_state", "final_area", "A0", "final_step",
            "final_time", "replica_steps", "platform", "precision", "scene")
    for out in (deleted, killed):
        assert main(["resume", str(out), "--quiet"]) == 0
        summary = json.loads((out / "summary.json").read_text())
        assert {k: summary[k] for k in same} == {k: original[k] for k in same}
        assert isinstance(summary["final_area"], float)
        assert summary["steps_per_second"] == summary["final_step"] / summary["wall_seconds"] > 0
        assert [k for k, v in summary.items() if v is None] == [k for k, v in original.items() if v is None]
        for name in DATA:
            assert (out / name).read_bytes() == (short / name).read_bytes(), name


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
    (inputs / "scene.toml").write_text(MESH_SCENE.format(path="shell.npz", duration=2.0))
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    return inputs


def test_relative_mesh_path_is_read_beside_the_scene_and_stored_absolute(mesh_inputs, tmp_path):
    assert main(["run", str(mesh_inputs / "scene.toml"), "--out", "run", "--quiet"]) == 0
    stored = load_scene(tmp_path / "elsewhere" / "run" / "scene.toml").network.path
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
    killed_at_one(load_scene(mesh_inputs / "scene.toml"), tmp_path / "cut")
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
    killed_at_one(load_scene("pressure-step", [
        "network.kind=\"icosphere\"", "network.subdivisions=3", "output.triangles=\"all\"", "run.duration=2.0",
        "run.checkpoint_wall=0.0", "run.checkpoint_interval=0.5", "integrator.platform=\"Reference\""]), out)
    size = checkpoint_of(out)["sizes"]["triangle_areas.npy"]
    assert size == (out / "triangle_areas.npy").stat().st_size == 256 + 11 * 8 * (1 + 1280)  # t = 0, 0.1, .., 1
    with open(out / "triangle_areas.npy", "r+b") as handle:
        handle.truncate(size - 8)
    assert main(["resume", str(out), "--quiet"]) == 2
    one_line(capsys, "triangle_areas.npy", f"fewer than the {size}")


def test_run_directory_without_a_network_copy_resumes_from_its_scene(runs, cut):
    """A run directory written before network copies were kept builds the network from its scene
    (the same network: its SHA-256 is the one the checkpoint records)."""
    (cut / "network.npz").unlink()
    assert main(["resume", str(cut), "--quiet"]) == 0
    for name in DATA:
        assert (cut / name).read_bytes() == (runs[0] / name).read_bytes(), name


def test_missing_data_file_is_named(cut, capsys):
    (cut / "events.csv").unlink()
    assert main(["resume", str(cut), "--quiet"]) == 2
    one_line(capsys, str(cut / "events.csv"), "is missing", "--overwrite")


def test_changed_mesh_without_a_network_copy_is_refused(mesh_inputs, tmp_path, capsys):
    """A run directory written before network copies were kept (and before checkpoints recorded
    the network's SHA-256) reads its input mesh again: one that changed its vertex count since
    (162 -> 642) is refused in one line, not continued."""
    out = tmp_path / "cut"
    killed_at_one(load_scene(mesh_inputs / "scene.toml"), out)
    as_previous_version(out)
    (out / "network.npz").unlink()
    icosphere(3, 5.0).save(mesh_inputs / "shell.npz")
    before = contents(out)
    assert main(["resume", str(out), "--quiet"]) == 2
    one_line(capsys, "frames of 162 atoms", "642 vertices", "--overwrite")
    assert contents(out) == before
