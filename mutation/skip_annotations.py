"""Mark the mutants that cosmic-ray makes inside type annotations as skipped (equivalent by
construction: every model module starts with ``from __future__ import annotations``, so an
annotation is a string that is never evaluated, and ``int | None`` -> ``int & None`` changes
nothing at run time).

Usage: python mutation/skip_annotations.py SESSION.sqlite  (after ``cosmic-ray init``).
"""

from __future__ import annotations

import ast
import sqlite3
import sys
from pathlib import Path


def annotation_spans(path: Path) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """(start, end) (row, col) of every annotation in the module at ``path``."""
    nodes = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.arg) and node.annotation is not None:
            nodes.append(node.annotation)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.returns is not None:
            nodes.append(node.returns)
        elif isinstance(node, ast.AnnAssign):
            nodes.append(node.annotation)
    return [((n.lineno, n.col_offset), (n.end_lineno, n.end_col_offset)) for n in nodes]


def main(session: str) -> int:
    db = sqlite3.connect(session)
    rows = db.execute("select job_id, module_path, start_pos_row, start_pos_col from mutation_specs").fetchall()
    spans = {path: annotation_spans(Path(path)) for path in {r[1] for r in rows}}
    skipped = [job for job, path, row, col in rows if any(a <= (row, col) < b for a, b in spans[path])]
    db.executemany("insert or replace into work_results (job_id, worker_outcome, output, test_outcome, diff) "
                   "values (?, 'SKIPPED', 'in a type annotation (never evaluated)', NULL, NULL)",
                   [(job,) for job in skipped])
    db.commit()
    print(f"{session}: {len(skipped)} of {len(rows)} mutants in annotations skipped")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
