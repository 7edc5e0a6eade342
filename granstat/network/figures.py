"""Figures of the force chains, the coarse-grained stress and the Janssen profile (matplotlib, imported lazily).

Each function takes ``ax=`` (an existing Axes) or makes its own Figure
(``matplotlib.figure.Figure``, no pyplot state), and returns the Figure.
Labels come from the variables' ``long_name`` and ``units``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.errors import InputError

__all__ = ["plot_chains", "plot_stress_field", "plot_depth_profile", "plot_janssen"]


def _axes(ax, figsize=(5, 5)):
    if ax is not None:
        return ax.figure, ax
    from granstat.plot.notebook import NotebookFigure  # shows itself in Jupyter

    fig = NotebookFigure(figsize=figsize, layout="constrained")
    return fig, fig.subplots()


def _label(da) -> str:
    units = da.attrs.get("units", "")
    name = da.attrs.get("long_name", da.name or "")
    return f"{name} [{units}]" if units and units != "1" else name


def plot_chains(ds: xr.Dataset, snapshot: int = 0, *, chains: xr.Dataset | None = None, ax=None,
                rattlers=True, title: str | None = None, cmap: str = "tab20", linewidth: float = 3.0):
    """The force network (grey, width by force) with the force chains drawn over it, one colour per chain.

    ``chains``: the result of :func:`granstat.network.force_chains` (computed
    with its defaults when None); ``rattlers`` as in
    :func:`granstat.plot.force_network` (drawn filled in vermillion, :data:`granstat.plot_style.RATTLER_COLOR`).  The chain
    links are drawn between the particle centres.  2D packs (x-z or x-y).
    """
    from matplotlib import colormaps
    from matplotlib.collections import LineCollection

    from granstat.network._common import positions, spatial_axes, up_axis
    from granstat.network.chains import force_chains
    from granstat.plot import force_network

    axes_names = spatial_axes(ds)
    if len(axes_names) != 2:
        raise InputError("plot_chains draws 2D packs; for a 3D pack plot a slice", parameter="ds")
    k = ds.granstat.check_snapshot(snapshot)
    ch = force_chains(ds) if chains is None else chains
    fig, ax = _axes(ax)
    force_network(ds, k, ax=ax, rattlers=rattlers, title=title)
    for coll in ax.collections:  # the network in grey, so that the chains stand out
        if isinstance(coll, LineCollection):
            coll.set_color("0.55")
    pos = positions(ds, k, axes_names)
    up = up_axis(axes_names)
    horizontal = 1 - up
    sl = ds.granstat.contact_slice(k)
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
    ax.set_title(title or f"{n} force chain{'s' if n != 1 else ''} (Peters et al. 2005), snapshot {k}")
    return fig


def plot_stress_field(fields: xr.Dataset, snapshot: int = 0, *, component="pressure", ax=None, cmap="viridis",
                      slice_at: float | None = None):
    """A map of a coarse-grained field (:func:`granstat.network.fields`): ``component`` is ``"pressure"``,
    ``"density"`` or a (row, column) pair such as ``("z", "z")``.  3D fields are cut at ``slice_at``
    (m) along y (default its middle)."""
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
    fig, ax = _axes(ax, figsize=(5.5, 5))
    mesh = ax.pcolormesh(fields[axes[0]].values, fields[axes[1]].values, da.transpose(axes[1], axes[0]).values,
                         cmap=cmap, shading="auto")
    fig.colorbar(mesh, ax=ax, label=_label(da))
    ax.set_aspect("equal")
    ax.set_xlabel(f"{axes[0]} [m]")
    ax.set_ylabel(f"{axes[1]} [m]")
    ax.set_title(f"{fields.attrs.get('kernel', '')} kernel, w = {fields.attrs.get('width', float('nan')):.3g} m")
    return fig


def plot_depth_profile(profile: xr.Dataset, snapshot=None, *, ax=None, variable: str = "vertical_stress"):
    """``variable`` of :func:`granstat.network.depth_profile` against depth (down the page), every snapshot
    or the ones given, labelled by the applied load where known."""
    fig, ax = _axes(ax, figsize=(4.5, 5))
    da = profile[variable]
    snaps = range(da.sizes["snapshot"]) if snapshot is None else np.atleast_1d(snapshot)
    for k in snaps:
        ax.plot(da.isel(snapshot=int(k)).values, profile["depth"].values, label=f"snapshot {int(k)}")
    ax.invert_yaxis()
    ax.set_xlabel(_label(da))
    ax.set_ylabel("depth below the top [m]")
    ax.legend(fontsize="small")
    return fig


def plot_janssen(ds: xr.Dataset, snapshot: int = 0, *, result: xr.Dataset | None = None, ax=None,
                 bin_width: float = 2.0):
    """The side walls' normal stress against depth (points with error bars, both walls pooled) and the
    Janssen fit (1) of :func:`granstat.network.janssen` (computed when ``result`` is None)."""
    from granstat.network.janssen import SIDE_WALLS, janssen, janssen_stress, wall_profile

    k = ds.granstat.check_snapshot(snapshot)
    res = janssen(ds, bin_width=bin_width) if result is None else result
    profiles = [wall_profile(ds, w, bin_width=bin_width) for w in SIDE_WALLS]
    sn = sum(np.nan_to_num(p.normal_stress.values[k]) for p in profiles) / len(profiles)
    se = np.sqrt(sum(np.nan_to_num(p.normal_stress_stderr.values[k]) ** 2 for p in profiles)) / len(profiles)
    used = sum(p.contacts.values[k] for p in profiles) > 0
    depth = profiles[0].position.values
    fig, ax = _axes(ax, figsize=(5, 4))
    ax.errorbar(depth[used], sn[used], yerr=se[used], fmt="o", label="side walls")
    r = res.isel(snapshot=k)
    if np.isfinite(float(r.k_mu)):
        h = np.linspace(0, depth.max() + 0.5 * profiles[0].attrs["bin_width"], 200)
        ax.plot(h, janssen_stress(h, float(r.janssen_K), float(r.saturation_length), float(r.top_stress),
                                  float(r.unit_weight)),
                label=(f"Janssen: K mu = {float(r.k_mu):.3g} +- {float(r.k_mu_stderr):.2g}, "
                       f"lambda = {float(r.saturation_length):.3g} m"))
    ax.set_xlabel("depth below the top [m]")
    ax.set_ylabel(_label(profiles[0].normal_stress).replace("left", "side"))
    ax.legend(fontsize="small")
    return fig
