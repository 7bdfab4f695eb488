"""Fig. 5: normalised area bar-a_0 of triangle 0 against time under the same non-periodic
excitation sequence (seed 1) with (a) negative and (b) positive area-pressure feedback.

Ticks mark the excitations of triangle 0's own three springs.
"""

import numpy as np

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, RunData, estimate, run_script

SHOWN = 200.0  # time units shown, starting after the positive-feedback burn-in
DIP, AFTER = 0.1, 2.0  # a deep dip: bar-a_0 < 0.1; attributed to an own excitation up to 2 time units earlier


def own_onsets(ctx: FigureContext, run: RunData) -> np.ndarray:
    """Onset times (K,) of excitations of triangle 0's sides in ``run``."""
    tri = ctx.network.triangles[0]
    own = np.flatnonzero(np.isin(ctx.network.springs, tri).all(axis=1))
    times, springs = run.onsets
    return times[np.isin(springs, own)]


def dips_explained(ctx: FigureContext, run: RunData) -> tuple[int, float]:
    """Number of deep dips of bar-a_0 (entries below :data:`DIP`) and the fraction of them that
    start within :data:`AFTER` time units after an excitation of one of triangle 0's springs."""
    t, a0 = run.time, run.bar("a_0")
    below = a0 < DIP
    starts = t[np.flatnonzero(below[1:] & ~below[:-1]) + 1]
    own = own_onsets(ctx, run)
    lag = starts[:, None] - own[None, :]
    explained = ((lag >= 0) & (lag <= AFTER)).any(axis=1)
    return len(starts), float(explained.mean()) if len(starts) else float("nan")


def make(ctx: FigureContext) -> None:
    runs = {"negative": ctx.ensemble("feedback-negative"), "positive": ctx.ensemble("feedback-positive")}
    first = {k: r[0] for k, r in runs.items()}
    start = ctx.burn_in("feedback-positive")
    stop = min(start + SHOWN, *(r.time[-1] for r in first.values()))
    shown = first["negative"].time[(first["negative"].time >= start) & (first["negative"].time <= stop)]
    fig, axes = plotting.new_figure(1, 2, width=6.4, height=2.0)
    columns = {"time": shown}
    for ax, (name, run), panel in zip(axes, first.items(), "ab", strict=True):
        keep = (run.time >= start) & (run.time <= stop)
        columns[f"abar0_{name}"] = run.bar("a_0")[keep][:len(shown)]
        ax.plot(shown, columns[f"abar0_{name}"], color="black", linewidth=0.6)
        own = own_onsets(ctx, run)
        ax.plot(own[(own >= start) & (own <= stop)], np.full(np.sum((own >= start) & (own <= stop)), 1.25), "v",
                color="red", markersize=3, label="excitation of a side of triangle 0")
        ax.text(0.01, 0.05, f"{name} feedback", transform=ax.transAxes)
        plotting.label(ax, "t", "abar0", panel)
    axes[0].legend(loc="lower right")
    ctx.save(fig, "fig5")
    ctx.csv("fig5", **columns)
    same = all(np.array_equal(a.onsets[0][a.onsets[0] < stop], b.onsets[0][b.onsets[0] < stop])
               and np.array_equal(a.onsets[1][a.onsets[0] < stop], b.onsets[1][b.onsets[0] < stop])
               for a, b in zip(runs["negative"], runs["positive"], strict=True))
    ctx.claim("Same excitation sequence under both feedbacks: dips at identical times", "identical times",
              "identical onsets" if same else "onsets differ", same, "events.csv of the same seed compared")
    counted = [dips_explained(ctx, r) for rs in runs.values() for r in rs]
    share = estimate([f for n, f in counted if n])
    ctx.claim("Deepest dips (bar-a_0 < 0.1) occur when a spring of triangle 0 is excited", "all such dips",
              f"{share.mean:.0%} of {sum(n for n, _ in counted)} dips (lowest run: {min(share.values, default=0):.0%})",
              len(share.values) > 0 and min(share.values) >= 0.9,
              f"a dip counts when it starts within {AFTER:g} time units after an excitation of one of its sides")
    lower = estimate([b.bar("a_0")[b.after(start)].mean() - a.bar("a_0")[a.after(start)].mean()
                      for a, b in zip(runs["positive"], runs["negative"], strict=True)])
    ctx.claim("Mean area of triangle 0 lower with positive than with negative feedback", "lower",
              f"negative minus positive mean bar-a_0: {lower}", lower.clearly(+1), "time means after the burn-in")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
