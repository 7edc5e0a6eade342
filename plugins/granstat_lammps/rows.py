"""The rows of a frame: found, then parsed into one float64 array by the numba kernels.

:func:`read_rows` parses a frame read serially from a file held in memory (a
memory-mapped plain file) in one pass, row after row until ``count`` are;
otherwise (numba's threads, for frames of :data:`PARALLEL_ROWS` rows or more,
or a compressed stream read piece by piece, or a row that does not parse) it
scans for the ``count`` line ends first (eight bytes at a time), then parses
every number of the block, serially or split into byte ranges for the threads;
the rare numbers of more than 18 digits that the converter cannot decide are
parsed again with ``strtod`` (correctly rounded).
A bad row is an :class:`~granstat.InputError` naming file, line, column and
timestep; rows missing at the end of the file raise
:class:`~granstat_lammps.stream.TruncatedInput`.
"""

from __future__ import annotations

import numpy as np

from granstat.errors import InputError
from granstat.sources.rows import threads_allowed
from granstat_lammps import _kernels
from granstat_lammps.stream import ByteStream, TruncatedInput

__all__ = ["PARALLEL_ROWS", "CHUNK_BYTES", "read_rows", "skip_rows"]

#: Frames with at least this many rows are parsed by several numba threads.
PARALLEL_ROWS = 20000
#: Bytes of a frame's block parsed by one task of the threaded kernel (at most 64 tasks a frame).
CHUNK_BYTES = 1 << 19


def read_rows(stream: ByteStream, count: int, n_cols: int, timestep: int, label: str, *,
              threads: bool = True) -> tuple[np.ndarray, bool]:
    """Parse the ``count`` rows of a frame that start at the stream's position.

    Parameters
    ----------
    stream : ByteStream
        Positioned at the first row; left after the last one.
    count, n_cols : int
        Rows (the frame's ``NUMBER OF``) and columns (its header).
    timestep : int
        For the error messages.
    label : str
        The word after ``NUMBER OF`` (ENTRIES, ATOMS, ...), for the messages.
    threads : bool
        Whether a large frame may be parsed by numba's threads (False in the
        reader threads of :mod:`granstat_lammps.parallel`: one serial kernel each).

    Returns
    -------
    ndarray, shape (count, n_cols), float64, Fortran order
        Columns contiguous: the readers take the frame column by column.
    bool
        Whether every value is finite (no ``nan``, ``inf`` or number beyond
        the double's range): the readers skip their finiteness check then.

    Raises
    ------
    InputError
        At the first bad row (wrong number of fields, a value that is not a
        number, an ITEM: line before ``count`` rows).
    TruncatedInput
        When the file ends before ``count`` rows.
    """
    s = stream
    if count == 0:
        return np.empty((0, n_cols), dtype=np.float64, order="F"), True
    parallel = threads and count >= PARALLEL_ROWS and threads_allowed()
    done = None
    if not parallel and s.eof and count * (2 * n_cols - 1) <= s.n - s.pos:
        done = _read_to_count(s, count, n_cols)  # one pass: rows parsed until ``count`` are
    if done is not None:
        out, decided, nonfinite, last, block_start = done
    else:
        out, flags, ends, status, cols, block_start = _read_counted(s, count, n_cols, label, parallel)
        bad = np.flatnonzero(status)
        if bad.size:
            row = int(bad[0])
            start = block_start if row == 0 else int(ends[row - 1]) + 1
            _row_error(s.path, int(status[row]), int(cols[row]), row, s.tail_bytes(start, int(ends[row])),
                       s.line + row, count, n_cols, timestep, label)
        last = int(ends[-1])
        decided = bool((flags & _kernels.DECIDED).all())
        nonfinite = bool((flags & _kernels.NONFINITE).any())
    s.pos = last + 1 if last < s.n else last
    s.line += count
    s.release()
    if not decided:  # a number of 19+ digits the converter left open: strtod
        values = np.fromstring(s.tail_bytes(block_start, s.pos), sep=" ")
        if values.size == count * n_cols:
            out[...] = values.reshape(count, n_cols)
    return out, not nonfinite


def _read_to_count(s: ByteStream, count: int, n_cols: int):
    """Parse rows from the stream's position until ``count`` are, in one serial pass, the file all in memory.

    The rows are not counted first (the line-end scan of :func:`_read_counted`
    costs about a tenth of the reading): each row is parsed up to its newline,
    and the kernel stops after ``count``.  Returns None unless every row parsed
    cleanly (a bad row, an ``ITEM:`` line or the end of the file before
    ``count`` rows): :func:`_read_counted` then reads the frame again and names
    the error exactly as it always has.  Called only where ``count`` rows of
    ``n_cols`` numbers fit in the bytes left (at least ``2 * n_cols - 1`` bytes
    a row), so a header claiming 10^12 rows allocates nothing.  Returns
    ``(out, decided, nonfinite, newline, block_start)``
    (:func:`granstat_lammps._kernels.parse_rows_serial`).
    """
    out = np.empty((count, n_cols), dtype=np.float64, order="F")  # columns contiguous: read by column after
    rows, decided, nonfinite, last = _kernels.parse_rows_serial(s.arr, s.pos, s.n, out)
    if rows < count:
        return None
    return out, decided, nonfinite, int(last), s.pos


def _read_counted(s: ByteStream, count: int, n_cols: int, label: str, parallel: bool):
    """Find the ``count`` line ends of the rows first (eight bytes at a time), then parse the block.

    Returns ``(out, flags, ends, status, cols, block_start)``; raises
    :class:`TruncatedInput` when the file ends before ``count`` rows.
    """
    # Nothing of the size of ``count`` is allocated before ``count`` rows were found: a header that
    # claims 10^12 entries is a truncated frame, not a MemoryError.
    found = 0
    block_start = s.pos
    scan = s.pos
    while True:
        more, scan = _kernels.find_line_ends_count(s.arr, scan, s.n, count - found)
        found += more
        if found == count:
            end = scan - 1  # the newline of the last row
            break
        if s.eof:
            if scan < s.n and s.tail_bytes(scan).strip():  # a last line without a newline
                found += 1
                if found == count:
                    end = s.n
                    break
            s.line += found
            raise TruncatedInput(f"the file ends after {found} of the {count} rows of {label}")
        old = block_start
        block_start = s.grow(block_start)
        scan -= old - block_start
    view = s.arr
    out = np.empty((count, n_cols), dtype=np.float64, order="F")  # columns contiguous: read by column after
    status = np.empty(count, dtype=np.int8)
    cols = np.empty(count, dtype=np.int64)
    flags = np.empty(count, dtype=np.int8)
    ends = np.empty(count, dtype=np.int64)
    if parallel:
        chunks = max(1, min(count, (end - block_start) // CHUNK_BYTES + 1, 64))
        _kernels.parse_block_parallel(view, block_start, end, out, status, cols, flags, ends, chunks)
    else:
        _kernels.parse_block_serial(view, block_start, end, out, status, cols, flags, ends, 1)
    return out, flags, ends, status, cols, block_start


def _row_error(path, status, col, row, text, line_no, count, n_cols, timestep, label):
    """Raise the InputError of the parser's status for a bad row."""
    shown = text.strip()[:80].decode(errors="replace")
    if status == 2:
        raise InputError(f"row has {col} fields, the header names {n_cols}: {shown!r}",
                         file=path, line=line_no, timestep=timestep)
    if status == 3:
        raise InputError(f"row has more than the {n_cols} fields the header names: {shown!r}",
                         file=path, line=line_no, timestep=timestep)
    if status == 4:
        words = text.split()
        bad = words[col].decode(errors="replace") if col < len(words) else "?"
        raise InputError(f"value {bad!r} is not a number (field {col + 1} of {n_cols})",
                         file=path, line=line_no, column=col + 1, timestep=timestep)
    if status == 5:
        raise InputError(
            f"NUMBER OF {label} says {count} rows but the frame has only {row} "
            f"(an ITEM: line comes after row {row})",
            file=path, line=line_no, timestep=timestep)
    raise AssertionError(f"unknown parser status {status}")


def skip_rows(stream: ByteStream, count: int, label: str) -> None:
    """Move the stream past ``count`` rows without parsing them (the offset index)."""
    s = stream
    left = count
    while left:
        done, pos = _kernels.find_line_ends_count(s.arr, s.pos, s.n, left)
        s.pos = pos
        s.line += done
        left -= done
        if left and not s.fill():
            if left == 1 and s.n and s.arr[s.n - 1] != 10:  # last line without a newline
                s.line += 1
                s.pos = s.n
                return
            raise TruncatedInput(f"the file ends after {count - left} of the {count} rows of {label}")
