"""``openmm-shell fdt SCENE --out DIR``: the fluctuation-dissipation test of a scene
(:func:`openmm_shell.analysis.fdt.fdt_study`): ``fdt.csv`` (the response d<V(t)>, C_VV(0) - C_VV(t)
and T_eff(t) with their errors), ``fdt.json`` (the study's settings and summary) and ``fdt.png``
(T_eff(t) against kT, and the two sides of the theorem)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

HELP = "fluctuation-dissipation test: volume response to a pressure step vs its autocorrelation, T_eff(t)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell fdt``."""
    parser.add_argument("scene", help="scene (a TOML path or a built-in name) on the native engine")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override a scene key (repeatable)")
    parser.add_argument("--replicas", type=int, default=16, help="replica pairs (default 16; sets run.replicas)")
    parser.add_argument("--dp", type=float, default=0.002, help="pressure step (default 0.002)")
    parser.add_argument("--cycles", type=int, default=4, help="response windows per replica (default 4)")
    parser.add_argument("--window", type=float, default=10.0, help="largest lag, time units (default 10)")
    parser.add_argument("--interval", type=float, default=0.5, help="lag step, time units (default 0.5)")
    parser.add_argument("--decorrelation", type=float, default=20.0,
                        help="time the replicas run apart before the first window (default 20)")


def plot(result, path: Path) -> Path:
    """T_eff(t) with its error band against kT (a), and 3 dp [C(0) - C(t)] beside kT d<V(t)> (b)."""
    from openmm_shell.analysis.plotting import band, label, new_figure, save, style

    with style():
        fig, (a, b) = new_figure(ncols=2)
        band(a, result.lags, result.T_eff, result.T_eff_error, "black", r"$T_\mathrm{eff}(t)$")
        if result.temperature > 0:
            a.axhline(result.temperature, color="red", linestyle="--", label=r"$k_BT$")
        label(a, "t", r"$T_\mathrm{eff}$", "a")
        a.legend()
        scale = result.temperature if result.temperature > 0 else float(np.nanmean(result.T_eff))
        band(b, result.lags, 3 * result.dp * result.structure, 3 * result.dp * result.structure_error, "black",
             r"$3\delta p\,[C_{VV}(0)-C_{VV}(t)]$")
        name = r"k_BT" if result.temperature > 0 else r"\bar T_\mathrm{eff}"
        band(b, result.lags, scale * result.response, scale * result.response_error, "red",
             rf"${name}\,\delta\langle V(t)\rangle$")
        label(b, "t", "energy", "b")
        b.legend()
        return save(fig, path)


def main(args: argparse.Namespace) -> int:
    """``openmm-shell fdt``: run the study, write fdt.csv, fdt.json and fdt.png into --out."""
    from openmm_shell.analysis.fdt import fdt_study
    from openmm_shell.run.scenes import load_scene

    try:
        overrides = [o if isinstance(o, str) else "--" for o in args.set] + [f"run.replicas={args.replicas}"]
        scene = load_scene(args.scene, overrides)
        result = fdt_study(scene, args.dp, cycles=args.cycles, window=args.window, interval=args.interval,
                           decorrelation=args.decorrelation)
    except (RuntimeError, ValueError) as exc:  # SceneError, NetworkError: ValueError; RunError: RuntimeError
        print(f"openmm-shell fdt: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_outputs(args, result, out)
    except OSError as exc:
        print(f"openmm-shell fdt: cannot write output: {exc.strerror or exc} ({exc.filename or ''})", file=sys.stderr)
        return 1
    print(f"T_eff from {result.T_eff[0]:.4g} +/- {result.T_eff_error[0]:.2g} (t = {result.lags[0]:g}) to "
          f"{result.T_eff[-1]:.4g} +/- {result.T_eff_error[-1]:.2g} (t = {result.lags[-1]:g}); "
          f"kT = {result.temperature:g} ({out / 'fdt.csv'})")
    return 0


def write_outputs(args: argparse.Namespace, result, out: Path) -> None:
    """fdt.csv, fdt.json and fdt.png of a study into ``out``."""
    (out / "fdt.csv").write_text(result.table())
    summary = {"scene": args.scene, "overrides": args.set, "kT": result.temperature, "dp": result.dp,
               "replicas": result.replicas, "cycles": result.cycles, "volume_mean": result.volume_mean,
               "volume_variance": result.volume_variance, "T_eff_mean": float(np.mean(result.T_eff)),
               "T_eff_first": float(result.T_eff[0]), "T_eff_last": float(result.T_eff[-1])}
    (out / "fdt.json").write_text(json.dumps(summary, indent=1) + "\n")
    plot(result, out / "fdt.png")
