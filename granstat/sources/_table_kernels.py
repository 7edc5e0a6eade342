"""Numba kernel of :func:`granstat.sources.tables.read_table`: a delimited table of numbers in one pass.

``parse_lines_*`` parse the lines of a table (their starts and ends found by
the caller with NumPy), each into its own row, threads over the lines:
each line is split at the delimiter byte (or at runs of blanks), blanks
around each field are dropped (``\\r`` too) and the field converted; a blank
line or one starting with the comment byte gets status -1.  A number is
``[+-]digits[.digits][(e|E)[+-]digits]``; it is converted exactly (correctly
rounded) on Clinger's fast path: a decimal mantissa below 2**53 and a
decimal exponent within 22 of the point, where ``mantissa * 10**e`` (or
``/ 10**-e``) is one correctly rounded IEEE operation.  A number off that path
(17 significant digits, as Python's ``repr`` writes) is not guessed: the row
is flagged and the caller converts the table with another, exact parser.  A
text column (``is_text``) keeps its field's first 8 bytes as an integer code.

Status per line (with the 0-based column where it applies): -1 blank or comment; 0 parsed; 1 a number off the fast path (use the exact parser);
2 fewer fields than columns; 3 more; 4 a field that is not a number;
5 a text field longer than 8 bytes (use the other parser).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["parse_lines_parallel", "parse_lines_serial", "POW10"]

#: Exact powers of ten 1e0 .. 1e22.
POW10 = np.array([10.0**k for k in range(23)], dtype=np.float64)
_LIMIT = 2**53


@njit(cache=True)
def _blank(c):
    return c == 32 or c == 9 or c == 13


@njit(cache=True)
def _number_at(buf, i, b, pow10):
    """(status, value, end) of the number starting at buf[i] (it ends at the first byte that is not part of
    it, at most b): status 0 exact, 1 off the fast path, 4 no number here."""
    negative = False
    if i < b and (buf[i] == 45 or buf[i] == 43):
        negative = buf[i] == 45
        i += 1
    mantissa = 0
    digits = 0
    big = False
    exponent = 0
    seen = False
    while i < b and 48 <= buf[i] <= 57:
        seen = True
        if mantissa != 0 or buf[i] != 48:
            if digits < 18:
                mantissa = mantissa * 10 + (buf[i] - 48)
                digits += 1
            else:
                big = True
                exponent += 1
        i += 1
    if i < b and buf[i] == 46:
        i += 1
        while i < b and 48 <= buf[i] <= 57:
            seen = True
            if mantissa == 0 and buf[i] == 48:
                exponent -= 1
            elif digits < 18:
                mantissa = mantissa * 10 + (buf[i] - 48)
                digits += 1
                exponent -= 1
            else:
                big = True
            i += 1
    if not seen:
        return 4, 0.0, i
    if i < b and (buf[i] == 101 or buf[i] == 69):
        i += 1
        sign = 1
        if i < b and (buf[i] == 45 or buf[i] == 43):
            if buf[i] == 45:
                sign = -1
            i += 1
        if i >= b or not (48 <= buf[i] <= 57):
            return 4, 0.0, i
        e = 0
        while i < b and 48 <= buf[i] <= 57:
            if e < 100000:
                e = e * 10 + (buf[i] - 48)
            i += 1
        exponent += sign * e
    if mantissa == 0 and not big:
        return 0, -0.0 if negative else 0.0, i
    if big or mantissa >= _LIMIT or exponent > 22 or exponent < -22:
        return 1, 0.0, i
    value = float(mantissa)
    if exponent >= 0:
        value = value * pow10[exponent]
    else:
        value = value / pow10[-exponent]
    return 0, -value if negative else value, i


@njit(cache=True)
def _parse_line(buf, pos, end, delimiter, comment, is_text, out, codes, row, pow10):
    """Parse one line buf[pos:end] into row ``row``: (status, column); status -1 for a blank or comment line."""
    n_cols = out.shape[1]
    i = pos
    while i < end and _blank(buf[i]):
        i += 1
    if i >= end or (comment != 0 and buf[i] == comment):
        return -1, 0
    col = 0
    while True:
        while i < end and _blank(buf[i]):
            i += 1
        if col >= n_cols:
            return 3, col
        if is_text[col]:  # the field runs to the delimiter (or a blank, for runs of blanks)
            j = i
            if delimiter == 0:
                while j < end and not _blank(buf[j]):
                    j += 1
            else:
                while j < end and buf[j] != delimiter:
                    j += 1
            b = j
            while b > i and _blank(buf[b - 1]):
                b -= 1
            if b - i > 8:
                return 5, col
            code = 0
            for k in range(i, b):
                code = code * 256 + buf[k]
            codes[row, col] = code
        else:
            status, value, j = _number_at(buf, i, end, pow10)
            if status == 4:
                return 4, col
            if status == 1:
                return 1, col
            out[row, col] = value
            if j < end and not _blank(buf[j]) and buf[j] != delimiter:
                return 4, col  # the field goes on after its number
        col += 1
        while j < end and _blank(buf[j]):
            j += 1
        if j >= end:
            break
        if delimiter != 0:
            if buf[j] != delimiter:
                return 4, col - 1
            j += 1
        i = j
    if col < n_cols:
        return 2, col
    return 0, col


def _parse_lines_impl(buf, starts, ends, delimiter, comment, is_text, out, codes, status, columns, pow10):
    for k in prange(starts.size):
        status[k], columns[k] = _parse_line(buf, starts[k], ends[k], delimiter, comment, is_text, out, codes, k,
                                            pow10)


#: Each line into its own row (``out`` and ``codes`` have a row per line; blank and comment lines get
#: status -1 and are dropped by the caller), numba threads over the lines.
parse_lines_parallel = njit(cache=True, parallel=True)(_parse_lines_impl)
#: The same, serial (small tables: no thread start-up).
parse_lines_serial = njit(cache=True)(_parse_lines_impl)
