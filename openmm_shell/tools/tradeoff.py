"""``openmm-shell tradeoff``: the error of cheaper settings against their cost, and (``--stability``)
the largest stable time step as a function of the model's parameters.

Trade-off (:mod:`~openmm_shell.tools.tradeoff_measure`, reported by
:mod:`~openmm_shell.tools.tradeoff_report`). For a ladder of time steps and every platform/precision
present, four observables are compared with a gold run (dt = 0.0025, Reference, double), each beside
the wall time per simulated time unit:

* the steady area A_s after relaxing from the ground state at p0 (relative error);
* the single-excitation trace: the normalised length l(t)/l_s of the excited spring (the stiffest
  spring: largest steady stretch l_s/l_eq), maximum deviation over t in [0, 5] at the run's steps;
* the area PDF of a non-periodic run (the same onsets in time units; L1 distance of the two
  densities on common bins, in [0, 2]) and the decay time tau of its C_AA (Eq. 11), with the
  seed-to-seed scatter of both at the gold setting: a dt-induced error below that scatter is noise;
* the area trace of the same run (maximum ``|A - A_gold| / A_s`` at common times).

The same measures compare the hydrostatic force computed from Python (NumPy Eq. 1 pushed into a
``CustomExternalForce`` every k steps) with the on-device -3pV form, the feedback pressure set from
Python every k steps (``context.setParameter``) with the on-device update every step, and the cost
of the area log's interval (through the run loop (`openmm_shell.run.runner`), as a user runs it).

Stability (:mod:`~openmm_shell.tools.stability`). Bisection on dt of a short single-excitation run of
the stiffest spring from the steady state, beside the linear estimate of the stiffest mode; and the
same spring excited while a neighbour's excitation has stretched it most, the overlap that sets the
limit of long non-periodic runs.

The runs themselves are :func:`openmm_shell.tools.simulate.simulate`.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from openmm_shell import native
from openmm_shell.model.network import fullerene
from openmm_shell.platforms import NATIVE_PLATFORMS, PLATFORMS, PRECISIONS
from openmm_shell.run.options import Checked, Number, Numbers, Text
from openmm_shell.tools.bench import present_platforms, relaxed_positions
from openmm_shell.tools.output import write_csv
from openmm_shell.tools.simulate import ON_DEVICE, stiffest_spring
from openmm_shell.tools.stability import stability_rows
from openmm_shell.tools.tradeoff_measure import (
    FULL,
    GOLD_PHYSICS,
    QUICK,
    SAMPLE_TIME,
    feedback_rows,
    gold_scatter,
    hydrostatic_rows,
    ladder_rows,
    logging_rows,
    measure,
)
from openmm_shell.tools.tradeoff_report import plot_pareto, plot_stability, stability_report, tradeoff_report

HELP = "error against cost of dt, precision, pressure placement and logging; --stability: largest stable dt"

#: Default dt ladder: doublings from the gold step; 0.16 lies past the stability limit (about 0.14).
LADDER = (0.0025, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16)


@dataclass(frozen=True)
class Ladder(Numbers):
    """The --dts ladder: :class:`~openmm_shell.run.options.Numbers`, each dividing the sampling
    interval (every run samples at the same times), sorted."""

    def __str__(self) -> str:
        return f"{super().__str__()}, dividing {SAMPLE_TIME}"

    def __call__(self, text: str) -> list[float]:
        values = sorted(super().__call__(text))
        for dt in values:
            ratio = SAMPLE_TIME / dt
            if abs(ratio - round(ratio)) >= 1e-9:
                raise ValueError(f"{dt!r} must divide the sampling interval {SAMPLE_TIME}")
        return values


#: At most 16 steps from 1e-4 (25 times the gold run's steps) to the sampling interval.
DTS = Ladder(Number(float, 1e-4, SAMPLE_TIME), 16)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``openmm-shell tradeoff``."""
    parser.add_argument("--out", default="tradeoff", action=Checked, check=Text(),
                        help="output directory (default tradeoff)")
    parser.add_argument("--quick", action="store_true",
                        help=f"short runs (a couple of minutes): non-periodic {QUICK.nonperiodic:g} time units, "
                             f"{QUICK.seeds} seeds (default {FULL.nonperiodic:g}, {FULL.seeds})")
    parser.add_argument("--stability", action="store_true", help="the stability map instead of the trade-off")
    parser.add_argument("--platforms", nargs="+", choices=PLATFORMS, help="platforms to try (default: all present)")
    parser.add_argument("--dts", action=Checked, check=DTS, default=list(LADDER),
                        help="the dt ladder (default " + ",".join(map(str, LADDER)) + ")")


def main(args: argparse.Namespace) -> int:
    """``openmm-shell tradeoff``: measure the speed-accuracy trade (or ``--stability``) and write its tables."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    network = fullerene()
    platforms, absent = present_platforms(args.platforms)
    for name in absent:
        print(f"{name}: not present here, skipped")
    if args.stability:
        rows = stability_rows(network)
        write_csv(out / "stability.csv", rows)
        plot_stability(rows, out / "stability.png")
        report = stability_report(rows)
        (out / "stability.md").write_text(report)
        print(report + f"\nwrote {out / 'stability.csv'}, {out / 'stability.md'}, {out / 'stability.png'}")
        return 0
    lengths = QUICK if args.quick else FULL
    began = time.perf_counter()
    steady = relaxed_positions(network)
    spring = stiffest_spring(network, steady)
    gold = measure(network, GOLD_PHYSICS, ON_DEVICE, lengths, spring)
    if gold.error is not None:
        print(f"openmm-shell: error: the gold run failed: {gold.error}", file=sys.stderr)
        return 3
    scatter = gold_scatter(network, gold, lengths)
    engines = [("per-event", p, q) for p in platforms for q in PRECISIONS[p]]
    if native.AVAILABLE:
        engines += [("native", p, "double") for p in platforms if p in NATIVE_PLATFORMS]
    ladder = ladder_rows(network, gold, engines, args.dts, lengths, spring)
    hydro = hydrostatic_rows(network, gold, lengths, spring)
    feedback = feedback_rows(network, gold.steady, lengths)
    logging = logging_rows(lengths)
    report = tradeoff_report(ladder, scatter, hydro, feedback, logging, lengths, spring)
    for name, rows in (("tradeoff_dt", ladder), ("tradeoff_scatter", [scatter]), ("tradeoff_hydrostatic", hydro),
                       ("tradeoff_feedback", feedback), ("tradeoff_logging", logging)):
        write_csv(out / f"{name}.csv", rows)
    plot_pareto(ladder, scatter, hydro, feedback, out / "tradeoff.png")
    (out / "tradeoff.md").write_text(report)
    print(report + f"\n{time.perf_counter() - began:.0f} s; wrote {out}/tradeoff*.csv, tradeoff.md, tradeoff.png")
    return 0
