"""Property-based fuzz of the native plugin's API through Python (hypothesis).

Each example builds shells (a tetrahedron, an icosphere of 0 or 1 subdivisions, or a fullerene) with
their springs, feedback, excitation, windows and copies, a System and a NativeFrictionLeapfrogIntegrator,
from values that are either valid (finite, in bounded physical ranges: pressures in units of K / l so
that the springs hold them, dt <= 0.01 so that zeta dt / m <= 0.2), refused (NaN, inf, 0 or negative
where the API needs a positive value, indices that overflow 32 or 64 bits, windows that overlap,
particles out of range) or accepted but violent (finite values of extreme size: 1e300 stiffness or
pressure, a friction of 0). The property:

* a draw with a refused value raises OpenMMException or OverflowError (SWIG) with one line, at the
  call that receives it or at Context creation, and never reaches a step;
* a draw with a violent value and none refused builds without a word and stores the values as given;
* a draw of valid values only runs 100 steps on the named platform and every position stays finite.

The API refuses by finiteness and sign, not by size (units are the user's), so an accepted but violent
draw is not stepped: it may legitimately diverge. Under ``CI=true`` the examples are a fixed set
(profile ``native-fuzz-ci``: derandomized, a fixed number of examples, no deadline)."""

import itertools
import math
import os
from typing import NamedTuple

import numpy as np
import openmm as mm
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from openmm import unit

from openmm_shell import native
from openmm_shell.model.network import fullerene, icosphere, orient_outward, triangle_areas

if not native.AVAILABLE:
    pytest.skip(f"native plugin unavailable: {native.UNAVAILABLE_REASON}", allow_module_level=True)

settings.register_profile("native-fuzz-ci", derandomize=True, max_examples=80, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("native-fuzz", max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
PROFILE = settings.get_profile("native-fuzz-ci" if os.environ.get("CI") == "true" else "native-fuzz")

INT32 = 2**31
REFUSED, ACCEPTED, VALID = "refused", "accepted", "valid"


class Shell(NamedTuple):
    """A closed shell: positions (N, 3) nm, triangles (T, 3) and springs (S, 2) int, rest lengths (S,) nm."""

    positions: np.ndarray
    triangles: np.ndarray
    springs: np.ndarray
    rest_lengths: np.ndarray


def _tetrahedron() -> Shell:
    x = 1.2 * np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    triangles = orient_outward(x, np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]))
    springs = np.array([[a, b] for a in range(4) for b in range(a + 1, 4)])
    return Shell(x, triangles, springs, np.linalg.norm(x[springs[:, 0]] - x[springs[:, 1]], axis=1))


SHELLS = {"tetrahedron": _tetrahedron()}
SHELLS.update({name: Shell(n.positions, n.triangles, n.springs, n.rest_lengths)
               for name, n in (("icosphere0", icosphere(0)), ("icosphere1", icosphere(1)), ("fullerene", fullerene()))})


class Values(NamedTuple):
    """The draws of one argument: ``valid`` (a strategy), and the values the API must refuse or accepts
    although they are violent."""

    valid: st.SearchStrategy
    refused: tuple = ()
    accepted: tuple = ()

    def tagged(self, hostile: bool) -> st.SearchStrategy:
        """(kind, value): a valid draw, or (hostile) one of the refused or accepted values."""
        if not hostile:
            return st.tuples(st.just(VALID), self.valid)
        options = [st.tuples(st.just(kind), st.sampled_from(values))
                   for kind, values in ((REFUSED, self.refused), (ACCEPTED, self.accepted)) if values]
        return st.one_of(*options)


NAN, INF = math.nan, math.inf
NON_FINITE = (NAN, INF, -INF)


def positive(low: float, high: float) -> Values:
    return Values(st.floats(low, high), (*NON_FINITE, 0.0, -1.0), (1e300, 5e-324))


def finite(low: float, high: float) -> Values:
    return Values(st.floats(low, high), NON_FINITE, (1e300, -1e300))


ARGUMENTS = {
    "pressure": finite(-0.05, 0.15),  # valid: times K / l (the shell's mean rest length), else as drawn
    "stiffness": positive(0.2, 5.0),
    "length_factor": positive(0.8, 1.2),
    "excited_stiffness": positive(1.0, 10.0),
    "excited_length_factor": positive(0.5, 1.5),
    "gain": Values(st.sampled_from([-1, 0, 1]), (2, -2, INT32)),
    "p0": finite(0.0, 0.15),  # as the pressure
    "A0_factor": finite(0.5, 1.2),  # A0 = factor x the shell's area
    "Amax_factor": Values(st.floats(1.5, 8.0), (*NON_FINITE, 1.0, 0.5)),  # Amax = factor x A0
    "copies": Values(st.integers(0, 3), (-1, 2**30, INT32 - 1, INT32, -INT32 - 1)),
    "stride": Values(st.integers(0, 4), (0, -1, 1, INT32, -INT32 - 1)),  # valid: N + draw, else as drawn
    "bad_window": Values(st.none(), ("spring -1", "spring 2**31", "spring out of range", "off <= on", "off 2**63")),
    "bad_spring": Values(st.none(), ("particle -1", "particle 2**31", "to itself", "particle out of range")),
    "dt": positive(0.001, 0.01),
    "friction": Values(st.floats(1.0, 20.0), (*NON_FINITE, -1.0), (0.0, 1e300)),
    "mass": Values(st.just(1.0), (*NON_FINITE, -1.0)),
}


def scenario(hostile: frozenset) -> st.SearchStrategy:
    """A scenario whose arguments named in ``hostile`` are refused or violent, the others valid."""
    return st.fixed_dictionaries({
        "shell": st.sampled_from(sorted(SHELLS)),
        "law": st.sampled_from([0, 1]),
        "windows": st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 150), st.integers(1, 60)), max_size=3),
        "inflation": st.floats(0.9, 1.3),
        **{key: values.tagged(key in hostile) for key, values in ARGUMENTS.items()},
    })


#: At most two hostile arguments per scenario (none as often as hypothesis draws an empty set).
SCENARIOS = st.frozensets(st.sampled_from(sorted(ARGUMENTS)), max_size=2).flatmap(scenario)
#: Keys whose verdict is their own tag; copies, stride and the feedback are judged together.
SINGLE = ("pressure", "stiffness", "length_factor", "excited_stiffness", "excited_length_factor", "bad_window",
          "bad_spring", "dt", "friction", "mass")


class Draw(NamedTuple):
    """The values of a scenario, untagged, and what follows from them."""

    shell: Shell
    copies: int
    stride: int
    pressure: float
    p0: float
    A0: float
    Amax: float

    @property
    def particles(self) -> int:
        return max(self.copies, 0) * self.stride + len(self.shell.positions)


def draw(s: dict) -> Draw:
    shell = SHELLS[s["shell"]]
    area = float(triangle_areas(shell.positions, shell.triangles).sum())
    stride = len(shell.positions) + s["stride"][1] if s["stride"][0] == VALID else s["stride"][1]
    # a valid pressure is drawn in units of K / l, so that the springs hold it whatever their stiffness
    unit_pressure = (s["stiffness"][1] if s["stiffness"][0] == VALID else 1.0) / float(shell.rest_lengths.mean())
    pressure, p0 = ((value * unit_pressure if kind == VALID else value) for kind, value in (s["pressure"], s["p0"]))
    A0 = s["A0_factor"][1] * area
    return Draw(shell, s["copies"][1], stride, pressure, p0, A0, s["Amax_factor"][1] * A0)


def copies_verdict(s: dict, d: Draw) -> str:
    """addShellCopies(0, copies, stride): refused outside int, for copies < 0 or stride < 1, and, with
    copies, for a stride within the shell's index span or a last index beyond 32 bits."""
    n = len(d.shell.positions)
    if not (-INT32 <= d.copies < INT32 and -INT32 <= d.stride < INT32) or d.copies < 0 or d.stride < 1:
        return REFUSED
    if d.copies > 0 and (d.stride <= n - 1 or n - 1 + d.copies * d.stride >= INT32):
        return REFUSED
    return VALID


def feedback_verdict(s: dict, d: Draw) -> str:
    """setShellFeedback: refused for a gain not -1, 0, 1, non-finite p0, A0, Amax, and (gain not 0) for
    Amax <= A0 or Amax - A0 not finite; violent for p0 or A0 of extreme size."""
    gain = s["gain"][1]
    if gain not in (-1, 0, 1) or not all(map(math.isfinite, (d.p0, d.A0, d.Amax))):
        return REFUSED
    if gain != 0 and not (d.Amax > d.A0 and math.isfinite(d.Amax - d.A0)):
        return REFUSED
    if ACCEPTED in (s["p0"][0], s["A0_factor"][0]) or s["Amax_factor"][0] != VALID:
        return ACCEPTED
    return VALID


def expectation(s: dict, d: Draw) -> str:
    """REFUSED if some value must be refused, else ACCEPTED if some value is violent, else VALID."""
    verdicts = {s[key][0] for key in SINGLE} | {copies_verdict(s, d), feedback_verdict(s, d)}
    if REFUSED not in verdicts:
        springs = (d.copies + 1) * len(d.shell.springs)
        windows = sorted((w[0] % springs, w[1], w[1] + w[2]) for w in s["windows"])
        if any(a[0] == b[0] and b[1] < a[2] for a, b in itertools.pairwise(windows)):
            verdicts.add(REFUSED)
    return REFUSED if REFUSED in verdicts else ACCEPTED if ACCEPTED in verdicts else VALID


def build(s: dict, d: Draw, platform_name: str):
    """Make the calls of scenario ``s`` in order and a Context on the platform; return the force, the
    Context and the integrator. Raises what the API raises."""
    n = len(d.shell.positions)
    force = native.ShellForce()
    force.setSpringLaw(s["law"])
    force.setExcitation(s["excited_stiffness"][1], s["excited_length_factor"][1])
    shell = force.addShell(d.pressure)
    for a, b, c in d.shell.triangles.tolist():
        force.addTriangle(shell, a, b, c)
    for (a, b), length in zip(d.shell.springs.tolist(), d.shell.rest_lengths.tolist(), strict=True):
        force.addSpring(a, b, s["stiffness"][1], s["length_factor"][1] * length)
    force.setShellFeedback(shell, s["gain"][1], d.p0, d.A0, d.Amax)
    force.addShellCopies(shell, d.copies, d.stride)
    assert d.particles < 10**5, "addShellCopies accepted copies that a System cannot hold"
    springs = force.getNumSprings()
    bad_spring = {"particle -1": (-1, 0), "particle 2**31": (0, INT32), "to itself": (1, 1),
                  "particle out of range": (0, d.particles + 5)}.get(s["bad_spring"][1])
    if bad_spring is not None:
        force.addSpring(*bad_spring, 1.0, 1.0)
    for spring, on, length in s["windows"]:
        force.addWindow(spring % springs, on, on + length)
    bad_window = {"spring -1": (-1, 0, 5), "spring 2**31": (INT32, 0, 5), "spring out of range": (springs + 1, 0, 5),
                  "off <= on": (0, 7, 7), "off 2**63": (0, 0, 2**63)}.get(s["bad_window"][1])
    if bad_window is not None:
        force.addWindow(*bad_window)
    integrator = native.NativeFrictionLeapfrogIntegrator(s["dt"][1], s["friction"][1])
    system = mm.System()
    for i in range(d.particles):
        system.addParticle(s["mass"][1] if i == 0 else 1.0)
    system.addForce(force)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name))
    x = np.zeros((d.particles, 3))
    for c in range(d.copies + 1):
        x[c * d.stride:c * d.stride + n] = s["inflation"] * d.shell.positions + [12.0 * c, 0.0, 0.0]
    context.setPositions(x)
    return force, context, integrator


def check(s: dict, platform_name: str) -> None:
    d = draw(s)
    expected = expectation(s, d)
    if expected == REFUSED:
        with pytest.raises((mm.OpenMMException, OverflowError, TypeError, ValueError)) as caught:
            build(s, d, platform_name)
        text = str(caught.value)
        assert "\n" not in text
        assert text.startswith(("ShellForce", "FrictionLeapfrogIntegrator", "in method"))
        return
    force, context, integrator = build(s, d, platform_name)
    assert context.getPlatform().getName() == platform_name
    # setShellFeedback came after addShell: its p0 is the shell's one pressure
    assert (force.getShellPressure(0), force.getShellFeedback(0)) == (d.p0, (s["gain"][1], d.p0, d.A0, d.Amax))
    assert force.getSpringParameters(0)[2] == s["stiffness"][1]
    assert (force.getExcitedStiffness(), force.getExcitedLengthFactor()) == (s["excited_stiffness"][1],
                                                                               s["excited_length_factor"][1])
    assert integrator.getFriction() == s["friction"][1]
    if expected == VALID:
        integrator.step(100)
        x = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        assert np.all(np.isfinite(x))
        assert np.all(np.isfinite(force.getShellAreas(context)))


@pytest.mark.parametrize("platform_name", ["Reference", "CPU", "OpenCL"])
def test_native_api_refuses_or_stays_finite(platform_name):
    if platform_name not in native.PLATFORMS:
        pytest.skip(f"no native {platform_name} kernels here: {native.GPU_UNAVAILABLE.get(platform_name, '')}")

    @settings(PROFILE, max_examples=PROFILE.max_examples // (3 if platform_name == "OpenCL" else 1))
    @given(SCENARIOS)
    def fuzz(s):
        check(s, platform_name)

    fuzz()
