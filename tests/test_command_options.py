"""Every option of every command is checked before any work (property-based, hypothesis).

For each command (run, resume, fdt, bench, export, sweep, tradeoff, figures), invocations are drawn from its
argparse parser: the option names are the parser's own, their values drawn from hostile sets (NaN,
infinities, negatives, zero, 1e300, 1e12, huge integers, empty and garbage text) and from values
within the option's limits. Each invocation runs ``openmm_shell.cli.main(argv)`` in-process with
the entry points of the command's work patched to raise :class:`WorkStartedError`, in a temporary working
directory: it is refused (exit status 2, one stderr line naming an option, a scene key or the
value given), or accepted (it reaches the work, or needs none: exit 0). A handful of real small
invocations then run end to end, and the attacks of the issue are replayed with their messages.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
from contextlib import contextmanager

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from openmm_shell import native
from openmm_shell.analysis import fdt
from openmm_shell.cli import _parser, main
from openmm_shell.run.options import Checked, Number, Numbers, Text
from openmm_shell.run.schema import SCHEMA
from openmm_shell.tools import bench

COMMANDS = ("run", "resume", "fdt", "bench", "export", "sweep", "tradeoff", "figures")


class WorkStartedError(Exception):
    """The command reached its work (a patched entry point)."""


#: The functions where each command's work begins (after every check), patched to raise WorkStartedError.
ENTRY_POINTS = {
    "run": ["openmm_shell.run.runner.Run._start"],  # after the scene's checks, the directory's and the lock
    "resume": ["openmm_shell.run.runner.Run._restore"],  # after the directory's, the identity's and --duration's
    "fdt": ["openmm_shell.tools.fdt.fdt_study"],
    "bench": ["openmm_shell.tools.bench.benchmark", "openmm_shell.tools.bench.workload_main",
              "openmm_shell.tools.bench.profile_report", "openmm_shell.tools.bench_sizes.run",
              "openmm_shell.tools.bench_traffic.run", "openmm_shell.tools.bench_gpu.run"],
    "export": ["openmm_shell.run.export.export_run"],
    "sweep": ["openmm_shell.sweep.command.run_sweep"],
    "tradeoff": ["openmm_shell.tools.tradeoff.relaxed_positions", "openmm_shell.tools.tradeoff.stability_rows"],
    "figures": ["openmm_shell.analysis.figures.command.load_script",
                "openmm_shell.analysis.figures.command.run_figure"],
}
#: Values no option should take without a one-line refusal (or take as a plain name or path).
HOSTILE = ["nan", "inf", "-inf", "NaN", "-1", "-5", "0", "-0", "1e300", "1e12", "1e15", "1e-300", str(2**63),
           "9" * 5000, "", " ", "garbage", "1,2", "1,,2", "\n", "0x10", "1_000", "1e3", "5e-324", "\x00", "\udcff"]
#: The longest any accepted invocation may take before its work starts (its checks), seconds.
CHECK_SECONDS = 20
#: Every example is a parse and the checks (milliseconds, a scene load); the file takes about 30 s.
SETTINGS = settings(max_examples=50, deadline=None, derandomize=bool(os.environ.get("CI")),
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def subparser(command: str) -> argparse.ArgumentParser:
    return _parser()._subparsers._group_actions[0].choices[command]


def text_of(x: float, kind: type) -> str:
    return str(int(x)) if kind is int else repr(float(x))


def within(check: Number) -> list[str]:
    """Values of a Number within its limits (its ends, the middle), as an option's text."""
    low = check.low if not check.low_open else (check.low + min(check.high, check.low + 1)) / 2
    return [text_of(x, check.kind) for x in (low, check.high, (low + check.high) / 2)]


def valid_values(action: argparse.Action, paths: list[str]) -> list[str]:
    """Values an option takes: its choices, values within its limits, or paths."""
    if action.choices:
        return list(action.choices)
    check = getattr(action, "check", None)
    if isinstance(check, Numbers):
        return [",".join(within(check.item)[:k]) for k in (1, 2, 3)]
    if isinstance(check, Number):
        return within(check)
    return paths


def values(action: argparse.Action, paths: list[str], extra: dict[str, list[str]]) -> st.SearchStrategy[str]:
    valid = extra.get(action.dest, valid_values(action, paths))
    return st.one_of(st.sampled_from(valid), st.sampled_from(HOSTILE), st.text(max_size=6))


@st.composite
def invocations(draw, command: str, positionals: list[str], required: list[str], paths: list[str],
                extra: dict[str, list[str]]) -> list[str]:
    """``[command, positional..., required..., --option value...]`` from the command's parser."""
    parser = subparser(command)
    argv = [command, *(draw(st.sampled_from(positionals)) for a in parser._actions if not a.option_strings)]
    argv += required
    optional = [a for a in parser._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]
    for action in draw(st.lists(st.sampled_from(optional), max_size=4, unique_by=id)):
        flag = draw(st.sampled_from(action.option_strings))
        if action.nargs == 0:
            argv.append(flag)
        elif action.nargs in ("+", "*"):
            argv += [flag, *draw(st.lists(values(action, paths, extra), min_size=1, max_size=3))]
        else:
            argv += [flag, draw(values(action, paths, extra))]
    return argv


@contextmanager
def time_limit(seconds: int):
    """Fail an invocation that runs past ``seconds`` (an entry point of its work left unpatched)."""
    def stop(*_):
        raise TimeoutError(f"ran past {seconds} s before its work started")

    previous = signal.signal(signal.SIGALRM, stop)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def invoke(argv: list[str], capsys) -> tuple[int | str, str]:
    """Exit status of ``main(argv)`` ("started" where it reached its work) and its stderr."""
    capsys.readouterr()
    with time_limit(CHECK_SECONDS):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = exc.code
        except WorkStartedError:
            status = "started"
    return status, capsys.readouterr().err


#: Names a refusal may give: every option of every command, every scene key and section.
NAMES = sorted({s for command in COMMANDS for a in subparser(command)._actions for s in a.option_strings
                if s.startswith("--")} | {f"{section}.{key}" for section in SCHEMA for key in SCHEMA[section]}
               | {f"[{section}]" for section in SCHEMA} | {"scene", "sweep file"}
               | {f"{a.dest} = " for command in COMMANDS for a in subparser(command)._actions if not a.option_strings})


def names_something(line: str, argv: list[str]) -> bool:
    """Whether a refusal names an option, a scene key, or what was given (a path, an argument no
    option takes)."""
    given = [v for v in argv[1:] if len(v) >= 2]
    return any(name in line for name in NAMES + given)


@pytest.fixture(scope="module")
def trajectory_run(tmp_path_factory):
    """A run of 2 time units with 4 trajectory frames (about a second)."""
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "pressure-step", "--out", str(out), "--quiet", "--platform", "Reference", "--set",
                 "run.equilibrate=0.0", "--set", "run.duration=2.0", "--set", "output.trajectory_interval=0.5"]) == 0
    return out


def started(*args, **kwargs):
    raise WorkStartedError


def bounded_study(scene, dp, *, cycles, window, interval, decorrelation):
    """The FDT study as it would start: within the bounds that keep it finite in time and memory."""
    size = fdt.study_size(scene, cycles, window, interval, decorrelation)
    assert 1 <= size.every and 1 <= size.lags <= fdt.MAX_LAGS and size.records <= fdt.MAX_RECORDS
    assert size.replica_steps <= fdt.MAX_REPLICA_STEPS and 1e-9 <= dp <= 1
    raise WorkStartedError


def bounded_bench(platforms, steps, repeats, warmup, *args, **kwargs):
    """The bench's tables as they would start: at most MAX_ENGINE_STEPS steps per engine."""
    assert warmup + repeats * steps <= bench.MAX_ENGINE_STEPS
    raise WorkStartedError


@pytest.fixture
def patched(monkeypatch, tmp_path):
    """Every entry point of every command's work raises WorkStartedError (the FDT study's and the
    bench tables' after checking that they are bounded); the working directory is tmp_path
    (relative --out paths land there)."""
    for targets in ENTRY_POINTS.values():
        for target in targets:
            monkeypatch.setattr(target, started)
    monkeypatch.setattr("openmm_shell.tools.fdt.fdt_study", bounded_study)
    monkeypatch.setattr("openmm_shell.tools.bench.benchmark", bounded_bench)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def context(command: str, tmp_path, run_dir) -> dict:
    """The positionals, required options, paths and per-option values an invocation of ``command`` draws."""
    paths = [str(tmp_path / "out"), "relative-out", str(tmp_path / "a" / "b")]
    sweep = tmp_path / "tiny.toml"
    sweep.write_text('[sweep]\nscene = "nonperiodic"\n[sweep.set]\n"integrator.platform" = "Reference"\n'
                     '"run.duration" = 10.0\n[sweep.vary]\n"pressure.value" = [0.1, 0.2]\n')
    scheduler = tmp_path / "scheduler.json"
    scheduler.write_text('{"address": "tcp://127.0.0.1:8786"}')
    return {"run": dict(positionals=["periodic", "thermal", "no-such-scene", str(tmp_path / "missing.toml"), "", "-1"],
                        required=[], extra={"set": ["run.seed=2", "run.duration=0.001", "integrator.dt=1e-9",
                                                    "run.replicas=1000000000", "x", "run.duration=nan",
                                                    "integrator.noise_seed=2147483647", "integrator.temperature=1e3"]}),
            "resume": dict(positionals=[str(run_dir), str(tmp_path), "no-such-run", ""], required=[],
                           extra={"duration": ["3.0", "1.0", "1e300", "nan", "-2", "1e9"]}),
            "fdt": dict(positionals=["thermal", "periodic", "pressure-step", "no-such-scene", "", "-1"],
                        required=["--out", str(tmp_path / "fdt")],
                        extra={"set": ["run.seed=2", "integrator.temperature=0", "integrator.dt=1e-9",
                                       "run.replicas=1", "excitations.mode=\"periodic\"", "x", "run.duration=nan"]}),
            "bench": dict(positionals=[], required=["--out", str(tmp_path / "bench")], extra={}),
            "export": dict(positionals=[str(run_dir), str(tmp_path), "no-such-run", ""], required=[], extra={}),
            "sweep": dict(positionals=[str(sweep), "pressure-feedback", "no-such-sweep", ""],
                          required=["--out", str(tmp_path / "sweep")],
                          extra={"scheduler": ["tcp://127.0.0.1:8786", str(scheduler), "tcp://[::1", "ucx://1.2.3.4:5",
                                               "localhost", "tls://node-1.example.org:8786"]}),
            "tradeoff": dict(positionals=[], required=["--out", str(tmp_path / "tradeoff")], extra={}),
            "figures": dict(positionals=[], required=["--out", str(tmp_path / "figures")], extra={}),
            }[command] | {"paths": paths}


@pytest.mark.parametrize("command", COMMANDS)
def test_every_invocation_is_refused_in_one_line_or_reaches_its_work(command, patched, trajectory_run, capsys):
    """Drawn invocations: exit 2 with one stderr line that names an option, a scene key or the
    value given, or accepted (the work would start, or there is none: exit 0), within
    CHECK_SECONDS; or exit 1 with one line where the system refuses a path (a name too long);
    never a traceback or another status."""
    where = context(command, patched, trajectory_run)

    @SETTINGS
    @given(argv=invocations(command, where["positionals"], where["required"], where["paths"], where["extra"]))
    def check(argv):
        status, err = invoke(argv, capsys)
        if status in ("started", 0):
            return
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("openmm-shell") and "Traceback" not in err, (argv, err)
        if status == 1:
            assert ": cannot write output: " in lines[0], (argv, err)
            return
        assert status == 2 and names_something(lines[0], argv), (argv, status, err)

    check()


@pytest.mark.parametrize("command", COMMANDS)
def test_help_states_the_limits_of_every_option(command):
    """Each checked option's limits (as its check words them) are in the command's --help."""
    parser = subparser(command)
    text = "".join(parser.format_help().split())  # argparse wraps lines at spaces and hyphens
    checked = [a for a in parser._actions if isinstance(a, Checked) and not isinstance(a.check, Text)]
    assert checked or command in ("run", "resume", "figures")  # limits: the scene keys' and paths
    for action in checked:
        assert "".join(str(action.check).split()) in text, (action.dest, str(action.check))


def test_a_checked_number_takes_its_limits_and_nothing_else():
    window = Number(float, 0.0, 1e4, low_open=True, unit="time units")
    assert str(window) == "a finite number in (0, 10000] time units"
    assert [window(t) for t in ("1e4", "5e-324", "0.5", " 2 ")] == [1e4, 5e-324, 0.5, 2.0]
    replicas = Number(int, 2, 10**6)
    assert [replicas(t) for t in ("2", "1000000", "1_000")] == [2, 10**6, 1000]
    for check, text in ((window, "0"), (window, "1e4000"), (window, "nan"), (window, "-inf"), (window, "10000.01"),
                        (replicas, "1"), (replicas, "2.0"), (replicas, "1e3"), (replicas, "9" * 5000), (replicas, "")):
        with pytest.raises(ValueError, match=f"^must be {re.escape(str(check))}$"):
            check(text)
    counts = Numbers(Number(int, 1, 10), 3)
    assert counts("1,10") == [1, 10]
    with pytest.raises(ValueError, match=r"^x must be an integer in \[1, 10\]$"):
        counts("1,x")
    with pytest.raises(ValueError, match=r"\(got 4 values\)$"):
        counts("1,2,3,4")


@pytest.mark.parametrize(("argv", "message"), [
    (["fdt", "thermal", "--out", "o", "--window", "1e12"],
     "openmm-shell fdt: error: --window = 1e12: must be a finite number in (0, 10000] time units"),
    (["fdt", "thermal", "--out", "o", "--cycles", "1e12"],
     "openmm-shell fdt: error: --cycles = 1e12: must be an integer in [1, 10000]"),
    (["fdt", "thermal", "--out", "o", "--cycles", "1000000000000"],
     "openmm-shell fdt: error: --cycles = 1000000000000: must be an integer in [1, 10000]"),
    (["fdt", "thermal", "--out", "o", "--decorrelation", "1e15"],
     "openmm-shell fdt: error: --decorrelation = 1e15: must be a finite number in [0, 100000] time units"),
    (["fdt", "thermal", "--out", "o", "--decorrelation", "-5"],
     "openmm-shell fdt: error: --decorrelation = -5: must be a finite number in [0, 100000] time units"),
    (["fdt", "thermal", "--out", "o", "--window", "nan"],
     "openmm-shell fdt: error: --window = nan: must be a finite number in (0, 10000] time units"),
    (["fdt", "thermal", "--out", "o", "--dp", "1e300"],
     "openmm-shell fdt: error: --dp = 1e300: must be a finite number in [1e-9, 1] energy / length^3"),
    (["fdt", "thermal", "--out", ""],
     "openmm-shell fdt: error: --out = '': must be a path: not empty, UTF-8 text without NUL"),
    (["bench", "--replicas", "1000000000"], "openmm-shell bench: error: --replicas = 1000000000: must be an integer in "
                                            "[1, 1e7]"),
    (["bench", "--steps", "0"], "openmm-shell bench: error: --steps = 0: must be an integer in [1, 1e6]"),
    (["bench", "--sizes", "1e300"], "openmm-shell bench: error: --sizes = 1e300: must be a finite number in [92, 3e6] "
                                    "vertices"),
    (["bench", "--workload-dt", "0.01", "nan"], "openmm-shell bench: error: --workload-dt = nan: must be a finite "
                                                "number in [0.001, 0.1]"),
    (["sweep", "x", "--workers", "0"], "openmm-shell sweep: error: --workers = 0: must be an integer in [1, 256]"),
    (["tradeoff", "--dts", "1e-300"], "openmm-shell tradeoff: error: --dts = 1e-300: must be a finite number in "
                                      "[0.0001, 0.16]"),
    (["tradeoff", "--dts", "0.03"], "openmm-shell tradeoff: error: --dts = 0.03: 0.03 must divide the sampling "
                                    "interval 0.16"),
    (["export", "run", "--every", "-1"], "openmm-shell export: error: --every = -1: must be an integer in [1, 1e9]"),
    (["bench", "--platforms", "a\nb"], "openmm-shell bench: error: argument --platforms: invalid choice: 'a\\nb' "
                                       "(choose from 'Reference', 'CPU', 'OpenCL', 'CUDA')"),
    (["bench", "--out", "o", "a\nb"], "openmm-shell: error: unrecognized arguments: a b"),
    (["run", "periodic", "--out", ""],  # the working directory itself
     "openmm-shell run: error: --out = '': must be a path: not empty, UTF-8 text without NUL"),
    (["resume", ""], "openmm-shell resume: error: dir = '': must be a path: not empty, UTF-8 text without NUL"),
])
def test_the_attacks_are_refused_while_parsing(argv, message, patched, capsys):
    """The values of the issue (minutes of silent stepping, an OverflowError traceback, a message
    that did not name the option, a NaN T_eff with exit 0): one line naming the option and its
    limits, exit 2, before anything is read or written."""
    assert invoke(argv, capsys) == (2, message + "\n")
    assert list(patched.iterdir()) == []


@pytest.mark.parametrize(("argv", "message"), [
    (["--interval", "0.001"], "--interval = 0.001: shorter than one step of integrator.dt = 0.01"),
    (["--interval", "20"], "--interval = 20.0: longer than --window = 10.0"),
    (["--interval", "0.01", "--window", "100"], "--window / --interval = 10000 lags, more than 1000: raise --interval "
                                                "or lower --window"),
    (["--replicas", "1000", "--cycles", "10000"], "--replicas x (--cycles x lags + 1) = 2e+08 volume records, more "
                                                  "than 1e7: lower --replicas, --cycles or --window"),
    (["--replicas", "100", "--decorrelation", "1e5", "--cycles", "100", "--window", "1e4", "--interval", "100"],
     "--replicas = 100, --cycles = 100, --window = 10000.0 and --decorrelation = 100000.0 at integrator.dt = 0.01: "
     "2.2e+10 replica-steps, more than 1e10; lower one"),
    (["--replicas", "60000", "--cycles", "1", "--window", "1"],
     "--replicas = 60000: 120000 shells need about 45.4 GiB (0.385 MiB each), this machine has 24 GiB available"),
    (["--set", "integrator.temperature=0"], "nothing fluctuates in this scene (integrator.temperature = 0 and "
                                            "excitations.mode = \"none\"): the FDT study needs integrator.temperature "
                                            "> 0 or excitations"),
])
def test_an_fdt_study_beyond_its_bounds_is_refused_before_it_starts(argv, message, patched, capsys):
    """Options within their own limits that together would run unbounded (the study's steps, lags,
    records, two copies of the replicas in memory: 24 GiB in the tests), or a scene where nothing
    fluctuates (its "T_eff" of 1.47 was noise): one line, exit 2, no study, no output directory."""
    out = patched / "fdt"
    assert invoke(["fdt", "thermal", "--out", str(out), *argv], capsys) == (2, f"openmm-shell fdt: error: {message}\n")
    assert not out.exists()


def test_pressure_step_has_nothing_that_fluctuates(patched, capsys):
    status, err = invoke(["fdt", "pressure-step", "--out", "o"], capsys)
    assert status == 2 and "nothing fluctuates in this scene" in err


@pytest.mark.parametrize(("argv", "message"), [
    (["--replicas", "1000000"], "--replicas = 1000000: 1e6 shells need about 462 GiB (0.473 MiB each), this machine "
                                "has 24 GiB available"),
    (["--replicas", "10000000"], "--replicas 10000000 x --steps 1500 = 1.5e+10 replica-steps per row, more than 1e10; "
                                 "lower one"),
    (["--traffic", "1000000"], "--traffic = 1000000: 1e6 shells need about 454 GiB (0.465 MiB each), this machine has "
                               "24 GiB available"),
    (["--steps", "1000000", "--repeats", "100"], "--warmup + --repeats x --steps = 200 + 100 x 1000000 = 100000200 "
                                                 "steps per engine and workload, more than 1e7; lower one"),
    (["--workload", "--workload-replicas", "100000"], "--workload-replicas = 100000 with --workload-fraction = 1.0: "
                                                      "each replica would run 9 time units, not more than 60 (the "
                                                      "first 50 are discarded); use fewer replicas or a larger "
                                                      "fraction"),
    (["--workload", "--single-run", "100"], "--single-run = 100.0: fewer than 1050 time units (the first 50 are "
                                            "discarded, the rest split into 10 blocks of at least 100); 0 runs none"),
])
def test_a_bench_beyond_its_bounds_is_sized_up_front(argv, message, patched, capsys):
    """--replicas is sized by the estimate with which `run` refuses run.replicas at once (the bench
    started its whole table first), and so are --traffic and the bench's steps: one line, exit 2,
    no output directory."""
    assert invoke(["bench", "--out", "b", *argv], capsys) == (2, f"openmm-shell bench: error: {message}\n")
    assert not (patched / "b").exists()


@pytest.mark.skipif(not native.AVAILABLE, reason="the FDT study runs on the native engine")
def test_small_invocations_run_end_to_end(trajectory_run, tmp_path, capsys):
    """Real runs of accepted invocations: a small FDT study (replaced only with --overwrite) and an
    export, each in a few seconds."""
    out = tmp_path / "fdt"
    fdt = ["fdt", "thermal", "--out", str(out), "--replicas", "2", "--cycles", "1", "--window", "1",
           "--decorrelation", "1", "--set", "run.equilibrate=1"]
    assert invoke(fdt, capsys)[0] == 0
    assert len((out / "fdt.csv").read_text().splitlines()) == 3
    before = (out / "fdt.json").read_text()
    assert invoke(fdt + ["--dp", "0.004"], capsys) == (2, f"openmm-shell fdt: error: --out {out} already holds a "
                                                         "study (fdt.csv, fdt.json, fdt.png): use --overwrite to "
                                                         "replace it\n")
    assert (out / "fdt.json").read_text() == before
    assert invoke(fdt + ["--dp", "0.004", "--overwrite"], capsys)[0] == 0
    assert '"dp": 0.004' in (out / "fdt.json").read_text()
    assert invoke(["export", str(trajectory_run), "--every", "2"], capsys)[0] == 0
    assert sorted(p.name for p in trajectory_run.glob("frames/frame_*.vtu")) == ["frame_000000.vtu",
                                                                                  "frame_000002.vtu"]


def test_the_fdt_output_directory_is_checked_before_the_study(patched, capsys):
    """An --out that holds a study is refused without --overwrite, and one that cannot be made is
    an I/O failure, both before the study starts (they were found after it had run, and an
    existing study was overwritten silently)."""
    (patched / "o").mkdir()
    (patched / "o" / "fdt.csv").write_text("mine")
    assert invoke(["fdt", "thermal", "--out", "o"], capsys) == (
        2, "openmm-shell fdt: error: --out o already holds a study (fdt.csv): use --overwrite to replace it\n")
    assert invoke(["fdt", "thermal", "--out", "o", "--overwrite"], capsys)[0] == "started"
    assert (patched / "o" / "fdt.csv").read_text() == "mine"
    (patched / "f").write_text("a file")
    assert invoke(["fdt", "thermal", "--out", "f"], capsys) == (1, "openmm-shell fdt: cannot write output: File exists "
                                                                    "(f)\n")
