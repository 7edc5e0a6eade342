"""``summary(ds)``: every per-snapshot scalar of the network statistics in one Dataset.

One pass per snapshot: the contacts are turned into arrays once
(:func:`granstat.network.contacts.snapshot_contacts`) and every statistic is
made from them.  What cannot be computed from the data (no volume, no
vectors, no friction coefficient) is left out, and the attribute ``skipped``
says what and why: never a column of silent NaN.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import WALL_NAMES, n_snapshots
from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network.chain_summary import add_chain_statistics
from granstat.network.contacts import (BAD_PARTICLE_DATA, axes_and_reason, particle_ids, snapshot_contacts,
                                       stress_units)
from granstat.network.coordination import check_zmin, criterion_text, default_zmin, peel
from granstat.network.exponent import power_law_exponent
from granstat.network.fabric import anisotropy_of, fabric_tensors, q_over_p_fabric
from granstat.network.friction import friction_coefficient, wall_friction_coefficient
from granstat.network.stress import principal_stresses, snapshot_stress
from granstat.network.volume import volume_attrs, volume_choice
from granstat.network.subnetworks import split_one

__all__ = ["summary", "SUMMARY_VARIABLES"]

#: name -> (units, long_name); units "stress" become Pa or N/m
SUMMARY_VARIABLES = {
    "contact_count": ("1", "number of contacts"),
    "wall_contact_count": ("1", "number of wall contacts"),
    "particle_count": ("1", "number of particles"),
    "z_mean": ("1", "mean coordination number Z (walls counted)"),
    "z_backbone": ("1", "mean coordination number of the backbone"),
    "rattler_fraction": ("1", "fraction of rattlers"),
    "rattler_contact_fraction": ("1", "fraction of contacts touching a rattler"),
    "zmin": ("1", "rattler criterion: fewest contacts kept"),
    "pressure": ("stress", "pressure p (walls counted)"),
    "deviatoric_stress": ("stress", "deviatoric stress q (walls counted)"),
    "q_over_p": ("1", "deviatoric ratio q/p (walls counted)"),
    "stress_direction": ("degree", "direction of the most compressive principal stress"),
    "pressure_pairs": ("stress", "pressure p of the particle pairs (pair virial)"),
    "anisotropy_contact": ("1", "contact anisotropy a_c"),
    "anisotropy_normal_force": ("1", "normal-force anisotropy a_n"),
    "anisotropy_tangential_force": ("1", "tangential-force anisotropy a_t"),
    "anisotropy_branch": ("1", "branch anisotropy a_l"),
    "direction_contact": ("degree", "direction of the contact anisotropy"),
    "q_over_p_fabric": ("1", "q/p from the anisotropies, added with their directions"),
    "stress_force_fabric_error": ("1", "relative error of the stress-force-fabric relation"),
    "strong_contact_fraction": ("1", "fraction of contacts in the strong network"),
    "strong_pressure_share": ("1", "share of the pressure carried by the strong network"),
    "strong_deviatoric_share": ("1", "share of the deviatoric stress carried by the strong network"),
    "sliding_fraction": ("1", "fraction of sliding contacts"),
    "mean_mobilization": ("1", "mean friction mobilization f_t / (mu f_n)"),
    "theta": ("1", "small-force exponent theta (backbone)"),
    "theta_stderr": ("1", "standard error of theta (backbone)"),
    "theta_n_used": ("1", "forces used for theta (backbone)"),
    "theta_all": ("1", "small-force exponent theta (every contact)"),
    "theta_all_stderr": ("1", "standard error of theta (every contact)"),
}
for _name in WALL_NAMES.values():
    SUMMARY_VARIABLES[f"load_{_name}"] = ("N", f"normal load on the {_name} wall")


def summary(ds: xr.Dataset, zmin: int | None = None, *, volume=None, mu=None, wall_mu=None, threshold: float = 1.0,
            fraction: float = 0.1, tolerance: float = 1e-3, chains: bool = False) -> xr.Dataset:
    """Every per-snapshot network scalar (``SUMMARY_VARIABLES``), as a Dataset along ``snapshot``.

    Fabric and strong/weak statistics are over particle pairs; the stress
    with the walls counted; theta over the backbone's contacts (``theta``) and
    over all (``theta_all``).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    zmin : int, optional
        The rattler criterion (:func:`~granstat.network.coordination`).
    volume : optional
        As in :func:`~granstat.network.stress` (default the pack's volume; attributes
        ``volume``, ``volume_method``, ``volume_bounds``).
    mu : float, optional
        The friction coefficient (default the dataset's ``friction``).
    wall_mu : float, optional
        That of the wall contacts (default the dataset's ``wall_friction``, else ``mu``).
    threshold : float
        The strong/weak split in f = F/<F> (default 1).
    fraction : float
        The range of the small-force exponent (default 0.1, :func:`small_force_exponent`).
    tolerance : float
        Sliding when m >= 1 - tolerance (default 1e-3).
    chains : bool
        Also the force-chain count and mean length, the Janssen K mu of
        the side walls and the force correlation length
        (:data:`granstat.network.chain_summary.CHAIN_SUMMARY_VARIABLES`).  Off by
        default, like the scene's ``[network] chains``: these spatial statistics
        take ~3x the time of all the others together (docs/benchmarks.md).

    Returns
    -------
    xarray.Dataset
        The variables of ``SUMMARY_VARIABLES`` along ``snapshot``.  A snapshot with
        no contacts gives NaN and counts of 0.
    """
    zmin_given = check_zmin(zmin)
    threshold = check.number(threshold, "threshold", minimum=0.0)
    fraction = check.number(fraction, "fraction", minimum=0.0, maximum=1.0, strict_min=True)
    tolerance = check.number(tolerance, "tolerance", minimum=0.0)
    axes, axes_reason = axes_and_reason(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    skipped = []
    try:
        vol, volume_method, volume_detail = volume_choice(ds, volume, axes)
    except InputError as error:
        if error.parameter in BAD_PARTICLE_DATA:  # a NaN position of a particle in contact: bad data, not missing
            raise
        vol = None
        skipped.append(f"stress (pressure, q/p, pressure_pairs): {error.message}")
    try:
        mu_value = friction_coefficient(ds, mu) if "tangential_force" in ds.variables else None
        if mu_value is None:
            skipped.append("friction mobilization: no tangential forces")
        else:
            wall_mu_value = wall_friction_coefficient(ds, mu_value, wall_mu)
    except InputError as error:
        mu_value = None
        skipped.append(f"friction mobilization: {error.message}")
    values = {name: np.full(n_s, np.nan) for name in SUMMARY_VARIABLES}
    vectors_ok = True
    criteria = []
    for k in range(n_s):
        c = None
        if vectors_ok:
            try:
                c = snapshot_contacts(ds, k, vectors=True, what="the summary", ids=ids, axes=axes)
            except InputError as error:
                if error.parameter in BAD_PARTICLE_DATA:
                    raise
                vectors_ok = False
                skipped.append(f"stress, fabric and strong/weak networks: {error.message}")
        if c is None:
            c = snapshot_contacts(ds, k, what="the summary", ids=ids, axes=axes)
        z = default_zmin(ds, k, d) if zmin_given is None else zmin_given
        criteria.append(criterion_text(z, zmin_given is None, d))
        v = {name: values[name] for name in values}
        v["contact_count"][k] = c.n
        v["wall_contact_count"][k] = np.count_nonzero(~c.pair)
        n_particles = c.n_particles  # this snapshot's own (a pooled sweep's members differ)
        v["particle_count"][k] = n_particles
        v["zmin"][k] = z
        contacts, backbone, rattler, keep = peel(c, z)
        if n_particles:
            v["z_mean"][k] = contacts.sum() / n_particles
            v["rattler_fraction"][k] = rattler.sum() / n_particles
            alive = ~rattler if c.present is None else c.present & ~rattler
            if alive.any():
                v["z_backbone"][k] = backbone[alive].mean()
        for wid, name in WALL_NAMES.items():
            v[f"load_{name}"][k] = c.fn[c.wall == wid].sum()
        if c.n == 0:
            continue
        v["rattler_contact_fraction"][k] = np.count_nonzero(~keep) / c.n
        if c.fn.mean() > 0:
            est = power_law_exponent(c.fn / c.fn.mean(), fraction=fraction)
            v["theta_all"][k], v["theta_all_stderr"][k] = est["theta"], est["theta_stderr"]
        kept = c.fn[keep]
        if kept.size and kept.mean() > 0:
            est = power_law_exponent(kept / kept.mean(), fraction=fraction)
            v["theta"][k], v["theta_stderr"][k], v["theta_n_used"][k] = est["theta"], est["theta_stderr"], est["n_used"]
        if mu_value is not None:
            mu_c = np.where(c.pair, mu_value, wall_mu_value)
            with np.errstate(invalid="ignore", divide="ignore"):
                m = np.where((c.fn > 0) & (mu_c > 0), c.ft / (mu_c * c.fn), np.nan)
            m = m[np.isfinite(m)]
            if m.size:
                v["sliding_fraction"][k] = np.count_nonzero(m >= 1.0 - tolerance) / m.size
                v["mean_mobilization"][k] = m.mean()
        if not vectors_ok:
            continue
        if vol is not None:
            s = principal_stresses(xr.DataArray(snapshot_stress(c, True) / vol[k], dims=("row", "column"),
                                                coords={"row": list(axes), "column": list(axes)}))
            v["pressure"][k] = float(s.pressure)
            v["deviatoric_stress"][k] = float(s.deviatoric_stress)
            v["q_over_p"][k] = float(s.q_over_p)
            direction = s.principal_direction.values[0]
            if d == 2 and np.all(np.isfinite(direction)):
                v["stress_direction"][k] = np.degrees(np.arctan2(direction[1], direction[0])) % 180.0
            if c.pair.any():
                v["pressure_pairs"][k] = np.trace(snapshot_stress(c, False)) / d / vol[k]
        if c.pair.any():
            t = fabric_tensors(c, c.pair)
            for name, (a, theta) in anisotropy_of(t, d).items():
                v[f"anisotropy_{name}"][k] = a
                if name == "contact":
                    v["direction_contact"][k] = theta
            v["q_over_p_fabric"][k] = q_over_p_fabric(t, d)
            approx = t["n_contacts"] * t["mean_length"] * t["mean_normal_force"] * (
                t["normal_force"] + t["tangential_force"])
            norm = np.linalg.norm(t["exact"])
            if norm > 0:
                v["stress_force_fabric_error"][k] = np.linalg.norm(approx - t["exact"]) / norm
            sw = split_one(c, threshold, False)
            v["strong_contact_fraction"][k] = sw["contact_fraction"][0]
            v["strong_pressure_share"][k] = sw["pressure_share"][0]
            v["strong_deviatoric_share"][k] = sw["deviatoric_share"][0]
    drop = set()
    if vol is None or not vectors_ok:
        drop |= {"pressure", "deviatoric_stress", "q_over_p", "stress_direction", "pressure_pairs"}
    if not vectors_ok:
        drop |= {n for n in SUMMARY_VARIABLES if n.startswith(("anisotropy_", "strong_"))}
        drop |= {"direction_contact", "q_over_p_fabric", "stress_force_fabric_error"}
    if mu_value is None:
        drop |= {"sliding_fraction", "mean_mobilization"}
    if d != 2:
        drop |= {"stress_direction", "direction_contact"}
    ints = {"contact_count", "wall_contact_count", "particle_count", "zmin", "theta_n_used"}
    data = {}
    for name, (units, long_name) in SUMMARY_VARIABLES.items():
        if name in drop:
            continue
        array = values[name]
        if name in ints:
            array = np.nan_to_num(array).astype(np.int64)
        data[name] = ("snapshot", array, {"units": stress_units(d) if units == "stress" else units,
                                          "long_name": long_name})
    criterion = criteria[0] if len(set(criteria)) == 1 else "; ".join(
        f"snapshot {k}: {text}" for k, text in enumerate(criteria))
    if not criteria:
        criterion = "none (no snapshots)"
    attrs = {"rattler_criterion": criterion, "spatial_axes": " ".join(axes), "spatial_axes_reason": axes_reason,
             "dimension": d,
             "strong_threshold": float(threshold), "theta_fraction": float(fraction),
             "skipped": "; ".join(skipped) if skipped else "nothing"}
    if vol is not None:
        attrs.update(volume_attrs(vol, volume_method, volume_detail, d))
    if mu_value is not None:
        attrs["mu"] = mu_value
        attrs["wall_mu"] = wall_mu_value
    for key in ("source", "material"):
        if key in ds.attrs:
            attrs[key] = ds.attrs[key]
    coords = {"snapshot": ("snapshot", np.arange(n_s), {"units": "1", "long_name": "snapshot"})}
    if "applied_load" in ds.variables:
        coords["applied_load"] = ("snapshot", np.asarray(ds["applied_load"].values),
                                  dict(ds["applied_load"].attrs))
    out = xr.Dataset(data, coords=coords, attrs=attrs)
    if chains:
        out = add_chain_statistics(ds, out)
    return out
