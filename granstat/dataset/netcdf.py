"""netCDF4 files of contact datasets: :func:`save` (atomic), :func:`load_dataset` (eager), :func:`open_dataset` (lazy).

Every netCDF file granstat writes (datasets, fit reports, a scene's tables,
network summaries, chains and fields) goes through :func:`write_netcdf`: one
temporary file renamed over the target (:func:`granstat._output.atomic_output`),
written under :data:`NETCDF_LOCK`.

The names mean what they mean in xarray: :func:`load_dataset` reads the
whole file into memory and closes it; :func:`open_dataset` returns a dataset
backed by the file, whose values are read when they are used.  The round
trip through :func:`save` is lossless (bitwise equal values, identical
attributes): no fill values are declared.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import threading

import xarray as xr

from granstat._output import atomic_output, check_output, input_files
from granstat.dataset.units import to_si
from granstat.dataset.validation import checked_blocks, is_lazy, validate
from granstat.errors import InputError

__all__ = ["NETCDF_LOCK", "save", "write_netcdf", "load_dataset", "open_dataset"]

#: netCDF-C and HDF5 are not thread-safe: every netCDF read and write of granstat in one
#: process (threaded dask workers included) holds this lock.
NETCDF_LOCK = threading.RLock()


def _synchronous_dask():
    """Dask's synchronous scheduler for the ``with`` block (dask is imported only here)."""
    import dask

    return dask.config.set(scheduler="synchronous")


def write_netcdf(path: str | os.PathLike, ds: xr.Dataset, *, groups: dict[str, xr.Dataset] | None = None,
                 encoding: dict | None = None, inputs=(), parameter: str | None = "path", makedirs: bool = False,
                 synchronous: bool = False) -> None:
    """Write ``ds`` (and each of ``groups``, group name -> dataset) to a netCDF4 file, atomically, under the lock.

    The file appears at ``path`` only once complete (a failure leaves the old
    file, if any, unchanged; :func:`granstat._output.atomic_output` with
    ``inputs``, ``parameter`` and ``makedirs``), and every netCDF call holds
    :data:`NETCDF_LOCK`.  ``synchronous``: compute a lazy (dask) dataset on this
    thread, block by block (see :func:`save`).
    """
    with atomic_output(path, inputs=inputs, parameter=parameter, makedirs=makedirs) as tmp:
        with NETCDF_LOCK, _synchronous_dask() if synchronous else contextlib.nullcontext():
            ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
            for group, part in (groups or {}).items():
                part.to_netcdf(tmp, mode="a", group=group, engine="netcdf4", format="NETCDF4")


def save(ds: xr.Dataset, path: str | os.PathLike) -> None:
    """Write ``ds`` to a netCDF4 file, atomically.

    The dataset is validated, written to a temporary file in the target's
    folder and renamed over ``path`` only when complete
    (:func:`granstat._output.atomic_output`), so an interrupted save never
    leaves a half-written file in place, and an output that is one of the
    files the dataset was read from is refused.  A lazy (dask-backed)
    dataset is written chunk by chunk (its values are checked as each chunk
    is computed), so memory holds a few chunks, not the dataset.  No fill
    values are declared, so every stored number (NaN included) reads back
    bitwise equal.

    Parameters
    ----------
    ds : xarray.Dataset
        A canonical contact dataset.
    path : str or os.PathLike
        The netCDF file to write (replaced if it exists).

    Raises
    ------
    granstat.InputError
        An invalid dataset, or an output path that cannot be written or is
        one of the dataset's input files.
    granstat.errors.OutputError
        The disk failed (full, a file-size limit, an I/O error); the old
        file, if any, is unchanged.
    """
    inputs = input_files(ds)
    check_output(path, inputs=inputs, parameter="path")  # before the (possibly long) validation
    validate(ds)
    lazy = any(is_lazy(variable) for variable in ds.variables.values())
    if lazy:
        ds = checked_blocks(ds, os.fspath(path))  # lazy values are checked while they are written, block by block
    encoding = {name: {"_FillValue": None} for name in ds.variables}
    # A lazy dataset is written one block at a time, on this thread: with dask's thread
    # pool a block that fails leaves its siblings running, and one of them reopens the
    # file in mode "a", which netCDF4 takes as "create", after the temporary file was
    # removed.  The writes are serialized by the file lock anyway, and one block at a
    # time bounds the memory.  (compute=False + .compute() would leave the file open
    # on failure: to_netcdf closes it only when it computes itself.)
    write_netcdf(path, ds, encoding=encoding, inputs=inputs, synchronous=lazy)


def _existing(path: str | os.PathLike) -> str:
    """``path`` as a string, or an InputError when there is no such file."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError("no such file", file=path)
    return path


def load_dataset(path: str | os.PathLike) -> xr.Dataset:
    """Read a contact dataset written by :func:`save` into memory, close the file and validate it.

    As :func:`xarray.load_dataset`: the result holds no file open, so it may
    be written back over the same path.

    Parameters
    ----------
    path : str or os.PathLike
        A netCDF4 file written by :func:`save`.

    Returns
    -------
    xarray.Dataset
        The canonical contact dataset, every value in memory and checked.

    Raises
    ------
    granstat.InputError
        No such file, not a netCDF file, or not a valid contact dataset
        (the message names the file and the rule that failed).
    """
    path = _existing(path)
    try:
        with NETCDF_LOCK, xr.open_dataset(path, engine="netcdf4", decode_times=False) as handle:
            ds = handle.load()
    except (OSError, RuntimeError) as error:  # netCDF4 raises RuntimeError for HDF5 errors met reading the values
        raise InputError(f"not a readable netCDF file ({error})", file=path) from None
    for variable in ds.variables.values():
        variable.encoding = {}
    ds.encoding = {}
    ds = to_si(ds, file=path)  # a file in kN or mm: SI numbers, or a refusal of a unit granstat does not know
    validate(ds, file=path)
    return ds


def open_dataset(path: str | os.PathLike, *, chunks: int | str | dict | None = None) -> xr.Dataset:
    """Open a contact dataset written by :func:`save`, backed by the file: values are read when used.

    As :func:`xarray.open_dataset`: only the metadata and ``contact_count``
    are read now.  The structure is validated at once (variables, dims,
    dtypes, attributes, counts); the rules on the values of every contact run
    when the dataset is saved or passed to :func:`validate`.  The dataset
    keeps the file open; :func:`load_dataset` reads everything and closes it.

    Parameters
    ----------
    path : str or os.PathLike
        A netCDF4 file written by :func:`save`.
    chunks : int, str, dict or None
        ``None`` (default): lazily indexed NumPy arrays, loaded on first use.
        Otherwise dask chunks along ``contact`` (``"auto"``, a size, or
        ``{"contact": n}``): needs dask, and a dataset larger than memory can
        then be analysed and saved block by block.

    Returns
    -------
    xarray.Dataset
        The canonical contact dataset, backed by ``path``.

    Raises
    ------
    granstat.InputError
        No such file, not a netCDF file, ``chunks`` without dask, or a
        dataset whose structure is not the canonical one.
    """
    path = _existing(path)
    if chunks is not None:
        if importlib.util.find_spec("dask") is None:
            raise InputError("chunks need dask (pip install granstat[distributed]); or pass chunks=None",
                             parameter="chunks")
    with NETCDF_LOCK:
        try:
            ds = xr.open_dataset(path, engine="netcdf4", decode_times=False, chunks=chunks)
        except OSError as error:
            raise InputError(f"not a readable netCDF file ({error})", file=path) from None
        try:
            ds = to_si(ds, file=path)
            validate(ds, file=path, values=False)
        except InputError:
            ds.close()
            raise
    return ds
