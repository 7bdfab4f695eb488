"""The size study (issue 13): does the area's decay time grow with N while a spring's stays put?

For icosphere and Voronoi shells of N = 92 ... 10^4 vertices, matched to the paper's fullerene:

- mean rest length 1.388 (the fullerene's): icosphere radius = 1.388 / (mean edge of the unit
  icosphere); Voronoi shells are scaled so by default;
- mean spring tension at p0: the Laplace law gives a membrane tension p R / 2, so the pressure
  is scaled with the shell's mean ground-state radius, p0(N) = 0.1 x R_C60 / R_N;
- excitations per spring and time: non-periodic intervals uniform in [0, 2 x 270 / M] (the
  paper's [0, 2] for its M = 270 springs), t_r = 1.

Times scale with the shell: the overdamped inflation of a shell of radius R (friction zeta per
vertex against a pressure force of order p l^2) takes a time proportional to R^2 (the paper's
fullerene reaches its plateau in 40-50 time units; a 642-vertex shell after 100 had not: its
area then grew by 70 % during the run). So equilibration and run length are multiples of
T_N = (R_N / R_C60)^2: ``EQUILIBRATE`` x T_N, then ``DURATION`` x T_N.

Measured per shell, with error bars from replicas (native engine, Reference platform, double):

- tau_A: the decay time of C_AA (Eq. 11) of each replica's area series (R_A replicas), fitted
  to e^-1 (:func:`openmm_shell.analysis.fit_decay_time`); mean +- standard error over replicas;
- the single excited spring: R_S replicas, each exciting one random spring once (t_r = 1); the
  spring's recovery time t_0.9 (its length back above 0.9 of its steady length after the minimum)
  and the decay time of the area dip it causes; mean +- standard error over replicas.

Writes ``size_study.csv`` and ``size_study.png`` into the output folder (default
``docs/figures``). ``--quick`` runs the smallest sizes only (a smoke test).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from openmm_shell import analysis
from openmm_shell.analysis.ensembles import ensemble_series
from openmm_shell.model.network import ShellNetwork, fullerene, icosphere
from openmm_shell.model.voronoi import fullerene_mean_rest_length, voronoi_shell
from openmm_shell.run.runner import run_scene
from openmm_shell.run.scenes import load_scene, scene_network
from openmm_shell.run.schedules import replica_onsets
from openmm_shell.tools.output import pyplot, write_csv

EQUILIBRATE, DURATION, R_AREA, R_SPRING = 150.0, 300.0, 4, 4
#: The largest shells get fewer replicas and shorter runs (in units of T_N): what 2 shared cores allow.
LARGE_VERTICES, LARGE_DURATION, LARGE_REPLICAS = 2000, 120.0, 3
ICOSPHERE_SUBDIVISIONS = (2, 3, 4)  # 162, 642, 2562 vertices
VORONOI_CELLS = (55, 215, 855)  # 3C - 4 = 161, 641, 2561 vertices
LLOYD_ITERATIONS, VORONOI_SEED = 5, 1


def mean_radius(network: ShellNetwork) -> float:
    return float(np.linalg.norm(network.positions - network.positions.mean(axis=0), axis=1).mean())


def shells(quick: bool) -> list[tuple[str, dict, ShellNetwork]]:
    """(topology, [network] section, network) of every shell of the study."""
    out = [("fullerene", {"kind": "fullerene"}, fullerene())]
    for s in ICOSPHERE_SUBDIVISIONS[: 1 if quick else None]:
        radius = fullerene_mean_rest_length() / float(icosphere(s, 1.0).rest_lengths.mean())
        out.append(("icosphere", {"kind": "icosphere", "subdivisions": s, "radius": radius}, icosphere(s, radius)))
    for cells in VORONOI_CELLS[: 1 if quick else None]:
        section = {"kind": "voronoi", "cells": cells, "lloyd_iterations": LLOYD_ITERATIONS, "seed": VORONOI_SEED}
        out.append(("voronoi", section, voronoi_shell(cells, LLOYD_ITERATIONS, VORONOI_SEED)))
    return out


def matched(section: dict, network: ShellNetwork, pressure: float, scale: float, dt: float = 0.01) -> dict:
    """The scene common to both measurements: the network, p0(N), the matched excitation rate,
    equilibration EQUILIBRATE x T_N (``scale``), time step ``dt``."""
    return {"network": section, "pressure": {"value": pressure},
            "integrator": {"platform": "Reference", "engine": "native", "dt": dt},
            "run": {"equilibrate": EQUILIBRATE * scale, "checkpoint_interval": 0.0, "checkpoint_wall": 0.0},
            "excitations": {"mode": "nonperiodic", "interval_range": [0.0, 2.0 * 270 / network.n_springs]}}


def area_decay(scene: dict, out: Path, scale: float, large: bool) -> dict[str, float]:
    """tau_A mean and its standard error over replicas; the steady area (t = 0) over the ground
    state's, and the mean area of the run over the steady area (excitations contract it)."""
    duration, replicas = (LARGE_DURATION, LARGE_REPLICAS) if large else (DURATION, R_AREA)
    scene = {**scene, "run": {**scene["run"], "duration": duration * scale, "replicas": replicas, "seed": 11}}
    summary = run_scene(scene, out, overwrite=True, progress=False)
    times, areas = ensemble_series(out, "area")
    fit, _ = analysis.decay_time_with_error(list(areas), float(times[1] - times[0]), max_lag=int(40 * scale / 0.1))
    ground = scene_network(load_scene(scene)).total_area()
    return {"tau_A": fit.tau, "tau_A_err": fit.stderr, "replicas_A": replicas, "duration_A": duration * scale,
            "steady_over_ground": float(np.mean(summary["steady_area"]) / ground),
            "mean_over_steady": float((areas.mean(axis=1) / areas[:, 0]).mean())}


def single_spring(scene: dict, network: ShellNetwork, out: Path, scale: float) -> dict[str, float]:
    """Recovery time t_0.9 of a singly excited spring and decay time of its area dip (a run of
    max(15, 20 T_N)), mean +- error."""
    scene = {**scene, "excitations": {"mode": "single", "start": 0.0},
             "run": {**scene["run"], "duration": max(15.0, 20.0 * scale), "replicas": R_SPRING, "seed": 21},
             "output": {"interval": 0.02}}
    springs = [int(o[0, 1]) for o in replica_onsets(load_scene(scene), network.n_springs)]
    scene["output"]["springs"] = sorted(set(springs))
    run_scene(scene, out, overwrite=True, progress=False)
    recovery, dip_tau = [], []
    t, areas = ensemble_series(out, "area")
    for r, spring in enumerate(springs):
        _, lengths = ensemble_series(out, f"l_{spring}")
        lbar = lengths[r] / lengths[r, 0]
        i = int(np.argmin(lbar))
        back = np.flatnonzero((t > t[i]) & (lbar > 0.9))
        recovery.append(t[back[0]] if back.size else np.nan)
        dip = 1 - areas[r] / areas[r, 0]
        j = int(np.argmax(dip))
        try:
            dip_tau.append(analysis.fit_decay_time(t[j:] - t[j], dip[j:] / dip[j], threshold=0.1).tau)
        except ValueError:  # no dip that decays (the area drifts more than the excitation moves it)
            dip_tau.append(np.nan)
    return {"t09": float(np.nanmean(recovery)), "t09_err": _stderr(recovery),
            "dip_tau": float(np.nanmean(dip_tau)) if np.isfinite(dip_tau).any() else np.nan,
            "dip_tau_err": _stderr(dip_tau)}


def _stderr(values: list[float]) -> float:
    """Standard error of the mean of the finite values (nan below two)."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.std(x, ddof=1) / np.sqrt(len(x))) if len(x) > 1 else float("nan")


def plot(rows: list[dict], path: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2), constrained_layout=True)
    for topology, marker in (("icosphere", "o"), ("voronoi", "s"), ("fullerene", "*")):
        sel = [r for r in rows if r["topology"] == topology]
        n = [r["vertices"] for r in sel]
        axes[0].errorbar(n, [r["tau_A"] for r in sel], [r["tau_A_err"] for r in sel], marker=marker, label=topology,
                         capsize=3)
        axes[1].errorbar(n, [r["t09"] for r in sel], [r["t09_err"] for r in sel], marker=marker, label=topology,
                         capsize=3)
    axes[0].set(xscale="log", yscale="log", xlabel="vertices N", ylabel=r"$\tau_A$ (decay of $C_{AA}$)")
    axes[1].set(xscale="log", xlabel="vertices N", ylabel=r"excited spring: $t_{0.9}$", ylim=(0, 3))
    axes[0].legend()
    fig.savefig(path, dpi=150)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/figures")
    parser.add_argument("--quick", action="store_true", help="smallest sizes only")
    parser.add_argument("--runs", help="folder for the run directories (default: a temporary one)")
    parser.add_argument("--dt", type=float, default=0.01,
                        help="time step (0.005 for Voronoi shells: their sliver triangles diverged at 0.01)")
    parser.add_argument("--min-vertices", type=int, default=0, help="leave out smaller shells")
    parser.add_argument("--max-vertices", type=int, default=10**9, help="leave out larger shells")
    parser.add_argument("--topologies", nargs="+", default=["fullerene", "icosphere", "voronoi"],
                        help="which shells to run (default all three)")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = Path(args.runs or tempfile.mkdtemp(prefix="size_study_"))
    radius_c60 = mean_radius(fullerene())
    rows = []
    for topology, section, network in shells(args.quick):
        if topology not in args.topologies or not args.min_vertices <= network.n_vertices <= args.max_vertices:
            continue
        began = time.process_time()
        pressure = 0.1 * radius_c60 / mean_radius(network)
        scale = (mean_radius(network) / radius_c60) ** 2
        scene = matched(section, network, pressure, scale, args.dt)
        area = area_decay(scene, runs / "area", scale, network.n_vertices > LARGE_VERTICES)
        spring = single_spring(scene, network, runs / "spring", scale)
        rows.append({"topology": topology, "vertices": network.n_vertices, "springs": network.n_springs,
                     "p0": pressure, "T_N": scale, "dt": args.dt, "interval_mean": 270 / network.n_springs,
                     **area, **spring,
                     "cpu_seconds": time.process_time() - began})
        print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in rows[-1].items()}, flush=True)
        write_csv(out / "size_study.csv", rows)  # each shell's row as soon as it is measured
    write_csv(out / "size_study.csv", rows)
    plot(rows, out / "size_study.png")
    print(f"wrote {out / 'size_study.csv'}, {out / 'size_study.png'}")


if __name__ == "__main__":
    main()
