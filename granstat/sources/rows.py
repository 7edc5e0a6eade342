"""The rows of a block of text, parsed by the numba kernels of :mod:`granstat.sources._row_kernels`, their errors
named by file, line and column (what an engine reader of frames of numbers needs: MercuryDPM's).

:func:`block_rows` turns the bytes of a frame's rows into a float64 array of
``(rows, columns)``; a row with too few or too many fields, a field that is
not a number, or a block that ends before its rows do (a file cut short) is an
:class:`~granstat.InputError` naming the file, the line and the column
(1-based), in one line.  :func:`open_bytes` maps a file into memory (no copy:
a file larger than memory is read page by page as the kernels walk it).
"""

from __future__ import annotations

import mmap
import os
import threading

import numba
import numpy as np

from granstat.errors import InputError
from granstat.sources.reading import reading
from granstat.sources import _row_kernels as K

__all__ = ["open_bytes", "block_rows", "line_of", "is_number", "threads_allowed", "chunks_of", "PARALLEL_ROWS",
           "PARALLEL_BYTES", "CHUNK_BYTES"]

#: Blocks of at least this many rows are parsed by numba's threads (in the main thread only: the lazy
#: reader's chunks run in dask's threads, where a second numba thread pool is not safe with every
#: threading layer).  On the shared 2-core VM of docs/benchmarks/mercurydpm.md two threads read a
#: 92 000-row frame 1.5x slower than one, so only very large frames use them.
PARALLEL_ROWS = 200_000
#: A frame's rows of at least this many bytes (~5 800 ``.fstat`` rows, ~7 000 ``.data`` rows) are parsed by
#: numba's threads when the reader knows their end (:func:`granstat.sources._row_kernels.parse_block_parallel`),
#: as the LAMMPS reader parses its frames of 20 000 rows (~2 MB) or more.
PARALLEL_BYTES = 1 << 20
#: Bytes of one task of the threaded parse: many tasks a frame (at most 64), so that a thread slowed by the
#: machine's other work leaves its share to the others (two halves wait for the slower one).
CHUNK_BYTES = 1 << 19


def threads_allowed() -> bool:
    """Whether this thread may launch numba's threaded kernels now (numba having more than one thread).

    Always from the main thread.  From other threads (dask's workers reading
    lazy chunks side by side, a reader's helper thread) only when numba's
    threading layer is already chosen and is one that allows concurrent
    launches (tbb, omp): the ``workqueue`` layer aborts the process when two
    threads launch threaded kernels at once.
    """
    if numba.get_num_threads() < 2:
        return False
    if threading.current_thread() is threading.main_thread():
        return True
    try:
        return numba.threading_layer() in ("tbb", "omp")
    except (ValueError, ImportError):  # no threaded kernel has run yet: do not choose the layer from here
        return False


def chunks_of(nbytes: int) -> int:
    """The tasks of a threaded parse of ``nbytes`` bytes: one per :data:`CHUNK_BYTES`, 2 to 64."""
    return int(min(64, max(2, nbytes // CHUNK_BYTES)))


def open_bytes(path: str) -> np.ndarray:
    """The bytes of ``path`` as a read-only uint8 array (memory-mapped; empty files give an empty array)."""
    with reading(path):
        with open(path, "rb") as handle:
            size = os.fstat(handle.fileno()).st_size
            if size == 0:
                return np.zeros(0, dtype=np.uint8)
            mapped = mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ)
    return np.frombuffer(mapped, dtype=np.uint8)


def is_number(word: str) -> bool:
    """Whether a word of a header line is a number (``float`` accepts it)."""
    try:
        float(word)
    except ValueError:
        return False
    return True


def line_of(buf: np.ndarray, start: int, first_line: int, pos: int) -> int:
    """The line number of byte ``pos``, given that ``start`` begins line ``first_line``."""
    return first_line + int(K.count_newlines(buf, start, pos))


def _block_rows_exact(buf, start, end, n_rows, n_cols, *, file, first_line, what) -> np.ndarray:
    """:func:`block_rows` by Python's ``float`` (the kernel found a number it cannot decide)."""
    values = np.empty((n_rows, n_cols))
    row = 0
    for offset, text in enumerate(bytes(buf[start:end]).decode("utf-8", "replace").split("\n")):
        fields = text.split()
        if not fields:
            continue
        if row == n_rows:
            break
        if len(fields) != n_cols:
            raise InputError(f"a {what} row has {n_cols} fields, this one has {len(fields)}", file=file,
                             line=first_line + offset)
        try:
            values[row] = [float(f) for f in fields]
        except ValueError as error:
            raise InputError(f"{str(error).split(': ', 1)[-1]} is not a number ({what} row)", file=file,
                             line=first_line + offset) from None
        row += 1
    if row < n_rows:
        raise InputError(f"the file ends after {row} of the {n_rows} {what} rows (a file cut short?)", file=file)
    return values


def block_rows(buf: np.ndarray, start: int, end: int, n_rows: int, n_cols: int, *, file: str, first_line: int,
               what: str) -> np.ndarray:
    """``n_rows`` rows of ``n_cols`` numbers from ``buf[start:end]``; ``what`` names the rows in errors."""
    if n_rows >= PARALLEL_ROWS and threading.current_thread() is threading.main_thread():
        values, status, row, col, stop = K.parse_rows_parallel(buf, start, end, n_rows, n_cols, os.cpu_count() or 1)
    else:
        values, status, row, col, stop = K.parse_rows(buf, start, end, n_rows, n_cols)
    if status == K.OK:
        return values
    if status == K.UNDECIDED:  # a number of more than 18 digits at a rounding boundary: Python's exact float
        return _block_rows_exact(buf, start, end, n_rows, n_cols, file=file, first_line=first_line, what=what)
    line = line_of(buf, start, first_line, min(stop, end))
    if status == K.TOO_FEW_ROWS:
        raise InputError(f"the file ends after {row} of the {n_rows} {what} rows (a file cut short?)", file=file,
                         line=line)
    if status == K.BAD_NUMBER:
        begin = stop
        while begin > start and buf[begin - 1] > 32:
            begin -= 1
        finish = stop
        while finish < end and buf[finish] > 32:
            finish += 1
        token = bytes(buf[begin:finish]).decode("utf-8", "replace")
        raise InputError(f"{token!r} is not a number ({what} row)", file=file, line=line, column=col + 1)
    if status == K.TOO_FEW:
        cut = " (the last line of the file: a file cut short?)" if stop >= end and end == buf.size else ""
        raise InputError(f"the row ends after {col} fields; a {what} row has {n_cols}{cut}", file=file, line=line,
                         column=col + 1)
    raise InputError(f"a {what} row has {n_cols} fields, this one has more", file=file, line=line,
                     column=n_cols + 1)
