"""Sphinx configuration of granstat's documentation (sphinx + sphinx-gallery + MyST)."""

import os
import sys

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "_ext"))  # granstat_gallery

import granstat  # noqa: E402

project = "granstat"
author = "the granstat developers"
copyright = "2026, the granstat developers"
release = granstat.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
    "sphinx_copybutton",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "description"  # the annotations of a signature, listed with its parameters
autodoc_typehints_description_target = "documented"  # no "Return type: None", no parameter with a type only
toc_object_entries_show_parents = "hide"  # "on this page" lists the objects by their short names
napoleon_numpy_docstring = True
napoleon_custom_sections = [("Options", "params_style")]  # sources list their keyword options there
myst_heading_anchors = 3
suppress_warnings = ["myst.header", "config.cache"]
exclude_patterns = ["_build", "paper_tables.md", "paper_selection.md", "paper_rattlers.md", "paper_chains.md", "fitting_selection.md", "benchmarks/*.md", "examples/scenes/*", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.md5", "auto_examples/*.json",
                    "_ext/*"]
html_theme = "pydata_sphinx_theme"  # the theme of numpy, scipy, pandas and xarray
html_static_path = ["_static"]
html_css_files = ["granstat.css"]
html_title = f"granstat {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "navbar_align": "left",
    "header_links_before_dropdown": 6,
}
html_sidebars = {"index": []}  # the front page uses the whole width
copybutton_prompt_text = r">>> |\.\.\. |\$ "  # copy the commands, not the prompts
copybutton_prompt_is_regexp = True

sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "remove_config_comments": True,
    # the reading order of the tutorials (docs/_ext/granstat_gallery.py)
    "within_subsection_order": "granstat_gallery.TutorialOrder",
    # granstat's figures are built without pyplot: the first scraper saves them
    "image_scrapers": ("granstat_gallery.figure_scraper", "matplotlib"),
    "download_all_examples": False,  # each example still offers its .py and .ipynb (a Jupyter notebook)
    "plot_gallery": "True",
}
