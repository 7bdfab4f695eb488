"""Progress of a long run, through tqdm: simulated time, rate and ETA on stderr.

On a terminal the bar redraws about twice a second; in a log file (stderr not a terminal) it
writes a line at most every 30 s, so that logs stay short.
"""

from __future__ import annotations

import sys

from tqdm import tqdm


def progress_bar(total_steps: int, dt: float, first_step: int = 0, enabled: bool = True,
                 desc: str | None = None) -> tqdm:
    """A tqdm bar counting steps of size ``dt`` from ``first_step`` to ``total_steps``; disabled
    (it prints nothing) unless ``enabled``. ``desc`` labels it (default ``t_end = <end time>``)."""
    tty = sys.stderr.isatty()
    return tqdm(total=total_steps, initial=first_step, disable=not enabled, file=sys.stderr, unit="step",
                unit_scale=True, dynamic_ncols=tty, mininterval=0.5 if tty else 30.0, smoothing=0.1,
                desc=desc or f"t_end = {total_steps * dt:g}")
