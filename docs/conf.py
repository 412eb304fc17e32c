"""Sphinx configuration for the dafgen documentation.

Build (warnings are errors, as in CI)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

The API reference is generated from the docstrings of the public names of ``dafgen`` and of
the wing packages (``dafgen.vehicle``, ``dafgen.road``, ``dafgen.screening``,
``dafgen.codegen``) by autosummary, recursively, so it follows the modules as they move.
"""

import os
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

project = "dafgen"
author = "the dafgen project"
copyright = "2026, the dafgen project"
try:
    from importlib.metadata import version as _version

    release = _version("dafgen")
except Exception:  # pragma: no cover - building from a tree that is not installed
    release = "0.1.0"
version = release

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "dafgen_docs",  # docs/_ext: |x| in docstrings, the cli-help directive
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
# design/: design notes for developers (work in progress), not published
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "_templates", "_ext", "design"]
templates_path = ["_templates"]

# MyST: the Markdown pages use $...$ only as text, so dollar math stays off; headings get
# anchors so that pages can link to sections.
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# autodoc / autosummary: stubs are written on every build into api/_autosummary (ignored by
# git), so a module split or a new module shows up without editing these pages.
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "none"

# numpydoc: no member tables inside class pages (autodoc lists the members), no validation
# checks by default (the docstrings are checked by reading them; the build still fails on
# every docstring that numpydoc cannot parse).
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks = set()
numpydoc_xref_param_type = False

html_theme = "pydata_sphinx_theme"
html_title = "dafgen"
html_static_path = ["_static"]
html_theme_options = {
    "navigation_depth": 3,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_show_sourcelink = False
