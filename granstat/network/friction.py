"""Friction mobilization: how close each contact is to sliding.

    m_c = f_t / (mu f_n)

per contact (Coulomb: m <= 1; m = 1 slides).  ``mu`` is an argument or the
dataset's ``friction`` attribute (the DEM's); a wall contact takes the wall's
coefficient, ``wall_mu`` or the dataset's ``wall_friction`` attribute, and the
grains' only where neither is known.  Contacts with f_n = 0 have no
mobilization (NaN, left out of the statistics).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import contact_slice, n_snapshots, wall_mask
from granstat.errors import InputError
from granstat.network import _arguments as check

__all__ = ["mobilization", "friction_coefficient", "wall_friction_coefficient", "contact_friction"]


def friction_coefficient(ds: xr.Dataset, mu=None) -> float:
    """``mu`` if given, else the ``friction`` attribute; InputError if neither or not > 0."""
    if mu is None:
        mu = ds.attrs.get("friction")
        if mu is None:
            raise InputError("friction mobilization needs the friction coefficient: pass mu= (the dataset has no "
                             "'friction' attribute)", parameter="mu")
    mu = check.number(mu, "mu")
    if not (np.isfinite(mu) and mu > 0):
        raise InputError(f"friction mobilization needs a friction coefficient mu > 0, got {mu} (frictionless data "
                         "has no mobilization)", parameter="mu")
    return mu


def wall_friction_coefficient(ds: xr.Dataset, mu: float, wall_mu=None) -> float:
    """The particle-wall coefficient: ``wall_mu``, else the ``wall_friction`` attribute, else the grains' ``mu``."""
    if wall_mu is None:
        wall_mu = ds.attrs.get("wall_friction")
        if wall_mu is None:
            return mu
    return check.number(wall_mu, "wall_mu", minimum=0.0)


def contact_friction(particle_i, particle_j, mu: float, wall_mu: float) -> np.ndarray:
    """Per contact: ``wall_mu`` where one end is a wall (a negative id), ``mu`` between particles."""
    wall = (np.asarray(particle_i) < 0) | (np.asarray(particle_j) < 0)
    return np.where(wall, wall_mu, mu)


def mobilization(ds: xr.Dataset, mu=None, tolerance: float = 1e-3, bins: int = 20, walls: bool = True,
                 wall_mu=None) -> xr.Dataset:
    """Friction mobilization of every contact and its statistics per snapshot.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    mu : float, optional
        The friction coefficient of the particle contacts (default the dataset's ``friction``).
    tolerance : float
        A contact slides when m >= 1 - tolerance (default 1e-3).
    bins : int
        The number of bins of ``mobilization_density`` on [0, 1] (default 20).
    walls : bool
        ``walls=False`` leaves the wall contacts out of the per-snapshot statistics
        (default True: in).
    wall_mu : float, optional
        The friction coefficient the wall contacts are measured against (default the
        dataset's ``wall_friction``, else ``mu``): a frictionless wall (0) gives
        them no mobilization (NaN).

    Returns
    -------
    xarray.Dataset
        ``mobilization`` (contact) m = f_t / (mu f_n);
        ``mobilization_density`` (snapshot, mobilization_bin): its distribution on
        [0, 1] (values above 1 by round-off go into the last bin);
        ``sliding_fraction`` (snapshot): the share of contacts with m >= 1 - tolerance;
        ``mean_mobilization`` (snapshot); and ``joint_density`` (snapshot,
        fn_bin, ft_bin): the joint distribution of (f_n, f_t) / <f_n> on [0, 4] x
        [0, 4 mu].
    """
    if "tangential_force" not in ds.variables:
        raise InputError("friction mobilization needs the tangential forces (tangential_force)",
                         parameter="tangential_force")
    mu = friction_coefficient(ds, mu)
    tolerance = check.number(tolerance, "tolerance")
    bins = check.whole(bins, "bins", minimum=1, maximum=check.MAX_BINS)
    wall_mu = wall_friction_coefficient(ds, mu, wall_mu)
    if not (0 <= tolerance < 1):
        raise InputError(f"tolerance must be in [0, 1), got {tolerance}", parameter="tolerance")
    fn = np.asarray(ds["normal_force"].values, dtype=np.float64)
    ft = np.asarray(ds["tangential_force"].values, dtype=np.float64)
    per_contact = (contact_friction(ds["particle_i"].values, ds["particle_j"].values, mu, wall_mu)
                   if "particle_i" in ds.variables else np.full(fn.size, mu))
    with np.errstate(invalid="ignore", divide="ignore"):
        m = np.where((fn > 0) & (per_contact > 0), ft / (per_contact * fn), np.nan)
    n_s = n_snapshots(ds)
    edges = np.linspace(0.0, 1.0, bins + 1)
    density = np.full((n_s, bins), np.nan)
    sliding = np.full(n_s, np.nan)
    mean = np.full(n_s, np.nan)
    jedges_n = np.linspace(0.0, 4.0, 21)
    jedges_t = np.linspace(0.0, 4.0 * mu, 21)
    joint = np.full((n_s, 20, 20), np.nan)
    for k in range(n_s):
        sl = contact_slice(ds, k)
        mk = m[sl]
        if not walls and "particle_i" in ds.variables:
            mk = mk[~wall_mask(ds, k)]
        mk = mk[np.isfinite(mk)]
        if mk.size == 0:
            continue
        hist, _ = np.histogram(np.minimum(mk, 1.0), bins=edges)
        density[k] = hist / mk.size / np.diff(edges)
        sliding[k] = np.count_nonzero(mk >= 1.0 - tolerance) / mk.size
        mean[k] = mk.mean()
        fk, tk = fn[sl], ft[sl]
        ok = np.isfinite(tk)
        if walls is False and "particle_i" in ds.variables:
            ok &= ~wall_mask(ds, k)
        if ok.any() and fk[ok].mean() > 0:
            scale = fk[ok].mean()
            h2, _, _ = np.histogram2d(fk[ok] / scale, tk[ok] / scale, bins=[jedges_n, jedges_t])
            joint[k] = h2 / ok.sum() / (np.diff(jedges_n)[:, None] * np.diff(jedges_t)[None, :])
    return xr.Dataset(
        {
            "mobilization": ("contact", m, {"units": "1", "long_name": "friction mobilization f_t / (mu f_n)"}),
            "mobilization_density": (("snapshot", "mobilization_bin"), density,
                                     {"units": "1", "long_name": "distribution of the mobilization"}),
            "sliding_fraction": ("snapshot", sliding, {"units": "1", "long_name": "fraction of sliding contacts",
                                                       "tolerance": tolerance}),
            "mean_mobilization": ("snapshot", mean, {"units": "1", "long_name": "mean friction mobilization"}),
            "joint_density": (("snapshot", "fn_bin", "ft_bin"), joint,
                              {"units": "1", "long_name": "joint density of (f_n, f_t) / <f_n>"}),
        },
        coords={
            "mobilization_bin": ("mobilization_bin", 0.5 * (edges[1:] + edges[:-1]),
                                 {"units": "1", "long_name": "mobilization"}),
            "fn_bin": ("fn_bin", 0.5 * (jedges_n[1:] + jedges_n[:-1]), {"units": "1", "long_name": "f_n / <f_n>"}),
            "ft_bin": ("ft_bin", 0.5 * (jedges_t[1:] + jedges_t[:-1]), {"units": "1", "long_name": "f_t / <f_n>"}),
        },
        attrs={"mu": mu, "wall_mu": wall_mu, "walls": int(bool(walls))},
    )
