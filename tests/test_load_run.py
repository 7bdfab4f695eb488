"""``openmm_shell.load_run``: a finished run read back (its arrays exactly area.csv's, parsed here
with NumPy alone; events, frames and their times, one replica's view, the DataFrame), a run cut off
inside a line or a block of rows, a run still going (no summary), and directories that hold no run
(Reference platform, runs of a few time units)."""

from __future__ import annotations

import io
import json
import shutil

import numpy as np
import pytest

import openmm_shell
from openmm_shell.engines.reporters import AreaReporter
from openmm_shell.model.network import fullerene, spring_lengths, triangle_areas
from openmm_shell.run import directory
from openmm_shell.run.directory import RunDirectory, load_run
from openmm_shell.run.files import RunError
from openmm_shell.run.runner import run_scene

SHORT = ["integrator.platform=\"Reference\"", "run.equilibrate=0.0", "run.duration=2.0",
         "output.triangles=[0, 7]", "output.springs=[3]"]
#: name -> (scene, overrides): R = 1 and R = 3 with excitations, a trajectory from t = 0.5 or from t = 0.
RUNS = {"one": ("nonperiodic", ["output.trajectory_interval=0.5"]),
        "three": ("nonperiodic", ["run.replicas=3"]),
        "relax": ("pressure-step", ["output.trajectory_interval=0.3", "output.trajectory_t0=true"])}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """name -> the RunDirectory that run_scene returned."""
    root = tmp_path_factory.mktemp("runs")
    return {name: run_scene(scene, root / name, [*SHORT, *extra], progress=False)
            for name, (scene, extra) in RUNS.items()}


def parsed(path):
    """area.csv parsed here: (header names, (rows, C) float64 table)."""
    names = (path / "area.csv").read_text().splitlines()[0].split(",")
    return names, np.loadtxt(path / "area.csv", delimiter=",", skiprows=1, ndmin=2)


def event_lines(path):
    return (path / "events.csv").read_text().splitlines()[1:]


@pytest.mark.parametrize(("name", "replicas"), [("one", 1), ("three", 3), ("relax", 1)])
def test_arrays_are_the_area_log(runs, name, replicas):
    run = runs[name]
    names, table = parsed(run.path)
    rows = len(table) // replicas
    assert rows == 21 and run.replicas == replicas and len(table) == rows * replicas
    assert run.columns == ("area", "pressure", "n_excited", "a_0", "a_7", "l_3")
    np.testing.assert_array_equal(run.times, table[::replicas, 0])
    np.testing.assert_allclose(run.times, 0.1 * np.arange(21), rtol=1e-12, atol=1e-15)
    for column in run.columns:
        expected = table[:, names.index(column)].reshape(rows, replicas).T
        assert run.column(column).shape == (replicas, rows) and run.column(column).dtype == np.float64
        np.testing.assert_array_equal(run.column(column), expected)
    np.testing.assert_array_equal(run.areas, run.column("area"))
    np.testing.assert_array_equal(run.pressures, run.column("pressure"))
    assert run.n_excited.dtype == np.int64
    np.testing.assert_array_equal(run.n_excited, run.column("n_excited"))
    with pytest.raises(ValueError) as exc:
        run.column("a_1")
    assert str(exc.value) == f"column 'a_1' not in {run.path / 'area.csv'} (columns: {', '.join(run.columns)})"
    with pytest.raises(ValueError, match="read-only"):
        run.areas[0, 0] = 1.0


def test_replica_views_are_slices_of_the_run(runs):
    run = runs["three"]
    events = event_lines(run.path)
    for r in range(3):
        view = run.replica(r)
        assert view.replicas == 1 and view.replica_index == r and view.summary == run.summary
        for column in run.columns:
            np.testing.assert_array_equal(view.column(column), run.column(column)[r:r + 1])
        np.testing.assert_array_equal(view.times, run.times)
        assert len(view.events.times) == sum(line.split(",")[1] == str(r) for line in events) > 0
        assert set(view.events.replicas) == {r}
        assert view.replica(0) is view
    with pytest.raises(IndexError, match=r"^replica 3: the run has replicas 0 to 2$"):
        run.replica(3)
    assert runs["one"].replica(0).areas.shape == (1, 21)


@pytest.mark.parametrize("name", ["one", "three"])
def test_events_are_the_event_log(runs, name):
    run = runs[name]
    lines = event_lines(run.path)
    events = run.events
    assert len(events.times) == len(lines) > 0
    columns = list(zip(*(line.split(",") for line in lines), strict=True))
    np.testing.assert_array_equal(events.times, np.array(columns[0], dtype=float))
    np.testing.assert_array_equal(events.springs, np.array(columns[-2], dtype=int))
    assert list(events.actions) == list(columns[-1]) and set(events.actions) <= {"excite", "extend", "restore"}
    assert events.replicas.dtype == np.int64 and events.springs.dtype == np.int64
    np.testing.assert_array_equal(events.replicas, np.array(columns[1], dtype=int) if name == "three" else 0)
    assert len(runs["relax"].events.times) == 0  # no excitations, no events.csv


@pytest.mark.parametrize(("name", "first", "interval"), [("one", 0.5, 0.5), ("relax", 0.0, 0.3)])
def test_frames_carry_their_simulated_times(runs, name, first, interval):
    """Frame k is at t0 + k * output.trajectory_interval (t0 = 0 with output.trajectory_t0), the time
    area.csv gives the same step, exactly."""
    run = runs[name]
    frames = run.frames
    count = int((2.0 - first) / interval + 1e-9) + 1  # frames up to t = 2: 0.5 ... 2.0, or 0 ... 1.8
    assert frames.n_frames == count == {"one": 4, "relax": 7}[name] and frames.time.dtype == np.float64
    np.testing.assert_allclose(frames.time, first + interval * np.arange(count), rtol=1e-12, atol=1e-15)
    steps = np.round(frames.time / 0.01).astype(int)
    np.testing.assert_array_equal(frames.time, steps * 0.01)
    assert np.isin(frames.time, run.times).all()  # each frame's time is exactly its row's in area.csv
    with pytest.raises(RunError, match=r"^.*three: no trajectory.dcd \(run with output.trajectory_interval > 0\)$"):
        runs["three"].frames  # noqa: B018


@pytest.mark.parametrize(("name", "replicas"), [("one", 1), ("three", 3)])
def test_dataframe_has_a_row_per_time_and_replica(runs, name, replicas):
    pytest.importorskip("pandas", reason="pandas is a dependency (pyproject.toml); install it")
    run = runs[name]
    names, table = parsed(run.path)
    frame = run.to_dataframe()
    assert list(frame.columns) == ["time", "replica", *run.columns] and len(frame) == 21 * replicas
    for column in run.columns:
        np.testing.assert_array_equal(frame[column].to_numpy(), table[:, names.index(column)])
    np.testing.assert_array_equal(frame["time"].to_numpy(), table[:, 0])
    np.testing.assert_array_equal(frame["replica"].to_numpy(), np.tile(np.arange(replicas), 21))
    assert frame["n_excited"].dtype == np.int64 and frame["replica"].dtype == np.int64
    view = run.replica(replicas - 1).to_dataframe()
    assert len(view) == 21 and set(view["replica"]) == {replicas - 1}


def test_since_drops_the_start(runs):
    run = runs["three"]
    late = run.since(1.05)
    np.testing.assert_array_equal(late.times, run.times[11:])
    np.testing.assert_array_equal(late.areas, run.areas[:, 11:])
    assert late.events.times.min() >= 1.05 and len(late.events.times) == (run.events.times >= 1.05).sum()
    np.testing.assert_array_equal(late.replica(2).areas, run.areas[2:, 11:])
    assert runs["one"].since(1.0).frames.n_frames == 3


def test_run_scene_returns_the_run_which_reads_as_its_summary(runs):
    run = runs["three"]
    summary = json.loads((run.path / "summary.json").read_text())
    assert isinstance(run, RunDirectory) and run.summary == summary and dict(run) == summary
    assert run["status"] == "completed" and run["replicas"] == 3 and run.get("nothing") is None
    assert "steady_area" in run and run["steady_area"] == summary["steady_area"]
    again = load_run(run.path)
    assert again is not run and again != run and again.summary == run.summary
    assert again.scene == run.scene  # the run's own scene and network, handed over: those on disk
    for name in ("positions", "triangles", "springs", "rest_lengths", "vertex_kinds"):
        np.testing.assert_array_equal(getattr(again.network, name), getattr(run.network, name))
    assert openmm_shell.load_run is directory.load_run and "load_run" in openmm_shell.__all__


def copied(run, tmp_path):
    shutil.copytree(run.path, tmp_path / "copy")
    return tmp_path / "copy"


def cut(path, keep: bytes) -> None:
    """Cut a file after the first len(keep) bytes, which must be what it starts with."""
    assert path.read_bytes().startswith(keep)
    path.write_bytes(keep)


def test_a_log_cut_inside_a_block_keeps_the_complete_blocks(runs, tmp_path):
    """A killed run of 3 replicas: area.csv cut in the middle of a line of the third block (its
    first row complete), events.csv in the middle of a line. Only the first two logged times are
    read, and every complete event line."""
    run = runs["three"]
    out = copied(run, tmp_path)
    lines = (out / "area.csv").read_bytes().splitlines(keepends=True)
    cut(out / "area.csv", b"".join(lines[:8]) + lines[8][:9])  # header, 2 blocks, one row of the third, a part
    events = (out / "events.csv").read_bytes().splitlines(keepends=True)
    cut(out / "events.csv", b"".join(events[:5]) + events[5][:4])
    (out / "summary.json").unlink()
    cut_run = load_run(out)
    assert cut_run.summary is None and len(cut_run) == 0 and cut_run.get("status") is None
    with pytest.raises(KeyError, match="has no summary.json"):
        cut_run["status"]  # noqa: B018
    assert cut_run.areas.shape == (3, 2)
    np.testing.assert_array_equal(cut_run.areas, run.areas[:, :2])
    np.testing.assert_array_equal(cut_run.column("l_3"), run.column("l_3")[:, :2])
    assert len(cut_run.events.times) == 4
    np.testing.assert_array_equal(cut_run.events.springs, run.events.springs[:4])
    cut(out / "area.csv", b"".join(lines[:3]))  # two rows: not even one block
    assert load_run(out).areas.shape == (3, 0) and load_run(out).times.shape == (0,)


def test_a_log_cut_inside_a_line_or_its_header(runs, tmp_path):
    run = runs["one"]
    out = copied(run, tmp_path)
    lines = (out / "area.csv").read_bytes().splitlines(keepends=True)
    cut(out / "area.csv", b"".join(lines[:5]) + lines[5][:-3])  # the last digits of l_3 missing
    np.testing.assert_array_equal(load_run(out).column("l_3"), run.column("l_3")[:, :4])
    cut(out / "area.csv", lines[0][:7])
    assert load_run(out).areas.shape == (1, 0) and load_run(out).columns == ("area", "pressure", "n_excited")
    (out / "area.csv").unlink()  # stopped while equilibrating: no rows
    assert load_run(out).areas.shape == (1, 0)


def test_damaged_logs_are_refused_in_one_line(runs, tmp_path):
    out = copied(runs["three"], tmp_path)
    text = (out / "area.csv").read_text().splitlines(keepends=True)
    (out / "area.csv").write_text("".join([text[0], text[2], text[1], *text[3:]]))
    with pytest.raises(RunError, match=r"^\S+area.csv is damaged \(its rows are not in blocks of replicas 0 to 2\)$"):
        load_run(out).areas  # noqa: B018
    (out / "area.csv").write_text("".join([text[0], text[1], "0.0,1,x,0.1,0,1.0,1.0,1.0\n", text[3]]))
    with pytest.raises(RunError, match=r"^\S+area.csv is damaged \([^\n]*\)$"):
        load_run(out).areas  # noqa: B018
    (out / "area.csv").write_text("time,area,pressure,n_excited\n")
    with pytest.raises(RunError, match=r"^\S+area.csv is not the area log of a run of 3 replica\(s\) \(header: "
                                       r"time,area,pressure,n_excited\)$"):
        load_run(out).areas  # noqa: B018


def test_a_directory_without_a_run_is_refused_naming_it(tmp_path):
    missing = tmp_path / "missing"
    with pytest.raises(RunError) as exc:
        load_run(missing)
    assert str(exc.value) == f"{missing}: not a directory; load_run takes the --out directory of a run"
    with pytest.raises(RunError) as exc:
        load_run(tmp_path)
    assert str(exc.value) == (f"{tmp_path} holds no run (no scene.toml): load_run takes the --out directory of "
                              "`openmm-shell run SCENE --out DIR`")
    (tmp_path / "sweep.toml").write_text("")
    with pytest.raises(RunError) as exc:
        openmm_shell.load_run(tmp_path)
    assert str(exc.value) == f"{tmp_path} is a sweep directory: load one point with load_run('{tmp_path}/points/NAME')"


def test_the_reporter_writes_the_rows_of_the_run_log():
    """AreaReporter's header and rows are area.csv's (time,area,pressure,n_excited,a_<i>,l_<j>),
    floats written so that they read back exactly."""
    network = fullerene()
    handle = io.StringIO()
    reporter = AreaReporter(handle, 10, network, 0.01, lambda area, state: 0.1, lambda: 2, triangles=[0, 7],
                            springs=[3])
    positions = 1.1 * network.positions
    reporter.write_row(30, positions)
    header, row = handle.getvalue().splitlines()
    assert header == "time,area,pressure,n_excited,a_0,a_7,l_3"
    areas = triangle_areas(positions, network.triangles)
    length = spring_lengths(positions, network.springs[[3]])[0]
    values = row.split(",")
    assert values[0] == repr(30 * 0.01) and values[2:4] == ["0.1", "2"]
    assert float(values[1]) == pytest.approx(areas.sum(), rel=1e-14)
    assert [float(v) for v in values[4:]] == [areas[0], areas[7], length]
