"""Thermal noise of the friction leapfrog (integrator.temperature): the exact Ornstein-Uhlenbeck
velocity step on every integrator form and platform present.

Statistics are checked against analytic results with tolerances of a few standard errors measured
from the sample itself (independent batches: snapshots far apart in time, or replicas), and each
test also bounds that standard error, so that a wrong noise amplitude, a wrong dt dependence
(Euler-Maruyama's sqrt(2 gamma dt kT/m) is 3 % off at gamma dt = 0.03 and 2.2 times off at 0.9) or a
missing factor of 2 (sqrt(1 - exp(-gamma dt)) halves the variance) fails.
"""

from __future__ import annotations

import numpy as np
import openmm as mm
import pytest

from openmm_shell import native
from openmm_shell.engines import ENGINES
from openmm_shell.model.integrator import (
    NATIVE_SEED_LIMIT,
    OPENMM_SEED_LIMIT,
    FrictionLeapfrogIntegrator,
    largest_noise_seed,
    openmm_seed,
)
from openmm_shell.model.network import icosphere
from openmm_shell.model.physics import ShellPhysics

needs_native = pytest.mark.skipif(not native.AVAILABLE, reason=f"native plugin not built: {native.UNAVAILABLE_REASON}")
#: Integrator forms: the plugin's C++ integrator and the CustomIntegrator of the design card.
FORMS = ("native", "custom")
#: (form, platform, properties) for every form and platform present.
CASES = [(form, name, props) for form in FORMS
         for name, props in (("Reference", {}), ("CPU", {}), ("OpenCL", {"Precision": "double"}),
                             ("OpenCL", {"Precision": "single"}))
         if (form == "custom" or name in native.PLATFORMS)
         and name in [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]]
MASS, FRICTION, KT = 2.0, 6.0, 0.5  # gamma = 3
GAMMA = FRICTION / MASS


def integrator_of(form: str, dt: float, friction: float, kT: float, seed: int) -> mm.Integrator:
    """A thermal friction leapfrog of ``form`` ("native" or "custom")."""
    if form == "custom":
        return FrictionLeapfrogIntegrator(dt, friction, temperature=kT, noise_seed=seed)
    integrator = native.NativeFrictionLeapfrogIntegrator(dt, friction)
    integrator.setTemperature(kT)
    integrator.setNoiseSeed(seed)
    return integrator


def free_particles(form: str, platform: str, props: dict, n: int, dt: float, seed: int = 5):
    """``n`` particles of mass MASS without forces at kT = KT: the Context and its integrator."""
    if form == "native" and not native.AVAILABLE:
        pytest.skip(f"native plugin not built: {native.UNAVAILABLE_REASON}")
    system = mm.System()
    for _ in range(n):
        system.addParticle(MASS)
    integrator = integrator_of(form, dt, FRICTION, KT, seed)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform), props)
    context.setPositions(np.zeros((n, 3)))
    return context, integrator


def velocity_snapshots(context, integrator, snapshots: int, spacing: int, burn_in: int) -> np.ndarray:
    """Velocities (snapshots, N, 3) every ``spacing`` steps after ``burn_in`` steps."""
    integrator.step(burn_in)
    out = []
    for _ in range(snapshots):
        out.append(context.getState(getVelocities=True).getVelocities(asNumpy=True)._value)
        integrator.step(spacing)
    return np.array(out)


def mean_and_error(batches: np.ndarray) -> tuple[float, float]:
    """Mean of independent batch values and its standard error."""
    return float(batches.mean()), float(batches.std(ddof=1) / np.sqrt(len(batches)))


@pytest.mark.parametrize("dt", [0.01, 0.3])
@pytest.mark.parametrize("form", FORMS)
def test_velocity_variance_is_kT_over_m_at_every_dt_on_reference(form, dt):
    """No forces: <v^2> = kT/m per coordinate to 1 % at gamma dt = 0.03 and 0.9; and the velocity
    autocorrelation is exp(-gamma t) at lags of 1 and 2 snapshot spacings."""
    context, integrator = free_particles(form, "Reference", {}, 6000, dt)
    spacing = int(np.ceil(1 / (GAMMA * dt)))  # gamma * spacing * dt >= 1: nearly independent snapshots
    v = velocity_snapshots(context, integrator, 48, spacing, int(np.ceil(8 / (GAMMA * dt))))
    ratio, error = mean_and_error((v ** 2).mean(axis=(1, 2)) / (KT / MASS))
    assert error < 0.0022
    assert abs(ratio - 1) < max(4 * error, 0.002) and abs(ratio - 1) < 0.01
    for lag in (1, 2):
        products = (v[:-lag:lag + 1] * v[lag::lag + 1]).mean(axis=(1, 2)) / (KT / MASS)
        c, c_error = mean_and_error(products)
        expected = np.exp(-GAMMA * lag * spacing * dt)
        assert c_error < 0.01
        assert abs(c - expected) < 4 * c_error, (lag, c, expected, c_error)


@pytest.mark.parametrize(("form", "platform", "props"), [c for c in CASES if c[1] != "Reference"],
                         ids=lambda x: x if isinstance(x, str) else "")
def test_velocity_variance_on_every_platform(form, platform, props):
    """The same statistics on CPU and OpenCL (double, single): variance kT/m to 1 %, the autocorrelation."""
    dt = 0.05
    context, integrator = free_particles(form, platform, props, 6000, dt)
    v = velocity_snapshots(context, integrator, 32, 7, 60)  # gamma * 7 * dt = 1.05
    ratio, error = mean_and_error((v ** 2).mean(axis=(1, 2)) / (KT / MASS))
    assert error < 0.0025
    assert abs(ratio - 1) < max(4 * error, 0.002) and abs(ratio - 1) < 0.01
    c, c_error = mean_and_error((v[:-1] * v[1:]).mean(axis=(1, 2)) / (KT / MASS))
    assert abs(c - np.exp(-GAMMA * 7 * dt)) < 4 * c_error


def test_noise_seed_of_the_custom_integrator_is_never_openmms_random_zero():
    assert openmm_seed(0) == 1 and openmm_seed(0, stream=1) == 2 and openmm_seed(2**30 - 2, stream=1) == 2**31 - 2
    with pytest.raises(ValueError, match="noise_seed"):
        openmm_seed(-1)
    with pytest.raises(ValueError, match="temperature"):
        FrictionLeapfrogIntegrator(0.01, 6.0, temperature=float("nan"))


def test_generator_seeds_are_one_to_one_and_never_folded():
    """2 seed + stream + 1 for every seed the engines take, and a refusal beyond (a modulus made 0 and
    2^31 - 1 give the same noise)."""
    seeds = [0, 1, 2**29, 2**30 - 3, 2**30 - 2]
    values = [openmm_seed(seed, stream) for seed in seeds for stream in (0, 1)]
    assert values == [2 * seed + stream + 1 for seed in seeds for stream in (0, 1)] and max(values) == 2**31 - 2
    assert largest_noise_seed() == 2**30 - 2 and largest_noise_seed(NATIVE_SEED_LIMIT) == 2**62 - 2
    assert openmm_seed(2**62 - 2, stream=1, limit=NATIVE_SEED_LIMIT) == 2**63 - 2
    for seed, limit, largest in ((2**30 - 1, OPENMM_SEED_LIMIT, 2**30 - 2), (2**31 - 1, OPENMM_SEED_LIMIT, 2**30 - 2),
                                 (2**62 - 1, NATIVE_SEED_LIMIT, 2**62 - 2)):
        with pytest.raises(ValueError) as caught:
            openmm_seed(seed, limit=limit)
        assert str(caught.value) == f"noise_seed must be an integer in 0..{largest}, got {seed}"
    with pytest.raises(ValueError, match=r"noise_seed must be an integer in 0\.\.1073741822, got 2147483647"):
        FrictionLeapfrogIntegrator(0.01, 6.0, temperature=0.1, noise_seed=2**31 - 1)


CUSTOM_REFUSAL = ("the {engine} engine gives its own noise to seeds up to 1073741822 (OpenMM's 32-bit random seed, "
                  "for the run and its equilibration); choose a smaller seed, or integrator.engine = \"native\" "
                  "(seeds up to 4611686018427387902)")


@pytest.mark.parametrize(("overrides", "message"), [
    (["integrator.engine=\"windowed\"", "integrator.noise_seed=2147483647"],
     "integrator.noise_seed = 2147483647: " + CUSTOM_REFUSAL.format(engine="windowed")),
    (["integrator.engine=\"per-event\"", "integrator.noise_seed=9223372036854775807"],
     "integrator.noise_seed = 9223372036854775807: " + CUSTOM_REFUSAL.format(engine="per-event")),
    (["integrator.engine=\"per-event\"", "run.seed=1073741823"],
     "integrator.noise_seed (from run.seed) = 1073741823: " + CUSTOM_REFUSAL.format(engine="per-event")),
    (["integrator.engine=\"native\"", "integrator.noise_seed=4611686018427387903"],
     "integrator.noise_seed = 4611686018427387903: the native engine gives its own noise to seeds up to "
     "4611686018427387902 (its 64-bit seed, for the run and its equilibration); choose a smaller seed"),
])
def test_scene_refuses_a_noise_seed_its_engine_cannot_keep_apart(overrides, message):
    """At kT > 0 a seed beyond the engine's generator is refused when the scene loads, in one line."""
    from openmm_shell.run.scenes import SceneError, load_scene

    if "integrator.engine=\"native\"" in overrides and not native.AVAILABLE:
        pytest.skip(f"native plugin not built: {native.UNAVAILABLE_REASON}")
    with pytest.raises(SceneError) as caught:
        load_scene("thermal", ["run.replicas=1", *overrides])
    assert str(caught.value) == message


def test_scene_takes_the_largest_seeds_and_any_seed_at_kT_zero():
    from openmm_shell.run.scenes import load_scene

    for engine, seed in (("per-event", 2**30 - 2), ("windowed", 2**30 - 2), ("native", 2**62 - 2)):
        if engine != "native" or native.AVAILABLE:
            scene = load_scene("thermal", [f"integrator.engine=\"{engine}\"", f"integrator.noise_seed={seed}"])
            assert scene.integrator.noise_seed == seed
    athermal = load_scene("periodic", ["integrator.engine=\"per-event\"", f"run.seed={2**63 - 1}"])
    assert athermal.run.seed == 2**63 - 1 and athermal.integrator.temperature == 0.0


@pytest.mark.parametrize("engine", ["per-event", "windowed"])
def test_custom_engines_give_the_extreme_seeds_their_own_noise(engine):
    """Seeds 0, 1 and the largest, 2^30 - 2: three different trajectories (0 and 2^31 - 1 gave one)."""
    ends = []
    for seed in (0, 1, 2**30 - 2):
        shells = ENGINES[engine](icosphere(1), 1, mm.Platform.getPlatformByName("Reference"),
                                 physics=ShellPhysics(pressure=0.1, temperature=0.05, noise_seed=seed))
        shells.step(5)
        ends.append(shells.positions())
    assert all(np.abs(a - b).min() > 0 for i, a in enumerate(ends) for b in ends[i + 1:])


@needs_native
def test_native_noise_of_seeds_that_a_modulus_would_fold_differs():
    """The native integrator's seeds 0, 2^31 - 1 and 2^63 - 1 (and 2^31): four different draws."""
    velocities = []
    for seed in (0, 2**31 - 1, 2**31, 2**63 - 1):
        context, integrator = free_particles("native", "Reference", {}, 50, 0.01, seed=seed)
        integrator.step(1)
        velocities.append(context.getState(getVelocities=True).getVelocities(asNumpy=True)._value)
    assert all(np.abs(a - b).min() > 0 for i, a in enumerate(velocities) for b in velocities[i + 1:])


@pytest.mark.parametrize("engine", ["native", "per-event"])
def test_equilibrations_of_seeds_a_modulus_folded_differ(engine):
    """The equilibration's stream (openmm_seed stream 1) of seeds 0 and 2^30 - 2 on the Custom* forces,
    and of 0, 2^31 - 1 (folded onto 0 before) and 2^62 - 2 on the native engine: different relaxed shells."""
    from openmm_shell.run.build import equilibrate
    from openmm_shell.run.scenes import load_scene, scene_network

    if engine == "native" and not native.AVAILABLE:
        pytest.skip(f"native plugin not built: {native.UNAVAILABLE_REASON}")
    seeds = (0, 2**31 - 1, 2**62 - 2) if engine == "native" else (0, 2**30 - 2)
    ends = []
    for seed in seeds:
        scene = load_scene("thermal", [f"integrator.engine=\"{engine}\"", "run.equilibrate=0.05",
                                       f"integrator.noise_seed={seed}"])
        ends.append(equilibrate(scene, scene_network(scene))[0])
    assert all(np.abs(a - b).min() > 0 for i, a in enumerate(ends) for b in ends[i + 1:])


@needs_native
def test_native_integrator_refuses_bad_temperature_and_serializes_it():
    integrator = native.NativeFrictionLeapfrogIntegrator(0.01, 6.0)
    assert integrator.getTemperature() == 0.0
    for bad in (float("nan"), float("inf"), -1.0):
        with pytest.raises(mm.OpenMMException, match="temperature"):
            integrator.setTemperature(bad)
    integrator.setTemperature(0.25)
    integrator.setNoiseSeed(2**62 + 3)
    xml = mm.XmlSerializer.serialize(integrator)
    copy = native.NativeFrictionLeapfrogIntegrator.cast(mm.XmlSerializer.deserialize(xml))
    assert (copy.getTemperature(), copy.getNoiseSeed(), copy.getFriction()) == (0.25, 2**62 + 3, 6.0)


def shell_engine(engine: str, platform: str, replicas: int, *, friction: float, dt: float, kT: float,
                 pressure: float = 0.0, seed: int = 3, props: dict | None = None, network=None):
    """R Hookean icosphere(2) shells (at rest at their start positions for pressure 0) at kT."""
    if engine == "native" and platform not in native.PLATFORMS:
        pytest.skip(f"the native engine has no {platform} kernels here")
    physics = ShellPhysics(spring_law="linear", pressure=pressure, friction=friction, dt=dt, temperature=kT,
                           noise_seed=seed)
    return ENGINES[engine](network or icosphere(2), replicas, mm.Platform.getPlatformByName(platform), props,
                           physics=physics)


def spring_energies(engine, positions: np.ndarray) -> np.ndarray:
    """Hookean spring energy sum K/2 (r - l)^2 of each replica: (R,) from positions (R, N, 3)."""
    net = engine.network
    r = np.linalg.norm(positions[:, net.springs[:, 0]] - positions[:, net.springs[:, 1]], axis=-1)
    return 0.5 * engine.physics.spring_constant * ((r - net.rest_lengths) ** 2).sum(axis=1)


@pytest.mark.parametrize(("engine", "platform", "replicas", "samples"),
                         [("native", "Reference", 24, 40), ("native", "CPU", 24, 40), ("native", "OpenCL", 8, 40),
                          ("windowed", "Reference", 12, 40), ("per-event", "Reference", 1, 300)])
def test_equipartition_of_spring_energy_on_an_icosphere(engine, platform, replicas, samples):
    """Hookean icosphere(2), no pressure, kT = 1e-6 K: mean spring energy M kT / 2 = 240 kT (its
    rigidity matrix has full rank 480 = 3N - 6, so each spring is one harmonic mode's worth). The
    error is that of the per-replica means (independent replicas), or for one replica of the
    means of blocks of 10 samples (20 time units = 10 / gamma). The network's anharmonicity
    adds a relative excess proportional to kT: +1.8 % at kT = 1e-4 K (measured), 0.02 % here."""
    kT = 1e-6
    # gamma = 0.5 is near the critical damping of the softest mode (omega^2 = 0.046 K/m).
    props = {"Precision": "double"} if platform == "OpenCL" else None
    shells = shell_engine(engine, platform, replicas, friction=0.5, dt=0.05, kT=kT, props=props)
    shells.step(600)  # 30 time units, 15 / gamma
    energies = []
    for _ in range(samples):
        shells.step(40)  # 2 time units
        energies.append(spring_energies(shells, shells.positions()))
    if engine == "native":  # the force's own energy is the NumPy one
        assert shells.context.getState(getEnergy=True).getPotentialEnergy()._value == pytest.approx(
            energies[-1].sum(), rel=1e-9)
    energies = np.array(energies) / (shells.network.n_springs * kT / 2)
    ratio, error = mean_and_error(energies[:, 0].reshape(-1, 10).mean(axis=1) if replicas == 1
                                  else energies.mean(axis=0))
    assert error < 0.01
    assert abs(ratio - 1) < 4 * error, (ratio, error)


def test_centre_of_mass_diffuses_with_kT_over_N_zeta():
    """The centre of mass of a shell is a free particle of mass N m and friction N zeta: its
    displacement over n steps has variance dt^2 kT/(N m) sum_jk a^|j-k|, a = exp(-gamma dt) (the
    exact discrete OU sum), 2 D t - 2 D/gamma (1 - ...) with D = kT / (N zeta) at long times."""
    if "Reference" not in native.PLATFORMS:
        pytest.skip(f"native plugin not built: {native.UNAVAILABLE_REASON}")
    kT, friction, dt, replicas, windows, steps = 0.2, 6.0, 0.02, 24, 16, 100
    shells = shell_engine("native", "Reference", replicas, friction=friction, dt=dt, kT=kT,
                          network=icosphere(1))
    n = shells.network.n_vertices
    shells.step(200)
    centres = [shells.positions().mean(axis=1)]
    for _ in range(windows):
        shells.step(steps)
        centres.append(shells.positions().mean(axis=1))
    squares = (np.diff(np.array(centres), axis=0) ** 2).mean(axis=(1, 2))  # (windows,) per coordinate
    a = np.exp(-friction / shells.physics.mass * dt)
    pair_sum = steps * (1 + a) / (1 - a) - 2 * a * (1 - a**steps) / (1 - a) ** 2
    expected = dt**2 * kT / (n * shells.physics.mass) * pair_sum
    D = kT / (n * friction)
    assert expected == pytest.approx(2 * D * steps * dt, rel=0.1)  # t = 2 = 12 / gamma: nearly diffusive
    msd, error = mean_and_error(squares)
    assert error < 0.06 * expected
    assert abs(msd - expected) < 4 * error, (msd, expected, error)


def _run_native(platform: str, props: dict, steps: int = 300, *, checkpoint_at: int | None = None) -> np.ndarray:
    """Positions (R, N, 3) after ``steps`` of 6 thermal cubic icosphere(1) shells at p = 0.1 (with
    ``checkpoint_at``: checkpointed there, stepped on, restored and stepped to the end again)."""
    shells = ENGINES["native"](icosphere(1), 6, mm.Platform.getPlatformByName(platform), props,
                               physics=ShellPhysics(pressure=0.1, temperature=0.05, noise_seed=11))
    if checkpoint_at is None:
        shells.step(steps)
        return shells.positions()
    shells.step(checkpoint_at)
    state = shells.save_state()
    shells.step(steps - checkpoint_at)
    first = shells.positions()
    shells.step(17)
    shells.load_state(state)
    shells.step(steps - checkpoint_at)
    assert np.array_equal(first, shells.positions())
    return first


@needs_native
def test_native_cpu_runs_are_reference_runs_bit_for_bit_on_any_thread_count():
    """The noise depends on (seed, step, particle) only: CPU with 1 or 2 threads = Reference, bit for bit."""
    reference = _run_native("Reference", {})
    assert np.abs(reference - icosphere(1).positions).max() > 1e-3  # the noise moved them
    for threads in ("1", "2"):
        assert np.array_equal(_run_native("CPU", {"Threads": threads}), reference)


@pytest.mark.skipif("OpenCL" not in native.PLATFORMS, reason="no OpenCL kernels of the plugin here")
def test_native_opencl_draws_the_reference_noise():
    """The GPU kernel draws the same normals (ShellNoise.h): in double precision the run matches
    Reference to rounding."""
    got = _run_native("OpenCL", {"Precision": "double"})
    assert np.abs(got - _run_native("Reference", {})).max() < 1e-9


@needs_native
@pytest.mark.parametrize("platform", ["Reference", "CPU"])
def test_native_thermal_run_resumes_bit_for_bit_from_a_checkpoint(platform):
    """The checkpoint holds the step count, which is all the noise's state."""
    assert np.array_equal(_run_native(platform, {}, checkpoint_at=120), _run_native(platform, {}))


@pytest.mark.parametrize("engine", ["per-event", "windowed"])
def test_custom_thermal_run_resumes_bit_for_bit_from_a_checkpoint_on_reference(engine):
    """OpenMM's Reference checkpoints hold the CustomIntegrator's random state."""
    shells = ENGINES[engine](icosphere(1), 1, mm.Platform.getPlatformByName("Reference"),
                             physics=ShellPhysics(pressure=0.1, temperature=0.05, noise_seed=11))
    shells.step(50)
    state = shells.save_state()
    shells.step(80)
    first = shells.positions()
    shells.load_state(state)
    shells.step(80)
    assert np.array_equal(first, shells.positions())
    assert np.abs(first - icosphere(1).positions).max() > 1e-3


def test_temperature_zero_builds_the_athermal_integrator():
    """kT = 0: the same computation as before thermal noise existed (no gaussian, no kT variable)."""
    integrator = FrictionLeapfrogIntegrator(0.01, 6.0, temperature=0.0, noise_seed=4)
    steps = [integrator.getComputationStep(i)[2] for i in range(integrator.getNumComputations())]
    assert steps == ["exp(-friction*dt/m)*v + exp(-0.5*friction*dt/m)*dt*f0/m", "x + dt*v"]
    assert integrator.getNumGlobalVariables() == 1 and integrator.getNumPerDofVariables() == 0


#: A small thermal scene for the FDT: icosphere(1) at the fullerene's ground radius, p0 = 0.1, kT = 0.01.
SMALL_THERMAL = ["integrator.engine=\"native\"", "integrator.temperature=0.01", "run.equilibrate=150",
                 "excitations.mode=\"none\"", "network.kind=\"icosphere\"", "network.subdivisions=1",
                 "network.radius=3.4624"]


@needs_native
def test_fluctuation_dissipation_holds_for_a_thermal_shell():
    """T_eff(t) = 3 dp [C_VV(0) - C_VV(t)] / d<V(t)> = kT at every lag, within 3 jackknife errors, each
    below 15 % (and below 5 % at the first lag), so a noise of the wrong amplitude fails."""
    from openmm_shell.analysis.fdt import fdt_study
    from openmm_shell.run.scenes import load_scene

    scene = load_scene("periodic", SMALL_THERMAL + ["run.replicas=16"])
    result = fdt_study(scene, 0.002, cycles=4, window=10.0, interval=0.5, decorrelation=20.0)
    assert result.temperature == 0.01 and len(result.lags) == 20
    assert np.all(result.T_eff_error < 0.15 * 0.01) and result.T_eff_error[0] < 0.05 * 0.01
    assert np.all(np.abs(result.T_eff - 0.01) < 3 * result.T_eff_error), result.T_eff
    # The response grows towards the static one, 3 dp Var V / kT.
    assert np.all(np.diff(result.response) > 0)
    assert result.response[-1] == pytest.approx(3 * 0.002 * result.volume_variance / 0.01, rel=0.2)


@needs_native
def test_fdt_command_writes_its_table_and_refuses_bad_input_in_one_line(tmp_path, capsys):
    from openmm_shell.cli import main

    args = ["fdt", "periodic", "--out", str(tmp_path), "--replicas", "2", "--cycles", "1", "--window", "1",
            "--decorrelation", "1"] + [a for o in SMALL_THERMAL[:2] + ["run.equilibrate=1"] for a in ("--set", o)]
    assert main(args) == 0
    rows = (tmp_path / "fdt.csv").read_text().splitlines()
    assert rows[0].startswith("t,dV,") and len(rows) == 3
    assert (tmp_path / "fdt.png").stat().st_size > 0
    for extra, message in ((["--dp", "-1"], "--dp = -1: must be a finite number in [1e-9, 1]"),
                           (["--set", "pressure.feedback=\"negative\""], "pressure.feedback"),
                           (["--replicas", "1"], "--replicas = 1: must be an integer in [2, 1e6]"),
                           (["--set", "integrator.temperature=-1.0"], "integrator.temperature")):
        capsys.readouterr()
        try:
            status = main(args + extra)
        except SystemExit as exc:  # refused by the option's own check, while the arguments are parsed
            status = exc.code
        err = capsys.readouterr().err
        assert status == 2 and message in err and err.count("\n") == 1, err


@needs_native
def test_fdt_command_stops_on_a_diverging_shell_like_a_run(tmp_path, capsys):
    """Stiff excitations at dt = 0.1 diverge at the first record: the study stops as a run's guard
    stops it, exit 3, one line naming the step and the setting to change, and writes nothing."""
    from openmm_shell.cli import main

    out = tmp_path / "fdt"
    argv = ["fdt", "periodic", "--out", str(out), "--replicas", "2", "--cycles", "1", "--window", "5",
            "--interval", "1", "--decorrelation", "1"] + [a for o in ("run.equilibrate=1", "integrator.dt=0.1",
                                                                       "output.interval=1", "excitations.stiffness=1e3")
                                                           for a in ("--set", o)]
    assert main(argv) == 3
    assert capsys.readouterr().err == ("openmm-shell fdt: study stopped: step 10 (t = 1): positions are NaN/Inf - the "
                                       "integration diverged; lower integrator.dt (stiff excited springs need a "
                                       "smaller step)\n")
    assert list(out.iterdir()) == []


@needs_native
@pytest.mark.parametrize(("dp", "message"), [
    (1e3, r"^step 200 \(t = 2\): the shells at p0 \+ dp diverged \(volume NaN/Inf\) while those at p0 did not - "
          r"the pressure step dp = 1000.0 is too large for a linear response; lower dp \(--dp\)$"),
    (1e-300, r"^T_eff at t = 1 is not finite: the response d<V\(t\)> there is 0.0 \(a pressure step dp = 1e-300 too "
             r"small to move the volume\); raise dp \(--dp\)$"),
])
def test_fdt_study_stops_on_a_result_that_is_not_finite(dp, message):
    """A pressure step that blows the perturbed shells up (dp = 1e300 printed "T_eff from nan +/-
    nan" with exit 0), or one too small to move the volume (T_eff = 0 / 0): BlowUpError naming what
    tripped and the setting to change, not a table of NaN."""
    from openmm_shell.analysis.fdt import fdt_study
    from openmm_shell.run.guards import BlowUpError
    from openmm_shell.run.scenes import load_scene

    scene = load_scene("thermal", ["run.replicas=2", "run.equilibrate=1"])
    with pytest.raises(BlowUpError, match=message):
        fdt_study(scene, dp, cycles=1, window=2.0, interval=1.0, decorrelation=1.0)


@pytest.mark.parametrize("overrides", [[], ["integrator.temperature=0"]])
def test_fdt_study_refuses_a_scene_where_nothing_fluctuates(overrides):
    """pressure-step (no noise, no excitations), and thermal at kT = 0: the response and the
    correlation are deterministic, their ratio (a "T_eff" of 1.47 with exit 0) is noise."""
    from openmm_shell.analysis.fdt import fdt_study
    from openmm_shell.run.scenes import load_scene

    scene = load_scene("thermal" if overrides else "pressure-step", overrides + ["run.replicas=2"])
    with pytest.raises(ValueError, match=r"^nothing fluctuates in this scene \(integrator.temperature = 0 and "
                                         r"excitations.mode = \"none\"\): the FDT study needs integrator.temperature "
                                         r"> 0 or excitations$"):
        fdt_study(scene, 0.002, cycles=1, window=1.0, interval=0.5, decorrelation=1.0)


@pytest.mark.parametrize(("value", "message"), [("-0.5", "out of range"), ("inf", "must be finite"),
                                                ("nan", "must be finite"), ("\"hot\"", "must be")])
def test_scene_refuses_a_bad_temperature_in_one_line(value, message):
    from openmm_shell.run.scenes import SceneError, load_scene

    with pytest.raises(SceneError, match=rf"^integrator.temperature {message}|^integrator.temperature must be"):
        load_scene("periodic", [f"integrator.temperature={value}"])


def test_scene_noise_seed_defaults_to_the_run_seed():
    from openmm_shell.run.scenes import load_scene

    assert load_scene("thermal", ["run.seed=9"]).physics().noise_seed == 9
    assert load_scene("thermal", ["run.seed=9", "integrator.noise_seed=4"]).physics().noise_seed == 4
    assert load_scene("periodic").physics().temperature == 0.0
