"""Plot styling and drawings shared by the figure scripts (``openmm_shell/analysis/figures/scripts/fig*.py``).

Figures are built with matplotlib's object API (:class:`matplotlib.figure.Figure`, no pyplot
state and no GUI backend), in one style, with the paper's symbols on the axes and its colour
code (black, red, green for the first, second and third curve).
"""

from __future__ import annotations

import contextlib
import shutil
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # matplotlib takes 0.4 s to import: only a figure being drawn imports it
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Axis labels with the paper's symbols.
SYMBOLS = {
    "t": r"$t$",
    "tau": r"$\tau$",
    "lbar": r"$\bar l$",
    "Abar": r"$\bar A$",
    "abar0": r"$\bar a_0$",
    "pdf": "PDF",
    "CAA": r"$C_{AA}(\tau)$",
    "C0j": r"$C_{0j}(\tau)$",
    "A": r"$A$",
    "leq": r"$l^{eq}$",
    "aeq": r"$a^{eq}$",
    "n_ex": "number of simultaneous excitations",
    "P": "probability",
    "count": "count",
}
#: The paper's curve colours, in order of appearance.
COLORS = ("black", "red", "green", "tab:blue", "tab:orange")
#: Fig. 1's edge colours: the near side dark blue, the far side light blue.
NEAR, FAR, EXCITED = "#08306b", "#8fc1e3", "red"

STYLE = {
    "font.size": 9,
    "axes.labelsize": 10,
    "axes.titlesize": 9,
    "legend.fontsize": 8,
    "legend.frameon": False,
    "lines.linewidth": 1.0,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "savefig.dpi": 90,
}


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Context in which figures get the shared style (matplotlib rcParams)."""
    import matplotlib

    with matplotlib.rc_context(STYLE):
        yield


def new_figure(ncols: int = 1, nrows: int = 1, width: float = 3.2, height: float = 2.6,
               projection: str | None = None) -> tuple[Figure, list[Axes]]:
    """A figure of ``nrows`` x ``ncols`` panels, each ``width`` x ``height`` inches, with
    constrained layout; returns the figure and its axes as a flat list (row major)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    axes = [fig.add_subplot(nrows, ncols, i + 1, projection=projection) for i in range(nrows * ncols)]
    return fig, axes


def label(ax: Axes, x: str, y: str, panel: str | None = None) -> None:
    """Axis labels from :data:`SYMBOLS` keys (or literal text), and an "(a)"-style panel tag."""
    ax.set_xlabel(SYMBOLS.get(x, x))
    ax.set_ylabel(SYMBOLS.get(y, y))
    if panel:
        ax.set_title(f"({panel})", loc="left")


def band(ax: Axes, x: np.ndarray, mean: np.ndarray, stderr: np.ndarray | None, color: str, label: str) -> None:
    """A curve ``mean`` (n,) against ``x`` (n,) with a shaded +/- one standard error band."""
    ax.plot(x, mean, color=color, label=label)
    if stderr is not None and np.any(stderr > 0):
        ax.fill_between(x, mean - stderr, mean + stderr, color=color, alpha=0.25, linewidth=0)


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG (about 100 kB at the style's dpi) and return the path."""
    fig.savefig(path, format="png", metadata={"Software": None})
    return path


# --- the network in 3D (Fig. 1, movie M1) -----------------------------------------------------
def view_direction(elev: float, azim: float) -> np.ndarray:
    """Unit vector (3,) from the scene toward the viewer of a 3D axes at ``elev``, ``azim`` degrees."""
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def near_side(positions: np.ndarray, springs: np.ndarray, view: np.ndarray) -> np.ndarray:
    """(M,) bool: springs whose midpoint lies in front of the plane through the shell's centroid
    facing the viewer along ``view`` (3,) (:func:`view_direction`); positions (N, 3)."""
    return (positions[springs].mean(axis=1) - positions.mean(axis=0)) @ view > 0


def edge_segments(positions: np.ndarray, springs: np.ndarray, view: np.ndarray,
                  excited: Sequence[int] = ()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spring segments split into far side, near side (:func:`near_side`) and excited.

    Parameters
    ----------
    positions : (N, 3) float array, length units
    springs : (M, 2) int array
    view : (3,) unit vector toward the viewer
    excited : spring indices drawn apart (the excited springs)

    Returns
    -------
    far, near, hot : (k, 2, 3) float arrays of segment end points.
    """
    front = near_side(positions, springs, view)
    hot = np.zeros(len(springs), dtype=bool)
    hot[np.asarray(excited, dtype=np.int64)] = True
    segments = positions[springs]
    return segments[~front & ~hot], segments[front & ~hot], segments[hot]


def draw_network(ax: Axes, positions: np.ndarray, springs: np.ndarray, excited: Sequence[int] = (),
                 elev: float = 18.0, azim: float = 35.0) -> list:
    """Draw the shell's springs on a 3D axes: far side light blue, near side dark blue, excited
    springs red and thick, orthographic and to scale. Returns the three line collections (far,
    near, excited) for :func:`update_network`."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    ax.set_proj_type("ortho")
    ax.view_init(elev=elev, azim=azim)
    ax.computed_zorder = False
    parts = edge_segments(positions, springs, view_direction(elev, azim), excited)
    collections = []
    for segments, color, width, order in zip(parts, (FAR, NEAR, EXCITED), (0.8, 1.2, 2.5), (1, 2, 3), strict=True):
        collection = Line3DCollection(segments, colors=color, linewidths=width, zorder=order)
        ax.add_collection3d(collection, autolim=False)
        collections.append(collection)
    radius = np.abs(positions - positions.mean(axis=0)).max() * 1.05
    centre = positions.mean(axis=0)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - radius, c + radius)
    ax.set_box_aspect((1, 1, 1), zoom=1.35)
    ax.set_axis_off()
    return collections


def update_network(ax: Axes, collections: list, positions: np.ndarray, springs: np.ndarray,
                   excited: Sequence[int] = ()) -> None:
    """Move the collections of :func:`draw_network` to new ``positions`` (N, 3) and excited set."""
    parts = edge_segments(positions, springs, view_direction(ax.elev, ax.azim), excited)
    for collection, segments in zip(collections, parts, strict=True):
        collection.set_segments(segments)


def movie_writer(fps: int) -> tuple[object, str]:
    """An animation writer and its file suffix: MP4 through ffmpeg when it is installed, else
    an animated GIF through Pillow."""
    from matplotlib import animation

    if shutil.which("ffmpeg"):
        return animation.FFMpegWriter(fps=fps), ".mp4"
    return animation.PillowWriter(fps=fps), ".gif"
