"""Running a sweep's points on a Dask cluster (``dask.distributed``).

Each point is one task, :func:`run_point`, given the point's directory and validated scene. The task
does what the directory needs: nothing for a finished run (``summary.json`` says completed or
failed), :func:`~openmm_shell.run.runner.resumed_run` where a checkpoint exists,
:func:`~openmm_shell.run.runner.start_run` otherwise. Dask reruns the task of a worker that dies
(SIGKILL, lost node) on another worker, so the point goes on from its last checkpoint; finished
points are files and are never lost. Run directories must be on a file system every worker and
the client see (one machine, or a shared file system on a cluster).

:func:`run_points` keeps a window of tasks in flight (:func:`task_window`, a few per worker thread)
and submits the next point as one finishes, so the client and the scheduler hold a bounded number
of tasks whatever the number of points; the warnings a point raises on its worker come back with
its outcome and are raised again in the client's process.
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import queue
import socket
import sys
import time
import warnings
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager, suppress
from pathlib import Path
from typing import Any

from tqdm import tqdm

from openmm_shell.run.schema import Scene
from openmm_shell.sweep.results import point_observables
from openmm_shell.sweep.spec import Point, Sweep

#: Final states of a run directory (a failed run failed on its physics: rerunning it fails again).
FINISHED = ("completed", "failed")
#: Points in flight (queued or running) per worker thread: a worker that ends a point finds its
#: next one waiting, while the client and the scheduler hold a few tasks per thread, not one per
#: point (all 10^4 of a sweep at once cost the main process gigabytes).
TASKS_PER_THREAD = 4
#: The fewest points in flight: an adaptive cluster (``cluster.adapt``) asks for workers after the
#: tasks it is given, and one that has none yet must be given some.
MIN_TASKS = 16
#: Seconds between two looks at the cluster: its worker threads (the window) and the points running.
REFRESH = 1.0


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).splitlines()) or type(exc).__name__
    return text if isinstance(exc, (ValueError, RuntimeError, ArithmeticError)) else f"{type(exc).__name__}: {text}"


def finished_summary(directory: Path) -> dict[str, Any] | None:
    """The run's ``summary.json`` if it says completed or failed, else None (to run or resume)."""
    try:
        summary = json.loads((directory / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return summary if summary.get("status") in FINISHED else None


def outcome_of(directory: Path, summary: dict[str, Any], discard: float, blocks: int) -> dict[str, Any]:
    """A finished point's outcome: status, reason, observables (completed only) and timings."""
    outcome = {"status": summary["status"], "reason": summary.get("error"), "observables": None,
               "wall_seconds": summary.get("wall_seconds"), "steps_per_second": summary.get("steps_per_second")}
    if summary["status"] == "completed":
        outcome["observables"] = point_observables(directory, discard, blocks)
    return outcome


def run_point(directory: str, scene: Scene, discard: float, blocks: int) -> dict[str, Any]:
    """The Dask task of one point: run, resume or leave the run in ``directory``; its outcome.

    A run that fails (a guard trips, the scene cannot start, the disk is full) is an outcome with
    ``status = "failed"`` and a one-line ``reason``, not an exception, so the other points go on.
    The warnings the point raises (e.g. a :class:`~openmm_shell.run.steady.SteadyStateWarning`)
    are not shown by the worker: they are the outcome's ``warnings``, ``(category, message)``
    pairs, which :func:`run_points` raises again (Python records warnings per process: a worker
    runs one point at a time, one thread, as a sweep's workers do).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        outcome = _run_point(Path(directory), scene, discard, blocks)
    outcome["warnings"] = [(w.category, str(w.message)) for w in caught]
    return outcome


def _run_point(out: Path, scene: Scene, discard: float, blocks: int) -> dict[str, Any]:
    from openmm_shell.run.guards import BlowUpError
    from openmm_shell.run.runner import resumed_run, start_run

    started = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    summary = finished_summary(out)
    first_step = None
    if summary is None:
        try:
            if (out / "checkpoint.json").is_file():
                run = resumed_run(out, progress=False)
            else:
                run = start_run(scene, out, overwrite=True, progress=False)
            first_step = run.engine.step_count
            run.run()
        except BlowUpError:  # the run recorded its failure in summary.json
            pass
        except Exception as exc:  # any failure of one point is its outcome (MemoryError included)
            return {"status": "failed", "reason": _one_line(exc), "observables": None, "ran": "yes",
                    "from_step": first_step, "session_seconds": time.perf_counter() - started, "worker": worker}
        summary = finished_summary(out)
    outcome = outcome_of(out, summary, discard, blocks)
    outcome.update(ran="no" if first_step is None else "yes", from_step=first_step, worker=worker,
                   session_seconds=time.perf_counter() - started if first_step is not None else None)
    return outcome


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: of the cluster at ``scheduler`` (an address or a scheduler file),
    else of a ``LocalCluster`` of ``workers`` single-threaded worker processes (default: one per
    core); closed on exit, the client first, then the cluster, without distributed's logging of
    the connections cut on the way (:func:`distributed_silenced`)."""
    from distributed import Client, LocalCluster

    stack = ExitStack()
    try:
        if scheduler is not None:
            client = stack.enter_context(Client(**scheduler_target(scheduler), timeout="20s"))
        else:
            cluster = stack.enter_context(LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                                       processes=True, dashboard_address=None))
            client = stack.enter_context(Client(cluster))
        yield client
        if scheduler is None:  # our workers are about to close: a worker that cannot be reached logs nothing either
            with suppress(OSError, TimeoutError):
                client.run(silence_distributed)
    finally:
        with distributed_silenced():
            stack.close()


def silence_distributed() -> list[tuple[str, int]]:
    """Raise distributed's loggers (``distributed`` and those below it with a level of their own)
    above CRITICAL; their names and levels before, to restore.

    A scheduler and its workers that close log the connections cut on the way as errors, with a
    traceback (a worker's heartbeat sent as the scheduler closed: ``CommClosedError``); they are
    expected then, and only then. Run on a worker (``Client.run``) about to close.
    """
    below = [name for name, logger in list(logging.getLogger().manager.loggerDict.items())
             if name.startswith("distributed.") and isinstance(logger, logging.Logger) and logger.level]
    levels = [(name, logging.getLogger(name).level) for name in ["distributed", *below]]
    for name, _ in levels:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    return levels


@contextmanager
def distributed_silenced() -> Iterator[None]:
    """distributed's loggers silent inside (:func:`silence_distributed`), as they were after."""
    levels = silence_distributed()
    try:
        yield
    finally:
        for name, level in levels:
            logging.getLogger(name).setLevel(level)


def scheduler_target(scheduler: str) -> dict[str, str]:
    """``{"scheduler_file": path}`` for the JSON file ``dask scheduler --scheduler-file`` writes,
    else ``{"address": scheduler}`` for an address ``[protocol://]host:port``.

    Raises
    ------
    ValueError
        One line naming --scheduler: a file that is not a scheduler file, an address without a
        port (``localhost``) or with a port that is not a number.
    """
    path = Path(scheduler)
    if path.is_file():
        try:
            address = json.loads(path.read_text(encoding="utf-8")).get("address")
        except (OSError, UnicodeDecodeError, ValueError, AttributeError):
            address = None
        if not isinstance(address, str):
            raise ValueError(f"--scheduler {scheduler}: not a Dask scheduler file (the JSON file with an \"address\" "
                             "that `dask scheduler --scheduler-file FILE` writes)")
        return {"scheduler_file": scheduler}
    host, colon, port = scheduler.rpartition("://")[2].rpartition(":")
    if not (colon and host.strip("[]") and port.isdigit() and 0 < int(port) < 65536):
        raise ValueError(f"--scheduler {scheduler}: expected a scheduler file or an address [protocol://]host:port, "
                         "e.g. tcp://10.0.0.1:8786")
    return {"address": scheduler}


class SweepProgress:
    """A tqdm bar over a sweep's points: done / running / failed in its postfix (stderr)."""

    def __init__(self, total: int, done: int, failed: int, enabled: bool) -> None:
        self.done, self.failed, self.running = done, failed, 0
        self.bar = tqdm(total=total, initial=done + failed, unit="point", file=sys.stderr, disable=not enabled,
                        desc="sweep", mininterval=0.5 if sys.stderr.isatty() else 30.0)
        self._show()

    def _show(self) -> None:
        self.bar.set_postfix_str(f"done={self.done} running={self.running} failed={self.failed}", refresh=False)

    def finish(self, status: str) -> None:
        """One point ended with ``status`` (it ran: one fewer runs until the next look at the cluster)."""
        if status == "completed":
            self.done += 1
        else:
            self.failed += 1
        self.running = max(self.running - 1, 0)
        self._show()
        self.bar.update(1)

    def set_running(self, running: int) -> None:
        """Show ``running`` tasks in the progress bar's postfix."""
        if running != self.running:
            self.running = running
            self._show()
            self.bar.refresh()

    def warn(self, point: str, caught: list[tuple[type[Warning], str]]) -> None:
        """Raise again in this process, above the bar, the warnings ``caught`` while ``point`` ran
        (on its worker, :func:`run_point`), each naming the point."""
        if caught:
            with tqdm.external_write_mode(file=sys.stderr):
                for category, message in caught:
                    warnings.warn(f"point {point}: {message}", category, stacklevel=2)

    def close(self) -> None:
        """Close the progress bar."""
        self.bar.close()


def _killed(exc: BaseException) -> dict[str, Any]:
    """The outcome of a task that raised on the client's side (its workers died, a lost cluster)."""
    from distributed import KilledWorker

    reason = ("its workers died while running it (killed, or out of memory); rerun the sweep to resume it"
              if isinstance(exc, KilledWorker) else _one_line(exc))
    return {"status": "failed", "reason": reason, "observables": None, "ran": "yes"}


def _running(client: Any, keys: set) -> int:
    """How many of the tasks ``keys`` run now: on each worker, as many of those assigned to it as
    it has threads (a worker may hold a queued task beside the one it runs)."""
    threads = client.nthreads()
    return sum(min(threads.get(worker, 1), sum(key in keys for key in tasks))
               for worker, tasks in client.processing().items())


def task_window(client: Any) -> int:
    """How many points to keep in flight on ``client``'s cluster now: :data:`TASKS_PER_THREAD` per
    worker thread, at least :data:`MIN_TASKS` (workers come and go: it is asked again as they do)."""
    return max(MIN_TASKS, TASKS_PER_THREAD * sum(client.nthreads().values()))


def _collect(client: Any, batch: list[Any]) -> list[dict[str, Any]]:
    """The outcomes of the finished tasks ``batch``, their results fetched together; each task and
    its result are released on the cluster at once."""
    results = client.gather({future.key: future for future in batch}, errors="skip")
    outcomes = []
    for future in batch:
        outcome = results[future.key]
        if outcome is None:  # the task raised: its workers died, or the cluster was lost
            try:
                outcome = future.result()
            except Exception as exc:  # a lost task is that point's failure
                outcome = _killed(exc)
        future.release()
        outcomes.append(outcome)
    return outcomes


def finished_outcomes(sweep: Sweep, out: Path) -> tuple[dict[str, dict[str, Any]], list[Point]]:
    """The outcomes of the points of ``sweep`` already finished in ``out/points`` (read from
    their directories, ``ran = "no"``) and the points still to run or resume."""
    outcomes: dict[str, dict[str, Any]] = {}
    todo: list[Point] = []
    for point in sweep.points:
        directory = point.directory(out)
        summary = finished_summary(directory)
        if summary is None:
            todo.append(point)
        else:
            outcomes[point.name] = {**outcome_of(directory, summary, sweep.discard, sweep.blocks), "ran": "no"}
    return outcomes, todo


def run_points(sweep: Sweep, out: Path, client: Any, todo: list[Point], outcomes: dict[str, dict[str, Any]],
               progress: bool = True) -> dict[str, dict[str, Any]]:
    """Run the points ``todo`` of ``sweep`` in ``out/points`` on ``client``'s cluster, beside the
    ``outcomes`` of those finished before (:func:`finished_outcomes`); the outcome of every point.

    At most :func:`task_window` points are in flight. Each that finishes is handed over by its
    done callback (no walk over the others), its result fetched with those of the points that
    finished beside it, released, and replaced by the next point in the order of ``todo``.
    """
    outcomes = dict(outcomes)
    failed = sum(o["status"] != "completed" for o in outcomes.values())
    bar = SweepProgress(len(sweep.points), len(outcomes) - failed, failed, progress)
    waiting = iter(todo)
    in_flight: dict[Any, Point] = {}
    finished: queue.SimpleQueue = queue.SimpleQueue()

    def submit(count: int) -> None:
        for point in itertools.islice(waiting, max(count, 0)):
            directory = point.directory(out).resolve()
            future = client.submit(run_point, str(directory), point.scene, sweep.discard, sweep.blocks, pure=False,
                                   key=f"sweep-point-{point.name}-{os.urandom(4).hex()}")
            in_flight[future] = point
            future.add_done_callback(finished.put)

    window, look = task_window(client), time.monotonic() + REFRESH
    submit(window)
    try:
        while in_flight:
            try:
                batch = [finished.get(timeout=REFRESH)]
            except queue.Empty:  # none finished for a while: a look at the cluster is due
                pass
            else:
                while not finished.empty():
                    batch.append(finished.get())
                for future, outcome in zip(batch, _collect(client, batch), strict=True):
                    point = in_flight.pop(future)
                    bar.warn(point.name, outcome.pop("warnings", []))
                    outcomes[point.name] = outcome
                    bar.finish(outcome["status"])
            submit(window - len(in_flight))  # the window may have grown with the workers at the last look
            if not in_flight or time.monotonic() >= look:
                window, look = task_window(client), time.monotonic() + REFRESH
                bar.set_running(_running(client, {future.key for future in in_flight}))
    finally:
        bar.close()
        for future in in_flight:
            future.cancel()
    return outcomes
