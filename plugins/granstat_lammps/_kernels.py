"""Numba kernels of the LAMMPS dump reader: the numeric block of one frame.

Kept small, on arrays and scalars only (no Python objects), cached, and
tested against a NumPy reference (``np.fromstring``) in
``tests/test_lammps_parser.py``.

``find_line_ends`` finds the newlines that end the rows of a frame, then
``parse_lines_parallel`` (numba threads over rows) or ``parse_lines_serial``
(the same function, compiled serial, for small frames) turn the
whitespace-separated text of the lines, ``n_cols`` numbers each, into a
preallocated ``(n_rows, n_cols)`` float64 array.  A number is ``[+-]digits[.digits][(e|E)[+-]digits]`` or
``nan``/``inf`` (any case, optional sign, ``-nan`` as LAMMPS prints it).
It is converted exactly (correctly rounded) on Clinger's fast path: a
decimal mantissa below 2**53 and a decimal exponent within 22 of the point,
where ``mantissa * 10**e`` is one correctly rounded IEEE operation.  Tokens
outside it (``%.16e``-style numbers with 17 digits) set the ``exact`` flag to 0 and
the caller re-parses the block with the C library's ``strtod`` (numpy), so
every value read equals what ``float(token)`` gives.

Status codes written per row (with the column, 0-based, where it applies):

====  ==============================================================
0     the row parsed
2     a row has fewer than ``n_cols`` fields
3     a row has more than ``n_cols`` fields
4     a field is not a number
5     a row starts with ``ITEM:`` (the frame has fewer rows than it says)
====  ==============================================================
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["parse_lines_parallel", "parse_lines_serial", "find_line_ends", "find_byte", "skip_lines", "POW10"]

#: Exact powers of ten 1e0 .. 1e22 (all exactly representable in float64).
POW10 = np.array([10.0**k for k in range(23)], dtype=np.float64)


@njit(cache=True)
def _lower(c):
    if 65 <= c <= 90:
        return c + 32
    return c


@njit(cache=True)
def _parse_token(buf, start, end, pow10):
    """Parse buf[start:end] as a number.  Returns (ok, value, exact)."""
    i = start
    sign = 1.0
    c = buf[i]
    if c == 45:  # '-'
        sign = -1.0
        i += 1
    elif c == 43:  # '+'
        i += 1
    if i >= end:
        return False, 0.0, True
    # nan / inf / infinity
    c = _lower(buf[i])
    if c == 110 or c == 105:
        n = end - i
        if n == 3 and _lower(buf[i]) == 110 and _lower(buf[i + 1]) == 97 and _lower(buf[i + 2]) == 110:
            return True, np.nan, True
        if n == 3 and _lower(buf[i]) == 105 and _lower(buf[i + 1]) == 110 and _lower(buf[i + 2]) == 102:
            return True, sign * np.inf, True
        if n == 8 and _lower(buf[i]) == 105 and _lower(buf[i + 1]) == 110 and _lower(buf[i + 2]) == 102 \
                and _lower(buf[i + 3]) == 105 and _lower(buf[i + 4]) == 110 and _lower(buf[i + 5]) == 105 \
                and _lower(buf[i + 6]) == 116 and _lower(buf[i + 7]) == 121:
            return True, sign * np.inf, True
        return False, 0.0, True
    mantissa = np.int64(0)
    n_digits = 0          # significant digits accumulated (leading zeros skipped)
    dropped = 0           # digits beyond 18 (not accumulated), before the point
    exponent = 0
    any_digit = False
    while i < end:
        c = buf[i]
        if 48 <= c <= 57:
            any_digit = True
            if n_digits < 18:
                if mantissa != 0 or c != 48:
                    n_digits += 1
                mantissa = mantissa * 10 + (c - 48)
            else:
                dropped += 1
            i += 1
        else:
            break
    exponent += dropped
    if i < end and buf[i] == 46:  # '.'
        i += 1
        while i < end:
            c = buf[i]
            if 48 <= c <= 57:
                any_digit = True
                if n_digits < 18:
                    if mantissa != 0 or c != 48:
                        n_digits += 1
                    mantissa = mantissa * 10 + (c - 48)
                    exponent -= 1
                else:
                    dropped += 1
                i += 1
            else:
                break
    if not any_digit:
        return False, 0.0, True
    if i < end and (buf[i] == 101 or buf[i] == 69):  # e E
        i += 1
        esign = 1
        if i < end and buf[i] == 45:
            esign = -1
            i += 1
        elif i < end and buf[i] == 43:
            i += 1
        if i >= end:
            return False, 0.0, True
        e = 0
        while i < end:
            c = buf[i]
            if 48 <= c <= 57:
                if e < 100000:
                    e = e * 10 + (c - 48)
                i += 1
            else:
                return False, 0.0, True
        exponent += esign * e
    if i != end:
        return False, 0.0, True
    if mantissa == 0:
        return True, sign * 0.0, True
    exact = n_digits <= 15 and dropped == 0 and -22 <= exponent <= 22
    value = float(mantissa)
    if exponent >= 0:
        if exponent <= 22:
            value = value * pow10[exponent]
        else:
            value = value * 10.0 ** exponent
    else:
        if exponent >= -22:
            value = value / pow10[-exponent]
        else:
            value = value / 10.0 ** (-exponent)
    return True, sign * value, exact


@njit(cache=True)
def _scale(mantissa, exponent, pow10):
    value = float(mantissa)
    if exponent < 0:
        if exponent >= -22:
            return value / pow10[-exponent]
        return value / 10.0 ** (-exponent)
    if exponent <= 22:
        return value * pow10[exponent]
    return value * 10.0 ** exponent


@njit(cache=True)
def _parse_line(buf, start, stop, out, row, pow10):
    """Parse the line ``buf[start:stop]`` (no newline in it) into ``out[row]``.

    Returns ``(status, col, exact)`` with the status codes of the module
    docstring (0, 2, 3, 4 or 5).  Plain decimal numbers are converted while
    they are scanned; anything else (``nan``, ``inf``, malformed tokens)
    goes through ``_parse_token``.
    """
    n_cols = out.shape[1]
    exact_all = 1
    col = 0
    pos = start
    while True:
        while pos < stop:
            c = buf[pos]
            if c == 32 or c == 9 or c == 13 or c == 11 or c == 12:
                pos += 1
            else:
                break
        if pos >= stop:
            break
        t = pos
        c = buf[pos]
        negative = False
        if c == 45:
            negative = True
            pos += 1
        elif c == 43:
            pos += 1
        mantissa = np.int64(0)
        exponent = 0
        n_digits = 0
        overflow = False  # a non-zero digit did not fit in the 18 kept
        while pos < stop:
            d = np.int64(buf[pos]) - 48
            if d < 0 or d > 9:
                break
            if n_digits < 18:
                mantissa = mantissa * 10 + d
            else:
                exponent += 1
                overflow |= d != 0
            n_digits += 1
            pos += 1
        if pos < stop and buf[pos] == 46:
            pos += 1
            while pos < stop:
                d = np.int64(buf[pos]) - 48
                if d < 0 or d > 9:
                    break
                if n_digits < 18:
                    mantissa = mantissa * 10 + d
                    exponent -= 1
                else:
                    overflow |= d != 0
                n_digits += 1
                pos += 1
        good = n_digits > 0
        if good and pos < stop and (buf[pos] == 101 or buf[pos] == 69):
            pos += 1
            sign = 1
            if pos < stop and buf[pos] == 45:
                sign = -1
                pos += 1
            elif pos < stop and buf[pos] == 43:
                pos += 1
            e = 0
            n_e = 0
            while pos < stop:
                d = np.int64(buf[pos]) - 48
                if d < 0 or d > 9:
                    break
                if e < 100000:
                    e = e * 10 + d
                n_e += 1
                pos += 1
            good = n_e > 0
            exponent += sign * e
        if good and pos < stop:
            c = buf[pos]
            good = c == 32 or c == 9 or c == 13 or c == 11 or c == 12
        if good:
            if col >= n_cols:
                return 3, col, exact_all
            if mantissa == 0:
                value = 0.0
            else:
                value = _scale(mantissa, exponent, pow10)
                # exact (one correctly rounded operation) when the mantissa is exact in a double
                if overflow or mantissa > 9007199254740992 or exponent < -22 or exponent > 22:
                    exact_all = 0
            out[row, col] = -value if negative else value
        else:
            pos = t
            while pos < stop:
                c = buf[pos]
                if c == 32 or c == 9 or c == 13 or c == 11 or c == 12:
                    break
                pos += 1
            if col == 0 and pos - t >= 5 and buf[t] == 73 and buf[t + 1] == 84 and buf[t + 2] == 69 \
                    and buf[t + 3] == 77 and buf[t + 4] == 58:
                return 5, 0, exact_all
            if col >= n_cols:
                return 3, col, exact_all
            ok, value, exact = _parse_token(buf, t, pos, pow10)
            if not ok:
                return 4, col, exact_all
            out[row, col] = value
        col += 1
    if col < n_cols:
        return 2, col, exact_all
    return 0, col, exact_all


@njit(cache=True)
def find_line_ends(buf, pos, end, ends, k0):
    """Record the positions of newlines from ``pos`` into ``ends[k0:]``; returns (count, start of the next line)."""
    k = k0
    n = ends.size
    while k < n:
        q = pos
        while q < end and buf[q] != 10:
            q += 1
        if q >= end:
            break  # pos stays at the start of the incomplete line
        ends[k] = q
        k += 1
        pos = q + 1
    return k, pos


def _parse_lines_impl(buf, first, ends, out, status, cols, exact, pow10):
    n = ends.size
    for row in prange(n):
        start = first if row == 0 else ends[row - 1] + 1
        s, c, e = _parse_line(buf, start, ends[row], out, row, pow10)
        status[row] = s
        cols[row] = c
        exact[row] = e


#: Parse whole lines whose ends are known, in parallel over rows (numba threads).
parse_lines_parallel = njit(cache=True, parallel=True)(_parse_lines_impl)
#: The same, serial (small frames, where threads cost more than they save).
parse_lines_serial = njit(cache=True)(_parse_lines_impl)


@njit(cache=True)
def find_byte(buf, pos, end, value):
    """Index of the first ``value`` in ``buf[pos:end]``, or -1."""
    for i in range(pos, end):
        if buf[i] == value:
            return i
    return -1


@njit(cache=True)
def skip_lines(buf, pos, end, n_lines):
    """Advance past ``n_lines`` newlines from ``pos``; returns (pos, lines_skipped)."""
    done = 0
    while done < n_lines and pos < end:
        if buf[pos] == 10:
            done += 1
        pos += 1
    return pos, done
