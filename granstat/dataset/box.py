"""The simulation box of a snapshot and the minimum image across its periodic axes (:func:`snapshot_box`).

A dataset whose source knows its box carries, per snapshot and per axis
(coordinate ``axis`` = x, y, z):

* ``box_lower``, ``box_upper`` (m): the bounds (NaN where the source does not know them);
* ``box_periodic`` (int8, CF flags 0 "bounded", 1 "periodic"): whether the axis is periodic.

Along a periodic axis of length ``L = upper - lower`` two points ``a`` and
``b`` are joined by the shortest of the vectors ``b - a + n L`` (n whole),
the *minimum image*::

    delta_a <- delta_a - L_a rint(delta_a / L_a)                          (1)

Every difference of positions taken by :mod:`granstat.network` (branch
vectors, lever arms, contact points, pair distances, chain geometry, kernel
images) goes through (1).  Sources without a box (a CSV of forces) leave
the variables out, and (1) is then the identity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from granstat.dataset.schema import BOX_AXES, BOX_VARIABLES
from granstat.errors import InputError

__all__ = ["Box", "snapshot_box", "box_variables", "minimum_image"]


def minimum_image(delta: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """(1) for an (n, d) array of differences and (d,) periods (m; 0 for a bounded axis); a new array.

    Plain NumPy on arrays, so a numba kernel can repeat it line for line.
    """
    delta = np.array(delta, dtype=np.float64)
    for a in range(periods.size):
        period = periods[a]
        if period > 0:
            delta[..., a] -= period * np.rint(delta[..., a] / period)
    return delta


@dataclass(frozen=True)
class Box:
    """The box of one snapshot: ``lower``, ``upper`` (3,) bounds (m, NaN unknown) and ``periodic`` (3,) bool.

    ``periods(axes)`` gives the (d,) array of periods (m; 0 along bounded axes)
    that :func:`minimum_image` and the numba kernels take.
    """

    lower: np.ndarray
    upper: np.ndarray
    periodic: np.ndarray

    @property
    def length(self) -> np.ndarray:
        """(3,) edge lengths (m; NaN where a bound is unknown)."""
        return self.upper - self.lower

    @property
    def is_periodic(self) -> bool:
        """Whether any axis is periodic."""
        return bool(np.any(self.periodic))

    def periods(self, axes=BOX_AXES) -> np.ndarray:
        """(d,) periods (m) of ``axes`` (names among x, y, z): the length where periodic, else 0."""
        rows = [BOX_AXES.index(a) for a in axes]
        return np.where(self.periodic[rows], self.length[rows], 0.0).astype(np.float64)

    def minimum_image(self, delta: np.ndarray, axes=BOX_AXES) -> np.ndarray:
        """``delta`` (..., d) along ``axes`` (m) folded to the nearest image, (1); a new array."""
        return minimum_image(delta, self.periods(axes))

    def wrap(self, points: np.ndarray, axes=BOX_AXES) -> np.ndarray:
        """Points (..., d) along ``axes`` (m) moved into the box along its periodic axes; a new array."""
        rows = [BOX_AXES.index(a) for a in axes]
        lower = self.lower[rows]
        out = np.array(points, dtype=np.float64)
        periods = self.periods(axes)
        for a in range(periods.size):
            if periods[a] > 0:
                out[..., a] = lower[a] + np.mod(out[..., a] - lower[a], periods[a])
        return out


def snapshot_box(ds: xr.Dataset, snapshot: int = 0) -> Box | None:
    """The :class:`Box` of snapshot ``snapshot`` of ``ds``, or None where the dataset has no box.

    Examples
    --------
    >>> box = snapshot_box(ds, 0)                                # doctest: +SKIP
    >>> box.minimum_image(positions[j] - positions[i], ("x", "y"))  # doctest: +SKIP
    """
    if "box_lower" not in ds.variables:
        return None
    n_s = ds.sizes.get("snapshot", 0)
    k = int(snapshot)
    if not -n_s <= k < n_s:
        raise InputError(f"snapshot {snapshot} is out of range (the dataset has {n_s})", parameter="snapshot")
    axes = [str(a) for a in ds["axis"].values] if "axis" in ds.coords else list(BOX_AXES)
    order = [axes.index(a) for a in BOX_AXES]
    lower = np.asarray(ds["box_lower"].values[k], dtype=np.float64)[order]
    upper = np.asarray(ds["box_upper"].values[k], dtype=np.float64)[order]
    periodic = (np.asarray(ds["box_periodic"].values[k]) != 0)[order] if "box_periodic" in ds.variables \
        else np.zeros(3, dtype=bool)
    return Box(lower=lower, upper=upper, periodic=periodic)


def box_variables(lower, upper, periodic) -> dict[str, xr.Variable]:
    """The dataset variables of the box: (n_snapshots, 3) arrays -> ``box_lower``, ``box_upper``, ``box_periodic``."""
    out = {}
    for name, values in (("box_lower", lower), ("box_upper", upper)):
        kind, units, long_name = BOX_VARIABLES[name]
        out[name] = xr.Variable(("snapshot", "axis"), np.asarray(values, dtype=np.float64).reshape(-1, 3),
                                {"units": units, "long_name": long_name})
    kind, units, long_name = BOX_VARIABLES["box_periodic"]
    out["box_periodic"] = xr.Variable(
        ("snapshot", "axis"), np.asarray(periodic, dtype=np.int8).reshape(-1, 3),
        {"units": units, "long_name": long_name, "flag_values": np.asarray([0, 1], dtype=np.int8),
         "flag_meanings": "bounded periodic"})
    return out
