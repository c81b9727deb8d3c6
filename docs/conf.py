"""Sphinx configuration of the equivsys documentation site (``make docs``)."""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent / "src"))

import equivsys  # noqa: E402

project = "equivsys"
author = "equivsys developers"
copyright = "equivsys developers"  # noqa: A001
release = version = equivsys.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "apigen",
    "tutorials",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_ext", "tutorials/data", "tutorials/_out", "Thumbs.db"]

# autodoc / autosummary: the pages come from apigen.py (one per module, from __all__)
autosummary_generate = False
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
autodoc_inherit_docstrings = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# MyST: the narrative pages are the Markdown files of docs/
myst_enable_extensions = ["dollarmath", "deflist"]
myst_heading_anchors = 3

html_theme = "furo"
html_title = f"equivsys {release}"
html_static_path: list[str] = []
