"""Figures of P(f), fitted models and force networks, in the layout of the paper's Figs. 1-4.

Each snapshot of a fit is a row of three panels:

* **log-log** P(f) on the fit's bins, with 68 % Poisson (Garwood) intervals,
  which never reach zero, so no error bar falls off a log axis; bins holding
  a single contact are drawn hollow and empty bins as grey marks on the
  bottom edge (they cannot sit on a log axis, and are not hidden); zero
  forces, which no log axis shows, are counted in the legend;
* **semilog** P(f) (log P, linear f) on linear bins of its own, so weak
  contacts are not a stack of log bins at f = 0; the panel starts where the
  data have mass (leading bins that together hold less than
  ``semilog_min_share`` of the contacts are left out) and the legend says
  which share of the contacts lies below its left edge;
* **residuals** (n - mu) / sqrt(mu) of every model on the log bins, as points
  (no lines across gaps; each model its own marker), with the +-2 band; the
  symmetric range is set by a robust quantile of each model's residuals (the
  median over the models), so neither one bin nor one model far off can set
  it, and points beyond it are drawn at the edge as hollow triangles.

The legend of each row stands outside the data, to the right of the row, and
nothing is written over the data: what a panel leaves out is said in the legend.
Colours, line styles and markers come from :mod:`granstat.plot_style`, so a
model looks the same in every figure; ``style=`` applies ``"paper"``,
``"talk"`` or any matplotlib style while drawing and saving.

Every function returns the :class:`matplotlib.figure.Figure` (built without
pyplot state: any backend works and nothing opens a window), takes ``ax=`` or
``axes=`` to draw into a figure of the user's own, and writes PNG, PDF or SVG
through :func:`save_figure` (atomic; the format from the suffix or
``format=``).  Axis labels come from the variables' ``long_name``/``units``.
"""

from __future__ import annotations

import os

import numpy as np

from granstat.errors import InputError
from granstat.plot_style import DATA, RATTLER_COLOR, ROSE_COLOR, model_style, paper_curve_style, style_context
from granstat.plot_style import resolve_style

__all__ = ["plot_fit", "plot_distribution", "force_network", "rose", "label_from_attrs", "save_figure", "figure_format",
           "check_dpi", "FIGURE_FORMATS"]

#: The formats :func:`save_figure` writes.
FIGURE_FORMATS = ("png", "pdf", "svg")
#: the largest resolution a figure is drawn at (dots per inch): 13 in x 2000 dpi is 26 000 pixels
MAX_DPI = 2000
_FORCE_LABEL = "normalized force f = F/⟨F⟩"


# ----------------------------------------------------------------------------- files
def figure_format(path, format: str | None = None, parameter: str | None = "path") -> str:
    """The format a figure at ``path`` is written in: ``format``, else the final suffix; an InputError otherwise.

    Called before any drawing, so a bad name costs nothing.
    """
    if path is None:
        raise InputError("a figure needs a path to be written to", parameter=parameter)
    text = os.fspath(path)
    suffix = os.path.splitext(text)[1].lower().lstrip(".")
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
    """A resolution in dots per inch: a number in [1, MAX_DPI]; anything else is an InputError."""
    import math

    if isinstance(dpi, bool) or not isinstance(dpi, (int, float, np.integer, np.floating)):
        raise InputError(f"dpi must be a number of dots per inch, got {dpi!r}", parameter=parameter)
    if not (math.isfinite(dpi) and 1 <= dpi <= MAX_DPI):
        raise InputError(f"dpi must be between 1 and {MAX_DPI}, got {dpi!r}", parameter=parameter)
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

    The format is ``format`` (or its alias ``fmt``), else that of ``path``'s
    final suffix.  The figure goes through :func:`granstat._output.atomic_output`:
    a unique temporary file in the target folder, renamed over ``path`` only
    once it is complete; on any failure it is removed and ``path`` is
    untouched; a path that is one of ``inputs`` is refused.  The files carry
    no dates and SVG ids are salted with a fixed string, so the same figure
    gives the same bytes.  ``style`` (default: the style the figure was drawn
    with) is in effect while saving, for the settings matplotlib reads then
    (``savefig.dpi``, PDF font type).  Further keywords go to ``savefig``.
    """
    from granstat._output import atomic_output, check_output

    if format is not None and fmt is not None and format != fmt:
        raise InputError(f"format={format!r} and fmt={fmt!r} disagree", parameter="format")
    fmt = figure_format(path, format or fmt)
    if dpi is not None:
        dpi = check_dpi(dpi)
    check_output(path, inputs=inputs, parameter="path")
    fig = _root_figure(fig)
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


def _root_figure(obj):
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


def _new_figure(figsize, dpi=None):
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, dpi=dpi, layout="constrained")


def _finish(fig, style, path, format, dpi, created=True):
    if created or getattr(fig, "_granstat_style", None) is None:
        fig._granstat_style = style  # what save_figure applies later (PDF font type, dpi)
    if path is not None:
        save_figure(fig, path, format, dpi=dpi, style=style)
    return fig


# ----------------------------------------------------------------------------- labels
def label_from_attrs(da, fallback: str = "") -> str:
    """``long_name [units]`` of a DataArray (units ``1`` left out), as xarray's plot labels."""
    attrs = getattr(da, "attrs", {}) or {}
    name = attrs.get("long_name") or attrs.get("standard_name") or getattr(da, "name", None) or fallback
    units = attrs.get("units")
    return f"{name} [{units}]" if units and units != "1" else str(name)


def _thin_log_ticks(ax, axis: str, width_in: float) -> None:
    """Log ticks whose labels fit the panel (call once the limits are set).

    Over 2 decades or more: as many labelled decades as fit.  Under 2 decades
    (one decade label or none would be left): labels at 1, 2, 5 (or 1, 3, or
    1) times the powers of ten, written as plain numbers (0.2, 0.5, 1, 2, 5),
    as many as fit.
    """
    import matplotlib as mpl
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    size = mpl.rcParams[f"{axis}tick.labelsize"]
    size = mpl.font_manager.FontProperties(size=size).get_size_in_points()
    target = ax.xaxis if axis == "x" else ax.yaxis
    low, high = sorted(ax.get_xlim() if axis == "x" else ax.get_ylim())
    target.set_minor_locator(LogLocator(base=10.0, subs=np.arange(2, 10) * 0.1, numticks=100))
    target.set_minor_formatter(NullFormatter())
    if low > 0 and np.log10(high / low) < 2:
        label_in = (2.8 if axis == "x" else 1.8) * size / 72.0  # "0.05" is about 2.8 em wide
        fit = max(2, int(width_in / label_in))
        decades = np.arange(np.floor(np.log10(low)), np.ceil(np.log10(high)) + 1)
        for subs in ((1.0, 2.0, 5.0), (1.0, 3.0), (1.0,)):
            ticks = [m * 10.0**d for d in decades for m in subs]
            if sum(low <= t <= high for t in ticks) <= fit:
                break
        target.set_major_locator(LogLocator(base=10.0, subs=subs, numticks=100))
        target.set_major_formatter(FuncFormatter(lambda value, pos: f"{value:g}"))
        return
    label_in = (3.6 if axis == "x" else 1.8) * size / 72.0  # "10^-6" is about 3.6 em wide, 1.8 em tall
    target.set_major_locator(LogLocator(base=10.0, numticks=max(3, int(width_in / label_in))))


# ----------------------------------------------------------------------------- data
def _garwood(counts):
    """68 % central Poisson interval of each count (Garwood 1936): (low, high), low > 0 for n >= 1."""
    from scipy.stats import chi2

    n = np.asarray(counts, dtype=float)
    low = np.where(n > 0, 0.5 * chi2.ppf(0.16, 2 * np.maximum(n, 1e-300)), 0.0)
    high = 0.5 * chi2.ppf(0.84, 2 * (n + 1))
    return low, high


def _log_bins(entry: dict, bins, spacing):
    """(edges, counts, N, zero count) of a report entry on the fit's bins."""
    from granstat.stats import bin_edges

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


def _centres(edges):
    left, right = edges[:-1], edges[1:]
    return np.where(left > 0, np.sqrt(np.abs(left * right)), 0.5 * (left + right))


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


def _draw_data(ax, centres, counts, widths, n_total, *, label="data", empty=True):
    """P(f) with Garwood intervals; single-count bins hollow, empty ones marked on the bottom edge."""
    import matplotlib as mpl

    density = counts / (n_total * widths)
    low, high = _garwood(counts)
    lower = density - low / (n_total * widths)
    upper = high / (n_total * widths) - density
    ms = mpl.rcParams["lines.markersize"]
    full = counts >= 2
    one = counts == 1
    handles = []
    if np.any(full):
        h = ax.errorbar(centres[full], density[full], yerr=[lower[full], upper[full]], fmt=DATA["marker"], ms=ms,
                        color=DATA["color"], ecolor=DATA["ecolor"], elinewidth=0.8, label=f"{label} (68 % Poisson)",
                        zorder=4)
        handles.append(h)
    if np.any(one):
        h = ax.errorbar(centres[one], density[one], yerr=[lower[one], upper[one]], fmt=DATA["marker"], ms=ms,
                        mfc="white", mec=DATA["color"], color=DATA["color"], ecolor=DATA["ecolor"], elinewidth=0.8,
                        label="1 contact in bin", zorder=4)
        handles.append(h)
    if empty and np.any(counts == 0):
        h, = ax.plot(centres[counts == 0], np.zeros(int(np.sum(counts == 0))), ls="none",
                     marker=DATA["empty_marker"], ms=ms, mfc="none", mec=DATA["empty_color"], clip_on=False,
                     transform=ax.get_xaxis_transform(), label="empty bin", zorder=4)
        handles.append(h)
    positive = counts > 0
    if np.any(positive):
        floor = np.min((low / (n_total * widths))[positive])
        ceiling = np.max((high / (n_total * widths))[positive])
        ax.set_ylim(floor / 2.0, ceiling * 2.0)
    return handles


def _note(ax, text):
    """An entry without a mark, in the axes' legend handles (so ``ax.legend()`` shows it too)."""
    line, = ax.plot([], [], ls="none", marker="none", label=text)
    return line


def _curve(model, result, f):
    values = {p: result.params[p] for p in model.parameters}
    with np.errstate(all="ignore"):
        y = np.asarray(model.pdf(f, values), dtype=float)
    return y * result.params.get("amplitude", 1.0)


def _expected(model, result, edges, n_total):
    from granstat.fitting.probabilities import bin_probabilities

    values = {p: result.params[p] for p in model.parameters}
    with np.errstate(all="ignore"):
        p = bin_probabilities(model, values, edges)
    return n_total * result.params.get("amplitude", 1.0) * p


def _model_object(report, name):
    from granstat.models import get as get_model

    return getattr(report, "model_objects", {}).get(name) or get_model(name)


def _delta_label(name, delta):
    if not np.isfinite(delta):
        return name
    return f"{name}  ΔAIC {delta:.1f}" if delta < 10 else f"{name}  ΔAIC {delta:.0f}"


# ----------------------------------------------------------------------------- P(f) with fits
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
        a dict of rcParams or a list of them (:func:`granstat.plot_style.style_context`).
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
        from granstat._output import check_output

        check_output(path, parameter="path")
        figure_format(path, format)
    if bins is not None:
        from granstat.stats import check_bins

        check_bins(bins)
    resolve_style(style)
    snapshots = report.snapshots if snapshot is None else [snapshot]
    if snapshot is not None and snapshot not in report.snapshots:
        raise InputError(f"the report has no snapshot {snapshot}; it has {report.snapshots}", parameter="snapshot")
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
            fig = _new_figure(figsize or (width, 0.32 * width * rows + 0.1))
            grid = fig.subplots(rows, 3, squeeze=False)
        else:
            grid = _check_axes(axes, rows)
            fig = _root_figure(grid[0, 0])
        panel_in = fig.get_size_inches()[0] / (4.4 if legend else 3.3)
        for row, k in enumerate(snapshots):
            entry = report.data.get(k)
            if entry is None:
                raise InputError(f"the report keeps no data for snapshot {k}", parameter="snapshot")
            chosen = [r for r in report.results if r.snapshot == k and r.success
                      and (models is None or r.model in models)]
            _plot_row(grid[row], report, k, entry, chosen, bins, spacing, paper_curves, semilog_min_share,
                      residual_quantile, legend, panel_in, Line2D)
    return _finish(fig, style, path, format, dpi, created=axes is None)


def _plot_row(axes, report, k, entry, chosen, bins, spacing, paper_curves, min_share, quantile, legend, panel_in,
              Line2D):
    import matplotlib as mpl

    ax_log, ax_semi, ax_res = axes
    edges, counts, n_total, zeros = _log_bins(entry, bins, spacing)
    widths = np.diff(edges)
    centres = _centres(edges)
    ax_log.set_xscale("log" if edges[0] > 0 else "linear")
    ax_log.set_yscale("log")
    handles = _draw_data(ax_log, centres, counts, widths, n_total)
    s_edges, s_counts, s_total, below = _semilog_bins(entry, edges, counts, bins, min_share)
    ax_semi.set_yscale("log")
    _draw_data(ax_semi, 0.5 * (s_edges[:-1] + s_edges[1:]), s_counts, np.diff(s_edges), s_total)
    ax_semi.set_xlim(s_edges[0], s_edges[-1])
    notes = []  # what the panels leave out, said in the legend (nothing is written over the data)
    if below > 0:
        notes.append(_note(ax_semi, f"semilog: {100 * below:.2g} % of contacts at f < {s_edges[0]:.2g}"))
    if zeros:
        share = zeros / (n_total + int(entry.get("n_zero") or 0))
        plural = "s" if zeros > 1 else ""
        notes.append(_note(ax_log, f"{zeros} zero force{plural} ({100 * share:.2g} %) not on log axes"))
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
    limit, clipped = _draw_residuals(ax_res, centres, edges, residuals, quantile)
    if clipped:
        handles.append(Line2D([], [], ls="none", marker="^", mfc="white", mec="0.3",
                              label=f"residual beyond ±{limit:g}, at the edge"))
    handles.extend(notes)
    ax_res.set_xscale(ax_log.get_xscale())
    for ax in (ax_log, ax_res):
        if ax.get_xscale() == "log":
            _thin_log_ticks(ax, "x", panel_in)
    for ax in (ax_log, ax_semi):
        _thin_log_ticks(ax, "y", panel_in * 0.8)
    for ax in (ax_log, ax_semi, ax_res):
        ax.set_xlabel(_FORCE_LABEL)
    ax_log.set_ylabel("P(f)")
    ax_semi.set_ylabel("P(f)")
    ax_res.set_ylabel("(n − μ) / √μ")
    ax_log.set_title("log-log")
    ax_semi.set_title("semilog")
    ax_res.set_title("residuals (±2 shaded)")
    if legend:
        ax_res.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.04, 1.0), borderaxespad=0.0,
                      title=f"snapshot {k}, n = {int(n_total)}", alignment="left")


def _draw_residuals(ax, centres, edges, residuals, quantile):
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


# ----------------------------------------------------------------------------- one distribution
def plot_distribution(forces, *, bins=30, spacing: str = "log", ax=None, label: str = "data", style=None,
                      path=None, format: str | None = None, dpi: float | None = None):
    """Log-log P(f) of a sample of normalized forces (or a ``force_distribution`` dataset).

    68 % Poisson (Garwood) intervals; single-count bins hollow, empty bins
    marked on the bottom edge (as in :func:`plot_fit`).  Returns the Figure
    (of ``ax`` when given).
    """
    import xarray as xr

    from granstat.stats import force_distribution

    if path is not None:
        figure_format(path, format)
    resolve_style(style)
    dist = forces if isinstance(forces, xr.Dataset) else force_distribution(forces, bins=bins, spacing=spacing)
    created = ax is None
    with style_context(style):
        if ax is None:
            import matplotlib as mpl

            width = float(mpl.rcParams["figure.figsize"][0]) * 0.5
            fig = _new_figure((width, 0.8 * width))
            ax = fig.subplots()
        fig = _root_figure(ax)
        edges = np.append(dist["bin_left"].values, dist["bin_right"].values[-1])
        counts = dist["count"].values.astype(float) if "count" in dist else \
            dist["density"].values * np.diff(edges) * float(dist.attrs["n_total"])
        n_total = float(dist.attrs.get("n_total", counts.sum()))
        log = dist.attrs.get("spacing", spacing) == "log"
        x = dist["center_geometric"].values if log else dist["center"].values
        _draw_data(ax, x, counts, np.diff(edges), n_total, label=label)
        ax.set_xscale("log" if log else "linear")
        ax.set_yscale("log")
        width = ax.get_position().width * fig.get_size_inches()[0]
        if log:
            _thin_log_ticks(ax, "x", width)
        _thin_log_ticks(ax, "y", ax.get_position().height * fig.get_size_inches()[1])
        ax.set_xlabel(_FORCE_LABEL)
        ax.set_ylabel(label_from_attrs(dist["density"], "P(f)"))
        zeros = int(dist.attrs.get("zero_count", 0) or 0)
        if zeros and log:
            plural = "s" if zeros > 1 else ""
            _note(ax, f"{zeros} zero force{plural} ({100 * zeros / n_total:.2g} %) not on the log axis")
    return _finish(fig, style, path, format, dpi, created=created)


# ----------------------------------------------------------------------------- networks
def force_network(ds, snapshot: int = 0, *, ax=None, max_linewidth: float | None = None,
                  show_particles: bool = True, include_walls: bool = True, title: str | None = None, style=None,
                  path=None, format: str | None = None, dpi: float | None = None, rattlers=None):
    """Draw the force network of one snapshot, as the paper's Fig. 1: a segment between the centres
    of every two particles in contact, its width proportional to the normal force.

    Needs particle positions ``x`` and ``z`` (m; ``y`` is used when there is no ``z`` or every
    ``z`` is the same, as in 2D LAMMPS packs), ``radius``
    and the contact ids.  A wall contact is drawn from the particle centre to the contact point
    (``contact_x``/``contact_z``) when the dataset has it.  Widths are ``max_linewidth * F / max F``
    (default: 3 x the style's line width).
    ``rattlers``: ``True`` (found by :func:`granstat.network.coordination` with its default
    ``zmin``), an int (that ``zmin``) or a boolean per particle: rattlers are drawn filled in
    vermillion.  Returns the Figure (of ``ax`` when given).
    """
    import matplotlib as mpl
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    if path is not None:
        figure_format(path, format)
    resolve_style(style)
    k = ds.granstat.check_snapshot(snapshot)
    vertical = "z" if "z" in ds and np.ptp(np.nan_to_num(np.asarray(ds["z"].values))) > 0 else "y"
    for name in ("x", vertical, "particle_i", "particle_j"):
        if name not in ds:
            raise InputError(f"a force network needs {name!r} in the dataset", parameter="ds")
    sl = ds.granstat.contact_slice(k)

    def positions(name):
        values = ds[name].values
        return values[k] if values.ndim == 2 else values

    x, z = positions("x"), positions(vertical)
    ids = ds["particle_id"].values if "particle_id" in ds.coords else np.arange(x.size)
    index = {int(pid): n for n, pid in enumerate(ids)}
    force = ds["normal_force"].values[sl]
    pi, pj = ds["particle_i"].values[sl], ds["particle_j"].values[sl]
    segments, forces = [], []
    has_point = "contact_x" in ds and f"contact_{vertical}" in ds
    for c in range(force.size):
        a, b = int(pi[c]), int(pj[c])
        if a >= 0 and b >= 0:
            if a not in index or b not in index:
                continue
            segments.append([(x[index[a]], z[index[a]]), (x[index[b]], z[index[b]])])
        elif include_walls and has_point:
            p = a if a >= 0 else b
            if p not in index:
                continue
            point = (ds["contact_x"].values[sl][c], ds[f"contact_{vertical}"].values[sl][c])
            segments.append([(x[index[p]], z[index[p]]), point])
        else:
            continue
        forces.append(force[c])
    forces = np.asarray(forces, dtype=float)
    fmax = forces.max() if forces.size and forces.max() > 0 else 1.0
    mask = None
    if rattlers is not None and rattlers is not False:
        if rattlers is True or isinstance(rattlers, (int, np.integer)):
            from granstat.network import coordination

            zmin = None if rattlers is True else int(rattlers)
            mask = coordination(ds.granstat.snapshot(k), zmin=zmin)["rattler"].values[0]
        else:
            mask = np.asarray(rattlers, dtype=bool)
        if mask.shape != x.shape:
            raise InputError(f"rattlers must be one boolean per particle ({x.size}), got shape {mask.shape}",
                             parameter="rattlers")
    created = ax is None
    with style_context(style):
        if max_linewidth is None:
            max_linewidth = 3.0 * mpl.rcParams["lines.linewidth"]
        if ax is None:
            side = float(mpl.rcParams["figure.figsize"][0]) * 0.45
            fig = _new_figure((side, side))
            ax = fig.subplots()
        fig = _root_figure(ax)
        if show_particles and "radius" in ds:
            radius = positions("radius")
            circles = [Circle((xi, zi), ri) for xi, zi, ri in zip(x, z, radius)]
            ax.add_collection(PatchCollection(circles, facecolor="none", edgecolor="0.8", linewidth=0.3))
        if rattlers is not None and rattlers is not False:
            radius = positions("radius") if "radius" in ds else np.full(x.size, 0.01 * np.ptp(x))
            marked = [Circle((xi, zi), ri) for xi, zi, ri in zip(x[mask], z[mask], radius[mask])]
            ax.add_collection(PatchCollection(marked, facecolor=RATTLER_COLOR, edgecolor="none", alpha=0.6))
        ax.add_collection(LineCollection(segments, linewidths=max_linewidth * forces / fmax, colors=DATA["color"],
                                         capstyle="round"))
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel(label_from_attrs(ds["x"], "x"))
        ax.set_ylabel(label_from_attrs(ds[vertical], vertical))
        if title is None and "applied_load" in ds:
            title = f"applied load {float(ds['applied_load'].values[k]):g} N"
        if title:
            ax.set_title(title)
    return _finish(fig, style, path, format, dpi, created=created)


def rose(orientation, snapshot: int = 0, *, variable: str = "contact_density", ax=None, title: str | None = None,
         style=None, path=None, format: str | None = None, dpi: float | None = None):
    """A rose diagram (polar bars) of :func:`granstat.network.orientation` for one snapshot.

    ``variable``: any (snapshot, angle) variable of it (``contact_density``,
    ``mean_normal_force``, ``mean_tangential_force``, ...).  In 2D the angle is
    the contact direction in the pack's plane (0 to 180 degrees, drawn with its
    mirror image, since a contact has no sense); in 3D the angle from the
    vertical, drawn in the four quadrants with 0 at the top.  ``ax`` must be
    polar.  Bars in :data:`granstat.plot_style.ROSE_COLOR`.  Returns the Figure
    (of ``ax`` when given; the polar axes are ``fig.axes[0]`` of a new one).
    """
    import matplotlib as mpl

    if path is not None:
        figure_format(path, format)
    resolve_style(style)
    if variable not in orientation or orientation[variable].dims != ("snapshot", "angle"):
        names = [n for n, v in orientation.data_vars.items() if v.dims == ("snapshot", "angle")]
        raise InputError(f"rose: {variable!r} is not an angle variable of the orientation data; "
                         f"use one of {', '.join(names)}", parameter="variable")
    n = orientation.sizes["snapshot"]
    if not -n <= snapshot < n:
        raise InputError(f"snapshot {snapshot} out of range: the data has {n}", parameter="snapshot")
    if ax is not None and getattr(ax, "name", None) != "polar":
        raise InputError("a rose needs polar axes (add_subplot(projection='polar'))", parameter="ax")
    values = np.nan_to_num(orientation[variable].values[snapshot])
    left = np.radians(orientation["angle_left"].values)
    width = np.radians(orientation["angle_right"].values) - left
    created = ax is None
    with style_context(style):
        if ax is None:
            side = float(mpl.rcParams["figure.figsize"][0]) * 0.45
            fig = _new_figure((side, side))
            ax = fig.add_subplot(projection="polar")
        fig = _root_figure(ax)
        three_d = "vertical" in orientation["angle"].attrs.get("long_name", "")
        if three_d:
            ax.set_theta_zero_location("N")
            starts = [left, -left - width, np.pi - left - width, np.pi + left]
        else:
            starts = [left, left + np.pi]
        for start in starts:
            ax.bar(start, values, width=width, align="edge", color=ROSE_COLOR, edgecolor=DATA["color"],
                   linewidth=0.4)
        from matplotlib.ticker import MaxNLocator

        ax.yaxis.set_major_locator(MaxNLocator(3))  # three radial labels: fewer figures drawn over the bars
        ax.set_title(title if title is not None else label_from_attrs(orientation[variable], variable))
    return _finish(fig, style, path, format, dpi, created=created)
