"""Fig. 1: the triangulated fullerene, springs on the near side dark blue and on the far side
light blue.

The network's ground state: 92 vertices (60 C60 atoms and the centres of its 12 pentagons and 20
hexagons), 270 springs and 180 triangles.
"""

import numpy as np

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, run_script

ELEV, AZIM = 18.0, 35.0


def make(ctx: FigureContext) -> None:
    net = ctx.network
    fig, (ax,) = plotting.new_figure(width=3.6, height=3.6, projection="3d")
    plotting.draw_network(ax, net.positions, net.springs, elev=ELEV, azim=AZIM)
    ctx.save(fig, "fig1")
    near = plotting.near_side(net.positions, net.springs, plotting.view_direction(ELEV, AZIM))
    ctx.csv("fig1", spring=np.arange(net.n_springs), vertex_a=net.springs[:, 0], vertex_b=net.springs[:, 1],
            near=near)
    sizes = (net.n_vertices, net.n_springs, net.n_triangles)
    ctx.claim("Vertices, springs, triangles", "92, 270, 180", ", ".join(map(str, sizes)), sizes == (92, 270, 180),
              "counted on the network")
    fan = [{int(np.sum(net.springs == v)) for v in np.flatnonzero(net.vertex_kinds == kind)} for kind in ("PEN", "HEX")]
    ctx.claim("Triangles per pentagon / hexagon (springs at its centre)", "5 / 6",
              " / ".join(",".join(map(str, sorted(f))) for f in fan), fan == [{5}, {6}],
              "degree of every pentagon and hexagon centre")


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
