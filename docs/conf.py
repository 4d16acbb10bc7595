"""Sphinx configuration of seacosim's documentation: Markdown pages (MyST), API pages from
the docstrings (autodoc), and the pages generated from the code (generate.py). Built with
warnings as errors: `sphinx-build -W -b html docs build/docs` (tests/test_docs.py)."""

import sys
from importlib import metadata
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import generate  # noqa: E402  (beside this file)

project = "seacosim"
author = "seacosim contributors"
release = metadata.version("seacosim")
extensions = ["myst_parser", "sphinx.ext.autodoc"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build"]
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_typehints = "none"
html_theme = "alabaster"
html_static_path = []

generate.write()


def _plain_text(app, what, name, obj, options, lines):
    """The docstrings are plain text (|x| is an absolute value, not a substitution): each is
    shown as written, in a literal block."""
    if lines:
        lines[:] = ["::", ""] + [f"   {line}" for line in lines] + [""]


def setup(app):
    app.connect("autodoc-process-docstring", _plain_text)
