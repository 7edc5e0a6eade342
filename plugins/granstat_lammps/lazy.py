"""Lazy (dask) reading of ``dump local`` files larger than memory.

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

import numpy as np
import xarray as xr

from granstat.errors import InputError
from granstat_lammps import columns as _columns
from granstat_lammps.dump import FrameInfo, index_frames, read_frame_at

__all__ = ["open_dask"]


def _read_block(info: FrameInfo, n_cols: int) -> np.ndarray:
    frame = read_frame_at(info)
    if frame.data.shape != (info.count, n_cols):
        raise InputError("the file changed since it was indexed", file=info.file, line=info.line,
                         timestep=info.timestep)
    return frame.data


def open_dask(
    path: str,
    *,
    pair_local=None,
    property_local="patom1 patom2",
    pair_gran_local=None,
    columns=None,
    preset: str | None = None,
    pair_style: str | None = None,
    truncated: str = "raise",
) -> xr.Dataset:
    """A lazy, dask-backed view of a ``dump local`` file or series (see the module docstring)."""
    try:
        import dask
        import dask.array as da
    except ImportError:  # pragma: no cover - dask is an optional dependency
        raise InputError("lazy reading needs dask: pip install dask", parameter="lazy") from None
    if preset is not None:
        if preset not in _columns.PRESETS:
            raise InputError(f"unknown preset {preset!r}; known: {', '.join(_columns.PRESETS)}", parameter="preset")
        recipe = _columns.PRESETS[preset]
        pair_local = pair_local if pair_local is not None else recipe.get("pair_local")
        pair_gran_local = pair_gran_local if pair_gran_local is not None else recipe.get("pair_gran_local")
        pair_style = pair_style if pair_style is not None else recipe.get("pair_style")
        property_local = recipe.get("property_local", property_local)
    pair_style = pair_style or "granular"
    index = index_frames(path, truncated=truncated)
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
        pair_local=_columns.split_keywords(pair_local, "pair_local") if pair_local is not None else None,
        property_local=_columns.split_keywords(property_local, "property_local") if property_local else None,
        pair_gran_local=_columns.split_keywords(pair_gran_local, "pair_gran_local") if pair_gran_local else None,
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
