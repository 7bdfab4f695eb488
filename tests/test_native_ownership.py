"""Who owns the native plugin's C++ objects, through Python: no call frees an object that OpenMM (a
System, a Context's integrator) or another Python object still uses.

``ShellForce.cast`` and ``NativeFrictionLeapfrogIntegrator.cast`` return views: proxies of the same C++
object that keep their argument alive and never own the object themselves; their ``thisown`` is their
argument's, so ``System.addForce`` of a view of an owned object moves that ownership to the System.
The last test runs random sequences of API calls (creating, casting, adding to Systems, Contexts,
XML round trips, copies, recorders, dropped references and garbage collections, steps) in a
subprocess each, where a freed object in use would end the interpreter with a signal. Every Context
runs on the Reference platform."""

from __future__ import annotations

import copy
import gc
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import openmm as mm
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from openmm import unit

from openmm_shell import native
from openmm_shell.model.geometry import orient_outward

if not native.AVAILABLE:
    pytest.skip(f"native plugin unavailable: {native.UNAVAILABLE_REASON}", allow_module_level=True)

ShellForce, ShellRecorder = native.ShellForce, native.ShellRecorder
NativeIntegrator = native.NativeFrictionLeapfrogIntegrator
DT, FRICTION, MASS = 0.01, 6.0, 2.0
#: A tetrahedral shell: positions (4, 3) nm, outward triangles, its 6 edges as springs (K 1.5, l 1, Hookean).
TETRAHEDRON = 1.2 * np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
TRIANGLES = orient_outward(TETRAHEDRON, np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])).tolist()
EDGES = [(a, b) for a in range(4) for b in range(a + 1, 4)]
STIFFNESS, REST, PRESSURE = 1.5, 1.0, 0.02
#: The velocity every particle starts with (nm/ps).
VELOCITY = np.array([0.3, -0.2, 0.1])


def reference() -> mm.Platform:
    return mm.Platform.getPlatformByName("Reference")


def tetrahedron_force() -> ShellForce:
    force = ShellForce()
    force.setSpringLaw(ShellForce.Hookean)
    shell = force.addShell(PRESSURE)
    for a, b, c in TRIANGLES:
        force.addTriangle(shell, a, b, c)
    for a, b in EDGES:
        force.addSpring(a, b, STIFFNESS, REST)
    return force


def tetrahedron_energy() -> float:
    """Springs K (r - l)^2 / 2 and the pressure's -3 p V of the shell at TETRAHEDRON."""
    springs = sum(STIFFNESS * (np.linalg.norm(TETRAHEDRON[a] - TETRAHEDRON[b]) - REST) ** 2 / 2 for a, b in EDGES)
    volume = sum(np.dot(TETRAHEDRON[a], np.cross(TETRAHEDRON[b], TETRAHEDRON[c])) for a, b, c in TRIANGLES) / 6
    return springs - 3 * PRESSURE * volume


def particles(n: int = 4) -> mm.System:
    system = mm.System()
    for _ in range(n):
        system.addParticle(MASS)
    return system


def started(system: mm.System, integrator: mm.Integrator) -> mm.Context:
    """A Reference Context at TETRAHEDRON with every particle at VELOCITY."""
    context = mm.Context(system, integrator, reference())
    context.setPositions(TETRAHEDRON)
    context.setVelocities(np.tile(VELOCITY, (system.getNumParticles(), 1)))
    return context


def positions(context: mm.Context) -> np.ndarray:
    return context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)


def one_free_step(friction: float) -> np.ndarray:
    """The leapfrog's first step without forces: x + dt exp(-zeta dt / m) v."""
    return TETRAHEDRON + DT * math.exp(-friction * DT / MASS) * VELOCITY


# ---------------------------------------------------------------- the documented cast patterns


def test_cast_of_a_contexts_integrator_leaves_it_to_the_context():
    """The cast of context.getIntegrator() (the very object the Context holds) is dropped at the end of
    its statement; the Context's integrator lives on with the value set through it."""
    context = started(particles(), NativeIntegrator(DT, FRICTION))
    NativeIntegrator.cast(context.getIntegrator()).setFriction(2.0)
    gc.collect()
    context.getIntegrator().step(1)
    np.testing.assert_allclose(positions(context), one_free_step(2.0), rtol=1e-15, atol=0)
    assert context.getIntegrator().thisown  # still the user's object, which owns the C++ integrator


def test_thermal_cast_of_a_contexts_integrator_steps_as_one_set_directly():
    """The issue's pattern, setTemperature through a cast, then steps: the same trajectory, bit for bit,
    as an integrator given that temperature before its Context was made."""
    context = started(particles(), NativeIntegrator(DT, FRICTION))
    NativeIntegrator.cast(context.getIntegrator()).setTemperature(0.001)
    gc.collect()
    context.getIntegrator().step(3)
    direct = NativeIntegrator(DT, FRICTION)
    direct.setTemperature(0.001)
    twin = started(particles(), direct)
    direct.step(3)
    np.testing.assert_array_equal(positions(context), positions(twin))
    assert not np.array_equal(positions(context), one_free_step(FRICTION))


def test_cast_of_a_deserialized_integrator_in_a_context():
    """An integrator from XmlSerializer.deserialize, its cast given to a Context and its name dropped;
    then a cast of a cast of the Context's integrator: the view chain keeps it alive."""
    xml = mm.XmlSerializer.serialize(NativeIntegrator(DT, FRICTION))
    integrator = NativeIntegrator.cast(mm.XmlSerializer.deserialize(xml))
    assert integrator.thisown  # the deserialized source owns it, and the view says so
    context = started(particles(), integrator)
    del integrator
    gc.collect()
    NativeIntegrator.cast(NativeIntegrator.cast(context.getIntegrator())).setFriction(2.0)
    gc.collect()
    context.getIntegrator().step(1)
    np.testing.assert_allclose(positions(context), one_free_step(2.0), rtol=1e-15, atol=0)


def test_a_deserialized_integrator_given_to_a_context_uncast():
    context = started(particles(), mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(NativeIntegrator(DT, 2.0))))
    NativeIntegrator.cast(context.getIntegrator()).setTemperature(0.0)
    gc.collect()
    context.getIntegrator().step(1)
    np.testing.assert_allclose(positions(context), one_free_step(2.0), rtol=1e-15, atol=0)


def test_cast_of_a_force_outside_a_system_leaves_it_to_its_owner():
    """ShellForce.cast of a force not (yet) in a System, the view dropped: the force still owns itself,
    System.addForce takes it over, and the Context's energy is the tetrahedron's."""
    force = tetrahedron_force()
    view = ShellForce.cast(force)
    assert view.getNumSprings() == 6 and view.thisown and force.thisown
    del view
    gc.collect()
    system = particles()
    system.addForce(force)
    assert not force.thisown
    gc.collect()
    energy = started(system, NativeIntegrator(DT, FRICTION)).getState(getEnergy=True).getPotentialEnergy()
    assert energy.value_in_unit(unit.kilojoule_per_mole) == pytest.approx(tetrahedron_energy(), rel=1e-12)


def test_adding_a_view_of_a_deserialized_force_moves_its_ownership_to_the_system():
    """system.addForce(ShellForce.cast(XmlSerializer.deserialize(xml))): OpenMM's addForce reads the view's
    thisown (the source's) and clears it, so only the System frees the force; a second addForce of the
    same object is refused by OpenMM's own check."""
    source = mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(tetrahedron_force()))
    view = ShellForce.cast(source)
    system = particles()
    system.addForce(view)
    assert not source.thisown and not view.thisown
    other = particles()
    with pytest.raises(Exception, match="does not own its corresponding OpenMM object"):
        other.addForce(source)
    del source, view
    gc.collect()
    energy = started(system, NativeIntegrator(DT, FRICTION)).getState(getEnergy=True).getPotentialEnergy()
    assert energy.value_in_unit(unit.kilojoule_per_mole) == pytest.approx(tetrahedron_energy(), rel=1e-12)


def test_a_copy_of_a_view_is_an_independent_object():
    """copy.copy and copy.deepcopy of a view (or of a plain ShellForce) are new objects with the same
    parameters, owned by the copy: adding one to a System leaves the original free to be added."""
    view = ShellForce.cast(tetrahedron_force())
    for duplicate in (copy.copy(view), copy.deepcopy(view), copy.copy(tetrahedron_force())):
        assert duplicate.getNumSprings() == 6 and duplicate.thisown
        system = particles()
        system.addForce(duplicate)
        del duplicate
        gc.collect()
        energy = started(system, NativeIntegrator(DT, FRICTION)).getState(getEnergy=True).getPotentialEnergy()
        assert energy.value_in_unit(unit.kilojoule_per_mole) == pytest.approx(tetrahedron_energy(), rel=1e-12)
    assert view.thisown
    integrator = copy.copy(NativeIntegrator.cast(NativeIntegrator(DT, 2.0)))
    context = started(particles(), integrator)
    integrator.step(1)
    np.testing.assert_allclose(positions(context), one_free_step(2.0), rtol=1e-15, atol=0)


# ---------------------------------------------------------------- random sequences of API calls

#: The number of slots a sequence works on, and its operations, each with three arguments (a repeated
#: name is drawn more often).
SLOTS = 6
OPERATIONS = ("force", "integrator", "system", "cast", "cast", "cast_and_drop", "cast_and_drop_integrator_of",
              "add_force", "add_force", "get_force", "context", "context", "xml", "copy", "delete", "delete", "gc",
              "step", "step", "state", "recorder", "recorder", "record", "record")
#: What every sequence starts with, so that it has a Context to step: a force in a System, an integrator
#: and their Context.
PRELUDE = [["force", 0, 0, 0], ["system", 1, 0, 0], ["add_force", 0, 0, 0], ["integrator", 2, 0, 0],
           ["context", 3, 0, 0]]
#: Exceptions a sequence may meet (and report) without failing: OpenMM's refusals (an integrator bound to
#: a second Context, a recorder given a Context without its force) and addForce of a force it does not own.
ALLOWED = ("OpenMMException", "does not own its corresponding OpenMM object")


class Sequence:
    """Runs one sequence of operations on SLOTS named slots: an operation's first argument is the slot it
    writes, the others choose among the slots that hold what it reads. Each slot holds (kind, object, key),
    key naming the C++ object (a view and its source share it). A Force in a System is the System's, as
    in OpenMM: dropping a System's name drops the names of its Forces and of their recorders too,
    since they would refer to freed memory (OpenMM's borrowed references, not the casts tested here)."""

    def __init__(self) -> None:
        self.slots: dict[int, tuple[str, object, int]] = {}
        self.forces_of: dict[int, list[int]] = {}  # a System's key -> its Forces' keys, in order
        self.keys = 0
        self.reports: list[str] = []

    def key(self) -> int:
        self.keys += 1
        return self.keys

    def get(self, choice: int, *kinds: str):
        """The choice-th (cyclically) of the slots that hold one of kinds, or None."""
        held = [self.slots[s] for s in sorted(self.slots) if self.slots[s][0] in kinds]
        return held[choice % len(held)] if held else None

    def put(self, slot: int, kind: str, obj, key: int) -> None:
        """Store obj in the slot, unless it is a Force (or recorder) of the System the slot held."""
        if key not in self.drop(slot):
            self.slots[slot % SLOTS] = (kind, obj, key)

    def drop(self, slot: int) -> set[int]:
        """Forget what the slot holds; for a System, also its Forces and their recorders: their keys."""
        held = self.slots.pop(slot % SLOTS, None)
        owned = set(self.forces_of[held[2]]) if held and held[0] == "system" else set()
        self.slots = {s: h for s, h in self.slots.items() if h[0] not in ("force", "recorder") or h[2] not in owned}
        return owned

    def new_system(self, slot: int, system: mm.System) -> None:
        key = self.key()
        self.forces_of[key] = [self.key() for _ in range(system.getNumForces())]
        self.put(slot, "system", system, key)

    def run(self, operation: str, a: int, b: int, c: int) -> None:
        getattr(self, f"op_{operation}")(a, b, c)

    def op_force(self, a, b, c):
        self.put(a, "force", tetrahedron_force(), self.key())

    def op_integrator(self, a, b, c):
        integrator = NativeIntegrator(DT, FRICTION)
        integrator.setTemperature(0.001 * (b % 2))
        self.put(a, "integrator", integrator, self.key())

    def op_system(self, a, b, c):
        self.new_system(a, particles())

    def op_cast(self, a, b, c):
        held = self.get(b, "force", "integrator")
        if held:
            kind, obj, key = held
            self.put(a, kind, (ShellForce if kind == "force" else NativeIntegrator).cast(obj), key)

    def op_cast_and_drop(self, a, b, c):
        """A cast used once and dropped at the end of its statement."""
        held = self.get(a, "force", "integrator")
        if held and held[0] == "force":
            ShellForce.cast(held[1]).getNumSprings()
        elif held:
            NativeIntegrator.cast(held[1]).setTemperature(0.001 * (b % 2))

    def op_cast_and_drop_integrator_of(self, a, b, c):
        """The issue's pattern: NativeFrictionLeapfrogIntegrator.cast(context.getIntegrator()).setTemperature(kT)."""
        context = self.get(a, "context")
        if context:
            NativeIntegrator.cast(context[1].getIntegrator()).setTemperature(0.001 * (b % 2))

    def op_add_force(self, a, b, c):
        system, force = self.get(a, "system"), self.get(b, "force")
        if system and force:
            system[1].addForce(force[1])
            self.forces_of[system[2]].append(force[2])

    def op_get_force(self, a, b, c):
        system = self.get(b, "system")
        if system and self.forces_of[system[2]]:
            index = c % len(self.forces_of[system[2]])
            self.put(a, "force", system[1].getForce(index), self.forces_of[system[2]][index])

    def op_context(self, a, b, c):
        system, integrator = self.get(b, "system"), self.get(c, "integrator")
        if system and integrator:
            self.put(a, "context", started(system[1], integrator[1]), self.key())

    def op_xml(self, a, b, c):
        held = self.get(b, "force", "integrator", "system")
        if held:
            duplicate = mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(held[1]))
            self.new_system(a, duplicate) if held[0] == "system" else self.put(a, held[0], duplicate, self.key())

    def op_copy(self, a, b, c):
        held = self.get(b, "force", "integrator")
        if held and isinstance(held[1], (ShellForce, NativeIntegrator)):
            self.put(a, held[0], copy.copy(held[1]), self.key())

    def op_delete(self, a, b, c):
        self.drop(a)

    def op_gc(self, a, b, c):
        gc.collect()

    def op_step(self, a, b, c):
        context = self.get(a, "context")
        if context:
            context[1].getIntegrator().step(1 + b % 3)

    def op_state(self, a, b, c):
        context = self.get(a, "context")
        if context:
            state = context[1].getState(getPositions=True, getEnergy=True)
            x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
            if not np.all(np.isfinite(x)):
                raise AssertionError(f"positions not finite: {x.tolist()}")

    def op_recorder(self, a, b, c):
        force = self.get(b, "force")
        if force and isinstance(force[1], ShellForce):
            self.put(a, "recorder", ShellRecorder(force[1], [0], [c % 6], 0.0, 1e9), force[2])

    def op_record(self, a, b, c):
        recorder, context = self.get(a, "recorder"), self.get(b, "context")
        if recorder and context:
            recorder[1].record(context[1])


def run_sequence(operations: list[list]) -> list[str]:
    """Run a sequence (then drop everything and collect): the allowed exceptions it met, one line each;
    any other exception propagates."""
    sequence = Sequence()
    for operation, a, b, c in operations:
        try:
            sequence.run(operation, a, b, c)
        except Exception as error:  # noqa: BLE001 - what is allowed is decided by the message
            if not any(allowed in f"{type(error).__name__}: {error}" for allowed in ALLOWED):
                raise
            sequence.reports.append(f"{operation}: {type(error).__name__}: {error}")
    reports = sequence.reports
    del sequence
    gc.collect()
    return reports


def run_sequences_from_stdin() -> None:
    """The subprocess's entry: run each sequence of the JSON list on stdin, print one JSON line each."""
    for operations in json.load(sys.stdin):
        print(json.dumps(run_sequence(operations)), flush=True)


def run_in_subprocess(sequences: list) -> subprocess.CompletedProcess:
    code = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
            "import test_native_ownership as t; t.run_sequences_from_stdin()")
    return subprocess.run([sys.executable, "-c", code], input=json.dumps(sequences), capture_output=True, text=True,
                          timeout=120)


ARGUMENT = st.integers(0, SLOTS - 1)
OPERATION = st.tuples(st.sampled_from(OPERATIONS), ARGUMENT, ARGUMENT, ARGUMENT).map(list)
SEQUENCE = st.lists(OPERATION, min_size=5, max_size=30).map(lambda ops: PRELUDE + ops)


@settings(max_examples=16, deadline=None, derandomize=os.environ.get("CI") == "true",
          phases=[Phase.explicit, Phase.reuse, Phase.generate],  # no shrinking: the test names the sequence
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.lists(SEQUENCE, min_size=10, max_size=10))
def test_random_sequences_of_api_calls_never_end_the_interpreter(sequences):
    """Ten sequences per subprocess: it must exit normally, having run each (a Python exception other
    than the allowed ones fails too, with its traceback). After a failure each sequence runs alone, so
    that the message names the first one that fails."""
    result = run_in_subprocess(sequences)
    if result.returncode == 0 and len(result.stdout.splitlines()) == len(sequences):
        return
    for ops in sequences:
        alone = run_in_subprocess([ops])
        assert alone.returncode == 0, f"exit {alone.returncode} running {ops}: {alone.stderr[-2000:]}"
    pytest.fail(f"exit {result.returncode} running {sequences} together, not alone: {result.stderr[-2000:]}")


def test_the_sequences_reach_steps_and_report_refusals():
    """The interpreter of the random test does what it says: a sequence that casts a Context's integrator,
    drops it, steps and adds one force to two Systems reports exactly the second addForce."""
    reports = run_sequence([["force", 0, 0, 0], ["system", 1, 0, 0], ["integrator", 2, 1, 0], ["add_force", 1, 0, 0],
                            ["context", 3, 1, 2], ["cast_and_drop_integrator_of", 3, 1, 0], ["delete", 2, 0, 0],
                            ["gc", 0, 0, 0], ["step", 3, 2, 0], ["state", 3, 0, 0], ["system", 2, 0, 0],
                            ["add_force", 2, 0, 0]])
    assert reports == ["add_force: Exception: the System object does not own its corresponding OpenMM object"]
