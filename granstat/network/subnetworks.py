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

from granstat.dataset import n_snapshots
from granstat.network import _arguments as check
from granstat.network.contacts import particle_ids, snapshot_contacts, spatial_axes
from granstat.network.contacts import unit_and_length
from granstat.network.fabric import as_scalar

__all__ = ["strong_weak", "split_one"]


def strong_weak(ds: xr.Dataset, threshold: float = 1.0, walls: bool = False) -> xr.Dataset:
    """Fraction of contacts, share of the stress and fabric of the strong and weak networks.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    threshold : float
        The split in f = F_n/<F_n> (default 1: strong above the mean force);
        ``<F_n>`` is over the contacts used.
    walls : bool
        Include wall contacts (default False: pairs only).

    Returns
    -------
    xarray.Dataset
        (snapshot, network = ["strong", "weak"]): ``contact_fraction``,
        ``pressure_share`` (p of the sub-network's contacts over p of all, from the
        stress sums (1), so V cancels), ``deviatoric_share`` (the same for q),
        ``q_over_p`` of the sub-network's stress, ``fabric`` (snapshot, network, row,
        column: its contact fabric, trace 1), ``anisotropy_contact`` (a_c of that
        fabric) and in 2D ``direction_contact`` (degrees).
    """
    threshold = check.number(threshold, "threshold", minimum=0.0)
    axes = spatial_axes(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    fields = ("contact_fraction", "pressure_share", "deviatoric_share", "q_over_p", "anisotropy_contact",
              "direction_contact")
    out = {name: np.full((n_s, 2), np.nan) for name in fields}
    fabric = np.full((n_s, 2, d, d), np.nan)
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the strong and weak networks", ids=ids, axes=axes)
        for name, values in split_one(c, threshold, walls).items():
            if name == "fabric":
                fabric[k] = values
            else:
                out[name][k] = values
    attrs = {"contact_fraction": ("1", "fraction of the contacts"),
             "pressure_share": ("1", "share of the pressure carried"),
             "deviatoric_share": ("1", "share of the deviatoric stress carried"),
             "q_over_p": ("1", "deviatoric ratio q/p of the sub-network's stress"),
             "anisotropy_contact": ("1", "contact anisotropy a_c of the sub-network"),
             "direction_contact": ("degree", "direction of the contact anisotropy")}
    data = {name: (("snapshot", "network"), out[name], {"units": attrs[name][0], "long_name": attrs[name][1]})
            for name in fields if d == 2 or name != "direction_contact"}
    data["fabric"] = (("snapshot", "network", "row", "column"), fabric,
                      {"units": "1", "long_name": "contact fabric of the sub-network (trace 1)"})
    return xr.Dataset(data, coords={"network": ["strong", "weak"], "row": list(axes), "column": list(axes)},
                      attrs={"threshold": float(threshold), "walls": int(bool(walls)),
                             "split": "strong: F_n / <F_n> > threshold"})


def _p_q(tensor):
    """Pressure and deviatoric stress (as :func:`principal_stresses`) of a (d, d) array."""
    d = tensor.shape[0]
    sym = 0.5 * (tensor + tensor.T)
    p = np.trace(sym) / d
    if d == 2:
        w = np.linalg.eigvalsh(sym)
        return p, 0.5 * (w[-1] - w[0])
    dev = sym - p * np.eye(d)
    return p, float(np.sqrt(1.5 * np.sum(dev * dev)))


def split_one(c, threshold: float = 1.0, walls: bool = False) -> dict:
    """The strong/weak statistics of one snapshot's contacts ``c``: name -> [strong, weak].

    The strong network's sums are made once; the weak network's are the total's
    minus them (one pass over the strong contacts, none over the weak ones).
    """
    d = c.d
    out = {name: np.full(2, np.nan) for name in ("contact_fraction", "pressure_share", "deviatoric_share",
                                                 "q_over_p", "anisotropy_contact", "direction_contact")}
    use = np.ones(c.n, dtype=bool) if walls else c.pair
    n_use = int(use.sum())
    if not n_use:
        return out
    fn = c.fn[use]
    mean = fn.mean()
    if not mean > 0:
        return out
    strong = np.zeros(c.n, dtype=bool)
    strong[use] = fn / mean > threshold
    n_strong = int(strong.sum())
    if use.all():
        branch, force = c.branch, c.force
    else:
        branch, force = c.branch[use], c.force[use]
    unit, _ = unit_and_length(branch)
    total_stress = -(branch.T @ force)
    total_fabric = unit.T @ unit
    s_branch, s_force, s_unit = branch[strong[use]], force[strong[use]], unit[strong[use]]
    stress = {"strong": -(s_branch.T @ s_force)}
    stress["weak"] = total_stress - stress["strong"]
    fabric = {"strong": s_unit.T @ s_unit}
    fabric["weak"] = total_fabric - fabric["strong"]
    counts = {"strong": n_strong, "weak": n_use - n_strong}
    p_total, q_total = _p_q(total_stress)
    for col, name in enumerate(("strong", "weak")):
        out["contact_fraction"][col] = counts[name] / n_use
        if not counts[name]:
            continue
        p, q = _p_q(stress[name])
        with np.errstate(invalid="ignore", divide="ignore"):
            out["pressure_share"][col] = p / p_total
            out["deviatoric_share"][col] = q / q_total
            out["q_over_p"][col] = q / p
        factor = 4.0 if d == 2 else 7.5
        a = factor * (fabric[name] / counts[name] - np.eye(d) / d)
        out["anisotropy_contact"][col], out["direction_contact"][col] = as_scalar(a)
        out.setdefault("fabric", np.full((2, d, d), np.nan))[col] = fabric[name] / counts[name]
    return out
