"""One process at a time owns a run directory: ``.lock``, held with ``fcntl.flock`` and holding
the owner's PID, taken by ``run`` and ``resume`` before they write anything. The operating system
releases the lock when its process ends, killed or not, so a crashed run never leaves a stale
lock. Within one process the lock is counted: two :class:`~openmm_shell.run.runner.Run` objects
of one directory (a test, a notebook) share it."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO

from openmm_shell.run.files import RunError

#: The lock file's name in a run directory.
LOCK_FILE = ".lock"
#: Locks this process holds: resolved directory -> [open lock file, number of holders].
_HELD: dict[str, list] = {}


def lock_run(out: Path) -> Callable[[], None]:
    """Take the lock of run directory ``out`` (created if absent); returns the function that
    releases it (once; later calls do nothing).

    Raises
    ------
    RunError
        If another process holds it: one line naming that process's PID.
    """
    out.mkdir(parents=True, exist_ok=True)
    key = str(out.resolve())
    if key not in _HELD:
        handle: IO[str] = open(out / LOCK_FILE, "a+")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.seek(0)
            pid = handle.read().strip()
            handle.close()
            holder = f"process {pid}" if pid.isdigit() else "another process"
            raise RunError(f"{out} is in use by {holder} (a run or resume of it); wait for it to end or stop "
                           "it, then try again") from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        _HELD[key] = [handle, 0]
    _HELD[key][1] += 1
    released = False

    def release() -> None:
        nonlocal released
        if released:
            return
        released = True
        _HELD[key][1] -= 1
        if _HELD[key][1] == 0:
            _HELD.pop(key)[0].close()  # closing the file releases the flock

    return release
