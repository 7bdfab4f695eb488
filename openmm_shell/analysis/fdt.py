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

The study stops like a run on a state that is not physical: a volume that is NaN or Inf, or a
T_eff that is not finite, raises :class:`~openmm_shell.run.guards.BlowUpError` naming what
tripped and the setting to change.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from openmm_shell.engines import Engine
from openmm_shell.engines.records import Rows
from openmm_shell.run.build import create_engine, create_platform, equilibrate, steps_of, timelines
from openmm_shell.run.guards import BlowUpError, diverged, divergence_stops
from openmm_shell.run.scenes import scene_network
from openmm_shell.run.schema import Scene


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


#: The largest study the command line runs: replica-steps of both copies (about an hour on 2 cores),
#: lags per window, and volume records of the unperturbed series, R (cycles lags + 1): 8 bytes each
#: in a few arrays, and C_VV(0) - C_VV(t) costs records x lags operations.
MAX_REPLICA_STEPS, MAX_LAGS, MAX_RECORDS = 10**10, 1000, 10**7


@dataclass(frozen=True)
class StudySize:
    """The steps and records of a study (:func:`study_size`).

    Attributes
    ----------
    every : steps between two volume records (the lag step).
    lags : records per response window.
    decorrelation : steps the unperturbed replicas run before the first window.
    replica_steps : steps of every replica of both copies, in all.
    records : volumes of the unperturbed series kept, R (cycles lags + 1).
    """

    every: int
    lags: int
    decorrelation: int
    replica_steps: int
    records: int


def study_size(scene: Scene, cycles: int, window: float, interval: float, decorrelation: float) -> StudySize:
    """What :func:`fdt_study` of ``scene`` with these settings (finite times) would run."""
    dt, replicas = scene.integrator.dt, scene.run.replicas
    every, before = steps_of(interval, dt), steps_of(decorrelation, dt)
    lags = steps_of(window, dt) // max(every, 1)
    return StudySize(every, lags, before, 2 * replicas * (before + cycles * lags * every),
                     replicas * (cycles * lags + 1))


def check_scene(scene: Scene) -> None:
    """ValueError (one line, naming the key) for a resolved scene the study cannot run: another
    engine than the native one, pressure feedback, fewer than 2 replicas, or nothing that
    fluctuates (no thermal noise and no excitations: the response and the correlation are both
    zero and T_eff is noise)."""
    integ, replicas = scene.integrator, scene.run.replicas
    if integ.engine != "native":
        raise ValueError(f"the FDT study runs on the native engine, got integrator.engine = {integ.engine!r}")
    if scene.pressure.feedback != "none":
        raise ValueError("the FDT study needs a constant pressure: pressure.feedback must be \"none\"")
    if replicas < 2:
        raise ValueError(f"the FDT study needs run.replicas >= 2 (its error is over replicas), got {replicas}")
    if integ.temperature == 0 and scene.excitations.mode == "none":
        raise ValueError("nothing fluctuates in this scene (integrator.temperature = 0 and excitations.mode = "
                         "\"none\"): the FDT study needs integrator.temperature > 0 or excitations")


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
    engine.physics = dataclasses.replace(engine.physics, pressure=pressure)


def _checked_volumes(engine: Engine, dt: float, dp: float | None = None) -> np.ndarray:
    """:func:`volumes` of the unperturbed copy (``dp`` None) or of the perturbed one; BlowUpError
    where one is NaN or Inf, saying which setting to change."""
    volume = volumes(engine)
    if np.all(np.isfinite(volume)):
        return volume
    step = engine.step_count
    if dp is None:
        raise diverged(step, step * dt)
    raise BlowUpError(f"step {step} (t = {step * dt:g}): the shells at p0 + dp diverged (volume NaN/Inf) while "
                      f"those at p0 did not - the pressure step dp = {dp!r} is too large for a linear response; "
                      "lower dp (--dp)", step)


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


def fdt_study(scene: Scene, dp: float, *, cycles: int, window: float, interval: float,
              decorrelation: float) -> FDTResult:
    """Response and correlation of the volume for a resolved native scene (:func:`load_scene`).

    Parameters
    ----------
    scene : Scene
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

    Raises
    ------
    ValueError
        Before any step: a scene :func:`check_scene` refuses, or settings that are not finite or
        give no record.
    openmm_shell.run.guards.BlowUpError
        A volume NaN or Inf (the integration diverged: lower integrator.dt; only the perturbed
        copy's: lower dp), or a T_eff that is not finite (no response: raise dp).
    """
    check_scene(scene)
    integ, replicas = scene.integrator, scene.run.replicas
    if not (np.isfinite(dp) and dp > 0):
        raise ValueError(f"dp must be positive and finite, got {dp!r}")
    if not (isinstance(cycles, int) and cycles >= 1):
        raise ValueError(f"cycles must be an integer >= 1, got {cycles!r}")
    if not all(np.isfinite(t) and t >= 0 for t in (window, interval, decorrelation)):
        raise ValueError(f"window, interval and decorrelation must be finite and >= 0, got {window!r}, "
                         f"{interval!r}, {decorrelation!r}")
    dt = integ.dt
    size = study_size(scene, cycles, window, interval, decorrelation)
    every, lags = size.every, size.lags
    if every < 1 or lags < 1:
        raise ValueError(f"need 0 < interval ({interval!r}) <= window ({window!r}), at least one step each")
    network = scene_network(scene)
    schedule = timelines(scene, network)
    platform = create_platform(scene)
    x, v = equilibrate(scene, network, platform=platform)
    p0 = scene.pressure.value
    unperturbed, perturbed = (create_engine(scene, network, network.total_area(x), schedule, platform)
                              for _ in range(2))
    unperturbed.set_state(x, v)
    _set_pressure(perturbed, p0 + dp)
    series: list[np.ndarray] = []
    response: list[list[np.ndarray]] = []

    def record(_at: Engine, _row: Rows | None) -> None:  # each lag: the perturbed copy keeps step, then both volumes
        perturbed.step(every)
        volume = _checked_volumes(unperturbed, dt)
        series.append(volume)
        response[-1].append(_checked_volumes(perturbed, dt, dp) - volume)

    with divergence_stops(lambda: unperturbed.step_count, dt):
        unperturbed.step(size.decorrelation)
        series.append(_checked_volumes(unperturbed, dt))
        for _ in range(cycles):
            _copy_state(unperturbed, perturbed)
            response.append([])
            stopped = unperturbed.advance(lags * every, every, None, record, origin=size.decorrelation).error
            if stopped is not None:
                raise stopped
    series_array = np.array(series).T  # (R, cycles * lags + 1)
    response_array = np.array(response).mean(axis=0).T  # (R, lags)
    structure = np.array([0.5 * ((series_array[:, k:] - series_array[:, :-k]) ** 2).mean(axis=1)
                          for k in range(1, lags + 1)]).T  # (R, lags)
    dV, dV_error = _jackknife(lambda r: r, response_array)
    S, S_error = _jackknife(lambda s: s, structure)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero response: the guard below says so
        T_eff, T_eff_error = _jackknife(lambda s, r: 3 * dp * s / r, structure, response_array)
    lag_times = np.arange(1, lags + 1) * every * dt
    finite = np.isfinite(T_eff) & np.isfinite(T_eff_error)
    if not finite.all():
        k = int(np.flatnonzero(~finite)[0])
        raise BlowUpError(f"T_eff at t = {lag_times[k]:g} is not finite: the response d<V(t)> there is "
                          f"{float(dV[k])!r} (a pressure step dp = {dp!r} too small to move the volume); "
                          "raise dp (--dp)")
    return FDTResult(lags=lag_times, response=dV, response_error=dV_error,
                     structure=S, structure_error=S_error, T_eff=T_eff, T_eff_error=T_eff_error,
                     temperature=integ.temperature, dp=float(dp), replicas=replicas, cycles=cycles,
                     volume_mean=float(series_array.mean()), volume_variance=float(series_array.var()))
