"""Sphinx configuration of the openmm-shell documentation site.

Build (from the repository root): ``python -m sphinx -W --keep-going -b html docs docs/_build/html``.
Every warning is an error there: a broken reference, a public name without a docstring (numpydoc's
GL08 check), a tutorial that raises, or a scene key the generated table misses.
"""

from __future__ import annotations

import sys
from pathlib import Path

import openmm_shell

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

project = "openmm-shell"
author = "the openmm-shell developers"
copyright = "2026, " + author
release = version = openmm_shell.__version__

extensions = [
    "myst_nb",  # MyST Markdown pages (README, REPRODUCTION.md and docs/*.md as they are) and executed tutorials
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "scene_keys",  # the scene-key tables, generated from openmm_shell/run/schema.py
    "api_pages",  # one API page per module, every public name
    "gallery",  # the figure gallery, read from REPRODUCTION.md
]

# Every cross-reference must resolve (a broken one is a warning, an error under -W); names of other
# libraries (and of the standard library) are left as literals, since the build reaches no network for their
# inventories.
nitpicky = True
nitpick_ignore_regex = [(r"py:.*", r"(numpy|scipy|matplotlib|openmm|dask|meshio|mdtraj|collections)(\..*)?")]
# swig -doxygen writes the type of an argument with a default as "float, optional" (numpydoc's words),
# whose "optional" a :type: field would look up as a class.
nitpick_ignore = [("py:class", "optional")]

source_suffix = {".md": "myst-nb", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "**.ipynb_checkpoints", "_templates"]
templates_path = ["_templates"]

# --- MyST and the tutorials ---------------------------------------------------------------------
# No MathJax: it loads from a CDN, and the site must read offline; formulas are plain text, as in
# the README.
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = "force"  # every build runs every tutorial: a tutorial that breaks, breaks the build
nb_execution_raise_on_error = True
nb_execution_timeout = 120
nb_execution_show_tb = True
nb_merge_streams = False

# --- API reference ------------------------------------------------------------------------------
autosummary_generate = False  # docs/_ext/api_pages.py writes the pages itself
# Undocumented members are left out of the pages (dataclass fields are in their class's Parameters
# section); api_pages.require_docstrings fails the build for a public name without a docstring.
autodoc_default_options = {"member-order": "bysource"}
add_module_names = False
toc_object_entries_show_parents = "hide"
autodoc_typehints = "none"  # numpydoc's Parameters sections say type, shape, dtype and unit
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = False
# A public name without a docstring is a warning, hence an error under -W: docs/_ext/api_pages.py
# checks it (numpydoc's own GL08 validation stops the build on an object whose
# Python source inspect cannot find).
numpydoc_xref_param_type = False

TUTORIALS = [path.stem for path in (DOCS / "tutorials").glob("*.md") if path.stem != "index"]

# --- HTML ---------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"openmm-shell {release}"
html_theme_options = {
    "navigation_depth": 4,
    "show_toc_level": 2,
    "navbar_align": "left",
    # the scene-key tables and the tutorials' code need the width of the page-toc column
    "secondary_sidebar_items": {"**": ["page-toc"], "scenes": [],
                                **{f"tutorials/{name}": [] for name in TUTORIALS}},
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_sidebars = {"index": [], "gallery": []}
html_static_path = ["_static"]
html_css_files = ["site.css"]


# --- Pages included from the repository root ----------------------------------------------------
#: Links in README.md and REPRODUCTION.md, which are written from the repository root, as they
#: resolve from docs/ (where every page that includes them lives).
ROOT_LINKS = {"](plugin/README.md)": "](native-plugin.md)", "](REPRODUCTION.md)": "](reproduction.md)",
              "](README.md)": "](index.md)", "](docs/": "]("}


def _root_links(app, relative_path, parent_docname, content) -> None:
    """``include-read``: rewrite the root-relative links of an included top-level file."""
    if Path(relative_path).parent == Path(".."):
        for old, new in ROOT_LINKS.items():
            content[0] = content[0].replace(old, new)


def setup(app):
    app.connect("include-read", _root_links)
