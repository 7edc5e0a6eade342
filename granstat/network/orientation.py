"""Orientation statistics of contacts and forces: the data behind rose diagrams.

The contact direction ``n = l / |l|`` is undirected, so angles are folded: in
2D ``theta = atan2(n_2, n_1)`` in [0, 180) degrees, measured from the first
axis present towards the second (x towards z for the DEM, x towards y for 2D
LAMMPS); in 3D ``theta`` is the angle from the vertical axis (z) in [0, 90]
degrees, binned in equal solid angle (equal steps of cos theta), so an
isotropic pack has a flat density.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import n_snapshots
from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network.contacts import particle_ids, snapshot_contacts, spatial_axes, unit_and_length, up_axis

__all__ = ["orientation", "contact_angles"]


def contact_angles(c) -> np.ndarray:
    """Folded contact angles (degrees) of a :class:`~granstat.network.contacts.Contacts` with vectors."""
    unit, _ = unit_and_length(c.branch) if c.n else (np.zeros((0, c.d)), None)
    if c.d == 2:
        return np.degrees(np.arctan2(unit[:, 1], unit[:, 0])) % 180.0
    up = up_axis(c.axes)
    return np.degrees(np.arccos(np.clip(np.abs(unit[:, up]), 0.0, 1.0)))


def orientation(ds: xr.Dataset, bins: int = 18, force_bins=None, walls: bool = False) -> xr.Dataset:
    """Per snapshot and angle bin: contact density, mean forces and P(f | theta).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    bins : int
        The number of angle bins (default 18).
    force_bins : array_like, optional
        The edges in f = F_n / <F_n> of ``force_density`` (default 0 to 4 in 16
        steps; forces above the last edge are not in the histogram but are in the counts).
    walls : bool
        Include wall contacts (default False).

    Returns
    -------
    xarray.Dataset
        (snapshot, angle) with coordinates ``angle`` (bin centre, degrees),
        ``angle_left``/``angle_right``: ``contact_density`` (2D: the fraction of
        contacts per degree, 1/180 for an isotropic pack; 3D: the fraction per unit
        cos theta, 1 for an isotropic pack), ``contact_fraction`` (share of the
        contacts in the bin), ``mean_normal_force`` <f_n>(theta) and
        ``mean_tangential_force`` <f_t>(theta) (N), ``count``; and (snapshot,
        angle, force) ``force_density``: P(f | theta) of ``f = F_n / <F_n>``
        (<F_n> over the whole snapshot).
    """
    bins = check.whole(bins, "bins", minimum=1, maximum=check.MAX_BINS)
    edges_f = (np.linspace(0.0, 4.0, 17) if force_bins is None else
               check.number_list(force_bins, "force_bins", minimum_size=2, maximum_size=check.MAX_BINS + 1))
    if edges_f.ndim != 1 or edges_f.size < 2 or np.any(np.diff(edges_f) <= 0):
        raise InputError("force_bins must be increasing bin edges", parameter="force_bins")
    axes = spatial_axes(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    if d == 2:
        edges = np.linspace(0.0, 180.0, bins + 1)
        measure = np.diff(edges)  # degrees
    else:
        cos_edges = np.linspace(1.0, 0.0, bins + 1)
        edges = np.degrees(np.arccos(cos_edges))
        measure = -np.diff(cos_edges)  # solid-angle share of the hemisphere
    count = np.zeros((n_s, bins), dtype=np.int64)
    density = np.full((n_s, bins), np.nan)
    fraction = np.full((n_s, bins), np.nan)
    mean_fn = np.full((n_s, bins), np.nan)
    mean_ft = np.full((n_s, bins), np.nan)
    pf = np.full((n_s, bins, edges_f.size - 1), np.nan)
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the orientation statistics", ids=ids, axes=axes)
        use = np.ones(c.n, dtype=bool) if walls else c.pair
        if not use.any():
            continue
        theta = contact_angles(c)[use]
        fn = c.fn[use]
        ft = c.ft[use]
        which = np.clip(np.searchsorted(edges, theta, side="right") - 1, 0, bins - 1)
        count[k] = np.bincount(which, minlength=bins)
        n = use.sum()
        fraction[k] = count[k] / n
        density[k] = fraction[k] / measure
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_fn[k] = np.bincount(which, weights=fn, minlength=bins) / count[k]
            known = np.isfinite(ft)
            mean_ft[k] = (np.bincount(which[known], weights=ft[known], minlength=bins)
                          / np.bincount(which[known], minlength=bins))
        mean = fn.mean()
        if mean > 0:
            f = fn / mean
            hist, _, _ = np.histogram2d(which, f, bins=[np.arange(bins + 1) - 0.5, edges_f])
            with np.errstate(invalid="ignore", divide="ignore"):
                pf[k] = hist / count[k][:, None] / np.diff(edges_f)[None, :]
    centre = 0.5 * (edges[1:] + edges[:-1])
    density_units = "1/degree" if d == 2 else "1"
    density_name = ("fraction of contacts per degree of contact angle" if d == 2 else
                    "contact density per unit solid angle, relative to isotropy (1 = isotropic)")
    return xr.Dataset(
        {
            "count": (("snapshot", "angle"), count, {"units": "1", "long_name": "contacts in the angle bin"}),
            "contact_fraction": (("snapshot", "angle"), fraction, {"units": "1", "long_name":
                                                                    "fraction of contacts in the angle bin"}),
            "contact_density": (("snapshot", "angle"), density, {"units": density_units, "long_name": density_name}),
            "mean_normal_force": (("snapshot", "angle"), mean_fn, {"units": "N", "long_name": "mean normal force"}),
            "mean_tangential_force": (("snapshot", "angle"), mean_ft, {"units": "N", "long_name":
                                                                        "mean tangential force"}),
            "force_density": (("snapshot", "angle", "force"), pf, {"units": "1", "long_name": "P(f | theta)"}),
        },
        coords={
            "angle": ("angle", centre, {"units": "degree", "long_name": "contact angle" if d == 2 else
                                        "contact angle from the vertical"}),
            "angle_left": ("angle", edges[:-1], {"units": "degree", "long_name": "left edge of the angle bin"}),
            "angle_right": ("angle", edges[1:], {"units": "degree", "long_name": "right edge of the angle bin"}),
            "force": ("force", 0.5 * (edges_f[1:] + edges_f[:-1]), {"units": "1", "long_name":
                                                                     "normalized normal force f = F/<F>"}),
        },
        attrs={"spatial_axes": " ".join(axes), "walls": int(bool(walls)),
               "angle_convention": ("atan2(n_2, n_1) folded to [0, 180): from the first axis towards the second"
                                    if d == 2 else "angle from the vertical axis, folded to [0, 90]; bins of "
                                                   "equal solid angle")},
    )
