"""``openmm-shell sweep SWEEP.toml --out DIR``: a parameter sweep on a Dask cluster.

The sweep file (:mod:`~openmm_shell.sweep.spec`) is read and every point validated first; a bad
file is refused with one line naming the key before any worker starts. The points run as tasks on
a ``LocalCluster`` (``--workers N``, default one per core) or on the cluster at ``--scheduler
ADDRESS`` (:mod:`~openmm_shell.sweep.executor`), each in ``DIR/points/<name>``, an ordinary run
directory. Running the command again on the same ``DIR`` runs only what is missing. At the end
``DIR/results.csv``, ``DIR/timings.csv`` and ``DIR/plots/<key>.png`` are written
(:mod:`~openmm_shell.sweep.results`).

Exit status: 0 when every point completed, 3 when a point failed (its row says why), 2 for a bad
sweep file or arguments, 1 when the cluster cannot be reached or the output cannot be written.
"""

from __future__ import annotations

import argparse
import ipaddress
import json
import re
import sys
from pathlib import Path

from openmm_shell.run.options import Checked, Number, Text, shown
from openmm_shell.run.schema import show

HELP = "run a parameter sweep (a sweep file or a built-in sweep) on a Dask cluster"
#: The most local worker processes (each holds an interpreter with OpenMM, about 200 MB).
WORKERS = Number(int, 1, 256)
#: The protocols by which a sweep reaches a Dask scheduler: distributed's comm backends that connect
#: from another process (inproc is within one process; ucx needs distributed-ucxx's connector).
SCHEDULER_PROTOCOLS = ("tcp", "tls", "ws", "wss")
#: A host name as a resolver takes it (RFC 1123 labels; an internationalised one after IDNA encoding).
_HOST_NAME = re.compile(r"(?=.{1,253}$)([A-Za-z0-9_]([A-Za-z0-9_-]{0,61}[A-Za-z0-9_])?\.?)+")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell sweep``."""
    parser.add_argument("sweep", nargs="?",
                        help="a sweep TOML file, or a built-in sweep name (e.g. pressure-feedback; see --list)")
    parser.add_argument("--list", action="store_true", help="list the built-in sweeps and exit")
    parser.add_argument("--out", action=Checked, check=Text(), help="sweep directory (default sweeps/<sweep name>)")
    cluster = parser.add_mutually_exclusive_group()
    cluster.add_argument("--workers", action=Checked, check=WORKERS, metavar="N",
                         help="local worker processes (default: one per core)")
    cluster.add_argument("--scheduler", metavar="ADDRESS",
                         help="run on an existing Dask cluster, e.g. tcp://10.0.0.1:8786 (or a scheduler file): "
                              f"[protocol://]host:port with protocol {', '.join(SCHEDULER_PROTOCOLS)} (default tcp)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _error(message: str, status: int) -> int:
    print(f"openmm-shell: error: {' '.join(message.splitlines())}", file=sys.stderr)
    return status


def check_scheduler(scheduler: str) -> None:
    """ValueError (one line, naming --scheduler) unless ``scheduler`` is an address Dask can connect
    to from here, or a scheduler file holding one: ``[protocol://]host:port`` with a protocol of
    :data:`SCHEDULER_PROTOCOLS` and a host and port that ``distributed`` parses (the address is
    checked before a client connects, where a bad one raised ValueError, TypeError or UnicodeError),
    with a host that is an IP address or a host name."""
    from distributed.comm.addressing import parse_address, parse_host_port

    from openmm_shell.sweep.executor import scheduler_target

    target = scheduler_target(scheduler)  # a scheduler file, or the shape host:port
    address = target.get("address") or json.loads(Path(scheduler).read_text(encoding="utf-8"))["address"]
    name = f"--scheduler {shown(scheduler)}" + ("" if "address" in target else f": its address {shown(address)}")
    expected = (f"expected [protocol://]host:port with protocol {', '.join(SCHEDULER_PROTOCOLS)}, "
                "e.g. tcp://10.0.0.1:8786")
    protocol, location = parse_address(address, strict=False)
    if protocol not in SCHEDULER_PROTOCOLS:
        raise ValueError(f"{name}: protocol {protocol!r} cannot reach a scheduler from here; {expected}")
    try:
        host, _ = parse_host_port(location)
    except ValueError as exc:
        raise ValueError(f"{name}: not an address Dask can connect to ({exc}); {expected}") from None
    if not (_is_ip_address(host) or _is_host_name(host)):
        raise ValueError(f"{name}: {show(host)} is neither an IP address nor a host name; {expected}")


def _is_ip_address(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
    except ValueError:
        return False
    return True


def _is_host_name(host: str) -> bool:
    try:
        ascii_name = host.encode("idna").decode("ascii")
    except UnicodeError:
        return False
    return bool(_HOST_NAME.fullmatch(ascii_name))


def main(args: argparse.Namespace) -> int:
    """Run the sweep ``args.sweep`` into ``args.out``; returns the exit status."""
    from openmm_shell.sweep.spec import SweepError, builtin_sweeps, check_directories, read_sweep

    if args.list:
        for name, description in builtin_sweeps().items():
            print(f"{name:24s} {description}")
        return 0
    if args.sweep is None:
        return _error("sweep: give a sweep file or a built-in sweep name (openmm-shell sweep --list)", 2)
    try:
        import distributed  # noqa: F401 - refused here with one line rather than in a worker
    except ImportError:
        return _error("the sweep command needs dask.distributed: pip install 'dask[distributed]'", 2)
    if args.scheduler is not None:
        try:
            check_scheduler(args.scheduler)
        except ValueError as exc:
            return _error(str(exc), 2)
    try:
        sweep = read_sweep(args.sweep)
        out = Path(args.out) if args.out else Path("sweeps") / sweep.path.stem
        check_directories(sweep, out)
    except SweepError as exc:
        return _error(str(exc), 2)
    return run_sweep(sweep, out, args.workers, args.scheduler, progress=not args.quiet)


def run_sweep(sweep, out: Path, workers: int | None = None, scheduler: str | None = None,
              progress: bool = True) -> int:
    """Run a read :class:`~openmm_shell.sweep.spec.Sweep` into ``out`` and write its results;
    returns the exit status (0, 3 when a point failed, 1 for an unreachable cluster or disk)."""
    from openmm_shell.sweep.executor import dask_client, finished_outcomes, run_points
    from openmm_shell.sweep.results import write_plots, write_results, write_timings

    try:
        (out / "points").mkdir(parents=True, exist_ok=True)
        (out / "sweep.toml").write_text(sweep.path.read_text())
    except OSError as exc:
        return _error(f"cannot write the sweep directory {out}: {exc.strerror or exc}", 1)
    outcomes, todo = finished_outcomes(sweep, out)
    try:
        if todo:  # a finished sweep starts no cluster: its results are written again from the points
            with dask_client(workers, scheduler) as client:
                outcomes = run_points(sweep, out, client, todo, outcomes, progress)
    except (OSError, TimeoutError) as exc:
        where = f"the Dask scheduler at {scheduler}" if scheduler else "a local Dask cluster"
        return _error(f"cannot run on {where}: {exc}", 1)
    except KeyboardInterrupt:
        return _error(f"interrupted; finished points are kept, run the same command again to go on in {out}", 130)
    results = write_results(sweep, out, outcomes)
    write_timings(sweep, out, outcomes)
    write_plots(sweep, out)
    failed = [o for o in outcomes.values() if o["status"] != "completed"]
    print(f"{len(sweep.points)} points: {len(sweep.points) - len(failed)} completed, {len(failed)} failed; "
          f"results in {results}, plots in {out / 'plots'}")
    return 3 if failed else 0
