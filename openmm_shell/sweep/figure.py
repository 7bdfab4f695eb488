"""The figure of the built-in pressure sweeps (docs/sweeps.md): tau_c and std(A-bar) against p0.

``python -m openmm_shell.sweep.figure PAPER_DIR GAIN_DIR OUT.png`` reads the ``results.csv`` of
``openmm-shell sweep pressure-feedback --out PAPER_DIR`` (no feedback, and feedback with the paper's
Amax = 1100) and of ``openmm-shell sweep pressure-feedback-gain --out GAIN_DIR`` (feedback with Amax
scaled with the steady area, the paper's gain at every p0) and draws one curve per law.
"""

from __future__ import annotations

import sys
from pathlib import Path

from openmm_shell.sweep.results import plot_against, read_results


def pressure_rows(paper_dir: str | Path, gain_dir: str | Path) -> list[dict[str, str]]:
    """Both sweeps' rows with a ``law`` column: "p0 fixed", "Amax = 1100" or "gain 1.45"."""
    rows = []
    for row in read_results(Path(paper_dir) / "results.csv"):
        law = "p0 fixed" if row["pressure.feedback"] == "none" else "Amax = 1100"
        rows.append({**row, "law": law})
    rows += [{**row, "law": "gain 1.45"} for row in read_results(Path(gain_dir) / "results.csv")]
    return rows


def main(argv: list[str] | None = None) -> int:
    """Plot the built-in pressure sweeps: ``python -m openmm_shell.sweep.figure PAPER_DIR GAIN_DIR OUT``."""
    paper_dir, gain_dir, out = argv if argv is not None else sys.argv[1:]
    plot_against(pressure_rows(paper_dir, gain_dir), ["pressure.value", "pressure.feedback", "law"],
                 "pressure.value", ["tau_c", "std_A_bar", "mean_A_bar"], Path(out), log_scale=["tau_c"])
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
