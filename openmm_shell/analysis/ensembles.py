"""Statistics pooled over the replicas of an ensemble run's ``area.csv``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from openmm_shell.analysis.statistics import DecayFit, decay_time_with_error
from openmm_shell.run.directory import load_run


# --- pooled statistics -----------------------------------------------------------------------
def ensemble_series(run_dir: str | Path, column: str = "area", discard: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """One column of a run's ``area.csv`` as a series per replica
    (:meth:`~openmm_shell.run.directory.RunDirectory.column` of :func:`~openmm_shell.run.directory.load_run`).

    Parameters
    ----------
    run_dir : path
        Directory of a run (:class:`~openmm_shell.run.runner.Run`), with replicas or one shell.
    column : str
        ``area``, ``pressure``, ``n_excited``, ``a_<i>`` or ``l_<j>``.
    discard : float
        Rows at times < ``discard`` are dropped (time after t = 0 to let excitations and feedback
        reach their steady regime; the equilibration before t = 0 is never logged).

    Returns
    -------
    times : (S,) float64 array, time units
    values : (R, S) float64 array, unit of the column (read-only)
    """
    run = load_run(run_dir).since(discard)
    return run.times, run.column(column)


def pooled_decay_time(run_dir: str | Path, column: str = "area", discard: float = 0.0, max_lag: int | None = None,
                      window: tuple[float, float] | None = None,
                      threshold: float = np.exp(-1.0)) -> tuple[DecayFit, np.ndarray]:
    """Decay time of a column's auto-correlation (Eq. 11 for the area) pooled over the
    replicas: :func:`~openmm_shell.analysis.decay_time_with_error` of :func:`ensemble_series`.

    Each replica's series must be much longer than the decay time: the estimator subtracts each
    series' own mean, which biases C(tau) low by a fraction of order tau_c / duration.

    Returns
    -------
    pooled : DecayFit
        Mean tau_c over replicas and its standard error, time units.
    taus : (R,) float64 array
        Each replica's tau_c.
    """
    times, values = ensemble_series(run_dir, column, discard)
    if len(times) < 2:
        raise ValueError(f"discard = {discard!r} leaves {len(times)} logged times; need at least 2")
    return decay_time_with_error(list(values), float(times[1] - times[0]), max_lag, window, threshold)


