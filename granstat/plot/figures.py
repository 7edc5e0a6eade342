"""Figure files: the formats granstat writes, the resolution, atomic saving, and new figures.

Every plotting function of :mod:`granstat.plot` builds its figure with
:func:`new_figure` (a :class:`matplotlib.figure.Figure` without pyplot state:
any backend works and nothing opens a window) and ends with
:func:`finish_figure`, which remembers the style it was drawn with and saves it
through :func:`save_figure` when a path is given.
"""

from __future__ import annotations

import math
import os

import numpy as np

from granstat._output import atomic_output, check_output
from granstat.errors import InputError
from granstat.plot.style import style_context

__all__ = ["FIGURE_FORMATS", "MIN_DPI", "MAX_DPI", "figure_format", "check_dpi", "save_figure", "root_figure", "new_figure",
           "finish_figure"]

#: The formats :func:`save_figure` writes.
FIGURE_FORMATS = ("png", "pdf", "svg")
#: the largest resolution a figure is drawn at (dots per inch): 13 in x 2000 dpi is 26 000 pixels
MAX_DPI = 2000
#: the smallest (dots per inch): below it a small font is less than a pixel high, and FreeType refuses to draw it
#: (matplotlib's "invalid ppem value" below 6-8 dpi)
MIN_DPI = 10


def figure_format(path, format: str | None = None, parameter: str | None = "path") -> str:
    """The format a figure at ``path`` is written in: ``format``, else the final suffix.

    Called before any drawing, so a bad name costs nothing.

    Parameters
    ----------
    path : str or os.PathLike
        The figure's file.
    format : {"png", "pdf", "svg"}, optional
        The format (any case); it must agree with the suffix, where there is one.
    parameter : str, optional
        The parameter an error names (default ``"path"``).

    Returns
    -------
    str
        ``"png"``, ``"pdf"`` or ``"svg"``.

    Raises
    ------
    InputError
        No path, an unknown format, or a suffix that contradicts ``format``.
    """
    if path is None:
        raise InputError("a figure needs a path to be written to", parameter=parameter)
    text = os.fspath(path)
    suffix = os.path.splitext(text)[1].lower().lstrip(".")
    if text == "-" and format is None:  # the standard output has no suffix to go by
        raise InputError("a figure written to the standard output (-) needs a format: pass --format png, pdf or svg",
                         parameter=parameter)
    if format is not None:
        if not isinstance(format, str) or format.lower() not in FIGURE_FORMATS:
            raise InputError(f"unknown figure format {format!r}; use {', '.join(FIGURE_FORMATS)}", parameter="format")
        format = format.lower()
        if suffix and suffix != format:
            raise InputError(f"the suffix .{suffix} contradicts format={format!r}", file=text)
        return format
    if suffix not in FIGURE_FORMATS:
        shown = f"suffix .{suffix}" if suffix else "no suffix"
        raise InputError(f"unknown figure format ({shown}): name the file .png, .pdf or .svg (or pass a format)",
                         file=text, parameter=None if text else parameter)
    return suffix


def check_dpi(dpi, parameter: str = "dpi") -> float:
    """A resolution in dots per inch: a number in [MIN_DPI, MAX_DPI]; anything else is an InputError.

    Parameters
    ----------
    dpi : float
        The resolution (dots per inch).
    parameter : str
        The parameter an error names (default ``"dpi"``).

    Returns
    -------
    float
    """
    if isinstance(dpi, bool) or not isinstance(dpi, (int, float, np.integer, np.floating)):
        raise InputError(f"dpi must be a number of dots per inch, got {dpi!r}", parameter=parameter)
    if not (math.isfinite(dpi) and MIN_DPI <= dpi <= MAX_DPI):
        raise InputError(f"dpi must be between {MIN_DPI} and {MAX_DPI}, got {dpi!r}", parameter=parameter)
    return float(dpi)


def _metadata(fmt: str) -> dict:
    # no dates or versions in the files: the same figure gives the same bytes
    if fmt == "png":
        return {"Software": None}
    if fmt == "pdf":
        return {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None}
    if fmt == "svg":
        return {"Date": None, "Creator": None}
    return {}


def save_figure(fig, path, format: str | None = None, *, dpi: float | None = None, style=None, inputs=(),
                fmt: str | None = None, **kwargs) -> str:
    """Write ``fig`` to ``path`` (PNG, PDF or SVG) atomically; return the path.

    The figure goes through :func:`granstat._output.atomic_output`: a unique
    temporary file in the target folder, renamed over ``path`` only once it is
    complete; on any failure it is removed and ``path`` is untouched.  The files
    carry no dates and SVG ids are salted with a fixed string, so the same
    figure gives the same bytes.

    Parameters
    ----------
    fig : matplotlib.figure.Figure or matplotlib.axes.Axes
        The figure (or an Axes on it).
    path : str or os.PathLike
        The file to write.
    format, fmt : {"png", "pdf", "svg"}, optional
        Default: from ``path``'s final suffix (``fmt`` is an alias).
    dpi : float, optional
        Resolution of PNG output (default: the style's).
    style : optional
        In effect while saving, for the settings matplotlib reads then (``savefig.dpi``, PDF
        font type); default the style the figure was drawn with.
    inputs : sequence of paths
        Files the output must not replace (refused).
    **kwargs
        Passed to ``savefig``.

    Returns
    -------
    str
        ``path``.
    """
    if format is not None and fmt is not None and format != fmt:
        raise InputError(f"format={format!r} and fmt={fmt!r} disagree", parameter="format")
    fmt = figure_format(path, format or fmt)
    if dpi is not None:
        dpi = check_dpi(dpi)
    check_output(path, inputs=inputs, parameter="path")
    fig = root_figure(fig)
    style = getattr(fig, "_granstat_style", None) if style is None else style
    with style_context(style):
        import matplotlib as mpl

        if fmt == "svg" and mpl.rcParams["svg.hashsalt"] is None:
            mpl.rcParams["svg.hashsalt"] = "granstat"  # fixed ids: the same figure, the same bytes
        options = {"format": fmt, "metadata": _metadata(fmt), **kwargs}
        if dpi is not None:
            options["dpi"] = dpi
        with atomic_output(path, inputs=inputs, parameter="path") as tmp:
            fig.savefig(tmp, **options)
    return os.fspath(path)


def root_figure(obj):
    """The top-level Figure of an Axes, a SubFigure or a Figure (``obj`` itself when it has none).

    Parameters
    ----------
    obj : matplotlib.axes.Axes, matplotlib.figure.SubFigure or matplotlib.figure.Figure

    Returns
    -------
    matplotlib.figure.Figure
    """
    get = getattr(obj, "get_figure", None)
    if get is not None:
        try:
            root = get(root=True)
        except TypeError:  # matplotlib < 3.10
            root = get()
            while getattr(root, "figure", root) is not root:
                root = root.figure
        if root is not None:
            return root
    return obj


def new_figure(figsize, dpi=None):
    """A constrained-layout Figure outside pyplot, which Jupyter shows without ``%matplotlib inline``.

    Parameters
    ----------
    figsize : (float, float)
        Width x height (in).
    dpi : float, optional
        The resolution (default matplotlib's).

    Returns
    -------
    granstat.plot.notebook.NotebookFigure
        A :class:`matplotlib.figure.Figure`.
    """
    from granstat.plot.notebook import NotebookFigure

    return NotebookFigure(figsize=figsize, dpi=dpi, layout="constrained")


def finish_figure(fig, style, path, format, dpi, created=True):
    """Record the ``style`` ``fig`` was drawn with (for :func:`save_figure`), save it to ``path`` if given; return it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure drawn.
    style : str, dict or list, optional
        The style it was drawn with (applied again when it is saved).
    path : str or os.PathLike, optional
        Where to write it (:func:`save_figure`); None writes nothing.
    format : str, optional
        The file format, default from the suffix of ``path``.
    dpi : float, optional
        The resolution of a PNG (dots per inch).
    created : bool
        Whether the figure was made by the caller's function (default True).  A
        figure the caller brought (``created=False``) keeps the style it already records.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    if created or getattr(fig, "_granstat_style", None) is None:
        fig._granstat_style = style  # what save_figure applies later (PDF font type, dpi)
    if path is not None:
        save_figure(fig, path, format, dpi=dpi, style=style)
    return fig
