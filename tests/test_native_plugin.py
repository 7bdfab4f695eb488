"""The native OpenMM plugin (openmm_shell.native): C++ ShellForce and FrictionLeapfrogIntegrator.

Every number is checked against independent NumPy math (spring laws, -3 p V, p * sum a_i n_i,
the feedback law, the friction leapfrog formula) or against finite differences of the plugin's
own energy.  Each test names its platform (Reference or CPU)."""

import numpy as np
import openmm as mm
import pytest
from openmm import app, unit

from openmm_shell import native
from openmm_shell.model.network import fullerene

if not native.AVAILABLE:
    pytest.skip(f"native plugin unavailable: {native.UNAVAILABLE_REASON}", allow_module_level=True)

ShellForce = native.ShellForce
NativeIntegrator = native.NativeFrictionLeapfrogIntegrator

NETWORK = fullerene()
N = NETWORK.n_vertices
PLATFORMS = ["Reference", "CPU"]
LAWS = {"cubic": ShellForce.Cubic, "hookean": ShellForce.Hookean}
FORCE_UNIT = unit.kilojoule_per_mole / unit.nanometer


# ---------------------------------------------------------------- helpers


def platform(name: str) -> mm.Platform:
    return mm.Platform.getPlatformByName(name)


def deformed(seed: int, inflation: float = 1.5, copies: int = 1, spacing: float = 30.0) -> np.ndarray:
    """``copies`` fullerenes, each scaled by ``inflation`` plus Gaussian noise of 0.1, side by side."""
    rng = np.random.default_rng(seed)
    blocks = []
    for i in range(copies):
        x = inflation * np.array(NETWORK.positions) + 0.1 * rng.standard_normal((N, 3))
        blocks.append(x + np.array([spacing * i, 0.0, 0.0]))
    return np.concatenate(blocks)


def shell_force(
    copies: int = 1,
    pressure: float = 0.1,
    law=ShellForce.Cubic,
    stiffness: float = 1.0,
    springs: bool = True,
) -> ShellForce:
    """A ShellForce holding ``copies`` fullerene shells (particles 92 i ... 92 i + 91)."""
    force = ShellForce()
    force.setSpringLaw(law)
    for c in range(copies):
        shell = force.addShell(pressure)
        offset = N * c
        for a, b, d in NETWORK.triangles:
            force.addTriangle(shell, int(a) + offset, int(b) + offset, int(d) + offset)
        if springs:
            for (a, b), length in zip(NETWORK.springs, NETWORK.rest_lengths, strict=True):
                force.addSpring(int(a) + offset, int(b) + offset, stiffness, float(length))
    return force


def make_system(*forces: mm.Force, n: int = N, masses=None) -> mm.System:
    system = mm.System()
    for i in range(n):
        system.addParticle(1.0 if masses is None else float(masses[i]))
    for force in forces:
        system.addForce(force)
    return system


def make_context(system, platform_name, integrator=None, properties=None) -> mm.Context:
    integrator = integrator if integrator is not None else mm.VerletIntegrator(0.001)
    if properties:
        return mm.Context(system, integrator, platform(platform_name), properties)
    return mm.Context(system, integrator, platform(platform_name))


def energy_and_forces(context: mm.Context, x: np.ndarray | None = None, groups=-1):
    if x is not None:
        context.setPositions(x)
    state = context.getState(getEnergy=True, getForces=True, groups=groups)
    energy = state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)
    return energy, np.array(state.getForces(asNumpy=True).value_in_unit(FORCE_UNIT))


def numpy_springs(x, pairs, stiffness, rest, law):
    """Energy and forces of springs, directly from Eqs. 3 and 8."""
    d = x[pairs[:, 0]] - x[pairs[:, 1]]
    r = np.linalg.norm(d, axis=1)
    if law == ShellForce.Cubic:
        u = stiffness * rest**2 * (r / rest - 1) ** 4 / 4
        dudr = stiffness * rest * (r / rest - 1) ** 3
    else:
        u = stiffness * (r - rest) ** 2 / 2
        dudr = stiffness * (r - rest)
    f = np.zeros_like(x)
    fij = -(dudr / r)[:, None] * d
    np.add.at(f, pairs[:, 0], fij)
    np.add.at(f, pairs[:, 1], -fij)
    return u.sum(), f


def numpy_shell(x, triangles):
    """Volume (1/6) sum r_a . (r_b x r_c), area sum |a_i n_i| and per-vertex sum of a_i n_i."""
    ra, rb, rc = x[triangles[:, 0]], x[triangles[:, 1]], x[triangles[:, 2]]
    volume = np.einsum("ij,ij->", ra, np.cross(rb, rc)) / 6
    an = 0.5 * np.cross(rb - ra, rc - ra)
    area = np.linalg.norm(an, axis=1).sum()
    per_vertex = np.zeros_like(x)
    for k in range(3):
        np.add.at(per_vertex, triangles[:, k], an)
    return volume, area, per_vertex


def relative_error(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(np.asarray(b))))


# ---------------------------------------------------------------- (a) forces = -grad E


@pytest.mark.parametrize("platform_name", PLATFORMS)
@pytest.mark.parametrize("law", LAWS.values(), ids=LAWS.keys())
def test_forces_are_minus_gradient_of_energy(platform_name, law):
    x = deformed(seed=1)
    context = make_context(make_system(shell_force(pressure=0.1, law=law)), platform_name)
    _, f = energy_and_forces(context, x)
    h = 1e-5
    fd = np.empty_like(x)
    for i in range(N):
        for j in range(3):
            xp, xm = x.copy(), x.copy()
            xp[i, j] += h
            xm[i, j] -= h
            fd[i, j] = -(energy_and_forces(context, xp)[0] - energy_and_forces(context, xm)[0]) / (2 * h)
    assert relative_error(f, fd) < 1e-6


# ---------------------------------------------------------------- (b), (c) energy and pressure force


@pytest.mark.parametrize("platform_name", PLATFORMS)
@pytest.mark.parametrize("law", LAWS.values(), ids=LAWS.keys())
def test_energy_is_springs_plus_minus_3pV(platform_name, law):
    x = deformed(seed=2)
    p = 0.07
    context = make_context(make_system(shell_force(pressure=p, law=law, stiffness=1.3)), platform_name)
    energy, f = energy_and_forces(context, x)
    u_springs, f_springs = numpy_springs(x, NETWORK.springs, 1.3, NETWORK.rest_lengths, law)
    volume, _, per_vertex = numpy_shell(x, NETWORK.triangles)
    expected = u_springs - 3 * p * volume
    assert abs(energy - expected) <= 1e-12 * abs(expected)
    assert relative_error(f, f_springs + p * per_vertex) < 1e-12


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_pressure_force_is_p_times_vector_areas(platform_name):
    x = deformed(seed=3)
    p = 0.25
    context = make_context(make_system(shell_force(pressure=p, springs=False)), platform_name)
    energy, f = energy_and_forces(context, x)
    volume, area, per_vertex = numpy_shell(x, NETWORK.triangles)
    assert relative_error(f, p * per_vertex) < 1e-12
    assert abs(energy + 3 * p * volume) <= 1e-12 * abs(3 * p * volume)
    force = ShellForce.cast(context.getSystem().getForce(0))
    assert force.getShellAreas(context)[0] == pytest.approx(area, rel=1e-12)
    assert force.getShellPressures(context) == (p,)


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_pressure_changed_mid_run(platform_name):
    x = deformed(seed=4)
    force = shell_force(pressure=0.1, springs=False)
    system = make_system(force)
    context = make_context(system, platform_name)
    force.setShellPressure(0, 0.3)
    assert force.getShellPressure(0) == 0.3
    _, f_before = energy_and_forces(context, x)
    force.updateParametersInContext(context)
    _, f_after = energy_and_forces(context, x)
    _, _, per_vertex = numpy_shell(x, NETWORK.triangles)
    assert relative_error(f_before, 0.1 * per_vertex) < 1e-12
    assert relative_error(f_after, 0.3 * per_vertex) < 1e-12


# ---------------------------------------------------------------- (d) area feedback


@pytest.mark.parametrize("platform_name", PLATFORMS)
@pytest.mark.parametrize("gain", [-1, 1])
def test_feedback_pressure(platform_name, gain):
    p0, a0, amax = 0.1, 200.0, 600.0
    force = shell_force(copies=2)
    for shell in range(2):
        force.setShellFeedback(shell, gain, p0, a0, amax)
    assert force.getShellFeedback(1) == (gain, p0, a0, amax)
    context = make_context(make_system(force, n=2 * N), platform_name)
    x = deformed(seed=5, copies=2)
    x[N:] = 1.3 * (x[N:] - x[N:].mean(axis=0)) + x[N:].mean(axis=0)  # a bigger second shell
    _, f = energy_and_forces(context, x)
    areas, pressures = force.getShellAreas(context), force.getShellPressures(context)
    expected_f = np.zeros_like(x)
    for shell in range(2):
        xs = x[N * shell : N * (shell + 1)]
        _, area, per_vertex = numpy_shell(xs, NETWORK.triangles)
        p = p0 * (1 + gain * (area - a0) / (amax - a0))
        assert areas[shell] == pytest.approx(area, rel=1e-12)
        assert pressures[shell] == pytest.approx(p, rel=1e-12)
        _, f_springs = numpy_springs(xs, NETWORK.springs, 1.0, NETWORK.rest_lengths, ShellForce.Cubic)
        expected_f[N * shell : N * (shell + 1)] = f_springs + p * per_vertex
    assert pressures[0] != pytest.approx(pressures[1])
    assert relative_error(f, expected_f) < 1e-12


def test_areas_are_nan_before_the_first_evaluation_on_reference():
    force = shell_force()
    context = make_context(make_system(force), "Reference")
    assert np.isnan(force.getShellAreas(context)[0])
    energy_and_forces(context, deformed(seed=6))
    assert np.isfinite(force.getShellAreas(context)[0])


# ---------------------------------------------------------------- (e) excitation windows

EX_STIFFNESS, EX_FACTOR = 10.0, 0.5
EXCITED = [3, 100, 200]


def excited_reference_force(excited: bool) -> ShellForce:
    """The same network with the EXCITED springs' parameters changed explicitly (or not)."""
    force = shell_force()
    if excited:
        for s in EXCITED:
            a, b, k, length = force.getSpringParameters(s)
            force.setSpringParameters(s, a, b, EX_STIFFNESS, EX_FACTOR * length)
    return force


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_window_forces_inside_and_outside(platform_name):
    x = deformed(seed=7)
    force = shell_force()
    force.setExcitation(EX_STIFFNESS, EX_FACTOR)
    assert (force.getExcitedStiffness(), force.getExcitedLengthFactor()) == (EX_STIFFNESS, EX_FACTOR)
    for s in EXCITED:
        force.addWindow(s, 10, 20)
        force.addWindow(s, 30, 31)
    assert force.getWindowParameters(1) == (EXCITED[0], 30, 31)
    context = make_context(make_system(force), platform_name)
    _, f_base = energy_and_forces(make_context(make_system(excited_reference_force(False)), platform_name), x)
    _, f_ex = energy_and_forces(make_context(make_system(excited_reference_force(True)), platform_name), x)
    assert relative_error(f_ex, f_base) > 1e-3
    # Forwards, then backwards (as after loadCheckpoint): the window cursors re-search.
    schedule = [(0, False), (9, False), (10, True), (19, True), (20, False), (30, True), (31, False)]
    schedule += [(5, False), (15, True), (1000, False), (12, True)]
    for step, excited in schedule:
        context.setStepCount(step)
        _, f = energy_and_forces(context, x)
        np.testing.assert_array_equal(f, f_ex if excited else f_base, err_msg=f"step {step}")


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_window_transitions_at_exact_steps_with_native_integrator(platform_name):
    """A window [on, off) gives exactly the trajectory of switching the parameters by hand at on and off."""
    on, off, total = 5, 9, 14
    x0 = deformed(seed=8, inflation=1.3)
    windowed = shell_force()
    windowed.setExcitation(EX_STIFFNESS, EX_FACTOR)
    for s in EXCITED:
        windowed.addWindow(s, on, off)
    manual = shell_force()
    base = {s: manual.getSpringParameters(s) for s in EXCITED}
    contexts = []
    for force in (windowed, manual):
        context = make_context(make_system(force), platform_name, NativeIntegrator(0.01, 6.0))
        context.setPositions(x0)
        contexts.append(context)
    for step in range(total):
        if step in (on, off):
            for s in EXCITED:
                a, b, k, length = base[s]
                if step == on:
                    manual.setSpringParameters(s, a, b, EX_STIFFNESS, EX_FACTOR * length)
                else:
                    manual.setSpringParameters(s, a, b, k, length)
            manual.updateParametersInContext(contexts[1])
        for context in contexts:
            context.getIntegrator().step(1)
    xw, xm = (c.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer) for c in contexts)
    assert contexts[0].getStepCount() == total
    np.testing.assert_array_equal(xw, xm)
    # One step late or early is visible.
    late = shell_force()
    late.setExcitation(EX_STIFFNESS, EX_FACTOR)
    for s in EXCITED:
        late.addWindow(s, on + 1, off)
    context = make_context(make_system(late), platform_name, NativeIntegrator(0.01, 6.0))
    context.setPositions(x0)
    context.getIntegrator().step(total)
    xl = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    assert np.max(np.abs(xl - xw)) > 1e-8


def test_clear_windows_on_reference():
    x = deformed(seed=9)
    force = shell_force()
    force.setExcitation(EX_STIFFNESS, EX_FACTOR)
    for s in EXCITED:
        force.addWindow(s, 0, 100)
    context = make_context(make_system(force), "Reference")
    _, f_ex = energy_and_forces(context, x)
    force.clearWindows()
    assert force.getNumWindows() == 0
    force.updateParametersInContext(context)
    _, f = energy_and_forces(context, x)
    _, f_base = energy_and_forces(make_context(make_system(shell_force()), "Reference"), x)
    np.testing.assert_array_equal(f, f_base)
    assert relative_error(f_ex, f_base) > 1e-3


# ---------------------------------------------------------------- (f) updateParametersInContext


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_update_parameters_changes_just_changed_springs(platform_name):
    x = deformed(seed=10)
    force = shell_force()
    context = make_context(make_system(force), platform_name)
    _, f0 = energy_and_forces(context, x)
    a, b, k, length = force.getSpringParameters(42)
    force.setSpringParameters(42, a, b, 3.0, 0.8 * length)
    _, f_stale = energy_and_forces(context, x)
    np.testing.assert_array_equal(f_stale, f0)  # nothing reaches the Context before the update
    force.updateParametersInContext(context)
    energy, f1 = energy_and_forces(context, x)
    changed = np.zeros(N, bool)
    changed[[a, b]] = True
    assert np.all(f1[~changed] == f0[~changed])
    assert np.all(np.abs(f1[changed] - f0[changed]).max(axis=1) > 1e-6)
    fresh = shell_force()
    fresh.setSpringParameters(42, a, b, 3.0, 0.8 * length)
    expected_energy, expected_f = energy_and_forces(make_context(make_system(fresh), platform_name), x)
    np.testing.assert_array_equal(f1, expected_f)
    assert energy == expected_energy


def test_update_parameters_cannot_change_particles_on_reference():
    force = shell_force()
    context = make_context(make_system(force), "Reference")
    a, b, k, length = force.getSpringParameters(0)
    force.setSpringParameters(0, a, b + 1, k, length)
    with pytest.raises(mm.OpenMMException, match="particles of spring 0"):
        force.updateParametersInContext(context)


# ---------------------------------------------------------------- (g) native integrator


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_native_integrator_one_step_formula(platform_name):
    rng = np.random.default_rng(11)
    masses = rng.uniform(0.5, 2.0, N)
    masses[7] = 0.0  # does not move
    dt, zeta = 0.01, 6.0
    system = make_system(shell_force(pressure=0.1), masses=masses)
    integrator = NativeIntegrator(dt, zeta)
    assert (integrator.getStepSize().value_in_unit(unit.picosecond), integrator.getFriction()) == (dt, zeta)
    context = make_context(system, platform_name, integrator)
    x = deformed(seed=12)
    v = rng.standard_normal((N, 3))
    context.setPositions(x)
    context.setVelocities(v)
    _, f = energy_and_forces(context)
    integrator.step(1)
    state = context.getState(getPositions=True, getVelocities=True)
    x1 = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    v1 = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    m = np.where(masses > 0, masses, 1.0)[:, None]
    v_expected = np.exp(-zeta * dt / m) * v + np.exp(-zeta * dt / (2 * m)) * dt * f / m
    x_expected = x + dt * v_expected
    moving = masses > 0
    v_expected[~moving], x_expected[~moving] = v[~moving], x[~moving]
    assert relative_error(v1, v_expected) < 1e-14
    assert relative_error(x1, x_expected) < 1e-14
    np.testing.assert_array_equal(x1[7], x[7])
    assert context.getStepCount() == 1
    assert state.getTime().value_in_unit(unit.picosecond) == pytest.approx(dt, rel=1e-15)
    kinetic = context.getState(getEnergy=True).getKineticEnergy().value_in_unit(unit.kilojoule_per_mole)
    assert kinetic == pytest.approx(0.5 * np.sum(masses[:, None] * v1**2), rel=1e-12)


def test_native_integrator_with_openmm_forces_and_force_groups_on_reference():
    """The integrator with a HarmonicBondForce only, and integration force groups."""
    system = make_system(n=2)
    bond = mm.HarmonicBondForce()
    bond.addBond(0, 1, 1.0, 100.0)
    bond.setForceGroup(1)
    system.addForce(bond)
    pull = mm.CustomExternalForce("-x")
    pull.addParticle(0)
    pull.setForceGroup(2)
    system.addForce(pull)
    integrator = NativeIntegrator(0.001, 1.0)
    integrator.setIntegrationForceGroups({1})
    context = make_context(system, "Reference", integrator)
    context.setPositions([[0, 0, 0], [1.2, 0, 0]])
    integrator.step(1)
    v = context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    dt, zeta = 0.001, 1.0
    f0 = 100.0 * 0.2  # only the bond (group 1) acts: pulls particle 0 towards +x
    assert v[0, 0] == pytest.approx(np.exp(-zeta * dt / 2) * dt * f0, rel=1e-12)
    assert v[1, 0] == pytest.approx(-np.exp(-zeta * dt / 2) * dt * f0, rel=1e-12)


# ---------------------------------------------------------------- (h) serialization


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_xml_round_trip(platform_name):
    force = shell_force(copies=2, law=ShellForce.Hookean, stiffness=0.7)
    force.setShellFeedback(1, -1, 0.1, 200.0, 600.0)
    force.setExcitation(7.0, 0.6)
    force.addWindow(5, 0, 10)
    force.addWindow(N + 9, 3, 4)
    force.setForceGroup(3)
    force.setName("shells")
    system = make_system(force, n=2 * N)
    copy = mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(system))
    force_copy = ShellForce.cast(copy.getForce(0))
    assert ShellForce.isinstance(copy.getForce(0))
    assert (force_copy.getForceGroup(), force_copy.getName(), force_copy.getSpringLaw()) == (
        3,
        "shells",
        ShellForce.Hookean,
    )
    assert force_copy.getShellFeedback(1) == (-1, 0.1, 200.0, 600.0)
    assert [force_copy.getWindowParameters(i) for i in range(2)] == [(5, 0, 10), (N + 9, 3, 4)]
    x = deformed(seed=13, copies=2)
    e1, f1 = energy_and_forces(make_context(system, platform_name), x)
    e2, f2 = energy_and_forces(make_context(copy, platform_name), x)
    assert e1 == e2
    np.testing.assert_array_equal(f1, f2)
    # The Force alone, and the integrator.
    alone = ShellForce.cast(mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(force)))
    assert alone.getNumSprings() == force.getNumSprings()
    e3, f3 = energy_and_forces(make_context(make_system(alone, n=2 * N), platform_name), x)
    assert e3 == e1
    np.testing.assert_array_equal(f3, f1)
    integrator = NativeIntegrator(0.02, 3.5)
    integrator.setIntegrationForceGroups({0, 3})
    integrator_copy = NativeIntegrator.cast(mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(integrator)))
    assert (integrator_copy.getStepSize().value_in_unit(unit.picosecond), integrator_copy.getFriction()) == (0.02, 3.5)
    assert integrator_copy.getIntegrationForceGroups() == integrator.getIntegrationForceGroups()


# ---------------------------------------------------------------- (i) CPU against Reference, thread counts


def test_cpu_forces_equal_reference():
    copies = 20
    force_args = dict(copies=copies, pressure=0.1)
    x = deformed(seed=14, copies=copies)
    e_ref, f_ref = energy_and_forces(make_context(make_system(shell_force(**force_args), n=copies * N), "Reference"), x)
    e_cpu, f_cpu = energy_and_forces(make_context(make_system(shell_force(**force_args), n=copies * N), "CPU"), x)
    # The CPU kernel runs the Reference arithmetic in double precision: equal to 1e-6 as asked, in fact exactly.
    assert relative_error(f_cpu, f_ref) < 1e-6
    assert abs(e_cpu - e_ref) <= 1e-6 * abs(e_ref)
    np.testing.assert_array_equal(f_cpu, f_ref)


@pytest.mark.parametrize("min_shells", ["1", None])
def test_cpu_result_does_not_depend_on_thread_count(monkeypatch, min_shells):
    """64 small shells, 1000 native steps on CPU with 1 and with 2 threads: identical positions."""
    if min_shells is not None:  # force the threaded path whatever the measured default threshold
        monkeypatch.setenv("OPENMM_SHELL_CPU_MIN_SHELLS", min_shells)
    copies = 64
    x0 = deformed(seed=15, copies=copies, inflation=1.2)
    final = []
    for threads in ("1", "2"):
        force = shell_force(copies=copies, pressure=0.1)
        force.setExcitation(10.0, 0.5)
        for c in range(copies):
            force.addWindow(c * 270 + c % 270, 100 + c, 400 + c)
        context = make_context(
            make_system(force, n=copies * N), "CPU", NativeIntegrator(0.01, 6.0), {"Threads": threads}
        )
        assert context.getPlatform().getPropertyValue(context, "Threads") == threads
        context.setPositions(x0)
        context.getIntegrator().step(1000)
        final.append(context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer))
    assert np.max(np.abs(final[0] - x0)) > 1e-3
    np.testing.assert_array_equal(final[0], final[1])


# ---------------------------------------------------------------- (j) with OpenMM's own forces


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_shell_force_with_harmonic_bond_force(platform_name):
    x = np.concatenate([deformed(seed=16), [[50.0, 0, 0], [51.5, 0, 0]]])
    force = shell_force()
    bond = mm.HarmonicBondForce()
    bond.addBond(N, N + 1, 1.0, 20.0)
    bond.addBond(0, 1, 1.0, 5.0)
    bond.setForceGroup(1)
    system = make_system(force, bond, n=N + 2)
    context = make_context(system, platform_name)
    e_all, f_all = energy_and_forces(context, x)
    e_shell, f_shell = energy_and_forces(context, groups={0})
    e_bond, f_bond = energy_and_forces(context, groups={1})
    assert e_all == pytest.approx(e_shell + e_bond, rel=1e-12)
    r01 = np.linalg.norm(x[0] - x[1])
    assert e_bond == pytest.approx(0.5 * 20.0 * 0.5**2 + 0.5 * 5.0 * (r01 - 1) ** 2, rel=1e-12)
    np.testing.assert_allclose(f_all, f_shell + f_bond, rtol=0, atol=1e-12 * np.abs(f_all).max())


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_hookean_springs_without_shells_equal_harmonic_bond_force(platform_name):
    """Springs whose particles are in no shell; Hooke's law is HarmonicBondForce's 0.5 k (r - r0)^2."""
    x = deformed(seed=19)
    springs = ShellForce()
    springs.setSpringLaw(ShellForce.Hookean)
    bonds = mm.HarmonicBondForce()
    for (a, b), length in zip(NETWORK.springs, NETWORK.rest_lengths, strict=True):
        springs.addSpring(int(a), int(b), 2.5, float(length))
        bonds.addBond(int(a), int(b), float(length), 2.5)
    e1, f1 = energy_and_forces(make_context(make_system(springs), platform_name), x)
    e2, f2 = energy_and_forces(make_context(make_system(bonds), platform_name), x)
    assert e1 == pytest.approx(e2, rel=1e-12)
    assert relative_error(f1, f2) < 1e-12


def test_adding_shells_after_context_creation_is_refused_on_reference():
    force = shell_force()
    context = make_context(make_system(force), "Reference")
    force.addShell(0.1)
    with pytest.raises(mm.OpenMMException, match="cannot change the number of shells"):
        force.updateParametersInContext(context)


# ---------------------------------------------------------------- (k) bad input

OCTAHEDRON = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
OCTA_TRIANGLES = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
OCTA_EDGES = sorted({tuple(sorted((t[i], t[(i + 1) % 3]))) for t in OCTA_TRIANGLES for i in range(3)})


def octahedra(count: int = 1, n_particles: int | None = None):
    """A force with ``count`` octahedral shells (6 particles each) and their 12 edge springs."""
    force = ShellForce()
    for c in range(count):
        shell = force.addShell(0.1)
        for t in OCTA_TRIANGLES:
            force.addTriangle(shell, *(p + 6 * c for p in t))
        for a, b in OCTA_EDGES:
            force.addSpring(a + 6 * c, b + 6 * c, 1.0, 1.4)
    return force, (6 * count if n_particles is None else n_particles)


def _bad_spring_particle():
    f, n = octahedra()
    f.addSpring(0, 6, 1.0, 1.0)
    return f, n


def _bad_triangle_particle():
    f, n = octahedra()
    s = f.addShell(0.1)
    f.addTriangle(s, 0, 1, 99)
    return f, n


def _duplicate_spring():
    f, n = octahedra()
    a, b, _, _ = f.getSpringParameters(4)
    f.addSpring(b, a, 1.0, 1.0)
    return f, n


def _open_surface():
    f = ShellForce()
    s = f.addShell(0.1)
    for t in OCTA_TRIANGLES[:-1]:
        f.addTriangle(s, *t)
    return f, 6


def _flipped_triangle():
    f = ShellForce()
    s = f.addShell(0.1)
    for i, (a, b, c) in enumerate(OCTA_TRIANGLES):
        f.addTriangle(s, *((a, c, b) if i == 0 else (a, b, c)))
    return f, 6


def _empty_shell():
    f, n = octahedra()
    f.addShell(0.2)
    return f, n


def _particle_in_two_shells():
    f, _ = octahedra(2)
    s = f.addShell(0.1)
    for a, b, c in OCTA_TRIANGLES:
        f.addTriangle(s, *(p + 12 if p else 0 for p in (a, b, c)))  # particle 0 again
    return f, 18


def _spring_between_shells():
    f, n = octahedra(2)
    f.addSpring(0, 6, 1.0, 1.0)
    return f, n


def _spring_to_outside():
    f, _ = octahedra()
    f.addSpring(0, 6, 1.0, 1.0)
    return f, 7


def _windows_overlap():
    f, n = octahedra()
    f.addWindow(1, 10, 20)
    f.addWindow(1, 19, 25)
    return f, n


def _window_spring():
    f, n = octahedra()
    f.addWindow(12, 0, 5)
    return f, n


BAD_INPUTS = {
    "spring particle out of range": (_bad_spring_particle, "particle index 6 out of range"),
    "triangle particle out of range": (_bad_triangle_particle, "particle index 99 out of range"),
    "duplicate spring": (_duplicate_spring, "duplicate spring"),
    "open surface": (_open_surface, "do not close a surface"),
    "flipped triangle": (_flipped_triangle, "do not close a surface"),
    "shell without triangles": (_empty_shell, "shell 1 has no triangles"),
    "particle in two shells": (_particle_in_two_shells, "particle 0 is in two shells"),
    "spring joining two shells": (_spring_between_shells, "joins two shells"),
    "spring leaving its shell": (_spring_to_outside, "in no shell"),
    "overlapping windows": (_windows_overlap, "overlap"),
    "window spring out of range": (_window_spring, "spring index 12 out of range"),
}


@pytest.mark.parametrize("platform_name", PLATFORMS)
@pytest.mark.parametrize("case", BAD_INPUTS.keys())
def test_bad_input_is_refused_at_context_creation(platform_name, case):
    build, message = BAD_INPUTS[case]
    force, n = build()
    system = make_system(force, n=n)
    with pytest.raises(mm.OpenMMException) as error:
        make_context(system, platform_name)
    text = str(error.value)
    assert message in text
    assert text.startswith("ShellForce: ")
    assert "\n" not in text


def test_good_octahedra_are_accepted_on_reference():
    force, n = octahedra(3)
    context = make_context(make_system(force, n=n), "Reference")
    x = np.concatenate([OCTAHEDRON + [5.0 * c, 0, 0] for c in range(3)])
    energy, _ = energy_and_forces(context, x)
    assert np.isfinite(energy)
    assert force.getShellAreas(context) == pytest.approx([4 * np.sqrt(3)] * 3, rel=1e-14)


def test_setter_index_checks_and_cast_errors():
    force = ShellForce()
    with pytest.raises(mm.OpenMMException, match="shell index 0 out of range"):
        force.setShellPressure(0, 1.0)
    force.addShell(0.1)
    with pytest.raises(mm.OpenMMException, match="gain"):
        force.setShellFeedback(0, 2, 0.1, 1.0, 2.0)
    with pytest.raises(mm.OpenMMException, match="not a ShellForce"):
        ShellForce.cast(mm.HarmonicBondForce())
    assert not ShellForce.isinstance(mm.HarmonicBondForce())
    assert not force.usesPeriodicBoundaryConditions()


# ---------------------------------------------------------------- (l) OpenMM's integrators


@pytest.mark.parametrize("platform_name", PLATFORMS)
def test_with_verlet_and_custom_integrators(platform_name):
    x0 = deformed(seed=17, inflation=1.2)
    results = []
    custom = mm.CustomIntegrator(0.005)
    custom.addUpdateContextState()
    custom.addComputePerDof("v", "v + dt*f/m")
    custom.addComputePerDof("x", "x + dt*v")
    for integrator in (mm.VerletIntegrator(0.005), custom):
        force = shell_force(pressure=0.05)
        force.addWindow(0, 0, 50)
        context = make_context(make_system(force), platform_name, integrator)
        context.setPositions(x0)
        integrator.step(100)
        x = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        assert np.all(np.isfinite(x))
        assert np.max(np.abs(x - x0)) > 1e-4
        assert force.getShellAreas(context)[0] > 0
        results.append(x)
    # Verlet (leapfrog) and the custom leapfrog are the same scheme.
    np.testing.assert_allclose(results[0], results[1], rtol=0, atol=1e-10)


def test_app_simulation_and_checkpoint_on_cpu():
    force = shell_force(pressure=0.1)
    force.addWindow(1, 20, 40)
    system = make_system(force)
    topology = app.Topology()
    chain = topology.addChain()
    residue = topology.addResidue("SHL", chain)
    for _ in range(N):
        topology.addAtom("C", app.element.carbon, residue)
    simulation = app.Simulation(topology, system, NativeIntegrator(0.01, 6.0), platform("CPU"))
    simulation.context.setPositions(deformed(seed=18))
    simulation.step(30)
    checkpoint = simulation.context.createCheckpoint()
    simulation.step(20)
    after = simulation.context.getState(getPositions=True).getPositions(asNumpy=True)
    simulation.context.loadCheckpoint(checkpoint)  # step count goes back into the window
    assert simulation.context.getStepCount() == 30
    simulation.step(20)
    again = simulation.context.getState(getPositions=True).getPositions(asNumpy=True)
    np.testing.assert_array_equal(after, again)
    assert isinstance(simulation.integrator, mm.Integrator)


def test_add_shell_copies_equals_adding_each_replica():
    """addShellCopies (how NativeEngine builds R replicas) gives the force that adding each replica's
    shell, triangles and springs one by one gives: the same serialized XML. No platform (no Context)."""
    network = fullerene()
    n, replicas = network.n_vertices, 4
    by_hand, copied = native.ShellForce(), native.ShellForce()
    for force, count in ((by_hand, replicas), (copied, 1)):
        for r in range(count):
            shell = force.addShell(0.1)
            force.setShellFeedback(shell, -1, 0.1, 650.0, 1100.0)
            for a, b, c in (network.triangles + r * n).tolist():
                force.addTriangle(shell, a, b, c)
            for (a, b), length in zip((network.springs + r * n).tolist(), network.rest_lengths.tolist(), strict=True):
                force.addSpring(a, b, 1.0, length)
    # by hand, springs came shell by shell; copies append theirs after shell 0's: the same order
    assert copied.addShellCopies(0, replicas - 1, n) == 1
    assert (copied.getNumShells(), copied.getNumTriangles(), copied.getNumSprings()) == (4, 4 * 180, 4 * 270)
    assert mm.XmlSerializer.serialize(copied) == mm.XmlSerializer.serialize(by_hand)
    assert copied.getSpringParameters(3 * 270 + 5)[:2] == tuple(int(i) + 3 * n for i in network.springs[5])
    with pytest.raises(mm.OpenMMException, match="copies >= 0 and particleStride >= 1"):
        copied.addShellCopies(0, 2, 0)
    with pytest.raises(mm.OpenMMException, match="shell"):
        copied.addShellCopies(9, 1, n)
