"""The model at the extremes of its parameters: no friction, huge friction, the time step at the
stability limit, very stiff and very short excitations, a spring at zero length, an inverted
triangle, zero and huge pressure, Hookean runaway, a feedback that drives the pressure negative,
energy bookkeeping, and a long run on the CPU platform against Reference."""

import re
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import openmm as mm
import pytest
from openmm import unit

from openmm_shell.model.excitations import Excitation
from openmm_shell.model.forces import AREA_GROUP, PRESSURE, REST_LENGTH, SPRING_ENERGIES, STIFFNESS, shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import enclosed_volume, fullerene, spring_lengths, triangle_area_vectors
from openmm_shell.model.physics import ShellPhysics
from openmm_shell.model.reference import ReferenceShell, feedback_pressure, spring_forces
from openmm_shell.run.guards import BlowUpError, ShellGuard
from openmm_shell.run.runner import Run
from openmm_shell.run.scenes import load_scene
from openmm_shell.tools.simulate import Variant, excitation_trace, stiffest_spring
from openmm_shell.tools.stability import analytic_dt, largest_stable_dt
from openmm_shell.tools.tradeoff_measure import nonperiodic_run

NETWORK = fullerene()
P0, DT = 0.1, 0.01
GROUND_AREA = NETWORK.total_area()


def state(context: mm.Context) -> tuple[np.ndarray, np.ndarray]:
    s = context.getState(getPositions=True, getVelocities=True)
    return (np.array(s.getPositions(asNumpy=True).value_in_unit(unit.nanometer)),
            np.array(s.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)))


def shell_context(platform: mm.Platform, start: np.ndarray, friction: float, dt: float = DT,
                  pressure: float = P0) -> tuple[mm.Context, FrictionLeapfrogIntegrator, mm.CustomBondForce]:
    integrator = FrictionLeapfrogIntegrator(dt, friction)
    system = shell_system(NETWORK, pressure=pressure)
    context = mm.Context(system, integrator, platform)
    context.setPositions(start)
    context.setVelocities(np.zeros_like(start))
    return context, integrator, system.getForce(0)


def potential(x: np.ndarray, pressure: float = P0) -> float:
    """Springs (energy of Eq. 8, K = 1) - 3 p V, from NumPy."""
    s = spring_lengths(x, NETWORK.springs) / NETWORK.rest_lengths - 1.0
    return float(np.sum(0.25 * NETWORK.rest_lengths**2 * s**4) - 3.0 * pressure * enclosed_volume(x, NETWORK.triangles))


def energy_series(context: mm.Context, integrator: mm.Integrator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """E_n = U(x_n) + (m/2) v(n - 1/2) . v(n + 1/2), n = 0..n-1 (m = 1): the leapfrog's energy, whose
    error is O(dt^2) and bounded (with the half-step kinetic energy alone it errs by O(dt)); and the
    kinetic energy (1/2) |v(n + 1/2)|^2."""
    xs, vs = [], []
    for _ in range(n + 1):
        x, v = state(context)
        xs.append(x)
        vs.append(v)
        integrator.step(1)
    kinetic = np.array([0.5 * np.sum(a * b) for a, b in zip(vs[:-1], vs[1:], strict=True)])
    return (np.array([potential(x) for x in xs[:-1]]) + kinetic,
            np.array([0.5 * np.sum(v * v) for v in vs[1:]]))


def run_scene(scene_name: str, overrides: list[str]) -> tuple[dict | None, str | None, np.ndarray]:
    """The run of a built-in scene with overrides: (summary or None, guard message or None, the
    area.csv rows written, (rows, columns) float64 - none if it stopped before t = 0)."""
    with tempfile.TemporaryDirectory() as out:
        try:
            summary, message = Run.start(load_scene(scene_name, overrides), out, progress=False).run(), None
        except BlowUpError as exc:
            summary, message = None, str(exc)
        log = Path(out) / "area.csv"
        lines = log.read_text().splitlines()[1:] if log.exists() else []
        rows = np.array([[float(x) for x in line.split(",")] for line in lines]) if lines else np.empty((0, 4))
    return summary, message, rows


@pytest.fixture(scope="module")
def perturbed(relaxed_fullerene) -> np.ndarray:
    """The steady state with every coordinate displaced by N(0, 0.05^2) (seed 0): 3.62 energy units
    above it."""
    return relaxed_fullerene + 0.05 * np.random.default_rng(0).standard_normal(relaxed_fullerene.shape)


@pytest.fixture(scope="module")
def stiffest(relaxed_fullerene) -> int:
    """The spring of largest steady stretch l_s / l_eq = 2.10 (the class of 120 hexagon spokes)."""
    return stiffest_spring(NETWORK, relaxed_fullerene)


# --- friction ---------------------------------------------------------------------------------
def test_undamped_energy_oscillates_without_drift(reference_platform, relaxed_fullerene, perturbed):
    """Friction 0: no steady state, and the energy springs - 3pV + kinetic oscillates within O(dt^2)
    over 50 time units (35 periods of the fastest mode, omega_max^2 = 21.3) without drifting."""
    assert potential(perturbed) - potential(relaxed_fullerene) == pytest.approx(3.62, abs=0.01)
    ranges, drifts = {}, {}
    for dt in (0.01, 0.005):
        context, integrator, _ = shell_context(reference_platform, perturbed, friction=0.0, dt=dt)
        energy, kinetic = energy_series(context, integrator, int(round(50.0 / dt)))
        assert energy[0] == pytest.approx(potential(perturbed), abs=1e-6)  # starts at rest
        tenth = len(energy) // 10
        ranges[dt] = energy.max() - energy.min()
        drifts[dt] = abs(energy[-tenth:].mean() - energy[:tenth].mean())
        assert kinetic[-tenth:].mean() > 0.3 * kinetic[:tenth].mean()  # undamped: it keeps moving
    # Measured on Reference: range 6.3e-5 (dt 0.01) and 1.6e-5 (dt 0.005), drift 2.9e-5 and 7.3e-6,
    # against the 3.62 of the perturbation.
    assert ranges[0.01] < 2e-4
    assert drifts[0.01] < 1e-4
    assert 0.2 < ranges[0.005] / ranges[0.01] < 0.3  # O(dt^2): halving dt quarters it
    assert 0.15 < drifts[0.005] / drifts[0.01] < 0.35  # the "drift" is the same O(dt^2) wobble


def test_damped_energy_never_increases(reference_platform, perturbed):
    """Friction 6, constant pressure, no excitations: the energy falls at every step (round-off aside)."""
    context, integrator, _ = shell_context(reference_platform, perturbed, friction=6.0)
    energy, _ = energy_series(context, integrator, 3000)
    increase = np.diff(energy)
    assert increase.max() < 1e-10  # measured: every step lowers it (largest change -2.6e-9)
    assert energy[0] - energy[-1] == pytest.approx(3.62, abs=0.01)  # back to the steady state's energy


def test_huge_friction_freezes_the_shell(reference_platform, relaxed_fullerene, stiffest):
    """Friction 1e6: exp(-zeta dt / m) = exp(-1e4) underflows to 0, so with an excited spring pulling
    nothing moves and nothing is NaN, in OpenMM and in the NumPy reference."""
    context, integrator, springs = shell_context(reference_platform, relaxed_fullerene, friction=1e6)
    a, b, _ = springs.getBondParameters(stiffest)
    springs.setBondParameters(stiffest, a, b, [10.0, 0.5 * NETWORK.rest_lengths[stiffest]])
    springs.updateParametersInContext(context)
    integrator.step(100)
    x, v = state(context)
    np.testing.assert_array_equal(x, relaxed_fullerene)
    np.testing.assert_array_equal(v, 0.0)
    reference = ReferenceShell(NETWORK, friction=1e6, pressure=P0)
    reference.positions = np.array(relaxed_fullerene)
    reference.set_spring(stiffest, 10.0, 0.5 * NETWORK.rest_lengths[stiffest])
    reference.step(100)
    np.testing.assert_array_equal(reference.positions, relaxed_fullerene)
    np.testing.assert_array_equal(reference.velocities, 0.0)


# --- the stability limit ------------------------------------------------------------------------
def two_bead_spring(platform: mm.Platform, k: float, dt: float, friction: float, steps: int) -> float:
    """Largest extension of a linear spring along x between two beads (m = 1) over ``steps`` (checked
    every 10), relative to the initial one. (A radial bond would turn nonlinear once the beads cross.)"""
    system = mm.System()
    for _ in range(2):
        system.addParticle(1.0)
    bond = mm.CustomCompoundBondForce(2, f"0.5*{k!r}*(x2-x1-1)^2")
    bond.addBond([0, 1], [])
    system.addForce(bond)
    integrator = FrictionLeapfrogIntegrator(dt, friction)
    context = mm.Context(system, integrator, platform)
    context.setPositions(np.array([[0.0, 0.0, 0.0], [1.1, 0.0, 0.0]]))
    largest = 1.0
    for _ in range(steps // 10):
        integrator.step(10)
        x, _ = state(context)
        largest = max(largest, abs(x[1, 0] - x[0, 0] - 1.0) / 0.1)
    return largest


@pytest.mark.parametrize("friction", [0.0, 6.0, 20.0])
def test_analytic_limit_is_the_exact_linear_limit(reference_platform, friction):
    """For a linear spring (omega^2 = 2k/m, the reduced mass m/2) the scheme is stable just below the
    limit of ``analytic_dt`` (omega dt = 2 sqrt(cosh(zeta dt / 2m))) and unstable just above it
    (growth per step at 1.01 x the limit: 1.33, 1.13, 1.027 for zeta = 0, 6, 20; without friction
    the bounded oscillation near the limit swells transiently, by up to 1/sqrt(1 - (omega dt / 2)^2))."""
    strain = 3.0  # 3 K_ex s^2 = 270 with K_ex = 10
    physics = ShellPhysics(friction=friction, excitation=Excitation(length_factor=0.5, stiffness=10.0))
    leapfrog, limit = analytic_dt(physics, stretch=0.5 * (1.0 + strain))
    k = 3.0 * 10.0 * strain**2
    assert leapfrog == pytest.approx(2.0 / np.sqrt(2.0 * k), rel=1e-12)
    assert limit == pytest.approx(leapfrog, rel=1e-4) if friction == 0 else limit > leapfrog
    steps = 300
    assert two_bead_spring(reference_platform, k, 0.99 * limit, friction, steps) < 10.0
    assert two_bead_spring(reference_platform, k, 1.01 * limit, friction, steps) > 1e3


@pytest.fixture(scope="module")
def stability_limit(relaxed_fullerene, stiffest) -> tuple[float, float]:
    """Largest stable and smallest unstable dt of the paper's single excitation (measured 0.1405 and
    0.1420; the linear estimate at the onset is 0.0818: the stiff phase lasts a few steps only)."""
    return largest_stable_dt(NETWORK, relaxed_fullerene, ShellPhysics(), np.array([[0.0, stiffest]]))


def single_excitation_scene(dt: float, spring: int, interval_steps: int, extra: tuple[str, ...] = ()) -> list[str]:
    return [f"integrator.dt={dt!r}", f"output.interval={interval_steps * dt!r}", f"excitations.spring={spring}",
            "run.equilibrate=150", "run.duration=5", *extra]


def test_stability_limit_measured(stability_limit, relaxed_fullerene, stiffest):
    low, high = stability_limit
    assert 0.13 < low < high < 0.15
    assert high / low < 1.02
    stretch = spring_lengths(relaxed_fullerene, NETWORK.springs[[stiffest]])[0] / NETWORK.rest_lengths[stiffest]
    assert analytic_dt(ShellPhysics(), stretch)[1] == pytest.approx(0.0818, abs=5e-4)


def test_dt_just_below_the_limit_runs(stability_limit, stiffest):
    summary, message, rows = run_scene("single-tr1", single_excitation_scene(0.97 * stability_limit[0], stiffest, 1))
    assert message is None and summary["status"] == "completed"
    assert np.all(np.isfinite(rows))
    assert rows[-1, 1] == pytest.approx(rows[0, 1], rel=0.02)  # the area is back near A_s by t = 5


@pytest.mark.parametrize("interval_steps", [
    10,  # the guard first sees NaN positions
    pytest.param(1),  # finite but huge first
])
def test_dt_just_above_the_limit_is_reported(stability_limit, stiffest, interval_steps):
    dt = 1.03 * stability_limit[1]
    summary, message, rows = run_scene("single-tr1", single_excitation_scene(dt, stiffest, interval_steps))
    assert summary is None and message is not None
    assert message.startswith("step ") and rows[-1, 0] < 1.0  # stopped within the excitation
    assert "integrator.dt" in message


def test_excitation_stiffness_100(reference_platform, relaxed_fullerene, stiffest):
    """K_ex = 100 (ten times the paper's): at dt = 0.01, below its limit (0.026 linear estimate), the
    run matches the NumPy reference and the spring contracts far deeper than at K_ex = 10."""
    stiff = ShellPhysics(excitation=Excitation(stiffness=100.0))
    assert analytic_dt(stiff, 2.1022)[1] == pytest.approx(0.0259, abs=5e-4)
    context, integrator, springs = shell_context(reference_platform, relaxed_fullerene, friction=6.0)
    reference = ReferenceShell(NETWORK, friction=6.0, pressure=P0)
    reference.positions = np.array(relaxed_fullerene)
    a, b, _ = springs.getBondParameters(stiffest)
    l_s = np.linalg.norm(relaxed_fullerene[a] - relaxed_fullerene[b])
    shortest = l_s
    for k_spring, rest, steps in ((100.0, 0.5 * NETWORK.rest_lengths[stiffest], 100),
                                  (1.0, NETWORK.rest_lengths[stiffest], 200)):
        springs.setBondParameters(stiffest, a, b, [k_spring, rest])
        springs.updateParametersInContext(context)
        reference.set_spring(stiffest, k_spring, rest)
        for _ in range(steps):
            integrator.step(1)
            x, _ = state(context)
            shortest = min(shortest, np.linalg.norm(x[a] - x[b]))
        reference.step(steps)
    assert np.all(np.isfinite(x))
    np.testing.assert_allclose(x, reference.positions, rtol=0, atol=1e-9)
    assert shortest / l_s < 0.01  # measured 0.0028 at t = 0.41 (K_ex = 10: 0.052 at t = 0.31)


# --- a spring at zero length ----------------------------------------------------------------------
def test_spring_at_exactly_zero_length(reference_platform):
    """OpenMM's CustomBondForce returns zero force at r = 0 (the cubic law's magnitude there is
    K l_eq, direction undefined) and the law's energy K l^2 / 4; the NumPy reference returns the
    same zero force, without NaN or warnings. Just off zero both give the repulsive K l_eq (1 - r/l)^3."""
    k_spring, rest = 10.0, 0.7
    system = mm.System()
    for _ in range(2):
        system.addParticle(1.0)
    force = mm.CustomBondForce(SPRING_ENERGIES["cubic"])
    force.addPerBondParameter(STIFFNESS)
    force.addPerBondParameter(REST_LENGTH)
    force.addBond(0, 1, [k_spring, rest])
    system.addForce(force)
    context = mm.Context(system, mm.VerletIntegrator(0.001), reference_platform)
    springs, stiffness, rests = np.array([[0, 1]]), np.array([k_spring]), np.array([rest])
    for r in (0.0, 1e-9):
        x = np.array([[0.3, -0.2, 0.5], [0.3 + r, -0.2, 0.5]])
        context.setPositions(x)
        s = context.getState(getForces=True, getEnergy=True)
        f_openmm = np.array(s.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer))
        with np.errstate(all="raise"):
            f_numpy = spring_forces(x, springs, stiffness, rests)
        assert s.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole) == pytest.approx(
            0.25 * k_spring * rest**2 * (r / rest - 1.0) ** 4, rel=1e-12)
        if r == 0.0:
            np.testing.assert_array_equal(f_openmm, 0.0)
            np.testing.assert_array_equal(f_numpy, 0.0)
        else:  # pushes bead 1 away from bead 0 along +x with K l (1 - r/l)^3
            expected = k_spring * rest * (1.0 - r / rest) ** 3
            np.testing.assert_allclose(f_openmm, [[-expected, 0, 0], [expected, 0, 0]], rtol=1e-6, atol=1e-12)
            np.testing.assert_allclose(f_numpy, f_openmm, rtol=1e-6, atol=1e-12)


def test_length_factor_near_zero(reference_platform, relaxed_fullerene, stiffest):
    """Length factor 0.01 squeezes the excited spring almost to a point. Its onset strain
    s = 2.10 / 0.01 - 1 = 209 puts the limit near 0.0012 (linear estimate): at dt = 0.01 the guard
    stops the run; at dt = 0.0005 it stays finite, passes within 1e-4 l_s of r = 0 and agrees with
    the NumPy reference."""
    physics = ShellPhysics(excitation=Excitation(length_factor=0.01))
    assert analytic_dt(physics, 2.1022)[1] == pytest.approx(0.00123, abs=2e-5)
    coarse = excitation_trace(NETWORK, relaxed_fullerene, replace(physics, dt=0.01), stiffest, 1.0)
    assert not coarse.stable and coarse.times[-1] < 0.1
    dt, steps, lifetime = 0.0005, 3000, 2000
    fine = excitation_trace(NETWORK, relaxed_fullerene, replace(physics, dt=dt), stiffest, steps * dt)
    assert fine.stable and np.all(np.isfinite(fine.lengths)) and np.all(np.isfinite(fine.final))
    shortest = fine.lengths[:, 0].min() / fine.lengths[0, 0]
    assert shortest < 1e-3  # measured 9.1e-5 at t = 0.97
    reference = ReferenceShell(NETWORK, friction=6.0, dt=dt, pressure=P0)
    reference.positions = np.array(relaxed_fullerene)
    reference.set_spring(stiffest, 10.0, 0.01 * NETWORK.rest_lengths[stiffest])
    reference.step(lifetime)
    reference.set_spring(stiffest, 1.0, NETWORK.rest_lengths[stiffest])
    reference.step(steps - lifetime)
    assert np.all(np.isfinite(reference.positions))
    np.testing.assert_allclose(fine.final, reference.positions, rtol=0, atol=1e-6)


# --- an inverted triangle -------------------------------------------------------------------------
def test_inversion_trips_only_when_it_lasts(relaxed_fullerene):
    """Fold a hexagon centre across one edge of its ring, as a contracting spring can pull a vertex:
    that one triangle inverts (its normal points at the shell's centre). The guard lets a transient
    inversion pass and trips once one lasts longer than max_inverted_time."""
    centre, b, c = NETWORK.triangles[60]
    folded = np.array(relaxed_fullerene)
    middle = 0.5 * (folded[b] + folded[c])
    folded[centre] = middle + 0.3 * (middle - folded[centre])  # reflected past edge b-c
    normals = triangle_area_vectors(folded, NETWORK.triangles)
    outward = np.einsum("ij,ij->i", normals, folded[NETWORK.triangles].mean(axis=1) - folded.mean(axis=0))
    assert list(np.flatnonzero(outward < 0)) == [60]
    guard = ShellGuard(NETWORK, 0.5 * GROUND_AREA, 20 * GROUND_AREA, max_inverted_time=0.5)
    for t, x in ((0.0, folded), (0.3, folded), (0.5, folded),  # inverted for exactly 0.5: not beyond
                 (0.6, relaxed_fullerene),  # unfolded: the clock resets
                 (0.7, folded), (1.1, folded), (1.2, folded)):
        guard(int(round(t * 100)), t, x, NETWORK.total_area(x))
    with pytest.raises(BlowUpError, match=r"^step 130 \(t = 1.3\): triangle 60 has stayed inverted since "
                                          r"t = 0.7 .*guards.max_inverted_time"):
        guard(130, 1.3, folded, NETWORK.total_area(folded))


# --- pressure -------------------------------------------------------------------------------------
def test_zero_pressure_ground_state_stays_put(reference_platform):
    context, integrator, _ = shell_context(reference_platform, NETWORK.positions, friction=6.0, pressure=0.0)
    integrator.step(2000)
    x, v = state(context)
    assert np.max(np.abs(x - NETWORK.positions)) < 1e-12
    assert np.max(np.abs(v)) < 1e-12
    reference = ReferenceShell(NETWORK, friction=6.0, pressure=0.0)
    reference.step(2000)
    assert np.max(np.abs(reference.positions - NETWORK.positions)) < 1e-12


def test_huge_pressure_trips_on_runaway():
    """p = 10 (100 x the paper's) from the ground state: the area passes 20 x the ground state's
    within a time unit (measured t = 0.7) and the guard names pressure.value."""
    _, message, rows = run_scene("pressure-step", ["pressure.value=10", "run.duration=5"])
    assert message is not None and "exceeds" in message and "pressure.value" in message
    assert 0.3 < rows[-1, 0] < 1.0
    assert np.all(np.diff(rows[:, 1]) > 0)  # monotone swelling, not a numerical blow-up


def test_hookean_runaway_trips_naming_spring_law():
    """Eq. (3) springs at p0 = 0.1 never stop swelling: the area passes 20 x the ground state at
    t = 131.6 (measured) and the guard names model.spring_law."""
    _, message, rows = run_scene("pressure-step", ["model.spring_law=linear", "run.duration=200"])
    assert message is not None and "model.spring_law" in message
    assert 120.0 < rows[-1, 0] < 140.0
    assert rows[-1, 1] > 19.0 * GROUND_AREA


POSITIVE_COLLAPSE = {
    "from the ground state": ["pressure.feedback=positive", "pressure.A0=651.08", "run.equilibrate=0"],
    "A0 above the steady area": ["pressure.feedback=positive", "pressure.A0=1000", "run.equilibrate=150"],
}


def test_positive_feedback_drives_pressure_negative_and_collapses(reference_platform):
    """Positive feedback (Eq. 13) with A0 = the steady area, started from the ground state:
    p = p0 (1 + (148.9 - 651.08) / 448.92) = -0.012 < 0 at once, and the shell shrinks below its
    ground-state area (measured: 0.80 of it at t = 37) with p ever more negative."""
    feedback = PressureFeedback("positive", P0, 651.08, 1100.0)
    integrator = FrictionLeapfrogIntegrator(DT, 6.0, feedback)
    context = mm.Context(shell_system(NETWORK, pressure=P0, with_area=True), integrator, reference_platform)
    context.setPositions(NETWORK.positions)
    pressures, areas = [], []
    for _ in range(40):
        integrator.step(99)
        energy = context.getState(getEnergy=True, groups={AREA_GROUP}).getPotentialEnergy()
        areas.append(energy.value_in_unit(unit.kilojoule_per_mole))
        integrator.step(1)
        pressures.append(context.getParameter(PRESSURE))  # p(A) of the positions this step started from
    assert pressures[0] < 0 and np.all(np.diff(pressures) < 0)
    assert np.all(np.diff(areas) < 0) and areas[-1] < 0.85 * GROUND_AREA
    np.testing.assert_allclose(pressures, feedback_pressure(np.array(areas), feedback), rtol=1e-12)


@pytest.mark.parametrize(("case", "area"), [("from the ground state", GROUND_AREA), ("A0 above the steady area", None)])
def test_positive_feedback_collapse_trips_naming_amax(case, area):
    """Both start below A = 2 A0 - Amax, where Eq. (13) is negative: the negative-pressure check
    trips at t = 0, with p = p0 (1 + (A - A0) / (Amax - A0)) of the area at t = 0."""
    _, message, rows = run_scene("pressure-step", [*POSITIVE_COLLAPSE[case], "run.duration=100"])
    found = re.fullmatch(r"step 0 \(t = 0\): pressure (\S+) < 0 at area (\S+) - the area feedback drove it negative "
                         r".*; raise pressure\.Amax or check pressure\.A0", message)
    assert found, message
    pressure, at = float(found[1]), float(found[2])
    A0 = float(POSITIVE_COLLAPSE[case][1].split("=")[1])
    assert at == pytest.approx(area or 651.08, rel=1e-5)  # the relaxed area after 150 time units: 651.08
    assert pressure == pytest.approx(P0 * (1 + (at - A0) / (1100.0 - A0)), rel=1e-5)
    assert len(rows) == 0  # nothing logged: it stopped before writing t = 0


def test_contracted_shell_trips_the_min_area_guard():
    """A real collapse at p = 0: every spring excited at t = 0 (rest length halved, K = 10) pulls
    the shell in; the area falls monotonically and passes half the ground state's
    (guards.min_area_factor = 0.5) at t = 2.9 (measured). The pressure never goes negative, so the
    minimum-area check itself trips."""
    events = [[0.0, s] for s in range(NETWORK.n_springs)]
    _, message, rows = run_scene("pressure-step", ["pressure.value=0", 'excitations.mode="explicit"',
                                                   f"excitations.events={events}", "excitations.lifetime=50",
                                                   "run.duration=20"])
    found = re.fullmatch(r"step 290 \(t = 2.9\): area (\S+) below (\S+) - the shell collapsed .*"
                         r"lower guards\.min_area_factor", message or "")
    assert found, message
    assert float(found[2]) == pytest.approx(0.5 * GROUND_AREA, rel=1e-5) and float(found[1]) < 0.5 * GROUND_AREA
    assert len(rows) == 29 and np.all(rows[:, 2] == 0.0)  # rows 0 .. 2.8, p = 0 throughout
    assert np.all(np.diff(rows[:, 1]) < 0) and rows[-1, 1] >= 0.5 * GROUND_AREA
    assert np.all(rows[:, 3] == NETWORK.n_springs)  # every spring excited in every row


# --- precision ------------------------------------------------------------------------------------
def test_cpu_platform_against_reference_long_run(relaxed_fullerene):
    """200 time units (20,000 steps) of non-periodic excitations on the CPU platform (labelled
    "mixed": single-precision forces in general) against Reference double. Measured here: the mean
    areas agree exactly (relative drift 0: OpenMM 8.6's CPU platform evaluates these custom forces
    and the CustomIntegrator in double), so the areas are asserted equal, bit for bit."""
    try:
        mm.Platform.getPlatformByName("CPU")
    except mm.OpenMMException:
        pytest.skip("the CPU platform is not present")
    runs = {name: nonperiodic_run(NETWORK, relaxed_fullerene, ShellPhysics(dt=DT), Variant(name, precision), 200.0,
                                  seed=1)
            for name, precision in (("Reference", "double"), ("CPU", "mixed"))}
    assert all(run.stable for run in runs.values())
    reference, cpu = runs["Reference"].areas, runs["CPU"].areas
    drift = abs(cpu.mean() - reference.mean()) / reference.mean()
    largest = np.max(np.abs(cpu - reference)) / reference.mean()
    print(f"\nCPU (mixed) vs Reference (double), 200 time units: relative drift of the mean area {drift:.3g}, "
          f"largest relative area difference {largest:.3g}")
    np.testing.assert_array_equal(cpu, reference)  # bit for bit, as measured
