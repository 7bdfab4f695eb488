"""The native plugin from a plain OpenMM script: ``native.shell_force`` (a network in, a ShellForce
out, its triangles and springs through the array calls ``addTriangles`` / ``addSprings``), one
``PressureFeedback`` for both paths, the native integrator under the CustomIntegrator's name and
signature, and ``shell_setup``'s ``(system, topology, positions)`` on either forces."""

from __future__ import annotations

import inspect
import math

import numpy as np
import openmm as mm
import pytest
from openmm import unit

import openmm_shell as shell
from openmm_shell import native
from openmm_shell.model.excitations import Excitation

PLATFORM = "Reference"
NETWORK = shell.fullerene()
#: Off the ground state, so that every spring and the pressure term push.
POSITIONS = NETWORK.positions * 1.05 + np.random.default_rng(11).uniform(-0.05, 0.05, NETWORK.positions.shape)
FEEDBACK = shell.PressureFeedback("negative", 0.1, 651.36, 1100.0)

needs_plugin = pytest.mark.skipif(not native.AVAILABLE,
                                  reason=f"native plugin unavailable: {native.UNAVAILABLE_REASON}")


def loop_force(pressure: float, spring_constant: float = 1.0, law: str = "cubic"):
    """The force as a script wrote it before the array calls: one addTriangle and one addSpring per item."""
    force = native.ShellForce()
    force.setSpringLaw(native.ShellForce.Cubic if law == "cubic" else native.ShellForce.Hookean)
    outer = force.addShell(pressure)
    for a, b, c in NETWORK.triangles.tolist():
        force.addTriangle(outer, a, b, c)
    for (a, b), rest_length in zip(NETWORK.springs.tolist(), NETWORK.rest_lengths.tolist(), strict=True):
        force.addSpring(a, b, spring_constant, rest_length)
    return force


def evaluate(force: mm.Force, positions: np.ndarray) -> tuple[float, np.ndarray, list[float], list[float]]:
    """Energy (kJ/mol), forces (kJ/mol/nm), shell areas and pressures of one force on the Reference platform."""
    system = mm.System()
    for _ in range(len(positions)):
        system.addParticle(1.0)
    system.addForce(force)
    context = mm.Context(system, mm.VerletIntegrator(0.01), mm.Platform.getPlatformByName(PLATFORM))
    context.setPositions(positions)
    state = context.getState(getEnergy=True, getForces=True)
    areas, pressures = force.getShellAreas(context), force.getShellPressures(context)
    return (state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole),
            state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer), areas, pressures)


def refused(call, message: str, error: type[Exception] = mm.OpenMMException) -> None:
    """``call()`` raises ``error`` with exactly ``message`` (one line)."""
    with pytest.raises(error) as caught:
        call()
    assert str(caught.value) == message


# ---------------------------------------------------------------- shell_force against the loops

@needs_plugin
@pytest.mark.parametrize("law", ["cubic", "linear"])
def test_shell_force_is_the_loop_built_force_to_the_bit(law):
    """Energy and every force component equal the loop-built force's bit for bit, and so does its XML."""
    built = native.shell_force(NETWORK, pressure=0.1, spring_law=law, spring_constant=1.3)
    by_hand = loop_force(0.1, 1.3, law)
    assert mm.XmlSerializer.serialize(built) == mm.XmlSerializer.serialize(by_hand)
    energy, forces, _, _ = evaluate(built, POSITIONS)
    want_energy, want_forces, _, _ = evaluate(by_hand, POSITIONS)
    assert energy == want_energy and np.array_equal(forces, want_forces)
    assert abs(energy) > 1.0 and np.abs(forces).max() > 0.1  # not a trivially zero state


@needs_plugin
def test_replicas_are_the_loop_built_shell_with_add_shell_copies():
    """replicas=3: shell_force holds what loops + addShellCopies(0, 2, N) hold (XML, energy and forces to
    the bit), with the feedback and the excitation in every copy."""
    excitation = Excitation(length_factor=0.4, stiffness=7.0)
    built = native.shell_force(NETWORK, pressure=0.2, feedback=FEEDBACK, replicas=3, excitation=excitation)
    by_hand = loop_force(0.2)
    by_hand.setExcitation(7.0, 0.4)
    by_hand.setShellFeedback(0, -1, 0.1, 651.36, 1100.0)
    by_hand.addShellCopies(0, 2, NETWORK.n_vertices)
    assert (built.getNumShells(), built.getNumTriangles(), built.getNumSprings()) == (3, 540, 810)
    assert [built.getShellFeedback(s) for s in range(3)] == [(-1, 0.1, 651.36, 1100.0)] * 3
    assert mm.XmlSerializer.serialize(built) == mm.XmlSerializer.serialize(by_hand)
    positions = np.concatenate([POSITIONS + [30.0 * r, 0.0, 0.0] for r in range(3)])
    energy, forces, _, _ = evaluate(built, positions)
    want_energy, want_forces, _, _ = evaluate(by_hand, positions)
    assert energy == want_energy and np.array_equal(forces, want_forces)


@needs_plugin
def test_one_pressure_feedback_drives_the_native_force():
    """The PressureFeedback the Custom* integrator takes is the native force's too: each shell's pressure
    at an evaluation is the object's own p(A) of the area the force computed; pressure= is then unused."""
    feedback = shell.PressureFeedback("positive", 0.12, 150.0, 400.0)
    _, _, areas, pressures = evaluate(native.shell_force(NETWORK, pressure=5.0, feedback=feedback), POSITIONS)
    assert areas[0] == pytest.approx(NETWORK.total_area(POSITIONS), rel=1e-12)
    assert pressures[0] == pytest.approx(feedback.pressure(areas[0]), rel=1e-14)
    assert pressures[0] != pytest.approx(0.12, rel=1e-3)  # the area is not A0: the feedback acted


@needs_plugin
def test_shell_force_refuses_bad_arguments_before_building():
    refused(lambda: native.shell_force(NETWORK, spring_law="hookean"),
            "spring_law must be one of ['cubic', 'linear'], got 'hookean'", ValueError)
    refused(lambda: native.shell_force(NETWORK, replicas=0), "replicas must be an integer >= 1, got 0", ValueError)
    refused(lambda: native.shell_force(NETWORK, feedback=-1),
            "feedback must be an openmm_shell.PressureFeedback(mode, p0, A0, Amax), got -1", TypeError)
    refused(lambda: native.shell_force(NETWORK, spring_constant=math.nan),
            "ShellForce.addSprings: stiffness must be finite and positive, not nan (row 0)")


# ---------------------------------------------------------------- the array calls

def one_shell():
    force = native.ShellForce()
    force.addShell(0.1)
    return force


@needs_plugin
def test_array_calls_take_any_integer_layout_and_lists():
    """A Fortran-ordered int32 array, a strided view and a list give the triangles a C-ordered int64 array gives."""
    want = [tuple(t) for t in NETWORK.triangles.tolist()]
    fortran = np.asfortranarray(NETWORK.triangles, dtype=np.int32)
    for triangles in (fortran, np.repeat(NETWORK.triangles, 2, axis=0)[::2], NETWORK.triangles.tolist()):
        force = one_shell()
        assert force.addTriangles(0, triangles) == 0
        assert [force.getTriangleParameters(t)[1:] for t in range(force.getNumTriangles())] == want
    force = one_shell()
    assert force.addSprings([[0, 1], [2, 3]], [1, 2], np.array([0.5, 1.5], np.float32)) == 0
    assert force.addSprings([[4, 5]], [3.0], [2.0]) == 2
    assert [force.getSpringParameters(k) for k in range(3)] == [(0, 1, 1.0, 0.5), (2, 3, 2.0, 1.5), (4, 5, 3.0, 2.0)]


BAD_TRIANGLES = {
    "negative particle": (np.array([[0, 1, 2], [3, -4, 5]]), mm.OpenMMException,
                          "ShellForce.addTriangles: particle2 -4 is negative (row 1)"),
    "beyond 32 bits": (np.array([[0, 1, 2**31]]), ValueError,
                       "ShellForce.addTriangles: triangleParticles[0, 2] = 2147483648 does not fit a 32-bit index"),
    "two columns": (NETWORK.triangles[:, :2], ValueError,
                    "ShellForce.addTriangles: triangleParticles must have shape (n, 3), not (180, 2)"),
    "flat": (NETWORK.triangles.ravel(), ValueError,
             "ShellForce.addTriangles: triangleParticles must have shape (n, 3), not (540,)"),
    "floats": (NETWORK.triangles.astype(float), TypeError,
               "ShellForce.addTriangles: triangleParticles must hold integers (particle indices), "
               "not floating-point numbers"),
    "big-endian": (NETWORK.triangles.astype(">i8"), TypeError,
                   "ShellForce.addTriangles: triangleParticles must hold numbers (in the host's byte order), "
                   "not values of format '>q'"),
}


@needs_plugin
@pytest.mark.parametrize("case", BAD_TRIANGLES, ids=list(BAD_TRIANGLES))
def test_add_triangles_refuses_and_adds_nothing(case):
    triangles, error, message = BAD_TRIANGLES[case]
    force = one_shell()
    refused(lambda: force.addTriangles(0, triangles), message, error)
    assert force.getNumTriangles() == 0


@needs_plugin
def test_add_triangles_refuses_a_shell_out_of_range_and_a_particle_beyond_the_system():
    force = one_shell()
    refused(lambda: force.addTriangles(1, NETWORK.triangles), "ShellForce: shell index 1 out of range (there are 1)")
    force.addTriangles(0, NETWORK.triangles + 1)  # particle 92 of a System of 92: found at Context creation
    force.addSprings(NETWORK.springs + 1, np.ones(NETWORK.n_springs), NETWORK.rest_lengths)
    refused(lambda: evaluate(force, POSITIONS),
            "ShellForce: triangle 174 has particle index 92 out of range (the System has 92 particles)")


STIFF, REST = np.ones(NETWORK.n_springs), NETWORK.rest_lengths
NAN_STIFFNESS = STIFF.copy()
NAN_STIFFNESS[7] = math.nan
BAD_SPRINGS = {
    "nan stiffness": ((NETWORK.springs, NAN_STIFFNESS, REST), mm.OpenMMException,
                      "ShellForce.addSprings: stiffness must be finite and positive, not nan (row 7)"),
    "negative rest length": ((NETWORK.springs, STIFF, -REST), mm.OpenMMException,
                             "ShellForce.addSprings: restLength must be finite and positive, "
                             "not -1.4550000000000001 (row 0)"),
    "negative particle": ((NETWORK.springs - 1, STIFF, REST), mm.OpenMMException,
                          "ShellForce.addSprings: particle1 -1 is negative (row 0)"),
    "spring to itself": ((np.array([[3, 3]]), [1.0], [1.0]), mm.OpenMMException,
                         "ShellForce.addSprings: the spring joins particle 3 to itself (row 0)"),
    "too few stiffnesses": ((NETWORK.springs, STIFF[:-1], REST), mm.OpenMMException,
                            "ShellForce.addSprings: 270 springs need 270 values of stiffness and of restLength, "
                            "not 269 and 270"),
    "three columns": ((NETWORK.triangles, STIFF, REST), ValueError,
                      "ShellForce.addSprings: springParticles must have shape (n, 2), not (180, 3)"),
    "stiffness as a column": ((NETWORK.springs, STIFF[:, None], REST), ValueError,
                              "ShellForce.addSprings: stiffness must have shape (n,), not (270, 1)"),
    "boolean rest lengths": ((NETWORK.springs, STIFF, REST > 0), TypeError,
                             "ShellForce.addSprings: restLength must hold numbers (in the host's byte order), "
                             "not values of format '?'"),
}


@needs_plugin
@pytest.mark.parametrize("case", BAD_SPRINGS, ids=list(BAD_SPRINGS))
def test_add_springs_refuses_and_adds_nothing(case):
    arguments, error, message = BAD_SPRINGS[case]
    force = one_shell()
    refused(lambda: force.addSprings(*arguments), message, error)
    assert force.getNumSprings() == 0


# ---------------------------------------------------------------- one integrator name and signature

@needs_plugin
def test_native_integrator_has_the_custom_integrators_name_and_signature():
    """Same parameter names, order and defaults; the former name is the same class; feedback is refused
    with a line that says where it goes; temperature and noise_seed are set."""
    assert native.FrictionLeapfrogIntegrator.__name__ == shell.FrictionLeapfrogIntegrator.__name__
    assert native.NativeFrictionLeapfrogIntegrator is native.FrictionLeapfrogIntegrator
    ours = inspect.signature(native.FrictionLeapfrogIntegrator.__init__).parameters
    custom = inspect.signature(shell.FrictionLeapfrogIntegrator.__init__).parameters
    assert [(p.name, p.default) for p in ours.values()] == [(p.name, p.default) for p in custom.values()]
    integrator = native.FrictionLeapfrogIntegrator(0.02, 3.0, None, 1.5, 7)
    assert (integrator.getStepSize().value_in_unit(unit.picosecond), integrator.getFriction(),
            integrator.getTemperature(), integrator.getNoiseSeed()) == (0.02, 3.0, 1.5, 7)
    default = native.FrictionLeapfrogIntegrator()
    assert (default.getStepSize().value_in_unit(unit.picosecond), default.getFriction(),
            default.getTemperature()) == (0.01, 6.0, 0.0)
    refused(lambda: native.FrictionLeapfrogIntegrator(0.01, 6.0, feedback=FEEDBACK),
            "FrictionLeapfrogIntegrator: feedback must be None: on the native path the feedback is the force's "
            "(openmm_shell.native.shell_force(..., feedback=...))")
    refused(lambda: native.FrictionLeapfrogIntegrator(temperature=-1.0),
            "FrictionLeapfrogIntegrator: temperature must be finite and non-negative, not -1")


# ---------------------------------------------------------------- shell_setup

@pytest.mark.parametrize("engine", ["custom", pytest.param("native", marks=needs_plugin)])
def test_shell_setup_matches_the_network(engine):
    """Particles (with their mass), forces, topology atoms and bonds, and positions are the network's."""
    network = shell.icosphere(2)
    system, topology, positions = shell.shell_setup(network, engine=engine, mass=2.5, pressure=0.1)
    assert system.getNumParticles() == topology.getNumAtoms() == network.n_vertices
    assert {system.getParticleMass(i).value_in_unit(unit.dalton) for i in range(network.n_vertices)} == {2.5}
    assert system.getNumForces() == (2 if engine == "custom" else 1)
    bonds = sorted(tuple(sorted((a.index, b.index))) for a, b in topology.bonds())
    assert bonds == sorted(tuple(sorted(s)) for s in network.springs.tolist())
    assert [r.name for r in topology.residues()] == [str(k)[:3] for k in network.vertex_kinds]
    assert np.array_equal(positions.value_in_unit(unit.nanometer), network.positions)
    assert positions.value_in_unit(unit.nanometer) is not network.positions  # a copy: the network stays as it is


@pytest.mark.parametrize("engine", ["custom", pytest.param("native", marks=needs_plugin)])
def test_shell_setup_energy_is_the_engines_forces(engine):
    """At the same positions the System's energy is that of the forces it was built on (bit for bit), and
    the custom System gets the area read-out only with feedback."""
    system, _, _ = shell.shell_setup(NETWORK, engine=engine, pressure=0.1, spring_law="linear")
    if engine == "custom":
        want = shell.shell_system(NETWORK, spring_law="linear", pressure=0.1)
        assert shell.shell_setup(NETWORK, feedback=FEEDBACK)[0].getNumForces() == 3
    else:
        want = mm.System()
        for _ in range(NETWORK.n_vertices):
            want.addParticle(1.0)
        want.addForce(loop_force(0.1, law="linear"))
    energies = []
    for s in (system, want):
        context = mm.Context(s, mm.VerletIntegrator(0.01), mm.Platform.getPlatformByName(PLATFORM))
        context.setPositions(POSITIONS)
        energies.append(context.getState(getEnergy=True).getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole))
    assert energies[0] == energies[1] and abs(energies[0]) > 1.0


def test_shell_setup_refuses_an_unknown_engine():
    refused(lambda: shell.shell_setup(NETWORK, engine="windowed"),
            "engine must be one of ['custom', 'native'], got 'windowed'", ValueError)
