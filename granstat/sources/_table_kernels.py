"""Numba kernel of :func:`granstat.sources.tables.read_table`: a delimited table of numbers in one pass.

``parse_table`` walks the bytes of a table once, row by row (a row ends at
``\\n``; ``\\r`` before it is dropped; blank lines and lines starting with the
comment byte are skipped), splits each at the delimiter byte (or at runs of
blanks), strips blanks around each field and converts it.  A number is
``[+-]digits[.digits][(e|E)[+-]digits]``; it is converted exactly (correctly
rounded) on Clinger's fast path: a decimal mantissa below 2**53 and a
decimal exponent within 22 of the point, where ``mantissa * 10**e`` (or
``/ 10**-e``) is one correctly rounded IEEE operation.  A number off that path
(17 significant digits, as Python's ``repr`` writes) is not guessed: the row
is flagged and the caller converts the table with another, exact parser.  A
text column (``is_text``) keeps its field's first 8 bytes as an integer code.

Status (returned with the row and the 0-based column where it applies):
0 parsed; 1 a number off the fast path (use the exact parser);
2 fewer fields than columns; 3 more; 4 a field that is not a number;
5 a text field longer than 8 bytes (use the other parser).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["parse_table", "POW10"]

#: Exact powers of ten 1e0 .. 1e22.
POW10 = np.array([10.0**k for k in range(23)], dtype=np.float64)
_LIMIT = 2**53


@njit(cache=True)
def _blank(c):
    return c == 32 or c == 9 or c == 13


@njit(cache=True)
def _number(buf, a, b, pow10):
    """(status, value) of buf[a:b] (no blanks inside): 0 exact, 1 off the fast path, 4 not a number."""
    i = a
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
        if mantissa == 0 and buf[i] == 48:
            i += 1
            continue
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
                i += 1
                continue
            if digits < 18:
                mantissa = mantissa * 10 + (buf[i] - 48)
                digits += 1
                exponent -= 1
            else:
                big = True
            i += 1
    if not seen:
        return 4, 0.0
    if i < b and (buf[i] == 101 or buf[i] == 69):
        i += 1
        sign = 1
        if i < b and (buf[i] == 45 or buf[i] == 43):
            if buf[i] == 45:
                sign = -1
            i += 1
        if i >= b or not (48 <= buf[i] <= 57):
            return 4, 0.0
        e = 0
        while i < b and 48 <= buf[i] <= 57:
            if e < 100000:
                e = e * 10 + (buf[i] - 48)
            i += 1
        exponent += sign * e
    if i != b:
        return 4, 0.0
    if mantissa == 0 and not big:
        return 0, -0.0 if negative else 0.0
    if big or mantissa >= _LIMIT or exponent > 22 or exponent < -22:
        return 1, 0.0
    value = float(mantissa)
    if exponent >= 0:
        value = value * pow10[exponent]
    else:
        value = value / pow10[-exponent]
    return 0, -value if negative else value


@njit(cache=True)
def parse_table(buf, start, delimiter, comment, is_text, out, codes, pow10):
    """Parse the rows of ``buf[start:]`` into ``out`` (rows, columns) and ``codes`` (rows, columns).

    ``delimiter``: the byte between fields, or 0 for runs of blanks; ``comment``:
    the byte that starts a comment line, or 0.  Returns (rows, status, row, column,
    line): the rows parsed, and where parsing stopped (``line`` counts the lines of
    ``buf[start:]`` from 1).
    """
    n_cols = out.shape[1]
    n = buf.size
    pos = start
    row = 0
    line = 0
    while pos < n:
        line += 1
        end = pos
        while end < n and buf[end] != 10:
            end += 1
        stop = end
        while stop > pos and _blank(buf[stop - 1]):
            stop -= 1
        first = pos
        while first < stop and _blank(buf[first]):
            first += 1
        if first == stop or (comment != 0 and buf[first] == comment):
            pos = end + 1
            continue
        if row >= out.shape[0]:
            return row, 3, row, n_cols, line
        col = 0
        i = first
        while True:
            # one field: [i, j)
            if delimiter == 0:
                j = i
                while j < stop and not _blank(buf[j]):
                    j += 1
                after = j
                while after < stop and _blank(buf[after]):
                    after += 1
                last = after >= stop
            else:
                j = i
                while j < stop and buf[j] != delimiter:
                    j += 1
                after = j + 1
                last = j >= stop
            a = i
            while a < j and _blank(buf[a]):
                a += 1
            b = j
            while b > a and _blank(buf[b - 1]):
                b -= 1
            if col >= n_cols:
                return row, 3, row, col, line
            if is_text[col]:
                if b - a > 8:
                    return row, 5, row, col, line
                code = 0
                for k in range(a, b):
                    code = code * 256 + buf[k]
                codes[row, col] = code
            else:
                status, value = _number(buf, a, b, pow10)
                if status != 0:
                    return row, status, row, col, line
                out[row, col] = value
            col += 1
            if last:
                break
            i = after
        if col < n_cols:
            return row, 2, row, col, line
        row += 1
        pos = end + 1
    return row, 0, row, 0, line
