"""Frames read in parallel: reader threads over byte ranges of whole frames, merged in frame order.

``gs.load(path, source="lammps", workers=2)`` (or the default, ``workers=None``:
:func:`default_workers`) reads a ``dump local`` file (or ``*`` series) of plain
text like this:

1. :func:`frame_ranges` cuts the files into ``workers`` byte ranges of about
   equal size, each starting where a frame starts (its ``ITEM: TIMESTEP``
   line, or the ``ITEM: UNITS`` / ``ITEM: TIME`` lines LAMMPS writes before
   it) and ending where the next range starts; only the bytes around each
   cut are looked at, nothing is scanned in full;
2. each range is read by one thread (the calling thread takes the first):
   its frames parsed (:func:`granstat_lammps.dump.iter_frames_between`, the
   serial row kernel, which releases the GIL) and read exactly as the serial
   reader does (:func:`granstat_lammps.reader.read_frames`: whole-file
   columns, by a kernel that releases the GIL too, or snapshots);
3. the frames are joined in frame order (the ranges write their contacts
   into one set of whole-file columns, each from a start of its own, and
   each range's block is moved down in place to the end of the one before:
   :class:`~granstat_lammps.columnar.SharedColumns`; or every range's
   snapshots), what each range
   counted (:class:`~granstat_lammps.contacts.ReadState`) is added up, and
   the dataset is built once (:func:`granstat_lammps.reader.build_columns_dataset`
   or :func:`~granstat_lammps.reader.build_dataset`).

Threads, not processes: the row kernel (about half of the reading) runs
without the GIL, and the snapshots need no trip between processes.  Worker
processes were tried (a fork per read, the snapshots handed back through a
file in /dev/shm): they cost 44 % more CPU time than the serial read on the
benchmark's file, threads 6 % (``docs/benchmarks/lammps.md``).  The Python
part of the reading (the headers, the frames declined by the columns, the
dataset) holds the GIL, so threads beyond two gain little: the default starts
at most :data:`MAX_DEFAULT_WORKERS`.

The result is the serial read's, value for value (the same kernels, on the
same rows, in the same order).  Where a range is not read cleanly (an
:class:`~granstat.InputError`, a warning, a truncated last frame), or the
ranges disagree (timesteps not increasing across a cut, an atom of two
types), the file is read again serially and the serial reader raises or
warns: the error is the serial read's, with its file, line, column and
timestep, the first one in the file.

Read serially, whatever ``workers`` says: a read called from a thread other
than the main one (the warnings of the ranges are caught process-wide), a
compressed file (``.gz``, ``.zst``: no seeking into the stream), a read with
an atom file (``atoms=``:
the atom frames are joined to the contact frames in one walk), and the lazy
read (``chunks="snapshot"``: its opening keeps only counts, and dask reads the
chunks side by side when they are computed).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import mmap
import os
import threading
import warnings

import xarray as xr

from granstat.errors import InputError
from granstat_lammps.columnar import ContactColumns, SharedColumns
from granstat_lammps.contacts import ReadState
from granstat_lammps.dump import iter_frames_between
from granstat_lammps.options import ReaderConfig
from granstat_lammps.reader import build_columns_dataset, build_dataset, read_eager, read_frames
from granstat_lammps.stream import expand_series

__all__ = ["PARALLEL_BYTES", "MAX_DEFAULT_WORKERS", "default_workers", "check_workers", "frame_ranges",
           "parallel_possible", "read_parallel"]

#: Bytes of text per reader thread below which the default reads serially: a conservative choice (the threads
#: cost some 6 % more CPU time than a serial read, and gain nothing on a busy machine), not tuned on an idle one.
PARALLEL_BYTES = 32 * 1024 * 1024
#: The most reader threads the default (``workers=None``) starts (the Python half of a read holds the GIL).
MAX_DEFAULT_WORKERS = 2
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
    """What one reader thread read: its frames (whole-file columns, or snapshots), what it counted, its first
    and last timestep."""

    columns: ContactColumns | None
    snapshots: list
    state: ReadState
    first_timestep: int | None
    last_timestep: int | None


def _read_ranges(config: ReaderConfig, ranges: list[tuple[str, int, int]],
                 shared: tuple[SharedColumns, int] | None = None) -> _Piece | None:
    """The frames of the ranges, in order (:func:`granstat_lammps.reader.read_frames`); None at an InputError
    (the caller then reads serially, which names it).

    With ``shared`` (the whole-file columns of all the readers and this
    reader's slot in them, :class:`~granstat_lammps.columnar.SharedColumns`)
    the contacts go there, from the slot's start; otherwise (or where they
    outgrow the slot) into columns of the reader's own, which expect the rows
    of the whole reading (a guess from their rows per byte), so that the first
    range's take the others' without growing.  The pages the columns do not
    fill are never touched.
    """
    total_bytes = sum(os.path.getsize(name) for name in expand_series(config.path))
    state = ReadState()
    first = []

    def frames():
        for name, start, stop in ranges:
            for frame in iter_frames_between(name, start, stop, truncated=config.truncated):
                if not first:
                    first.append(frame.timestep)
                yield frame

    try:
        columns, snapshots, _atoms = read_frames(config, state, frames(), total_bytes=total_bytes,
                                                 start=ranges[0][1], shared=shared)
    except InputError:
        return None
    return _Piece(columns, snapshots, state, first[0] if first else None, state.previous_timestep)


def _merge(pieces: list[_Piece]) -> tuple[ContactColumns | None, list, ReadState] | None:
    """The frames in order (the columns of all, or the snapshots of all) and the summed state; None where the
    pieces disagree (serial read then)."""
    state = ReadState()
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
    columns = pieces[0].columns
    if columns is not None and all(p.columns is not None and p.columns.mapping == columns.mapping
                                   and p.columns.kind == columns.kind for p in pieces[1:]):
        for piece in pieces[1:]:
            columns.extend(piece.columns)
        return columns, [], state
    snapshots = []
    for piece in pieces:
        snapshots.extend(piece.columns.snapshots() if piece.columns is not None else piece.snapshots)
    return None, snapshots, state


def read_parallel(config: ReaderConfig, workers: int, *, source: str, source_options: dict) -> xr.Dataset:
    """The dataset of :func:`granstat_lammps.reader.read_eager`, its frames read by ``workers`` threads.

    See the module docstring; with one range (a small file, one frame) it is
    the serial read.
    """
    if threading.current_thread() is not threading.main_thread():
        # catch_warnings (how a range's warning is seen) is process-wide: not from threads of the caller's own
        return read_eager(config, source=source, source_options=source_options)
    ranges = frame_ranges(expand_series(config.path), workers)
    groups = _groups(ranges, workers) if workers > 1 else []
    if len(groups) < 2:
        return read_eager(config, source=source, source_options=source_options)
    # the contacts of all the ranges in one set of whole-file columns, each range from its own start
    shared = SharedColumns([sum(stop - start for _, start, stop in group) for group in groups])
    # the warnings of every thread: catch_warnings is process-wide (a reader warning means a serial read again)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with concurrent.futures.ThreadPoolExecutor(max_workers=len(groups) - 1,
                                                   thread_name_prefix="granstat-lammps") as pool:
            futures = [pool.submit(_read_ranges, config, group, (shared, k))
                       for k, group in enumerate(groups[1:], start=1)]
            pieces = [_read_ranges(config, groups[0], (shared, 0))]  # this thread reads the first range meanwhile
            pieces.extend(future.result() for future in futures)
    merged = None if caught else _merge(pieces)
    if merged is None:
        return read_eager(config, source=source, source_options=source_options)
    columns, snapshots, state = merged
    if columns is not None:
        return build_columns_dataset(columns, config, state, source=source, source_options=source_options)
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
