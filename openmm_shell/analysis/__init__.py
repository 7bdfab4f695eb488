"""Analysis: statistics of the logged series (Eqs. 11, 14), pooled ensemble statistics, figures.

``from openmm_shell import analysis`` gives the statistics functions (``analysis.pdf``,
``analysis.autocorrelation``, ...) of :mod:`openmm_shell.analysis.statistics`.
"""

from openmm_shell.analysis.statistics import (
    DecayFit,
    autocorrelation,
    count_distribution,
    cross_correlation,
    decay_time_with_error,
    fit_decay_time,
    neighbor_average,
    normalised,
    pdf,
    pooled_autocorrelation,
    pooled_pdf,
    simultaneous_excitations,
)

__all__ = ["DecayFit", "autocorrelation", "count_distribution", "cross_correlation", "decay_time_with_error",
           "fit_decay_time", "neighbor_average", "normalised", "pdf", "pooled_autocorrelation", "pooled_pdf",
           "simultaneous_excitations"]
