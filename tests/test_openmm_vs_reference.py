"""OpenMM (Reference platform) against the independent NumPy implementation
(:class:`openmm_shell.model.reference.ReferenceShell`) over 10^4 steps of the full model."""

from types import SimpleNamespace

import numpy as np
import openmm as mm
import pytest
from openmm import unit

from openmm_shell.model.forces import PRESSURE, shell_system
from openmm_shell.model.integrator import FrictionLeapfrogIntegrator, PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.model.reference import ReferenceShell, feedback_pressure

NETWORK = fullerene()
DT, FRICTION, MASS, P0 = 0.01, 6.0, 1.0, 0.1
N_STEPS = 10_000
A0, AMAX = 651.36, 1100.0


def pair(platform, start, feedback=None, pressure=P0, spring_law="cubic"):
    """An OpenMM context and a ReferenceShell with the same model, both at ``start`` at rest."""
    system = shell_system(NETWORK, mass=MASS, spring_law=spring_law, pressure=pressure,
                          with_area=feedback is not None)
    integrator = FrictionLeapfrogIntegrator(DT, FRICTION, feedback=feedback)
    context = mm.Context(system, integrator, platform)
    context.setPositions(np.array(start))
    context.setVelocities(np.zeros((NETWORK.n_vertices, 3)))  # v(-dt/2) = 0, as in the reference
    reference = ReferenceShell(NETWORK, spring_law=spring_law, mass=MASS, friction=FRICTION, dt=DT,
                               pressure=pressure, feedback=feedback)
    reference.positions = np.array(start, dtype=np.float64)
    springs = next(f for f in system.getForces() if isinstance(f, mm.CustomBondForce))
    return context, integrator, reference, springs


def positions(context: mm.Context) -> np.ndarray:
    return np.array(context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer))


def velocities(context: mm.Context) -> np.ndarray:
    state = context.getState(getVelocities=True)
    return np.array(state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond))


def assert_agree(context, reference, tolerance=1e-10):
    x = positions(context)
    assert np.all(np.isfinite(x))
    assert np.max(np.abs(x - reference.positions)) / np.max(np.abs(reference.positions)) < tolerance
    v = velocities(context)
    # velocities: compare on the scale of a displacement per step over the box
    assert np.max(np.abs(v - reference.velocities)) * DT / np.max(np.abs(reference.positions)) < tolerance
    assert context.getParameter(PRESSURE) == pytest.approx(reference.pressure, rel=1e-10)
    return x


def test_constant_pressure_from_ground_state(reference_platform):
    context, integrator, reference, _ = pair(reference_platform, NETWORK.positions)
    integrator.step(N_STEPS)
    reference.step(N_STEPS)
    x = assert_agree(context, reference)
    assert reference.pressure == P0
    assert NETWORK.total_area(x) > 4 * NETWORK.total_area()  # it did inflate (to about 651)


@pytest.mark.parametrize("mode", ["negative", "positive"])
def test_feedback_from_relaxed_state(reference_platform, relaxed_fullerene, mode):
    feedback = PressureFeedback(mode, p0=P0, A0=A0, Amax=AMAX)
    context, integrator, reference, _ = pair(reference_platform, relaxed_fullerene, feedback=feedback)
    integrator.step(N_STEPS - 1)
    reference.step(N_STEPS - 1)
    area_before_last = NETWORK.total_area(positions(context))
    integrator.step(1)
    reference.step(1)
    assert_agree(context, reference)
    pressure = context.getParameter(PRESSURE)
    # The pressure of the last step is p(A) of the positions it started from ...
    assert pressure == pytest.approx(feedback_pressure(area_before_last, feedback), rel=1e-12)
    assert pressure == pytest.approx(reference.pressure, rel=1e-12)  # the reference's own law at its own area
    # ... and has moved away from p0 in the direction the feedback's sign says: the relaxed
    # area (about 651.08) lies below A0, which raises p for negative and lowers it for positive.
    if mode == "negative":
        assert P0 * (1 + 1e-5) < pressure < P0 * (1 + 1e-3)
    else:
        assert P0 * (1 - 1e-2) < pressure < P0 * (1 - 1e-5)


def test_spring_excitation_mid_run(reference_platform, relaxed_fullerene):
    context, integrator, reference, springs = pair(reference_platform, relaxed_fullerene)
    excited = {5: (10.0, NETWORK.rest_lengths[5] / 2), 131: (10.0, NETWORK.rest_lengths[131] / 2)}
    schedule = [(2000, "excite"), (2100, "restore"), (N_STEPS, "end")]
    done = 0
    length_at_excitation = None
    for step, action in schedule:
        integrator.step(step - done)
        reference.step(step - done)
        done = step
        if action == "excite":
            a, b = NETWORK.springs[5]
            length_at_excitation = np.linalg.norm(reference.positions[a] - reference.positions[b])
        for index, (k, rest) in excited.items():
            if action == "excite":
                new = (k, rest)
            elif action == "restore":
                new = (1.0, NETWORK.rest_lengths[index])
            else:
                continue
            a, b, _ = springs.getBondParameters(index)
            springs.setBondParameters(index, a, b, [float(new[0]), float(new[1])])
            reference.set_spring(index, *new)
        springs.updateParametersInContext(context)
        if action == "restore":  # the excited spring contracted while excited
            a, b = NETWORK.springs[5]
            length = np.linalg.norm(reference.positions[a] - reference.positions[b])
            assert length < 0.5 * length_at_excitation
            assert_agree(context, reference)
    assert_agree(context, reference)


def test_reference_feedback_law_eqs_12_13():
    """The reference's own law at the points where Eqs. (12)-(13) are known by hand, and equal
    to the package's PressureFeedback (a different code path) over a range of areas."""
    neg, pos, off = (PressureFeedback(mode, P0, A0, AMAX) for mode in ("negative", "positive", "none"))
    midway = 0.5 * (A0 + AMAX)
    assert [feedback_pressure(A0, f) for f in (neg, pos, off)] == [P0, P0, P0]
    assert feedback_pressure(AMAX, neg) == 0.0 and feedback_pressure(AMAX, pos) == pytest.approx(2 * P0, rel=1e-15)
    assert feedback_pressure(midway, neg) == pytest.approx(0.5 * P0, rel=1e-15)
    assert feedback_pressure(midway, pos) == pytest.approx(1.5 * P0, rel=1e-15)
    assert feedback_pressure(2 * A0 - AMAX, pos) == pytest.approx(0.0, abs=1e-15)  # where Eq. (13) reaches 0
    areas = np.linspace(100.0, 1500.0, 57)
    for f in (neg, pos, off):
        np.testing.assert_allclose(feedback_pressure(areas, f), f.pressure(areas) + 0 * areas, rtol=1e-15, atol=1e-17)
    with pytest.raises(ValueError, match="unknown feedback mode 'sideways'"):
        feedback_pressure(A0, SimpleNamespace(mode="sideways", p0=P0, A0=A0, Amax=AMAX))
