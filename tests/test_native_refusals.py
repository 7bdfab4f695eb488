"""Hostile input to the native plugin's C++ API: non-finite values, overflowing particle indices, and
XML that is incomplete or carries such values. Each is refused with one line naming the argument,
before anything is stored; none reaches a kernel (Reference, CPU and, where built, OpenCL)."""

import math
import os
import re

import numpy as np
import openmm as mm
import pytest
from openmm import unit

from openmm_shell import native

if not native.AVAILABLE:
    pytest.skip(f"native plugin unavailable: {native.UNAVAILABLE_REASON}", allow_module_level=True)

ShellForce = native.ShellForce
NativeIntegrator = native.NativeFrictionLeapfrogIntegrator
NAN, INF = math.nan, math.inf
FINITE, POSITIVE = "must be finite, not", "must be finite and positive, not"
NON_NEGATIVE = "must be finite and non-negative, not"

OCTAHEDRON = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
OCTA_TRIANGLES = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
OCTA_EDGES = sorted({tuple(sorted((t[i], t[(i + 1) % 3]))) for t in OCTA_TRIANGLES for i in range(3)})


def octahedron() -> ShellForce:
    """One octahedral shell (particles 0-5, pressure 0.1) with its 12 edge springs (K 1, l 1.4)."""
    force = ShellForce()
    shell = force.addShell(0.1)
    for t in OCTA_TRIANGLES:
        force.addTriangle(shell, *t)
    for a, b in OCTA_EDGES:
        force.addSpring(a, b, 1.0, 1.4)
    return force


def refused(call, *fragments: str, error=mm.OpenMMException) -> str:
    """Call ``call()``, assert it raises ``error`` with a one-line message containing every fragment."""
    with pytest.raises(error) as caught:
        call()
    text = str(caught.value)
    assert "\n" not in text
    for fragment in fragments:
        assert fragment in text
    return text


# ---------------------------------------------------------------- non-finite values (issue 21, item 9)

SETTER_CASES = {
    "addShell pressure nan": (lambda f: f.addShell(NAN), f"ShellForce.addShell: pressure {FINITE} nan"),
    "addShell pressure inf": (lambda f: f.addShell(INF), f"pressure {FINITE} inf"),
    "setShellPressure -inf": (lambda f: f.setShellPressure(0, -INF), f"setShellPressure: pressure {FINITE} -inf"),
    "addSpring K inf": (lambda f: f.addSpring(0, 5, INF, 1.0), f"addSpring: stiffness {POSITIVE} inf"),
    "addSpring K nan": (lambda f: f.addSpring(0, 5, NAN, 1.0), f"stiffness {POSITIVE} nan"),
    "addSpring K 0": (lambda f: f.addSpring(0, 5, 0.0, 1.0), f"stiffness {POSITIVE} 0"),
    "addSpring l inf": (lambda f: f.addSpring(0, 5, 1.0, INF), f"restLength {POSITIVE} inf"),
    "addSpring l nan": (lambda f: f.addSpring(0, 5, 1.0, NAN), f"restLength {POSITIVE} nan"),
    "addSpring l negative": (lambda f: f.addSpring(0, 5, 1.0, -1.0), f"restLength {POSITIVE} -1"),
    "setSpringParameters K inf": (lambda f: f.setSpringParameters(2, 0, 2, INF, 1.0),
                                  f"setSpringParameters (spring 2): stiffness {POSITIVE} inf"),
    "setSpringParameters l 0": (lambda f: f.setSpringParameters(3, 0, 3, 1.0, 0.0), f"restLength {POSITIVE} 0"),
    "spring to itself": (lambda f: f.addSpring(4, 4, 1.0, 1.0), "joins particle 4 to itself"),
    "excitation K_ex inf": (lambda f: f.setExcitation(INF, 0.5), f"setExcitation: excitedStiffness {POSITIVE} inf"),
    "excitation f inf": (lambda f: f.setExcitation(10.0, INF), f"setExcitation: lengthFactor {POSITIVE} inf"),
    "excitation f 0": (lambda f: f.setExcitation(10.0, 0.0), f"lengthFactor {POSITIVE} 0"),
    "feedback p0 nan": (lambda f: f.setShellFeedback(0, -1, NAN, 1.0, 2.0), f"setShellFeedback: p0 {FINITE} nan"),
    "feedback A0 -inf, Amax inf": (lambda f: f.setShellFeedback(0, 1, 0.1, -INF, INF), f"A0 {FINITE} -inf"),
    "feedback Amax inf": (lambda f: f.setShellFeedback(0, 1, 0.1, 1.0, INF), f"Amax {FINITE} inf"),
    "feedback Amax - A0 overflows": (lambda f: f.setShellFeedback(0, 1, 0.1, -1e308, 1e308),
                                     "needs Amax > A0 with Amax - A0 finite"),
    "feedback Amax <= A0": (lambda f: f.setShellFeedback(0, 1, 0.1, 5.0, 5.0), "needs Amax > A0"),
    "feedback gain 2": (lambda f: f.setShellFeedback(0, 2, 0.1, 1.0, 2.0), "gain of shell 0 must be -1, 0 or 1, not 2"),
    "window offStep <= onStep": (lambda f: f.addWindow(0, 10, 10),
                                 "addWindow: window of spring 0 has offStep 10 <= onStep 10"),
}


@pytest.mark.parametrize("case", SETTER_CASES.keys())
def test_setters_refuse_non_finite_and_out_of_range_values_and_store_nothing(case):
    call, message = SETTER_CASES[case]
    force = octahedron()
    before = mm.XmlSerializer.serialize(force)
    text = refused(lambda: call(force), message)
    assert text.startswith("ShellForce")
    assert mm.XmlSerializer.serialize(force) == before


def test_finite_values_of_any_size_are_accepted_and_stored_exactly():
    """The checks are about finiteness and sign, not size: 1e300 and 5e-324 are kept as given."""
    force = octahedron()
    force.setShellPressure(0, -1e300)
    assert force.getShellPressure(0) == -1e300
    force.setSpringParameters(0, 0, 2, 1e300, 5e-324)
    force.setShellFeedback(0, 0, 1e300, 7.0, 3.0)  # gain 0: A0 and Amax are not used
    force.setExcitation(5e-324, 1e300)
    assert force.getSpringParameters(0) == (0, 2, 1e300, 5e-324)
    assert force.getShellFeedback(0) == (0, 1e300, 7.0, 3.0)
    assert force.getShellPressure(0) == 1e300  # p0 is the shell's one pressure
    assert (force.getExcitedStiffness(), force.getExcitedLengthFactor()) == (5e-324, 1e300)


INTEGRATOR_CASES = {
    "dt nan": (lambda: NativeIntegrator(NAN, 6.0), f"FrictionLeapfrogIntegrator: stepSize {POSITIVE} nan"),
    "dt inf": (lambda: NativeIntegrator(INF, 6.0), f"stepSize {POSITIVE} inf"),
    "dt 0": (lambda: NativeIntegrator(0.0, 6.0), f"stepSize {POSITIVE} 0"),
    "setStepSize -inf": (lambda: NativeIntegrator(0.01, 6.0).setStepSize(-INF), f"stepSize {POSITIVE} -inf"),
    "friction nan": (lambda: NativeIntegrator(0.01, NAN), f"friction {NON_NEGATIVE} nan"),
    "friction inf": (lambda: NativeIntegrator(0.01, INF), f"friction {NON_NEGATIVE} inf"),
    "setFriction negative": (lambda: NativeIntegrator(0.01, 6.0).setFriction(-1.0), f"friction {NON_NEGATIVE} -1"),
}


@pytest.mark.parametrize("case", INTEGRATOR_CASES.keys())
def test_integrator_refuses_non_finite_step_size_and_friction(case):
    call, message = INTEGRATOR_CASES[case]
    refused(call, message)


@pytest.mark.parametrize("mass", [NAN, INF, -1.0])
def test_integrator_refuses_non_finite_or_negative_masses_at_context_creation(mass):
    system = mm.System()
    for m in (1.0, 1.0, mass):
        system.addParticle(m)
    integrator = NativeIntegrator(0.01, 6.0)
    text = refused(lambda: mm.Context(system, integrator, mm.Platform.getPlatformByName("Reference")),
                   "FrictionLeapfrogIntegrator: mass of particle 2 must be finite and non-negative")
    assert text.endswith(f"not {mass:g}")


def test_step_size_kept_when_refused():
    integrator = NativeIntegrator(0.01, 6.0)
    refused(lambda: integrator.setStepSize(NAN), "stepSize")
    assert integrator.getStepSize().value_in_unit(unit.picosecond) == 0.01
    assert integrator.getFriction() == 6.0


@pytest.mark.parametrize("platform_name", ["Reference", "CPU", "OpenCL"])
def test_infinite_stiffness_never_reaches_the_kernel(platform_name):
    """K = inf, refused by setSpringParameters, leaves the Context's spring as it was: the trajectory
    equals the one without the attempt (on OpenCL it once gave finite garbage, -2.9e6 nm)."""
    if platform_name not in native.PLATFORMS:
        pytest.skip(f"no native {platform_name} kernels here: {native.GPU_UNAVAILABLE.get(platform_name, '')}")
    ends = []
    for attack in (False, True):
        force = octahedron()
        system = mm.System()
        for _ in range(6):
            system.addParticle(1.0)
        system.addForce(force)
        integrator = NativeIntegrator(0.01, 6.0)
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name))
        context.setPositions(1.2 * OCTAHEDRON)
        if attack:
            refused(lambda f=force: f.setSpringParameters(0, *f.getSpringParameters(0)[:2], INF, 1.4), "stiffness")
            force.updateParametersInContext(context)
        integrator.step(100)
        ends.append(context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer))
    assert np.all(np.isfinite(ends[1]))
    np.testing.assert_array_equal(ends[1], ends[0])
    assert 1.2 < np.linalg.norm(ends[0], axis=1).min() < 10.0  # pressure 0.1 swells the shell, the springs hold it


# ---------------------------------------------------------------- XML goes through the same checks


def _set_attribute(xml: str, node: str, name: str, value: str) -> str:
    """``xml`` with attribute ``name`` of the first ``<node`` element set to ``value``."""
    pattern = re.compile(rf'(<{node}\b[^>]*\b{name}=")[^"]*(")')
    changed, count = pattern.subn(rf"\g<1>{value}\g<2>", xml, count=1)
    assert count == 1
    return changed


XML_CASES = {
    "spring k inf": ("Spring", "k", "inf", f"stiffness {POSITIVE} inf"),
    "spring l nan": ("Spring", "l", "nan", f"restLength {POSITIVE} nan"),
    "shell p inf": ("Shell", "p", "inf", f"pressure {FINITE} inf"),
    "shell A0 -inf": ("Shell", "A0", "-inf", f"A0 {FINITE} -inf"),
    "excited stiffness inf": ("Force", "excitedStiffness", "inf", f"excitedStiffness {POSITIVE} inf"),
    "length factor inf": ("Force", "excitedLengthFactor", "inf", f"lengthFactor {POSITIVE} inf"),
    "triangle particle -1": ("Triangle", "p2", "-1", "addTriangle: particle2 -1 is negative"),
    "window reversed": ("Window", "off", "-5", "offStep -5 <= onStep 3"),
}


@pytest.mark.parametrize("case", XML_CASES.keys())
def test_xml_deserialization_goes_through_the_same_checks(case):
    node, name, value, message = XML_CASES[case]
    force = octahedron()
    force.setShellFeedback(0, -1, 0.1, 6.0, 12.0)
    force.addWindow(1, 3, 9)
    xml = mm.XmlSerializer.serialize(force)
    assert isinstance(ShellForce.cast(mm.XmlSerializer.deserialize(xml)), ShellForce)
    refused(lambda: mm.XmlSerializer.deserialize(_set_attribute(xml, node, name, value)), message)


@pytest.mark.parametrize(("name", "value", "message"), [("stepSize", "nan", f"stepSize {POSITIVE} nan"),
                                                        ("friction", "inf", f"friction {NON_NEGATIVE} inf")])
def test_integrator_xml_goes_through_the_same_checks(name, value, message):
    xml = mm.XmlSerializer.serialize(NativeIntegrator(0.01, 6.0))
    refused(lambda: mm.XmlSerializer.deserialize(_set_attribute(xml, "Integrator", name, value)), message)


#: Damaged text in a numeric attribute: (element, attribute, text, the whole message). OpenMM's own
#: reading would give kT = 0 for "abc", a seed of 1 for "1e99" and of 2^63 - 1 for an overflowing one.
DAMAGED_XML = {
    "temperature not a number": ("Integrator", "temperature", "abc",
                                 'FrictionLeapfrogIntegratorProxy: temperature="abc" is not a number'),
    "seed not a number": ("Integrator", "noiseSeed", "abc",
                          'FrictionLeapfrogIntegratorProxy: noiseSeed="abc" is not an integer'),
    "seed 1e99": ("Integrator", "noiseSeed", "1e99",
                  'FrictionLeapfrogIntegratorProxy: noiseSeed="1e99" is not an integer'),
    "seed 2^63": ("Integrator", "noiseSeed", "9223372036854775808",
                  'FrictionLeapfrogIntegratorProxy: noiseSeed="9223372036854775808" does not fit a 64-bit integer'),
    "seed negative": ("Integrator", "noiseSeed", "-1", 'FrictionLeapfrogIntegratorProxy (noiseSeed="-1"): '
                      "FrictionLeapfrogIntegrator: noiseSeed must be non-negative, not -1"),
    "groups 2^32": ("Integrator", "integrationForceGroups", "4294967296", "FrictionLeapfrogIntegratorProxy: "
                    'integrationForceGroups="4294967296" does not fit a 32-bit integer'),
    "spring particle 1e99": ("Spring", "p1", "1e99", 'ShellForceProxy: Spring 0: p1="1e99" is not an integer'),
    "spring stiffness with a space": ("Spring", "k", " 1", 'ShellForceProxy: Spring 0: k=" 1" is not a number'),
    "shell gain 1.0": ("Shell", "gain", "1.0", 'ShellForceProxy: Shell 0: gain="1.0" is not an integer'),
    "window on overflow": ("Window", "on", "1" + "0" * 20,
                           f'ShellForceProxy: Window 0: on="1{"0" * 20}" does not fit a 64-bit integer'),
    "force group 40": ("Force", "forceGroup", "40",
                       'ShellForceProxy (forceGroup="40"): Force group must be between 0 and 31'),
    "triangle shell 2^31": ("Triangle", "s", "2147483648",
                            'ShellForceProxy: Triangle 0: s="2147483648" does not fit a 32-bit integer'),
}


@pytest.mark.parametrize("case", DAMAGED_XML.keys())
def test_damaged_numbers_in_xml_are_refused_naming_the_attribute(case):
    node, name, value, message = DAMAGED_XML[case]
    force = octahedron()
    force.addWindow(1, 3, 9)
    integrator = NativeIntegrator(0.01, 6.0)
    integrator.setTemperature(0.5)
    xml = mm.XmlSerializer.serialize(integrator if node == "Integrator" else force)
    assert refused(lambda: mm.XmlSerializer.deserialize(_set_attribute(xml, node, name, value))) == message


def test_negative_noise_seed_is_refused():
    integrator = NativeIntegrator(0.01, 6.0)
    integrator.setNoiseSeed(2**63 - 1)
    message = refused(lambda: integrator.setNoiseSeed(-1))
    assert message == "FrictionLeapfrogIntegrator: noiseSeed must be non-negative, not -1"
    assert integrator.getNoiseSeed() == 2**63 - 1


# ---------------------------------------------------------------- 32-bit particle indices (item 10)

INDEX_CASES = {
    "copies x stride overflows": (lambda f: f.addShellCopies(0, 3, 2**30),
                                  "addShellCopies: the last copy's largest particle index "
                                  "(copies 3 x particleStride 1073741824 + 5) 3221225477 does not fit a 32-bit index"),
    "last copy just past INT_MAX": (lambda f: f.addShellCopies(0, 1, 2**31 - 5),
                                    "2147483648 does not fit a 32-bit index"),
    "huge copies": (lambda f: f.addShellCopies(0, 2**31 - 1, 6), "does not fit a 32-bit index"),
    "stride below the shell's span": (lambda f: f.addShellCopies(0, 2, 5),
                                      "particleStride 5 must exceed the span of shell 0's particle indices (5)"),
    "negative copies": (lambda f: f.addShellCopies(0, -1, 6), "copies >= 0 and particleStride >= 1"),
    "addSpring negative particle": (lambda f: f.addSpring(-1, 2, 1.0, 1.0), "addSpring: particle1 -1 is negative"),
    "setSpringParameters negative particle": (lambda f: f.setSpringParameters(0, 0, -7, 1.0, 1.0),
                                              "particle2 -7 is negative"),
    "addTriangle negative particle": (lambda f: f.addTriangle(0, 0, 1, -2), "addTriangle: particle3 -2 is negative"),
    "addWindow negative spring": (lambda f: f.addWindow(-3, 0, 5), "addWindow: spring -3 is negative"),
}


@pytest.mark.parametrize("case", INDEX_CASES.keys())
def test_index_arithmetic_that_would_overflow_is_refused_where_it_is_called(case):
    call, message = INDEX_CASES[case]
    force = octahedron()
    before = mm.XmlSerializer.serialize(force)
    refused(lambda: call(force), message)
    assert mm.XmlSerializer.serialize(force) == before


def test_largest_fitting_copy_is_accepted():
    force = octahedron()
    assert force.addShellCopies(0, 1, 2**31 - 6) == 1
    assert max(force.getTriangleParameters(8 + i)[1 + j] for i in range(8) for j in range(3)) == 2**31 - 1


@pytest.mark.parametrize("call", [lambda f: f.addShellCopies(0, 2**31, 6), lambda f: f.addSpring(2**31, 0, 1.0, 1.0),
                                  lambda f: f.addWindow(0, 0, 2**63)], ids=["copies", "particle", "offStep"])
def test_arguments_beyond_the_c_types_are_refused_by_the_bindings(call):
    refused(lambda: call(octahedron()), "in method", error=OverflowError)


# ---------------------------------------------------------------- failed deserialization leaks nothing (item 13)


def _resident_bytes() -> int:
    with open("/proc/self/statm", encoding="ascii") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="resident memory read from Linux's /proc/self/statm")
def test_failed_deserialization_raises_and_leaks_nothing():
    """XML missing a property after the object was made raises; 50,000 such calls do not grow the
    resident memory by 1 MB (the leaked integrator was about 80 bytes a call: 4 MB)."""
    integrator_xml = mm.XmlSerializer.serialize(NativeIntegrator(0.01, 6.0)).replace("constraintTolerance", "tolerance")
    force_xml = re.sub(r' l="[^"]*"', "", mm.XmlSerializer.serialize(octahedron()), count=1)
    refused(lambda: mm.XmlSerializer.deserialize(integrator_xml), "constraintTolerance")
    refused(lambda: mm.XmlSerializer.deserialize(force_xml), "'l'")

    def fail_many(xml: str, calls: int) -> None:
        for _ in range(calls):
            with pytest.raises(mm.OpenMMException):
                mm.XmlSerializer.deserialize(xml)

    for xml, calls in ((integrator_xml, 50_000), (force_xml, 5_000)):
        fail_many(xml, 1000)
        before = _resident_bytes()
        fail_many(xml, calls)
        assert _resident_bytes() - before < 1_000_000
