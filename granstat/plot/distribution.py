r"""P(f) drawn as points with Poisson intervals, and the log-log figure of one force sample.

:func:`draw_density` is the data layer of every P(f) panel (those of
:func:`granstat.plot.plot_fit` too): the density of each bin,

.. math::

    P_i = \frac{n_i}{N \, \Delta f_i},

with the 68 % central Poisson interval of its count (Garwood 1936) as error
bar, which never reaches zero, so no bar falls off a log axis.  Bins holding a
single contact are drawn hollow and empty bins as grey marks on the bottom
edge (they cannot sit on a log axis, and are not hidden).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.plot.axes import FORCE_LABEL, label_from_attrs, legend_note, thin_log_ticks
from granstat.plot.figures import figure_format, finish_figure, new_figure, root_figure
from granstat.plot.style import DATA, resolve_style, style_context
from granstat.stats import force_distribution

__all__ = ["garwood_interval", "draw_density", "plot_distribution"]


def garwood_interval(counts):
    """68 % central Poisson interval of each count (Garwood 1936): (low, high), low > 0 for n >= 1."""
    from scipy.stats import chi2

    n = np.asarray(counts, dtype=float)
    low = np.where(n > 0, 0.5 * chi2.ppf(0.16, 2 * np.maximum(n, 1e-300)), 0.0)
    high = 0.5 * chi2.ppf(0.84, 2 * (n + 1))
    return low, high


def draw_density(ax, centres, counts, widths, n_total, *, label="data", empty=True, color=None, marker=None):
    """P(f) with Garwood intervals; single-count bins hollow, empty ones marked on the bottom edge.

    ``color`` and ``marker``: the data's (:data:`granstat.plot.style.DATA`) unless given, as for the
    samples of a series (:func:`granstat.plot.style.series_style`).  The y range covers every sample
    drawn on ``ax`` so far.
    """
    import matplotlib as mpl

    density = counts / (n_total * widths)
    low, high = garwood_interval(counts)
    lower = density - low / (n_total * widths)
    upper = high / (n_total * widths) - density
    ms = mpl.rcParams["lines.markersize"]
    colour = DATA["color"] if color is None else color
    ecolour = DATA["ecolor"] if color is None else color
    mark = DATA["marker"] if marker is None else marker
    full = counts >= 2
    one = counts == 1
    handles = []
    if np.any(full):
        h = ax.errorbar(centres[full], density[full], yerr=[lower[full], upper[full]], fmt=mark, ms=ms,
                        color=colour, ecolor=ecolour, elinewidth=0.8, label=f"{label} (68 % Poisson)",
                        zorder=4)
        handles.append(h)
    if np.any(one):
        h = ax.errorbar(centres[one], density[one], yerr=[lower[one], upper[one]], fmt=mark, ms=ms,
                        mfc="white", mec=colour, color=colour, ecolor=ecolour, elinewidth=0.8,
                        label="1 contact in bin" if color is None else "_nolegend_", zorder=4)
        handles.append(h)
    if empty and np.any(counts == 0):
        h, = ax.plot(centres[counts == 0], np.zeros(int(np.sum(counts == 0))), ls="none",
                     marker=DATA["empty_marker"], ms=ms, mfc="none", mec=DATA["empty_color"], clip_on=False,
                     transform=ax.get_xaxis_transform(), label="empty bin" if color is None else "_nolegend_",
                     zorder=4)
        handles.append(h)
    positive = counts > 0
    if np.any(positive):
        floor = np.min((low / (n_total * widths))[positive]) / 2.0
        ceiling = np.max((high / (n_total * widths))[positive]) * 2.0
        drawn = getattr(ax, "_granstat_density_range", None)  # the samples drawn on ax before this one
        if drawn is not None:
            floor, ceiling = min(floor, drawn[0]), max(ceiling, drawn[1])
        ax._granstat_density_range = (floor, ceiling)
        ax.set_ylim(floor, ceiling)
    return handles


def plot_distribution(forces, *, bins=30, spacing: str = "log", ax=None, label: str = "data", style=None,
                      path=None, format: str | None = None, dpi: float | None = None, color=None, marker=None,
                      title: str | None = None):
    """Log-log P(f) of a sample of normalized forces (or a ``force_distribution`` dataset).

    68 % Poisson (Garwood) intervals; single-count bins hollow, empty bins
    marked on the bottom edge (as in :func:`plot_fit`).  Returns the Figure
    (of ``ax`` when given).

    Parameters
    ----------
    forces : array_like or xarray.Dataset
        Normalized forces f = F/<F>, or the P(f) of :func:`granstat.stats.force_distribution`.
    bins, spacing
        The bins of P(f) when ``forces`` is a sample (as in ``force_distribution``).
    ax : matplotlib.axes.Axes, optional
        Draw into it (several samples on one panel: call once per sample, with ``color`` and
        ``marker`` from :func:`granstat.plot.style.series_style`); default a new figure.
    label : str
        The legend entry of the sample.
    color, marker : optional
        Of the sample's points (default the data's black circles).
    title : str, optional
        The panel's title (say the load: ``"load 490 N"``).
    style, path, format, dpi
        As in :func:`plot_fit`.
    """
    if path is not None:
        figure_format(path, format)
    resolve_style(style)
    dist = forces if isinstance(forces, xr.Dataset) else force_distribution(forces, bins=bins, spacing=spacing)
    created = ax is None
    with style_context(style):
        if ax is None:
            import matplotlib as mpl

            width = float(mpl.rcParams["figure.figsize"][0]) * 0.5
            fig = new_figure((width, 0.8 * width))
            ax = fig.subplots()
        fig = root_figure(ax)
        edges = np.append(dist["bin_left"].values, dist["bin_right"].values[-1])
        counts = dist["count"].values.astype(float) if "count" in dist else \
            dist["density"].values * np.diff(edges) * float(dist.attrs["n_total"])
        n_total = float(dist.attrs.get("n_total", counts.sum()))
        log = dist.attrs.get("spacing", spacing) == "log"
        x = dist["center_geometric"].values if log else dist["center"].values
        draw_density(ax, x, counts, np.diff(edges), n_total, label=label, color=color, marker=marker)
        if title is not None:
            ax.set_title(title, loc="left")
        ax.set_xscale("log" if log else "linear")
        ax.set_yscale("log")
        width = ax.get_position().width * fig.get_size_inches()[0]
        if log:
            thin_log_ticks(ax, "x", width)
        thin_log_ticks(ax, "y", ax.get_position().height * fig.get_size_inches()[1])
        ax.set_xlabel(FORCE_LABEL)
        ax.set_ylabel(label_from_attrs(dist["density"], "P(f)"))
        zeros = int(dist.attrs.get("zero_count", 0) or 0)
        if zeros and log:
            plural = "s" if zeros > 1 else ""
            legend_note(ax, f"{zeros} zero force{plural} ({100 * zeros / n_total:.2g} %) not on the log axis")
    return finish_figure(fig, style, path, format, dpi, created=created)
