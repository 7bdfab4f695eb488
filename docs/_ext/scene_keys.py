"""Sphinx extension: the ``scene-keys`` directive, every scene key of openmm_shell/run/schema.py as
tables (one per section), so that the scenes page cannot drift from the schema.

Each row gives the key, its default, its type with the values or range the schema's check allows,
and the schema's own description. :func:`rows` is what the directive renders (tests/test_docs.py checks
it against SCHEMA).
"""

from __future__ import annotations

from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

from openmm_shell.run import schema

#: Range checks of the schema, in words.
CHECKS = {"_positive": "> 0", "_non_negative": ">= 0"}


def _default(section: str, key: str, value: Any) -> str:
    if value is None:
        return "absent"
    if isinstance(value, str):
        return f'`"{value}"`'
    return f"`{value!r}`"


def _type(types: Any) -> str:
    if types is schema.NUMBER:
        return "number"
    if isinstance(types, tuple):
        return " or ".join(t.__name__ for t in types)
    return types.__name__


def _allowed(check: Any) -> str:
    if check is None:
        return ""
    if isinstance(check, tuple):
        return ", ".join(f'`"{c}"`' for c in check)
    return CHECKS.get(getattr(check, "__name__", ""), "see meaning")


def rows() -> list[tuple[str, str, str, str, str, str]]:
    """(section, key, default, type, allowed, meaning) for every key of SCHEMA, in schema order."""
    table = []
    for section, keys in schema.SCHEMA.items():
        for key, (default, types, check, meaning) in keys.items():
            table.append((section, key, _default(section, key, default), _type(types), _allowed(check), meaning))
    return table


def _escape(text: str) -> str:
    return text.replace("|", r"\|").replace("*", r"\*")


def markdown() -> list[str]:
    """The tables as MyST Markdown lines (the pages that use the directive are MyST pages)."""
    lines: list[str] = []
    current = None
    for section, key, default, types, allowed, meaning in rows():
        if section != current:
            current = section
            lines += ["", "```{rubric} [" + section + "]", "```", "", "| key | default | allowed | meaning |",
                      "| --- | --- | --- | --- |"]
        allowed = f"{types}: {allowed}" if allowed else types
        lines.append(f"| `{section}.{key}` | {default} | {allowed} | {_escape(meaning)} |")
    return lines


class SceneKeys(SphinxDirective):
    """``{scene-keys}`` in a MyST page: one table per schema section."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        container = nodes.container(classes=["scene-keys"])
        self.state.nested_parse(StringList(markdown(), source="openmm_shell/run/schema.py"), self.content_offset,
                                container)
        self.env.note_dependency(schema.__file__)
        return [container]


def setup(app):
    app.add_directive("scene-keys", SceneKeys)
    return {"parallel_read_safe": True, "version": "1"}
