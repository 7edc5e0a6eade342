"""Validation of the canonical contact dataset: :func:`validate` and its value rules.

The structural rules (variables, dims, dtypes, attributes, counts) need only
the dataset's metadata and ``contact_count``; the value rules (forces finite
and non-negative, ordered snapshot index, wall ids, positive radii and
masses) read every contact.  Each value rule is a function over a NumPy
block, so a lazy (dask-backed) dataset is checked block by block while it is
computed (:func:`checked_blocks`), in the same pass that writes it.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from granstat.dataset.schema import (BOX_AXES, BOX_VARIABLES, CONTACT_VARIABLES, CONTACT_VECTORS, LOWEST_WALL_ID,
                                     PARTICLE_VARIABLES, PROVENANCE_ATTRIBUTES, REQUIRED_VARIABLES, SNAPSHOT_VARIABLES,
                                     snapshot_offsets)
from granstat.errors import InputError

__all__ = [
    "validate",
    "is_lazy",
    "check_forces",
    "check_vector",
    "check_snapshot_index",
    "check_ids",
    "checked_blocks",
]


def validate(ds: xr.Dataset, *, file: str | None = None, values: bool = True) -> xr.Dataset:
    """Check that ``ds`` is a canonical contact dataset; return it unchanged.

    Rules: the required variables exist with the right dims and integer or
    float dtypes; ``contact_count`` is non-negative, sums to the number of
    contacts and agrees with ``snapshot_index`` (contiguous, ordered);
    ``normal_force`` (and ``tangential_force`` where given) is finite and
    non-negative; the per-contact vectors ``force_x/y/z`` and ``branch_x/y/z``
    come with all three components, along ``contact``, as floats that are
    finite or NaN (unknown), never infinite; ``box_volume`` is > 0 or NaN;
    the box (``box_lower``, ``box_upper``, ``box_periodic``, where given)
    comes whole, with dims (snapshot, axis) and ``axis`` = x, y, z, lower <
    upper where both are known, periodic flags 0 or 1 and known bounds along
    every periodic axis; ``particle_role`` (where given) is strings along
    ``particle``; particle ids are integers, walls negative from -1 to -7, no particle in
    contact with itself, no ``particle_id`` listed twice; ``radius`` and ``mass`` (where given) are
    positive (NaN where unknown); every variable has ``units`` and ``long_name``; the
    provenance attributes are present.

    Parameters
    ----------
    ds : xarray.Dataset
        The dataset to check.
    file : str, optional
        The file it was read from, named in the error.
    values : bool
        Also run the value rules on every contact (default).  ``False``
        checks the structure alone (dims, dtypes, attributes, counts), as
        :func:`~granstat.dataset.open_dataset` does for a file whose values
        are read on demand.  The value rules of dask-backed variables are
        always deferred: :func:`checked_blocks` runs them as blocks are
        computed.

    Returns
    -------
    xarray.Dataset
        ``ds`` itself.

    Raises
    ------
    granstat.InputError
        Naming the rule that failed, the variable and the file.
    """

    def deferred(variable) -> bool:
        return not values or is_lazy(variable)

    def fail(message, parameter=None):
        raise InputError(message, file=file, parameter=parameter)

    if not isinstance(ds, xr.Dataset):
        fail(f"expected an xarray.Dataset, got {type(ds).__name__}")
    variables = ds.variables  # Variables, not DataArrays: the same dims, dtypes, values and attributes
    for name in REQUIRED_VARIABLES:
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
        if name in ds.variables and variables[name].dims != want:
            fail(f"{name!r} must have dims {want}, has {variables[name].dims}", name)
    for name in ("particle_i", "particle_j", "contact_count", "snapshot_index"):
        if name in ds.variables and variables[name].dtype.kind not in "iu":
            fail(f"{name!r} must be an integer variable, has dtype {variables[name].dtype}", name)
    for vector, names in CONTACT_VECTORS.items():
        present = [name for name in names if name in ds.variables]
        if present and len(present) != 3:
            fail(f"the {vector} vector needs all of {', '.join(names)}; the dataset has only "
                 f"{', '.join(present)}", present[0])
        for name in present:
            if variables[name].dims != ("contact",):
                fail(f"{name!r} must have dims ('contact',), has {variables[name].dims}", name)
            if variables[name].dtype.kind != "f":
                fail(f"{name!r} must be a float variable, has dtype {variables[name].dtype}", name)
            if not deferred(variables[name]):
                check_vector(variables[name].values, name, file)
    if "box_volume" in ds.variables:
        volume = variables["box_volume"]
        if volume.dims != ("snapshot",):
            fail(f"'box_volume' must have dims ('snapshot',), has {volume.dims}", "box_volume")
        if not deferred(volume):
            data = np.asarray(volume.values, dtype=np.float64)
            if np.any(~np.isnan(data) & ~(data > 0)) or np.any(np.isinf(data)):
                fail("'box_volume' must be > 0 and finite (NaN where unknown)", "box_volume")
    _check_box(ds, fail, deferred)
    _check_schema_variables(ds, fail)
    if "particle_role" in ds.variables:
        role = variables["particle_role"]
        if role.dims != ("particle",) or role.dtype.kind not in "UO":
            fail(f"'particle_role' must be strings along ('particle',), has dims {role.dims} and dtype {role.dtype}",
                 "particle_role")
    for name in ("normal_force", "tangential_force"):
        if name in ds.variables:
            if variables[name].dtype.kind != "f":
                fail(f"{name!r} must be a float variable, has dtype {variables[name].dtype}", name)
            if not deferred(variables[name]):  # dask-backed values: checked block by block as they are computed
                check_forces(variables[name].values, name, file)
    counts = variables["contact_count"].values
    if (counts < 0).any():
        fail("'contact_count' has negative entries", "contact_count")
    n_contacts = ds.sizes.get("contact", 0)
    if int(counts.sum()) != n_contacts:
        fail(f"'contact_count' sums to {int(counts.sum())} but there are {n_contacts} contacts", "contact_count")
    if variables["contact_count"].attrs.get("sample_dimension") != "contact":
        fail("'contact_count' needs attribute sample_dimension = 'contact'", "contact_count")
    if not deferred(variables["snapshot_index"]):
        check_snapshot_index(variables["snapshot_index"].values, snapshot_offsets(counts), 0, file)
    if ("particle_i" in ds.variables) != ("particle_j" in ds.variables):
        fail("'particle_i' and 'particle_j' come together", "particle_i")
    if "particle_i" in ds.variables and not (deferred(variables["particle_i"]) or deferred(variables["particle_j"])):
        check_ids(variables["particle_i"].values, variables["particle_j"].values, file)
    if "particle_id" in ds.variables and not deferred(variables["particle_id"]):
        ids = np.asarray(variables["particle_id"].values).reshape(-1)
        if not (np.diff(ids) > 0).all():  # ids in increasing order, the common case, need no sort
            ordered = np.sort(ids)
            twice = ordered[1:][np.diff(ordered) == 0]
            if twice.size:
                fail(f"'particle_id' lists {twice.size} id(s) twice (the first: {int(twice[0])})", "particle_id")
    for name in ("radius", "mass"):
        if name in ds.variables and variables[name].dtype.kind in "fiu" and not deferred(variables[name]):
            data = variables[name].values
            bad = (data <= 0) | np.isinf(data) if data.dtype.kind == "f" else data <= 0  # NaN: unknown
            if bad.any():
                value = data.ravel()[int(np.flatnonzero(bad.ravel())[0])]
                fail(f"{name!r} must be > 0 (NaN where unknown); {int(bad.sum())} value(s) are not (the first: "
                     f"{value!r})", name)
    for name, variable in ds.variables.items():
        for key in ("units", "long_name"):
            if key not in variable.attrs:
                fail(f"variable {name!r} has no {key!r} attribute", name)
    for key in PROVENANCE_ATTRIBUTES:
        if key not in ds.attrs:
            fail(f"missing global attribute {key!r}", key)
    try:
        json.loads(ds.attrs["source_options"])
    except (TypeError, ValueError):
        fail("global attribute 'source_options' must be a JSON string", "source_options")
    return ds


#: The dims each table of the schema's variables may have (``particle_id``: the coordinate of ``particle``).
_SCHEMA_DIMS = ((CONTACT_VARIABLES, (("contact",),)), (SNAPSHOT_VARIABLES, (("snapshot",),)),
                (PARTICLE_VARIABLES, (("particle",), ("snapshot", "particle"))),
                ({"particle_id": ("i", "1", "particle id")}, (("particle",),)))
#: The dtype kinds (numpy's) a schema kind accepts: a number where a float is declared, an integer where an id.
_SCHEMA_KINDS = {"f": "fiu", "i": "iu", "b": "iub", "s": "UOS"}
_KIND_WORDS = {"f": "numbers", "i": "integers", "b": "integer flags", "s": "strings"}


def _check_schema_variables(ds: xr.Dataset, fail) -> None:
    """The schema's per-contact, per-snapshot and per-particle variables, where present, have its dims and hold its
    kind of values (positions that are strings reached the network's arithmetic before)."""
    variables = ds.variables
    for table, allowed in _SCHEMA_DIMS:
        for name, (kind, _, _) in table.items():
            if name not in variables:
                continue
            variable = variables[name]
            if variable.dims not in allowed:
                fail(f"{name!r} must have dims {' or '.join(map(str, allowed))}, has {variable.dims}", name)
            if variable.dtype.kind not in _SCHEMA_KINDS[kind]:
                fail(f"{name!r} must hold {_KIND_WORDS[kind]}, has dtype {variable.dtype}", name)


def _check_box(ds: xr.Dataset, fail, deferred) -> None:
    present = [name for name in BOX_VARIABLES if name in ds.variables]
    if not present:
        return
    variables = ds.variables
    if len(present) != len(BOX_VARIABLES):
        fail(f"the box needs all of {', '.join(BOX_VARIABLES)}; the dataset has only {', '.join(present)}", present[0])
    for name in BOX_VARIABLES:
        if variables[name].dims != ("snapshot", "axis"):
            fail(f"{name!r} must have dims ('snapshot', 'axis'), has {variables[name].dims}", name)
    if "axis" not in ds.coords or [str(a) for a in variables["axis"].values] != list(BOX_AXES):
        fail("the box needs the coordinate axis = x, y, z", "box_lower")
    if variables["box_periodic"].dtype.kind not in "iub":
        fail(f"'box_periodic' must be an integer flag variable, has dtype {variables['box_periodic'].dtype}",
             "box_periodic")
    if any(deferred(variables[name]) for name in BOX_VARIABLES):
        return
    lower = np.asarray(variables["box_lower"].values, dtype=np.float64)
    upper = np.asarray(variables["box_upper"].values, dtype=np.float64)
    periodic = np.asarray(variables["box_periodic"].values)
    if np.any(np.isinf(lower)) or np.any(np.isinf(upper)):
        fail("the box bounds must be finite (NaN where unknown)", "box_lower")
    both = np.isfinite(lower) & np.isfinite(upper)
    if np.any(both & ~(upper > lower)):
        k, a = np.argwhere(both & ~(upper > lower))[0]
        fail(f"snapshot {k}: the box's upper bound along {BOX_AXES[a]} ({upper[k, a]!r} m) is not above its lower "
             f"bound ({lower[k, a]!r} m)", "box_upper")
    if np.any((periodic != 0) & (periodic != 1)):
        fail("'box_periodic' must be 0 (bounded) or 1 (periodic)", "box_periodic")
    if np.any((periodic == 1) & ~both):
        k, a = np.argwhere((periodic == 1) & ~both)[0]
        fail(f"snapshot {k}: the box is periodic along {BOX_AXES[a]} but its bounds are unknown", "box_periodic")


def is_lazy(variable: xr.Variable | xr.DataArray) -> bool:
    """Whether a variable's values are a lazy (dask) array, computed on demand."""
    data = getattr(variable.variable if isinstance(variable, xr.DataArray) else variable, "_data", None)
    if type(data) is np.ndarray:  # in memory: skips ``chunks``' isinstance on a typing Protocol (0.1 ms a call)
        return False
    return variable.chunks is not None


def check_forces(values: np.ndarray, name: str, file: str | None = None, start: int = 0) -> None:
    """Forces (N) are finite and >= 0; NaN marks an unknown ``tangential_force``.

    ``start`` is the ``contact`` position of ``values[0]`` (a block of a lazy
    variable), named in the error.
    """
    if values.size and values.min() >= 0 and values.max() < np.inf:  # one pass each: no NaN, no inf, none < 0
        return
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


def check_vector(values: np.ndarray, name: str, file: str | None = None, start: int = 0) -> None:
    """A vector component: finite, or NaN where the source does not know it (never +-inf)."""
    with np.errstate(over="ignore", invalid="ignore"):
        total = np.add.reduce(values, axis=None)
    if np.isfinite(total):  # one pass: a NaN or an inf (or a sum beyond the double's range) goes the long way
        return
    bad = np.isinf(values)
    if bad.any():
        raise InputError(f"{name!r} has {int(bad.sum())} infinite values (first at contact "
                         f"{start + int(np.argmax(bad))}); NaN marks an unknown component",
                         file=file, parameter=name)


def check_snapshot_index(values: np.ndarray, offsets: np.ndarray, start: int, file: str | None = None) -> None:
    """``snapshot_index`` of contacts ``start, start + 1, ...`` agrees with the offsets of ``contact_count``."""
    offsets = np.asarray(offsets, dtype=np.int64)
    n = values.size
    if offsets.size and offsets[0] <= start and (offsets.size == 1 or np.all(offsets[1:] >= offsets[:-1])):
        # searchsorted(offsets, c, "right") - 1 without the search: snapshot s for the contacts from
        # offsets[s] to offsets[s + 1] (the offsets clipped to the block), len(offsets) - 1 past the last
        bounds = np.clip(offsets, start, start + n) - start
        expected = np.repeat(np.arange(offsets.size - 1, dtype=np.int64), np.diff(bounds))
        if expected.size < n:
            expected = np.concatenate([expected, np.full(n - expected.size, offsets.size - 1, dtype=np.int64)])
    else:
        expected = np.searchsorted(offsets, np.arange(start, start + n), side="right") - 1
    if not np.array_equal(values, expected):
        raise InputError("'snapshot_index' disagrees with 'contact_count' (contacts must be ordered by snapshot)",
                         file=file, parameter="snapshot_index")


def check_ids(particle_i: np.ndarray, particle_j: np.ndarray, file: str | None = None) -> None:
    """Particle ids: walls -1..-7, never two walls in one contact, no particle in contact with itself."""
    lowest = []
    for name, values in (("particle_i", particle_i), ("particle_j", particle_j)):
        lowest.append(values.min() if values.size else 0)
        if lowest[-1] < LOWEST_WALL_ID:
            raise InputError(f"{name!r} has ids below {LOWEST_WALL_ID} (walls are -1..{LOWEST_WALL_ID})", file=file,
                             parameter=name)
    both_walls = (particle_i < 0) & (particle_j < 0) if max(lowest) < 0 else None  # a side without walls: no pair
    if both_walls is not None and both_walls.any():
        raise InputError(f"{int(both_walls.sum())} contacts are between two walls", file=file, parameter="particle_i")
    itself = particle_i == particle_j
    if itself.any():
        k = int(np.flatnonzero(itself)[0])
        raise InputError(f"{int(itself.sum())} contact(s) of a particle with itself (the first: contact {k}, "
                         f"particle {int(particle_i[k])})", file=file, parameter="particle_j")


def checked_blocks(ds: xr.Dataset, file: str | None = None) -> xr.Dataset:
    """``ds`` with its dask-backed variables wrapped so that each block is checked as it is computed.

    The forces, the snapshot index and the particle ids of a lazy dataset
    run :func:`validate`'s value rules block by block, so the dataset is
    checked while it is written, in one pass over the data.
    """
    import dask.array as da

    out = ds.copy()

    def forces(block, name, block_info=None):
        check_forces(block, name, file, block_info[0]["array-location"][0][0] if block_info else 0)
        return block

    for name in ("normal_force", "tangential_force"):
        if name in ds.variables and is_lazy(ds[name]):
            out[name] = ds[name].copy(data=ds[name].data.map_blocks(forces, name, dtype=ds[name].dtype))
    if is_lazy(ds["snapshot_index"]):
        offsets = snapshot_offsets(ds["contact_count"].values)

        def index(block, block_info=None):
            check_snapshot_index(block, offsets, block_info[0]["array-location"][0][0] if block_info else 0, file)
            return block

        out["snapshot_index"] = ds["snapshot_index"].copy(
            data=ds["snapshot_index"].data.map_blocks(index, dtype=ds["snapshot_index"].dtype))
    if "particle_i" in ds.variables and (is_lazy(ds["particle_i"]) or is_lazy(ds["particle_j"])):
        def ids(block_i, block_j):
            check_ids(block_i, block_j, file)
            return block_i

        out["particle_i"] = ds["particle_i"].copy(data=da.map_blocks(
            ids, da.asarray(ds["particle_i"].data), da.asarray(ds["particle_j"].data), dtype=ds["particle_i"].dtype))
    return out


