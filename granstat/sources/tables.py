"""Fast reading of the numeric text tables engines write, with one-line errors naming file, line and column.

Engine outputs (YADE's text exports, DEM-Engine and Chrono::GPU contact CSVs,
PeGS2's adjacency lists) are rectangular tables of numbers, perhaps with a
header line, comment lines and a few text columns.  :func:`read_table` reads
one with granstat's numba kernel (:mod:`granstat.sources._table_kernels`: one
pass from the bytes to the typed columns, numbers converted exactly) and
hands to pandas' C parser only what that kernel cannot decide (a number of
more than 18 digits off the converter's reach, a text field of more than 8
bytes).  When a row is bad it scans the text again line by line
(:func:`locate_bad_cell`) to say exactly where: a row with the wrong number
of columns (a truncated last line among them), or a cell that is not a
number.  Nothing is dropped or filled in silently.
"""

from __future__ import annotations

import io
import mmap
import os
import stat
from collections.abc import Sequence

import numpy as np
import pandas as pd

from granstat.errors import InputError
from granstat.sources._table_kernels import (NUMBER, SKIP, TEXT, count_lines, count_range_lines,
                                              count_range_lines_parallel, parse_table_parallel, parse_table_serial)
from granstat.sources.reading import reading
from granstat.sources.rows import threads_allowed

__all__ = ["read_table", "locate_bad_cell"]


def _split(text: str, delimiter: str | None) -> list[str]:
    if delimiter is None:
        return text.split()
    return [field.strip() for field in text.split(delimiter)]


def _is_number(text: str) -> bool:
    try:
        return bool(np.isfinite(float(text)))
    except ValueError:
        return False


def locate_bad_cell(path: str, names: Sequence[str], *, delimiter: str | None, comment: str | None,
                    skip_lines: int, text_columns: Sequence[str] = (), text: str | None = None,
                    first_line: int = 1) -> InputError:
    """The :class:`InputError` for the first row of ``path`` that is not a row of ``names`` numbers.

    ``skip_lines`` lines (the header) are passed over; blank lines and lines
    starting with ``comment`` too.  Columns named in ``text_columns`` may hold
    any text.  ``text`` (a part of the file whose first line is line
    ``first_line``) is scanned instead of the whole file.  Returns the error
    (the caller raises it); when every row is good, an error saying the table
    could not be parsed, naming the file.
    """
    text_set = set(text_columns)
    with reading(path) as where:
        if text is None:
            with open(path, encoding="utf-8", newline="") as handle:
                text = handle.read()
        for where.line, raw in enumerate(text.splitlines(keepends=True), start=first_line):
            if where.line < first_line + skip_lines:
                continue
            line = raw.rstrip("\r\n")
            if not line.strip() or (comment and line.lstrip().startswith(comment)):
                continue
            fields = _split(line, delimiter)
            if len(fields) != len(names):
                cut = "" if raw.endswith("\n") else " (the last line has no line end: a file cut short?)"
                return InputError(f"{len(fields)} columns, expected {len(names)} ({', '.join(names)}){cut}",
                                  file=path, line=where.line, column=len(fields) + 1 if len(fields) < len(names)
                                  else len(names) + 1)
            for number, (name, field) in enumerate(zip(names, fields), start=1):
                if name not in text_set and not _is_number(field):
                    return InputError(f"{field!r} is not a finite number (column {number} of {len(names)})",
                                      file=path, line=where.line, column=name)
    return InputError("cannot parse the table (no single bad cell found)", file=path)


def read_table(path: str | os.PathLike, names: Sequence[str], *, delimiter: str | None = ",",
               comment: str | None = None, skip_lines: int = 0, text_columns: Sequence[str] = (),
               span: tuple[int, int, int] | None = None, categorical: bool = False,
               skip_columns: Sequence[str] = (), line_numbers: bool = False) -> dict[str, np.ndarray]:
    """Read a numeric text table into one array per column (float64; text columns as str arrays).

    Parameters
    ----------
    path : str or path-like
        The file (plain text, UTF-8).
    names : sequence of str
        The names of the columns, in order: every row must have exactly these.
    delimiter : str or None
        The field separator (spaces around it are allowed); None: runs of
        whitespace.
    comment : str, optional
        Lines starting with it are skipped (a comment in the middle of a row is not allowed).
    skip_lines : int
        Lines at the top that are not rows (the header).
    text_columns : sequence of str
        Columns that hold text, not numbers.
    span : (int, int, int), optional
        ``(first byte, end byte, line number of the first byte)``: read only
        that part of the file (one frame of a long file), its errors naming
        the lines of the whole file.
    categorical : bool
        Text columns as :class:`pandas.Categorical` (their few distinct words
        and an integer code per row: ``column == "word"`` compares integers)
        instead of arrays of str objects.
    skip_columns : sequence of str
        Columns the caller does not need: each row must still have the
        field, but it is passed over unconverted and not returned.
    line_numbers : bool
        Also return ``"line"``: the file line (from 1) of each row, blank
        and comment lines between rows counted.

    Returns
    -------
    dict of str to numpy.ndarray
        One array per name not skipped, all of the same length (zero when the table has no rows), each
        the caller's own (writable).

    Raises
    ------
    InputError
        Naming file, line and column: a row with another number of columns (a
        truncated last line too), a cell that is not a number, a file that
        cannot be read.
    """
    path = os.fspath(path)
    names = list(names)
    text_set = set(text_columns)
    skip_set = frozenset(skip_columns) - text_set
    dtype = {name: (object if name in text_set or name in skip_set else np.float64) for name in names}
    first_line = 1 if span is None else span[2]
    with reading(path) as _:
        buf = _mapped(path, span)
    scanned_as_text = list(text_columns) + sorted(skip_set)  # what the bad-cell scan does not check as numbers
    columns = _read_fast(path, buf, names, text_set, delimiter, comment, skip_lines, scanned_as_text, first_line,
                         categorical, skip_set)
    if columns is None:
        columns = _read_pandas(path, buf.tobytes(), names, text_set | skip_set, dtype, delimiter, comment,
                               skip_lines, scanned_as_text, first_line)
        for name in skip_set:
            columns.pop(name, None)
        if categorical:
            for name in text_set:
                columns[name] = pd.Categorical(columns[name])
    if line_numbers:
        rows = len(next(iter(columns.values()))) if columns else 0
        columns["line"] = _row_lines(buf, rows, skip_lines, comment, first_line)
    return columns


class RowLines:
    """The file line of each row of a table :func:`read_table` read, found the first time one is asked for.

    Readers index it where an error names a row (``int(lines[k])``): the
    lines, blank and comment lines counted, cost a pass over the file only
    then.  The same arguments as :func:`read_table`'s.
    """

    def __init__(self, path: str | os.PathLike, rows: int, *, skip_lines: int = 0, comment: str | None = None,
                 span: tuple[int, int, int] | None = None):
        self.path, self.rows, self.skip_lines, self.comment, self.span = os.fspath(path), rows, skip_lines, comment, span
        self._lines = None

    def _found(self) -> np.ndarray:
        if self._lines is None:
            with reading(self.path):
                buf = _mapped(self.path, self.span)
            first_line = 1 if self.span is None else self.span[2]
            self._lines = _row_lines(buf, self.rows, self.skip_lines, self.comment, first_line)
        return self._lines

    def __getitem__(self, key):
        return self._found()[key]

    def __len__(self) -> int:
        return self.rows

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self._found(), dtype=dtype)


def _row_lines(buf: np.ndarray, rows: int, skip_lines: int, comment: str | None, first_line: int) -> np.ndarray:
    """The file line of each of the ``rows`` rows of ``buf``: where it has no blank or comment line among them
    (its lines, counted by the SWAR kernel, are the rows) one after the other, else found line by line."""
    body = _body(buf, skip_lines)
    first = first_line + skip_lines
    if count_lines(buf, body, buf.size) == rows:
        return first + np.arange(rows, dtype=np.int64)
    marker = comment.encode() if comment else None
    kept = [k for k, line in enumerate(buf[body:].tobytes().split(b"\n"))
            if line.strip() and not (marker and line.lstrip().startswith(marker))]
    return first + np.asarray(kept[:rows], dtype=np.int64)


def _mapped(path: str, span) -> np.ndarray:
    """The bytes of the file (or of its ``span``) as a uint8 array on a read-only memory map (no copy)."""
    with open(path, "rb") as handle:
        status = os.fstat(handle.fileno())
        if not stat.S_ISREG(status.st_mode):  # a pipe or a device: read it
            data = handle.read()
            data = data if span is None else data[span[0]:span[1]]
            return np.frombuffer(data, dtype=np.uint8)
        size = status.st_size
        start, stop = (0, size) if span is None else (min(span[0], size), min(span[1], size))
        if stop <= start:
            return np.zeros(0, dtype=np.uint8)
        offset = start - start % mmap.ALLOCATIONGRANULARITY
        mapped = mmap.mmap(handle.fileno(), stop - offset, access=mmap.ACCESS_READ, offset=offset)
    return np.frombuffer(mapped, dtype=np.uint8)[start - offset:]


def _read_pandas(path, data, names, text_set, dtype, delimiter, comment, skip_lines, text_columns, first_line):
    """The table parsed by pandas' C parser (numbers off the fast path, long text), holes and cut lines refused."""
    if delimiter is None:
        options = {"sep": r"\s+"}  # pandas' C whitespace tokenizer (a check for single spaces, to use its
        # one-byte path, cost five times what that path saves: 0.08 s against 0.015 s on 11 MB)
    else:
        options = {"sep": delimiter, "skipinitialspace": True}
    try:
        frame = pd.read_csv(io.BytesIO(data), header=None, names=names, dtype=dtype, skiprows=skip_lines,
                            comment=comment, skip_blank_lines=True, engine="c", na_filter=bool(text_set),
                            index_col=False, encoding="utf-8", **options)
    except pd.errors.EmptyDataError:
        return {name: np.zeros(0, dtype=object if name in text_set else np.float64) for name in names}
    except UnicodeDecodeError as error:
        with reading(path):
            raise error
    except (ValueError, pd.errors.ParserError):
        raise _bad_cell(path, data, names, delimiter, comment, skip_lines, text_columns, first_line) from None
    # copies: pandas' copy-on-write hands out read-only views, and a caller may write into its columns
    columns = {name: frame[name].to_numpy(copy=True) for name in names}
    numeric = [name for name in names if name not in text_set]
    holes = np.isnan(frame[numeric].to_numpy(dtype=np.float64)).any(axis=1) if numeric else np.zeros(len(frame), bool)
    for name in text_set:
        holes |= pd.isna(frame[name]).to_numpy()
    if holes.any() or (len(frame) and not data.endswith((b"\n", b"\r"))):
        # a short row (pandas fills it with NaN) or a last line without its end; a NaN the file
        # wrote itself ("nan") is a number, and then the scan finds nothing wrong
        error = _bad_cell(path, data, names, delimiter, comment, skip_lines, text_columns, first_line)
        if error.line is not None:
            raise error
    return columns


#: Tables of at least this many bytes are read by numba's threads, in ranges of :data:`RANGE_BYTES`.
PARALLEL_BYTES = 8 << 20
#: Bytes of a table read by one task of the threaded kernel.
RANGE_BYTES = 1 << 20


def _line_starts(buf: np.ndarray, n_ranges: int) -> np.ndarray:
    """``n_ranges + 1`` increasing offsets of ``buf`` cutting it at line starts (the first 0, the last its size)."""
    cuts = [0]
    for k in range(1, n_ranges):
        at = max(cuts[-1], k * buf.size // n_ranges)
        newline = _newline_at(buf, at)
        if newline < 0:
            break
        if newline + 1 > cuts[-1] and newline + 1 < buf.size:
            cuts.append(newline + 1)
    cuts.append(buf.size)
    return np.asarray(cuts, dtype=np.int64)


def _newline_at(buf: np.ndarray, at: int) -> int:
    """The offset of the first newline of ``buf`` at or after ``at``, -1 if none."""
    found = buf[at:at + 65536].tobytes().find(b"\n")
    if found >= 0:
        return at + found
    found = buf[at:].tobytes().find(b"\n")
    return at + found if found >= 0 else -1


def _body(buf: np.ndarray, skip_lines: int) -> int:
    """The offset of the first byte after ``skip_lines`` lines (``buf.size`` when there are no more)."""
    offset = 0
    for _ in range(skip_lines):
        newline = _newline_at(buf, offset)
        if newline < 0:
            return buf.size
        offset = newline + 1
    return offset


def _read_fast(path, whole: np.ndarray, names, text_set, delimiter, comment, skip_lines, text_columns, first_line,
               categorical=False, skip_set=frozenset()):
    """The table parsed by the numba kernel in one pass, or None where it cannot be exact (a number the converter
    cannot decide, long text fields): then pandas' parser reads it.  A malformed row is the InputError naming it."""
    buf = whole[_body(whole, skip_lines):]
    # numba's threads for a large table, where this thread may launch them (rows.threads_allowed: never two
    # threads at once under the workqueue layer, which aborts the process then)
    n_ranges = max(1, min(64, buf.size // RANGE_BYTES)) if buf.size >= PARALLEL_BYTES and threads_allowed() else 1
    starts = _line_starts(buf, n_ranges)
    n_ranges = starts.size - 1
    lines_in = (count_range_lines if n_ranges == 1 else count_range_lines_parallel)(buf, starts)
    rows_before = np.zeros(n_ranges, dtype=np.int64)
    np.cumsum(lines_in[:-1], out=rows_before[1:])
    n_lines = int(lines_in.sum())
    kinds = np.array([TEXT if name in text_set else SKIP if name in skip_set else NUMBER for name in names],
                     dtype=np.int64)
    slots = np.zeros(len(names), dtype=np.int64)
    for kind in (NUMBER, TEXT):
        where = np.flatnonzero(kinds == kind)
        slots[where] = np.arange(where.size)
    numbers = np.empty((int((kinds == NUMBER).sum()), n_lines), dtype=np.float64)
    codes = np.zeros((int((kinds == TEXT).sum()), n_lines), dtype=np.int64)
    status = np.zeros(n_ranges, dtype=np.int64)
    rows = np.zeros(n_ranges, dtype=np.int64)
    stopped = np.zeros(n_ranges, dtype=np.int64)
    delimiter_byte, comment_byte = 0 if delimiter is None else ord(delimiter), 0 if comment is None else ord(comment)
    kernel = parse_table_serial if n_ranges == 1 else parse_table_parallel
    kernel(buf, starts, rows_before, delimiter_byte, comment_byte, kinds, slots, numbers, codes, status, rows,
           stopped)
    if ((status >= 2) & (status != 5)).any():
        error = _bad_cell(path, whole.tobytes(), names, delimiter, comment, skip_lines, text_columns, first_line)
        if error.line is None:  # the kernel and the scan disagree: let pandas read it
            return None
        raise error
    if status.any():
        return None  # exact numbers off the converter's reach, or long text fields: pandas' parser
    if (rows != lines_in).any():  # blank or comment lines: close the gaps they left
        keep = np.concatenate([np.arange(b, b + r) for b, r in zip(rows_before, rows)])
        numbers, codes = numbers[:, keep], codes[:, keep]
    columns = {}
    for name, kind, slot in zip(names, kinds, slots):
        if kind == TEXT:
            column = codes[slot]
            if column.size and (column == column[0]).all():  # one word (DEM-Engine's SS): np.unique's answer, unsorted
                # (int8 codes: what pd.Categorical keeps for fewer than 128 words, so from_codes takes them as
                # they are; an intp array would be 8x the memory, converted)
                unique = column[:1].copy()
                inverse = np.zeros(column.size, dtype=np.int8 if categorical else np.intp)
            else:
                unique, inverse = np.unique(column, return_inverse=True)
            words = np.array([_word(int(code), path) for code in unique], dtype=object)
            columns[name] = (pd.Categorical.from_codes(inverse.reshape(-1), categories=words) if categorical
                             else words[inverse])
        elif kind == NUMBER:
            columns[name] = numbers[slot]
    return columns


def _word(code: int, path) -> str:
    raw = code.to_bytes(8, "big").lstrip(b"\x00")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as error:
        with reading(path):
            raise error


def _bad_cell(path, data: bytes, names, delimiter, comment, skip_lines, text_columns, first_line) -> InputError:
    """The error of the first bad row of ``data`` (the bytes read, starting at line ``first_line``)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        with reading(path):
            raise error
    return locate_bad_cell(path, names, delimiter=delimiter, comment=comment, skip_lines=skip_lines,
                           text_columns=text_columns, text=text, first_line=first_line)
