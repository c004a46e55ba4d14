"""Sphinx configuration of pllsway's documentation (built by `make docs`, offline)."""

import os
from pathlib import Path

import pllsway

ROOT = Path(__file__).resolve().parents[1]
project = "pllsway"
author = "the pllsway developers"
copyright = f"2026, {author}"  # noqa: A001 - Sphinx's name; the footer shows it
release = version = pllsway.__version__
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.autosummary",
              "sphinx.ext.mathjax", "numpydoc", "sphinx_gallery.gen_gallery"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "auto_examples/*.zip", "auto_examples/*.json", "auto_examples/*.md5",
                    "auto_examples/*.codeobj.json"]
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]
html_theme = "alabaster"
html_title = f"pllsway {release}"
# wide enough for the examples' 88-character lines (alabaster's 940 px clips them)
html_theme_options = {"page_width": "1180px", "body_max_width": "none"}
autosummary_generate = True
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
suppress_warnings = ["myst.header"]
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "remove_config_comments": True,
    "download_all_examples": False,
    "matplotlib_animations": False,
    # no sg_execution_times.rst written into the sources on every build
    "write_computation_times": False,
}
# the public data sets come from the local stand-in for their origins on offline machines
os.environ.setdefault("MPLBACKEND", "Agg")
