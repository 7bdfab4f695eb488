"""The command line (``openmm_shell.cli.main``): refused inputs exit 2 with one line naming the
key before any output exists, an occupied directory needs --overwrite, ``scenes`` lists the
built-ins, and a run writes the resolved scene (Reference platform)."""

from __future__ import annotations

import json

import openmm as mm
import pytest
from test_scenes import REFUSED

from openmm_shell.cli import main
from openmm_shell.run.scenes import BUILTIN_DIR, dump_scene, load_scene

#: A run of a tenth of a time unit from the ground state: the cheapest complete run.
TINY = ["--set", "run.equilibrate=0.0", "--set", "run.duration=0.1", "--set", "integrator.platform=Reference",
        "--quiet"]


def refused_with_one_line(capsys, argv: list[str], key: str) -> str:
    """Run the CLI, expect exit status 2 and a single stderr line naming ``key``; return it."""
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and key in lines[0], captured.err
    assert captured.out == ""
    return lines[0]


@pytest.mark.parametrize("overrides, key", REFUSED, ids=[" ".join(o) for o, _ in REFUSED])
def test_refused_before_any_output(tmp_path, capsys, overrides, key):
    out = tmp_path / "out"
    argv = ["run", "single-tr1", "--out", str(out), "--quiet"] + [a for o in overrides for a in ("--set", o)]
    refused_with_one_line(capsys, argv, key)
    assert not out.exists()


def test_refused_unknown_scene(tmp_path, capsys):
    out = tmp_path / "out"
    refused_with_one_line(capsys, ["run", "no-such-scene", "--out", str(out), "--quiet"], "no-such-scene")
    assert not out.exists()


def test_platform_flag_checks_the_precision(tmp_path, capsys):
    """--platform CPU takes the CPU's own precision by default; double is refused there."""
    out = tmp_path / "out"
    refused_with_one_line(capsys, ["run", "single-tr1", "--out", str(out), "--platform", "CPU",
                                   "--set", "integrator.precision=double", "--quiet"], "integrator.precision")
    assert not out.exists()
    assert main(["run", "pressure-step", "--out", str(out), "--platform", "CPU", "--set", "run.duration=0.5",
                 "--set", "integrator.engine=\"per-event\"", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["platform"], summary["precision"]) == ("CPU", "mixed")


def test_absent_platform_refused_before_any_output(tmp_path, capsys):
    names = [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]
    if "CUDA" in names:
        pytest.skip("CUDA is available here: the refusal needs a platform this machine lacks")
    out = tmp_path / "out"
    refused_with_one_line(capsys, ["run", "single-tr1", "--out", str(out), "--platform", "CUDA", "--quiet"],
                          "integrator.platform")
    assert not out.exists()


def test_occupied_directory_needs_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["run", "pressure-step", "--out", str(out), *TINY]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and len(captured.out.strip().splitlines()) == 1
    assert "Reference" in captured.out
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    assert {"scene.toml", "area.csv", "summary.json", "checkpoint.json"} <= set(first)
    rows = (out / "area.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 and rows[1].startswith("0.0,") and rows[2].startswith("0.1,")  # output.interval 0.1

    refused_with_one_line(capsys, argv, "--overwrite")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == first  # nothing touched

    assert main([*argv, "--overwrite"]) == 0
    assert (out / "area.csv").read_bytes() == first["area.csv"]  # same scene, same numbers
    capsys.readouterr()

    assert main(["resume", str(out), "--quiet"]) == 0  # nothing to do, said in one line
    assert capsys.readouterr().out.splitlines() == [f"{out}: the run has already completed (t = 0.1); nothing to "
                                                    f"do; extend it with `openmm-shell resume {out} --duration T`"]
    refused_with_one_line(capsys, ["resume", str(tmp_path / "empty"), "--quiet"], "no such directory")


def test_run_writes_the_resolved_scene(tmp_path, capsys):
    out = tmp_path / "run"
    sets = ["--set", "excitations.mode=\"single\"", "--set", "excitations.spring=5", "--set", "output.springs=[5]"]
    assert main(["run", "pressure-step", "--out", str(out), *TINY, *sets]) == 0
    capsys.readouterr()
    expected = load_scene("pressure-step", ["run.equilibrate=0.0", "run.duration=0.1",
                                            "integrator.platform=\"Reference\"", "excitations.mode=\"single\"",
                                            "excitations.spring=5", "output.springs=[5]"])
    assert (out / "scene.toml").read_text() == dump_scene(expected)
    assert load_scene(out / "scene.toml") == expected
    assert (out / "events.csv").read_text() == "time,spring,action\n0.0,5,excite\n"
    assert (out / "area.csv").read_text().splitlines()[0] == "time,area,pressure,n_excited,l_5"


def test_errors_are_one_line_whatever_they_quote(tmp_path, capsys, monkeypatch):
    """A library's multi-line message, or running out of memory after all, is still one line."""
    import openmm_shell.run.runner as runner

    def failing(error: BaseException):
        def start_run(*args, **kwargs):
            raise error
        return start_run

    argv = ["run", "single-tr1", "--out", str(tmp_path / "out"), "--quiet"]
    monkeypatch.setattr(runner, "start_run", failing(runner.RunError("first line\nsecond line")))
    refused_with_one_line(capsys, argv, "first line second line")
    monkeypatch.setattr(runner, "start_run", failing(MemoryError()))
    assert main(argv) == 1
    lines = capsys.readouterr().err.splitlines()
    assert lines == ["openmm-shell: error: out of memory (lower run.replicas or the network's size)"]


def test_scenes_lists_every_builtin(capsys):
    assert main(["scenes"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    files = sorted(BUILTIN_DIR.glob("*.toml"))
    assert len(lines) == len(files)
    for line, path in zip(lines, files, strict=True):
        name, description = line.split(maxsplit=1)
        assert name == path.stem
        assert description == path.read_text().splitlines()[0].lstrip("# ").strip() != ""


def test_version_names_the_package_openmm_and_the_plugin(capsys):
    import openmm_shell
    from openmm_shell import native

    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"openmm-shell {openmm_shell.__version__} (OpenMM {mm.__version__}; ")
    assert ("native plugin with kernels for Reference" in line) == native.AVAILABLE


def test_help_lists_every_command_in_plain_words(capsys):
    from openmm_shell.cli import _parser

    commands = _parser()._subparsers._group_actions[0].choices
    assert {"run", "resume", "scenes", "bench", "tradeoff", "figures", "sweep", "export"} <= set(commands)
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    listed = {line.split()[0] for line in text.split("commands:", 1)[1].splitlines()
              if line.startswith("    ") and not line.startswith("     ")}
    assert listed == set(commands)
    for marker in ("``", ":func:", ":class:", ":mod:", "`~"):
        assert marker not in text


def test_sweep_list_names_every_builtin_sweep(capsys):
    from openmm_shell.sweep.spec import BUILTIN_SWEEPS

    assert main(["sweep", "--list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    files = sorted(BUILTIN_SWEEPS.glob("*.toml"))
    assert [line.split()[0] for line in lines] == [path.stem for path in files] != []
    for line, path in zip(lines, files, strict=True):
        assert line.split(maxsplit=1)[1] == path.read_text().splitlines()[0].lstrip("# ").strip()
    refused_with_one_line(capsys, ["sweep"], "sweep --list")


def test_resume_hints_what_it_takes(tmp_path, capsys):
    """A missing folder, a sweep folder and a folder without a run each get a hint, one line each."""
    assert "--out directory of a run" in refused_with_one_line(capsys, ["resume", str(tmp_path / "absent")],
                                                                 "no such directory")
    sweep_dir = tmp_path / "sweep"
    sweep_dir.mkdir()
    (sweep_dir / "sweep.toml").write_text("")
    line = refused_with_one_line(capsys, ["resume", str(sweep_dir)], "is a sweep directory")
    assert "openmm-shell sweep" in line and f"resume {sweep_dir}/points/NAME" in line
    assert "openmm-shell run SCENE --out DIR" in refused_with_one_line(capsys, ["resume", str(tmp_path)],
                                                                         "holds no run (no scene.toml)")
