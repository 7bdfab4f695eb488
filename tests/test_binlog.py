"""Binary per-triangle and per-spring logs of big shells: the appendable .npy format (chunks,
header count, torn tails, truncation on resume), a run that switches to it above BINARY_VALUES
(its areas add up to area.csv's), and SIGKILL + resume giving the uninterrupted files byte for
byte (Reference platform)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from openmm_shell.cli import main
from openmm_shell.run import binlog
from openmm_shell.run.binlog import HEADER_BYTES, BinaryLog, header_rows, read_binary_log

#: A 642-vertex icosphere logging every triangle and spring: 3200 values per row, binary logs.
SCENE = ["run.equilibrate=1.0", "run.duration=30.0", "run.checkpoint_interval=2.0", "run.checkpoint_wall=0.0",
         "output.interval=0.1", "output.springs=all", "output.triangles=all", "integrator.platform=Reference"]
OUTPUTS = ("area.csv", "events.csv", "triangle_areas.npy", "spring_lengths.npy")


def test_records_chunks_and_torn_tail(tmp_path, monkeypatch):
    monkeypatch.setattr(binlog, "CHUNK_BYTES", 3 * (8 + 8 * 2 * 3))  # a chunk of 3 records
    path = tmp_path / "log.npy"
    log = BinaryLog(path, replicas=2, count=3)
    for i in range(7):
        log.append(0.5 * i, np.arange(6.0).reshape(2, 3) + i)
        assert header_rows(path) == 3 * ((i + 1) // 3)  # counted a chunk at a time
    assert log.size() == HEADER_BYTES + 7 * 56 and header_rows(path) == 7
    log.close()
    with open(path, "ab") as handle:  # a torn chunk after the counted rows
        handle.write(b"\x00" * 30)
    records = read_binary_log(path)
    np.testing.assert_array_equal(records["time"], 0.5 * np.arange(7))
    np.testing.assert_array_equal(records["values"][4], np.arange(6.0).reshape(2, 3) + 4)
    assert np.load(path).shape == (7,)
    resumed = BinaryLog(path, 2, 3, resume_bytes=HEADER_BYTES + 4 * 56 + 10)  # cut to 4 whole records
    resumed.append(9.0, np.zeros((2, 3)))
    resumed.close()
    np.testing.assert_array_equal(np.load(path)["time"], [0.0, 0.5, 1.0, 1.5, 9.0])


def _run(out: Path) -> list[str]:
    return ["run", "icosphere", "--out", str(out), "--overwrite", "--quiet"] + [a for s in SCENE for a in ("--set", s)]


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("whole")
    assert main(_run(out)) == 0
    return out


def test_big_shell_logs_go_to_binary_files(whole):
    header = (whole / "area.csv").read_text().splitlines()[0]
    assert header == "time,area,pressure,n_excited"
    rows = np.loadtxt(whole / "area.csv", delimiter=",", skiprows=1)
    areas, lengths = read_binary_log(whole / "triangle_areas.npy"), read_binary_log(whole / "spring_lengths.npy")
    assert areas["values"].shape == (301, 1, 1280) and lengths["values"].shape == (301, 1, 1920)
    np.testing.assert_array_equal(areas["time"], rows[:, 0])
    np.testing.assert_allclose(areas["values"][:, 0].sum(axis=1), rows[:, 1], rtol=1e-12)
    assert 0.5 < lengths["values"][-1].mean() / 1.388 < 2.0  # swollen springs, in range


def test_sigkill_then_resume_gives_the_same_binary_logs(whole, tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "openmm_shell.cli", *_run(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    for target in (150,):
        while proc.poll() is None and _rows(out / "area.csv") < target:
            time.sleep(0.005)
        assert proc.poll() is None, "the run ended before its kill point"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for name in ("triangle_areas.npy", "spring_lengths.npy"):
            assert read_binary_log(out / name).shape[0] <= _rows(out / "area.csv")  # only whole, counted rows
        proc = subprocess.Popen([sys.executable, "-m", "openmm_shell.cli", "resume", str(out), "--quiet"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    for name in OUTPUTS:
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name


def _rows(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n") - 1
    except FileNotFoundError:
        return 0
