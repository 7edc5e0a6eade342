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
``nan``/``inf``/``infinity`` (any case, optional sign, ``-nan`` as LAMMPS
prints it).  It is converted exactly (correctly rounded: what
``float(token)`` gives) by granstat's one decimal converter,
:func:`granstat.sources._number_kernels.decimal_to_double` (Clinger's fast
path, then Eisel-Lemire, so 17-digit ``%.17g`` numbers too).  The rare number of
more than 18 digits that it cannot decide clears bit 0 (:data:`DECIDED`) of
the row's flags and the caller re-parses the block with the C library's
``strtod`` (numpy); a NaN or infinite value (``nan``, ``inf``, or a number
beyond the double's range) sets bit 1 (:data:`NONFINITE`), so the readers
check finiteness only for the frames that have such a value.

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
from numba import njit, prange, types
from numba.extending import intrinsic

from granstat.sources._kernel_variants import njit_variant
from granstat.sources._table_kernels import count_newlines
from granstat.sources._number_kernels import (POW10_INT, decimal_to_double, digit_run, load8, long_significand,
                                               scan_number)

__all__ = ["parse_block_parallel", "parse_block_serial", "parse_rows_serial", "find_line_ends_count", "find_byte",
           "first_nonfinite", "whole_id", "whole_ids", "classify_contacts", "DECIDED", "NONFINITE"]

#: Bit 0 of a row's flags: every number of the row was converted (none left to ``strtod``).
DECIDED = 1
#: Bit 1 of a row's flags: the row holds a NaN or an infinity.
NONFINITE = 2


@intrinsic
def _at(typingctx, buf, i):
    """``buf[i]`` of a uint8 array for ``0 <= i < buf.size`` (the caller's bounds), without the negative-index
    check numba's indexing makes (the row loop reads about two bytes a byte of text)."""
    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.load(builder.gep(array.data, [args[1]]))
    return types.uint8(buf, i), codegen


@njit(cache=True, inline="always")
def _is_blank(c):
    """Space, tab, CR, VT or FF (not the newline); a digit or a letter is told by its first comparison."""
    return c <= 32 and (c == 32 or (c >= 9 and c <= 13 and c != 10))


@njit(cache=True)
def _parse_row(buf, pos, end, out, row):
    """Parse the row starting at ``_at(buf, pos)`` into ``out[row]``; it ends at a newline or at ``end``.

    Returns ``(status, col, flags, newline)``: the status codes of the module
    docstring (0, 2, 3, 4 or 5) with the 0-based column where it applies
    (the field count for status 2), the row's flags (:data:`DECIDED` unless
    a number of more than 18 digits could not be decided: the caller
    re-parses the block with ``strtod``; :data:`NONFINITE` for a NaN or an
    infinity), and the position of the newline ending the row (``end`` when
    the row runs to ``end``).

    Plain decimal numbers are scanned here, in the row's loop (a fraction up
    to eight digits at a time, :func:`~granstat.sources._number_kernels.digit_run`), and converted by the core's
    :func:`~granstat.sources._number_kernels.decimal_to_double`; anything else
    (``nan``, ``inf``, malformed tokens) goes through
    :func:`~granstat.sources._number_kernels.scan_number`.  The scan is not
    ``scan_number`` itself because that costs a third more time on LAMMPS rows
    (20 columns, integers among them; measured in
    ``docs/benchmarks/numbers.md``).
    """
    n_cols = out.shape[1]
    flags = DECIDED
    col = 0
    status = 0
    while True:
        while pos < end and _is_blank(_at(buf, pos)):
            pos += 1
        if pos >= end or _at(buf, pos) == 10:
            break
        t = pos
        c = _at(buf, pos)
        negative = c == 45
        if negative or c == 43:
            pos += 1
        digits_start = pos
        mantissa = np.int64(0)
        exponent = 0
        n_digits = 0  # leading zeros included: more than 18 are counted again exactly
        while pos < end:
            d = np.int64(_at(buf, pos)) - 48
            if d < 0 or d > 9:
                break
            if n_digits < 18:
                mantissa = mantissa * 10 + d
            else:
                exponent += 1
            n_digits += 1
            pos += 1
        if pos < end and _at(buf, pos) == 46:
            pos += 1
            while pos + 8 <= end:  # up to eight digits at a time (SWAR)
                k, run = digit_run(load8(buf, pos))
                if n_digits + k > 18:
                    break
                mantissa = mantissa * POW10_INT[k] + run
                exponent -= k
                n_digits += k
                pos += k
                if k < 8:
                    break
            while pos < end:
                d = np.int64(_at(buf, pos)) - 48
                if d < 0 or d > 9:
                    break
                if n_digits < 18:
                    mantissa = mantissa * 10 + d
                    exponent -= 1
                n_digits += 1
                pos += 1
        digits_stop = pos
        written = 0
        good = n_digits > 0
        if good and pos < end and (_at(buf, pos) | 32) == 101:  # e or E
            pos += 1
            sign = 1
            if pos < end and _at(buf, pos) == 45:
                sign = -1
                pos += 1
            elif pos < end and _at(buf, pos) == 43:
                pos += 1
            e = 0
            n_e = 0
            while pos < end:
                d = np.int64(_at(buf, pos)) - 48
                if d < 0 or d > 9:
                    break
                if e < 100000:
                    e = e * 10 + d
                n_e += 1
                pos += 1
            good = n_e > 0
            written = sign * e
        if good and pos < end:
            c = _at(buf, pos)
            good = c == 10 or _is_blank(c)
        if good:
            if col >= n_cols:
                status = 3
                break
            truncated = False
            if n_digits > 18:
                mantissa, exponent, truncated = long_significand(buf, digits_start, digits_stop)
            exponent += written
            ok, value = decimal_to_double(mantissa, exponent, truncated, negative)
            if not ok:
                flags &= ~DECIDED
            elif exponent > 22 and np.isinf(value):  # only off Clinger's path can it overflow
                flags |= NONFINITE
            out[row, col] = value
        else:
            pos = t
            while pos < end:
                c = _at(buf, pos)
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
            number, value, stop = scan_number(buf, t, pos)  # nan, inf, infinity
            if number != 0 or stop != pos:
                status = 4
                break
            flags |= NONFINITE
            out[row, col] = value
        col += 1
    if status == 0 and col < n_cols:
        status = 2
    while pos < end and _at(buf, pos) != 10:
        pos += 1
    return status, col, flags, pos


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


def _parse_block_impl(buf, start, end, out, status, cols, flags, ends, n_chunks):
    """Parse the ``out.shape[0]`` rows of ``buf[start:end]`` (which holds exactly that many lines).

    The block is cut into ``n_chunks`` byte ranges; the newlines before each
    range are counted (eight bytes at a time) so that each range knows the
    row its first line is, then the ranges are parsed independently (by
    numba threads in the parallel variant).  A line belongs to the range its
    first byte is in.  Writes per row the values, status, column and flags
    (:func:`_parse_row`), and ``ends[row]``, the position of the newline ending it (``end``
    for a last row without one).
    """
    count = out.shape[0]
    size = (end - start + n_chunks - 1) // n_chunks
    rows_before = np.zeros(n_chunks + 1, dtype=np.int64)
    for t in prange(n_chunks):
        if t > 0:
            a = min(end, start + t * size)
            rows_before[t] = count_newlines(buf, min(end, start + (t - 1) * size), a)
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
            s, c, e, q = _parse_row(buf, p, end, out, row)
            status[row] = s
            cols[row] = c
            flags[row] = e
            ends[row] = q
            row += 1
            p = q + 1


#: Parse a block of rows in parallel over byte ranges (numba threads).
parse_block_parallel = njit_variant(_parse_block_impl, "parallel", parallel=True)
#: The same, serial (small frames, where threads cost more than they save); it releases the GIL, so that
#: the reader threads of :mod:`granstat_lammps.parallel` parse their frames side by side.
parse_block_serial = njit_variant(_parse_block_impl, "serial", nogil=True)


@njit(cache=True, nogil=True)
def parse_rows_serial(buf, start, end, out):
    """Parse the ``out.shape[0]`` rows that start at ``buf[start]``, row after row, until they are parsed.

    The one-pass read of :func:`granstat_lammps.rows.read_rows`: what
    :func:`parse_block_serial` does with one range over ``buf[start:end]``,
    stopping at the first row that does not parse, with the per-row status,
    flags and line ends folded into four numbers (nothing the size of the
    rows is allocated for them).  Returns ``(rows, decided, nonfinite,
    newline)``: the rows parsed cleanly (``out.shape[0]`` unless a row did
    not parse or the bytes ended first: the caller then reads the frame the
    counted way, which names the error), whether every number was converted
    (:data:`DECIDED`), whether one was a NaN or an infinity
    (:data:`NONFINITE`), and the position of the newline ending the last row
    (``end`` for a last row without one).
    """
    count = out.shape[0]
    decided = True
    nonfinite = False
    p = start
    q = start
    row = 0
    while row < count and p <= end:
        status, _col, flags, q = _parse_row(buf, p, end, out, row)
        if status != 0:
            return row, decided, nonfinite, q
        decided = decided and (flags & DECIDED) != 0
        nonfinite = nonfinite or (flags & NONFINITE) != 0
        row += 1
        p = q + 1
    return row, decided, nonfinite, q


@njit(cache=True)
def find_byte(buf, pos, end, value):
    """Index of the first ``value`` in ``buf[pos:end]``, or -1."""
    for i in range(pos, end):
        if buf[i] == value:
            return i
    return -1


# --------------------------------------------------------------------- contact rows
@njit(cache=True, fastmath={"reassoc", "nsz"})
def first_nonfinite(data, columns):
    """``(row, k)`` of the first NaN or infinity of ``data[:, columns[k]]`` in row-major order; ``(-1, -1)`` if none.

    ``columns`` increasing.  Column by column (``data`` is Fortran-ordered: a
    column is contiguous), in blocks of 4096 rows whose sum of ``value * 0``
    is NaN exactly when the block holds a NaN or an infinity (a vectorized
    sum: only reassociation is allowed, NaN and infinity keep their meaning);
    a later column only needs the rows before the first bad row found so far.
    """
    best_row = data.shape[0]
    best_k = -1
    for k in range(columns.size):
        c = columns[k]
        start = 0
        while start < best_row:
            stop = min(start + 4096, best_row)
            total = 0.0
            for r in range(start, stop):
                total += data[r, c] * 0.0
            if total != 0.0:  # NaN: find the row
                for r in range(start, stop):
                    if not np.isfinite(data[r, c]):
                        best_row = r
                        best_k = k
                        break
                break
            start = stop
    if best_k < 0:
        return -1, -1
    return best_row, best_k



@njit(cache=True, inline="always")
def whole_id(v):
    """``(ok, id)``: :func:`whole_ids`' rule for one float (a whole number is taken at once; NaN fails)."""
    if v >= 1.0 and v < 4.611686018427388e18:
        a = np.int64(v)
        if np.float64(a) == v:
            return True, a
    r = np.rint(v)
    if not (r >= 1.0 and r < 4.611686018427388e18 and abs(v - r) <= 1e-6 * max(1.0, abs(v))):
        return False, np.int64(0)
    return True, np.int64(r)


@njit(cache=True)
def whole_ids(values, out):
    """Particle ids from a float column: ``out[k] = rint(values[k])`` as int64.

    An id must be a positive whole number, within ``1e-6 * max(1, |v|)`` of
    one (LIGGGHTS writes ids with ``%.10g``) and below 2**62.  Returns the
    first row that is not one (-1 when every row is).
    """
    for k in range(values.size):
        ok, value = whole_id(values[k])
        if not ok:
            return k  # NaN fails every comparison
        out[k] = value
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
