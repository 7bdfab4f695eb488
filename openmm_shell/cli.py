"""The ``openmm-shell`` command line: run, resume, scenes (and the benchmark tools).

Errors on bad input or a failed run print one line and exit non-zero: 2 for bad input (an option
outside the limits its help states, :mod:`~openmm_shell.run.options`; a scene refused by
:func:`~openmm_shell.run.scenes.load_scene`; a run that cannot start), 3 for a run
stopped by a guard, 1 for an I/O failure (disk full, unwritable directory) or for running out of
memory.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from pathlib import Path

from openmm_shell.model.network import NetworkError
from openmm_shell.platforms import PLATFORMS
from openmm_shell.run.guards import BlowUpError
from openmm_shell.run.options import Checked, CommandParser, OptionError, Text
from openmm_shell.run.scenes import SceneError, builtin_scenes, load_scene

#: Subcommands that live in their own module: each defines HELP, add_arguments(parser) and
#: main(args) -> int.
TOOLS = {"bench": "openmm_shell.tools.bench", "tradeoff": "openmm_shell.tools.tradeoff",
         "figures": "openmm_shell.analysis.figures", "sweep": "openmm_shell.sweep.command",
         "export": "openmm_shell.tools.export", "fdt": "openmm_shell.tools.fdt"}


#: What ``openmm-shell --help`` says above the list of commands (plain words, no markup).
DESCRIPTION = ("Simulate the Maji-Rabin network model of active elastic shells swollen by hydrostatic pressure "
               "with OpenMM: run a scene, continue it, list the built-in scenes, run sweeps, benchmarks and "
               "the paper's figures, export a run for ParaView.")
#: Under the list of commands.
EPILOG = ("Each command has its own help: openmm-shell COMMAND --help. Built-in scenes: openmm-shell scenes; "
          "built-in sweeps: openmm-shell sweep --list. Exit status: 0 done, 1 input/output failure, 2 bad "
          "input, 3 a run stopped by a guard.")


def _version() -> str:
    """``openmm-shell --version``: the package, OpenMM, and whether the native plugin is loaded."""
    import openmm

    from openmm_shell import native
    from openmm_shell.version import __version__

    plugin = (f"native plugin with kernels for {', '.join(native.PLATFORMS)}" if native.AVAILABLE
              else f"no native plugin: {native.UNAVAILABLE_REASON}")
    return f"openmm-shell {__version__} (OpenMM {openmm.__version__}; {plugin})"


class _VersionAction(argparse.Action):
    """--version, computed only when asked (it imports openmm and loads the plugin)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(_version())
        parser.exit()


def _parser() -> argparse.ArgumentParser:
    parser = CommandParser(prog="openmm-shell", description=DESCRIPTION, epilog=EPILOG)
    parser.add_argument("--version", action=_VersionAction,
                        help="print the versions of openmm-shell and OpenMM and the native plugin's platforms")
    sub = parser.add_subparsers(dest="command", required=True, title="commands", metavar="COMMAND")
    run = sub.add_parser("run", help="run a scene (a TOML path or a built-in name)")
    run.add_argument("scene")
    run.add_argument("--out", action=Checked, check=Text(), help="output directory (default runs/<scene name>)")
    run.add_argument("--platform", choices=PLATFORMS,
                     help="OpenMM platform (overrides integrator.platform)")
    run.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a scene key (repeatable)")
    run.add_argument("--overwrite", action="store_true", help="replace a run already in --out")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    resume = sub.add_parser("resume", help="continue a run from its last checkpoint")
    resume.add_argument("dir", action=Checked, check=Text(), help="the run directory (run's --out)")
    resume.add_argument("--duration", metavar="T",
                        help="extend the run to simulated time T (more than its run.duration): a completed run "
                             "goes on, recorded in scene.toml and summary.json")
    resume.add_argument("--quiet", action="store_true", help="no progress bar")
    sub.add_parser("scenes", help="list the built-in scenes")
    for name, module_name in TOOLS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name != module_name:
                raise
            continue
        tool = sub.add_parser(name, help=module.HELP)
        module.add_arguments(tool)
        tool.set_defaults(tool=module)
    return parser


def one_line_warning(message: Warning | str, category: type[Warning], *_: object) -> str:
    """How the command line shows a warning (``warnings.formatwarning``): one line, no source."""
    return f"openmm-shell: warning: {' '.join(str(message).splitlines())}\n"


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    from openmm_shell.run.runner import CompletedRunError, RunError, resumed_run, start_run

    warnings.formatwarning = one_line_warning
    args = _parser().parse_args(argv)
    out: Path | None = None
    try:
        if args.command in TOOLS:
            try:
                return args.tool.main(args)
            except OptionError as exc:  # options that cannot run together, found before any work
                print(f"openmm-shell {args.command}: error: {exc}", file=sys.stderr)
                return 2
        if args.command == "scenes":
            for name, description in builtin_scenes().items():
                print(f"{name:20s} {description}")
            return 0
        if args.command == "run":
            # argparse hands a bare "--" value of --set over as []: give load_scene what was typed
            overrides = [o if isinstance(o, str) else "--" for o in args.set]
            overrides += [f"integrator.platform={args.platform}"] if args.platform else []
            scene = load_scene(args.scene, overrides)
            out = Path(args.out) if args.out else Path("runs") / Path(args.scene).stem
            shell_run = start_run(scene, out, args.overwrite, progress=not args.quiet)
        else:
            out = Path(args.dir)
            shell_run = resumed_run(out, progress=not args.quiet, duration=_number(args.duration))
        summary = shell_run.run()
    except CompletedRunError as exc:  # nothing to do, as a finished sweep run again
        print(_one_line(exc))
        return 0
    except (SceneError, NetworkError, RunError) as exc:
        print(f"openmm-shell: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except BlowUpError as exc:
        print(f"openmm-shell: run stopped: {_one_line(exc)}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("openmm-shell: interrupted; files are valid up to the last row, continue with "
              "`openmm-shell resume DIR`", file=sys.stderr)
        return 130
    except OSError as exc:
        where = exc.filename or ("the run directory" if out is None else f"a file in {out}")
        print(f"openmm-shell: cannot write output: {exc.strerror or exc} ({where})", file=sys.stderr)
        return 1
    except MemoryError:  # the estimate of load_scene let through a run that did not fit after all
        print("openmm-shell: error: out of memory (lower run.replicas or the network's size)", file=sys.stderr)
        return 1
    steady = "not measured (no equilibration)" if summary["steady_area"] is None else repr(summary["steady_area"])
    final = "" if not isinstance(summary.get("final_area"), float) else (  # one shell; an ensemble lists them
        f"; final area A(t = {summary['final_time']:g}) = {summary['final_area']!r}")
    print(f"steady area A_s = {steady}{final} ({out / 'area.csv'}); {summary['steps_per_second']:,.0f} steps/s on "
          f"{summary['platform']} ({summary['precision']})")
    return 0


def _number(text: str | None) -> float | str | None:
    """An option's number as a float, or the text as typed where it is none (refused naming the option)."""
    try:
        return None if text is None else float(text)
    except ValueError:
        return text


def _one_line(exc: BaseException) -> str:
    """An error's message on one line (a quoted path or library message may hold line breaks)."""
    return " ".join(str(exc).splitlines())


if __name__ == "__main__":
    sys.exit(main())
