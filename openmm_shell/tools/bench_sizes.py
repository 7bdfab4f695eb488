"""``openmm-shell bench --sizes``: what a shell of N vertices costs, from 92 to 10^6.

Two tables. *Build*: seconds and peak memory to build and validate a network (fullerene,
icospheres, Voronoi shells), each in a fresh interpreter so that its peak resident memory is its
own, per vertex. *Steps*: steps per second of one shell against N for every engine and every
platform present, at the paper's parameters (dt 0.01, friction 6, cubic springs, p0 = 0.1 from
the ground state, no excitations or logging: the cost of the dynamics itself). A rate is taken
over as many steps as fill ``seconds`` of wall time (at least one), after one untimed step;
building the engine (its Context) is timed apart, as ``setup_seconds``. Absolute numbers depend
on the machine and its load: the caption names both.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import openmm as mm

from openmm_shell.engines import ENGINES
from openmm_shell.model.network import ShellNetwork, fullerene, icosphere
from openmm_shell.tools.output import machine_line, markdown_table, write_csv

#: (kind, size parameter) of the networks timed: fullerene, icospheres (10 * 4^s + 2 vertices)
#: and Voronoi shells (3C - 4 vertices) of 10^2 ... 10^6 vertices.
BUILD_NETWORKS = ([("fullerene", 0)] + [("icosphere", s) for s in range(2, 10)]
                  + [("voronoi", c) for c in (32, 334, 3335, 33335, 333335)])
#: Engines that run one shell on each platform, in the order of the table.
STEP_ENGINES = ("per-event", "windowed", "native")

#: A child interpreter builds once timed, then once under tracemalloc (NumPy reports its arrays to
#: it), whose peak is the memory the build needs; ru_maxrss is the process's peak resident set.
_BUILD_CHILD = """
import json, resource, sys, time, tracemalloc
from openmm_shell.tools.bench_sizes import build
build("fullerene", 0)
began = time.perf_counter()
net = build(sys.argv[1], int(sys.argv[2]))
seconds = time.perf_counter() - began
del net
tracemalloc.start()
net = build(sys.argv[1], int(sys.argv[2]))
peak = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
print(json.dumps({"vertices": net.n_vertices, "springs": net.n_springs, "triangles": net.n_triangles,
                  "seconds": seconds, "peak_bytes": peak,
                  "max_rss_bytes": 1024 * resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def build(kind: str, size: int) -> ShellNetwork:
    """The network of ``kind`` ("fullerene", "icosphere" with ``size`` subdivisions, "voronoi"
    with ``size`` cells, seed 1, no Lloyd iteration)."""
    if kind == "fullerene":
        return fullerene()
    if kind == "icosphere":
        return icosphere(size)
    from openmm_shell.model.voronoi import voronoi_shell

    return voronoi_shell(size, seed=1)


def build_costs(networks: list[tuple[str, int]] = BUILD_NETWORKS, max_vertices: float = 1.1e6) -> list[dict[str, Any]]:
    """Seconds and peak memory of building and validating each network in a fresh interpreter
    (after a warm-up build of the fullerene, so imports are not counted), skipping those above
    ``max_vertices`` (icosphere(9) has 2.6e6 vertices). ``peak_bytes`` is the peak of the memory
    allocated while building (tracemalloc, which counts NumPy's arrays), ``max_rss_bytes`` the
    child's peak resident set (interpreter and libraries included). Keys: kind, size, vertices,
    springs, triangles, seconds, peak_bytes, max_rss_bytes, us_per_vertex, bytes_per_vertex."""
    rows = []
    for kind, size in networks:
        vertices = {"fullerene": 92, "icosphere": 10 * 4**size + 2, "voronoi": 3 * size - 4}[kind]
        if vertices > max_vertices:
            continue
        done = subprocess.run([sys.executable, "-c", _BUILD_CHILD, kind, str(size)], capture_output=True, text=True,
                              check=True)
        row = {"kind": kind, "size": size, **json.loads(done.stdout.strip().splitlines()[-1])}
        row["us_per_vertex"] = 1e6 * row["seconds"] / row["vertices"]
        row["bytes_per_vertex"] = row["peak_bytes"] / row["vertices"]
        rows.append(row)
    return rows


def step_rates(subdivisions: list[int], platforms: list[str], engines: tuple[str, ...] = STEP_ENGINES,
               seconds: float = 2.0) -> list[dict[str, Any]]:
    """Steps per second of one shell on each engine and platform: the fullerene, then the
    icospheres of ``subdivisions``. Keys: engine, platform, precision, vertices, setup_seconds,
    steps, steps_per_second, vertex_steps_per_second."""
    present = {mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())}
    networks = [fullerene()] + [icosphere(s) for s in subdivisions]
    rows = []
    for network in networks:
        for name in [p for p in platforms if p in present]:
            platform = mm.Platform.getPlatformByName(name)
            for engine_name in engines:
                if engine_name == "native":
                    from openmm_shell import native

                    if not native.AVAILABLE:
                        continue
                began = time.perf_counter()
                engine = ENGINES[engine_name](network, 1, platform, {})
                engine.step(1)
                setup = time.perf_counter() - began
                steps, elapsed = 0, 0.0
                chunk = 1
                while elapsed < seconds:
                    began = time.perf_counter()
                    engine.step(chunk)
                    elapsed += time.perf_counter() - began
                    steps += chunk
                    chunk *= 2
                rate = steps / elapsed
                rows.append({"engine": engine_name, "platform": name, "precision": engine.precision,
                             "vertices": network.n_vertices, "setup_seconds": setup, "steps": steps,
                             "steps_per_second": rate, "vertex_steps_per_second": rate * network.n_vertices})
                del engine
    return rows


def build_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of the build-and-validate timings, one row per network size."""
    return markdown_table(["network", "vertices", "springs", "triangles", "build + validate (s)", "us / vertex",
                           "peak allocated (MiB)", "bytes / vertex", "process max RSS (MiB)"],
                          [[f"{r['kind']}({r['size']})" if r["kind"] != "fullerene" else "fullerene", r["vertices"],
                            r["springs"], r["triangles"], r["seconds"], r["us_per_vertex"], r["peak_bytes"] / 2**20,
                            r["bytes_per_vertex"], r["max_rss_bytes"] / 2**20] for r in rows])


def steps_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of steps per second, one row per engine, platform and size."""
    return markdown_table(["engine", "platform", "precision", "vertices", "setup (s)", "steps timed", "steps/s",
                           "vertex-steps/s"],
                          [[r["engine"], r["platform"], r["precision"], r["vertices"], r["setup_seconds"], r["steps"],
                            r["steps_per_second"], r["vertex_steps_per_second"]] for r in rows])


def icosphere_subdivisions(max_vertices: float) -> int:
    """The most subdivisions of an icosphere of at most ``max_vertices`` vertices (10 * 4^s + 2), at least 0."""
    return max(0, int(math.floor(math.log(max(max_vertices - 2, 10) / 10, 4))))


def run(out: Path, max_vertices: float, platforms: list[str], engines: tuple[str, ...] = STEP_ENGINES,
        seconds: float = 2.0) -> int:
    """Both tables for shells up to ``max_vertices``: printed, and written to ``out`` as
    sizes.md, build.csv and steps.csv."""
    build_rows = build_costs(max_vertices=max_vertices)
    step_rows = step_rates(list(range(2, icosphere_subdivisions(max_vertices) + 1)), platforms,
                           tuple(e for e in STEP_ENGINES if e in engines), seconds)
    text = [f"{machine_line()}; one shell, dt 0.01, friction 6, p0 = 0.1, no excitations or logging", "",
            "Build and validate a network (fresh interpreter each; memory above the loaded package):", "",
            build_table(build_rows), "", "Steps per second against N:", "", steps_table(step_rows)]
    write_csv(out / "build.csv", build_rows)
    write_csv(out / "steps.csv", step_rows)
    (out / "sizes.md").write_text("\n".join(text) + "\n")
    print("\n".join(text))
    print(f"\nwrote {out / 'sizes.md'}, {out / 'build.csv'}, {out / 'steps.csv'}")
    return 0
