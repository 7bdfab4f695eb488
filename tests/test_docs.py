"""What the documentation site states and generates: the pressure convention of the model page,
the scene-key tables generated from the schema, and the check that fails the build for a public
name without a docstring (docs/_ext)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import openmm as mm
import pytest

import openmm_shell as shell
from openmm_shell.model.network import enclosed_volume
from openmm_shell.run.schema import SCHEMA

ROOT = Path(__file__).resolve().parents[1]
PLATFORM = "Reference"


def _extension(name: str):
    """A module of docs/_ext (they import Sphinx: skip where the docs extra is not installed)."""
    pytest.importorskip("sphinx", reason="Sphinx not installed: pip install -e '.[docs]'")
    path = ROOT / "docs" / "_ext" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"docs_ext_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def volume_gradient(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """dV/dr_k of V = (1/6) sum r_a . (r_b x r_c), term by term: (N, 3) float64, length^2.

    Written from the volume alone (each triangle adds r_b x r_c to a, r_c x r_a to b and
    r_a x r_b to c), not from the area vectors that Eq. (1) and the package use."""
    gradient = np.zeros_like(positions)
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    for vertex, term in zip(triangles.T, (np.cross(b, c), np.cross(c, a), np.cross(a, b)), strict=True):
        np.add.at(gradient, vertex, term / 6.0)
    return gradient


def perturbed(network: shell.ShellNetwork, seed: int) -> np.ndarray:
    """The network's positions with every coordinate moved uniformly by up to 0.3 (length units)."""
    return network.positions + np.random.default_rng(seed).uniform(-0.3, 0.3, network.positions.shape)


def force_of(force: mm.Force, positions: np.ndarray) -> tuple[np.ndarray, float]:
    """(N, 3) float64 forces (kJ/mol/nm) and the energy (kJ/mol) of one Force on the Reference platform."""
    system = mm.System()
    for _ in range(len(positions)):
        system.addParticle(1.0)
    system.addForce(force)
    context = mm.Context(system, mm.VerletIntegrator(0.01), mm.Platform.getPlatformByName(PLATFORM))
    context.setPositions(positions)
    state = context.getState(getForces=True, getEnergy=True)
    return state.getForces(asNumpy=True)._value, state.getPotentialEnergy()._value


@pytest.mark.parametrize("network", [shell.fullerene(), shell.icosphere(2)], ids=["fullerene", "icosphere2"])
def test_force_at_p_is_the_osmotic_force_at_three_p(network):
    """docs/model.md: this package's force at p is Mem3DG's / HOOMD-blue's Delta P dV/dr at Delta P = 3 p."""
    p = 0.1
    positions = perturbed(network, seed=7)
    osmotic = 3 * p * volume_gradient(positions, network.triangles)
    force, energy = force_of(shell.hydrostatic_force(network, pressure=p), positions)
    scale = np.abs(osmotic).max()
    assert np.abs(force - osmotic).max() <= 2e-15 * scale
    assert np.abs(force - p * volume_gradient(positions, network.triangles)).max() > 0.5 * scale  # not Delta P = p
    volume = enclosed_volume(positions, network.triangles)
    assert energy == pytest.approx(-3 * p * volume, rel=1e-13)  # E = -Delta P V


def test_native_force_at_p_is_the_osmotic_force_at_three_p():
    from openmm_shell import native

    if not native.AVAILABLE:
        pytest.skip(f"native plugin not built: {native.UNAVAILABLE_REASON}")
    network, p = shell.fullerene(), 0.1
    positions = perturbed(network, seed=8)
    force = native.shell_force(network, pressure=p, spring_constant=1e-300)  # a vanishing K leaves the pressure alone
    osmotic = 3 * p * volume_gradient(positions, network.triangles)
    got, _ = force_of(force, positions)
    assert np.abs(got - osmotic).max() <= 2e-15 * np.abs(osmotic).max()


def test_every_schema_key_is_in_the_generated_scene_tables():
    """docs/scenes.md's tables come from the schema: every key, with its default, type and meaning."""
    lines = _extension("scene_keys").markdown()
    for section, keys in SCHEMA.items():
        assert f"```{{rubric}} [{section}]" in lines
        for key, (default, _types, _check, meaning) in keys.items():
            rows = [line for line in lines if line.startswith(f"| `{section}.{key}` |")]
            assert len(rows) == 1, f"{section}.{key}: {len(rows)} rows"
            cells = [cell.strip() for cell in rows[0].strip("|").split(" | ")]
            shown = "absent" if default is None else f'`"{default}"`' if isinstance(default, str) else f"`{default!r}`"
            assert cells[1] == shown
            assert cells[3].replace("\\|", "|").replace("\\*", "*") == meaning
    assert sum(line.startswith("| `") for line in lines) == sum(len(keys) for keys in SCHEMA.values())


def test_a_public_name_without_a_docstring_is_reported(monkeypatch):
    """The site's build fails (-W) on what missing_docstrings() lists; the package has none."""
    api = _extension("api_pages")
    assert api.missing_docstrings() == []
    from openmm_shell.model import network

    def undocumented():
        pass

    undocumented.__module__ = network.__name__

    class Documented:
        """A class with a method that has no docstring."""

        def method(self):
            pass

    Documented.__module__ = network.__name__
    monkeypatch.setattr(network, "undocumented", undocumented, raising=False)
    monkeypatch.setattr(network, "Documented", Documented, raising=False)
    monkeypatch.setattr(network, "_private", undocumented, raising=False)
    assert api.missing_docstrings() == ["openmm_shell.model.network.undocumented",
                                        "openmm_shell.model.network.Documented.method"]
    assert "undocumented" in api.public_names(network.__name__)[0]
    assert "_private" not in api.public_names(network.__name__)[0]


def _native_or_skip():
    from openmm_shell import native

    if not native.AVAILABLE:
        pytest.skip(f"native plugin not built: {native.UNAVAILABLE_REASON}")
    return native


def test_native_by_hand_example_prints_what_the_page_says(capsys):
    """docs/native-plugin.md's ShellForce beside a HarmonicBondForce: the block runs, its two
    energies agree to 1e-9 relative (Hooke's springs + -3 p V against OpenMM's own bonds and the
    NumPy volume), and it prints the numbers the page shows."""
    _native_or_skip()
    text = (ROOT / "docs" / "native-plugin.md").read_text()
    section = text.split("## A ShellForce beside OpenMM's own forces", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    shown = section.split("```text\n", 1)[1].split("```", 1)[0]
    namespace: dict = {}
    exec(compile(code, "native-plugin.md", "exec"), namespace)
    printed = capsys.readouterr().out
    assert printed == shown
    shell_energy, bond_energy = (float(line.split(":")[1].split()[0]) for line in printed.splitlines()[:2])
    assert shell_energy == pytest.approx(bond_energy, rel=1e-9)
    assert bond_energy < -1.0  # the pressure term dominates: the example is not at an energy of zero
    context, force = namespace["context"], namespace["force"]
    assert force.getShellAreas(context)[0] == pytest.approx(namespace["network"].total_area(namespace["positions"]),
                                                            rel=1e-12)


def test_native_recorder_example_prints_what_the_page_says(capsys):
    """docs/native-plugin.md's ShellRecorder, continuing the example above it: the block runs and
    prints the numbers the page shows, and its last row is the Context's state at step 600."""
    _native_or_skip()
    text = (ROOT / "docs" / "native-plugin.md").read_text()
    first = text.split("## A ShellForce beside OpenMM's own forces", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    section = text.split("## Recording rows in C++", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    shown = section.split("```text\n", 1)[1].split("```", 1)[0]
    namespace: dict = {}
    exec(compile(first, "native-plugin.md", "exec"), namespace)
    capsys.readouterr()
    exec(compile(code, "native-plugin.md", "exec"), namespace)
    assert capsys.readouterr().out == shown
    context, network, last = namespace["context"], namespace["network"], namespace["last"]
    positions = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(mm.unit.nanometer)
    assert context.getStepCount() == 600 and last[0] == 600
    assert last[1] == namespace["force"].getShellAreas(context)[0]
    assert last[6] == np.linalg.norm(positions[network.springs[0, 0]] - positions[network.springs[0, 1]])


def test_native_classes_have_the_headers_docstrings_with_units():
    """swig -doxygen turns the header's comments into __doc__ for every public method of ShellForce
    and FrictionLeapfrogIntegrator, parameters and units included; the API page lists them, and
    the integrator's former name as an alias."""
    native = _native_or_skip()
    api = _extension("api_pages")
    force_methods = api.native_members(native.ShellForce)
    assert {"addShell", "addShellCopies", "addTriangles", "addSprings", "addWindow", "setShellFeedback",
            "setExcitation", "getShellAreas", "cast"} <= set(force_methods)
    for cls in (native.ShellForce, native.FrictionLeapfrogIntegrator):
        for name in ["__init__", *api.native_members(cls)]:
            assert (getattr(cls, name).__doc__ or "").strip(), f"{cls.__name__}.{name}"
    assert ":param pressure:  the pressure, in kJ/mol/nm^3" in native.ShellForce.addShell.__doc__
    assert "A0 and Amax in nm^2" in native.ShellForce.getShellFeedback.__doc__
    assert ":type triangleParticles: numpy.ndarray of int" in native.ShellForce.addTriangles.__doc__
    integrator_doc = native.FrictionLeapfrogIntegrator.__init__.__doc__
    assert ":param friction:     the friction coefficient zeta (amu/ps)" in integrator_doc
    page = api.page("openmm_shell.native")
    assert ".. autoclass:: openmm_shell.native::ShellForce" in page
    assert "getShellAreas" in page and ".. autoclass:: openmm_shell.native::FrictionLeapfrogIntegrator" in page
    assert ".. py:class:: NativeFrictionLeapfrogIntegrator" in page
    assert ".. autoclass:: openmm_shell.native::NativeFrictionLeapfrogIntegrator" not in page
