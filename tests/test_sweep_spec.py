"""Sweep files: expansion into points (grid, zip, seeds, ranges) and the one-line refusals of bad
files before any worker starts. No run happens here; every scene names the Reference platform."""

import json

import numpy as np
import pytest

from openmm_shell import cli
from openmm_shell.run.scenes import dump_scene
from openmm_shell.sweep import executor
from openmm_shell.sweep.spec import SweepError, check_directories, point_name, read_sweep

HEAD = '[sweep]\nscene = "nonperiodic"\n'
SET = '[sweep.set]\n"integrator.platform" = "Reference"\n"run.duration" = 10.0\n'


def write(tmp_path, text):
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return path


def test_grid_with_seeds_in_fixed_order(tmp_path):
    path = write(tmp_path, HEAD + "seeds = [3, 1]\n" + SET + '[sweep.vary]\n"pressure.value" = [0.05, 0.1]\n'
                 '"pressure.feedback" = ["none", "negative", "positive"]\n')
    sweep = read_sweep(path)
    assert sweep.keys == ("pressure.value", "pressure.feedback")
    expected = [(p, f, s) for p in (0.05, 0.1) for f in ("none", "negative", "positive") for s in (3, 1)]
    assert [(*pt.values, pt.seed) for pt in sweep.points] == expected
    for point, (p, f, s) in zip(sweep.points, expected, strict=True):
        assert (point.scene.pressure.value, point.scene.pressure.feedback) == (p, f)
        assert point.scene.run.seed == s and point.scene.run.duration == 10.0
        assert point.scene.integrator.platform == "Reference"
        assert point.scene.excitations.mode == "nonperiodic"  # from the base scene
    assert len({p.name for p in sweep.points}) == 12
    assert sweep.points[0].name == "pressure.value=0.05,pressure.feedback=none,seed=3"


def test_zip_and_range(tmp_path):
    path = write(tmp_path, HEAD + 'mode = "zip"\n' + SET + '[sweep.vary]\n'
                 '"pressure.value" = {start = 0.02, stop = 0.2, num = 7}\n"model.mass" = [1, 2, 3, 4, 5, 6, 7]\n')
    sweep = read_sweep(path)
    assert [p.values for p in sweep.points] == list(zip([0.02, 0.05, 0.08, 0.11, 0.14, 0.17, 0.2],
                                                        range(1, 8), strict=True))
    np.testing.assert_allclose([p.scene.pressure.value for p in sweep.points], np.linspace(0.02, 0.2, 7),
                               rtol=1e-12)
    assert [p.seed for p in sweep.points] == [1] * 7  # no seeds: the scene's run.seed


def test_zip_repeats_a_value_of_one_key(tmp_path):
    path = write(tmp_path, HEAD + 'mode = "zip"\n' + SET + '[sweep.vary]\n"pressure.value" = [0.1, 0.1]\n'
                 '"pressure.feedback" = ["negative", "positive"]\n')
    assert [p.values for p in read_sweep(path).points] == [(0.1, "negative"), (0.1, "positive")]


def test_builtin_sweep_reads():
    sweep = read_sweep("pressure-feedback")
    assert len(sweep.points) == 7 * 3 * 2
    assert {p.scene.pressure.feedback for p in sweep.points} == {"none", "negative", "positive"}
    assert min(p.values[0] for p in sweep.points) == 0.02 and max(p.values[0] for p in sweep.points) == 0.2
    gain = read_sweep("pressure-feedback-gain")
    assert len(gain.points) == 7 * 2 * 2 and gain.keys == ("pressure.value", "pressure.feedback", "pressure.Amax")
    assert [p.values[1] for p in gain.points[:4]] == ["negative", "negative", "positive", "positive"]


@pytest.mark.parametrize(("text", "message"), [
    (HEAD + 'mdoe = "grid"\n', "unknown key sweep.mdoe"),
    (HEAD + "[sweep.vary]\n\"pressure.value\" = []\n", "sweep.vary.'pressure.value': empty range"),
    (HEAD + "[sweep.vary]\n\"pressure.value\" = {start = 0.1, stop = 0.2, num = 0}\n", "empty range (num = 0"),
    (HEAD + "[sweep.vary]\n\"pressure.p0\" = [0.1]\n", "has no key pressure.p0"),
    (HEAD + "[sweep.vary]\n\"pressur.value\" = [0.1]\n", "has no section [pressur]"),
    (HEAD + "[sweep.set]\n\"run.durration\" = 5.0\n", "has no key run.durration"),
    (HEAD + "[sweep.vary]\n\"excitations.interval\" = [1.0, 2.0]\n",
     "'excitations.interval': scene 'nonperiodic' does not use it (excitations.mode = 'nonperiodic')"),
    (HEAD + "[sweep.vary]\n\"pressure.value\" = [0.1, -0.1]\n",
     "sweep point pressure.value = -0.1: pressure.value out of range"),
    (HEAD + "[sweep.vary]\n\"pressure.feedback\" = [\"none\", \"sideways\"]\n", "pressure.feedback must be one of"),
    (HEAD + "[sweep.vary]\n\"pressure.value\" = [0.1, 0.1]\n", "the value 0.1 appears twice"),
    (HEAD + 'mode = "zip"\n[sweep.vary]\n"pressure.value" = [0.1, 0.2]\n"model.mass" = [1.0]\n',
     "sweep.vary.'model.mass': 1 values, but sweep.vary.'pressure.value' has 2"),
    (HEAD + 'mode = "zip"\n[sweep.vary]\n"pressure.value" = [0.1, 0.2, 0.1]\n"model.mass" = [1.0, 2.0, 1.0]\n',
     "sweep.vary: point 3 repeats point 1"),
    (HEAD + "seeds = [1, 2]\n[sweep.set]\n\"run.seed\" = 4\n", "sweep.seeds: run.seed is also set"),
    (HEAD + "discard = 500.0\n[sweep.set]\n\"run.duration\" = 100.0\n", "sweep.discard must be a time"),
    ('[sweep]\nscene = "no-such-scene"\n', "scene 'no-such-scene': no such file or built-in scene"),
    (HEAD + '[sweep.vary]\n"pressure.value" = [0.1]\n"pressure.value2" = 3\n', "has no key pressure.value2"),
])
def test_bad_sweep_file_is_refused_in_one_line(tmp_path, text, message):
    with pytest.raises(SweepError) as info:
        read_sweep(write(tmp_path, text))
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_cli_refuses_a_bad_file_before_any_worker(tmp_path, monkeypatch, capsys):
    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started for a bad sweep file")

    monkeypatch.setattr(executor, "dask_client", no_cluster)
    path = write(tmp_path, HEAD + SET + "[sweep.vary]\n\"pressure.value\" = [0.1, 0.2, -1.0]\n")
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--out", str(out), "--workers", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "pressure.value = -1.0: pressure.value out of range" in err
    assert not out.exists()
    with pytest.raises(SystemExit) as exit_:
        cli.main(["sweep", str(path), "--out", str(out), "--workers", "0"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err == "openmm-shell sweep: error: --workers = 0: must be an integer in [1, 256]\n"


def test_directory_of_another_scene_is_refused(tmp_path):
    sweep = read_sweep(write(tmp_path, HEAD + SET + "[sweep.vary]\n\"pressure.value\" = [0.1, 0.2]\n"))
    check_directories(sweep, tmp_path / "out")  # nothing there yet
    first = sweep.points[0].directory(tmp_path / "out")
    first.mkdir(parents=True)
    (first / "scene.toml").write_text(dump_scene(sweep.points[0].scene))
    check_directories(sweep, tmp_path / "out")  # the same scene: to resume
    (first / "scene.toml").write_text(dump_scene(sweep.points[1].scene))
    with pytest.raises(SweepError, match="holds a run of another scene"):
        check_directories(sweep, tmp_path / "out")


def test_point_names_are_safe_directory_names():
    assert point_name(["excitations.interval_range"], ([0.0, 2.0],), 7) == "excitations.interval_range=0.0_2.0,seed=7"
    assert point_name(["pressure.feedback"], ("none",), 1) == "pressure.feedback=none,seed=1"
    long = point_name([f"k{i}" for i in range(40)], tuple(range(40)), 2)
    assert len(long) < 60 and long.endswith(",seed=2")


@pytest.mark.parametrize(("vary", "points"), [
    ('"pressure.value" = {start = 0.05, stop = 0.2, num = 100000}\n', "100,000"),
    ('"pressure.value" = {start = 0.05, stop = 0.2, num = 1000}\n"model.mass" = {start = 1, stop = 2, num = 1000}\n',
     "1,000,000"),
    ('"pressure.value" = {start = 0.05, stop = 0.2, num = 1000}\n"model.mass" = {start = 1, stop = 2, num = 1000}\n'
     '"model.friction" = {start = 1, stop = 9, num = 1000}\n', "1,000,000,000"),
])
def test_a_grid_over_the_point_limit_is_refused_before_it_is_expanded(tmp_path, monkeypatch, vary, points):
    """10^5 to 10^9 points: refused in one line naming the limit, before any point is made or
    validated (a point made would call load_scene)."""
    from openmm_shell.sweep import spec

    def no_point(*args, **kwargs):
        raise AssertionError("a point was validated")

    monkeypatch.setattr(spec, "load_scene", no_point)
    with pytest.raises(SweepError) as info:
        read_sweep(write(tmp_path, HEAD + SET + "[sweep.vary]\n" + vary))
    assert f"the grid has {points} points" in str(info.value) and "limit of 10,000" in str(info.value)


def test_seeds_count_towards_the_point_limit(tmp_path):
    seeds = ", ".join(str(s) for s in range(101))
    vary = '[sweep.vary]\n"pressure.value" = {start = 0.05, stop = 0.2, num = 100}\n'
    text = HEAD + f"seeds = [{seeds}]\n" + SET + vary
    with pytest.raises(SweepError, match="the grid has 10,100 points"):
        read_sweep(write(tmp_path, text))


def test_a_sweep_at_the_point_limit_validates_each_point_with_one_network(tmp_path, monkeypatch):
    """10^4 points of one network: the base scene is read once and its network built once (the
    repeated-value check is one pass), so every point is validated and none is lost."""
    from openmm_shell.run import scenes

    scenes.generated_network.cache_clear()
    reads = []
    read = scenes.read_scene
    monkeypatch.setattr("openmm_shell.sweep.spec.read_scene", lambda s: reads.append(s) or read(s))
    vary = '"pressure.value" = {start = 0.01, stop = 0.2, num = 100}\n"model.mass" = {start = 1, stop = 2, num = 100}\n'
    sweep = read_sweep(write(tmp_path, HEAD + SET + "[sweep.vary]\n" + vary))
    assert len(sweep.points) == 10_000 and len({p.name for p in sweep.points}) == 10_000
    assert sweep.points[-1].values == (0.2, 2.0) and sweep.points[-1].scene.model.mass == 2.0
    assert len(reads) == 1
    assert scenes.generated_network.cache_info().misses == 1


@pytest.mark.parametrize(("scheduler", "message"), [
    ("localhost", "--scheduler localhost: expected a scheduler file or an address [protocol://]host:port"),
    ("tcp://10.0.0.1", "expected a scheduler file or an address"),
    ("tcp://10.0.0.1:port", "expected a scheduler file or an address"),
    ("tcp://10.0.0.1:99999", "expected a scheduler file or an address"),
    ("tcp://[::1", "--scheduler tcp://[::1: not an address Dask can connect to (invalid address '[::1'"),
    ("ucx://1.2.3.4:5", "--scheduler ucx://1.2.3.4:5: protocol 'ucx' cannot reach a scheduler from here; expected "
                        "[protocol://]host:port with protocol tcp, tls, ws, wss"),
    ("inproc://10.0.0.1:5", "protocol 'inproc' cannot reach a scheduler from here"),
    ("udp://10.0.0.1:5", "protocol 'udp' cannot reach a scheduler from here"),
    ("tcp://a b:8786", "'a b' is neither an IP address nor a host name"),  # the resolver waited 20 s for it
    ("tcp://\udcff:8786", "'\\udcff' is neither an IP address nor a host name"),  # a UnicodeError traceback
])
def test_a_scheduler_address_without_a_port_is_refused_in_one_line(tmp_path, monkeypatch, capsys, scheduler, message):
    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was contacted for a bad --scheduler")

    monkeypatch.setattr(executor, "dask_client", no_cluster)
    path = write(tmp_path, HEAD + SET + "[sweep.vary]\n\"pressure.value\" = [0.1, 0.2]\n")
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler", scheduler]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


@pytest.mark.parametrize("text", ["not json at all", "[1, 2]", '{"port": 8786}', '{"address": 8786}'])
def test_a_file_that_is_not_a_scheduler_file_is_refused_in_one_line(tmp_path, capsys, text):
    scheduler = tmp_path / "scheduler.json"
    scheduler.write_text(text)
    path = write(tmp_path, HEAD + SET + "[sweep.vary]\n\"pressure.value\" = [0.1, 0.2]\n")
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler", str(scheduler)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a Dask scheduler file" in err


@pytest.mark.parametrize(("address", "message"), [
    ("tcp://[::1", "its address tcp://[::1: not an address Dask can connect to"),
    ("ucx://1.2.3.4:5", "its address ucx://1.2.3.4:5: protocol 'ucx' cannot reach a scheduler from here"),
])
def test_a_scheduler_file_with_an_address_dask_cannot_reach_is_refused_in_one_line(tmp_path, monkeypatch, capsys,
                                                                                   address, message):
    """A scheduler file holding a malformed IPv6 address (a ValueError traceback from the client)
    or a ucx one (a TypeError traceback) is refused before any connection, naming the file."""
    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was contacted for a bad --scheduler")

    monkeypatch.setattr(executor, "dask_client", no_cluster)
    scheduler = tmp_path / "scheduler.json"
    scheduler.write_text(json.dumps({"address": address}))
    path = write(tmp_path, HEAD + SET + "[sweep.vary]\n\"pressure.value\" = [0.1, 0.2]\n")
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler", str(scheduler)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"openmm-shell: error: --scheduler {scheduler}: {message}"), err


def test_a_scheduler_file_and_an_address_with_a_port_are_accepted(tmp_path):
    scheduler = tmp_path / "scheduler.json"
    scheduler.write_text('{"type": "Scheduler", "address": "tcp://127.0.0.1:8786"}')
    assert executor.scheduler_target(str(scheduler)) == {"scheduler_file": str(scheduler)}
    assert executor.scheduler_target("tcp://127.0.0.1:8786") == {"address": "tcp://127.0.0.1:8786"}
    assert executor.scheduler_target("[::1]:8786") == {"address": "[::1]:8786"}
