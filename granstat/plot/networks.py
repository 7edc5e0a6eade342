"""Figures of the contact network: the force network of a snapshot (the paper's Fig. 1) and roses."""

from __future__ import annotations

import numpy as np

from granstat.dataset import check_snapshot, contact_slice, select_snapshot
from granstat.errors import InputError
from granstat.network import coordination
from granstat.plot.axes import label_from_attrs
from granstat.plot.figures import figure_format, finish_figure, new_figure, root_figure
from granstat.plot.style import DATA, RATTLER_COLOR, ROSE_COLOR, resolve_style, style_context

__all__ = ["force_network", "rose"]


def force_network(ds, snapshot: int = 0, *, ax=None, max_linewidth: float | None = None,
                  show_particles: bool = True, include_walls: bool = True, title: str | None = None, style=None,
                  path=None, format: str | None = None, dpi: float | None = None, rattlers=None,
                  legend: bool = True):
    """Draw the force network of one snapshot, as the paper's Fig. 1: a segment between the centres
    of every two particles in contact, its width proportional to the normal force.

    Needs particle positions ``x`` and ``z`` (m; ``y`` is used when there is no ``z`` or every
    ``z`` is the same, as in 2D LAMMPS packs), ``radius`` and the contact ids.  A wall contact
    is drawn from the particle centre to the contact point (``contact_x``/``contact_z``) when
    the dataset has it.

    Parameters
    ----------
    ds : xarray.Dataset
        A contact dataset with particle positions.
    snapshot : int
        The snapshot drawn.
    ax : matplotlib.axes.Axes, optional
        Draw into it; default a new figure.
    max_linewidth : float, optional
        Width (points) of the largest force; widths are ``max_linewidth * F / max F``
        (default: 3 x the style's line width).
    show_particles : bool
        Draw the particles' outlines (grey).
    include_walls : bool
        Draw the wall contacts.
    title : str, optional
        Default: the applied load of the snapshot.
    rattlers : bool, int or array of bool, optional
        ``True`` (found by :func:`granstat.network.coordination` with its default ``zmin``), an
        int (that ``zmin``) or a boolean per particle: rattlers are drawn filled in vermillion
        (:data:`granstat.plot.style.RATTLER_COLOR`).
    legend : bool
        A legend under the pack: the line widths and the rattlers.
    style, path, format, dpi
        As in :func:`granstat.plot.plot_fit`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (of ``ax`` when given).
    """
    import matplotlib as mpl
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    if path is not None:
        figure_format(path, format)
    resolve_style(style)
    k = check_snapshot(ds, snapshot)
    vertical = "z" if "z" in ds and np.ptp(np.nan_to_num(np.asarray(ds["z"].values))) > 0 else "y"
    for name in ("x", vertical, "particle_i", "particle_j"):
        if name not in ds:
            raise InputError(f"a force network needs {name!r} in the dataset", parameter="ds")
    sl = contact_slice(ds, k)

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
            zmin = None if rattlers is True else int(rattlers)
            mask = coordination(select_snapshot(ds, k), zmin=zmin)["rattler"].values[0]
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
            fig = new_figure((side, side))
            ax = fig.subplots()
        fig = root_figure(ax)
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
        if legend:  # what the widths and the filled discs mean, under the pack (nothing over the data)
            from matplotlib.lines import Line2D
            from matplotlib.patches import Patch

            units = ds["normal_force"].attrs.get("units", "N")
            handles = [Line2D([], [], color=DATA["color"], linewidth=max_linewidth,
                              label=f"contact, width ∝ F (max {fmax:.3g} {units})"),
                       Line2D([], [], color=DATA["color"], linewidth=max_linewidth / 2,
                              label=f"F = {fmax / 2:.3g} {units}")]
            if mask is not None:
                handles.append(Patch(facecolor=RATTLER_COLOR, alpha=0.6,
                                     label=f"rattler ({int(mask.sum())} of {mask.size})"))
            # under the x label, so the pack keeps its size: one column in a figure of its own, one row
            # in a panel of the caller's figure
            ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.2 if created else -0.16),
                      ncol=1 if created else len(handles), fontsize="x-small", frameon=False, handlelength=1.5,
                      columnspacing=1.0)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel(label_from_attrs(ds["x"], "x"))
        ax.set_ylabel(label_from_attrs(ds[vertical], vertical))
        if title is None and "applied_load" in ds:
            title = f"applied load {float(ds['applied_load'].values[k]):g} N"
        if title:
            ax.set_title(title)
    return finish_figure(fig, style, path, format, dpi, created=created)


def rose(orientation, snapshot: int = 0, *, variable: str = "contact_density", ax=None, title: str | None = None,
         style=None, path=None, format: str | None = None, dpi: float | None = None):
    """A rose diagram (polar bars) of :func:`granstat.network.orientation` for one snapshot.

    In 2D the angle is the contact direction in the pack's plane (0 to 180
    degrees, drawn with its mirror image, since a contact has no sense); in 3D
    the angle from the vertical, drawn in the four quadrants with 0 at the top.
    Bars in :data:`granstat.plot.style.ROSE_COLOR`.

    Parameters
    ----------
    orientation : xarray.Dataset
        The result of :func:`granstat.network.orientation`.
    snapshot : int
        The snapshot drawn.
    variable : str
        Any (snapshot, angle) variable of ``orientation`` (``contact_density``,
        ``mean_normal_force``, ``mean_tangential_force``, ...).
    ax : matplotlib.axes.Axes, optional
        A polar Axes to draw into; default a new figure.
    title : str, optional
        Default: the variable's long name and units.
    style, path, format, dpi
        As in :func:`granstat.plot.plot_fit`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (of ``ax`` when given; the polar axes are ``fig.axes[0]`` of a new one).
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
            fig = new_figure((side, side))
            ax = fig.add_subplot(projection="polar")
        fig = root_figure(ax)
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
    return finish_figure(fig, style, path, format, dpi, created=created)
