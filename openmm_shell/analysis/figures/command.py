"""``openmm-shell figures`` and the entry point of every figure script (``scripts/<name>.py`` beside this module).

Both write only under their output directory ``--out``: the PNG and CSV files, the movie, the run
cache (``OUT/runs`` unless ``--cache`` names another directory) and, for the command, the report
(``OUT/REPRODUCTION.md`` unless ``--report`` names another path).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

from openmm_shell.analysis import plotting
from openmm_shell.analysis.figures.cache import RunCache
from openmm_shell.analysis.figures.claims import FigureResult
from openmm_shell.analysis.figures.context import FigureContext
from openmm_shell.analysis.figures.modes import MODES, Mode
from openmm_shell.analysis.figures.report import write_report
from openmm_shell.run.options import Checked, CommandParser, Text

HELP = "regenerate every figure of the paper and the reproduction report (runs are cached and reused)"
#: The figure scripts' folder, installed with the package (a folder of files, not a subpackage: each
#: script is loaded by :func:`load_script` or run as ``python -m openmm_shell.analysis.figures.scripts.NAME``).
SCRIPTS = Path(__file__).resolve().parent / "scripts"
#: The figure scripts in report order: scripts/<name>.py.
FIGURES = ("fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig7",
           "figS1", "figS2", "figS3", "figS4", "figS5", "figS6", "figS7", "movieM1")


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


#: Default output directory of the command and of the scripts (ignored by git in a checkout).
DEFAULT_OUT = "out/figures"
#: The run cache and the report inside the output directory, unless --cache or --report say otherwise.
CACHE_NAME, REPORT_NAME = "runs", "REPRODUCTION.md"


def _mode_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--quick", action="store_true",
                       help="short runs, about 4 minutes in all (default: full mode, the paper's 9e5 time units "
                       "per statistics scene, about half an hour on 2 cores)")
    group.add_argument("--smoke", action="store_true", help="tiny runs that only exercise the code (tests)")
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="OUT", action=Checked, check=Text(),
                        help=f"output directory: PNG, CSV and movie files, the run cache (default {DEFAULT_OUT})")
    parser.add_argument("--cache", metavar="DIR", action=Checked, check=Text(),
                        help=f"run cache directory (default OUT/{CACHE_NAME})")


def _mode_of(args: argparse.Namespace) -> Mode:
    return MODES["quick" if args.quick else "smoke" if args.smoke else "full"]


def _context(args: argparse.Namespace, log: Callable[[str], None] = print) -> FigureContext:
    """The figure context of parsed arguments: output in ``--out``, runs in ``--cache`` or OUT/runs."""
    out = Path(args.out)
    return FigureContext(_mode_of(args), out, RunCache(Path(args.cache) if args.cache else out / CACHE_NAME, log))


def run_script(make: Callable[[FigureContext], None], argv: list[str] | None = None) -> int:
    """Entry point of a figure script: ``python -m openmm_shell.analysis.figures.scripts.NAME [--quick] [--out DIR]``
    (default: full mode, minutes to half an hour for the ensemble figures)."""
    module = sys.modules[make.__module__]
    name = Path(module.__file__).stem
    parser = CommandParser(prog=f"{name}.py", description=(module.__doc__ or "").strip().split("\n\n")[0])
    _mode_arguments(parser)
    ctx = _context(parser.parse_args(argv))
    result = run_figure(name, make, ctx)
    for claim in result.claims:
        print(f"{'holds' if claim.holds else 'DOES NOT HOLD'}: {claim.claim}: paper {claim.paper}, "
              f"here {claim.ours} ({claim.why})")
    print("wrote " + ", ".join(str(f) for f in result.files))
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell figures``."""
    _mode_arguments(parser)
    parser.add_argument("--report", metavar="PATH", action=Checked, check=Text(),
                        help=f"write the report here (default OUT/{REPORT_NAME}); its links are relative to it")
    parser.add_argument("--only", nargs="+", choices=FIGURES, metavar="NAME",
                        help=f"only these figures, no report ({', '.join(FIGURES)})")


def load_script(name: str) -> ModuleType:
    """The figure script ``scripts/<name>.py`` as a module (its ``make(ctx)`` draws the figure,
    its ``main(argv)`` is the script's entry point)."""
    path = SCRIPTS / f"{name}.py"
    if not path.is_file():
        raise FileNotFoundError(f"figure script {path} not found (the package's installation is incomplete)")
    spec = importlib.util.spec_from_file_location(f"openmm_shell_figure_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def main(args: argparse.Namespace) -> int:
    """``openmm-shell figures``: every figure, one progress line each, then the report."""
    names = args.only or FIGURES
    ctx = _context(args, log=lambda line: print(line, flush=True))
    mode, started, results = ctx.mode, time.perf_counter(), []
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
        report = Path(args.report) if args.report else ctx.out / REPORT_NAME
        write_report(report, results, mode, wall)
        print(f"done in {wall:.0f} s; wrote {report}")
    return 1 if any(r.error for r in results) else 0


