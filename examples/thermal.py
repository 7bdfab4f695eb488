"""Thermal against active fluctuations of the paper's shell (docs/thermal.md): the effective
temperature T_eff(t) of the fluctuation-dissipation test for the scenes ``thermal`` (kT = 0.0014),
``periodic`` (active, kT = 0) and ``active-thermal`` (both), and the area PDFs of the thermal and
the active shell, whose variances are matched.

Writes docs/figures/thermal_fdt.{png,csv} and docs/figures/thermal_pdf.{png,csv} (or into the
directory given as the first argument). Native engine, Reference platform, double precision;
about two minutes on one core.
"""

import sys
from pathlib import Path

import numpy as np
from scipy import stats

from openmm_shell.analysis import pdf, plotting
from openmm_shell.analysis.fdt import fdt_study
from openmm_shell.run.build import create_engine, equilibrate, timelines
from openmm_shell.run.scenes import load_scene, scene_network

SCENES = {"thermal": "thermal, $k_BT = 0.0014$", "periodic": "active ($k_BT = 0$)",
          "active-thermal": "active + thermal"}
NATIVE = ["integrator.engine=\"native\"", "integrator.platform=\"Reference\""]
REPLICAS, CYCLES, WINDOW, INTERVAL, DP = 32, 8, 20.0, 0.5, 0.001
PDF_REPLICAS, PDF_TIME, PDF_INTERVAL = 8, 1000.0, 0.1


def steady_areas(name: str) -> np.ndarray:
    """Areas (S, R) of R replicas of a scene every PDF_INTERVAL over PDF_TIME after 20 time units."""
    scene = load_scene(name, NATIVE + [f"run.replicas={PDF_REPLICAS}"])
    network = scene_network(scene)
    x, v = equilibrate(scene, network)
    engine = create_engine(scene, network, network.total_area(x), timelines(scene, network))
    engine.set_state(x, v)
    every = int(round(PDF_INTERVAL / scene.integrator.dt))
    engine.step(int(round(20.0 / scene.integrator.dt)))
    areas = []
    for _ in range(int(PDF_TIME / PDF_INTERVAL)):
        engine.step(every)
        areas.append(engine.areas())
    return np.array(areas)


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with plotting.style():
        fig, (ax,) = plotting.new_figure(width=4.2, height=3.0)
        columns = {}
        for (name, label), color in zip(SCENES.items(), plotting.COLORS, strict=False):
            r = fdt_study(load_scene(name, NATIVE + [f"run.replicas={REPLICAS}"]), DP, cycles=CYCLES,
                          window=WINDOW, interval=INTERVAL, decorrelation=20.0)
            plotting.band(ax, r.lags, r.T_eff, r.T_eff_error, color, label)
            columns.update({"t": r.lags, f"{name}_T_eff": r.T_eff, f"{name}_T_eff_error": r.T_eff_error})
            print(f"{name}: T_eff(t = {r.lags[0]:g}) = {r.T_eff[0]:.5f} +/- {r.T_eff_error[0]:.5f}, "
                  f"T_eff(t = {r.lags[-1]:g}) = {r.T_eff[-1]:.5f} +/- {r.T_eff_error[-1]:.5f}")
        ax.axhline(0.0014, color="grey", linestyle="--", linewidth=0.8, label="$k_BT = 0.0014$")
        ax.set_yscale("log")
        plotting.label(ax, "t", r"$T_\mathrm{eff}(t)$")
        ax.legend(fontsize=7)
        plotting.save(fig, out / "thermal_fdt.png")
        np.savetxt(out / "thermal_fdt.csv", np.column_stack(list(columns.values())), delimiter=",",
                   header=",".join(columns), comments="")

        fig, (ax,) = plotting.new_figure(width=4.2, height=3.0)
        columns = {}
        for name, color in (("thermal", "black"), ("periodic", "red")):
            areas = steady_areas(name)
            deviation = areas - areas.mean(axis=0)
            centres, density = pdf(deviation, bins=np.linspace(-3, 3, 61))
            ax.plot(centres, density, color=color, label=f"{SCENES[name]}: var {deviation.var():.3f}, "
                    f"skewness {stats.skew(deviation.ravel()):.2f}")
            columns.update({"A_minus_mean": centres, f"{name}_pdf": density})
            samples = deviation.ravel()
            print(f"{name}: area mean {areas.mean():.3f}, variance {samples.var():.4f}, skewness "
                  f"{stats.skew(samples):.3f}, excess kurtosis {stats.kurtosis(samples):.3f}")
        grid = np.linspace(-3, 3, 301)
        ax.plot(grid, stats.norm.pdf(grid, scale=np.sqrt(deviation.var())), color="grey", linestyle=":",
                label="Gaussian of the active variance")
        plotting.label(ax, r"$A - \langle A\rangle$", "pdf")
        ax.set_ylim(0, 0.9)
        ax.legend(fontsize=6, loc="upper left")
        plotting.save(fig, out / "thermal_pdf.png")
        np.savetxt(out / "thermal_pdf.csv", np.column_stack(list(columns.values())), delimiter=",",
                   header=",".join(columns), comments="")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "docs" / "figures")
