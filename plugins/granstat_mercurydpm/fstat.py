"""The ``.fstat`` file of MercuryDPM: its frames found, and one frame's rows parsed.

A frame (one output time) is three header lines and one row per (particle,
partner) in contact (``DPMBase::writeFstatHeader``)::

    # t fstatVersion
    # xmin ymin zmin xmax ymax zmax
    # rmin rmax 0 0 0 0
    t i j cx cy cz delta deltat fn ft nx ny nz tx ty tz

``fstatVersion`` 1: columns 4-6 are the contact point; older files write 0
there (or nothing) and columns 4-6 are then the midpoint of the two centres.
``j < 0`` is wall ``-j - 1``.  :func:`index_fstat` finds the frames without
parsing their numbers (the numba kernels walk the bytes); :func:`fstat_rows`
parses one frame into a ``(rows, 16)`` array.  See ``SOURCES.md`` of the
fixtures for what each column means, checked on MercuryDPM's own files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granstat.errors import InputError
from granstat.sources import _row_kernels as K
from granstat.sources.rows import PARALLEL_BYTES, block_rows, chunks_of, is_number, open_bytes, threads_allowed

__all__ = ["FSTAT_COLUMNS", "FstatFrame", "index_fstat", "fstat_rows", "looks_like_fstat"]

#: The 16 columns of a ``.fstat`` row.
FSTAT_COLUMNS = ("time", "i", "j", "contact_x", "contact_y", "contact_z", "overlap", "tangential_overlap",
                 "normal_force", "tangential_force", "normal_x", "normal_y", "normal_z",
                 "tangent_x", "tangent_y", "tangent_z")


@dataclass(frozen=True)
class FstatFrame:
    """Where one frame is: its file, output time, fstat version, box, the bytes and first line of its rows."""

    file: str
    time: float
    version: int
    box: tuple[float, ...]  # xmin ymin zmin xmax ymax zmax
    start: int
    end: int
    line: int
    rows: int
    header_line: int



def _frame_end(buf, pos: int, size: int) -> int:
    """Where the rows of a frame starting at ``pos`` end: the start of the next line that begins with ``#``."""
    nl = bytes(buf[pos:size]).find(b"\n#")
    return size if nl < 0 else pos + nl + 1


def _numbers(text: str, file: str, line: int, least: int) -> list[float]:
    words = text.lstrip("#").split()
    try:
        values = [float(w) for w in words]
    except ValueError:
        bad = next(k for k, w in enumerate(words) if not is_number(w))
        raise InputError(f"{words[bad]!r} is not a number in a frame header line", file=file, line=line,
                         column=bad + 2) from None
    if len(values) < least:
        raise InputError(f"a frame header line here has {least} numbers, this one {len(values)}", file=file,
                         line=line)
    return values


def looks_like_fstat(head: bytes) -> bool:
    """Whether the first bytes of a file look like a ``.fstat`` (a ``# t version`` line, then ``# box``)."""
    lines = head.split(b"\n")
    if len(lines) < 3 or not (lines[0].startswith(b"#") and lines[1].startswith(b"#")):
        return False
    try:
        first = [float(w) for w in lines[0][1:].split()]
        second = [float(w) for w in lines[1][1:].split()]
    except ValueError:
        return False
    return 1 <= len(first) <= 2 and len(second) == 6


def index_fstat(path: str, buf: np.ndarray | None = None, *, truncated: str = "raise") -> list[FstatFrame]:
    """The frames of a ``.fstat`` file, in order (their headers parsed, their rows counted, not parsed).

    A file that ends inside a frame header, or a header that is not three
    ``#`` lines of numbers, is an :class:`~granstat.InputError` naming the line;
    with ``truncated="drop"`` a header cut short at the end of the file ends the frames instead.
    """
    buf = open_bytes(path) if buf is None else buf
    if buf.size == 0:
        raise InputError("the file is empty", file=path)
    starts, ends, lines, after = K.comment_lines(buf, 0, buf.size)
    if starts.size == 0 or starts[0] != 0:
        raise InputError("not a MercuryDPM .fstat file: it does not start with a '# t fstatVersion' line",
                         file=path, line=1)
    frames = []
    k = 0
    while k < starts.size:
        if k + 2 >= starts.size or lines[k + 1] != lines[k] + 1 or lines[k + 2] != lines[k] + 2:
            cut = k + 2 >= starts.size and _rows_after(buf, ends[-1]) == 0
            if cut and truncated == "drop":
                break
            raise InputError("a frame header is three '#' lines (time, box, radii)"
                             + ("; the file ends inside this one (a file cut short?)" if cut else ""),
                             file=path, line=int(lines[k]))
        texts = [bytes(buf[starts[k + m]:ends[k + m]]).decode("ascii", "replace") for m in range(3)]
        first = _numbers(texts[0], path, int(lines[k]), 1)
        box = _numbers(texts[1], path, int(lines[k + 1]), 6)
        _numbers(texts[2], path, int(lines[k + 2]), 2)
        start = min(int(ends[k + 2]) + 1, buf.size)
        end = int(starts[k + 3]) if k + 3 < starts.size else buf.size
        version = int(first[1]) if len(first) > 1 and math.isfinite(first[1]) else 0
        frames.append(FstatFrame(path, first[0], version, tuple(box[:6]), start, end, int(lines[k + 2]) + 1,
                                 int(after[k + 2]), int(lines[k])))
        k += 3
    return frames


def _rows_after(buf, pos) -> int:
    return int(K.count_rows(buf, min(int(pos) + 1, buf.size), buf.size))


def fstat_rows(frame: FstatFrame, buf: np.ndarray | None = None) -> np.ndarray:
    """The ``(rows, 16)`` float64 rows of one frame (errors name the file, line and column)."""
    buf = open_bytes(frame.file) if buf is None else buf
    if frame.end > buf.size:
        raise InputError("the file changed since it was indexed (it is shorter)", file=frame.file,
                         line=frame.header_line)
    return block_rows(buf, frame.start, frame.end, frame.rows, 16, file=frame.file, first_line=frame.line,
                      what=".fstat")


def _header_line(buf, pos: int) -> tuple[int, int]:
    """(start, end) of the line at ``pos`` (end at its newline or the end of the data)."""
    end = pos
    size = buf.size
    while end < size and buf[end] != 10:
        end += 1
    return pos, end


def read_fstat(path: str, buf: np.ndarray | None = None, *, truncated: str = "raise", threads: bool = True,
               consume=None):
    """Every frame of a ``.fstat`` with its rows, in one pass over the file: ``[(FstatFrame, rows)]``.

    The same frames and rows as :func:`index_fstat` then :func:`fstat_rows`, read as the eager
    reader needs them: each frame's rows are parsed while its end is found.  With
    ``truncated="drop"`` a last frame cut short is left out: then the second value is the
    refusal it would have been (the caller warns), else None.  With ``threads`` (in the main thread only), a
    frame of :data:`~granstat.sources.rows.PARALLEL_BYTES` or more is parsed by numba's threads once its end is
    found (the same rows; an error is found again by the serial parse, which names it).  With ``consume``,
    each frame's rows go to ``consume(frame, rows)`` as soon as they are parsed, and the list holds
    ``(frame, None)``: a frame's rows are freed before the next frame's are made (their memory used again).
    """
    buf = open_bytes(path) if buf is None else buf
    size = buf.size
    if size == 0:
        raise InputError("the file is empty", file=path)
    out = []
    pos, line, capacity = 0, 1, None
    threaded = threads and size >= PARALLEL_BYTES and threads_allowed()
    while pos < size:
        while pos < size and buf[pos] <= 32:  # blank lines before a header
            line += int(buf[pos] == 10)
            pos += 1
        if pos >= size:
            break
        header = []
        for m in range(3):
            start, end = _header_line(buf, pos)
            if start >= size or buf[start] != 35:
                if not out and m == 0:
                    raise InputError("not a MercuryDPM .fstat file: it does not start with a '# t fstatVersion' "
                                     "line", file=path, line=line)
                cut = start >= size
                if cut and truncated == "drop":
                    return out, "the file ends inside a frame header"
                raise InputError("a frame header is three '#' lines (time, box, radii)"
                                 + ("; the file ends inside this one (a file cut short?)" if cut else ""),
                                 file=path, line=line + m - (1 if cut else 0))
            header.append(bytes(buf[start:end]).decode("ascii", "replace"))
            pos = min(end + 1, size)
        first = _numbers(header[0], path, line, 1)
        box = _numbers(header[1], path, line + 1, 6)
        _numbers(header[2], path, line + 2, 2)
        version = int(first[1]) if len(first) > 1 and math.isfinite(first[1]) else 0
        rows_line = line + 3
        status = None
        if threaded:  # a large frame: its end found first (a SWAR search for '#'), then its rows by numba's threads
            stop = int(K.frame_rows_end(buf, pos, size))
            if stop - pos >= PARALLEL_BYTES:
                values, count, status, row, col, _, newlines = K.parse_block_parallel(buf, pos, stop, 16,
                                                                                 chunks_of(stop - pos))
                if status != K.OK:
                    status = None  # an error or a number Python's float decides: the serial parse names it
        if status is None:
            first_frame = capacity is None
            if first_frame:  # room for every line left (the rows of a one-frame file, exactly): no growing, no
                capacity = int(K.count_newlines(buf, pos, size)) + 1  # copies; rows not written: pages never touched
            values, count, status, row, col, stop, newlines = K.parse_frame_rows(buf, pos, size, 16, capacity)
            if first_frame and status == K.OK and values.shape[0] > 2 * int(count) + 4096:
                values = values[:count].copy()  # the first of several frames: its own rows only
        if status == K.UNDECIDED:  # a number the kernel cannot decide: this frame's rows by Python's float
            stop = _frame_end(buf, pos, size)
            count = int(K.count_rows(buf, pos, stop))
            values = block_rows(buf, pos, stop, count, 16, file=path, first_line=rows_line, what=".fstat")
            newlines = int(K.count_newlines(buf, pos, stop))
        elif status != K.OK:
            try:
                block_rows(buf, pos, size, row + 1, 16, file=path, first_line=rows_line, what=".fstat")  # raises
            except InputError as error:
                last_line = int(K.count_rows(buf, _header_line(buf, int(stop))[1], size)) == 0
                if truncated == "drop" and last_line:
                    return out, error.message
                raise
        frame = FstatFrame(path, first[0], version, tuple(box[:6]), pos, int(stop), rows_line, int(count), line)
        if consume is None:
            out.append((frame, values[:count]))
        else:
            out.append((frame, None))
            consume(frame, values[:count])
            del values
        capacity = max(4096, int(count) + 1)
        line = rows_line + int(newlines)
        pos = int(stop)
    return out, None
