"""Frames read in parallel: worker processes over byte ranges of whole frames, merged in frame order.

``gs.load(path, source="lammps", workers=2)`` (or the default, ``workers=None``:
:func:`default_workers`) reads a ``dump local`` file (or ``*`` series) of plain
text like this:

1. :func:`frame_ranges` cuts the files into ``workers`` byte ranges of about
   equal size, each starting where a frame starts (its ``ITEM: TIMESTEP``
   line, or the ``ITEM: UNITS`` / ``ITEM: TIME`` lines LAMMPS writes before
   it) and ending where the next range starts; only the few bytes around each
   cut are looked at, nothing is scanned in full;
2. each range is read by one process (the calling process takes the first,
   ``workers - 1`` forked worker processes the others): the frames of the
   range parsed (:func:`granstat_lammps.dump.iter_frames_between`, one numba
   kernel each, no threads) and turned into snapshots exactly as the serial
   reader does (:func:`granstat_lammps.reader.walk_frames`,
   :func:`granstat_lammps.contacts.contact_snapshot`);
3. the snapshots are joined in frame order, what each range counted
   (:class:`~granstat_lammps.contacts.ReadState`) is added up, and the dataset
   is built once (:func:`granstat_lammps.reader.build_dataset`).

The result is the serial read's, value for value (the same kernels, on the
same rows, in the same order).  Where a range is not read cleanly (an
:class:`~granstat.InputError`, a warning, a truncated last frame), or the
ranges disagree (timesteps not increasing across a cut, an atom of two
types), the file is read again serially and the serial reader raises or
warns: the error is the serial read's, with its file, line, column and
timestep, the first one in the file.

Read serially, whatever ``workers`` says: a compressed file (``.gz``,
``.zst``: no seeking into the stream), a read with an atom file (``atoms=``:
the atom frames are joined to the contact frames in one walk), and the lazy
read (``chunks="snapshot"``: its opening keeps only counts, and dask reads the
chunks side by side when they are computed).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import gc
import mmap
import multiprocessing
import os
import sys
import tempfile
import warnings

import numpy as np
import xarray as xr

from granstat.errors import InputError
from granstat_lammps.contacts import ReadState, contact_snapshot
from granstat_lammps.dump import iter_frames_between
from granstat_lammps.options import ReaderConfig
from granstat_lammps.reader import build_dataset, read_eager, walk_frames
from granstat_lammps.stream import expand_series

__all__ = ["PARALLEL_BYTES", "MAX_DEFAULT_WORKERS", "default_workers", "check_workers", "frame_ranges",
           "parallel_possible", "read_parallel"]

#: Bytes of text per worker below which the default reads serially: a worker process costs a fork and the
#: transfer of its snapshots (some 10-30 ms), about what 32 MB of rows take to read on one core.
PARALLEL_BYTES = 32 * 1024 * 1024
#: The most workers the default (``workers=None``) starts.
MAX_DEFAULT_WORKERS = 8
_COMPRESSED = (".gz", ".zst", ".zstd")
#: The first item lines a frame may start with (LAMMPS writes UNITS, then TIME, then TIMESTEP).
_LEADING_ITEMS = (b"ITEM: UNITS", b"ITEM: TIME")
_TIMESTEP = b"\nITEM: TIMESTEP"


def check_workers(workers) -> int | None:
    """``workers`` as given to the source: None (the default) or a whole number >= 1; else an InputError."""
    if workers is None:
        return None
    if isinstance(workers, str) and workers.strip().isdigit():
        workers = int(workers)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be a whole number >= 1 (1: read serially) or None (choose by the file's "
                         f"size and the CPUs), got {workers!r}", parameter="workers")
    return workers


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def parallel_possible(config: ReaderConfig) -> bool:
    """Whether the files can be read in parallel: plain (uncompressed) text and no atom file."""
    if config.atoms is not None:
        return False
    return not any(name.lower().endswith(_COMPRESSED) for name in expand_series(config.path))


def default_workers(config: ReaderConfig) -> int:
    """The workers of ``workers=None``: one per :data:`PARALLEL_BYTES` of text, at most the CPUs this process
    may run on and :data:`MAX_DEFAULT_WORKERS`; 1 (serial) for a file of less than twice that size."""
    if not parallel_possible(config):
        return 1
    total = sum(os.path.getsize(name) for name in expand_series(config.path))
    return max(1, min(_cpus(), MAX_DEFAULT_WORKERS, total // PARALLEL_BYTES))


def _frame_start_at_or_after(buffer, position: int, end: int) -> int:
    """The offset of the first frame starting at or after ``position`` (``end`` if none does)."""
    found = buffer.find(_TIMESTEP, max(position - 1, 0), end)
    if found < 0:
        return end
    start = found + 1
    while True:  # step back over the UNITS / TIME items (two lines each) written before the TIMESTEP
        value_start = buffer.rfind(b"\n", 0, start - 1) + 1 if start > 0 else 0
        item_start = buffer.rfind(b"\n", 0, value_start - 1) + 1 if value_start > 0 else 0
        if value_start == 0 or item_start >= value_start:
            return start
        if not buffer[item_start:value_start].startswith(_LEADING_ITEMS) \
                or buffer[item_start:value_start].startswith(b"ITEM: TIMESTEP"):
            return start
        start = item_start


def frame_ranges(files: list[str], pieces: int) -> list[tuple[str, int, int]]:
    """Cut the files into about ``pieces`` byte ranges ``(file, start, stop)`` of whole frames, in file order.

    A file is cut at ``ITEM: TIMESTEP`` lines (with the ``ITEM: UNITS`` and
    ``ITEM: TIME`` items before them) near the multiples of its share of the
    total size; a file smaller than a share is one range.  Only the bytes
    near each cut are read.
    """
    sizes = [os.path.getsize(name) for name in files]
    share = max(1, sum(sizes) // max(1, pieces))
    ranges = []
    for name, size in zip(files, sizes):
        cuts = max(1, round(size / share))
        if cuts == 1 or size == 0:
            ranges.append((name, 0, size))
            continue
        with open(name, "rb") as handle, mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ) as buffer:
            starts = [0]
            for k in range(1, cuts):
                start = _frame_start_at_or_after(buffer, k * size // cuts, size)
                if starts[-1] < start < size:
                    starts.append(start)
        ranges.extend((name, a, b) for a, b in zip(starts, starts[1:] + [size]))
    return ranges


@dataclasses.dataclass
class _Piece:
    """What one worker read: the snapshots of its ranges (packed), what it counted, its first and last timestep.

    The per-contact arrays of the snapshots travel joined, one array per
    variable (:func:`_pack`): a few large arrays pickle and unpickle in a
    fraction of the time of thousands of small ones.
    """

    snapshots: list | tuple
    state: ReadState
    first_timestep: int | None
    last_timestep: int | None

    def unpacked(self) -> list[dict]:
        return _unpack(self.snapshots) if isinstance(self.snapshots, tuple) else self.snapshots

    def discard(self) -> None:
        """Remove the file of the packed arrays, if :meth:`unpacked` has not."""
        if isinstance(self.snapshots, tuple):
            try:
                os.unlink(self.snapshots[0][0])
            except FileNotFoundError:
                pass


def _pack(snapshots: list[dict]) -> tuple:
    """``(joined, rest)``: the 1-D per-contact arrays of the snapshots joined by variable, and per snapshot the
    other values with, for each joined variable, its length (and its attributes, for a ``(values, attrs)``)."""
    parts: dict[str, list] = {}
    rest = []
    for snap in snapshots:
        count = np.asarray(snap["normal_force"]).size
        kept = {}
        for name, value in snap.items():
            values, attrs = value if isinstance(value, tuple) and len(value) == 2 else (value, None)
            if isinstance(values, np.ndarray) and values.ndim == 1 and values.size == count \
                    and not name.startswith("box_"):
                parts.setdefault(name, []).append(values)
                kept[name] = ("joined", count, attrs)
            else:
                kept[name] = ("value", value, None)
        rest.append(kept)
    return _to_file({name: np.concatenate(arrays) for name, arrays in parts.items()}), rest


def _to_file(joined: dict[str, np.ndarray]) -> tuple:
    """The joined arrays written to one temporary file (in memory, /dev/shm, where there is one): a worker
    hands its snapshots' arrays over so, one copy each way, not through the pool's pipe (pickled in pieces
    of 64 kB: about three times the time).  Returns ``(path, [(name, dtype, size), ...])``."""
    folder = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None
    handle, path = tempfile.mkstemp(prefix="granstat-lammps-", suffix=".bin", dir=folder)
    layout = []
    try:
        with os.fdopen(handle, "wb") as out:
            for name, values in joined.items():
                out.write(memoryview(np.ascontiguousarray(values)).cast("B"))
                layout.append((name, values.dtype.str, values.size))
    except BaseException:
        os.unlink(path)
        raise
    return path, layout


def _from_file(path: str, layout: list) -> dict[str, np.ndarray]:
    """The arrays :func:`_to_file` wrote, read back (new arrays) and the file removed."""
    joined = {}
    try:
        with open(path, "rb") as handle:
            for name, dtype, size in layout:
                values = np.empty(size, dtype=np.dtype(dtype))
                handle.readinto(memoryview(values).cast("B"))
                joined[name] = values
    finally:
        os.unlink(path)
    return joined


def _unpack(packed: tuple) -> list[dict]:
    """The snapshots of :func:`_pack` again, their arrays views of the joined ones (the same values)."""
    (path, layout), rest = packed
    joined = _from_file(path, layout)
    offsets = dict.fromkeys(joined, 0)
    snapshots = []
    for kept in rest:
        snap = {}
        for name, (how, value, attrs) in kept.items():
            if how == "value":
                snap[name] = value
                continue
            start = offsets[name]
            offsets[name] = start + value
            values = joined[name][start:start + value]
            snap[name] = values if attrs is None else (values, attrs)
        snapshots.append(snap)
    return snapshots


def _read_ranges(config: ReaderConfig, ranges: list[tuple[str, int, int]], pack: bool = True) -> _Piece | None:
    """The snapshots of the ranges, in order (packed for the trip to the calling process: :func:`_pack`); None
    where anything but a clean read happened (the caller then reads serially, which names the problem)."""
    state = ReadState()
    snapshots = []
    first = None

    def frames():
        for name, start, stop in ranges:
            yield from iter_frames_between(name, start, stop, truncated=config.truncated)

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for frame, mapping, atoms, units in walk_frames(config, state, frames()):
                if first is None:
                    first = frame.timestep
                snapshots.append(contact_snapshot(frame, mapping, atoms, units, state, tensile=config.tensile,
                                                  walls=config.walls))
    except InputError:
        return None
    if caught:
        return None
    return _Piece(_pack(snapshots) if pack else snapshots, state, first, state.previous_timestep)


def _merge(pieces: list[_Piece]) -> tuple[list, ReadState] | None:
    """The snapshots in frame order and the summed state; None where the pieces disagree (serial read then)."""
    state = ReadState()
    snapshots = []
    for piece in pieces:
        if piece is None or piece.first_timestep is None:
            return None
        if state.previous_timestep is not None and piece.first_timestep <= state.previous_timestep:
            return None  # timesteps not increasing across a cut: the serial reader names it
        for atom, kind in piece.state.types.items():
            if state.types.setdefault(atom, kind) != kind:
                return None  # an atom of two types in two ranges: the serial reader names it
        state.tensile += piece.state.tensile
        state.zero += piece.state.zero
        state.duplicates += piece.state.duplicates
        state.units_used |= piece.state.units_used
        state.previous_timestep = piece.last_timestep
        snapshots.extend(piece.unpacked())
    return snapshots, state


def _context():
    """``fork`` where it is safe and cheap (Linux: the workers inherit the compiled kernels), else ``spawn``."""
    if sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context("spawn")


def read_parallel(config: ReaderConfig, workers: int, *, source: str, source_options: dict) -> xr.Dataset:
    """The dataset of :func:`granstat_lammps.reader.read_eager`, its frames read by ``workers`` processes.

    See the module docstring; with one range (a small file, one frame) it is
    the serial read.
    """
    ranges = frame_ranges(expand_series(config.path), workers)
    if workers < 2 or len(ranges) < 2:
        return read_eager(config, source=source, source_options=source_options)
    groups = _groups(ranges, workers)
    if len(groups) < 2:
        return read_eager(config, source=source, source_options=source_options)
    pieces: list[_Piece | None] = []
    try:
        with concurrent.futures.ProcessPoolExecutor(max_workers=len(groups) - 1, mp_context=_context()) as pool:
            gc.freeze()  # the forked workers' garbage collector leaves this process's objects alone (no page copies)
            try:
                futures = [pool.submit(_read_ranges, config, group) for group in groups[1:]]
            finally:
                gc.unfreeze()
            pieces.append(_read_ranges(config, groups[0], pack=False))  # this process reads the first range meanwhile
            for future in futures:
                try:
                    pieces.append(future.result())
                except Exception:  # noqa: BLE001 - a worker that died (killed, out of memory): read serially
                    pieces.append(None)
        merged = _merge(pieces)
    finally:
        for piece in pieces:
            if piece is not None:
                piece.discard()
    if merged is None:
        return read_eager(config, source=source, source_options=source_options)
    snapshots, state = merged
    return build_dataset(snapshots, None, config, state, source=source, source_options=source_options)


def _groups(ranges: list[tuple[str, int, int]], workers: int) -> list[list[tuple[str, int, int]]]:
    """The ranges dealt in order to at most ``workers`` readers, about the same number of bytes each: a range
    goes to the reader whose share of the total holds its middle byte."""
    total = max(1, sum(stop - start for _, start, stop in ranges))
    groups: list[list] = [[] for _ in range(workers)]
    done = 0
    for item in ranges:
        size = item[2] - item[1]
        groups[min(workers - 1, int((done + size / 2) * workers / total))].append(item)
        done += size
    return [group for group in groups if group]
