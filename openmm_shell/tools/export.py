"""``openmm-shell export RUN_DIR``: the run's network and trajectory as a VTU time series
(``network.vtu``, ``frames/*.vtu``, ``trajectory.pvd``) for ParaView and OVITO
(:mod:`openmm_shell.run.export`)."""

from __future__ import annotations

import argparse

HELP = "write a run's network and trajectory as a VTU time series (trajectory.pvd) for ParaView and OVITO"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell export``."""
    parser.add_argument("dir", help="run directory (with scene.toml and trajectory.dcd)")
    parser.add_argument("--every", type=int, default=1, help="export every k-th frame (default 1: all)")


def main(args: argparse.Namespace) -> int:
    """``openmm-shell export``: write a run's trajectory as VTU + PVD."""
    from openmm_shell.run.export import export_run

    if args.every < 1:
        print(f"openmm-shell export: error: --every must be >= 1, got {args.every}")
        return 2
    try:
        pvd = export_run(args.dir, args.every)
    except (FileNotFoundError, ValueError) as exc:
        print(f"openmm-shell export: error: {' '.join(str(exc).splitlines())}")
        return 2
    print(f"wrote {pvd} (open in ParaView; in OVITO, open the frames/frame_*.vtu sequence)")
    return 0
