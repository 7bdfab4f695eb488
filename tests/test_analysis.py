"""Tests of openmm_shell.analysis against direct formulas and processes with known statistics."""

import math

import numpy as np
import pytest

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

TAU, DT, N_RUNS, N_SAMPLES = 6.0, 0.1, 20, 20_000
PHI = math.exp(-DT / TAU)  # AR(1) x_{t+1} = phi x_t + noise has C(k dt) = phi^k = exp(-k dt / TAU)
#: Std of one run's fitted tau for these AR(1) runs (default threshold), measured over 400 seeds.
PER_RUN_TAU_SD = 0.65


@pytest.fixture(scope="module")
def ar1_runs() -> np.ndarray:
    """N_RUNS independent stationary AR(1) series, (N_RUNS, N_SAMPLES), plus an offset of 3."""
    rng = np.random.default_rng(2024)
    noise = rng.standard_normal((N_RUNS, N_SAMPLES))
    x = np.empty_like(noise)
    x[:, 0] = noise[:, 0] / math.sqrt(1 - PHI**2)
    for t in range(1, N_SAMPLES):
        x[:, t] = PHI * x[:, t - 1] + noise[:, t]
    return x + 3.0


def direct_cross_correlation(a_i: np.ndarray, a_j: np.ndarray) -> np.ndarray:
    """O(n^2) Eq. (14): mean over the n - k pairs of (a_j(t+k) - m_j)(a_i(t) - m_i), / sqrt(v_i v_j)."""
    n, di, dj = len(a_i), a_i - a_i.mean(), a_j - a_j.mean()
    cov = np.array([np.mean(dj[k:] * di[: n - k]) for k in range(n)])
    return cov / math.sqrt(np.mean(di**2) * np.mean(dj**2))


@pytest.mark.parametrize("n", [2, 7, 64, 65, 1000])
def test_autocorrelation_matches_direct_sum(n):
    x = 5.0 + np.random.default_rng(n).standard_normal(n).cumsum()
    direct = direct_cross_correlation(x, x)
    np.testing.assert_allclose(autocorrelation(x), direct, rtol=0, atol=1e-10)
    np.testing.assert_allclose(autocorrelation(x, max_lag=n // 2), direct[: n // 2 + 1], rtol=0, atol=1e-10)
    assert autocorrelation(x)[0] == 1.0


@pytest.mark.parametrize("n", [2, 7, 64, 1000])
def test_cross_correlation_matches_direct_sum(n):
    rng = np.random.default_rng(n)
    a_i, a_j = rng.standard_normal(n).cumsum(), 2.0 - 0.5 * rng.standard_normal(n)
    np.testing.assert_allclose(cross_correlation(a_i, a_j), direct_cross_correlation(a_i, a_j), rtol=0, atol=1e-10)
    np.testing.assert_allclose(cross_correlation(a_i, a_j, max_lag=1),
                               direct_cross_correlation(a_i, a_j)[:2], rtol=0, atol=1e-10)
    np.testing.assert_allclose(cross_correlation(a_i, a_i), autocorrelation(a_i), rtol=0, atol=1e-12)


def test_cross_correlation_peaks_at_the_shift():
    a_i = np.random.default_rng(0).standard_normal(5000)
    a_j = np.roll(a_i, 37)  # a_j(t + 37) = a_i(t)
    c = cross_correlation(a_i, a_j, max_lag=100)
    assert np.argmax(c) == 37 and c[37] > 0.99
    assert np.max(np.abs(np.delete(c, 37))) < 0.08  # white noise: the other lags are ~1/sqrt(n)
    assert abs(cross_correlation(a_j, a_i, max_lag=100)[37]) < 0.08  # the shift is at negative lag there


def test_correlations_reject_bad_input():
    with pytest.raises(ValueError, match="max_lag"):
        autocorrelation(np.arange(10.0), max_lag=10)
    with pytest.raises(ValueError, match="length"):
        cross_correlation(np.arange(10.0), np.arange(11.0))
    with pytest.raises(ValueError, match="1-D"):
        autocorrelation(np.ones((3, 3)))


def test_pdf_integrates_to_one():
    x = np.random.default_rng(1).exponential(size=10_000)
    for bins, limits in [(100, None), (37, (0.5, 3.0)), (np.array([0.0, 0.1, 1.0, 5.0]), None)]:
        centers, density = pdf(x, bins, limits)
        edges = bins if isinstance(bins, np.ndarray) else np.linspace(*(limits or (x.min(), x.max())), bins + 1)
        np.testing.assert_allclose(centers, 0.5 * (edges[1:] + edges[:-1]), rtol=1e-12)
        assert np.sum(density * np.diff(edges)) == pytest.approx(1.0, abs=1e-12)


def test_pdf_of_gaussian_sample_matches_gaussian_density():
    n, edges = 400_000, np.linspace(-4.0, 4.0, 41)
    centers, density = pdf(np.random.default_rng(2).standard_normal(n), 40, (-4.0, 4.0))
    cdf = np.array([0.5 * (1 + math.erf(e / math.sqrt(2))) for e in edges])
    p = np.diff(cdf) / (cdf[-1] - cdf[0])  # bin probabilities given the sample lies in the range
    width = edges[1] - edges[0]
    z = (density - p / width) / (np.sqrt(p * (1 - p) / n) / width)
    assert np.max(np.abs(z)) < 4.5 and np.mean(z**2) < 2.0  # chi^2 / dof ~ 1 for the right density
    np.testing.assert_allclose(density[[19, 20]], 1 / math.sqrt(2 * math.pi), rtol=0.02)


def test_pooled_pdf_stderr_matches_binomial_scatter():
    rng = np.random.default_rng(3)
    runs, n = 20, 20_000
    centers, density, stderr = pooled_pdf([rng.standard_normal(n) for _ in range(runs)], 20, (-3.0, 3.0))
    edges = np.linspace(-3.0, 3.0, 21)
    cdf = np.array([0.5 * (1 + math.erf(e / math.sqrt(2))) for e in edges])
    p, width = np.diff(cdf) / (cdf[-1] - cdf[0]), edges[1] - edges[0]
    expected_stderr = np.sqrt(p * (1 - p) / n) / width / math.sqrt(runs)
    assert np.mean(stderr / expected_stderr) == pytest.approx(1.0, abs=0.15)
    assert np.max(np.abs(density - p / width) / expected_stderr) < 4.5
    np.testing.assert_allclose(centers, 0.5 * (edges[1:] + edges[:-1]), rtol=1e-12)


def test_pooled_autocorrelation_is_mean_and_stderr_over_runs(ar1_runs):
    mean, stderr = pooled_autocorrelation(ar1_runs, max_lag=120)
    each = np.array([autocorrelation(x, 120) for x in ar1_runs])
    np.testing.assert_allclose(mean, each.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(stderr, each.std(axis=0, ddof=1) / math.sqrt(N_RUNS), rtol=1e-12)
    lags = np.array([10, 30, 60, 120])
    assert np.all(np.abs(mean[lags] - PHI**lags) < 4 * stderr[lags])
    assert np.all(stderr[lags] < 0.05) and np.all(stderr[lags] > 0.002)


def test_fit_recovers_exact_exponential():
    lags = 0.05 * np.arange(400)
    fit = fit_decay_time(lags, 0.8 * np.exp(-lags / 2.5), threshold=0.2)
    assert fit.tau == pytest.approx(2.5, rel=1e-10) and fit.amplitude == pytest.approx(0.8, rel=1e-10)
    assert fit.stderr < 1e-8


def test_fit_window_and_threshold_select_the_lags():
    lags = 0.1 * np.arange(200)
    slow = np.where(lags < 1.0, np.exp(-lags / 0.3), np.exp(-1.0 / 0.3) * np.exp(-(lags - 1.0) / 5.0) * 20)
    assert fit_decay_time(lags, slow, window=(1.0, 8.0), threshold=0.0).tau == pytest.approx(5.0, rel=1e-10)
    tail = np.where(lags < 3.0, np.exp(-lags / 2.0), 0.05)  # the flat tail lies below the threshold
    assert fit_decay_time(lags, tail, threshold=0.1).tau == pytest.approx(2.0, rel=1e-10)
    with pytest.raises(ValueError, match="need 3"):
        fit_decay_time(lags, np.exp(-lags / 0.05))
    with pytest.raises(ValueError, match="decay"):
        fit_decay_time(lags, 0.5 + 0.001 * lags)


def test_fit_stderr_matches_scatter_for_independent_noise():
    rng = np.random.default_rng(4)
    lags = 0.1 * np.arange(40)
    fits = [fit_decay_time(lags, np.exp(-lags / 4.0) + 0.005 * rng.standard_normal(lags.size), threshold=0.1)
            for _ in range(400)]
    taus, stderrs = np.array([f.tau for f in fits]), np.array([f.stderr for f in fits])
    assert np.mean(taus) == pytest.approx(4.0, abs=3 * taus.std() / 20)
    assert np.mean(stderrs) / taus.std(ddof=1) == pytest.approx(1.0, abs=0.15)


def test_decay_time_of_ar1_over_independent_runs(ar1_runs):
    pooled, taus = decay_time_with_error(list(ar1_runs), DT, max_lag=300)
    assert isinstance(pooled, DecayFit) and taus.shape == (N_RUNS,)
    assert pooled.tau == pytest.approx(np.mean(taus), rel=1e-12)
    assert pooled.stderr == pytest.approx(np.std(taus, ddof=1) / math.sqrt(N_RUNS), rel=1e-12)
    assert abs(pooled.tau - TAU) < 3 * pooled.stderr
    assert 0.6 < pooled.stderr / (PER_RUN_TAU_SD / math.sqrt(N_RUNS)) < 1.5
    with pytest.raises(ValueError, match="2 independent runs"):
        decay_time_with_error(list(ar1_runs[:1]), DT)


def test_normalised_and_neighbor_average():
    lengths = np.array([[2.0, 4.0, 6.0, 8.0], [1.0, 3.0, 6.0, 4.0]])
    bar_l = normalised(lengths, np.array([2.0, 4.0, 6.0, 8.0]))
    np.testing.assert_allclose(bar_l, [[1.0, 1.0, 1.0, 1.0], [0.5, 0.75, 1.0, 0.5]])
    np.testing.assert_allclose(neighbor_average(bar_l, [1, 3]), [1.0, 0.625])
    np.testing.assert_allclose(neighbor_average(bar_l, np.array([0, 1, 2])), [1.0, 0.75])
    assert neighbor_average(bar_l[1], [0, 2]) == pytest.approx(0.75)
    with pytest.raises(ValueError, match="empty"):
        neighbor_average(bar_l, [])


def test_simultaneous_excitations_hand_example():
    onsets = np.array([3.0, 0.0, 0.5])  # active on [0, 1), [0.5, 1.5), [3, 4)
    times = np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 3.5, 4.0])
    expected = [1, 1, 2, 2, 1, 1, 0, 0, 1, 1, 0]
    np.testing.assert_array_equal(simultaneous_excitations(onsets, 1.0, times), expected)
    per_event = simultaneous_excitations(onsets, np.array([0.25, 2.0, 1.0]), times)  # [3, 3.25), [0, 2), [0.5, 1.5)
    np.testing.assert_array_equal(per_event, [1, 1, 2, 2, 2, 2, 1, 0, 1, 0, 0])
    values, probabilities = count_distribution(expected)
    np.testing.assert_array_equal(values, [0, 1, 2])
    np.testing.assert_allclose(probabilities, [3 / 11, 6 / 11, 2 / 11])


def test_uniform_interval_schedule_has_one_active_excitation_on_average():
    """Intervals uniform on [0, 2] (rate 1), lifetime 1: mean count = rate * lifetime = 1 (Fig. S5).

    No excitation is active when the forward recurrence time exceeds 1: P(0) = int_1^2 (1 - x/2) dx = 1/4.
    """
    onsets = np.cumsum(np.random.default_rng(5).uniform(0.0, 2.0, 200_000))
    times = np.arange(onsets[0] + 10.0, onsets[-1] - 10.0, 0.37)
    counts = simultaneous_excitations(onsets, 1.0, times)
    assert np.mean(counts) == pytest.approx(1.0, rel=0.05)
    values, probabilities = count_distribution(counts)
    assert probabilities.sum() == pytest.approx(1.0) and np.sum(values * probabilities) == pytest.approx(counts.mean())
    assert probabilities[0] == pytest.approx(0.25, abs=0.01)
    assert values[np.argmax(probabilities)] == 1
