"""Sphinx extension: the API reference, one page per module of openmm_shell, written at build time.

A module's public names are its ``__all__`` where it has one, else every name defined in it that
does not start with an underscore. Each page documents them with autodoc (``undoc-members`` on, so
that :func:`require_docstring` sees, and reports, any public name without a docstring, which
``-W`` makes an error). A package whose ``__all__`` re-exports names (``openmm_shell``, ``openmm_shell.analysis``,
``openmm_shell.engines``) gets a table linking each name to the module that defines it.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

from sphinx.util import logging

logger = logging.getLogger(__name__)

PACKAGE = "openmm_shell"
#: Modules that hold no Python API: the compiled plugin's SWIG wrapper (documented in plugin/README.md).
SKIP = ("openmm_shell.native.shellplugin",)


def modules() -> list[str]:
    """Every importable module of the package, the package itself first, in a stable order."""
    package = importlib.import_module(PACKAGE)
    names = [PACKAGE]
    for info in pkgutil.walk_packages(package.__path__, PACKAGE + "."):
        leaf = info.name.rsplit(".", 1)[-1]
        if info.name in SKIP or leaf.startswith(("_", "lib")):
            continue
        names.append(info.name)
    return sorted(names, key=lambda n: (n.count(".") > 1, n))


def public_names(module_name: str) -> tuple[list[str], list[str]]:
    """(names defined in the module, names it re-exports from elsewhere), both public."""
    module = importlib.import_module(module_name)
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, v in vars(module).items() if not n.startswith("_") and _defined_in(v, module_name)]
    own, reexported = [], []
    for name in names:
        value = getattr(module, name)
        routine = inspect.isclass(value) or inspect.isfunction(value)
        home = getattr(value, "__module__", module_name) if routine else None
        (reexported if home not in (None, module_name) else own).append(name)
    return own, reexported


def _defined_in(value: object, module_name: str) -> bool:
    """A class or function defined in the module (constants count only through ``__all__``)."""
    return (inspect.isclass(value) or inspect.isfunction(value)) and value.__module__ == module_name


def _summary(value: object) -> str:
    doc = inspect.getdoc(value) or ""
    return doc.strip().split("\n\n")[0].replace("\n", " ")


def page(module_name: str) -> str:
    """The reStructuredText of one module's API page."""
    module = importlib.import_module(module_name)
    own, reexported = public_names(module_name)
    title = f"``{module_name}``"
    lines = [title, "=" * len(title), ""]
    if reexported:
        # the native classes are SWIG wrappers without Python docstrings: the module docstring describes them
        members = ", ".join(n for n in own if module_name != "openmm_shell.native")
        lines += [f".. automodule:: {module_name}", f"   :members: {members}" if members else "   :no-members:", ""]
        lines += ["Names it exports", "----------------", "", ".. list-table::", "   :widths: 30 70", ""]
        for name in reexported:
            value = getattr(module, name)
            kind = "class" if inspect.isclass(value) else "func"
            lines += [f"   * - :{kind}:`~{value.__module__}.{value.__qualname__}`",
                      f"     - {_summary(value) or ' '}"]
        lines.append("")
    elif module_name == "openmm_shell.native":
        lines += [f".. automodule:: {module_name}", "   :no-members:", ""]
    else:
        lines += [f".. automodule:: {module_name}", f"   :members: {', '.join(own)}" if own else "   :no-members:", ""]
    submodules = [m for m in modules() if m != module_name and m.rsplit(".", 1)[0] == module_name]
    if submodules and hasattr(module, "__path__"):
        lines += ["Modules", "-------", "", ".. toctree::", "   :maxdepth: 1", ""]
        lines += [f"   {m}" for m in submodules]
        lines.append("")
    return "\n".join(lines)


def write_pages(app) -> None:
    """Write docs/api/generated/<module>.rst (only the files whose text changed)."""
    folder = Path(app.srcdir) / "api" / "generated"
    folder.mkdir(parents=True, exist_ok=True)
    wanted = set()
    for name in modules():
        path = folder / f"{name}.rst"
        wanted.add(path)
        text = page(name)
        if not path.is_file() or path.read_text() != text:
            path.write_text(text)
    for stale in set(folder.glob("*.rst")) - wanted:
        stale.unlink()


#: What autodoc documents that must have a docstring of its own (or inherit one).
CHECKED = ("module", "class", "exception", "function", "method", "property", "classmethod", "staticmethod")


def require_docstring(app, what, name, obj, options, lines) -> None:
    """Warn (an error under ``-W``) when a public name of the package has no docstring."""
    if what in CHECKED and name.startswith(PACKAGE) and not any(line.strip() for line in lines):
        logger.warning("%s %s has no docstring: every public name needs one (numpydoc format)", what, name,
                       type="openmm_shell", subtype="missing-docstring")


def setup(app):
    app.connect("builder-inited", write_pages)
    app.connect("autodoc-process-docstring", require_docstring, priority=400)
    return {"parallel_read_safe": True, "version": "1"}
