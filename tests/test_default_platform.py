"""The platform of a scene without integrator.platform: the fastest whose results are the
Reference platform's bit for bit (CPU for the native engine from one block of replicas), named in
summary.json. The runs name their engine; the platform left out is what is under test."""

from __future__ import annotations

import json

import pytest

from openmm_shell import native
from openmm_shell.run.runner import Run
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schema import CPU_FROM_REPLICAS

needs_native_cpu = pytest.mark.skipif("CPU" not in native.PLATFORMS, reason="the plugin has no CPU kernels here")


@needs_native_cpu
def test_default_platform_by_engine_and_replicas():
    def platform(*overrides: str) -> str:
        return load_scene("feedback-negative", list(overrides)).integrator.platform

    assert CPU_FROM_REPLICAS == 4
    assert platform("run.replicas=1") == "Reference"
    assert platform("run.replicas=3") == "Reference"
    assert platform("run.replicas=4") == "CPU"
    assert platform("run.replicas=100", 'integrator.engine="native"') == "CPU"
    assert platform("run.replicas=100", 'integrator.engine="windowed"') == "Reference"
    assert platform("run.replicas=100", 'integrator.platform="Reference"') == "Reference"
    scene = load_scene("feedback-negative", ["run.replicas=4"])
    assert scene.integrator.engine == "native" and scene.integrator.precision == "mixed"


@needs_native_cpu
def test_default_platform_run_is_the_reference_runs_bytes(tmp_path):
    """R = 4, negative feedback and non-periodic excitations, no platform named: the run goes on
    CPU, says so in summary.json, and writes the area.csv and events.csv of the same scene on Reference."""
    common = ['integrator.engine="native"', "run.replicas=4", "run.equilibrate=5.0", "run.duration=5.0",
              'excitations.mode="nonperiodic"', "run.seed=9", "output.springs=[2]"]
    outs = {}
    for name, extra in (("default", []), ("reference", ['integrator.platform="Reference"'])):
        outs[name] = tmp_path / name
        with pytest.warns(UserWarning):  # 5 time units do not settle the area: the steady-state warning
            summary = Run.start(load_scene("feedback-negative", common + extra), outs[name], progress=False).run()
        assert json.loads((outs[name] / "summary.json").read_text())["platform"] == summary["platform"]
        assert summary["platform"] == ("CPU" if name == "default" else "Reference")
    for file in ("area.csv", "events.csv"):
        assert (outs["default"] / file).read_bytes() == (outs["reference"] / file).read_bytes(), file
