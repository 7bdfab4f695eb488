"""Fig. S6: probability density of the normalised area bar-a_0 of triangle 0 under non-periodic
excitations without feedback (black), with negative (red) and with positive (green) feedback.

Averaged over the seeds (bands: standard error).
"""

import numpy as np

from openmm_shell import analysis
from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, estimate, run_script, skewness

SCENES = {"none": "nonperiodic", "negative": "feedback-negative", "positive": "feedback-positive"}
BINS = np.linspace(0.0, 1.5, 76)


def make(ctx: FigureContext) -> None:
    series = {k: [r.bar("a_0")[r.after(ctx.burn_in(s))] for r in ctx.ensemble(s)] for k, s in SCENES.items()}
    fig, (ax,) = plotting.new_figure(width=3.6, height=2.7)
    columns = {"abar0": 0.5 * (BINS[1:] + BINS[:-1])}
    peak = {}
    for (name, xs), color in zip(series.items(), plotting.COLORS, strict=False):
        centers, density, se = analysis.pooled_pdf(xs, bins=BINS)
        plotting.band(ax, centers, density, se, color, f"{name} feedback" if name != "none" else "no feedback")
        columns.update({f"pdf_{name}": density, f"pdf_se_{name}": se})
        peak[name] = estimate([centers[np.argmax(analysis.pdf(x, BINS)[1])] for x in xs])
    plotting.label(ax, "abar0", "pdf")
    ax.legend(loc="upper left")
    ctx.save(fig, "figS6")
    ctx.csv("figS6", **columns)
    skew = {k: estimate([skewness(x) for x in xs]) for k, xs in series.items()}
    ctx.claim("All three distributions have tails toward low bar-a_0", "skewed low",
              ", ".join(f"{k} {v}" for k, v in skew.items()), all(v.clearly(-1) for v in skew.values()),
              "skewness of bar-a_0")
    width = {k: estimate([x.std() for x in xs]) for k, xs in series.items()}
    spread = max(w.mean for w in width.values()) / min(w.mean for w in width.values())
    ctx.claim("The three distributions have similar widths", "similar", ", ".join(f"{k} {v}" for k, v in width.items()),
              spread < 1.5, f"largest / smallest standard deviation = {spread:.2f} (similar: below 1.5)")
    shift = estimate(np.minimum(peak["none"].values, peak["negative"].values) - np.array(peak["positive"].values))
    ctx.claim("The positive-feedback peak lies at a lower bar-a_0", "lower",
              ", ".join(f"{k} {v}" for k, v in peak.items()), shift.clearly(+1),
              f"peak (histogram mode, bin {BINS[1] - BINS[0]:g}) of the others minus the positive one: {shift}")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
