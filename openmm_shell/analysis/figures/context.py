"""What the figure scripts are given (:class:`FigureContext`): the mode, the run cache, the
canonical runs shared by the figures, and the current figure's record."""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from pathlib import Path

import numpy as np

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures.cache import RunCache, RunData
from openmm_shell.analysis.figures.claims import Claim, Estimate, FigureResult, estimate
from openmm_shell.analysis.figures.modes import BURN_IN, Mode
from openmm_shell.analysis.figures.responses import Response
from openmm_shell.model.network import ShellNetwork
from openmm_shell.run.scenes import load_scene, scene_network
from openmm_shell.run.schedules import excitation_onsets


class FigureContext:
    """What figure scripts are given: the mode, the run cache, the canonical runs and the current
    figure's record (:meth:`save`, :meth:`csv`, :meth:`claim`, :meth:`note` add to it).

    The ensemble runs are the same for every figure that uses them (one non-periodic run per
    seed serves Figs. 3, 7, S5, S6 and S7), logging what all those figures need; each of their
    replicas is one independent timeline.
    """

    def __init__(self, mode: Mode, out: Path, cache: RunCache) -> None:
        self.mode, self.out, self.cache = mode, Path(out), cache
        self.out.mkdir(parents=True, exist_ok=True)
        self.result = FigureResult("", "")

    @cached_property
    def network(self) -> ShellNetwork:
        """The paper's network, as the built-in scenes build it."""
        return scene_network(load_scene("nonperiodic"))

    # runs
    def run(self, scene: str, overrides: Sequence[str] = ()) -> RunData:
        """Any run, through the cache."""
        return self.cache.run(scene, overrides)

    def ensemble(self, scene: str) -> list[RunData]:
        """The independent timelines of an ensemble scene (:data:`ENSEMBLES`): every replica of the
        run of each seed, seed by seed (seed 1's replica 0 first)."""
        return [replica for seed in range(1, self.mode.seeds + 1)
                for replica in self.run(scene, self.ensemble_overrides(scene, seed)).replicas]

    def ensemble_overrides(self, scene: str, seed: int) -> list[str]:
        """Seed, duration, replicas, log interval and logged columns of an ensemble run: the
        triangles of Fig. 7 (no feedback) or triangle 0 (feedback), the traced spring of Fig. 6
        (periodic); replicas run on the native engine."""
        mode = self.mode
        overrides = [f"run.seed={seed}", f"run.duration={mode.durations[scene]!r}"]
        if mode.replicas > 1:
            overrides += [f"run.replicas={mode.replicas}", "integrator.engine=native"]
        if scene in mode.intervals:
            overrides.append(f"output.interval={mode.intervals[scene]!r}")
        if scene == "nonperiodic":
            overrides.append(f"output.triangles={[0, *self.partners]}")
        elif scene.startswith("feedback"):
            overrides.append("output.triangles=[0]")
        elif scene == "periodic":
            overrides.append(f"output.springs=[{self.traced_spring}]")
        return overrides

    @cached_property
    def spring_classes(self) -> list[tuple[int, float, int]]:
        """The springs' rest-length classes (four for the fullerene, Fig. S1a), by increasing
        l_eq: (first spring of the class, l_eq, number of springs)."""
        rest = np.round(self.network.rest_lengths, 9)
        values, first, counts = np.unique(rest, return_index=True, return_counts=True)
        return [(int(i), float(v), int(c)) for i, v, c in zip(first, values, counts, strict=True)]

    def per_class(self, values: Sequence[float], fmt: str = ".3f") -> str:
        """One value per single-excitation run, labelled by its spring class: "l_eq 1.238: 0.040, ..."."""
        return "l_eq " + ", ".join(f"{c[1]:.3f}: {v:{fmt}}" for c, v in zip(self.spring_classes, values, strict=False))

    def class_share(self, holds: Sequence[bool]) -> float:
        """Fraction of all springs in the classes for which ``holds`` (one bool per class run)."""
        counts = np.array([c[2] for c in self.spring_classes[:len(holds)]])
        return float(counts[np.asarray(holds, dtype=bool)].sum() / counts.sum())

    def single(self, scene: str, *overrides: str) -> list[RunData]:
        """The runs of a single-excitation scene, one per spring class (:attr:`spring_classes`):
        the same spring in every scene, so variants compare run by run."""
        mode = self.mode
        return [self.run(scene, [f"excitations.spring={spring}", f"run.duration={mode.single_duration!r}",
                                 f"run.equilibrate={mode.single_equilibrate!r}", *overrides])
                for spring, _, _ in self.spring_classes[:mode.single_classes]]

    def relaxation(self) -> RunData:
        """The pressure step 0 -> 0.1 from the ground state (Fig. S2), with its final frame."""
        return self.run("pressure-step", ["output.trajectory_interval=100.0"])

    def burn_in(self, scene: str) -> float:
        """Start of the statistics window of an ensemble scene (at most a quarter of the run)."""
        return min(BURN_IN[scene], 0.25 * self.mode.durations[scene])

    @cached_property
    def steady_positions(self) -> np.ndarray:
        """(N, 3) float64 vertex positions in the excitation-free steady state at p0 = 0.1 (the
        last frame of :meth:`relaxation`), length units."""
        return self.relaxation().frames[-1]

    @cached_property
    def partners(self) -> list[int]:
        """Fig. 7's triangles j = 1..5 for triangle 0, by centroid distance r_0j in the steady
        state: the nearest sharing a side, the nearest sharing only a vertex, two at a third and
        two thirds of the way from there to the farthest, and the farthest."""
        net, r = self.network, self.network.triangle_centroid_distances(0, self.steady_positions)
        side, vertex = net.triangle_side_neighbors(0), net.triangle_vertex_neighbors(0)
        j1, j2, j5 = int(side[np.argmin(r[side])]), int(vertex[np.argmin(r[vertex])]), int(np.argmax(r))
        j3, j4 = (int(np.argmin(np.abs(r - (r[j2] + f * (r[j5] - r[j2]))))) for f in (1 / 3, 2 / 3))
        return [j1, j2, j3, j4, j5]

    @property
    def trace_window(self) -> tuple[float, float]:
        """Time window of Fig. 6's spring trace in the periodic run."""
        start = min(30.0, 0.25 * self.mode.durations["periodic"])
        return start, min(start + 60.0, self.mode.durations["periodic"])

    @cached_property
    def traced_spring(self) -> int:
        """Fig. 6's spring: the one excited nearest the middle of :attr:`trace_window` in the
        periodic schedule of seed 1."""
        scene = load_scene("periodic", ["run.seed=1", f"run.duration={self.mode.durations['periodic']!r}"])
        onsets = excitation_onsets(scene, self.network.n_springs)
        return int(onsets[np.argmin(np.abs(onsets[:, 0] - np.mean(self.trace_window))), 1])

    # the current figure's record
    def save(self, fig, name: str) -> Path:
        """Save a matplotlib figure as ``<out>/<name>.png``."""
        return self._add(plotting.save(fig, self.out / f"{name}.png"))

    def csv(self, name: str, **columns: np.ndarray) -> Path:
        """Write equal-length columns to ``<out>/<name>.csv`` (header: the keyword names)."""
        data = np.column_stack([np.asarray(v, dtype=np.float64) for v in columns.values()])
        path = self.out / f"{name}.csv"
        np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt="%.8g")
        return self._add(path)

    def add_file(self, path: Path) -> Path:
        """Record another output file (e.g. a movie)."""
        return self._add(path)

    def _add(self, path: Path) -> Path:
        self.result.files.append(path)
        return path

    def claim(self, claim: str, paper: str, ours: str, holds: bool, why: str) -> None:
        """Record a verdict on one claim of the paper."""
        self.result.claims.append(Claim(claim, paper, ours, bool(holds), why))

    def compare(self, claim: str, paper: float, ours: Estimate, tolerance: float = 0.25) -> None:
        """Record a number of the paper against an estimate: holds within ``tolerance`` (relative)."""
        deviation = ours.mean / paper - 1
        self.claim(claim, f"{paper:g}", str(ours), abs(deviation) <= tolerance,
                   f"{100 * deviation:+.2g} % from the paper's value (target: within {100 * tolerance:g} %)")

    def claim_paired(self, claim: str, paper: str, these: list[Response], those: list[Response], attribute: str,
                     sign: int, context: str = "") -> None:
        """Record a comparison of two single-excitation variants spring class by spring class: holds
        when ``these`` minus ``those`` has the ``sign`` for every class (:meth:`Estimate.clearly`);
        ``context`` is added to the reason."""
        a, b = (estimate([getattr(r, attribute) for r in rs]) for rs in (these, those))
        difference = estimate(np.subtract(a.values, b.values))
        self.claim(claim, paper, f"{attribute} {a} vs {b}", difference.clearly(sign),
                   f"difference per class: {self.per_class(difference.values, '+.3g')}{context}")

    def note(self, text: str) -> None:
        """Add a paragraph to the figure's section of the report."""
        self.result.notes.append(text)


