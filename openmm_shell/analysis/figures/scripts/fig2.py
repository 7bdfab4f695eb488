"""Fig. 2: response to a single excitation at t = 0: (a) normalised length of the excited spring
for t_r = 1 (black) and t_r = 3 (red), (b) normalised total area, (c) mean normalised length of
its nearest-neighbour (black), next-nearest-neighbour (green) and all springs (red), t_r = 1.

Curves are seed 1's random spring; the claims are measured on every seed's spring.
"""

import numpy as np

from openmm_shell import analysis
from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, estimate, excitation_response, run_script

SHOWN_LENGTH, SHOWN_AREA = 8.0, 20.0  # time ranges of panels (a, c) and (b)


def neighbour_lengths(ctx: FigureContext, run) -> dict[str, np.ndarray]:
    """<bar-l>_nn, <bar-l>_nnn and <bar-l>_all (n_times,) around the run's excited spring."""
    net, spring = ctx.network, int(run.onsets[1][0])
    lbar = np.column_stack([run.bar(f"l_{j}") for j in range(net.n_springs)])
    return {"nn": analysis.neighbor_average(lbar, net.spring_neighbors(spring)),
            "nnn": analysis.neighbor_average(lbar, net.spring_next_neighbors(spring)),
            "all": lbar.mean(axis=1)}


def make(ctx: FigureContext) -> None:
    runs = {1: ctx.single("single-tr1"), 3: ctx.single("single-tr3")}
    response = {tr: [excitation_response(r) for r in rs] for tr, rs in runs.items()}
    first = {tr: rs[0] for tr, rs in runs.items()}
    t = first[1].time
    fig, axes = plotting.new_figure(3, 1, width=3.0, height=2.5)
    columns = {"time": t}
    for (tr, run), color in zip(first.items(), plotting.COLORS, strict=False):
        columns[f"lbar_tr{tr}"] = run.bar(f"l_{response[tr][0].spring}")
        columns[f"Abar_tr{tr}"] = run.bar("area")
        axes[0].plot(t, columns[f"lbar_tr{tr}"], color=color, label=f"$t_r = {tr}$")
        axes[1].plot(t, columns[f"Abar_tr{tr}"], color=color, label=f"$t_r = {tr}$")
    neighbours = [neighbour_lengths(ctx, r) for r in runs[1]]
    for key, color in zip(("nn", "all", "nnn"), plotting.COLORS, strict=False):
        columns[f"lbar_{key}"] = neighbours[0][key]
        axes[2].plot(t, neighbours[0][key], color=color, label=rf"$\langle\bar l\rangle_{{{key}}}$")
    for ax, panel, shown, y in zip(axes, "abc", (SHOWN_LENGTH, SHOWN_AREA, SHOWN_LENGTH), ("lbar", "Abar", "lbar"),
                                   strict=True):
        ax.set_xlim(0, shown)
        plotting.label(ax, "t", y if panel != "c" else r"$\langle\bar l\rangle$", panel)
        ax.legend()
    ctx.save(fig, "fig2")
    ctx.csv("fig2", **columns)
    claims_single(ctx, response)
    claims_neighbours(ctx, t, neighbours)


def claims_single(ctx: FigureContext, response: dict) -> None:
    r1, r3 = response[1], response[3]
    l_min, t_min = estimate([r.l_min for r in r1]), estimate([r.t_min for r in r1])
    deep = [r.l_min < 0.05 and abs(r.t_min / 0.3 - 1) <= 0.25 for r in r1]
    ctx.claim("Excited spring: minimum below 5 % of l_s in about 0.3", "< 0.05 at t ≈ 0.3",
              f"{l_min} at t = {t_min}", all(deep),
              f"minima {ctx.per_class([r.l_min for r in r1])}; below 0.05 for {ctx.class_share(deep):.0%} of the "
              "springs (the paper excited one random spring)")
    shoulder = estimate([r.l_shoulder for r in r1 + r3])
    ctx.claim("Shoulder near 0.5 at t = 1 (both t_r)", "≈ 0.5", str(shoulder),
              all(r.shoulder for r in r1 + r3) and abs(shoulder.mean - 0.5) <= 0.1,
              f"bar-l levels off before t = 1 in {sum(r.shoulder for r in r1 + r3)}/{len(r1 + r3)} runs")
    for tr, rs, limit in ((1, r1, 3.0), (3, r3, 6.0)):
        t90 = estimate([r.t_90 for r in rs])
        ctx.claim(f"t_r = {tr}: more than 90 % of l_s recovered by t ≈ {limit:g}", f"t ≤ {limit:g}", str(t90),
                  all(r.t_90 <= limit for r in rs), f"latest {max(r.t_90 for r in rs):.2f}")
    plateau = estimate([np.mean(run.bar(f"l_{r.spring}")[(run.time >= 2) & (run.time <= 3)])
                        for r, run in zip(r3, ctx.single("single-tr3"), strict=True)])
    ctx.claim("t_r = 3: the spring stabilises slightly below l_s / 2 (mean over 2 ≤ t ≤ 3)", "< 0.5",
              str(plateau), 0.4 <= plateau.mean < 0.5, "mean bar-l between t = 2 and 3")
    ratio = estimate([r.t_area_90 / r.t_90 for r in r1])
    ctx.claim("The total area relaxes much more slowly than the spring (t_r = 1)", "(b) vs (a)",
              f"area 90 % recovered at {estimate([r.t_area_90 for r in r1])}, {ratio} times later than the spring",
              ratio.mean > 3, "ratio of the 90 %-recovery times of area and spring")


def claims_neighbours(ctx: FigureContext, t: np.ndarray, neighbours: list[dict]) -> None:
    early = t <= 1.0
    spike = {k: estimate([n[k][early].max() - 1 for n in neighbours]) for k in ("nn", "nnn", "all")}
    ctx.claim("<l>_nn: sharp spike while the excited spring contracts", "spike > 1",
              f"max - 1 = {spike['nn']}", spike["nn"].clearly(+1), "maximum over t ≤ 1")
    first = []
    for n in neighbours:
        moved = np.flatnonzero(np.abs(n["nnn"] - 1) > 1e-3)
        first.append(n["nnn"][moved[0]] - 1 if moved.size else 0.0)
    first = estimate(first)
    rise = estimate([n["nnn"][t <= 3].max() - 1 for n in neighbours])
    fall = estimate([n["nnn"][t <= 3].min() - 1 for n in neighbours])
    ctx.claim("<l>_nnn: first response is a shortening", "< 1 first", f"first excursion {first}",
              first.clearly(-1), f"sign of <l>_nnn - 1 when it first leaves ±0.001; over t ≤ 3 it rises to {rise} "
              f"and falls to {fall}")
    reach = {k: estimate([np.abs(n[k][t <= 5.0] - 1).max() for n in neighbours]) for k in ("nn", "nnn", "all")}
    ordered = all(a > b > c for a, b, c in zip(*(reach[k].values for k in ("nn", "nnn", "all")), strict=True))
    ctx.claim("Perturbation decreases with distance; <l>_all shows only a small peak", "nn > nnn > all",
              " > ".join(f"{k} {reach[k]}" for k in reach), ordered and spike["all"].clearly(+1),
              f"max |<l> - 1| over t ≤ 5 in every run; <l>_all peak {spike['all']}")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
