"""The cost of the thermal noise on the native engine: 64 replicas of the paper's shell (5,888
vertices) stepped at kT = 0 and at kT = 0.0014 in alternating timed chunks of 1,000 steps
(Reference platform, double precision), after a warm-up. Prints nanoseconds per vertex-step of
each (the fastest of the chunks, in process CPU time, which another program on the machine
disturbs less than wall time) and their ratio.

    python examples/thermal_speed.py [--platform CPU] [--repeats 5]
"""

import argparse
import time

import openmm as mm

from openmm_shell.engines import ENGINES
from openmm_shell.model.network import fullerene
from openmm_shell.model.physics import ShellPhysics

REPLICAS, STEPS = 64, 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--platform", default="Reference", choices=("Reference", "CPU"))
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    network = fullerene()
    platform = mm.Platform.getPlatformByName(args.platform)
    engines = {kT: ENGINES["native"](network, REPLICAS, platform, physics=ShellPhysics(temperature=kT, noise_seed=1))
               for kT in (0.0, 0.0014)}
    times = {kT: [] for kT in engines}
    for engine in engines.values():
        engine.step(100)
    for _ in range(args.repeats):
        for kT, engine in engines.items():
            start = time.process_time()
            engine.step(STEPS)
            times[kT].append(time.process_time() - start)
    vertex_steps = REPLICAS * network.n_vertices * STEPS
    per = {kT: min(t) / vertex_steps * 1e9 for kT, t in times.items()}
    for kT, ns in per.items():
        print(f"kT = {kT:g}: {ns:.1f} ns per vertex-step ({args.platform}, native engine, R = {REPLICAS})")
    print(f"thermal / athermal: {per[0.0014] / per[0.0]:.3f}")


if __name__ == "__main__":
    main()
