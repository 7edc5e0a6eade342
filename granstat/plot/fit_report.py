r"""The figure of a fit report: for each snapshot a row of log-log P(f), semilog P(f) and residuals.

See :mod:`granstat.plot` for what each panel shows and leaves out.  The
residual of bin i under a fitted model is the Pearson residual

.. math::

    r_i = \frac{n_i - \mu_i}{\sqrt{\mu_i}}, \qquad
    \mu_i = N \int_{e_i}^{e_{i+1}} p(f) \, \mathrm{d}f,

with N the number of contacts and p the fitted density (times its
``amplitude`` for a binned fit).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from granstat._output import check_output
from granstat.errors import GranstatWarning, InputError
from granstat.fitting import bin_probabilities
from granstat.models import get as get_model
from granstat.plot.axes import FORCE_LABEL, legend_note, thin_log_ticks
from granstat.plot.distribution import draw_density
from granstat.plot.figures import check_dpi, figure_format, finish_figure, new_figure, root_figure
from granstat.plot.style import model_style, paper_curve_style, resolve_style, style_context
from granstat.stats import bin_edges, check_bins, geometric_bin_centres

__all__ = ["plot_fit", "draw_residuals"]


def _has_positive_forces(entry) -> bool:
    """Whether a report entry has something to draw: a positive force, or a binned count."""
    if entry is None:
        return True  # the loop below names it
    if entry.get("forces") is not None:
        return bool(np.any(np.asarray(entry["forces"], dtype=float) > 0))
    return bool(np.any(np.asarray(entry["counts"], dtype=float) > 0))


def _log_bins(entry: dict, bins, spacing):
    """(edges, counts, N, zero count) of a report entry on the fit's bins."""
    if entry.get("forces") is not None:
        forces = np.asarray(entry["forces"], dtype=float)
        positive = forces[forces > 0]
        if positive.size == 0:
            raise InputError("no positive forces to plot", parameter="report")
        edges = bin_edges(positive, bins, spacing)
        counts, _ = np.histogram(positive, bins=edges)
        zeros = int(entry.get("n_zero") or 0) + int(forces.size - positive.size)
        return edges, counts.astype(float), float(forces.size), zeros
    edges = np.asarray(entry["edges"], dtype=float)
    counts = np.asarray(entry["counts"], dtype=float)
    n_total = float(entry.get("n_total") or counts.sum())
    return edges, counts, n_total, 0


def _semilog_bins(entry: dict, log_edges, log_counts, bins, min_share: float):
    """(edges, counts, N, share below the first edge) for the semilog panel.

    Linear bins of the forces (their own: log bins put every weak contact in a
    stack at f = 0), or, where only counts are kept, the fit's bins merged to
    at least a linear bin's width; leading bins that together hold less than ``min_share``
    of the contacts are left out and their share returned.
    """
    if entry.get("forces") is not None:
        forces = np.asarray(entry["forces"], dtype=float)
        n = int(bins) if np.isscalar(bins) else max(len(bins) - 1, 5)
        high = float(forces.max()) if forces.size else 1.0
        edges = np.linspace(0.0, high if high > 0 else 1.0, n + 1)
        counts, _ = np.histogram(forces, bins=edges)
        counts = counts.astype(float)
        total = float(forces.size)
    else:  # only counts: merge neighbouring bins (exactly, counts add) to at least a linear bin's width
        edges, counts = _merge_to_width(np.asarray(log_edges, dtype=float), np.asarray(log_counts, dtype=float),
                                        int(bins) if np.isscalar(bins) else 30)
        total = float(entry.get("n_total") or counts.sum())
    cumulative = np.cumsum(counts)
    first = int(np.searchsorted(cumulative, min_share * total, side="right"))
    first = min(first, counts.size - 1)
    below = float(cumulative[first - 1]) / total if first > 0 else 0.0
    return edges[first:], counts[first:], total, below


def _merge_to_width(edges, counts, n):
    """Join neighbouring bins until each spans at least (range / n): log bins made fit for a linear axis."""
    target = (edges[-1] - edges[0]) / max(n, 1)
    keep, start = [0], 0
    for j in range(1, edges.size):
        if edges[j] - edges[start] >= target * (1 - 1e-12) or j == edges.size - 1:
            keep.append(j)
            start = j
    keep = np.asarray(keep)
    merged = np.add.reduceat(counts, keep[:-1]) if counts.size else counts
    return edges[keep], merged.astype(float)


def _curve(model, result, f):
    values = {p: result.params[p] for p in model.parameters}
    with np.errstate(all="ignore"):
        y = np.asarray(model.pdf(f, values), dtype=float)
    return y * result.params.get("amplitude", 1.0)


def _expected(model, result, edges, n_total):
    values = {p: result.params[p] for p in model.parameters}
    with np.errstate(all="ignore"):
        p = bin_probabilities(model, values, edges)
    return n_total * result.params.get("amplitude", 1.0) * p


def _model_object(report, name):
    return getattr(report, "model_objects", {}).get(name) or get_model(name)


def _delta_label(name, delta):
    if not np.isfinite(delta):
        return name
    return f"{name}  ΔAIC {delta:.1f}" if delta < 10 else f"{name}  ΔAIC {delta:.0f}"


def _check_axes(axes, rows):
    array = np.asarray(axes, dtype=object)
    if array.ndim == 1:
        array = array.reshape(1, -1)
    if array.shape != (rows, 3):
        raise InputError(f"axes must be {rows} row(s) of 3 axes (log-log, semilog, residuals), got shape "
                         f"{array.shape}", parameter="axes")
    return array


def plot_fit(report, snapshot: int | None = None, *, models=None, bins=None, spacing: str | None = None,
             paper_curves=None, axes=None, style=None, path: str | os.PathLike | None = None,
             format: str | None = None, figsize=None, dpi: float | None = None, semilog_min_share: float = 0.005,
             residual_quantile: float = 0.9, legend: bool = True):
    """Plot each snapshot's P(f) with every successful fit and the residuals (see the module docstring).

    Parameters
    ----------
    report
        A :class:`granstat.fitting.FitReport`.
    snapshot
        One snapshot (default: all of them, one row each, at most 8).
    models
        Names of the fits to draw (default: every successful one).
    bins, spacing
        Bins of the log-log panel and the residuals (default: those of the fit).
    paper_curves
        Curves in the paper's own convention, drawn as a pale band of the
        model's colour behind the fits:
        ``[(model name, {"alpha": 1.7, "D": 1.0, "z": 1.0}), ...]`` passed to
        the model's ``paper_curve`` (the symmetric, unnormalized G on f >= 0
        for the fractional models, a (1 - b e^(-c f^2)) e^(-d f) for Mueth).
    axes
        Draw into these axes: one row of 3 (log-log, semilog, residuals) per
        snapshot, as a (rows, 3) array (or 3 axes for one snapshot).
    style
        ``"paper"``, ``"talk"``, a matplotlib style name, a ``.mplstyle`` path,
        a dict of rcParams or a list of them (:func:`granstat.plot.style.style_context`).
    path, format
        Save the figure there (:func:`save_figure`; the format from the suffix
        unless ``format`` is given).  Checked before any drawing.
    figsize, dpi
        Size (default: the style's figure width, a row 0.32 of it tall) and
        the resolution of raster output (default: the style's ``savefig.dpi``).
    semilog_min_share
        The semilog panel starts at the first linear bin from which on the
        data hold all but this share of the contacts (the share below is
        said in the legend).
    residual_quantile
        The residual range is +-max(3, 1.25 x the median over the models of
        this quantile of each model's absolute residuals (the lower median for an even
        number of models)); points beyond are drawn at the edge.
    legend
        Draw each row's legend to the right of its residual panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib as mpl
    from matplotlib.lines import Line2D

    if dpi is not None:
        dpi = check_dpi(dpi)
    if path is not None:
        check_output(path, parameter="path")
        figure_format(path, format)
    if bins is not None:
        check_bins(bins)
    resolve_style(style)
    snapshots = report.snapshots if snapshot is None else [snapshot]
    if snapshot is not None and snapshot not in report.snapshots:
        raise InputError(f"the report has no snapshot {snapshot}; it has {report.snapshots}", parameter="snapshot")
    if snapshot is None:  # every snapshot: those without a positive force (no contact at all, say) are not drawn
        empty = [k for k in snapshots if not _has_positive_forces(report.data.get(k))]
        if empty and len(empty) < len(snapshots):
            warnings.warn(f"plot_fit: snapshot(s) {', '.join(map(str, empty))} have no positive force: not drawn",
                          GranstatWarning, stacklevel=2)
            snapshots = [k for k in snapshots if k not in empty]
    if len(snapshots) > 8:
        raise InputError(f"{len(snapshots)} snapshots: pick one (snapshot=K) or fit fewer", parameter="snapshot")
    if not 0 <= semilog_min_share < 1:
        raise InputError(f"must be in [0, 1), got {semilog_min_share!r}", parameter="semilog_min_share")
    if not 0 < residual_quantile <= 1:
        raise InputError(f"must be in (0, 1], got {residual_quantile!r}", parameter="residual_quantile")
    unknown = sorted(set(models or ()) - set(report.models))
    if unknown:
        raise InputError(f"the report has no fit of {', '.join(unknown)}; it has {', '.join(report.models)}",
                         parameter="models")
    bins = report.attrs.get("bins", 30) if bins is None else bins
    spacing = report.attrs.get("spacing", "log") if spacing is None else spacing
    rows = len(snapshots)
    with style_context(style):
        if axes is None:
            width = float(mpl.rcParams["figure.figsize"][0])
            fig = new_figure(figsize or (width, 0.32 * width * rows + 0.1))
            grid = fig.subplots(rows, 3, squeeze=False)
        else:
            grid = _check_axes(axes, rows)
            fig = root_figure(grid[0, 0])
        panel_in = fig.get_size_inches()[0] / (4.4 if legend else 3.3)
        for row, k in enumerate(snapshots):
            entry = report.data.get(k)
            if entry is None:
                raise InputError(f"the report keeps no data for snapshot {k}", parameter="snapshot")
            chosen = [r for r in report.results if r.snapshot == k and r.success
                      and (models is None or r.model in models)]
            _plot_row(grid[row], report, k, entry, chosen, bins, spacing, paper_curves, semilog_min_share,
                      residual_quantile, legend, panel_in, Line2D)
    return finish_figure(fig, style, path, format, dpi, created=axes is None)


def _plot_row(axes, report, k, entry, chosen, bins, spacing, paper_curves, min_share, quantile, legend, panel_in,
              Line2D):
    import matplotlib as mpl

    ax_log, ax_semi, ax_res = axes
    edges, counts, n_total, zeros = _log_bins(entry, bins, spacing)
    widths = np.diff(edges)
    centres = geometric_bin_centres(edges)
    ax_log.set_xscale("log" if edges[0] > 0 else "linear")
    ax_log.set_yscale("log")
    handles = draw_density(ax_log, centres, counts, widths, n_total)
    s_edges, s_counts, s_total, below = _semilog_bins(entry, edges, counts, bins, min_share)
    ax_semi.set_yscale("log")
    draw_density(ax_semi, 0.5 * (s_edges[:-1] + s_edges[1:]), s_counts, np.diff(s_edges), s_total)
    ax_semi.set_xlim(s_edges[0], s_edges[-1])
    notes = []  # what the panels leave out, said in the legend (nothing is written over the data)
    if below > 0:
        notes.append(legend_note(ax_semi, f"semilog: {100 * below:.2g} % of contacts at f < {s_edges[0]:.2g}"))
    if zeros:
        share = zeros / (n_total + int(entry.get("n_zero") or 0))
        plural = "s" if zeros > 1 else ""
        notes.append(legend_note(ax_log, f"{zeros} zero force{plural} ({100 * share:.2g} %) not on log axes"))
    low = edges[0] if edges[0] > 0 else max(centres[counts > 0].min() / 2, 1e-6)
    grid_log = np.geomspace(low, edges[-1], 400) if edges[0] > 0 else np.linspace(edges[0], edges[-1], 400)
    grid_lin = np.linspace(s_edges[0], s_edges[-1], 400)
    best = min((r.aic for r in chosen if np.isfinite(r.aic)), default=np.nan)
    lw = mpl.rcParams["lines.linewidth"]
    residuals = []
    for result in chosen:
        model = _model_object(report, result.model)
        st = model_style(result.model)
        label = _delta_label(result.model, result.aic - best)
        line, = ax_log.plot(grid_log, _curve(model, result, grid_log), color=st["color"], ls=st["linestyle"], lw=lw,
                            label=label, zorder=3)
        ax_semi.plot(grid_lin, _curve(model, result, grid_lin), color=st["color"], ls=st["linestyle"], lw=lw,
                     label=label, zorder=3)
        handles.append(Line2D([], [], color=st["color"], ls=st["linestyle"], lw=lw, marker=st["marker"],
                              ms=mpl.rcParams["lines.markersize"], label=label))
        mu = _expected(model, result, edges, n_total)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(mu > 0, (counts - mu) / np.sqrt(mu), np.nan)
        residuals.append((st, r))
    for name, params in paper_curves or []:
        model = _model_object(report, name)
        text = ", ".join(f"{p}={v:g}" for p, v in params.items())
        label = f"{name}, paper's\nconvention ({text})"
        for ax, grid in ((ax_log, grid_log), (ax_semi, grid_lin)):
            with np.errstate(all="ignore"):
                ax.plot(grid, model.paper_curve(grid, **params), label=label, zorder=2, **paper_curve_style(name))
        handles.append(Line2D([], [], label=label, **paper_curve_style(name)))
    limit, clipped = draw_residuals(ax_res, centres, edges, residuals, quantile)
    if clipped:
        handles.append(Line2D([], [], ls="none", marker="^", mfc="white", mec="0.3",
                              label=f"residual beyond ±{limit:g}, at the edge"))
    handles.extend(notes)
    ax_res.set_xscale(ax_log.get_xscale())
    for ax in (ax_log, ax_res):
        if ax.get_xscale() == "log":
            thin_log_ticks(ax, "x", panel_in)
    for ax in (ax_log, ax_semi):
        thin_log_ticks(ax, "y", panel_in * 0.8)
    for ax in (ax_log, ax_semi, ax_res):
        ax.set_xlabel(FORCE_LABEL)
    ax_log.set_ylabel("P(f)")
    ax_semi.set_ylabel("P(f)")
    ax_res.set_ylabel("(n − μ) / √μ")
    load = entry.get("applied_load")  # the snapshot's load, where its dataset has one: in every panel's title
    said = f", load {load:.4g} N" if load is not None and np.isfinite(load) else ""
    ax_log.set_title(f"log-log{said}")
    ax_semi.set_title(f"semilog{said}")
    ax_res.set_title(f"residuals (±2 shaded){said}")
    if legend:
        ax_res.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.04, 1.0), borderaxespad=0.0,
                      title=f"snapshot {k}{said}, n = {int(n_total)}", alignment="left")


def draw_residuals(ax, centres, edges, residuals, quantile):
    """Residual points per model, dodged in x, on a robust symmetric range; clipped ones at the edge."""
    import matplotlib as mpl

    # each model's quantile of |r|, then the median over the models: neither one bin nor one model far off
    # (the q-model with k = 3, say) sets the range; what lies beyond is drawn at the edge
    scales = [float(np.quantile(np.abs(r[np.isfinite(r)]), quantile)) for _, r in residuals if np.isfinite(r).any()]
    limit = max(3.0, 1.25 * sorted(scales)[(len(scales) - 1) // 2]) if scales else 3.0  # the lower median
    limit = float(np.ceil(limit))
    ax.axhspan(-2.0, 2.0, color="0.88", lw=0, zorder=0)
    ax.axhline(0.0, color="0.3", lw=0.6, zorder=1)
    log = edges[0] > 0
    step = np.diff(np.log(edges)) if log else np.diff(edges)
    n = len(residuals)
    ms = mpl.rcParams["lines.markersize"] * 0.9
    clipped = False
    for i, (st, r) in enumerate(residuals):
        shift = (i - (n - 1) / 2) * 0.5 / max(n, 1)  # spread the models over half a bin
        x = centres * np.exp(shift * step) if log else centres + shift * step
        ok = np.isfinite(r)
        inside = ok & (np.abs(r) <= limit)
        clipped = clipped or bool(np.any(ok & ~inside))
        ax.plot(x[inside], r[inside], ls="none", marker=st["marker"], ms=ms, color=st["color"], mec=st["color"],
                mfc=st["color"], zorder=3)
        for sign, marker in ((1, "^"), (-1, "v")):
            out = ok & (sign * r > limit)
            if np.any(out):
                ax.plot(x[out], np.full(int(out.sum()), sign * limit), ls="none", marker=marker, ms=ms * 1.1,
                        mfc="white", mec=st["color"], clip_on=False, zorder=4)
    ax.set_ylim(-limit, limit)
    return limit, clipped
