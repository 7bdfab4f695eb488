"""Smoke test of the figure scripts (examples/*.py) and of ``openmm-shell figures``: every script
runs on tiny runs (``--smoke``, Reference platform as the built-in scenes name it) and writes its
PNG and CSV files with the expected columns and plausible values; the command then writes a
report that embeds every figure and gives a verdict per claim, in its output directory or where
``--report`` says, and nowhere else."""

from __future__ import annotations

import re
import urllib.parse
from pathlib import Path

import numpy as np
import pytest

from openmm_shell import cli
from openmm_shell.analysis.figures import (
    FIGURES,
    MODES,
    FigureContext,
    RunCache,
    code_digest,
    code_files,
    command,
    estimate,
    excitation_response,
    load_script,
    pm,
)
from openmm_shell.model.network import fullerene
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schedules import excitation_onsets, replica_onsets

#: CSV files per figure script and the columns each must have.
COLUMNS = {
    "fig1": {"fig1": ["spring", "vertex_a", "vertex_b", "near"]},
    "fig2": {"fig2": ["time", "lbar_tr1", "Abar_tr1", "lbar_tr3", "Abar_tr3", "lbar_nn", "lbar_all", "lbar_nnn"]},
    "fig3": {"fig3a": ["time", "Abar_periodic", "Abar_non-periodic"],
             "fig3b": ["Abar_periodic", "pdf_periodic", "pdf_se_periodic", "Abar_non-periodic",
                       "pdf_non-periodic", "pdf_se_non-periodic"],
             "fig3c": ["tau", "CAA_periodic", "CAA_se_periodic", "CAA_non-periodic", "CAA_se_non-periodic"]},
    "fig4": {"fig4a": ["time", "Abar_negative", "Abar_positive"],
             "fig4b": ["Abar_negative", "pdf_negative", "pdf_se_negative", "Abar_positive", "pdf_positive",
                       "pdf_se_positive"],
             "fig4c": ["tau", "CAA_negative", "CAA_se_negative", "CAA_positive", "CAA_se_positive"],
             "fig4_stability": ["pressure", "As_over_A0"]},
    "fig5": {"fig5": ["time", "abar0_negative", "abar0_positive"]},
    "fig6": {"fig6": ["time", "lbar"], "fig6_events": ["time", "kind_self0_nn1_nnn2"]},
    "fig7": {"fig7": ["tau", "C01", "C01_se", "C02", "C02_se", "C03", "C03_se", "C04", "C04_se", "C05", "C05_se"]},
    "figS1": {"figS1a": ["leq", "count"], "figS1b": ["aeq", "count"]},
    "figS2": {"figS2": ["time", "area"]},
    "figS3": {"figS3": ["time", "lbar_0", "Abar_0", "lbar_1", "Abar_1"]},
    "figS4": {"figS4": ["time", "lbar_0", "Abar_0", "lbar_1", "Abar_1", "lbar_2", "Abar_2", "lbar_3", "Abar_3"]},
    "figS5": {"figS5": ["n", "probability", "probability_se"]},
    "figS6": {"figS6": ["abar0", "pdf_none", "pdf_se_none", "pdf_negative", "pdf_se_negative", "pdf_positive",
                        "pdf_se_positive"]},
    "figS7": {"figS7": ["abar0", "abar_2", "abar_47"]},
    "movieM1": {"movieM1": ["time", "Abar", "n_excited"]},
}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory) -> dict[str, Path]:
    """Output and cache directories shared by all tests here (runs are made once)."""
    root = tmp_path_factory.mktemp("figures")
    return {"out": root / "docs" / "figures", "cache": root / "cache", "report": root / "REPRODUCTION.md"}


def read_csv(path: Path) -> dict[str, np.ndarray]:
    names = path.read_text().splitlines()[0].split(",")
    values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: values[:, k] for k, name in enumerate(names)}


def integral(x: np.ndarray, density: np.ndarray) -> float:
    """Sum of a histogram density over its equal-width bins (bin centres ``x``)."""
    return float(density.sum() * (x[1] - x[0]))


@pytest.mark.parametrize("name", FIGURES)
def test_figure_script(name, smoke):
    assert load_script(name).main(["--smoke", "--out", str(smoke["out"]), "--cache", str(smoke["cache"])]) == 0
    png = smoke["out"] / f"{name}.png"
    assert png.stat().st_size > 5_000 and png.stat().st_size < 250_000  # a picture, small enough to commit
    tables = {}
    for csv, columns in COLUMNS[name].items():
        tables[csv] = table = read_csv(smoke["out"] / f"{csv}.csv")
        assert list(table) == columns
        assert all(np.all(np.isfinite(v)) for v in table.values())
        assert len(next(iter(table.values()))) > 0
    check_values(name, tables, smoke["out"])


def check_values(name: str, t: dict[str, dict[str, np.ndarray]], out: Path) -> None:
    """Physics each figure must show (what holds by construction, a series normalised to start at 1
    or a density integrating to 1, is not asserted: the figures' data are compared with their runs'
    data in test_area_figures_hold_the_runs_data and test_series_figures_hold_the_runs_data)."""
    if name == "fig1":
        assert len(t["fig1"]["spring"]) == 270 and 0.3 < t["fig1"]["near"].mean() < 0.7
    elif name == "fig2":
        f = t["fig2"]
        assert f["lbar_tr1"].min() < 0.1  # the excited spring collapses (paper: below 0.05)
        assert 0.99 < f["Abar_tr1"].min() < 1.0 and f["lbar_nn"].max() > 1.05
    elif name in ("fig3", "fig4"):
        a, b, c = (t[f"{name}{k}"] for k in "abc")
        labels = [k.removeprefix("Abar_") for k in a if k != "time"]
        for label in labels:
            assert 0.75 < a[f"Abar_{label}"].min() < 1.0 and a[f"Abar_{label}"].max() < 1.01  # contractile
            assert np.all(np.abs(c[f"CAA_{label}"]) <= 1.0 + 1e-7)  # |C| <= 1 (Cauchy-Schwarz, up to n/(n-k))
        if name == "fig4":
            s = t["fig4_stability"]
            assert s["As_over_A0"][np.argmin(np.abs(s["pressure"] - 0.1))] == pytest.approx(1.0, abs=1e-3)
            assert np.all(np.diff(s["As_over_A0"]) > 0)  # the steady area grows with the pressure
    elif name == "fig5":
        assert all(v.min() < 0.5 for k, v in t["fig5"].items() if k != "time")  # triangle 0 dips when excited
    elif name == "fig6":
        assert abs(np.median(t["fig6"]["lbar"]) - 1) < 0.05
        assert set(np.unique(t["fig6_events"]["kind_self0_nn1_nnn2"])) <= {0, 1, 2}
    elif name == "fig7":
        f = t["fig7"]
        assert all(np.all(np.abs(f[f"C0{j}"]) <= 1) for j in range(1, 6)) and f["C01"][0] > 0
    elif name == "figS1":
        assert t["figS1a"]["count"].sum() == 270 and len(t["figS1a"]["count"]) == 4
        assert t["figS1b"]["count"].sum() == 180 and len(t["figS1b"]["count"]) == 3
    elif name == "figS2":
        area = t["figS2"]["area"]
        assert area[0] == pytest.approx(fullerene().total_area(), rel=1e-7)  # the ground state at t = 0
        assert area[-1] == pytest.approx(651.08, abs=0.05)  # relaxed at p0 = 0.1 (paper's A0 = 651.36)
    elif name in ("figS3", "figS4"):
        f = t[name]
        assert all(0.98 < f[k].min() < 1.0 for k in f if k.startswith("Abar"))
    elif name == "figS5":
        f = t["figS5"]
        assert f["probability"].sum() == pytest.approx(1.0) and np.argmax(f["probability"]) <= 2
    elif name == "figS6":
        f = t["figS6"]
        for key in ("none", "negative", "positive"):
            assert integral(f["abar0"], f[f"pdf_{key}"]) == pytest.approx(1.0, abs=0.02)
    elif name == "figS7":
        assert all(0 < v.min() and v.max() < 2 for v in t["figS7"].values())
    elif name == "movieM1":
        (movie,) = [p for p in out.iterdir() if p.stem == "movieM1" and p.suffix in (".gif", ".mp4")]
        assert movie.stat().st_size > 10_000
        assert np.all(t["movieM1"]["Abar"] > 0.9) and t["movieM1"]["n_excited"].max() >= 1


def test_figures_command_writes_the_report(smoke, capsys):
    """The command (reusing the runs of the scripts above when they ran first) writes the report."""
    status = cli.main(["figures", "--smoke", "--out", str(smoke["out"]), "--cache", str(smoke["cache"]),
                       "--report", str(smoke["report"])])
    assert status == 0
    printed = capsys.readouterr().out
    assert all(f"] {name}: " in printed for name in FIGURES)  # one progress line per figure
    report = smoke["report"].read_text()
    images = re.findall(r"!\[[^]]*\]\(([^)]+)\)", report)
    assert {Path(i).stem for i in images} >= set(FIGURES)
    assert all((smoke["report"].parent / i).exists() for i in images)  # relative paths that resolve
    verdict = re.compile(r"\| (holds|\*\*does not hold)")
    rows = [line for line in report.splitlines() if line.startswith("| ") and verdict.search(line)]
    total = int(re.search(r"of (\d+) claims hold", report).group(1))
    assert total > 40 and len(rows) == 2 * total  # each claim: summary table and its figure's table
    columns = {len(re.findall(r"(?<!\\)\|", line)) for line in rows}
    assert columns <= {5, 6}  # 4 or 5 cells: no unescaped "|" inside a cell


def test_figures_command_rejects_an_unknown_figure(capsys):
    with pytest.raises(SystemExit):
        cli.main(["figures", "--only", "fig99"])
    assert "fig99" in capsys.readouterr().err


def test_shared_choices_of_the_figures(smoke):
    """Fig. 7's triangles, Fig. 6's spring and the single-excitation measurements (smoke runs,
    reusing the cache): the first spring class responds as measured in the brief (min 0.040 at
    t = 0.32, 0.50 at t = 1, above 0.9 from t = 2.43)."""
    ctx = FigureContext(MODES["smoke"], smoke["out"], RunCache(smoke["cache"], log=lambda line: None))
    net, (j1, j2, j3, j4, j5) = ctx.network, ctx.partners
    r = net.triangle_centroid_distances(0, ctx.steady_positions)
    assert j1 in net.triangle_side_neighbors(0) and j2 in net.triangle_vertex_neighbors(0)
    assert r[j1] < r[j2] < r[j3] < r[j4] < r[j5] == r.max()
    assert net.total_area(ctx.steady_positions) == pytest.approx(651.08, abs=0.01)  # float32 DCD frame
    start, stop = ctx.trace_window
    times, springs = ctx.ensemble("periodic")[0].onsets
    assert ctx.traced_spring in springs[(times >= start) & (times <= stop)]
    response = excitation_response(ctx.single("single-tr1")[0])
    assert response.spring == 3 and net.rest_lengths[3] == pytest.approx(1.2377, abs=1e-4)  # a pentagon spoke
    assert response.l_min == pytest.approx(0.0405, abs=0.001) and response.t_min == pytest.approx(0.32)
    assert response.l_shoulder == pytest.approx(0.50, abs=0.01) and response.shoulder
    assert response.t_90 == pytest.approx(2.43, abs=0.02)


def test_estimates_and_their_rounding():
    assert pm(6.4213, 0.2049) == "6.42 ± 0.20" and pm(0.0123456, 0.00031) == "0.01235 ± 0.00031"
    assert pm(651.0797, 0.0) == "651.08" and pm(float("nan"), 1.0) == "n/a"
    e = estimate([1.0, 1.2, 0.9])
    assert e.mean == pytest.approx(31 / 30) and e.stderr == pytest.approx(np.std([1.0, 1.2, 0.9], ddof=1) / 3**0.5)
    assert e.clearly(+1) and not e.clearly(-1) and not estimate([1.0, -0.1]).clearly(+1)
    assert not estimate([0.1, 0.5]).clearly(+1)  # mean 0.3 is only 1.5 standard errors (0.2) from 0


def report_links(report: Path) -> list[str]:
    """Targets of the Markdown links and images in ``report``, URL-unquoted."""
    return [urllib.parse.unquote(t) for t in re.findall(r"\]\(([^)\s]+)\)", report.read_text())]


@pytest.fixture
def two_figures(monkeypatch):
    """The command restricted to Figs. 1 and S1, which need no runs (a few seconds)."""
    monkeypatch.setattr(command, "FIGURES", ("fig1", "figS1"))


def test_report_goes_into_out_and_nothing_into_the_working_directory(tmp_path, monkeypatch, capsys, two_figures):
    """Run inside a clone with --out elsewhere: the clone's REPRODUCTION.md is left byte for byte,
    nothing else appears there, and the report and the run cache go into --out."""
    clone, out = tmp_path / "clone", tmp_path / "elsewhere" / "figures"
    clone.mkdir()
    sentinel = clone / "REPRODUCTION.md"
    sentinel.write_bytes(b"# The clone's committed report\n\n![fig1](docs/figures/fig1.png)\n")
    before = sentinel.read_bytes()
    monkeypatch.chdir(clone)
    assert cli.main(["figures", "--smoke", "--out", str(out)]) == 0
    assert sentinel.read_bytes() == before
    assert [p.name for p in clone.iterdir()] == ["REPRODUCTION.md"]
    report = out / "REPRODUCTION.md"
    assert "## Fig. 1" in report.read_text() and "## Fig. S1" in report.read_text()
    assert {Path(t).as_posix() for t in report_links(report)} >= {"fig1.png", "fig1.csv", "figS1.png"}
    printed = capsys.readouterr().out
    assert f"runs cached in {out / 'runs'}" in printed and f"wrote {report}" in printed


def test_report_elsewhere_links_relative_to_itself(tmp_path, monkeypatch, two_figures):
    """--report in another folder (given relative to the working directory): the report lands
    there, none in --out, and every link and image resolves from the report's folder."""
    work, out = tmp_path / "work", tmp_path / "out" / "figures"
    work.mkdir()
    monkeypatch.chdir(work)
    assert cli.main(["figures", "--smoke", "--out", str(out), "--report", "../docs/report/REPORT.md"]) == 0
    report = tmp_path / "docs" / "report" / "REPORT.md"
    assert report.is_file() and not (out / "REPRODUCTION.md").exists() and not any(work.iterdir())
    links = report_links(report)
    assert {Path(t).name for t in links} == {"fig1.png", "fig1.csv", "figS1.png", "figS1a.csv", "figS1b.csv"}
    assert all(not Path(t).is_absolute() and (report.parent / t).is_file() for t in links)
    assert (report.parent / links[0]).resolve().parent == out.resolve()


def test_run_cache_key_covers_model_engines_and_run():
    files = [relative for relative, _ in code_files()]
    assert {f.split("/")[0] for f in files} == {"model", "engines", "run"}
    assert {"model/network.py", "engines/__init__.py", "run/runner.py", "run/scenes/nonperiodic.toml"} <= set(files)
    assert files == sorted(files) and code_digest() == code_digest()


def raw_rows(run) -> np.ndarray:
    """The rows of the run's area.csv (of its replica, for a replica of a run with several)."""
    rows = np.genfromtxt(run.dir / "area.csv", delimiter=",", names=True)
    return rows if run.replica is None else rows[rows["replica"] == run.replica]


# --- the figure data against the runs they come from --------------------------------------------
#: The figure CSVs hold 8 significant digits (%.8g).
CSV_RTOL = 1e-7


def raw_area(run) -> np.ndarray:
    """The run's (or replica's) area.csv read here (not through RunData): (rows,) float64 area column."""
    return raw_rows(run)["area"]


def direct_autocorrelation(x: np.ndarray, max_lag: int) -> np.ndarray:
    """Eq. (11) by its definition, a plain sum per lag (the package uses an FFT)."""
    d = x - x.mean()
    return np.array([np.dot(d[k:], d[: d.size - k]) / (d.size - k) for k in range(max_lag + 1)]) / np.mean(d * d)


@pytest.mark.parametrize(("name", "scenes"), [("fig3", {"periodic": "periodic", "non-periodic": "nonperiodic"}),
                                              ("fig4", {"negative": "feedback-negative",
                                                        "positive": "feedback-positive"})])
def test_area_figures_hold_the_runs_data(smoke, name, scenes):
    """After the scripts above: (a) is seed 1's area.csv over its t = 0 area, (b)'s density has
    the pooled series' mean and spread, (c) is Eq. (11) summed directly and averaged over the
    seeds."""
    ctx = FigureContext(MODES["smoke"], smoke["out"], RunCache(smoke["cache"], log=lambda line: None))
    a, b, c = (read_csv(smoke["out"] / f"{name}{k}.csv") for k in "abc")
    for label, scene in scenes.items():
        runs = ctx.ensemble(scene)
        area = raw_area(runs[0])
        n = len(a["time"])
        np.testing.assert_allclose(a[f"Abar_{label}"], area[:n] / area[0], rtol=CSV_RTOL)
        dt = runs[0].scene.output.interval
        burn = int(round(ctx.burn_in(scene) / dt))
        series = [raw_area(r)[burn:] / raw_area(r)[0] for r in runs]
        pooled = np.concatenate(series)
        width = b[f"Abar_{label}"][1] - b[f"Abar_{label}"][0]
        density = b[f"pdf_{label}"]
        # the density over its own sum: the bin width from the %.8g centres is off by up to 1e-4 relative
        mean = np.sum(b[f"Abar_{label}"] * density) / np.sum(density)
        # each seed's histogram weighs its samples by 1/n_r; the seeds' series have equal lengths here
        assert len({len(s) for s in series}) == 1
        assert mean == pytest.approx(pooled.mean(), abs=width / 2)
        spread = np.sqrt(np.sum((b[f"Abar_{label}"] - mean) ** 2 * density) / np.sum(density))
        assert spread == pytest.approx(pooled.std(), abs=width)
        max_lag = len(c["tau"]) - 1
        expected = np.mean([direct_autocorrelation(s, max_lag) for s in series], axis=0)
        np.testing.assert_allclose(c[f"CAA_{label}"], expected, rtol=1e-6, atol=1e-7)




def test_series_figures_hold_the_runs_data(smoke):
    """Fig. 2's bar-l of the excited spring (the one events.csv names) and bar-A are the single
    run's area.csv over its t = 0 values; Fig. 5's bar-a_0 is seed 1's triangle 0 over its t = 0
    area, at the same times, for both feedbacks."""
    ctx = FigureContext(MODES["smoke"], smoke["out"], RunCache(smoke["cache"], log=lambda line: None))
    fig2 = read_csv(smoke["out"] / "fig2.csv")
    for tr, scene in ((1, "single-tr1"), (3, "single-tr3")):
        run = ctx.single(scene)[0]
        rows = raw_rows(run)
        with open(run.dir / "events.csv") as handle:
            spring = int(handle.read().splitlines()[1].split(",")[1])  # the first action: its excitation
        n = len(fig2["time"])
        np.testing.assert_allclose(fig2["time"], rows["time"][:n], atol=1e-9)
        length = rows[f"l_{spring}"]
        np.testing.assert_allclose(fig2[f"lbar_tr{tr}"], length[:n] / length[0], rtol=CSV_RTOL)
        np.testing.assert_allclose(fig2[f"Abar_tr{tr}"], rows["area"][:n] / rows["area"][0], rtol=CSV_RTOL)
    fig5 = read_csv(smoke["out"] / "fig5.csv")
    for mode in ("negative", "positive"):
        rows = raw_rows(ctx.ensemble(f"feedback-{mode}")[0])
        at = np.searchsorted(rows["time"], fig5["time"] - 1e-9)
        np.testing.assert_allclose(rows["time"][at], fig5["time"], atol=1e-6)
        np.testing.assert_allclose(fig5[f"abar0_{mode}"], rows["a_0"][at] / rows["a_0"][0], rtol=CSV_RTOL)


def test_replicas_are_the_ensembles_timelines(smoke):
    """An ensemble run of R replicas gives R timelines (smoke: 2 seeds x 2 replicas): each
    replica's onsets are its own schedule (:func:`replica_onsets`, stepped to dt) and its columns
    are its own rows of area.csv, and replica 0 of seed 1 has the schedule of a single run of seed 1."""
    ctx = FigureContext(MODES["smoke"], smoke["out"], RunCache(smoke["cache"], log=lambda line: None))
    timelines = ctx.ensemble("nonperiodic")
    assert [(t.seed, t.replica) for t in timelines] == [(1, 0), (1, 1), (2, 0), (2, 1)]
    single = excitation_onsets(load_scene("nonperiodic", ["run.seed=1", "run.duration=60.0"]), 270)
    for timeline in timelines:
        expected = replica_onsets(timeline.scene, 270)[timeline.replica]
        expected = expected[expected[:, 0] < timeline.summary["final_time"]]
        times, springs = timeline.onsets
        np.testing.assert_array_equal(springs, expected[:, 1])
        np.testing.assert_allclose(times, expected[:, 0], atol=0.0051)
        rows = raw_rows(timeline)
        assert set(timeline.table) == set(rows.dtype.names) - {"replica"}
        for name in timeline.table:
            np.testing.assert_array_equal(timeline.table[name], rows[name])
    np.testing.assert_array_equal(timelines[0].onsets[1], single[single[:, 0] < 60.0, 1])
    assert not np.array_equal(timelines[0].onsets[1][:20], timelines[1].onsets[1][:20])
