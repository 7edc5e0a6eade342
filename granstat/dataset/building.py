"""Building a canonical contact dataset from per-snapshot arrays (:func:`from_snapshots`), or from whole
ragged columns (:func:`from_ragged`).

A source hands one mapping per snapshot (``normal_force`` and whatever else
it knows); :func:`from_snapshots` stacks the contacts along ``contact`` in
the CF contiguous ragged layout, attaches units and long names from
:mod:`granstat.dataset.schema`, stamps the provenance attributes and, by
default, validates the result.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from granstat._version import __version__
from granstat.dataset.box import box_variables
from granstat.dataset.schema import BOX_AXES, CONTACT_VARIABLES, PARTICLE_VARIABLES, SNAPSHOT_VARIABLES, WALL_IDS
from granstat.dataset.validation import validate
from granstat.errors import InputError

__all__ = ["from_snapshots", "from_ragged", "to_jsonable"]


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
    elif kind == "s":
        array = array.astype(str)
    elif kind == "i":
        array = _as_int64(array, name)
    return array, {"units": units, "long_name": long_name}


def from_snapshots(
    snapshots: Sequence[Mapping[str, Any]],
    *,
    particles: Mapping[str, Any] | None = None,
    source: str,
    source_options: Mapping[str, Any] | None = None,
    attrs: Mapping[str, Any] | None = None,
    check: bool = True,
    copy: bool = True,
) -> xr.Dataset:
    """Build a validated canonical contact dataset from per-snapshot arrays.

    Parameters
    ----------
    snapshots : sequence of mapping
        One mapping per snapshot.  ``normal_force`` (N, 1-D) is required;
        contact arrays (``tangential_force``, ``particle_i``, ``particle_j``,
        ``contact_x/y/z``, ``overlap``, ``force_x/y/z`` (N, on particle_i),
        ``branch_x/y/z`` (m, from particle_i to particle_j or the contact
        point)) must have its length; scalars (``applied_load``, ``timestep``,
        ``time``, ``piston_position``, ``mean_relative_overlap``,
        ``max_relative_overlap``, ``box_volume`` (m^3; pass ``(value, attrs)``
        with units m^2 for the area of a 2D box)) are one value per snapshot.
        The box: ``box_lower``, ``box_upper`` (m, 3 values: x, y, z; NaN
        where unknown) and ``box_periodic`` (3 booleans); a snapshot without
        them has NaN bounds and no periodic axis when another has them.
        Missing ids become -5 ("other"); missing snapshot scalars become NaN
        (floats) or -1 (``timestep``) when another snapshot has them.  Extra
        variables are ``(values, {"units": ..., "long_name": ...})``.
    particles : mapping, optional
        Particle data: ``particle_id`` (ids), ``radius`` (m), ``mass`` (kg),
        and ``x``, ``y``, ``z`` (m) with dims ``(particle,)`` or
        ``(snapshot, particle)``; ``particle_role`` (strings: "grain", or the
        body the particle belongs to, such as "piston") and ``particle_type``
        (the source's own type, whole numbers).
    source : str
        Provenance: the source's name.
    source_options : mapping, optional
        Provenance: the options the source ran with (JSON-able, see
        :func:`to_jsonable`).
    attrs : mapping, optional
        Further global attributes (strings or numbers; anything else is
        stored as JSON).
    check : bool
        Run :func:`~granstat.dataset.validate` on the result (default).
        ``False`` only where the caller validates it right after, as
        :meth:`ForceSource.read` does with what a source's ``_read`` returns
        (one validation, not two).
    copy : bool
        ``False``: the contact arrays of a single snapshot that are already
        contiguous and of the schema's dtype are kept as they are, not copied
        (the dataset may share their memory: for a caller that hands over
        arrays it no longer changes).  Several snapshots are always
        concatenated.

    Returns
    -------
    xarray.Dataset
        The canonical contact dataset (see :mod:`granstat.dataset`).
    """
    snapshots = list(snapshots)
    counts = []
    columns: dict[str, list[np.ndarray]] = {}
    column_attrs: dict[str, dict] = {}
    scalars: dict[str, list[Any]] = {}
    scalar_attrs: dict[str, dict] = {}
    boxes: dict[str, list] = {}
    for k, snap in enumerate(snapshots):
        snap = dict(snap)
        for name in ("box_lower", "box_upper", "box_periodic"):
            if name in snap:
                value = np.asarray(snap.pop(name)).reshape(-1)
                if value.size != 3:
                    raise InputError(f"snapshot {k}: {name!r} needs 3 values (x, y, z), got {value.size}",
                                     parameter=name)
                boxes.setdefault(name, [None] * len(snapshots))[k] = value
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
        if not copy and len(filled) == 1:
            values = np.ascontiguousarray(filled[0])  # the one snapshot's array itself where it is contiguous
        else:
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

    if boxes:
        if "box_lower" not in boxes or "box_upper" not in boxes:
            raise InputError("the box needs both box_lower and box_upper", parameter="box_lower")
        filled = {name: [np.full(3, fill) if part is None else part for part in boxes.get(name, [None] * len(snapshots))]
                  for name, fill in (("box_lower", np.nan), ("box_upper", np.nan), ("box_periodic", 0))}
        periodic = np.stack(filled["box_periodic"])
        if periodic.dtype.kind == "f" and np.any(np.isnan(periodic)):
            raise InputError("box_periodic must be booleans", parameter="box_periodic")
        data_vars.update(box_variables(np.stack(filled["box_lower"]).astype(np.float64),
                                       np.stack(filled["box_upper"]).astype(np.float64), periodic.astype(bool)))
    coords: dict[str, xr.Variable] = {}
    if boxes:
        coords["axis"] = xr.Variable(("axis",), np.asarray(BOX_AXES), {"units": "1", "long_name": "axis of the box"})
    return _assemble(data_vars, counts_arr, len(snapshots), coords, particles=particles, source=source,
                     source_options=source_options, attrs=attrs, check=check)


def from_ragged(
    columns: Mapping[str, Any],
    counts: Sequence[int] | np.ndarray,
    *,
    scalars: Mapping[str, Any] | None = None,
    particles: Mapping[str, Any] | None = None,
    source: str,
    source_options: Mapping[str, Any] | None = None,
    attrs: Mapping[str, Any] | None = None,
    check: bool = True,
) -> xr.Dataset:
    """The dataset :func:`from_snapshots` builds, from whole columns already in the ragged layout.

    For a source that reads every snapshot's contacts in one pass: no
    mapping per snapshot, no copies.  ``columns`` are the contact variables
    (``normal_force`` required; what a snapshot of :func:`from_snapshots`
    holds per contact, extra variables as ``(values, attrs)``), each with
    ``sum(counts)`` values, snapshot after snapshot; ``counts`` the contacts
    of each snapshot; ``scalars`` one value per snapshot each (``timestep``,
    ``applied_load``...; ``box_lower``, ``box_upper``, ``box_periodic``: 3 a
    snapshot, shape ``(snapshots, 3)``).  The
    arrays are kept as they are where their dtype is already the schema's
    (the dataset may share their memory): pass contiguous arrays the caller
    no longer changes.  ``particles``, ``source``, ``source_options``,
    ``attrs`` and ``check`` as for :func:`from_snapshots`.
    """
    counts_arr = np.asarray(counts, dtype=np.int64).reshape(-1)
    n_snapshots = counts_arr.size
    total = int(counts_arr.sum())
    if "normal_force" not in columns:
        raise InputError("the columns have no 'normal_force'", parameter="normal_force")
    data_vars: dict[str, xr.Variable] = {}
    for name, value in columns.items():
        array, var_attrs = _split_value(name, value, CONTACT_VARIABLES)
        array = array.reshape(-1)
        if array.size != total:
            raise InputError(f"{name!r} has {array.size} values but the snapshots have {total} contacts",
                             parameter=name)
        if CONTACT_VARIABLES.get(name, ("f",))[0] == "i" or name in ("particle_i", "particle_j"):
            array = _as_int64(array, name)
        data_vars[name] = xr.Variable(("contact",), array, var_attrs)
    scalars = dict(scalars or {})
    boxes = {name: np.asarray(scalars.pop(name)) for name in ("box_lower", "box_upper", "box_periodic")
             if name in scalars}
    for name, value in scalars.items():
        array, var_attrs = _split_value(name, value, SNAPSHOT_VARIABLES)
        if array.shape != (n_snapshots,):
            raise InputError(f"{name!r} needs one value per snapshot ({n_snapshots}), got shape {array.shape}",
                             parameter=name)
        array = _as_int64(array, name) if name == "timestep" else array.astype(np.float64, copy=False)
        data_vars[name] = xr.Variable(("snapshot",), array, var_attrs)
    coords: dict[str, xr.Variable] = {}
    if boxes:
        if "box_lower" not in boxes or "box_upper" not in boxes:
            raise InputError("the box needs both box_lower and box_upper", parameter="box_lower")
        periodic = boxes.get("box_periodic", np.zeros((n_snapshots, 3)))
        for name, value in (("box_lower", boxes["box_lower"]), ("box_upper", boxes["box_upper"]),
                            ("box_periodic", periodic)):
            if value.shape != (n_snapshots, 3):
                raise InputError(f"{name!r} needs 3 values (x, y, z) per snapshot, got shape {value.shape}",
                                 parameter=name)
        if periodic.dtype.kind == "f" and np.any(np.isnan(periodic)):
            raise InputError("box_periodic must be booleans", parameter="box_periodic")
        data_vars.update(box_variables(boxes["box_lower"].astype(np.float64), boxes["box_upper"].astype(np.float64),
                                       periodic.astype(bool)))
        coords["axis"] = xr.Variable(("axis",), np.asarray(BOX_AXES), {"units": "1", "long_name": "axis of the box"})
    return _assemble(data_vars, counts_arr, n_snapshots, coords, particles=particles, source=source,
                     source_options=source_options, attrs=attrs, check=check)


def _assemble(data_vars: dict, counts_arr: np.ndarray, n_snapshots: int, coords: dict, *, particles, source,
              source_options, attrs, check: bool) -> xr.Dataset:
    """The dataset of the contact and snapshot variables ``data_vars``: counts, index, particles, provenance."""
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
        np.repeat(np.arange(n_snapshots, dtype=np.int64), counts_arr),
        {"units": "1", "long_name": "snapshot of the contact", "instance_dimension": "snapshot"},
    )

    if particles:
        particles = dict(particles)
        ids = particles.pop("particle_id", None)
        n_particles = None
        for name, value in particles.items():
            array, var_attrs = _split_value(name, value, PARTICLE_VARIABLES)
            if array.ndim == 1:
                dims = ("particle",)
            elif array.ndim == 2 and array.shape[0] == n_snapshots:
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
    """The values of a ``(values, attrs)`` pair, or ``value`` itself."""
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


def to_jsonable(value: Any) -> Any:
    """``value`` as plain JSON types, for the ``source_options`` attribute and other JSON records.

    Mappings become dicts with string keys, lists and tuples lists, NumPy
    scalars and arrays Python numbers and lists, paths strings; anything else
    is kept as its ``repr``.
    """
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


