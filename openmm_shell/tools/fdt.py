"""``openmm-shell fdt SCENE --out DIR``: the fluctuation-dissipation test of a scene
(:func:`openmm_shell.analysis.fdt.fdt_study`): ``fdt.csv`` (the response d<V(t)>, C_VV(0) - C_VV(t)
and T_eff(t) with their errors), ``fdt.json`` (the study's settings and summary) and ``fdt.png``
(T_eff(t) against kT, and the two sides of the theorem).

Every option is checked before the study starts (:mod:`openmm_shell.run.options`): each within the
limits its help states, and together within a bounded study (:func:`check_study`): at most
:data:`~openmm_shell.analysis.fdt.MAX_REPLICA_STEPS` replica-steps, and two copies of
``--replicas`` shells that fit in this machine's memory. A study that trips a guard (a volume or
T_eff that is not finite) stops with exit status 3."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from openmm_shell.analysis.fdt import MAX_LAGS, MAX_RECORDS, MAX_REPLICA_STEPS, check_scene, fdt_study, study_size
from openmm_shell.run.options import Checked, Number, OptionError, Text, bound, refuse_unless_it_fits
from openmm_shell.run.schema import Scene

HELP = "fluctuation-dissipation test: volume response to a pressure step vs its autocorrelation, T_eff(t)"
#: The files a study writes into --out.
OUTPUTS = ("fdt.csv", "fdt.json", "fdt.png")
#: The limits of the numeric options.
REPLICAS, CYCLES = Number(int, 2, 10**6), Number(int, 1, 10**4)
DP = Number(float, 1e-9, 1.0, unit="energy / length^3")
WINDOW = Number(float, 0.0, 1e4, low_open=True, unit="time units")
DECORRELATION = Number(float, 0.0, 1e5, unit="time units")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell fdt``."""
    parser.add_argument("scene", help="scene (a TOML path or a built-in name) on the native engine")
    parser.add_argument("--out", required=True, action=Checked, check=Text(),
                        help=f"output directory; one that holds a study ({', '.join(OUTPUTS)}) needs --overwrite")
    parser.add_argument("--overwrite", action="store_true", help="replace a study already in --out")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override a scene key (repeatable)")
    parser.add_argument("--replicas", action=Checked, check=REPLICAS, default=16,
                        help="replica pairs (default 16; sets run.replicas; two copies of them must fit in memory)")
    parser.add_argument("--dp", action=Checked, check=DP, default=0.002, help="pressure step (default 0.002)")
    parser.add_argument("--cycles", action=Checked, check=CYCLES, default=4,
                        help="response windows per replica (default 4)")
    parser.add_argument("--window", action=Checked, check=WINDOW, default=10.0, help="largest lag (default 10)")
    parser.add_argument("--interval", action=Checked, check=WINDOW, default=0.5,
                        help="lag step (default 0.5), at least one step of integrator.dt and at most --window")
    parser.add_argument("--decorrelation", action=Checked, check=DECORRELATION, default=20.0,
                        help="time the replicas run apart before the first window (default 20)")
    parser.epilog = (f"Together: at most {MAX_LAGS} lags per window (--window / --interval), "
                     f"{bound(MAX_RECORDS)} volume records (--replicas x --cycles x lags) and "
                     f"{bound(MAX_REPLICA_STEPS)} replica-steps (2 x --replicas x (--decorrelation + --cycles x "
                     "--window) / integrator.dt), and two copies of --replicas shells in this machine's memory; "
                     "all checked before the study starts.")


def check_study(args: argparse.Namespace, scene: Scene) -> None:
    """:class:`~openmm_shell.run.options.OptionError` naming the options for a study of the resolved
    ``scene`` that has no record, or would take more than the limits of :mod:`openmm_shell.analysis.fdt`
    (steps, lags, records) or more memory than this machine has."""
    dt = scene.integrator.dt
    size = study_size(scene, args.cycles, args.window, args.interval, args.decorrelation)
    if size.every < 1:
        raise OptionError(f"--interval = {args.interval!r}: shorter than one step of integrator.dt = {dt!r}")
    if size.lags < 1:
        raise OptionError(f"--interval = {args.interval!r}: longer than --window = {args.window!r}")
    if size.lags > MAX_LAGS:
        raise OptionError(f"--window / --interval = {size.lags} lags, more than {MAX_LAGS}: raise --interval or "
                          "lower --window")
    if size.records > MAX_RECORDS:
        raise OptionError(f"--replicas x (--cycles x lags + 1) = {size.records:.3g} volume records, more than "
                          f"{bound(MAX_RECORDS)}: lower --replicas, --cycles or --window")
    if size.replica_steps > MAX_REPLICA_STEPS:
        raise OptionError(f"--replicas = {args.replicas}, --cycles = {args.cycles}, --window = {args.window!r} and "
                          f"--decorrelation = {args.decorrelation!r} at integrator.dt = {dt!r}: "
                          f"{size.replica_steps:.3g} replica-steps, more than {bound(MAX_REPLICA_STEPS)}; lower one")
    refuse_unless_it_fits("--replicas", args.replicas, scene, 2 * args.replicas)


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
    """``openmm-shell fdt``: check every option and the output directory, run the study, write
    fdt.csv, fdt.json and fdt.png into --out (exit status 2: bad input, 3: a guard tripped, 1: a
    file that cannot be written)."""
    from openmm_shell.run.guards import BlowUpError
    from openmm_shell.run.scenes import load_scene

    try:
        overrides = [o if isinstance(o, str) else "--" for o in args.set] + [f"run.replicas={args.replicas}"]
        scene = load_scene(args.scene, overrides)
        check_scene(scene)
        check_study(args, scene)
    except (RuntimeError, ValueError) as exc:  # SceneError, NetworkError, OptionError; RunError: RuntimeError
        return _error(str(exc), 2)
    out = Path(args.out)
    held = [name for name in OUTPUTS if (out / name).exists()]
    if held and not args.overwrite:
        return _error(f"--out {out} already holds a study ({', '.join(held)}): use --overwrite to replace it", 2)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return _cannot_write(exc)
    try:
        result = fdt_study(scene, args.dp, cycles=args.cycles, window=args.window, interval=args.interval,
                           decorrelation=args.decorrelation)
    except BlowUpError as exc:
        print(f"openmm-shell fdt: study stopped: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return 3
    except (RuntimeError, ValueError) as exc:  # RunError: a platform this machine lacks
        return _error(str(exc), 2)
    try:
        write_outputs(args, result, out)
    except OSError as exc:
        return _cannot_write(exc)
    print(f"T_eff from {result.T_eff[0]:.4g} +/- {result.T_eff_error[0]:.2g} (t = {result.lags[0]:g}) to "
          f"{result.T_eff[-1]:.4g} +/- {result.T_eff_error[-1]:.2g} (t = {result.lags[-1]:g}); "
          f"kT = {result.temperature:g} ({out / 'fdt.csv'})")
    return 0


def _error(message: str, status: int) -> int:
    print(f"openmm-shell fdt: error: {' '.join(message.splitlines())}", file=sys.stderr)
    return status


def _cannot_write(exc: OSError) -> int:
    print(f"openmm-shell fdt: cannot write output: {exc.strerror or exc} ({exc.filename or ''})", file=sys.stderr)
    return 1


def write_outputs(args: argparse.Namespace, result, out: Path) -> None:
    """fdt.csv, fdt.json and fdt.png of a study into ``out``."""
    (out / "fdt.csv").write_text(result.table())
    summary = {"scene": args.scene, "overrides": args.set, "kT": result.temperature, "dp": result.dp,
               "replicas": result.replicas, "cycles": result.cycles, "volume_mean": result.volume_mean,
               "volume_variance": result.volume_variance, "T_eff_mean": float(np.mean(result.T_eff)),
               "T_eff_first": float(result.T_eff[0]), "T_eff_last": float(result.T_eff[-1])}
    (out / "fdt.json").write_text(json.dumps(summary, indent=1) + "\n")
    plot(result, out / "fdt.png")
