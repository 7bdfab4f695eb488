"""``bench`` and the trade-off's dt ladder on tiny settings (Reference platform), asserting
properties of their numbers that do not depend on the machine's speed: the bench table's
ratios and flags, the ladder's error growing with dt (the friction leapfrog is first order)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from openmm_shell import native
from openmm_shell.cli import main
from openmm_shell.model.network import fullerene
from openmm_shell.tools.simulate import ON_DEVICE, stiffest_spring
from openmm_shell.tools.tradeoff_measure import GOLD_PHYSICS, Lengths, ladder_rows, measure

WORKLOADS = ["plain", "logging", "excitations", "excitations + logging", "feedback", "feedback + logging",
             "feedback + excitations", "feedback + excitations + logging"]


def test_bench_table_on_tiny_settings(tmp_path, capsys):
    assert main(["bench", "--out", str(tmp_path), "--steps", "20", "--repeats", "1", "--warmup", "5",
                 "--platforms", "Reference"]) == 0
    with open(tmp_path / "bench.csv") as handle:
        rows = list(csv.DictReader(handle))
    engines = [("NumPy", "numpy"), ("per-event", "Reference")] + ([("native", "Reference")] if native.AVAILABLE else [])
    plain = [("compiled loop", "none (C++)")] if native.AVAILABLE else []  # the yardstick: no excitations or logging
    assert [(r["workload"], r["engine"], r["platform"], r["precision"]) for r in rows] == \
        [(w, e, p, "double") for w in WORKLOADS
         for e, p in engines + (plain if w in ("plain", "feedback") else [])]
    for r in rows:
        assert [r[k] == "True" for k in ("feedback", "excitations", "logging")] == \
            [k in r["workload"] for k in ("feedback", "excitations", "logging")]
        rate, numpy_rate = float(r["steps_per_second"]), float(r["numpy_steps_per_second"])
        assert np.isfinite(rate) and rate > 0
        assert float(r["ratio"]) == pytest.approx(rate / numpy_rate, rel=1e-12)
        if r["engine"] == "NumPy":
            assert rate == numpy_rate and float(r["ratio"]) == 1.0 and float(r["cpu_ratio"]) == 1.0
    assert "| feedback + excitations + logging | per-event | Reference | double |" in capsys.readouterr().out


def test_bench_quick_times_two_workloads_with_progress(tmp_path, capsys):
    """--quick: the plain and the full workload, 2 x 300 steps after 50, a progress bar on stderr,
    and a table naming engine, platform and precision."""
    assert main(["bench", "--quick", "--out", str(tmp_path), "--platforms", "Reference"]) == 0
    captured = capsys.readouterr()
    with open(tmp_path / "bench.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert list(dict.fromkeys(r["workload"] for r in rows)) == ["plain", "feedback + excitations + logging"]
    assert {r["platform"] for r in rows} <= {"numpy", "Reference", "none (C++)"}
    assert "median of 2 x 300 steps after 50" in captured.out
    assert "| workload | engine | platform | precision |" in captured.out
    assert "bench: 100%" in captured.err


def test_dt_ladder_error_grows_with_dt():
    """Against the gold run (dt = 0.0025), the single-excitation trace's error, the area trace's
    and the steady area's grow with dt: about doubling per doubling (first order)."""
    network = fullerene()
    lengths = Lengths(relax=20.0, trace=2.0, nonperiodic=30.0, seeds=2, variants=2.0, timing=0.5)
    positions = network.positions
    spring = stiffest_spring(network, positions)
    gold = measure(network, GOLD_PHYSICS, ON_DEVICE, lengths, spring)
    assert gold.error is None
    rows = ladder_rows(network, gold, [("per-event", "Reference", "double")], [0.005, 0.01, 0.02, 0.04], lengths,
                       spring)
    assert [r["dt"] for r in rows] == [0.005, 0.01, 0.02, 0.04] and {r["status"] for r in rows} == {"stable"}
    for key in ("trace_error", "area_trace_error", "steady_error"):
        errors = np.array([r[key] for r in rows])
        assert np.all(errors > 0) and np.all(np.diff(errors) > 0), (key, errors)
    trace = np.array([r["trace_error"] for r in rows])
    assert np.all((trace[1:] / trace[:-1] > 1.5) & (trace[1:] / trace[:-1] < 3.5)), trace
