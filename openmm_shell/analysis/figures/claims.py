"""Estimates over independent seeds (:class:`Estimate`), the paper's claims checked against them
(:class:`Claim`) and the record of one figure script (:class:`FigureResult`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from openmm_shell.analysis.figures.cache import RunData


def pm(mean: float, stderr: float) -> str:
    """``mean ± stderr`` rounded to two significant digits of the error (``mean`` alone when the
    error is zero or unknown)."""
    if not np.isfinite(mean):
        return "n/a"
    if not np.isfinite(stderr) or stderr <= 1e-9 * abs(mean):
        return f"{mean:.5g}"
    digits = max(0, 1 - int(np.floor(np.log10(stderr))))
    return f"{mean:.{digits}f} ± {stderr:.{digits}f}"


@dataclass(frozen=True)
class Estimate:
    """A quantity measured once per independent run (seed): mean and standard error."""

    values: tuple[float, ...]

    @property
    def mean(self) -> float:
        """Mean of the per-run values."""
        return float(np.mean(self.values))

    @property
    def stderr(self) -> float:
        """std over runs (ddof=1) / sqrt(R); nan for one run."""
        n = len(self.values)
        return float(np.std(self.values, ddof=1) / np.sqrt(n)) if n > 1 else float("nan")

    def __str__(self) -> str:
        n = len(self.values)
        return pm(self.mean, self.stderr) + (f" ({n} runs)" if n > 1 else "")

    def clearly(self, sign: int) -> bool:
        """True when every run has the ``sign`` (+1/-1) and the mean is 2 standard errors from 0."""
        v = sign * np.asarray(self.values)
        return bool(np.all(v > 0) and (len(v) < 2 or v.mean() > 2 * self.stderr))


def estimate(values: Sequence[float]) -> Estimate:
    """An :class:`Estimate` from one value per run."""
    return Estimate(tuple(float(v) for v in values))


@dataclass(frozen=True)
class Claim:
    """One number or statement of the paper checked against this package's runs."""

    claim: str
    paper: str
    ours: str
    holds: bool
    why: str


@dataclass
class FigureResult:
    """What one figure script produced: files, claims, notes, the runs it used, its wall time."""

    name: str
    title: str
    files: list[Path] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    runs: list[RunData] = field(default_factory=list)
    seconds: float = 0.0
    error: str | None = None


