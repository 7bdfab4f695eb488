"""Fig. S1: distributions of (a) the springs' rest lengths l^eq and (b) the triangles' areas a^eq
in the ground state."""

import numpy as np

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, run_script
from openmm_shell.model.network import triangle_areas


def make(ctx: FigureContext) -> None:
    net = ctx.network
    values = {"leq": net.rest_lengths, "aeq": triangle_areas(net.positions, net.triangles)}
    fig, axes = plotting.new_figure(2, 1, width=3.0, height=2.4)
    classes = {}
    for ax, (key, v), panel in zip(axes, values.items(), "ab", strict=True):
        levels, counts = np.unique(np.round(v, 9), return_counts=True)
        classes[key] = (levels, counts)
        ax.bar(levels, counts, width=0.01 * v.mean(), color="black")
        plotting.label(ax, key, "count", panel)
        ctx.csv(f"figS1{panel}", **{key: levels, "count": counts})
    ctx.save(fig, "figS1")
    for key, name, what, expected in (("leq", "rest-length", "springs", 4), ("aeq", "area", "triangles", 3)):
        levels, counts = classes[key]
        ctx.claim(f"The {what} fall into {expected} {name} classes", str(expected),
                  f"{len(levels)}: " + ", ".join(f"{c} × {x:.4f}" for x, c in zip(levels, counts, strict=True)),
                  len(levels) == expected, f"distinct values of the ground-state {what}' {name}s (to 1e-9)")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
