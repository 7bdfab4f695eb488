"""Fig. S2: total area A(t) after a pressure step from p0 = 0 to 0.1 at t = 0, from the ground
state: relaxation to the steady plateau A0."""

import numpy as np

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, estimate, run_script

PAPER_A0 = 651.36


def settled(t: np.ndarray, area: np.ndarray, tolerance: float) -> float:
    """Time after which the area stays within ``tolerance`` (relative) of its final value."""
    outside = np.flatnonzero(np.abs(area / area[-1] - 1) > tolerance)
    return float(t[outside[-1] + 1]) if outside.size else float(t[0])


def make(ctx: FigureContext) -> None:
    run = ctx.relaxation()
    t, area = run.time, run.table["area"]
    fig, (ax,) = plotting.new_figure(width=3.6, height=2.6)
    ax.plot(t, area, color="black")
    ax.axhline(PAPER_A0, color="red", linestyle="--", linewidth=0.7, label=f"paper's $A_0 = {PAPER_A0}$")
    plotting.label(ax, "t", "A")
    ax.legend(loc="lower right")
    ctx.save(fig, "figS2")
    ctx.csv("figS2", time=t, area=area)
    ctx.compare("Steady area A0 at p0 = 0.1", PAPER_A0, estimate([area[-1]]), tolerance=0.005)
    within = {tol: settled(t, area, tol) for tol in (1e-2, 1e-3)}
    ctx.claim("Relaxation to the plateau takes 40-50 time units", "40-50",
              f"within 1 % of the plateau from t = {within[1e-2]:g}, within 0.1 % from t = {within[1e-3]:g}",
              40 <= within[1e-2] <= 50, "time after which A stays within 1 % of its value at t = 100")
    ctx.note(f"A0 depends on C60's two bond lengths, which the paper does not give: this package uses "
             f"{run.scene.network.bond_5_6} and {run.scene.network.bond_6_6} (pentagon edge and "
             f"hexagon-hexagon edge); the ground-state area is {area[0]:.2f}.")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
