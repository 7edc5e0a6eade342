"""Numba kernels of the LAMMPS dump reader: the numeric block of one frame.

Kept small, on arrays and scalars only (no Python objects), cached, and
tested against a NumPy reference (``np.fromstring``) in
``tests/plugins/lammps/test_lammps_parser.py``.

``find_line_ends_count`` finds where the ``count`` rows of a frame end (it
counts newlines eight bytes at a time, SWAR, at memory speed), then
``parse_block_parallel`` (numba threads over byte ranges of the block) or
``parse_block_serial`` (the same function, compiled serial, for small
frames) turn the whitespace-separated text of the rows, ``n_cols`` numbers
each, into a preallocated ``(n_rows, n_cols)`` float64 array in one pass over
the bytes (each row is parsed up to its newline; no table of line ends is
built first).  A number is ``[+-]digits[.digits][(e|E)[+-]digits]`` or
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

__all__ = ["parse_block_parallel", "parse_block_serial", "find_line_ends_count", "find_byte", "POW10"]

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
def _is_blank(c):
    return c == 32 or c == 9 or c == 13 or c == 11 or c == 12


@njit(cache=True)
def _parse_row(buf, pos, end, out, row, pow10):
    """Parse the row starting at ``buf[pos]`` into ``out[row]``; it ends at a newline or at ``end``.

    Returns ``(status, col, exact, newline)``: the status codes of the module
    docstring (0, 2, 3, 4 or 5) with the 0-based column where it applies
    (the field count for status 2), whether every value took the exact fast
    path, and the position of the newline ending the row (``end`` when the
    row runs to ``end``).  Plain decimal numbers are converted while they are
    scanned (one pass over the bytes); anything else (``nan``, ``inf``,
    malformed tokens) goes through ``_parse_token``.
    """
    n_cols = out.shape[1]
    exact_all = 1
    col = 0
    status = 0
    while True:
        while pos < end and _is_blank(buf[pos]):
            pos += 1
        if pos >= end or buf[pos] == 10:
            break
        t = pos
        c = buf[pos]
        negative = c == 45
        if negative or c == 43:
            pos += 1
        mantissa = np.int64(0)
        exponent = 0
        n_digits = 0
        overflow = False  # a non-zero digit did not fit in the 18 kept
        while pos < end:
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
        if pos < end and buf[pos] == 46:
            pos += 1
            while pos < end:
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
        if good and pos < end and (buf[pos] | 32) == 101:  # e or E
            pos += 1
            sign = 1
            if pos < end and buf[pos] == 45:
                sign = -1
                pos += 1
            elif pos < end and buf[pos] == 43:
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
        if good and pos < end:
            c = buf[pos]
            good = c == 10 or _is_blank(c)
        if good:
            if col >= n_cols:
                status = 3
                break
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
            while pos < end:
                c = buf[pos]
                if c == 10 or _is_blank(c):
                    break
                pos += 1
            if col == 0 and pos - t >= 5 and buf[t] == 73 and buf[t + 1] == 84 and buf[t + 2] == 69 \
                    and buf[t + 3] == 77 and buf[t + 4] == 58:
                status = 5
                break
            if col >= n_cols:
                status = 3
                break
            ok, value, exact = _parse_token(buf, t, pos, pow10)
            if not ok:
                status = 4
                break
            out[row, col] = value
        col += 1
    if status == 0 and col < n_cols:
        status = 2
    while pos < end and buf[pos] != 10:
        pos += 1
    return status, col, exact_all, pos


@njit(cache=True)
def _newlines_in(buf, a, b):
    """Number of newline bytes in ``buf[a:b]``: eight bytes at a time (SWAR), the ends byte by byte."""
    count = 0
    i = a
    while i < b and (i & 7) != 0:
        if buf[i] == 10:
            count += 1
        i += 1
    words = (b - i) // 8
    if words > 0:
        w = buf[i:i + 8 * words].view(np.uint64)
        low7 = np.uint64(0x7F7F7F7F7F7F7F7F)
        newline = np.uint64(0x0A0A0A0A0A0A0A0A)
        ones = np.uint64(0x0101010101010101)
        for k in range(words):
            v = w[k] ^ newline  # a zero byte where buf had a newline
            t = ~((((v & low7) + low7) | v) | low7)  # the high bit of each zero byte
            count += np.int64(((t >> np.uint64(7)) * ones) >> np.uint64(56))
        i += 8 * words
    while i < b:
        if buf[i] == 10:
            count += 1
        i += 1
    return count


@njit(cache=True)
def find_line_ends_count(buf, pos, end, need):
    """Skip ``need`` newlines from ``pos`` (eight bytes at a time where it can).

    Returns ``(found, pos)``: the newlines found (``need`` or fewer, when
    ``end`` comes first) and the start of the line after the last one found
    (``pos`` stays at the start of an incomplete line).
    """
    found = 0
    i = pos
    while found < need and i < end and (i & 7) != 0:
        if buf[i] == 10:
            found += 1
            pos = i + 1
        i += 1
    if found < need and end - i >= 8:
        words = (end - i) // 8
        w = buf[i:i + 8 * words].view(np.uint64)
        low7 = np.uint64(0x7F7F7F7F7F7F7F7F)
        newline = np.uint64(0x0A0A0A0A0A0A0A0A)
        ones = np.uint64(0x0101010101010101)
        k = 0
        while k < words:
            v = w[k] ^ newline
            t = ~((((v & low7) + low7) | v) | low7)
            n = np.int64(((t >> np.uint64(7)) * ones) >> np.uint64(56))
            if found + n >= need:
                break  # the need-th newline is in this word: find it byte by byte below
            found += n
            if n:  # remember the start of the line after the last newline of the word
                for j in range(7, -1, -1):
                    if buf[i + 8 * k + j] == 10:
                        pos = i + 8 * k + j + 1
                        break
            k += 1
        i += 8 * k
    while found < need and i < end:
        if buf[i] == 10:
            found += 1
            pos = i + 1
        i += 1
    return found, pos


def _parse_block_impl(buf, start, end, out, status, cols, exact, ends, n_chunks, pow10):
    """Parse the ``out.shape[0]`` rows of ``buf[start:end]`` (which holds exactly that many lines).

    The block is cut into ``n_chunks`` byte ranges; the newlines before each
    range are counted (eight bytes at a time) so that each range knows the
    row its first line is, then the ranges are parsed independently (by
    numba threads in the parallel variant).  A line belongs to the range its
    first byte is in.  Writes per row the values, status, column and exact
    flag, and ``ends[row]``, the position of the newline ending it (``end``
    for a last row without one).
    """
    count = out.shape[0]
    size = (end - start + n_chunks - 1) // n_chunks
    rows_before = np.zeros(n_chunks + 1, dtype=np.int64)
    for t in prange(n_chunks):
        if t > 0:
            a = min(end, start + t * size)
            rows_before[t] = _newlines_in(buf, min(end, start + (t - 1) * size), a)
    for t in range(1, n_chunks):
        rows_before[t] += rows_before[t - 1]
    for t in prange(n_chunks):
        a = min(end, start + t * size)
        b = min(end, a + size)
        if t > 0 and a >= end:
            continue  # past the block: the range that reaches ``end`` owns a last (empty) line there
        row = rows_before[t]
        p = a
        if t > 0 and buf[a - 1] != 10:  # the first line here began in the range before
            while p < b and buf[p] != 10:
                p += 1
            p += 1
            row += 1
        last = b == end  # this range also owns a line starting at ``end`` (an empty last row)
        while row < count and (p < b or (last and p == end)):
            s, c, e, q = _parse_row(buf, p, end, out, row, pow10)
            status[row] = s
            cols[row] = c
            exact[row] = e
            ends[row] = q
            row += 1
            p = q + 1


#: Parse a block of rows in parallel over byte ranges (numba threads).
parse_block_parallel = njit(cache=True, parallel=True)(_parse_block_impl)
#: The same, serial (small frames, where threads cost more than they save).
parse_block_serial = njit(cache=True)(_parse_block_impl)


@njit(cache=True)
def find_byte(buf, pos, end, value):
    """Index of the first ``value`` in ``buf[pos:end]``, or -1."""
    for i in range(pos, end):
        if buf[i] == value:
            return i
    return -1


# --------------------------------------------------------------------- contact rows
@njit(cache=True)
def whole_ids(values, out):
    """Particle ids from a float column: ``out[k] = rint(values[k])`` as int64.

    An id must be a positive whole number, within ``1e-6 * max(1, |v|)`` of
    one (LIGGGHTS writes ids with ``%.10g``) and below 2**62.  Returns the
    first row that is not one (-1 when every row is).
    """
    for k in range(values.size):
        v = values[k]
        r = np.rint(v)
        if not (r >= 1.0 and r < 4.611686018427388e18 and abs(v - r) <= 1e-6 * max(1.0, abs(v))):
            return k  # NaN fails every comparison
        out[k] = np.int64(r)
    return -1


@njit(cache=True)
def classify_contacts(normal, tangential, has_tangential, tensile_mode, keep, normal_out):
    """One pass over the rows of a frame: finite check, zero rows, tensile rows.

    ``normal`` is the signed normal force (N, repulsive > 0) and ``tangential``
    the tangential magnitude (ignored unless ``has_tangential``).  Writes
    ``keep[k]`` (False for rows with zero normal and tangential force, the
    neighbour pairs not in contact that ``compute pair/local`` lists, and,
    with ``tensile_mode`` 1 ("drop"), for rows with a negative normal force)
    and ``normal_out[k]`` (the normal force, negative values set to 0 with
    ``tensile_mode`` 0 ("clip")).  Returns ``(first_nonfinite, zero_rows,
    tensile_rows, first_tensile)`` (rows -1 when none); with ``tensile_mode``
    2 ("raise") the caller raises on ``first_tensile``.
    """
    first_bad = -1
    zeros = 0
    tensile = 0
    first_tensile = -1
    for k in range(normal.size):
        f = normal[k]
        t = tangential[k] if has_tangential else 0.0
        if first_bad < 0 and not (np.isfinite(f) and np.isfinite(t)):
            first_bad = k
        if f == 0.0 and t == 0.0:
            keep[k] = False
            zeros += 1
            normal_out[k] = f
            continue
        keep[k] = True
        if f < 0.0:
            tensile += 1
            if first_tensile < 0:
                first_tensile = k
            if tensile_mode == 0:
                f = 0.0
            elif tensile_mode == 1:
                keep[k] = False
        normal_out[k] = f
    return first_bad, zeros, tensile, first_tensile
