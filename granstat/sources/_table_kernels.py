"""Numba kernels of :func:`granstat.sources.tables.read_table`: a delimited table from bytes to typed columns in one pass.

:func:`count_lines` counts the line ends of a byte range eight bytes at a
time (SWAR), which sizes the output exactly (:func:`count_range_lines`, or
by numba's threads :func:`count_range_lines_parallel`).
:func:`parse_table_serial` (and :func:`parse_table_parallel`, numba threads
over byte ranges, for large tables; each variant with a numba cache file of
its own, :func:`granstat.sources._kernel_variants.njit_variant`) then read
the rows straight into their columns: one pass over the bytes, no table of
line starts, each value written where the caller takes it
(``numbers[slot, row]``: a column is a contiguous row of the 2-D array).
Each line is split at the delimiter byte (or at runs of blanks); blanks
around a field are dropped (``\\r`` too); a blank line, or one starting with
the comment byte, is no row.  A number is
``[+-]digits[.digits][(e|E)[+-]digits]``, its digits scanned in the row's
loop (:func:`granstat.sources._number_kernels.scan_number`'s digit loop,
written there: inlined from ``scan_number`` it ran 20 % slower; leading zeros
passed over, the fraction's eight at a time, its digits eight at a time and
its last one to seven at once, SWAR; numbers of more than 18 digits and
fields without a digit are read by ``scan_number`` itself),
converted exactly by the core's one converter, ``decimal_to_double`` (correctly rounded, what ``float(token)``
gives: Clinger's fast path, then Eisel-Lemire, 17-digit numbers as Python's
``repr`` writes them too); ``nan``, ``inf`` or a word is not a number of the
table.  Every byte is read with ``byte_at`` (one load, without numba's
negative-index fix-up: the positions stay in ``0..buf.size - 1``): 21 % off
the YADE benchmark's kernel time (docs/benchmarks/engines.md, round 21).

Each column has a kind (``kinds``): :data:`NUMBER` (converted into
``numbers[slots[col]]``), :data:`TEXT` (its first 8 bytes as an integer code
in ``codes[slots[col]]``) or :data:`SKIP` (a column the caller does not
need: the field must be there, its bytes are passed over unconverted).

A kernel stops at the first line it cannot read and says why (the caller
then finds and names the bad cell, or hands the table to an exact parser):

====  ==============================================================
0     every line read
1     a number of more than 18 digits that the converter cannot decide
      (the caller's exact parser reads the table)
2     a line with fewer fields than columns
3     a line with more fields
4     a field that is not a finite number (``nan``, ``inf`` and numbers
      beyond the double's range included)
5     a text field longer than 8 bytes (the caller's other parser)
====  ==============================================================
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numba.cpython.unsafe.numbers import trailing_zeros

from granstat.sources._kernel_variants import njit_variant
from granstat.sources._number_kernels import (POW10, POW10_INT, byte_at, decimal_to_double, digit_run, eight_digits,
                                               eight_digits_value, leading_zeros_bytes, load8, scan_number)

__all__ = ["count_lines", "count_range_lines", "count_range_lines_parallel", "parse_table_serial",
           "parse_table_parallel", "NUMBER", "TEXT", "SKIP", "POW10"]

#: Column kinds.
NUMBER = 0
TEXT = 1
SKIP = 2

_LOW7 = np.uint64(0x7F7F7F7F7F7F7F7F)
_NEWLINES = np.uint64(0x0A0A0A0A0A0A0A0A)
_ONES = np.uint64(0x0101010101010101)
_HIGH = np.uint64(0x8080808080808080)


@njit(cache=True, inline="always")
def _blank(c):
    return c == 32 or c == 9 or c == 13


@njit(cache=True)
def count_newlines(buf, a, b):
    """The newline bytes of ``buf[a:b]``: eight bytes a step (SWAR), the unaligned ends byte by byte."""
    count = 0
    i = a
    while i < b and (i & 7) != 0:
        if buf[i] == 10:
            count += 1
        i += 1
    words = (b - i) // 8
    for k in range(words):
        v = load8(buf, i + 8 * k) ^ _NEWLINES  # a zero byte where buf had a newline
        t = ~((((v & _LOW7) + _LOW7) | v) | _LOW7)  # the high bit of each zero byte
        count += np.int64(((t >> np.uint64(7)) * _ONES) >> np.uint64(56))
    i += 8 * words
    while i < b:
        if buf[i] == 10:
            count += 1
        i += 1
    return count


@njit(cache=True)
def count_lines(buf, a, b):
    """The lines of ``buf[a:b]``: its newline bytes (:func:`count_newlines`), plus one for a last line without one."""
    count = count_newlines(buf, a, b)
    if b > a and buf[b - 1] != 10:
        count += 1
    return count


def _count_range_lines_impl(buf, starts):
    """The lines of each byte range ``buf[starts[t]:starts[t + 1]]`` (:func:`count_lines`), int64."""
    counts = np.empty(starts.size - 1, dtype=np.int64)
    for t in prange(starts.size - 1):
        counts[t] = count_lines(buf, starts[t], starts[t + 1])
    return counts


#: The lines of each byte range, one range after the other (no GIL held: a reader may read another file meanwhile).
count_range_lines = njit_variant(_count_range_lines_impl, "serial", nogil=True)
#: The same by numba's threads (large tables; the count is the first touch of a mapped file's pages).
count_range_lines_parallel = njit_variant(_count_range_lines_impl, "parallel", nogil=True, parallel=True)


@njit(cache=True, inline="always")
def _field_end(buf, pos, end, delimiter):
    """The first newline or ``delimiter`` byte of ``buf[pos:end]`` (``end`` if none): eight bytes a step (SWAR:
    the lowest byte of the word that is either), then byte by byte for the last few."""
    spread = np.uint64(delimiter) * _ONES
    while pos + 8 <= end:
        word = load8(buf, pos)
        x = word ^ spread
        y = word ^ _NEWLINES
        # the high bit of each zero byte of x or y (exact up to the lowest zero byte, the one wanted)
        hit = ((x - _ONES) & ~x) | ((y - _ONES) & ~y)
        hit &= _HIGH
        if hit != 0:
            return pos + (np.int64(trailing_zeros(hit)) >> 3)
        pos += 8
    while pos < end and buf[pos] != 10 and buf[pos] != delimiter:
        pos += 1
    return pos


@njit(cache=True)
def _number(buf, pos, end):
    """``(status, value, stop)`` of a table's number at ``buf[pos]``: 0 a finite number, 1 undecidable, 4 none.

    :func:`~granstat.sources._number_kernels.scan_number` reads it;
    ``nan``, ``inf``, words and numbers beyond the double's range are not
    finite numbers: the table refuses them (4).  The row loop of
    :func:`_parse_range` scans the common numbers itself and calls this
    only for the rare ones (more than 18 significant digits, no digit).
    """
    status, value, stop = scan_number(buf, pos, end)
    if status == 0 and not np.isfinite(value):
        status = 4
    return status, value, stop


@njit(cache=True)
def _parse_range(buf, a, b, delimiter, comment, kinds, slots, numbers, codes, row):
    """Read the lines starting in ``buf[a:b]`` into rows ``row, row + 1, ...``.

    Returns ``(status, rows, line)``: the status of the module docstring,
    the rows written and, for a status other than 0, the index (0-based,
    from ``a``) of the line it stopped at.
    """
    n_cols = kinds.size
    end = buf.size
    pos = a
    first_row = row
    line = 0
    while pos < b:
        while pos < end and _blank(byte_at(buf, pos)):
            pos += 1
        if pos >= end or byte_at(buf, pos) == 10 or (comment != 0 and byte_at(buf, pos) == comment):
            while pos < end and byte_at(buf, pos) != 10:  # a blank or comment line: no row
                pos += 1
            pos += 1
            line += 1
            continue
        col = 0
        while True:
            if col >= n_cols:
                return 3, row - first_row, line
            kind = kinds[col]
            if kind == NUMBER:
                if pos >= end or byte_at(buf, pos) == 10 or (delimiter != 0 and byte_at(buf, pos) == delimiter):
                    return 4, row - first_row, line  # an empty field
                # scan_number's digit loop, written here: the same code inlined from scan_number (numba
                # inline="always") runs the YADE benchmark's rows 20 % slower (docs/benchmarks/engines.md,
                # round 20); the rare numbers (more than 18 digits, none) go to scan_number itself (_number)
                begin = pos
                negative = byte_at(buf, pos) == 45
                if negative or byte_at(buf, pos) == 43:
                    pos += 1
                w = np.int64(0)
                q = 0  # decimal exponent of w's last digit
                zeros = 0  # leading zeros, not significant
                while pos < end and byte_at(buf, pos) == 48:
                    zeros += 1
                    pos += 1
                n = 0  # significant digits (more than 18: the rare path, w has overflowed)
                while pos < end:
                    d = np.int64(byte_at(buf, pos)) - 48
                    if d < 0 or d > 9:
                        break
                    w = w * 10 + d
                    n += 1
                    pos += 1
                if pos < end and byte_at(buf, pos) == 46:  # '.'
                    pos += 1
                    if n == 0:  # 0.000123: the fraction's leading zeros only move the exponent
                        if pos + 8 <= end:  # up to eight of them at once (SWAR), no loop exit to predict
                            k = leading_zeros_bytes(load8(buf, pos))
                            zeros += k
                            q -= k
                            pos += k
                        while pos < end and byte_at(buf, pos) == 48:
                            zeros += 1
                            q -= 1
                            pos += 1
                    while n <= 10 and pos + 8 <= end:  # eight digits at a time while w has room (SWAR)
                        word = load8(buf, pos)
                        if not eight_digits(word):
                            break
                        w = w * 100000000 + eight_digits_value(word)
                        q -= 8
                        n += 8
                        pos += 8
                    if pos + 8 <= end:  # the last one to seven digits at once (SWAR)
                        k, run = digit_run(load8(buf, pos))
                        if 0 < k < 8:
                            w = w * POW10_INT[k] + run
                            q -= k
                            n += k
                            pos += k
                    while pos < end:
                        d = np.int64(byte_at(buf, pos)) - 48
                        if d < 0 or d > 9:
                            break
                        w = w * 10 + d
                        q -= 1
                        n += 1
                        pos += 1
                if n > 18 or (n == 0 and zeros == 0):
                    status, value, pos = _number(buf, begin, end)
                    if status != 0:
                        return status, row - first_row, line
                else:
                    e10 = 0  # the written exponent
                    if pos < end and (byte_at(buf, pos) | 32) == 101:  # e E
                        pos += 1
                        sign = 1
                        if pos < end and (byte_at(buf, pos) == 45 or byte_at(buf, pos) == 43):
                            if byte_at(buf, pos) == 45:
                                sign = -1
                            pos += 1
                        e = 0
                        n_e = 0
                        while pos < end:
                            d = np.int64(byte_at(buf, pos)) - 48
                            if d < 0 or d > 9:
                                break
                            if e < 100000:  # beyond any double's range either way; no overflow
                                e = e * 10 + d
                            n_e += 1
                            pos += 1
                        if n_e == 0:
                            return 4, row - first_row, line
                        e10 = sign * e
                    _, value = decimal_to_double(w, q + e10, False, negative)  # <= 18 digits: always decided
                    if not np.isfinite(value):
                        return 4, row - first_row, line
                numbers[slots[col], row] = value
                if pos < end:
                    c = byte_at(buf, pos)
                    if not (c == 10 or _blank(c) or (delimiter != 0 and c == delimiter)):
                        return 4, row - first_row, line  # the field goes on after its number
            else:  # the field runs to the delimiter (or a blank, for runs of blanks)
                i = pos
                if delimiter == 0:
                    while pos < end and byte_at(buf, pos) != 10 and not _blank(byte_at(buf, pos)):
                        pos += 1
                    stop = pos
                else:
                    pos = _field_end(buf, pos, end, delimiter)
                    stop = pos
                    while stop > i and _blank(byte_at(buf, stop - 1)):
                        stop -= 1
                if kind == TEXT:
                    if stop - i > 8:
                        return 5, row - first_row, line
                    code = np.int64(0)
                    for k in range(i, stop):
                        code = code * 256 + byte_at(buf, k)
                    codes[slots[col], row] = code
                elif stop == i and delimiter != 0:
                    return 4, row - first_row, line  # an empty skipped field is still a missing number
            col += 1
            while pos < end and _blank(byte_at(buf, pos)):
                pos += 1
            if pos >= end or byte_at(buf, pos) == 10:
                break
            if delimiter != 0:
                if byte_at(buf, pos) != delimiter:
                    return 4, row - first_row, line
                pos += 1
                while pos < end and _blank(byte_at(buf, pos)):
                    pos += 1
        if col < n_cols:
            return 2, row - first_row, line
        row += 1
        line += 1
        pos += 1
    return 0, row - first_row, line


def _parse_table_impl(buf, starts, rows_before, delimiter, comment, kinds, slots, numbers, codes, status, rows,
                      lines):
    """Read the byte ranges ``buf[starts[t]:starts[t + 1]]`` (each starting at a line start) into the rows
    from ``rows_before[t]``; their status, rows written and stopping line into ``status[t]``, ``rows[t]``,
    ``lines[t]``."""
    for t in prange(starts.size - 1):
        status[t], rows[t], lines[t] = _parse_range(buf, starts[t], starts[t + 1], delimiter, comment, kinds, slots,
                                                    numbers, codes, rows_before[t])


#: The byte ranges read one after the other (no GIL held: a reader may read another file meanwhile).
parse_table_serial = njit_variant(_parse_table_impl, "serial", nogil=True)
#: The byte ranges read by numba's threads (large tables).
parse_table_parallel = njit_variant(_parse_table_impl, "parallel", nogil=True, parallel=True)
