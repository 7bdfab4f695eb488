"""What the tools write besides their numbers: the machine caption, Markdown tables, CSV files and
a headless matplotlib."""

from __future__ import annotations

import csv
import os
import platform as host
from pathlib import Path
from typing import Any

import numpy as np
import openmm as mm


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (or Python's guess elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return host.processor() or "unknown CPU"


def machine_line() -> str:
    """One line naming the CPU, its core count, the load average and the versions (for captions)."""
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{cpu_model()}, {os.cpu_count()} cores (load average {load:.2f} at start), OpenMM {mm.__version__}, "
            f"NumPy {np.__version__}")


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    """A Markdown table; floats get 3 significant digits (thousands separated above 1000)."""
    def cell(x: Any) -> str:
        if isinstance(x, bool):
            return "yes" if x else "no"
        if isinstance(x, float):
            return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"
        return str(x)

    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(cell(x) for x in row) + " |" for row in rows]
    return "\n".join(lines)


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """Rows of dicts (same keys) as CSV with a header."""
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (no display needed), imported on first use."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
