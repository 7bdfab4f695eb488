#!/usr/bin/env bash
# The GPU check of the native plugin (docs/gpu.md; DEVELOPERS.md, "The GPU check"): on a machine with an
# NVIDIA GPU, from the repository root,
#
#     bash examples/gpu_check.sh [OUT]          # OUT defaults to $OUT, else gpu_check/
#
# 1. installs OpenMM 8.6.1 with its CUDA platform (openmm-cuda-13) and the package's other wheels,
#    from .whl/ when that folder holds wheels (for a machine without a package index;
#    DEVELOPERS.md says which wheels to put there), else from PyPI;
# 2. builds the plugin against that OpenMM, so that its CUDA kernels are built (GPU_STATUS says);
# 3. runs `openmm-shell bench --gpu CUDA` (openmm_shell/tools/bench_gpu.py): CUDA against Reference in
#    double, mixed and single precision; replica-steps/s of R = 10^3, 10^4, 10^5 (native; windowed
#    to 10^4) in mixed and double; one icosphere shell of 655,362 and of 2,621,442 vertices (native,
#    per-event); one table, OUT/gpu_check.md, and the log OUT/gpu_check.log.
# Rows that would start after 420 s are skipped (and say so), so that the whole check fits a
# 10-minute command. Targets on one H100: >= 10^8 replica-steps/s with R >= 10^4 in mixed precision;
# one 10^6-vertex shell at >= 2000 steps/s.
# python3 -P: import the installed package, not the source tree of the current folder.
set -euo pipefail
OUT="${1:-${OUT:-gpu_check}}"
mkdir -p "$OUT"
SITE=/tmp/openmm-shell-site
export PYTHONPATH="$SITE${PYTHONPATH:+:$PYTHONPATH}" PATH="$SITE/bin:$PATH" PYTHONUNBUFFERED=1
began=$(date +%s)
if ls .whl/*.whl >/dev/null 2>&1; then
    python3 -m pip install -q --no-index --no-deps --no-compile --upgrade --target "$SITE" .whl/*.whl
else
    python3 -m pip install -q --upgrade --target "$SITE" 'openmm==8.6.1' 'openmm-cuda-13==8.6.1' 'swig==4.5.0' \
        mdtraj meshio tomli-w
fi
# OpenMM's CUDA platform loads NVRTC and cuFFT from the nvidia-* Python packages.
NVIDIA_LIBS=$(python3 -c 'import glob, os, sys; print(":".join(sorted({os.path.dirname(p) for b in sys.path
    for p in glob.glob(os.path.join(b, "nvidia", "**", "lib", "lib*.so*"), recursive=True)})))')
export LD_LIBRARY_PATH="$NVIDIA_LIBS${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
python3 -P -c 'import openmm as mm; print("OpenMM", mm.__version__, [mm.Platform.getPlatform(i).getName()
    for i in range(mm.Platform.getNumPlatforms())], mm.Platform.getPluginLoadFailures())'
python3 -m pip install -q --no-build-isolation --no-deps --upgrade --target "$SITE" . 2>&1 | tail -5
cat "$SITE/openmm_shell/native/GPU_STATUS"
python3 -P -c 'from openmm_shell import native; print("native kernels:", native.PLATFORMS, native.GPU_UNAVAILABLE)'
echo "install and build: $(( $(date +%s) - began )) s"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader || true
python3 -P -m openmm_shell.cli bench --gpu "${GPU_PLATFORM:-CUDA}" --out "$OUT" 2>&1 | grep -v "^WARNING: Using" | tee "$OUT/gpu_check.log"
echo "total: $(( $(date +%s) - began )) s"
