"""README stays true: its example script runs and prints the relaxed area, its scene-key table
lists every key of the schema with its default, its test command is what CI runs."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from openmm_shell.run.schema import SCHEMA

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_example_script_is_the_readme_one_and_prints_the_relaxed_area():
    script = (ROOT / "examples" / "openmm_script.py").read_text()
    block = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    assert block.strip() in script
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "openmm_script.py")], capture_output=True,
                         text=True, check=True).stdout
    area = float(out.split(":")[-1])
    assert abs(area - 651.0797) < 1e-3  # the measured plateau, 0.04 % below the paper's 651.36


def test_native_script_is_the_readme_one_and_prints_the_same_area():
    from openmm_shell import native

    script = (ROOT / "examples" / "native_script.py").read_text()
    block = re.findall(r"```python\n(.*?)```", README, re.S)[1]
    assert block.strip() in script
    if not native.AVAILABLE:
        pytest.skip(f"native plugin not built: {native.UNAVAILABLE_REASON}")
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "native_script.py")], capture_output=True,
                         text=True, check=True).stdout
    assert abs(float(out.split(":")[-1]) - 651.0797) < 1e-3


def test_every_scene_key_is_documented_with_its_default():
    for section, keys in SCHEMA.items():
        for key, (default, *_rest) in keys.items():
            rows = [line for line in README.splitlines() if line.startswith("| `") and f"`{section}.{key}`" in line]
            assert rows, f"{section}.{key} missing from README's scene table"
            if isinstance(default, (int, float, str)) and not isinstance(default, bool):
                shown = f'"{default}"' if isinstance(default, str) else repr(default)
                assert shown in rows[0], f"{section}.{key}: default {shown} not in README row {rows[0]}"


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    command = next(line for line in ci.splitlines() if "pytest" in line)
    assert command.strip() in README


def test_main_job_prints_the_steady_area(tmp_path, capsys):
    """README's main job: the pressure step relaxes the shell and prints its steady area."""
    from openmm_shell.cli import main

    assert main(["run", "pressure-step", "--out", str(tmp_path), "--quiet"]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    steady = float(line.split("A_s = ")[1].split(";")[0])
    assert abs(steady - 651.0797) < 1e-3


def test_every_builtin_scene_and_sweep_is_named_in_the_scenes_section():
    """README's "Scenes and the command line" (also docs/scenes.md) names every built-in scene,
    the paper's and the others, and the commands that list them and the sweeps."""
    from openmm_shell.run.scenes import builtin_scenes
    from openmm_shell.sweep.spec import builtin_sweeps

    section = README.split("## Scenes and the command line", 1)[1].split("### Scene keys", 1)[0]
    for name in builtin_scenes():
        assert f"`{name}`" in section, name
    assert "`openmm-shell scenes`" in section and "`openmm-shell sweep --list`" in section
    sweeps = (ROOT / "docs" / "sweeps.md").read_text()
    for name in builtin_sweeps():
        assert name in sweeps, name

