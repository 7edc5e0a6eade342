"""Figures of P(f) and fitted models, in the layout of the paper's Figs. 2-4.

Each snapshot is a row of three panels: P(f) on log-log axes and on
semilog axes (log P, linear f), with the data's Poisson error bars and every
fitted curve, and the normalized residuals (P_data - P_model) / error.
Axis labels come from the variables' ``long_name``/``units`` attributes.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot
state, so any backend, Agg included, works, and nothing opens a window).
"""

from __future__ import annotations

import os

import numpy as np

from granstat.errors import InputError

__all__ = ["plot_fit", "plot_distribution", "force_network", "rose", "label_from_attrs", "save_figure", "check_dpi",
           "figure_format"]

#: the largest resolution a figure is drawn at (dots per inch): 13 in x 2000 dpi is 26 000 pixels
MAX_DPI = 2000


def label_from_attrs(da, fallback: str = "") -> str:
    """``long_name [units]`` of a DataArray (units ``1`` left out), as xarray's plot labels."""
    attrs = getattr(da, "attrs", {}) or {}
    name = attrs.get("long_name") or attrs.get("standard_name") or getattr(da, "name", None) or fallback
    units = attrs.get("units")
    return f"{name} [{units}]" if units and units != "1" else str(name)


def _distribution_from(entry: dict, bins, spacing):
    """(centres, density, error, edges, n_total, P(f) dataset or None) for one report entry."""
    from granstat.stats import force_distribution

    if entry.get("forces") is not None:
        dist = force_distribution(entry["forces"], bins=bins, spacing=spacing)
        edges = np.append(dist["bin_left"].values, dist["bin_right"].values[-1])
        centres = dist["center_geometric"].values if spacing == "log" else dist["center"].values
        return centres, dist["density"].values, dist["density_error"].values, edges, dist.attrs["n_total"], dist
    edges = np.asarray(entry["edges"], dtype=float)
    counts = np.asarray(entry["counts"], dtype=float)
    n_total = float(entry.get("n_total") or counts.sum())
    width = np.diff(edges)
    centres = np.sqrt(edges[:-1] * edges[1:]) if edges[0] > 0 else 0.5 * (edges[:-1] + edges[1:])
    return centres, counts / (n_total * width), np.sqrt(counts) / (n_total * width), edges, n_total, None


def _curve(model, result, f):
    values = {p: result.params[p] for p in model.parameters}
    y = model.pdf(f, values)
    return y * result.params.get("amplitude", 1.0)


def plot_fit(report, snapshot: int | None = None, *, models=None, bins=None, spacing: str | None = None,
             paper_curves=None, path: str | os.PathLike | None = None, figsize=None, dpi: int = 120):
    """Plot each snapshot's P(f) with every successful fit and the residuals.

    Parameters
    ----------
    report
        A :class:`granstat.fitting.FitReport`.
    snapshot
        One snapshot (default: all of them, one row each, at most 8).
    models
        Names of the fits to draw (default: every successful one).
    bins, spacing
        Bins of the plotted P(f) (default: those of the fit).
    paper_curves
        Curves in the paper's own convention, drawn dashed on top:
        ``[(model name, {"alpha": 1.7, "D": 1.0, "z": 1.0}), ...]`` passed to
        the model's ``paper_curve`` (the symmetric, unnormalized G on f >= 0
        for the fractional models, a (1 - b e^(-c f^2)) e^(-d f) for Mueth).
    path
        Save the figure there (format from the suffix).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    from granstat.models import get as get_model

    dpi = check_dpi(dpi)
    if path is not None:
        from granstat._output import check_output

        check_output(path, parameter="path")
        figure_format(path)
    if bins is not None:
        from granstat.stats import check_bins

        check_bins(bins)
    snapshots = report.snapshots if snapshot is None else [snapshot]
    if snapshot is not None and snapshot not in report.snapshots:
        raise InputError(f"the report has no snapshot {snapshot}; it has {report.snapshots}", parameter="snapshot")
    if len(snapshots) > 8:
        raise InputError(f"{len(snapshots)} snapshots: pick one (snapshot=K) or fit fewer", parameter="snapshot")
    bins = report.attrs.get("bins", 30) if bins is None else bins
    spacing = report.attrs.get("spacing", "log") if spacing is None else spacing
    rows = len(snapshots)
    fig = Figure(figsize=figsize or (13.0, 3.6 * rows), dpi=dpi, layout="constrained")
    axes = fig.subplots(rows, 3, squeeze=False)
    for row, k in enumerate(snapshots):
        entry = report.data.get(k)
        if entry is None:
            raise InputError(f"the report keeps no data for snapshot {k}", parameter="snapshot")
        centres, density, error, edges, n_total, dist = _distribution_from(entry, bins, spacing)
        keep = density > 0
        xlabel = label_from_attrs(dist["center"], "f") if dist is not None else "f"
        xlabel = "normalized force f = F/<F>" if xlabel.startswith("f (") or xlabel == "f" else xlabel
        ylabel = label_from_attrs(dist["density"], "P(f)") if dist is not None else "P(f)"
        ax_log, ax_semi, ax_res = axes[row]
        for ax in (ax_log, ax_semi):
            ax.errorbar(centres[keep], density[keep], yerr=error[keep], fmt="o", ms=3.5, color="k",
                        ecolor="0.4", capsize=1.5, label="data", zorder=3)
        low = edges[0] if edges[0] > 0 else max(centres[keep].min() / 2, 1e-6)
        grid_log = np.geomspace(low, edges[-1], 400)
        grid_lin = np.linspace(0.0, edges[-1], 400)
        chosen = [r for r in report.results if r.snapshot == k and r.success
                  and (models is None or r.model in models)]
        for i, result in enumerate(chosen):
            model = getattr(report, "model_objects", {}).get(result.model) or get_model(result.model)
            color = f"C{i % 10}"
            label = f"{result.model} (AIC {result.aic:.1f})"
            ax_log.plot(grid_log, _curve(model, result, grid_log), color=color, lw=1.4, label=label)
            ax_semi.plot(grid_lin, _curve(model, result, grid_lin), color=color, lw=1.4, label=label)
            predicted = _curve(model, result, centres)
            with np.errstate(divide="ignore", invalid="ignore"):
                residual = np.where(error > 0, (density - predicted) / error, np.nan)
            ax_res.plot(centres[keep], residual[keep], "o-", ms=3, lw=0.8, color=color, label=result.model)
        for j, (name, params) in enumerate(paper_curves or []):
            model = getattr(report, "model_objects", {}).get(name) or get_model(name)
            text = ", ".join(f"{p}={v:g}" for p, v in params.items())
            for ax, grid in ((ax_log, grid_log), (ax_semi, grid_lin)):
                ax.plot(grid, model.paper_curve(grid, **params), ls="--", lw=1.2, color=f"C{(len(chosen) + j) % 10}",
                        label=f"{name}, paper convention ({text})")
        ax_log.set_xscale("log")
        ax_log.set_yscale("log")
        ax_semi.set_yscale("log")
        positive = density[keep]
        if positive.size:
            for ax in (ax_log, ax_semi):
                ax.set_ylim(positive.min() / 5, positive.max() * 3)
        ax_res.set_xscale("log" if spacing == "log" else "linear")
        ax_res.axhline(0.0, color="k", lw=0.8)
        for ax in (ax_log, ax_semi, ax_res):
            ax.set_xlabel(xlabel)
        ax_log.set_ylabel(ylabel)
        ax_semi.set_ylabel(ylabel)
        ax_res.set_ylabel("(P_data - P_model) / error")
        title = f"snapshot {k}: n = {int(n_total)}"
        ax_log.set_title(title + " (log-log)")
        ax_semi.set_title(title + " (semilog)")
        ax_res.set_title("residuals")
        ax_log.legend(fontsize=7, loc="lower left")
    if path is not None:
        save_figure(fig, path)
    return fig


def check_dpi(dpi, parameter: str = "dpi") -> float:
    """A resolution in dots per inch: a number in [1, MAX_DPI]; anything else is an InputError."""
    import math

    if isinstance(dpi, bool) or not isinstance(dpi, (int, float, np.integer, np.floating)):
        raise InputError(f"dpi must be a number of dots per inch, got {dpi!r}", parameter=parameter)
    if not (math.isfinite(dpi) and 1 <= dpi <= MAX_DPI):
        raise InputError(f"dpi must be between 1 and {MAX_DPI}, got {dpi!r}", parameter=parameter)
    return float(dpi)


def figure_format(path, parameter: str | None = "path") -> str:
    """The matplotlib format of ``path``'s final suffix; an unknown one is an InputError."""
    from matplotlib.backend_bases import FigureCanvasBase

    text = os.fspath(path)
    suffix = os.path.splitext(text)[1].lower().lstrip(".")
    supported = FigureCanvasBase.get_supported_filetypes()
    if suffix not in supported:
        shown = f"{suffix!r}" if suffix else "no suffix"
        raise InputError(f"unknown figure format ({shown}); use one of {', '.join(sorted(supported))}",
                         file=text, parameter=None if text else parameter)
    return suffix


def save_figure(fig, path, *, inputs=(), fmt: str | None = None, **kwargs) -> None:
    """``fig.savefig`` into a temporary file renamed over ``path`` (:mod:`granstat._output`).

    The format is ``fmt`` or that of ``path``'s final suffix (the temporary
    file's own name does not decide it).
    """
    from granstat._output import atomic_output, check_output

    check_output(path, inputs=inputs, parameter="path")
    fmt = fmt or figure_format(path)
    with atomic_output(path, inputs=inputs, parameter="path") as tmp:
        fig.savefig(tmp, format=fmt, **kwargs)


def plot_distribution(forces, *, bins=30, spacing: str = "log", ax=None, label: str = "data"):
    """Log-log P(f) of a sample of normalized forces (or a ``force_distribution`` dataset) with error bars."""
    import xarray as xr
    from matplotlib.figure import Figure

    from granstat.stats import force_distribution

    dist = forces if isinstance(forces, xr.Dataset) else force_distribution(forces, bins=bins, spacing=spacing)
    if ax is None:
        fig = Figure(figsize=(5, 4), layout="constrained")
        ax = fig.subplots()
    keep = dist["density"].values > 0
    x = dist["center_geometric"].values if dist.attrs.get("spacing") == "log" else dist["center"].values
    ax.errorbar(x[keep], dist["density"].values[keep], yerr=dist["density_error"].values[keep], fmt="o", ms=3.5,
                label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("normalized force f = F/<F>")
    ax.set_ylabel(label_from_attrs(dist["density"], "P(f)"))
    return ax


def force_network(ds, snapshot: int = 0, *, ax=None, max_linewidth: float = 4.0, show_particles: bool = True,
                  include_walls: bool = True, title: str | None = None, rattlers=None):
    """Draw the force network of one snapshot, as the paper's Fig. 1: a segment between the centres
    of every two particles in contact, its width proportional to the normal force.

    Needs particle positions ``x`` and ``z`` (m; ``y`` is used when there is no ``z`` or every
    ``z`` is the same, as in 2D LAMMPS packs), ``radius``
    and the contact ids.  A wall contact is drawn from the particle centre to the contact point
    (``contact_x``/``contact_z``) when the dataset has it.  Widths are ``max_linewidth * F / max F``.
    ``rattlers``: ``True`` (found by :func:`granstat.network.coordination` with its default
    ``zmin``), an int (that ``zmin``) or a boolean per particle: rattlers are drawn filled in red.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle
    from matplotlib.collections import PatchCollection

    k = ds.granstat._check(snapshot)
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
    segments, widths = [], []
    fmax = force.max() if force.size and force.max() > 0 else 1.0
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
        widths.append(max_linewidth * force[c] / fmax)
    if ax is None:
        fig = Figure(figsize=(5, 5), layout="constrained")
        ax = fig.subplots()
    if show_particles and "radius" in ds:
        radius = positions("radius")
        circles = [Circle((xi, zi), ri) for xi, zi, ri in zip(x, z, radius)]
        ax.add_collection(PatchCollection(circles, facecolor="none", edgecolor="0.8", linewidth=0.3))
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
        radius = positions("radius") if "radius" in ds else np.full(x.size, 0.01 * np.ptp(x))
        marked = [Circle((xi, zi), ri) for xi, zi, ri in zip(x[mask], z[mask], radius[mask])]
        ax.add_collection(PatchCollection(marked, facecolor="tab:red", edgecolor="none", alpha=0.6))
    ax.add_collection(LineCollection(segments, linewidths=widths, colors="k", capstyle="round"))
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel(label_from_attrs(ds["x"], "x"))
    ax.set_ylabel(label_from_attrs(ds[vertical], vertical))
    if title is None and "applied_load" in ds:
        title = f"applied load {float(ds['applied_load'].values[k]):g} N"
    if title:
        ax.set_title(title)
    return ax


def rose(orientation, snapshot: int = 0, *, variable: str = "contact_density", ax=None, title: str | None = None):
    """A rose diagram (polar bars) of :func:`granstat.network.orientation` for one snapshot.

    ``variable``: any (snapshot, angle) variable of it (``contact_density``,
    ``mean_normal_force``, ``mean_tangential_force``, ...).  In 2D the angle is
    the contact direction in the pack's plane (0 to 180 degrees, drawn with its
    mirror image, since a contact has no sense); in 3D the angle from the
    vertical, drawn in the four quadrants with 0 at the top.  Returns the polar axes.
    """
    from matplotlib.figure import Figure

    if variable not in orientation or orientation[variable].dims != ("snapshot", "angle"):
        names = [n for n, v in orientation.data_vars.items() if v.dims == ("snapshot", "angle")]
        raise InputError(f"rose: {variable!r} is not an angle variable of the orientation data; "
                         f"use one of {', '.join(names)}", parameter="variable")
    n = orientation.sizes["snapshot"]
    if not -n <= snapshot < n:
        raise InputError(f"snapshot {snapshot} out of range: the data has {n}", parameter="snapshot")
    values = np.nan_to_num(orientation[variable].values[snapshot])
    left = np.radians(orientation["angle_left"].values)
    width = np.radians(orientation["angle_right"].values) - left
    if ax is None:
        fig = Figure(figsize=(4.5, 4.5), layout="constrained")
        ax = fig.add_subplot(projection="polar")
    three_d = "vertical" in orientation["angle"].attrs.get("long_name", "")
    if three_d:
        ax.set_theta_zero_location("N")
        starts = [left, -left - width, np.pi - left - width, np.pi + left]
    else:
        starts = [left, left + np.pi]
    for start in starts:
        ax.bar(start, values, width=width, align="edge", color="tab:blue", edgecolor="k", linewidth=0.4)
    label = label_from_attrs(orientation[variable], variable)
    ax.set_title(title if title is not None else label, fontsize=9)
    return ax
