"""Time per shell-step of the native ShellForce + native integrator: Reference vs CPU kernel, 1 vs 2 threads.

Usage: python plugin/benchmarks/bench_cpu_crossover.py [--shells 1 10 100 1000] [--repeats 7]

R fullerene shells (92 vertices, 270 cubic springs, 180 triangles, p = 0.1) side by side in one
System, FrictionLeapfrogIntegrator (dt = 0.01, zeta = 6).  "CPU threaded" forces the thread pool
for any R (OPENMM_SHELL_CPU_MIN_SHELLS=1), "CPU serial" never uses it (a huge threshold); the
"default" row uses the built-in threshold.  For each R all Contexts are created first and then
timed in turn, --repeats rounds; the minimum over rounds is printed (microseconds per shell-step),
which filters out the time lost to other processes on a shared machine.
"""

import argparse
import os
import time

import numpy as np
import openmm as mm

from openmm_shell import native
from openmm_shell.model.network import fullerene

MODES = [
    ("Reference", "Reference", None, None),
    ("CPU, 1 thread", "CPU", "1", None),
    ("CPU serial, 2 threads", "CPU", "2", "1000000000"),
    ("CPU threaded, 2 threads", "CPU", "2", "1"),
    ("CPU default threshold, 2 threads", "CPU", "2", None),
]


def build(copies: int):
    net = fullerene()
    n = len(net.positions)
    system = mm.System()
    force = native.ShellForce()
    positions = []
    for c in range(copies):
        shell = force.addShell(0.1)
        force.addTriangles(shell, net.triangles + n * c)
        force.addSprings(net.springs + n * c, np.ones(net.n_springs), net.rest_lengths)
        positions.append(1.5 * np.asarray(net.positions) + [20.0 * c, 0.0, 0.0])
    for _ in range(copies * n):
        system.addParticle(1.0)
    system.addForce(force)
    return system, np.concatenate(positions)


def make_context(copies: int, platform: str, threads: str | None, min_shells: str | None) -> mm.Context:
    if min_shells is None:
        os.environ.pop("OPENMM_SHELL_CPU_MIN_SHELLS", None)
    else:  # read by the CPU kernel when the Context is created
        os.environ["OPENMM_SHELL_CPU_MIN_SHELLS"] = min_shells
    system, x = build(copies)
    integrator = native.FrictionLeapfrogIntegrator(0.01, 6.0)
    properties = {"Threads": threads} if threads else {}
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform), properties)
    context.setPositions(x)
    integrator.step(10)
    os.environ.pop("OPENMM_SHELL_CPU_MIN_SHELLS", None)
    return context


def measure(copies: int, repeats: int, shell_steps: int) -> list[float]:
    contexts = [make_context(copies, *mode[1:]) for mode in MODES]
    steps = max(10, shell_steps // copies)
    best = [float("inf")] * len(MODES)
    for _ in range(repeats):
        for i, context in enumerate(contexts):
            start = time.perf_counter()
            context.getIntegrator().step(steps)
            best[i] = min(best[i], time.perf_counter() - start)
    return [1e6 * b / (steps * copies) for b in best]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shells", type=int, nargs="+", default=[1, 10, 100, 1000])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--shell-steps", type=int, default=20_000, help="shell-steps per timed run")
    args = parser.parse_args()
    table = {r: measure(r, args.repeats, args.shell_steps) for r in args.shells}
    print(
        f"{'us per shell-step (min of ' + str(args.repeats) + ')':<34}" + "".join(f" | R={r:>5}" for r in args.shells)
    )
    for i, (label, *_rest) in enumerate(MODES):
        print(f"{label:<34}" + "".join(f" | {table[r][i]:7.2f}" for r in args.shells))


if __name__ == "__main__":
    main()
