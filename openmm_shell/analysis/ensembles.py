"""Statistics pooled over the replicas of an ensemble run's ``area.csv``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from openmm_shell.analysis.statistics import DecayFit, decay_time_with_error


# --- pooled statistics -----------------------------------------------------------------------
def ensemble_series(run_dir: str | Path, column: str = "area", discard: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """One column of an ensemble run's ``area.csv`` as a series per replica.

    Parameters
    ----------
    run_dir : path
        Directory of a run with replicas (:class:`~openmm_shell.run.runner.Run`).
    column : str
        ``area``, ``pressure``, ``n_excited``, ``a_<i>`` or ``l_<j>``.
    discard : float
        Rows at times < ``discard`` are dropped (time after t = 0 to let excitations and feedback
        reach their steady regime; the equilibration before t = 0 is never logged).

    Returns
    -------
    times : (S,) float64 array, time units
    values : (R, S) float64 array, unit of the column
    """
    path = Path(run_dir) / "area.csv"
    with open(path) as handle:
        header = handle.readline().strip().split(",")
    if column not in header:
        raise ValueError(f"column {column!r} not in {path} (columns: {', '.join(header)})")
    table = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(0, 1, header.index(column)), ndmin=2)
    replicas = int(table[:, 1].max()) + 1
    rows = len(table) // replicas * replicas  # a failed run may end inside a block of rows
    table = table[:rows].reshape(-1, replicas, 3)
    keep = table[:, 0, 0] >= discard
    return table[keep, 0, 0], table[keep, :, 2].T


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


