"""The model's OpenMM forces: gradients of their energies, agreement with the paper's direct
force formulas (Eqs. 1, 3, 8 in :mod:`openmm_shell.model.reference`), the area read-out and the
-3 p V energy of the hydrostatic term."""

import numpy as np
import openmm as mm
import pytest
from openmm import unit

from openmm_shell.model.forces import (
    AREA_GROUP,
    DYNAMICS_GROUP,
    PRESSURE,
    SPRING_ENERGIES,
    area_force,
    hydrostatic_force,
    shell_system,
    spring_force,
)
from openmm_shell.model.network import enclosed_volume, fullerene
from openmm_shell.model.reference import hydrostatic_forces, spring_forces

NETWORK = fullerene()
PRESSURE_VALUE = 0.1


def deformed(seed: int, inflation: float) -> np.ndarray:
    """Ground state scaled by ``inflation`` plus Gaussian noise of 0.1 (a random deformation)."""
    rng = np.random.default_rng(seed)
    return inflation * np.array(NETWORK.positions) + 0.1 * rng.standard_normal(NETWORK.positions.shape)


#: (seed, inflation): near the ground state, and inflated as in the p0 = 0.1 steady state
#: (lengths about twice the ground state's, where the cubic law is far from linear).
CONFIGURATIONS = [(1, 1.0), (2, 1.0), (3, 2.0)]


def make_context(force: mm.Force, platform: mm.Platform, n: int = NETWORK.n_vertices) -> mm.Context:
    system = mm.System()
    for _ in range(n):
        system.addParticle(1.0)
    system.addForce(force)
    return mm.Context(system, mm.VerletIntegrator(0.001), platform)


def energy(context: mm.Context, x: np.ndarray, group: int) -> float:
    context.setPositions(x)
    return context.getState(getEnergy=True, groups={group}).getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)


def forces(context: mm.Context, x: np.ndarray, group: int) -> np.ndarray:
    context.setPositions(x)
    state = context.getState(getForces=True, groups={group})
    return np.array(state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer))


def finite_difference_forces(context: mm.Context, x: np.ndarray, group: int, h: float = 1e-5) -> np.ndarray:
    """-dE/dx by central differences of the OpenMM energy."""
    result = np.empty_like(x)
    for i in range(x.shape[0]):
        for j in range(3):
            plus, minus = x.copy(), x.copy()
            plus[i, j] += h
            minus[i, j] -= h
            result[i, j] = -(energy(context, plus, group) - energy(context, minus, group)) / (2 * h)
    return result


def relative_error(actual: np.ndarray, expected: np.ndarray) -> float:
    return float(np.max(np.abs(actual - expected)) / np.max(np.abs(expected)))


FORCE_MAKERS = {
    "cubic springs": (lambda: spring_force(NETWORK, "cubic", 1.3), DYNAMICS_GROUP),
    "linear springs": (lambda: spring_force(NETWORK, "linear", 0.7), DYNAMICS_GROUP),
    "hydrostatic": (lambda: hydrostatic_force(NETWORK, PRESSURE_VALUE), DYNAMICS_GROUP),
    "area": (lambda: area_force(NETWORK), AREA_GROUP),
}


@pytest.mark.parametrize("name", sorted(FORCE_MAKERS))
@pytest.mark.parametrize("seed, inflation", CONFIGURATIONS)
def test_force_is_minus_gradient_of_energy(reference_platform, name, seed, inflation):
    make, group = FORCE_MAKERS[name]
    force = make()
    assert force.getForceGroup() == group
    context = make_context(force, reference_platform)
    x = deformed(seed, inflation)
    analytic = forces(context, x, group)
    assert np.max(np.abs(analytic)) > 1e-4  # a non-trivial configuration
    assert relative_error(finite_difference_forces(context, x, group), analytic) < 1e-6


@pytest.mark.parametrize("law, stiffness", [("cubic", 1.3), ("linear", 0.7)])
@pytest.mark.parametrize("seed, inflation", CONFIGURATIONS)
def test_spring_force_matches_paper_formula(reference_platform, law, stiffness, seed, inflation):
    context = make_context(spring_force(NETWORK, law, stiffness), reference_platform)
    x = deformed(seed, inflation)
    expected = spring_forces(x, np.asarray(NETWORK.springs), np.full(NETWORK.n_springs, stiffness),
                             np.asarray(NETWORK.rest_lengths), law)
    assert relative_error(forces(context, x, DYNAMICS_GROUP), expected) < 1e-12


@pytest.mark.parametrize("seed, inflation", CONFIGURATIONS)
def test_hydrostatic_force_matches_eq1(reference_platform, seed, inflation):
    context = make_context(hydrostatic_force(NETWORK, PRESSURE_VALUE), reference_platform)
    x = deformed(seed, inflation)
    expected = hydrostatic_forces(x, np.asarray(NETWORK.triangles), PRESSURE_VALUE)
    assert relative_error(forces(context, x, DYNAMICS_GROUP), expected) < 1e-12
    # The pressure is a global context parameter: tripling it triples the force.
    assert context.getParameter(PRESSURE) == PRESSURE_VALUE
    context.setParameter(PRESSURE, 3 * PRESSURE_VALUE)
    assert relative_error(forces(context, x, DYNAMICS_GROUP), 3 * expected) < 1e-12


@pytest.mark.parametrize("seed, inflation", CONFIGURATIONS)
def test_area_readout_is_total_area(reference_platform, seed, inflation):
    context = make_context(area_force(NETWORK), reference_platform)
    x = deformed(seed, inflation)
    assert energy(context, x, AREA_GROUP) == pytest.approx(NETWORK.total_area(x), rel=1e-12)
    assert energy(context, NETWORK.positions, AREA_GROUP) == pytest.approx(NETWORK.total_area(), rel=1e-12)


@pytest.mark.parametrize("seed, inflation", CONFIGURATIONS)
def test_hydrostatic_energy_is_minus_3pV_and_translation_invariant(reference_platform, seed, inflation):
    context = make_context(hydrostatic_force(NETWORK, PRESSURE_VALUE), reference_platform)
    x = deformed(seed, inflation)
    volume = enclosed_volume(x, NETWORK.triangles)
    assert volume > 0
    e = energy(context, x, DYNAMICS_GROUP)
    assert e == pytest.approx(-3 * PRESSURE_VALUE * volume, rel=1e-12)
    f = forces(context, x, DYNAMICS_GROUP)
    shift = np.array([3.0, -2.0, 5.5])
    assert energy(context, x + shift, DYNAMICS_GROUP) == pytest.approx(e, rel=1e-11)
    assert relative_error(forces(context, x + shift, DYNAMICS_GROUP), f) < 1e-11
    # Total hydrostatic force on a closed surface vanishes (sum of area vectors is zero).
    assert np.max(np.abs(f.sum(axis=0))) < 1e-12 * np.max(np.abs(f)) * NETWORK.n_vertices


def test_area_force_is_not_in_dynamics_group(reference_platform):
    with pytest.raises(ValueError):
        area_force(NETWORK, group=DYNAMICS_GROUP)
    system = shell_system(NETWORK, pressure=PRESSURE_VALUE, with_area=True)
    context = mm.Context(system, mm.VerletIntegrator(0.001), reference_platform)
    x = deformed(4, 2.0)
    expected = (spring_forces(x, np.asarray(NETWORK.springs), np.ones(NETWORK.n_springs),
                              np.asarray(NETWORK.rest_lengths), "cubic")
                + hydrostatic_forces(x, np.asarray(NETWORK.triangles), PRESSURE_VALUE))
    assert relative_error(forces(context, x, DYNAMICS_GROUP), expected) < 1e-12
    assert energy(context, x, AREA_GROUP) == pytest.approx(NETWORK.total_area(x), rel=1e-12)


def test_shell_system_contents():
    system = shell_system(NETWORK, mass=2.5, spring_law="linear", spring_constant=3.0, pressure=0.2)
    assert system.getNumParticles() == 92
    assert all(system.getParticleMass(i).value_in_unit(unit.dalton) == 2.5 for i in range(92))
    assert system.getNumForces() == 2
    springs = next(f for f in system.getForces() if isinstance(f, mm.CustomBondForce))
    assert springs.getNumBonds() == 270
    a, b, (k, rest) = springs.getBondParameters(17)
    assert (a, b) == tuple(NETWORK.springs[17]) and k == 3.0 and rest == NETWORK.rest_lengths[17]
    assert shell_system(NETWORK, with_area=True).getNumForces() == 3
    for mass in (0.0, -1.0):
        with pytest.raises(ValueError, match="mass must be positive"):
            shell_system(NETWORK, mass=mass)
    with pytest.raises(ValueError):
        spring_force(NETWORK, "quadratic")


def test_shell_system_defaults():
    """m = 1, K = 1, the cubic law and p = 0 unless told (the pressure parameter and the
    hydrostatic force alone both default to 0)."""
    system = shell_system(NETWORK)
    assert all(system.getParticleMass(i).value_in_unit(unit.dalton) == 1.0 for i in range(92))
    springs, pressure = system.getForce(0), system.getForce(1)
    assert springs.getEnergyFunction() == SPRING_ENERGIES["cubic"] and springs.getBondParameters(0)[2][0] == 1.0
    assert pressure.getGlobalParameterName(0) == PRESSURE and pressure.getGlobalParameterDefaultValue(0) == 0.0
    assert hydrostatic_force(NETWORK).getGlobalParameterDefaultValue(0) == 0.0


@pytest.mark.parametrize("law", ["cubic", "linear"])
def test_per_spring_parameter_change_takes_effect(reference_platform, law):
    force = spring_force(NETWORK, law)
    context = make_context(force, reference_platform)
    x = deformed(5, 2.0)
    springs = np.asarray(NETWORK.springs)
    stiffness, rest = np.ones(NETWORK.n_springs), np.array(NETWORK.rest_lengths)
    before = forces(context, x, DYNAMICS_GROUP)
    assert relative_error(before, spring_forces(x, springs, stiffness, rest, law)) < 1e-12
    for index in (5, 200):  # excitation: K -> 10, l_eq -> l_eq / 2
        a, b, _ = force.getBondParameters(index)
        force.setBondParameters(index, a, b, [10.0, rest[index] / 2])
        stiffness[index], rest[index] = 10.0, rest[index] / 2
    force.updateParametersInContext(context)
    after = forces(context, x, DYNAMICS_GROUP)
    expected = spring_forces(x, springs, stiffness, rest, law)
    assert relative_error(after, expected) < 1e-12
    assert relative_error(after, before) > 1e-2  # the excitation visibly changed the forces
    changed = np.flatnonzero(np.any(np.abs(after - before) > 1e-12, axis=1))
    np.testing.assert_array_equal(changed, np.unique(springs[[5, 200]]))


@pytest.mark.parametrize("r", [2.0, 0.9, 1.3])
def test_eq8_on_two_particles(reference_platform, r):
    """Eq. (8): F_kq = -K l_eq (r / l_eq - 1)^3 r_hat, energy K l_eq^2 (r / l_eq - 1)^4 / 4."""
    K, rest = 2.5, 1.3
    force = mm.CustomBondForce(spring_force(NETWORK, "cubic").getEnergyFunction())
    force.addPerBondParameter("stiffness")
    force.addPerBondParameter("rest_length")
    force.addBond(0, 1, [K, rest])
    context = make_context(force, reference_platform, n=2)
    direction = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    origin = np.array([0.3, 0.1, -0.7])
    x = np.array([origin, origin + r * direction])
    f = forces(context, x, 0)
    magnitude = K * rest * (r / rest - 1) ** 3
    np.testing.assert_allclose(f[1], -magnitude * direction, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(f[0], magnitude * direction, rtol=1e-13, atol=1e-15)
    assert energy(context, x, 0) == pytest.approx(K * rest**2 * (r / rest - 1) ** 4 / 4, rel=1e-13, abs=1e-300)


def test_eq8_uses_package_spring_force(reference_platform):
    """The same check through spring_force itself, on a two-vertex bond of the C60 network."""
    force = spring_force(NETWORK, "cubic", 1.0)
    index = 0
    a, b = (int(v) for v in NETWORK.springs[index])
    rest = float(NETWORK.rest_lengths[index])
    context = make_context(force, reference_platform)
    x = np.array(NETWORK.positions)
    d = x[b] - x[a]
    x[b] = x[a] + 1.8 * d  # stretch spring 0 only (its neighbours get stretched too; compare the pair term)
    r = 1.8 * rest
    total = forces(context, x, 0)
    others = spring_forces(x, np.asarray(NETWORK.springs)[1:], np.ones(269), np.asarray(NETWORK.rest_lengths)[1:])
    pair = total - others
    magnitude = rest * (r / rest - 1) ** 3
    np.testing.assert_allclose(pair[b], -magnitude * d / rest, rtol=1e-10)
    np.testing.assert_allclose(pair[a], magnitude * d / rest, rtol=1e-10)
