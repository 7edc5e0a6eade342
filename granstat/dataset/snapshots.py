"""The snapshots of a contact dataset: their contacts, forces and a summary, as plain functions.

Library code calls these; the ``ds.granstat`` accessor (:mod:`granstat.accessor`)
is a thin front that hands off to them, as xarray's ``.plot`` accessor hands
off to the functions of ``xarray.plot``.  Snapshot ``k`` holds the contacts
``contact[offset[k]:offset[k + 1]]`` of the CF contiguous ragged layout
(:func:`~granstat.dataset.schema.snapshot_offsets`); a negative ``k`` counts
from the end.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from granstat.dataset.schema import snapshot_offsets
from granstat.errors import InputError, shown
from granstat.notebook import Description

__all__ = ["n_snapshots", "check_snapshot", "contact_slice", "select_snapshot", "normal_forces", "wall_mask",
           "normalized_forces", "describe"]


def n_snapshots(ds: xr.Dataset) -> int:
    """Number of snapshots."""
    return int(ds.sizes.get("snapshot", 0))


def check_snapshot(ds: xr.Dataset, k: int) -> int:
    """``k`` as a snapshot position in ``0..n_snapshots-1`` (negative counts from the end), or an InputError."""
    n = n_snapshots(ds)
    if not isinstance(k, (int, np.integer)) or isinstance(k, bool):
        raise InputError(f"snapshot index must be an integer, got {shown(k)}", parameter="snapshot")
    if not -n <= k < n:
        raise InputError(f"snapshot {shown(k)} out of range: the dataset has {n}", parameter="snapshot")
    return int(k) % n


def contact_slice(ds: xr.Dataset, k: int, *, offsets: np.ndarray | None = None) -> slice:
    """The ``contact`` positions of snapshot ``k`` (``offsets``: the dataset's snapshot offsets, where known)."""
    k = check_snapshot(ds, k)
    if offsets is None:
        offsets = snapshot_offsets(ds["contact_count"].values)
    return slice(int(offsets[k]), int(offsets[k + 1]))


def select_snapshot(ds: xr.Dataset, k: int, *, offsets: np.ndarray | None = None) -> xr.Dataset:
    """Snapshot ``k`` alone: its contacts and its per-snapshot and particle data.

    The result keeps the ``snapshot`` dimension (length 1), so it is itself a
    valid contact dataset.
    """
    k = check_snapshot(ds, k)
    return ds.isel(contact=contact_slice(ds, k, offsets=offsets), snapshot=[k]).assign(
        snapshot_index=lambda d: xr.zeros_like(d["snapshot_index"])
    )


def normal_forces(ds: xr.Dataset, k: int, *, offsets: np.ndarray | None = None) -> np.ndarray:
    """Normal forces F (N) of snapshot ``k``."""
    return ds["normal_force"].values[contact_slice(ds, k, offsets=offsets)]


def wall_mask(ds: xr.Dataset, k: int, *, offsets: np.ndarray | None = None) -> np.ndarray:
    """True for contacts of snapshot ``k`` that involve a wall (a negative id)."""
    if "particle_i" not in ds:
        raise InputError("the dataset has no particle ids, so wall contacts are unknown", parameter="exclude_walls")
    sl = contact_slice(ds, k, offsets=offsets)
    return (ds["particle_i"].values[sl] < 0) | (ds["particle_j"].values[sl] < 0)


def normalized_forces(ds: xr.Dataset, k: int, *, exclude_walls: bool = False, mask=None,
                      offsets: np.ndarray | None = None) -> np.ndarray:
    """Normalized normal forces f = F / <F> of snapshot ``k`` (dimensionless).

    ``mask``: one boolean per contact of the snapshot, True for the contacts
    kept (for instance the backbone's, from :func:`granstat.network.rattler_mask`);
    ``exclude_walls`` also leaves out the wall contacts.  ``<F>`` is the mean
    over the contacts kept.  Raises :class:`InputError` when no contact is left
    or the mean force is zero.
    """
    forces = normal_forces(ds, k, offsets=offsets)
    if mask is not None:
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.shape != forces.shape:
            raise InputError(f"snapshot {k}: the mask must be one boolean per contact ({forces.size}), got "
                             f"{mask.dtype} of shape {mask.shape}", parameter="mask")
        forces = forces[mask]
    if exclude_walls:
        walls = wall_mask(ds, k, offsets=offsets)
        forces = forces[~(walls if mask is None else walls[mask])]
    if forces.size == 0:
        raise InputError(f"snapshot {k} has no contacts to normalize", parameter="snapshot")
    with np.errstate(over="ignore"):
        mean = forces.mean()
    if not np.isfinite(mean) and np.all(np.isfinite(forces)):
        # the sum overflows (forces near the float64 limit): scale first, so f keeps its values
        top = forces.max()
        scaled = forces / top
        return scaled / scaled.mean()
    if not mean > 0:
        raise InputError(f"snapshot {k}: mean normal force is {mean}, cannot normalize", parameter="snapshot")
    return forces / mean


def describe(ds: xr.Dataset, *, offsets: np.ndarray | None = None) -> dict:
    """Summary: snapshots, contacts, force range and mean per snapshot, units, provenance.

    A ``dict`` (JSON-ready; :class:`granstat.notebook.Description`) that Jupyter shows as a table.
    """
    if offsets is None:
        offsets = snapshot_offsets(ds["contact_count"].values)
    rows = []
    for k in range(n_snapshots(ds)):
        forces = normal_forces(ds, k, offsets=offsets)
        row = {
            "snapshot": k,
            "contacts": int(forces.size),
            "min_force": float(forces.min()) if forces.size else float("nan"),
            "max_force": float(forces.max()) if forces.size else float("nan"),
            "mean_force": _mean(forces),
            "zero_forces": int(np.count_nonzero(forces == 0)),
        }
        if "particle_i" in ds:
            row["wall_contacts"] = int(wall_mask(ds, k, offsets=offsets).sum())
        for name in ("applied_load", "timestep"):
            if name in ds:
                value = ds[name].values[k]
                row[name] = value.item()
        rows.append(row)
    try:
        options = json.loads(ds.attrs.get("source_options", "{}"))
    except ValueError:
        options = ds.attrs.get("source_options")
    return Description({
        "snapshots": n_snapshots(ds),
        "contacts": int(ds.sizes.get("contact", 0)),
        "force_units": ds["normal_force"].attrs.get("units"),
        "source": ds.attrs.get("source"),
        "source_options": options,
        "granstat_version": ds.attrs.get("granstat_version"),
        "created": ds.attrs.get("created"),
        "history": ds.attrs.get("history"),
        "per_snapshot": rows,
    })


def _mean(forces: np.ndarray) -> float:
    """The mean of finite forces, also where their sum overflows float64."""
    if not forces.size:
        return float("nan")
    with np.errstate(over="ignore"):
        mean = forces.mean()
    if not np.isfinite(mean) and np.all(np.isfinite(forces)):
        top = forces.max()
        return float(top * (forces / top).mean())
    return float(mean)
