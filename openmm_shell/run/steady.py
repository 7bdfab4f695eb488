"""Did the area settle before t = 0? The steady-state check of an equilibration.

The equilibration relaxes one shell at constant p0 from its ground state (no excitations): the area
approaches the steady area A_s with a relaxation time of a few time units (Fig. S2: relaxed after
40-50). The check compares the area at the end of the equilibration with the area one
:data:`WINDOW` earlier (half the equilibration when that is shorter): a relative change above
:data:`TOLERANCE` means the run's statistics start from a shell that was still swelling, and its
``steady_area`` (and A0, when the scene leaves it to the run) is not the steady area.
"""

from __future__ import annotations

import warnings
from typing import Any

#: The largest relative change of the area over the last window of a settled equilibration.
TOLERANCE = 1e-3
#: The window, in time units: several relaxation times of the area at the paper's parameters.
WINDOW = 10.0


def check_window(equilibrate: float) -> float:
    """The window of the check for an equilibration of ``equilibrate`` time units."""
    return min(WINDOW, equilibrate / 2)


def steady_state(samples: list[tuple[float, float]], equilibrate: float) -> dict[str, Any]:
    """The check's record for summary.json from ``(time, area)`` samples of the equilibration.

    Parameters
    ----------
    samples : list of (float, float)
        (time in time units, total area in length^2), in time order, the last one at ``equilibrate``
        and one at ``equilibrate - check_window(equilibrate)``.
    equilibrate : float
        The equilibration's length (``run.equilibrate``), time units.

    Returns
    -------
    dict
        ``settled`` (bool, or None without an equilibration), ``relative_change`` (float or None:
        ``abs(A(end) - A(end - window)) / A(end)``), ``window`` (time units) and ``tolerance``.
    """
    window = check_window(equilibrate)
    record = {"settled": None, "relative_change": None, "window": window, "tolerance": TOLERANCE}
    if equilibrate <= 0 or len(samples) < 2:
        return record
    end_time, end_area = samples[-1]
    before = min(samples[:-1], key=lambda s: abs(s[0] - (end_time - window)))[1]
    change = abs(end_area - before) / abs(end_area)
    return {**record, "settled": bool(change <= TOLERANCE), "relative_change": float(change)}


class SteadyStateWarning(UserWarning):
    """The equilibration ended before the area settled (the command line prints it as one line)."""


def warn_if_unsettled(record: dict[str, Any], equilibrate: float) -> None:
    """A :class:`SteadyStateWarning` when the check found the area still changing."""
    if record["settled"] is False:
        warnings.warn(SteadyStateWarning(
            f"the area had not settled when the equilibration ended (run.equilibrate = {equilibrate:g}): it changed "
            f"by {record['relative_change']:.2%} over its last {record['window']:g} time units (settled: <= "
            f"{TOLERANCE:.1%}); steady_area and A0 are not the steady area: raise run.equilibrate"), stacklevel=2)
