"""Movie M1: the network under non-periodic excitations (seed 1), excited springs in red, near
side dark blue and far side light blue; one frame every 0.2 time units.

Written as MP4 when ffmpeg is installed, else as an animated GIF; also a still of the frame with
the most excited springs.
"""

import numpy as np

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures import FigureContext, RunData, run_script

FRAME, FPS, DPI = 0.2, 10, 50  # time units between frames, frames per second, movie resolution


def excited_at(run: RunData, time: float) -> np.ndarray:
    """Springs excited at ``time``: an onset in (time - t_r, time] (a re-draw restarts the lifetime)."""
    onsets, springs = run.onsets
    lifetime = run.scene.excitations.lifetime
    return np.unique(springs[(onsets <= time + 1e-9) & (onsets > time - lifetime + 1e-9)])


def make(ctx: FigureContext) -> None:
    frames = ctx.mode.movie_frames
    run = ctx.run("nonperiodic", ["run.seed=1", f"run.duration={frames * FRAME!r}",
                                  f"output.trajectory_interval={FRAME!r}"])
    xyz, springs = run.frames, ctx.network.springs
    times = FRAME * np.arange(1, len(xyz) + 1)
    excited = [excited_at(run, t) for t in times]
    area = np.interp(times, run.time, run.bar("area"))
    fig, (ax,) = plotting.new_figure(width=3.0, height=3.0, projection="3d")
    lines = plotting.draw_network(ax, xyz[0], springs, excited[0])
    title = ax.set_title("", loc="left")
    writer, suffix = plotting.movie_writer(FPS)
    path = ctx.out / f"movieM1{suffix}"
    with writer.saving(fig, str(path), DPI):
        for k in range(len(xyz)):
            plotting.update_network(ax, lines, xyz[k], springs, excited[k])
            title.set_text(rf"$t = {times[k]:.1f}$, $\bar A = {area[k]:.4f}$, {len(excited[k])} excited")
            writer.grab_frame()
    ctx.add_file(path)
    still = int(np.argmax([len(e) for e in excited]))
    plotting.update_network(ax, lines, xyz[still], springs, excited[still])
    title.set_text(rf"$t = {times[still]:.1f}$, $\bar A = {area[still]:.4f}$, {len(excited[still])} excited")
    ctx.save(fig, "movieM1")
    ctx.csv("movieM1", time=times, Abar=area, n_excited=[len(e) for e in excited])


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
