"""Sphinx extension: the API reference, one page per module of openmm_shell, written at build time.

A module's public names (:func:`public_names`) are those of its ``__all__``, every class and
function defined in it whose name does not start with an underscore, and its constants documented
with a ``#:`` comment. Each page documents them with autodoc; :func:`require_docstrings` reports
every public name (and public method or property of a public class) without a docstring, which
``-W`` makes an error. Names a module re-exports from another (``openmm_shell``,
``openmm_shell.analysis``, ``openmm_shell.engines``) are listed in a table linking each to the
module that defines it.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

from sphinx.errors import PycodeError
from sphinx.pycode import ModuleAnalyzer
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
    """(names defined in the module, names it re-exports from elsewhere), both public.

    The public names are those of ``__all__`` and every class and function defined in the module
    whose name does not start with an underscore, plus the module-level constants documented with
    a ``#:`` comment."""
    module = importlib.import_module(module_name)
    names = list(getattr(module, "__all__", ()))
    names += [n for n, v in vars(module).items() if not n.startswith("_") and _defined_in(v, module_name)
              and n not in names]
    names += [n for n in documented_constants(module_name) if n not in names]
    own, reexported = [], []
    constants = documented_constants(module_name)
    for name in names:
        value = getattr(module, name)
        routine = inspect.isclass(value) or inspect.isfunction(value)
        if routine:
            home = value.__module__
        else:  # a constant: documented here, or imported from where it is documented
            canonical = None if name in constants else _canonical(value, name)
            home = canonical.rsplit(".", 1)[0] if canonical else module_name
        (reexported if home != module_name else own).append(name)
    return own, reexported


def documented_constants(module_name: str) -> list[str]:
    """Module-level names documented with a ``#:`` comment, in source order."""
    try:
        docs = ModuleAnalyzer.for_module(module_name).find_attr_docs()
    except PycodeError:
        return []
    return [name for (scope, name) in docs if scope == "" and not name.startswith("_")]


def _defined_in(value: object, module_name: str) -> bool:
    """A class or function defined in the module (a decorated one included, such as
    ``functools.cache``); constants count through ``__all__`` and ``#:`` comments."""
    wrapped = getattr(value, "__wrapped__", None)
    routine = inspect.isclass(value) or inspect.isfunction(value) or inspect.isfunction(wrapped)
    return routine and getattr(value, "__module__", None) == module_name


def _summary(value: object) -> str:
    """The first paragraph of a docstring, its cross-reference roles as plain literals (they would
    resolve against the wrong module in the table of another page)."""
    doc = inspect.getdoc(value) or ""
    text = doc.strip().split("\n\n")[0].replace("\n", " ")
    return re.sub(r":\w+:`~?([^`]+)`", lambda m: f"``{m.group(1).rsplit('.', 1)[-1]}``", text)


def _constant_summary(canonical: str) -> str:
    """The first sentence of a constant's ``#:`` comment, roles as literals."""
    module_name, name = canonical.rsplit(".", 1)
    lines = ModuleAnalyzer.for_module(module_name).find_attr_docs().get(("", name), [])
    text = " ".join(line.strip() for line in lines).split(". ")[0].rstrip(".") + "."
    return re.sub(r":\w+:`~?([^`]+)`", lambda m: f"``{m.group(1).rsplit('.', 1)[-1]}``", text)


def page(module_name: str) -> str:
    """The reStructuredText of one module's API page."""
    module = importlib.import_module(module_name)
    own, reexported = public_names(module_name)
    title = module_name
    lines = [title, "=" * len(title), ""]
    if reexported:
        # the native classes are SWIG wrappers without Python docstrings: the module docstring describes them
        members = ", ".join(n for n in own if module_name != "openmm_shell.native")
        lines += [f".. automodule:: {module_name}", f"   :members: {members}" if members else "   :no-members:", ""]
        lines += ["Names it exports", "----------------", "", ".. list-table::", "   :widths: 30 70", ""]
        for name in reexported:
            value = getattr(module, name)
            if not (inspect.isclass(value) or inspect.isfunction(value)):
                canonical = _canonical(value, name)
                lines += [f"   * - :data:`~{canonical}`", f"     - {_constant_summary(canonical)}"]
            elif value.__module__ in SKIP:  # a SWIG class of the plugin: documented below
                lines += [f"   * - :class:`~{module_name}.{name}`", f"     - {_summary(value)}"]
            else:
                kind = "class" if inspect.isclass(value) else "func"
                lines += [f"   * - :{kind}:`~{value.__module__}.{value.__qualname__}`", f"     - {_summary(value)}"]
        lines.append("")
        lines += _native_classes(module, reexported)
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


def native_members(cls: type) -> list[str]:
    """The public methods of a SWIG class of the plugin, in the header's order (not ``thisown``,
    SWIG's ownership flag, nor the ``SpringLaw`` values, which are plain ints)."""
    return [n for n, v in vars(cls).items() if not n.startswith("_") and callable(getattr(cls, n))
            and not isinstance(v, int)]


def _native_classes(module, names: list[str]) -> list[str]:
    """autoclass sections for the plugin's SWIG classes: their docstrings are the C++ header's
    Doxygen comments, translated by ``swig -doxygen``. A class exported under a former name too
    (``NativeFrictionLeapfrogIntegrator``) gets a short entry under that name, so that references
    to it still resolve."""
    lines = []
    for name in names:
        value = getattr(module, name)
        if not inspect.isclass(value) or value.__module__ not in SKIP:
            continue
        if value.__name__ != name:
            lines += [f".. py:class:: {name}", f"   :module: {module.__name__}", "",
                      f"   The former name of :class:`~{module.__name__}.{value.__name__}`, kept as an alias.", ""]
            continue
        lines += [f".. autoclass:: {module.__name__}::{name}", f"   :members: {', '.join(native_members(value))}",
                  "   :special-members: __init__", "   :undoc-members:", ""]
    return lines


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


def missing_docstrings() -> list[str]:
    """Every public name of the package without a docstring (own or inherited): the modules, the
    classes and functions of :func:`public_names`, and the public methods and properties of
    those classes."""
    missing = []
    for module_name in modules():
        module = importlib.import_module(module_name)
        if not inspect.getdoc(module):
            missing.append(f"module {module_name}")
        if module_name == "openmm_shell.native":  # SWIG classes: their docstrings come from the C++ header
            native = importlib.import_module(module_name)
            for name in ("ShellForce", "FrictionLeapfrogIntegrator") if native.AVAILABLE else ():
                cls = getattr(native, name)
                missing += [f"{module_name}.{name}.{attr}" for attr in ["__init__", *native_members(cls)]
                            if not (getattr(cls, attr).__doc__ or "").strip()]
            continue
        for name in public_names(module_name)[0]:
            value = getattr(module, name)
            if not (inspect.isclass(value) or inspect.isfunction(value)):
                continue
            if not inspect.getdoc(value):
                missing.append(f"{module_name}.{name}")
            if inspect.isclass(value):
                for attr, member in vars(value).items():
                    routine = inspect.isfunction(member) or isinstance(member, (property, classmethod, staticmethod))
                    if not attr.startswith("_") and routine and not inspect.getdoc(getattr(value, attr)):
                        missing.append(f"{module_name}.{name}.{attr}")
    return missing


def require_docstrings(app) -> None:
    """Warn (an error under ``-W``) for each public name without a docstring."""
    for name in missing_docstrings():
        logger.warning("%s has no docstring: every public name needs one (numpydoc format)", name,
                       type="openmm_shell", subtype="missing-docstring")


def _lookup(dotted: str) -> object | None:
    """The object a dotted name refers to (a module, then attributes), or None."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            value = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for part in parts[cut:]:
                value = getattr(value, part)
        except AttributeError:
            return None
        return value
    return None


_CONSTANT_HOMES: dict[int, str] = {}


def _canonical(value: object, found_as: str) -> str | None:
    """Where the API pages document ``value`` (found under the dotted name ``found_as``)."""
    if inspect.ismodule(value):
        return value.__name__
    if inspect.isclass(value) or inspect.isroutine(value) or isinstance(value, property):
        target = value.fget if isinstance(value, property) else value
        module, qualname = getattr(target, "__module__", None), getattr(target, "__qualname__", None)
        return f"{module}.{qualname}" if module and qualname else None
    if not _CONSTANT_HOMES:
        for module_name in modules():
            module = importlib.import_module(module_name)
            for name in documented_constants(module_name):
                _CONSTANT_HOMES.setdefault(id(getattr(module, name, None)), f"{module_name}.{name}")
    name = found_as.rsplit(".", 1)[-1]
    home = _CONSTANT_HOMES.get(id(value))
    return home if home and home.rsplit(".", 1)[-1] == name else None


def resolve_reexports(app, env, node, contnode):
    """``missing-reference``: a Python reference by a name the code can see (a short name imported
    into the docstring's module, a name re-exported by a package) resolves to the page of the
    object it names, so docstrings can use the names their modules use."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    module, cls = node.get("py:module"), node.get("py:class")
    candidates = [target]
    if module:
        candidates += [f"{module}.{cls}.{target}" if cls else None, f"{module}.{target}"]
    targets = []
    for dotted in filter(None, candidates):
        value = _lookup(dotted) if dotted.startswith(PACKAGE) else None
        canonical = None if value is None else _canonical(value, dotted)
        if canonical:
            targets.append(canonical)
    if "." not in target:  # a name the module imports only inside a function: unique in the package?
        homes = _names().get(target, [])
        targets += homes if len(homes) == 1 else []
    domain = env.get_domain("py")
    for canonical in targets:
        found = domain.resolve_xref(env, node["refdoc"], app.builder, "obj", canonical, node, contnode)
        if found is not None:
            return found
    return None


_NAMES: dict[str, list[str]] = {}


def _names() -> dict[str, list[str]]:
    """Each public name defined in the package -> the dotted names of its definitions."""
    if not _NAMES:
        for module_name in modules():
            module = importlib.import_module(module_name)
            defined = [n for n, v in vars(module).items() if not n.startswith("_") and _defined_in(v, module_name)]
            for name in defined + documented_constants(module_name):
                _NAMES.setdefault(name, []).append(f"{module_name}.{name}")
    return _NAMES


def setup(app):
    app.connect("builder-inited", write_pages)
    app.connect("builder-inited", require_docstrings)
    app.connect("missing-reference", resolve_reexports)
    return {"parallel_read_safe": True, "version": "1"}
