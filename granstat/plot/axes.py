"""What every granstat panel shares: axis labels from attributes, readable log ticks, legend notes."""

from __future__ import annotations

import numpy as np

__all__ = ["FORCE_LABEL", "label_from_attrs", "load_text", "thin_log_ticks", "legend_note"]

#: The label of a normalized-force axis.
FORCE_LABEL = "normalized force f = F/⟨F⟩"


def label_from_attrs(da, fallback: str = "") -> str:
    """``long_name [units]`` of a DataArray (units ``1`` left out), as xarray's plot labels.

    Parameters
    ----------
    da : xarray.DataArray
        Its ``long_name`` (else ``standard_name``, else its name) and ``units``.
    fallback : str
        The name where it has none of these (default ``""``).

    Returns
    -------
    str
    """
    attrs = getattr(da, "attrs", {}) or {}
    name = attrs.get("long_name") or attrs.get("standard_name") or getattr(da, "name", None) or fallback
    units = attrs.get("units")
    return f"{name} [{units}]" if units and units != "1" else str(name)


def load_text(ds, snapshot: int) -> str:
    """``"applied load 200 N"`` of a snapshot where the data know it, else ``"snapshot 3"``: what a panel's title says.

    Parameters
    ----------
    ds : xarray.Dataset
        A contact dataset (its ``applied_load``, N, along ``snapshot``) or any result along ``snapshot``.
    snapshot : int
        The snapshot's position.

    Returns
    -------
    str
    """
    if "applied_load" in getattr(ds, "variables", {}):
        load = float(np.asarray(ds["applied_load"].values)[snapshot])
        if np.isfinite(load):
            return f"applied load {load:.4g} N"
    return f"snapshot {snapshot}"


def thin_log_ticks(ax, axis: str, width_in: float) -> None:
    """Log ticks whose labels fit the panel (call once the limits are set).

    Over 2 decades or more: as many labelled decades as fit.  Under 2 decades
    (one decade label or none would be left): labels at 1, 2, 5 (or 1, 3, or
    1) times the powers of ten, written as plain numbers (0.2, 0.5, 1, 2, 5),
    as many as fit.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel.
    axis : {"x", "y"}
        The log axis.
    width_in : float
        The axis' length (in).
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


def legend_note(ax, text):
    """An entry without a mark, in the axes' legend handles (so ``ax.legend()`` shows it too).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel.
    text : str
        The entry's text.

    Returns
    -------
    matplotlib.lines.Line2D
        The (empty) line that carries it.
    """
    line, = ax.plot([], [], ls="none", marker="none", label=text)
    return line
