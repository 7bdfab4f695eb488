"""The steady-state check of the equilibration (openmm_shell.run.steady): an exponential relaxation
against its analytic relative change, and runs whose equilibration was too short or long enough
(Reference platform)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import openmm as mm
import pytest

from openmm_shell.cli import main, one_line_warning
from openmm_shell.engines import equilibrated_shell
from openmm_shell.run.scenes import load_scene, scene_network
from openmm_shell.run.steady import TOLERANCE, WINDOW, SteadyStateWarning, check_window, steady_state


@pytest.mark.parametrize("equilibrate", [6.0, 20.0, 200.0])
def test_exponential_relaxation_against_its_analytic_change(equilibrate):
    """A(t) = A_s - (A_s - A_g) exp(-t / tau): the check's change is exp(-(T - w)/tau) (1 - exp(-w/tau))
    (A_s - A_g) / A(T), with w = min(10, T / 2)."""
    tau, steady, ground = 8.0, 651.0, 150.0
    times = np.linspace(0.0, equilibrate, 401)

    def area(t):
        return steady - (steady - ground) * np.exp(-t / tau)

    record = steady_state([(float(t), float(area(t))) for t in times], equilibrate)
    w = check_window(equilibrate)
    assert w == min(WINDOW, equilibrate / 2)
    expected = (area(equilibrate) - area(equilibrate - w)) / area(equilibrate)
    assert record["relative_change"] == pytest.approx(expected, rel=1e-12)
    assert record["settled"] is bool(expected <= TOLERANCE)
    assert record["settled"] is (equilibrate == 200.0)


def test_no_equilibration_is_not_checked():
    assert steady_state([(0.0, 150.0)], 0.0)["settled"] is None


def test_a_short_equilibration_warns_once_and_is_recorded(tmp_path):
    """run.equilibrate = 20 leaves the shell swelling (A_s about 410 against 651): one warning line,
    and summary.json's relative change equals |A(20) - A(10)| / A(20) from an independent
    equilibration of the same shell stopped at 10 and at 20."""
    argv = ["run", "nonperiodic", "--out", str(tmp_path / "short"), "--set", "run.equilibrate=20",
            "--set", "run.duration=0.1", "--set", "integrator.platform=Reference", "--quiet"]
    with pytest.warns(SteadyStateWarning) as caught:
        assert main(argv) == 0
    assert len(caught) == 1
    line = one_line_warning(caught[0].message, caught[0].category, caught[0].filename, caught[0].lineno)
    assert line.count("\n") == 1 and line.startswith("openmm-shell: warning: the area had not settled")
    assert "run.equilibrate = 20" in line and "raise run.equilibrate" in line
    record = json.loads((tmp_path / "short" / "summary.json").read_text())["steady_state"]
    scene = load_scene("nonperiodic", ["run.equilibrate=20", "integrator.platform=Reference"])
    network = scene_network(scene)
    platform = mm.Platform.getPlatformByName("Reference")
    areas = [network.total_area(equilibrated_shell(network, steps, platform, physics=scene.physics())[0])
             for steps in (1000, 2000)]
    assert record["settled"] is False and record["window"] == 10.0
    assert record["relative_change"] == pytest.approx(abs(areas[1] - areas[0]) / areas[1], rel=1e-9)


def test_the_default_equilibration_has_settled(tmp_path):
    argv = ["run", "nonperiodic", "--out", str(tmp_path / "default"), "--set", "run.duration=0.1",
            "--set", "integrator.platform=Reference", "--quiet"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", SteadyStateWarning)
        assert main(argv) == 0
    record = json.loads((tmp_path / "default" / "summary.json").read_text())["steady_state"]
    assert record["settled"] is True and record["relative_change"] < TOLERANCE
