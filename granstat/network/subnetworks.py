"""Strong and weak sub-networks (Radjai, Wolf, Jean & Moreau, Phys. Rev. Lett. 80, 61 (1998)).

The contacts of a snapshot are split at ``f = F_n / <F_n> = threshold`` (default
1): the strong network carries f > threshold, the weak one the rest.  Radjai
et al. found that the strong network carries the deviatoric load and the weak
one (over half the contacts) mostly pressure, with a nearly isotropic or
orthogonal fabric.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.errors import InputError
from granstat.network._common import particle_ids, snapshot_contacts, spatial_axes
from granstat.network.fabric import anisotropy_of, fabric_tensors
from granstat.network.stress import principal_stresses, snapshot_stress

__all__ = ["strong_weak", "split_one"]


def strong_weak(ds: xr.Dataset, threshold: float = 1.0, walls: bool = False) -> xr.Dataset:
    """Fraction of contacts, share of the stress and fabric of the strong and weak networks.

    Returns a Dataset (snapshot, network = ["strong", "weak"]): ``contact_fraction``,
    ``pressure_share`` (p of the sub-network's contacts over p of all, from the
    stress sums (1), so V cancels), ``deviatoric_share`` (the same for q),
    ``q_over_p`` of the sub-network's stress, ``anisotropy_contact`` (a_c of its
    contact fabric) and in 2D ``direction_contact`` (degrees).  ``walls``:
    include wall contacts (default: pairs only).  ``<F_n>`` is over the
    contacts used.
    """
    if not (np.isfinite(threshold) and threshold >= 0):
        raise InputError(f"threshold must be a finite f >= 0, got {threshold!r}", parameter="threshold")
    axes = spatial_axes(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = ds.granstat.n_snapshots
    fields = ("contact_fraction", "pressure_share", "deviatoric_share", "q_over_p", "anisotropy_contact",
              "direction_contact")
    out = {name: np.full((n_s, 2), np.nan) for name in fields}
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the strong and weak networks", ids=ids, axes=axes)
        for name, values in split_one(c, threshold, walls).items():
            out[name][k] = values
    attrs = {"contact_fraction": ("1", "fraction of the contacts"),
             "pressure_share": ("1", "share of the pressure carried"),
             "deviatoric_share": ("1", "share of the deviatoric stress carried"),
             "q_over_p": ("1", "deviatoric ratio q/p of the sub-network's stress"),
             "anisotropy_contact": ("1", "contact anisotropy a_c of the sub-network"),
             "direction_contact": ("degree", "direction of the contact anisotropy")}
    data = {name: (("snapshot", "network"), out[name], {"units": attrs[name][0], "long_name": attrs[name][1]})
            for name in fields if d == 2 or name != "direction_contact"}
    return xr.Dataset(data, coords={"network": ["strong", "weak"]},
                      attrs={"threshold": float(threshold), "walls": int(bool(walls)),
                             "split": "strong: F_n / <F_n> > threshold"})


def split_one(c, threshold: float = 1.0, walls: bool = False) -> dict:
    """The strong/weak statistics of one snapshot's contacts ``c``: name -> [strong, weak]."""
    d = c.d
    out = {name: np.full(2, np.nan) for name in ("contact_fraction", "pressure_share", "deviatoric_share",
                                                 "q_over_p", "anisotropy_contact", "direction_contact")}
    use = np.ones(c.n, dtype=bool) if walls else c.pair
    if not use.any():
        return out
    fn = c.fn[use]
    mean = fn.mean()
    if not mean > 0:
        return out
    strong = np.zeros(c.n, dtype=bool)
    strong[use] = fn / mean > threshold
    weak = use & ~strong
    axes = c.axes
    total = principal_stresses(_as_tensor(snapshot_stress(_subset(c, use), True), axes))
    for col, mask in enumerate((strong, weak)):
        out["contact_fraction"][col] = mask.sum() / use.sum()
        if not mask.any():
            continue
        sub = _subset(c, mask)
        s = principal_stresses(_as_tensor(snapshot_stress(sub, True), axes))
        out["pressure_share"][col] = float(s.pressure / total.pressure)
        out["deviatoric_share"][col] = float(s.deviatoric_stress / total.deviatoric_stress)
        out["q_over_p"][col] = float(s.q_over_p)
        out["anisotropy_contact"][col], out["direction_contact"][col] = anisotropy_of(fabric_tensors(sub), d)["contact"]
    return out


def _as_tensor(values, axes):
    return xr.DataArray(values, dims=("row", "column"), coords={"row": list(axes), "column": list(axes)})


def _subset(c, mask):
    from dataclasses import replace

    return replace(c, i=c.i[mask], j=c.j[mask], wall=c.wall[mask], fn=c.fn[mask], ft=c.ft[mask],
                   force=c.force[mask], branch=c.branch[mask])
