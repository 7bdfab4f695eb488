"""Fig. 3: normalised total area bar-A for periodic (black) and non-periodic (red) excitations:
(a) time series, (b) probability density, (c) auto-correlation C_AA(tau) of Eq. (11).

PDFs and C_AA are averaged over the seeds (bands: standard error); the time series is seed 1's.
"""

import numpy as np

from openmm_shell.analysis.figures import FigureContext, estimate, plot_area_comparison, run_script


def make(ctx: FigureContext) -> None:
    stats = plot_area_comparison(ctx, "fig3", {"periodic": "periodic", "non-periodic": "nonperiodic"})
    p, n = stats["periodic"], stats["non-periodic"]
    wider = estimate(np.array(n.std.values) / np.array(p.std.values) - 1)
    ctx.claim("Periodic PDF narrower than the non-periodic one", "narrower", f"std {p.std} vs {n.std}",
              wider.clearly(+1), f"non-periodic std / periodic std - 1 = {wider}")
    higher = estimate(np.array(p.mean.values) - np.array(n.mean.values))
    ctx.claim("Periodic PDF centred at a higher area", "higher", f"mean {p.mean} vs {n.mean}", higher.clearly(+1),
              f"difference of the means {higher}")
    ctx.claim("Periodic PDF has a tail toward high bar-A", "skewed high", f"skewness {p.skewness}",
              p.skewness.clearly(+1), "skewness > 0 in every run" if p.skewness.clearly(+1) else "skewness not > 0")
    ctx.claim("Non-periodic PDF has a long tail toward low bar-A", "skewed low", f"skewness {n.skewness}",
              n.skewness.clearly(-1), "skewness < 0 in every run" if n.skewness.clearly(-1) else "skewness not < 0")
    ctx.claim("Periodic C_AA keeps oscillating instead of decaying to zero", "steady oscillation",
              f"RMS of C_AA at long lags {p.long_lag_rms} vs non-periodic {n.long_lag_rms}",
              p.long_lag_rms.clearly(+1) and p.long_lag_rms.mean > 3 * n.long_lag_rms.mean,
              f"RMS over {0.5 * p.max_lag * p.dt:g} ≤ tau ≤ {p.max_lag * p.dt:g}; the non-periodic one is the "
              "noise floor")
    ctx.compare("Non-periodic C_AA decays exponentially with decay time 6", 6.0, n.tau)


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
