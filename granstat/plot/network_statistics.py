"""Figures of the network statistics: force chains, coarse-grained stress, the depth profile, Janssen.

Built like every figure of :mod:`granstat.plot`: each function takes ``ax=``
(an existing Axes) or makes its own Figure (:func:`~granstat.plot.figures.new_figure`,
no pyplot state), ``style=`` (``"paper"``, ``"talk"`` or a matplotlib style,
in effect while drawing and saving) and ``path=`` (written through
:func:`~granstat.plot.figures.save_figure`, with ``format=`` and ``dpi=``), and
returns the Figure.  Labels come from the variables' ``long_name`` and ``units``
(:func:`~granstat.plot.axes.label_from_attrs`).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import check_snapshot, contact_slice
from granstat.errors import InputError
from granstat.network.chains import force_chains
from granstat.network.contacts import positions, spatial_axes, up_axis
from granstat.network._grains import takes_grains
from granstat.network.janssen import SIDE_WALLS, janssen, janssen_stress, wall_profile
from granstat.plot.axes import label_from_attrs, load_text
from granstat.plot.figures import figure_format, finish_figure, new_figure, root_figure
from granstat.plot.networks import force_network
from granstat.plot.style import resolve_style, style_context

__all__ = ["plot_chains", "plot_chain_lengths", "plot_stress_field", "plot_depth_profile", "plot_janssen"]


def _start(path, format, style):
    """Checks made before any drawing: the figure's format (when it is written) and the style."""
    if path is not None:
        figure_format(path, format)
    resolve_style(style)


def _axes(ax, figsize):
    """(figure, axes): those of ``ax``, else a new Figure of ``figsize`` (in) with one Axes."""
    if ax is not None:
        return root_figure(ax), ax
    fig = new_figure(figsize)
    return fig, fig.subplots()


def plot_chains(ds: xr.Dataset, snapshot: int = 0, *, chains: xr.Dataset | None = None, ax=None,
                rattlers=True, title: str | None = None, cmap: str = "tab20", linewidth: float = 3.0,
                style=None, path=None, format: str | None = None, dpi: float | None = None):
    """The force network (grey, width by force) with the force chains drawn over it, one colour per chain.

    The chain links are drawn between the particle centres.  2D packs (x-z or x-y).

    Parameters
    ----------
    ds : xarray.Dataset
        A contact dataset with particle positions, 2D.
    snapshot : int
        The snapshot drawn (default 0).
    chains : xarray.Dataset, optional
        The result of :func:`granstat.network.force_chains` (computed with its
        defaults when None).
    ax : matplotlib.axes.Axes, optional
        Draw into it; default a new figure.
    rattlers : bool, int or array of bool
        As in :func:`granstat.plot.force_network` (default True: found with the
        default ``zmin``; drawn filled in vermillion, :data:`granstat.plot.style.RATTLER_COLOR`).
    title : str, optional
        Default: the number of chains and the snapshot's applied load where the
        data know it (else the snapshot).
    cmap : str
        The matplotlib colour map the chains' colours cycle through (default ``"tab20"``).
    linewidth : float
        Width of the chain links (points, default 3).
    style : str, dict or list, optional
        ``"paper"``, ``"talk"`` or any matplotlib style, in effect while drawing and
        saving (:func:`granstat.plot.style.style_context`).
    path : str or os.PathLike, optional
        Write the figure there (:func:`~granstat.plot.save_figure`, atomic; PNG, PDF or SVG).
    format : str, optional
        The file format, default from the suffix of ``path``.
    dpi : float, optional
        The resolution of a PNG (dots per inch).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (of ``ax`` when given).
    """
    _start(path, format, style)
    axes_names = spatial_axes(ds)
    if len(axes_names) != 2:
        raise InputError("plot_chains draws 2D packs; for a 3D pack plot a slice", parameter="ds")
    k = check_snapshot(ds, snapshot)
    ch = force_chains(ds) if chains is None else chains
    created = ax is None
    with style_context(style):
        fig, ax = _axes(ax, (5, 5))
        _draw_chains(ds, k, ch, ax, rattlers, title, cmap, linewidth)
    return finish_figure(fig, style, path, format, dpi, created=created)


def _draw_chains(ds, k, ch, ax, rattlers, title, cmap, linewidth):
    """Snapshot ``k``'s force network into ``ax`` in grey, and the chain links of ``ch`` over it in colour."""
    from matplotlib import colormaps  # matplotlib's drawing modules load with the first figure
    from matplotlib.collections import LineCollection

    axes_names = spatial_axes(ds)
    force_network(ds, k, ax=ax, rattlers=rattlers, title=title)
    for coll in ax.collections:  # the network in grey, so that the chains stand out
        if isinstance(coll, LineCollection):
            coll.set_color("0.55")
    pos = positions(ds, k, axes_names)
    up = up_axis(axes_names)
    horizontal = 1 - up
    sl = contact_slice(ds, k)
    label = ch.contact_chain.values[sl]
    pi = ds.particle_i.values[sl]
    pj = ds.particle_j.values[sl]
    ids = ch.particle_id.values
    row = {int(p): n for n, p in enumerate(ids)}
    segments, colours = [], []
    palette = colormaps[cmap]
    for c in np.flatnonzero(label >= 0):
        a, b = row[int(pi[c])], row[int(pj[c])]
        segments.append([(pos[a, horizontal], pos[a, up]), (pos[b, horizontal], pos[b, up])])
        colours.append(palette(int(label[c]) % palette.N))
    if segments:
        ax.add_collection(LineCollection(segments, colors=colours, linewidths=linewidth, zorder=3))
    n = int(ch.n_chains.values[k])
    ax.set_title(title or f"{n} force chain{'s' if n != 1 else ''} (Peters et al. 2005), {load_text(ds, k)}")


def plot_chain_lengths(chains: xr.Dataset, snapshot: int = 0, *, ax=None, style=None, path=None,
                       format: str | None = None, dpi: float | None = None):
    """The number of force chains of each length (particles) in one snapshot, as bars.

    The chains' figure of a 3D pack, where :func:`plot_chains` cannot draw the
    network in a plane.

    Parameters
    ----------
    chains : xarray.Dataset
        The result of :func:`granstat.network.force_chains`.
    snapshot : int
        The snapshot drawn (default 0).
    ax : matplotlib.axes.Axes, optional
        Draw into it; default a new figure.
    style : str, dict or list, optional
        ``"paper"``, ``"talk"`` or any matplotlib style, in effect while drawing and
        saving (:func:`granstat.plot.style.style_context`).
    path : str or os.PathLike, optional
        Write the figure there (:func:`~granstat.plot.save_figure`, atomic; PNG, PDF or SVG).
    format : str, optional
        The file format, default from the suffix of ``path``.
    dpi : float, optional
        The resolution of a PNG (dots per inch).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (of ``ax`` when given).
    """
    _start(path, format, style)
    n = chains.sizes["snapshot"]
    if not -n <= snapshot < n:
        raise InputError(f"snapshot {snapshot} out of range: the chains have {n}", parameter="snapshot")
    created = ax is None
    with style_context(style):
        fig, ax = _axes(ax, (5, 4))
        ax.bar(chains.chain_size.values, chains.chain_length_distribution.values[snapshot])
        ax.set_xlabel("chain length (particles)")
        ax.set_ylabel("chains")
    return finish_figure(fig, style, path, format, dpi, created=created)


def plot_stress_field(fields: xr.Dataset, snapshot: int = 0, *, component="pressure", ax=None, cmap="viridis",
                      slice_at: float | None = None, style=None, path=None, format: str | None = None,
                      dpi: float | None = None):
    """A map of a coarse-grained field (:func:`granstat.network.fields`).

    Parameters
    ----------
    fields : xarray.Dataset
        The result of :func:`granstat.network.fields`.
    snapshot : int
        The snapshot drawn (default 0).
    component : "pressure", "density" or (str, str)
        ``"pressure"`` (default), ``"density"`` or a (row, column) pair of the
        stress such as ``("z", "z")``.
    ax : matplotlib.axes.Axes, optional
        Draw into it; default a new figure.
    cmap : str
        The matplotlib colour map (default ``"viridis"``).
    slice_at : float, optional
        3D fields are cut at ``slice_at`` (m) along y (default its middle).
    style : str, dict or list, optional
        ``"paper"``, ``"talk"`` or any matplotlib style, in effect while drawing and
        saving (:func:`granstat.plot.style.style_context`).
    path : str or os.PathLike, optional
        Write the figure there (:func:`~granstat.plot.save_figure`, atomic; PNG, PDF or SVG).
    format : str, optional
        The file format, default from the suffix of ``path``.
    dpi : float, optional
        The resolution of a PNG (dots per inch).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (of ``ax`` when given).
    """
    _start(path, format, style)
    if component in ("pressure", "density"):
        if component not in fields:
            raise InputError(f"the fields have no {component!r}", parameter="component")
        da = fields[component].isel(snapshot=snapshot)
    else:
        row, column = component
        da = fields["stress"].isel(snapshot=snapshot).sel(row=row, column=column)
        da.attrs = dict(fields["stress"].attrs, long_name=f"sigma_{row}{column}")
    axes = fields.attrs.get("spatial_axes", "x z").split()
    if len(axes) == 3:
        y = fields["y"].values
        da = da.sel(y=y[len(y) // 2] if slice_at is None else slice_at, method="nearest")
        axes = [a for a in axes if a != "y"]
    created = ax is None
    with style_context(style):
        fig, ax = _axes(ax, (5.5, 5))
        mesh = ax.pcolormesh(fields[axes[0]].values, fields[axes[1]].values,
                             da.transpose(axes[1], axes[0]).values, cmap=cmap, shading="auto")
        fig.colorbar(mesh, ax=ax, label=label_from_attrs(da))
        ax.set_aspect("equal")
        ax.set_xlabel(f"{axes[0]} [m]")
        ax.set_ylabel(f"{axes[1]} [m]")
        ax.set_title(f"{fields.attrs.get('kernel', '')} kernel, "
                     f"w = {fields.attrs.get('width', float('nan')):.3g} m")
    return finish_figure(fig, style, path, format, dpi, created=created)


def plot_depth_profile(profile: xr.Dataset, snapshot=None, *, ax=None, variable: str = "vertical_stress",
                       style=None, path=None, format: str | None = None, dpi: float | None = None):
    """``variable`` of :func:`granstat.network.depth_profile` against depth (down the page).

    Parameters
    ----------
    profile : xarray.Dataset
        The result of :func:`granstat.network.depth_profile`.
    snapshot : int or sequence of int, optional
        The snapshots drawn (default every one).  Each curve is labelled by its
        applied load where ``profile`` has the variable ``applied_load`` (N; copy it
        from the contact dataset), else by its snapshot.
    ax : matplotlib.axes.Axes, optional
        Draw into it; default a new figure.
    variable : str
        The variable drawn (default ``"vertical_stress"``; ``"vertical_load"``,
        ``"density"``).
    style : str, dict or list, optional
        ``"paper"``, ``"talk"`` or any matplotlib style, in effect while drawing and
        saving (:func:`granstat.plot.style.style_context`).
    path : str or os.PathLike, optional
        Write the figure there (:func:`~granstat.plot.save_figure`, atomic; PNG, PDF or SVG).
    format : str, optional
        The file format, default from the suffix of ``path``.
    dpi : float, optional
        The resolution of a PNG (dots per inch).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (of ``ax`` when given).
    """
    _start(path, format, style)
    da = profile[variable]
    snaps = range(da.sizes["snapshot"]) if snapshot is None else np.atleast_1d(snapshot)
    created = ax is None
    with style_context(style):
        fig, ax = _axes(ax, (4.5, 5))
        for k in snaps:
            ax.plot(da.isel(snapshot=int(k)).values, profile["depth"].values, label=load_text(profile, int(k)))
        ax.invert_yaxis()
        ax.set_xlabel(label_from_attrs(da))
        ax.set_ylabel("depth below the top [m]")
        ax.legend(fontsize="small")
    return finish_figure(fig, style, path, format, dpi, created=created)


def plot_janssen(ds: xr.Dataset, snapshot: int = 0, *, result: xr.Dataset | None = None, ax=None,
                 bin_width: float = 2.0, title: str | None = None, style=None, path=None, format: str | None = None,
                 dpi: float | None = None):
    """The side walls' normal stress against depth and the Janssen fit (1) of :func:`granstat.network.janssen`.

    Points with error bars, both walls pooled; the fit's curve
    K [gamma lambda + (sigma_0 - gamma lambda) e^(-h/lambda)], or K (sigma_0 + gamma h)
    where lambda is not determined.

    Parameters
    ----------
    ds : xarray.Dataset
        A contact dataset with wall contacts.
    snapshot : int
        The snapshot drawn (default 0).
    result : xarray.Dataset, optional
        The result of :func:`granstat.network.janssen` (computed when None).
    ax : matplotlib.axes.Axes, optional
        Draw into it; default a new figure.
    bin_width : float
        The depth bins' width in mean diameters (default 2, :func:`granstat.network.wall_profile`).
    title : str, optional
        Default: the snapshot's applied load where the data know it, else the snapshot.
    style : str, dict or list, optional
        ``"paper"``, ``"talk"`` or any matplotlib style, in effect while drawing and
        saving (:func:`granstat.plot.style.style_context`).
    path : str or os.PathLike, optional
        Write the figure there (:func:`~granstat.plot.save_figure`, atomic; PNG, PDF or SVG).
    format : str, optional
        The file format, default from the suffix of ``path``.
    dpi : float, optional
        The resolution of a PNG (dots per inch).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (of ``ax`` when given).
    """
    _start(path, format, style)
    k = check_snapshot(ds, snapshot)
    res = janssen(ds, bin_width=bin_width) if result is None else result
    # the side walls the pack has (left/right; front/back too in a 3D box), as janssen pools them
    profiles = [wall_profile(ds, w, bin_width=bin_width) for w in SIDE_WALLS]
    profiles = [p for p in profiles if p.contacts.values.sum() > 0] or profiles[:2]
    sn = sum(np.nan_to_num(p.normal_stress.values[k]) for p in profiles) / len(profiles)
    se = np.sqrt(sum(np.nan_to_num(p.normal_stress_stderr.values[k]) ** 2 for p in profiles)) / len(profiles)
    used = sum(p.contacts.values[k] for p in profiles) > 0
    depth = profiles[0].position.values
    r = res.isel(snapshot=k)
    created = ax is None
    with style_context(style):
        fig, ax = _axes(ax, (5, 4))
        ax.errorbar(depth[used], sn[used], yerr=se[used], fmt="o", label="side walls")
        if np.isfinite(float(r.janssen_K)):
            h = np.linspace(0, depth.max() + 0.5 * profiles[0].attrs["bin_width"], 200)
            lam = float(r.saturation_length)
            if np.isfinite(lam):
                curve = janssen_stress(h, float(r.janssen_K), lam, float(r.top_stress), float(r.unit_weight))
                text = (f"Janssen: K = {float(r.janssen_K):.3g} +- {float(r.janssen_K_stderr):.2g}, "
                        f"lambda = {lam:.3g} m")
            else:  # lambda not determined: K with lambda -> infinity (no wall support within the errors)
                curve = float(r.janssen_K) * (float(r.top_stress) + float(r.unit_weight) * h)
                text = f"K (sigma_0 + gamma h): K = {float(r.janssen_K):.3g}, lambda not determined"
            ax.plot(h, curve, label=text)
        ax.set_xlabel("depth below the top [m]")
        ax.set_ylabel(label_from_attrs(profiles[0].normal_stress).replace("left", "side"))
        ax.legend(fontsize="small")
        ax.set_title(title or f"side walls, {load_text(ds, k)}")
    return finish_figure(fig, style, path, format, dpi, created=created)


# grains only by default, as the network functions they draw: a piston of spheres is left out, with a warning
plot_chains = takes_grains(plot_chains)
plot_janssen = takes_grains(plot_janssen)
