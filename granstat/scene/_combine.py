"""Gather the datasets of a sweep into one canonical contact dataset.

The combined dataset is itself a valid contact dataset
(:func:`granstat.validate`): the snapshots of all members, member after
member, along ``snapshot``, and their contacts along ``contact`` (CF ragged,
``contact_count`` and ``snapshot_index`` recomputed).  Along ``snapshot`` it
carries the coordinates

* ``member`` (string): the member's label, the file stem of ``data/<member>.nc``;
* ``member_snapshot`` (int): the snapshot's index within its member;
* one coordinate per swept option with scalar values (``seed``,
  ``material``, ``particles``, ``path``, ..., and ``case`` for
  ``[[source.case]]`` labels), so ``ds.groupby("seed")`` and
  ``ds.where(ds.material == "steel")`` work.

Contact variables that some members lack are filled (NaN for floats, -5 for
ids); the box (``box_lower``, ``box_upper``, ``box_periodic``) where every
member has one; particle data are kept when every member has the same particles
(``particle_id``), with per-member values broadcast to
``(snapshot, particle)`` where they differ, and otherwise left in the member
files (attribute ``particle_data``).  Arrays stay dask-backed when the
members were opened with chunks, so sweeps larger than memory combine lazily.
"""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Sequence

import numpy as np
import xarray as xr

from granstat._version import __version__
from granstat.dataset import snapshot_offsets, to_jsonable, validate
from granstat.errors import InputError
from granstat.provenance import platform_json

__all__ = ["combine_members", "select", "COORD_ATTRS"]

#: units and long_name of the sweep coordinates granstat knows.
COORD_ATTRS: dict[str, tuple[str, str]] = {
    "member": ("1", "sweep member (label)"),
    "member_snapshot": ("1", "snapshot index within the member"),
    "case": ("1", "scene case label"),
    "seed": ("1", "random seed of the source"),
    "material": ("1", "material preset"),
    "particles": ("1", "number of particles"),
    "friction": ("1", "Coulomb friction coefficient"),
    "youngs_modulus": ("Pa", "Young's modulus of the particles"),
    "restitution": ("1", "coefficient of restitution"),
    "timestep": ("s", "DEM time step"),
    "path": ("1", "input file"),
}


def _coord_attrs(name: str) -> dict:
    units, long_name = COORD_ATTRS.get(name, ("1", f"source option {name}"))
    return {"units": units, "long_name": long_name}


def _fill_value(variable: xr.Variable, name: str):
    if name in ("particle_i", "particle_j"):
        return -5
    if variable.dtype.kind in "iu":
        return -1
    if variable.dtype.kind == "f":
        return np.nan
    return ""


def _concat(pieces: list, sizes: list[int], template: xr.Variable, name: str, dim: str) -> xr.Variable:
    """Concatenate along ``dim``; members without the variable get its fill value."""
    arrays = []
    fill = _fill_value(template, name)
    for piece, size in zip(pieces, sizes):
        if piece is None:
            shape = tuple(size if d == dim else template.sizes[d] for d in template.dims)
            arrays.append(xr.Variable(template.dims, np.full(shape, fill, dtype=template.dtype)))
        else:
            arrays.append(piece.variable if isinstance(piece, xr.DataArray) else piece)
    out = xr.Variable.concat(arrays, dim=dim)
    out.attrs = dict(template.attrs)
    return out


def _coord_values(values: list):
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, str) for v in present):
        return np.array(["" if v is None else v for v in values], dtype=object)
    if present and all(isinstance(v, bool) for v in present):
        return np.array([int(v) if v is not None else -1 for v in values], dtype=np.int64)
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present) and len(present) == len(values):
        return np.array(values, dtype=np.int64)
    return np.array([np.nan if v is None else float(v) for v in values], dtype=np.float64)


def combine_members(
    datasets: Sequence[xr.Dataset],
    labels: Sequence[str],
    coords: Sequence[dict],
    *,
    source: str,
    member_options: dict | None = None,
    scene: str = "",
) -> xr.Dataset:
    """One contact dataset from the members' datasets (see the module docstring)."""
    if not datasets:
        raise ValueError("no datasets to combine")
    n_snapshots = [int(ds.sizes.get("snapshot", 0)) for ds in datasets]
    n_contacts = [int(ds.sizes.get("contact", 0)) for ds in datasets]
    data_vars: dict[str, xr.Variable] = {}

    def gather(dim: str, sizes: list[int], skip: tuple[str, ...]):
        names: list[str] = []
        for ds in datasets:
            for name, var in ds.variables.items():
                if var.dims == (dim,) and name not in skip and name not in names and name not in ds.coords:
                    names.append(name)
        for name in names:
            template = next(ds[name].variable for ds in datasets if name in ds.variables)
            pieces = [ds[name] if name in ds.variables else None for ds in datasets]
            data_vars[name] = _concat(pieces, sizes, template, name, dim)

    gather("contact", n_contacts, ("snapshot_index",))
    gather("snapshot", n_snapshots, ())
    counts = data_vars["contact_count"]
    counts_values = np.asarray(counts.values, dtype=np.int64)
    data_vars["snapshot_index"] = xr.Variable(
        ("contact",),
        np.repeat(np.arange(counts_values.size, dtype=np.int64), counts_values),
        dict(datasets[0]["snapshot_index"].attrs),
    )

    attrs_extra: dict[str, str] = {}
    coord_vars: dict[str, xr.Variable] = {}
    box_names = ("box_lower", "box_upper", "box_periodic")
    if all(all(name in ds.variables for name in box_names) for ds in datasets):  # the box of every snapshot
        for name in box_names:
            data_vars[name] = xr.Variable.concat([ds[name].variable for ds in datasets], dim="snapshot")
            data_vars[name].attrs = dict(datasets[0][name].attrs)
        coord_vars["axis"] = datasets[0]["axis"].variable.copy()
    particle_names = sorted(
        {name for ds in datasets for name, var in ds.variables.items() if "particle" in var.dims and name != "particle_id"}
    )
    if particle_names:
        ids = [ds["particle_id"].values if "particle_id" in ds.variables else None for ds in datasets]
        sizes = {int(ds.sizes.get("particle", -1)) for ds in datasets}
        same = len(sizes) == 1 and (
            all(i is None for i in ids) or all(i is not None and np.array_equal(i, ids[0]) for i in ids)
        ) and all(all(name in ds.variables for name in particle_names) for ds in datasets)
        if same:
            if ids[0] is not None:
                coord_vars["particle_id"] = datasets[0]["particle_id"].variable.copy()
            for name in particle_names:
                variables = [ds[name].variable for ds in datasets]
                per_particle = all(v.dims == ("particle",) for v in variables)
                if per_particle and all(np.array_equal(v.values, variables[0].values) for v in variables[1:]):
                    data_vars[name] = variables[0].copy()
                    continue
                expanded = []
                for v, n in zip(variables, n_snapshots):
                    if v.dims == ("particle",):
                        v = v.set_dims({"snapshot": n, "particle": v.sizes["particle"]})
                    expanded.append(v)
                out = xr.Variable.concat(expanded, dim="snapshot")
                out.attrs = dict(variables[0].attrs)
                data_vars[name] = out
        else:
            attrs_extra["particle_data"] = "in the member datasets data/<member>.nc (members differ in particles)"

    member_of_snapshot = np.repeat(np.array(list(labels), dtype=object), n_snapshots)
    coord_vars["member"] = xr.Variable(("snapshot",), member_of_snapshot, _coord_attrs("member"))
    coord_vars["member_snapshot"] = xr.Variable(
        ("snapshot",), np.concatenate([np.arange(n, dtype=np.int64) for n in n_snapshots]), _coord_attrs("member_snapshot")
    )
    swept = []
    for c in coords:
        for key in c:
            if key not in swept:
                swept.append(key)
    for key in swept:
        values = _coord_values([c.get(key) for c in coords])
        coord_vars[key] = xr.Variable(("snapshot",), np.repeat(values, n_snapshots), _coord_attrs(key))

    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    attrs = {
        "Conventions": "CF-1.10",
        "title": "granstat sweep dataset" if len(datasets) > 1 else "granstat contact dataset",
        "source": source,
        "source_options": json.dumps(to_jsonable({"members": dict(member_options or {})}), sort_keys=True),
        "granstat_version": __version__,
        "platform": platform_json(),
        "created": now,
        "history": f"{now}: combined by granstat {__version__} run of scene {scene!r} from "
        f"{len(datasets)} member dataset(s)",
        "scene": scene,
        "sweep": json.dumps(swept),
        "members": json.dumps(list(labels)),
        **attrs_extra,
    }
    for key in ("material",):  # keep a shared scalar attribute that the plots label with
        values = {ds.attrs.get(key) for ds in datasets}
        if len(values) == 1 and None not in values:
            attrs[key] = values.pop()
    combined = xr.Dataset(data_vars, coords=coord_vars, attrs=attrs)
    return validate(combined)


def select(ds: xr.Dataset, **coords) -> xr.Dataset:
    """The snapshots of a combined dataset whose coordinates match, as a valid contact dataset.

    ``select(ds, material="steel", seed=[1, 2])``.  Contacts follow their
    snapshots (CF ragged layout kept).

    Parameters
    ----------
    ds : xarray.Dataset
        A scene's combined dataset (:func:`open_results`).
    **coords
        A value or a list of values per coordinate (``member``, ``member_snapshot``,
        ``seed``, ...).

    Returns
    -------
    xarray.Dataset
    """
    keep = np.ones(int(ds.sizes.get("snapshot", 0)), dtype=bool)
    for name, wanted in coords.items():
        if name not in ds.variables or ds[name].dims != ("snapshot",):
            along = [n for n, v in ds.variables.items() if v.dims == ("snapshot",) and n in ds.coords]
            raise InputError(f"no coordinate {name!r} along snapshot; there are: {', '.join(along)}", parameter=name)
        values = wanted if isinstance(wanted, (list, tuple, set)) else [wanted]
        keep &= np.isin(ds[name].values, list(values))
    snapshots = np.flatnonzero(keep)
    offsets = snapshot_offsets(ds["contact_count"].values)
    contacts = np.concatenate([np.arange(offsets[k], offsets[k + 1]) for k in snapshots]) if snapshots.size else \
        np.zeros(0, dtype=np.int64)
    out = ds.isel(snapshot=snapshots, contact=contacts)
    counts = out["contact_count"].values.astype(np.int64)
    out["snapshot_index"] = xr.Variable(("contact",), np.repeat(np.arange(counts.size, dtype=np.int64), counts),
                                        dict(ds["snapshot_index"].attrs))
    return out
