"""Sphinx configuration for reflexsim's API reference (`make docs`, warnings are errors)."""

from __future__ import annotations

import os
import sys
from importlib.metadata import version as _dist_version

sys.path.insert(0, os.path.abspath(".."))

project = "reflexsim"
author = "the reflexsim authors"
release = _dist_version("reflexsim")  # pyproject.toml is the only place the version is written
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "numpydoc",
]
autosummary_generate = True
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types and units
autodoc_default_options = {"members": True, "show-inheritance": True}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
exclude_patterns = ["_build", "api/generated"]
templates_path: list[str] = []
html_theme = "alabaster"
intersphinx_mapping: dict[str, tuple[str, None]] = {}
nitpicky = False
