"""Golden outputs: every built-in scene, shortened, for R = 1 (with and without a trajectory)
and R = 3, run through ``openmm-shell run`` on the Reference platform, must give the files
recorded in ``tests/golden/outputs.json`` byte for byte (area.csv, events.csv, topology.pdb,
trajectory.dcd by SHA-256) and the same summary values.

The digests were recorded with OpenMM 8.6.1 and NumPy 2.4 before the package was rearranged
into engines (issue 10); they pin the numerics of the Reference platform, so the test skips
with a reason under other versions. Summary keys added since then are listed in
:data:`ADDED_KEYS` (README, "Run directories"). Record again with
``python tests/test_golden.py --record`` only after a deliberate change of the numbers.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import openmm
import pytest

from openmm_shell.cli import main

GOLDEN = Path(__file__).parent / "golden" / "outputs.json"
SCENES = ("pressure-step", "single-tr1", "single-tr3", "single-p005", "single-K2", "single-m2", "periodic",
          "nonperiodic", "feedback-negative", "feedback-positive")
#: Short runs: a little equilibration (none for the pressure step), a few excitations.
SHORT = ["run.duration=6.0", "run.checkpoint_interval=2.5", "run.checkpoint_wall=0.0", "output.triangles=[0, 7]"]
VARIANTS = {"R1": [], "R1-trajectory": ["output.trajectory_interval=0.5"], "R3": ["run.replicas=3"]}
#: The engine each variant ran on when the outputs were recorded (then the default of its R).
RECORDED_ENGINES = {"R1": "per-event", "R1-trajectory": "per-event", "R3": "windowed"}
FILES = ("area.csv", "events.csv", "topology.pdb", "trajectory.dcd")
#: Summary values that depend on the machine's speed or the installed versions.
UNTIMED = ("steps_per_second", "replica_steps_per_second", "wall_seconds", "versions", "scene")
#: Summary keys added after the golden outputs were recorded.
ADDED_KEYS = {"engine", "replicas", "replica_steps", "replica_steps_per_second", "final_area", "steady_state"}


def cases() -> list[tuple[str, list[str]]]:
    out = []
    for scene in SCENES:
        equilibrate = [] if scene == "pressure-step" else ["run.equilibrate=2.0"]
        for variant, extra in VARIANTS.items():
            out.append((f"{scene}/{variant}", [scene, *equilibrate, *SHORT, *extra]))
    return out


def produce(args: list[str], out: Path) -> dict:
    """Run one case through the CLI into ``out``; its file digests and untimed summary values."""
    scene, *overrides = args
    argv = ["run", scene, "--out", str(out), "--quiet", "--platform", "Reference"]
    assert main(argv + [a for o in overrides for a in ("--set", o)]) == 0
    digests = {name: hashlib.sha256((out / name).read_bytes()).hexdigest()
               for name in FILES if (out / name).exists()}
    summary = json.loads((out / "summary.json").read_text())
    return {"files": digests, "summary": {k: v for k, v in summary.items() if k not in UNTIMED},
            "summary_keys": sorted(summary)}


def recorded_versions() -> dict[str, str]:
    return {"openmm": openmm.__version__, "numpy": ".".join(np.__version__.split(".")[:2])}


@pytest.fixture(scope="module")
def golden() -> dict:
    data = json.loads(GOLDEN.read_text())
    if data["versions"] != recorded_versions():
        pytest.skip(f"golden outputs recorded with {data['versions']}, here {recorded_versions()}")
    return data["cases"]


@pytest.mark.parametrize(("case", "args"), cases(), ids=[c for c, _ in cases()])
def test_golden_outputs_byte_identical(golden, case, args, tmp_path):
    """Reference platform, double precision, on the engine each case was recorded with."""
    engine = RECORDED_ENGINES[case.split("/")[1]]
    got, want = produce([*args, f"integrator.engine=\"{engine}\""], tmp_path), golden[case]
    assert got["files"] == want["files"]
    assert set(got["summary_keys"]) - set(want["summary_keys"]) <= ADDED_KEYS
    assert set(want["summary_keys"]) <= set(got["summary_keys"])
    assert {k: got["summary"][k] for k in want["summary"]} == want["summary"]


if __name__ == "__main__" and sys.argv[1:] == ["--record"]:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        recorded = {case: produce(args, Path(tmp) / case) for case, args in cases()}
    GOLDEN.write_text(json.dumps({"versions": recorded_versions(), "cases": recorded}, indent=1) + "\n")
    print(f"recorded {len(recorded)} cases in {GOLDEN}")
