"""Fig. 7: cross-correlation C_0j(tau) (Eq. 14) of the area of triangle 0 with five triangles j at
increasing centroid distance r_0j (steady state): sharing a side (j = 1), sharing only a vertex
(j = 2), two in between and the farthest (j = 5); non-periodic excitations, no feedback.

Curves are averaged over the seeds (bands: standard error).
"""

import numpy as np

from openmm_shell import analysis
from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, estimate, run_script

MAX_LAG, SHORT = 20.0, 2.0  # time units shown; "short delay" for the anti-correlation
PAPER_R = {1: 0.822, 5: 6.718}


def make(ctx: FigureContext) -> None:
    runs, burn = ctx.ensemble("nonperiodic"), ctx.burn_in("nonperiodic")
    dt = runs[0].scene.output.interval
    a0 = [r.bar("a_0")[r.after(burn)] for r in runs]
    lag = int(min(MAX_LAG / dt, len(a0[0]) // 2))
    tau = dt * np.arange(lag + 1)
    r_steady = ctx.network.triangle_centroid_distances(0, ctx.steady_positions)
    r_ground = ctx.network.triangle_centroid_distances(0)
    fig, (ax,) = plotting.new_figure(width=4.2, height=3.0)
    columns, curves = {"tau": tau}, {}
    for j, (triangle, color) in enumerate(zip(ctx.partners, plotting.COLORS, strict=True), 1):
        c = np.array([analysis.cross_correlation(x, r.bar(f"a_{triangle}")[r.after(burn)], lag)
                      for x, r in zip(a0, runs, strict=True)])
        curves[j] = c
        mean, se = c.mean(axis=0), c.std(axis=0, ddof=1) / np.sqrt(len(c))
        plotting.band(ax, tau, mean, se, color, f"$j = {j}$ (triangle {triangle}), $r_{{0{j}}} = "
                      f"{r_steady[triangle]:.2f}$")
        columns.update({f"C0{j}": mean, f"C0{j}_se": se})
    ax.axhline(0, color="grey", linewidth=0.5)
    plotting.label(ax, "tau", "C0j")
    ax.legend(fontsize=7)
    ctx.save(fig, "fig7")
    ctx.csv("fig7", **columns)
    short = tau <= SHORT
    c01 = estimate(curves[1][:, 0])
    ctx.claim("Triangles sharing a side are positively correlated", "C_01 > 0", f"C_01(0) = {c01}", c01.clearly(+1),
              "equal-time correlation in every run")
    c02 = estimate(curves[2][:, short].min(axis=1))
    ctx.claim("Triangles sharing only a vertex are slightly anti-correlated at short delay", "C_02 < 0, small",
              f"min over tau ≤ {SHORT:g}: {c02}", c02.clearly(-1) and abs(c02.mean) < c01.mean,
              "negative in every run and weaker than C_01(0)")
    far = {j: float(np.abs(curves[j].mean(axis=0)).max()) for j in (3, 4, 5)}
    ctx.claim("Correlations of more distant triangles are negligible at all delays", "≈ 0",
              ", ".join(f"max |C_0{j}| = {v:.3f}" for j, v in far.items()), max(far.values()) < 0.1,
              f"seed-averaged curves over tau ≤ {tau[-1]:g}, against C_01(0) = {c01.mean:.2f}")
    j1, j5 = ctx.partners[0], ctx.partners[-1]
    ctx.claim("Distances r_01 (sharing a side) and r_05 (farthest)", f"{PAPER_R[1]}, {PAPER_R[5]}",
              f"{r_steady[j1]:.3f}, {r_steady[j5]:.3f} (steady state); {r_ground[j1]:.3f}, {r_ground[j5]:.3f} "
              "(ground state)",
              all(abs(r_steady[j] / PAPER_R[k] - 1) <= 0.25 for j, k in ((j1, 1), (j5, 5))),
              f"steady-state distances are {r_steady[j1] / PAPER_R[1]:.2f} and {r_steady[j5] / PAPER_R[5]:.2f} "
              "times the paper's; the inflated shell (A = 651, radius about 7.2) cannot have its farthest triangles "
              "only 6.7 apart, so the paper's r_0j seem to be measured differently (its values are near this "
              "network's ground-state distances)")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
