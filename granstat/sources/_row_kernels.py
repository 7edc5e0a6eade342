"""numba kernels of blocks of whitespace-separated numbers (an engine's frame of text rows) into one array.

Shared by the engine readers (MercuryDPM's ``.fstat`` and ``.data`` frames;
:mod:`granstat.sources.rows` names their errors).
:func:`parse_rows` takes the bytes of a block of text rows with the same number
of fields (a frame of a ``.fstat`` or ``.data`` file) and returns them as a
float64 array, with the row and field where a row has the wrong number of
fields or a field is not a number.  Fields are decimal numbers (``-0.0123``,
``1e-05``, ``7``) or ``nan`` / ``inf`` with a sign, as C++ streams write them.
A value is its first 18 significant digits and a power of ten, converted by
the core's one exact converter (:func:`granstat.sources._number_kernels.decimal_to_double`:
Clinger's fast path, else Eisel-Lemire): exactly ``float(text)``; a number of
more than 18 digits whose dropped digits decide its rounding is UNDECIDED, and
:func:`granstat.sources.rows.block_rows` reads that block with Python's ``float``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from granstat.sources._number_kernels import decimal_to_double, load8
from granstat.sources._table_kernels import count_newlines  # re-exported: the row readers count line ends with it

__all__ = ["parse_rows", "parse_rows_parallel", "parse_block_parallel", "parse_frame_rows", "frame_rows_end", "count_rows",
           "comment_lines", "skip_lines", "count_newlines", "OK", "BAD_NUMBER", "TOO_FEW", "TOO_MANY", "TOO_FEW_ROWS",
           "UNDECIDED"]

OK, BAD_NUMBER, TOO_FEW, TOO_MANY, TOO_FEW_ROWS, UNDECIDED = 0, 1, 2, 3, 4, 5


@njit(cache=True)
def _special(buf, pos, end):
    """(value, end of the field, ok) of a ``nan`` or ``inf`` field (with a sign) at ``pos``; anything else is
    not a number (a decimal number never gets here: the row parser converts it as it scans it)."""
    negative = False
    c = buf[pos]
    if c == 45 or c == 43:  # - +
        negative = c == 45
        pos += 1
    if pos + 3 <= end and (buf[pos] | 32) == 110 and (buf[pos + 1] | 32) == 97 and (buf[pos + 2] | 32) == 110:
        pos += 3
        return np.nan, pos, pos >= end or buf[pos] <= 32
    if pos + 3 <= end and (buf[pos] | 32) == 105 and (buf[pos + 1] | 32) == 110 and (buf[pos + 2] | 32) == 102:
        pos += 3
        return -np.inf if negative else np.inf, pos, pos >= end or buf[pos] <= 32
    while pos < end and buf[pos] > 32:  # the end of the field that is not a number
        pos += 1
    return 0.0, pos, False


_NEWLINES = np.uint64(0x0A0A0A0A0A0A0A0A)
_HASHES = np.uint64(0x2323232323232323)
_B33 = np.uint64(0x2121212121212121)
_ONES = np.uint64(0x0101010101010101)
_LOW7 = np.uint64(0x7F7F7F7F7F7F7F7F)
_HIGH = np.uint64(0x8080808080808080)


@njit(cache=True)
def frame_rows_end(buf, start, end):
    """Where the rows from ``start`` end as :func:`parse_frame_rows` finds it: the first ``#`` byte that only
    blanks separate from the start of its line (or from ``start``), else ``end``; -1 if the first ``#`` byte
    is inside a line (not a number: for the serial parse to name).

    The ``#`` bytes are found 64 bytes a step (SWAR): a frame's rows hold none.
    """
    i = start
    found = -1
    while i + 64 <= end:  # 64 bytes a step, without branches inside (vectorised)
        seen = np.uint64(0)
        for k in range(8):
            v = load8(buf, i + 8 * k) ^ _HASHES
            seen |= ~((((v & _LOW7) + _LOW7) | v) | _LOW7) & _HIGH  # the high bit of each '#' byte, exactly
        if seen != 0:
            break
        i += 64
    while i < end:
        if buf[i] == 35:
            found = i
            break
        i += 1
    if found < 0:
        return end
    p = found
    while p > start and buf[p - 1] <= 32 and buf[p - 1] != 10:
        p -= 1
    if p == start or buf[p - 1] == 10:
        return found
    return -1


@njit(cache=True)
def _blanks(x):
    """The high bit of each byte of the word ``x`` that is a blank (a byte <= 32), exactly (no borrow: each byte
    has its high bit set before 33 is taken from it)."""
    return ~((x | _HIGH) - _B33) & ~x & _HIGH


@njit(cache=True)
def _rows_by_newlines(buf, start, end):
    """The lines of ``buf[start:end]`` if none of them starts with a blank byte (then none is blank), else -1.

    The newlines are found eight bytes at a time (SWAR), with the byte after
    each (the same word loaded one byte on): a loop without branches that LLVM
    vectorises, at memory speed where a byte-by-byte count of non-blank lines
    is several times slower.
    """
    if start >= end:
        return 0
    if buf[start] <= 32:
        return -1
    lines = 0
    bad = np.uint64(0)
    words = (end - 1 - start) // 8  # the word one byte on stays inside ``buf[start:end]``
    for k in range(words):
        i = start + 8 * k
        v = load8(buf, i) ^ _NEWLINES
        hits = ~((((v & _LOW7) + _LOW7) | v) | _LOW7) & _HIGH  # the high bit of each newline byte, exactly
        bad |= hits & _blanks(load8(buf, i + 1))  # a newline followed by a blank
        lines += np.int64(((hits >> np.uint64(7)) * _ONES) >> np.uint64(56))
    if bad != 0:
        return -1
    i = start + 8 * words
    while i < end:
        if buf[i] == 10:
            if i + 1 < end and buf[i + 1] <= 32:
                return -1
            lines += 1
        i += 1
    if buf[end - 1] != 10:
        lines += 1  # a last line without its newline
    return lines


@njit(cache=True)
def count_rows(buf, start, end):
    """The number of non-blank lines in ``buf[start:end]``."""
    return _rows_and_newlines(buf, start, end)[0]


@njit(cache=True)
def _rows_and_newlines(buf, start, end):
    """(non-blank lines, newline bytes) of ``buf[start:end]``."""
    fast = _rows_by_newlines(buf, start, end)
    if fast >= 0:
        return fast, fast - (1 if end > start and buf[end - 1] != 10 else 0)
    rows = 0
    newlines = 0
    blank = True
    for pos in range(start, end):
        c = buf[pos]
        if c == 10:
            newlines += 1
            if not blank:
                rows += 1
            blank = True
        elif c > 32:
            blank = False
    if not blank:
        rows += 1
    return rows, newlines


def _parse_rows_impl(buf, start, end, n_rows, n_cols, out, status, first_row, stop_at, chunk_row, until_comment):
    """Parse rows ``first_row`` on of ``buf[start:end]`` into ``out`` until ``stop_at`` bytes or ``n_rows`` rows.

    Plain decimal numbers are converted while they are scanned (one pass);
    ``nan``/``inf`` and anything else go through :func:`_special`.  Writes the
    outcome in ``status`` = (code, row, col, stop, newlines passed) and the rows reached in
    ``chunk_row[0]``.  With ``until_comment``, a line starting with ``#`` or the
    end of the data ends the rows without an error.
    """
    pos = start
    row = first_row
    while row < n_rows and pos < stop_at:
        while pos < end and buf[pos] <= 32:
            if buf[pos] == 10:
                status[4] += 1
            pos += 1
        if until_comment and (pos >= end or buf[pos] == 35):
            break
        if pos >= end:
            if row < n_rows and stop_at >= end:
                status[0], status[1], status[2], status[3] = TOO_FEW_ROWS, row, 0, pos
                return
            break
        col = 0
        while True:
            while pos < end and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13):
                pos += 1
            if pos >= end or buf[pos] == 10:
                break
            if col == n_cols:
                status[0], status[1], status[2], status[3] = TOO_MANY, row, col, pos
                return
            begin = pos
            # The digits are scanned here, not by _number_kernels.scan_number: that scanner read MercuryDPM's
            # 10-digit rows 10 % slower in this loop (44 against 40 ms a frame, docs/benchmarks/mercurydpm.md).
            negative = buf[pos] == 45
            if negative or buf[pos] == 43:
                pos += 1
            # Every digit into the mantissa, without a test a digit (a number of at most 18 digits, leading
            # zeros included, has the mantissa and exponent of the loop below, which counts significant digits)
            first = pos
            mantissa = np.int64(0)
            while pos < end:
                d = np.int64(buf[pos]) - 48
                if d < 0 or d > 9:
                    break
                mantissa = mantissa * 10 + d
                pos += 1
            whole = pos - first
            fraction = 0
            if pos < end and buf[pos] == 46:
                pos += 1
                point = pos
                while pos < end:
                    d = np.int64(buf[pos]) - 48
                    if d < 0 or d > 9:
                        break
                    mantissa = mantissa * 10 + d
                    pos += 1
                fraction = pos - point
            exponent = -fraction
            seen = whole + fraction > 0
            truncated = False
            if whole + fraction > 18:  # more digits: again, counting the significant ones (the first 18 kept)
                pos = first
                mantissa = np.int64(0)
                exponent = 0
                digits = 0
                while pos < end:
                    d = np.int64(buf[pos]) - 48
                    if d < 0 or d > 9:
                        break
                    if digits < 18:
                        if mantissa != 0 or d != 0:
                            mantissa = mantissa * 10 + d
                            digits += 1
                    else:
                        exponent += 1
                        truncated = truncated or d != 0
                    pos += 1
                if pos < end and buf[pos] == 46:
                    pos += 1
                    while pos < end:
                        d = np.int64(buf[pos]) - 48
                        if d < 0 or d > 9:
                            break
                        if digits < 18:
                            if mantissa != 0 or d != 0:
                                mantissa = mantissa * 10 + d
                                digits += 1
                            exponent -= 1
                        else:
                            truncated = truncated or d != 0
                        pos += 1
            good = seen
            if good and pos < end and (buf[pos] | 32) == 101:
                pos += 1
                sign = 1
                if pos < end and (buf[pos] == 45 or buf[pos] == 43):
                    sign = -1 if buf[pos] == 45 else 1
                    pos += 1
                e = 0
                n_e = 0
                while pos < end:
                    d = np.int64(buf[pos]) - 48
                    if d < 0 or d > 9:
                        break
                    if e < 100000:
                        e = e * 10 + d
                    n_e += 1
                    pos += 1
                good = n_e > 0
                exponent += sign * e
            if good and (pos >= end or buf[pos] <= 32):
                decided, value = decimal_to_double(mantissa, exponent, truncated, negative)
                if not decided:  # more than 18 digits, and the dropped ones decide the rounding
                    status[0], status[1], status[2], status[3] = UNDECIDED, row, col, pos
                    return
                out[row, col] = value
            else:
                value, pos, ok = _special(buf, begin, end)  # nan, inf, or not a number
                if not ok:
                    status[0], status[1], status[2], status[3] = BAD_NUMBER, row, col, pos
                    return
                out[row, col] = value
            col += 1
        if col < n_cols:
            status[0], status[1], status[2], status[3] = TOO_FEW, row, col, pos
            return
        row += 1
    chunk_row[0] = row
    status[3] = pos


@njit(cache=True)
def parse_rows(buf, start, end, n_rows, n_cols):
    """Parse ``n_rows`` rows of ``n_cols`` fields from ``buf[start:end]`` (blank lines are skipped).

    Returns ``(values, status, row, col, stop)``: ``values`` (n_rows, n_cols) float64;
    ``status`` one of OK, BAD_NUMBER, TOO_FEW (fields in row ``row``), TOO_MANY,
    TOO_FEW_ROWS (the block ends after ``row`` rows); ``row`` (0-based, counting
    non-blank rows) and ``col`` (0-based field) of the first problem; ``stop`` the
    byte after the last row read.
    """
    out = np.empty((n_rows, n_cols))
    status = np.zeros(5, dtype=np.int64)
    chunk_row = np.zeros(1, dtype=np.int64)
    _parse_rows_impl(buf, start, end, n_rows, n_cols, out, status, 0, end, chunk_row, False)
    if status[0] == OK and chunk_row[0] < n_rows:
        return out, TOO_FEW_ROWS, chunk_row[0], 0, status[3]
    return out, status[0], status[1], status[2], status[3]


_parse_rows_impl = njit(cache=True)(_parse_rows_impl)


@njit(cache=True)
def _cuts(buf, start, end, n_chunks):
    """``n_chunks + 1`` positions from ``start`` to ``end``, each (but the last) at a line start."""
    size = (end - start + n_chunks - 1) // n_chunks
    cuts = np.empty(n_chunks + 1, dtype=np.int64)
    cuts[0] = start
    cuts[n_chunks] = end
    for t in range(1, n_chunks):
        p = min(end, start + t * size)
        while p < end and buf[p - 1] != 10:
            p += 1
        cuts[t] = max(p, cuts[t - 1])
    return cuts


@njit(cache=True, parallel=True)
def parse_block_parallel(buf, start, end, n_cols, n_chunks):
    """Every row of ``buf[start:end]`` (a frame's rows, no ``#`` line among them), by numba threads.

    The block is cut into ``n_chunks`` byte ranges at line starts; each range's
    rows are counted (:func:`count_rows`, in parallel), then each range is parsed
    into its own rows of one array (in parallel: many ranges, so that a thread
    slowed by the machine's other work leaves its share to the others).
    Returns ``(values, rows, status, row, col, stop, newlines)`` as :func:`parse_frame_rows`
    (``stop`` the byte after the last row; on an error, that of the first range's
    error, and ``newlines`` 0): the same values, row by row, as the serial parse.
    """
    cuts = _cuts(buf, start, end, n_chunks)
    counts = np.zeros(n_chunks + 1, dtype=np.int64)
    newlines = np.zeros(n_chunks, dtype=np.int64)
    for t in prange(n_chunks):
        counts[t + 1], newlines[t] = _rows_and_newlines(buf, cuts[t], cuts[t + 1])
    for t in range(n_chunks):
        counts[t + 1] += counts[t]
    n_rows = counts[n_chunks]
    out = np.empty((n_rows, n_cols))
    statuses = np.zeros((n_chunks, 5), dtype=np.int64)
    rows = np.zeros((n_chunks, 1), dtype=np.int64)
    for t in prange(n_chunks):
        _parse_rows_impl(buf, cuts[t], cuts[t + 1], counts[t + 1], n_cols, out, statuses[t], counts[t],
                         cuts[t + 1], rows[t], False)
    for t in range(n_chunks):
        if statuses[t, 0] != OK:
            return out, n_rows, statuses[t, 0], statuses[t, 1], statuses[t, 2], statuses[t, 3], 0
        if rows[t, 0] != counts[t + 1]:
            return out, n_rows, TOO_FEW_ROWS, rows[t, 0], 0, cuts[t + 1], 0
    return out, n_rows, OK, n_rows, 0, end, newlines.sum()


@njit(cache=True, parallel=True)
def parse_rows_parallel(buf, start, end, n_rows, n_cols, n_chunks):
    """:func:`parse_rows` over ``n_chunks`` byte ranges cut at line starts, parsed by numba threads."""
    out = np.empty((n_rows, n_cols))
    cuts = _cuts(buf, start, end, n_chunks)
    counts = np.zeros(n_chunks + 1, dtype=np.int64)
    for t in prange(n_chunks):
        counts[t + 1] = count_rows(buf, cuts[t], cuts[t + 1])
    for t in range(n_chunks):
        counts[t + 1] += counts[t]
    statuses = np.zeros((n_chunks, 5), dtype=np.int64)
    rows = np.zeros((n_chunks, 1), dtype=np.int64)
    for t in prange(n_chunks):
        first = min(counts[t], n_rows)
        _parse_rows_impl(buf, cuts[t], end, n_rows, n_cols, out, statuses[t], first,
                         cuts[t + 1] if t + 1 < n_chunks else end, rows[t], False)
    for t in range(n_chunks):
        if statuses[t, 0] != OK:
            return out, statuses[t, 0], statuses[t, 1], statuses[t, 2], statuses[t, 3]
    if rows[n_chunks - 1, 0] < n_rows:
        return out, TOO_FEW_ROWS, rows[n_chunks - 1, 0], 0, end
    return out, OK, n_rows, 0, statuses[n_chunks - 1, 3]


@njit(cache=True)
def comment_lines(buf, start, end):
    """Where the lines starting with ``#`` are: ``(starts, ends, line_numbers, rows_after)`` (ends at the
    newline, line numbers 1-based, then the non-blank lines after each up to the next ``#`` line), from
    ``buf[start:end]`` whose first byte starts line 1."""
    starts = []
    ends = []
    lines = []
    after = []
    line = 1
    pos = start
    while pos < end:
        if buf[pos] == 35:
            eol = pos
            while eol < end and buf[eol] != 10:
                eol += 1
            starts.append(pos)
            ends.append(eol)
            lines.append(line)
            after.append(0)
        else:
            eol = pos
            while eol < end and buf[eol] <= 32 and buf[eol] != 10:  # leading blanks
                eol += 1
            blank = eol >= end or buf[eol] == 10
            while eol < end and buf[eol] != 10:
                eol += 1
            if not blank and len(after) > 0:
                after[-1] += 1
        line += 1
        pos = eol + 1
    return (np.array(starts, dtype=np.int64), np.array(ends, dtype=np.int64), np.array(lines, dtype=np.int64),
            np.array(after, dtype=np.int64))


@njit(cache=True)
def _skip_by_newlines(buf, pos, end, n):
    """The position after ``n`` (>= 1) more lines from ``pos`` if none of them starts with a blank byte and the
    ``n``-th ends with a newline, else -1: the newlines counted eight bytes at a time (SWAR)."""
    if pos >= end or buf[pos] <= 32:
        return -1
    done = 0
    i = pos
    while i + 9 <= end:
        v = load8(buf, i) ^ _NEWLINES
        hits = ~((((v & _LOW7) + _LOW7) | v) | _LOW7) & _HIGH  # the high bit of each newline byte, exactly
        here = np.int64(((hits >> np.uint64(7)) * _ONES) >> np.uint64(56))
        if done + here >= n:
            break  # the n-th newline is in this word: found byte by byte
        if hits & _blanks(load8(buf, i + 1)) != 0:
            return -1  # a line that starts with a blank (perhaps a blank line)
        done += here
        i += 8
    while i < end:
        if buf[i] == 10:
            done += 1
            if done == n:
                return i + 1
            if i + 1 < end and buf[i + 1] <= 32:
                return -1
        i += 1
    return -1


@njit(cache=True)
def skip_lines(buf, pos, end, n):
    """The position after ``n`` more lines from ``pos`` (blank lines not counted), and how many were there."""
    if n > 0:
        fast = _skip_by_newlines(buf, pos, end, n)
        if fast >= 0:
            return fast, n
    done = 0
    while done < n and pos < end:
        blank = True
        while pos < end and buf[pos] != 10:
            if buf[pos] > 32:
                blank = False
            pos += 1
        pos += 1
        if not blank:
            done += 1
    return min(pos, end), done


@njit(cache=True)
def parse_frame_rows(buf, start, end, n_cols, capacity):
    """Parse the rows from ``start`` up to the next line starting with ``#`` (or ``end``), in one pass.

    Returns ``(values, rows, status, row, col, stop, newlines)``: ``values`` has at least ``rows``
    rows (grown by doubling from ``capacity``); ``stop`` is where the rows end (the next ``#``
    line, or ``end``) and ``newlines`` how many line ends lie before it; ``status``, ``row`` and
    ``col`` as for :func:`parse_rows`.
    """
    out = np.empty((max(capacity, 1), n_cols))
    status = np.zeros(5, dtype=np.int64)
    chunk_row = np.zeros(1, dtype=np.int64)
    rows = 0
    pos = start
    newlines = 0
    while True:
        status[:] = 0
        chunk_row[0] = rows
        _parse_rows_impl(buf, pos, end, out.shape[0], n_cols, out, status, rows, end, chunk_row, True)
        newlines += status[4]
        if status[0] != OK:
            return out, rows, status[0], status[1], status[2], status[3], newlines
        rows = chunk_row[0]
        pos = status[3]
        if rows < out.shape[0]:
            return out, rows, OK, rows, 0, pos, newlines
        grown = np.empty((2 * out.shape[0], n_cols))  # full: the frame goes on
        grown[:rows] = out[:rows]
        out = grown
