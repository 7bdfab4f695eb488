"""The platform table (openmm_shell.platforms) is the one source every layer reads."""

import subprocess
import sys

import openmm as mm
import pytest

from openmm_shell import cli, native, platforms
from openmm_shell.engines.base import wait_for_device
from openmm_shell.engines.windowed import estimated_slots, platform_slots
from openmm_shell.run import resources
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schema import SCHEMA


def test_table_imports_no_openmm():
    """openmm_shell/__init__ imports the model (and OpenMM); the table itself imports neither
    OpenMM nor NumPy, so that any layer can read it (loaded here without the package's __init__)."""
    code = "import sys; sys.modules['openmm_shell'] = type(sys)('openmm_shell'); " \
           "sys.modules['openmm_shell'].__path__ = [__import__('os').path.dirname(sys.argv[1])]; " \
           "import openmm_shell.platforms; print('openmm' in sys.modules, 'numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code, platforms.__file__.replace("platforms.py", "__init__.py")],
                         capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_schema_and_cli_choices_are_the_table():
    assert SCHEMA["integrator"]["platform"][2] == platforms.PLATFORMS == ("Reference", "CPU", "OpenCL", "CUDA")
    run = next(a for a in cli._parser()._subparsers._group_actions[0].choices["run"]._actions
               if "--platform" in a.option_strings)
    assert tuple(run.choices) == platforms.PLATFORMS
    assert platforms.HOST_PLATFORMS + platforms.DEVICE_PLATFORMS == platforms.PLATFORMS
    assert platforms.NATIVE_PLATFORMS == ("Reference", "CPU")
    assert set(native.GPU_LIBRARIES) == set(platforms.OPTIONAL_NATIVE_PLATFORMS) == {"OpenCL", "CUDA"}
    if native.AVAILABLE:
        assert native.PLATFORMS[:2] == platforms.NATIVE_PLATFORMS
        assert set(native.PLATFORMS) <= set(platforms.PLATFORMS)


@pytest.mark.parametrize("name", ["Reference", "CPU"])
def test_default_precision_is_what_the_context_reports(name):
    """The table's first precision is the one a Context of the platform without a Precision
    property computes in (engines.base.Engine.precision reads it)."""
    from openmm_shell.engines import PerEventEngine
    from openmm_shell.model.network import fullerene

    engine = PerEventEngine(fullerene(), 1, mm.Platform.getPlatformByName(name), {})
    assert engine.precision == platforms.PRECISIONS[name][0] == {"Reference": "double", "CPU": "mixed"}[name]
    assert "Precision" not in engine.context.getPlatform().getPropertyNames()


class _CountingContext:
    """A Context stand-in on ``platform`` that counts the states asked of it."""

    def __init__(self, platform: str) -> None:
        self.name, self.states = platform, []

    def getPlatform(self):
        return type("Named", (), {"getName": lambda _: self.name})()

    def getState(self, **kinds):
        self.states.append(kinds)


@pytest.mark.parametrize("platform", platforms.PLATFORMS)
def test_host_platform_needs_no_wait(platform):
    """wait_for_device evaluates the energy (one force evaluation) only on a device platform."""
    context = _CountingContext(platform)
    wait_for_device(context)
    expected = [] if platform in ("Reference", "CPU") else [{"getEnergy": True}]  # OpenCL, CUDA queue their kernels
    assert context.states == expected


def test_windowed_slots_follow_the_table():
    assert [platform_slots(p) for p in platforms.PLATFORMS] == [2, 2, None, None]
    assert estimated_slots("CPU", 100.0) == 2.0
    assert estimated_slots("OpenCL", 100.0) == 100 + 60 + 3
    assert estimated_slots("CUDA", 0.0) == 3.0
    scene = load_scene({})
    for name, expected in (("Reference", 2.0), ("OpenCL", 163.0)):
        assert resources.slots(scene.replace(integrator={"platform": name}), 100.0 * 270, 270.0) == expected


def test_run_entry_points_at_the_top_are_lazy():
    """openmm_shell.run_scene & co. are the run layer's own functions, and a plain
    ``import openmm_shell`` does not import the run layer."""
    import openmm_shell
    from openmm_shell.run import runner, scenes

    assert openmm_shell.run_scene is runner.run_scene and openmm_shell.resume_run is runner.resume_run
    assert openmm_shell.start_run is runner.start_run and openmm_shell.load_scene is scenes.load_scene
    assert set(openmm_shell.RUN_ENTRY_POINTS) <= set(openmm_shell.__all__) & set(dir(openmm_shell))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        openmm_shell.nothing  # noqa: B018
    code = "import sys, openmm_shell; print(sorted(m for m in sys.modules if m.startswith('openmm_shell.run')))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert loaded.strip() == "[]"


def test_a_run_creates_its_platform_once(monkeypatch, tmp_path):
    """One run looks its OpenMM platform up once (it did three times: the check, the equilibration
    and the engine) and hands it on; the resume of a run likewise."""
    from openmm_shell.run import build
    from openmm_shell.run.runner import resume_run, run_scene

    looked_up = []
    lookup = build.openmm_platform
    monkeypatch.setattr(build, "openmm_platform", lambda *a: looked_up.append(a) or lookup(*a))
    run_scene("periodic", tmp_path / "run", ["run.duration=1.0", "run.equilibrate=0.0", "integrator.platform=\"CPU\""],
              progress=False)
    assert looked_up == [("CPU", "mixed")]  # the platform's default precision, resolved by the scene
    resume_run(tmp_path / "run", progress=False, duration=2.0)
    assert looked_up == [("CPU", "mixed")] * 2
