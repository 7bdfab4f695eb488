"""Fig. 6: normalised length bar-l of one spring in a periodically excited network (black), with
the excitations of its nearest-neighbour springs (red dashed lines), of its next-nearest
neighbours (green dashed lines) and of itself (red arrow).

The claim: most peaks and dips of bar-l follow an nn or nnn excitation.
"""

import numpy as np

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, RunData, estimate, run_script

EXTREMUM, AFTER = 0.02, 2.0  # a peak or dip: a local extremum with |bar-l - 1| > 0.02; explained up to 2 later


def triggers(ctx: FigureContext, run: RunData) -> dict[str, np.ndarray]:
    """Onset times of the excitations of the traced spring itself, of its nn and of its nnn springs."""
    spring, net = ctx.traced_spring, ctx.network
    times, springs = run.onsets
    return {"self": times[springs == spring], "nn": times[np.isin(springs, net.spring_neighbors(spring))],
            "nnn": times[np.isin(springs, net.spring_next_neighbors(spring))]}


def explained(ctx: FigureContext, run: RunData, start: float) -> tuple[float, float]:
    """Fraction of the extrema of bar-l after ``start`` that come within :data:`AFTER` of an own, nn
    or nnn excitation, and the fraction of time such windows cover (what chance would give)."""
    t, lbar = run.time, run.bar(f"l_{ctx.traced_spring}")
    turn = np.flatnonzero(np.diff(np.sign(np.diff(lbar))) != 0) + 1
    turn = turn[(np.abs(lbar[turn] - 1) > EXTREMUM) & (t[turn] >= start)]
    onsets = np.concatenate(list(triggers(ctx, run).values()))

    def covered(times: np.ndarray) -> np.ndarray:
        lag = times[:, None] - onsets[None, :]
        return ((lag >= 0) & (lag <= AFTER)).any(axis=1)

    return float(covered(t[turn]).mean()) if turn.size else float("nan"), float(covered(t[t >= start]).mean())


def make(ctx: FigureContext) -> None:
    runs = ctx.ensemble("periodic")
    run, (start, stop) = runs[0], ctx.trace_window
    keep = (run.time >= start) & (run.time <= stop)
    t, lbar = run.time[keep], run.bar(f"l_{ctx.traced_spring}")[keep]
    fig, (ax,) = plotting.new_figure(width=6.4, height=2.6)
    ax.plot(t, lbar, color="black", linewidth=0.8)
    marks = {k: v[(v >= start) & (v <= stop)] for k, v in triggers(ctx, run).items()}
    for key, color in (("nn", "red"), ("nnn", "green")):
        for k, x in enumerate(marks[key]):
            ax.axvline(x, color=color, linestyle="--", linewidth=0.7, label=f"{key} excited" if k == 0 else None)
    top = lbar.max() + 0.1
    for x in marks["self"]:
        ax.annotate("", xy=(x, 1.02), xytext=(x, top), arrowprops={"arrowstyle": "->", "color": "red", "lw": 1.5})
    ax.set_xlim(start, stop)
    plotting.label(ax, "t", "lbar")
    ax.set_title(f"spring {ctx.traced_spring} (red arrow: its own excitation)", loc="right")
    ax.legend(loc="lower right", ncols=2)
    ctx.save(fig, "fig6")
    ctx.csv("fig6", time=t, lbar=lbar)
    kinds = np.concatenate([np.full(len(v), k) for k, v in enumerate(marks.values())])
    ctx.csv("fig6_events", time=np.concatenate(list(marks.values())), kind_self0_nn1_nnn2=kinds)
    share, chance = (estimate(v) for v in zip(*(explained(ctx, r, ctx.burn_in("periodic")) for r in runs),
                                              strict=True))
    ctx.claim("Most peaks and dips of a spring's length follow excitations of its nn or nnn springs",
              "most", f"{share} of the extrema (chance: {chance})", share.mean >= 0.75 and share.mean > 3 * chance.mean,
              f"extrema with |bar-l - 1| > {EXTREMUM:g} within {AFTER:g} time units after an own, nn or nnn "
              f"excitation, over the whole runs; spring {ctx.traced_spring}")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
