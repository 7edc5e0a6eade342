"""The documentation builds without warnings (sphinx -W); the gallery itself runs in test_gallery.py."""

import pathlib
import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # a whole sphinx build; CI runs it (deselect with -m "not slow")

DOCS = pathlib.Path(__file__).resolve().parents[1] / "docs"


def test_docs_build_without_warnings(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("sphinx_gallery")
    pytest.importorskip("myst_parser")
    source = tmp_path / "docs"  # build a copy: sphinx-gallery writes generated pages into its source tree
    shutil.copytree(DOCS, source, ignore=shutil.ignore_patterns("_build", "auto_examples", "gen_modules"))
    result = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-D", "plot_gallery=0",
         "-d", str(tmp_path / "doctrees"), "-b", "html", str(source), str(tmp_path / "html")],
        capture_output=True, text=True, timeout=600,
    )
    assert result.returncode == 0, result.stderr[-5000:]
    assert (tmp_path / "html" / "index.html").exists()
    front = (tmp_path / "html" / "index.html").read_text(encoding="utf-8")
    assert "pydata-sphinx-theme" in front.lower() or "pydata_sphinx_theme" in front  # the theme users know
    assert "copybutton" in front and "the granstat developers" in front  # copy buttons; the copyright holder
    gallery = (tmp_path / "html" / "auto_examples" / "plot_xarray_analysis.html").read_text(encoding="utf-8")
    assert "plot_xarray_analysis.ipynb" in gallery  # the example downloads as a Jupyter notebook
