"""Figures that compare variants: single excitations side by side (Figs. S3, S4) and the
total-area statistics of ensembles (Figs. 3, 4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from openmm_shell import analysis
from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures.claims import Estimate, estimate
from openmm_shell.analysis.figures.context import FigureContext
from openmm_shell.analysis.figures.responses import Response, excitation_response


def compare_single_excitations(ctx: FigureContext, name: str,
                               variants: dict[str, tuple[str, ...]]) -> dict[str, list[Response]]:
    """Figs. S3 and S4: (a) bar-l of the excited spring and (b) bar-A after a single excitation, for
    ``variants`` (label -> scene name and overrides), drawn for the first spring class; writes
    ``<name>.png`` and ``<name>.csv`` and returns each variant's responses, one per spring class."""
    runs = {label: ctx.single(*spec) for label, spec in variants.items()}
    responses = {label: [excitation_response(r) for r in rs] for label, rs in runs.items()}
    fig, axes = plotting.new_figure(2, 1, width=3.2, height=2.5)
    t = next(iter(runs.values()))[0].time
    columns = {"time": t}
    for k, ((label, rs), color) in enumerate(zip(runs.items(), plotting.COLORS, strict=False)):
        spring = responses[label][0].spring
        columns[f"lbar_{k}"], columns[f"Abar_{k}"] = rs[0].bar(f"l_{spring}"), rs[0].bar("area")
        axes[0].plot(t, columns[f"lbar_{k}"], color=color, label=label)
        axes[1].plot(t, columns[f"Abar_{k}"], color=color, label=label)
    axes[0].set_xlim(0, min(6.0, t[-1]))
    for ax, y, panel in zip(axes, ("lbar", "Abar"), "ab", strict=True):
        plotting.label(ax, "t", y, panel)
        ax.legend()
    ctx.save(fig, name)
    ctx.csv(name, **columns)
    ctx.note(f"Columns of {name}.csv: " + ", ".join(f"{k} = {label}" for k, label in enumerate(variants)) + ".")
    return responses




# --- total-area statistics of ensembles (Figs. 3, 4) ---------------------------------------------
def skewness(x: np.ndarray) -> float:
    """Sample skewness <(x - m)^3> / <(x - m)^2>^(3/2) of a (n,) series: > 0 for a tail toward high values."""
    d = np.asarray(x, dtype=np.float64) - np.mean(x)
    return float(np.mean(d**3) / np.mean(d**2) ** 1.5)


@dataclass(frozen=True)
class AreaStatistics:
    """bar-A of one ensemble scene after its burn-in, with per-seed statistics.

    Attributes
    ----------
    series : list of (n_r,) float64 arrays, one per seed, sampled every ``dt`` time units
    max_lag : int, largest lag of the correlations, samples
    mean, std, skewness : Estimate of the time mean, standard deviation and skewness of bar-A
    tau : Estimate of the decay time of C_AA (Eq. 11), time units (nan where it does not decay)
    long_lag_rms : Estimate of the RMS of C_AA over the second half of the lags (oscillation
        that does not decay)
    """

    series: list[np.ndarray]
    dt: float
    max_lag: int
    mean: Estimate
    std: Estimate
    skewness: Estimate
    tau: Estimate
    long_lag_rms: Estimate


def area_statistics(ctx: FigureContext, scene: str, max_lag: int) -> AreaStatistics:
    """:class:`AreaStatistics` of an ensemble scene, correlations up to ``max_lag`` samples."""
    runs = ctx.ensemble(scene)
    series = [r.bar("area")[r.after(ctx.burn_in(scene))] for r in runs]
    dt = runs[0].scene.output.interval
    try:
        taus = analysis.decay_time_with_error(series, dt, max_lag)[1]
    except ValueError:  # too short to decay (smoke runs)
        taus = [float("nan")] * len(series)
    rms = [np.sqrt(np.mean(analysis.autocorrelation(x, max_lag)[max_lag // 2:] ** 2)) for x in series]
    return AreaStatistics(series, dt, max_lag, estimate([x.mean() for x in series]),
                          estimate([x.std() for x in series]), estimate([skewness(x) for x in series]),
                          estimate(taus), estimate(rms))


def plot_area_comparison(ctx: FigureContext, name: str, scenes: dict[str, str],
                         window: float = 300.0) -> dict[str, AreaStatistics]:
    """Figs. 3 and 4: (a) bar-A(t) of seed 1 over the first ``window`` time units, (b) PDF and (c)
    C_AA(tau) pooled over seeds (bands: standard error), for ensembles ``scenes`` (label ->
    scene); writes ``<name>.png`` and ``<name>a/b/c.csv`` and returns the statistics per label."""
    runs = {label: ctx.ensemble(scene) for label, scene in scenes.items()}
    dt = next(iter(runs.values()))[0].scene.output.interval
    shortest = min(min(r.after(ctx.burn_in(s)).sum() for r in runs[k]) for k, s in scenes.items())
    max_lag = int(min(100.0 / dt, shortest // 2))
    stats = {label: area_statistics(ctx, scene, max_lag) for label, scene in scenes.items()}
    n_window = min(int(round(window / dt)) + 1, *(len(r[0].time) for r in runs.values()))
    fig, axes = plotting.new_figure(3, 1, width=3.0, height=2.5)
    series_csv = {"time": next(iter(runs.values()))[0].time[:n_window]}
    pdf_csv, acf_csv = {}, {"tau": dt * np.arange(max_lag + 1)}
    for (label, s), color in zip(stats.items(), plotting.COLORS, strict=False):
        series_csv[f"Abar_{label}"] = runs[label][0].bar("area")[:n_window]
        axes[0].plot(series_csv["time"], series_csv[f"Abar_{label}"], color=color, label=label, linewidth=0.6)
        centers, density, se = analysis.pooled_pdf(s.series, bins=60)
        plotting.band(axes[1], centers, density, se, color, label)
        pdf_csv.update({f"Abar_{label}": centers, f"pdf_{label}": density, f"pdf_se_{label}": se})
        c, c_se = analysis.pooled_autocorrelation(s.series, max_lag)
        plotting.band(axes[2], acf_csv["tau"], c, c_se, color, label)
        acf_csv.update({f"CAA_{label}": c, f"CAA_se_{label}": c_se})
    axes[2].axhline(0, color="grey", linewidth=0.5)
    for ax, x, y, panel in zip(axes, ("t", "Abar", "tau"), ("Abar", "pdf", "CAA"), "abc", strict=True):
        plotting.label(ax, x, y, panel)
        ax.legend()
    ctx.save(fig, name)
    ctx.csv(f"{name}a", **series_csv)
    ctx.csv(f"{name}b", **pdf_csv)
    ctx.csv(f"{name}c", **acf_csv)
    return stats


