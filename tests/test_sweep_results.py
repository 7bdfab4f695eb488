"""The observables of a sweep point, on synthetic run directories whose answers are known: an AR(1)
area series has C_AA(k dt) = phi^k exactly, so tau_c = -dt / ln(phi); and the reported error of
tau_c must match the scatter of tau_c over independent series. No OpenMM run happens here."""

import csv
import json

import numpy as np
import pytest
from scipy import stats

from openmm_shell.run.scenes import dump_scene, load_scene
from openmm_shell.sweep.results import OBSERVABLES, STEADY_STATE, point_observables, results_table, write_timings
from openmm_shell.sweep.spec import read_sweep

TAU, DT, STEADY = 4.0, 0.5, 650.0


def ar1(rng, n, tau=TAU, dt=DT):
    """(n,) AR(1) series of unit variance with correlation exp(-dt / tau) per sample."""
    phi = np.exp(-dt / tau)
    noise = rng.standard_normal(n) * np.sqrt(1 - phi**2)
    x = np.empty(n)
    x[0] = rng.standard_normal()
    for i in range(1, n):
        x[i] = phi * x[i - 1] + noise[i]
    return x


def fake_run(path, areas, excited, replicas=1):
    """A completed run directory: scene.toml (of R replicas), summary.json and area.csv of (R, S)
    areas and counts."""
    path.mkdir(parents=True)
    (path / "scene.toml").write_text(dump_scene(load_scene("pressure-step", [f"run.replicas={replicas}"])))
    (path / "summary.json").write_text(json.dumps({"status": "completed", "steady_area": STEADY}))
    lines = ["time,replica,area,pressure,n_excited" if replicas > 1 else "time,area,pressure,n_excited"]
    for s in range(areas.shape[1]):
        for r in range(replicas):
            rep = f"{r}," if replicas > 1 else ""
            lines.append(f"{s * DT!r},{rep}{float(areas[r, s])!r},0.1,{int(excited[r, s])}")
    (path / "area.csv").write_text("\n".join(lines) + "\n")


def test_moments_and_counts_match_numpy_and_scipy(tmp_path):
    rng = np.random.default_rng(5)
    n = 4000
    areas = STEADY * (1 + 0.005 * ar1(rng, n) + 0.01 * rng.standard_normal(n) ** 2)[None, :]
    excited = rng.integers(0, 6, size=(1, n))
    fake_run(tmp_path / "run", areas, excited)
    discard = 100.0  # drops the rows at t < 100, i.e. the first 200
    got = point_observables(tmp_path / "run", discard, blocks=8)
    a_bar = areas[0, 200:] / STEADY
    assert got["steady_area"] == STEADY
    assert got["mean_A_bar"] == pytest.approx(a_bar.mean(), rel=1e-12)
    assert got["std_A_bar"] == pytest.approx(a_bar.std(), rel=1e-10)
    assert got["skewness_A_bar"] == pytest.approx(stats.skew(a_bar), rel=1e-8)
    assert got["skewness_A_bar"] > 1.0  # the squared noise skews it to the right
    assert got["mean_n_excited"] == pytest.approx(excited[0, 200:].mean(), rel=1e-12)
    assert got["max_n_excited"] == excited[0, 200:].max()
    assert list(got) == [*OBSERVABLES, STEADY_STATE]
    assert got[STEADY_STATE] == "not checked"  # fake_run's summary.json has no steady_state record
    for settled, shown in ((True, "settled"), (False, "not settled"), (None, "not checked")):
        summary = json.loads((tmp_path / "run" / "summary.json").read_text())
        summary["steady_state"] = {"settled": settled}
        (tmp_path / "run" / "summary.json").write_text(json.dumps(summary))
        assert point_observables(tmp_path / "run", discard, blocks=8)[STEADY_STATE] == shown


def test_tau_c_and_its_error_are_honest(tmp_path):
    """Over 16 independent series of 1000 decay times each: the mean tau_c is within 3 standard
    errors of tau = 4, and the mean reported error matches the scatter of the estimates (a fit's
    own standard error, about 40 times too small, would fail this)."""
    rng = np.random.default_rng(11)
    taus, errors = [], []
    for k in range(16):
        fake_run(tmp_path / f"r{k}", STEADY * (1 + 0.01 * ar1(rng, 8000))[None, :], np.zeros((1, 8000), int))
        got = point_observables(tmp_path / f"r{k}", 0.0, blocks=8)
        taus.append(got["tau_c"])
        errors.append(got["tau_c_err"])
    taus, errors = np.array(taus), np.array(errors)
    scatter = taus.std(ddof=1)
    assert abs(taus.mean() - TAU) < 3 * scatter / 4 + 0.05 * TAU  # the 1/e window biases the fit a little
    assert 0.5 < errors.mean() / scatter < 2.0


def test_ensemble_rows_are_pooled(tmp_path):
    """An ensemble's area.csv (replica column): moments pooled over replicas, tau_c their mean."""
    rng = np.random.default_rng(2)
    series = np.array([ar1(rng, 3000), ar1(rng, 3000)])
    areas = STEADY * (1 + 0.01 * series)
    counts = rng.integers(0, 3, size=(2, 3000))
    fake_run(tmp_path / "ens", areas, counts, replicas=2)
    fake_run(tmp_path / "one", areas[:1], counts[:1])
    pooled = point_observables(tmp_path / "ens", 0.0, 4)
    single = point_observables(tmp_path / "one", 0.0, 4)
    assert pooled["mean_A_bar"] == pytest.approx((areas / STEADY).mean(), rel=1e-12)
    assert pooled["std_A_bar"] == pytest.approx((areas / STEADY).std(), rel=1e-10)
    assert pooled["max_n_excited"] == counts.max()
    assert single["mean_A_bar"] == pytest.approx((areas[0] / STEADY).mean(), rel=1e-12)
    assert 2.5 < pooled["tau_c"] < 6.0 and pooled["tau_c"] != single["tau_c"]


def test_results_table_order_and_columns(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nscene = "nonperiodic"\nseeds = [2, 1]\n[sweep.set]\n"integrator.platform" = '
                    '"Reference"\n[sweep.vary]\n"pressure.value" = [0.1, 0.05]\n')
    sweep = read_sweep(path)
    names = [p.name for p in sweep.points]
    observed = {**dict.fromkeys(OBSERVABLES, 1.5), STEADY_STATE: "not settled"}
    outcomes = {names[3]: {"status": "failed", "reason": "area 1e9 > 3000 at t = 2"},
                names[0]: {"status": "completed", "observables": observed, "wall_seconds": 9.0}}
    lines = results_table(sweep, dict(reversed(outcomes.items()))).splitlines()
    assert lines[0] == ("pressure.value,seed,steady_area,mean_A_bar,std_A_bar,skewness_A_bar,tau_c,tau_c_err,"
                        "mean_n_excited,max_n_excited,steady_state,status,reason,dir")
    assert [line.split(",")[:2] for line in lines[1:]] == [["0.1", "2"], ["0.1", "1"], ["0.05", "2"], ["0.05", "1"]]
    assert lines[1].startswith("0.1,2," + ",".join(["1.5"] * 8) + ",not settled,completed,,")
    assert ",failed,area 1e9 > 3000 at t = 2," in lines[4] and ",missing,not run," in lines[2]
    assert "9.0" not in "".join(lines)  # no timings


def test_timings_keep_the_session_that_ran_a_point_on_a_rerun(tmp_path):
    """A second invocation that finds every point finished says ran = no, and keeps the first
    session's from_step, session_seconds and worker (the run's wall_seconds come from summary.json)."""
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nscene = "nonperiodic"\n[sweep.vary]\n"pressure.value" = [0.1, 0.05]\n')
    sweep = read_sweep(path)
    first = {p.name: {"status": "completed", "ran": "yes", "from_step": k * 100, "session_seconds": 2.5 + k,
                      "wall_seconds": 7.0 + k, "steps_per_second": 900.0, "worker": f"host:{k}"}
             for k, p in enumerate(sweep.points)}
    write_timings(sweep, tmp_path, first)
    rerun = {name: {**o, "ran": "no", "from_step": None, "session_seconds": None, "worker": "host:99"}
             for name, o in first.items()}
    write_timings(sweep, tmp_path, rerun)
    with open(tmp_path / "timings.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["ran"] for r in rows] == ["no", "no"]
    assert [(r["from_step"], r["session_seconds"], r["worker"], r["wall_seconds"]) for r in rows] == \
        [("0", "2.5", "host:0", "7.0"), ("100", "3.5", "host:1", "8.0")]
