#!/usr/bin/env bash
# One-off GPU check of the windowed engine, openmm_shell.engines.windowed.WindowedEngine
# (docs/ensembles.md, "GPU check"): run once on a machine with an NVIDIA GPU and OpenMM's CUDA
# platform, from the repository root:
#
#     bash examples/gpu_check.sh            # about 5-10 minutes on one H100 (mostly building Systems)
#
# 1. correctness: 16 replicas with different excitations and negative feedback, 2000 steps on
#    CUDA (double, mixed, single) against the same engine on Reference (max |dx| / max |x|);
# 2. speed: replica-steps per second for R = 10^3 ... 3x10^4 on CUDA (mixed, double), 2 window
#    slots per bond or all windows loaded at once (slots None), with the deviation of the first
#    4 replicas from the NumPy reference (openmm_shell.tools.bench_replicas.benchmark_replicas).
# Target (docs/ensembles.md): >= 10^7 replica-steps/s with R >= 10^4 on one GPU.
set -euo pipefail
python -c "import openmm_shell" 2>/dev/null || python -m pip install -q --no-deps -e .
python - <<'PY'
import time
import numpy as np
import openmm as mm
from openmm_shell.engines.windowed import WindowedEngine
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.integrator import PressureFeedback
from openmm_shell.model.network import fullerene
from openmm_shell.run.build import equilibrate
from openmm_shell.run.scenes import load_scene
from openmm_shell.run.schedules import replica_onsets
from openmm_shell.tools.bench_replicas import benchmark_replicas

names = [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]
print("OpenMM", mm.__version__, "platforms:", ", ".join(names))
if "CUDA" not in names:
    raise SystemExit("no CUDA platform: install OpenMM's CUDA plugin (pip install 'openmm[cuda12]')")

network = fullerene()
scene = load_scene({"pressure": {"feedback": "negative"}, "excitations": {"mode": "nonperiodic"},
                    "run": {"replicas": 16, "duration": 25.0}})
start, _ = equilibrate(scene, network)
feedback = PressureFeedback("negative", 0.1, network.total_area(start), 1100.0)
timelines = [ExcitationTimeline.from_onsets(o, 1.0, 0.01) for o in replica_onsets(scene, network.n_springs)]

def final_positions(platform, properties):
    engine = WindowedEngine(network, 16, mm.Platform.getPlatformByName(platform), properties, feedback=feedback,
                            timelines=timelines, chunk_steps=300)
    engine.set_state(start)
    engine.step(2000)
    return engine.positions(), engine.pressures()

x_ref, p_ref = final_positions("Reference", {})
for precision in ("double", "mixed", "single"):
    x, p = final_positions("CUDA", {"Precision": precision})
    print(f"CUDA {precision:6s} vs Reference after 2000 steps: max rel dx {np.max(np.abs(x - x_ref)) / np.max(np.abs(x_ref)):.2e}, "
          f"max rel dp {np.max(np.abs(p - p_ref) / p_ref):.2e}")

print(f"{'precision':9s} {'R':>6s} {'steps':>6s} {'slots':>5s} {'uploads':>7s} {'replica-steps/s':>16s} "
      f"{'NumPy':>10s} {'dev vs NumPy':>12s} {'9e7 wall':>9s}")
# R x steps = 9e7 for R >= 10^4: the paper's whole statistics workload in one Context.
for precision, replicas, steps, slots in (("mixed", 1000, 2000, 2), ("mixed", 10000, 9000, 2),
                                          ("mixed", 10000, 9000, None), ("mixed", 30000, 3000, None),
                                          ("double", 10000, 9000, None)):
    began = time.perf_counter()
    row, = benchmark_replicas([replicas], ["CUDA"], steps, precision=precision, slots=slots)
    print(f"{precision:9s} {replicas:6d} {steps:6d} {row['slots']:5d} {row['window_uploads']:7d} "
          f"{row['replica_steps_per_second']:16,.0f} {row['numpy_replica_steps_per_second']:10,.0f} "
          f"{row['max_relative_deviation']:12.1e} {9e7 / row['replica_steps_per_second']:8.1f}s"
          f"   ({time.perf_counter() - began:.0f} s with setup)", flush=True)
PY
