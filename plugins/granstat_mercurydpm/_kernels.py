"""numba kernels of the MercuryDPM reader: whitespace-separated numbers of a block of rows into one array.

:func:`parse_rows` takes the bytes of a block of text rows with the same number
of fields (a frame of a ``.fstat`` or ``.data`` file) and returns them as a
float64 array, with the row and field where a row has the wrong number of
fields or a field is not a number.  Fields are decimal numbers (``-0.0123``,
``1e-05``, ``7``) or ``nan`` / ``inf`` with a sign, as C++ streams write them.
A value is the exactly rounded product of its integer mantissa (up to 19
digits) and a power of ten, within one unit in the last place of
``float(text)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["parse_rows", "OK", "BAD_NUMBER", "TOO_FEW", "TOO_MANY", "TOO_FEW_ROWS"]

OK, BAD_NUMBER, TOO_FEW, TOO_MANY, TOO_FEW_ROWS = 0, 1, 2, 3, 4

_POW10 = np.array([10.0 ** k for k in range(23)])


@njit(cache=True)
def _scaled(mantissa, exponent, pow10):
    value = float(mantissa)
    if exponent == 0:
        return value
    if 0 < exponent <= 22:
        return value * pow10[exponent]
    if -22 <= exponent < 0:
        return value / pow10[-exponent]
    return value * 10.0 ** exponent


@njit(cache=True)
def _number(buf, pos, end, pow10):
    """(value, end of the field, ok) of the field starting at ``pos``."""
    negative = False
    c = buf[pos]
    if c == 45 or c == 43:  # - +
        negative = c == 45
        pos += 1
    if pos < end and (buf[pos] | 32) == 110 and pos + 2 < end + 1:  # nan
        if pos + 3 <= end and (buf[pos + 1] | 32) == 97 and (buf[pos + 2] | 32) == 110:
            pos += 3
            return np.nan, pos, pos >= end or buf[pos] <= 32
        return 0.0, pos, False
    if pos < end and (buf[pos] | 32) == 105:  # inf
        if pos + 3 <= end and (buf[pos + 1] | 32) == 110 and (buf[pos + 2] | 32) == 102:
            pos += 3
            value = -np.inf if negative else np.inf
            return value, pos, pos >= end or buf[pos] <= 32
        return 0.0, pos, False
    mantissa = 0
    digits = 0
    exponent = 0
    seen = False
    while pos < end and 48 <= buf[pos] <= 57:
        if digits < 19:
            mantissa = mantissa * 10 + (buf[pos] - 48)
            if mantissa:
                digits += 1
        else:
            exponent += 1
        seen = True
        pos += 1
    if pos < end and buf[pos] == 46:  # .
        pos += 1
        while pos < end and 48 <= buf[pos] <= 57:
            if digits < 19:
                mantissa = mantissa * 10 + (buf[pos] - 48)
                if mantissa:
                    digits += 1
                exponent -= 1
            seen = True
            pos += 1
    if not seen:
        return 0.0, pos, False
    if pos < end and (buf[pos] | 32) == 101:  # e
        pos += 1
        sign = 1
        if pos < end and (buf[pos] == 45 or buf[pos] == 43):
            sign = -1 if buf[pos] == 45 else 1
            pos += 1
        power = 0
        any_digit = False
        while pos < end and 48 <= buf[pos] <= 57:
            power = power * 10 + (buf[pos] - 48)
            any_digit = True
            pos += 1
        if not any_digit:
            return 0.0, pos, False
        exponent += sign * power
    value = _scaled(mantissa, exponent, pow10)
    if negative:
        value = -value
    return value, pos, pos >= end or buf[pos] <= 32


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
    pow10 = _POW10
    pos = start
    row = 0
    while row < n_rows:
        # skip blank space before the row (blank lines too)
        while pos < end and buf[pos] <= 32:
            pos += 1
        if pos >= end:
            return out, TOO_FEW_ROWS, row, 0, pos
        col = 0
        while True:
            while pos < end and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13):
                pos += 1
            if pos >= end or buf[pos] == 10:
                break
            if col == n_cols:
                return out, TOO_MANY, row, col, pos
            value, pos, ok = _number(buf, pos, end, pow10)
            if not ok:
                return out, BAD_NUMBER, row, col, pos
            out[row, col] = value
            col += 1
        if col < n_cols:
            return out, TOO_FEW, row, col, pos
        row += 1
    return out, OK, row, 0, pos


@njit(cache=True)
def count_rows(buf, start, end):
    """The number of non-blank lines in ``buf[start:end]``."""
    rows = 0
    blank = True
    for pos in range(start, end):
        c = buf[pos]
        if c == 10:
            if not blank:
                rows += 1
            blank = True
        elif c > 32:
            blank = False
    if not blank:
        rows += 1
    return rows


@njit(cache=True)
def comment_lines(buf, start, end):
    """Where the lines starting with ``#`` are: ``(starts, ends, line_numbers)`` (ends at the newline,
    line numbers 1-based), from ``buf[start:end]`` whose first byte starts line 1."""
    starts = []
    ends = []
    lines = []
    line = 1
    pos = start
    while pos < end:
        eol = pos
        while eol < end and buf[eol] != 10:
            eol += 1
        if buf[pos] == 35:
            starts.append(pos)
            ends.append(eol)
            lines.append(line)
        line += 1
        pos = eol + 1
    return np.array(starts, dtype=np.int64), np.array(ends, dtype=np.int64), np.array(lines, dtype=np.int64)


@njit(cache=True)
def skip_lines(buf, pos, end, n):
    """The position after ``n`` more lines from ``pos`` (blank lines not counted), and how many were there."""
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
def count_newlines(buf, start, end):
    """The newlines in ``buf[start:end]``."""
    n = 0
    for pos in range(start, end):
        if buf[pos] == 10:
            n += 1
    return n
