"""Every figure of the paper regenerated from this package's runs, and the reproduction report.

``openmm-shell figures [--quick] [--out DIR]`` runs the figure scripts ``examples/<name>.py``
(one per figure of the paper and its supplement, see :data:`FIGURES`) and writes
``REPRODUCTION.md``: each figure with, for every number or claim of the paper, the paper's
value, this package's value with its uncertainty over independent seeds, and a verdict computed
from the numbers.

The scripts share what lives here: run modes (:data:`MODES`), a run cache in which a scene with
its overrides is run once through :class:`~openmm_shell.run.runner.ShellRun` and reused by every figure
(:class:`RunCache`), the logs of a run (:class:`RunData`), the canonical runs of the figures
(:class:`FigureContext`), estimates over seeds and claims (:class:`Estimate`, :class:`Claim`),
and the single-excitation measurements used by Figs. 2, S3 and S4 (:func:`excitation_response`).
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import importlib.util
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from types import ModuleType

import numpy as np

from openmm_shell import analysis
from openmm_shell.analysis import plotting
from openmm_shell.model.network import ShellNetwork
from openmm_shell.run.guards import BlowUpError
from openmm_shell.run.runner import resumed_run, start_run, versions
from openmm_shell.run.scenes import dump_scene, load_scene, scene_network
from openmm_shell.run.schedules import excitation_onsets

HELP = "regenerate every figure of the paper and REPRODUCTION.md (runs are cached and reused)"
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: The figure scripts in report order: examples/<name>.py.
FIGURES = ("fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig7",
           "figS1", "figS2", "figS3", "figS4", "figS5", "figS6", "figS7", "movieM1")
#: Scenes run with several seeds (independent excitation schedules) for statistics.
ENSEMBLES = ("periodic", "nonperiodic", "feedback-negative", "feedback-positive")
#: Time after the first excitation left out of statistics: about five area decay times (the
#: paper's 6, 3.5 and 33.4), so that the area has forgotten its excitation-free start.
BURN_IN = {"periodic": 30.0, "nonperiodic": 30.0, "feedback-negative": 30.0, "feedback-positive": 200.0}


@dataclass(frozen=True)
class Mode:
    """How long and how many runs a figure set uses.

    Attributes
    ----------
    name : str
    seeds : int
        Independent excitation schedules (run.seed = 1..seeds) per ensemble scene.
    durations : dict
        Ensemble scene name -> run.duration, time units.
    single_classes : int
        Single-excitation runs per scene: one spring of each of the first ``single_classes``
        rest-length classes (all springs of a class are equivalent by the icosahedral symmetry).
    single_duration, single_equilibrate : float
        run.duration and run.equilibrate of single-excitation runs, time units (the longer
        equilibration makes the p0 = 0.05 and m = 2 steady states exact to 1e-5).
    movie_frames : int
        Frames of movie M1 (0.2 time units apart).
    why : str
        Why these lengths suffice, for the report.
    """

    name: str
    seeds: int
    durations: dict[str, float]
    single_classes: int
    single_duration: float
    single_equilibrate: float
    movie_frames: int
    why: str


MODES = {
    "smoke": Mode("smoke", 2, dict.fromkeys(ENSEMBLES, 60.0), 2, 8.0, 100.0, 4,
                  "Tiny runs that exercise the code (tests); the numbers mean nothing."),
    "quick": Mode("quick", 3, {"periodic": 500.0, "nonperiodic": 1200.0, "feedback-negative": 600.0,
                               "feedback-positive": 2000.0}, 4, 20.0, 200.0, 30,
                  "Each run lasts about 170-200 area decay times (60 for positive feedback, whose decay "
                  "time is 33.4): the auto-correlation near its decay time then has a statistical error "
                  "of about sqrt(tau_c/T), 7-13 % per run, and the spread over seeds is the error bar. "
                  "About 3-5 minutes on 2 cores."),
    "full": Mode("full", 4, {"periodic": 1e4, "nonperiodic": 3e4, "feedback-negative": 1e4,
                             "feedback-positive": 1e5}, 4, 30.0, 200.0, 300,
                 "Each run lasts about 3000 area decay times (5000 without feedback): the error of the "
                 "auto-correlation near its decay time, about sqrt(tau_c/T), is 2 % per run; 4 seeds give the "
                 "error bar (the paper used one run "
                 "of 9e5 time units). About 2.5 hours single-threaded on the Reference platform."),
}


# --- runs -------------------------------------------------------------------------------------
class RunData:
    """The files of one run in the cache (finished or stopped by a guard).

    Columns of ``area.csv`` are read on first use; ``bar(name)`` normalises a column by its value
    at t = 0, the excitation-free steady state (bar-A = A/A_s, bar-a = a/a_s, bar-l = l/l_s).
    """

    def __init__(self, directory: Path) -> None:
        self.dir = directory
        self.summary = json.loads((directory / "summary.json").read_text())
        self.scene = load_scene(directory / "scene.toml")

    @property
    def failed(self) -> bool:
        """True when a guard stopped the run (``summary['error']`` says why)."""
        return self.summary["status"] != "completed"

    @property
    def seed(self) -> int:
        return self.scene["run"]["seed"]

    @cached_property
    def table(self) -> dict[str, np.ndarray]:
        """``area.csv`` as column name -> (n_rows,) float64 array."""
        path = self.dir / "area.csv"
        with path.open() as handle:
            names = handle.readline().strip().split(",")
        values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        return {name: values[:, k] for k, name in enumerate(names)}

    @property
    def time(self) -> np.ndarray:
        """(n_rows,) sample times of ``area.csv``, time units."""
        return self.table["time"]

    def bar(self, column: str) -> np.ndarray:
        """(n_rows,) column over its value at t = 0, dimensionless."""
        return analysis.normalised(self.table[column], self.table[column][0])

    def after(self, start: float) -> np.ndarray:
        """(n_rows,) bool mask of the samples at time >= ``start``."""
        return self.time >= start

    @cached_property
    def frames(self) -> np.ndarray:
        """(n_frames, N, 3) float64 positions of ``trajectory.dcd``, length units (nm)."""
        import mdtraj

        sys.stdout.flush()
        saved, devnull = os.dup(1), os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)  # mdtraj's DCD plugin prints format notes on the C-level stdout
        try:
            xyz = mdtraj.load_dcd(str(self.dir / "trajectory.dcd"), top=str(self.dir / "topology.pdb")).xyz
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            os.close(devnull)
        return xyz.astype(np.float64)

    @cached_property
    def onsets(self) -> tuple[np.ndarray, np.ndarray]:
        """Excitation onsets from ``events.csv`` (``excite`` and ``extend`` rows): (K,) float64
        times and (K,) int64 springs; empty when the run had no excitations."""
        path = self.dir / "events.csv"
        if not path.exists() or len(path.read_text().splitlines()) < 2:
            return np.empty(0), np.empty(0, dtype=np.int64)
        rows = np.loadtxt(path, delimiter=",", skiprows=1, dtype=str, ndmin=2)
        onset = rows[:, 2] != "restore"
        return rows[onset, 0].astype(np.float64), rows[onset, 1].astype(np.int64)


#: The modules whose code decides what a run computes; their source is part of a cached run's key.
RUN_MODULES = ("network", "forces", "integrator", "excitations", "reporters", "run", "scenes")


def _code_digest() -> str:
    package = Path(__file__).parent
    return hashlib.sha256(b"".join((package / f"{m}.py").read_bytes() for m in RUN_MODULES)).hexdigest()


class RunCache:
    """Runs scenes once: a scene with its overrides is run into ``root/<scene>-<hash>`` where the
    hash is that of the resolved scene and of the source of :data:`RUN_MODULES` (so changed
    defaults or a changed engine run again), resumed from its checkpoint if it was interrupted,
    and read back from there afterwards.

    A run stopped by a guard (:class:`~openmm_shell.run.guards.BlowUpError`) is a result too:
    its logs up to the stop are returned with ``failed`` set and the error in its summary.
    """

    def __init__(self, root: Path, log: Callable[[str], None] = print) -> None:
        self.root, self.log = Path(root), log
        self.requested: list[RunData] = []
        self.code = _code_digest()

    def run(self, scene: str, overrides: Sequence[str] = ()) -> RunData:
        """The run of built-in ``scene`` with ``--set``-style ``overrides``, running it if needed."""
        resolved = load_scene(scene, list(overrides))
        key = hashlib.sha256((dump_scene(resolved) + self.code).encode()).hexdigest()[:12]
        directory = self.root / f"{scene}-{key}"
        if not (directory / "summary.json").exists():
            self.log(f"      run {scene} {' '.join(overrides)}")
            try:
                if (directory / "checkpoint.json").exists():
                    resumed_run(directory, progress=False).run()
                else:
                    start_run(resolved, directory, overwrite=True, progress=False).run()
            except BlowUpError as exc:
                self.log(f"      stopped by a guard: {exc}")
        data = RunData(directory)
        self.requested.append(data)
        return data


# --- estimates and claims ---------------------------------------------------------------------
def pm(mean: float, stderr: float) -> str:
    """``mean ± stderr`` rounded to two significant digits of the error (``mean`` alone when the
    error is zero or unknown)."""
    if not np.isfinite(mean):
        return "n/a"
    if not np.isfinite(stderr) or stderr <= 1e-9 * abs(mean):
        return f"{mean:.5g}"
    digits = max(0, 1 - int(np.floor(np.log10(stderr))))
    return f"{mean:.{digits}f} ± {stderr:.{digits}f}"


@dataclass(frozen=True)
class Estimate:
    """A quantity measured once per independent run (seed): mean and standard error."""

    values: tuple[float, ...]

    @property
    def mean(self) -> float:
        return float(np.mean(self.values))

    @property
    def stderr(self) -> float:
        """std over runs (ddof=1) / sqrt(R); nan for one run."""
        n = len(self.values)
        return float(np.std(self.values, ddof=1) / np.sqrt(n)) if n > 1 else float("nan")

    def __str__(self) -> str:
        n = len(self.values)
        return pm(self.mean, self.stderr) + (f" ({n} runs)" if n > 1 else "")

    def clearly(self, sign: int) -> bool:
        """True when every run has the ``sign`` (+1/-1) and the mean is 2 standard errors from 0."""
        v = sign * np.asarray(self.values)
        return bool(np.all(v > 0) and (len(v) < 2 or v.mean() > 2 * self.stderr))


def estimate(values: Sequence[float]) -> Estimate:
    """An :class:`Estimate` from one value per run."""
    return Estimate(tuple(float(v) for v in values))


@dataclass(frozen=True)
class Claim:
    """One number or statement of the paper checked against this package's runs."""

    claim: str
    paper: str
    ours: str
    holds: bool
    why: str


@dataclass
class FigureResult:
    """What one figure script produced: files, claims, notes, the runs it used, its wall time."""

    name: str
    title: str
    files: list[Path] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    runs: list[RunData] = field(default_factory=list)
    seconds: float = 0.0
    error: str | None = None


# --- the shared runs of the figures -------------------------------------------------------------
class FigureContext:
    """What figure scripts are given: the mode, the run cache, the canonical runs and the current
    figure's record (:meth:`save`, :meth:`csv`, :meth:`claim`, :meth:`note` add to it).

    The ensemble runs are the same for every figure that uses them (one non-periodic run per
    seed serves Figs. 3, 7, S5, S6 and S7), logging what all those figures need.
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
        """The runs of an ensemble scene (:data:`ENSEMBLES`), one per seed."""
        return [self.run(scene, self.ensemble_overrides(scene, seed)) for seed in range(1, self.mode.seeds + 1)]

    def ensemble_overrides(self, scene: str, seed: int) -> list[str]:
        """Seed, duration and logged columns of an ensemble run: the triangles of Fig. 7 (no
        feedback) or triangle 0 (feedback), the traced spring of Fig. 6 (periodic)."""
        overrides = [f"run.seed={seed}", f"run.duration={self.mode.durations[scene]!r}"]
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


# --- single-excitation measurements (Figs. 2, S3, S4) ------------------------------------------
@dataclass(frozen=True)
class Response:
    """The response to one excitation at t = 0 (lengths and areas normalised by the steady state).

    Attributes
    ----------
    spring : int
        The excited spring.
    l_min, t_min : float
        Minimum of its bar-l and when (time units).
    l_shoulder : float
        bar-l at t = 1.
    shoulder : bool
        Whether bar-l levels off before t = 1: its mean slope over [0.8, 1] is below a quarter of
        its steepest recoil between t_min and 1.
    t_90 : float
        First time after t_min with bar-l > 0.9 (nan if never).
    area_depth, t_area_min : float
        Depth 1 - min bar-A of the total area's dip and when.
    t_area_90 : float
        First time after t_area_min at which the area has recovered 90 % of its dip (nan if never).
    tau_area : float
        Decay time of the area's recovery, 1 - bar-A ~ exp(-(t - t_area_min) / tau_area), fitted
        down to 10 % of the dip (:func:`~openmm_shell.analysis.fit_decay_time`; nan if too short).
    """

    spring: int
    l_min: float
    t_min: float
    l_shoulder: float
    shoulder: bool
    t_90: float
    area_depth: float
    t_area_min: float
    t_area_90: float
    tau_area: float


def _first_time(t: np.ndarray, condition: np.ndarray) -> float:
    hits = np.flatnonzero(condition)
    return float(t[hits[0]]) if hits.size else float("nan")


def excitation_response(run: RunData) -> Response:
    """Measure :class:`Response` on a single-excitation run that logged the excited spring."""
    t, spring = run.time, int(run.onsets[1][0])
    lbar = run.bar(f"l_{spring}")
    i = int(np.argmin(lbar))
    recoil = np.gradient(lbar, t)[(t >= t[i]) & (t <= 1.0)].max(initial=0.0)
    late = (np.interp(1.0, t, lbar) - np.interp(0.8, t, lbar)) / 0.2
    dip = 1 - run.bar("area")
    j = int(np.argmax(dip))
    try:
        tau = analysis.fit_decay_time(t[j:] - t[j], dip[j:] / dip[j], threshold=0.1).tau
    except ValueError:
        tau = float("nan")
    return Response(spring, float(lbar[i]), float(t[i]), float(np.interp(1.0, t, lbar)), bool(late < 0.25 * recoil),
                    _first_time(t, (t > t[i]) & (lbar > 0.9)), float(dip[j]), float(t[j]),
                    _first_time(t, (t > t[j]) & (dip < 0.1 * dip[j])), float(tau))


def compare_single_excitations(ctx: FigureContext, name: str,
                               variants: dict[str, tuple[str, ...]]) -> dict[str, list[Response]]:
    """Figs. S3 and S4: (a) bar-l of the excited spring and (b) bar-A after a single excitation, for
    ``variants`` (label -> scene name and overrides), drawn for the first spring class; writes
    ``<name>.png`` and ``<name>.csv`` and returns each variant's responses, one per spring class."""
    runs = {label: ctx.single(*spec) for label, spec in variants.items()}
    responses = {label: [excitation_response(r) for r in rs] for label, rs in runs.items()}
    fig, axes = plotting.new_figure(2, 1, width=3.2, height=2.5)
    t = next(iter(runs.values()))[0].time
    columns = {"time": t}
    for k, ((label, rs), color) in enumerate(zip(runs.items(), plotting.COLORS, strict=False)):
        spring = responses[label][0].spring
        columns[f"lbar_{k}"], columns[f"Abar_{k}"] = rs[0].bar(f"l_{spring}"), rs[0].bar("area")
        axes[0].plot(t, columns[f"lbar_{k}"], color=color, label=label)
        axes[1].plot(t, columns[f"Abar_{k}"], color=color, label=label)
    axes[0].set_xlim(0, min(6.0, t[-1]))
    for ax, y, panel in zip(axes, ("lbar", "Abar"), "ab", strict=True):
        plotting.label(ax, "t", y, panel)
        ax.legend()
    ctx.save(fig, name)
    ctx.csv(name, **columns)
    ctx.note(f"Columns of {name}.csv: " + ", ".join(f"{k} = {label}" for k, label in enumerate(variants)) + ".")
    return responses


# --- total-area statistics of ensembles (Figs. 3, 4) ---------------------------------------------
def skewness(x: np.ndarray) -> float:
    """Sample skewness <(x - m)^3> / <(x - m)^2>^(3/2) of a (n,) series: > 0 for a tail toward high values."""
    d = np.asarray(x, dtype=np.float64) - np.mean(x)
    return float(np.mean(d**3) / np.mean(d**2) ** 1.5)


@dataclass(frozen=True)
class AreaStatistics:
    """bar-A of one ensemble scene after its burn-in, with per-seed statistics.

    Attributes
    ----------
    series : list of (n_r,) float64 arrays, one per seed, sampled every ``dt`` time units
    max_lag : int, largest lag of the correlations, samples
    mean, std, skewness : Estimate of the time mean, standard deviation and skewness of bar-A
    tau : Estimate of the decay time of C_AA (Eq. 11), time units (nan where it does not decay)
    long_lag_rms : Estimate of the RMS of C_AA over the second half of the lags (oscillation
        that does not decay)
    """

    series: list[np.ndarray]
    dt: float
    max_lag: int
    mean: Estimate
    std: Estimate
    skewness: Estimate
    tau: Estimate
    long_lag_rms: Estimate


def area_statistics(ctx: FigureContext, scene: str, max_lag: int) -> AreaStatistics:
    """:class:`AreaStatistics` of an ensemble scene, correlations up to ``max_lag`` samples."""
    runs = ctx.ensemble(scene)
    series = [r.bar("area")[r.after(ctx.burn_in(scene))] for r in runs]
    dt = runs[0].scene["output"]["interval"]
    try:
        taus = analysis.decay_time_with_error(series, dt, max_lag)[1]
    except ValueError:  # too short to decay (smoke runs)
        taus = [float("nan")] * len(series)
    rms = [np.sqrt(np.mean(analysis.autocorrelation(x, max_lag)[max_lag // 2:] ** 2)) for x in series]
    return AreaStatistics(series, dt, max_lag, estimate([x.mean() for x in series]),
                          estimate([x.std() for x in series]), estimate([skewness(x) for x in series]),
                          estimate(taus), estimate(rms))


def plot_area_comparison(ctx: FigureContext, name: str, scenes: dict[str, str],
                         window: float = 300.0) -> dict[str, AreaStatistics]:
    """Figs. 3 and 4: (a) bar-A(t) of seed 1 over the first ``window`` time units, (b) PDF and (c)
    C_AA(tau) pooled over seeds (bands: standard error), for ensembles ``scenes`` (label ->
    scene); writes ``<name>.png`` and ``<name>a/b/c.csv`` and returns the statistics per label."""
    runs = {label: ctx.ensemble(scene) for label, scene in scenes.items()}
    dt = next(iter(runs.values()))[0].scene["output"]["interval"]
    shortest = min(min(r.after(ctx.burn_in(s)).sum() for r in runs[k]) for k, s in scenes.items())
    max_lag = int(min(100.0 / dt, shortest // 2))
    stats = {label: area_statistics(ctx, scene, max_lag) for label, scene in scenes.items()}
    n_window = min(int(round(window / dt)) + 1, *(len(r[0].time) for r in runs.values()))
    fig, axes = plotting.new_figure(3, 1, width=3.0, height=2.5)
    series_csv = {"time": next(iter(runs.values()))[0].time[:n_window]}
    pdf_csv, acf_csv = {}, {"tau": dt * np.arange(max_lag + 1)}
    for (label, s), color in zip(stats.items(), plotting.COLORS, strict=False):
        series_csv[f"Abar_{label}"] = runs[label][0].bar("area")[:n_window]
        axes[0].plot(series_csv["time"], series_csv[f"Abar_{label}"], color=color, label=label, linewidth=0.6)
        centers, density, se = analysis.pooled_pdf(s.series, bins=60)
        plotting.band(axes[1], centers, density, se, color, label)
        pdf_csv.update({f"Abar_{label}": centers, f"pdf_{label}": density, f"pdf_se_{label}": se})
        c, c_se = analysis.pooled_autocorrelation(s.series, max_lag)
        plotting.band(axes[2], acf_csv["tau"], c, c_se, color, label)
        acf_csv.update({f"CAA_{label}": c, f"CAA_se_{label}": c_se})
    axes[2].axhline(0, color="grey", linewidth=0.5)
    for ax, x, y, panel in zip(axes, ("t", "Abar", "tau"), ("Abar", "pdf", "CAA"), "abc", strict=True):
        plotting.label(ax, x, y, panel)
        ax.legend()
    ctx.save(fig, name)
    ctx.csv(f"{name}a", **series_csv)
    ctx.csv(f"{name}b", **pdf_csv)
    ctx.csv(f"{name}c", **acf_csv)
    return stats


# --- running the scripts and the report ------------------------------------------------------------
def run_figure(name: str, make: Callable[[FigureContext], None], ctx: FigureContext,
               catch: bool = False) -> FigureResult:
    """Run one figure script's ``make(ctx)`` and return its record; with ``catch``, an exception
    is recorded in ``error`` instead of raised (the command goes on with the other figures)."""
    doc = (sys.modules[make.__module__].__doc__ or name).strip()
    ctx.result = result = FigureResult(name, doc.split("\n\n")[0].replace("\n", " "))
    first, started = len(ctx.cache.requested), time.perf_counter()
    try:
        with plotting.style():
            make(ctx)
    except Exception as exc:  # a broken figure must not hide the others
        if not catch:
            raise
        result.error = f"{type(exc).__name__}: {exc}"
    result.seconds = time.perf_counter() - started
    result.runs = list({r.dir: r for r in ctx.cache.requested[first:]}.values())
    return result


def _mode_arguments(parser: argparse.ArgumentParser, out: str) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--quick", action="store_true",
                       help="short runs, about 4 minutes in all (default: full mode, about 2.5 hours)")
    group.add_argument("--smoke", action="store_true", help="tiny runs that only exercise the code (tests)")
    parser.add_argument("--out", default=out, help=f"directory for the PNG and CSV files (default {out})")
    parser.add_argument("--cache", default="runs/figures", help="run cache directory (default runs/figures)")


def _mode_of(args: argparse.Namespace) -> Mode:
    return MODES["quick" if args.quick else "smoke" if args.smoke else "full"]


def run_script(make: Callable[[FigureContext], None], argv: list[str] | None = None) -> int:
    """Entry point of a figure script: ``python examples/<name>.py [--quick] [--out DIR]``
    (default: full mode, hours for the ensemble figures)."""
    module = sys.modules[make.__module__]
    name = Path(module.__file__).stem
    parser = argparse.ArgumentParser(prog=f"{name}.py", description=(module.__doc__ or "").strip().split("\n\n")[0])
    _mode_arguments(parser, "out/figures")
    args = parser.parse_args(argv)
    ctx = FigureContext(_mode_of(args), Path(args.out), RunCache(Path(args.cache)))
    result = run_figure(name, make, ctx)
    for claim in result.claims:
        print(f"{'holds' if claim.holds else 'DOES NOT HOLD'}: {claim.claim}: paper {claim.paper}, "
              f"here {claim.ours} ({claim.why})")
    print("wrote " + ", ".join(str(f) for f in result.files))
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell figures``."""
    _mode_arguments(parser, "docs/figures")
    parser.add_argument("--report", default="REPRODUCTION.md", help="report path (default REPRODUCTION.md)")
    parser.add_argument("--only", nargs="+", choices=FIGURES, metavar="NAME",
                        help=f"only these figures, no report ({', '.join(FIGURES)})")


def load_script(name: str) -> ModuleType:
    """The figure script ``examples/<name>.py`` as a module (its ``make(ctx)`` draws the figure,
    its ``main(argv)`` is the script's entry point)."""
    path = EXAMPLES / f"{name}.py"
    if not path.is_file():
        raise FileNotFoundError(f"figure script {path} not found (the figures command needs a source checkout)")
    spec = importlib.util.spec_from_file_location(f"openmm_shell_figure_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def main(args: argparse.Namespace) -> int:
    """``openmm-shell figures``: every figure, one progress line each, then the report."""
    mode, names = _mode_of(args), args.only or FIGURES
    ctx = FigureContext(mode, Path(args.out), RunCache(Path(args.cache), log=lambda line: print(line, flush=True)))
    started, results = time.perf_counter(), []
    print(f"figures ({mode.name} mode) -> {ctx.out}, runs cached in {ctx.cache.root}", flush=True)
    for k, name in enumerate(names, 1):
        print(f"[{k:2d}/{len(names)}] {name} ...", flush=True)
        result = run_figure(name, load_script(name).make, ctx, catch=True)
        results.append(result)
        verdicts = sum(c.holds for c in result.claims)
        status = f"FAILED: {result.error}" if result.error else f"{verdicts}/{len(result.claims)} claims hold"
        print(f"[{k:2d}/{len(names)}] {name}: {result.seconds:.1f} s, {len(result.runs)} runs; {status}", flush=True)
    wall = time.perf_counter() - started
    if args.only:
        print(f"done in {wall:.0f} s (no report with --only)")
    else:
        write_report(Path(args.report), results, mode, wall)
        print(f"done in {wall:.0f} s; wrote {args.report}")
    return 1 if any(r.error for r in results) else 0


def write_report(path: Path, results: list[FigureResult], mode: Mode, wall: float) -> None:
    """Write the reproduction report (Markdown) for the figure ``results`` of a ``mode`` run."""
    claims = [(r, c) for r in results for c in r.claims]
    held = sum(c.holds for _, c in claims)
    v = versions()
    runs = {r.dir: r for result in results for r in result.runs}.values()
    engines = sorted({f"{r.summary['platform']} platform, {r.summary['precision']} precision" for r in runs})
    durations = ", ".join(f"{k} {d:g}" for k, d in mode.durations.items())
    full = MODES["full"]
    lines = [
        "# Reproduction of Maji & Rabin, *Network Model of Active Fluctuations of Thin Elastic Shells "
        "Swollen by Hydrostatic Pressure*",
        "",
        f"Generated by `openmm-shell figures{'' if mode.name == 'full' else ' --' + mode.name}` on "
        f"{datetime.date.today().isoformat()} in {wall / 60:.1f} minutes ({mode.name} mode; the production phases "
        f"of its {len(runs)} runs took {sum(r.summary['wall_seconds'] for r in runs) / 60:.1f} minutes when they were "
        "made, cached runs included); "
        "do not edit by hand, rerun the command. Every number below is computed from the runs listed at the end.",
        "",
        f"- Runs: OpenMM {v['openmm']}, {'; '.join(engines)}, dt = 0.01; openmm-shell {v['openmm_shell']}, "
        f"numpy {v['numpy']}, Python {v['python']} on {v['machine']}.",
        f"- Ensembles: {mode.seeds} independent seeds (excitation schedules) per scene; durations (time units): "
        f"{durations}; the first {', '.join(f'{d:g}' for d in BURN_IN.values())} time units after the first "
        "excitation (same order) are left out. " + mode.why,
        f"- Single excitations: one spring of each of {mode.single_classes} rest-length classes (every spring of a "
        "class is equivalent by the icosahedral symmetry, so these are all the distinct responses; the paper excited "
        f"one random spring), equilibrated {mode.single_equilibrate:g}, followed for {mode.single_duration:g} time "
        "units; their mean ± s.e. is a spread over classes, not a statistical error.",
        "- Uncertainties are mean ± standard error over the independent runs (std / sqrt(R)).",
        *([] if mode.name == "full" else [
            f"- Full mode (`openmm-shell figures`, no flag): {full.seeds} seeds of "
            + ", ".join(f"{k} {d:g}" for k, d in full.durations.items()) + f" time units. {full.why}"]),
        "",
        f"**{held} of {len(claims)} claims hold.** Those that do not:",
        "",
        *(f"- {r.name}, {c.claim}: {c.why}.".replace("<", "&lt;") for r, c in claims if not c.holds),
        *(f"- {r.name}: the figure script failed ({r.error})." for r in results if r.error),
        "",
        "| Figure | Claim | Paper | This package | Verdict |",
        "| --- | --- | --- | --- | --- |",
    ]
    lines += [_row(r.name, c.claim, c.paper, c.ours, _verdict(c)) for r, c in claims]
    for result in results:
        lines += ["", f"## {result.title}", ""]
        if result.error:
            lines += [f"**The figure script failed:** `{result.error}`", ""]
        links = {f: Path(os.path.relpath(f, path.parent)).as_posix() for f in result.files}
        lines += [f"![{f.stem}]({rel})" for f, rel in links.items() if f.suffix in (".png", ".gif")]
        other = [f"[{f.name}]({rel})" for f, rel in links.items() if f.suffix not in (".png", ".gif")]
        if other:
            lines += ["", "Data and media: " + ", ".join(other)]
        if result.claims:
            lines += ["", "| Claim | Paper | This package | Verdict |", "| --- | --- | --- | --- |"]
            lines += [_row(c.claim, c.paper, c.ours, _verdict(c)) for c in result.claims]
        lines += [x for note in result.notes for x in ("", note)]
        lines += ["", f"*{result.seconds:.0f} s, {len(result.runs)} runs.*"]
    lines += ["", "## Runs", "", "| Run directory | Overrides | Status | Steps/s | Wall s |",
              "| --- | --- | --- | --- | --- |"]
    for run in runs:
        s = run.summary
        status = "completed" if not run.failed else f"stopped at t = {s['final_time']:g}: {s['error']}"
        rate = f"{s['steps_per_second']:,.0f}" if s["steps_per_second"] else "-"
        lines.append(f"| `{run.dir.name}` | `{_overrides(run)}` | {status} | {rate} | {s['wall_seconds']:.1f} |")
    path.write_text("\n".join(lines) + "\n")


def _row(*cells: str) -> str:
    """A Markdown table row; ``|`` and ``<`` in the cells are escaped."""
    return "| " + " | ".join(c.replace("|", "\\|").replace("<", "&lt;") for c in cells) + " |"


def _verdict(claim: Claim) -> str:
    return f"holds: {claim.why}" if claim.holds else f"**does not hold**: {claim.why}"


def _overrides(run: RunData) -> str:
    """The keys of a run's scene that differ from its built-in scene, as --set items."""
    base = load_scene(run.dir.name.rsplit("-", 1)[0])
    return " ".join(f"{s}.{k}={v!r}".replace("'", "") for s, body in run.scene.items() for k, v in body.items()
                    if base[s][k] != v)
