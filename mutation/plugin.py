"""Mutation score of the native plugin's kernels (docs/testing.md): hand-made mutants of each kernel
file, each compiled into a build of the C++ tests and run against them (CTest).

Each mutant replaces one snippet of one file by a plausible mistake (an operator, an index, a
bound, a factor of the model's equations). A mutant is *killed* when a C++ test fails (or the
run crashes), *survives* when every test passes; one that does not compile is not counted. The
source is restored after each mutant, also when the run is interrupted.

Usage, from the repository root, with the package's venv active:

    python mutation/plugin.py [--build build/mutation] [--only FILE_SUBSTRING]

The first run configures ``--build`` with ``-DOPENMM_SHELL_BUILD_TESTS=ON`` (about a minute); each
mutant then rebuilds one library and runs the tests (10-30 s on 2 cores). The table printed at the
end (score per file) is the one in docs/testing.md.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PLUGIN = ROOT / "plugin"

#: (file under plugin/, snippet, its mutation, what the mutant gets wrong). A snippet must occur
#: exactly once in its file.
REFERENCE_INTEGRATOR = "platforms/reference/src/ReferenceIntegrateFrictionLeapfrogStepKernel.cpp"
CPU_INTEGRATOR = "platforms/cpu/src/CpuIntegrateFrictionLeapfrogStepKernel.cpp"
CPU_BATCH = "platforms/cpu/src/CpuShellBatch.cpp"
CPU_STEPS = "platforms/cpu/src/CpuShellBatchSteps.cpp"
COMMON_FORCE = "platforms/common/src/CommonCalcShellForceKernel.cpp"
NOISE = "openmmapi/include/internal/ShellNoise.h"
LEAPFROG = "openmmapi/include/internal/ShellLeapfrog.h"
SPRINGS = "platforms/common/src/kernels/shellSprings.cc"
PRESSURE = "platforms/common/src/kernels/shellPressure.cc"
REFERENCE_FORCE = "platforms/reference/src/ReferenceShellForce.cpp"
LAWS = "openmmapi/include/internal/ShellLaws.h"
WINDOWS = "openmmapi/include/internal/ShellWindows.h"
LAYOUT = "openmmapi/src/ShellLayout.cpp"
MUTANTS: list[tuple[str, str, str, str]] = [
    # The host kernels' laws (ShellLaws.h: the Reference kernel and every lane of the CPU batch).
    (LAWS, "energy = 0.25*stiffness*restLength*restLength*x3*x;", "energy = 0.5*stiffness*restLength*restLength*x3*x;",
     "cubic spring energy twice too large"),
    (LAWS, "dEdR = stiffness*restLength*x3;", "dEdR = stiffness*x3;",
     "cubic spring force without its factor l_eq (Eq. 8)"),
    (LAWS, "double x = r/restLength-1;", "double x = r/restLength+1;", "cubic strain of the wrong sign"),
    (LAWS, "dEdR = stiffness*dr;", "dEdR = stiffness*dr*dr;", "Hookean force of the wrong power"),
    (LAWS, "energy = 0.5*stiffness*dr*dr;", "energy = stiffness*dr*dr;", "Hookean energy twice too large"),
    (LAWS, "return p0*(1.0+gain*(area-A0)/(Amax-A0));", "return p0*(1.0-gain*(area-A0)/(Amax-A0));",
     "feedback of the wrong sign"),
    (LAWS, "return p0*(1.0+gain*(area-A0)/(Amax-A0));", "return p0*(1.0+gain*(area-A0)/Amax);",
     "feedback scaled by Amax instead of Amax - A0"),
    (LAWS, "    if (gain == 0)\n        return p0;\n", "    if (gain == 0)\n        return 0;\n",
     "no pressure without feedback"),
    # The host kernels' window cursor (ShellWindows.h: the Reference kernel's groups and the CPU batch's blocks).
    (WINDOWS, "for (next = 0; next < size && transitions[next].step <= stepCount; next++)",
     "for (next = 0; next < size && transitions[next].step < stepCount; next++)", "replayed windows one step late"),
    (WINDOWS, "for (; next < size && transitions[next].step <= stepCount; next++) {",
     "for (; next < size && transitions[next].step < stepCount; next++) {", "window transitions one step late"),
    (WINDOWS, "if (replay || stepCount < lastStep) {", "if (replay) {", "no replay when the step count goes back"),
    (WINDOWS, "return open[index] > 0;", "return open[index] != 1;", "excited outside its windows"),
    (WINDOWS, "            open[transitions[next].index] += transitions[next].change;\n            changed(",
     "            open[transitions[next].index] -= transitions[next].change;\n            changed(",
     "a transition walked over applied backwards"),
    # What ShellForceImpl prepares for every kernel (ShellLayout.cpp).
    (LAYOUT, "transitions.push_back({windowOff[w], index, -1});", "transitions.push_back({windowOff[w]+1, index, -1});",
     "host windows one step too long"),
    (LAYOUT, "windows[next[spring]++] = make_pair(onStep, offStep);",
     "windows[next[spring]++] = make_pair(onStep+1, offStep);",
     "every window starts one step late"),
    (LAYOUT, "        stable_sort(transitions.begin()+groupTransitionStart[g], transitions.end(),",
     "        if (false) stable_sort(transitions.begin()+groupTransitionStart[g], transitions.end(),",
     "a group's transitions not sorted by step"),
    (LAYOUT, "        sort(windows.begin()+windowStart[i], windows.begin()+windowStart[i+1]);\n",
     "\n", "a spring's windows not sorted by onStep (the GPU's bisection)"),
    (LAYOUT, "copy(p, p+3, triangleParticles.begin()+3*next[shell]++);",
     "copy(p, p+2, triangleParticles.begin()+3*next[shell]++);",
     "a triangle's third corner lost"),
    (LAYOUT, "for (int i = 0; i < 3*T; i++)\n            if (triangleParticles[3*shellTriangleStart[s]+i]",
     "for (int i = 0; i < 3; i++)\n            if (triangleParticles[3*shellTriangleStart[s]+i]",
     "shells taken for copies from their first triangle alone"),
    (LAYOUT, "if (ends.first != base.first+offset || ends.second != base.second+offset)",
     "if (ends.first != base.first+offset)", "shells taken for copies whatever their springs' second particles"),
    # Reference force kernel (also the CPU platform's kernel for springs outside shells).
    (REFERENCE_FORCE, "restLength *= excitedLengthFactor;", "restLength /= excitedLengthFactor;",
     "excited rest length divided instead of multiplied"),
    (REFERENCE_FORCE, "if (anyWindows && windows.isExcited(slot-first)) {", "if (anyWindows && windows.isExcited(0)) {",
     "every spring of a group excited with its first"),
    (REFERENCE_FORCE, "area += sqrt(an.dot(an));", "area += an.dot(an);", "area summed as squared areas"),
    (REFERENCE_FORCE, "energy -= p*volume3;", "energy += p*volume3;", "pressure energy of the wrong sign"),
    (REFERENCE_FORCE, "Vec3 f = vectorArea[t]*p;", "Vec3 f = vectorArea[t]*(p/3);",
     "pressure force with a factor 1/3 (Eq. 1 has none)"),
    (REFERENCE_FORCE, "forces[triangleParticles[3*t+2]] += f;", "forces[triangleParticles[3*t+1]] += f;",
     "pressure force on the wrong vertex"),
    # Reference integrator.
    (REFERENCE_INTEGRATOR, "shellLeapfrogScales(friction, dt, masses[i]);",
     "shellLeapfrogScales(friction, dt, masses[0]);", "every particle damped and kicked with particle 0's mass"),
    (REFERENCE_INTEGRATOR, "if (dt == lastStepSize && friction == lastFriction)",
     "if (friction == lastFriction)", "a new step size keeps the old scales"),
    (REFERENCE_INTEGRATOR, "positions[i] += velocities[i]*dt;",
     "positions[i] += velocities[i]*(dt/2);", "position update over half a step"),
    (REFERENCE_INTEGRATOR, "    data.stepCount++;\n", "\n",
     "step count not advanced"),
    # CPU integrator.
    (CPU_INTEGRATOR, "coordinateVelocityScale[3*i+k] = velocityScale[i];",
     "coordinateVelocityScale[3*i+k] = velocityScale[0];", "every particle damped with particle 0's mass"),
    (CPU_INTEGRATOR, "coordinateForceScale[3*i+k] = forceScale[i];",
     "coordinateForceScale[3*i+k] = forceScale[0];", "every particle kicked with particle 0's mass"),
    (CPU_INTEGRATOR, "const double* f,\n        double* v, double* x) {\n#pragma omp simd\n"
     "    for (int i = 0; i < n; i++) {\n        v[i] = v[i]*velocityScale[i]+f[i]*forceScale[i];",
     "const double* f,\n        double* v, double* x) {\n#pragma omp simd\n    for (int i = 0; i < n; i++) {\n"
     "        v[i] = v[i]*velocityScale[i]+f[i]*velocityScale[i];", "force scaled by the damping factor"),
    (CPU_INTEGRATOR, "        x[i] += v[i]*dt;\n    }\n}\n\n/**", "        x[i] += v[i];\n    }\n}\n\n/**",
     "position update without dt"),
    (CPU_INTEGRATOR, "v[i] += noise[i];", "v[i] += 2*noise[i];", "thermal noise twice too strong"),
    (CPU_INTEGRATOR, "    data.stepCount++;\n", "\n", "step count not advanced"),
    # GPU kernels (platforms/common), tested on OpenCL.
    (SPRINGS, "if (windowOff[middle] <= step)", "if (windowOff[middle] < step)",
     "bisection finds the window ending at this step"),
    (SPRINGS, "while (cursor < end && windowOff[cursor] <= step)",
     "while (cursor < end && windowOff[cursor] < step)", "window walk: excited one step too long"),
    (SPRINGS, "if (cursor < end && windowOn[cursor] <= step) {",
     "if (cursor < end && windowOn[cursor] < step) {", "window starts one step late"),
    (SPRINGS, "restLength *= excitedLengthFactor;", "restLength = excitedLengthFactor;",
     "excited rest length set to the factor"),
    (SPRINGS, "energy += ((real) 0.25)*stiffness*restLength*restLength*x3*x;",
     "energy += ((real) 0.5)*stiffness*restLength*restLength*x3*x;", "cubic spring energy twice too large"),
    (SPRINGS, "dEdR = stiffness*restLength*x3;", "dEdR = stiffness*x3;",
     "cubic spring force without l_eq"),
    (SPRINGS, "dEdR = stiffness*dr;", "dEdR = dr;", "Hookean force without K"),
    (SPRINGS, "realToFixedPoint(-force.z)", "realToFixedPoint(-force.y)",
     "reaction force with the wrong component"),
    (PRESSURE,
     "for (int block = shellBlockStart[shell]+LOCAL_ID; block < shellBlockStart[shell+1]; block += LOCAL_SIZE) {",
     "for (int block = shellBlockStart[shell]+LOCAL_ID; "
     "block < min(shellBlockStart[shell]+1, shellBlockStart[shell+1]); block += LOCAL_SIZE) {",
     "only each shell's first block of 2048 triangles summed"),
    (PRESSURE, "blockArea += SQRT(an.x*an.x+an.y*an.y+an.z*an.z);",
     "blockArea += an.x*an.x+an.y*an.y+an.z*an.z;", "area summed as squared areas"),
    (PRESSURE, "p = feedback.y*(1+feedback.x*", "p = feedback.y*(1-feedback.x*",
     "feedback of the wrong sign"),
    (PRESSURE, "mixed p = feedback.y;", "mixed p = feedback.z;", "constant pressure read from A0"),
    (PRESSURE, "energy -= p*volume[0];", "energy += p*volume[0];",
     "pressure energy of the wrong sign"),
    (PRESSURE, "ATOMIC_ADD(&forceBuffer[triangle.z+2*PADDED_NUM_ATOMS], fz);",
     "ATOMIC_ADD(&forceBuffer[triangle.z+2*PADDED_NUM_ATOMS], fy);", "pressure force with the wrong component"),
    (PRESSURE, "for (int stride = SHELL_GROUP_SIZE/2; stride > 0; stride /= 2) {",
     "for (int stride = SHELL_GROUP_SIZE/4; stride > 0; stride /= 2) {", "tree sum drops half the work group"),
    ("platforms/common/src/kernels/frictionLeapfrog.cc",
     "velocity.y = velocity.y*scale.x+(force[index+PADDED_NUM_ATOMS]*fixedPointScale)*scale.y;",
     "velocity.y = velocity.y+(force[index+PADDED_NUM_ATOMS]*fixedPointScale)*scale.y;", "y velocity not damped"),
    ("platforms/common/src/kernels/frictionLeapfrog.cc", "pos.z += velocity.z*dt;", "pos.z += velocity.x*dt;",
     "z moved with the x velocity"),
    ("platforms/common/src/CommonIntegrateFrictionLeapfrogStepKernel.cpp",
     "shellLeapfrogScales(friction, dt, masses[i]);", "shellLeapfrogScales(friction, dt, masses[0]);",
     "every particle damped and kicked with particle 0's mass"),
    ("platforms/common/src/CommonIntegrateFrictionLeapfrogStepKernel.cpp",
     "values[i] = mm_double2(factors.velocity, factors.force);",
     "values[i] = mm_double2(factors.velocity, factors.velocity);", "force scaled by the damping factor"),
    # The leapfrog's factors (ShellLeapfrog.h: every platform's integrator).
    (LEAPFROG, "{std::exp(-friction*dt/mass), ", "{std::exp(-friction*dt), ", "damping without the mass"),
    (LEAPFROG, "std::exp(-friction*dt/(2*mass))*dt/mass}", "std::exp(-friction*dt/mass)*dt/mass}",
     "force kick damped over dt instead of dt/2"),
    (LEAPFROG, "std::exp(-friction*dt/(2*mass))*dt/mass}", "std::exp(-friction*dt/(2*mass))*dt}",
     "acceleration without 1/m"),
    # Reference integrator: thermal noise.
    (REFERENCE_INTEGRATOR, "thermalNoise[i] *= noiseScale[i/3];", "thermalNoise[i] *= noiseScale[0];",
     "every particle's noise with particle 0's mass"),
    (REFERENCE_INTEGRATOR, "drawThermalNoise(shellNoiseStepKey(integrator.getNoiseSeed(), data.stepCount));",
     "drawThermalNoise(shellNoiseStepKey(integrator.getNoiseSeed(), 0));", "the same noise at every step"),
    (NOISE, "std::expm1(-2*friction*dt/mass)", "std::expm1(-friction*dt/mass)",
     "noise amplitude without the factor 2 of the exact OU step"),
    (NOISE, "return std::sqrt(-temperature/mass*", "return std::sqrt(-temperature*", "noise amplitude without 1/m"),
    # CPU shell batch (the vectorised force of replica shells).
    (CPU_BATCH, "f2[2*L+l] -= dz*scale;", "f2[2*L+l] -= dy*scale;", "reaction force with the wrong component"),
    (CPU_BATCH, "double nx = (uy*wz-uz*wy)*0.5", "double nx = (uy*wz+uz*wy)*0.5", "area vector's x wrong"),
    (CPU_BATCH, "area[l] += sqrt(nx*nx+ny*ny+nz*nz);", "area[l] += nx*nx+ny*ny+nz*nz;", "area summed as squared areas"),
    (CPU_BATCH, "b.energy[l] = energy[l]-p[l]*volume3[l];", "b.energy[l] = energy[l]+p[l]*volume3[l];",
     "pressure energy of the wrong sign"),
    (CPU_BATCH, "fz[l] += an[2*L+l]*p[l];", "fz[l] += an[L+l]*p[l];", "pressure force with the wrong component"),
    (CPU_BATCH, "laneRestLength[lane] = spring.restLength*excitedLengthFactor;",
     "laneRestLength[lane] = spring.restLength;", "excited rest length not shortened"),
    (CPU_BATCH, "list.push_back({all[i].step, all[i].index*LANES+l, all[i].change});",
     "list.push_back({all[i].step, all[i].index*LANES, all[i].change});",
     "every shell's windows put on the block's first"),
    (CPU_BATCH, "    if (replayed)\n", "    if (false)\n", "lanes not recomputed after a replay"),
    (CPU_BATCH, "        applyExcitation(block, index);\n    });", "    });",
     "a transition walked over not applied to its lane"),
    (CPU_BATCH, "        cursor.replayNext();\n", "        (void) cursor;\n",
     "new parameters not applied to the lanes"),
    # CPU fused steps.
    (CPU_STEPS, "v[at+l] = v[at+l]*vs[l]+f[at+l]*fs[l];", "v[at+l] = v[at+l]*vs[l]+f[at+l]*vs[l];",
     "force scaled by the damping factor"),
    (CPU_STEPS, "x[at+l] += v[at+l]*dt;", "x[at+l] += v[at+l];", "position update without dt"),
    (CPU_STEPS, "3*(long long) (templateParticles[i]+offset)+k", "3*(long long) templateParticles[i]+k",
     "every replica gets replica 0's noise"),
    (CPU_STEPS, "advanceWindows(block, step);", "advanceWindows(block, step+1);", "windows one step early"),
    # GPU force kernel's host side.
    (COMMON_FORCE, "springsKernel->setArg(11, (int) (windowsReset || step < lastStepCount));",
     "springsKernel->setArg(11, (int) windowsReset);", "no window search when the step count goes back"),
]


def run(command: list[str], timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def configure(build: Path) -> None:
    """A build of the C++ tests in ``build`` (configured once), built as the sources are now."""
    if not (build / "CMakeCache.txt").exists():
        done = run(["cmake", "-S", ".", "-B", str(build), "-DOPENMM_SHELL_BUILD_TESTS=ON",
                    f"-DPython_EXECUTABLE={sys.executable}"], 600)
        if done.returncode:
            sys.exit(f"cmake configure failed:\n{done.stdout}{done.stderr}")
    done = run(["cmake", "--build", str(build), "-j2"], 1800)
    if done.returncode:
        sys.exit(f"the unmutated plugin does not build:\n{done.stdout[-3000:]}{done.stderr[-3000:]}")
    tests = run(["ctest", "--test-dir", str(build)], 1800)
    if tests.returncode:
        sys.exit(f"the unmutated plugin fails its C++ tests:\n{tests.stdout[-3000:]}")


def test_mutant(build: Path, path: Path, snippet: str, mutation: str) -> str:
    """Apply one mutant, rebuild, run the tests, restore; "killed", "survived", "not compiled" or
    "not found" (the snippet is not in the file exactly once)."""
    source = path.read_text()
    if source.count(snippet) != 1:
        return "not found"
    try:
        path.write_text(source.replace(snippet, mutation))
        if run(["cmake", "--build", str(build), "-j2"], 1800).returncode:
            return "not compiled"
        try:
            tests = run(["ctest", "--test-dir", str(build), "--timeout", "300"], 1800)
        except subprocess.TimeoutExpired:
            return "killed"
        return "killed" if tests.returncode else "survived"
    finally:
        path.write_text(source)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build/mutation", help="build directory of the C++ tests")
    parser.add_argument("--only", default="", help="mutate only files whose path contains this")
    args = parser.parse_args()
    build = (ROOT / args.build).resolve()
    configure(build)
    results: dict[str, list[tuple[str, str]]] = defaultdict(list)
    for file, snippet, mutation, what in MUTANTS:
        if args.only not in file:
            continue
        began = time.perf_counter()
        outcome = test_mutant(build, PLUGIN / file, snippet, mutation)
        results[file].append((outcome, what))
        print(f"{outcome:12s} {time.perf_counter() - began:5.0f} s  {file}: {what}", flush=True)
    run(["cmake", "--build", str(build), "-j2"], 1800)  # the unmutated libraries again
    print("\n| kernel file | mutants | killed | survived | not compiled | score |")
    print("| --- | --- | --- | --- | --- | --- |")
    for file, outcomes in results.items():
        counts = {k: sum(o == k for o, _ in outcomes) for k in ("killed", "survived", "not compiled", "not found")}
        tested = counts["killed"] + counts["survived"]
        score = f"{100 * counts['killed'] / tested:.0f} %" if tested else "-"
        print(f"| `{file}` | {len(outcomes)} | {counts['killed']} | {counts['survived']} | {counts['not compiled']} | "
              f"{score} |")
    survivors = [(file, what) for file, outcomes in results.items() for o, what in outcomes if o == "survived"]
    for file, what in survivors:
        print(f"survived: {file}: {what}")
    missing = [(file, what) for file, outcomes in results.items() for o, what in outcomes if o == "not found"]
    for file, what in missing:
        print(f"not found (update the snippet): {file}: {what}")
    return 1 if survivors or missing else 0


if __name__ == "__main__":
    sys.exit(main())
