"""``openmm-shell export RUN_DIR``: the run's network and trajectory as a VTU time series
(``network.vtu``, ``frames/*.vtu``, ``trajectory.pvd``) for ParaView and OVITO
(:mod:`openmm_shell.run.export`)."""

from __future__ import annotations

import argparse
import sys

from openmm_shell.run.options import Checked, Number, Text

HELP = "write a run's network and trajectory as a VTU time series (trajectory.pvd) for ParaView and OVITO"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell export``."""
    parser.add_argument("dir", action=Checked, check=Text(), help="run directory (with scene.toml and trajectory.dcd)")
    parser.add_argument("--every", action=Checked, check=Number(int, 1, 10**9), default=1,
                        help="export every k-th frame (default 1: all); frames/frame_*.vtu files of an earlier export "
                             "that this one does not write are removed, so that a viewer's file sequence holds this "
                             "export's frames alone")


def main(args: argparse.Namespace) -> int:
    """``openmm-shell export``: write a run's trajectory as VTU + PVD; errors on one stderr line
    (2: not an exportable run, 1: a file that cannot be written)."""
    from openmm_shell.run.export import export_run
    from openmm_shell.run.files import RunError
    from openmm_shell.run.scenes import SceneError

    try:
        pvd = export_run(args.dir, args.every)
    except (FileNotFoundError, ValueError, RunError, SceneError) as exc:
        return _error(str(exc), 2)
    except OSError as exc:
        return _error(f"cannot write output: {exc.strerror or exc} ({exc.filename or args.dir})", 1)
    print(f"wrote {pvd} (open in ParaView; in OVITO, open the frames/frame_*.vtu sequence)")
    return 0


def _error(message: str, status: int) -> int:
    print(f"openmm-shell export: error: {' '.join(message.splitlines())}", file=sys.stderr)
    return status
