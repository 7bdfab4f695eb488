"""Fig. S7: scatter plots of the instantaneous normalised areas of triangle 0 and (a) a triangle
sharing only a vertex with it (Fig. 7's j = 2), (b) the farthest triangle (j = 5); non-periodic
excitations, no feedback, seed 1.
"""

import numpy as np

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, estimate, run_script

POINTS = 5000  # at most about this many points drawn (and written)
EXTREME = 0.5  # the rare events: an area below half its steady value


def make(ctx: FigureContext) -> None:
    runs, burn = ctx.ensemble("nonperiodic"), ctx.burn_in("nonperiodic")
    partners = {"vertex": ctx.partners[1], "distant": ctx.partners[4]}
    a0 = [r.bar("a_0")[r.after(burn)] for r in runs]
    fig, axes = plotting.new_figure(2, 1, width=3.0, height=2.9)
    every = max(1, len(a0[0]) // POINTS)
    columns = {"abar0": a0[0][::every]}
    pearson, dips = {}, {}
    for ax, (name, triangle), panel in zip(axes, partners.items(), "ab", strict=True):
        aj = [r.bar(f"a_{triangle}")[r.after(burn)] for r in runs]
        columns[f"abar_{triangle}"] = aj[0][::every]
        ax.plot(columns["abar0"], columns[f"abar_{triangle}"], ".", color="black", markersize=1, alpha=0.3)
        plotting.label(ax, "abar0", rf"$\bar a_{{{triangle}}}$", panel)
        ax.set_title(f"triangle {triangle} ({name})", loc="right")
        pearson[name] = estimate([np.corrcoef(x, y)[0, 1] for x, y in zip(a0, aj, strict=True)])
        dips[name] = estimate([dip_response(x, y) for x, y in zip(a0, aj, strict=True)])
    ctx.save(fig, "figS7")
    ctx.csv("figS7", **columns)
    during = f"while the other is below {EXTREME:g}, an area is above its mean by"
    ctx.claim("Triangles sharing a vertex: negative correlation (attractor of the rare events)", "negative",
              f"Pearson r = {pearson['vertex']}; {during} {dips['vertex']}",
              pearson["vertex"].clearly(-1) and dips["vertex"].clearly(+1),
              "correlation coefficient per run negative, and each triangle swells while the other dips")
    ctx.claim("Distant triangles: no correlation", "none", f"Pearson r = {pearson['distant']}; {during} "
              f"{dips['distant']}", abs(pearson["distant"].mean) < 0.05, "|r| below 0.05")


def dip_response(x: np.ndarray, y: np.ndarray) -> float:
    """Mean deviation of one area (n,) from its time mean while the other is below :data:`EXTREME`
    (the rare deep dips), averaged over the two ways round; nan without such samples."""
    if not (np.any(x < EXTREME) and np.any(y < EXTREME)):
        return float("nan")
    return float(0.5 * (y[x < EXTREME].mean() - y.mean() + x[y < EXTREME].mean() - x.mean()))


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
