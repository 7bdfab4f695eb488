"""Fig. 4: normalised total area bar-A under non-periodic excitations with negative (black,
Eq. 12) and positive (red, Eq. 13) area-pressure feedback: (a) time series, (b) probability
density, (c) auto-correlation C_AA(tau).

Also ``fig4_stability.png``: why positive feedback does or does not collapse the shell, from the
excitation-free steady area A_s(p) and the feedback laws p(A).
"""

import numpy as np
import openmm as mm

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, estimate, plot_area_comparison, run_script
from openmm_shell.model.forces import shell_system
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import ShellNetwork


def steady_area(network: ShellNetwork, pressure: float) -> float:
    """Excitation-free steady area at constant ``pressure``: the minimum of the spring energy
    minus 3 p V next to the ground state, i.e. the fixed point the dynamics relaxes to (Fig. S2)."""
    context = mm.Context(shell_system(network, pressure=pressure), mm.VerletIntegrator(0.01),
                         mm.Platform.getPlatformByName("Reference"))
    context.setPositions(network.positions)
    mm.LocalEnergyMinimizer.minimize(context, 1e-10, 0)
    return network.total_area(context.getState(getPositions=True).getPositions(asNumpy=True)._value)


def make(ctx: FigureContext) -> None:
    stats = plot_area_comparison(ctx, "fig4", {"negative": "feedback-negative", "positive": "feedback-positive"},
                                 window=600.0)
    neg, pos = stats["negative"], stats["positive"]
    ctx.compare("Negative feedback: C_AA decay time 3.5", 3.5, neg.tau)
    ctx.compare("Positive feedback: C_AA decay time 33.4", 33.4, pos.tau)
    drop = estimate((1 - np.array(pos.mean.values)) / (1 - np.array(neg.mean.values)))
    ctx.claim("Positive feedback: mean area dramatically lower", "much lower", f"mean bar-A {pos.mean} vs {neg.mean}",
              drop.clearly(+1) and drop.mean > 3, f"the area deficit 1 - <bar-A> is {drop} times the negative one")
    broad = estimate(np.array(pos.std.values) / np.array(neg.std.values) - 1)
    ctx.claim("Positive feedback: broader PDF", "broader", f"std {pos.std} vs {neg.std}", broad.clearly(+1),
              f"std ratio - 1 = {broad}")
    stability(ctx, stats)


def stability(ctx: FigureContext, stats: dict) -> None:
    """The positive-feedback collapse question, and a linear-response reading of the feedback."""
    runs = ctx.ensemble("feedback-positive")
    p0, A0, Amax = (runs[0].scene.pressure.value, runs[0].summary["A0"], runs[0].scene.pressure.Amax)
    net = ctx.network
    pressures = np.linspace(0.0, 0.15, 61)
    areas = np.array([steady_area(net, p) for p in pressures])
    lo, hi = 0.0, 0.5 * p0  # unstable fixed point: A_s(p) crosses the positive law's inverse below p0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if steady_area(net, mid) < A0 + (mid / p0 - 1) * (Amax - A0) else (lo, mid)  # Eq. 13
    A_unstable = steady_area(net, hi)
    gain = (steady_area(net, 1.01 * p0) - steady_area(net, 0.99 * p0)) / (0.02 * p0) * p0 / (Amax - A0)
    fig, (ax,) = plotting.new_figure(width=3.6, height=2.8)
    ax.plot(pressures, areas / A0, color="black", label=r"$A_s(p)$, no excitations")
    grid = np.linspace(0.2, 1.3, 100) * A0
    for mode, color in (("negative", "tab:blue"), ("positive", "red")):
        law = PressureFeedback(mode, p0, A0, Amax)  # Eqs. (12)-(13)
        ax.plot(law.pressure(grid), grid / A0, color=color, linestyle="--", label=f"{mode} feedback $p(A)$")
    ax.axhline(A_unstable / A0, color="grey", linewidth=0.5)
    low = min(r.bar("area").min() for r in runs)
    ax.axhline(low, color="red", linewidth=0.5, linestyle=":", label="lowest $\\bar A$ reached")
    ax.set_xlim(0, 0.15)
    plotting.label(ax, "$p$", "$A / A_0$")
    ax.legend(fontsize=7)
    ctx.save(fig, "fig4_stability")
    ctx.csv("fig4_stability", pressure=pressures, As_over_A0=areas / A0)
    failed = [r for r in runs if r.failed]
    p_low = min(r.table["pressure"].min() for r in runs)
    ctx.claim("Positive feedback with A0 measured at t = 0 keeps the shell inflated", "p(t) > 0, no collapse",
              f"{len(failed)} of {len(runs)} runs collapsed; lowest bar-A {low:.3f}, lowest p {p_low:.4f}",
              not failed, f"the unstable fixed point is at bar-A = {A_unstable / A0:.3f} (p = {hi:.4f}); the shell "
              "collapses only below it")
    ctx.note(f"**Collapse under positive feedback.** The law p(A) = p0 (1 + (A - A0)/(Amax - A0)) with A0 = "
             f"{A0:.2f} (measured at t = 0; the paper's 651.36 would lower p at A0 by only "
             f"{abs(651.36 - A0) / (Amax - A0):.1e} p0) has two fixed points on the excitation-free steady-area curve "
             f"A_s(p): the stable A0 and an unstable one at A = {A_unstable:.1f} (bar-A = {A_unstable / A0:.3f}, p = "
             f"{hi:.4f}) (`fig4_stability.png`, A_s(p) by energy minimisation of the springs minus 3pV). Below "
             f"it the pressure that the area sets holds only a smaller area, A_s(p(A)) < A, so the area keeps "
             f"shrinking: p reaches 0 at bar-A = {(2 * A0 - Amax) / A0:.3f}, then turns negative, and the shell "
             f"collapses (the run then stops with BlowUpError 'collapsed'). Here the area went no lower than "
             f"bar-A = {low:.3f}, far above that point; {len(failed)} run(s) collapsed"
             + ("" if not failed else ": " + "; ".join(f"{r.label}: {r.summary['error']}" for r in failed))
             + ".")
    none = ctx.ensemble("nonperiodic")
    deficit = estimate([1 - r.bar("area")[r.after(ctx.burn_in("nonperiodic"))].mean() for r in none])
    tau_none = {"negative": stats["negative"].tau, "positive": stats["positive"].tau}
    ctx.note(f"**Linear response reading (not in the paper).** Near A0 the feedback multiplies the response of the "
             f"area by 1/(1 - g G) with G = (dA_s/dp) p0/(Amax - A0) = {gain:.3f} and g = -1 (negative) or +1 "
             f"(positive). The mean deficit without feedback, {deficit} (Fig. 3), predicts "
             f"{deficit.mean / (1 + gain):.4f} (negative) and {deficit.mean / (1 - gain):.4f} (positive); measured "
             f"{1 - stats['negative'].mean.mean:.4f} and {1 - stats['positive'].mean.mean:.4f}. The paper's decay "
             f"time without feedback, 6, predicts {6 / (1 + gain):.1f} and {6 / (1 - gain):.1f} (paper: 3.5 and "
             f"33.4; here {tau_none['negative']} and {tau_none['positive']}).")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
