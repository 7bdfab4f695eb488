"""The fluctuation-dissipation test of a scene: the volume's response to a small pressure step
against its autocorrelation, and the effective temperature

    T_eff(t) = 3 dp [C_VV(0) - C_VV(t)] / d<V(t)>,

which is kT at every lag t in equilibrium (the energy -3 p V couples a pressure step dp to 3 V:
d<V(t)> = (3 dp / kT) [C_VV(0) - C_VV(t)]) and departs from it where activity drives the shell.

:func:`fdt_study` runs R replicas of the scene twice on the native engine, an unperturbed copy at
p0 and a perturbed one at p0 + dp. Each cycle copies the unperturbed state (positions, velocities
and step count, which selects both the thermal noise and the excitation windows) into the
perturbed copy, so the two see the same noise and the same excitations and their difference is
the response alone. The unperturbed copy runs on uninterrupted: its volume series gives
C_VV(0) - C_VV(t) = <(V(s + t) - V(s))^2> / 2 over every time origin s. Errors are jackknife
standard errors over the replicas (independent shells).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from openmm_shell.engines import Engine
from openmm_shell.run.build import create_engine, equilibrate, steps_of, timelines
from openmm_shell.run.scenes import scene_network


@dataclass(frozen=True)
class FDTResult:
    """The outcome of :func:`fdt_study`; arrays are (L,) float64 over the lags t_1 .. t_L.

    Attributes
    ----------
    lags : time units.
    response, response_error : d<V(t)>, length^3, and its standard error.
    structure, structure_error : C_VV(0) - C_VV(t), length^6, and its standard error.
    T_eff, T_eff_error : 3 dp structure / response, energy, and its standard error.
    temperature, dp : the scene's kT (energy) and the pressure step (energy / length^3).
    replicas, cycles : R and the response windows each replica ran.
    volume_mean, volume_variance : <V> and Var V of the unperturbed series.
    """

    lags: np.ndarray
    response: np.ndarray
    response_error: np.ndarray
    structure: np.ndarray
    structure_error: np.ndarray
    T_eff: np.ndarray
    T_eff_error: np.ndarray
    temperature: float
    dp: float
    replicas: int
    cycles: int
    volume_mean: float
    volume_variance: float

    def table(self) -> str:
        """The result as CSV text: one row per lag."""
        rows = ["t,dV,dV_error,C0_minus_Ct,C0_minus_Ct_error,T_eff,T_eff_error"]
        for row in zip(self.lags, self.response, self.response_error, self.structure, self.structure_error,
                       self.T_eff, self.T_eff_error, strict=True):
            rows.append(",".join(repr(float(x)) for x in row))
        return "\n".join(rows) + "\n"


def volumes(engine: Engine) -> np.ndarray:
    """The enclosed volume V_r of each replica now, (R,) float64, length^3."""
    x = engine.positions()
    t = engine.network.triangles
    a, b, c = x[:, t[:, 0]], x[:, t[:, 1]], x[:, t[:, 2]]
    return np.einsum("rij,rij->r", a, np.cross(b, c)) / 6.0


def _set_pressure(engine: Engine, pressure: float) -> None:
    """Every replica's pressure in the native engine's Context."""
    for shell in range(engine.replicas):
        engine.force.setShellPressure(shell, pressure)
    engine.force.updateParametersInContext(engine.context)
    engine.pressure = pressure


def _copy_state(source: Engine, target: Engine) -> None:
    """Positions, velocities and step count of ``source`` into ``target``."""
    target.set_state(source.positions(), source.velocities())
    target.context.setStepCount(source.context.getStepCount())
    target.step_count = source.step_count


def _jackknife(statistic, *per_replica: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``statistic`` of the replica means of ``per_replica`` arrays (R, L) and its jackknife error."""
    replicas = len(per_replica[0])
    full = statistic(*(p.mean(axis=0) for p in per_replica))
    totals = [p.sum(axis=0) for p in per_replica]
    leave_one_out = np.array([statistic(*((t - p[r]) / (replicas - 1) for t, p in zip(totals, per_replica,
                                                                                       strict=True)))
                              for r in range(replicas)])
    error = np.sqrt((replicas - 1) / replicas * ((leave_one_out - leave_one_out.mean(axis=0)) ** 2).sum(axis=0))
    return full, error


def fdt_study(scene: dict[str, dict[str, Any]], dp: float, *, cycles: int, window: float, interval: float,
              decorrelation: float) -> FDTResult:
    """Response and correlation of the volume for a resolved native scene (:func:`load_scene`).

    Parameters
    ----------
    scene : dict
        A resolved scene with integrator.engine = "native", pressure.feedback = "none" and
        run.replicas >= 2 (the replicas are the independent samples).
    dp : float
        The pressure step, energy / length^3 (> 0; small enough for a linear response).
    cycles : int
        Response windows per replica (>= 1).
    window : float
        Length of each response window, time units (the largest lag).
    interval : float
        Time between two volume records (the lag step).
    decorrelation : float
        Time the unperturbed replicas run after the scene's equilibration, before the first
        window (the replicas all start from the same equilibrated shell).
    """
    integ, replicas = scene["integrator"], scene["run"]["replicas"]
    if integ["engine"] != "native":
        raise ValueError(f"the FDT study runs on the native engine, got integrator.engine = {integ['engine']!r}")
    if scene["pressure"]["feedback"] != "none":
        raise ValueError("the FDT study needs a constant pressure: pressure.feedback must be \"none\"")
    if replicas < 2:
        raise ValueError(f"the FDT study needs run.replicas >= 2 (its error is over replicas), got {replicas}")
    if not (np.isfinite(dp) and dp > 0):
        raise ValueError(f"dp must be positive and finite, got {dp!r}")
    if not (isinstance(cycles, int) and cycles >= 1):
        raise ValueError(f"cycles must be an integer >= 1, got {cycles!r}")
    dt = integ["dt"]
    every, lags = steps_of(interval, dt), steps_of(window, dt) // max(steps_of(interval, dt), 1)
    if every < 1 or lags < 1:
        raise ValueError(f"need 0 < interval ({interval!r}) <= window ({window!r}), at least one step each")
    network = scene_network(scene)
    schedule = timelines(scene, network)
    x, v = equilibrate(scene, network)
    p0 = scene["pressure"]["value"]
    unperturbed, perturbed = (create_engine(scene, network, network.total_area(x), schedule) for _ in range(2))
    unperturbed.set_state(x, v)
    _set_pressure(perturbed, p0 + dp)
    unperturbed.step(steps_of(decorrelation, dt))
    series, response = [volumes(unperturbed)], []
    for _ in range(cycles):
        _copy_state(unperturbed, perturbed)
        window_response = []
        for _ in range(lags):
            unperturbed.step(every)
            perturbed.step(every)
            volume = volumes(unperturbed)
            series.append(volume)
            window_response.append(volumes(perturbed) - volume)
        response.append(window_response)
    series_array = np.array(series).T  # (R, cycles * lags + 1)
    response_array = np.array(response).mean(axis=0).T  # (R, lags)
    structure = np.array([0.5 * ((series_array[:, k:] - series_array[:, :-k]) ** 2).mean(axis=1)
                          for k in range(1, lags + 1)]).T  # (R, lags)
    dV, dV_error = _jackknife(lambda r: r, response_array)
    S, S_error = _jackknife(lambda s: s, structure)
    T_eff, T_eff_error = _jackknife(lambda s, r: 3 * dp * s / r, structure, response_array)
    return FDTResult(lags=np.arange(1, lags + 1) * every * dt, response=dV, response_error=dV_error,
                     structure=S, structure_error=S_error, T_eff=T_eff, T_eff_error=T_eff_error,
                     temperature=integ["temperature"], dp=float(dp), replicas=replicas, cycles=cycles,
                     volume_mean=float(series_array.mean()), volume_variance=float(series_array.var()))
