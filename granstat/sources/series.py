"""A series of snapshots (one file or one frame each) as the canonical dataset, eagerly or lazily.

A reader of an engine's series (a VTK file per output step, a contact CSV
per frame, the frames of a PeGS2 adjacency list) knows how to read one
snapshot: ``read_snapshot(frame)`` returns the mapping
:func:`granstat.dataset.from_snapshots` takes.  :func:`series_dataset`
makes the whole dataset of the frames:

* ``lazy=False``: every snapshot read into memory, stacked;
* ``lazy=True``: the same variables, values and attributes, every
  per-contact variable a dask array with one chunk per snapshot.  Opening
  reads each frame once, keeping only its contact count and its scalars;
  computing a chunk reads that frame again and validates it.  Memory holds a
  few snapshots, not the series (``gs.save`` writes it chunk by chunk).

A reader that plans its frames itself (the ``.fstat`` reader of
MercuryDPM knows each frame's contacts from one scan) builds the same lazy
dataset from the pieces: :func:`snapshot_schema` of each snapshot, the
template ``from_snapshots`` makes of them, :func:`contact_arrays` of a
snapshot read again, and :func:`lazy_dataset`.
"""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from granstat.dataset import WALL_IDS, from_snapshots, validate
from granstat.errors import InputError
from granstat.sources.reading import not_a_file

__all__ = ["series_dataset", "lazy_dataset", "contact_arrays", "snapshot_schema", "template_contact_names",
           "file_token", "expand_pattern", "step_of", "existing_files", "pair_by_step"]

_NUMBER = re.compile(r"(\d+)(?!.*\d)")


def _schema_only(value):
    """A per-contact array made empty (its dtype kept); a scalar as it is."""
    if isinstance(value, tuple):
        values, attrs = value
        return (np.empty(0, dtype=np.asarray(values).dtype), attrs) if np.ndim(values) == 1 else value
    return np.empty(0, dtype=np.asarray(value).dtype) if np.ndim(value) == 1 else value


_BOX = ("box_lower", "box_upper", "box_periodic")


def snapshot_schema(snapshot: Mapping[str, Any]) -> dict[str, Any]:
    """A snapshot's scalars and box as they are, its per-contact arrays made empty (dtypes kept): what a lazy
    reader keeps of each snapshot at opening, to build the dataset's template with ``from_snapshots``."""
    return {name: value if name in _BOX else _schema_only(value) for name, value in snapshot.items()}


def contact_arrays(snapshot: Mapping[str, Any], template: xr.Dataset, *, source: str,
                   file: str | None = None) -> dict[str, np.ndarray]:
    """One snapshot validated (:func:`granstat.validate`, its refusals naming ``file``) and its per-contact arrays in
    ``template``'s dtypes.

    A variable of the template that this snapshot lacks is filled: ids with
    -5 ("other"), the rest with NaN.  What a dask chunk of :func:`lazy_dataset` computes.
    """
    one = validate(from_snapshots([snapshot], source=source, check=False), file=file)
    count = one.sizes.get("contact", 0)
    out = {}
    for name in template_contact_names(template):
        kind = template[name].dtype
        if name in one.variables:
            out[name] = one[name].values.astype(kind, copy=False)
        elif name in ("particle_i", "particle_j"):
            out[name] = np.full(count, WALL_IDS["other"], dtype=np.int64)
        else:
            out[name] = np.full(count, np.nan, dtype=kind)
    return out


def template_contact_names(template: xr.Dataset) -> list[str]:
    """The per-contact variables of a dataset (``snapshot_index`` apart: it follows from the counts)."""
    return [n for n, v in template.variables.items() if v.dims == ("contact",) and n != "snapshot_index"]


def lazy_dataset(template: xr.Dataset, counts: Sequence[int], snapshot_arrays: Callable[[int], Mapping[str, Any]],
                 *, key: str, lazy_positions: bool = False) -> xr.Dataset:
    """``template`` with its per-contact variables (and positions per snapshot) made dask arrays, one chunk a snapshot.

    Parameters
    ----------
    template : xarray.Dataset
        The dataset of the snapshots' schemas (:func:`snapshot_schema`): its
        scalars, box, particles and attributes are kept; its per-contact
        variables give the names and dtypes; with ``lazy_positions``, its
        ``x``/``y``/``z`` of dims ``(snapshot, particle)`` (zeros of that
        shape, a broadcast) become lazy too.
    counts : sequence of int
        The contacts of each snapshot.
    snapshot_arrays : callable
        ``k -> {name: array}``: the per-contact arrays of snapshot ``k``
        (:func:`contact_arrays`), and with ``lazy_positions`` its positions
        ``x``/``y``/``z`` (one value per particle).
    key : str
        Unique name of the input for dask's keys (a token of the files and options).
    lazy_positions : bool
        Read the positions of each snapshot with its contacts (default: the template's, as they are).
    """
    import dask
    import dask.array as da

    contact_names = template_contact_names(template)
    delayed = [dask.delayed(snapshot_arrays, pure=False)(k, dask_key_name=f"{key}-{k}") for k in range(len(counts))]
    variables = {}
    for name, variable in template.variables.items():
        if name in contact_names:
            kind = variable.dtype
            parts = [da.from_delayed(d[name], shape=(n,), dtype=kind) for d, n in zip(delayed, counts)]
            data = da.concatenate(parts) if len(parts) > 1 else parts[0]
        elif name == "snapshot_index":
            parts = [da.full(n, k, dtype=np.int64) for k, n in enumerate(counts)]
            data = da.concatenate(parts) if len(parts) > 1 else parts[0]
        elif name == "contact_count":
            data = np.asarray(counts, dtype=np.int64)
        elif lazy_positions and name in ("x", "y", "z") and variable.dims == ("snapshot", "particle"):
            n = variable.shape[1]
            parts = [da.from_delayed(d[name], shape=(n,), dtype=np.float64)[None, :] for d in delayed]
            data = da.concatenate(parts, axis=0) if len(parts) > 1 else parts[0]
        else:
            data = variable.data
        variables[name] = xr.Variable(variable.dims, data, variable.attrs)
    coords = {name: variables.pop(name) for name in template.coords}
    return xr.Dataset(variables, coords=coords, attrs=template.attrs)


def series_dataset(frames: Sequence[Any], read_snapshot: Callable[[Any], Mapping[str, Any]], *, source: str,
                   source_options: Mapping[str, Any] | None = None, particles: Mapping[str, Any] | None = None,
                   attrs: Mapping[str, Any] | None = None, lazy: bool = False,
                   token: Any = None) -> xr.Dataset:
    """The canonical dataset of ``frames``, each read by ``read_snapshot`` (see the module docstring).

    Parameters
    ----------
    frames : sequence
        What ``read_snapshot`` takes, one per snapshot (a path, a frame number...).  A path, or a tuple whose
        first item is one (``(contacts file, particle file)``), is the file a lazily computed snapshot's refusal
        names.
    read_snapshot : callable
        ``frame -> mapping`` of one snapshot's arrays and scalars (from_snapshots' input).
    source, source_options, particles, attrs
        As for :func:`granstat.dataset.from_snapshots`.
    lazy : bool
        Dask-backed per-contact variables, one chunk per snapshot.
    token : object, optional
        What identifies the input for dask's keys (e.g. the paths and their
        modification times); default the frames' repr.

    Returns
    -------
    xarray.Dataset
        Not yet validated when eager (the caller's :meth:`ForceSource.read` does it).
    """
    if not frames:
        raise InputError("no snapshots to read", parameter="path")
    if not lazy:
        return from_snapshots([read_snapshot(frame) for frame in frames], particles=particles, source=source,
                              source_options=source_options, attrs=attrs, check=False)
    import dask

    counts, schemas = [], []
    for frame in frames:
        snapshot = read_snapshot(frame)
        counts.append(int(np.asarray(snapshot["normal_force"]).size))
        schemas.append(snapshot_schema(snapshot))
        del snapshot  # one snapshot at a time
    template = from_snapshots(schemas, particles=particles, source=source, source_options=source_options,
                              attrs=attrs, check=False)

    def snapshot_arrays(k):
        snapshot = read_snapshot(frames[k])
        count = int(np.asarray(snapshot["normal_force"]).size)
        if count != counts[k]:
            raise InputError(f"the input changed since it was opened: {count} contacts in snapshot {k}, "
                             f"{counts[k]} before", parameter="path")
        return contact_arrays(snapshot, template, source=source, file=_frame_file(frames[k]))

    key = dask.base.tokenize(source, repr(frames) if token is None else token, repr(dict(source_options or {})))
    return lazy_dataset(template, counts, snapshot_arrays, key=f"{source}-snapshot-{key}")


def _frame_file(frame) -> str | None:
    """The file a frame's refusal names: the frame itself where it is a path, else the first item of a tuple
    (``(contacts file, particle file)``, or PeGS2's ``(file, frame number, ...)``) where that is one."""
    if isinstance(frame, (str, os.PathLike)):
        return os.fspath(frame)
    if isinstance(frame, tuple) and frame and isinstance(frame[0], (str, os.PathLike)):
        return os.fspath(frame[0])
    return None


def file_token(paths: Sequence[str]) -> tuple:
    """The paths with their sizes and modification times (a dask token that changes with the files)."""
    out = []
    for path in paths:
        try:
            stat = os.stat(path)
            out.append((path, stat.st_size, stat.st_mtime_ns))
        except OSError:
            out.append((path, None, None))
    return tuple(out)


def step_of(path: str) -> int | None:
    """The last number in a file's name (an output counter or a step), or None."""
    match = _NUMBER.search(os.path.basename(path))
    return int(match.group(1)) if match else None


def expand_pattern(path, *, parameter: str = "path") -> list[str]:
    """``path`` itself, or the files a ``*``/``?`` pattern matches, in the order of the last number in their
    names (``out-2.vtk`` before ``out-10.vtk``), then by name; no match is an InputError."""
    path = os.fspath(path)
    if not glob.has_magic(path):
        return [path]
    files = glob.glob(path)
    if not files:
        raise InputError("no file matches the pattern", file=path, parameter=parameter)
    return sorted(files, key=lambda f: (step_of(f) is None, step_of(f) or 0, f))


def existing_files(value, parameter: str) -> list[str]:
    """The files a file option names (a path or a ``*`` pattern); one that does not exist is an InputError."""
    if not isinstance(value, (str, os.PathLike)):
        raise InputError(f"{parameter} must be a file's path (or a '*' pattern), got {value!r}", parameter=parameter)
    files = expand_pattern(os.fspath(value), parameter=parameter)
    for path in files:
        problem = not_a_file(path)
        if problem is not None:
            raise InputError(problem, file=path, parameter=parameter)
    return files


def pair_by_step(files: Sequence[str], companions: Sequence[str], *, parameter: str,
                 what: str = "contact files") -> list[tuple[str, str]]:
    """Each file of a series with its companion (the particle file of the same frame), checked.

    One companion is every file's (the particles do not move).  Otherwise
    there must be one per file, and where the names of both carry step numbers
    (:func:`step_of`; :func:`expand_pattern` sorts both by them) each pair must
    have the same: ``contact_0002.csv`` with ``spheres_0003.csv`` would give
    one frame's contacts the positions of another, so it is refused, naming
    both files.  Names without numbers pair in their order.
    """
    files, companions = list(files), list(companions)
    if len(companions) == 1:
        return [(f, companions[0]) for f in files]
    if len(companions) != len(files):
        raise InputError(f"{len(companions)} {parameter} files for {len(files)} {what}", parameter=parameter)
    steps = [step_of(f) for f in files]
    their = [step_of(c) for c in companions]
    if None not in steps and None not in their:
        for file, companion, step, other in zip(files, companions, steps, their):
            if step != other:
                missing = sorted(set(steps) - set(their))
                raise InputError(f"is step {other}, paired with {os.path.basename(file)} of step {step}: the "
                                 f"files given as {parameter}= must be those of the same steps"
                                 + (f" (none of step {missing[0]})" if missing else ""),
                                 file=companion, parameter=parameter)
    return list(zip(files, companions))
