"""Fig. S5: distribution of the number of springs excited at the same time under non-periodic
excitations (intervals uniform in [0, 2], t_r = 1), no feedback.

Averaged over the seeds (error bars: standard error); counted every sample of area.csv after the
burn-in.
"""

import numpy as np

from openmm_shell import analysis
from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, estimate, run_script


def make(ctx: FigureContext) -> None:
    runs, burn = ctx.ensemble("nonperiodic"), ctx.burn_in("nonperiodic")
    counts = [analysis.simultaneous_excitations(r.onsets[0], r.scene.excitations.lifetime,
                                                r.time[r.after(burn)]) for r in runs]
    top = max(int(c.max()) for c in counts)
    probability = np.array([np.pad(analysis.count_distribution(c)[1], (0, top - int(c.max()))) for c in counts])
    mean, se = probability.mean(axis=0), probability.std(axis=0, ddof=1) / np.sqrt(len(runs))
    n = np.arange(top + 1)
    fig, (ax,) = plotting.new_figure(width=3.4, height=2.6)
    ax.bar(n, mean, yerr=se, color="black", capsize=2, ecolor="grey")
    plotting.label(ax, "n_ex", "P")
    ctx.save(fig, "figS5")
    ctx.csv("figS5", n=n, probability=mean, probability_se=se)
    average = estimate([c.mean() for c in counts])
    ctx.compare("Mean number of simultaneous excitations", 1.0, average, tolerance=0.05)
    peaks = [int(np.argmax(p)) for p in probability]
    ctx.claim("The distribution peaks at 1", "1", f"peak at 1 in {peaks.count(1)} of {len(peaks)} runs",
              all(p == 1 for p in peaks),
              f"P(1) = {mean[1]:.3f}, P(0) = {mean[0]:.3f}, P(2) = {mean[min(2, top)]:.3f}")
    beyond = estimate([np.mean(c > 5) for c in counts])
    ctx.claim("Between 0 and 5 excitations at any time", "0-5", f"0-{top}; fraction of time above 5: {beyond}",
              beyond.mean < 1e-3, "more than 5 needs 6 onsets within one time unit (5 gaps summing below 1, "
              "probability 1/3840 per onset), so runs as long as the paper's see a few such moments")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
