"""The package's import graph, imports inside functions included (read from the source with
ast): no cycle, and every import points down the layers."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import openmm_shell

PACKAGE = Path(openmm_shell.__file__).parent
#: Layers from the bottom; a module may import its own layer and those below. The table of
#: platforms is below everything; the plugin's bindings sit beside the model.
LAYERS = {"platforms": 0, "version": 0, "model": 1, "native": 1, "engines": 2, "run": 3,
          "analysis": 4, "sweep": 4, "tools": 4, "cli": 5, "__init__": 5, "__main__": 6}


#: The one upward import: this tool times the command line itself, in its own process.
TIMES_THE_COMMAND_LINE = ("openmm_shell.tools.bench_timed_run -> openmm_shell.cli",)


def modules() -> dict[str, Path]:
    """Every module of the package by dotted name."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def imports_of(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The package's modules that module ``name`` imports anywhere in its source."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        found |= {t for t in targets if t in known and t != name}
    return found


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports_of(name, path, known) for name, path in known.items()}


def layer(name: str) -> int:
    parts = name.split(".")
    return LAYERS["__init__"] if len(parts) == 1 else LAYERS[parts[1]]


def test_graph_sees_function_level_imports():
    """The walk finds an import inside a function (engines' memory estimate, read lazily by run)."""
    edges = graph()
    assert "openmm_shell.engines.windowed" in edges["openmm_shell.run.resources"]
    assert "openmm_shell.platforms" in edges["openmm_shell.run.schema"]
    assert {"openmm_shell.run.runner", "openmm_shell.run.scenes"} <= edges["openmm_shell"]  # the lazy exports
    assert len(edges) > 70


def test_no_import_cycle():
    edges, state, cycles = graph(), {}, []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = "open"
        for target in sorted(edges[node]):
            if state.get(target) == "open":
                cycles.append(stack[stack.index(target):] + [target])
            elif target not in state:
                visit(target, stack + [target])
        state[node] = "done"

    for node in sorted(edges):
        if node not in state:
            visit(node, [node])
    assert cycles == []


def test_imports_point_down_the_layers():
    upward = sorted(f"{a} -> {b}" for a, targets in graph().items() for b in targets if layer(b) > layer(a))
    assert upward == list(TIMES_THE_COMMAND_LINE)


def test_cycle_check_finds_a_cycle(monkeypatch):
    """The cycle search reports a loop through a function-level import (as fullerene's import
    of model.polygons once made one)."""
    edges = graph()
    edges["openmm_shell.model.geometry"] = edges["openmm_shell.model.geometry"] | {"openmm_shell.model.network"}
    monkeypatch.setattr(__import__(__name__), "graph", lambda: edges)
    with pytest.raises(AssertionError, match="model.network"):
        test_no_import_cycle()
