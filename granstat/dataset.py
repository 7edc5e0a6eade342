"""The canonical contact dataset: schema, construction, validation, netCDF I/O.

One :class:`xarray.Dataset` holds every snapshot of a run.  Contacts of all
snapshots are stacked along the dimension ``contact``, ordered by snapshot, in
the CF-1.10 *contiguous ragged array* layout (CF conventions, section 9.3.3):

* ``contact_count(snapshot)`` (attribute ``sample_dimension = "contact"``) is
  the number of contacts of each snapshot, so the contacts of snapshot ``k``
  are ``contact[offset[k]:offset[k] + contact_count[k]]`` with
  ``offset = cumsum(contact_count) - contact_count``;
* ``snapshot_index(contact)`` (attribute ``instance_dimension = "snapshot"``)
  is the redundant inverse map (section 9.3.4) that makes ``groupby`` easy.

Wall ids are negative: -1 bottom, -2 top (piston), -3 left, -4 right,
-5 any other boundary.

Files are written with :func:`save` (netCDF4, atomic: a temporary file in the
same folder, then a rename) and read back with :func:`open_dataset` (exported
as ``granstat.open``); the round trip is lossless (bitwise equal values,
identical attributes).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import tempfile
import threading
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from granstat._version import __version__
from granstat.errors import InputError

__all__ = [
    "WALL_IDS",
    "CONTACT_VARIABLES",
    "CONTACT_VECTORS",
    "SNAPSHOT_VARIABLES",
    "PARTICLE_VARIABLES",
    "from_snapshots",
    "validate",
    "save",
    "open_dataset",
    "snapshot_offsets",
    "NETCDF_LOCK",
]

#: Ids of the boundaries in ``particle_i`` / ``particle_j``.
WALL_IDS: dict[str, int] = {"bottom": -1, "top": -2, "left": -3, "right": -4, "other": -5}

# name -> (dtype kind, units, long_name)
CONTACT_VARIABLES: dict[str, tuple[str, str, str]] = {
    "normal_force": ("f", "N", "normal contact force"),
    "tangential_force": ("f", "N", "tangential contact force"),
    "particle_i": ("i", "1", "id of the first body in contact"),
    "particle_j": ("i", "1", "id of the second body in contact"),
    "contact_x": ("f", "m", "contact point x"),
    "contact_y": ("f", "m", "contact point y"),
    "contact_z": ("f", "m", "contact point z"),
    "overlap": ("f", "m", "normal overlap of the two bodies"),
    "force_x": ("f", "N", "contact force on particle_i, x component"),
    "force_y": ("f", "N", "contact force on particle_i, y component"),
    "force_z": ("f", "N", "contact force on particle_i, z component"),
    "branch_x": ("f", "m", "branch vector from particle_i to particle_j (or the contact point), x"),
    "branch_y": ("f", "m", "branch vector from particle_i to particle_j (or the contact point), y"),
    "branch_z": ("f", "m", "branch vector from particle_i to particle_j (or the contact point), z"),
}
#: The optional per-contact vectors: each comes as its three components or not at all.
CONTACT_VECTORS: dict[str, tuple[str, str, str]] = {
    "force": ("force_x", "force_y", "force_z"),
    "branch": ("branch_x", "branch_y", "branch_z"),
}
SNAPSHOT_VARIABLES: dict[str, tuple[str, str, str]] = {
    "applied_load": ("f", "N", "external load on the piston"),
    "timestep": ("i", "1", "step counter of the source"),
    "time": ("f", "s", "simulated or experimental time"),
    "piston_position": ("f", "m", "height of the piston"),
    "mean_relative_overlap": ("f", "1", "mean overlap over particle diameter"),
    "max_relative_overlap": ("f", "1", "maximum overlap over particle diameter"),
    "box_volume": ("f", "m^3", "volume of the box holding the pack (its area, units m^2, in 2D)"),
}
PARTICLE_VARIABLES: dict[str, tuple[str, str, str]] = {
    "radius": ("f", "m", "particle radius"),
    "mass": ("f", "kg", "particle mass"),
    "x": ("f", "m", "particle position x"),
    "y": ("f", "m", "particle position y"),
    "z": ("f", "m", "particle position z"),
}
#: netCDF-C and HDF5 are not thread-safe: every netCDF read and write of granstat in one
#: process (threaded dask workers included) holds this lock.
NETCDF_LOCK = threading.RLock()

_REQUIRED = ("normal_force", "contact_count", "snapshot_index")
_PROVENANCE = ("source", "source_options", "granstat_version", "created", "history", "Conventions")


def snapshot_offsets(contact_count: np.ndarray) -> np.ndarray:
    """Start index of each snapshot's contacts along ``contact`` (length n+1)."""
    counts = np.asarray(contact_count, dtype=np.int64)
    offsets = np.zeros(counts.size + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return offsets


def _split_value(name: str, value: Any, table: Mapping[str, tuple[str, str, str]]):
    """Return (array, attrs) for a known name or a ``(values, attrs)`` tuple."""
    if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], Mapping):
        values, attrs = value
        attrs = dict(attrs)
        if "units" not in attrs or "long_name" not in attrs:
            raise InputError(
                f"extra variable {name!r} needs 'units' and 'long_name' in its attrs",
                parameter=name,
            )
        return np.asarray(values), attrs
    if name not in table:
        raise InputError(
            f"unknown variable {name!r}; known: {', '.join(table)}; pass extra variables "
            "as (values, {'units': ..., 'long_name': ...})",
            parameter=name,
        )
    kind, units, long_name = table[name]
    array = np.asarray(value)
    if kind == "f":
        array = array.astype(np.float64, copy=False)
    return array, {"units": units, "long_name": long_name}


def from_snapshots(
    snapshots: Sequence[Mapping[str, Any]],
    *,
    particles: Mapping[str, Any] | None = None,
    source: str,
    source_options: Mapping[str, Any] | None = None,
    attrs: Mapping[str, Any] | None = None,
    check: bool = True,
) -> xr.Dataset:
    """Build a validated canonical contact dataset from per-snapshot arrays.

    Parameters
    ----------
    snapshots
        One mapping per snapshot.  ``normal_force`` (N, 1-D) is required;
        contact arrays (``tangential_force``, ``particle_i``, ``particle_j``,
        ``contact_x/y/z``, ``overlap``, ``force_x/y/z`` (N, on particle_i),
        ``branch_x/y/z`` (m, from particle_i to particle_j or the contact
        point)) must have its length; scalars (``applied_load``, ``timestep``,
        ``time``, ``piston_position``, ``mean_relative_overlap``,
        ``max_relative_overlap``, ``box_volume`` (m^3; pass ``(value, attrs)``
        with units m^2 for the area of a 2D box)) are one value per snapshot.  Missing ids become -5 ("other"); missing snapshot scalars
        become NaN (floats) or -1 (``timestep``) when another snapshot has them.
        Extra variables are ``(values, {"units": ..., "long_name": ...})``.
    particles
        Optional particle data: ``particle_id`` (ids), ``radius`` (m),
        ``mass`` (kg), and ``x``, ``y``, ``z`` (m) with dims ``(particle,)`` or
        ``(snapshot, particle)``.
    source, source_options
        Provenance: the source's name and the options it ran with (JSON-able).
    attrs
        Further global attributes (strings or numbers).
    check
        Run :func:`validate` on the result (default).  ``False`` only where
        the caller validates it right after, as :meth:`ForceSource.read`
        does with what a source's ``_read`` returns (one validation, not two).
    """
    snapshots = list(snapshots)
    counts = []
    columns: dict[str, list[np.ndarray]] = {}
    column_attrs: dict[str, dict] = {}
    scalars: dict[str, list[Any]] = {}
    scalar_attrs: dict[str, dict] = {}
    for k, snap in enumerate(snapshots):
        if "normal_force" not in snap:
            raise InputError(f"snapshot {k} has no 'normal_force'", parameter="normal_force")
        normal_force = np.asarray(snap["normal_force"], dtype=np.float64).reshape(-1)
        counts.append(normal_force.size)
        for name, value in snap.items():
            is_contact = name in CONTACT_VARIABLES or (
                name not in SNAPSHOT_VARIABLES and np.ndim(_raw(value)) == 1
            )
            if is_contact:
                array, var_attrs = _split_value(name, value, CONTACT_VARIABLES)
                array = array.reshape(-1)
                if array.size != normal_force.size:
                    raise InputError(
                        f"snapshot {k}: {name!r} has {array.size} values but normal_force has "
                        f"{normal_force.size}",
                        parameter=name,
                    )
                columns.setdefault(name, [None] * len(snapshots))[k] = array
                column_attrs[name] = var_attrs
            else:
                array, var_attrs = _split_value(name, value, SNAPSHOT_VARIABLES)
                if array.ndim != 0:
                    raise InputError(
                        f"snapshot {k}: {name!r} must be one value per snapshot", parameter=name
                    )
                scalars.setdefault(name, [None] * len(snapshots))[k] = array[()]
                scalar_attrs[name] = var_attrs

    counts_arr = np.asarray(counts, dtype=np.int64)
    data_vars: dict[str, xr.Variable] = {}
    for name, parts in columns.items():
        kind = CONTACT_VARIABLES.get(name, ("f",))[0]
        filled = []
        for k, part in enumerate(parts):
            if part is None:
                if name in ("particle_i", "particle_j"):
                    part = np.full(counts[k], WALL_IDS["other"], dtype=np.int64)
                else:
                    part = np.full(counts[k], np.nan)
            filled.append(part)
        values = np.concatenate(filled) if filled else np.zeros(0)
        if kind == "i" or name in ("particle_i", "particle_j"):
            values = _as_int64(values, name)
        data_vars[name] = xr.Variable(("contact",), values, column_attrs[name])
    for name, parts in scalars.items():
        if name == "timestep":
            values = _as_int64(np.asarray([-1 if p is None else p for p in parts]), name)
        else:
            values = np.asarray([np.nan if p is None else p for p in parts], dtype=np.float64)
        data_vars[name] = xr.Variable(("snapshot",), values, scalar_attrs[name])

    if "normal_force" not in data_vars:  # no snapshots at all
        kind, units, long_name = CONTACT_VARIABLES["normal_force"]
        data_vars["normal_force"] = xr.Variable(
            ("contact",), np.zeros(0), {"units": units, "long_name": long_name}
        )
    data_vars["contact_count"] = xr.Variable(
        ("snapshot",),
        counts_arr,
        {"units": "1", "long_name": "number of contacts in the snapshot", "sample_dimension": "contact"},
    )
    data_vars["snapshot_index"] = xr.Variable(
        ("contact",),
        np.repeat(np.arange(len(snapshots), dtype=np.int64), counts_arr),
        {"units": "1", "long_name": "snapshot of the contact", "instance_dimension": "snapshot"},
    )

    coords: dict[str, xr.Variable] = {}
    if particles:
        particles = dict(particles)
        ids = particles.pop("particle_id", None)
        n_particles = None
        for name, value in particles.items():
            array, var_attrs = _split_value(name, value, PARTICLE_VARIABLES)
            if array.ndim == 1:
                dims = ("particle",)
            elif array.ndim == 2 and array.shape[0] == len(snapshots):
                dims = ("snapshot", "particle")
            else:
                raise InputError(
                    f"particle variable {name!r} must be (particle,) or (snapshot, particle); "
                    f"got shape {array.shape}",
                    parameter=name,
                )
            if n_particles is None:
                n_particles = array.shape[-1]
            elif array.shape[-1] != n_particles:
                raise InputError(
                    f"particle variable {name!r} has {array.shape[-1]} particles, others {n_particles}",
                    parameter=name,
                )
            data_vars[name] = xr.Variable(dims, array, var_attrs)
        if ids is not None:
            ids = _as_int64(np.asarray(ids).reshape(-1), "particle_id")
            if n_particles is not None and ids.size != n_particles:
                raise InputError(
                    f"particle_id has {ids.size} ids but particle data has {n_particles}",
                    parameter="particle_id",
                )
            coords["particle_id"] = xr.Variable(
                ("particle",), ids, {"units": "1", "long_name": "particle id"}
            )

    global_attrs = {
        "Conventions": "CF-1.10",
        "title": "granstat contact dataset",
        "source": str(source),
        "source_options": json.dumps(to_jsonable(dict(source_options or {})), sort_keys=True),
        "granstat_version": __version__,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "history": f"{_dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')}: "
        f"created by granstat {__version__} from source {source!r}",
    }
    for key, value in dict(attrs or {}).items():
        global_attrs[key] = _attr_value(key, value)
    ds = xr.Dataset(data_vars, coords=coords, attrs=global_attrs)
    if check:
        validate(ds)
    return ds


def _raw(value):
    if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], Mapping):
        return value[0]
    return value


def _as_int64(values: np.ndarray, name: str) -> np.ndarray:
    values = np.asarray(values)
    if values.dtype.kind in "iu":
        return values.astype(np.int64, copy=False)
    if values.dtype.kind == "f":
        if values.size and (not np.all(np.isfinite(values)) or np.any(values != np.round(values))):
            raise InputError(f"{name!r} must hold whole numbers", parameter=name)
        return values.astype(np.int64)
    if values.size == 0:
        return values.astype(np.int64)
    raise InputError(f"{name!r} must hold integers, got dtype {values.dtype}", parameter=name)


def to_jsonable(value):
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    return repr(value)


def _attr_value(key, value):
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (str, int, float, np.integer, np.floating)):
        return value
    if isinstance(value, (list, tuple, np.ndarray)) and all(
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) for v in value
    ):
        return np.asarray(value)
    return json.dumps(to_jsonable(value), sort_keys=True)


def validate(ds: xr.Dataset, *, file: str | None = None) -> xr.Dataset:
    """Check that ``ds`` is a canonical contact dataset; return it unchanged.

    Rules: the required variables exist with the right dims and integer or
    float dtypes; ``contact_count`` is non-negative, sums to the number of
    contacts and agrees with ``snapshot_index`` (contiguous, ordered);
    ``normal_force`` (and ``tangential_force`` where given) is finite and
    non-negative; the per-contact vectors ``force_x/y/z`` and ``branch_x/y/z``
    come with all three components, along ``contact``, as floats that are
    finite or NaN (unknown), never infinite; ``box_volume`` is > 0 or NaN;
    particle ids are integers, walls negative from -1 to -5, no particle in
    contact with itself; ``radius`` and ``mass`` (where given) are positive
    (NaN where unknown); every variable has ``units`` and ``long_name``; the provenance attributes
    are present.  Raises :class:`InputError` saying which rule failed.
    """

    def fail(message, parameter=None):
        raise InputError(message, file=file, parameter=parameter)

    if not isinstance(ds, xr.Dataset):
        fail(f"expected an xarray.Dataset, got {type(ds).__name__}")
    for name in _REQUIRED:
        if name not in ds.variables:
            fail(f"missing required variable {name!r}", name)
    dims = {
        "normal_force": ("contact",),
        "tangential_force": ("contact",),
        "particle_i": ("contact",),
        "particle_j": ("contact",),
        "snapshot_index": ("contact",),
        "contact_count": ("snapshot",),
    }
    for name, want in dims.items():
        if name in ds.variables and ds[name].dims != want:
            fail(f"{name!r} must have dims {want}, has {ds[name].dims}", name)
    for name in ("particle_i", "particle_j", "contact_count", "snapshot_index"):
        if name in ds.variables and ds[name].dtype.kind not in "iu":
            fail(f"{name!r} must be an integer variable, has dtype {ds[name].dtype}", name)
    for vector, names in CONTACT_VECTORS.items():
        present = [name for name in names if name in ds.variables]
        if present and len(present) != 3:
            fail(f"the {vector} vector needs all of {', '.join(names)}; the dataset has only "
                 f"{', '.join(present)}", present[0])
        for name in present:
            if ds[name].dims != ("contact",):
                fail(f"{name!r} must have dims ('contact',), has {ds[name].dims}", name)
            if ds[name].dtype.kind != "f":
                fail(f"{name!r} must be a float variable, has dtype {ds[name].dtype}", name)
            if not _is_dask(ds[name]):
                _check_vector(ds[name].values, name, file)
    if "box_volume" in ds.variables:
        volume = ds["box_volume"]
        if volume.dims != ("snapshot",):
            fail(f"'box_volume' must have dims ('snapshot',), has {volume.dims}", "box_volume")
        if not _is_dask(volume):
            values = np.asarray(volume.values, dtype=np.float64)
            if np.any(~np.isnan(values) & ~(values > 0)) or np.any(np.isinf(values)):
                fail("'box_volume' must be > 0 and finite (NaN where unknown)", "box_volume")
    for name in ("normal_force", "tangential_force"):
        if name in ds.variables:
            if ds[name].dtype.kind != "f":
                fail(f"{name!r} must be a float variable, has dtype {ds[name].dtype}", name)
            if not _is_dask(ds[name]):  # dask-backed values: checked block by block as they are computed
                _check_forces(ds[name].values, name, file)
    counts = ds["contact_count"].values
    if (counts < 0).any():
        fail("'contact_count' has negative entries", "contact_count")
    n_contacts = ds.sizes.get("contact", 0)
    if int(counts.sum()) != n_contacts:
        fail(f"'contact_count' sums to {int(counts.sum())} but there are {n_contacts} contacts", "contact_count")
    if ds["contact_count"].attrs.get("sample_dimension") != "contact":
        fail("'contact_count' needs attribute sample_dimension = 'contact'", "contact_count")
    if not _is_dask(ds["snapshot_index"]):
        _check_snapshot_index(ds["snapshot_index"].values, snapshot_offsets(counts), 0, file)
    if ("particle_i" in ds.variables) != ("particle_j" in ds.variables):
        fail("'particle_i' and 'particle_j' come together", "particle_i")
    if "particle_i" in ds.variables and not (_is_dask(ds["particle_i"]) or _is_dask(ds["particle_j"])):
        _check_ids(ds["particle_i"].values, ds["particle_j"].values, file)
    for name in ("radius", "mass"):
        if name in ds.variables and ds[name].dtype.kind in "fiu" and not _is_dask(ds[name]):
            values = ds[name].values
            bad = (values <= 0) | np.isinf(values) if values.dtype.kind == "f" else values <= 0  # NaN: unknown
            if bad.any():
                value = values.ravel()[int(np.flatnonzero(bad.ravel())[0])]
                fail(f"{name!r} must be > 0 (NaN where unknown); {int(bad.sum())} value(s) are not (the first: "
                     f"{value!r})", name)
    for name, variable in ds.variables.items():
        for key in ("units", "long_name"):
            if key not in variable.attrs:
                fail(f"variable {name!r} has no {key!r} attribute", name)
    for key in _PROVENANCE:
        if key not in ds.attrs:
            fail(f"missing global attribute {key!r}", key)
    try:
        json.loads(ds.attrs["source_options"])
    except (TypeError, ValueError):
        fail("global attribute 'source_options' must be a JSON string", "source_options")
    return ds


def _is_dask(variable) -> bool:
    """Whether a variable's values are a lazy (dask) array, computed on demand."""
    return variable.chunks is not None


def _check_forces(values: np.ndarray, name: str, file=None, start: int = 0) -> None:
    bad = ~np.isfinite(values)
    if name == "tangential_force":
        bad &= ~np.isnan(values)  # NaN marks "not known" for tangential forces
    if bad.any():
        raise InputError(f"{name!r} has {int(bad.sum())} non-finite values (first at contact "
                         f"{start + int(np.argmax(bad))})", file=file, parameter=name)
    negative = values < 0
    if negative.any():
        raise InputError(f"{name!r} has {int(negative.sum())} negative values (first at contact "
                         f"{start + int(np.argmax(negative))})", file=file, parameter=name)


def _check_vector(values: np.ndarray, name: str, file=None, start: int = 0) -> None:
    """A vector component: finite, or NaN where the source does not know it (never +-inf)."""
    bad = np.isinf(values)
    if bad.any():
        raise InputError(f"{name!r} has {int(bad.sum())} infinite values (first at contact "
                         f"{start + int(np.argmax(bad))}); NaN marks an unknown component",
                         file=file, parameter=name)


def _check_snapshot_index(values: np.ndarray, offsets: np.ndarray, start: int, file=None) -> None:
    expected = np.searchsorted(offsets, np.arange(start, start + values.size), side="right") - 1
    if not np.array_equal(values, expected):
        raise InputError("'snapshot_index' disagrees with 'contact_count' (contacts must be ordered by snapshot)",
                         file=file, parameter="snapshot_index")


def _check_ids(particle_i: np.ndarray, particle_j: np.ndarray, file=None) -> None:
    for name, values in (("particle_i", particle_i), ("particle_j", particle_j)):
        if (values < -5).any():
            raise InputError(f"{name!r} has ids below -5 (walls are -1..-5)", file=file, parameter=name)
    both_walls = (particle_i < 0) & (particle_j < 0)
    if both_walls.any():
        raise InputError(f"{int(both_walls.sum())} contacts are between two walls", file=file, parameter="particle_i")
    itself = particle_i == particle_j
    if itself.any():
        k = int(np.flatnonzero(itself)[0])
        raise InputError(f"{int(itself.sum())} contact(s) of a particle with itself (the first: contact {k}, "
                         f"particle {int(particle_i[k])})", file=file, parameter="particle_j")


def _synchronous_dask():
    import dask

    return dask.config.set(scheduler="synchronous")


def _checked_blocks(ds: xr.Dataset, file=None) -> xr.Dataset:
    """``ds`` with its dask-backed checked variables wrapped: each block runs :func:`validate`'s value
    rules when it is computed (so a lazy dataset is checked while it is written, in one pass)."""
    import dask.array as da

    out = ds.copy()

    def forces(block, name, block_info=None):
        _check_forces(block, name, file, block_info[0]["array-location"][0][0] if block_info else 0)
        return block

    for name in ("normal_force", "tangential_force"):
        if name in ds.variables and _is_dask(ds[name]):
            out[name] = ds[name].copy(data=ds[name].data.map_blocks(forces, name, dtype=ds[name].dtype))
    if _is_dask(ds["snapshot_index"]):
        offsets = snapshot_offsets(ds["contact_count"].values)

        def index(block, block_info=None):
            _check_snapshot_index(block, offsets, block_info[0]["array-location"][0][0] if block_info else 0, file)
            return block

        out["snapshot_index"] = ds["snapshot_index"].copy(
            data=ds["snapshot_index"].data.map_blocks(index, dtype=ds["snapshot_index"].dtype))
    if "particle_i" in ds.variables and (_is_dask(ds["particle_i"]) or _is_dask(ds["particle_j"])):
        def ids(block_i, block_j):
            _check_ids(block_i, block_j, file)
            return block_i

        out["particle_i"] = ds["particle_i"].copy(data=da.map_blocks(
            ids, da.asarray(ds["particle_i"].data), da.asarray(ds["particle_j"].data), dtype=ds["particle_i"].dtype))
    return out


def save(ds: xr.Dataset, path: str | os.PathLike) -> None:
    """Write ``ds`` to a netCDF4 file, atomically.

    The dataset is validated, written to a temporary file in the target's
    folder and renamed over ``path`` only when complete
    (:func:`granstat._output.atomic_output`), so an interrupted save never
    leaves a half-written file in place, and an output that is one of the
    files the dataset was read from is refused.  A lazy (dask-backed)
    dataset is written chunk by chunk (its values are checked as each chunk
    is computed), so memory holds a few chunks, not the dataset.  No fill values are
    declared, so every stored number (NaN included) reads back bitwise equal.
    """
    from granstat._output import atomic_output, check_output, input_files

    inputs = input_files(ds)
    check_output(path, inputs=inputs, parameter="path")  # before the (possibly long) validation
    validate(ds)
    lazy = any(_is_dask(variable) for variable in ds.variables.values())
    if lazy:
        ds = _checked_blocks(ds, os.fspath(path))  # lazy values are checked while they are written, block by block
    encoding = {name: {"_FillValue": None} for name in ds.variables}
    with atomic_output(path, inputs=inputs, parameter="path") as tmp:
        with NETCDF_LOCK:
            # A lazy dataset is written one block at a time, on this thread: with dask's thread
            # pool a block that fails leaves its siblings running, and one of them reopens the
            # file in mode "a", which netCDF4 takes as "create", after the temporary file was
            # removed.  The writes are serialized by the file lock anyway, and one block at a
            # time bounds the memory.  (compute=False + .compute() would leave the file open
            # on failure: to_netcdf closes it only when it computes itself.)
            with _synchronous_dask() if lazy else contextlib.nullcontext():
                ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)


def open_dataset(path: str | os.PathLike) -> xr.Dataset:
    """Read a contact dataset written by :func:`save` (loaded into memory, file closed)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError("no such file", file=path)
    try:
        with NETCDF_LOCK, xr.open_dataset(path, engine="netcdf4", decode_times=False) as handle:
            ds = handle.load()
    except OSError as error:
        raise InputError(f"not a readable netCDF file ({error})", file=path) from None
    for variable in ds.variables.values():
        variable.encoding = {}
    ds.encoding = {}
    validate(ds, file=path)
    return ds
