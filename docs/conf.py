"""Sphinx configuration of the polyworld docs: furo, MyST Markdown, autodoc; ``make docs`` builds it.

The environment pages (``environments/``) are generated at every build from the registry
by the local extension ``_ext/polyworld_envs.py``; ``_ext/markdown_docstrings.py`` lets autodoc
read the environments' docstrings, which are Markdown (Gymnasium's format).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import polyworld  # noqa: E402

project = "polyworld"
author = "the polyworld developers"
copyright = "the polyworld developers"
release = polyworld.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.napoleon",
    "markdown_docstrings",
    "polyworld_envs",
]

source_suffix = {".md": "markdown"}
root_doc = "index"
# the build, the extensions, the trained models and run logs, and the tables that agents/ writes (benchmark.md,
# levels_benchmark/table.md: the environment pages and the benchmarks page show their rows)
exclude_patterns = ["_build", "_ext", "benchmark/**", "levels_benchmark/runs/**", "levels_benchmark/table.md", "benchmark.md"]

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist", "attrs_inline", "attrs_block"]
myst_heading_anchors = 3
myst_dmath_double_inline = True

autodoc_default_options = {"members": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
# a method without a docstring of its own is not listed with its base class's text (PettingZoo's, Gymnasium's)
autodoc_inherit_docstrings = False
# the docstrings' sections are NumPy's; a class's "Attributes" become fields (its properties are members already)
napoleon_google_docstring = False
napoleon_use_ivar = True
add_module_names = False

html_theme = "furo"
html_title = f"polyworld {release}"
html_static_path = ["_static"]
html_css_files = ["polyworld.css"]
html_show_sourcelink = False
html_copy_source = False
html_last_updated_fmt = None
