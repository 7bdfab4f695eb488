"""The friction leapfrog of Eqs. (5)-(6) against the exact solution of the discrete scheme,
and the integrator's / feedback's argument checks and getters."""

import math

import numpy as np
import openmm as mm
import pytest
from openmm import unit

from openmm_shell.model.forces import AREA_GROUP, PRESSURE, shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.reference import feedback_pressure

# Two independent particles, each tied to its own anchor by a linear (Hookean) force
# F = -k (x - anchor): a damped harmonic oscillator per coordinate.
K_TRAP = 3.0
MASSES = (2.5, 0.7)
ANCHORS = np.array([[0.2, -0.4, 1.1], [-1.0, 0.5, 0.3]])
X_START = np.array([[1.7, 0.1, -0.6], [0.4, -1.3, 2.2]])
V_START = np.array([[0.3, -0.8, 0.05], [-0.6, 0.2, 1.4]])  # v(-dt/2)


def trap_context(integrator: mm.Integrator, platform: mm.Platform) -> mm.Context:
    system = mm.System()
    force = mm.CustomExternalForce("0.5*k*((x-x0)^2+(y-y0)^2+(z-z0)^2)")
    force.addGlobalParameter("k", K_TRAP)
    for name in ("x0", "y0", "z0"):
        force.addPerParticleParameter(name)
    for i, mass in enumerate(MASSES):
        system.addParticle(mass)
        force.addParticle(i, ANCHORS[i].tolist())
    system.addForce(force)
    context = mm.Context(system, integrator, platform)
    context.setPositions(X_START)
    context.setVelocities(V_START)
    return context


def state_of(context: mm.Context) -> tuple[np.ndarray, np.ndarray]:
    state = context.getState(getPositions=True, getVelocities=True)
    x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    v = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    return np.array(x), np.array(v)


def recurrence(n: int, dt: float, friction: float) -> tuple[np.ndarray, np.ndarray]:
    """Plain-Python iteration of v_{n+1/2} = e^{-g dt} v_{n-1/2} + e^{-g dt/2} dt F(x_n)/m,
    x_{n+1} = x_n + dt v_{n+1/2}, g = friction / m, coordinate by coordinate."""
    x_out, v_out = np.empty_like(X_START), np.empty_like(V_START)
    for i, m in enumerate(MASSES):
        g = friction / m
        decay, weight = math.exp(-g * dt), math.exp(-g * dt / 2) * dt / m
        for j in range(3):
            x, v = float(X_START[i, j]), float(V_START[i, j])
            for _ in range(n):
                v = decay * v + weight * (-K_TRAP * (x - ANCHORS[i, j]))
                x = x + dt * v
            x_out[i, j], v_out[i, j] = x, v
    return x_out, v_out


def matrix_power_solution(n: int, dt: float, friction: float) -> tuple[np.ndarray, np.ndarray]:
    """The same scheme as the n-th power of its 2x2 linear map on (x - anchor, v)."""
    x_out, v_out = np.empty_like(X_START), np.empty_like(V_START)
    for i, m in enumerate(MASSES):
        g = friction / m
        a, b = math.exp(-g * dt), math.exp(-g * dt / 2) * dt
        step = np.array([[1 - dt * b * K_TRAP / m, dt * a], [-b * K_TRAP / m, a]])
        power = np.linalg.matrix_power(step, n)
        y = power @ np.stack([X_START[i] - ANCHORS[i], V_START[i]])
        x_out[i], v_out[i] = y[0] + ANCHORS[i], y[1]
    return x_out, v_out


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("dt, friction", [(0.01, 6.0), (0.02, 1.7), (0.01, 0.0)])
def test_damped_trap_matches_discrete_scheme(reference_platform, dt, friction):
    n = 1000
    integrator = FrictionLeapfrogIntegrator(dt, friction)
    context = trap_context(integrator, reference_platform)
    integrator.step(n)
    x, v = state_of(context)
    x_rec, v_rec = recurrence(n, dt, friction)
    x_mat, v_mat = matrix_power_solution(n, dt, friction)
    assert rel(x_rec, x_mat) < 1e-12 and rel(v_rec, v_mat) < 1e-12  # the two exact solutions agree
    assert rel(x, x_rec) < 1e-12
    assert rel(v, v_rec) < 1e-12
    displacement = np.max(np.abs(x - ANCHORS))
    if friction > 0:
        assert displacement < 0.5 * np.max(np.abs(X_START - ANCHORS))  # it is damped
    else:  # undamped leapfrog keeps the oscillation's amplitude
        assert displacement > 0.3 * np.max(np.abs(X_START - ANCHORS))


def test_one_step_by_hand(reference_platform):
    """A single step, written out: exp(-g dt) v + exp(-g dt / 2) dt F / m, then x + dt v."""
    dt, friction = 0.05, 2.0
    integrator = FrictionLeapfrogIntegrator(dt, friction)
    context = trap_context(integrator, reference_platform)
    integrator.step(1)
    x, v = state_of(context)
    m = np.array(MASSES)[:, None]
    v_expected = np.exp(-friction / m * dt) * V_START + np.exp(-friction / m * dt / 2) * dt * (
        -K_TRAP * (X_START - ANCHORS)) / m
    np.testing.assert_allclose(v, v_expected, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(x, X_START + dt * v_expected, rtol=1e-14, atol=1e-15)


def test_huge_friction_freezes_without_nan(reference_platform):
    integrator = FrictionLeapfrogIntegrator(0.01, 1e6)
    context = trap_context(integrator, reference_platform)
    integrator.step(10)
    x, v = state_of(context)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(v))
    np.testing.assert_array_equal(x, X_START)
    np.testing.assert_array_equal(v, 0.0)


@pytest.mark.parametrize("dt", [0.0, -0.01, math.nan, math.inf])
def test_invalid_dt(dt):
    with pytest.raises(ValueError):
        FrictionLeapfrogIntegrator(dt, 6.0)


@pytest.mark.parametrize("friction", [-1.0, math.nan, math.inf])
def test_invalid_friction(friction):
    with pytest.raises(ValueError):
        FrictionLeapfrogIntegrator(0.01, friction)


def test_getters():
    feedback = PressureFeedback("negative", 0.1, 651.36, 1100.0)
    integrator = FrictionLeapfrogIntegrator(0.02, 4.5, feedback=feedback)
    assert integrator.getFriction() == 4.5
    assert integrator.getFeedback() is feedback
    assert integrator.getStepSize().value_in_unit(unit.picosecond) == pytest.approx(0.02, rel=1e-15)
    plain = FrictionLeapfrogIntegrator()
    assert plain.getFriction() == 6.0 and plain.getFeedback() is None
    assert plain.getStepSize().value_in_unit(unit.picosecond) == pytest.approx(0.01, rel=1e-15)
    assert FrictionLeapfrogIntegrator(0.01, 0.0).getFriction() == 0.0


def test_feedback_arguments():
    for amax in (651.36, 600.0):
        with pytest.raises(ValueError):
            PressureFeedback("negative", 0.1, 651.36, amax)
    for mode in ("neg", "Negative", ""):
        with pytest.raises(ValueError):
            PressureFeedback(mode, 0.1, 651.36, 1100.0)


def test_feedback_pressure_law():
    neg = PressureFeedback("negative", 0.1, 651.36, 1100.0)
    pos = PressureFeedback("positive", 0.1, 651.36, 1100.0)
    assert (neg.gain, pos.gain) == (-1.0, 1.0)
    assert neg.pressure(651.36) == pytest.approx(0.1, rel=1e-15)
    assert pos.pressure(651.36) == pytest.approx(0.1, rel=1e-15)
    assert neg.pressure(1100.0) == pytest.approx(0.0, abs=1e-15)  # Eq. (12)
    assert pos.pressure(1100.0) == pytest.approx(0.2, rel=1e-15)  # Eq. (13)
    areas = np.array([600.0, 700.0])
    np.testing.assert_allclose(neg.pressure(areas), 0.1 * (1 - (areas - 651.36) / (1100 - 651.36)), rtol=1e-15)
    np.testing.assert_allclose(pos.pressure(areas), 0.1 * (1 + (areas - 651.36) / (1100 - 651.36)), rtol=1e-15)


@pytest.mark.parametrize("mode", ["negative", "positive"])
def test_feedback_sets_pressure_from_current_area(reference_platform, mode):
    """After each step the pressure parameter is p(A) of the positions the step started from."""
    network = fullerene()
    feedback = PressureFeedback(mode, 0.1, 120.0, 400.0)
    integrator = FrictionLeapfrogIntegrator(0.01, 6.0, feedback=feedback)
    context = mm.Context(shell_system(network, pressure=0.0, with_area=True), integrator, reference_platform)
    context.setPositions(network.positions)
    for _ in range(3):
        x = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        area = network.total_area(np.array(x))
        integrator.step(1)
        assert context.getParameter(PRESSURE) == pytest.approx(feedback.pressure(area), rel=1e-13)
    area_readout = context.getState(getEnergy=True, groups={AREA_GROUP}).getPotentialEnergy()
    assert area_readout.value_in_unit(unit.kilojoule_per_mole) > network.total_area()  # the shell inflated


def test_feedback_none_holds_p0():
    """Mode "none" (equilibration before t = 0): p = p0 at every area, gain 0."""
    off = PressureFeedback("none", 0.1, 651.36, 1100.0)
    assert off.gain == 0.0
    np.testing.assert_array_equal(off.pressure(np.array([100.0, 651.36, 1100.0, 5000.0])), 0.1)


def test_set_feedback_changes_the_law_on_the_device(reference_platform):
    """setFeedback takes effect from the next step: the pressure parameter follows the new p0,
    sign and A0 (checked against the reference's own Eqs. 12-13); an integrator built without
    feedback refuses it."""
    network = fullerene()
    first, second = PressureFeedback("negative", 0.1, 120.0, 400.0), PressureFeedback("positive", 0.3, 100.0, 500.0)
    integrator = FrictionLeapfrogIntegrator(0.01, 6.0, feedback=first)
    context = mm.Context(shell_system(network, pressure=0.0, with_area=True), integrator, reference_platform)
    context.setPositions(network.positions)
    integrator.step(5)
    integrator.setFeedback(second)
    assert integrator.getFeedback() is second
    assert [integrator.getGlobalVariableByName(f"feedback_{k}") for k in ("p0", "gain", "A0", "Amax")] == \
        [0.3, 1.0, 100.0, 500.0]
    x = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    integrator.step(1)
    assert context.getParameter(PRESSURE) == pytest.approx(feedback_pressure(network.total_area(np.array(x)), second),
                                                           rel=1e-13)
    with pytest.raises(ValueError, match="built without feedback"):
        FrictionLeapfrogIntegrator(0.01, 6.0).setFeedback(second)


def test_feedback_is_immutable():
    """A PressureFeedback handed to an integrator cannot change behind its back (frozen)."""
    import dataclasses

    feedback = PressureFeedback("negative", 0.1, 651.36, 1100.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        feedback.A0 = 600.0
    assert hash(feedback) == hash(PressureFeedback("negative", 0.1, 651.36, 1100.0))
