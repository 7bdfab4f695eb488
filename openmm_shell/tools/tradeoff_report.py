"""The output of ``openmm-shell tradeoff``: the recommended settings, the Markdown reports of the
trade-off and of the stability map, and their plots."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from openmm_shell.tools.output import machine_line, markdown_table, pyplot
from openmm_shell.tools.stability import SCAN_KEYS, STRETCH_BOUND
from openmm_shell.tools.tradeoff_measure import BURN_IN, COST_REPEATS, GOLD_DT, LADDER_COLUMNS, SAMPLE_TIME, Lengths

#: Tolerances of the recommendation: excited-spring trace (in l_s) and feedback area trace (in A_s).
TRACE_TOLERANCE, AREA_TOLERANCE = 0.02, 1e-3


def recommendations(ladder: list[dict[str, Any]], scatter: dict[str, float], hydro: list[dict[str, Any]],
                    feedback: list[dict[str, Any]], logging: list[dict[str, Any]]) -> list[str]:
    """Recommended settings, each with the numbers behind it (from the Reference rows of the ladder).

    Trajectories: the largest dt whose excited-spring trace and area trace stay within
    :data:`TRACE_TOLERANCE` l_s and :data:`AREA_TOLERANCE` A_s of the gold run. Statistics: the largest
    dt whose PDF and tau errors lie below the gold seed scatter and that is at most half the
    smallest unstable dt seen (a longer run meets more, and more extreme, excitation overlaps).
    """
    reference = [r for r in ladder if r["platform"] == "Reference" and r.get("engine", "per-event") == "per-event"]
    stable = [r for r in reference if r["status"] == "stable"]
    unstable = [r for r in ladder if r["status"] != "stable"]
    limit = min((r["dt"] for r in unstable), default=float("inf"))
    lines = []
    trajectory = [r for r in stable if r["trace_error"] <= TRACE_TOLERANCE and r["area_trace_error"] <= AREA_TOLERANCE]
    statistics = [r for r in stable if r["pdf_l1"] <= scatter["pdf_l1"]
                  and r["tau_error"] <= scatter["tau_relative_std"] and r["dt"] <= limit / 2]
    paper = next((r for r in stable if r["dt"] == 0.01), None)
    for purpose, rows, why in (
            ("Trajectories (Fig. 2 shapes, A(t) of one run)", trajectory,
             lambda r: f"l(t) within {r['trace_error']:.3g} l_s and A(t) within {r['area_trace_error']:.2g} A_s of "
                       f"the gold run (tolerances {TRACE_TOLERANCE:g}, {AREA_TOLERANCE:g})"),
            ("Statistics (PDFs, correlation times)", statistics,
             lambda r: f"PDF L1 {r['pdf_l1']:.3g} and tau error {100 * r['tau_error']:.2g} % below the seed scatter "
                       f"({scatter['pdf_l1']:.3g}, {100 * scatter['tau_relative_std']:.2g} % over {scatter['seeds']} "
                       f"seeds), and at most half the first unstable dt ({limit:g})")):
        if rows:
            best = max(rows, key=lambda r: r["dt"])
            speed = "" if paper is None else (
                f", {paper['cpu_seconds_per_time'] / best['cpu_seconds_per_time']:.3g}x the speed of dt = 0.01")
            lines.append(f"{purpose}: integrator.dt = {best['dt']:g}: {why(best)}; "
                         f"{best['cpu_seconds_per_time']:.3g} CPU s per time unit{speed}.")
        else:
            lines.append(f"{purpose}: no dt of the ladder meets the criteria; use the gold dt = {GOLD_DT:g}.")
    if paper is not None:
        lines.append(f"The paper's dt = 0.01: l(t) within {paper['trace_error']:.3g} l_s, A(t) within "
                     f"{paper['area_trace_error']:.2g} A_s, PDF L1 {paper['pdf_l1']:.3g}, tau error "
                     f"{100 * paper['tau_error']:.2g} %.")
    if unstable:
        first = min(unstable, key=lambda r: r["dt"])
        lines.append(f"dt = {first['dt']:g} is unstable ({first['status'].split(': ', 1)[0]}: "
                     f"{first['status'].split(': ', 1)[-1][:40]}...); see `openmm-shell tradeoff --stability`.")
    engines = {(r.get("engine", "per-event"), r["platform"], r["precision"]) for r in ladder}
    if len(engines) > 1 and paper is not None:
        costs = {f"{r.get('engine', 'per-event')}, {r['platform']} ({r['precision']})": r["seconds_per_time"]
                 for r in ladder if r["dt"] == 0.01 and r["status"] == "stable"}
        fastest = min(costs, key=costs.get)
        lines.append("Engine and platform: " + fastest + " is the fastest here at dt = 0.01 (" + ", ".join(
            f"{name} {cost:.3g}" for name, cost in costs.items()) + " s per time unit).")
    lines.append(_variant_line("Hydrostatic force", "the on-device -3pV form", hydro, "trace_error_vs_device",
                               "l_s", TRACE_TOLERANCE))
    lines.append(_variant_line("Feedback", "the on-device update every step", feedback, "area_trace_error", "A_s",
                               AREA_TOLERANCE))
    overheads = ", ".join(f"every {r['output_interval']:g}: +{100 * r['cpu_overhead']:.3g} %" for r in logging[:-1])
    lines.append(f"Logging: each row costs CPU time (against a run that logs only its end: {overheads}); set "
                 "output.interval no finer than the analysis needs (0.1, the default, resolves tau ~ 6 with 60 "
                 "samples per decay time).")
    return lines


def _variant_line(what: str, default: str, rows: list[dict[str, Any]], key: str, unit: str,
                  tolerance: float) -> str:
    """The on-device form (``rows[0]``) against the Python variants: the cheapest variant within
    ``tolerance`` that saves at least 10 % of the CPU time, if any, with every variant's numbers."""
    device, variants = rows[0], [r for r in rows[1:] if r["status"] == "stable"]
    ratio = {r["every"]: r["cpu_seconds_per_time"] / device["cpu_seconds_per_time"] for r in variants}
    numbers = "; ".join(f"every {r['every']} steps {ratio[r['every']]:.2g}x the CPU time, error {r[key]:.2g} {unit}"
                        for r in variants)
    good = [r for r in variants if r[key] <= tolerance and ratio[r["every"]] < 0.9]
    if not good:
        return f"{what}: keep {default} (from Python: {numbers})."
    best = min(good, key=lambda r: ratio[r["every"]])
    return (f"{what}: on CPU-only platforms, from Python every {best['every']} steps saves "
            f"{100 * (1 - ratio[best['every']]):.2g} % of the CPU time at an error of {best[key]:.2g} {unit} "
            f"(tolerance {tolerance:g}); on a GPU keep {default}, since each Python update is a host round trip "
            f"(from Python: {numbers}).")


def _fmt_rows(rows: list[dict[str, Any]], keys: list[str]) -> list[list[Any]]:
    return [[row.get(k, "") if not isinstance(row.get(k), float) or np.isfinite(row.get(k)) else "-" for k in keys]
            for row in rows]


def tradeoff_report(ladder: list[dict[str, Any]], scatter: dict[str, float], hydro: list[dict[str, Any]],
                    feedback: list[dict[str, Any]], logging: list[dict[str, Any]], lengths: Lengths,
                    spring: int) -> str:
    """The trade-off as Markdown: tables, seed scatter and recommendations."""
    short = [dict(r, status=r["status"] if r["status"] == "stable" else r["status"].split(":")[0]) for r in ladder]
    text = [f"{machine_line()}. Gold: dt = {GOLD_DT}, Reference, double. Lengths (time units): relaxation "
            f"{lengths.relax:g}, single-excitation trace {lengths.trace:g} (spring {spring}), non-periodic "
            f"{lengths.nonperiodic:g} (sampled every {SAMPLE_TIME}, statistics after t = {BURN_IN:g}), "
            f"{lengths.seeds} gold seeds; variants {lengths.variants:g}; costs: median of {COST_REPEATS} runs of "
            f"{lengths.timing:g} made in turn.", "",
            markdown_table(list(LADDER_COLUMNS.values()), _fmt_rows(short, list(LADDER_COLUMNS))), "",
            f"Seed-to-seed scatter at the gold setting ({scatter['seeds']} seeds): PDF L1 {scatter['pdf_l1']:.3g} "
            f"(mean over seeds 2.. against seed 1), tau = {scatter['tau_mean']:.3g} with relative standard deviation "
            f"{scatter['tau_relative_std']:.3g}. dt-induced errors below these are not resolved by runs this long.",
            "", "Hydrostatic force (dt = 0.01, Reference):", "",
            markdown_table(["hydrostatic", "status", "l(t) vs gold", "l(t) vs on-device", "A(t) vs on-device",
                            "wall s / time unit", "CPU s / time unit"],
                           _fmt_rows(hydro, ["hydrostatic", "status", "trace_error_vs_gold", "trace_error_vs_device",
                                             "area_trace_error_vs_device", "seconds_per_time",
                                             "cpu_seconds_per_time"])), "",
            "Negative feedback, Eq. (12) (dt = 0.01, Reference, non-periodic excitations):", "",
            markdown_table(["feedback", "status", "A(t) max dev. (A_s)", "mean area rel. diff.", "PDF L1",
                            "wall s / time unit", "CPU s / time unit"],
                           _fmt_rows(feedback, ["feedback", "status", "area_trace_error", "mean_area_error", "pdf_l1",
                                                "seconds_per_time", "cpu_seconds_per_time"])), "",
            "Area log (the run loop, dt = 0.01, Reference; the last row logs only at the end):", "",
            markdown_table(["output.interval", "rows", "wall s / time unit", "overhead (wall)", "CPU s / time unit",
                            "overhead (CPU)"],
                           _fmt_rows(logging, ["output_interval", "rows", "seconds_per_time", "overhead",
                                               "cpu_seconds_per_time", "cpu_overhead"])), "",
            "Recommended settings:", ""]
    text += [f"- {line}" for line in recommendations(ladder, scatter, hydro, feedback, logging)]
    return "\n".join(text) + "\n"


STABILITY_COLUMNS = {"parameter": "parameter", "value": "value", "spring": "spring", "onset_strain": "onset strain s",
                     "dt_leapfrog": "2/omega", "dt_friction": "analytic (with friction)",
                     "dt_stable": "largest stable dt", "dt_unstable": "smallest unstable dt",
                     "measured_over_analytic": "measured / analytic"}


def stability_report(rows: list[dict[str, Any]]) -> str:
    """The stability map as Markdown."""
    return (f"{machine_line()}. Single excitation of the stiffest spring from the steady state, 3 time units, "
            f"Reference double; stable = no guard trip, no NaN, no spring beyond {STRETCH_BOUND:g} x its steady "
            "length. "
            "Other parameters at the paper's values (K_ex 10, m 1, zeta 6, p0 0.1, length factor 0.5).\n\n"
            + markdown_table(list(STABILITY_COLUMNS.values()), _fmt_rows(rows, list(STABILITY_COLUMNS))) + "\n")


def plot_pareto(ladder: list[dict[str, Any]], scatter: dict[str, float], hydro: list[dict[str, Any]],
                feedback: list[dict[str, Any]], path: Path) -> None:
    """Error against cost (wall seconds per time unit), one panel per observable (PNG)."""
    plt = pyplot()
    panels = [("steady_error", "steady area, rel. error", None), ("trace_error", "l(t) max deviation (l_s)", None),
              ("pdf_l1", "area PDF L1", scatter["pdf_l1"]),
              ("tau_error", "tau rel. error", scatter["tau_relative_std"])]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    floor = 1e-16
    for ax, (key, title, noise) in zip((axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]), panels, strict=True):
        for engine in dict.fromkeys((r.get("engine", "per-event"), r["platform"], r["precision"]) for r in ladder):
            rows = [r for r in ladder if (r.get("engine", "per-event"), r["platform"], r["precision"]) == engine
                    and r["status"] == "stable" and r["dt"] != GOLD_DT]
            ax.plot([r["cpu_seconds_per_time"] for r in rows], [max(r[key], floor) for r in rows], "o-",
                    label=f"{engine[0]}, {engine[1]} ({engine[2]})")
            for r in rows:
                ax.annotate(f"{r['dt']:g}", (r["cpu_seconds_per_time"], max(r[key], floor)), fontsize=7)
        if noise is not None:
            ax.axhline(noise, color="gray", ls="--", label="seed scatter (gold)")
        ax.set(xscale="log", yscale="log", title=title, xlabel="CPU s per time unit")
        ax.legend(fontsize=7)
    for ax, rows, key, title, label in ((axes[1, 2], hydro, "trace_error_vs_device", "hydrostatic from NumPy every k",
                                         "hydrostatic"),
                                        (axes[0, 2], feedback, "area_trace_error", "feedback from Python every k",
                                         "feedback")):
        for r in rows:
            ax.plot(r["cpu_seconds_per_time"], max(r[key], floor), "s")
            ax.annotate(r[label].split(" every ")[-1] if r["every"] else "device", (r["cpu_seconds_per_time"],
                                                                                  max(r[key], floor)), fontsize=7)
        ax.set(xscale="log", yscale="log", title=title, xlabel="CPU s per time unit",
               ylabel="max deviation from on-device form")
    from matplotlib.ticker import NullFormatter

    for ax in axes.flat:
        ax.xaxis.set_minor_formatter(NullFormatter())  # the log axes' minor labels overlap
    fig.suptitle(f"openmm-shell tradeoff (error floor {floor:g} = identical): {machine_line()}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_stability(rows: list[dict[str, Any]], path: Path) -> None:
    """Measured largest stable dt and the analytic estimates against each scanned parameter (PNG)."""
    plt = pyplot()
    rows = [r for r in rows if r["parameter"] in SCAN_KEYS.values()]
    keys = list(dict.fromkeys(r["parameter"] for r in rows))
    fig, axes = plt.subplots(1, len(keys), figsize=(3.6 * len(keys), 3.6))
    for ax, key in zip(np.atleast_1d(axes), keys, strict=True):
        sub = [r for r in rows if r["parameter"] == key]
        x = [r["value"] for r in sub]
        ax.plot(x, [r["dt_stable"] for r in sub], "o-", label="measured (largest stable)")
        ax.plot(x, [r["dt_leapfrog"] for r in sub], "--", label="2/omega")
        ax.plot(x, [r["dt_friction"] for r in sub], ":", label="analytic with friction")
        ax.set(xlabel=key, ylabel="dt", yscale="log")
        ax.legend(fontsize=7)
    fig.suptitle("largest stable dt, single excitation of the stiffest spring", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

