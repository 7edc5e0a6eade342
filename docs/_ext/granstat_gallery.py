"""Sphinx-gallery helpers of granstat's docs: the tutorial order and a scraper for pyplot-free figures.

Both are referred to by name in ``docs/conf.py`` (``"granstat_gallery.TutorialOrder"``,
``"granstat_gallery.figure_scraper"``), so the configuration stays picklable.
"""

from __future__ import annotations

import os
import weakref
from pathlib import PurePosixPath

#: The order a reader meets the tutorials in; files not listed follow, by name.
ORDER = (
    "plot_quickstart.py",
    "plot_simulate_and_fit.py",
    "plot_lammps_liggghts.py",
    "plot_carbon_paper.py",
    "plot_xarray_analysis.py",
    "plot_custom_plugin.py",
    "plot_special_functions.py",
    "plot_paper_short.py",
)


class TutorialOrder:
    """``within_subsection_order`` key: the files of :data:`ORDER` first, in that order."""

    def __init__(self, src_dir: str) -> None:
        self.src_dir = src_dir

    def __call__(self, filename: str) -> tuple[int, str]:
        name = os.path.basename(filename)
        return (ORDER.index(name) if name in ORDER else len(ORDER), name)

    def __repr__(self) -> str:
        return "<TutorialOrder>"


_seen: dict[str, weakref.WeakSet] = {}


def figure_scraper(block, block_vars, gallery_conf) -> str:
    """Scrape :class:`matplotlib.figure.Figure` objects that pyplot does not manage.

    granstat's plotting functions (``report.plot()``, :mod:`granstat.plot`)
    build figures without pyplot, so the default matplotlib scraper, which
    asks pyplot for its figures, does not see them.  This scraper looks for
    such figures (or axes on them) among the example's global variables and
    saves each one once, after the code block that made it.  It must run
    before the matplotlib scraper (which closes pyplot's figures, after which
    they would look unmanaged), so it is listed first in ``image_scrapers``.
    """
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen = _seen.setdefault(str(block_vars.get("src_file")), weakref.WeakSet())
    figures = []
    for value in list(block_vars["example_globals"].values()):
        figure = value.figure if isinstance(value, Axes) else value
        if not isinstance(figure, Figure) or figure in seen:
            continue
        if figure.canvas.manager is not None:  # a pyplot figure: the matplotlib scraper saves it
            seen.add(figure)
        elif all(figure is not f for f in figures):
            figures.append(figure)
    paths = []
    for figure in figures:
        seen.add(figure)
        path = PurePosixPath(block_vars["image_path_iterator"].next())
        figure.savefig(path)
        paths.append(path)
    if not paths:
        return ""
    return figure_rst(paths, gallery_conf["src_dir"])
