"""Progress of a long run."""

from __future__ import annotations

import sys
import time
from typing import IO

import numpy as np


class ProgressReporter:
    """A progress line on ``stream``: simulated time, percentage, steps per second, ETA.

    On a terminal it redraws one line about twice a second; otherwise it prints a line at
    every 10 % so logs stay short.
    """

    def __init__(self, total_steps: int, dt: float, stream: IO[str] = sys.stderr, check_every: int = 500) -> None:
        self.total, self.dt, self.stream, self.check_every = total_steps, dt, stream, check_every
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.start_wall = time.perf_counter()
        self.start_step: int | None = None
        self.last_draw, self.next_decile = 0.0, 1

    def describeNextReport(self, simulation) -> dict:
        return {"steps": self.check_every - simulation.currentStep % self.check_every, "periodic": False,
                "include": []}

    def report(self, simulation, state) -> None:
        step = simulation.currentStep
        if self.start_step is None:
            self.start_step = step - self.check_every
        now = time.perf_counter()
        fraction = min(1.0, step / self.total) if self.total else 1.0
        if self.tty and now - self.last_draw < 0.5 and step < self.total:
            return
        if not self.tty and fraction * 10 < self.next_decile:
            return
        self.next_decile = int(fraction * 10) + 1
        self.last_draw = now
        rate = (step - self.start_step) / max(now - self.start_wall, 1e-9)
        eta = (self.total - step) / rate if rate > 0 else float("inf")
        bar = "#" * int(30 * fraction)
        line = (f"[{bar:<30}] t = {step * self.dt:.6g} / {self.total * self.dt:.6g} ({100 * fraction:5.1f} %) "
                f"{rate:,.0f} steps/s, ETA {_clock(eta)}")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and step >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    if not np.isfinite(seconds):
        return "--:--"
    seconds = int(seconds)
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"
