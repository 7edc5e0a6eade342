"""Lazy (dask) reading of dump files larger than memory.

Two lazy views:

* :func:`read_lazy` (what ``gs.load(path, source="lammps", ..., chunks="snapshot")``
  returns): the **canonical contact dataset**, the same variables, values,
  dims and attributes as the eager ``gs.load``, but every per-contact
  variable (and the per-snapshot particle positions) is a dask array with
  one chunk per snapshot.  The contact counts of the canonical dataset are
  not in the file headers (zero-force neighbour rows and duplicate pairs are
  dropped, wall contacts from the atom file added), so opening reads the
  files once, one snapshot at a time, and keeps only the counts, the
  per-snapshot scalars and where each frame is (byte offset, line,
  timestep); computing a chunk reads that frame again from its offset
  (:func:`granstat_lammps.dump.read_frame_at`), builds that one snapshot
  exactly as the eager reader does and validates it
  (:func:`granstat.dataset.from_snapshots`).  Broken input is an
  :class:`~granstat.InputError` naming file, line and timestep, at opening
  or, if the file changed since, when the chunk is computed.
  ``gs.save(ds, "pack.nc")`` (and ``granstat convert --option chunks=snapshot``)
  writes such a dataset chunk by chunk: memory holds a few snapshots, not the
  file.  Compressed files work, but each chunk decompresses its file from the
  start up to its frame: use plain files for large lazy reads.

* :func:`open_dask`: the raw rows of a ``dump local`` file as dask arrays
  (no canonical processing), e.g. for a quick histogram of a column.

:func:`open_dask` indexes the file (or ``*`` series) once without parsing its
numbers (:func:`granstat_lammps.dump.index_frames`), then returns an
:class:`xarray.Dataset` whose variables are dask arrays with one chunk per
frame: nothing is parsed until it is computed, and a computation holds one
frame per dask worker thread in memory, never the file.  The columns are
named by the same rules as the ``lammps`` source (:mod:`granstat_lammps.columns`:
``pair_local``, ``property_local``, ``pair_gran_local``, ``columns``, presets),
so ``ds.normal_force`` is the ``force`` column of ``compute pair/local``, etc.

The layout is CF's contiguous ragged array, like the canonical dataset:
``row_count(frame)`` (``sample_dimension = "row"``) and ``timestep(frame)``.
The rows are the file's rows (no wall contacts, no dropping of zero-force
neighbour pairs); derive what you need, e.g.

.. code-block:: python

    ds = open_dask("dump.contacts.*.gz", preset="lammps-granular")
    histogram, edges = dask.array.histogram(ds.normal_force.data, bins=50, range=(0, 0.1))
    histogram.compute()
"""

from __future__ import annotations

import os

import numpy as np
import xarray as xr

from granstat.errors import InputError
from granstat.sources.series import contact_arrays, lazy_dataset, snapshot_schema
from granstat_lammps import columns as _columns
from granstat_lammps.atoms import AtomFrame, check_same_atoms, particle_data
from granstat_lammps.contacts import ReadState, contact_snapshot
from granstat_lammps.dump import Frame, FrameInfo, index_frames, read_frame_at
from granstat_lammps.options import reader_config
from granstat_lammps.reader import build_dataset, walk_frames

__all__ = ["open_dask", "read_lazy"]

#: reader options that shape the canonical dataset only (not the raw rows of :func:`open_dask`)
_CANONICAL_ONLY = ("atoms", "walls", "units", "tensile", "roles")


def _read_block(info: FrameInfo, n_cols: int) -> np.ndarray:
    frame = read_frame_at(info)
    if frame.data.shape != (info.count, n_cols):
        raise InputError("the file changed since it was indexed", file=info.file, line=info.line,
                         timestep=info.timestep)
    return frame.data


def open_dask(path: str, **options) -> xr.Dataset:
    """A lazy, dask-backed view of a ``dump local`` file or series (see the module docstring).

    ``options`` are the column options of the ``lammps`` source, checked by
    :func:`granstat_lammps.options.reader_config` (where their list lives):
    ``pair_local``, ``property_local``, ``pair_gran_local``, ``columns``,
    ``preset``, ``pair_style``, ``truncated`` (a preset fills in only the
    options not given: :func:`granstat_lammps.options.column_recipe`).  The
    raw rows stay in the file's own units and carry no particle data, so
    ``atoms``, ``walls``, ``units`` and ``tensile`` are refused.

    Returns
    -------
    xarray.Dataset
        One variable per mapped field along ``row`` (the file's own units),
        ``row_count(frame)`` and ``timestep(frame)``.
    """
    try:
        import dask
        import dask.array as da
    except ImportError:  # pragma: no cover - dask is an optional dependency
        raise InputError("lazy reading needs dask: pip install dask", parameter="lazy") from None
    for name in _CANONICAL_ONLY:
        if name in options:
            raise InputError(f"open_dask gives the raw rows in the file's own units: {name} does not apply "
                             "(read the canonical dataset with gs.load(..., chunks='snapshot'))", parameter=name)
    config = reader_config(path, **options)
    recipe, columns = config.recipe, config.columns
    pair_style = recipe.pair_style
    index = index_frames(path, truncated=config.truncated)
    if not index:
        raise InputError("no frames in the file", file=path)
    header = index[0].columns
    for info in index[1:]:
        if info.columns != header:
            raise InputError(
                "the frames do not all have the same columns; lazy reading needs one header "
                f"(first: {' '.join(header)}; here: {' '.join(info.columns)})",
                file=info.file, line=info.line, timestep=info.timestep)
    mapping = _columns.resolve_columns(
        header,
        pair_local=recipe.pair_local_words,
        property_local=recipe.property_local_words,
        pair_gran_local=recipe.pair_gran_local_words,
        explicit=columns,
        pair_style=pair_style,
        file=index[0].file,
    )
    n_cols = len(header)
    blocks = [
        da.from_delayed(dask.delayed(_read_block, pure=True)(info, n_cols), shape=(info.count, n_cols),
                        dtype=np.float64)
        for info in index
    ]
    table = da.concatenate(blocks, axis=0) if len(blocks) > 1 else blocks[0]
    data_vars = {}
    for field, position in sorted(mapping.items(), key=lambda item: item[1]):
        data_vars[field] = xr.Variable(
            ("row",), table[:, position],
            {"units": _units(field), "long_name": _columns.FIELDS.get(field, field), "lammps_column": header[position]})
    counts = np.asarray([info.count for info in index], dtype=np.int64)
    data_vars["row_count"] = xr.Variable(("frame",), counts, {"units": "1", "long_name": "rows in the frame",
                                                               "sample_dimension": "row"})
    data_vars["timestep"] = xr.Variable(("frame",), np.asarray([i.timestep for i in index], dtype=np.int64),
                                        {"units": "1", "long_name": "step counter of the source"})
    return xr.Dataset(data_vars, attrs={"source": "lammps", "lazy": 1, "file": str(path),
                                        "lammps_pair_style": pair_style,
                                        "note": "values in the file's own units (si unless the run used others)"})


def _units(field: str) -> str:
    meaning = _columns.FIELDS.get(field, "")
    if "(" in meaning and meaning.endswith(")"):
        return meaning[meaning.rindex("(") + 1:-1]
    return "1"


# --------------------------------------------------------------------- the canonical dataset, lazily
def _info(frame: Frame) -> FrameInfo:
    return FrameInfo(frame.file, frame.offset, frame.line, frame.timestep, frame.data.shape[0], frame.columns,
                     frame.label)


def read_lazy(source) -> xr.Dataset:
    """The canonical dataset of a :class:`~granstat_lammps.source.LammpsSource`, dask-backed (module docstring).

    Parameters
    ----------
    source : LammpsSource
        The source (its ``config``, ``options``, ``name`` and ``path``).

    Returns
    -------
    xarray.Dataset
        The eager dataset's variables and attributes; the per-contact variables
        and the positions are dask arrays of one chunk per snapshot.
    """
    try:
        import dask
    except ImportError:  # pragma: no cover - dask is an optional dependency
        raise InputError("chunks='snapshot' needs dask: pip install dask", parameter="chunks") from None
    config = source.config
    state = ReadState()
    plans = []
    schemas = []
    first_atoms = None
    for frame, mapping, atoms, units in walk_frames(config, state):
        snap = contact_snapshot(frame, mapping, atoms, units, state, tensile=config.tensile, walls=config.walls)
        if atoms is not None:
            if first_atoms is None:
                first_atoms = atoms
            else:
                check_same_atoms(first_atoms, atoms)
        plans.append({"frame": _info(frame), "atoms": _info(atoms.frame) if atoms is not None else None,
                      "mapping": mapping, "units": units, "count": int(np.asarray(snap["normal_force"]).size),
                      "has_xyz": atoms is not None and atoms.xyz is not None})
        schemas.append(snapshot_schema(snap))  # scalars and box kept, the contacts' arrays made empty
        del snap, frame, atoms  # one snapshot at a time
    particles = None
    if first_atoms is not None:
        particles = particle_data([first_atoms], positions=False)
        if first_atoms.xyz is not None:  # zero arrays of the right shape (a broadcast: no memory), made lazy below
            shape = (len(plans), first_atoms.sorted_ids.size)
            particles["x"] = particles["y"] = particles["z"] = np.broadcast_to(np.float64(0.0), shape)
        first_atoms = None
    template = build_dataset(schemas, particles, config, state, source=source.name, source_options=source.options)
    has_applied_load = "applied_load" in template.variables
    wall_info = dict(state.wall_info)

    def snapshot_arrays(k):
        plan = plans[k]
        frame = read_frame_at(plan["frame"])
        atoms = AtomFrame(read_frame_at(plan["atoms"]), plan["units"]) if plan["atoms"] is not None else None
        snap = contact_snapshot(frame, plan["mapping"], atoms, plan["units"], ReadState(wall_info=dict(wall_info)),
                                tensile=config.tensile, walls=config.walls)
        if has_applied_load:
            snap.setdefault("applied_load", 0.0)
        count = int(np.asarray(snap["normal_force"]).size)
        if count != plan["count"]:
            raise InputError(f"the file changed since it was opened: {count} contacts at this timestep, "
                             f"{plan['count']} before", file=frame.file, line=frame.line, timestep=frame.timestep)
        # this snapshot, validated (naming the contact file), in the template's dtypes
        out = contact_arrays(snap, template, source=source.name, file=frame.file)
        if plan["has_xyz"]:
            xyz = atoms.xyz[atoms.order]
            for axis, c in enumerate("xyz"):
                out[c] = xyz[:, axis]
        return out

    token = dask.base.tokenize(source.path, sorted(os.stat(f).st_mtime_ns for f in {p["frame"].file for p in plans}),
                               repr(source.options))
    return lazy_dataset(template, [p["count"] for p in plans], snapshot_arrays, key=f"lammps-snapshot-{token}",
                        lazy_positions=True)
