"""The grains of a pack: particles of other roles (a piston made of spheres, a rigid body) taken out.

A dataset with ``particle_role`` names, per particle, "grain" or the body the
particle belongs to ("piston", or any other name).  :func:`grains_only`
returns the same pack with the grains alone, the bodies turned into the
boundaries they are:

* a contact between a grain and a body particle becomes a wall contact of the
  grain: the body's id is replaced by the wall id of its role (``piston`` and
  ``top`` -> -2 top; a role named like a wall, such as ``bottom`` or ``left``,
  -> that wall; any other role -> -5 "other"), its force kept, its branch
  vector made the grain's lever arm (from the grain's centre to the contact
  point: ``contact_x/y/z`` where known, else ``r - overlap/2`` along the line of
  centres, minimum image across the periodic axes).  So the piston's load is
  measured from its contacts: it is the top wall's load;
* contacts between two body particles (the body's own bonds or overlaps) are dropped;
* the body particles leave the ``particle`` dimension.

The result's attributes say what was left out: ``left_out_particles`` (the
count), ``left_out_roles`` (JSON: role -> count), ``body_contacts_as_walls``
and ``body_contacts_dropped``.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from granstat.dataset.box import minimum_image, snapshot_box
from granstat.dataset.schema import WALL_IDS
from granstat.errors import InputError

__all__ = ["grains_only", "body_wall_id", "describe", "LEFT_OUT_ATTRIBUTE"]

#: the attribute a grains-only dataset carries: the number of particles left out
LEFT_OUT_ATTRIBUTE = "left_out_particles"
_AXES = ("x", "y", "z")


def body_wall_id(role: str) -> int:
    """The wall id a body of ``role`` becomes: -2 for ``piston`` (and ``top``), a wall's own name's id, else -5."""
    role = str(role)
    if role == "piston":
        return WALL_IDS["top"]
    return WALL_IDS.get(role, WALL_IDS["other"])


def _roles(ds: xr.Dataset) -> np.ndarray | None:
    if "particle_role" not in ds.variables:
        return None
    return np.asarray(ds["particle_role"].values).astype(str)


def grains_only(ds: xr.Dataset) -> tuple[xr.Dataset, dict | None]:
    """``(dataset of the grains alone, what was left out)``; ``(ds, None)`` when every particle is a grain.

    See the module docstring.  A dataset that is already grains only (it has
    the attribute ``left_out_particles``) is returned as it is, with its record.
    """
    if LEFT_OUT_ATTRIBUTE in ds.attrs:
        return ds, _record(ds.attrs)
    roles = _roles(ds)
    if roles is None or np.all(roles == "grain"):
        return ds, None
    if "particle_id" not in ds.variables:
        raise InputError("particle_role needs the particle_id coordinate", parameter="particle_role")
    ids = np.asarray(ds["particle_id"].values, dtype=np.int64)
    body = roles != "grain"
    lookup = {int(i): r for i, r, b in zip(ids, roles, body) if b}
    counts = {}
    for r in roles[body]:
        counts[r] = counts.get(r, 0) + 1
    record = {"left_out_particles": int(body.sum()), "left_out_roles": counts,
              "body_contacts_as_walls": 0, "body_contacts_dropped": 0}
    out = ds.isel(particle=np.flatnonzero(~body))
    if "particle_i" not in ds.variables or ds.sizes.get("contact", 0) == 0:
        return _stamp(out, record), record
    pi = np.asarray(ds["particle_i"].values, dtype=np.int64)
    pj = np.asarray(ds["particle_j"].values, dtype=np.int64)
    body_ids = np.fromiter(lookup, dtype=np.int64, count=len(lookup))
    bi, bj = np.isin(pi, body_ids), np.isin(pj, body_ids)
    drop = bi & bj
    convert = bi ^ bj
    record["body_contacts_as_walls"] = int(convert.sum())
    record["body_contacts_dropped"] = int(drop.sum())
    wall_of = {p: body_wall_id(role) for p, role in lookup.items()}
    new_i, new_j = pi.copy(), pj.copy()
    new_i[convert & bi] = [wall_of[int(p)] for p in pi[convert & bi]]
    new_j[convert & bj] = [wall_of[int(p)] for p in pj[convert & bj]]
    out = out.copy()
    out["particle_i"] = ds["particle_i"].copy(data=new_i)
    out["particle_j"] = ds["particle_j"].copy(data=new_j)
    levers = _grain_levers(ds, convert, bi, pi, pj)
    if levers is not None:
        for a, name in enumerate(_AXES[: levers.shape[1]]):
            values = (np.asarray(ds[f"branch_{name}"].values, dtype=np.float64).copy()
                      if f"branch_{name}" in ds.variables else np.full(ds.sizes["contact"], np.nan))
            values[convert] = levers[:, a]
            out[f"branch_{name}"] = xr.Variable(("contact",), values, {
                "units": "m", "long_name": f"branch vector from particle_i to particle_j (or the contact point), "
                f"{name}"})
    if drop.any():
        keep = np.flatnonzero(~drop)
        snapshot = np.asarray(ds["snapshot_index"].values)
        out = out.isel(contact=keep)
        counts_new = np.bincount(snapshot[keep], minlength=ds.sizes.get("snapshot", 0)).astype(np.int64)
        out["contact_count"] = ds["contact_count"].copy(data=counts_new)
    return _stamp(out, record), record


def _grain_levers(ds, convert, bi, pi, pj) -> np.ndarray | None:
    """(n_converted, 3) branch vectors in the dataset's orientation: from particle_i's centre (grain first) to the
    contact point, or (body first) from the contact point to the grain's centre; None without geometry."""
    if not convert.any():
        return None
    index = np.flatnonzero(convert)
    grain_first = ~bi[index]
    sign = np.where(grain_first, 1.0, -1.0)[:, None]
    grain = np.where(grain_first, pi[index], pj[index])
    other = np.where(grain_first, pj[index], pi[index])
    have_pos = all(a in ds.variables for a in _AXES)
    have_point = all(f"contact_{a}" in ds.variables for a in _AXES)
    have_branch = all(f"branch_{a}" in ds.variables for a in _AXES)
    if not (have_point or have_branch or have_pos):
        return None
    ids = np.asarray(ds["particle_id"].values, dtype=np.int64)
    order = np.argsort(ids)
    row = lambda p: order[np.searchsorted(ids[order], p)]  # noqa: E731 - ids are known particles here
    snap = np.asarray(ds["snapshot_index"].values)[index]
    lever = np.full((index.size, 3), np.nan)
    pos = None
    if have_pos:
        pos = np.stack([np.asarray(ds[a].values, dtype=np.float64) for a in _AXES], axis=-1)
        if pos.ndim == 2:
            pos = np.broadcast_to(pos, (ds.sizes.get("snapshot", 1),) + pos.shape)
    periods = np.zeros((index.size, 3))
    for k in np.unique(snap):
        box = snapshot_box(ds, int(k))
        if box is not None:
            periods[snap == k] = box.periods()
    if have_point and pos is not None:
        point = np.stack([np.asarray(ds[f"contact_{a}"].values, dtype=np.float64)[index] for a in _AXES], axis=1)
        for k in np.unique(snap):
            sel = snap == k
            lever[sel] = minimum_image(point[sel] - pos[k][row(grain[sel])], periods[sel][0])
    missing = ~np.all(np.isfinite(lever), axis=1)
    if missing.any():
        direction = np.full((index.size, 3), np.nan)
        if have_branch:
            direction = np.stack([np.asarray(ds[f"branch_{a}"].values, dtype=np.float64)[index] for a in _AXES],
                                 axis=1) * sign  # from the grain towards the body particle
        if pos is not None:
            for k in np.unique(snap):
                sel = (snap == k) & ~np.all(np.isfinite(direction), axis=1)
                if sel.any():
                    direction[sel] = minimum_image(pos[k][row(other[sel])] - pos[k][row(grain[sel])],
                                                   periods[sel][0])
        length = np.linalg.norm(direction, axis=1)
        reach = 0.5 * length  # without radii: half the distance of the centres
        if "radius" in ds.variables and "snapshot" not in ds["radius"].dims:
            radius = np.asarray(ds["radius"].values, dtype=np.float64)[row(grain)]
            overlap = (np.nan_to_num(np.asarray(ds["overlap"].values, dtype=np.float64)[index])
                       if "overlap" in ds.variables else np.zeros(index.size))
            reach = np.where(np.isfinite(radius), radius - 0.5 * overlap, reach)
        with np.errstate(invalid="ignore", divide="ignore"):
            lever[missing] = (direction / length[:, None] * reach[:, None])[missing]
    return lever * sign


def _stamp(ds: xr.Dataset, record: dict) -> xr.Dataset:
    ds.attrs = dict(ds.attrs)
    ds.attrs[LEFT_OUT_ATTRIBUTE] = record["left_out_particles"]
    ds.attrs["left_out_roles"] = json.dumps(record["left_out_roles"], sort_keys=True)
    ds.attrs["body_contacts_as_walls"] = record["body_contacts_as_walls"]
    ds.attrs["body_contacts_dropped"] = record["body_contacts_dropped"]
    return ds


def _record(attrs) -> dict:
    return {"left_out_particles": int(attrs[LEFT_OUT_ATTRIBUTE]),
            "left_out_roles": json.loads(attrs.get("left_out_roles", "{}")),
            "body_contacts_as_walls": int(attrs.get("body_contacts_as_walls", 0)),
            "body_contacts_dropped": int(attrs.get("body_contacts_dropped", 0))}


def describe(record: dict) -> str:
    """One sentence on what :func:`grains_only` left out."""
    roles = ", ".join(f"{n} {r}" for r, n in sorted(record["left_out_roles"].items()))
    return (f"left out {record['left_out_particles']} particle(s) that are not grains ({roles}): their "
            f"{record['body_contacts_as_walls']} contact(s) with grains count as wall contacts (the piston's as the "
            f"top wall), {record['body_contacts_dropped']} contact(s) between them are dropped; grains_only=False "
            "keeps them as particles")
