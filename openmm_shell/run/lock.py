"""One process at a time owns a run directory, whatever happens to its lock file: ``run`` and
``resume`` take an ``fcntl.flock`` on the directory itself before they write anything, so deleting
or replacing a file in it releases nothing, and then one on ``.lock``, which holds the owner's PID
for the message that refuses a second process (and is what earlier versions, and the other hosts
of a network file system, lock). The operating system releases both when their process ends,
killed or not, so a crashed run never leaves a stale lock. Within one process the lock is counted:
two :class:`~openmm_shell.run.runner.Run` objects of one directory (a test, a notebook) share it."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO

from openmm_shell.run.files import RunError

#: The lock file's name in a run directory.
LOCK_FILE = ".lock"
#: Locks this process holds: resolved directory -> [directory descriptor, open lock file, number of holders].
_HELD: dict[str, list] = {}


def lock_run(out: Path) -> Callable[[], None]:
    """Take the lock of run directory ``out`` (created if absent); returns the function that
    releases it (once; later calls do nothing).

    Raises
    ------
    RunError
        If another process holds it: one line naming that process's PID (as its ``.lock`` says,
        "another process" where that file was deleted or holds no PID).
    """
    out.mkdir(parents=True, exist_ok=True)
    key = str(out.resolve())
    if key not in _HELD:
        directory = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
        handle: IO[str] | None = None
        try:
            _flock(directory, out)
            handle = open(out / LOCK_FILE, "a+")
            _flock(handle.fileno(), out)
        except BaseException:
            if handle is not None:
                handle.close()
            os.close(directory)
            raise
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        _HELD[key] = [directory, handle, 0]
    _HELD[key][2] += 1
    released = False

    def release() -> None:
        nonlocal released
        if released:
            return
        released = True
        _HELD[key][2] -= 1
        if _HELD[key][2] == 0:
            directory, handle, _ = _HELD.pop(key)
            handle.close()  # closing releases each flock
            os.close(directory)

    return release


def _flock(descriptor: int, out: Path) -> None:
    """An exclusive flock on ``descriptor`` without waiting; RunError naming the holder's PID if it is taken."""
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        try:
            pid = (out / LOCK_FILE).read_text().strip()
        except (OSError, ValueError):
            pid = ""
        holder = f"process {pid}" if pid.isdigit() else "another process"
        raise RunError(f"{out} is in use by {holder} (a run or resume of it); wait for it to end or stop "
                       "it, then try again") from None
