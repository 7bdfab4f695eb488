"""Single-excitation measurements (Figs. 2, S3, S4): the response of the excited spring and of
the total area to one excitation at t = 0 (:func:`excitation_response`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from openmm_shell import analysis
from openmm_shell.analysis.figures.cache import RunData


@dataclass(frozen=True)
class Response:
    """The response to one excitation at t = 0 (lengths and areas normalised by the steady state).

    Attributes
    ----------
    spring : int
        The excited spring.
    l_min, t_min : float
        Minimum of its bar-l and when (time units).
    l_shoulder : float
        bar-l at t = 1.
    shoulder : bool
        Whether bar-l levels off before t = 1: its mean slope over [0.8, 1] is below a quarter of
        its steepest recoil between t_min and 1.
    t_90 : float
        First time after t_min with bar-l > 0.9 (nan if never).
    area_depth, t_area_min : float
        Depth 1 - min bar-A of the total area's dip and when.
    t_area_90 : float
        First time after t_area_min at which the area has recovered 90 % of its dip (nan if never).
    tau_area : float
        Decay time of the area's recovery, 1 - bar-A ~ exp(-(t - t_area_min) / tau_area), fitted
        down to 10 % of the dip (:func:`~openmm_shell.analysis.fit_decay_time`; nan if too short).
    """

    spring: int
    l_min: float
    t_min: float
    l_shoulder: float
    shoulder: bool
    t_90: float
    area_depth: float
    t_area_min: float
    t_area_90: float
    tau_area: float


def _first_time(t: np.ndarray, condition: np.ndarray) -> float:
    hits = np.flatnonzero(condition)
    return float(t[hits[0]]) if hits.size else float("nan")


def excitation_response(run: RunData) -> Response:
    """Measure :class:`Response` on a single-excitation run that logged the excited spring."""
    t, spring = run.time, int(run.onsets[1][0])
    lbar = run.bar(f"l_{spring}")
    i = int(np.argmin(lbar))
    recoil = np.gradient(lbar, t)[(t >= t[i]) & (t <= 1.0)].max(initial=0.0)
    late = (np.interp(1.0, t, lbar) - np.interp(0.8, t, lbar)) / 0.2
    dip = 1 - run.bar("area")
    j = int(np.argmax(dip))
    try:
        tau = analysis.fit_decay_time(t[j:] - t[j], dip[j:] / dip[j], threshold=0.1).tau
    except ValueError:
        tau = float("nan")
    return Response(spring, float(lbar[i]), float(t[i]), float(np.interp(1.0, t, lbar)), bool(late < 0.25 * recoil),
                    _first_time(t, (t > t[i]) & (lbar > 0.9)), float(dip[j]), float(t[j]),
                    _first_time(t, (t > t[j]) & (dip < 0.1 * dip[j])), float(tau))


