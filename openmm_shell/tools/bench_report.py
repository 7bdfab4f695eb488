"""Tables and the plot of ``openmm-shell bench``: the engine rates beside NumPy, the guard's cost
per logged row, and the replica rows."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from openmm_shell.tools.output import machine_line, markdown_table, pyplot


def bench_table(rows: list[dict[str, Any]]) -> str:
    """The engine rows as a Markdown table, NumPy first in each workload."""
    return markdown_table(
        ["workload", "engine", "platform", "precision", "steps/s (median)", "x NumPy", "steps per CPU-s",
         "x NumPy (CPU time)"],
        [[r["workload"], r["engine"], r["platform"], r["precision"], r["steps_per_second"], r["ratio"],
          r["cpu_steps_per_second"], r["cpu_ratio"]] for r in rows])


def guard_table(guard: dict[str, Any], rows: list[dict[str, Any]], log_interval: int) -> str:
    """The cost of a logged row, and as a share of the CPU time of ``log_interval`` steps on each OpenMM
    platform (plain workload): the per-event engine's reporter row without and with its guard, and the
    native engine's row recorded by the plugin and written by the run's log (``guard["native_row_us"]``)."""
    plain = {(r["engine"], r["platform"]): r for r in rows if r["workload"] == "plain"}
    share = 100 * 1e-6 / log_interval
    table = [[f"per-event, {r['platform']} ({r['precision']}): reporter", guard["row_us"], guard["row_with_guard_us"],
              share * guard["row_with_guard_us"] * r["cpu_steps_per_second"]]
             for (engine, _), r in plain.items() if engine == "per-event"]
    table += [[f"native, {platform} (double): recorded in C++, run's log", "", cost,
               share * cost * plain["native", platform]["cpu_steps_per_second"]]
              for platform, cost in guard.get("native_row_us", {}).items() if ("native", platform) in plain]
    return markdown_table(["engine, platform: row", "row without guard (CPU us)", "row with guard (CPU us)",
                           f"row, % of the CPU time of {log_interval} steps"], table)


def replica_table(rows: list[dict[str, Any]]) -> str:
    """Rows of ``benchmark_replicas`` as Markdown, with the speed-up over NumPy (and the deviation
    from the NumPy reference where the rows report it)."""
    deviation = all("max_relative_deviation" in r for r in rows)
    loop = all(r.get("compiled_loop_replica_steps_per_second") for r in rows)
    header = ["engine", "platform", "precision", "replicas", "replica-steps/s", "NumPy replica-steps/s", "x NumPy"]
    table = [[r["engine"], r["platform"], r["precision"], r["replicas"], float(r["replica_steps_per_second"]),
              float(r["numpy_replica_steps_per_second"]),
              float(r["replica_steps_per_second"]) / float(r["numpy_replica_steps_per_second"])]
             + ([loop_rate := float(r["compiled_loop_replica_steps_per_second"]),
                 float(r["replica_steps_per_second"]) / loop_rate] if loop else [])
             + ([float(r["max_relative_deviation"])] if deviation else []) for r in rows]
    return markdown_table(header + (["compiled loop replica-steps/s", "x compiled loop"] if loop else [])
                          + (["max deviation from NumPy"] if deviation else []), table)


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    """Bars of the speed-up over NumPy per workload and engine (and platform), by wall and by CPU time (PNG)."""
    plt = pyplot()
    labels = list(dict.fromkeys(r["workload"] for r in rows))
    engines = list(dict.fromkeys((r["engine"], r["platform"], r["precision"]) for r in rows if r["engine"] != "NumPy"))
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    width = 0.8 / max(1, len(engines))
    for ax, key, clock in ((axes[0], "ratio", "wall time"), (axes[1], "cpu_ratio", "CPU time of the process")):
        for k, (engine, name, precision) in enumerate(engines):
            ratios = [next((r[key] for r in rows if r["workload"] == w and r["engine"] == engine
                            and r["platform"] == name and r["precision"] == precision), np.nan) for w in labels]
            ax.bar(np.arange(len(labels)) + k * width, ratios, width, label=f"{engine}, {name} ({precision})")
        ax.axhline(1.0, color="k", lw=0.8, ls="--", label="NumPy reference")
        ax.set_xticks(np.arange(len(labels)) + 0.4 - width / 2, labels, rotation=25, ha="right", fontsize=8)
        ax.set_title(f"steps/s relative to NumPy, by {clock}", fontsize=9)
    # one legend, beside the plots, where it hides no bar
    axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle(f"openmm-shell bench: {machine_line()}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
