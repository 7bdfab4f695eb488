"""Statistics of the shell's fluctuations (the paper's Results section).

Normalised observables (bar-A = A/A_s, bar-a = a/a_s, bar-l = l/l_s), their probability
density functions, the auto-correlation C_AA of Eq. (11), the cross-correlation C_ij of
Eq. (14), exponential decay times of correlations, nn/nnn spring averages (Fig. 2c) and the
distribution of simultaneous excitations (Fig. S5). Error bars come from independent runs
(seeds): a time series' own samples are correlated, independent runs are not.

Correlation estimator (used by every correlation function here): for a series of n samples
with time mean m and variance v = (1/n) sum_t (x(t) - m)^2, the covariance at lag k is averaged
over the n - k available pairs, cov(k) = 1/(n - k) sum_{t=0}^{n-1-k} (x(t + k) - m)(y(t) - m_y),
and divided by sqrt(v_x v_y). Lags are in samples; multiply by the sampling interval for time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from openmm_shell.model.windows import simultaneous_excitations

__all__ = ["simultaneous_excitations"]  # counted from schedules by the windows; re-exported for analysis


@dataclass(frozen=True)
class DecayFit:
    """An exponential decay time C(tau) ~ amplitude exp(-tau / tau_c).

    Attributes
    ----------
    tau : float
        Decay time tau_c, time units.
    stderr : float
        Its standard error, time units.
    amplitude : float
        Prefactor of the exponential (dimensionless; nan where not fitted, as for a pooled mean).
    """

    tau: float
    stderr: float
    amplitude: float = np.nan


def normalised(series: np.ndarray, steady_value: float | np.ndarray) -> np.ndarray:
    """Observable over its steady-state value without excitations: bar-A = A/A_s, bar-l = l/l_s.

    Parameters
    ----------
    series : (...,) array
        Time series of an observable, e.g. (n_times,) total areas or (n_times, M) spring lengths.
    steady_value : float or array broadcastable to ``series``
        Steady-state value(s), same unit as ``series``, e.g. (M,) steady lengths l_s.

    Returns
    -------
    (...,) float64 array, dimensionless.
    """
    return np.asarray(series, dtype=np.float64) / np.asarray(steady_value, dtype=np.float64)


def pdf(series: np.ndarray, bins: int | np.ndarray = 100,
        range: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Probability density function of the values of a series, as a normalised histogram.

    All samples (over time and, for an array, over the network) form one statistical ensemble,
    as for the PDFs of bar-A (Fig. 3b) and bar-a (Fig. S6).

    Parameters
    ----------
    series : array of any shape
        Samples, flattened.
    bins : int or (B + 1,) array
        Number of equal-width bins, or bin edges (as :func:`numpy.histogram`).
    range : (float, float), optional
        Lower and upper edge of the bins. Default: the samples' minimum and maximum.

    Returns
    -------
    centers : (B,) float64 array
        Bin centres, unit of ``series``.
    density : (B,) float64 array
        Probability density, 1/unit of ``series``; sum(density * bin widths) = 1 over the
        samples inside ``range``.
    """
    density, edges = np.histogram(np.ravel(series), bins=bins, range=range, density=True)
    return 0.5 * (edges[:-1] + edges[1:]), density


def pooled_pdf(series_list: Sequence[np.ndarray], bins: int | np.ndarray = 100,
               range: tuple[float, float] | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """PDF averaged over independent runs, with the standard error of each bin.

    Parameters
    ----------
    series_list : sequence of R >= 2 arrays
        One series per independent run (seed).
    bins : int or (B + 1,) array
        As in :func:`pdf`; the same bins are used for every run.
    range : (float, float), optional
        Bin range. Default: minimum and maximum over all runs.

    Returns
    -------
    centers : (B,) float64 array
        Bin centres, unit of the series.
    density : (B,) float64 array
        Mean over runs of the runs' densities, 1/unit of the series.
    stderr : (B,) float64 array
        Standard error of that mean, std across runs (ddof=1) / sqrt(R).
    """
    if range is None:
        range = (min(np.min(s) for s in series_list), max(np.max(s) for s in series_list))
    centers, densities = zip(*(pdf(s, bins, range) for s in series_list), strict=True)
    return centers[0], *_mean_and_stderr(np.array(densities))


def autocorrelation(series: np.ndarray, max_lag: int | None = None) -> np.ndarray:
    """Normalised auto-correlation function C_AA(tau) of Eq. (11), by FFT in O(n log n).

    C(k) = [1/(n - k) sum_{t=0}^{n-1-k} (x(t + k) - m)(x(t) - m)] / v with m the time mean and
    v = (1/n) sum_t (x(t) - m)^2 the (biased) variance, so that C(0) = 1.

    Parameters
    ----------
    series : (n,) array
        Evenly sampled time series, n >= 2.
    max_lag : int, optional
        Largest lag k in samples, 0 <= max_lag <= n - 1. Default n - 1 (the last lags average few
        pairs and are noisy).

    Returns
    -------
    (max_lag + 1,) float64 array, dimensionless: C at lags 0, 1, ..., max_lag samples.

    Examples
    --------
    >>> autocorrelation(np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0]), max_lag=2).round(12).tolist()
    [1.0, -1.0, 1.0]
    """
    x = _as_series(series)
    cov = _lag_covariance(x, x, _check_lag(x.size, max_lag))
    return cov / cov[0]


def cross_correlation(a_i: np.ndarray, a_j: np.ndarray, max_lag: int | None = None) -> np.ndarray:
    """Normalised cross-correlation C_ij(tau) of Eq. (14), by FFT in O(n log n).

    C_ij(k) = [1/(n - k) sum_{t=0}^{n-1-k} (a_j(t + k) - m_j)(a_i(t) - m_i)] / sqrt(v_i v_j),
    with time means m and (biased) variances v as in :func:`autocorrelation`. Only k >= 0 is
    returned; negative lags are C_ij(-k) = C_ji(k), i.e. ``cross_correlation(a_j, a_i)``.

    Parameters
    ----------
    a_i, a_j : (n,) arrays
        Simultaneous, evenly sampled series (e.g. triangle areas bar-a_0 and bar-a_j), n >= 2.
    max_lag : int, optional
        Largest lag k in samples, 0 <= max_lag <= n - 1. Default n - 1.

    Returns
    -------
    (max_lag + 1,) float64 array, dimensionless: C_ij at lags 0, 1, ..., max_lag samples.
    """
    x, y = _as_series(a_i), _as_series(a_j)
    if x.size != y.size:
        raise ValueError(f"series differ in length: {x.size} and {y.size}")
    return _lag_covariance(y, x, _check_lag(x.size, max_lag)) / np.sqrt(x.var() * y.var())


def pooled_autocorrelation(series_list: Sequence[np.ndarray], max_lag: int) -> tuple[np.ndarray, np.ndarray]:
    """Auto-correlation averaged over independent runs, with the standard error of each lag.

    Parameters
    ----------
    series_list : sequence of R >= 2 (n_r,) arrays
        One series per independent run (seed), each longer than ``max_lag``.
    max_lag : int
        Largest lag in samples.

    Returns
    -------
    mean : (max_lag + 1,) float64 array
        Mean over runs of :func:`autocorrelation`, dimensionless.
    stderr : (max_lag + 1,) float64 array
        Standard error of that mean, std across runs (ddof=1) / sqrt(R).
    """
    return _mean_and_stderr(np.array([autocorrelation(s, max_lag) for s in series_list]))


def fit_decay_time(lags: np.ndarray, correlation: np.ndarray, window: tuple[float, float] | None = None,
                   threshold: float = np.exp(-1.0)) -> DecayFit:
    """Fit C(tau) = B exp(-tau / tau_c) by weighted linear least squares on log C.

    The fit uses the lags inside ``window`` from its start up to (excluding) the first lag where
    C <= ``threshold``, where the noise of C starts to dominate. ln C = ln B - tau / tau_c is
    fitted with weights C^2 (constant noise on C gives noise 1/C on ln C); the free amplitude B
    absorbs fast initial drops (e.g. uncorrelated noise makes C jump below 1 after lag 0). The
    standard error is the fit's, with the noise scale estimated from the residuals; it assumes
    independent residuals, whereas an estimated correlation function has strongly correlated
    neighbouring lags, so for a single estimated C it understates the uncertainty (about 40-fold
    for the AR(1) series of the tests: 0.02 against a scatter of 0.7 over seeds at tau_c = 6). Use
    :func:`decay_time_with_error` over independent runs for an honest error bar.

    Parameters
    ----------
    lags : (L,) array
        Increasing lags, time units.
    correlation : (L,) array
        Correlation at those lags, dimensionless (e.g. from :func:`autocorrelation`).
    window : (float, float), optional
        Closed interval of lags to fit, time units. Default: all lags.
    threshold : float
        The fit stops before the first lag at which C <= threshold (> 0). Default e^-1 (a window of
        about one decay time; deeper windows add lags whose estimates are noisier).

    Returns
    -------
    DecayFit
        tau_c and its standard error (time units) and the amplitude B.

    Raises
    ------
    ValueError
        If fewer than 3 lags are fitted or C does not decay over them.

    Examples
    --------
    >>> lags = 0.1 * np.arange(100)
    >>> fit = fit_decay_time(lags, 0.9 * np.exp(-lags / 6.0))
    >>> round(fit.tau, 9), round(fit.amplitude, 9)
    (6.0, 0.9)
    """
    lags, c = np.asarray(lags, dtype=np.float64), np.asarray(correlation, dtype=np.float64)
    lo, hi = (-np.inf, np.inf) if window is None else window
    fitted = np.flatnonzero((lags >= lo) & (lags <= hi))
    below = np.flatnonzero(c[fitted] <= threshold)
    fitted = fitted[: below[0]] if below.size else fitted
    if fitted.size < 3:
        raise ValueError(f"{fitted.size} lags in the fit window above the threshold {threshold:g}; need 3")
    w = c[fitted]  # square roots of the weights C^2
    design = np.column_stack([np.ones(fitted.size), lags[fitted]]) * w[:, None]
    (log_b, slope), *_ = np.linalg.lstsq(design, np.log(c[fitted]) * w, rcond=None)
    if slope >= 0:
        raise ValueError("the correlation does not decay over the fit window")
    residuals = np.log(c[fitted]) * w - design @ (log_b, slope)
    covariance = residuals @ residuals / (fitted.size - 2) * np.linalg.inv(design.T @ design)
    return DecayFit(tau=float(-1.0 / slope), stderr=float(np.sqrt(covariance[1, 1])) / slope**2,
                    amplitude=float(np.exp(log_b)))


def decay_time_with_error(series_list: Sequence[np.ndarray], dt: float, max_lag: int | None = None,
                          window: tuple[float, float] | None = None,
                          threshold: float = np.exp(-1.0)) -> tuple[DecayFit, np.ndarray]:
    """Decay time of the auto-correlation over independent runs, with its standard error.

    Each run's :func:`autocorrelation` is fitted by :func:`fit_decay_time`; the result is the mean
    of the runs' tau_c, with standard error std across runs (ddof=1) / sqrt(R).

    Parameters
    ----------
    series_list : sequence of R >= 2 (n_r,) arrays
        One evenly sampled series per independent run (seed).
    dt : float
        Sampling interval, time units.
    max_lag : int, optional
        Largest lag computed, in samples. Default: each run's n_r - 1.
    window, threshold
        As in :func:`fit_decay_time` (``window`` in time units).

    Returns
    -------
    pooled : DecayFit
        Mean tau_c and its standard error across runs, time units (amplitude nan).
    taus : (R,) float64 array
        Each run's tau_c, time units.
    """
    taus = []
    for series in series_list:
        c = autocorrelation(series, max_lag)
        taus.append(fit_decay_time(dt * np.arange(c.size), c, window, threshold).tau)
    mean, stderr = _mean_and_stderr(np.array(taus))
    return DecayFit(tau=float(mean), stderr=float(stderr)), np.array(taus)


def neighbor_average(lengths: np.ndarray, springs_subset: np.ndarray) -> np.ndarray:
    """Average of normalised spring lengths over a set of springs, e.g. <bar-l>_nn (Fig. 2c).

    Parameters
    ----------
    lengths : (n_times, M) or (M,) array
        Normalised spring lengths bar-l = l/l_s (see :func:`normalised`), dimensionless.
    springs_subset : (S,) int array
        Spring indices, e.g. ``ShellNetwork.spring_neighbors(s)`` (nn) or
        ``ShellNetwork.spring_next_neighbors(s)`` (nnn); S >= 1.

    Returns
    -------
    (n_times,) float64 array (a float for (M,) input): mean over the subset at each time.
    """
    subset = np.asarray(springs_subset, dtype=np.int64)
    if subset.size == 0:
        raise ValueError("empty set of springs")
    return np.asarray(lengths, dtype=np.float64)[..., subset].mean(axis=-1)


def count_distribution(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Probability distribution of non-negative integer counts (Fig. S5).

    Parameters
    ----------
    counts : array of non-negative ints
        E.g. :func:`simultaneous_excitations` at evenly spaced times.

    Returns
    -------
    values : (max + 1,) int64 array
        0, 1, ..., max(counts).
    probabilities : (max + 1,) float64 array
        Fraction of the counts equal to each value (sums to 1; zero for unseen values).
    """
    frequency = np.bincount(np.ravel(counts).astype(np.int64))
    return np.arange(frequency.size), frequency / frequency.sum()


def _as_series(series: np.ndarray) -> np.ndarray:
    x = np.asarray(series, dtype=np.float64)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"need a 1-D series of at least 2 samples, got shape {x.shape}")
    return x


def _check_lag(n: int, max_lag: int | None) -> int:
    max_lag = n - 1 if max_lag is None else int(max_lag)
    if not 0 <= max_lag < n:
        raise ValueError(f"max_lag must be in [0, {n - 1}], got {max_lag}")
    return max_lag


def _lag_covariance(x: np.ndarray, y: np.ndarray, max_lag: int) -> np.ndarray:
    """1/(n - k) sum_t (x(t + k) - m_x)(y(t) - m_y) for k = 0..max_lag, via zero-padded FFTs."""
    n = x.size
    size = _fast_length(n + max_lag)  # padding to >= n + max_lag leaves no circular wrap-around
    fx = np.fft.rfft(x - x.mean(), size)
    fy = fx if y is x else np.fft.rfft(y - y.mean(), size)
    return np.fft.irfft(fx * fy.conj(), size)[: max_lag + 1] / np.arange(n, n - max_lag - 1, -1)


def _fast_length(m: int) -> int:
    """Smallest 2^a 3^b 5^c >= m: FFT sizes pocketfft handles fast (powers of two alone can be 4x slower)."""
    best = 1 << (m - 1).bit_length()
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            best = min(best, p35 << (-(-m // p35) - 1).bit_length())  # smallest p35 2^a >= m
            p35 *= 3
        p5 *= 5
    return best


def _mean_and_stderr(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over axis 0 of R >= 2 independent samples and its standard error std(ddof=1) / sqrt(R)."""
    if len(samples) < 2:
        raise ValueError(f"need at least 2 independent runs, got {len(samples)}")
    return samples.mean(axis=0), samples.std(axis=0, ddof=1) / np.sqrt(len(samples))
