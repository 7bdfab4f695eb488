"""The cheap paths of a run's records against slow oracles (Reference platform unless a test
names another):

- the excited-spring count by binary search in windows keyed by replica against a brute-force
  count of the windows [on, off) that hold each step;
- ``area.csv`` of a native run whose rows the plugin recorded in C++ against the rows rebuilt from
  the same states on the host, with the area and pressure the plugin's force computed and applied,
  and the plugin's flags against the host's;
- the one table of bounds (``GuardBounds``): moving one of its bounds moves the host's flag, the
  plugin's and the guard's verdict alike;
- a study's hook on ``Engine.advance``, one row at a time, against the rows of the run's log, and
  its rows counted from an origin off the run's grid;
- rows written in batches: at every checkpoint the sizes it records are the bytes on disk.
"""

from __future__ import annotations

import dataclasses
import json
import re
import types

import numpy as np
import openmm as mm
import pytest

from openmm_shell import native
from openmm_shell.engines import ENGINES
from openmm_shell.engines.base import Engine
from openmm_shell.engines.records import GuardBounds, RowRequest, Rows, log_row
from openmm_shell.model.network import fullerene, spring_lengths, triangle_areas
from openmm_shell.model.windows import ExcitationWindows
from openmm_shell.run import runner
from openmm_shell.run.build import steps_of
from openmm_shell.run.guards import BlowUpError, ShellGuard
from openmm_shell.run.runner import Run
from openmm_shell.run.scenes import load_scene

needs_native = pytest.mark.skipif(not native.AVAILABLE, reason=native.UNAVAILABLE_REASON)


def test_n_excited_counts_the_windows_holding_each_step():
    """Random disjoint windows of 3 replicas x 7 springs, steps on and around every on and off
    step: the count equals the number of windows with on <= n < off of that replica."""
    rng = np.random.default_rng(11)
    replicas, springs = 3, 7
    bonds, on, off = [], [], []
    for bond in range(replicas * springs):
        edges = np.cumsum(rng.integers(1, 40, size=2 * rng.integers(0, 6)))
        bonds += [bond] * (len(edges) // 2)
        on += edges[0::2].tolist()
        off += edges[1::2].tolist()
    windows = ExcitationWindows(np.array(bonds), np.array(on), np.array(off))
    steps = np.unique(np.concatenate([np.array(on) + d for d in (-1, 0, 1)] + [np.array(off) + d for d in (-1, 0, 1)]
                                     + [np.arange(0, 5)]))
    steps = steps[steps >= 0]
    got = windows.n_excited(replicas, springs, steps)
    replica = np.array(bonds) // springs
    want = np.array([[np.sum((replica == r) & (np.array(on) <= n) & (n < np.array(off))) for r in range(replicas)]
                     for n in steps])
    assert got.shape == (len(steps), replicas) and want.sum() > 0
    np.testing.assert_array_equal(got, want)


@needs_native
@pytest.mark.filterwarnings("ignore::openmm_shell.run.steady.SteadyStateWarning")
@pytest.mark.parametrize("platform", ["Reference", "CPU"])
def test_native_rows_recorded_in_cpp_are_the_rows_of_each_state(tmp_path, platform):
    """Negative feedback with excitations, R = 2, every step logged with two springs and two
    triangles: the rows the plugin's ShellRecorder took while stepping are, byte for byte, the rows
    formatted from each step's state on the host: the area and pressure the plugin's force computed
    and applied (``getShellAreas``/``getShellPressures``), the triangle areas and spring lengths from
    the positions in NumPy, n_excited from the windows. The host's run steps one step at a time
    through the engine's generic :meth:`Engine.advance`."""
    scene = load_scene("feedback-negative", [f'integrator.platform="{platform}"', 'integrator.engine="native"',
                                             "run.equilibrate=5.0", "run.duration=1.0", "output.interval=0.01",
                                             "run.replicas=2", "run.seed=5", 'excitations.mode="nonperiodic"',
                                             "output.springs=[0, 17]", "output.triangles=[3, 60]"])
    Run.start(scene, tmp_path / "recorded", progress=False).run()
    run = Run.start(scene, tmp_path / "host", progress=False)
    engine, expected = run.engine, []
    engine.advance = types.MethodType(Engine.advance, engine)

    def state_row() -> None:
        x = engine.positions()
        areas = list(engine.force.getShellAreas(engine.context))
        pressures = list(engine.force.getShellPressures(engine.context))
        triangles = triangle_areas(x, engine.network.triangles[[3, 60]]).tolist()
        lengths = spring_lengths(x, engine.network.springs[[0, 17]]).tolist()
        excited = engine.windows.n_excited(2, engine.network.n_springs, np.array([engine.step_count]))[0].tolist()
        t = engine.step_count * run.dt
        for r in range(2):
            expected.append(f"{t!r},{r},{areas[r]!r},{pressures[r]!r},{excited[r]}"
                            + "".join(f",{v!r}" for v in triangles[r] + lengths[r]) + "\n")

    engine.context.getState(getEnergy=True)
    state_row()
    step = engine.step

    def stepping(n_steps: int) -> None:
        assert n_steps == 1
        step(n_steps)
        engine.context.getState(getEnergy=True)  # the plugin's evaluation at x_n
        state_row()

    engine.step = stepping
    run.run()
    lines = (tmp_path / "host" / "area.csv").read_text().splitlines(keepends=True)
    assert lines[0] == "time,replica,area,pressure,n_excited,a_3,a_60,l_0,l_17\n"
    assert len(lines) == 1 + 2 * 101
    assert lines[1:] == expected
    assert (tmp_path / "recorded" / "area.csv").read_bytes() == (tmp_path / "host" / "area.csv").read_bytes()


@needs_native
def test_recorder_flags_the_replicas_the_guard_must_check():
    """R = 5 fullerenes on Reference: a relaxed one, one with a hexagon centre folded across an edge of
    its ring (triangle 60 inverted), one with a NaN position, one swollen beyond max_area and one
    shrunk below min_area. The plugin's flags are those of
    :func:`~openmm_shell.engines.records.flagged_replicas` on the same positions and the plugin's
    areas and pressures, and the recorded triangle areas and spring lengths are NumPy's to the bit."""
    import openmm as mm

    from openmm_shell.engines.native import NativeEngine
    from openmm_shell.engines.records import GuardBounds, RowRequest, flagged_replicas
    from openmm_shell.model.geometry import triangle_area_vectors
    from openmm_shell.model.network import fullerene

    network = fullerene()
    x = np.tile(network.positions, (5, 1, 1))
    centre, b, c = network.triangles[60]
    middle = 0.5 * (x[1, b] + x[1, c])
    x[1, centre] = middle + 0.3 * (middle - x[1, centre])
    x[2, 7, 1] = np.nan
    x[3] *= 3.0
    x[4] *= 0.5
    engine = NativeEngine(network, 5, mm.Platform.getPlatformByName("Reference"))
    engine.set_state(x)
    area = network.total_area(network.positions)
    request = RowRequest(np.array([60, 3]), np.array([17, 0, 5]), GuardBounds(0.5 * area, 4.0 * area))
    rows = engine.row(request)
    vectors = np.stack([triangle_area_vectors(p, network.triangles) for p in x])
    with np.errstate(invalid="ignore"):
        want = flagged_replicas(x, vectors, rows.areas[0], rows.pressures[0], request, network.triangles)
    assert rows.flagged[0].tolist() == want.tolist() == [False, True, True, True, True]
    np.testing.assert_array_equal(rows.triangle_areas[0], triangle_areas(x, network.triangles[[60, 3]]))
    np.testing.assert_array_equal(rows.spring_lengths[0], spring_lengths(x, network.springs[[17, 0, 5]]))
    assert rows.steps.tolist() == [0] and len(rows) == 1


FULLERENE = fullerene()
GROUND = FULLERENE.total_area()
NO_INDICES = np.empty(0, np.int64)


def table_engines() -> list[Engine]:
    """A fullerene at rest at p = 0.1 on Reference: on the per-event engine (flagged on the host by
    ``flagged_replicas``) and on the native engine (flagged in C++ by the plugin's recorder)."""
    return [ENGINES[name](FULLERENE, 1, mm.Platform.getPlatformByName("Reference")) for name in ("per-event", "native")]


@needs_native
@pytest.mark.parametrize("bound, value, stop", [
    ("max_area", 0.99 * GROUND, "step 0 (t = 0): area 149.579 exceeds 148.084 - runaway swelling (Hookean springs"),
    ("min_area", 1.01 * GROUND, "step 0 (t = 0): area 149.579 below 151.075 - the shell collapsed (positive"),
    ("min_pressure", 0.2, "step 0 (t = 0): pressure 0.1 < 0.2 at area 149.579 - the area feedback drove it negative"),
])
def test_one_table_of_bounds_moves_both_flags_and_the_guard(bound, value, stop):
    """The guard's table (``ShellGuard.bounds``) is what the rows are flagged by: the fullerene at rest
    passes the guard and neither engine flags it; with one bound of that table moved past its area
    or pressure (in the table object the guard and both requests read), the host's flag, the
    plugin's flag and the guard all move: both rows flag it and the guard stops it with the
    message of that bound."""
    guard = ShellGuard(FULLERENE, 0.5 * GROUND, 4.0 * GROUND, 1.0)
    engines = table_engines()

    def rows(bounds: GuardBounds) -> list[Rows]:
        return [engine.row(RowRequest(NO_INDICES, NO_INDICES, bounds)) for engine in engines]

    for row, engine in zip(rows(guard.bounds), engines, strict=True):
        assert row.flagged.tolist() == [[False]]
        guard(0, 0.0, engine.positions()[0], float(row.areas[0, 0]), float(row.pressures[0, 0]))
    guard.bounds = dataclasses.replace(guard.bounds, **{bound: value})
    for row, engine in zip(rows(guard.bounds), engines, strict=True):
        assert row.flagged.tolist() == [[True]], engine.name
        with pytest.raises(BlowUpError, match=re.escape(stop)):
            guard(0, 0.0, engine.positions()[0], float(row.areas[0, 0]), float(row.pressures[0, 0]))


@needs_native
def test_the_plugins_inward_test_is_a_superset_by_the_tables_margin():
    """The table's inversion margin is the plugin's: a margin beyond any rounding (1e3) flags the
    fullerene at rest in C++, while the host's exact test and the guard, which have no margin, pass
    it (the plugin's flag is a superset of the exact checks)."""
    guard = ShellGuard(FULLERENE, 0.5 * GROUND, 4.0 * GROUND, 1.0)
    request = RowRequest(NO_INDICES, NO_INDICES, dataclasses.replace(guard.bounds, inversion_margin=1e3))
    host, plugin = (engine.row(request) for engine in table_engines())
    assert (host.flagged.tolist(), plugin.flagged.tolist()) == ([[False]], [[True]])
    guard(0, 0.0, FULLERENE.positions, float(plugin.areas[0, 0]), float(plugin.pressures[0, 0]))
    assert not guard.tracking


@pytest.mark.filterwarnings("ignore::openmm_shell.run.steady.SteadyStateWarning")
@pytest.mark.parametrize("engine", ["windowed", pytest.param("native", marks=needs_native)])
def test_a_studys_hook_sees_exactly_the_rows_the_run_log_gets(tmp_path, engine):
    """Stiff excitations (K_ex = 30) fold triangles for a while in many rows of R = 2 shells: the run
    of the scene stops its engine at each of those flagged rows to check it in full; a study's hook
    on :meth:`Engine.advance` of the same scene's engine is called at every row with the engine at
    that row's step and state and goes on. The rows it sees, formatted as the log formats them
    (``log_row``, n_excited from the windows), are the lines of the run's ``area.csv`` after t = 0
    byte for byte, flagged rows included, and advance returns the same rows."""
    scene = load_scene("nonperiodic", ['integrator.platform="Reference"', f'integrator.engine="{engine}"',
                                       "run.replicas=2", "run.equilibrate=5.0", "run.duration=20.0",
                                       "output.interval=0.1", "run.seed=3", "excitations.stiffness=30.0",
                                       "output.springs=[0, 17]", "output.triangles=[3, 60]"])
    Run.start(scene, tmp_path / "run", progress=False).run()
    study = Run.start(scene, tmp_path / "study", progress=False)
    seen, lines = [], []

    def hook(at: Engine, row: Rows | None) -> None:
        assert at.step_count == row.steps[0] and at.areas().tolist() == row.areas[0].tolist()
        seen.append(row)
        excited = at.n_excited(row.steps)[0].tolist()
        values = np.concatenate([row.areas[0, :, None], row.pressures[0, :, None], row.triangle_areas[0],
                                 row.spring_lengths[0]], axis=1).tolist()
        lines.extend(log_row(float(row.steps[0] * study.dt), r, values[r], excited[r]) for r in range(2))

    rows = study.engine.advance(study.total_steps, steps_of(0.1, study.dt), study.request, hook)
    written = (tmp_path / "run" / "area.csv").read_text().splitlines(keepends=True)
    assert written[1].startswith("0.0,0,") and written[2].startswith("0.0,1,")
    assert len(seen) == 200 and lines == written[3:]
    assert rows.flagged.any(axis=1).sum() > 10  # rows where the run's engine stopped
    for name in ("steps", "areas", "pressures", "flagged", "triangle_areas", "spring_lengths"):
        np.testing.assert_array_equal(getattr(rows, name), np.concatenate([getattr(r, name) for r in seen]))


@pytest.mark.parametrize("engine", ["per-event", pytest.param("native", marks=needs_native)])
def test_a_hook_counts_its_rows_from_the_origin(engine):
    """A study that starts its records off the run's grid (the FDT study after a decorrelation that is
    not a multiple of its lag step): ``origin = 3``, ``interval = 4`` over 10 steps from step 0 gives
    rows at steps 3 and 7, with the engine there, and ends at step 10; without a request the hook
    gets no row and advance returns none."""
    seen: list[tuple[int, list[int] | None]] = []

    def hook(at: Engine, row: Rows | None) -> None:
        seen.append((at.step_count, None if row is None else row.steps.tolist()))

    shells = ENGINES[engine](FULLERENE, 1, mm.Platform.getPlatformByName("Reference"))
    rows = shells.advance(10, 4, RowRequest(NO_INDICES, NO_INDICES, GuardBounds(0.0, np.inf)), hook, origin=3)
    assert seen == [(3, [3]), (7, [7])] and rows.steps.tolist() == [3, 7] and shells.step_count == 10
    seen.clear()
    assert len(shells.advance(10, 4, None, hook, origin=3)) == 0
    assert seen == [(11, None), (15, None), (19, None)] and shells.step_count == 20


def test_checkpoints_record_only_bytes_on_disk(tmp_path, monkeypatch):
    """Rows go out in batches: whenever checkpoint.json is written, every size it records is the
    file's size on disk at that moment (the files are flushed and synced first)."""
    seen = []
    write = runner.write_atomic

    def checking(path, text):
        if path.name == "checkpoint.json":
            sizes = json.loads(text)["sizes"]
            seen.append(sizes)
            for name, size in sizes.items():
                assert (tmp_path / name).stat().st_size == size, name
        write(path, text)

    monkeypatch.setattr(runner, "write_atomic", checking)
    scene = load_scene("nonperiodic", ['integrator.platform="Reference"', 'integrator.engine="per-event"',
                                       "run.equilibrate=0.0", "run.duration=3.0", "output.interval=0.01",
                                       "run.checkpoint_interval=1.0", "run.checkpoint_wall=0.0"])
    Run.start(scene, tmp_path, progress=False).run()
    assert len(seen) == 5  # t = 0, 1, 2, 3 and the end
    assert seen[-1]["area.csv"] == (tmp_path / "area.csv").stat().st_size
    assert [s["area.csv"] for s in seen] == sorted(s["area.csv"] for s in seen)


@pytest.mark.parametrize("engine", ["windowed"])
def test_folded_replica_stops_the_run_at_the_guards_step_and_message(tmp_path, engine):
    """Replica 1 of 2 is read with one hexagon centre folded across an edge of its ring from the row
    at t = 0.1 on (triangle 60 inverted): the batched pre-screen hands it to its guard, which stops the
    run at the first row where the inversion has lasted more than guards.max_inverted_time = 0.5
    (t = 0.7), with the guard's message; the rows before it are written, that row is not."""
    from openmm_shell.run.guards import BlowUpError

    scene = load_scene("pressure-step", ['integrator.platform="Reference"', f'integrator.engine="{engine}"',
                                         "run.replicas=2", "run.equilibrate=0.0", "run.duration=2.0",
                                         "output.interval=0.1", "guards.max_inverted_time=0.5"])
    run = Run.start(scene, tmp_path, progress=False)
    centre, b, c = run.network.triangles[60]
    positions = run.engine.positions

    def folded() -> np.ndarray:
        x = np.array(positions())
        middle = 0.5 * (x[1, b] + x[1, c])
        x[1, centre] = middle + 0.3 * (middle - x[1, centre])
        return x

    run.engine.positions = folded
    with pytest.raises(BlowUpError, match=r"^replica 1: step 70 \(t = 0.7\): triangle 60 has stayed inverted since "
                                          r"t = 0.1 - the network folded"):
        run.run()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["error"].startswith("replica 1: step 70 (t = 0.7): triangle 60")
    rows = np.genfromtxt(tmp_path / "area.csv", delimiter=",", names=True)
    np.testing.assert_allclose(rows["time"][::2], 0.1 * np.arange(7), atol=1e-12)  # t = 0 .. 0.6, both replicas
    assert len(rows) == 14
