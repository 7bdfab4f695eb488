"""Sweeps on real Dask clusters (Reference platform, default engine): a LocalCluster of two
workers through the command line, and a cluster that is not local (a ``dask scheduler`` and two
``dask worker`` processes on loopback, started and ended here) with one worker SIGKILLed mid-sweep.

Each point must be an ordinary run: its logs equal those of the same scene run directly, byte for
byte, whether or not its worker was killed; a rerun runs nothing; results.csv equals that of the
uninterrupted sweep byte for byte.

The executor's bounds, on an in-process cluster and a stub point: the points in flight never
exceed the window, each finished task is released at once. And what a sweep prints: nothing that
distributed logs while a LocalCluster shuts down, and from `openmm-shell sweep` only one-line
messages (a point's warnings among them) and the progress bar.
"""

import csv
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from openmm_shell import cli
from openmm_shell.run.runner import run_scene
from openmm_shell.sweep.command import run_sweep
from openmm_shell.sweep.spec import read_sweep

distributed = pytest.importorskip("distributed")
DASK = Path(sys.executable).parent / "dask"
#: 4 points of 300 time units, checkpointed every 20: long enough to kill a worker mid-point.
SWEEP = """[sweep]
scene = "nonperiodic"
seeds = [1, 2]
discard = 20.0
blocks = 4
[sweep.set]
"integrator.platform" = "Reference"
"run.duration" = 300.0
"run.checkpoint_interval" = 20.0
"output.interval" = 0.5
[sweep.vary]
"pressure.value" = [0.08, 0.1]
"""


def rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def logs(point_dir):
    return {name: (point_dir / name).read_bytes() for name in ("area.csv", "events.csv")}


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "sweep.toml"
    path.write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def uninterrupted(sweep_file, tmp_path_factory):
    """The sweep run on a LocalCluster of 2 workers through `openmm-shell sweep`, never interrupted."""
    out = tmp_path_factory.mktemp("local") / "out"
    assert cli.main(["sweep", str(sweep_file), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def loopback_cluster(tmp_path_factory):
    """A `dask scheduler` and two `dask worker` processes (no nanny: a killed worker stays dead) on
    127.0.0.1; yields (scheduler address, {worker name: Popen}); ends them all afterwards."""
    if not DASK.exists():
        pytest.skip(f"no dask command beside {sys.executable}")
    folder = tmp_path_factory.mktemp("cluster")
    scheduler_file = folder / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": folder}
    scheduler = subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                  "--scheduler-file", scheduler_file], **quiet)
    workers = {name: subprocess.Popen([DASK, "worker", "--scheduler-file", scheduler_file, "--host", "127.0.0.1",
                                       "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", name,
                                       "--death-timeout", "60"], **quiet) for name in ("w0", "w1")}
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        for process in [*workers.values(), scheduler]:
            if process.poll() is None:
                process.terminate()
        for process in [*workers.values(), scheduler]:
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=15)


def test_local_cluster_points_are_ordinary_runs(uninterrupted):
    """Every point's logs equal a direct run of its scene.toml; `resume` sees a finished run."""
    table = rows(uninterrupted / "results.csv")
    assert [(r["pressure.value"], r["seed"], r["status"]) for r in table] == [
        ("0.08", "1", "completed"), ("0.08", "2", "completed"), ("0.1", "1", "completed"), ("0.1", "2", "completed")]
    first = uninterrupted / table[0]["dir"]
    direct = first.parent.parent / "direct"
    run_scene(first / "scene.toml", direct, progress=False)
    assert logs(direct) == logs(first)
    summary = json.loads((first / "summary.json").read_text())
    assert summary["platform"] == "Reference" and summary["final_time"] == 300.0
    assert float(table[0]["steady_area"]) == summary["steady_area"]
    assert 0.8 < float(table[2]["mean_A_bar"]) < 1.0 and float(table[2]["tau_c"]) > 1.0
    assert table[0]["steady_area"] != table[2]["steady_area"]  # p0 changed between them
    assert cli.main(["resume", str(first)]) == 0  # already completed, nothing to do: an ordinary run directory
    assert sorted(p.name for p in (uninterrupted / "plots").iterdir()) == ["pressure.value.png"]


def test_a_finished_sweep_starts_no_cluster(uninterrupted, sweep_file, monkeypatch, capsys):
    """Run again on a finished sweep: nothing is left, so no Dask cluster starts; the results are
    written again from the points, byte for byte the same."""
    from openmm_shell.sweep import executor

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started for a finished sweep")

    monkeypatch.setattr(executor, "dask_client", no_cluster)
    before = (uninterrupted / "results.csv").read_bytes()
    plot = uninterrupted / "plots" / "pressure.value.png"
    drawn = plot.stat().st_mtime_ns
    assert run_sweep(read_sweep(sweep_file), uninterrupted, progress=False) == 0
    assert (uninterrupted / "results.csv").read_bytes() == before
    assert "4 points: 4 completed, 0 failed" in capsys.readouterr().out
    assert plot.stat().st_mtime_ns == drawn  # the same results: the plot is not drawn again
    plot.unlink()
    assert run_sweep(read_sweep(sweep_file), uninterrupted, progress=False) == 0
    assert plot.is_file()  # a missing plot is drawn


def _point_to_kill(out, client):
    """(point directory, worker name) of a point past its first checkpoint and unfinished, or None."""
    for worker, keys in client.processing().items():
        for key in keys:
            name = str(key).removeprefix("sweep-point-").rsplit("-", 1)[0]
            directory = out / "points" / name
            try:
                step = json.loads((directory / "checkpoint.json").read_text())["step"]
            except (OSError, ValueError):
                continue
            if step > 0 and not (directory / "summary.json").exists():
                return directory, client.scheduler_info()["workers"][worker]["name"]
    return None


def test_killed_worker_loses_nothing(loopback_cluster, sweep_file, uninterrupted, tmp_path):
    address, workers = loopback_cluster
    out = tmp_path / "out"
    sweep = read_sweep(sweep_file)
    status = {}
    thread = threading.Thread(target=lambda: status.update(code=run_sweep(sweep, out, scheduler=address,
                                                                          progress=False)))
    thread.start()
    killed = None
    with distributed.Client(address, timeout="30s") as monitor:
        deadline = time.monotonic() + 120
        while killed is None and thread.is_alive() and time.monotonic() < deadline:
            killed = _point_to_kill(out, monitor)
            time.sleep(0.01)
    assert killed is not None, "no point was seen between two checkpoints"
    point, name = killed
    os.kill(workers[name].pid, signal.SIGKILL)
    workers[name].wait(timeout=30)
    thread.join(timeout=300)
    assert not thread.is_alive() and status["code"] == 0
    timing = {r["point"]: r for r in rows(out / "timings.csv")}[point.name]
    assert int(timing["from_step"]) > 0  # resumed from its checkpoint, not started over
    assert timing["worker"] != "" and str(workers[name].pid) not in timing["worker"]
    assert (out / "results.csv").read_bytes() == (uninterrupted / "results.csv").read_bytes()
    for p in sweep.points:
        assert logs(p.directory(out)) == logs(p.directory(uninterrupted)), p.name
    before = (out / "results.csv").read_bytes()
    assert run_sweep(sweep, out, scheduler=address, progress=False) == 0  # again: nothing left to run
    assert {r["ran"] for r in rows(out / "timings.csv")} == {"no"}
    assert (out / "results.csv").read_bytes() == before


def test_failed_point_is_recorded_and_others_go_on(loopback_cluster, tmp_path, capsys):
    """A guard that trips (area above 1.2 x the ground state while equilibrating) fails its point
    with a one-line reason; the other point completes; the exit status is 3."""
    address, _ = loopback_cluster
    path = tmp_path / "fail.toml"
    path.write_text('[sweep]\nscene = "nonperiodic"\n[sweep.set]\n"integrator.platform" = "Reference"\n'
                    '"run.equilibrate" = 20.0\n"run.duration" = 20.0\n'
                    '[sweep.vary]\n"guards.max_area_factor" = [20.0, 1.2]\n')
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--out", str(out), "--scheduler", address, "--quiet"]) == 3
    ok, bad = rows(out / "results.csv")
    assert (ok["guards.max_area_factor"], ok["status"], ok["reason"]) == ("20.0", "completed", "")
    assert bad["status"] == "failed" and "while equilibrating" in bad["reason"] and "\n" not in bad["reason"]
    assert bad["tau_c"] == "" and float(ok["steady_area"]) > 1.2 * 149.5
    assert "2 points: 1 completed, 1 failed" in capsys.readouterr().out


def stub_point(directory, scene, discard, blocks):
    """A point that ends at once: completed, or raising for seeds 7, 14 and 21 (a task that fails on
    its worker); it writes nothing."""
    if Path(directory).name.endswith(("=7", "=14", "=21")):
        raise RuntimeError(f"stub failure in {Path(directory).name}")
    return {"status": "completed", "reason": None, "observables": None, "ran": "yes"}


def test_points_in_flight_stay_within_the_window(tmp_path, monkeypatch):
    """300 points of a stub on 2 worker threads: never more than the window (3 per thread) submitted
    and not yet finished, the window filled, every point submitted once; each finished task released
    before its point is counted; per point a bounded number of looks at futures (hash, done, status:
    no walk over all those pending); a task that raises is its point's failure."""
    from distributed.client import Future

    from openmm_shell.sweep import executor

    path = tmp_path / "stub.toml"
    path.write_text(f'[sweep]\nscene = "nonperiodic"\nseeds = {list(range(1, 301))}\n')
    sweep = read_sweep(path)
    monkeypatch.setattr(executor, "run_point", stub_point)
    monkeypatch.setattr(executor, "TASKS_PER_THREAD", 3)
    monkeypatch.setattr(executor, "MIN_TASKS", 1)
    submitted, finished, released, in_flight = [], [], set(), []
    looks = {"n": 0}
    finish, release = executor.SweepProgress.finish, Future.release

    def counting_finish(bar, status):
        finish(bar, status)
        finished.append(status)
        assert len(released) >= len(finished)  # released when fetched, before it is counted

    def counting_release(future):
        released.add(future.key)
        release(future)

    def looked(original):
        def wrapper(*args):
            looks["n"] += 1
            return original(*args)
        return wrapper

    monkeypatch.setattr(executor.SweepProgress, "finish", counting_finish)
    monkeypatch.setattr(Future, "release", counting_release)
    for name in ("__hash__", "done"):
        monkeypatch.setattr(Future, name, looked(getattr(Future, name)))
    monkeypatch.setattr(Future, "status", property(looked(Future.status.fget)))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        submit = client.submit

        def counting_submit(*args, **kwargs):
            future = submit(*args, **kwargs)
            submitted.append(future.key)
            in_flight.append(len(submitted) - len(finished))
            return future

        monkeypatch.setattr(client, "submit", counting_submit)
        outcomes = executor.run_points(sweep, tmp_path / "out", client, sweep.points, {}, progress=False)
    assert max(in_flight) == 6 and in_flight[:6] == [1, 2, 3, 4, 5, 6]
    assert len(submitted) == len(set(submitted)) == 300 and released == set(submitted)
    assert len(finished) == 300 and looks["n"] <= 12 * 300  # 6 per point here; all at once: 34
    failures = {name: o["reason"] for name, o in outcomes.items() if o["status"] == "failed"}
    assert failures == {f"seed={s}": f"stub failure in seed={s}" for s in (7, 14, 21)}
    assert sum(o["status"] == "completed" for o in outcomes.values()) == 297


SHUTDOWN = '''import logging
import distributed
from openmm_shell.sweep.executor import dask_client

def cut_off(logger, what):
    try:
        raise distributed.comm.CommClosedError(what)
    except OSError:
        logging.getLogger(logger).exception(what)

class Worker(distributed.WorkerPlugin):
    def teardown(self, worker):
        cut_off("distributed.worker", "heartbeat cut off")

class Scheduler(distributed.diagnostics.plugin.SchedulerPlugin):
    async def close(self):
        cut_off("distributed.scheduler", "stream cut off")

if __name__ == "__main__":
    with dask_client(workers=1) as client:
        client.register_plugin(Worker())
        client.register_plugin(Scheduler())
        logging.getLogger("distributed.scheduler").error("during")
    logging.getLogger("distributed.worker").error("after")
'''


def test_shutdown_logs_nothing(tmp_path):
    """What the worker and the scheduler log while a LocalCluster shuts down (here an error with its
    traceback from each, as a heartbeat cut off by the closing scheduler logs) is not shown; what
    distributed logs before and after is."""
    script = tmp_path / "shutdown.py"
    script.write_text(SHUTDOWN)
    done = subprocess.run([sys.executable, script], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "cut off" not in done.stderr
    assert [line.rsplit(" - ", 1)[1] for line in done.stderr.splitlines() if " - distributed." in line] == [
        "during", "after"]


TINY = """[sweep]
scene = "nonperiodic"
seeds = [1, 2]
[sweep.set]
"integrator.platform" = "Reference"
"run.equilibrate" = 1.0
"run.duration" = 1.0
"""
#: What a line (or a part of one between carriage returns) of the sweep command's stderr may be: one
#: of the command's messages, or tqdm's progress bar (its percentage after the bar's name).
STDERR_LINE = re.compile(r"openmm-shell: |sweep: +\d+%\|")


def test_sweep_command_prints_one_line_messages(tmp_path):
    """`openmm-shell sweep` on 2 worker processes, 2 points whose equilibration is too short: exit 0,
    no traceback, and stderr holds only the command's one-line messages and the progress bar; each
    point's SteadyStateWarning comes back from its worker as one line naming the point and the
    change its run measured."""
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "openmm_shell.cli", "sweep", str(path), "--out", str(out),
                           "--workers", "2"], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    parts = [part.rstrip() for line in done.stderr.split("\n") for part in line.split("\r")]
    assert [part for part in parts if part and not STDERR_LINE.match(part)] == []
    expected = []
    for seed in (1, 2):
        change = json.loads((out / "points" / f"seed={seed}" / "summary.json").read_text())["steady_state"]
        expected.append(f"openmm-shell: warning: point seed={seed}: the area had not settled when the equilibration "
                        f"ended (run.equilibrate = 1): it changed by {change['relative_change']:.2%} over its last 0.5 "
                        "time units (settled: <= 0.1%); steady_area and A0 are not the steady area: raise "
                        "run.equilibrate")
    assert sorted(p for p in parts if p.startswith("openmm-shell: warning: point ")) == expected
    assert [r["steady_state"] for r in rows(out / "results.csv")] == ["not settled", "not settled"]
    assert done.stdout.startswith("2 points: 2 completed, 0 failed; ")
